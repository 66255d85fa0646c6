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
Interception with every method (docs/design.md section 13): properties and scenarios.

The property tests reuse the oracle of test_properties (the obstacles shrunk by 1e-6 must not
meet a travelled segment) with ``intercept: lead`` and a purposeful target. The scenarios
assert figures from the known geometry: against a target crossing at speed ratio k, pure pursuit
takes r0 s / (s^2 - v^2) and interception r0 / sqrt(s^2 - v^2).
"""

import json
import math

from chase_planner.core.avoidance import METHODS
from chase_planner.core.intercept import AIM_KINDS
from chase_planner.core.motions import make_motion
from chase_planner.core.pursuit import PlannerConfig
from chase_planner.core.sim import run_sim
from chase_planner.core.target import Waypoints
from chase_planner.core.world import World
from chase_planner.io.maps import find_map, load_map
from hypothesis import given, HealthCheck, settings, strategies as st
import pytest
from strategies import scenario
from test_properties import assert_invariants

ALL_METHODS = sorted(METHODS)


@pytest.mark.parametrize('method', ALL_METHODS)
@settings(max_examples=5, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(sc=scenario(free_target=False), seed=st.integers(0, 2**31 - 1),
       motion=st.sampled_from(['constant_velocity', 'correlated_walk', 'random_walk']))
def test_lead_never_enters_an_interior_and_never_exceeds_h(method, sc, seed, motion):
    polys, radius, world, chaser, target = sc
    h = 0.5
    config = PlannerConfig(method=method, chaser_step=h, capture_radius=0.2, intercept='lead')
    m = make_motion(motion, target, 0.3, World(polys), (-12, -12, 12, 12), seed)
    result = run_sim(world, config, chaser, m, 80, robot_radius=radius)
    assert_invariants(world, result.trace, h)
    for t in result.trace['ticks'][1:]:
        assert t['aim_kind'] in AIM_KINDS
        assert world.obstacle_at(tuple(t['aim'])) is None      # the aim is never inside


@pytest.mark.parametrize('method', ALL_METHODS)
@settings(max_examples=3, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(sc=scenario(free_target=False), seed=st.integers(0, 2**31 - 1))
def test_lead_identical_seeds_give_identical_traces(method, sc, seed):
    polys, radius, world, chaser, target = sc
    config = PlannerConfig(method=method, chaser_step=0.5, intercept='lead')

    def once():
        m = make_motion('constant_velocity', target, 0.3, World(polys), (-12, -12, 12, 12),
                        seed)
        return json.dumps(run_sim(world, config, chaser, m, 60).trace)

    assert once() == once()


def _crossing(intercept, k, r0=10.0, h=0.5, rate=10.0, eps=0.3):
    """Run a chase of a target r0 away crossing the line of sight at k times h."""
    target = Waypoints((r0, 0.0), k * h, [(r0, 1e5)])
    config = PlannerConfig(chaser_step=h, tick_rate=rate, capture_radius=eps,
                           intercept=intercept)
    return run_sim(World(), config, (0.0, 0.0), target, 1000)


@pytest.mark.parametrize('k', [0.5, 0.8])
def test_a_crossing_target_is_captured_sooner_with_lead(k):
    """
    The figures of the geometry (s = 5 m/s, v = k s, r0 = 10 m, 10 Hz, eps = 0.3 m).

    Interception needs r0 / sqrt(s^2 - v^2) s, less eps / s, plus the ticks the filter takes
    to find the velocity significant (lead aims at the target until then; at most 5 ticks
    here, 0.5 s). Pure pursuit needs r0 s / (s^2 - v^2) s to close to zero; it ends in a tail
    chase closing at s - v, so eps takes eps / (s - v) s off that; the discrete chase ends up
    to 3 ticks sooner (capture is judged against the target sensed before its step, the last
    step of h may overreach the radius, tick 1 starts from rest).
    """
    s, v, r0, eps, rate = 5.0, 5.0 * k, 10.0, 0.3, 10.0
    t_lead = r0 / math.sqrt(s * s - v * v) - eps / s
    t_pursuit = r0 * s / (s * s - v * v) - eps / (s - v)
    none, lead = _crossing('none', k), _crossing('lead', k)
    assert none.outcome == lead.outcome == 'captured'
    assert lead.ticks <= math.ceil(t_lead * rate) + 5
    assert none.ticks >= math.floor(t_pursuit * rate) - 3
    assert lead.ticks < none.ticks
    kinds = {t['aim_kind'] for t in lead.trace['ticks'][1:]}
    assert 'lead' in kinds
    assert {t['aim_kind'] for t in none.trace['ticks']} == {'target'}


def test_on_the_papers_random_walk_lead_is_within_five_percent_of_none():
    """
    The paper's walk has no drift: lead must not chase its noise. Margin: 5 % of the ticks.

    20 seeds on the single-obstacle map (Fig. 7) with the paper's a = h/2. (Lead aims ahead
    only at a significantly moving target, so here it mostly aims at the target itself.)
    """
    md = load_map(find_map('single_obstacle'))
    s = md.scenario
    world = World(md.polygons())
    totals = {}
    for intercept in ('none', 'lead'):
        ticks = []
        for seed in range(20):
            m = make_motion('random_walk', s.target, 0.25, world, s.bounds, seed)
            r = run_sim(world, PlannerConfig(intercept=intercept), s.chaser, m, 600)
            assert r.outcome == 'captured'
            ticks.append(r.ticks)
        totals[intercept] = sum(ticks)
    assert totals['lead'] <= 1.05 * totals['none']


def test_intercept_none_is_todays_tick_bit_for_bit():
    """The filter's estimate is ignored with none: the trace equals that of no estimate."""
    md = load_map(find_map('pendulum'))
    s = md.scenario
    world = World(md.polygons())

    def once(**kw):
        m = make_motion('random_walk', s.target, 0.25, world, s.bounds, 7)
        t = run_sim(world, PlannerConfig(**kw), s.chaser, m, 300).trace
        return [(x['target'], x['chaser'], x['state'], x['moved']) for x in t['ticks']]

    assert once() == once(intercept='none', intercept_horizon=1.0, gate=1.0)


