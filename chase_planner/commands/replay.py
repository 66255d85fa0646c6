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
``chase replay BAG``: re-run the planning core on a recorded chase and compare.

Offline and deterministic, no ROS graph: the core is driven tick by tick with the recorded
parameters (``chase/params``), the recorded obstacles and the recorded target poses, and each
tick's position is compared with the recorded ``chaser/cmd_pose`` (tick ``k`` is the ``k``-th
``cmd_pose`` of the bag). A planner on ``target_source: fix`` is fed the recorded
``target/fix`` messages instead, checked and converted into the map frame as the planner does
(``core.geo.fix_position``) about the run's datum (docs/design.md section 11).

A diff_drive or ackermann body (``kinematics``, docs/design.md section 18) is replayed as its
planner's method: it plans around the obstacles grown by the body's ``plan_margin``, and on a
tick where the body lags its trail the method does not plan and ``cmd_pose`` repeats; when no
target reproduces such a tick, the method is taken to have waited (docs/design.md section 24).

What the planner had at a tick is not in the bag, only what the recorder received and when.
So each tick tries the inputs the planner can have had, and the first that reproduces the
recorded command within the tolerance is taken:

- the target: the pose it had the tick before and the next ones (a pose published just before
  a tick may reach the planner after it), the newest poses stamped at or before the tick, and
  no target (none received yet, or older than ``target_timeout``; the planner measures the age
  from the pose's arrival, so a pose that looks too old by its stamp may still have been
  fresh);
- the obstacles: those the recorder logged before the command, and if that does not reproduce
  it, also those stamped before the tick but logged later (a subscription that matched late
  receives the transient-local history late).

A scan-driven run (``scan_obstacles``, docs/design.md section 21): the recorded ``scan``
messages go through the planner's own path again (``ScanInput``: the checks, the pose nearest
the stamp, the local grid), each placed with the poses the planner had when it took the scan
(those of the ticks recorded before it: where the chaser was at a tick and where its command
put it by the next); a grid whose occupied cells changed gives the scanned obstacles a new
version. The planner built its World off the tick, so a tick may have planned with any version
between the one of the tick before and the newest logged before its command: they are tried
newest first; when none reproduces the tick, older ones too (the tick before may have been
reproduced by a newer version than the planner had, docs/design.md section 28). The replayed
grid after each scan is compared with the recorded ``chase/local_grid`` stamped with that
scan's stamp (the planner stamps its grid so): cell by cell, and a grid that differs makes the
run not reproduced.

The pose the planner has only ever moves forward, mostly one at a time, so those candidates come
first: in a tick that several of them reproduce (boundary following hardly depends on the
target) the nearest guess keeps the method's state right. A changed planner reproduces none of
them, and the largest deviation shows it. The summary counts the ticks that needed an older
pose than the newest.

