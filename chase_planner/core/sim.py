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

"""Headless chase loop: world, target motion, pursuer, ticks -> trace (docs/design.md sec. 5.6)."""

from dataclasses import dataclass
import math
import time
from typing import Any, Callable, Dict, List, Optional

from chase_planner.core.controller import Controller, holonomic_command, Trail
from chase_planner.core.estimate import Estimate, Tracker
from chase_planner.core.geometry import dist, Point, polyline_length
from chase_planner.core.kinematics import BodyState, integrate, plan_margin
from chase_planner.core.params import BodyParams, Intercept
from chase_planner.core.pursuit import PlannerConfig, Pursuer
from chase_planner.core.status import Outcome, Status, VERDICTS
from chase_planner.core.target import Motion
from chase_planner.core.trace import make_trace, Trace, trace_tick
from chase_planner.core.world import World

__all__ = ['Outcome', 'run_body_sim', 'run_sim', 'SimResult', 'tracking_path']


@dataclass(frozen=True)
class SimResult:
    """A finished run: the trace (fixed keys) and the per-tick planning times (seconds)."""

    trace: Trace
    tick_seconds: List[float]

    @property
    def outcome(self) -> str:
        """Return captured, unreachable or timeout."""
        return self.trace['outcome']

    @property
    def ticks(self) -> int:
        """Return the number of ticks run (tick 0, the start, not counted)."""
        return len(self.trace['ticks']) - 1

    def summary(self) -> Dict[str, Any]:
        """Return the one-line summary of ``chase sim``."""
        ticks = self.trace['ticks']
        moved = sum(polyline_length(t['moved']) for t in ticks[1:])
        target_path = sum(polyline_length((a['target'], b['target']))
                          for a, b in zip(ticks, ticks[1:]))
        last = ticks[-1]
        gap = polyline_length((last['chaser'], last['target']))
        return {'outcome': self.outcome, 'ticks': self.ticks, 'chaser_distance': moved,
                'target_distance': target_path, 'final_gap': gap,
                'method': self.trace['method'], 'final_state': last['state'],
                'kinematics': self.trace.get('kinematics', 'holonomic'),
                'stops': self.trace.get('stops', 0)}


def run_sim(world: World, config: PlannerConfig, chaser: Point, motion: Motion,
            max_ticks: int, robot_radius: float = 0.0,
            clock: Optional[Callable[[], float]] = None,
            estimator: Optional[Callable[[float], Optional[Estimate]]] = None,
            body: Optional[BodyParams] = None, yaw: Optional[float] = None) -> SimResult:
    """
    Run a chase until capture, an unreachable verdict or ``max_ticks``.

    Each tick the chaser senses the target where it stands, plans and moves; then the target
    takes its step (eqs. 1-2). Tick 0 records the start. Tick k is at time k / tick_rate s:
    the target filter sees each sensed position then, and with ``intercept: lead`` the tick
    aims at the intercept point of its estimate (docs/design.md section 13). The target is
    told where the chaser is before it steps (an evader flees from it).

    :param world: the obstacles the chaser sees (already inflated by ``robot_radius``).
    :param config: planning parameters.
    :param chaser: start of the chaser.
    :param motion: the target's motion model (it may see the un-inflated obstacles).
    :param max_ticks: the most ticks to run.
    :param robot_radius: recorded in the trace.
    :param clock: timer for per-tick planning time (``time.perf_counter`` by default); the
        trace does not depend on it.
    :param estimator: with lead, the estimate at a tick's time in place of the target filter's
        (the benchmark's oracle, which knows the target's true velocity); None: the filter.
    :param body: the chaser's body (docs/design.md section 18); None or holonomic: it moves as
        planned (its heading stays ``yaw``); diff_drive and ackermann: :func:`run_body_sim`.
    :param yaw: the body's start heading, rad (None: towards the target).
    """
    if yaw is None:
        yaw = _facing(chaser, motion.position)
    if body is not None and body.kinematics != 'holonomic':
        return run_body_sim(world, config, chaser, motion, max_ticks, body, yaw, robot_radius,
                            clock, estimator)
    clock = clock or time.perf_counter
    dt = 1.0 / config.tick_rate
    pursuer = Pursuer(world, config, chaser)
    ticks = [trace_tick(0, motion.position, pursuer.position, Status.IDLE,
                        [pursuer.position], motion.position, 'target', heading=yaw,
                        cmd=[0.0, 0.0, 0.0])]
    seconds: List[float] = []
    outcome = Outcome.TIMEOUT
    estimate_at = _estimator(config, estimator)
    for k in range(1, max_ticks + 1):
        sensed = motion.position
        t0 = clock()
        estimate = estimate_at(sensed, k / config.tick_rate)
        result = pursuer.tick(sensed, estimate)
        seconds.append(clock() - t0)
        cmd = holonomic_command(result.moved, yaw, dt)
        ticks.append(trace_tick(k, sensed, result.position, result.status, result.moved,
                                result.aim if result.aim is not None else sensed,
                                result.aim_kind, heading=yaw, cmd=cmd.as_list()))
        if result.status in VERDICTS:
            outcome = Outcome.of(result.status)
            break
        motion.set_chaser(result.position)
        motion.step()
    trace = make_trace(config.method, config.chaser_step, getattr(motion, 'max_step', 0.0),
                       config.capture_radius, robot_radius, outcome.value, ticks)
    trace.update(kinematics='holonomic', stops=0)
    return SimResult(trace, seconds)


