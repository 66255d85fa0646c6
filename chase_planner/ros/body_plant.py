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
Our own plant for a diff_drive or ackermann body: ``cmd_vel`` in, ``odom`` out.

The demo's stand-in for a robot base (``chase demo --kinematics``, docs/design.md section 18.7):
on its own timer, one tick apart, as a base reports its odometry, the newest ``cmd_vel``
(TwistStamped; a zero before the first) is held for the tick from the body's state, integrated
exactly (:func:`chase_planner.core.kinematics.integrate`, the motion the controller planned),
and the new state is published on ``odom`` (nav_msgs/Odometry, frame ``odom``, child
``base_link``); the planner answers each odometry message with its command (docs/design.md
section 24). An outside simulator (IR-SIM, a robot) takes this node's place on a real graph; it
is no part of the planner.
"""

from typing import Tuple

from chase_planner.core.kinematics import BodyState, Command, integrate
from chase_planner.ros import conversions as conv
from chase_planner.ros import qos
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node

__all__ = ['BodyPlantNode']


class BodyPlantNode(Node):
    """
    Every tick, hold the newest ``cmd_vel`` for the tick and publish the body's state on ``odom``.

    :param start: the body's start pose (x, y, yaw) in the odom frame.
    :param dt: the tick, s (1 / the planner's ``tick_rate``).
    :param node_name: node name.
    :param kwargs: passed to :class:`rclpy.node.Node`.
    """

    def __init__(self, start: Tuple[float, float, float], dt: float,
                 node_name: str = 'body_plant', **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        self.dt = float(dt)
        self.state = BodyState(float(start[0]), float(start[1]), float(start[2]))
        self.commands = 0
        self._cmd = Command()
        self._odom = self.create_publisher(Odometry, 'odom', qos.CMD_VEL_QOS)
        self.create_subscription(TwistStamped, 'cmd_vel', self._on_cmd, qos.CMD_VEL_QOS)
        self.create_timer(self.dt, self._step)
        self._publish()

    def _on_cmd(self, msg: TwistStamped) -> None:
        t = msg.twist
        self._cmd = Command(t.linear.x, t.angular.z, t.linear.y)
        self.commands += 1

    def _step(self) -> None:
        self.state = integrate(self.state, self._cmd, self.dt)
        self._publish()

    def _publish(self) -> None:
        s = self.state
        msg = Odometry()
        msg.header.frame_id = 'odom'
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.child_frame_id = 'base_link'
        msg.pose.pose.position.x, msg.pose.pose.position.y = s.x, s.y
        msg.pose.pose.orientation = conv.yaw_to_quaternion(s.yaw)
        msg.twist.twist.linear.x, msg.twist.twist.linear.y = s.v, s.vy
        msg.twist.twist.angular.z = s.w
        self._odom.publish(msg)
