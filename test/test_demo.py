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

"""``chase demo``: the four nodes in one process chase to CAPTURED; bag and PNG are written."""

import json
import os
from pathlib import Path

from chase_planner import cli

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'OFF')


def test_demo_default_scenario_captures(tmp_path, capsys):
    bag = tmp_path / 'demo'
    assert cli.main(['demo', '--seed', '3', '--speed-up', '4', '--time-limit', '60',
                     '--output', str(bag)]) == 0
    out = capsys.readouterr().out
    lines = out.strip().splitlines()
    assert lines[0].startswith('demo: pendulum, shortest_leap, seed 3')
    assert any(line.startswith('tick ') and 'distance' in line for line in lines)
    assert lines[-3].startswith('CAPTURED after ')
    assert lines[-2] == f'bag:    {bag}'
    assert lines[-1] == f'figure: {bag}.png'
    assert (bag / 'metadata.yaml').is_file()
    assert Path(f'{bag}.png').stat().st_size > 10_000
    # the recorded run is self-describing and replays exactly
    assert cli.main(['replay', str(bag)]) == 0
    assert json.loads(capsys.readouterr().out)['reproduced'] is True


def test_demo_refuses_bad_options(tmp_path, capsys):
    (tmp_path / 'taken').mkdir()
    assert cli.main(['demo', '--output', str(tmp_path / 'taken')]) == 2
    assert 'exists already' in capsys.readouterr().err
    assert cli.main(['demo', '--map', 'no-such-scenario']) == 2
    assert 'pendulum' in capsys.readouterr().err  # the known scenarios are listed
    assert cli.main(['demo', '--method', 'teleport']) == 2
    assert cli.main(['demo', '--speed-up', '0']) == 2
