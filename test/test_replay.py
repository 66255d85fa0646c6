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

from bag_helpers import moves, rewrite_bag, stamp_ns, target_matched_late, with_params
from chase_planner import cli
from chase_planner.commands.replay import replay_bag
from chase_planner.io.bag import bag_topics, BagWriter, read_messages, typestore
from chase_planner.io.run import load_run
import pytest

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
    def edit(topic, log_ns, msg):
        return log_ns, (with_params(msg, changes) if topic.endswith('chase/params') else msg)
    rewrite_bag(src, dst, edit)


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


PENDULUM = BAGS / 'pendulum-shortest_leap'


def test_replay_of_a_bag_whose_target_record_starts_after_the_chase(tmp_path, capsys):
    """The recorder received target/pose only after the chaser moved: those ticks are named."""
    bag = tmp_path / 'late-target'
    blind = target_matched_late(PENDULUM, bag, 3)
    assert cli.main(['replay', str(bag)]) == 0
    line = json.loads(capsys.readouterr().out)
    assert line['reproduced'] is True and line['max_deviation'] <= 1e-6
    # the moves without a target, and at most the next tick (the first pose may come late)
    resynced = line['resynced_ticks']
    assert resynced == list(range(blind[0], blind[0] + len(resynced)))
    assert blind[-1] <= resynced[-1] <= blind[-1] + 1
    assert line['ticks'] == len(load_run(bag).cmd) - len(resynced)
    assert any(f'tick(s) {blind[0]}-{blind[-1]} moved the chaser before any target/pose' in n
               and 'target/pose is recorded from' in n for n in line['notes']), line['notes']


def test_replay_detects_a_changed_planner_in_a_bag_whose_target_record_starts_late(
        tmp_path, capsys):
    """Re-synchronising the first ticks does not hide a changed planner."""
    bag = tmp_path / 'late-target-changed'
    params = load_run(PENDULUM).params
    target_matched_late(PENDULUM, bag, 3, chaser_speed=params['chaser_speed'] * 0.9)
    assert cli.main(['replay', str(bag)]) == 1
    line = json.loads(capsys.readouterr().out)
    assert line['reproduced'] is False and line['max_deviation'] > 0.01


@pytest.mark.parametrize('late', [0.06, 0.56, 2.0],
                         ids=['one-tick', 'beyond-target-timeout', 'clock-2s-behind'])
def test_replay_when_target_poses_reach_the_planner_late(tmp_path, late):
    """
    Poses stamped ``late`` s before they reached the planner (a loaded machine, a slow link).

    A pose stamped before a tick may arrive after it, and one that looks older than
    target_timeout by its stamp may have been fresh when it arrived: the planner measures the
    age from the arrival.
    """
    run = load_run(PENDULUM)
    assert run.params['tick_rate'] == 20.0 and run.params['target_timeout'] == 0.5
    shift = int(late * 1e9)
    bag = tmp_path / 'late'

    def edit(topic, log_ns, msg):
        if topic.endswith('target/pose'):
            ns = stamp_ns(msg) - shift
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        return log_ns, msg
    rewrite_bag(PENDULUM, bag, edit)
    result = replay_bag(str(bag))
    assert result.max_deviation <= 1e-6, result
    assert result.ticks == len(run.cmd) and result.resynced == ()


def test_replay_when_the_obstacles_are_logged_after_the_chase_began(tmp_path):
    """A late-matched obstacles subscription logs the transient-local history late."""
    run = load_run(PENDULUM)
    late = run.cmd[moves(run)[-1] - 1].log_ns    # after the last move, wall long passed
    bag = tmp_path / 'late-obstacles'

    def edit(topic, log_ns, msg):
        return (late if topic.endswith('/obstacles') else log_ns), msg
    rewrite_bag(PENDULUM, bag, edit)
    assert all(o.log_ns == late for o in load_run(bag).obstacles)
    result = replay_bag(str(bag))
    assert result.max_deviation <= 1e-6, result
    assert result.resynced == ()


def _namespaced(src: Path, dst: Path, namespaces: List[str], stray: str = '') -> None:
    """Copy a bag with its topics under each of ``namespaces``, and a ``stray`` topic first."""
    conns = bag_topics(src)
    w = BagWriter(dst)
    if stray:   # another robot's target, far away, recorded first
        other = w.add_topic(stray, 'geometry_msgs/msg/PoseStamped')
    out = {(ns, t): w.add_topic(ns + t, c.msgtype, c.ext.offered_qos_profiles)
           for ns in namespaces for t, c in conns.items()}
    for m in read_messages(src):
        for ns in namespaces:
            w.write(out[ns, m.topic], m.timestamp, m.data)
        if stray and m.topic == '/target/pose':
            msg = m.decode()
            msg.pose.position.x += 40.0
            w.write(other, m.timestamp + 1, bytes(typestore().serialize_cdr(msg, m.msgtype)))
    w.close()


def test_replay_reads_the_planners_namespace_only(tmp_path, capsys):
    """Topics of the same name in another namespace belong to another robot."""
    bag = tmp_path / 'robot1'
    _namespaced(PENDULUM, bag, ['/robot1'], stray='/target/pose')
    run = load_run(bag)
    assert run.params['node'] == '/planner' and len(run.targets) == len(load_run(PENDULUM).targets)
    assert all(t.value[0] < 20.0 for t in run.targets)
    assert cli.main(['replay', str(bag)]) == 0
    assert json.loads(capsys.readouterr().out)['max_deviation'] == 0.0
    both = tmp_path / 'two-planners'
    _namespaced(PENDULUM, both, ['/robot1', '/robot2'])
    assert cli.main(['replay', str(both)]) == 2
    err = capsys.readouterr().err
    assert '/robot1/chaser/cmd_pose' in err and '/robot2/chaser/cmd_pose' in err
