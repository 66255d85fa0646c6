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

"""The interception benchmark's code at a tiny size (its figures are in docs/benchmarks.md)."""

import math

from chase_planner.bench import intercept as B
from chase_planner.commands import bench
from chase_planner.core.estimate import trusted
from chase_planner.core.motions import make_motion
from chase_planner.core.params import PlannerConfig
from chase_planner.core.target import bounds_around
from chase_planner.core.world import World
import pytest


def test_the_bench_is_a_part_of_chase_bench():
    assert bench.PARTS['intercept'][0] == 'chase_planner.bench.intercept'


def test_a_tiny_run_reports_every_world_the_goals_and_the_cost():
    res = B.run_intercept_bench(workers=1, seeds=1, methods=('shortest_leap',),
                                motions=('static', 'constant_velocity', 'evader'), max_ticks=60,
                                rollouts=0)
    assert res['rollouts'] == {}
    assert res['runs'] == len(B.WORLDS) * 1 * 3 * len(B.ARMS)
    assert set(res['pooled']) == {f'{w}/{m}' for w in B.WORLDS
                                  for m in ('static', 'constant_velocity', 'evader')}
    static = res['overall']['static']
    assert static['none'] == static['lead'] == static['oracle']   # it never moves: the same
    assert [g['goal'].split(':')[0] for g in res['goals']] == [
        f'constant_velocity at {B.MOVER_RATIO:g}x', f'patrol at {B.MOVER_RATIO:g}x',
        'random_walk', f'evader at {B.EVADER_RATIO:g}x, single pillar']
    cv = res['goals'][0]                            # patrol is not in this run: no worlds
    assert set(cv['worlds']) == set(B.WORLDS) and cv['met'] == (cv['ratio'] <= 0.8)
    assert res['goals'][1]['worlds'] == {}
    cost = res['cost']['shortest_leap']
    assert cost['none'] > 0 and cost['lead'] > 0
    text = B.to_markdown(res)
    assert text.startswith('## Interception: intercept none vs lead')
    for title in B.WORLD_TITLES.values():
        assert f'**{title}**' in text
    assert '| shortest_leap |' in text and 'lead / none' in text


def test_jobs_are_deterministic_and_share_their_seeds():
    job = B.Job('pillar', 3, ('iterative_recovery',), ('evader', 'patrol'), 40)
    a, b = B.run_job(job), B.run_job(job)
    strip = [{k: v for k, v in r.items() if k != 'tick_s'} for r in a]
    assert strip == [{k: v for k, v in r.items() if k != 'tick_s'} for r in b]
    assert {(r['seed'], r['motion']) for r in a if r['intercept'] == 'none'} == {
        (r['seed'], r['motion']) for r in a if r['intercept'] == 'lead'}
    jobs = B.suite(quick=True)
    assert len(jobs) == len(B.WORLDS) * B.SEEDS_QUICK
    assert jobs[0].max_ticks == B.MAX_TICKS_QUICK and 'waypoints' not in jobs[0].motions


def test_the_sweep_reports_lead_over_none_per_speed_ratio():
    res = B.run_intercept_bench(workers=1, seeds=1, methods=('shortest_leap',),
                                motions=('constant_velocity',), max_ticks=60, ratios=(0.8,))
    arms = len(B.ARMS)
    assert res['runs'] == len(B.WORLDS) * arms and res['sweep_runs'] == len(B.WORLDS) * arms
    assert [(e['motion'], e['ratio']) for e in res['sweep']] == sorted(
        [('constant_velocity', B.MOVER_RATIO), ('constant_velocity', 0.8)])
    for e in res['sweep']:
        assert set(e['worlds']) == set(B.WORLDS) and e['met'] == (e['lead_over_none'] <= 0.8)
        assert e['oracle_over_none'] == e['oracle']['median'] / e['none']['median']
    text = B.to_markdown(res)
    assert '**Movers at several speed ratios**' in text
    assert '| constant_velocity | 0.8 |' in text and 'lead: maneuver' in text


def test_the_oracle_knows_the_true_velocity_of_the_last_step():
    m = make_motion('constant_velocity', (1.0, 2.0), 0.45, World(), (-50, -50, 50, 50), 3)
    est = B.oracle(m, PlannerConfig(tick_rate=10.0))
    assert est(0.1).velocity == (0.0, 0.0)             # nothing seen to move yet
    for k in range(2, 30):
        before = m.position
        m.step()
        e = est(k / 10.0)
        assert e.position == m.position and e.time == k / 10.0
        assert e.velocity == pytest.approx(((m.position[0] - before[0]) * 10.0,
                                            (m.position[1] - before[1]) * 10.0), abs=1e-9)
        assert math.hypot(*e.velocity) == pytest.approx(4.5) and trusted(e)


def test_movers_on_the_table1_maps_roam_the_map_and_the_walk_keeps_its_box():
    polys, chaser, target, walk, movers = B._scene('table1', 0)
    assert walk == (39.0, -1.0, 41.0, 1.0)                 # the paper's box
    assert movers == bounds_around(polys, [chaser, target])
    assert movers[2] - movers[0] > 10 * (walk[2] - walk[0])


def test_the_rollout_chaser_is_deterministic_and_reported(monkeypatch):
    """The bound of what a chaser knowing the evader gains: seeded, both chasers capture."""
    monkeypatch.setattr(B, 'ROLLOUT_DEPTH', 2)
    a, b = B.run_rollouts(2), B.run_rollouts(2)
    assert a == b and a['seeds'] == 2
    assert all(0 < k < B.MAX_TICKS for k in a['pursuit'] + a['rollout'])
    assert a['ratio'] == a['rollout_median'] / a['pursuit_median']
    assert B.rollout_chase(0, False) == a['pursuit'][0]         # pursuit alone, the same run
    # the report's rollouts: seed 0's pair as both runs above gave it (not a third time)
    monkeypatch.setattr(B, '_rollout_pair', lambda s: (a['pursuit'][s], a['rollout'][s]))
    res = B.run_intercept_bench(workers=1, seeds=1, methods=('shortest_leap',),
                                motions=('evader',), max_ticks=40, ratios=(), rollouts=1)
    assert res['rollouts']['seeds'] == 1
    assert '**The evader against a chaser that knows it**' in B.to_markdown(res)


def test_the_paired_median_compares_each_run_with_none_on_the_same_seed():
    rows = [{'world': 'open', 'seed': s, 'method': 'visibility', 'motion': 'patrol',
             'ratio': 0.9, 'intercept': arm, 'outcome': 'captured' if t < 300 else 'timeout',
             'ticks': t}
            for s, (n, lead) in enumerate([(100, 50), (10, 20), (40, 30), (60, 300)])
            for arm, t in (('none', n), ('lead', lead))]
    # 0.5, 2.0, 0.75 and 300 / 60 = 5.0 (the cap counts): the median is (0.75 + 2.0) / 2
    assert B.paired_median(rows, 300) == pytest.approx(1.375)
    assert math.isnan(B.paired_median(rows, 300, 'oracle'))
