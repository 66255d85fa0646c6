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
The core's reliability: exact verdicts, the working range, strict points, clearance kept.

Each reproduction of the reliability report is here as a regression test, beside property
tests whose oracles are independent of the World's own predicates: free regions computed
exactly with shapely (the plane minus the obstacles, its connected parts), and the clearance
measured against the raw, uninflated polygons.
"""

from fractions import Fraction
import logging
import math

from chase_planner.bench import reliability as rel
from chase_planner.core.avoidance import METHODS
from chase_planner.core.avoidance.base import Step
from chase_planner.core.geometry import checked_point, MAX_COORDINATE, polyline_length
from chase_planner.core.obstacles import ObstacleError, ObstacleStore, polygons_from_rings
from chase_planner.core.pursuit import PlannerConfig, Pursuer, Status
from chase_planner.core.target import make_motion
from chase_planner.core.world import inflation_radius, World
from chase_planner.errors import MapError
from chase_planner.io.maps import parse_map
from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
import pytest
import shapely
from shapely.affinity import translate
from shapely.geometry import box, Polygon
from shapely.ops import unary_union
from strategies import obstacle

ALL_METHODS = sorted(m.value for m in METHODS)

# the room of the report: the chaser inside, the target inside the room's wall
ROOM = Polygon([(-5, -5), (5, -5.3), (5.2, 5), (-5, 5.1)],
               [[(-4, -4), (4.1, -4.2), (4, 4), (-4.3, 4.1)]])
IN_WALL = (-4.231338139030511, -1.0185475603259642)


def config(method, **kw):
    base = {'method': method, 'chaser_step': 0.5, 'capture_radius': 0.2}
    base.update(kw)
    return PlannerConfig(**base)


# --- an exact oracle of free regions ---------------------------------------------------------

def FreeRegions(world: World, pad: float = 50.0) -> rel.FreeRegions:  # noqa: N802
    """Return the reliability suite's exact oracle, in a box about this world."""
    b = world.bounds() or (0.0, 0.0, 1.0, 1.0)
    return rel.FreeRegions(world.obstacles,
                           frame=box(b[0] - pad, b[1] - pad, b[2] + pad, b[3] + pad))


@st.composite
def room(draw):
    """Draw a room: a box-like outline with a hole, walls 0.3 to 1.5 thick, placed anywhere."""
    w, h = draw(st.floats(3, 9)), draw(st.floats(3, 9))
    t = draw(st.floats(0.3, 1.4))
    jit = st.floats(-0.25, 0.25)
    outer = [(0 + draw(jit), 0 + draw(jit)), (w + draw(jit), 0 + draw(jit)),
             (w + draw(jit), h + draw(jit)), (0 + draw(jit), h + draw(jit))]
    inner = [(t, t), (w - t, t), (w - t, h - t), (t, h - t)]
    inner = [(x + draw(jit) / 4, y + draw(jit) / 4) for x, y in inner]
    p = Polygon(outer, [inner])
    if not p.is_valid:
        p = Polygon(outer).difference(Polygon(inner))
    return translate(p, draw(st.floats(-8, 8)), draw(st.floats(-8, 8)))


@st.composite
def walled_world(draw):
    polys = draw(st.lists(st.one_of(obstacle(), room()), min_size=1, max_size=5))
    polys = [q for p in polys for q in getattr(p, 'geoms', [p]) if q.area > 0.0]
    radius = draw(st.sampled_from([0.0, 0.0, 0.1, 0.3]))
    return polys, World(polys, radius)


# --- item 1: no false verdict with the guard on ------------------------------------------------

@pytest.mark.parametrize('method', ALL_METHODS)
def test_target_in_a_rooms_wall_is_reachable_from_the_room(method):
    r = Pursuer(World([ROOM]), config(method, capture_radius=0.3), start=(0.0, 0.0)).tick(
        IN_WALL)
    assert r.target_in_obstacle
    assert r.status is not Status.UNREACHABLE
    assert len(r.moved) > 1                        # and it moves towards the aim


