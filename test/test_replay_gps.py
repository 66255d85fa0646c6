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
Recording and replaying a GPS chase (docs/design.md section 11).

The emulator publishes its target as fixes only, the planner takes them (``target_source:
fix``), a recorder with its default topics records the run; ``chase replay`` must reproduce it
from the recorded fixes, converted about the run's datum and checked as the planner does.
"""

import json
import math
from pathlib import Path
from typing import Dict, Optional

from bag_helpers import rewrite_bag, with_params
from chase_planner import cli
from chase_planner.core.geo import check_fix, FixError, LocalFrame, STATUS_FIX
from chase_planner.io.bag import bag_topics
from chase_planner.io.run import fix_targets, load_run, run_frame, trace_from_run
from chase_planner.ros import qos
from chase_planner.ros.obstacle_map_node import ObstacleMapNode
from chase_planner.ros.planner_node import PlannerNode
from chase_planner.ros.recorder_node import RecorderNode
from chase_planner.ros.target_emulator_node import TargetEmulatorNode
import pytest
from rclpy.node import Node
from ros_helpers import overrides, spin_for, spin_until
from sensor_msgs.msg import NavSatFix, NavSatStatus

MAP = Path(__file__).resolve().parent.parent / 'config' / 'maps' / 'single_obstacle.geojson'
DATUM = {'datum_latitude': 45.0, 'datum_longitude': 7.5}
RATE = 40.0
DONE = ('CAPTURED', 'UNREACHABLE')


def _bad_fixes():
    """Return four bad fixes, one of each kind; the first has a plausible position."""
    out = []
    for status, lat, lon in ((NavSatStatus.STATUS_NO_FIX, 45.0001, 7.5001),
                             (NavSatStatus.STATUS_FIX, math.nan, 7.5),
                             (NavSatStatus.STATUS_FIX, 91.0, 7.5),
                             (NavSatStatus.STATUS_FIX, 45.0, 181.0)):
        m = NavSatFix()
        m.header.frame_id = 'gps'
        m.status.status = status
        m.latitude, m.longitude = lat, lon
        out.append(m)
    return out


def _gps_chase(executor, context, bag: Path, planner_datum: bool, bad: bool,
               published: Optional[Dict[str, int]] = None):
    """
    Chase with the target as fixes only, recorded by a recorder with its default topics.

    With ``bad``, bad fixes are published among the good ones; ``published`` counts them by kind.
    """
    def add(node):
        executor.add_node(node)
        return node

    rec = add(RecorderNode(context=context, parameter_overrides=overrides(output=str(bag))))
    spin_for(executor, 0.2)
    geo = DATUM if planner_datum else {}
    if planner_datum:
        add(ObstacleMapNode(context=context, parameter_overrides=overrides(
            map_file=str(MAP), **DATUM)))
    planner = add(PlannerNode(context=context, parameter_overrides=overrides(
        target_source='fix', tick_rate=RATE, chaser_speed=0.5 * RATE, target_timeout=0.25,
        wait_for_obstacles=False,
        # without a datum the planner's frame is about the first fix: start away from it
        **({'map_file': str(MAP)} if planner_datum else {'start_x': -10.0}), **geo)))
    if planner_datum:
        assert spin_until(executor, lambda: len(planner.world.obstacles) == 1)
    spin_for(executor, 0.2)
    add(TargetEmulatorNode(context=context, parameter_overrides=overrides(
        output='fix', gps_noise=0.05, rate=RATE, max_speed=0.25 * RATE, seed=3,
        start_x=8.0, start_y=0.5, bounds=[6.0, -4.0, 12.0, 4.0], **DATUM)))
    published = {} if published is None else published
    if bad:
        probe = add(Node('probe', context=context))
        pub = probe.create_publisher(NavSatFix, 'target/fix', qos.TARGET_PUB_QOS)
        assert spin_until(executor, lambda: planner.status == 'CHASING')
        kinds = ('no_fix', 'nonfinite', 'range', 'range')
        for m, kind in zip(_bad_fixes(), kinds):    # among the good ones, while it chases
            # best effort, depth 1: a good fix arriving first replaces a bad one not yet taken;
            # publish again until the planner has counted it (delivery here takes far less
            # than the 0.5 s waited per try, so one is never counted twice)
            key = f'rejected_target_{kind}'
            before = planner.counts[key]
            for _ in range(25):
                pub.publish(m)
                published[kind] = published.get(kind, 0) + 1
                if spin_until(executor, lambda: planner.counts[key] > before, timeout=0.5):
                    break
            assert planner.counts[key] == before + 1, kind
    assert spin_until(executor, lambda: planner.status in DONE, timeout=30.0)
    spin_for(executor, 0.3)    # the last messages reach the recorder
    rec.close()
    return planner


def _replay(bag, capsys):
    assert cli.main(['replay', str(bag)]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out['reproduced'] is True and out['max_deviation'] <= 1e-9, out
    assert out['ticks'] > 10 and out['resynced_ticks'] == []
    return out


def test_a_gps_chase_is_recorded_and_replays(context, executor, tmp_path, capsys):
    bag = tmp_path / 'gps'
    planner = _gps_chase(executor, context, bag, planner_datum=True, bad=False)
    assert planner.status == 'CAPTURED'
    topics = bag_topics(bag)
    assert {'/target/fix', '/chaser/cmd_fix', '/map/datum', '/chase/params'} <= set(topics)
    assert '/target/pose' not in topics         # the target exists only as fixes
    run = load_run(bag)
    assert run.params['target_source'] == 'fix' and not run.targets
    assert len(run.fixes) > 10 and run.datum == (45.0, 7.5)
    frame = run_frame(run)
    assert (frame.latitude, frame.longitude) == (45.0, 7.5)
    assert len(fix_targets(run, frame)) == len(run.fixes)     # all good
    _replay(bag, capsys)
    # the picture of the run: the target's trail from the fixes, the datum known
    trace = trace_from_run(run)
    assert trace['datum'] == [45.0, 7.5]
    assert math.dist(trace['ticks'][0]['target'], (8.0, 0.5)) < 0.5
    # another datum (every fix lands 11 m further south in the map frame) reproduces nothing
    moved = tmp_path / 'moved-datum'
    rewrite_bag(bag, moved, lambda topic, log_ns, msg: (log_ns, with_params(
        msg, {'datum_latitude': 45.0001}) if topic.endswith('chase/params') else msg))
    assert cli.main(['replay', str(moved)]) == 1
    assert json.loads(capsys.readouterr().out)['max_deviation'] > 0.01


def test_a_gps_chase_with_bad_fixes_replays(context, executor, tmp_path, capsys):
    """Bad fixes among good ones: the planner drops them, and so does replay."""
    bag = tmp_path / 'gps-bad'
    published: Dict[str, int] = {}
    planner = _gps_chase(executor, context, bag, planner_datum=False, bad=True,
                         published=published)
    counts = planner.counts
    assert (counts['rejected_target_no_fix'], counts['rejected_target_nonfinite'],
            counts['rejected_target_range']) == (1, 1, 2)
    run = load_run(bag)
    # no datum set: the planner took its first valid fix and published it on map/datum
    assert math.isnan(planner.params.datum_latitude)
    assert run.datum == (planner.datum.latitude, planner.datum.longitude)
    frame = run_frame(run)
    assert frame == planner.datum
    good = fix_targets(run, frame)
    statuses = [f.msg.status.status for f in run.fixes]
    # the recorder keeps every fix published, the planner took one of each kind
    assert statuses.count(NavSatStatus.STATUS_NO_FIX) == published['no_fix']
    assert len(good) == len(run.fixes) - sum(published.values())
    assert all(math.isfinite(v) for g in good for v in g.value)
    _replay(bag, capsys)


def test_the_fix_rules_have_one_home():
    """core.geo.check_fix is what the planner (ros/gps.py) and replay apply."""
    from chase_planner.ros import gps
    from chase_planner.ros.conversions import BadInput
    assert STATUS_FIX == NavSatStatus.STATUS_FIX
    kinds = []
    for m in _bad_fixes():
        with pytest.raises(FixError) as core:
            check_fix(m.status.status, m.latitude, m.longitude, 'target fix')
        with pytest.raises(BadInput) as ros:
            gps.check_fix(m, 'target fix')
        assert (ros.value.kind, str(ros.value)) == (core.value.kind, str(core.value))
        kinds.append(core.value.kind)
    assert kinds == ['no_fix', 'nonfinite', 'range', 'range']
    check_fix(NavSatStatus.STATUS_SBAS_FIX, 45.0, 7.5)       # a good fix passes
    far = NavSatFix()
    far.status.status = NavSatStatus.STATUS_FIX
    far.latitude, far.longitude = -45.0, -172.5            # the antipode: no working range
    with pytest.raises(BadInput, match='working range'):
        gps.sensed_from_fix(far, LocalFrame(45.0, 7.5))
