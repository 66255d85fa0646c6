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

"""A live OccupancyGrid through obstacle_map to the planner, chasing through the house."""

import os
from pathlib import Path as FsPath
import subprocess
import sys

from chase_planner.core.grid import vertex_count
from chase_planner.io.maps import load_map
from chase_planner.io.nav2_map import grid_of_image, read_map_yaml
from chase_planner.ros import qos
from chase_planner.ros.obstacle_map_node import ObstacleMapNode
from chase_planner.ros.planner_node import PlannerNode
from chase_planner.ros.target_emulator_node import TargetEmulatorNode
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PolygonInstanceStamped, PoseStamped
from nav_msgs.msg import OccupancyGrid, Path
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from ros_helpers import Collector, overrides, spin_for, spin_until
from shapely.geometry import box, LineString, Point
from shapely.ops import unary_union
from std_msgs.msg import String
from test_grid import cells_union

ROOT = FsPath(__file__).resolve().parent.parent
HOUSE = ROOT / 'config' / 'maps' / 'house.yaml'
#: the toolbox's 'mudroom' place (cell 320, 50), a free cell
MUDROOM = (16.025, 2.525)
#: obstacles travel as float32: positions agree with the grid to about this, metres
F32_TOL = 1e-4


def grid_msg(data, resolution, origin=(0.0, 0.0)):
    m = OccupancyGrid()
    m.header.frame_id = 'map'
    m.info.height, m.info.width = data.shape
    m.info.resolution = resolution
    m.info.origin.position.x, m.info.origin.position.y = origin
    m.info.origin.orientation.w = 1.0
    m.data = data.astype(np.int8).ravel().tolist()
    return m


def xy(msg):
    return (msg.pose.position.x, msg.pose.position.y)


