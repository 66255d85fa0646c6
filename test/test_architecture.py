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

"""The import graph: no cycle, arrows from core to io to ros / commands, one vocabulary."""

import ast
from pathlib import Path
from typing import Dict, Iterator, List, Set

from chase_planner.core import params
from chase_planner.core.avoidance import METHODS
from chase_planner.core.status import Status
import pytest

PKG = Path(__file__).resolve().parent.parent / 'chase_planner'

#: layer -> the layers its modules may import (the package's own modules only)
ALLOWED = {
    'errors': set(),
    'core': {'core', 'errors'},
    'io': {'core', 'io', 'errors'},
    'plotting': {'core', 'io', 'errors'},
    'ros': {'core', 'io', 'ros', 'errors'},
    'bench': {'core', 'io', 'ros', 'bench', 'errors', 'plotting'},
    'commands': {'core', 'io', 'ros', 'bench', 'commands', 'errors', 'plotting'},
    'cli': {'commands', 'errors'},
    '': {'errors'},
}
#: third-party modules the pure core must never import
NOT_IN_CORE = ('rclpy', 'rosbags', 'mcap', 'matplotlib', 'geometry_msgs', 'std_msgs')


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix('').parts)
    if parts[-1] == '__init__':
        parts.pop()
    return '.'.join(parts)


MODULES: Dict[str, Path] = {module_name(p): p for p in sorted(PKG.rglob('*.py'))}


def imported(tree: ast.AST, here: str) -> Iterator[str]:
    """Yield every module an AST imports, at any depth (function-level imports too)."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ''
            if node.level:
                up = here.split('.')[:len(here.split('.')) - node.level + (
                    1 if MODULES[here].name == '__init__.py' else 0)]
                base = '.'.join(up + ([base] if base else []))
            yield base
            for a in node.names:        # ``from pkg import module``
                if f'{base}.{a.name}' in MODULES:
                    yield f'{base}.{a.name}'


def graph(modules: Dict[str, Path]) -> Dict[str, Set[str]]:
    out: Dict[str, Set[str]] = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text(encoding='utf-8'))
        out[name] = {m for m in imported(tree, name) if m in modules and m != name}
    return out


def cycles(g: Dict[str, Set[str]]) -> List[List[str]]:
    """Return the strongly connected components with more than one module (Tarjan)."""
    index: Dict[str, int] = {}
    low: Dict[str, int] = {}
    stack: List[str] = []
    on: Set[str] = set()
    found: List[List[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(g[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return found


GRAPH = graph(MODULES)


def layer(module: str) -> str:
    parts = module.split('.')
    return parts[1] if len(parts) > 1 else ''


def test_cycle_finder_finds_a_cycle():
    """The checker itself: a two-module cycle and a package-init cycle are found."""
    assert cycles({'a': {'b'}, 'b': {'a'}, 'c': {'a'}}) == [['a', 'b']]
    assert cycles({'p': {'p.m'}, 'p.m': {'q'}, 'q': {'p'}}) == [['p', 'p.m', 'q']]
    assert cycles({'a': {'b'}, 'b': set()}) == []


def test_no_import_cycle():
    assert cycles(GRAPH) == []


def test_the_graph_sees_function_level_and_package_imports():
    g = GRAPH
    assert 'chase_planner.core.params' in g['chase_planner.core.pursuit']
    assert 'chase_planner.core.avoidance.base' in g['chase_planner.core.avoidance.bug']
    assert 'chase_planner.core.avoidance.shortest_leap' in g['chase_planner.core.avoidance']


@pytest.mark.parametrize('module', sorted(MODULES))
def test_arrows_run_one_way(module):
    """Core imports only core; io only core and io; ros never commands; nothing imports cli."""
    deps = GRAPH[module]
    bad = sorted(d for d in deps if layer(d) not in ALLOWED[layer(module)] | {layer(module)})
    assert bad == [], f'{module} imports {bad}'


@pytest.mark.parametrize('module', sorted(m for m in MODULES if layer(m) == 'core'))
def test_core_is_pure(module):
    tree = ast.parse(MODULES[module].read_text(encoding='utf-8'))
    bad = sorted({m for m in imported(tree, module) if m.split('.')[0] in NOT_IN_CORE})
    assert bad == [], f'{module} imports {bad}'


def test_one_status_vocabulary():
    """The status words exist once, as the Status enum; no module spells them as literals."""
    words = {s.value for s in Status}
    assert words == {'IDLE', 'CHASING', 'AVOIDING', 'CAPTURED', 'UNREACHABLE', 'TARGET_LOST',
                     'WAITING_FOR_MAP'}
    offenders = []
    for name, path in MODULES.items():
        if name == 'chase_planner.core.status':
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
            if isinstance(node, ast.Constant) and node.value in words:
                offenders.append(f'{name}:{node.lineno} {node.value!r}')
    assert offenders == []


def test_one_method_vocabulary():
    """Every method name has exactly one Avoider class, and the parameter's choices agree."""
    assert set(METHODS) == set(params.Method)
    assert all(cls.name is m for m, cls in METHODS.items())
    assert params.METHOD.choices == tuple(m.value for m in params.Method)
