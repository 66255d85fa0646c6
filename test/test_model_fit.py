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
Lead's model-fit check (docs/design.md section 13.2): lead falls back where the model fails.

The constant-velocity filter's statistics decide: the normalised innovation squared (NIS) over
a short window and the prediction over one second, each against its chi-square bound at
99.9 %. A straight track fits (false alarms as rare as the confidence says, with margin); a
target that reverses fails within a few measurements and is aimed at, not led.
"""

import math

from chase_planner.core import estimate as E
from chase_planner.core.estimate import Tracker
from chase_planner.core.params import PlannerConfig
from chase_planner.core.pursuit import Pursuer
from chase_planner.core.sim import run_sim
from chase_planner.core.target import Waypoints
from chase_planner.core.world import World
import numpy as np
import pytest

DT = 0.1


@pytest.mark.parametrize('p, dof, want', [(0.999, 2, 13.8155), (0.999, 10, 29.5883),
                                          (0.99, 2, 9.2103), (0.95, 10, 18.3070)])
def test_chi2_quantile_matches_the_tables(p, dof, want):
    assert E.chi2_quantile(p, dof) == pytest.approx(want, abs=1e-3)


@pytest.mark.parametrize('p, dof', [(0.0, 2), (1.0, 2), (0.9, 3), (0.9, 0)])
def test_chi2_quantile_refuses_what_it_cannot_compute(p, dof):
    with pytest.raises(ValueError):
        E.chi2_quantile(p, dof)


def _feed(points, noise, seed=0, process_noise=1.0):
    """Feed noisy samples at 10 Hz; return the estimate after each accepted one."""
    rng = np.random.default_rng(seed)
    tr = Tracker(noise, process_noise, gate=13.8)
    out = []
    for k, (x, y) in enumerate(points):
        tr.observe((x + rng.normal(0, noise), y + rng.normal(0, noise)), k * DT)
        out.append(tr.at(k * DT))
    return out


def test_a_straight_track_fits_as_often_as_the_confidence_says():
    """
    400 samples of a 4 m/s straight track with the noise the filter assumes (0.1 m).

    Each of the two tests fails a fitting model with probability 0.001 per measurement; the
    windows overlap, so failures come in short runs: at most 2 % of the measurements may be
    called a maneuver (20 times the nominal rate), and after the first second the estimate
    is trusted at least 90 % of the time.
    """
    pts = [(4.0 * k * DT, -1.0 + 0.5 * k * DT) for k in range(400)]
    ests = _feed(pts, 0.1, seed=3)
    misfit = sum(not E.fits(e) for e in ests)
    assert misfit <= 0.02 * len(ests)
    assert sum(E.trusted(e) for e in ests[10:]) >= 0.9 * len(ests[10:])


def _reversing(n, speed=4.0, period=30):
    """Return a track back and forth along x at ``speed``, reversing every ``period`` ticks."""
    x, pts, v = 0.0, [], speed * DT
    for k in range(n):
        pts.append((x, 0.0))
        x += v if (k // period) % 2 == 0 else -v
    return pts


def test_a_reversal_fails_the_model_within_a_few_measurements_and_restarts_the_new_way():
    """
    At 4 m/s a reversal changes the velocity by 8 m/s in one tick.

    That is 80 m/s^2 against the model's 1 m/s^2 of white acceleration. Within 3 measurements
    the model fails (the gate or the NIS); the gate's third refusal restarts the track with the
    velocity of the refused measurements, so from the failure on every trusted estimate points
    the new way, and the track is trusted again within 5 measurements (not after a second).
    """
    ests = _feed(_reversing(150), 0.1)
    for r in (30, 60, 90, 120):
        assert any(not E.fits(e) for e in ests[r:r + 4]), r
        failed = next(k for k in range(r, r + 4) if not E.fits(ests[k]))
        new_way = math.copysign(1.0, ests[r - 1].velocity[0]) * -1.0
        after = ests[failed:failed + round(E.FIT_SPAN / DT)]
        assert all(e.velocity[0] * new_way > 0 for e in after if E.trusted(e)), r
        assert any(E.trusted(e) for e in after[:5]), r
        assert ests[r + 25].maneuvered and E.trusted(ests[r + 25]), r


def test_a_steady_turn_fails_the_prediction_over_a_span():
    """
    A circle of radius 3 m at 4.5 m/s (the evader around a pillar) fails the model.

    Its 6.75 m/s^2 move the target 3.4 m off a one-second prediction whose model spread is
    about 0.6 m: the span test fails it at every measurement from the first second to the
    third (later the gate starts refusing measurements and the track restarts; a restarted
    track is trusted only until its own span test runs).
    """
    w = 4.5 / 3.0
    pts = [(3.0 * math.cos(w * k * DT), 3.0 * math.sin(w * k * DT)) for k in range(60)]
    ests = _feed(pts, 0.1)
    assert all(not E.trusted(e) for e in ests[15:30])
    assert all(e.span_d2 > E.chi2_quantile(E.FIT_CONFIDENCE, 2) for e in ests[15:30])
    # a track restarted on the circle fits until the span test can run on it, a second later
    runs = ''.join('T' if E.trusted(e) else '.' for e in ests[15:]).split('.')
    assert max(map(len, runs)) < round(E.FIT_SPAN / DT) + 2


def _chase(intercept, target, ticks=400):
    config = PlannerConfig(chaser_step=0.5, capture_radius=0.3, intercept=intercept)
    return run_sim(World(), config, (0.0, -15.0), target, ticks)


def test_lead_falls_back_to_the_target_after_each_reversal():
    """
    A target 15 m away going back and forth along x at 4 m/s, reversing every 2 s.

    After a reversal lead's constant-velocity prediction points the wrong way: from at most 3
    ticks after the reversal lead must aim at the sensed target (kind ``maneuver``, or
    ``target`` while the restarted track's velocity is not significant) or ahead of it the
    new way (the restarted track's velocity), never the old way. (The fallback cannot undo the
    lead taken before a reversal nobody could foresee; the check limits the damage to that.)
    """
    def target():
        return Waypoints((-4.0, 0.0), 0.4, [(4.0, 0.0), (-4.0, 0.0)])

    none, lead = _chase('none', target()), _chase('lead', target())
    assert none.outcome == lead.outcome == 'captured'
    ticks = lead.trace['ticks']
    reversals = [k for k in range(2, len(ticks) - 1)
                 if (ticks[k]['target'][0] - ticks[k - 1]['target'][0])
                 * (ticks[k + 1]['target'][0] - ticks[k]['target'][0]) < 0]
    assert reversals
    for r in reversals:
        new_way = math.copysign(1.0, ticks[r + 1]['target'][0] - ticks[r]['target'][0])
        after = ticks[r + 3:r + 3 + round(E.FIT_SPAN / DT)]
        assert after and all(t['aim'] == t['target'] or t['aim_kind'] in ('lead', 'horizon')
                             and (t['aim'][0] - t['target'][0]) * new_way > 0
                             for t in after), r
        assert any(t['aim_kind'] == 'maneuver' for t in ticks[r:r + 4]), r
    assert 'lead' in {t['aim_kind'] for t in ticks}


def test_a_straight_crosser_is_led_and_never_called_a_maneuver():
    lead = _chase('lead', Waypoints((-10.0, 0.0), 0.4, [(1e5, 0.0)]))
    kinds = [t['aim_kind'] for t in lead.trace['ticks'][1:]]
    assert lead.outcome == 'captured' and 'maneuver' not in kinds
    assert kinds.count('lead') >= len(kinds) - 5


def test_coasting_through_a_dropout_does_not_count_as_fitting():
    """After a maneuver only measurements that fit restore the trust, not time alone."""
    ests = _feed(_reversing(40), 0.1)
    est = ests[33]
    assert est.maneuvered and not E.trusted(est)
    later = E.predict(est, est.time + 5.0, 1.0)
    assert not E.trusted(later)


def test_persistence_is_how_long_the_target_keeps_a_velocity():
    """Reversals every 3 s: the runs between maneuvers last about 3 s; a straight track: inf."""
    straight = _feed([(4.0 * k * DT, 0.0) for k in range(100)], 0.1)
    assert E.persistence(straight[-1]) == math.inf
    ests = _feed(_reversing(150), 0.1)
    assert len(ests[-1].legs) == E.LEGS_KEPT
    # each run lasts from the restart after one reversal (at most 3 refusals, 0.3 s, and one
    # tick of the two-point velocity later) to the last fitting measurement before the next
    assert all(3.0 - 0.45 <= leg <= 3.0 + 1e-9 for leg in ests[-1].legs)
    assert E.persistence(ests[-1]) == pytest.approx(sum(ests[-1].legs) / E.LEGS_KEPT)


def test_lead_predicts_no_further_ahead_than_the_target_keeps_its_velocity():
    """A crosser met beyond the horizon: the aim is its position a persistence ahead."""
    config = PlannerConfig(chaser_step=0.5, intercept='lead', intercept_horizon=10.0)
    cov = tuple(tuple(1e-6 if i == j else 0.0 for j in range(4)) for i in range(4))
    for legs, ahead in (((), 10.0), ((1.0, 2.0, 3.0), 2.0)):
        est = E.Estimate(0.0, (30.0, 0.0, 0.0, 4.5), cov, 0.0, legs=legs)   # met in 13.8 s
        result = Pursuer(World(), config, (0.0, 0.0)).tick((30.0, 0.0), est)
        assert result.aim_kind == 'horizon'
        assert result.aim == pytest.approx((30.0, 4.5 * ahead))


def test_a_restarted_track_is_trusted_only_once_a_measurement_has_tested_it():
    """Three outliers in a row restart the track; their velocity is not led before a test."""
    tr = Tracker(0.1, 1.0, gate=13.8)
    for k in range(20):
        tr.observe((4.0 * k * DT, 0.0), k * DT)
    for k, z in enumerate([(50.0, 50.0), (60.0, 50.0), (70.0, 50.0)], start=20):
        tr.observe(z, k * DT)
    est = tr.at(22 * DT)
    assert est.maneuvered and est.updates == 21 and not est.nis
    assert est.velocity == pytest.approx((100.0, 0.0))        # (70 - 60) / 0.1 s
    assert not E.trusted(est)
    cov = np.array(est.cov)
    assert cov[2:, 2:] == pytest.approx(2 * 0.01 / DT ** 2 * np.eye(2))   # (R0 + R) / dt^2
    assert cov[:2, 2:] == pytest.approx(0.01 / DT * np.eye(2))            # R / dt
    tr.observe((80.0, 50.0), 23 * DT)                     # the outliers go on: it fits
    assert E.trusted(tr.at(23 * DT))


def test_a_measurement_time_must_be_finite():
    with pytest.raises(ValueError, match='finite'):
        Tracker(0.1, 1.0, gate=13.8).observe((0.0, 0.0), math.nan)
