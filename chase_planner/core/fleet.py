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
Fleets: many chasers, many targets, one clock (docs/design.md section 14).

Every chaser is a :class:`~chase_planner.core.pursuit.Pursuer` running its method unchanged;
:class:`Fleet` assigns them (:mod:`chase_planner.core.assign`) and keeps them apart: after a
chaser's own tick, the part of its step that would bring it closer than ``2 * robot_radius``
to another chaser is cut off (:func:`separate`), so the step only ever gets shorter and stays on
the method's polyline (never into an obstacle, never longer than h). A step cut to nothing
sidesteps instead, when a free sidestep exists (:func:`sidestep`), so that two chasers meeting
head-on do not wait for each other for ever. Chasers move one after the other in index order,
each seeing the others where they stand. :func:`run_fleet_sim` is the headless loop of
``chase sim --chasers K --targets M``.
"""

from dataclasses import dataclass
import logging
import math
import time
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from chase_planner.core.assign import Assigner, Assignment, Choice, cost_matrix, CostFn
from chase_planner.core.estimate import Estimate, Tracker
from chase_planner.core.geometry import checked_point, dist, Point, polyline_length
from chase_planner.core.intercept import is_moving
from chase_planner.core.params import Intercept, PlannerConfig, Spare
from chase_planner.core.pursuit import Pursuer, TickResult
from chase_planner.core.status import Outcome, Status
from chase_planner.core.target import Motion
from chase_planner.core.trace import make_trace, Trace, trace_tick
from chase_planner.core.world import World
import numpy as np

__all__ = ['Fleet', 'FleetSimResult', 'FleetTick', 'run_fleet_sim', 'separate', 'sidestep',
           'SEPARATION_FLAG', 'spread_starts', 'step_target', 'FleetAssigner', 'Heartbeats']

_LOG = logging.getLogger(__name__)

#: the flag of a tick whose step the separation shortened or turned aside
SEPARATION_FLAG = 'separation'
#: directions of a sidestep, degrees from the planned direction, in the order tried
SIDESTEP_ANGLES = (90.0, -90.0, 135.0, -135.0, 45.0, -45.0, 180.0)
#: relative safety of a cut: the kept part ends this much short of the contact
_CUT_SLACK = 1e-9


def _first_contact(a: Point, b: Point, q: Point, radius: float) -> Optional[float]:
    """Return the first u in [0, 1] where a + u (b - a) comes closer than ``radius`` to q."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    fx, fy = a[0] - q[0], a[1] - q[1]
    aa = dx * dx + dy * dy
    bb = 2.0 * (fx * dx + fy * dy)
    if aa == 0.0 or bb >= 0.0:       # standing still, or moving away: never closer
        return None
    cc = fx * fx + fy * fy - radius * radius
    disc = bb * bb - 4.0 * aa * cc
    if disc <= 0.0:
        return None
    u = (-bb - math.sqrt(disc)) / (2.0 * aa)
    if u > 1.0:
        return None
    return max(0.0, u * (1.0 - _CUT_SLACK) - _CUT_SLACK)


def separate(moved: Sequence[Point], others: Sequence[Point], gap: float) -> Tuple[Point, ...]:
    """
    Return the longest start of ``moved`` that keeps every other chaser at least ``gap`` away.

    A chaser that already stands closer than ``gap`` to another (a start, or a pose report)
    may not come any closer to it, and may move away.

    :param moved: the polyline the method planned (starts at the chaser)
    :param others: the other chasers' positions
    :param gap: the least distance between two chasers, ``2 * robot_radius``
    """
    if gap <= 0.0 or len(moved) < 2 or not others:
        return tuple(moved)
    start = moved[0]
    near = [(q, min(gap, dist(start, q))) for q in others
            if dist(start, q) < gap + polyline_length(moved)]
    if not near:
        return tuple(moved)
    out = [moved[0]]
    for a, b in zip(moved, moved[1:]):
        cut = None
        for q, radius in near:
            u = _first_contact(a, b, q, radius)
            if u is not None and (cut is None or u < cut):
                cut = u
        if cut is None:
            out.append(b)
            continue
        if cut > 0.0:
            out.append((a[0] + cut * (b[0] - a[0]), a[1] + cut * (b[1] - a[1])))
        break
    return tuple(out)


