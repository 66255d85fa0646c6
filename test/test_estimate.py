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

"""The target filter (core/estimate.py): convergence, the Mahalanobis gate, coasting."""

import math

from chase_planner.core import estimate as E
from chase_planner.core.estimate import Tracker
import numpy as np
import pytest

DT = 0.1
VELOCITY = (1.5, -0.8)


def _track(seed, n, noise=1.0, process_noise=0.05):
    """Feed ``n`` noisy samples of a constant-velocity track; return the tracker and truth."""
    rng = np.random.default_rng(seed)
    tr = Tracker(noise, process_noise, gate=13.8)
    for k in range(n):
        t = k * DT
        truth = (2.0 + VELOCITY[0] * t, -1.0 + VELOCITY[1] * t)
        tr.observe((truth[0] + rng.normal(0, noise), truth[1] + rng.normal(0, noise)), t)
    return tr, truth, (n - 1) * DT


@pytest.mark.parametrize('seed', range(5))
def test_velocity_error_falls_below_the_bound_after_n_samples(seed):
    """
    1 m noise, 10 Hz: after 300 samples (30 s) the velocity is within 0.3 m/s.

    The bound is the filter's own: with process noise 0.05 m/s^2 its velocity standard
    deviation settles near 0.094 m/s per axis (0.13 m/s for the norm), so 0.3 m/s is more
    than 2 sigma of the norm; after 3 samples the deviation is still over 1 m/s.
    """
    early, _, _ = _track(seed, 3)
    tr, truth, t = _track(seed, 300)
    est = tr.at(t)
    err = math.dist(est.velocity, VELOCITY)
    sigma = math.sqrt(est.velocity_cov[0][0] + est.velocity_cov[1][1])
    assert err < 0.3
    assert sigma < 0.15 and err < 3.0 * sigma + 1e-9
    assert math.sqrt(early.at(2 * DT).velocity_cov[0][0]) > 1.0
    assert math.dist(est.position, truth) < 1.0


def test_a_50_m_outlier_is_gated_and_counted():
    tr, truth, t = _track(1, 100)
    before = tr.at(t + DT)
    assert tr.observe((truth[0] + 50.0, truth[1]), t + DT) is False
    assert tr.gated == 1 and tr.state.gated == 1
    after = tr.at(t + DT)
    assert after.mean == before.mean               # the outlier moved nothing
    nxt = (truth[0] + VELOCITY[0] * 2 * DT, truth[1] + VELOCITY[1] * 2 * DT)
    assert tr.observe(nxt, t + 2 * DT) is True     # the next good one is taken
    assert tr.gated == 1 and tr.state.refused_in_row == 0


def test_refusals_in_a_row_restart_the_track_where_the_target_went():
    tr, truth, t = _track(2, 50)
    far = (truth[0] + 50.0, truth[1] + 50.0)
    oks = [tr.observe(far, t + k * DT) for k in range(1, E.REINIT_AFTER + 1)]
    assert oks == [False] * (E.REINIT_AFTER - 1) + [True]
    assert tr.state.position == far and tr.state.velocity == (0.0, 0.0)
    assert tr.gated == E.REINIT_AFTER


def test_dropout_coasts_with_growing_covariance_until_the_timeout():
    tr = Tracker(1.0, 0.05, 13.8, timeout=1.0)
    rng = np.random.default_rng(3)
    for k in range(200):
        t = k * DT
        tr.observe((VELOCITY[0] * t + rng.normal(0, 1), VELOCITY[1] * t + rng.normal(0, 1)), t)
    last = tr.state
    traces = []
    for dt in (0.0, 0.25, 0.5, 0.75, 1.0):
        est = tr.at(last.time + dt)
        assert est.position == pytest.approx(last.predicted(dt), abs=1e-9)   # it coasts
        assert est.velocity == last.velocity
        traces.append(est.cov[0][0] + est.cov[1][1])
    assert all(b > a for a, b in zip(traces, traces[1:]))
    assert tr.at(last.time + 1.0 + 1e-6) is None         # older than target_timeout: gone
    assert tr.observe((0.0, 0.0), last.time + 2.0) is True  # a new track starts
    assert tr.state.updates == 1


def test_a_measurement_covariance_weighs_the_update():
    """A fix with a large covariance moves the estimate less than a precise one."""
    base = E.start((0.0, 0.0), 0.0, 1.0)
    precise, _ = E.update(base, (1.0, 0.0), 0.1, 1.0, 1.0, 13.8, covariance=[[0.01, 0], [0, 0.01]])
    vague, _ = E.update(base, (1.0, 0.0), 0.1, 1.0, 1.0, 13.8, covariance=[[4.0, 0], [0, 4.0]])
    assert 0.0 < vague.mean[0] < precise.mean[0] <= 1.0
    assert precise.cov[0][0] < vague.cov[0][0]
    for bad in ([[1.0, 0.0]], [[math.nan, 0], [0, 1]], [[1.0, 0], [0, -1.0]]):
        with pytest.raises(ValueError, match='covariance'):
            E.update(base, (1.0, 0.0), 0.1, 1.0, 1.0, 13.8, covariance=bad)


def test_old_measurements_and_earlier_times_change_nothing():
    tr = Tracker(0.1, 1.0, 13.8)
    tr.observe((0.0, 0.0), 1.0)
    tr.observe((0.1, 0.0), 1.1)
    state = tr.state
    assert tr.observe((5.0, 5.0), 1.05) is False and tr.state == state and tr.gated == 0
    assert E.predict(state, 0.5, 1.0) == state
