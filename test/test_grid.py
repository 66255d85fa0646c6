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

"""Occupancy grids to polygons: exactly the occupied cells, placed by the origin pose."""

import math

from chase_planner.core.grid import Grid, grid_polygons, GridError, occupied_mask
from chase_planner.core.obstacles import ObstacleError, polygons_from_arrays, polygons_from_rings
from hypothesis import given, HealthCheck, settings
from hypothesis import strategies as st
import numpy as np
import pytest
import shapely
from shapely.affinity import affine_transform
from shapely.geometry import Polygon
from shapely.ops import unary_union
from test_obstacle_verdicts import CASES

NAN = math.nan


def corner(grid, c, r):
    """Return the map point of a cell corner, written out here (the oracle)."""
    x0, y0, yaw = grid.origin
    u, v = c * grid.resolution, r * grid.resolution
    return (x0 + u * math.cos(yaw) - v * math.sin(yaw), y0 + u * math.sin(yaw) + v * math.cos(yaw))


def cells_union(grid, mask):
    """
    Return the union of the occupied cell squares, one rectangle per run of a row.

    The union is taken in cell coordinates, where every corner is an integer and GEOS is exact,
    then placed with :func:`corner`'s rotation and offset. (The union of the placed rectangles
    lost whole cells to rounding on some rotated grids: 7 of 1,426 on a 99 x 33 grid at yaw
    0.25, resolution 1.25.)
    """
    rows = np.zeros((mask.shape[0], mask.shape[1] + 2), dtype=bool)
    rows[:, 1:-1] = mask
    r, c = np.nonzero(rows[:, 1:] != rows[:, :-1])     # row by row, columns ascending
    a, b = c[::2], c[1::2]                              # the runs [a, b) of row r[::2]
    rects = shapely.box(a, r[::2], b, r[::2] + 1)
    x0, y0, yaw = grid.origin
    s, co, si = grid.resolution, math.cos(yaw), math.sin(yaw)
    return affine_transform(unary_union(rects), [s * co, -s * si, s * si, s * co, x0, y0])


def centres(grid, mask):
    """Return the map points of the cell centres of ``mask``: :func:`corner`, over arrays."""
    rows, cols = np.nonzero(mask)
    x0, y0, yaw = grid.origin
    u, v = (cols + 0.5) * grid.resolution, (rows + 0.5) * grid.resolution
    return np.column_stack((x0 + u * math.cos(yaw) - v * math.sin(yaw),
                            y0 + u * math.sin(yaw) + v * math.cos(yaw))).reshape(-1, 2)


@st.composite
def grids(draw):
    w = draw(st.integers(1, 200))
    h = draw(st.integers(1, 200))
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
    kind = draw(st.sampled_from(['noise', 'blocks', 'mixed']))
    data = np.zeros((h, w), dtype=np.int8)
    if kind in ('blocks', 'mixed'):
        for _ in range(int(rng.integers(1, 12))):
            r0, c0 = int(rng.integers(0, h)), int(rng.integers(0, w))
            data[r0:r0 + int(rng.integers(1, 40)), c0:c0 + int(rng.integers(1, 40))] = 100
    if kind in ('noise', 'mixed'):
        p = draw(st.floats(0.02, 0.6))
        noise = rng.random((h, w))
        data[noise < p] = rng.choice(np.array([-1, 30, 65, 100], dtype=np.int8),
                                     size=int((noise < p).sum()))
    res = draw(st.floats(0.01, 2.0))
    origin = (draw(st.floats(-1000.0, 1000.0)), draw(st.floats(-1000.0, 1000.0)),
              draw(st.floats(-math.pi, math.pi)))
    return Grid(data, res, origin)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(grids(), st.sampled_from([1, 50, 65, 100]), st.booleans())