def sidestep(world: World, position: Point, direction: Point, length: float,
             others: Sequence[Point], gap: float) -> Optional[Tuple[Point, Point]]:
    """
    Return a free straight step of ``length`` that turns aside from ``direction``, or None.

    The directions of :data:`SIDESTEP_ANGLES` are tried in order; the first whose segment
    enters no obstacle (the world's own test, as the methods use) and keeps every other
    chaser ``gap`` away is taken.
    """
    norm = math.hypot(*direction)
    if length <= 0.0 or norm == 0.0:
        return None
    ux, uy = direction[0] / norm, direction[1] / norm
    for deg in SIDESTEP_ANGLES:
        c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
        end = (position[0] + length * (c * ux - s * uy), position[1] + length * (s * ux + c * uy))
        try:
            end = checked_point(end, 'sidestep')
        except ValueError:
            continue
        seg = (position, end)
        if world.segment_free(position, end) and len(separate(seg, others, gap)) == 2 \
                and separate(seg, others, gap)[1] == end:
            return seg
    return None


@dataclass(frozen=True)
class FleetTick:
    """
    What one fleet tick did.

    :param results: per chaser its tick (after the separation)
    :param assignment: per chaser the target it chased this tick, or None
    :param owners: per chaser the target it owns one-to-one, or None
    :param captured: per target, captured (on this tick or before)
    :param assigned: the assignment was computed on this tick
    :param reassigned: the owners changed on this tick
    """

    results: Tuple[TickResult, ...]
    assignment: Tuple[Choice, ...]
    owners: Tuple[Choice, ...]
    captured: Tuple[bool, ...]
    assigned: bool
    reassigned: bool


