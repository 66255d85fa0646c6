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
When a node's worker threads may run without slowing its tick (docs/design.md section 25).

A worker thread (the World builder, the obstacle markers) runs Python, and while it holds the
GIL the tick waits for it; on a loaded machine the worker is also preempted while it holds the
GIL, and the tick then waits for the operating system to run the worker again (measured: tick
p99 5 to 11 times the p99 without scans, almost all of it in ticks that ran beside a worker's
job). :class:`TickWindow` lets a worker start a job only in the gap between two ticks: the tick
calls :meth:`TickWindow.done` when it ends; a worker calls :meth:`TickWindow.wait` with the job's
expected duration (the longest of its recent ones, :class:`Durations`), which returns once the
job fits before the next tick is due (and :meth:`TickWindow.next_gap` tells a worker with
nothing to do when to look again). A job longer than the gap starts just after a tick (it
cannot fit anywhere), and a worker never waits longer than ``MAX_WAIT``: a node whose ticks
stopped does not stop its workers. No rclpy.
"""

from collections import deque
import threading
import time
from typing import Callable, Deque, Optional, Tuple

__all__ = ['Durations', 'MAX_WAIT', 'TickWindow']

#: the longest a worker waits for a gap, s
MAX_WAIT = 0.5
#: a job is started only this long before the next tick is due at the latest, s
MARGIN = 0.002
#: "just after a tick": a job that fits no gap starts within this share of a period of its end
JUST_AFTER = 0.25


class Durations:
    """
    The expected duration of a kind of job: the longest of its last few, s.

    :param keep: how many durations are kept
    """

    def __init__(self, keep: int = 5) -> None:
        self._last: Deque[float] = deque(maxlen=keep)

    def add(self, seconds: float) -> None:
        """Record one job's duration."""
        self._last.append(seconds)

    @property
    def expected(self) -> float:
        """Return the expected duration (0 before the first job)."""
        return max(self._last, default=0.0)


class TickWindow:
    """
    The gaps between a node's ticks, for its worker threads.

    The tick only records when it started and ended (:meth:`done`: two numbers, no lock and
    no notification: waking a worker from inside the tick would hand it the GIL there); a
    worker that must wait sleeps until the next tick is predicted to have ended and looks
    again.

    :param period: the tick period, s
    :param clock: a monotonic clock, s (``time.perf_counter``, as the tick times itself)
    :param sleep: sleeps that many seconds (tests pass their own)
    """

    def __init__(self, period: float, clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self.period = float(period)
        self._clock = clock
        self._sleep = sleep
        #: (when the last tick ended, when the next is due, how long the last took); None
        #: before the first tick. Replaced whole, so a worker always reads one tick's values
        self._last: Optional[Tuple[float, float, float]] = None
        self._turn = threading.Lock()         # one worker's job at a time
        self.waited = 0.0                     # seconds the workers waited, in all

    def set_period(self, period: float) -> None:
        """Take a new tick rate (a run-time parameter change)."""
        self.period = float(period)

    def done(self, started: float) -> None:
        """
        Say that a tick ended; it started at ``started`` (on the window's clock).

        :param started: the tick's start, s
        """
        end = self._clock()
        self._last = (end, started + self.period, end - started)

    def fits(self, need: float) -> bool:
        """Return True when a job of ``need`` seconds may start now."""
        return self._fits(need, self._clock(), self._last)

    def _fits(self, need: float, now: float, last) -> bool:
        if last is None:
            return True                       # no ticks yet: nothing to spare
        end, due, _ = last
        if now > due + self.period:
            return True                       # the ticks stopped (or one runs very late)
        if now < end:
            return False
        if now + need + MARGIN <= due:
            return True                       # it fits before the next tick
        # longer than the gap between ticks: start it just after a tick (it cannot fit)
        return need + MARGIN > due - end and now - end <= JUST_AFTER * self.period

    def next_gap(self) -> float:
        """Return the seconds until the next tick is predicted to have ended (>= 0)."""
        last, now = self._last, self._clock()
        if last is None:
            return 0.0
        _, due, took = last
        return max(due + took + MARGIN - now, MARGIN)

    def wait(self, need: float, stopped: Callable[[], bool] = lambda: False) -> bool:
        """
        Block until a job of ``need`` seconds may start (at most ``MAX_WAIT``), and take the turn.

        One worker's job at a time: two jobs in one gap would share the cores and outlast it.

        :param need: the job's expected duration, s
        :param stopped: returns True when the worker is being stopped (then return at once)
        :return: True when the turn was taken: give it back with :meth:`release`
        """
        start = self._clock()
        held = False
        while not stopped():
            now = self._clock()
            late = now - start >= MAX_WAIT
            if (late or self._fits(need, now, self._last)) and self._turn.acquire(blocking=False):
                held = True
                break
            if late:
                break
            self._sleep(max(1e-4, min(self.next_gap(), MAX_WAIT - (now - start))))
        self.waited += self._clock() - start
        return held

    def release(self, held: bool) -> None:
        """End a job started after :meth:`wait` (``held``: what it returned)."""
        if held:
            self._turn.release()
