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

"""Iterative Recovery (paper sec. III.B) with its unreachability verdict."""

import logging
from typing import Optional, Tuple

from chase_planner.core.avoidance.base import (
    Avoider, AVOIDING, CHASING, hold, plan_direct, Step, UNREACHABLE)
from chase_planner.core.geometry import (
    as_point, dist, drop_polyline, EPS, Point, truncate_polyline)
from chase_planner.core.params import Method
from chase_planner.core.world import BoundaryPos, World
import numpy as np
import shapely
from shapely.geometry import LineString

_LOG = logging.getLogger(__name__)


def find_recovery_vertex(world: World, entry_pos: BoundaryPos,
                         aim: Point) -> Optional[Tuple[float, Point]]:
    """
    Search the boundary from INSC_POINT both ways at once for the detour vertex K.

    Vertices are visited in order of boundary distance from the entry point, each by the walk
    (ring order or against it) that reaches it first. The first vertex K whose segment K -> T
    does not enter the interior of that same obstacle is returned (other obstacles are ignored,
    as in the paper) as the signed walk length to it and its coordinates. None means the two
    walks met without such a vertex: the target cannot be reached around this obstacle.

    "Enters" is the World's own test (deeper than ``EPS``, ``World.first_entry``): an aim of
    docs/design.md rule 4b lies on the boundary only to within rounding, and the segment from
    a vertex of its edge to it runs along that edge; a strict interior test would refuse every
    such vertex and announce a reachable aim unreachable.
    """
    index, ring = entry_pos.index, entry_pos.ring
    coords = world.ring_coords(index, ring)[:-1]
    length = world.ring_length(index, ring)
    seg = np.hypot(*np.diff(world.ring_coords(index, ring), axis=0).T)
    cum = np.concatenate(([0.0], np.cumsum(seg)))[:-1]
    fwd = (cum - entry_pos.s) % length
    bwd = (entry_pos.s - cum) % length
    reach = np.minimum(fwd, bwd)
    obstacle = world.obstacles[index]
    for j in np.argsort(reach, kind='stable'):
        k = as_point(coords[j])
        if dist(k, aim) <= EPS:
            return (float(fwd[j]), k)
        # a segment that does not meet the interior at all is free (one GEOS call); one that
        # does is judged by the world's own test
        if (not shapely.relate_pattern(obstacle, LineString([k, aim]), 'T********')
                or world.segment_free(k, aim, index)):
            signed = float(fwd[j]) if fwd[j] <= bwd[j] else -float(bwd[j])
            return (signed, k)
    return None


class IterativeRecovery(Avoider):
    """
    The paper's Iterative Recovery method.

    When segment C -> NEXT enters an obstacle at INSC_POINT P, the detour vertex K is searched
    (:func:`find_recovery_vertex`). The chaser then follows the boundary from P to K at h per
    tick without re-sensing the target (the commitment that gives the paper's Fig. 9 weakness),
    and resumes the direct step once at K. When the two boundary walks meet without such a
    vertex, the tick reports UNREACHABLE and holds, as the paper announces for Fig. 4.
    """

    name = Method.ITERATIVE_RECOVERY

    def __init__(self, world, config) -> None:
        super().__init__(world, config)
        self.reset()

    def reset(self) -> None:
        """Drop any committed detour."""
        self._detour: Optional[Tuple[Point, ...]] = None

    def carry(self, old, new, position: Point) -> bool:
        """
        Keep the committed detour when ``new`` only grew ``old`` and the detour is still free.

        The detour (docs/design.md section 27) is kept when ``new`` holds every obstacle of
        ``old`` (:meth:`World.holding`) and neither the segment from the chaser to the detour
        nor the detour enters an obstacle of ``new``; else the method starts afresh (and
        recovers again on its next contact).
        """
        if self._detour is None:
            return False            # nothing to keep
        if new.holding(old) is None:
            return False
        if not new.polyline_free((position,) + self._detour):
            return False
        self.world = new
        return True

    @property
    def detour(self) -> Tuple[Point, ...]:
        """Return the rest of the committed detour, empty when there is none."""
        return self._detour or ()

    def step(self, position: Point, aim: Point) -> Step:
        """Follow the committed detour, or go straight and recover on contact."""
        h = self.config.chaser_step
        if self._detour is not None and dist(position, self._detour[0]) > EPS:
            # pose feedback: the robot is a little off the committed detour; rejoin it
            if self.world.segment_free(position, self._detour[0]):
                self._detour = (position,) + self._detour
            else:
                self._detour = None
        if self._detour is not None:
            moved = truncate_polyline(self._detour, h)
            rest = drop_polyline(self._detour, h)
            self._detour = rest if len(rest) > 1 else None
            return Step(moved, AVOIDING, plan=self.detour)
        plan = plan_direct(self.world, position, aim, h)
        if plan.entry is None:
            return Step((position, plan.next_point), CHASING)
        entry = plan.entry
        pos = self.world.locate(entry.index, entry.point)
        found = find_recovery_vertex(self.world, pos, aim)
        if found is None:
            _LOG.info('iterative recovery: both walks met on obstacle %d, unreachable',
                      entry.index)
            return hold(position, UNREACHABLE)
        signed, _ = found
        _, detour = self.world.walk(pos, signed)
        head = (position,) if entry.distance <= EPS else (position, entry.point)
        full = head + detour[1:]
        moved = truncate_polyline(full, h)
        rest = drop_polyline(full, h)
        self._detour = rest if len(rest) > 1 else None
        return Step(moved, AVOIDING, plan=self.detour)