class Fleet:
    """
    K chasers on one world, assigned to M targets and kept ``2 * robot_radius`` apart.

    :param world: the obstacles (already inflated by ``robot_radius``)
    :param config: the planning parameters every chaser uses
    :param starts: the chasers' start positions (outside every obstacle, ``2 * robot_radius``
        apart)
    :param robot_radius: the chasers' radius, m
    :param margin: the assignment's hysteresis margin (:class:`~chase_planner.core.assign.
        Assigner`)
    :param spare: what a chaser without a target of its own does
    :param assign_every: solve the assignment every this many ticks (and whenever a target is
        captured, lost or appears)
    :param cost: the pair cost (default :func:`chase_planner.core.assign.path_time`)
    """

    def __init__(self, world: World, config: PlannerConfig, starts: Sequence[Point],
                 robot_radius: float = 0.0, margin: float = 0.1, spare: Spare = Spare.JOIN,
                 assign_every: int = 1, cost: Optional[CostFn] = None) -> None:
        if not starts:
            raise ValueError('a fleet needs at least one chaser')
        if assign_every < 1:
            raise ValueError(f'assign_every must be >= 1, got {assign_every}')
        self.pursuers = [Pursuer(world, config, s) for s in starts]
        self.gap = 2.0 * float(robot_radius)
        for i, p in enumerate(self.pursuers):
            for k in range(i):
                d = dist(p.position, self.pursuers[k].position)
                if d < self.gap:
                    raise ValueError(f'chasers {k} and {i} start {d:.3g} m apart, closer than '
                                     f'2 * robot_radius = {self.gap:g} m')
        self.assigner = Assigner(margin, spare)
        self.assign_every = int(assign_every)
        self.cost_fn = cost
        self.captured: List[bool] = []
        self.last_cost: Optional[np.ndarray] = None
        self._assignment: Tuple[Choice, ...] = (None,) * len(starts)
        self._owners: Tuple[Choice, ...] = (None,) * len(starts)
        self._since = 0
        self._live: Optional[Tuple[bool, ...]] = None
        #: the target filter of each target index (docs/design.md section 13), fed every tick
        self._trackers: Dict[int, Tracker] = {}
        self._lead = config.intercept == Intercept.LEAD.value
        self._estimates: List[Optional[Estimate]] = []
        self._ended: List[bool] = [False] * len(starts)
        self._last: List[Optional[TickResult]] = [None] * len(starts)
        self._chasing: List[Choice] = [None] * len(starts)
        self._pos: List[Point] = self.positions
        self._cell = 0.0
        self._grid: Dict[Tuple[int, int], set] = {}
        self.ticks = 0

    @property
    def positions(self) -> List[Point]:
        """Return the chasers' positions."""
        return [p.position for p in self.pursuers]

    @property
    def assignment(self) -> Tuple[Choice, ...]:
        """Return the target each chaser chases (or None)."""
        return self._assignment

    def set_world(self, world: World) -> None:
        """Replace the obstacles of every chaser (their methods start afresh)."""
        for p in self.pursuers:
            p.set_world(world)

    def _observe(self, targets: Sequence[Optional[Point]]) -> None:
        """Feed each target's filter with its position at this tick's time (k / tick_rate)."""
        c = self.pursuers[0].config
        now = self.ticks / c.tick_rate
        out: List[Optional[Estimate]] = []
        for j, t in enumerate(targets):
            tr = self._trackers.get(j)
            if tr is None:
                tr = self._trackers[j] = Tracker(c.measurement_noise, c.process_noise, c.gate)
            if t is not None:
                tr.observe(t, now)
            out.append(tr.at(now) if t is not None else None)
        self._estimates = out

    def _velocities(self, targets: Sequence[Optional[Point]]) -> List[Point]:
        """Return each target's estimated step per tick; zero unless it moves significantly."""
        rate = self.pursuers[0].config.tick_rate
        out = []
        for j, t in enumerate(targets):
            e = self._estimates[j] if j < len(self._estimates) else None
            if t is None or e is None or not is_moving(e.velocity, e.velocity_cov):
                out.append((0.0, 0.0))
            else:
                out.append((e.velocity[0] / rate, e.velocity[1] / rate))
        return out

    def solve(self, targets: Sequence[Optional[Point]],
              others: Sequence[Point] = ()) -> Assignment:
        """
        Solve the assignment of this fleet's chasers (and ``others``, listed after them).

        :param targets: the targets still to chase (None: captured, lost or removed)
        :param others: positions of further chasers that share the assignment (another
            process's); their rows come after this fleet's
        """
        world = self.pursuers[0].world
        h = self.pursuers[0].config.chaser_step
        c = self.pursuers[0].config
        cost = cost_matrix(world, self.positions + list(others), h, targets,
                           self._velocities(targets), self.cost_fn,
                           horizon=c.intercept_horizon * c.tick_rate)
        self.last_cost = cost
        return self.assigner.update(cost)

    def tick(self, targets: Sequence[Optional[Point]],
             assignment: Optional[Sequence[Choice]] = None,
             others: Sequence[Point] = (), wait: Optional[Sequence[bool]] = None) -> FleetTick:
        """
        Run one tick of every chaser, in index order.

        :param targets: every target's position this tick (None: lost or removed)
        :param assignment: the assignment to follow (another process assigns); None: solve it
            here, every ``assign_every`` ticks and when the targets still to chase change
        :param others: positions of chasers of other processes (kept apart like the own)
        :param wait: per chaser, True: it does not plan this tick and its last tick's result
            is given again (its body has not caught up with its trail, docs/design.md section
            18.8); None: every chaser plans
        """
        self.ticks += 1
        m = len(targets)
        if len(self.captured) < m:
            self.captured += [False] * (m - len(self.captured))
        live_mask = tuple(t is not None and not self.captured[j] for j, t in enumerate(targets))
        live = [t if on else None for t, on in zip(targets, live_mask)]
        solve_now = assignment is None and (self._live != live_mask or self.ticks == 1
                                            or self._since + 1 >= self.assign_every)
        # the targets' filters are fed on the ticks that use them: every tick when the chasers
        # lead, else the ticks that assign (a filter takes measurements at any spacing)
        if self._lead or solve_now:
            self._observe(live)
        assigned = reassigned = False
        if assignment is not None:
            if len(assignment) != len(self.pursuers):
                raise ValueError(f'an assignment of {len(assignment)} chasers for a fleet of '
                                 f'{len(self.pursuers)}')
            new = tuple(None if j is None or j >= m else int(j) for j in assignment)
            reassigned = new != self._owners
            self._assignment = self._owners = new
        elif solve_now:
            a = self.solve(live, others)
            k = len(self.pursuers)
            self._assignment, self._owners = a.targets[:k], a.owners[:k]
            assigned, reassigned, self._since = True, a.changed, 0
        else:
            self._since += 1
        self._live = live_mask
        results = []
        for i, p in enumerate(self.pursuers):
            last = self._last[i]
            if wait is not None and wait[i] and last is not None and (
                    self._chasing[i] == self._assignment[i]):
                results.append(last)        # the body catches up; the plan stands
                continue
            self._last[i] = self._tick_one(i, p, live, others)
            results.append(self._last[i])
        return FleetTick(tuple(results), self._assignment, self._owners,
                         tuple(self.captured[:m]), assigned, reassigned)

    def _tick_one(self, i: int, p: Pursuer, live: Sequence[Optional[Point]],
                  others: Sequence[Point]) -> TickResult:
        j = self._assignment[i]
        target = live[j] if j is not None and j < len(live) else None
        if self._chasing[i] != j:
            p.avoider.reset()       # a new target: what the method planned no longer applies
            self._chasing[i] = j
        c = p.position
        if target is None:
            status = Status.CAPTURED if self._ended[i] else Status.IDLE
            return TickResult(status, c, (c,), (c,))
        r = p.tick(target, self._estimates[j] if self._lead and j < len(self._estimates)
                   else None)
        self._ended[i] = r.status is Status.CAPTURED
        if self.gap > 0.0 and len(r.moved) > 1:
            # only the chasers within reach of this step can be met: those in the cells around
            reach = self.gap + 2.0 * p.config.chaser_step
            near = self._near(i, c, reach) + [q for q in others if dist(c, q) < reach]
            kept = separate(r.moved, near, self.gap)
            if kept != tuple(r.moved):
                r = self._cut(p, r, kept, near, target)
        self._move(i, r.position)
        self._ended[i] = r.status is Status.CAPTURED
        if self._ended[i]:
            self.captured[j] = True
        return r

    def _key(self, q: Point) -> Tuple[int, int]:
        return (math.floor(q[0] / self._cell), math.floor(q[1] / self._cell))

    def _near(self, i: int, c: Point, reach: float) -> List[Point]:
        """Return the other chasers within ``reach`` of c (a grid of cells of that size)."""
        if reach != self._cell:         # first use, or a new step: rebuild the grid
            self._cell = reach
            self._grid = {}
            for k, q in enumerate(self._pos):
                self._grid.setdefault(self._key(q), set()).add(k)
        kx, ky = self._key(c)
        out = []
        for gx in (kx - 1, kx, kx + 1):
            for gy in (ky - 1, ky, ky + 1):
                for k in self._grid.get((gx, gy), ()):
                    q = self._pos[k]
                    if k != i and dist(c, q) < reach:
                        out.append(q)
        return out

    def _move(self, i: int, q: Point) -> None:
        old = self._pos[i]
        self._pos[i] = q
        if self._cell > 0.0 and old != q:
            a, b = self._key(old), self._key(q)
            if a != b:
                self._grid[a].discard(i)
                self._grid.setdefault(b, set()).add(i)

    def _cut(self, p: Pursuer, r: TickResult, kept: Tuple[Point, ...],
             near: Sequence[Point], target: Point) -> TickResult:
        planned = polyline_length(r.moved)
        if polyline_length(kept) <= 1e-9 * max(1.0, planned):
            first = next((q for q in r.moved[1:] if q != r.moved[0]), None)
            if first is not None:
                c = r.moved[0]
                side = sidestep(p.world, c, (first[0] - c[0], first[1] - c[1]), planned,
                                near, self.gap)
                if side is not None:
                    kept = side
        end = kept[-1]
        p.set_position(end)
        status = r.status
        if status is Status.CAPTURED and dist(end, target) > p.config.capture_radius:
            status = Status.CHASING
        return TickResult(status, end, kept, kept, r.target, r.aim, r.target_in_obstacle,
                          r.pendulum_locked, r.flags + (SEPARATION_FLAG,))