@pytest.mark.parametrize('method', ALL_METHODS)
def test_target_in_the_wall_is_reachable_from_outside_too(method):
    """The wall's outline faces the outside: from there the aim is on the outline."""
    r = Pursuer(World([ROOM]), config(method), start=(-8.0, 0.0)).tick(IN_WALL)
    assert r.target_in_obstacle and r.status is not Status.UNREACHABLE
    assert ROOM.exterior.distance(shapely.Point(r.aim)) < 1e-9
    assert len(r.moved) > 1


def test_every_sampled_in_wall_target_gets_the_exact_verdict():
    """
    docs/design.md rule 4b aims at the nearest boundary point on the chaser's side.

    A target in the wall is approached from the room through the wall's inner face and from
    outside through its outline: reachable from both, and the aim lies in the chaser's region.
    """
    world = World([ROOM])
    truth = FreeRegions(world)
    hole_ring, outline = ROOM.interiors[0], ROOM.exterior
    xs, ys = np.meshgrid(np.linspace(-5.3, 5.3, 60), np.linspace(-5.4, 5.2, 60))
    checked = 0
    for t in zip(xs.ravel().tolist(), ys.ravel().tolist()):
        pt = shapely.Point(t)
        if not ROOM.contains(pt):
            continue
        for start, ring in (((0.0, 0.0), hole_ring), ((-8.0, 0.0), outline)):
            r = Pursuer(world, config('shortest_leap'), start=start).tick(t)
            assert r.target_in_obstacle
            assert r.status is not Status.UNREACHABLE, (t, start)
            assert ring.distance(shapely.Point(r.aim)) < 1e-9, (t, start)
            assert truth.of(start) == truth.of(r.aim)
            checked += 1
    assert checked > 1000


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(case=walled_world(), data=st.data())
def test_guard_agrees_with_exactly_computed_free_regions(case, data):
    polys, world = case
    truth = FreeRegions(world)
    pts = st.tuples(st.floats(-12, 18), st.floats(-12, 18))
    chaser = data.draw(pts.filter(world.is_free))
    for _ in range(6):
        t = data.draw(pts)
        r = Pursuer(world, config('visibility', capture_radius=0.0), start=chaser).tick(t)
        a, b = truth.of(chaser), truth.of(r.aim)
        if a is None or b is None:
            continue
        assert (r.status is Status.UNREACHABLE) == (a != b), (chaser, t, r.aim)


def test_iterative_recovery_target_inside_an_obstacle_in_one_free_region():
    world = World([Polygon([(2, -1), (4, 0), (2, 1)])])
    p = Pursuer(world, config('iterative_recovery', capture_radius=0.05), start=(0.0, 0.0))
    results = [p.tick((2.7, 0.0)) for _ in range(20)]
    assert all(r.status is not Status.UNREACHABLE for r in results)
    aim = results[0].aim
    assert results[-1].position == pytest.approx(aim) and results[-1].status is Status.CHASING
    assert 'no_path' not in {f for r in results for f in r.flags}


@pytest.mark.parametrize('guard', [True, False])
def test_iterative_recovery_finds_vertices_that_see_an_aim_on_their_edge(guard):
    """Without the guard too: 6d's test is the world's (EPS), so 6f does not fire wrongly."""
    world = World([Polygon([(2, -1), (4, 0), (2, 1)])])
    p = Pursuer(world, config('iterative_recovery', capture_radius=0.05,
                              reachability_guard=guard), start=(0.0, 0.0))
    assert all(p.tick((2.7, 0.0)).status is not Status.UNREACHABLE for _ in range(20))


def test_pinched_hole_is_one_region_with_the_outside():
    # the hole touches the outline at (5, 10): a chaser passes the pinch (boundary is free)
    pinched = Polygon([(0, 0), (10, 0), (10, 10), (0, 10)],
                      [[(2, 2), (8, 2), (8, 8), (5, 10), (2, 8)]])
    assert pinched.is_valid
    world = World([pinched])
    assert world.same_region((5, 5), (20, 20))
    assert world.same_region((5, 10), (5, 5))
    two = Polygon([(0, 0), (10, 0), (10, 10), (0, 10)],
                  [[(1, 1), (5, 1), (5, 5), (1, 5)], [(5, 5), (9, 5), (9, 9), (5, 9)]])
    w2 = World([two])
    assert w2.same_region((2, 2), (7, 7)) and not w2.same_region((2, 2), (20, 20))


