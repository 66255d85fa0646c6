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
The soak: the four nodes and a fleet of 50 run for minutes at 50 Hz on a chase never won.

Every node is its own process, started as in :mod:`~chase_planner.bench.reliability.flood`
(:func:`~chase_planner.bench.reliability.flood.start_node`): ``obstacle_map`` publishes four
boxes, ``target_emulator`` drives the target round a circle of radius 10 m at 2 m/s, the
``planner`` chases it at 1 m/s from the centre, the ``recorder`` records the chase, and a
``fleet`` process hosts 50 chasers at 1 m/s and their 50 emulated patrols at 0.5 m/s.

The target is never caught, and not by luck. A pursuer that heads for a target on a circle at
half its speed from inside the circle stays inside it and closes on the circle of half its
radius (the circular pursuit curve): the planner's chaser stays about 8.7 m from its target,
and the four boxes (all within 5.7 m of the centre) only make it go round them. The fleet's
chasers start ``1 m/s x the soak + 100 m`` from the nearest patrol, so they cannot reach one in
the time. The soak counts the captures and the closest the planner came, so a capture would
show.

Measured: RSS of every process once a second; the tick periods from the stamps the planner
(``chaser/cmd_pose``), the fleet (``chaser_0/chaser/cmd_pose``) and the emulator
(``target/pose``) put on their messages, so the harness's own delays do not count; the
planner's counters from its ``diagnostics`` and the messages this listener and the bag got
(dropped = ticks counted by the planner - commands received); ERROR and FATAL log lines and
tracebacks in each process's output; and a PNG of RSS and tick period over time.
"""

import json
import logging
import math
import os
import re
import shutil
import tempfile
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

from chase_planner.bench.reliability.flood import rss_mb, start_node, stop_node
from chase_planner.bench.reliability.report import met
from chase_planner.core.status import Status
import numpy as np

__all__ = ['GOAL_GAP_PERIODS', 'GOAL_RSS_MB', 'NODES', 'goals', 'plot_soak', 'run_soak',
           'section']

_LOG = logging.getLogger(__name__)

#: the processes of the soak, in the order of the report: name -> module of chase_planner.ros
NODES = {'planner': 'planner_node', 'target_emulator': 'target_emulator_node',
         'obstacle_map': 'obstacle_map_node', 'recorder': 'recorder_node',
         'fleet': 'fleet_node'}
#: the goals of the soak: RSS growth after the first minute, MB; largest tick gap, periods
GOAL_RSS_MB = 10.0
GOAL_GAP_PERIODS = 3.0
#: RSS growth is counted from this long after the start (or a quarter of a shorter soak), s
WARM_S = 60.0
#: the planner's target circle: radius, m, and its speed over the chaser's
CIRCLE_R = 10.0
TARGET_SPEED = 2.0
CHASER_SPEED = 1.0
#: the counters of the planner's diagnostics the report follows over time
COUNTERS = ('ticks', 'late_ticks', 'tick_errors', 'world_errors', 'rejected_obstacles',
            'rejected_target_nonfinite', 'rejected_target_range', 'rejected_target_frame',
            'obstacles')
#: what counts as an error in a process's output
_ERROR = re.compile(r'\[(ERROR|FATAL)\]|Traceback \(most recent call last\)')


def _boxes() -> Dict[str, Any]:
    """Return the obstacle map of the soak: four 1 m boxes at 5 m from the centre."""
    feats = []
    for k in range(4):
        a = math.pi / 4 + k * math.pi / 2
        cx, cy = 5.0 * math.cos(a), 5.0 * math.sin(a)
        ring = [[cx - 0.5, cy - 0.5], [cx + 0.5, cy - 0.5], [cx + 0.5, cy + 0.5],
                [cx - 0.5, cy + 0.5], [cx - 0.5, cy - 0.5]]
        feats.append({'type': 'Feature', 'properties': {'id': f'box{k}'},
                      'geometry': {'type': 'Polygon', 'coordinates': [ring]}})
    return {'type': 'FeatureCollection', 'features': feats}


def _circle(n: int = 72) -> List[float]:
    """Return the target's waypoints, a ``n``-gon of radius CIRCLE_R, as [x0, y0, ...]."""
    out: List[float] = []
    for k in range(n):
        a = 2 * math.pi * k / n
        out += [round(CIRCLE_R * math.cos(a), 6), round(CIRCLE_R * math.sin(a), 6)]
    return out