def step_target(motion: Motion, chasers: Sequence[Point]) -> Point:
    """
    Move a fleet's target one tick; an evader flees from the nearest of ``chasers``.

    :param motion: the target's motion model (the other motions ignore the chaser)
    :param chasers: every chaser's position now (at least one)
    :return: the target's new position
    """
    here = motion.position
    motion.set_chaser(min(chasers, key=lambda c: dist(c, here)))
    return motion.step()


def spread_starts(world: World, given: Sequence[Point], count: int,
                  bounds: Sequence[float], seed: int, gap: float = 0.0) -> List[Point]:
    """
    Return ``count`` start positions: ``given`` first, then seeded random free points.

    A random point lies within ``bounds``, outside every obstacle and more than ``gap`` from
    the points before it (up to 10,000 draws each; then :class:`ValueError`).

    :param world: the obstacles the points must be outside of
    :param given: the first positions (at most ``count`` are used)
    :param count: how many positions
    :param bounds: ``(xmin, ymin, xmax, ymax)`` of the random points
    :param seed: seed of the draws
    :param gap: the least distance between two points (``2 * robot_radius`` for chasers)
    """
    out = [checked_point(p, 'start') for p in list(given)[:count]]
    rng = np.random.default_rng(seed)
    while len(out) < count:
        for _ in range(10000):
            p = (float(rng.uniform(bounds[0], bounds[2])),
                 float(rng.uniform(bounds[1], bounds[3])))
            if world.is_free(p) and all(dist(p, q) > gap for q in out):
                out.append(p)
                break
        else:
            raise ValueError(f'cannot place {count} starts {gap:g} m apart in the free part of '
                             f'{list(bounds)}')
    return out


