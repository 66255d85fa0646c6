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

from chase_planner.bench import intercept as B
from chase_planner.commands import bench


def test_the_bench_is_a_part_of_chase_bench():
    assert bench.PARTS['intercept'][0] == 'chase_planner.bench.intercept'


def test_a_tiny_run_reports_every_world_the_goals_and_the_cost():
    res = B.run_intercept_bench(workers=1, seeds=1, methods=('shortest_leap',),
                                motions=('static', 'constant_velocity', 'evader'), max_ticks=60)
    assert res['runs'] == len(B.WORLDS) * 1 * 3 * 2
    assert set(res['pooled']) == {f'{w}/{m}' for w in B.WORLDS
                                  for m in ('static', 'constant_velocity', 'evader')}
    static = res['overall']['static']
    assert static['none'] == static['lead']         # a target that never moves: the same
    assert [g['goal'].split(':')[0] for g in res['goals']] == [
        'constant_velocity', 'patrol', 'random_walk', f'evader at {B.EVADER_RATIO:g}x, single '
        'pillar']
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
    assert res['runs'] == len(B.WORLDS) * 2 and res['sweep_runs'] == len(B.WORLDS) * 2
    assert [(e['motion'], e['ratio']) for e in res['sweep']] == [
        ('constant_velocity', B.MOVER_RATIO), ('constant_velocity', 0.8)]
    for e in res['sweep']:
        assert set(e['worlds']) == set(B.WORLDS) and e['met'] == (e['lead_over_none'] <= 0.8)
    text = B.to_markdown(res)
    assert '**Movers at several speed ratios**' in text
    assert '| constant_velocity | 0.8 |' in text and 'lead: maneuver' in text
