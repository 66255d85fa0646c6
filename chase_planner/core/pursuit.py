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

"""One planning tick (docs/design.md rules 1-7) and the chase state machine."""

from dataclasses import dataclass, field
import logging
import math
from typing import Optional, Tuple

from chase_planner.core.avoidance import METHODS
from chase_planner.core.avoidance.base import Step
from chase_planner.core.estimate import Estimate, persistence, trusted
from chase_planner.core.geometry import checked_point, dist, Point, truncate_polyline
from chase_planner.core.intercept import is_moving, lead_aim
from chase_planner.core.params import Intercept, PlannerConfig
from chase_planner.core.status import Status
from chase_planner.core.world import World

__all__ = ['PlannerConfig', 'Pursuer', 'Status', 'TickResult']

_LOG = logging.getLogger(__name__)


@dataclass(frozen=True)
class TickResult:
    """
    What one tick decided.

    :param status: the status word after the tick.
    :param position: chaser position at the end of the tick (the command pose).
    :param moved: polyline travelled this tick, from the previous position; length <= h.
    :param path: ``moved`` plus any committed detour.
    :param target: the sensed target (None when absent).
    :param aim: the point planned towards (the target, or the boundary point nearest it when
        it is inside an obstacle).
    :param target_in_obstacle: the target lies inside an obstacle (docs/design.md rule 4b).
    :param pendulum_locked: Shortest Leap's pendulum lock is engaged (docs/design.md rule 6c).
    :param flags: the words of the tick's flags (docs/design.md section 4), in this order
        where set: ``target_in_obstacle``, ``pendulum_locked``, ``chaser_in_obstacle``,
        ``grid_no_path`` (dstar_lite's grid has no path) and ``no_path`` (the method found no
        way though the reachability guard finds the aim reachable; the chaser holds).
    :param aim_kind: which aim the tick used (``chase_planner.core.intercept.AIM_KINDS``):
        ``target`` (the sensed target, as the paper), ``lead``, ``horizon`` or ``closest``.
    """

    status: Status
    position: Point
    moved: Tuple[Point, ...]
    path: Tuple[Point, ...]
    target: Optional[Point] = None
    aim: Optional[Point] = None
    target_in_obstacle: bool = False
    pendulum_locked: bool = False
    flags: Tuple[str, ...] = field(default=())
    aim_kind: str = 'target'


