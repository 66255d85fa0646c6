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

"""Points, tolerances, the working range and the few vector helpers the core shares."""

import math
from numbers import Real
import reprlib
from typing import Iterable, Sequence, Tuple

import numpy as np

__all__ = ['as_point', 'check_coordinates', 'checked_point', 'dist', 'drop_polyline', 'EPS',
           'is_finite_point', 'MAX_COORDINATE', 'Point', 'polyline_length', 'shown',
           'step_towards', 'TINY', 'truncate_polyline']

#: A point in the map frame, metres.
Point = Tuple[float, float]

#: Geometric tolerance, metres. A point is *inside* an obstacle only when it lies deeper than
#: ``EPS`` in its interior, so positions interpolated on a boundary count as on it.
EPS = 1e-9

#: The working range, metres: the core takes points and obstacle vertices with
#: |x|, |y| <= MAX_COORDINATE only (docs/design.md section 3.1). Within it a double resolves
#: better than EPS / 8 (1.2e-10 m at 1e6 m), so a position on a boundary never reads as inside;
#: beyond it, and for 1e308 where distances overflow, the guarantees could not hold.
MAX_COORDINATE = 1e6

#: Coordinates smaller than this, metres, are taken as zero (GEOS overlays go wrong on
#: subnormal ones); obstacles are checked again after that (docs/design.md section 6).
TINY = 1e-100

_SHOWN = reprlib.Repr()
_SHOWN.maxstring = 40
_SHOWN.maxother = 40
_SHOWN.maxlist = _SHOWN.maxtuple = 4


def shown(value: object) -> str:
    """Return a short repr of ``value`` for an error message (at most about 60 characters)."""
    try:
        text = _SHOWN.repr(value)
    except Exception:  # noqa: B902  (a repr that fails must not hide the real error)
        text = f'<{type(value).__name__}>'
    return text if len(text) <= 60 else text[:57] + '...'


def _coordinates(p: object) -> Tuple[object, object]:
    """Return the two coordinates of a list, tuple or 1-d numpy array of length 2, else raise."""
    if isinstance(p, np.ndarray):
        if p.shape != (2,) or p.dtype.kind not in 'iuf':
            raise TypeError
        return p[0], p[1]
    if not isinstance(p, (tuple, list)) or len(p) != 2:
        raise TypeError
    return p[0], p[1]


def checked_point(p: object, what: str = 'point') -> Point:
    """
    Return ``p`` as a Point after checking it: two finite real numbers in the working range.

    A point is a list, tuple or 1-d numpy array of two real numbers (``numbers.Real``, numpy
    numbers included, booleans not). Anything else (a string, bytes, a range, a generator, a
    third coordinate) is refused rather than guessed at.

    :param p: the value to check
    :param what: what it is, for the message (``target``, ``chaser position``)
    :raises ValueError: one line naming ``what`` and why (at most about 200 characters)
    """
    try:
        x, y = _coordinates(p)
        if not all(isinstance(v, Real) and not isinstance(v, bool) for v in (x, y)):
            raise TypeError
    except TypeError:
        raise ValueError(f'{what} must be two real numbers [x, y], got {type(p).__name__} '
                         f'{shown(p)}') from None
    try:
        fx, fy = float(x), float(y)  # type: ignore[arg-type]
    except OverflowError:
        raise ValueError(f'{what} is outside the working range |x|, |y| <= '
                         f'{MAX_COORDINATE:g} m: {shown(p)}') from None
    if not (math.isfinite(fx) and math.isfinite(fy)):
        raise ValueError(f'{what} must be finite, got ({fx!r}, {fy!r})')
    if abs(fx) > MAX_COORDINATE or abs(fy) > MAX_COORDINATE:
        raise ValueError(f'{what} ({fx!r}, {fy!r}) is outside the working range |x|, |y| '
                         f'<= {MAX_COORDINATE:g} m')
    return (fx, fy)


def check_coordinates(xy: np.ndarray, what: str) -> None:
    """
    Raise ValueError unless every coordinate in ``xy`` is finite and within the working range.

    :param xy: coordinates, any shape
    :param what: what they belong to, for the message (``obstacle 3``)
    """
    xy = np.asarray(xy, dtype=float)
    if not np.isfinite(xy).all():
        raise ValueError(f'{what} has non-finite coordinates')
    if xy.size and float(np.abs(xy).max()) > MAX_COORDINATE:
        raise ValueError(f'{what} has a vertex outside the working range |x|, |y| <= '
                         f'{MAX_COORDINATE:g} m (largest |coordinate| '
                         f'{float(np.abs(xy).max()):.6g})')


def dist(a: Sequence[float], b: Sequence[float]) -> float:
    """Return the Euclidean distance between two points."""
    return math.hypot(b[0] - a[0], b[1] - a[1])


def is_finite_point(p: object) -> bool:
    """Return True when ``p`` is two finite real numbers (see :func:`checked_point`)."""
    try:
        x, y = _coordinates(p)
        return (all(isinstance(v, Real) and not isinstance(v, bool) for v in (x, y))
                and math.isfinite(float(x)) and math.isfinite(float(y)))  # type: ignore
    except (TypeError, OverflowError):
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
