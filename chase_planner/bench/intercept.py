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
Interception benchmark: ticks to capture and capture rate, intercept none vs lead.

docs/design.md section 13 describes what is compared.

Every method against every target motion on four kinds of world, the same seeds for both
intercepts: an open field, the paper's Table 1 maps (seed s plays ``table1_{s % 8 + 1}``), random
worlds of :data:`RANDOM_COUNT` convex obstacles (:func:`~chase_planner.bench.worlds.
random_scenario`) and a single-pillar world (a 4 m square pillar in a 10 m box, the chaser
starting on the far side: the lion-and-man set-up). The paper's random walk moves with a = h/2
(eqs. 1-2) in its own bounds (on the Table 1 maps the paper's 2 m box), the other motions at
:data:`MOVER_RATIO` of the chaser's speed, the evader at :data:`EVADER_RATIO`, anywhere in the
world (on the Table 1 maps the box around the map, :func:`~chase_planner.core.target.
bounds_around`: a car in a 2 m box would only bounce). Besides none and lead every run is also
made with the *oracle*, lead fed the target's true velocity (its last step over the tick time,
no noise, no delay, always trusted) instead of the filter's estimate: not a method, the ceiling
of any lead that assumes the target keeps its velocity, so that the report separates what the
filter loses from what the geometry allows. A run ends at capture, an unreachable verdict or
:data:`MAX_TICKS`; a run that did not capture counts with the cap in the medians (so the
medians never flatter a method that loses its target). One job per world and seed runs every
combination in it, so a world is built once; jobs run on every CPU. The cost per tick is the
mean time of ``Pursuer.tick`` (with lead: the target filter and the aim too) over all runs of
a method. ``dstar_lite`` runs with cells of :data:`GRID_RESOLUTION`. Against the evader a
chaser that knows the evader's policy (:func:`rollout_chase`) bounds what any chaser could
gain over pursuit.

