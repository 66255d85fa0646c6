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
The body side of a planner node's tick: plan -> ``cmd_vel`` (docs/design.md section 18.5).

:class:`Drive` holds the body's state (its pose, from feedback or integrated from its own
commands, and its last command), the trail it follows and the controller, and gives each tick's
command and, when the command must be zero, why (:data:`ZERO_REASONS`). Pure and
deterministic: time is passed in (the tick, or the node clock's seconds); the node converts
messages and calls it.

With odometry the command follows each odometry message (:meth:`Drive.feedback`, docs/design.md
section 24): computed at once from the newest plan, with the accelerations applied over the
time since the previous command. :meth:`Drive.tick_sends` says when the tick sends the command
instead (no odometry-driven command for a tick), and the zero reasons of :data:`LATCHED` are
kept by every command until they end.
"""

from dataclasses import dataclass
import math
from typing import Any, List, Optional, Sequence, Tuple

from chase_planner.core.controller import Control, Controller, holonomic_command, Trail
from chase_planner.core.geometry import dist, Point
from chase_planner.core.kinematics import BodyState, Command, integrate, Limits, plan_margin
from chase_planner.core.params import BodyParams
from chase_planner.core.pursuit import TickResult
from chase_planner.core.sim import tracking_path
from chase_planner.core.status import Status, VERDICTS
from chase_planner.core.world import World

__all__ = ['Drive', 'DriveTick', 'HOLD_REASONS', 'LATCHED', 'odom_to_frame', 'ZERO_REASONS']

#: the status words the body stops for, and the reason the diagnostics give
HOLD_REASONS = {Status.CAPTURED: 'captured', Status.UNREACHABLE: 'unreachable',
                Status.TARGET_LOST: 'target_lost', Status.WAITING_FOR_MAP: 'waiting_for_map',
                Status.IDLE: 'idle'}
#: every reason of a zero command (``cmd_vel_zero_reason``); '' is none
ZERO_REASONS = tuple(HOLD_REASONS.values()) + (
    'no_safe_command', 'no_odom', 'odom_timeout', 'bad_odom', 'bad_pose', 'tick_error',
    'shutdown')
#: the zero reasons that an odometry-driven command keeps: ``tick_error`` until the tick runs
#: again without error, ``shutdown`` for good (the others end with the input that caused them)
LATCHED = ('tick_error', 'shutdown')


def odom_to_frame(origin: Sequence[float], x: float, y: float, yaw: float):
    """
    Return the pose (x, y, yaw) in ``frame_id`` of an odometry pose, given the odom frame's pose.

    :param origin: the odom frame's pose in ``frame_id`` (``odom_origin``: x, y, yaw).
    :param x: odometry position, m.
    :param y: odometry position, m.
    :param yaw: odometry heading, rad.
    """
    ox, oy, oyaw = (float(v) for v in origin)
    c, s = math.cos(oyaw), math.sin(oyaw)
    out = oyaw + yaw
    return (ox + c * x - s * y, oy + s * x + c * y, math.atan2(math.sin(out), math.cos(out)))


@dataclass(frozen=True)
class DriveTick:
    """
    One tick's body command.

    :param command: the command to publish on ``cmd_vel``.
    :param mode: the controller's mode (``track``, ``rotate``, ``search``, ``stop``, ``hold``,
        ...) or ``holonomic``, or ``zero`` for a literal zero.
    :param zero_reason: why the command is (or is braking to) zero; '' while driving.
    :param status: the status to publish (a non-holonomic body is CAPTURED only itself).
    """

    command: Command
    mode: str
    zero_reason: str = ''
    status: Optional[Status] = None


class Drive:
    """
    A chaser's body in a node: its state, its trail, its controller.

    A holonomic body's command is the tick's displacement over the tick
    (:func:`~chase_planner.core.controller.holonomic_command`), in the body frame of the
    measured heading when one is known (odometry), else in ``frame_id``'s axes. A diff_drive or
    ackermann body follows the planned point chaser's trail as ``chase sim --kinematics`` does
    (:func:`~chase_planner.core.sim.run_body_sim`).

    :param world: the obstacles, inflated by the robot radius.
    :param body: the body's parameters.
    :param chaser_speed: m/s, the largest forward speed.
    :param tick_rate: Hz.
    :param start: the body's start.
    :param yaw: its start heading, rad.
    """

    def __init__(self, world: World, body: BodyParams, chaser_speed: float, tick_rate: float,
                 start: Point, yaw: float = 0.0) -> None:
        self.body = body
        self.limits = Limits.of(body, chaser_speed)
        self.dt = 1.0 / tick_rate
        self.state = BodyState(float(start[0]), float(start[1]), float(yaw))
        self.heading_known = False
        self.trail = Trail(start, chaser_speed * body.lookahead_time)
        self.controller = Controller.of(world, body, chaser_speed, tick_rate)
        #: the previous command's time, s (None before the first, or for the tick's own time)
        self.last_time: Optional[float] = None
        #: the last odometry-driven command's time, s (None: the tick sends every command)
        self.odom_time: Optional[float] = None
        #: a zero reason of :data:`LATCHED` in force ('' when none)
        self.latched = ''
        self._sight: Optional[Tuple[Any, World, List[Point]]] = None
        self._body_captured = False     # the body itself came within eps of a captured target

    @property
    def holonomic(self) -> bool:
        """Return True for a body that moves as planned."""
        return self.limits.holonomic

    @property
    def stops(self) -> int:
        """Return the ticks without a safe command (the controller's counted stops)."""
        return self.controller.stops

    def configure(self, world: World, body: BodyParams, chaser_speed: float,
                  tick_rate: float) -> None:
        """Take new limits or a new tick (run-time parameters); the state and stops stay."""
        stops = self.controller.stops
        self.body, self.limits, self.dt = body, Limits.of(body, chaser_speed), 1.0 / tick_rate
        self.controller = Controller.of(world, body, chaser_speed, tick_rate)
        self.controller.stops = stops
        self.trail.lag = chaser_speed * body.lookahead_time

    def plan_world(self, world: World) -> World:
        """Return the World the method plans in: grown by :func:`plan_margin` off holonomic."""
        margin = plan_margin(self.body)
        if margin <= 0.0 or world.empty:
            return world
        return World(world.obstacles, robot_radius=margin)

    def set_world(self, world: World) -> None:
        """Check the body's commands against new obstacles (inflated by the robot radius)."""
        self.controller.set_world(world)

    def observe(self, x: float, y: float, yaw: Optional[float] = None) -> None:
        """Take a measured pose (feedback); the last command stays the body's velocity."""
        s = self.state
        if yaw is not None:
            self.heading_known = True
        self.state = BodyState(float(x), float(y), s.yaw if yaw is None else float(yaw),
                               s.v, s.w, s.vy)

    def wants_plan(self, last: Optional[TickResult]) -> bool:
        """Return True when the method plans this tick (the body is within the trail's lag)."""
        if self.holonomic or last is None or last.status in VERDICTS:
            return True
        self.trail.advance(self.state.position)
        return self.trail.length <= self.trail.lag

    def planned(self, r: TickResult) -> None:
        """Add a planned tick's motion to the trail."""
        if not self.holonomic:
            self.trail.extend(r.moved)

    def reset(self, position: Point) -> None:
        """Start the trail again from ``position`` (the method starts again there)."""
        self.trail.reset(position)

    def step_time(self, now: Optional[float]) -> float:
        """
        Return the time the accelerations allow a command at ``now`` after the previous one, s.

        The time since the previous command, and at most the tick (as a velocity smoother at
        the tick rate): so a command keeps every limit both by its stamp and by the tick. The
        tick itself without a time (``chase sim``, the benches).
        """
        if now is None or self.last_time is None:
            return self.dt
        return min(max(0.0, float(now) - self.last_time), self.dt)

    def tick_sends(self, now: float) -> bool:
        """Return True when the tick sends the command: no odometry-driven one for a tick."""
        return self.odom_time is None or float(now) - self.odom_time >= self.dt

    def status_of(self, r: TickResult, target: Optional[Point],
                  capture_radius: float) -> Status:
        """
        Return the status to publish for the plan ``r``: a body is CAPTURED only itself.

        Once the body was within ``capture_radius`` of the target while the plan says CAPTURED,
        it stays CAPTURED (and holds) while the plan does: braking may carry it out of the
        capture circle again, which is no reason to turn round and chase a captured target.
        """
        if self.holonomic or r.status is not Status.CAPTURED:
            self._body_captured = False
            return r.status
        if not self._body_captured:
            self._body_captured = (target is not None
                                   and dist(self.state.position, target) <= capture_radius)
        return r.status if self._body_captured else Status.CHASING   # the point chaser only

    def tick(self, r: TickResult, target: Optional[Point], capture_radius: float,
             now: Optional[float] = None, send: bool = True) -> Optional[DriveTick]:
        """
        Return this tick's command for the plan ``r`` and move the body's state over the tick.

        The tick ran without error: a ``tick_error`` zero ends (``shutdown`` stays). With
        ``send`` false (odometry drives the commands, :meth:`tick_sends`) only that, and None.

        :param r: the method's tick (planned now or earlier).
        :param target: the sensed target, for the body's own capture.
        :param capture_radius: eps, m.
        :param now: s, the command's time (its stamp); None: exactly a tick after the last.
        :param send: False: the tick sends no command.
        """
        if self.latched == 'tick_error':
            self.latched = ''
        if not send:
            return None
        if self.latched:
            return self.zero(self.latched, now)
        return self._command(r, target, capture_radius, now)

    def feedback(self, r: Optional[TickResult], target: Optional[Point],
                 capture_radius: float, now: float, unsafe: str = '') -> Optional[DriveTick]:
        """
        Return the command for a new odometry message at ``now``, taken by :meth:`observe`.

        From the newest plan ``r`` (the last tick's step and committed detour, which the
        trail holds), with the accelerations over :meth:`step_time`. A zero of
        :data:`LATCHED` in force, or ``unsafe`` (the odometry is too old: ``odom_timeout``),
        gives the literal zero; a hold (CAPTURED, ...) brakes as the tick's does. None before
        the first plan (the tick's zero stands).

        :param r: the newest plan (None before the first tick planned).
        :param target: the sensed target, for the body's own capture.
        :param capture_radius: eps, m.
        :param now: s, the odometry's arrival on the node clock (the command's stamp).
        :param unsafe: a zero reason of the input ('' when the pose can be trusted).
        """
        if self.latched or unsafe:
            d = self.zero(self.latched or unsafe, now)
        elif r is None:
            return None
        else:
            d = self._command(r, target, capture_radius, now)
        self.odom_time = float(now)
        return d

    def _command(self, r: TickResult, target: Optional[Point], capture_radius: float,
                 now: Optional[float]) -> DriveTick:
        dt = self.step_time(now)
        status = self.status_of(r, target, capture_radius)
        if self.holonomic:
            hold = status in HOLD_REASONS
            yaw = self.state.yaw if self.heading_known else 0.0
            cmd = Command() if hold else holonomic_command(r.moved, yaw, self.dt)
            self._advance(cmd, now)
            return DriveTick(cmd, 'holonomic', HOLD_REASONS.get(status, ''), status)
        hold = status in HOLD_REASONS
        control: Control = self.controller.command(self.state, self._tracking_path(r, target),
                                                   hold, dt)
        reason = HOLD_REASONS.get(status, '') or ('no_safe_command' if control.stop else '')
        self._advance(control.command, now)
        return DriveTick(control.command, control.mode, reason, status)

    def _tracking_path(self, r: TickResult, target: Optional[Point]) -> List[Point]:
        """
        Return :func:`~chase_planner.core.sim.tracking_path` of the trail and the plan ``r``.

        Whether the aim (and the target beyond it) is in sight of the path's end is kept while
        the end, the aim, the target and the World stay: the commands between two plans
        (odometry) do not test it again.
        """
        path = self.trail.points + [tuple(p) for p in r.path[len(r.moved):]]
        world = self.controller.world
        end = tuple(path[-1])
        key = (end, None if r.aim is None else tuple(r.aim),
               None if target is None else tuple(target))
        if self._sight is None or self._sight[0] != key or self._sight[1] is not world:
            self._sight = (key, world, tracking_path(world, [end], r.aim,
                                                     self.controller.segment_clear, target)[1:])
        return path + self._sight[2]

    def zero(self, reason: str, now: Optional[float] = None) -> DriveTick:
        """
        Return the literal zero command (``reason`` from :data:`ZERO_REASONS`).

        The body is taken to be at rest from now on (its last command is zero). A reason of
        :data:`LATCHED` stays in force (:meth:`tick`, :meth:`feedback`).

        :param reason: why.
        :param now: s, the command's time (its stamp).
        """
        if reason in LATCHED and self.latched != 'shutdown':
            self.latched = reason
        self._advance(Command(), now)
        return DriveTick(Command(), 'zero', reason)

    def _advance(self, cmd: Command, now: Optional[float] = None) -> None:
        """Move the state over the tick with ``cmd`` (feedback, when it comes, replaces it)."""
        self.last_time = None if now is None else float(now)
        s = integrate(self.state, cmd, self.dt)
        self.state = s if not self.holonomic else BodyState(s.x, s.y, self.state.yaw, cmd.v,
                                                            cmd.w, cmd.vy)
