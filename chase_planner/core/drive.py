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
deterministic: time is the tick; the node converts messages and calls it.
"""

from dataclasses import dataclass
import math
from typing import Optional, Sequence

from chase_planner.core.controller import Control, Controller, holonomic_command, Trail
from chase_planner.core.geometry import dist, Point
from chase_planner.core.kinematics import BodyState, Command, integrate, Limits, plan_margin
from chase_planner.core.params import BodyParams
from chase_planner.core.pursuit import TickResult
from chase_planner.core.sim import tracking_path
from chase_planner.core.status import Status, VERDICTS
from chase_planner.core.world import World

__all__ = ['Drive', 'DriveTick', 'HOLD_REASONS', 'odom_to_frame', 'ZERO_REASONS']

#: the status words the body stops for, and the reason the diagnostics give
HOLD_REASONS = {Status.CAPTURED: 'captured', Status.UNREACHABLE: 'unreachable',
                Status.TARGET_LOST: 'target_lost', Status.WAITING_FOR_MAP: 'waiting_for_map',
                Status.IDLE: 'idle'}
#: every reason of a zero command (``cmd_vel_zero_reason``); '' is none
ZERO_REASONS = tuple(HOLD_REASONS.values()) + (
    'no_safe_command', 'no_odom', 'odom_timeout', 'bad_odom', 'bad_pose', 'tick_error',
    'shutdown')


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

    def tick(self, r: TickResult, target: Optional[Point], capture_radius: float) -> DriveTick:
        """
        Return this tick's command for the plan ``r`` and move the body's state over the tick.

        :param r: the method's tick (planned now or earlier).
        :param target: the sensed target, for the body's own capture.
        :param capture_radius: eps, m.
        """
        status = r.status
        if self.holonomic:
            hold = status in HOLD_REASONS
            yaw = self.state.yaw if self.heading_known else 0.0
            cmd = Command() if hold else holonomic_command(r.moved, yaw, self.dt)
            self._advance(cmd)
            return DriveTick(cmd, 'holonomic', HOLD_REASONS.get(status, ''), status)
        body_in = target is not None and dist(self.state.position, target) <= capture_radius
        if status is Status.CAPTURED and not body_in:
            status = Status.CHASING        # the point chaser, not yet the body
        hold = status in HOLD_REASONS
        path = tracking_path(self.controller.world,
                             self.trail.points + list(r.path[len(r.moved):]), r.aim,
                             self.controller.segment_clear, target)
        control: Control = self.controller.command(self.state, path, hold)
        reason = HOLD_REASONS.get(status, '') or ('no_safe_command' if control.stop else '')
        self._advance(control.command)
        return DriveTick(control.command, control.mode, reason, status)

    def zero(self, reason: str) -> DriveTick:
        """
        Return the literal zero command (``reason`` from :data:`ZERO_REASONS`).

        The body is taken to be at rest from now on (its last command is zero).
        """
        self._advance(Command())
        return DriveTick(Command(), 'zero', reason)

    def _advance(self, cmd: Command) -> None:
        """Move the state over the tick with ``cmd`` (feedback, when it comes, replaces it)."""
        s = integrate(self.state, cmd, self.dt)
        self.state = s if not self.holonomic else BodyState(s.x, s.y, self.state.yaw, cmd.v,
                                                            cmd.w, cmd.vy)
