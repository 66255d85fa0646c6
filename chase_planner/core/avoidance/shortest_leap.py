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

"""Shortest Leap (paper sec. III.A) with the pendulum threshold."""

import logging
from typing import Optional, Tuple

from chase_planner.core.avoidance.base import (
    Avoider, AVOIDING, CHASING, contact_tolerance, plan_direct, Step)
from chase_planner.core.geometry import dist, EPS, Point
from chase_planner.core.params import Method

_LOG = logging.getLogger(__name__)


class ShortestLeap(Avoider):
    """
    The paper's Shortest Leap method.

    Each tick the direct step is tried first. When segment C -> NEXT enters an obstacle at
    INSC_POINT P (distance d), the chaser walks the boundary from P both ways by the remaining
    budget h - d, reaching A (ring order) and B (against it), and goes to A iff
    |A - T| <= |B - T|. Ticks that move along one obstacle's boundary have a direction; when the
    direction flips on ``pendulum_threshold`` consecutive ticks (the pendulum of Fig. 3), it is
    locked and the chaser follows the boundary without re-choosing until the straight line to T
    no longer enters that obstacle. As in the paper, it never declares the target unreachable.
    """

    name = Method.SHORTEST_LEAP

    def __init__(self, world, config) -> None:
        super().__init__(world, config)
        self.reset()

    def reset(self) -> None:
        """Forget the last direction, the flip count and the lock."""
        self._last: Optional[Tuple[int, int]] = None  # (obstacle, direction) of the last tick
        self._flips = 0
        self._lock: Optional[Tuple[int, int]] = None

    def carry(self, old, new, position: Point) -> bool:
        """
        Keep the last direction, the flip count and the lock while their obstacle is still there.

        With a laser scanner the World changes on most scans (docs/design.md section 27), by
        cells newly seen and, with range noise, by cells that a noisy hit marks or a few scans
        clear on the obstacle's face; starting afresh on each would forget the pendulum count
        and release the lock scan after scan, and the pendulum of Fig. 3 came back. The state
        is kept when the obstacle it refers to has a successor in ``new``
        (:meth:`World.successor`: the obstacle that covers at least half of it) and, while
        locked, the chaser is within one step h of the successor's boundary (the boundary it
        follows; the locked walk starts from its nearest point); the obstacle indices are
        translated to ``new`` (the direction keeps its sense: every ring has the obstacle on
        its left).
        """
        if self._last is None and self._lock is None:
            return False            # nothing to keep
        succ = {}
        for i in {s[0] for s in (self._last, self._lock) if s is not None}:
            j = new.successor(old, i)
            if j is None:
                return False
            succ[i] = j
        if self._lock is not None and not new.on_boundary(
                succ[self._lock[0]], position, self.config.chaser_step):
            return False
        if self._last is not None:
            self._last = (succ[self._last[0]], self._last[1])
        if self._lock is not None:
            self._lock = (succ[self._lock[0]], self._lock[1])
        self.world = new
        return True

    @property
    def locked(self) -> bool:
        """Return True while the pendulum lock is engaged."""
        return self._lock is not None

    def step(self, position: Point, aim: Point) -> Step:
        """Plan one tick (eqs. 3-8, then the two-way leap)."""
        h = self.config.chaser_step
        if self._lock is not None:
            index, direction = self._lock
            if self.world.segment_free(position, aim, index):
                _LOG.info('pendulum lock released on obstacle %d', index)
                self._lock = None
                self._last = None
                self._flips = 0
            else:
                pos = self.world.locate(index, position)
                _, walked = self.world.walk(pos, direction * h)
                return Step((position,) + walked[1:], AVOIDING, pendulum_locked=True)
        plan = plan_direct(self.world, position, aim, h)
        if plan.entry is None:
            moved = (position, plan.next_point)
            self._note_direction(moved)
            return Step(moved, CHASING, pendulum_locked=False)
        entry = plan.entry
        budget = max(h - entry.distance, 0.0)
        pos = self.world.locate(entry.index, entry.point)
        _, to_a = self.world.walk(pos, budget)
        _, to_b = self.world.walk(pos, -budget)
        direction = 1 if dist(to_a[-1], aim) <= dist(to_b[-1], aim) else -1
        leap = to_a if direction > 0 else to_b
        head = (position,) if entry.distance <= EPS else (position, entry.point)
        moved = head + leap[1:]
        self._count(entry.index, direction)
        return Step(moved, AVOIDING, pendulum_locked=self._lock is not None)

    def _note_direction(self, moved: Tuple[Point, ...]) -> None:
        """Give a direct move along one boundary its direction, so sliding counts as leaping."""
        start, end = moved[0], moved[-1]
        if dist(start, end) <= EPS:
            return
        tol = contact_tolerance(self.config.chaser_step)
        for index in self.world.near_obstacles(start, tol):
            if self.world.on_boundary(index, end, tol):
                a = self.world.locate(index, start)
                b = self.world.locate(index, end)
                if a.ring == b.ring:
                    d = self.world.boundary_distance(a, b)
                    if abs(d) > EPS:
                        self._count(index, 1 if d > 0 else -1)
                        return
        self._last = None
        self._flips = 0

    def _count(self, index: int, direction: int) -> None:
        if self._last is not None and self._last[0] == index and self._last[1] != direction:
            self._flips += 1
        else:
            self._flips = 0
        self._last = (index, direction)
        threshold = self.config.pendulum_threshold
        if threshold > 0 and self._flips >= threshold:
            _LOG.info('pendulum: %d flips on obstacle %d, direction locked', self._flips, index)
            self._lock = (index, direction)
