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
Who chases whom: a chaser x target cost matrix solved with the Hungarian method (scipy).

docs/design.md section 14 states the rules. In short: :func:`solve` gives the one-to-one
assignment (rectangular: more chasers than targets or fewer) that first covers as many finite
pairs as possible and then has the least total cost; an infinite cost (an unreachable pair, or
a target that is captured or lost) is never assigned. :class:`Assigner` adds the hysteresis (the
previous assignment is kept while its total, at this tick's costs, is at most
``(1 + margin)`` times the optimum's and it covers as many targets), the reassignment when a
target is captured or lost, and the spare chasers (``join``: the nearest chase, ``hold``: none).
The cost of a pair is injectable (:data:`CostFn`); :func:`path_time` is the default: the path
length over the chaser's speed (the straight line when it is free, else the visibility graph's
shortest path), infinite when the reachability verdict of docs/design.md rule 7 says no.
"""

from dataclasses import dataclass
import logging
import math
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import weakref

from chase_planner.core.avoidance.visibility import shortest_length, VisibilityGraph
from chase_planner.core.geometry import dist, Point
from chase_planner.core.intercept import lead_time
from chase_planner.core.params import Spare
from chase_planner.core.world import World
import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

__all__ = ['Assigner', 'Assignment', 'cost_matrix', 'CostFn', 'geodesic_times',
           'intercept_times', 'path_time', 'solve', 'total_cost']

_LOG = logging.getLogger(__name__)

#: the cost of one pair: (world, chaser, chaser speed in m per tick, target, target velocity
#: in m per tick) -> time to reach it, ticks (math.inf: never)
CostFn = Callable[[World, Point, float, Point, Point], float]
#: one chaser's target index, or None
Choice = Optional[int]


def path_time(world: World, chaser: Point, speed: float, target: Point,
              velocity: Point = (0.0, 0.0)) -> float:
    """
    Return the ticks a chaser needs to reach where the target is now (no estimate of motion).

    The path is the straight segment when it is free, else the shortest path of the visibility
    graph (docs/design.md section 8); a target inside an obstacle is reached at its proxy
    (docs/design.md rule 4b). math.inf when the reachability verdict (docs/design.md rule 7)
    puts the two in different free regions. ``velocity`` is not used (an interception
    estimate replaces this function).

    :param world: the obstacles (inflated)
    :param chaser: the chaser's position
    :param speed: its step per tick h, m (> 0)
    :param target: the target's position
    :param velocity: the target's step per tick (ignored here)
    """
    aim = target
    inside = world.obstacle_at(target)
    if inside is not None:
        aim = world.nearest_boundary_point_from(inside, target, chaser)
    if not world.same_region(chaser, aim):
        return math.inf
    if world.segment_free(chaser, aim):
        return dist(chaser, aim) / speed
    return shortest_length(world, chaser, aim) / speed


def cost_matrix(world: World, chasers: Sequence[Point], speed: float,
                targets: Sequence[Optional[Point]],
                velocities: Optional[Sequence[Point]] = None,
                cost: Optional[CostFn] = None, horizon: float = 0.0) -> np.ndarray:
    """
    Return the K x M matrix of ticks from each chaser to each target (inf: not assignable).

    A target given as None (captured, lost, removed) has an infinite column. With the default
    cost the matrix is computed at once (numpy without obstacles, else
    :func:`geodesic_times`); an injected cost is called pair by pair.

    :param world: the obstacles
    :param chasers: K chaser positions
    :param speed: the chasers' step per tick h, m
    :param targets: M target positions (None: not to be chased)
    :param velocities: M target steps per tick (default: standing still)
    :param cost: the pair cost (default :func:`path_time`)
    :param horizon: with the default cost and a moving target, the time to intercept it
        (:func:`intercept_times`, up to this many ticks) replaces the time to its position now
    """
    if cost is None and velocities is not None and horizon > 0.0:
        base = cost_matrix(world, chasers, speed, targets)
        return intercept_times(world, chasers, speed, targets, velocities, horizon, base)
    k, m = len(chasers), len(targets)
    out = np.full((k, m), math.inf)
    live = [j for j, t in enumerate(targets) if t is not None]
    if not k or not live:
        return out
    if cost is None and world.empty:
        c = np.asarray(chasers, dtype=float).reshape(k, 2)
        t = np.asarray([targets[j] for j in live], dtype=float).reshape(len(live), 2)
        out[:, live] = np.hypot(c[:, None, 0] - t[None, :, 0],
                                c[:, None, 1] - t[None, :, 1]) / speed
        return out
    if cost is None:
        out[:, live] = geodesic_times(world, chasers, speed, [targets[j] for j in live])
        return out
    fn = cost
    vel = velocities or [(0.0, 0.0)] * m
    for i, c in enumerate(chasers):
        for j in live:
            out[i, j] = fn(world, c, speed, targets[j], vel[j])
    return out


def intercept_times(world: World, chasers: Sequence[Point], speed: float,
                    targets: Sequence[Optional[Point]], velocities: Sequence[Point],
                    horizon: float, base: np.ndarray) -> np.ndarray:
    """
    Return ``base`` with the time to intercept each moving target where the way there is free.

    For a pair whose target moves (a non-zero step per tick) and whose ``base`` entry is finite,
    the closed-form intercept time (:func:`chase_planner.core.intercept.lead_time`, at most
    ``horizon`` ticks) replaces the entry when the intercept point is outside every obstacle and
    the straight segment to it is free; otherwise (around obstacles, or no intercept within the
    horizon) the entry stays the time to where the target is now.

    :param velocities: M target steps per tick
    :param horizon: the latest intercept considered, ticks
    :param base: the K x M ticks to each target's position now (inf: not assignable)
    """
    out = np.array(base, dtype=float)
    for j, (t, v) in enumerate(zip(targets, velocities)):
        if t is None or (v[0] == 0.0 and v[1] == 0.0):
            continue
        for i, c in enumerate(chasers):
            if not math.isfinite(out[i, j]):
                continue
            tau = lead_time(c, speed, t, v, horizon)
            if tau is None:
                continue
            meet = (t[0] + v[0] * tau, t[1] + v[1] * tau)
            if world.obstacle_at(meet) is None and world.segment_free(c, meet):
                out[i, j] = tau
    return out


#: the vertex-to-vertex edges of each visibility graph, as coordinate arrays (built once)
_EDGES: 'weakref.WeakKeyDictionary[VisibilityGraph, Any]' = weakref.WeakKeyDictionary()


def _edges(graph: VisibilityGraph) -> Any:
    """Return the graph's static edges as (rows, cols, lengths) arrays (cached)."""
    got = _EDGES.get(graph)
    if got is None:
        # every static edge at once, each pair tested once (docs/design.md section 26), when
        # the World builder has not done it already; a graph over its limit is made lazily
        graph.build()
        rows, cols, vals = [], [], []
        for u in range(graph.n):
            idx, cost = graph.neighbours(u)
            rows.append(np.full(len(idx), u))
            cols.append(idx)
            vals.append(cost)
        cat = (lambda parts, kind: np.concatenate(parts).astype(kind) if parts
               else np.zeros(0, dtype=kind))
        got = (cat(rows, int), cat(cols, int), cat(vals, float))
        _EDGES[graph] = got
    return got


