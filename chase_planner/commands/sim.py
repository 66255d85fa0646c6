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
from pathlib import Path
import sys
from typing import List, Optional, Tuple

from chase_planner.core import params
from chase_planner.core.fleet import run_fleet_sim, spread_starts
from chase_planner.core.geo import frame_from_values
from chase_planner.core.geometry import checked_point, Point
from chase_planner.core.motions import make_motion, MOTIONS
from chase_planner.core.params import PlannerConfig, Spare, Spec
from chase_planner.core.sim import run_sim, SimResult
from chase_planner.core.target import bounds_around, Motion
from chase_planner.core.track import fixes_inside, TrackMotion
from chase_planner.core.world import World
from chase_planner.errors import UsageError
from chase_planner.io import live
from chase_planner.io.maps import load_map, MapData
from chase_planner.io.trace import write_trace
from chase_planner.io.tracks import track_motions

HELP = 'run one chase headless; print a JSON summary line'
#: the target motions ``--target-motion`` offers (every one)
SIM_MOTIONS = MOTIONS


def point_arg(text: str) -> Tuple[float, float]:
    """Parse ``X,Y`` into a point of the working range."""
    try:
        x, y = (float(v) for v in text.split(','))
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected X,Y, got {text!r}') from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise argparse.ArgumentTypeError(f'coordinates must be finite, got {text!r}')
    try:
        return checked_point((x, y), text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _number(kind, low: float):
    def parse(text: str):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'expected a number, got {text!r}') from None
        if not math.isfinite(v) or v < low:
            raise argparse.ArgumentTypeError(f'must be finite and >= {low}, got {text}')
        return v
    return parse


