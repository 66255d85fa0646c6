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
Two fleet processes on one DDS domain chase one shared set of targets.

Process A (role assigner) hosts chasers 0-1 and emulates the three targets; process B (role
member) hosts chasers 2-3 and follows A's ``fleet/assignment``. The test listens on the same
domain (its own random id, discovery on this host): every target is captured, and no assignment
message ever gives one target to two chasers.
"""

import os
import signal
import subprocess
import sys
from typing import List

from chase_planner.ros import qos
from chase_planner.ros.fleet_node import assignment_of, ASSIGNMENT_QOS
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from ros_helpers import spin_until, stop_process
from std_msgs.msg import Int32MultiArray, String

#: the whole test's bound, seconds
TIME_LIMIT = 60.0


@pytest.fixture
def context(host_context):
    """Return the Context on the test's own domain (these nodes talk to its subprocesses)."""
    return host_context


# chasers at 1 m/s take some 8 s to their targets: far longer than the two processes need to
# discover each other, so the member's chasers are heard (and assigned) before the assigner's
# own could capture everything (at 4 m/s that raced discovery on a busy machine)
COMMON = ['targets:=3', 'fleet_chasers:=4', 'chasers:=2', 'tick_rate:=20.0',
          'chaser_speed:=1.0', 'robot_radius:=0.2', 'spare:=hold', 'assign_every:=4',
          'map_file:=config/maps/single_obstacle.geojson',
          # the assigner's first decision waits this long (docs/design.md section 14.8)
          'heartbeat_timeout:=1.0']


def _start(role: str, first: int, starts: str, emulate: bool) -> subprocess.Popen:
    words = COMMON + [f'role:={role}', f'first_chaser:={first}', f'chaser_starts:={starts}',
                      f'emulate_targets:={str(emulate).lower()}',
                      'target_starts:=[8.0, 0.0, 8.0, 4.0, 8.0, 8.0]', 'max_speed:=0.5',
                      'bounds:=[-10.0, -10.0, 20.0, 20.0]']
    cmd = [sys.executable, '-m', 'chase_planner.ros.fleet_node', '--ros-args']
    for w in words:
        cmd += ['-p', w]
    return subprocess.Popen(cmd, env=dict(os.environ), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def test_two_fleet_processes_capture_every_target_without_two_owners(context):
    node = rclpy.create_node('probe', context=context)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    seen: List = []
    captured = set()
    words = {k: [] for k in range(4)}

    def on_assignment(msg):
        seen.append(assignment_of(msg))

    # each process reports the targets its chasers captured (by index, latched)
    node.create_subscription(Int32MultiArray, 'fleet/captured',
                             lambda m: captured.update(m.data), ASSIGNMENT_QOS)
    node.create_subscription(Int32MultiArray, 'fleet/assignment', on_assignment,
                             ASSIGNMENT_QOS)
    for k in range(4):
        node.create_subscription(String, f'chaser_{k}/chase/status',
                                 lambda m, k=k: words[k].append(m.data), qos.STATUS_QOS)
    member = _start('member', 2, '[0.0, 4.0, 0.0, 6.0]', False)
    assigner = _start('assigner', 0, '[0.0, 0.0, 0.0, 2.0]', True)
    out = ''
    try:
        done = spin_until(ex, lambda: captured == {0, 1, 2}, timeout=TIME_LIMIT)
        # the assigner learns the last capture, then assigns nothing
        spin_until(ex, lambda: seen and seen[-1] == ((None,) * 4, (None,) * 4), timeout=10)
    finally:
        out = stop_process(assigner) + stop_process(member)
        ex.remove_node(node)
        node.destroy_node()
        ex.shutdown()
    assert done, (captured, seen[-3:], out[-2000:])
    assert seen, out[-2000:]
    for chased, owned in seen:
        mine = [j for j in chased if j is not None]
        assert len(mine) == len(set(mine)), chased          # spare=hold: one chaser each
        own = [j for j in owned if j is not None]
        assert len(own) == len(set(own)), owned
    # the member's chasers took part: some assignment gave chaser 2 or 3 a target
    assert any(c[2] is not None or c[3] is not None for c, _ in seen), (seen, out[-3000:])
    assert seen[-1] == ((None,) * 4, (None,) * 4)          # nothing left to chase
    # a chaser's status is published when it changes: one word may stand for two captures
    assert any('CAPTURED' in w for w in words.values())


def test_planner_main_with_the_events_executor_commands_and_stops_cleanly(context):
    """main() spins with the EventsExecutor; it still plans and still stops on a signal."""
    from geometry_msgs.msg import PoseStamped
    node = rclpy.create_node('probe', context=context)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    cmds = []
    node.create_subscription(PoseStamped, 'chaser/cmd_pose', cmds.append, qos.CMD_QOS)
    pub = node.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
    target = PoseStamped()
    target.header.frame_id = 'map'
    target.pose.position.x, target.pose.orientation.w = 5.0, 1.0
    node.create_timer(0.05, lambda: pub.publish(target))
    proc = subprocess.Popen([sys.executable, '-m', 'chase_planner.ros.planner_node',
                             '--ros-args', '-p', 'tick_rate:=200.0', '-p',
                             'wait_for_obstacles:=false'], env=dict(os.environ),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        moved = spin_until(ex, lambda: any(m.pose.position.x > 0.5 for m in cmds), timeout=30)
        proc.send_signal(signal.SIGINT)      # SIGTERM takes the same way (rclpy's handler)
        out = proc.communicate(timeout=15)[0]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=10)
        ex.remove_node(node)
        node.destroy_node()
        ex.shutdown()
    assert moved, out[-2000:]
    assert proc.returncode == 0, out[-2000:]