A recorder started on its own can begin without inputs the planner had: started after the
planner, its first command is far from the start pose and the method's state then is not in the
bag; and since each subscription matches its publisher separately, ``target/pose`` can start
being recorded after ``chaser/cmd_pose`` while the planner already chases. A tick that moves
the chaser with no recorded target before it shows this. From then on, until a move is
reproduced with a recorded target, a tick that nothing reproduces is re-synchronised: replay
takes its recorded position with the method's state afresh, leaves it out of the comparison and
lists it (``resynced``); the notes say why. The ticks after are compared as usual. When no move
is reproduced at all, nothing shows the inputs complete again, and the deviations of the
re-synchronised ticks count (a changed planner is not hidden by a late recorder).
"""

import argparse
import bisect
import copy
import dataclasses
import json
import logging
import math
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from chase_planner.core.geometry import MAX_COORDINATE
from chase_planner.errors import UsageError

__all__ = ['CANDIDATES', 'FOLLOWERS', 'HELP', 'ReplayResult', 'TOLERANCE', 'add_arguments',
           'replay_bag', 'run']

logger = logging.getLogger(__name__)

HELP = 're-run the planner core on a recorded bag and compare with its cmd_pose'
#: default tolerance on the position per tick, metres
TOLERANCE = 1e-6
#: newest target poses tried per tick
CANDIDATES = 3
#: poses tried after the one the planner had the tick before
FOLLOWERS = 2
#: a scan-driven run: scanned versions tried older than the one the tick before was
#: reproduced with, when none from it on reproduces a tick
OLDER_VERSIONS = 8

#: a target candidate: (index of the recorded pose or None, the point or None for no target)
Candidate = Tuple[Optional[int], Optional[Tuple[float, float]]]


def _usable(point: Tuple[float, float]) -> bool:
    """
    Return True if a recorded command can be taken as the chaser's position.

    The planner never commands a position outside the core's working range (or not finite):
    such a command is damage, or a planner fault, and only ever deviates.
    """
    return all(math.isfinite(v) and abs(v) <= MAX_COORDINATE for v in point)


@dataclasses.dataclass(frozen=True)
class ReplayResult:
    """
    The outcome of a replay.

    :param ticks: ticks compared (recorded cmd_pose messages, less the re-synchronised ones
        and the first command of a bag that starts mid-run)
    :param max_deviation: largest distance between replayed and recorded position, m
    :param at_tick: the tick (1-based, the bag's cmd_pose count) of the largest deviation (0
        when none)
    :param older_target: ticks reproduced with an older target pose than the newest one
        stamped before the tick
    :param method: the planning method
    :param notes: warnings (map file missing, parameter changes ignored, inputs not in the
        bag, ...)
    :param resynced: ticks whose inputs are not in the bag: replay took their recorded position
    :param scans: a scan-driven run: the recorded scans integrated (0 otherwise)
    :param grids_compared: recorded ``chase/local_grid`` messages compared with the replayed
        grid after the scan of their stamp
    :param grids_differ: of them, those that differ in a cell, the origin or the size
    """

    ticks: int
    max_deviation: float
    at_tick: int
    older_target: int
    method: str
    notes: List[str]
    resynced: Tuple[int, ...] = ()
    scans: int = 0
    grids_compared: int = 0
    grids_differ: int = 0


def _recorded_params(run: Any, path: str) -> Tuple[Any, List[str]]:
    """
    Return the first recorded planner parameters (a PlannerParams) and the notes about them.

    The bag's ``chase/params`` is read with the planner's own parameter table, so replay plans
    with exactly what the node did (h = chaser_speed / tick_rate included).
    """
    from chase_planner.core.params import PLANNER_SPECS, PlannerParams

    if run.params is None:
        why = next((n for n in run.notes if 'chase/params' in n), None)
        if why is not None:     # a damaged bag
            raise UsageError(f'{path}: no usable chase/params in the bag ({why}); replay needs '
                             'the planner parameters')
        raise UsageError(f'{path}: no chase/params in the bag; replay needs the planner '
                         'parameters (record the chase/params topic)')
    try:
        params = PlannerParams.from_mapping(run.params)
    except ValueError as exc:
        raise UsageError(f'{path}: chase/params: {exc}') from None
    if params.pose_feedback:
        raise UsageError(f'{path}: recorded with pose_feedback; replay supports integrated '
                         'commands only')
    if params.scan_obstacles:
        # the scans are placed with the poses of the planner's ticks (docs/design.md 21.2)
        if params.odom_feedback or str(params.kinematics) != 'holonomic':
            raise UsageError(f'{path}: a scan-driven run with odom_feedback or a '
                             f'{params.kinematics} body; replay of a scan-driven run '
                             'supports a holonomic chaser on its own commands only')
        if not run.scans:
            raise UsageError(f'{path}: recorded with scan_obstacles but the bag has no scan '
                             'messages; record the scan topic to replay it')
    if params.odom_feedback and params.kinematics == 'holonomic':
        # odometry moves a holonomic body's method (docs/design.md section 18.5)
        raise UsageError(f'{path}: recorded with odom_feedback for a holonomic body; replay '
                         'supports integrated commands only (a diff_drive or ackermann body '
                         'with odometry replays)')
    if params.intercept != 'none':
        # the aim depends on the target filter fed at the arrival times of target/pose, which
        # the bag does not hold exactly (docs/design.md section 13)
        raise UsageError(f'{path}: recorded with intercept {params.intercept}; replay supports '
                         'intercept none only')
    notes: List[str] = []
    missing = [s.name for s in PLANNER_SPECS if s.name not in run.params]
    if missing:
        notes.append(f'chase/params lacks {", ".join(missing)}: the defaults are used')
    if len(run.param_changes) > 1:
        notes.append(f'{len(run.param_changes) - 1} parameter change(s) ignored; '
                     'the first parameters are used')
    return params, notes


class _Obstacles:
    """
    The obstacle set the planner had, tick by tick: the map file, then the recorded messages.

    :param run: the decoded bag
    :param params: the recorded planner parameters
    :param notes: where to say that the map file is missing
    """

    def __init__(self, run: Any, params: Any, notes: List[str]) -> None:
        from chase_planner.core.obstacles import ObstacleStore
        from chase_planner.ros import conversions as conv

        from chase_planner.core.kinematics import plan_margin

        self._conv = conv
        self._frame = params.frame_id
        self._radius = params.robot_radius
        #: a body's method plans around the obstacles grown by this much more (section 18.6)
        self._margin = plan_margin(params.body)
        self._store = ObstacleStore()
        #: a geographic map_file's own datum (the centre of its box), else None
        self.map_frame: Any = None
        map_file = params.map_file
        if map_file:
            from chase_planner.core.geo import frame_from_values
            from chase_planner.io.maps import load_map
            if Path(map_file).is_file():
                # projected as the planner did: its map_crs, its datum (else the map's centre)
                md = load_map(map_file, params.map_crs,
                              frame_from_values(params.datum_latitude, params.datum_longitude))
                self.map_frame = md.geo.frame if md.geo is not None else None
                self._store.set_map(md.polygons())
            else:
                notes.append(f'map_file {map_file!r} not found; only the obstacles topic is '
                             'used')
        self._msgs = list(run.obstacles)   # in log-time order
        self._applied = [False] * len(self._msgs)
        self._next = 0                     # every message before this one is applied
        self._world: Any = None
        self._version = -1
        #: a scan-driven run: the scanned obstacles' versions (:class:`_Scans`), and the one
        #: of the newest scan logged so far
        self.scans: Optional['_Scans'] = None
        self.scan_v = 0
        self._scan_worlds: Dict[Tuple[int, int], Any] = {}
        #: id(World) -> the scanned version it holds (the Worlds of :meth:`world_at`)
        self.world_versions: Dict[int, int] = {}

    def _apply(self, store: Any, i: int) -> None:
        try:
            self._conv.apply_obstacle(store, self._msgs[i].value, self._frame)
        except self._conv.BadInput as exc:
            logger.info('obstacle rejected as by the planner: %s', exc)

    def advance(self, until_log_ns: int) -> None:
        """Apply the messages the recorder logged before ``until_log_ns``."""
        if self.scans is not None:
            self.scans.advance(until_log_ns)
            self.scan_v = self.scans.version_before(until_log_ns)
        while self._next < len(self._msgs) and self._msgs[self._next].log_ns < until_log_ns:
            if not self._applied[self._next]:
                self._apply(self._store, self._next)
                self._applied[self._next] = True
            self._next += 1

    def world(self) -> Any:
        """Return the World of the obstacles applied so far (rebuilt only when they changed)."""
        from chase_planner.core.world import World

        if self.scans is not None:
            return self.world_at(self.scan_v)
        if self._store.version != self._version:
            self._version = self._store.version
            self._world = self._planned(World(self._store.polygons(), self._radius))
        return self._world

    def _planned(self, world: Any) -> Any:
        """Return the World the method plans in (as ``core.drive.Drive.plan_world``)."""
        from chase_planner.core.world import World

        if self._margin <= 0.0 or world.empty:
            return world
        return World(world.obstacles, robot_radius=self._margin)

    def world_at(self, v: int) -> Any:
        """Return the World of the obstacles applied so far and scanned version ``v``."""
        from chase_planner.core.world import World

        key = (self._store.version, v)
        world = self._scan_worlds.get(key)
        if world is None:
            if len(self._scan_worlds) > 16:       # the replay only moves forward
                self._scan_worlds.pop(next(iter(self._scan_worlds)))
            world = self._scan_worlds[key] = World(
                self._store.polygons() + list(self.scans.polygons[v]), self._radius)
            self.world_versions[id(world)] = v
        return world

    def pending(self, stamp_ns: int) -> List[int]:
        """Return the messages not applied yet that are stamped at or before ``stamp_ns``."""
        return [i for i in range(self._next, len(self._msgs))
                if not self._applied[i] and 0 < self._msgs[i].stamp_ns <= stamp_ns]

    def with_pending(self, pending: Sequence[int]) -> Tuple[Any, Any]:
        """Return (store, World) with the ``pending`` messages applied too (a trial)."""
        from chase_planner.core.world import World

        store = copy.deepcopy(self._store)
        for i in pending:
            self._apply(store, i)
        scanned = list(self.scans.polygons[self.scan_v]) if self.scans is not None else []
        return store, self._planned(World(store.polygons() + scanned, self._radius))

    def adopt(self, pending: Sequence[int], store: Any, world: Any) -> None:
        """Keep a trial of :meth:`with_pending`: its messages count as applied."""
        self._store = store
        for i in pending:
            self._applied[i] = True
        self._world, self._version = world, store.version


class _Targets:
    """
    The recorded targets the planner accepts, and the candidates for one tick.

    The recorded target poses, or with ``target_source: fix`` the recorded target fixes, each
    converted into the map frame of the run and checked as the planner does.

    :param run: the decoded bag
    :param params: the recorded planner parameters
    :param geo_frame: the map frame of a GPS run (None: no datum is known)
    """

    def __init__(self, run: Any, params: Any, geo_frame: Any = None) -> None:
        from chase_planner.core.params import TargetSource
        from chase_planner.io.run import fix_targets
        from chase_planner.ros import conversions as conv

        frame = params.frame_id
        self.stamps: List[int] = []
        self.points: List[Tuple[float, float]] = []
        self.logs: List[int] = []          # when the recorder logged each one
        self.first_log_ns: Optional[int] = None
        self.topic = 'target/pose'
        if params.target_source == TargetSource.FIX:
            self.topic = 'target/fix'
            accepted = fix_targets(run, geo_frame) if geo_frame is not None else []
        else:
            accepted = []
            for t in run.targets:
                try:
                    accepted.append(dataclasses.replace(t, value=conv.point_from_pose(t.msg,
                                                                                      frame)))
                except conv.BadInput:
                    continue  # the planner drops it too
        for t in accepted:
            self.stamps.append(t.stamp_ns)
            self.points.append(t.value)
            self.logs.append(t.log_ns)
            if self.first_log_ns is None:
                self.first_log_ns = t.log_ns
        self.timeout_ns = int(params.target_timeout * 1e9)

    def recorded_before(self, stamp_ns: int) -> int:
        """Return how many poses are stamped at or before ``stamp_ns``."""
        return bisect.bisect_right(self.stamps, stamp_ns)

    def candidates(self, stamp_ns: int, prev: Optional[int]) -> List[Candidate]:
        """
        Return the targets the planner may have had at the tick stamped ``stamp_ns``.

        :param stamp_ns: the tick's stamp (that of its cmd_pose)
        :param prev: the last pose the planner was found to have (None: none yet)
        :return: the likeliest first, each point once
        """
        newest = self.recorded_before(stamp_ns)
        last = -1 if prev is None else prev
        # the planner's pose only moves forward, mostly by one: the one after its last, that
        # one, the next ones, then the newest
        indices = [j for j in [last + 1, last] + list(range(last + 2, last + 1 + FOLLOWERS))
                   if 0 <= j < newest]
        for j in range(newest - 1, max(-1, newest - 1 - CANDIDATES), -1):
            if j not in indices:
                indices.append(j)
        out: List[Candidate] = []
        for j in indices:
            out.append((j, self.points[j]))
            if stamp_ns - self.stamps[j] > self.timeout_ns:
                out.append((j, None))    # too old by its stamp: maybe lost, maybe late
        if prev is None or not indices:
            out.append((None, None))
        seen: set = set()
        unique: List[Candidate] = []
        for cand in out:
            if cand[1] not in seen:
                seen.add(cand[1])
                unique.append(cand)
        return unique


class _Scans:
    """
    The recorded scans integrated again as the planner did, and the grids they left.

    The scans are taken in log order as the replay reaches them (:meth:`advance`), each placed
    with the poses the planner had then: those of the replayed ticks before it
    (:meth:`ticked`: the body state before the tick and after its command, integrated by the
    planner's own :class:`~chase_planner.core.drive.Drive`; the recorded commands differ from
    it by rounding, and a body holds on CAPTURED).

    :param run: the decoded bag
    :param params: the recorded planner parameters
    :param targets: the recorded targets (a scan's hits near the last one are not marked)
    :param notes: where to say which scans the planner's checks drop
    """

    def __init__(self, run: Any, params: Any, targets: '_Targets', notes: List[str]) -> None:
        from chase_planner.core.drive import Drive
        from chase_planner.core.world import World
        from chase_planner.ros.scan_input import ScanInput

        self._run, self._params, self._targets, self._notes = run, params, targets, notes
        self._feed = ScanInput(params)
        self._dt = 1.0 / params.tick_rate
        self._drive = Drive(World([]), params.body, params.chaser_speed, params.tick_rate,
                            params.start)
        #: per version: the log time of the scan that made it, and the scanned polygons
        self.logs: List[int] = [-1]
        self.polygons: List[Tuple[Any, ...]] = [()]
        #: scan stamp (ns) -> the replayed grids after a scan of that stamp
        self.grids: Dict[int, List[Any]] = {}
        self._dropped: Dict[str, int] = {}
        self._next = 0                     # the next recorded scan to take
        self._target = 0                   # targets logged so far
        self._held: Any = None             # the recorded scan the feed holds for its pose
        self.compared = self.differ = 0
        if run.param_changes:    # the start pose, from when the planner came up
            self._feed.add_pose(run.param_changes[0].log_ns * 1e-9, *params.start, 0.0)

    @property
    def count(self) -> int:
        """Return the scans integrated so far."""
        return self._feed.scans

    def ticked(self, stamp_ns: int, result: Any) -> None:
        """Record a replayed tick's poses, as the planner does (docs/design.md section 21.2)."""
        at = stamp_ns * 1e-9
        s = self._drive.state
        self._feed.add_pose(at, s.x, s.y, s.yaw)
        self._drive.tick(result, None, self._params.capture_radius)
        s = self._drive.state
        self._feed.add_pose(at + self._dt, s.x, s.y, s.yaw)
        if self._held is not None:        # a scan held for its pose, as the planner holds it
            held, self._held = self._held, None
            self._took(held, self._feed.take_held)

    def advance(self, until_log_ns: int) -> None:
        """Take the recorded scans logged before ``until_log_ns``."""
        scans, targets = self._run.scans, self._targets
        while self._next < len(scans) and scans[self._next].log_ns < until_log_ns:
            s = scans[self._next]
            self._next += 1
            while self._target < len(targets.logs) and targets.logs[self._target] <= s.log_ns:
                self._target += 1
            target = targets.points[self._target - 1] if self._target else None
            self._took(s, lambda: self._feed.take(s.value, s.log_ns * 1e-9, target))

    def _took(self, s: Any, take: Callable[[], Any]) -> None:
        """Take the recorded scan ``s`` by ``take`` as the planner does; keep its grid."""
        from chase_planner.core.grid import grid_polygons
        from chase_planner.ros.scan_input import BadScan

        result = None
        try:
            result = take()
        except BadScan as exc:
            self._dropped[exc.kind] = self._dropped.get(exc.kind, 0) + 1
        except (ValueError, TypeError, OverflowError):
            self._dropped['error'] = self._dropped.get('error', 0) + 1
        held = self._feed.held_stamp      # a scan held for its pose (ScanInput.take)
        if held is None:
            self._held = None
        elif held == s.stamp_ns * 1e-9:
            self._held = s
        if result is None:
            return
        grid = self._feed.snapshot.grid
        self.grids.setdefault(s.stamp_ns, []).append(grid)
        if result.changed:
            self.logs.append(s.log_ns)
            self.polygons.append(tuple(grid_polygons(
                grid, threshold=100, unknown_is_obstacle=False, name='local grid').polygons))

    def finish(self) -> None:
        """Take the scans after the last command, compare the grids, note what was dropped."""
        self.advance(math.inf)
        if self._dropped:
            self._notes.append(
                f'{sum(self._dropped.values())} recorded scan(s) dropped as the planner drops '
                'them (' + ', '.join(f'{k}: {n}' for k, n in sorted(self._dropped.items()))
                + ')')
        self.compared, self.differ = self._compare(self._run.grids)

    def version_before(self, log_ns: int) -> int:
        """Return the version of the newest scan logged before ``log_ns``."""
        return bisect.bisect_left(self.logs, log_ns) - 1

    def _compare(self, recorded: Sequence[Any]) -> Tuple[int, int]:
        """Return (compared, differ) of the recorded grids against the replayed ones."""
        import numpy as np

        compared = differ = 0
        for g in recorded:
            mine = self.grids.get(g.stamp_ns)
            if not mine:
                continue         # the grid of a scan the bag does not hold
            msg = g.value
            data = np.asarray(msg.data, dtype=np.int8)
            origin = (float(msg.info.origin.position.x), float(msg.info.origin.position.y))
            compared += 1
            if not any(m.data.shape == (msg.info.height, msg.info.width)
                       and m.origin[:2] == origin and np.array_equal(m.data.ravel(), data)
                       for m in mine):
                differ += 1
        return compared, differ


def _starting_pose(cmds: List[Any], params: Any, step: float,
                   notes: List[str]) -> Tuple[Tuple[float, float], int, bool]:
    """
    Return (start, index of the first tick to replay, starts mid-run).

    A first command further than one step from ``start_x``/``start_y`` means the recorder
    began after the planner: replay starts at that command.
    """
    start = params.start
    if cmds and _usable(cmds[0].value) and math.dist(cmds[0].value, start) > step + 1e-6:
        gap = math.dist(cmds[0].value, start)
        notes.append(f'the bag starts mid-run (first cmd_pose {gap:.2f} m from start_x/start_y):'
                     " replay starts there; the chaser's earlier path and the state the method "
                     'had then are not in the bag')
        return (float(cmds[0].value[0]), float(cmds[0].value[1])), 1, True
    return start, 0, False


def _ranges(ticks: Sequence[int]) -> str:
    """Return e.g. ``2-13, 20`` for ticks 2, 3, ..., 13, 20."""
    parts: List[Tuple[int, int]] = []
    for k in ticks:
        if parts and parts[-1][1] == k - 1:
            parts[-1] = (parts[-1][0], k)
        else:
            parts.append((k, k))
    return ', '.join(f'{a}' if a == b else f'{a}-{b}' for a, b in parts)


class _Replay:
    """
    The tick-by-tick replay: the pursuer, the inputs it is fed and the comparison so far.

    :param pursuer: the core, at the starting pose
    :param obstacles: the obstacle feed
    :param targets: the recorded targets
    :param tolerance: a tick within this distance (m) of the recording counts as reproduced
    :param warm_up: the bag lacks the planner's state at its start (mid-run)
    """

    def __init__(self, pursuer: Any, obstacles: _Obstacles, targets: _Targets,
                 tolerance: float, warm_up: bool, body: bool = False) -> None:
        self.pursuer = pursuer
        self.body = body
        self.waited = 0
        self.obstacles = obstacles
        self.targets = targets
        self.tolerance = tolerance
        self.warm_up = warm_up
        self.unrecorded_target: List[int] = []
        self.resynced: List[int] = []
        self.unusable: List[int] = []
        self.compared_ticks: List[int] = []
        self.worst, self.worst_tick, self.older = 0.0, 0, 0
        self._resynced_deviation: Dict[int, float] = {}
        self._prev: Optional[int] = None
        self._results: Dict[int, Any] = {}   # id(trial pursuer) -> its tick's result
        self._world = obstacles.world()    # the World the replayed planner plans with
        self._latest = self._world         # the World of every obstacle logged so far

    def _trials(self, cmd: Any, world: Any, candidates: List[Candidate]
                ) -> Tuple[float, Any, Candidate]:
        """Tick a copy of the pursuer on each candidate; return the first reproducing one."""
        best: Optional[Tuple[float, Any, Candidate]] = None
        for cand in candidates:
            trial = copy.deepcopy(self.pursuer, {id(self._world): self._world, id(world): world})
            if world is not self._world:
                trial.set_world(world)
            result = trial.tick(cand[1])
            self._results[id(trial)] = result
            d = math.dist(result.position, cmd.value)
            if not math.isfinite(d):
                d = math.inf    # a recorded command that is not finite reproduces nothing
            if best is None or d < best[0]:
                best = (d, trial, cand)
            if d <= self.tolerance:
                break
        if self.body and best[0] > self.tolerance and world is self._world and math.dist(
                self.pursuer.position, cmd.value) <= self.tolerance:
            # a body's method waits while the body lags its trail: no tick, cmd_pose repeats
            best = (math.dist(self.pursuer.position, cmd.value), self.pursuer,
                    (self._prev, None))
        return best

    def _update_world(self, cmd: Any) -> None:
        self._results = {}
        self.obstacles.advance(cmd.log_ns)
        self._latest = self.obstacles.world()

    def _best(self, cmd: Any) -> Tuple[float, Any, Candidate]:
        """
        Return the best trial, and keep the World it planned with.

        The planner builds a new World off the tick path and swaps it in when it is ready
        (docs/design.md section 7), so a tick after new obstacles were logged may still have
        planned with the previous World; and obstacles stamped before the tick may be logged
        after it.
        """
        candidates = self.targets.candidates(cmd.stamp_ns, self._prev)
        worlds = [self._latest] + self._scanned_between() + (
            [self._world] if self._world is not self._latest else [])
        best, used = None, self._latest
        for world in worlds:
            trial = self._trials(cmd, world, candidates)
            if best is None or trial[0] < best[0]:
                best, used = trial, world
            if best[0] <= self.tolerance:
                break
        if best[0] > self.tolerance:
            # the tick before may have been reproduced by a newer version than the planner
            # had (both gave its command): the planner may still have planned with an older
            for world in self._scanned_before():
                trial = self._trials(cmd, world, candidates)
                if trial[0] < best[0]:
                    best, used = trial, world
                if best[0] <= self.tolerance:
                    break
        pending = self.obstacles.pending(cmd.stamp_ns) if best[0] > self.tolerance else []
        if pending:
            store, world = self.obstacles.with_pending(pending)
            other = self._trials(cmd, world, candidates)
            if other[0] < best[0]:
                self.obstacles.adopt(pending, store, world)
                self._latest = used = world
                best = other
        self._world = used
        return best

    def _scanned_between(self) -> List[Any]:
        """
        Return the Worlds of the scanned versions between the tick before's and the newest.

        A scan-driven planner swaps in whichever build has finished (the builder converts only
        the newest grid waiting), so the tick may have planned with any of them; newest
        first.
        """
        obstacles = self.obstacles
        if obstacles.scans is None:
            return []
        lo = obstacles.world_versions.get(id(self._world), 0)
        hi = obstacles.scan_v
        return [obstacles.world_at(v) for v in range(hi - 1, lo, -1)]

    def _scanned_before(self) -> List[Any]:
        """
        Return the Worlds of the scanned versions older than the tick before's, newest first.

        Replay keeps the newest version that reproduces a tick, but the planner may have
        planned with an older one that gave the same command (its World builder lagged: a
        loaded machine); the next tick shows it. Down to :data:`OLDER_VERSIONS` back.
        """
        obstacles = self.obstacles
        if obstacles.scans is None:
            return []
        lo = obstacles.world_versions.get(id(self._world), 0)
        oldest = max(0, lo - OLDER_VERSIONS)
        return [obstacles.world_at(v) for v in range(lo - 1, oldest - 1, -1)]

    def _resync(self, k: int, cmd: Any, d: float) -> None:
        """Take the recorded position with the method's state afresh (inputs not in the bag)."""
        self.resynced.append(k)
        self._resynced_deviation[k] = d
        before = self.pursuer.position
        self.pursuer.set_position(cmd.value)
        self._world = self._latest
        self.pursuer.set_world(self._world)
        if self.obstacles.scans is not None:
            from types import SimpleNamespace

            from chase_planner.core.status import Status
            self.obstacles.scans.ticked(cmd.stamp_ns, SimpleNamespace(
                status=Status.CHASING, moved=(before, tuple(cmd.value))))

    def tick(self, k: int, cmd: Any) -> None:
        """Replay tick ``k`` (1-based) against its recorded command ``cmd``."""
        self._update_world(cmd)
        if not _usable(cmd.value):
            # damage (or a planner fault), never a late recorder: it deviates, and the replay
            # stays where it is
            self.unusable.append(k)
            self.compared_ticks.append(k)
            if self.worst < math.inf:
                self.worst, self.worst_tick = math.inf, k
            return
        d, trial, (index, point) = self._best(cmd)
        self.waited += trial is self.pursuer
        if d > self.tolerance and self.targets.recorded_before(cmd.stamp_ns) == 0:
            # the chaser moved, so the planner had a target, and the bag has none before it
            self.unrecorded_target.append(k)
            self.warm_up = True
        if self.warm_up and d > self.tolerance:
            self._resync(k, cmd, d)
            return
        if self.warm_up and point is not None and math.dist(
                cmd.value, self.pursuer.position) > self.tolerance:
            self.warm_up = False   # a move reproduced with a recorded target: inputs complete
        self.pursuer = trial
        if self.obstacles.scans is not None:
            self.obstacles.scans.ticked(cmd.stamp_ns, self._results[id(trial)])
        if point is not None:   # no target says nothing about the pose the planner holds
            self._prev = index
        self.compared_ticks.append(k)
        if point is not None and index != self.targets.recorded_before(cmd.stamp_ns) - 1:
            self.older += 1
        if d > self.worst:
            self.worst, self.worst_tick = d, k

    def explain(self, cmds: List[Any], notes: List[str]) -> None:
        """Add the notes that say which ticks could not be replayed, and why."""
        if self.unusable:
            notes.append(f'tick(s) {_ranges(self.unusable)}: the recorded cmd_pose is not a '
                         f'usable position (not finite, or outside the working range), so it '
                         'counts as an infinite deviation: a damaged bag, or a planner fault')
        if self.unrecorded_target:
            first = self.targets.first_log_ns
            topic = self.targets.topic
            when = (f'the bag has no {topic}' if first is None else
                    f'{topic} is recorded from {(first - cmds[0].log_ns) * 1e-9:.2f} s '
                    "after the first cmd_pose: the recorder's subscription matched late")
            notes.append(f'tick(s) {_ranges(self.unrecorded_target)} moved the chaser before '
                         f'any {topic} in the bag ({when}); the target the planner had '
                         'then is not in the bag')
        if self.resynced:
            compared = (f'; ticks {_ranges(self.compared_ticks)} compared'
                        if self.compared_ticks else '')
            notes.append(f'tick(s) {_ranges(self.resynced)} not compared: nothing in the bag '
                         'reproduces them while its inputs are incomplete, so replay took their '
                         f"recorded position, with the method's state afresh{compared}")
        if self.warm_up and self.resynced:
            notes.append('no tick after them was reproduced with a recorded target, so nothing '
                         'shows that the inputs were complete again: their largest deviation '
                         'counts')

    def result(self, method: str, notes: List[str]) -> ReplayResult:
        """
        Return the summary.

        When no move was reproduced after the re-synchronised ticks, their deviations count:
        those of ticks with recorded inputs if there are any (a tick without a target in the
        bag says nothing about the planner), else those of the others.
        """
        worst, at = self.worst, self.worst_tick
        if self.warm_up and self.resynced:
            unknown = set(self.unrecorded_target)
            ticks = [k for k in self.resynced if k not in unknown] or self.resynced
            d, k = max((self._resynced_deviation[k], k) for k in ticks)
            if d > worst:
                worst, at = d, k
        scans = self.obstacles.scans
        return ReplayResult(len(self.compared_ticks), worst, at, self.older, method, notes,
                            tuple(self.resynced), scans.count if scans else 0,
                            scans.compared if scans else 0, scans.differ if scans else 0)


def _geo_frame(run: Any, params: Any, obstacles: _Obstacles, notes: List[str]) -> Any:
    """
    Return the map frame a GPS run used (docs/design.md section 11), or None.

    ``datum_latitude`` / ``datum_longitude``, else the recorded ``map/datum``, else the
    geographic map's own datum; with none of them, a planner on ``target_source: fix`` took
    its first valid fix, so replay does too (and says so).
    """
    from chase_planner.core.geo import check_fix, FixError, LocalFrame
    from chase_planner.core.params import TargetSource
    from chase_planner.io.run import run_frame

    frame = run_frame(run, obstacles.map_frame)
    if frame is not None or params.target_source != TargetSource.FIX:
        return frame
    for f in run.fixes:
        try:
            check_fix(f.msg.status.status, f.msg.latitude, f.msg.longitude)
        except FixError:
            continue
        notes.append('no datum in chase/params, no map/datum and no geographic map: the first '
                     'valid target/fix in the bag is taken as the datum, as the planner did '
                     '(unless it had an earlier one)')
        return LocalFrame(f.msg.latitude, f.msg.longitude)
    notes.append('target_source is fix, but the bag has no datum and no valid target/fix: '
                 'no target can be replayed')
    return None


def replay_bag(path: str, tolerance: float = TOLERANCE) -> ReplayResult:
    """
    Re-run the core on a bag and measure how far it is from the recorded commands.

    :param path: the bag directory
    :param tolerance: a tick within this distance (m) of the recording counts as reproduced
    :raises UsageError: not a chase bag, or no ``chase/params`` in it (a damaged bag: a
        :class:`~chase_planner.io.bag.BagError`)
    """
    from chase_planner.core.pursuit import Pursuer
    from chase_planner.io.run import load_run

    run = load_run(path)
    params, notes = _recorded_params(run, path)
    notes = run.notes + notes     # what a damaged bag lacks comes first
    cfg = params.config
    obstacles = _Obstacles(run, params, notes)
    cmds = list(run.cmd)
    start, first, mid_run = _starting_pose(cmds, params, cfg.chaser_step, notes)
    obstacles.advance(cmds[0].log_ns if cmds else 0)
    try:
        pursuer = Pursuer(obstacles.world(), cfg, start=start)
    except ValueError as exc:
        raise UsageError(f'{path}: cannot replay from {start}: {exc}') from None
    targets = _Targets(run, params, _geo_frame(run, params, obstacles, notes))
    if params.scan_obstacles:
        obstacles.scans = _Scans(run, params, targets, notes)
        obstacles.advance(cmds[0].log_ns if cmds else 0)
        pursuer.set_world(obstacles.world())
    replay = _Replay(pursuer, obstacles, targets, tolerance, warm_up=mid_run,
                     body=params.kinematics != 'holonomic')
    for k in range(first, len(cmds)):
        replay.tick(k + 1, cmds[k])
    if obstacles.scans is not None:
        obstacles.scans.finish()
    replay.explain(cmds, notes)
    return replay.result(cfg.method, notes)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """
    Add the subcommand's arguments.

    :param parser: the subcommand's parser
    """
    parser.add_argument('bag', help='a bag directory recorded with the planner running; prints '
                        'one JSON line (strict JSON: max_deviation is null when a recorded '
                        'cmd_pose is no position, an infinite deviation)')
    parser.add_argument('--tolerance', type=float, default=TOLERANCE,
                        help=f'largest allowed deviation per tick, m (default {TOLERANCE:g})')


def run(args: argparse.Namespace) -> int:
    """
    Replay and print one JSON line; exit 1 when a tick deviates beyond the tolerance.

    The line is strict JSON: an infinite deviation (a recorded command that is no position) is
    ``"max_deviation": null``, not the ``Infinity`` that strict parsers refuse.

    :param args: the parsed arguments
    :return: 0 reproduced, 1 deviation beyond the tolerance
    """
    if not (math.isfinite(args.tolerance) and args.tolerance >= 0):
        raise UsageError(f'--tolerance {args.tolerance}: must be a finite number >= 0')
    r = replay_bag(args.bag, args.tolerance)
    ok = r.max_deviation <= args.tolerance and r.grids_differ == 0
    worst = r.max_deviation if math.isfinite(r.max_deviation) else None
    line = {'bag': str(args.bag), 'method': r.method, 'ticks': r.ticks,
            'max_deviation': worst, 'at_tick': r.at_tick,
            'tolerance': args.tolerance, 'reproduced': ok,
            'older_target_ticks': r.older_target,
            'resynced_ticks': list(r.resynced), 'notes': r.notes}
    if r.scans:     # a scan-driven run (docs/design.md section 21)
        line.update(scans=r.scans, grids_compared=r.grids_compared,
                    grids_differ=r.grids_differ)
    print(json.dumps(line, allow_nan=False))
    return 0 if ok else 1
