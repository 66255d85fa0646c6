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

"""Several nodes on one graph: obstacle scenario, late joiners, namespaces, the emulator."""

import json
from pathlib import Path as FsPath

from chase_planner.core.geometry import dist
from chase_planner.core.obstacles import ObstacleStore
from chase_planner.io.maps import load_map
from chase_planner.ros import conversions as conv
from chase_planner.ros import qos
from chase_planner.ros.obstacle_map_node import ObstacleMapNode
from chase_planner.ros.planner_node import PlannerNode
from chase_planner.ros.target_emulator_node import TargetEmulatorNode
from geometry_msgs.msg import PolygonInstanceStamped, PoseStamped
from nav_msgs.msg import Path
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from ros_helpers import Collector, overrides, spin_for, spin_until
from shapely.geometry import box, LineString, mapping, Point as SPoint
from shapely.ops import unary_union
from std_msgs.msg import String

MAPS = FsPath(__file__).resolve().parent.parent / 'config' / 'maps'
#: obstacles travel as float32: positions agree with the map to about this, metres
F32_TOL = 1e-4


def add(executor, node):
    executor.add_node(node)
    return node


def words(collector):
    return [m.data for m in collector]


def xy(msg):
    return (msg.pose.position.x, msg.pose.position.y)


def write_map(path, polygons):
    path.write_text(json.dumps({'type': 'FeatureCollection', 'features': [
        {'type': 'Feature', 'properties': {'id': f'f{i}'}, 'geometry': mapping(p)}
        for i, p in enumerate(polygons)]}))
    return str(path)


def rebuild(messages, frame='map'):
    """Apply obstacle messages in order, as a subscriber does; return the store."""
    store = ObstacleStore()
    for m in messages:
        conv.apply_obstacle(store, m, frame)
    return store


@pytest.mark.parametrize('name, method', [('single_obstacle', 'shortest_leap'),
                                          ('table1_3', 'iterative_recovery'),
                                          ('pendulum', 'shortest_leap')])
def test_obstacle_scenario_stays_out_of_interiors(context, executor, name, method):
    """Map node + emulator + planner: no cmd_pose or path point inside an obstacle."""
    map_file = str(MAPS / f'{name}.geojson')
    md = load_map(map_file)
    sc = md.scenario
    probe = add(executor, Node('probe', context=context))
    status = Collector(probe, String, 'chase/status', qos.STATUS_QOS)
    cmd = Collector(probe, PoseStamped, 'chaser/cmd_pose', qos.CMD_QOS)
    paths = Collector(probe, Path, 'chaser/path', qos.PATH_QOS)
    add(executor, ObstacleMapNode(context=context, parameter_overrides=overrides(
        map_file=map_file)))
    planner = add(executor, PlannerNode(context=context, parameter_overrides=overrides(
        method=method, tick_rate=100.0, chaser_speed=25.0, start_x=float(sc.chaser[0]),
        start_y=float(sc.chaser[1]))))
    add(executor, TargetEmulatorNode(context=context, parameter_overrides=overrides(
        rate=100.0, max_speed=2.0, start_x=float(sc.target[0]), start_y=float(sc.target[1]),
        bounds=[float(v) for v in sc.bounds], seed=3)))
    assert spin_until(executor, lambda: 'CAPTURED' in words(status), timeout=30.0)
    assert 'AVOIDING' in words(status)
    assert len(planner.world.obstacles) >= 1
    inner = unary_union(md.polygons()).buffer(-F32_TOL)
    points = [xy(m) for m in cmd] + [xy(p) for m in paths for p in m.poses]
    assert len(points) > 20
    assert not [p for p in points if inner.contains(SPoint(p))]
    for m in paths:
        pts = [xy(p) for p in m.poses]
        for a, b in zip(pts, pts[1:]):
            if a != b:
                assert not LineString([a, b]).intersects(inner), (a, b)


