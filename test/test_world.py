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

"""Geometry tables for the World: points, segments, unions, concave shapes, holes, walks."""

import math

from chase_planner.core.world import World
import numpy as np
import pytest
import shapely
from shapely.geometry import box, LineString, Polygon

SQUARE = box(0, 0, 2, 2)
U_SHAPE = Polygon([(0, 0), (6, 0), (6, 4), (4, 4), (4, 1), (2, 1), (2, 4), (0, 4)])
RING = box(0, 0, 10, 10).difference(box(3, 3, 7, 7))


@pytest.mark.parametrize('polys, point, free', [
    ([SQUARE], (1.0, 1.0), False),                   # deep inside
    ([SQUARE], (0.0, 1.0), True),                    # on an edge
    ([SQUARE], (2.0, 2.0), True),                    # on a corner
    ([SQUARE], (1e-12, 1.0), True),                  # within EPS of the boundary
    ([SQUARE], (1e-6, 1.0), False),                  # clearly inside
    ([SQUARE], (-0.5, 1.0), True),                   # outside
    ([U_SHAPE], (3.0, 3.0), True),                   # in the mouth of a concave shape
    ([U_SHAPE], (3.0, 0.5), False),                  # in its base
    ([RING], (5.0, 5.0), True),                      # in the hole
    ([RING], (1.5, 5.0), False),                     # in the ring's material
])
def test_point_inside_table(polys, point, free):
    assert World(polys).is_free(point) is free


@pytest.mark.parametrize('polys, a, b, entry, dist', [
    ([SQUARE], (-1, 1), (3, 1), (0.0, 1.0), 1.0),        # straight through
    ([SQUARE], (-1, -1), (0, 0), None, None),            # ends on a corner
    ([SQUARE], (-1, 1), (1, 3), None, None),             # grazes the corner (0, 2)
    ([SQUARE], (-1, 0), (3, 0), None, None),             # slides along an edge
    ([SQUARE], (0, 1), (1, 1), (0.0, 1.0), 0.0),         # from the boundary inwards
    ([SQUARE], (0, 1), (-1, 1), None, None),             # from the boundary outwards
    ([U_SHAPE], (1, 5), (5, 5), None, None),             # above the U
    ([U_SHAPE], (3, 3), (3, -1), (3.0, 1.0), 2.0),       # from the mouth into the base
    ([U_SHAPE], (-1, 3), (7, 3), (0.0, 3.0), 1.0),       # through both arms: first entry
    ([box(0, 0, 1, 1), box(1, 0, 2, 1)], (0, 0.5), (2, 0.5), (0.0, 0.5), 0.0),  # touching
    ([box(0, 0, 1, 1), box(1, 0, 2, 1)], (1, -1), (1, 2), (1.0, 0.0), 1.0),  # shared edge
    ([box(0, 0, 2, 2), box(1, 1, 3, 3)], (2.5, 0), (2.5, 4), (2.5, 1.0), 1.0),  # overlap
    ([RING], (5, 5), (5, 20), (5.0, 7.0), 2.0),          # out of the hole
    # a subnormal coordinate (GEOS would report a crossing segment that is not there)
    ([box(2, 2.225e-313, 3, 1)], (2.3037023857973615, -0.2824048574298226),
     (1.9485109505354965, 0.06950286387878454), (2.01866235808096, 0.0), 0.4012484528325627),
    # an edge of a merged piece: along the union's outline, through box 0, along it again;
    # GEOS finds only the two endpoints on the boundary
    ([box(0, 0, 1, 1), box(0, 1, 1, 2),
      Polygon([(2.543, -0.686), (-0.057, 0.209), (-0.668, -1.564), (1.932, -2.459)])],
     (2.543, -0.686), (-0.057, 0.209), (0.5501508379888268, 0.0), 2.1076156629),
])
def test_first_entry_table(polys, a, b, entry, dist):
    got = World(polys).first_entry(a, b)
    if entry is None:
        assert got is None
    else:
        assert got is not None
        assert got.point == pytest.approx(entry, abs=1e-9)
        assert got.distance == pytest.approx(dist, abs=1e-9)


@pytest.mark.parametrize('polys, count, holes', [
    ([SQUARE], 1, 0),
    ([box(0, 0, 1, 1), box(1, 0, 2, 1)], 1, 0),            # touching along an edge: merge
    ([box(0, 0, 2, 2), box(1, 1, 3, 3)], 1, 0),            # overlapping: merge
    ([box(0, 0, 1, 1), box(3, 0, 4, 1)], 2, 0),            # apart
    ([box(0, 0, 6, 10).difference(box(2, 2, 8, 8)),        # two C pieces make a ring
      box(4, 0, 10, 10).difference(box(2, 2, 8, 8))], 1, 1),
])
def test_union_table(polys, count, holes):
    w = World(polys)
    assert len(w.obstacles) == count
    assert sum(len(p.interiors) for p in w.obstacles) == holes
    assert sum(p.area for p in w.obstacles) == pytest.approx(
        shapely.union_all(polys).area)