def _from_targets(graph: VisibilityGraph, aims: Sequence[Point]) -> np.ndarray:
    """Return the shortest distance from each aim to every vertex (len(aims) x n; inf: none)."""
    n, m = graph.n, len(aims)
    er, ec, ev = _edges(graph)
    rows, cols, vals = [er], [ec], [ev]
    for j, aim in enumerate(aims):
        idx, cost = graph.connect(aim, set())
        rows.append(np.full(len(idx), n + j))
        cols.append(idx)
        vals.append(cost)
    full = csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(n + m, n + m))
    return dijkstra(full, directed=True, indices=np.arange(n, n + m))[:, :n]


def geodesic_times(world: World, chasers: Sequence[Point], speed: float,
                   targets: Sequence[Point]) -> np.ndarray:
    """
    Return :func:`path_time` for every chaser and target at once (K x M, ticks).

    One multi-source Dijkstra (scipy) from the targets over the visibility graph's vertices
    (docs/design.md section 8's graph, its edges from the bulk test) and one set of free
    edges per chaser replace K x M searches; a pair whose straight segment is free (the
    graph's bulk test, every pair at once) is its length, a pair in different free regions
    infinite (docs/design.md rule 7).

    :param world: the obstacles
    :param chasers: the chasers' positions
    :param speed: h, m per tick
    :param targets: the targets' positions (a target inside an obstacle: its proxy of
        docs/design.md rule 4b, seen from each chaser)
    """
    k, m = len(chasers), len(targets)
    out = np.full((k, m), math.inf)
    if not k or not m:
        return out
    graph = VisibilityGraph.of(world)
    inside = [world.obstacle_at(t) for t in targets]
    aims = [[t if inside[j] is None else world.nearest_boundary_point_from(inside[j], t, c)
             for j, t in enumerate(targets)] for c in chasers]
    region_c = [world.region(c) for c in chasers]
    a = np.repeat(np.asarray(chasers, dtype=float).reshape(k, 2), m, axis=0)
    b = np.asarray([aims[i][j] for i in range(k) for j in range(m)], dtype=float)
    straight = graph.free(a, b).reshape(k, m)        # the bulk test, all pairs at once
    plain = [j for j in range(m) if inside[j] is None]
    table: Dict[int, np.ndarray] = {}
    links: List[Optional[Tuple[np.ndarray, np.ndarray]]] = [None] * k
    for i, c in enumerate(chasers):
        for j in range(m):
            aim = aims[i][j]
            if world.region(aim) != region_c[i]:
                continue
            if straight[i, j]:
                out[i, j] = dist(c, aim) / speed
                continue
            if inside[j] is not None:       # a proxy depends on the chaser: search the pair
                out[i, j] = shortest_length(world, c, aim) / speed
                continue
            if not table and graph.n:       # one search from every target, only when needed
                rows = _from_targets(graph, [targets[q] for q in plain])
                table.update({q: rows[r] for r, q in enumerate(plain)})
            if links[i] is None:
                links[i] = graph.connect(c, set())
            idx, cost = links[i]
            if len(idx) and j in table:
                out[i, j] = float(np.min(cost + table[j][idx])) / speed
    return out


