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

"""The scan module on its own: a scan to a rolling local grid (docs/design.md section 21)."""

import math
import os

from chase_planner.core.scan import (compose, FREE, HIT_EVIDENCE, LocalGrid, OCCUPIED, ray_cast,
                                     Scan, ScanError)
from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
import shapely
from shapely.geometry import box, Point as SPoint, Polygon
from shapely.ops import unary_union

RES = 0.1


def scan_of(polygons, sensor, beams=360, range_max=8.0):
    """Return the exact scan of ``polygons`` from the sensor pose (inf: no return)."""
    inc = 2 * math.pi / beams
    angles = -math.pi + inc * np.arange(beams)
    r = ray_cast(polygons, sensor, angles, range_max)
    return Scan.of(r, -math.pi, -math.pi + inc * (beams - 1), inc, 0.05, range_max)


def room(inner=4.0, wall=0.3):
    """Return the four walls of a square room, inner side ``inner``, centred at (0, 0)."""
    a, b = inner / 2, inner / 2 + wall
    return [box(-b, -b, b, -a), box(-b, a, b, b), box(-b, -a, -a, a), box(a, -a, b, a)]


def cell_box(g, row, col):
    x0, y0, _ = g.origin
    return box(x0 + col * RES, y0 + row * RES, x0 + (col + 1) * RES, y0 + (row + 1) * RES)


def occupied_cells(g):
    return [cell_box(g, r, c) for r, c in zip(*np.nonzero(g.data == OCCUPIED))]


def grid(**kw):
    args = {'size': 12.0, 'resolution': RES, 'mark_range': 8.0, 'clear_range': 6.0,
            'target_radius': 0.5}
    args.update(kw)
    return LocalGrid(**args)


def test_a_room_marks_its_walls_within_one_cell_and_clears_inside():
    walls = room()
    g = grid()
    res = g.integrate(scan_of(walls, (0.3, -0.2, 0.4)), (0.3, -0.2, 0.4), (0.3, -0.2))
    assert res.hits == 360 and res.changed
    union = unary_union(walls)
    cells = occupied_cells(g)
    assert cells
    # every marked cell holds a wall point (its hit), so it touches the walls
    assert max(c.distance(union) for c in cells) <= 1e-9
    # the free inside of the room, a cell away from the walls, is seen free, never occupied
    rows, cols = np.nonzero(g.data == FREE)
    assert len(rows) > 1000
    inner = box(-1.9, -1.9, 1.9, 1.9)
    for r, c in zip(*np.nonzero(g.data == OCCUPIED)):
        assert not inner.contains(cell_box(g, r, c))
    # the polygons are exactly the marked cells (the grid conversion of section 12.2)
    polys = g.polygons()
    assert polys.occupied == len(cells)
    assert abs(unary_union(polys.polygons).area - len(cells) * RES * RES) <= 1e-9


def test_a_hit_that_moves_away_is_cleared_no_ghost():
    walls = room()
    door = box(0.9, -0.3, 1.3, 0.3)
    g = grid()
    pose = (0.0, 0.0, 0.0)
    g.integrate(scan_of(walls + [door], pose), pose, pose[:2])
    ghost = [(r, c) for r, c in zip(*np.nonzero(g.data == OCCUPIED))
             if cell_box(g, r, c).intersects(door)]
    assert ghost
    for _ in range(HIT_EVIDENCE - 1):                    # the door moved away
        g.integrate(scan_of(walls, pose), pose, pose[:2])
        assert all(g.data[r, c] == OCCUPIED for r, c in ghost)   # not yet: 1 scan is no proof
    g.integrate(scan_of(walls, pose), pose, pose[:2])
    assert all(g.data[r, c] == FREE for r, c in ghost)
    assert all(c.distance(unary_union(walls)) <= 1e-9 for c in occupied_cells(g))


