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
The path-tracking controller: a tick's plan -> a velocity command within the body's limits.

After Nav2's Regulated Pure Pursuit (docs/design.md section 18): a lookahead point on the path
at a distance scaled by the speed, the pure-pursuit curvature 2 y / d^2 to it, the speed
regulated by the curvature, turning on the spot first when the path lies well off the heading
(diff_drive), reversing to a path behind the body when allowed (ackermann). Then the hard
rules, which Regulated Pure Pursuit checks only on a costmap:

- every command keeps every limit after the last one
  (:func:`~chase_planner.core.kinematics.clamp`);
- a command is used only when the arc it sweeps over the tick, continued at the same curvature
  for the longer of ``control_horizon`` seconds and its braking distance, enters no (inflated)
  obstacle of the World (:meth:`Controller.safe`, exact: see :func:`sweep`; without a sweep
  when the nearest obstacle is farther than the arc's length, :meth:`Controller.reach`, the
  same answer at the cost of a distance kept from tick to tick);
- when neither the pure-pursuit command nor any command of the dynamic window (the commands
  reachable within the accelerations) is safe, the command is the stop
  (:func:`~chase_planner.core.kinematics.brake`), counted in :attr:`Controller.stops`. The stop
  slows down along the arc the previous command swept, and that arc was checked for at least
  its braking distance, so the stop itself never collides (by induction from rest).
