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
The reliability suite (chase_planner.bench.reliability) at a small size: zero violations.

``make reliability`` runs the same parts at full size and writes docs/reliability.md. Nothing
here is timed: the planner's tick gaps under a flood of polygons are a benchmark figure.
"""

import copy
import json

from chase_planner import cli
from chase_planner.bench import reliability as rel
from chase_planner.bench.reliability import soak, sweeps
from chase_planner.bench.reliability.fuzzers import _refusal
import pytest
from shapely.geometry import box


def _clean(counts):
    assert counts['violations'] == 0, counts['examples']
    assert counts['tracebacks'] == 0, counts['examples']


# --- the oracle and the world generator ---------------------------------------------------------

def test_free_regions_split_a_closed_room_from_the_outside():
    room = box(-5, -5, 5, 5).difference(box(-4, -4, 4, 4))
    truth = rel.FreeRegions([room])
    assert truth.of((0.0, 0.0)) is not None and truth.of((9.0, 9.0)) is not None
    assert truth.of((0.0, 0.0)) != truth.of((9.0, 9.0))
    assert truth.of((-4.0, 0.0)) == truth.of((0.0, 0.0))          # the inner ring is free
    assert truth.of((-4.5, 0.0)) is None                           # inside the wall
    door = room.difference(box(-0.5, -6, 0.5, -3.9))
    assert rel.FreeRegions([door]).of((0.0, 0.0)) == rel.FreeRegions([door]).of((9.0, 9.0))


@pytest.mark.parametrize('kind', rel.KINDS)
def test_every_kind_of_world_has_valid_polygons(kind):
    polys, radius = rel.random_world(3, kind, 0.5)
    assert polys and all(p.is_valid and p.area > 0.0 for p in polys)
    assert 0.0 <= radius <= 0.3


def test_a_world_is_the_same_run_every_time():
    a, b = rel.sweep_world(5, seed=2, ticks=20), rel.sweep_world(5, seed=2, ticks=20)
    assert a.as_dict() == b.as_dict()


# --- the sweep ---------------------------------------------------------------------------------

@pytest.fixture(scope='module')
def swept():
    """Return the counts of each world swept in this module: (index, seed, ticks) -> counts."""
    return {}


@pytest.fixture
def sweep_once(swept, monkeypatch):
    """
    Sweep each world once in this module; a sweep that comes to it again reads its counts.

    The quick sweep of :func:`test_report_names_every_goal` (14 worlds x 60 ticks, seed 0) is
    the first 14 worlds of :func:`test_sweep_every_kind_and_method_without_a_violation`, and a
    world is the same run every time (:func:`test_a_world_is_the_same_run_every_time`).
    """
    real = sweeps._sweep_job

    def job(args):
        if args not in swept:
            swept[args] = real(args)
        return copy.deepcopy(swept[args])

    monkeypatch.setattr(sweeps, '_sweep_job', job)
    return swept


def test_sweep_every_kind_and_method_without_a_violation(sweep_once):
    r = rel.sweep(worlds=21, ticks=60, seed=0)
    assert r['ticks'] == 21 * 7 * 60
    assert r['violations'] == {k: 0 for k in rel.SWEEP_KINDS}, r['examples']
    assert r['verdict_checks'] > 0.5 * r['ticks']                  # verdicts were checked
    assert r['unreachable_ticks'] > 0 and r['targets_in_obstacles'] > 0
    assert r['inflated_ticks'] > 0 and r['worst_clearance_ratio'] >= 1.0 - 1e-9


def test_the_sweep_counts_what_it_checks():
    """Mutate the checker in the head: a chaser that does not move never breaks a check."""
    counts = rel.sweep_world(6, seed=0, ticks=10, methods=('visibility',))
    assert counts.runs == 1 and counts.ticks == 10


# --- the fuzzers -------------------------------------------------------------------------------

def test_targets_and_poses():
    r = rel.fuzz_targets(700, seed=1)
    for c in r.values():
        _clean(c)
        assert c['refused'] > 0 and c['accepted'] > 0


def test_polygons():
    r = rel.fuzz_polygons(400, seed=1)
    _clean(r)
    assert r['refused'] > 0 and r['accepted'] > 0


def test_maps():
    r = rel.fuzz_maps(400, seed=1)
    for c in r.values():
        _clean(c)
        assert c['refused'] > 0


def test_parameters():
    r = rel.fuzz_params(500, seed=1)
    for c in r.values():
        _clean(c)
        assert c['refused'] > 0


def test_parameters_through_real_nodes():
    r = rel.fuzz_node_params(len(rel.NODE_CASES))
    for c in r.values():
        _clean(c)
        assert c['refused'] == len(rel.NODE_CASES)


def test_damaged_bags():
    r = rel.fuzz_bag_files(8, seed=1, main=cli.main)
    if not r['available']:
        pytest.skip('bench/badbags.py is not in this version')
    assert r['variants'] >= 8
    assert r['violations'] == 0 and r['tracebacks'] == 0, r['examples']


def test_a_refusal_of_many_lines_is_counted():
    counts = rel.FuzzCounts()
    _refusal(counts, 'x', lambda: (_ for _ in ()).throw(ValueError('a\nb')), (ValueError,))
    _refusal(counts, 'x', lambda: (_ for _ in ()).throw(ValueError('x' * 301)),
             (ValueError,))
    _refusal(counts, 'x', lambda: (_ for _ in ()).throw(TypeError('t')), (ValueError,))
    assert counts.violations == 3 and counts.tracebacks == 1 and counts.refused == 0


# --- the nodes ---------------------------------------------------------------------------------

def test_recorder_sigkill_repairs_every_bag():
    from chase_planner.bench.recorder import kill_trials
    r = kill_trials(2, min_s=0.5, max_s=1.0, seed=1)
    assert r['all_repaired']


def test_planner_keeps_commanding_through_a_flood_of_polygons():
    """No timed assert: the planner keeps publishing finite commands and survives."""
    r = rel.planner_flood(points=5000, settle_s=2.0)
    assert r['commands'] > 0
    assert r['planner_counts']['ticks'] is not None


def test_loader_cost_is_measured():
    r = rel.loader_cost(300)
    assert 'error' not in r and r['obstacles'] >= 300 and r['load_s'] >= 0.0


def test_report_names_every_goal(sweep_once):
    r = rel.run_reliability(quick=True, parts=('sweep',), workers=1)
    assert r['sweep']['ticks'] == rel.SIZES['quick']['worlds'] * 7 * rel.SIZES['quick']['ticks']
    text = rel.to_markdown(r)
    assert '0 false verdicts with the guard on' in text and '**not met**' not in text


# --- the soak ----------------------------------------------------------------------------------

def test_soak_periods_find_the_gap_in_the_stamps():
    stamps = [k / 50.0 for k in range(100)] + [100 / 50.0 + 0.08 + k / 50.0 for k in range(50)]
    p = soak._periods(stamps, 50.0)
    assert p['messages'] == 150 and p['p50_ms'] == pytest.approx(20.0)
    assert p['max_gap_periods'] == pytest.approx(5.0) and p['gaps_over_goal'] == 1
    assert p['late'] == 1


def test_a_tiny_soak_reports_every_process_and_plots(tmp_path):
    """A few seconds of the soak through ``chase reliability --soak``: rows, figures, plot."""
    out, raw = tmp_path / 'soak.md', tmp_path / 'soak.json'
    assert cli.main(['reliability', '--soak', '0.05', '--out', str(out), '--json', str(raw)]) == 0
    text = out.read_text(encoding='utf-8')
    r = json.loads(raw.read_text(encoding='utf-8'))['soak']
    assert 'error' not in r, r
    assert '## Soak (issue item 5)' in text and 'soak: 0 errors' in text
    for name in soak.NODES:
        p = r['processes'][name]
        assert f'| {name} | ' in text and p['rss_end_mb'] > 0.0 and p['exit_code'] is not None
        assert isinstance(p['errors'], int)
    for name in ('planner', 'fleet', 'target_emulator'):
        assert r['ticks'][name]['messages'] > 1 and r['ticks'][name]['p99_ms'] > 0.0
    assert r['captures'] == 0 and r['min_distance_m'] > 1.0      # the chase is never won
    assert r['planner_counters']['ticks'] > 0 and r['commands_in_bag'] is not None
    plot = tmp_path / 'soak-soak.png'
    assert plot.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and 'soak-soak.png' in text
    assert (tmp_path / 'soak-soak-logs' / 'planner.log').is_file()


@pytest.mark.parametrize('argv', [['--soak', '0'], ['--soak', 'nan'], ['--soak', '-1'],
                                  ['--soak', '5', '--update-docs'], ['--soak', '1e9']])
def test_a_bad_soak_is_one_line(argv, capsys):
    assert cli.main(['reliability', *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith('error: ') and '--soak' in err


def test_update_docs_keeps_the_soak_section():
    """--update-docs rewrites the counts, not the soak written into the report by hand."""
    from chase_planner.commands.reliability import kept_soak, SOAK_HEADING
    old = f'# Reliability\n\n## Goals\n\nx\n\nMeasured then.\n\n{SOAK_HEADING}\n\nRSS 1 MB.\n'
    assert kept_soak(old) == f'\n{SOAK_HEADING}\n\nRSS 1 MB.\n'
    assert kept_soak('# Reliability\n\n## Goals\n\nx\n') == ''


def test_a_soak_that_could_not_start_is_a_goal_not_met():
    r = rel.to_markdown({'soak': {'error': 'planner exited during the start-up', 'seconds': 6.0,
                                  'logs': 'x-soak-logs'}})
    assert '| soak: RSS, tick gaps, errors | not run: planner exited during the start-up: ' \
           '**not met** |' in r and 'x-soak-logs' in r
