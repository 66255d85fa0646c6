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
A chase that sees its obstacles with a simulated laser scanner (docs/design.md section 21).

Each tick the scanner at the chaser takes a scan of the raw polygons (exact shapely ray
casting, :func:`~chase_planner.core.scan.ray_cast`, seeded Gaussian range noise), the
:class:`~chase_planner.core.scan.LocalGrid` takes it, and when its occupied cells changed the
World is rebuilt from the known map's polygons and the grid's exact polygons; then the method
plans one tick in that World, as :func:`chase_planner.core.sim.run_sim` does. The chaser is
holonomic (a point that moves as planned), or a diff_drive or ackermann body that follows the
planned chaser's trail as :func:`chase_planner.core.sim.run_body_sim` does (the scanner on
the body, turned with it; the same :class:`~chase_planner.core.drive.Drive` as the planner
node's). An UNREACHABLE on a partial world is not final
(section 21.3): the run goes on, and only capture or ``max_ticks`` ends it.
"""

from dataclasses import dataclass, field
import math
import time
from typing import Any, Callable, Dict, List, Optional, Sequence

from chase_planner.core.geometry import Point
from chase_planner.core.params import BodyParams, SCAN_SPECS, spec_of
from chase_planner.core.pursuit import PlannerConfig, Pursuer
from chase_planner.core.scan import LocalGrid, Pose, ray_cast, Scan
from chase_planner.core.sim import SimResult
from chase_planner.core.status import Outcome, Status
from chase_planner.core.target import Motion
from chase_planner.core.trace import make_trace, trace_tick
from chase_planner.core.world import World
import numpy as np
from shapely.geometry import Polygon

__all__ = ['Lidar', 'run_scan_sim', 'ScanStats']


@dataclass(frozen=True)
class Lidar:
    """
    The simulated scanner and the local grid it fills.

    :param beams: beams over a full turn
    :param range_max: its range, m (no return beyond: +inf)
    :param noise: standard deviation of the range noise, m
    :param window: local grid side, m
    :param resolution: cell side, m
    :param clear_range: a beam clears at most this far, m
    :param target_radius: hits this close to the target are not marked, m
    """

    beams: int = 360
    range_max: float = 10.0
    noise: float = 0.0
    # the local grid's defaults are the planner's parameters (core/params.py), their one home
    window: float = spec_of(SCAN_SPECS, 'scan_window').default
    resolution: float = spec_of(SCAN_SPECS, 'scan_resolution').default
    clear_range: float = spec_of(SCAN_SPECS, 'scan_clear_range').default
    target_radius: float = spec_of(SCAN_SPECS, 'scan_target_radius').default

    def grid(self) -> LocalGrid:
        """Return an empty local grid for this scanner."""
        return LocalGrid(self.window, self.resolution, self.range_max, self.clear_range,
                         self.target_radius)

    def scan(self, polygons: Sequence[Polygon], pose: Sequence[float],
             rng: Any) -> Scan:
        """Return a scan of ``polygons`` from the sensor pose, with the range noise."""
        inc = 2.0 * math.pi / self.beams
        angles = -math.pi + inc * np.arange(self.beams)
        r = ray_cast(polygons, (pose[0], pose[1], pose[2]), angles, self.range_max)
        if self.noise > 0.0:
            hit = np.isfinite(r)
            r = np.where(hit, np.clip(r + rng.normal(0.0, self.noise, r.shape), 0.0,
                                      self.range_max * (1.0 - 1e-12)), r)
        return Scan(r, -math.pi, inc, 0.0, self.range_max)


@dataclass
class ScanStats:
    """
    What the scans cost and did over a run (seconds per call).

    :param integrate: scan into the grid
    :param convert: grid to polygons
    :param build: World builds
    :param scans: scans taken
    :param changed: scans that changed the occupied cells (a World was built)
    """

    integrate: List[float] = field(default_factory=list)
    convert: List[float] = field(default_factory=list)
    build: List[float] = field(default_factory=list)
    scans: int = 0
    changed: int = 0
    cells: int = 0
    polygons: int = 0

    def as_dict(self) -> Dict[str, Any]:
        """Return the counts and the mean times, ms."""
        def mean(v: List[float]) -> float:
            return 1e3 * sum(v) / len(v) if v else 0.0
        return {'scans': self.scans, 'changed': self.changed, 'cells': self.cells,
                'polygons': self.polygons, 'integrate_ms': mean(self.integrate),
                'convert_ms': mean(self.convert), 'build_ms': mean(self.build)}


def _scanned(grid: LocalGrid, scan: Scan, sensor: Pose, centre: Point,
             sensed: Optional[Point], known: Sequence[Polygon], robot_radius: float,
             stats: ScanStats, clock: Callable[[], float], t0: float,
             every_scan: bool = False) -> Optional[World]:
    """
    Integrate one scan into ``grid`` and return the World it makes, or None if no cell changed.

    :param t0: the clock when the scan began (its cost counts from there)
    :param every_scan: a World after every scan, changed or not
    """
    result = grid.integrate(scan, sensor, centre, target=sensed)
    t1 = clock()
    stats.integrate.append(t1 - t0)
    stats.scans += 1
    if not (result.changed or every_scan):
        return None
    stats.changed += int(result.changed)
    polys = grid.polygons()
    t2 = clock()
    world = World(list(known) + list(polys.polygons), robot_radius)
    t3 = clock()
    stats.convert.append(t2 - t1)
    stats.build.append(t3 - t2)
    stats.cells, stats.polygons = polys.occupied, len(polys.polygons)
    return world


def run_scan_sim(raw: Sequence[Polygon], known: Sequence[Polygon], config: PlannerConfig,
                 chaser: Point, motion: Motion, max_ticks: int, lidar: Lidar,
                 robot_radius: float = 0.0, seed: int = 0, every_scan: bool = False,
                 clock: Optional[Callable[[], float]] = None,
                 body: Optional[BodyParams] = None, yaw: float = 0.0):
    """
    Run a chase that plans on the known map plus what its scanner has seen.

    :param raw: the obstacles as they are (the scanner sees them, the planner does not)
    :param known: the map the planner is given (empty: none)
    :param config: planning parameters
    :param chaser: the chaser's start
    :param motion: the target's motion (it may avoid the raw obstacles)
    :param max_ticks: the most ticks
    :param lidar: the scanner
    :param robot_radius: the obstacles are inflated by it
    :param seed: seed of the range noise
    :param every_scan: rebuild the World after every scan (the measurement's other arm),
        not only when the occupied cells changed
    :param clock: timer for the statistics (``time.perf_counter``); the trace does not
        depend on it
    :param body: the chaser's body (docs/design.md section 18); None or holonomic: a point
        that moves as planned; diff_drive or ackermann: :func:`_run_scan_body_sim`
    :param yaw: a body's start heading, rad
    :return: ``(SimResult, ScanStats)``; the trace's ``world`` is ``scanned``
    """
    if body is not None and body.kinematics != 'holonomic':
        return _run_scan_body_sim(raw, known, config, chaser, motion, max_ticks, lidar, body,
                                  yaw, robot_radius, seed, clock)
    clock = clock or time.perf_counter
    rng = np.random.default_rng(seed)
    known = list(known)
    grid = lidar.grid()
    stats = ScanStats()
    world = World(known, robot_radius)
    pursuer = Pursuer(world, config, chaser)
    ticks = [trace_tick(0, motion.position, pursuer.position, Status.IDLE,
                        [pursuer.position], motion.position, 'target', heading=0.0,
                        cmd=[0.0, 0.0, 0.0])]
    seconds: List[float] = []
    outcome = Outcome.TIMEOUT
    last = Status.IDLE
    for k in range(1, max_ticks + 1):
        sensed = motion.position
        c = pursuer.position
        t0 = clock()
        scan = lidar.scan(raw, (c[0], c[1], 0.0), rng)
        world = _scanned(grid, scan, (c[0], c[1], 0.0), c, sensed, known, robot_radius, stats,
                         clock, t0, every_scan)
        if world is not None:
            pursuer.set_world(world)
        t4 = clock()
        r = pursuer.tick(sensed)
        seconds.append(clock() - t4)
        last = r.status
        ticks.append(trace_tick(k, sensed, r.position, r.status, r.moved,
                                r.aim if r.aim is not None else sensed, r.aim_kind,
                                heading=0.0, cmd=[0.0, 0.0, 0.0]))
        if r.status is Status.CAPTURED:
            outcome = Outcome.CAPTURED
            break
        motion.set_chaser(r.position)
        motion.step()
    if outcome is not Outcome.CAPTURED and last is Status.UNREACHABLE:
        outcome = Outcome.UNREACHABLE        # as seen: the trace's world says so
    trace = make_trace(config.method, config.chaser_step, getattr(motion, 'max_step', 0.0),
                       config.capture_radius, robot_radius, outcome.value, ticks)
    trace.update(kinematics='holonomic', stops=0, world='scanned')
    return SimResult(trace, seconds), stats


#: points per tick of the arc a body's trace records as ``moved`` (as core/sim.py)
_ARC_POINTS = 8


def _run_scan_body_sim(raw: Sequence[Polygon], known: Sequence[Polygon], config: PlannerConfig,
                       chaser: Point, motion: Motion, max_ticks: int, lidar: Lidar,
                       body: BodyParams, yaw: float, robot_radius: float, seed: int,
                       clock: Optional[Callable[[], float]]):
    """
    Run :func:`run_scan_sim` with a diff_drive or ackermann body.

    Each tick the scanner on the body (its pose and heading at the tick) takes a scan; a
    changed grid rebuilds the World, which the method plans in grown by the body's
    :func:`~chase_planner.core.kinematics.plan_margin` and the controller checks its
    commands against (:meth:`~chase_planner.core.drive.Drive.plan_world`, as the planner node
    swaps a World in). The method plans while the body is within the lookahead of its trail;
    the controller drives the body (:class:`~chase_planner.core.drive.Drive`, exact
    integration). The body, not the plan, is captured. The trace is a body trace
    (``heading``, ``cmd``, ``mode``, ``stops``) with ``world`` ``scanned``.
    """
    from chase_planner.core.drive import Drive
    from chase_planner.core.kinematics import integrate
    clock = clock or time.perf_counter
    rng = np.random.default_rng(seed)
    known = list(known)
    grid = lidar.grid()
    stats = ScanStats()
    world = World(known, robot_radius)
    drive = Drive(world, body, config.chaser_speed, config.tick_rate, chaser, yaw)
    pursuer = Pursuer(drive.plan_world(world), config, chaser)
    ticks = [trace_tick(0, motion.position, drive.state.position, Status.IDLE,
                        [drive.state.position], motion.position, 'target', heading=yaw,
                        cmd=[0.0, 0.0, 0.0], mode='hold')]
    seconds: List[float] = []
    outcome = Outcome.TIMEOUT
    last = Status.IDLE
    r = None
    for k in range(1, max_ticks + 1):
        sensed = motion.position
        s = drive.state
        sensor = (s.x, s.y, s.yaw)
        t0 = clock()
        world = _scanned(grid, lidar.scan(raw, sensor, rng), sensor, (s.x, s.y), sensed, known,
                         robot_radius, stats, clock, t0)
        if world is not None:
            pursuer.set_world(drive.plan_world(world))
            drive.set_world(world)
        t4 = clock()
        if drive.wants_plan(r):
            r = pursuer.tick(sensed)
            drive.planned(r)
        before = drive.state
        out = drive.tick(r, sensed, config.capture_radius)
        seconds.append(clock() - t4)
        dt = drive.dt
        arc = [integrate(before, out.command, dt * i / _ARC_POINTS).position
               for i in range(_ARC_POINTS + 1)]
        status = out.status
        if status is not Status.UNREACHABLE:
            body_in = math.dist(drive.state.position, sensed) <= config.capture_radius
            status = Status.CAPTURED if body_in else (
                Status.CHASING if status is Status.CAPTURED else status)
        last = status
        ticks.append(trace_tick(k, sensed, drive.state.position, status, arc,
                                r.aim if r.aim is not None else sensed, r.aim_kind,
                                heading=drive.state.yaw, cmd=out.command.as_list(),
                                mode=out.mode))
        if status is Status.CAPTURED:
            outcome = Outcome.CAPTURED
            break
        motion.set_chaser(drive.state.position)
        motion.step()
    if outcome is not Outcome.CAPTURED and last is Status.UNREACHABLE:
        outcome = Outcome.UNREACHABLE        # as seen: the trace's world says so
    trace = make_trace(config.method, config.chaser_step, getattr(motion, 'max_step', 0.0),
                       config.capture_radius, robot_radius, outcome.value, ticks)
    trace.update(kinematics=str(body.kinematics), stops=drive.stops, world='scanned')
    return SimResult(trace, seconds), stats
