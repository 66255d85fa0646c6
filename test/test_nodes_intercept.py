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

"""The nodes with interception (docs/design.md section 13): estimate, aim, evader."""

import math
import time

from chase_planner.ros import qos
from chase_planner.ros.planner_node import PlannerNode
from chase_planner.ros.target_emulator_node import TargetEmulatorNode
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
from rclpy.node import Node
from ros_helpers import Collector, overrides, pose_msg, spin_until

SPEED = 3.0       # the target's, m/s, along +y


def test_planner_publishes_the_estimate_the_prediction_and_the_aim(context, executor):
    probe = Node('probe', context=context)
    executor.add_node(probe)
    estimates = Collector(probe, Odometry, 'target/estimate', qos.ESTIMATE_QOS)
    predicted = Collector(probe, Path, 'target/predicted', qos.PREDICTED_QOS)
    diags = Collector(probe, DiagnosticArray, 'diagnostics', qos.DIAGNOSTICS_QOS)
    pub = probe.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
    t0 = time.monotonic()

    def publish():
        pub.publish(pose_msg(30.0, -10.0 + SPEED * (time.monotonic() - t0)))

    probe.create_timer(0.02, publish)
    planner = PlannerNode(context=context, parameter_overrides=overrides(
        tick_rate=20.0, chaser_speed=4.0, intercept='lead', intercept_horizon=4.0,
        target_timeout=5.0, wait_for_obstacles=False))
    executor.add_node(planner)

    def aim_of(d):
        return {kv.key: kv.value for kv in d.status[0].values}

    assert spin_until(executor, lambda: len(predicted) >= 2 and any(
        aim_of(d).get('aim_kind') == 'lead' for d in diags), 15.0)
    est = estimates.last
    assert est.header.frame_id == 'map' and est.child_frame_id == 'target'
    assert abs(est.twist.twist.linear.y - SPEED) < 1.0 and abs(est.twist.twist.linear.x) < 1.0
    assert est.pose.covariance[0] > 0 and est.twist.covariance[7] > 0
    assert abs(est.pose.pose.position.x - 30.0) < 0.5
    path = predicted.last
    ys = [p.pose.position.y for p in path.poses]
    assert len(ys) >= 8 and all(b > a for a, b in zip(ys, ys[1:]))   # ahead, over 4 s
    assert abs((ys[-1] - ys[0]) - 4.0 * est.twist.twist.linear.y) < 1e-6
    kv = aim_of(next(d for d in reversed(diags.msgs) if aim_of(d).get('aim_kind') == 'lead'))
    assert kv['intercept'] == 'lead' and kv['target_gated'] == '0'
    ax, ay = (float(v) for v in kv['aim'].split(','))
    assert abs(ax - 30.0) < 1.0 and ay > -10.0       # ahead of where the target started
    assert planner.pursuer.config.intercept == 'lead'


def test_the_evader_emulator_flees_from_the_chaser_command(context, executor):
    probe = Node('probe', context=context)
    executor.add_node(probe)
    targets = Collector(probe, PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
    cmd = probe.create_publisher(PoseStamped, 'chaser/cmd_pose', qos.CMD_QOS)
    emulator = TargetEmulatorNode(context=context, parameter_overrides=overrides(
        motion='evader', max_speed=2.0, rate=50.0, start_x=1.0, start_y=0.0))
    executor.add_node(emulator)
    assert spin_until(executor, lambda: len(targets) >= 3)
    assert emulator.position == (1.0, 0.0)                # no chaser yet: it stands
    probe.create_timer(0.02, lambda: cmd.publish(pose_msg(0.0, 0.0)))
    assert spin_until(executor, lambda: math.dist(emulator.position, (0.0, 0.0)) > 3.0, 10.0)
    assert emulator.position[0] > 3.0 and abs(emulator.position[1]) < 1.0