def test_nested_rooms_regions():
    big = Polygon([(-20, -20), (20, -20), (20, 20), (-20, 20)],
                  [[(-15, -15), (15, -15), (15, 15), (-15, 15)]])
    world = World([big, ROOM])
    inner, between, outside = world.region((0, 0)), world.region((12, 12)), world.region(
        (30, 30))
    assert len({inner, between, outside}) == 3
    assert world.region((-15.0, 0.0)) == between          # on the big hole's ring
    assert world.region(ROOM.exterior.coords[0]) == between
    assert world.region(ROOM.interiors[0].coords[0]) == inner


@pytest.mark.parametrize('method', ALL_METHODS)
def test_a_method_verdict_against_the_guard_becomes_a_hold_with_no_path(method):
    world = World([box(2, -1, 3, 1)])
    p = Pursuer(world, config(method), start=(0.0, 0.0))
    p.avoider.step = lambda c, aim: Step((c,), Status.UNREACHABLE)
    r = p.tick((5.0, 0.0))
    assert r.status is Status.AVOIDING and r.moved == ((0.0, 0.0),)
    assert 'no_path' in r.flags
    # without the guard the method's verdict is the tick's (the paper's behaviour)
    q = Pursuer(world, config(method, reachability_guard=False), start=(0.0, 0.0))
    q.avoider.step = lambda c, aim: Step((c,), Status.UNREACHABLE)
    assert q.tick((5.0, 0.0)).status is Status.UNREACHABLE


# a room with a door 0.2 m wide: no grid of 0.5 m passes it, the polygons do
DOOR_ROOM = box(0, 0, 10, 10).difference(box(1, 1, 9, 9)).difference(box(4.3, -1, 4.5, 2))


@pytest.mark.parametrize('guard', [True, False])
def test_dstar_lite_without_a_grid_path_says_so_with_a_flag_and_still_gets_there(guard):
    world = World([DOOR_ROOM])
    p = Pursuer(world, config('dstar_lite', grid_resolution=0.5, reachability_guard=guard),
                start=(5.0, 5.0))
    results = []
    for _ in range(200):
        results.append(p.tick((4.4, -3.0)))
        if results[-1].status is Status.CAPTURED:
            break
    assert 'grid_no_path' in results[0].flags
    assert all(r.status is not Status.UNREACHABLE for r in results)
    assert results[-1].status is Status.CAPTURED
    assert all(polyline_length(r.moved) <= 0.5 + 1e-9 for r in results)
    assert all(world.polyline_free(r.moved) for r in results)
    assert p.avoider.fallbacks >= 1


def test_dstar_lite_unreachable_only_when_the_polygons_leave_no_path():
    ring = Polygon([(0, 0), (10, 0), (10, 10), (0, 10)], [[(2, 2), (8, 2), (8, 8), (2, 8)]])
    p = Pursuer(World([ring]), config('dstar_lite', reachability_guard=False,
                                      grid_resolution=0.5), (5, 5))
    r = p.tick((12, 5))
    assert r.status is Status.UNREACHABLE and 'grid_no_path' in r.flags


@pytest.mark.parametrize('seed', range(6))
def test_no_false_unreachable_over_random_walled_worlds(seed):
    """A small version of the report's sweep: every method, a moving target, guard on."""
    rng = np.random.default_rng(seed)
    polys = [translate(ROOM, *rng.uniform(-3, 3, 2)),
             translate(box(0, 0, 2, 0.5), *rng.uniform(-9, 9, 2))]
    world = World(polys, float(rng.choice([0.0, 0.2])))
    truth = FreeRegions(world)
    raw = World(polys)
    for method in ALL_METHODS:
        chaser = (0.0, 0.0) if world.is_free((0.0, 0.0)) else (-9.5, -9.5)
        target = tuple(rng.uniform(-9, 9, 2).tolist())
        motion = make_motion('random_walk', target, 0.25, raw, None, seed)
        p = Pursuer(world, config(method), start=chaser)
        for _ in range(60):
            r = p.tick(motion.position)
            if r.status is Status.CAPTURED:
                break
            a, b = truth.of(r.moved[0]), truth.of(r.aim)
            if a is not None and b is not None:
                assert (r.status is Status.UNREACHABLE) == (a != b), (method, r)
            if r.status is Status.UNREACHABLE:
                break
            motion.step()


