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

"""Points, tolerances and the few vector helpers the core shares."""

import math
from typing import Iterable, Sequence, Tuple

__all__ = ['as_point', 'dist', 'drop_polyline', 'EPS', 'is_finite_point', 'Point',
           'polyline_length', 'step_towards', 'truncate_polyline']

#: A point in the map frame, metres.
Point = Tuple[float, float]

#: Geometric tolerance, metres. A point is *inside* an obstacle only when it lies deeper than
#: ``EPS`` in its interior, so positions interpolated on a boundary count as on it.
EPS = 1e-9


def dist(a: Sequence[float], b: Sequence[float]) -> float:
    """Return the Euclidean distance between two points."""
    return math.hypot(b[0] - a[0], b[1] - a[1])


def is_finite_point(p: object) -> bool:
    """Return True when ``p`` is a pair of finite numbers."""
    try:
        x, y = p  # type: ignore[misc]
        return math.isfinite(float(x)) and math.isfinite(float(y))
    except (TypeError, ValueError):
        return False


def as_point(p: Sequence[float]) -> Point:
    """Return ``p`` as a tuple of two Python floats."""
    return (float(p[0]), float(p[1]))


def polyline_length(points: Iterable[Sequence[float]]) -> float:
    """Return the length of a polyline given by its vertices."""
    total = 0.0
    prev = None
    for p in points:
        if prev is not None:
            total += dist(prev, p)
        prev = p
    return total


def step_towards(c: Point, t: Point, h: float) -> Point:
    """
    Return NEXT POINT, the point ``h`` from ``c`` towards ``t`` (paper eqs. 3-6).

    With r = |C - T|, eqs. 5-6 divide C -> T internally in the ratio h : (r - h); when
    ``r <= h`` the target itself is reached.

    :param c: LAST_POINT, the chaser position.
    :param t: DESTINATION, the sensed target.
    :param h: chaser step per tick.
    """
    r = dist(c, t)
    if r <= h:
        return t
    m, n = h, r - h
    return ((m * t[0] + n * c[0]) / (m + n), (m * t[1] + n * c[1]) / (m + n))


def truncate_polyline(points: Sequence[Point], length: float) -> Tuple[Point, ...]:
    """Return the first ``length`` metres of a polyline (its start included)."""
    out = [points[0]]
    left = length
    for a, b in zip(points, points[1:]):
        seg = dist(a, b)
        if seg <= left:
            if seg > 0.0:
                out.append(b)
            left -= seg
            continue
        if left > 0.0:
            f = left / seg
            out.append((a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])))
        break
    return tuple(out)


def drop_polyline(points: Sequence[Point], length: float) -> Tuple[Point, ...]:
    """Return what is left of a polyline after its first ``length`` metres."""
    left = length
    for i, (a, b) in enumerate(zip(points, points[1:])):
        seg = dist(a, b)
        if seg < left:
            left -= seg
            continue
        f = left / seg if seg > 0.0 else 1.0
        start = (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]))
        return (start,) + tuple(points[i + 1:])
    return (points[-1],)
