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
``chase replay`` of what a separately started recorder writes of a namespaced planner run.

obstacle_map, target_emulator and planner run in namespace ``robot1``; a recorder node of its
own, in the same namespace, joins before or after them. Replay must reproduce every tick whose
inputs are in the bag, and name the ticks whose inputs are not.
"""

import math
from pathlib import Path

from bag_helpers import target_matched_late
from chase_planner.commands.replay import replay_bag
from chase_planner.io.bag import bag_topics
from chase_planner.io.maps import load_map
from chase_planner.io.run import load_run
from chase_planner.ros.obstacle_map_node import ObstacleMapNode
from chase_planner.ros.planner_node import PlannerNode
from chase_planner.ros.recorder_node import RecorderNode
from chase_planner.ros.target_emulator_node import TargetEmulatorNode
import pytest
from ros_helpers import overrides, spin_for, spin_until

MAP = Path(__file__).resolve().parent.parent / 'config' / 'maps' / 'pendulum.geojson'
NS = '/robot1'
#: ticks per second: the demo's rate at --speed-up 4, h = 0.5 m
RATE = 40.0
DONE = ('CAPTURED', 'UNREACHABLE')


def _planner_run(executor, context, output: Path, recorder_first: bool) -> None:
    """Chase the pendulum scenario in namespace robot1; a recorder of its own records it."""
    sc = load_map(str(MAP)).scenario

    def add(node):
        executor.add_node(node)
        return node

    def recorder():
        return add(RecorderNode(namespace=NS, context=context,
                                parameter_overrides=overrides(output=str(output))))

    rec = recorder() if recorder_first else None
    if rec is not None:   # a recorder started first waits for the others (as in a shell)
        spin_for(executor, 0.2)
    add(ObstacleMapNode(namespace=NS, context=context,
                        parameter_overrides=overrides(map_file=str(MAP))))
    planner = add(PlannerNode(namespace=NS, context=context, parameter_overrides=overrides(
        tick_rate=RATE, chaser_speed=0.5 * RATE, target_timeout=0.25,
        start_x=float(sc.chaser[0]), start_y=float(sc.chaser[1]))))
    assert spin_until(executor, lambda: len(planner.world.obstacles) == 1)
    spin_for(executor, 0.3)   # IDLE ticks before the first target
    add(TargetEmulatorNode(namespace=NS, context=context, parameter_overrides=overrides(
        rate=RATE, max_speed=0.25 * RATE, seed=3, start_x=float(sc.target[0]),
        start_y=float(sc.target[1]), bounds=[float(b) for b in sc.bounds],
        map_file=str(MAP))))
    if rec is None:       # joins while the chaser runs straight at the target
        assert spin_until(executor, lambda: planner.status == 'CHASING')
        rec = recorder()
    assert spin_until(executor, lambda: planner.status in DONE, timeout=30.0)
    spin_for(executor, 0.3)   # the last messages reach the recorder
    rec.close()


@pytest.mark.parametrize('recorder_first', [True, False],
                         ids=['recorder-before-nodes', 'recorder-after-nodes'])
def test_replay_reproduces_a_namespaced_run_of_a_separate_recorder(
        context, executor, tmp_path, recorder_first):
    bag = tmp_path / 'run'
    _planner_run(executor, context, bag, recorder_first)
    run = load_run(bag)
    assert run.params['node'] == '/robot1/planner'
    assert all(name.startswith('/robot1/') for name in bag_topics(bag))
    result = replay_bag(str(bag))
    assert result.ticks > 10 and result.method == 'shortest_leap'
    assert result.max_deviation <= 1e-6, result
    mid_run = math.dist(run.cmd[0].value, (run.params['start_x'], run.params['start_y'])) > 0.5
    assert any('mid-run' in n for n in result.notes) == mid_run
    # a recorder that joins late may have missed the target of its first ticks, no more
    first_target = run.targets[0].stamp_ns
    with_target = next(k for k, c in enumerate(run.cmd, 1) if c.stamp_ns >= first_target)
    assert all(k <= with_target + 1 for k in result.resynced), result
    if recorder_first:
        assert result.resynced == ()

    # the same run as the recorder writes it when its target/pose subscription matches late
    # (separate processes: each subscription matches its publisher on its own)
    late = tmp_path / 'late-target'
    blind = target_matched_late(bag, late, 3)
    result = replay_bag(str(late))
    assert result.max_deviation <= 1e-6, result
    assert result.resynced[:len(blind)] == tuple(blind)
    assert result.resynced[-1] <= blind[-1] + 1
    assert any(f'{blind[0]}-{blind[-1]} moved the chaser before any target/pose' in n
               for n in result.notes), '\n'.join(result.notes)
