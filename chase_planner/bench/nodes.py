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

Each run uses its own Context with discovery limited to the process. The nodes log at WARN
during the runs (their INFO lines would drown the progress lines), unless asked otherwise.
"""

from contextlib import contextmanager
from dataclasses import dataclass
import json
import logging
import os
from pathlib import Path
import sys
import tempfile
import time
from typing import Callable, Dict, Iterator, List, Optional, Sequence, Tuple

from chase_planner.bench.worlds import grid_map
from chase_planner.core.status import Status

__all__ = ['NodePlan', 'PLAN_FULL', 'PLAN_QUICK', 'PLAN_TINY', 'TICK_TOLERANCE', 'bench_latency',
           'bench_pairs', 'bench_tick_rate', 'main', 'quiet_node_logs', 'run_node_bench',
           'to_markdown']

_LOG = logging.getLogger(__name__)

#: tick counts within this fraction (and at least two ticks) of the expected count count as
#: "no missed ticks": the edges of the measuring window make an exact count impossible
TICK_TOLERANCE = 0.01
#: node names whose loggers :func:`quiet_node_logs` lowers to WARN (namespaced pairs: pairN)
NODE_NAMES = ('planner', 'target_emulator', 'probe')


@dataclass(frozen=True)
class NodePlan:
    """Windows (seconds, after a warm-up) and steps of one node benchmark run."""

    latency_s: float
    latency_warm_up_s: float
    rates: Tuple[float, ...]
    rate_s: float
    rate_warm_up_s: float
    pairs: Tuple[int, ...]
    pairs_s: float
    pairs_warm_up_s: float


PLAN_FULL = NodePlan(latency_s=10.0, latency_warm_up_s=1.0,
                     rates=(100.0, 250.0, 500.0, 1000.0, 1500.0, 2000.0, 3000.0, 5000.0,
                            10000.0),
                     rate_s=3.0, rate_warm_up_s=0.5,
                     pairs=(5, 10, 15, 20, 30, 40, 50, 60, 80, 100, 150, 200),
                     pairs_s=3.0, pairs_warm_up_s=1.0)
#: a smoke run: every benchmark and executor, short windows, few steps
PLAN_QUICK = NodePlan(latency_s=0.75, latency_warm_up_s=0.25,
                      rates=(100.0, 2000.0), rate_s=0.4, rate_warm_up_s=0.2,
                      pairs=(5,), pairs_s=0.5, pairs_warm_up_s=0.3)
#: a smoke test of the code paths (``chase bench --tiny``): its figures are not measurements
PLAN_TINY = NodePlan(latency_s=0.3, latency_warm_up_s=0.1, rates=(100.0,), rate_s=0.2,
                     rate_warm_up_s=0.1, pairs=(2,), pairs_s=0.2, pairs_warm_up_s=0.1)


def _enough(ticks: int, expected: float) -> bool:
    return ticks >= expected - max(2.0, TICK_TOLERANCE * expected)


@contextmanager
def quiet_node_logs(pairs: int = 0, quiet: bool = True) -> Iterator[None]:
    """
    Lower the benchmark nodes' loggers to WARN for the block; restore them afterwards.

    :param pairs: also the namespaces ``pair0`` .. ``pair<pairs - 1>`` of :func:`bench_pairs`
    :param quiet: False: leave the levels alone
    """
    if not quiet:
        yield
        return
    from rclpy.logging import get_logger_level, LoggingSeverity, set_logger_level
    names = list(NODE_NAMES) + [f'pair{i}' for i in range(pairs)]
    saved = {name: get_logger_level(name) for name in names}
    for name in names:
        set_logger_level(name, LoggingSeverity.WARN)
    try:
        yield
    finally:
        for name, level in saved.items():
            set_logger_level(name, level)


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


def _executor(kind: str, context):
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    from rclpy.executors import SingleThreadedExecutor
    return SingleThreadedExecutor(context=context)


def _close(ex, *nodes) -> None:
    """Take ``nodes`` off the executor, destroy them, shut the executor down."""
    for node in nodes:
        ex.remove_node(node)
        node.destroy_node()
    ex.shutdown()


def _target_pose(x: float, y: float, seq: int = 0):
    """Return a target PoseStamped in the map frame, ``seq`` in ``header.stamp.sec``."""
    from geometry_msgs.msg import PoseStamped
    msg = PoseStamped()
    msg.header.frame_id = 'map'
    msg.header.stamp.sec = seq
    msg.pose.position.x, msg.pose.position.y = x, y
    msg.pose.orientation.w = 1.0
    return msg


def _instrumented_planner(ctx, **params):
    """Return a planner that remembers, per tick, which target it used and when it started."""
    from chase_planner.ros.planner_node import PlannerNode

    class Instrumented(PlannerNode):

        def __init__(self, **kw):
            self.seq = -1
            self.ticks_used: List[Tuple[int, float]] = []
            super().__init__(**kw)

        def _on_target(self, msg):
            self.seq = msg.header.stamp.sec
            super()._on_target(msg)

        def _on_tick(self):
            self.ticks_used.append((self.seq, time.perf_counter()))
            super()._on_tick()

    return Instrumented(context=ctx, parameter_overrides=_overrides(**params))


class _LatencyProbe:
    """A node publishing numbered targets every period and timing the cmd_pose it gets back."""

    def __init__(self, ctx, rate: float) -> None:
        from geometry_msgs.msg import PoseStamped
        from rclpy.node import Node

        from chase_planner.ros import qos

        self.node = Node('probe', context=ctx)
        self.sent: Dict[int, float] = {}
        self.received: List[float] = []
        self._pub = self.node.create_publisher(PoseStamped, 'target/pose',
                                               qos.TARGET_PUB_QOS)
        self.node.create_subscription(PoseStamped, 'chaser/cmd_pose',
                                      lambda msg: self.received.append(time.perf_counter()),
                                      qos.CMD_QOS)
        self.node.create_timer(1.0 / rate, self._publish)

    def _publish(self) -> None:
        seq = len(self.sent) + 1
        msg = _target_pose(40.0, 0.5, seq)
        self.sent[seq] = time.perf_counter()
        self._pub.publish(msg)


def _latencies(ticks: Sequence[Tuple[int, float]], received: Sequence[float],
               sent: Dict[int, float]) -> Tuple[List[float], List[float]]:
    """
    Pair each tick with its cmd_pose; return (end-to-end ms per target, tick-start ms per tick).

    A target counts once, on the first tick that used it.
    """
    e2e, tick_ms = [], []
    seen = set()
    for (seq, t_tick), t_recv in zip(ticks, received):
        tick_ms.append(1e3 * (t_recv - t_tick))
        if seq > 0 and seq not in seen:
            seen.add(seq)
            e2e.append(1e3 * (t_recv - sent[seq]))
    return e2e, tick_ms


def bench_latency(map_file: str, rate: float = 100.0, seconds: float = 10.0,
                  executor: str = 'single_threaded', warm_up: float = 1.0) -> Dict:
    """
    Measure target-pose -> cmd_pose latency at ``rate`` with the obstacles of ``map_file``.

    The probe publishes a target every period with a sequence number in ``header.stamp.sec``
    (the planner ignores stamps); an instrumented planner remembers which target each tick used.

    :param executor: ``single_threaded`` or ``events``
    :param warm_up: seconds spun before the measuring window
    :return: p50 / p99 (ms) end to end and from the tick start, and the sample count
    """
    with _isolated() as ctx:
        ex = _executor(executor, ctx)
        planner = _instrumented_planner(ctx, tick_rate=rate, chaser_speed=1.0,
                                        map_file=map_file, start_x=-2.0, start_y=0.5)
        probe = _LatencyProbe(ctx, rate)
        ex.add_node(planner)
        ex.add_node(probe.node)
        _spin_for(ex, warm_up)
        start_tick = len(planner.ticks_used)
        _spin_for(ex, seconds)
        _spin_for(ex, 0.1)
        e2e, tick_ms = _latencies(planner.ticks_used[start_tick:], probe.received[start_tick:],
                                  probe.sent)
        obstacles = len(planner.world.obstacles)
        _close(ex, planner, probe.node)
    return {'rate_hz': rate, 'executor': executor, 'obstacles': obstacles,
            'samples': len(e2e),
            'e2e_p50_ms': _percentile(e2e, 50), 'e2e_p99_ms': _percentile(e2e, 99),
            'tick_p50_ms': _percentile(tick_ms, 50), 'tick_p99_ms': _percentile(tick_ms, 99)}


def bench_tick_rate(map_file: str, rates: List[float], seconds: float = 3.0,
                    executor: str = 'single_threaded', warm_up: float = 0.5) -> Dict:
    """
    Run the planner at each rate with the obstacles of ``map_file``; count the ticks.

    :param executor: ``single_threaded`` or ``events``
    :param warm_up: seconds spun at each rate before its measuring window
    :return: per rate the expected and actual ticks; the highest rate without missed ticks
        and the most ticks per second reached (the node's capacity)
    """
    from geometry_msgs.msg import PoseStamped
    from rclpy.node import Node

    from chase_planner.ros import qos
    from chase_planner.ros.planner_node import PlannerNode

    trials = []
    with _isolated() as ctx:
        for k, rate in enumerate(rates, 1):
            _LOG.info('nodes: tick rate %g Hz (%d/%d), %s executor', rate, k, len(rates),
                      executor)
            ex = _executor(executor, ctx)
            planner = PlannerNode(context=ctx, parameter_overrides=_overrides(
                tick_rate=rate, chaser_speed=1.0, map_file=map_file, start_x=-2.0,
                start_y=0.5))
            probe = Node('probe', context=ctx)
            pub = probe.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
            cmds = [0]
            probe.create_subscription(PoseStamped, 'chaser/cmd_pose',
                                      lambda m: cmds.__setitem__(0, cmds[0] + 1), qos.CMD_QOS)
            target = _target_pose(40.0, 0.5)
            probe.create_timer(0.01, lambda: pub.publish(target))
            ex.add_node(planner)
            ex.add_node(probe)
            _spin_for(ex, warm_up)
            t0, n0 = time.monotonic(), planner.counts['ticks']
            _spin_for(ex, seconds)
            t1, n1 = time.monotonic(), planner.counts['ticks']
            expected = rate * (t1 - t0)
            trials.append({'rate_hz': rate, 'expected': round(expected), 'ticks': n1 - n0,
                           'ticks_per_s': round((n1 - n0) / (t1 - t0), 1),
                           'status': planner.status, 'errors': planner.counts['tick_errors'],
                           'ok': _enough(n1 - n0, expected)})
            _close(ex, planner, probe)
            if trials[-1]['ticks'] < 0.5 * expected:
                break
    good = [t['rate_hz'] for t in trials if t['ok']]
    return {'executor': executor, 'trials': trials, 'max_rate_hz': max(good) if good else 0.0,
            'capacity_hz': max(t['ticks_per_s'] for t in trials)}


def bench_pairs(counts: List[int], rate: float = 50.0, seconds: float = 3.0,
                map_file: str = '', executor: str = 'single_threaded',
                warm_up: float = 1.0) -> Dict:
    """
    Run N namespaced planner + emulator pairs at ``rate`` in one executor, one core.

    :param executor: ``single_threaded`` (what ``rclpy.spin`` uses) or ``events`` (rclpy's
        experimental EventsExecutor)
    :param warm_up: seconds spun with each N before its measuring window
    :return: per N the worst pair's tick count; the largest N with no missed ticks
    """
    from chase_planner.ros.planner_node import PlannerNode
    from chase_planner.ros.target_emulator_node import TargetEmulatorNode

    trials = []
    for k, n in enumerate(counts, 1):
        _LOG.info('nodes: %d pairs at %g Hz (%d/%d), %s executor', n, rate, k, len(counts),
                  executor)
        with _isolated(pin_one_core=True) as ctx:
            ex = _executor(executor, ctx)
            pairs = []
            for i in range(n):
                ns = f'/pair{i}'
                # no obstacle_map here: plan at once (docs/design.md section 17)
                planner = PlannerNode(context=ctx, namespace=ns, parameter_overrides=_overrides(
                    tick_rate=rate, chaser_speed=0.5, map_file=map_file,
                    wait_for_obstacles=False))
                emulator = TargetEmulatorNode(context=ctx, namespace=ns,
                                              parameter_overrides=_overrides(
                                                  rate=rate, max_speed=0.5, start_x=10.0,
                                                  start_y=5.0, seed=i))
                ex.add_node(planner)
                ex.add_node(emulator)
                pairs.append((planner, emulator))
            _spin_for(ex, warm_up)
            t0 = time.monotonic()
            p0 = [(p.counts['ticks'], e.steps) for p, e in pairs]
            _spin_for(ex, seconds)
            t1 = time.monotonic()
            expected = rate * (t1 - t0)
            worst = min(min(p.counts['ticks'] - a, e.steps - b) for (p, e), (a, b)
                        in zip(pairs, p0))
            lost = sum(1 for p, _ in pairs if p.status in (Status.TARGET_LOST, Status.IDLE))
            trials.append({'pairs': n, 'expected': round(expected), 'worst_ticks': worst,
                           'pairs_without_target': lost,
                           'ok': _enough(worst, expected) and not lost})
            _close(ex, *(node for pair in pairs for node in pair))
        if not trials[-1]['ok']:
            break
    good = [t['pairs'] for t in trials if t['ok']]
    return {'rate_hz': rate, 'executor': executor, 'trials': trials,
            'max_pairs': max(good) if good else 0}


def run_node_bench(quick: bool = False, node_logs: bool = False, tiny: bool = False) -> Dict:
    """
    Run the three node benchmarks and return their numbers.

    :param quick: shorter windows and fewer steps (:data:`PLAN_QUICK`, for a smoke run)
    :param node_logs: leave the nodes' loggers at their levels (default: WARN during the runs)
    :param tiny: the smallest run (:data:`PLAN_TINY`, a smoke test)
    """
    plan = PLAN_TINY if tiny else PLAN_QUICK if quick else PLAN_FULL
    with quiet_node_logs(max(plan.pairs), quiet=not node_logs):
        with tempfile.TemporaryDirectory() as tmp:
            map_file = grid_map(Path(tmp) / 'grid100.geojson', 100)
            latency = {}
            for key, ex in (('latency', 'single_threaded'), ('latency_events', 'events')):
                _LOG.info('nodes: latency at 100 Hz, 100 obstacles, %s executor, %g s', ex,
                          plan.latency_s)
                latency[key] = bench_latency(map_file, 100.0, plan.latency_s, ex,
                                             warm_up=plan.latency_warm_up_s)
            tick = bench_tick_rate(map_file, list(plan.rates), plan.rate_s,
                                   warm_up=plan.rate_warm_up_s)
            tick_events = bench_tick_rate(map_file, list(plan.rates), plan.rate_s, 'events',
                                          warm_up=plan.rate_warm_up_s)
        pairs = bench_pairs(list(plan.pairs), 50.0, plan.pairs_s,
                            warm_up=plan.pairs_warm_up_s)
        pairs_events = bench_pairs(list(plan.pairs), 50.0, plan.pairs_s, executor='events',
                                   warm_up=plan.pairs_warm_up_s)
    load = os.getloadavg() if hasattr(os, 'getloadavg') else (float('nan'),) * 3
    return {'latency': latency['latency'], 'latency_events': latency['latency_events'],
            'tick_rate': tick, 'tick_rate_events': tick_events, 'pairs': pairs,
            'pairs_events': pairs_events, 'quick': quick, 'cpus': os.cpu_count(),
            'load_average': list(load)}


def to_markdown(result: Dict) -> str:
    """Return the results as a markdown section."""
    lat = result['latency']
    lines = [
        '## Nodes (in-process, rclpy + Fast DDS)', '',
        'Command: `chase bench --nodes` (or `python -m chase_planner.bench.nodes`).', '',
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
    return '\n'.join(lines + machine_lines(result)) + '\n'


def machine_lines(result: Dict) -> List[str]:
    """Return the report's line on the machine (CPUs, load average at the end), if measured."""
    load = result.get('load_average')
    if not load:
        return []
    return ['', 'Machine: {} CPUs, load average at the end {:.2f} / {:.2f} / {:.2f} '
            '(other work shares it).'.format(result.get('cpus'), *load)]


def bench_main(run: Callable[..., Dict], to_markdown: Callable[[Dict], str],
               argv: Optional[List[str]] = None) -> int:
    """Run a benchmark and print it: markdown, or JSON with ``--json``; ``--quick`` is short."""
    argv = sys.argv[1:] if argv is None else argv
    result = run(quick='--quick' in argv)
    print(json.dumps(result, indent=1) if '--json' in argv else to_markdown(result))
    return 0


def main(argv: Optional[List[str]] = None) -> int:
    """Run the node benchmarks and print them (``--quick`` for a short run, ``--json``)."""
    return bench_main(run_node_bench, to_markdown, argv)


if __name__ == '__main__':
    sys.exit(main())