def _check(cost: np.ndarray) -> np.ndarray:
    a = np.asarray(cost, dtype=float)
    if a.ndim != 2:
        raise ValueError(f'a cost matrix must be two-dimensional, got shape {a.shape}')
    if np.isnan(a).any() or (a < 0).any():
        raise ValueError('a cost matrix must hold costs >= 0 or inf, not NaN or negatives')
    return a


def solve(cost: np.ndarray) -> Tuple[Choice, ...]:
    """
    Return the best one-to-one assignment: each chaser's target index, or None.

    Best means: as many pairs of finite cost as possible, then the least total cost. scipy
    refuses infinite entries, so each is replaced by a finite cost larger than the sum of all
    finite ones (one such pair then costs more than any set of finite pairs) and any pair that
    still lands on one is left unassigned.

    :param cost: K x M, entries >= 0 or inf
    """
    a = _check(cost)
    k = a.shape[0]
    out: List[Choice] = [None] * k
    finite = np.isfinite(a)
    if not finite.any():
        return tuple(out)
    big = 2.0 * (float(a[finite].sum()) + 1.0)
    rows, cols = linear_sum_assignment(np.where(finite, a, big))
    for i, j in zip(rows.tolist(), cols.tolist()):
        if finite[i, j]:
            out[i] = j
    return tuple(out)


