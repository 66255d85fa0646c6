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
A fleet of diff_drive or ackermann chasers (docs/design.md section 18.8).

The fleet node gives every chaser the one body of its parameters: each publishes
``chaser_<k>/cmd_vel`` within every limit after its previous command, and a chaser whose body
lags its trail does not plan (the core's ``wait``).
"""

import math

from chase_planner.core.fleet import Fleet
from chase_planner.core.kinematics import Command, Limits, within
from chase_planner.core.params import PlannerConfig
from chase_planner.core.world import World
from chase_planner.ros import qos
from chase_planner.ros.fleet_node import FleetNode
from geometry_msgs.msg import Twist, TwistStamped
import pytest
from rclpy.node import Node
from ros_helpers import Collector, overrides, spin_until


def test_a_waiting_chaser_does_not_plan_and_keeps_its_last_tick():
    """Fleet.tick(wait=...): the waiting chaser's result is its last; the others plan."""
    fleet = Fleet(World([]), PlannerConfig(chaser_step=0.5), [(0.0, 0.0), (0.0, 5.0)])
    first = fleet.tick([(10.0, 0.0), (10.0, 5.0)])
    again = fleet.tick([(10.0, 0.0), (10.0, 5.0)], wait=[True, False])
    assert again.results[0] is first.results[0]
    assert fleet.positions[0] == first.results[0].position
    assert fleet.positions[1][0] == pytest.approx(1.0)


@pytest.mark.parametrize('kinematics, stamped', [('diff_drive', True), ('ackermann', False)])
def test_every_chaser_of_the_fleet_drives_its_body_within_the_limits(
        context, executor, kinematics, stamped):
    """Two chasers of one body: every cmd_vel within the limits; diff_drive captures."""
    rate, speed = 40.0, 2.0
    fleet = FleetNode(context=context, parameter_overrides=overrides(
        chasers=2, targets=2, tick_rate=rate, chaser_speed=speed, motion='static',
        chaser_starts=[0.0, 0.0, 0.0, 3.0], target_starts=[3.0, 0.5, 3.0, 3.5],
        bounds=[-10.0, -10.0, 20.0, 20.0], map_file='config/maps/open_field.geojson',
        kinematics=kinematics, allow_reverse=True, cmd_vel_stamped=stamped))
    probe = Node('probe', context=context)
    kind = TwistStamped if stamped else Twist
    vels = [Collector(probe, kind, f'chaser_{k}/cmd_vel', qos.CMD_VEL_QOS) for k in (0, 1)]
    executor.add_node(fleet)
    executor.add_node(probe)
    assert spin_until(executor, lambda: fleet.statuses == ['CAPTURED', 'CAPTURED'],
                      timeout=30.0), fleet.statuses
    lim = Limits.of(fleet.params.body, speed)
    for got in vels:
        prev = Command()
        cmds = [m.twist if stamped else m for m in got.msgs]
        for t in cmds:
            cmd = Command(t.linear.x, t.angular.z, t.linear.y)
            assert within(cmd, prev, lim, 1.0 / rate), (prev, cmd)
            prev = cmd
        assert max(t.linear.x for t in cmds) > 0.5 * speed
    # the bodies, not only their planned points, reached the targets
    for d, target in zip(fleet._drives, [(3.0, 0.5), (3.0, 3.5)]):
        assert d.state.position == pytest.approx(target, abs=fleet.params.capture_radius + 1e-9)
    # and at shutdown (no more ticks) every chaser's last command is a zero
    executor.remove_node(fleet)
    fleet.stop_bodies()

    def last_zero(v):
        t = v.msgs[-1].twist if stamped else v.msgs[-1]
        return (t.linear.x, t.linear.y, t.angular.z) == (0.0, 0.0, 0.0)
    assert spin_until(executor, lambda: all(last_zero(v) for v in vels))


def test_fleet_bodies_take_their_odometry(context, executor):
    """
    docs/design.md section 24: ``odom_feedback`` gives each chaser ``chaser_<k>/odom``.

    Chaser 0's base starts 0.3 m and 0.4 rad away from where the fleet believes and reports its
    odometry (a plant on its own timer): the base itself ends within eps of a target. Chaser 1
    has no odometry: its command is zero (``no_odom``) throughout.
    """
    from chase_planner.core.kinematics import BodyState, integrate
    from chase_planner.ros import conversions as conv
    from nav_msgs.msg import Odometry

    rate, speed = 40.0, 4.0
    fleet = FleetNode(context=context, parameter_overrides=overrides(
        chasers=2, targets=2, tick_rate=rate, chaser_speed=speed, motion='static',
        chaser_starts=[0.0, 0.0, 0.0, 3.0], target_starts=[3.0, 0.5, 3.0, 3.5],
        bounds=[-10.0, -10.0, 20.0, 20.0], map_file='config/maps/open_field.geojson',
        kinematics='diff_drive', odom_feedback=True, odom_timeout=5.0, max_linear_accel=16.0,
        max_angular_speed=8.0, max_angular_accel=32.0))
    probe = Node('probe', context=context)
    vels = [Collector(probe, TwistStamped, f'chaser_{k}/cmd_vel', qos.CMD_VEL_QOS)
            for k in (0, 1)]
    odom = probe.create_publisher(Odometry, 'chaser_0/odom', 10)
    body = [BodyState(0.0, 0.3, 0.4)]

    def step():
        last = vels[0].msgs[-1].twist if vels[0].msgs else None
        cmd = Command() if last is None else Command(last.linear.x, last.angular.z)
        body[0] = integrate(body[0], cmd, 1.0 / rate)
        msg = Odometry()
        msg.header.frame_id = 'odom'
        msg.header.stamp = probe.get_clock().now().to_msg()
        msg.pose.pose.position.x, msg.pose.pose.position.y = body[0].x, body[0].y
        msg.pose.pose.orientation = conv.yaw_to_quaternion(body[0].yaw)
        odom.publish(msg)

    probe.create_timer(1.0 / rate, step)
    executor.add_node(fleet)
    executor.add_node(probe)
    assert spin_until(executor, lambda: fleet.statuses[0] == 'CAPTURED', timeout=30.0), \
        fleet.statuses
    # the base itself, as its odometry says, reached a target (its own, or chaser 1's once its
    # point captured its own first): the fleet drove it by odometry; it brakes meanwhile
    near = min(math.dist(body[0].position, t) for t in [(3.0, 0.5), (3.0, 3.5)])
    assert near <= fleet.params.capture_radius + 0.1
    lim = Limits.of(fleet.params.body, speed)
    prev = Command()
    for m in vels[0].msgs:
        cmd = Command(m.twist.linear.x, m.twist.angular.z)
        if not cmd.is_zero:          # the literal zero before the first odometry may jump
            assert within(cmd, prev, lim, 1.0 / rate), (prev, cmd)
        prev = cmd
    assert max(m.twist.linear.x for m in vels[0].msgs) > 0.5 * speed
    # no odometry for chaser 1: a zero command every tick, and why
    assert vels[1].msgs and all(m.twist.linear.x == 0.0 and m.twist.angular.z == 0.0
                                for m in vels[1].msgs)
    assert fleet.zero_reasons[1] == 'no_odom'
    assert fleet.statuses[1] != 'CAPTURED'


def test_a_holonomic_fleet_refuses_odometry():
    from chase_planner.core.params import FleetParams, ParamError
    with pytest.raises(ParamError, match="'odom_feedback' = True: the fleet takes odometry for "
                       'diff_drive or ackermann'):
        FleetParams(odom_feedback=True)
    assert FleetParams(odom_feedback=True, kinematics='diff_drive').odom_feedback
