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

"""The recorder as a process: SIGINT/SIGTERM close the bag, a SIGKILLed bag is repairable."""

import os
import random
import signal
import subprocess
import sys
import time
from typing import List, Tuple

from chase_planner import cli
from chase_planner.io.bag import BagError, read_messages
import pytest
import rclpy
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_helpers import spin_until
from std_msgs.msg import String

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


@pytest.fixture
def context(host_context):
    """Return the Context on the test's own domain (these nodes talk to its subprocesses)."""
    return host_context


def start_recorder(out) -> subprocess.Popen:
    cmd = [sys.executable, '-m', 'chase_planner.ros.recorder_node', '--ros-args',
           '-p', f'output:={out}', '-p', 'topics:=[seq]']
    return subprocess.Popen(cmd, env=dict(os.environ), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def _publisher(context) -> Tuple[object, object, SingleThreadedExecutor]:
    node = rclpy.create_node('seq_publisher', context=context)
    pub = node.create_publisher(String, 'seq', RELIABLE)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    return node, pub, ex


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.kill()
        proc.wait(10)


@pytest.mark.parametrize('signum', [signal.SIGTERM, signal.SIGINT])
def test_signal_leaves_complete_bag(context, tmp_path, signum):
    out = tmp_path / 'bag'
    node, pub, ex = _publisher(context)
    proc = start_recorder(out)
    try:
        assert spin_until(ex, lambda: pub.get_subscription_count() == 1), proc.stdout
        for i in range(300):
            pub.publish(String(data=str(i)))
        # every message is in the recorder's middleware queue: acknowledged by its reader
        assert pub.wait_for_all_acked(Duration(seconds=10))
        proc.send_signal(signum)
        output, _ = proc.communicate(timeout=15)
    finally:
        _stop(proc)
        node.destroy_node()
    assert proc.returncode == 0, output
    assert [m.decode().data for m in read_messages(out)] == [str(i) for i in range(300)]
    assert (out / 'metadata.yaml').is_file()


def test_sigkill_bag_repaired_loses_at_most_last_second(context, tmp_path, capsys):
    out = tmp_path / 'bag'
    node, pub, ex = _publisher(context)
    proc = start_recorder(out)
    sent: List[float] = []
    try:
        assert spin_until(ex, lambda: pub.get_subscription_count() == 1), proc.stdout
        # the clock starts once the recorder demonstrably writes (a flushed chunk holds 'w')
        mcap = out / 'bag.mcap'
        sizes = []

        def flushed() -> bool:
            pub.publish(String(data='w'))
            sizes.append(mcap.stat().st_size if mcap.exists() else 0)
            base = next((x for x in sizes if x), 0)
            return 0 < base < sizes[-1]

        assert spin_until(ex, flushed)
        run_for = random.uniform(1.5, 3.0)
        start = time.monotonic()
        while time.monotonic() - start < run_for:
            pub.publish(String(data=str(len(sent))))
            sent.append(time.monotonic())
            ex.spin_once(timeout_sec=0.005)  # about 200 messages per second
        proc.send_signal(signal.SIGKILL)
        killed_at = time.monotonic()
        proc.wait(10)
    finally:
        _stop(proc)
        node.destroy_node()
    with pytest.raises(BagError):
        list(read_messages(out))  # a killed writer leaves no readable bag ...
    capsys.readouterr()
    assert cli.main(['bag-repair', str(out)]) == 0  # ... until it is repaired
    assert 'repaired' in capsys.readouterr().out
    got = [int(d) for d in (m.decode().data for m in read_messages(out)) if d != 'w']
    assert got == list(range(len(got)))  # a prefix, in order, nothing invented
    older = sum(1 for t in sent if t < killed_at - 1.0)
    assert len(got) >= older, f'{len(got)} recovered, {older} published over a second earlier'


def test_refuses_existing_output_with_message(domain, tmp_path):
    out = tmp_path / 'bag'
    out.mkdir()
    proc = start_recorder(out)
    output, _ = proc.communicate(timeout=30)
    assert proc.returncode == 2
    assert 'exists already' in output
    assert list(out.iterdir()) == []
