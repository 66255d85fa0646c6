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
The IR-SIM bridge on a ROS graph: ``cmd_vel`` in, IR-SIM steps, ``odom`` out.

:class:`IrsimBridgeNode` is a test and benchmark tool (docs/design.md section 23), not one of
the package's nodes: as a robot base, on its own timer one IR-SIM step apart (the planner's
period), it applies the newest ``cmd_vel`` (TwistStamped or Twist) to the IR-SIM robot for one
IR-SIM step and publishes the robot's state on ``odom`` (nav_msgs/Odometry in ``odom_frame``,
placed by the inverse of ``odom_origin``). The planner answers each odometry message with its
command (docs/design.md section 24). With a lidar on the plant, IR-SIM's scan after the step
follows at once on ``scan`` (sensor_msgs/LaserScan in ``scan_frame``, REP-117 ranges, the
odometry's stamp: the scan was taken at the pose the odometry reports; section 27). IR-SIM's
collision flag is latched in the plant.
:func:`measure_latency` times a new odometry message to the ``cmd_vel`` that uses it.
"""

import math
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

from chase_planner.bench.irsim_bridge import IrsimPlant
from chase_planner.core.kinematics import Command
from chase_planner.ros import conversions as conv
from chase_planner.ros import qos
from chase_planner.ros.planner_node import PlannerNode
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import LaserScan

__all__ = ['IrsimBridgeNode', 'TickDrivenPlanner', 'TimedPlanner', 'measure_latency',
           'summary', 'to_odom_frame']


def to_odom_frame(origin: Sequence[float], x: float, y: float,
                  yaw: float) -> Tuple[float, float, float]:
    """Return the odom-frame pose of a map pose (the inverse of ``drive.odom_to_frame``)."""
    ox, oy, oyaw = (float(v) for v in origin)
    c, s = math.cos(oyaw), math.sin(oyaw)
    dx, dy = x - ox, y - oy
    a = yaw - oyaw
    return (c * dx + s * dy, -s * dx + c * dy, math.atan2(math.sin(a), math.cos(a)))


class IrsimBridgeNode(Node):
    """
    An IR-SIM robot on the graph: each step time, the newest ``cmd_vel`` -> a step -> ``odom``.

    :param plant: the IR-SIM world and robot.
    :param stamped: ``cmd_vel`` is TwistStamped (else Twist), as the planner's
        ``cmd_vel_stamped``.
    :param odom_frame: the odometry's frame (the planner's ``odom_frame``).
    :param origin: the odom frame's pose in the map (the planner's ``odom_origin``).
    :param node_name: the node's name.
    :param scan_frame: the frame of the scans (the lidar's, mounted at the robot's origin).
    :param scan_every: publish IR-SIM's scan after every n-th step (a 10 Hz lidar beside
        40 Hz odometry: 4); IR-SIM scans after every step.
    :param kwargs: passed to :class:`rclpy.node.Node` (``context=``).
    """

    def __init__(self, plant: IrsimPlant, stamped: bool = True, odom_frame: str = 'odom',
                 origin: Sequence[float] = (0.0, 0.0, 0.0), node_name: str = 'irsim_bridge',
                 scan_frame: str = 'laser', scan_every: int = 1, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self.plant, self.odom_frame, self.origin = plant, odom_frame, tuple(origin)
        #: every command received, in order
        self.cmds: List[Command] = []
        #: IR-SIM's pose (x, y, yaw in the map) after each step
        self.poses: List[Tuple[float, float, float]] = []
        #: publish odometry after each step (False: an odometry dropout)
        self.feed = True
        #: stamp (ns) of each odometry message -> time.perf_counter() at its publish
        self.published: Dict[int, float] = {}
        self._odom_pub = self.create_publisher(Odometry, 'odom', qos.TARGET_PUB_QOS)
        self.scan_frame, self.scan_every = scan_frame, max(1, int(scan_every))
        #: the scans published (with a lidar on the plant)
        self.scans = 0
        self._scan_pub = (self.create_publisher(LaserScan, 'scan', qos.SCAN_SUB_QOS)
                          if plant.lidar is not None else None)
        self.create_subscription(TwistStamped if stamped else Twist, 'cmd_vel', self._on_cmd,
                                 qos.CMD_VEL_QOS)
        self.create_timer(plant.dt, self._step)

    def _on_cmd(self, msg: Any) -> None:
        t = msg.twist if hasattr(msg, 'twist') else msg
        self.cmds.append(Command(float(t.linear.x), float(t.angular.z), float(t.linear.y)))

    def _step(self) -> None:
        """Hold the newest command (a zero before the first) for one IR-SIM step."""
        self.plant.step(self.cmds[-1] if self.cmds else Command())
        self.poses.append(self.plant.pose)
        if self.feed:
            self.publish_odom()

    def odometry(self) -> Odometry:
        """Return the IR-SIM robot's state as odometry, stamped now."""
        x, y, yaw = to_odom_frame(self.origin, *self.plant.pose)
        v, w = self.plant.velocity
        msg = Odometry()
        msg.header.frame_id = self.odom_frame
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.child_frame_id = conv.BASE_FRAME
        msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
        msg.pose.pose.orientation = conv.yaw_to_quaternion(yaw)
        msg.twist.twist.linear.x, msg.twist.twist.angular.z = v, w
        return msg

    def publish_odom(self) -> None:
        """Publish the robot's state on ``odom`` now, and the lidar's scan with its stamp."""
        msg = self.odometry()
        self._odom_pub.publish(msg)
        stamp = msg.header.stamp
        self.published[stamp.sec * 10**9 + stamp.nanosec] = time.perf_counter()
        if self._scan_pub is not None and self.plant.steps % self.scan_every == 0:
            self._scan_pub.publish(self.laser_scan(stamp))
            self.scans += 1

    def laser_scan(self, stamp: Any) -> LaserScan:
        """Return IR-SIM's scan after the last step as a LaserScan stamped ``stamp``."""
        s = self.plant.scan()
        msg = LaserScan()
        msg.header.frame_id = self.scan_frame
        msg.header.stamp = stamp
        msg.angle_min, msg.angle_max = s.angle_min, s.angle_max
        msg.angle_increment = s.angle_increment
        msg.scan_time = self.plant.dt
        msg.range_min, msg.range_max = s.range_min, s.range_max
        msg.ranges = s.ranges.astype(np.float32).tolist()
        return msg


