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
The lidar proven in an outside simulator: IR-SIM's own 2D lidar (docs/design.md section 27).

The plant first: IR-SIM's lidar is built as asked and its readings are REP-117 ranges (a miss
+inf, a return inside the blind zone -inf, a hit its range). Then an in-process graph (a fresh
Context): the planner with ``scan_obstacles`` and no map, the target_emulator, and the IR-SIM
bridge node publishing IR-SIM's lidar on ``scan`` beside ``odom``; a diff_drive chaser on the
pendulum map, whose wall the planner is never told: CAPTURED by IR-SIM's robot, IR-SIM reports
no collision, and ``chase/local_grid`` shows the wall where IR-SIM's scans hit it.
"""

import math
from pathlib import Path

from chase_planner.bench.irsim_bridge import IrsimError, IrsimLidar, IrsimPlant
from chase_planner.bench.irsim_node import IrsimBridgeNode
from chase_planner.core.kinematics import Command, Limits
from chase_planner.core.scan import HIT_DEPTH
from chase_planner.io.maps import load_map
from chase_planner.ros import qos
from chase_planner.ros.planner_node import PlannerNode
from chase_planner.ros.target_emulator_node import TargetEmulatorNode
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid
import numpy as np
import pytest
from rclpy.node import Node
from ros_helpers import Collector, overrides, spin_until
from shapely.geometry import box, Point
from std_msgs.msg import String

MAPS = Path(__file__).resolve().parent.parent / 'config' / 'maps'
RADIUS, INFLATE = 0.2, 0.21
#: the quick body of test_irsim.py (a step of 0.1 m a tick), with a carrot 0.6 m ahead, not 2 m:
#: the wall's end is seen only as the body comes round it, and pure pursuit on a 2 m carrot
#: cuts that corner up to the inflated boundary, where the dynamic window finds no safe
#: forward command towards the carrot and turns on the spot for ever (docs/design.md
#: section 27)
FAST = {'chaser_speed': 4.0, 'tick_rate': 40.0, 'max_angular_speed': 8.0,
        'max_linear_accel': 16.0, 'max_angular_accel': 32.0, 'lookahead_time': 0.15}
DT = 1.0 / FAST['tick_rate']
#: IR-SIM's lidar in the graph test: 90 beams at 10 Hz (every 4th step of 40 Hz), so the scans
#: leave the single executor time for the ticks on a loaded machine
BEAMS, SCAN_EVERY = 90, 4
#: the chaser's and the target's start on the pendulum map (its wall: x in [-6, 6], y in [3, 3.5])
START, GOAL = (4.5, 0.0), (4.5, 5.0)


def _limits():
    return Limits('diff_drive', FAST['chaser_speed'], FAST['max_angular_speed'],
                  FAST['max_linear_accel'], FAST['max_angular_accel'])


def _hits(pose, scan, depth=0.0):
    """Return the map points of a scan's finite returns, ``depth`` further along each beam."""
    x, y, yaw = pose
    angles = scan.angle_min + scan.angle_increment * np.arange(scan.ranges.size)
    ok = np.isfinite(scan.ranges)
    r, a = scan.ranges[ok] + depth, angles[ok] + yaw
    return np.column_stack((x + r * np.cos(a), y + r * np.sin(a)))


def test_irsim_lidar_readings_are_rep117_ranges():
    wall = box(1.0, -0.5, 1.5, 0.5)         # ahead of the robot, 1 m from its centre
    lidar = IrsimLidar(beams=8, range_min=0.05, range_max=5.0)
    with IrsimPlant([wall], _limits(), RADIUS, (0.0, 0.0, 0.0), DT, lidar=lidar) as plant:
        s = plant.scan()
        assert s.ranges.size == 8 and s.angle_increment == pytest.approx(2 * math.pi / 8)
        assert s.angle_max == pytest.approx(math.pi - math.pi / 8)
        ahead = np.flatnonzero(np.abs(s.angle_min + s.angle_increment * np.arange(8)) < 0.5)
        # the beams at -22.5 and +22.5 degrees meet the wall's face x = 1 at 1 / cos(22.5 deg)
        assert ahead.tolist() == [3, 4]
        assert s.ranges[ahead] == pytest.approx([1.0 / math.cos(math.pi / 8)] * 2, abs=1e-9)
        assert np.isposinf(np.delete(s.ranges, ahead)).all()       # the misses: +inf
        # the robot turns a quarter turn on the spot: the wall is now to its right
        for _ in range(10):
            plant.step(Command(0.0, math.pi / 2 / (10 * DT)))
        right = _hits(plant.pose, plant.scan())
        assert len(right) == 2 and np.allclose(right[:, 0], 1.0, atol=1e-9)
    blind = IrsimLidar(beams=8, range_min=2.0, range_max=5.0)   # the wall inside the blind zone
    with IrsimPlant([wall], _limits(), RADIUS, (0.0, 0.0, 0.0), DT, lidar=blind) as plant:
        s = plant.scan()
        assert np.isneginf(s.ranges).sum() == 2 and np.isposinf(s.ranges).sum() == 6
    with IrsimPlant([wall], _limits(), RADIUS, (0.0, 0.0, 0.0), DT) as plant:
        with pytest.raises(IrsimError, match='no lidar'):
            plant.scan()


