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
The ``recorder`` node: the chase topics, as received, into a rosbag2 MCAP bag.

Raw subscriptions hand over the CDR bytes, which are written unchanged with the publishers'
offered QoS and the type hash. The latched topics (``obstacles``, ``chase/status``,
``chase/params``, ``chase/obstacle_markers``, ``map/datum``, ``chase/local_grid``) are
subscribed reliable and transient local so their history is kept; the other known topics
reliable (``chaser/pose``, ``chaser/fix``, ``odom`` and ``scan`` best effort, they may come
from a real robot). Topics
of other names are subscribed when a publisher appears, with a QoS that fits every publisher.

The bag is flushed every ``flush_interval`` seconds (a complete MCAP chunk on disk), so a kill
loses at most that much and ``chase bag-repair`` recovers the rest. SIGINT and SIGTERM stop the
node cleanly: the queued messages are taken, then the bag is closed.
"""

import datetime
import importlib
import sys
import time
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from chase_planner.core.params import CHASE_TOPICS, RECORDER_SPECS, RecorderParams
from chase_planner.errors import UsageError
from chase_planner.io import bag as bagio
from chase_planner.ros.params import declare
from chase_planner.ros.spin import spin_node
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability
from rosbags.interfaces import QosTime

#: relative topic name -> type: the chase topics, recorded by default
KNOWN_TOPICS: Dict[str, str] = CHASE_TOPICS
#: topics published reliable + transient local (latched)
LATCHED_TOPICS = ('obstacles', 'chase/status', 'chase/params', 'chase/obstacle_markers',
                  'map/datum', 'chase/local_grid')
#: topics that may come from a best-effort publisher (a robot's own pose, GPS, odometry, a
#: laser scanner's driver)
BEST_EFFORT_TOPICS = ('chaser/pose', 'chaser/fix', 'odom', 'scan')
#: history depth of every recorder subscription
DEPTH = 10000
#: messages taken from one subscription per callback
DRAIN_BATCH = 1000


def default_output(now: Optional[datetime.datetime] = None) -> str:
    """Return ``bags/<UTC date-time>``, e.g. ``bags/2026-12-14T16-40-05Z``."""
    now = now or datetime.datetime.now(datetime.timezone.utc)
    return 'bags/' + now.strftime('%Y-%m-%dT%H-%M-%SZ')


def msg_class(msgtype: str) -> Any:
    """Import the Python class of a ROS type name such as ``std_msgs/msg/String``."""
    pkg, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{pkg}.{kind}'), name)


def subscription_qos(relative: str) -> QoSProfile:
    """Return the recorder's QoS for a known topic (latched topics transient local)."""
    if relative in LATCHED_TOPICS:
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=DEPTH,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
    reliability = (ReliabilityPolicy.BEST_EFFORT if relative in BEST_EFFORT_TOPICS
                   else ReliabilityPolicy.RELIABLE)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=DEPTH, reliability=reliability,
                      durability=DurabilityPolicy.VOLATILE)


def _duration(d: Any) -> Tuple[int, int]:
    ns = int(d.nanoseconds)
    return ns // 1_000_000_000, ns % 1_000_000_000


