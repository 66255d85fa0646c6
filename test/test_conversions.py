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

"""Message conversions: input checks, poses, paths, obstacle polygons and hole splitting."""

import math

from chase_planner.core import obstacles
from chase_planner.core.obstacles import ObstacleStore
from chase_planner.ros import conversions as conv
from hypothesis import given, settings, strategies as st
import pytest
from ros_helpers import obstacle_msg, pose_msg
from shapely.geometry import box, Point as SPoint, Polygon
from shapely.ops import unary_union


def test_good_pose():
    assert conv.point_from_pose(pose_msg(1.5, -2.0), 'map') == (1.5, -2.0)


@pytest.mark.parametrize('msg, kind', [
    (pose_msg(x=float('nan')), 'nonfinite'),
    (pose_msg(y=float('inf')), 'nonfinite'),
    (pose_msg(q=(0.0, 0.0, float('nan'), 1.0)), 'nonfinite'),
    (pose_msg(q=(0.0, 0.0, 0.0, 0.0)), 'quaternion'),
    (pose_msg(frame='odom'), 'frame'),
    (pose_msg(frame=''), 'frame'),
])
def test_bad_pose(msg, kind):
    with pytest.raises(conv.BadInput) as info:
        conv.point_from_pose(msg, 'map', 'target pose')
    assert info.value.kind == kind


def test_frame_message_names_both_frames():
    with pytest.raises(conv.BadInput) as info:
        conv.point_from_pose(pose_msg(frame='odom'), 'map', 'target pose')
    assert "'odom'" in str(info.value) and "'map'" in str(info.value)


def test_unnormalized_quaternion_is_accepted():
    assert conv.point_from_pose(pose_msg(q=(0.0, 0.0, 2.0, 2.0)), 'map') == (1.0, 2.0)


@given(st.floats(-math.pi + 1e-6, math.pi - 1e-6))
def test_yaw_round_trip(yaw):
    assert conv.quaternion_to_yaw(conv.yaw_to_quaternion(yaw)) == pytest.approx(yaw, abs=1e-9)


def test_heading_of_last_moving_segment():
    assert conv.heading([(0, 0), (1, 0), (1, 1), (1, 1)], 5.0) == pytest.approx(math.pi / 2)
    assert conv.heading([(2, 2), (2, 2)], 0.7) == 0.7
    assert conv.heading([(2, 2)], -0.3) == -0.3


def test_pose_stamped_and_path():
    stamp = conv.Time(sec=3, nanosec=4)
    msg = conv.pose_stamped((1.0, 2.0), math.pi / 2, 'map', stamp)
    assert (msg.pose.position.x, msg.pose.position.y) == (1.0, 2.0)
    assert conv.quaternion_to_yaw(msg.pose.orientation) == pytest.approx(math.pi / 2)
    assert msg.header.frame_id == 'map' and msg.header.stamp == stamp
    path = conv.path_msg([(0.0, 0.0), (0.0, 1.0), (1.0, 1.0)], 'map', stamp)
    assert [(p.pose.position.x, p.pose.position.y) for p in path.poses] == \
        [(0.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
    yaws = [conv.quaternion_to_yaw(p.pose.orientation) for p in path.poses]
    assert yaws == pytest.approx([math.pi / 2, 0.0, 0.0])


def test_obstacle_valid_and_removal():
    store = ObstacleStore()
    assert conv.apply_obstacle(store, obstacle_msg(7, [(0, 0), (1, 0), (1, 1)]), 'map') is None
    assert store.ids() == [7]
    assert store.polygons()[0].equals(Polygon([(0, 0), (1, 0), (1, 1)]))
    assert conv.apply_obstacle(store, obstacle_msg(7, []), 'map') is None
    assert store.ids() == [] and store.polygons() == []


@pytest.mark.parametrize('coords, word', [
    ([(0, 0), (1, 0), (float('nan'), 1)], 'finite'),
    ([(0, 0), (1, 0)], 'three'),
    ([(0, 0), (1, 0), (0, 0)], 'three'),
    ([(0, 0), (1, 1), (2, 2)], 'area'),
])
def test_obstacle_rejected_names_id(coords, word):
    with pytest.raises(conv.BadInput) as info:
        conv.apply_obstacle(ObstacleStore(), obstacle_msg(42, coords), 'map')
    assert 'obstacle 42' in str(info.value) and word in str(info.value)


def test_obstacle_in_other_frame_rejected():
    with pytest.raises(conv.BadInput) as info:
        conv.apply_obstacle(ObstacleStore(), obstacle_msg(3, [(0, 0), (1, 0), (1, 1)], 'odom'),
                            'map')
    assert info.value.kind == 'frame' and 'odom' in str(info.value)


def test_bow_tie_repaired_keeps_both_lobes():
    store = ObstacleStore()
    note = conv.apply_obstacle(store, obstacle_msg(5, [(0, 0), (2, 2), (2, 0), (0, 2)]), 'map')
    assert note and 'make_valid' in note and len(store.polygons()) == 2
    assert unary_union(store.polygons()).area == pytest.approx(2.0)


def test_store_keeps_last_valid_set():
    store = ObstacleStore()
    conv.apply_obstacle(store, obstacle_msg(1, [(0, 0), (1, 0), (1, 1), (0, 1)]), 'map')
    v = store.version
    with pytest.raises(conv.BadInput):
        conv.apply_obstacle(store, obstacle_msg(1, [(0, 0), (float('nan'), 0), (1, 1)]), 'map')
    assert store.version == v and store.ids() == [1]
    assert store.polygons()[0].equals(box(0, 0, 1, 1))
    conv.apply_obstacle(store, obstacle_msg(1, [(0, 0), (1, 0), (1, 1), (0, 1)]), 'map')
    assert store.version == v  # same polygon again: no change, no world rebuild
    conv.apply_obstacle(store, obstacle_msg(1, []), 'map')
    assert store.ids() == [] and store.version == v + 1


def test_obstacle_msg_round_trip():
    poly = Polygon([(0, 0), (3, 0), (3, 2), (0, 2)])
    msg = conv.obstacle_msg(9, poly, 'map', conv.Time())
    assert len(msg.polygon.polygon.points) == 4
    store = ObstacleStore()
    conv.apply_obstacle(store, msg, 'map')
    assert store.ids() == [9] and store.polygons()[0].equals(poly)
    assert conv.obstacle_msg(9, None, 'map', conv.Time()).polygon.polygon.points == []
    with pytest.raises(ValueError):
        conv.obstacle_msg(1, box(0, 0, 4, 4).difference(box(1, 1, 2, 2)), 'map', conv.Time())


def _holed(n_holes, seed):
    import random
    rnd = random.Random(seed)
    outer = box(0, 0, 20, 20)
    holes = []
    for _ in range(n_holes):
        x, y = rnd.uniform(1, 17), rnd.uniform(1, 17)
        w, h = rnd.uniform(0.2, 2), rnd.uniform(0.2, 2)
        holes.append(box(x, y, x + w, y + h))
    poly = outer.difference(unary_union(holes))
    return max(obstacles.polygons_of(poly), key=lambda p: p.area)


def test_split_holes_ring():
    ring = box(0, 0, 10, 10).difference(box(2, 2, 8, 8))
    pieces = obstacles.split_holes(ring)
    assert len(pieces) >= 2 and all(not p.interiors for p in pieces)
    assert unary_union(pieces).symmetric_difference(ring).area < 1e-9
    assert obstacles.union_matches(pieces, ring)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 12), st.integers(0, 10 ** 6))
