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
The reliability suite: seeded adversarial runs that count violations of the core's promises.

One module per part and one runner, as ``bench/`` is for the benchmarks; each part is a pure
function of its sizes and seed that returns counts (rclpy only inside the node parts):

- :mod:`~.sweeps` (``sweep``): random worlds (:mod:`~.worlds`) x the 7 methods x ticks with a
  moving target; every tick is checked against the raw polygons (finite, step <= h, clearance
  >= robot_radius) and, with the reachability guard on, its verdict against free regions
  computed independently of the World (:class:`~.worlds.FreeRegions`).
- :mod:`~.fuzzers` (``fuzz``): malformed targets, polygons, GeoJSON documents, parameters and
  (:mod:`~.bags`) damaged bags; the contract is no traceback, a refusal of one line (<= 300
  characters) of the expected type, and no change of state on refusal.
- :mod:`~.node_checks` (``nodes``): a 10 Hz planner while huge polygons arrive
  (:mod:`~.flood`: largest gap between commands, RSS growth), recorder SIGKILLs, and the
  loader's cost on a large map (:mod:`~.loader`).
- :mod:`~.soak` (``soak``, only when asked): the four nodes and a fleet of 50 at 50 Hz for
  minutes, RSS, tick periods, counters and errors over time.

:func:`~.runner.run_reliability` runs them at full or quick size; :func:`~.runner.to_markdown`
renders the report ``chase reliability`` writes (docs/reliability.md with ``--update-docs``).
The names below are the suite's public ones, importable from this package.
"""

from chase_planner.bench.reliability.bags import fuzz_bag_files
from chase_planner.bench.reliability.flood import flood_rings, planner_flood, rss_mb
from chase_planner.bench.reliability.fuzzers import (
    fuzz, fuzz_maps, fuzz_node_params, fuzz_params, fuzz_polygons, fuzz_targets, FuzzCounts,
    MAX_MESSAGE, NODE_CASES)
from chase_planner.bench.reliability.loader import big_map, loader_cost
from chase_planner.bench.reliability.node_checks import nodes
from chase_planner.bench.reliability.report import ALL_METHODS
from chase_planner.bench.reliability.runner import (
    DEFAULT_PARTS, PARTS, run_reliability, SIZES, to_markdown)
from chase_planner.bench.reliability.soak import run_soak
from chase_planner.bench.reliability.sweeps import sweep, SWEEP_KINDS, sweep_world, SweepCounts
from chase_planner.bench.reliability.worlds import ARENA, FreeRegions, KINDS, random_world

__all__ = ['ALL_METHODS', 'ARENA', 'DEFAULT_PARTS', 'FreeRegions', 'FuzzCounts', 'KINDS',
           'MAX_MESSAGE', 'NODE_CASES', 'PARTS', 'SIZES', 'SWEEP_KINDS', 'SweepCounts',
           'big_map', 'flood_rings', 'fuzz', 'fuzz_bag_files', 'fuzz_maps', 'fuzz_node_params',
           'fuzz_params', 'fuzz_polygons', 'fuzz_targets', 'loader_cost', 'nodes',
           'planner_flood', 'random_world', 'rss_mb', 'run_reliability', 'run_soak', 'sweep',
           'sweep_world', 'to_markdown']
