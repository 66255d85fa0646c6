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

"""The assigner (docs/design.md section 14) against brute force, rectangular, hysteresis."""

import itertools
import math

from chase_planner.core.assign import Assigner, cost_matrix, path_time, solve, total_cost
from chase_planner.core.params import Spare
from chase_planner.core.world import World
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from shapely.geometry import box


def brute_force(cost: np.ndarray):
    """Return (finite pairs, least total) over every one-to-one assignment."""
    k, m = cost.shape
    best = (0, 0.0)
    rows = range(k)
    for cols in itertools.permutations(range(max(k, m)), k):
        pairs = [(i, j) for i, j in zip(rows, cols) if j < m and math.isfinite(cost[i, j])]
        n, t = len(pairs), sum(cost[i, j] for i, j in pairs)
        if n > best[0] or (n == best[0] and t < best[1] - 1e-12):
            best = (n, t)
    return best


entries = st.one_of(st.floats(0.0, 100.0), st.just(math.inf))


@settings(max_examples=150, deadline=None)
@given(k=st.integers(1, 5), m=st.integers(1, 5), data=st.data())
def test_solve_is_optimal_against_all_permutations(k, m, data):
    cost = np.array(data.draw(st.lists(st.lists(entries, min_size=m, max_size=m),
                                       min_size=k, max_size=k)), dtype=float)
    choice = solve(cost)
    assert len(choice) == k
    owned = [j for j in choice if j is not None]
    assert len(owned) == len(set(owned)), 'a target with two owners'
    assert all(math.isfinite(cost[i, j]) for i, j in enumerate(choice) if j is not None)
    n, total = total_cost(cost, choice)
    bn, bt = brute_force(cost)
    assert n == bn
    assert total == pytest.approx(bt, rel=1e-9, abs=1e-9)


def test_rectangular_more_chasers_and_more_targets():
    cost = np.array([[4.0, 1.0], [2.0, 8.0], [3.0, 3.0]])      # 3 chasers, 2 targets
    assert solve(cost) == (1, 0, None)
    assert solve(cost.T) == (1, 0)                               # 2 chasers, 3 targets
    wide = np.array([[5.0, 1.0, 9.0, 2.0]])
    assert solve(wide) == (1,)


def test_infinite_pairs_are_never_assigned_and_do_not_block_the_others():
    inf = math.inf
    cost = np.array([[inf, inf], [1.0, inf], [2.0, 5.0]])
    assert solve(cost) == (None, 0, 1)
    assert solve(np.full((2, 3), inf)) == (None, None)
    with pytest.raises(ValueError, match='NaN'):
        solve(np.array([[math.nan]]))


def test_hysteresis_keeps_an_assignment_within_the_margin():
    a = Assigner(margin=0.2, spare=Spare.HOLD)
    first = a.update(np.array([[1.0, 2.0], [2.0, 1.0]]))
    assert first.owners == (0, 1) and first.changed
    # the swap is now optimal (total 2.0) but the kept one costs 2.2 <= 1.2 * 2.0
    kept = a.update(np.array([[1.2, 1.0], [1.0, 1.0]]))
    assert kept.owners == (0, 1) and not kept.changed
    assert kept.total == pytest.approx(2.2)
    # beyond the margin: 2.6 > 1.2 * 2.0, the optimum replaces it
    moved = a.update(np.array([[1.6, 1.0], [1.0, 1.0]]))
    assert moved.owners == (1, 0) and moved.changed


def test_margin_zero_follows_every_better_optimum():
    a = Assigner(margin=0.0, spare=Spare.HOLD)
    a.update(np.array([[1.0, 2.0], [2.0, 1.0]]))
    assert a.update(np.array([[1.01, 1.0], [1.0, 1.0]])).owners == (1, 0)


def test_a_captured_or_lost_target_reassigns_at_once():
    a = Assigner(margin=10.0, spare=Spare.HOLD)
    assert a.update(np.array([[1.0, 5.0], [5.0, 1.0], [2.0, 2.0]])).owners == (0, 1, None)
    # target 0 captured: its column is inf; chaser 0 is free, chaser 2 holds
    out = a.update(np.array([[math.inf, 5.0], [math.inf, 1.0], [math.inf, 2.0]]))
    assert out.owners == (None, 1, None) and out.changed
    # target 1 lost too: nothing is assigned
    out = a.update(np.full((3, 2), math.inf))
    assert out.owners == (None, None, None) and out.changed


def test_hysteresis_never_keeps_fewer_pairs_than_possible():
    a = Assigner(margin=10.0, spare=Spare.HOLD)
    assert a.update(np.array([[1.0, math.inf], [math.inf, math.inf]])).owners == (0, None)
    # a second target becomes reachable for chaser 1: the kept one would cover fewer
    assert a.update(np.array([[1.0, 9.0], [math.inf, 9.0]])).owners == (0, 1)


