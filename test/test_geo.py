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

"""The map frame on the Earth (core/geo.py): accuracy against geodesics, round trips, errors."""

import math

from chase_planner.core.geo import covariance_in_map, DISTANCE_ERROR_WARN, LocalFrame
import numpy as np
import pyproj
import pytest

GEOD = pyproj.Geod(ellps='WGS84')
#: datums at 0, 45 and 70 degrees latitude
DATUMS = [(0.0, 0.0), (45.0, 7.5), (70.0, -150.0)]
RADIUS = 10_000.0


def points_around(lat, lon, n, seed):
    """Return n random (lon, lat) within RADIUS of the datum (by geodesic distance)."""
    rng = np.random.default_rng(seed)
    az = rng.uniform(-180.0, 180.0, n)
    d = RADIUS * np.sqrt(rng.uniform(0.0, 1.0, n))
    lons, lats, _ = GEOD.fwd(np.full(n, lon), np.full(n, lat), az, d)
    return np.asarray(lons), np.asarray(lats)


@pytest.mark.parametrize('lat, lon', DATUMS)
def test_map_distances_are_geodesic_to_a_centimetre(lat, lon):
    """Any two points within 10 km: map-frame distance = geodesic distance within 1 cm."""
    frame = LocalFrame(lat, lon)
    lons, lats = points_around(lat, lon, 400, seed=int(lat))
    x, y = frame.to_map(lons, lats)
    a, b = slice(0, 200), slice(200, 400)
    _, _, geodesic = GEOD.inv(lons[a], lats[a], lons[b], lats[b])
    planar = np.hypot(x[a] - x[b], y[a] - y[b])
    worst = float(np.max(np.abs(planar - geodesic)))
    assert worst <= 0.01
    # the pairs span up to 20 km: the bound distance_error gives holds for them
    assert worst <= frame.distance_error(RADIUS) + 1e-6
    # from the datum, distance and azimuth are the geodesic's (aeqd): the point is where the
    # geodesic puts it, to a centimetre
    az, _, dist = GEOD.inv(np.full(400, lon), np.full(400, lat), lons, lats)
    ex = dist * np.sin(np.radians(az))
    ny = dist * np.cos(np.radians(az))
    assert float(np.max(np.hypot(x - ex, y - ny))) <= 0.01


@pytest.mark.parametrize('lat, lon', DATUMS)
def test_round_trip_within_a_millimetre(lat, lon):
    frame = LocalFrame(lat, lon)
    lons, lats = points_around(lat, lon, 300, seed=7)
    x, y = frame.to_map(lons, lats)
    lon2, lat2 = frame.to_lonlat(x, y)
    _, _, d = GEOD.inv(lons, lats, lon2, lat2)
    assert float(np.max(d)) <= 1e-3
    # scalars go the same way as arrays
    p = frame.point(lons[0], lats[0])
    assert p == pytest.approx((x[0], y[0]), abs=1e-9)
    assert frame.lonlat(p) == pytest.approx((lons[0], lats[0]), abs=1e-9)


def test_the_datum_is_the_origin_x_east_y_north():
    frame = LocalFrame(45.0, 7.5)
    assert frame.point(7.5, 45.0) == pytest.approx((0.0, 0.0), abs=1e-9)
    east = frame.point(*GEOD.fwd(7.5, 45.0, 90.0, 1000.0)[:2])
    north = frame.point(*GEOD.fwd(7.5, 45.0, 0.0, 1000.0)[:2])
    assert east == pytest.approx((1000.0, 0.0), abs=1e-6)
    assert north == pytest.approx((0.0, 1000.0), abs=1e-6)


def test_distance_error_grows_with_the_map_and_comes_from_the_scale_factor():
    frame = LocalFrame(45.0, 7.5)
    small, big, huge = (frame.distance_error(r) for r in (1e3, 1e4, 1e6))
    assert 0.0 < small < big < huge
    assert big <= 0.01 < DISTANCE_ERROR_WARN < huge
    # the scale error of aeqd away from its centre is about (d / R)^2 / 6
    r = 6.371e6
    assert frame.scale_error(1e5) == pytest.approx((1e5 / r) ** 2 / 6.0, rel=0.05)
    assert frame.distance_error(0.0) == 0.0


@pytest.mark.parametrize('lat, lon', [(91.0, 0.0), (0.0, 180.5), (math.nan, 0.0),
                                      (0.0, math.inf)])
def test_a_bad_datum_is_refused(lat, lon):
    with pytest.raises(ValueError, match='datum'):
        LocalFrame(lat, lon)


def test_covariance_into_map_axes():
    """An East-North covariance keeps its size; on the datum's meridian it is unchanged."""
    frame = LocalFrame(60.0, 10.0)
    iso = covariance_in_map(frame, 10.1, 60.02, (4.0, 0.0, 0.0, 4.0))
    assert iso == pytest.approx((4.0, 0.0, 0.0, 4.0), abs=1e-4)
    same = covariance_in_map(frame, 10.0, 60.05, (4.0, 0.5, 0.5, 1.0))
    assert same == pytest.approx((4.0, 0.5, 0.5, 1.0), abs=1e-5)
    # east of the datum at 60 degrees grid north turns from true north (meridian convergence)
    turned = covariance_in_map(frame, 10.15, 60.0, (4.0, 0.0, 0.0, 1.0))
    assert abs(turned[1]) > 1e-3 and turned[1] == turned[2]
    assert turned[0] + turned[3] == pytest.approx(5.0, abs=1e-4)
