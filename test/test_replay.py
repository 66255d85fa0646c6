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
``chase replay``: every committed sample bag is reproduced by the current core.

The samples are named here, never found by listing ``bags/``: what a user records there
(``make demo``, a recorder run) is theirs, ignored by git and never read by the tests.
"""

import json
from pathlib import Path
import shutil
import subprocess
from typing import List

from chase_planner import cli
from chase_planner.commands.replay import replay_bag
from chase_planner.io.bag import bag_topics, BagWriter, read_messages, typestore
import pytest
from rosbags.typesys.stores.ros2_jazzy import std_msgs__msg__String as String

ROOT = Path(__file__).resolve().parent.parent
BAGS = ROOT / 'bags'
#: the committed sample bags: each scenario chased with each of the paper's two methods
SAMPLE_NAMES = tuple(f'{scenario}-{method}' for scenario in ('pendulum', 'enclosure')
                     for method in ('shortest_leap', 'iterative_recovery'))


def sample_bags(bags: Path = BAGS) -> List[Path]:
    """Return the committed sample bags under ``bags``, whatever else lies there."""
    return [bags / name for name in SAMPLE_NAMES]


SAMPLES = sample_bags()


def test_the_samples_are_committed():
    for p in SAMPLES:
        assert (p / 'metadata.yaml').is_file(), p
        assert sum(f.stat().st_size for f in p.iterdir()) < 300_000, p


def test_a_users_bags_are_not_samples(tmp_path):
    """A demo run and the README's recorder run under bags/ change nothing for the tests."""
    for name in SAMPLE_NAMES:
        shutil.copytree(BAGS / name, tmp_path / name)
    for stray in ('demo-pendulum-shortest_leap-20261214T172501Z', 'run1',
                  '2026-12-14T16-40-05Z'):
        shutil.copytree(BAGS / SAMPLE_NAMES[0], tmp_path / stray)
    assert sample_bags(tmp_path) == [tmp_path / name for name in SAMPLE_NAMES]


def _git(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(['git', '-C', str(ROOT), *args], capture_output=True, text=True,
                          timeout=30)


def test_the_samples_are_the_tracked_bags():
    """Every bag git tracks is a sample, and a user's runs under bags/ are ignored by git."""
    try:
        tracked = _git('ls-files', 'bags')
    except (OSError, subprocess.TimeoutExpired):
        pytest.skip('git is not available')
    if tracked.returncode != 0:
        pytest.skip('not a git checkout')
    bags = {Path(f).parts[1] for f in tracked.stdout.split() if f.endswith('/metadata.yaml')}
    assert bags == set(SAMPLE_NAMES)
    user_runs = ['bags/run1/run1.mcap', 'bags/demo-pendulum-shortest_leap-20261214T172501Z.png',
                 'bags/2026-12-14T16-40-05Z/metadata.yaml']
    ignored = _git('check-ignore', '--no-index', *user_runs)
    assert ignored.stdout.split() == user_runs, ignored.stderr
    samples = [f'bags/{name}/metadata.yaml' for name in SAMPLE_NAMES]
    assert _git('check-ignore', '--no-index', *samples).stdout == ''


@pytest.mark.parametrize('bag', SAMPLES, ids=[p.name for p in SAMPLES])
def test_replay_reproduces_recorded_cmd_pose(bag, capsys):
    assert cli.main(['replay', str(bag)]) == 0
    line = json.loads(capsys.readouterr().out)
    assert line['reproduced'] is True
    assert line['max_deviation'] <= 1e-6
    assert line['ticks'] > 0
    assert line['method'] == bag.name.split('-', 1)[1]


def _doctored(src: Path, dst: Path, **changes) -> None:
    """Copy a bag with some recorded planner parameters changed."""
    conns = bag_topics(src)
    w = BagWriter(dst)
    out = {t: w.add_topic(t, c.msgtype, c.ext.offered_qos_profiles) for t, c in conns.items()}
    for m in read_messages(src):
        data = m.data
        if m.topic.endswith('chase/params'):
            values = json.loads(m.decode().data)
            values.update(changes)
            data = bytes(typestore().serialize_cdr(String(data=json.dumps(values)),
                                                   'std_msgs/msg/String'))
        w.write(out[m.topic], m.timestamp, data)
    w.close()


def test_replay_detects_a_changed_planner(tmp_path, capsys):
    src = BAGS / 'pendulum-shortest_leap'
    dst = tmp_path / 'changed'
    params = json.loads(next(m for m in read_messages(src)
                             if m.topic.endswith('chase/params')).decode().data)
    _doctored(src, dst, chaser_speed=params['chaser_speed'] * 0.9)
    assert cli.main(['replay', str(dst)]) == 1
    line = json.loads(capsys.readouterr().out)
    assert line['reproduced'] is False and line['max_deviation'] > 0.01
    assert replay_bag(str(dst), tolerance=1.0).max_deviation == line['max_deviation']


def test_replay_needs_the_params(tmp_path, capsys):
    src = BAGS / 'pendulum-shortest_leap'
    dst = tmp_path / 'noparams'
    conns = {t: c for t, c in bag_topics(src).items() if not t.endswith('chase/params')}
    w = BagWriter(dst)
    out = {t: w.add_topic(t, c.msgtype, c.ext.offered_qos_profiles) for t, c in conns.items()}
    for m in read_messages(src, list(conns)):
        w.write(out[m.topic], m.timestamp, m.data)
    w.close()
    assert cli.main(['replay', str(dst)]) == 2
    assert 'chase/params' in capsys.readouterr().err


def test_replay_of_a_bag_recorded_mid_run_starts_from_its_first_command(tmp_path):
    src = BAGS / 'pendulum-shortest_leap'
    dst = tmp_path / 'midrun'
    conns = bag_topics(src)
    w = BagWriter(dst)
    out = {t: w.add_topic(t, c.msgtype, c.ext.offered_qos_profiles) for t, c in conns.items()}
    skipped = 0
    for m in read_messages(src, list(conns)):
        if m.topic.endswith('chaser/cmd_pose') and skipped < 12:
            skipped += 1                     # the recorder started while the chase ran
            continue
        w.write(out[m.topic], m.timestamp, m.data)
    w.close()
    result = replay_bag(str(dst))
    assert any('mid-run' in n for n in result.notes)
    assert result.max_deviation < 0.5        # a pendulum flip or two at most, not metres
