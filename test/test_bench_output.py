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
``chase bench`` writes where it is told and rewrites docs/ only with ``--update-docs``.

The parts are fakes (no benchmark runs); the command line goes through the real parser.
"""

import hashlib
import logging
from pathlib import Path
import subprocess
import sys
import types

from chase_planner import cli
from chase_planner.commands import bench
import pytest

REPO = Path(__file__).resolve().parents[1]


def _snapshot(directory: Path) -> dict:
    return {str(p.relative_to(directory)):
            (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
            for p in sorted(directory.rglob('*')) if p.is_file()}


@pytest.fixture
def fake_parts(monkeypatch):
    """Replace every part by a fake; return the keyword arguments each one was called with."""
    calls = {}

    def part(name):
        mod = types.ModuleType(f'fake_{name}')

        def run(quick, **kwargs):
            calls[name] = dict(kwargs, quick=quick)
            logging.getLogger(f'chase_planner.bench.{name}').info('%s: scenario 1/1', name)
            out_dir = kwargs.get('out_dir')
            plots = []
            if out_dir is not None:  # like the methods part: figures, maybe a report
                plot = Path(out_dir) / f'{kwargs["figures"]}ticks.png'
                plot.write_bytes(b'png')
                plots.append(plot.name)
                if kwargs.get('report'):
                    (Path(out_dir) / kwargs['report']).write_text('methods report\n')
            return {'name': name, 'plots': plots}

        mod.run = run
        mod.to_markdown = lambda r: (f'## {r["name"]} section\n\n'
                                     + ''.join(f'![{p}]({p})\n' for p in r['plots']))
        monkeypatch.setitem(sys.modules, mod.__name__, mod)
        return (mod.__name__, 'run', 'to_markdown')

    monkeypatch.setattr(bench, 'PARTS', {name: part(name) for name in bench.PARTS})
    return calls


def test_default_report_is_in_the_current_directory_and_docs_stay(
        fake_parts, monkeypatch, tmp_path, capsys):
    docs = _snapshot(REPO / 'docs')
    monkeypatch.chdir(tmp_path)
    assert cli.main(['bench', '--quick']) == 0
    report = (tmp_path / 'chase-bench.md').read_text()
    assert report.startswith('# Benchmarks')
    for part in bench.PARTS:
        assert f'## {part} section' in report
    assert 'Written by `chase bench --quick`' in report
    assert report.count('by `chase bench --quick` (') == len(bench.PARTS)
    # the method plots lie beside the report, named after it; no stand-alone methods report
    assert (tmp_path / 'chase-bench-methods-ticks.png').is_file()
    assert '![chase-bench-methods-ticks.png](chase-bench-methods-ticks.png)' in report
    assert fake_parts['methods'].get('report') is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ['chase-bench-methods-ticks.png',
                                                          'chase-bench.md']
    out, err = capsys.readouterr()
    assert out == ''
    assert 'methods: scenario 1/1' in err and 'wrote chase-bench.md' in err
    assert _snapshot(REPO / 'docs') == docs


def test_out_writes_the_named_file(fake_parts, monkeypatch, tmp_path):
    docs = _snapshot(REPO / 'docs')
    monkeypatch.chdir(tmp_path)
    target = tmp_path / 'sub' / 'r.md'
    assert cli.main(['bench', '--core', '--methods', '--out', str(target)]) == 0
    report = target.read_text()
    assert '## core section' in report and '## methods section' in report
    assert '## nodes section' not in report
    assert f'by `chase bench --core --methods --out {target}` (' in report
    assert (target.parent / 'r-methods-ticks.png').is_file()
    assert fake_parts['methods']['out_dir'] == str(target.parent)
    assert sorted(p.name for p in tmp_path.iterdir()) == ['sub']
    assert _snapshot(REPO / 'docs') == docs


def test_out_dash_prints_the_report_and_writes_nothing(fake_parts, monkeypatch, tmp_path,
                                                       capsys):
    docs = _snapshot(REPO / 'docs')
    monkeypatch.chdir(tmp_path)
    assert cli.main(['bench', '--nodes', '--out', '-']) == 0
    out, err = capsys.readouterr()
    assert out.startswith('# Benchmarks') and '## nodes section' in out
    assert 'nodes: scenario 1/1' in err and 'nodes: scenario' not in out
    assert list(tmp_path.iterdir()) == []
    assert _snapshot(REPO / 'docs') == docs


def test_update_docs_rewrites_the_docs_reports(fake_parts, monkeypatch, tmp_path):
    docs = tmp_path / 'docs'
    docs.mkdir()
    (docs / 'benchmarks.md').write_text('# Benchmarks\n\nold\n')
    monkeypatch.setattr(bench, 'docs_dir', lambda: docs)
    monkeypatch.chdir(tmp_path)
    assert cli.main(['bench', '--update-docs', '--methods']) == 0
    report = (docs / 'benchmarks.md').read_text()
    assert 'Written by `chase bench --update-docs --methods` (`make bench-docs`)' in report
    assert '![bench_methods_ticks.png](bench_methods_ticks.png)' in report
    assert (docs / 'bench_methods_ticks.png').is_file()
    assert (docs / 'benchmarks-methods.md').read_text() == 'methods report\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ['docs']


def test_update_docs_takes_no_out(fake_parts, tmp_path, capsys):
    assert cli.main(['bench', '--update-docs', '--out', str(tmp_path / 'x.md')]) == 2
    assert '--update-docs' in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_the_makefile_keeps_bench_and_adds_bench_docs():
    text = (REPO / 'Makefile').read_text()
    assert 'bench $(BENCH_ARGS)' in text
    assert 'bench --update-docs $(BENCH_ARGS)' in text
    assert '#   make bench-docs' in text


def test_commands_holds_only_subcommands():
    modules = {p.stem for p in (REPO / 'chase_planner' / 'commands').glob('*.py')}
    assert modules - {'__init__'} == set(cli.SUBCOMMANDS.values())


def test_core_and_methods_benches_do_not_import_rclpy():
    code = ('import sys, chase_planner.bench.core, chase_planner.bench.methods, '
            'chase_planner.bench.worlds; '
            "sys.exit(1 if any(m.split('.')[0] == 'rclpy' for m in sys.modules) else 0)")
    assert subprocess.run([sys.executable, '-c', code], timeout=60).returncode == 0


def test_quiet_node_logs_silences_the_nodes_info_lines(context, capfd):
    from rclpy.logging import get_logger_level, LoggingSeverity

    from chase_planner.bench.nodes import quiet_node_logs
    from chase_planner.ros.planner_node import PlannerNode

    before = {n: get_logger_level(n) for n in ('planner', 'pair1')}
    with quiet_node_logs(pairs=2):
        assert get_logger_level('planner') == LoggingSeverity.WARN
        assert get_logger_level('pair1') == LoggingSeverity.WARN
        PlannerNode(context=context).destroy_node()
        PlannerNode(context=context, namespace='/pair1').destroy_node()
    quiet = capfd.readouterr().err
    assert {n: get_logger_level(n) for n in ('planner', 'pair1')} == before
    PlannerNode(context=context).destroy_node()
    loud = capfd.readouterr().err
    assert '[planner]' in loud and 'planning with' in loud  # the node does log at INFO
    assert '[planner]' not in quiet and '[pair1.planner]' not in quiet
