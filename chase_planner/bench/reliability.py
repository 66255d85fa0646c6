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
The reliability suite: seeded adversarial runs that count violations of the core's promises.

Three parts, each a pure function of its sizes and seed that returns counts (rclpy only inside
the node part):

- :func:`sweep`: random worlds x the 7 methods x ticks with a moving target; every tick is
  checked against the raw polygons (finite, step <= h, clearance >= robot_radius) and, with the
  reachability guard on, its verdict against free regions computed independently of the World
  (:class:`FreeRegions`).
- :func:`fuzz`: malformed targets, polygons, GeoJSON documents, parameters and bags; the
  contract is no traceback, a refusal of one line (<= 300 characters) of the expected type, and
  no change of state on refusal.
- :func:`nodes`: a 10 Hz planner while huge polygons arrive (largest gap between commands,
  RSS growth), recorder SIGKILLs, and the loader's cost on a large map.

:func:`run_reliability` runs them at full or quick size; :func:`to_markdown` renders the report
``chase reliability`` writes (docs/reliability.md with ``--update-docs``).
"""

from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
import logging
import math
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple

from chase_planner.core.avoidance import METHODS
from chase_planner.core.geometry import polyline_length
from chase_planner.core.pursuit import PlannerConfig, Pursuer, Status
from chase_planner.core.world import World
import numpy as np
import shapely
from shapely.affinity import rotate, translate
from shapely.geometry import box, LineString, Point as ShPoint, Polygon
from shapely.ops import unary_union

__all__ = ['FreeRegions', 'KINDS', 'SIZES', 'SweepCounts', 'fuzz', 'nodes', 'random_world',
           'run_reliability', 'sweep', 'sweep_world', 'to_markdown']

_LOG = logging.getLogger(__name__)

#: the methods swept, in the order of the report
ALL_METHODS = tuple(sorted(m.value for m in METHODS))
#: the kinds of random worlds
KINDS = ('convex', 'star', 'overlapping', 'walls', 'u_c', 'gaps', 'enclosure')
#: the square targets and chasers live in, metres
ARENA = 12.0
#: relative slack of the step and clearance checks (double rounding)
SLACK = 1e-9
#: depth below which a point of the polyline counts as on a raw boundary (r = 0), metres
INSIDE_DEPTH = 1e-7
#: distance within which a point belongs to a free part (the oracle), metres
PART_TOL = 1e-7

#: sizes of each part: full (``make reliability``) and quick (``--quick``); the test suite
#: passes its own smaller ones
SIZES = {
    'full': {'worlds': 500, 'ticks': 200, 'targets': 10000, 'polygons': 5000, 'maps': 10000,
             'params': 2000, 'node_params': 12, 'bags': 216, 'kills': 20,
             'map_polygons': 140000, 'flood_points': 100000},
    'quick': {'worlds': 14, 'ticks': 60, 'targets': 1000, 'polygons': 500, 'maps': 500,
              'params': 300, 'node_params': 6, 'bags': 24, 'kills': 2, 'map_polygons': 5000,
              'flood_points': 20000},
}


# --- random worlds -------------------------------------------------------------------------------

def _convex(rng: np.random.Generator, c: Tuple[float, float], size: float) -> Polygon:
    pts = rng.uniform(-size, size, (int(rng.integers(5, 12)), 2)) + np.asarray(c)
    return shapely.convex_hull(shapely.multipoints(pts))


def _star(rng: np.random.Generator, c: Tuple[float, float], size: float) -> Polygon:
    k = int(rng.integers(4, 9))
    ang = np.linspace(0.0, 2 * math.pi, 2 * k, endpoint=False) + rng.uniform(0, math.pi)
    rad = np.where(np.arange(2 * k) % 2 == 0, size, size * rng.uniform(0.2, 0.5))
    return Polygon(np.c_[c[0] + rad * np.cos(ang), c[1] + rad * np.sin(ang)])


def _wall(rng: np.random.Generator, c: Tuple[float, float], size: float) -> Polygon:
    length, thick = rng.uniform(2.0, 3.5) * size, rng.uniform(0.1, 0.5)
    w = box(-length / 2, -thick / 2, length / 2, thick / 2)
    return translate(rotate(w, float(rng.uniform(0, 180))), *c)


def _u_c(rng: np.random.Generator, c: Tuple[float, float], size: float) -> Polygon:
    t = rng.uniform(0.15, 0.5)
    outer = box(-size, -size, size, size)
    inner = box(-size + t, -size + t, size - t, size + 1.0)      # open on top: a U
    shape = outer.difference(inner)
    return translate(rotate(shape, float(rng.choice([0, 90, 180, 270]) + rng.uniform(-20, 20))),
                     *c)


def _gap_pair(rng: np.random.Generator, c: Tuple[float, float], h: float) -> List[Polygon]:
    """Two blocks whose gap is 1 to 3 chaser steps wide."""
    gap = rng.uniform(1.0, 3.0) * h
    a = box(-3.0, -1.0, -gap / 2, 1.0)
    b = box(gap / 2, -1.0, 3.0, 1.0)
    ang = float(rng.uniform(0, 180))
    return [translate(rotate(p, ang, origin=(0, 0)), *c) for p in (a, b)]


def _enclosure(rng: np.random.Generator, c: Tuple[float, float], h: float) -> List[Polygon]:
    """Return a room with walls 0.2-1 m thick; half of them with a door 1 to 3 steps wide."""
    w, hh, t = rng.uniform(3, 7), rng.uniform(3, 7), rng.uniform(0.2, 1.0)
    room = box(-w, -hh, w, hh).difference(box(-w + t, -hh + t, w - t, hh - t))
    if rng.random() < 0.5:
        door = rng.uniform(1.0, 3.0) * h
        room = room.difference(box(-door / 2, -hh - 1, door / 2, -hh + t + 1e-3))
    room = rotate(room, float(rng.uniform(-30, 30)))
    return [translate(p, *c) for p in getattr(room, 'geoms', [room])]


def random_world(seed: int, kind: str, h: float) -> Tuple[List[Polygon], float]:
    """
    Return the raw polygons of one random world of ``kind`` and its robot radius.

    :param seed: seed of the world
    :param kind: one of :data:`KINDS` (a world also gets a few convex obstacles besides)
    :param h: the chaser step (gaps and doors are 1 to 3 steps wide)
    """
    rng = np.random.default_rng(seed)

    def centre(spread: float = ARENA * 0.6) -> Tuple[float, float]:
        return (float(rng.uniform(-spread, spread)), float(rng.uniform(-spread, spread)))

    polys: List[Polygon] = []
    n = int(rng.integers(1, 5))
    if kind == 'convex':
        polys += [_convex(rng, centre(), rng.uniform(0.5, 2.5)) for _ in range(n + 2)]
    elif kind == 'star':
        polys += [_star(rng, centre(), rng.uniform(1.0, 3.0)) for _ in range(n)]
    elif kind == 'overlapping':
        c = centre(4.0)
        polys += [_convex(rng, (c[0] + rng.uniform(-1.5, 1.5), c[1] + rng.uniform(-1.5, 1.5)),
                          rng.uniform(0.8, 2.0)) for _ in range(n + 3)]
    elif kind == 'walls':
        polys += [_wall(rng, centre(), rng.uniform(1.5, 3.0)) for _ in range(n + 1)]
    elif kind == 'u_c':
        polys += [_u_c(rng, centre(6.0), rng.uniform(1.0, 2.5)) for _ in range(n)]
    elif kind == 'gaps':
        for _ in range(n):
            polys += _gap_pair(rng, centre(6.0), h)
    elif kind == 'enclosure':
        polys += _enclosure(rng, centre(3.0), h)
    else:
        raise ValueError(f'unknown world kind {kind!r}')
    polys += [_convex(rng, centre(), rng.uniform(0.3, 1.0)) for _ in range(int(rng.integers(3)))]
    polys = [q for p in polys for q in getattr(p, 'geoms', [p])
             if isinstance(q, Polygon) and q.is_valid and q.area > 1e-6]
    radius = 0.0 if rng.random() < 0.35 else float(rng.uniform(0.0, 0.3))
    return polys, radius


# --- the oracle ---------------------------------------------------------------------------------

class FreeRegions:
    """
    Free space computed exactly and independently of World's predicates.

    A box larger than the arena minus the union of the (inflated) obstacles, split into its
    connected parts; parts that touch (a pinch) are one, as the boundary is free.
    """

    def __init__(self, obstacles: Sequence[Polygon], pad: float = 3 * ARENA,
                 frame: Optional[Polygon] = None) -> None:
        """
        Compute the regions.

        :param obstacles: the (inflated) obstacles
        :param pad: half-side of the box about the origin
        :param frame: the box to use instead (worlds far from the origin)
        """
        frame = frame if frame is not None else box(-pad, -pad, pad, pad)
        free = frame.difference(unary_union(list(obstacles))) if obstacles else frame
        self.parts = [p for p in getattr(free, 'geoms', [free]) if p.area > 0.0]
        label = list(range(len(self.parts)))
        for i in range(len(self.parts)):
            for j in range(i):
                if self.parts[i].intersects(self.parts[j]):
                    old, new = label[i], label[j]
                    label = [new if v == old else v for v in label]
        self.label = label
        self._tree = shapely.STRtree(self.parts)

    def of(self, p: Sequence[float]) -> Optional[int]:
        """Return the free region of ``p`` (within PART_TOL); None when none or ambiguous."""
        pt = ShPoint(p)
        near = {self.label[int(i)] for i in self._tree.query(pt, predicate='dwithin',
                                                             distance=PART_TOL)}
        return near.pop() if len(near) == 1 else None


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


def _finite(r: Any) -> bool:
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
            if not _finite(r):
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


def _workers() -> int:
    if hasattr(os, 'sched_getaffinity'):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


# --- the fuzzers ------------------------------------------------------------------------------

#: the longest refusal message the contract allows, characters
MAX_MESSAGE = 300


@dataclass
class FuzzCounts:
    """What one fuzzer tried: inputs, refusals, acceptances and contract violations."""

    tried: int = 0
    refused: int = 0
    accepted: int = 0
    violations: int = 0
    tracebacks: int = 0
    examples: Optional[List[str]] = None

    def __post_init__(self) -> None:
        if self.examples is None:
            self.examples = []

    def violation(self, what: str, traceback: bool = False) -> None:
        """Count one broken contract; ``traceback``: an exception escaped."""
        self.violations += 1
        self.tracebacks += traceback
        if len(self.examples) < 5:
            self.examples.append(what[:300])

    def as_dict(self) -> Dict[str, Any]:
        """Return the counts as plain values."""
        return {'tried': self.tried, 'refused': self.refused, 'accepted': self.accepted,
                'violations': self.violations, 'tracebacks': self.tracebacks,
                'examples': list(self.examples)}


def _one_line(exc: BaseException) -> Optional[str]:
    """Return what is wrong with a refusal's message (None: one line of at most 300)."""
    text = str(exc)
    if not text.strip():
        return 'empty message'
    if '\n' in text.strip():
        return f'{len(text.splitlines())} lines'
    if len(text) > MAX_MESSAGE:
        return f'{len(text)} characters'
    return None


