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
Interception on real movement: the recorded tracks of config/tracks as targets.

docs/design.md section 19 describes it. Each shipped track (:data:`CASES`) is replayed as it
was recorded (time scale 1) from :data:`STARTS` start offsets spread over it, the chaser
starting on the map's scenario point (the ferry, in New York's Upper Bay) or, on an open
field, :data:`CASES`' distance from the target's start, in a direction that turns with the
start. The chaser's speed is 1.2, 1.5 and 2 times the track's median speed while moving (the
legs between fixes faster than :data:`MOVING`). Every method chases with intercept none, lead
and the oracle (lead fed the target's true velocity, ``bench.intercept.oracle``) at the ticks
of :data:`TICK_RATE` and the package's default filter. A run ends at capture or after the
case's tick cap; a run that did not capture counts with the cap in the medians, and its
closest approach is reported. Also measured: each track's loading time and the replay's cost
per step (``TrackMotion.step``).
"""

from dataclasses import dataclass
import math
import os
import platform
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

from chase_planner.bench.intercept import ARMS, METHODS, oracle
from chase_planner.bench.pool import run_pool
from chase_planner.bench.report import cell as report_cell
from chase_planner.core.geometry import dist
from chase_planner.core.params import PlannerConfig
from chase_planner.core.sim import run_sim
from chase_planner.core.track import fixes_inside, TrackMotion
from chase_planner.core.world import World
from chase_planner.errors import ChaseError
from chase_planner.io.maps import find_map, load_map
from chase_planner.io.tracks import load_track
import numpy as np

__all__ = ['CASES', 'RATIOS', 'run_track_bench', 'to_markdown']

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TRACKS_DIR = os.path.join(ROOT, 'config', 'tracks')
#: chaser speeds, times the track's median moving speed
RATIOS = (1.2, 1.5, 2.0)
#: a leg between fixes faster than this counts as moving, m/s
MOVING = 0.5
#: planning ticks per second (a boat or a walker planning at 1 Hz, as the harbour demo)
TICK_RATE = 1.0
#: start offsets per track, spread evenly over its duration
STARTS = 3
#: the arms: intercept none, lead, the oracle, and lead with the filter's process noise
#: lowered to :data:`SLOW_PROCESS_NOISE` (section 13.2: a slow, smooth target is led only then)
TRACK_ARMS = ARMS + ('lead_slow',)
#: the process noise of the arm ``lead_slow``, m/s^2 (the default is 1)
SLOW_PROCESS_NOISE = 0.2


@dataclass(frozen=True)
class Case:
    """One shipped track: its file, kind, map, capture radius, chaser distance, tick cap."""

    name: str
    file: str
    kind: str
    map_name: Optional[str]
    capture_radius: float
    distance: float
    max_ticks: int


#: the shipped tracks (config/tracks/README.md)
CASES = (
    Case('ferry', 'staten_island_ferry.csv', 'vessel (AIS)', 'new_york_harbor', 5.0, 0.0, 1800),
    Case('walk', 'cerknica_walk.gpx', 'person (GPX)', None, 1.0, 150.0, 1200),
    Case('oystercatcher', 'oystercatcher_assen.csv', 'animal (Movebank)', None, 5.0, 300.0,
         1800),
)


@dataclass(frozen=True)
class Job:
    """One track and start offset, run with every method, speed ratio and arm."""

    case: Case
    start: int
    starts: int
    methods: Tuple[str, ...]
    ratios: Tuple[float, ...]
    max_ticks: int


def _scene(case: Case):
    """Return (polygons, the map's chaser start or None, the track in the map frame)."""
    rec = load_track(os.path.join(TRACKS_DIR, case.file))
    if case.map_name is None:
        return [], None, rec.in_frame(None)
    md = load_map(find_map(case.map_name))
    return md.polygons(), md.scenario.chaser, rec.in_frame(md.geo.frame)


def run_job(job: Job) -> List[Dict[str, Any]]:
    """Run one track and start offset with every method, ratio and arm."""
    case = job.case
    polys, chaser0, track = _scene(case)
    world = World(polys)
    offset = job.start * track.duration / job.starts
    speed = track.median_speed(MOVING)
    rows = []
    for ratio in job.ratios:
        h = ratio * speed / TICK_RATE
        for method in job.methods:
            for arm in TRACK_ARMS:
                m = TrackMotion(track, 1.0 / TICK_RATE, 1.0, offset, 'hold', world)
                if chaser0 is not None:
                    chaser = chaser0
                else:
                    a = 0.5 * math.pi * (job.start + 1)
                    chaser = (m.position[0] + case.distance * math.cos(a),
                              m.position[1] + case.distance * math.sin(a))
                row = {'track': case.name, 'start': job.start, 'ratio': ratio,
                       'method': method, 'intercept': arm}
                try:
                    config = PlannerConfig(method=method, chaser_step=h,
                                           tick_rate=TICK_RATE,
                                           capture_radius=case.capture_radius,
                                           grid_resolution=max(0.5, (8.0 if polys else 2.0)
                                                               * h),
                                           intercept='none' if arm == 'none' else 'lead',
                                           **({'process_noise': SLOW_PROCESS_NOISE}
                                              if arm == 'lead_slow' else {}))
                    est = oracle(m, config) if arm == 'oracle' else None
                    r = run_sim(world, config, chaser, m, job.max_ticks, estimator=est)
                except (ValueError, ChaseError) as exc:
                    rows.append(dict(row, outcome='not run', error=' '.join(str(exc).split())))
                    continue
                gaps = [dist(t['chaser'], t['target']) for t in r.trace['ticks']]
                kinds: Dict[str, int] = {}
                for t in r.trace['ticks'][1:]:
                    k = t.get('aim_kind') or 'target'
                    kinds[k] = kinds.get(k, 0) + 1
                rows.append(dict(row, outcome=r.outcome, ticks=r.ticks, closest=min(gaps),
                                 inside=m.inside_ticks, kinds=kinds))
    return rows


def _median(rows: List[Dict[str, Any]], cap: int) -> float:
    if not rows:
        return math.nan
    return float(np.median([r['ticks'] if r['outcome'] == 'captured' else cap for r in rows]))


def _costs(cases: Sequence[Case], steps: int = 2000) -> List[Dict[str, Any]]:
    """Return each track's loading time and the replay's mean cost per step."""
    out = []
    for case in cases:
        path = os.path.join(TRACKS_DIR, case.file)
        t0 = time.perf_counter()
        rec = load_track(path)
        track = rec.in_frame(None)
        load = time.perf_counter() - t0
        m = TrackMotion(track, 1.0 / TICK_RATE, 1.0, 0.0, 'loop')
        t0 = time.perf_counter()
        for _ in range(steps):
            m.step()
        step = (time.perf_counter() - t0) / steps
        polys = _scene(case)[0]
        out.append({'track': case.name, 'kind': case.kind, 'file': case.file,
                    'fixes': len(track), 'duration': track.duration,
                    'length': track.length(), 'speed': track.median_speed(MOVING),
                    'fixes_inside': fixes_inside(track, World(polys)) if polys else 0,
                    'map': case.map_name or 'open field', 'load_ms': 1e3 * load,
                    'step_us': 1e6 * step, 'bytes': os.path.getsize(path)})
    return out


def _workers() -> int:
    if hasattr(os, 'sched_getaffinity'):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


def run_track_bench(quick: bool = False, tiny: bool = False, workers: Optional[int] = None,
                    methods: Optional[Sequence[str]] = None,
                    ratios: Sequence[float] = RATIOS, starts: Optional[int] = None,
                    cases: Sequence[Case] = CASES) -> Dict[str, Any]:
    """
    Run every shipped track against every method with none, lead and the oracle.

    :param quick: two methods (shortest_leap, visibility), 2 starts per track
    :param tiny: the smoke test: the walk, shortest_leap, speed 2x, 1 start, 30 ticks
    """
    t0 = time.perf_counter()
    caps = {c.name: c.max_ticks for c in cases}
    if tiny:
        cases = tuple(c for c in cases if c.name == 'walk')
        methods, ratios, starts = methods or ('shortest_leap',), (2.0,), starts or 1
        caps = {c.name: 30 for c in cases}
    ms = tuple(methods or (('shortest_leap', 'visibility') if quick else METHODS))
    n_starts = starts or (2 if quick else STARTS)
    jobs = [Job(c, s, n_starts, ms, tuple(ratios), caps[c.name]) for c in cases
            for s in range(n_starts)]
    n = workers or _workers()
    rows: List[Dict[str, Any]] = []
    if n > 1 and len(jobs) > 1:
        def died(job: Job, exc: BaseException) -> List[Dict[str, Any]]:
            return [{'track': job.case.name, 'start': job.start, 'ratio': math.nan,
                     'method': '*', 'intercept': '*', 'outcome': 'not run',
                     'error': f'its worker died ({exc!r})'}]
        for _, got in run_pool(run_job, jobs, n, died):
            rows.extend(got)
    else:
        for job in jobs:
            rows.extend(run_job(job))
    done = [r for r in rows if r['outcome'] != 'not run']
    table = []
    for c in cases:
        for k in ratios:
            got = [r for r in done if r['track'] == c.name and r['ratio'] == k]
            if not got:
                continue
            d: Dict[str, Any] = {'track': c.name, 'ratio': k}
            for arm in TRACK_ARMS:
                sub = [r for r in got if r['intercept'] == arm]
                d[arm] = {'median': _median(sub, caps[c.name]),
                          'rate': sum(r['outcome'] == 'captured' for r in sub) / len(sub),
                          'closest': max((r['closest'] for r in sub
                                          if r['outcome'] != 'captured'), default=math.nan)}
            d['lead_over_none'] = d['lead']['median'] / d['none']['median']
            d['oracle_over_none'] = d['oracle']['median'] / d['none']['median']
            d['slow_over_none'] = d['lead_slow']['median'] / d['none']['median']
            d['methods'] = {
                m: {arm: _median([r for r in got if r['method'] == m and r['intercept'] == arm],
                                 caps[c.name]) for arm in TRACK_ARMS} for m in ms}
            kinds: Dict[str, int] = {}
            for r in got:
                if r['intercept'] == 'lead':
                    for k, v in r['kinds'].items():
                        kinds[k] = kinds.get(k, 0) + v
            total = sum(kinds.values()) or 1
            d['aim'] = {k: v / total for k, v in sorted(kinds.items())}
            table.append(d)
    lead_vessel = [d['lead_over_none'] for d in table if d['track'] == 'ferry']
    goals = [{'goal': 'vessel (ferry): lead <= 0.85x none at every speed',
              'worst': max(lead_vessel, default=math.nan),
              'met': bool(lead_vessel) and max(lead_vessel) <= 0.85},
             {'goal': 'every track and speed: lead never worse than 1.05x none',
              'worst': max((d['lead_over_none'] for d in table), default=math.nan),
              'met': bool(table) and max(d['lead_over_none'] for d in table) <= 1.05}]
    return {'table': table, 'goals': goals, 'costs': _costs(cases), 'methods': list(ms),
            'ratios': list(ratios), 'starts': n_starts, 'caps': caps, 'runs': len(done),
            'not_run': [r for r in rows if r['outcome'] == 'not run'],
            'inside': sum(r.get('inside', 0) for r in done),
            'seconds': time.perf_counter() - t0,
            'machine': f'{platform.machine()} {n} worker(s), Python '
                       f'{platform.python_version()}'}


def _f(v: float, fmt: str = '.0f') -> str:
    return report_cell(v, fmt)


def to_markdown(result: Dict[str, Any]) -> str:
    """Return the report section: the tracks, the goals, lead / none per track and speed."""
    lines = ['## Recorded tracks: interception on real movement', '',
             f'The real tracks of config/tracks replayed as recorded, from {result["starts"]} '
             f'start offsets each; chaser speeds {", ".join(f"{k:g}" for k in result["ratios"])}'
             f"x the track's median moving speed, {TICK_RATE:g} Hz ticks, methods "
             f'{", ".join(result["methods"])}, each with intercept none, lead, the oracle and '
             f'lead with the process noise lowered to {SLOW_PROCESS_NOISE:g} m/s^2. '
             f'{result["runs"]} runs; a run that did not capture counts as its cap '
             f'({", ".join(f"{k} {v}" for k, v in result["caps"].items())} ticks). '
             f'{result["machine"]}, {result["seconds"]:.0f} s.', '',
             '| track | what | fixes | span, s | length, m | median moving speed, m/s | map | '
             'fixes inside obstacles | load, ms | replay step, us |',
             '|---|---|---|---|---|---|---|---|---|---|']
    for c in result['costs']:
        lines.append(f'| {c["track"]} | {c["kind"]} | {c["fixes"]} | {_f(c["duration"])} | '
                     f'{_f(c["length"])} | {_f(c["speed"], ".2f")} | {c["map"]} | '
                     f'{c["fixes_inside"]} | {_f(c["load_ms"], ".1f")} | '
                     f'{_f(c["step_us"], ".1f")} |')
    lines += ['', '| goal | worst lead / none | met |', '|---|---|---|']
    for g in result['goals']:
        lines.append(f'| {g["goal"]} | {_f(g["worst"], ".2f")} | '
                     f'{"yes" if g["met"] else "**no**"} |')
    lines += ['', 'Median ticks to capture over every method and start (capture %; the '
              'largest closest approach of a run that did not capture, m):', '',
              '| track | speed | none | lead | oracle | lead, q = 0.2 | lead / none | '
              'oracle / none | lead q = 0.2 / none | lead: aim kinds | per method: none / '
              'lead / oracle / lead q = 0.2 |', '|---|---|---|---|---|---|---|---|---|---|---|']
    for d in result['table']:
        def cell(arm: str) -> str:
            e = d[arm]
            s = f'{_f(e["median"])} ({_f(100 * e["rate"])} %'
            return s + (f', {_f(e["closest"], ".1f")} m)' if not math.isnan(e['closest'])
                        else ')')
        per = '; '.join(f'{m} {_f(v["none"])} / {_f(v["lead"])} / {_f(v["oracle"])} / '
                        f'{_f(v["lead_slow"])}' for m, v in d['methods'].items())
        aim = ', '.join(f'{k} {_f(100 * v)} %' for k, v in d['aim'].items())
        lines.append(f'| {d["track"]} | {d["ratio"]:g}x | {cell("none")} | {cell("lead")} | '
                     f'{cell("oracle")} | {cell("lead_slow")} | '
                     f'{_f(d["lead_over_none"], ".2f")} | {_f(d["oracle_over_none"], ".2f")} | '
                     f'{_f(d["slow_over_none"], ".2f")} | {aim} | {per} |')
    lines += ['', f'Ticks a target spent inside an obstacle over all runs: {result["inside"]} '
              '(replayed there all the same; the planner aims at the nearest boundary point, '
              'docs/design.md rule 4b).']
    if result['not_run']:
        lines += ['', 'Runs not done:', '']
        lines += [f'- {r["track"]} start {r["start"]} {r["method"]} {r["intercept"]}: '
                  f'{r.get("error", "")}' for r in result['not_run'][:20]]
    return '\n'.join(lines) + '\n'
