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
The lazy visibility graph that the exact ``visibility`` method used before its bounded search.

Kept, unchanged in what it computes, as the reference of the exactness tests and of the
exact pursuit benchmark (``chase bench --exact``); it is no method of ``METHODS``. The
``visibility`` method itself is :mod:`chase_planner.core.avoidance.visibility`.

The shortest path between two points among polygonal obstacles is a polyline whose inner
vertices are convex obstacle corners (Lozano-Perez & Wesley 1979). Only the *reduced*
visibility graph is needed: an edge can lie on a shortest path only when its line is tangent to
the obstacle at both of its ends (both neighbours of each end vertex lie on one side of it).

The static part of the graph (vertex-vertex edges) belongs to the World and is built lazily, one
vertex's adjacency the first time A* expands that vertex, then cached for every later tick and
every Pursuer on the same World. Each tick only the chaser and the aim are connected anew.

Edge visibility is decided in bulk: an edge is blocked when it meets an obstacle eroded by
:data:`DEEP` (one vectorized STRtree query). An edge that only grazes an obstacle closer than
that to its boundary counts as free; every segment the chaser actually moves is confirmed with
``World.first_entry`` and an edge that fails is dropped and the path planned again, so the
chaser never enters an interior.
"""

import heapq
import logging
import math
from typing import Dict, List, Optional, Sequence, Set, Tuple
import weakref

from chase_planner.core.avoidance.base import (
    Avoider, AVOIDING, CHASING, hold, Step, UNREACHABLE)
from chase_planner.core.geometry import (
    as_point, drop_polyline, EPS, Point, polyline_length, truncate_polyline)
from chase_planner.core.params import Method
from chase_planner.core.world import World
import numpy as np
import shapely

_LOG = logging.getLogger(__name__)

#: Depth below an obstacle's boundary, metres, from which a segment counts as blocked in bulk.
DEEP = 1e-7

#: Relative tolerance of the side tests (cross products) of convexity and tangency.
_SIDE_TOL = 1e-12

_GRAPHS: 'weakref.WeakKeyDictionary[World, LazyVisibilityGraph]' = weakref.WeakKeyDictionary()


def _cross(ax, ay, bx, by):
    return ax * by - ay * bx


def _tangent(dx: np.ndarray, dy: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """
    Return where the line along (dx, dy) through a vertex does not pass into the polygon there.

    ``a`` and ``b`` are the vectors from the vertex to its previous and next vertices (one pair,
    or one per line); the line enters at the vertex when they lie strictly on opposite sides.
    A side within tolerance counts as neither: |cross(d, a)| / |a| is the distance of the
    line's other end from the edge's line, so an end within ``EPS`` of it (a chaser standing on
    that edge, off it by rounding only) lies on the edge, as everywhere else in the core; far
    out in the working range that rounding is ~1e-10 m, beyond any purely relative tolerance.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    ax, ay, bx, by = a[..., 0], a[..., 1], b[..., 0], b[..., 1]
    dn = np.hypot(dx, dy)
    s1 = _cross(dx, dy, ax, ay)
    s2 = _cross(dx, dy, bx, by)
    na, nb = np.hypot(ax, ay), np.hypot(bx, by)
    t1 = (_SIDE_TOL * dn + EPS) * na
    t2 = (_SIDE_TOL * dn + EPS) * nb
    return ~(((s1 > t1) & (s2 < -t2)) | ((s1 < -t1) & (s2 > t2)))