def _refusal(counts: FuzzCounts, value: object, call, expected: tuple) -> Optional[object]:
    """
    Run ``call()``; count an acceptance, a refusal of an expected type, or a violation.

    :return: what ``call`` returned (None after a refusal or a violation)
    """
    counts.tried += 1
    try:
        out = call()
    except expected as exc:
        why = _one_line(exc)
        if why is not None:
            counts.violation(f'{_shown(value)}: {type(exc).__name__} with {why}')
            return None
        counts.refused += 1
        return None
    except RecursionError as exc:
        counts.violation(f'{_shown(value)}: RecursionError {exc}', traceback=True)
        return None
    except Exception as exc:  # noqa: B902  (an unexpected exception is what is counted)
        counts.violation(f'{_shown(value)}: {type(exc).__name__}: {exc}', traceback=True)
        return None
    counts.accepted += 1
    return out


def _shown(value: object) -> str:
    try:
        text = repr(value)
    except Exception:  # noqa: B902
        text = f'<{type(value).__name__}>'
    return text if len(text) <= 80 else text[:77] + '...'


_NASTY_FLOATS = (math.nan, math.inf, -math.inf, 1e308, -1.7976931348623157e308, 1e6 + 1,
                 -2e6, 5e-324, 1e-200, -0.0, 0.0, 1e6, -1e6)


