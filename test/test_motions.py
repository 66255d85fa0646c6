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

"""Targets that move with purpose (core/motions.py): seeded, bounded, in free space."""

import math

from chase_planner.core.geometry import dist
from chase_planner.core.motions import DEFLECT_STEP, make_motion, MOTIONS, Patrol, TURN_ANGLE
from chase_planner.core.world import World
from hypothesis import given, HealthCheck, settings, strategies as st
import pytest
from shapely.geometry import box, Point
from strategies import scenario

PURPOSEFUL = ('constant_velocity', 'correlated_walk', 'patrol', 'evader')
BOUNDS = (-10.0, -10.0, 10.0, 10.0)


def test_the_fixed_motion_names():
    assert MOTIONS == ('random_walk', 'static', 'waypoints', 'constant_velocity',
                       'correlated_walk', 'patrol', 'evader')


def _walk(motion, steps, chaser=None):
    out = [motion.position]
    for k in range(steps):
        if chaser is not None:
            motion.set_chaser(chaser(k))
        out.append(motion.step())
    return out


@pytest.mark.parametrize('kind', PURPOSEFUL)
@settings(max_examples=8, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(sc=scenario(), seed=st.integers(0, 2**31 - 1))
def test_each_step_is_bounded_free_and_seeded(kind, sc, seed):
    polys, _, _, chaser, target = sc
    raw = World(polys)

    def run():
        m = make_motion(kind, target, 0.3, raw, BOUNDS, seed)
        return _walk(m, 60, lambda k: (chaser[0] + 0.1 * k, chaser[1]))

    path = run()
    assert path == run()                                  # equal seeds, equal walks
    for a, b in zip(path, path[1:]):
        assert dist(a, b) <= 0.3 + 1e-9
        if a != b:
            assert raw.is_free(b) and raw.segment_free(a, b)
            if kind != 'patrol':                         # patrol's route is free, not boxed
                assert BOUNDS[0] <= b[0] <= BOUNDS[2] and BOUNDS[1] <= b[1] <= BOUNDS[3]


def test_constant_velocity_goes_straight_between_turns():
    m = make_motion('constant_velocity', (0.0, 0.0), 0.25, None, (-1e3, -1e3, 1e3, 1e3), 4)
    path = _walk(m, 2000)
    headings = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(path, path[1:])]
    turns = [abs(math.remainder(h1 - h0, 2 * math.pi)) for h0, h1 in zip(headings, headings[1:])]
    turns = [t for t in turns if t > 1e-9]
    assert 0 < len(turns) < 25                           # 0.5 % of 2000 ticks: about 10
    assert all(t <= TURN_ANGLE + 1e-9 for t in turns)    # a turn, never a reversal
    assert all(dist(a, b) == pytest.approx(0.25) for a, b in zip(path, path[1:]))


@pytest.mark.parametrize('approach', [0.0, 0.6, -1.2])
def test_constant_velocity_slides_along_an_obstacle_it_meets(approach):
    """A blocked step turns by the smallest multiple of DEFLECT_STEP that frees it."""
    wall = World([box(2.0, -50.0, 3.0, 50.0)])
    m = make_motion('constant_velocity', (0.0, 0.0), 0.25, wall, (-50, -50, 50, 50), 1)
    m.heading = approach
    path = _walk(m, 40)
    for a, b in zip(path, path[1:]):
        assert dist(a, b) == pytest.approx(0.25) and wall.segment_free(a, b)
    last = math.atan2(path[-1][1] - path[-2][1], path[-1][0] - path[-2][0])
    assert path[-1][0] <= 2.0 and abs(abs(last) - math.pi / 2) <= DEFLECT_STEP + 1e-9
    if approach:                                          # it keeps the side it came from
        assert math.copysign(1.0, last) == math.copysign(1.0, approach)


def test_correlated_walk_turns_a_little_every_tick():
    m = make_motion('correlated_walk', (0.0, 0.0), 0.25, None, (-1e3, -1e3, 1e3, 1e3), 5)
    path = _walk(m, 100)
    headings = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(path, path[1:])]
    pairs = zip(headings, headings[1:])
    changes = [abs(math.remainder(h1 - h0, 2 * math.pi)) for h0, h1 in pairs]
    assert all(c > 0 for c in changes) and sum(changes) / len(changes) < 0.5


def test_patrol_walks_its_circuit_around_obstacles():
    world = World([box(4.0, -1.0, 6.0, 1.0)])
    m = Patrol((0.0, 0.0), 0.5, [(10.0, 0.0)], world)
    path = _walk(m, 200)
    assert (10.0, 0.0) in path                                  # reaches the waypoint
    assert any(dist(p, (0.0, 0.0)) < 0.5 for p in path[30:])    # and comes back
    assert all(world.segment_free(a, b) for a, b in zip(path, path[1:]))


def test_patrol_without_waypoints_takes_a_seeded_square():
    a = make_motion('patrol', (0.0, 0.0), 0.5, None, BOUNDS, 1)
    b = make_motion('patrol', (0.0, 0.0), 0.5, None, BOUNDS, 2)
    assert len(a.waypoints) == 4 and a.waypoints != b.waypoints
    assert all(BOUNDS[0] <= x <= BOUNDS[2] and BOUNDS[1] <= y <= BOUNDS[3]
               for x, y in a.waypoints)


def test_the_evader_runs_away_in_the_open():
    m = make_motion('evader', (1.0, 0.0), 0.3, None, (-1e3, -1e3, 1e3, 1e3), 0)
    assert m.step() == (1.0, 0.0)                  # no chaser known yet: it stands still
    path = _walk(m, 20, lambda k: (0.0, 0.0))
    gaps = [dist(p, (0.0, 0.0)) for p in path]
    assert all(b > a for a, b in zip(gaps, gaps[1:]))
    assert gaps[-1] > 1.0 + 20 * 0.3 * math.cos(math.pi / 24) - 1e-9


def test_the_evader_keeps_a_pillar_between_itself_and_the_chaser():
    """Lion and man: a chaser creeping round the pillar; the evader stays on the far side."""
    world = World([box(-2.0, -2.0, 2.0, 2.0)])
    m = make_motion('evader', (3.0, 0.0), 0.45, world, (-5, -5, 5, 5), 3)

    def lion(k):
        a = math.pi + 0.05 * k
        return (3.0 * math.cos(a), 3.0 * math.sin(a))

    path = _walk(m, 60, lion)
    for k, p in enumerate(path[1:]):
        assert not world.segment_free(lion(k), p)      # never in the chaser's sight


@pytest.mark.parametrize('seed', range(4))
def test_the_evader_rounds_a_corner_with_the_chaser_behind_it(seed):
    """
    At the pillar's corner, the chaser coming up the side behind it, the evader goes on round.

    A step that rounds the corner ends up to a step from the pillar; counted from the boundary
    the hugging penalty outweighed the gain and the evader stood at the corner until caught.
    """
    world = World([box(-2.0, -2.0, 2.0, 2.0)])
    m = make_motion('evader', (2.02, 1.97), 0.45, world, (-5, -5, 5, 5), seed)
    path = _walk(m, 6, lambda k: (2.0, -1.1 + 0.5 * k))
    assert all(a != b for a, b in zip(path, path[1:]))            # never stands still
    assert path[-1][1] > 2.0 and path[-1][0] < 1.0                # along the top, away
    edges = world.obstacles[0].boundary
    assert all(edges.distance(Point(p)) <= 2 * 0.45 for p in path)    # it hugs the pillar
