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

"""``chase bench`` report: re-running one part replaces its section and keeps the others."""

import argparse
import sys
import types

from chase_planner.commands import bench


def fake_part(monkeypatch, name, text):
    mod = types.ModuleType(name)
    mod.run = lambda quick: {'text': text, 'quick': quick}
    mod.to_markdown = lambda r: f'## {name}\n\n{r["text"]} quick={r["quick"]}\n'
    monkeypatch.setitem(sys.modules, name, mod)
    return (name, 'run', 'to_markdown')


def args(out, **parts):
    ns = argparse.Namespace(quick=False, out=str(out))
    for p in bench.PARTS:
        setattr(ns, p, parts.get(p, False))
    return ns


def test_one_part_rerun_keeps_the_other_sections(monkeypatch, tmp_path):
    out = tmp_path / 'b.md'
    monkeypatch.setattr(bench, 'PARTS', {'core': fake_part(monkeypatch, 'fake_core', 'c1'),
                                         'nodes': fake_part(monkeypatch, 'fake_nodes', 'n1')})
    assert bench.run(args(out)) == 0
    first = out.read_text()
    assert 'c1' in first and 'n1' in first and first.index('c1') < first.index('n1')
    monkeypatch.setattr(bench, 'PARTS', {'core': fake_part(monkeypatch, 'fake_core', 'c2'),
                                         'nodes': fake_part(monkeypatch, 'fake_nodes', 'n2')})
    assert bench.run(args(out, nodes=True)) == 0
    second = out.read_text()
    assert 'c1' in second and 'n2' in second and 'n1' not in second
    assert second.count('## fake_core') == 1 and second.count('## fake_nodes') == 1
    assert second.startswith('# Benchmarks')
