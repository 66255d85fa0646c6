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

"""A map's scenario member gives the nodes' default start and bounds; explicit values win."""

import json

from chase_planner.core.params import target_defaults
from chase_planner.core.target import bounds_around
from chase_planner.ros.planner_node import PlannerNode
from chase_planner.ros.target_emulator_node import TargetEmulatorNode
import pytest
import ros_helpers as rh
from shapely.geometry import box, mapping

WALL = box(40.0, 40.0, 60.0, 42.0)


def write_map(tmp_path, scenario=None, polygons=(WALL,)):
    doc = {'type': 'FeatureCollection', 'features': [
        {'type': 'Feature', 'properties': {'id': i}, 'geometry': mapping(p)}
        for i, p in enumerate(polygons)]}
    if scenario is not None:
        doc['scenario'] = scenario
    path = tmp_path / 'map.geojson'
    path.write_text(json.dumps(doc))
    return str(path)


SCENARIO = {'chaser': [5.0, 90.0], 'target': [95.0, 95.0], 'bounds': [0, 0, 100, 100]}


def make(cls, context, **params):
    node = cls(context=context, parameter_overrides=rh.overrides(**params))
    return node


def test_emulator_takes_start_and_bounds_from_the_scenario(context, tmp_path):
    node = make(TargetEmulatorNode, context, map_file=write_map(tmp_path, SCENARIO))
    try:
        assert node.params.start == (95.0, 95.0) and node.position == (95.0, 95.0)
        assert node.params.bounds == (0.0, 0.0, 100.0, 100.0)
        assert node.motion.bounds == (0.0, 0.0, 100.0, 100.0)
        # what `ros2 param get` shows is what the node uses
        assert node.get_parameter('start_x').value == 95.0
        assert list(node.get_parameter('bounds').value) == [0.0, 0.0, 100.0, 100.0]
    finally:
        node.destroy_node()


def test_planner_takes_its_start_from_the_scenario(context, tmp_path):
    node = make(PlannerNode, context, map_file=write_map(tmp_path, SCENARIO))
    try:
        assert node.params.start == (5.0, 90.0) and node.pursuer.position == (5.0, 90.0)
        assert node.get_parameter('start_y').value == 90.0
    finally:
        node.destroy_node()


def test_explicit_parameters_win_over_the_scenario(context, tmp_path):
    path = write_map(tmp_path, SCENARIO)
    emulator = make(TargetEmulatorNode, context, map_file=path, start_x=10.0, start_y=20.0,
                    bounds=[-5.0, -5.0, 50.0, 50.0])
    planner = make(PlannerNode, context, map_file=path, start_x=1.0, start_y=2.0)
    try:
        assert emulator.params.start == (10.0, 20.0)
        assert emulator.params.bounds == (-5.0, -5.0, 50.0, 50.0)
        assert planner.params.start == (1.0, 2.0) and planner.pursuer.position == (1.0, 2.0)
    finally:
        emulator.destroy_node()
        planner.destroy_node()


def test_explicit_start_alone_keeps_the_scenario_bounds(context, tmp_path):
    node = make(TargetEmulatorNode, context, map_file=write_map(tmp_path, SCENARIO),
                start_x=20.0, start_y=30.0)
    try:
        assert node.params.start == (20.0, 30.0)
        assert node.params.bounds == (0.0, 0.0, 100.0, 100.0)
    finally:
        node.destroy_node()


def test_without_a_scenario_the_bounds_are_the_map_extent_plus_a_margin(context, tmp_path):
    node = make(TargetEmulatorNode, context, map_file=write_map(tmp_path, None),
                start_x=50.0, start_y=50.0)
    try:
        x0, y0, x1, y1 = node.params.bounds
        assert (x0, y0) < (40.0, 40.0) and (x1, y1) > (60.0, 50.0)
        assert node.params.bounds == bounds_around([WALL], [(50.0, 50.0)])
        assert node.params.start == (50.0, 50.0)
    finally:
        node.destroy_node()


def test_without_a_map_the_defaults_are_the_tables(context):
    node = make(TargetEmulatorNode, context)
    planner = make(PlannerNode, context)
    try:
        assert node.params.bounds == (-50.0, -50.0, 50.0, 50.0)
        assert node.params.start == (0.0, 0.0) and planner.params.start == (0.0, 0.0)
    finally:
        node.destroy_node()
        planner.destroy_node()


@pytest.mark.parametrize('target, bounds, start, expected', [
    ((1.0, 2.0), (0.0, 0.0, 5.0, 5.0), None,
     {'start_x': 1.0, 'start_y': 2.0, 'bounds': (0.0, 0.0, 5.0, 5.0)}),
    (None, None, (50.0, 50.0), {'bounds': bounds_around([WALL], [(50.0, 50.0)])}),
    (None, None, None, {'bounds': bounds_around([WALL], [(0.0, 0.0)])}),
])
def test_target_defaults(target, bounds, start, expected):
    assert target_defaults(target, bounds, [WALL], start) == expected


def test_bounds_around_holds_polygons_and_points_with_a_margin():
    b = bounds_around([box(0, 0, 10, 4)], [(12.0, -1.0)])
    assert b == pytest.approx((-2.4, -3.4, 14.4, 6.4))     # 20 % of the larger side, 12 m
    assert bounds_around([], [(3.0, 4.0)]) == (2.0, 3.0, 4.0, 5.0)  # at least 1 m
    assert bounds_around([], []) is None


def test_a_scenario_target_on_an_empty_map_gets_bounds_around_it(context, tmp_path):
    node = make(TargetEmulatorNode, context,
                map_file=write_map(tmp_path, {'target': [95, 95]}, polygons=()))
    try:
        assert node.params.start == (95.0, 95.0)
        assert node.params.bounds == (45.0, 45.0, 145.0, 145.0)
    finally:
        node.destroy_node()


def test_a_scenario_point_outside_the_working_range_is_a_map_error(context, tmp_path):
    from chase_planner.core.params import ParamError
    path = write_map(tmp_path, {'target': [1e9, 0]})
    with pytest.raises(ParamError, match='scenario.target.*working range'):
        make(TargetEmulatorNode, context, map_file=path)
