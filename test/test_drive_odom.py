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
Odometry-driven commands in the core (docs/design.md section 24): ``Drive.feedback``.

The commands follow odometry that comes at irregular times; every command keeps every limit
over the time since the previous one (its stamp) and over the tick, and the zeros that must
hold are kept.
"""

import dataclasses
import math

from chase_planner.core.drive import Drive
from chase_planner.core.kinematics import BodyState, Command, integrate, Limits, within
from chase_planner.core.params import BodyParams, PlannerConfig
from chase_planner.core.pursuit import Pursuer
from chase_planner.core.status import Status
from chase_planner.core.world import World
from hypothesis import given, HealthCheck, settings, strategies as st
import pytest
from shapely.geometry import box, Point as ShapelyPoint

RATE, SPEED, RADIUS, EPS = 20.0, 1.0, 0.2, 0.2
DT = 1.0 / RATE
#: a box between the chaser and the target: the body must go round it
BOX = box(2.0, -0.8, 3.0, 0.8)
START, TARGET = (0.0, 0.0), (5.0, 0.3)


def _drive(kinematics, start=START, yaw=0.0):
    body = BodyParams(kinematics=kinematics)
    world = World([BOX], robot_radius=RADIUS)
    drive = Drive(world, body, SPEED, RATE, start, yaw)
    config = PlannerConfig(method='shortest_leap', chaser_step=SPEED / RATE, tick_rate=RATE,
                           capture_radius=EPS)
    return drive, Pursuer(drive.plan_world(world), config, start=start)


def _chase(kinematics, gaps, seconds=3.0):
    """
    Tick at RATE, odometry after each of ``gaps`` (s, over and over) for ``seconds``.

    The body holds each command until the next. Return the drive, the commands sent with their
    times, and the body's poses at every event.
    """
    drive, pursuer = _drive(kinematics)
    body = BodyState(START[0], START[1], 0.0)
    odom_times, t = [], 0.0
    while t < seconds:
        for g in gaps:
            t += g
            odom_times.append(t)
    events = sorted([(k * DT, 'tick') for k in range(1, int(t / DT) + 1)]
                    + [(s, 'odom') for s in odom_times])
    sent, poses, last, now, cmd = [], [], None, 0.0, Command()
    for when, kind in events:
        body = integrate(body, cmd, when - now)      # the base holds its command meanwhile
        now = when
        poses.append(body)
        drive.observe(body.x, body.y, body.yaw)
        if kind == 'tick':
            if drive.wants_plan(last):
                last = pursuer.tick(TARGET)
                drive.planned(last)
            d = drive.tick(last, TARGET, EPS, now, send=drive.tick_sends(now))
        else:
            d = drive.feedback(last, TARGET, EPS, now)
        if d is not None:
            cmd = d.command
            sent.append((now, d))
    return drive, sent, poses


@pytest.mark.parametrize('kinematics', ['diff_drive', 'ackermann'])
@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gaps=st.lists(st.sampled_from([0.0, 0.003, 0.011, 0.02, 0.05, 0.049, 0.07, 0.13]),
                     min_size=5, max_size=40).filter(lambda g: sum(g) > 0.1))
def test_commands_at_irregular_odometry_keep_every_limit(kinematics, gaps):
    drive, sent, poses = _chase(kinematics, gaps)
    limits = Limits.of(drive.body, SPEED)
    assert sum(1 for _, d in sent if d.mode != 'zero') > 20
    prev, t_prev = Command(), None
    for t, d in sent:
        # by the stamps (the time since the previous command) and by the tick alike
        elapsed = DT if t_prev is None else t - t_prev
        assert within(d.command, prev, limits, elapsed), (t, prev, d)
        assert within(d.command, prev, limits, DT), (t, prev, d)
        prev, t_prev = d.command, t
    assert any(d.command.v > 0.3 for _, d in sent)        # it did drive
    inflated = BOX.buffer(RADIUS - 1e-9)
    assert not any(inflated.contains(ShapelyPoint(p.x, p.y)) for p in poses)


def test_odometry_commands_follow_it_and_the_tick_sends_only_without_them():
    drive, pursuer = _drive('diff_drive')
    r = pursuer.tick(TARGET)
    drive.planned(r)
    assert drive.feedback(None, TARGET, EPS, 0.0) is None     # nothing planned: no command
    assert drive.tick_sends(0.0)
    d = drive.feedback(r, TARGET, EPS, 1.0)
    assert d.mode == 'track' and d.command.v > 0.0
    assert not drive.tick_sends(1.0 + 0.5 * DT)                  # odometry drives the body
    assert drive.tick(r, TARGET, EPS, 1.0 + 0.5 * DT, send=False) is None
    assert drive.tick_sends(1.0 + DT)                             # none came for a tick
    # facing away from the path, the next odometry's command turns on the spot at once
    prev = d.command
    drive.observe(drive.state.x, drive.state.y, math.pi)
    d = drive.feedback(r, TARGET, EPS, 1.01)
    assert d.mode == 'rotate' and d.command.w != 0.0
    # the accelerations over the 10 ms since the previous command, not over a tick
    lim = drive.limits
    assert abs(d.command.w - prev.w) == pytest.approx(lim.max_angular_accel * 0.01)
    assert abs(d.command.v - prev.v) == pytest.approx(lim.max_linear_accel * 0.01)


def test_after_capture_odometry_brakes_to_zero_and_never_resumes():
    drive, pursuer = _drive('diff_drive')
    r = pursuer.tick(TARGET)
    drive.planned(r)
    t, d = 0.0, None
    for _ in range(5):
        t += DT
        d = drive.feedback(r, TARGET, EPS, t)
    assert d.command.v > 0.0
    # the body itself is within eps of the target, the plan says CAPTURED
    drive.observe(TARGET[0] - 0.05, TARGET[1], 0.0)
    captured = dataclasses.replace(r, status=Status.CAPTURED)
    cmds = []
    for _ in range(40):
        t += 0.013
        d = drive.feedback(captured, TARGET, EPS, t)
        cmds.append(d)
        assert d.zero_reason == 'captured' and d.status is Status.CAPTURED
    speeds = [c.command.v for c in cmds]
    assert all(b <= a for a, b in zip(speeds, speeds[1:]))     # braking, never resuming
    assert cmds[-1].command.is_zero
    # braking carried the body out of the capture circle: still captured, still zero
    drive.observe(TARGET[0] + 2.0 * EPS, TARGET[1], 0.0)
    d = drive.feedback(captured, TARGET, EPS, t + 0.013)
    assert d.status is Status.CAPTURED and d.command.is_zero and d.zero_reason == 'captured'
    # a new chase (the plan no longer CAPTURED) ends it: the body must come within eps again
    drive.feedback(r, TARGET, EPS, t + 0.026)
    assert drive.feedback(captured, TARGET, EPS, t + 0.039).status is Status.CHASING


@pytest.mark.parametrize('reason', ['shutdown', 'tick_error'])
def test_a_latched_zero_is_kept_by_odometry(reason):
    drive, pursuer = _drive('diff_drive')
    r = pursuer.tick(TARGET)
    drive.planned(r)
    assert drive.feedback(r, TARGET, EPS, 0.1).command.v > 0.0
    drive.zero(reason, 0.2)
    for k in range(3):
        d = drive.feedback(r, TARGET, EPS, 0.3 + k * DT)
        assert d.command.is_zero and d.zero_reason == reason
    # the tick ran again: a tick error ends; a shutdown never does
    drive.tick(r, TARGET, EPS, 0.5, send=False)
    d = drive.feedback(r, TARGET, EPS, 0.5 + DT)
    assert d.command.is_zero == (reason == 'shutdown')


def test_old_odometry_gives_the_literal_zero():
    drive, pursuer = _drive('diff_drive')
    r = pursuer.tick(TARGET)
    drive.planned(r)
    assert drive.feedback(r, TARGET, EPS, 0.1).command.v > 0.0
    d = drive.feedback(r, TARGET, EPS, 0.1 + DT, unsafe='odom_timeout')
    assert d.command.is_zero and d.zero_reason == 'odom_timeout' and d.mode == 'zero'
    d = drive.feedback(r, TARGET, EPS, 0.1 + 2 * DT)     # fresh odometry: driving again
    assert d.zero_reason == '' and d.command.v > 0.0
