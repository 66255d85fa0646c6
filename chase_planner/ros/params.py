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
Node parameters in one place: a table of specs per node, a frozen dataclass per node.

Each node declares its table with :class:`ParameterSet`: every parameter gets its default and a
ParameterDescriptor (description, range, read-only where a change at run time makes no sense).
The values are loaded into a frozen dataclass whose constructor validates them; at run time the
on-set-parameters callback builds the candidate dataclass and refuses the change (value
unchanged) when it is invalid, and the post-set callback swaps the whole object. A bad value at
start raises :class:`ParamError` with one clear line.
"""

from dataclasses import dataclass, fields
import difflib
import math
from typing import (Any, Callable, Dict, Generic, List, Mapping, Optional, Sequence, Tuple,
                    TypeVar)

from chase_planner.core.target import MOTIONS
from chase_planner.errors import UsageError
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter

_BIG = 1e6


class ParamError(UsageError):
    """A parameter value that cannot be used; the message is one line naming the parameter."""


@dataclass(frozen=True)
class Spec:
    """
    One parameter: name, default (its type is the parameter's type), description, range.

    :param name: parameter name (docs/design.md section 5.3)
    :param default: default value; bool, int, float, str or a list of floats
    :param description: what it means, with its unit
    :param lo: lower end of the range (inclusive) for int and float parameters
    :param hi: upper end of the range (inclusive) for int and float parameters
    :param read_only: True when a change at run time makes no sense
    :param constraints: further constraints in words (choices, array layout)
    """

    name: str
    default: Any
    description: str
    lo: Optional[float] = None
    hi: Optional[float] = None
    read_only: bool = False
    constraints: str = ''

    def descriptor(self) -> ParameterDescriptor:
        """Return the ParameterDescriptor of this parameter."""
        d = ParameterDescriptor(description=self.description, read_only=self.read_only)
        text = self.constraints
        if self.lo is not None and isinstance(self.default, bool):
            raise TypeError(f'{self.name}: a bool parameter has no range')
        if self.lo is not None and isinstance(self.default, int):
            d.integer_range = [IntegerRange(from_value=int(self.lo), to_value=int(self.hi),
                                            step=0)]
        elif self.lo is not None and isinstance(self.default, float):
            d.floating_point_range = [FloatingPointRange(from_value=float(self.lo),
                                                         to_value=float(self.hi), step=0.0)]
        elif self.lo is not None:
            text = (text + '; ' if text else '') + f'each value in [{self.lo}, {self.hi}]'
        d.additional_constraints = text
        return d

    def range_text(self) -> str:
        """Return the range or the constraints in words, for messages."""
        if self.lo is not None:
            return f'must be in [{self.lo:g}, {self.hi:g}]'
        return self.constraints or 'invalid'


def _check_range(spec: Spec, value: Any) -> None:
    if spec.lo is None:
        return
    values = value if isinstance(value, (tuple, list)) else (value,)
    for v in values:
        if not (isinstance(v, (int, float)) and math.isfinite(v) and spec.lo <= v <= spec.hi):
            raise ParamError(f"parameter '{spec.name}' = {value!r} {spec.range_text()} "
                             f'({spec.description})')


def _check(specs: Sequence[Spec], obj: Any) -> None:
    by_name = {s.name: s for s in specs}
    for f in fields(obj):
        _check_range(by_name[f.name], getattr(obj, f.name))


def _bad(spec: Spec, value: Any, why: str) -> ParamError:
    return ParamError(f"parameter '{spec.name}' = {value!r}: {why} ({spec.description})")


def _check_frame(specs: Sequence[Spec], frame_id: str) -> None:
    if not frame_id or any(c.isspace() for c in frame_id) or frame_id.startswith('/'):
        spec = next(s for s in specs if s.name == 'frame_id')
        raise _bad(spec, frame_id, 'must be a non-empty frame name without spaces or a '
                   'leading slash')


def _method_names() -> Tuple[str, ...]:
    from chase_planner.core.avoidance import METHODS  # importing it registers every method
    return tuple(sorted(METHODS))


# --- planner ---------------------------------------------------------------------------------

PLANNER_SPECS: Tuple[Spec, ...] = (
    Spec('method', 'shortest_leap', 'obstacle avoidance method', constraints=(
        'shortest_leap | iterative_recovery, or another method registered in the core')),
    Spec('chaser_speed', 1.0, 'chaser speed, m/s; the step per tick is chaser_speed / tick_rate',
         1e-3, 1e3),
    Spec('tick_rate', 10.0, 'planning ticks per second, Hz', 0.1, 1e4),
    Spec('capture_radius', 0.3, 'the target is captured within this distance, m', 0.0, 1e3),
    Spec('pendulum_threshold', 5, 'shortest_leap: direction flips on one obstacle before the '
         'direction is locked (0: never)', 0, 1000000),
    Spec('robot_radius', 0.0, 'obstacles are inflated by this radius, m', 0.0, 100.0),
    Spec('target_timeout', 1.0, 'a target older than this is lost (TARGET_LOST), s',
         1e-3, 3600.0),
    Spec('frame_id', 'map', 'frame of every pose, path and obstacle', read_only=True,
         constraints='a frame name; inputs in another frame are dropped'),
    Spec('reachability_guard', True, 'report UNREACHABLE at once when chaser and target lie in '
         'different free-space regions (false: the behaviour of the paper)'),
    Spec('pose_feedback', False, 'plan from chaser/pose instead of integrating the commands',
         read_only=True),
    Spec('start_x', 0.0, 'chaser start x, m', -_BIG, _BIG, read_only=True),
    Spec('start_y', 0.0, 'chaser start y, m', -_BIG, _BIG, read_only=True),
    Spec('map_file', '', 'GeoJSON obstacle map loaded at start and on change (empty: none); '
         'obstacles from the obstacles topic are added', constraints='a readable GeoJSON file'),
    Spec('grid_resolution', 0.25, 'grid-based methods (dstar_lite): cell size, m', 1e-3, 100.0),
)


@dataclass(frozen=True)
class PlannerParams:
    """Validated parameters of the planner node."""

    method: str = 'shortest_leap'
    chaser_speed: float = 1.0
    tick_rate: float = 10.0
    capture_radius: float = 0.3
    pendulum_threshold: int = 5
    robot_radius: float = 0.0
    target_timeout: float = 1.0
    frame_id: str = 'map'
    reachability_guard: bool = True
    pose_feedback: bool = False
    start_x: float = 0.0
    start_y: float = 0.0
    map_file: str = ''
    grid_resolution: float = 0.25

    def __post_init__(self) -> None:
        _check(PLANNER_SPECS, self)
        _check_frame(PLANNER_SPECS, self.frame_id)
        methods = _method_names()
        if self.method not in methods:
            raise _bad(PLANNER_SPECS[0], self.method, 'unknown method, one of '
                       + ', '.join(methods))

    @property
    def chaser_step(self) -> float:
        """Return h, the chaser step per tick (chaser_speed / tick_rate), m."""
        return self.chaser_speed / self.tick_rate

    @property
    def start(self) -> Tuple[float, float]:
        """Return the start position."""
        return (self.start_x, self.start_y)


# --- target emulator -------------------------------------------------------------------------

EMULATOR_SPECS: Tuple[Spec, ...] = (
    Spec('max_speed', 0.5, 'target maximum speed, m/s; the maximum step per tick is '
         'max_speed / rate', 0.0, 1e3),
    Spec('rate', 10.0, 'target steps per second, Hz', 0.1, 1e4),
    Spec('seed', 0, 'seed of the random walk', 0, 2 ** 31 - 1, read_only=True),
    Spec('start_x', 0.0, 'target start x, m', -_BIG, _BIG, read_only=True),
    Spec('start_y', 0.0, 'target start y, m', -_BIG, _BIG, read_only=True),
    Spec('frame_id', 'map', 'frame of the published pose and of accepted obstacles',
         read_only=True, constraints='a frame name'),
    Spec('motion', 'random_walk', 'target motion model', read_only=True,
         constraints=' | '.join(MOTIONS)),
    Spec('bounds', [-50.0, -50.0, 50.0, 50.0], 'area the target stays in, m', -_BIG, _BIG,
         read_only=True, constraints='[xmin, ymin, xmax, ymax] with xmin < xmax, ymin < ymax'),
    Spec('waypoints', [0.0, 0.0], 'waypoints motion: the points visited in turn, m',
         -_BIG, _BIG, read_only=True, constraints='[x0, y0, x1, y1, ...]'),
    Spec('map_file', '', 'GeoJSON obstacle map the target avoids (empty: none); obstacles from '
         'the obstacles topic are added', constraints='a readable GeoJSON file'),
    Spec('stop_on_capture', True, 'stop moving while chase/status is CAPTURED'),
)


@dataclass(frozen=True)
class EmulatorParams:
    """Validated parameters of the target emulator node."""

    max_speed: float = 0.5
    rate: float = 10.0
    seed: int = 0
    start_x: float = 0.0
    start_y: float = 0.0
    frame_id: str = 'map'
    motion: str = 'random_walk'
    bounds: Tuple[float, ...] = (-50.0, -50.0, 50.0, 50.0)
    waypoints: Tuple[float, ...] = (0.0, 0.0)
    map_file: str = ''
    stop_on_capture: bool = True

    def __post_init__(self) -> None:
        _check(EMULATOR_SPECS, self)
        _check_frame(EMULATOR_SPECS, self.frame_id)
        by_name = {s.name: s for s in EMULATOR_SPECS}
        if self.motion not in MOTIONS:
            raise _bad(by_name['motion'], self.motion, 'one of ' + ', '.join(MOTIONS))
        b = self.bounds
        if len(b) != 4 or not (b[0] < b[2] and b[1] < b[3]):
            raise _bad(by_name['bounds'], list(b), by_name['bounds'].constraints)
        if len(self.waypoints) < 2 or len(self.waypoints) % 2:
            raise _bad(by_name['waypoints'], list(self.waypoints),
                       by_name['waypoints'].constraints)

    @property
    def max_step(self) -> float:
        """Return a, the target maximum step per tick (max_speed / rate), m."""
        return self.max_speed / self.rate

    @property
    def start(self) -> Tuple[float, float]:
        """Return the start position."""
        return (self.start_x, self.start_y)

    @property
    def waypoint_list(self) -> List[Tuple[float, float]]:
        """Return the waypoints as points."""
        w = self.waypoints
        return [(w[i], w[i + 1]) for i in range(0, len(w) - 1, 2)]


# --- obstacle map ----------------------------------------------------------------------------

OBSTACLE_MAP_SPECS: Tuple[Spec, ...] = (
    Spec('map_file', '', 'GeoJSON obstacle map to publish (empty: none); a change replaces '
         'the published set', constraints='a readable GeoJSON file'),
    Spec('frame_id', 'map', 'frame of the published polygons', read_only=True,
         constraints='a frame name'),
)


@dataclass(frozen=True)
class ObstacleMapParams:
    """Validated parameters of the obstacle map node."""

    map_file: str = ''
    frame_id: str = 'map'

    def __post_init__(self) -> None:
        _check_frame(OBSTACLE_MAP_SPECS, self.frame_id)


# --- declaring and binding -------------------------------------------------------------------

T = TypeVar('T')


def _plain(value: Any) -> Any:
    """Return a parameter value as a plain Python value (arrays as tuples of floats)."""
    if isinstance(value, (str, bool, int, float)) or value is None:
        return value
    return tuple(float(v) for v in value)


def _type_hint(spec: Spec) -> str:
    d = spec.default
    if isinstance(d, bool):
        return 'true or false'
    if isinstance(d, int):
        return 'an integer'
    if isinstance(d, float):
        return 'a number'
    if isinstance(d, str):
        return 'a string'
    return 'an array of doubles (write [1.0, 2.0])'


def _coerce_override(overrides: Dict[str, Parameter], spec: Spec) -> None:
    """Let an integer override of a double parameter count as a double (``-p speed:=1``)."""
    o = overrides.get(spec.name)
    if o is None:
        return
    if isinstance(spec.default, float) and o.type_ == Parameter.Type.INTEGER:
        overrides[spec.name] = Parameter(spec.name, Parameter.Type.DOUBLE, float(o.value))
    elif (isinstance(spec.default, list) and spec.default
          and isinstance(spec.default[0], float) and o.type_ == Parameter.Type.INTEGER_ARRAY):
        overrides[spec.name] = Parameter(spec.name, Parameter.Type.DOUBLE_ARRAY,
                                         [float(v) for v in o.value])


def declare(node: Node, specs: Sequence[Spec]) -> Dict[str, Any]:
    """
    Declare every parameter of ``specs`` on ``node`` and return the values.

    :param node: the node
    :param specs: the parameter table
    :return: name -> plain value (overrides taken into account)
    :raises ParamError: an override of the wrong type or out of range, as one line

    An integer given for a double parameter (``-p chaser_speed:=2``) is taken as a double.
    """
    values: Dict[str, Any] = {}
    overrides = getattr(node, '_parameter_overrides', {})
    for spec in specs:
        _coerce_override(overrides, spec)
        try:
            param = node.declare_parameter(spec.name, spec.default, spec.descriptor())
        except ParameterException as exc:
            override = getattr(node, '_parameter_overrides', {}).get(spec.name)
            shown = override.value if override is not None else '?'
            if 'type' in type(exc).__name__.lower():
                why = f'must be {_type_hint(spec)}'
            else:
                why = spec.range_text()
            raise ParamError(f"parameter '{spec.name}' = {shown!r} {why} "
                             f'({spec.description})') from None
        values[spec.name] = _plain(param.value)
    known = {spec.name for spec in specs} | {'use_sim_time'}
    for name in sorted(set(overrides) - known):
        close = difflib.get_close_matches(name, sorted(known), n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ''
        node.get_logger().warning(f"unknown parameter '{name}' ignored{hint}")
    return values


class ParameterSet(Generic[T]):
    """
    The declared parameters of one node, loaded into a frozen dataclass and kept valid.

    :param node: the node
    :param specs: the parameter table
    :param build: makes the dataclass from name -> value; raises :class:`ParamError`
    :param check: extra validation of a run-time change ``(old, new) -> reason or None``;
        a reason refuses the change
    :param on_change: called with ``(old, new)`` after a change was accepted and swapped in
    """

    def __init__(self, node: Node, specs: Sequence[Spec], build: Callable[..., T],
                 check: Optional[Callable[[T, T], Optional[str]]] = None,
                 on_change: Optional[Callable[[T, T], None]] = None) -> None:
        self._node = node
        self._specs = tuple(specs)
        self._build = build
        self._check = check
        self._on_change = on_change
        self._value: T = build(**declare(node, self._specs))
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._on_post_set)

    @property
    def value(self) -> T:
        """Return the current validated parameters."""
        return self._value

    def _current(self) -> Dict[str, Any]:
        return {s.name: _plain(self._node.get_parameter(s.name).value) for s in self._specs}

    def _on_set(self, params: List[Parameter]) -> SetParametersResult:
        names = {s.name for s in self._specs}
        values = self._current()
        for p in params:
            if p.name in names:
                values[p.name] = _plain(p.value)
        try:
            candidate = self._build(**values)
        except (ParamError, TypeError, ValueError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        if self._check is not None:
            reason = self._check(self._value, candidate)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _on_post_set(self, params: List[Parameter]) -> None:
        old = self._value
        self._value = self._build(**self._current())
        if self._on_change is not None and self._value != old:
            self._on_change(old, self._value)


def as_mapping(obj: Any) -> Mapping[str, Any]:
    """Return the fields of a parameter dataclass as name -> value."""
    return {f.name: getattr(obj, f.name) for f in fields(obj)}
