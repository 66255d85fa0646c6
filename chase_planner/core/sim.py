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
import time
from typing import Any, Callable, Dict, List, Optional

from chase_planner.core.estimate import Estimate, Tracker
from chase_planner.core.geometry import Point, polyline_length
from chase_planner.core.params import Intercept
from chase_planner.core.pursuit import PlannerConfig, Pursuer
from chase_planner.core.status import Outcome, Status, VERDICTS
from chase_planner.core.target import Motion
from chase_planner.core.trace import make_trace, Trace, trace_tick
from chase_planner.core.world import World

__all__ = ['Outcome', 'run_sim', 'SimResult']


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
                'method': self.trace['method'], 'final_state': last['state']}


def run_sim(world: World, config: PlannerConfig, chaser: Point, motion: Motion,
            max_ticks: int, robot_radius: float = 0.0,
            clock: Optional[Callable[[], float]] = None,
            estimator: Optional[Callable[[float], Optional[Estimate]]] = None) -> SimResult:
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
    """
    clock = clock or time.perf_counter
    pursuer = Pursuer(world, config, chaser)
    ticks = [trace_tick(0, motion.position, pursuer.position, Status.IDLE,
                        [pursuer.position], motion.position, 'target')]
    seconds: List[float] = []
    outcome = Outcome.TIMEOUT
    lead = config.intercept == Intercept.LEAD.value
    tracker = Tracker(config.measurement_noise, config.process_noise, config.gate)
    for k in range(1, max_ticks + 1):
        sensed = motion.position
        now = k / config.tick_rate
        t0 = clock()
        estimate = None
        if lead and estimator is not None:
            estimate = estimator(now)
        elif lead:
            tracker.observe(sensed, now)
            estimate = tracker.at(now)
        result = pursuer.tick(sensed, estimate)
        seconds.append(clock() - t0)
        ticks.append(trace_tick(k, sensed, result.position, result.status, result.moved,
                                result.aim if result.aim is not None else sensed,
                                result.aim_kind))
        if result.status in VERDICTS:
            outcome = Outcome.of(result.status)
            break
        motion.set_chaser(result.position)
        motion.step()
    trace = make_trace(config.method, config.chaser_step, getattr(motion, 'max_step', 0.0),
                       config.capture_radius, robot_radius, outcome.value, ticks)
    return SimResult(trace, seconds)
