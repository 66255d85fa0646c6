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

"""Hostile inputs get one clear line and change nothing: deeply nested JSON maps."""

from chase_planner import cli
from chase_planner.core.params import ParamError
from chase_planner.errors import MapError
from chase_planner.io.maps import load_map
from chase_planner.ros.obstacle_map_node import ObstacleMapNode
from chase_planner.ros.planner_node import PlannerNode
from chase_planner.ros.target_emulator_node import TargetEmulatorNode
import pytest
from rclpy.parameter import Parameter
import ros_helpers as rh


@pytest.fixture
def deep(tmp_path):
    path = tmp_path / 'deep.json'
    path.write_text('[' * 5000 + ']' * 5000)
    return str(path)


def test_deeply_nested_json_is_a_map_error(deep):
    with pytest.raises(MapError, match='nested too deeply') as info:
        load_map(deep)
    assert '\n' not in str(info.value)


def test_chase_sim_exits_2_with_one_line(deep, capsys):
    assert cli.main(['sim', '--map', deep]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and 'nested too deeply' in err


@pytest.mark.parametrize('cls', [PlannerNode, TargetEmulatorNode, ObstacleMapNode])
def test_node_refuses_it_at_start_with_one_line(context, deep, cls):
    with pytest.raises(ParamError) as info:
        cls(context=context, parameter_overrides=rh.overrides(map_file=deep))
    assert 'nested too deeply' in str(info.value) and '\n' not in str(info.value)


@pytest.mark.parametrize('cls', [PlannerNode, TargetEmulatorNode, ObstacleMapNode])
def test_node_refuses_it_at_run_time_and_keeps_running(context, deep, cls):
    node = cls(context=context)
    try:
        result = node.set_parameters([Parameter('map_file', value=deep)])[0]
        assert not result.successful and 'nested too deeply' in result.reason
        assert node.get_parameter('map_file').value == ''
    finally:
        node.destroy_node()