class Heartbeats:
    """
    Who was last heard when, and who has gone silent (docs/design.md section 14.8).

    Time is passed in (seconds on any one clock). A key heard at t is alive while
    ``now - t <= timeout`` and lost once ``now - t > timeout``; :meth:`expire` reports each loss
    once, and :meth:`heard` tells when a lost key is heard again. A key never heard is neither
    alive nor lost: it has not joined yet.

    :param timeout: the silence after which a key is lost, s (> 0; math.inf: never)
    """

    def __init__(self, timeout: float) -> None:
        if not (timeout > 0.0):
            raise ValueError(f'a heartbeat timeout must be > 0, got {timeout!r}')
        self.timeout = float(timeout)
        self._last: Dict[int, float] = {}
        self._lost: set = set()

    def heard(self, key: int, now: float) -> bool:
        """
        Record that ``key`` was heard at ``now``; return True when it had been lost (a rejoin).

        :param key: who (a chaser index, or 0 for the one assigner)
        :param now: the time it was heard, s
        """
        last = self._last.get(key)
        if last is None or now > last:
            self._last[key] = float(now)
        if key in self._lost:
            self._lost.discard(key)
            return True
        return False

    def expire(self, now: float) -> Tuple[int, ...]:
        """Return the keys that went silent since the last call (each loss once), sorted."""
        gone = tuple(sorted(k for k, t in self._last.items()
                            if k not in self._lost and now - t > self.timeout))
        self._lost.update(gone)
        return gone

    def alive(self, key: int, now: float) -> bool:
        """Return True when ``key`` was heard within the timeout before ``now``."""
        last = self._last.get(key)
        return last is not None and now - last <= self.timeout

    def silence(self, key: int, now: float) -> float:
        """Return how long ``key`` has not been heard at ``now``, s (math.inf: never heard)."""
        last = self._last.get(key)
        return math.inf if last is None else now - last

    @property
    def lost(self) -> Tuple[int, ...]:
        """Return the keys lost and not heard since, sorted."""
        return tuple(sorted(self._lost))


