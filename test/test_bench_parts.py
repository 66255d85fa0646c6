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
Every ``chase bench`` part runs (``--tiny``), and nothing a method cannot do ends the report.

``make test`` runs each real part at its tiny size, so a bench that breaks fails the suite; the
figures of a tiny run are not looked at (speed is for ``chase bench``).
"""

import hashlib
import json
import math
import os
from pathlib import Path
import subprocess
import sys
import types

from chase_planner import cli
from chase_planner.bench import intercept as bench_intercept
from chase_planner.bench import methods as bench_methods
from chase_planner.commands import bench
from chase_planner.core.avoidance.dstar_lite import MAX_CELLS
from chase_planner.core.world import World
from chase_planner.io.maps import load_map, maps_dir
import pytest

REPO = Path(__file__).resolve().parents[1]


def _snapshot(directory: Path) -> dict:
    return {str(p.relative_to(directory)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(directory.rglob('*')) if p.is_file()}


def _sections(report: str) -> dict:
    """Return each part's section of a report, keyed by part."""
    found = {}
    for part in bench.PARTS:
        start = report.find(bench.MARK.format(part))
        assert start >= 0, f'no {part} section'
        ends = [report.find(bench.MARK.format(p), start + 1) for p in bench.PARTS]
        ends = [e for e in ends if e > start]
        found[part] = report[start:min(ends) if ends else len(report)]
    return found


def test_every_part_runs_tiny_to_a_complete_report(tmp_path, domain):
    docs = _snapshot(REPO / 'docs')
    out = tmp_path / 'r.md'
    proc = subprocess.run([sys.executable, '-m', 'chase_planner.cli', 'bench', '--tiny',
                           '--out', str(out)], cwd=tmp_path, capture_output=True, text=True,
                          timeout=400, env=dict(os.environ))
    assert 'Traceback' not in proc.stderr + proc.stdout, proc.stderr[-3000:]
    assert proc.returncode == 0, proc.stderr[-3000:]
    report = out.read_text()
    assert report.startswith('# Benchmarks')
    titles = {'core': '## Planning core', 'nodes': '## Nodes', 'recorder': '## Recorder',
              'methods': '## Methods', 'geo': '## GPS and geographic maps',
              'grids': '## Occupancy grids',
              'intercept': '## Interception', 'fleet': '## Fleets',
              'tracks': '## Recorded tracks', 'exact': '## Exact pursuit',
              'lidar': '## Laser scanner',
              'irsim': '## IR-SIM:', 'irsim_lidar': '## IR-SIM with no map'}
    for part, section in _sections(report).items():
        heading = section.splitlines()[1]
        assert heading.startswith(titles[part]), (part, heading)
        assert 'Not measured' not in section and '| nan' not in section, part
        # every tiny run is one that its method can do
        assert 'Runs not done' not in section and 'not run**' not in section, part
        assert f'by `chase bench --tiny --out {out}` (' in section
        assert f'chase bench: {part} done in' in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        'r-methods-ticks.png', 'r-methods-time_vs_obstacles.png', 'r.md']
    assert _snapshot(REPO / 'docs') == docs


def test_tiny_and_quick_are_sizes_of_one_run(capsys):
    assert cli.main(['bench', '--tiny', '--quick']) == 2
    assert 'not allowed with' in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(['bench', '--help'])
    text = capsys.readouterr().out
    assert '--tiny' in text and 'exit 1 when a part failed' in ' '.join(text.split())