def to_bag_qos(profile: QoSProfile) -> bagio.Qos:
    """Convert an rclpy QoS profile to the rosbags one stored in the bag."""
    return Qos(
        history=QosHistory[profile.history.name],
        depth=int(profile.depth),
        reliability=QosReliability[profile.reliability.name],
        durability=QosDurability[profile.durability.name],
        deadline=QosTime(*_duration(profile.deadline)),
        lifespan=QosTime(*_duration(profile.lifespan)),
        liveliness=QosLiveliness[profile.liveliness.name],
        liveliness_lease_duration=QosTime(*_duration(profile.liveliness_lease_duration)),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def _fit_publishers(profiles: Sequence[QoSProfile]) -> QoSProfile:
    """Return a subscription QoS compatible with every given publisher profile."""
    reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
    latched = all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=DEPTH,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class RecorderNode(Node):
    """
    Record topics into a new rosbag2 MCAP bag.

    :param node_name: node name
    :param kwargs: passed to :class:`rclpy.node.Node` (``context``, ``parameter_overrides``...)
    :raises UsageError: a bad parameter, or the output directory exists already
    """

    def __init__(self, node_name: str = 'recorder', **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self.params = self._declare()
        out = self.params.output or default_output()
        self.writer = bagio.BagWriter(out)
        bagio.typestore()  # loading it takes ~1 s: not while the first messages arrive
        self.output = self.writer.path
        self._conns: Dict[str, Any] = {}
        self._subs: Dict[str, Any] = {}
        self._pending: Dict[str, str] = {}  # fully qualified name -> relative name (no type)
        self.counts: Dict[str, int] = {}
        self.closed = False
        for relative in self.params.topics:
            name = self.resolve_topic_name(relative)
            rel = relative.lstrip('/') if relative.startswith('/') else relative
            if rel in KNOWN_TOPICS and not relative.startswith('/'):
                self._subscribe(name, KNOWN_TOPICS[rel], subscription_qos(rel))
            else:
                self._pending[name] = relative
        self._flush_timer = self.create_timer(self.params.flush_interval, self.flush)
        self._graph_timer = (self.create_timer(0.2, self._discover) if self._pending else None)
        self.get_logger().info(f'recording {len(self.params.topics)} topics to {self.output}')

    # --- set-up ------------------------------------------------------------------------------

    def _declare(self) -> RecorderParams:
        params = RecorderParams(**declare(self, RECORDER_SPECS))
        for t in params.topics:
            try:
                self.resolve_topic_name(t)
            except Exception as exc:  # rclpy raises several types for invalid names
                raise UsageError(f"parameter 'topics': invalid topic name {t!r} ({exc})")
        return params

    def _subscribe(self, name: str, msgtype: str, qos: QoSProfile) -> None:
        cls = msg_class(msgtype)
        self.counts[name] = 0
        self._subs[name] = self.create_subscription(
            cls, name, self._callback(name, msgtype), qos, raw=True)

    def _discover(self) -> None:
        """Subscribe to pending topics once a publisher announces their type."""
        for name in list(self._pending):
            infos = self.get_publishers_info_by_topic(name)
            if not infos:
                continue
            msgtype = infos[0].topic_type
            try:
                self._subscribe(name, msgtype, _fit_publishers([i.qos_profile for i in infos]))
            except (ImportError, AttributeError, ValueError) as exc:
                self.get_logger().error(f'cannot record {name} of type {msgtype}: {exc}')
            del self._pending[name]
        if not self._pending and self._graph_timer is not None:
            self._graph_timer.cancel()

    def _offered(self, name: str, msgtype: str) -> List[Qos]:
        profiles = [i.qos_profile for i in self.get_publishers_info_by_topic(name)
                    if i.topic_type == msgtype]
        return [to_bag_qos(p) for p in profiles]

    def _callback(self, name: str, msgtype: str) -> Callable[[bytes, Dict[str, Any]], None]:
        def on_message(data: bytes, info: Dict[str, Any]) -> None:
            if self.closed:
                return
            conn = self._conns.get(name)
            if conn is None:
                conn = self._conns[name] = self.writer.add_topic(
                    name, msgtype, self._offered(name, msgtype))
            write = self.writer.write
            write(conn, info.get('received_timestamp') or time.time_ns(), data)
            n = 1
            # Take what else is queued on this subscription right here: one executor round
            # per message costs far more than the write, and would drop messages at high rates.
            sub = self._subs[name]
            with sub.handle:
                while n < DRAIN_BATCH:
                    taken = sub.handle.take_message(sub.msg_type, True)
                    if taken is None:
                        break
                    more, more_info = taken
                    write(conn, more_info.get('received_timestamp') or time.time_ns(), more)
                    n += 1
            self.counts[name] += n
        return on_message

    # --- running -----------------------------------------------------------------------------

    @property
    def message_count(self) -> int:
        """Return the number of messages written so far."""
        return self.writer.message_count

    def flush(self) -> None:
        """Put everything received so far on disk as complete MCAP chunks."""
        if not self.closed:
            self.writer.flush()

    def close(self) -> None:
        """Close the bag (summary, footer, metadata.yaml); idempotent."""
        if self.closed:
            return
        self.closed = True
        self._flush_timer.cancel()
        self.writer.close()
        self.get_logger().info(f'wrote {self.writer.message_count} messages to {self.output}')

    def destroy_node(self) -> None:
        """Close the bag, then destroy the node."""
        self.close()
        super().destroy_node()


def drain(executor: Executor, node: RecorderNode, quiet: float = 0.05,
          limit: float = 2.0) -> None:
    """
    Spin until no message arrived for ``quiet`` seconds (at most ``limit`` seconds).

    Used at shutdown so messages already queued in the middleware are written.
    """
    deadline = time.monotonic() + limit
    last = node.message_count
    quiet_until = time.monotonic() + quiet
    while time.monotonic() < min(deadline, quiet_until):
        executor.spin_once(timeout_sec=quiet / 5)
        if node.message_count != last:
            last = node.message_count
            quiet_until = time.monotonic() + quiet


def main(args: Optional[List[str]] = None) -> int:
    """
    Run the recorder until SIGINT or SIGTERM; return the exit code.

    A signal only sets a flag (ros/entry.py): the bag is never touched from inside a signal
    handler (the writer is not re-entrant). The loop notices it within a poll period, the
    messages already queued in the middleware are drained into the bag, and destroying the
    node closes it.
    """
    return spin_node(RecorderNode, 'recorder', args, on_stop=lambda node, ex: drain(ex, node))


if __name__ == '__main__':
    sys.exit(main())
