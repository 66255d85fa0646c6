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

"""D* Lite on the grid: replanning when the goal moves, reuse when only the start moves."""

from chase_planner.core.avoidance.dstar_lite import Grid
from chase_planner.core.geometry import polyline_length
from chase_planner.core.pursuit import PlannerConfig, Pursuer, Status
from chase_planner.core.target import Waypoints
from chase_planner.core.world import World
import pytest
from shapely.geometry import box, Polygon

H = 0.5
WALL = [box(-0.5, -4, 0.5, 4)]


def config(**kw):
    base = {'method': 'dstar_lite', 'chaser_step': H, 'capture_radius': 0.2,
            'grid_resolution': 0.25}
    base.update(kw)
    return PlannerConfig(**base)


def test_static_goal_is_planned_once_and_later_ticks_reuse_the_search():
    world = World(WALL)
    p = Pursuer(world, config(), (-3, 0))
    first = None
    for k in range(200):
        r = p.tick((3, 0))
        assert world.polyline_free(r.moved)
        if k == 0:
            first = p.avoider.expansions
        if r.status is Status.CAPTURED:
            break
    assert r.status is Status.CAPTURED
    assert p.avoider.replans == 1
    # moving the start only bumps km: the later ticks together expand far less than the first
    assert p.avoider.expansions - first < first / 2
    # around the wall's end, not through it: at least the 8-connected detour
    assert k + 1 >= (2 * ((3 ** 2 + 4 ** 2) ** 0.5)) / H - 1


def test_replans_when_the_goal_cell_changes_and_still_reaches_it():
    world = World(WALL)
    p = Pursuer(world, config(), (-2, 0.5))
    paths = []
    for k in range(200):
        # the target waits below the wall's lower end, then jumps past its upper end
        r = p.tick((3, -3.5) if k < 3 else (3, 3.5))
        assert world.polyline_free(r.moved)
        assert polyline_length(r.moved) <= H + 1e-9
        paths.append(r.path)
        if r.status is Status.CAPTURED:
            break
    assert r.status is Status.CAPTURED
    # one search per goal cell, the chaser's own moves only bump km
    assert p.avoider.replans == 2
    # the committed path went under the wall first, over it after the jump
    assert min(q[1] for q in paths[2]) < -4 and max(q[1] for q in paths[2]) < 4
    assert max(q[1] for q in paths[3]) > 4 and min(q[1] for q in paths[3]) > -4


def test_moving_target_is_reached_with_one_replan_per_goal_cell_change():
    world = World(WALL)
    target = Waypoints((3, -3), 0.1, [(3, 3), (2, 3)], world)
    p = Pursuer(world, config(), (-3, -3))
    changes, last = 0, None
    for ticks in range(1, 400):
        r = p.tick(target.position)
        assert world.polyline_free(r.moved)
        cell = p.avoider._grid.cell(r.aim)
        changes += cell != last
        last = cell
        if r.status is Status.CAPTURED:
            break
        target.step()
    assert r.status is Status.CAPTURED
    assert p.avoider.replans == changes
    assert 1 < changes < ticks


def test_grid_edge_that_clips_a_corner_is_not_taken():
    # a tiny obstacle on the shared corner of two diagonal cells; both centres are free
    world = World([box(0.24, 0.24, 0.26, 0.26)])
    grid = Grid(world, 0.25, (0.0, 0.0), (4, 4))
    a, b = grid.cell((0.1, 0.1)), grid.cell((0.4, 0.4))
    assert not grid.blocked[a] and not grid.blocked[b]
    assert b not in [v for v, _ in grid.succ(a)]
    # the other diagonal through the same corner is clipped too; straight edges are fine
    c, d = grid.cell((0.4, 0.1)), grid.cell((0.1, 0.4))
    assert d not in [v for v, _ in grid.succ(c)]
    assert c in [v for v, _ in grid.succ(a)]


def test_unreachable_when_no_grid_path_exists():
    ring = Polygon([(0, 0), (10, 0), (10, 10), (0, 10)], [[(2, 2), (8, 2), (8, 8), (2, 8)]])
    world = World([ring])
    p = Pursuer(world, config(reachability_guard=False, grid_resolution=0.5), (5, 5))
    r = p.tick((12, 5))
    assert r.status is Status.UNREACHABLE and r.position == (5, 5)


@pytest.mark.parametrize('res', [0.1, 0.25, 0.5])
def test_path_around_a_box_is_close_to_the_octile_optimum(res):
    world = World([box(-1, -1, 1, 1)])
    p = Pursuer(world, config(grid_resolution=res, capture_radius=0.0), (-3, 0))
    walked = 0.0
    for _ in range(200):
        r = p.tick((3, 0))
        walked += polyline_length(r.moved)
        if r.status is Status.CAPTURED:
            break
    assert r.status is Status.CAPTURED
    exact = 2 + 2 * 5 ** 0.5
    # never shorter than the true shortest path; octile paths are at most ~8 % longer, plus
    # the legs to and from cell centres
    assert exact - 1e-9 <= walked <= 1.09 * exact + 4 * res


def test_grid_is_capped_with_a_clear_error():
    p = Pursuer(World(WALL), config(), (-3, 0))
    with pytest.raises(ValueError, match='raise grid_resolution'):
        p.tick((1e5, 1e5))


def test_grids_kept_per_world_are_bounded():
    from chase_planner.core.avoidance import dstar_lite
    world = World(WALL)
    p = Pursuer(world, config(grid_resolution=0.5), (-3, 0))
    for k in range(12):                      # a target that keeps leaving the grid
        p.tick((5.0 + 40.0 * k, 0.0))
    assert len(dstar_lite._GRIDS[world]) <= dstar_lite._KEEP_GRIDS
