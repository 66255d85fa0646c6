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

"""The visibility method: exact shortest paths, capture in every reachable scenario."""

import heapq
import itertools
import math

from chase_planner.core.avoidance.visibility import shortest_path, VisibilityGraph
from chase_planner.core.geometry import dist, polyline_length
from chase_planner.core.pursuit import PlannerConfig, Pursuer, Status
from chase_planner.core.sim import run_sim
from chase_planner.core.target import make_motion
from chase_planner.core.world import World
from hypothesis import given, HealthCheck, settings, strategies as st
import pytest
import shapely
from shapely.affinity import rotate, translate
from shapely.geometry import box, LineString, Polygon

L_HOLE = Polygon([(-5, -5), (15, -5), (15, 15), (-5, 15)],
                 [[(0, 0), (10, 0), (10, 2), (2, 2), (2, 10), (0, 10)]])
U_SHAPE = Polygon([(0, 0), (4, 0), (4, 4), (3, 4), (3, 1), (1, 1), (1, 4), (0, 4)])

KNOWN = {
    # a box between start and goal: around two corners
    'box': ([box(-1, -1, 1, 1)], (-3, 0), (3, 0), 2 + 2 * math.sqrt(5)),
    # two boxes: over the first one's corner straight to the second one's, along its top
    'two_boxes': ([box(-1, -1, 1, 1), box(2, -2, 3, 1.5)], (-3, 0), (5, 0),
                  math.sqrt(5) + math.sqrt(9.25) + 1 + 2.5),
    # out of a concave U: up and over an arm, down its outside
    'concave_u': ([U_SHAPE], (2, 2), (2, -1), 5 + 2 * math.sqrt(5)),
    # inside an L-shaped hole: bend at the hole's inner corner (a convex corner of the ring)
    'l_hole': ([L_HOLE], (9, 1), (1, 9), 2 * math.sqrt(50)),
    # overlapping pieces merge into one obstacle whose outline is the detour
    # a piece's edge runs on along the union's boundary and then through its interior (where
    # the box overlaps it): the straight cut along that old edge is not a path
    'merged_edge': ([box(0, 0, 1, 1), box(0, 1, 1, 2),
                     Polygon([(2.543, -0.686), (-0.057, 0.209), (-0.668, -1.564),
                              (1.932, -2.459)])], (2, 0), (-1, 0), 1 + 2 * math.sqrt(5)),
    'overlap': ([box(-1, -1, 1, 1), box(0.5, -3, 1.5, 0)], (-3, 0), (3, -2.5),
                None),
}


def brute_force_length(world, a, b):
    """
    Dijkstra over every pair of vertices (and a, b) joined by a free segment.

    Free means: it meets no obstacle shrunk by 1e-6 (independent of the World's predicates and
    of the method's own bulk test).
    """
    shrunk = [o.buffer(-1e-6) for o in world.obstacles]
    for o in shrunk:
        shapely.prepare(o)

    def free(p, q):
        seg = LineString([p, q]) if p != q else shapely.Point(p)
        return not any(o.intersects(seg) for o in shrunk)

    pts = [a, b]
    for i in range(len(world.obstacles)):
        for r in range(world.ring_count(i)):
            pts.extend(tuple(map(float, p)) for p in world.ring_coords(i, r)[:-1])
    best = {0: 0.0}
    heap = [(0.0, 0)]
    done = set()
    while heap:
        d, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        if u == 1:
            return d
        for v in range(len(pts)):
            if v in done or not free(pts[u], pts[v]):
                continue
            nd = d + dist(pts[u], pts[v])
            if nd < best.get(v, math.inf):
                best[v] = nd
                heapq.heappush(heap, (nd, v))
    return math.inf


def chase_static(world, start, goal, h=0.5, max_ticks=500):
    cfg = PlannerConfig(method='visibility', chaser_step=h, capture_radius=0.0)
    p = Pursuer(world, cfg, start)
    travelled = 0.0
    for _ in range(max_ticks):
        r = p.tick(goal)
        travelled += polyline_length(r.moved)
        assert polyline_length(r.moved) <= h + 1e-9
        if r.status in (Status.CAPTURED, Status.UNREACHABLE):
            return r.status, travelled
    return None, travelled