# --- item 2: the working range -----------------------------------------------------------------

@pytest.mark.parametrize('method', ALL_METHODS)
@pytest.mark.parametrize('target', [(1e308, 1.7976931348623157e308), (1e6 + 1, 0.0),
                                    (0.0, -2e6), (10 ** 400, 0)])
def test_target_beyond_the_working_range_is_one_short_error(method, target):
    p = Pursuer(World(), config(method), start=(0.0, 0.0))
    with pytest.raises(ValueError, match='working range') as info:
        p.tick(target)
    assert '\n' not in str(info.value) and len(str(info.value)) <= 300
    assert p.position == (0.0, 0.0)
    r = p.tick((1.0, 0.0))                                  # and the pursuer is not broken
    assert polyline_length(r.moved) == pytest.approx(0.5) and r.status is Status.CHASING


@pytest.mark.parametrize('method', [m for m in ALL_METHODS if m != 'dstar_lite'])
def test_target_at_the_edge_of_the_range_gives_finite_steps(method):
    world = World([box(2, -1, 3, 1), box(-1e6, -1e6, -1e6 + 1, -1e6 + 1)])
    p = Pursuer(world, config(method), start=(0.0, 0.0))
    for target in [(1e6, 1e6), (-1e6, 1e6), (1e6, -1e6), (MAX_COORDINATE, 0.0)] * 3:
        r = p.tick(target)
        assert all(math.isfinite(v) for q in r.moved + r.path for v in q)
        assert polyline_length(r.moved) <= 0.5 + 1e-9
        assert world.polyline_free(r.moved)


