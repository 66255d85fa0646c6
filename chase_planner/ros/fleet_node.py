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
The fleet node: N chasers (and optionally the M targets) in one process, ticked by one timer.

A thin node around :class:`chase_planner.core.fleet.Fleet` (docs/design.md section 14): every
robot has its own namespace, ``chaser_<k>/`` with the planner's ``chaser/cmd_pose``,
``chaser/path`` and ``chase/status``, ``target_<j>/`` with the emulator's ``target/pose``;
``fleet/assignment`` (std_msgs/Int32MultiArray, latched) carries who chases whom. One timer
ticks every chaser (and moves every emulated target), so a chaser costs what the core's tick
costs, not a timer and callbacks of its own. Across processes one fleet node has the role
``assigner`` and assigns every chaser of the fleet (the others heard on their cmd_pose); the
``member`` nodes follow its assignment, so a target never has two owners. Heartbeats keep it
safe when a process dies (docs/design.md section 14.8): the assigner declares a chaser it has
not heard on its cmd_pose for ``heartbeat_timeout`` lost and reassigns its target; it republishes
its assignment at least every tenth of that, and a member that has heard none for half of it
holds every chaser. With ``odom_feedback`` (diff_drive, ackermann) each chaser's body takes its
pose from ``chaser_<k>/odom`` as the planner's does (docs/design.md section 24).
"""

import sys
import time
from typing import Dict, List, Optional, Sequence

from chase_planner.core.drive import Drive, odom_to_frame
from chase_planner.core.fleet import Fleet, FleetAssigner, Heartbeats, spread_starts, step_target
from chase_planner.core.geometry import Point
from chase_planner.core.kinematics import plan_margin
from chase_planner.core.motions import make_motion
from chase_planner.core.params import FLEET_SPECS, FleetParams, Spare, TRACK_MOTION
from chase_planner.core.pursuit import TickResult
from chase_planner.core.status import Status
from chase_planner.core.target import Motion
from chase_planner.core.world import World
from chase_planner.io.tracks import track_motions, TrackError
from chase_planner.ros import conversions as conv
from chase_planner.ros import qos
from chase_planner.ros.params import load_map_param, ParamError, ParameterSet
from chase_planner.ros.spin import spin_node
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry, Path
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from rclpy.time import Time
from std_msgs.msg import Int32MultiArray, MultiArrayDimension, String

__all__ = ['assignment_msg', 'assignment_of', 'FleetNode', 'main']

#: the assignment topic (relative: a namespace moves the whole fleet)
ASSIGNMENT_TOPIC = 'fleet/assignment'
#: latched like chase/status, so a late member gets the current assignment
ASSIGNMENT_QOS = qos.STATUS_QOS
#: every fleet process's captures: the target indices its chasers captured (latched, each
#: publisher's newest list reaches a late subscriber)
CAPTURED_TOPIC = 'fleet/captured'
#: a tick that comes later than this many periods after the previous one counts as late
LATE_FACTOR = 1.5
#: the kinds of odometry dropped (``rejected_odom_<kind>``, as the planner's)
ODOM_KINDS = ('nonfinite', 'range', 'quaternion', 'frame', 'future')
#: the assigner republishes an unchanged assignment (its heartbeat) after this fraction of
#: heartbeat_timeout; a member holds after half of heartbeat_timeout without one
HEARTBEAT_FRACTION = 0.1
#: diagnostics period, s
DIAGNOSTICS_PERIOD = 1.0


def _quiet() -> PublisherEventCallbacks:
    """
    Return event callbacks that create no event handler.

    rclpy gives every publisher an incompatible-QoS handler by default, a waitable that the
    executor adds to its wait set on every spin; with four publishers per robot they, not the
    core, were most of a 200-chaser tick. The per-robot publishers go without.
    """
    return PublisherEventCallbacks(use_default_callbacks=False)


def assignment_msg(chased: Sequence[Optional[int]],
                   owned: Sequence[Optional[int]]) -> Int32MultiArray:
    """
    Return the assignment as a 2 x K Int32MultiArray: row 0 chased, row 1 owned (-1: none).

    Chaser k is the fleet's k-th (namespace ``chaser_<k>``). Row 1 is one-to-one; row 0 may
    name a target twice when a spare chaser joins a chase (``spare`` = join).
    """
    k = len(chased)
    msg = Int32MultiArray()
    msg.layout.dim = [MultiArrayDimension(label='row', size=2, stride=2 * k),
                      MultiArrayDimension(label='chaser', size=k, stride=k)]
    msg.data = [-1 if j is None else int(j) for j in list(chased) + list(owned)]
    return msg


def assignment_of(msg: Int32MultiArray):
    """Return (chased, owned) of an assignment message; raises ValueError when malformed."""
    data = list(msg.data)
    if len(data) % 2:
        raise ValueError(f'an assignment of {len(data)} values is not two rows')
    k = len(data) // 2
    rows = [tuple(None if v < 0 else int(v) for v in data[r * k:(r + 1) * k]) for r in (0, 1)]
    return rows[0], rows[1]


class FleetNode(Node):
    """
    Host ``chasers`` chasers and, with ``emulate_targets``, the fleet's ``targets`` targets.

    :param node_name: node name
    :param kwargs: passed to :class:`rclpy.node.Node`
    :raises ParamError: a parameter value (or the map file) cannot be used
    """

    def _tracks(self, p: FleetParams, world: World) -> List[Motion]:
        """Return the targets replaying ``track_file``, target j from j / targets of it."""
        try:
            motions, _, _ = track_motions(p.track_file, None, 1.0 / p.tick_rate,
                                          p.track_time_scale, p.track_start_offset,
                                          p.track_end, world, p.targets)
        except TrackError as exc:
            raise ParamError(f"parameter 'track_file' = {p.track_file!r}: {exc}") from None
        return list(motions)

    def __init__(self, node_name: str = 'fleet', **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        try:
            self._params = ParameterSet(self, FLEET_SPECS, FleetParams,
                                        check=self._check_params, on_change=self._on_params)
            p = self._params.value
            polys = load_map_param(p.map_file).polygons()
            self._world = World(polys, p.robot_radius)
            raw = World(polys)
            try:
                given = [(p.chaser_starts[i], p.chaser_starts[i + 1])
                         for i in range(0, len(p.chaser_starts), 2)]
                starts = spread_starts(self._world, given, p.chasers, p.bounds,
                                       p.seed + p.first_chaser, 2.0 * p.robot_radius)
                # every chaser's body (docs/design.md section 18.8): holonomic moves as
                # planned; a diff_drive or ackermann body follows its point chaser's trail
                self._drives = [Drive(self._world, p.body, p.chaser_speed, p.tick_rate, q)
                                for q in starts]
                self._fleet = Fleet(self._drives[0].plan_world(self._world), p.config, starts,
                                    p.robot_radius, p.assign_margin, Spare(p.spare),
                                    p.assign_every)
                self._motions: List[Motion] = []
                if p.emulate_targets:
                    tgiven = [(p.target_starts[i], p.target_starts[i + 1])
                              for i in range(0, len(p.target_starts), 2)]
                    if p.motion == TRACK_MOTION:   # docs/design.md section 19
                        self._motions = self._tracks(p, raw)
                    else:
                        where = spread_starts(raw, tgiven, p.targets, p.bounds,
                                              p.seed + 1000000)
                        self._motions = [make_motion(p.motion, q, p.max_step, raw, p.bounds,
                                                     p.seed + j) for j, q in enumerate(where)]
            except ParamError:
                raise
            except ValueError as exc:
                raise ParamError(f"parameters 'chaser_starts', 'target_starts', 'bounds': "
                                 f'{exc}') from None
        except BaseException:
            self.destroy_node()
            raise
        self._size = max(p.fleet_chasers, p.first_chaser + p.chasers)
        self._own = list(range(p.first_chaser, p.first_chaser + p.chasers))
        # a new assigner with chasers in other processes decides first heartbeat_timeout after
        # its start: by then every member has heard its empty assignment or holds (half of
        # it), and every live chaser has been heard (docs/design.md section 14.8)
        remote = self._size > len(self._own)
        self._has_members = remote
        self._assigner = (FleetAssigner(p.assign_margin, Spare(p.spare), p.assign_every,
                                        lost_after=p.heartbeat_timeout,
                                        wait=p.heartbeat_timeout if remote else 0.0)
                          if p.role == 'assigner' else None)
        #: a member's lease: the assigner's assignment heard within half of heartbeat_timeout
        self._lease = Heartbeats(0.5 * p.heartbeat_timeout)
        self._published_at: Optional[float] = None
        self._chased: List[Optional[int]] = [None] * self._size
        self._owned: List[Optional[int]] = [None] * self._size
        self._given: Optional[List[Optional[int]]] = None       # a member's rows
        self._remote: Dict[int, Point] = {}
        self._targets: List[Optional[Point]] = [None] * p.targets
        self._target_time: List[Optional[Time]] = [None] * p.targets
        self._captured = [False] * p.targets
        self._status: List[Optional[str]] = [None] * p.chasers
        self._yaw = [0.0] * p.chasers
        self._target_yaw = [0.0] * p.targets
        self._last: List[Optional[TickResult]] = [None] * p.chasers
        self._body_target: List[Optional[int]] = [None] * p.chasers
        self.counts = {'ticks': 0, 'late_ticks': 0, 'tick_errors': 0, 'reassignments': 0,
                       'rejected_targets': 0, 'rejected_assignments': 0, 'lost_chasers': 0,
                       'rejoined_chasers': 0, 'assigner_silences': 0,
                       **{f'rejected_odom_{k}': 0 for k in ODOM_KINDS}}
        # each chaser's odometry (docs/design.md section 24): the newest good pose not yet
        # taken, the last good one's stamp, and a bad one since ('bad_odom')
        self._odom_pose: List[Optional[tuple]] = [None] * p.chasers
        self._odom_stamp: List[Optional[Time]] = [None] * p.chasers
        self._bad_odom = [''] * p.chasers
        self.zero_reasons: List[str] = [''] * p.chasers
        self.tick_times: List[float] = []
        self._last_tick_wall: Optional[float] = None
        self._path_writer = conv.PathWriter()
        self._cmd_msg = PoseStamped()
        self._cmd_pub, self._path_pub, self._status_pub = [], [], []
        self._vel_pub = []
        vel_type = TwistStamped if p.cmd_vel_stamped else Twist
        for k in self._own:
            ns = f'chaser_{k}/'
            self._vel_pub.append(self.create_publisher(vel_type, ns + 'cmd_vel', qos.CMD_VEL_QOS,
                                                       event_callbacks=_quiet()))
            self._cmd_pub.append(self.create_publisher(PoseStamped, ns + 'chaser/cmd_pose',
                                                       qos.CMD_QOS, event_callbacks=_quiet()))
            self._path_pub.append(self.create_publisher(Path, ns + 'chaser/path', qos.PATH_QOS,
                                                        event_callbacks=_quiet()))
            self._status_pub.append(self.create_publisher(String, ns + 'chase/status',
                                                          qos.STATUS_QOS,
                                                          event_callbacks=_quiet()))
            if p.odom_feedback:
                i = k - p.first_chaser
                self.create_subscription(Odometry, ns + 'odom',
                                         lambda m, i=i: self._on_odom(i, m), qos.ODOM_SUB_QOS)
        for k in range(self._size):
            if k not in self._own:
                self.create_subscription(PoseStamped, f'chaser_{k}/chaser/cmd_pose',
                                         lambda m, k=k: self._on_remote(k, m), qos.CMD_QOS)
        self._target_pub = []
        for j in range(p.targets):
            topic = f'target_{j}/target/pose'
            if p.emulate_targets:
                self._target_pub.append(self.create_publisher(PoseStamped, topic,
                                                              qos.TARGET_PUB_QOS,
                                                              event_callbacks=_quiet()))
            else:
                self.create_subscription(PoseStamped, topic,
                                         lambda m, j=j: self._on_target(j, m),
                                         qos.TARGET_SUB_QOS)
        self._captured_pub = self.create_publisher(Int32MultiArray, CAPTURED_TOPIC,
                                                   ASSIGNMENT_QOS)
        self._mine: List[int] = []
        self.create_subscription(Int32MultiArray, CAPTURED_TOPIC, self._on_captured,
                                 ASSIGNMENT_QOS)
        if self._assigner is not None:
            self._assign_pub = self.create_publisher(Int32MultiArray, ASSIGNMENT_TOPIC,
                                                     ASSIGNMENT_QOS)
            self._assign_pub.publish(assignment_msg(self._chased, self._owned))
            self._published_at = self._seconds()
        else:
            self.create_subscription(Int32MultiArray, ASSIGNMENT_TOPIC, self._on_assignment,
                                     ASSIGNMENT_QOS)
        for i in range(p.chasers):
            self._set_status(i, Status.IDLE.value)
        self._timer = self.create_timer(1.0 / p.tick_rate, self._on_tick)
        self._diag_pub = self.create_publisher(DiagnosticArray, 'diagnostics',
                                               qos.DIAGNOSTICS_QOS)
        self.create_timer(DIAGNOSTICS_PERIOD, self._publish_diagnostics)
        self.get_logger().info(
            f'fleet {p.role}: chasers {self._own[0]}..{self._own[-1]} of {self._size}, '
            f'{p.targets} target(s) ({"emulated" if p.emulate_targets else "subscribed"}), '
            f'{p.method} at {p.tick_rate:g} Hz, step {p.chaser_step:g} m')

    # --- state the tests and tools read ---------------------------------------------------

    @property
    def params(self) -> FleetParams:
        """Return the current parameters."""
        return self._params.value

    @property
    def fleet(self) -> Fleet:
        """Return the core fleet this node drives."""
        return self._fleet

    @property
    def statuses(self) -> List[Optional[str]]:
        """Return the last status word of each own chaser."""
        return list(self._status)

    @property
    def assignment(self) -> List[Optional[int]]:
        """Return the target each chaser of the fleet chases (this node's view)."""
        return list(self._chased)

    @property
    def captured(self) -> List[bool]:
        """Return per target whether this node knows it captured."""
        return list(self._captured)

    @property
    def lost_chasers(self) -> List[int]:
        """Return the chasers the assigner has lost and not heard since (a member: none)."""
        return list(self._assigner.lost) if self._assigner is not None else []

    @property
    def holding(self) -> bool:
        """Return True for a member whose assigner is silent (or not heard yet): it holds."""
        return self._assigner is None and not self._lease.alive(0, self._seconds())

    @property
    def motions(self) -> List[Optional[Motion]]:
        """Return the emulated targets' motion models (None for one taken away)."""
        return list(self._motions)

    @property
    def target_positions(self) -> List[Optional[Point]]:
        """Return the targets as this node last sensed them."""
        return list(self._targets)

    def remove_target(self, j: int) -> None:
        """Take emulated target ``j`` away (it is lost: no longer published or chased)."""
        if self._motions and j < len(self._motions):
            self._motions[j] = None          # type: ignore[call-overload]

    # --- parameters -------------------------------------------------------------------------

    def _check_params(self, old: FleetParams, new: FleetParams) -> Optional[str]:
        if new.map_file != old.map_file or new.robot_radius != old.robot_radius:
            return 'map_file and robot_radius are fixed at start in the fleet node'
        return None

    def _on_params(self, old: FleetParams, new: FleetParams) -> None:
        if new.config != old.config:
            for pursuer in self._fleet.pursuers:
                pursuer.set_config(new.config)
        if (new.body, new.chaser_speed, new.tick_rate) != (old.body, old.chaser_speed,
                                                           old.tick_rate):
            for d in self._drives:
                d.configure(self._world, new.body, new.chaser_speed, new.tick_rate)
            if plan_margin(new.body) != plan_margin(old.body):
                self._fleet.set_world(self._drives[0].plan_world(self._world))
        if new.tick_rate != old.tick_rate:
            self.destroy_timer(self._timer)
            self._timer = self.create_timer(1.0 / new.tick_rate, self._on_tick)
            self._last_tick_wall = None
        for m in self._motions:
            if m is not None and hasattr(m, 'max_step'):
                m.max_step = new.max_step

    # --- inputs ---------------------------------------------------------------------------

    def _seconds(self) -> float:
        """Return the node clock's time, s (the heartbeats' clock)."""
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_remote(self, k: int, msg: PoseStamped) -> None:
        try:
            self._remote[k] = conv.point_from_pose(msg, self.params.frame_id, 'chaser pose')
        except conv.BadInput:
            return
        if self._assigner is not None and self._assigner.heard(k, self._seconds()):
            self.counts['rejoined_chasers'] += 1
            self.get_logger().info(f'chaser {k} is heard again: it gets a target from the next '
                                   'assignment')

    def _on_odom(self, i: int, msg: Odometry) -> None:
        """Take chaser i's pose from its odometry, placed in frame_id by ``odom_origin``."""
        p = self.params
        try:
            x, y, yaw, _, _, stamp = conv.odometry_checked(msg, p.odom_frame,
                                                           self.get_clock().now(),
                                                           p.odom_timeout)
        except conv.BadInput as exc:
            self.counts[f'rejected_odom_{exc.kind}'] += 1
            self._bad_odom[i] = 'bad_odom'
            self.get_logger().warning(f'chaser {self._own[i]}: {exc}; its command is zero until '
                                      'good odometry comes', throttle_duration_sec=1.0)
            return
        self._odom_pose[i] = odom_to_frame(p.odom_origin, x, y, yaw)
        self._odom_stamp[i] = stamp
        self._bad_odom[i] = ''

    def _unsafe(self, i: int, now: Time) -> str:
        """Return why chaser i's pose cannot be trusted this tick ('' when it can)."""
        p = self.params
        if not p.odom_feedback:
            return ''
        stamp = self._odom_stamp[i]
        if self._bad_odom[i]:
            return self._bad_odom[i]
        if stamp is None:
            return 'no_odom'
        return 'odom_timeout' if (now - stamp).nanoseconds * 1e-9 > p.odom_timeout else ''

    def _on_captured(self, msg: Int32MultiArray) -> None:
        for j in msg.data:
            if 0 <= j < len(self._captured) and not self._captured[j]:
                self._mark_captured(int(j))

    def _mark_captured(self, j: int) -> None:
        self._captured[j] = True
        if self._assigner is not None:
            self._assigner.captured(j)

    def _on_target(self, j: int, msg: PoseStamped) -> None:
        try:
            self._targets[j] = conv.point_from_pose(msg, self.params.frame_id, 'target pose')
        except conv.BadInput as exc:
            self.counts['rejected_targets'] += 1
            self.get_logger().warning(f'{exc}; keeping the last good target',
                                      throttle_duration_sec=1.0)
            return
        self._target_time[j] = self.get_clock().now()

    def _on_assignment(self, msg: Int32MultiArray) -> None:
        try:
            chased, owned = assignment_of(msg)
        except ValueError as exc:
            self.counts['rejected_assignments'] += 1
            self.get_logger().warning(f'{exc}; keeping the last assignment')
            return
        if len(chased) < self._size:
            chased = tuple(chased) + (None,) * (self._size - len(chased))
            owned = tuple(owned) + (None,) * (self._size - len(owned))
        self._chased, self._owned = list(chased), list(owned)
        self._given = [chased[k] for k in self._own]
        if self._lease.heard(0, self._seconds()):
            self.get_logger().info('the assigner is heard again: following its assignment')

    # --- the tick -------------------------------------------------------------------------

    def _sensed(self, now: Time) -> List[Optional[Point]]:
        if self.params.emulate_targets:
            return [None if m is None else m.position for m in self._motions]
        out = []
        for t, at in zip(self._targets, self._target_time):
            fresh = at is not None and (now - at).nanoseconds * 1e-9 <= self.params.target_timeout
            out.append(t if fresh else None)
        return out

    def _on_tick(self) -> None:
        start = time.perf_counter()
        if self._last_tick_wall is not None and (
                start - self._last_tick_wall > LATE_FACTOR / self.params.tick_rate):
            self.counts['late_ticks'] += 1
        self._last_tick_wall = start
        self.counts['ticks'] += 1
        now = self.get_clock().now()
        stamp = now.to_msg()
        try:
            self._tick(now, stamp)
        except Exception as exc:  # noqa: B902  (a failing tick must not stop the node)
            self.counts['tick_errors'] += 1
            self.get_logger().error(f'fleet tick failed, holding: {exc!r}',
                                    throttle_duration_sec=1.0)
        self.tick_times.append(time.perf_counter() - start)
        if len(self.tick_times) > 100000:
            del self.tick_times[:50000]

    def _tick(self, now: Time, stamp) -> None:
        p = self.params
        sensed = self._sensed(now)
        self._targets = list(sensed) if p.emulate_targets else self._targets
        chase = [None if self._captured[j] else t for j, t in enumerate(sensed)]
        own = self._fleet.positions
        if self._assigner is not None:
            positions = [own[k - p.first_chaser] if k in self._own else self._remote.get(k)
                         for k in range(self._size)]
            seconds = now.nanoseconds * 1e-9
            new = self._assigner.update(self._world, positions, p.chaser_step, chase, seconds)
            for k in self._assigner.newly_lost:
                self.counts['lost_chasers'] += 1
                owned = self._owned[k] if k < len(self._owned) else None
                self.get_logger().warning(
                    f'chaser {k} not heard for more than heartbeat_timeout = '
                    f'{p.heartbeat_timeout:g} s: lost; '
                    + ('it owned nothing' if owned is None else
                       f'its target {owned} is free for the surviving chasers'))
            # the heartbeat, for the members (a fleet of one process has none)
            last = self._published_at
            due = self._has_members and (
                last is None or seconds - last >= HEARTBEAT_FRACTION * p.heartbeat_timeout)
            if new is not None:
                if list(new.owners) != self._owned:
                    self.counts['reassignments'] += 1
                if list(new.targets) != self._chased or list(new.owners) != self._owned:
                    self._chased, self._owned = list(new.targets), list(new.owners)
                    due = True
            if due:       # a change, or the heartbeat (the same assignment again)
                self._assign_pub.publish(assignment_msg(self._chased, self._owned))
                self._published_at = seconds
            given = [self._chased[k] for k in self._own]
        else:
            seconds = now.nanoseconds * 1e-9
            if self._lease.expire(seconds):
                self.counts['assigner_silences'] += 1
                self.get_logger().warning(
                    f'no fleet/assignment for more than half of heartbeat_timeout '
                    f'({0.5 * p.heartbeat_timeout:g} s): the assigner is silent; every chaser '
                    'holds until it is heard again')
            held = self._given is None or not self._lease.alive(0, seconds)
            given = [None] * p.chasers if held else self._given
        others = [q for k, q in self._remote.items()]
        # the bodies' odometry (docs/design.md section 24); a chaser whose pose is not trusted
        # holds with a zero command
        unsafe = [self._unsafe(i, now) for i in range(len(self._drives))]
        for i, d in enumerate(self._drives):
            if self._odom_pose[i] is not None:
                d.observe(*self._odom_pose[i])
                self._odom_pose[i] = None
        # a diff_drive or ackermann chaser plans only while its body is within its trail's lag
        wait = None if self._drives[0].holonomic else [
            bool(unsafe[i]) or not d.wants_plan(self._last[i])
            for i, d in enumerate(self._drives)]
        ft = self._fleet.tick(chase, assignment=given, others=others, wait=wait)
        for i, r in enumerate(ft.results):
            d = self._drives[i]
            if r is not self._last[i]:
                d.planned(r)
            # the body is captured by itself: the target its point chaser chased, captured
            # by that point or not (a captured target stands still)
            j = ft.assignment[i]
            if j is not None:
                self._body_target[i] = j
            j = self._body_target[i]
            target = sensed[j] if j is not None and j < len(sensed) else None
            body = (d.zero(unsafe[i]) if unsafe[i]
                    else d.tick(r, target, p.capture_radius))
            self.zero_reasons[i] = body.zero_reason
            self._publish_cmd_vel(i, body.command, stamp)
            self._publish(i, r, stamp, body.status)
        news = [j for j, done in enumerate(ft.captured) if done and not self._captured[j]]
        for j in news:
            self._mark_captured(j)
        if news:
            self._mine += news
            self._captured_pub.publish(Int32MultiArray(data=sorted(self._mine)))
        for j, m in enumerate(self._motions):
            if m is None:
                continue
            before = m.position
            if not self._captured[j]:
                step_target(m, self._fleet.positions)
            self._target_yaw[j] = conv.heading((before, m.position), self._target_yaw[j])
            self._target_pub[j].publish(conv.fill_pose_stamped(
                self._cmd_msg, m.position, self._target_yaw[j], p.frame_id, stamp))

    def _publish_diagnostics(self) -> None:
        p = self.params
        level = DiagnosticStatus.OK
        message = 'following' if self._assigner is None else 'assigning'
        lost = self.lost_chasers
        if lost:
            level, message = DiagnosticStatus.WARN, f'lost chasers {lost}'
        elif self._assigner is None and self._given is not None and self.holding:
            level, message = DiagnosticStatus.WARN, 'the assigner is silent: holding'
        values = {'role': p.role, 'chasers': f'{self._own[0]}..{self._own[-1]}',
                  'fleet_chasers': self._size, 'heartbeat_timeout': p.heartbeat_timeout,
                  'lost': ','.join(str(k) for k in lost), 'holding': self.holding,
                  'captured': int(sum(self._captured)), 'kinematics': p.kinematics,
                  'cmd_vel_stops': sum(d.stops for d in self._drives)}
        values.update(self.counts)
        self._diag_pub.publish(conv.diagnostics_msg(
            f'{self.get_fully_qualified_name()}: fleet', level, message, values,
            self.get_clock().now().to_msg()))

    def stop_bodies(self, timeout: float = 0.5) -> None:
        """
        Publish a zero ``cmd_vel`` for every chaser, once, at shutdown (docs/design.md 18.8).

        Waits up to ``timeout`` seconds for the reliable subscribers to acknowledge them.
        """
        from rclpy.duration import Duration
        stamp = self.get_clock().now().to_msg()
        for i, d in enumerate(self._drives):
            self._publish_cmd_vel(i, d.zero('shutdown').command, stamp)
        for pub in self._vel_pub:
            pub.wait_for_all_acked(Duration(seconds=timeout))

    def _publish_cmd_vel(self, i: int, cmd, stamp) -> None:
        """Publish chaser i's velocity command (TwistStamped in base_link, or a Twist)."""
        p = self.params
        if p.cmd_vel_stamped:
            msg = TwistStamped()
            msg.header.stamp = stamp
            d = self._drives[i]
            # a holonomic chaser's step is in the map's axes (no heading), as the planner's
            msg.header.frame_id = p.frame_id if d.holonomic and not d.heading_known else (
                'base_link')
            t = msg.twist
        else:
            msg = t = Twist()
        t.linear.x, t.linear.y, t.angular.z = float(cmd.v), float(cmd.vy), float(cmd.w)
        self._vel_pub[i].publish(msg)

    def _publish(self, i: int, r: TickResult, stamp, status: Optional[Status] = None) -> None:
        frame = self.params.frame_id
        self._last[i] = r
        self._yaw[i] = conv.heading(r.moved, self._yaw[i])
        self._cmd_pub[i].publish(conv.fill_pose_stamped(self._cmd_msg, r.position,
                                                        self._yaw[i], frame, stamp))
        if self._path_pub[i].get_subscription_count() > 0:
            self._path_pub[i].publish(self._path_writer.write(r.path, frame, stamp,
                                                              self._yaw[i]))
        self._set_status(i, str(r.status if status is None else status))

    def _set_status(self, i: int, word: str) -> None:
        if word != self._status[i]:
            self._status[i] = word
            self._status_pub[i].publish(conv.status_msg(word))


def main(args: Optional[List[str]] = None) -> int:
    """Run the fleet node until shut down (then a zero cmd_vel each); exit 2: bad parameter."""
    return spin_node(FleetNode, 'fleet', args, on_stop=lambda node, executor: node.stop_bodies())


if __name__ == '__main__':
    sys.exit(main())
