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
``chase sim --chasers K --targets M``: a fleet run headless (docs/design.md section 14).

Chaser 0 and target 0 start where a single ``chase sim`` would put them (``--chaser``,
``--target``, else the map's scenario); the others at seeded random free points (seed
``--seed``): chasers within the box around the map and those two starts (grown by a fifth), the
targets within the scenario's bounds, else that box. Target j walks with seed ``--seed + j``.
"""

import argparse
import json
from typing import List, Optional

from chase_planner.core.fleet import run_fleet_sim, spread_starts
from chase_planner.core.geometry import Point
from chase_planner.core.params import PlannerConfig, Spare
from chase_planner.core.target import bounds_around, make_motion, Motion
from chase_planner.core.world import World
from chase_planner.errors import UsageError
from chase_planner.io.maps import MapData
from chase_planner.io.trace import write_trace


def run_fleet(args: argparse.Namespace, world: World, config: PlannerConfig, chaser: Point,
              motion0: Motion, md: Optional[MapData]) -> int:
    """
    Run the fleet and print its summary line (the single run's keys and the fleet's).

    :param args: the parsed flags of ``chase sim``
    :param world: the chasers' obstacles, ``config`` their planning parameters
    :param chaser: chaser 0's start, ``motion0`` target 0's motion, ``md`` the map (or None)
    """
    k = args.chasers if args.chasers is not None else 1
    m = args.targets if args.targets is not None else 1
    polys = md.polygons() if md else []
    raw = World(polys) if args.robot_radius else world
    scen = md.scenario if md else None
    box = bounds_around(polys, [chaser, motion0.position])
    area = (scen.bounds if scen and scen.bounds else None) or box
    gap = 2.0 * args.robot_radius
    try:
        starts = spread_starts(world, [chaser], k, box, args.seed, gap)
        where = spread_starts(raw, [motion0.position], m, area, args.seed + 1)
        motions = [motion0] + [make_motion(args.target_motion, p, args.target_step, raw,
                                           scen.bounds if scen else None, args.seed + j)
                               for j, p in enumerate(where[1:], 1)]
        result = run_fleet_sim(world, config, starts, motions, args.max_ticks,
                               robot_radius=args.robot_radius, margin=args.assign_margin,
                               spare=Spare(args.spare), assign_every=args.assign_every)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.trace:
        try:
            write_trace(result.trace, args.trace)
        except OSError as exc:
            raise UsageError(f'cannot write trace {args.trace!r}: {exc.strerror}') from None
    if args.plot:
        from chase_planner.plotting import plot_trace
        obstacles: List = polys
        plot_trace(result.trace, obstacles, args.plot)
    summary = result.summary()
    summary['seed'] = args.seed
    print(json.dumps(summary))
    return 0
