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
The chase judged by an outside simulator, IR-SIM (docs/design.md section 23).

The bridge first: IR-SIM builds the world asked for or the bridge fails loudly (an invalid
polygon that IR-SIM would replace by its bounding box, a YAML it cannot find), its robot moves
by IR-SIM's kinematics and IR-SIM's own flag reports a collision. Then in-process graphs
(a fresh Context each): planner + target_emulator + the IR-SIM bridge node, diff_drive on the
pendulum map and ackermann on table1_1 (round the obstacle's corner to a target behind it):
CAPTURED by IR-SIM's robot, IR-SIM reports no collision, every cmd_vel within the limits, zero
after an odometry dropout (diff_drive) and after capture (the braking hold ends in a zero
command).
"""

import json
import math
from pathlib import Path

from chase_planner.bench import irsim_bridge
from chase_planner.bench.irsim_bridge import (check_world, import_irsim, IrsimError, IrsimPlant,
                                              world_config)
from chase_planner.bench.irsim_node import IrsimBridgeNode
from chase_planner.core.kinematics import Command, Limits, within
from chase_planner.io.maps import load_map
from chase_planner.ros import qos
from chase_planner.ros.planner_node import PlannerNode
from chase_planner.ros.target_emulator_node import TargetEmulatorNode
from geometry_msgs.msg import PoseStamped
import pytest
from rclpy.node import Node
from ros_helpers import Collector, overrides, spin_until
from shapely.geometry import box, Polygon
from std_msgs.msg import String

MAPS = Path(__file__).resolve().parent.parent / 'config' / 'maps'
#: the body's radius (IR-SIM's disc) and the planner's inflation (1 cm of padding)
RADIUS, INFLATE = 0.2, 0.21
#: a quick body (a step of 0.1 m a tick): the chase takes a few seconds of wall time
FAST = {'chaser_speed': 4.0, 'tick_rate': 40.0, 'max_angular_speed': 8.0,
        'max_linear_accel': 16.0, 'max_angular_accel': 32.0, 'lookahead_time': 0.5}
DT = 1.0 / FAST['tick_rate']


def _limits(kinematics, **extra):
    return Limits(kinematics, FAST['chaser_speed'], FAST['max_angular_speed'],
                  FAST['max_linear_accel'], FAST['max_angular_accel'], **extra)


def test_a_diff_drive_robot_moves_by_irsim_and_irsim_reports_its_collision():
    wall = box(2.0, -1.0, 2.5, 1.0)
    with IrsimPlant([wall], _limits('diff_drive'), RADIUS, (0.0, 0.0, 0.0), DT) as plant:
        assert plant.env.step_time == DT
        for _ in range(10):
            assert not plant.step(Command(1.0, 0.0))
        x, y, yaw = plant.pose
        assert (x, y, yaw) == pytest.approx((10 * DT, 0.0, 0.0), abs=1e-12)
        for _ in range(10):         # a turn on the spot: IR-SIM's w
            plant.step(Command(0.0, 1.0))
        assert plant.pose[2] == pytest.approx(10 * DT, abs=1e-12)
        assert plant.pose[:2] == pytest.approx((x, y), abs=1e-12)
        for _ in range(200):
            if plant.step(Command(2.0, 0.0)):
                break
        assert plant.collisions >= 1
        hit_x = plant.first_collision[1][0]
        # the disc (IR-SIM's 64-gon) meets the wall's face x = 2 within one step of 2 m/s
        assert 2.0 - RADIUS - 1e-9 <= hit_x <= 2.0 - RADIUS + 2.0 * DT + 1e-3


def test_an_ackermann_command_is_its_steering_angle():
    lim = _limits('ackermann', wheelbase=0.5, max_steering_angle=0.6)
    with IrsimPlant([], lim, RADIUS, (0.0, 0.0, 0.0), DT) as plant:
        w = 1.0 * math.tan(0.3) / 0.5
        plant.step(Command(1.0, w))
        assert plant.robot.state[3, 0] == pytest.approx(0.3, abs=1e-12)   # IR-SIM's steer
        assert plant.velocity == pytest.approx((1.0, w), abs=1e-12)
        assert plant.action(Command(1.0, w)).ravel().tolist() == pytest.approx([1.0, 0.3])


def test_the_bridge_fails_loudly_when_irsim_builds_another_world(tmp_path, monkeypatch):
    irsim = import_irsim()
    lim = _limits('diff_drive')
    bowtie = Polygon([(0, 0), (2, 2), (2, 0), (0, 2)])      # invalid: IR-SIM takes its box
    pieces = [Polygon([(0, 0), (1, 1), (0, 2)]), Polygon([(2, 0), (2, 2), (1, 1)])]
    config = world_config(pieces, lim, RADIUS, (-3.0, 0.0, 0.0), DT)
    config['obstacle'] = [dict(config['obstacle'][0], shape={
        'name': 'polygon', 'vertices': [list(p) for p in bowtie.exterior.coords[:-1]]})] * 2
    path = tmp_path / 'bowtie.yaml'
    path.write_text(json.dumps(config))
    env = irsim.make(str(path), headless=True, log_level='ERROR')
    assert env.obstacle_list[0].geometry.area == pytest.approx(4.0)   # the bounding box
    with pytest.raises(IrsimError, match="obstacles differ from the map's"):
        check_world(env, pieces, lim, RADIUS, DT)
    empty = irsim.make(str(tmp_path / 'missing.yaml'), headless=True, log_level='CRITICAL')
    with pytest.raises(IrsimError, match='robots, not 1'):
        check_world(empty, pieces, lim, RADIUS, DT)
    # the plant's own YAML passes the check; an obstacle lost on the way does not
    real = irsim_bridge.world_config

    def lose_one(pieces, *args, **kwargs):
        return real(pieces[1:], *args, **kwargs)

    monkeypatch.setattr(irsim_bridge, 'world_config', lose_one)
    with pytest.raises(IrsimError, match='built 1 obstacles, the map has 2'):
        IrsimPlant(pieces, lim, RADIUS, (-3.0, 0.0, 0.0), DT)
    monkeypatch.setattr(irsim_bridge, 'world_config', real)
    IrsimPlant(pieces, lim, RADIUS, (-3.0, 0.0, 0.0), DT).close()


def test_a_polygon_with_a_hole_is_its_pieces_and_a_long_step_is_refused():
    ring = Polygon([(0, 0), (4, 0), (4, 4), (0, 4)], [[(1, 1), (3, 1), (3, 3), (1, 3)]])
    with IrsimPlant([ring], _limits('diff_drive'), RADIUS, (2.0, 2.0, 0.0), DT) as plant:
        assert len(plant.pieces) >= 2 and all(not p.interiors for p in plant.pieces)
        assert not plant.step(Command(0.5, 0.0))         # inside the hole: free
    with pytest.raises(IrsimError, match='collision could pass between two steps'):
        IrsimPlant([ring], _limits('diff_drive'), RADIUS, (2.0, 2.0, 0.0), 0.2)


def _all_within(cmds, limits, dt):
    """Every command keeps the limits after the last non-zero one (a literal zero may jump)."""
    prev = Command()
    for i, c in enumerate(cmds):
        if not c.is_zero:
            assert within(c, prev, limits, dt), (i, prev, c)
        prev = c


#: a car (a step of 0.15 m a tick): at FAST's limits our Ackermann controller does not get round
#: the obstacle (with our own integration too); at these it does
CAR = {'chaser_speed': 3.0, 'tick_rate': 20.0, 'max_angular_speed': 6.0,
       'max_linear_accel': 7.5, 'max_angular_accel': 9.6, 'lookahead_time': 1.0,
       'allow_reverse': True}
#: kinematics, map, the chaser's and the target's start (None: the map's), the body, the target's
#: motion, and whether odometry drops out on the way. The car starts above table1_1's obstacle:
#: driving at its face head-on, our Ackermann controller can shuttle forwards and backwards in
#: front of it without progress (docs/design.md section 23), which IR-SIM's timing on a graph
#: makes happen in some runs and not in others
CASES = [('diff_drive', 'pendulum', None, None, FAST, 'random_walk', True),
         ('ackermann', 'table1_1', (0.0, 3.0), (7.0, 0.0), CAR, 'static', False)]


@pytest.mark.parametrize('kinematics, name, chaser, target, body, motion, dropout', CASES)
def test_a_chase_through_irsim_on_a_graph(context, executor, kinematics, name, chaser, target,
                                          body, motion, dropout):
    path = MAPS / f'{name}.geojson'
    md = load_map(path)
    sc = md.scenario
    start = tuple(chaser) if chaser is not None else tuple(sc.chaser)
    goal = tuple(target) if target is not None else tuple(sc.target)
    dt = 1.0 / body['tick_rate']
    planner = PlannerNode(context=context, parameter_overrides=overrides(
        map_file=str(path), kinematics=kinematics, odom_feedback=True,
        odom_timeout=max(0.2, 5.0 * dt), robot_radius=INFLATE, wait_for_obstacles=False,
        start_x=start[0], start_y=start[1], **body))
    emulator = {'map_file': str(path), 'rate': body['tick_rate'], 'max_speed': 0.4,
                'motion': motion}
    if target is not None:
        emulator.update(start_x=goal[0], start_y=goal[1],
                        bounds=[goal[0] - 1, goal[1] - 1, goal[0] + 1, goal[1] + 1])
    emu = TargetEmulatorNode(context=context, parameter_overrides=overrides(**emulator))
    limits = Limits.of(planner.params.body, body['chaser_speed'])
    yaw = math.atan2(goal[1] - start[1], goal[0] - start[0])
    plant = IrsimPlant(md.polygons(), limits, RADIUS, (start[0], start[1], yaw), dt)
    bridge = IrsimBridgeNode(plant, context=context)
    probe = Node('probe', context=context)
    status = Collector(probe, String, 'chase/status', qos.STATUS_QOS)
    targets = Collector(probe, PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
    for node in (planner, emu, bridge, probe):
        executor.add_node(node)
    try:
        cmds = bridge.cmds
        fast = 0.25 * body['chaser_speed']
        assert spin_until(executor, lambda: any(c.v > fast for c in cmds), timeout=30.0)
        if dropout:     # odometry stops while driving: the command is zero, and stays zero
            bridge.feed = False
            assert spin_until(executor, lambda: cmds[-1].is_zero
                              and planner.last_drive.zero_reason == 'odom_timeout')
            n = len(cmds)
            assert spin_until(executor, lambda: len(cmds) >= n + 3)
            assert all(c.is_zero for c in cmds[n - 1:])
            bridge.feed = True           # odometry again: the chase goes on to capture
        assert spin_until(executor, lambda: 'CAPTURED' in [m.data for m in status],
                          timeout=60.0)
        # judged by IR-SIM: its robot came within eps of the target (which stands still once
        # CAPTURED; it moves 0.4 m/s before), and it never collided
        there = targets.last.pose.position
        near = min(math.dist(p[:2], (there.x, there.y)) for p in bridge.poses)
        assert near <= planner.params.capture_radius + 0.4 * dt + 1e-9
        assert plant.collisions == 0
        # after capture the body brakes (the hold, within the limits) down to a zero command
        assert spin_until(executor, lambda: cmds[-1].is_zero
                          and planner.last_drive.zero_reason == 'captured')
        assert plant.collisions == 0
        _all_within(cmds, limits, dt)
    finally:
        plant.close()