def test_late_planner_receives_every_obstacle(context, executor, tmp_path):
    """A planner started after the map node gets all pieces; holes survive the round trip."""
    squares = [box(x, y, x + 0.5, y + 0.5) for x in range(0, 30, 2) for y in range(20, 40, 2)]
    ring = box(-20, -20, -10, -10).difference(box(-18, -18, -12, -12))
    swiss = box(40, 0, 60, 20).difference(unary_union(
        [box(42, 2, 44, 4), box(50, 10, 53, 12), box(45, 15, 46, 18)]))
    polygons = squares + [ring, swiss]
    map_node = add(executor, ObstacleMapNode(context=context, parameter_overrides=overrides(
        map_file=write_map(tmp_path / 'many.geojson', polygons))))
    published = map_node.published
    assert len(published) > len(polygons)  # the holed polygons were cut into pieces
    assert all(not p.interiors for p in published.values())
    spin_for(executor, 0.3)
    probe = add(executor, Node('probe', context=context))
    msgs = Collector(probe, PolygonInstanceStamped, 'obstacles', qos.obstacles_qos())
    planner = add(executor, PlannerNode(context=context))
    assert spin_until(executor, lambda: planner.obstacle_ids == sorted(published)
                      and len(msgs) == len(published))
    original = unary_union(polygons)
    got = rebuild(msgs.msgs).polygons()
    assert all(not p.interiors for p in got)
    assert unary_union(got).symmetric_difference(original).area < F32_TOL * original.length
    # the world is rebuilt on the tick after the last piece arrived: wait for that build (a
    # world from fewer pieces can have the same number of obstacles)

    def rebuilt():
        world = unary_union(planner.world.obstacles)
        return world.symmetric_difference(original).area < F32_TOL * original.length

    assert spin_until(executor, rebuilt)
    assert len(planner.world.obstacles) == len(polygons)
    # the planner's world has the holes back: a point in the ring's hole is free
    assert planner.world.is_free((-15.0, -15.0)) and not planner.world.is_free((-19.0, -15.0))


def test_map_change_replaces_the_set(context, executor, tmp_path):
    a = write_map(tmp_path / 'a.geojson', [box(0, 0, 1, 1), box(5, 5, 6, 6), box(9, 0, 10, 1)])
    b = write_map(tmp_path / 'b.geojson', [box(20, 20, 21, 22)])
    map_node = add(executor, ObstacleMapNode(context=context, parameter_overrides=overrides(
        map_file=a)))
    probe = add(executor, Node('probe', context=context))
    msgs = Collector(probe, PolygonInstanceStamped, 'obstacles', qos.obstacles_qos())
    planner = add(executor, PlannerNode(context=context))
    assert spin_until(executor, lambda: planner.obstacle_ids == [0, 1, 2])
    result = map_node.set_parameters([Parameter('map_file', value=b)])[0]
    assert result.successful

    def removed():
        return {m.polygon.id for m in msgs if not m.polygon.polygon.points}

    assert spin_until(executor, lambda: planner.obstacle_ids == [0] and removed() == {1, 2})
    assert spin_until(executor, lambda: rebuild(msgs.msgs).polygons()[0].equals(
        box(20, 20, 21, 22)))
    assert len(rebuild(msgs.msgs).polygons()) == 1
    assert spin_until(executor, lambda: len(planner.world.obstacles) == 1
                      and planner.world.obstacles[0].equals(box(20, 20, 21, 22)))
    # a bad map is refused; the published set stays
    bad = map_node.set_parameters([Parameter('map_file', value=str(tmp_path / 'none.json'))])
    assert not bad[0].successful and 'map_file' in bad[0].reason
    assert map_node.get_parameter('map_file').value == b
    assert sorted(map_node.published) == [0]


