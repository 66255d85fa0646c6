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
``chase replay BAG``: re-run the planning core on a recorded chase and compare.

Offline and deterministic, no ROS graph: the core is driven tick by tick with the recorded
parameters (``chase/params``), the recorded obstacles and the recorded target poses, and each
tick's position is compared with the recorded ``chaser/cmd_pose``.

Which target pose the planner had at a tick is not in the bag, only when the recorder logged
each pose; a pose published just before a tick may reach the planner after it. So for each tick
the newest pose stamped at or before the tick is tried first, then the one or two before it
(and "no fresh target" when they are older than ``target_timeout``); the first that reproduces
the recorded command within the tolerance is taken. A changed planner reproduces none of them,
and the largest deviation shows it. The summary counts the ticks that needed an older pose.
"""

import argparse
import copy
import dataclasses
import json
import logging
import math
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

from chase_planner.errors import UsageError

logger = logging.getLogger(__name__)

HELP = 're-run the planner core on a recorded bag and compare with its cmd_pose'
#: default tolerance on the position per tick, metres
TOLERANCE = 1e-6
#: target poses tried per tick (newest first)
CANDIDATES = 3


@dataclasses.dataclass
class ReplayResult:
    """
    The outcome of a replay.

    :param ticks: ticks replayed (recorded cmd_pose messages)
    :param max_deviation: largest distance between replayed and recorded position, m
    :param at_tick: the tick (1-based) of the largest deviation (0 when none)
    :param older_target: ticks reproduced with an older target pose than the newest
    :param method: the planning method
    :param notes: warnings (map file missing, parameter changes ignored, ...)
    """

    ticks: int
    max_deviation: float
    at_tick: int
    older_target: int
    method: str
    notes: List[str]


def _config(params: Dict[str, Any]):
    from chase_planner.core.pursuit import PlannerConfig

    try:
        return PlannerConfig(
            method=params['method'],
            chaser_step=float(params['chaser_speed']) / float(params['tick_rate']),
            capture_radius=float(params['capture_radius']),
            pendulum_threshold=int(params['pendulum_threshold']),
            reachability_guard=bool(params['reachability_guard']),
            grid_resolution=float(params.get('grid_resolution', 0.25)))
    except KeyError as exc:
        raise UsageError(f'chase/params lacks {exc.args[0]!r}') from None
    except ValueError as exc:
        raise UsageError(f'chase/params: {exc}') from None


def replay_bag(path: str, tolerance: float = TOLERANCE) -> ReplayResult:
    """
    Re-run the core on a bag and measure how far it is from the recorded commands.

    :param path: the bag directory
    :param tolerance: a tick within this distance (m) of the recording counts as reproduced
    :raises UsageError: not a chase bag, or no ``chase/params`` in it
    """
    from chase_planner.core.pursuit import Pursuer
    from chase_planner.core.world import World
    from chase_planner.io.run import load_run
    from chase_planner.ros import conversions as conv

    run = load_run(path)
    if run.params is None:
        raise UsageError(f'{path}: no chase/params in the bag; replay needs the planner '
                         'parameters (record the chase/params topic)')
    params = run.params
    notes: List[str] = []
    if params.get('pose_feedback'):
        raise UsageError(f'{path}: recorded with pose_feedback; replay supports integrated '
                         'commands only')
    if len(run.param_changes) > 1:
        notes.append(f'{len(run.param_changes) - 1} parameter change(s) ignored; '
                     'the first parameters are used')
    cfg = _config(params)
    frame = params.get('frame_id', 'map')
    radius = float(params.get('robot_radius', 0.0))
    store = conv.ObstacleStore()
    map_file = params.get('map_file') or ''
    if map_file:
        from chase_planner.io.maps import load_map
        if Path(map_file).is_file():
            store.set_map(load_map(map_file).polygons())
        else:
            notes.append(f'map_file {map_file!r} not found; only the obstacles topic is used')

    obstacles = list(run.obstacles)
    oi = 0

    def apply_obstacles(until_ns: int) -> None:
        nonlocal oi
        while oi < len(obstacles) and obstacles[oi].log_ns < until_ns:
            try:
                store.apply(obstacles[oi].value, frame)
            except conv.BadInput as exc:
                logger.info('obstacle rejected as by the planner: %s', exc)
            oi += 1

    first_cmd = run.cmd[0].log_ns if run.cmd else 0
    apply_obstacles(first_cmd)
    world = World(store.polygons(), radius)
    version = store.version
    start = (float(params.get('start_x', 0.0)), float(params.get('start_y', 0.0)))
    cmds = list(run.cmd)
    if cmds and math.dist(cmds[0].value, start) > cfg.chaser_step + 1e-6:
        # recorded mid-run: the chaser's start is not in the bag, its first command is
        gap = math.dist(cmds[0].value, start)
        notes.append(f'the bag starts mid-run (first cmd_pose {gap:.2f} m from start_x/start_y):'
                     ' replay starts there; the state the method had then is not in the bag, '
                     'so the first ticks may differ')
        start = (float(cmds[0].value[0]), float(cmds[0].value[1]))
        cmds = cmds[1:]
    try:
        pursuer = Pursuer(world, cfg, start=start)
    except ValueError as exc:
        raise UsageError(f'{path}: cannot replay from {start}: {exc}') from None

    targets: List[Tuple[int, Tuple[float, float]]] = []
    for t in run.targets:
        try:
            targets.append((t.stamp_ns, conv.point_from_pose(t.msg, frame)))
        except conv.BadInput:
            continue  # the planner drops it too
    timeout_ns = int(float(params.get('target_timeout', 1.0)) * 1e9)

    worst, worst_tick, older = 0.0, 0, 0
    ti = 0
    for k, cmd in enumerate(cmds, 1):
        apply_obstacles(cmd.log_ns)
        if store.version != version:
            version = store.version
            world = World(store.polygons(), radius)
            pursuer.set_world(world)
        while ti < len(targets) and targets[ti][0] <= cmd.stamp_ns:
            ti += 1
        candidates: List[Optional[Tuple[float, float]]] = []
        for j in range(ti - 1, max(-1, ti - 1 - CANDIDATES), -1):
            stamp, point = targets[j]
            candidates.append(point if cmd.stamp_ns - stamp <= timeout_ns else None)
        if not candidates or ti == len(targets) and len(candidates) < CANDIDATES:
            candidates.append(None)
        best: Optional[Tuple[float, Any, int]] = None
        for n, cand in enumerate(dict.fromkeys(candidates)):
            trial = copy.deepcopy(pursuer, {id(world): world})
            result = trial.tick(cand)
            d = math.dist(result.position, cmd.value)
            if best is None or d < best[0]:
                best = (d, trial, n)
            if d <= tolerance:
                break
        d, pursuer, n = best
        if n:
            older += 1
        if d > worst:
            worst, worst_tick = d, k
    return ReplayResult(len(cmds), worst, worst_tick, older, cfg.method, notes)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """
    Add the subcommand's arguments.

    :param parser: the subcommand's parser
    """
    parser.add_argument('bag', help='a bag directory recorded with the planner running')
    parser.add_argument('--tolerance', type=float, default=TOLERANCE,
                        help=f'largest allowed deviation per tick, m (default {TOLERANCE:g})')


def run(args: argparse.Namespace) -> int:
    """
    Replay and print one JSON line; exit 1 when a tick deviates beyond the tolerance.

    :param args: the parsed arguments
    :return: 0 reproduced, 1 deviation beyond the tolerance
    """
    if not (math.isfinite(args.tolerance) and args.tolerance >= 0):
        raise UsageError(f'--tolerance {args.tolerance}: must be a finite number >= 0')
    r = replay_bag(args.bag, args.tolerance)
    ok = r.max_deviation <= args.tolerance
    print(json.dumps({'bag': str(args.bag), 'method': r.method, 'ticks': r.ticks,
                      'max_deviation': r.max_deviation, 'at_tick': r.at_tick,
                      'tolerance': args.tolerance, 'reproduced': ok,
                      'older_target_ticks': r.older_target, 'notes': r.notes}))
    return 0 if ok else 1
