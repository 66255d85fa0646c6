# Copyright 2026 chase_planner developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
The executables' main loop: the Jazzy shutdown pattern, in one place, with its own signals.

As in ros2/demos ``talker.py``: ``rclpy.init``; spin; ``finally: node.destroy_node();
rclpy.try_shutdown()``. SIGINT and SIGTERM are the package's, not rclpy's
(``SignalHandlerOptions.NO``; ``ros/entry.py`` installed them before the imports): a signal
only sets a flag, the loop ends, the node's stop action runs on a context that is still valid
(the planner's hold, the recorder's drain), then the node is destroyed; exit code 0 at every
stage (docs/design.md section 16). A node whose parameters are bad at start logs one line and
the executable exits with code 2.
"""

import gc
import os
import sys
from typing import Callable, List, Optional

from chase_planner.errors import UsageError
from chase_planner.ros import entry
import rclpy
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

#: seconds between the executor's wake-ups that notice a shutdown
SHUTDOWN_POLL = 0.25


def spin_node(make_node: Callable[[], Node], name: str,
              args: Optional[List[str]] = None, events: bool = False,
              on_stop: Optional[Callable[[Node, Executor], None]] = None) -> int:
    """
    Create a node and spin it until SIGINT, SIGTERM or shutdown; return the exit code.

    :param make_node: the node class (or a factory taking no arguments)
    :param name: logger name for the one-line error of a bad start
    :param args: command-line arguments for ``rclpy.init`` (``--ros-args ...``)
    :param events: spin with rclpy's EventsExecutor (``rclpy.experimental``) instead of
        ``rclpy.spin``'s SingleThreadedExecutor (the planner: docs/design.md section 14)
    :param on_stop: run after the loop ends, while the context is still valid (a last message,
        a drain); not run when the node never spun
    :return: 0 after a normal shutdown (a signal at any stage), 2 when the node could not start
    """
    # the console scripts installed the handlers before the imports; ``python -m`` and other
    # callers get them here, before rclpy.init. They stay until the process ends (a signal
    # after the return is recorded and ignored, never a KeyboardInterrupt on the way out); an
    # in-process caller that wants its own back calls entry.uninstall()
    entry.install(entry.STARTING)
    entry.enter(entry.STARTING)
    return _run(make_node, name, args, events, on_stop)


def settle_memory() -> None:
    """
    Move every object of the start-up out of the cyclic garbage collector's way (``gc.freeze``).

    The modules, the node, its map and World live as long as the process; a full collection
    walked all of them, some 50,000 objects and 100 ms for the planner, a tick gap of 5 periods
    at 50 Hz every minute or two (docs/reliability.md, the soak). Frozen, they are never walked
    again; what the node allocates later is collected as before. Collected first, so that the
    start-up's garbage is freed rather than frozen.
    """
    gc.collect()
    gc.freeze()


def _run(make_node: Callable[[], Node], name: str, args: Optional[List[str]], events: bool,
         on_stop: Optional[Callable[[Node, Executor], None]]) -> int:
    argv = sys.argv if args is None else args
    for i, word in enumerate(argv[:-1]):
        if word == '--params-file' and not os.path.isfile(argv[i + 1]):
            print(f'{name}: cannot start: params file {argv[i + 1]!r} not found',
                  file=sys.stderr)
            return 2
    try:
        # rclpy's handlers would shut the context down from inside the signal: the node
        # could not publish its hold, and a signal before this call would be lost
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: B902  (rcl reports bad --ros-args, e.g. a params file)
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f'{name}: cannot start: {first}', file=sys.stderr)
        return 2
    if entry.received() is not None:
        rclpy.try_shutdown()
        return entry.STOPPED
    try:
        node = make_node()
    except UsageError as exc:
        rclpy.logging.get_logger(name).fatal(str(exc))
        rclpy.try_shutdown()
        return 2
    executor: Optional[Executor] = None
    try:
        if entry.received() is not None:
            return entry.STOPPED        # signalled while the node was being built
        # a node with nothing to wake it (obstacle_map: no timer, no subscription) would sleep
        # through a signal; a heartbeat lets the loop see the flag
        node.create_timer(SHUTDOWN_POLL, lambda: None)
        if events:
            from rclpy.experimental import EventsExecutor
            executor = EventsExecutor()
        else:
            executor = SingleThreadedExecutor()
        executor.add_node(node)
        settle_memory()
        entry.enter(entry.SPINNING)
        # spin_once with a timeout returns to Python, which runs the handler and sees the flag
        # (the EventsExecutor's spin() runs in C++ and would sleep through it)
        while entry.received() is None and node.context.ok():
            executor.spin_once(timeout_sec=SHUTDOWN_POLL)
        entry.enter(entry.STOPPING)
        if on_stop is not None and node.context.ok():
            on_stop(node, executor)
    except ExternalShutdownException:
        pass
    finally:
        entry.enter(entry.STOPPING)
        if executor is not None:
            executor.remove_node(node)
        node.destroy_node()
        rclpy.try_shutdown()
    return entry.STOPPED