def _fleet_params(chasers: int, rate: float, seconds: float) -> Dict[str, Any]:
    """
    Return the fleet's parameters: chasers on the left, patrols out of their reach.

    :param seconds: the time the chasers have, start-up included
    """
    half = (CHASER_SPEED * seconds + 100.0) / 2 + 12.0
    cols = max(1, int(math.ceil(math.sqrt(chasers))))
    starts, targets = [], []
    for k in range(chasers):
        dy = 3.0 * (k // cols) - 1.5 * cols
        dx = 3.0 * (k % cols)
        starts += [-half - dx, dy]
        targets += [half + dx * 5.0, dy * 5.0]     # patrols of 12 m squares, 15 m apart
    span = half + 3.0 * cols * 5.0 + 30.0
    return {'chasers': chasers, 'targets': chasers, 'tick_rate': rate,
            'chaser_speed': CHASER_SPEED, 'max_speed': 0.5, 'motion': 'patrol',
            'spare': 'hold', 'chaser_starts': starts, 'target_starts': targets,
            'bounds': [-span, -span, span, span]}


def _periods(stamps: Sequence[float], rate: float) -> Dict[str, Any]:
    """Return the tick periods of a stream of stamps: count, p50, p99, largest gap."""
    if len(stamps) < 2:
        return {'messages': len(stamps), 'p50_ms': None, 'p99_ms': None, 'max_ms': None,
                'max_gap_periods': None, 'gaps_over_goal': 0, 'late': 0}
    d = np.diff(np.asarray(stamps))
    return {'messages': len(stamps), 'p50_ms': float(np.percentile(d, 50) * 1e3),
            'p99_ms': float(np.percentile(d, 99) * 1e3), 'max_ms': float(d.max() * 1e3),
            'max_gap_periods': float(d.max() * rate),
            'gaps_over_goal': int(np.count_nonzero(d * rate > GOAL_GAP_PERIODS)),
            'late': int(np.count_nonzero(d * rate > 1.5))}


def _windows(stamps: Sequence[float], t0: float,
             window: float) -> List[Tuple[float, float, float]]:
    """Return (minute, p99 ms, largest ms) of the tick periods per ``window`` seconds."""
    s = np.asarray(stamps)
    if len(s) < 3:
        return []
    d, at = np.diff(s), s[1:] - t0
    out = []
    for lo in np.arange(0.0, float(at.max()) + window, window):
        sel = d[(at >= lo) & (at < lo + window)]
        if len(sel):
            out.append((float((lo + window / 2) / 60.0), float(np.percentile(sel, 99) * 1e3),
                        float(sel.max() * 1e3)))
    return out


def _errors(path: str) -> Tuple[int, List[str]]:
    """
    Return how many error lines a process's output has, and the first three.

    A line shown that starts a traceback ends with the traceback's last line, the exception.
    """
    try:
        with open(path, encoding='utf-8', errors='replace') as f:
            text = [line.rstrip() for line in f]
    except OSError:
        return 0, []
    at = [i for i, line in enumerate(text) if _ERROR.search(line)]
    shown = []
    for i in at[:3]:
        end = i + 1
        while end < len(text) and (text[end].startswith((' ', 'Traceback')) or not text[end]):
            end += 1
        tail = f' ... {text[end].strip()}' if end > i + 1 and end < len(text) else ''
        shown.append((text[i].strip() + tail)[:300])
    return len(at), shown


def _bag_stamps(bag: str, topic: str) -> Optional[List[float]]:
    """Return the header stamps of ``topic``'s messages in the recorder's bag (None: none)."""
    from chase_planner.io.bag import BagError, read_messages
    try:
        out = []
        for m in read_messages(bag, [topic]):
            st = m.decode().header.stamp
            out.append(st.sec + 1e-9 * st.nanosec)
        return out
    except BagError:
        return None


class _StartError(RuntimeError):
    """A soak node did not start ticking."""


class _Listener:
    """The soak's own node: the stamps, statuses, distances and diagnostics it hears."""

    def __init__(self, ctx: Any, namespace: str) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped
        from rclpy.executors import SingleThreadedExecutor
        from std_msgs.msg import Float64, String
        from chase_planner.ros import qos
        self.node = rclpy.create_node('reliability_soak', context=ctx, namespace=namespace)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(self.node)
        self.stamps: Dict[str, List[float]] = {'planner': [], 'fleet': [], 'target_emulator': []}
        self.captures = 0
        self.statuses: Dict[str, int] = {}
        self.min_distance = math.inf
        self.diag: Dict[str, str] = {}
        self.diag_stamp: Optional[float] = None
        for name, topic, profile in (('planner', 'chaser/cmd_pose', qos.CMD_QOS),
                                     ('fleet', 'chaser_0/chaser/cmd_pose', qos.CMD_QOS),
                                     ('target_emulator', 'target/pose', qos.CMD_QOS)):
            self.node.create_subscription(
                PoseStamped, topic, lambda m, s=self.stamps[name]: s.append(
                    m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec), profile)
        self.node.create_subscription(String, 'chase/status', self._on_status, qos.STATUS_QOS)
        self.node.create_subscription(Float64, 'chase/distance', self._on_distance,
                                      qos.DISTANCE_QOS)
        self.node.create_subscription(DiagnosticArray, 'diagnostics', self._on_diag,
                                      qos.DIAGNOSTICS_QOS)

    def _on_status(self, msg: Any) -> None:
        self.statuses[msg.data] = self.statuses.get(msg.data, 0) + 1
        self.captures += msg.data == Status.CAPTURED.value

    def _on_distance(self, msg: Any) -> None:
        if math.isfinite(msg.data):
            self.min_distance = min(self.min_distance, msg.data)

    def _on_diag(self, msg: Any) -> None:
        for st in msg.status:
            if st.name.endswith(': planner'):
                self.diag = {kv.key: kv.value for kv in st.values}
                self.diag_stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()


def _counter(diag: Dict[str, str], key: str) -> Optional[int]:
    try:
        return int(float(diag[key]))
    except (KeyError, ValueError):
        return None


def run_soak(seconds: float, plot: Optional[str] = None, seed: int = 0, rate: float = 50.0,
             fleet: int = 50, start_timeout: float = 120.0,
             logs: Optional[str] = None) -> Dict[str, Any]:
    """
    Run the soak for ``seconds`` once every node ticks; return its figures.

    :param seconds: how long the measured part lasts (after the start-up)
    :param plot: the PNG of RSS and tick period over time (None: none)
    :param seed: the seed of the emulator and the fleet
    :param rate: the planner's, the emulator's and the fleet's tick rate, Hz
    :param fleet: chasers (and patrols) of the fleet process
    :param start_timeout: how long the nodes may take to start ticking, s
    :param logs: a directory to keep each process's output in (``<name>.log``; None: none)
    :return: the figures; ``{'error': ...}`` when a node did not start ticking within
        ``start_timeout`` (or exited during the start-up)
    """
    from chase_planner.bench.recorder import _Env
    tmp = tempfile.mkdtemp(prefix='chase-soak-')
    saved = os.environ.get('ROS_LOG_DIR')
    try:
        with _Env():
            os.environ['ROS_LOG_DIR'] = os.path.join(tmp, 'ros-log')
            out = _soak(tmp, seconds, seed, rate, fleet, start_timeout)
    except _StartError as exc:
        out = {'error': str(exc), 'seconds': seconds}
    finally:
        if logs is not None:
            os.makedirs(logs, exist_ok=True)
            for name in NODES:
                if os.path.exists(os.path.join(tmp, f'{name}.log')):
                    shutil.copy(os.path.join(tmp, f'{name}.log'), logs)
        if saved is None:
            os.environ.pop('ROS_LOG_DIR', None)
        else:
            os.environ['ROS_LOG_DIR'] = saved
        shutil.rmtree(tmp, ignore_errors=True)
    if plot is not None and 'error' not in out:
        plot_soak(out, plot)
        out['plot'] = plot
    if logs is not None:
        out['logs'] = logs
    return out


def _soak(tmp: str, seconds: float, seed: int, rate: float, fleet: int,
          start_timeout: float) -> Dict[str, Any]:
    import rclpy
    from rclpy.context import Context
    map_path = os.path.join(tmp, 'boxes.geojson')
    with open(map_path, 'w', encoding='utf-8') as f:
        json.dump(_boxes(), f)
    bag = os.path.join(tmp, 'bag')
    params = {
        'obstacle_map': {'map_file': map_path},
        'target_emulator': {'motion': 'waypoints', 'waypoints': _circle(), 'rate': rate,
                            'max_speed': TARGET_SPEED * CHASER_SPEED, 'start_x': CIRCLE_R,
                            'start_y': 0.0, 'seed': seed},
        'planner': {'tick_rate': rate, 'chaser_speed': CHASER_SPEED, 'start_x': 0.0,
                    'start_y': 0.0},
        'recorder': {'output': bag},
        'fleet': dict(_fleet_params(fleet, rate, seconds + start_timeout + 30.0), seed=seed),
    }
    logs = {name: os.path.join(tmp, f'{name}.log') for name in NODES}
    procs: Dict[str, Any] = {}
    files = {name: open(path, 'w', encoding='utf-8') for name, path in logs.items()}
    codes: Dict[str, Optional[int]] = {}
    # a namespace of its own: a test of another run on the same domain id cannot mix in
    namespace = f'/soak_{os.getpid()}'
    ctx = Context()
    rclpy.init(context=ctx)
    listener = _Listener(ctx, namespace)
    rss: Dict[str, List[float]] = {name: [] for name in NODES}
    times: List[float] = []
    series: List[Dict[str, Any]] = []
    try:
        for name in ('recorder', 'obstacle_map', 'target_emulator', 'planner', 'fleet'):
            procs[name] = start_node(NODES[name], params[name], 'info', files[name],
                                     namespace)
        _LOG.info('soak: %s started; waiting for every node to tick', ', '.join(procs))
        deadline = time.monotonic() + start_timeout
        while not (all(listener.stamps.values())
                   and (_counter(listener.diag, 'obstacles') or 0) > 0):
            if time.monotonic() > deadline:
                heard = ', '.join(k for k, v in listener.stamps.items() if v) or 'nothing'
                raise _StartError(f'the soak nodes did not start ticking in {start_timeout:g} '
                                  f's (heard: {heard})')
            dead = [n for n, p in procs.items() if p.poll() is not None]
            if dead:
                raise _StartError(f'{", ".join(dead)} exited during the start-up')
            listener.spin(0.2)
        t0 = time.time()
        first_diag = (listener.diag_stamp, _counter(listener.diag, 'ticks'))
        _LOG.info('soak: running for %.0f s', seconds)
        every = max(1.0, seconds / 12.0)
        next_row = 0.0
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            listener.spin(min(1.0, max(0.0, end - time.monotonic())))
            t = time.time() - t0
            times.append(t)
            for name, p in procs.items():
                v = rss_mb(p.pid)
                rss[name].append(math.nan if v is None else v)
            if t >= next_row or time.monotonic() >= end:
                series.append({'minute': t / 60.0, 'rss_mb': {n: r[-1] for n, r in rss.items()},
                               'received': {k: len(v) for k, v in listener.stamps.items()},
                               'diag': {k: _counter(listener.diag, k) for k in COUNTERS}})
                next_row += every
                _LOG.info('soak: %.1f of %.1f min', t / 60.0, seconds / 60.0)
        t1 = time.time()
    finally:
        # the commanding nodes first, the recorder last, so that it has what they sent
        for name in ('planner', 'fleet', 'target_emulator', 'obstacle_map', 'recorder'):
            if name in procs:
                codes[name] = stop_node(procs[name], 15.0)
        listener.spin(0.5)
        listener.close()
        rclpy.try_shutdown(context=ctx)
        for f in files.values():
            f.close()
    return _figures(listener, first_diag, (t0, t1), times, rss, series, codes, logs, bag,
                    f'{namespace}/chaser/cmd_pose', rate, seconds, fleet)


def _figures(listener: _Listener, first_diag: Tuple[Optional[float], Optional[int]],
             span: Tuple[float, float], times: List[float],
             rss: Dict[str, List[float]], series: List[Dict[str, Any]],
             codes: Dict[str, Optional[int]], logs: Dict[str, str], bag: str, topic: str,
             rate: float, seconds: float, fleet: int) -> Dict[str, Any]:
    """Return the soak's figures from what was heard and sampled."""
    warm = min(WARM_S, seconds / 4.0)
    procs = {}
    for name in NODES:
        r = np.asarray(rss[name], dtype=float)
        t = np.asarray(times)
        after = r[t >= warm] if len(r) else r
        after = after[np.isfinite(after)] if len(after) else after
        base = float(after[0]) if len(after) else None
        errors, examples = _errors(logs[name])
        procs[name] = {
            'rss_start_mb': float(r[0]) if len(r) else None,
            'rss_warm_mb': base, 'rss_end_mb': float(after[-1]) if len(after) else None,
            'rss_peak_mb': float(after.max()) if len(after) else None,
            'rss_growth_mb': float(after[-1] - after[0]) if len(after) else None,
            'rss_peak_growth_mb': float(after.max() - after[0]) if len(after) else None,
            'exit_code': codes.get(name), 'errors': errors, 'error_examples': examples}
    ticks = {}
    t0, t1 = span
    for name, stamps in listener.stamps.items():
        s = [v for v in stamps if t0 <= v <= t1]       # the measured span: the nodes' stamps
        ticks[name] = dict(_periods(s, rate), windows=_windows(s, t0, max(5.0, seconds / 60.0)))
    # the commands of the ticks the planner counted between two of its diagnostics
    (at0, ticks0), at1 = first_diag, listener.diag_stamp
    ticks1 = _counter(listener.diag, 'ticks')
    planner_ticks = received = None
    if None not in (at0, ticks0, at1, ticks1):
        planner_ticks = ticks1 - ticks0
        received = sum(1 for s in listener.stamps['planner'] if at0 + 1e-6 < s <= at1 + 1e-6)
    diag = listener.diag
    in_bag = _bag_stamps(bag, topic)
    return {
        'seconds': seconds, 'measured_s': times[-1] if times else 0.0, 'rate': rate,
        'fleet_chasers': fleet, 'warm_s': warm, 'processes': procs, 'ticks': ticks,
        'captures': listener.captures, 'statuses': dict(listener.statuses),
        'min_distance_m': None if math.isinf(listener.min_distance) else listener.min_distance,
        'planner_counters': {k: _counter(diag, k) for k in COUNTERS},
        'planner_ticks': planner_ticks, 'commands_received': received,
        'dropped': (planner_ticks - received if None not in (planner_ticks, received)
                    else None),
        'commands_heard': ticks['planner']['messages'],
        'commands_in_bag': (None if in_bag is None
                            else sum(1 for v in in_bag if t0 <= v <= t1)),
        'series': series,
        'rss': {'t_s': list(times), **{n: list(v) for n, v in rss.items()}},
    }


def plot_soak(r: Dict[str, Any], path: str) -> None:
    """Write the PNG of a soak: RSS of every process and tick periods over time."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(9, 6.5))
    FigureCanvasAgg(fig)
    top, bottom = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2)
    minutes = np.asarray(r['rss']['t_s']) / 60.0
    for name in NODES:
        top.plot(minutes, r['rss'][name], label=name)
    top.axvline(r['warm_s'] / 60.0, color='grey', lw=0.8, ls=':')
    top.set_ylabel('RSS, MB')
    top.set_title(f'soak: {r["measured_s"] / 60.0:.1f} min at {r["rate"]:g} Hz '
                  f'(fleet of {r["fleet_chasers"]})')
    top.legend(fontsize=8, ncol=3)
    period = 1e3 / r['rate']
    for name in ('planner', 'fleet', 'target_emulator'):
        w = r['ticks'][name]['windows']
        if w:
            line, = bottom.plot([x[0] for x in w], [x[1] for x in w], label=f'{name} p99')
            bottom.plot([x[0] for x in w], [x[2] for x in w], ls='--', color=line.get_color(),
                        lw=0.8, label=f'{name} largest')
    bottom.axhline(period, color='grey', lw=0.8)
    bottom.axhline(GOAL_GAP_PERIODS * period, color='red', lw=0.8, ls=':',
                   label=f'{GOAL_GAP_PERIODS:g} periods')
    bottom.set_xlabel('minutes')
    bottom.set_ylabel('tick period, ms')
    bottom.legend(fontsize=8, ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)


# --- the report --------------------------------------------------------------------------------

def _mb(v: Optional[float]) -> str:
    return '-' if v is None else f'{v:.1f}'


def _ms(v: Optional[float]) -> str:
    return '-' if v is None else f'{v:.1f}'


def goals(s: Dict[str, Any]) -> List[Tuple[str, str]]:
    """Return the soak's rows of the goals table: (goal, result)."""
    if 'error' in s:
        return [('soak: RSS, tick gaps, errors', f'not run: {s["error"]}: {met(False)}')]
    growth = {n: p['rss_peak_growth_mb'] for n, p in s['processes'].items()}
    worst = max(growth, key=lambda n: -math.inf if growth[n] is None else growth[n])
    gaps = {n: t['max_gap_periods'] for n, t in s['ticks'].items()
            if n in ('planner', 'fleet')}
    gap_worst = max(gaps, key=lambda n: -math.inf if gaps[n] is None else gaps[n])
    errors = sum(p['errors'] for p in s['processes'].values())
    unclean = [n for n, p in s['processes'].items() if p['exit_code'] != 0]
    known = all(v is not None for v in growth.values()) and None not in gaps.values()
    minutes = s['measured_s'] / 60.0
    return [
        (f'soak {minutes:.1f} min: RSS growth <= {GOAL_RSS_MB:g} MB after the first '
         f'{s["warm_s"]:.0f} s, every process',
         f'largest {_mb(growth[worst])} MB ({worst}): '
         f'{met(known and growth[worst] <= GOAL_RSS_MB)}'),
        (f'soak: no tick gap over {GOAL_GAP_PERIODS:g} periods (planner, fleet)',
         f'largest {gaps[gap_worst] or math.nan:.1f} periods ({gap_worst}): '
         f'{met(known and gaps[gap_worst] <= GOAL_GAP_PERIODS)}'),
        ('soak: 0 errors',
         f'{errors} ERROR/FATAL lines or tracebacks, exits not 0: '
         f'{", ".join(unclean) or "none"}: {met(errors == 0 and not unclean)}'),
    ]


def section(s: Dict[str, Any]) -> List[str]:
    """Return the soak's section of the report (markdown lines, a blank line first)."""
    if 'error' in s:
        logs = f' Each process\'s output: `{s["logs"]}`.' if s.get('logs') else ''
        return ['', '## Soak (issue item 5)', '', f'Not run: {s["error"]}.{logs}']
    lines = ['', '## Soak (issue item 5)', '',
             f'The four nodes and a fleet of {s["fleet_chasers"]} chasers, each its own process, '
             f'for {s["measured_s"] / 60.0:.1f} min at {s["rate"]:g} Hz once all of them tick '
             f'(bench/reliability/soak.py). The target goes round a circle of {CIRCLE_R:g} m at '
             f'{TARGET_SPEED * CHASER_SPEED:g} m/s and the planner chases it from the centre at '
             f'{CHASER_SPEED:g} m/s, past four boxes: a pursuer at half the speed of a target '
             'on a circle, starting inside it, closes on the circle of half its radius and '
             'never on the target. The fleet chases patrols at 0.5 m/s that start further than '
             'its chasers can go in the time. Captures: '
             f'{s["captures"]}; closest the planner came: '
             f'{_mb(s["min_distance_m"])} m.', '',
             f'| process | RSS at start, MB | after {s["warm_s"]:.0f} s | at the end | peak | '
             'growth (peak) | exit | errors |', '|---|---|---|---|---|---|---|---|']
    for name, p in s['processes'].items():
        lines.append(f'| {name} | {_mb(p["rss_start_mb"])} | {_mb(p["rss_warm_mb"])} | '
                     f'{_mb(p["rss_end_mb"])} | {_mb(p["rss_peak_mb"])} | '
                     f'{_mb(p["rss_growth_mb"])} ({_mb(p["rss_peak_growth_mb"])}) | '
                     f'{"killed" if p["exit_code"] is None else p["exit_code"]} | '
                     f'{p["errors"]} |')
    lines += ['', 'Tick periods from the stamps each node puts on its messages:', '',
              '| stream | messages | p50, ms | p99, ms | largest, ms | largest, periods | '
              f'gaps > 1.5 periods | gaps > {GOAL_GAP_PERIODS:g} periods |',
              '|---|---|---|---|---|---|---|---|']
    streams = {'planner': 'planner `chaser/cmd_pose`',
               'fleet': 'fleet `chaser_0/chaser/cmd_pose`',
               'target_emulator': 'target_emulator `target/pose`'}
    for name, t in s['ticks'].items():
        gap = t['max_gap_periods']
        lines.append(f'| {streams[name]} | {t["messages"]:,} | {_ms(t["p50_ms"])} | '
                     f'{_ms(t["p99_ms"])} | {_ms(t["max_ms"])} | '
                     f'{"-" if gap is None else f"{gap:.2f}"} | {t["late"]} | '
                     f'{t["gaps_over_goal"]} |')
    c = s['planner_counters']
    lines += ['', f'Dropped: the planner counted {s["planner_ticks"]} ticks between its first '
              'and last diagnostics of the soak and this listener received '
              f'{s["commands_received"]} of their commands ({s["dropped"]} dropped); the '
              f'recorder\'s bag holds {s["commands_in_bag"]} of the {s["commands_heard"]} '
              "commands this listener heard stamped in the measured span. The planner's "
              'counters at the end: '
              + ', '.join(f'{k} {v}' for k, v in c.items() if v is not None) + '.',
              '', "Over time (RSS in MB; the planner's counters from `diagnostics`):", '',
              '| minute | ' + ' | '.join(f'{n} RSS' for n in NODES) + ' | planner ticks | '
              'late ticks | tick errors | commands heard | fleet commands heard |',
              '|' + '---|' * (len(NODES) + 6)]
    for row in s['series']:
        d = row['diag']
        lines.append(f'| {row["minute"]:.2f} | ' + ' | '.join(
            _mb(row['rss_mb'][n]) for n in NODES) + f' | {d["ticks"]} | {d["late_ticks"]} | '
            f'{d["tick_errors"]} | {row["received"]["planner"]} | {row["received"]["fleet"]} |')
    for name, p in s['processes'].items():
        lines += [f'- {name}: {e}' for e in p['error_examples']]
    if s.get('logs'):
        lines += ['', f'Each process\'s output: `{s["logs"]}`.']
    if s.get('plot'):
        lines += ['', f'Plot: `{os.path.basename(s["plot"])}` (RSS of every process, and the '
                  'p99 and largest tick period per window, over time).']
    return lines
