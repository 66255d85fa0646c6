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
The planner holds until it knows its obstacles (docs/design.md section 17), in one process.

planner and target_emulator start first, obstacle_map later (a map server slow to start, a
late DDS match): before the map the planner holds at its start with WAITING_FOR_MAP, and no
command it ever publishes lies inside an obstacle. Also: the hold while the set is still being
built, the timeout (and the way out of an obstacle it then drove into), a run-time release.
"""

import json
import math

from chase_planner.ros import qos
from chase_planner.ros.obstacle_map_node import ObstacleMapNode
from chase_planner.ros.planner_node import PlannerNode
from chase_planner.ros.target_emulator_node import TargetEmulatorNode
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from ros_helpers import Collector, obstacle_msg, overrides, slow_world_builds, spin_for
from ros_helpers import spin_until
from shapely.geometry import box, mapping, Point as SPoint
from shapely.ops import unary_union
from std_msgs.msg import String

#: a thick wall between the chaser's start (0, 0) and the target's area beyond it
WALL = box(3.0, -3.0, 5.0, 3.0)
START = (0.0, 0.0)
#: obstacles travel as float32: a command on a boundary may lie this far inside, m
F32_TOL = 1e-4
WAITING = 'WAITING_FOR_MAP'


def write_map(path, polygons):
    path.write_text(json.dumps({'type': 'FeatureCollection', 'features': [
        {'type': 'Feature', 'properties': {'id': f'f{i}'}, 'geometry': mapping(p)}
        for i, p in enumerate(polygons)]}))
    return str(path)


def xy(msg):
    return (msg.pose.position.x, msg.pose.position.y)


def inside(polygons, points):
    """Return the points deeper than F32_TOL inside the polygons."""
    inner = unary_union(polygons).buffer(-F32_TOL)
    return [p for p in points if inner.contains(SPoint(p))]


class Rig:
    """planner + target_emulator (+ later obstacle_map) and a probe that records them."""

    def __init__(self, context, executor, planner=None, emulator=None):
        self.context, self.executor = context, executor
        self.probe = self.add(Node('probe', context=context))
        self.status = Collector(self.probe, String, 'chase/status', qos.STATUS_QOS)
        self.cmd = Collector(self.probe, PoseStamped, 'chaser/cmd_pose', qos.CMD_QOS)
        self.diag = Collector(self.probe, DiagnosticArray, 'diagnostics', qos.DIAGNOSTICS_QOS)
        self.planner = self.add(PlannerNode(context=context, parameter_overrides=overrides(
            **{'tick_rate': 50.0, 'chaser_speed': 5.0, 'start_x': START[0],
               'start_y': START[1], **(planner or {})})))
        self.emulator = self.add(TargetEmulatorNode(
            context=context, parameter_overrides=overrides(
                **{'rate': 50.0, 'max_speed': 0.5, 'start_x': 10.0, 'start_y': 0.0,
                   'bounds': [8.0, -2.0, 12.0, 2.0], 'seed': 4, **(emulator or {})})))

    def add(self, node):
        self.executor.add_node(node)
        return node

    def start_map(self, tmp_path, polygons=(WALL,)):
        return self.add(ObstacleMapNode(context=self.context, parameter_overrides=overrides(
            map_file=write_map(tmp_path / 'late.geojson', list(polygons)))))

    def spin_until(self, predicate, timeout=20.0):
        return spin_until(self.executor, predicate, timeout)

    def words(self):
        return [m.data for m in self.status]

    def positions(self):
        return [xy(m) for m in self.cmd]

    def diagnostics(self):
        """Return (level, key -> value) of the newest planner diagnostics, or None."""
        if not self.diag.msgs:
            return None
        s = self.diag.last.status[0]
        return s.level, {kv.key: kv.value for kv in s.values}


@pytest.mark.parametrize('delay', [0.0, 0.4, 1.5])
def test_the_planner_holds_until_a_late_map_and_never_commands_inside(context, executor,
                                                                      tmp_path, delay):
    """obstacle_map starts ``delay`` s after planner and emulator: hold, then chase around."""
    rig = Rig(context, executor)
    planner = rig.planner
    assert planner.params.wait_for_obstacles          # the default without a map_file
    assert rig.spin_until(lambda: len(rig.cmd) >= 5 and planner.sensed_target is not None)
    spin_for(executor, delay)
    # before the map: the status is WAITING_FOR_MAP and every command is the start
    assert rig.words() == [WAITING] and planner.status == WAITING
    assert set(rig.positions()) == {START}
    held = len(rig.cmd)
    rig.start_map(tmp_path)
    assert rig.spin_until(lambda: 'CAPTURED' in rig.words(), timeout=30.0)
    words = rig.words()
    assert words[0] == WAITING and WAITING not in words[1:]
    assert 'AVOIDING' in words                        # it went round the wall it now knows
    points = rig.positions()
    assert len(set(points)) > 20
    assert inside([WALL], points) == []
    # it held until the set was built: the commands between the map and the first move are
    # holds at the start too
    first_move = next(i for i, p in enumerate(points) if p != START)
    assert first_move >= held
    assert planner.map_ready and planner.pursuer.exits == 0
    assert planner.counts['waiting_ticks'] >= first_move - 1
    h = planner.params.chaser_step
    assert all(math.dist(a, b) <= h + 1e-9 for a, b in zip(points, points[1:]))


def test_waiting_is_reported_in_diagnostics_and_on_the_status_marker(context, executor):
    from visualization_msgs.msg import MarkerArray
    rig = Rig(context, executor)
    markers = Collector(rig.probe, MarkerArray, 'chase/markers', qos.MARKERS_QOS)
    assert rig.spin_until(lambda: rig.diagnostics() is not None and any(
        m.text.startswith(WAITING) for a in markers for m in a.markers))
    level, values = rig.diagnostics()
    assert level == DiagnosticStatus.WARN
    assert values['status'] == WAITING and values['waiting_for_obstacles'] == 'true'
    assert values['obstacles_received'] == 'false' and values['obstacles_timed_out'] == 'false'
    assert int(values['waiting_ticks']) > 0


def test_the_hold_lasts_while_the_set_is_still_being_built(context, executor, monkeypatch):
    """The set came over DDS but the World builder has not finished: still no move."""
    started, gate = slow_world_builds(monkeypatch)
    rig = Rig(context, executor)
    pub = rig.probe.create_publisher(type(obstacle_msg(0, [])), 'obstacles',
                                     qos.obstacles_qos())
    pub.publish(obstacle_msg(1, list(WALL.exterior.coords)[:-1]))
    assert rig.spin_until(started.is_set)
    ticks = rig.planner.counts['ticks']
    # far longer than the quiet time: only the build is missing
    assert rig.spin_until(lambda: rig.planner.counts['ticks'] >= ticks + 50)
    assert rig.planner.status == WAITING and set(rig.positions()) == {START}
    assert rig.planner.world.empty and not rig.planner.map_ready
    gate.set()
    assert rig.spin_until(lambda: 'CAPTURED' in rig.words(), timeout=30.0)
    assert inside([WALL], rig.positions()) == []


def test_timeout_says_so_plans_with_what_it_has_and_leaves_a_late_obstacle(
        context, executor, tmp_path, capfd):
    """obstacles_timeout passes: warn, chase in the empty plane; the wall then comes over it."""
    rig = Rig(context, executor, planner={'obstacles_timeout': 0.3, 'chaser_speed': 1.0,
                                          'start_x': 2.0})
    planner = rig.planner
    assert rig.spin_until(lambda: planner.obstacles_timed_out)
    assert rig.spin_until(lambda: rig.words())     # the latched first status: maybe on its way
    assert rig.words()[0] == WAITING
    assert 'no obstacle set on /obstacles after' in capfd.readouterr().err
    assert rig.spin_until(lambda: rig.diagnostics() is not None
                          and rig.diagnostics()[1]['obstacles_timed_out'] == 'true')
    assert rig.diagnostics()[0] == DiagnosticStatus.WARN
    # it chases straight into where the wall will be
    assert rig.spin_until(lambda: planner.pursuer.position[0] >= 3.4)
    assert WALL.contains(SPoint(planner.pursuer.position))
    rig.start_map(tmp_path)
    rig.cmd.clear()
    assert rig.spin_until(lambda: planner.pursuer.exits == 1 and planner.map_ready
                          and not WALL.buffer(-F32_TOL).contains(
                              SPoint(planner.pursuer.position)))
    assert not planner.obstacles_timed_out
    exit_ticks = planner.pursuer.exit_ticks
    h = planner.params.chaser_step
    assert 1 <= exit_ticks <= math.ceil(1.0 / h)      # at most 1 m deep (x < 4 when it came)
    points = rig.positions()
    assert all(math.dist(a, b) <= h + 1e-9 for a, b in zip(points, points[1:]))
    err = capfd.readouterr().err
    assert 'is inside an obstacle' in err and 'leaving by the shortest way out' in err
    # out: it never enters again (2 s of going round the wall it now knows)
    rig.cmd.clear()
    assert rig.spin_until(lambda: len(rig.cmd) >= 100 or 'CAPTURED' in rig.words())
    assert inside([WALL], rig.positions()) == []
    assert len(set(rig.positions())) > 50 and planner.pursuer.exits == 1
    assert rig.spin_until(lambda: rig.diagnostics()[1]['chaser_exits'] == '1')


def test_a_run_time_release_and_a_map_file_need_no_wait(context, executor, tmp_path):
    rig = Rig(context, executor)
    assert rig.spin_until(lambda: len(rig.cmd) >= 5)
    assert rig.planner.status == WAITING
    result = rig.planner.set_parameters([Parameter('wait_for_obstacles', value=False)])[0]
    assert result.successful
    assert rig.spin_until(lambda: 'CHASING' in rig.words())
    # with a map_file the default is false: it plans at once
    planner = PlannerNode(context=context, namespace='/b', parameter_overrides=overrides(
        map_file=write_map(tmp_path / 'm.geojson', [WALL])))
    try:
        assert not planner.params.wait_for_obstacles
        assert planner.status == 'IDLE'
    finally:
        planner.destroy_node()
