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
The executables' main loop: the Jazzy shutdown pattern, in one place.

As in ros2/demos ``talker.py``: ``rclpy.init``; ``try: rclpy.spin(node)`` /
``except (KeyboardInterrupt, ExternalShutdownException): pass`` /
``finally: node.destroy_node(); rclpy.try_shutdown()``. A node whose parameters are bad at start
logs one line and the executable exits with code 2.
"""

import os
import sys
from typing import Callable, List, Optional

from chase_planner.errors import UsageError
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

#: seconds between the executor's wake-ups that notice a shutdown
SHUTDOWN_POLL = 0.25


def spin_node(make_node: Callable[[], Node], name: str,
              args: Optional[List[str]] = None, events: bool = False) -> int:
    """
    Create a node and spin it until shut down; return the exit code.

    :param make_node: the node class (or a factory taking no arguments)
    :param name: logger name for the one-line error of a bad start
    :param args: command-line arguments for ``rclpy.init`` (``--ros-args ...``)
    :param events: spin with rclpy's EventsExecutor (``rclpy.experimental``) instead of
        ``rclpy.spin``'s SingleThreadedExecutor (the planner: docs/design.md section 14)
    :return: 0 after a normal shutdown, 2 when the node could not start
    """
    argv = sys.argv if args is None else args
    for i, word in enumerate(argv[:-1]):
        if word == '--params-file' and not os.path.isfile(argv[i + 1]):
            print(f'{name}: cannot start: params file {argv[i + 1]!r} not found',
                  file=sys.stderr)
            return 2
    try:
        rclpy.init(args=args)
    except Exception as exc:  # noqa: B902  (rcl reports bad --ros-args, e.g. a params file)
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f'{name}: cannot start: {first}', file=sys.stderr)
        return 2
    try:
        node = make_node()
    except UsageError as exc:
        rclpy.logging.get_logger(name).fatal(str(exc))
        rclpy.try_shutdown()
        return 2
    # a node with nothing to wake it (obstacle_map: no timer, no subscription) sometimes slept
    # through SIGINT / SIGTERM; a heartbeat lets the executor see the shutdown
    node.create_timer(SHUTDOWN_POLL, lambda: None)
    try:
        if events:
            from rclpy.experimental import EventsExecutor
            executor = EventsExecutor()
            executor.add_node(node)
            # its spin() runs in C++ and sleeps through SIGINT / SIGTERM; spin_once with a
            # timeout returns to Python, which sees the signal's shutdown
            while node.context.ok():
                executor.spin_once(timeout_sec=SHUTDOWN_POLL)
        else:
            rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
