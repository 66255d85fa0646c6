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
Property tests over random worlds: the invariants every method keeps.

The oracle is independent of the World's own predicates: the obstacles shrunk by 1e-6 must not
meet any travelled segment, i.e. no step goes deeper than 1e-6 into an interior.
"""

import json
import math

from chase_planner.core.avoidance import METHODS
from chase_planner.core.geometry import polyline_length
from chase_planner.core.pursuit import PlannerConfig
from chase_planner.core.sim import run_sim
from chase_planner.core.target import make_motion
from chase_planner.core.world import World
from chase_planner.errors import MapError
from chase_planner.io.maps import parse_map
from hypothesis import given, HealthCheck, settings, strategies as st
import pytest
import shapely
from shapely.geometry import LineString
from strategies import scenario


def assert_invariants(world: World, trace: dict, h: float) -> None:
    """Check every tick: starts where the last ended, length <= h, no interior entry."""
    shrunk = [o.buffer(-1e-6) for o in world.obstacles]
    for o in shrunk:
        shapely.prepare(o)
    prev_end = trace['ticks'][0]['chaser']
    for t in trace['ticks'][1:]:
        moved = t['moved']
        assert moved[0] == prev_end, 'moved must start where the previous tick ended'
        assert polyline_length(moved) <= h + 1e-9
        for a, b in zip(moved, moved[1:]):
            seg = LineString([a, b]) if a != b else shapely.Point(a)
            assert not any(o.intersects(seg) for o in shrunk), f'entered at tick {t["tick"]}'
        prev_end = t['chaser']


FAST_METHODS = sorted(m for m in METHODS if m != 'dstar_lite')


@pytest.mark.parametrize('method', FAST_METHODS)
@settings(max_examples=12, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(sc=scenario(free_target=False), seed=st.integers(0, 2**31 - 1), guard=st.booleans())
def test_never_enters_an_interior_and_never_exceeds_h(method, sc, seed, guard):
    polys, radius, world, chaser, target = sc
    h = 0.5
    config = PlannerConfig(method=method, chaser_step=h, capture_radius=0.2,
                           reachability_guard=guard)
    motion = make_motion('random_walk', target, 0.3, World(polys), None, seed)
    result = run_sim(world, config, chaser, motion, 120, robot_radius=radius)
    assert_invariants(world, result.trace, h)
    steps = [(a['target'], b['target']) for a, b in zip(result.trace['ticks'],
                                                        result.trace['ticks'][1:])]
    assert all(polyline_length(s) <= 0.3 + 1e-12 for s in steps)


@pytest.mark.parametrize('method', ['shortest_leap', 'iterative_recovery'])
@settings(max_examples=10, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(sc=scenario(free_target=False), seed=st.integers(0, 2**31 - 1))
def test_identical_seeds_give_identical_traces(method, sc, seed):
    polys, radius, world, chaser, target = sc
    config = PlannerConfig(method=method, chaser_step=0.5)

    def once():
        motion = make_motion('random_walk', target, 0.3, World(polys), None, seed)
        return json.dumps(run_sim(world, config, chaser, motion, 80).trace)

    assert once() == once()


@settings(max_examples=25, deadline=None)
@given(sc=scenario(free_target=False), seed=st.integers(0, 2**31 - 1))
def test_target_steps_obey_eqs_1_2_and_avoid_obstacles(sc, seed):
    polys, _, _, _, target = sc
    raw = World(polys)
    motion = make_motion('random_walk', target, 0.4, raw, (-12, -12, 12, 12), seed)
    prev = motion.position
    for _ in range(100):
        nxt = motion.step()
        assert polyline_length((prev, nxt)) <= 0.4 + 1e-12
        if nxt != prev:
            assert raw.segment_free(prev, nxt) and raw.is_free(nxt)
            assert -12 <= nxt[0] <= 12 and -12 <= nxt[1] <= 12
        prev = nxt


bad_number = st.one_of(st.just(math.nan), st.just(math.inf), st.just(-math.inf),
                       st.floats(-5, 5, allow_nan=False))
ring = st.lists(st.tuples(bad_number, bad_number).map(list), min_size=0, max_size=7)


@settings(max_examples=200, deadline=None)
@given(rings=st.lists(ring, min_size=1, max_size=3))
def test_loader_rejects_or_repairs_never_loses_a_feature(rings):
    doc = {'type': 'FeatureCollection', 'features': [
        {'type': 'Feature', 'properties': {'id': f'f{i}'},
         'geometry': {'type': 'Polygon', 'coordinates': [r + r[:1]]}}
        for i, r in enumerate(rings)]}
    try:
        md = parse_map(doc)
    except MapError as exc:
        assert 'feature' in str(exc) and "id 'f" in str(exc)
        return
    assert len(md.features) == len(rings)
    for f in md.features:
        assert f.polygons and all(p.is_valid and p.area > 0 for p in f.polygons)
        assert all(math.isfinite(c) for p in f.polygons for xy in p.exterior.coords
                   for c in xy)
    World(md.polygons())