def test_two_namespaced_pairs_do_not_cross_talk(context, executor, tmp_path):
    targets = {'/a': (0.0, 5.0), '/b': (0.0, -5.0)}
    probe = {}
    wall = write_map(tmp_path / 'wall.geojson', [box(-3, 2, 3, 2.5)])
    add(executor, ObstacleMapNode(context=context, namespace='/a',
                                  parameter_overrides=overrides(map_file=wall)))
    planners = {}
    for ns, (x, y) in targets.items():
        node = add(executor, Node('probe', context=context, namespace=ns))
        probe[ns] = (Collector(node, PoseStamped, 'chaser/cmd_pose', qos.CMD_QOS),
                     Collector(node, String, 'chase/status', qos.STATUS_QOS),
                     Collector(node, PoseStamped, 'target/pose', qos.TARGET_SUB_QOS))
        planners[ns] = add(executor, PlannerNode(
            context=context, namespace=ns,
            parameter_overrides=overrides(tick_rate=100.0, chaser_speed=20.0,
                                          wait_for_obstacles=ns == '/a')))
        add(executor, TargetEmulatorNode(context=context, namespace=ns,
                                         parameter_overrides=overrides(
                                             motion='static', start_x=x, start_y=y)))
    assert spin_until(executor, lambda: all('CAPTURED' in words(p[1]) for p in probe.values()),
                      timeout=20.0)
    for ns, (cmd, _, seen) in probe.items():
        assert {xy(m) for m in seen} == {targets[ns]}
        ys = [xy(m)[1] for m in cmd]
        sign = 1.0 if targets[ns][1] > 0 else -1.0
        assert all(sign * (b - a) >= 0.0 for a, b in zip(ys, ys[1:]))
        assert dist(planners[ns].pursuer.position, targets[ns]) <= 0.3
    assert len(planners['/a'].world.obstacles) == 1 and planners['/b'].world.empty
    assert 'AVOIDING' in words(probe['/a'][1]) and 'AVOIDING' not in words(probe['/b'][1])


def _emulator_rig(context, executor, **params):
    probe = add(executor, Node('probe', context=context))
    poses = Collector(probe, PoseStamped, 'target/pose', qos.TARGET_SUB_QOS)
    status_pub = probe.create_publisher(String, 'chase/status', qos.STATUS_QOS)
    obstacle_pub = probe.create_publisher(PolygonInstanceStamped, 'obstacles',
                                          qos.obstacles_qos())
    emulator = add(executor, TargetEmulatorNode(context=context,
                                                parameter_overrides=overrides(**params)))
    return emulator, poses, status_pub, obstacle_pub


def test_emulator_steps_at_most_a_and_stays_in_bounds(context, executor):
    emulator, poses, _, _ = _emulator_rig(context, executor, rate=100.0, max_speed=50.0,
                                          bounds=[-1.0, -1.0, 1.0, 1.0], seed=7)
    assert spin_until(executor, lambda: len(poses) >= 50)
    pts = [xy(m) for m in poses]
    a = emulator.params.max_step
    assert a == 0.5
    assert all(dist(p, q) <= a + 1e-12 for p, q in zip(pts, pts[1:]))
    assert all(-1.0 <= x <= 1.0 and -1.0 <= y <= 1.0 for x, y in pts)
    assert len(set(pts)) > 10


def test_emulator_avoids_obstacles_from_topic(context, executor):
    emulator, poses, _, obstacle_pub = _emulator_rig(
        context, executor, rate=100.0, max_speed=50.0, bounds=[-1.0, -1.0, 1.0, 1.0])
    obstacle_pub.publish(conv.obstacle_msg(4, box(0.05, -2, 2, 2), 'map', conv.Time()))
    assert spin_until(executor, lambda: not emulator.motion.world.empty)
    poses.clear()
    assert spin_until(executor, lambda: len(poses) >= 100)
    xs = [xy(m)[0] for m in poses]
    assert max(xs) <= 0.05 and min(xs) < -0.3


