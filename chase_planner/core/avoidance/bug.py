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
The Bug family (Lumelsky & Stepanov 1987; Bug0 as in Choset et al. 2005), for a moving target.

All three alternate two modes within the chaser's budget h per tick:

* *motion to goal*: the straight step towards the current aim (paper eqs. 5-6); where it first
  enters an obstacle interior (eq. 8) is the *hit point* H and the chaser starts following;
* *boundary following*: always in ring order (``World.walk`` with a positive distance, the
  obstacle on the left), never choosing the side, which is the bias the paper holds against
  them; leave conditions are checked at every ring vertex passed and wherever a tick ends.

A tick whose motion is only partly used by a mode change goes on in the next mode with what is
left of h, so every tick still moves at most h and never enters an interior.
"""

from dataclasses import dataclass
import logging
import math
from typing import List, Optional, Tuple

from chase_planner.core.avoidance.base import (
    Avoider, AVOIDING, CHASING, hold, Step, UNREACHABLE)
from chase_planner.core.geometry import dist, EPS, Point, step_towards
from chase_planner.core.params import Method
from chase_planner.core.world import BoundaryPos, Entry, World
import shapely
from shapely.geometry import LineString

_LOG = logging.getLogger(__name__)

#: mode changes allowed within one tick (each uses up budget or changes the followed obstacle)
_MAX_PHASES = 16
#: tolerance of the geometric leave tests, metres
_TOL = 1e-9


@dataclass
class _Follow:
    """Boundary-following state of one hit."""

    pos: BoundaryPos
    hit: Point
    hit_aim: Point
    length: float
    travelled: float = 0.0
    leave: Optional[BoundaryPos] = None  # Bug1: the leave point being returned to
    done: bool = False  # the circuit closed (Bug1: return; Bug2: verdict)


class _Bug(Avoider):
    """Motion to goal / boundary following; subclasses give the leave rule."""

    def __init__(self, world: World, config) -> None:
        super().__init__(world, config)
        self.reset()

    def reset(self) -> None:
        """Forget the hit, the boundary walk and any verdict."""
        self._follow: Optional[_Follow] = None
        self._verdict: Optional[Point] = None
        self.leaves: List[Point] = []  # where boundary following ended, in order (for tests)
        self.hits: List[Point] = []

    def step(self, position: Point, aim: Point) -> Step:
        """Plan one tick: motion to goal and boundary following within the budget h."""
        if self._verdict is not None:
            if dist(aim, self._verdict) <= _TOL:
                return hold(position, UNREACHABLE)
            self._verdict = None  # the target moved: try again
        if (self._follow is not None
                and dist(position, self.world.point_at(self._follow.pos)) > 10 * EPS):
            # the chaser is not where the boundary walk left it (a pose reported from a real
            # robot, a step another chaser shortened): the walk would start from the old spot
            # and the step be longer than h, so the walk starts afresh from here
            self._follow = None
        pts: List[Point] = [position]
        left = self.config.chaser_step
        status = CHASING if self._follow is None else AVOIDING
        for _ in range(_MAX_PHASES):
            cur = pts[-1]
            if self._follow is None:
                if left <= EPS or dist(cur, aim) <= EPS:
                    break
                nxt = step_towards(cur, aim, left)
                entry = self.world.first_entry(cur, nxt)
                if entry is None:
                    pts.append(nxt)
                    break
                if entry.distance > EPS:
                    pts.append(entry.point)
                    left -= entry.distance
                self._start(entry, aim)
                status = AVOIDING
                continue
            f = self._follow
            if f.done and self._closed(f, aim):
                if len(pts) == 1:
                    self._verdict = aim
                    self._follow = None
                    return hold(position, UNREACHABLE)
                break  # announce next tick, from where the circuit closed
            if self._leave_now(f, cur, aim):
                self._leave(cur)
                continue
            if left <= EPS:
                break
            walked, used = self._walk(f, aim, left)
            pts.extend(walked[1:])
            left -= used
            if used <= EPS and not f.done:
                break
        moved = tuple(pts)
        return Step(moved, status)

    # --- shared pieces ---------------------------------------------------------------------

    def _start(self, entry: Entry, aim: Point) -> None:
        pos = self.world.locate(entry.index, entry.point)
        length = self.world.ring_length(pos.index, pos.ring)
        self._follow = _Follow(pos, self.world.point_at(pos), aim, length)
        self.hits.append(entry.point)
        _LOG.debug('%s: hit obstacle %d at %s', self.name, entry.index, entry.point)

    def _leave(self, at: Point) -> None:
        self.leaves.append(at)
        self._follow = None

    def _blocked_towards(self, index: int, p: Point, goal: Point) -> bool:
        """Return True when the step from ``p`` towards ``goal`` enters ``index`` at once."""
        if dist(p, goal) <= EPS:
            return False
        e = self.world.first_entry(p, step_towards(p, goal, self.config.chaser_step), index)
        return e is not None and e.distance <= 10 * EPS

    def _advance(self, f: _Follow, d: float) -> Tuple[Tuple[Point, ...], float]:
        """Walk ``d`` >= 0 in ring order; return the polyline and the length walked."""
        if d <= 0.0:
            return (self.world.point_at(f.pos),), 0.0
        f.pos, poly = self.world.walk(f.pos, d)
        f.travelled += d
        return poly, d

    def _walk_checking(self, f: _Follow, budget: float, aim: Point
                       ) -> Tuple[Tuple[Point, ...], float]:
        """Walk up to ``budget``, stopping at the first vertex where the leave rule holds."""
        start = f.pos
        _, poly = self.world.walk(start, budget)
        walked = 0.0
        for a, b in zip(poly, poly[1:]):
            seg = dist(a, b)
            cut = self._cut(f, a, b, aim)
            if cut is not None:
                return self._advance(f, walked + cut) if walked + cut > 0 else (
                    (poly[0],), 0.0)
            walked += seg
        return self._advance(f, budget)

    def _cut(self, f: _Follow, a: Point, b: Point, aim: Point) -> Optional[float]:
        """Return how far along a -> b the leave rule first holds (vertex b), or None."""
        if self._leave_rule(f, b, aim):
            return dist(a, b)
        return None

    # --- to be given by each method ----------------------------------------------------------

    def _walk(self, f: _Follow, aim: Point, budget: float) -> Tuple[Tuple[Point, ...], float]:
        return self._walk_checking(f, budget, aim)

    def _leave_now(self, f: _Follow, cur: Point, aim: Point) -> bool:
        return self._leave_rule(f, cur, aim)

    def _leave_rule(self, f: _Follow, p: Point, aim: Point) -> bool:
        raise NotImplementedError

    def _closed(self, f: _Follow, aim: Point) -> bool:
        return False


class Bug0(_Bug):
    """
    Bug0: follow the boundary in ring order until the target is visible past the obstacle.

    The leave rule is the paper's description of Bug0: the imagined straight line from the
    chaser to the *current* target (re-sensed every tick) no longer enters the obstacle being
    followed (other obstacles are met on the way and followed in turn). Bug0 has no
    unreachability verdict: it can circle for ever, which shows as a timeout.
    """

    name = Method.BUG0

    def _leave_rule(self, f: _Follow, p: Point, aim: Point) -> bool:
        return self.world.segment_free(p, aim, f.pos.index)


class Bug1(_Bug):
    """
    Bug1: go round the whole obstacle, return to its point closest to the target, leave.

    From the hit point H the chaser walks the ring once round in ring order (the full circuit,
    its arc length measured exactly). When the circuit closes at H, the leave point L is the
    point of that ring closest to the *current* target (the closeness is measured then, to the
    target sensed at that tick) and the chaser returns to L the shorter way round. At L it leaves
    towards the current target. If that step enters the obstacle at once, L is recomputed for
    the current target; when it does not move (no leave point), the verdict is UNREACHABLE,
    held while the target stays where it is.
    """

    name = Method.BUG1

    def _leave_rule(self, f: _Follow, p: Point, aim: Point) -> bool:
        return False

    def _leave_now(self, f: _Follow, cur: Point, aim: Point) -> bool:
        if f.leave is None or dist(cur, self.world.point_at(f.leave)) > 1e-7:
            return False
        if not self._blocked_towards(f.pos.index, cur, aim):
            return True
        again = self._closest(f, aim)
        if dist(self.world.point_at(again), cur) <= 1e-7:
            f.done = True  # no leave point: verdict
            f.leave = again
            return False
        f.leave = again
        return False

    def _closed(self, f: _Follow, aim: Point) -> bool:
        return f.leave is not None and dist(self.world.point_at(f.pos),
                                            self.world.point_at(f.leave)) <= 1e-7

    def _closest(self, f: _Follow, aim: Point) -> BoundaryPos:
        line = LineString(self.world.ring_coords(f.pos.index, f.pos.ring))
        s = float(line.project(shapely.Point(aim)))
        return BoundaryPos(f.pos.index, f.pos.ring, s % f.length)

    def _walk(self, f: _Follow, aim: Point, budget: float) -> Tuple[Tuple[Point, ...], float]:
        if f.leave is None:
            rest = f.length - f.travelled
            poly, used = self._advance(f, min(budget, rest))
            if f.travelled >= f.length - 1e-9:
                f.leave = self._closest(f, aim)
                _LOG.debug('bug1: circuit closed, leave point %s', self.world.point_at(f.leave))
            return poly, used
        d = self.world.boundary_distance(f.pos, f.leave)
        go = max(-budget, min(budget, d))
        if abs(go) <= 0.0:
            return (self.world.point_at(f.pos),), 0.0
        f.pos, poly = self.world.walk(f.pos, go)
        if abs(go) >= abs(d):
            f.pos = f.leave
        return poly, abs(go)


class Bug2(_Bug):
    """
    Bug2: leave on the m-line at a point closer to the target than the hit point.

    The m-line is fixed at the hit: the line through the hit point H and the target T_H sensed
    at that tick. Following the ring in ring order, the chaser leaves at the first point Q on
    that line with |Q - T_H| < |H - T_H| from which the step towards T_H does not enter the
    obstacle; it then heads for the current target. When the walk comes back to H without such
    a point, the verdict is UNREACHABLE (classic Bug2's for T_H), held while the target stays.
    """

    name = Method.BUG2

    def _leave_rule(self, f: _Follow, p: Point, aim: Point) -> bool:
        return False

    def _leave_now(self, f: _Follow, cur: Point, aim: Point) -> bool:
        return False

    def _closed(self, f: _Follow, aim: Point) -> bool:
        return True

    def _mline_cut(self, f: _Follow, a: Point, b: Point) -> Optional[Tuple[float, Point]]:
        """Return (distance along a -> b, point) of the first m-line leave point, or None."""
        hx, hy = f.hit
        ux, uy = f.hit_aim[0] - hx, f.hit_aim[1] - hy
        dh = math.hypot(ux, uy)
        if dh <= EPS:
            return None
        ux, uy = ux / dh, uy / dh
        # signed distances of a and b from the m-line
        sa = (a[0] - hx) * uy - (a[1] - hy) * ux
        sb = (b[0] - hx) * uy - (b[1] - hy) * ux
        seg = dist(a, b)
        cands: List[float] = []
        if abs(sa - sb) > 1e-15 and (sa * sb <= 0.0):
            t = sa / (sa - sb)
            cands.append(min(max(t, 0.0), 1.0) * seg)
        if abs(sb) <= _TOL:
            cands.append(seg)
        for c in sorted(cands):
            if c <= _TOL and dist(a, f.hit) <= 1e-7:
                continue
            f_ = c / seg if seg > 0 else 0.0
            q = (a[0] + f_ * (b[0] - a[0]), a[1] + f_ * (b[1] - a[1]))
            if dist(q, f.hit_aim) < dh - 1e-7 and not self._blocked_towards(
                    f.pos.index, q, f.hit_aim):
                return c, q
        return None

    def _walk(self, f: _Follow, aim: Point, budget: float) -> Tuple[Tuple[Point, ...], float]:
        rest = f.length - f.travelled
        b = min(budget, rest)
        _, poly = self.world.walk(f.pos, b)
        walked = 0.0
        for a, q in zip(poly, poly[1:]):
            cut = self._mline_cut(f, a, q)
            if cut is not None:
                c, point = cut
                out, used = self._advance(f, walked + c)
                out = out[:-1] + (point,) if len(out) > 1 else out
                self._leave(point)
                return out, used
            walked += dist(a, q)
        out, used = self._advance(f, b)
        if f.travelled >= f.length - 1e-9:
            f.done = True
            _LOG.debug('bug2: back at the hit point %s without a leave point', f.hit)
        return out, used


__all__ = ['Bug0', 'Bug1', 'Bug2']
