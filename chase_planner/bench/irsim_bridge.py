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
An outside plant: the chaser's body in an IR-SIM world (docs/design.md section 23).

IR-SIM (the ``ir-sim`` package, a test dependency pinned in requirements.in; never a runtime
dependency of the nodes) is imported lazily and quietly by :func:`import_irsim`. A
:class:`IrsimPlant` writes a world YAML for a map's obstacles and one robot (``diff`` for
diff_drive, ``acker`` for ackermann, ``omni`` for holonomic; a disc of the body's radius),
loads it headless with ``irsim.make(path, headless=True)`` and checks that what IR-SIM built is
what was asked for (:func:`check_world`): IR-SIM replaces an invalid polygon by its bounding
box and gives an empty default world for a YAML it cannot find, both silently. Each
:meth:`IrsimPlant.step` holds one velocity command for IR-SIM's step time (the planner's
period), IR-SIM's own kinematics move the robot and IR-SIM's own per-step check sets
``robot.collision``; the plant latches it (:attr:`IrsimPlant.collisions`).

With a :class:`IrsimLidar` the robot carries IR-SIM's own 2D lidar (a ``sensors: - type:
lidar2d`` entry), which IR-SIM casts against its obstacles after every step;
:meth:`IrsimPlant.scan` returns it as REP-117 ranges (docs/design.md section 27).
"""

import contextlib
from dataclasses import dataclass
import io
import json
import math
import os
from pathlib import Path
import tempfile
from typing import Any, Dict, List, Optional, Sequence, Tuple

from chase_planner.core.kinematics import Command, Limits, steering_angle
from chase_planner.core.obstacles import polygons_of, split_holes
from chase_planner.errors import ChaseError
import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.ops import unary_union

__all__ = ['IrsimError', 'IrsimLidar', 'IrsimPlant', 'IRSIM_KINEMATICS', 'IrsimScan', 'PINNED',
           'check_world', 'hidden_depth', 'import_irsim', 'obstacle_pieces', 'world_config']

#: the IR-SIM version requirements.in pins (its API moves fast)
PINNED = '2.12.0'
#: the IR-SIM kinematics of each body
IRSIM_KINEMATICS = {'holonomic': 'omni', 'diff_drive': 'diff', 'ackermann': 'acker'}
#: a step travels at most this fraction of the body's diameter. IR-SIM tests collision per step
#: (two discs a step d apart), with no swept volume: for d < 2 r every obstacle that crosses the
#: segment between the two centres meets one of the discs, so a step can hide only a contact of
#: the swept disc no deeper than r - sqrt(r^2 - d^2 / 4) (about d^2 / (8 r)), never a wall
STEP_FRACTION = 0.5
#: relative area by which IR-SIM's obstacles may differ from the map's
AREA_TOL = 1e-9


class IrsimError(ChaseError):
    """IR-SIM is missing, or built another world than the one asked for (one line)."""


@dataclass(frozen=True)
class IrsimLidar:
    """
    IR-SIM's 2D lidar on the robot (IR-SIM 2.12's ``lidar2d`` sensor).

    The beams are ``beams`` evenly spaced over a full turn, symmetric about the robot's
    heading (IR-SIM spreads ``number`` beams over ``angle_range`` centred on the heading, both
    ends included, so the range asked of it is 2 pi (beams - 1) / beams: no beam twice).
    IR-SIM's noise is Gaussian on the range of each hit (``std``), with no angle noise.

    :param beams: beams over the turn.
    :param range_min: IR-SIM's blind zone, m (a return closer reads range_min, flagged invalid).
    :param range_max: the range, m (a miss reads range_max, flagged invalid).
    :param noise: standard deviation of the range noise, m (0: none).
    """

    beams: int = 360
    range_min: float = 0.05
    range_max: float = 10.0
    noise: float = 0.0

    def sensor(self) -> Dict[str, Any]:
        """Return the robot's ``sensors`` entry of the world YAML."""
        entry: Dict[str, Any] = {
            'type': 'lidar2d', 'range_min': float(self.range_min),
            'range_max': float(self.range_max),
            'angle_range': 2.0 * math.pi * (self.beams - 1) / self.beams,
            'number': int(self.beams), 'noise': self.noise > 0.0,
            'std': float(self.noise), 'angle_std': 0.0, 'offset': [0.0, 0.0, 0.0]}
        return entry


@dataclass(frozen=True)
class IrsimScan:
    """
    One IR-SIM lidar scan in REP-117 terms, angles in the robot's frame.

    :param ranges: a return's range; +inf where IR-SIM reports a miss (range_max, invalid);
        -inf where it reports a return inside the blind zone (range_min, invalid).
    """

    ranges: np.ndarray
    angle_min: float
    angle_increment: float
    range_min: float
    range_max: float

    @property
    def angle_max(self) -> float:
        """Return the last beam's angle."""
        return self.angle_min + self.angle_increment * (self.ranges.size - 1)


