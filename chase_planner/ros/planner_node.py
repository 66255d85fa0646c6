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
"""

from collections import deque
import math
import sys
import time
from typing import Any, Dict, List, Optional, Tuple

from chase_planner.core.estimate import Tracker
from chase_planner.core.geo import SensedTarget
from chase_planner.core.geometry import Point
from chase_planner.core.grid import vertex_count
from chase_planner.core.obstacles import ObstacleStore
from chase_planner.core.params import (chaser_defaults, PLANNER_SPECS, PlannerParams, TargetSource,
                                       wait_defaults)
from chase_planner.core.pursuit import Pursuer, Status, TickResult
from chase_planner.core.world import World
from chase_planner.io.maps import MapData
from chase_planner.ros import conversions as conv
from chase_planner.ros import estimate_msgs, gps, markers, qos
from chase_planner.ros.params import (datum_of, load_map_param, ParamError,
                                      ParameterSet)
from chase_planner.ros.params_topic import make_params_publisher
from chase_planner.ros.spin import spin_node
from chase_planner.ros.world_builder import WorldBuilder
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PolygonInstanceStamped, PoseStamped
from nav_msgs.msg import Odometry, Path
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.time import Time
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
            try:
                self._pursuer = Pursuer(self._world, p.config, start=p.start)
            except ValueError as exc:
                raise ParamError(f"parameters 'start_x', 'start_y' = {p.start}: {exc}") from None
        except BaseException:
            self.destroy_node()
            raise
        self._builder = WorldBuilder(store, p.robot_radius)
        self._pending_map: Optional[Tuple[str, MapData]] = None
        self._target: Optional[Point] = None
        self._sensed: Optional[SensedTarget] = None
        self._target_time: Optional[Time] = None
        self._feedback: Optional[Point] = None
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
            # before the map (docs/design.md section 17)
            'obstacle_messages', 'waiting_ticks')}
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
            lambda exc: self.get_logger().error(f'obstacle markers failed: {exc!r}'))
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
        self._tick_timer = self.create_timer(1.0 / p.tick_rate, self._on_tick)
        self.create_timer(DIAGNOSTICS_PERIOD, self._publish_diagnostics)
        self._set_status(Status.WAITING_FOR_MAP.value if p.wait_for_obstacles
                         else Status.IDLE.value)
        self.get_logger().info(
            f'planning with {p.method} at {p.tick_rate:g} Hz, step {p.chaser_step:g} m, from '
            f'{p.start}, {map_size} map obstacle(s), frame {p.frame_id!r}')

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
        if new.tick_rate != old.tick_rate:
            self.destroy_timer(self._tick_timer)
            self._tick_timer = self.create_timer(1.0 / new.tick_rate, self._on_tick)
            self._last_tick_wall = None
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
        self._feedback = point
        self._have_feedback = True

    def _reject_chaser_fix(self, exc: conv.BadInput) -> None:
        self._counts['rejected_chaser_fix'] += 1
        self.get_logger().warning(str(exc), throttle_duration_sec=1.0)

    def _on_chaser_pose(self, msg: PoseStamped) -> None:
        try:
            self._feedback = conv.point_from_pose(msg, self.params.frame_id, 'chaser pose')
        except conv.BadInput as exc:
            self._counts['rejected_chaser_pose'] += 1
            self.get_logger().warning(str(exc), throttle_duration_sec=1.0)
            return
        self._have_feedback = True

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
                self._pursuer.set_world(update.world)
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

    def _on_tick(self) -> None:
        start = time.perf_counter()
        if self._last_tick_wall is not None and (
                start - self._last_tick_wall > LATE_FACTOR / self.params.tick_rate):
            self._counts['late_ticks'] += 1
        self._last_tick_wall = start
        now = self.get_clock().now()
        stamp = now.to_msg()
        if self.params.pose_feedback and not self._have_feedback:
            self.get_logger().info('waiting for chaser/pose before planning',
                                   throttle_duration_sec=5.0)
            return
        self._counts['ticks'] += 1
        try:
            self._update_world()
            if self._feedback is not None:
                feedback, self._feedback = self._feedback, None
                self._pursuer.set_position(feedback)
            target = self._fresh_target(now)
            estimate = self._tracker.at(now.nanoseconds * 1e-9) if target is not None else None
            if self._waiting(now):
                # docs/design.md section 17: no move before the obstacles are known
                self._counts['waiting_ticks'] += 1
                self._publish(self._pursuer.wait(target), stamp)
            else:
                self._publish(self._pursuer.tick(target, estimate), stamp)
            self._publish_estimate(estimate, stamp)
        except Exception as exc:  # noqa: B902  (a failing tick must not stop the node)
            if not self.context.ok():
                return       # shutting down (Ctrl-C during the tick): nothing to publish to
            self._counts['tick_errors'] += 1
            self.get_logger().error(f'tick failed, holding position: {exc!r}',
                                    throttle_duration_sec=1.0)
            self._publish_hold(stamp)
        self._tick_times.append(time.perf_counter() - start)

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
        if not self._map_ready and last is not None and self._builder.idle and now >= last and (
                now - last).nanoseconds * 1e-9 >= OBSTACLES_QUIET:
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
        Publish one hold at shutdown: the chaser's position as its last command.

        Only once a command has been published (a planner that never commanded, e.g. waiting
        for ``chaser/pose``, has no position to hold). Waits up to ``timeout`` seconds for the
        reliable subscribers of ``chaser/cmd_pose`` to acknowledge it.

        :param timeout: bound of the wait for acknowledgements, seconds
        :return: True when a hold was published
        """
        if not self._commanded:
            return False
        self._publish_hold(self.get_clock().now().to_msg())
        self._cmd_pub.wait_for_all_acked(Duration(seconds=timeout))
        return True

    def _publish(self, r: TickResult, stamp) -> None:
        frame = self.params.frame_id
        self._log_exit(self._last, r)
        self._last = r
        self._commanded = True
        self._yaw = conv.heading(r.moved, self._yaw)
        self._cmd_pub.publish(conv.fill_pose_stamped(self._cmd_msg, r.position, self._yaw, frame,
                                                     stamp))
        self._gps.publish_cmd(r.position, stamp, frame)
        if self._path_pub.get_subscription_count() > 0:  # only viewers and recorders need it
            self._path_pub.publish(self._path_writer.write(r.path, frame, stamp, self._yaw))
        self._set_status(str(r.status))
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
        }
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
    ``chase bench --fleet``). Stopped by SIGINT or SIGTERM, its last command is a hold
    (docs/design.md section 16).
    """
    return spin_node(PlannerNode, 'planner', args, events=True,
                     on_stop=lambda node, executor: node.hold_at_stop())


if __name__ == '__main__':
    sys.exit(main())
