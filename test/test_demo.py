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


def test_demo_with_a_diff_drive_body_records_cmd_vel_and_odom(tmp_path, capsys):
    """``chase demo --kinematics diff_drive``: the body captures; cmd_vel, odom, the picture."""
    from chase_planner.io.bag import bag_topics, read_messages
    from chase_planner.io.run import load_run, trace_from_run

    # a small scenario, a box beside the way (the pendulum takes the body some 250 ticks)
    box = [[1.8, 1.0], [2.2, 1.0], [2.2, 1.6], [1.8, 1.6], [1.8, 1.0]]
    small = tmp_path / 'small.geojson'
    small.write_text(json.dumps({
        'type': 'FeatureCollection', 'name': 'small',
        'scenario': {'chaser': [0, 0], 'target': [4, 0.3], 'bounds': [3.5, -1, 5, 1]},
        'features': [{'type': 'Feature', 'properties': {'id': 'box'},
                      'geometry': {'type': 'Polygon', 'coordinates': [box]}}]}))
    bag = tmp_path / 'demo'
    assert cli.main(['demo', '--map', str(small), '--kinematics', 'diff_drive', '--speed-up',
                     '4', '--time-limit', '60', '--output', str(bag)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith('demo: small, shortest_leap, diff_drive, seed 0')
    assert lines[-3].startswith('CAPTURED after ')
    topics = bag_topics(str(bag))
    assert topics['/cmd_vel'].msgtype == 'geometry_msgs/msg/TwistStamped'
    assert topics['/odom'].msgtype == 'nav_msgs/msg/Odometry'
    cmds = [m.decode().twist for m in read_messages(str(bag), ['/cmd_vel'])]
    # a unicycle: no sideways speed, and it drove forwards at up to 1 m/s (times the speed-up)
    assert cmds and all(c.linear.y == 0.0 and 0.0 <= c.linear.x <= 4.0 + 1e-9 for c in cmds)
    assert max(c.linear.x for c in cmds) > 1.0
    # the picture's trail is the body's odometry, with its heading
    trace = trace_from_run(load_run(str(bag)))
    assert trace['kinematics'] == 'diff_drive' and trace['outcome'] == 'captured'
    headings = {round(t['heading'], 3) for t in trace['ticks'][1:]}
    assert len(headings) > 5
    assert Path(f'{bag}.png').stat().st_size > 10_000


def test_demo_refuses_bad_options(tmp_path, capsys):
    (tmp_path / 'taken').mkdir()
    assert cli.main(['demo', '--output', str(tmp_path / 'taken')]) == 2
    assert 'exists already' in capsys.readouterr().err
    assert cli.main(['demo', '--map', 'no-such-scenario']) == 2
    assert 'pendulum' in capsys.readouterr().err  # the known scenarios are listed
    assert cli.main(['demo', '--method', 'teleport']) == 2
    assert cli.main(['demo', '--speed-up', '0']) == 2
    assert cli.main(['demo', '--kinematics', 'tank']) == 2
