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

"""The fleet node in-process: 4 chasers capture 3 emulated targets; the assignment topic."""

from chase_planner.core.geometry import dist
from chase_planner.ros import qos
from chase_planner.ros.fleet_node import assignment_of, ASSIGNMENT_QOS, FleetNode
from geometry_msgs.msg import PoseStamped
import pytest
from rclpy.node import Node
from ros_helpers import Collector, overrides, spin_until
from std_msgs.msg import Int32MultiArray, String


def _fleet(context, **values):
    base = {'chasers': 4, 'targets': 3, 'tick_rate': 50.0, 'chaser_speed': 10.0,
            'max_speed': 1.0, 'robot_radius': 0.2, 'capture_radius': 0.3, 'spare': 'hold',
            'assign_every': 5, 'chaser_starts': [0.0, 0.0, 0.0, 2.0, 0.0, 4.0, 0.0, 6.0],
            'target_starts': [8.0, 0.0, 8.0, 4.0, 8.0, 8.0],
            'bounds': [-10.0, -10.0, 20.0, 20.0],
            'map_file': 'config/maps/single_obstacle.geojson'}
    base.update(values)
    return FleetNode(context=context, parameter_overrides=overrides(**base))


def test_four_chasers_capture_three_targets_and_the_assignment_matches_the_statuses(
        context, executor):
    fleet = _fleet(context)
    probe = Node('probe', context=context)
    assignments = Collector(probe, Int32MultiArray, 'fleet/assignment', ASSIGNMENT_QOS)
    statuses = {k: Collector(probe, String, f'chaser_{k}/chase/status', qos.STATUS_QOS)
                for k in range(4)}
    poses = Collector(probe, PoseStamped, 'target_1/target/pose', qos.TARGET_SUB_QOS)
    cmds = Collector(probe, PoseStamped, 'chaser_3/chaser/cmd_pose', qos.CMD_QOS)
    executor.add_node(fleet)
    executor.add_node(probe)
    checked = []

    def consistent():
        # every tick: a chaser that chases has a target in the assignment, one that holds none
        chased = fleet.assignment
        for k, word in enumerate(fleet.statuses):
            if word in ('CHASING', 'AVOIDING'):
                assert chased[k] is not None, (k, word, chased)
            if chased[k] is None:
                assert word in ('IDLE', 'CAPTURED'), (k, word)
        owned = [j for j in chased if j is not None]
        assert len(owned) == len(set(owned))       # spare=hold: one chaser per target
        checked.append(1)
        return all(fleet.captured)

    assert spin_until(executor, consistent, timeout=30.0), fleet.captured
    assert len(checked) > 10
    assert spin_until(executor, lambda: assignments.msgs and len(poses) and len(cmds))
    chased, owned = assignment_of(assignments.last)
    assert len(chased) == len(owned) == 4
    assert any(w.data == 'CAPTURED' for c in statuses.values() for w in c.msgs)
    p = fleet.fleet.positions
    assert all(dist(p[a], p[b]) >= 0.4 - 1e-7 for a in range(4) for b in range(a))


def test_a_target_removed_mid_run_causes_a_reassignment(context, executor):
    fleet = _fleet(context, chasers=2, targets=2, chaser_starts=[0.0, 0.0, 0.0, 8.0],
                   target_starts=[-8.0, -8.0, -8.0, 16.0], chaser_speed=2.0, motion='static',
                   spare='join')
    probe = Node('probe', context=context)
    assignments = Collector(probe, Int32MultiArray, 'fleet/assignment', ASSIGNMENT_QOS)
    executor.add_node(fleet)
    executor.add_node(probe)
    assert spin_until(executor, lambda: fleet.assignment == [0, 1])
    before = fleet.counts['reassignments']
    fleet.remove_target(1)
    assert spin_until(executor, lambda: fleet.assignment == [0, 0])
    assert fleet.counts['reassignments'] > before
    # the probe may discover the fleet's publisher only after the change: the heartbeat repeats it
    assert spin_until(executor, lambda: assignments.last is not None
                      and assignment_of(assignments.last)[0] == (0, 0))
    assert assignment_of(assignments.last)[1] == (0, None)    # chaser 1 joins, 0 owns


def test_bad_fleet_parameters_stop_the_node_with_one_line(context):
    from chase_planner.core.params import ParamError
    with pytest.raises(ParamError, match='chaser_starts'):
        _fleet(context, chaser_starts=[0.0, 0.0, 0.1])
    with pytest.raises(ParamError, match='apart'):
        _fleet(context, chaser_starts=[0.0, 0.0, 0.0, 0.1])


def test_the_fleet_table_of_the_design_is_the_parameter_table():
    """docs/design.md section 5.3 lists each fleet parameter with its default, unit, range."""
    from pathlib import Path

    from chase_planner.core import params as P
    text = (Path(__file__).resolve().parents[1] / 'docs/design.md').read_text(encoding='utf-8')
    lines = text[text.index('`fleet` (section 14;'):].splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith('| name'))
    rows = {}
    for line in lines[start + 2:]:
        if not line.startswith('|'):
            break
        cells = [c.strip() for c in line.strip('|').split('|')]
        rows[cells[0].strip('`')] = cells
    assert set(rows) == {s.name for s in P.FLEET_SPECS}
    for s in P.FLEET_SPECS:
        _, kind, default, unit, rng, _ = rows[s.name]
        assert unit == s.unit, s.name
        if isinstance(s.default, bool):
            assert default == str(s.default).lower(), s.name
        elif isinstance(s.default, (int, float)):
            assert float(default.replace('^', '**').replace('2**31 - 1', str(2 ** 31 - 1))) \
                == s.default, s.name
        if s.choices:
            assert all(f'`{c}`' in rng for c in s.choices), s.name
        if s.lo is not None and rng.startswith('[') and not s.is_array:
            lo, hi = (float(v.replace('2^31 - 1', str(2 ** 31 - 1))) for v in
                      rng.strip('[]').split(','))
            assert (lo, hi) == (s.lo, s.hi), s.name


