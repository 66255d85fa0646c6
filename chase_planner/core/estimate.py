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
target really went elsewhere), its velocity that of the last two refused measurements. Between
measurements the estimate coasts: predicted forward, its covariance growing, until it is older
than the timeout.

Model fit: each accepted measurement's normalised innovation squared (NIS, its squared
Mahalanobis distance) is kept for the last :data:`NIS_WINDOW` measurements. While the model
fits, the innovations are white and their NIS sum over n measurements is chi-square with 2n
degrees of freedom; :func:`fits` tests the sum against that distribution's
:data:`FIT_CONFIDENCE` quantile (the NIS consistency test of Bar-Shalom, Li and Kirubarajan,
Estimation with Applications to Tracking and Navigation, 2001). A jump of velocity (a
reversal) fails it within a few measurements; a sustained turn often does not, since the
process noise absorbs a little acceleration at every step. So :func:`fits` also tests the
prediction over :data:`FIT_SPAN`: the latest measurement against the state of at least
:data:`FIT_SPAN` s before, predicted to its time (covariance grown by the process noise), a
chi-square test with 2 degrees of freedom. A constant acceleration a moves the target a t^2 / 2
off the prediction while the model's own spread grows only as t^1.5, so over a second a
turning or reacting target fails it long before it fails the one-step test.

Everything is a pure function of a frozen :class:`Estimate` and the time passed in; the
:class:`Tracker` only holds the latest one. Small numpy, no filter library: filterpy is not
installed and has not been maintained since 2018, a 4-state filter is a few lines, and the
gating, re-initialisation and coasting rules are ours.
"""

from dataclasses import dataclass, replace
import logging
import math
from typing import Dict, Optional, Sequence, Tuple

from chase_planner.core.geometry import Point
import numpy as np

__all__ = ['chi2_quantile', 'Estimate', 'FIT_CONFIDENCE', 'FIT_SPAN', 'fits', 'LEGS_KEPT',
           'NIS_WINDOW', 'persistence', 'predict', 'REINIT_AFTER', 'start', 'Tracker', 'trusted',
           'update']

_LOG = logging.getLogger(__name__)

#: refused measurements in a row after which the track starts again at the measurement
REINIT_AFTER = 3
#: standard deviation of the velocity of a new track, m/s (nothing is known about it yet)
INITIAL_SPEED_SIGMA = 10.0
#: accepted measurements whose NIS the model-fit test sums (half a second at 10 Hz: a turn
#: shows within it, and five samples give the test its power against a steady bias)
NIS_WINDOW = 5
#: confidence of the model-fit test: the filter's gate and lead's significance test use the
#: same 99.9 % (a target that keeps its velocity fails it once in a thousand windows)
FIT_CONFIDENCE = 0.999
#: the runs between maneuvers whose mean is :func:`persistence`
LEGS_KEPT = 3
#: the span of the prediction test, s: the shortest lead worth taking (at 5 m/s, 5 m ahead);
#: the prediction is used over spans at least this long
FIT_SPAN = 1.0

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
    :param nis: the normalised innovation squared of the last accepted measurements (at most
        :data:`NIS_WINDOW`, oldest first; a new track has none).
    :param past: (time, mean, cov) after the accepted measurements of the last
        :data:`FIT_SPAN` s and the one before them, oldest first.
    :param span_d2: the squared Mahalanobis distance of the last accepted measurement from
        the prediction of the state at least :data:`FIT_SPAN` s older (0: none that old yet).
    :param maneuvered: the track has failed the model at least once (or restarted after one).
    :param refused_at: (time, x, y, r_xx, r_xy, r_yy) of the last measurement the gate refused
        while refusals run in a row, with its covariance (empty otherwise); a restart takes its
        velocity from it.
    :param stretch_start: the time the current run of measurements that fit the model began
        (the track's start, or the first fitting measurement after a maneuver; NaN while the
        model does not fit).
    :param legs: the durations of the last :data:`LEGS_KEPT` such runs that a maneuver ended,
        s, oldest first: how long the target has kept a velocity (:func:`persistence`).
    """

    time: float
    mean: Tuple[float, float, float, float]
    cov: Matrix
    last_update: float
    updates: int = 1
    gated: int = 0
    refused_in_row: int = 0
    nis: Tuple[float, ...] = ()
    past: Tuple[Tuple[float, Tuple[float, ...], Matrix], ...] = ()
    span_d2: float = 0.0
    maneuvered: bool = False
    refused_at: Tuple[float, ...] = ()
    stretch_start: float = math.nan
    legs: Tuple[float, ...] = ()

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
                    updates=updates, gated=gated, stretch_start=float(time))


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
            # the target went elsewhere: a maneuver too (the new track's first measurement must
            # fit before lead uses it, fits)
            new = replace(start(z, time, measurement_noise, covariance, est.gated + 1,
                                est.updates + 1), maneuvered=True, legs=_ended(est))
            if est.refused_at:
                new = _restarted(new, est.refused_at, z, time, r)
            return new, True
        return replace(est, gated=est.gated + 1, refused_in_row=refused,
                       maneuvered=True, legs=_ended(est), stretch_start=math.nan,
                       refused_at=(float(time), float(z[0]), float(z[1]), r[0, 0], r[0, 1],
                                   r[1, 1])), False
    p = np.asarray(est.cov)
    k = p @ _H.T @ np.linalg.inv(s)
    x = np.asarray(est.mean) + k @ y
    a = np.eye(4) - k @ _H
    p = a @ p @ a.T + k @ r @ k.T                     # Joseph form: stays symmetric, PSD
    mean, cov, time = tuple(x.tolist()), _tup(0.5 * (p + p.T)), float(time)
    span_d2, past = 0.0, est.past
    if past and time - past[0][0] >= FIT_SPAN:
        old = predict(Estimate(past[0][0], past[0][1], past[0][2], past[0][0]), time,
                      process_noise)
        span_d2 = innovation(old, z, r)[2]
    past = past + ((time, mean, cov),)
    while len(past) > 2 and time - past[1][0] >= FIT_SPAN:
        past = past[1:]
    new = replace(est, mean=mean, cov=cov, last_update=time, updates=est.updates + 1,
                  refused_in_row=0, nis=(est.nis + (d2,))[-NIS_WINDOW:], past=past,
                  span_d2=span_d2, refused_at=())
    if fits(new):
        return (replace(new, stretch_start=time) if math.isnan(est.stretch_start) else new), True
    return replace(new, maneuvered=True, legs=_ended(est), stretch_start=math.nan), True


