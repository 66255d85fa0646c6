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
Shortest paths on the visibility graph: the reference every other method is measured against.

The shortest path between two points among polygonal obstacles is a polyline whose inner
vertices are convex obstacle corners (Lozano-Perez & Wesley 1979). Only the *reduced*
visibility graph is needed: an edge can lie on a shortest path only when its line is tangent to
the obstacle at both of its ends (both neighbours of each end vertex lie on one side of it).

The static part of the graph (vertex-vertex edges) belongs to the World. The World builder
makes it whole before it hands the World over (:func:`prepare`: every candidate edge tested
once, in bulk; a new World's graph is updated from the last one's, docs/design.md section 26);
a graph nobody prepared, or one too big for that, is made lazily, one vertex's adjacency the
first time A* expands that vertex, then cached for every later tick and every Pursuer on the
same World. Each tick only the chaser and the aim are connected anew, and the search keeps to
the ellipse that the last tick's path bounds (docs/design.md section 20); the answer is the
same with any bound and with either graph.

Edge visibility is decided in bulk: an edge is blocked when it meets an obstacle eroded by
:data:`DEEP` (one vectorized STRtree query). An edge that only grazes an obstacle closer than
that to its boundary counts as free; every segment the chaser actually moves is confirmed with
``World.first_entry`` and an edge that fails is dropped and the path planned again, so the
chaser never enters an interior.
"""

import heapq
import logging
import math
import threading
from typing import Dict, List, Optional, Sequence, Set, Tuple
import weakref

from chase_planner.core.avoidance.base import (
    Avoider, AVOIDING, CHASING, hold, Step, UNREACHABLE)
from chase_planner.core.geometry import (
    as_point, dist, drop_polyline, EPS, Point, polyline_length, truncate_polyline)
from chase_planner.core.params import Method
from chase_planner.core.world import World
import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

_LOG = logging.getLogger(__name__)

#: Depth below an obstacle's boundary, metres, from which a segment counts as blocked in bulk.
DEEP = 1e-7

#: Relative tolerance of the side tests (cross products) of convexity and tangency.
_SIDE_TOL = 1e-12

#: end edges refused one by one (lazily) before the rest are tested in bulk
_LAZY_REFUSALS = 1
#: at most this many end edges (a and b to the vertices facing them) are tested in bulk;
#: with more, the tests stay lazy, one by one
_BATCH = 256

#: a graph is built whole (:meth:`VisibilityGraph.build`) only up to this many candidate edges
#: (vertex pairs tangent at both ends); beyond, its edges are made lazily, vertex by vertex
PREBUILD_PAIRS = 400_000
#: candidate edges tested per bulk query of a build (bounds its temporary memory)
_BUILD_CHUNK = 50_000
#: rows of the tangency table computed at once by a build
_ROWS = 128

_GRAPHS: 'weakref.WeakKeyDictionary[World, VisibilityGraph]' = weakref.WeakKeyDictionary()
_GRAPHS_LOCK = threading.Lock()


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


class VisibilityGraph:
    """
    The reduced visibility graph of a World's obstacles, built lazily and cached.

    Vertices are the convex corners of every ring (exterior and holes): walking a ring in its
    order keeps the obstacle on the left, so a corner is convex when the walk turns left there.

    :param world: the obstacles (already unioned and inflated).
    """

    def __init__(self, world: World, reuse: Optional['VisibilityGraph'] = None) -> None:
        self.world = world
        # every ring's coordinates at once (exteriors counter-clockwise, holes clockwise, as
        # the World oriented them), without the World's per-obstacle helpers
        rings, ring_obstacle = shapely.get_rings(np.array(world.obstacles, dtype=object),
                                                 return_index=True)
        coords, owner = shapely.get_coordinates(rings, return_index=True)
        size = np.bincount(owner, minlength=len(rings)) - 1      # without the closing point
        pos = np.arange(len(coords)) - (np.cumsum(size + 1) - size - 1)[owner]
        keep = (pos < size[owner]) & (size[owner] >= 3)
        coords = coords[keep]
        vertex_obstacle = np.asarray(ring_obstacle, dtype=np.int64)[owner[keep]]
        lens = size[size >= 3]
        if len(lens):
            c = np.asarray(coords, dtype=float)
            first = np.repeat(np.cumsum(lens) - lens, lens)
            size = np.repeat(lens, lens)
            k = np.arange(len(c)) - first
            p = c[first + (k - 1) % size]
            q = c[first + (k + 1) % size]
            e0, e1 = c - p, q - c
            cr = _cross(e0[:, 0], e0[:, 1], e1[:, 0], e1[:, 1])
            convex = cr > _SIDE_TOL * np.hypot(*e0.T) * np.hypot(*e1.T)
            self.xy, self.prev, self.next = c[convex], p[convex], q[convex]
            #: the obstacle (index in ``world.obstacles``) of each vertex
            self.obstacle = vertex_obstacle[convex]
        else:
            self.xy = self.prev = self.next = np.zeros((0, 2))
            self.obstacle = np.zeros(0, dtype=np.int64)
        self.n = len(self.xy)
        # unit vectors to each vertex's neighbours on its ring: the tangency test of a line
        # through the vertex is then two cross products (:meth:`_facing`)
        ea, eb = self.prev - self.xy, self.next - self.xy
        self._ua = ea / np.maximum(np.hypot(ea[:, 0], ea[:, 1]), 1e-300)[:, None]
        self._ub = eb / np.maximum(np.hypot(eb[:, 0], eb[:, 1]), 1e-300)[:, None]
        # each obstacle's well-known binary: an obstacle of the last World that is still there
        # (the same polygon) keeps its erosion and, in :meth:`updated`, its vertices' edges
        self._wkb = shapely.to_wkb(np.array(world.obstacles, dtype=object))
        self._eroded_of = self._erode(reuse)
        eroded = [g for g in self._eroded_of if g is not None]
        #: the obstacle of each eroded geometry (of the tree)
        self._eroded_obstacle = np.array([i for i, g in enumerate(self._eroded_of)
                                          if g is not None], dtype=np.int64)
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
        self._csr: Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]] = None
        self.bad: Set[Tuple[int, int]] = set()
        self.edge_checks = 0
        #: every static edge is made (:meth:`build`); the search then never tests one
        self.complete = False
        #: a build gave up: more candidate edges than its limit
        self.over_limit = False
        #: the static edges, each once (u < v) with its length, once complete
        self.edges: Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]] = None
        #: the candidate edges (u < v, tangent at both ends) that a build tested
        self.candidates: Optional[Tuple[np.ndarray, np.ndarray]] = None
        #: per candidate, an obstacle its segment meets (-1: free): the one to watch
        self._blocker = np.zeros(0, dtype=np.int64)

    def _erode(self, reuse: Optional['VisibilityGraph']) -> List[Optional[BaseGeometry]]:
        """Return each obstacle eroded by :data:`DEEP` (None: none left), reusing ``reuse``'s."""
        out: List[Optional[BaseGeometry]] = [None] * len(self._wkb)
        todo = list(range(len(self._wkb)))
        if reuse is not None:
            known = reuse._index_by_wkb()
            todo = []
            for i, key in enumerate(self._wkb.tolist()):
                j = known.get(key)
                if j is None:
                    todo.append(i)
                else:
                    out[i] = reuse._eroded_of[j]
        if todo:
            made = shapely.buffer(np.array([self.world.obstacles[i] for i in todo],
                                           dtype=object), -DEEP, join_style='mitre')
            for i, g, empty in zip(todo, made, shapely.is_empty(made).tolist()):
                out[i] = None if empty else g
        return out

    def _index_by_wkb(self) -> Dict[bytes, int]:
        return {key: i for i, key in enumerate(self._wkb.tolist())}

    @classmethod
    def of(cls, world: World) -> 'VisibilityGraph':
        """Return the World's graph, building (the cheap part of) it on first use."""
        g = _GRAPHS.get(world)
        if g is None:
            with _GRAPHS_LOCK:
                g = _GRAPHS.get(world)
                if g is None:
                    g = cls(world)
                    _GRAPHS[world] = g
        return g

    # --- the whole static graph at once ----------------------------------------------------

    def candidate_pairs(self, rows: Optional[np.ndarray] = None,
                        limit: float = math.inf) -> Optional[Tuple[np.ndarray, np.ndarray]]:
        """
        Return the vertex pairs (u, v) whose line is tangent at both ends, or None past ``limit``.

        The same tangency test as :meth:`neighbours` (:meth:`_facing` at both ends), for all
        pairs at once in blocks of rows. Each pair comes once: u < v, or, with ``rows``, u in
        ``rows`` and v any vertex not in ``rows`` or above u.

        :param rows: the vertices to pair (default: all)
        :param limit: give up (None) once more pairs than this are found
        """
        n = self.n
        xy, ua, ub = self.xy, self._ua, self._ub
        rows = np.arange(n) if rows is None else np.asarray(rows, dtype=np.int64)
        in_rows = np.zeros(n, dtype=bool)
        in_rows[rows] = True
        out_u, out_v = [], []
        found = 0
        for k in range(0, len(rows), _ROWS):
            r = rows[k:k + _ROWS]
            dx = xy[None, :, 0] - xy[r, None, 0]          # from u (row) to v (column)
            dy = xy[None, :, 1] - xy[r, None, 1]
            tol = _SIDE_TOL * np.sqrt(dx * dx + dy * dy) + EPS
            # at v, for the line from u (as tangent_at_vertices(u))
            s1 = dx * ua[None, :, 1] - dy * ua[None, :, 0]
            s2 = dx * ub[None, :, 1] - dy * ub[None, :, 0]
            ok = ~(((s1 > tol) & (s2 < -tol)) | ((s1 < -tol) & (s2 > tol)))
            # at u, for the line from v (the same test with the direction reversed)
            s1 = dx * ua[r, None, 1] - dy * ua[r, None, 0]
            s2 = dx * ub[r, None, 1] - dy * ub[r, None, 0]
            ok &= ~(((s1 > tol) & (s2 < -tol)) | ((s1 < -tol) & (s2 > tol)))
            cols = np.arange(n)
            ok &= ~in_rows[None, :] | (cols[None, :] > r[:, None])
            i, j = np.nonzero(ok)
            out_u.append(r[i])
            out_v.append(j)
            found += len(i)
            if found > limit:
                return None
        if not out_u:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        return np.concatenate(out_u).astype(np.int64), np.concatenate(out_v).astype(np.int64)

    def blockers(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """
        Return for each vertex pair an obstacle its segment meets, -1 when free (:meth:`free`).

        Each segment is tested from its lexicographically smaller end, so the answer does not
        depend on the vertices' numbering (a graph updated in place equals a fresh build).
        """
        out = np.full(len(u), -1, dtype=np.int64)
        for k in range(0, len(u), _BUILD_CHUNK):
            a, b = self.xy[u[k:k + _BUILD_CHUNK]], self.xy[v[k:k + _BUILD_CHUNK]]
            swap = (b[:, 0] < a[:, 0]) | ((b[:, 0] == a[:, 0]) & (b[:, 1] < a[:, 1]))
            a2 = np.where(swap[:, None], b, a)
            b2 = np.where(swap[:, None], a, b)
            out[k:k + _BUILD_CHUNK] = self.free(a2, b2, blockers=True)
        return out

    def build(self, max_pairs: float = PREBUILD_PAIRS) -> bool:
        """
        Make every static edge now (the World builder's job, off the tick); True when done.

        The candidate edges (tangent at both ends) are found for all pairs at once and tested
        in bulk, each pair once; a search on the complete graph tests only the edges of the
        two moving points. A graph with more than ``max_pairs`` candidates stays lazy (False):
        its edges are made vertex by vertex as the search reaches them, as before.
        """
        if self.complete:
            return True
        pairs = self.candidate_pairs(limit=max_pairs)
        if pairs is None:
            self.over_limit = True
            _LOG.info('visibility graph: more than %g candidate edges, kept lazy', max_pairs)
            return False
        u, v = pairs[0].astype(np.int32), pairs[1].astype(np.int32)
        self._blocker = self.blockers(u, v).astype(np.int32)
        ok = self._blocker < 0
        self.candidates = (u, v)
        self._set_edges(u[ok], v[ok])
        _LOG.debug('visibility graph: %d vertices, %d of %d candidate edges free',
                   self.n, int(ok.sum()), len(u))
        return True

    @classmethod
    def updated(cls, old: 'VisibilityGraph', world: World,
                max_pairs: float = PREBUILD_PAIRS) -> 'VisibilityGraph':
        """
        Return the complete graph of ``world``, made from ``old``'s where the obstacles agree.

        ``world`` is the next World of the same obstacle store (a polygon added, removed or
        changed): every obstacle that is still there (the same polygon, compared by its
        well-known binary) keeps its vertices, its erosion and its candidate edges, whose
        tangency depends on nothing else. What changes is tested again, in bulk:

        - a free edge is dropped when it meets an obstacle that is new;
        - a blocked candidate whose box meets an obstacle that is gone is tested again (an
          obstacle that blocked it and is still there still does);
        - the vertices of the new obstacles get their candidate edges, tested.

        The result is the graph a fresh :meth:`build` makes (the tests check the distances).
        Without a complete ``old`` (or past ``max_pairs`` candidates) it is built afresh.
        """
        g = cls(world, reuse=old)
        if not old.complete or old.candidates is None:
            g.build(max_pairs)
            return g
        known = old._index_by_wkb()
        new_of_old = np.full(len(old._wkb), -1, dtype=np.int64)
        old_of_new = np.full(len(g._wkb), -1, dtype=np.int64)
        for j, key in enumerate(g._wkb.tolist()):
            i = known.get(key)
            if i is not None:
                new_of_old[i] = j
                old_of_new[j] = i
        # vertices come obstacle by obstacle, in the same order for the same polygon
        o_first = np.searchsorted(old.obstacle, np.arange(len(old._wkb)))
        n_first = np.searchsorted(g.obstacle, np.arange(len(g._wkb)))
        vmap = np.full(old.n, -1, dtype=np.int64)
        if old.n:
            j = new_of_old[old.obstacle]
            has = j >= 0
            k = np.nonzero(has)[0]
            vmap[k] = n_first[j[has]] + (k - o_first[old.obstacle[k]])
        cu, cv = old.candidates
        mu, mv = vmap[cu], vmap[cv]
        both = np.nonzero((mu >= 0) & (mv >= 0))[0]
        cu, cv = mu[both], mv[both]
        kept = vmap[vmap >= 0]
        if len(kept) > 1 and not (kept[1:] > kept[:-1]).all():
            cu, cv = np.minimum(cu, cv), np.maximum(cu, cv)   # the kept ones were reordered
        # the obstacle each kept candidate was blocked by, in the new numbering (-1: free,
        # -2: blocked by an obstacle that is gone, to be tested again)
        remap = np.concatenate([new_of_old, [-1]]).astype(np.int32)
        remap[:-1][new_of_old < 0] = -2
        blocker = remap[old._blocker[both]]       # -1 indexes the last entry: free stays -1
        again = np.nonzero(blocker == -2)[0]
        if len(again):
            blocker[again] = g.blockers(cu[again], cv[again])
        added = [j for j in np.nonzero(old_of_new < 0)[0].tolist()
                 if g._eroded_of[j] is not None]
        if added:
            f = np.nonzero(blocker == -1)[0]
            blocker[f] = g._meets(cu[f], cv[f], added)
        hit = np.zeros(g.n, dtype=bool)
        hit[vmap[vmap >= 0]] = True
        fresh = np.nonzero(~hit)[0]                 # the vertices of the new obstacles
        pairs = g.candidate_pairs(rows=fresh, limit=max_pairs) if len(fresh) else (
            np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64))
        if pairs is None or len(cu) + len(pairs[0]) > max_pairs:
            g.build(max_pairs)
            return g
        pu = np.minimum(*pairs).astype(np.int32)
        pv = np.maximum(*pairs).astype(np.int32)
        g.candidates = (np.concatenate([cu, pu]).astype(np.int32),
                        np.concatenate([cv, pv]).astype(np.int32))
        g._blocker = np.concatenate([blocker, g.blockers(pu, pv)]).astype(np.int32)
        free = g._blocker < 0
        g._set_edges(g.candidates[0][free], g.candidates[1][free])
        return g

    def _meets(self, u: np.ndarray, v: np.ndarray, obstacles: List[int]) -> np.ndarray:
        """
        Return for each vertex pair one of ``obstacles`` (eroded) its segment meets, else -1.

        The segments' boxes are compared with the obstacles' first (numpy); only those that
        overlap are tested (a vectorized shapely predicate).
        """
        out = np.full(len(u), -1, dtype=np.int64)
        if not len(u):
            return out
        a, b = self.xy[u], self.xy[v]
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        for i in obstacles:
            geom = self._eroded_of[i]
            x0, y0, x1, y1 = shapely.bounds(geom)
            near = np.nonzero((out < 0) & (lo[:, 0] <= x1) & (hi[:, 0] >= x0)
                              & (lo[:, 1] <= y1) & (hi[:, 1] >= y0))[0]
            if len(near):
                lines = shapely.linestrings(np.stack([a[near], b[near]], axis=1))
                out[near[shapely.intersects(lines, geom)]] = i
        return out

    def _set_edges(self, u: np.ndarray, v: np.ndarray) -> None:
        """Make the graph complete with the free edges (u, v) (each once, u < v)."""
        cost = np.hypot(*(self.xy[v] - self.xy[u]).T) if len(u) else np.zeros(0)
        self.edges = (u, v, cost)
        src = np.concatenate([u, v]).astype(np.int64)
        dst = np.concatenate([v, u]).astype(np.int64)
        both = np.concatenate([cost, cost])
        order = np.argsort(src * max(self.n, 1) + dst, kind='stable')
        src, dst, both = src[order], dst[order], both[order]
        ptr = np.searchsorted(src, np.arange(self.n + 1))
        # each vertex's slice is taken when the search first expands it (:meth:`neighbours`)
        self._csr = (ptr, dst, both)
        self._adj = {}
        self.complete = True

    # --- geometric filters ---------------------------------------------------------------

    def tangent_at_vertices(self, p: Sequence[float],
                            dn: Optional[np.ndarray] = None) -> np.ndarray:
        """Return a mask of the vertices v whose line p-v is tangent at v (not entering there)."""
        return self._facing(p, self.xy, self._ua, self._ub, dn)

    def _tangent_from(self, p: Sequence[float], idx: np.ndarray,
                      dn: Optional[np.ndarray] = None) -> np.ndarray:
        """Return a mask of the vertices ``idx`` whose line from ``p`` is tangent there."""
        return self._facing(p, self.xy[idx], self._ua[idx], self._ub[idx], dn)

    @staticmethod
    def _facing(p: Sequence[float], xy: np.ndarray, ua: np.ndarray, ub: np.ndarray,
                dn: Optional[np.ndarray] = None) -> np.ndarray:
        """
        Return :func:`_tangent` of the lines from ``p`` through the vertices ``xy``.

        With unit edge vectors the side tests need no norms of the edges: cross(d, a) > t |a|
        is cross(d, a / |a|) > t, the same test with the same tolerance. ``dn`` are the
        distances |xy - p| when the caller has them. The line enters where both sides lie
        beyond the tolerance with opposite signs.
        """
        dx = xy[:, 0] - p[0]
        dy = xy[:, 1] - p[1]
        if dn is None:
            dn = np.sqrt(dx * dx + dy * dy)
        tol = _SIDE_TOL * dn + EPS
        s1 = dx * ua[:, 1] - dy * ua[:, 0]
        s2 = dx * ub[:, 1] - dy * ub[:, 0]
        return ~((np.minimum(np.abs(s1), np.abs(s2)) > tol) & (s1 * s2 < 0.0))

    def _tangent_at(self, u: int, others: np.ndarray) -> np.ndarray:
        """Return a mask of ``others`` whose line to vertex u is tangent at u."""
        d = others - self.xy[u]
        return _tangent(d[:, 0], d[:, 1], self.prev[u] - self.xy[u], self.next[u] - self.xy[u])

    def free(self, a: np.ndarray, b: np.ndarray, blockers: bool = False) -> np.ndarray:
        """
        Return a mask of the segments a[k] -> b[k] that meet no eroded obstacle (bulk test).

        Long segments are tested in pieces of doubling length from ``a`` outwards, each round
        only for the segments still free, so a segment blocked near its start costs a short
        query (the tree's cost grows with the bounding boxes a query line overlaps).

        :param blockers: return instead, per segment, an obstacle it meets (-1: free)
        """
        m = len(a)
        out = np.ones(m, dtype=bool)
        who = np.full(m, -1, dtype=np.int64)
        if m == 0 or len(self._eroded) == 0:
            return who if blockers else out
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        d = b - a
        length = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
        live = np.nonzero(length > 0.0)[0]
        lo, hi = 0.0, self._chunk
        while len(live):
            f0 = np.minimum(lo / length[live], 1.0)[:, None]
            f1 = np.minimum(hi / length[live], 1.0)[:, None]
            d = b[live] - a[live]
            lines = shapely.linestrings(np.stack([a[live] + f0 * d, a[live] + f1 * d], axis=1))
            self.edge_checks += len(live)
            hit, geom = self._tree.query(lines, predicate='intersects')
            out[live[hit]] = False
            if blockers:
                who[live[hit]] = self._eroded_obstacle[geom]
            keep = np.ones(len(live), dtype=bool)
            keep[hit] = False
            keep &= length[live] > hi
            live = live[keep]
            lo, hi = hi, 2.0 * hi
        return who if blockers else out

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
        if self._csr is not None:           # complete: a slice of the built edges
            ptr, dst, cost = self._csr
            idx, cost = dst[ptr[u]:ptr[u + 1]], cost[ptr[u]:ptr[u + 1]]
            if self.bad:
                keep = np.array([(u, v) not in self.bad for v in idx.tolist()], dtype=bool)
                idx, cost = idx[keep], cost[keep]
            self._adj[u] = (idx, cost)
            return idx, cost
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
               exclude_b: Set[int] = frozenset(), bound: float = math.inf,
               free_a: Set[int] = frozenset()) -> Optional[List[int]]:
        """
        Search A* from ``a`` to ``b``; return node ids (n = a, n + 1 = b, else vertices).

        Static edges come verified from :meth:`neighbours`. The heuristic is the Euclidean
        distance to ``b`` (consistent): the first valid pop of ``b`` is optimal.

        ``bound`` is the length of some free path from ``a`` to ``b`` (the last tick's path
        with its two new ends, :func:`shortest_route`'s ``hint``). No vertex v with
        |a - v| + |v - b| > bound lies on a path shorter than that, so the search keeps to
        that ellipse; when few vertices in it face ``a`` or ``b``, their edges to ``a`` and
        ``b`` are tested at once (one bulk query) instead of one by one as A* pops them. The
        answer never depends on the bound being right: a path within the ellipse is the
        shortest of all (every vertex of a path no longer than the bound lies in it), and a
        search that would pass the bound returns None, for the caller to search unbounded.

        Without a bound (or with too many such vertices) the edges joining ``a`` and ``b`` are
        candidates only (tangent at their vertex) and are tested when A* pops them, so a tick
        tests the few that lie near the straight line instead of all of them (lazy edge
        evaluation, as in Lazy PRM, Bohlin & Kavraki 2000). Untested entries never lower a
        node's tentative cost, so a refused one hides no alternative. ``free_a`` are vertices
        whose edge from ``a`` is known to be free (part of the last tick's first edge, which
        the chaser is moving along): theirs are not tested again.
        """
        n = self.n
        src, dst = n, n + 1
        if n == 0:
            return None
        x, y = self.xy[:, 0], self.xy[:, 1]
        dx, dy = x - b[0], y - b[1]
        hb = np.sqrt(dx * dx + dy * dy)
        dx, dy = x - a[0], y - a[1]
        ha_all = np.sqrt(dx * dx + dy * dy)
        inside = None
        limit = math.inf
        if math.isfinite(bound):
            limit = bound * (1.0 + 1e-9) + 1e-9
            inside = ha_all + hb <= limit
            ell = np.nonzero(inside)[0]
            si = ell[self._tangent_from(a, ell, ha_all[ell])]
            goal_ok = np.zeros(n, dtype=bool)
            goal_ok[ell[self._tangent_from(b, ell, hb[ell])]] = True
        else:
            goal_ok = self.tangent_at_vertices(b, hb)
            si = np.nonzero(self.tangent_at_vertices(a, ha_all))[0]
        if exclude_a:
            si = si[~np.isin(si, list(exclude_a))]
        if exclude_b:
            goal_ok[list(exclude_b)] = False
        g = np.full(n + 2, math.inf)
        parent = np.full(n + 2, -1, dtype=np.int64)
        closed = np.zeros(n + 2, dtype=bool)
        heap: List[Tuple[float, float, int, int]] = []
        ha = ha_all[si]
        fa = ha + hb[si]
        order = np.argsort(fa, kind='stable')
        # the start's candidate edges form a sorted stream merged with the heap, not pushed
        stream = list(zip(fa[order].tolist(), ha[order].tolist(), si[order].tolist()))
        k = 0
        checked = False
        refused = 0
        while heap or k < len(stream):
            if k < len(stream) and (not heap or stream[k][0] <= heap[0][0]):
                f, gv, u = stream[k]
                par = src
                k += 1
            else:
                f, gv, u, par = heapq.heappop(heap)
            if f > limit:
                return None
            if closed[u]:
                continue
            if checked:
                if u == dst and not goal_ok[par]:
                    continue            # pushed before the bulk test refused its edge
            elif ((par == src and u not in free_a and not self.free1(a, self.xy[u]))
                  or (u == dst and not self.free1(self.xy[par], b))):
                refused += 1
                if refused == _LAZY_REFUSALS:
                    checked = self._test_ends(a, b, stream, k, goal_ok)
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
            if inside is not None:
                better &= inside[idx]
            for v, gn in zip(idx[better].tolist(), ng[better].tolist()):
                g[v] = gn
                heapq.heappush(heap, (gn + hb[v], gn, v, u))
        return None

    def _test_ends(self, a: Point, b: Point, stream: list, k: int,
                   goal_ok: np.ndarray) -> bool:
        """
        Test the untested end edges at once; return True when done (the search trusts them).

        Lazy tests pay while few are refused (a near-straight path: the first candidates
        popped are free). Once :data:`_LAZY_REFUSALS` were refused (a maze, a target behind
        a wall), the rest are tested in one bulk query: the start's stream from ``k`` on is
        cut to its free edges, ``goal_ok`` to the vertices whose edge to ``b`` is free.
        False (nothing done) when more than :data:`_BATCH` are left: the tests stay lazy.
        """
        gi = np.nonzero(goal_ok)[0]
        rest = stream[k:]
        if len(rest) + len(gi) > _BATCH:
            return False
        si = np.array([e[2] for e in rest], dtype=np.int64)
        pa = np.broadcast_to(np.asarray(a, dtype=float), (len(si), 2))
        pb = np.broadcast_to(np.asarray(b, dtype=float), (len(gi), 2))
        ok = self.free(np.concatenate([pa, self.xy[gi]]).reshape(-1, 2),
                       np.concatenate([self.xy[si].reshape(-1, 2), pb]).reshape(-1, 2))
        stream[k:] = [e for e, free in zip(rest, ok[:len(si)].tolist()) if free]
        goal_ok[gi[~ok[len(si):]]] = False
        return True


