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
The path-tracking controller on its own (docs/design.md section 18).

A straight path, a right-angle corner round an obstacle, a U-turn narrower than the Ackermann
turning circle and a path behind the body; every command within the limits, no arc into an
obstacle (checked on 64 points of each exact arc against the polygon, not with the
controller's own test).
"""

import math

from chase_planner.core.controller import Controller, sweep
from chase_planner.core.kinematics import BodyState, clamp, Command, integrate, Limits, within
from chase_planner.core.world import World
import numpy as np
import pytest
import shapely
from shapely.geometry import box, Point as ShapelyPoint
import shapely.ops
import shapely.prepared

DT = 0.1


def drive(world, limits, path, state, ticks, horizon=0.5):
    """Run the controller on a fixed path; return the states, the controls, the controller."""
    ctl = Controller(world, limits, DT, horizon=horizon)
    states, controls = [state], []
    for _ in range(ticks):
        c = ctl.command(state, path)
        assert within(c.command, state.command, limits, DT), (c, state)
        controls.append(c)
        state = integrate(state, c.command, DT)
        states.append(state)
    return states, controls, ctl


def assert_never_enters(polys, states, controls):
    """Each tick's exact arc, on 64 points, stays out of every polygon's interior."""
    inner = [shapely.prepared.prep(p.buffer(-1e-9)) for p in polys]
    for s, c in zip(states, controls):
        pts = [integrate(s, c.command, DT * i / 64) for i in range(65)]
        xy = np.array([(p.x, p.y) for p in pts])
        for poly in inner:
            assert not shapely.contains_xy(poly.context, xy[:, 0], xy[:, 1]).any(), c


def test_straight_path_stays_on_the_line_and_speeds_up_within_the_acceleration():
    """Along a straight path the body stays on it, reaching chaser_speed at max_linear_accel."""
    lim = Limits('diff_drive', 1.0, 2.0, 2.0, 3.0)
    states, controls, ctl = drive(World([]), lim, [(0.0, 0.0), (20.0, 0.0)],
                                  BodyState(0.0, 0.0, 0.0), 30)
    assert all(abs(s.y) < 1e-12 and abs(s.yaw) < 1e-12 for s in states)
    speeds = [c.command.v for c in controls]
    assert speeds[:5] == pytest.approx([0.2, 0.4, 0.6, 0.8, 1.0])
    assert speeds[-1] == 1.0 and ctl.stops == 0


@pytest.mark.parametrize('kinematics', ['diff_drive', 'ackermann'])
def test_right_angle_corner_is_not_cut(kinematics):
    """A path round the corner of a box, 0.1 m off it: the body goes round, never through."""
    wall = box(-5.0, 0.1, 2.9, 6.0)       # the corner is at (2.9, 0.1)
    path = [(0.0, 0.0), (3.0, 0.0), (3.0, 5.0)]
    lim = Limits(kinematics, 1.0, 2.0, 2.5, 3.2)
    states, controls, ctl = drive(World([wall]), lim, path, BodyState(0.0, 0.0, 0.0), 120)
    assert_never_enters([wall], states, controls)
    assert states[-1].y > 3.0 and states[-1].x > 2.9      # it went round, up the far side


def _u_turn():
    """Two lanes 0.4 m apart between walls, joined at the end: a 1.0 m wide turning space."""
    walls = [box(-5.0, 0.15, 2.8, 0.25),        # the divider between the lanes
             box(-5.0, -0.6, 5.0, -0.3),        # below the lower lane
             box(-5.0, 0.7, 5.0, 1.0),          # above the upper lane
             box(3.4, -0.6, 4.0, 1.0)]          # the end wall
    path = [(0.0, 0.0), (3.1, 0.0), (3.1, 0.45), (0.0, 0.45)]
    return walls, path


@pytest.mark.parametrize('reverse', [False, True])
def test_u_turn_narrower_than_the_turning_circle(reverse):
    """The car cannot turn in 1.0 m (circle 1.46 m): it stops, or reverses if allowed."""
    walls, path = _u_turn()
    lim = Limits('ackermann', 1.0, 2.0, 2.5, 3.2, wheelbase=0.5, max_steering_angle=0.6,
                 allow_reverse=reverse)
    assert 2 * lim.min_turning_radius > 1.0
    states, controls, ctl = drive(World(walls), lim, path, BodyState(0.0, 0.0, 0.0), 250)
    assert_never_enters(walls, states, controls)
    if reverse:
        assert any(c.command.v < 0.0 for c in controls)
    else:
        # it creeps as far as it safely can, then stops for good: counted, at rest
        assert ctl.stops > 0 and ctl.stops == sum(c.stop for c in controls)
        assert controls[-1].stop and controls[-1].command == Command()
        assert all(c.command.v >= 0.0 for c in controls)
    # it never reached the upper lane through the divider
    assert not any(s.y > 0.25 and s.x < 2.8 for s in states)


def test_path_behind_a_diff_drive_turns_on_the_spot_first():
    """A path behind the body: diff_drive turns on the spot, then drives it."""
    lim = Limits('diff_drive', 1.0, 2.0, 2.5, 3.2)
    states, controls, _ = drive(World([]), lim, [(0.0, 0.0), (-5.0, 0.0)],
                                BodyState(0.0, 0.0, 0.0), 40)
    assert controls[0].mode == 'rotate' and controls[0].command.v == 0.0
    assert controls[0].command.w != 0.0
    assert math.cos(states[-1].yaw) < -0.99 and states[-1].x < -1.0
    assert all(c.command.v >= 0.0 for c in controls)


def test_a_lookahead_point_behind_a_corner_is_not_pursued_through_it():
    """
    The body on a box's edge below its corner, the path round the corner: it drives round.

    The lookahead point lies behind the corner; pursued through the box every arc to it was
    unsafe and the body turned to and fro on the spot (bug0 in test_body_properties.py). The
    farthest path point in sight is pursued instead (docs/design.md section 18.4).
    """
    b = box(0.0, 0.0, 0.312, 1.5)
    lim = Limits('diff_drive', 1.0, 1.0, 1.0, 1.0)
    path = [(0.412, 1.5), (0.4, 1.56), (0.35, 1.6), (0.312, 1.6), (-1.0, 1.6)]
    states, controls, ctl = drive(World([b]), lim, path, BodyState(0.312, 1.48, 1.2), 40)
    assert_never_enters([b], states, controls)
    assert controls[0].carrot == pytest.approx((0.312, 1.6))
    assert any(s.x < 0.0 and s.y > 1.5 for s in states) and ctl.stops == 0


@pytest.mark.parametrize('reverse', [False, True])
def test_path_behind_a_car(reverse):
    """A car backs up to a path behind it when allowed, else turns forwards at full lock."""
    lim = Limits('ackermann', 1.0, 2.0, 2.5, 3.2, allow_reverse=reverse)
    states, controls, _ = drive(World([]), lim, [(0.0, 0.0), (-5.0, 0.0)],
                                BodyState(0.0, 0.0, 0.0), 30)
    if reverse:
        assert controls[0].mode == 'reverse' and controls[-1].command.v < 0.0
        assert states[-1].x < -1.0
    else:
        assert all(c.command.v >= 0.0 for c in controls)
        moving = [c.command for c in controls if c.command.v > 0.0]
        assert moving and all(abs(c.curvature) == pytest.approx(lim.max_curvature)
                              for c in moving[3:10])


def test_hold_brakes_and_no_safe_command_is_a_counted_stop():
    """Hold brakes without counting; a car whose path runs into a wall stops before it."""
    wall = box(1.5, -5.0, 2.5, 5.0)
    lim = Limits('ackermann', 1.0, 0.5, 2.5, 1.0, allow_reverse=False)     # a car that cannot back
    ctl = Controller(World([wall]), lim, DT, horizon=0.5)
    moving = BodyState(0.0, 0.0, 0.0, 0.5, 0.0)
    held = ctl.command(moving, [(0.0, 0.0), (5.0, 0.0)], hold=True)
    assert held.mode == 'hold' and held.command.v == pytest.approx(0.25) and ctl.stops == 0
    states, controls, ctl = drive(World([wall]), lim, [(0.0, 0.0), (5.0, 0.0)],
                                  BodyState(0.0, 0.0, 0.0), 120)
    assert_never_enters([wall], states, controls)
    assert ctl.stops > 0 and states[-1].x < 1.5 and controls[-1].command == Command()


def test_sweep_covers_the_arc():
    """The covering triangles hold every point of the exact arc."""
    s = BodyState(0.2, -0.1, 0.3)
    cmd = Command(0.8, 1.7)
    geoms = sweep(s, cmd, DT, 0.6)
    from shapely.ops import unary_union
    cover = unary_union(geoms).buffer(1e-12)
    total = DT + 0.6 / 0.8
    for i in range(101):
        p = integrate(s, cmd, total * i / 100)
        assert cover.contains(ShapelyPoint(p.x, p.y))
    assert sweep(s, Command(0.0, 1.0), DT, 0.6) == []


def _random_world(rng):
    """Three to six random boxes and triangles about the origin."""
    polys = []
    for _ in range(rng.integers(3, 7)):
        x, y = rng.uniform(-3.0, 3.0, 2)
        if rng.random() < 0.5:
            w, h = rng.uniform(0.05, 1.5, 2)
            polys.append(box(x, y, x + w, y + h))
        else:
            polys.append(shapely.Polygon(np.array([x, y]) + rng.uniform(-1.0, 1.0, (3, 2))))
    return [p for p in polys if p.is_valid and p.area > 1e-3]


def test_fast_path_decides_as_the_sweep():
    """
    The distance-bound shortcut of safe() gives the sweep's answer, near and far, both bodies.

    Random worlds, poses and commands within the limits; the body is often put within a few
    mm of the bound (a wall just inside or just outside reach), and moved between the queries
    so that the kept distance is reused. Both paths must be taken, and agree every time.
    """
    rng = np.random.default_rng(7)
    fast = exact = 0
    for _ in range(40):
        world = World(_random_world(rng), robot_radius=0.1)
        for kinematics in ('diff_drive', 'ackermann'):
            lim = Limits(kinematics, 1.0, 2.0, 2.5, 3.2, allow_reverse=True)
            ctl = Controller(world, lim, DT, horizon=float(rng.choice([0.0, 0.3, 0.5])))
            for _ in range(12):
                prev = Command(float(rng.uniform(lim.min_speed, 1.0)), 0.0)
                prev = clamp(Command(prev.v, float(rng.uniform(-2.0, 2.0))), prev, lim, 1e9)
                cmd = clamp(Command(float(rng.uniform(-1.0, 1.0)),
                                    float(rng.uniform(-2.0, 2.0))), prev, lim, DT)
                p = rng.uniform(-4.0, 4.0, 2)
                if rng.random() < 0.5 and not world.empty:    # put it about reach off a wall
                    d = shapely.distance(shapely.MultiPolygon(world.obstacles),
                                         ShapelyPoint(p))
                    want = ctl.reach(cmd) + float(rng.choice([-1e-6, 1e-6, -1e-3, 1e-3]))
                    if d > 0.0 and math.isfinite(want):
                        q = shapely.ops.nearest_points(shapely.MultiPolygon(world.obstacles),
                                                       ShapelyPoint(p))[0]
                        p = np.array([q.x, q.y]) + (p - [q.x, q.y]) * (want / d)
                state = BodyState(float(p[0]), float(p[1]), float(rng.uniform(-3.2, 3.2)),
                                  prev.v, prev.w)
                before = ctl.fast
                got = ctl.safe(state, cmd)
                assert got == ctl.safe_exact(state, cmd), (state, cmd)
                fast += ctl.fast - before
                exact += ctl.fast == before
    assert fast > 100 and exact > 100


def test_a_wall_just_inside_the_bound_is_not_skipped():
    """
    A straight run at a wall: beyond reach it is skipped, 1 um inside it the arc check stops it.

    The kept distance from a far point must shrink by the move (a cache that forgot the move
    would call the near pose safe), and reach must hold the horizon and the braking distance.
    """
    lim = Limits('diff_drive', 1.0, 2.0, 2.5, 3.2)
    cmd = Command(1.0, 0.0)
    ctl = Controller(World([]), lim, DT, horizon=0.5)
    r = ctl.reach(cmd)
    assert r == pytest.approx(1.0 * DT + max(0.5, 1.0 / (2 * 2.5)))
    for gap, safe in ((1e-6, True), (-1e-6, False)):
        ctl = Controller(World([box(r + gap, -1.0, r + 1.0, 1.0)]), lim, DT, horizon=0.5)
        far = BodyState(-5.0, 0.0, 0.0, 1.0, 0.0)
        assert ctl.safe(far, cmd)               # keeps the distance measured at x = -5
        near = BodyState(0.0, 0.0, 0.0, 1.0, 0.0)
        assert ctl.safe(near, cmd) is safe and ctl.safe_exact(near, cmd) is safe
        # driven at it from rest, the body stops short of the wall
        states, controls, ctl = drive(ctl.world, lim, [(0.0, 0.0), (9.0, 0.0)],
                                      BodyState(0.0, 0.0, 0.0), 60)
        assert_never_enters(ctl.world.obstacles, states, controls)
        assert max(s.x for s in states) < r + gap


def _crosses(a, b, polys):
    line = shapely.LineString([a, b])
    return any(line.intersects(p) and not line.touches(p) for p in polys)


def test_segment_clear_kept_answers_are_fresh_answers():
    """The cached segment test answers as a fresh DE-9IM test, while both ends wander."""
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(10):
        polys = _random_world(rng)
        ctl = Controller(World(polys), Limits('diff_drive'), DT)
        a, b = rng.uniform(-4.0, 4.0, 2), rng.uniform(-4.0, 4.0, 2)
        for _ in range(60):
            a, b = a + rng.normal(0.0, 0.03, 2), b + rng.normal(0.0, 0.03, 2)
            got = ctl.segment_clear(tuple(a), tuple(b))
            assert got is (not _crosses(a, b, ctl.world.obstacles)), (a, b)
            checked += 1
    # a segment moved across a box in 1 cm steps: the answer flips exactly when it should
    polys = [box(0.0, 0.0, 1.0, 1.0)]
    ctl = Controller(World(polys), Limits('diff_drive'), DT)
    answers = []
    for y in np.arange(3.0, -2.0, -0.01):
        a, b = (-1.0, float(y)), (2.0, float(y) + 0.1)
        answers.append(ctl.segment_clear(a, b))
        assert answers[-1] is (not _crosses(a, b, polys)), b
    assert sum(p != q for p, q in zip(answers, answers[1:])) == 2
    # a segment along an edge only touches: clear
    ctl = Controller(World([box(0.0, 0.0, 1.0, 1.0)]), Limits('diff_drive'), DT)
    assert ctl.segment_clear((-1.0, 0.0), (2.0, 0.0))
    assert not ctl.segment_clear((-1.0, 0.5), (2.0, 0.5))
    assert checked == 600
