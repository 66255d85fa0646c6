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
Geographic GeoJSON maps: which CRS a map is in, and its projection into the map frame.

A map's CRS is its ``crs`` member (the one QGIS and GDAL write: ``{"type": "name",
"properties": {"name": "urn:ogc:def:crs:OGC:1.3:CRS84"}}``, or any EPSG / OGC name), else the
``map_crs`` parameter (``--map-crs``) for a file without one, else none: the map is already in
the map frame, metres, as every map before (RFC 7946 files without a ``crs`` member
are lon/lat by that RFC, but so far such a file meant metres here: say ``map_crs: EPSG:4326``;
such a file that looks like longitude/latitude, :func:`lonlat_hint`, is warned about).
A map with a CRS is projected about the datum (:class:`~chase_planner.core.geo.LocalFrame`):
the given one, else the centre of the map's longitude/latitude box. Its scenario's positions
are in the map's own coordinates (lon, lat for a lon/lat map); its bounds become the box around
the projected edges of the given box.
"""

from dataclasses import dataclass
import logging
import math
import threading
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

from chase_planner.core.geo import DISTANCE_ERROR_WARN, LocalFrame, WGS84_LONLAT
from chase_planner.core.geometry import Point, shown
from chase_planner.errors import MapError
import numpy as np
import pyproj

_LOG = logging.getLogger(__name__)

__all__ = ['crs_member', 'GeoRef', 'georef', 'LONLAT_HINT_EXTENT', 'lonlat_hint',
           'project_document']

_LOCAL = threading.local()
#: points per edge when a box is projected
_EDGE_POINTS = 16
#: a crs-less map smaller than this across in x and in y (everything in it) may be lon/lat
LONLAT_HINT_EXTENT = 1.0


def _to_lonlat(crs_name: str) -> Optional[Any]:
    """Return this thread's transformer from ``crs_name`` to WGS84 lon/lat (None: identity)."""
    cache: Dict[str, Any] = getattr(_LOCAL, 'cache', None)
    if cache is None:
        cache = _LOCAL.cache = {}
    if crs_name not in cache:
        crs = pyproj.CRS.from_user_input(crs_name)
        lonlat = pyproj.CRS.from_user_input(WGS84_LONLAT)
        same = crs.is_geographic and crs.equals(lonlat, ignore_axis_order=True)
        cache[crs_name] = (None if same else pyproj.Transformer.from_crs(crs, lonlat,
                                                                         always_xy=True),
                           None if same else pyproj.Transformer.from_crs(lonlat, crs,
                                                                         always_xy=True))
    return cache[crs_name]


def check_crs(name: str, what: str) -> pyproj.CRS:
    """
    Return the CRS ``name`` names.

    :param name: an EPSG / OGC name, a URN, a PROJ string
    :param what: where the name comes from, for the message
    :raises MapError: pyproj does not know it, or it is neither geographic nor projected
    """
    try:
        crs = pyproj.CRS.from_user_input(name)
    except pyproj.exceptions.CRSError as exc:
        raise MapError(f'{what} {name!r} is not a CRS pyproj knows: '
                       f'{str(exc).splitlines()[0]}') from None
    if not (crs.is_geographic or crs.is_projected):
        raise MapError(f'{what} {name!r} is neither a geographic nor a projected 2D CRS')
    return crs


@dataclass(frozen=True)
class GeoRef:
    """
    A map's CRS and the map frame it is projected into.

    :param crs: the map's CRS as named in the file or the parameter
    :param frame: the map frame (datum)
    :param geographic: the map's coordinates are longitude, latitude (degrees)
    :param radius: the largest distance of a map vertex from the datum, metres
    :param distance_error: the largest error of a map-frame distance on the map, metres
    """

    crs: str
    frame: LocalFrame
    geographic: bool
    radius: float = 0.0
    distance_error: float = 0.0

    def lonlat_of(self, xs: Any, ys: Any) -> Tuple[Any, Any]:
        """Return WGS84 (lon, lat) of map coordinates in the map's own CRS."""
        t = _to_lonlat(self.crs)[0]
        return (xs, ys) if t is None else t.transform(xs, ys)

    def to_frame(self, xs: Any, ys: Any) -> Tuple[Any, Any]:
        """Return map-frame (x, y), metres, of coordinates in the map's own CRS."""
        return self.frame.to_map(*self.lonlat_of(xs, ys))

    def to_native(self, xs: Any, ys: Any) -> Tuple[Any, Any]:
        """Return the map's own coordinates of map-frame (x, y)."""
        lon, lat = self.frame.to_lonlat(xs, ys)
        t = _to_lonlat(self.crs)[1]
        return (lon, lat) if t is None else t.transform(lon, lat)

    def point(self, p: Sequence[float]) -> Point:
        """Return the map-frame point of one point in the map's own coordinates."""
        x, y = self.to_frame(float(p[0]), float(p[1]))
        return (float(x), float(y))


