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
A scan-driven run recorded and replayed (docs/design.md section 21).

In one process: a planner with no map and ``scan_obstacles``, a test node that plays its laser
scanner (360 beams cast with shapely at a wall the planner is never told about, from each
commanded pose), a target behind the wall and the recorder with its default topics. The bag
holds ``scan`` and ``chase/local_grid``; ``chase replay`` feeds the recorded scans through
the planner's scan path again and reproduces every tick and every recorded grid.
"""

import math

from chase_planner.commands.replay import replay_bag
from chase_planner.core.scan import ray_cast
from chase_planner.io.bag import bag_topics
from chase_planner.io.run import load_run
from chase_planner.ros import qos
from chase_planner.ros.planner_node import PlannerNode
from chase_planner.ros.recorder_node import RecorderNode
from chase_planner.ros.scan_input import KINDS as SCAN_KINDS
from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.time import Time
from ros_helpers import overrides, pose_msg, spin_for, spin_until
from sensor_msgs.msg import LaserScan
from shapely.geometry import box

WALL = box(1.53, -0.97, 1.91, 1.02)
TARGET = (3.0, 0.0)
RATE = 40.0
BEAMS = 360


def laser_scan(stamp, pose, polygons):
    inc = 2 * math.pi / BEAMS
    msg = LaserScan()
    msg.header.stamp = stamp
    msg.header.frame_id = 'laser'
    msg.angle_min, msg.angle_increment = -math.pi, inc
    msg.angle_max = -math.pi + inc * (BEAMS - 1)
    msg.range_min, msg.range_max = 0.05, 8.0
    msg.ranges = [float(r) for r in ray_cast(polygons, pose, -math.pi + inc * np.arange(BEAMS),
                                             8.0)]
    return msg


def test_a_scan_driven_run_replays_from_its_bag(context, executor, tmp_path):
    bag = tmp_path / 'scanned'
    probe = Node('probe', context=context)
    executor.add_node(probe)
    recorder = RecorderNode(context=context, parameter_overrides=overrides(output=str(bag)))
    executor.add_node(recorder)
    scans = probe.create_publisher(LaserScan, 'scan', qos.SCAN_SUB_QOS)

    sent = []             # the scans published; none once the chase is over

    def on_cmd(msg):      # the scan from where the command puts the chaser, stamped then
        if sent and sent[-1] is None:
            return
        t = Time.from_msg(msg.header.stamp).nanoseconds + int(1e9 / RATE)
        p = (msg.pose.position.x, msg.pose.position.y, 0.0)
        scans.publish(laser_scan(Time(nanoseconds=t).to_msg(), p, [WALL]))
        sent.append(t)
    probe.create_subscription(PoseStamped, 'chaser/cmd_pose', on_cmd, qos.CMD_QOS)
    target = probe.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
    spin_for(executor, 0.2)           # the recorder is up before the planner
    planner = PlannerNode(context=context, parameter_overrides=overrides(
        tick_rate=RATE, chaser_speed=3.0, scan_obstacles=True, capture_radius=0.2,
        robot_radius=0.2, method='visibility'))
    executor.add_node(planner)

    def step():
        target.publish(pose_msg(*TARGET))
        return planner.status == 'CAPTURED'
    assert spin_until(executor, step, timeout=20.0), (planner.status, planner.counts)
    n = len(sent)
    sent.append(None)                 # the scanner stops: every scan sent reaches both nodes

    def delivered():
        c = planner.counts
        taken = c['scans'] + sum(c[f'rejected_scan_{k}'] for k in SCAN_KINDS)
        return (taken >= n and recorder.counts['/scan'] >= n
                and recorder.counts['/chase/local_grid'] >= c['scans'])
    assert spin_until(executor, delivered, timeout=10.0), (n, planner.counts, recorder.counts)
    recorder.close()

    topics = bag_topics(bag)
    assert topics['/scan'].msgtype == 'sensor_msgs/msg/LaserScan'
    assert topics['/chase/local_grid'].msgtype == 'nav_msgs/msg/OccupancyGrid'
    run = load_run(bag)
    assert planner.counts['scans'] > 10 and run.grids
    result = replay_bag(str(bag))
    assert result.max_deviation <= 1e-6, result
    assert result.ticks == len(run.cmd) and result.resynced == ()
    # every recorded scan, through the planner's path (none dropped), and the grids it
    # published after them
    assert result.scans == len(run.scans) == planner.counts['scans'] == n and not result.notes
    assert result.grids_compared == len(run.grids) and result.grids_differ == 0
    # the chase went round the wall it saw: the World was not empty when it did
    assert planner.counts['scan_updates'] > 0
    assert max(abs(c.value[1]) for c in run.cmd) >= 0.9


@pytest.mark.parametrize('extra, words', [
    ({'odom_feedback': True}, 'holonomic chaser on its own commands only'),
    ({'kinematics': 'diff_drive'}, 'holonomic chaser on its own commands only'),
    ({}, 'the bag has no scan messages; record the scan topic'),
])
def test_a_scanned_run_replay_cannot_do_is_a_one_line_error(extra, words):
    from types import SimpleNamespace

    from chase_planner.commands.replay import _recorded_params
    from chase_planner.core.params import PLANNER_SPECS
    from chase_planner.errors import UsageError
    values = {s.name: s.default for s in PLANNER_SPECS}
    values.update(scan_obstacles=True, **extra)
    run = SimpleNamespace(params=values, notes=[], param_changes=[], scans=[])
    with pytest.raises(UsageError, match=words) as err:
        _recorded_params(run, 'bag')
    assert '\n' not in str(err.value)


def test_a_tick_may_have_planned_with_an_older_scanned_world_than_the_tick_before_replayed():
    # the planner's World builder lagged: ticks 1 and 2 planned with version 0, while replay
    # reproduced tick 1 with version 1 (it gives the same command); tick 2 shows the older one
    from types import SimpleNamespace

    from chase_planner.commands.replay import _Replay

    worlds = [SimpleNamespace(v=0), SimpleNamespace(v=1)]

    class Pursuer:          # tick 2 moves sideways in version 1 only

        def __init__(self):
            self.world, self.i, self.position = worlds[1], 0, (0.0, 0.0)

        def set_world(self, world):
            self.world = world

        def tick(self, target):
            self.i += 1
            self.position = (float(self.i), float(self.world.v == 1 and self.i == 2))
            return SimpleNamespace(position=self.position)

    obstacles = SimpleNamespace(
        scans=SimpleNamespace(ticked=lambda stamp, result: None, count=0, compared=0,
                              differ=0),
        scan_v=1, world_versions={id(w): w.v for w in worlds}, world_at=worlds.__getitem__,
        advance=lambda log_ns: None, world=lambda: worlds[1], pending=lambda stamp: [])
    targets = SimpleNamespace(candidates=lambda stamp, prev: [(0, (9.0, 9.0))],
                              recorded_before=lambda stamp: 1)
    replay = _Replay(Pursuer(), obstacles, targets, 1e-6, warm_up=False)
    for k in (1, 2):
        replay.tick(k, SimpleNamespace(log_ns=k, stamp_ns=k, value=(float(k), 0.0)))
    result = replay.result('visibility', [])
    assert result.max_deviation == 0.0 and result.ticks == 2 and result.resynced == ()
    assert replay.pursuer.world is worlds[0]
