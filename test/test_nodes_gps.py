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

"""GPS on the graph: NavSatFix targets, chaser/cmd_fix, map/datum, bad fixes."""

import math
from pathlib import Path

from chase_planner.core.params import ParamError
from chase_planner.ros import qos
from chase_planner.ros.obstacle_map_node import ObstacleMapNode
from chase_planner.ros.planner_node import PlannerNode
from chase_planner.ros.target_emulator_node import TargetEmulatorNode
from geometry_msgs.msg import PoseStamped
import pytest
from rclpy.node import Node
from ros_helpers import Collector, overrides, spin_for, spin_until, wait_for_subscribers
from sensor_msgs.msg import NavSatFix, NavSatStatus
from std_msgs.msg import String

MAPS = Path(__file__).resolve().parent.parent / 'config' / 'maps'
DATUM = {'datum_latitude': 45.0, 'datum_longitude': 7.5}


def add(executor, node):
    executor.add_node(node)
    return node


def fix_msg(lat, lon, status=NavSatStatus.STATUS_FIX, variance=None):
    m = NavSatFix()
    m.header.frame_id = 'gps'
    m.status.status = status
    m.latitude, m.longitude = lat, lon
    if variance is not None:
        m.position_covariance = [variance, 0.0, 0.0, 0.0, variance, 0.0, 0.0, 0.0, variance]
        m.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
    return m


def test_emulator_fixes_planner_captures_cmd_fix_is_cmd_pose(context, executor):
    """target_emulator -> target/fix -> planner (target_source fix) -> capture; cmd_fix."""
    map_file = str(MAPS / 'single_obstacle.geojson')
    probe = add(executor, Node('probe', context=context))
    status = Collector(probe, String, 'chase/status', qos.STATUS_QOS)
    cmd = Collector(probe, PoseStamped, 'chaser/cmd_pose', qos.CMD_QOS)
    cmd_fix = Collector(probe, NavSatFix, 'chaser/cmd_fix', qos.CMD_QOS)
    datum = Collector(probe, NavSatFix, 'map/datum', qos.STATUS_QOS)
    target_fix = Collector(probe, NavSatFix, 'target/fix', qos.TARGET_SUB_QOS)
    target_pose = Collector(probe, PoseStamped, 'target/pose', qos.TARGET_SUB_QOS)
    add(executor, ObstacleMapNode(context=context, parameter_overrides=overrides(
        map_file=map_file, **DATUM)))
    planner = add(executor, PlannerNode(context=context, parameter_overrides=overrides(
        target_source='fix', map_file=map_file, tick_rate=100.0, chaser_speed=25.0, **DATUM)))
    emulator = add(executor, TargetEmulatorNode(context=context, parameter_overrides=overrides(
        output='fix', gps_noise=0.05, rate=100.0, max_speed=2.0, map_file=map_file, seed=3,
        **DATUM)))
    assert spin_until(executor, lambda: 'CAPTURED' in [m.data for m in status], timeout=30.0)
    spin_for(executor, 0.1)
    assert 'AVOIDING' in [m.data for m in status]
    assert len(target_fix) > 10 and len(target_pose) == 0   # output fix: no pose
    frame = planner.datum
    assert (frame.latitude, frame.longitude) == (45.0, 7.5) and emulator.frame == frame
    assert (datum.last.latitude, datum.last.longitude) == (45.0, 7.5)
    # every command as a fix: the same position, to a millimetre
    poses = {(m.header.stamp.sec, m.header.stamp.nanosec): m for m in cmd}
    matched = 0
    for f in cmd_fix:
        p = poses.get((f.header.stamp.sec, f.header.stamp.nanosec))
        if p is None:
            continue
        x, y = frame.point(f.longitude, f.latitude)
        assert math.hypot(x - p.pose.position.x, y - p.pose.position.y) <= 1e-3
        assert f.status.status >= NavSatStatus.STATUS_FIX
        matched += 1
    assert matched >= 10
    # the sensed target keeps the fix's covariance (gps_noise^2 east and north, map axes)
    cov = planner.sensed_target.covariance
    assert cov == pytest.approx((0.0025, 0.0, 0.0, 0.0025), abs=1e-6)
    # the noisy fix is near the emulator's true position
    assert math.dist(planner.sensed_target.position, emulator.position) < 0.5