def crs_member(obj: Any, source: str) -> Optional[str]:
    """
    Return the CRS name of a GeoJSON ``crs`` member (the 2008 spec's named CRS), or None.

    :raises MapError: a ``crs`` member that is not a named CRS
    """
    if not isinstance(obj, Mapping) or 'crs' not in obj or obj['crs'] is None:
        return None
    c = obj['crs']
    name = (c.get('properties') or {}).get('name') if isinstance(c, Mapping) else None
    if not isinstance(c, Mapping) or c.get('type') != 'name' or not isinstance(name, str):
        raise MapError(f'{source}: crs must be {{"type": "name", "properties": {{"name": '
                       f'"EPSG:..."}}}}, got {shown(c)}')
    return name


def _features(obj: Any) -> List[Any]:
    feats = obj.get('features') if isinstance(obj, Mapping) else None
    return feats if isinstance(feats, list) else []


def _rings(obj: Any) -> List[Tuple[int, np.ndarray]]:
    """Return (feature index, ring as an n x 2 array) of every ring that is numeric."""
    out: List[Tuple[int, np.ndarray]] = []
    for i, f in enumerate(_features(obj)):
        geom = f.get('geometry') if isinstance(f, Mapping) else None
        if not isinstance(geom, Mapping):
            continue
        coords = geom.get('coordinates')
        polys = ([coords] if geom.get('type') == 'Polygon' else coords
                 if geom.get('type') == 'MultiPolygon' else [])
        for rings in polys if isinstance(polys, list) else ():
            for ring in rings if isinstance(rings, list) else ():
                a = _numeric(ring)
                if a is not None:
                    out.append((i, a))
    return out


def _numeric(ring: Any) -> Optional[np.ndarray]:
    if not isinstance(ring, list) or not ring:
        return None
    if not all(isinstance(p, list) and len(p) >= 2
               and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in p[:2])
               for p in ring):
        return None
    try:
        return np.array([[float(p[0]), float(p[1])] for p in ring], dtype=float)
    except OverflowError:
        return None


def _scenario_points(obj: Any) -> List[np.ndarray]:
    s = obj.get('scenario')
    out = []
    if isinstance(s, Mapping):
        for key in ('chaser', 'target'):
            a = _numeric([s.get(key)]) if isinstance(s.get(key), list) else None
            if a is not None:
                out.append(a)
    return out


def lonlat_hint(obj: Any, source: str) -> Optional[str]:
    """
    Return a one-line warning if a map without a CRS looks like longitude/latitude, else None.

    Such a map is in metres (the rule stays), but an RFC 7946 file from an open-data portal has
    no ``crs`` member and is in longitude/latitude. It looks so when every position in it (the
    obstacles' vertices, the scenario's chaser, target and bounds corners) is finite with x in
    [-180, 180] and y in [-90, 90], and all of them fit in a box less than
    :data:`LONLAT_HINT_EXTENT` (1) across in x and in y: a metric map of under a metre, scenario
    included, leaves no room for chaser steps, while a harbour or a town is a fraction of a
    degree across.

    :param obj: the parsed GeoJSON (without ``crs``)
    :param source: the file name, for the message
    """
    if not isinstance(obj, Mapping):
        return None
    parts = [a for _, a in _rings(obj)] + _scenario_points(obj)
    s = obj.get('scenario')
    b = s.get('bounds') if isinstance(s, Mapping) else None
    if isinstance(b, list) and len(b) == 4:
        corners = _numeric([b[:2], b[2:]])
        if corners is not None:
            parts.append(corners)
    if not parts:
        return None
    every = np.concatenate(parts)
    if not np.isfinite(every).all():
        return None
    lo, hi = every.min(axis=0), every.max(axis=0)
    size = hi - lo
    if not (lo[0] >= -180.0 and hi[0] <= 180.0 and lo[1] >= -90.0 and hi[1] <= 90.0
            and size[0] < LONLAT_HINT_EXTENT and size[1] < LONLAT_HINT_EXTENT):
        return None
    return (f'{source}: no crs member and no map_crs, so its coordinates are metres, but the '
            f'whole map is {size[0]:.3g} x {size[1]:.3g} units across within longitude/latitude '
            'range: if it is longitude/latitude (an RFC 7946 file, e.g. from an open-data '
            'portal), set map_crs: EPSG:4326 (chase sim --map-crs EPSG:4326)')