def test_split_holes_union_is_exact(n_holes, seed):
    """Hole-free pieces, and their union is the polygon (symmetric difference ~ 0)."""
    poly = _holed(n_holes, seed)
    pieces = obstacles.split_holes(poly)
    assert all(not p.interiors and p.is_valid for p in pieces)
    assert unary_union(pieces).symmetric_difference(poly).area < 1e-9
    assert sum(p.area for p in pieces) == pytest.approx(poly.area, rel=1e-12)


def test_split_holes_circle_hole():
    poly = SPoint(0, 0).buffer(5.0).difference(SPoint(0.3, 0.1).buffer(1.0))
    pieces = obstacles.split_holes(poly)
    assert all(not p.interiors for p in pieces)
    assert unary_union(pieces).symmetric_difference(poly).area < 1e-9


def test_obstacle_pieces_ids_stable():
    ring = box(0, 0, 10, 10).difference(box(2, 2, 8, 8))
    features = [[box(20, 0, 21, 1)], [ring], [box(30, 0, 31, 1), box(40, 0, 41, 1)]]
    a = obstacles.obstacle_pieces(features)
    b = obstacles.obstacle_pieces(features)
    assert [i for i, _ in a] == [i for i, _ in b]
    ids = [i for i, _ in a]
    assert len(set(ids)) == len(ids)
    assert ids[:2] == [0, 1] and 2 in ids  # each feature's first piece keeps its index
    assert unary_union([p for _, p in a]).symmetric_difference(
        unary_union([g for f in features for g in f])).area < 1e-9


def test_markers_and_diagnostics():
    from diagnostic_msgs.msg import DiagnosticStatus
    arr = conv.markers_msg('map', conv.Time(), [box(0, 0, 1, 1)], (1.0, 2.0), None,
                           [(0, 0), (1, 2)], [])
    by_ns = {m.ns: m for m in arr.markers}
    assert {'obstacles', 'chaser', 'target', 'trails'} <= set(by_ns)
    assert len(by_ns['obstacles'].points) == 8  # four edges, two points each
    assert by_ns['target'].action == by_ns['target'].DELETE
    diag = conv.diagnostics_msg('n', DiagnosticStatus.WARN, 'TARGET_LOST',
                                {'a': True, 'b': 1.5, 'c': 3}, conv.Time())
    kv = {v.key: v.value for v in diag.status[0].values}
    assert kv == {'a': 'true', 'b': '1.5', 'c': '3'}
    assert diag.status[0].level == DiagnosticStatus.WARN


@pytest.mark.parametrize('frame', ['', 'm', 'map', 'mapp', 'abcde', 'x' * 9])
@pytest.mark.parametrize('n', [0, 1, 3, 4, 5, 100])
def test_obstacle_cdr_decoding_is_the_messages(frame, n):
    """The raw decoder reads what rclpy reads, whatever the string padding and point count."""
    from rclpy.serialization import deserialize_message, serialize_message
    msg = obstacle_msg(-(2 ** 40) - n, [(0.1 * k, -3.7 * k) for k in range(n)], frame)
    data = serialize_message(msg)
    oid, points = conv.obstacle_points_from_cdr(data, frame)
    want = conv.obstacle_points(deserialize_message(data, type(msg)), frame)
    assert oid == want[0] and [tuple(p) for p in points.tolist()] == want[1]
    with pytest.raises(conv.BadInput):
        conv.obstacle_points_from_cdr(data, frame + 'z')