def test_polygons_are_exactly_the_occupied_cells(grid, threshold, unknown):
    """Union = occupied squares (sym. difference <= 1e-9 of the map), centres in / out."""
    result = grid_polygons(grid, threshold, unknown)
    mask = occupied_mask(grid, threshold, unknown)
    expect = np.where(grid.data < 0, unknown, grid.data >= threshold)
    assert np.array_equal(mask, expect)
    assert result.occupied == int(mask.sum())
    assert all(p.is_valid and p.area > 0 for p in result.polygons)
    got = unary_union(result.polygons)
    oracle = cells_union(grid, mask)
    assert got.symmetric_difference(oracle).area <= 1e-9 * grid.area
    assert math.isclose(sum(p.area for p in result.polygons), mask.sum() * grid.resolution ** 2,
                        rel_tol=1e-9, abs_tol=1e-9 * grid.area)
    occ, free = centres(grid, mask), centres(grid, ~mask)
    if len(occ):
        assert shapely.contains_xy(got, occ[:, 0], occ[:, 1]).all()
    if len(free) and not got.is_empty:
        assert not shapely.intersects_xy(got, free[:, 0], free[:, 1]).any()
    # every vertex is a cell corner (not a cell centre): integer cell coordinates
    x0, y0, yaw = grid.origin
    for p in result.polygons[:20]:
        for ring in [p.exterior, *p.interiors]:
            xy = np.asarray(ring.coords) - (x0, y0)
            u = (xy[:, 0] * math.cos(yaw) + xy[:, 1] * math.sin(yaw)) / grid.resolution
            v = (-xy[:, 0] * math.sin(yaw) + xy[:, 1] * math.cos(yaw)) / grid.resolution
            assert np.allclose(u, np.round(u), atol=1e-6)
            assert np.allclose(v, np.round(v), atol=1e-6)


def test_courtyard_is_a_hole():
    """A ring of occupied cells around a free courtyard: one polygon with one hole."""
    data = np.zeros((12, 12), dtype=np.int8)
    data[2:10, 2:10] = 100
    data[4:8, 4:8] = 0
    grid = Grid(data, 0.5, (3.0, -2.0, 0.7))
    result = grid_polygons(grid)
    assert len(result.polygons) == 1
    (p,) = result.polygons
    assert len(p.interiors) == 1
    assert math.isclose(Polygon(p.interiors[0]).area, 16 * 0.25, rel_tol=1e-12)
    assert math.isclose(p.area, (64 - 16) * 0.25, rel_tol=1e-12)
    assert not p.contains(shapely.Point(corner(grid, 6, 6)))      # the courtyard's centre
    assert result.vertices == 8                                   # corners only


def test_row_zero_is_the_bottom_and_yaw_turns_about_the_origin():
    """Cell (row 0, col 0) touches the origin; yaw 90 deg puts column 1 above it."""
    data = np.zeros((2, 3), dtype=np.int8)
    data[0, 1] = 100
    flat = grid_polygons(Grid(data, 1.0, (10.0, 20.0, 0.0))).polygons[0]
    assert flat.bounds == (11.0, 20.0, 12.0, 21.0)
    turned = grid_polygons(Grid(data, 1.0, (10.0, 20.0, math.pi / 2))).polygons[0]
    assert np.allclose(turned.bounds, (9.0, 21.0, 10.0, 22.0))


def test_corner_touching_cells_are_two_valid_polygons():
    data = np.array([[100, 0], [0, 100]], dtype=np.int8)
    result = grid_polygons(Grid(data, 1.0))
    assert len(result.polygons) == 2 and all(p.is_valid for p in result.polygons)


def test_empty_and_full_grids():
    assert grid_polygons(Grid(np.zeros((5, 5), np.int8), 1.0)).polygons == ()
    full = grid_polygons(Grid(np.full((5, 7), 100, np.int8), 0.5)).polygons
    assert len(full) == 1 and math.isclose(full[0].area, 35 * 0.25)
    unknown = Grid(np.full((3, 3), -1, np.int8), 1.0)
    assert len(grid_polygons(unknown).polygons) == 1
    assert grid_polygons(unknown, unknown_is_obstacle=False).polygons == ()


@settings(max_examples=10, deadline=None)
@given(grids(), st.floats(0.01, 3.0))
def test_simplification_never_uncovers_an_occupied_centre(grid, tol_cells):
    """With a tolerance, every occupied cell centre stays inside; fewer vertices or as many."""
    tolerance = tol_cells * grid.resolution
    exact = grid_polygons(grid)
    simple = grid_polygons(grid, tolerance=tolerance)
    mask = occupied_mask(grid)
    occ = centres(grid, mask)
    if len(occ):
        assert shapely.contains_xy(unary_union(simple.polygons), occ[:, 0], occ[:, 1]).all()
    assert simple.vertices <= exact.vertices
    assert len(simple.polygons) == len(exact.polygons)


