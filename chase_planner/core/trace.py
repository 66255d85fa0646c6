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
A trace: one chase tick by tick, the value ``chase sim --trace`` writes (fixed keys).

A trace is a JSON object, so its value type is a :class:`~typing.TypedDict` whose keys are the
fixed ones (docs/design.md section 5); :func:`trace_tick` and :func:`make_trace` are the only
places that build one (``chase sim``, a bag's run, the benchmarks), and ``TRACE_KEYS`` /
``TICK_KEYS`` come from the types, so the keys are written once.
"""

from typing import Any, Iterable, List, Optional, Sequence, TypedDict

__all__ = ['AGENT_KEYS', 'AimTick', 'BodyTick', 'BodyTrace', 'make_trace', 'TICK_KEYS',
           'Trace', 'trace_tick', 'TRACE_KEYS', 'TraceTick']


class _TraceTickKeys(TypedDict):
    """
    One tick of a trace.

    ``target`` is the position sensed for the tick, ``chaser`` the position after it, ``state``
    the status word, ``moved`` the polyline travelled during it (starting where the previous
    tick ended). Tick 0 is the start.
    """

    tick: int
    target: List[float]
    chaser: List[float]
    state: str
    moved: List[List[float]]


class TraceTick(_TraceTickKeys, total=False):
    """
    One tick of a trace, with every agent (docs/design.md section 14).

    ``chasers`` and ``targets`` are every chaser's and target's position, ``assignment`` the
    target index each chaser chased (None: it held). A single chase writes them too (one of
    each, assignment ``[0]``); a trace of an older version may lack them.
    """

    chasers: List[List[float]]
    targets: List[List[float]]
    assignment: List[Optional[int]]


class AimTick(TraceTick, total=False):
    """
    A tick of a ``chase sim`` trace: also ``aim``, the point planned towards, and ``aim_kind``.

    ``aim_kind`` is ``target``, ``lead``, ``horizon``, ``closest``, ``maneuver`` or
    ``fleeing`` (docs/design.md section 13); both keys are optional in a trace (a bag's run has
    none).
    """

    aim: List[float]
    aim_kind: str


class BodyTick(AimTick, total=False):
    """
    A tick of a ``chase sim`` trace with the body (docs/design.md section 18).

    ``heading`` is the body's yaw after the tick (rad), ``cmd`` the velocity command held
    during it, [linear.x, linear.y, angular.z] in the body frame (m/s, m/s, rad/s), ``mode``
    the controller's word for it (``chase_planner.core.controller.Control``). Optional: older
    traces and a bag's run have none.
    """

    heading: float
    cmd: List[float]
    mode: str


class Trace(TypedDict):
    """A whole chase: the parameters it ran with, its outcome and its ticks."""

    method: str
    chaser_step: Optional[float]
    target_step: Optional[float]
    capture_radius: Optional[float]
    robot_radius: Optional[float]
    outcome: str
    ticks: List[TraceTick]


class BodyTrace(Trace, total=False):
    """A trace with the body: ``kinematics`` and ``stops`` (ticks without a safe command)."""

    kinematics: str
    stops: int


TRACE_KEYS = tuple(Trace.__annotations__)
TICK_KEYS = tuple(_TraceTickKeys.__annotations__)
#: the keys every tick gains with fleets (written by every trace builder; not required on read)
AGENT_KEYS = ('chasers', 'targets', 'assignment')


def _pt(p: Sequence[Any]) -> List[float]:
    return [float(p[0]), float(p[1])]


def trace_tick(tick: int, target: Sequence[float], chaser: Sequence[float], state: str,
               moved: Iterable[Sequence[float]], aim: Optional[Sequence[float]] = None,
               aim_kind: Optional[str] = None,
               chasers: Optional[Sequence[Sequence[float]]] = None,
               targets: Optional[Sequence[Sequence[float]]] = None,
               assignment: Optional[Sequence[Optional[int]]] = None,
               heading: Optional[float] = None, cmd: Optional[Sequence[float]] = None,
               mode: Optional[str] = None) -> TraceTick:
    """
    Return one tick of a trace (positions as lists of two floats); ``aim`` when given.

    ``heading``, ``cmd`` and ``mode`` (the body, docs/design.md section 18) when given.

    Without ``chasers``, ``targets`` and ``assignment`` the tick is one chaser's after one
    target: ``[chaser]``, ``[target]`` and ``[0]``.
    """
    out = TraceTick(tick=int(tick), target=_pt(target), chaser=_pt(chaser), state=str(state),
                    moved=[_pt(p) for p in moved],
                    chasers=[_pt(p) for p in (chasers if chasers is not None else [chaser])],
                    targets=[_pt(p) for p in (targets if targets is not None else [target])],
                    assignment=([None if j is None else int(j) for j in assignment]
                                if assignment is not None else [0]))
    if aim is not None:
        out = AimTick(**out, aim=_pt(aim), aim_kind=str(aim_kind or 'target'))
    if heading is not None:
        out = BodyTick(**out, heading=float(heading))
    if cmd is not None:
        out = BodyTick(**out, cmd=[float(c) for c in cmd])
    if mode is not None:
        out = BodyTick(**out, mode=str(mode))
    return out


def make_trace(method: str, chaser_step: Optional[float], target_step: Optional[float],
               capture_radius: Optional[float], robot_radius: Optional[float], outcome: str,
               ticks: List[TraceTick]) -> Trace:
    """Return a trace with the fixed keys."""
    return Trace(method=str(method), chaser_step=chaser_step, target_step=target_step,
                 capture_radius=capture_radius, robot_radius=robot_radius, outcome=outcome,
                 ticks=ticks)