def test_chase_through_a_live_grid_of_the_house(context, executor):
    """Grid topic -> obstacle_map -> planner: captured, no step enters an occupied cell."""
    grid = grid_of_image(read_map_yaml(HOUSE))
    sc = load_map(HOUSE).scenario
    probe = Node('probe', context=context)
    executor.add_node(probe)
    grid_pub = probe.create_publisher(OccupancyGrid, 'map', qos.GRID_QOS)
    status = Collector(probe, String, 'chase/status', qos.STATUS_QOS)
    cmd = Collector(probe, PoseStamped, 'chaser/cmd_pose', qos.CMD_QOS)
    paths = Collector(probe, Path, 'chaser/path', qos.PATH_QOS)
    diagnostics = Collector(probe, DiagnosticArray, 'diagnostics', qos.DIAGNOSTICS_QOS)
    obstacles = Collector(probe, PolygonInstanceStamped, 'obstacles', qos.obstacles_qos())
    # published before obstacle_map starts: transient local brings it
    grid_pub.publish(grid_msg(grid.data, grid.resolution))
    omap = ObstacleMapNode(context=context, parameter_overrides=overrides(grid_topic='map'))
    executor.add_node(omap)
    planner = PlannerNode(context=context, parameter_overrides=overrides(
        tick_rate=100.0, chaser_speed=50.0, start_x=sc.chaser[0], start_y=sc.chaser[1]))
    executor.add_node(planner)
    assert spin_until(executor, lambda: omap.counts['sets'] == 1, timeout=20.0)
    pieces = len(omap.published)
    assert spin_until(executor, lambda: len(obstacles) >= pieces
                      and set(omap.published) <= set(planner.obstacle_ids)
                      and planner.obstacles_settled, timeout=30.0)
    assert 'polygon(s) with' in omap.summary and 'vertices' in omap.summary
    # the planner's diagnostics say how many obstacles and vertices it plans with
    expect = {'obstacles': str(len(planner.world.obstacles)),
              'obstacle_vertices': str(vertex_count(planner.world.obstacles))}

    def reported():
        for m in diagnostics:
            values = {kv.key: kv.value for st in m.status for kv in st.values}
            if {k: values.get(k) for k in expect} == expect:
                return True
        return False
    assert spin_until(executor, reported, timeout=5.0)
    occupied = cells_union(grid, grid.data != 0)
    seen = unary_union(planner.world.obstacles)
    assert seen.symmetric_difference(occupied).area <= 1e-6 * grid.area   # float32 transport

    # the target starts in the toolbox's mudroom, round the walls from the living room; it
    # avoids the house from its first step (map_file) and takes the topic's pieces too
    emulator = TargetEmulatorNode(context=context, parameter_overrides=overrides(
        rate=100.0, max_speed=25.0, start_x=MUDROOM[0], start_y=MUDROOM[1],
        bounds=list(sc.bounds), map_file=str(HOUSE), seed=0))
    executor.add_node(emulator)
    assert spin_until(executor, lambda: 'CAPTURED' in [m.data for m in status], timeout=60.0), (
        [m.data for m in status], planner.pursuer.position, emulator.position)
    assert 'AVOIDING' in [m.data for m in status]
    # each tick's step is the polyline on chaser/path (length <= h, around corners)
    inner = occupied.buffer(-F32_TOL)
    assert len(cmd) > 20 and len(paths) > 20
    assert not [xy(m) for m in cmd if inner.contains(Point(xy(m)))]
    for m in paths:
        pts = [xy(p) for p in m.poses]
        for a, b in zip(pts, pts[1:]):
            if a != b:
                assert not inner.intersects(LineString([a, b])), (a, b)

    # the emulator rebuilds its World on the executor thread at every tick that follows an
    # obstacle message: during a burst of a whole set that is many builds; it has done its part
    executor.remove_node(emulator)
    emulator.destroy_node()

    # the grid changes at run time: one new set, the world holds the new block
    sets, before = omap.counts['sets'], len(obstacles)
    changed = grid.data.copy()
    changed[300:320, 400:420] = 100                 # a 1 m block, in a room of the east wing
    grid_pub.publish(grid_msg(changed, grid.resolution))
    block = box(20.0, 15.0, 21.0, 16.0)
    inside = block.buffer(-0.01)
    assert spin_until(executor, lambda: omap.counts['sets'] == sets + 1
                      and planner.obstacles_settled
                      and any(o.contains(inside) for o in planner.world.obstacles),
                      timeout=30.0), (omap.counts, sets, planner.obstacles_settled,
                                      unary_union(planner.world.obstacles).intersection(
                                          block).area)
    removed = len(set(range(pieces)) - set(omap.published))
    # exactly one set: every piece of it once, plus the removals of ids it lacks
    assert spin_until(executor, lambda: len(obstacles) - before >= len(omap.published) + removed)
    spin_for(executor, 0.3)
    assert len(obstacles) - before == len(omap.published) + removed
    # the same grid again, then a bad one: nothing published, the last good set kept
    after = len(obstacles)
    bad = grid_msg(changed, grid.resolution)
    bad.info.width += 1
    for k, msg in enumerate([grid_msg(changed, grid.resolution), bad,
                             grid_msg(changed, -0.05)]):
        grid_pub.publish(msg)      # depth 1: one at a time
        assert spin_until(executor, lambda k=k: omap.counts['grids'] == 3 + k, timeout=10.0)
    spin_for(executor, 0.3)
    assert omap.counts == {'sets': sets + 1, 'grids': 5, 'bad_grids': 2}
    assert len(obstacles) == after
    assert unary_union(list(omap.published.values())).contains(inside)


