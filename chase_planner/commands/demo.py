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
``chase demo``: the whole system in one process, recorded and drawn.

obstacle_map, target_emulator, planner and recorder run on one executor against a scenario
from ``config/maps/`` (default: the pendulum wall of Fig. 3) until the planner reports CAPTURED
or UNREACHABLE or the time limit passes. Progress lines show the tick, the distance to the
target and the status; the bag goes under ``bags/``, its PNG beside it, and the summary names
both. ``--speed-up`` multiplies every rate (the steps per tick stay the same, so the chase is
the same, only faster).
"""

import argparse
import datetime
import math
import os
from pathlib import Path
import time
from typing import Any, Dict, List, Optional

from chase_planner.errors import MapError, UsageError

HELP = 'run obstacle_map, target_emulator, planner and recorder on a scenario; bag + PNG'
DEFAULT_MAP = 'pendulum.geojson'
#: steps per tick at the default rate (the paper's h and a)
CHASER_STEP = 0.5
TARGET_STEP = 0.25
BASE_RATE = 10.0


def resolve_map(name: Optional[str]) -> Path:
    """Return the map file: a path, or a name in ``config/maps`` (``.geojson`` optional)."""
    from chase_planner.io.maps import find_map
    try:
        return find_map(name or DEFAULT_MAP)
    except MapError as exc:
        raise UsageError(f'--map {exc}') from None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """
    Add the subcommand's arguments.

    :param parser: the subcommand's parser
    """
    parser.add_argument('--map', default=None,
                        help=f'scenario: a GeoJSON file or a name in config/maps '
                        f'(default {Path(DEFAULT_MAP).stem})')
    parser.add_argument('--method', default='shortest_leap',
                        help='avoidance method (default shortest_leap)')
    parser.add_argument('--seed', type=int, default=0, help='random walk seed (default 0)')
    parser.add_argument('--speed-up', type=float, default=1.0,
                        help='multiply every rate by this (default 1: 10 ticks/s)')
    parser.add_argument('--time-limit', type=float, default=60.0,
                        help='stop after this many wall-clock seconds (default 60)')
    parser.add_argument('--output', default=None,
                        help='bag directory to create (default bags/demo-<map>-<method>-<UTC>)')
    parser.add_argument('--no-reachability-guard', action='store_true',
                        help="the paper's behaviour: no free-space reachability check")
    parser.add_argument('--quiet', action='store_true', help='no progress lines')


def _check(args: argparse.Namespace) -> None:
    if not (math.isfinite(args.speed_up) and 0.1 <= args.speed_up <= 100):
        raise UsageError(f'--speed-up {args.speed_up}: must be in [0.1, 100]')
    if not (math.isfinite(args.time_limit) and 0 < args.time_limit <= 3600):
        raise UsageError(f'--time-limit {args.time_limit}: must be in (0, 3600] seconds')
    if not 0 <= args.seed <= 2 ** 31 - 1:
        raise UsageError(f'--seed {args.seed}: must be in [0, 2147483647]')
    from chase_planner.core.avoidance import METHODS
    if args.method not in METHODS:
        raise UsageError(f'--method {args.method}: unknown; one of {", ".join(sorted(METHODS))}')


def run_demo(map_file: Path, method: str = 'shortest_leap', seed: int = 0,
             speed_up: float = 1.0, time_limit: float = 60.0, output: Optional[str] = None,
             progress: Any = print, context: Any = None,
             reachability_guard: bool = True) -> Dict[str, Any]:
    """
    Run the four nodes on one executor and return a summary.

    :param map_file: the scenario's GeoJSON file
    :param method: avoidance method
    :param seed: the target's random walk seed
    :param speed_up: rate multiplier
    :param time_limit: wall-clock seconds before giving up
    :param output: bag directory (default under ``bags/``)
    :param progress: called with each progress line (None: silent)
    :param context: an initialized rclpy Context (default: a new one, shut down at the end)
    :param reachability_guard: the planner's ``reachability_guard`` parameter
    :return: outcome, ticks, bag, png, final distance, wall time
    """
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.logging import LoggingSeverity
    from rclpy.parameter import Parameter

    from chase_planner.io.maps import load_map
    from chase_planner.plotting import plot_bag
    from chase_planner.ros.obstacle_map_node import ObstacleMapNode
    from chase_planner.ros.planner_node import PlannerNode
    from chase_planner.ros.recorder_node import RecorderNode
    from chase_planner.ros.target_emulator_node import TargetEmulatorNode

    md = load_map(map_file)
    sc = md.scenario
    chaser = tuple(sc.chaser) if sc and sc.chaser else (0.0, 0.0)
    target = tuple(sc.target) if sc and sc.target else (10.0, 10.0)
    bounds = list(sc.bounds) if sc and sc.bounds else [-50.0, -50.0, 50.0, 50.0]
    rate = BASE_RATE * speed_up
    if output is None:
        now = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%dT%H%M%SZ')
        output = os.path.join('bags', f'demo-{map_file.stem}-{method}-{now}')
    Path(output).parent.mkdir(parents=True, exist_ok=True)

    quiet_nodes = ('recorder', 'planner', 'obstacle_map', 'target_emulator')
    if progress is not None:  # the progress lines tell the story; warnings still show
        for name in quiet_nodes:
            rclpy.logging.set_logger_level(name, LoggingSeverity.WARN)
    own = context is None
    if own:
        context = Context()
        rclpy.init(context=context)
    nodes: List[Any] = []
    recorder = None
    say = progress or (lambda line: None)
    t_start = time.monotonic()
    try:
        ex = SingleThreadedExecutor(context=context)

        def add(node: Any) -> Any:
            nodes.append(node)
            ex.add_node(node)
            return node

        def spin_until(pred, timeout: float) -> bool:
            deadline = time.monotonic() + timeout
            while not pred():
                if time.monotonic() > deadline:
                    return False
                ex.spin_once(timeout_sec=0.01)
            return True

        recorder = add(RecorderNode(context=context, parameter_overrides=[
            Parameter('output', value=str(output))]))
        planner = add(PlannerNode(context=context, parameter_overrides=[
            Parameter('method', value=method),
            Parameter('reachability_guard', value=bool(reachability_guard)),
            Parameter('tick_rate', value=rate),
            Parameter('chaser_speed', value=CHASER_STEP * rate),
            Parameter('target_timeout', value=max(0.05, 10.0 / rate)),
            Parameter('start_x', value=float(chaser[0])),
            Parameter('start_y', value=float(chaser[1]))]))
        omap = add(ObstacleMapNode(context=context, parameter_overrides=[
            Parameter('map_file', value=str(map_file))]))
        pieces = len(omap.published)
        # the chase starts once recorder and planner hold the whole obstacle set
        if not spin_until(lambda: recorder.counts['/obstacles'] >= pieces
                          and recorder.counts['/chase/params'] >= 1, 10.0):
            raise RuntimeError('the recorder did not receive the obstacles within 10 s')
        spin_until(lambda: False, 0.2)
        emulator = add(TargetEmulatorNode(context=context, parameter_overrides=[
            Parameter('seed', value=int(seed)),
            Parameter('rate', value=rate),
            Parameter('max_speed', value=TARGET_STEP * rate),
            Parameter('start_x', value=float(target[0])),
            Parameter('start_y', value=float(target[1])),
            Parameter('bounds', value=[float(b) for b in bounds]),
            Parameter('map_file', value=str(map_file))]))
        say(f'demo: {map_file.stem}, {method}, seed {seed}, {rate:g} ticks/s, '
            f'recording to {output}')
        deadline = time.monotonic() + time_limit
        last_line = 0.0
        outcome = 'timeout'
        while time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.01)
            status = planner.status
            now = time.monotonic()
            if now - last_line >= 0.5 or status in ('CAPTURED', 'UNREACHABLE'):
                last_line = now
                d = math.dist(planner.pursuer.position, emulator.position)
                say(f'tick {planner.counts["ticks"]:5d}  distance {d:7.2f} m  {status}')
            if status in ('CAPTURED', 'UNREACHABLE'):
                outcome = status.lower()
                break
        spin_until(lambda: False, 0.3)  # the last messages reach the recorder
        ticks = recorder.counts.get('/chaser/cmd_pose', 0)
        distance = math.dist(planner.pursuer.position, emulator.position)
    finally:
        if recorder is not None:
            recorder.close()
        for node in reversed(nodes):
            node.destroy_node()
        if own:
            rclpy.try_shutdown(context=context)
        if progress is not None:
            for name in quiet_nodes:
                rclpy.logging.set_logger_level(name, LoggingSeverity.INFO)
    png = str(Path(output)) + '.png'
    trace = plot_bag(str(output), png, title=f'{map_file.stem}: {method}, seed {seed}')
    return {'outcome': outcome, 'ticks': len(trace['ticks']) - 1, 'recorded_ticks': ticks,
            'bag': str(output), 'png': png,
            'distance': distance, 'seconds': time.monotonic() - t_start, 'method': method,
            'map': str(map_file)}


def run(args: argparse.Namespace) -> int:
    """
    Run the demo and print the summary.

    :param args: the parsed arguments
    :return: 0 (any finished run)
    """
    _check(args)
    map_file = resolve_map(args.map)
    if args.output and Path(args.output).exists():
        raise UsageError(f'--output {args.output}: exists already; refusing to overwrite it')
    s = run_demo(map_file, args.method, args.seed, args.speed_up, args.time_limit,
                 args.output, None if args.quiet else print,
                 reachability_guard=not args.no_reachability_guard)
    print(f'{s["outcome"].upper()} after {s["ticks"]} ticks ({s["seconds"]:.1f} s), final '
          f'distance {s["distance"]:.2f} m')
    print(f'bag:    {s["bag"]}')
    print(f'figure: {s["png"]}')
    return 0