def prepare(world: World, previous: Optional[World] = None,
            max_pairs: float = PREBUILD_PAIRS) -> VisibilityGraph:
    """
    Make ``world``'s complete visibility graph ahead of the chase, for :meth:`~VisibilityGraph.of`.

    The World builder's job (off the tick, docs/design.md section 26): from ``previous``'s
    graph when that one is complete (:meth:`VisibilityGraph.updated`: the obstacles that did
    not change keep their part), else built afresh (:meth:`VisibilityGraph.build`). A world
    with more than ``max_pairs`` candidate edges gets a graph that stays on demand; after one
    such world, the next is not counted again unless it has fewer vertices.

    :param world: the new World
    :param previous: the World it replaces (same obstacle store), if any
    """
    old = _GRAPHS.get(previous) if previous is not None else None
    if old is not None and old.complete:
        g = VisibilityGraph.updated(old, world, max_pairs)
    else:
        g = VisibilityGraph(world)
        if old is not None and old.over_limit and g.n >= old.n:
            g.over_limit = True         # no fewer vertices: still over (not counted again)
        else:
            g.build(max_pairs)
    with _GRAPHS_LOCK:
        got = _GRAPHS.get(world)
        if got is None or (g.complete and not got.complete):
            _GRAPHS[world] = g
        else:
            got.over_limit = got.over_limit or g.over_limit
            g = got
    return g


