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
A diff_drive or ackermann body chasing, over random worlds, random limits and every method.

The trace is replayed from its own records: each tick's command after the last one keeps every
limit, holding it from the last tick's pose and heading ends where the tick says (so the arc is
known exactly), that arc on 32 points never enters the raw polygons inflated by
``robot_radius`` minus 1e-9, and the trace's ``stops`` are its ticks of mode ``stop``. A
diff_drive body captures a static target the holonomic chaser captures, within the bound of
docs/design.md section 18, on the paper's maps and on random worlds.
"""

import math
from pathlib import Path

from chase_planner.core.avoidance import METHODS
from chase_planner.core.kinematics import (BodyState, Command, integrate, Limits, plan_margin,
                                           within)
from chase_planner.core.params import BodyParams, PlannerConfig
from chase_planner.core.sim import run_sim
from chase_planner.core.target import make_motion
from chase_planner.core.world import World
from chase_planner.io.maps import load_map
from hypothesis import example, given, HealthCheck, settings, strategies as st
import numpy as np
import pytest
import shapely
from shapely.prepared import prep
from strategies import scenario

DT = 0.1
MAPS = Path(__file__).resolve().parents[1] / 'config' / 'maps'
SLOW = [HealthCheck.too_slow, HealthCheck.filter_too_much, HealthCheck.data_too_large]


@st.composite
def bodies(draw, kinematics=st.sampled_from(['diff_drive', 'ackermann'])):
    """Draw a body with random limits."""
    return BodyParams(kinematics=draw(kinematics),
                      max_angular_speed=draw(st.floats(0.8, 3.0)),
                      max_linear_accel=draw(st.floats(0.8, 4.0)),
                      max_angular_accel=draw(st.floats(1.0, 6.0)),
                      wheelbase=draw(st.floats(0.2, 0.6)),
                      max_steering_angle=draw(st.floats(0.4, 0.8)),
                      allow_reverse=draw(st.booleans()),
                      control_horizon=draw(st.sampled_from([0.0, 0.3, 0.5])))


def check_body_trace(trace, polys, radius, body, speed):
    """Assert the limits, the exact arcs' clearance and the stop count of a body's trace."""
    lim = Limits.of(body, speed)
    grown = [prep(p.buffer(radius - 1e-9) if radius > 1e-9 else p.buffer(-1e-9))
             for p in polys]
    ticks = trace['ticks']
    prev = ticks[0]
    state = BodyState(prev['chaser'][0], prev['chaser'][1], prev['heading'])
    for t in ticks[1:]:
        v, vy, w = t['cmd']
        cmd = Command(v, w, vy)
        assert within(cmd, state.command, lim, DT), (t['tick'], cmd, state)
        pts = np.array([integrate(state, cmd, DT * i / 32).position for i in range(33)])
        for g in grown:
            assert not shapely.contains_xy(g.context, pts[:, 0], pts[:, 1]).any(), t['tick']
        state = integrate(state, cmd, DT)
        assert math.dist(state.position, t['chaser']) < 1e-9
        assert math.cos(state.yaw - t['heading']) > 1.0 - 1e-12
    assert trace['stops'] == sum(t.get('mode') == 'stop' for t in ticks)
    assert trace['kinematics'] == body.kinematics


@given(scenario(), st.sampled_from(sorted(m.value for m in METHODS)), bodies(),
       st.sampled_from(['static', 'random_walk']), st.integers(0, 3))
@settings(max_examples=14, deadline=None, suppress_health_check=SLOW)
def test_every_command_within_the_limits_and_no_entry(sc, method, body, motion, seed):
    """Every method, random worlds and limits: limits kept, raw polygons never entered."""
    polys, radius, world, chaser, target = sc
    cfg = PlannerConfig(method=method, chaser_step=0.1, tick_rate=1.0 / DT)
    m = make_motion(motion, target, 0.04, World(polys), None, seed)
    res = run_sim(world, cfg, chaser, m, 120, robot_radius=radius, body=body)
    check_body_trace(res.trace, polys, radius, body, cfg.chaser_speed)
    assert res.summary()['stops'] == res.trace['stops']


def capture_bound(holonomic_ticks: int, body: BodyParams, speed: float, rate: float) -> int:
    """Return docs/design.md section 18's bound on a diff_drive body's ticks to capture."""
    turn = math.pi / body.max_angular_speed + 2.0 * speed / body.max_linear_accel
    return 2 * holonomic_ticks + math.ceil(turn * rate) + 20


@pytest.mark.parametrize('name', ['pendulum', 'ir_wrong_end', 'table1_1'])
@pytest.mark.parametrize('method', ['shortest_leap', 'iterative_recovery', 'visibility'])
def test_diff_drive_captures_within_the_bound_on_the_maps(name, method):
    """The paper's maps, its two methods and visibility: diff_drive captures within the bound."""
    md = load_map(MAPS / f'{name}.geojson')
    sc = md.scenario
    world = World(md.polygons())
    body = BodyParams(kinematics='diff_drive')
    cfg = PlannerConfig(method=method, chaser_step=0.1, tick_rate=1.0 / DT)
    planned = World(world.obstacles, robot_radius=body.track_margin)
    holo = run_sim(planned, cfg, sc.chaser, make_motion('static', sc.target, 0.0, world, None, 0),
                   2000)
    assert holo.outcome == 'captured'
    bound = capture_bound(holo.ticks, body, cfg.chaser_speed, cfg.tick_rate)
    res = run_sim(world, cfg, sc.chaser, make_motion('static', sc.target, 0.0, world, None, 0),
                  bound, body=body)
    check_body_trace(res.trace, md.polygons(), 0.0, body, cfg.chaser_speed)
    assert res.outcome == 'captured' and res.trace['stops'] == 0, (holo.ticks, bound)


