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
Bodies driven through IR-SIM (``chase bench --irsim``); numbers, never asserts.

Every run is judged by IR-SIM (docs/design.md section 23): its kinematics move the robot, its
own per-step check says whether it collided, and the capture is IR-SIM's robot within eps of the
target. The loop is the planner node's tick without the graph: the method (``Pursuer``), the
body's ``Drive`` (trail, controller, the same code the node runs) fed with IR-SIM's pose each
tick, and one :class:`~chase_planner.bench.irsim_bridge.IrsimPlant` step per command.

* capture rate of reachable targets, IR-SIM collisions, counted stops, commands outside the
  limits and median time to capture of ``diff_drive`` and ``ackermann`` beside ``holonomic``,
  for shortest_leap, iterative_recovery and visibility, on the Table 1 maps and 30 random
  worlds; the target walks the paper's random walk (eqs. 1-2), the same walk for every body;
* the controller's time per tick (``Drive.tick``: tracking path + controller) beside the
  method's (``Pursuer.tick``), on table1_8;
* the ``cmd_vel`` latency from a new odometry message to the command that uses it, in one
  process on a graph: planner + the IR-SIM bridge node (:mod:`chase_planner.bench.irsim_node`).
"""

from dataclasses import dataclass
import logging
import math
import os
import platform
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

from chase_planner.bench.irsim_bridge import hidden_depth, IrsimPlant, PINNED
from chase_planner.bench.pool import run_pool
from chase_planner.bench.worlds import random_scenario
from chase_planner.core.drive import Drive
from chase_planner.core.geometry import dist
from chase_planner.core.kinematics import Command, Limits, within
from chase_planner.core.params import BodyParams
from chase_planner.core.pursuit import PlannerConfig, Pursuer
from chase_planner.core.status import Status
from chase_planner.core.target import make_motion
from chase_planner.core.world import World
from chase_planner.io.maps import find_map, load_map
import numpy as np

__all__ = ['BODIES', 'GOALS', 'METHODS', 'Job', 'RADIUS', 'RATE', 'SPEED', 'bench_latency',
           'run_chase', 'run_irsim_bench', 'suite', 'to_markdown']

_LOG = logging.getLogger(__name__)

METHODS = ('shortest_leap', 'iterative_recovery', 'visibility')
BODIES = ('holonomic', 'diff_drive', 'ackermann')
#: the chaser's speed (m/s), the planner's rate (Hz, = IR-SIM's steps per second)
SPEED, RATE = 1.0, 20.0
#: the body's radius (IR-SIM's disc), m, and the planner's padding beyond it (Nav2's
#: footprint_padding default): the planner inflates the obstacles by RADIUS + PADDING
RADIUS, PADDING = 0.2, 0.01
#: the target's random-walk step over the chaser's (the method benchmark's a / h)
TARGET_RATIO = 0.6
EPS = 0.3
#: an ackermann body may reverse (without it a car cannot follow a trail that turns tighter
#: than its turning circle; docs/design.md section 18.4)
ACKERMANN_REVERSE = True
#: the goals (docs/design.md section 23): capture rate per body, time to capture over
#: holonomic's
GOALS = {'diff_drive': (0.98, 1.25), 'ackermann': (0.95, 1.5)}
#: ticks of one run at most (the chase is over in a minute or it timed out)
MAX_TICKS = 1800
TABLE1 = tuple(f'table1_{k}' for k in range(1, 9))
#: random worlds: 15 convex and 15 concave of this many obstacles
RANDOM_COUNT = 10


@dataclass(frozen=True)
class Job:
    """One scenario and seed: every method and body on it."""

    scenario: str
    seed: int
    map_name: Optional[str] = None
    kind: str = ''
    max_ticks: int = MAX_TICKS
    methods: Tuple[str, ...] = METHODS


def suite(quick: bool = False, tiny: bool = False) -> List[Job]:
    """Return the jobs: the Table 1 maps and 30 random worlds (fewer for quick and tiny)."""
    if tiny:        # one short chase that every body captures
        return [Job('pendulum', 0, map_name='pendulum', max_ticks=600, methods=('visibility',))]
    maps = ('table1_1', 'table1_4', 'table1_8') if quick else TABLE1
    seeds = 2 if quick else 15
    jobs = [Job(name, 0, map_name=name) for name in maps]
    for kind in ('convex', 'concave'):
        jobs += [Job(f'random {kind}', s, kind=kind) for s in _usable_seeds(kind, seeds)]
    return jobs


def _usable_seeds(kind: str, n: int) -> List[int]:
    """
    Return the first ``n`` seeds whose random world starts the body outside the obstacles.

    The generator places the chaser outside the raw obstacles; a body starts outside them
    grown by its radius, padding and ``track_margin`` (else the planner refuses the start).
    """
    grow = RADIUS + PADDING + float(BodyParams().track_margin)
    out: List[int] = []
    seed = 0
    while len(out) < n:
        rs = random_scenario(RANDOM_COUNT, kind, seed)
        if World(list(rs.polygons), robot_radius=grow).is_free(rs.chaser):
            out.append(seed)
        seed += 1
    return out


def body_params(kinematics: str) -> BodyParams:
    """Return the body of a run (the defaults of the parameter table, reversing for a car)."""
    return BodyParams(kinematics=kinematics,
                      allow_reverse=ACKERMANN_REVERSE and kinematics == 'ackermann')


def _scenario(job: Job):
    if job.map_name is not None:
        md = load_map(find_map(job.map_name))
        sc = md.scenario
        return md.polygons(), tuple(sc.chaser), tuple(sc.target), tuple(sc.bounds)
    rs = random_scenario(RANDOM_COUNT, job.kind, job.seed)
    return list(rs.polygons), rs.chaser, rs.target, rs.bounds


def run_chase(polygons: Sequence[Any], chaser, target, bounds, method: str, kinematics: str,
              seed: int, max_ticks: int, speed: float = SPEED, rate: float = RATE,
              body: Optional[BodyParams] = None, target_ratio: float = TARGET_RATIO
              ) -> Dict[str, Any]:
    """
    Run one chase through IR-SIM; return its outcome and counts.

    :param body: the body (default :func:`body_params` of ``kinematics``).
    :param target_ratio: the target's random-walk step over the chaser's (0: it stands).

    :returns: outcome (captured, unreachable, timeout, collision), ticks, seconds (simulated),
        collisions (IR-SIM steps with its collision flag set), stops, outside (commands outside
        the limits), reachable (in the world the body's method plans in), method_us and
        control_us (per tick).
    """
    body = body if body is not None else body_params(kinematics)
    limits = Limits.of(body, speed)
    dt = 1.0 / rate
    world = World(polygons, robot_radius=RADIUS + PADDING)
    yaw = math.atan2(target[1] - chaser[1], target[0] - chaser[0])
    drive = Drive(world, body, speed, rate, chaser, yaw)
    planned = drive.plan_world(world)
    config = PlannerConfig(method=method, chaser_step=speed / rate, tick_rate=rate,
                           capture_radius=EPS)
    pursuer = Pursuer(world, config, chaser)
    if planned is not world:
        # a start within the car's margin walks out of it (chaser_in_obstacle), as core.sim does
        pursuer.set_world(planned)
    motion = make_motion('random_walk', target, target_ratio * speed / rate, World(polygons),
                         bounds, seed)
    out: Dict[str, Any] = {'outcome': 'timeout', 'ticks': max_ticks, 'collisions': 0,
                           'reachable': world.same_region(chaser, target), 'cmds': []}
    method_s: List[float] = []
    control_s: List[float] = []
    outside = 0
    prev = Command()
    last = None
    with IrsimPlant(polygons, limits, RADIUS, (chaser[0], chaser[1], yaw), dt, bounds) as plant:
        for k in range(1, max_ticks + 1):
            sensed = motion.position
            x, y, heading = plant.pose
            if drive.holonomic:
                pursuer.set_position((x, y))
            drive.observe(x, y, heading)
            t0 = time.perf_counter()
            if drive.wants_plan(last):
                last = pursuer.tick(sensed)
                drive.planned(last)
            t1 = time.perf_counter()
            d = drive.tick(last, sensed, EPS)
            t2 = time.perf_counter()
            method_s.append(t1 - t0)
            control_s.append(t2 - t1)
            if not within(d.command, prev, limits, dt):
                outside += 1
            prev = d.command
            out['cmds'].append(d.command)
            plant.step(d.command)
            if plant.collisions:
                out.update(outcome='collision', ticks=k, where=plant.first_collision[1])
                break
            if dist(plant.pose[:2], sensed) <= EPS:
                out.update(outcome='captured', ticks=k)
                break
            if last.status is Status.UNREACHABLE:
                out.update(outcome='unreachable', ticks=k)
                break
            motion.set_chaser(plant.pose[:2])
            motion.step()
        out.update(collisions=plant.collisions, thinnest=plant.thinnest)
    out.update(seconds=out['ticks'] * dt, stops=drive.stops, outside=outside,
               method_us=[1e6 * s for s in method_s], control_us=[1e6 * s for s in control_s])
    return out


def run_job(job: Job) -> List[Dict[str, Any]]:
    """Run every method and body of ``job``; return one row per run."""
    polygons, chaser, target, bounds = _scenario(job)
    rows = []
    for method in job.methods:
        for kinematics in BODIES:
            try:
                r = run_chase(polygons, chaser, target, bounds, method, kinematics, job.seed,
                              job.max_ticks)
            except ValueError as exc:       # the planner refused the world or the start
                r = {'outcome': 'not run', 'why': f'{type(exc).__name__}: {exc}', 'ticks': 0,
                     'seconds': math.nan, 'collisions': 0, 'stops': 0, 'outside': 0,
                     'reachable': False, 'cmds': [], 'method_us': [], 'control_us': []}
            r.update(scenario=job.scenario, seed=job.seed, method=method,
                     kinematics=kinematics, obstacles=len(polygons))
            if job.map_name != 'table1_8':      # the cost per tick is measured there only
                r.pop('method_us')
                r.pop('control_us')
            r.pop('cmds')
            rows.append(r)
    return rows


def _not_done(job: Job, exc: BaseException) -> None:
    raise exc


def _stats(rows: List[Dict[str, Any]]) -> Dict[str, Any]:
    """Per method and body: capture rate of reachable targets, collisions, stops, times."""
    out: Dict[str, Any] = {}
    for method in sorted({r['method'] for r in rows}):
        for body in BODIES:
            mine = [r for r in rows if r['method'] == method and r['kinematics'] == body
                    and r['outcome'] != 'not run']
            if not mine:
                continue
            reach = [r for r in mine if r['reachable']]
            caught = [r for r in reach if r['outcome'] == 'captured']
            out[(method, body)] = {
                'runs': len(mine), 'reachable': len(reach), 'captured': len(caught),
                'rate': len(caught) / len(reach) if reach else math.nan,
                'collisions': sum(r['collisions'] for r in mine),
                'collided_runs': sum(r['outcome'] == 'collision' for r in mine),
                'stops': sum(r['stops'] for r in mine),
                'outside': sum(r['outside'] for r in mine),
                'timeouts': sum(r['outcome'] == 'timeout' for r in reach),
                'median_s': float(np.median([r['seconds'] for r in caught])) if caught
                else math.nan}
    # time over holonomic's on the same runs (both captured)
    for (method, body), s in out.items():
        pairs = []
        for r in rows:
            if r['method'] != method or r['kinematics'] != body or r['outcome'] != 'captured':
                continue
            h = [q for q in rows if q['method'] == method and q['kinematics'] == 'holonomic'
                 and q['scenario'] == r['scenario'] and q['seed'] == r['seed']
                 and q['outcome'] == 'captured']
            if h:
                pairs.append((r['seconds'], h[0]['seconds']))
        s['paired'] = len(pairs)
        s['ratio'] = (float(np.median([a for a, _ in pairs]) / np.median([b for _, b in pairs]))
                      if pairs else math.nan)
    return out


def _costs(rows: List[Dict[str, Any]]) -> Dict[str, Any]:
    """Return the method's and the controller's time per tick on table1_8, per body."""
    out = {}
    for body in BODIES:
        m = [u for r in rows if r['kinematics'] == body and 'method_us' in r
             for u in r['method_us']]
        c = [u for r in rows if r['kinematics'] == body and 'control_us' in r
             for u in r['control_us']]
        if m:
            out[body] = {'ticks': len(m), 'method_p50': float(np.percentile(m, 50)),
                         'method_p99': float(np.percentile(m, 99)),
                         'control_p50': float(np.percentile(c, 50)),
                         'control_p99': float(np.percentile(c, 99))}
    return out


def bench_latency(seconds: float, warm_up: float, rate: float = 50.0,
                  turns: int = 2) -> Dict[str, Any]:
    """
    Return the odometry -> cmd_vel latency on a graph (see :mod:`.irsim_node`).

    The planner (commands on odometry, docs/design.md section 24) and the tick-driven one before
    it take ``turns`` turns, windows of ``seconds`` / ``turns`` each, in this process; the load
    average (``os.getloadavg``) is noted before and after.
    """
    from chase_planner.bench.irsim_node import measure_latency, summary
    load = [os.getloadavg()]
    runs: Dict[str, List[Dict[str, Any]]] = {'odom': [], 'tick': []}
    for _ in range(turns):
        for driven in ('odom', 'tick'):
            runs[driven].append(measure_latency(seconds / turns, warm_up, rate, speed=SPEED,
                                                radius=RADIUS, padding=PADDING, driven=driven))
    load.append(os.getloadavg())
    out = dict(runs['odom'][0])
    for key in ('end_to_end', 'in_tick'):
        out[key] = summary([v for r in runs['odom'] for v in r[f'{key}_ms']])
        out[f'tick_{key}'] = summary([v for r in runs['tick'] for v in r[f'{key}_ms']])
    out['collisions'] = sum(r['collisions'] for rs in runs.values() for r in rs)
    out['by_tick'] = sum(r['by_tick'] for r in runs['odom'])
    out['load'] = [tuple(round(v, 2) for v in a) for a in load]
    n = out['end_to_end']['n']
    ticks = sum(r['ticks'] for r in runs['odom'])
    out['how'] += (f' {n} odometry messages, {out["by_tick"]} of them answered by a tick '
                   f'rather than their own callback; {ticks} ticks in the windows; IR-SIM '
                   f'collisions during the runs: {out["collisions"]}.')
    for key in ('end_to_end_ms', 'in_tick_ms'):
        out.pop(key, None)
    return out


def run_irsim_bench(quick: bool = False, tiny: bool = False,
                    workers: Optional[int] = None) -> Dict[str, Any]:
    """
    Run the IR-SIM part; return its figures (rendered by :func:`to_markdown`).

    :param quick: three Table 1 maps and 4 random worlds; a short latency window.
    :param tiny: a smoke test (the pendulum map, visibility, each body once).
    :param workers: processes for the chases (default: the machine's cores, at most 2).
    """
    jobs = suite(quick, tiny)
    workers = workers or min(2, os.cpu_count() or 1)
    rows: List[Dict[str, Any]] = []
    for k, (_, job_rows) in enumerate(run_pool(run_job, jobs, workers, _not_done), 1):
        rows += job_rows
        _LOG.info('irsim: %d/%d jobs', k, len(jobs))
    window = (1.0, 0.3) if tiny else (3.0, 0.5) if quick else (20.0, 1.0)
    _LOG.info('irsim: cmd_vel latency at 50 Hz for %g s', window[0])
    latency = bench_latency(*window, turns=1 if tiny else 2)
    return {'rows': rows, 'stats': _stats(rows), 'costs': _costs(rows), 'latency': latency,
            'jobs': len(jobs), 'quick': quick, 'tiny': tiny,
            'machine': f'{platform.machine()}, Python {platform.python_version()}'}


def _f(v: float, fmt: str = '.2f') -> str:
    return 'nan' if isinstance(v, float) and math.isnan(v) else format(v, fmt)


def _met(ok: bool) -> str:
    return 'yes' if ok else '**no**'


def to_markdown(r: Dict[str, Any]) -> str:
    """Render the figures as the IR-SIM section of the benchmark report."""
    step = SPEED / RATE
    lines = ['## IR-SIM: bodies judged by an outside simulator (`chase bench --irsim`)', '',
             f'IR-SIM {PINNED} ({r["machine"]}), headless, step {1 / RATE:g} s = the planner\'s '
             f'period at {RATE:g} Hz; chaser {SPEED:g} m/s, body a disc of {RADIUS:g} m '
             f'(the planner inflates by {RADIUS + PADDING:g} m: {PADDING:g} m of padding as '
             "Nav2's footprint_padding), default limits of the parameter table, ackermann "
             f"{'with' if ACKERMANN_REVERSE else 'without'} allow_reverse; eps {EPS:g} m; the "
             f"target walks the random walk at {TARGET_RATIO:g} of the chaser's speed. A step "
             f"travels at most {step:g} m, so IR-SIM's per-step check can hide a contact no "
             f'deeper than {hidden_depth(step, RADIUS) * 1000:.2f} mm. {r["jobs"]} scenarios '
             '(Table 1 maps and random worlds of '
             f'{RANDOM_COUNT} obstacles), each method and body on each.', '',
             '| method | body | reachable runs | captured | capture rate | IR-SIM collisions '
             '(runs) | stops | outside limits | timeouts | median time s | time / holonomic '
             '(paired runs) |', '|---|---|---|---|---|---|---|---|---|---|---|']
    for (method, body), s in r['stats'].items():
        lines.append(f'| {method} | {body} | {s["reachable"]} of {s["runs"]} | {s["captured"]} '
                     f'| {_f(s["rate"])} | {s["collisions"]} ({s["collided_runs"]}) | '
                     f'{s["stops"]} | {s["outside"]} | {s["timeouts"]} | '
                     f'{_f(s["median_s"], ".1f")} | {_f(s["ratio"])} ({s["paired"]}) |')
    skipped = [q for q in r['rows'] if q['outcome'] == 'not run']
    if skipped:
        lines += ['', f'Runs not done ({len(skipped)}): ' + '; '.join(
            f'{q["scenario"]} seed {q["seed"]} {q["method"]} {q["kinematics"]}: {q["why"]}'
            for q in skipped) + '.']
    lines += ['', '### Goals', '', '| goal | measured | met |', '|---|---|---|']
    for (method, body), s in r['stats'].items():
        if body not in GOALS:
            continue
        rate_goal, time_goal = GOALS[body]
        lines.append(f'| {method}, {body}: capture rate >= {rate_goal:g} | {_f(s["rate"])} | '
                     f'{_met(s["rate"] >= rate_goal)} |')
        lines.append(f'| {method}, {body}: IR-SIM collisions 0 | {s["collisions"]} | '
                     f'{_met(s["collisions"] == 0)} |')
        lines.append(f'| {method}, {body}: median time <= {time_goal:g}x holonomic | '
                     f'{_f(s["ratio"])}x | {_met(s["ratio"] <= time_goal)} |')
    costs = r['costs']
    if costs:
        lines += ['', '### Cost per tick on table1_8 (8 obstacles)', '',
                  '| body | ticks | method p50 us | method p99 us | controller p50 us | '
                  'controller p99 us |', '|---|---|---|---|---|---|']
        for body, c in costs.items():
            lines.append(f'| {body} | {c["ticks"]} | {c["method_p50"]:.1f} | '
                         f'{c["method_p99"]:.1f} | {c["control_p50"]:.1f} | '
                         f'{c["control_p99"]:.1f} |')
        for body in ('diff_drive', 'ackermann'):
            if body in costs:
                p50 = costs[body]['control_p50']
                lines.append(f'\nGoal: the controller adds <= 50 us p50 at 8 obstacles '
                             f'({body}): {p50:.1f} us, met: {_met(p50 <= 50.0)}.')
    lat = r['latency']
    load = lat.get('load')
    loads = ('' if not load else ' Load average (1, 5, 15 min) before: '
             f'{", ".join(f"{v:g}" for v in load[0])}; after: '
             f'{", ".join(f"{v:g}" for v in load[1])} on {os.cpu_count()} cores: re-check the '
             'p99 on a quiet machine.')
    lines += ['', '### cmd_vel latency (odometry -> the command that uses it, 50 Hz)', '',
              lat['how'] + ' The command on the tick, as before (docs/design.md section 24: '
              'the odometry waits for the next tick), took turns with it in the same process, '
              'in windows of the same length.' + loads, '',
              '| measured | messages | p50 ms | p99 ms | max ms |', '|---|---|---|---|---|']
    for key, label in (('end_to_end', 'odometry published -> cmd_vel published'),
                       ('in_tick', 'odometry callback start -> cmd_vel published'),
                       ('tick_end_to_end', 'before (the command on the tick): odometry '
                        'published -> cmd_vel published')):
        if key not in lat:
            continue
        s = lat[key]
        lines.append(f'| {label} | {s["n"]} | {_f(s["p50_ms"])} | {_f(s["p99_ms"])} | '
                     f'{_f(s["max_ms"])} |')
    p99 = lat['end_to_end']['p99_ms']
    lines.append(f'\nGoal: p99 <= 2 ms at 50 Hz (end to end): {_f(p99)} ms, met: '
                 f'{_met(p99 <= 2.0)}.')
    return '\n'.join(lines) + '\n'
