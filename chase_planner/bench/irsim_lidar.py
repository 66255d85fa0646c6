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
No map, IR-SIM's lidar (``chase bench --irsim_lidar``); numbers, never asserts.

The chase of ``chase bench --irsim`` (docs/design.md section 23: IR-SIM's kinematics move the
body, IR-SIM's own check says whether it collided, the capture is IR-SIM's robot within eps of
the target) with no map given: IR-SIM's own 2D lidar (:class:`~.irsim_bridge.IrsimLidar`, 360
beams, 10 m, at 10 Hz: every other step of the planner's 20 Hz) scans IR-SIM's obstacles, the
planner's local grid takes each scan at IR-SIM's pose, and when its occupied cells changed the
World is rebuilt from the grid's cells and given to the method (``Pursuer.set_world``, which
keeps the method's state when the World only grew, docs/design.md section 27) and to the
controller, as the planner node does. Beside it, the same chase with the map known
(:func:`chase_planner.bench.irsim.run_chase`, the same target walk). A ``diff_drive`` body,
every method, the Table 1 maps and 30 random worlds of ``chase bench --irsim``.
"""

import logging
import math
import os
import platform
import time
from typing import Any, Dict, List, Optional, Sequence

from chase_planner.bench import irsim
from chase_planner.bench.irsim_bridge import IrsimLidar, IrsimPlant, PINNED
from chase_planner.bench.pool import run_pool
from chase_planner.bench.report import cell as _f
from chase_planner.core.drive import Drive
from chase_planner.core.geometry import dist
from chase_planner.core.kinematics import Limits
from chase_planner.core.params import Method
from chase_planner.core.pursuit import PlannerConfig, Pursuer
from chase_planner.core.scan import Scan
from chase_planner.core.scan_sim import Lidar
from chase_planner.core.target import make_motion
from chase_planner.core.world import World
import numpy as np

__all__ = ['BODY', 'GOALS', 'LIDAR', 'METHODS', 'run_irsim_lidar_bench', 'run_seen_chase',
           'to_markdown']

_LOG = logging.getLogger(__name__)

#: every method: the paper's two, visibility, the baselines
METHODS = tuple(m.value for m in Method)
PAPERS = ('shortest_leap', 'iterative_recovery')
BODY = 'diff_drive'
#: IR-SIM's lidar, and a scan every SCAN_EVERY steps (10 Hz at the planner's 20 Hz)
LIDAR = IrsimLidar(beams=360, range_min=0.05, range_max=10.0)
SCAN_EVERY = 2
#: goals (issue: see the obstacles): capture rate of reachable targets for the best method and
#: for each of the paper's two, IR-SIM collisions, median time over the map known
GOALS = {'best': 0.95, 'papers': 0.9, 'ratio': 1.5}
#: the quick size: one Table 1 map and a convex and a concave random world (3 jobs; 4 jobs took
#: 602 s on a loaded machine, load average 12)
QUICK_MAPS = ('table1_1',)
QUICK_SEEDS = 1
QUICK_METHODS = ('shortest_leap', 'iterative_recovery', 'visibility')


def run_seen_chase(polygons: Sequence[Any], chaser, target, bounds, method: str, seed: int,
                   max_ticks: int, speed: float = irsim.SPEED, rate: float = irsim.RATE,
                   lidar: IrsimLidar = LIDAR, scan_every: int = SCAN_EVERY) -> Dict[str, Any]:
    """
    Run one chase through IR-SIM that knows its obstacles only from IR-SIM's lidar.

    :returns: outcome (captured, timeout, collision), ticks, seconds (simulated), collisions
        (IR-SIM steps with its collision flag set), stops, scans, changed (scans that changed
        the occupied cells: World rebuilds), kept (rebuilds the method took with its state
        kept), scan_ms (mean time of one scan into the grid, wall clock).
    """
    body = irsim.body_params(BODY)
    limits = Limits.of(body, speed)
    dt = 1.0 / rate
    radius = irsim.RADIUS + irsim.PADDING
    empty = World([], robot_radius=radius)
    yaw = math.atan2(target[1] - chaser[1], target[0] - chaser[0])
    drive = Drive(empty, body, speed, rate, chaser, yaw)
    config = PlannerConfig(method=method, chaser_step=speed / rate, tick_rate=rate,
                           capture_radius=irsim.EPS)
    pursuer = Pursuer(empty, config, chaser)
    motion = make_motion('random_walk', target, irsim.TARGET_RATIO * speed / rate,
                         World(polygons), bounds, seed)
    grid = Lidar(range_max=lidar.range_max).grid()
    out: Dict[str, Any] = {'outcome': 'timeout', 'ticks': max_ticks, 'scans': 0, 'changed': 0}
    scan_s: List[float] = []
    last = None
    with IrsimPlant(polygons, limits, irsim.RADIUS, (chaser[0], chaser[1], yaw), dt, bounds,
                    lidar=lidar) as plant:
        for k in range(1, max_ticks + 1):
            sensed = motion.position
            x, y, heading = plant.pose
            if (k - 1) % scan_every == 0:
                s = plant.scan()
                t0 = time.perf_counter()
                result = grid.integrate(Scan(s.ranges, s.angle_min, s.angle_increment,
                                             s.range_min, s.range_max), (x, y, heading),
                                        (x, y), target=sensed)
                scan_s.append(time.perf_counter() - t0)
                out['scans'] += 1
                if result.changed:
                    out['changed'] += 1
                    world = World(list(grid.polygons().polygons), robot_radius=radius)
                    pursuer.set_world(drive.plan_world(world))
                    drive.set_world(world)
            drive.observe(x, y, heading)
            if drive.wants_plan(last):
                last = pursuer.tick(sensed)
                drive.planned(last)
            d = drive.tick(last, sensed, irsim.EPS)
            plant.step(d.command)
            if plant.collisions:
                out.update(outcome='collision', ticks=k, where=plant.first_collision[1])
                break
            if dist(plant.pose[:2], sensed) <= irsim.EPS:
                out.update(outcome='captured', ticks=k)
                break
            # an UNREACHABLE of a partial World is not final (section 21.3): the run goes on
            motion.set_chaser(plant.pose[:2])
            motion.step()
        out.update(collisions=plant.collisions)
    out.update(seconds=out['ticks'] * dt, stops=drive.stops, kept=pursuer.kept_worlds,
               scan_ms=1e3 * float(np.mean(scan_s)) if scan_s else math.nan)
    return out


def suite(quick: bool = False, tiny: bool = False,
          random_seeds: Optional[int] = None) -> List[irsim.Job]:
    """
    Return the jobs: the Table 1 maps and 30 random worlds (fewer for quick and tiny).

    :param random_seeds: random worlds of each kind in the full size (default 15).
    """
    if tiny:
        return [irsim.Job('table1_1', 0, map_name='table1_1', max_ticks=60,
                          methods=('visibility',))]
    if not quick:
        jobs = [irsim.Job(n, 0, map_name=n, methods=METHODS) for n in irsim.TABLE1]
        for kind in ('convex', 'concave'):
            jobs += [irsim.Job(f'random {kind}', s, kind=kind, methods=METHODS) for s in
                     irsim._usable_seeds(kind, 15 if random_seeds is None else random_seeds)]
        return jobs
    jobs = [irsim.Job(n, 0, map_name=n, methods=QUICK_METHODS) for n in QUICK_MAPS]
    for kind in ('convex', 'concave'):
        jobs += [irsim.Job(f'random {kind}', s, kind=kind, methods=QUICK_METHODS)
                 for s in irsim._usable_seeds(kind, QUICK_SEEDS)]
    return jobs


def run_job(job: irsim.Job) -> List[Dict[str, Any]]:
    """Run every method of ``job`` with no map and with the map known; one row per method."""
    polygons, chaser, target, bounds = irsim._scenario(job)
    reachable = World(polygons, robot_radius=irsim.RADIUS + irsim.PADDING).same_region(
        chaser, target)
    rows = []
    for method in job.methods:
        row: Dict[str, Any] = {'scenario': job.scenario, 'seed': job.seed, 'method': method,
                               'reachable': reachable}
        try:
            seen = run_seen_chase(polygons, chaser, target, bounds, method, job.seed,
                                  job.max_ticks)
            known = irsim.run_chase(polygons, chaser, target, bounds, method, BODY, job.seed,
                                    job.max_ticks)
        except ValueError as exc:       # the planner refused the world or the start
            row.update(outcome='not run', why=f'{type(exc).__name__}: {exc}')
            rows.append(row)
            continue
        row.update({f'seen_{k}': v for k, v in seen.items() if k != 'where'})
        row.update(outcome=seen['outcome'], known_outcome=known['outcome'],
                   known_seconds=known['seconds'], known_collisions=known['collisions'])
        rows.append(row)
    return rows


def _not_done(job: irsim.Job, exc: BaseException) -> None:
    raise exc


def _stats(rows: List[Dict[str, Any]]) -> Dict[str, Dict[str, Any]]:
    out: Dict[str, Dict[str, Any]] = {}
    for method in METHODS:
        mine = [r for r in rows if r['method'] == method and r['outcome'] != 'not run']
        if not mine:
            continue
        reach = [r for r in mine if r['reachable']]
        caught = [r for r in reach if r['outcome'] == 'captured']
        known = [r for r in reach if r['known_outcome'] == 'captured']
        both = [r for r in caught if r['known_outcome'] == 'captured']
        med = float(np.median([r['seen_seconds'] for r in both])) if both else math.nan
        kmed = float(np.median([r['known_seconds'] for r in both])) if both else math.nan
        out[method] = {
            'runs': len(mine), 'reachable': len(reach), 'captured': len(caught),
            'rate': len(caught) / len(reach) if reach else math.nan,
            'known_captured': len(known),
            'known_rate': len(known) / len(reach) if reach else math.nan,
            'collisions': sum(r['seen_collisions'] for r in mine),
            'collided_runs': sum(r['outcome'] == 'collision' for r in mine),
            'known_collisions': sum(r['known_collisions'] for r in mine),
            'timeouts': sum(r['outcome'] == 'timeout' for r in reach),
            'paired': len(both), 'median_s': med, 'known_median_s': kmed,
            'ratio': med / kmed if both and kmed > 0 else math.nan,
            'scans': sum(r['seen_scans'] for r in mine),
            'changed': sum(r['seen_changed'] for r in mine),
            'kept': sum(r['seen_kept'] for r in mine),
            'not_run': sum(r['outcome'] == 'not run' for r in rows if r['method'] == method)}
    return out


def run_irsim_lidar_bench(quick: bool = False, tiny: bool = False,
                          workers: Optional[int] = None,
                          random_seeds: Optional[int] = None) -> Dict[str, Any]:
    """
    Run the no-map IR-SIM part; return its figures (rendered by :func:`to_markdown`).

    :param quick: one Table 1 map and 2 random worlds, the paper's two and visibility.
    :param tiny: a smoke test (table1_1, visibility, 60 ticks).
    :param workers: processes for the chases (default: the machine's cores, at most 2).
    :param random_seeds: random worlds of each kind in the full size (default 15: 30 worlds).
    """
    jobs = suite(quick, tiny, random_seeds)
    workers = workers or min(2, os.cpu_count() or 1)
    rows: List[Dict[str, Any]] = []
    for k, (_, job_rows) in enumerate(run_pool(run_job, jobs, workers, _not_done), 1):
        rows += job_rows
        for row in job_rows:
            _LOG.info('irsim_lidar: %s seed %d, %s: %s (map known: %s)', row['scenario'],
                      row['seed'], row['method'], row['outcome'], row.get('known_outcome'))
        _LOG.info('irsim_lidar: %d/%d jobs', k, len(jobs))
    return {'rows': rows, 'stats': _stats(rows), 'jobs': len(jobs), 'quick': quick,
            'tiny': tiny, 'machine': f'{platform.machine()}, Python {platform.python_version()}'}


def to_markdown(r: Dict[str, Any]) -> str:
    """Render the figures as the no-map IR-SIM section of the benchmark report."""
    f, met = _f, irsim._met
    lines = ["## IR-SIM with no map: the chase seen by IR-SIM's lidar "
             '(`chase bench --irsim_lidar`)', '',
             f'IR-SIM {PINNED} ({r["machine"]}), headless, step {1 / irsim.RATE:g} s; a '
             f'{BODY} body of radius {irsim.RADIUS} m (the planner inflates by '
             f'{irsim.RADIUS + irsim.PADDING:g} m), {irsim.SPEED:g} m/s, eps {irsim.EPS} m; the '
             f"target walks the random walk at {irsim.TARGET_RATIO} of the chaser's speed. No "
             f"map: IR-SIM's own lidar ({LIDAR.beams} beams over a turn, {LIDAR.range_max:g} m, "
             f"no noise) scans every {SCAN_EVERY} steps into the planner's local grid (0.1 m "
             'cells, 20 m window); the World is rebuilt when its cells changed. Known: the same '
             f"chase with the map given (`chase bench --irsim`'s). {r['jobs']} scenarios (Table "
             '1 maps and random worlds of 10 obstacles). Capture rate: of the targets reachable '
             'in the known World; time: median of the runs both captured.', '',
             '| method | reachable runs | captured, no map | capture rate | captured, map known '
             '| IR-SIM collisions (runs) | timeouts | median time s | known median s | '
             'time / known | World rebuilds (state kept) / scans |',
             '|---|---|---|---|---|---|---|---|---|---|---|']
    stats = r['stats']
    for m, s in stats.items():
        nr = f', **{s["not_run"]} not run**' if s['not_run'] else ''
        lines.append(
            f'| {m} | {s["reachable"]} of {s["runs"]}{nr} | {s["captured"]} | {f(s["rate"])} '
            f'| {s["known_captured"]} ({f(s["known_rate"])}) | {s["collisions"]} '
            f'({s["collided_runs"]}) | {s["timeouts"]} | {f(s["median_s"], ".1f")} | '
            f'{f(s["known_median_s"], ".1f")} | {f(s["ratio"])} ({s["paired"]}) | '
            f'{s["changed"]} ({s["kept"]}) / {s["scans"]} |')
    lines += ['', '### Goals', '', '| goal | measured | met |', '|---|---|---|']
    if stats:
        best = max(stats, key=lambda m: (-1.0 if math.isnan(stats[m]['rate'])
                                         else stats[m]['rate']))
        rate = stats[best]['rate']
        lines.append(f'| best method ({best}): capture rate >= {GOALS["best"]} | {f(rate)} | '
                     f'{met(rate >= GOALS["best"])} |')
        for m in PAPERS:
            if m in stats:
                rate = stats[m]['rate']
                lines.append(f'| {m}: capture rate >= {GOALS["papers"]} | {f(rate)} | '
                             f'{met(rate >= GOALS["papers"])} |')
        hits = sum(s['collisions'] for s in stats.values())
        lines.append(f'| IR-SIM collisions 0, every method | {hits} | {met(hits == 0)} |')
        for m, s in stats.items():
            lines.append(f'| {m}: median time <= {GOALS["ratio"]}x the map known | '
                         f'{f(s["ratio"])}x | {met(s["ratio"] <= GOALS["ratio"])} |')
    lines.append('\n(- : no run to measure it from.)')
    missed = [x for x in r['rows'] if x['reachable'] and x['outcome'] not in ('captured',)]
    if missed:
        lines += ['', '### Reachable targets not captured with no map', '',
                  '| scenario | seed | method | outcome | map known | World rebuilds (state '
                  'kept) / scans |', '|---|---|---|---|---|---|']
        for x in sorted(missed, key=lambda x: (x['method'], x['scenario'], x['seed'])):
            why = x.get('why', '')
            lines.append(f'| {x["scenario"]} | {x["seed"]} | {x["method"]} | {x["outcome"]}'
                         f'{" (" + why + ")" if why else ""} | {x.get("known_outcome", "-")} | '
                         f'{x.get("seen_changed", "-")} ({x.get("seen_kept", "-")}) / '
                         f'{x.get("seen_scans", "-")} |')
    return '\n'.join(lines) + '\n'