def test_emulator_takes_a_burst_of_obstacles_and_rejects_a_bad_one(context, executor):
    # a whole occupancy grid arrives as hundreds of messages: the emulator applies them on its
    # World builder's thread, keeps stepping meanwhile, and ends with every one in its World;
    # an invalid polygon is counted and leaves the set as it was
    emulator, poses, _, obstacle_pub = _emulator_rig(
        context, executor, rate=100.0, max_speed=50.0, bounds=[-1.0, -1.0, 1.0, 1.0])
    cells = [box(2.0 + 0.5 * i, 2.0 + 0.5 * j, 2.4 + 0.5 * i, 2.4 + 0.5 * j)
             for i in range(20) for j in range(10)]
    for oid, cell in enumerate(cells):
        obstacle_pub.publish(conv.obstacle_msg(oid, cell, 'map', conv.Time()))
    bad = PolygonInstanceStamped()
    bad.header.frame_id = 'map'
    bad.polygon.id = 999
    for x, y in ((0.0, 0.0), (1.0, 1.0), (2.0, 2.0)):   # collinear: no area to keep
        bad.polygon.polygon.points.append(conv.Point32(x=x, y=y, z=0.0))
    obstacle_pub.publish(bad)
    before = emulator.steps
    assert spin_until(executor, lambda: emulator.obstacles_settled
                      and len(emulator.motion.world.obstacles) == len(cells)
                      and emulator.rejected_obstacles == 1, timeout=30.0)
    assert emulator.steps > before                 # it kept stepping through the burst
    got, sent = unary_union(emulator.motion.world.obstacles), unary_union(cells)
    assert got.symmetric_difference(sent).area < 1e-5 * sent.area   # float32 vertices


def test_emulator_avoids_map_file(context, executor):
    emulator, poses, _, _ = _emulator_rig(
        context, executor, rate=100.0, max_speed=50.0, bounds=[8.0, -6.0, 18.0, 6.0],
        start_x=12.0, start_y=0.5, map_file=str(MAPS / 'single_obstacle.geojson'))
    inner = unary_union(load_map(MAPS / 'single_obstacle.geojson').polygons())
    assert spin_until(executor, lambda: len(poses) >= 100)
    assert not [m for m in poses if inner.contains(SPoint(xy(m)))]


@pytest.mark.parametrize('stop', [True, False])
def test_emulator_stop_on_capture(context, executor, stop):
    emulator, poses, status_pub, _ = _emulator_rig(
        context, executor, rate=100.0, max_speed=10.0, stop_on_capture=stop, seed=1)
    assert spin_until(executor, lambda: len({xy(m) for m in poses}) > 3)
    status_pub.publish(String(data='CAPTURED'))
    assert spin_until(executor, lambda: emulator.captured)
    poses.clear()
    assert spin_until(executor, lambda: len(poses) >= 20)
    moving = len({xy(m) for m in poses}) > 1
    assert moving is (not stop)
    assert spin_until(executor, lambda: len(poses) >= 20)
    status_pub.publish(String(data='CHASING'))
    assert spin_until(executor, lambda: not emulator.captured)
    poses.clear()
    assert spin_until(executor, lambda: len({xy(m) for m in poses}) > 3)


def test_emulator_waypoints(context, executor):
    emulator, poses, _, _ = _emulator_rig(
        context, executor, rate=100.0, max_speed=20.0, motion='waypoints',
        waypoints=[1.0, 0.0, 1.0, 1.0])

    def visited(p):
        return any(dist(xy(m), p) < 1e-9 for m in poses)

    assert spin_until(executor, lambda: visited((1.0, 1.0)))
    assert visited((1.0, 0.0))
    assert all(xy(m)[1] >= -1e-9 and xy(m)[0] <= 1.0 + 1e-9 for m in poses)


def test_emulator_survives_a_failing_step(context, executor, monkeypatch):
    emulator, poses, _, _ = _emulator_rig(context, executor, rate=100.0, max_speed=10.0)
    assert spin_until(executor, lambda: len({xy(m) for m in poses}) > 3)

    def failing():
        raise RuntimeError('GEOS exploded')

    monkeypatch.setattr(emulator.motion, 'step', failing)
    held = emulator.position
    poses.clear()
    assert spin_until(executor, lambda: len(poses) >= 10)
    assert {xy(m) for m in poses} == {held}
    monkeypatch.undo()
    poses.clear()
    assert spin_until(executor, lambda: len({xy(m) for m in poses}) > 3)
