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
The node part: the planner flood, the recorder SIGKILLs and the loader's cost.

The flood is :mod:`~chase_planner.bench.reliability.flood`, the loader
:mod:`~chase_planner.bench.reliability.loader`, the kills
:func:`chase_planner.bench.recorder.kill_trials`.
"""

import logging
from typing import Any, Dict, List, Tuple

from chase_planner.bench.reliability.flood import planner_flood
from chase_planner.bench.reliability.loader import loader_cost
from chase_planner.bench.reliability.report import met

__all__ = ['goals', 'nodes', 'section']

_LOG = logging.getLogger(__name__)


def nodes(sizes: Dict[str, int], seed: int = 0) -> Dict[str, Any]:
    """Run the node part at ``sizes``: the planner flood, recorder SIGKILLs, the loader."""
    from chase_planner.bench.recorder import kill_trials
    _LOG.info('nodes: planner flood of %d-point polygons', sizes['flood_points'])
    out = {'flood': planner_flood(sizes['flood_points'], seed=seed,
                                  settle_s=10.0 if sizes['flood_points'] >= 100000 else 4.0)}
    _LOG.info('nodes: %d recorder SIGKILLs', sizes['kills'])
    short = sizes['kills'] < 5
    out['kills'] = kill_trials(sizes['kills'], min_s=0.5 if short else 1.0,
                               max_s=1.0 if short else 4.0, seed=1)
    out['kills'].pop('trials', None)
    out['kills']['count'] = sizes['kills']
    _LOG.info('nodes: loading a map of %d polygons', sizes['map_polygons'])
    out['loader'] = loader_cost(sizes['map_polygons'], seed)
    return out


# --- the report --------------------------------------------------------------------------------

def goals(n: Dict[str, Any]) -> List[Tuple[str, str]]:
    """Return the node part's rows of the goals table: (goal, result)."""
    fl, k = n['flood'], n['kills']
    return [('no tick gap over 2 periods while 100k-point polygons arrive',
             f'largest gap {fl["max_gap_periods"]:.1f} periods ({fl["points"]:,}-point '
             f'polygons): {met(fl["max_gap_periods"] <= 2.0)}'),
            (f'recorder SIGKILL x {k["count"]}: every bag repaired, nothing older than '
             '0.5 s lost',
             f'repaired {k["all_repaired"]}, oldest lost {k["max_oldest_lost_age_s"]:.2f}'
             f' s: {met(k["all_repaired"] and k["max_oldest_lost_age_s"] <= 0.5)}')]


def section(n: Dict[str, Any]) -> List[str]:
    """Return the node part's sections of the report (markdown lines, a blank line first)."""
    fl, k, ld = n['flood'], n['kills'], n['loader']
    lines = ['', '## Nodes (item 4) and the recorder', '',
             f'A planner at {fl["rate"]:g} Hz in its own process while ten '
             f'{fl["points"]:,}-point polygons, a {fl["points"]:,}-point circle and a '
             '150-vertex random self-intersecting ring arrive on `obstacles` (one every '
             "0.3 s): the gaps are read from the commands' stamps.", '',
             f'- commands received {fl["commands"]} of {fl["expected"]} expected in '
             f'{fl["seconds"]:.1f} s; largest gap {fl["max_gap_periods"]:.1f} periods; gaps '
             f'over 2 periods: {fl["gaps_over_2_periods"]}',
             f'- planner RSS {fl["rss_before_mb"]:.0f} MB before, {fl["rss_peak_mb"]:.0f} MB '
             'at peak',
             f'- recorder SIGKILL x {k["count"]} at 500 msg/s: every bag repaired: '
             f'{k["all_repaired"]}; oldest lost message {k["max_oldest_lost_age_s"]:.2f} s; '
             f'lost before the last second: {k["lost_before_last_second"]}', '',
             "## The loader's cost (item 4)", '']
    if 'error' in ld:
        lines.append(f'A map of {ld["polygons"]:,} polygons ({ld["mb"]:.0f} MB): '
                     f'failed: {ld["error"]}')
    else:
        lines.append(f'A map of {ld["polygons"]:,} random 8-gons ({ld["mb"]:.0f} MB): '
                     f'load_map {ld["load_s"]:.1f} s, World build {ld["world_s"]:.1f} s, '
                     f'peak {ld["peak_mb"]:.0f} MB (one process).')
    return lines
