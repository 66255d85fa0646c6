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
The ``visibility`` method tick after tick: the same exact path as before, cheaper.

Each tick searches within the ellipse that the last tick's path (with its new ends) bounds; the
answer must be what the former lazy graph (``visibility_lazy``) finds from scratch and what an
independent brute-force visibility graph over every vertex finds, within 1e-9 relative, with
the same verdicts, while both the chaser and the target move.
"""

import math
import random

from chase_planner.core.avoidance import visibility_lazy
from chase_planner.core.avoidance.base import UNREACHABLE
from chase_planner.core.avoidance.visibility import (
    prepare, shortest_route, Visibility, VisibilityGraph)
from chase_planner.core.geometry import polyline_length
from chase_planner.core.params import PlannerConfig
from chase_planner.core.world import World
from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from shapely.affinity import rotate, translate
from shapely.geometry import box, Polygon
from test_visibility import brute_force_length

coord = st.floats(-8, 8, allow_nan=False, allow_infinity=False)


def _shape(draw):
    w, h = draw(st.floats(0.5, 4)), draw(st.floats(0.5, 4))
    kind = draw(st.sampled_from(['box', 'L', 'star', 'ring', 'nested']))
    if kind == 'box':
        return [box(0, 0, w, h)]
    if kind == 'L':
        return [Polygon([(0, 0), (w, 0), (w, h / 3), (w / 3, h / 3), (w / 3, h), (0, h)])]
    if kind == 'star':
        n = draw(st.integers(5, 7))
        pts = []
        for k in range(n):
            a = 2 * math.pi * k / n
            pts.append((w * math.cos(a), w * math.sin(a)))
            pts.append((0.3 * w * math.cos(a + math.pi / n), 0.3 * w * math.sin(a + math.pi / n)))
        return [Polygon(pts)]
    # a room with a door (ring = closed room: targets inside are unreachable), maybe an island
    s = w + 1.5
    outer = [(-s, -s), (s, -s), (s, s), (-s, s)]
    inner = [(-s + 0.4, -s + 0.4), (s - 0.4, -s + 0.4), (s - 0.4, s - 0.4), (-s + 0.4, s - 0.4)]
    room = Polygon(outer, [inner])
    if draw(st.booleans()):
        room = room.difference(box(-0.4, s - 0.5, 0.4, s + 0.1))
    parts = [room] if isinstance(room, Polygon) else list(room.geoms)
    if kind == 'nested':
        parts.append(box(-0.5, -0.5, 0.5, 0.5))
    return parts


@st.composite
def chase(draw):
    """Draw a small world (boxes, L, stars, rooms, islands in rooms), two points, moves."""
    polys = []
    for _ in range(draw(st.integers(1, 4))):
        angle, dx, dy = draw(st.floats(0, 180)), draw(coord), draw(coord)
        for p in _shape(draw):
            polys.append(translate(rotate(p, angle, origin=(0, 0)), dx, dy))
    world = World(polys)
    on_vertex = draw(st.booleans()) and len(world.obstacles) > 0
    a = draw(st.tuples(coord, coord).filter(world.is_free))
    if on_vertex:                      # the target on a corner of the obstacles' union
        ring = world.ring_coords(0, 0)
        b = tuple(map(float, ring[draw(st.integers(0, len(ring) - 2))]))
    else:
        b = draw(st.tuples(coord, coord).filter(world.is_free))
    moves = draw(st.lists(st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3)),
                          min_size=3, max_size=8))
    return world, a, b, moves


def _lazy_length(world, a, b):
    path = visibility_lazy.shortest_path(world, a, b, verify=-1)
    return math.inf if path is None else polyline_length(path)


@pytest.mark.parametrize('prebuilt', [False, True], ids=['on_demand', 'prebuilt'])
@settings(max_examples=30, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(case=chase())
def test_every_tick_is_as_short_as_the_former_lazy_graph_and_brute_force(prebuilt, case):
    world, a, b, moves = case
    if prebuilt:                        # the World builder's job: every static edge ahead
        graph = VisibilityGraph.of(world)
        assert graph.build()
        lazy = VisibilityGraph(world)
        for u in range(graph.n):        # the same edges as made one vertex at a time
            assert set(graph.neighbours(u)[0].tolist()) == set(lazy.neighbours(u)[0].tolist())
    cfg = PlannerConfig(method='visibility', chaser_step=0.5, capture_radius=0.0)
    avoider = Visibility(world, cfg)
    oracle = brute_force_length(world, a, b)
    for k, (dx, dy) in enumerate([(0.0, 0.0)] + moves):
        nb = (b[0] + dx, b[1] + dy)
        if world.is_free(nb):
            b = nb                      # the target moves by at most a = 0.3 per axis
        expected = _lazy_length(world, a, b)
        step = avoider.step(a, b)
        if expected == math.inf:
            assert step.status is UNREACHABLE and step.moved == (a,)
            avoider.reset()
            continue
        assert step.status is not UNREACHABLE
        assert world.polyline_free(step.moved)
        got = polyline_length(step.moved + step.plan[1:])
        assert got == pytest.approx(expected, rel=1e-9, abs=1e-9)
        if k == 0:
            assert got == pytest.approx(oracle, rel=1e-9, abs=1e-9)
        a = step.moved[-1]
        if step.plan == ():
            return                       # captured: the path ended inside this tick


def test_the_last_path_bounds_the_next_search_and_the_answer_is_the_same():
    # a row of boxes between chaser and target: the path bends; next tick both moved a little
    world = World([box(x, -1, x + 1, 1) for x in range(0, 20, 2)])
    graph = VisibilityGraph.of(world)
    a, b = (-2.0, 0.1), (21.0, -0.2)
    first = shortest_route(world, a, b)
    assert first is not None and len(first[1]) >= 1
    a2, b2 = (-1.6, 0.4), (21.2, -0.1)
    checks = graph.edge_checks
    unbounded = shortest_route(world, a2, b2)
    cost_unbounded = graph.edge_checks - checks
    checks = graph.edge_checks
    bounded = shortest_route(world, a2, b2, hint=first[1])
    cost_bounded = graph.edge_checks - checks
    assert bounded == unbounded
    assert polyline_length(bounded[0]) == pytest.approx(_lazy_length(world, a2, b2), rel=1e-12)
    # the bound keeps the search to the few vertices near the old path
    assert cost_bounded < cost_unbounded


@pytest.mark.parametrize('factor', [0.0, 0.5, 0.97, 1.0, 1.03, 10.0])
def test_any_bound_gives_the_same_path(factor):
    # a bound below the true length (a wrong guess) costs a second search, never the answer
    world = World([box(x, y, x + 1, y + 1) for x in range(0, 12, 3) for y in range(0, 12, 3)])
    a, b = (-1.0, -0.7), (12.4, 11.9)
    exact = shortest_route(world, a, b)
    length = polyline_length(exact[0])
    assert shortest_route(world, a, b, bound=factor * length) == exact


def test_a_stale_hint_never_changes_the_answer_nor_the_verdict():
    ring = Polygon([(0, 0), (10, 0), (10, 10), (0, 10)], [[(2, 2), (8, 2), (8, 8), (2, 8)]])
    world = World([ring, box(12, 3, 13, 7)])
    graph = VisibilityGraph.of(world)
    near = shortest_route(world, (11, 5), (14, 5))
    assert near is not None and near[1]
    # the hint of a path elsewhere: the answer is the unbounded one
    assert shortest_route(world, (14.5, 0), (11.5, 9), hint=near[1]) == shortest_route(
        world, (14.5, 0), (11.5, 9))
    # unreachable (inside the closed ring) stays None with any hint
    assert shortest_route(world, (5, 5), (14, 5), hint=near[1]) is None
    assert shortest_route(world, (5, 5), (14, 5), hint=tuple(range(graph.n))) is None


def _distances(graph):
    """Return the vertices (sorted by coordinates) and all their graph distances."""
    u, v, c = graph.edges
    m = csr_matrix((np.r_[c, c], (np.r_[u, v], np.r_[v, u])), shape=(graph.n, graph.n))
    order = sorted(range(graph.n), key=lambda i: tuple(graph.xy[i]))
    return graph.xy[order], dijkstra(m)[np.ix_(order, order)]


def _random_polygon(rng):
    x, y = rng.uniform(0, 30), rng.uniform(0, 30)
    w, h = rng.uniform(0.5, 3), rng.uniform(0.5, 3)
    kind = rng.choice(['box', 'box', 'L', 'room'])
    if kind == 'box':
        return rotate(box(x, y, x + w, y + h), rng.uniform(0, 90))
    if kind == 'L':
        return Polygon([(x, y), (x + w, y), (x + w, y + h / 3), (x + w / 3, y + h / 3),
                        (x + w / 3, y + h), (x, y + h)])
    s = max(w, h) + 0.8                 # a room with a door: a ring and its inner corners
    room = Polygon([(x - s, y - s), (x + s, y - s), (x + s, y + s), (x - s, y + s)],
                   [[(x - s + 0.4, y - s + 0.4), (x + s - 0.4, y - s + 0.4),
                     (x + s - 0.4, y + s - 0.4), (x - s + 0.4, y + s - 0.4)]])
    return room.difference(box(x - 0.4, y + s - 0.5, x + 0.4, y + s + 0.1))


@pytest.mark.parametrize('seed', range(3))
def test_a_graph_updated_polygon_by_polygon_equals_a_fresh_build(seed):
    # random additions (overlapping ones merge into one obstacle) and removals, as the World
    # builder applies them: the updated graph has the fresh build's vertices and distances
    rng = random.Random(seed)
    polys = [p for p in (_random_polygon(rng) for _ in range(6)) if isinstance(p, Polygon)]
    world = World(polys, robot_radius=0.1)
    graph = prepare(world)
    assert graph.complete and graph is VisibilityGraph.of(world)
    for _ in range(7):
        if polys and rng.random() < 0.45:
            polys.pop(rng.randrange(len(polys)))
        else:
            p = _random_polygon(rng)
            polys.extend(p.geoms if hasattr(p, 'geoms') else [p])
        last, world = world, World(polys, robot_radius=0.1)
        graph = prepare(world, previous=last)      # made from the last World's graph
        fresh = VisibilityGraph(world)
        assert fresh.build() and graph.complete
        xy, d = _distances(graph)
        fxy, fd = _distances(fresh)
        assert np.array_equal(xy, fxy)
        assert np.array_equal(np.isinf(d), np.isinf(fd))
        assert np.allclose(d[np.isfinite(d)], fd[np.isfinite(fd)], rtol=1e-12, atol=1e-12)
        # and the method's paths on it are the lazy reference's
        a, b = (-3.0, -3.0), (33.5, 32.0)
        if world.is_free(a) and world.is_free(b):
            got = shortest_route(world, a, b, verify=-1)
            want = _lazy_length(world, a, b)
            assert (got is None) == (want == math.inf)
            if got is not None:
                assert polyline_length(got[0]) == pytest.approx(want, rel=1e-9, abs=1e-9)


def test_a_world_over_the_limit_stays_on_demand_and_is_not_counted_again(monkeypatch):
    boxes = [box(3 * i, 3 * j, 3 * i + 1, 3 * j + 1) for i in range(4) for j in range(4)]
    world = World(boxes)
    graph = prepare(world, max_pairs=50)
    assert not graph.complete and graph.over_limit
    bigger = World(boxes + [box(20, 20, 21, 21)])
    counted = []
    real = VisibilityGraph.candidate_pairs
    monkeypatch.setattr(VisibilityGraph, 'candidate_pairs',
                        lambda self, *a, **k: counted.append(1) or real(self, *a, **k))
    assert not prepare(bigger, previous=world, max_pairs=50).complete
    assert counted == []                    # no fewer vertices: still over, not counted
    smaller = World(boxes[:2])
    assert prepare(smaller, previous=bigger, max_pairs=50).complete
    # on demand, the answer is the same
    a, b = (-1.0, -1.0), (11.5, 11.2)
    assert polyline_length(shortest_route(bigger, a, b, verify=-1)[0]) == pytest.approx(
        _lazy_length(bigger, a, b), rel=1e-9)