def _ended(est: Estimate) -> Tuple[float, ...]:
    """
    Return ``est.legs`` with the run of fitting measurements ``est`` is in, now ended.

    The run lasted from its first to its last fitting measurement (``est.last_update``).
    """
    if math.isnan(est.stretch_start):
        return est.legs
    return (est.legs + (max(est.last_update - est.stretch_start, 0.0),))[-LEGS_KEPT:]


def persistence(est: Estimate) -> float:
    """
    Return how long the target has been seen to keep a velocity, s (inf before any maneuver).

    The mean of :attr:`Estimate.legs`: a patrol's legs, a car's stretches between turns, an
    evader's brief runs. Lead predicts no further ahead than this (docs/design.md 13.2).
    """
    return sum(est.legs) / len(est.legs) if est.legs else math.inf


def _restarted(new: Estimate, before: Tuple[float, ...], z: Point, time: float,
               r: np.ndarray) -> Estimate:
    """
    Return the restarted track ``new`` with the velocity of two refused measurements.

    The velocity is (z - z0) / dt of the previous refused measurement z0 (``before``: its
    time, position and covariance R0) and this one (covariance R); its covariance is that of the
    difference, (R0 + R) / dt^2, and the position's correlation with it R / dt: the target's
    new velocity from the measurements that broke the old track, instead of none.
    """
    t0, x0, y0, a, b, c = before
    dt = time - t0
    if not dt > 0.0:
        return new
    r0 = np.array([[a, b], [b, c]])
    p = np.zeros((4, 4))
    p[:2, :2] = r
    p[2:, 2:] = (r0 + r) / dt ** 2
    p[:2, 2:] = p[2:, :2] = r / dt
    mean = (float(z[0]), float(z[1]), (z[0] - x0) / dt, (z[1] - y0) / dt)
    return replace(new, mean=mean, cov=_tup(p))


def chi2_quantile(p: float, dof: int) -> float:
    """
    Return the ``p`` quantile of the chi-square distribution with an even ``dof``.

    For dof = 2n the survival function is exp(-x/2) sum_{k<n} (x/2)^k / k!; the quantile is
    found by bisection (no statistics library in the core).

    :param p: the probability, 0 < p < 1.
    :param dof: the degrees of freedom, even and positive.
    """
    if not 0.0 < p < 1.0 or dof <= 0 or dof % 2:
        raise ValueError(f'chi2_quantile needs 0 < p < 1 and an even dof > 0, got {p}, {dof}')
    n = dof // 2

    def survival(x: float) -> float:
        term, total = 1.0, 1.0
        for k in range(1, n):
            term *= 0.5 * x / k
            total += term
        return math.exp(-0.5 * x) * total

    lo, hi = 0.0, float(dof)
    while survival(hi) > 1.0 - p:
        hi *= 2.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if survival(mid) > 1.0 - p:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def trusted(est: Estimate) -> bool:
    """
    Return True when the constant-velocity prediction may be used now: the model fits.

    A new track is trusted as soon as it fits (a straight crosser is led at once). So is a
    track restarted after a maneuver: the restart took the velocity of the two measurements that
    broke the old track (:func:`update`), which a patrol's new leg or a car after its turn keeps;
    a target that keeps reacting fails the fit again within a few measurements. (Requiring the
    model to fit again for :data:`FIT_SPAN` after a maneuver, as before the two-point restart,
    cost a patrol at 0.9x of the chaser's speed about a third of each leg: docs/design.md 13.2.)
    """
    return fits(est)


def fits(est: Estimate, confidence: float = FIT_CONFIDENCE) -> bool:
    """
    Return True unless the constant-velocity model demonstrably does not fit the target.

    The sum of the last n NIS values (n <= :data:`NIS_WINDOW`) is compared with the
    ``confidence`` quantile of chi-square with 2n degrees of freedom, and the distance of the
    last measurement from the prediction over :data:`FIT_SPAN` with that of 2 degrees; a
    track whose last measurement the gate refused does not fit (it coasts on a velocity the
    target no longer has). A new track without accepted innovations yet fits (its velocity,
    zero with a large spread, is led only once it is significant); a track the gate restarted
    does not until one measurement has tested its two-point velocity (three outliers in a row
    would otherwise be led at once).
    """
    if est.refused_in_row:
        return False
    n = len(est.nis)
    if n == 0:
        return not est.maneuvered
    return sum(est.nis) <= _bound(confidence, n) and est.span_d2 <= _bound(confidence, 1)


_BOUNDS: Dict[Tuple[float, int], float] = {}


def _bound(confidence: float, n: int) -> float:
    key = (confidence, n)
    if key not in _BOUNDS:
        _BOUNDS[key] = chi2_quantile(confidence, 2 * n)
    return _BOUNDS[key]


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
        if not math.isfinite(time):
            raise ValueError(f'a measurement time must be finite, got {time!r}')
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
