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

"""The planner node in-process: a fresh Context per test, an executor, bounded spinning."""

import math
from pathlib import Path as FsPath

from chase_planner.core.geometry import dist, step_towards
from chase_planner.core.pursuit import Pursuer
from chase_planner.core.world import World
from chase_planner.io.maps import load_map
from chase_planner.ros import conversions as conv
from chase_planner.ros import qos
from chase_planner.ros.planner_node import PlannerNode
from geometry_msgs.msg import PolygonInstanceStamped, PoseStamped
from nav_msgs.msg import Path
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from ros_helpers import (Collector, obstacle_msg, overrides, pose_msg, slow_world_builds,
                         spin_for, spin_until)
from shapely.geometry import box
from shapely.ops import unary_union
from std_msgs.msg import String

MAPS = FsPath(__file__).resolve().parent.parent / 'config' / 'maps'


class Probe:
    """A test node that feeds the planner and records what it publishes."""

    def __init__(self, context, executor, namespace=''):
        self.context, self.executor = context, executor
        self.node = Node('probe', context=context, namespace=namespace)
        executor.add_node(self.node)
        n = self.node
        self.status = Collector(n, String, 'chase/status', qos.STATUS_QOS)
        self.cmd = Collector(n, PoseStamped, 'chaser/cmd_pose', qos.CMD_QOS)
        self.path = Collector(n, Path, 'chaser/path', qos.PATH_QOS)
        self.target_pub = n.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
        self.chaser_pub = n.create_publisher(PoseStamped, 'chaser/pose', qos.TARGET_PUB_QOS)
        self.obstacle_pub = n.create_publisher(PolygonInstanceStamped, 'obstacles',
                                               qos.obstacles_qos())
        self.target = None  # (x, y) republished at 50 Hz while set
        n.create_timer(0.02, self._republish)

    def _republish(self):
        if self.target is not None:
            self.target_pub.publish(pose_msg(*self.target))

    def planner(self, **params):
        # these tests chase without an obstacles publisher (or feed it themselves): no wait
        # for an obstacle set unless a test asks for it (test_nodes_wait.py)
        params.setdefault('wait_for_obstacles', False)
        node = PlannerNode(context=self.context, namespace=self.node.get_namespace(),
                           parameter_overrides=overrides(**params))
        self.executor.add_node(node)
        return node

    def spin_until(self, predicate, timeout=10.0):
        return spin_until(self.executor, predicate, timeout)

    def publish_until(self, pub, msg, predicate, timeout=10.0):
        """Publish ``msg`` on every spin until ``predicate`` holds (best effort, discovery)."""
        def check():
            if predicate():
                return True
            pub.publish(msg)
            return False
        return spin_until(self.executor, check, timeout)

    def words(self):
        return [m.data for m in self.status]

    def positions(self):
        return [(m.pose.position.x, m.pose.position.y) for m in self.cmd]


def dedup(points):
    out = []
    for p in points:
        if not out or out[-1] != p:
            out.append(p)
    return out


@pytest.fixture
def probe(context, executor):
    return Probe(context, executor)


def test_status_idle_latched_before_any_target(probe):
    planner = probe.planner(tick_rate=50.0)
    assert probe.spin_until(lambda: probe.words() == ['IDLE'] and len(probe.cmd) >= 3)
    assert set(probe.positions()) == {(0.0, 0.0)}
    assert planner.status == 'IDLE'


