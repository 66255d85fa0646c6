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
The planner node's ``cmd_vel``, ``odom`` and zero command (docs/design.md section 18.5).

In-process, a fresh Context per test. The plant is our own: a test node that holds each
``cmd_vel`` for a tick (``core.kinematics.integrate``) and reports the body on ``odom``.
"""

import math
import os
from pathlib import Path as FsPath
import signal
import subprocess
import sys

from chase_planner.core.drive import odom_to_frame
from chase_planner.core.kinematics import BodyState, Command, integrate, Limits, within
from chase_planner.io.maps import load_map
from chase_planner.ros import conversions as conv
from chase_planner.ros import qos
from chase_planner.ros.planner_node import PlannerNode
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.time import Time
from ros_helpers import (Collector, make_executor, overrides, pose_msg, shutdown_executor,
                         spin_until)
from shapely.geometry import Point as ShapelyPoint
from std_msgs.msg import String

ROOT = FsPath(__file__).resolve().parent.parent
PENDULUM = ROOT / 'config' / 'maps' / 'pendulum.geojson'
#: the odom frame's pose in the map, as a robot whose odometry started elsewhere
ORIGIN = (1.0, -2.0, 0.5)
#: a quick body (the chase takes a few hundred ticks)
FAST = {'chaser_speed': 4.0, 'tick_rate': 40.0, 'max_angular_speed': 8.0,
        'max_linear_accel': 16.0, 'max_angular_accel': 32.0, 'lookahead_time': 0.5}
#: the tick of FAST, s
DT = 1.0 / FAST['tick_rate']


def _inverse(origin, x, y, yaw):
    """Return the odom-frame pose of a map pose (the inverse of ``odom_to_frame``)."""
    ox, oy, oyaw = origin
    c, s = math.cos(oyaw), math.sin(oyaw)
    dx, dy = x - ox, y - oy
    return (c * dx + s * dy, -s * dx + c * dy, yaw - oyaw)


class Plant:
    """
    A test node: our own plant, and the target.

    As a robot base: on its own timer, one tick apart, the newest ``cmd_vel`` is held for the
    tick from the body's state (exact integration, in the odom frame) and the new state published
    on ``odom`` while ``feed`` is set.
    """

    def __init__(self, context, executor, start, dt, origin=ORIGIN, stamped=True):
        self.executor, self.dt, self.origin = executor, dt, origin
        self.node = Node('plant', context=context)
        executor.add_node(self.node)
        x, y, yaw = _inverse(origin, *start)
        self.state = BodyState(x, y, yaw)
        self.cmds = []
        self.stamps = []                 # each command's header stamp, ns (0 for a Twist)
        self.feed = True
        self.node.create_subscription(TwistStamped if stamped else Twist, 'cmd_vel',
                                      self._on_cmd, qos.CMD_VEL_QOS)
        self.odom_pub = self.node.create_publisher(Odometry, 'odom', 10)
        self.target_pub = self.node.create_publisher(PoseStamped, 'target/pose',
                                                     qos.TARGET_PUB_QOS)
        self.status = Collector(self.node, String, 'chase/status', qos.STATUS_QOS)
        self.target = None
        self.node.create_timer(0.02, self._republish)
        self.node.create_timer(dt, self._step)

    def _republish(self):
        if self.target is not None:
            self.target_pub.publish(pose_msg(*self.target))

    def _on_cmd(self, msg):
        t = msg.twist if hasattr(msg, 'twist') else msg
        self.cmds.append(Command(t.linear.x, t.angular.z, t.linear.y))
        self.stamps.append(Time.from_msg(msg.header.stamp).nanoseconds
                           if hasattr(msg, 'header') else 0)

    def since(self, t0: int):
        """Return the commands stamped at or after ``t0`` (ns): published after that moment."""
        return [c for c, t in zip(self.cmds, self.stamps) if t >= t0]

    def _step(self):
        self.state = integrate(self.state, self.cmds[-1] if self.cmds else Command(), self.dt)
        if self.feed:
            self.odom_pub.publish(self.odom())

    def odom(self, frame='odom'):
        """Return the body's state as odometry stamped now."""
        s = self.state
        msg = Odometry()
        msg.header.frame_id = frame
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.child_frame_id = 'base_link'
        msg.pose.pose.position.x, msg.pose.pose.position.y = s.x, s.y
        msg.pose.pose.orientation = conv.yaw_to_quaternion(s.yaw)
        msg.twist.twist.linear.x, msg.twist.twist.angular.z = s.v, s.w
        return msg

    def map_pose(self):
        """Return the body's pose in the map frame."""
        return odom_to_frame(self.origin, self.state.x, self.state.y, self.state.yaw)

    def words(self):
        return [m.data for m in self.status]


