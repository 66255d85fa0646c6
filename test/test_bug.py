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

"""Bug0, Bug1 and Bug2: each one's defining behaviour and its verdicts."""

from chase_planner.core.geometry import dist, polyline_length
from chase_planner.core.pursuit import PlannerConfig, Pursuer, Status
from chase_planner.core.world import World
import pytest
from shapely.geometry import box, Polygon

H = 0.5
RING = Polygon([(0, 0), (10, 0), (10, 10), (0, 10)], [[(2, 2), (8, 2), (8, 8), (2, 8)]])
# a hook: walking from the hit point (-1, 0) in ring order crosses the m-line y = 0 first at
# (-2, 0), farther from the target than the hit point, then at (1, 0), closer
HOOK = [box(-1, -1, 1, 1), box(-2.5, -2, 1, -1), box(-2.5, -2, -2, 0.5)]


def chase(method, polys, start, target, guard=True, max_ticks=400):
    world = World(polys)
    cfg = PlannerConfig(method=method, chaser_step=H, capture_radius=0.01,
                        reachability_guard=guard)
    p = Pursuer(world, cfg, start)
    results = []
    for _ in range(max_ticks):
        r = p.tick(target)
        results.append(r)
        assert polyline_length(r.moved) <= H + 1e-9
        if r.status in (Status.CAPTURED, Status.UNREACHABLE):
            break
    return world, p, results


def visited(results):
    return [q for r in results for q in r.moved]


def passes(points, q, tol=1e-9):
    return any(dist(p, q) <= tol for p in points)


def test_bug0_follows_ring_order_even_the_long_way_and_leaves_when_target_visible():
    # tall box; the short way round is over the top, ring order (counter-clockwise) goes under
    polys = [box(-1, -1, 1, 5)]
    world, p, results = chase('bug0', polys, (-3, 4), (3, 4))
    assert results[-1].status is Status.CAPTURED
    pts = visited(results)
    assert passes(pts, (-1, -1)) and passes(pts, (1, -1))
    assert not any(q[1] > 5 + 1e-9 for q in pts)
    # it leaves at the first corner from which the straight line to the target clears the box
    assert p.avoider.leaves == [pytest.approx((1.0, -1.0))]


def test_bug1_goes_round_the_whole_obstacle_then_leaves_at_the_closest_point():
    polys = [box(-1, -1, 1, 1)]
    target = (3, 0.5)
    world, p, results = chase('bug1', polys, (-3, 0), target)
    assert results[-1].status is Status.CAPTURED
    hit = p.avoider.hits[0]
    leave = p.avoider.leaves[0]
    assert leave == pytest.approx((1.0, 0.5))  # the boundary point closest to the target
    # everything moved between the hit and the leave is on the boundary and covers it all
    pts = visited(results)
    i = next(k for k, q in enumerate(pts) if dist(q, hit) <= 1e-9)
    j = next(k for k, q in enumerate(pts) if k > i and dist(q, leave) <= 1e-9
             and polyline_length(pts[i:k + 1]) > 8)
    on_boundary = pts[i:j + 1]
    assert all(world.on_boundary(0, q) for q in on_boundary)
    for corner in [(-1, -1), (1, -1), (1, 1), (-1, 1)]:
        assert passes(on_boundary, corner)
    # the full perimeter (8) and then the shorter way back to the leave point
    walked = polyline_length(on_boundary)
    assert walked >= 8.0
    back = abs(world.boundary_distance(world.locate(0, hit), world.locate(0, leave)))
    assert walked == pytest.approx(8.0 + back, abs=1e-6)


def test_bug2_leaves_on_the_m_line_only_closer_than_the_hit_point():
    world, p, results = chase('bug2', HOOK, (-1.5, 0), (3, 0))
    assert results[-1].status is Status.CAPTURED
    assert p.avoider.hits[0] == pytest.approx((-1.0, 0.0))
    # the crossing at (-2, 0) is on the m-line but farther: the walk goes on round the hook
    pts = visited(results)
    assert passes(pts, (-2, 0), 1e-6) and passes(pts, (-2.5, -2))
    assert p.avoider.leaves == [pytest.approx((1.0, 0.0))]
    q = p.avoider.leaves[0]
    assert abs(q[1]) <= 1e-9 and dist(q, (3, 0)) < dist((-1, 0), (3, 0))
    assert sum(polyline_length(r.moved) for r in results) == pytest.approx(14.5, abs=1e-6)


@pytest.mark.parametrize('method', ['bug1', 'bug2'])
def test_bug1_and_bug2_announce_unreachable_after_a_full_circuit(method):
    world, p, results = chase(method, [RING], (5, 5), (12, 5), guard=False)
    assert results[-1].status is Status.UNREACHABLE
    walked = sum(polyline_length(r.moved) for r in results)
    assert walked == pytest.approx(3 + 24, abs=1e-6)  # to the hole's wall, once round it
    # the verdict is held while the target stays, without moving
    again = p.tick((12, 5))
    assert again.status is Status.UNREACHABLE and again.moved == (results[-1].position,)


def test_bug0_has_no_verdict_and_keeps_circling():
    world, p, results = chase('bug0', [RING], (5, 5), (12, 5), guard=False, max_ticks=200)
    assert all(r.status is not Status.UNREACHABLE for r in results)
    assert all(world.is_free(q) for q in visited(results))
    assert sum(polyline_length(r.moved) for r in results) == pytest.approx(200 * H)


@pytest.mark.parametrize('method', ['bug0', 'bug1', 'bug2'])
def test_a_chaser_moved_off_its_boundary_walk_still_steps_at_most_h(method):
    # pose feedback from a real robot, or a step another chaser shortened, puts the chaser
    # beside where its boundary walk left it: the next step starts from where it is, <= h
    h = 0.5
    world = World([box(-1.0, -3.0, 1.0, 3.0)])
    p = Pursuer(world, PlannerConfig(method=method, chaser_step=h, capture_radius=0.2),
                (-4.0, 0.2))
    target = (4.0, 0.0)
    for _ in range(8):
        r = p.tick(target)
    assert r.status is Status.AVOIDING          # walking along the wall
    off = (r.position[0] - 0.3 * h, r.position[1])
    p.set_position(off)
    for _ in range(20):
        start = p.position
        r = p.tick(target)
        assert r.moved[0] == start
        assert polyline_length(r.moved) <= h * (1 + 1e-9)