class LazyVisibilityGraph:
    """
    The reduced visibility graph of a World's obstacles, built lazily and cached.

    Vertices are the convex corners of every ring (exterior and holes): walking a ring in its
    order keeps the obstacle on the left, so a corner is convex when the walk turns left there.

    :param world: the obstacles (already unioned and inflated).
    """

    def __init__(self, world: World) -> None:
        self.world = world
        rings = [np.asarray(world.ring_coords(i, r), dtype=float)[:-1]
                 for i in range(len(world.obstacles)) for r in range(world.ring_count(i))]
        rings = [c for c in rings if len(c) >= 3]
        if rings:
            lens = np.array([len(c) for c in rings])
            c = np.concatenate(rings)
            first = np.repeat(np.cumsum(lens) - lens, lens)
            size = np.repeat(lens, lens)
            k = np.arange(len(c)) - first
            p = c[first + (k - 1) % size]
            q = c[first + (k + 1) % size]
            e0, e1 = c - p, q - c
            cr = _cross(e0[:, 0], e0[:, 1], e1[:, 0], e1[:, 1])
            convex = cr > _SIDE_TOL * np.hypot(*e0.T) * np.hypot(*e1.T)
            self.xy, self.prev, self.next = c[convex], p[convex], q[convex]
        else:
            self.xy = self.prev = self.next = np.zeros((0, 2))
        self.n = len(self.xy)
        eroded = shapely.buffer(np.array(world.obstacles, dtype=object), -DEEP,
                                join_style='mitre') if world.obstacles else []
        eroded = [g for g in eroded if not g.is_empty]
        shapely.prepare(np.array(eroded, dtype=object))
        self._eroded = np.array(eroded, dtype=object)
        self._tree = shapely.STRtree(self._eroded)
        extent = world.bounds()
        if extent is None:
            self._chunk = 1.0
        else:
            diag = math.hypot(extent[2] - extent[0], extent[3] - extent[1])
            self._chunk = max(diag / math.sqrt(max(len(eroded), 1)), 1e-6)
        self._adj: Dict[int, Tuple[np.ndarray, np.ndarray]] = {}
        self.bad: Set[Tuple[int, int]] = set()
        self.edge_checks = 0

    @classmethod
    def of(cls, world: World) -> 'LazyVisibilityGraph':
        """Return the World's graph, building (the cheap part of) it on first use."""
        g = _GRAPHS.get(world)
        if g is None:
            g = cls(world)
            _GRAPHS[world] = g
        return g

    # --- geometric filters ---------------------------------------------------------------

    def tangent_at_vertices(self, p: Sequence[float]) -> np.ndarray:
        """Return a mask of the vertices v whose line p-v is tangent at v (not entering there)."""
        d = self.xy - np.asarray(p, dtype=float)
        return _tangent(d[:, 0], d[:, 1], self.prev - self.xy, self.next - self.xy)

    def _tangent_at(self, u: int, others: np.ndarray) -> np.ndarray:
        """Return a mask of ``others`` whose line to vertex u is tangent at u."""
        d = others - self.xy[u]
        return _tangent(d[:, 0], d[:, 1], self.prev[u] - self.xy[u], self.next[u] - self.xy[u])

    def free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """
        Return a mask of the segments a[k] -> b[k] that meet no eroded obstacle (bulk test).

        Long segments are tested in pieces of doubling length from ``a`` outwards, each round
        only for the segments still free, so a segment blocked near its start costs a short
        query (the tree's cost grows with the bounding boxes a query line overlaps).
        """
        m = len(a)
        out = np.ones(m, dtype=bool)
        if m == 0 or len(self._eroded) == 0:
            return out
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        length = np.hypot(*(b - a).T)
        live = np.nonzero(length > 0.0)[0]
        lo, hi = 0.0, self._chunk
        while len(live):
            f0 = np.minimum(lo / length[live], 1.0)[:, None]
            f1 = np.minimum(hi / length[live], 1.0)[:, None]
            d = b[live] - a[live]
            lines = shapely.linestrings(np.stack([a[live] + f0 * d, a[live] + f1 * d], axis=1))
            self.edge_checks += len(live)
            hit = self._tree.query(lines, predicate='intersects')[0]
            out[live[hit]] = False
            keep = np.ones(len(live), dtype=bool)
            keep[hit] = False
            keep &= length[live] > hi
            live = live[keep]
            lo, hi = hi, 2.0 * hi
        return out

    def free1(self, a: Sequence[float], b: Sequence[float]) -> bool:
        """Return True when segment a -> b meets no eroded obstacle (one segment, in pieces)."""
        length = math.hypot(b[0] - a[0], b[1] - a[1])
        if length == 0.0 or len(self._eroded) == 0:
            return True
        ax, ay = float(a[0]), float(a[1])
        dx, dy = (b[0] - ax) / length, (b[1] - ay) / length
        lo, hi = 0.0, self._chunk
        self.edge_checks += 1
        while True:
            t1 = min(hi, length)
            line = shapely.LineString([(ax + lo * dx, ay + lo * dy), (ax + t1 * dx, ay + t1 * dy)])
            if len(self._tree.query(line, predicate='intersects')):
                return False
            if t1 >= length:
                return True
            lo, hi = hi, 2.0 * hi

    def neighbours(self, u: int) -> Tuple[np.ndarray, np.ndarray]:
        """Return the vertices joined to vertex u by a tangent, free edge, and their lengths."""
        got = self._adj.get(u)
        if got is not None:
            return got
        cand = self.tangent_at_vertices(self.xy[u])
        cand[u] = False
        idx = np.nonzero(cand)[0]
        idx = idx[self._tangent_at(u, self.xy[idx])]
        ok = self.free(np.broadcast_to(self.xy[u], (len(idx), 2)), self.xy[idx])
        idx = idx[ok]
        cost = np.hypot(*(self.xy[idx] - self.xy[u]).T)
        got = (idx, cost)
        self._adj[u] = got
        return got

    def drop_edge(self, u: int, v: int) -> None:
        """Remove a static edge that ``World.first_entry`` refused."""
        self.bad.add((u, v))
        self.bad.add((v, u))
        for a, b in ((u, v), (v, u)):
            if a in self._adj:
                idx, cost = self._adj[a]
                keep = idx != b
                self._adj[a] = (idx[keep], cost[keep])

    def connect(self, p: Point, exclude: Set[int]) -> Tuple[np.ndarray, np.ndarray]:
        """Return the vertices a free segment tangent at the vertex joins to ``p``."""
        if self.n == 0:
            return np.zeros(0, dtype=int), np.zeros(0)
        idx = np.nonzero(self.tangent_at_vertices(p))[0]
        if exclude:
            idx = idx[~np.isin(idx, list(exclude))]
        ok = self.free(np.broadcast_to(np.asarray(p, dtype=float), (len(idx), 2)),
                       self.xy[idx])
        idx = idx[ok]
        return idx, np.hypot(self.xy[idx, 0] - p[0], self.xy[idx, 1] - p[1])

    # --- search ----------------------------------------------------------------------------

    def search(self, a: Point, b: Point, exclude_a: Set[int] = frozenset(),
               exclude_b: Set[int] = frozenset()) -> Optional[List[int]]:
        """
        Lazy A* from ``a`` to ``b``; return node ids (n = a, n + 1 = b, else vertices).

        Static edges come verified from :meth:`neighbours`. The edges joining ``a`` and ``b``
        are candidates only (tangent at their vertex) and are tested when A* pops them, so a
        tick tests the few that lie near the straight line instead of all of them (lazy edge
        evaluation, as in Lazy PRM, Bohlin & Kavraki 2000). Untested entries never lower a
        node's tentative cost, so a refused one hides no alternative. The heuristic is the
        Euclidean distance to ``b`` (consistent): the first valid pop of ``b`` is optimal.
        """
        n = self.n
        src, dst = n, n + 1
        if n == 0:
            return None
        hb = np.hypot(self.xy[:, 0] - b[0], self.xy[:, 1] - b[1])
        goal_ok = self.tangent_at_vertices(b)
        if exclude_b:
            goal_ok[list(exclude_b)] = False
        g = np.full(n + 2, math.inf)
        parent = np.full(n + 2, -1, dtype=np.int64)
        closed = np.zeros(n + 2, dtype=bool)
        heap: List[Tuple[float, float, int, int]] = []
        si = np.nonzero(self.tangent_at_vertices(a))[0]
        if exclude_a:
            si = si[~np.isin(si, list(exclude_a))]
        ha = np.hypot(self.xy[si, 0] - a[0], self.xy[si, 1] - a[1])
        fa = ha + hb[si]
        order = np.argsort(fa, kind='stable')
        # the start's candidate edges form a sorted stream merged with the heap, not pushed
        stream = list(zip(fa[order].tolist(), ha[order].tolist(), si[order].tolist()))
        k = 0
        while heap or k < len(stream):
            if k < len(stream) and (not heap or stream[k][0] <= heap[0][0]):
                f, gv, u = stream[k]
                par = src
                k += 1
            else:
                f, gv, u, par = heapq.heappop(heap)
            if closed[u]:
                continue
            if par == src and not self.free1(a, self.xy[u]):
                continue
            if u == dst and not self.free1(self.xy[par], b):
                continue
            closed[u] = True
            parent[u] = par
            if u == dst:
                path = [dst]
                while path[-1] != src:
                    path.append(int(parent[path[-1]]))
                return path[::-1]
            if goal_ok[u]:
                heapq.heappush(heap, (gv + hb[u], gv + hb[u], dst, u))
            idx, cost = self.neighbours(u)
            if len(idx) == 0:
                continue
            ng = gv + cost
            better = (ng < g[idx]) & ~closed[idx]
            for v, gn in zip(idx[better].tolist(), ng[better].tolist()):
                g[v] = gn
                heapq.heappush(heap, (gn + hb[v], gn, v, u))
        return None


