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

"""Interception geometry (core/intercept.py): the closed form, the aim around obstacles."""

import math

from chase_planner.core.avoidance.visibility import shortest_length
from chase_planner.core.estimate import Estimate
from chase_planner.core.intercept import (approach_direction, closest_approach_time,
                                          is_moving, lead_aim, lead_gain, lead_time)
from chase_planner.core.params import PlannerConfig
from chase_planner.core.pursuit import Pursuer
from chase_planner.core.world import World
from hypothesis import given, settings, strategies as st
import pytest
from shapely.geometry import box, Polygon

S = 5.0   # chaser speed, m/s

# chaser, target, velocity, horizon -> the earliest intercept time (None: none in the horizon)
LEAD_TIMES = [
    # a crossing target: d perpendicular to v, |d|^2 + v^2 t^2 = s^2 t^2: t = 10 / sqrt(25 - 9)
    ((0.0, 0.0), (10.0, 0.0), (0.0, 3.0), 10.0, 2.5),
    ((1.0, 1.0), (11.0, 1.0), (0.0, -3.0), 10.0, 2.5),          # the same, moved and mirrored
    ((0.0, 0.0), (10.0, 0.0), (0.0, 0.0), 10.0, 2.0),           # static: |d| / s
    ((0.0, 0.0), (10.0, 0.0), (-5.0, 0.0), 10.0, 1.0),          # head-on: |d| / (s + v)
    ((0.0, 0.0), (10.0, 0.0), (3.0, 0.0), 10.0, 5.0),           # running away: |d| / (s - v)
    ((0.0, 0.0), (10.0, 0.0), (-6.0, 0.0), 10.0, 10.0 / 11.0),  # faster, coming head-on
    ((0.0, 0.0), (10.0, 0.0), (6.0, 0.0), 10.0, None),          # faster, running away
    ((0.0, 0.0), (10.0, 0.0), (0.0, 6.0), 10.0, None),          # faster, crossing: never
    ((0.0, 0.0), (10.0, 0.0), (0.0, 5.0), 10.0, None),          # as fast, crossing: never
    ((0.0, 0.0), (10.0, 0.0), (-5.0, 0.0), 10.0, 1.0),          # as fast, head-on (linear)
    ((0.0, 0.0), (10.0, 0.0), (0.0, 3.0), 2.0, None),           # beyond the horizon
    ((0.0, 0.0), (10.0, 0.0), (0.0, 3.0), 2.5, 2.5),            # at the horizon exactly
    ((3.0, 4.0), (3.0, 4.0), (1.0, 1.0), 10.0, 0.0),            # already there
]


@pytest.mark.parametrize('chaser, target, velocity, horizon, expected', LEAD_TIMES)
def test_lead_time_table(chaser, target, velocity, horizon, expected):
    t = lead_time(chaser, S, target, velocity, horizon)
    if expected is None:
        assert t is None
    else:
        assert t == pytest.approx(expected, rel=1e-12, abs=1e-12)
        p = (target[0] + velocity[0] * t, target[1] + velocity[1] * t)
        assert math.dist(p, chaser) == pytest.approx(S * t, abs=1e-9)


