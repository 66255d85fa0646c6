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
A constant-velocity Kalman filter over the sensed target (docs/design.md section 13).

The state is (x, y, vx, vy) in the map frame, metres and m/s; the motion model is white
acceleration noise of spectral density ``process_noise ** 2`` (the continuous Wiener
velocity model), the measurement the position with a 2x2 covariance: a fix's own covariance
where one is given (a NavSatFix converted to the map frame), else ``measurement_noise ** 2``
times the identity. A measurement whose squared Mahalanobis distance from the prediction
exceeds ``gate`` (a chi-square threshold with 2 degrees of freedom) is refused and counted;
after :data:`REINIT_AFTER` refusals in a row the track starts again at the measurement (the
target really went elsewhere). Between measurements the estimate coasts: predicted forward,
its covariance growing, until it is older than the timeout.

Everything is a pure function of a frozen :class:`Estimate` and the time passed in; the
:class:`Tracker` only holds the latest one. Small numpy, no filter library: filterpy is not
installed and has not been maintained since 2018, a 4-state filter is a few lines, and the
gating, re-initialisation and coasting rules are ours.
"""

from dataclasses import dataclass, replace
import logging
import math
from typing import Optional, Sequence, Tuple

from chase_planner.core.geometry import Point
import numpy as np

__all__ = ['Estimate', 'predict', 'REINIT_AFTER', 'start', 'Tracker', 'update']

_LOG = logging.getLogger(__name__)

#: refused measurements in a row after which the track starts again at the measurement
REINIT_AFTER = 3
#: standard deviation of the velocity of a new track, m/s (nothing is known about it yet)
INITIAL_SPEED_SIGMA = 10.0

Matrix = Tuple[Tuple[float, ...], ...]
_H = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])


def _tup(m: np.ndarray) -> Matrix:
    return tuple(map(tuple, np.atleast_2d(m).tolist()))


@dataclass(frozen=True)
class Estimate:
    """
    The filter's state at one time.

    :param time: the time the state is for, s (any clock, as long as it is one clock).
    :param mean: (x, y, vx, vy), m and m/s.
    :param cov: its 4x4 covariance.
    :param last_update: the time of the last accepted measurement, s.
    :param updates: measurements accepted.
    :param gated: measurements refused by the gate (in total).
    :param refused_in_row: refused in a row since the last accepted one.
    """

    time: float
    mean: Tuple[float, float, float, float]
    cov: Matrix
    last_update: float
    updates: int = 1
    gated: int = 0
    refused_in_row: int = 0

    @property
    def position(self) -> Point:
        """Return the estimated position."""
        return (self.mean[0], self.mean[1])

    @property
    def velocity(self) -> Point:
        """Return the estimated velocity, m/s."""
        return (self.mean[2], self.mean[3])

    @property
    def position_cov(self) -> Matrix:
        """Return the 2x2 covariance of the position."""
        return (self.cov[0][:2], self.cov[1][:2])

    @property
    def velocity_cov(self) -> Matrix:
        """Return the 2x2 covariance of the velocity."""
        return (self.cov[2][2:], self.cov[3][2:])

    def predicted(self, dt: float) -> Point:
        """Return the position the constant-velocity model gives ``dt`` seconds on."""
        return (self.mean[0] + self.mean[2] * dt, self.mean[1] + self.mean[3] * dt)


def _noise(measurement_noise: float, covariance: Optional[Sequence[Sequence[float]]]
           ) -> np.ndarray:
    if covariance is None:
        return np.eye(2) * measurement_noise ** 2
    r = np.asarray(covariance, dtype=float)
    if r.shape != (2, 2) or not np.all(np.isfinite(r)):
        raise ValueError(f'a measurement covariance must be a finite 2x2 matrix, got {r!r}')
    r = 0.5 * (r + r.T)
    if np.linalg.eigvalsh(r)[0] <= 0.0:
        raise ValueError('a measurement covariance must be positive definite')
    return r


def start(z: Point, time: float, measurement_noise: float,
          covariance: Optional[Sequence[Sequence[float]]] = None, gated: int = 0,
          updates: int = 1) -> Estimate:
    """
    Return a new track at measurement ``z``: velocity zero with a large uncertainty.

    :param z: the measured position, m.
    :param time: its time, s.
    :param measurement_noise: standard deviation of a position, m (used without a covariance).
    :param covariance: the measurement's own 2x2 covariance, m^2, or None.
    """
    p = np.zeros((4, 4))
    p[:2, :2] = _noise(measurement_noise, covariance)
    p[2, 2] = p[3, 3] = INITIAL_SPEED_SIGMA ** 2
    return Estimate(float(time), (float(z[0]), float(z[1]), 0.0, 0.0), _tup(p), float(time),
                    updates=updates, gated=gated)


def predict(est: Estimate, time: float, process_noise: float) -> Estimate:
    """
    Return the estimate predicted to ``time`` (never backwards: an earlier time changes nothing).

    :param process_noise: standard deviation of the white acceleration, m/s^2 per sqrt(s).
    """
    dt = float(time) - est.time
    if not dt > 0.0:
        return est
    f = np.eye(4)
    f[0, 2] = f[1, 3] = dt
    q = process_noise ** 2
    a, b, c = q * dt ** 3 / 3.0, q * dt ** 2 / 2.0, q * dt
    qm = np.array([[a, 0.0, b, 0.0], [0.0, a, 0.0, b], [b, 0.0, c, 0.0], [0.0, b, 0.0, c]])
    x0, y0, vx, vy = est.mean
    p = f @ np.array(est.cov) @ f.T + qm
    return replace(est, time=float(time), mean=(x0 + vx * dt, y0 + vy * dt, vx, vy),
                   cov=_tup(p))


def innovation(est: Estimate, z: Point, r: np.ndarray) -> Tuple[np.ndarray, np.ndarray, float]:
    """Return the innovation, its covariance and its squared Mahalanobis distance."""
    y = np.asarray(z, dtype=float) - np.asarray(est.mean[:2])
    s = _H @ np.asarray(est.cov) @ _H.T + r
    return y, s, float(y @ np.linalg.solve(s, y))


def update(est: Estimate, z: Point, time: float, measurement_noise: float, process_noise: float,
           gate: float, covariance: Optional[Sequence[Sequence[float]]] = None
           ) -> Tuple[Estimate, bool]:
    """
    Return the estimate after measurement ``z`` at ``time`` and whether it was accepted.

    The estimate is first predicted to ``time``. A measurement beyond the gate is refused and
    counted (the prediction is returned); the :data:`REINIT_AFTER`-th refusal in a row starts
    the track again at it.

    :param gate: largest squared Mahalanobis distance accepted (chi-square, 2 dof).
    """
    est = predict(est, time, process_noise)
    r = _noise(measurement_noise, covariance)
    y, s, d2 = innovation(est, z, r)
    if not d2 <= gate:
        refused = est.refused_in_row + 1
        if refused >= REINIT_AFTER:
            _LOG.info('target track restarted after %d refused measurements', refused)
            return start(z, time, measurement_noise, covariance, est.gated + 1,
                         est.updates + 1), True
        return replace(est, gated=est.gated + 1, refused_in_row=refused), False
    p = np.asarray(est.cov)
    k = p @ _H.T @ np.linalg.inv(s)
    x = np.asarray(est.mean) + k @ y
    a = np.eye(4) - k @ _H
    p = a @ p @ a.T + k @ r @ k.T                     # Joseph form: stays symmetric, PSD
    return replace(est, mean=tuple(x.tolist()), cov=_tup(0.5 * (p + p.T)),
                   last_update=float(time), updates=est.updates + 1, refused_in_row=0), True


class Tracker:
    """
    The latest :class:`Estimate` of one target, fed with measurements, asked at tick times.

    :param measurement_noise: standard deviation of a position without its own covariance, m.
    :param process_noise: standard deviation of the white acceleration, m/s^2 per sqrt(s).
    :param gate: chi-square threshold of the Mahalanobis gate (2 dof).
    :param timeout: an estimate whose last accepted measurement is older than this is gone, s.
    """

    def __init__(self, measurement_noise: float, process_noise: float, gate: float,
                 timeout: float = math.inf) -> None:
        self.measurement_noise = float(measurement_noise)
        self.process_noise = float(process_noise)
        self.gate = float(gate)
        self.timeout = float(timeout)
        self.state: Optional[Estimate] = None
        self._gated_before = 0

    @property
    def gated(self) -> int:
        """Return the measurements refused by the gate since the tracker was made."""
        return self._gated_before + (self.state.gated if self.state is not None else 0)

    def configure(self, measurement_noise: float, process_noise: float, gate: float,
                  timeout: Optional[float] = None) -> None:
        """Change the noise and gate (the track is kept)."""
        self.measurement_noise = float(measurement_noise)
        self.process_noise = float(process_noise)
        self.gate = float(gate)
        if timeout is not None:
            self.timeout = float(timeout)

    def observe(self, z: Point, time: float,
                covariance: Optional[Sequence[Sequence[float]]] = None) -> bool:
        """
        Feed one measurement; return False when the gate refused it.

        A measurement older than the state is ignored (returns False, not counted); a track
        older than the timeout starts again.
        """
        s = self.state
        if s is not None and time < s.time:
            return False
        if s is None or time - s.last_update > self.timeout:
            if s is not None:
                self._gated_before += s.gated
            self.state = start(z, time, self.measurement_noise, covariance)
            return True
        self.state, ok = update(s, z, time, self.measurement_noise, self.process_noise,
                                self.gate, covariance)
        return ok

    def at(self, time: float) -> Optional[Estimate]:
        """Return the estimate coasted to ``time``, or None (no track, or older than timeout)."""
        s = self.state
        if s is None or time - s.last_update > self.timeout:
            return None
        return predict(s, time, self.process_noise)

    def reset(self) -> None:
        """Forget the track (the count of refused measurements is kept)."""
        if self.state is not None:
            self._gated_before += self.state.gated
        self.state = None
