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


"""The constrained triangulation of filled obstacles: it tiles each polygon exactly."""

import math

from chase_planner.core.triangles import triangle_area, triangulate
from chase_planner.core.world import World
from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
import pytest
import shapely
from shapely.affinity import translate
from shapely.geometry import box, MultiPolygon, Point, Polygon
from shapely.ops import unary_union
from strategies import obstacle

TOL = 1e-9


def star(cx, cy, radii, phase=0.0):
    n = len(radii)
    return [(cx + r * math.cos(phase + 2 * math.pi * k / n),
             cy + r * math.sin(phase + 2 * math.pi * k / n)) for k, r in enumerate(radii)]


def assert_tiles(geometry, tris):
    """Assert the triangles cover ``geometry`` exactly: same area, none outside or in a hole."""
    assert tris.ndim == 3 and tris.shape[1:] == (3, 2) and np.isfinite(tris).all()
    areas = triangle_area(tris)
    assert (areas > 0).all()  # counter-clockwise, none degenerate
    assert abs(areas.sum() - geometry.area) <= TOL * max(1.0, geometry.area)
    polys = shapely.polygons(np.concatenate([tris, tris[:, :1]], axis=1))
    # no triangle outside (holes are outside): nothing of any triangle beyond the polygon
    outside = shapely.area(shapely.difference(polys, geometry))
    assert outside.max(initial=0.0) <= TOL
    # no overlap, no gap: the union is the polygon, and its area is the sum of the parts
    union = unary_union(polys)
    assert abs(union.area - areas.sum()) <= TOL * max(1.0, geometry.area)
    assert union.symmetric_difference(geometry).area <= TOL * max(1.0, geometry.area)
    for poly in getattr(geometry, 'geoms', [geometry]):
        for hole in poly.interiors:
            assert shapely.area(shapely.intersection(polys, Polygon(hole))).max() <= TOL
    # every vertex is a vertex of the input: nothing is moved or invented
    given_pts = {tuple(c) for c in shapely.get_coordinates(geometry)}
    assert {tuple(p) for p in tris.reshape(-1, 2)} <= given_pts


SHAPES = {
    'square': box(0, 0, 1, 1),
    'triangle': Polygon([(0, 0), (3, 0), (1, 2)]),
    'clockwise L': Polygon([(0, 0), (0, 3), (1, 3), (1, 1), (3, 1), (3, 0)]),
    'U': Polygon([(0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)]),
    'comb': Polygon([(0, 0), (9, 0)] + [p for k in range(4, -1, -1) for p in
                                        ((2 * k + 1, 4), (2 * k, 4), (2 * k, 1))][:-1]
                    + [(0, 4)]),
    'collinear vertices': Polygon([(0, 0), (1, 0), (2, 0), (3, 0), (3, 1), (3, 2), (0, 2)]),
    'one hole': Polygon([(0, 0), (4, 0), (4, 4), (0, 4)], [[(1, 1), (1, 3), (3, 3), (3, 1)]]),
    'two holes': Polygon([(0, 0), (6, 0), (6, 3), (0, 3)],
                         [[(1, 1), (1, 2), (2, 2), (2, 1)], [(4, 1), (4, 2), (5, 2), (5, 1)]]),
    'hole touching the outline': Polygon([(0, 0), (4, 0), (4, 4), (0, 4)],
                                         [[(0, 2), (2, 3), (2, 1)]]),
    'ring (enclosure)': Point(0, 0).buffer(5).difference(Point(0, 0).buffer(4)),
    'sliver': Polygon([(0, 0), (10, 0), (10, 1e-4)]),
    'far from the origin': translate(Polygon([(0, 0), (4, 0), (4, 4), (0, 4)],
                                             [[(1, 1), (1, 3), (3, 3), (3, 1)]]), 9e5, -9e5),
    'circle of 2000 vertices': Point(1, 1).buffer(3, quad_segs=500),
    'multipolygon': MultiPolygon([box(0, 0, 1, 1), box(2, 0, 3, 1)]),
}


@pytest.mark.parametrize('name', list(SHAPES))
def test_triangles_tile_the_shape(name):
    shape = SHAPES[name]
    assert shape.is_valid
    assert_tiles(shape, triangulate(shape))


def test_world_obstacles_of_the_maps_are_tiled():
    from pathlib import Path
    from chase_planner.io.maps import load_map
    maps = Path(__file__).resolve().parent.parent / 'config' / 'maps'
    for path in sorted(maps.glob('*.geojson')):
        for radius in (0.0, 0.3):
            for poly in World(load_map(path).polygons(), radius).obstacles:
                assert_tiles(poly, triangulate(poly))


def test_empty_and_bad_input():
    assert triangulate(Polygon()).shape == (0, 3, 2)
    with pytest.raises(ValueError, match='invalid'):
        triangulate(Polygon([(0, 0), (2, 2), (2, 0), (0, 2)]))  # a bow-tie
    with pytest.raises(ValueError, match='Polygon'):
        triangulate(Point(0, 0))


@st.composite
def holed_polygon(draw):
    """Draw a star-shaped outline of radius >= 3 with up to four star-shaped holes inside."""
    # n >= 5 vertices at radius >= 3 enclose the disc of radius 3 cos(pi / 5) = 2.43, beyond
    # the holes' reach of 1.5 + 0.7; a triangle's edges can cut through a hole (invalid input)
    n = draw(st.integers(5, 24))
    outer = star(0, 0, draw(st.lists(st.floats(3.0, 8.0), min_size=n, max_size=n)),
                 draw(st.floats(0, math.pi)))
    k = draw(st.integers(0, 4))
    holes = []
    for j in range(k):
        m = draw(st.integers(3, 10))
        a = 2 * math.pi * j / max(k, 1)
        holes.append(star(1.5 * math.cos(a), 1.5 * math.sin(a),
                          draw(st.lists(st.floats(0.05, 0.7), min_size=m, max_size=m)),
                          draw(st.floats(0, math.pi))))
    poly = Polygon(outer, holes)
    return translate(poly, draw(st.floats(-100, 100)), draw(st.floats(-100, 100)))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(holed_polygon())
def test_random_polygons_with_holes_are_tiled(poly):
    assert poly.is_valid
    assert_tiles(poly, triangulate(poly))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(obstacle(), min_size=1, max_size=6), st.sampled_from([0.0, 0.2]))
def test_random_unioned_worlds_are_tiled(polys, radius):
    """The planner's obstacles: unioned and inflated, concave, with holes where rings close."""
    for poly in World(polys, radius).obstacles:
        assert_tiles(poly, triangulate(poly))