"""

from dataclasses import dataclass
import math
from typing import Any, List, Optional, Sequence, Tuple

from chase_planner.core.geometry import Point
from chase_planner.core.kinematics import (BodyState, brake, braking_distance, clamp, Command,
                                           integrate, Limits)
from chase_planner.core.world import World
import numpy as np
import shapely

__all__ = ['Control', 'Controller', 'holonomic_command', 'sweep', 'Trail']

#: the largest turn of one piece of a swept arc, rad
_PIECE_ANGLE = math.pi / 16
#: the most pieces of one swept arc
_MAX_PIECES = 64
#: below this sagitta a piece of arc is its chord, m
_FLAT = 1e-12
#: the dynamic window's grid: speeds and turn rates tried when the pure-pursuit command is unsafe
_GRID_V, _GRID_W = 7, 9
#: further fractions of the window's half-width tried (slow, short sweeps near obstacles)
_FINE = np.array([0.05, 0.2])
#: the lowest speed the curvature regulation slows to, as a fraction of the largest
_MIN_REGULATED = 0.25
#: up to this many obstacles their boxes are scanned, beyond it the STRtree is asked
_SCAN_LIMIT = 32
#: segments whose clear test is kept (the one to the aim, the one on to the target)
_KEEP_SEGMENTS = 4
#: the dynamic window's candidates swept together, in their order, until one is safe
_BATCH = 12


def sweep(state: BodyState, cmd: Command, duration: float, extra: float) -> List[Any]:
    """
    Return shapely geometries whose union covers the arc that holding ``cmd`` sweeps.

    The arc runs from ``state`` for ``duration`` seconds and ``extra`` metres further at the same
    curvature. It is cut into pieces of at most pi / 16 of turn; each piece is covered by the
    triangle of its two ends and the meeting point of their tangents (the arc lies inside it,
    and touches its outer sides only at the ends), or by its chord when the sagitta is below
    1e-12 m. A command that does not move (v = 0: turning on the spot) sweeps nothing.

    :param state: where the arc starts.
    :param cmd: the command held.
    :param duration: s, the tick.
    :param extra: m, the length beyond the tick.
    """
    flat, coords = _sweep_coords(state, cmd, duration, extra)
    if not coords:
        return []
    if flat:
        return [shapely.LineString(np.array(coords))]
    c = np.array(coords)        # a0, x0, a1, x1, ..., an
    tris = np.empty((len(coords) // 2, 4, 2))
    tris[:, 0], tris[:, 1], tris[:, 2], tris[:, 3] = c[0:-1:2], c[1::2], c[2::2], c[0:-1:2]
    return list(shapely.polygons(tris))


def _sweep_coords(state: BodyState, cmd: Command, duration: float,
                  extra: float) -> Tuple[bool, List[Point]]:
    """
    Return :func:`sweep`'s corners: (True, the chord's points) or (False, a0, x0, a1, ...).

    a_i are the ends of the pieces (exact poses of the arc), x_i the meeting point of the
    tangents at a_i and a_i+1; nothing for a command that does not move.
    """
    if cmd.v == 0.0:
        return True, []
    length = abs(cmd.v) * duration + extra
    k = cmd.curvature
    turn = abs(k) * length
    n = min(_MAX_PIECES, max(1, math.ceil(turn / _PIECE_ANGLE)))
    total = length / abs(cmd.v)
    poses = [integrate(state, cmd, total * i / n) for i in range(n + 1)]
    ds = length / n
    half = 0.5 * abs(k) * ds
    tangent = math.tan(half) / abs(k) if k != 0.0 else 0.0
    flat = k == 0.0 or (1.0 - math.cos(half)) / abs(k) < _FLAT
    if flat:
        return True, [(p.x, p.y) for p in poses]
    reach = tangent if cmd.v > 0.0 else -tangent
    out: List[Point] = []
    for a in poses[:-1]:
        out.append((a.x, a.y))
        out.append((a.x + reach * math.cos(a.yaw), a.y + reach * math.sin(a.yaw)))
    out.append((poses[-1].x, poses[-1].y))
    return False, out


def holonomic_command(moved: Sequence[Point], yaw: float, dt: float) -> Command:
    """
    Return the command of a holonomic body for a tick's ``moved`` polyline.

    The velocity from the start to the end of the tick, in the body frame of heading ``yaw``
    (linear.x ahead, linear.y to the left): an omnidirectional base that takes it ends the tick
    where the plan did. Along a polyline with a corner it cuts the corner; that straight chord
    is what :meth:`Controller.safe` checks for such a body.
    """
    (x0, y0), (x1, y1) = moved[0], moved[-1]
    vx, vy = (x1 - x0) / dt, (y1 - y0) / dt
    c, s = math.cos(yaw), math.sin(yaw)
    return Command(c * vx + s * vy, 0.0, -s * vx + c * vy)


def _along(pts: Sequence[Point], seg: Sequence[float], s: float, i: int = 0,
           run: float = 0.0) -> Point:
    """Return the point ``s`` m along the polyline (its end beyond it), from segment ``i``."""
    for j in range(i, len(seg)):
        n = seg[j]
        if n > 0.0 and run + n >= s:
            (ax, ay), (bx, by) = pts[j], pts[j + 1]
            t = max(0.0, (s - run) / n)
            return (float(ax + t * (bx - ax)), float(ay + t * (by - ay)))
        run += n
    return (float(pts[-1][0]), float(pts[-1][1]))


class Trail:
    """
    The planned positions the body has still to drive: the ticks' ``moved`` polylines, chained.

    The method plans for an exact point chaser that may run on the obstacle boundaries; the body
    follows that chaser's trail (docs/design.md section 18) and the method plans its next tick
    only while the body is within :attr:`lag` along the trail (else the planner waits for it).

    :param start: the chaser's start.
    :param lag: m, the longest trail the planner runs ahead of the body.
    """

    def __init__(self, start: Point, lag: float) -> None:
        self.points: List[Point] = [tuple(map(float, start))]
        self.lag = float(lag)

    def extend(self, moved: Sequence[Point]) -> None:
        """Append a tick's ``moved`` polyline (it starts where the trail ends)."""
        for p in moved[1:]:
            q = (float(p[0]), float(p[1]))
            if math.dist(q, self.points[-1]) > 1e-12:
                self.points.append(q)

    def reset(self, position: Point) -> None:
        """Forget the trail: the planner starts again from ``position``."""
        self.points = [tuple(map(float, position))]

    def advance(self, position: Point) -> None:
        """
        Drop the trail behind the body at ``position``.

        The body is projected on the first stretch of the trail (as long as :attr:`lag` plus a
        little), so a trail that comes back past the body (a pendulum) is not skipped.
        """
        pts = self.points
        if len(pts) < 2:
            return
        best, best_d, run = 0, math.inf, 0.0
        foot = pts[0]
        for i in range(len(pts) - 1):
            a, b = np.asarray(pts[i]), np.asarray(pts[i + 1])
            ab = b - a
            n2 = float(ab @ ab)
            along = float((np.asarray(position) - a) @ ab)
            t = 0.0 if n2 == 0.0 else min(1.0, max(0.0, along / n2))
            q = a + t * ab
            d = math.dist(q, position)
            if d < best_d - 1e-12:
                best, best_d, foot = i, d, (float(q[0]), float(q[1]))
            run += math.sqrt(n2)
            if run > 2.0 * self.lag:
                break
        self.points = [foot] + [p for p in pts[best + 1:] if math.dist(p, foot) > 1e-12] or [foot]

    @property
    def length(self) -> float:
        """Return the length of the trail left, m."""
        return sum(math.dist(a, b) for a, b in zip(self.points, self.points[1:]))