def import_irsim() -> Any:
    """
    Return the ``irsim`` module, imported quietly, leaving matplotlib's backend as it was.

    Importing IR-SIM 2.12 tries the TkAgg and Qt5Agg backends (printing each failure on
    stdout) and switches matplotlib's backend; the prints go nowhere and the backend is put
    back (Agg when none was chosen, as ``MPLBACKEND=Agg``).

    :raises IrsimError: IR-SIM is not installed.
    """
    import sys
    if 'irsim' in sys.modules:
        return sys.modules['irsim']
    os.environ.setdefault('MPLBACKEND', 'Agg')
    import matplotlib
    before = matplotlib.get_backend()
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            import irsim
    except ImportError as exc:
        raise IrsimError(f'IR-SIM is not installed ({exc}); `make setup` installs ir-sim=='
                         f'{PINNED} (a test dependency)') from None
    if matplotlib.get_backend() != before:
        matplotlib.use(before)
    return irsim


def obstacle_pieces(polygons: Sequence[Polygon]) -> List[Polygon]:
    """Return the map's obstacles as hole-free polygons (IR-SIM takes outlines only)."""
    out: List[Polygon] = []
    for p in polygons:
        for q in polygons_of(shapely.make_valid(p) if not p.is_valid else p):
            out.extend(split_holes(q))
    return out


def _thinnest(pieces: Sequence[Polygon]) -> float:
    """Return the smallest width among the obstacles: twice the largest inscribed circle's r."""
    if not pieces:
        return math.inf
    merged = polygons_of(unary_union(list(pieces)))
    return min(2.0 * shapely.maximum_inscribed_circle(p, tolerance=1e-3).length
               for p in merged)


def hidden_depth(step: float, radius: float) -> float:
    """Return the deepest contact of a disc swept ``step`` that IR-SIM's two discs can miss."""
    half = min(0.5 * step, radius)
    return radius - math.sqrt(radius * radius - half * half)


def world_config(pieces: Sequence[Polygon], limits: Limits, radius: float,
                 start: Tuple[float, float, float], dt: float,
                 bounds: Optional[Tuple[float, float, float, float]] = None,
                 lidar: Optional[IrsimLidar] = None) -> Dict[str, Any]:
    """
    Return the IR-SIM world (the YAML's content) for the obstacles and one robot.

    The world's step time is ``dt``; collision mode ``stop`` (IR-SIM's default: a robot that
    collides stays where it collided). The robot is a disc of ``radius`` about its reference
    point (the rear axle's centre for ackermann) with IR-SIM's velocity limits set to the
    body's, so a command within the limits is applied as it is.

    :param pieces: hole-free obstacle polygons.
    :param limits: the body.
    :param radius: the body's radius, m.
    :param start: the robot's start (x, y, yaw).
    :param dt: IR-SIM's step time, s (the planner's period).
    :param bounds: the area shown (IR-SIM's world size; it does not bound the motion).
    :param lidar: IR-SIM's 2D lidar on the robot (None: none).
    """
    x, y, yaw = (float(v) for v in start)
    if bounds is None:
        xs = [x] + [c for p in pieces for c in (p.bounds[0], p.bounds[2])]
        ys = [y] + [c for p in pieces for c in (p.bounds[1], p.bounds[3])]
        bounds = (min(xs) - 1.0, min(ys) - 1.0, max(xs) + 1.0, max(ys) + 1.0)
    x0, y0, x1, y1 = (float(v) for v in bounds)
    kinematics = IRSIM_KINEMATICS[limits.kinematics]
    vmax = limits.max_speed
    robot: Dict[str, Any] = {'kinematics': {'name': kinematics},
                             'shape': {'name': 'circle', 'radius': float(radius)}}
    if kinematics == 'omni':
        robot.update(state=[x, y, 0.0], vel_min=[-vmax, -vmax], vel_max=[vmax, vmax])
    elif kinematics == 'diff':
        w = limits.max_angular_speed
        robot.update(state=[x, y, yaw], vel_min=[limits.min_speed, -w], vel_max=[vmax, w])
    else:
        robot['kinematics'].update(wheelbase=float(limits.wheelbase), mode='steer')
        s = limits.max_steering_angle
        robot.update(state=[x, y, yaw, 0.0], vel_min=[limits.min_speed, -s], vel_max=[vmax, s])
    if lidar is not None:
        robot['sensors'] = [lidar.sensor()]
    obstacles = [{'shape': {'name': 'polygon',
                            'vertices': [[float(a), float(b)] for a, b in p.exterior.coords[:-1]]},
                  'kinematics': {'name': 'static'}, 'state': [0.0, 0.0, 0.0]} for p in pieces]
    world = {'height': y1 - y0, 'width': x1 - x0, 'offset': [x0, y0], 'step_time': float(dt),
             'collision_mode': 'stop'}
    out: Dict[str, Any] = {'world': world, 'robot': [robot]}
    if obstacles:
        out['obstacle'] = obstacles
    return out