def _nasty_number(rng: np.random.Generator) -> object:
    pick = int(rng.integers(9))
    if pick == 0:
        return float(rng.choice(_NASTY_FLOATS))
    if pick == 1:
        return int(rng.choice([10 ** 400, -10 ** 400, 2 ** 63, 0, 1]))
    if pick == 2:
        return bool(rng.integers(2))
    if pick == 3:
        return np.float64(rng.choice(_NASTY_FLOATS))
    if pick == 4:
        return str(rng.uniform(-10, 10))
    if pick == 5:
        return complex(1.0, 1.0)
    if pick == 6:
        return None
    return float(rng.uniform(-20, 20))


def _bad_point(rng: np.random.Generator) -> object:
    """Return a value that may or may not be a point (most are not)."""
    pick = int(rng.integers(14))
    if pick == 0:
        return str(rng.integers(100))
    if pick == 1:
        return bytes(str(rng.integers(100)), 'ascii')
    if pick == 2:
        return (bool(rng.integers(2)), bool(rng.integers(2)))
    if pick == 3:
        return range(int(rng.integers(1, 4)))
    if pick == 4:
        return (v for v in (1.0, 2.0))
    if pick == 5:
        return {'x': 1.0, 'y': 2.0}
    if pick == 6:
        return [_nasty_number(rng) for _ in range(int(rng.integers(0, 4)))]
    if pick == 7:
        return np.array(rng.uniform(-5, 5, int(rng.integers(1, 4))))
    if pick == 8:
        return np.array([['1', '2']])
    if pick == 9:
        return ((1.0, 2.0), (3.0, 4.0))
    if pick == 10:
        return {1.0, 2.0}
    if pick == 11:
        return (float(rng.uniform(-10, 10)), float(rng.uniform(-10, 10)))   # a good one
    return (_nasty_number(rng), _nasty_number(rng))


def fuzz_targets(count: int, seed: int = 0) -> Dict[str, Any]:
    """
    Feed ``count`` malformed targets to Pursuer.tick and poses to conversions.point_from_pose.

    A refused target raises ValueError (one line) and leaves the pursuer as it was: its next
    good tick equals that of a twin that never saw the bad value. An accepted target gives a
    finite tick.
    """
    from shapely.geometry import box as _box
    rng = np.random.default_rng([seed, 1])
    world = World([_box(2.0, -1.0, 3.0, 1.0)])
    counts = FuzzCounts()
    methods = ALL_METHODS
    for i in range(count):
        cfg = PlannerConfig(method=methods[i % len(methods)])
        if i % len(methods) == 0 or i < len(methods):
            pursuer, twin = Pursuer(world, cfg, (0.0, 0.0)), Pursuer(world, cfg, (0.0, 0.0))
        if pursuer.config != cfg:
            pursuer, twin = Pursuer(world, cfg, (0.0, 0.0)), Pursuer(world, cfg, (0.0, 0.0))
        value = _bad_point(rng)
        before = pursuer.position
        r = _refusal(counts, value, lambda: pursuer.tick(value), (ValueError,))
        if r is not None:
            if not _finite(r):
                counts.violation(f'{_shown(value)}: accepted with a non-finite tick {r}')
            pursuer, twin = Pursuer(world, cfg, (0.0, 0.0)), Pursuer(world, cfg, (0.0, 0.0))
            continue
        if pursuer.position != before:
            counts.violation(f'{_shown(value)}: refused but the position moved')
        good = (float(rng.uniform(4, 8)), float(rng.uniform(-3, 3)))
        a, b = pursuer.tick(good), twin.tick(good)
        if (a.position, a.status, a.moved) != (b.position, b.status, b.moved):
            counts.violation(f'{_shown(value)}: refused but the next tick differs')
    return {'pursuer_tick': counts.as_dict(), 'point_from_pose': _fuzz_poses(count, seed)}


def _fuzz_poses(count: int, seed: int) -> Dict[str, Any]:
    from chase_planner.ros.conversions import BadInput, point_from_pose
    from geometry_msgs.msg import PoseStamped
    rng = np.random.default_rng([seed, 2])
    frames = ('map', 'map', 'map', '', '/map', 'odom', 'map ', 'x' * 1000, 'kärta', 'map\n')
    counts = FuzzCounts()
    for _ in range(count):
        msg = PoseStamped()
        msg.header.frame_id = str(rng.choice(frames))
        vals = [float(rng.choice(_NASTY_FLOATS)) if rng.random() < 0.3
                else float(rng.uniform(-10, 10)) for _ in range(7)]
        if rng.random() < 0.2:
            vals[3:] = [0.0, 0.0, 0.0, 0.0]
        p, q = msg.pose.position, msg.pose.orientation
        p.x, p.y, p.z, q.x, q.y, q.z, q.w = vals
        out = _refusal(counts, (msg.header.frame_id[:20], vals),
                       lambda: point_from_pose(msg, 'map', 'target pose'), (BadInput,))
        if out is not None and not (all(math.isfinite(v) and abs(v) <= 1e6 for v in out)):
            counts.violation(f'accepted {out}')
    return counts.as_dict()


def _bad_ring(rng: np.random.Generator) -> object:
    """Return the vertices of an obstacle, mostly broken in one way."""
    n = int(rng.integers(3, 12))
    ang = np.sort(rng.uniform(0, 2 * math.pi, n))
    ring = np.c_[np.cos(ang), np.sin(ang)] * rng.uniform(0.5, 3) + rng.uniform(-8, 8, 2)
    pts: List[Any] = [list(map(float, v)) for v in ring]
    pick = int(rng.integers(12))
    if pick == 0:
        pts[int(rng.integers(n))][int(rng.integers(2))] = _nasty_number(rng)
    elif pick == 1:
        rng.shuffle(pts)                               # self-intersecting, mostly
    elif pick == 2:
        pts = pts[:int(rng.integers(0, 3))]
    elif pick == 3:
        pts = [pts[0]] * n
    elif pick == 4:
        pts[int(rng.integers(n))] = _bad_point(rng)
    elif pick == 5:
        pts = [[v[0] * 1e-101, v[1] * 1e-101] for v in pts]
    elif pick == 6:
        pts = [[v[0] * 1e6, v[1] * 1e6] for v in pts]
    elif pick == 7:
        pts = [v + [0.0] for v in pts]                 # a z coordinate
    elif pick == 8:
        pts = [tuple(v) for v in pts]
    elif pick == 9:
        pts = [[pts]]
    elif pick == 10:
        pts = [[v[0], v[0]] for v in pts]              # collinear
    return pts