def test_open_field_chase_reaches_captured(probe):
    """Chase a static target: every step is at most h, ends CAPTURED within eps."""
    planner = probe.planner(tick_rate=100.0, chaser_speed=20.0, capture_radius=0.3)
    probe.target = (8.0, 6.0)
    assert probe.spin_until(lambda: 'CAPTURED' in probe.words())
    assert probe.words()[:2] == ['IDLE', 'CHASING']
    pts = probe.positions()
    h = planner.params.chaser_step
    assert all(dist(a, b) <= h + 1e-9 for a, b in zip(pts, pts[1:]))
    assert dist(planner.pursuer.position, (8.0, 6.0)) <= 0.3
    yaw = conv.quaternion_to_yaw(probe.cmd.msgs[len(probe.cmd) // 2].pose.orientation)
    assert yaw == pytest.approx(math.atan2(6.0, 8.0), abs=1e-9)  # yaw along the motion
    assert all(m.header.frame_id == 'map' for m in probe.cmd)


@pytest.mark.parametrize('method', ['shortest_leap', 'iterative_recovery'])
def test_commands_equal_the_core(probe, method):
    """cmd_pose and path are exactly what a Pursuer computes from the same inputs."""
    path = MAPS / 'single_obstacle.geojson'
    md = load_map(path)
    planner = probe.planner(tick_rate=100.0, chaser_speed=25.0, method=method,
                            map_file=str(path), start_x=0.0, start_y=0.0, target_timeout=60.0)
    probe.target = md.scenario.target
    assert probe.spin_until(lambda: 'CAPTURED' in probe.words() and probe.cmd.last is not None
                            and probe.positions()[-1] == planner.pursuer.position
                            and len(probe.path) >= len(probe.cmd), timeout=20.0)
    assert 'AVOIDING' in probe.words()

    ref = Pursuer(World(md.polygons(), 0.0), planner.params.config, start=(0.0, 0.0))
    expected_pos, expected_paths = [(0.0, 0.0)], []
    for _ in range(1000):
        r = ref.tick(md.scenario.target)
        if r.position != expected_pos[-1]:
            expected_pos.append(r.position)
            expected_paths.append([tuple(p) for p in r.path])
        if str(r.status) == 'CAPTURED':
            break
    assert dedup([(0.0, 0.0)] + probe.positions()) == expected_pos
    paths = {(m.header.stamp.sec, m.header.stamp.nanosec): m for m in probe.path}
    got_paths = []
    prev = (0.0, 0.0)
    for c in probe.cmd:
        p = (c.pose.position.x, c.pose.position.y)
        if p != prev:
            m = paths[(c.header.stamp.sec, c.header.stamp.nanosec)]
            got_paths.append([(q.pose.position.x, q.pose.position.y) for q in m.poses])
        prev = p
    assert got_paths == expected_paths


@pytest.mark.parametrize('bad, counter', [
    (pose_msg(float('nan'), 0.0), 'rejected_target_nonfinite'),
    (pose_msg(3.0, float('inf')), 'rejected_target_nonfinite'),
    (pose_msg(3.0, 3.0, q=(0.0, 0.0, 0.0, 0.0)), 'rejected_target_quaternion'),
])
def test_bad_target_dropped_last_good_kept(probe, bad, counter):
    planner = probe.planner(tick_rate=100.0, chaser_speed=2.0, target_timeout=60.0)
    probe.target = (5.0, 0.0)
    assert probe.spin_until(lambda: planner.pursuer.position[0] > 0.1)
    probe.target = None
    assert probe.publish_until(probe.target_pub, bad, lambda: planner.counts[counter] >= 1)
    n = len(probe.cmd)
    assert probe.spin_until(lambda: 'CAPTURED' in probe.words())
    assert all(y == 0.0 for _, y in probe.positions()[n:])  # still heading for (5, 0)
    assert dist(planner.pursuer.position, (5.0, 0.0)) <= planner.params.capture_radius
    assert 'TARGET_LOST' not in probe.words()


def test_target_in_other_frame_dropped(probe, capfd):
    planner = probe.planner(tick_rate=50.0)
    assert probe.publish_until(probe.target_pub, pose_msg(5.0, 0.0, frame='odom'),
                               lambda: planner.counts['rejected_target_frame'] >= 10)
    assert planner.pursuer.position == (0.0, 0.0)
    assert probe.words() == ['IDLE']
    warnings = [line for line in capfd.readouterr().err.splitlines() if 'dropped' in line]
    assert warnings and all("'odom'" in w and "'map'" in w for w in warnings)
    assert len(warnings) < planner.counts['rejected_target_frame']  # throttled


def test_target_timeout_holds_then_resumes(probe):
    planner = probe.planner(tick_rate=100.0, chaser_speed=1.0, target_timeout=0.2)
    probe.target = (50.0, 0.0)
    assert probe.spin_until(lambda: 'CHASING' in probe.words())
    probe.target = None
    assert probe.spin_until(lambda: probe.words()[-1:] == ['TARGET_LOST'])
    held = planner.pursuer.position
    n = len(probe.cmd)
    spin_for(probe.executor, 0.3)
    lost_cmds = probe.positions()[n:]
    assert len(lost_cmds) >= 10 and set(lost_cmds) == {held}
    probe.target = (50.0, 0.0)
    assert probe.spin_until(lambda: probe.words()[-1:] == ['CHASING'])
    assert probe.spin_until(lambda: planner.pursuer.position[0] > held[0] + 0.05)
    assert probe.words()[-3:] == ['CHASING', 'TARGET_LOST', 'CHASING']


def test_bad_obstacles_keep_last_valid_set(probe, capfd):
    planner = probe.planner(tick_rate=50.0)
    square = [(10.0, -1.0), (12.0, -1.0), (12.0, 1.0), (10.0, 1.0)]
    probe.obstacle_pub.publish(obstacle_msg(1, square))
    assert probe.spin_until(lambda: len(planner.world.obstacles) == 1)
    for bad in (obstacle_msg(1, [(10.0, -1.0), (float('nan'), 0.0), (12.0, 1.0)]),
                obstacle_msg(1, [(10.0, -1.0), (12.0, 1.0)]),
                obstacle_msg(2, [(0.0, 5.0), (1.0, 5.0)]),
                obstacle_msg(1, [(0.0, 0.0), (1.0, 1.0), (1.0, 1.0)], frame='odom')):
        probe.obstacle_pub.publish(bad)
    assert probe.spin_until(lambda: planner.counts['rejected_obstacles'] == 4)
    err = capfd.readouterr().err
    assert err.count('obstacle 1 rejected') == 2 and 'obstacle 2 rejected' in err
    spin_for(probe.executor, 0.1)
    assert planner.obstacle_ids == [1]
    assert len(planner.world.obstacles) == 1
    assert planner.world.obstacles[0].equals(box(10.0, -1.0, 12.0, 1.0))
    # a bow-tie is repaired (both lobes kept), an empty polygon removes its id
    probe.obstacle_pub.publish(obstacle_msg(3, [(20, 0), (22, 2), (22, 0), (20, 2)]))
    assert probe.spin_until(lambda: planner.counts['repaired_obstacles'] == 1
                            and len(planner.world.obstacles) == 3)
    assert unary_union(planner.world.obstacles).area == pytest.approx(4.0 + 2.0)
    probe.obstacle_pub.publish(obstacle_msg(1, []))
    assert probe.spin_until(lambda: len(planner.world.obstacles) == 2)
    assert planner.obstacle_ids == [3]


def test_exception_in_tick_holds_and_keeps_running(probe, monkeypatch):
    planner = probe.planner(tick_rate=100.0, chaser_speed=2.0, target_timeout=60.0)
    probe.target = (4.0, 0.0)
    assert probe.spin_until(lambda: planner.pursuer.position[0] > 0.2)

    def failing(target):
        raise RuntimeError('GEOS exploded')

    monkeypatch.setattr(planner.pursuer, 'tick', failing)
    held = planner.pursuer.position
    assert probe.spin_until(lambda: planner.counts['tick_errors'] >= 1)
    n = len(probe.cmd)
    assert probe.spin_until(lambda: planner.counts['tick_errors'] >= 10)
    during = probe.positions()[n:]
    assert during and set(during) == {held}  # a holding command every tick
    monkeypatch.undo()
    assert probe.spin_until(lambda: 'CAPTURED' in probe.words())


def test_world_not_rebuilt_per_tick(probe, monkeypatch):
    planner = probe.planner(tick_rate=100.0)
    calls = []
    original = planner.pursuer.set_world
    monkeypatch.setattr(planner.pursuer, 'set_world', lambda w: (calls.append(w), original(w)))
    probe.obstacle_pub.publish(obstacle_msg(1, [(10, 0), (11, 0), (11, 1)]))
    assert probe.spin_until(lambda: len(calls) == 1)
    ticks = planner.counts['ticks']
    assert probe.spin_until(lambda: planner.counts['ticks'] >= ticks + 20)
    assert len(calls) == 1


def test_pose_feedback_follows_reported_pose(probe):
    planner = probe.planner(tick_rate=50.0, chaser_speed=5.0, pose_feedback=True,
                            target_timeout=60.0)
    h = planner.params.chaser_step
    probe.target = (10.0, 4.0)
    spin_for(probe.executor, 0.2)
    assert len(probe.cmd) == 0  # no command before the first reported pose
    probe.chaser_pub.publish(pose_msg(3.0, 4.0))
    assert probe.spin_until(lambda: len(probe.cmd) > 0)
    assert probe.positions()[0] == step_towards((3.0, 4.0), (10.0, 4.0), h)
    assert probe.positions()[0] == pytest.approx((3.0 + h, 4.0), abs=1e-12)
    probe.cmd.clear()
    probe.chaser_pub.publish(pose_msg(3.0, 0.0))
    expected = step_towards((3.0, 0.0), (10.0, 4.0), h)
    assert probe.spin_until(lambda: expected in probe.positions())
    # between reports the planner integrates its own commands from the reported pose
    first = probe.positions().index(expected)
    assert probe.spin_until(lambda: len(probe.cmd) > first + 1)
    assert probe.positions()[first + 1] == step_towards(expected, (10.0, 4.0), h)
    probe.chaser_pub.publish(pose_msg(float('nan'), 0.0))
    assert probe.spin_until(lambda: planner.counts['rejected_chaser_pose'] >= 1)


def test_map_covering_the_chaser_is_left_at_h_per_tick(probe, tmp_path):
    import json
    planner = probe.planner(tick_rate=50.0, chaser_speed=5.0, target_timeout=60.0)
    probe.target = (20.0, 0.0)
    assert probe.spin_until(lambda: len(set(probe.positions())) > 3)
    cover = tmp_path / 'cover.geojson'
    cover.write_text(json.dumps({'type': 'FeatureCollection', 'features': [
        {'type': 'Feature', 'properties': {'id': 'box'}, 'geometry': {
            'type': 'Polygon',
            'coordinates': [[[-5, -5], [5, -5], [5, 5], [-5, 5], [-5, -5]]]}}]}))
    assert planner.set_parameters([Parameter('map_file', value=str(cover))])[0].successful
    probe.cmd.clear()
    assert probe.spin_until(lambda: len(probe.cmd) >= 30 and planner.world.is_free(
        probe.positions()[-1]))
    pts = probe.positions()
    steps = [dist(a, b) for a, b in zip(pts, pts[1:])]
    assert max(steps) <= 0.1 + 1e-9                # walks out, never jumps
    assert planner.counts['tick_errors'] == 0


def test_run_time_speed_change_changes_step(probe):
    planner = probe.planner(tick_rate=50.0, chaser_speed=1.0, target_timeout=60.0)
    probe.target = (100.0, 0.0)
    assert probe.spin_until(lambda: len(set(probe.positions())) > 3)
    assert not planner.set_parameters([Parameter('chaser_speed', value=-1.0)])[0].successful
    assert planner.set_parameters([Parameter('chaser_speed', value=5.0)])[0].successful
    probe.cmd.clear()
    assert probe.spin_until(lambda: len(probe.cmd) >= 5)
    pts = probe.positions()
    steps = [dist(a, b) for a, b in zip(pts[1:], pts[2:])]
    assert steps == pytest.approx([5.0 / 50.0] * len(steps))


def test_params_latched_on_start_and_after_each_change(probe):
    import json
    from chase_planner.ros.params_topic import PARAMS_QOS
    planner = probe.planner(tick_rate=50.0, chaser_speed=1.0, method='iterative_recovery')
    params = Collector(probe.node, String, 'chase/params', PARAMS_QOS)
    assert probe.spin_until(lambda: len(params) >= 1)       # a late subscriber gets it
    first = json.loads(params.last.data)
    assert first['method'] == 'iterative_recovery' and first['chaser_speed'] == 1.0
    assert first['node'] == planner.get_fully_qualified_name()
    assert planner.set_parameters([Parameter('chaser_speed', value=2.5)])[0].successful
    assert probe.spin_until(lambda: json.loads(params.last.data)['chaser_speed'] == 2.5)
    assert not planner.set_parameters([Parameter('chaser_speed', value=-1.0)])[0].successful
    probe.spin_until(lambda: False, timeout=0.3)
    assert json.loads(params.last.data)['chaser_speed'] == 2.5


def test_diagnostics_report_counters(probe):
    from diagnostic_msgs.msg import DiagnosticArray
    diags = Collector(probe.node, DiagnosticArray, 'diagnostics', qos.DIAGNOSTICS_QOS)
    planner = probe.planner(tick_rate=50.0)
    assert probe.publish_until(probe.target_pub, pose_msg(1.0, 0.0, frame='odom'),
                               lambda: planner.counts['rejected_target_frame'] >= 1)
    assert probe.spin_until(lambda: any(
        kv.key == 'rejected_target_frame' and kv.value != '0'
        for d in diags for kv in d.status[0].values), timeout=5.0)
    kv = {v.key: v.value for v in diags.last.status[0].values}
    assert kv['method'] == 'shortest_leap'
    assert {'pendulum_locked', 'target_in_obstacle', 'chaser_in_obstacle', 'tick_errors',
            'tick_time_mean_ms'} <= set(kv)


def test_markers_published_when_subscribed(probe):
    from visualization_msgs.msg import MarkerArray
    markers = Collector(probe.node, MarkerArray, 'chase/markers', qos.MARKERS_QOS)
    probe.planner(tick_rate=50.0, map_file=str(MAPS / 'single_obstacle.geojson'))
    probe.target = (12.0, 0.5)
    assert probe.spin_until(lambda: len(markers) >= 2)
    ns = {m.ns for arr in markers for m in arr.markers}
    assert {'obstacles', 'chaser', 'target', 'trails'} <= ns
    obstacle_markers = [m for arr in markers for m in arr.markers if m.ns == 'obstacles']
    assert obstacle_markers[0].points


def test_exception_while_publishing_is_caught(probe, monkeypatch):
    planner = probe.planner(tick_rate=100.0, chaser_speed=2.0, target_timeout=60.0)
    probe.target = (4.0, 0.0)
    assert probe.spin_until(lambda: planner.pursuer.position[0] > 0.2)

    def failing(*args):
        raise ValueError('bad marker')

    monkeypatch.setattr(planner, '_publish_markers', failing)
    assert probe.spin_until(lambda: planner.counts['tick_errors'] >= 5)
    monkeypatch.undo()
    assert probe.spin_until(lambda: 'CAPTURED' in probe.words())


def test_ticks_go_on_while_the_new_world_is_built(probe, monkeypatch):
    """Obstacles are checked and built off the tick path; the World swaps in when ready."""
    started, gate = slow_world_builds(monkeypatch)
    planner = probe.planner(tick_rate=50.0)
    probe.obstacle_pub.publish(obstacle_msg(1, [(10, -1), (12, -1), (12, 1), (10, 1)]))
    assert probe.spin_until(started.is_set)
    ticks = planner.counts['ticks']
    assert probe.spin_until(lambda: planner.counts['ticks'] >= ticks + 10)
    assert planner.world.empty and not planner.obstacles_settled   # still the old World
    gate.set()
    assert probe.spin_until(lambda: planner.obstacles_settled)
    assert planner.world.obstacles[0].equals(box(10, -1, 12, 1))
    assert planner.obstacle_ids == [1]
