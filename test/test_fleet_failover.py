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
A fleet that loses a member, a fleet that loses its assigner (docs/design.md section 14.8).

Two fleet processes, 2 chasers each, 4 static targets, ``spare: hold``, on the test's own
domain. A member killed with SIGKILL once its chasers have targets: the assigner drops its
chasers, gives their targets to the survivors and, when the member is started again (same name,
same chasers), gives its chasers targets from its next decision; every target is captured.
The assigner killed: the member's chasers hold where they are; an assigner started again
decides without ever giving one target to two chasers, and the chase completes.
"""

import os
import signal
import subprocess
import sys
import time
from typing import Dict, List

from chase_planner.ros import qos
from chase_planner.ros.fleet_node import assignment_of, ASSIGNMENT_QOS
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from ros_helpers import spin_until, stop_process
from std_msgs.msg import Int32MultiArray, String

#: bound of each wait, seconds (never reached when all is well)
TIME_LIMIT = 60.0
#: heartbeat_timeout of both processes, s (at 20 Hz: 20 ticks; a member holds after 10)
TIMEOUT = 1.0

COMMON = ['targets:=4', 'fleet_chasers:=4', 'chasers:=2', 'tick_rate:=20.0',
          'chaser_speed:=2.0', 'robot_radius:=0.2', 'spare:=hold', 'assign_every:=4',
          f'heartbeat_timeout:={TIMEOUT}', 'motion:=static',
          'map_file:=config/maps/single_obstacle.geojson', 'bounds:=[-30.0, -10.0, 40.0, 30.0]']


def _start(role: str, first: int, starts: str, emulate: bool, targets: str) -> subprocess.Popen:
    words = COMMON + [f'role:={role}', f'first_chaser:={first}', f'chaser_starts:={starts}',
                      f'emulate_targets:={str(emulate).lower()}', f'target_starts:={targets}']
    cmd = [sys.executable, '-m', 'chase_planner.ros.fleet_node', '--ros-args']
    for w in words:
        cmd += ['-p', w]
    return subprocess.Popen(cmd, env=dict(os.environ), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def _kill(proc: subprocess.Popen) -> str:
    proc.send_signal(signal.SIGKILL)
    return proc.communicate(timeout=10)[0]


class _Probe:
    """The test's node: every assignment, the captures, statuses, cmd_poses, diagnostics."""

    def __init__(self, context):
        self.node = rclpy.create_node('probe', context=context)
        self.ex = SingleThreadedExecutor(context=context)
        self.ex.add_node(self.node)
        self.seen: List = []
        self.captured = set()
        self.words: Dict[int, List[str]] = {k: [] for k in range(4)}
        self.poses: Dict[int, List] = {k: [] for k in range(4)}
        self.diags: Dict[str, Dict[str, str]] = {}
        n = self.node
        n.create_subscription(Int32MultiArray, 'fleet/assignment',
                              lambda m: self.seen.append(assignment_of(m)), ASSIGNMENT_QOS)
        n.create_subscription(Int32MultiArray, 'fleet/captured',
                              lambda m: self.captured.update(m.data), ASSIGNMENT_QOS)
        for k in range(4):
            n.create_subscription(String, f'chaser_{k}/chase/status',
                                  lambda m, k=k: self.words[k].append(m.data), qos.STATUS_QOS)
            n.create_subscription(PoseStamped, f'chaser_{k}/chaser/cmd_pose',
                                  lambda m, k=k: self.poses[k].append(
                                      (m.pose.position.x, m.pose.position.y)), qos.CMD_QOS)
        n.create_subscription(DiagnosticArray, 'diagnostics', self._on_diag,
                              qos.DIAGNOSTICS_QOS)

    def _on_diag(self, msg):
        for s in msg.status:
            values = {kv.key: kv.value for kv in s.values}
            self.diags[values.get('role', '')] = values

    def until(self, predicate, timeout=TIME_LIMIT) -> bool:
        return spin_until(self.ex, predicate, timeout=timeout)

    def close(self):
        self.ex.remove_node(self.node)
        self.node.destroy_node()
        self.ex.shutdown()


def _owners_unique(seen):
    for chased, owned in seen:
        own = [j for j in owned if j is not None]
        assert len(own) == len(set(own)), owned
        mine = [j for j in chased if j is not None]
        assert len(mine) == len(set(mine)), chased        # spare=hold: one chaser each


@pytest.fixture
def context(host_context):
    """Return the Context on the test's own domain (these nodes talk to its subprocesses)."""
    return host_context