@pytest.mark.parametrize('motion', ['constant_velocity', 'correlated_walk', 'patrol', 'evader'])
def test_emulated_targets_move_with_purpose_in_free_space(context, executor, motion):
    # every motion of the emulator moves a fleet's targets; none enters the obstacle, none
    # steps more than a = max_speed / tick_rate; an evader flees from its nearest chaser
    fleet = _fleet(context, motion=motion, chasers=1, targets=1, chaser_starts=[0.0, 0.0],
                   target_starts=[14.0, 6.0], chaser_speed=1.0)
    probe = Node('probe', context=context)
    # reliable and deep, so that a busy machine queues the poses instead of dropping one (a
    # dropped pose made two ticks look like one step over a)
    poses = Collector(probe, PoseStamped, 'target_0/target/pose', 1000)
    executor.add_node(fleet)
    executor.add_node(probe)
    assert spin_until(executor, lambda: len(poses) >= 40, timeout=30.0)
    pts = [(m.pose.position.x, m.pose.position.y) for m in poses]
    a = 1.0 / 50.0
    assert all(dist(p, q) <= a + 1e-9 for p, q in zip(pts, pts[1:]))
    from chase_planner.io.maps import load_map
    from shapely.geometry import Point as SPoint
    inner = load_map('config/maps/single_obstacle.geojson').polygons()
    assert not [p for p in pts if any(o.contains(SPoint(p)) for o in inner)]
    assert len(set(pts)) > 5                      # it moves


def test_a_member_holds_while_the_assigner_is_silent_and_follows_it_again(context, executor):
    # docs/design.md section 14.8: the probe plays the assigner (its heartbeat every 50 ms)
    from chase_planner.ros.fleet_node import assignment_msg
    member = _fleet(context, role='member', chasers=1, first_chaser=1, fleet_chasers=2,
                    targets=1, chaser_starts=[0.0, 8.0], target_starts=[14.0, 8.0],
                    motion='static', chaser_speed=1.0, heartbeat_timeout=1.0)
    probe = Node('probe', context=context)
    pub = probe.create_publisher(Int32MultiArray, 'fleet/assignment', ASSIGNMENT_QOS)
    beat = probe.create_timer(0.05, lambda: pub.publish(assignment_msg([None, 0], [None, 0])))
    executor.add_node(member)
    executor.add_node(probe)
    assert spin_until(executor, lambda: member.statuses == ['CHASING'] and not member.holding)
    beat.cancel()
    assert spin_until(executor, lambda: member.statuses == ['IDLE'])
    assert member.holding and member.counts['assigner_silences'] == 1
    held = member.fleet.positions
    n = member.counts['ticks']
    assert spin_until(executor, lambda: member.counts['ticks'] >= n + 10)
    assert member.fleet.positions == held                  # it stands still
    assert member.counts['assigner_silences'] == 1         # one silence, logged once
    beat.reset()
    assert spin_until(executor, lambda: member.statuses == ['CHASING'] and not member.holding)
    assert member.counts['assigner_silences'] == 1


def test_the_assigner_drops_a_silent_chaser_and_takes_it_back_when_heard_again(
        context, executor):
    # docs/design.md section 14.8: the probe plays a member's chaser 1, next to the target
    fleet = _fleet(context, chasers=1, fleet_chasers=2, targets=1, chaser_starts=[0.0, 8.0],
                   target_starts=[14.0, 8.0], motion='static', chaser_speed=1.0,
                   heartbeat_timeout=1.0)
    probe = Node('probe', context=context)
    assignments = Collector(probe, Int32MultiArray, 'fleet/assignment', ASSIGNMENT_QOS)
    pub = probe.create_publisher(PoseStamped, 'chaser_1/chaser/cmd_pose', qos.CMD_QOS)
    pose = PoseStamped()
    pose.header.frame_id = 'map'
    pose.pose.position.x, pose.pose.position.y, pose.pose.orientation.w = 13.0, 8.0, 1.0
    beat = probe.create_timer(0.05, lambda: pub.publish(pose))
    executor.add_node(fleet)
    executor.add_node(probe)
    assert spin_until(executor, lambda: fleet.assignment == [None, 0])
    beat.cancel()
    assert spin_until(executor, lambda: fleet.assignment == [0, None])   # chaser 0 takes it
    assert fleet.lost_chasers == [1] and fleet.counts['lost_chasers'] == 1
    beat.reset()
    assert spin_until(executor, lambda: fleet.assignment == [None, 0])   # the next decision
    assert fleet.lost_chasers == [] and fleet.counts['rejoined_chasers'] == 1
    assert fleet.counts['lost_chasers'] == 1
    for msg in assignments.msgs:
        owned = [j for j in assignment_of(msg)[1] if j is not None]
        assert len(owned) == len(set(owned))
