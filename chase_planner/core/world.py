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
The obstacle set: union, inflation, spatial index, boundary walks and free-space regions.

Obstacles are unioned (overlapping polygons merge, which is how rings and enclosures arise) and
inflated by the robot radius. What is left are disjoint polygons, possibly with holes; the chaser
may slide along their boundaries but never enters an interior. Every query goes through an
STRtree, so its cost grows with the obstacles near the query, not with all of them.
"""

from dataclasses import dataclass
import logging
import math
from numbers import Real
from typing import Iterable, List, Optional, Sequence, Tuple

from chase_planner.core.geometry import (
    as_point, check_coordinates, dist, EPS, MAX_COORDINATE, Point, shown, TINY)
from chase_planner.core.obstacles import polygons_of
import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient
from shapely.ops import unary_union

__all__ = ['BoundaryPos', 'Entry', 'HOLD_TOLERANCE', 'inflation_radius', 'World']

_LOG = logging.getLogger(__name__)


@dataclass(frozen=True)
class Entry:
    """Where a segment first enters an obstacle interior (the paper's INSC_POINT)."""

    index: int
    point: Point
    distance: float


@dataclass(frozen=True)
class BoundaryPos:
    """A position on a boundary: obstacle ``index``, ring (0 = exterior), arc length ``s``."""

    index: int
    ring: int
    s: float


class _Ring:
    """One closed ring with cumulative arc lengths, for walks by arc length."""

    __slots__ = ('coords', 'cum', 'length', 'line')

    def __init__(self, coords: np.ndarray) -> None:
        self.coords = coords
        seg = np.hypot(np.diff(coords[:, 0]), np.diff(coords[:, 1]))
        self.cum = np.concatenate(([0.0], np.cumsum(seg)))
        self.length = float(self.cum[-1])
        self.line = LineString(coords)

    def point_at(self, s: float) -> Point:
        s = s % self.length
        j = int(np.searchsorted(self.cum, s, side='right')) - 1
        j = min(max(j, 0), len(self.coords) - 2)
        seg = self.cum[j + 1] - self.cum[j]
        f = 0.0 if seg <= 0.0 else (s - self.cum[j]) / seg
        a, b = self.coords[j], self.coords[j + 1]
        return (float(a[0] + f * (b[0] - a[0])), float(a[1] + f * (b[1] - a[1])))

    def walk(self, s: float, d: float) -> Tuple[float, List[Point]]:
        """Walk ``d`` (signed) from arc length ``s``; return the end and the polyline."""
        pts = [self.point_at(s)]
        if d == 0.0 or self.length <= 0.0:
            return s % max(self.length, 1e-300), pts
        n = len(self.coords) - 1
        end = s + d
        if d > 0:
            k0 = math.floor(s / self.length)
            k1 = math.floor(end / self.length)
            for k in range(k0, k1 + 1):
                base = k * self.length
                for j in range(n):
                    v = base + self.cum[j]
                    if s < v < end:
                        pts.append(as_point(self.coords[j]))
        else:
            k0 = math.floor(s / self.length)
            k1 = math.floor(end / self.length)
            for k in range(k0, k1 - 1, -1):
                base = k * self.length
                for j in range(n - 1, -1, -1):
                    v = base + self.cum[j]
                    if end < v < s:
                        pts.append(as_point(self.coords[j]))
        pts.append(self.point_at(end))
        return end % self.length, pts


#: segments per quarter circle of the robot-radius inflation (10: the outline lies at most
#: 0.7 % of the radius further out than the radius, see :func:`inflation_radius`)
_QUAD_SEGS = 10
#: the buffer distance per metre of robot radius (see :func:`inflation_radius`)
_WIDEN = (1.0 + 1e-7) / math.cos(0.75 * math.pi / (2 * _QUAD_SEGS))
#: m^2 of an old obstacle per metre of its boundary that may lie outside the new World that
#: holds it (:meth:`World.holding`): a mean depth of 1 um, the rounding of the inflation's arcs
HOLD_TOLERANCE = 1e-6


def inflation_radius(radius: float) -> float:
    """
    Return the buffer distance that keeps every point of the outline at least ``radius`` away.

    GEOS draws the round join of a turn by A as n = round(A / q) equal chords, with
    q = pi / (2 quad_segs) and none at all when n = 0; their vertices lie on the circle of the
    buffer distance d. A chord of angle A / n comes closest to the corner at its middle, at
    d cos(A / 2n), and A / n < 1.5 q (the worst case is n = 1 with A just below 1.5 q); so
    d = radius / cos(0.75 q) keeps every chord at ``radius`` or more. Straight offset edges lie
    at d, the corners of concave turns further out; the factor 1 + 1e-7 covers GEOS's own
    rounding and its merging of offset points closer than 1e-6 d. (The former
    radius / cos(q / 2) assumed chords of q exactly and left the outline up to 0.6 % of the
    radius short.)
    """
    return radius * _WIDEN


def _merge(polys: List[Polygon], radius: float) -> List[Polygon]:
    """
    Return the union of the polygons inflated by ``radius``, as disjoint polygons.

    Inflation distributes over union, so each polygon is inflated first; then only the groups
    of polygons that meet (found with an STRtree) are unioned. Isolated obstacles, most of a
    large map, pass through untouched: a union of everything at once costs far more time and
    memory for the same result.
    """
    if not polys:
        return []
    geoms = np.array(polys, dtype=object)
    if radius > 0.0:
        # the arcs of a buffer are chords of a circle: a widened distance keeps them outside
        # the circle of ``radius``, so the inflated obstacle holds every point closer than
        # ``radius`` to the obstacle (clearance kept, docs/design.md section 7)
        geoms = shapely.buffer(geoms, inflation_radius(radius), quad_segs=_QUAD_SEGS)
    left, right = shapely.STRtree(geoms).query(geoms, predicate='intersects')
    parent = list(range(len(geoms)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b in zip(left.tolist(), right.tolist()):
        if a != b:
            ra, rb = root(a), root(b)
            if ra != rb:
                parent[max(ra, rb)] = min(ra, rb)
    groups: dict = {}
    for i in range(len(geoms)):
        groups.setdefault(root(i), []).append(i)
    out: List[Polygon] = []
    for members in groups.values():
        if len(members) == 1:
            out.extend(polygons_of(geoms[members[0]]))
        else:
            out.extend(polygons_of(unary_union(geoms[members])))
    return out


class World:
    """
    Obstacles as the planner sees them: unioned, inflated by the robot radius, indexed.

    :param polygons: valid shapely Polygons in the map frame, every vertex within the working
        range (``MAX_COORDINATE``); see :mod:`chase_planner.core.obstacles` for checking and
        repairing them.
    :param robot_radius: inflation of every obstacle, metres (>= 0).
    :raises ValueError: a polygon that is not valid, has a vertex outside the working range,
        or degenerates when its coordinates below ``TINY`` are set to zero (never dropped
        silently)
    """

    def __init__(self, polygons: Iterable[Polygon] = (), robot_radius: float = 0.0) -> None:
        if not (isinstance(robot_radius, Real) and not isinstance(robot_radius, bool)
                and 0.0 <= robot_radius <= MAX_COORDINATE):
            raise ValueError(f'robot_radius must be a number in [0, {MAX_COORDINATE:g}] m, got '
                             f'{shown(robot_radius)}')
        polys = [self._checked(i, p) for i, p in enumerate(polygons)]
        self.robot_radius = float(robot_radius)
        if self.robot_radius < TINY:
            robot_radius = 0.0
        parts = [orient(p, 1.0) for p in _merge(polys, robot_radius) if p.area > 0.0]
        self.obstacles: Tuple[Polygon, ...] = tuple(parts)
        self._geoms = np.array(self.obstacles, dtype=object)
        self._tree = shapely.STRtree(self._geoms)
        self._bbox = (shapely.bounds(self._geoms) if self.obstacles
                      else np.empty((0, 4), dtype=float))
        self._bbox_list = [tuple(float(v) for v in row) for row in self._bbox]
        b = self._bbox
        sizes = np.maximum(b[:, 2] - b[:, 0], b[:, 3] - b[:, 1])
        self._size = float(np.median(sizes)) if len(sizes) else 1.0
        self._hoods: List[tuple] = []
        # per-obstacle helpers, made when a query first touches the obstacle: a large world
        # pays only for the obstacles near the chaser and the target
        self._local: List[Optional[Tuple[BaseGeometry, np.ndarray, List[_Ring]]]] = (
            [None] * len(self.obstacles))
        holes = []
        self._hole_owner: List[Tuple[int, int]] = []
        for i, p in enumerate(self.obstacles):
            for j, h in enumerate(p.interiors):
                holes.append(Polygon(h))
                self._hole_owner.append((i, j + 1))
        self._holes = np.array(holes, dtype=object)
        for h in holes:
            shapely.prepare(h)
        self._hole_tree = shapely.STRtree(self._holes)
        # region bookkeeping (made lazily): hole ids by owner, the hole around each obstacle,
        # and pinch aliases (a hole joined to the region its rings touch)
        self._hole_ids: Optional[dict] = None
        self._outside: dict = {}
        self._alias: dict = {}
        self._pinch_done: set = set()
        if len(self.obstacles) < len(polys):
            _LOG.debug('%d polygons merged into %d obstacles', len(polys), len(self.obstacles))

    @staticmethod
    def _checked(i: int, p: object) -> Polygon:
        """Return obstacle ``i`` checked, with its coordinates below ``TINY`` set to zero."""
        if not isinstance(p, Polygon) or p.is_empty:
            raise ValueError(f'obstacle {i} is not a non-empty Polygon')
        xy = shapely.get_coordinates(p)
        check_coordinates(xy, f'obstacle {i}')
        if ((xy != 0.0) & (np.abs(xy) < TINY)).any():
            # GEOS overlays go wrong on subnormal coordinates (they return segments that are
            # not there); a sub-femtometre offset is zero for any map. The polygon that is left
            # must still be one: it is never dropped silently.
            p = shapely.transform(p, lambda c: np.where(np.abs(c) < TINY, 0.0, c))
            if not shapely.is_valid(p) or p.area <= 0.0:
                raise ValueError(f'obstacle {i} is not a valid polygon once its coordinates '
                                 f'below {TINY:g} m are set to zero')
        if not shapely.is_valid(p):  # the ufunc releases the GIL; the .is_valid property not
            raise ValueError(f'obstacle {i} is not a valid polygon: '
                             f'{shapely.is_valid_reason(p)}')
        return p

    def _helpers(self, i: int) -> Tuple[BaseGeometry, np.ndarray, List[_Ring]]:
        """Return obstacle i's prepared boundary, its vertices and its rings (made once)."""
        got = self._local[i]
        if got is None:
            p = self.obstacles[i]
            shapely.prepare(p)
            boundary = p.boundary
            shapely.prepare(boundary)
            rings = ([_Ring(np.asarray(p.exterior.coords))]
                     + [_Ring(np.asarray(h.coords)) for h in p.interiors])
            got = (boundary, np.asarray(shapely.get_coordinates(boundary)), rings)
            self._local[i] = got
        return got

    def _boundary(self, i: int) -> BaseGeometry:
        return self._helpers(i)[0]

    def _ring_list(self, i: int) -> List[_Ring]:
        return self._helpers(i)[2]

    # --- queries -----------------------------------------------------------------------------

    @property
    def empty(self) -> bool:
        """Return True when there are no obstacles."""
        return not self.obstacles

    def __len__(self) -> int:
        return len(self.obstacles)

    def bounds(self) -> Optional[Tuple[float, float, float, float]]:
        """Return (xmin, ymin, xmax, ymax) of all obstacles, or None without obstacles."""
        if self.empty:
            return None
        b = shapely.total_bounds(self._geoms)
        return (float(b[0]), float(b[1]), float(b[2]), float(b[3]))

    #: up to this many obstacles a plain bounding-box scan beats an STRtree query
    _SCAN_LIMIT = 32
    #: how many recent query neighbourhoods are kept (the chaser's and the target's, mostly)
    _KEEP = 4

    def _candidates(self, xmin: float, ymin: float, xmax: float, ymax: float):
        """
        Return the obstacles whose bounding box meets the given box.

        Small worlds are scanned. Larger ones ask the STRtree for a neighbourhood a few
        obstacle sizes around the query and keep it: the chaser moves h per tick, so the next
        queries fall inside it and cost a short scan instead of a tree query.
        """
        if len(self.obstacles) <= self._SCAN_LIMIT:
            return [i for i, (x0, y0, x1, y1) in enumerate(self._bbox_list)
                    if x0 <= xmax and x1 >= xmin and y0 <= ymax and y1 >= ymin]
        hoods = self._hoods
        for k, (hx0, hy0, hx1, hy1, local) in enumerate(hoods):
            if hx0 <= xmin and hy0 <= ymin and xmax <= hx1 and ymax <= hy1:
                if k:
                    hoods.insert(0, hoods.pop(k))
                break
        else:
            m = 4.0 * max(xmax - xmin, ymax - ymin, self._size)
            box = (xmin - m, ymin - m, xmax + m, ymax + m)
            local = [(int(i),) + self._bbox_list[int(i)]
                     for i in self._tree.query(shapely.box(*box))]
            hoods.insert(0, box + (local,))
            del hoods[self._KEEP:]
        return [i for i, x0, y0, x1, y1 in local
                if x0 <= xmax and x1 >= xmin and y0 <= ymax and y1 >= ymin]

    def _depth_inside(self, i: int, p: Point) -> bool:
        boundary = self._helpers(i)[0]      # prepares the obstacle too
        if not shapely.contains_xy(self.obstacles[i], p[0], p[1]):
            return False
        return boundary.distance(shapely.Point(p)) > EPS

    def obstacle_at(self, p: Point) -> Optional[int]:
        """
        Return the index of the obstacle whose interior holds ``p`` (ray casting), or None.

        A point on a boundary, or within ``EPS`` of it, is not inside.
        """
        if not (math.isfinite(p[0]) and math.isfinite(p[1])):
            raise ValueError(f'non-finite point {p!r}')
        for i in self._candidates(p[0], p[1], p[0], p[1]):
            if self._depth_inside(int(i), p):
                return int(i)
        return None

    def is_free(self, p: Point) -> bool:
        """Return True unless ``p`` lies inside an obstacle interior."""
        return self.obstacle_at(p) is None

    def _entry_on(self, i: int, a: Point, b: Point, line: LineString) -> Optional[float]:
        """Return the arc length along a->b where it first enters obstacle i, or None."""
        self._helpers(i)
        if not shapely.intersects(self.obstacles[i], line):
            return None
        length = line.length
        ax, ay = a
        ux, uy = (b[0] - ax) / length, (b[1] - ay) / length
        cuts = {0.0, length}
        for x, y in shapely.get_coordinates(shapely.intersection(self._boundary(i), line)):
            cuts.add(min(max((x - ax) * ux + (y - ay) * uy, 0.0), length))
        # GEOS reports no intersection where the segment passes a vertex it is collinear with
        # to within rounding (an edge of a merged piece running along the union's outline):
        # such vertices cut the segment too, so every interval is either in or out.
        v = self._helpers(i)[1]
        dx, dy = v[:, 0] - ax, v[:, 1] - ay
        t = dx * ux + dy * uy
        near = (np.abs(dx * uy - dy * ux) <= EPS) & (t > 0.0) & (t < length)
        if near.any():
            cuts.update(t[near].tolist())
        ts = sorted(cuts)
        for t0, t1 in zip(ts, ts[1:]):
            if t1 - t0 <= EPS:
                continue
            tm = 0.5 * (t0 + t1)
            if self._depth_inside(i, (ax + tm * ux, ay + tm * uy)):
                return t0
        return None

    def first_entry(self, a: Point, b: Point, index: Optional[int] = None) -> Optional[Entry]:
        """
        Return where segment a->b first enters an obstacle interior (eq. 8), or None.

        Sliding along an edge or touching a corner does not enter. With ``index`` only that
        obstacle is considered.

        :param a: start of the segment (LAST_POINT).
        :param b: end of the segment (NEXT POINT).
        :param index: restrict the check to one obstacle.
        """
        if dist(a, b) <= EPS:
            i = self.obstacle_at(a)
            if i is not None and (index is None or i == index):
                return Entry(i, a, 0.0)
            return None
        if index is not None:
            cands = [index]
        else:
            cands = self._candidates(min(a[0], b[0]), min(a[1], b[1]),
                                     max(a[0], b[0]), max(a[1], b[1]))
            if len(cands) == 0:
                return None
        line = LineString([a, b])
        best: Optional[Entry] = None
        for i in cands:
            t = self._entry_on(int(i), a, b, line)
            if t is not None and (best is None or t < best.distance):
                f = t / line.length
                best = Entry(int(i), (float(a[0] + f * (b[0] - a[0])),
                                      float(a[1] + f * (b[1] - a[1]))), t)
        return best

    def segment_free(self, a: Point, b: Point, index: Optional[int] = None) -> bool:
        """Return True when segment a->b enters no obstacle interior (only ``index`` if given)."""
        return self.first_entry(a, b, index) is None

    def polyline_free(self, points: Sequence[Point]) -> bool:
        """Return True when no segment of the polyline enters an obstacle interior."""
        return all(self.segment_free(p, q) for p, q in zip(points, points[1:]))

    def successor(self, old: 'World', index: int) -> Optional[int]:
        """
        Return the obstacle of this World that covers most of obstacle ``index`` of ``old``.

        None when none covers at least half of it (the obstacle is gone or moved).
        """
        p = old.obstacles[index]
        cands = self._tree.query(p, predicate='intersects')
        if len(cands) == 0:
            return None
        shared = shapely.area(shapely.intersection(self._geoms[cands], p))
        k = int(np.argmax(shared))
        return int(cands[k]) if shared[k] >= 0.5 * p.area else None

    def holding(self, old: 'World') -> Optional[List[int]]:
        """
        Return, for each obstacle of ``old``, the index of the new obstacle that holds it.

        None when this World does not hold every obstacle of ``old``: one was removed, moved or
        shrunk. Held means: a point inside the old obstacle lies inside the new one, and the old
        obstacle's area outside it is at most :data:`HOLD_TOLERANCE` m^2 per metre of its
        boundary (the rounding of two inflations of nested polygons). So a World that only
        grew (a scanner saw more cells, section 21) holds the old one; obstacles merge, so two
        old obstacles may be held by one new one.
        """
        if old is self:
            return list(range(len(self.obstacles)))
        if not old.obstacles:
            return []
        if not self.obstacles:
            return None
        inner = shapely.point_on_surface(old._geoms)
        left, right = self._tree.query(inner, predicate='within')
        held: List[Optional[int]] = [None] * len(old.obstacles)
        for a, b in zip(left.tolist(), right.tolist()):
            held[a] = int(b)
        if any(j is None for j in held):
            return None
        lost = shapely.area(shapely.difference(old._geoms, self._geoms[np.asarray(held)]))
        limit = HOLD_TOLERANCE * np.maximum(shapely.length(old._geoms), 1.0)
        if bool(np.any(lost > limit)):
            return None
        return [int(j) for j in held]

    # --- boundaries --------------------------------------------------------------------------

    def ring_coords(self, index: int, ring: int) -> np.ndarray:
        """Return the closed coordinate array of a ring (0 = exterior, then the holes)."""
        return self._ring_list(index)[ring].coords

    def ring_length(self, index: int, ring: int) -> float:
        """Return the perimeter of a ring."""
        return self._ring_list(index)[ring].length

    def ring_count(self, index: int) -> int:
        """Return the number of rings of an obstacle (1 + its holes)."""
        return len(self._ring_list(index))

    def locate(self, index: int, p: Point) -> BoundaryPos:
        """Return the boundary position of obstacle ``index`` nearest to ``p``."""
        sp = shapely.Point(p)
        best = None
        for r, ring in enumerate(self._ring_list(index)):
            d = ring.line.distance(sp)
            if best is None or d < best[0]:
                best = (d, r, float(ring.line.project(sp)))
        assert best is not None
        return BoundaryPos(index, best[1], best[2])

    def point_at(self, pos: BoundaryPos) -> Point:
        """Return the point of a boundary position."""
        return self._ring_list(pos.index)[pos.ring].point_at(pos.s)

    def walk(self, pos: BoundaryPos, distance: float) -> Tuple[BoundaryPos, Tuple[Point, ...]]:
        """
        Walk ``|distance|`` along the ring of ``pos``; positive follows the ring's order.

        Exterior rings run counter-clockwise and holes clockwise, so a positive walk keeps the
        obstacle on the left-hand side.

        :returns: the end position and the polyline walked (start and end included).
        """
        ring = self._ring_list(pos.index)[pos.ring]
        s, pts = ring.walk(pos.s, distance)
        return BoundaryPos(pos.index, pos.ring, s), tuple(pts)

    def boundary_distance(self, a: BoundaryPos, b: BoundaryPos) -> float:
        """Return the signed shortest arc length from ``a`` to ``b`` on the same ring."""
        if (a.index, a.ring) != (b.index, b.ring):
            raise ValueError('positions on different rings')
        length = self._ring_list(a.index)[a.ring].length
        d = (b.s - a.s) % length
        return d - length if d > 0.5 * length else d

    def on_boundary(self, index: int, p: Point, tol: float = 1e-7) -> bool:
        """Return True when ``p`` lies on the boundary of obstacle ``index`` within ``tol``."""
        return self._boundary(index).distance(shapely.Point(p)) <= tol

    def near_obstacles(self, p: Point, tol: float = 1e-7) -> List[int]:
        """Return the obstacles whose boundary passes within ``tol`` of ``p``."""
        cands = self._candidates(p[0] - tol, p[1] - tol, p[0] + tol, p[1] + tol)
        if len(cands) == 0:
            return []
        sp = shapely.Point(p)
        return [int(i) for i in cands if self._boundary(int(i)).distance(sp) <= tol]

    def nearest_boundary_point(self, index: int, p: Point) -> Point:
        """Return the point of obstacle ``index``'s boundary nearest to ``p``."""
        return self.point_at(self.locate(index, p))

    def nearest_boundary_point_from(self, index: int, p: Point, seen_from: Point) -> Point:
        """
        Return the nearest point to ``p`` on the rings of ``index`` facing ``seen_from``.

        This is the aim of docs/design.md rule 4b. A target inside a wall is approached from
        the side the chaser is on: of the obstacle's rings, only those on the chaser's region's
        side count (a room's inner face for a chaser in the room, the outline for one outside).
        When none does, the nearest point overall.

        :param index: the obstacle holding ``p``
        :param p: the point inside it (the sensed target)
        :param seen_from: a free point (the chaser)
        """
        if len(self._holes) == 0:
            return self.nearest_boundary_point(index, p)
        mine = self.region(seen_from)
        sp = shapely.Point(p)
        best: Optional[Tuple[float, int, float]] = None
        for r, ring in enumerate(self._ring_list(index)):
            raw = self._hole_id(index, r) if r > 0 else self._outside_of(index)
            if self._root(raw) != mine:
                continue
            d = ring.line.distance(sp)
            if best is None or d < best[0]:
                best = (d, r, float(ring.line.project(sp)))
        if best is None:
            return self.nearest_boundary_point(index, p)
        return self.point_at(BoundaryPos(index, best[1], best[2]))

    def circle_boundary_points(self, index: int, center: Point,
                               radius: float) -> List[Tuple[Point, BoundaryPos]]:
        """
        Return where the circle (center, radius) crosses the obstacle's boundary (eq. 7).

        The paper checks eq. 7 on the polygon's vertices only; this solves it on every edge, so
        a crossing in the middle of an edge is found too.
        """
        out: List[Tuple[Point, BoundaryPos]] = []
        cx, cy = center
        for r, ring in enumerate(self._ring_list(index)):
            p0 = ring.coords[:-1]
            d = ring.coords[1:] - p0
            f = p0 - (cx, cy)
            qa = np.einsum('ij,ij->i', d, d)
            qb = 2.0 * np.einsum('ij,ij->i', f, d)
            qc = np.einsum('ij,ij->i', f, f) - radius * radius
            disc = qb * qb - 4.0 * qa * qc
            ok = (disc >= 0.0) & (qa > 0.0)
            for j in np.nonzero(ok)[0]:
                sq = math.sqrt(disc[j])
                for t in {(-qb[j] - sq) / (2 * qa[j]), (-qb[j] + sq) / (2 * qa[j])}:
                    if 0.0 <= t <= 1.0:
                        pt = (float(p0[j, 0] + t * d[j, 0]), float(p0[j, 1] + t * d[j, 1]))
                        s = float(ring.cum[j] + t * (ring.cum[j + 1] - ring.cum[j]))
                        out.append((pt, BoundaryPos(index, r, s)))
        return out

    # --- free-space regions --------------------------------------------------------------------

    def _hole_id(self, index: int, ring: int) -> int:
        """Return the global id of hole ``ring`` (>= 1) of obstacle ``index``."""
        if self._hole_ids is None:
            self._hole_ids = {owner: k for k, owner in enumerate(self._hole_owner)}
        return self._hole_ids[(index, ring)]

    def _smallest_hole(self, p: Point) -> int:
        """Return the smallest hole whose closed polygon holds ``p``, -1 for none."""
        best, best_area = -1, math.inf
        if len(self._holes) == 0:
            return best
        for j in self._hole_tree.query(shapely.Point(p), predicate='covered_by'):
            area = self._holes[int(j)].area
            if area < best_area:
                best, best_area = int(j), area
        return best

    def _outside_of(self, index: int) -> int:
        """Return the raw region id around obstacle ``index``: the smallest hole holding it."""
        got = self._outside.get(index)
        if got is None:
            # an interior point of the obstacle lies in exactly the holes (of other obstacles)
            # that hold the whole obstacle, since obstacles are disjoint
            inner = self.obstacles[index].representative_point()
            got = self._smallest_hole((inner.x, inner.y))
            self._outside[index] = got
        return got

    def _join_pinches(self, index: int) -> None:
        """
        Give the holes of obstacle ``index`` that touch its outline or each other one region.

        A valid polygon's rings may touch at single points; the boundary is free, so a chaser
        passes such a pinch (the segment check of docs/design.md rule 5 lets it), and the two
        sides are one free region. Computed once per obstacle, the first time a region query
        meets it.
        """
        if index in self._pinch_done:
            return
        self._pinch_done.add(index)
        p = self.obstacles[index]
        if not p.interiors:
            return
        rings = np.array([p.exterior, *p.interiors], dtype=object)
        left, right = shapely.STRtree(rings).query(rings, predicate='intersects')
        pairs = [(int(a), int(b)) for a, b in zip(left.tolist(), right.tolist()) if a < b]
        if not pairs:
            return
        comp = list(range(len(rings)))

        def root(k: int) -> int:
            while comp[k] != k:
                k = comp[k]
            return k

        for a, b in pairs:
            ra, rb = root(a), root(b)
            if ra != rb:
                comp[max(ra, rb)] = min(ra, rb)
        for k in range(1, len(rings)):
            r = root(k)
            if r != k:
                # the component's representative: the outline (0) means the region around
                # the obstacle, else its first hole
                self._alias[self._hole_id(index, k)] = (
                    self._outside_of(index) if r == 0 else self._hole_id(index, r))
        _LOG.debug('obstacle %d: %d pinch contact(s) between its rings', index, len(pairs))

    def _root(self, region: int) -> int:
        """Follow the pinch aliases of a raw region id to its representative."""
        while region >= 0:
            self._join_pinches(self._hole_owner[region][0])
            nxt = self._alias.get(region)
            if nxt is None:
                return region
            region = nxt
        return region

    def region(self, p: Point) -> int:
        """
        Return an id of the connected free-space region holding ``p`` (-1 = the outside).

        The plane is unbounded and obstacles are disjoint after the union, so the bounded free
        regions are exactly the holes (minus any islands in them). A point on an obstacle's
        boundary, or in the obstacle's closed set within rounding of it (an aim of docs/design.md
        rule 4b, a chaser sliding along a wall), belongs to the region on the free side of the ring
        nearest to it: a hole's own region, or for the outline the region around the
        obstacle. Any other point belongs to the smallest hole that covers it, or to the
        outside. Holes that touch the outline or each other at a point are one region with
        it (the boundary is free, so a chaser passes the pinch).

        :param p: a point outside every interior (deeper points get the region of the
            nearest ring too)
        """
        if not (math.isfinite(p[0]) and math.isfinite(p[1])):
            raise ValueError(f'non-finite point {p!r}')
        if len(self._holes) == 0:
            return -1                  # no bounded region at all: the plane is one region
        for i in self._candidates(p[0], p[1], p[0], p[1]):
            i = int(i)
            self._helpers(i)           # prepares the obstacle
            if shapely.intersects_xy(self.obstacles[i], p[0], p[1]):
                ring = self.locate(i, p).ring
                raw = self._hole_id(i, ring) if ring > 0 else self._outside_of(i)
                return self._root(raw)
        return self._root(self._smallest_hole(p))

    def same_region(self, p: Point, q: Point) -> bool:
        """Return True when ``p`` and ``q`` lie in the same connected free-space region."""
        return self.region(p) == self.region(q)