class Pursuer:
    """
    The chase state machine: one instance per chaser.

    :param world: the obstacles.
    :param config: planning parameters.
    :param start: the chaser's start position (must be outside every obstacle interior).

    ``ticks`` counts the ticks run, one with no target (None) included; a tick that refuses its
    target (a ValueError: not a point, not finite, out of range) changes nothing and is not
    counted.
    """

    def __init__(self, world: World, config: PlannerConfig, start: Point) -> None:
        self._world = world
        self._config = config
        self._position = self._checked_start(world, start)
        self._avoider = METHODS[config.method](world, config)
        self._seen_target = False
        self.ticks = 0
        #: how many times the chaser found itself inside an obstacle and left it
        #: (docs/design.md rule 1c)
        self.exits = 0
        #: ticks spent leaving obstacles (docs/design.md rule 1c), over all
        self.exit_ticks = 0
        self._leaving = 0               # ticks of the exit under way (0: not leaving)
        #: Worlds taken by :meth:`set_world` with the method's state kept
        self.kept_worlds = 0

    @staticmethod
    def _checked_start(world: World, start: Point) -> Point:
        p = checked_point(start, 'chaser position')
        i = world.obstacle_at(p)
        if i is not None:
            raise ValueError(f'chaser position {p} is inside obstacle {i}')
        return p

    @property
    def position(self) -> Point:
        """Return the chaser position."""
        return self._position

    @property
    def config(self) -> PlannerConfig:
        """Return the planning parameters."""
        return self._config

    @property
    def world(self) -> World:
        """Return the obstacles."""
        return self._world

    @property
    def avoider(self):
        """Return the method object (its state is the method's business)."""
        return self._avoider

    def use_avoider(self, avoider) -> None:
        """
        Plan with this Avoider object instead of the configured method's (a benchmark's).

        The next :meth:`set_world` or :meth:`set_config` goes back to the configured method.
        """
        self._avoider = avoider

    def set_world(self, world: World) -> None:
        """
        Replace the obstacles; the method's state starts afresh unless it still holds.

        The method keeps its state (Shortest Leap's pendulum count and lock, Iterative
        Recovery's committed detour) when the new World holds every obstacle of the old one
        and the method finds its committed path still valid in it (``Avoider.carry``,
        docs/design.md section 27): a laser scanner grows the World on most scans. Otherwise,
        and always for another method object than the configured one (``use_avoider``), the
        method starts afresh. ``kept_worlds`` counts the Worlds taken with the state kept.

        A chaser that the new obstacles cover walks out at h per tick towards the nearest
        boundary point (flag ``chaser_in_obstacle``) instead of jumping out of it.
        """
        old, self._world = self._world, world
        method = METHODS[self._config.method]
        if type(self._avoider) is method and self._avoider.carry(old, world, self._position):
            self.kept_worlds += 1
            return
        self._avoider = method(world, self._config)

    def set_config(self, config: PlannerConfig) -> None:
        """Replace the parameters; the method's state starts afresh."""
        self._config = config
        self._avoider = METHODS[config.method](self._world, config)

    def set_position(self, position: Point) -> None:
        """
        Plan from ``position`` next tick (pose feedback from a real robot).

        A reported pose never equals the command exactly; the method keeps its state (pendulum
        count, committed detour) unless the pose jumped by more than one step h.
        """
        p = checked_point(position, 'chaser position')
        if dist(p, self._position) > self._config.chaser_step:
            self._avoider.reset()      # a jump: what the method planned no longer applies
        self._position = p

    def _hold(self, status: Status, target: Optional[Point] = None,
              aim: Optional[Point] = None, in_obstacle: bool = False) -> TickResult:
        c = self._position
        return TickResult(status, c, (c,), (c,), target, aim, in_obstacle)

    def _escape(self, index: int, target: Optional[Point]) -> TickResult:
        """
        Step at most h towards the nearest boundary point of the obstacle covering the chaser.

        The chaser can only be inside when the obstacles changed under it (a new map, a larger
        robot radius, a polygon arrived on the topic) or a reported pose lies inside one; a jump
        out would break the h-per-tick bound, so it walks out along the shortest way and reports
        ``chaser_in_obstacle`` (docs/design.md rule 1c). The straight segment to the nearest
        boundary point lies inside the obstacle, and every point of it is exactly as deep as
        its distance to that point: each tick is h shallower, never deeper, and the chaser is
        out after ceil(depth / h) ticks.
        """
        c = self._position
        self._avoider.reset()
        exit_point = self._world.nearest_boundary_point(index, c)
        if not self._leaving:
            self.exits += 1
            depth = dist(c, exit_point)
            _LOG.warning('chaser at (%.3f, %.3f) is inside obstacle %d, %.3f m deep: leaving '
                         'by the shortest way out, towards (%.3f, %.3f), in %d tick(s)', c[0],
                         c[1], index, depth, exit_point[0], exit_point[1],
                         max(1, math.ceil(depth / self._config.chaser_step - 1e-9)))
        self._leaving += 1
        self.exit_ticks += 1
        moved = truncate_polyline((c, exit_point), self._config.chaser_step)
        self._position = moved[-1]
        return TickResult(Status.AVOIDING, self._position, moved, (c, exit_point), target,
                          exit_point, flags=('chaser_in_obstacle',))

    def wait(self, target: Optional[Point] = None) -> TickResult:
        """
        Hold where the chaser is with the status WAITING_FOR_MAP (docs/design.md section 17).

        The planner node calls this instead of :meth:`tick` until its obstacles have come: no
        rule runs, the chaser does not move and the method's state is kept. ``ticks`` does not
        count it.

        :param target: the sensed target, only reported (None: none)
        """
        t = None if target is None else checked_point(target, 'target')
        c = self._position
        return TickResult(Status.WAITING_FOR_MAP, c, (c,), (c,), t)

    def tick(self, target: Optional[Point], estimate: Optional[Estimate] = None) -> TickResult:
        """
        Run one planning tick on the sensed target (None: no valid, fresh target).

        docs/design.md rules 1-7: 1 sense, 2 capture, 7 reachability guard, 3-6 the method's step
        (direct step eqs. 5-6, inside correction eq. 7, INSC_POINT eq. 8, avoidance). When T is
        inside an obstacle the aim is the boundary point nearest T (``target_in_obstacle``).
        With ``intercept: lead`` and an estimate (the target filter's, at this tick's time) the
        aim is the intercept point instead (docs/design.md section 13); the rules are the same.
        """
        r = self._tick(target, estimate)
        self.ticks += 1                 # a refused target (ValueError) is no tick
        return r

    def _tick(self, target: Optional[Point], estimate: Optional[Estimate]) -> TickResult:
        t = None if target is None else checked_point(target, 'target')
        if t is not None:
            self._seen_target = True
        c = self._position
        inside_c = self._world.obstacle_at(c)
        if inside_c is not None:
            # docs/design.md rule 1c comes before 1a: a chaser inside an obstacle leaves it,
            # target or not
            return self._escape(inside_c, t)
        if self._leaving:
            _LOG.info('chaser out of the obstacle at (%.3f, %.3f) after %d tick(s)', c[0], c[1],
                      self._leaving)
            self._leaving = 0
        if t is None:
            return self._hold(Status.TARGET_LOST if self._seen_target else Status.IDLE)
        eps = self._config.capture_radius
        if dist(c, t) <= eps:
            return self._hold(Status.CAPTURED, t, t)
        aim, in_obstacle = t, False
        inside = self._world.obstacle_at(t)
        if inside is not None:
            aim, in_obstacle = self._world.nearest_boundary_point_from(inside, t, c), True
        kind = 'target'
        if (estimate is not None and self._config.intercept == Intercept.LEAD.value
                and is_moving(estimate.velocity, estimate.velocity_cov)):
            if not trusted(estimate):
                # docs/design.md section 13.2: the constant-velocity model does not fit (a
                # turn, a reversal, an evader's reaction); its prediction would mislead
                kind = 'maneuver'
            else:
                # no further ahead than the target has been seen to keep a velocity
                horizon = min(self._config.intercept_horizon, persistence(estimate))
                lead = lead_aim(self._world, c, self._config.chaser_speed, estimate.position,
                                estimate.velocity, horizon, self._avoider.path_length)
                if lead.kind == 'fleeing':
                    kind = lead.kind
                elif lead.kind != 'target':
                    aim, kind = lead.point, lead.kind
        guard = self._config.reachability_guard
        if guard and not self._world.same_region(c, aim):
            self._avoider.reset()
            return self._hold(Status.UNREACHABLE, t, aim, in_obstacle)
        step: Step = self._avoider.step(c, aim)
        extra = step.flags
        if guard and step.status is Status.UNREACHABLE:
            # docs/design.md rule 7 is exact and finds the aim reachable: the method's own
            # verdict (a leave rule without a point, walks that met) is the method's failure
            _LOG.warning('%s found no way to %s though it is reachable; holding',
                         self._config.method, aim)
            self._avoider.reset()
            step = Step((c,), Status.AVOIDING)
            extra = extra + ('no_path',)
        self._position = step.moved[-1]
        status = step.status
        if status is not Status.UNREACHABLE and dist(self._position, t) <= eps:
            status = Status.CAPTURED
        path = step.moved + tuple(step.plan[1:]) if step.plan else step.moved
        flags = tuple(n for n, on in (('target_in_obstacle', in_obstacle),
                                      ('pendulum_locked', step.pendulum_locked)) if on) + extra
        return TickResult(status, self._position, step.moved, path, t, aim, in_obstacle,
                          step.pendulum_locked, flags, kind)