A run that a method cannot do (it refuses the world with a ValueError or a package error) is
kept as a row of outcome :data:`NOT_RUN` with its reason: the report lists such runs and the
statistics leave them out. ``tiny`` (``chase bench --tiny``) is a smoke test of the code path.
"""

import copy
from dataclasses import dataclass
import logging
import math
import os
import platform
import time
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from chase_planner.bench.pool import run_pool
from chase_planner.bench.report import cell as report_cell
from chase_planner.bench.worlds import random_scenario
from chase_planner.core.avoidance.visibility import shortest_length, shortest_path
from chase_planner.core.estimate import Estimate, Tracker
from chase_planner.core.geometry import dist, Point, truncate_polyline
from chase_planner.core.motions import Evader, make_motion, MOTIONS
from chase_planner.core.params import Intercept, Method, PlannerConfig
from chase_planner.core.sim import run_sim
from chase_planner.core.target import bounds_around, Motion
from chase_planner.core.world import World
from chase_planner.errors import ChaseError
from chase_planner.io.maps import find_map, load_map
import numpy as np
from shapely.geometry import box

__all__ = ['EVADER_RATIO', 'MAX_TICKS', 'MOVER_RATIO', 'run_intercept_bench', 'SWEEP_MOTIONS',
           'SWEEP_RATIOS', 'sweep_table', 'to_markdown', 'WORLDS']

_LOG = logging.getLogger(__name__)

#: the kinds of world, in report order
WORLDS = ('open', 'table1', 'random', 'pillar')
WORLD_TITLES = {'open': 'Open field', 'table1': 'Table 1 maps (1-8 obstacles)',
                'random': 'Random worlds', 'pillar': 'Single pillar'}
METHODS = tuple(m.value for m in Method)
INTERCEPTS = tuple(i.value for i in Intercept)
#: the bench's columns: each intercept, and lead with the true velocity (:func:`oracle`)
ARMS = INTERCEPTS + ('oracle',)
#: h, m per tick (10 Hz: 5 m/s)
H = 0.5
#: speed of constant_velocity, correlated_walk, patrol, waypoints and static, fraction of h:
#: that of the evader (the issue fixes no mover speed; at 0.5 no lead can meet 0.8x, since
#: even the best-placed crosser is met in sqrt(1 - 0.5^2) = 0.87 of pure pursuit's time)
MOVER_RATIO = 0.9
#: speed of the evader, fraction of h (the issue's goal)
EVADER_RATIO = 0.9
#: the movers' speed ratios of the sweep (beside :data:`MOVER_RATIO`): lead gains more the
#: faster the target (ideal straight crossers, every heading alike: 0.87x of pursuit's median
#: time at 0.5, 0.60x at 0.8, 0.43x at 0.9)
SWEEP_RATIOS = (0.5, 0.8)
#: the motions of the sweep: those with a goal on the movers
SWEEP_MOTIONS = ('constant_velocity', 'patrol')
#: obstacles of a random world
RANDOM_COUNT = 20
SEEDS_FULL = 30
SEEDS_QUICK = 1
MAX_TICKS = 300
#: dstar_lite's cell size here, m (twice the default: with lead its goal runs far ahead and its
#: grid grows with it; at 0.25 m its runs alone would take most of the bench)
GRID_RESOLUTION = 0.5
MAX_TICKS_QUICK = 100
QUICK_METHODS = ('shortest_leap', 'visibility')
#: the smoke test (``tiny``): one seed, one method, the motions below, runs of at most 40 ticks
TINY_MOTIONS = ('static', 'random_walk', 'constant_velocity', 'evader')
MAX_TICKS_TINY = 40
#: the outcome of a run that a method could not do (the row's ``error`` says why)
NOT_RUN = 'not run'


@dataclass(frozen=True)
class Job:
    """One world and seed, run with every method, motion and intercept."""

    world: str
    seed: int
    methods: Tuple[str, ...]
    motions: Tuple[str, ...]
    max_ticks: int
    #: the movers' speed ratios run besides :data:`MOVER_RATIO` (the motions of
    #: :data:`SWEEP_MOTIONS` among ``motions``)
    sweep: Tuple[float, ...] = ()


def _scene(kind: str, seed: int):
    """
    Return (polygons, chaser, target, walk bounds, mover bounds) of one world and seed.

    The walk bounds hold the paper's random walk (and ``static``), the mover bounds every other
    motion; they differ on the Table 1 maps only.
    """
    rng = np.random.default_rng([12, WORLDS.index(kind), seed])
    if kind == 'open':
        a, d = rng.uniform(0.0, 2.0 * math.pi), rng.uniform(10.0, 20.0)
        b = (-40.0, -40.0, 40.0, 40.0)
        return [], (0.0, 0.0), (d * math.cos(a), d * math.sin(a)), b, b
    if kind == 'table1':
        md = load_map(find_map(f'table1_{seed % 8 + 1}'))
        s = md.scenario
        polys = md.polygons()
        around = bounds_around(polys, [s.chaser, s.target])
        return polys, s.chaser, s.target, s.bounds or around, around
    if kind == 'random':
        sc = random_scenario(RANDOM_COUNT, 'convex', seed)
        return list(sc.polygons), sc.chaser, sc.target, sc.bounds, sc.bounds
    a = math.pi + rng.uniform(-0.5, 0.5)
    b = (-5.0, -5.0, 5.0, 5.0)
    return [box(-2.0, -2.0, 2.0, 2.0)], (4.0 * math.cos(a), 4.0 * math.sin(a)), (4.0, 0.0), b, b


#: the motions that keep to the walk bounds (:func:`_scene`)
WALKS = ('random_walk', 'static')


def oracle(motion: Motion, config: PlannerConfig) -> Callable[[float], Estimate]:
    """
    Return an estimator that knows the target's true velocity: its last step times the rate.

    The estimate is exact (covariance 1e-12 m^2), never coasts and always fits: lead with it is
    the best a constant-velocity prediction can do (section 13 of docs/design.md). Its
    persistence (how far ahead lead predicts) is the target filter's, fed the same positions,
    so that only the velocity differs from lead's.
    """
    last = [motion.position]
    cov = tuple(tuple(1e-12 if i == j else 0.0 for j in range(4)) for i in range(4))
    tracker = Tracker(config.measurement_noise, config.process_noise, config.gate)
    rate = config.tick_rate

    def estimate(now: float) -> Estimate:
        (x0, y0), (x, y) = last[0], motion.position
        last[0] = motion.position
        tracker.observe((x, y), now)
        legs = tracker.state.legs if tracker.state is not None else ()
        return Estimate(now, (x, y, (x - x0) * rate, (y - y0) * rate), cov, now, legs=legs)
    return estimate


def _ratio_of(motion: str) -> float:
    """Return the step of ``motion`` in the main tables as a fraction of h."""
    if motion == 'random_walk':
        return 0.5
    return EVADER_RATIO if motion == 'evader' else MOVER_RATIO


def run_job(job: Job) -> List[Dict[str, Any]]:
    """Run one world and seed with every method, motion and intercept (and the sweep)."""
    polys, chaser, target, walk_bounds, mover_bounds = _scene(job.world, job.seed)
    world = World(polys)
    runs = [(motion, _ratio_of(motion), False) for motion in job.motions]
    runs += [(motion, k, True) for k in job.sweep for motion in SWEEP_MOTIONS
             if motion in job.motions]
    rows = []
    for method in job.methods:
        for motion, k, sweep in runs:
            bounds = walk_bounds if motion in WALKS else mover_bounds
            for arm in ARMS:
                intercept = 'lead' if arm == 'oracle' else arm
                row = {'world': job.world, 'seed': job.seed, 'method': method,
                       'motion': motion, 'ratio': k, 'sweep': sweep, 'intercept': arm}
                try:
                    m = make_motion(motion, target, k * H, world, bounds, job.seed)
                    config = PlannerConfig(method=method, chaser_step=H, intercept=intercept,
                                           grid_resolution=GRID_RESOLUTION)
                    est = oracle(m, config) if arm == 'oracle' else None
                    r = run_sim(world, config, chaser, m, job.max_ticks, estimator=est)
                except (ValueError, ChaseError) as exc:  # the method refuses this world
                    rows.append(dict(row, outcome=NOT_RUN, error=_why(exc)))
                    continue
                rows.append(dict(row, outcome=r.outcome,
                                 ticks=r.ticks, tick_s=float(sum(r.tick_seconds)),
                                 n_ticks=len(r.tick_seconds),
                                 maneuver=sum(t['aim_kind'] == 'maneuver'
                                              for t in r.trace['ticks'])))
    return rows


def _why(exc: BaseException) -> str:
    """Return a one-line reason for a run that was not done."""
    return f'{type(exc).__name__}: {" ".join(str(exc).split()) or "no message"}'


def _run_jobs(jobs: List[Job], n: int) -> List[Dict[str, Any]]:
    """Run ``jobs`` on ``n`` processes; a job whose worker died gives not-run rows."""
    rows: List[Dict[str, Any]] = []

    def died(job: Job, exc: BaseException) -> List[Dict[str, Any]]:
        return [{'world': job.world, 'seed': job.seed, 'method': m, 'motion': '*',
                 'ratio': math.nan, 'sweep': False, 'intercept': '*', 'outcome': NOT_RUN,
                 'error': f'its worker process died ({_why(exc)})'} for m in job.methods]

    if n > 1 and len(jobs) > 1:
        for job, got in run_pool(run_job, jobs, n, died):
            rows.extend(got)
            if job.seed == 0:
                _LOG.info('intercept: %s world done', job.world)
    else:
        for job in jobs:
            rows.extend(run_job(job))
    return rows


def _median(rows: List[Dict[str, Any]], cap: int) -> float:
    """Return the median ticks to capture, a run that did not capture counting as ``cap``."""
    if not rows:
        return math.nan
    return float(np.median([r['ticks'] if r['outcome'] == 'captured' else cap for r in rows]))


def _rate(rows: List[Dict[str, Any]]) -> float:
    return sum(r['outcome'] == 'captured' for r in rows) / len(rows) if rows else math.nan


def aggregate(rows: List[Dict[str, Any]], cap: int) -> Dict[str, Any]:
    """Return the medians, capture rates, goals and per-tick costs of the rows."""
    def pick(**kw):
        return [r for r in rows if all(r[k] == v for k, v in kw.items())]

    cells: Dict[str, Any] = {}
    for w in WORLDS:
        for method in METHODS:
            for motion in MOTIONS:
                got = {i: pick(world=w, method=method, motion=motion, intercept=i)
                       for i in ARMS}
                if got['none']:
                    cells[f'{w}/{method}/{motion}'] = {
                        i: {'median': _median(got[i], cap), 'rate': _rate(got[i]),
                            'runs': len(got[i])} for i in ARMS}
    pooled: Dict[str, Any] = {}
    for w in WORLDS:
        for motion in MOTIONS:
            got = {i: pick(world=w, motion=motion, intercept=i) for i in ARMS}
            if got['none']:
                pooled[f'{w}/{motion}'] = {i: {'median': _median(got[i], cap),
                                               'rate': _rate(got[i])} for i in ARMS}
    overall = {}
    for motion in MOTIONS:
        got = {i: pick(motion=motion, intercept=i) for i in ARMS}
        if got['none']:
            overall[motion] = {i: {'median': _median(got[i], cap), 'rate': _rate(got[i])}
                               for i in ARMS}
    cost = {}
    for method in METHODS:
        c = {}
        for i in INTERCEPTS:
            got = pick(method=method, intercept=i)
            n = sum(r['n_ticks'] for r in got)
            c[i] = 1e6 * sum(r['tick_s'] for r in got) / n if n else math.nan
        if not math.isnan(c['none']):
            cost[method] = c
    for motion, d in overall.items():
        lead = pick(motion=motion, intercept='lead')
        n = sum(r['n_ticks'] for r in lead)
        d['maneuver'] = sum(r.get('maneuver', 0) for r in lead) / n if n else math.nan
    return {'cells': cells, 'pooled': pooled, 'overall': overall, 'cost': cost,
            'goals': _goals(overall, pooled, rows, cap)}


def sweep_table(rows: List[Dict[str, Any]], cap: int) -> List[Dict[str, Any]]:
    """
    Return lead vs none per mover and speed ratio: pooled, per world, and the goal's verdict.

    The ratio :data:`MOVER_RATIO` comes from the main runs, the others from the sweep's.
    """
    out = []
    for motion in SWEEP_MOTIONS:
        for k in sorted({r['ratio'] for r in rows if r['motion'] == motion}):
            got = [r for r in rows if r['motion'] == motion and r['ratio'] == k]
            d = {i: {'median': _median([r for r in got if r['intercept'] == i], cap),
                     'rate': _rate([r for r in got if r['intercept'] == i])}
                 for i in ARMS}
            worlds = {}
            for w in WORLDS:
                sub = [r for r in got if r['world'] == w]
                if sub:
                    med = {i: {'median': _median([r for r in sub if r['intercept'] == i], cap)}
                           for i in ARMS}
                    worlds[w] = {'lead': _ratio(med), 'oracle': _ratio(med, 'oracle')}
            r = _ratio(d)
            out.append({'motion': motion, 'ratio': k, **d, 'lead_over_none': r,
                        'oracle_over_none': _ratio(d, 'oracle'), 'worlds': worlds,
                        'met': r <= 0.8})
    return out


def _ratio(d: Optional[Dict[str, Any]], arm: str = 'lead') -> float:
    """Return the median ticks of ``arm`` over those of none (NaN without both)."""
    if not d or arm not in d or not d['none']['median']:
        return math.nan
    return d[arm]['median'] / d['none']['median']


def paired_median(rows: List[Dict[str, Any]], cap: int, arm: str = 'lead') -> float:
    """
    Return the median over runs of ``arm``'s ticks over none's on the same world, seed, method.

    Runs that did not capture count as ``cap``, as in the medians.
    """
    def ticks(r: Dict[str, Any]) -> int:
        return r['ticks'] if r['outcome'] == 'captured' else cap

    none = {(r['world'], r['seed'], r['method'], r['motion'], r['ratio']): ticks(r)
            for r in rows if r['intercept'] == 'none'}
    out = [ticks(r) / none[k] for r in rows if r['intercept'] == arm
           for k in [(r['world'], r['seed'], r['method'], r['motion'], r['ratio'])]
           if none.get(k)]
    return float(np.median(out)) if out else math.nan


def _goals(overall: Dict[str, Any], pooled: Dict[str, Any], rows: List[Dict[str, Any]],
           cap: int) -> List[Dict[str, Any]]:
    """
    Return the issue's goals, each with its measured ratio and whether it is met.

    The verdict is on the ratio of the median ticks (lead's median over none's). Each goal also
    carries the oracle's ratio (the ceiling of a constant-velocity lead), the median of the
    paired ratios (lead over none run by run, :func:`paired_median`) and, for the pooled ones,
    the ratio of lead and of the oracle in each world.
    """
    def paired(motion: str, world: Optional[str] = None) -> float:
        return paired_median([r for r in rows if r['motion'] == motion
                              and (world is None or r['world'] == world)], cap)

    def per_world(motion: str) -> Dict[str, Dict[str, float]]:
        return {w: {'lead': _ratio(pooled.get(f'{w}/{motion}')),
                    'oracle': _ratio(pooled.get(f'{w}/{motion}'), 'oracle')}
                for w in WORLDS if f'{w}/{motion}' in pooled}

    out = []
    for motion in ('constant_velocity', 'patrol'):
        d = overall.get(motion)
        r = _ratio(d)
        out.append({'goal': f'{motion} at {MOVER_RATIO:g}x: lead median ticks <= 0.8x none',
                    'ratio': r, 'oracle': _ratio(d, 'oracle'), 'paired': paired(motion),
                    'met': r <= 0.8, 'worlds': per_world(motion)})
    d = overall.get('random_walk')
    r = _ratio(d)
    out.append({'goal': 'random_walk: lead median ticks within 5 % of none', 'ratio': r,
                'oracle': _ratio(d, 'oracle'), 'paired': paired('random_walk'),
                'met': abs(r - 1.0) <= 0.05, 'worlds': per_world('random_walk')})
    d = pooled.get('pillar/evader')
    r = _ratio(d)
    out.append({'goal': f'evader at {EVADER_RATIO:g}x, single pillar: lead <= 0.8x none',
                'ratio': r, 'oracle': _ratio(d, 'oracle'), 'paired': paired('evader', 'pillar'),
                'met': r <= 0.8, 'worlds': {}})
    return out


#: the motions benchmarked: every one but ``waypoints``, whose legs may cross obstacles (the
#: waypoints are the user's); ``patrol`` is its free-space form
BENCH_MOTIONS = tuple(m for m in MOTIONS if m != 'waypoints')


def suite(quick: bool, seeds: Optional[int] = None, methods: Optional[Sequence[str]] = None,
          motions: Optional[Sequence[str]] = None, max_ticks: Optional[int] = None,
          ratios: Sequence[float] = SWEEP_RATIOS) -> List[Job]:
    """Return the jobs: every world x seed (the sizes of ``quick`` unless given)."""
    n = seeds or (SEEDS_QUICK if quick else SEEDS_FULL)
    ms = tuple(methods or (QUICK_METHODS if quick else METHODS))
    mo = tuple(motions or BENCH_MOTIONS)
    cap = max_ticks or (MAX_TICKS_QUICK if quick else MAX_TICKS)
    return [Job(w, s, ms, mo, cap, tuple(ratios)) for w in WORLDS for s in range(n)]


def _workers() -> int:
    if hasattr(os, 'sched_getaffinity'):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


#: the rollout chaser against the evader (:func:`rollout_chase`): seeds (full, quick), the
#: headings of its candidate steps, and how many ticks each rollout looks ahead
ROLLOUT_SEEDS = 10
#: none in a quick run: one smart rollout alone takes some 8 s of CPU
ROLLOUT_SEEDS_QUICK = 0
ROLLOUT_HEADINGS = 16
ROLLOUT_DEPTH = 15


def _pursue(world: World, c: Point, t: Point) -> Point:
    """Return the end of a step of h along the shortest free path from ``c`` to ``t``."""
    path = shortest_path(world, c, t)
    return c if path is None else truncate_polyline(path, H)[-1]


def _copy_evader(m: Evader) -> Evader:
    """Return a copy of an evader that draws what it would draw (its generator copied)."""
    out = copy.copy(m)
    out.rng = copy.deepcopy(m.rng)
    return out


def _rollout_value(world: World, c: Point, m: Motion, depth: int, eps: float) -> float:
    """Return the ticks pursuit needs from here, or after ``depth`` the rest at h - a a tick."""
    for k in range(depth):
        t = m.position
        if dist(c, t) <= eps:
            return float(k)
        c = _pursue(world, c, t)
        if dist(c, t) <= eps:
            return float(k + 1)
        m.set_chaser(c)
        m.step()
    return depth + shortest_length(world, c, m.position) / (H * (1.0 - EVADER_RATIO))


def rollout_chase(seed: int, smart: bool, max_ticks: int = MAX_TICKS,
                  depth: int = ROLLOUT_DEPTH) -> int:
    """
    Return the ticks to capture the evader of the single-pillar world (``max_ticks``: none).

    ``smart``: the chaser knows the evader's policy and its random draws; each tick it tries the
    pursuit step and :data:`ROLLOUT_HEADINGS` others, plays each ``depth`` ticks on with the
    evader's true response and pursuit, and takes the best. Otherwise it pursues along the
    shortest free path. Not a method: a bound on what any chaser could gain over pursuit here.
    """
    polys, c, target, _, bounds = _scene('pillar', seed)
    world = World(polys)
    m = Evader(target, EVADER_RATIO * H, world, bounds, seed)
    eps = PlannerConfig().capture_radius
    for k in range(1, max_ticks + 1):
        t = m.position
        if dist(c, t) <= eps:
            return k - 1
        steps = [_pursue(world, c, t)]
        if smart:
            for j in range(ROLLOUT_HEADINGS):
                a = 2.0 * math.pi * j / ROLLOUT_HEADINGS
                q = (c[0] + H * math.cos(a), c[1] + H * math.sin(a))
                if (bounds[0] <= q[0] <= bounds[2] and bounds[1] <= q[1] <= bounds[3]
                        and world.is_free(q) and world.segment_free(c, q)):
                    steps.append(q)
        best, value = steps[0], math.inf
        for q in steps if len(steps) > 1 else ():
            if dist(q, t) <= eps:
                best = q
                break
            e = _copy_evader(m)
            e.set_chaser(q)
            e.step()
            v = _rollout_value(world, q, e, depth, eps)
            if v < value:
                best, value = q, v
        c = best
        if dist(c, t) <= eps:
            return k
        m.set_chaser(c)
        m.step()
    return max_ticks


def _rollout_pair(seed: int) -> Tuple[int, int]:
    return rollout_chase(seed, False), rollout_chase(seed, True, depth=ROLLOUT_DEPTH)


def run_rollouts(seeds: int, workers: int = 1) -> Dict[str, Any]:
    """Return pursuit's and the rollout chaser's ticks against the evader, and their ratio."""
    if seeds <= 0:
        return {}
    if workers > 1 and seeds > 1:
        def died(seed: int, exc: BaseException) -> Tuple[int, int]:
            raise exc        # no figure without every seed: the part fails and says why

        done = dict(run_pool(_rollout_pair, range(seeds), workers, died))
        pairs = [done[s] for s in range(seeds)]
    else:
        pairs = [_rollout_pair(s) for s in range(seeds)]
    pursuit, rollout = [p[0] for p in pairs], [p[1] for p in pairs]
    med_p, med_r = float(np.median(pursuit)), float(np.median(rollout))
    return {'seeds': seeds, 'pursuit': pursuit, 'rollout': rollout, 'pursuit_median': med_p,
            'rollout_median': med_r, 'ratio': med_r / med_p if med_p else math.nan}


def run_intercept_bench(quick: bool = False, workers: Optional[int] = None,
                        seeds: Optional[int] = None, methods: Optional[Sequence[str]] = None,
                        motions: Optional[Sequence[str]] = None,
                        max_ticks: Optional[int] = None,
                        ratios: Sequence[float] = SWEEP_RATIOS,
                        rollouts: Optional[int] = None, tiny: bool = False) -> Dict[str, Any]:
    """
    Run the interception benchmark.

    :param quick: 1 seed, two methods (shortest_leap, visibility), 100 ticks at most, the
        sweep at 0.5x only, no rollouts.
    :param workers: worker processes (default: the CPUs this process may use).
    :param seeds: seeds per world (overrides the size of ``quick``), as the other sizes below.
    :param ratios: the movers' speed ratios of the sweep, besides :data:`MOVER_RATIO`.
    :param rollouts: seeds of :func:`run_rollouts` (default :data:`ROLLOUT_SEEDS`, quick
        :data:`ROLLOUT_SEEDS_QUICK`; 0: none), run when the evader is among the motions.
    :param tiny: the smoke test: 1 seed, shortest_leap, :data:`TINY_MOTIONS`, 40 ticks, no
        sweep, no rollouts (the sizes given explicitly win).
    :returns: ``{'cells', 'pooled', 'overall', 'cost', 'goals', 'sweep', 'seeds', 'runs',
        'sweep_runs', 'max_ticks', ...}`` (``runs``: the main tables' runs).
    """
    t0 = time.perf_counter()
    if tiny:
        seeds, methods = seeds or 1, methods or ('shortest_leap',)
        motions, max_ticks = motions or TINY_MOTIONS, max_ticks or MAX_TICKS_TINY
        ratios, rollouts = (), 0 if rollouts is None else rollouts
    if quick and ratios == SWEEP_RATIOS:
        ratios = SWEEP_RATIOS[:1]
    jobs = suite(quick, seeds, methods, motions, max_ticks, ratios)
    n = workers or _workers()
    rows = _run_jobs(jobs, n)
    not_done = [r for r in rows if r['outcome'] == NOT_RUN]
    rows = [r for r in rows if r['outcome'] != NOT_RUN]   # the statistics are of done runs
    cap = jobs[0].max_ticks
    main = [r for r in rows if not r['sweep']]
    out = aggregate(main, cap)
    out.update(seeds=len({j.seed for j in jobs}), max_ticks=cap, runs=len(main),
               sweep=sweep_table(rows, cap), sweep_runs=len(rows) - len(main),
               methods=list(jobs[0].methods), motions=list(jobs[0].motions),
               rollouts=run_rollouts(
                   (rollouts if rollouts is not None
                    else ROLLOUT_SEEDS_QUICK if quick else ROLLOUT_SEEDS)
                   if 'evader' in jobs[0].motions else 0, n),
               not_run=_not_run_summary(not_done),
               seconds=time.perf_counter() - t0,
               machine=f'{platform.machine()} {n} worker(s), Python '
                       f'{platform.python_version()}')
    return out


def _not_run_summary(rows: List[Dict[str, Any]]) -> List[Dict[str, Any]]:
    """Return the runs not done, counted per (world, method, motion) with their reasons."""
    by: Dict[Tuple[str, str, str], List[Dict[str, Any]]] = {}
    for r in rows:
        by.setdefault((r['world'], r['method'], r['motion']), []).append(r)
    return [{'world': w, 'method': m, 'motion': mo, 'runs': len(rs),
             'why': sorted({r['error'] for r in rs})} for (w, m, mo), rs in sorted(by.items())]


def _f(v: float, fmt: str = '.0f') -> str:
    return report_cell(v, fmt)


def to_markdown(result: Dict[str, Any]) -> str:
    """Return the report section: goals, the sweep, the pooled table, each world, the cost."""
    cap = result['max_ticks']
    lines = ['## Interception: intercept none vs lead', '',
             f'{result["seeds"]} seeds per world, the same for every arm; '
             f'{result["runs"]} runs of at most {cap} ticks (h = {H} m, 10 Hz); medians of '
             f'ticks to capture count a run that did not capture as {cap}. The random walk '
             f"moves with a = h/2, the other motions at {MOVER_RATIO:g}x the chaser's speed, "
             f'the evader at {EVADER_RATIO:g}x. Worlds: an open field, the Table 1 maps, '
             f'random worlds of {RANDOM_COUNT} convex obstacles and a single pillar. '
             "*oracle* is lead fed the true velocity instead of the filter's estimate: not a "
             'method, the ceiling of a constant-velocity lead. '
             f'{result["machine"]}, {result["seconds"]:.0f} s (with the '
             f'{result.get("sweep_runs", 0)} runs of the speed sweep).', '',
             '| goal | lead / none (median ticks) | oracle / none | run by run: median of lead '
             '/ none | per world, lead (oracle) | met |', '|---|---|---|---|---|---|']
    for g in result['goals']:
        per = ', '.join(f'{w} {_f(v["lead"], ".2f")} ({_f(v["oracle"], ".2f")})'
                        for w, v in g.get('worlds', {}).items()) or '-'
        lines.append(f'| {g["goal"]} | {_f(g["ratio"], ".2f")} | '
                     f'{_f(g.get("oracle", math.nan), ".2f")} | '
                     f'{_f(g.get("paired", math.nan), ".2f")} | {per} | '
                     f'{"yes" if g["met"] else "**no**"} |')
    ro = result.get('rollouts') or {}
    if ro:
        lines += ['', f'**The evader against a chaser that knows it** ({ro["seeds"]} seeds of the '
                  'single pillar): each tick that chaser tries the pursuit step and '
                  f'{ROLLOUT_HEADINGS} others, plays each {ROLLOUT_DEPTH} ticks on with the '
                  "evader's true response (its policy and random draws) and pursuit, and takes "
                  'the best. It needs a median of '
                  f'{_f(ro["rollout_median"])} ticks against pursuit' "'s "
                  f'{_f(ro["pursuit_median"])} '
                  f'({_f(ro["ratio"], ".2f")}x): what any chaser could gain over pursuit here. '
                  f'Per seed, pursuit / rollout: '
                  + ', '.join(f'{a} / {b}' for a, b in zip(ro['pursuit'], ro['rollout'])) + '.']
    sweep = result.get('sweep') or []
    if sweep:
        lines += ['', "**Movers at several speed ratios** (fraction of the chaser's speed; "
                  'every method, the same seeds): median ticks, lead / none pooled and per '
                  'world (oracle / none in brackets), capture rates, and the goal of lead <= '
                  '0.8x none.', '',
                  '| motion | ratio | none: ticks | lead: ticks | lead / none | oracle / none | '
                  + ' | '.join(WORLDS) + ' | none: captured | lead: captured | <= 0.8x |',
                  '|---|---|---|---|---|---|' + '---|' * len(WORLDS) + '---|---|---|']
        for e in sweep:
            per = ' | '.join(
                f'{_f(e["worlds"][w]["lead"], ".2f")} ({_f(e["worlds"][w]["oracle"], ".2f")})'
                if w in e['worlds'] else '-' for w in WORLDS)
            lines.append(f'| {e["motion"]} | {e["ratio"]:g} | {_f(e["none"]["median"])} | '
                         f'{_f(e["lead"]["median"])} | {_f(e["lead_over_none"], ".2f")} | '
                         f'{_f(e["oracle_over_none"], ".2f")} | {per} | '
                         f'{_f(100 * e["none"]["rate"])} % | '
                         f'{_f(100 * e["lead"]["rate"])} % | '
                         f'{"yes" if e["met"] else "**no**"} |')
    lines += ['', 'Every world and method pooled, per motion: median ticks to capture and '
              "capture rate; maneuver: the share of lead's ticks that aimed at the target "
              'because the constant-velocity model did not fit it.', '',
              '| motion | none: ticks | lead: ticks | oracle: ticks | lead / none | '
              'oracle / none | none: captured | lead: captured | lead: maneuver |',
              '|---|---|---|---|---|---|---|---|---|']
    for motion, d in result['overall'].items():
        lines.append(f'| {motion} | {_f(d["none"]["median"])} | {_f(d["lead"]["median"])} | '
                     f'{_f(d["oracle"]["median"])} | {_f(_ratio(d), ".2f")} | '
                     f'{_f(_ratio(d, "oracle"), ".2f")} | {_f(100 * d["none"]["rate"])} % | '
                     f'{_f(100 * d["lead"]["rate"])} % | '
                     f'{_f(100 * d.get("maneuver", math.nan))} % |')
    motions = result['motions']
    for w in WORLDS:
        if not any(k.startswith(w + '/') for k in result['cells']):
            continue
        lines += ['', f'**{WORLD_TITLES[w]}**: median ticks none / lead / oracle (capture % '
                  'none / lead)', '', '| method | ' + ' | '.join(motions) + ' |',
                  '|---|' + '---|' * len(motions)]
        for method in result['methods']:
            cells = []
            for motion in motions:
                d = result['cells'].get(f'{w}/{method}/{motion}')
                cells.append('-' if d is None else
                             f'{_f(d["none"]["median"])} / {_f(d["lead"]["median"])} / '
                             f'{_f(d["oracle"]["median"])} '
                             f'({_f(100 * d["none"]["rate"])} / {_f(100 * d["lead"]["rate"])})')
            lines.append(f'| {method} | ' + ' | '.join(cells) + ' |')
    lines += ['', 'Cost per tick (mean of `Pursuer.tick`, with lead also the target filter and '
              'the aim), every world and motion pooled:', '',
              '| method | none, us | lead, us | lead / none |', '|---|---|---|---|']
    for method, c in result['cost'].items():
        lines.append(f'| {method} | {_f(c["none"])} | {_f(c["lead"])} | '
                     f'{_f(c["lead"] / c["none"] if c["none"] else math.nan, ".2f")} |')
    missing = result.get('not_run') or []
    if missing:
        lines += ['', 'Runs not done (the method refused the world; left out of every table '
                  'above):', '', '| world | method | motion | runs | why |',
                  '|---|---|---|---|---|']
        lines += [f'| {d["world"]} | {d["method"]} | {d["motion"]} | {d["runs"]} | '
                  f'{"; ".join(d["why"])} |' for d in missing]
    return '\n'.join(lines) + '\n'