def _facing(a: Point, b: Point) -> float:
    return math.atan2(b[1] - a[1], b[0] - a[0]) if dist(a, b) > 0.0 else 0.0


def _estimator(config: PlannerConfig,
               oracle: Optional[Callable[[float], Optional[Estimate]]]
               ) -> Callable[[Point, float], Optional[Estimate]]:
    """Return (sensed, time) -> the estimate a tick aims by (None without lead)."""
    lead = config.intercept == Intercept.LEAD.value
    tracker = Tracker(config.measurement_noise, config.process_noise, config.gate)

    def at(sensed: Point, now: float) -> Optional[Estimate]:
        if not lead:
            return None
        if oracle is not None:
            return oracle(now)
        tracker.observe(sensed, now)
        return tracker.at(now)
    return at


#: the statuses a body stops for (CAPTURED only once the body itself is within eps)
_HOLD = (Status.UNREACHABLE, Status.TARGET_LOST, Status.IDLE)
#: points per tick of the arc a body's trace records as ``moved``
_ARC_POINTS = 8


def tracking_path(world: World, path, aim: Optional[Point],
                  clear: Optional[Callable[[Point, Point], bool]] = None,
                  target: Optional[Point] = None) -> List[Point]:
    """
    Return the path the controller tracks: the tick's plan, then the aim when it is in sight.

    A direct step (CHASING) plans only one tick; the segment on to the aim, when free, gives the
    lookahead its length. A committed detour ends at its own last point. When the path reaches
    the aim and the aim is not the target (the target lies within the margin the method plans
    around, docs/design.md section 18.6, so the aim is the nearest point outside it), the path
    goes on to the target while that segment is free in the body's World: the body, checked
    against the obstacles grown by the robot radius only, drives the last stretch that the
    method's point chaser may not.

    :param clear: the test of a segment (default ``world.segment_free``; the controller's
        cached :meth:`~chase_planner.core.controller.Controller.segment_clear`).
    :param target: the sensed target.
    """
    out = list(path)
    clear = clear or world.segment_free
    if aim is None:
        return out
    if dist(out[-1], aim) > 1e-9:
        if not clear(out[-1], aim):
            return out
        out.append(tuple(aim))
    if target is not None and dist(aim, target) > 1e-9 and clear(out[-1], target):
        out.append(tuple(target))
    return out


