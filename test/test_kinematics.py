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

"""The body's kinematics: exact arcs of a tick, the limits, the braking command."""

import math

from chase_planner.core import params as P
from chase_planner.core.kinematics import (BodyState, brake, braking_distance, clamp, Command,
                                           integrate, Limits, steering_angle, within)
from hypothesis import given, settings, strategies as st
import pytest

finite = st.floats(-5.0, 5.0, allow_nan=False)


@st.composite
def limits(draw, kinematics=st.sampled_from(['diff_drive', 'ackermann'])):
    """Draw a body's limits."""
    return Limits(draw(kinematics), draw(st.floats(0.1, 3.0)), draw(st.floats(0.1, 5.0)),
                  draw(st.floats(0.05, 10.0)), draw(st.floats(0.05, 10.0)),
                  draw(st.floats(0.1, 2.0)), draw(st.floats(0.05, 1.2)), draw(st.booleans()))


def test_quarter_circle_is_exact():
    """Holding v = 1 m/s, w = pi/2 rad/s for 1 s is a quarter of the circle of radius 2/pi."""
    r = 2.0 / math.pi
    end = integrate(BodyState(1.0, 2.0, 0.0), Command(1.0, math.pi / 2), 1.0)
    assert end.x == pytest.approx(1.0 + r, abs=1e-12)
    assert end.y == pytest.approx(2.0 + r, abs=1e-12)
    assert end.yaw == pytest.approx(math.pi / 2, abs=1e-12)
    assert (end.v, end.w) == (1.0, math.pi / 2)


@given(st.floats(-math.pi, math.pi), finite, finite, st.floats(0.01, 2.0), st.floats(0.01, 2.0))
@settings(max_examples=60, deadline=None)
def test_integration_composes(yaw, v, w, t1, t2):
    """Holding a command for t1 then t2 is holding it for t1 + t2 (the arc is exact)."""
    s = BodyState(0.3, -0.2, yaw)
    a = integrate(integrate(s, Command(v, w), t1), Command(v, w), t2)
    b = integrate(s, Command(v, w), t1 + t2)
    assert (a.x, a.y) == pytest.approx((b.x, b.y), abs=1e-9)
    assert math.cos(a.yaw - b.yaw) == pytest.approx(1.0, abs=1e-12)
    # the arc keeps its radius |v / w| about the centre of the turn
    if abs(w) > 1e-3:
        cx, cy = s.x - v / w * math.sin(yaw), s.y + v / w * math.cos(yaw)
        assert math.hypot(b.x - cx, b.y - cy) == pytest.approx(abs(v / w), rel=1e-9, abs=1e-9)


def test_tiny_turn_rate_keeps_its_precision():
    """A turn of 1e-7 rad/s over 1 s moves the body v w t^2 / 2 sideways, to 1e-15 m."""
    end = integrate(BodyState(0.0, 0.0, 0.0), Command(1.0, 1e-7), 1.0)
    assert end.y == pytest.approx(0.5e-7, abs=1e-15)
    assert end.x == pytest.approx(1.0, abs=1e-14)
    assert integrate(BodyState(0.0, 0.0, 0.0), Command(1.0, 0.0), 1.0).y == 0.0


def test_holonomic_moves_sideways():
    """A holonomic command's vy moves the body to its left, the heading unchanged."""
    end = integrate(BodyState(0.0, 0.0, math.pi / 2), Command(0.0, 0.0, 1.0), 2.0)
    assert (end.x, end.y, end.yaw) == pytest.approx((-2.0, 0.0, math.pi / 2), abs=1e-12)


@given(limits(), finite, finite, finite, finite, st.sampled_from([0.02, 0.1, 0.5]))
@settings(max_examples=200, deadline=None)
def test_clamp_keeps_every_limit(lim, v, w, pv, pw, dt):
    """From any feasible command, the clamped one keeps every limit (accelerations too)."""
    prev = clamp(Command(pv, pw), Command(pv, pw), lim, 1e9)   # some feasible command
    assert within(prev, prev, lim, 1e9)
    got = clamp(Command(v, w), prev, lim, dt)
    assert within(got, prev, lim, dt), (got, prev)
    if lim.ackermann and got.v != 0.0:
        assert abs(steering_angle(got, lim.wheelbase)) <= lim.max_steering_angle + 1e-9
    assert clamp(got, prev, lim, dt) == got or within(clamp(got, prev, lim, dt), prev, lim, dt)


def test_clamp_leaves_a_feasible_command_alone():
    """A command within the limits is not changed."""
    lim = Limits('diff_drive', 1.0, 2.0, 2.5, 3.2)
    prev = Command(0.5, 0.5)
    assert clamp(Command(0.6, 0.6), prev, lim, 0.1) == Command(0.6, 0.6)
    got = clamp(Command(2.0, 0.0), prev, lim, 0.1)    # as far as one tick's accelerations go
    assert (got.v, got.w) == pytest.approx((0.75, 0.18), abs=1e-12)