def _planner(plant, **params):
    params.setdefault('wait_for_obstacles', False)
    node = PlannerNode(context=plant.node.context, parameter_overrides=overrides(**params))
    plant.executor.add_node(node)
    return node


def _limits(planner):
    p = planner.params
    return Limits.of(p.body, p.chaser_speed)


def _all_within(cmds, limits, dt):
    prev = Command()
    for i, c in enumerate(cmds):
        assert within(c, prev, limits, dt), (i, prev, c)
        prev = c


@pytest.mark.parametrize('kinematics', ['diff_drive', 'ackermann'])
def test_every_command_within_the_limits_with_odometry(context, executor, kinematics):
    """Pendulum map, odometry from our plant: each cmd_vel keeps every limit, no collision."""
    scenario = load_map(PENDULUM).scenario
    # the body does not start where the planner believes: only odometry tells it where it is
    start = (scenario.chaser[0] + 0.5, scenario.chaser[1], 0.3)
    plant = Plant(context, executor, start, DT)
    extra = {'allow_reverse': True} if kinematics == 'ackermann' else {}
    planner = _planner(plant, map_file=str(PENDULUM), kinematics=kinematics, odom_feedback=True,
                       odom_origin=list(ORIGIN), odom_timeout=10.0, **FAST, **extra)
    plant.target = scenario.target
    raw = load_map(PENDULUM).polygons()
    path = []

    def step():
        path.append(plant.map_pose())
        if kinematics == 'diff_drive':
            return 'CAPTURED' in plant.words()
        return len(plant.cmds) >= 150

    assert spin_until(executor, step, timeout=60.0)
    limits, dt = _limits(planner), DT
    _all_within(plant.cmds, limits, dt)
    assert any(abs(c.v) > 0.5 for c in plant.cmds)       # it did drive
    assert all(c.vy == 0.0 for c in plant.cmds)
    assert not any(poly.contains(ShapelyPoint(x, y)) for x, y, _ in path for poly in raw)
    assert planner.counts['rejected_odom_frame'] == 0
    if kinematics == 'diff_drive':
        # the body itself, as odometry reports it, is within eps: the planner used odometry
        x, y, _ = plant.map_pose()
        assert math.dist((x, y), scenario.target) <= planner.params.capture_radius + 1e-9
        # after capture the command brakes (within the limits) to zero and stays zero
        n = len(plant.cmds)
        assert spin_until(executor, lambda: len(plant.cmds) >= n + 25)
        _all_within(plant.cmds, limits, dt)
        assert plant.cmds[-1].is_zero and planner.last_drive.zero_reason == 'captured'
        first = next(i for i in range(n, len(plant.cmds)) if plant.cmds[i].is_zero)
        assert all(c.is_zero for c in plant.cmds[first:])


def test_without_feedback_a_body_integrates_its_own_commands(context, executor):
    plant = Plant(context, executor, (0.0, 0.0, 0.0), DT, origin=(0.0, 0.0, 0.0),
                  stamped=False)
    planner = _planner(plant, kinematics='diff_drive', cmd_vel_stamped=False, **FAST)
    plant.target = (6.0, 3.0)
    assert spin_until(executor, lambda: len(plant.cmds) >= 30)
    types = dict(plant.node.get_topic_names_and_types())
    assert types['/cmd_vel'] == ['geometry_msgs/msg/Twist']      # cmd_vel_stamped false
    executor.remove_node(planner)      # no more ticks; the plant gets the commands in flight

    def integrated():
        state = BodyState(0.0, 0.0, 0.0)
        for c in plant.cmds:
            state = integrate(state, c, DT)
        return state

    def same():
        a, b = planner.drive.state, integrated()
        return math.dist(a.position, b.position) < 1e-9 and abs(a.yaw - b.yaw) < 1e-9

    # the planner's belief is the integration of every command it published (no odometry)
    assert spin_until(executor, same)
    assert math.dist(integrated().position, (0.0, 0.0)) > 0.2
    planner.destroy_node()


