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
D* Lite (Koenig & Likhachev 2002) on an 8-connected grid: the grid planner the paper cites.

The grid has cells of ``grid_resolution`` metres. A cell is blocked when its centre lies inside
an obstacle interior; an edge between two neighbouring cells is blocked when the segment
between their centres enters an interior (``World.segment_free``), so a grid edge that clips an
obstacle corner is never taken. Only edges next to an obstacle need that test: a segment between
two centres lies in the two cells' squares, so when neither square meets an obstacle it is free.
Edges are tested lazily, the first time the search asks for them, and cached per World.

D* Lite searches from the goal towards the start, keeping g = cost to the goal, and absorbs the
*start's* motion with the key modifier km (km += h(s_last, s_start), the paper's Fig. 3), so a
chaser moving along its path replans almost for free. A moving *goal* changes every g value:
here the search is re-initialized whenever the target's cell changes (counted in
:attr:`DStarLite.replans`). That is the option the paper's comparison is about (the grid methods
"explore cells based on their cost" again and again); the alternative of swapping roles (root at
the chaser) only moves the problem, because the chaser moves every tick too, and Moving Target
D* Lite (Sun, Yeoh & Koenig 2010) is beyond a baseline.

The chaser follows the grid path: from where it stands to the next cell centre, from centre to
centre, and from the goal cell's centre to the aim, h per tick.