def test_a_max_range_beam_clears_up_to_the_clearing_range():
    g = grid(clear_range=3.0)
    pose = (0.0, 0.0, 0.0)
    wall_near, wall_far = box(2.0, -0.5, 2.2, 0.5), box(4.0, -0.5, 4.2, 0.5)
    g.integrate(scan_of([wall_near], pose), pose, pose[:2])
    g.integrate(scan_of([wall_far], (0.0, 3.0, 0.0)), (0.0, 3.0, 0.0), pose[:2])
    near = [(r, c) for r, c in zip(*np.nonzero(g.data == OCCUPIED))
            if cell_box(g, r, c).intersects(wall_near)]
    far = [(r, c) for r, c in zip(*np.nonzero(g.data == OCCUPIED))
           if cell_box(g, r, c).intersects(wall_far)]
    assert near and far
    beams = 360
    inc = 2 * math.pi / beams
    for value in (math.inf, 8.0):       # +inf and range_max: REP-117's "no return"
        g2 = grid(clear_range=3.0)
        g2.integrate(scan_of([wall_near], pose), pose, pose[:2])
        g2.integrate(scan_of([wall_far], (0.0, 3.0, 0.0)), (0.0, 3.0, 0.0), pose[:2])
        scan = Scan.of([value] * beams, -math.pi, -math.pi + inc * (beams - 1), inc, 0.05, 8.0)
        for _ in range(HIT_EVIDENCE):
            res = g2.integrate(scan, pose, pose[:2])
        assert res.no_return == beams and res.hits == 0 and res.changed
        assert all(g2.data[r, c] == FREE for r, c in near)        # within 3 m: cleared
        # 4 m away (beyond the clearing range) the far wall stays
        assert any(g2.data[r, c] == OCCUPIED for r, c in far)


def test_rep117_values_neither_mark_nor_clear():
    g = grid()
    pose = (0.0, 0.0, 0.0)
    g.integrate(scan_of(room(), pose), pose, pose[:2])
    before = g.data.copy()
    version = g.version
    beams = 6
    values = [math.nan, -math.inf, 0.01, 9.0, math.nan, -math.inf]  # below min, above max
    scan = Scan.of(values, 0.0, 5 * 0.1, 0.1, 0.05, 8.0)
    res = g.integrate(scan, pose, pose[:2])
    assert res.invalid == beams and res.hits == 0 and not res.changed
    assert np.array_equal(before, g.data) and g.version == version


def test_the_target_is_not_marked_and_its_cells_clear_when_it_goes():
    walls = room()
    target = (1.0, 0.5)
    body = SPoint(target).buffer(0.2)
    pose = (-1.0, -0.5, 0.0)
    g = grid(target_radius=0.3)
    res = g.integrate(scan_of(walls + [body], pose), pose, pose[:2], target=target)
    assert res.excluded > 0
    assert all(c.distance(unary_union(walls)) <= 1e-9 for c in occupied_cells(g))
    # without the exclusion the same scan marks the target
    g2 = grid(target_radius=0.0)
    g2.integrate(scan_of(walls + [body], pose), pose, pose[:2], target=target)
    assert any(c.intersects(body) for c in occupied_cells(g2))


@pytest.mark.parametrize('kw, kind', [
    ({'ranges': []}, 'size'),
    ({'intensities': [1.0]}, 'size'),
    ({'angle_max': 3.0}, 'size'),
    ({'angle_increment': 0.0}, 'increment'),
    ({'angle_increment': math.nan}, 'increment'),
    ({'angle_min': math.inf}, 'nonfinite'),
    ({'range_max': math.nan}, 'nonfinite'),
    ({'range_min': 5.0, 'range_max': 1.0}, 'range'),
    ({'range_min': -1.0}, 'range'),
])
def test_bad_scans_are_one_line_errors_with_a_kind(kw, kind):
    args = {'ranges': [1.0, 2.0, 3.0], 'angle_min': 0.0, 'angle_max': 0.2,
            'angle_increment': 0.1, 'range_min': 0.1, 'range_max': 5.0}
    args.update(kw)
    with pytest.raises(ScanError) as err:
        Scan.of(**args)
    assert err.value.kind == kind and '\n' not in str(err.value)


