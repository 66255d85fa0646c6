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
Benchmarks of the nodes in one process (``chase bench --nodes``); numbers, never asserts.

* latency: a target pose published -> the cmd_pose whose tick used it, p50 / p99, at 100 Hz
  with 100 obstacles; reported end to end (includes the wait for the next tick, at most one
  period) and from the start of that tick (what the node adds);
* the highest tick rate the planner sustains with 100 obstacles without missed ticks;
* how many chaser/target pairs (planner + emulator) one process serves at 50 Hz on one core.

Each run uses its own Context with discovery limited to the process.
"""

from contextlib import contextmanager
import json
import os
from pathlib import Path
import sys
import tempfile
import time
from typing import Dict, Iterator, List, Optional

#: tick counts within this fraction (and at least two ticks) of the expected count count as
#: "no missed ticks": the edges of the measuring window make an exact count impossible
TICK_TOLERANCE = 0.01


def _enough(ticks: int, expected: float) -> bool:
    return ticks >= expected - max(2.0, TICK_TOLERANCE * expected)


@contextmanager
def _isolated(pin_one_core: bool = False) -> Iterator[object]:
    """Yield an initialized Context whose DDS participant only sees this process."""
    saved_env = os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'OFF'
    saved_cpus = os.sched_getaffinity(0) if hasattr(os, 'sched_getaffinity') else None
    if pin_one_core and saved_cpus:
        os.sched_setaffinity(0, {max(saved_cpus)})
    import rclpy
    from rclpy.context import Context
    context = Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)
        if saved_cpus:
            os.sched_setaffinity(0, saved_cpus)
        if saved_env is None:
            os.environ.pop('ROS_AUTOMATIC_DISCOVERY_RANGE', None)
        else:
            os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = saved_env


def grid_map(path: Path, n: int = 100) -> str:
    """
    Write a map of ``n`` unit squares on a 3 m grid; return its path.

    The chaser starts at (-2, 0.5) and the target at (3 * sqrt(n) + 2, 0.5): the straight line
    between them runs through the first row of squares, so the planner keeps avoiding.
    """
    side = max(1, int(round(n ** 0.5)))
    feats = []
    for k in range(n):
        x, y = 3.0 * (k % side), 3.0 * (k // side)
        ring = [[x, y], [x + 1, y], [x + 1, y + 1], [x, y + 1], [x, y]]
        feats.append({'type': 'Feature', 'properties': {'id': f'sq{k}'},
                      'geometry': {'type': 'Polygon', 'coordinates': [ring]}})
    path.write_text(json.dumps({'type': 'FeatureCollection', 'features': feats}))
    return str(path)


def _percentile(values: List[float], q: float) -> float:
    if not values:
        return float('nan')
    s = sorted(values)
    k = min(len(s) - 1, max(0, int(round(q / 100.0 * (len(s) - 1)))))
    return s[k]


def _spin_for(executor, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.01)


def _overrides(**values):
    from rclpy.parameter import Parameter
    return [Parameter(k, value=v) for k, v in values.items()]


def bench_latency(map_file: str, rate: float = 100.0, seconds: float = 10.0,
                  executor: str = 'single_threaded') -> Dict:
    """
    Measure target-pose -> cmd_pose latency at ``rate`` with the obstacles of ``map_file``.

    The probe publishes a target every period with a sequence number in ``header.stamp.sec``
    (the planner ignores stamps); an instrumented planner remembers which target each tick used.

    :param executor: ``single_threaded`` or ``events``
    :return: p50 / p99 (ms) end to end and from the tick start, and the sample count
    """
    from geometry_msgs.msg import PoseStamped
    from rclpy.node import Node

    from chase_planner.ros import qos
    from chase_planner.ros.planner_node import PlannerNode

    class Instrumented(PlannerNode):

        def __init__(self, **kw):
            self.seq = -1
            self.ticks_used: List = []
            super().__init__(**kw)

        def _on_target(self, msg):
            self.seq = msg.header.stamp.sec
            super()._on_target(msg)

        def _on_tick(self):
            self.ticks_used.append((self.seq, time.perf_counter()))
            super()._on_tick()

    with _isolated() as ctx:
        ex = _executor(executor, ctx)
        planner = Instrumented(context=ctx, parameter_overrides=_overrides(
            tick_rate=rate, chaser_speed=1.0, map_file=map_file, start_x=-2.0, start_y=0.5))
        probe = Node('probe', context=ctx)
        pub = probe.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
        sent: Dict[int, float] = {}
        received: List = []
        state = {'seq': 0}

        def publish():
            state['seq'] += 1
            msg = PoseStamped()
            msg.header.frame_id = 'map'
            msg.header.stamp.sec = state['seq']
            msg.pose.position.x, msg.pose.position.y = 40.0, 0.5
            msg.pose.orientation.w = 1.0
            sent[state['seq']] = time.perf_counter()
            pub.publish(msg)

        def on_cmd(msg):
            received.append(time.perf_counter())

        probe.create_subscription(PoseStamped, 'chaser/cmd_pose', on_cmd, qos.CMD_QOS)
        probe.create_timer(1.0 / rate, publish)
        ex.add_node(planner)
        ex.add_node(probe)
        _spin_for(ex, 1.0)
        start_tick = len(planner.ticks_used)
        _spin_for(ex, seconds)
        _spin_for(ex, 0.1)
        ticks = planner.ticks_used
        e2e, tick_ms = [], []
        seen = set()
        for (seq, t_tick), t_recv in zip(ticks[start_tick:], received[start_tick:]):
            tick_ms.append(1e3 * (t_recv - t_tick))
            if seq > 0 and seq not in seen:
                seen.add(seq)
                e2e.append(1e3 * (t_recv - sent[seq]))
        ex.remove_node(planner)
        ex.remove_node(probe)
        planner.destroy_node()
        probe.destroy_node()
        ex.shutdown()
    return {'rate_hz': rate, 'executor': executor, 'obstacles': len(planner.world.obstacles),
            'samples': len(e2e),
            'e2e_p50_ms': _percentile(e2e, 50), 'e2e_p99_ms': _percentile(e2e, 99),
            'tick_p50_ms': _percentile(tick_ms, 50), 'tick_p99_ms': _percentile(tick_ms, 99)}


def _executor(kind: str, context):
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    from rclpy.executors import SingleThreadedExecutor
    return SingleThreadedExecutor(context=context)


def bench_tick_rate(map_file: str, rates: List[float], seconds: float = 3.0,
                    executor: str = 'single_threaded') -> Dict:
    """
    Run the planner at each rate with the obstacles of ``map_file``; count the ticks.

    :param executor: ``single_threaded`` or ``events``
    :return: per rate the expected and actual ticks; the highest rate without missed ticks
        and the most ticks per second reached (the node's capacity)
    """
    from geometry_msgs.msg import PoseStamped
    from rclpy.node import Node

    from chase_planner.ros import qos
    from chase_planner.ros.planner_node import PlannerNode

    trials = []
    with _isolated() as ctx:
        for rate in rates:
            ex = _executor(executor, ctx)
            planner = PlannerNode(context=ctx, parameter_overrides=_overrides(
                tick_rate=rate, chaser_speed=1.0, map_file=map_file, start_x=-2.0,
                start_y=0.5))
            probe = Node('probe', context=ctx)
            pub = probe.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
            cmds = [0]
            probe.create_subscription(PoseStamped, 'chaser/cmd_pose',
                                      lambda m: cmds.__setitem__(0, cmds[0] + 1), qos.CMD_QOS)
            target = PoseStamped()
            target.header.frame_id = 'map'
            target.pose.position.x, target.pose.position.y = 40.0, 0.5
            target.pose.orientation.w = 1.0
            probe.create_timer(0.01, lambda: pub.publish(target))
            ex.add_node(planner)
            ex.add_node(probe)
            _spin_for(ex, 0.5)
            t0, n0 = time.monotonic(), planner.counts['ticks']
            _spin_for(ex, seconds)
            t1, n1 = time.monotonic(), planner.counts['ticks']
            expected = rate * (t1 - t0)
            trials.append({'rate_hz': rate, 'expected': round(expected), 'ticks': n1 - n0,
                           'ticks_per_s': round((n1 - n0) / (t1 - t0), 1),
                           'status': planner.status, 'errors': planner.counts['tick_errors'],
                           'ok': _enough(n1 - n0, expected)})
            for node in (planner, probe):
                ex.remove_node(node)
                node.destroy_node()
            ex.shutdown()
            if trials[-1]['ticks'] < 0.5 * expected:
                break
    good = [t['rate_hz'] for t in trials if t['ok']]
    return {'executor': executor, 'trials': trials, 'max_rate_hz': max(good) if good else 0.0,
            'capacity_hz': max(t['ticks_per_s'] for t in trials)}


def bench_pairs(counts: List[int], rate: float = 50.0, seconds: float = 3.0,
                map_file: str = '', executor: str = 'single_threaded') -> Dict:
    """
    Run N namespaced planner + emulator pairs at ``rate`` in one executor, one core.

    :param executor: ``single_threaded`` (what ``rclpy.spin`` uses) or ``events`` (rclpy's
        experimental EventsExecutor)
    :return: per N the worst pair's tick count; the largest N with no missed ticks
    """
    from chase_planner.ros.planner_node import PlannerNode
    from chase_planner.ros.target_emulator_node import TargetEmulatorNode

    trials = []
    for n in counts:
        with _isolated(pin_one_core=True) as ctx:
            ex = _executor(executor, ctx)
            pairs = []
            for i in range(n):
                ns = f'/pair{i}'
                planner = PlannerNode(context=ctx, namespace=ns, parameter_overrides=_overrides(
                    tick_rate=rate, chaser_speed=0.5, map_file=map_file))
                emulator = TargetEmulatorNode(context=ctx, namespace=ns,
                                              parameter_overrides=_overrides(
                                                  rate=rate, max_speed=0.5, start_x=10.0,
                                                  start_y=5.0, seed=i))
                ex.add_node(planner)
                ex.add_node(emulator)
                pairs.append((planner, emulator))
            _spin_for(ex, 1.0)
            t0 = time.monotonic()
            p0 = [(p.counts['ticks'], e.steps) for p, e in pairs]
            _spin_for(ex, seconds)
            t1 = time.monotonic()
            expected = rate * (t1 - t0)
            worst = min(min(p.counts['ticks'] - a, e.steps - b) for (p, e), (a, b)
                        in zip(pairs, p0))
            lost = sum(1 for p, _ in pairs if p.status in ('TARGET_LOST', 'IDLE'))
            trials.append({'pairs': n, 'expected': round(expected), 'worst_ticks': worst,
                           'pairs_without_target': lost,
                           'ok': _enough(worst, expected) and not lost})
            for p, e in pairs:
                for node in (p, e):
                    ex.remove_node(node)
                    node.destroy_node()
            ex.shutdown()
        if not trials[-1]['ok']:
            break
    good = [t['pairs'] for t in trials if t['ok']]
    return {'rate_hz': rate, 'executor': executor, 'trials': trials,
            'max_pairs': max(good) if good else 0}


def run_node_bench(quick: bool = False) -> Dict:
    """
    Run the three node benchmarks and return their numbers.

    :param quick: shorter windows and fewer steps (for a smoke run)
    """
    with tempfile.TemporaryDirectory() as tmp:
        map_file = grid_map(Path(tmp) / 'grid100.geojson', 100)
        latency = bench_latency(map_file, 100.0, 3.0 if quick else 10.0)
        latency_events = bench_latency(map_file, 100.0, 3.0 if quick else 10.0, 'events')
        rates = [100.0, 250.0, 500.0, 1000.0, 1500.0, 2000.0, 3000.0, 5000.0, 10000.0]
        tick = bench_tick_rate(map_file, rates, 1.5 if quick else 3.0)
        tick_events = bench_tick_rate(map_file, rates, 1.5 if quick else 3.0, 'events')
    counts = [5, 10, 15, 20, 30, 40, 50, 60, 80, 100, 150, 200]
    pairs = bench_pairs(counts, 50.0, 1.5 if quick else 3.0)
    pairs_events = bench_pairs(counts, 50.0, 1.5 if quick else 3.0, executor='events')
    load = os.getloadavg() if hasattr(os, 'getloadavg') else (float('nan'),) * 3
    return {'latency': latency, 'latency_events': latency_events, 'tick_rate': tick,
            'tick_rate_events': tick_events, 'pairs': pairs, 'pairs_events': pairs_events,
            'quick': quick, 'cpus': os.cpu_count(), 'load_average': list(load)}


def to_markdown(result: Dict) -> str:
    """Return the results as a markdown section."""
    lat = result['latency']
    lines = [
        '## Nodes (in-process, rclpy + Fast DDS)', '',
        'Command: `chase bench --nodes` (or `python -m chase_planner.commands.node_bench`).', '',
        'Latency, target pose published -> the cmd_pose whose tick used it, at '
        '{rate_hz:g} Hz with {obstacles} obstacles:'.format(**lat), '',
        '| executor | measured from | samples | p50 ms | p99 ms |', '|---|---|---|---|---|']
    for key in ('latency', 'latency_events'):
        la = result.get(key)
        if not la:
            continue
        la = dict(la, executor=la.get('executor', 'single_threaded'))
        lines += ['| {executor} | target published (includes the wait for the next tick, <= 1 '
                  'period) | {samples} | {e2e_p50_ms:.3f} | {e2e_p99_ms:.3f} |'.format(**la),
                  '| {executor} | start of the tick that used it (what the node adds) | '
                  '{samples} | {tick_p50_ms:.3f} | {tick_p99_ms:.3f} |'.format(**la)]
    for key in ('tick_rate', 'tick_rate_events'):
        tr = result.get(key)
        if not tr:
            continue
        lines += ['', 'Tick rate with 100 obstacles, {} executor: highest rate without missed '
                  'ticks (within {:g} %, at least 2 ticks, of the expected count) **{:g} Hz**; '
                  'most ticks per second reached **{:g}**'.format(
                      tr.get('executor', 'single_threaded'), 100 * TICK_TOLERANCE,
                      tr['max_rate_hz'], tr.get('capacity_hz', float('nan'))), '',
                  '| tick rate Hz | expected ticks | ticks | ticks/s | ok |',
                  '|---|---|---|---|---|']
        lines += ['| {rate_hz:g} | {expected} | {ticks} | {ticks_per_s} | {ok} |'.format(**t)
                  for t in tr['trials']]
    for key in ('pairs', 'pairs_events'):
        pr = result.get(key)
        if not pr:
            continue
        lines += ['', 'Chaser/target pairs (planner + target_emulator, open field) served by '
                  'one process pinned to one core at {rate_hz:g} Hz with the {executor} '
                  'executor: **{max_pairs}**'.format(**pr), '',
                  '| pairs | expected ticks | worst node ticks | pairs without target | ok |',
                  '|---|---|---|---|---|']
        lines += ['| {pairs} | {expected} | {worst_ticks} | {pairs_without_target} | {ok} |'
                  .format(**t) for t in pr['trials']]
    load = result.get('load_average')
    if load:
        lines += ['', 'Machine: {} CPUs, load average at the end {:.2f} / {:.2f} / {:.2f} '
                  '(other work shares it).'.format(result.get('cpus'), *load)]
    return '\n'.join(lines) + '\n'


def main(argv: Optional[List[str]] = None) -> int:
    """Run the node benchmarks and print them (``--quick`` for a short run, ``--json``)."""
    argv = sys.argv[1:] if argv is None else argv
    result = run_node_bench(quick='--quick' in argv)
    print(json.dumps(result, indent=1) if '--json' in argv else to_markdown(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
