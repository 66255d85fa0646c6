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

"""Parameters: declared with descriptors, validated at start and at run time, params files."""

import math
from pathlib import Path
import subprocess
import sys

from chase_planner.core import params as P
from chase_planner.ros.obstacle_map_node import ObstacleMapNode
from chase_planner.ros.params import ParameterSet
from chase_planner.ros.planner_node import PlannerNode
from chase_planner.ros.target_emulator_node import TargetEmulatorNode
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
import ros_helpers as rh
import yaml

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config'


def same(a, b):
    """Return a == b, NaN (an unset datum) counting as equal to NaN."""
    nan = isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)
    return nan or a == b


@pytest.mark.parametrize('specs, cls', [(P.PLANNER_SPECS, P.PlannerParams),
                                        (P.EMULATOR_SPECS, P.EmulatorParams),
                                        (P.OBSTACLE_MAP_SPECS, P.ObstacleMapParams)])
def test_table_and_dataclass_agree(specs, cls):
    """Every spec is a dataclass field with the same default, and the reverse."""
    defaults = P.as_mapping(cls())
    assert [s.name for s in specs] == list(defaults)
    for s in specs:
        d = s.default if not isinstance(s.default, list) else tuple(s.default)
        assert same(defaults[s.name], d), s.name
        assert s.description


def test_fixed_parameter_names():
    """The names of docs/design.md section 5.3 are all there."""
    planner = {s.name for s in P.PLANNER_SPECS}
    assert {'method', 'chaser_speed', 'tick_rate', 'capture_radius', 'pendulum_threshold',
            'robot_radius', 'target_timeout', 'frame_id', 'reachability_guard',
            'pose_feedback', 'start_x', 'start_y', 'map_file'} <= planner
    emulator = {s.name for s in P.EMULATOR_SPECS}
    assert {'max_speed', 'rate', 'seed', 'start_x', 'start_y', 'frame_id', 'motion', 'bounds',
            'map_file', 'stop_on_capture'} <= emulator


def test_descriptors_have_ranges(context):
    """Numeric parameters carry their range in the descriptor; read-only ones are marked."""
    node = PlannerNode(context=context)
    try:
        d = node.describe_parameter('chaser_speed')
        assert d.description and d.floating_point_range
        assert d.floating_point_range[0].from_value > 0.0
        assert node.describe_parameter('pendulum_threshold').integer_range
        assert node.describe_parameter('frame_id').read_only
        assert not node.describe_parameter('chaser_speed').read_only
    finally:
        node.destroy_node()


@pytest.mark.parametrize('kwargs, word', [
    ({'chaser_speed': 0.0}, 'chaser_speed'),
    ({'chaser_speed': float('nan')}, 'chaser_speed'),
    ({'tick_rate': -5.0}, 'tick_rate'),
    ({'method': 'teleport'}, 'method'),
    ({'frame_id': ''}, 'frame_id'),
])
def test_planner_params_validate(kwargs, word):
    """The dataclass refuses bad values with a message naming the parameter."""
    with pytest.raises(P.ParamError, match=word):
        P.PlannerParams(**kwargs)


@pytest.mark.parametrize('kwargs, word', [
    ({'bounds': (0.0, 0.0, -1.0, 1.0)}, 'bounds'),
    ({'bounds': (0.0, 0.0, 1.0)}, 'bounds'),
    ({'motion': 'teleport'}, 'motion'),
    ({'rate': 0.0}, 'rate'),
    ({'waypoints': (1.0, 2.0, 3.0)}, 'waypoints'),
])
def test_emulator_params_validate(kwargs, word):
    """The emulator's dataclass refuses bad values, naming the parameter."""
    with pytest.raises(P.ParamError, match=word):
        P.EmulatorParams(**kwargs)


def test_steps_per_tick():
    """The steps per tick are h = chaser_speed / tick_rate and a = max_speed / rate."""
    assert P.PlannerParams(chaser_speed=2.0, tick_rate=8.0).chaser_step == 0.25
    assert P.EmulatorParams(max_speed=1.0, rate=4.0).max_step == 0.25


@pytest.mark.parametrize('overrides, word', [
    ({'chaser_speed': -1.0}, 'chaser_speed'),
    ({'capture_radius': -0.1}, 'capture_radius'),
    ({'pendulum_threshold': -3}, 'pendulum_threshold'),
    ({'method': 'teleport'}, 'method'),
    ({'tick_rate': 'fast'}, 'tick_rate'),
])
def test_bad_value_at_start_raises_one_line(context, overrides, word):
    """A bad override fails the node's construction with one line naming the parameter."""
    with pytest.raises(P.ParamError) as info:
        PlannerNode(context=context, parameter_overrides=rh.overrides(**overrides))
    assert word in str(info.value)
    assert '\n' not in str(info.value)