def fuzz_polygons(count: int, seed: int = 0) -> Dict[str, Any]:
    """
    Apply ``count`` malformed obstacles to an ObstacleStore (and build a World of the result).

    A refusal is an ObstacleError of one line and changes neither the store's version nor its
    polygons; an acceptance leaves polygons a World takes.
    """
    from chase_planner.core.obstacles import ObstacleError, ObstacleStore
    rng = np.random.default_rng([seed, 3])
    store = ObstacleStore()
    counts = FuzzCounts()
    for i in range(count):
        oid = int(rng.integers(8))
        pts = _bad_ring(rng)
        version, polys = store.version, store.polygons()
        out = _refusal(counts, pts, lambda: (store.apply(oid, pts), True), (ObstacleError,))
        if out is None and (store.version != version or store.polygons() != polys):
            counts.violation(f'{_shown(pts)}: refused but the store changed')
        if out is not None and i % 10 == 0:
            try:
                World(store.polygons(), 0.1)
            except Exception as exc:  # noqa: B902
                counts.violation(f'{_shown(pts)}: accepted, then World failed: {exc!r}',
                                 traceback=True)
    return counts.as_dict()


# --- maps ---------------------------------------------------------------------------------------

def _nodes_of(obj: Any, depth: int = 12) -> List[Tuple]:
    """Return the paths of a document's nodes down to ``depth`` levels (no recursion)."""
    out: List[Tuple] = []
    todo: List[Tuple[Tuple, Any]] = [((), obj)]
    while todo:
        path, node = todo.pop()
        out.append(path)
        if len(path) >= depth:
            continue
        if isinstance(node, dict):
            todo.extend((path + (k,), v) for k, v in node.items())
        elif isinstance(node, list):
            todo.extend((path + (k,), v) for k, v in enumerate(node))
    return out


def _replace(obj: Any, path: Tuple, value: Any) -> Any:
    if not path:
        return value
    obj[path[0]] = _replace(obj[path[0]], path[1:], value)
    return obj


def _get(obj: Any, path: Tuple) -> Any:
    for k in path:
        obj = obj[k]
    return obj


def _swap_value(rng: np.random.Generator, old: Any) -> Any:
    pick = int(rng.integers(12))
    choices = [None, True, False, 'Polygon', '', {}, [], [[]], 10 ** 400, 1e308, -1e308, 0]
    if pick < 7:
        return choices[int(rng.integers(len(choices)))]
    if pick == 7:
        return [old]
    if pick == 8:
        return {'type': old}
    if pick == 9:
        return type(old).__name__
    if pick == 10:
        return float(rng.choice([1e7, -1e7, 1e-320, 1e-101]))
    return [[[old, old, old]]]


def _deep(rng: np.random.Generator) -> Any:
    depth = int(rng.choice([50, 500, 3000, 20000]))
    value: Any = [1.0, 2.0]
    for _ in range(depth):
        value = [value] if rng.random() < 0.7 else {'coordinates': value}
    return value


def _mutate(rng: np.random.Generator, doc: Any) -> Any:
    """Return ``doc`` with one to three mutations at random nodes."""
    for _ in range(int(rng.integers(1, 4))):
        nodes = _nodes_of(doc)
        path = nodes[int(rng.integers(len(nodes)))]
        parent = _get(doc, path[:-1]) if path else None
        pick = int(rng.integers(6))
        if pick == 0 and path and isinstance(parent, dict):
            del parent[path[-1]]
        elif pick == 1 and path and isinstance(parent, list):
            parent.insert(int(path[-1]), _swap_value(rng, parent[path[-1]]))
        elif pick == 2:
            doc = _replace(doc, path, _deep(rng))
        else:
            doc = _replace(doc, path, _swap_value(rng, _get(doc, path)))
    return doc


def _text_mutate(rng: np.random.Generator, text: str) -> bytes:
    """Return the text of a map mutated as bytes: literals, truncation, bad bytes, nesting."""
    import re
    pick = int(rng.integers(5))
    if pick == 0:
        numbers = list(re.finditer(r'-?\d+\.?\d*(e-?\d+)?', text))
        if numbers:
            m = numbers[int(rng.integers(len(numbers)))]
            lit = str(rng.choice(['NaN', 'Infinity', '-Infinity', '1e999', '-1e999',
                                  '1' * 500, 'true', 'null']))
            text = text[:m.start()] + lit + text[m.end():]
        return text.encode()
    if pick == 1:
        return text.encode()[:int(rng.integers(len(text)))]
    if pick == 2:
        data = bytearray(text.encode())
        data[int(rng.integers(len(data)))] = int(rng.integers(128, 256))
        return bytes(data)
    if pick == 3:
        n = int(rng.choice([100, 1000, 5000, 100000]))
        return ('[' * n + ']' * n).encode() if rng.random() < 0.5 else (
            '{"a":' * n + '1' + '}' * n).encode()
    return text.replace('"FeatureCollection"', str(rng.choice(['"Feature"', '1', 'null']))
                        ).encode()


def fuzz_maps(count: int, seed: int = 0) -> Dict[str, Any]:
    """
    Mutate the committed maps ``count`` times; parse each with parse_map or load_map.

    Half are mutated as documents (type swaps, deleted and inserted members, deep nesting,
    huge numbers, booleans) and go to parse_map; half as text (NaN/Infinity literals, huge
    literals, truncation, bytes that are not UTF-8, deep nesting) and go to load_map. The
    contract: a MapData or one MapError line.
    """
    import copy
    import json
    import tempfile
    from chase_planner.errors import MapError
    from chase_planner.io.maps import load_map, maps_dir, parse_map
    rng = np.random.default_rng([seed, 4])
    paths = sorted(maps_dir().glob('*.geojson'))
    docs = [json.loads(p.read_text(encoding='utf-8')) for p in paths]
    texts = [p.read_text(encoding='utf-8') for p in paths]
    objects, files = FuzzCounts(), FuzzCounts()
    with tempfile.TemporaryDirectory(prefix='chase-reliability-') as tmp:
        target = os.path.join(tmp, 'fuzzed.geojson')
        for i in range(count):
            k = int(rng.integers(len(paths)))
            if i % 2 == 0:
                doc = _mutate(rng, copy.deepcopy(docs[k]))
                _refusal(objects, doc, lambda: parse_map(doc, paths[k].name), (MapError,))
            else:
                data = _text_mutate(rng, texts[k])
                with open(target, 'wb') as f:
                    f.write(data)
                _refusal(files, data[:60], lambda: load_map(target), (MapError,))
    return {'parse_map': objects.as_dict(), 'load_map': files.as_dict()}


