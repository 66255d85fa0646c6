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
Filled obstacles for viewers: a polygon cut into triangles (docs/design.md section 15).

A constrained Delaunay triangulation (GEOS, through shapely) keeps every edge of the polygon,
outer ring and holes, as a triangle edge and uses no other vertices, so the triangles tile the
polygon exactly: their union is the polygon, holes stay empty, and no triangle reaches outside.
The viewers draw them as one triangle list per obstacle (RViz ``TRIANGLE_LIST`` markers,
Foxglove ``TriangleListPrimitive``).
"""

import logging
from typing import Iterable, List

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

__all__ = ['triangulate', 'triangle_area']

_LOG = logging.getLogger(__name__)


def triangle_area(triangles: np.ndarray) -> np.ndarray:
    """
    Return the signed area of each triangle (positive: counter-clockwise).

    :param triangles: array of shape (n, 3, 2)
    :return: array of shape (n,)
    """
    t = np.asarray(triangles, dtype=float).reshape(-1, 3, 2)
    a, b, c = t[:, 0], t[:, 1], t[:, 2]
    return 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1])
                  - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def _polygons(geometry: BaseGeometry) -> Iterable[Polygon]:
    if isinstance(geometry, Polygon):
        return () if geometry.is_empty else (geometry,)
    if isinstance(geometry, MultiPolygon):
        return tuple(geometry.geoms)
    raise ValueError(f'expected a Polygon or MultiPolygon, got {geometry.geom_type}')


def triangulate(geometry: BaseGeometry) -> np.ndarray:
    """
    Cut a valid polygon (holes allowed) or multipolygon into triangles that tile it exactly.

    Every triangle is counter-clockwise (its normal points up, +z, towards a viewer looking
    down on the map) and has a positive area; the triangles' areas add up to the polygon's
    and none lies outside it or in a hole.

    :param geometry: a valid shapely Polygon or MultiPolygon (an empty one gives no triangles)
    :return: float array of shape (n, 3, 2): n triangles of three (x, y) vertices
    :raises ValueError: not a polygon, or not valid
    """
    parts: List[np.ndarray] = []
    for poly in _polygons(geometry):
        if not poly.is_valid:
            reason = shapely.is_valid_reason(poly)
            raise ValueError(f'cannot triangulate an invalid polygon: {reason}')
        cdt = shapely.constrained_delaunay_triangles(poly)
        tris = shapely.get_parts(cdt)
        if len(tris) == 0:
            continue
        # each triangle is a closed ring of four points; the fourth repeats the first
        coords = shapely.get_coordinates(shapely.get_exterior_ring(tris)).reshape(-1, 4, 2)
        parts.append(coords[:, :3])
    if not parts:
        return np.zeros((0, 3, 2))
    out = np.concatenate(parts)
    area = triangle_area(out)
    clockwise = area < 0.0
    out[clockwise] = out[clockwise][:, ::-1]
    keep = area != 0.0
    if not keep.all():
        _LOG.debug('dropped %d triangles without area', int((~keep).sum()))
    return np.ascontiguousarray(out[keep])