def test_every_map_of_the_method_suite_fits_the_dstar_lite_grid():
    """The geographic Boston map (13 x 11 km) had joined the suite and ended it in a ValueError."""
    maps = {j.map_path for j in bench_methods.suite(quick=False) if j.map_path}
    assert maps, 'the suite has maps'
    geographic = [p for p in sorted(maps_dir().glob('*.geojson')) if load_map(p).geo]
    assert geographic and not {str(p) for p in geographic} & maps
    for path in maps:
        md = load_map(path)
        sc = md.scenario
        xs = [sc.chaser[0], sc.target[0], sc.bounds[0], sc.bounds[2]]
        ys = [sc.chaser[1], sc.target[1], sc.bounds[1], sc.bounds[3]]
        box = World(md.polygons()).bounds()   # None: no obstacles
        if box is not None:
            xs += [box[0], box[2]]
            ys += [box[1], box[3]]
        cells = ((max(xs) - min(xs)) / bench_methods.GRID) * ((max(ys) - min(ys))
                                                              / bench_methods.GRID)
        assert cells < MAX_CELLS, path


def _big_map(path: Path) -> str:
    """Write a map whose obstacles are 1.2 km apart: too big for dstar_lite's 0.25 m grid."""
    def square(x, y):
        ring = [[x, y], [x + 1, y], [x + 1, y + 1], [x, y + 1], [x, y]]
        return {'type': 'Feature', 'properties': {'id': f'sq{x}'},
                'geometry': {'type': 'Polygon', 'coordinates': [ring]}}
    path.write_text(json.dumps({
        'type': 'FeatureCollection', 'features': [square(0, 3), square(1200, 1200)],
        'scenario': {'chaser': [-3.0, 0.5], 'target': [3.0, 0.5], 'bounds': [-5, -5, 5, 5]}}))
    return str(path)


def test_a_world_too_big_for_dstar_lite_is_a_row_that_says_so(tmp_path, monkeypatch, capsys):
    jobs = [bench_methods.Job('too big', 0, map_path=_big_map(tmp_path / 'big.geojson')),
            bench_methods.Job('table1_1', 0, map_path=str(maps_dir() / 'table1_1.geojson'))]
    monkeypatch.setattr(bench_methods, 'suite', lambda quick, tiny=False: jobs)
    out = tmp_path / 'r.md'
    assert cli.main(['bench', '--methods', '--tiny', '--out', str(out)]) == 0
    err = capsys.readouterr().err
    assert 'Traceback' not in err and 'methods done in' in err
    section = _sections_of(out.read_text(), 'methods')
    rows = {line.split(' | ')[1]: line for line in section.splitlines()
            if line.startswith('| too big | ') and line.count(' | ') == 7}  # every scenario
    assert set(rows) == set(bench_methods.METHODS)
    assert '0/0, **1 not run**' in rows['dstar_lite']
    for method in set(bench_methods.METHODS) - {'dstar_lite'}:
        assert '| 1/1 |' in rows[method] and 'not run' not in rows[method]   # the others ran
    why = [line for line in section.splitlines() if line.startswith('| too big | dstar_lite |')
           and 'grid' in line]
    assert len(why) == 1 and '1 of 1 | ValueError: dstar_lite: a ' in why[0]
    assert '### Runs not done' in section and 'Measured ' in section   # the report completed
    assert '| table1_1 | visibility | 1/1 |' in section                # the suite ran on


def _sections_of(report: str, part: str) -> str:
    start = report.index(bench.MARK.format(part))
    return report[start:]


def test_a_run_over_its_time_limit_is_a_row_that_says_so():
    path = str(maps_dir() / 'table1_1.geojson')
    jobs = [bench_methods.Job('slow', 0, map_path=path, run_seconds=0.0),
            bench_methods.Job('table1_1', 0, map_path=path)]
    res = bench_methods.run_methods_bench(workers=1, jobs=jobs)
    slow = res['stats']['slow']
    assert all(slow[m]['runs'] == 0 and slow[m]['not_run'] == 1 for m in bench_methods.METHODS)
    assert all(math.isnan(slow[m]['capture_rate']) for m in bench_methods.METHODS)
    assert res['stats']['table1_1']['visibility']['captured'] == 1
    text = bench_methods.to_markdown(res)
    assert '| slow | shortest_leap | 1 of 1 | stopped after the limit of 0 s of wall-clock ' \
           'time per run |' in text


