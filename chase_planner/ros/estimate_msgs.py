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
Messages of the target filter (docs/design.md section 13): estimate and predicted track.

``target/estimate`` is a nav_msgs/Odometry in ``frame_id`` (child frame ``target``): the
estimated position with its covariance (x, y; z and the rotations unknown: a large variance),
heading along the estimated velocity, and the velocity (linear x, y in the map frame, as the
filter estimates it) with its covariance. ``target/predicted`` is a nav_msgs/Path of the
constant-velocity prediction from now to the intercept horizon, one pose per
:data:`PREDICTED_STEP` seconds.
"""

import math
from typing import Optional

from builtin_interfaces.msg import Time
from chase_planner.core.estimate import Estimate
from chase_planner.ros import conversions as conv
from nav_msgs.msg import Odometry, Path

__all__ = ['odometry_msg', 'predicted_path_msg', 'PREDICTED_STEP', 'UNKNOWN_VARIANCE']

#: the time between poses of ``target/predicted``, s
PREDICTED_STEP = 0.5
#: the most poses of ``target/predicted``
PREDICTED_POSES = 200
#: variance given to what the filter does not estimate (z, roll, pitch, yaw, their rates)
UNKNOWN_VARIANCE = 1e6


def odometry_msg(est: Estimate, frame_id: str, stamp: Time, child_frame: str = 'target'
                 ) -> Odometry:
    """
    Return the estimate as an Odometry: pose and twist with their 6x6 covariances.

    :param est: the filter's estimate at the time of ``stamp``
    :param frame_id: the map frame
    :param stamp: time stamp
    :param child_frame: the child frame id
    """
    msg = Odometry()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.child_frame_id = child_frame
    vx, vy = est.velocity
    yaw = math.atan2(vy, vx) if (vx or vy) else 0.0
    msg.pose.pose = conv.pose(est.position, yaw)
    msg.twist.twist.linear.x = float(vx)
    msg.twist.twist.linear.y = float(vy)
    msg.pose.covariance = _six(est.position_cov)
    msg.twist.covariance = _six(est.velocity_cov)
    return msg


def _six(c2) -> list:
    out = [0.0] * 36
    for k in (2, 3, 4, 5):
        out[7 * k] = UNKNOWN_VARIANCE
    out[0], out[1], out[6], out[7] = c2[0][0], c2[0][1], c2[1][0], c2[1][1]
    return [float(v) for v in out]


def predicted_path_msg(est: Estimate, horizon: float, frame_id: str, stamp: Time,
                       step: Optional[float] = None) -> Path:
    """
    Return the predicted track over ``horizon`` seconds as a Path (at least the position now).

    :param est: the estimate now
    :param horizon: how far ahead, s
    :param frame_id: the map frame
    :param stamp: time stamp of the path and its poses
    :param step: time between poses, s (default :data:`PREDICTED_STEP`, fewer than
        :data:`PREDICTED_POSES` poses)
    """
    dt = step or max(PREDICTED_STEP, horizon / PREDICTED_POSES)
    n = int(horizon / dt) if dt > 0 else 0
    points = [est.predicted(k * dt) for k in range(n + 1)]
    if n * dt < horizon:
        points.append(est.predicted(horizon))
    vx, vy = est.velocity
    return conv.path_msg(points, frame_id, stamp, math.atan2(vy, vx) if (vx or vy) else 0.0)
