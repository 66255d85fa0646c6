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
The fuzzers: malformed targets, polygons, GeoJSON documents, parameters and bags.

The contract is no traceback, a refusal of one line (<= 300 characters) of the expected type,
and no change of state on refusal. The damaged bags are
:mod:`~chase_planner.bench.reliability.bags`.
"""

from dataclasses import dataclass
import logging
import math
import os
from typing import Any, Dict, List, Optional, Tuple

from chase_planner.bench.reliability.bags import fuzz_bag_files
from chase_planner.bench.reliability.report import ALL_METHODS, met
from chase_planner.bench.reliability.sweeps import finite
from chase_planner.core.pursuit import PlannerConfig, Pursuer
from chase_planner.core.world import World
import numpy as np

__all__ = ['FuzzCounts', 'MAX_MESSAGE', 'NODE_CASES', 'fuzz', 'fuzz_maps', 'fuzz_node_params',
           'fuzz_params', 'fuzz_polygons', 'fuzz_targets', 'goals', 'section']

_LOG = logging.getLogger(__name__)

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
            if not finite(r):
                counts.violation(f'{_shown(value)}: accepted with a non-finite tick {r}')
            pursuer, twin = Pursuer(world, cfg, (0.0, 0.0)), Pursuer(world, cfg, (0.0, 0.0))
            continue
        if pursuer.position != before:
            counts.violation(f'{_shown(value)}: refused but the position moved')
        if pursuer.ticks != twin.ticks:
            counts.violation(f'{_shown(value)}: refused but counted as a tick')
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


# --- the report --------------------------------------------------------------------------------

def _row(item: str, what: str, c: Dict[str, Any]) -> str:
    return (f'| {item} | {what} | {c["tried"]:,} | {c["refused"]:,} | {c["accepted"]:,} | '
            f'{c["violations"]:,} | {c["tracebacks"]:,} |')


def goals(f: Dict[str, Any]) -> List[Tuple[str, str]]:
    """Return the fuzzers' row of the goals table: (goal, result)."""
    counted = [f['targets']['pursuer_tick'], f['targets']['point_from_pose'], f['polygons'],
               f['maps']['parse_map'], f['maps']['load_map'], f['params']['values_classes'],
               f['params']['spec_parse'], f['node_params']['at_start'],
               f['node_params']['at_run_time']]
    tb = sum(c['tracebacks'] for c in counted) + f['bags'].get('tracebacks', 0)
    bad = sum(c['violations'] for c in counted) + f['bags'].get('violations', 0)
    return [('0 tracebacks, every refusal one line, nothing changed on refusal',
             f'{tb} tracebacks, {bad} contract violations: {met(tb + bad == 0)}')]


def section(f: Dict[str, Any]) -> List[str]:
    """Return the fuzzers' section of the report (markdown lines, a blank line first)."""
    lines = ['', '## Fuzzers (items 3, 6, 7)', '',
             'Contract: no traceback and no unexpected exception type; a refusal is one '
             'line of at most 300 characters; nothing changes state on refusal.', '',
             '| item | input | tried | refused | accepted | violations | tracebacks |',
             '|---|---|---|---|---|---|---|',
             _row('7', 'targets: Pursuer.tick', f['targets']['pursuer_tick']),
             _row('2, 7', 'poses: conversions.point_from_pose',
                  f['targets']['point_from_pose']),
             _row('4, 7', 'polygons: ObstacleStore.apply', f['polygons']),
             _row('3', 'GeoJSON documents: parse_map', f['maps']['parse_map']),
             _row('3', 'GeoJSON files: load_map', f['maps']['load_map']),
             _row('7', 'parameters: values classes', f['params']['values_classes']),
             _row('7', 'parameters: Spec.parse', f['params']['spec_parse']),
             _row('3, 7', 'parameters: node start', f['node_params']['at_start']),
             _row('3, 7', 'parameters: set_parameters', f['node_params']['at_run_time'])]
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
    return lines
