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
GPS on the ROS side: NavSatFix in and out, the datum (docs/design.md section 11).

:func:`sensed_from_fix` checks a fix (status, finite, in range) and converts it into the map
frame with its covariance; :func:`fill_fix` writes a map-frame point as a fix; :class:`Datum`
holds a node's map frame (from the parameters, a geographic map or the first valid fix) and
publishes it latched on ``map/datum``; :class:`PlannerGps` is the planner's GPS side (the
``target/fix`` and ``chaser/fix`` subscriptions and the ``chaser/cmd_fix`` publisher) so the
planner node itself changes little.
"""

import math
from typing import Any, Callable, Optional, Sequence

from chase_planner.core import geo
from chase_planner.core.geo import covariance_in_map, LocalFrame, SensedTarget
from chase_planner.core.geometry import Point
from chase_planner.ros import qos
from chase_planner.ros.conversions import BadInput
from rclpy.node import Node
from sensor_msgs.msg import NavSatFix, NavSatStatus

__all__ = ['Datum', 'DATUM_TOPIC', 'fill_fix', 'PlannerGps', 'sensed_from_fix']

#: the latched topic of the datum
DATUM_TOPIC = 'map/datum'


def check_fix(msg: NavSatFix, what: str) -> None:
    """
    Raise :class:`BadInput` unless the fix is a usable position (:func:`core.geo.check_fix`).

    :raises BadInput: kind ``no_fix`` (status below STATUS_FIX), ``nonfinite`` or ``range``
        (latitude beyond +-90 or longitude beyond +-180 degrees)
    """
    try:
        geo.check_fix(msg.status.status, msg.latitude, msg.longitude, what)
    except geo.FixError as exc:
        raise BadInput(exc.kind, str(exc)) from None


def _en_covariance(msg: NavSatFix) -> Optional[Sequence[float]]:
    """Return the fix's East-North covariance (row-major 2x2, m^2), or None when unknown."""
    if msg.position_covariance_type == NavSatFix.COVARIANCE_TYPE_UNKNOWN:
        return None
    c = msg.position_covariance          # ENU, row-major 3x3
    en = (c[0], c[1], c[3], c[4])
    # a covariance the target filter can weigh: finite and positive definite; anything else
    # (zeros from a receiver that claims to know, a negative variance) counts as unknown, so
    # the filter falls back on measurement_noise
    if (not all(math.isfinite(v) for v in en) or en[0] <= 0.0 or en[3] <= 0.0
            or en[0] * en[3] - 0.25 * (en[1] + en[2]) ** 2 <= 0.0):
        return None
    return en


def sensed_from_fix(msg: NavSatFix, frame: LocalFrame, what: str = 'fix') -> SensedTarget:
    """
    Return the map-frame position of a checked fix, with its covariance in map-frame axes.

    :raises BadInput: see :func:`check_fix`; also kind ``range`` for a fix so far from the
        datum that the map frame puts it outside the core's working range
    """
    try:
        x, y = geo.fix_position(frame, msg.status.status, msg.latitude, msg.longitude, what)
    except geo.FixError as exc:
        raise BadInput(exc.kind, str(exc)) from None
    lon, lat = float(msg.longitude), float(msg.latitude)
    en = _en_covariance(msg)
    cov = covariance_in_map(frame, lon, lat, en) if en is not None else None
    return SensedTarget((x, y), cov, (lon, lat))


def fill_fix(msg: NavSatFix, frame: LocalFrame, point: Sequence[float], stamp: Any,
             frame_id: str, status: int = NavSatStatus.STATUS_FIX,
             variance: Optional[float] = None) -> NavSatFix:
    """
    Write a map-frame point into ``msg`` as a fix (altitude 0, GPS service) and return it.

    :param variance: the horizontal variance, m^2 (diagonal known), or None (unknown)
    """
    lon, lat = frame.lonlat(point)
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.status.status = int(status)
    msg.status.service = NavSatStatus.SERVICE_GPS
    msg.latitude, msg.longitude, msg.altitude = lat, lon, 0.0
    if variance is None:
        msg.position_covariance = [0.0] * 9
        msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_UNKNOWN
    else:
        v = float(variance)
        msg.position_covariance = [v, 0.0, 0.0, 0.0, v, 0.0, 0.0, 0.0, 4.0 * v]
        msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
    return msg