def _node_xy(graph: LazyVisibilityGraph, k: int, a: Point, b: Point) -> Point:
    if k == graph.n:
        return a
    if k == graph.n + 1:
        return b
    return as_point(graph.xy[k])


def shortest_path(world: World, a: Point, b: Point,
                  verify: int = 0) -> Optional[Tuple[Point, ...]]:
    """
    Return the shortest obstacle-avoiding polyline from ``a`` to ``b``, or None.

    :param world: the obstacles.
    :param a: start (outside every interior).
    :param b: goal (outside every interior).
    :param verify: confirm this many leading edges with ``World.first_entry`` (all when < 0);
        an edge that fails is removed and the search repeated.
    """
    graph = LazyVisibilityGraph.of(world)
    if graph.free1(a, b) and (verify == 0 or world.segment_free(a, b)):
        return (a, b)
    ex_a: Set[int] = set()
    ex_b: Set[int] = set()
    for _ in range(64):
        nodes = graph.search(a, b, ex_a, ex_b)
        if nodes is None:
            return None
        pts = [_node_xy(graph, k, a, b) for k in nodes]
        edges = list(zip(nodes, nodes[1:]))
        check = edges if verify < 0 else edges[:verify]
        bad = None
        for (u, v) in check:
            if not world.segment_free(_node_xy(graph, u, a, b), _node_xy(graph, v, a, b)):
                bad = (u, v)
                break
        if bad is None:
            return tuple(pts)
        u, v = bad
        _LOG.debug('visibility: edge %s refused by first_entry, searching again', bad)
        if u == graph.n:
            ex_a.add(v)
        elif v == graph.n + 1:
            ex_b.add(u)
        else:
            graph.drop_edge(u, v)
    return None