def test_misspelled_parameter_is_warned_about(context, capfd):
    node = PlannerNode(context=context, parameter_overrides=rh.overrides(tick_rat=5.0))
    try:
        err = capfd.readouterr().err
        assert "unknown parameter 'tick_rat' ignored; did you mean 'tick_rate'?" in err
        assert node.params.tick_rate == 10.0
    finally:
        node.destroy_node()


def test_integer_for_double_is_accepted(context):
    """``-p tick_rate:=50`` (an integer) counts as 50.0."""
    node = PlannerNode(context=context, parameter_overrides=rh.overrides(tick_rate=50))
    try:
        assert node.params.tick_rate == 50.0
        assert node.get_parameter('tick_rate').type_ == Parameter.Type.DOUBLE
    finally:
        node.destroy_node()


def test_run_time_change_refused_value_unchanged(context):
    """Out of range, unknown method, read-only: refused, parameter and dataclass unchanged."""
    node = PlannerNode(context=context)
    try:
        before = node.params
        for param in (Parameter('chaser_speed', value=-1.0),
                      Parameter('chaser_speed', value=float('inf')),
                      Parameter('method', value='teleport'),
                      Parameter('frame_id', value='odom'),
                      Parameter('map_file', value='/nonexistent/map.geojson')):
            result = node.set_parameters([param])[0]
            assert not result.successful, param.name
            assert result.reason
            assert node.get_parameter(param.name).value == getattr(before, param.name)
        assert node.params == before
    finally:
        node.destroy_node()


def test_run_time_change_accepted_swaps_config(context):
    """A valid change swaps the dataclass and reaches the core's configuration."""
    node = PlannerNode(context=context)
    try:
        assert node.set_parameters([Parameter('chaser_speed', value=3.0),
                                    Parameter('method', value='iterative_recovery')])[1] \
            .successful
        assert node.params.chaser_speed == 3.0
        assert node.pursuer.config.chaser_step == pytest.approx(3.0 / node.params.tick_rate)
        assert node.pursuer.config.method == 'iterative_recovery'
    finally:
        node.destroy_node()


def _run(module, *args):
    env = dict(__import__('os').environ)
    env['PYTHONPATH'] = str(ROOT) + ':' + env.get('PYTHONPATH', '')
    return subprocess.run([sys.executable, '-m', module, '--ros-args', *args],
                          capture_output=True, text=True, timeout=60, env=env, cwd=ROOT)


@pytest.mark.parametrize('module, args, word', [
    ('chase_planner.ros.planner_node', ['-p', 'chaser_speed:=-1'], 'chaser_speed'),
    ('chase_planner.ros.planner_node', ['-p', 'map_file:=/nonexistent.geojson'], 'map_file'),
    ('chase_planner.ros.target_emulator_node', ['-p', 'rate:=0.0'], 'rate'),
    ('chase_planner.ros.target_emulator_node', ['-p', 'motion:=teleport'], 'motion'),
    ('chase_planner.ros.obstacle_map_node', ['-p', 'map_file:=/nonexistent.geojson'],
     'map_file'),
    ('chase_planner.ros.planner_node', ['--params-file', '/nonexistent.yaml'], 'params file'),
])
def test_executable_exits_non_zero_with_one_line(module, args, word):
    """A bad parameter at start: exit code non-zero, one clear line, no traceback."""
    proc = _run(module, *args)
    assert proc.returncode == 2
    out = (proc.stdout + proc.stderr).strip().splitlines()
    assert 'Traceback' not in proc.stderr
    assert len(out) == 1, out
    assert word in out[0]


def _yaml_params(path):
    data = yaml.safe_load(path.read_text())
    return data['/**']['ros__parameters']


@pytest.mark.parametrize('name, cls, specs', [
    ('planner.yaml', PlannerNode, P.PLANNER_SPECS),
    ('target_emulator.yaml', TargetEmulatorNode, P.EMULATOR_SPECS),
])
def test_params_file_loads(name, cls, specs):
    """The shipped params files load with --params-file and set every declared parameter."""
    path = CONFIG / name
    values = _yaml_params(path)
    assert set(values) == {s.name for s in specs}
    ctx = rh.make_context(['--ros-args', '--params-file', str(path)])
    try:
        node = cls(context=ctx)
        for key, value in values.items():
            got = node.get_parameter(key).value
            assert same(list(got) if isinstance(value, list) else got, value), key
        node.destroy_node()
    finally:
        rh.shutdown_context(ctx)