def spec_type(spec: Spec):
    """Return an argparse ``type`` that parses and checks a value of ``spec``."""
    def parse(text: str):
        try:
            return spec.parse(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    return parse


def _flag(p: argparse.ArgumentParser, spec: Spec, metavar: Optional[str] = None) -> None:
    """Add the flag of one parameter: type, range, default and help come from its spec."""
    unit = f', {spec.unit}' if spec.unit else ''
    p.add_argument('--' + spec.name.replace('_', '-'), dest=spec.name, type=spec_type(spec),
                   default=spec.default, metavar=metavar, choices=spec.choices or None,
                   help=f'{spec.description}{unit} (default {spec.default})')


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the fixed flags of ``chase sim``."""
    add_world_arguments(p)
    p.add_argument('--max-ticks', type=_number(int, 1), default=2000,
                   help='the most ticks to run (default 2000)')
    p.add_argument('--trace', metavar='FILE.json', help='write the trace here')
    p.add_argument('--plot', metavar='FILE.png', help='draw the run here')
    live.add_live_arguments(p)
    add_fleet_arguments(p)
    add_lidar_arguments(p)


#: the local grid's parameters that ``chase sim --lidar`` takes from the planner's table
LIDAR_GRID_SPECS = ('scan_resolution', 'scan_window', 'scan_clear_range', 'scan_target_radius')


def add_lidar_arguments(p: argparse.ArgumentParser) -> None:
    """Add ``--lidar`` and its scanner (docs/design.md section 21)."""
    p.add_argument('--lidar', action='store_true',
                   help='the chaser knows no map: it plans only on what a simulated 2D '
                   'scanner at the chaser shows (shapely ray casting against the map)')
    p.add_argument('--lidar-beams', type=_number(int, 1), default=360, metavar='N',
                   help='--lidar: beams over a full turn (default 360)')
    p.add_argument('--lidar-range', type=_number(float, 0.01), default=10.0, metavar='M',
                   help='--lidar: the range, m; hits further are not marked (default 10)')
    p.add_argument('--lidar-noise', type=_number(float, 0.0), default=0.0, metavar='M',
                   help='--lidar: standard deviation of the range noise, m, seeded by --seed '
                   '(default 0)')
    for name in LIDAR_GRID_SPECS:
        _flag(p, params.spec_of(params.SCAN_SPECS, name))


def add_fleet_arguments(p: argparse.ArgumentParser) -> None:
    """Add the fleet's flags (docs/design.md section 14); --chasers or --targets runs a fleet."""
    for spec in params.FLEET_SIM_SPECS:
        _flag(p, spec, {'chasers': 'K', 'targets': 'M', 'assign_margin': 'F',
                        'assign_every': 'N'}.get(spec.name))
    p.set_defaults(chasers=None, targets=None)


#: the metavar of each flag that has one (the paper's letters)
METAVARS = {'chaser_step': 'H', 'target_step': 'A', 'capture_radius': 'E', 'robot_radius': 'R',
            'pendulum_threshold': 'N', 'grid_resolution': 'G', 'seed': 'S'}


def _spec_flag(p: argparse.ArgumentParser, spec: Spec) -> None:
    """Add one parameter's flag; a bool that is on by default becomes ``--no-NAME``."""
    if spec.kind is bool:
        flag = spec.name.replace('_', '-')
        if spec.default and spec.name == params.ALLOW_REVERSE.name:
            # on by default since it was added off (docs/design.md section 18.6): both forms
            p.add_argument(f'--{flag}', dest=spec.name, action=argparse.BooleanOptionalAction,
                           default=True, help=f'{spec.description} (default on)')
        elif spec.default:
            p.add_argument(f'--no-{flag}', dest=spec.name, action='store_false',
                           help=f'off: {spec.description}')
        else:
            p.add_argument(f'--{flag}', dest=spec.name, action='store_true',
                           help=spec.description)
        return
    _flag(p, spec, METAVARS.get(spec.name))


def add_world_arguments(p: argparse.ArgumentParser) -> None:
    """
    Add the flags that describe one chase (shared with other subcommands).

    Every planning parameter (``CONFIG_SPECS``) gets its flag from its spec, so a new one
    needs no edit here; then the target's step and the seed.
    """
    p.add_argument('--map', metavar='FILE', help='GeoJSON obstacle map or Nav2 map_server YAML '
                   '(default: open field)')
    p.add_argument('--chaser', type=point_arg, metavar='X,Y',
                   help="chaser start in the map's own coordinates (LON,LAT for a lon/lat map; "
                   "write --chaser=-70.9,42.3 for a negative first number; default: the map's "
                   'scenario, else 0,0)')
    p.add_argument('--target', type=point_arg, metavar='X,Y',
                   help="target start in the map's own coordinates (default: the map's "
                   'scenario, else 10,10)')
    for spec in params.CONFIG_SPECS + (params.ROBOT_RADIUS, params.TARGET_STEP, params.SEED):
        _spec_flag(p, spec)
    p.add_argument('--target-motion', choices=SIM_MOTIONS + (params.TRACK_MOTION,),
                   default=SIM_MOTIONS[0],
                   help=f'target motion (default {SIM_MOTIONS[0]})')
    for spec in params.GEO_SPECS:  # --datum-latitude, --datum-longitude, --map-crs
        _flag(p, spec)
    # the body and its controller (docs/design.md section 18): --kinematics and the limits
    for spec in params.BODY_SPECS:
        _spec_flag(p, spec)
    # a mover's speed relative to the chaser's, and the waypoints of a patrol
    _spec_flag(p, params.TARGET_SPEED_RATIO)
    p.add_argument('--waypoints', type=_waypoints, metavar='X0,Y0,X1,Y1,...',
                   help='waypoints and patrol motions: the points visited in turn (default: '
                   'a 12 m square from the target start, turned by the seed)')
    # a recorded track as the target (docs/design.md section 19)
    p.add_argument('--target-track', metavar='FILE', help='replay this recorded track as the '
                   'target (GPX, CSV, GeoJSON or a rosbag2 bag; implies --target-motion track; '
                   "a geographic track is projected about the map's datum, else --datum-*, "
                   'else its own centre)')
    for spec in params.TRACK_SPECS[1:]:
        _flag(p, spec)


def _waypoints(text: str) -> Tuple[Tuple[float, float], ...]:
    """Parse ``X0,Y0,X1,Y1,...`` into points of the working range."""
    words = text.split(',')
    if len(words) < 2 or len(words) % 2:
        raise argparse.ArgumentTypeError(f'expected X0,Y0,X1,Y1,..., got {text!r}')
    return tuple(point_arg(f'{words[i]},{words[i + 1]}') for i in range(0, len(words), 2))


def target_step_of(args: argparse.Namespace) -> float:
    """Return the target's step: ``--target-speed-ratio`` times h when given, else a."""
    ratio = getattr(args, 'target_speed_ratio', 0.0)
    return ratio * args.chaser_step if ratio > 0.0 else args.target_step


def config_of(args: argparse.Namespace) -> PlannerConfig:
    """Return the planning configuration the flags give."""
    return PlannerConfig(**{s.name: getattr(args, s.name) for s in params.CONFIG_SPECS})


def body_of(args: argparse.Namespace) -> params.BodyParams:
    """Return the body the flags give (``--kinematics`` and the limit flags)."""
    return params.BodyParams(**{s.name: getattr(args, s.name, s.default)
                                for s in params.BODY_SPECS})


def build(args: argparse.Namespace) -> Tuple[World, PlannerConfig, Tuple[float, float],
                                             object, Optional[MapData]]:
    """Turn parsed flags into a world, a config, a chaser start and a target motion."""
    try:
        frame = frame_from_values(args.datum_latitude, args.datum_longitude)
    except ValueError as exc:
        raise UsageError(f'--datum-latitude, --datum-longitude: {exc}') from None
    if frame is None and math.isnan(args.datum_latitude) != math.isnan(args.datum_longitude):
        raise UsageError('--datum-latitude and --datum-longitude go together')
    md = load_map(args.map, args.map_crs, frame) if args.map else None
    scen = md.scenario if md else None
    geo = md.geo if md else None     # positions given on the command line are in map units
    chaser = (geo.point(args.chaser) if geo and args.chaser else args.chaser) or (
        scen.chaser if scen and scen.chaser else (0.0, 0.0))
    target = (geo.point(args.target) if geo and args.target else args.target) or (
        scen.target if scen and scen.target else (10.0, 10.0))
    bounds = scen.bounds if scen else None
    polys = md.polygons() if md else []
    try:
        chaser = checked_point(chaser, 'chaser start')
        world = World(polys, robot_radius=args.robot_radius)
        raw = world if args.robot_radius == 0.0 else World(polys)
        config = config_of(args)
        waypoints = getattr(args, 'waypoints', None) or ()
        if getattr(args, 'target_track', None):
            args.target_motion = params.TRACK_MOTION
        if args.target_motion == params.TRACK_MOTION:
            motion = track_motions_of(args, md, raw)[0]
        else:
            motion = make_motion(args.target_motion, target, target_step_of(args), raw,
                                 bounds, args.seed, waypoints)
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


def track_motions_of(args: argparse.Namespace, md: Optional[MapData], world: World,
                     count: int = 1) -> List[Motion]:
    """
    Return ``count`` replays of ``--target-track`` (docs/design.md section 19).

    A geographic track goes into the map's frame, else the ``--datum-*`` one, else one about
    its own centre; ``args.track_frame`` and ``args.track_info`` record what was used.
    """
    if not getattr(args, 'target_track', None):
        raise UsageError('--target-motion track needs --target-track FILE')
    frame = (md.geo.frame if md and md.geo else
             frame_from_values(args.datum_latitude, args.datum_longitude))
    motions, used, rec = track_motions(args.target_track, frame, 1.0 / args.tick_rate,
                                       args.track_time_scale, args.track_start_offset,
                                       args.track_end, world, count)
    t = motions[0].track
    args.track_frame = used
    args.track_info = {'file': args.target_track, 'fixes': len(t), 'duration': t.duration,
                       'skipped': rec.skipped, 'fixes_inside': fixes_inside(t, world)}
    return list(motions)


def add_lonlat(trace: dict, frame) -> None:
    """
    Add ``chaser_lonlat`` and ``target_lonlat`` ([lon, lat], degrees) to every tick.

    The trace also gets ``datum`` ([latitude, longitude]), which ``chase plot`` draws by.
    """
    import numpy as np
    trace['datum'] = [frame.latitude, frame.longitude]
    ticks = trace['ticks']
    for key in ('chaser', 'target'):
        xy = np.array([t[key] for t in ticks], dtype=float).reshape(-1, 2)
        lon, lat = frame.to_lonlat(xy[:, 0], xy[:, 1])
        for t, a, b in zip(ticks, np.atleast_1d(lon), np.atleast_1d(lat)):
            t[f'{key}_lonlat'] = [float(a), float(b)]


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse a ``--plot`` or ``--trace`` file that cannot be written, before the run."""
    for flag, name in (('--plot', args.plot), ('--trace', args.trace)):
        if not name:
            continue
        path = Path(name)
        if flag == '--plot' and path.suffix.lower() != '.png':
            raise UsageError(f'{flag} {name}: must end in .png')
        if not path.parent.is_dir():
            raise UsageError(f'{flag} {name}: directory {path.parent} does not exist')


def write_plot(trace: dict, obstacles: List, path: str) -> None:
    """Draw the run into ``path``; an unwritable file is one error line."""
    from chase_planner.plotting import plot_trace
    try:
        plot_trace(trace, obstacles, path)
    except OSError as exc:
        raise UsageError(f'cannot write plot {path!r}: {exc.strerror or exc}') from None


def datum_of_run(args: argparse.Namespace, md: Optional[MapData]) -> Optional[List[float]]:
    """Return the summary's ``datum``: [latitude, longitude] of the map frame, or None."""
    frame = md.geo.frame if md and md.geo else (
        getattr(args, 'track_frame', None)
        or frame_from_values(args.datum_latitude, args.datum_longitude))
    return [frame.latitude, frame.longitude] if frame else None


def finish(args: argparse.Namespace, md: Optional[MapData], trace: dict, obstacles: List,
           summary: dict) -> dict:
    """Write ``--trace`` and ``--plot`` of a finished run; return its summary with seed, datum."""
    if args.trace:
        try:
            write_trace(trace, args.trace)
        except OSError as exc:
            raise UsageError(f'cannot write trace {args.trace!r}: {exc.strerror}') from None
    if args.plot:
        write_plot(trace, obstacles, args.plot)
    summary['seed'] = args.seed
    summary['datum'] = datum_of_run(args, md)
    info = getattr(args, 'track_info', None)
    if info is not None:
        summary['track'] = dict(info)
    return summary


def run(args: argparse.Namespace) -> int:
    """Run the chase and print its summary."""
    check_outputs(args)
    world, config, chaser, motion, md = build(args)
    if args.chasers is not None or args.targets is not None:
        if args.kinematics != params.Kinematics.HOLONOMIC.value:
            raise UsageError(f'--kinematics {args.kinematics}: a fleet (--chasers, --targets) '
                             'has holonomic chasers only, so far')
        return run_fleet(args, world, config, chaser, motion, md)
    if getattr(args, 'lidar', False):
        return run_lidar(args, config, chaser, motion, md)
    result: SimResult = run_sim(world, config, chaser, motion, args.max_ticks,
                                robot_radius=args.robot_radius, body=body_of(args))
    if md is not None and md.geo is not None:
        add_lonlat(result.trace, md.geo.frame)
    elif getattr(args, 'track_frame', None) is not None:
        add_lonlat(result.trace, args.track_frame)
    if isinstance(motion, TrackMotion):
        args.track_info['inside_ticks'] = motion.inside_ticks
    view = live.open_live(args, config.capture_radius)   # None without --live
    if view is not None:
        live.serve_trace(view, result.trace, world.obstacles, args)   # paced, then closed
    summary = finish(args, md, result.trace, md.polygons() if md else [], result.summary())
    summary['captured'] = int(result.outcome == 'captured')
    summary['targets'] = 1
    print(json.dumps(summary))
    return 0


# --- fleets (docs/design.md section 14) --------------------------------------------------------
#
# Chaser 0 and target 0 start where a single run would put them (--chaser, --target, else the
# map's scenario); the others at seeded random free points (seed --seed): chasers within the box
# around the map and those two starts (grown by a fifth), the targets within the scenario's
# bounds, else that box. Target j walks with seed --seed + j.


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
        if isinstance(motion0, TrackMotion):
            motions = track_motions_of(args, md, raw, m)
        else:
            motions = [motion0] + [make_motion(args.target_motion, p, target_step_of(args),
                                               raw, scen.bounds if scen else None,
                                               args.seed + j,
                                               getattr(args, 'waypoints', None) or ())
                                   for j, p in enumerate(where[1:], 1)]
        result = run_fleet_sim(world, config, starts, motions, args.max_ticks,
                               robot_radius=args.robot_radius, margin=args.assign_margin,
                               spare=Spare(args.spare), assign_every=args.assign_every)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if md is not None and md.geo is not None:
        add_lonlat(result.trace, md.geo.frame)      # chaser 0 and the target it chased
    print(json.dumps(finish(args, md, result.trace, polys, result.summary())))
    return 0


def run_lidar(args: argparse.Namespace, config, chaser, motion, md) -> int:
    """Run ``chase sim --lidar``: plan only on what the simulated scanner has seen."""
    from chase_planner.core.scan_sim import Lidar, run_scan_sim
    if args.scan_window < args.scan_resolution:
        raise UsageError(f'--scan-window {args.scan_window:g} must be at least '
                         f'--scan-resolution {args.scan_resolution:g}')
    lidar = Lidar(beams=args.lidar_beams, range_max=args.lidar_range, noise=args.lidar_noise,
                  window=args.scan_window, resolution=args.scan_resolution,
                  clear_range=args.scan_clear_range, target_radius=args.scan_target_radius)
    polys = md.polygons() if md else []
    target = motion.position            # a body starts facing the target, as without --lidar
    yaw = math.atan2(target[1] - chaser[1], target[0] - chaser[0]) if target != chaser else 0.0
    result, stats = run_scan_sim(polys, [], config, chaser, motion, args.max_ticks, lidar,
                                 robot_radius=args.robot_radius, seed=args.seed,
                                 body=body_of(args), yaw=yaw)
    summary = finish(args, md, result.trace, polys, result.summary())
    summary['captured'] = int(result.outcome == 'captured')
    summary['targets'] = 1
    summary['world'] = 'scanned'
    summary['scan'] = stats.as_dict()
    print(json.dumps(summary))
    return 0