def shortest_length(world: World, a: Point, b: Point) -> float:
    """Return the length of the shortest path from ``a`` to ``b`` (inf when there is none)."""
    path = shortest_path(world, a, b, verify=-1)
    return math.inf if path is None else polyline_length(path)


class LazyVisibility(Avoider):
    """
    Reference method: each tick, the exact shortest path to the aim, stepped h along.

    Each tick runs A* on the reduced visibility graph of the (unioned, inflated) obstacles
    from the chaser to the current aim (:func:`shortest_path`); ``moved`` is the first h of
    that path and ``plan`` the rest. A tick whose straight line to the aim is free is CHASING,
    one that bends around an obstacle AVOIDING; no path at all is UNREACHABLE.
    """

    name = Method.VISIBILITY

    def __init__(self, world: World, config) -> None:
        super().__init__(world, config)

    def step(self, position: Point, aim: Point) -> Step:
        """Plan one tick: the shortest path, its first h as ``moved``."""
        h = self.config.chaser_step
        for verify in (0, -1):
            path = shortest_path(self.world, position, aim, verify=verify)
            if path is None:
                return hold(position, UNREACHABLE)
            moved = truncate_polyline(path, h)
            if self.world.polyline_free(moved):
                status = CHASING if len(path) == 2 else AVOIDING
                rest = drop_polyline(path, h) if polyline_length(path) > h else ()
                return Step(moved, status, plan=rest if len(rest) > 1 else ())
            # a moved segment grazes an obstacle the bulk test missed: verify every edge
        _LOG.warning('visibility: no verified step from %s', position)
        return hold(position, UNREACHABLE)

    def path_length(self, a: Point, b: Point) -> Optional[float]:
        """Return the geodesic distance on the visibility graph (intercept lead)."""
        path = shortest_path(self.world, a, b, verify=0)
        return None if path is None else polyline_length(path)


__all__ = ['LazyVisibility', 'LazyVisibilityGraph', 'shortest_length', 'shortest_path']