def test_cmd_vel_stamped_by_default_and_holonomic_velocity_is_the_step(context, executor):
    """A holonomic body without a heading: x, y velocity in the map's axes, step / dt."""
    probe = Node('probe', context=context)
    executor.add_node(probe)
    vel = Collector(probe, TwistStamped, 'cmd_vel', qos.CMD_VEL_QOS)
    cmd = Collector(probe, PoseStamped, 'chaser/cmd_pose', qos.CMD_QOS)
    target = probe.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
    probe.create_timer(0.02, lambda: target.publish(pose_msg(8.0, 6.0)))
    planner = PlannerNode(context=context, parameter_overrides=overrides(
        wait_for_obstacles=False, tick_rate=50.0, chaser_speed=5.0))
    executor.add_node(planner)
    assert spin_until(executor, lambda: len(cmd) >= 20 and len(vel) >= 20)
    rate = planner.params.tick_rate
    poses = {(m.header.stamp.sec, m.header.stamp.nanosec): (m.pose.position.x,
                                                            m.pose.position.y) for m in cmd}
    stamps = [(m.header.stamp.sec, m.header.stamp.nanosec) for m in cmd]
    checked = 0
    for m in vel:
        key = (m.header.stamp.sec, m.header.stamp.nanosec)
        if key not in poses or stamps.index(key) == 0:
            continue
        before = poses[stamps[stamps.index(key) - 1]]
        now = poses[key]
        assert m.header.frame_id == 'map'
        assert m.twist.linear.x == pytest.approx((now[0] - before[0]) * rate, abs=1e-9)
        assert m.twist.linear.y == pytest.approx((now[1] - before[1]) * rate, abs=1e-9)
        assert m.twist.angular.z == 0.0
        checked += 1
    assert checked >= 10
    moving = [m for m in vel if m.twist.linear.x != 0.0]
    assert moving and all(math.hypot(m.twist.linear.x, m.twist.linear.y) <= 5.0 + 1e-9
                          for m in moving)
    assert math.hypot(moving[-1].twist.linear.x, moving[-1].twist.linear.y) == pytest.approx(
        5.0, abs=1e-9)


def test_holonomic_velocity_in_the_body_frame_of_the_odometry_heading(context, executor):
    plant = Plant(context, executor, (0.0, 0.0, math.pi / 2), 0.02, origin=(0.0, 0.0, 0.0))
    plant.feed = False
    vel = Collector(plant.node, TwistStamped, 'cmd_vel', qos.CMD_VEL_QOS)
    planner = _planner(plant, tick_rate=50.0, chaser_speed=5.0, odom_feedback=True,
                       odom_timeout=30.0)
    plant.target = (8.0, 0.0)           # along the map's x: the body's right (-y)
    assert spin_until(executor, lambda: planner.counts['ticks'] == 0 and len(vel) >= 2)
    assert all(m.twist.linear.x == 0.0 and m.twist.linear.y == 0.0 for m in vel)
    assert planner.last_drive.zero_reason == 'no_odom'
    plant.odom_pub.publish(plant.odom())
    assert spin_until(executor, lambda: any(m.twist.linear.y < 0.0 for m in vel))
    m = next(m for m in vel if m.twist.linear.y < 0.0)
    assert m.header.frame_id == 'base_link'
    assert m.twist.linear.x == pytest.approx(0.0, abs=1e-9)
    assert m.twist.linear.y == pytest.approx(-5.0, abs=1e-9)


def test_zero_command_after_an_odometry_dropout(context, executor):
    plant = Plant(context, executor, (0.0, 0.0, 0.0), DT)
    diags = Collector(plant.node, DiagnosticArray, 'diagnostics', qos.DIAGNOSTICS_QOS)
    planner = _planner(plant, kinematics='diff_drive', odom_feedback=True,
                       odom_origin=list(ORIGIN), odom_timeout=0.3, **FAST)
    plant.target = (8.0, 0.0)
    assert spin_until(executor, lambda: any(c.v > 0.0 for c in plant.cmds))
    plant.feed = False
    assert spin_until(executor, lambda: planner.last_drive is not None
                      and planner.last_drive.zero_reason == 'odom_timeout'
                      and plant.cmds[-1].is_zero)
    n = len(plant.cmds)
    assert spin_until(executor, lambda: len(plant.cmds) >= n + 3)
    assert all(c.is_zero for c in plant.cmds[n - 1:])      # zero for as long as it lasts

    def said():
        for m in diags:
            values = {kv.key: kv.value for kv in m.status[0].values}
            if values.get('cmd_vel_zero_reason') == 'odom_timeout':
                return m.status[0].level == b'\x01' and int(values['zero_commands']) > 0
        return False

    assert spin_until(executor, said)
    plant.feed = True
    plant.odom_pub.publish(plant.odom())
    assert spin_until(executor, lambda: plant.cmds[-1].v > 0.0)
    assert planner.last_drive.zero_reason == ''