class TimedPlanner(PlannerNode):
    """
    The planner node, noting when each new odometry message is used by a published ``cmd_vel``.

    :attr:`used` holds (odometry stamp ns, start of the callback that took it, the first
    ``cmd_vel`` published after it) in perf_counter seconds, one row per odometry message;
    :attr:`by_tick` counts the rows whose command the tick sent (no odometry-driven one).
    """

    def __init__(self, **kwargs: Any) -> None:
        self._fresh: Optional[Tuple[int, float]] = None
        self._in_odom = False
        self.used: List[Tuple[int, float, float]] = []
        self.by_tick = 0
        super().__init__(**kwargs)

    def _on_odom(self, msg: Odometry) -> None:
        self._fresh = (msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec,
                       time.perf_counter())
        self._in_odom = True
        try:
            super()._on_odom(msg)
        finally:
            self._in_odom = False

    def _publish_vel(self, d: Any, stamp: Any) -> None:
        super()._publish_vel(d, stamp)
        if self._fresh is not None:
            self.used.append((self._fresh[0], self._fresh[1], time.perf_counter()))
            self.by_tick += 0 if self._in_odom else 1
            self._fresh = None


class TickDrivenPlanner(TimedPlanner):
    """
    The planner as it was before docs/design.md section 24, for comparison in the bench.

    Odometry is only stored; the tick, on its own timer, takes the newest and sends the command.
    """

    def _drive_from_odom(self, stamp: Any) -> None:
        pass


def summary(ms: List[float]) -> Dict[str, float]:
    """Return n, p50_ms, p99_ms and max_ms of latencies in ms."""
    if not ms:
        return {'n': 0, 'p50_ms': math.nan, 'p99_ms': math.nan, 'max_ms': math.nan}
    a = np.asarray(ms)
    return {'n': int(a.size), 'p50_ms': float(np.percentile(a, 50)),
            'p99_ms': float(np.percentile(a, 99)), 'max_ms': float(a.max())}