class FleetAssigner:
    """
    The single assigner of a fleet spread over processes: positions in, assignment out.

    It keeps which targets are captured (reported by :meth:`captured`), solves the assignment
    every ``assign_every`` updates and whenever the targets still to chase or the chasers heard
    from change, with the hysteresis of :class:`~chase_planner.core.assign.Assigner`. A chaser
    not heard from yet (position None) gets no target.

    With time passed in (docs/design.md section 14.8): a chaser of another process that
    :meth:`heard` has not reported for more than ``lost_after`` seconds is lost, gets no target
    and its target goes to the survivors at once; heard again, it gets a target only from the
    next solution. No solution is made before ``wait`` seconds after the first update (a new
    assigner first lets every member hear it, or hold, and hears every live chaser).

    :param margin: hysteresis margin
    :param spare: spare chasers join the nearest chase or hold
    :param assign_every: updates between two solutions
    :param cost: pair cost (default path length over speed)
    :param lost_after: the silence after which a chaser is lost, s (math.inf: never)
    :param wait: the time from the first update to the first solution, s
    """

    def __init__(self, margin: float = 0.1, spare: Spare = Spare.JOIN, assign_every: int = 1,
                 cost: Optional[CostFn] = None, lost_after: float = math.inf,
                 wait: float = 0.0) -> None:
        self.assigner = Assigner(margin, spare)
        self.assign_every = int(assign_every)
        self.cost_fn = cost
        self.done: List[bool] = []
        self.current: Optional[Assignment] = None
        self.heartbeats = Heartbeats(lost_after)
        self.wait = float(wait)
        #: the chasers lost at the last :meth:`update` (each loss is reported once)
        self.newly_lost: Tuple[int, ...] = ()
        self._born: Optional[float] = None
        self._since = 0
        self._key: Optional[Tuple[Tuple[bool, ...], Tuple[bool, ...]]] = None

    def captured(self, target: int) -> None:
        """Record that ``target`` was captured; it is never assigned again."""
        if target >= len(self.done):
            self.done += [False] * (target + 1 - len(self.done))
        self.done[target] = True

    def heard(self, chaser: int, now: float) -> bool:
        """
        Record a message of ``chaser`` (another process's) at ``now``; True when it rejoins.

        A rejoining chaser was lost: it gets a target only from the next solution.
        """
        return self.heartbeats.heard(chaser, now)

    @property
    def lost(self) -> Tuple[int, ...]:
        """Return the chasers lost and not heard since."""
        return self.heartbeats.lost

    def update(self, world: World, positions: Sequence[Optional[Point]], speed: float,
               targets: Sequence[Optional[Point]],
               now: Optional[float] = None) -> Optional[Assignment]:
        """
        Return a new assignment when one is due, else None (the current one stands).

        :param world: the obstacles
        :param positions: every chaser of the fleet, in fleet order (None: not heard from)
        :param speed: the chasers' step per tick h
        :param targets: every target (None: lost or removed)
        :param now: the time of this update, s; None: no chaser is ever lost and no wait
        """
        self.newly_lost = ()
        if now is not None:
            if self._born is None:
                self._born = float(now)
            self.newly_lost = self.heartbeats.expire(now)
            gone = set(self.heartbeats.lost)
            positions = [None if i in gone else q for i, q in enumerate(positions)]
            if now - self._born < self.wait:
                return None
        if len(self.done) < len(targets):
            self.done += [False] * (len(targets) - len(self.done))
        live = [t if t is not None and not self.done[j] else None for j, t in enumerate(targets)]
        key = (tuple(t is not None for t in live), tuple(p is not None for p in positions))
        self._since += 1
        if self.current is not None and key == self._key and self._since < self.assign_every:
            return None
        self._key, self._since = key, 0
        rows = [p for p in positions if p is not None]
        cost = np.full((len(positions), len(targets)), math.inf)
        if rows:
            cost[[i for i, p in enumerate(positions) if p is not None]] = cost_matrix(
                world, rows, speed, live, None, self.cost_fn)
        self.current = self.assigner.update(cost)
        return self.current


def _pt(p: Sequence[float]) -> List[float]:
    return [float(p[0]), float(p[1])]


@dataclass(frozen=True)
class FleetSimResult:
    """
    A finished fleet run: the trace (fixed keys plus every agent) and per-tick times (s).

    ``gaps`` holds per target the distance to its nearest chaser when it was captured (at the
    end for one that was not); the summary's ``final_gap`` is the largest.
    """

    trace: Trace
    tick_seconds: List[float]
    gaps: Tuple[float, ...] = ()

    @property
    def outcome(self) -> str:
        """Return captured (every target), unreachable (what is left) or timeout."""
        return self.trace['outcome']

    @property
    def ticks(self) -> int:
        """Return the number of ticks run."""
        return len(self.trace['ticks']) - 1

    def summary(self) -> Dict[str, Any]:
        """Return the one-line summary of ``chase sim --chasers K --targets M``."""
        ticks = self.trace['ticks']
        moved = sum(polyline_length(m) for t in ticks[1:] for m in t['moves'])
        target_path = sum(polyline_length((p, q)) for a, b in zip(ticks, ticks[1:])
                          for p, q in zip(a['targets'], b['targets']))
        last = ticks[-1]
        gap = max(self.gaps) if self.gaps else math.nan
        return {'outcome': self.outcome, 'ticks': self.ticks, 'chaser_distance': moved,
                'target_distance': target_path, 'final_gap': gap,
                'method': self.trace['method'], 'final_state': last['state'],
                'captured': int(sum(self.trace['captured'])), 'targets': len(last['targets'])}


