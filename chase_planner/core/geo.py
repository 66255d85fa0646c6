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
The map frame on the Earth: a local metric frame about a datum (docs/design.md section 11).

The map frame is the East-North plane at the datum (REP-103/105: x east, y north, metres),
realised as the azimuthal equidistant projection of the WGS84 ellipsoid centred on the datum
(``+proj=aeqd``): distances and azimuths from the datum are exact and the scale error grows
as (d / R)^2 / 6, 0.4 ppm at 10 km. Every conversion goes through one pyproj
:class:`~pyproj.Transformer` pair per datum (built once, reused, one per thread since pyproj
transformers are not shared between threads); there is no hand-written trigonometry and no UTM.

:class:`LocalFrame` converts lon/lat <-> map metres (scalars or numpy arrays),
:meth:`LocalFrame.distance_error` tells the error a map of a given size implies (from the
projection's scale factors), :class:`SensedTarget` is a sensed position with its optional
2x2 East-North covariance in the map frame (m^2), the form a fix's covariance is kept in.
"""

from dataclasses import dataclass
import logging
import math
import threading
from typing import Any, Dict, Optional, Sequence, Tuple

from chase_planner.core.geometry import MAX_COORDINATE, Point
import numpy as np
import pyproj

_LOG = logging.getLogger(__name__)

__all__ = ['check_fix', 'covariance_in_map', 'DISTANCE_ERROR_WARN', 'fix_position', 'FixError',
           'frame_from_values', 'LocalFrame', 'lonlat_ok', 'SensedTarget', 'STATUS_FIX',
           'WGS84_LONLAT']

#: the CRS of GPS fixes and of RFC 7946 GeoJSON: WGS84 longitude, latitude (degrees)
WGS84_LONLAT = 'OGC:CRS84'
#: a map whose map-frame distances may be off by more than this is warned about, m
DISTANCE_ERROR_WARN = 0.1

#: sensor_msgs/NavSatStatus STATUS_FIX: a fix of a lower status is no position
STATUS_FIX = 0

_GEOD = pyproj.Geod(ellps='WGS84')
_LOCAL = threading.local()


def lonlat_ok(lon: float, lat: float) -> bool:
    """Return True for a finite longitude in [-180, 180] and latitude in [-90, 90] (degrees)."""
    return (math.isfinite(lon) and math.isfinite(lat) and -180.0 <= lon <= 180.0
            and -90.0 <= lat <= 90.0)


def _transformers(lat: float, lon: float) -> Tuple[Any, Any, Any]:
    """Return this thread's (forward, inverse, Proj) of the datum, built once."""
    cache: Dict[Tuple[float, float], Tuple[Any, Any, Any]] = getattr(_LOCAL, 'cache', None)
    if cache is None:
        cache = _LOCAL.cache = {}
    key = (lat, lon)
    found = cache.get(key)
    if found is None:
        crs = pyproj.CRS.from_proj4(LocalFrame.proj_string_of(lat, lon))
        found = (pyproj.Transformer.from_crs(WGS84_LONLAT, crs, always_xy=True),
                 pyproj.Transformer.from_crs(crs, WGS84_LONLAT, always_xy=True),
                 pyproj.Proj(crs))
        if len(cache) > 64:
            cache.clear()
        cache[key] = found
    return found


@dataclass(frozen=True)
class LocalFrame:
    """
    The map frame about a datum: x east, y north, metres (azimuthal equidistant, WGS84).

    :param latitude: datum latitude, degrees in [-90, 90]
    :param longitude: datum longitude, degrees in [-180, 180]
    :raises ValueError: a datum that is not finite or out of range
    """

    latitude: float
    longitude: float

    def __post_init__(self) -> None:
        lat, lon = float(self.latitude), float(self.longitude)
        if not lonlat_ok(lon, lat):
            raise ValueError(f'datum (latitude {self.latitude!r}, longitude '
                             f'{self.longitude!r}) must be finite with latitude in [-90, 90] '
                             'and longitude in [-180, 180] degrees')
        object.__setattr__(self, 'latitude', lat)
        object.__setattr__(self, 'longitude', lon)

    @staticmethod
    def proj_string_of(lat: float, lon: float) -> str:
        """Return the PROJ definition of the map frame about (lat, lon)."""
        return (f'+proj=aeqd +lat_0={lat!r} +lon_0={lon!r} +x_0=0 +y_0=0 +datum=WGS84 '
                '+units=m +no_defs +type=crs')

    @property
    def proj_string(self) -> str:
        """Return the PROJ definition of this map frame."""
        return self.proj_string_of(self.latitude, self.longitude)

    @property
    def crs(self) -> pyproj.CRS:
        """Return the map frame as a pyproj CRS."""
        return pyproj.CRS.from_proj4(self.proj_string)

    def to_map(self, lon: Any, lat: Any) -> Tuple[Any, Any]:
        """
        Return map-frame (x, y), metres, of longitudes and latitudes (scalars or arrays).

        :param lon: longitude(s), degrees
        :param lat: latitude(s), degrees
        """
        return _transformers(self.latitude, self.longitude)[0].transform(lon, lat)

    def to_lonlat(self, x: Any, y: Any) -> Tuple[Any, Any]:
        """
        Return (longitude, latitude), degrees, of map-frame positions (scalars or arrays).

        :param x: east, metres
        :param y: north, metres
        """
        return _transformers(self.latitude, self.longitude)[1].transform(x, y)

    def point(self, lon: float, lat: float) -> Point:
        """Return the map-frame point of one longitude, latitude."""
        x, y = self.to_map(float(lon), float(lat))
        return (float(x), float(y))

    def lonlat(self, point: Sequence[float]) -> Tuple[float, float]:
        """Return (longitude, latitude) of one map-frame point."""
        lon, lat = self.to_lonlat(float(point[0]), float(point[1]))
        return (float(lon), float(lat))

    def scale_error(self, distance: float) -> float:
        """
        Return the largest relative scale error of the map frame at ``distance`` from the datum.

        Taken from the projection's scale factors (pyproj ``Proj.get_factors``: meridional and
        parallel scale) at points ``distance`` away in the four cardinal directions (aeqd's
        error depends on the distance only, up to the ellipsoid's flattening).

        :param distance: metres from the datum (>= 0)
        """
        if distance <= 0.0:
            return 0.0
        lons, lats, _ = _GEOD.fwd(np.full(4, self.longitude), np.full(4, self.latitude),
                                  np.array([0.0, 90.0, 180.0, 270.0]),
                                  np.full(4, float(distance)))
        f = _transformers(self.latitude, self.longitude)[2].get_factors(lons, lats)
        h = np.abs(np.asarray(f.meridional_scale) - 1.0)
        k = np.abs(np.asarray(f.parallel_scale) - 1.0)
        return float(np.nanmax(np.concatenate([h, k])))

    def distance_error(self, radius: float) -> float:
        """
        Return how far off a map-frame distance may be within ``radius`` of the datum, metres.

        Two points within ``radius`` are at most 2 ``radius`` apart and the scale errs by at
        most :meth:`scale_error` (``radius``) along the way, so the error is at most their
        product.

        :param radius: the map's largest distance from the datum, metres
        """
        return 2.0 * radius * self.scale_error(radius)

    def en_basis(self, lon: float, lat: float) -> np.ndarray:
        """
        Return the 2x2 matrix whose columns are 1 m east and 1 m north at (lon, lat) in the map.

        Found by stepping 1 m along the geodesics (pyproj Geod) and projecting; it turns a
        local East-North vector or covariance into map-frame axes (meridian convergence and
        scale included).
        """
        lons, lats, _ = _GEOD.fwd([lon, lon, lon], [lat, lat, lat], [0.0, 90.0, 0.0],
                                  [0.0, 1.0, 1.0])
        x, y = self.to_map(np.asarray(lons), np.asarray(lats))
        return np.array([[x[1] - x[0], x[2] - x[0]], [y[1] - y[0], y[2] - y[0]]])


def covariance_in_map(frame: LocalFrame, lon: float, lat: float,
                      en: Sequence[float]) -> Tuple[float, float, float, float]:
    """
    Return a local East-North covariance at (lon, lat) in map-frame axes, row-major 2x2, m^2.

    :param frame: the map frame
    :param lon: where the covariance holds, degrees
    :param lat: where the covariance holds, degrees
    :param en: the East-North covariance, row-major 2x2 (m^2)
    """
    j = frame.en_basis(lon, lat)
    c = j @ np.asarray(en, dtype=float).reshape(2, 2) @ j.T
    c = 0.5 * (c + c.T)
    return (float(c[0, 0]), float(c[0, 1]), float(c[1, 0]), float(c[1, 1]))


@dataclass(frozen=True)
class SensedTarget:
    """
    A sensed target position in the map frame, with what is known of its uncertainty.

    :param position: map-frame (x, y), metres
    :param covariance: row-major 2x2 East-North covariance in the map frame, m^2, or None
        when unknown (a PoseStamped, a fix of COVARIANCE_TYPE_UNKNOWN)
    :param lonlat: (longitude, latitude) of a fix, degrees, or None
    """

    position: Point
    covariance: Optional[Tuple[float, float, float, float]] = None
    lonlat: Optional[Tuple[float, float]] = None


def frame_from_values(latitude: float, longitude: float) -> Optional[LocalFrame]:
    """
    Return the frame of the ``datum_latitude`` / ``datum_longitude`` parameters.

    NaN in either means unset (None: the datum comes from a geographic map or the first fix).

    :raises ValueError: a set datum out of range
    """
    if math.isnan(latitude) or math.isnan(longitude):
        return None
    return LocalFrame(latitude, longitude)


class FixError(ValueError):
    """
    A GPS fix that is no usable position; ``kind`` names the planner's counter.

    :param kind: ``no_fix`` (status below STATUS_FIX), ``nonfinite`` or ``range``
    :param message: one line for the log
    """

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


def check_fix(status: int, latitude: float, longitude: float, what: str = 'fix') -> None:
    """
    Raise :class:`FixError` unless a fix (its status, latitude, longitude) is a usable position.

    The one home of the rules the planner and ``chase replay`` drop fixes by.

    :param status: ``status.status`` of the fix
    :param latitude: degrees
    :param longitude: degrees
    :param what: what the fix is, for the message
    :raises FixError: kind ``no_fix`` (status below STATUS_FIX), ``nonfinite`` or ``range``
        (latitude beyond +-90 or longitude beyond +-180 degrees)
    """
    if status < STATUS_FIX:
        raise FixError('no_fix', f'{what} with status {status} (no fix) dropped')
    if not (math.isfinite(latitude) and math.isfinite(longitude)):
        raise FixError('nonfinite', f'{what} with a non-finite position dropped: latitude '
                       f'{latitude}, longitude {longitude}')
    if not lonlat_ok(longitude, latitude):
        raise FixError('range', f'{what} out of range dropped: latitude {latitude!r} '
                       f'(|lat| <= 90), longitude {longitude!r} (|lon| <= 180)')


def fix_position(frame: LocalFrame, status: int, latitude: float, longitude: float,
                 what: str = 'fix') -> Point:
    """
    Return the map-frame point of a checked fix (:func:`check_fix`).

    :param frame: the map frame
    :raises FixError: see :func:`check_fix`; also kind ``range`` for a fix so far from the
        datum that the map frame puts it outside the core's working range
    """
    check_fix(status, latitude, longitude, what)
    lat, lon = float(latitude), float(longitude)
    x, y = frame.point(lon, lat)
    if not (math.isfinite(x) and math.isfinite(y)) or max(abs(x), abs(y)) > MAX_COORDINATE:
        raise FixError('range', f'{what} at latitude {lat!r}, longitude {lon!r} dropped: in '
                       f'the map frame it is outside the working range |x|, |y| <= '
                       f'{MAX_COORDINATE:g} m')
    return (x, y)
