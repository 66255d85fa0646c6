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

"""``chase sim``: fixed flags, one JSON summary line, trace keys, exit codes."""

import json
from pathlib import Path
import subprocess
import sys

from chase_planner.cli import main
from chase_planner.io.trace import read_trace, TICK_KEYS, TRACE_KEYS
import pytest

MAPS = Path(__file__).resolve().parents[1] / 'config' / 'maps'


def sim(capsys, *argv):
    code = main(['sim', *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_summary_and_trace(capsys, tmp_path):
    trace = tmp_path / 't.json'
    code, out, _ = sim(capsys, '--map', str(MAPS / 'single_obstacle.geojson'),
                       '--method', 'iterative_recovery', '--seed', '3', '--trace', str(trace))
    assert code == 0
    lines = out.strip().splitlines()
    assert len(lines) == 1
    summary = json.loads(lines[0])
    assert summary['outcome'] == 'captured'
    t = read_trace(trace)
    assert set(TRACE_KEYS) <= set(t)
    assert all(set(TICK_KEYS) <= set(k) for k in t['ticks'])
    assert summary['ticks'] == len(t['ticks']) - 1
    assert t['ticks'][0]['tick'] == 0 and t['ticks'][-1]['state'] == 'CAPTURED'
    assert t['method'] == 'iterative_recovery' and t['chaser_step'] == 0.5


def test_all_fixed_flags_are_accepted(capsys, tmp_path):
    code, out, _ = sim(capsys, '--map', str(MAPS / 'enclosure.geojson'), '--method',
                       'shortest_leap', '--chaser', '5,5', '--target', '14,5',
                       '--chaser-step', '0.4', '--target-step', '0.1', '--capture-radius',
                       '0.2', '--robot-radius', '0.1', '--pendulum-threshold', '3',
                       '--seed', '7', '--max-ticks', '50', '--target-motion', 'static',
                       '--no-reachability-guard', '--trace', str(tmp_path / 'x.json'))
    assert code == 0
    s = json.loads(out)
    assert s['outcome'] == 'timeout' and s['ticks'] == 50
    assert read_trace(tmp_path / 'x.json')['robot_radius'] == 0.1


def test_same_seed_same_trace(capsys, tmp_path):
    for name in ('a', 'b'):
        sim(capsys, '--map', str(MAPS / 'pendulum.geojson'), '--seed', '11',
            '--trace', str(tmp_path / f'{name}.json'))
    assert (tmp_path / 'a.json').read_bytes() == (tmp_path / 'b.json').read_bytes()


@pytest.mark.parametrize('argv, match', [
    (['--chaser-step', '0'], 'chaser-step'),
    (['--chaser', '1;2'], 'X,Y'),
    (['--chaser', 'nan,1'], 'finite'),
    (['--method', 'teleport'], 'method'),
    (['--map', '/no/such/map.geojson'], 'cannot read map'),
    (['--map', str(MAPS / 'single_obstacle.geojson'), '--chaser', '5.5,0'], 'inside obstacle'),
    (['--max-ticks', '0'], 'max-ticks'),
    (['--chaser', '2e6,0'], 'working range'),
    (['--target', '0,-1e7'], 'working range'),
])
def test_bad_arguments_exit_2_with_one_line(capsys, argv, match):
    code, out, err = sim(capsys, *argv)
    assert code == 2 and out == ''
    assert len(err.strip().splitlines()) == 1 and match in err


def test_console_module_runs_as_a_program():
    p = subprocess.run([sys.executable, '-m', 'chase_planner.cli', 'sim', '--target', '3,4'],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)['outcome'] == 'captured'


def test_an_unwritable_plot_or_trace_is_one_line_before_the_run(tmp_path, capsys):
    missing = tmp_path / 'no' / 'such'
    assert main(['sim', '--plot', str(missing / 'x.png')]) == 2
    err = capsys.readouterr()
    assert err.out == '' and err.err.count('\n') == 1 and 'does not exist' in err.err
    assert main(['sim', '--plot', str(tmp_path / 'x.jpg')]) == 2
    assert 'must end in .png' in capsys.readouterr().err
    assert main(['sim', '--trace', str(missing / 't.json')]) == 2
    assert 'does not exist' in capsys.readouterr().err


def test_a_fleet_on_a_geographic_map_keeps_the_datum_and_lonlat(tmp_path, capsys):
    trace = tmp_path / 'f.json'
    assert main(['sim', '--map', str(MAPS / 'boston_harbor.geojson'),
                 '--chaser=-70.948,42.318', '--chaser-step', '10', '--chasers', '2',
                 '--targets', '1', '--max-ticks', '20', '--trace', str(trace)]) == 0
    summary = json.loads(capsys.readouterr().out)
    data = json.loads(trace.read_text())
    assert summary['datum'] == data['datum'] and len(summary['datum']) == 2
    assert all(len(t['chaser_lonlat']) == 2 and len(t['target_lonlat']) == 2
               for t in data['ticks'])
