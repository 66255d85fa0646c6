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
Benchmarks of fleets (``chase bench --fleet``); numbers, never asserts.

* how many chasers one ``fleet`` process pinned to one core serves at 50 Hz without missed
  ticks (as many emulated targets as chasers, open field, one timer for all);
* the time of one assignment (scipy's linear_sum_assignment through
  :func:`chase_planner.core.assign.solve`) for 10x10, 100x100 and 1000x1000 random matrices;
* the per-tick cost of the fleet rules (assignment, separation) beside a single chaser's tick:
  a chaser's share of a fleet tick against one Pursuer.tick, in the same world.
"""

from dataclasses import dataclass
import logging
import os
import sys
import time
from typing import Dict, List, Optional, Tuple

from chase_planner.bench.nodes import _close, _enough, _executor, _isolated, _overrides
from chase_planner.bench.nodes import _spin_for, bench_main, machine_lines, quiet_node_logs
from chase_planner.bench.nodes import TICK_TOLERANCE
import numpy as np

__all__ = ['bench_assignment', 'bench_chasers', 'bench_rules', 'FleetPlan', 'main',
           'run_fleet_bench', 'to_markdown']

_LOG = logging.getLogger(__name__)


@dataclass(frozen=True)
class FleetPlan:
    """Steps and windows of one fleet benchmark run."""

    chasers: Tuple[int, ...]
    seconds: float
    warm_up: float
    sizes: Tuple[int, ...]
    repeats: int
    rule_ticks: int
    main_rates: Tuple[float, ...] = (500.0, 1000.0, 1500.0)
    main_s: float = 5.0
    main_warm_up: float = 2.0
    #: chasers (and static targets) of the fleet rules' per-tick cost (:func:`bench_rules`)
    rule_chasers: int = 20


PLAN_FULL = FleetPlan(chasers=(50, 100, 150, 200, 250, 300, 400, 500), seconds=3.0,
                      warm_up=1.0, sizes=(10, 100, 1000), repeats=5, rule_ticks=200)
PLAN_QUICK = FleetPlan(chasers=(20, 50), seconds=0.5, warm_up=0.3, sizes=(10, 100, 1000),
                       repeats=1, rule_ticks=30, main_rates=(1000.0,), main_s=1.0,
                       main_warm_up=1.0)
#: a smoke test of the code paths (``chase bench --tiny``): its figures are not measurements
PLAN_TINY = FleetPlan(chasers=(5,), seconds=0.2, warm_up=0.1, sizes=(10, 100), repeats=1,
                      rule_ticks=5, main_rates=(200.0,), main_s=0.5, main_warm_up=0.5,
                      rule_chasers=5)


def bench_chasers(counts: List[int], rate: float = 50.0, seconds: float = 3.0,
                  warm_up: float = 1.0, executor: str = 'single_threaded') -> Dict:
    """
    Run one fleet node with N chasers and N emulated targets at ``rate``, pinned to one core.

    :return: per N the ticks counted against the expected count, late ticks and the mean
        tick time; the largest N without missed ticks
    """
    from chase_planner.ros.fleet_node import FleetNode

    trials = []
    for k, n in enumerate(counts, 1):
        _LOG.info('fleet: %d chasers at %g Hz (%d/%d), %s executor', n, rate, k, len(counts),
                  executor)
        with _isolated(pin_one_core=True) as ctx:
            ex = _executor(executor, ctx)
            node = FleetNode(context=ctx, parameter_overrides=_overrides(
                chasers=n, targets=n, tick_rate=rate, chaser_speed=0.5, max_speed=0.4,
                robot_radius=0.1, bounds=[-100.0, -100.0, 100.0, 100.0], assign_every=25,
                spare='hold'))
            ex.add_node(node)
            _spin_for(ex, warm_up)
            t0, n0, late0 = time.monotonic(), node.counts['ticks'], node.counts['late_ticks']
            times0 = len(node.tick_times)
            _spin_for(ex, seconds)
            t1, n1 = time.monotonic(), node.counts['ticks']
            expected = rate * (t1 - t0)
            tt = node.tick_times[times0:]
            trials.append({'chasers': n, 'expected': round(expected), 'ticks': n1 - n0,
                           'late_ticks': node.counts['late_ticks'] - late0,
                           'tick_mean_ms': 1e3 * float(np.mean(tt)) if tt else float('nan'),
                           'tick_max_ms': 1e3 * float(np.max(tt)) if tt else float('nan'),
                           'ok': _enough(n1 - n0, expected)})
            _close(ex, node)
        if not trials[-1]['ok']:
            break
    good = [t['chasers'] for t in trials if t['ok']]
    return {'rate_hz': rate, 'executor': executor, 'trials': trials,
            'max_chasers': max(good) if good else 0}


def bench_assignment(sizes: List[int], repeats: int = 5, seed: int = 0) -> List[Dict]:
    """Time :func:`chase_planner.core.assign.solve` on random n x n matrices (median, ms)."""
    from chase_planner.core.assign import solve

    rng = np.random.default_rng(seed)
    out = []
    for n in sizes:
        times = []
        for _ in range(repeats):
            cost = rng.uniform(0.0, 100.0, (n, n))
            t0 = time.perf_counter()
            solve(cost)
            times.append(time.perf_counter() - t0)
        out.append({'size': n, 'median_ms': 1e3 * float(np.median(times)),
                    'max_ms': 1e3 * float(np.max(times)), 'repeats': repeats})
    return out


def bench_rules(ticks: int = 200, chasers: int = 20, seed: int = 0) -> Dict:
    """
    Compare a chaser's share of a fleet tick with one Pursuer.tick, in one random world.

    The world is the benchmark's grid of 100 obstacles; the fleet has ``chasers`` chasers and
    as many static targets, assigned every tick (the most expensive setting) and every 25
    ticks; the single chaser chases one of those targets.
    """
    import tempfile
    from pathlib import Path

    from chase_planner.bench.worlds import grid_map
    from chase_planner.core.fleet import Fleet, spread_starts
    from chase_planner.core.params import PlannerConfig, Spare
    from chase_planner.core.pursuit import Pursuer
    from chase_planner.core.world import World
    from chase_planner.io.maps import load_map

    with tempfile.TemporaryDirectory() as tmp:
        polys = load_map(grid_map(Path(tmp) / 'g.geojson', 100)).polygons()
    world = World(polys, 0.1)
    box = world.bounds()
    config = PlannerConfig(method='iterative_recovery', chaser_step=0.2)
    starts = spread_starts(world, [], chasers, box, seed, 0.2)
    targets = spread_starts(world, [], chasers, box, seed + 1)
    out: Dict = {'chasers': chasers, 'ticks': ticks, 'obstacles': len(world.obstacles)}
    first = Fleet(world, config, starts, 0.1, 0.1, Spare.HOLD, 1)
    first.tick(targets)
    pairs = [(s, targets[j]) for s, j in zip(starts, first.assignment) if j is not None]
    # the same chases without the fleet: each chaser alone after the target it was assigned
    alone = [Pursuer(world, config, s) for s, _ in pairs]
    t0 = time.perf_counter()
    for _ in range(ticks):
        for p, (_, t) in zip(alone, pairs):
            p.tick(t)
    out['single_tick_us'] = 1e6 * (time.perf_counter() - t0) / ticks / len(pairs)
    for every in (1, 25):
        fleet = Fleet(world, config, starts, 0.1, 0.1, Spare.HOLD, every)
        solved = 0
        t0 = time.perf_counter()
        for _ in range(ticks):
            solved += fleet.tick(targets).assigned
        out[f'fleet_every_{every}_us_per_chaser'] = (
            1e6 * (time.perf_counter() - t0) / ticks / chasers)
        out[f'fleet_every_{every}_assignments'] = solved
    return out


#: the planner main() run by :func:`bench_planner_main`, with either executor
_MAIN = ('import sys; from chase_planner.ros.planner_node import PlannerNode; '
         'from chase_planner.ros.spin import spin_node; '
         'sys.exit(spin_node(PlannerNode, "planner", sys.argv, '
         'events=sys.argv.pop(1) == "events"))')


def bench_planner_main(map_file: str, rates: List[float], seconds: float = 5.0,
                       events: bool = True, warm_up: float = 2.0) -> Dict:
    """
    Run the planner's main loop as its own process (as ``ros2 run`` does) at each rate.

    The process spins the way ``planner_node.main`` does (``events``: the EventsExecutor, else
    ``rclpy.spin``); its ticks and late ticks are read from its ``diagnostics`` (every second)
    by a listener in this process on a domain of its own. With 100 obstacles and a target.

    :return: per rate the expected and counted ticks and the late ticks (a gap of more than
        1.5 periods, counted by the planner); the highest rate with the expected count and no
        late tick
    """
    import random
    import signal
    import subprocess

    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped

    from chase_planner.bench.nodes import _target_pose
    from chase_planner.ros import qos

    domain = random.Random(os.getpid() ^ time.time_ns()).randint(101, 200)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    saved = {k: os.environ.get(k) for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')}
    os.environ.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    trials = []
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        for rate in rates:
            _LOG.info('fleet: planner main() at %g Hz, %s', rate,
                      'EventsExecutor' if events else 'rclpy.spin')
            proc = subprocess.Popen(
                [sys.executable, '-c', _MAIN, 'events' if events else 'spin', '--ros-args',
                 '--log-level', 'warn', '-p', f'tick_rate:={rate}', '-p', 'chaser_speed:=1.0',
                 '-p', f'map_file:={map_file}', '-p', 'start_x:=-2.0', '-p', 'start_y:=0.5'],
                env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            node = rclpy.create_node('probe', context=ctx)
            ex = SingleThreadedExecutor(context=ctx)
            ex.add_node(node)
            seen: List[Tuple[float, int, int]] = []

            def on_diag(msg, seen=seen):
                v = {kv.key: kv.value for s in msg.status for kv in s.values}
                if 'ticks' in v:
                    seen.append((time.monotonic(), int(v['ticks']), int(v['late_ticks'])))

            node.create_subscription(DiagnosticArray, 'diagnostics', on_diag, 10)
            pub = node.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
            target = _target_pose(40.0, 0.5)
            node.create_timer(0.05, lambda: pub.publish(target))
            _spin_for(ex, warm_up)
            first = len(seen)
            _spin_for(ex, seconds + 1.1)
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(10)
            ex.remove_node(node)
            node.destroy_node()
            ex.shutdown()
            window = seen[max(first, 1) - 1:] if seen else []
            if len(window) < 2:
                trials.append({'rate_hz': rate, 'expected': 0, 'ticks': 0, 'late_ticks': 0,
                               'ok': False})
                continue
            (t0, n0, l0), (t1, n1, l1) = window[0], window[-1]
            # the diagnostics' receipt times bound the window (their latency is ms in 5 s)
            expected = rate * (t1 - t0)
            trials.append({'rate_hz': rate, 'expected': round(expected), 'ticks': n1 - n0,
                           'late_ticks': l1 - l0,
                           'ok': _enough(n1 - n0, expected) and l1 == l0})
    finally:
        rclpy.try_shutdown(context=ctx)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    good = [t['rate_hz'] for t in trials if t['ok']]
    return {'executor': 'events' if events else 'single_threaded', 'trials': trials,
            'max_rate_hz': max(good) if good else 0.0}


def run_fleet_bench(quick: bool = False, node_logs: bool = False, tiny: bool = False) -> Dict:
    """Run the fleet benchmarks and return their numbers (``tiny``: :data:`PLAN_TINY`)."""
    plan = PLAN_TINY if tiny else PLAN_QUICK if quick else PLAN_FULL
    with quiet_node_logs(0, quiet=not node_logs):
        from rclpy.logging import LoggingSeverity, set_logger_level
        if not node_logs:
            set_logger_level('fleet', LoggingSeverity.WARN)
        chasers = bench_chasers(list(plan.chasers), 50.0, plan.seconds, plan.warm_up)
    import tempfile
    from pathlib import Path

    from chase_planner.bench.worlds import grid_map
    with tempfile.TemporaryDirectory() as tmp:
        map_file = str(grid_map(Path(tmp) / 'grid100.geojson', 100))
        mains = [bench_planner_main(map_file, list(plan.main_rates), plan.main_s, events,
                                    plan.main_warm_up) for events in (False, True)]
    _LOG.info('fleet: assignment times %s', plan.sizes)
    assignment = bench_assignment(list(plan.sizes), plan.repeats)
    _LOG.info('fleet: per-tick cost of the fleet rules')
    rules = bench_rules(plan.rule_ticks, plan.rule_chasers)
    load = os.getloadavg() if hasattr(os, 'getloadavg') else (float('nan'),) * 3
    return {'chasers': chasers, 'assignment': assignment, 'rules': rules, 'main': mains,
            'quick': quick,
            'cpus': os.cpu_count(), 'load_average': list(load)}


def to_markdown(result: Dict) -> str:
    """Return the results as a markdown section."""
    ch = result['chasers']
    lines = ['## Fleets (one `fleet` process, one timer)', '',
             'Command: `chase bench --fleet` (or `python -m chase_planner.bench.fleet`).', '',
             'Chasers (each with its own emulated target, open field, robot_radius 0.1 m) served '
             'at {rate_hz:g} Hz by one fleet node pinned to one core, {executor} executor, '
             'without missed ticks (within {tol:g} %): **{max_chasers}**'.format(
                 tol=100 * TICK_TOLERANCE, **ch), '',
             '| chasers | expected ticks | ticks | late ticks | tick mean ms | tick max ms | ok |',
             '|---|---|---|---|---|---|---|']
    lines += ['| {chasers} | {expected} | {ticks} | {late_ticks} | {tick_mean_ms:.2f} | '
              '{tick_max_ms:.2f} | {ok} |'.format(**t) for t in ch['trials']]
    lines += ['', 'Assignment (scipy linear_sum_assignment via `core.assign.solve`, random '
              'n x n costs):', '', '| n x n | median ms | max ms | repeats |', '|---|---|---|---|']
    lines += ['| {size} x {size} | {median_ms:.3f} | {max_ms:.3f} | {repeats} |'.format(**a)
              for a in result['assignment']]
    r = result['rules']
    lines += ['', 'Per-tick cost of the fleet rules ({chasers} chasers, {obstacles} obstacles, '
              'iterative_recovery, {ticks} ticks): the same chases each alone, one Pursuer.tick '
              "{single_tick_us:.0f} us; a chaser's share of a fleet tick "
              '{fleet_every_25_us_per_chaser:.0f} us assigning '
              'every 25 ticks and at every capture ({fleet_every_25_assignments} assignments), '
              '{fleet_every_1_us_per_chaser:.0f} us assigning every tick; the difference is the '
              'assignment (its cost matrix of geodesic times), the separation costs little.'
              .format(**r)]
    for m in result.get('main', []):
        lines += ['', 'The planner run as its own process through its main loop (as `ros2 run '
                  'planner` does), 100 obstacles, spinning with {}: highest tick rate without '
                  'missed ticks **{:g} Hz** (ticks counted from its diagnostics)'.format(
                      'the EventsExecutor (what main() does)' if m['executor'] == 'events'
                      else '`rclpy.spin`', m['max_rate_hz']), '',
                  '| tick rate Hz | expected ticks | ticks | late ticks | ok |',
                  '|---|---|---|---|---|']
        lines += ['| {rate_hz:g} | {expected} | {ticks} | {late_ticks} | {ok} |'.format(**t)
                  for t in m['trials']]
    return '\n'.join(lines + machine_lines(result)) + '\n'


def main(argv: Optional[List[str]] = None) -> int:
    """Run the fleet benchmarks and print them (``--quick`` for a short run, ``--json``)."""
    return bench_main(run_fleet_bench, to_markdown, argv)


if __name__ == '__main__':
    sys.exit(main())