class Datum:
    """
    A node's map frame, once known, published latched on ``map/datum`` (a NavSatFix).

    :param node: the node
    :param frame: the frame known at start (parameters, a geographic map), or None
    :param frame_id: ``header.frame_id`` of the datum message
    :param publish: publish ``map/datum``
    """

    def __init__(self, node: Node, frame: Optional[LocalFrame], frame_id: str,
                 publish: bool = True) -> None:
        self._node = node
        self._frame_id = frame_id
        self._pub = (node.create_publisher(NavSatFix, DATUM_TOPIC, qos.STATUS_QOS) if publish
                     else None)
        self.frame: Optional[LocalFrame] = None
        if frame is not None:
            self.adopt(frame, 'set')

    def adopt(self, frame: LocalFrame, why: str) -> None:
        """Take ``frame`` as the map frame (once), announce and publish it."""
        if self.frame is not None:
            return
        self.frame = frame
        self._node.get_logger().info(
            f'datum ({why}): latitude {frame.latitude:.7f}, longitude {frame.longitude:.7f}; '
            'the map frame is East-North metres about it')
        if self._pub is not None:
            msg = fill_fix(NavSatFix(), frame, (0.0, 0.0),
                           self._node.get_clock().now().to_msg(), self._frame_id)
            msg.latitude, msg.longitude = frame.latitude, frame.longitude
            self._pub.publish(msg)

    def from_fix(self, msg: NavSatFix, what: str) -> LocalFrame:
        """Return the frame, taking a checked fix as the datum when there is none yet."""
        if self.frame is None:
            check_fix(msg, what)
            self.adopt(LocalFrame(msg.latitude, msg.longitude), f'the first valid {what}')
        return self.frame


class PlannerGps:
    """
    The planner's GPS side: ``target/fix``, ``chaser/fix`` in; ``chaser/cmd_fix`` out.

    :param node: the planner node
    :param datum: its map frame
    :param on_target: called with each good target fix (a :class:`SensedTarget`)
    :param on_bad: called with each bad target fix (the :class:`BadInput`)
    :param on_chaser: called with each good chaser fix's map-frame point (``pose_feedback``)
    :param on_bad_chaser: called with each bad chaser fix
    :param target_fix: subscribe to ``target/fix``
    :param chaser_fix: subscribe to ``chaser/fix``
    """

    def __init__(self, node: Node, datum: Datum, on_target: Callable[[SensedTarget], None],
                 on_bad: Callable[[BadInput], None], on_chaser: Callable[[Point], None],
                 on_bad_chaser: Callable[[BadInput], None], target_fix: bool,
                 chaser_fix: bool) -> None:
        self.datum = datum
        self._on_target, self._on_bad = on_target, on_bad
        self._on_chaser, self._on_bad_chaser = on_chaser, on_bad_chaser
        self._cmd = NavSatFix()
        self._cmd_pub = node.create_publisher(NavSatFix, 'chaser/cmd_fix', qos.CMD_QOS)
        if target_fix:
            node.create_subscription(NavSatFix, 'target/fix', self._target, qos.TARGET_SUB_QOS)
        if chaser_fix:
            node.create_subscription(NavSatFix, 'chaser/fix', self._chaser,
                                     qos.CHASER_POSE_SUB_QOS)

    def _target(self, msg: NavSatFix) -> None:
        try:
            self._on_target(sensed_from_fix(msg, self.datum.from_fix(msg, 'target fix'),
                                            'target fix'))
        except BadInput as exc:
            self._on_bad(exc)

    def _chaser(self, msg: NavSatFix) -> None:
        try:
            self._on_chaser(sensed_from_fix(msg, self.datum.from_fix(msg, 'chaser fix'),
                                            'chaser fix').position)
        except BadInput as exc:
            self._on_bad_chaser(exc)

    def publish_cmd(self, point: Point, stamp: Any, frame_id: str) -> None:
        """Publish the command as a fix (once the datum is known)."""
        if self.datum.frame is not None:
            self._cmd_pub.publish(fill_fix(self._cmd, self.datum.frame, point, stamp, frame_id))
