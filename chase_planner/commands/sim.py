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

"""``chase sim``: run one chase headless, print a JSON summary line (docs/design.md sec. 5.5)."""

import argparse
import json
import math
import sys
from typing import List, Optional, Tuple

from chase_planner.core.avoidance import METHODS
from chase_planner.core.pursuit import PlannerConfig
from chase_planner.core.sim import run_sim, SimResult
from chase_planner.core.target import make_motion
from chase_planner.core.world import World
from chase_planner.errors import UsageError
from chase_planner.io.maps import load_map, MapData
from chase_planner.io.trace import write_trace

HELP = 'run one chase headless; print a JSON summary line'


def point_arg(text: str) -> Tuple[float, float]:
    """Parse ``X,Y`` into a finite point."""
    try:
        x, y = (float(v) for v in text.split(','))
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected X,Y, got {text!r}') from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise argparse.ArgumentTypeError(f'coordinates must be finite, got {text!r}')
    return (x, y)


def _number(kind, low: float, strict: bool):
    def parse(text: str):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'expected a number, got {text!r}') from None
        if not math.isfinite(v) or (v <= low if strict else v < low):
            op = '>' if strict else '>='
            raise argparse.ArgumentTypeError(f'must be finite and {op} {low}, got {text}')
        return v
    return parse


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the fixed flags of ``chase sim``."""
    add_world_arguments(p)
    p.add_argument('--max-ticks', type=_number(int, 1, False), default=2000,
                   help='the most ticks to run (default 2000)')
    p.add_argument('--trace', metavar='FILE.json', help='write the trace here')
    p.add_argument('--plot', metavar='FILE.png', help='draw the run here')


def add_world_arguments(p: argparse.ArgumentParser) -> None:
    """Add the flags that describe one chase (shared with other subcommands)."""
    p.add_argument('--map', metavar='FILE', help='GeoJSON obstacle map (default: open field)')
    p.add_argument('--method', default='shortest_leap', choices=sorted(METHODS),
                   help='avoidance method (default shortest_leap)')
    p.add_argument('--chaser', type=point_arg, metavar='X,Y',
                   help="chaser start (default: the map's scenario, else 0,0)")
    p.add_argument('--target', type=point_arg, metavar='X,Y',
                   help="target start (default: the map's scenario, else 10,10)")
    p.add_argument('--chaser-step', type=_number(float, 0.0, True), default=0.5, metavar='H',
                   help='h, chaser step per tick, m (default 0.5)')
    p.add_argument('--target-step', type=_number(float, 0.0, False), default=0.25,
                   metavar='A', help='a, largest target step per tick, m (default 0.25)')
    p.add_argument('--capture-radius', type=_number(float, 0.0, False), default=0.3,
                   metavar='E', help='eps, capture radius, m (default 0.3)')
    p.add_argument('--robot-radius', type=_number(float, 0.0, False), default=0.0,
                   metavar='R', help='inflate obstacles by the robot radius, m (default 0)')
    p.add_argument('--pendulum-threshold', type=_number(int, 0, False), default=5,
                   metavar='N', help='Shortest Leap flips before locking (default 5)')
    p.add_argument('--grid-resolution', type=_number(float, 0.0, True), default=0.25,
                   metavar='G', help='cell size of grid methods, m (default 0.25)')
    p.add_argument('--seed', type=int, default=0, help='random walk seed (default 0)')
    p.add_argument('--target-motion', choices=('random_walk', 'static'),
                   default='random_walk', help='target motion (default random_walk)')
    p.add_argument('--no-reachability-guard', action='store_true',
                   help="the paper's behaviour: no free-space reachability check")


def build(args: argparse.Namespace) -> Tuple[World, PlannerConfig, Tuple[float, float],
                                             object, Optional[MapData]]:
    """Turn parsed flags into a world, a config, a chaser start and a target motion."""
    md = load_map(args.map) if args.map else None
    scen = md.scenario if md else None
    chaser = args.chaser or (scen.chaser if scen and scen.chaser else (0.0, 0.0))
    target = args.target or (scen.target if scen and scen.target else (10.0, 10.0))
    bounds = scen.bounds if scen else None
    polys = md.polygons() if md else []
    try:
        world = World(polys, robot_radius=args.robot_radius)
        raw = world if args.robot_radius == 0.0 else World(polys)
        config = PlannerConfig(method=args.method, chaser_step=args.chaser_step,
                               capture_radius=args.capture_radius,
                               pendulum_threshold=args.pendulum_threshold,
                               reachability_guard=not args.no_reachability_guard,
                               grid_resolution=args.grid_resolution)
        motion = make_motion(args.target_motion, target, args.target_step, raw, bounds,
                             args.seed)
        i = world.obstacle_at(chaser)
        if i is not None:
            raise ValueError(f'chaser start {chaser} is inside obstacle {i}'
                             + (' (after inflation by the robot radius)'
                                if args.robot_radius else ''))
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.target_step >= args.chaser_step and args.target_motion == 'random_walk':
        print('warning: --target-step >= --chaser-step; the paper assumes a faster chaser',
              file=sys.stderr)
    return world, config, chaser, motion, md


def run(args: argparse.Namespace) -> int:
    """Run the chase and print its summary."""
    world, config, chaser, motion, md = build(args)
    result: SimResult = run_sim(world, config, chaser, motion, args.max_ticks,
                                robot_radius=args.robot_radius)
    if args.trace:
        try:
            write_trace(result.trace, args.trace)
        except OSError as exc:
            raise UsageError(f'cannot write trace {args.trace!r}: {exc.strerror}') from None
    if args.plot:
        from chase_planner.plotting import plot_trace
        obstacles: List = md.polygons() if md else []
        plot_trace(result.trace, obstacles, args.plot)
    summary = result.summary()
    summary['seed'] = args.seed
    print(json.dumps(summary))
    return 0
