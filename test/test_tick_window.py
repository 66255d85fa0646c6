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
The tick window: a worker's job starts only in a gap between ticks (docs/design.md section 25).

The clock is the test's own, so nothing here depends on how fast the machine is.
"""

import threading

from chase_planner.core.obstacles import ObstacleStore
from chase_planner.ros.tick_window import Durations, MARGIN, MAX_WAIT, TickWindow
from chase_planner.ros.world_builder import WorldBuilder
from shapely.geometry import box


class Clock:

    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_a_job_starts_only_where_it_fits_before_the_next_tick():
    clock = Clock()
    w = TickWindow(0.05, clock)
    assert w.fits(0.03)                    # no tick yet: nothing to spare
    w.done(started=clock.now - 0.001)      # a tick of 1 ms just ended; the next at +49 ms
    assert w.fits(0.03) and w.fits(0.046)
    clock.now += 0.03                      # 19 ms left
    assert w.fits(0.015) and not w.fits(0.02)
    clock.now += 0.019                     # the next tick is due (running): nothing starts
    assert not w.fits(0.0)
    # a job longer than any gap starts just after a tick, not later in the gap
    w.done(started=clock.now)
    assert w.fits(0.2)
    clock.now += 0.02
    assert not w.fits(0.2) and w.fits(0.01)
    # ticks that stopped (a node waiting for odometry) stop nobody
    clock.now += 0.2
    assert w.fits(0.2)


def test_wait_sleeps_until_the_next_tick_ended_and_never_longer_than_max_wait():
    clock, slept = Clock(), []
    w = None

    def sleep(seconds):                    # the next tick runs while the worker sleeps
        slept.append(seconds)
        due = w._last[1]
        clock.now += seconds
        if ticking and clock.now >= due + 0.001:
            w.done(started=due)

    ticking = True
    w = TickWindow(0.05, clock, sleep)
    w.done(started=clock.now - 0.001)      # a tick of 1 ms ended; the next is due in 49 ms
    clock.now += 0.045                     # 4 ms to go: a 20 ms job waits for that tick
    w.wait(0.02)
    assert len(slept) == 1 and abs(slept[0] - (0.004 + 0.001 + MARGIN)) < 1e-9
    assert w.fits(0.02) and abs(w.waited - slept[0]) < 1e-9
    # a tick that never ends (a slow one): MAX_WAIT bounds the wait
    ticking, slept[:] = False, []
    w = TickWindow(1.0, clock, sleep)
    w.done(started=clock.now)
    clock.now += 0.999
    w.wait(0.02)
    assert abs(sum(slept) - MAX_WAIT) < 1e-6


def test_durations_expect_the_longest_recent_job():
    d = Durations(keep=3)
    assert d.expected == 0.0
    for s in (0.01, 0.05, 0.02, 0.01):
        d.add(s)
    assert d.expected == 0.05
    d.add(0.01)
    assert d.expected == 0.02                # the long one is 4 jobs old


def test_the_world_builder_builds_only_in_a_gap():
    """A World is built in a gap between ticks, not while a tick is due."""
    clock = Clock()
    window = TickWindow(0.05, clock)
    builder = WorldBuilder(ObstacleStore(), 0.0, window=window)
    try:
        window.done(started=clock.now)
        clock.now += 0.0495                  # 0.5 ms before the next tick: no job fits
        builder.set_map([box(0, 0, 1, 1)])
        assert not _settles(builder, 0.1)
        window.done(started=clock.now + 0.0005)   # that tick ran and ended: a gap
        assert _settles(builder, 5.0)
        (update,) = builder.take()
        assert update.world is not None and len(update.world.obstacles) == 1
    finally:
        builder.close()


def _settles(builder, seconds):
    ready = threading.Event()

    def poll():
        for _ in range(int(seconds / 0.005)):
            if builder._done:
                ready.set()
                return
            threading.Event().wait(0.005)
    t = threading.Thread(target=poll)
    t.start()
    t.join()
    return ready.is_set()
