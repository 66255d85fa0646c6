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
``chase replay`` of a bag recorded from a body (docs/design.md section 24).

In-process, a fresh Context: the planner with a diff_drive body and the recorder on one graph,
the bag in ``tmp_path``, then replayed. The body's method plans around the obstacles grown by
its margin and waits while the body lags its trail; replay must know both.
"""

import json

from chase_planner.commands.replay import replay_bag, TOLERANCE
from chase_planner.io.run import load_run
from chase_planner.ros import qos
from chase_planner.ros.planner_node import PlannerNode
from chase_planner.ros.recorder_node import RecorderNode
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from ros_helpers import overrides, pose_msg, spin_until

#: a box across the way from (0, 0) to the target (4, 0.3): the body goes round it
BOX = [[1.6, -0.5], [2.0, -0.5], [2.0, 0.8], [1.6, 0.8], [1.6, -0.5]]
#: a quick body at 50 Hz
FAST = {'chaser_speed': 4.0, 'tick_rate': 50.0, 'max_angular_speed': 8.0,
        'max_linear_accel': 16.0, 'max_angular_accel': 32.0, 'lookahead_time': 0.5}


def test_a_diff_drive_bag_replays_exactly(context, executor, tmp_path):
    small = tmp_path / 'box.geojson'
    small.write_text(json.dumps({
        'type': 'FeatureCollection', 'name': 'box',
        'scenario': {'chaser': [0, 0], 'target': [4, 0.3], 'bounds': [3.5, -1, 5, 1]},
        'features': [{'type': 'Feature', 'properties': {'id': 'box'},
                      'geometry': {'type': 'Polygon', 'coordinates': [BOX]}}]}))
    out = tmp_path / 'bag'
    rec = RecorderNode(context=context, parameter_overrides=[Parameter('output', value=str(out))])
    executor.add_node(rec)
    probe = Node('probe', context=context)
    executor.add_node(probe)
    target = probe.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
    probe.create_timer(0.02, lambda: target.publish(pose_msg(4.0, 0.3)))
    planner = PlannerNode(context=context, parameter_overrides=overrides(
        map_file=str(small), kinematics='diff_drive', wait_for_obstacles=False, **FAST))
    executor.add_node(planner)
    try:
        assert spin_until(executor, lambda: planner.counts['ticks'] >= 75, timeout=60.0)
    finally:
        executor.remove_node(planner)
        planner.destroy_node()
        executor.remove_node(rec)
        rec.destroy_node()
    run = load_run(str(out))
    assert run.params['kinematics'] == 'diff_drive'
    cmds = [c.value for c in run.cmd]
    # the body lagged its trail: the method waited and cmd_pose repeated while the chase went on
    assert any(a == b for a, b in zip(cmds, cmds[1:]))
    assert max(y for _, y in cmds) > 0.8 or min(y for _, y in cmds) < -0.5   # round the box
    r = replay_bag(str(out))
    assert r.ticks >= 70 and r.resynced == ()
    assert r.max_deviation <= TOLERANCE, (r.max_deviation, r.at_tick, r.notes)