def test_obstacle_map_is_idle_while_the_grid_is_still(context, executor):
    """No grid yet: nothing published; one grid: one set; then nothing runs (no timer work)."""
    probe = Node('probe', context=context)
    executor.add_node(probe)
    pub = probe.create_publisher(OccupancyGrid, 'floor', qos.GRID_QOS)
    obstacles = Collector(probe, PolygonInstanceStamped, 'obstacles', qos.obstacles_qos())
    omap = ObstacleMapNode(context=context, parameter_overrides=overrides(
        grid_topic='floor', grid_threshold=50, grid_unknown_is_obstacle=False))
    executor.add_node(omap)
    spin_for(executor, 0.3)
    assert omap.counts['sets'] == 0 and len(obstacles) == 0
    data = np.zeros((10, 10), dtype=np.int8)
    data[2:4, 2:4] = 60
    data[6:8, 6:8] = 40          # below the threshold
    data[0, 9] = -1              # unknown is free here
    pub.publish(grid_msg(data, 0.5, (-1.0, -1.0)))
    assert spin_until(executor, lambda: len(obstacles) == 1)
    assert omap.published[0].equals(box(0.0, 0.0, 1.0, 1.0))
    assert list(omap.timers) == []
    # a lower threshold at run time re-converts the last grid: the 40 block joins
    result = omap.set_parameters([Parameter('grid_threshold', value=30)])[0]
    assert result.successful, result.reason
    assert spin_until(executor, lambda: len(omap.published) == 2)
    assert omap.counts['sets'] == 2
    assert unary_union(list(omap.published.values())).equals(
        unary_union([box(0.0, 0.0, 1.0, 1.0), box(2.0, 2.0, 3.0, 3.0)]))


def _run(*args):
    env = dict(os.environ)
    env['PYTHONPATH'] = str(ROOT) + ':' + env.get('PYTHONPATH', '')
    return subprocess.run([sys.executable, '-m', 'chase_planner.ros.obstacle_map_node',
                           '--ros-args', *args], capture_output=True, text=True, timeout=60,
                          env=env, cwd=ROOT)


@pytest.mark.parametrize('args, word', [
    (['-p', 'map_file:=config/maps/nonexistent.yaml'], 'nonexistent.yaml'),
    (['-p', 'map_file:=config/maps/house.pgm'], 'not UTF-8'),
    (['-p', 'map_file:=config/maps/house.yaml', '-p', 'grid_topic:=map'], 'grid_topic'),
    (['-p', 'grid_threshold:=0'], 'grid_threshold'),
])
def test_bad_start_exits_2_with_one_line(tmp_path, args, word):
    proc = _run(*args)
    assert proc.returncode == 2
    out = (proc.stdout + proc.stderr).strip().splitlines()
    assert 'Traceback' not in proc.stderr
    assert len(out) == 1, out
    assert word in out[0]


def test_bad_yaml_image_at_start_exits_2(tmp_path):
    (tmp_path / 'm.yaml').write_text('image: gone.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n'
                                     'negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.2\n')
    proc = _run('-p', f'map_file:={tmp_path / "m.yaml"}')
    out = (proc.stdout + proc.stderr).strip().splitlines()
    assert proc.returncode == 2 and len(out) == 1 and 'does not exist' in out[0], out


def test_bad_yaml_at_run_time_is_refused_and_the_set_kept(context, executor, tmp_path):
    """A map_file change to a broken map_server YAML: refused with its reason, nothing sent."""
    probe = Node('probe', context=context)
    executor.add_node(probe)
    obstacles = Collector(probe, PolygonInstanceStamped, 'obstacles', qos.obstacles_qos())
    omap = ObstacleMapNode(context=context, parameter_overrides=overrides(map_file=str(HOUSE)))
    executor.add_node(omap)
    before = dict(omap.published)
    assert spin_until(executor, lambda: len(obstacles) == len(before))
    bad = tmp_path / 'bad.yaml'
    bad.write_text(HOUSE.read_text().replace('resolution: 0.05', 'resolution: -0.05'))
    result = omap.set_parameters([Parameter('map_file', value=str(bad))])[0]
    assert not result.successful and 'resolution' in result.reason
    assert '\n' not in result.reason
    spin_for(executor, 0.3)
    assert omap.get_parameter('map_file').value == str(HOUSE)
    assert omap.published.keys() == before.keys() and omap.counts['sets'] == 1
    assert len(obstacles) == len(before)