@pytest.mark.parametrize('method', ALL_METHODS)
@settings(max_examples=8, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(case=walled_world(), off=st.tuples(st.floats(-1e6 + 60, 1e6 - 60),
                                          st.floats(-1e6 + 60, 1e6 - 60)), data=st.data())
def test_guarantees_hold_far_out_in_the_working_range(method, case, off, data):
    """Finite, <= h, never inside, with the whole world moved to up to 1e6 m."""
    polys, _ = case
    moved = [translate(p, *off) for p in polys]
    world = World(moved, 0.1)
    pts = st.tuples(st.floats(off[0] - 12, off[0] + 18), st.floats(off[1] - 12, off[1] + 18))
    chaser = data.draw(pts.filter(world.is_free))
    target = data.draw(pts)
    p = Pursuer(world, config(method), start=chaser)
    prev = chaser
    for _ in range(40):
        r = p.tick(target)
        assert r.moved[0] == prev
        assert all(math.isfinite(v) for q in r.moved + r.path for v in q)
        assert polyline_length(r.moved) <= 0.5 + 1e-9
        assert all(world.obstacle_at(q) is None for q in r.moved)
        assert world.polyline_free(r.moved)
        assert 'no_path' not in r.flags                  # no method fails a reachable aim
        prev = r.position
        if r.status in (Status.CAPTURED, Status.UNREACHABLE):
            break


@pytest.mark.parametrize('method', ALL_METHODS)
def test_chaser_on_an_edge_far_out_still_finds_its_way(method):
    """At 1e6 m a point interpolated on an edge is off its line by ~1e-10 m, not 1e-16."""
    x, y = 987654.321, -654321.987
    a, b = (x + 3.1, y + 0.7), (x + 1.3, y + 2.9)
    world = World([Polygon([(x, y), a, b])])
    for k in range(1, 40):
        c = (a[0] + k / 40 * (b[0] - a[0]), a[1] + k / 40 * (b[1] - a[1]))
        if not world.is_free(c):
            continue
        p = Pursuer(world, config(method, capture_radius=0.1), start=c)
        for _ in range(3):
            r = p.tick((x + 0.2, y - 1.0))
            assert r.status is not Status.UNREACHABLE and 'no_path' not in r.flags, (k, r)
            assert len(r.moved) > 1


def test_obstacle_vertex_beyond_the_range_is_rejected_in_one_place():
    with pytest.raises(ObstacleError, match='working range'):
        polygons_from_rings([[(0, 0), (2e6, 0), (0, 1)]], 'obstacle 7')
    with pytest.raises(ObstacleError, match='non-finite'):
        polygons_from_rings([[(0, 0), (10 ** 400, 0), (0, 1)]], 'obstacle 7')
    with pytest.raises(ValueError, match='working range'):
        World([Polygon([(0, 0), (1e300, 0), (0, 1)])])
    with pytest.raises(MapError, match='working range'):
        parse_map({'type': 'FeatureCollection', 'features': [{
            'type': 'Feature', 'properties': {}, 'geometry': {
                'type': 'Polygon', 'coordinates': [[[0, 0], [1e7, 0], [0, 1], [0, 0]]]}}]})


def test_motion_stays_in_the_working_range():
    walk = make_motion('random_walk', (1e6, 1e6), 1e5, seed=3)
    for _ in range(50):
        x, y = walk.step()
        assert abs(x) <= MAX_COORDINATE and abs(y) <= MAX_COORDINATE


# --- item 5: clearance kept exactly, measured against the raw polygons -----------------------

def clearance_ratio(polys, radius):
    """
    Return the least distance from the raw polygons to the inflated outline, over the radius.

    Two measures: the exact distance between the raw polygons and each inflated ring, and the
    distance of points sampled densely along each ring (an STRtree of the raw edges finds each
    point's nearest edge); no sample may lie in a raw polygon.
    """
    world = World(polys, radius)
    raw = unary_union(polys)
    shapely.prepare(raw)
    xy = [np.asarray(r.coords) for p in getattr(raw, 'geoms', [raw])
          for r in (p.exterior, *p.interiors)]
    edges = shapely.STRtree(np.concatenate([shapely.linestrings(np.stack([c[:-1], c[1:]], 1))
                                            for c in xy]))
    worst = math.inf
    for o in world.obstacles:
        for ring in (o.exterior, *o.interiors):
            step = max(radius / 40.0, ring.length / 50000.0)
            dense = shapely.points(shapely.get_coordinates(shapely.segmentize(ring, step)))
            assert not shapely.intersects(raw, dense).any()
            _, sampled = edges.query_nearest(dense, return_distance=True, all_matches=False)
            exact = float(shapely.distance(raw, ring))
            worst = min(worst, float(sampled.min()) / radius, exact / radius)
    return worst


def test_clearance_of_the_reports_triangle():
    p = Polygon([(0, 0), (3, 0), (0.2, 1)])
    w = World([p], 1.0)
    dense = shapely.get_coordinates(shapely.segmentize(w.obstacles[0].boundary, 0.001))
    assert min(shapely.distance(p, shapely.points(dense))) >= 1.0 * (1 - 1e-9)
    assert clearance_ratio([p], 1.0) >= 1 - 1e-9


def test_clearance_at_the_worst_join_angles():
    """Turning angles near 1.5 segment angles are where GEOS's chords span the most."""
    q = math.pi / 20
    for a in np.concatenate([np.linspace(0.001, math.pi - 0.01, 400),
                             1.5 * q + np.linspace(-1e-3, 1e-3, 21)]):
        wedge = Polygon([(-10, 0), (0, 0), (10 * math.cos(a), 10 * math.sin(a)), (-10, 10)])
        if wedge.is_valid:
            assert clearance_ratio([wedge], 1.0) >= 1 - 1e-9, a


@st.composite
def inflatable(draw):
    kind = draw(st.sampled_from(['obstacle', 'room', 'triangle', 'circle']))
    if kind == 'obstacle':
        return draw(obstacle())
    if kind == 'room':
        return draw(room())
    if kind == 'triangle':
        pts = draw(st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=3,
                            max_size=3))
        p = Polygon(pts)
        return p if p.is_valid and p.area > 0.05 else box(0, 0, 1, 1)
    n = draw(st.integers(40, 8000))        # near-collinear vertices: turns below 1e-3 rad
    a = np.linspace(0, 2 * math.pi, n, endpoint=False)
    return Polygon(np.c_[np.cos(a), np.sin(a)] * draw(st.floats(0.5, 5)))


