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
The sweep: random worlds x the 7 methods x ticks with a moving target, every tick checked.

Every tick is checked against the raw polygons (finite, step <= h, clearance >= robot_radius)
and, with the reachability guard on, its verdict against free regions computed independently
of the World (:class:`~chase_planner.bench.reliability.worlds.FreeRegions`).
"""

from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
import logging
import math
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple

from chase_planner.bench.reliability.report import ALL_METHODS, met
from chase_planner.bench.reliability.worlds import ARENA, FreeRegions, KINDS, random_world
from chase_planner.core.geometry import polyline_length
from chase_planner.core.pursuit import PlannerConfig, Pursuer, Status
from chase_planner.core.world import World
import numpy as np
import shapely
from shapely.geometry import LineString, Point as ShPoint, Polygon
from shapely.ops import unary_union

__all__ = ['SWEEP_KINDS', 'SweepCounts', 'finite', 'goals', 'section', 'sweep', 'sweep_world',
           'usable_cpus']

_LOG = logging.getLogger(__name__)

#: relative slack of the step and clearance checks (double rounding)
SLACK = 1e-9
#: depth below which a point of the polyline counts as on a raw boundary (r = 0), metres
INSIDE_DEPTH = 1e-7

# --- the sweep ----------------------------------------------------------------------------------

#: the violation kinds the sweep counts
SWEEP_KINDS = ('nonfinite', 'overlong_step', 'clearance', 'inside', 'false_unreachable',
               'missed_unreachable', 'false_capture', 'exception')


@dataclass
class SweepCounts:
    """What a sweep tried and found (mergeable)."""

    worlds: int = 0
    runs: int = 0
    ticks: int = 0
    verdict_checks: int = 0
    ambiguous: int = 0
    unreachable_ticks: int = 0
    targets_in_obstacles: int = 0
    inflated_ticks: int = 0
    worst_clearance_ratio: float = math.inf
    violations: Optional[Dict[str, int]] = None
    examples: Optional[List[str]] = None

    def __post_init__(self) -> None:
        if self.violations is None:
            self.violations = {k: 0 for k in SWEEP_KINDS}
        if self.examples is None:
            self.examples = []

    def add(self, other: 'SweepCounts') -> None:
        """Add ``other``'s counts to these."""
        for name in ('worlds', 'runs', 'ticks', 'verdict_checks', 'ambiguous',
                     'unreachable_ticks', 'targets_in_obstacles', 'inflated_ticks'):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        self.worst_clearance_ratio = min(self.worst_clearance_ratio,
                                         other.worst_clearance_ratio)
        for k, v in other.violations.items():
            self.violations[k] += v
        self.examples.extend(other.examples[:max(0, 10 - len(self.examples))])

    def as_dict(self) -> Dict[str, Any]:
        """Return the counts as plain values."""
        return {'worlds': self.worlds, 'runs': self.runs, 'ticks': self.ticks,
                'verdict_checks': self.verdict_checks, 'ambiguous': self.ambiguous,
                'unreachable_ticks': self.unreachable_ticks,
                'targets_in_obstacles': self.targets_in_obstacles,
                'inflated_ticks': self.inflated_ticks,
                'worst_clearance_ratio': (None if math.isinf(self.worst_clearance_ratio)
                                          else self.worst_clearance_ratio),
                'violations': dict(self.violations), 'examples': list(self.examples)}


class _Checker:
    """The per-tick invariants of one world, against its raw polygons."""

    def __init__(self, raw: Sequence[Polygon], world: World) -> None:
        self.r = world.robot_radius
        self.raw = unary_union(list(raw)) if raw else Polygon()
        shapely.prepare(self.raw)
        self.core = self.raw.buffer(-INSIDE_DEPTH) if raw else Polygon()
        shapely.prepare(self.core)
        self.truth = FreeRegions(world.obstacles)

    def clearance(self, moved: Sequence[Tuple[float, float]]) -> Optional[float]:
        """Return the distance of the polyline to the raw polygons (None: no polygons)."""
        if self.raw.is_empty:
            return None
        geom = LineString(moved) if len(moved) > 1 else ShPoint(moved[0])
        return float(self.raw.distance(geom))

    def inside(self, moved: Sequence[Tuple[float, float]]) -> bool:
        """Return True when the polyline reaches deeper than INSIDE_DEPTH into a raw polygon."""
        if self.core.is_empty:
            return False
        geom = LineString(moved) if len(moved) > 1 else ShPoint(moved[0])
        return bool(self.core.intersects(geom))


def _free_start(rng: np.random.Generator, world: World, truth: FreeRegions) -> Tuple[float, float]:
    for _ in range(1000):
        p = (float(rng.uniform(-ARENA, ARENA)), float(rng.uniform(-ARENA, ARENA)))
        if world.is_free(p) and truth.of(p) is not None:
            return p
    return (ARENA * 2.5, ARENA * 2.5)          # outside everything


