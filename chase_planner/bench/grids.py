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
Occupancy grid benchmark: grid to polygons, and the planner on the real floor plan.

Conversion: the house floor plan (``config/maps/house.yaml``, 596 x 397 cells) tiled to
1000 x 1000 and 4000 x 4000 cells (a block of houses: walls, doors, furniture, no padding),
timed through :func:`chase_planner.core.grid.grid_polygons` (mask, GDAL polygonize, the obstacle
pipeline's validation) and then the hole splitting that obstacle_map publishes
(:func:`chase_planner.core.obstacles.obstacle_pieces`). Planner: per-tick p50 / p99 of both
paper methods chasing a random-walk target through the house from its scenario, beside the
core benchmark's generated world of 1,000 obstacles measured in the same run.
"""

import logging
import time
from typing import Any, Dict, List

from chase_planner.bench.core import _percentiles, _run_generated, PAPER_METHODS
from chase_planner.core.grid import Grid, grid_polygons, vertex_count
from chase_planner.core.obstacles import obstacle_pieces
from chase_planner.core.pursuit import PlannerConfig
from chase_planner.core.sim import run_sim
from chase_planner.core.target import make_motion
from chase_planner.core.world import World
from chase_planner.io.maps import find_map, load_map
from chase_planner.io.nav2_map import grid_of_image, read_map_yaml
import numpy as np

__all__ = ['run_grid_bench', 'to_markdown']

_LOG = logging.getLogger(__name__)

#: grid sides timed (cells)
SIDES = (1000, 4000)


def tiled_house(side: int) -> Grid:
    """Return the house floor plan tiled to ``side`` x ``side`` cells (0.05 m each)."""
    house = grid_of_image(read_map_yaml(find_map('house')))
    reps = (-(-side // house.height), -(-side // house.width))
    return Grid(np.ascontiguousarray(np.tile(house.data, reps)[:side, :side]),
                house.resolution, (0.0, 0.0, 0.0))


def _conversion(side: int, repeats: int) -> Dict[str, Any]:
    grid = tiled_house(side)
    times, split = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = grid_polygons(grid)
        t1 = time.perf_counter()
        pieces = obstacle_pieces([p] for p in result.polygons)
        split.append(time.perf_counter() - t1)
        times.append(t1 - t0)
    return {'side': side, 'occupied': result.occupied, 'polygons': len(result.polygons),
            'vertices': result.vertices, 'holes': sum(len(p.interiors) for p in result.polygons),
            'pieces': len(pieces), 'convert_s': float(np.median(times)),
            'split_s': float(np.median(split))}


def _house_ticks(method: str, seeds: int, ticks: int) -> Dict[str, Any]:
    md = load_map(find_map('house'))
    world = World(md.polygons())
    seconds: List[float] = []
    outcomes = []
    for seed in range(seeds):
        config = PlannerConfig(method=method, chaser_step=0.5, capture_radius=0.3,
                               reachability_guard=True)
        motion = make_motion('random_walk', md.scenario.target, 0.25, world,
                             md.scenario.bounds, seed)
        res = run_sim(world, config, md.scenario.chaser, motion, ticks)
        seconds += res.tick_seconds
        outcomes.append(res.outcome)
    out = _percentiles(seconds)
    out['captured'] = sum(1 for o in outcomes if o == 'captured')
    out['runs'] = seeds
    return out


def run_grid_bench(quick: bool = False, tiny: bool = False) -> Dict[str, Any]:
    """
    Measure grid conversion and the planner on the house; return the figures.

    :param quick: one conversion each, fewer seeds and ticks.
    :param tiny: a smoke test: the smaller grid only, one seed of a few ticks.
    """
    quick = quick or tiny
    repeats = 1 if quick else 3
    conversions = []
    for side in SIDES[:1] if tiny else SIDES:
        _LOG.info('grids: %d x %d cells, %d run(s)', side, side, repeats)
        conversions.append(_conversion(side, repeats))
    seeds, ticks = (1, 50) if tiny else (1, 300) if quick else (5, 1000)
    house, generated = {}, {}
    for method in PAPER_METHODS:
        _LOG.info('grids: planner on the house, %s, %d seeds', method, seeds)
        house[method] = _house_ticks(method, seeds, ticks)
        _LOG.info('grids: planner on a generated world of 1,000 obstacles, %s', method)
        generated[method] = _run_generated(1000, method,
                                           30 if tiny else 100 if quick else 400, seeds)
    md = load_map(find_map('house'))
    return {'conversions': conversions, 'house': house, 'generated': generated,
            'house_polygons': len(md.polygons()),
            'house_vertices': vertex_count(md.polygons()),
            'quick': quick}


def to_markdown(r: Dict[str, Any]) -> str:
    """Render the figures as the grids section of the benchmark report."""
    lines = ['## Occupancy grids (`chase bench --grids`)', '',
             'The house floor plan tiled to the size; convert = cells to validated polygons '
             '(`grid_polygons`), split = the hole-free pieces obstacle_map publishes. '
             'Median of 3 runs (1 with `--quick`).', '',
             '| cells | occupied | polygons | holes | vertices | pieces | convert s | split s '
             '| convert <= 1 s |', '|---|---|---|---|---|---|---|---|---|']
    for c in r['conversions']:
        goal = '' if c['side'] != 4000 else ('yes' if c['convert_s'] <= 1.0 else '**no**')
        lines.append(f'| {c["side"]} x {c["side"]} | {c["occupied"]:,} | {c["polygons"]:,} | '
                     f'{c["holes"]:,} | {c["vertices"]:,} | {c["pieces"]:,} | '
                     f'{c["convert_s"]:.3f} | {c["split_s"]:.3f} | {goal} |')
    lines += ['', f'Planner per tick on the house ({r["house_polygons"]} polygons, '
              f'{r["house_vertices"]:,} vertices) beside a generated world of 1,000 obstacles:',
              '', '| method | house p50 us | house p99 us | house captured | generated p50 us '
              '| generated p99 us |', '|---|---|---|---|---|---|']
    for m in PAPER_METHODS:
        h, g = r['house'][m], r['generated'][m]
        lines.append(f'| {m} | {h["p50_us"]:.1f} | {h["p99_us"]:.1f} | '
                     f'{h["captured"]}/{h["runs"]} | {g["p50_us"]:.1f} | {g["p99_us"]:.1f} |')
    return '\n'.join(lines) + '\n'