def run_body_sim(world: World, config: PlannerConfig, chaser: Point, motion: Motion,
                 max_ticks: int, body: BodyParams, yaw: float = 0.0, robot_radius: float = 0.0,
                 clock: Optional[Callable[[], float]] = None,
                 estimator: Optional[Callable[[float], Optional[Estimate]]] = None
                 ) -> SimResult:
    """
    Run a chase with a diff_drive or ackermann body (docs/design.md section 18).

    The method plans for its exact chaser as ever (the paper's rules hold for that chaser's
    path), but only while the body is within the lookahead (``chaser_speed`` times
    ``lookahead_time``) of it along its trail (:class:`~chase_planner.core.controller.Trail`);
    else the planner waits. The controller turns the trail left to drive, the committed path
    and the aim in sight into a command within the limits
    (:class:`~chase_planner.core.controller.Controller`) and the body holds it for the tick
    (:func:`~chase_planner.core.kinematics.integrate`, exact). The body, not the plan, is
    captured: within eps of the tick's sensed target at the tick's end. ``moved`` is the arc,
    sampled; ``heading``, ``cmd`` and ``mode`` the body's; the trace's ``stops`` counts the
    ticks without a safe command. Times per tick include the controller's.
    """
    clock = clock or time.perf_counter
    dt = 1.0 / config.tick_rate
    eps = config.capture_radius
    ctl = Controller.of(world, body, config.chaser_speed, config.tick_rate)
    pursuer = Pursuer(world, config, chaser)
    margin = plan_margin(body)
    if margin > 0.0 and not world.empty:
        # a start within the margin walks out of it (chaser_in_obstacle), as after a new map
        pursuer.set_world(World(world.obstacles, robot_radius=margin))
    state = BodyState(pursuer.position[0], pursuer.position[1], yaw)
    trail = Trail(pursuer.position, config.chaser_speed * body.lookahead_time)
    ticks = [trace_tick(0, motion.position, state.position, Status.IDLE, [state.position],
                        motion.position, 'target', heading=yaw, cmd=[0.0, 0.0, 0.0],
                        mode='hold')]
    seconds: List[float] = []
    outcome = Outcome.TIMEOUT
    estimate_at = _estimator(config, estimator)
    result = None
    for k in range(1, max_ticks + 1):
        sensed = motion.position
        t0 = clock()
        estimate = estimate_at(sensed, k / config.tick_rate)
        trail.advance(state.position)
        if result is None or trail.length <= trail.lag or result.status in VERDICTS:
            result = pursuer.tick(sensed, estimate)
            trail.extend(result.moved)
        status = result.status
        hold = status in _HOLD or (status is Status.CAPTURED
                                   and dist(state.position, sensed) <= eps)
        ahead = tuple(result.path[len(result.moved):])
        path = tracking_path(world, trail.points + list(ahead), result.aim, ctl.segment_clear,
                             sensed)
        control = ctl.command(state, path, hold)
        seconds.append(clock() - t0)
        arc = [integrate(state, control.command, dt * i / _ARC_POINTS).position
               for i in range(_ARC_POINTS + 1)]
        state = integrate(state, control.command, dt)
        if status is not Status.UNREACHABLE:
            status = Status.CAPTURED if dist(state.position, sensed) <= eps else (
                Status.CHASING if status is Status.CAPTURED else status)
        ticks.append(trace_tick(k, sensed, state.position, status, arc,
                                result.aim if result.aim is not None else sensed,
                                result.aim_kind, heading=state.yaw,
                                cmd=control.command.as_list(), mode=control.mode))
        if status in VERDICTS:
            outcome = Outcome.of(status)
            break
        motion.set_chaser(state.position)
        motion.step()
    trace = make_trace(config.method, config.chaser_step, getattr(motion, 'max_step', 0.0),
                       config.capture_radius, robot_radius, outcome.value, ticks)
    trace.update(kinematics=str(body.kinematics), stops=ctl.stops)
    return SimResult(trace, seconds)
