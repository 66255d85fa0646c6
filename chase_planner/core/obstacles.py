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
Obstacle polygons from any source: validation, repair, hole splitting, the obstacle store.

Every obstacle the package takes in goes through :func:`polygons_from_rings` (or its numpy
twin :func:`polygons_from_arrays`, same verdicts, for an occupancy grid's polygons): a feature
of a GeoJSON map (``chase_planner.io.maps``), a message on the ``obstacles`` topic
(``chase_planner.ros.conversions``), an obstacle recorded in a bag (``chase_planner.io.run``,
replay). So one polygon gets one verdict wherever it comes from:

- a vertex that is not two real numbers, not finite, or outside the working range
  (``|x|, |y| <= MAX_COORDINATE``, docs/design.md section 3.1): rejected;
- coordinates below ``TINY`` (1e-100 m) are set to zero first, so what follows judges the
  polygon that the planner will use;
- a ring with fewer than three distinct vertices: rejected;
- rings that do not make a valid polygon (a self-intersection, a bow-tie): repaired with
  ``make_valid`` into their polygonal parts (never ``buffer(0)``, which drops lobes) and
  reported as repaired;
- nothing with an area left: rejected;
- more than ``MAX_VERTICES`` vertices, or more than ``MAX_PIECES`` pieces after the repair:
  rejected (this bounds the work one obstacle can cost a node).

Finiteness is checked before any geometry is built (shapely takes a NaN point as free space).
A rejection raises :class:`ObstacleError`; the caller keeps its last valid set.
:class:`ObstacleStore` is the set a node keeps from a map file and the topic (upsert by id, no
vertices removes the id).
"""

import logging
import math
from numbers import Real
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple

from chase_planner.core.geometry import MAX_COORDINATE, shown, TINY
import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import split, unary_union

__all__ = ['MAX_PIECES', 'MAX_VERTICES', 'ObstacleError', 'ObstacleStore', 'obstacle_pieces',
           'polygons_from_arrays', 'polygons_from_rings', 'polygons_of', 'split_holes',
           'union_matches']

_LOG = logging.getLogger(__name__)

Ring = Sequence[Sequence[float]]

#: the most vertices one obstacle (all its rings) may have; bounds the work per message
MAX_VERTICES = 200_000
#: the most pieces ``make_valid`` may split one obstacle into (a ring crossing itself
#: everywhere gives thousands)
MAX_PIECES = 256


class ObstacleError(ValueError):
    """An obstacle that cannot be used; the message names it and says why."""


def polygons_of(geom: BaseGeometry) -> List[Polygon]:
    """Return the polygons with area in a geometry (parts of collections included)."""
    if geom.is_empty:
        return []
    if isinstance(geom, Polygon):
        return [geom] if geom.area > 0.0 else []
    out: List[Polygon] = []
    for part in getattr(geom, 'geoms', ()):
        out.extend(polygons_of(part))
    return out


def _vertex(value: Any, name: str, k: int) -> Tuple[float, float]:
    if (not isinstance(value, (list, tuple)) or len(value) < 2
            or not all(isinstance(v, Real) and not isinstance(v, bool) for v in value[:2])):
        raise ObstacleError(f'{name} rejected: vertex {k} must be [x, y] numbers, got '
                            f'{shown(value)}')
    try:
        x, y = float(value[0]), float(value[1])
    except OverflowError:             # an integer beyond the float range
        x = y = math.inf
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ObstacleError(f'{name} rejected: vertex {k} has a non-finite coordinate '
                            f'({x!r}, {y!r})')
    if abs(x) > MAX_COORDINATE or abs(y) > MAX_COORDINATE:
        raise ObstacleError(f'{name} rejected: vertex {k} ({x!r}, {y!r}) is outside the '
                            f'working range |x|, |y| <= {MAX_COORDINATE:g} m')
    return (x if abs(x) >= TINY else 0.0, y if abs(y) >= TINY else 0.0)


def _ring(coords: Any, name: str) -> List[Tuple[float, float]]:
    if not isinstance(coords, (list, tuple)):
        raise ObstacleError(f'{name} rejected: a ring must be a list of [x, y] vertices')
    pts = [_vertex(c, name, k) for k, c in enumerate(coords)]
    if len(pts) > 1 and pts[0] == pts[-1]:
        pts = pts[:-1]
    distinct = len(set(pts))
    if distinct < 3:
        raise ObstacleError(f'{name} rejected: fewer than three distinct vertices '
                            f'(got {distinct})')
    return pts


def polygons_from_rings(rings: Sequence[Ring], name: str) -> Tuple[Tuple[Polygon, ...], bool]:
    """
    Return the valid polygons of an exterior ring and its holes, and whether a repair was needed.

    :param rings: the exterior ring, then the holes; each a sequence of [x, y] vertices
        (further coordinates, such as a GeoJSON altitude, are ignored; closed or not)
    :param name: how messages name the obstacle, e.g. ``obstacle 3`` or
        ``map.geojson: feature 3 (id 'rock')``
    :raises ObstacleError: a bad vertex, a degenerate ring, no area left after repair, or more
        than ``MAX_VERTICES`` vertices or ``MAX_PIECES`` repaired pieces
    """
    if not isinstance(rings, (list, tuple)) or not rings:
        raise ObstacleError(f'{name} rejected: a polygon needs at least an exterior ring')
    count = sum(len(r) if isinstance(r, (list, tuple)) else 0 for r in rings)
    if count > MAX_VERTICES:
        raise ObstacleError(f'{name} rejected: {count} vertices, more than the {MAX_VERTICES} '
                            'an obstacle may have (simplify it)')
    checked = [_ring(r, f'{name} ring {j}' if j else name) for j, r in enumerate(rings)]
    return _valid_polygons(checked, name)


def polygons_from_arrays(rings: Sequence[Any], name: str) -> Tuple[Tuple[Polygon, ...], bool]:
    """
    Return what :func:`polygons_from_rings` returns, for rings given as ``(n, 2)`` arrays.

    The same verdicts and messages, with the vertex checks done by numpy (an occupancy grid's
    hundreds of thousands of vertices, ``chase_planner.core.grid``).

    :param rings: the exterior ring, then the holes; each an array-like of shape ``(n, >= 2)``
    :param name: how messages name the obstacle
    :raises ObstacleError: as :func:`polygons_from_rings`
    """
    if len(rings) == 0:
        raise ObstacleError(f'{name} rejected: a polygon needs at least an exterior ring')
    arrays = [np.asarray(r, dtype=float) for r in rings]
    for j, a in enumerate(arrays):
        if a.ndim != 2 or a.shape[1] < 2:
            raise ObstacleError(f'{name if not j else f"{name} ring {j}"} rejected: a ring must '
                                'be a list of [x, y] vertices')
    count = sum(len(a) for a in arrays)
    if count > MAX_VERTICES:
        raise ObstacleError(f'{name} rejected: {count} vertices, more than the {MAX_VERTICES} '
                            'an obstacle may have (simplify it)')
    # the vertex checks in one pass over every ring, the ring's message on a failure
    xy = np.concatenate([a[:, :2] for a in arrays])
    ends = np.cumsum([len(a) for a in arrays])
    bad = ~np.isfinite(xy).all(axis=1)
    far = (np.abs(np.where(bad[:, None], 0.0, xy)) > MAX_COORDINATE).any(axis=1)
    if bad.any() or far.any():
        i = int(np.argmax(bad | far))
        j = int(np.searchsorted(ends, i, side='right'))
        k = i - (int(ends[j - 1]) if j else 0)
        for jj, r in enumerate(arrays[:j]):     # rings are judged in order, as one by one
            r = r[:, :2]
            _ring_array(np.where(np.abs(r) < TINY, 0.0, r), f'{name} ring {jj}' if jj else name)
        ring = f'{name} ring {j}' if j else name
        x, y = float(xy[i, 0]), float(xy[i, 1])
        if bad[i]:
            raise ObstacleError(f'{ring} rejected: vertex {k} has a non-finite coordinate '
                                f'({x!r}, {y!r})')
        raise ObstacleError(f'{ring} rejected: vertex {k} ({x!r}, {y!r}) is '
                            f'outside the working range |x|, |y| <= {MAX_COORDINATE:g} m')
    xy[np.abs(xy) < TINY] = 0.0
    checked = [_ring_array(r, f'{name} ring {j}' if j else name)
               for j, r in enumerate(np.split(xy, ends[:-1]))]
    return _valid_polygons(checked, name)


def _ring_array(xy: Any, name: str) -> Any:
    if len(xy) > 1 and xy[0, 0] == xy[-1, 0] and xy[0, 1] == xy[-1, 1]:
        xy = xy[:-1]
    distinct = _distinct_upto_3(xy)
    if distinct < 3:
        raise ObstacleError(f'{name} rejected: fewer than three distinct vertices '
                            f'(got {distinct})')
    return xy


def _distinct_upto_3(xy: Any) -> int:
    """Return the number of distinct rows of ``xy``, or 3 when there are at least three."""
    head = set(map(tuple, xy[:8].tolist()))
    if len(head) >= 3 or len(xy) <= 8:
        return min(len(head), 3)
    off0 = (xy != xy[0]).any(axis=1)
    if not off0.any():
        return 1
    off1 = off0 & (xy != xy[int(np.argmax(off0))]).any(axis=1)
    return 3 if off1.any() else 2


def _valid_polygons(checked: List[Any], name: str) -> Tuple[Tuple[Polygon, ...], bool]:
    poly = Polygon(checked[0], checked[1:])
    # shapely.is_valid releases the GIL (the .is_valid property does not), so a long check of
    # a big polygon on the planner's World builder thread leaves the ticks alone
    if shapely.is_valid(poly) and poly.area > 0.0:
        return (poly,), False
    reason = shapely.is_valid_reason(poly)
    parts = tuple(polygons_of(shapely.make_valid(poly)))
    if len(parts) > MAX_PIECES:
        raise ObstacleError(f'{name} rejected: not a valid polygon ({reason}) and make_valid '
                            f'splits it into {len(parts)} pieces, more than {MAX_PIECES} '
                            '(redraw the ring without crossings)')
    if not parts:
        raise ObstacleError(f'{name} rejected: not a usable polygon ({reason}) and make_valid '
                            'leaves no area')
    # the caller reports the repair (the node's log, the map loader): debug here, not twice
    _LOG.debug('%s: repaired with make_valid (%s) into %d polygon(s)', name, reason,
               len(parts))
    return parts, True


# --- holes ---------------------------------------------------------------------------------------

def _cut(polygon: Polygon, line: LineString) -> Optional[List[Polygon]]:
    pieces = polygons_of(split(polygon, line))
    if len(pieces) < 2 or any(len(p.interiors) >= len(polygon.interiors) for p in pieces):
        return None
    return pieces


def split_holes(polygon: Polygon) -> List[Polygon]:
    """
    Split a polygon with holes into hole-free pieces whose union is the polygon.

    Each hole is cut open by a vertical (else horizontal) line through a point inside it; the
    pieces share the cut edges exactly, so their union is the original polygon.

    :param polygon: a valid polygon
    :return: hole-free polygons; ``[polygon]`` when it has no holes
    :raises ValueError: the polygon could not be split (never seen for a valid polygon)
    """
    if not polygon.interiors:
        return [polygon]
    minx, miny, maxx, maxy = polygon.bounds
    pad = 1.0 + (maxx - minx) + (maxy - miny)
    hole = Polygon(polygon.interiors[0])
    for c in (hole.representative_point(), hole.centroid):
        if not hole.contains(c):
            continue
        for line in (LineString([(c.x, miny - pad), (c.x, maxy + pad)]),
                     LineString([(minx - pad, c.y), (maxx + pad, c.y)])):
            pieces = _cut(polygon, line)
            if pieces is not None:
                return [q for p in pieces for q in split_holes(p)]
    raise ValueError('polygon with holes could not be split into hole-free pieces')


def obstacle_pieces(features: Iterable[Sequence[Polygon]]) -> List[Tuple[int, Polygon]]:
    """
    Return ``(id, piece)`` for the hole-free pieces of an obstacle map's features.

    The first piece of feature ``i`` gets id ``i``; further pieces (more polygons of a
    MultiPolygon, pieces cut out of holes) get ids after the last feature, in order. The same
    map always gives the same ids.

    :param features: the polygons of each feature, in file order
    """
    groups = [list(g) for g in features]
    out: List[Tuple[int, Polygon]] = []
    extra = len(groups)
    for i, group in enumerate(groups):
        pieces = [q for poly in group for q in split_holes(poly)]
        if not pieces:
            continue
        out.append((i, pieces[0]))
        for piece in pieces[1:]:
            out.append((extra, piece))
            extra += 1
    return out


def union_matches(pieces: Sequence[Polygon], original: BaseGeometry, tol: float = 1e-9) -> bool:
    """Return True when the union of ``pieces`` covers exactly ``original`` (relative ``tol``)."""
    diff = unary_union(list(pieces)).symmetric_difference(original).area
    return diff <= tol * max(original.area, 1.0)


# --- the store -----------------------------------------------------------------------------------

class ObstacleStore:
    """
    The obstacle set a node keeps from a map file and the ``obstacles`` topic.

    Topic obstacles are upserted by id; no vertices removes the id. An obstacle that cannot be
    used changes nothing (the last valid set is kept). ``version`` grows on every change, so a
    node rebuilds its World only when the set changed.
    """

    def __init__(self) -> None:
        self._map: Tuple[Polygon, ...] = ()
        self._topic: Dict[int, Tuple[Polygon, ...]] = {}
        self._scan: Tuple[Polygon, ...] = ()
        self.version = 0

    def set_map(self, polygons: Iterable[Polygon]) -> None:
        """Replace the polygons that come from a map file."""
        self._map = tuple(polygons)
        self.version += 1

    def set_scan(self, polygons: Iterable[Polygon]) -> None:
        """Replace the polygons a laser scanner's local grid shows (docs/design.md 19)."""
        self._scan = tuple(polygons)
        self.version += 1

    def apply(self, oid: int, points: Ring, name: Optional[str] = None) -> Optional[str]:
        """
        Upsert obstacle ``oid`` with the polygon of ``points``; no points removes it.

        :param oid: the obstacle id
        :param points: the vertices of its (hole-free) outline
        :param name: how messages name it (default ``obstacle <oid>``)
        :return: a log line when the polygon was repaired, else None
        :raises ObstacleError: the obstacle was rejected (the set is unchanged)
        """
        name = name or f'obstacle {oid}'
        if len(points) == 0:
            if self._topic.pop(oid, None) is not None:
                self.version += 1
            return None
        polygons, repaired = polygons_from_rings([points], name)
        if self._topic.get(oid) != polygons:
            self._topic[oid] = polygons
            self.version += 1
        if repaired:
            return (f'{name} was not a valid polygon (self-intersecting); repaired with '
                    f'make_valid into {len(polygons)} part(s)')
        return None

    def ids(self) -> List[int]:
        """Return the ids of the topic obstacles."""
        return sorted(self._topic)

    def polygons(self) -> List[Polygon]:
        """Return every polygon: the map's, the topic's in id order, then the scanned ones."""
        out = list(self._map)
        for oid in sorted(self._topic):
            out.extend(self._topic[oid])
        out.extend(self._scan)
        return out

    def __len__(self) -> int:
        return len(self._map) + sum(len(v) for v in self._topic.values()) + len(self._scan)