def georef(obj: Any, map_crs: str, frame: Optional[LocalFrame], source: str) -> Optional[GeoRef]:
    """
    Return the CRS and the map frame of a parsed map document, or None for a metric map.

    :param obj: the parsed GeoJSON
    :param map_crs: the CRS of a file without a ``crs`` member ('' : the map frame, metres)
    :param frame: the datum's frame, or None to take the centre of the map's lon/lat box
    :param source: the file name, for messages
    :raises MapError: an unknown CRS, coordinates out of the CRS's range
    """
    if not isinstance(obj, Mapping):
        return None                   # parse_map says what it is not
    name = crs_member(obj, source)
    what = f'{source}: crs'
    if name is None:
        name, what = map_crs, 'map_crs'
    if not name:
        hint = lonlat_hint(obj, source)
        if hint is not None:
            _LOG.warning('%s', hint)
        return None
    crs = check_crs(name, what)
    ref = GeoRef(name, frame or LocalFrame(0.0, 0.0), bool(crs.is_geographic))
    rings = _rings(obj)
    lonlat = [np.column_stack(ref.lonlat_of(a[:, 0], a[:, 1])) for _, a in rings]
    extra = [np.column_stack(ref.lonlat_of(a[:, 0], a[:, 1])) for a in _scenario_points(obj)]
    for (i, a), ll in zip(rings, lonlat):
        bad = ~(np.isfinite(ll).all(axis=1) & (np.abs(ll[:, 0]) <= 180.0)
                & (np.abs(ll[:, 1]) <= 90.0)) & np.isfinite(a).all(axis=1)
        if bad.any():
            k = int(np.argmax(bad))
            vertex = [float(v) for v in a[k]]
            raise MapError(f'{source}: feature {i}: vertex {shown(vertex)} is not a '
                           f'position of {name} (longitude in [-180, 180], latitude in '
                           '[-90, 90] once converted)')
    every = [ll[np.isfinite(ll).all(axis=1)] for ll in lonlat + extra]
    every = [a for a in every if len(a)]
    if frame is None:
        if not every:
            raise MapError(f'{source}: a map in {name} without any position gives no datum; '
                           'set datum_latitude and datum_longitude')
        allp = np.concatenate(every)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        ref = GeoRef(name, LocalFrame(float(0.5 * (lo[1] + hi[1])),
                                      float(0.5 * (lo[0] + hi[0]))), ref.geographic)
        _LOG.info('%s: datum not set; the centre of the map, latitude %.7f, longitude %.7f',
                  source, ref.frame.latitude, ref.frame.longitude)
    radius = 0.0
    for a in every:
        x, y = ref.frame.to_map(a[:, 0], a[:, 1])
        radius = max(radius, float(np.max(np.hypot(x, y))))
    err = ref.frame.distance_error(radius)
    if err > DISTANCE_ERROR_WARN:
        _LOG.warning('%s: the map reaches %.1f km from the datum; map-frame distances on it are '
                     'off by up to %.2f m (scale error %.1f ppm of the local frame)', source,
                     radius / 1e3, err, 1e6 * ref.frame.scale_error(radius))
    return GeoRef(ref.crs, ref.frame, ref.geographic, radius, err)


def _project_ring(ref: GeoRef, ring: Any) -> Any:
    a = _numeric(ring)
    if a is None:
        return ring
    ok = np.isfinite(a).all(axis=1)
    x, y = ref.to_frame(a[ok, 0], a[ok, 1])
    out = a.copy()
    out[ok, 0], out[ok, 1] = x, y
    return out.tolist()


def _project_box(ref: GeoRef, b: Any) -> Any:
    if not (isinstance(b, list) and len(b) == 4 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in b) and b[0] < b[2] and b[1] < b[3]):
        return b                      # parse_map names what is wrong with it
    t = np.linspace(0.0, 1.0, _EDGE_POINTS)
    xs = np.concatenate([b[0] + t * (b[2] - b[0]), np.full_like(t, b[2]),
                         b[2] - t * (b[2] - b[0]), np.full_like(t, b[0])])
    ys = np.concatenate([np.full_like(t, b[1]), b[1] + t * (b[3] - b[1]),
                         np.full_like(t, b[3]), b[3] - t * (b[3] - b[1])])
    x, y = ref.to_frame(xs, ys)
    return [float(np.min(x)), float(np.min(y)), float(np.max(x)), float(np.max(y))]


def project_document(obj: Mapping[str, Any], ref: GeoRef) -> Dict[str, Any]:
    """
    Return a copy of a map document with every coordinate in the map frame (metres).

    Rings that are not numeric are left as they are, for the loader to name what is wrong.
    """
    out = dict(obj)
    feats = []
    for f in _features(obj):
        geom = f.get('geometry') if isinstance(f, Mapping) else None
        if not isinstance(geom, Mapping):
            feats.append(f)
            continue
        coords = geom.get('coordinates')
        if geom.get('type') == 'Polygon' and isinstance(coords, list):
            coords = [_project_ring(ref, r) for r in coords]
        elif geom.get('type') == 'MultiPolygon' and isinstance(coords, list):
            coords = [[_project_ring(ref, r) for r in rings] if isinstance(rings, list)
                      else rings for rings in coords]
        feats.append({**f, 'geometry': {**geom, 'coordinates': coords}})
    out['features'] = feats if isinstance(obj.get('features'), list) else obj.get('features')
    s = obj.get('scenario')
    if isinstance(s, Mapping):
        s = dict(s)
        for key in ('chaser', 'target'):
            if _numeric([s.get(key)]) is not None:
                s[key] = list(ref.point(s[key]))
        if 'bounds' in s:
            s['bounds'] = _project_box(ref, s['bounds'])
        out['scenario'] = s
    return out
