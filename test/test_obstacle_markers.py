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


"""The planner's latched obstacle markers: filled and outlined, and a late joiner gets them."""

from pathlib import Path

from chase_planner.core.triangles import triangle_area
from chase_planner.ros import markers, qos
from chase_planner.ros.planner_node import PlannerNode
from geometry_msgs.msg import PolygonInstanceStamped
import numpy as np
from rclpy.node import Node
from ros_helpers import Collector, obstacle_msg, overrides, spin_until
from shapely.geometry import box, Polygon
from std_msgs.msg import Float64
from visualization_msgs.msg import Marker, MarkerArray

MAPS = Path(__file__).resolve().parent.parent / 'config' / 'maps'


def fills(arr):
    return {m.id: m for m in arr.markers if m.ns == markers.FILL_NS}


def fill_area(m):
    xy = np.array([(p.x, p.y) for p in m.points]).reshape(-1, 3, 2)
    return float(triangle_area(xy).sum())


def test_obstacle_markers_msg_fills_and_outlines():
    ring = Polygon([(0, 0), (4, 0), (4, 4), (0, 4)], [[(1, 1), (1, 3), (3, 3), (3, 1)]])
    arr = markers.obstacle_markers_msg('map', markers.Time(), [ring, box(5, 0, 6, 1)])
    assert arr.markers[0].action == Marker.DELETEALL
    f = fills(arr)
    outlines = {m.id: m for m in arr.markers if m.ns == markers.OUTLINE_NS}
    assert sorted(f) == sorted(outlines) == [0, 1]
    assert all(m.type == Marker.TRIANGLE_LIST and m.scale.x == 1.0 for m in f.values())
    assert abs(fill_area(f[0]) - 12.0) < 1e-9 and abs(fill_area(f[1]) - 1.0) < 1e-9
    assert len(outlines[0].points) == 2 * 8   # outer ring and hole, two points per edge
    assert all(m.header.frame_id == 'map' for m in arr.markers)


def test_late_joiner_gets_the_obstacle_markers_at_once(context, executor):
    planner = PlannerNode(context=context, parameter_overrides=overrides(
        map_file=str(MAPS / 'enclosure.geojson'), tick_rate=20.0))
    executor.add_node(planner)
    shown = planner._obstacle_markers
    assert spin_until(executor, lambda: shown.published == 1 and shown.idle, 10.0)
    spin_until(executor, lambda: False, 0.3)
    # joins after the one publication: only the transient-local history can deliver it
    viewer = Node('late_viewer', context=context)
    executor.add_node(viewer)
    got = Collector(viewer, MarkerArray, 'chase/obstacle_markers', qos.OBSTACLE_MARKERS_QOS)
    assert spin_until(executor, lambda: len(got) >= 1, 5.0)
    assert shown.published == 1
    f = fills(got.last)
    assert len(f) == len(planner.world.obstacles) == 1
    assert abs(fill_area(f[0]) - planner.world.obstacles[0].area) < 1e-9


def test_volatile_viewer_sees_new_obstacles_and_distance(context, executor):
    """A volatile subscriber matches the latched publisher and gets every later set."""
    planner = PlannerNode(context=context, parameter_overrides=overrides(tick_rate=50.0))
    probe = Node('probe', context=context)
    for n in (planner, probe):
        executor.add_node(n)
    got = Collector(probe, MarkerArray, 'chase/obstacle_markers', qos.MARKERS_QOS)
    dist = Collector(probe, Float64, 'chase/distance', qos.DISTANCE_QOS)
    pub = probe.create_publisher(PolygonInstanceStamped, 'obstacles', qos.obstacles_qos())
    assert spin_until(executor, lambda: pub.get_subscription_count() >= 1, 5.0)
    pub.publish(obstacle_msg(7, [(2, -1), (3, -1), (3, 1), (2, 1)]))
    assert spin_until(executor, lambda: any(len(fills(a)) == 1 for a in got), 10.0)
    arr = next(a for a in got if len(fills(a)) == 1)
    assert abs(fill_area(fills(arr)[0]) - 2.0) < 1e-9
    from chase_planner.ros.conversions import fill_pose_stamped
    from geometry_msgs.msg import PoseStamped
    target = probe.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)

    def send():
        target.publish(fill_pose_stamped(PoseStamped(), (0.0, 5.0), 0.0, 'map',
                                         probe.get_clock().now().to_msg()))
        return len(dist) >= 3
    assert spin_until(executor, send, 10.0)
    gaps = [m.data for m in dist]
    assert gaps[0] <= 5.0 + 1e-9 and all(b <= a + 1e-9 for a, b in zip(gaps, gaps[1:]))


def test_status_text_marker():
    m = markers.status_marker('map', markers.Time(), (1.0, 2.0), 'CHASING  3.20 m')
    assert m.type == Marker.TEXT_VIEW_FACING and m.text == 'CHASING  3.20 m'
    assert markers.status_marker('map', markers.Time(), None, '').action == Marker.DELETE