# bug0 follows the margin-grown box round its corner; the body, slower to turn, cuts into the
# margin and stands on the box's edge below the corner with the lookahead point behind it: it
# turned on the spot to and fro until the bound (178 and 191 ticks; now 129 and 139)
_BOX = [shapely.box(0.0, 0.0, 0.312, 1.5)]
_CORNER = (_BOX, 0.0, World(_BOX), (1.5, 4.75), (0.0, 0.0))


def _slow_body(turn_and_accel):
    return BodyParams(kinematics='diff_drive', max_angular_speed=turn_and_accel,
                      max_linear_accel=turn_and_accel, max_angular_accel=1.0, wheelbase=0.2,
                      max_steering_angle=0.4, allow_reverse=False, control_horizon=0.0)


@given(scenario(), st.sampled_from(sorted(m.value for m in METHODS)),
       bodies(kinematics=st.just('diff_drive')))
@example(_CORNER, 'bug0', _slow_body(1.0))
@example(_CORNER, 'bug0', _slow_body(0.8))
@settings(max_examples=8, deadline=None, suppress_health_check=SLOW)
def test_diff_drive_captures_within_the_bound(sc, method, body):
    """
    A static target the holonomic chaser captures in N ticks: diff_drive within the bound.

    N is the holonomic chaser's on the world the body's method plans in (the obstacles grown
    by track_margin as well): the margin may close a gap and send both the long way round.
    """
    polys, radius, world, chaser, target = sc
    cfg = PlannerConfig(method=method, chaser_step=0.1, tick_rate=1.0 / DT)
    raw = World(polys)
    planned = World(world.obstacles, robot_radius=body.track_margin)
    if not planned.is_free(chaser):
        return                  # the body walks out of the margin first; no reference N
    holo = run_sim(planned, cfg, chaser, make_motion('static', target, 0.0, raw, None, 0), 400,
                   robot_radius=radius)
    if holo.outcome != 'captured':
        return
    bound = capture_bound(holo.ticks, body, cfg.chaser_speed, cfg.tick_rate)
    res = run_sim(world, cfg, chaser, make_motion('static', target, 0.0, raw, None, 0), bound,
                  robot_radius=radius, body=body)
    check_body_trace(res.trace, polys, radius, body, cfg.chaser_speed)
    assert res.outcome == 'captured', (holo.ticks, bound, res.summary())


def test_plan_margin_is_the_turning_radius_for_a_car():
    """The method plans a car's trail at least one turning radius off the obstacles."""
    car = BodyParams(kinematics='ackermann', wheelbase=0.5, max_steering_angle=0.6)
    assert plan_margin(car) == pytest.approx(0.5 / math.tan(0.6))
    assert plan_margin(BodyParams(kinematics='ackermann', track_margin=2.0)) == 2.0
    assert plan_margin(BodyParams(kinematics='diff_drive')) == 0.1
    assert plan_margin(BodyParams()) == 0.0
    assert BodyParams().allow_reverse        # a car reverses unless told not to


@pytest.mark.parametrize('name, method', [('pendulum', 'shortest_leap'),
                                          ('bug2_wrong_side', 'iterative_recovery')])
def test_ackermann_captures_within_the_bound_on_the_maps(name, method):
    """
    A car (default limits, reversing) captures a static target within 1.5 N + 30 ticks.

    N is the holonomic chaser's ticks on the raw map (docs/design.md section 18.6); before
    the turning-radius margin the car shuttled without progress on the pendulum and needed
    4.27 N on bug2_wrong_side.
    """
    md = load_map(MAPS / f'{name}.geojson')
    sc = md.scenario
    world = World(md.polygons())
    body = BodyParams(kinematics='ackermann')
    cfg = PlannerConfig(method=method, chaser_step=0.1, tick_rate=1.0 / DT)
    holo = run_sim(world, cfg, sc.chaser, make_motion('static', sc.target, 0.0, world, None, 0),
                   2000)
    assert holo.outcome == 'captured'
    bound = math.ceil(1.5 * holo.ticks) + 30
    res = run_sim(world, cfg, sc.chaser, make_motion('static', sc.target, 0.0, world, None, 0),
                  bound, body=body)
    check_body_trace(res.trace, md.polygons(), 0.0, body, cfg.chaser_speed)
    assert res.outcome == 'captured' and res.trace['stops'] == 0, (holo.ticks, bound)


@pytest.mark.parametrize('method', ['shortest_leap', 'iterative_recovery', 'visibility'])
def test_a_car_captures_a_target_within_its_planning_margin(method):
    """
    A target 0.35 m off a wall: inside the car's 0.73 m margin, outside the body's obstacle.

    The method's point chaser stops at the margin, 0.38 m from the target (eps 0.3); the body
    goes on to the target along the free segment (docs/design.md section 18.6). Before, the car
    shuttled at the margin's edge until the run timed out (as in ``chase bench --irsim``).
    """
    polys = [shapely.box(0.0, 0.0, 10.0, 1.0)]
    world = World(polys)
    body = BodyParams(kinematics='ackermann')
    assert plan_margin(body) > 0.38 + 0.3
    cfg = PlannerConfig(method=method, chaser_step=0.1, tick_rate=1.0 / DT, capture_radius=0.3)
    res = run_sim(world, cfg, (1.0, 4.0), make_motion('static', (5.0, 1.35), 0.0, world, None, 0),
                  150, body=body)
    check_body_trace(res.trace, polys, 0.0, body, cfg.chaser_speed)
    assert res.outcome == 'captured' and res.trace['stops'] == 0