def test_no_map_a_chase_through_irsim_seen_by_irsims_lidar(context, executor):
    path = MAPS / 'pendulum.geojson'
    md = load_map(path)
    wall = md.polygons()
    # below the wall near its right end, the target behind it (the map's own start and target
    # lie at the wall's middle: the chase is three times as long)
    start, goal = START, GOAL
    planner = PlannerNode(context=context, parameter_overrides=overrides(
        kinematics='diff_drive', odom_feedback=True, odom_timeout=0.2, robot_radius=INFLATE,
        scan_obstacles=True, method='iterative_recovery', start_x=start[0],
        start_y=start[1], **FAST))
    emu = TargetEmulatorNode(context=context, parameter_overrides=overrides(
        map_file=str(path), rate=FAST['tick_rate'], max_speed=0.4, motion='random_walk',
        start_x=goal[0], start_y=goal[1],
        bounds=[goal[0] - 1, goal[1] - 1, goal[0] + 1, goal[1] + 1]))
    yaw = math.atan2(goal[1] - start[1], goal[0] - start[0])
    plant = IrsimPlant(wall, _limits(), RADIUS, (start[0], start[1], yaw), DT,
                       lidar=IrsimLidar(beams=BEAMS, range_max=10.0))
    bridge = IrsimBridgeNode(plant, context=context, scan_every=SCAN_EVERY)
    probe = Node('probe', context=context)
    status = Collector(probe, String, 'chase/status', qos.STATUS_QOS)
    targets = Collector(probe, PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
    grids = Collector(probe, OccupancyGrid, 'chase/local_grid', qos.LOCAL_GRID_QOS)
    for node in (planner, emu, bridge, probe):
        executor.add_node(node)
    try:
        assert planner.pursuer.world.empty        # no map: the planner knows nothing yet
        assert spin_until(executor, lambda: 'CAPTURED' in [m.data for m in status],
                          timeout=60.0)
        assert planner.counts['scans'] > 0 and bridge.scans >= planner.counts['scans']
        # judged by IR-SIM: its robot came within eps of the target, and never collided
        there = targets.last.pose.position
        near = min(math.dist(p[:2], (there.x, there.y)) for p in bridge.poses)
        assert near <= planner.params.capture_radius + 0.4 * DT + 1e-9
        assert plant.collisions == 0
        # the robot went round the wall it was never told of: it is beyond the wall now
        assert bridge.poses[-1][1] > wall[0].bounds[3]
        # the grid follows the scans: the cells it marks lie on the wall (within one cell: a
        # scan is placed with odometry at depth 1, and where one message was dropped the pose
        # is interpolated, a few cm off on a straight line but more while the body turns on
        # the spot; a cell so misplaced where no later beam crosses it stays, docs/design.md
        # section 27.2); after capture the robot stands, and the cells of the latest scan's
        # hits away from the target are marked (>= 65)
        assert spin_until(executor, lambda: bridge.cmds[-1].is_zero
                          and planner.last_drive.zero_reason == 'captured')
        n = len(grids)              # the robot stands: more scans of the same view
        assert spin_until(executor, lambda: len(grids) >= n + 4)
        g = grids.last
        res, w = g.info.resolution, g.info.width
        x0, y0 = g.info.origin.position.x, g.info.origin.position.y
        data = np.asarray(g.data, dtype=np.int16).reshape(g.info.height, w)
        marked = np.argwhere(data >= 65)
        assert len(marked) >= 20
        raw = wall[0]
        near = [box(x0 + col * res, y0 + row * res, x0 + (col + 1) * res,
                    y0 + (row + 1) * res).distance(raw) <= res + 1e-6 for row, col in marked]
        assert np.mean(near) >= 0.95, (len(marked), int(np.sum(near)))
        hits = _hits(plant.pose, plant.scan())
        assert len(hits) >= 20 and all(raw.distance(Point(p)) <= 1e-6 for p in hits)
        # hits within scan_target_radius of the target are not marked (the target is no
        # obstacle); the target stands still once CAPTURED
        there = targets.last.pose.position
        far = np.hypot(hits[:, 0] - there.x, hits[:, 1] - there.y)
        # the cell a hit marks is the one beyond the surface (HIT_DEPTH along the beam); a
        # grazing hit's range comes as a float32 in the LaserScan, which may put it on the
        # near side: either cell at the surface counts
        keep = far > planner.params.scan_target_radius + res
        seen = np.zeros(int(keep.sum()), dtype=bool)
        for depth in (HIT_DEPTH, -HIT_DEPTH):
            p = _hits(plant.pose, plant.scan(), depth)[keep]
            cols = np.floor((p[:, 0] - x0) / res).astype(int)
            rows = np.floor((p[:, 1] - y0) / res).astype(int)
            ok = (cols >= 0) & (cols < w) & (rows >= 0) & (rows < g.info.height)
            seen[ok] |= data[rows[ok], cols[ok]] >= 65
        assert len(seen) >= 20 and np.mean(seen) >= 0.95, np.mean(seen)
        assert plant.collisions == 0
    finally:
        plant.close()