def _node_xy(graph: VisibilityGraph, k: int, a: Point, b: Point) -> Point:
    if k == graph.n:
        return a
    if k == graph.n + 1:
        return b
    return as_point(graph.xy[k])


def _bound(graph: VisibilityGraph, a: Point, b: Point, hint: Sequence[int]) -> float:
    """
    Return the length of a free path from ``a`` through some of ``hint``'s vertices to ``b``.

    ``hint`` is the last tick's path (its inner vertices, in order): the chaser and the target
    moved by at most h and a since, so the path with its two ends replaced is usually still
    free, and hardly longer than the new shortest one. The chaser may have passed the first
    vertex and the target may no longer need the last, so those are tried without them first.
    Returns inf when no such path is free (the search is then unbounded).
    """
    inner = [int(v) for v in hint if 0 <= int(v) < graph.n]
    if not inner or any((u, v) in graph.bad for u, v in zip(inner, inner[1:])):
        return math.inf
    # the chaser's end: without the first vertex, then with it; the target's end likewise
    heads = [1, 0] if len(inner) > 1 else [0]
    tails = [len(inner) - 1, len(inner)] if len(inner) > 1 else [1]
    pa, pb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ends_a = np.array([pa] * len(heads) + [graph.xy[inner[k - 1]] for k in tails])
    ends_b = np.array([graph.xy[inner[k]] for k in heads] + [pb] * len(tails))
    ok = graph.free(ends_a, ends_b)
    best = math.inf
    for i, head in enumerate(heads):
        if not ok[i]:
            continue
        for j, tail in enumerate(tails):
            if ok[len(heads) + j] and head < tail:
                pts = [a] + [as_point(graph.xy[v]) for v in inner[head:tail]] + [b]
                best = min(best, polyline_length(pts))
    return best


