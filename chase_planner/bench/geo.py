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
GPS and geographic maps: the cost of a fix in the planner, of the real map, a GPS chase.

``chase bench --geo``: one NavSatFix converted inside the planner's target callback (check,
projection, covariance into map axes; p50, p99), loading ``config/maps/boston_harbor.geojson``
(projected about its centre), and a GPS chase on that map at 50 Hz (target_emulator publishing
fixes, planner on ``target_source: fix``) with the node's per-tick time (goal p99 <= 2 ms).
"""

import logging
import time
from typing import Dict, List

from chase_planner.bench.nodes import _close, _executor, _isolated, _overrides, _percentile
from chase_planner.bench.nodes import _spin_for, quiet_node_logs
from chase_planner.core.status import Status
from chase_planner.io.maps import find_map, load_map

_LOG = logging.getLogger(__name__)

#: the real map
MAP = 'boston_harbor'
#: the node's per-tick latency goal, ms (p99)
TICK_GOAL_MS = 2.0


def bench_fix_callback(n: int) -> Dict:
    """Time the planner's target/fix callback on ``n`` fixes (with and without covariance)."""
    from chase_planner.ros.planner_node import PlannerNode
    from sensor_msgs.msg import NavSatFix, NavSatStatus

    out: Dict = {}
    rejected = 0   # the fixes are good: none may be dropped
    with _isolated() as ctx:
        planner = PlannerNode(context=ctx, parameter_overrides=_overrides(
            target_source='fix', datum_latitude=42.32, datum_longitude=-70.98))
        try:
            gps = planner._gps
            for label, cov in (('covariance', NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN),
                               ('no_covariance', NavSatFix.COVARIANCE_TYPE_UNKNOWN)):
                msg = NavSatFix()
                msg.status.status = NavSatStatus.STATUS_FIX
                msg.position_covariance = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 4.0]
                msg.position_covariance_type = cov
                times: List[float] = []
                for k in range(n):
                    msg.latitude = 42.32 + 1e-6 * (k % 1000)
                    msg.longitude = -70.98 + 1e-6 * (k % 777)
                    t0 = time.perf_counter()
                    gps._target(msg)
                    times.append(time.perf_counter() - t0)
                times.sort()
                if planner.counts['rejected_target_no_fix'] != rejected:
                    raise RuntimeError('geo bench: the planner dropped a good fix')
                out[label] = {'samples': n, 'p50_us': 1e6 * _percentile(times, 50),
                              'p99_us': 1e6 * _percentile(times, 99)}
        finally:
            planner.destroy_node()
    return out


def bench_map_load(repeats: int) -> Dict:
    """Time loading (and projecting) the real map."""
    path = find_map(MAP)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        md = load_map(path)
        times.append(time.perf_counter() - t0)
    times.sort()
    return {'map': path.name, 'polygons': len(md.polygons()),
            'vertices': sum(len(p.exterior.coords) for p in md.polygons()),
            'p50_ms': 1e3 * _percentile(times, 50), 'max_ms': 1e3 * times[-1]}


def bench_gps_chase(seconds: float, rate: float = 50.0) -> Dict:
    """Run a GPS chase on the real map at ``rate``; return the planner's per-tick times."""
    from chase_planner.ros.planner_node import PlannerNode
    from chase_planner.ros.target_emulator_node import TargetEmulatorNode

    class Timed(PlannerNode):

        def __init__(self, **kw):
            super().__init__(**kw)
            self.timings: List[float] = []

        def _on_tick(self):
            chasing = self.status != Status.CAPTURED
            t0 = time.perf_counter()
            super()._on_tick()
            if chasing:               # the ticks of the chase, not those holding after it
                self.timings.append(time.perf_counter() - t0)

    path = str(find_map(MAP))
    with _isolated() as ctx:
        ex = _executor('single_threaded', ctx)
        planner = Timed(context=ctx, parameter_overrides=_overrides(
            target_source='fix', map_file=path, tick_rate=rate, chaser_speed=10.0 * rate,
            method='iterative_recovery', target_timeout=1.0))
        emulator = TargetEmulatorNode(context=ctx, parameter_overrides=_overrides(
            output='fix', gps_noise=1.0, map_file=path, rate=rate, max_speed=5.0 * rate))
        ex.add_node(planner)
        ex.add_node(emulator)
        _spin_for(ex, seconds)
        times = sorted(planner.timings[5:])
        result = {'rate_hz': rate, 'ticks': len(times), 'status': planner.status,
                  'p50_ms': 1e3 * _percentile(times, 50),
                  'p99_ms': 1e3 * _percentile(times, 99),
                  'max_ms': 1e3 * times[-1] if times else 0.0,
                  'tick_errors': planner.counts['tick_errors'], 'goal_ms': TICK_GOAL_MS}
        _close(ex, planner, emulator)
    return result


def run_geo_bench(quick: bool = False, tiny: bool = False) -> Dict:
    """Run the three measurements (``quick``: fewer samples, a shorter chase; ``tiny``: fewer)."""
    with quiet_node_logs():
        _LOG.info('geo: fix callback')
        fix = bench_fix_callback(200 if tiny else 2000 if quick else 20000)
        _LOG.info('geo: real map load')
        load = bench_map_load(1 if tiny else 5 if quick else 30)
        _LOG.info('geo: GPS chase at 50 Hz on %s', MAP)
        chase = bench_gps_chase(1.0 if tiny else 2.0 if quick else 15.0)
    return {'fix': fix, 'load': load, 'chase': chase, 'quick': quick}


def to_markdown(result: Dict) -> str:
    """Return the results as a markdown section."""
    f, ld, c = result['fix'], result['load'], result['chase']
    lines = ['## GPS and geographic maps', '',
             'Command: `chase bench --geo`.', '',
             '| measurement | samples | p50 | p99 |', '|---|---|---|---|']
    for label in ('covariance', 'no_covariance'):
        r = f[label]
        what = label.replace('_', ' ')
        lines.append(f"| one NavSatFix in the planner's target callback ({what}) "
                     f'| {r["samples"]} | {r["p50_us"]:.1f} us | {r["p99_us"]:.1f} us |')
    lines += ['', f'Loading `{ld["map"]}` ({ld["polygons"]} polygons, {ld["vertices"]} '
              f'vertices, projected about its centre): p50 {ld["p50_ms"]:.1f} ms, max '
              f'{ld["max_ms"]:.1f} ms.', '',
              f'GPS chase on it at {c["rate_hz"]:g} Hz until capture (emulator publishing '
              f'fixes with 1 m noise, planner on target/fix, iterative_recovery): '
              f'{c["ticks"]} ticks, per-tick time p50 {c["p50_ms"]:.3f} ms, p99 '
              f'{c["p99_ms"]:.3f} ms (goal <= {c["goal_ms"]:g} ms: '
              f'{"met" if c["p99_ms"] <= c["goal_ms"] else "NOT met"}), max '
              f'{c["max_ms"]:.2f} ms, {c["tick_errors"]} tick errors, final status '
              f'{c["status"]}.', '']
    return '\n'.join(lines)
