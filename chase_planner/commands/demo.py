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
import contextlib
import datetime
import math
import os
from pathlib import Path
import time
from typing import Any, Callable, Dict, Iterator, List, Optional, Tuple

from chase_planner.commands.sim import spec_type
from chase_planner.core import params
from chase_planner.core.status import Outcome, VERDICTS
from chase_planner.errors import MapError, UsageError
from chase_planner.io import live
from chase_planner.io.maps import Scenario

HELP = 'run obstacle_map, target_emulator, planner and recorder on a scenario; bag + PNG'
DEFAULT_MAP = 'pendulum.geojson'
#: steps per tick at the default rate (the paper's h and a)
CHASER_STEP = 0.5
TARGET_STEP = 0.25
BASE_RATE = 10.0
#: a diff_drive or ackermann chaser's step per tick at the default rate (1 m/s)
BODY_STEP = 0.1
#: where the target starts on a map whose scenario names no target
DEFAULT_TARGET = (10.0, 10.0)
#: a geographic map's steps per tick are this many times larger (a boat in a harbour: h = 10 m)
GEO_SCALE = 20.0
#: the default time limit, wall-clock seconds, and that of a geographic map
TIME_LIMIT = 60.0
GEO_TIME_LIMIT = 120.0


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
                        help=f'scenario: a GeoJSON file, a Nav2 map_server YAML or a name in '
                        'config/maps '
                        f'(default {Path(DEFAULT_MAP).stem})')
    parser.add_argument('--method', default=params.METHOD.default, choices=params.METHOD.choices,
                        metavar='METHOD', help=f'{params.METHOD.description}: '
                        f'{", ".join(params.METHOD.choices)} (default {params.METHOD.default})')
    parser.add_argument('--seed', type=spec_type(params.SEED), default=params.SEED.default,
                        help='random walk seed (default 0)')
    parser.add_argument('--speed-up', type=float, default=1.0,
                        help='multiply every rate by this (default 1: 10 ticks/s)')
    parser.add_argument('--time-limit', type=float, default=None,
                        help='stop after this many wall-clock seconds (default 60, 120 on a '
                        'geographic map)')
    parser.add_argument('--output', default=None,
                        help='bag directory to create (default bags/demo-<map>-<method>-<UTC>)')
    parser.add_argument('--no-reachability-guard', action='store_true',
                        help="the paper's behaviour: no free-space reachability check")
    k = params.KINEMATICS
    parser.add_argument('--kinematics', default=k.default, choices=k.choices, metavar='BODY',
                        help=f'{k.description}: {", ".join(k.choices)} (default {k.default}); '
                        'a diff_drive or ackermann chaser drives a plant of its own through '
                        'cmd_vel and odom, at 1 m/s')
    parser.add_argument('--quiet', action='store_true', help='no progress lines')
    live.add_live_arguments(parser, paced=False)


def _check(args: argparse.Namespace) -> None:
    if not (math.isfinite(args.speed_up) and 0.1 <= args.speed_up <= 100):
        raise UsageError(f'--speed-up {args.speed_up}: must be in [0.1, 100]')
    if args.time_limit is not None and not (math.isfinite(args.time_limit)
                                            and 0 < args.time_limit <= 3600):
        raise UsageError(f'--time-limit {args.time_limit}: must be in (0, 3600] seconds')


def default_output(map_file: Path, method: str) -> str:
    """Return the default bag directory of a demo: ``bags/demo-<map>-<method>-<UTC>``."""
    now = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%dT%H%M%SZ')
    return os.path.join('bags', f'demo-{map_file.stem}-{method}-{now}')


@contextlib.contextmanager
def _node_logs_at_warn(on: bool) -> Iterator[None]:
    """Keep the nodes' INFO lines out of the progress lines (warnings still show)."""
    import rclpy
    from rclpy.logging import LoggingSeverity
    names = ('recorder', 'planner', 'obstacle_map', 'target_emulator', 'body_plant')
    if on:
        for name in names:
            rclpy.logging.set_logger_level(name, LoggingSeverity.WARN)
    try:
        yield
    finally:
        if on:
            for name in names:
                rclpy.logging.set_logger_level(name, LoggingSeverity.INFO)


