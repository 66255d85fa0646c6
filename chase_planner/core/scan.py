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
A 2D laser scan to obstacle evidence in a rolling local grid (docs/design.md section 21).

:class:`Scan` is what a ``sensor_msgs/LaserScan`` holds, checked (:meth:`Scan.of` raises a
one-line :class:`ScanError` with a ``kind`` for the counters). :class:`LocalGrid` keeps a
square window of cells around the chaser, axis-aligned in the map frame, its origin on
multiples of the cell side so that a cell keeps its place when the window rolls, as Nav2's
obstacle layer on a rolling-window costmap does:

- a beam with a return (``range_min`` <= r < ``range_max``, and r <= ``mark_range``) marks the
  cell of its hit (value 100; the hit taken ``HIT_DEPTH`` = 1e-6 m further along the beam, so
  a hit on a cell edge marks the cell beyond it), unless the hit lies within
  ``target_radius`` of the target's sensed position (the target is a body, not an obstacle);
- every beam clears the cells it crosses up to half a cell short of its hit; a beam without a
  return (+inf, or r = ``range_max``: REP-117's "nothing within range") clears up to
  ``clear_range`` and marks nothing. The scan's clearing is applied before its marking, so a
  cell hit by one beam and crossed by another stays marked;
- clearing is by evidence, not at once (unlike Nav2's obstacle layer): a hit adds
  ``HIT_EVIDENCE`` (3) to its cell, up to ``MAX_EVIDENCE`` (6), each scan that crosses the cell
  takes 1 away, and the cell is an obstacle while it has any. A cell is an obstacle from its
  first hit; a door that moved away is gone after 3 scans see through it; a cell on an edge
  that one scan hits and the next grazes stays (measured: without it such cells toggled on
  most scans and every World rebuild restarted the method, docs/design.md section 21);
- NaN (an erroneous reading), -inf (an object closer than ``range_min``, REP-117), and a finite
  r outside [``range_min``, ``range_max``] neither mark nor clear;
- cells never seen are unknown (-1); cells that leave the window are forgotten.

Clearing is sampled, not an exact grid traversal: points every ``resolution / 4`` along the
beam from ``resolution / 8`` out (not the sensor's own point, which may lie on a wall's cell
edge when the sensor touches the wall), and its end point, all on the segment; so every
cleared cell is one the beam's segment crosses, and a cell the segment crosses for less than a
quarter of a cell may keep its evidence. Marking is exact: the cell whose square holds the hit
point (to rounding at a cell edge; LaserScan ranges are float32, about 1e-7 of the range).

:meth:`LocalGrid.polygons` gives the occupied cells as exact polygons through
:func:`chase_planner.core.grid.grid_polygons` (docs/design.md section 12.2). No rclpy.
"""

from dataclasses import dataclass
import logging
import math
from typing import Any, Optional, Sequence, Tuple

from chase_planner.core.grid import Grid, grid_polygons, GridPolygons
import numpy as np
import shapely

__all__ = ['FREE', 'LocalGrid', 'OCCUPIED', 'Pose', 'Scan', 'ScanError', 'ScanResult',
           'compose', 'MAX_BEAMS', 'ray_cast']

_LOG = logging.getLogger(__name__)

#: cell values (an OccupancyGrid's): never seen, seen free, an obstacle
UNKNOWN = -1
FREE = 0
OCCUPIED = 100
#: the most beams a scan may have (a 0.01 degree scanner has 36,000)
MAX_BEAMS = 100000
#: a hit is placed this much further along its beam, m, so that a hit on a cell edge (a wall
#: on the grid's lines) marks the cell on the far side, the obstacle's, not the one before it
HIT_DEPTH = 1e-6
#: a hit adds this evidence to its cell, up to MAX_EVIDENCE; a scan whose beams cross the cell
#: takes one away; the cell is an obstacle while it has any. So a cell seen once is an obstacle
#: at once, one that has been seen through HIT_EVIDENCE times in a row is free again, and a
#: cell on an obstacle's edge that one scan hits and the next grazes does not flicker
HIT_EVIDENCE = 3
MAX_EVIDENCE = 6
#: the clearing samples per cell side
_SAMPLES_PER_CELL = 4

#: a pose in the map frame: x, y, yaw (m, m, rad)
Pose = Tuple[float, float, float]


class ScanError(ValueError):
    """
    A scan that cannot be used; the message is one line saying why.

    :param kind: the counter's name: ``size``, ``increment``, ``nonfinite``, ``range``
    :param text: the message
    """

    def __init__(self, kind: str, text: str) -> None:
        super().__init__(text)
        self.kind = kind


@dataclass(frozen=True)
class Scan:
    """
    A checked laser scan: beam i is at angle ``angle_min + i * angle_increment`` (sensor frame).

    :param ranges: float array of the ranges, m (NaN and +-inf as REP-117 defines them)
    :param angle_min: angle of the first beam, rad
    :param angle_increment: angle between beams, rad (non-zero; negative: clockwise)
    :param range_min: shortest valid range, m
    :param range_max: longest valid range, m
    """

    ranges: Any
    angle_min: float
    angle_increment: float
    range_min: float
    range_max: float

    @classmethod
    def of(cls, ranges: Sequence[float], angle_min: float, angle_max: float,
           angle_increment: float, range_min: float, range_max: float,
           intensities: Sequence[float] = ()) -> 'Scan':
        """
        Return the checked scan of a ``LaserScan``'s fields.

        :raises ScanError: no beams or too many, ``angle_max`` not where the beams end,
            intensities of another length (``size``); a zero or non-finite increment
            (``increment``); a non-finite angle or range limit (``nonfinite``); range limits
            out of order (``range``)
        """
        r = np.asarray(ranges, dtype=float).ravel()
        n = int(r.size)
        if not 1 <= n <= MAX_BEAMS:
            raise ScanError('size', f'scan with {n} ranges: must have 1 to {MAX_BEAMS}')
        if len(intensities) not in (0, n):
            raise ScanError('size', f'scan with {n} ranges but {len(intensities)} intensities '
                            '(must be none or one per range)')
        for name, v in (('angle_min', angle_min), ('angle_max', angle_max),
                        ('range_min', range_min), ('range_max', range_max)):
            if not math.isfinite(v):
                raise ScanError('nonfinite', f'scan {name} {v!r} is not a finite number')
        if not math.isfinite(angle_increment) or angle_increment == 0.0 or (
                abs(angle_increment) * n > 4.0 * math.pi):
            raise ScanError('increment', f'scan angle_increment {angle_increment!r} must be a '
                            'finite non-zero number, the beams spanning at most two turns')
        end = angle_min + (n - 1) * angle_increment
        if abs(end - angle_max) > abs(angle_increment) * 1.01 + 1e-6:
            raise ScanError('size', f'scan of {n} ranges from {angle_min:.6g} by '
                            f'{angle_increment:.6g} rad ends at {end:.6g}, but angle_max is '
                            f'{angle_max:.6g} (ranges and angles do not match)')
        if not 0.0 <= range_min < range_max:
            raise ScanError('range', f'scan range_min {range_min:g} and range_max '
                            f'{range_max:g} must satisfy 0 <= range_min < range_max')
        return cls(r, float(angle_min), float(angle_increment), float(range_min),
                   float(range_max))

    @property
    def angles(self) -> Any:
        """Return the beams' angles in the sensor frame, rad."""
        return self.angle_min + self.angle_increment * np.arange(self.ranges.size)


@dataclass(frozen=True)
class ScanResult:
    """
    What one scan did to the grid.

    :param hits: beams whose hit was marked
    :param excluded: hits not marked: within the target's radius
    :param outside: hits not marked: beyond ``mark_range`` or outside the window
    :param no_return: beams without a return (+inf or ``range_max``), cleared only
    :param invalid: beams ignored (NaN, -inf, out of the range limits)
    :param changed: the set of occupied cells changed (a new World is due)
    """

    hits: int
    excluded: int
    outside: int
    no_return: int
    invalid: int
    changed: bool


def compose(pose: Pose, mount: Sequence[float]) -> Pose:
    """Return the sensor's map pose: the body's ``pose`` then the ``mount`` (x, y, yaw)."""
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    return (x + c * mount[0] - s * mount[1], y + s * mount[0] + c * mount[1], yaw + mount[2])


class LocalGrid:
    """
    A rolling window of cells around the chaser, built from scans (Nav2 obstacle layer style).

    :param size: the window's side, m (it holds ``round(size / resolution)`` cells a side)
    :param resolution: the cell side, m
    :param mark_range: hits further than this from the sensor are not marked, m
    :param clear_range: a beam clears at most this far, m
    :param target_radius: hits within this of the target's sensed position are not marked, m
    """

    def __init__(self, size: float, resolution: float, mark_range: float, clear_range: float,
                 target_radius: float) -> None:
        if not (resolution > 0.0 and size >= resolution):
            raise ValueError(f'local grid of {size} m with cells of {resolution} m')
        self.resolution = float(resolution)
        self.cells = max(1, int(round(size / resolution)))
        self.mark_range = float(mark_range)
        self.clear_range = float(clear_range)
        self.target_radius = float(target_radius)
        #: per cell: -1 never seen, 0 seen free, 1..MAX_EVIDENCE an obstacle's evidence
        self.evidence = np.full((self.cells, self.cells), UNKNOWN, dtype=np.int8)
        self.corner: Optional[Tuple[int, int]] = None   # the cell index of cell (0, 0)
        self.version = 0               # grows whenever the set of occupied cells changes

    # --- placement ------------------------------------------------------------------------

    @property
    def data(self) -> Any:
        """Return the cell values: -1 unknown, 0 free, 100 an obstacle (row 0 at the bottom)."""
        ev = self.evidence
        return np.where(ev > 0, np.int8(OCCUPIED), ev).astype(np.int8)

    @property
    def occupied(self) -> Any:
        """Return the boolean mask of the obstacle cells."""
        return self.evidence > 0

    @property
    def origin(self) -> Tuple[float, float, float]:
        """Return the map pose of the lower-left corner of cell (0, 0) (yaw 0)."""
        c = self.corner or (0, 0)
        return (c[0] * self.resolution, c[1] * self.resolution, 0.0)

    def grid(self) -> Grid:
        """Return the window as a :class:`~chase_planner.core.grid.Grid` (a copy)."""
        return Grid(self.data.copy(), self.resolution, self.origin)

    def recentre(self, x: float, y: float) -> bool:
        """
        Roll the window so that its centre cell holds (x, y); cells that leave are forgotten.

        :return: True when an occupied cell left the window
        """
        half = self.cells // 2
        corner = (int(math.floor(x / self.resolution)) - half,
                  int(math.floor(y / self.resolution)) - half)
        if self.corner is None:
            self.corner = corner
            return False
        dx, dy = corner[0] - self.corner[0], corner[1] - self.corner[1]
        if dx == 0 and dy == 0:
            return False
        n = self.cells
        new = np.full_like(self.evidence, UNKNOWN)
        # new[row, col] = old[row + dy, col + dx] where both lie in the window
        r0, r1 = max(0, -dy), min(n, n - dy)
        c0, c1 = max(0, -dx), min(n, n - dx)
        if r0 < r1 and c0 < c1:
            new[r0:r1, c0:c1] = self.evidence[r0 + dy:r1 + dy, c0 + dx:c1 + dx]
        lost = int((self.evidence > 0).sum()) != int((new > 0).sum())
        self.evidence, self.corner = new, corner
        if lost:
            self.version += 1
        return lost

    def _cells(self, xs: Any, ys: Any) -> Tuple[Any, Any, Any]:
        """Return (rows, cols, inside) of map points."""
        cx, cy = self.corner or (0, 0)
        cols = np.floor(xs / self.resolution).astype(np.int64) - cx
        rows = np.floor(ys / self.resolution).astype(np.int64) - cy
        inside = (cols >= 0) & (cols < self.cells) & (rows >= 0) & (rows < self.cells)
        return rows, cols, inside

    # --- the scan -------------------------------------------------------------------------

    def integrate(self, scan: Scan, sensor: Pose, centre: Tuple[float, float],
                  target: Optional[Tuple[float, float]] = None) -> ScanResult:
        """
        Clear and mark the cells of one scan taken from the sensor's map pose.

        :param scan: the checked scan
        :param sensor: the sensor's pose in the map frame at the scan's time
        :param centre: where the window is centred (the chaser)
        :param target: the target's sensed position (its hits are not marked), or None
        """
        before_version = self.version
        self.recentre(centre[0], centre[1])
        r = scan.ranges
        with np.errstate(invalid='ignore'):
            hit = np.isfinite(r) & (r >= scan.range_min) & (r < scan.range_max)
            none = (r == math.inf) | (r == scan.range_max)
        invalid = ~(hit | none)
        angles = scan.angles + sensor[2]
        ux, uy = np.cos(angles), np.sin(angles)
        # how far each beam clears: half a cell short of its hit, or the clearing range
        reach = np.zeros_like(r)
        reach[hit] = np.minimum(r[hit] - 0.5 * self.resolution, self.clear_range)
        reach[none] = min(self.clear_range, scan.range_max)
        reach = np.maximum(reach, 0.0)
        old_occupied = self.evidence > 0
        self._clear(sensor, ux, uy, reach)
        # mark the hits
        marked = hit & (r <= self.mark_range)
        rm = np.where(hit, r + HIT_DEPTH, 0.0)   # into what was hit: a hit on a cell edge
        hx = sensor[0] + rm * ux
        hy = sensor[1] + rm * uy
        excluded = np.zeros_like(hit)
        if target is not None and self.target_radius > 0.0:
            excluded = marked & (np.hypot(hx - target[0], hy - target[1]) <= self.target_radius)
            marked &= ~excluded
        rows, cols, inside = self._cells(np.where(marked, hx, 0.0), np.where(marked, hy, 0.0))
        take = marked & inside
        rows, cols = rows[take], cols[take]
        ev = self.evidence[rows, cols]          # repeated cells: once per scan
        self.evidence[rows, cols] = np.minimum(np.maximum(ev, 0) + HIT_EVIDENCE, MAX_EVIDENCE)
        changed = not np.array_equal(old_occupied, self.evidence > 0)
        if changed:
            self.version += 1
        return ScanResult(int(take.sum()), int(excluded.sum()),
                          int((hit & ~excluded).sum() - take.sum()), int(none.sum()),
                          int(invalid.sum()), self.version != before_version)

    def _clear(self, sensor: Pose, ux: Any, uy: Any, reach: Any) -> None:
        step = self.resolution / _SAMPLES_PER_CELL
        beams = np.nonzero(reach > 0.0)[0]
        if not beams.size:
            return
        reach = reach[beams]
        # from half a step out: the sensor's own point may lie on the edge of a wall's cell;
        # each beam's samples up to its reach, and the reach itself: a beam x sample table,
        # the samples past a beam's reach clamped to it (the same points again)
        # in float32 cell units from the window's corner (within the window they are exact
        # to 1e-6 of a cell; clearing is sampled anyway, and marking stays in float64)
        m = int(np.ceil(reach.max() / step - 0.5)) + 1
        f32 = np.float32
        t = np.minimum((np.arange(m, dtype=f32) + f32(0.5)) * f32(1.0 / _SAMPLES_PER_CELL),
                       (reach / self.resolution).astype(f32)[:, None])
        cx, cy = self.corner or (0, 0)
        x0, y0 = f32(sensor[0] / self.resolution - cx), f32(sensor[1] / self.resolution - cy)
        cols = np.floor(x0 + ux[beams, None].astype(f32) * t).astype(np.int32)
        rows = np.floor(y0 + uy[beams, None].astype(f32) * t).astype(np.int32)
        n = self.cells
        inside = (cols >= 0) & (cols < n) & (rows >= 0) & (rows < n)
        crossed = np.zeros(n * n, dtype=bool)   # each cell once per scan
        crossed[rows[inside] * n + cols[inside]] = True
        crossed = crossed.reshape(n, n)
        ev = self.evidence[crossed]
        self.evidence[crossed] = np.where(ev > 0, ev - 1, FREE)

    def polygons(self, tolerance: float = 0.0) -> GridPolygons:
        """Return the occupied cells as exact polygons, as docs/design.md section 12.2 has them."""
        return grid_polygons(self.grid(), threshold=OCCUPIED, unknown_is_obstacle=False,
                             tolerance=tolerance, name='local grid')


def ray_cast(polygons: Sequence[Any], sensor: Pose, angles: Any, range_max: float) -> Any:
    """
    Return the range of each beam to the nearest polygon boundary, +inf without a hit.

    The simulated scanner of ``chase sim --lidar`` and the tests: exact, by shapely
    intersections of each beam's segment with the polygons' boundaries (raw polygons, no
    inflation). A beam that starts inside a polygon has range 0.

    :param polygons: shapely polygons (the obstacles as they are)
    :param sensor: the sensor's map pose
    :param angles: beam angles in the sensor frame, rad
    :param range_max: beams are this long, m
    """
    angles = np.asarray(angles, dtype=float) + sensor[2]
    out = np.full(angles.shape, math.inf)
    if not len(polygons):
        return out
    x0, y0 = sensor[0], sensor[1]
    ends = np.column_stack([x0 + range_max * np.cos(angles), y0 + range_max * np.sin(angles)])
    starts = np.broadcast_to([x0, y0], ends.shape)
    beams = shapely.linestrings(np.stack([starts, ends], axis=1))
    union = shapely.union_all(list(polygons))
    shapely.prepare(union)
    origin = shapely.points(x0, y0)
    if shapely.contains(union, origin):
        return np.zeros(angles.shape)
    edges = shapely.boundary(union)
    cand = np.nonzero(shapely.intersects(beams, edges))[0]
    if cand.size:
        d = shapely.distance(origin, shapely.intersection(beams[cand], edges))
        out[cand] = np.where(np.isfinite(d) & (d <= range_max), d, math.inf)
    return out
