"""The stated errors on long clips (issue 20.6): 10-33 minutes, 50-100 modulation cycles.

On a long clip the mean step is ``(p_last - p_first) / n`` and its measurement error the two
end plateaus', so the clip's length does not change the calibration of that part. What did
change with the number of cycles was the genuine-variation term: it was added when the steps'
scatter exceeded what the stated errors explain by two standard errors of the sample variance,
taken as ``sqrt(2 / (n - 1))`` of it. Steps that share plateaus scatter by about ``sqrt(3 / n)``
(a false positive on 6 % of clips at any n), and at 100 cycles that test resolves a 5 %
misstatement of the errors themselves (the maxima's time errors at 2 mm noise): the period's
term was added on up to 17 % of 2000 s clips, each then stated ~6x too uncertain (RMS z of the
period 0.68-0.92 on 40 seeds per cell). The variation now comes from the steps' lag structure,
which cancels the plateaus' share whatever its scale (``_lag_excess``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from swingspring_mj.measure._tracked_fits import (
    VARIATION_SIGNIFICANCE,
    _lag_excess,
    _lag_form_moments,
    _mean_and_error,
)


def _dense_moments(s: np.ndarray) -> tuple[float, float]:
    """Mean and variance of the lag form by dense matrices (the definition)."""
    n = s.size - 1
    d = np.zeros((n, n + 1))
    d[np.arange(n), np.arange(n)] = -1.0
    d[np.arange(n), np.arange(n) + 1] = 1.0
    u = np.zeros(n + 1)
    u[0], u[n] = -1.0, 1.0
    m = d - np.ones((n, 1)) @ u[None, :] / n
    w = np.eye(n) + np.eye(n, k=1) + np.eye(n, k=-1)
    k = m.T @ w @ m
    sig = np.diag(s**2)
    return float(np.trace(k @ sig)), 2.0 * float(np.trace(k @ sig @ k @ sig))


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 9, 40])
def test_lag_form_moments_are_exact(n):
    """The O(n) moments equal the dense matrices' for unequal errors."""
    s = np.exp(0.5 * np.random.default_rng(n).standard_normal(n + 1))
    assert _lag_form_moments(s) == pytest.approx(_dense_moments(s), rel=1e-10, abs=1e-12)


def _draws(rng, n_draws, s, tau=0.0):
    """Plateau azimuths ``p_i = i 23 + sum(eta) + e_i``, ``e_i ~ N(0, s_i)``, ``eta ~ N(0,
    tau)``; shape (n_draws, n + 1)."""
    n = s.size - 1
    eta = rng.normal(0.0, tau, (n_draws, n)) if tau > 0 else np.zeros((n_draws, n))
    truth = np.concatenate([np.zeros((n_draws, 1)), np.cumsum(23.0 + eta, axis=1)], axis=1)
    return truth + rng.normal(0.0, 1.0, (n_draws, n + 1)) * s


def _old_rule_fires(p, s):
    """The rule before: the steps' variance above the stated errors' by 2 sqrt(2 / (n - 1))."""
    steps = np.diff(p)
    n = steps.size
    se = np.sqrt(s[:-1] ** 2 + s[1:] ** 2)
    expected = (float(np.sum(se**2)) - float(s[0] ** 2 + s[-1] ** 2) / n) / (n - 1)
    return float(np.var(steps, ddof=1)) > expected * (1.0 + 2.0 * math.sqrt(2.0 / (n - 1)))