def measure_latency(seconds: float, warm_up: float, rate: float = 50.0,
                    map_name: str = 'table1_8', speed: float = 1.0, radius: float = 0.2,
                    padding: float = 0.01, driven: str = 'odom') -> Dict[str, Any]:
    """
    Time odometry -> ``cmd_vel`` in one process: planner + IR-SIM bridge + target emulator.

    A diff_drive planner with ``odom_feedback`` at ``rate`` on ``map_name``; the bridge steps
    IR-SIM on its own timer at ``rate`` with the newest command and publishes the odometry
    after each step, as a robot base does. For each odometry message: from its publish to the
    publish of the first ``cmd_vel`` after it (end to end: the wait in the executor's queue and
    the command's computation), and from the start of the planner's odometry callback to that
    publish (what the planner adds).

    :param speed: the chaser's speed, m/s.
    :param radius: the body's radius (IR-SIM's disc), m; the planner inflates by radius +
        padding.
    :param driven: ``odom``, the planner; ``tick``, :class:`TickDrivenPlanner` (the command on
        the tick, as before docs/design.md section 24).
    :returns: the summaries (``end_to_end``, ``in_tick``), their latencies in ms
        (``end_to_end_ms``, ``in_tick_ms``), ``how`` and ``collisions``.
    """
    from chase_planner.bench.nodes import _isolated, quiet_node_logs
    from chase_planner.core.kinematics import Limits
    from chase_planner.io.maps import find_map, load_map
    from chase_planner.ros.target_emulator_node import TargetEmulatorNode
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    path = str(find_map(map_name))
    md = load_map(path)
    start = tuple(md.scenario.chaser)
    with quiet_node_logs(), _isolated() as context:
        params = {'map_file': path, 'kinematics': 'diff_drive', 'odom_feedback': True,
                  'tick_rate': float(rate), 'chaser_speed': speed,
                  'robot_radius': radius + padding, 'wait_for_obstacles': False,
                  'odom_timeout': 1.0}
        kind = TimedPlanner if driven == 'odom' else TickDrivenPlanner
        planner = kind(context=context, parameter_overrides=[
            Parameter(k, value=v) for k, v in params.items()])
        limits = Limits.of(planner.params.body, speed)
        target = TargetEmulatorNode(context=context, parameter_overrides=[
            Parameter('map_file', value=path), Parameter('rate', value=float(rate)),
            Parameter('max_speed', value=0.3)])
        yaw = math.atan2(md.scenario.target[1] - start[1], md.scenario.target[0] - start[0])
        with IrsimPlant(md.polygons(), limits, radius, (start[0], start[1], yaw),
                        1.0 / rate) as plant:
            bridge = IrsimBridgeNode(plant, context=context)
            executor = SingleThreadedExecutor(context=context)
            for node in (planner, target, bridge):
                executor.add_node(node)
            try:
                end = time.monotonic() + warm_up
                while time.monotonic() < end:
                    executor.spin_once(timeout_sec=0.005)
                planner.used.clear()
                planner.by_tick = 0
                ticks0 = planner.counts['ticks']
                end = time.monotonic() + seconds
                while time.monotonic() < end:
                    executor.spin_once(timeout_sec=0.005)
            finally:
                for node in (planner, target, bridge):
                    executor.remove_node(node)
                    node.destroy_node()
                executor.shutdown(timeout_sec=1.0)
            used = list(planner.used)
            by_tick = planner.by_tick
            published = dict(bridge.published)
            collisions = plant.collisions
            ticks = planner.counts['ticks'] - ticks0
    e2e = [1e3 * (t1 - published[k]) for k, _, t1 in used if k in published]
    tick = [1e3 * (t1 - t0) for _, t0, t1 in used]
    how = (f'In one process (SingleThreadedExecutor): the diff_drive planner at {rate:g} Hz '
           f'with odom_feedback on {map_name}, the IR-SIM bridge stepping on its own {rate:g} '
           'Hz timer with the newest cmd_vel and publishing odom after each step, the '
           'target_emulator. The planner computes the command in its odometry callback from '
           'the newest plan, and a tick that falls due while odometry flows runs just after '
           'that command (docs/design.md section 24).')
    return {'end_to_end': summary(e2e), 'in_tick': summary(tick), 'how': how,
            'collisions': collisions, 'end_to_end_ms': e2e, 'in_tick_ms': tick,
            'by_tick': by_tick, 'ticks': ticks}
