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

from chase_planner.core.geometry import polyline_length
from chase_planner.core.pursuit import PlannerConfig
from chase_planner.core.sim import run_sim
from chase_planner.core.target import make_motion
from chase_planner.core.world import World
from hypothesis import given, HealthCheck, settings, strategies as st
import pytest
from strategies import scenario

BASELINES = ['bug0', 'bug1', 'bug2', 'visibility', 'dstar_lite']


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
