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
Occupancy grids to exact obstacle polygons (docs/design.md section 12).

A :class:`Grid` is what a ``nav_msgs/OccupancyGrid`` holds: ``width`` x ``height`` cells of
``resolution`` metres, values -1 (unknown) or 0..100, row 0 at the bottom, placed by the origin
pose ``(x, y, yaw)``: the pose of the lower-left corner of cell (0, 0), the grid rotated by
``yaw`` about that corner (as map_server and the message define it). A cell is an obstacle when
its value is >= ``threshold``, or when it is unknown and ``unknown_is_obstacle``.

:func:`grid_polygons` turns the occupied cells into polygons with holes whose union is exactly
the union of the occupied cell squares: the raster-to-vector step is GDAL's polygonize
(``rasterio.features.shapes``, 4-connected regions, so every ring runs along cell edges and
two regions touching only at a corner are two polygons), in cell-corner coordinates mapped by
the origin's affine transform. Every ring then goes through
:func:`chase_planner.core.obstacles.polygons_from_arrays`, the one obstacle pipeline.

Simplification (``tolerance`` > 0, metres) is Douglas-Peucker with topology kept, checked and
refused per polygon: a simplified polygon that no longer covers the centre of every occupied
cell it had is replaced by its exact polygon. So no occupied cell centre is ever outside the
obstacles; free space may shrink by up to about ``tolerance``.
"""

from dataclasses import dataclass
import logging
import math
from typing import Any, List, Sequence, Tuple

from affine import Affine
from chase_planner.core.obstacles import ObstacleError, polygons_from_arrays
import numpy as np
import shapely
from shapely.geometry import Polygon

__all__ = ['Grid', 'GridError', 'GridPolygons', 'grid_polygons', 'occupied_mask',
           'UNKNOWN', 'cell_transform', 'vertex_count']

_LOG = logging.getLogger(__name__)

#: the value of an unknown cell
UNKNOWN = -1
#: the largest grid side accepted (cells); bounds the memory a message can cost
MAX_SIDE = 20000


class GridError(ValueError):
    """A grid that cannot be used; the message is one line saying why."""


@dataclass(frozen=True)
class Grid:
    """
    An occupancy grid: cell values row by row, row 0 at the bottom.

    :param data: ``(height, width)`` int8 array of -1 (unknown) or 0..100
    :param resolution: cell side, m (> 0)
    :param origin: ``(x, y, yaw)`` of the lower-left corner of cell (0, 0), m, m, rad
    """

    data: Any
    resolution: float
    origin: Tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def width(self) -> int:
        """Return the number of columns."""
        return int(self.data.shape[1])

    @property
    def height(self) -> int:
        """Return the number of rows."""
        return int(self.data.shape[0])

    @property
    def area(self) -> float:
        """Return the area the grid covers, m^2."""
        return self.width * self.height * self.resolution ** 2

    def same_as(self, other: 'Grid') -> bool:
        """Return True when ``other`` has the same placement and the same cell values."""
        return (self.resolution == other.resolution and self.origin == other.origin
                and self.data.shape == other.data.shape
                and bool(np.array_equal(self.data, other.data)))

    @classmethod
    def of(cls, values: Sequence[int], width: int, height: int, resolution: float,
           origin: Sequence[float] = (0.0, 0.0, 0.0)) -> 'Grid':
        """
        Return a checked grid from flat row-major values (as ``OccupancyGrid.data``).

        :param values: ``width * height`` values, row 0 (the bottom row) first
        :param width: columns
        :param height: rows
        :param resolution: cell side, m
        :param origin: ``(x, y, yaw)``
        :raises GridError: a size that does not match, a resolution that is not a positive
            number, a non-finite origin
        """
        if not (0 < width <= MAX_SIDE and 0 < height <= MAX_SIDE):
            raise GridError(f'grid of {width} x {height} cells: each side must be in '
                            f'[1, {MAX_SIDE}]')
        if len(values) != width * height:
            raise GridError(f'grid data has {len(values)} values, but width x height = '
                            f'{width} x {height} = {width * height}')
        if not (isinstance(resolution, (int, float)) and math.isfinite(resolution)
                and resolution > 0.0):
            raise GridError(f'grid resolution {resolution!r} must be a positive number of '
                            'metres')
        if len(origin) != 3 or not all(math.isfinite(float(v)) for v in origin):
            raise GridError(f'grid origin {list(origin)!r} must be three finite numbers '
                            '(x, y, yaw)')
        data = np.frombuffer(bytes(values), dtype=np.int8) if isinstance(
            values, (bytes, bytearray)) else np.asarray(values, dtype=np.int8)
        return cls(data.reshape(height, width), float(resolution),
                   (float(origin[0]), float(origin[1]), float(origin[2])))


@dataclass(frozen=True)
class GridPolygons:
    """
    The obstacles of a grid.

    :param polygons: valid polygons (holes kept), in map coordinates
    :param occupied: the number of occupied cells
    :param simplified: polygons whose simplification was kept (the others are exact)
    """

    polygons: Tuple[Polygon, ...]
    occupied: int
    simplified: int = 0

    @property
    def vertices(self) -> int:
        """Return the number of distinct vertices of all rings (closing points not counted)."""
        return vertex_count(self.polygons)


def vertex_count(polygons: Sequence[Polygon]) -> int:
    """Return the vertices of the polygons' rings, the closing point of each ring not counted."""
    return sum(len(p.exterior.coords) - 1 + sum(len(r.coords) - 1 for r in p.interiors)
               for p in polygons)


