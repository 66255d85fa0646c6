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
Laser scanner benchmark (docs/design.md section 21): cost, rebuilds, unknown worlds.

What a scan costs, how often it changes the World, and the chase on unknown worlds beside the
chase with the map known.

Cost: one scan of 360 and of 1,080 beams into the local grid (``LocalGrid.integrate``), the
grid's cells to polygons and the World built from them (what one rebuild costs), from the
pendulum map's scenario start. Rebuilds: along chases with the scanner (no noise, and 1 cm of
range noise), the share of scans that changed the occupied cells; those are the scans that
rebuild the World (the alternative, a rebuild after every scan, costs the same per rebuild on
every scan). Capture: ``run_scan_sim`` (no map given) beside ``run_sim`` (the map known), every
method, on the Table 1 maps and random worlds, a static target: capture rate and the ratio of
ticks to capture, scanned / known, of the runs both captured.
"""

import logging
import math
import statistics
import time
from typing import Any, Dict, List

from chase_planner.bench.worlds import random_scenario
from chase_planner.core.params import Method
from chase_planner.core.pursuit import PlannerConfig
from chase_planner.core.scan import Scan
from chase_planner.core.scan_sim import Lidar, run_scan_sim
from chase_planner.core.sim import run_sim
from chase_planner.core.target import Static
from chase_planner.core.world import World
from chase_planner.io.maps import find_map, load_map
import numpy as np

__all__ = ['run_lidar_bench', 'to_markdown']

_LOG = logging.getLogger(__name__)

#: the robot's radius and step in every chase here, m
RADIUS = 0.2
STEP = 0.1
#: the ``--quick`` size: a minute or two, not the 20 minutes of the first quick run (under load,
#: every method on 6 worlds of up to 1,000 ticks, 42 scanned chases of about 30 ms a tick): the
#: pendulum and one Table 1 map, the paper's two methods and visibility, 600 ticks at most
QUICK_MAPS = ('pendulum', 'table1_1')
QUICK_RANDOM = 0
QUICK_TICKS = 600
QUICK_METHODS = ('shortest_leap', 'iterative_recovery', 'visibility')


def _cost(beams: int, repeats: int) -> Dict[str, Any]:
    md = load_map(find_map('pendulum'))
    polys = md.polygons()
    c = md.scenario.chaser
    lidar = Lidar(beams=beams, window=20.0)
    scan = lidar.scan(polys, (c[0], c[1], 0.0), np.random.default_rng(0))
    integ, conv, build = [], [], []
    lidar.grid().polygons()             # load GDAL before timing
    for _ in range(repeats):
        grid = lidar.grid()
        t0 = time.perf_counter()
        grid.integrate(Scan(scan.ranges, scan.angle_min, scan.angle_increment, 0.0,
                            scan.range_max), (c[0], c[1], 0.0), c)
        t1 = time.perf_counter()
        polys_seen = grid.polygons()
        t2 = time.perf_counter()
        World(list(polys_seen.polygons), RADIUS)
        t3 = time.perf_counter()
        integ.append(t1 - t0)
        conv.append(t2 - t1)
        build.append(t3 - t2)
    return {'beams': beams, 'integrate_ms': 1e3 * statistics.median(integ),
            'convert_ms': 1e3 * statistics.median(conv),
            'build_ms': 1e3 * statistics.median(build),
            'cells': polys_seen.occupied, 'polygons': len(polys_seen.polygons)}


def _scan_ticks(scan_rate: float, seconds: float, tick_rate: float = 20.0,
                known: bool = False) -> Dict[str, Any]:
    """
    Run the planner with no map and a scanner at ``scan_rate`` Hz (0: no scanner); time ticks.

    The scanner is a node in the same process that casts 360 beams against the pendulum map
    from the chaser's last commanded pose; the planner spins on the EventsExecutor, as its
    executable does. ``known``: the planner is given the pendulum map instead (no scanner), the
    tick among the same obstacles. Returns the tick duration p50 / p99 (ms, wall clock), the
    p99 of the tick's own CPU time (its thread's: what the tick computed, without the time it
    waited for the GIL or for a core), the scans taken and the Worlds they caused.
    """
    from chase_planner.bench import nodes as bn
    from chase_planner.ros import qos
    from chase_planner.ros.planner_node import PlannerNode
    from geometry_msgs.msg import PoseStamped
    from rclpy.node import Node
    from sensor_msgs.msg import LaserScan

    md = load_map(find_map('pendulum'))
    polys, start, goal = md.polygons(), md.scenario.chaser, md.scenario.target
    durations: List[float] = []
    cpu: List[float] = []

    class Timed(PlannerNode):

        def _on_tick(self):
            t0, c0 = time.perf_counter(), time.thread_time()
            super()._on_tick()
            durations.append(time.perf_counter() - t0)
            cpu.append(time.thread_time() - c0)

    with bn.quiet_node_logs(), bn._isolated() as ctx:
        ex = bn._executor('events', ctx)
        planner = Timed(context=ctx, parameter_overrides=bn._overrides(
            tick_rate=tick_rate, chaser_speed=1.0, start_x=start[0], start_y=start[1],
            robot_radius=RADIUS, scan_obstacles=scan_rate > 0, wait_for_obstacles=False,
            map_file=str(find_map('pendulum')) if known else ''))
        probe = Node('probe', context=ctx)
        pub = probe.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
        scans = probe.create_publisher(LaserScan, 'scan', qos.SCAN_SUB_QOS)
        where = [start]
        probe.create_subscription(PoseStamped, 'chaser/cmd_pose', lambda m: where.__setitem__(
            0, (m.pose.position.x, m.pose.position.y)), qos.CMD_QOS)
        target = bn._target_pose(goal[0], goal[1])
        probe.create_timer(0.05, lambda: pub.publish(target))
        lidar = Lidar()
        rng = np.random.default_rng(0)

        def scan() -> None:
            c = where[0]
            s = lidar.scan(polys, (c[0], c[1], 0.0), rng)
            msg = LaserScan()
            msg.header.frame_id = 'laser'
            msg.header.stamp = probe.get_clock().now().to_msg()
            msg.angle_min, msg.angle_increment = s.angle_min, s.angle_increment
            msg.angle_max = s.angle_min + s.angle_increment * (s.ranges.size - 1)
            msg.range_min, msg.range_max = 0.05, s.range_max
            msg.ranges = [float(v) for v in s.ranges]
            scans.publish(msg)
        if scan_rate > 0:
            probe.create_timer(1.0 / scan_rate, scan)
        ex.add_node(planner)
        ex.add_node(probe)
        bn._spin_for(ex, 0.5)
        del durations[:], cpu[:]
        bn._spin_for(ex, seconds)
        counts = planner.counts
        bn._close(ex, planner, probe)
    return {'scan_hz': scan_rate, 'known': known, 'ticks': len(durations),
            'p50_ms': 1e3 * bn._percentile(durations, 50),
            'p99_ms': 1e3 * bn._percentile(durations, 99),
            'cpu_p99_ms': 1e3 * bn._percentile(cpu, 99), 'scans': counts['scans'],
            'updates': counts['scan_updates'], 'tick_errors': counts['tick_errors'],
            'late': counts['late_ticks']}


def _worlds(tiny: bool, quick: bool) -> List[Dict[str, Any]]:
    out = []
    names = ['table1_1'] if tiny else QUICK_MAPS if quick else (
        ['pendulum'] + [f'table1_{i}' for i in range(1, 9)])
    for name in names:
        md = load_map(find_map(name))
        out.append({'name': name, 'polygons': md.polygons(), 'chaser': md.scenario.chaser,
                    'target': md.scenario.target})
    for seed in range(0 if tiny else QUICK_RANDOM if quick else 30):
        sc = random_scenario(20, 'convex', seed)
        out.append({'name': f'random20 seed {seed}', 'polygons': list(sc.polygons),
                    'chaser': sc.chaser, 'target': sc.target})
    return out


def run_lidar_bench(quick: bool = False, tiny: bool = False) -> Dict[str, Any]:
    """
    Measure the scanner's cost, its rebuild rate and capture on unknown worlds.

    :param quick: fewer worlds and repeats.
    :param tiny: a smoke test: one map, one method, a few ticks.
    """
    quick = quick or tiny
    repeats = 1 if tiny else 5 if quick else 20
    costs = [_cost(b, repeats) for b in (360, 1080)]
    seconds = 1.0 if tiny else 5.0 if quick else 20.0
    # the rates take turns, two rounds, so that a change of the machine's load hits all; each
    # is compared with the no-scanner run of its round; then the map known, no scanner
    rates = (0.0, 10.0) if tiny else (0.0, 10.0, 40.0)
    node_ticks = []
    for turn in range(1 if tiny else 2):
        node_ticks += [dict(_scan_ticks(rate, seconds), turn=turn + 1) for rate in rates]
    if not tiny:
        node_ticks.append(dict(_scan_ticks(0.0, seconds, known=True), turn=3))
    max_ticks = 30 if tiny else QUICK_TICKS if quick else 3000
    methods = ([Method.SHORTEST_LEAP.value] if tiny else list(QUICK_METHODS) if quick
               else [m.value for m in Method])
    runs: Dict[str, List[Dict[str, Any]]] = {m: [] for m in methods}
    rebuilds = {0.0: [0, 0], 0.01: [0, 0]}
    for w in _worlds(tiny, quick):
        known_world = World(w['polygons'], RADIUS)
        if not known_world.is_free(w['chaser']) or not known_world.same_region(
                w['chaser'], w['target']):
            continue            # only reachable chases count
        for m in methods:
            cfg = PlannerConfig(method=m, chaser_step=STEP, capture_radius=0.3)
            _LOG.info('lidar: %s, %s', w['name'], m)
            known = run_sim(known_world, cfg, w['chaser'], Static(w['target']), max_ticks,
                            robot_radius=RADIUS)
            noise = 0.01 if m == methods[0] else 0.0
            seen, stats = run_scan_sim(w['polygons'], [], cfg, w['chaser'], Static(w['target']),
                                       max_ticks, Lidar(noise=noise), robot_radius=RADIUS)
            if m in methods[:2]:
                rebuilds[noise][0] += stats.scans
                rebuilds[noise][1] += stats.changed
            deepest = _deepest(seen.trace, w['polygons'])
            runs[m].append({'world': w['name'], 'known': known.outcome, 'known_ticks': known.ticks,
                            'seen': seen.outcome, 'seen_ticks': seen.ticks,
                            'intrusion': deepest})
    return {'costs': costs, 'node_ticks': node_ticks, 'runs': runs, 'rebuilds': rebuilds,
            'quick': quick, 'tiny': tiny, 'max_ticks': max_ticks}


def _deepest(trace: Dict[str, Any], polygons) -> float:
    """Return how far the chaser came inside the raw polygons grown by RADIUS, m (0: never)."""
    from shapely.geometry import Point as SPoint
    from shapely.ops import unary_union
    if not polygons:
        return 0.0
    grown = unary_union(polygons).buffer(RADIUS - 1e-9)
    worst = 0.0
    for t in trace['ticks']:
        p = SPoint(t['chaser'])
        if grown.contains(p):
            worst = max(worst, grown.exterior.distance(p) if hasattr(grown, 'exterior')
                        else grown.boundary.distance(p))
    return worst


def to_markdown(r: Dict[str, Any]) -> str:
    """Render the figures as the lidar section of the benchmark report."""
    lines = ['## Laser scanner (`chase bench --lidar`)', '',
             "One scan from the pendulum map's start into a 20 m local grid of 0.1 m cells; "
             'convert = its occupied cells to exact polygons, build = the World of them '
             f'(robot radius {RADIUS} m). Medians.', '',
             '| beams | scan into grid ms | convert ms | build ms | cells | polygons |',
             '|---|---|---|---|---|---|']
    for c in r['costs']:
        lines.append(f'| {c["beams"]} | {c["integrate_ms"]:.2f} | {c["convert_ms"]:.2f} | '
                     f'{c["build_ms"]:.2f} | {c["cells"]} | {c["polygons"]} |')
    lines += ['', 'The planner node at 20 Hz, no map, while a scanner publishes 360-beam scans '
              '(0 Hz: no scanner, scan_obstacles off; "map": the pendulum map given, no '
              'scanner, the tick among the same obstacles). Two rounds, the rates taking turns; '
              'each row beside the no-scanner row of its round. Tick duration on the wall clock, '
              "and the p99 of the tick thread's own CPU time (what the tick computed; the rest "
              'of the wall time it waited for the GIL or for a core). The scan callback runs on '
              'the same executor between ticks, so it shows as late ticks (more than 1.5 periods '
              'apart), not in the duration; the World builder and the obstacle markers start '
              'their jobs only between ticks (docs/design.md section 25). Goal: p99 within 2x '
              'the p99 without scans.', '',
              '| round | scans Hz | ticks | tick p50 ms | tick p99 ms | p99 / no scans '
              '| tick CPU p99 ms | late ticks | scans taken | World updates | tick errors |',
              '|---|---|---|---|---|---|---|---|---|---|---|']
    bases = {t.get('turn', 1): t['p99_ms'] for t in reversed(r['node_ticks'])
             if t['scan_hz'] == 0 and not t.get('known')}
    for t in r['node_ticks']:
        base = bases.get(t.get('turn', 1), bases.get(1, math.nan))
        hz = 'map' if t.get('known') else f'{t["scan_hz"]:g}'
        turn = '-' if t.get('known') else t.get('turn', 1)
        lines.append(f'| {turn} | {hz} | {t["ticks"]} | {t["p50_ms"]:.2f} | '
                     f'{t["p99_ms"]:.2f} | {t["p99_ms"] / base:.2f} | {t["cpu_p99_ms"]:.2f} | '
                     f'{t["late"]} | {t["scans"]} | {t["updates"]} | {t["tick_errors"]} |')
    lines += ['', 'Scans that changed the occupied cells (each rebuilds the World; the rest '
              'rebuild nothing), over the chases of the first two methods:', '',
              '| range noise m | scans | changed | share |', '|---|---|---|---|']
    for noise, (scans, changed) in sorted(r['rebuilds'].items()):
        share = f'{changed / scans:.2f}' if scans else '-'      # no run at this noise (tiny)
        lines.append(f'| {noise:g} | {scans} | {changed} | {share} |')
    lines += ['', f'Capture of a static target, no map given (scanned: 360 beams, 10 m) beside '
              f'the map known; step {STEP} m, robot radius {RADIUS} m, at most '
              f'{r["max_ticks"]} ticks. Ratio: median of scanned / known ticks over the runs '
              'both captured. Deepest: how far any tick came inside the raw obstacles grown by '
              'the radius (minus 1e-9 m).', '',
              '| method | runs | captured known | captured scanned | ticks ratio (median) '
              '| deepest m |', '|---|---|---|---|---|---|']
    for m, rows in r['runs'].items():
        n = len(rows)
        known = sum(x['known'] == 'captured' for x in rows)
        seen = sum(x['seen'] == 'captured' for x in rows)
        ratios = [x['seen_ticks'] / x['known_ticks'] for x in rows
                  if x['known'] == 'captured' and x['seen'] == 'captured' and x['known_ticks']]
        ratio = f'{statistics.median(ratios):.2f}' if ratios else '-'
        deepest = max((x['intrusion'] for x in rows), default=0.0)
        lines.append(f'| {m} | {n} | {known}/{n} | {seen}/{n} | {ratio} | {deepest:.3g} |')
    return '\n'.join(lines) + '\n'