def shortest_route(world: World, a: Point, b: Point, verify: int = 0,
                   hint: Sequence[int] = (), bound: float = math.inf,
                   free_a: Set[int] = frozenset()
                   ) -> Optional[Tuple[Tuple[Point, ...], Tuple[int, ...]]]:
    """
    Return the shortest path from ``a`` to ``b`` and its inner vertices' ids, or None.

    :param verify: as for :func:`shortest_path`.
    :param hint: the inner vertex ids of a recent path (the last tick's): its length with the
        new ends bounds the search (:meth:`VisibilityGraph.search`); the answer is the same.
    :param bound: a likely upper bound of the length (the last tick's path, its rest plus the
        two ends' moves); a wrong one costs a second, unbounded search, never the answer.
    :param free_a: vertices whose edge from ``a`` is known to be free (not tested again)
    """
    graph = VisibilityGraph.of(world)
    if graph.free1(a, b) and (verify == 0 or world.segment_free(a, b)):
        return (a, b), ()
    ex_a: Set[int] = set()
    ex_b: Set[int] = set()
    if len(hint) and not math.isfinite(bound):
        bound = _bound(graph, a, b, hint)
    for _ in range(64):
        known = free_a - ex_a if free_a else free_a
        nodes = graph.search(a, b, ex_a, ex_b, bound, known)
        if nodes is None and math.isfinite(bound):
            bound = math.inf            # an edge of the hint was refused meanwhile
            nodes = graph.search(a, b, ex_a, ex_b, free_a=known)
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
            return tuple(pts), tuple(nodes[1:-1])
        u, v = bad
        _LOG.debug('visibility: edge %s refused by first_entry, searching again', bad)
        bound = math.inf
        if u == graph.n:
            ex_a.add(v)
        elif v == graph.n + 1:
            ex_b.add(u)
        else:
            graph.drop_edge(u, v)
    return None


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
    got = shortest_route(world, a, b, verify)
    return None if got is None else got[0]