@pytest.mark.parametrize('name', sorted(KNOWN))
def test_static_target_path_is_the_true_shortest_path(name):
    polys, start, goal, expected = KNOWN[name]
    world = World(polys)
    if expected is None:
        expected = brute_force_length(world, start, goal)
    assert expected < math.inf
    status, travelled = chase_static(world, start, goal)
    assert status is Status.CAPTURED
    assert travelled == pytest.approx(expected, abs=1e-6)
    assert polyline_length(shortest_path(world, start, goal)) == pytest.approx(expected, abs=1e-9)


def test_direct_line_when_nothing_is_in_the_way():
    world = World([box(-1, -1, 1, 1)])
    assert shortest_path(world, (-3, 2), (3, 2)) == ((-3, 2), (3, 2))
    # sliding along an edge is not entering
    assert shortest_path(world, (-3, 1), (3, 1)) == ((-3, 1), (3, 1))


def test_unreachable_inside_an_enclosure():
    ring = Polygon([(0, 0), (10, 0), (10, 10), (0, 10)], [[(2, 2), (8, 2), (8, 8), (2, 8)]])
    world = World([ring])
    assert shortest_path(world, (5, 5), (12, 5)) is None
    cfg = PlannerConfig(method='visibility', chaser_step=0.5, reachability_guard=False)
    r = Pursuer(world, cfg, (5, 5)).tick((12, 5))
    assert r.status is Status.UNREACHABLE and r.position == (5, 5)


def test_static_graph_is_built_once_per_world_and_reused():
    world = World([box(x, y, x + 1, y + 1) for x, y in itertools.product(range(0, 12, 3),
                                                                         range(0, 12, 3))])
    a, b = (-1, -1), (12.5, 12.2)
    graph = VisibilityGraph.of(world)
    first = shortest_path(world, a, b)
    expanded, checks = len(graph._adj), graph.edge_checks
    assert expanded > 0
    second = shortest_path(world, a, b)
    assert second == first
    assert VisibilityGraph.of(world) is graph
    assert len(graph._adj) == expanded
    # only the chaser's and target's lazy edges are tested again, far fewer than the first time
    assert graph.edge_checks - checks < checks


coord = st.floats(-8, 8, allow_nan=False, allow_infinity=False)


@st.composite
def world_and_points(draw):
    polys = []
    for _ in range(draw(st.integers(1, 5))):
        w, h = draw(st.floats(0.5, 4)), draw(st.floats(0.5, 4))
        kind = draw(st.sampled_from(['box', 'L', 'U']))
        if kind == 'box':
            p = box(0, 0, w, h)
        elif kind == 'L':
            p = Polygon([(0, 0), (w, 0), (w, h / 3), (w / 3, h / 3), (w / 3, h), (0, h)])
        else:
            p = Polygon([(0, 0), (w, 0), (w, h), (2 * w / 3, h), (2 * w / 3, h / 3),
                         (w / 3, h / 3), (w / 3, h), (0, h)])
        p = rotate(p, draw(st.floats(0, 180)), origin='centroid')
        polys.append(translate(p, draw(coord), draw(coord)))
    world = World(polys)
    a = draw(st.tuples(coord, coord).filter(world.is_free))
    b = draw(st.tuples(coord, coord).filter(world.is_free))
    return polys, world, a, b


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(case=world_and_points())
def test_static_target_matches_brute_force_shortest_path(case):
    _, world, a, b = case
    expected = brute_force_length(world, a, b)
    status, travelled = chase_static(world, a, b, max_ticks=2000)
    if expected == math.inf:
        assert status is Status.UNREACHABLE
    else:
        assert status is Status.CAPTURED
        assert travelled == pytest.approx(expected, abs=1e-6)


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(case=world_and_points(), seed=st.integers(0, 2**31 - 1))
def test_captures_a_moving_target_within_the_geodesic_bound(case, seed):
    polys, world, a, b = case
    d0 = brute_force_length(world, a, b)
    if d0 == math.inf:
        return
    h, step = 0.5, 0.3
    # each tick the geodesic gap shrinks by h and grows by at most the target's step
    bound = math.ceil(d0 / (h - step)) + 1
    cfg = PlannerConfig(method='visibility', chaser_step=h, capture_radius=0.2)
    motion = make_motion('random_walk', b, step, World(polys), None, seed)
    result = run_sim(world, cfg, a, motion, bound)
    assert result.outcome == 'captured'
