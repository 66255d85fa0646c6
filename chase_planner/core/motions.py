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
Targets that move with purpose (docs/design.md section 13): each seeded, bounded, in free space.

* :class:`ConstantVelocity`: straight at ``max_step`` per tick, turning now and then
  (probability :data:`TURN_PROBABILITY` per tick) by a seeded angle of at most
  :data:`TURN_ANGLE` either way; a blocked step turns by the smallest angle that frees it
  (multiples of :data:`DEFLECT_STEP`): a car or a boat that keeps its course and follows a
  kerb or a coast it meets.
* :class:`CorrelatedWalk`: the heading drifts by a normal angle (:data:`HEADING_SIGMA`) each
  tick, at ``max_step``; a blocked step draws a new heading.
* :class:`Patrol`: a closed circuit of waypoints, each leg the shortest free path between its
  ends (the visibility graph of the target's world), walked at ``max_step`` per tick (a step
  ends at a corner of the route), cycling.
  Without waypoints the circuit is a square of side :data:`PATROL_SIDE` with one corner at the
  start, turned by a seeded angle and kept inside the bounds.
* :class:`Evader`: each tick the step of length up to ``max_step`` (of :data:`EVADER_HEADINGS`
  headings, seeded offset, or standing still) that ends farthest from the chaser, measured
  along the free path (the straight line where the chaser sees the point, else the visibility
  graph's geodesic distance), less :data:`HUG` times how much farther than one step it is from
  the nearest obstacle: the man of the lion-and-man game, who keeps a pillar between himself
  and the lion and rounds its corners. The chaser's position is passed in
  (:meth:`Evader.set_chaser`).

A step is taken only when it ends inside the bounds, outside every obstacle interior, and its
segment is free (:meth:`~chase_planner.core.target.Motion.allowed`, ``World.segment_free``);
otherwise the target draws again, at most ``max_tries`` times, then stays.
"""

import heapq
import logging
import math
from typing import Dict, List, Optional, Sequence, Tuple

from chase_planner.core import target
from chase_planner.core.avoidance.visibility import _tangent, shortest_path, VisibilityGraph
from chase_planner.core.geometry import checked_point, dist, Point, step_towards
from chase_planner.core.target import Motion, MOTIONS
from chase_planner.core.world import World
import numpy as np
import shapely

__all__ = ['ConstantVelocity', 'CorrelatedWalk', 'Evader', 'make_motion', 'MOTIONS', 'Patrol',
           'square_circuit']

_LOG = logging.getLogger(__name__)

#: constant_velocity: the chance per tick of a turn (at 10 Hz one every 20 s on average:
#: "occasional", rarer than a chase lasts)
TURN_PROBABILITY = 0.005
#: constant_velocity: the largest turn either way, rad (a turn, never a reversal)
TURN_ANGLE = 0.5 * math.pi
#: constant_velocity: a blocked step tries headings this many radians apart, nearest first
DEFLECT_STEP = math.radians(5.0)
#: correlated_walk: standard deviation of the heading's change per tick, rad
HEADING_SIGMA = 0.3
#: patrol without waypoints: the side of the square circuit, m
PATROL_SIDE = 12.0
#: evader: the headings tried each tick
EVADER_HEADINGS = 24
#: evader: the weight of its distance from the nearest obstacle beyond one step (> 1: it hugs
#: obstacles)
HUG = 1.25
#: evader: distances from obstacles beyond one step count up to this, m
HUG_RANGE = 5.0


def _check_step(max_step: float) -> float:
    if not (math.isfinite(max_step) and max_step >= 0):
        raise ValueError(f'max_step must be finite and >= 0, got {max_step!r}')
    return float(max_step)


class _Heading(Motion):
    """A target that goes at ``max_step`` along a heading it changes by its own rule."""

    def __init__(self, start: Point, max_step: float, world: Optional[World] = None,
                 bounds: Optional[Sequence[float]] = None, seed: int = 0,
                 max_tries: int = 100) -> None:
        super().__init__(start, world, bounds)
        self.max_step = _check_step(max_step)
        self.max_tries = int(max_tries)
        self.rng = np.random.default_rng(seed)
        self.heading = float(self.rng.uniform(0.0, 2.0 * math.pi))

    def _turn(self) -> None:
        """Change the heading before the step (the subclass's rule)."""

    def _blocked(self) -> Optional[Point]:
        """Return the step after the heading's step was blocked (a new heading), or None."""
        for _ in range(self.max_tries):
            self.heading = float(self.rng.uniform(0.0, 2.0 * math.pi))
            nxt = self._try(self.heading)
            if nxt is not None:
                return nxt
        return None

    def _try(self, heading: float) -> Optional[Point]:
        x, y = self._position
        nxt = (x + self.max_step * math.cos(heading), y + self.max_step * math.sin(heading))
        if self.allowed(nxt) and self.world.segment_free(self._position, nxt):
            return nxt
        return None

    def step(self) -> Point:
        """Turn by the rule, step; a blocked step takes the subclass's way out."""
        self._turn()
        nxt = self._try(self.heading)
        if nxt is None:
            nxt = self._blocked()
        if nxt is None:
            _LOG.debug('%s: no allowed step, target stays', type(self).__name__)
            return self._position
        self._position = nxt
        return nxt


class ConstantVelocity(_Heading):
    """
    Straight at ``max_step`` per tick, an occasional turn, the smallest deflection when blocked.

    A turn (probability :data:`TURN_PROBABILITY` per tick) changes the heading by a uniform
    angle in [-TURN_ANGLE, TURN_ANGLE]. A blocked step tries the headings k DEFLECT_STEP to
    either side, k = 1, 2, ... up to a half turn, the side tried first drawn once per block; the
    first free one becomes the heading, so the target slides along the obstacle or bound it met.
    """

    def _turn(self) -> None:
        if self.rng.uniform() < TURN_PROBABILITY:
            self.heading = float(self.heading + self.rng.uniform(-TURN_ANGLE, TURN_ANGLE))

    def _blocked(self) -> Optional[Point]:
        side = 1.0 if self.rng.uniform() < 0.5 else -1.0
        base = self.heading
        for k in range(1, int(math.pi / DEFLECT_STEP) + 1):
            for sign in (side, -side):
                heading = base + sign * k * DEFLECT_STEP
                nxt = self._try(heading)
                if nxt is not None:
                    self.heading = float(heading)
                    return nxt
        return None


class CorrelatedWalk(_Heading):
    """At ``max_step`` per tick, the heading drifting by N(0, HEADING_SIGMA) each tick."""

    def _turn(self) -> None:
        self.heading = float(self.heading + self.rng.normal(0.0, HEADING_SIGMA))


def square_circuit(start: Point, bounds: Optional[Sequence[float]] = None,
                   seed: int = 0) -> Tuple[Point, ...]:
    """
    Return the default patrol: a square of side PATROL_SIDE, one corner at ``start``.

    The square is turned by a seeded angle and its corners are clamped into the bounds.
    """
    x, y = start
    turn = float(np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi))
    co, si = math.cos(turn), math.sin(turn)
    out: List[Point] = []
    for u, v in ((0.0, 0.0), (PATROL_SIDE, 0.0), (PATROL_SIDE, PATROL_SIDE),
                 (0.0, PATROL_SIDE)):
        px, py = x + co * u - si * v, y + si * u + co * v
        if bounds is not None:
            px, py = min(max(px, bounds[0]), bounds[2]), min(max(py, bounds[1]), bounds[3])
        out.append((px, py))
    return tuple(out)


class Patrol(Motion):
    """
    A closed circuit of waypoints, each leg the shortest free path, at ``max_step`` per tick.

    A waypoint inside an obstacle is moved to the nearest boundary point; one the target cannot
    reach (another free region) is left out.
    """

    def __init__(self, start: Point, max_step: float, waypoints: Sequence[Point] = (),
                 world: Optional[World] = None, bounds: Optional[Sequence[float]] = None,
                 seed: int = 0) -> None:
        super().__init__(start, world, bounds)
        self.max_step = _check_step(max_step)
        self.seed = int(seed)
        pts = [checked_point(p, f'waypoint {k}') for k, p in enumerate(waypoints)]
        self.waypoints = tuple(pts) if pts else square_circuit(self._position, self.bounds, seed)
        self._route = self._circuit()
        self._leg = 0                   # the route's segment the target is on
        self._along = 0.0               # metres along it

    def _free_point(self, p: Point) -> Point:
        i = self.world.obstacle_at(p)
        return p if i is None else self.world.nearest_boundary_point(i, p)

    def _circuit(self) -> Tuple[Point, ...]:
        here = self._free_point(self._position)
        stops = [self._free_point(p) for p in self.waypoints] + [here]
        route: List[Point] = [here]
        for goal in stops:
            if dist(route[-1], goal) == 0.0:
                continue
            leg = shortest_path(self.world, route[-1], goal, verify=-1)
            if leg is None:
                _LOG.warning('patrol: waypoint %s cannot be reached, left out', goal)
                continue
            route.extend(leg[1:])
        return tuple(route)

    def step(self) -> Point:
        """
        Move ``max_step`` along the circuit, stopping at a corner of the route.

        Stopping there keeps every step a straight segment of the (free) route.
        """
        route = self._route
        if len(route) < 2 or self.max_step == 0.0:
            return self._position
        for _ in range(len(route)):
            a, b = route[self._leg], route[self._leg + 1]
            rest = dist(a, b) - self._along
            if rest > self.max_step:
                self._along += self.max_step
                pos = step_towards(a, b, self._along)
                break
            self._leg, self._along = (self._leg + 1) % (len(route) - 1), 0.0
            if rest > 0.0:
                pos = b
                break
        else:
            pos = self._position
        self._position = pos
        return pos


class Evader(Motion):
    """
    Flee from the chaser at up to ``max_step`` per tick, through free space, hugging obstacles.

    Of the steps along :data:`EVADER_HEADINGS` headings (offset by a seeded angle each tick)
    and standing still, the one whose end scores best: its distance from the chaser along the
    free path, less :data:`HUG` times its distance from the nearest obstacle beyond
    ``max_step`` (at most :data:`HUG_RANGE`). With HUG > 1 a step farther away from an
    obstacle never pays (the free-path distance grows by at most the step), so the evader keeps
    an obstacle between itself and the chaser and circles a pillar instead of running into a
    corner: the man of the lion-and-man game. Within one step of the obstacle it is free: a
    step that rounds a corner of the pillar ends up to a step away from it (with the penalty
    counted from the boundary the evader stood still at every corner until the chaser came
    near). Without obstacles it runs straight away. Without a chaser position it stands
    still.
    """

    def __init__(self, start: Point, max_step: float, world: Optional[World] = None,
                 bounds: Optional[Sequence[float]] = None, seed: int = 0) -> None:
        super().__init__(start, world, bounds)
        self.max_step = _check_step(max_step)
        self.rng = np.random.default_rng(seed)
        self.chaser: Optional[Point] = None
        self._edges = None
        self._edges_of: Optional[World] = None

    def set_chaser(self, chaser: Optional[Point]) -> None:
        """Tell the evader where the chaser is."""
        self.chaser = None if chaser is None else checked_point(chaser, 'chaser position')

    def _vertex_distances(self) -> Dict[int, float]:
        """Return the chaser's geodesic distance to every visibility-graph vertex (Dijkstra)."""
        graph = VisibilityGraph.of(self.world)
        best: Dict[int, float] = {}
        idx, cost = graph.connect(self.chaser, set())
        heap = list(zip(cost.tolist(), idx.tolist()))
        heapq.heapify(heap)
        while heap:
            d, u = heapq.heappop(heap)
            if u in best:
                continue
            best[u] = d
            nb, nc = graph.neighbours(u)
            for v, c in zip(nb.tolist(), nc.tolist()):
                if v not in best:
                    heapq.heappush(heap, (d + c, v))
        return best

    def _distances(self, pts: np.ndarray) -> np.ndarray:
        """Return the lengths of the shortest free paths from the chaser to ``pts`` (k x 2)."""
        c = self.chaser
        assert c is not None
        out = np.hypot(pts[:, 0] - c[0], pts[:, 1] - c[1])
        if self.world.empty or self.world.obstacle_at(c) is not None or not len(pts):
            return out
        graph = VisibilityGraph.of(self.world)
        hidden = np.nonzero(~graph.free(np.broadcast_to(np.asarray(c, float), pts.shape),
                                        pts))[0]
        if not len(hidden) or graph.n == 0:
            out[hidden] = math.inf
            return out
        field = self._vertex_distances()
        known = np.array([field.get(v, math.inf) for v in range(graph.n)])
        q = pts[hidden]
        d = graph.xy[None, :, :] - q[:, None, :]                       # (k, n, 2)
        tangent = _tangent(d[..., 0], d[..., 1], graph.prev - graph.xy, graph.next - graph.xy)
        tangent &= np.isfinite(known)[None, :]
        ki, vi = np.nonzero(tangent)
        ok = graph.free(q[ki], graph.xy[vi])
        ki, vi = ki[ok], vi[ok]
        total = known[vi] + np.hypot(*(graph.xy[vi] - q[ki]).T)
        best = np.full(len(hidden), math.inf)
        np.minimum.at(best, ki, total)
        out[hidden] = best
        return out

    def _clearances(self, pts: np.ndarray) -> np.ndarray:
        if self.world.empty:
            return np.zeros(len(pts))
        if self._edges_of is not self.world:
            self._edges = shapely.union_all([g.boundary for g in self.world.obstacles])
            self._edges_of = self.world
        near = shapely.distance(self._edges, shapely.points(pts))
        return np.minimum(np.maximum(near - self.max_step, 0.0), HUG_RANGE)

    def step(self) -> Point:
        """Take the allowed step that scores best (or stay)."""
        offset = float(self.rng.uniform(0.0, 2.0 * math.pi))
        if self.chaser is None or self.max_step == 0.0:
            return self._position
        x, y = self._position
        cands: List[Point] = [self._position]
        for k in range(EVADER_HEADINGS):
            a = offset + 2.0 * math.pi * k / EVADER_HEADINGS
            nxt = (x + self.max_step * math.cos(a), y + self.max_step * math.sin(a))
            if self.allowed(nxt) and self.world.segment_free(self._position, nxt):
                cands.append(nxt)
        pts = np.array(cands, dtype=float)
        score = self._distances(pts) - HUG * self._clearances(pts)
        best = int(np.argmax(score))             # the first of the best: standing still wins ties
        self._position = cands[best]
        return self._position


def make_motion(kind: str, start: Point, max_step: float = 0.0, world: Optional[World] = None,
                bounds: Optional[Sequence[float]] = None, seed: int = 0,
                waypoints: Sequence[Point] = ()) -> Motion:
    """
    Build any motion model by name (one of ``MOTIONS``).

    ``waypoints`` is for ``waypoints`` and ``patrol`` (empty: :func:`square_circuit`).
    """
    if kind == 'constant_velocity':
        return ConstantVelocity(start, max_step, world, bounds, seed)
    if kind == 'correlated_walk':
        return CorrelatedWalk(start, max_step, world, bounds, seed)
    if kind == 'patrol':
        return Patrol(start, max_step, waypoints, world, bounds, seed)
    if kind == 'evader':
        return Evader(start, max_step, world, bounds, seed)
    if kind == 'waypoints' and not waypoints:
        waypoints = square_circuit(start, bounds, seed)
    return target.make_motion(kind, start, max_step, world, bounds, seed, waypoints)
