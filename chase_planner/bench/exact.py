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
Exact pursuit against Shortest Leap, per tick, side by side in one process.

The method benchmark spreads its runs over worker processes, so two methods' ticks are timed
on different CPUs at different moments. Here every contender chases on the same World, from
the same start, after its own copy of the same seeded target, in ONE process: they take turns
every :data:`TURN` ticks until each has captured, given a verdict or reached the tick limit, so
machine drift hits them alike. Per world kind: p50, p99 and max of the planning time of a tick
(CPU time of the planning thread around ``Pursuer.tick``: wall-clock percentiles on a shared
machine count other processes' time slices), each over Shortest Leap's in the same run, and
the mean path over the exact one (``visibility``) on the same seed. Beside them, the floor:
the bulk test of the straight line from the chaser to the target, alone, which every exact
tick makes (:data:`FLOOR`).

The contenders: ``shortest_leap`` (the paper), ``visibility`` (the exact method as it is now:
its World's visibility graph built whole before the chase, as the World builder thread does
it in the nodes, :meth:`VisibilityGraph.build`; that build is timed apart as preprocessing),
``visibility_ondemand`` (the same search on a graph whose edges are made as the search reaches
them, on its own copy of the World) and ``visibility_lazy`` (the lazy visibility graph the
bounded search replaced, kept for this comparison and as the exactness tests' reference). The
first tick of a World pays for what is still made on first use; it is timed too, and reported
apart as ``first tick ms``.
"""

from dataclasses import dataclass
import logging
import math
import platform
import time
import tracemalloc
from typing import Any, Dict, List, Optional, Sequence, Tuple

from chase_planner.bench.report import cell as _f
from chase_planner.bench.worlds import maze_scenario, random_scenario, RandomScenario
from chase_planner.core.avoidance.visibility import PREBUILD_PAIRS, VisibilityGraph
from chase_planner.core.avoidance.visibility_lazy import LazyVisibility
from chase_planner.core.motions import make_motion
from chase_planner.core.pursuit import PlannerConfig, Pursuer
from chase_planner.core.status import Outcome, Status
from chase_planner.core.world import World
from chase_planner.io.maps import load_map, maps_dir
import numpy as np

__all__ = ['CONTENDERS', 'Case', 'ENDS', 'FLOOR', 'cases', 'run_case', 'run_exact_bench',
           'to_markdown', 'TURN']

_LOG = logging.getLogger(__name__)

#: chaser step h, target step a, capture radius eps (as in the method benchmark)
H, A, CAPTURE = 0.5, 0.3, 0.3
#: ticks a contender runs before the next one takes its turn
TURN = 20
#: the contenders, the reference of the time ratios first
CONTENDERS = ('shortest_leap', 'visibility', 'visibility_ondemand', 'visibility_lazy')
#: the row of the floor: one bulk segment test chaser -> target per visibility tick
FLOOR = 'floor: one segment test'
#: the row of the ends' floor: both moving points' edges to every vertex they face, tested in
#: bulk (what a search that needs no lazy end edges, e.g. one over a distance table, pays)
ENDS = 'floor: both ends to all vertices'

_VERDICTS = (Status.CAPTURED, Status.UNREACHABLE)


@dataclass(frozen=True)
class Case:
    """One world kind: how its scenarios are made, the target's motion and the tick limit."""

    name: str
    kind: str               # convex, star, maze or a map name
    count: int
    motion: str = 'random_walk'
    max_ticks: int = 600


def cases(quick: bool = False, tiny: bool = False) -> Tuple[List[Case], int]:
    """Return the world kinds and the seeds per kind of the full, quick or tiny run."""
    if tiny:
        return [Case('random convex 10', 'convex', 10, max_ticks=60),
                Case('maze 3 x 3', 'maze', 3, max_ticks=60)], 1
    full = [Case('random convex 100', 'convex', 100),
            Case('random convex 1000', 'convex', 1000),
            Case('random star 100', 'star', 100),
            Case('maze 10 x 10', 'maze', 10, max_ticks=2000),
            Case('random convex 100, constant velocity', 'convex', 100,
                 motion='constant_velocity'),
            Case('table1_8', 'table1_8', 0)]
    if quick:
        return [c for c in full if c.count <= 100], 1
    return full, 5


def _scenario(case: Case, seed: int) -> RandomScenario:
    if case.kind == 'maze':
        return maze_scenario(case.count, seed)
    if case.kind in ('convex', 'concave', 'star'):
        return random_scenario(case.count, case.kind, seed)
    md = load_map(maps_dir() / f'{case.kind}.geojson')
    sc = md.scenario
    return RandomScenario(tuple(md.polygons()), tuple(sc.chaser), tuple(sc.target), sc.bounds)


def _pursuer(world: World, name: str, start) -> Pursuer:
    method = 'visibility' if name.startswith('visibility') else name
    cfg = PlannerConfig(method=method, chaser_step=H, capture_radius=CAPTURE)
    p = Pursuer(world, cfg, start)
    if name == 'visibility_lazy':
        p.use_avoider(LazyVisibility(world, cfg))
    return p


def run_case(case: Case, seed: int,
             contenders: Sequence[str] = CONTENDERS) -> Dict[str, Dict[str, Any]]:
    """
    Run every contender on one scenario, taking turns; return its times, outcome and path.

    :returns: contender -> ``{'times' (s, per tick), 'outcome', 'ticks', 'distance'}``
    """
    sc = _scenario(case, seed)
    # every contender chases in a World of its own (the same polygons): a World keeps caches
    # of recent query neighbourhoods, and a graph is one per World
    worlds = {name: World(sc.polygons) for name in contenders}
    pre: Dict[str, Any] = {}
    if 'visibility' in contenders:
        t0 = time.thread_time()
        graph = VisibilityGraph.of(worlds['visibility'])
        done = graph.build()
        pre = {'seconds': time.thread_time() - t0, 'complete': done, 'mb': _graph_mb(graph),
               'vertices': graph.n}
    state = {}
    for name in contenders:
        world = worlds[name]
        state[name] = {'p': _pursuer(world, name, sc.chaser),
                       'm': make_motion(case.motion, sc.target, A, world, sc.bounds, seed),
                       'times': [], 'outcome': Outcome.TIMEOUT.value, 'ticks': 0,
                       'distance': 0.0, 'done': False}
    clock = time.thread_time
    floor: List[float] = []
    ends: List[float] = []
    queries: List[Tuple[Any, Any]] = []
    while not all(s['done'] for s in state.values()):
        for name in contenders:
            s = state[name]
            for _ in range(TURN):
                if s['done']:
                    break
                p, m = s['p'], s['m']
                before = p.position
                t0 = clock()
                r = p.tick(m.position)
                s['times'].append(clock() - t0)
                s['ticks'] += 1
                s['distance'] += math.hypot(r.position[0] - before[0],
                                            r.position[1] - before[1])
                if name == 'visibility':
                    queries.append((before, m.position))
                if r.status in _VERDICTS:
                    s['outcome'] = Outcome.of(r.status).value
                    s['done'] = True
                elif s['ticks'] >= case.max_ticks:
                    s['done'] = True
                else:
                    m.set_chaser(r.position)
                    m.step()
    if queries:
        # the floors, timed after the chase (between its ticks they would evict its caches):
        # the one test an exact tick cannot skip (is the straight line to the target free?),
        # and both ends' edges to every vertex they face, each alone
        graph = VisibilityGraph.of(worlds['visibility'])
        for a, b in queries:
            t0 = clock()
            graph.free1(a, b)
            floor.append(clock() - t0)
            t0 = clock()
            graph.connect(a, set())
            graph.connect(b, set())
            ends.append(clock() - t0)
    out = {n: {k: s[k] for k in ('times', 'outcome', 'ticks', 'distance')}
           for n, s in state.items()}
    if floor:
        out[FLOOR] = {'times': floor, 'outcome': '', 'ticks': len(floor), 'distance': 0.0}
        out[ENDS] = {'times': ends, 'outcome': '', 'ticks': len(ends), 'distance': 0.0}
    if pre:
        out['visibility']['pre'] = pre
    return out


def _graph_mb(graph: VisibilityGraph) -> float:
    """Return the megabytes of the arrays a built graph keeps (edges, candidates, vertices)."""
    arrays = [graph.xy, graph.prev, graph.next, graph._ua, graph._ub]
    for part in (graph.edges, graph.candidates, graph._csr):
        if part is not None:
            arrays.extend(part)
    arrays.append(graph._blocker)
    return sum(a.nbytes for a in arrays) / 1e6


def run_updates(count: int, changes: int = 6, seed: int = 0) -> Dict[str, Any]:
    """
    Time a whole build of a random convex world's graph and its one-polygon updates.

    The graph is built whole whatever its size (no :data:`PREBUILD_PAIRS` limit); then, in
    turn, one polygon is added (a new random one) or removed, the World is built anew (as the
    World builder does; timed apart) and the graph is made from the last one
    (:meth:`VisibilityGraph.updated`); each update is checked against a fresh build's edge
    count. CPU time of this thread.

    :returns: ``{'count', 'vertices', 'candidates', 'edges', 'build_s', 'mb', 'peak_mb',
        'world_ms', 'update_ms' (list), 'same' (all updates equal a fresh build)}``
    """
    clock = time.thread_time
    sc = random_scenario(count, 'convex', seed)
    polys = list(sc.polygons)
    world = World(polys)
    tracemalloc.start()
    t0 = clock()
    graph = VisibilityGraph(world)
    graph.build(max_pairs=math.inf)
    build_s = clock() - t0
    peak_mb = tracemalloc.get_traced_memory()[1] / 1e6
    tracemalloc.stop()
    extra = random_scenario(changes, 'convex', seed + 1).polygons
    world_ms, update_ms, same = [], [], True
    for k in range(changes):
        if k % 2 == 0:
            polys.append(extra[k])
        else:
            polys.pop(len(polys) // 3)
        t0 = clock()
        nxt = World(polys)
        world_ms.append((clock() - t0) * 1e3)
        t0 = clock()
        graph = VisibilityGraph.updated(graph, nxt, max_pairs=math.inf)
        update_ms.append((clock() - t0) * 1e3)
        if k == changes - 1:
            fresh = VisibilityGraph(nxt)
            fresh.build(max_pairs=math.inf)
            same = len(fresh.edges[0]) == len(graph.edges[0]) and bool(np.allclose(
                np.sort(fresh.edges[2]), np.sort(graph.edges[2]), rtol=1e-12, atol=0.0))
        world = nxt
    return {'count': count, 'vertices': graph.n, 'candidates': len(graph.candidates[0]),
            'edges': len(graph.edges[0]), 'build_s': build_s, 'mb': _graph_mb(graph),
            'peak_mb': peak_mb, 'world_ms': world_ms, 'update_ms': update_ms, 'same': same}


def _pct(v: np.ndarray, q: float) -> float:
    return float(np.percentile(v, q)) if len(v) else math.nan


def run_exact_bench(quick: bool = False, tiny: bool = False,
                    contenders: Sequence[str] = CONTENDERS,
                    command: Optional[str] = None) -> Dict[str, Any]:
    """
    Run every world kind; return per kind and contender the tick statistics and ratios.

    :param command: the command line the report names (default ``chase bench --exact``).
    :returns: ``{'rows', 'seeds', 'seconds', 'machine', 'turn', 'command'}``; a row per (kind,
        contender) with ``p50``, ``p99``, ``max``, ``first`` (ms), the ratios of p50 and p99
        to Shortest Leap's, captures, median ticks and the path over ``visibility``'s.
    """
    t0 = time.perf_counter()
    kinds, seeds = cases(quick, tiny)
    rows = []
    for case in kinds:
        _LOG.info('exact: %s', case.name)
        runs = [run_case(case, s, contenders) for s in range(seeds)]
        stat = {}
        names = list(contenders) + ([FLOOR, ENDS] if 'visibility' in contenders else [])
        for name in names:
            times = np.concatenate([np.asarray(r[name]['times'][1:]) for r in runs]) * 1e3
            first = max(r[name]['times'][0] for r in runs) * 1e3
            ratio = [r[name]['distance'] / r['visibility']['distance'] for r in runs
                     if 'visibility' in r and r['visibility']['distance'] > 0
                     and r[name]['outcome'] == r['visibility']['outcome']
                     == Outcome.CAPTURED.value]
            stat[name] = {'p50': _pct(times, 50), 'p99': _pct(times, 99),
                          'max': float(times.max()) if len(times) else math.nan,
                          'first': first,
                          'ticks': int(np.median([r[name]['ticks'] for r in runs])),
                          'captured': sum(r[name]['outcome'] == Outcome.CAPTURED.value
                                          for r in runs),
                          'runs': len(runs),
                          'path': float(np.mean(ratio)) if ratio else math.nan}
            pres = [r[name]['pre'] for r in runs if 'pre' in r[name]]
            if pres:
                stat[name].update(pre_ms=max(p['seconds'] for p in pres) * 1e3,
                                  pre_mb=max(p['mb'] for p in pres),
                                  built=sum(p['complete'] for p in pres),
                                  vertices=max(p['vertices'] for p in pres))
        ref = stat[contenders[0]]
        for name in names:
            s = stat[name]
            rows.append(dict(s, world=case.name, method=name,
                             r50=s['p50'] / ref['p50'], r99=s['p99'] / ref['p99']))
    sizes = (10,) if tiny else (100,) if quick else (100, 1000)
    updates = []
    for count in sizes:
        _LOG.info('exact: graph build and updates, %d convex polygons', count)
        updates.append(run_updates(count))
    return {'rows': rows, 'updates': updates, 'seeds': seeds,
            'seconds': time.perf_counter() - t0,
            'machine': f'{platform.machine()}, Python {platform.python_version()}',
            'turn': TURN, 'command': command or 'chase bench --exact'}


def to_markdown(result: Dict[str, Any]) -> str:
    """Return the report section of a :func:`run_exact_bench` result."""
    lines = ['## Exact pursuit: visibility against Shortest Leap, per tick, side by side', '',
             f'Command: `{result.get("command", "chase bench --exact")}`; '
             f'{result["seconds"]:.0f} s on {result["machine"]}; {result["seeds"]} seed(s) per '
             f'world, one process, the contenders taking turns every {result["turn"]} ticks '
             f'(h = {H} m, a = {A} m, eps = {CAPTURE} m). Tick times are CPU time of the '
             'planning thread (`time.thread_time` around `Pursuer.tick`): on a shared machine '
             "wall-clock percentiles count other processes' time slices. They exclude the "
             "first tick of each run (it builds the World's structures), shown apart as the "
             "worst first tick. ratio = over shortest_leap's in the same run; path = chaser "
             "distance over visibility's (captured runs). `visibility` searches its World's "
             'graph built whole before the chase (preprocessing, below); '
             '`visibility_ondemand` is the same search with the edges made as it reaches them '
             '(the method before the prebuilt graph); `visibility_lazy` is the lazy graph '
             f'before the bounded search. "{FLOOR}" is the bulk test of the straight line '
             f'chaser -> target alone, which every exact tick makes; "{ENDS}" the bulk test '
             'of the edges from the chaser and from the target to every vertex tangent to '
             'them, alone.', '',
             '| world | method | tick ms p50 | p99 | max | p50 ratio | p99 ratio | first tick '
             'ms | captured | ticks median | path |',
             '|---|---|---|---|---|---|---|---|---|---|---|']
    for r in result['rows']:
        floor = r['method'] in (FLOOR, ENDS)
        runs = '-' if floor else f'{r["captured"]}/{r["runs"]}'
        ticks = '-' if floor else r['ticks']
        lines.append(f'| {r["world"]} | {r["method"]} | {_f(r["p50"], ".3f")} | '
                     f'{_f(r["p99"], ".3f")} | {_f(r["max"], ".2f")} | {_f(r["r50"], ".2f")}x '
                     f'| {_f(r["r99"], ".2f")}x | {_f(r["first"], ".1f")} | {runs} | {ticks} | '
                     f'{_f(r["path"], ".3f")} |')
    lines += _pre_lines(result['rows'])
    lines += _update_lines(result.get('updates', []))
    lines += _summary_lines(result['rows'])
    return '\n'.join(lines)


def _pre_lines(rows: List[Dict[str, Any]]) -> List[str]:
    """Return the preprocessing table: the build of each World's graph (worst seed)."""
    built = [r for r in rows if 'pre_ms' in r]
    if not built:
        return []
    out = ['', '### Preprocessing: the whole visibility graph, before the chase', '',
           'CPU time and the arrays kept by `VisibilityGraph.build` (worst seed); a graph '
           f'with more than {PREBUILD_PAIRS:,} candidate edges stays on demand (built 0/n).',
           '', '| world | vertices | build ms | graph MB | built |', '|---|---|---|---|---|']
    for r in built:
        out.append(f'| {r["world"]} | {r["vertices"]} | {_f(r["pre_ms"], ".1f")} | '
                   f'{_f(r["pre_mb"], ".1f")} | {r["built"]}/{r["runs"]} |')
    return out


def _update_lines(updates: List[Dict[str, Any]]) -> List[str]:
    """Return the table of whole builds and one-polygon updates (:func:`run_updates`)."""
    if not updates:
        return []
    out = ['', '### The whole graph at any size, and one polygon added or removed', '',
           'Random convex worlds, seed 0, the graph built whole without the candidate limit '
           '(CPU time; peak = tracemalloc peak of the build; graph MB = the arrays kept). Then '
           'one polygon added, one removed, in turn: the new World (as the World builder '
           'makes it) and the graph updated from the last one (`VisibilityGraph.updated`); '
           'median and max of the updates; "= fresh" compares the last update with a fresh '
           'build. Goals (issue): build <= 1 s and <= 200 MB, update <= 10 ms at 1,000 '
           'polygons.', '',
           '| polygons | vertices | candidates | edges | build s | peak MB | graph MB | World '
           'ms (median) | update ms median | update ms max | = fresh |',
           '|---|---|---|---|---|---|---|---|---|---|---|']
    for u in updates:
        out.append(f'| {u["count"]:,} | {u["vertices"]:,} | {u["candidates"]:,} | '
                   f'{u["edges"]:,} | {u["build_s"]:.2f} | {u["peak_mb"]:.0f} | '
                   f'{u["mb"]:.0f} | {float(np.median(u["world_ms"])):.1f} | '
                   f'{float(np.median(u["update_ms"])):.1f} | {max(u["update_ms"]):.1f} | '
                   f'{"yes" if u["same"] else "**no**"} |')
    return out


def _summary_lines(rows: List[Dict[str, Any]]) -> List[str]:
    """Return the before / after table and the goals (docs/design.md section 20), from the rows."""
    by = {(r['world'], r['method']): r for r in rows}
    worlds = list(dict.fromkeys(r['world'] for r in rows))
    olds = ('visibility_lazy', 'visibility_ondemand')
    if not all((w, m) in by for w in worlds for m in ('visibility',) + olds):
        return []
    out = ['', '### Before (`visibility_lazy`, `visibility_ondemand`) and after (`visibility`), '
           'and the goals', '',
           'Goals (docs/design.md section 20): p50 <= 1.0x and p99 <= 2x Shortest Leap on '
           'every world, paths exact (path = 1.000). Ratios in parentheses are over Shortest '
           "Leap's in the same run.", '',
           '| world | p50 lazy | p50 on demand | p50 now | p99 lazy | p99 on demand | p99 now '
           '| p50 <= 1.0x SL | p99 <= 2x SL |', '|---|---|---|---|---|---|---|---|---|']
    for w in worlds:
        new = by[(w, 'visibility')]
        met50 = 'yes' if new['r50'] <= 1.0 else '**no**'
        met99 = 'yes' if new['r99'] <= 2.0 else '**no**'
        cells = [f'{_f(by[(w, m)][q], ".3f")} ms ({_f(by[(w, m)]["r" + q[1:]], ".2f")}x)'
                 for q in ('p50', 'p99') for m in olds + ('visibility',)]
        out.append(f'| {w} | ' + ' | '.join(cells) + f' | {met50} | {met99} |')
    return out