# 20 examples (0.6 s each, the slowest property of the suite at 50): `chase reliability` checks
# the same clearance over 449,400 ticks of its sweep (docs/reliability.md)
@settings(max_examples=20, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(polys=st.lists(inflatable(), min_size=1, max_size=4), radius=st.floats(0.01, 3.0))
def test_inflated_outline_keeps_the_robot_radius_from_the_raw_polygons(polys, radius):
    assert clearance_ratio(polys, radius) >= 1 - 1e-9


def test_inflation_is_not_much_more_than_the_radius():
    assert 1.0 < inflation_radius(1.0) < 1.0071
    w = World([box(0, 0, 2, 2)], 1.0)
    assert w.is_free((-1.0071, 1.0)) and not w.is_free((-1.0069, 1.0))


# --- item 7: a point is two real numbers --------------------------------------------------------

BAD_POINTS = ['12', b'12', (True, False), [True, 1.0], range(2), (v for v in (1.0, 2.0)),
              [1, 2, 3], (1.0,), np.array([1.0, 2.0, 3.0]), np.array([True, False]),
              np.array([[1.0, 2.0]]), {1: 2, 3: 4}, (None, 1.0), ('1', '2'), 'x' * 100000,
              list(range(10 ** 5)), [math.nan, 0.0], (0.0, math.inf), 1.5, None.__class__]


@pytest.mark.parametrize('bad', BAD_POINTS, ids=lambda v: type(v).__name__)
def test_bad_points_are_one_short_error(bad):
    p = Pursuer(World(), config('shortest_leap'), start=(0.0, 0.0))
    for call in (p.tick, p.set_position, lambda v: Pursuer(World(), config('bug0'), v),
                 lambda v: make_motion('static', v)):
        with pytest.raises(ValueError) as info:
            call(bad)
        text = str(info.value)
        assert '\n' not in text and len(text) <= 300, text
    assert p.position == (0.0, 0.0) and p.ticks == 0       # a refused target is no tick


@pytest.mark.parametrize('good, expected', [
    ((1, 2), (1.0, 2.0)), ([1.5, -2.5], (1.5, -2.5)), (np.array([1.0, 2.0]), (1.0, 2.0)),
    ((np.float32(0.5), np.int64(2)), (0.5, 2.0)), ((Fraction(1, 2), 3), (0.5, 3.0)),
    ((1e6, -1e6), (1e6, -1e6)),
])
def test_good_points_are_taken(good, expected):
    assert checked_point(good) == expected
    r = Pursuer(World(), config('shortest_leap'), start=(0.0, 0.0)).tick(good)
    assert r.target == expected and type(r.target[0]) is float


def test_a_refused_target_is_not_counted_as_a_tick():
    """Pursuer.ticks counts the ticks run: no target (None) is one, a refused target none."""
    p = Pursuer(World(), config('shortest_leap'), start=(0.0, 0.0))
    p.tick(None)
    for bad in ((math.nan, 0.0), (0.0, math.inf), (2e6, 0.0), '12'):
        with pytest.raises(ValueError):
            p.tick(bad)
    assert p.ticks == 1
    p.tick((3.0, 0.0))
    assert p.ticks == 2 and p.position != (0.0, 0.0)


def test_target_string_is_not_planned_towards():
    p = Pursuer(World(), config('shortest_leap'), start=(0.0, 0.0))
    with pytest.raises(ValueError, match='two real numbers'):
        p.tick('12')
    with pytest.raises(ValueError, match='two real numbers'):
        p.tick(b'12')


@pytest.mark.parametrize('bounds', [[True, False, True, True], [0, 0, '1', 1], [0, 0, 1],
                                    [0, 0, 2e6, 1], (math.nan, 0, 1, 1), 'abcd'])
def test_motion_bounds_must_be_four_numbers(bounds):
    with pytest.raises(ValueError, match='bounds') as info:
        make_motion('random_walk', (0.5, 0.5), 0.1, bounds=bounds)
    assert '\n' not in str(info.value) and len(str(info.value)) <= 300


def test_scenario_bounds_of_booleans_are_refused():
    doc = {'type': 'FeatureCollection', 'features': [],
           'scenario': {'bounds': [False, False, True, True]}}
    with pytest.raises(MapError, match='bounds'):
        parse_map(doc)


def test_tiny_coordinates_never_drop_a_polygon_silently(caplog):
    # every vertex collapses onto the origin once coordinates below 1e-100 m are zero
    tiny = [(0.0, 0.0), (1e-101, 0.0), (0.0, 1e-101)]
    with pytest.raises(ObstacleError, match='fewer than three'):
        polygons_from_rings([tiny], 'obstacle 1')
    with pytest.raises(ValueError, match='below 1e-100'):
        World([Polygon(tiny)])
    # a notch that reaches the left edge once zeroed: repaired, with a warning
    notch = [(0, 0), (2, 0), (1e-101, 1), (2, 2), (0, 2)]
    assert Polygon(notch).is_valid
    parts, repaired = polygons_from_rings([notch], 'obstacle 2')
    assert repaired            # the caller warns, once: the store's note, the map loader's log
    assert 'obstacle 2' in ObstacleStore().apply(2, notch)
    with caplog.at_level(logging.WARNING):
        parse_map({'type': 'FeatureCollection', 'features': [{'type': 'Feature', 'properties': {
            'id': 'notch'}, 'geometry': {'type': 'Polygon', 'coordinates': [notch]}}]})
    assert "id 'notch'" in caplog.text and 'make_valid' in caplog.text
    assert sum(p.area for p in parts) == pytest.approx(Polygon(notch).area)
    assert len(World(parts)) >= 1
    with pytest.raises(ValueError, match='below 1e-100'):
        World([Polygon(notch)])
    # small but not tiny coordinates are kept as they are
    small = Polygon([(0, 0), (1e-90, 0), (0, 1e-90)])
    assert len(World([small])) == 1


# --- the planner node drops and counts what is outside the working range ----------------------

@pytest.mark.parametrize('x, y', [(1e308, 0.0), (2e6, 0.0), (0.0, -1.0000001e6)])
def test_pose_outside_the_working_range_is_dropped_as_range(x, y):
    from chase_planner.ros import conversions as conv
    from ros_helpers import pose_msg
    with pytest.raises(conv.BadInput) as info:
        conv.point_from_pose(pose_msg(x, y), 'map', 'target pose')
    assert info.value.kind == 'range' and 'working range' in str(info.value)
    assert conv.point_from_pose(pose_msg(1e6, -1e6), 'map') == (1e6, -1e6)


def test_planner_node_rejects_and_counts_out_of_range_targets_and_obstacles(context, executor):
    from chase_planner.ros import qos
    from chase_planner.ros.planner_node import PlannerNode
    from geometry_msgs.msg import PolygonInstanceStamped, PoseStamped
    from rclpy.node import Node
    from ros_helpers import Collector, obstacle_msg, overrides, pose_msg, spin_until
    probe = Node('probe', context=context)
    executor.add_node(probe)
    cmd = Collector(probe, PoseStamped, 'chaser/cmd_pose', qos.CMD_QOS)
    target_pub = probe.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
    obstacle_pub = probe.create_publisher(PolygonInstanceStamped, 'obstacles',
                                          qos.obstacles_qos())
    planner = PlannerNode(context=context, parameter_overrides=overrides(
        tick_rate=100.0, method='bug0', target_timeout=60.0))
    executor.add_node(planner)

    def publish_until(pub, msg, predicate):
        def check():
            if predicate():
                return True
            pub.publish(msg)
            return False
        return spin_until(executor, check, 10.0)

    assert publish_until(target_pub, pose_msg(1e308, 1.7976931348623157e308),
                         lambda: planner.counts['rejected_target_range'] >= 3)
    assert publish_until(obstacle_pub, obstacle_msg(4, [(0, 5), (2e6, 5), (0, 6)]),
                         lambda: planner.counts['rejected_obstacles'] >= 1)
    assert planner.obstacle_ids == [] and planner.counts['rejected_target_nonfinite'] == 0
    assert publish_until(target_pub, pose_msg(3.0, 0.0),
                         lambda: planner.pursuer.position[0] > 0.5)
    assert len(cmd) > 0
    assert all(math.isfinite(m.pose.position.x) and math.isfinite(m.pose.position.y)
               for m in cmd)
    assert planner.counts['tick_errors'] == 0