def _bad(kind, plant):
    msg = plant.odom()
    if kind == 'nonfinite':
        msg.pose.pose.position.x = float('nan')
    elif kind == 'quaternion':
        o = msg.pose.pose.orientation
        o.x = o.y = o.z = o.w = 0.0
    elif kind == 'frame':
        msg.header.frame_id = 'elsewhere'
    else:
        future = plant.node.get_clock().now().nanoseconds + 60 * 10**9
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(future, 10**9)
    return msg


@pytest.mark.parametrize('kind', ['nonfinite', 'quaternion', 'frame', 'future'])
def test_bad_odometry_dropped_counted_and_zero(context, executor, kind):
    plant = Plant(context, executor, (0.0, 0.0, 0.0), DT)
    planner = _planner(plant, kinematics='diff_drive', odom_feedback=True,
                       odom_origin=list(ORIGIN), odom_timeout=30.0, **FAST)
    plant.target = (8.0, 0.0)
    assert spin_until(executor, lambda: any(c.v > 0.0 for c in plant.cmds))
    plant.feed = False
    before = planner.drive.state
    plant.odom_pub.publish(_bad(kind, plant))
    assert spin_until(executor, lambda: planner.counts[f'rejected_odom_{kind}'] == 1)
    assert sum(v for k, v in planner.counts.items() if k.startswith('rejected_odom_')) == 1
    # commands published before the bad message may still be on their way: those after it
    t0 = planner.get_clock().now().nanoseconds
    assert spin_until(executor, lambda: len(plant.since(t0)) >= 2)
    assert all(c.is_zero for c in plant.since(t0))
    assert planner.last_drive.zero_reason == 'bad_odom'
    s = planner.drive.state          # the bad pose was not taken
    assert math.isfinite(s.x) and math.dist(s.position, before.position) < 1.0
    plant.feed = True
    plant.odom_pub.publish(plant.odom())
    assert spin_until(executor, lambda: plant.cmds[-1].v > 0.0)


def test_zero_command_at_shutdown(context, executor):
    plant = Plant(context, executor, (0.0, 0.0, 0.0), DT)
    planner = _planner(plant, kinematics='diff_drive', odom_feedback=True,
                       odom_origin=list(ORIGIN), odom_timeout=30.0, **FAST)
    plant.target = (8.0, 0.0)
    assert spin_until(executor, lambda: plant.cmds and plant.cmds[-1].v > 0.5)
    executor.remove_node(planner)        # no more ticks: only the stop action publishes
    t0 = planner.get_clock().now().nanoseconds   # commands before may still be on their way
    assert planner.hold_at_stop()
    assert spin_until(executor, lambda: plant.since(t0))
    assert plant.since(t0) == [Command()]
    assert planner.last_drive.zero_reason == 'shutdown'
    planner.destroy_node()


def test_limits_refused_at_run_time_and_taken_when_valid(context, executor):
    plant = Plant(context, executor, (0.0, 0.0, 0.0), DT)
    planner = _planner(plant, kinematics='diff_drive', **FAST)
    for name, value in (('max_linear_accel', -1.0), ('max_angular_speed', 0.0),
                        ('max_steering_angle', 2.0), ('wheelbase', 0.0)):
        assert not planner.set_parameters([Parameter(name, value=value)])[0].successful, name
    assert planner.drive.limits.max_linear_accel == FAST['max_linear_accel']
    assert planner.set_parameters([Parameter('max_linear_accel', value=1.0)])[0].successful
    assert planner.drive.limits.max_linear_accel == 1.0
    plant.target = (8.0, 0.0)
    assert spin_until(executor, lambda: len(plant.cmds) >= 10)
    _all_within(plant.cmds, _limits(planner), DT)
    assert planner.drive.controller.limits.max_linear_accel == 1.0


