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
The capture table of docs/design.md section 18.4: each body on the committed maps.

For every committed GeoJSON map with a scenario (Boston harbour aside: its lon/lat scenario is
a long sea chase), the paper's two methods and visibility, and each body, the run that
``chase sim --map M --method X --chaser-step 0.1 --kinematics K [--allow-reverse]
--target-motion static`` makes
(default limits; at most 2000 ticks, and 5 N + 100 for a body, N the holonomic
chaser's ticks): captured or not, the ticks, the counted stops, and the ticks
over the holonomic chaser's. A target is reachable when the holonomic chaser (``chase sim``
without ``--kinematics``) captures it; the ratio is over its ticks.

    python3 tools/body_capture_table.py [--motion static] [--bodies ackermann,ackermann+r]
"""

import argparse
from pathlib import Path
import statistics
import sys

from chase_planner.core.params import BodyParams, PlannerConfig
from chase_planner.core.sim import run_sim
from chase_planner.core.target import make_motion
from chase_planner.core.world import World
from chase_planner.io.maps import load_map

MAPS = Path(__file__).resolve().parents[1] / 'config' / 'maps'
METHODS = ('shortest_leap', 'iterative_recovery', 'visibility')
BODIES = {'holonomic': BodyParams(),
          'diff_drive': BodyParams(kinematics='diff_drive'),
          'ackermann': BodyParams(kinematics='ackermann', allow_reverse=False),
          'ackermann+r': BodyParams(kinematics='ackermann', allow_reverse=True)}


def main() -> int:
    """Print one line per run, then the table."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    p.add_argument('--motion', default='static')
    p.add_argument('--bodies', default='diff_drive,ackermann,ackermann+r')
    p.add_argument('--maps', default='')
    p.add_argument('--max-ticks', type=int, default=2000)
    p.add_argument('--chaser-step', type=float, default=0.1)
    args = p.parse_args()
    names = args.maps.split(',') if args.maps else sorted(
        f.stem for f in MAPS.glob('*.geojson') if f.stem != 'boston_harbor')
    bodies = args.bodies.split(',')
    rows = {b: [] for b in bodies}
    for name in names:
        md = load_map(MAPS / f'{name}.geojson')
        sc = md.scenario
        if sc is None or sc.chaser is None or sc.target is None:
            continue
        world = World(md.polygons())
        for method in METHODS:
            cfg = PlannerConfig(method=method, chaser_step=args.chaser_step)

            def run(body, ticks):
                m = make_motion(args.motion, sc.target, 0.04, world, sc.bounds, 0)
                return run_sim(world, cfg, sc.chaser, m, ticks, body=body)
            holo = run(BODIES['holonomic'], args.max_ticks)
            if holo.outcome != 'captured':
                print(f'{name:18} {method:18} holonomic {holo.outcome}: not reachable')
                continue
            for b in bodies:
                res = run(BODIES[b], min(args.max_ticks, 5 * holo.ticks + 100))
                ratio = res.ticks / holo.ticks
                rows[b].append((res.outcome == 'captured', ratio, res.trace['stops']))
                print(f'{name:18} {method:18} {b:12} {res.outcome:10} ticks {res.ticks:5} '
                      f'holonomic {holo.ticks:5} x{ratio:5.2f} stops {res.trace["stops"]}',
                      flush=True)
    print('\n| body | captured / reachable | median ticks / holonomic (captured) '
          '| runs with stops |')
    print('|---|---|---|---|')
    for b in bodies:
        r = rows[b]
        got = [x[1] for x in r if x[0]]
        med = f'{statistics.median(got):.2f}' if got else '-'
        print(f'| {b} | {len(got)}/{len(r)} | {med} | {sum(1 for x in r if x[2])} |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