def test_the_window_rolls_and_forgets():
    g = grid(size=4.0)
    pose = (0.0, 0.0, 0.0)
    g.integrate(scan_of([box(1.0, -0.2, 1.2, 0.2)], pose), pose, pose[:2])
    assert (g.data == OCCUPIED).any()
    x0 = g.origin
    g.recentre(0.35, 0.0)
    assert g.origin[0] - x0[0] == pytest.approx(3 * RES)   # whole cells: aligned
    assert (g.data == OCCUPIED).any()                       # still in the window
    v = g.version
    assert g.recentre(10.0, 0.0)                           # the obstacle left the window
    assert not (g.data == OCCUPIED).any() and g.version == v + 1


def test_compose_mounts_the_sensor():
    x, y, yaw = compose((1.0, 2.0, math.pi / 2), (0.5, 0.1, 0.2))
    assert (x, y, yaw) == pytest.approx((0.9, 2.5, math.pi / 2 + 0.2))


@st.composite
def worlds(draw):
    n = draw(st.integers(1, 4))
    polys = []
    for _ in range(n):
        cx = draw(st.floats(-4.0, 4.0))
        cy = draw(st.floats(-4.0, 4.0))
        k = draw(st.integers(3, 7))
        angles = sorted(draw(st.lists(st.floats(0.0, 2 * math.pi), min_size=k, max_size=k,
                                      unique=True)))
        rad = draw(st.floats(0.2, 1.2))
        ring = [(cx + rad * math.cos(a), cy + rad * math.sin(a)) for a in angles]
        p = Polygon(ring)
        if p.is_valid and p.area > 1e-3:
            polys.append(p)
    sensor = (draw(st.floats(-5.0, 5.0)), draw(st.floats(-5.0, 5.0)),
              draw(st.floats(-math.pi, math.pi)))
    return polys, sensor


@settings(max_examples=15, deadline=None)
@given(worlds(), st.integers(0, 2 ** 31 - 1))
def test_random_scans_mark_only_cells_the_polygons_touch(world, seed):
    polys, sensor = world
    union = unary_union(polys) if polys else Polygon()
    if polys and union.contains(SPoint(sensor[:2])):
        return
    g = grid()
    rng = np.random.default_rng(seed)
    g.integrate(scan_of(polys, sensor, beams=int(rng.integers(30, 720))), sensor, sensor[:2])
    # marked: only cells that touch an obstacle (hit points lie on the boundary)
    for c in occupied_cells(g):
        assert c.distance(union) <= 1e-9
    # cleared: only cells whose centre lies within a cell of free space (beams cross them)
    rows, cols = np.nonzero(g.data == FREE)
    if polys and len(rows):
        x0, y0, _ = g.origin
        xs, ys = x0 + (cols + 0.5) * RES, y0 + (rows + 0.5) * RES
        deep = shapely.contains_xy(union, xs, ys) & (
            shapely.distance(union.boundary, shapely.points(xs, ys)) > RES)
        assert not deep.any()
    # then everything moves away: every marked cell the sensor's beams reach clears
    for _ in range(HIT_EVIDENCE):
        g.integrate(scan_of([], sensor, beams=720), sensor, sensor[:2])
    assert not (g.data == OCCUPIED).any() or all(
        math.dist(sensor[:2], c.centroid.coords[0]) > g.clear_range - 2 * RES
        for c in occupied_cells(g))