def total_cost(cost: np.ndarray, choice: Sequence[Choice]) -> Tuple[int, float]:
    """Return (pairs of finite cost, their total) of a one-to-one assignment."""
    a = np.asarray(cost, dtype=float)
    vals = [a[i, j] for i, j in enumerate(choice) if j is not None]
    vals = [v for v in vals if math.isfinite(v)]
    return len(vals), float(sum(vals))


@dataclass(frozen=True)
class Assignment:
    """
    One assignment of the fleet.

    :param targets: per chaser the target it chases, or None (it holds)
    :param owners: per chaser the target it owns one-to-one (its ``targets`` entry, unless it
        is a spare that joined another chaser's target: then None); no target has two owners
    :param total: total cost of the owned pairs, ticks
    :param changed: the owners differ from the previous assignment's
    """

    targets: Tuple[Choice, ...]
    owners: Tuple[Choice, ...]
    total: float
    changed: bool


class Assigner:
    """
    The assignment with memory: hysteresis, reassignment on capture or loss, spare chasers.

    Each :meth:`update` solves the matrix (:func:`solve`). The previous one-to-one assignment
    is kept when it is still valid (every pair it owns has a finite cost now, so no owned
    target was captured, lost or became unreachable), it covers as many finite pairs as the
    optimum, and its total at this tick's costs is at most ``(1 + margin)`` times the optimum's
    total; otherwise the optimum replaces it. Then the spare chasers (owning nothing) join the
    target of least cost for them (``Spare.JOIN``) or hold (``Spare.HOLD``).

    :param margin: relative hysteresis margin (>= 0; 0 switches to any better optimum)
    :param spare: what a chaser without a target of its own does
    """

    def __init__(self, margin: float = 0.1, spare: Spare = Spare.JOIN) -> None:
        if not (math.isfinite(margin) and margin >= 0.0):
            raise ValueError(f'hysteresis margin must be finite and >= 0, got {margin!r}')
        self.margin = float(margin)
        self.spare = Spare(spare)
        self._owners: Optional[Tuple[Choice, ...]] = None

    @property
    def owners(self) -> Optional[Tuple[Choice, ...]]:
        """Return the current one-to-one assignment (None before the first update)."""
        return self._owners

    def reset(self) -> None:
        """Forget the previous assignment (the next update takes the optimum)."""
        self._owners = None

    def _keep(self, a: np.ndarray, best: Tuple[Choice, ...]) -> bool:
        prev = self._owners
        if prev is None or len(prev) != a.shape[0]:
            return False
        if any(j is not None and (j >= a.shape[1] or not math.isfinite(a[i, j]))
               for i, j in enumerate(prev)):
            return False
        n_prev, t_prev = total_cost(a, prev)
        n_best, t_best = total_cost(a, best)
        return n_prev >= n_best and t_prev <= (1.0 + self.margin) * t_best

    def update(self, cost: np.ndarray) -> Assignment:
        """
        Return the assignment for this tick's cost matrix (K chasers x M targets).

        :param cost: entries >= 0 or inf (inf: that chaser cannot have that target)
        """
        a = _check(cost)
        best = solve(a)
        prev = self._owners
        owners = prev if self._keep(a, best) else best
        changed = owners != prev
        if changed and prev is not None:
            _LOG.info('assignment changed: %s -> %s', prev, owners)
        self._owners = owners
        chased = list(owners)
        if self.spare is Spare.JOIN:
            taken = sorted({j for j in owners if j is not None})
            for i, j in enumerate(owners):
                if j is None and taken:
                    row = a[i, taken]
                    k = int(np.argmin(row))
                    if math.isfinite(row[k]):
                        chased[i] = taken[k]
        return Assignment(tuple(chased), owners, total_cost(a, owners)[1], changed)