@dataclass(frozen=True)
class Control:
    """
    One tick's command and why.

    :param command: the velocity command.
    :param mode: ``track`` (pure pursuit), ``rotate`` (diff_drive turns on the spot),
        ``reverse`` (ackermann backs up), ``search`` (the best safe command of the dynamic
        window), ``stop`` (no safe command: braking, counted), ``hold`` (asked to stop) or
        ``arrived`` (no path left).
    :param carrot: the lookahead point (None without a path).
    """

    command: Command
    mode: str
    carrot: Optional[Point] = None

    @property
    def stop(self) -> bool:
        """Return True when no safe command existed (the stop that is counted)."""
        return self.mode == 'stop'


class Controller:
    """
    Tracks a tick's plan with one body: see the module docstring.

    :param world: the obstacles, inflated by the robot radius (the body is its centre).
    :param limits: the body's limits.
    :param dt: the tick, s (1 / tick_rate).
    :param horizon: s, how far beyond the tick a command's arc is checked (``control_horizon``).
    :param lookahead_time: s, the lookahead is the speed times it (``lookahead_time``).
    :param rotate_angle: rad, diff_drive turns on the spot beyond this heading error.
    """

    def __init__(self, world: World, limits: Limits, dt: float, horizon: float = 0.5,
                 lookahead_time: float = 1.0, rotate_angle: float = 0.785) -> None:
        self.limits = limits
        self.dt = float(dt)
        self.horizon = float(horizon)
        self.lookahead_time = float(lookahead_time)
        self.rotate_angle = float(rotate_angle)
        self.stops = 0
        self._guide: Point = (math.nan, math.nan)
        self._span: Optional[Tuple[Any, ...]] = None
        self.set_world(world)

    @classmethod
    def of(cls, world: World, body: Any, chaser_speed: float, tick_rate: float) -> 'Controller':
        """Return the controller of a ``BodyParams`` at ``chaser_speed`` and ``tick_rate``."""
        return cls(world, Limits.of(body, chaser_speed), 1.0 / tick_rate, body.control_horizon,
                   body.lookahead_time, body.rotate_to_heading_angle)

    def set_world(self, world: World) -> None:
        """Use new obstacles from the next command on."""
        self.world = world
        self._obstacles = np.array(world.obstacles, dtype=object)
        self._tree = shapely.STRtree(self._obstacles) if len(self._obstacles) else None
        self._boxes = [tuple(map(float, b)) for b in shapely.bounds(self._obstacles)]
        # the fast path's caches (docs/design.md section 18.3): a point and its distance to
        # the nearest obstacle; a segment, whether it is clear, and how far its ends may move
        # before that can change
        self._clear_at: Point = (math.nan, math.nan)
        self._clear = -math.inf
        self._segs: List[Tuple[Point, Point, bool, float]] = []
        self.fast = 0

    # --- safety -------------------------------------------------------------------------------

    def extra_length(self, cmd: Command) -> float:
        """Return how far beyond the tick a command's arc is checked, m."""
        return max(abs(cmd.v) * self.horizon, braking_distance(cmd, self.limits))

    def _unsafe(self, groups: List[List[Any]]) -> np.ndarray:
        """Return, per group of swept geometries, True when one enters an obstacle interior."""
        bad = np.zeros(len(groups), dtype=bool)
        if self._tree is None:
            return bad
        geoms, owner = [], []
        for i, g in enumerate(groups):
            geoms.extend(g)
            owner.extend([i] * len(g))
        if not geoms:
            return bad
        geoms_a = np.array(geoms, dtype=object)
        pairs = self._tree.query(geoms_a, predicate='intersects')
        if pairs.shape[1] == 0:
            return bad
        # the interiors meet unless the two only touch (sliding along an edge is allowed)
        touch = shapely.touches(geoms_a[pairs[0]], self._obstacles[pairs[1]])
        for j in pairs[0][~touch]:
            bad[owner[j]] = True
        return bad

    def clearance(self, p: Point) -> float:
        """
        Return a lower bound of the distance from ``p`` to the nearest obstacle, m.

        The exact distance (an STRtree nearest query) is kept with the point it was measured
        at; a point within that distance of it is at least the distance less the move away
        (the distance to a set is 1-Lipschitz), so the query is repeated only when that bound
        is not enough (:meth:`safe`). Infinite without obstacles; 0 inside one.
        """
        if self._tree is None:
            return math.inf
        bound = self._clear - math.dist(p, self._clear_at)
        return bound if bound > 0.0 else -math.inf

    def _measure(self, p: Point) -> float:
        """Return the exact distance from ``p`` to the nearest obstacle and keep it."""
        if self._tree is None:
            return math.inf
        _, d = self._tree.query_nearest(shapely.Point(p), return_distance=True)
        self._clear_at, self._clear = (float(p[0]), float(p[1])), float(d[0])
        return self._clear

    def reach(self, cmd: Command) -> float:
        """
        Return a radius about the start that holds every geometry :func:`sweep` gives, m.

        The arc's length L: every point of the arc is within L of the start, and so is a
        covering triangle's third corner, which lies a tangent length tan(a / 2) / |k| past the
        start of its piece (a = |k| ds its turn, ds = L / n): at most tan(a / 2) / |k| <= ds
        further while a / 2 <= pi / 4 (tan x <= 2 x there), and the piece starts at most
        L - ds along. Infinite for a piece that turns more (no bound is claimed).
        """
        if cmd.v == 0.0:
            return 0.0
        length = abs(cmd.v) * self.dt + self.extra_length(cmd)
        k = abs(cmd.curvature)
        n = min(_MAX_PIECES, max(1, math.ceil(k * length / _PIECE_ANGLE)))
        return length if 0.5 * k * length / n <= 0.25 * math.pi else math.inf

    def _clear_of(self, p: Point, radius: float) -> bool:
        """Return True when every obstacle is farther than ``radius`` from ``p`` (exact)."""
        # a margin of 1e-9 m and 1e-9 of the radius over the rounding of GEOS and of the poses
        need = radius + 1e-9 * (1.0 + radius)
        if self._tree is None:
            return True
        moved = math.dist(p, self._clear_at)
        if self._clear - moved > need:
            return True
        if self._clear + moved <= need:     # nor can a new measurement be enough
            return False
        return self._measure(p) > need

    def safe(self, state: BodyState, cmd: Command) -> bool:
        """
        Return True when holding ``cmd`` for the tick and :meth:`extra_length` beyond is free.

        Exact for the arc: the covering geometries of :func:`sweep` meet no obstacle interior
        (they may touch a boundary). A body that stands inside an obstacle has no safe motion.
        The fast path decides the same without a sweep: when the nearest obstacle is farther
        from the body than :meth:`reach`, no covering geometry can meet it.
        """
        if self._clear_of(state.position, self.reach(cmd)):
            self.fast += 1
            return True
        return self.safe_exact(state, cmd)

    def safe_exact(self, state: BodyState, cmd: Command) -> bool:
        """Return :meth:`safe`'s answer by sweeping the arc, without the fast path."""
        # a body the kept distance puts outside every obstacle is not inside one
        if self.clearance(state.position) <= 0.0 \
                and self.world.obstacle_at(state.position) is not None:
            return False
        flat, coords = _sweep_coords(state, cmd, self.dt, self.extra_length(cmd))
        if not coords:
            return True
        # no obstacle's box meets the corners' box: nothing to sweep (exact, the geometries
        # lie within the box of their corners)
        x0, y0 = min(c[0] for c in coords), min(c[1] for c in coords)
        x1, y1 = max(c[0] for c in coords), max(c[1] for c in coords)
        if len(self._boxes) > _SCAN_LIMIT:
            if not len(self._tree.query(shapely.box(x0, y0, x1, y1))):
                return True
        elif not any(bx0 <= x1 and bx1 >= x0 and by0 <= y1 and by1 >= y0
                     for bx0, by0, bx1, by1 in self._boxes):
            return True
        return not self._unsafe([sweep(state, cmd, self.dt, self.extra_length(cmd))])[0]

    def segment_clear(self, a: Point, b: Point) -> bool:
        """
        Return True when segment a-b shares no interior with an obstacle (it may touch one).

        For the tracking path's last segment, to the aim (:func:`~chase_planner.core.sim.
        tracking_path`). The answer is kept with a slack: a clear segment's distance to the
        obstacles, or a crossing segment's depth at one of its points inside an obstacle;
        while each end moves less than that, a segment between the new ends keeps the answer
        (each of its points is within the larger move of the old segment's point at the same
        fraction).
        """
        for a0, b0, clear, slack in self._segs:
            if max(math.dist(a, a0), math.dist(b, b0)) < slack:
                return clear
        clear, slack = self._segment_measure(a, b)
        self._segs.insert(0, ((float(a[0]), float(a[1])), (float(b[0]), float(b[1])), clear,
                              slack))
        del self._segs[_KEEP_SEGMENTS:]
        return clear

    def _segment_measure(self, a: Point, b: Point) -> Tuple[bool, float]:
        """Return whether a-b is clear, and its slack (see :meth:`segment_clear`)."""
        if self._tree is None:
            return True, math.inf
        line = shapely.LineString([a, b])
        _, d = self._tree.query_nearest(line, return_distance=True)
        if float(d[0]) > 0.0:
            return True, float(d[0])
        slack = 0.0
        clear = True
        for i in self._tree.query(line, predicate='intersects').tolist():
            obstacle = self._obstacles[i]
            if shapely.touches(line, obstacle):
                continue
            clear = False
            inside = shapely.intersection(line, obstacle)
            for piece in getattr(inside, 'geoms', [inside]):
                if piece.length > 0.0:
                    # the depth of a point of the segment (0 on the boundary: nothing kept)
                    mid = piece.interpolate(0.5, normalized=True)
                    slack = max(slack, float(shapely.distance(obstacle.boundary, mid)))
            break
        return clear, (slack if not clear else 0.0)

    # --- tracking -----------------------------------------------------------------------------

    def _in_sight(self, p: Point, q: Point) -> bool:
        """Return True when segment p-q enters no obstacle interior."""
        return math.dist(p, q) < self.clearance(p) or self.segment_clear(p, q)

    def _in_sight_along(self, p: Point, carrot: Point) -> Point:
        """
        Return the carrot when it is in sight from ``p``, else the farthest path point in sight.

        Asked when the pursuit of the carrot turns on the spot or its arc is unsafe. A carrot
        behind an obstacle corner (the body has cut into the method's margin and stands at the
        obstacle itself) is pursued through the obstacle: every arc to it is unsafe, and the
        body turned on the spot to and fro without end (docs/design.md section 18.4). Then the
        farthest of the path's vertices before the carrot, the point one tick's travel along
        the path and the body's place on the path that is in sight is pursued (the carrot
        itself when none is).
        """
        if self._span is None or self._in_sight(p, carrot):
            return carrot
        pts, seg, s0, i0, r0, s1 = self._span
        cands = [(s0, _along(pts, seg, s0, i0, r0))]
        sg = min(s0 + self.limits.max_speed * self.dt, s1)
        cands.append((sg, _along(pts, seg, sg, i0, r0)))
        run = r0
        for j in range(i0, len(seg)):
            run += seg[j]
            if run >= s1:
                break
            if run > s0:
                cands.append((run, (float(pts[j + 1][0]), float(pts[j + 1][1]))))
        for _, q in sorted(cands, key=lambda c: -c[0]):
            if math.dist(p, q) > 1e-9 and self._in_sight(p, q):
                return q
        return carrot

    def _carrot(self, state: BodyState, path: Sequence[Point]) -> Optional[Point]:
        lim = self.limits
        self._span = None
        # a car looks at least two turning radii ahead: it must start a turn before the corner
        far = max(lim.max_speed * self.lookahead_time, 2.0 * lim.min_turning_radius)
        near = max(_MIN_REGULATED * far, lim.max_speed * self.dt, lim.min_turning_radius)
        ld = min(max(abs(state.v) * self.lookahead_time, near), far)
        px, py = state.x, state.y
        it = iter(path)
        first = next(it, None)
        if first is None:
            return None
        ax, ay = first[0], first[1]
        # the body's place on the path: the nearest point of its first stretch, 2 far past
        # its start's distance to the body (a path that comes back past the body later is not
        # skipped to), as Nav2 prunes its plan; the path is read no further than the carrot
        # can lie, a lookahead beyond that stretch
        reach = 2.0 * far + math.hypot(ax - px, ay - py)
        enough = reach + far
        pts = [(ax, ay)]
        seg: List[float] = []
        run, best, s0, i0, r0 = 0.0, math.inf, 0.0, 0, 0.0
        for q in it:
            bx, by = q[0], q[1]
            dx, dy = bx - ax, by - ay
            n = math.hypot(dx, dy)
            if not seg and n < 1e-12:       # a repeated start
                ax, ay = bx, by
                pts[0] = (ax, ay)
                reach = 2.0 * far + math.hypot(ax - px, ay - py)
                enough = reach + far
                continue
            if n > 0.0 and run < reach:
                wx, wy = px - ax, py - ay
                t = (wx * dx + wy * dy) / (n * n)
                if t <= 0.0:
                    t = 0.0
                else:
                    if t > 1.0:
                        t = 1.0
                    if run + t * n > reach:
                        t = (reach - run) / n
                d = math.hypot(wx - t * dx, wy - t * dy)
                if d < best:
                    best, s0, i0, r0 = d, run + t * n, len(seg), run
            pts.append(q)
            seg.append(n)
            run += n
            ax, ay = bx, by
            if run > enough:
                break
        if not seg:
            return pts[0] if math.hypot(ax - px, ay - py) > 1e-9 else None
        if run < 1e-9:
            return None
        p = _along(pts, seg, min(s0 + ld, run), i0, r0)
        self._span = (pts, seg, s0, i0, r0, min(s0 + ld, run))
        self._guide = _along(pts, seg, min(s0 + lim.max_speed * self.dt, run), i0, r0)
        return p if math.hypot(p[0] - px, p[1] - py) > 1e-9 else None

    def _pursuit(self, state: BodyState, carrot: Point) -> Tuple[Command, str, float]:
        """Return the wanted command toward ``carrot``, its mode and its curvature."""
        lim = self.limits
        dx, dy = carrot[0] - state.x, carrot[1] - state.y
        c, s = math.cos(state.yaw), math.sin(state.yaw)
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        d2 = lx * lx + ly * ly
        angle = math.atan2(ly, lx)
        vmax = lim.max_speed
        if not lim.ackermann and abs(angle) > self.rotate_angle:
            w = math.copysign(min(lim.max_angular_speed,
                                  math.sqrt(2.0 * lim.max_angular_accel * abs(angle))), angle)
            return Command(0.0, w), 'rotate', math.inf
        k = 2.0 * ly / d2
        mode, sign = 'track', 1.0
        if lim.ackermann:
            if lx < 0.0 and lim.allow_reverse:
                mode, sign = 'reverse', -1.0
            elif lx < 0.0:
                k = math.copysign(lim.max_curvature, ly if ly != 0.0 else 1.0)
            k = max(-lim.max_curvature, min(lim.max_curvature, k))
        v = vmax
        if k != 0.0:
            radius = 1.0 / abs(k)
            regulate = vmax * self.lookahead_time       # Regulated Pure Pursuit's min radius
            if radius < regulate:
                v *= max(radius / regulate, _MIN_REGULATED)
            v = min(v, lim.max_angular_speed / abs(k))
        v *= sign
        return Command(v, k * v), mode, k

    def _window(self, state: BodyState, dt: float) -> List[Command]:
        """Return the commands of the dynamic window (within every limit after the last one)."""
        lim, prev = self.limits, state.command
        dv, dw = lim.max_linear_accel * dt, lim.max_angular_accel * dt
        steps = np.concatenate([np.linspace(-1.0, 1.0, _GRID_V), _FINE, -_FINE])
        vs = {0.0 if abs(v) < 1e-12 else v
              for v in np.clip(prev.v + dv * steps, lim.min_speed, lim.max_speed).tolist()}
        if abs(prev.v) <= dv:
            vs.update(v for v in (0.0, dv * _FINE[0], -dv * _FINE[0])
                      if lim.min_speed <= v <= lim.max_speed)
        ws = [0.0 if abs(w) < 1e-12 else w
              for w in (prev.w + dw * np.linspace(-1.0, 1.0, _GRID_W)).tolist()]
        out = {clamp(Command(v, w), prev, lim, dt) for v in sorted(vs) for w in ws}
        out.update(clamp(Command(v, 0.0), prev, lim, dt) for v in vs)
        return sorted(out, key=lambda c: (c.v, c.w))

    def command(self, state: BodyState, path: Sequence[Point], hold: bool = False,
                dt: Optional[float] = None) -> Control:
        """
        Return this tick's command for a body at ``state`` following ``path``.

        :param state: the body's pose and its current command (the last one).
        :param path: the tick's plan (the method's step and its committed path) from about
            the body's position.
        :param hold: stop (CAPTURED, UNREACHABLE, TARGET_LOST, ...): brake, not counted.
        :param dt: s, the time the accelerations allow since the last command (default: the
            tick). The arc is still checked over a whole tick and beyond (docs/design.md
            section 24).
        """
        lim, prev = self.limits, state.command
        a = self.dt if dt is None else max(0.0, float(dt))
        if hold:
            return Control(brake(prev, lim, a), 'hold')
        carrot = self._carrot(state, path)
        if carrot is None:
            return Control(brake(prev, lim, a), 'arrived')
        cmd, mode = self._wanted(state, carrot, a)
        ok = mode != 'rotate' and self.safe(state, cmd)
        if not ok:
            # a turn on the spot or an unsafe arc to a lookahead point out of sight: the
            # farthest path point in sight instead (:meth:`_in_sight_along`)
            seen = self._in_sight_along(state.position, carrot)
            if seen != carrot:
                carrot = seen
                cmd, mode = self._wanted(state, carrot, a)
            ok = self.safe(state, cmd)
        if ok:
            return Control(cmd, mode, carrot)
        best = self._search(state, carrot, a)
        if best is not None:
            return Control(best, 'search', carrot)
        self.stops += 1
        return Control(brake(prev, lim, a), 'stop', carrot)

    def _wanted(self, state: BodyState, carrot: Point, dt: float) -> Tuple[Command, str]:
        """Return the pursuit command toward ``carrot`` within the limits, and its mode."""
        lim, prev = self.limits, state.command
        wanted, mode, k = self._pursuit(state, carrot)
        cmd = clamp(wanted, prev, lim, dt)
        if mode != 'rotate':       # keep the curvature at the speed the acceleration allows
            cmd = clamp(Command(cmd.v, k * cmd.v), prev, lim, dt)
        return cmd, mode

    def _search(self, state: BodyState, carrot: Point, dt: float) -> Optional[Command]:
        """Return the safe command of the dynamic window that gets nearest the carrot."""
        if self.world.obstacle_at(state.position) is not None:
            return None
        # standing still is a stop, not a command found
        cands = [c for c in self._window(state, dt) if abs(c.v) > 1e-9 or abs(c.w) > 1e-9]

        def cost(c: Command) -> float:
            end = integrate(state, c, self.dt)
            guide = self._guide if math.dist(self._guide, end.position) > 1e-9 else carrot
            heading = math.atan2(guide[1] - end.y, guide[0] - end.x) - end.yaw
            off = abs(math.atan2(math.sin(heading), math.cos(heading)))
            return math.dist(end.position, carrot) + 0.1 * off * self.limits.max_speed

        cands.sort(key=cost)
        # the first safe one in that order: the fast path, else the sweeps of a batch at once
        radius = self.clearance(state.position)
        if radius == -math.inf:
            radius = self._measure(state.position)
        if math.isfinite(radius):
            radius -= 1e-9 * (1.0 + radius)
        for start in range(0, len(cands), _BATCH):
            batch = cands[start:start + _BATCH]
            fast = [self.reach(c) < radius for c in batch]
            # sweep only the candidates before the first one the fast path clears
            upto = fast.index(True) if True in fast else len(batch)
            groups = [sweep(state, c, self.dt, self.extra_length(c)) for c in batch[:upto]]
            for c, b in zip(batch, self._unsafe(groups)):
                if not b:
                    return c
            if upto < len(batch):
                self.fast += 1
                return batch[upto]
        return None
