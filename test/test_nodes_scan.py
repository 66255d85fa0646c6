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
The planner sees its obstacles on ``scan`` (docs/design.md section 21), in one process.

No map: a test node plays the robot's laser scanner. At each ``chaser/cmd_pose`` it casts 360
beams with shapely against a wall the planner is never told about, from where the command puts
the chaser, and publishes the LaserScan (best effort) stamped with that time. The planner waits
for its first scan (not for a map), goes round the wall it sees, never commands a pose inside
it and captures the target behind it; the local grid marks only cells that touch the wall.
Bad scans are dropped and counted, each kind once.
"""

import math

from chase_planner.core.scan import ray_cast
from chase_planner.ros import qos
from chase_planner.ros.planner_node import PlannerNode
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid
import numpy as np
from rclpy.node import Node
from rclpy.time import Time
from ros_helpers import Collector, overrides, pose_msg, spin_until
from sensor_msgs.msg import LaserScan
from shapely.geometry import box, Point as SPoint
from std_msgs.msg import String

WALL = box(2.03, -1.97, 2.61, 2.02)   # off the grid lines, as a real wall is
START = (0.0, 0.0)
TARGET = (4.5, 0.0)
RATE = 50.0
BEAMS = 360
RANGE = 8.0
#: the robot's radius: the scanner is inside the robot, never on a wall
RADIUS = 0.2


def laser_scan(stamp, pose, polygons, frame='laser'):
    """Return the LaserScan of ``polygons`` from ``pose`` (x, y, yaw), +inf without a hit."""
    inc = 2 * math.pi / BEAMS
    angles = -math.pi + inc * np.arange(BEAMS)
    msg = LaserScan()
    msg.header.stamp = stamp
    msg.header.frame_id = frame
    msg.angle_min, msg.angle_increment = -math.pi, inc
    msg.angle_max = -math.pi + inc * (BEAMS - 1)
    msg.range_min, msg.range_max = 0.05, RANGE
    msg.ranges = [float(r) for r in ray_cast(polygons, pose, angles, RANGE)]
    return msg


class Lidar:
    """Publish a scan from every commanded pose, stamped when the chaser gets there."""

    def __init__(self, node, polygons):
        self.node, self.polygons = node, polygons
        self.pub = node.create_publisher(LaserScan, 'scan', qos.SCAN_SUB_QOS)
        self.poses = []
        node.create_subscription(PoseStamped, 'chaser/cmd_pose', self.on_cmd, qos.CMD_QOS)

    def on_cmd(self, msg):
        p = (msg.pose.position.x, msg.pose.position.y)
        self.poses.append(p)
        t = Time.from_msg(msg.header.stamp).nanoseconds * 1e-9 + 1.0 / RATE
        stamp = Time(nanoseconds=int(t * 1e9)).to_msg()
        self.pub.publish(laser_scan(stamp, (p[0], p[1], 0.0), self.polygons))


def make_planner(context, **extra):
    return PlannerNode(context=context, parameter_overrides=overrides(
        tick_rate=RATE, chaser_speed=4.0, start_x=START[0], start_y=START[1],
        scan_obstacles=True, capture_radius=0.2, robot_radius=RADIUS, method='visibility',
        **extra))


def test_a_lidar_only_planner_sees_the_wall_and_captures_behind_it(context, executor):
    probe = Node('probe', context=context)
    executor.add_node(probe)
    status = Collector(probe, String, 'chase/status', qos.STATUS_QOS)
    grids = Collector(probe, OccupancyGrid, 'chase/local_grid', qos.LOCAL_GRID_QOS)
    diag = Collector(probe, DiagnosticArray, 'diagnostics', qos.DIAGNOSTICS_QOS)
    lidar = Lidar(probe, [WALL])
    target = probe.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
    planner = make_planner(context)
    executor.add_node(planner)
    assert planner.params.wait_for_obstacles         # no map_file: it waits, for a scan
    assert spin_until(executor, lambda: planner.status == 'WAITING_FOR_MAP', timeout=5.0)

    def step():
        target.publish(pose_msg(*TARGET))
        return planner.status == 'CAPTURED'
    assert spin_until(executor, step, timeout=20.0), (planner.status, planner.counts)
    assert spin_until(executor, lambda: 'CAPTURED' in [m.data for m in status])
    words = [m.data for m in status]
    assert words[0] == 'WAITING_FOR_MAP' and 'CAPTURED' in words
    # the chaser never was told the wall, yet never commanded a pose inside it
    # the chaser was never told the wall, yet kept the robot's radius from it: every command
    near = [(i, p) for i, p in enumerate(lidar.poses) if WALL.distance(SPoint(p)) < RADIUS - 1e-9]
    assert lidar.poses and not near, near[:5]
    # it went round: some pose is beyond the wall's end
    assert max(abs(p[1]) for p in lidar.poses) >= 2.0
    c = planner.counts
    assert c['scans'] > 0 and c['scan_updates'] > 0
    assert not any(v for k, v in c.items() if k.startswith('rejected_scan_'))
    # the World holds what the scans showed: only cells touching the wall, in the grid topic
    assert planner.world.obstacles
    assert all(o.distance(WALL) <= RADIUS + 1e-9 for o in planner.world.obstacles)
    assert spin_until(executor, lambda: len(grids) > 0 and len(diag) > 0)
    g = grids.last
    res = g.info.resolution
    data = np.frombuffer(bytes(np.asarray(g.data, dtype=np.int8)), dtype=np.int8).reshape(
        g.info.height, g.info.width)
    rows, cols = np.nonzero(data >= 65)
    assert len(rows) > 0
    x0, y0 = g.info.origin.position.x, g.info.origin.position.y
    for r, col in zip(rows, cols):
        cell = box(x0 + col * res, y0 + r * res, x0 + (col + 1) * res, y0 + (r + 1) * res)
        assert cell.distance(WALL) <= 1e-9
    values = {kv.key: kv.value for kv in diag.last.status[0].values}
    assert values['scan_obstacles'] == 'true' and values['world_partial'] == 'true'


def test_bad_scans_are_dropped_and_counted_each_kind_once(context, executor):
    probe = Node('probe', context=context)
    executor.add_node(probe)
    pub = probe.create_publisher(LaserScan, 'scan', qos.SCAN_SUB_QOS)
    planner = make_planner(context, scan_frame='laser', wait_for_obstacles=False)
    executor.add_node(planner)
    assert spin_until(executor, lambda: planner.counts['ticks'] > 2)
    now = planner.get_clock().now()

    def at(dt):
        return Time(nanoseconds=now.nanoseconds + int(dt * 1e9)).to_msg()

    good = laser_scan(at(0.0), (0.0, 0.0, 0.0), [WALL])
    cases = {}
    m = laser_scan(at(0.0), (0.0, 0.0, 0.0), [WALL], frame='lidar')
    cases['frame'] = m
    m = laser_scan(at(-5.0), (0.0, 0.0, 0.0), [WALL])
    cases['old'] = m
    m = laser_scan(at(5.0), (0.0, 0.0, 0.0), [WALL])
    cases['future'] = m
    m = laser_scan(at(0.0), (0.0, 0.0, 0.0), [WALL])
    m.angle_increment = 0.0
    cases['increment'] = m
    m = laser_scan(at(0.0), (0.0, 0.0, 0.0), [WALL])
    m.ranges = m.ranges[:-10]
    cases['size'] = m
    m = laser_scan(at(0.0), (0.0, 0.0, 0.0), [WALL])
    m.angle_min = math.nan
    cases['nonfinite'] = m
    m = laser_scan(at(0.0), (0.0, 0.0, 0.0), [WALL])
    m.range_min, m.range_max = 5.0, 1.0
    cases['range'] = m
    m = laser_scan(at(0.6), (0.0, 0.0, 0.0), [WALL])    # no pose within 0.1 s of it
    cases['no_pose'] = m
    for kind, msg in cases.items():
        before = planner.counts
        pub.publish(msg)
        assert spin_until(executor, lambda: planner.counts[f'rejected_scan_{kind}']
                          == before[f'rejected_scan_{kind}'] + 1, timeout=5.0), kind
        after = planner.counts
        others = {k: after[k] - before[k] for k in after
                  if k.startswith('rejected_scan_') and k != f'rejected_scan_{kind}'}
        assert not any(others.values()), (kind, others)
        assert after['scans'] == before['scans']
    assert planner.scan_input.grid.version == 0          # nothing reached the grid
    pub.publish(good)                                    # and a good one still does
    assert spin_until(executor, lambda: planner.counts['scans'] == 1, timeout=5.0)
    assert planner.scan_input.grid.version == 1


def test_unreachable_as_seen_is_not_final_a_door_opens(context, executor):
    """In a closed room the verdict is UNREACHABLE as seen; once a wall goes, the chase goes on."""
    room = box(-1.53, -1.52, 1.51, 1.47).difference(box(-1.13, -1.12, 1.11, 1.07))
    door = box(1.0, -0.5, 1.6, 0.5)
    probe = Node('probe', context=context)
    executor.add_node(probe)
    diag = Collector(probe, DiagnosticArray, 'diagnostics', qos.DIAGNOSTICS_QOS)
    lidar = Lidar(probe, [room])
    target = probe.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
    planner = make_planner(context)
    executor.add_node(planner)

    def status(word):
        def check():
            target.publish(pose_msg(*TARGET))
            return planner.status == word
        return check
    assert spin_until(executor, status('UNREACHABLE'), timeout=10.0), planner.status
    assert spin_until(executor, lambda: any(
        {kv.key: kv.value for kv in m.status[0].values}.get('unreachable_as_seen') == 'true'
        for m in diag), timeout=5.0)
    lidar.polygons = [room.difference(door)]           # the door opens
    assert spin_until(executor, status('CAPTURED'), timeout=15.0), planner.status
    assert not any(room.difference(door).distance(SPoint(p)) < RADIUS - 1e-9
                   for p in lidar.poses)