def test_params_file_values_are_used(tmp_path):
    """A params file's values end up in the node's parameters (not the defaults)."""
    values = _yaml_params(CONFIG / 'planner.yaml')
    values.update(chaser_speed=2.5, tick_rate=20.0, method='iterative_recovery')
    path = tmp_path / 'p.yaml'
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': values}}))
    ctx = rh.make_context(['--ros-args', '--params-file', str(path)])
    try:
        node = PlannerNode(context=ctx)
        assert node.params.chaser_step == 2.5 / 20.0
        assert node.pursuer.config.method == 'iterative_recovery'
        node.destroy_node()
    finally:
        rh.shutdown_context(ctx)


def test_obstacle_map_params(context):
    """The obstacle_map node declares map_file and a read-only frame_id."""
    node = ObstacleMapNode(context=context)
    try:
        assert node.describe_parameter('frame_id').read_only
        assert node.get_parameter('map_file').value == ''
    finally:
        node.destroy_node()


def test_plain_node_unaffected(context):
    """A ParameterSet on a bare node gives the dataclass defaults."""
    node = Node('bare', context=context)
    try:
        ps = ParameterSet(node, P.EMULATOR_SPECS, P.EmulatorParams)
        assert ps.value == P.EmulatorParams()
    finally:
        node.destroy_node()


def test_chase_sim_flags_come_from_the_core_table():
    """Each planning parameter's flag has the spec's default and refuses what the spec does."""
    from chase_planner.cli import build_parser
    from chase_planner.commands.sim import config_of
    from chase_planner.errors import UsageError
    args = build_parser().parse_args(['sim'])
    assert config_of(args) == P.PlannerConfig()
    for spec in P.CONFIG_SPECS:
        assert getattr(args, spec.name) == spec.default, spec.name
        if spec.lo is not None:
            flag = '--' + spec.name.replace('_', '-')
            with pytest.raises(UsageError, match=flag):
                build_parser().parse_args(['sim', flag, str(spec.hi * 2)])


def test_descriptors_come_from_the_core_table(context):
    """What `ros2 param describe` shows is the spec: description with unit, range, read-only."""
    node = PlannerNode(context=context)
    try:
        for spec in P.PLANNER_SPECS:
            d = node.describe_parameter(spec.name)
            assert d.description == spec.doc and d.read_only == spec.read_only, spec.name
            if spec.lo is not None and spec.kind is float:
                r = d.floating_point_range[0]
                assert (r.from_value, r.to_value) == (spec.lo, spec.hi), spec.name
            if spec.choices:
                assert all(c in d.additional_constraints for c in spec.choices)
    finally:
        node.destroy_node()


def _design_table(heading: str):
    """Return name -> row cells of the parameter table after ``heading`` in docs/design.md."""
    text = (ROOT / 'docs/design.md').read_text(encoding='utf-8')
    rows = {}
    lines = text[text.index(heading):].splitlines()[1:]
    start = next(i for i, line in enumerate(lines) if line.startswith('| name'))
    for line in lines[start + 2:]:
        if not line.startswith('|'):
            break
        cells = [c.strip() for c in line.strip('|').split('|')]
        for name in cells[0].replace('`', '').split(','):
            rows[name.strip()] = cells
    return rows


def _number(text: str) -> float:
    """Read a number as the tables write it: 0.25, 1e6, -1e6, 2^31 - 1."""
    text = text.replace(' ', '')
    if '^' in text:
        base, rest = text.split('^')
        exp, _, minus = rest.partition('-')
        return float(int(base) ** int(exp) - int(minus or 0))
    return float(text)


@pytest.mark.parametrize('heading, specs', [('`planner` (a change', P.PLANNER_SPECS),
                                            ('`target_emulator`:', P.EMULATOR_SPECS),
                                            ('`recorder` (all', P.RECORDER_SPECS)])
def test_design_tables_are_the_parameter_table(heading, specs):
    """docs/design.md section 5.3 lists each parameter with the table's default, unit, range."""
    rows = _design_table(heading)
    assert set(rows) == {s.name for s in specs}
    for s in specs:
        _, _, default, unit, rng, *_ = rows[s.name]
        assert unit == s.unit, s.name
        if isinstance(s.default, bool):
            assert default == str(s.default).lower(), s.name
        elif isinstance(s.default, (int, float)):
            assert same(_number(default), s.default), s.name
        if s.lo is not None and rng.startswith('['):
            lo, hi = rng.strip('[]').split(',')[:2]
            assert (_number(lo), _number(hi)) == (s.lo, s.hi), s.name
        if s.choices:
            assert all(f'`{c}`' in rng for c in s.choices), s.name