def test_spare_chasers_join_the_nearest_chase_or_hold():
    cost = np.array([[1.0, 9.0], [9.0, 1.0], [8.0, 3.0], [math.inf, math.inf]])
    join = Assigner(spare=Spare.JOIN).update(cost)
    assert join.owners == (0, 1, None, None)
    assert join.targets == (0, 1, 1, None)     # chaser 2 joins target 1; 3 reaches nothing
    hold = Assigner(spare=Spare.HOLD).update(cost)
    assert hold.targets == hold.owners == (0, 1, None, None)


def test_path_cost_is_the_geodesic_over_the_speed_and_inf_when_unreachable():
    wall = World([box(-0.5, -5.0, 0.5, 5.0)])
    assert path_time(wall, (-3.0, 6.0), 0.5, (3.0, 6.0)) == pytest.approx(12.0)
    around = path_time(wall, (-3.0, 0.0), 0.5, (3.0, 0.0))
    straight = 2 * math.hypot(2.5, 5.0) + 1.0
    assert around == pytest.approx(straight / 0.5)
    room = World([box(-3, -3, 3, 3).difference(box(-2, -2, 2, 2))])
    assert path_time(room, (0.0, 0.0), 0.5, (5.0, 5.0)) == math.inf
    m = cost_matrix(wall, [(-3.0, 6.0), (-3.0, 0.0)], 0.5, [(3.0, 6.0), None])
    assert m[0, 0] == pytest.approx(12.0) and math.isinf(m[0, 1]) and math.isinf(m[1, 1])
    free = cost_matrix(World(), [(0.0, 0.0)], 2.0, [(3.0, 4.0)])
    assert free[0, 0] == pytest.approx(2.5)
    calls = []
    injected = cost_matrix(World(), [(0.0, 0.0)], 2.0, [(3.0, 4.0)],
                           cost=lambda w, c, s, t, v: calls.append(v) or 7.0)
    assert injected[0, 0] == 7.0 and calls == [(0.0, 0.0)]


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 10 ** 6), kind=st.sampled_from(['convex', 'walls', 'u_c', 'gaps',
                                                           'enclosure', 'star']))
def test_geodesic_matrix_is_the_pairwise_path_time(seed, kind):
    from chase_planner.bench.reliability import random_world
    from chase_planner.core.fleet import spread_starts
    polys, radius = random_world(seed, kind, 0.5)
    world = World(polys, robot_radius=radius)
    arena = (-12.0, -12.0, 12.0, 12.0)
    chasers = spread_starts(world, [], 4, arena, seed)
    targets = spread_starts(World(polys), [], 3, arena, seed + 1)   # some inside inflation
    m = cost_matrix(world, chasers, 0.5, targets)
    for i, c in enumerate(chasers):
        for j, t in enumerate(targets):
            want = path_time(world, c, 0.5, t)
            if math.isinf(want):
                assert math.isinf(m[i, j])
            else:
                assert m[i, j] == pytest.approx(want, rel=1e-6, abs=1e-6), (i, j)


# --- the time to intercept (docs/design.md section 14: the cost is the time to intercept) ------

@pytest.mark.parametrize('velocity, expected', [
    ((-1.0, 0.0), 5.0),      # coming head-on: they meet half way, |10 - t| = t
    ((0.5, 0.0), 20.0),      # running away at half the speed: |10 + 0.5 t| = t
    ((0.0, 0.0), 10.0),      # standing: the time to where it is
])
def test_intercept_time_replaces_the_time_to_where_the_target_is(velocity, expected):
    m = cost_matrix(World(), [(0.0, 0.0)], 1.0, [(10.0, 0.0)], [velocity], horizon=100.0)
    assert m[0, 0] == pytest.approx(expected, abs=1e-9)


def test_intercept_time_beyond_the_horizon_or_blocked_keeps_the_path_time():
    # running away, no meeting within 15 ticks: the time to where it is now
    m = cost_matrix(World(), [(0.0, 0.0)], 1.0, [(10.0, 0.0)], [(0.5, 0.0)], horizon=15.0)
    assert m[0, 0] == pytest.approx(10.0)
    # the meeting point (5, 0) lies behind a wall: the geodesic to the target now stays
    wall = World([box(2.0, -3.0, 3.0, 3.0)])
    base = cost_matrix(wall, [(0.0, 0.0)], 1.0, [(10.0, 0.0)])
    m = cost_matrix(wall, [(0.0, 0.0)], 1.0, [(10.0, 0.0)], [(-1.0, 0.0)], horizon=100.0)
    assert m[0, 0] == pytest.approx(base[0, 0]) and base[0, 0] > 10.0
