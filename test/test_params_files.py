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
What the headers of config/planner.yaml and config/target_emulator.yaml say about numbers.

In a params file an integer is read as a double and an all-integer array as doubles; an array
that mixes integers and decimals does not parse; at run time a double needs its decimal point.
"""

import os
from pathlib import Path
import subprocess
import sys

from chase_planner.ros.planner_node import PlannerNode
from chase_planner.ros.target_emulator_node import TargetEmulatorNode
import pytest
from rclpy.parameter import Parameter
import ros_helpers as rh
import yaml

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config'


def _params_file(tmp_path, name, **changes):
    """Write a copy of config/NAME with some values changed; return its path."""
    data = yaml.safe_load((CONFIG / name).read_text(encoding='utf-8'))
    data['/**']['ros__parameters'].update(changes)
    path = tmp_path / name
    path.write_text(yaml.safe_dump({'/**': data['/**']}), encoding='utf-8')
    return path


@pytest.mark.parametrize('name', ['planner.yaml', 'target_emulator.yaml'])
def test_headers_say_how_numbers_are_read(name):
    header = (CONFIG / name).read_text(encoding='utf-8').split('/**:')[0]
    assert 'an integer is read as a double' in header
    assert 'must be written with a decimal point' not in header.lower()


def test_integers_in_a_planner_params_file_are_doubles(tmp_path):
    path = _params_file(tmp_path, 'planner.yaml', chaser_speed=1, tick_rate=20,
                        capture_radius=0)
    ctx = rh.make_context(['--ros-args', '--params-file', str(path)])
    try:
        node = PlannerNode(context=ctx)
        try:
            assert node.params.chaser_step == pytest.approx(0.05)
            assert node.params.capture_radius == 0.0
            for name in ('chaser_speed', 'tick_rate', 'capture_radius'):
                assert node.get_parameter(name).type_ == Parameter.Type.DOUBLE, name
            # at run time the type must match: an integer is refused, the value stays
            result = node.set_parameters([Parameter('chaser_speed', Parameter.Type.INTEGER,
                                                    3)])[0]
            assert not result.successful
            assert node.params.chaser_speed == 1.0
            assert node.set_parameters([Parameter('chaser_speed', value=3.0)])[0].successful
            assert node.params.chaser_speed == 3.0
        finally:
            node.destroy_node()
    finally:
        rh.shutdown_context(ctx)


def test_integer_arrays_in_an_emulator_params_file_are_doubles(tmp_path):
    path = _params_file(tmp_path, 'target_emulator.yaml', max_speed=1, rate=5, start_x=10,
                        bounds=[-20, -20, 20, 20])
    ctx = rh.make_context(['--ros-args', '--params-file', str(path)])
    try:
        node = TargetEmulatorNode(context=ctx)
        try:
            assert node.params.max_step == pytest.approx(0.2)
            assert node.params.bounds == (-20.0, -20.0, 20.0, 20.0)
            assert node.get_parameter('bounds').type_ == Parameter.Type.DOUBLE_ARRAY
            assert node.get_parameter('start_x').type_ == Parameter.Type.DOUBLE
        finally:
            node.destroy_node()
    finally:
        rh.shutdown_context(ctx)


def test_an_array_mixing_integers_and_decimals_stops_the_node(tmp_path):
    path = tmp_path / 'mixed.yaml'
    path.write_text('/**:\n  ros__parameters:\n    bounds: [-50, -50.0, 50, 50]\n',
                    encoding='utf-8')
    env = dict(os.environ)
    env['PYTHONPATH'] = str(ROOT) + os.pathsep + env.get('PYTHONPATH', '')
    proc = subprocess.run([sys.executable, '-m', 'chase_planner.ros.target_emulator_node',
                           '--ros-args', '--params-file', str(path)], capture_output=True,
                          text=True, timeout=60, env=env, cwd=ROOT, stdin=subprocess.DEVNULL)
    assert proc.returncode == 2
    assert 'Traceback' not in proc.stderr
    assert 'cannot start' in proc.stderr
