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

"""``chase plot``: a PNG of the expected size from a trace file and from a bag."""

import json
import struct

from chase_planner import cli
from chase_planner.io.bag import BagWriter, make_qos, typestore
from chase_planner.io.run import load_run, trace_from_run
from PIL import Image
import pytest
from rosbags.typesys.stores.ros2_jazzy import (
    builtin_interfaces__msg__Time as Time,
    geometry_msgs__msg__Point as PointMsg,
    geometry_msgs__msg__Point32 as Point32,
    geometry_msgs__msg__Polygon as PolygonMsg,
    geometry_msgs__msg__PolygonInstance as PolygonInstance,
    geometry_msgs__msg__PolygonInstanceStamped as PolygonInstanceStamped,
    geometry_msgs__msg__Pose as Pose,
    geometry_msgs__msg__PoseStamped as PoseStamped,
    geometry_msgs__msg__Quaternion as Quaternion,
    std_msgs__msg__Header as Header,
    std_msgs__msg__String as String,
)

TRACE = {
    'method': 'shortest_leap', 'chaser_step': 0.5, 'target_step': 0.1, 'capture_radius': 0.3,
    'robot_radius': 0.0, 'outcome': 'captured',
    'ticks': [{'tick': 0, 'target': [0.0, 3.0], 'chaser': [0.0, 0.0], 'state': 'IDLE',
               'moved': [[0.0, 0.0]]},
              {'tick': 1, 'target': [0.0, 3.0], 'chaser': [0.0, 0.5], 'state': 'CHASING',
               'moved': [[0.0, 0.0], [0.0, 0.5]]},
              {'tick': 2, 'target': [0.1, 3.0], 'chaser': [0.5, 1.0], 'state': 'AVOIDING',
               'moved': [[0.0, 0.5], [0.5, 0.5], [0.5, 1.0]]},
              {'tick': 3, 'target': [0.1, 3.0], 'chaser': [0.1, 2.8], 'state': 'CAPTURED',
               'moved': [[0.5, 1.0], [0.1, 2.8]]}],
}


def png_size(path) -> tuple:
    data = path.read_bytes()
    assert data[:8] == b'\x89PNG\r\n\x1a\n'
    return struct.unpack('>II', data[16:24])


def _stamp(i: int) -> Header:
    return Header(stamp=Time(sec=i, nanosec=0), frame_id='map')


def _pose(i: int, x: float, y: float) -> bytes:
    msg = PoseStamped(header=_stamp(i), pose=Pose(position=PointMsg(x=x, y=y, z=0.0),
                                                  orientation=Quaternion(x=0.0, y=0.0, z=0.0,
                                                                         w=1.0)))
    return bytes(typestore().serialize_cdr(msg, 'geometry_msgs/msg/PoseStamped'))


def _bag(path) -> None:
    ts = typestore()
    w = BagWriter(path)
    obs = w.add_topic('/obstacles', 'geometry_msgs/msg/PolygonInstanceStamped',
                      [make_qos('reliable', 'transient_local', depth=1000)])
    status = w.add_topic('/chase/status', 'std_msgs/msg/String',
                         [make_qos('reliable', 'transient_local', depth=1)])
    target = w.add_topic('/target/pose', 'geometry_msgs/msg/PoseStamped')
    cmd = w.add_topic('/chaser/cmd_pose', 'geometry_msgs/msg/PoseStamped')
    params = w.add_topic('/chase/params', 'std_msgs/msg/String')
    square = PolygonInstanceStamped(header=_stamp(0), polygon=PolygonInstance(
        polygon=PolygonMsg(points=[Point32(x=x, y=y, z=0.0) for x, y in
                                   ((-1, 1), (1, 1), (1, 2), (-1, 2))]), id=1))
    w.write(obs, 1, bytes(ts.serialize_cdr(square, 'geometry_msgs/msg/PolygonInstanceStamped')))
    w.write(params, 2, bytes(ts.serialize_cdr(String(data=json.dumps(
        {'method': 'iterative_recovery', 'start_x': 0.0, 'start_y': 0.0})),
        'std_msgs/msg/String')))
    w.write(status, 3, bytes(ts.serialize_cdr(String(data='IDLE'), 'std_msgs/msg/String')))
    w.write(status, 5, bytes(ts.serialize_cdr(String(data='CHASING'), 'std_msgs/msg/String')))
    for i in range(10):
        w.write(target, 10 * i + 10, _pose(i, 0.0, 3.0))
        w.write(cmd, 10 * i + 11, _pose(i, 1.2 if i < 8 else 0.1 * i, 0.3 * i))
    w.write(status, 200, bytes(ts.serialize_cdr(String(data='CAPTURED'),
                                                'std_msgs/msg/String')))
    w.close()


def test_plot_trace_png_of_expected_size(tmp_path, capsys):
    trace = tmp_path / 't.json'
    trace.write_text(json.dumps(TRACE))
    out = tmp_path / 'fig.png'
    assert cli.main(['plot', str(trace), '-o', str(out), '--size', '640x480']) == 0
    assert png_size(out) == (640, 480)
    assert 'shortest_leap, 3 ticks, captured' in capsys.readouterr().out
    # the chaser trail is drawn in sea-green: some pixels have that colour
    img = Image.open(out).convert('RGB')
    assert (46, 139, 87) in {c for _, c in img.getcolors(640 * 480)}


def test_plot_bag_png_of_expected_size(tmp_path, capsys):
    bag = tmp_path / 'run'
    _bag(bag)
    out = tmp_path / 'bag.png'
    assert cli.main(['plot', str(bag), '-o', str(out)]) == 0
    assert png_size(out) == (800, 600)
    assert 'iterative_recovery, 10 ticks, captured' in capsys.readouterr().out
    img = Image.open(out).convert('RGB')
    colours = {c for _, c in img.getcolors(800 * 600)}
    assert (153, 153, 153) in colours  # the obstacle, filled grey
    trace = trace_from_run(load_run(bag))
    assert trace['ticks'][0]['chaser'] == [0.0, 0.0]
    assert trace['ticks'][-1]['state'] == 'CAPTURED'


@pytest.mark.parametrize('args, message', [
    (['nothing-here', '-o', 'x.png'], 'no such bag'),
    (['{trace}', '-o', '{tmp}/x.jpg'], 'must end in .png'),
    (['{trace}', '-o', '{tmp}/missing/x.png'], 'does not exist'),
    (['{trace}', '-o', '{tmp}/x.png', '--size', 'big'], 'WIDTHxHEIGHT'),
])
def test_plot_bad_input_is_one_line_exit_2(tmp_path, capsys, args, message):
    trace = tmp_path / 't.json'
    trace.write_text(json.dumps(TRACE))
    argv = [a.format(trace=trace, tmp=tmp_path) for a in args]
    assert cli.main(['plot'] + argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count('\n') == 1
