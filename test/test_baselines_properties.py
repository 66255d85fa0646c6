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
The core's invariants for the baseline methods, over random concave, overlapping worlds.

Every tick: ``moved`` starts where the last tick ended, is at most h long, no segment of it
enters an interior (the World's own ``first_entry``) and no vertex lies inside one
(``obstacle_at``); equal seeds give equal traces.
"""

import json
import math

from chase_planner.core.geometry import polyline_length
from chase_planner.core.pursuit import PlannerConfig
from chase_planner.core.sim import run_sim
from chase_planner.core.target import make_motion
from chase_planner.core.world import World
from hypothesis import given, HealthCheck, settings, strategies as st
import pytest
from shapely.affinity import rotate, translate
from shapely.geometry import box, Polygon

BASELINES = ['bug0', 'bug1', 'bug2', 'visibility', 'dstar_lite']
coord = st.floats(-8, 8, allow_nan=False, allow_infinity=False)


@st.composite
def obstacle(draw):
    w, h = draw(st.floats(0.3, 5)), draw(st.floats(0.3, 5))
    kind = draw(st.sampled_from(['box', 'L', 'U', 'star']))
    if kind == 'box':
        p = box(0, 0, w, h)
    elif kind == 'L':
        p = Polygon([(0, 0), (w, 0), (w, h / 3), (w / 3, h / 3), (w / 3, h), (0, h)])
    elif kind == 'U':
        p = Polygon([(0, 0), (w, 0), (w, h), (2 * w / 3, h), (2 * w / 3, h / 4),
                     (w / 3, h / 4), (w / 3, h), (0, h)])
    else:
        n = draw(st.integers(5, 9))
        radii = [draw(st.floats(0.3, 2.5)) for _ in range(n)]
        p = Polygon([(r * math.cos(2 * math.pi * k / n), r * math.sin(2 * math.pi * k / n))
                     for k, r in enumerate(radii)])
    p = rotate(p, draw(st.floats(0, 180)), origin='centroid')
    return translate(p, draw(coord), draw(coord))


@st.composite
def scenario(draw):
    polys = draw(st.lists(obstacle(), min_size=1, max_size=7))
    radius = draw(st.sampled_from([0.0, 0.0, 0.15]))
    world = World(polys, robot_radius=radius)
    chaser = draw(st.tuples(coord, coord).filter(world.is_free))
    target = draw(st.tuples(coord, coord).filter(World(polys).is_free))
    return polys, radius, world, chaser, target


def check_trace(world, trace, h):
    prev = trace['ticks'][0]['chaser']
    for t in trace['ticks'][1:]:
        moved = [tuple(p) for p in t['moved']]
        assert list(moved[0]) == list(prev), f'tick {t["tick"]} does not start where it was'
        assert polyline_length(moved) <= h + 1e-9, f'tick {t["tick"]} longer than h'
        for p in moved:
            assert world.obstacle_at(p) is None, f'tick {t["tick"]}: vertex {p} inside'
        for a, b in zip(moved, moved[1:]):
            assert world.first_entry(a, b) is None, f'tick {t["tick"]}: {a}->{b} enters'
        prev = t['chaser']


def config(method, guard=True):
    return PlannerConfig(method=method, chaser_step=0.5, capture_radius=0.2,
                         reachability_guard=guard, grid_resolution=0.25)


@pytest.mark.parametrize('method', BASELINES)
@settings(max_examples=30, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(sc=scenario(), seed=st.integers(0, 2**31 - 1), guard=st.booleans())
def test_no_interior_entry_and_no_step_longer_than_h(method, sc, seed, guard):
    polys, radius, world, chaser, target = sc
    motion = make_motion('random_walk', target, 0.3, World(polys), (-10, -10, 10, 10), seed)
    result = run_sim(world, config(method, guard), chaser, motion, 120, robot_radius=radius)
    check_trace(world, result.trace, 0.5)


@pytest.mark.parametrize('method', BASELINES)
@settings(max_examples=8, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(sc=scenario(), seed=st.integers(0, 2**31 - 1))
def test_identical_seeds_give_identical_traces(method, sc, seed):
    polys, radius, world, chaser, target = sc

    def once():
        motion = make_motion('random_walk', target, 0.3, World(polys), (-10, -10, 10, 10),
                             seed)
        # a fresh World each run: no cached graph or grid may change the trace
        return json.dumps(run_sim(World(polys, robot_radius=radius), config(method), chaser,
                                  motion, 80).trace)

    assert once() == once()
