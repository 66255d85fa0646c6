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
The laser scanner input of the planner: ``scan`` into the local grid (docs/design.md section 21).

:class:`ScanInput` checks a ``sensor_msgs/LaserScan`` (:meth:`chase_planner.core.scan.Scan.of`,
the frame, the stamp's age), places it with the chaser pose nearest its stamp (a short history
the node fills from odometry or its ticks) and the ``scan_mount`` (:meth:`ScanInput.place`),
and integrates it into the :class:`~chase_planner.core.scan.LocalGrid`
(:meth:`ScanInput.integrate`, which keeps the grid after it: :attr:`ScanInput.snapshot`).
:meth:`ScanInput.take` does both; ``chase replay`` feeds recorded scans through it too. A
dropped scan raises :class:`BadScan` with the kind its counter is named by:
``rejected_scan_<kind>``.
"""

from array import array
import bisect
from dataclasses import dataclass
import math
from typing import Any, List, Optional, Sequence, Tuple

from chase_planner.core.grid import Grid
from chase_planner.core.scan import compose, LocalGrid, Pose, Scan, ScanError, ScanResult
from nav_msgs.msg import OccupancyGrid

__all__ = ['BadScan', 'grid_msg', 'KINDS', 'Placed', 'ScanInput', 'Snapshot']

#: the kinds of dropped scans (the counters rejected_scan_<kind>)
KINDS = ('size', 'increment', 'nonfinite', 'range', 'frame', 'old', 'future', 'no_pose',
         'error')
#: chaser poses kept for placing scans
HISTORY = 200
#: a pose this much older than the newest means the clock went back, s
CLOCK_JUMP = 1.0
#: a scan this close to the newest pose is of its time (stamps rounded to ns and back), s
SAME_TIME = 1e-6


class BadScan(ValueError):
    """A scan dropped; ``kind`` names its counter."""

    def __init__(self, kind: str, text: str) -> None:
        super().__init__(text)
        self.kind = kind


@dataclass(frozen=True)
class Placed:
    """
    A checked scan placed in the map frame, to be integrated.

    :param scan: the checked scan
    :param sensor: the sensor's map pose at the scan's stamp
    :param centre: where the local grid is centred (the chaser)
    :param target: the target's sensed position then (its hits are not marked), or None
    :param stamp: the scan's header stamp (the grid published after it carries it)
    """

    scan: Scan
    sensor: Pose
    centre: Tuple[float, float]
    target: Optional[Tuple[float, float]]
    stamp: Any


@dataclass(frozen=True)
class Snapshot:
    """
    The local grid after a scan, for ``chase/local_grid``.

    :param grid: a copy of the grid's cells (-1, 0, 100)
    :param stamp: the stamp of the scan it is the grid after
    :param count: the scans integrated so far
    """

    grid: Grid
    stamp: Any
    count: int


class ScanInput:
    """
    Scans to the local grid, each placed with the chaser pose nearest its stamp.

    :param params: the planner's parameters (the ``scan_*`` ones are used)
    """

    def __init__(self, params) -> None:
        p = params
        self.mount = tuple(p.scan_mount)
        self.frame = p.scan_frame
        self.tolerance = p.scan_pose_tolerance
        self.max_age = p.scan_max_age
        self.grid = LocalGrid(p.scan_window, p.scan_resolution, p.scan_mark_range,
                              p.scan_clear_range, p.scan_target_radius)
        self._poses: List[Tuple[float, float, float, float]] = []
        #: a scan newer than every pose, held for the pose due within the tolerance
        self._held: Optional[Tuple[Scan, float, Optional[Sequence[float]], Any]] = None
        self.scans = 0                  # scans integrated
        self.updates = 0                # of them, those that changed the occupied cells
        self.last: Optional[ScanResult] = None
        self.snapshot: Optional[Snapshot] = None

    def add_pose(self, t: float, x: float, y: float, yaw: float) -> None:
        """Record the chaser's map pose at time ``t`` (s), kept in time order."""
        poses = self._poses
        if poses and t < poses[-1][0] - CLOCK_JUMP:
            poses.clear()             # the clock went back (a bag restarted): start again
        bisect.insort(poses, (t, x, y, yaw))
        if len(poses) > HISTORY:
            del poses[0]

    def pose_at(self, t: float) -> Optional[Tuple[float, float, float, float]]:
        """
        Return the chaser's pose at ``t``: interpolated between the recorded poses around it.

        Between two recorded poses, each within the tolerance of ``t``, the pose is
        interpolated (linearly, the yaw the short way round), as tf2 interpolates a
        transform: odometry comes at depth 1 and one dropped message would otherwise place a
        scan a whole odometry period off (docs/design.md section 27). Else the recorded pose
        nearest ``t`` if within the tolerance, else None.
        """
        poses = self._poses
        i = bisect.bisect_left(poses, (t, -math.inf, -math.inf, -math.inf))
        if 0 < i < len(poses):
            a, b = poses[i - 1], poses[i]
            if t - a[0] <= self.tolerance and b[0] - t <= self.tolerance and b[0] > a[0]:
                f = (t - a[0]) / (b[0] - a[0])
                turn = math.atan2(math.sin(b[3] - a[3]), math.cos(b[3] - a[3]))
                return (t, a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2]), a[3] + f * turn)
        best = min(poses, key=lambda q: abs(q[0] - t), default=None)
        if best is None or abs(best[0] - t) > self.tolerance:
            return None
        return best

    def take(self, msg, now: float, target: Optional[Sequence[float]]) -> Optional[ScanResult]:
        """
        Check a LaserScan and integrate it (:meth:`place`, then :meth:`integrate`), or hold it.

        A scan stamped after every pose so far, by at most ``scan_pose_tolerance``, is held
        (None is returned) until a pose at or after its stamp comes (:meth:`take_held`); a
        newer scan that comes first replaces it, and the held one is dropped as ``no_pose``.

        :param msg: the ``sensor_msgs/LaserScan``
        :param now: the node clock, s
        :param target: the target's sensed position, or None
        :raises BadScan: the scan is dropped (nothing changed)
        """
        placed = self.place(msg, now, target)
        return None if placed is None else self.integrate(placed)

    def place(self, msg, now: float, target: Optional[Sequence[float]]) -> Optional[Placed]:
        """
        Check a LaserScan and place it with the chaser pose at its stamp, or hold it (None).

        :param msg: the ``sensor_msgs/LaserScan``
        :param now: the node clock, s
        :param target: the target's sensed position, or None
        :raises BadScan: the scan is dropped
        """
        if self.frame and msg.header.frame_id != self.frame:
            raise BadScan('frame', f'scan in frame {msg.header.frame_id!r}, not scan_frame '
                          f'{self.frame!r}: dropped')
        # as the node clock gives a pose's time (Time.nanoseconds * 1e-9): the same float
        stamp = (msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec) * 1e-9
        age = now - stamp
        if age > self.max_age:
            raise BadScan('old', f'scan stamped {age:.3f} s ago (more than scan_max_age '
                          f'{self.max_age:g} s): dropped')
        if -age > self.max_age:
            raise BadScan('future', f'scan stamped {-age:.3f} s in the future (more than '
                          f'scan_max_age {self.max_age:g} s): dropped')
        try:
            scan = Scan.of(msg.ranges, msg.angle_min, msg.angle_max, msg.angle_increment,
                           msg.range_min, msg.range_max, msg.intensities)
        except ScanError as exc:
            raise BadScan(exc.kind, f'{exc}: scan dropped') from None
        newest = self._poses[-1][0] if self._poses else None
        if newest is not None and newest + SAME_TIME < stamp <= newest + self.tolerance:
            # its pose is due (odometry of the scan's time often comes just after the scan,
            # section 27): hold it, as tf2's message filter holds a scan for its transform
            dropped, self._held = self._held, (scan, stamp, target, msg.header.stamp)
            if dropped is not None:
                raise BadScan('no_pose', f'a newer scan came before a pose for the scan '
                                         f'stamped {dropped[1]:.3f}: dropped')
            return None
        return self._place(scan, stamp, target, msg.header.stamp)

    @property
    def held_stamp(self) -> Optional[float]:
        """Return the stamp (s) of the scan held for its pose, or None."""
        return None if self._held is None else self._held[1]

    def take_held(self) -> Optional[ScanResult]:
        """
        Integrate the held scan once a pose at or after its stamp has come (call after a pose).

        :returns: its result, or None (no scan held, or its pose has not come yet)
        :raises BadScan: the held scan is dropped (no pose within the tolerance)
        """
        if self._held is None or not self._poses or self._poses[-1][0] < self._held[1]:
            return None
        (scan, stamp, target, header), self._held = self._held, None
        return self.integrate(self._place(scan, stamp, target, header))

    def _place(self, scan: Scan, stamp: float, target: Optional[Sequence[float]],
               header: Any) -> Placed:
        pose = self.pose_at(stamp)
        if pose is None:
            raise BadScan('no_pose', f'no chaser pose within scan_pose_tolerance '
                          f'{self.tolerance:g} s of the scan stamped {stamp:.3f}: dropped')
        _, x, y, yaw = pose
        return Placed(scan, compose((x, y, yaw), self.mount), (x, y),
                      None if target is None else (float(target[0]), float(target[1])),
                      header)

    def integrate(self, placed: Placed) -> ScanResult:
        """Integrate a placed scan into the local grid; keep the grid after it (``snapshot``)."""
        result = self.grid.integrate(placed.scan, placed.sensor, placed.centre, placed.target)
        self.scans += 1
        self.updates += int(result.changed)
        self.last = result
        self.snapshot = Snapshot(self.grid.grid(), placed.stamp, self.scans)
        return result


def grid_msg(grid: Grid, frame_id: str, stamp) -> OccupancyGrid:
    """
    Return a local grid as a ``nav_msgs/OccupancyGrid`` (100: seen obstacle, 0, -1).

    :param grid: the cells (a :class:`~chase_planner.core.grid.Grid`, e.g. a snapshot's)
    :param frame_id: the map frame
    :param stamp: the header stamp (the planner's: that of the newest scan in the grid)
    """
    msg = OccupancyGrid()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.info.map_load_time = stamp
    msg.info.resolution = float(grid.resolution)
    msg.info.width, msg.info.height = grid.width, grid.height
    x0, y0, _ = grid.origin
    msg.info.origin.position.x = float(x0)
    msg.info.origin.position.y = float(y0)
    msg.info.origin.orientation.w = 1.0
    data = array('b')
    data.frombytes(grid.data.tobytes())
    msg.data = data
    return msg
