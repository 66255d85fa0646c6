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
Recorder benchmarks: throughput without drops, and losses after SIGKILL.

``chase bench --recorder`` calls :func:`run_recorder_bench`, which runs :func:`throughput` and
:func:`kill_trials`; each returns plain numbers. The recorder runs as its own process (as in
use) on a random domain id with discovery limited to this host; this process publishes.
"""

import logging
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from typing import Any, Dict, List, Optional, Sequence

__all__ = ['RATES', 'kill_trials', 'run_recorder_bench', 'throughput', 'to_markdown']

_LOG = logging.getLogger(__name__)

#: message rates tried by :func:`throughput`, messages/s (0: as fast as possible)
RATES = (10000, 20000, 30000, 0)


class _Env:
    """A domain id and discovery range for one benchmark, restored afterwards."""

    def __init__(self) -> None:
        self.domain = random.Random(os.getpid() ^ time.time_ns()).randint(1, 200)
        self._saved: Dict[str, Optional[str]] = {}

    def __enter__(self) -> '_Env':
        for k, v in (('ROS_DOMAIN_ID', str(self.domain)),
                     ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')):
            self._saved[k] = os.environ.get(k)
            os.environ[k] = v
        return self

    def __exit__(self, *exc: object) -> None:
        for k, v in self._saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _start_recorder(out: str, topic: str) -> subprocess.Popen:
    cmd = [sys.executable, '-m', 'chase_planner.ros.recorder_node', '--ros-args',
           '-p', f'output:={out}', '-p', f'topics:=[{topic}]', '--log-level', 'warn']
    return subprocess.Popen(cmd, env=dict(os.environ), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)


class _Publisher:
    """
    Publishers of numbered std_msgs/String messages, a new topic per trial.

    A new topic per trial, because a SIGKILLed recorder's reader stays matched until its
    lease expires: on the old topic the next recorder would seem subscribed at once.
    """

    def __init__(self, domain: int) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from std_msgs.msg import String

        self.String = String
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node('bench_publisher', context=self.ctx)
        self.qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = None
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)

    def topic(self, name: str) -> None:
        """Publish on ``name`` from now on."""
        if self.pub is not None:
            self.node.destroy_publisher(self.pub)
        self.pub = self.node.create_publisher(self.String, name, self.qos)

    def wait_subscribed(self, timeout: float = 20.0) -> bool:
        deadline = time.monotonic() + timeout
        while self.pub.get_subscription_count() < 1:
            if time.monotonic() > deadline:
                return False
            self.ex.spin_once(timeout_sec=0.02)
        self.ex.spin_once(timeout_sec=0.2)  # let the match settle on both sides
        return True

    def warm_up(self, bag: str, timeout: float = 20.0) -> bool:
        """
        Publish ``-1`` messages until the recorder has flushed a chunk holding some.

        Discovery is not symmetric: the publisher may see the recorder's reader before the
        recorder accepts its samples. The kill trials measure what a *recording* recorder loses,
        so their clock starts once the recorder demonstrably writes.
        """
        mcap = os.path.join(bag, os.path.basename(bag) + '.mcap')
        size = None
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.pub.publish(self.String(data='-1'))
            self.ex.spin_once(timeout_sec=0.01)
            if os.path.exists(mcap):
                now = os.path.getsize(mcap)
                if size is None:
                    size = now
                elif now > size:
                    return True
        return False

    def close(self) -> None:
        import rclpy
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def _count(bag: str) -> List[int]:
    from chase_planner.io.bag import read_messages
    return [n for n in (int(m.decode().data) for m in read_messages(bag)) if n >= 0]


def throughput(messages: int = 100000, rates: Sequence[int] = RATES) -> Dict[str, Any]:
    """
    Publish ``messages`` at each rate to a recorder process and count what its bag holds.

    :param messages: messages per trial
    :param rates: publishing rates to try, messages/s (0: unpaced)
    :return: per trial the offered rate, the achieved rate and the messages lost, plus
        ``best_without_drops``: the highest achieved rate of a trial that lost nothing
    """
    from rclpy.duration import Duration

    trials = []
    tmp = tempfile.mkdtemp(prefix='chase-bench-')
    try:
        with _Env() as env:
            pub = _Publisher(env.domain)
            try:
                for i, rate in enumerate(rates):
                    _LOG.info('recorder: throughput, %s messages at %s msg/s (%d/%d)',
                              f'{messages:,}', f'{rate:,}' if rate else 'unpaced', i + 1,
                              len(rates))
                    out = os.path.join(tmp, f'tp{i}')
                    pub.topic(f'bench_tp{i}')
                    proc = _start_recorder(out, f'bench_tp{i}')
                    try:
                        if not pub.wait_subscribed():
                            raise RuntimeError('the recorder did not subscribe within 20 s')
                        t0 = time.perf_counter()
                        for n in range(messages):
                            if rate:
                                lag = t0 + n / rate - time.perf_counter()
                                if lag > 0.0005:
                                    time.sleep(lag)  # pacing the publisher, not waiting
                            pub.pub.publish(pub.String(data=str(n)))
                        elapsed = time.perf_counter() - t0
                        pub.pub.wait_for_all_acked(Duration(seconds=10))
                        time.sleep(0.5)
                        proc.send_signal(signal.SIGINT)
                        proc.wait(30)
                    finally:
                        if proc.poll() is None:
                            proc.kill()
                            proc.wait(10)
                    got = _count(out)
                    trials.append({'offered_rate': rate or None,
                                   'achieved_rate': messages / elapsed,
                                   'messages': messages, 'recorded': len(got),
                                   'lost': messages - len(set(got)),
                                   'in_order': got == sorted(got)})
            finally:
                pub.close()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    clean = [t['achieved_rate'] for t in trials if t['lost'] == 0]
    return {'trials': trials, 'best_without_drops': max(clean) if clean else 0.0}


def kill_trials(trials: int = 20, rate: float = 500.0, min_s: float = 1.0,
                max_s: float = 4.0, seed: Optional[int] = None) -> Dict[str, Any]:
    """
    SIGKILL a recording recorder at a random moment, repair its bag, count the losses.

    The clock starts once the recorder has flushed its first messages (see ``warm_up``).

    :param trials: number of kills
    :param rate: messages/s published meanwhile
    :param min_s: earliest kill, seconds after the recorder subscribed
    :param max_s: latest kill
    :param seed: seed of the kill moments
    :return: per trial the published, recovered and lost counts, the age of the oldest lost
        message at the kill (s) and whether repair succeeded; totals
    """
    from chase_planner.io.bag import repair_bag

    rng = random.Random(seed)
    results = []
    tmp = tempfile.mkdtemp(prefix='chase-bench-')
    try:
        with _Env() as env:
            pub = _Publisher(env.domain)
            try:
                for i in range(trials):
                    _LOG.info('recorder: SIGKILL trial %d/%d at %g msg/s', i + 1, trials, rate)
                    out = os.path.join(tmp, f'kill{i}')
                    pub.topic(f'bench_kill{i}')
                    proc = _start_recorder(out, f'bench_kill{i}')
                    sent: List[float] = []
                    try:
                        if not (pub.wait_subscribed() and pub.warm_up(out)):
                            raise RuntimeError('the recorder did not record within 20 s')
                        run_for = rng.uniform(min_s, max_s)
                        t0 = time.monotonic()
                        while time.monotonic() - t0 < run_for:
                            pub.pub.publish(pub.String(data=str(len(sent))))
                            sent.append(time.monotonic())
                            pub.ex.spin_once(timeout_sec=max(0.0, t0 + len(sent) / rate
                                                             - time.monotonic()))
                        proc.send_signal(signal.SIGKILL)
                        killed = time.monotonic()
                        proc.wait(10)
                    finally:
                        if proc.poll() is None:
                            proc.kill()
                            proc.wait(10)
                    try:
                        repair_bag(out)
                        got = set(_count(out))
                        repaired = True
                    except Exception:  # noqa: B902  (a failed repair is a result here)
                        got, repaired = set(), False
                    lost = [n for n in range(len(sent)) if n not in got]
                    oldest = max((killed - sent[n] for n in lost), default=0.0)
                    results.append({'run_s': run_for, 'published': len(sent),
                                    'recovered': len(got), 'lost': len(lost),
                                    'lost_before_last_second': sum(
                                        1 for n in lost if killed - sent[n] > 1.0),
                                    'oldest_lost_age_s': oldest, 'repaired': repaired})
            finally:
                pub.close()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return {'trials': results,
            'all_repaired': all(r['repaired'] for r in results),
            'lost_before_last_second': sum(r['lost_before_last_second'] for r in results),
            'max_oldest_lost_age_s': max((r['oldest_lost_age_s'] for r in results),
                                         default=0.0),
            'mean_lost': sum(r['lost'] for r in results) / max(1, len(results))}


def run_recorder_bench(quick: bool = False, tiny: bool = False) -> Dict[str, Any]:
    """
    Measure throughput and SIGKILL losses (the figures of the benchmark report).

    :param quick: one throughput trial at 20,000 msg/s, one short kill trial
    :param tiny: a smoke test: 2,000 messages at 2,000 msg/s, one short kill trial
    """
    if tiny:
        return {'throughput': throughput(messages=2000, rates=(2000,)),
                'kill': kill_trials(trials=1, min_s=0.3, max_s=0.5, seed=1)}
    if quick:
        return {'throughput': throughput(messages=20000, rates=(20000,)),
                'kill': kill_trials(trials=1, min_s=0.5, max_s=1.0, seed=1)}
    return {'throughput': throughput(), 'kill': kill_trials(seed=1)}


def to_markdown(r: Dict[str, Any]) -> str:
    """Render the recorder figures as a section of the benchmark report."""
    tp, kill = r['throughput'], r['kill']
    lines = ['## Recorder (`chase bench --recorder`)', '',
             'A publisher in this process, the recorder in its own process, std_msgs/String.', '',
             '| offered msg/s | achieved msg/s | messages | lost | in order |',
             '|---|---|---|---|---|']
    for t in tp['trials']:
        offered = f'{t["offered_rate"]:,}' if t['offered_rate'] else 'unpaced'
        lines.append(f'| {offered} | {t["achieved_rate"]:,.0f} | {t["messages"]:,} | '
                     f'{t["lost"]:,} | {t["in_order"]} |')
    lines += ['', f'Highest rate without drops: {tp["best_without_drops"]:,.0f} msg/s '
              '(goal >= 20,000).', '',
              f'SIGKILL at a random moment, {len(kill["trials"])} trials at 500 msg/s: '
              f'every bag repairable: {kill["all_repaired"]}; messages lost that were '
              f'published more than 1 s before the kill: {kill["lost_before_last_second"]}; '
              f'oldest lost message {kill["max_oldest_lost_age_s"]:.2f} s old; mean lost '
              f'{kill["mean_lost"]:.0f} (goal: none before the last second).', '']
    return '\n'.join(lines)


if __name__ == '__main__':  # pragma: no cover
    import json
    what = sys.argv[1] if len(sys.argv) > 1 else 'all'
    if what in ('throughput', 'all'):
        print(json.dumps(throughput()))
    if what in ('kill', 'all'):
        print(json.dumps(kill_trials(seed=1)))
