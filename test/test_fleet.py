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
Fleet property tests (docs/design.md section 14) on the reliability suite's random worlds.

Every chaser step is checked against the raw polygons with the suite's oracle (no point deeper
than 1e-7 inside, clearance >= robot_radius) and h; every pair of chasers against
2 * robot_radius along the moves (chasers move one after the other); every target in the
chasers' free region (the oracle's exact free regions) must be captured within a bound.
"""

import json
import math

from chase_planner.bench.reliability import FreeRegions, KINDS, random_world
from chase_planner.bench.reliability.sweeps import _Checker
from chase_planner.core.assign import path_time
from chase_planner.core.fleet import Fleet, run_fleet_sim, separate, spread_starts
from chase_planner.core.geometry import dist, polyline_length
from chase_planner.core.params import PlannerConfig, Spare
from chase_planner.core.status import Status
from chase_planner.core.target import make_motion
from chase_planner.core.world import World
from hypothesis import given, HealthCheck, settings, strategies as st
import pytest
from shapely.geometry import box, LineString, Point as ShPoint

H = 0.5
ARENA = (-12.0, -12.0, 12.0, 12.0)


def _pairs_apart(moves, before, gap):
    """Check chaser i's move against every other chaser where it stood while i moved."""
    now = list(before)
    for i, moved in enumerate(moves):
        line = LineString(moved) if len(moved) > 1 else ShPoint(moved[0])
        for k, q in enumerate(now):
            if k != i:
                limit = min(gap, dist(moved[0], q))
                assert line.distance(ShPoint(q)) >= limit - 1e-7, (i, k)
        now[i] = moved[-1]


def _fleet_case(seed, kind, k, m, method, motion):
    polys, radius = random_world(seed, kind, H)
    radius = max(radius, 0.05)
    world = World(polys, robot_radius=radius)
    raw = World(polys)
    starts = spread_starts(world, [], k, ARENA, seed, 2 * radius + 1e-6)
    where = spread_starts(world, [], m, ARENA, seed + 1)     # free for the oracle too
    motions = [make_motion(motion, p, 0.2, raw, ARENA, seed + j) for j, p in enumerate(where)]
    return polys, radius, world, starts, motions


@pytest.mark.parametrize('method', ['shortest_leap', 'iterative_recovery', 'visibility', 'bug2'])
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10 ** 6), kind=st.sampled_from(KINDS), k=st.integers(1, 6),
       m=st.integers(1, 6), spare=st.sampled_from(list(Spare)))
def test_fleet_steps_keep_every_invariant(method, seed, kind, k, m, spare):
    polys, radius, world, starts, motions = _fleet_case(seed, kind, k, m, method, 'random_walk')
    checker = _Checker(polys, world)
    config = PlannerConfig(method=method, chaser_step=H, capture_radius=0.3)
    ticks = []
    run_fleet_sim(world, config, starts, motions, 60, radius, spare=spare, assign_every=3,
                  on_tick=ticks.append)
    before = list(starts)
    for ft in ticks:
        moves = [r.moved for r in ft.results]
        for i, moved in enumerate(moves):
            assert moved[0] == before[i], 'a move starts where the chaser stood'
            assert polyline_length(moved) <= H * (1 + 1e-9)
            assert not checker.inside(moved)
            clear = checker.clearance(moved)
            assert clear is None or clear >= radius * (1 - 1e-6) - 1e-9
        _pairs_apart(moves, before, 2 * radius)
        owned = [j for j in ft.owners if j is not None]
        assert len(owned) == len(set(owned)), 'two owners of one target'
        before = [mv[-1] for mv in moves]


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10 ** 6), kind=st.sampled_from(KINDS), k=st.integers(1, 6),
       m=st.integers(1, 6))
def test_every_reachable_target_is_captured_within_a_bound(seed, kind, k, m):
    polys, radius, world, starts, motions = _fleet_case(seed, kind, k, m, 'visibility',
                                                        'static')
    truth = FreeRegions(world.obstacles)
    targets = [mo.position for mo in motions]
    regions = {truth.of(s) for s in starts}
    reachable = [j for j, t in enumerate(targets)
                 if truth.of(t) in regions and truth.of(t) is not None]
    config = PlannerConfig(method='visibility', chaser_step=H, capture_radius=0.3)
    # a chaser may have to chase every target one after the other: the longest way between
    # any two of the points, per target, plus slack for the separation's waits
    points = starts + targets
    longest = max((path_time(world, a, H, b) for a in points for b in points
                   if math.isfinite(path_time(world, a, H, b))), default=0.0)
    bound = int(len(targets) * (longest + 20)) + 20
    result = run_fleet_sim(world, config, starts, motions, bound, radius,
                           spare=Spare.JOIN, assign_every=1)
    captured = result.trace['captured']
    assert all(captured[j] for j in reachable), (reachable, captured, bound)
    assert all(j in reachable for j, c in enumerate(captured) if c)


def test_separation_shortens_never_lengthens():
    moved = ((0.0, 0.0), (1.0, 0.0))
    assert separate(moved, [(2.0, 0.0)], 0.5) == moved
    cut = separate(moved, [(1.2, 0.0)], 0.5)
    assert cut[-1][0] == pytest.approx(0.7) and dist(cut[-1], (1.2, 0.0)) >= 0.5 - 1e-9
    assert separate(moved, [(0.3, 0.0)], 0.5) == ((0.0, 0.0),)      # already close: waits
    away = ((0.0, 0.0), (-1.0, 0.0))
    assert separate(away, [(0.3, 0.0)], 0.5) == away                 # moving away is fine


