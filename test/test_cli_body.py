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

"""``chase sim --kinematics``: the body's flags, its trace keys, the heading in the plot."""

import json
import math
from pathlib import Path

from chase_planner.cli import build_parser, main
from chase_planner.core import params as P
from chase_planner.core.kinematics import BodyState, Command, integrate, Limits, within
from chase_planner.io.trace import read_trace, TICK_KEYS
from chase_planner.plotting import heading_arrows, plot_trace
from matplotlib.quiver import Quiver
import pytest

MAPS = Path(__file__).resolve().parents[1] / 'config' / 'maps'


def sim(capsys, *argv):
    code = main(['sim', *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_body_flags_come_from_the_table():
    """Each body parameter has its flag with the spec's default; a bad value is refused."""
    args = build_parser().parse_args(['sim'])
    for spec in P.BODY_SPECS:
        assert getattr(args, spec.name) == spec.default, spec.name
    args = build_parser().parse_args(['sim', '--kinematics', 'ackermann', '--wheelbase', '0.3',
                                      '--max-steering-angle', '0.4', '--allow-reverse'])
    assert (args.kinematics, args.wheelbase, args.allow_reverse) == ('ackermann', 0.3, True)


@pytest.mark.parametrize('argv, word', [(['--kinematics', 'tank'], '--kinematics'),
                                        (['--max-steering-angle', '2'], '--max-steering-angle'),
                                        (['--max-linear-accel', '0'], '--max-linear-accel'),
                                        (['--kinematics', 'diff_drive', '--chasers', '2'],
                                         '--kinematics')])
def test_bad_body_flags_are_one_line(capsys, argv, word):
    """A limit out of range (or a body a fleet does not take) is one line, exit 2."""
    try:
        code = main(['sim', '--max-ticks', '5', *argv])
    except SystemExit as exc:
        code = exc.code
    _, err = capsys.readouterr()
    assert code == 2
    lines = err.strip().splitlines()
    assert word in lines[-1] and 'Traceback' not in err


@pytest.mark.parametrize('kinematics', ['diff_drive', 'ackermann'])
def test_trace_has_heading_and_command_within_the_limits(capsys, tmp_path, kinematics):
    """The trace records each tick's heading and command; replayed they are the run."""
    trace = tmp_path / 't.json'
    code, out, _ = sim(capsys, '--map', str(MAPS / 'pendulum.geojson'), '--kinematics',
                       kinematics, '--allow-reverse', '--chaser-step', '0.1', '--target-step',
                       '0.02', '--max-ticks', '300', '--trace', str(trace), '--plot',
                       str(tmp_path / 'p.png'))
    assert code == 0
    summary = json.loads(out)
    assert summary['kinematics'] == kinematics
    if kinematics == 'diff_drive':     # the car's captures are not promised (section 18)
        assert summary['outcome'] == 'captured'
    t = read_trace(trace)
    assert t['kinematics'] == kinematics and t['stops'] == summary['stops']
    lim = Limits.of(P.BodyParams(kinematics=kinematics, allow_reverse=True), 1.0)
    state = BodyState(*t['ticks'][0]['chaser'], t['ticks'][0]['heading'])
    for tick in t['ticks'][1:]:
        v, vy, w = tick['cmd']
        cmd = Command(v, w, vy)
        assert within(cmd, state.command, lim, 0.1)
        state = integrate(state, cmd, 0.1)
        assert math.dist(state.position, tick['chaser']) < 1e-9
        assert tick['mode'] in ('track', 'rotate', 'reverse', 'search', 'stop', 'hold',
                                'arrived')
    assert len({round(k['heading'], 3) for k in t['ticks']}) > 10     # it turned


def test_holonomic_trace_keeps_its_old_keys_and_gains_the_command(capsys, tmp_path):
    """The default body moves as before; its ticks gain heading (constant) and the command."""
    trace = tmp_path / 'h.json'
    code, out, _ = sim(capsys, '--map', str(MAPS / 'single_obstacle.geojson'), '--trace',
                       str(trace))
    assert code == 0 and json.loads(out)['kinematics'] == 'holonomic'
    t = read_trace(trace)
    assert all(set(TICK_KEYS) <= set(k) for k in t['ticks'])
    h = t['chaser_step']
    for a, b in zip(t['ticks'], t['ticks'][1:]):
        vx, vy, w = b['cmd']
        assert b['heading'] == a['heading'] and w == 0.0
        # the command is the tick's displacement over the tick (10 Hz), in the body frame
        c, s = math.cos(b['heading']), math.sin(b['heading'])
        dx, dy = c * vx - s * vy, s * vx + c * vy
        assert (a['chaser'][0] + dx * 0.1, a['chaser'][1] + dy * 0.1) == pytest.approx(
            tuple(b['chaser']), abs=1e-9)
        assert math.hypot(vx, vy) * 0.1 <= h + 1e-9
    assert heading_arrows(t) is None


def test_old_trace_without_heading_still_reads_and_plots(tmp_path):
    """A trace written before the body (no heading, cmd, kinematics) reads and draws."""
    old = {'method': 'bug0', 'chaser_step': 0.5, 'target_step': 0.1, 'capture_radius': 0.3,
           'robot_radius': 0.0, 'outcome': 'captured',
           'ticks': [{'tick': 0, 'target': [1, 1], 'chaser': [0, 0], 'state': 'IDLE',
                      'moved': [[0, 0]]},
                     {'tick': 1, 'target': [1, 1], 'chaser': [0.5, 0.5], 'state': 'CAPTURED',
                      'moved': [[0, 0], [0.5, 0.5]]}]}
    path = tmp_path / 'old.json'
    path.write_text(json.dumps(old))
    t = read_trace(path)
    assert heading_arrows(t) is None
    fig = plot_trace(t, [], str(tmp_path / 'old.png'))
    assert not any(isinstance(c, Quiver) for c in fig.axes[0].collections)


def test_plot_draws_the_heading_along_the_trail(capsys, tmp_path):
    """A diff_drive run's plot has heading arrows at the trail, pointing the body's way."""
    trace = tmp_path / 'd.json'
    code, _, _ = sim(capsys, '--map', str(MAPS / 'single_obstacle.geojson'), '--kinematics',
                     'diff_drive', '--chaser-step', '0.1', '--trace', str(trace))
    assert code == 0
    t = read_trace(trace)
    xy, uv = heading_arrows(t)
    assert 2 <= len(xy) <= 20
    assert xy[0] == pytest.approx(t['ticks'][0]['chaser'])
    assert xy[-1] == pytest.approx(t['ticks'][-1]['chaser'])
    last = t['ticks'][-1]['heading']
    assert uv[-1] == pytest.approx([math.cos(last), math.sin(last)])
    fig = plot_trace(t, [], str(tmp_path / 'd.png'))
    quivers = [c for c in fig.axes[0].collections if isinstance(c, Quiver)]
    assert len(quivers) == 1 and quivers[0].N == len(xy)
