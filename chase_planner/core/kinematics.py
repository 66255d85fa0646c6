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
The chaser's body: its state, its commands, its limits and the exact motion of a tick.

Three bodies (docs/design.md section 18): ``holonomic`` moves as planned (today's behaviour;
its command is the x and y velocity in the body frame), ``diff_drive`` is the unicycle (forward
speed v, turn rate w) and ``ackermann`` the kinematic bicycle about the rear axle (forward speed
v, steering angle delta, wheelbase L, so w = v tan(delta) / L and a smallest turning radius
L / tan(max_steering_angle)).

A command is held for the whole tick (zero-order hold, as a base takes ``cmd_vel``), so the
motion of a tick is exact: a constant body twist moves the pose along a circular arc (a segment
when w = 0), the exponential of SE(2) (:func:`integrate`). The accelerations are limits on the
change of the command between two ticks, |v' - v| <= max_linear_accel dt and |w' - w| <=
max_angular_accel dt (:func:`clamp`), as Nav2's velocity smoother applies them.
"""

from dataclasses import dataclass
import math
from typing import Any, Tuple

from chase_planner.core.geometry import Point
from chase_planner.core.params import (ALLOW_REVERSE, CHASER_SPEED, Kinematics,
                                       MAX_ANGULAR_ACCEL, MAX_ANGULAR_SPEED, MAX_LINEAR_ACCEL,
                                       MAX_STEERING_ANGLE, WHEELBASE)
import numpy as np

__all__ = ['BodyState', 'braking_distance', 'brake', 'clamp', 'Command', 'integrate',
           'Limits', 'plan_margin', 'poses_along', 'steering_angle', 'within']

#: slack of the limit checks (rounding of the clamps)
TOL = 1e-9
#: the kinematics' names, read once (an Enum member's value is slow to get in a hot loop)
_HOLONOMIC, _ACKERMANN = Kinematics.HOLONOMIC.value, Kinematics.ACKERMANN.value


@dataclass(frozen=True)
class BodyState:
    """
    Where the body is and how it moves: pose (x, y, yaw) and its current command (v, w).

    :param x: position, m.
    :param y: position, m.
    :param yaw: heading, rad (counter-clockwise from the x axis).
    :param v: forward speed, m/s (negative: backwards).
    :param w: turn rate, rad/s.
    :param vy: sideways speed, m/s (holonomic bodies only).
    """

    x: float
    y: float
    yaw: float = 0.0
    v: float = 0.0
    w: float = 0.0
    vy: float = 0.0

    @property
    def position(self) -> Point:
        """Return (x, y)."""
        return (self.x, self.y)

    @property
    def command(self) -> 'Command':
        """Return the command the body moves with."""
        return Command(self.v, self.w, self.vy)


@dataclass(frozen=True)
class Command:
    """
    A velocity command in the body frame (a ``cmd_vel`` Twist: linear.x, angular.z, linear.y).

    :param v: forward speed, m/s.
    :param w: turn rate, rad/s.
    :param vy: sideways speed, m/s (holonomic bodies only; 0 otherwise).
    """

    v: float = 0.0
    w: float = 0.0
    vy: float = 0.0

    @property
    def is_zero(self) -> bool:
        """Return True for the stop command."""
        return self.v == 0.0 and self.w == 0.0 and self.vy == 0.0

    @property
    def curvature(self) -> float:
        """Return w / v (1/m); 0 when the body does not move forwards or backwards."""
        return self.w / self.v if self.v != 0.0 else 0.0

    def as_list(self) -> list:
        """Return [linear.x, linear.y, angular.z], as the trace records a command."""
        return [float(self.v), float(self.vy), float(self.w)]


@dataclass(frozen=True)
class Limits:
    """
    The limits of one body (from ``chase_planner.core.params.BodyParams`` and the speed).

    :param kinematics: a value of :class:`~chase_planner.core.params.Kinematics`.
    :param max_speed: largest speed, m/s (``chaser_speed``).
    :param max_angular_speed: largest |w|, rad/s.
    :param max_linear_accel: largest |dv/dt| between two ticks, m/s^2.
    :param max_angular_accel: largest |dw/dt| between two ticks, rad/s^2.
    :param wheelbase: ackermann: axle distance L, m.
    :param max_steering_angle: ackermann: largest |delta|, rad.
    :param allow_reverse: v < 0 is allowed (ackermann; diff_drive turns on the spot).
    """

    # the defaults are the parameters' (core/params.py), their one home
    kinematics: str = Kinematics.HOLONOMIC.value
    max_speed: float = CHASER_SPEED.default
    max_angular_speed: float = MAX_ANGULAR_SPEED.default
    max_linear_accel: float = MAX_LINEAR_ACCEL.default
    max_angular_accel: float = MAX_ANGULAR_ACCEL.default
    wheelbase: float = WHEELBASE.default
    max_steering_angle: float = MAX_STEERING_ANGLE.default
    allow_reverse: bool = ALLOW_REVERSE.default

    @classmethod
    def of(cls, body: Any, max_speed: float) -> 'Limits':
        """Return the limits of a ``BodyParams`` (or a planner's parameters) at a speed."""
        return cls(str(body.kinematics), float(max_speed), body.max_angular_speed,
                   body.max_linear_accel, body.max_angular_accel, body.wheelbase,
                   body.max_steering_angle, bool(body.allow_reverse))

    @property
    def holonomic(self) -> bool:
        """Return True for a body that moves as planned."""
        return self.kinematics == _HOLONOMIC

    @property
    def ackermann(self) -> bool:
        """Return True for a car-like body."""
        return self.kinematics == _ACKERMANN

    @property
    def max_curvature(self) -> float:
        """Return the largest |w / v|, 1/m: tan(max_steering_angle) / L (inf off ackermann)."""
        if not self.ackermann:
            return math.inf
        return math.tan(self.max_steering_angle) / self.wheelbase

    @property
    def min_turning_radius(self) -> float:
        """Return the smallest turning radius, m (0: turns on the spot)."""
        return 1.0 / self.max_curvature if self.ackermann else 0.0

    @property
    def min_speed(self) -> float:
        """Return the lowest forward speed allowed (-max_speed with reversing, else 0)."""
        reverse = self.allow_reverse and self.ackermann
        return -self.max_speed if reverse else 0.0


def plan_margin(body: Any) -> float:
    """
    Return how much more than ``robot_radius`` the method's obstacles are grown for a body, m.

    ``track_margin`` for diff_drive; for ackermann at least the smallest turning radius,
    wheelbase / tan(max_steering_angle) (docs/design.md section 18.6): the point chaser's
    trail then rounds every convex corner at that radius or more and meets a wall head-on that
    far off it, so the car can drive the trail instead of cutting into the corner. 0 for a
    holonomic body (it moves as planned).

    :param body: a ``BodyParams`` (or a planner's parameters).
    """
    kind = str(body.kinematics)
    if kind == Kinematics.HOLONOMIC.value:
        return 0.0
    margin = float(body.track_margin)
    if kind == Kinematics.ACKERMANN.value:
        margin = max(margin, float(body.wheelbase) / math.tan(float(body.max_steering_angle)))
    return margin


def steering_angle(cmd: Command, wheelbase: float) -> float:
    """Return the ackermann steering angle of a command, atan(w L / v) (0 at v = 0)."""
    return math.atan(cmd.w * wheelbase / cmd.v) if cmd.v != 0.0 else 0.0


def _max(a: float, b: float) -> float:
    """Return max(a, b) as the builtin does (a on a tie), at a comparison's cost."""
    return b if b > a else a


def _min(a: float, b: float) -> float:
    """Return min(a, b) as the builtin does (a on a tie), at a comparison's cost."""
    return b if b < a else a


def _window(value: float, previous: float, step: float, lo: float, hi: float) -> float:
    """Return ``value`` clamped to [lo, hi] and to ``previous`` +- ``step``."""
    a = previous - step
    a = a if a > lo else lo                 # max(lo, previous - step)
    b = previous + step
    b = b if b < hi else hi                 # min(hi, previous + step)
    if a > b:       # the previous value was outside [lo, hi]: come back as fast as allowed
        return a if previous < lo else b
    value = a if a > value else value       # max(value, a)
    return b if b < value else value        # min(..., b)


#: a forward speed below this is no motion (m/s): it travels under 1e-10 m a tick, and w / v of
#: such a speed overflows or rounds past the steering limit (hypothesis found v = 2.2e-309 with
#: w = 1, and an Ackermann w of 1e-323 at v = 5e-324); clamp gives it no speed, brake treats it
#: as a turn on the spot
CREEP = 1e-9


def clamp(cmd: Command, previous: Command, limits: Limits, dt: float) -> Command:
    """
    Return the command nearest ``cmd`` that a body moving with ``previous`` can take next.

    The speed goes first, then the turn rate at the speed chosen: for ackermann |w| <= |v|
    tan(max_steering_angle) / L as well, and the speed is kept where a turn rate within the
    angular acceleration exists (always possible from a feasible ``previous``). A holonomic
    body has only its speed limit (it moves as planned).

    :param cmd: the wanted command.
    :param previous: the command of the last tick (the body's current velocity).
    :param limits: the body's limits.
    :param dt: the tick, s.
    """
    if limits.holonomic:
        speed = math.hypot(cmd.v, cmd.vy)
        scale = min(1.0, limits.max_speed / speed) if speed > 0.0 else 1.0
        return Command(cmd.v * scale, 0.0, cmd.vy * scale)
    dv, dw = limits.max_linear_accel * dt, limits.max_angular_accel * dt
    wmax = limits.max_angular_speed
    w_lo, w_hi = _max(-wmax, previous.w - dw), _min(wmax, previous.w + dw)
    v = _window(cmd.v, previous.v, dv, limits.min_speed, limits.max_speed)
    if limits.ackermann:
        k = limits.max_curvature
        need = 0.0 if w_lo <= 0.0 <= w_hi else _min(abs(w_lo), abs(w_hi))
        if abs(v) * k < need:          # braking this hard leaves no turn rate within reach
            # |previous.v| k >= |previous.w| >= need: need / k on previous.v's side is within
            # the acceleration window (between v and previous.v)
            v = math.copysign(need / k, previous.v)
        elif need == 0.0 and abs(v) < CREEP:   # a car that creeps does not turn: it stands
            v = 0.0
        w_lo, w_hi = _max(w_lo, -abs(v) * k), _min(w_hi, abs(v) * k)
    w = _min(_max(cmd.w, w_lo), w_hi) if w_lo <= w_hi else (w_lo + w_hi) / 2.0
    return Command(v, w, 0.0)


def within(cmd: Command, previous: Command, limits: Limits, dt: float,
           tol: float = TOL) -> bool:
    """Return True when ``cmd`` keeps every limit after ``previous`` (accelerations too)."""
    if limits.holonomic:
        return math.hypot(cmd.v, cmd.vy) <= limits.max_speed + tol
    ok = (limits.min_speed - tol <= cmd.v <= limits.max_speed + tol and cmd.vy == 0.0
          and abs(cmd.w) <= limits.max_angular_speed + tol
          and abs(cmd.v - previous.v) <= limits.max_linear_accel * dt + tol
          and abs(cmd.w - previous.w) <= limits.max_angular_accel * dt + tol)
    if ok and limits.ackermann:
        ok = abs(cmd.w) <= abs(cmd.v) * limits.max_curvature + tol
    return ok


def _brake_rate(cmd: Command, limits: Limits) -> float:
    """Return the deceleration that keeps the curvature within both accelerations, m/s^2."""
    k = abs(cmd.curvature)
    a = limits.max_linear_accel
    return min(a, limits.max_angular_accel / k) if k > 0.0 else a


def brake(previous: Command, limits: Limits, dt: float) -> Command:
    """
    Return the stop command after ``previous``: slow down as hard as the limits allow.

    The body keeps its curvature w / v while it slows (so it stays on the arc the last command
    swept and checked), at the deceleration :func:`braking_distance` assumes; turning on the
    spot (v = 0) slows w at max_angular_accel. A holonomic body stops at once.
    """
    if limits.holonomic:
        return Command()
    if abs(previous.v) < CREEP:
        # turning on the spot, or as good as (a speed so small that w / v overflows)
        dw = limits.max_angular_accel * dt
        return Command(0.0, math.copysign(max(0.0, abs(previous.w) - dw), previous.w))
    k = previous.curvature
    speed = max(0.0, abs(previous.v) - _brake_rate(previous, limits) * dt)
    v = math.copysign(speed, previous.v)
    return Command(v, k * v)


def braking_distance(cmd: Command, limits: Limits) -> float:
    """
    Return the length of the arc the body needs to stop after ``cmd`` (from the tick's end).

    v^2 / (2 a) with a the deceleration of :func:`brake`; the commands :func:`brake` gives, held
    a tick each, travel less than that (each tick's speed is below the continuous ramp's).
    """
    if limits.holonomic or abs(cmd.v) < CREEP:
        return 0.0
    return cmd.v * cmd.v / (2.0 * _brake_rate(cmd, limits))


def integrate(state: BodyState, cmd: Command, dt: float) -> BodyState:
    """
    Return the state after holding ``cmd`` for ``dt`` from ``state`` (exact).

    The body twist (v, vy, w) is constant, so the pose moves by the exponential of SE(2): a
    circular arc of radius v / w, a segment when w = 0. The new state's velocity is ``cmd``.
    """
    x, y, th = state.x, state.y, state.yaw
    v, vy, w = cmd.v, cmd.vy, cmd.w
    a = w * dt
    if a == 0.0:
        s, c = 1.0, 0.0
    else:       # (1 - cos a) / a as 2 sin^2(a / 2) / a: no cancellation for a small turn
        s, c = math.sin(a) / a, 2.0 * math.sin(0.5 * a) ** 2 / a
    bx, by = (v * s - vy * c) * dt, (v * c + vy * s) * dt
    ct, st = math.cos(th), math.sin(th)
    yaw = math.atan2(math.sin(th + a), math.cos(th + a))
    return BodyState(x + ct * bx - st * by, y + st * bx + ct * by, yaw, v, w, vy)


def poses_along(state: BodyState, cmd: Command, dt: float, n: int) -> np.ndarray:
    """Return the n + 1 poses (x, y, yaw) at dt * i / n, i = 0..n, of holding ``cmd``."""
    out = np.empty((n + 1, 3))
    for i in range(n + 1):
        s = integrate(state, cmd, dt * i / n)
        out[i] = (s.x, s.y, s.yaw)
    return out


def pose_tuple(state: BodyState) -> Tuple[float, float, float]:
    """Return (x, y, yaw)."""
    return (state.x, state.y, state.yaw)