@pytest.mark.parametrize("n", [10, 100])
def test_variation_test_keeps_its_false_positive_rate(n):
    """Without a genuine variation the term is added on about 2 % of records at 10 and at 100
    cycles, also when the stated errors are 5 % too small (the old rule: 6 % with the right
    errors, 13 % with those at 100 cycles); the stated error of the mean stays calibrated."""
    rng = np.random.default_rng(20 + n)
    s_true = np.exp(0.2 * rng.standard_normal(n + 1))
    p = _draws(rng, 4000, s_true)
    for scale in (1.0, 0.95):
        s = scale * s_true
        res = [_mean_and_error(row, s) for row in p]
        fired = np.mean([r[4] > 0 for r in res])
        assert 0.005 < fired < 0.04, (scale, fired)
        z = np.array([(r[2] - 23.0) / r[3] for r in res])
        assert 0.95 < float(np.sqrt(np.mean(z**2))) / (1.0 / scale) < 1.03
    old = np.mean([_old_rule_fires(row, 0.95 * s_true) for row in p])
    assert old > (0.09 if n == 100 else 0.06)


def test_variation_is_still_found():
    """A genuine step-to-step variation twice the plateau errors is found on 92 % of records
    of 30 steps (the old rule, with the stated errors' scale taken as known: 98 %) and added,
    nearly unbiased: where found, the stated error covers the long-run mean's scatter. Where
    it is not, the stated error is the record's only (an undetected variation: inherent in a
    term that is added only when significant)."""
    rng = np.random.default_rng(5)
    n = 30
    s = np.ones(n + 1)
    p = _draws(rng, 2000, s, tau=2.0)
    res = [_mean_and_error(row, s) for row in p]
    found = np.array([r[4] for r in res])
    assert np.mean(found > 0) > 0.85  # 0.915
    assert float(np.mean(found[found > 0])) == pytest.approx(4.0, rel=0.2)
    z = np.array([(r[2] - 23.0) / r[3] for r in res])[found > 0]
    assert 0.9 < float(np.sqrt(np.mean(z**2))) < 1.2  # 1.09
    _, q0, sd0 = _lag_excess(np.diff(p[0]), s)
    assert q0 < 0.1 and sd0 > 0 and VARIATION_SIGNIFICANCE == 2.0


@pytest.mark.parametrize(("length", "tuning"), [(0.3, 0.99), (0.4, 1.01), (0.6, 1.005)])
def test_stated_uncertainty_is_calibrated_on_10_minute_clips(length, tuning):
    """RMS(error / stated stderr) of the step and of the period within 0.7-1.3 on 10-minute
    clips of each of three lab springs (30-50 cycles), pooled over the study's three
    conditions, 8 seeds each; the genuine-variation term is added at most 3 times in 48
    (step and period of 24 clips; about 2.5 % expected).
    The study (``analysis/study_tracked_calibration.py --duration 600 --seeds 40``) gives the
    cells."""
    from swingspring_mj.analysis.study_tracked_calibration import rms, z_scores

    varied: dict = {}
    res = z_scores(length, tuning, seeds=range(8), duration=600.0, varied=varied)
    zs = np.concatenate([v[0] for v in res.values()])
    zp = np.concatenate([v[1] for v in res.values()])
    assert zs.size >= 22
    assert 0.7 <= rms(zs) <= 1.3
    assert 0.7 <= rms(zp) <= 1.3
    assert sum(v[0] + v[1] for v in varied.values()) <= 3  # 3 at 0.3 m


@pytest.mark.slow
def test_stated_uncertainty_is_calibrated_on_a_33_minute_clip():
    """2000 s at 60 fps, 0.5 mm noise (99 cycles of the 0.4 m spring), 16 seeds: RMS z of step
    and period within 0.7-1.3 and no clip with a chance variation term (the old rule added it
    on 2 of 10 seeds, the period's RMS z 0.45)."""
    from swingspring_mj.analysis.study_tracked_calibration import rms, z_scores

    varied: dict = {}
    cond = ((60, 5e-4, 0.0),)
    res = z_scores(0.4, 1.01, conditions=cond, seeds=range(16), duration=2000.0, varied=varied)
    zs, zp = res[cond[0]]
    assert zs.size == 16
    assert 0.7 <= rms(zs) <= 1.3
    assert 0.7 <= rms(zp) <= 1.3
    assert varied[cond[0]] == (0, 0)