def test_reverse_only_when_allowed():
    """Backwards (v < 0) only for an ackermann body that may reverse; never diff_drive."""
    for kind, allow, low in (('ackermann', True, -0.25), ('ackermann', False, 0.0),
                             ('diff_drive', True, 0.0)):
        lim = Limits(kind, allow_reverse=allow)
        assert clamp(Command(-1.0, 0.0), Command(), lim, 0.1).v == pytest.approx(low)


@given(limits(), finite, finite)
@settings(max_examples=100, deadline=None)
def test_brake_stops_on_the_same_arc_within_its_distance(lim, pv, pw):
    """The stop keeps the curvature and the limits, and stops within braking_distance."""
    dt = 0.1
    prev = clamp(Command(pv, pw), Command(pv, pw), lim, 1e9)
    travelled, cmd, ticks = 0.0, prev, 0
    while not (cmd.v == 0.0 and cmd.w == 0.0):
        nxt = brake(cmd, lim, dt)
        assert within(nxt, cmd, lim, dt), (nxt, cmd)
        if cmd.v != 0.0 and nxt.v != 0.0:
            assert nxt.curvature == pytest.approx(cmd.curvature, rel=1e-9, abs=1e-12)
        travelled += abs(nxt.v) * dt
        cmd, ticks = nxt, ticks + 1
        assert ticks < 10000
    assert travelled <= braking_distance(prev, lim) + 1e-9


@pytest.mark.parametrize('v', [2.2e-309, -5e-324, 1e-12])
def test_brake_of_a_creeping_turn_is_finite(v):
    """A speed so small that w / v overflows brakes as a turn on the spot (found by hypothesis)."""
    lim = Limits('diff_drive')
    prev = Command(v, 1.0)
    nxt = brake(prev, lim, 0.1)
    assert math.isfinite(nxt.v) and math.isfinite(nxt.w)
    assert within(nxt, prev, lim, 0.1)
    assert nxt.v == 0.0 and 0.0 <= nxt.w < 1.0
    assert braking_distance(prev, lim) == 0.0


def test_a_creeping_car_stands_within_its_steering_limit():
    """A subnormal speed rounded v tan(max) / L past the steering limit (found by hypothesis)."""
    lim = Limits('ackermann', max_steering_angle=1.0, wheelbase=1.0)
    got = clamp(Command(5e-324, 1.0), Command(), lim, 0.02)
    assert within(got, Command(), lim, 0.02)
    assert (got.v, got.w) == (0.0, 0.0)


def test_limits_from_the_parameter_table():
    """Limits.of reads the table's body parameters; chaser_speed is the largest speed."""
    body = P.BodyParams(kinematics='ackermann', wheelbase=0.4, max_steering_angle=0.5)
    lim = Limits.of(body, 1.5)
    assert lim.max_speed == 1.5 and lim.ackermann and not lim.holonomic
    assert lim.min_turning_radius == pytest.approx(0.4 / math.tan(0.5))
    assert Limits.of(P.BodyParams(), 1.0).holonomic
    assert P.BodyParams().kinematics == P.Kinematics.HOLONOMIC.value


@pytest.mark.parametrize('name, value', [('kinematics', 'tank'), ('max_angular_speed', 0.0),
                                         ('max_linear_accel', -1.0), ('wheelbase', 0.0),
                                         ('max_steering_angle', 1.6), ('control_horizon', -1.0)])
def test_bad_limits_are_one_line_errors(name, value):
    """A limit out of range is a ParamError naming the parameter."""
    with pytest.raises(P.ParamError, match=f"parameter '{name}'") as err:
        P.BodyParams(**{name: value})
    assert '\n' not in str(err.value)


def test_planner_table_has_the_issue_names():
    """The planner table holds the body's and cmd_vel's parameters with their fixed names."""
    names = {s.name for s in P.PLANNER_SPECS}
    assert {'kinematics', 'max_angular_speed', 'max_linear_accel', 'max_angular_accel',
            'wheelbase', 'max_steering_angle', 'allow_reverse', 'cmd_vel_stamped',
            'odom_feedback', 'odom_origin', 'odom_timeout'} <= names
    p = P.PlannerParams()
    assert p.cmd_vel_stamped is True and p.odom_feedback is False
    assert p.body == P.BodyParams()
    assert P.spec_of(P.PLANNER_SPECS, 'odom_feedback').read_only
    with pytest.raises(P.ParamError, match='odom_origin'):
        P.PlannerParams(odom_origin=(0.0, 0.0))
    with pytest.raises(P.ParamError, match='odom_origin'):
        P.PlannerParams(odom_origin=(0.0, math.nan, 0.0))