class _QuietCore:
    """Raise the core's and io's loggers to ERROR for a block (fuzzers expect the repairs)."""

    def __enter__(self) -> '_QuietCore':
        self.loggers = [logging.getLogger(n) for n in ('chase_planner.core', 'chase_planner.io')]
        self.saved = [g.level for g in self.loggers]
        for g in self.loggers:
            g.setLevel(logging.ERROR)
        return self

    def __exit__(self, *exc: object) -> None:
        for g, level in zip(self.loggers, self.saved):
            g.setLevel(level)


# --- parameters -------------------------------------------------------------------------------

def _bad_value(rng: np.random.Generator, spec: Any) -> object:
    pick = int(rng.integers(10))
    if pick == 0:
        return _nasty_number(rng)
    if pick == 1:
        return str(rng.choice(['', 'x', 'nan', '1e9', 'shortest_leap ', 'SHORTEST_LEAP']))
    if pick == 2:
        return [_nasty_number(rng) for _ in range(int(rng.integers(0, 5)))]
    if pick == 3:
        return tuple(str(v) for v in range(int(rng.integers(0, 3))))
    if pick == 4:
        return {'value': 1}
    if pick == 5 and spec.lo is not None:
        return spec.lo - 1 if spec.kind is int else float(spec.lo) - float(rng.uniform(0, 1))
    if pick == 6 and spec.hi is not None:
        return spec.hi + 1 if spec.kind is int else float(spec.hi) * 2 + 1
    if pick == 7:
        return b'\xff'
    if pick == 8:
        return spec.default                             # a good one
    return object()


def fuzz_params(count: int, seed: int = 0) -> Dict[str, Any]:
    """
    Build the parameter values classes of core/params.py with ``count`` bad values.

    One or two fields get a bad value (wrong type, NaN, infinities, out of range, huge
    integers, bytes, containers); a refusal is a ParamError of one line. ``Spec.parse`` gets the
    same values as words.
    """
    from chase_planner.core import params as P
    classes = (P.PlannerConfig, P.PlannerParams, P.EmulatorParams, P.ObstacleMapParams,
               P.RecorderParams)
    rng = np.random.default_rng([seed, 5])
    counts, words = FuzzCounts(), FuzzCounts()
    for i in range(count):
        cls = classes[i % len(classes)]
        specs = cls.SPECS
        chosen = [specs[int(rng.integers(len(specs)))] for _ in range(int(rng.integers(1, 3)))]
        values = {s.name: _bad_value(rng, s) for s in chosen}
        _refusal(counts, values, lambda: cls(**values), (P.ParamError,))
        s = chosen[0]
        text = str(values[s.name])[:80]
        _refusal(words, (s.name, text), lambda: s.parse(text), (ValueError,))
    return {'values_classes': counts.as_dict(), 'spec_parse': words.as_dict()}


#: (node, parameter, value): bad values given to real nodes at start and at run time
NODE_CASES = (
    ('planner', 'chaser_speed', -1.0), ('planner', 'chaser_speed', math.nan),
    ('planner', 'tick_rate', 0.0), ('planner', 'method', 'teleport'),
    ('planner', 'robot_radius', 1e9), ('planner', 'capture_radius', math.inf),
    ('planner', 'frame_id', '/map'), ('planner', 'start_x', 1e7),
    ('planner', 'map_file', '<deep>'), ('planner', 'map_file', '/nonexistent/map.geojson'),
    ('target_emulator', 'max_speed', -0.5), ('target_emulator', 'map_file', '<deep>'),
    ('target_emulator', 'bounds', [1.0, 2.0]), ('target_emulator', 'rate', 1e9),
)


def fuzz_node_params(count: int) -> Dict[str, Any]:
    """
    Give the first ``count`` of :data:`NODE_CASES` to real nodes, at start and at run time.

    At start: a ParamError of one line. At run time (``set_parameters`` on a running node): an
    unsuccessful result with a one-line reason and the value unchanged.
    """
    import tempfile
    from chase_planner.bench.nodes import _isolated
    from chase_planner.core.params import ParamError
    from chase_planner.ros.planner_node import PlannerNode
    from chase_planner.ros.target_emulator_node import TargetEmulatorNode
    from rclpy.parameter import Parameter
    classes = {'planner': PlannerNode, 'target_emulator': TargetEmulatorNode}
    start, runtime = FuzzCounts(), FuzzCounts()
    with tempfile.TemporaryDirectory(prefix='chase-reliability-') as tmp, _isolated() as ctx:
        deep = os.path.join(tmp, 'deep.json')
        with open(deep, 'w', encoding='utf-8') as f:
            f.write('[' * 5000 + ']' * 5000)
        for node_name, name, value in NODE_CASES[:count]:
            value = deep if value == '<deep>' else value
            cls = classes[node_name]

            def make() -> None:
                node = cls(context=ctx, parameter_overrides=[Parameter(name, value=value)])
                node.destroy_node()
            if _refusal(start, (node_name, name, value), make, (ParamError,)) is not None:
                start.violation(f'{node_name} started with {name}={value!r}')
            node = cls(context=ctx)
            try:
                before = node.get_parameter(name).value
                runtime.tried += 1
                try:
                    result = node.set_parameters([Parameter(name, value=value)])[0]
                except Exception as exc:  # noqa: B902
                    runtime.violation(f'{name}={value!r}: {type(exc).__name__}: {exc}', True)
                    continue
                reason = result.reason or ''
                if result.successful:
                    runtime.violation(f'{node_name} took {name}={value!r}')
                elif '\n' in reason.strip() or len(reason) > MAX_MESSAGE or not reason:
                    runtime.violation(f'{name}={value!r}: reason {reason[:100]!r}')
                elif node.get_parameter(name).value != before:
                    runtime.violation(f'{name}={value!r}: refused but changed')
                else:
                    runtime.refused += 1
            finally:
                node.destroy_node()
    return {'at_start': start.as_dict(), 'at_run_time': runtime.as_dict()}


# --- bags ---------------------------------------------------------------------------------------

def _sample_bags() -> List[str]:
    from pathlib import Path
    root = Path(__file__).resolve().parents[2] / 'bags'
    return sorted(str(p) for p in root.glob('*-*') if p.is_dir())