def _inside_point(rng: np.random.Generator, poly: Polygon) -> np.ndarray:
    """Return a random point in ``poly`` (its representative point if sampling misses)."""
    x0, y0, x1, y1 = poly.bounds
    for _ in range(50):
        p = rng.uniform((x0, y0), (x1, y1))
        if poly.contains(ShPoint(p)):
            return p
    q = poly.representative_point()
    return np.array([q.x, q.y])


def _target_path(rng: np.random.Generator, ticks: int, step: float,
                 raw: Sequence[Polygon]) -> List[Tuple[float, float]]:
    """
    Return a random walk over the arena, into obstacles too, with a jump every ~30 ticks.

    Two jumps in five land inside a raw obstacle (walls of rooms included).
    """
    p = rng.uniform(-ARENA, ARENA, 2)
    out = []
    for _ in range(ticks):
        out.append((float(p[0]), float(p[1])))
        if rng.random() < 0.03:
            if raw and rng.random() < 0.4:
                p = _inside_point(rng, raw[int(rng.integers(len(raw)))])
            else:
                p = rng.uniform(-ARENA, ARENA, 2)
        else:
            a = rng.uniform(0, 2 * math.pi)
            p = np.clip(p + step * rng.uniform(0, 1) * np.array([math.cos(a), math.sin(a)]),
                        -ARENA, ARENA)
    return out


def finite(r: Any) -> bool:
    """Return True when every point of a tick result (moved, position, aim) is finite."""
    pts = list(r.moved) + [r.position] + ([r.aim] if r.aim is not None else [])
    return all(math.isfinite(v) for p in pts for v in p)


def sweep_world(index: int, seed: int = 0, ticks: int = 100,
                methods: Sequence[str] = ALL_METHODS) -> SweepCounts:
    """
    Run every method on random world ``index`` of ``seed`` for ``ticks`` ticks; count.

    The world's kind cycles through :data:`KINDS`; chaser start, target walk, h and the capture
    radius are drawn from the same seed, so a world is the same run every time.
    """
    rng = np.random.default_rng([seed, index])
    kind = KINDS[index % len(KINDS)]
    h = float(rng.choice([0.2, 0.5]))
    capture = float(rng.uniform(0.1, 0.3))
    raw, radius = random_world(int(rng.integers(2 ** 31)), kind, h)
    world = World(raw, radius)
    check = _Checker(raw, world)
    counts = SweepCounts(worlds=1)
    start = _free_start(rng, world, check.truth)
    targets = _target_path(rng, ticks, 0.25, raw)
    bad = counts.violations

    def note(what: str, method: str, k: int, detail: str) -> None:
        bad[what] += 1
        if len(counts.examples) < 10:
            counts.examples.append(f'{what}: seed {seed} world {index} ({kind}, r={radius:.3f}, '
                                   f'h={h}) {method} tick {k}: {detail}')

    for method in methods:
        counts.runs += 1
        cfg = PlannerConfig(method=method, chaser_step=h, capture_radius=capture)
        pursuer = Pursuer(world, cfg, start=start)
        for k, t in enumerate(targets):
            counts.ticks += 1
            c0 = pursuer.position
            try:
                r = pursuer.tick(t)
            except Exception as exc:  # noqa: B902  (an exception is a counted violation)
                note('exception', method, k, f'{type(exc).__name__}: {exc}'[:200])
                break
            if not finite(r):
                note('nonfinite', method, k, f'position {r.position}')
                break
            if polyline_length(r.moved) > h * (1 + SLACK):
                note('overlong_step', method, k, f'{polyline_length(r.moved)!r} > {h}')
            if radius > 0.0:
                d = check.clearance(r.moved)
                if d is not None:
                    counts.inflated_ticks += 1
                    counts.worst_clearance_ratio = min(counts.worst_clearance_ratio, d / radius)
                    if d < radius * (1 - SLACK):
                        note('clearance', method, k, f'{d!r} < r from {r.moved}')
            elif check.inside(r.moved):
                note('inside', method, k, f'{r.moved}')
            dt = math.hypot(r.position[0] - t[0], r.position[1] - t[1])
            if r.status is Status.CAPTURED and dt > capture * (1 + SLACK):
                note('false_capture', method, k, f'distance {dt!r} > {capture}')
            counts.targets_in_obstacles += bool(r.target_in_obstacle)
            counts.unreachable_ticks += r.status is Status.UNREACHABLE
            if r.status is Status.CAPTURED or 'chaser_in_obstacle' in r.flags:
                continue
            a, b = check.truth.of(c0), check.truth.of(r.aim)
            if a is None or b is None:
                counts.ambiguous += 1
                continue
            counts.verdict_checks += 1
            if r.status is Status.UNREACHABLE and a == b:
                note('false_unreachable', method, k, f'chaser {c0} aim {r.aim}')
            elif r.status is not Status.UNREACHABLE and a != b:
                note('missed_unreachable', method, k, f'{r.status} chaser {c0} aim {r.aim}')
    return counts


