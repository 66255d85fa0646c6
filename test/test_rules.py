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

"""One test per rule of docs/design.md section 3, asserting the positions each rule gives."""

import math
import random

from chase_planner.core.avoidance import METHODS
from chase_planner.core.geometry import polyline_length
from chase_planner.core.pursuit import PlannerConfig, Pursuer, Status
from chase_planner.core.world import World
import pytest
from shapely.geometry import box

WALL = box(1, -5, 2, 5)


def pursuer(polys, start, method='shortest_leap', **kw):
    kw.setdefault('chaser_step', 1.0)
    return Pursuer(World(polys), PlannerConfig(method=method, **kw), start)


@pytest.mark.parametrize('method', ['shortest_leap', 'iterative_recovery'])
def test_rule1_no_target_holds_idle_then_target_lost(method):
    p = pursuer([], (0.0, 0.0), method)
    r = p.tick(None)
    assert r.status is Status.IDLE and r.position == (0.0, 0.0) and r.moved == ((0.0, 0.0),)
    p.tick((5.0, 0.0))
    r = p.tick(None)
    assert r.status is Status.TARGET_LOST and r.position == (1.0, 0.0)


def test_rule2_capture_holds():
    p = pursuer([], (0.0, 0.0), capture_radius=0.5)
    r = p.tick((0.3, 0.3))
    assert r.status is Status.CAPTURED and r.position == (0.0, 0.0)


def test_rule2_capture_on_the_step_that_reaches_the_target():
    p = pursuer([], (0.0, 0.0), capture_radius=0.1)
    r = p.tick((0.6, 0.8))                  # r = 1 = h: NEXT = T
    assert r.status is Status.CAPTURED and r.position == pytest.approx((0.6, 0.8))


@pytest.mark.parametrize('target, expected', [
    ((3.0, 4.0), (0.6, 0.8)),               # eqs. 5-6: h / r of the way
    ((0.3, 0.4), (0.3, 0.4)),               # r <= h: the target itself
    ((-10.0, 0.0), (-1.0, 0.0)),
])
def test_rule3_direct_step_eqs_5_6(target, expected):
    r = pursuer([], (0.0, 0.0), capture_radius=0.0).tick(target)
    assert r.status in (Status.CHASING, Status.CAPTURED)
    assert r.position == pytest.approx(expected, abs=1e-12)


def test_rule4_next_inside_moves_to_circle_point_nearest_target():
    # NEXT = (1.5, 0.04) is inside the wall; circle (C, 1) meets x = 1 at y = +-0.866.
    r = pursuer([WALL], (0.5, 0.0)).tick((5.0, 0.2))
    assert r.status is Status.CHASING
    assert r.position == pytest.approx((1.0, math.sqrt(0.75)), abs=1e-9)


def test_rule4_target_inside_obstacle_aims_at_nearest_boundary_point():
    p = pursuer([box(4, -1, 6, 1)], (0.0, 0.3), capture_radius=0.1)
    r = p.tick((4.5, 0.3))
    assert r.target_in_obstacle and 'target_in_obstacle' in r.flags
    assert r.aim == pytest.approx((4.0, 0.3))
    for _ in range(10):
        r = p.tick((4.5, 0.3))
    assert r.position == pytest.approx((4.0, 0.3))     # waits at the aim point, outside
    assert r.status is not Status.CAPTURED


def test_rule5_segment_entry_invokes_avoidance_at_insc_point():
    thin = box(1.0, -1.0, 1.2, 1.0)      # NEXT = (2, 0) is free, but C -> NEXT crosses it
    r = pursuer([thin], (0.0, 0.0), chaser_step=2.0).tick((10.0, 0.5))
    assert r.status is Status.AVOIDING
    assert r.moved[1] == pytest.approx((1.0, 0.05), abs=1e-9)     # INSC_POINT, d ~ 1
    assert polyline_length(r.moved) == pytest.approx(2.0)