def test_a_refused_interception_run_is_listed_and_left_out(monkeypatch):
    real = bench_intercept.run_sim

    def refusing(world, config, *args, **kwargs):
        if config.method == 'visibility':
            raise ValueError('visibility: refused for the test')
        return real(world, config, *args, **kwargs)

    monkeypatch.setattr(bench_intercept, 'run_sim', refusing)
    res = bench_intercept.run_intercept_bench(tiny=True, workers=1,
                                              methods=('shortest_leap', 'visibility'))
    assert {d['method'] for d in res['not_run']} == {'visibility'}
    assert all(d['why'] == ['ValueError: visibility: refused for the test']
               for d in res['not_run'])
    assert set(res['cost']) == {'shortest_leap'}
    text = bench_intercept.to_markdown(res)
    assert 'Runs not done' in text and '| open | visibility | static |' in text


@pytest.fixture
def failing_part(monkeypatch):
    """Two parts: ``core`` raises, ``nodes`` reports."""
    def part(name, run):
        mod = types.ModuleType(f'fake_{name}')
        mod.run = run
        mod.to_markdown = lambda r: f'## {name} section\n\n{r}\n'
        monkeypatch.setitem(sys.modules, mod.__name__, mod)
        return (mod.__name__, 'run', 'to_markdown')

    def broken(quick, **kwargs):
        raise ValueError('a grid of\n1 x 2 cells')

    monkeypatch.setattr(bench, 'PARTS', {'core': part('core', broken),
                                         'nodes': part('nodes', lambda quick, **kw: 'n1')})


def test_a_part_that_fails_is_a_section_that_says_why(failing_part, tmp_path, capsys):
    out = tmp_path / 'r.md'
    assert cli.main(['bench', '--tiny', '--out', str(out)]) == 1
    err = capsys.readouterr().err
    assert 'Traceback' not in err
    assert 'chase bench: core failed: ValueError: a grid of 1 x 2 cells\n' in err
    assert '1 part(s) failed: core' in err and 'nodes done in' in err
    report = out.read_text()
    core = report[report.index(bench.MARK.format('core')):report.index(bench.MARK.format(
        'nodes'))]
    assert bench.FAILED.format(part='core') in core
    assert 'ValueError: a grid of 1 x 2 cells' in core and 'Tried ' in core
    assert 'Measured ' not in core
    assert '## nodes section\n\nn1' in report


_REAL_RUN_JOB = bench_methods.run_job


def _dying_job(job):
    """Run a job in a worker; the job 'dies' ends its worker process as a kill would."""
    if job.scenario == 'dies':
        os._exit(9)
    return _REAL_RUN_JOB(job)


def test_a_worker_that_dies_gives_runs_not_done_and_the_part_completes(monkeypatch):
    monkeypatch.setattr(bench_methods, 'run_job', _dying_job)   # the workers are forked
    path = str(maps_dir() / 'table1_1.geojson')
    jobs = [bench_methods.Job('dies', 0, map_path=path),
            bench_methods.Job('table1_1', 0, map_path=path)]
    res = bench_methods.run_methods_bench(workers=2, jobs=jobs)
    dies = res['stats']['dies']
    assert all(dies[m]['not_run'] == 1 for m in bench_methods.METHODS)
    assert all('its worker process died (BrokenProcessPool' in dies[m]['not_run_why'][0]
               for m in bench_methods.METHODS)
    assert '| dies | bug0 | 1 of 1 | its worker process died' in bench_methods.to_markdown(res)


def _fails(x):
    raise TypeError(f'a bug in job {x}')


def test_a_job_that_raises_fails_its_part_in_this_process():
    from chase_planner.bench.pool import run_pool
    with pytest.raises(TypeError, match='a bug in job'):
        list(run_pool(_fails, [1, 2], 2, lambda job, exc: None))