def shortest_length(world: World, a: Point, b: Point) -> float:
    """Return the length of the shortest path from ``a`` to ``b`` (inf when there is none)."""
    path = shortest_path(world, a, b, verify=-1)
    return math.inf if path is None else polyline_length(path)


class Visibility(Avoider):
    """
    Reference method: each tick, the exact shortest path to the aim, stepped h along.

    Each tick runs A* on the reduced visibility graph of the (unioned, inflated) obstacles
    from the chaser to the current aim (:func:`shortest_route`), bounded by the last tick's
    path with its new ends (both moved by at most h and a); ``moved`` is the first h of
    that path and ``plan`` the rest. A tick whose straight line to the aim is free is CHASING,
    one that bends around an obstacle AVOIDING; no path at all is UNREACHABLE.
    """

    name = Method.VISIBILITY

    def __init__(self, world: World, config) -> None:
        super().__init__(world, config)
        self.reset()

    def reset(self) -> None:
        """Forget the last tick's path."""
        # where the last tick's step ended, its aim, and the length of its plan from there
        self._last: Optional[Tuple[Point, Point, float]] = None
        # where the last step ended inside the path's first edge, and that edge's vertex: a
        # chaser still there sees the vertex (a piece of a free edge)
        self._ahead: Optional[Tuple[Point, int]] = None

    def _bound(self, position: Point, aim: Point) -> float:
        """
        Return a likely bound of this tick's path: the last plan, its ends moved.

        The chaser moved along the last path, so its rest (plus any drift of a reported pose)
        leads to the last aim, and the aim moved by at most a; twice the aim's straight move
        allows for a target that slid round a corner. The bound only narrows the search (a
        wrong one costs a second search), so it need not be proven.
        """
        if self._last is None:
            return math.inf
        end, aim0, rest = self._last
        return rest + dist(position, end) + 2.0 * dist(aim, aim0)

    def step(self, position: Point, aim: Point) -> Step:
        """Plan one tick: the shortest path, its first h as ``moved``."""
        h = self.config.chaser_step
        bound = self._bound(position, aim)
        ahead = self._ahead
        known = frozenset((ahead[1],)) if ahead is not None and ahead[0] == position else (
            frozenset())
        self._last = None
        self._ahead = None
        for verify in (0, -1):
            got = shortest_route(self.world, position, aim, verify=verify, bound=bound,
                                 free_a=known)
            if got is None:
                return hold(position, UNREACHABLE)
            path = got[0]
            moved = truncate_polyline(path, h)
            if self.world.polyline_free(moved):
                status = CHASING if len(path) == 2 else AVOIDING
                rest = drop_polyline(path, h) if polyline_length(path) > h else ()
                if len(rest) > 1:
                    self._last = (moved[-1], aim, polyline_length(rest))
                if len(moved) == 2 and got[1] and dist(moved[-1], path[1]) > EPS:
                    self._ahead = (moved[-1], got[1][0])     # still on the way to path[1]
                return Step(moved, status, plan=rest if len(rest) > 1 else ())
            # a moved segment grazes an obstacle the bulk test missed: verify every edge
        _LOG.warning('visibility: no verified step from %s', position)
        return hold(position, UNREACHABLE)

    def path_length(self, a: Point, b: Point) -> Optional[float]:
        """Return the geodesic distance on the visibility graph (intercept lead)."""
        path = shortest_path(self.world, a, b, verify=0)
        return None if path is None else polyline_length(path)


__all__ = ['DEEP', 'PREBUILD_PAIRS', 'prepare', 'shortest_length', 'shortest_path',
           'shortest_route', 'Visibility', 'VisibilityGraph']