@pytest.mark.parametrize('arg', ['max_angular_speed:=-1.0', 'max_linear_accel:=0.0'])
def test_limits_out_of_range_at_start_exit_2(arg):
    env = dict(os.environ)
    env['PYTHONPATH'] = str(ROOT) + os.pathsep + env.get('PYTHONPATH', '')
    proc = subprocess.run([sys.executable, '-m', 'chase_planner.ros.planner_node',
                           '--ros-args', '-p', arg], capture_output=True, text=True,
                          timeout=60, env=env, cwd=ROOT, stdin=subprocess.DEVNULL)
    assert proc.returncode == 2
    assert 'Traceback' not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if arg.split(':=')[0] in ln]
    assert len(lines) == 1 and 'must be in (0, ' in lines[0]


def test_sigint_of_a_planner_process_ends_with_a_zero_command(host_context):
    """The planner as ``ros2 run`` starts it (its console script), stopped by SIGINT driving."""
    executor = make_executor(host_context)
    probe = Node('probe', context=host_context)
    executor.add_node(probe)
    vel = Collector(probe, TwistStamped, 'cmd_vel', qos.CMD_VEL_QOS)
    target = probe.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
    probe.create_timer(0.02, lambda: target.publish(pose_msg(20.0, 0.0)))
    script = os.path.join(os.path.dirname(sys.executable), 'planner')
    proc = subprocess.Popen([script, '--ros-args', '-p', 'kinematics:=diff_drive', '-p',
                             'tick_rate:=20.0', '-p', 'wait_for_obstacles:=false'],
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        assert spin_until(executor, lambda: any(m.twist.linear.x > 0.2 for m in vel),
                          timeout=60.0)
        proc.send_signal(signal.SIGINT)
        assert spin_until(executor, lambda: proc.poll() is not None, timeout=30.0)
        # the zero was acknowledged before the process ended (reliable, waited for)
        last = vel.msgs[-1].twist
        assert (last.linear.x, last.linear.y, last.angular.z) == (0.0, 0.0, 0.0)
        assert vel.msgs[-2].twist.linear.x > 0.0       # it was driving up to the signal
        out = proc.communicate(timeout=15)[0]
        assert proc.returncode == 0 and 'Traceback' not in out
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=15)
        shutdown_executor(executor)


def test_each_odometry_message_gets_its_own_command_at_once(context, executor):
    """
    docs/design.md section 24: the command follows each odometry message, not the next tick.

    The tick is slow (1 Hz); odometry comes one message at a time, the next only once the
    planner has taken the last and its command has arrived. Exactly one command is stamped
    between one odometry message and the next, and it turns with that message's heading: on the
    spot when it faces away from the path, along the path when it faces it, alternately, from
    the same plan.
    """
    probe = Node('probe', context=context)
    executor.add_node(probe)
    vel = Collector(probe, TwistStamped, 'cmd_vel', qos.CMD_VEL_QOS)
    odom_pub = probe.create_publisher(Odometry, 'odom', 10)
    target = probe.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
    probe.create_timer(0.05, lambda: target.publish(pose_msg(8.0, 0.0)))
    planner = PlannerNode(context=context, parameter_overrides=overrides(
        wait_for_obstacles=False, kinematics='diff_drive', odom_feedback=True, tick_rate=1.0,
        odom_timeout=30.0))
    executor.add_node(planner)

    def odom(yaw):
        msg = Odometry()
        msg.header.frame_id = 'odom'
        msg.header.stamp = probe.get_clock().now().to_msg()
        msg.pose.pose.orientation = conv.yaw_to_quaternion(yaw)
        odom_pub.publish(msg)
        return Time.from_msg(msg.header.stamp).nanoseconds

    def ns(m):
        return Time.from_msg(m.header.stamp).nanoseconds

    def planned():
        odom(0.0)
        return planner.last_result is not None and planner.last_result.target is not None

    assert spin_until(executor, planned, timeout=20.0)
    sent, modes = [], []
    for k in range(6):
        sent.append(odom(math.pi if k % 2 else 0.0))
        # the planner took this message, and its newest command has come
        assert spin_until(executor, lambda: planner.odom_stamp is not None
                          and planner.odom_stamp.nanoseconds == sent[-1] and vel.msgs
                          and ns(vel.msgs[-1]) * 1e-9 == planner.drive.last_time)
        modes.append(planner.last_drive.mode)
        assert planner.last_drive.command.w == vel.msgs[-1].twist.angular.z
    after = [ns(m) for m in vel.msgs if ns(m) >= sent[0]]
    bounds = sent + [after[-1] + 1]
    for a, b in zip(bounds, bounds[1:]):
        assert sum(1 for t in after if a <= t < b) == 1     # one command for each message
    assert modes == ['track', 'rotate'] * 3