def fuzz_bag_files(count: int, seed: int = 0, sources: Optional[Sequence[str]] = None,
                   main: Any = None) -> Dict[str, Any]:
    """
    Damage ``count`` copies of the committed sample bags; run every entry point on each.

    Uses :func:`chase_planner.bench.badbags.fuzz_bags` (each variant through ``chase replay``,
    ``chase plot``, ``chase bag-repair`` and the library readers, in this process).

    :param count: variants in all (spread over the sample bags, damaged as they are and as a
        copy with CRCs)
    :param main: ``chase``'s main function to run the commands in this process (None: in
        subprocesses, much slower)
    """
    import shutil
    import tempfile
    try:
        from chase_planner.bench.badbags import fuzz_bags
    except ImportError:
        return {'available': False}
    sources = list(sources) if sources is not None else _sample_bags()
    per = max(1, count // (2 * len(sources)))
    work = tempfile.mkdtemp(prefix='chase-reliability-bags-')
    try:
        r = fuzz_bags(sources, work, per, seed=seed, main=main)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return {'available': True, 'variants': r.variants, 'runs': r.runs,
            'tracebacks': r.tracebacks, 'violations': len(r.violations),
            'examples': [' / '.join(v)[:300] for v in r.violations[:5]], 'codes': r.codes}


def fuzz(sizes: Dict[str, int], seed: int = 0, main: Any = None) -> Dict[str, Any]:
    """Run every fuzzer at ``sizes`` (keys as in :data:`SIZES`); return their counts."""
    with _QuietCore():
        _LOG.info('fuzz: %d targets and poses', sizes['targets'])
        out = {'targets': fuzz_targets(sizes['targets'], seed)}
        _LOG.info('fuzz: %d polygons', sizes['polygons'])
        out['polygons'] = fuzz_polygons(sizes['polygons'], seed)
        _LOG.info('fuzz: %d maps', sizes['maps'])
        out['maps'] = fuzz_maps(sizes['maps'], seed)
        _LOG.info('fuzz: %d parameters, %d through nodes', sizes['params'],
                  sizes['node_params'])
        out['params'] = fuzz_params(sizes['params'], seed)
        out['node_params'] = fuzz_node_params(sizes['node_params'])
        _LOG.info('fuzz: %d damaged bags', sizes['bags'])
        out['bags'] = fuzz_bag_files(sizes['bags'], seed, main=main)
    return out


# --- nodes --------------------------------------------------------------------------------------

def _rss_mb(pid: int) -> Optional[float]:
    try:
        with open(f'/proc/{pid}/status', encoding='ascii') as f:
            for line in f:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def flood_rings(points: int, seed: int = 0) -> List[Tuple[str, np.ndarray]]:
    """
    Return the obstacles of the flood: ten star-shaped rings and a circle of ``points`` points.

    And a 150-vertex random self-intersecting ring last.

    :param points: vertices of each big ring (100,000 at full size)
    """
    rng = np.random.default_rng([seed, 6])
    out = []
    ang = np.linspace(0.0, 2 * math.pi, points, endpoint=False)
    for k in range(10):
        rad = 1.5 + 0.5 * rng.random(points)
        c = (8.0 * (k % 5) - 16.0, 10.0 if k < 5 else -10.0)
        out.append((f'star{k}', np.c_[c[0] + rad * np.cos(ang), c[1] + rad * np.sin(ang)]))
    out.append(('circle', np.c_[2.0 * np.cos(ang), 25.0 + 2.0 * np.sin(ang)]))
    out.append(('crossing', rng.uniform(-3, 3, (150, 2)) + np.array([20.0, 0.0])))
    return out


def planner_flood(points: int = 100000, rate: float = 10.0, settle_s: float = 10.0,
                  seed: int = 0) -> Dict[str, Any]:
    """
    Run a planner (own process, ``rate`` Hz) while :func:`flood_rings` arrive on ``obstacles``.

    The gap between consecutive commands is read from their stamps (the planner's clock at each
    tick), so the harness's own delays do not count; RSS is the planner process's.

    :return: largest gap in periods, commands received and expected, RSS before and at peak
    """
    import signal
    import subprocess
    import sys
    import time
    from chase_planner.bench.recorder import _Env
    from chase_planner.ros import qos
    rings = flood_rings(points, seed)
    with _Env():
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from geometry_msgs.msg import Point32, PolygonInstanceStamped, PoseStamped
        msgs = []
        for k, (_, xy) in enumerate(rings):
            m = PolygonInstanceStamped()
            m.header.frame_id = 'map'
            m.polygon.id = 100 + k
            m.polygon.polygon.points = [Point32(x=float(x), y=float(y)) for x, y in xy]
            msgs.append(m)
        proc = subprocess.Popen(
            [sys.executable, '-m', 'chase_planner.ros.planner_node', '--ros-args', '-p',
             f'tick_rate:={rate}', '-p', 'start_x:=-30.0', '-p', 'start_y:=0.0',
             '--log-level', 'error'], env=dict(os.environ), stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL)
        ctx = Context()
        rclpy.init(context=ctx)
        node = rclpy.create_node('reliability_flood', context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        stamps: List[float] = []
        node.create_subscription(
            PoseStamped, 'chaser/cmd_pose',
            lambda m: stamps.append(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec), 100)
        diag: Dict[str, str] = {}

        def on_diag(msg: Any) -> None:
            for st in msg.status:
                diag.update({kv.key: kv.value for kv in st.values})
        from diagnostic_msgs.msg import DiagnosticArray
        node.create_subscription(DiagnosticArray, 'diagnostics', on_diag, 10)
        target_pub = node.create_publisher(PoseStamped, 'target/pose', 10)
        obst_pub = node.create_publisher(PolygonInstanceStamped, 'obstacles',
                                         qos.obstacles_qos())
        target = PoseStamped()
        target.header.frame_id = 'map'
        target.pose.position.x, target.pose.orientation.w = 30.0, 1.0
        rss: List[float] = []

        def spin(seconds: float) -> None:
            end = time.monotonic() + seconds
            next_target = 0.0
            while time.monotonic() < end:
                if time.monotonic() >= next_target:
                    target.header.stamp = node.get_clock().now().to_msg()
                    target_pub.publish(target)
                    next_target = time.monotonic() + 1.0 / rate
                    v = _rss_mb(proc.pid)
                    if v is not None:
                        rss.append(v)
                ex.spin_once(timeout_sec=0.01)
        try:
            deadline = time.monotonic() + 30.0
            while not stamps and time.monotonic() < deadline:
                spin(0.2)
            if not stamps:
                raise RuntimeError('the planner published no command within 30 s')
            spin(2.0)
            base_rss = max(rss[-5:])
            first = len(stamps)
            t0 = time.monotonic()
            for m in msgs:
                obst_pub.publish(m)
                spin(0.3)
            spin(settle_s)
            seconds = time.monotonic() - t0
            during = stamps[first - 1:]
        finally:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(10)
            ex.shutdown()
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)
    gaps = [b - a for a, b in zip(during, during[1:])]
    return {'points': points, 'rings': [n for n, _ in rings], 'rate': rate,
            'seconds': seconds, 'commands': len(during) - 1,
            'expected': int(seconds * rate),
            'max_gap_periods': (max(gaps) * rate) if gaps else math.inf,
            'gaps_over_2_periods': sum(1 for g in gaps if g * rate > 2.0),
            'rss_before_mb': base_rss, 'rss_peak_mb': max(rss) if rss else None,
            'rss_end_mb': rss[-1] if rss else None,
            'planner_counts': {k: diag.get(k) for k in (
                'ticks', 'late_ticks', 'rejected_obstacles', 'repaired_obstacles', 'obstacles',
                'tick_time_max_ms')}}


def big_map(path: str, count: int, seed: int = 0) -> Dict[str, Any]:
    """
    Write a GeoJSON map of ``count`` random 8-gons on a 3 m grid (140,000: about 58 MB).

    :return: its size in MB and polygon count
    """
    import json
    rng = np.random.default_rng([seed, 7])
    side = int(math.ceil(math.sqrt(count)))
    ang = np.sort(rng.uniform(0, 2 * math.pi, (count, 8)), axis=1)
    rad = rng.uniform(0.4, 1.2, (count, 8))
    feats = []
    for k in range(count):
        cx, cy = 3.0 * (k % side), 3.0 * (k // side)
        ring = np.c_[cx + rad[k] * np.cos(ang[k]), cy + rad[k] * np.sin(ang[k])].tolist()
        ring.append(ring[0])
        feats.append({'type': 'Feature', 'properties': {'id': f'p{k}'},
                      'geometry': {'type': 'Polygon', 'coordinates': [ring]}})
    with open(path, 'w', encoding='utf-8') as f:
        json.dump({'type': 'FeatureCollection', 'features': feats}, f)
    return {'mb': os.path.getsize(path) / 1e6, 'polygons': count}


_LOADER = """
import json, resource, sys, time
from chase_planner.io.maps import load_map
from chase_planner.core.world import World
t0 = time.perf_counter(); data = load_map(sys.argv[1]); t1 = time.perf_counter()
world = World(data.polygons(), float(sys.argv[2])); t2 = time.perf_counter()
print(json.dumps({"load_s": t1 - t0, "world_s": t2 - t1, "obstacles": len(world.obstacles),
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))
"""


def loader_cost(count: int, seed: int = 0, radius: float = 0.0) -> Dict[str, Any]:
    """Measure load_map and the World build of a :func:`big_map` in a fresh process."""
    import json
    import subprocess
    import sys
    import tempfile
    with tempfile.TemporaryDirectory(prefix='chase-reliability-') as tmp:
        path = os.path.join(tmp, 'big.geojson')
        out = big_map(path, count, seed)
        run = subprocess.run([sys.executable, '-c', _LOADER, path, str(radius)],
                             capture_output=True, text=True, timeout=600)
        if run.returncode != 0:
            return dict(out, error=(run.stderr.strip().splitlines() or ['?'])[-1][:300])
        out.update(json.loads(run.stdout))
    return out


def nodes(sizes: Dict[str, int], seed: int = 0) -> Dict[str, Any]:
    """Run the node part at ``sizes``: the planner flood, recorder SIGKILLs, the loader."""
    from chase_planner.bench.recorder import kill_trials
    _LOG.info('nodes: planner flood of %d-point polygons', sizes['flood_points'])
    out = {'flood': planner_flood(sizes['flood_points'], seed=seed,
                                  settle_s=10.0 if sizes['flood_points'] >= 100000 else 4.0)}
    _LOG.info('nodes: %d recorder SIGKILLs', sizes['kills'])
    short = sizes['kills'] < 5
    out['kills'] = kill_trials(sizes['kills'], min_s=0.5 if short else 1.0,
                               max_s=1.0 if short else 4.0, seed=1)
    out['kills'].pop('trials', None)
    out['kills']['count'] = sizes['kills']
    _LOG.info('nodes: loading a map of %d polygons', sizes['map_polygons'])
    out['loader'] = loader_cost(sizes['map_polygons'], seed)
    return out


# --- the whole suite and its report ------------------------------------------------------------

def run_reliability(quick: bool = False, parts: Sequence[str] = ('sweep', 'fuzz', 'nodes'),
                    seed: int = 0, workers: Optional[int] = None, main: Any = None
                    ) -> Dict[str, Any]:
    """
    Run the chosen parts at full or quick size (:data:`SIZES`); return their counts.

    :param quick: the quick sizes
    :param parts: any of ``sweep``, ``fuzz``, ``nodes``
    :param seed: the seed of every part
    :param workers: sweep processes (default: the CPUs this process may use)
    :param main: ``chase``'s main function for the bag fuzzer (see :func:`fuzz_bag_files`)
    """
    sizes = SIZES['quick' if quick else 'full']
    out: Dict[str, Any] = {'quick': quick, 'seed': seed, 'sizes': dict(sizes)}
    if 'sweep' in parts:
        _LOG.info('sweep: %d worlds x %d methods x %d ticks', sizes['worlds'],
                  len(ALL_METHODS), sizes['ticks'])
        out['sweep'] = sweep(sizes['worlds'], sizes['ticks'], seed,
                             workers if workers is not None else _workers())
    if 'fuzz' in parts:
        out['fuzz'] = fuzz(sizes, seed, main)
    if 'nodes' in parts:
        out['nodes'] = nodes(sizes, seed)
    return out


def _met(ok: bool) -> str:
    return 'met' if ok else '**not met**'


def _fuzz_row(item: str, what: str, c: Dict[str, Any]) -> str:
    return (f'| {item} | {what} | {c["tried"]:,} | {c["refused"]:,} | {c["accepted"]:,} | '
            f'{c["violations"]:,} | {c["tracebacks"]:,} |')


def to_markdown(r: Dict[str, Any]) -> str:
    """Return the report of a :func:`run_reliability` result (docs/reliability.md)."""
    lines = ['## Goals', '', '| goal | result |', '|---|---|']
    goals: List[Tuple[str, str]] = []
    s = r.get('sweep')
    if s:
        v = s['violations']
        wrong = v['false_unreachable'] + v['missed_unreachable'] + v['false_capture']
        goals += [('0 false verdicts with the guard on',
                   f'{v["false_unreachable"]} false UNREACHABLE, {v["missed_unreachable"]} '
                   f'missed, {v["false_capture"]} wrong captures: '
                   f'{_met(wrong == 0)}'),
                  ('0 non-finite outputs', f'{v["nonfinite"]}: {_met(v["nonfinite"] == 0)}'),
                  ('clearance >= r in every tick',
                   f'{v["clearance"]} short, {v["inside"]} inside (r = 0), worst ratio '
                   f'{s["worst_clearance_ratio"] or math.nan:.6f}: '
                   f'{_met(v["clearance"] + v["inside"] == 0)}')]
    f = r.get('fuzz')
    if f:
        counted = [f['targets']['pursuer_tick'], f['targets']['point_from_pose'], f['polygons'],
                   f['maps']['parse_map'], f['maps']['load_map'], f['params']['values_classes'],
                   f['params']['spec_parse'], f['node_params']['at_start'],
                   f['node_params']['at_run_time']]
        tb = sum(c['tracebacks'] for c in counted) + f['bags'].get('tracebacks', 0)
        bad = sum(c['violations'] for c in counted) + f['bags'].get('violations', 0)
        goals.append(('0 tracebacks, every refusal one line, nothing changed on refusal',
                      f'{tb} tracebacks, {bad} contract violations: {_met(tb + bad == 0)}'))
    n = r.get('nodes')
    if n:
        fl, k = n['flood'], n['kills']
        goals.append(('no tick gap over 2 periods while 100k-point polygons arrive',
                      f'largest gap {fl["max_gap_periods"]:.1f} periods ({fl["points"]:,}-point '
                      f'polygons): {_met(fl["max_gap_periods"] <= 2.0)}'))
        goals.append((f'recorder SIGKILL x {k["count"]}: every bag repaired, nothing older than '
                      '0.5 s lost',
                      f'repaired {k["all_repaired"]}, oldest lost {k["max_oldest_lost_age_s"]:.2f}'
                      f' s: {_met(k["all_repaired"] and k["max_oldest_lost_age_s"] <= 0.5)}'))
    lines += [f'| {g} | {res} |' for g, res in goals]
    if s:
        v = s['violations']
        lines += ['', '## Sweep (items 1, 2, 5)', '',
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
        lines += [f'- {e}' for e in s['examples']]
    if f:
        lines += ['', '## Fuzzers (items 3, 6, 7)', '',
                  'Contract: no traceback and no unexpected exception type; a refusal is one '
                  'line of at most 300 characters; nothing changes state on refusal.', '',
                  '| item | input | tried | refused | accepted | violations | tracebacks |',
                  '|---|---|---|---|---|---|---|',
                  _fuzz_row('7', 'targets: Pursuer.tick', f['targets']['pursuer_tick']),
                  _fuzz_row('2, 7', 'poses: conversions.point_from_pose',
                            f['targets']['point_from_pose']),
                  _fuzz_row('4, 7', 'polygons: ObstacleStore.apply', f['polygons']),
                  _fuzz_row('3', 'GeoJSON documents: parse_map', f['maps']['parse_map']),
                  _fuzz_row('3', 'GeoJSON files: load_map', f['maps']['load_map']),
                  _fuzz_row('7', 'parameters: values classes', f['params']['values_classes']),
                  _fuzz_row('7', 'parameters: Spec.parse', f['params']['spec_parse']),
                  _fuzz_row('3, 7', 'parameters: node start', f['node_params']['at_start']),
                  _fuzz_row('3, 7', 'parameters: set_parameters', f['node_params']['at_run_time'])]
        b = f['bags']
        if b.get('available'):
            lines.append(f'| 6 | damaged bags x 7 entry points | {b["variants"]:,} bags, '
                         f'{b["runs"]:,} runs | exit codes {b["codes"]} | | {b["violations"]} | '
                         f'{b["tracebacks"]} |')
        else:
            lines.append('| 6 | damaged bags | not available in this version | | | | |')
        for c in [*f['targets'].values(), f['polygons'], *f['maps'].values(),
                  *f['params'].values(), *f['node_params'].values(), b]:
            lines += [f'- {e}' for e in c.get('examples', [])]
    if n:
        fl, k, ld = n['flood'], n['kills'], n['loader']
        lines += ['', '## Nodes (item 4) and the recorder', '',
                  f'A planner at {fl["rate"]:g} Hz in its own process while ten '
                  f'{fl["points"]:,}-point polygons, a {fl["points"]:,}-point circle and a '
                  '150-vertex random self-intersecting ring arrive on `obstacles` (one every '
                  "0.3 s): the gaps are read from the commands' stamps.", '',
                  f'- commands received {fl["commands"]} of {fl["expected"]} expected in '
                  f'{fl["seconds"]:.1f} s; largest gap {fl["max_gap_periods"]:.1f} periods; gaps '
                  f'over 2 periods: {fl["gaps_over_2_periods"]}',
                  f'- planner RSS {fl["rss_before_mb"]:.0f} MB before, {fl["rss_peak_mb"]:.0f} MB '
                  'at peak',
                  f'- recorder SIGKILL x {k["count"]} at 500 msg/s: every bag repaired: '
                  f'{k["all_repaired"]}; oldest lost message {k["max_oldest_lost_age_s"]:.2f} s; '
                  f'lost before the last second: {k["lost_before_last_second"]}', '',
                  "## The loader's cost (item 4)", '']
        if 'error' in ld:
            lines.append(f'A map of {ld["polygons"]:,} polygons ({ld["mb"]:.0f} MB): '
                         f'failed: {ld["error"]}')
        else:
            lines.append(f'A map of {ld["polygons"]:,} random 8-gons ({ld["mb"]:.0f} MB): '
                         f'load_map {ld["load_s"]:.1f} s, World build {ld["world_s"]:.1f} s, '
                         f'peak {ld["peak_mb"]:.0f} MB (one process).')
    lines += ['', '## Item 8 (a flaky test under load)', '',
              'Not measured by this command: the suite has no timed asserts, replay reproduces '
              'bags recorded under load (test/test_replay_recorded.py), and the test-size suite '
              '(test/test_reliability_suite.py) is run five times in a row under two busy loops '
              'when this report is renewed.']
    return '\n'.join(lines) + '\n'