def test_bad_fixes_are_counted_last_good_kept_then_target_lost(context, executor):
    probe = add(executor, Node('probe', context=context))
    pub = probe.create_publisher(NavSatFix, 'target/fix', qos.TARGET_PUB_QOS)
    planner = add(executor, PlannerNode(context=context, parameter_overrides=overrides(
        target_source='fix', target_timeout=0.3, tick_rate=50.0, wait_for_obstacles=False,
        **DATUM)))
    datum = Collector(probe, NavSatFix, 'map/datum', qos.STATUS_QOS)
    assert wait_for_subscribers(executor, pub)
    good = fix_msg(45.0001, 7.5002, variance=4.0)
    pub.publish(good)
    assert spin_until(executor, lambda: planner.sensed_target is not None)
    kept = planner.sensed_target
    assert kept.lonlat == (7.5002, 45.0001)
    assert kept.covariance == pytest.approx((4.0, 0.0, 0.0, 4.0), abs=1e-5)
    bad = [fix_msg(45.0, 7.5, status=NavSatStatus.STATUS_NO_FIX), fix_msg(math.nan, 7.5),
           fix_msg(91.0, 7.5), fix_msg(45.0, 181.0)]
    keys = ('rejected_target_no_fix', 'rejected_target_nonfinite', 'rejected_target_range')

    def rejected():
        return sum(planner.counts[k] for k in keys)

    for i, m in enumerate(bad):
        pub.publish(m)
        assert spin_until(executor, lambda: rejected() == i + 1)
    counts = planner.counts
    assert (counts['rejected_target_no_fix'], counts['rejected_target_nonfinite'],
            counts['rejected_target_range']) == (1, 1, 2)
    assert planner.sensed_target is kept
    assert spin_until(executor, lambda: len(datum) == 1) and datum.last.latitude == 45.0
    # only bad fixes from now on: TARGET_LOST after target_timeout

    def lost():
        pub.publish(bad[0])
        return planner.status == 'TARGET_LOST'

    assert spin_until(executor, lost, timeout=5.0)
    assert planner.sensed_target is kept


def test_without_a_datum_the_first_valid_fix_is_taken_and_published(context, executor):
    probe = add(executor, Node('probe', context=context))
    pub = probe.create_publisher(NavSatFix, 'target/fix', qos.TARGET_PUB_QOS)
    datum = Collector(probe, NavSatFix, 'map/datum', qos.STATUS_QOS)
    cmd_fix = Collector(probe, NavSatFix, 'chaser/cmd_fix', qos.CMD_QOS)
    planner = add(executor, PlannerNode(context=context, parameter_overrides=overrides(
        target_source='fix', tick_rate=50.0)))
    assert planner.datum is None
    assert wait_for_subscribers(executor, pub)
    spin_for(executor, 0.1)
    assert len(cmd_fix) == 0                   # no datum, no fix to command
    pub.publish(fix_msg(91.0, 10.0))           # a bad fix sets nothing
    assert spin_until(executor, lambda: planner.counts['rejected_target_range'] == 1)
    assert planner.datum is None
    pub.publish(fix_msg(60.5, 10.25))
    assert spin_until(executor, lambda: planner.datum is not None and len(datum) == 1
                      and len(cmd_fix) > 0)
    assert (planner.datum.latitude, planner.datum.longitude) == (60.5, 10.25)
    assert planner.sensed_target.position == pytest.approx((0.0, 0.0), abs=1e-9)


def test_emulator_fixes_need_a_datum(context):
    with pytest.raises(ParamError, match="'output'.*needs a datum"):
        TargetEmulatorNode(context=context, parameter_overrides=overrides(output='fix'))
    with pytest.raises(ParamError, match='datum_longitude'):
        PlannerNode(context=context, parameter_overrides=overrides(datum_latitude=45.0))


