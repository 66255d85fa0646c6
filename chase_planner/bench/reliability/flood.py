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
The flood: a planner in its own process while huge polygons arrive on ``obstacles``.

:func:`rss_mb` (a process's resident set) and the way the planner is started here are shared
with :mod:`~chase_planner.bench.reliability.soak`.
"""

import math
import os
import signal
import subprocess
import sys
from typing import Any, Dict, IO, List, Optional, Tuple

import numpy as np

__all__ = ['flood_rings', 'planner_flood', 'ros_value', 'rss_mb', 'start_node', 'stop_node']


def rss_mb(pid: int) -> Optional[float]:
    """Return the resident set of process ``pid`` in MB (None: gone or unreadable)."""
    try:
        with open(f'/proc/{pid}/status', encoding='ascii') as f:
            for line in f:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def ros_value(value: Any) -> str:
    """Return ``value`` as a ``-p name:=value`` word (bools, numbers, strings, lists)."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ','.join(ros_value(v) for v in value) + ']'
    if isinstance(value, float):
        return repr(value)
    return str(value)


def start_node(module: str, params: Dict[str, Any], log_level: str = 'error',
               output: Optional[IO] = None, namespace: str = '') -> subprocess.Popen:
    """
    Start ``chase_planner.ros.<module>`` (its ``main``, as the executable) in its own process.

    :param module: e.g. ``planner_node``
    :param params: parameter overrides, ``-p name:=value``
    :param log_level: the node's ``--log-level``
    :param output: a file for its stdout and stderr (None: discarded)
    :param namespace: the node's namespace (``-r __ns:=``; empty: none)
    """
    words = [w for name, value in params.items() for w in ('-p', f'{name}:={ros_value(value)}')]
    if namespace:
        words += ['-r', f'__ns:={namespace}']
    sink = subprocess.DEVNULL if output is None else output
    return subprocess.Popen(
        [sys.executable, '-m', f'chase_planner.ros.{module}', '--ros-args', *words,
         '--log-level', log_level], env=dict(os.environ), stdout=sink,
        stderr=subprocess.DEVNULL if output is None else subprocess.STDOUT)


def stop_node(proc: subprocess.Popen, timeout: float = 10.0) -> Optional[int]:
    """
    Stop a node started by :func:`start_node` with SIGINT (Ctrl-C); SIGKILL after ``timeout``.

    :return: its exit code, None when it had to be killed
    """
    proc.send_signal(signal.SIGINT)
    try:
        return proc.wait(timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout)
        return None


def flood_rings(points: int, seed: int = 0) -> List[Tuple[str, np.ndarray]]:
    """
    Return the obstacles of the flood: ten star-shaped rings and a circle of ``points`` points.

    And a 150-vertex random self-intersecting ring last.

    :param points: vertices of each big ring (100,000 at full size)
    """
    rng = np.random.default_rng([seed, 6])
    out = []
    ang = np.linspace(0.0, 2 * math.pi, points, endpoint=False)
    for k in range(10):
        rad = 1.5 + 0.5 * rng.random(points)
        c = (8.0 * (k % 5) - 16.0, 10.0 if k < 5 else -10.0)
        out.append((f'star{k}', np.c_[c[0] + rad * np.cos(ang), c[1] + rad * np.sin(ang)]))
    out.append(('circle', np.c_[2.0 * np.cos(ang), 25.0 + 2.0 * np.sin(ang)]))
    out.append(('crossing', rng.uniform(-3, 3, (150, 2)) + np.array([20.0, 0.0])))
    return out


def planner_flood(points: int = 100000, rate: float = 10.0, settle_s: float = 10.0,
                  seed: int = 0) -> Dict[str, Any]:
    """
    Run a planner (own process, ``rate`` Hz) while :func:`flood_rings` arrive on ``obstacles``.

    The gap between consecutive commands is read from their stamps (the planner's clock at each
    tick), so the harness's own delays do not count; RSS is the planner process's.

    :return: largest gap in periods, commands received and expected, RSS before and at peak
    """
    import time
    from chase_planner.bench.recorder import _Env
    from chase_planner.ros import qos
    rings = flood_rings(points, seed)
    with _Env():
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from geometry_msgs.msg import Point32, PolygonInstanceStamped, PoseStamped
        msgs = []
        for k, (_, xy) in enumerate(rings):
            m = PolygonInstanceStamped()
            m.header.frame_id = 'map'
            m.polygon.id = 100 + k
            m.polygon.polygon.points = [Point32(x=float(x), y=float(y)) for x, y in xy]
            msgs.append(m)
        proc = start_node('planner_node', {'tick_rate': rate, 'start_x': -30.0,
                                           'start_y': 0.0})
        ctx = Context()
        rclpy.init(context=ctx)
        node = rclpy.create_node('reliability_flood', context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        stamps: List[float] = []
        node.create_subscription(
            PoseStamped, 'chaser/cmd_pose',
            lambda m: stamps.append(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec), 100)
        diag: Dict[str, str] = {}

        def on_diag(msg: Any) -> None:
            for st in msg.status:
                diag.update({kv.key: kv.value for kv in st.values})
        from diagnostic_msgs.msg import DiagnosticArray
        node.create_subscription(DiagnosticArray, 'diagnostics', on_diag, 10)
        target_pub = node.create_publisher(PoseStamped, 'target/pose', 10)
        obst_pub = node.create_publisher(PolygonInstanceStamped, 'obstacles',
                                         qos.obstacles_qos())
        target = PoseStamped()
        target.header.frame_id = 'map'
        target.pose.position.x, target.pose.orientation.w = 30.0, 1.0
        rss: List[float] = []

        def spin(seconds: float) -> None:
            end = time.monotonic() + seconds
            next_target = 0.0
            while time.monotonic() < end:
                if time.monotonic() >= next_target:
                    target.header.stamp = node.get_clock().now().to_msg()
                    target_pub.publish(target)
                    next_target = time.monotonic() + 1.0 / rate
                    v = rss_mb(proc.pid)
                    if v is not None:
                        rss.append(v)
                ex.spin_once(timeout_sec=0.01)
        try:
            deadline = time.monotonic() + 30.0
            while not stamps and time.monotonic() < deadline:
                spin(0.2)
            if not stamps:
                raise RuntimeError('the planner published no command within 30 s')
            spin(2.0)
            base_rss = max(rss[-5:])
            first = len(stamps)
            t0 = time.monotonic()
            for m in msgs:
                obst_pub.publish(m)
                spin(0.3)
            spin(settle_s)
            seconds = time.monotonic() - t0
            during = stamps[first - 1:]
        finally:
            stop_node(proc)
            ex.shutdown()
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)
    gaps = [b - a for a, b in zip(during, during[1:])]
    return {'points': points, 'rings': [n for n, _ in rings], 'rate': rate,
            'seconds': seconds, 'commands': len(during) - 1,
            'expected': int(seconds * rate),
            'max_gap_periods': (max(gaps) * rate) if gaps else math.inf,
            'gaps_over_2_periods': sum(1 for g in gaps if g * rate > 2.0),
            'rss_before_mb': base_rss, 'rss_peak_mb': max(rss) if rss else None,
            'rss_end_mb': rss[-1] if rss else None,
            'planner_counts': {k: diag.get(k) for k in (
                'ticks', 'late_ticks', 'rejected_obstacles', 'repaired_obstacles', 'obstacles',
                'tick_time_max_ms')}}
