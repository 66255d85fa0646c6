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
The planner node: senses the target every tick, runs one core tick, publishes the result.

A thin node: it converts messages, calls :class:`chase_planner.core.pursuit.Pursuer` and
publishes. Topics, QoS and parameters are those of docs/design.md section 5. With ``map_file``,
the map's scenario member gives the default start (explicit ``start_x`` / ``start_y`` win).
The body's ``cmd_vel``, ``odom`` and the zero command are :class:`chase_planner.core.drive.Drive`'s
(docs/design.md section 18.5).
"""

from collections import deque
import math
import sys
import time
from typing import Any, Callable, Dict, List, Optional, Tuple

from chase_planner.core.avoidance.visibility import prepare as prepare_graph
from chase_planner.core.drive import Drive, DriveTick, odom_to_frame
from chase_planner.core.estimate import Tracker
from chase_planner.core.geo import SensedTarget
from chase_planner.core.geometry import Point
from chase_planner.core.grid import vertex_count
from chase_planner.core.kinematics import plan_margin
from chase_planner.core.obstacles import ObstacleStore
from chase_planner.core.params import (chaser_defaults, Method, PLANNER_SPECS, PlannerParams,
                                       TargetSource, wait_defaults)
from chase_planner.core.pursuit import Pursuer, Status, TickResult
from chase_planner.core.world import World
from chase_planner.io.maps import MapData
from chase_planner.ros import conversions as conv
from chase_planner.ros import estimate_msgs, gps, markers, qos
from chase_planner.ros.params import (datum_of, load_map_param, ParamError,
                                      ParameterSet)
from chase_planner.ros.params_topic import make_params_publisher
from chase_planner.ros.scan_input import BadScan, grid_msg, KINDS as SCAN_KINDS, ScanInput
from chase_planner.ros.spin import spin_node
from chase_planner.ros.tick_window import TickWindow
from chase_planner.ros.world_builder import WorldBuilder
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PolygonInstanceStamped, PoseStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.time import Time
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Float64, String
from visualization_msgs.msg import MarkerArray

#: markers are published at most this often, Hz (and only while someone listens)
MARKER_RATE = 10.0
#: diagnostics period, s
DIAGNOSTICS_PERIOD = 1.0
#: positions kept in each trail marker
TRAIL_LENGTH = 2000
#: a tick that comes later than this many periods after the previous one counts as late
LATE_FACTOR = 1.5
#: seconds the hold at shutdown waits for its reliable subscribers' acknowledgements
HOLD_ACK_TIMEOUT = 0.5
#: the parameters declared before the map is loaded (the map's projection depends on them)
FIRST = ('map_file', 'map_crs', 'datum_latitude', 'datum_longitude')
#: an obstacle set has come once no obstacle message has come for this long, s, and every
#: one received is built (the topic has no end-of-set mark; docs/design.md section 17)
OBSTACLES_QUIET = 0.5
#: how often the planner says that it is still waiting for its obstacles, s
WAITING_LOG_PERIOD = 5.0
#: the zero-command reasons that make the diagnostics WARN (docs/design.md section 18.5)
WARN_ZERO_REASONS = ('no_safe_command', 'no_odom', 'odom_timeout', 'bad_odom', 'bad_pose',
                     'tick_error')


def _pose(state) -> Tuple[float, float, float]:
    return (state.x, state.y, state.yaw)


class PlannerNode(Node):
    """
    Chase the target published on ``target/pose`` around the obstacles.

    :param node_name: node name
    :param kwargs: passed to :class:`rclpy.node.Node` (``context``, ``namespace``,
        ``parameter_overrides``, ...)
    :raises ParamError: a parameter value (or the map file) cannot be used
    """

    def __init__(self, node_name: str = 'planner', **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        self._map = MapData(())
        try:
            self._params = ParameterSet(self, PLANNER_SPECS, PlannerParams,
                                        check=self._check_params, on_change=self._on_params,
                                        defaults=self._map_defaults, first=FIRST)
            p = self._params.value
            store = ObstacleStore()
            store.set_map(self._map.polygons())
            self._world = World(store.polygons(), p.robot_radius)
            self._world_version = 0           # grows with every World swapped in
            self._ids: Tuple[int, ...] = ()
            map_size = len(store)
            self._drive = Drive(self._world, p.body, p.chaser_speed, p.tick_rate, p.start)
            try:
                self._pursuer = Pursuer(self._drive.plan_world(self._world), p.config,
                                        start=p.start)
            except ValueError as exc:
                raise ParamError(f"parameters 'start_x', 'start_y' = {p.start}: {exc}") from None
        except BaseException:
            self.destroy_node()
            raise
        # the workers start their jobs between ticks (docs/design.md section 25); not the World
        # builder of a scanned World: a wall a scan showed must not wait for a gap
        self._window = TickWindow(1.0 / p.tick_rate)
        self._builder = WorldBuilder(store, p.robot_radius,
                                     window=None if p.scan_obstacles else self._window,
                                     prepare=self._prepare_world)
        self._builder.warm(self._world)
        self._pending_map: Optional[Tuple[str, MapData]] = None
        self._target: Optional[Point] = None
        self._sensed: Optional[SensedTarget] = None
        self._target_time: Optional[Time] = None
        self._feedback: Optional[Tuple[float, float, Optional[float]]] = None  # x, y, yaw
        # odometry (docs/design.md section 18.5): the last good one's stamp, a bad one since
        self._odom_stamp: Optional[Time] = None
        self._odom_twist = (0.0, 0.0)
        self._bad_feedback = ''         # 'bad_odom' / 'bad_pose' until a good message comes
        # odometry drives the commands (docs/design.md section 24): the last good message's
        # arrival on the node clock, and a timer tick put off until just after its command
        self._odom_arrival: Optional[Time] = None
        self._tick_due = False
        self._drive_tick: Optional[DriveTick] = None
        self._zero_counts: Dict[str, int] = {}
        self._vel_published = False
        self._have_feedback = False
        self._yaw = 0.0
        self._status: Optional[str] = None
        self._last: Optional[TickResult] = None
        self._commanded = False               # a cmd_pose was published: hold at stop
        self._counts: Dict[str, int] = {k: 0 for k in (
            'ticks', 'tick_errors', 'world_errors', 'late_ticks', 'rejected_target_nonfinite',
            'rejected_target_range', 'rejected_target_quaternion', 'rejected_target_frame',
            'rejected_obstacles',
            'repaired_obstacles', 'rejected_chaser_pose',
            'rejected_target_no_fix', 'rejected_chaser_fix',
            # odometry (docs/design.md section 18.5)
            'rejected_odom_nonfinite', 'rejected_odom_range', 'rejected_odom_quaternion',
            'rejected_odom_frame', 'rejected_odom_future', 'zero_commands',
            # before the map (docs/design.md section 17)
            'obstacle_messages', 'waiting_ticks',
            # the laser scanner (docs/design.md section 21)
            'scans', 'scan_updates', *(f'rejected_scan_{k}' for k in SCAN_KINDS))}
        # waiting for the obstacles (docs/design.md section 17)
        self._started = self.get_clock().now()
        self._last_obstacle: Optional[Time] = None
        self._map_ready = False         # an obstacle set has come and been built
        self._timed_out = False         # obstacles_timeout passed before it did
        self._tick_times: List[float] = []
        self._warned: Dict[str, float] = {}
        self._last_tick_wall: Optional[float] = None
        self._last_markers = -math.inf
        self._world_shown = -1
        self._chaser_trail: deque = deque([self._pursuer.position], maxlen=TRAIL_LENGTH)
        self._target_trail: deque = deque(maxlen=TRAIL_LENGTH)
        # the target filter; its estimate is published, and aimed at with lead
        self._tracker = Tracker(p.measurement_noise, p.process_noise, p.gate, p.target_timeout)
        self._estimate_pub = self.create_publisher(Odometry, 'target/estimate',
                                                   qos.ESTIMATE_QOS)
        self._predicted_pub = self.create_publisher(Path, 'target/predicted', qos.PREDICTED_QOS)

        self._cmd_msg = PoseStamped()
        self._path_writer = conv.PathWriter()
        self._cmd_pub = self.create_publisher(PoseStamped, 'chaser/cmd_pose', qos.CMD_QOS)
        self._path_pub = self.create_publisher(Path, 'chaser/path', qos.PATH_QOS)
        # the body's velocity command (docs/design.md section 18.5)
        self._twist_type = TwistStamped if p.cmd_vel_stamped else Twist
        self._vel_pub = self.create_publisher(self._twist_type, 'cmd_vel', qos.CMD_VEL_QOS)
        self._status_pub = self.create_publisher(String, 'chase/status', qos.STATUS_QOS)
        self._diag_pub = self.create_publisher(DiagnosticArray, 'diagnostics',
                                               qos.DIAGNOSTICS_QOS)
        self._marker_pub = self.create_publisher(MarkerArray, 'chase/markers', qos.MARKERS_QOS)
        self._publish_params = make_params_publisher(self, p)
        # the viewers' topics (docs/design.md section 15)
        self._distance_pub = self.create_publisher(Float64, 'chase/distance', qos.DISTANCE_QOS)
        self._obstacle_markers = markers.ObstacleMarkerPublisher(
            self.create_publisher(MarkerArray, 'chase/obstacle_markers',
                                  qos.OBSTACLE_MARKERS_QOS),
            lambda: self.get_clock().now().to_msg(),
            lambda exc: self.get_logger().error(f'obstacle markers failed: {exc!r}'),
            window=self._window)
        self._obstacle_markers.show(p.frame_id, self._world.obstacles)
        if p.target_source == TargetSource.POSE:
            self.create_subscription(PoseStamped, 'target/pose', self._on_target,
                                     qos.TARGET_SUB_QOS)
        self._datum = gps.Datum(self, None, p.frame_id)
        if datum_of(p) is not None:
            self._datum.adopt(datum_of(p), 'datum_latitude, datum_longitude')
        elif self._map.geo is not None:
            self._datum.adopt(self._map.geo.frame, f'the centre of {p.map_file}')
        self._gps = gps.PlannerGps(self, self._datum, self._on_target_fix, self._reject_target,
                                   self._on_chaser_point, self._reject_chaser_fix,
                                   p.target_source == TargetSource.FIX, p.pose_feedback)
        # raw: a 100,000-point polygon decodes in a millisecond instead of a quarter second
        self._obstacle_sub = self.create_subscription(
            PolygonInstanceStamped, 'obstacles', self._on_obstacle, qos.obstacles_qos(),
            raw=True)
        if p.pose_feedback:
            self.create_subscription(PoseStamped, 'chaser/pose', self._on_chaser_pose,
                                     qos.CHASER_POSE_SUB_QOS)
        if p.odom_feedback:
            self.create_subscription(Odometry, 'odom', self._on_odom, qos.ODOM_SUB_QOS)
        # the laser scanner (docs/design.md section 21)
        self._scan: Optional[ScanInput] = None
        self._grid_pub = None
        if p.scan_obstacles:
            self._scan = ScanInput(p)
            if not p.odom_feedback:
                self._scan.add_pose(self._started.nanoseconds * 1e-9, *_pose(self._drive.state))
            self.create_subscription(LaserScan, 'scan', self._on_scan, qos.SCAN_SUB_QOS)
            if p.scan_publish_grid:
                self._grid_pub = self.create_publisher(OccupancyGrid, 'chase/local_grid',
                                                       qos.LOCAL_GRID_QOS)
        self._tick_timer = self.create_timer(1.0 / p.tick_rate, self._on_timer)
        self.create_timer(DIAGNOSTICS_PERIOD, self._publish_diagnostics)
        self._set_status(Status.WAITING_FOR_MAP.value if p.wait_for_obstacles
                         else Status.IDLE.value)
        self.get_logger().info(
            f'planning with {p.method} at {p.tick_rate:g} Hz, step {p.chaser_step:g} m, from '
            f'{p.start}, {map_size} map obstacle(s), frame {p.frame_id!r}, body {p.kinematics}')

    def _prepare_world(self, world: World, previous: Optional[World]) -> None:
        """On the World builder thread: the visibility graph of the World the method plans in."""
        # a body with a margin plans in a World grown by it, made on the tick (no graph here);
        # scanned Worlds change every few scans, and the tick must not wait for a graph to see
        # a wall the scan showed (docs/design.md section 26.1)
        p = self.params
        if (p.method == Method.VISIBILITY and plan_margin(self._drive.body) <= 0.0
                and not p.scan_obstacles):
            prepare_graph(world, previous)

    # --- state the tests and tools read ---------------------------------------------------

    @property
    def params(self) -> PlannerParams:
        """Return the current parameters."""
        return self._params.value

    @property
    def pursuer(self) -> Pursuer:
        """Return the core state machine this node drives."""
        return self._pursuer

    @property
    def drive(self) -> Drive:
        """Return the body: its state, trail and controller (docs/design.md section 18.5)."""
        return self._drive

    @property
    def last_drive(self) -> Optional[DriveTick]:
        """Return the last published velocity command and its zero reason (None before)."""
        return self._drive_tick

    @property
    def odom_stamp(self) -> Optional[Time]:
        """Return the stamp of the last good odometry message taken (None before one)."""
        return self._odom_stamp

    @property
    def world(self) -> World:
        """Return the obstacles as last built."""
        return self._world

    @property
    def counts(self) -> Dict[str, int]:
        """Return a copy of the counters (ticks, errors, rejected inputs)."""
        return dict(self._counts)

    @property
    def obstacle_ids(self) -> List[int]:
        """Return the ids of the obstacles received on the obstacles topic."""
        return list(self._ids)

    @property
    def sensed_target(self) -> Optional[SensedTarget]:
        """Return the last good target with its covariance (a fix's, in map-frame axes)."""
        return self._sensed

    @property
    def datum(self):
        """Return the map frame on the Earth (a LocalFrame), or None while unknown."""
        return self._datum.frame

    @property
    def status(self) -> Optional[str]:
        """Return the last published status word."""
        return self._status

    @property
    def last_result(self) -> Optional[TickResult]:
        """Return the last tick's result (None before the first tick)."""
        return self._last

    @property
    def map_ready(self) -> bool:
        """Return True once an obstacle set has come on ``obstacles`` and been built."""
        return self._map_ready

    @property
    def obstacles_timed_out(self) -> bool:
        """Return True when ``obstacles_timeout`` passed with no obstacle set (section 17)."""
        return self._timed_out

    # --- parameters -----------------------------------------------------------------------

    def _map_defaults(self, values: Dict[str, Any]) -> Dict[str, Any]:
        """Load ``map_file``; its scenario's chaser start is the default start."""
        self._map = load_map_param(values['map_file'], values['map_crs'], datum_of(values))
        scenario = self._map.scenario
        return {**chaser_defaults(scenario.chaser if scenario is not None else None),
                **wait_defaults(values['map_file'])}

    def _check_params(self, old: PlannerParams, new: PlannerParams) -> Optional[str]:
        if new.map_file != old.map_file:
            try:
                self._pending_map = (new.map_file, load_map_param(
                    new.map_file, new.map_crs, self._datum.frame))
            except ParamError as exc:
                return str(exc)
        return None

    def _on_params(self, old: PlannerParams, new: PlannerParams) -> None:
        if new.map_file != old.map_file:
            if self._pending_map is not None and self._pending_map[0] == new.map_file:
                data = self._pending_map[1]
            else:
                data = load_map_param(new.map_file, new.map_crs, self._datum.frame)
            self._pending_map = None
            if data.geo is not None:
                self._datum.adopt(data.geo.frame, f'the centre of {new.map_file}')
            self._builder.set_map(data.polygons())
        if new.robot_radius != old.robot_radius:
            self._builder.set_radius(new.robot_radius)
        if new.config != self._pursuer.config:
            self._pursuer.set_config(new.config)
        self._tracker.configure(new.measurement_noise, new.process_noise, new.gate,
                                new.target_timeout)
        if (new.body, new.chaser_speed, new.tick_rate) != (old.body, old.chaser_speed,
                                                           old.tick_rate):
            self._drive.configure(self._world, new.body, new.chaser_speed, new.tick_rate)
            if plan_margin(new.body) != plan_margin(old.body):
                self._pursuer.set_world(self._drive.plan_world(self._world))
        if new.tick_rate != old.tick_rate:
            self.destroy_timer(self._tick_timer)
            self._tick_timer = self.create_timer(1.0 / new.tick_rate, self._on_timer)
            self._last_tick_wall = None
            self._window.set_period(1.0 / new.tick_rate)
        self._publish_params(new)
        self.get_logger().info(f'parameters changed: {new}')

    # --- inputs ---------------------------------------------------------------------------

    def _on_target(self, msg: PoseStamped) -> None:
        try:
            point = conv.point_from_pose(msg, self.params.frame_id, 'target pose')
        except conv.BadInput as exc:
            self._reject_target(exc)
            return
        self._on_target_fix(SensedTarget(point))

    def _reject_target(self, exc: conv.BadInput) -> None:
        self._counts[f'rejected_target_{exc.kind}'] += 1
        now = time.monotonic()     # throttled per kind: one kind must not hide another
        if now - self._warned.get(exc.kind, -math.inf) >= 1.0:
            self._warned[exc.kind] = now
            self.get_logger().warning(f'{exc}; keeping the last good target')

    def _on_target_fix(self, sensed: SensedTarget) -> None:
        self._sensed = sensed
        self._target = sensed.position
        self._target_time = self.get_clock().now()
        cov = sensed.covariance   # a fix's covariance; None for a pose (measurement_noise)
        self._tracker.observe(sensed.position, self._target_time.nanoseconds * 1e-9,
                              None if cov is None else ((cov[0], cov[1]), (cov[2], cov[3])))

    def _on_chaser_point(self, point: Point) -> None:
        self._feedback = (point[0], point[1], None)
        self._have_feedback = True
        self._bad_feedback = ''

    def _reject_chaser_fix(self, exc: conv.BadInput) -> None:
        self._counts['rejected_chaser_fix'] += 1
        self._bad_feedback = 'bad_pose'
        self.get_logger().warning(str(exc), throttle_duration_sec=1.0)

    def _on_chaser_pose(self, msg: PoseStamped) -> None:
        try:
            x, y = conv.point_from_pose(msg, self.params.frame_id, 'chaser pose')
        except conv.BadInput as exc:
            self._counts['rejected_chaser_pose'] += 1
            self._bad_feedback = 'bad_pose'
            self.get_logger().warning(str(exc), throttle_duration_sec=1.0)
            return
        self._feedback = (x, y, None)
        self._have_feedback = True
        self._bad_feedback = ''

    def _on_odom(self, msg: Odometry) -> None:
        """Take the chaser's pose from odometry, placed in frame_id by ``odom_origin``."""
        p = self.params
        try:
            x, y, yaw, v, w, stamp = conv.odometry_checked(msg, p.odom_frame,
                                                           self.get_clock().now(),
                                                           p.odom_timeout)
        except conv.BadInput as exc:
            self._counts[f'rejected_odom_{exc.kind}'] += 1
            self._bad_feedback = 'bad_odom'
            self.get_logger().warning(f'{exc}; the command is zero until good odometry comes',
                                      throttle_duration_sec=1.0)
            return
        self._feedback = odom_to_frame(p.odom_origin, x, y, yaw)
        if self._scan is not None:
            self._scan.add_pose(stamp.nanoseconds * 1e-9, *self._feedback)
            self._take_held_scan()
        self._odom_stamp = stamp
        self._odom_twist = (v, w)
        self._have_feedback = True
        self._bad_feedback = ''
        self._drive_from_odom(stamp)

    def _drive_from_odom(self, stamp: Time) -> None:
        """
        Publish the command for the odometry just taken, then run a tick put off for it.

        docs/design.md section 24: the command follows the odometry at once, from the newest
        plan (``Drive.feedback`` decides which command, the zeros that hold included).
        """
        now = self.get_clock().now()
        self._odom_arrival = now
        try:
            self._drive.observe(*self._feedback)
            old = (now - stamp).nanoseconds * 1e-9 > self.params.odom_timeout
            d = self._drive.feedback(self._last, self._fresh_target(now),
                                     self.params.capture_radius, now.nanoseconds * 1e-9,
                                     'odom_timeout' if old else '')
            if d is not None:
                self._publish_vel(d, now.to_msg())
        except Exception as exc:  # noqa: B902  (a failing command must not stop the node)
            if not self.context.ok():
                return
            self._counts['tick_errors'] += 1
            self.get_logger().error(f'odometry command failed: {exc!r}',
                                    throttle_duration_sec=1.0)
            self._publish_vel(self._drive.zero('tick_error', now.nanoseconds * 1e-9),
                              now.to_msg())
        if self._tick_due:
            self._tick_due = False
            self._on_tick()

    def _on_obstacle(self, data: bytes) -> None:
        try:
            oid, points = conv.obstacle_points_from_cdr(data, self.params.frame_id)
        except conv.BadInput as exc:
            self._counts['rejected_obstacles'] += 1
            self.get_logger().warning(f'{exc}; keeping the last valid obstacle set')
            return
        self._counts['obstacle_messages'] += 1
        self._last_obstacle = self.get_clock().now()
        self._builder.apply(oid, points)  # checked, repaired and built off the tick path

    def _on_scan(self, msg: LaserScan) -> None:
        """Take a scan into the local grid; a changed grid goes to the World builder."""
        now = self.get_clock().now()
        self._take_scan(lambda: self._scan.take(msg, now.nanoseconds * 1e-9, self._target))

    def _take_held_scan(self) -> None:
        """Integrate the scan held for its pose, now that a pose has come."""
        self._take_scan(self._scan.take_held)

    def _take_scan(self, take: Callable[[], Any]) -> None:
        """Run ``take`` (a ScanInput call); a bad scan is dropped and counted, never raised."""
        try:
            result = take()
        except BadScan as exc:
            self._drop_scan(exc)
            return
        except (ValueError, TypeError, OverflowError) as exc:   # never a traceback
            self._drop_scan(BadScan('error', f'scan not usable: {exc!r}; dropped'))
            return
        if result is not None:          # None: held for the odometry of its time
            self._took_scan(result, self.get_clock().now())

    def _took_scan(self, result: Any, now: Time) -> None:
        """Count an integrated scan; a changed grid goes to the World builder."""
        scan = self._scan
        self._counts['scans'] += 1
        snap = scan.snapshot              # the grid after this scan (a copy)
        if result.changed:
            self._counts['scan_updates'] += 1
            self._builder.set_scan(snap.grid)   # converted and built off the tick
        if self._grid_pub is not None:       # stamped with the scan it is the grid after
            self._grid_pub.publish(grid_msg(snap.grid, self.params.frame_id, snap.stamp))

    def _drop_scan(self, exc: BadScan) -> None:
        """Count a dropped scan by kind; warn at most once a second per kind."""
        self._counts[f'rejected_scan_{exc.kind}'] += 1
        now_wall = time.monotonic()     # throttled per kind, as bad targets are
        key = f'scan_{exc.kind}'
        if now_wall - self._warned.get(key, -math.inf) >= 1.0:
            self._warned[key] = now_wall
            self.get_logger().warning(str(exc))

    @property
    def scan_input(self) -> Optional[ScanInput]:
        """Return the laser scanner's input and its local grid (None without scan_obstacles)."""
        return self._scan

    def _fresh_target(self, now: Time) -> Optional[Point]:
        if self._target is None or self._target_time is None:
            return None
        age = (now - self._target_time).nanoseconds * 1e-9 if now >= self._target_time else 0.0
        return self._target if age <= self.params.target_timeout else None

    # --- the tick -------------------------------------------------------------------------

    def _update_world(self) -> None:
        """Swap in the World the builder finished, and report what the updates did."""
        counter = {'rejected': 'rejected_obstacles', 'repaired': 'repaired_obstacles',
                   'world_error': 'world_errors'}
        for update in self._builder.take():
            for event in update.events:
                self._counts[counter[event.kind]] += 1
                event.log(self.get_logger())
            self._ids = update.ids
            if update.world is not None:
                self._pursuer.set_world(self._drive.plan_world(update.world))
                self._drive.set_world(update.world)
                self._world = update.world
                self._world_version += 1
                self._obstacle_markers.show(self.params.frame_id, update.world.obstacles)

    @property
    def obstacles_settled(self) -> bool:
        """Return True when every obstacle update received is in the World it plans with."""
        return self._builder.idle

    def destroy_node(self) -> None:
        """Stop the World builder, then destroy the node."""
        builder = getattr(self, '_builder', None)
        if builder is not None:
            builder.close()
        shown = getattr(self, '_obstacle_markers', None)
        if shown is not None:
            shown.close()
        super().destroy_node()

    def _on_timer(self) -> None:
        """
        Tick now, or just after the next odometry's command while odometry flows.

        With ``odom_feedback`` a tick that would start while odometry comes at least once a
        period is put off until the next odometry message's command is out (at most one
        period: the next timer runs it), so that a new odometry message does not wait for a
        tick's planning (docs/design.md section 24).
        """
        p = self.params
        arrival = self._odom_arrival
        if p.odom_feedback and not self._tick_due and arrival is not None and (
                (self.get_clock().now() - arrival).nanoseconds * 1e-9 < 1.0 / p.tick_rate):
            self._tick_due = True
            return
        self._tick_due = False
        self._on_tick()

    def _on_tick(self) -> None:
        start = time.perf_counter()
        if self._last_tick_wall is not None and (
                start - self._last_tick_wall > LATE_FACTOR / self.params.tick_rate):
            self._counts['late_ticks'] += 1
        self._last_tick_wall = start
        now = self.get_clock().now()
        stamp = now.to_msg()
        p = self.params
        if (p.pose_feedback or p.odom_feedback) and not self._have_feedback:
            what = ' or '.join(t for t, on in (('chaser/pose', p.pose_feedback),
                                               ('odom', p.odom_feedback)) if on)
            self.get_logger().info(f'waiting for {what} before planning',
                                   throttle_duration_sec=5.0)
            self._publish_vel(self._drive.zero('no_odom' if p.odom_feedback else 'no_pose',
                                               now.nanoseconds * 1e-9), stamp)
            return
        self._counts['ticks'] += 1
        try:
            self._update_world()
            if self._feedback is not None:
                (x, y, yaw), self._feedback = self._feedback, None
                if self._drive.holonomic:
                    self._pursuer.set_position((x, y))
                self._drive.observe(x, y, yaw)
            if self._scan is not None and not p.odom_feedback:
                self._scan.add_pose(now.nanoseconds * 1e-9, *_pose(self._drive.state))
            target = self._fresh_target(now)
            estimate = self._tracker.at(now.nanoseconds * 1e-9) if target is not None else None
            unsafe = self._unsafe_input(now)
            if unsafe:
                # docs/design.md section 18.5: the body's pose is not known: zero, and hold
                self._publish_hold(stamp)
                self._publish_vel(self._drive.zero(unsafe, now.nanoseconds * 1e-9), stamp)
            elif self._waiting(now):
                # docs/design.md section 17: no move before the obstacles are known
                self._counts['waiting_ticks'] += 1
                self._publish(self._pursuer.wait(target), now, target)
            elif self._drive.wants_plan(self._last):
                r = self._pursuer.tick(target, estimate)
                self._drive.planned(r)
                self._publish(r, now, target)
            else:            # the body is a lookahead behind its trail: the plan waits for it
                self._publish(self._last, now, target)
            self._publish_estimate(estimate, stamp)
            if self._scan is not None and not p.odom_feedback:
                # where the command puts the chaser by the next tick (section 21.2)
                self._scan.add_pose(now.nanoseconds * 1e-9 + 1.0 / p.tick_rate,
                                    *_pose(self._drive.state))
                self._take_held_scan()
        except Exception as exc:  # noqa: B902  (a failing tick must not stop the node)
            if not self.context.ok():
                return       # shutting down (Ctrl-C during the tick): nothing to publish to
            self._counts['tick_errors'] += 1
            self.get_logger().error(f'tick failed, holding position: {exc!r}',
                                    throttle_duration_sec=1.0)
            self._publish_hold(stamp)
            self._publish_vel(self._drive.zero('tick_error', now.nanoseconds * 1e-9), stamp)
        self._tick_times.append(time.perf_counter() - start)
        self._window.done(start)

    def _unsafe_input(self, now: Time) -> str:
        """Return why the body's pose cannot be trusted this tick ('' when it can)."""
        p = self.params
        if self._bad_feedback:
            return self._bad_feedback
        if p.odom_feedback and self._odom_stamp is not None and (
                (now - self._odom_stamp).nanoseconds * 1e-9 > p.odom_timeout):
            return 'odom_timeout'
        return ''

    def _publish_vel(self, d: DriveTick, stamp) -> None:
        """Publish ``cmd_vel`` (docs/design.md section 18.5) and count a zero command."""
        self._drive_tick = d
        if d.zero_reason:
            self._counts['zero_commands'] += 1
            self._zero_counts[d.zero_reason] = self._zero_counts.get(d.zero_reason, 0) + 1
        c = d.command
        msg = conv.fill_twist(self._twist_type(), c.v, c.vy, c.w)
        if self._twist_type is TwistStamped:
            msg.header.stamp = stamp
            holonomic_map = self._drive.holonomic and not self._drive.heading_known
            msg.header.frame_id = self.params.frame_id if holonomic_map else conv.BASE_FRAME
        self._vel_pub.publish(msg)
        self._vel_published = True

    def _waiting_words(self) -> str:
        p = self.params
        until = (f'at most {p.obstacles_timeout:g} s (obstacles_timeout)'
                 if p.obstacles_timeout > 0 else 'as long as it takes (obstacles_timeout 0)')
        return (f'waiting for the obstacles on {self._obstacle_sub.topic_name} before moving, '
                f'{until}; set wait_for_obstacles false to plan without them')

    def _waiting(self, now: Time) -> bool:
        """
        Return True while the chaser must hold for its obstacles (docs/design.md section 17).

        The set has come once an obstacle message has been received, none for
        ``OBSTACLES_QUIET`` s, and every one received is in the World planned with (the
        builder is idle after this tick's swap). Until then, and unless ``obstacles_timeout``
        has passed, a planner with ``wait_for_obstacles`` waits.
        """
        p = self.params
        waited = (now - self._started).nanoseconds * 1e-9 if now >= self._started else 0.0
        last = self._last_obstacle
        quiet = last is not None and now >= last and (
            now - last).nanoseconds * 1e-9 >= OBSTACLES_QUIET
        scanned = self._scan is not None and self._scan.scans > 0   # section 21: a scan is a set
        if not self._map_ready and self._builder.idle and (quiet or scanned):
            self._map_ready = True
            late = ' (after obstacles_timeout)' if self._timed_out else ''
            self._timed_out = False
            self.get_logger().info(
                f'obstacle set received and built{late}: {len(self._world.obstacles)} '
                f'obstacle(s) from {self._counts["obstacle_messages"]} message(s), '
                f'{waited:.1f} s after start')
        if self._map_ready or not p.wait_for_obstacles or self._timed_out:
            return False
        if 0.0 < p.obstacles_timeout <= waited:
            self._timed_out = True
            self.get_logger().warning(
                f'no obstacle set on {self._obstacle_sub.topic_name} after {waited:.1f} s '
                f'(obstacles_timeout {p.obstacles_timeout:g} s): planning with the '
                f'{len(self._world.obstacles)} obstacle(s) there are')
            return False
        self.get_logger().info(self._waiting_words(), throttle_duration_sec=WAITING_LOG_PERIOD)
        return True

    def _publish_hold(self, stamp) -> None:
        c = self._pursuer.position
        frame = self.params.frame_id
        self._commanded = True
        try:
            self._cmd_pub.publish(conv.fill_pose_stamped(PoseStamped(), c, self._yaw, frame,
                                                         stamp))
            self._gps.publish_cmd(c, stamp, frame)
            self._path_pub.publish(conv.path_msg([c], frame, stamp, self._yaw))
        except Exception as exc:  # noqa: B902  (the node keeps running whatever happens)
            self.get_logger().error(f'cannot publish the holding command: {exc!r}',
                                    throttle_duration_sec=1.0)

    def hold_at_stop(self, timeout: float = HOLD_ACK_TIMEOUT) -> bool:
        """
        Publish one hold at shutdown: the chaser's position, and a zero ``cmd_vel``.

        The position only once a command has been published (a planner that never commanded,
        e.g. waiting for ``chaser/pose``, has no position to hold); the zero ``cmd_vel`` once
        any ``cmd_vel`` was published (docs/design.md section 18.5). Waits up to ``timeout``
        seconds for the reliable subscribers of ``chaser/cmd_pose`` and of ``cmd_vel`` to
        acknowledge them.

        :param timeout: bound of the wait for acknowledgements, seconds
        :return: True when a hold was published
        """
        if not self._commanded and not self._vel_published:
            return False
        now = self.get_clock().now()
        stamp = now.to_msg()
        if self._commanded:
            self._publish_hold(stamp)
        self._publish_vel(self._drive.zero('shutdown', now.nanoseconds * 1e-9), stamp)
        if self._commanded:
            self._cmd_pub.wait_for_all_acked(Duration(seconds=timeout))
        self._vel_pub.wait_for_all_acked(Duration(seconds=timeout))
        return True

    def _publish(self, r: TickResult, now: Time, target: Optional[Point] = None) -> None:
        frame = self.params.frame_id
        stamp = now.to_msg()
        self._log_exit(self._last, r)
        self._last = r
        # with odometry the commands follow it; the tick sends one only when none came for a
        # tick (docs/design.md section 24)
        t = now.nanoseconds * 1e-9
        eps = self.params.capture_radius
        d = self._drive.tick(r, target, eps, t, send=not self.params.odom_feedback
                             or self._drive.tick_sends(t))
        if d is not None:
            self._publish_vel(d, stamp)
        status = d.status if d is not None else self._drive.status_of(r, target, eps)
        self._commanded = True
        self._yaw = conv.heading(r.moved, self._yaw)
        self._cmd_pub.publish(conv.fill_pose_stamped(self._cmd_msg, r.position, self._yaw, frame,
                                                     stamp))
        self._gps.publish_cmd(r.position, stamp, frame)
        if self._path_pub.get_subscription_count() > 0:  # only viewers and recorders need it
            self._path_pub.publish(self._path_writer.write(r.path, frame, stamp, self._yaw))
        self._set_status(str(status if status is not None else r.status))
        if r.target is not None and self._distance_pub.get_subscription_count() > 0:
            self._distance_pub.publish(Float64(data=math.dist(r.position, r.target)))
        if len(r.moved) > 1:
            self._chaser_trail.append(r.position)
        if r.target is not None and (not self._target_trail
                                     or self._target_trail[-1] != r.target):
            self._target_trail.append(r.target)
        self._publish_markers(r, stamp)

    def _log_exit(self, before: Optional[TickResult], r: TickResult) -> None:
        """Say when the chaser starts and ends leaving an obstacle (docs/design.md rule 1c)."""
        was = before is not None and 'chaser_in_obstacle' in before.flags
        now = 'chaser_in_obstacle' in r.flags
        if now and not was and r.aim is not None:
            c = r.moved[0]
            self.get_logger().warning(
                f'the chaser at ({c[0]:.3f}, {c[1]:.3f}) is inside an obstacle '
                f'({math.dist(c, r.aim):.3f} m deep): leaving by the shortest way out, towards '
                f'({r.aim[0]:.3f}, {r.aim[1]:.3f}), at most {self.params.chaser_step:g} m a tick')
        elif was and not now:
            self.get_logger().info(f'the chaser is out of the obstacle '
                                   f'({self._pursuer.exits} exit(s) so far)')

    def _publish_estimate(self, estimate, stamp) -> None:
        """Publish the target filter's estimate and predicted track (docs/design.md section 13)."""
        if estimate is None:
            return
        frame = self.params.frame_id
        self._estimate_pub.publish(estimate_msgs.odometry_msg(estimate, frame, stamp))
        if self._predicted_pub.get_subscription_count() > 0:
            self._predicted_pub.publish(estimate_msgs.predicted_path_msg(
                estimate, self.params.intercept_horizon, frame, stamp))

    def _set_status(self, word: str) -> None:
        if word != self._status:
            self._status = word
            self._status_pub.publish(conv.status_msg(word))
            self.get_logger().info(f'status {word}')

    def _publish_markers(self, r: TickResult, stamp) -> None:
        now = time.monotonic()
        if now - self._last_markers < 1.0 / MARKER_RATE:
            return
        if self._marker_pub.get_subscription_count() == 0:
            self._world_shown = -1
            return
        self._last_markers = now
        obstacles = None
        if self._world_shown != self._world_version:
            obstacles, self._world_shown = self._world.obstacles, self._world_version
        arr = conv.markers_msg(
            self.params.frame_id, stamp, obstacles, r.position, r.target,
            list(self._chaser_trail), list(self._target_trail), self.params.capture_radius)
        gap = '' if r.target is None else f'  {math.dist(r.position, r.target):.2f} m'
        arr.markers.append(markers.status_marker(self.params.frame_id, stamp, r.position,
                                                 f'{r.status}{gap}'))
        self._marker_pub.publish(arr)

    def _publish_diagnostics(self) -> None:
        times, self._tick_times = self._tick_times, []
        r = self._last
        status = self._status or Status.IDLE.value
        level = DiagnosticStatus.OK
        flags = r.flags if r is not None else ()
        inside = 'chaser_in_obstacle' in flags
        if status in (Status.UNREACHABLE.value, Status.TARGET_LOST.value,
                      Status.WAITING_FOR_MAP.value) or inside or (
                r is not None and r.target_in_obstacle) or (
                'grid_no_path' in flags or 'no_path' in flags) or self._timed_out:
            level = DiagnosticStatus.WARN
        d = self._drive_tick
        zero = d.zero_reason if d is not None else ''
        if zero in WARN_ZERO_REASONS:
            level = DiagnosticStatus.WARN
        values = {
            'method': self.params.method,
            'status': status,
            'pendulum_locked': bool(r is not None and r.pendulum_locked),
            'target_in_obstacle': bool(r is not None and r.target_in_obstacle),
            'chaser_in_obstacle': inside,
            'grid_no_path': 'grid_no_path' in flags,
            'no_path': 'no_path' in flags,
            'obstacles': len(self._world.obstacles),
            'obstacle_vertices': vertex_count(self._world.obstacles),
            'chaser_step': self.params.chaser_step,
            # interception: which aim the last tick used, and the target filter's refusals
            'intercept': self.params.intercept,
            'aim_kind': r.aim_kind if r is not None else 'target',
            'aim': (f'{r.aim[0]:.3f},{r.aim[1]:.3f}' if r is not None and r.aim is not None
                    else ''),
            'target_gated': self._tracker.gated,
            # before the map (docs/design.md section 17), leaving an obstacle (docs/design.md
            # rule 1c)
            'waiting_for_obstacles': status == Status.WAITING_FOR_MAP.value,
            'obstacles_received': self._map_ready,
            'obstacles_timed_out': self._timed_out,
            'chaser_exits': self._pursuer.exits,
            'chaser_exit_ticks': self._pursuer.exit_ticks,
            # the body and cmd_vel (docs/design.md section 18.5)
            'kinematics': self.params.kinematics,
            'cmd_vel_zero_reason': zero,
            'cmd_vel_zero': bool(d is not None and d.command.is_zero),
            'cmd_vel_mode': d.mode if d is not None else '',
            'cmd_vel': (','.join(f'{v:.4f}' for v in d.command.as_list()) if d is not None
                        else ''),
            'cmd_vel_stops': self._drive.stops,
            'odom_age': (f'{(self.get_clock().now() - self._odom_stamp).nanoseconds * 1e-9:.3f}'
                         if self._odom_stamp is not None else ''),
            'odom_speed': f'{self._odom_twist[0]:.4f},{self._odom_twist[1]:.4f}',
            # the laser scanner (docs/design.md section 21): a World of what was seen
            'scan_obstacles': self._scan is not None,
            'world_partial': self._scan is not None and not self.params.map_file,
            'unreachable_as_seen': status == Status.UNREACHABLE.value and self._scan is not None,
            'scan_cells': (int((self._scan.grid.data >= 65).sum()) if self._scan is not None
                           else 0),
        }
        values.update({f'zero_commands_{k}': n for k, n in sorted(self._zero_counts.items())})
        values.update(self._counts)
        if times:
            values['tick_time_mean_ms'] = 1e3 * sum(times) / len(times)
            values['tick_time_max_ms'] = 1e3 * max(times)
        self._diag_pub.publish(conv.diagnostics_msg(
            f'{self.get_fully_qualified_name()}: planner', level, status, values,
            self.get_clock().now().to_msg()))


def main(args: Optional[List[str]] = None) -> int:
    """
    Run the planner node until shut down; exit code 2 for a bad parameter.

    It spins with the EventsExecutor: ``rclpy.spin``'s executor rebuilds its wait set every
    wake-up and misses more ticks at every rate from 500 Hz on (docs/design.md section 14.6,
    ``chase bench --fleet``). Stopped by SIGINT or SIGTERM, its last command is a hold and a
    zero ``cmd_vel`` (docs/design.md sections 16 and 18.5).
    """
    return spin_node(PlannerNode, 'planner', args, events=True,
                     on_stop=lambda node, executor: node.hold_at_stop())


if __name__ == '__main__':
    sys.exit(main())
