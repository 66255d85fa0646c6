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
The planner does not move before it knows the obstacles, as separate processes.

The case of docs/design.md section 17 as a user meets it: planner and target_emulator are
started, and obstacle_map (a map server slow to start) 2 s after the planner is up, on a
random 40-polygon world at 10 Hz. No ``chaser/cmd_pose`` of the run may lie inside an
obstacle: before the map the planner holds at its start (WAITING_FOR_MAP), then it plans round
what it knows. The worlds are those of ``chase_planner.bench.worlds`` whose chaser, heading
straight for the target, would enter an obstacle within the first 2 m (a planner that moves
blind puts commands inside). ``CHASE_WAIT_RUNS`` sets the number of runs (default 3); they run
three at a time, each in its own namespace.
"""

import json
import math
import os
import subprocess
import sys
import time

from chase_planner.bench.worlds import random_scenario
from chase_planner.core.world import World
from chase_planner.ros import qos
from geometry_msgs.msg import PolygonInstanceStamped, PoseStamped
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from ros_helpers import spin_until, stop_process
from shapely.geometry import mapping, Point as SPoint
from shapely.ops import unary_union
from std_msgs.msg import String

RUNS = int(os.environ.get('CHASE_WAIT_RUNS', '3'))
#: runs at once (each in its own namespace)
BATCH = 3
RATE = 10.0
SPEED = 1.0
#: obstacle_map starts this long after the planner's first command, s
DELAY = 2.0
#: commands of the chase kept after the planner plans and the probe has the obstacles
CHASE_TICKS = 25
#: obstacles travel as float32: a command on a boundary may lie this far inside, m
F32_TOL = 1e-4
WAITING = 'WAITING_FOR_MAP'


def blind_worlds(count):
    """Return ``count`` seeded 40-polygon worlds in which a blind chaser enters an obstacle."""
    out, seed = [], 0
    while len(out) < count:
        sc = random_scenario(40, 'concave', seed)
        c, t = sc.chaser, sc.target
        d = math.dist(c, t)
        reach = min(d, SPEED * DELAY)
        ahead = (c[0] + (t[0] - c[0]) * reach / d, c[1] + (t[1] - c[1]) * reach / d)
        if World(sc.polygons).first_entry(c, ahead) is not None:
            out.append((seed, sc))
        seed += 1
    return out


WORLDS = blind_worlds(RUNS)


@pytest.fixture
def context(host_context):
    """Return the Context on the test's own domain (these nodes talk to its subprocesses)."""
    return host_context