@pytest.mark.parametrize('motion', ['random_walk', 'static', 'waypoints', 'constant_velocity',
                                    'correlated_walk', 'patrol', 'evader'])
def test_chase_sim_takes_the_fixed_flags_and_traces_the_aim(capsys, tmp_path, motion):
    from chase_planner.cli import main
    from chase_planner.io.trace import read_trace
    trace = tmp_path / 't.json'
    code = main(['sim', '--intercept', 'lead', '--intercept-horizon', '5', '--target-motion',
                 motion, '--target-speed-ratio', '0.8', '--max-ticks', '300', '--trace',
                 str(trace)])
    out = capsys.readouterr().out
    assert code == 0 and json.loads(out)['outcome'] in ('captured', 'timeout')
    ticks = read_trace(trace)['ticks']
    assert all(t['aim_kind'] in AIM_KINDS for t in ticks)
    steps = [math.dist(a['target'], b['target']) for a, b in zip(ticks, ticks[1:])]
    assert max(steps) <= 0.8 * 0.5 + 1e-9                 # the ratio of h = 0.5
    if motion in ('constant_velocity', 'patrol', 'waypoints'):
        assert max(steps) == pytest.approx(0.4)
        assert any(t['aim_kind'] == 'lead' for t in ticks)


@pytest.mark.parametrize('argv', [['--intercept', 'ahead'], ['--intercept-horizon', '-1'],
                                  ['--target-motion', 'zigzag'],
                                  ['--target-speed-ratio', '1e9'], ['--waypoints', '1,2,3']])
def test_chase_sim_refuses_bad_intercept_flags(capsys, argv):
    from chase_planner.cli import main
    assert main(['sim', *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1


def test_replay_refuses_a_run_recorded_with_lead(tmp_path):
    """The filter's inputs (arrival times of target/pose) are not in a bag: refused, one line."""
    from types import SimpleNamespace

    from chase_planner.commands.replay import _recorded_params
    from chase_planner.errors import UsageError
    run = SimpleNamespace(params={'intercept': 'lead'}, notes=[], param_changes=[{}])
    with pytest.raises(UsageError, match='intercept lead; replay supports intercept none'):
        _recorded_params(run, tmp_path / 'bag')
    run = SimpleNamespace(params={'intercept': 'none'}, notes=[], param_changes=[{}])
    assert _recorded_params(run, tmp_path / 'bag')[0].intercept == 'none'


def test_chase_sim_help_names_the_intercept_flags(capsys):
    from chase_planner.cli import main
    with pytest.raises(SystemExit) as exc:
        main(['sim', '--help'])
    out = capsys.readouterr().out
    assert exc.value.code == 0
    for flag in ('--intercept', '--intercept-horizon', '--target-motion', '--target-speed-ratio',
                 '--tick-rate', '--measurement-noise', '--process-noise', '--gate'):
        assert flag in out


def test_the_pursuer_ignores_an_estimate_with_none_and_leads_with_lead():
    from chase_planner.core.estimate import Estimate
    from chase_planner.core.pursuit import Pursuer
    cov = ((1e-4, 0, 0, 0), (0, 1e-4, 0, 0), (0, 0, 1e-4, 0), (0, 0, 0, 1e-4))
    est = Estimate(0.0, (10.0, 0.0, 0.0, 3.0), cov, 0.0)
    world = World()
    none = Pursuer(world, PlannerConfig(), (0.0, 0.0))
    plain = Pursuer(world, PlannerConfig(), (0.0, 0.0))
    a, b = none.tick((10.0, 0.0), est), plain.tick((10.0, 0.0))
    assert a == b and a.aim == (10.0, 0.0) and a.aim_kind == 'target'
    lead = Pursuer(world, PlannerConfig(intercept='lead'), (0.0, 0.0))
    r = lead.tick((10.0, 0.0), est)
    assert r.aim_kind == 'lead' and r.aim == pytest.approx((10.0, 7.5))   # s = 5 m/s: 2.5 s
    assert r.position == pytest.approx((0.5 * 10 / 12.5, 0.5 * 7.5 / 12.5))
    assert r.target == (10.0, 0.0)
