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
The method comparison benchmark: every method on the same worlds, seeds and ticks.

Scenario suite: every metric map in ``config/maps/`` (its scenario member gives the chaser,
target and target bounds; the enclosure also without the reachability guard, so that the methods'
own verdicts are measured; a geographic map, kilometres wide, is the geo benchmark's) and seeded
random worlds (:mod:`chase_planner.bench.worlds`), convex and
concave, 10 to 1,000 overlapping obstacles. Every scenario runs with the same seeds for every
method; the target walks the paper's random walk (eqs. 1-2).

Per method and scenario: capture rate, ticks to capture (median, p90), chaser path length over
``visibility``'s on the same seed, unreachability verdicts (correct / wrong / missed), planning
time per tick (p50, p99, mean) and peak traced memory of one run. Runs are spread over worker
processes; times are per tick, measured by :func:`chase_planner.core.sim.run_sim`.

A run that a method cannot do (it refuses the world with a ValueError or a package error, such
as ``dstar_lite``'s grid limit, or the run takes longer than :data:`RUN_SECONDS`) is a row of
outcome :data:`NOT_RUN` that keeps the reason: the report counts and lists such runs and leaves
them out of the statistics. Any other exception is a bug and fails the part.
"""

from dataclasses import dataclass, field
import logging
import math
import os
from pathlib import Path
import platform
import sys
import time
import tracemalloc
from typing import Any, Dict, List, Optional, Sequence, Tuple

from chase_planner.bench.pool import run_pool
from chase_planner.bench.report import cell as _f
from chase_planner.bench.worlds import enclosed_scenario, random_scenario
from chase_planner.core.pursuit import PlannerConfig
from chase_planner.core.sim import run_sim
from chase_planner.core.status import Outcome
from chase_planner.core.target import make_motion
from chase_planner.core.world import World
from chase_planner.errors import ChaseError
from chase_planner.io.maps import load_map, maps_dir
import numpy as np

__all__ = ['A', 'CAPTURE', 'COUNTS_FULL', 'COUNTS_QUICK', 'FIGURES', 'GRID', 'H', 'Job',
           'METHODS', 'NOT_RUN', 'PAPER_TABLE1', 'Row', 'RUN_SECONDS', 'SEEDS_FULL',
           'SEEDS_QUICK', 'aggregate', 'main', 'run_job', 'run_methods_bench', 'suite',
           'to_markdown']

_LOG = logging.getLogger(__name__)

#: the methods compared, the paper's two first
METHODS = ('shortest_leap', 'iterative_recovery', 'bug0', 'bug1', 'bug2', 'visibility',
           'dstar_lite')
#: chaser step h, target step a, capture radius eps (metres per tick / metres)
H, A, CAPTURE = 0.5, 0.3, 0.3
#: D* Lite's grid resolution, metres (fine enough to capture: see the capture rates)
GRID = 0.25
#: the paper's Table 1, milliseconds: obstacles -> (Shortest Leap, Iterative Recovery)
PAPER_TABLE1 = {1: (210, 189), 2: (249, 294), 3: (324, 351), 4: (506, 513), 5: (667, 778),
                6: (1220, 1061), 7: (1420, 1568), 8: (1951, 2027)}
COUNTS_FULL = (10, 30, 100, 300, 1000)
COUNTS_QUICK = (10, 100)
COUNTS_TINY = (10,)
#: the maps of the tiny suite (with the enclosure: its run without the guard)
TINY_MAPS = ('table1_1', 'enclosure')
#: seeds per scenario
SEEDS_FULL = 30
SEEDS_QUICK = 2
#: default file name prefix of the figures (the committed ones in docs/ are named so)
FIGURES = 'bench_methods_'
#: the outcome of a run that a method could not do (the row's ``error`` says why)
NOT_RUN = 'not run'
#: the most wall-clock seconds of one run (a method that takes longer is stopped: not run)
RUN_SECONDS = 120.0


class _TooLong(Exception):
    """A run went over its wall-clock limit."""


class _Deadline:
    """The per-tick clock of :func:`run_sim` that stops a run over its wall-clock limit."""

    def __init__(self, seconds: float) -> None:
        self.seconds = seconds
        self.end = time.perf_counter() + seconds

    def __call__(self) -> float:
        now = time.perf_counter()
        if now > self.end:
            raise _TooLong(f'stopped after the limit of {self.seconds:g} s of wall-clock time '
                           'per run')
        return now


@dataclass(frozen=True)
class Job:
    """One seed of one scenario, run for every method on the same World."""

    scenario: str
    seed: int
    map_path: Optional[str] = None
    count: int = 0
    kind: str = ''
    guard: bool = True
    max_ticks: int = 600
    memory: bool = False
    methods: Tuple[str, ...] = METHODS
    #: the most wall-clock seconds of one run
    run_seconds: float = RUN_SECONDS


@dataclass
class Row:
    """One run: a method on one seed of one scenario."""

    scenario: str
    seed: int
    method: str
    outcome: str
    ticks: int
    distance: float
    reachable: bool
    obstacles: int
    times: np.ndarray = field(repr=False)
    peak_mb: Optional[float] = None
    #: why the run was not done (outcome :data:`NOT_RUN`), '' for a run that was
    error: str = ''


def _load(job: Job):
    if job.map_path is not None:
        md = load_map(job.map_path)
        sc = md.scenario
        polys = md.polygons()
        return polys, tuple(sc.chaser), tuple(sc.target), sc.bounds
    if job.kind == 'enclosed':
        rs = enclosed_scenario(job.count, job.seed)
    else:
        rs = random_scenario(job.count, job.kind, job.seed)
    return list(rs.polygons), rs.chaser, rs.target, rs.bounds


def _config(method: str, guard: bool) -> PlannerConfig:
    return PlannerConfig(method=method, chaser_step=H, capture_radius=CAPTURE,
                         reachability_guard=guard, grid_resolution=GRID)


def _why(exc: BaseException) -> str:
    """Return a one-line reason for a run that was not done."""
    text = ' '.join(str(exc).split()) or 'no message'
    return text if isinstance(exc, _TooLong) else f'{type(exc).__name__}: {text}'


def not_run(job: Job, method: str, why: str, obstacles: int = 0) -> Row:
    """Return the row of a run of ``method`` on ``job`` that was not done, and why."""
    return Row(job.scenario, job.seed, method, NOT_RUN, 0, math.nan, True, obstacles,
               np.zeros(0), error=why)


#: what a method may raise to refuse a world (a usage limit): a row, not a failed part
_REFUSALS = (ValueError, ChaseError, _TooLong)


def run_job(job: Job) -> List[Row]:
    """
    Run every method of ``job`` on its World; return one row per method.

    A method that refuses the world (ValueError, a package error) or goes over the job's
    wall-clock limit gives a :data:`NOT_RUN` row with the reason; so does every method when the
    world itself cannot be made.
    """
    try:
        polys, chaser, target, bounds = _load(job)
        world = World(polys)
        reachable = world.same_region(chaser, target)
    except (*_REFUSALS, RuntimeError) as exc:  # a world the generator could not make
        why = f'no world: {_why(exc)}'
        return [not_run(job, m, why) for m in job.methods]
    rows = []
    for method in job.methods:
        try:
            # robot radius 0: the target sees the same obstacles as the chaser
            motion = make_motion('random_walk', target, A, world, bounds, job.seed)
            res = run_sim(world, _config(method, job.guard), chaser, motion, job.max_ticks,
                          clock=_Deadline(job.run_seconds))
        except _REFUSALS as exc:
            rows.append(not_run(job, method, _why(exc), len(polys)))
            continue
        s = res.summary()
        rows.append(Row(job.scenario, job.seed, method, res.outcome, res.ticks,
                        float(s['chaser_distance']), reachable, len(polys),
                        np.asarray(res.tick_seconds, dtype=np.float64)))
    if job.memory:
        for row in rows:
            if row.outcome == NOT_RUN:
                continue
            fresh = World(polys)  # caches (graph, grid) are built inside the traced run
            motion = make_motion('random_walk', target, A, fresh, bounds, job.seed)
            tracemalloc.start()
            try:
                run_sim(fresh, _config(row.method, job.guard), chaser, motion, job.max_ticks)
                row.peak_mb = tracemalloc.get_traced_memory()[1] / 2**20
            finally:
                tracemalloc.stop()
    return rows


def _metric(path: Path) -> bool:
    """Return True for a map in metres (a geographic map is the geo benchmark's)."""
    return load_map(path).geo is None


def suite(quick: bool, tiny: bool = False) -> List[Job]:
    """
    Return the jobs of the full, the quick or the tiny scenario set.

    The quick and tiny ones trace no memory; the tiny one (a smoke test) is one seed of a few
    maps and of the smallest random worlds.
    """
    quick = quick or tiny
    seeds = range(1 if tiny else SEEDS_QUICK if quick else SEEDS_FULL)
    jobs: List[Job] = []
    maps = [p for p in sorted(maps_dir().glob('*.geojson')) if _metric(p)]
    for path in maps:
        name = path.stem
        if quick and name.startswith('table1_') and name not in ('table1_1', 'table1_8'):
            continue
        if tiny and name not in TINY_MAPS:
            continue
        for s in seeds:
            jobs.append(Job(name, s, map_path=str(path), memory=(s == 0 and not quick)))
        if name == 'enclosure':
            for s in seeds:
                jobs.append(Job('enclosure (no guard)', s, map_path=str(path), guard=False,
                                max_ticks=300, memory=False))
    for s in seeds:
        jobs.append(Job('enclosed target 30 (no guard)', s, count=30, kind='enclosed',
                        guard=False, max_ticks=300))
    for count in (COUNTS_TINY if tiny else COUNTS_QUICK if quick else COUNTS_FULL):
        for kind in ('convex', 'concave'):
            for s in seeds:
                jobs.append(Job(f'random {kind} {count}', s, count=count, kind=kind,
                                memory=(s == 0 and not quick)))
    return jobs


# --- statistics ------------------------------------------------------------------------------

def _pct(values: Sequence[float], q: float) -> float:
    return float(np.percentile(values, q)) if len(values) else math.nan


def aggregate(rows: List[Row]) -> Dict[str, Any]:
    """Return per (scenario, method) statistics and the cross-method summaries."""
    ref = {(r.scenario, r.seed): r for r in rows if r.method == 'visibility'}
    by: Dict[Tuple[str, str], List[Row]] = {}
    for r in rows:
        by.setdefault((r.scenario, r.method), []).append(r)
    stats: Dict[str, Dict[str, Any]] = {}
    for (scen, method), every in sorted(by.items()):
        rs = [r for r in every if r.outcome != NOT_RUN]  # the statistics are of done runs
        cap = [r for r in rs if r.outcome == Outcome.CAPTURED]
        ratios = []
        for r in cap:
            v = ref.get((scen, r.seed))
            if v is not None and v.outcome == Outcome.CAPTURED and v.distance > 0:
                ratios.append(r.distance / v.distance)
        times = np.concatenate([r.times for r in rs]) * 1e3 if rs else np.zeros(0)
        unreach = [r for r in rs if not r.reachable]
        reach = [r for r in rs if r.reachable]
        peaks = [r.peak_mb for r in rs if r.peak_mb is not None]
        stats.setdefault(scen, {})[method] = {
            'runs': len(rs), 'captured': len(cap),
            'capture_rate': len(cap) / len(rs) if rs else math.nan,
            'ticks_median': _pct([r.ticks for r in cap], 50),
            'ticks_p90': _pct([r.ticks for r in cap], 90),
            'path_ratio_median': _pct(ratios, 50), 'path_ratio_p90': _pct(ratios, 90),
            'verdicts_correct': sum(r.outcome == Outcome.UNREACHABLE for r in unreach),
            'verdicts_missed': sum(r.outcome != Outcome.UNREACHABLE for r in unreach),
            'verdicts_wrong': sum(r.outcome == Outcome.UNREACHABLE for r in reach),
            'unreachable_runs': len(unreach), 'reachable_runs': len(reach),
            'verdict_ticks_median': _pct([r.ticks for r in unreach
                                          if r.outcome == Outcome.UNREACHABLE], 50),
            'timeouts': sum(r.outcome == Outcome.TIMEOUT for r in rs),
            'tick_ms_p50': _pct(times, 50), 'tick_ms_p99': _pct(times, 99),
            'tick_ms_mean': float(times.mean()) if len(times) else math.nan,
            'run_ms_median': _pct([float(r.times.sum()) * 1e3 for r in rs], 50),
            'peak_mb': max(peaks) if peaks else math.nan,
            'obstacles': max(r.obstacles for r in every),
            'not_run': len(every) - len(rs),
            'not_run_why': sorted({r.error for r in every if r.outcome == NOT_RUN}),
        }
    return stats


def _ratio(a: float, b: float) -> float:
    """Return a / b, NaN when b is 0 or either is NaN (a part with runs not done)."""
    return a / b if b and not (math.isnan(a) or math.isnan(b)) else math.nan


def _goals(stats: Dict[str, Dict[str, Any]]) -> List[Dict[str, Any]]:
    goals = []
    for kind in ('convex', 'concave'):
        scen = f'random {kind} 100'
        if scen not in stats:
            continue
        s = stats[scen]
        if 'visibility' not in s or 'shortest_leap' not in s:
            continue
        for q in ('tick_ms_p50', 'tick_ms_mean', 'tick_ms_p99'):
            ratio = _ratio(s['visibility'][q], s['shortest_leap'][q])
            goals.append({'goal': f'visibility <= 3x shortest_leap per tick, {scen}, {q[8:]}',
                          'measured': f'{ratio:.2f}x', 'met': ratio <= 3.0})
    worst: Dict[str, Tuple[float, str]] = {}
    for scen, s in stats.items():
        d = s.get('dstar_lite')
        if d is None or not d['captured'] or d['capture_rate'] < 0.9:
            continue
        for m, v in s.items():
            if m == 'dstar_lite' or not v['tick_ms_mean'] > 0:
                continue
            ratio = d['tick_ms_mean'] / v['tick_ms_mean']
            if m not in worst or ratio < worst[m][0]:
                worst[m] = (ratio, scen)
    for m in METHODS:
        if m in worst:
            ratio, scen = worst[m]
            goals.append({'goal': f'{m} >= 100x cheaper per tick (mean) than dstar_lite '
                                  f'(grid {GRID} m) in every scenario it captures in',
                          'measured': f'{ratio:.1f}x at worst ({scen})', 'met': ratio >= 100})
    return goals


# --- report ----------------------------------------------------------------------------------


def _plots(stats: Dict[str, Dict[str, Any]], rows: List[Row], out_dir: Path,
           prefix: str = FIGURES) -> List[str]:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    names = []
    fig, ax = plt.subplots(figsize=(8, 4.5))
    data = [[r.ticks for r in rows if r.method == m and r.outcome == Outcome.CAPTURED
             and r.scenario.startswith('random')] for m in METHODS]
    ax.boxplot([d if d else [np.nan] for d in data], showfliers=False)
    ax.set_xticks(range(1, len(METHODS) + 1), METHODS, rotation=20)
    ax.set_ylabel('ticks to capture (captured runs)')
    ax.set_title('Ticks to capture, random worlds (all counts and kinds)')
    fig.tight_layout()
    p = out_dir / f'{prefix}ticks.png'
    fig.savefig(p, dpi=110)
    plt.close(fig)
    names.append(p.name)
    fig, ax = plt.subplots(figsize=(7, 5))
    counts = sorted({v['obstacles'] for k, s in stats.items() if k.startswith('random')
                     for v in s.values()})
    for m in METHODS:
        ys = []
        for c in counts:
            vals = [s[m]['tick_ms_mean'] for k, s in stats.items()
                    if k.startswith('random') and m in s and s[m]['obstacles'] == c]
            ys.append(float(np.mean(vals)) if vals else np.nan)
        ax.plot(counts, ys, marker='o', label=m)
    if counts:   # a suite without random worlds (a test's own) has no line to scale
        ax.set_xscale('log')
        ax.set_yscale('log')
    ax.set_xlabel('obstacles (before the union)')
    ax.set_ylabel('planning time per tick, mean (ms)')
    ax.set_title('Time per tick against obstacle count (random worlds)')
    ax.grid(True, which='both', alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    p = out_dir / f'{prefix}time_vs_obstacles.png'
    fig.savefig(p, dpi=110)
    plt.close(fig)
    names.append(p.name)
    return names


def _findings(stats: Dict[str, Dict[str, Any]]) -> List[str]:
    """Return the report's reading of the numbers: the paper's claims against the reference."""
    out = []
    rnd = [k for k in stats if k.startswith('random')]
    maps = [k for k in stats if not k.startswith('random') and 'no guard' not in k]
    for m in ('shortest_leap', 'iterative_recovery'):
        for label, keys in (('random worlds', rnd), ('maps', maps)):
            ratios = [stats[k][m]['path_ratio_median'] for k in keys if m in stats[k]]
            ticks = [stats[k][m]['ticks_median'] / stats[k]['visibility']['ticks_median']
                     for k in keys if m in stats[k] and stats[k][m]['captured']
                     and 'visibility' in stats[k] and stats[k]['visibility']['captured']]
            ratios = [r for r in ratios if not math.isnan(r)]
            if not ratios:
                continue
            worst = max((k for k in keys if m in stats[k]),
                        key=lambda k: -1 if math.isnan(stats[k][m]['path_ratio_median'])
                        else stats[k][m]['path_ratio_median'])
            cap = [stats[k][m]['capture_rate'] for k in keys
                   if m in stats[k] and stats[k][m]['reachable_runs']]
            med = float(np.median(ticks)) if ticks else math.nan
            out.append(f'- **{m}**, {label}: path / visibility median of scenario medians '
                       f'{np.median(ratios):.3f} (worst {worst}: '
                       f'{stats[worst][m]["path_ratio_median"]:.3f}); ticks / visibility\'s '
                       f'{_f(med)} (max {_f(max(ticks, default=math.nan))}); lowest capture '
                       f'rate where reachable {_f(min(cap, default=math.nan))}.')
    for name in sorted(k for k in stats if 'no guard' in k):
        ng = stats[name]
        said = [m for m in METHODS if m in ng and ng[m]['runs']
                and ng[m]['verdicts_correct'] == ng[m]['runs']]
        never = [m for m in METHODS if m in ng and ng[m]['runs']
                 and ng[m]['verdicts_correct'] == 0]
        ticks = ', '.join(f'{m} {ng[m]["verdict_ticks_median"]:.0f}' for m in said)
        out.append(f'- Unreachable target, reachability guard off ({name}): a verdict in every '
                   f'run from {", ".join(said) or "none"} (median tick of the verdict: {ticks});'
                   f' never from {", ".join(never) or "none"} (they go on until the tick '
                   'limit, as the paper says of Shortest Leap).')
    wrong = [(k, m) for k, s in stats.items() for m, v in s.items() if v['verdicts_wrong']]
    out.append('- Wrong "unreachable" verdicts on reachable targets: '
               + (', '.join(f'{m} on {k} ({stats[k][m]["verdicts_wrong"]})' for k, m in wrong)
                  if wrong else 'none') + '.')
    return out


def _goal_lines(goals: List[Dict[str, Any]]) -> List[str]:
    lines = ['### Goals', '', '| goal | measured | met |', '|---|---|---|']
    for g in goals:
        lines.append(f'| {g["goal"]} | {g["measured"]} | {"yes" if g["met"] else "**no**"} |')
    return lines


def _overall_lines(stats: Dict[str, Dict[str, Any]]) -> List[str]:
    lines = ['### Overall (random worlds)', '',
             '| method | capture rate | ticks median | path / visibility median | '
             'tick ms p50 | tick ms p99 | timeouts |', '|---|---|---|---|---|---|---|']
    for m in METHODS:
        ss = [s[m] for k, s in stats.items() if k.startswith('random') and m in s]
        if not ss:
            continue
        runs = sum(s['runs'] for s in ss)
        cap = sum(s['captured'] for s in ss)
        lines.append(f'| {m} | {_f(_ratio(cap, runs))} | '
                     f'{_f(float(np.nanmedian([s["ticks_median"] for s in ss])), ".0f")} | '
                     f'{_f(float(np.nanmedian([s["path_ratio_median"] for s in ss])), ".3f")}'
                     f' | {_f(float(np.nanmedian([s["tick_ms_p50"] for s in ss])), ".3f")} | '
                     f'{_f(float(np.nanmax([s["tick_ms_p99"] for s in ss])), ".1f")} | '
                     f'{sum(s["timeouts"] for s in ss)} |')
    return lines


def _table1_lines(stats: Dict[str, Dict[str, Any]]) -> List[str]:
    lines = ['### Table 1 series (1-8 obstacles, fixed source and destination)', '',
             'The paper reports one execution time per method (ms, Java, 2017 hardware); ours '
             'is the median planning time of a whole chase (sum over ticks) and per tick.', '',
             '| obstacles | paper SL ms | paper IR ms | SL chase ms | IR chase ms | '
             'visibility chase ms | SL tick ms | IR tick ms | SL ticks | IR ticks | '
             'visibility ticks |', '|---|---|---|---|---|---|---|---|---|---|---|']
    for k in range(1, 9):
        s = stats.get(f'table1_{k}')
        if s is None or not all(m in s for m in ('shortest_leap', 'iterative_recovery',
                                                 'visibility')):
            continue
        sl, ir, vi = s['shortest_leap'], s['iterative_recovery'], s['visibility']
        lines.append(f'| {k} | {PAPER_TABLE1[k][0]} | {PAPER_TABLE1[k][1]} | '
                     f'{_f(sl["run_ms_median"])} | {_f(ir["run_ms_median"])} | '
                     f'{_f(vi["run_ms_median"])} | {_f(sl["tick_ms_p50"], ".3f")} | '
                     f'{_f(ir["tick_ms_p50"], ".3f")} | {_f(sl["ticks_median"], ".0f")} | '
                     f'{_f(ir["ticks_median"], ".0f")} | {_f(vi["ticks_median"], ".0f")} |')
    return lines


def _scenario_lines(stats: Dict[str, Dict[str, Any]]) -> List[str]:
    lines = ['### Every scenario', '',
             'capture = captured / runs; ticks = median / p90 of captured runs; path = chaser '
             "distance over visibility's on the same seed (median); verdicts = correct / "
             'wrong / missed unreachability verdicts; memory = peak Python heap of the seed-0 '
             'run, MB (tracemalloc: numpy and Python objects, not GEOS geometry).', '',
             '| scenario | method | capture | ticks | path | verdicts | tick ms p50 / p99 | '
             'memory MB |', '|---|---|---|---|---|---|---|---|']
    for scen in sorted(stats, key=lambda k: (k.startswith('random'), k)):
        for m in METHODS:
            v = stats[scen].get(m)
            if v is None:
                continue
            verd = (f'{v["verdicts_correct"]}/{v["verdicts_wrong"]}/{v["verdicts_missed"]}')
            missing = f', **{v["not_run"]} not run**' if v['not_run'] else ''
            lines.append(f'| {scen} | {m} | {v["captured"]}/{v["runs"]}{missing} | '
                         f'{_f(v["ticks_median"], ".0f")} / {_f(v["ticks_p90"], ".0f")} | '
                         f'{_f(v["path_ratio_median"], ".3f")} | {verd} | '
                         f'{_f(v["tick_ms_p50"], ".3f")} / {_f(v["tick_ms_p99"], ".2f")} | '
                         f'{_f(v["peak_mb"], ".1f")} |')
    return lines


def _not_run_lines(stats: Dict[str, Dict[str, Any]]) -> List[str]:
    """Return the list of the runs that were not done and why (none: no lines)."""
    lines = []
    for scen in sorted(stats, key=lambda k: (k.startswith('random'), k)):
        for m in METHODS:
            v = stats[scen].get(m)
            if v is not None and v['not_run']:
                lines.append(f'| {scen} | {m} | {v["not_run"]} of {v["runs"] + v["not_run"]} '
                             f'| {"; ".join(v["not_run_why"])} |')
    if not lines:
        return []
    return ['### Runs not done', '',
            'A method that refuses a world (a usage limit) or runs over the wall-clock limit of '
            'a run gives no figures for it; the tables above leave these runs out.', '',
            '| scenario | method | runs not done | why |', '|---|---|---|---|'] + lines + ['']


def to_markdown(result: Dict[str, Any]) -> str:
    """Return the report section of a :func:`run_methods_bench` result."""
    stats = result['stats']
    lines = ["## Methods: the paper's two against Bug0/1/2, visibility and D* Lite", '',
             f'Command: `{result["command"]}`; {result["seconds"]:.0f} s on {result["machine"]}.'
             f' h = {H} m, a = {A} m, eps = {CAPTURE} m, D* Lite grid {GRID} m, '
             f'{result["seeds"]} seeds per scenario, same seeds for every method.', '']
    lines += _goal_lines(result['goals'])
    lines += ['', '### What it shows', ''] + _findings(stats)
    lines += [''] + _overall_lines(stats)
    lines += [''] + _table1_lines(stats)
    lines += [''] + _scenario_lines(stats)
    lines += [''] + _not_run_lines(stats)
    lines += [''] + [f'![{p}]({p})' for p in result['plots']] + ['']
    lines += ['### How to read it', '',
              '- Every method runs on the same World, seeds and target walk; a run ends at '
              'capture, at an UNREACHABLE status or at the tick limit (600; 300 for the '
              'enclosure without the guard). Random worlds are reachable by construction; the '
              'enclosure is not, so its rows count verdicts: with the guard the Pursuer gives '
              "them at once for every method, without it only the methods' own rules do.",
              '- Time per tick is the whole `Pursuer.tick` (sensing, capture, guard, method), '
              'measured by `run_sim`. Lazily built state is paid for on the ticks that build '
              "it: visibility's static graph (vertex adjacency as A* first expands a vertex) "
              "and D* Lite's grid and edge tests, so their p99 holds the first ticks.",
              '- `visibility` is exact: every tick it follows the true shortest path to where '
              'the target is now, so its path length is the reference (1.000). '
              "`dstar_lite` re-initializes its search whenever the target's cell changes, "
              "which with a = 0.3 m and 0.25 m cells is most ticks; the chaser's own motion "
              'only bumps km.',
              '- Shortest Leap and Iterative Recovery are kept as the paper defines them '
              '(docs/design.md sec. 3); Table 1 rows put our per-chase planning time beside the '
              "paper's totals, whose conditions (hardware, ticks, what was timed) the paper "
              'does not give, so only the trend with the obstacle count compares.', '']
    return '\n'.join(lines)


def _workers() -> int:
    """Return the number of CPUs this process may use."""
    if hasattr(os, 'sched_getaffinity'):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


def _run_jobs(jobs: List[Job], workers: int) -> List[Row]:
    """Run ``jobs`` on ``workers`` processes; log a line as each scenario completes."""
    seeds: Dict[str, int] = {}
    for j in jobs:
        seeds[j.scenario] = seeds.get(j.scenario, 0) + 1
    left = dict(seeds)

    def finished(job: Job) -> None:
        left[job.scenario] -= 1
        if not left[job.scenario]:
            _LOG.info('methods: %s (%d/%d scenarios), %d seeds x %d methods', job.scenario,
                      sum(1 for v in left.values() if not v), len(left), seeds[job.scenario],
                      len(job.methods))

    rows: List[Row] = []

    def died(job: Job, exc: BaseException) -> List[Row]:
        why = f'its worker process died ({_why(exc)})'
        return [not_run(job, m, why, job.count) for m in job.methods]

    if workers > 1:
        for job, got in run_pool(run_job, jobs, workers, died):
            rows.extend(got)
            finished(job)
    else:
        for job in jobs:
            rows.extend(run_job(job))
            finished(job)
    return rows


def run_methods_bench(quick: bool = False, out_dir: Optional[str] = None,
                      workers: Optional[int] = None, figures: str = FIGURES,
                      report: Optional[str] = None,
                      command: Optional[str] = None, tiny: bool = False,
                      jobs: Optional[Sequence[Job]] = None) -> Dict[str, Any]:
    """
    Run the suite; draw the PNG plots (and write a report of its own) to ``out_dir``.

    :param quick: 2 seeds, 10 and 100 obstacles, two Table 1 maps, no memory tracing.
    :param out_dir: directory of the plots and ``report`` (None: no files, no plots).
    :param workers: worker processes (default: the CPUs this process may use).
    :param figures: file name prefix of the plots.
    :param report: file name in ``out_dir`` of a stand-alone report (None: none).
    :param command: the command line the report names (default ``chase bench --methods``).
    :param tiny: the smoke-test suite (one seed of a few scenarios, :func:`suite`).
    :param jobs: run these jobs in place of the suite (a test's own worlds).
    :returns: ``{'stats', 'goals', 'plots', 'seconds', 'machine', 'command', 'seeds'}``.
    """
    t0 = time.perf_counter()
    jobs = list(jobs) if jobs is not None else suite(quick, tiny)
    n = workers or _workers()
    # slow jobs first so the pool ends together
    jobs.sort(key=lambda j: -(j.count or 1))
    rows = _run_jobs(jobs, n)
    stats = aggregate(rows)
    plots: List[str] = []
    if out_dir is not None:
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        plots = _plots(stats, rows, Path(out_dir), figures)
    result = {'stats': stats, 'goals': _goals(stats), 'plots': plots,
              'seconds': time.perf_counter() - t0,
              'machine': f'{platform.machine()} {platform.processor() or ""} '
                         f'{n} worker(s), Python {platform.python_version()}'.replace('  ', ' '),
              'command': command or 'chase bench --methods' + (' --quick' if quick else ''),
              'seeds': len({j.seed for j in jobs})}
    if out_dir is not None and report is not None:
        text = '# Method comparison benchmark\n\n' + to_markdown(result) + '\n'
        (Path(out_dir) / report).write_text(text, encoding='utf-8')
    return result


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the benchmark from the command line (``python -m chase_planner.bench.methods``)."""
    import argparse
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--quick', action='store_true')
    p.add_argument('--out', default='.',
                   help='directory of chase-bench-methods.md and its plots (default: .)')
    p.add_argument('--workers', type=int, default=None)
    p.add_argument('--json', default=None, help='also write the statistics to this file')
    args = p.parse_args(argv)
    command = 'python -m chase_planner.bench.methods ' + ' '.join(
        sys.argv[1:] if argv is None else argv)
    res = run_methods_bench(args.quick, args.out, args.workers, figures='chase-bench-methods-',
                            report='chase-bench-methods.md', command=command.rstrip())
    if args.json:
        import json
        Path(args.json).write_text(json.dumps(res, indent=1, default=float), encoding='utf-8')
    print(to_markdown(res))
    return 0


if __name__ == '__main__':
    sys.exit(main())