def test_rule5_free_segment_moves_straight():
    r = pursuer([box(1, 2, 2, 3)], (0.0, 0.0)).tick((10.0, 0.0))
    assert r.status is Status.CHASING and r.moved == ((0.0, 0.0), (1.0, 0.0))


@pytest.mark.parametrize('side', [1.0, -1.0])
def test_rule6_shortest_leap_walks_both_ways_and_takes_the_nearer(side):
    thin = box(1.0, -3.0, 1.2, 3.0)
    p = pursuer([thin], (0.0, 0.0), chaser_step=2.0)
    r = p.tick((10.0, 0.2 * side))
    # C -> NEXT enters at INSC_POINT (1, 0.02 side), d = |P - C|; then the rest of h along
    # the edge, towards the end nearer the target
    d = math.hypot(1.0, 0.02)
    assert r.moved[1] == pytest.approx((1.0, 0.02 * side), abs=1e-9)
    assert r.position == pytest.approx((1.0, side * (0.02 + 2.0 - d)), abs=1e-9)
    assert polyline_length(r.moved) == pytest.approx(2.0)


def test_rule6_shortest_leap_pendulum_locks_at_threshold_then_progresses():
    # A static target behind the middle of a wide wall: each leap flips direction.
    p = pursuer([box(-6, 3, 6, 3.5)], (0.1, 0.0), chaser_step=0.5, pendulum_threshold=5)
    results = [p.tick((0.2, 6.0)) for _ in range(80)]
    locked_at = next(i for i, r in enumerate(results) if r.pendulum_locked)
    flips = 0
    last_y = None
    for r in results[:locked_at + 1]:
        if r.status is Status.AVOIDING:
            dx = r.moved[-1][0] - r.moved[0][0]
            if last_y is not None and (dx > 0) != last_y:
                flips += 1
            last_y = dx > 0
    assert flips == 5                       # the lock engages on the 5th consecutive flip
    assert all(r.status is Status.AVOIDING for r in results[locked_at:locked_at + 10])
    assert results[-1].status is Status.CAPTURED
    assert all(not r.pendulum_locked for r in results[-5:])


def test_rule6_pendulum_threshold_zero_never_locks():
    p = pursuer([box(-6, 3, 6, 3.5)], (0.1, 0.0), chaser_step=0.5, pendulum_threshold=0)
    results = [p.tick((0.2, 6.0)) for _ in range(60)]
    assert not any(r.pendulum_locked for r in results)
    assert results[-1].status is Status.AVOIDING      # still swinging: the paper's pendulum


def test_rule6_iterative_recovery_commits_to_vertex_without_resensing():
    wall = box(5, -6, 5.5, 6)
    p = pursuer([wall], (5.0, 1.0), 'iterative_recovery', chaser_step=0.5)
    r = p.tick((10.0, 3.0))
    assert r.status is Status.AVOIDING
    assert r.path[-1] == pytest.approx((5.5, 6.0))       # K: first vertex that sees T
    # the target jumps to the other end: the committed detour is still followed
    while p.avoider.detour:
        r = p.tick((10.0, -6.0))
        assert r.status is Status.AVOIDING
    assert r.position == pytest.approx((5.5, 6.0))


def test_rule6_iterative_recovery_meeting_walks_is_unreachable():
    ring = box(0, 0, 10, 10).difference(box(3, 3, 7, 7))
    p = pursuer([ring], (5.0, 5.0), 'iterative_recovery', reachability_guard=False)
    results = [p.tick((15.0, 5.0)) for _ in range(6)]
    assert results[-1].status is Status.UNREACHABLE
    assert results[-1].position == results[-2].position         # announced and holding
    assert all(r.status is not Status.CAPTURED for r in results)


@pytest.mark.parametrize('method', ['shortest_leap', 'iterative_recovery'])
def test_rule7_reachability_guard(method):
    ring = box(0, 0, 10, 10).difference(box(3, 3, 7, 7))
    r = pursuer([ring], (5.0, 5.0), method).tick((15.0, 5.0))
    assert r.status is Status.UNREACHABLE and r.position == (5.0, 5.0)