A grid can miss a way that the polygons leave (a gap narrower than about two cells). Then the
tick reports the flag ``grid_no_path`` and takes the exact shortest path of the polygons
instead (the ``visibility`` method's step); only when that finds no path either, the polygons
leave none and the tick is UNREACHABLE. The status word never blames the grid.
"""

import heapq
import logging
import math
from typing import Dict, List, Optional, Tuple
import weakref

from chase_planner.core.avoidance.base import Avoider, AVOIDING, CHASING, Step
from chase_planner.core.avoidance.visibility import Visibility
from chase_planner.core.geometry import (
    dist, drop_polyline, Point, polyline_length, truncate_polyline)
from chase_planner.core.params import Method
from chase_planner.core.world import World
import numpy as np
import shapely

_LOG = logging.getLogger(__name__)

_INF = math.inf
_SQRT2 = math.sqrt(2.0)
_OFFSETS = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1))
#: cells of margin around the obstacles and the points a grid covers
_MARGIN = 8
#: the most cells one grid may have (a target far away must not exhaust memory)
MAX_CELLS = 4_000_000
#: grids kept per World (a moving target needs a new extent now and then)
_KEEP_GRIDS = 2
#: grid extents are rounded up to multiples of this many cells (so grids are shared)
_SNAP = 32

_GRIDS: 'weakref.WeakKeyDictionary[World, Dict[tuple, Grid]]' = weakref.WeakKeyDictionary()


class Grid:
    """
    An 8-connected occupancy grid over a World, with lazily tested, cached edges.

    :param world: the obstacles.
    :param res: cell size, metres.
    :param origin: (x, y) of the grid's lower-left corner.
    :param shape: (nx, ny) cells.
    """

    def __init__(self, world: World, res: float, origin: Tuple[float, float],
                 shape: Tuple[int, int]) -> None:
        self.world = world
        self.res = res
        self.x0, self.y0 = origin
        self.nx, self.ny = shape
        n = self.nx * self.ny
        self.near = np.zeros(n, dtype=bool)
        self.blocked = np.zeros(n, dtype=bool)
        for poly in world.obstacles:
            bx0, by0, bx1, by1 = poly.bounds
            i0 = max(int(math.floor((bx0 - self.x0) / res)) - 1, 0)
            i1 = min(int(math.floor((bx1 - self.x0) / res)) + 1, self.nx - 1)
            j0 = max(int(math.floor((by0 - self.y0) / res)) - 1, 0)
            j1 = min(int(math.floor((by1 - self.y0) / res)) + 1, self.ny - 1)
            if i1 < i0 or j1 < j0:
                continue
            ii, jj = np.meshgrid(np.arange(i0, i1 + 1), np.arange(j0, j1 + 1))
            ii, jj = ii.ravel(), jj.ravel()
            xs, ys = self.x0 + ii * res, self.y0 + jj * res
            boxes = shapely.box(xs, ys, xs + res, ys + res)
            hit = shapely.intersects(poly, boxes)
            ids = jj[hit] * self.nx + ii[hit]
            self.near[ids] = True
            inside = shapely.contains_xy(poly, xs[hit] + 0.5 * res, ys[hit] + 0.5 * res)
            self.blocked[ids[inside]] = True
        self._succ: Dict[int, Tuple[Tuple[int, float], ...]] = {}
        self.edge_tests = 0

    @classmethod
    def of(cls, world: World, res: float, points: Tuple[Point, ...]) -> 'Grid':
        """Return a cached grid over ``world`` that covers ``points`` (built on first use)."""
        xs = [p[0] for p in points]
        ys = [p[1] for p in points]
        b = world.bounds()
        if b is not None:
            xs += [b[0], b[2]]
            ys += [b[1], b[3]]
        m = _MARGIN * res
        span = _SNAP * res
        x0 = math.floor((min(xs) - m) / span) * span
        y0 = math.floor((min(ys) - m) / span) * span
        nx = int(math.ceil((max(xs) + m - x0) / span)) * _SNAP
        ny = int(math.ceil((max(ys) + m - y0) / span)) * _SNAP
        key = (res, x0, y0, nx, ny)
        grids = _GRIDS.setdefault(world, {})
        g = grids.pop(key, None)
        if g is None:
            if nx * ny > MAX_CELLS:
                raise ValueError(
                    f'dstar_lite: a {nx} x {ny} grid at {res:g} m would cover the chaser, the '
                    f'target and the obstacles; more than {MAX_CELLS:,} cells: raise '
                    f'grid_resolution')
            g = cls(world, res, (x0, y0), (nx, ny))
        grids[key] = g                      # most recent last
        while len(grids) > _KEEP_GRIDS:
            del grids[next(iter(grids))]
        return g

    def covers(self, p: Point) -> bool:
        """Return True when ``p`` lies at least a margin inside the grid."""
        m = 2 * self.res
        return (self.x0 + m <= p[0] <= self.x0 + self.nx * self.res - m
                and self.y0 + m <= p[1] <= self.y0 + self.ny * self.res - m)

    def cell(self, p: Point) -> int:
        """Return the id of the cell holding ``p``."""
        i = min(max(int((p[0] - self.x0) // self.res), 0), self.nx - 1)
        j = min(max(int((p[1] - self.y0) // self.res), 0), self.ny - 1)
        return j * self.nx + i

    def centre(self, s: int) -> Point:
        """Return the centre of cell ``s``."""
        j, i = divmod(s, self.nx)
        return (self.x0 + (i + 0.5) * self.res, self.y0 + (j + 0.5) * self.res)

    def h(self, a: int, b: int) -> float:
        """Return the octile distance between two cells (consistent on this grid), metres."""
        ja, ia = divmod(a, self.nx)
        jb, ib = divmod(b, self.nx)
        dx, dy = abs(ia - ib), abs(ja - jb)
        return self.res * (max(dx, dy) + (_SQRT2 - 1.0) * min(dx, dy))

    def succ(self, s: int) -> Tuple[Tuple[int, float], ...]:
        """Return the traversable neighbours of ``s`` and the edge costs (cached)."""
        got = self._succ.get(s)
        if got is not None:
            return got
        out: List[Tuple[int, float]] = []
        if not self.blocked[s]:
            j, i = divmod(s, self.nx)
            cs = self.centre(s)
            for di, dj in _OFFSETS:
                ii, jj = i + di, j + dj
                if not (0 <= ii < self.nx and 0 <= jj < self.ny):
                    continue
                v = jj * self.nx + ii
                if self.blocked[v]:
                    continue
                if self.near[s] or self.near[v]:
                    self.edge_tests += 1
                    if not self.world.segment_free(cs, self.centre(v)):
                        continue
                out.append((v, self.res * (_SQRT2 if di and dj else 1.0)))
        got = tuple(out)
        self._succ[s] = got
        return got

    def anchor(self, p: Point) -> Optional[int]:
        """
        Return the free cell nearest ``p`` joined to it by a free segment, or None.

        Candidates are ``p``'s own cell and the 8 around it.
        """
        s = self.cell(p)
        j, i = divmod(s, self.nx)
        cands = []
        for k, (di, dj) in enumerate(((0, 0),) + _OFFSETS):
            ii, jj = i + di, j + dj
            if 0 <= ii < self.nx and 0 <= jj < self.ny:
                v = jj * self.nx + ii
                if not self.blocked[v]:
                    cands.append((dist(p, self.centre(v)), k, v))
        for _, _, v in sorted(cands):  # ties (p on a cell edge) go to p's own cell
            if self.world.segment_free(p, self.centre(v)):
                return v
        return None


class _DStarLite:
    """The D* Lite search (Koenig & Likhachev 2002, Fig. 3) with lazy heap deletion."""

    def __init__(self, grid: Grid, start: int, goal: int) -> None:
        self.grid = grid
        self.start = start
        self.last = start
        self.goal = goal
        self.km = 0.0
        self.g: Dict[int, float] = {}
        self.rhs: Dict[int, float] = {goal: 0.0}
        self.heap: List[Tuple[float, float, int]] = []
        self.queued: Dict[int, Tuple[float, float]] = {}
        self.expansions = 0
        self._push(goal, (grid.h(start, goal), 0.0))

    def _push(self, s: int, k: Tuple[float, float]) -> None:
        self.queued[s] = k
        heapq.heappush(self.heap, (k[0], k[1], s))

    def key(self, s: int) -> Tuple[float, float]:
        m = min(self.g.get(s, _INF), self.rhs.get(s, _INF))
        return (m + self.grid.h(self.start, s) + self.km, m)

    def _top(self) -> Tuple[float, float, int]:
        heap = self.heap
        while heap:
            k1, k2, s = heap[0]
            if self.queued.get(s) == (k1, k2):
                return k1, k2, s
            heapq.heappop(heap)
        return _INF, _INF, -1

    def update(self, u: int) -> None:
        g, rhs = self.g, self.rhs
        if u != self.goal:
            best = _INF
            for v, c in self.grid.succ(u):
                x = c + g.get(v, _INF)
                if x < best:
                    best = x
            rhs[u] = best
        self.queued.pop(u, None)
        if g.get(u, _INF) != rhs.get(u, _INF):
            self._push(u, self.key(u))

    def move_start(self, start: int) -> None:
        """Move the start (the chaser moved): km += h(s_last, s_start)."""
        if start != self.start:
            self.km += self.grid.h(self.last, start)
            self.last = start
            self.start = start

    def compute(self) -> None:
        """ComputeShortestPath: expand until the start is consistent and not above the queue."""
        g, rhs = self.g, self.rhs
        while True:
            k1, k2, u = self._top()
            ks = self.key(self.start)
            if not ((k1, k2) < ks or rhs.get(self.start, _INF) != g.get(self.start, _INF)):
                return
            if u < 0:
                return
            heapq.heappop(self.heap)
            del self.queued[u]
            self.expansions += 1
            knew = self.key(u)
            if (k1, k2) < knew:
                self._push(u, knew)
            elif g.get(u, _INF) > rhs.get(u, _INF):
                g[u] = rhs[u]
                for v, _ in self.grid.succ(u):
                    self.update(v)
            else:
                g[u] = _INF
                for v, _ in self.grid.succ(u):
                    self.update(v)
                self.update(u)

    def path(self) -> Optional[List[int]]:
        """Follow argmin c + g from the start to the goal, or None."""
        if self.g.get(self.start, _INF) == _INF:
            return None
        cells = [self.start]
        s = self.start
        seen = {s}
        while s != self.goal:
            best, nxt = _INF, -1
            for v, c in self.grid.succ(s):
                x = c + self.g.get(v, _INF)
                if x < best:
                    best, nxt = x, v
            if nxt < 0 or nxt in seen:
                return None
            cells.append(nxt)
            seen.add(nxt)
            s = nxt
        return cells


class DStarLite(Avoider):
    """
    D* Lite on an 8-connected grid at ``grid_resolution``, following the grid path h a tick.

    Each tick: the goal cell is the free cell nearest the aim that a free segment joins to it;
    the start cell is the next cell of the path being followed (or the nearest joinable one).
    A changed goal cell re-initializes the search (a replan, :attr:`replans`); otherwise the
    start's move only bumps km. No path on the grid (or no free cell joinable to the chaser or
    the aim): the flag ``grid_no_path`` and the visibility method's step, UNREACHABLE only when
    the polygons leave no path either.
    """

    name = Method.DSTAR_LITE

    def __init__(self, world: World, config) -> None:
        super().__init__(world, config)
        self.replans = 0
        self.fallbacks = 0
        self._exact = Visibility(world, config)
        self.reset()

    def reset(self) -> None:
        """Forget the search and the path being followed."""
        self._search: Optional[_DStarLite] = None
        self._grid: Optional[Grid] = None
        self._next: Optional[int] = None
        self.expansions = 0

    def step(self, position: Point, aim: Point) -> Step:
        """Plan one tick along the grid path."""
        h = self.config.chaser_step
        grid = self._grid
        if grid is None or not (grid.covers(position) and grid.covers(aim)):
            grid = Grid.of(self.world, self.config.grid_resolution, (position, aim))
            if grid is not self._grid:
                self._search = None
                self._next = None
            self._grid = grid
        goal = grid.anchor(aim)
        start = self._next if self._next is not None else grid.anchor(position)
        if goal is None or start is None:
            return self._no_grid_path(position, aim)
        search = self._search
        if search is None or search.goal != goal:
            search = _DStarLite(grid, start, goal)
            self._search = search
            self.replans += 1
        else:
            search.move_start(start)
        before = search.expansions
        search.compute()
        self.expansions += search.expansions - before
        cells = search.path()
        if cells is None:
            return self._no_grid_path(position, aim)
        pts = [position] + [grid.centre(s) for s in cells]
        direct = start == goal and self.world.segment_free(position, aim)
        if direct:
            pts = [position]
        if dist(pts[-1], aim) > 0.0:
            pts.append(aim)
        path = tuple(pts)
        moved = truncate_polyline(path, h)
        rest = drop_polyline(path, h) if polyline_length(path) > h else ()
        self._next = None if direct else self._following(path, cells, h)
        status = AVOIDING if any(grid.near[s] for s in cells) else CHASING
        return Step(moved, status, plan=rest if len(rest) > 1 else ())

    def _no_grid_path(self, position: Point, aim: Point) -> Step:
        """Take the exact shortest path's step where the grid has none (flag grid_no_path)."""
        self._next = None
        self.fallbacks += 1
        _LOG.debug('dstar_lite: no grid path at %g m from %s to %s; visibility step',
                   self.config.grid_resolution, position, aim)
        step = self._exact.step(position, aim)
        return Step(step.moved, step.status, step.plan, flags=('grid_no_path',))

    @staticmethod
    def _following(path: Tuple[Point, ...], cells: List[int], h: float) -> Optional[int]:
        """Return the first path cell whose centre lies beyond the first h of ``path``."""
        along = 0.0
        for k in range(1, len(path)):
            along += dist(path[k - 1], path[k])
            if along > h + 1e-12:
                return cells[k - 1] if k - 1 < len(cells) else None
        return None


__all__ = ['DStarLite', 'Grid']