def check_world(env: Any, pieces: Sequence[Polygon], limits: Limits, radius: float,
                dt: float, lidar: Optional[IrsimLidar] = None) -> None:
    """
    Check that IR-SIM built the world asked for; raise :class:`IrsimError` when not.

    One robot of the body's kinematics and radius, the step time ``dt``, and obstacles whose
    union equals the map's (relative area :data:`AREA_TOL`): a polygon IR-SIM replaced by its
    bounding box, an obstacle lost or moved, or a default world from a YAML not found fails.
    """
    if env.robot_number != 1:
        raise IrsimError(f'IR-SIM built {env.robot_number} robots, not 1 (YAML not read?)')
    robot = env.robot
    want = IRSIM_KINEMATICS[limits.kinematics]
    if robot.kinematics != want or robot.shape != 'circle':
        raise IrsimError(f'IR-SIM built a {robot.kinematics} {robot.shape} robot, not a '
                         f'{want} circle')
    if abs(robot.geometry.area - math.pi * radius ** 2) > 0.01 * math.pi * radius ** 2:
        raise IrsimError(f'IR-SIM built a robot of area {robot.geometry.area:.6g} m^2, not a '
                         f'disc of radius {radius:g} m')
    if abs(env.step_time - dt) > 1e-12:
        raise IrsimError(f'IR-SIM steps {env.step_time:g} s, not {dt:g} s')
    if lidar is not None:
        got = getattr(robot, 'lidar', None)
        if got is None or got.number != lidar.beams or abs(
                got.angle_inc - 2.0 * math.pi / lidar.beams) > 1e-12 or (
                got.range_max != lidar.range_max):
            raise IrsimError(f'IR-SIM built no lidar of {lidar.beams} beams over a turn to '
                             f'{lidar.range_max:g} m on the robot')
    built = [o.geometry for o in env.obstacle_list]
    if len(built) != len(pieces):
        raise IrsimError(f'IR-SIM built {len(built)} obstacles, the map has {len(pieces)}')
    asked = unary_union(list(pieces)) if pieces else Polygon()
    got = unary_union(built) if built else Polygon()
    diff = asked.symmetric_difference(got).area
    if diff > AREA_TOL * max(asked.area, 1.0):
        raise IrsimError(f"IR-SIM's obstacles differ from the map's by {diff:.6g} m^2 (an "
                         'invalid polygon replaced by its bounding box, or an obstacle moved)')


