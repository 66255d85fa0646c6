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
A chaser that new obstacles cover leaves by the shortest way out (docs/design.md rule 1c).

An obstacle set that arrives over the chaser (a late map, docs/design.md section 17): the
chaser walks straight to the nearest point of the covering obstacle's boundary, at most h a
tick and each tick exactly h shallower, so it is out after ceil(depth / h) ticks (a point
within EPS of the boundary is out, section 3.1); it is counted and flagged, and it never
enters an obstacle again. Also the hold of :meth:`Pursuer.wait` (WAITING_FOR_MAP).
"""

import math

from chase_planner.core.avoidance import METHODS
from chase_planner.core.geometry import EPS, polyline_length
from chase_planner.core.pursuit import PlannerConfig, Pursuer, Status
from chase_planner.core.world import World
from hypothesis import assume, given, HealthCheck, settings
from hypothesis import strategies as st
import pytest
from shapely.geometry import box, Point as SPoint
from strategies import coord, obstacle

FAST_METHODS = sorted(m for m in METHODS if m != 'dstar_lite')
FLAG = 'chaser_in_obstacle'


def depth_in(polygon, p):
    """Return how deep ``p`` lies inside ``polygon`` (0 outside or on its boundary)."""
    q = SPoint(p)
    return polygon.boundary.distance(q) if polygon.contains(q) else 0.0


@st.composite
def arrival(draw):
    """Draw a new obstacle set, a chaser point inside one of its (inflated) obstacles, a step."""
    polys = draw(st.lists(obstacle(), min_size=1, max_size=5))
    world = World(polys, robot_radius=draw(st.sampled_from([0.0, 0.15, 0.5])))
    i = draw(st.integers(0, len(world.obstacles) - 1))
    x0, y0, x1, y1 = world.obstacles[i].bounds
    fx, fy = draw(st.floats(0.0, 1.0)), draw(st.floats(0.0, 1.0))
    chaser = (x0 + fx * (x1 - x0), y0 + fy * (y1 - y0))
    assume(world.obstacle_at(chaser) == i)
    target = draw(st.one_of(st.none(), st.tuples(coord, coord)))
    return world, i, chaser, target, draw(st.sampled_from(FAST_METHODS)), draw(
        st.floats(0.05, 1.0))


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(case=arrival())
def test_a_chaser_under_a_new_obstacle_leaves_by_the_shortest_way(case):
    world, i, chaser, target, method, h = case
    p = Pursuer(World(), PlannerConfig(method=method, chaser_step=h, capture_radius=0.2),
                chaser)
    p.set_world(world)                        # the set arrives over the chaser
    polygon = world.obstacles[i]
    depth = depth_in(polygon, chaser)
    expected = math.ceil((depth - EPS) / h)
    out = 0
    while True:
        r = p.tick(target)
        if FLAG not in r.flags:
            break
        out += 1
        assert out <= expected
        assert r.status is Status.AVOIDING
        assert polyline_length(r.moved) <= h + 1e-12
        # straight towards the nearest boundary point: h shallower a tick, never deeper
        # anywhere along the step
        now = depth_in(polygon, r.position)
        assert now == pytest.approx(max(0.0, depth - h), abs=1e-9)
        a, b = r.moved[0], r.moved[-1]
        assert depth_in(polygon, ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)) <= depth + 1e-9
        assert r.target == target
        depth = now
    assert out == expected
    assert p.exits == 1 and p.exit_ticks == expected
    # out: planning goes on, and the chaser never enters an obstacle again
    for _ in range(40):
        assert FLAG not in r.flags
        assert world.polyline_free(r.moved) and world.obstacle_at(r.position) is None
        assert polyline_length(r.moved) <= h + 1e-12
        r = p.tick(target)
    assert p.exits == 1 and p.exit_ticks == expected


def test_the_exit_needs_no_target():
    """docs/design.md rule 1c comes before 1a: with no target the chaser leaves, then idles."""
    p = Pursuer(World(), PlannerConfig(chaser_step=0.5), (0.2, 0.0))
    p.set_world(World([box(-3, -1, 3, 1)]))     # 0.8 m below its nearest edge, y = 1
    results = [p.tick(None) for _ in range(3)]
    assert [r.status for r in results] == [Status.AVOIDING, Status.AVOIDING, Status.IDLE]
    assert [FLAG in r.flags for r in results] == [True, True, False]
    assert results[0].position == pytest.approx((0.2, 0.5))
    assert results[1].position == pytest.approx((0.2, 1.0))
    assert results[2].position == results[1].position
    assert results[0].target is None
    assert p.exits == 1 and p.exit_ticks == 2


def test_each_arrival_over_the_chaser_is_counted():
    p = Pursuer(World(), PlannerConfig(chaser_step=1.0), (0.0, 0.0))
    p.set_world(World([box(-0.5, -2, 2, 2)]))
    r = p.tick((10.0, 0.0))
    assert FLAG in r.flags and r.position == pytest.approx((-0.5, 0.0)) and p.exits == 1
    assert FLAG not in p.tick((10.0, 0.0)).flags and p.exits == 1
    assert p.position == pytest.approx((-0.5, -1.0))   # the leap along the new boundary
    p.set_world(World([box(-5, -1.5, 5, 1.5)]))     # another set, over the chaser again
    r = p.tick((10.0, 0.0))
    assert FLAG in r.flags and p.exits == 2 and p.exit_ticks == 2
    assert r.aim == pytest.approx((-0.5, -1.5))     # the nearest point of the new boundary
    assert r.position == pytest.approx((-0.5, -1.5))


def test_wait_holds_without_planning():
    """WAITING_FOR_MAP: the chaser stays, the method keeps its state, ticks are not counted."""
    p = Pursuer(World([box(1, -5, 2, 5)]), PlannerConfig(chaser_step=0.5), (0.0, 0.0))
    p.tick((5.0, 0.0))
    before, avoider, ticks = p.position, p.avoider, p.ticks
    r = p.wait((5.0, 0.0))
    assert r.status is Status.WAITING_FOR_MAP
    assert r.position == before and r.moved == (before,) and r.path == (before,)
    assert r.target == (5.0, 0.0) and r.flags == ()
    assert p.position == before and p.avoider is avoider and p.ticks == ticks
    assert p.wait(None).target is None
    with pytest.raises(ValueError, match='target'):
        p.wait((math.nan, 0.0))


def test_a_bag_trace_leaves_out_the_holds_before_the_chase():
    """A recorded run drawn as a trace starts with the chase, not with the wait for the map."""
    from chase_planner.core.trace import trace_tick
    from chase_planner.io.run import _chase_ticks
    words = ['IDLE', 'WAITING_FOR_MAP', 'WAITING_FOR_MAP', 'IDLE', 'WAITING_FOR_MAP',
             'CHASING', 'AVOIDING', 'CAPTURED', 'CAPTURED']
    ticks = [trace_tick(k, (5.0, 0.0), (0.1 * max(0, k - 4), 0.0), w, [(0.0, 0.0)])
             for k, w in enumerate(words)]
    out = _chase_ticks(ticks)
    assert [t['state'] for t in out] == ['IDLE', 'CHASING', 'AVOIDING', 'CAPTURED']
    assert [t['tick'] for t in out] == [0, 1, 2, 3]
