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
Target motion models: the paper's random walk (eqs. 1-2), a static target, waypoints.

The purposeful motions (constant velocity, correlated walk, patrol, evader) are in
``chase_planner.core.motions``, whose ``make_motion`` builds every motion by name (this
module's builds the first three).
"""

from abc import ABC, abstractmethod
import logging
import math
from typing import Any, List, Optional, Sequence, Tuple

from chase_planner.core.geometry import (
    checked_point, dist, MAX_COORDINATE, Point, shown, step_towards)
from chase_planner.core.world import World
import numpy as np

__all__ = ['bounds_around', 'make_motion', 'Motion', 'MOTIONS', 'RandomWalk', 'Static',
           'Waypoints']

_LOG = logging.getLogger(__name__)

Bounds = Tuple[float, float, float, float]


def _check_bounds(bounds: Optional[Sequence[float]]) -> Optional[Bounds]:
    if bounds is None:
        return None
    error = ValueError(f'bounds must be [xmin, ymin, xmax, ymax] of real numbers in the working '
                       f'range with xmin < xmax and ymin < ymax, got {shown(bounds)}')
    if not isinstance(bounds, (list, tuple, np.ndarray)) or len(bounds) != 4:
        raise error
    try:
        lo = checked_point((bounds[0], bounds[1]))
        hi = checked_point((bounds[2], bounds[3]))
    except ValueError:
        raise error from None
    if lo[0] >= hi[0] or lo[1] >= hi[1]:
        raise error
    return (lo[0], lo[1], hi[0], hi[1])


def bounds_around(polygons: Sequence[Any], points: Sequence[Point] = (),
                  margin: float = 0.2, min_margin: float = 1.0) -> Optional[Bounds]:
    """
    Return the box around some polygons and points, grown by a margin on every side.

    The margin is ``margin`` times the box's larger side, at least ``min_margin`` metres.

    :param polygons: shapely geometries (a map's obstacles)
    :param points: further points the box must hold (a start position)
    :return: ``(xmin, ymin, xmax, ymax)``, or None when there is nothing to go by
    """
    xs: List[float] = [float(p[0]) for p in points]
    ys: List[float] = [float(p[1]) for p in points]
    for g in polygons:
        x0, y0, x1, y1 = g.bounds
        xs += [x0, x1]
        ys += [y0, y1]
    if not xs:
        return None
    pad = max(min_margin, margin * max(max(xs) - min(xs), max(ys) - min(ys)))
    return (min(xs) - pad, min(ys) - pad, max(xs) + pad, max(ys) + pad)


class Motion(ABC):
    """A target that moves one step per tick; obstacle-aware when given a world."""

    def __init__(self, start: Point, world: Optional[World] = None,
                 bounds: Optional[Sequence[float]] = None) -> None:
        self._position = checked_point(start, 'target start')
        self.world = world if world is not None else World()
        self.bounds = _check_bounds(bounds)
        # A start inside an obstacle is allowed: the planner reports it (target_in_obstacle).
        start = self._position
        b = self.bounds
        if b is not None and not (b[0] <= start[0] <= b[2] and b[1] <= start[1] <= b[3]):
            raise ValueError(f'target start {self._position} is outside the bounds '
                             f'{list(b)}: no step could ever be taken')

    @property
    def position(self) -> Point:
        """Return the current target position."""
        return self._position

    def allowed(self, p: Point) -> bool:
        """
        Return True when ``p`` is inside the bounds and outside every obstacle interior.

        A point outside the working range (``MAX_COORDINATE``) is never allowed.
        """
        if not (abs(p[0]) <= MAX_COORDINATE and abs(p[1]) <= MAX_COORDINATE):
            return False
        b = self.bounds
        if b is not None and not (b[0] <= p[0] <= b[2] and b[1] <= p[1] <= b[3]):
            return False
        return self.world.is_free(p)

    def set_world(self, world: World) -> None:
        """Replace the obstacles the target avoids."""
        self.world = world

    def set_chaser(self, chaser: Optional[Point]) -> None:
        """Tell the target where the chaser is (only an evader uses it)."""

    @abstractmethod
    def step(self) -> Point:
        """Move one tick and return the new position."""


class Static(Motion):
    """A target that never moves."""

    def step(self) -> Point:
        """Stay."""
        return self._position


class RandomWalk(Motion):
    """
    The paper's random walk (eqs. 1-2).

    X' = X + g cos(alpha), Y' = Y + g sin(alpha) with g ~ U[0, a] and alpha ~ U[0, 2 pi), drawn
    from a seeded numpy Generator. A step that ends in or crosses an obstacle, or leaves the
    bounds, is drawn again, at most ``max_tries`` times; then the target stays this tick.

    :param max_step: a, the largest step per tick, metres (>= 0).
    :param seed: seed of the numpy Generator: equal seeds give equal walks.
    """

    def __init__(self, start: Point, max_step: float, world: Optional[World] = None,
                 bounds: Optional[Sequence[float]] = None, seed: int = 0,
                 max_tries: int = 100) -> None:
        super().__init__(start, world, bounds)
        if not (math.isfinite(max_step) and max_step >= 0):
            raise ValueError(f'max_step must be finite and >= 0, got {max_step!r}')
        self.max_step = float(max_step)
        self.max_tries = int(max_tries)
        self.rng = np.random.default_rng(seed)

    def step(self) -> Point:
        """Draw one step of eqs. 1-2 (redrawn while it is not allowed)."""
        x, y = self._position
        for _ in range(self.max_tries):
            g = self.rng.uniform(0.0, self.max_step)
            alpha = self.rng.uniform(0.0, 2.0 * math.pi)
            nxt = (x + g * math.cos(alpha), y + g * math.sin(alpha))
            if self.allowed(nxt) and self.world.segment_free(self._position, nxt):
                self._position = nxt
                return nxt
        _LOG.debug('random walk: no allowed step in %d tries, target stays', self.max_tries)
        return self._position


class Waypoints(Motion):
    """
    A target that moves at ``max_step`` per tick through waypoints, cycling.

    Legs that would cross an obstacle are not checked: the waypoints are the user's.
    """

    def __init__(self, start: Point, max_step: float, waypoints: Sequence[Point],
                 world: Optional[World] = None, bounds: Optional[Sequence[float]] = None
                 ) -> None:
        super().__init__(start, world, bounds)
        if not isinstance(waypoints, (list, tuple)) or not waypoints:
            raise ValueError('waypoints must be a non-empty list of [x, y] points')
        pts = [checked_point(p, f'waypoint {k}') for k, p in enumerate(waypoints)]
        self.max_step = float(max_step)
        self.waypoints = tuple(pts)
        self._next = 0

    def step(self) -> Point:
        """Move up to ``max_step`` towards the next waypoint."""
        left = self.max_step
        pos = self._position
        for _ in range(len(self.waypoints) + 1):
            goal = self.waypoints[self._next]
            d = dist(pos, goal)
            if d > left:
                pos = step_towards(pos, goal, left)
                break
            pos, left = goal, left - d
            self._next = (self._next + 1) % len(self.waypoints)
            if left <= 0.0:
                break
        self._position = pos
        return pos


MOTIONS = ('random_walk', 'static', 'waypoints',
           # targets that move with purpose (core/motions.py)
           'constant_velocity', 'correlated_walk', 'patrol', 'evader')


def make_motion(kind: str, start: Point, max_step: float = 0.0, world: Optional[World] = None,
                bounds: Optional[Sequence[float]] = None, seed: int = 0,
                waypoints: Sequence[Point] = ()) -> Motion:
    """Build a motion model by name (``random_walk``, ``static`` or ``waypoints``)."""
    if kind == 'random_walk':
        return RandomWalk(start, max_step, world, bounds, seed)
    if kind == 'static':
        return Static(start, world, bounds)
    if kind == 'waypoints':
        return Waypoints(start, max_step, waypoints, world, bounds)
    if kind in MOTIONS:
        raise ValueError(f'target motion {kind!r} is built by '
                         'chase_planner.core.motions.make_motion')
    raise ValueError(f'unknown target motion {kind!r}; choose one of {", ".join(MOTIONS)}')
