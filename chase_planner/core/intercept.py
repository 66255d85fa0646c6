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
Interception: where to aim to meet a target that keeps its velocity (docs/design.md sec. 13).

:func:`lead_time` is the closed form in free space: the earliest t in [0, horizon] with
|T + V t - C| <= s t, a quadratic in t. Around obstacles :func:`lead_aim` iterates it with the
path length the method can estimate (visibility's geodesic distance; the straight line for the
others): t <- L(C, T + V t) / s, starting from the free-space time, which is a lower bound.
A time beyond the horizon is clamped to it; no solution (a faster target running away) aims at
the predicted point of closest approach to the chaser. The aim is never inside an obstacle: a
predicted point inside one is replaced by the nearest boundary point facing the chaser (the
World's helper of docs/design.md rule 4b), and one the chaser cannot reach at all (another
free region) by the target itself. Lead aims ahead only at a target whose estimated velocity
is significantly non-zero (:func:`is_moving`), and only while the constant-velocity model fits
the target (``chase_planner.core.estimate.fits``); otherwise at the target itself. A target
that runs away along the free path from the chaser (:func:`lead_gain` near 1: an evader
keeping a pillar between itself and the chaser) is aimed at too: the free-path distance then
grows at the target's speed whatever the chaser does, and the chaser's best is to shrink it at
its own, which is pursuit along that path. Pure functions; the caller passes the estimate and
the chaser speed.
"""

from dataclasses import dataclass
import math
from typing import Callable, Optional, Sequence, Tuple

from chase_planner.core.avoidance.visibility import shortest_path
from chase_planner.core.geometry import checked_point, Point
from chase_planner.core.world import World

__all__ = ['Aim', 'AIM_KINDS', 'approach_direction', 'closest_approach_time', 'is_moving',
           'FLEE_COS', 'fleeing', 'lead_aim', 'lead_gain', 'lead_time', 'MIN_GAIN', 'MOVING_CHI2']

#: the words of ``aim_kind``: the sensed target (intercept none, or no estimate yet), the
#: intercept point, the horizon-clamped prediction, the closest approach (no intercept), and
#: the sensed target because the constant-velocity model does not fit it (a moving target that
#: turns, reverses or reacts: ``chase_planner.core.estimate.fits``), and the sensed target
#: because it flees along the free path, where leading gains less than :data:`MIN_GAIN`
AIM_KINDS = ('target', 'lead', 'horizon', 'closest', 'maneuver', 'fleeing')
#: lead gives way to pursuit where the closed form, unrolled along the free path to the
#: target, promises to save less than this share of pursuit's time (:func:`lead_gain`)
MIN_GAIN = 0.05
#: ... and only where the target runs away: its velocity within 45 degrees of the path's last
#: leg (a slow crosser, whose lead also saves less than MIN_GAIN, is still led)
FLEE_COS = math.sqrt(0.5)
#: lead aims ahead only when the estimated velocity differs from zero by more than this
#: squared Mahalanobis distance (chi-square, 2 dof, 99.9 %): a target that does not
#: significantly move (the paper's drift-free random walk) is aimed at where it is
MOVING_CHI2 = 13.8
#: fixed-point iterations of the path-length refinement
ITERATIONS = 6
#: the refinement stops when the time changes by less than this, s
TIME_TOL = 1e-3

PathLength = Callable[[Point, Point], Optional[float]]


def lead_time(chaser: Tuple[float, float], speed: float, target: Tuple[float, float],
              velocity: Tuple[float, float], horizon: float) -> Optional[float]:
    """
    Return the earliest t in [0, horizon] with |target + velocity t - chaser| <= speed t.

    With d = target - chaser, f(t) = |d + v t|^2 - s^2 t^2 = a t^2 + b t + c where
    a = |v|^2 - s^2, b = 2 d.v, c = |d|^2; the answer is the smallest t >= 0 with f(t) <= 0.

    :param chaser: the chaser position, m.
    :param speed: the chaser speed, m/s (>= 0).
    :param target: the target position now, m.
    :param velocity: the target velocity, m/s.
    :param horizon: the latest time considered, s.
    :return: the time, s, or None when the chaser cannot meet the target within the horizon.
    """
    dx, dy = target[0] - chaser[0], target[1] - chaser[1]
    vx, vy = velocity
    c = dx * dx + dy * dy
    if c == 0.0:
        return 0.0
    a = vx * vx + vy * vy - speed * speed
    b = 2.0 * (dx * vx + dy * vy)
    t: Optional[float] = None
    scale = max(vx * vx + vy * vy, speed * speed, 1e-300)
    if abs(a) <= 1e-12 * scale:           # equal speeds: f is linear
        if b < 0.0:
            t = -c / b
    else:
        disc = b * b - 4.0 * a * c
        if disc >= 0.0:
            root = math.sqrt(disc)
            q = -0.5 * (b + math.copysign(root, b))   # the stable pair of roots
            roots = sorted(r for r in ((q / a) if a else math.inf, (c / q) if q else math.inf)
                           if math.isfinite(r))
            if a < 0.0:                   # slower target: f <= 0 beyond the positive root
                t = next((r for r in roots if r >= 0.0), None)
            else:                         # faster target: f <= 0 between the roots
                t = roots[0] if roots and roots[0] >= 0.0 else None
    if t is None or not t <= horizon:
        return None
    return max(t, 0.0)


def is_moving(velocity: Tuple[float, float], cov: Sequence[Sequence[float]],
              threshold: float = MOVING_CHI2) -> bool:
    """
    Return True when ``velocity`` differs significantly from zero given its 2x2 covariance.

    The test is v' P^-1 v > ``threshold`` (a singular covariance: any non-zero velocity moves).
    """
    (a, b), (c, d) = cov[0][:2], cov[1][:2]
    vx, vy = velocity
    det = a * d - b * c
    if not det > 0.0:
        return vx != 0.0 or vy != 0.0
    return (d * vx * vx - (b + c) * vx * vy + a * vy * vy) / det > threshold


def closest_approach_time(chaser: Tuple[float, float], target: Tuple[float, float],
                          velocity: Tuple[float, float], horizon: float) -> float:
    """Return the t in [0, horizon] at which target + velocity t comes nearest the chaser."""
    dx, dy = target[0] - chaser[0], target[1] - chaser[1]
    vv = velocity[0] ** 2 + velocity[1] ** 2
    if vv == 0.0:
        return 0.0
    return min(max(-(dx * velocity[0] + dy * velocity[1]) / vv, 0.0), horizon)


def lead_gain(ratio: float, cos_angle: float) -> float:
    """
    Return interception's time over pure pursuit's for a slower target in free space.

    A target at ``ratio`` (< 1) of the chaser's speed whose velocity makes an angle with the
    line of sight from the chaser (cos 1: running straight away) is met in
    (k cos a + sqrt(1 - k^2 sin^2 a)) / (1 + k cos a) of the time pure pursuit takes (pure
    pursuit's capture time R (1 + k cos a) / (s (1 - k^2)); interception's the root of
    :func:`lead_time`). 1 when it runs straight away or straight at the chaser.

    :param ratio: the target's speed over the chaser's, 0 <= ratio < 1.
    :param cos_angle: the cosine of the angle, in [-1, 1].
    """
    k, c = float(ratio), min(max(float(cos_angle), -1.0), 1.0)
    if not 0.0 <= k < 1.0:
        raise ValueError(f'lead_gain needs 0 <= ratio < 1, got {ratio!r}')
    return (k * c + math.sqrt(max(1.0 - k * k * (1.0 - c * c), 0.0))) / (1.0 + k * c)


def approach_direction(world: World, chaser: Point, target: Point) -> Optional[Point]:
    """
    Return the unit direction in which the shortest free path from the chaser reaches the target.

    The straight line where it is free, else the last leg of the visibility graph's shortest
    path; None when the points coincide or no free path joins them.
    """
    if world.empty or world.segment_free(chaser, target):
        a = chaser
    else:
        path = shortest_path(world, chaser, target)
        if path is None or len(path) < 2:
            return None
        a = path[-2]
    dx, dy = target[0] - a[0], target[1] - a[1]
    n = math.hypot(dx, dy)
    return None if n == 0.0 else (dx / n, dy / n)


def fleeing(world: World, chaser: Point, speed: float, target: Point, velocity: Point) -> bool:
    """
    Return True when a slower target runs away along the free path so lead gains < MIN_GAIN.

    The free path to the target is unrolled into a line; :func:`lead_gain` of the angle between
    the target's velocity and the path's last leg is what lead could save there. Running away:
    that angle below 45 degrees (:data:`FLEE_COS`).
    """
    v = math.hypot(velocity[0], velocity[1])
    if not (speed > 0.0 and 0.0 < v < speed):
        return False
    d = approach_direction(world, chaser, target)
    if d is None:
        return False
    cos_angle = (velocity[0] * d[0] + velocity[1] * d[1]) / v
    return cos_angle > FLEE_COS and lead_gain(v / speed, cos_angle) > 1.0 - MIN_GAIN


@dataclass(frozen=True)
class Aim:
    """
    Where a tick plans towards.

    :param point: the aim, outside every obstacle interior.
    :param kind: one of :data:`AIM_KINDS`.
    :param time: the time ahead the aim is predicted for, s (0 for the target itself).
    """

    point: Point
    kind: str
    time: float = 0.0


def _at(target: Point, velocity: Point, t: float) -> Point:
    return (target[0] + velocity[0] * t, target[1] + velocity[1] * t)


def lead_aim(world: World, chaser: Point, speed: float, target: Point, velocity: Point,
             horizon: float, path_length: Optional[PathLength] = None) -> Aim:
    """
    Return the aim of intercept ``lead``: the earliest reachable predicted target position.

    :param world: the obstacles (inflated, as the chaser sees them).
    :param chaser: the chaser position (free).
    :param speed: the chaser speed, m/s (> 0).
    :param target: the estimated target position now.
    :param velocity: its estimated velocity, m/s.
    :param horizon: the furthest time ahead, s.
    :param path_length: the method's estimate of the free path length between two free
        points (None, or a function returning None: the straight line).
    :raises ValueError: a point or the velocity is not finite, or the speed or horizon is not
        finite and >= 0 (the horizon may be inf).
    """
    chaser = checked_point(chaser, 'chaser')
    target = checked_point(target, 'target')
    velocity = checked_point(velocity, 'target velocity')
    if not (math.isfinite(speed) and speed >= 0.0 and horizon >= 0.0):
        raise ValueError(f'lead_aim needs a finite speed >= 0 and a horizon >= 0, got '
                         f'{speed!r}, {horizon!r}')
    here = _free(world, chaser, target)       # where the target is (a boundary point if inside)
    if fleeing(world, chaser, speed, here, velocity):
        return Aim(here, 'fleeing', 0.0)
    t = lead_time(chaser, speed, target, velocity, horizon)
    if t is None:
        unclamped = lead_time(chaser, speed, target, velocity, math.inf)
        if unclamped is None:
            t, kind = closest_approach_time(chaser, target, velocity, horizon), 'closest'
        else:
            t, kind = horizon, 'horizon'
    else:
        kind = 'lead'
    if kind == 'lead' and path_length is not None and not world.empty and speed > 0.0:
        for _ in range(ITERATIONS):
            p = _free(world, chaser, _at(target, velocity, t))
            length = path_length(chaser, p)
            if length is None or not math.isfinite(length):
                break
            nxt = length / speed
            if nxt > horizon:
                t, kind = horizon, 'horizon'
                break
            if abs(nxt - t) < TIME_TOL:
                t = max(t, nxt)
                break
            t = max(t, nxt)
    p = _free(world, chaser, _at(target, velocity, t))
    if not world.empty and not world.same_region(chaser, p):
        return Aim(_free(world, chaser, target), 'target', 0.0)
    return Aim(p, kind, t)


def _free(world: World, chaser: Point, p: Point) -> Point:
    """Return ``p``, or the boundary point nearest it facing the chaser when it is inside."""
    if world.empty:
        return p
    i = world.obstacle_at(p)
    return p if i is None else world.nearest_boundary_point_from(i, p, chaser)
