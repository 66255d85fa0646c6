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

"""The paper's claims as scenario tests on the maps shipped in config/maps/."""

from pathlib import Path

from chase_planner.core.geometry import dist
from chase_planner.core.pursuit import PlannerConfig, Pursuer, Status
from chase_planner.core.sim import run_sim
from chase_planner.core.target import make_motion, Waypoints
from chase_planner.core.world import World
from chase_planner.io.maps import load_map
import pytest
import shapely

MAPS = Path(__file__).resolve().parents[1] / 'config' / 'maps'
PAPER = ['shortest_leap', 'iterative_recovery']


def load(name):
    md = load_map(MAPS / f'{name}.geojson')
    return md, World(md.polygons())


def run(name, method, seed=0, guard=True, ticks=1500, motion='random_walk', a=0.25):
    md, world = load(name)
    s = md.scenario
    config = PlannerConfig(method=method, chaser_step=0.5, capture_radius=0.3,
                           reachability_guard=guard)
    m = make_motion(motion, s.target, a, world, s.bounds, seed)
    return world, run_sim(world, config, s.chaser, m, ticks)


@pytest.mark.parametrize('method', PAPER)
@pytest.mark.parametrize('seed', range(5))
def test_fig6_open_field_captures_without_avoidance(method, seed):
    _, result = run('open_field', method, seed)
    assert result.outcome == 'captured'
    assert {t['state'] for t in result.trace['ticks'][1:]} <= {'CHASING', 'CAPTURED'}


@pytest.mark.parametrize('method', PAPER)
@pytest.mark.parametrize('seed', range(5))
def test_fig7_single_obstacle_is_avoided_and_target_captured(method, seed):
    _, result = run('single_obstacle', method, seed)
    assert result.outcome == 'captured'
    assert any(t['state'] == 'AVOIDING' for t in result.trace['ticks'])


def test_fig3_pendulum_flips_locks_at_threshold_then_progresses():
    md, world = load('pendulum')
    s = md.scenario
    config = PlannerConfig(method='shortest_leap', chaser_step=0.5, pendulum_threshold=5)
    p = Pursuer(world, config, s.chaser)
    # the target alternates sides behind the middle of the wall (Fig. 3, positions 1, 2, 3)
    sides = [(-0.4, 6.0), (0.4, 6.0)]
    results = []
    for k in range(200):
        results.append(p.tick(sides[k % 2]))
        if results[-1].status is Status.CAPTURED:
            break
    locked = [i for i, r in enumerate(results) if r.pendulum_locked]
    assert locked, 'the pendulum must lock'
    first = locked[0]
    before = [r for r in results[:first] if r.status is Status.AVOIDING]
    assert len(before) >= 4       # it swung before locking
    # while locked it follows the boundary one way, h per tick, without re-choosing
    arcs = [world.boundary_distance(world.locate(0, results[i].position),
                                    world.locate(0, results[j].position))
            for i, j in zip(locked, locked[1:])]
    assert len(arcs) >= 5
    assert all(a == pytest.approx(arcs[0]) for a in arcs) and abs(arcs[0]) == pytest.approx(0.5)
    assert results[-1].status is Status.CAPTURED


def test_fig3_without_threshold_the_pendulum_never_ends():
    md, world = load('pendulum')
    config = PlannerConfig(method='shortest_leap', chaser_step=0.5, pendulum_threshold=0)
    p = Pursuer(world, config, md.scenario.chaser)
    sides = [(-0.4, 6.0), (0.4, 6.0)]
    results = [p.tick(sides[k % 2]) for k in range(200)]
    assert all(r.status is not Status.CAPTURED for r in results)
    assert max(abs(r.position[0]) for r in results[50:]) < 1.0     # stuck mid-wall


def test_fig4_enclosure_iterative_recovery_announces_unreachable_within_one_loop():
    world, result = run('enclosure', 'iterative_recovery', guard=False)
    assert result.outcome == 'unreachable'
    travelled = sum(dist(a, b) for t in result.trace['ticks'][1:]
                    for a, b in zip(t['moved'], t['moved'][1:]))
    hole = world.obstacles[0].interiors[0].length
    assert travelled <= hole


@pytest.mark.parametrize('seed', range(3))
def test_fig4_enclosure_shortest_leap_without_guard_never_captures_nor_violates(seed):
    world, result = run('enclosure', 'shortest_leap', seed, guard=False, ticks=600)
    assert result.outcome == 'timeout'
    inner = world.obstacles[0]
    for t in result.trace['ticks']:
        assert world.is_free(tuple(t['chaser']))
        assert inner.interiors[0].distance(shapely.Point(t['chaser'])) < 4.0


@pytest.mark.parametrize('method', PAPER)
def test_fig4_enclosure_with_guard_every_method_is_unreachable_at_once(method):
    _, result = run('enclosure', method)
    assert result.outcome == 'unreachable' and result.ticks == 1


def test_fig9_iterative_recovery_reaches_the_far_end():
    """Committed to the top end, IR reaches it after the target moved to the bottom end."""
    md, world = load('ir_wrong_end')
    s = md.scenario
    config = PlannerConfig(method='iterative_recovery', chaser_step=0.5)
    p = Pursuer(world, config, s.chaser)
    target = Waypoints(s.target, 0.45, [(10.0, -5.0)], world)
    while not p.avoider.detour:
        r = p.tick(target.position)
        assert r.status is not Status.CAPTURED
        target.step()
    while p.avoider.detour:
        p.tick(target.position)
        target.step()
    top, bottom = (5.5, 6.0), (5.5, -6.0)
    assert p.position == pytest.approx(top)
    assert dist(bottom, target.position) < dist(top, target.position)

    # Shortest Leap re-senses every tick and turns back towards the nearer end
    q = Pursuer(world, PlannerConfig(method='shortest_leap', chaser_step=0.5), s.chaser)
    target = Waypoints(s.target, 0.45, [(10.0, -5.0)], world)
    ys = []
    for _ in range(25):
        ys.append(q.tick(target.position).position[1])
        target.step()
    assert min(ys) < -4.0


@pytest.mark.parametrize('k', range(1, 9))
@pytest.mark.parametrize('method', PAPER)
def test_table1_series_captures_a_fixed_destination(k, method):
    _, result = run(f'table1_{k}', method, motion='static')
    assert result.outcome == 'captured'