def test_head_on_chasers_pass_each_other():
    world = World()
    config = PlannerConfig(method='shortest_leap', chaser_step=0.5, capture_radius=0.2)
    fleet = Fleet(world, config, [(0.0, 0.0), (4.0, 0.0)], robot_radius=0.4,
                  spare=Spare.HOLD)
    targets = [(8.0, 0.0), (-4.0, 0.0)]             # each behind the other
    flags = set()
    for _ in range(40):          # the assignment is given (another process's): they must cross
        ft = fleet.tick(targets, assignment=[0, 1])
        p = fleet.positions
        assert dist(p[0], p[1]) >= 0.8 - 1e-7
        flags.update(f for r in ft.results for f in r.flags)
        if all(ft.captured):
            break
    assert all(ft.captured)
    assert 'separation' in flags


def test_a_captured_target_frees_its_chaser_for_another():
    world = World([box(2.0, -3.0, 3.0, 3.0)])
    config = PlannerConfig(method='iterative_recovery', chaser_step=0.5, capture_radius=0.3)
    fleet = Fleet(world, config, [(0.0, 0.0)], spare=Spare.HOLD)
    seen = []
    for _ in range(80):
        ft = fleet.tick([(0.0, 2.0), (6.0, 0.0)])
        seen.append(ft.assignment[0])
        if all(ft.captured):
            break
    assert all(ft.captured) and seen[0] == 0 and seen[-1] == 1
    assert ft.results[0].status is Status.CAPTURED


def test_chase_sim_fleet_summary_and_trace(tmp_path, capsys):
    from chase_planner.cli import main

    def chase(*argv):
        assert main(list(argv)) == 0
        return capsys.readouterr().out

    trace = tmp_path / 'fleet.json'
    summary = json.loads(chase('sim', '--map', 'config/maps/single_obstacle.geojson',
                               '--chasers', '3', '--targets', '2', '--robot-radius', '0.2',
                               '--trace', str(trace), '--plot', str(tmp_path / 'fleet.png')))
    assert summary['targets'] == 2 and summary['captured'] == 2
    assert summary['outcome'] == 'captured'
    t = json.loads(trace.read_text())
    for tick in t['ticks']:
        assert len(tick['chasers']) == 3 and len(tick['targets']) == 2
        assert len(tick['assignment']) == 3
        assert all(j is None or 0 <= j < 2 for j in tick['assignment'])
        assert tick['chaser'] == tick['chasers'][0]
    assert (tmp_path / 'fleet.png').stat().st_size > 0
    chase('plot', str(trace), '-o', str(tmp_path / 'again.png'), '--map',
          'config/maps/single_obstacle.geojson')
    assert (tmp_path / 'again.png').stat().st_size > 0
    single = json.loads(chase('sim', '--trace', str(trace)))
    assert single['targets'] == 1 and single['captured'] == int(single['outcome'] == 'captured')
    t = json.loads(trace.read_text())
    assert all(tk['chasers'] == [tk['chaser']] and tk['targets'] == [tk['target']]
               and tk['assignment'] == [0] for tk in t['ticks'])


def test_a_fleet_plot_gives_each_target_and_its_chasers_one_colour(tmp_path):
    from chase_planner.plotting import _fleet_color, HOLD_COLOR, is_fleet, plot_trace
    from matplotlib.colors import to_rgb
    from PIL import Image
    world = World()
    config = PlannerConfig(method='shortest_leap', chaser_step=0.5, capture_radius=0.3)
    motions = [make_motion('static', p, 0.0, world) for p in [(6.0, 0.0), (-6.0, 0.0)]]
    result = run_fleet_sim(world, config, [(0.0, 1.0), (0.0, -1.0)], motions, 50, 0.1)
    assert is_fleet(result.trace)
    single = {'ticks': [{'chasers': [[0, 0]], 'targets': [[1, 1]]}]}
    assert not is_fleet(single)
    out = tmp_path / 'f.png'
    plot_trace(result.trace, [], str(out))
    import numpy as np
    pixels = {tuple(p) for p in
              np.asarray(Image.open(out).convert('RGB')).reshape(-1, 3).tolist()}

    def present(color):
        r, g, b = (round(255 * v) for v in to_rgb(color))
        return any(abs(r - p[0]) + abs(g - p[1]) + abs(b - p[2]) < 12 for p in pixels)

    assert present(_fleet_color(0)) and present(_fleet_color(1))
    assert _fleet_color(None) == HOLD_COLOR and _fleet_color(0) != _fleet_color(1)


def test_the_chaser_a_moving_target_runs_towards_is_assigned_it():
    # the target starts nearer chaser A (8 m against 12 m) but runs towards B at 0.8 h: B meets
    # it after 12 / 1.8 = 6.7 ticks, A only after 8 / 0.2 = 40, so once the filter has the
    # target's velocity the assignment is B's; by distance alone it would stay A's
    config = PlannerConfig(method='visibility', chaser_step=1.0, capture_radius=0.3,
                           measurement_noise=0.01)
    a, b = (0.0, 0.0), (20.0, 0.0)
    fleet = Fleet(World(), config, [a, b], spare=Spare.HOLD, margin=0.0)
    owners = []
    for k in range(6):
        t = (8.0 + 0.8 * k, 0.0)
        owners.append(fleet.tick([t]).owners)
    assert owners[0] == (0, None)            # no velocity yet: the nearer chaser
    assert owners[-1] == (None, 0)           # then the one it runs towards