def test_a_geographic_map_gives_every_node_the_same_frame(context, executor):
    """No datum set: obstacle_map, planner and emulator all project about the map's centre."""
    map_file = str(MAPS / 'boston_harbor.geojson')
    om = add(executor, ObstacleMapNode(context=context, parameter_overrides=overrides(
        map_file=map_file)))
    planner = add(executor, PlannerNode(context=context, parameter_overrides=overrides(
        map_file=map_file)))
    emulator = add(executor, TargetEmulatorNode(context=context, parameter_overrides=overrides(
        map_file=map_file, output='both')))
    assert om.frame == planner.datum == emulator.frame
    assert (planner.datum.latitude, planner.datum.longitude) == pytest.approx((42.32, -70.98))
    assert planner.params.start == pytest.approx((0.0, 0.0), abs=1e-6)   # the scenario's
    assert emulator.position[0] > 2000.0


def test_demo_chases_a_gps_boat_across_the_real_map(tmp_path, capsys):
    """The demo on boston_harbor: target as fixes, capture, and the bag replays."""
    from chase_planner import cli
    from chase_planner.io.run import load_run
    bag = tmp_path / 'harbor'
    assert cli.main(['demo', '--map', 'boston_harbor', '--method', 'iterative_recovery',
                     '--speed-up', '10', '--time-limit', '90', '--output', str(bag)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith('demo: boston_harbor, iterative_recovery')
    assert lines[-3].startswith('CAPTURED after ')
    assert Path(f'{bag}.png').stat().st_size > 10_000
    params = load_run(str(bag)).params
    assert params['target_source'] == 'fix'
    assert (params['datum_latitude'], params['datum_longitude']) == pytest.approx(
        (42.32, -70.98))
    assert cli.main(['replay', str(bag)]) == 0
    assert '"reproduced": true' in capsys.readouterr().out


def test_fix_conversion_checks_and_covariance():
    """Fix conversion: far fixes are out of range; the covariance type is respected."""
    from chase_planner.core.geo import LocalFrame
    from chase_planner.ros.conversions import BadInput
    from chase_planner.ros.gps import fill_fix, sensed_from_fix
    frame = LocalFrame(45.0, 7.5)
    with pytest.raises(BadInput) as exc:
        sensed_from_fix(fix_msg(-45.0, -172.5), frame)      # the antipode: 2e7 m away
    assert exc.value.kind == 'range'
    unknown = sensed_from_fix(fix_msg(45.001, 7.5), frame)
    assert unknown.covariance is None
    assert unknown.position == pytest.approx(frame.point(7.5, 45.001), abs=1e-9)
    # fill_fix and sensed_from_fix are inverse to a millimetre, variance kept
    msg = fill_fix(NavSatFix(), frame, (1234.5, -678.25), None, 'gps', variance=2.25)
    back = sensed_from_fix(msg, frame)
    assert back.position == pytest.approx((1234.5, -678.25), abs=1e-3)
    assert back.covariance == pytest.approx((2.25, 0.0, 0.0, 2.25), abs=1e-4)


def test_pose_feedback_from_chaser_fix(context, executor):
    probe = add(executor, Node('probe', context=context))
    pub = probe.create_publisher(NavSatFix, 'chaser/fix', qos.TARGET_PUB_QOS)
    planner = add(executor, PlannerNode(context=context, parameter_overrides=overrides(
        pose_feedback=True, tick_rate=50.0, **DATUM)))
    assert wait_for_subscribers(executor, pub)
    pub.publish(fix_msg(45.0, 7.5, status=NavSatStatus.STATUS_NO_FIX))
    assert spin_until(executor, lambda: planner.counts['rejected_chaser_fix'] == 1)
    spin_for(executor, 0.1)
    assert planner.counts['ticks'] == 0          # still waiting for a position
    where = planner.datum.point(7.5004, 45.0002)
    pub.publish(fix_msg(45.0002, 7.5004))
    assert spin_until(executor, lambda: planner.counts['ticks'] > 0)
    assert planner.pursuer.position == pytest.approx(where, abs=1e-6)