class IrsimPlant:
    """
    One body in an IR-SIM world: a command in, IR-SIM's step, the pose and collision flag out.

    :param polygons: the map's obstacles (raw, not inflated).
    :param limits: the body (its kinematics picks IR-SIM's robot).
    :param radius: the body's radius, m (IR-SIM's robot is a disc of it).
    :param start: (x, y, yaw) of the robot (a holonomic body keeps yaw 0: its command is in the
        map's axes).
    :param dt: IR-SIM's step time, s: the planner's period.
    :param bounds: the world's extent as IR-SIM shows it.
    :param directory: where the YAML is written (default: a temporary directory, removed on
        :meth:`close`).
    :param lidar: IR-SIM's 2D lidar on the robot (None: none); :meth:`scan` reads it.
    :raises IrsimError: IR-SIM is missing, built another world, or a step is too long for
        the obstacles (see :data:`STEP_FRACTION`).
    """

    def __init__(self, polygons: Sequence[Polygon], limits: Limits, radius: float,
                 start: Tuple[float, float, float], dt: float,
                 bounds: Optional[Tuple[float, float, float, float]] = None,
                 directory: Optional[str] = None, lidar: Optional[IrsimLidar] = None) -> None:
        irsim = import_irsim()
        self.lidar = lidar
        if radius <= 0.0:
            raise IrsimError(f'the body radius must be positive for IR-SIM, got {radius:g}')
        self.limits, self.radius, self.dt = limits, float(radius), float(dt)
        self.pieces = obstacle_pieces(polygons)
        #: the thinnest obstacle (twice its largest inscribed circle's radius), m
        self.thinnest = _thinnest(self.pieces)
        #: the farthest one step travels, m, and the deepest contact it could hide
        self.step_length = limits.max_speed * dt
        self.hidden = hidden_depth(self.step_length, radius)
        if self.step_length > STEP_FRACTION * 2.0 * radius:
            raise IrsimError(f'an IR-SIM step of {dt:g} s at {limits.max_speed:g} m/s travels '
                             f'{self.step_length:.4g} m, more than {STEP_FRACTION:g} of the body '
                             f'({2 * radius:g} m across): a collision could pass between two '
                             'steps')
        self._tmp = None if directory is not None else tempfile.TemporaryDirectory(
            prefix='chase-irsim-')
        folder = Path(directory if directory is not None else self._tmp.name)
        self.yaml_path = folder / 'world.yaml'
        start = (start[0], start[1], 0.0 if limits.holonomic else start[2])
        config = world_config(self.pieces, limits, radius, start, dt, bounds, lidar)
        # JSON is YAML: IR-SIM reads it with yaml.safe_load
        self.yaml_path.write_text(json.dumps(config, indent=1), encoding='utf-8')
        with contextlib.redirect_stdout(io.StringIO()):
            self.env = irsim.make(str(self.yaml_path), headless=True, log_level='ERROR')
        try:
            check_world(self.env, self.pieces, limits, radius, dt, lidar)
        except IrsimError:
            self.close()
            raise
        if lidar is not None:
            self.robot.sensor_step()        # IR-SIM scans after each step: the start's scan
        self.steps = 0
        #: the steps after which IR-SIM's ``robot.collision`` was set
        self.collisions = 0
        self.first_collision: Optional[Tuple[int, Tuple[float, float, float]]] = None

    @property
    def robot(self) -> Any:
        """Return IR-SIM's robot."""
        return self.env.robot

    @property
    def pose(self) -> Tuple[float, float, float]:
        """Return the robot's (x, y, yaw) as IR-SIM has it."""
        s = self.robot.state
        return (float(s[0, 0]), float(s[1, 0]), float(s[2, 0]))

    @property
    def velocity(self) -> Tuple[float, float]:
        """Return the robot's forward speed and turn rate of the last step (odometry twist)."""
        v = self.robot.velocity
        if self.limits.holonomic:
            return (float(math.hypot(v[0, 0], v[1, 0])), 0.0)
        if self.limits.ackermann:
            s = self.robot.state
            return (float(v[0, 0]), float(v[0, 0] * math.tan(s[3, 0]) / self.limits.wheelbase))
        return (float(v[0, 0]), float(v[1, 0]))

    @property
    def collision(self) -> bool:
        """Return IR-SIM's own collision flag after the last step."""
        return bool(self.robot.collision)

    def scan(self) -> IrsimScan:
        """
        Return IR-SIM's lidar scan after the last step, as REP-117 ranges.

        IR-SIM clips every range to [range_min, range_max] and flags as invalid a miss (read
        range_max) and a return inside the blind zone (read range_min); REP-117 says +inf for
        the first and -inf for the second. A valid return keeps its range.

        :raises IrsimError: the plant has no lidar.
        """
        if self.lidar is None:
            raise IrsimError('this IR-SIM plant has no lidar')
        sensor = self.robot.lidar
        ranges = np.asarray(sensor.range_data, dtype=float).copy()
        valid = np.asarray(sensor.valid, dtype=bool)
        blind = ~valid & (ranges <= sensor.range_min)
        ranges[~valid] = math.inf
        ranges[blind] = -math.inf
        return IrsimScan(ranges, float(sensor.angle_min), float(sensor.angle_inc),
                         float(sensor.range_min), float(sensor.range_max))

    def action(self, cmd: Command) -> np.ndarray:
        """
        Return IR-SIM's action for a ``cmd_vel`` command.

        diff: [[v], [w]]; acker: [[v], [steer]] with steer = atan(w L / v) (how a Twist drives
        an Ackermann base, docs/design.md section 18.5); omni: [[vx], [vy]] in the body frame.
        """
        if self.limits.holonomic:
            return np.array([[cmd.v], [cmd.vy]], dtype=float)
        if self.limits.ackermann:
            return np.array([[cmd.v], [steering_angle(cmd, self.limits.wheelbase)]], dtype=float)
        return np.array([[cmd.v], [cmd.w]], dtype=float)

    def step(self, cmd: Command) -> bool:
        """Hold ``cmd`` for one IR-SIM step; return IR-SIM's collision flag after it."""
        self.env.step(self.action(cmd))
        self.steps += 1
        hit = self.collision
        if hit:
            self.collisions += 1
            if self.first_collision is None:
                self.first_collision = (self.steps, self.pose)
        return hit

    def close(self) -> None:
        """Drop the IR-SIM world and its YAML."""
        env, self.env = getattr(self, 'env', None), None
        if env is not None:
            with contextlib.suppress(Exception):
                env.end(0)
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def __enter__(self) -> 'IrsimPlant':
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