def _start(module, ns, params):
    cmd = [sys.executable, '-m', f'chase_planner.ros.{module}', '--ros-args', '-r',
           f'__ns:={ns}']
    for name, value in params.items():
        cmd += ['-p', f'{name}:={value}']
    return subprocess.Popen(cmd, env=dict(os.environ), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def _real(v):
    return repr(float(v))


class Run:
    """One chase in its own namespace: its processes and what the probe heard of it."""

    def __init__(self, node, k, seed, sc, tmp_path):
        self.seed, self.sc, self.ns = seed, sc, f'/run{k}'
        self.map_file = tmp_path / f'world{k}.geojson'
        self.map_file.write_text(json.dumps({'type': 'FeatureCollection', 'features': [
            {'type': 'Feature', 'properties': {'id': f'f{i}'}, 'geometry': mapping(p)}
            for i, p in enumerate(sc.polygons)]}))
        self.cmds, self.stamps, self.words, self.obstacles = [], [], [], []
        self.planning = None     # commands heard when the first word after the wait came
        ns = self.ns
        node.create_subscription(PoseStamped, f'{ns}/chaser/cmd_pose', self._on_cmd,
                                 qos.CMD_QOS)
        node.create_subscription(String, f'{ns}/chase/status', self._on_word, qos.STATUS_QOS)
        node.create_subscription(PolygonInstanceStamped, f'{ns}/obstacles',
                                 lambda m: self.obstacles.append(len(self.cmds)),
                                 qos.obstacles_qos())
        start, target = sc.chaser, sc.target
        self.procs = {'planner': _start('planner_node', ns, {
            'tick_rate': _real(RATE), 'chaser_speed': _real(SPEED),
            'start_x': _real(start[0]), 'start_y': _real(start[1])})}
        self.procs['target_emulator'] = _start('target_emulator_node', ns, {
            'rate': _real(RATE), 'start_x': _real(target[0]), 'start_y': _real(target[1]),
            'bounds': '[' + ', '.join(_real(v) for v in sc.bounds) + ']', 'seed': seed})
        self.first = None      # when the probe heard the planner's first command
        self.out = {}

    def _on_cmd(self, m):
        self.cmds.append((m.pose.position.x, m.pose.position.y))
        self.stamps.append(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec)

    def _on_word(self, m):
        self.words.append(m.data)
        if m.data != WAITING and self.planning is None:
            self.planning = len(self.cmds)

    def advance(self):
        """Start obstacle_map DELAY s after the planner's first command; return True when done."""
        now = time.monotonic()
        if self.first is None and self.cmds:
            self.first = now
        if self.first is not None and 'obstacle_map' not in self.procs and (
                now - self.first >= DELAY):
            self.procs['obstacle_map'] = _start('obstacle_map_node', self.ns,
                                                {'map_file': str(self.map_file)})
        if set(self.words) & {'CAPTURED', 'UNREACHABLE'}:
            return True
        return bool(self.planning is not None and self.obstacles and len(self.cmds) >= max(
            self.planning, self.obstacles[0]) + CHASE_TICKS)

    def stop(self):
        for name, proc in self.procs.items():
            self.out[name] = stop_process(proc, 15.0)

    def check(self):
        """Assert what the user relies on; return the number of commands."""
        start, cmds = self.sc.chaser, self.cmds
        log = f'seed {self.seed}: ' + self.out['planner'][-3000:]
        assert self.obstacles, log
        inner = unary_union(self.sc.polygons).buffer(-F32_TOL)
        bad = [p for p in cmds if inner.contains(SPoint(p))]
        assert bad == [], (f'{len(bad)} of {len(cmds)} commands inside an obstacle', log)
        assert self.words and self.words[0] == WAITING, (self.words, log)
        # it held at its start until the map could have come: obstacle_map started DELAY s
        # after the probe heard the planner's first command (stamps: the planner's clock)
        moves = [i for i, p in enumerate(cmds) if p != start]
        assert moves, log                                    # and then it chased
        assert self.stamps[moves[0]] - self.stamps[0] >= DELAY, log
        assert len(set(cmds)) > 5 or 'UNREACHABLE' in self.words, log
        return len(cmds)


@pytest.mark.parametrize('batch', range(0, RUNS, BATCH))
def test_late_obstacle_map_no_command_inside_an_obstacle(context, tmp_path, batch):
    """Up to BATCH runs at once, each in its own namespace, each with its late obstacle_map."""
    node = rclpy.create_node('probe', context=context)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    runs = []
    try:
        for k, (seed, sc) in enumerate(WORLDS[batch:batch + BATCH], batch):
            runs.append(Run(node, k, seed, sc, tmp_path))
        # every run advances on every check (no short circuit)
        done = spin_until(ex, lambda: sum(r.advance() for r in runs) == len(runs), 90.0)
        assert done, [
            (r.seed, len(r.cmds), r.obstacles[:1], r.words) for r in runs]
    finally:
        for r in runs:
            r.stop()
        ex.remove_node(node)
        node.destroy_node()
        ex.shutdown()
    failed = []
    for r in runs:             # every run is checked: the message lists each one that failed
        try:
            r.check()
        except AssertionError as exc:
            failed.append(str(exc)[:400])
    assert failed == []
