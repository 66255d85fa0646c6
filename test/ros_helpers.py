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
Helpers for launch-free node tests: a fresh Context, an executor, bounded spinning.

Generic on purpose (the node tests and the recorder tests share it): nothing here knows the
package's topics. Never sleep in a test; spin the executor until a predicate holds.
"""

import signal
import subprocess
import time
from typing import Any, Callable, Iterator, List, Optional, Sequence, Tuple

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile

#: default bound of :func:`spin_until`, seconds (generous: CI machines are shared)
DEFAULT_TIMEOUT = 10.0


def make_context(args: Optional[Sequence[str]] = None) -> Context:
    """
    Return a fresh, initialized Context (shut it down with :func:`shutdown_context`).

    :param args: command line arguments for ``rclpy.init``, e.g. ``['--ros-args', ...]``
    """
    context = Context()
    rclpy.init(args=list(args) if args is not None else None, context=context)
    return context


def make_executor(context: Context, nodes: Sequence[Node] = ()) -> SingleThreadedExecutor:
    """Return a SingleThreadedExecutor on ``context`` with ``nodes`` added."""
    executor = SingleThreadedExecutor(context=context)
    for node in nodes:
        executor.add_node(node)
    return executor


def shutdown_executor(executor: Executor) -> None:
    """Destroy the executor's nodes and shut it down."""
    for node in list(executor.get_nodes()):
        executor.remove_node(node)
        node.destroy_node()
    executor.shutdown(timeout_sec=1.0)


def shutdown_context(context: Context) -> None:
    """Shut a context down (no error when it already is)."""
    rclpy.try_shutdown(context=context)


def spin_until(executor: Executor, predicate: Callable[[], Any],
               timeout: float = DEFAULT_TIMEOUT, step: float = 0.01) -> bool:
    """
    Spin ``executor`` until ``predicate()`` is true or ``timeout`` seconds have passed.

    :param executor: the executor holding the nodes under test
    :param predicate: checked before every ``spin_once``
    :param timeout: bound, seconds
    :param step: timeout of one ``spin_once``, seconds
    :return: the last value of the predicate, as a bool
    """
    deadline = time.monotonic() + timeout
    while True:
        if predicate():
            return True
        left = deadline - time.monotonic()
        if left <= 0.0:
            return bool(predicate())
        executor.spin_once(timeout_sec=min(step, left))


def spin_for(executor: Executor, duration: float, step: float = 0.01) -> None:
    """Spin ``executor`` for ``duration`` seconds (to show that something does not happen)."""
    spin_until(executor, lambda: False, timeout=duration, step=step)


class Collector:
    """
    Subscribe to one topic and keep every message (optionally only those ``keep`` accepts).

    :param node: the node to subscribe on
    :param msg_type: message class
    :param topic: topic name (relative names resolve in ``node``'s namespace)
    :param qos: QoS profile or depth
    :param keep: filter; messages it rejects are not kept
    """

    def __init__(self, node: Node, msg_type: Any, topic: str, qos: Any = 10,
                 keep: Optional[Callable[[Any], bool]] = None) -> None:
        self.msgs: List[Any] = []
        self._keep = keep
        self.subscription = node.create_subscription(msg_type, topic, self._on_msg,
                                                     qos if not isinstance(qos, int) else
                                                     QoSProfile(depth=qos))

    def _on_msg(self, msg: Any) -> None:
        if self._keep is None or self._keep(msg):
            self.msgs.append(msg)

    def __len__(self) -> int:
        return len(self.msgs)

    def __iter__(self) -> Iterator[Any]:
        return iter(self.msgs)

    @property
    def last(self) -> Any:
        """Return the newest message, or None."""
        return self.msgs[-1] if self.msgs else None

    def clear(self) -> None:
        """Forget the messages received so far."""
        self.msgs.clear()


def wait_for_subscribers(executor: Executor, publisher: Any, count: int = 1,
                         timeout: float = DEFAULT_TIMEOUT) -> bool:
    """Spin until ``publisher`` has matched ``count`` subscriptions (discovery)."""
    return spin_until(executor, lambda: publisher.get_subscription_count() >= count, timeout)


def wait_for_publishers(executor: Executor, subscription: Any, count: int = 1,
                        timeout: float = DEFAULT_TIMEOUT) -> bool:
    """Spin until ``subscription`` has matched ``count`` publishers (discovery)."""
    return spin_until(executor, lambda: subscription.get_publisher_count() >= count, timeout)


def stop_process(proc: subprocess.Popen, timeout: float = 10.0) -> str:
    """
    Stop a node process as Ctrl-C does (SIGINT; SIGKILL after ``timeout``); return its output.

    :param proc: a process started with ``stdout=PIPE`` (text)
    :param timeout: seconds it may take to stop
    """
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            return proc.communicate(timeout=timeout)[0]
        except subprocess.TimeoutExpired:
            proc.kill()
    return proc.communicate(timeout=timeout)[0]


def slow_world_builds(monkeypatch: Any, limit: float = 20.0) -> Tuple[Any, Any]:
    """
    Make the World builder thread's builds wait for a gate; return (started, gate) events.

    :param monkeypatch: pytest's monkeypatch fixture (the patch ends with the test)
    :param limit: seconds a build waits for the gate at most
    """
    import threading

    from chase_planner.ros import world_builder
    started, gate = threading.Event(), threading.Event()
    real = world_builder.World

    def slow_world(polygons, radius):
        started.set()
        gate.wait(limit)
        return real(polygons, radius)

    monkeypatch.setattr(world_builder, 'World', slow_world)
    return started, gate


def overrides(**values: Any) -> list:
    """Return ``parameter_overrides`` for a node from keyword arguments."""
    from rclpy.parameter import Parameter
    return [Parameter(name, value=value) for name, value in values.items()]


def pose_msg(x: float = 1.0, y: float = 2.0, frame: str = 'map',
             q: Tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)) -> Any:
    """Return a PoseStamped at (x, y) with orientation ``q`` in ``frame``."""
    from geometry_msgs.msg import PoseStamped
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.y = float(x), float(y)
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = q
    return msg


def obstacle_msg(oid: int, coords: Sequence[Tuple[float, float]], frame: str = 'map') -> Any:
    """Return a PolygonInstanceStamped with id ``oid`` and the given vertices."""
    from geometry_msgs.msg import Point32, PolygonInstanceStamped
    msg = PolygonInstanceStamped()
    msg.header.frame_id = frame
    msg.polygon.id = oid
    msg.polygon.polygon.points = [Point32(x=float(x), y=float(y)) for x, y in coords]
    return msg