def test_simplification_fills_a_notch_and_refuses_to_cut_a_bump():
    """A notch may be filled (free space shrinks); a bump, whose centre it would cut, stays."""
    data = np.zeros((14, 24), dtype=np.int8)
    data[2:12, 2:22] = 100
    data[11, 10] = 0                        # a notch in the top edge
    grid = Grid(data, 0.1, (5.0, 5.0, 0.3))
    exact = grid_polygons(grid)
    assert exact.vertices == 8
    simple = grid_polygons(grid, tolerance=0.15)
    assert simple.vertices == 4 and simple.simplified == 1
    assert simple.polygons[0].area > exact.polygons[0].area
    data[11, 10] = 100
    data[12, 10] = 100                      # a bump on the top edge instead
    bump = Grid(data, 0.1, (5.0, 5.0, 0.3))
    refused = grid_polygons(bump, tolerance=0.15)
    assert refused.simplified == 0 and refused.vertices == 8
    occ = centres(bump, occupied_mask(bump))
    assert shapely.contains_xy(refused.polygons[0], occ[:, 0], occ[:, 1]).all()


@pytest.mark.parametrize('kwargs, word', [
    ({'values': [0] * 5, 'width': 2, 'height': 3, 'resolution': 1.0}, '5 values'),
    ({'values': [0] * 6, 'width': 2, 'height': 3, 'resolution': -1.0}, 'resolution'),
    ({'values': [0] * 6, 'width': 2, 'height': 3, 'resolution': 0.0}, 'resolution'),
    ({'values': [0] * 6, 'width': 2, 'height': 3, 'resolution': math.nan}, 'resolution'),
    ({'values': [0] * 6, 'width': 2, 'height': 3, 'resolution': 1.0,
      'origin': (0.0, math.inf, 0.0)}, 'origin'),
    ({'values': [], 'width': 0, 'height': 0, 'resolution': 1.0}, 'side'),
])
def test_bad_grids_are_one_line(kwargs, word):
    with pytest.raises(GridError, match=word) as info:
        Grid.of(**kwargs)
    assert '\n' not in str(info.value)


def test_grid_of_flat_values_row_zero_first():
    g = Grid.of(bytes([0, 100, 255, 0]), 2, 2, 1.0)   # 255 is -1 as int8
    assert g.data.tolist() == [[0, 100], [-1, 0]]
    assert g.same_as(Grid.of([0, 100, -1, 0], 2, 2, 1.0))
    assert not g.same_as(Grid.of([0, 100, -1, 0], 2, 2, 1.0, (0.0, 0.0, 0.1)))


def _verdict(fn, rings):
    try:
        polys, repaired = fn(rings, 'obstacle 7')
    except ObstacleError as exc:
        return ('rejected', str(exc))
    return ('ok', [p.wkt for p in polys], repaired)


@pytest.mark.parametrize('rings', [
    [c[0]] for c in CASES] + [
    [[(0, 0), (9, 0), (9, 9), (0, 9)], [(2, 2), (3, 2), (3, 3)], [(5, 5), (6, 5), (NAN, 6)]],
    [[(0, 0), (9, 0), (9, 9), (0, 9)], [(2, 2), (3, 2), (3, 3), (2, 2)]],
    [[(0, 0), (9, 0), (9, 9), (0, 9)], [(2, 2), (2, 2)]],
    [[(0, 0), (9, 0), (9, 0)], [(2, 2), (2, 3), (NAN, 2)]],
    [[(0, 0), (9, 0), (9, 9), (0, 9)], [(1, 1), (2, 1), (2, 2e8), (1, 2)]],
    [[(1e-120, 0), (9, 1e-101), (9, 9), (0, 9)]],
    [[(0, 0), (0, 0), (0, 0), (0, 0), (0, 0), (0, 0), (0, 0), (0, 0), (0, 0), (1, 0), (0, 1)]],
    [[(0, 0)] * 9 + [(1, 1)] * 3],
], ids=lambda rings: f'{len(rings)} ring(s), {sum(len(r) for r in rings)} vertices')
def test_array_pipeline_gives_the_same_verdicts(rings):
    """polygons_from_arrays (the grid's way in) and polygons_from_rings agree, message and all."""
    assert _verdict(polygons_from_arrays, [np.asarray(r, dtype=float) for r in rings]) == \
        _verdict(polygons_from_rings, rings)
