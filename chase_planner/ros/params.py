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
The ROS side of the parameter tables of ``chase_planner.core.params``.

A node hands its table and its values class to :class:`ParameterSet`: every spec becomes a
declared parameter with a ParameterDescriptor (description with unit, range, choices,
read-only) made by :func:`descriptor`; the values are loaded into the frozen dataclass, whose
constructor validates them. At run time the on-set-parameters callback builds the candidate
dataclass and refuses the change (value unchanged) when it is invalid, and the post-set callback
swaps the whole object. A bad value at start raises :class:`ParamError` with one clear line.
"""

from typing import Any, Callable, Dict, Generic, List, Optional, Sequence, TypeVar

from chase_planner.core.geo import frame_from_values, LocalFrame
from chase_planner.core.params import ParamError, Spec, unknown_names
from chase_planner.io.maps import load_map, MapData
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter

__all__ = ['datum_of', 'declare', 'descriptor', 'load_map_param', 'override', 'ParamError',
           'ParameterSet']

T = TypeVar('T')


def descriptor(spec: Spec) -> ParameterDescriptor:
    """Return the ParameterDescriptor of one parameter."""
    d = ParameterDescriptor(description=spec.doc, read_only=spec.read_only)
    words = [spec.constraints] if spec.constraints else []
    if spec.choices:
        words.append(spec.range_text())
    if spec.lo is not None and spec.is_array:
        words.append(f'each value in [{spec.lo:g}, {spec.hi:g}]')
    elif spec.lo is not None and spec.kind is int:
        d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi), step=0)]
    elif spec.lo is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.lo),
                                                     to_value=float(spec.hi), step=0.0)]
    d.additional_constraints = '; '.join(words)
    return d


def _plain(value: Any) -> Any:
    """Return a parameter value as a plain Python value (arrays as tuples)."""
    if isinstance(value, (str, bool, int, float)) or value is None:
        return value
    return tuple(value)


def _coerce_override(overrides: Dict[str, Parameter], spec: Spec) -> None:
    """Let an integer override of a double parameter count as a double (``-p speed:=1``)."""
    o = overrides.get(spec.name)
    if o is None or spec.kind is not float:
        return
    if not spec.is_array and o.type_ == Parameter.Type.INTEGER:
        overrides[spec.name] = Parameter(spec.name, Parameter.Type.DOUBLE, float(o.value))
    elif spec.is_array and o.type_ == Parameter.Type.INTEGER_ARRAY:
        overrides[spec.name] = Parameter(spec.name, Parameter.Type.DOUBLE_ARRAY,
                                         [float(v) for v in o.value])


Defaults = Callable[[Dict[str, Any]], Dict[str, Any]]


def _declare_one(node: Node, spec: Spec, default: Any, overrides: Dict[str, Parameter]) -> Any:
    _coerce_override(overrides, spec)
    try:
        param = node.declare_parameter(spec.name, list(default) if spec.is_array else default,
                                       descriptor(spec))
    except ParameterException as exc:
        override = overrides.get(spec.name)
        shown = override.value if override is not None else '?'
        why = (f'must be {spec.type_text()}' if 'type' in type(exc).__name__.lower()
               else spec.range_text())
        raise spec.error(shown, why) from None
    return _plain(param.value)


def declare(node: Node, specs: Sequence[Spec], defaults: Optional[Defaults] = None,
            first: Sequence[str] = ()) -> Dict[str, Any]:
    """
    Declare every parameter of ``specs`` on ``node`` and return the values.

    :param node: the node
    :param specs: the parameter table
    :param defaults: called with the values of the ``first`` parameters; returns defaults
        that replace the specs' own for the other parameters (a map's scenario)
    :param first: the parameters declared before ``defaults`` is called
    :return: name -> plain value (overrides taken into account)
    :raises ParamError: an override of the wrong type or out of range, as one line

    An integer given for a double parameter (``-p chaser_speed:=2``) is taken as a double.
    """
    overrides = getattr(node, '_parameter_overrides', {})
    values = {s.name: _declare_one(node, s, s.default, overrides) for s in specs
              if s.name in first}
    given = dict(defaults(dict(values))) if defaults is not None else {}
    values.update({s.name: _declare_one(node, s, given.get(s.name, s.default), overrides)
                   for s in specs if s.name not in first})
    for name, close in unknown_names(specs, overrides).items():
        hint = f"; did you mean '{close}'?" if close else ''
        node.get_logger().warning(f"unknown parameter '{name}' ignored{hint}")
    return values


def override(node: Node, name: str) -> Any:
    """Return the value parameter ``name`` was given at start (``-p``, a params file), or None."""
    o = getattr(node, '_parameter_overrides', {}).get(name)
    return None if o is None else _plain(o.value)


def datum_of(values: Any) -> Optional[LocalFrame]:
    """
    Return the map frame of ``datum_latitude`` / ``datum_longitude`` (a mapping or parameters).

    None when unset, or when the values are bad (the parameter check names them).
    """
    get = values.get if isinstance(values, dict) else lambda k: getattr(values, k)
    try:
        return frame_from_values(float(get('datum_latitude')), float(get('datum_longitude')))
    except (TypeError, ValueError):
        return None


def load_map_param(path: str, crs: str = '', frame: Optional[LocalFrame] = None,
                   grid: Any = None) -> MapData:
    """
    Return the map of a ``map_file`` parameter ('' gives an empty map without a scenario).

    :param path: the GeoJSON file (or map_server YAML)
    :param crs: the ``map_crs`` parameter (the CRS of a file without a crs member)
    :param frame: the map frame a geographic map is projected into (None: about its centre)
    :param grid: for a map_server YAML, the ``GridOptions`` (default: the specs' defaults)
    :raises ParamError: the file cannot be read or is not a valid map (one line)
    """
    if not path:
        return MapData(())
    try:
        return load_map(path, crs, frame, grid)
    except (OSError, ValueError) as exc:
        raise ParamError(f"parameter 'map_file' = {path!r}: {exc}") from None


class ParameterSet(Generic[T]):
    """
    The declared parameters of one node, loaded into a frozen dataclass and kept valid.

    :param node: the node
    :param specs: the parameter table
    :param build: makes the dataclass from name -> value; raises :class:`ParamError`
    :param check: extra validation of a run-time change ``(old, new) -> reason or None``;
        a reason refuses the change
    :param on_change: called with ``(old, new)`` after a change was accepted and swapped in
    :param defaults: defaults from the ``first`` parameters' values (see :func:`declare`)
    :param first: the parameters ``defaults`` depends on
    """

    def __init__(self, node: Node, specs: Sequence[Spec], build: Callable[..., T],
                 check: Optional[Callable[[T, T], Optional[str]]] = None,
                 on_change: Optional[Callable[[T, T], None]] = None,
                 defaults: Optional[Defaults] = None, first: Sequence[str] = ()) -> None:
        self._node = node
        self._specs = tuple(specs)
        self._build = build
        self._check = check
        self._on_change = on_change
        self._value: T = build(**declare(node, self._specs, defaults, first))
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