def test_inflation_by_robot_radius_keeps_clearance():
    w = World([SQUARE], robot_radius=0.5)
    assert not w.is_free((-0.4, 1.0))
    assert w.is_free((-0.6, 1.0))
    assert w.obstacles[0].area == pytest.approx(4 + 4 * 2 * 0.5 + math.pi * 0.25, rel=1e-2)


@pytest.mark.parametrize('radius', [0.05, 0.5, 2.0])
def test_inflation_holds_every_point_closer_than_the_radius(radius):
    """A robot of that radius centred anywhere outside the inflated obstacles clears them."""
    w = World([SQUARE, U_SHAPE], robot_radius=radius)
    corners = [(0, 0), (2, 0), (2, 2), (0, 2), (6, 4), (4, 4)]
    for cx, cy in corners:
        for k in range(720):
            a = 2 * math.pi * k / 720
            p = (cx + 0.999999 * radius * math.cos(a), cy + 0.999999 * radius * math.sin(a))
            assert not w.is_free(p) or w.near_obstacles(p, 1e-6), (p, radius)
    # and it is not much more: 1 % of the radius beyond the true clearance is free
    assert w.is_free((-1.01 * radius - 1e-3, 1.0))


def test_walk_follows_ring_order_across_vertices():
    w = World([SQUARE])
    pos = w.locate(0, (0.0, 1.0))
    end, line = w.walk(pos, 2.0)        # counter-clockwise: down to (0, 0), then along y = 0
    assert line[0] == pytest.approx((0.0, 1.0))
    assert line[1] == pytest.approx((0.0, 0.0))
    assert line[-1] == pytest.approx((1.0, 0.0))
    _, back = w.walk(pos, -2.0)
    assert back[1] == pytest.approx((0.0, 2.0))
    assert back[-1] == pytest.approx((1.0, 2.0))
    assert w.point_at(end) == pytest.approx((1.0, 0.0))


def test_walk_on_a_hole_and_past_the_whole_ring():
    w = World([RING])
    pos = w.locate(0, (3.0, 5.0))
    assert pos.ring == 1
    _, line = w.walk(pos, 16.0)          # the hole's perimeter: back to the start
    assert line[-1] == pytest.approx((3.0, 5.0))
    assert all(not w.obstacle_at(p) for p in line)


def test_circle_boundary_points_on_edges_not_only_vertices():
    w = World([box(1, -5, 2, 5)])
    pts = sorted(p for p, _ in w.circle_boundary_points(0, (0.5, 0.0), 1.0))
    assert pts == [pytest.approx((1.0, -math.sqrt(0.75))), pytest.approx((1.0, math.sqrt(0.75)))]


@pytest.mark.parametrize('p, q, same', [
    ((5, 5), (20, 20), False),    # hole vs outside
    ((5, 5), (6, 4), True),       # both in the hole
    ((20, 20), (-5, 0), True),    # both outside
    ((3, 5), (5, 5), True),       # on the hole's ring vs in the hole
])
def test_regions(p, q, same):
    assert World([RING]).same_region(p, q) is same


def test_nan_point_is_an_error_not_free_space():
    with pytest.raises(ValueError):
        World([SQUARE]).is_free((math.nan, 1.0))


@pytest.mark.parametrize('bad', [
    Polygon([(0, 0), (2, 2), (2, 0), (0, 2)]),             # bow-tie: invalid
    Polygon([(0, 0), (math.nan, 1), (1, 0)]),
])
def test_world_refuses_invalid_polygons(bad):
    with pytest.raises(ValueError):
        World([bad])


def test_spatial_index_agrees_with_brute_force_in_a_large_world():
    """Above the scan limit queries go through kept STRtree neighbourhoods; same answers."""
    rng = np.random.default_rng(5)
    polys = [box(x, y, x + w, y + h) for x, y, w, h in
             zip(rng.uniform(0, 60, 300), rng.uniform(0, 60, 300),
                 rng.uniform(0.3, 2, 300), rng.uniform(0.3, 2, 300))]
    w = World(polys)
    assert len(w.obstacles) > World._SCAN_LIMIT
    union = shapely.union_all(polys)
    shrunk = union.buffer(-1e-6)
    p = np.array([30.0, 30.0])
    while not w.is_free(tuple(p)):
        p += 0.37
    for _ in range(400):              # a walk, so kept neighbourhoods are reused and replaced
        q = p + rng.uniform(-1.5, 1.5, 2)
        a, b = tuple(p), tuple(q)
        assert w.is_free(b) == (not shrunk.contains(shapely.Point(b)))
        entry = w.first_entry(a, b)
        crosses = shrunk.intersects(LineString([a, b]))
        assert (entry is not None) == crosses
        if entry is not None:
            assert union.boundary.distance(shapely.Point(entry.point)) < 1e-7
        if w.is_free(b):
            p = q