class _Graph:
    """The demo's nodes on one executor, destroyed (and the bag closed) on exit."""

    def __init__(self, context: Any) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        self._own = context is None
        if self._own:
            context = Context()
            rclpy.init(context=context)
        self.context = context
        self.executor = SingleThreadedExecutor(context=context)
        self.nodes: List[Any] = []
        self.recorder: Any = None

    def add(self, cls: Any, **values: Any) -> Any:
        """Create a node of ``cls`` with these parameters and spin it."""
        from rclpy.parameter import Parameter
        node = cls(context=self.context, parameter_overrides=[
            Parameter(k, value=v) for k, v in values.items()])
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin_until(self, pred: Callable[[], bool], timeout: float) -> bool:
        """Spin until ``pred()`` holds or ``timeout`` seconds pass; return ``pred()``."""
        deadline = time.monotonic() + timeout
        while not pred():
            if time.monotonic() > deadline:
                return False
            self.executor.spin_once(timeout_sec=0.01)
        return True

    def __enter__(self) -> '_Graph':
        return self

    def __exit__(self, *exc: object) -> None:
        import rclpy
        if self.recorder is not None:
            self.recorder.close()
        for node in reversed(self.nodes):
            node.destroy_node()
        if self._own:
            rclpy.try_shutdown(context=self.context)


def _start(g: _Graph, map_file: Path, method: str, seed: int, rate: float, output: str,
           reachability_guard: bool, kinematics: str = 'holonomic') -> Tuple[Any, Any]:
    """
    Start recorder, planner and map; once both hold the obstacles, the target. Return them.

    A diff_drive or ackermann chaser (``kinematics``) gets the body plant too, and the planner
    its ``odom`` (docs/design.md section 18.7).
    """
    from chase_planner.io.maps import load_map
    from chase_planner.ros.obstacle_map_node import ObstacleMapNode
    from chase_planner.ros.planner_node import PlannerNode
    from chase_planner.ros.recorder_node import RecorderNode
    from chase_planner.ros.target_emulator_node import TargetEmulatorNode

    md = load_map(map_file)
    scenario = md.scenario or Scenario()
    # a geographic map: every node on the map's datum, the target as GPS fixes, boat steps
    geo: Dict[str, Any] = {} if md.geo is None else {
        'datum_latitude': md.geo.frame.latitude, 'datum_longitude': md.geo.frame.longitude}
    scale = 1.0 if md.geo is None else GEO_SCALE
    body: Dict[str, Any] = {}
    if kinematics != params.Kinematics.HOLONOMIC.value:
        # a robot base's speed, not the paper's h per tick: 1 m/s, the target half as fast
        scale *= BODY_STEP / CHASER_STEP
        body = {'kinematics': kinematics, 'odom_feedback': True}
    g.recorder = g.add(RecorderNode, output=str(output))
    planner = g.add(PlannerNode, method=method, reachability_guard=bool(reachability_guard),
                    tick_rate=rate, chaser_speed=CHASER_STEP * scale * rate,
                    target_timeout=max(0.05, 10.0 / rate),
                    **params.chaser_defaults(scenario.chaser), **geo, **body,
                    **({'target_source': 'fix'} if geo else {}))
    if body:
        from chase_planner.ros.body_plant import BodyPlantNode
        start = planner.pursuer.position
        plant = BodyPlantNode((start[0], start[1], 0.0), 1.0 / rate, context=g.context)
        g.nodes.append(plant)
        g.executor.add_node(plant)
    published = set(g.add(ObstacleMapNode, map_file=str(map_file), **geo).published)
    pieces = len(published)
    if not g.spin_until(lambda: g.recorder.counts['/obstacles'] >= pieces
                        and g.recorder.counts['/chase/params'] >= 1, 10.0):
        raise RuntimeError('the recorder did not receive the obstacles within 10 s')
    # a big map (an occupancy grid's hundreds of pieces) takes the planner a while: a chase
    # begun before its World holds every piece would plan through walls not built yet
    if not g.spin_until(lambda: published <= set(planner.obstacle_ids)
                        and planner.obstacles_settled, 30.0):
        raise RuntimeError('the planner did not build its World of the map within 30 s')
    g.spin_until(lambda: False, 0.2)
    # the emulator takes start and bounds from the map's scenario; a map without a target
    # there starts it at DEFAULT_TARGET
    start = {} if scenario.target else {'start_x': DEFAULT_TARGET[0],
                                        'start_y': DEFAULT_TARGET[1]}
    # the fixes are exact (gps_noise 0): the picture's target trail and target/pose agree
    emulator = g.add(TargetEmulatorNode, seed=int(seed), rate=rate,
                     max_speed=TARGET_STEP * scale * rate, map_file=str(map_file), **start,
                     **geo, **({'output': 'both'} if geo else {}))
    return planner, emulator


