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
The shipped views (config/chase.rviz, config/foxglove_layout.json) show what the nodes publish.

Each configuration is parsed; every topic a display or panel names must be published by one
of the package's nodes (introspected in-process, not listed here) with the message type that
display or panel expects, or be one a node takes in from a sensor (``scan``, a
``sensor_msgs/LaserScan`` the planner subscribes to: the display must then ask for best
effort, which matches any publisher). A topic added to a configuration is checked the moment
it is added; a node that publishes new topics goes into ``NODES``.
"""

import importlib
import json
from pathlib import Path
import re
from typing import Dict, Iterator, List, Tuple

from chase_planner.ros.fleet_node import FleetNode
from chase_planner.ros.obstacle_map_node import ObstacleMapNode
from chase_planner.ros.planner_node import PlannerNode
from chase_planner.ros.target_emulator_node import TargetEmulatorNode
import pytest
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
from ros_helpers import overrides
import yaml

CONFIG = Path(__file__).resolve().parent.parent / 'config'
MAP = CONFIG / 'maps' / 'enclosure.geojson'

#: the nodes whose publishers the views may name: (class, parameters)
#: on a datum, with the target as fixes too, so that the GPS topics are published
DATUM = {'datum_latitude': 42.32, 'datum_longitude': -70.98}
NODES = (
    # with a laser scanner: it takes scan in and publishes chase/local_grid (section 21)
    (PlannerNode, {'map_file': str(MAP), 'scan_obstacles': True, **DATUM}),
    (TargetEmulatorNode, {'map_file': str(MAP), 'output': 'both', **DATUM}),
    (ObstacleMapNode, {'map_file': str(MAP), **DATUM}),
    # a fleet of 4 chasers and 3 emulated targets: the views' fleet group names their topics
    (FleetNode, {'map_file': str(MAP), 'chasers': 4, 'targets': 3,
                 'chaser_starts': [-3.0, -3.0, -2.0, -3.0, -1.0, -3.0, 0.0, -3.0]}),
)

#: RViz2 display class -> the message type its topic carries (rviz_default_plugins)
RVIZ_TYPES = {
    'rviz_default_plugins/MarkerArray': 'visualization_msgs/msg/MarkerArray',
    'rviz_default_plugins/Marker': 'visualization_msgs/msg/Marker',
    'rviz_default_plugins/Path': 'nav_msgs/msg/Path',
    'rviz_default_plugins/Pose': 'geometry_msgs/msg/PoseStamped',
    'rviz_default_plugins/PoseArray': 'geometry_msgs/msg/PoseArray',
    'rviz_default_plugins/PoseWithCovariance': 'geometry_msgs/msg/PoseWithCovarianceStamped',
    'rviz_default_plugins/Odometry': 'nav_msgs/msg/Odometry',
    'rviz_default_plugins/Polygon': 'geometry_msgs/msg/PolygonStamped',
    'rviz_default_plugins/PointStamped': 'geometry_msgs/msg/PointStamped',
    'rviz_default_plugins/Map': 'nav_msgs/msg/OccupancyGrid',
    'rviz_default_plugins/LaserScan': 'sensor_msgs/msg/LaserScan',
}
#: displays that name no topic
RVIZ_NO_TOPIC = {'rviz_default_plugins/Grid', 'rviz_default_plugins/Axes',
                 'rviz_default_plugins/TF', 'rviz_common/Group'}

#: message types Foxglove's 3D panel draws (ROS 2 names)
FOXGLOVE_3D_TYPES = {
    'visualization_msgs/msg/MarkerArray', 'visualization_msgs/msg/Marker', 'nav_msgs/msg/Path',
    'geometry_msgs/msg/PoseStamped', 'geometry_msgs/msg/PoseArray', 'nav_msgs/msg/Odometry',
    'geometry_msgs/msg/PolygonStamped', 'geometry_msgs/msg/PoseWithCovarianceStamped',
    'nav_msgs/msg/OccupancyGrid', 'sensor_msgs/msg/PointCloud2', 'sensor_msgs/msg/LaserScan',
}
#: topics the nodes take in from a sensor that the views show: topic -> its type
SENSOR_INPUTS = {'/scan': 'sensor_msgs/msg/LaserScan'}
NUMERIC = {'double', 'float', 'int8', 'uint8', 'int16', 'uint16', 'int32', 'uint32', 'int64',
           'uint64', 'octet', 'boolean'}


@pytest.fixture(scope='module')
def graph() -> Iterator[Tuple[Dict[str, Tuple[str, object]], Dict[str, str]]]:
    """
    Start the nodes in one Context.

    :return: topic -> (type, offered QoS) of their publishers, and topic -> type of the
        sensor inputs (``SENSOR_INPUTS``) they subscribe to
    """
    from ros_helpers import make_context, shutdown_context
    context = make_context()
    nodes = []
    try:
        for cls, values in NODES:
            nodes.append(cls(context=context, parameter_overrides=overrides(**values)))
        out: Dict[str, Tuple[str, object]] = {}
        inputs: Dict[str, str] = {}
        for node in nodes:
            for topic, types in node.get_publisher_names_and_types_by_node(
                    node.get_name(), node.get_namespace()):
                infos = [i for i in node.get_publishers_info_by_topic(topic)
                         if i.node_name == node.get_name()]
                assert len(types) == 1, (topic, types)
                out[topic] = (types[0], infos[0].qos_profile)
            for topic, types in node.get_subscriber_names_and_types_by_node(
                    node.get_name(), node.get_namespace()):
                if topic in SENSOR_INPUTS:
                    assert len(types) == 1, (topic, types)
                    inputs[topic] = types[0]
        yield out, inputs
    finally:
        for node in nodes:
            node.destroy_node()
        shutdown_context(context)


@pytest.fixture(scope='module')
def published(graph) -> Dict[str, Tuple[str, object]]:
    return graph[0]


@pytest.fixture(scope='module')
def inputs(graph) -> Dict[str, str]:
    return graph[1]


# --- RViz2 ---------------------------------------------------------------------------------

def rviz_config() -> dict:
    return yaml.safe_load((CONFIG / 'chase.rviz').read_text())


def rviz_displays(displays: List[dict]) -> Iterator[dict]:
    for d in displays:
        yield d
        yield from rviz_displays(d.get('Displays', []))


def test_rviz_config_parses_in_frame_map():
    cfg = rviz_config()
    vm = cfg['Visualization Manager']
    assert vm['Global Options']['Fixed Frame'] == 'map'
    assert cfg['Panels'][0]['Class'] == 'rviz_common/Displays'
    names = [d['Name'] for d in rviz_displays(vm['Displays'])]
    assert len(names) == len(set(names))  # RViz keys displays by name in the tree
    classes = {d['Class'] for d in rviz_displays(vm['Displays'])}
    assert classes <= set(RVIZ_TYPES) | RVIZ_NO_TOPIC, 'add the new display class to RVIZ_TYPES'


def test_rviz_topics_are_published_with_their_types(published, inputs):
    shown = set()
    for d in rviz_displays(rviz_config()['Visualization Manager']['Displays']):
        if d['Class'] in RVIZ_NO_TOPIC:
            continue
        topic = d['Topic']
        assert isinstance(topic, dict), f'{d["Name"]}: Topic needs Value and its QoS'
        name = topic['Value']
        if name in inputs:
            # a sensor's topic: the node takes it with this type; the display must match any
            # publisher (best effort, volatile)
            assert inputs[name] == RVIZ_TYPES[d['Class']], f'{d["Name"]}: {name} is {inputs[name]}'
            assert topic['Reliability Policy'] == 'Best Effort', name
            assert topic['Durability Policy'] == 'Volatile', name
            shown.add(name)
            continue
        assert name in published, f'{d["Name"]}: nothing publishes {name}'
        kind, offered = published[name]
        assert kind == RVIZ_TYPES[d['Class']], f'{d["Name"]}: {name} is {kind}'
        # the display's subscription must match the publisher, and ask for a latched history
        if topic['Reliability Policy'] == 'Reliable':
            assert offered.reliability == ReliabilityPolicy.RELIABLE, name
        latched = offered.durability == DurabilityPolicy.TRANSIENT_LOCAL
        assert topic['Durability Policy'] == ('Transient Local' if latched else 'Volatile'), name
        shown.add(name)
    # what the issue asks to see: obstacles, chaser path and trail, target and trail, status
    assert {'/chase/obstacle_markers', '/chase/markers', '/chaser/path', '/chaser/cmd_pose',
            '/target/pose'} <= shown
    # the laser scanner (docs/design.md section 21): what it sees and the grid made of it
    assert {'/scan', '/chase/local_grid'} <= shown
    grid = [d for d in rviz_displays(rviz_config()['Visualization Manager']['Displays'])
            if d.get('Topic', {}).get('Value') == '/chase/local_grid']
    assert [d['Class'] for d in grid] == ['rviz_default_plugins/Map']


# --- Foxglove ------------------------------------------------------------------------------

def foxglove_layout() -> dict:
    return json.loads((CONFIG / 'foxglove_layout.json').read_text())


def split_path(path: str) -> Tuple[str, List[str]]:
    """Split a message path ``/topic.field.sub[0]`` into the topic and its field names."""
    m = re.fullmatch(r'(/[A-Za-z0-9_/]+?)((?:\.[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])?)*)', path)
    assert m, f'message path {path!r}: only /topic.field[.field...] is checked here'
    fields = [re.sub(r'\[\d+\]$', '', f) for f in m.group(2).split('.')[1:]]
    return m.group(1), fields


def field_type(kind: str, fields: List[str]) -> str:
    """Return the type of ``fields`` inside message type ``kind`` (e.g. ``double``)."""
    for name in fields:
        package, _, msg = kind.split('/')
        cls = getattr(importlib.import_module(f'{package}.msg'), msg)
        types = cls.get_fields_and_field_types()
        assert name in types, f'{kind} has no field {name!r}'
        inner = re.sub(r'^sequence<(.*?)(?:, \d+)?>$', r'\1', types[name])
        kind = re.sub(r'\[\d*\]$', '', inner)
        if '/' in kind and '/msg/' not in kind:
            kind = kind.replace('/', '/msg/')
    return kind


def foxglove_uses(layout: dict) -> Iterator[Tuple[str, str, object]]:
    """
    Yield (panel id, topic, check) for every topic a panel of ``layout`` names.

    :param layout: the parsed layout
    :return: check is a set of allowed types, a (panel kind, fields) pair or None (any type)
    """
    for pid, cfg in layout['configById'].items():
        kind = pid.split('!')[0]
        if kind == '3D':
            for topic in cfg['topics']:
                yield pid, topic, FOXGLOVE_3D_TYPES
        elif kind in ('Plot', 'StateTransitions'):
            for p in cfg['paths']:
                topic, fields = split_path(p['value'])
                yield pid, topic, (kind, fields)
        elif kind == 'RawMessages':
            yield pid, split_path(cfg['topicPath'])[0], None
        elif kind == 'DiagnosticSummary':
            yield pid, cfg['topicToRender'], {'diagnostic_msgs/msg/DiagnosticArray'}
        elif kind == 'Map':
            named = set(cfg['disabledTopics']) | set(cfg['topicColors'])
            named |= {cfg['followTopic']} if cfg['followTopic'] else set()
            for topic in sorted(named):
                yield pid, topic, {'sensor_msgs/msg/NavSatFix'}
        else:
            raise AssertionError(f'{pid}: a panel kind this test does not check yet')


def layout_leaves(node) -> Iterator[str]:
    if isinstance(node, str):
        yield node
    else:
        yield from layout_leaves(node['first'])
        yield from layout_leaves(node['second'])


def test_foxglove_layout_parses_and_every_panel_is_placed():
    layout = foxglove_layout()
    assert {'configById', 'globalVariables', 'userNodes', 'layout'} <= set(layout)
    leaves = list(layout_leaves(layout['layout']))
    assert sorted(leaves) == sorted(layout['configById'])
    assert layout['configById']['3D!chase']['followTf'] == 'map'
    kinds = {pid.split('!')[0] for pid in leaves}
    assert {'3D', 'Plot', 'RawMessages', 'DiagnosticSummary', 'Map'} <= kinds


def test_foxglove_topics_are_published_with_their_types(published, inputs):
    used = set()
    for pid, topic, check in foxglove_uses(foxglove_layout()):
        assert topic in published or topic in inputs, f'{pid}: nothing publishes {topic}'
        kind = published[topic][0] if topic in published else inputs[topic]
        if isinstance(check, set):
            assert kind in check, f'{pid}: {topic} is {kind}'
        elif isinstance(check, tuple):
            panel, fields = check
            leaf = field_type(kind, fields)
            ok = NUMERIC if panel == 'Plot' else NUMERIC | {'string'}
            assert leaf in ok, f'{pid}: {topic}.{".".join(fields)} is {leaf}, not plottable'
        used.add((pid.split('!')[0], topic))
    assert ('Plot', '/chase/distance') in used
    assert ('DiagnosticSummary', '/diagnostics') in used
    three_d = {t for k, t in used if k == '3D'}
    rviz = {d['Topic']['Value'] for d in rviz_displays(
        rviz_config()['Visualization Manager']['Displays']) if isinstance(d.get('Topic'), dict)}
    assert three_d == rviz, 'the 3D panel and RViz show the same topics'
    assert {'/scan', '/chase/local_grid'} <= three_d


def test_the_message_path_checks_catch_mistakes(published):
    assert split_path('/chase/distance.data') == ('/chase/distance', ['data'])
    assert field_type(published['/chase/distance'][0], ['data']) == 'double'
    assert field_type(published['/diagnostics'][0], ['status', 'level']) == 'octet'
    with pytest.raises(AssertionError, match='no field'):
        field_type(published['/chase/distance'][0], ['value'])
