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
Planning-core benchmark: time per tick (p50, p99) and peak memory against obstacle count.

Worlds: the paper's Table 1 series (1-8 obstacles, fixed source and destination) and generated
fields of 100 to 100,000 obstacles at a constant density, so that the obstacles near the chaser
are alike and only the total grows. Times are per planning tick, measured around
``Pursuer.tick`` alone.
"""

import logging
import multiprocessing as mp
import platform
import queue
import resource
import time
from typing import Dict, List

from chase_planner.bench.methods import PAPER_TABLE1
from chase_planner.bench.worlds import generated_world
from chase_planner.core.pursuit import PlannerConfig
from chase_planner.core.sim import run_sim
from chase_planner.core.target import make_motion
from chase_planner.core.world import World
from chase_planner.io.maps import find_map, load_map
import numpy as np

__all__ = ['PAPER_METHODS', 'run_core_bench', 'to_markdown']

_LOG = logging.getLogger(__name__)

PAPER_METHODS = ('shortest_leap', 'iterative_recovery')
#: the generated worlds of a tiny run (a smoke test)
TINY_SIZES = [100, 1000]


def _percentiles(seconds: List[float]) -> Dict[str, float]:
    us = np.asarray(seconds) * 1e6
    return {'p50_us': float(np.percentile(us, 50)), 'p99_us': float(np.percentile(us, 99)),
            'ticks': int(len(us))}


def _free_point(world: World, rng, lo: float, hi: float):
    while True:
        p = (float(rng.uniform(lo, hi)), float(rng.uniform(lo, hi)))
        if world.is_free(p):
            return p


def _run_generated(n: int, method: str, ticks: int, seeds: int) -> Dict[str, float]:
    t0 = time.perf_counter()
    world = generated_world(n)
    build = time.perf_counter() - t0
    side = 3.0 * np.sqrt(n)
    seconds: List[float] = []
    for seed in range(seeds):
        rng = np.random.default_rng(1000 + seed)
        mid, span = side / 2, min(side / 2, 15.0)
        chaser = _free_point(world, rng, mid - span, mid)
        target = _free_point(world, rng, mid, mid + span)
        config = PlannerConfig(method=method, chaser_step=0.5, capture_radius=0.3,
                               reachability_guard=True)
        motion = make_motion('random_walk', target, 0.25, world, None, seed)
        seconds += run_sim(world, config, chaser, motion, ticks).tick_seconds
    out = _percentiles(seconds)
    out['build_s'] = build
    return out


def _child(n: int, method: str, ticks: int, seeds: int, q) -> None:
    try:
        out = _run_generated(n, method, ticks, seeds)
    except Exception as exc:  # noqa: B902 (sent to the parent, which fails the part with it)
        q.put({'error': f'{type(exc).__name__}: {" ".join(str(exc).split())}'})
        return
    out['peak_mb'] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    q.put(out)


def _in_child(ctx, n: int, method: str, ticks: int, seeds: int) -> Dict[str, float]:
    """Run one generated world in a fresh process (its peak memory is its own)."""
    q = ctx.Queue()
    p = ctx.Process(target=_child, args=(n, method, ticks, seeds, q))
    p.start()
    try:
        while True:
            try:
                out = q.get(timeout=1.0)
            except queue.Empty:
                if not p.is_alive():
                    raise RuntimeError(f'the core benchmark process ({n} obstacles, {method}) '
                                       f'died with exit code {p.exitcode}') from None
                continue
            if 'error' in out:
                raise RuntimeError(f'the core benchmark process ({n} obstacles, {method}) '
                                   f'failed: {out["error"]}')
            return out
    finally:
        p.join()


def _table1_series(quick: bool, tiny: bool = False) -> List[Dict[str, object]]:
    """Time both paper methods on the maps table1_1 .. table1_8 (fixed start and target)."""
    table1 = []
    reps = 1 if tiny else 2 if quick else 10
    for k in range(1, 9):
        _LOG.info('core: table1_%d (%d/8), %s', k, k, ', '.join(PAPER_METHODS))
        md = load_map(find_map(f'table1_{k}'))
        world = World(md.polygons())
        row = {'obstacles': k}
        for method in PAPER_METHODS:
            config = PlannerConfig(method=method, chaser_step=0.5, capture_radius=0.3)
            secs: List[float] = []
            total = []
            for rep in range(reps):
                motion = make_motion('static', md.scenario.target, 0.0, world)
                t0 = time.perf_counter()
                res = run_sim(world, config, md.scenario.chaser, motion, 2000)
                total.append(time.perf_counter() - t0)
                secs += res.tick_seconds
            row[method] = dict(_percentiles(secs), run_ms=1e3 * float(np.median(total)),
                               outcome=res.outcome, run_ticks=res.ticks)
        table1.append(row)
    return table1


def _generated_series(quick: bool, tiny: bool = False) -> List[Dict[str, object]]:
    """Time both paper methods on generated worlds of growing size, each in its own process."""
    ticks = 30 if tiny else 100 if quick else 400
    seeds = 1 if tiny or quick else 5
    sizes = TINY_SIZES if tiny else [100, 1000, 10000] if quick else [100, 1000, 10000, 100000]
    generated = []
    ctx = mp.get_context('spawn')
    for k, n in enumerate(sizes, 1):
        row = {'obstacles': n}
        for method in PAPER_METHODS:
            _LOG.info('core: generated world of %s obstacles (%d/%d), %s, %d seeds x %d ticks',
                      f'{n:,}', k, len(sizes), method, seeds, ticks)
            row[method] = _in_child(ctx, n, method, ticks, seeds)
        generated.append(row)
    return generated


def run_core_bench(quick: bool = False, tiny: bool = False) -> Dict[str, object]:
    """
    Measure the core; return the figures (also rendered by :func:`to_markdown`).

    :param quick: fewer repeats, seeds and ticks, worlds up to 10,000 obstacles.
    :param tiny: a smoke test: one repeat, one seed of 30 ticks on :data:`TINY_SIZES`.
    """
    table1 = _table1_series(quick, tiny)
    generated = _generated_series(quick, tiny)
    p50_8 = {m: table1[-1][m]['p50_us'] for m in PAPER_METHODS}
    # the goal is at 10,000 obstacles; a tiny run compares its largest world
    big = max((r for r in generated if r['obstacles'] <= 10000), key=lambda r: r['obstacles'])
    p50_10k = {m: big[m]['p50_us'] for m in PAPER_METHODS}
    return {'table1': table1, 'generated': generated, 'ratio_size': big['obstacles'],
            'ratio_10k_to_8': {m: p50_10k[m] / p50_8[m] for m in PAPER_METHODS},
            'machine': f'{platform.machine()}, {mp.cpu_count()} cores, '
                       f'Python {platform.python_version()}', 'quick': quick, 'tiny': tiny}


def _met(ok: bool) -> str:
    return 'yes' if ok else '**no**'


def _table1_lines(r: Dict[str, object]) -> List[str]:
    lines = ['### Table 1 series: fixed source and destination, 1-8 obstacles', '',
             '| obstacles | SL p50 us | SL p99 us | SL run ms (ticks) | IR p50 us | IR p99 us '
             '| IR run ms (ticks) | paper SL ms | paper IR ms |',
             '|---|---|---|---|---|---|---|---|---|']
    paper = PAPER_TABLE1
    for row in r['table1']:
        sl, ir = row['shortest_leap'], row['iterative_recovery']
        k = row['obstacles']
        lines.append(f'| {k} | {sl["p50_us"]:.1f} | {sl["p99_us"]:.1f} | '
                     f'{sl["run_ms"]:.2f} ({sl["run_ticks"]}) | {ir["p50_us"]:.1f} | '
                     f'{ir["p99_us"]:.1f} | {ir["run_ms"]:.2f} ({ir["run_ticks"]}) | '
                     f'{paper[k][0]} | {paper[k][1]} |')
    return lines


def _generated_lines(r: Dict[str, object]) -> List[str]:
    lines = ['### Generated worlds (constant density, random-walk target)', '',
             '| obstacles | build s | SL p50 us | SL p99 us | IR p50 us | IR p99 us '
             '| peak MB |', '|---|---|---|---|---|---|---|']
    for row in r['generated']:
        sl, ir = row['shortest_leap'], row['iterative_recovery']
        lines.append(f'| {row["obstacles"]:,} | {sl["build_s"]:.2f} | {sl["p50_us"]:.1f} | '
                     f'{sl["p99_us"]:.1f} | {ir["p50_us"]:.1f} | {ir["p99_us"]:.1f} | '
                     f'{max(sl["peak_mb"], ir["peak_mb"]):.0f} |')
    return lines


def _goal_lines(r: Dict[str, object]) -> List[str]:
    ratio = r['ratio_10k_to_8']
    eight = r['table1'][-1]
    biggest = r['generated'][-1]
    peak = max(biggest[m]['peak_mb'] for m in PAPER_METHODS)
    lines = ['### Goals', '', '| goal | measured | met |', '|---|---|---|']
    for m in PAPER_METHODS:
        p50, p99 = eight[m]['p50_us'], eight[m]['p99_us']
        lines.append(f'| {m}: p50 <= 50 us at 8 obstacles | {p50:.1f} us | {_met(p50 <= 50)} |')
        lines.append(f'| {m}: p99 <= 500 us at 8 obstacles | {p99:.1f} us | '
                     f'{_met(p99 <= 500)} |')
        lines.append(f'| {m}: p50 at {r.get("ratio_size", 10000):,} <= 5x p50 at 8 | '
                     f'{ratio[m]:.2f}x | '
                     f'{_met(ratio[m] <= 5)} |')
    lines += [f'| peak memory < 300 MB at {biggest["obstacles"]:,} obstacles | {peak:.0f} MB | '
              f'{_met(peak < 300)} |', '',
              'Peak memory is the maximum resident set of a process that generates the world, '
              'builds it and runs the chases; build s includes generating the polygons.', '']
    return lines


def to_markdown(r: Dict[str, object]) -> str:
    """Render the figures as the core section of the benchmark report."""
    lines = ['## Planning core (`chase bench --core`)', '',
             f'Machine: {r["machine"]}. Time per planning tick around `Pursuer.tick` only.', '']
    lines += _table1_lines(r) + [''] + _generated_lines(r) + [''] + _goal_lines(r)
    return '\n'.join(lines)