def _chaser(planner: Any) -> Tuple[float, float]:
    """Return where the chaser is: the body's position, or the holonomic point's."""
    drive = planner.drive
    return drive.state.position if not drive.holonomic else planner.pursuer.position


def _chase(g: _Graph, planner: Any, emulator: Any, time_limit: float,
           say: Callable[[str], None], view: Optional[Any] = None) -> Outcome:
    """Spin until a verdict or the time limit, with a progress line every 0.5 s."""
    deadline = time.monotonic() + time_limit
    last_line = 0.0
    shown = -1
    while time.monotonic() < deadline:
        g.executor.spin_once(timeout_sec=0.01)
        status = planner.status
        r = planner.last_result
        if view is not None and r is not None and planner.counts['ticks'] != shown:
            shown = planner.counts['ticks']
            view.show(live.LiveFrame(shown, r.position, r.target, str(r.status), r.moved))
        now = time.monotonic()
        if now - last_line >= 0.5 or status in VERDICTS:
            last_line = now
            d = math.dist(_chaser(planner), emulator.position)
            say(f'tick {planner.counts["ticks"]:5d}  distance {d:7.2f} m  {status}')
        if status in VERDICTS:
            return Outcome.of(status)
    return Outcome.TIMEOUT


def run_demo(map_file: Path, method: str = 'shortest_leap', seed: int = 0,
             speed_up: float = 1.0, time_limit: float = 60.0, output: Optional[str] = None,
             progress: Any = print, context: Any = None,
             reachability_guard: bool = True, view: Optional[Any] = None,
             kinematics: str = 'holonomic') -> Dict[str, Any]:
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
    :param view: a :class:`chase_planner.io.live.LiveView` that is shown every tick (None: no
        live view)
    :param kinematics: the chaser's body (``holonomic``, ``diff_drive``, ``ackermann``)
    :return: outcome, ticks, bag, png, final distance, wall time
    """
    from chase_planner.plotting import plot_bag

    rate = BASE_RATE * speed_up
    output = output or default_output(map_file, method)
    Path(output).parent.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda line: None)
    t_start = time.monotonic()
    with _node_logs_at_warn(progress is not None), _Graph(context) as g:
        planner, emulator = _start(g, map_file, method, seed, rate, output, reachability_guard,
                                   kinematics)
        body = '' if kinematics == params.Kinematics.HOLONOMIC.value else f', {kinematics}'
        say(f'demo: {map_file.stem}, {method}{body}, seed {seed}, {rate:g} ticks/s, '
            f'recording to {output}')
        if view is not None:
            view.show_obstacles(planner.world.obstacles)
        outcome = _chase(g, planner, emulator, time_limit, say, view)
        g.spin_until(lambda: False, 0.3)  # the last messages reach the recorder
        ticks = g.recorder.counts.get('/chaser/cmd_pose', 0)
        distance = math.dist(_chaser(planner), emulator.position)
        datum = planner.datum
    png = str(Path(output)) + '.png'
    title = f'{map_file.stem}: {method}{body}, seed {seed}'
    if datum is not None:
        title += f', datum {datum.latitude:.5f}, {datum.longitude:.5f}'
    trace = plot_bag(str(output), png, title=title)
    return {'outcome': outcome.value, 'ticks': len(trace['ticks']) - 1,
            'recorded_ticks': ticks, 'bag': str(output), 'png': png, 'distance': distance,
            'seconds': time.monotonic() - t_start, 'method': method, 'map': str(map_file)}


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
    limit = args.time_limit
    if limit is None:       # a boat crossing a harbour takes longer than the sandbox maps
        from chase_planner.io.maps import load_map
        try:
            geographic = load_map(map_file).geo is not None
        except MapError as exc:
            raise UsageError(f'--map {exc}') from None
        limit = GEO_TIME_LIMIT if geographic else TIME_LIMIT
    view = live.open_live(args, params.CAPTURE_RADIUS.default)   # None without --live
    try:
        s = run_demo(map_file, args.method, args.seed, args.speed_up, limit,
                     args.output, None if args.quiet else print,
                     reachability_guard=not args.no_reachability_guard, view=view,
                     kinematics=args.kinematics)
        if view is not None:
            time.sleep(args.live_hold)   # the clients' queues drain before the server stops
    finally:
        if view is not None:
            view.close()
    print(f'{s["outcome"].upper()} after {s["ticks"]} ticks ({s["seconds"]:.1f} s), final '
          f'distance {s["distance"]:.2f} m')
    print(f'bag:    {s["bag"]}')
    print(f'figure: {s["png"]}')
    return 0
