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

"""The same polygon gets the same verdict from a map file, the obstacles topic and a bag."""

import json
import math

from chase_planner.core.obstacles import MAX_PIECES, MAX_VERTICES, ObstacleError, ObstacleStore
from chase_planner.errors import MapError
from chase_planner.io.bag import BagWriter
from chase_planner.io.maps import load_map
from chase_planner.io.run import load_run, obstacle_polygons
from chase_planner.ros import conversions as conv
import pytest
from rclpy.serialization import serialize_message
from ros_helpers import obstacle_msg, pose_msg
from shapely.geometry import Polygon
from shapely.ops import unary_union

NAN, INF = math.nan, math.inf


def star(p: int, q: int):
    """Return the star polygon {p/q}: a ring that crosses itself p * (q - 1) times."""
    return [(math.cos(2 * math.pi * q * m / p), math.sin(2 * math.pi * q * m / p))
            for m in range(p)]


STAR = star(41, 20)      # make_valid cuts it into 410 pieces
assert MAX_PIECES < 410
N = MAX_VERTICES + 1
MANY = [(math.cos(2 * math.pi * k / N), math.sin(2 * math.pi * k / N))
        for k in range(MAX_VERTICES + 1)]

#: outline -> (verdict, detail): rejected with the reason's words, or the parts kept
CASES = [
    ([(0, 0), (2, 0), (2, 2), (0, 2)], ('ok', 1)),
    ([(0, 0), (2, 0), (NAN, 2), (0, 2)], ('rejected', 'non-finite coordinate')),
    ([(0, 0), (2, 0), (2, INF), (0, 2)], ('rejected', 'non-finite coordinate')),
    ([(0, 0), (2, 0)], ('rejected', 'fewer than three distinct vertices')),
    ([(0, 0), (2, 0), (0, 0)], ('rejected', 'fewer than three distinct vertices')),
    ([(0, 0), (2, 2), (2, 2), (0, 0)], ('rejected', 'fewer than three distinct vertices')),
    ([(0, 0), (1, 1), (2, 2)], ('rejected', 'make_valid leaves no area')),
    ([(0, 0), (2, 2), (2, 0), (0, 2)], ('repaired', 2)),
    ([(0, 0), (4, 0), (4, 4), (0, 4), (0, 0)], ('ok', 1)),
    (star(31, 15), ('repaired', 218)),
    (STAR, ('rejected', f'more than {MAX_PIECES}')),
    (MANY, ('rejected', f'more than the {MAX_VERTICES}')),
]
IDS = ['square', 'nan', 'inf', 'two', 'two-closed', 'duplicates', 'collinear', 'bow-tie',
       'closed', 'star-218', 'star-410', 'too-many-vertices']


def reason(exc: Exception) -> str:
    return str(exc).split(' rejected: ', 1)[1]


def via_map(tmp_path, outline):
    ring = [list(p) for p in outline]
    doc = {'type': 'FeatureCollection', 'features': [{
        'type': 'Feature', 'properties': {'id': 7},
        'geometry': {'type': 'Polygon', 'coordinates': [ring]}}]}
    path = tmp_path / 'one.geojson'
    # GeoJSON has no NaN: written as the JSON extensions Python reads back (NaN, Infinity)
    path.write_text(json.dumps(doc))
    try:
        f = load_map(path).features[0]
    except MapError as exc:
        return 'rejected', reason(exc)
    return ('repaired' if f.repaired else 'ok'), f.polygons


def via_topic(outline):
    store = ObstacleStore()
    try:
        note = conv.apply_obstacle(store, obstacle_msg(7, outline), 'map')
    except conv.BadInput as exc:
        assert store.version == 0            # the set is unchanged
        return 'rejected', reason(exc)
    return ('repaired' if note else 'ok'), tuple(store.polygons())


def via_bag(tmp_path, outline):
    """Record a valid obstacle 7, then this outline for it; read the run back."""
    with BagWriter(tmp_path / 'bag') as w:
        obstacles = w.add_topic('/obstacles', 'geometry_msgs/msg/PolygonInstanceStamped')
        cmd = w.add_topic('/chaser/cmd_pose', 'geometry_msgs/msg/PoseStamped')
        w.write(cmd, 1, serialize_message(pose_msg(0.0, 0.0)))
        w.write(obstacles, 2, serialize_message(obstacle_msg(7, [(9, 9), (10, 9), (10, 10)])))
        w.write(obstacles, 3, serialize_message(obstacle_msg(7, outline)))
    polys = obstacle_polygons(load_run(tmp_path / 'bag'))
    if len(polys) == 1 and polys[0].equals(Polygon([(9, 9), (10, 9), (10, 10)])):
        return 'rejected', None            # the last valid set is kept
    return ('repaired' if len(polys) > 1 else 'ok'), tuple(polys)


def via_store(outline):
    store = ObstacleStore()
    try:
        note = store.apply(7, outline)
    except ObstacleError as exc:
        return 'rejected', reason(exc)
    return ('repaired' if note else 'ok'), tuple(store.polygons())


@pytest.mark.parametrize('outline, expected', CASES, ids=IDS)
def test_map_topic_and_store_agree(tmp_path, outline, expected):
    results = {'map': via_map(tmp_path, outline), 'topic': via_topic(outline),
               'store': via_store(outline), 'bag': via_bag(tmp_path, outline)}
    kinds = {k: v[0] for k, v in results.items()}
    assert set(kinds.values()) == {expected[0]}, kinds
    if expected[0] == 'rejected':
        reasons = {v[1] for k, v in results.items() if k != 'bag'}
        assert len(reasons) == 1, results            # word for word the same reason
        assert expected[1] in reasons.pop()
    else:
        for name, (_, polys) in results.items():
            assert len(polys) == expected[1], name
        areas = [unary_union(list(v[1])).area for v in results.values()]
        # messages carry float32 vertices (geometry_msgs/Point32), files float64
        assert areas == pytest.approx([areas[0]] * len(areas), rel=1e-6)
