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
What every avoidance method shares: the Avoider interface and the direct step.

The :class:`~chase_planner.core.pursuit.Pursuer` handles sensing, capture, the
target-in-obstacle aim and the reachability guard (docs/design.md rules 1, 2, 4b and 7); an
:class:`Avoider` only plans one tick of motion from the chaser towards the aim point. The
methods are listed in ``chase_planner.core.avoidance.METHODS``.
"""

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Optional, Tuple

from chase_planner.core.geometry import dist, Point, step_towards
from chase_planner.core.params import Method, PlannerConfig
from chase_planner.core.status import Status
from chase_planner.core.world import Entry, World

__all__ = ['Avoider', 'contact_tolerance', 'DirectPlan', 'hold', 'plan_direct', 'Step']

#: the step status words an avoider may return
CHASING, AVOIDING, UNREACHABLE = Status.CHASING, Status.AVOIDING, Status.UNREACHABLE


@dataclass(frozen=True)
class Step:
    """
    One tick of motion planned by an avoider.

    :param moved: polyline travelled, starting at the chaser position; length <= h.
    :param status: CHASING, AVOIDING or UNREACHABLE (then ``moved`` holds the position).
    :param plan: the committed path beyond this tick, if any (starts where ``moved`` ends).
    :param pendulum_locked: Shortest Leap's pendulum lock is engaged.
    :param flags: further words the tick reports (e.g. ``grid_no_path``), in
        ``TickResult.flags``.
    """

    moved: Tuple[Point, ...]
    status: Status
    plan: Tuple[Point, ...] = ()
    pendulum_locked: bool = False
    flags: Tuple[str, ...] = ()


class Avoider(ABC):
    """One chase's planning method; holds the method's state between ticks."""

    #: the value of the ``method`` parameter that selects this class
    name: Method

    def __init__(self, world: World, config: PlannerConfig) -> None:
        self.world = world
        self.config = config

    @abstractmethod
    def step(self, position: Point, aim: Point) -> Step:
        """Plan one tick from ``position`` towards ``aim`` (the sensed target or its proxy)."""

    def reset(self) -> None:
        """Forget the method's state (obstacles changed, or the chaser was moved)."""

    def carry(self, old: World, new: World, position: Point) -> bool:
        """
        Take the new World keeping the method's state, if that state still holds in it.

        :meth:`Pursuer.set_world <chase_planner.core.pursuit.Pursuer.set_world>` asks this
        first; False (the default: a method with nothing worth keeping, or whose state may not
        survive) makes it start the method afresh in ``new``. A method that returns True has
        set ``self.world`` to ``new`` and translated its state (obstacle indices) to it.

        :param old: the World the state was made in.
        :param new: the World that replaces it.
        :param position: the chaser's position.
        """
        return False

    def path_length(self, a: Point, b: Point) -> Optional[float]:
        """
        Return the method's estimate of the free path length from ``a`` to ``b`` (intercept lead).

        None: the method has none (intercept lead then uses the straight line).
        """
        return None


def hold(position: Point, status: Status) -> Step:
    """Return a step that stays where it is."""
    return Step((position,), status)


@dataclass(frozen=True)
class DirectPlan:
    """
    The direct step, its inside correction and its segment check (docs/design.md rules 3-5).

    :param next_point: NEXT POINT after eq. 7's correction.
    :param entry: INSC_POINT of segment C -> NEXT (eq. 8), or None when it is free.
    """

    next_point: Point
    entry: Optional[Entry]


def contact_tolerance(h: float) -> float:
    """
    Return how near a boundary the chaser counts as standing on it, for a step ``h``.

    A robot that reports its pose (``pose_feedback``) is never exactly where it was sent; one
    hundredth of a step keeps such a robot "on the boundary" it is following.
    """
    return max(1e-7, 0.01 * h)


def plan_direct(world: World, c: Point, t: Point, h: float) -> DirectPlan:
    """
    Plan the paper's direct step from ``c`` towards ``t`` (eqs. 3-8).

    NEXT = C + h (T - C) / r (eqs. 5-6). If NEXT falls inside an obstacle (ray casting), it is
    replaced by the point of the circle (C, h) on that obstacle's boundary nearest T (eq. 7,
    solved on edges, not only vertices). Then the segment C -> NEXT is checked: the first point
    where it enters an interior is INSC_POINT (eq. 8).

    The correction applies when the chaser is not already on that obstacle's boundary. From
    the boundary, a direct step into the obstacle enters it at C itself (d = 0) and the
    avoidance method takes over with the whole budget h; otherwise eq. 7 would slide the chaser
    along the edge back and forth without ever invoking the avoidance.
    """
    nxt = step_towards(c, t, h)
    inside = world.obstacle_at(nxt)
    if inside is not None and not world.on_boundary(inside, c, contact_tolerance(h)):
        crossings = world.circle_boundary_points(inside, c, h)
        if crossings:
            nxt = min((p for p, _ in crossings), key=lambda p: dist(p, t))
    return DirectPlan(nxt, world.first_entry(c, nxt))