coord = st.floats(-50, 50, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(c=st.tuples(coord, coord), t=st.tuples(coord, coord), v=st.tuples(coord, coord).map(
    lambda v: (v[0] / 5, v[1] / 5)), s=st.floats(0.1, 10), horizon=st.floats(0, 30))
def test_lead_time_is_the_earliest_time_the_chaser_can_be_there(c, t, v, s, horizon):
    """Against a brute-force scan of [0, horizon]: no earlier time works, the answer does."""
    def gap(x):
        return math.dist((t[0] + v[0] * x, t[1] + v[1] * x), c) - s * x

    got = lead_time(c, s, t, v, horizon)
    scan = [horizon * k / 2000 for k in range(2001)]
    tol = 1e-6 * (1 + math.dist(c, t) + horizon * (s + math.hypot(*v)))
    if got is None:
        assert all(gap(x) > -tol for x in scan)
    else:
        assert 0.0 <= got <= horizon and gap(got) <= tol
        assert all(gap(x) > -tol for x in scan if x < got - 1e-6 * (1 + got))


def test_closest_approach_of_a_faster_target():
    assert closest_approach_time((0, 0), (10, -5), (0, 6), 10.0) == pytest.approx(5 / 6)
    assert closest_approach_time((0, 0), (10, 5), (0, 6), 10.0) == 0.0       # moving away
    assert closest_approach_time((0, 0), (10, -500), (0, 6), 10.0) == 10.0   # clamped


def test_aim_in_the_open_field_is_the_closed_form_point():
    aim = lead_aim(World(), (0.0, 0.0), S, (10.0, 0.0), (0.0, 3.0), 10.0)
    assert aim.kind == 'lead' and aim.time == pytest.approx(2.5)
    assert aim.point == pytest.approx((10.0, 7.5))


def test_a_faster_target_is_aimed_at_its_closest_approach():
    aim = lead_aim(World(), (0.0, 0.0), S, (10.0, -5.0), (0.0, 6.0), 10.0)
    assert aim.kind == 'closest' and aim.point == pytest.approx((10.0, 0.0))


def test_an_intercept_beyond_the_horizon_is_clamped_to_it():
    aim = lead_aim(World(), (0.0, 0.0), S, (10.0, 0.0), (0.0, 3.0), 1.0)
    assert aim.kind == 'horizon' and aim.time == 1.0 and aim.point == pytest.approx((10, 3))


def test_a_predicted_point_inside_an_obstacle_becomes_its_boundary_point():
    world = World([box(9.0, 6.0, 11.0, 9.0)])     # holds the intercept point (10, 7.5)
    aim = lead_aim(world, (0.0, 0.0), S, (10.0, 0.0), (0.0, 3.0), 10.0)
    assert world.obstacle_at((10.0, 7.5)) is not None
    assert aim.kind == 'lead' and world.is_free(aim.point)
    assert world.on_boundary(0, aim.point)
    assert math.dist(aim.point, (10.0, 7.5)) == pytest.approx(1.0)   # the nearest side, x = 9


def test_around_a_wall_the_geodesic_time_is_iterated():
    """Visibility's path length: the aim is where geodesic length = s t, later than straight."""
    world = World([box(4.0, -1.0, 5.0, 12.0)])   # a wall between chaser and the crossing point
    geo = lambda a, b: shortest_length(world, a, b)  # noqa: E731
    straight = lead_aim(world, (0.0, 0.0), S, (10.0, 0.0), (0.0, 1.0), 30.0)
    aim = lead_aim(world, (0.0, 0.0), S, (10.0, 0.0), (0.0, 1.0), 30.0, geo)
    assert aim.kind == 'lead' and aim.time > straight.time
    assert geo((0.0, 0.0), aim.point) == pytest.approx(S * aim.time, rel=2e-3)
    assert aim.point == pytest.approx((10.0, aim.time))


def test_a_predicted_point_the_chaser_cannot_reach_falls_back_to_the_target():
    ring = Polygon([(6, 4), (14, 4), (14, 12), (6, 12)], [[(7, 5), (13, 5), (13, 11), (7, 11)]])
    world = World([ring])                         # the intercept point (10, 7.5) is enclosed
    aim = lead_aim(world, (0.0, 0.0), S, (10.0, 0.0), (0.0, 3.0), 10.0)
    assert aim.kind == 'target' and aim.point == (10.0, 0.0)


def test_only_a_significantly_moving_target_is_led():
    cov = ((0.25, 0.0), (0.0, 0.25))               # 0.5 m/s standard deviation per axis
    assert not is_moving((1.0, 1.0), cov)          # d^2 = 8 < 13.8
    assert is_moving((2.0, 0.0), cov)              # d^2 = 16
    assert not is_moving((0.0, 0.0), ((0.0, 0.0), (0.0, 0.0)))
    assert is_moving((1e-3, 0.0), ((0.0, 0.0), (0.0, 0.0)))


def _pursuit_time(k, angle, r=10.0, dt=1e-3):
    """Simulate pure pursuit at speed S of a straight target at k S; return the capture time."""
    c, t = [0.0, 0.0], [r, 0.0]
    v = (k * S * math.cos(angle), k * S * math.sin(angle))
    time = 0.0
    while math.dist(c, t) > S * dt:
        d = math.dist(c, t)
        c[0] += S * dt * (t[0] - c[0]) / d
        c[1] += S * dt * (t[1] - c[1]) / d
        t[0] += v[0] * dt
        t[1] += v[1] * dt
        time += dt
    return time


@pytest.mark.parametrize('k, angle', [(0.5, math.pi / 2), (0.8, math.pi / 3), (0.9, 0.3),
                                      (0.3, 2.0), (0.6, 0.0)])
def test_lead_gain_is_interception_over_simulated_pure_pursuit(k, angle):
    """lead_gain against lead_time's closed form over a simulated pursuit curve (1 ms steps)."""
    t_int = lead_time((0.0, 0.0), S, (10.0, 0.0),
                      (k * S * math.cos(angle), k * S * math.sin(angle)), 1e3)
    assert lead_gain(k, math.cos(angle)) == pytest.approx(t_int / _pursuit_time(k, angle),
                                                          rel=5e-3)


def test_lead_gain_bounds():
    assert lead_gain(0.9, 1.0) == pytest.approx(1.0) == lead_gain(0.9, -1.0)
    assert lead_gain(0.5, 0.0) == pytest.approx(math.sqrt(0.75))   # the best-placed crosser
    with pytest.raises(ValueError):
        lead_gain(1.0, 0.0)


def test_the_approach_direction_is_the_last_leg_of_the_free_path():
    assert approach_direction(World(), (0.0, 0.0), (3.0, 4.0)) == pytest.approx((0.6, 0.8))
    wall = World([box(4.0, -1.0, 5.0, 12.0)])
    d = approach_direction(wall, (0.0, 0.0), (10.0, 0.0))     # round the corner (5, -1)
    assert d == pytest.approx((5.0 / math.hypot(5.0, 1.0), 1.0 / math.hypot(5.0, 1.0)))
    assert approach_direction(World(), (1.0, 1.0), (1.0, 1.0)) is None


PILLAR = World([box(-2.0, -2.0, 2.0, 2.0)])


@pytest.mark.parametrize('velocity, kind', [
    ((0.0, 4.5), 'fleeing'),     # on along the path's last leg (up the pillar's right side)
    ((3.0, 0.0), 'lead'),        # off it by 79 degrees, away from the pillar: lead saves time
    ((1.5, -0.3), 'lead'),       # slow and across it
    ((0.0, -4.5), 'lead'),       # back towards the chaser
])
def test_an_evader_running_on_round_a_pillar_is_pursued(velocity, kind):
    """
    A target running on along the free path's last leg is pursued, one moving across is led.

    The chaser below-left of the pillar, the target right of it: the free path rounds the
    corner (2, -2) and reaches the target going up. A target running on up that leg keeps
    the free-path distance growing at its own speed whatever the chaser does (lead saves
    nothing there); one moving across it is led.
    """
    chaser, target = (-3.0, -3.0), (2.5, 0.5)
    d = approach_direction(PILLAR, chaser, target)
    assert d == pytest.approx((0.5 / math.hypot(0.5, 2.5), 2.5 / math.hypot(0.5, 2.5)))
    aim = lead_aim(PILLAR, chaser, S, target, velocity, 10.0)
    assert aim.kind == kind
    if kind == 'fleeing':
        assert aim.point == target and aim.time == 0.0


@pytest.mark.parametrize('speed', [S, 1.2 * S])
def test_a_target_as_fast_or_faster_is_never_fleeing(speed):
    """A target as fast as the chaser or faster is led by the closed form, never pursued."""
    aim = lead_aim(PILLAR, (-3.0, -3.0), S, (2.5, 0.5), (0.0, speed), 10.0)
    assert aim.kind != 'fleeing'


def test_the_pursuer_aims_at_the_sensed_target_when_it_flees():
    """Pursuer with lead: kind fleeing, the aim is the sensed target (or its boundary point)."""
    config = PlannerConfig(chaser_step=0.5, intercept='lead')
    cov = tuple(tuple(1e-6 if i == j else 0.0 for j in range(4)) for i in range(4))
    est = Estimate(0.0, (2.5, 0.5, 0.0, 4.5), cov, 0.0)
    result = Pursuer(PILLAR, config, (-3.0, -3.0)).tick((2.5, 0.5), est)
    assert result.aim_kind == 'fleeing' and result.aim == (2.5, 0.5)
    inside = Estimate(0.0, (1.9, 0.5, 0.0, 4.5), cov, 0.0)    # sensed just inside the pillar
    result = Pursuer(PILLAR, config, (-3.0, -3.0)).tick((1.9, 0.5), inside)
    assert result.aim_kind == 'fleeing' and result.aim == pytest.approx((2.0, 0.5))
    assert 'target_in_obstacle' in result.flags


@pytest.mark.parametrize('args', [
    ((math.nan, 0.0), S, (10.0, 0.0), (0.0, 1.0), 10.0),
    ((0.0, 0.0), S, (10.0, 0.0), (math.inf, 1.0), 10.0),
    ((0.0, 0.0), math.nan, (10.0, 0.0), (0.0, 1.0), 10.0),
    ((0.0, 0.0), S, (10.0, 0.0), (0.0, 1.0), math.nan),
])
def test_lead_aim_refuses_what_is_not_finite(args):
    with pytest.raises(ValueError):
        lead_aim(World(), *args)
