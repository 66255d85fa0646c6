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
Recorded tracks as targets (docs/design.md section 19): a track in the map frame, replayed.

:class:`Track` holds the fixes of one recorded track, times in seconds from its first fix and
positions in the map frame (metres); the readers of ``chase_planner.io.tracks`` make one from
a file, a geographic one through the datum machinery of section 11 (:func:`track_from_lonlat`).
:class:`TrackMotion` replays it in time: each step advances the track's clock by the tick's
period times ``time_scale`` and puts the target at the linear interpolation between the two
fixes around that time (exactly at a fix's position at its time). At the end the target holds
the last fix (``end`` = ``hold``) or starts again at the first (``loop``).

A recorded target goes where it went: a fix inside an obstacle (a ferry in its slip, a map
older than the track) is replayed as it is, and the planner treats such a target as any
target inside an obstacle (docs/design.md rule 4b). :class:`TrackMotion` counts the ticks it
spent inside an obstacle (``inside_ticks``); :func:`fixes_inside` counts a track's fixes
inside a world's obstacles.
"""

from dataclasses import dataclass
import logging
import math
from typing import Optional, Sequence

from chase_planner.core.geometry import MAX_COORDINATE, Point
from chase_planner.core.target import Motion
from chase_planner.core.world import World
import numpy as np

__all__ = ['END_MODES', 'fixes_inside', 'Track', 'track_from_lonlat', 'TrackMotion']

_LOG = logging.getLogger(__name__)

#: what the target does after the last fix: stay there, or replay the track from its start
END_MODES = ('hold', 'loop')


@dataclass(frozen=True, eq=False)
class Track:
    """
    One recorded track in the map frame.

    :param times: seconds from the first fix (``times[0]`` is 0), strictly increasing
    :param xy: (n, 2) map-frame positions of the fixes, metres
    :param source: where it came from (a file name), for messages
    :param epoch: the first fix's time, seconds since 1970-01-01 UTC (NaN: not known)
    :raises ValueError: fewer than 2 fixes, times not finite or not increasing, positions not
        finite or outside the working range (one line naming the first bad fix)
    """

    times: np.ndarray
    xy: np.ndarray
    source: str = 'track'
    epoch: float = math.nan

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float).reshape(-1)
        xy = np.asarray(self.xy, dtype=float).reshape(-1, 2)
        if len(t) != len(xy):
            raise ValueError(f'{self.source}: {len(t)} times but {len(xy)} positions')
        if len(t) < 2:
            raise ValueError(f'{self.source}: a track needs at least 2 fixes with a time and '
                             f'a position, got {len(t)}')
        bad = np.nonzero(~np.isfinite(t))[0]
        if len(bad):
            raise ValueError(f'{self.source}: fix {bad[0]} has no finite time ({t[bad[0]]})')
        bad = np.nonzero(~np.isfinite(xy).all(axis=1))[0]
        if len(bad):
            raise ValueError(f'{self.source}: fix {bad[0]} has no finite position '
                             f'({xy[bad[0]].tolist()})')
        bad = np.nonzero(np.abs(xy).max(axis=1) > MAX_COORDINATE)[0]
        if len(bad):
            raise ValueError(f'{self.source}: fix {bad[0]} at {xy[bad[0]].tolist()} is outside '
                             f'the working range |x|, |y| <= {MAX_COORDINATE:g} m')
        t = t - t[0]
        back = np.nonzero(np.diff(t) <= 0.0)[0]
        if len(back):
            k = int(back[0]) + 1
            raise ValueError(f'{self.source}: times must increase, but fix {k} (at {t[k]:.3f} s '
                             f'from the first) is not after fix {k - 1} (at {t[k - 1]:.3f} s)')
        t.setflags(write=False)
        xy.setflags(write=False)
        object.__setattr__(self, 'times', t)
        object.__setattr__(self, 'xy', xy)

    def __len__(self) -> int:
        """Return the number of fixes."""
        return len(self.times)

    @property
    def duration(self) -> float:
        """Return the time from the first fix to the last, s."""
        return float(self.times[-1])

    def position_at(self, t: float, end: str = 'hold') -> Point:
        """
        Return the position at ``t`` seconds after the first fix.

        Linear between the fixes around ``t``, exact at a fix. Before the first fix: the first;
        after the last: the last (``hold``) or ``t`` modulo the duration (``loop``).
        """
        if end == 'loop' and t > self.duration:
            t = math.fmod(t, self.duration)
        x = float(np.interp(t, self.times, self.xy[:, 0]))
        y = float(np.interp(t, self.times, self.xy[:, 1]))
        return (x, y)

    def speeds(self) -> np.ndarray:
        """Return the speed of each leg between fixes, m/s."""
        d = np.hypot(*np.diff(self.xy, axis=0).T)
        return d / np.diff(self.times)

    def median_speed(self, moving: float = 0.0) -> float:
        """Return the median leg speed, m/s, of the legs faster than ``moving`` (all: 0)."""
        s = self.speeds()
        s = s[s > moving] if moving > 0.0 else s
        return float(np.median(s)) if len(s) else 0.0

    def length(self) -> float:
        """Return the length of the polyline through the fixes, m."""
        return float(np.hypot(*np.diff(self.xy, axis=0).T).sum())


def track_from_lonlat(times: Sequence[float], lon: Sequence[float], lat: Sequence[float],
                      frame, source: str = 'track', epoch: float = math.nan) -> Track:
    """
    Return a geographic track projected into the map frame ``frame`` (a ``LocalFrame``).

    :raises ValueError: a longitude or latitude that is no position (non-finite, or beyond
        +-180 / +-90 degrees), naming the first such fix; the rules of :class:`Track`
    """
    lon = np.asarray(lon, dtype=float)
    lat = np.asarray(lat, dtype=float)
    bad = np.nonzero(~(np.isfinite(lon) & np.isfinite(lat) & (np.abs(lon) <= 180.0)
                       & (np.abs(lat) <= 90.0)))[0]
    if len(bad):
        k = int(bad[0])
        raise ValueError(f'{source}: fix {k} is no longitude/latitude (longitude {lon[k]!r}, '
                         f'latitude {lat[k]!r}; a geographic track is in WGS84 degrees)')
    x, y = frame.to_map(lon, lat)
    return Track(np.asarray(times, dtype=float), np.column_stack([x, y]), source, epoch)


def fixes_inside(track: Track, world: World) -> int:
    """Return how many of the track's fixes lie inside an obstacle of ``world``."""
    if world.empty:
        return 0
    return sum(world.obstacle_at((float(x), float(y))) is not None for x, y in track.xy)


class TrackMotion(Motion):
    """
    Replay a recorded track: each step advances the track's clock by ``dt`` * ``time_scale``.

    The target starts at the track's position at ``start_offset`` seconds. It is not kept out
    of obstacles (it goes where the recording went); ``inside_ticks`` counts the steps that
    ended inside an obstacle of the current world.

    :param track: the track, in the map frame
    :param dt: seconds of one step (1 / the emulator's rate, the tick period of ``chase sim``)
    :param time_scale: track seconds per second (10: ten times faster than recorded)
    :param start_offset: the track time of the start, s (>= 0; beyond the end it holds, or
        wraps with ``loop``)
    :param end: ``hold`` or ``loop`` (:data:`END_MODES`)
    :param world: the obstacles, only counted
    :raises ValueError: a non-positive ``dt`` or ``time_scale``, a negative offset, an unknown
        ``end``
    """

    def __init__(self, track: Track, dt: float, time_scale: float = 1.0,
                 start_offset: float = 0.0, end: str = 'hold',
                 world: Optional[World] = None) -> None:
        for name, v in (('dt', dt), ('time_scale', time_scale)):
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f'{name} must be finite and > 0, got {v!r}')
        if not (math.isfinite(start_offset) and start_offset >= 0.0):
            raise ValueError(f'start_offset must be finite and >= 0, got {start_offset!r}')
        if end not in END_MODES:
            raise ValueError(f'end must be one of {", ".join(END_MODES)}, got {end!r}')
        self.track = track
        self.dt = float(dt)
        self.time_scale = float(time_scale)
        self.start_offset = float(start_offset)
        self.end = end
        #: steps taken, and those that ended inside an obstacle
        self.steps = 0
        self.inside_ticks = 0
        #: the track time of the current position, s (before wrapping by ``loop``); ``dt``
        #: may change between steps (a node's new rate)
        self.time = self.start_offset
        super().__init__(track.position_at(self.start_offset, end), world, None)

    @property
    def finished(self) -> bool:
        """Return True once a holding track has reached its last fix."""
        return self.end == 'hold' and self.time >= self.track.duration

    def step(self) -> Point:
        """Advance the clock by one step and move to the track's position then."""
        self.steps += 1
        self.time += self.dt * self.time_scale
        self._position = self.track.position_at(self.time, self.end)
        if not self.world.empty and self.world.obstacle_at(self._position) is not None:
            self.inside_ticks += 1
        return self._position
