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
Readers of recorded tracks (docs/design.md section 19): GPX, CSV, GeoJSON and rosbag2 bags.

:func:`load_track` reads one file into a :class:`RecordedTrack` (times and either longitudes
and latitudes or map-frame metres); :meth:`RecordedTrack.in_frame` turns it into the core's
:class:`~chase_planner.core.track.Track`, a geographic one projected about a datum by the
machinery of section 11. Any file that is no usable track raises :class:`TrackError`, one
line that names the file and what is wrong.

* GPX (``.gpx``, gpxpy): every point of every track segment, in file order; each needs a time.
* CSV (``.csv``, ``.txt``): the columns are found by name, case-insensitively: a time
  (:data:`TIME_COLUMNS`, ISO 8601 or seconds) and a latitude and a longitude
  (:data:`LAT_COLUMNS`, :data:`LON_COLUMNS`: Movebank's ``location-lat`` / ``location-long``,
  Marine Cadastre AIS's ``LAT`` / ``LON``), else ``x`` and ``y`` in metres of the map frame.
  A row with an empty time or position cell is skipped (Movebank exports hold rows of other
  sensors), and so is a row Movebank marks ``visible`` = false (an outlier); a file holding
  more than one animal or vessel (:data:`ID_COLUMNS`) must be cut first.
* GeoJSON (``.geojson``, ``.json``): a LineString (a Feature, or the one LineString feature of
  a FeatureCollection) with a ``times`` member (ISO 8601 or seconds, one per vertex) in the
  feature's properties, the feature or the geometry (``coordTimes`` too). With a ``crs``
  member the coordinates are of that CRS (CRS84 or EPSG:4326: longitude, latitude); without
  one they are metres of the map frame, as the maps' (section 11).
* a rosbag2 bag (a directory or a ``.mcap`` file, rosbags): ``target/fix`` (NavSatFix; fixes
  the planner would drop, section 11, are skipped), else ``target/pose`` (metres); times from
  the header stamps (the log time where a stamp is zero).
"""

import csv
from dataclasses import dataclass
from datetime import datetime, timezone
import json
import math
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

from chase_planner.core.geo import check_fix, FixError, LocalFrame
from chase_planner.core.track import Track, track_from_lonlat, TrackMotion
from chase_planner.core.world import World
from chase_planner.errors import UsageError
import numpy as np

__all__ = ['ID_COLUMNS', 'LAT_COLUMNS', 'load_track', 'LON_COLUMNS', 'RecordedTrack',
           'TIME_COLUMNS', 'TrackError', 'track_motions']

#: the CSV columns a time may be in, in the order tried (lower case)
TIME_COLUMNS = ('timestamp', 'basedatetime', 'time', 'datetime', 'date_time', 'utc', 't')
#: the CSV columns of a latitude and of a longitude (Movebank, Marine Cadastre AIS, others)
LAT_COLUMNS = ('location-lat', 'lat', 'latitude')
LON_COLUMNS = ('location-long', 'lon', 'long', 'longitude', 'lng')
#: the CSV columns of a metric track's coordinates, map frame
XY_COLUMNS = (('x',), ('y',))
#: columns that name the animal or vessel of a row: one track is one of them
ID_COLUMNS = ('individual-local-identifier', 'mmsi')
#: the bag topics a track is read from, in the order tried
BAG_TOPICS = ('/target/fix', '/target/pose')


class TrackError(UsageError, ValueError):
    """A file that is no usable track: one line naming the file."""


@dataclass(frozen=True, eq=False)
class RecordedTrack:
    """
    A track as a file holds it: times and positions, geographic or metric.

    :param source: the file
    :param times: seconds (since 1970-01-01 UTC for absolute times), one per fix
    :param a: longitudes (geographic) or x, metres
    :param b: latitudes (geographic) or y, metres
    :param geographic: the positions are WGS84 longitude and latitude, degrees
    :param epoch: the first fix's time since 1970-01-01 UTC (NaN: relative times)
    :param skipped: rows or messages left out (no time or position, an outlier, a bad fix)
    :param kind: the format read (``gpx``, ``csv``, ``geojson``, ``bag``)
    """

    source: str
    times: np.ndarray
    a: np.ndarray
    b: np.ndarray
    geographic: bool
    epoch: float = math.nan
    skipped: int = 0
    kind: str = ''

    def __len__(self) -> int:
        """Return the number of fixes."""
        return len(self.times)

    def centre_frame(self) -> Optional[LocalFrame]:
        """Return the frame about the centre of a geographic track's lon/lat box (else None)."""
        if not self.geographic:
            return None
        return LocalFrame(0.5 * (float(np.min(self.b)) + float(np.max(self.b))),
                          0.5 * (float(np.min(self.a)) + float(np.max(self.a))))

    def in_frame(self, frame: Optional[LocalFrame]) -> Track:
        """
        Return the track in the map frame: a geographic one projected about ``frame``.

        Without a frame a geographic track is projected about the centre of its box
        (:meth:`centre_frame`); a metric track is taken as it is (``frame`` is not used).

        :raises TrackError: the rules of :class:`~chase_planner.core.track.Track`
        """
        try:
            if self.geographic:
                return track_from_lonlat(self.times, self.a, self.b,
                                         frame or self.centre_frame(), self.source, self.epoch)
            return Track(self.times, np.column_stack([self.a, self.b]), self.source,
                         self.epoch)
        except ValueError as exc:
            raise TrackError(str(exc)) from None


def _epoch(text: str, where: str) -> float:
    """Return the seconds since 1970 of an ISO 8601 time (naive: UTC)."""
    s = text.strip()
    if s.endswith(('Z', 'z')):
        s = s[:-1] + '+00:00'
    try:
        t = datetime.fromisoformat(s)
    except ValueError:
        raise TrackError(f'{where}: {text!r} is no time (ISO 8601, e.g. 2020-06-30T00:00:06, '
                         'or seconds)') from None
    if t.tzinfo is None:
        t = t.replace(tzinfo=timezone.utc)
    return t.timestamp()


def _times(values: Sequence[Any], where: str) -> Tuple[np.ndarray, float]:
    """Return times in seconds (all numbers, or all ISO 8601) and the epoch of the first."""
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        t = np.asarray(values, dtype=float)
        return t, math.nan
    try:
        float(values[0])
    except (TypeError, ValueError, IndexError):
        pass
    else:                                  # seconds, as the first time is
        numeric = []
        for k, v in enumerate(values):
            try:
                numeric.append(float(v))
            except (TypeError, ValueError):
                raise TrackError(f'{where}, time {k}: {v!r} is no time (seconds, as the '
                                 'first time is)') from None
        return np.asarray(numeric, dtype=float), math.nan
    t = np.asarray([_epoch(str(v), f'{where}, time {k}') for k, v in enumerate(values)])
    return t, float(t[0]) if len(t) else math.nan


def _number(text: str, where: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise TrackError(f'{where}: {text!r} is not a number') from None
    if not math.isfinite(v):
        raise TrackError(f'{where}: {text!r} is not a finite number')
    return v


def _column(names: Dict[str, str], wanted: Sequence[str]) -> Optional[str]:
    for w in wanted:
        if w in names:
            return names[w]
    return None


def _read_csv(path: Path) -> RecordedTrack:
    src = str(path)
    try:
        with open(path, newline='', encoding='utf-8-sig') as f:
            rows = list(csv.reader(f))
    except UnicodeDecodeError as exc:
        raise TrackError(f'{src}: not a UTF-8 text file ({exc.reason})') from None
    if not rows or not any(c.strip() for c in rows[0]):
        raise TrackError(f'{src}: empty file: a CSV track needs a header row naming a time '
                         f'column ({"/".join(TIME_COLUMNS)}) and latitude/longitude columns')
    header = [c.strip() for c in rows[0]]
    names = {h.lower(): h for h in header}
    tcol = _column(names, TIME_COLUMNS)
    lat, lon = _column(names, LAT_COLUMNS), _column(names, LON_COLUMNS)
    geographic = lat is not None and lon is not None
    if not geographic:
        lon, lat = _column(names, XY_COLUMNS[0]), _column(names, XY_COLUMNS[1])
    if tcol is None or lat is None or lon is None:
        raise TrackError(
            f'{src}: no {"time" if tcol is None else "position"} column: looked for a time in '
            f'{"/".join(TIME_COLUMNS)} and a latitude in {"/".join(LAT_COLUMNS)} with a '
            f'longitude in {"/".join(LON_COLUMNS)} (or x and y, metres), case-insensitively; '
            f'the header has {", ".join(header)}')
    idx = {h: i for i, h in enumerate(header)}
    visible = idx.get(names.get('visible', ''))
    ids = [(names[c], idx[names[c]]) for c in ID_COLUMNS if c in names]
    seen: Dict[str, set] = {c: set() for c, _ in ids}
    times: List[str] = []
    xs: List[float] = []
    ys: List[float] = []
    skipped = 0
    for line, row in enumerate(rows[1:], 2):
        if not any(c.strip() for c in row):
            continue
        cells = [row[idx[c]].strip() if idx[c] < len(row) else '' for c in (tcol, lon, lat)]
        if not all(cells) or (visible is not None and visible < len(row)
                              and row[visible].strip().lower() == 'false'):
            skipped += 1
            continue
        for c, i in ids:
            if i < len(row) and row[i].strip():
                seen[c].add(row[i].strip())
        times.append(cells[0])
        xs.append(_number(cells[1], f'{src} line {line}, column {lon}'))
        ys.append(_number(cells[2], f'{src} line {line}, column {lat}'))
    for c, values in seen.items():
        if len(values) > 1:
            some = ', '.join(sorted(values)[:3])
            raise TrackError(f'{src}: holds {len(values)} tracks (column {c}: {some}, ...); '
                             f'cut the rows of one into a file of its own')
    if not times:
        raise TrackError(f'{src}: no row with a time and a position (an empty track)')
    t, epoch = _times(times, src)
    return RecordedTrack(src, t, np.asarray(xs), np.asarray(ys), geographic, epoch, skipped,
                         'csv')


def _read_gpx(path: Path) -> RecordedTrack:
    import gpxpy
    import gpxpy.gpx
    src = str(path)
    try:
        doc = gpxpy.parse(path.read_text(encoding='utf-8'))
    except (gpxpy.gpx.GPXException, ValueError) as exc:
        raise TrackError(f'{src}: not a GPX file ({" ".join(str(exc).split())[:160]})') from None
    points = [p for trk in doc.tracks for seg in trk.segments for p in seg.points]
    if not points:
        raise TrackError(f'{src}: no track points (<trkpt>): an empty track')
    for k, p in enumerate(points):
        if p.time is None:
            raise TrackError(f'{src}: track point {k} has no <time>: a track to replay needs '
                             'the time of every point')
    t = np.asarray([(p.time if p.time.tzinfo else p.time.replace(tzinfo=timezone.utc))
                    .timestamp() for p in points])
    return RecordedTrack(src, t, np.asarray([p.longitude for p in points], dtype=float),
                         np.asarray([p.latitude for p in points], dtype=float), True,
                         float(t[0]), 0, 'gpx')


def _line_feature(obj: Any, src: str) -> Dict[str, Any]:
    if isinstance(obj, dict) and obj.get('type') == 'FeatureCollection':
        lines = [f for f in obj.get('features') or [] if isinstance(f, dict)
                 and isinstance(f.get('geometry'), dict)
                 and f['geometry'].get('type') == 'LineString']
        if len(lines) != 1:
            raise TrackError(f'{src}: a GeoJSON track is one LineString feature; this '
                             f'collection has {len(lines)}')
        return lines[0]
    if isinstance(obj, dict) and obj.get('type') == 'Feature':
        return obj
    if isinstance(obj, dict) and obj.get('type') == 'LineString':
        return {'type': 'Feature', 'geometry': obj, 'properties': {}}
    raise TrackError(f'{src}: not a GeoJSON Feature, FeatureCollection or LineString')


def _read_geojson(path: Path) -> RecordedTrack:
    from chase_planner.errors import MapError
    from chase_planner.io.geo_maps import _to_lonlat, check_crs, crs_member
    src = str(path)
    try:
        obj = json.loads(path.read_text(encoding='utf-8'))
    except (ValueError, UnicodeDecodeError) as exc:
        raise TrackError(f'{src}: not JSON ({" ".join(str(exc).split())[:160]})') from None
    feature = _line_feature(obj, src)
    geom = feature.get('geometry')
    if not isinstance(geom, dict) or geom.get('type') != 'LineString':
        raise TrackError(f'{src}: the feature is no LineString')
    coords = geom.get('coordinates')
    props = feature.get('properties') or {}
    times = None
    for holder in (props, feature, geom):
        for key in ('times', 'coordTimes'):
            if isinstance(holder, dict) and isinstance(holder.get(key), list):
                times = holder[key]
                break
        if times is not None:
            break
    if times is None:
        raise TrackError(f'{src}: the LineString has no times member (a list of ISO 8601 '
                         'times or seconds, one per vertex, in its properties)')
    if not isinstance(coords, list) or not coords:
        raise TrackError(f'{src}: the LineString has no coordinates: an empty track')
    if len(times) != len(coords):
        raise TrackError(f'{src}: {len(coords)} vertices but {len(times)} times')
    try:
        xy = np.asarray([[float(c[0]), float(c[1])] for c in coords], dtype=float)
    except (TypeError, ValueError, IndexError):
        raise TrackError(f'{src}: a vertex is not [x, y] numbers') from None
    bad = np.nonzero(~np.isfinite(xy).all(axis=1))[0]
    if len(bad):
        raise TrackError(f'{src}: vertex {bad[0]} is not finite ({xy[bad[0]].tolist()})')
    t, epoch = _times(times, src)
    try:
        name = crs_member(obj, src) or crs_member(feature, src)
        if name is None:
            return RecordedTrack(src, t, xy[:, 0], xy[:, 1], False, epoch, 0, 'geojson')
        check_crs(name, f'{src}: crs')
        to = _to_lonlat(name)[0]
    except MapError as exc:
        raise TrackError(str(exc)) from None
    lon, lat = (xy[:, 0], xy[:, 1]) if to is None else to.transform(xy[:, 0], xy[:, 1])
    return RecordedTrack(src, t, np.asarray(lon), np.asarray(lat), True, epoch, 0, 'geojson')


def _stamp(header: Any, log_time: int) -> float:
    s = header.stamp.sec + 1e-9 * header.stamp.nanosec
    return s if s > 0.0 else 1e-9 * log_time


def _read_bag(path: Path) -> RecordedTrack:
    from chase_planner.io.bag import bag_topics, read_messages
    src = str(path)
    topics = bag_topics(path)
    topic = next((t for t in BAG_TOPICS if t in topics), None)
    if topic is None:
        raise TrackError(f'{src}: the bag has neither {" nor ".join(BAG_TOPICS)} (it has '
                         f'{", ".join(sorted(topics)) or "no topics"})')
    times: List[float] = []
    a: List[float] = []
    b: List[float] = []
    skipped = 0
    for m in read_messages(path, [topic]):
        msg = m.decode()
        if topic.endswith('fix'):
            try:
                check_fix(int(msg.status.status), msg.latitude, msg.longitude)
            except FixError:
                skipped += 1
                continue
            a.append(float(msg.longitude))
            b.append(float(msg.latitude))
        else:
            a.append(float(msg.pose.position.x))
            b.append(float(msg.pose.position.y))
        times.append(_stamp(msg.header, m.timestamp))
    if not times:
        raise TrackError(f'{src}: {topic} holds no usable message: an empty track')
    t = np.asarray(times)
    return RecordedTrack(src, t, np.asarray(a), np.asarray(b), topic.endswith('fix'),
                         float(t[0]), skipped, 'bag')


def load_track(path: 'str | Path') -> RecordedTrack:
    """
    Read a recorded track (GPX, CSV, GeoJSON, or a rosbag2 bag) by its file name's suffix.

    :raises TrackError: the file cannot be read or is no usable track (one line)
    """
    p = Path(path)
    if not p.exists():
        raise TrackError(f'{p}: no such track file')
    suffix = p.suffix.lower()
    try:
        if p.is_dir() or suffix == '.mcap':
            return _read_bag(p)
        if suffix == '.gpx':
            return _read_gpx(p)
        if suffix in ('.csv', '.txt'):
            return _read_csv(p)
        if suffix in ('.geojson', '.json'):
            return _read_geojson(p)
    except OSError as exc:
        raise TrackError(f'{p}: cannot read it ({exc.strerror or exc})') from None
    except UsageError as exc:
        if isinstance(exc, TrackError):
            raise
        raise TrackError(str(exc)) from None
    raise TrackError(f'{p}: unknown track format {suffix or "(no suffix)"}: use .gpx, .csv, '
                     '.geojson or a rosbag2 bag (a directory or .mcap)')


def track_motions(path: 'str | Path', frame: Optional[LocalFrame], dt: float,
                  time_scale: float = 1.0, start_offset: float = 0.0, end: str = 'hold',
                  world: Optional[World] = None, count: int = 1
                  ) -> Tuple[List[TrackMotion], Optional[LocalFrame], RecordedTrack]:
    """
    Return ``count`` replays of the track in ``path``, the frame they are in, and the file's track.

    A geographic track is projected about ``frame``, else about the centre of its box (the
    frame returned); a metric one is taken as it is. Replay j starts ``j / count`` of the
    track's duration after ``start_offset`` (a fleet's targets spread along one track).

    :raises TrackError: the file, or a parameter of the replay (one line)
    """
    rec = load_track(path)
    used = frame if frame is not None or not rec.geographic else rec.centre_frame()
    track = rec.in_frame(used)
    try:
        motions = [TrackMotion(track, dt, time_scale,
                               start_offset + j * track.duration / max(count, 1), end, world)
                   for j in range(count)]
    except ValueError as exc:
        raise TrackError(f'{path}: {exc}') from None
    return motions, used, rec
