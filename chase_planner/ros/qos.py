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
Quality-of-service profiles of the package's topics (docs/design.md section 5.2).

One place for every profile, so the nodes, the recorder and the tests agree. Publishers and
subscribers of one topic must be compatible: a best-effort subscriber accepts any publisher, a
transient-local subscriber needs a transient-local publisher to receive the history.
"""

from typing import Dict

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: history depth of the ``obstacles`` topic on both sides; at least the obstacle count, so a
#: late joiner receives every obstacle from the transient-local history
OBSTACLE_DEPTH = 1000


def _profile(depth: int, reliable: bool = True, latched: bool = False) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                    else DurabilityPolicy.VOLATILE),
    )


def obstacles_qos(depth: int = OBSTACLE_DEPTH) -> QoSProfile:
    """
    Return the profile of ``obstacles``: reliable, transient local, keep last ``depth``.

    :param depth: history depth, at least the number of obstacles
    :return: the profile
    """
    return _profile(max(1, int(depth)), latched=True)


#: ``target/pose`` as the emulator publishes it
TARGET_PUB_QOS = _profile(1)
#: ``target/pose`` as the planner takes it: best effort, depth 1, so any publisher fits and only
#: the latest pose counts
TARGET_SUB_QOS = _profile(1, reliable=False)
#: ``chaser/pose`` feedback as the planner takes it (same reasoning as the target)
CHASER_POSE_SUB_QOS = _profile(1, reliable=False)
#: ``chase/status``: latched, so a late joiner gets the current word
STATUS_QOS = _profile(1, latched=True)
#: ``chaser/cmd_pose``, ``chaser/path``, ``diagnostics``, ``chase/markers``
CMD_QOS = _profile(10)
PATH_QOS = _profile(10)
#: cmd_vel: reliable, volatile, depth 10 (Nav2's controller publishes it so; docs/design.md 18.5)
CMD_VEL_QOS = _profile(10)
#: odom: best effort, depth 1 (matches any publisher; only the newest counts)
ODOM_SUB_QOS = _profile(1, reliable=False)
DIAGNOSTICS_QOS = _profile(10)
MARKERS_QOS = _profile(10)
#: ``chase/obstacle_markers``: latched, so a viewer that joins late gets the obstacles at once
OBSTACLE_MARKERS_QOS = _profile(1, latched=True)
#: ``chase/distance``, every tick like the command
DISTANCE_QOS = _profile(10)

#: an OccupancyGrid topic as map_server publishes it: reliable, transient local,
#: depth 1, so the grid published before the subscriber started arrives
GRID_QOS = _profile(1, latched=True)
#: ``scan`` as the planner takes it: sensor data (best effort, keep last 5, as rclpy's
#: qos_profile_sensor_data), so any LaserScan publisher matches
SCAN_SUB_QOS = _profile(5, reliable=False)
#: ``chase/local_grid``: latched, so a viewer that joins late gets the grid at once
LOCAL_GRID_QOS = _profile(1, latched=True)
#: interception: ``target/estimate`` and ``target/predicted`` (the planner publishes them)
ESTIMATE_QOS = _profile(10)
PREDICTED_QOS = _profile(10)

#: offered profile of every topic, by relative name (for recorders and tools)
TOPIC_QOS: Dict[str, QoSProfile] = {
    'target/pose': TARGET_PUB_QOS,
    'obstacles': obstacles_qos(),
    'chaser/pose': TARGET_PUB_QOS,
    'chaser/cmd_pose': CMD_QOS,
    'chaser/path': PATH_QOS,
    'cmd_vel': CMD_VEL_QOS,
    'odom': TARGET_PUB_QOS,
    'chase/status': STATUS_QOS,
    'diagnostics': DIAGNOSTICS_QOS,
    'chase/markers': MARKERS_QOS,
    # the viewers' topics (docs/design.md section 15)
    'chase/obstacle_markers': OBSTACLE_MARKERS_QOS,
    'chase/distance': DISTANCE_QOS,
    'target/estimate': ESTIMATE_QOS,
    'target/predicted': PREDICTED_QOS,
    # the Earth: GPS fixes and the datum (docs/design.md section 11)
    'target/fix': TARGET_PUB_QOS,
    'chaser/fix': TARGET_PUB_QOS,
    'chaser/cmd_fix': CMD_QOS,
    'map/datum': STATUS_QOS,
    # the laser scanner (docs/design.md section 21): a driver's sensor data, the planner's grid
    'scan': SCAN_SUB_QOS,
    'chase/local_grid': LOCAL_GRID_QOS,
}