# chaser 0 captures target 0 at once and is then spare; chaser 1 has 10 s to target 1, the
# member's chasers 5 s to targets 2 and 3, and chaser 0 some 14 s from target 0 to them: one
# orphan waits long enough for a restarted member (a slow start on a busy machine) to rejoin
MEMBER_STARTS = '[20.0, 10.0, 20.0, 12.0]'
ASSIGNER_STARTS = '[0.0, 4.0, 0.0, 6.0]'
TARGETS = '[1.5, 4.0, -20.0, 6.0, 30.0, 10.0, 30.0, 12.0]'


def test_a_killed_member_is_dropped_its_targets_reassigned_and_a_restart_rejoins(context):
    probe = _Probe(context)
    member = _start('member', 2, MEMBER_STARTS, False, TARGETS)
    assigner = _start('assigner', 0, ASSIGNER_STARTS, True, TARGETS)
    again = None
    out = ''
    try:
        # the member's chasers have their targets (and chaser 0 has captured its own)
        ready = probe.until(lambda: 0 in probe.captured and probe.seen
                            and probe.seen[-1][1][2:] == (2, 3))
        assert ready, (probe.seen[-3:], probe.captured)
        out += _kill(member)
        killed, n_before = time.monotonic(), len(probe.seen)
        # the assigner drops chasers 2 and 3, and the spare survivor takes one of their targets
        dropped = probe.until(lambda: any(o[2:] == (None, None) and o[0] in (2, 3)
                                          for _, o in probe.seen[n_before:]))
        print(f'member lost and its target reassigned {time.monotonic() - killed:.2f} s '
              f'after SIGKILL (heartbeat_timeout {TIMEOUT} s)')
        assert dropped, probe.seen[-3:]
        assert probe.until(lambda: probe.diags.get('assigner', {}).get('lost') == '2,3')
        assert int(probe.diags['assigner']['lost_chasers']) == 2      # each loss once
        assert probe.diags['assigner']['reassignments'] != '0'
        n_lost = len(probe.seen)
        again = _start('member', 2, MEMBER_STARTS, False, TARGETS)    # the same name
        # heard again, chasers 2 and 3 get targets from the assigner's next decision
        rejoined = probe.until(lambda: any(o[2] is not None or o[3] is not None
                                           for _, o in probe.seen[n_lost:]))
        assert rejoined, probe.seen[-3:]
        assert probe.until(lambda: probe.captured == {0, 1, 2, 3}), (probe.captured,
                                                                     probe.seen[-3:])
        assert probe.until(lambda: probe.diags.get('assigner', {}).get('rejoined_chasers')
                           == '2'), probe.diags
        assert probe.diags['assigner']['lost'] == ''
    finally:
        out += stop_process(assigner) + (
            stop_process(again) if again is not None else '') + (
            stop_process(member) if member.poll() is None else '')
        probe.close()
    _owners_unique(probe.seen)
    assert 'chaser 2 not heard for more than heartbeat_timeout' in out, out[-3000:]


def test_a_killed_assigner_makes_the_members_hold_and_a_restarted_one_makes_no_two_owners(
        context):
    probe = _Probe(context)
    targets = '[10.0, 4.0, 10.0, 6.0, 30.0, 10.0, 30.0, 12.0]'
    member = _start('member', 2, MEMBER_STARTS, True, targets)        # it moves the targets
    assigner = _start('assigner', 0, ASSIGNER_STARTS, False, targets)
    again = None
    out = ''
    try:
        # every chaser owns a target, and the member's chase (and says it follows)
        ready = probe.until(lambda: probe.seen and None not in probe.seen[-1][1]
                            and probe.words[2][-1:] == probe.words[3][-1:] == ['CHASING']
                            and probe.diags.get('member', {}).get('holding') == 'false')
        assert ready, (probe.seen[-3:], probe.words, probe.diags)
        assert not probe.captured
        out += _kill(assigner)
        # the member notices the silence: its chasers hold (IDLE) and stand still
        held = probe.until(lambda: probe.diags.get('member', {}).get('holding') == 'true'
                           and probe.words[2][-1:] == ['IDLE'] and probe.words[3][-1:] ==
                           ['IDLE'])
        assert held, (probe.diags.get('member'), probe.words)
        assert probe.diags['member']['assigner_silences'] == '1'
        n = len(probe.poses[2])
        assert probe.until(lambda: len(probe.poses[2]) >= n + 10)
        assert len(set(probe.poses[2][n:])) == 1 and len(set(probe.poses[3][n:])) == 1
        assert not probe.captured
        again = _start('assigner', 0, ASSIGNER_STARTS, False, targets)
        assert probe.until(lambda: probe.captured == {0, 1, 2, 3}), (probe.captured,
                                                                     probe.seen[-3:])
    finally:
        out += stop_process(member) + (stop_process(again) if again is not None else '')
        probe.close()
    _owners_unique(probe.seen)
    assert 'the assigner is silent' in out, out[-3000:]