def test_a_scanned_unreachable_is_not_final_and_the_chaser_keeps_clear():
    """A chaser in a closed room: UNREACHABLE as seen, the run goes on, no wall entered."""
    from chase_planner.core.params import PlannerConfig
    from chase_planner.core.scan_sim import Lidar, run_scan_sim
    from chase_planner.core.target import Static
    ring = box(-2.03, -2.02, 2.01, 1.97).difference(box(-1.63, -1.62, 1.61, 1.57))
    cfg = PlannerConfig(method='shortest_leap', chaser_step=0.1, capture_radius=0.2)
    result, stats = run_scan_sim([ring], [], cfg, (0.0, 0.0), Static((4.5, 0.0)), 15,
                                 Lidar(beams=180, window=12.0), robot_radius=0.2)
    states = [t['state'] for t in result.trace['ticks']]
    first = states.index('UNREACHABLE')
    assert first <= 2 and result.ticks == 15          # not the end of the run
    assert result.outcome == 'unreachable' and result.trace['world'] == 'scanned'
    grown = ring.buffer(0.2 - 1e-9)
    assert not any(grown.contains(SPoint(t['chaser'])) for t in result.trace['ticks'])
    assert stats.changed >= 1 and stats.scans == 15


#: examples of the scanned-chase property (CHASE_SCAN_EXAMPLES; each is a short chase)
SCAN_EXAMPLES = int(os.environ.get('CHASE_SCAN_EXAMPLES', '1'))


@settings(max_examples=SCAN_EXAMPLES, deadline=None)
@given(st.integers(0, 10 ** 6), st.sampled_from(['shortest_leap', 'iterative_recovery',
                                                 'visibility', 'bug2', 'dstar_lite']))
def test_a_scanned_chase_never_enters_the_raw_obstacles(seed, method):
    """Random worlds the planner never sees whole: no tick within robot_radius of a polygon."""
    from chase_planner.bench.worlds import random_scenario
    from chase_planner.core.params import PlannerConfig
    from chase_planner.core.scan_sim import Lidar, run_scan_sim
    from chase_planner.core.target import Static
    sc = random_scenario(6, 'concave' if seed % 2 else 'convex', seed, chase_range=(4.0, 8.0))
    cfg = PlannerConfig(method=method, chaser_step=0.1, capture_radius=0.3)
    result, _ = run_scan_sim(list(sc.polygons), [], cfg, sc.chaser, Static(sc.target), 80,
                             Lidar(beams=180, window=16.0), robot_radius=0.2, seed=seed)
    grown = unary_union(sc.polygons).buffer(0.2 - 1e-9)
    start = SPoint(sc.chaser)
    for t in result.trace['ticks'][1:]:
        p = SPoint(t['chaser'])
        # a start already within the radius walks out (docs/design.md rule 1c), never deeper
        assert not grown.contains(p) or grown.contains(start), (t['tick'], t['chaser'])


@pytest.mark.parametrize('kinematics', ['diff_drive', 'ackermann'])
def test_a_scanned_chase_drives_a_body(kinematics):
    """A scanned chase with a body: turned with its scanner, it captures clear of the wall."""
    from chase_planner.core.params import BodyParams, PlannerConfig
    from chase_planner.core.scan_sim import Lidar, run_scan_sim
    from chase_planner.core.target import Static
    wall = box(1.53, -0.97, 1.91, 1.02)          # between the start and the target
    cfg = PlannerConfig(method='visibility', chaser_step=0.1, capture_radius=0.3)
    body = BodyParams(kinematics=kinematics)
    result, stats = run_scan_sim([wall], [], cfg, (0.0, 0.0), Static((3.5, 0.0)), 400,
                                 Lidar(beams=180, window=12.0), robot_radius=0.2, body=body)
    ticks = result.trace['ticks']
    assert result.outcome == 'captured', (result.ticks, ticks[-1])
    assert result.trace['kinematics'] == kinematics and result.trace['world'] == 'scanned'
    # the body, not the planned point, is captured; it turned (the scanner with it)
    assert math.dist(ticks[-1]['chaser'], (3.5, 0.0)) <= 0.3
    assert len({round(t['heading'], 6) for t in ticks}) > 2
    grown = wall.buffer(0.2 - 1e-9)
    for t in ticks:       # every sampled point of every arc the body drove
        assert not any(grown.contains(SPoint(p)) for p in t['moved']), t['tick']
    assert stats.changed >= 1 and stats.scans == result.ticks