def test_chaser_may_start_on_a_boundary():
    p = pursuer([box(0, 0, 2, 2)], (0.0, 1.0))
    assert p.tick((-5.0, 1.0)).status is Status.CHASING          # away from it: free
    q = pursuer([box(0, 0, 2, 2)], (0.0, 1.0))
    r = q.tick((5.0, 1.0))                                       # into it: d = 0, leap h
    assert r.status is Status.AVOIDING and r.moved[0] == (0.0, 1.0)
    assert polyline_length(r.moved) == pytest.approx(1.0)


@pytest.mark.parametrize('method', sorted(METHODS))
def test_chaser_covered_by_new_obstacles_walks_out_at_h_per_tick(method):
    p = pursuer([], (0.0, 0.0), method, chaser_step=0.1)
    p.tick((20.0, 0.0))
    start = p.position
    p.set_world(World([box(-5, -5, 5, 5)]))       # a new map covers the chaser
    out = []
    for _ in range(80):
        r = p.tick((20.0, 0.0))
        assert polyline_length(r.moved) <= 0.1 + 1e-12
        if 'chaser_in_obstacle' not in r.flags:
            break
        out.append(r)
    # straight to the nearest boundary point, 0.1 a tick, then planning resumes
    depth = min(5.0 - abs(start[0]), 5.0 - abs(start[1]))
    assert len(out) == math.ceil(depth / 0.1 - 1e-9)
    assert all(r.status is Status.AVOIDING for r in out)
    travelled = sum(polyline_length(r.moved) for r in out)
    assert travelled == pytest.approx(depth)
    assert p.world.on_boundary(0, out[-1].position)
    assert 'chaser_in_obstacle' not in r.flags and p.world.is_free(r.position)


@pytest.mark.parametrize('noise', [0.0, 1e-6, 1e-3])
def test_pose_feedback_noise_keeps_the_pendulum_lock(noise):
    """A real robot never reports exactly the command: the method must keep its state."""
    rng = random.Random(1)
    p = pursuer([box(-6, 3, 6, 3.5)], (0.0, 0.0), chaser_step=0.5, pendulum_threshold=5)
    results = []
    for k in range(120):
        r = p.tick((-1.0 if k % 2 else 1.0, 6.0))
        results.append(r)
        if r.status is Status.CAPTURED:
            break
        x, y = r.position
        fed = (x + rng.uniform(-noise, noise), y + rng.uniform(-noise, noise))
        p.set_position(fed if p.world.is_free(fed) else (x, y))
    assert any(r.pendulum_locked for r in results)
    assert results[-1].status is Status.CAPTURED


def test_pose_feedback_keeps_the_committed_detour():
    wall = box(5, -6, 5.5, 6)
    p = pursuer([wall], (5.0, 1.0), 'iterative_recovery', chaser_step=0.5)
    r = p.tick((10.0, 3.0))
    assert p.avoider.detour
    x, y = r.position
    p.set_position((x - 1e-4, y))                  # a hair off the boundary, outside
    r = p.tick((10.0, -6.0))                       # the target jumps: the commitment stays
    assert r.moved[0] == (x - 1e-4, y) and r.status is Status.AVOIDING
    while p.avoider.detour:
        r = p.tick((10.0, -6.0))
    assert r.position == pytest.approx((5.5, 6.0))


def test_chaser_start_inside_obstacle_is_refused():
    with pytest.raises(ValueError, match='inside obstacle'):
        pursuer([box(0, 0, 2, 2)], (1.0, 1.0))


@pytest.mark.parametrize('kw', [
    {'method': 'warp'}, {'chaser_step': 0.0}, {'chaser_step': math.nan},
    {'capture_radius': -1.0}, {'pendulum_threshold': -1},
])
def test_config_validation(kw):
    with pytest.raises(ValueError):
        PlannerConfig(**kw)


def test_target_start_outside_bounds_is_refused():
    from chase_planner.core.target import make_motion
    with pytest.raises(ValueError, match='outside the bounds'):
        make_motion('random_walk', (100.0, 0.0), 0.5, None, (-50, -50, 50, 50))