def run_fleet_sim(world: World, config: PlannerConfig, starts: Sequence[Point],
                  motions: Sequence[Motion], max_ticks: int, robot_radius: float = 0.0,
                  margin: float = 0.1, spare: Spare = Spare.JOIN, assign_every: int = 1,
                  cost: Optional[CostFn] = None,
                  clock: Optional[Callable[[], float]] = None,
                  on_tick: Optional[Callable[[FleetTick], None]] = None) -> FleetSimResult:
    """
    Run K chasers after M targets until all are captured, the rest unreachable, or the limit.

    Each tick every target is sensed where it stands, the fleet ticks (assignment, each
    chaser's method, separation), then every target not yet captured takes its step; a captured
    target stands still. The run is unreachable when an assignment finds no finite pair left.

    :param world: the obstacles the chasers see (inflated by ``robot_radius``)
    :param config: planning parameters of every chaser
    :param starts: the chasers' starts
    :param motions: the targets' motion models
    :param max_ticks: the most ticks to run
    :param robot_radius: the chasers' radius (separation ``2 * robot_radius``), recorded
    :param margin: hysteresis margin of the assignment
    :param spare: spare chasers join the nearest chase or hold
    :param assign_every: ticks between assignments
    :param cost: pair cost (default path length over speed)
    :param clock: timer of the per-tick times (``time.perf_counter``)
    :param on_tick: called with every :class:`FleetTick` (tests, benchmarks)
    """
    clock = clock or time.perf_counter
    fleet = Fleet(world, config, starts, robot_radius, margin, spare, assign_every, cost)
    if not motions:
        raise ValueError('a fleet run needs at least one target')
    m = len(motions)
    first = [mo.position for mo in motions]
    ticks = [_fleet_tick(0, first, fleet.positions, [Status.IDLE] * len(starts),
                         [[p] for p in fleet.positions], [None] * len(starts))]
    seconds: List[float] = []
    outcome = Outcome.TIMEOUT
    captured: Tuple[bool, ...] = (False,) * m
    gaps = [math.inf] * m
    for k in range(1, max_ticks + 1):
        sensed = [mo.position for mo in motions]
        t0 = clock()
        ft = fleet.tick(sensed)
        seconds.append(clock() - t0)
        if on_tick is not None:
            on_tick(ft)
        for j, t in enumerate(sensed):
            if not captured[j]:
                gaps[j] = min(dist(r.position, t) for r in ft.results)
        captured = ft.captured
        ticks.append(_fleet_tick(k, sensed, [r.position for r in ft.results],
                                 [r.status for r in ft.results],
                                 [r.moved for r in ft.results], ft.assignment))
        if all(captured):
            outcome = Outcome.CAPTURED
            break
        if ft.assigned and all(j is None for j in ft.owners):
            outcome = Outcome.UNREACHABLE
            break
        chasers_now = [r.position for r in ft.results]
        for j, mo in enumerate(motions):
            if not captured[j]:
                step_target(mo, chasers_now)
    trace = make_trace(config.method, config.chaser_step,
                       max((getattr(mo, 'max_step', 0.0) for mo in motions), default=0.0),
                       config.capture_radius, robot_radius, outcome.value, ticks)
    trace['captured'] = [bool(c) for c in captured]      # type: ignore[typeddict-unknown-key]
    return FleetSimResult(trace, seconds, tuple(gaps))


def _fleet_tick(k: int, targets: Sequence[Point], chasers: Sequence[Point],
                states: Sequence[str], moves: Sequence[Sequence[Point]],
                assignment: Sequence[Choice]) -> Dict[str, Any]:
    """One trace tick: the fixed keys are chaser 0's (and its target's, else target 0's)."""
    j0 = assignment[0] if assignment[0] is not None else 0
    out = trace_tick(k, targets[j0], chasers[0], states[0], moves[0], chasers=chasers,
                     targets=targets, assignment=assignment)
    out['states'] = [str(s) for s in states]                 # type: ignore[typeddict-item]
    out['moves'] = [[_pt(p) for p in m] for m in moves]      # type: ignore[typeddict-item]
    return out