def _sweep_job(args: Tuple[int, int, int]) -> SweepCounts:
    index, seed, ticks = args
    return sweep_world(index, seed, ticks)


def sweep(worlds: int, ticks: int, seed: int = 0, workers: int = 1) -> Dict[str, Any]:
    """
    Sweep ``worlds`` random worlds x the 7 methods x ``ticks`` ticks; return the counts.

    :param worlds: number of worlds (their kinds cycle through :data:`KINDS`)
    :param ticks: ticks per method and world
    :param seed: the sweep's seed
    :param workers: worker processes (1: in this process)
    """
    total = SweepCounts()
    jobs = [(i, seed, ticks) for i in range(worlds)]
    if workers > 1:
        import multiprocessing
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context('spawn')) as ex:
            results = ex.map(_sweep_job, jobs, chunksize=4)
            for i, got in enumerate(results, 1):
                total.add(got)
                if i % 20 == 0:
                    _LOG.info('sweep: %d/%d worlds, %d ticks', i, worlds, total.ticks)
    else:
        for job in jobs:
            total.add(_sweep_job(job))
    out = total.as_dict()
    out.update(seed=seed, ticks_per_run=ticks, methods=list(ALL_METHODS), kinds=list(KINDS))
    return out


def usable_cpus() -> int:
    """Return the CPUs this process may use (the sweep's default worker count)."""
    if hasattr(os, 'sched_getaffinity'):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


# --- the report --------------------------------------------------------------------------------

def goals(s: Dict[str, Any]) -> List[Tuple[str, str]]:
    """Return the sweep's rows of the goals table: (goal, result)."""
    v = s['violations']
    wrong = v['false_unreachable'] + v['missed_unreachable'] + v['false_capture']
    return [('0 false verdicts with the guard on',
             f'{v["false_unreachable"]} false UNREACHABLE, {v["missed_unreachable"]} '
             f'missed, {v["false_capture"]} wrong captures: '
             f'{met(wrong == 0)}'),
            ('0 non-finite outputs', f'{v["nonfinite"]}: {met(v["nonfinite"] == 0)}'),
            ('clearance >= r in every tick',
             f'{v["clearance"]} short, {v["inside"]} inside (r = 0), worst ratio '
             f'{s["worst_clearance_ratio"] or math.nan:.6f}: '
             f'{met(v["clearance"] + v["inside"] == 0)}')]


def section(s: Dict[str, Any]) -> List[str]:
    """Return the sweep's section of the report (markdown lines, a blank line first)."""
    v = s['violations']
    lines = ['', '## Sweep (items 1, 2, 5)', '',
             f'{s["worlds"]:,} random worlds ({", ".join(s["kinds"])}; robot_radius 0-0.3) '
             f'x {len(s["methods"])} methods x {s["ticks_per_run"]} ticks = '
             f'{s["ticks"]:,} ticks, a moving target (into obstacles and walls of rooms, '
             f'{s["targets_in_obstacles"]:,} ticks). Every tick is checked against the raw '
             'polygons; verdicts (guard on) against free regions computed with shapely '
             '(a box minus the inflated obstacles, split into its parts), not World.region.',
             '', '| check | ticks checked | violations |', '|---|---|---|',
             f'| finite output (item 2) | {s["ticks"]:,} | {v["nonfinite"]} |',
             f'| step <= h (1 + 1e-9) | {s["ticks"]:,} | {v["overlong_step"]} |',
             f'| clearance >= r (1 - 1e-9) from the raw polygons (item 5) | '
             f'{s["inflated_ticks"]:,} | {v["clearance"]} |',
             f'| not inside a raw polygon (r = 0) | {s["ticks"] - s["inflated_ticks"]:,} | '
             f'{v["inside"]} |',
             f'| no false UNREACHABLE (item 1) | {s["verdict_checks"]:,} | '
             f'{v["false_unreachable"]} |',
             f'| every truly unreachable pair UNREACHABLE (item 1) | '
             f'{s["verdict_checks"]:,} | {v["missed_unreachable"]} |',
             f'| capture only within capture_radius | {s["ticks"]:,} | '
             f'{v["false_capture"]} |',
             f'| no exception | {s["ticks"]:,} | {v["exception"]} |', '',
             f'UNREACHABLE ticks: {s["unreachable_ticks"]:,}; verdicts not checked (a point '
             f'within 1e-7 m of two free parts): {s["ambiguous"]:,}. Worst clearance '
             f'{s["worst_clearance_ratio"] or math.nan:.6f} r.']
    return lines + [f'- {e}' for e in s['examples']]