def cell_transform(grid: Grid) -> Affine:
    """
    Return the affine map from cell-corner coordinates ``(column, row)`` to map ``(x, y)``.

    ``(0, 0)`` is the lower-left corner of cell (0, 0), ``(width, height)`` the upper-right
    corner of the last cell; the grid is rotated by the origin's yaw about its origin.
    """
    x, y, yaw = grid.origin
    r = grid.resolution
    c, s = math.cos(yaw), math.sin(yaw)
    return Affine(r * c, -r * s, x, r * s, r * c, y)


def occupied_mask(grid: Grid, threshold: int = 65, unknown_is_obstacle: bool = True) -> Any:
    """
    Return the ``(height, width)`` boolean mask of obstacle cells.

    :param grid: the grid
    :param threshold: a known cell is an obstacle when its value is >= this (1..100)
    :param unknown_is_obstacle: an unknown cell (value < 0) is an obstacle
    """
    if not 1 <= threshold <= 100:
        raise GridError(f'grid threshold {threshold!r} must be in [1, 100]')
    data = grid.data
    mask = data >= threshold          # threshold >= 1: unknown (-1) is never above it
    if unknown_is_obstacle:
        mask |= data < 0
    return mask


def _exact_polygons(mask: Any, transform: Affine, name: str) -> List[Polygon]:
    from rasterio import features  # here: a node that only counts vertices need not load GDAL
    out: List[Polygon] = []
    source = mask.view(np.uint8)      # bool and uint8 share the layout: no copy
    for k, (geom, _value) in enumerate(features.shapes(source, mask=mask, connectivity=4,
                                                       transform=transform)):
        try:
            polys, repaired = polygons_from_arrays(geom['coordinates'], f'{name} region {k}')
        except ObstacleError as exc:  # a region always has area: never seen
            raise GridError(str(exc)) from None
        if repaired:
            # a region pinched at one corner: make_valid keeps its cells exactly
            _LOG.debug('%s region %d: ring touching itself at a corner, made valid', name, k)
        out.extend(polys)
    return out


def _simplify(polygons: List[Polygon], mask: Any, transform: Affine,
              tolerance: float) -> Tuple[List[Polygon], int]:
    rows, cols = np.nonzero(mask)
    a, b, c, d, e, f = transform[:6]
    xs = a * (cols + 0.5) + b * (rows + 0.5) + c
    ys = d * (cols + 0.5) + e * (rows + 0.5) + f
    xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    margin = 1e-6 * transform_scale(transform)
    out: List[Polygon] = []
    kept = 0
    for exact in polygons:
        simple = exact.simplify(tolerance, preserve_topology=True)
        if not isinstance(simple, Polygon) or simple.is_empty or not simple.is_valid:
            out.append(exact)
            continue
        minx, miny, maxx, maxy = exact.bounds
        near = (xs >= minx) & (xs <= maxx) & (ys >= miny) & (ys <= maxy)
        cx, cy = xs[near], ys[near]
        mine = shapely.contains_xy(exact, cx, cy)
        cx, cy = cx[mine], cy[mine]
        edge = simple.boundary
        shapely.prepare(edge)
        # inside, and not on the edge (a diagonal through the centres is on it up to rounding)
        if (bool(np.all(shapely.contains_xy(simple, cx, cy)))
                and not bool(np.any(shapely.dwithin(edge, shapely.points(cx, cy), margin)))):
            out.append(simple)
            kept += 1
        else:           # it would uncover an occupied cell centre: refused
            out.append(exact)
    return out, kept


def transform_scale(transform: Affine) -> float:
    """Return the cell side of a cell transform, m."""
    return math.hypot(transform.a, transform.d)


def grid_polygons(grid: Grid, threshold: int = 65, unknown_is_obstacle: bool = True,
                  tolerance: float = 0.0, name: str = 'grid') -> GridPolygons:
    """
    Return the obstacle polygons of a grid: exactly its occupied cells (or simplified).

    :param grid: the grid
    :param threshold: a known cell is an obstacle when its value is >= this
    :param unknown_is_obstacle: unknown cells are obstacles
    :param tolerance: Douglas-Peucker tolerance, m (0: exact); a simplification that would
        leave an occupied cell centre outside is refused for that polygon
    :param name: how messages name the grid
    :raises GridError: a polygon the obstacle pipeline rejects (more vertices than an obstacle
        may have)
    """
    mask = occupied_mask(grid, threshold, unknown_is_obstacle)
    transform = cell_transform(grid)
    polygons = _exact_polygons(mask, transform, name) if mask.any() else []
    kept = 0
    if tolerance > 0.0 and polygons:
        polygons, kept = _simplify(polygons, mask, transform, tolerance)
    return GridPolygons(tuple(polygons), int(mask.sum()), kept)
