"""Measuring tracked data: synthetic camera clips of a lab spring, degraded as a tracker would.

Every clip is made from the ``exact`` engine (the full nonlinear point mass) by
``swingspring_mj.analysis.make_tracked_sample.degrade``: frames at 15-60 fps with jittered
(recorded) times, Gaussian noise, dropped frames, an offset origin, x-y only. The "clean value"
is the project's existing measurement (:func:`measure_precession`, three-point conic fit) of the
densely sampled clean run over the same duration. RNG seeds are fixed, so every number here is
deterministic.

The lab spring (``lab_spring``: l = 0.4 m, g = 9.81, detuning 1.01 unless stated) started from
``lab_state`` swings up to ~5 cm with a modulation cycle of ~20 s (16 swing periods) and steps of
~23 degrees; a 3-minute clip holds 8 cycles.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from swingspring_mj import SwingSpringError, measure_precession
from swingspring_mj._engines import simulate
from swingspring_mj.analysis.make_tracked_sample import (
    SAMPLE_PATH,
    clean_run,
    degrade,
    lab_spring,
    lab_state,
    write_csv,
)
from swingspring_mj.cli import main as cli_main
from swingspring_mj.cli._common import describe_error
from swingspring_mj.core._io import write_trajectory
from swingspring_mj.core._state import InitialState
from swingspring_mj.measure._tabular import read_any, read_tabular, trajectory_from_arrays
from swingspring_mj.measure._tracked import (
    JSON_KEYS,
    TrackedMeasurementWarning,
    _expected_step_variance,
    _lag1_mean_error,
    _mean_and_error,
    _unwrap_robust,
    measure_arrays,
    measure_trajectory,
)

ROOT = Path(__file__).resolve().parents[1]


# --------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def spring():
    return lab_spring()


@pytest.fixture(scope="module")
def run600(spring):
    """The clean exact run the clips are cut from (601 s, every 0.01 s)."""
    return clean_run(spring, lab_state(spring), 601.0)


def _clean_value(params, state, duration):
    """The project's own measurement of the clean densely sampled run of ``duration``."""
    return measure_precession(simulate("exact", state, params, duration=duration, sample_dt=0.02))


@pytest.fixture(scope="module")
def clean180(spring):
    return _clean_value(spring, lab_state(spring), 180.0)


@pytest.fixture(scope="module")
def clean600(spring):
    return _clean_value(spring, lab_state(spring), 600.0)


def _measure(d, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TrackedMeasurementWarning)
        return measure_arrays(d["t"], d["x"], d["y"], d.get("z"), **kw)


def run_cli(capsys, *argv):
    code = cli_main(["measure", *argv])
    out, err = capsys.readouterr()
    return code, out, err


# --------------------------------------------------------------------------- the two targets


def test_target_10_minutes_30fps(run600, clean600):
    """Issue target 1: 10 min, 30 fps, x-y only, 0.5 mm noise, 3 % dropped, offset origin."""
    d = degrade(run600, duration=600.0, fps=30, noise_m=5e-4, drop=0.03, seed=1)
    r = _measure(d)
    err = r.precession_per_cycle_deg - clean600.precession_per_cycle_deg
    # target: within 0.1 deg (measured: +0.0014 deg; stated stderr 0.0043 deg)
    assert abs(err) < 0.1
    # and within its own stated uncertainty (3 sigma: a fixed seed, not a cherry-picked one)
    assert abs(err) < 3.0 * r.precession_per_cycle_stderr_deg
    # target: the modulation period within 0.5 % (measured: +0.003 %)
    assert abs(r.modulation_period_s / clean600.modulation_period_s - 1.0) < 0.005
    assert r.n_cycles == clean600.n_cycles
    # the origin was moved to (83.2, -41.7) mm: the centre is found to well under the noise
    assert r.centre_m == pytest.approx([0.0832, -0.0417], abs=1e-4)
    # the noise estimate recovers the 0.5 mm of the degradation (residual model error ~0.02 mm)
    assert r.noise_m == pytest.approx(5e-4, rel=0.1)
    assert r.gaps["count"] > 0 and r.warnings == []


def test_target_3_minutes_15fps(run600, clean180):
    """Issue target 2: 3 min, 15 fps, 1 mm noise, 10 % dropped frames."""
    d = degrade(run600, duration=180.0, fps=15, noise_m=1e-3, drop=0.10, seed=2)
    r = _measure(d)
    err = r.precession_per_cycle_deg - clean180.precession_per_cycle_deg
    assert abs(err) < 0.5  # target (measured -0.018 deg, stated 0.042 deg)
    assert abs(err) < 2.0 * r.precession_per_cycle_stderr_deg  # within the stated uncertainty
    assert abs(r.modulation_period_s / clean180.modulation_period_s - 1.0) < 0.005
    assert r.n_cycles == clean180.n_cycles >= 7


# --------------------------------------------------------------------------- calibration


def _calibration(run, clean, *, duration, fps, noise, drop, seeds):
    est, se = [], []
    for seed in seeds:
        r = _measure(degrade(run, duration=duration, fps=fps, noise_m=noise, drop=drop, seed=seed))
        est.append(r.precession_per_cycle_deg)
        se.append(r.precession_per_cycle_stderr_deg)
    est, se = np.array(est), np.array(se)
    z = (est - clean.precession_per_cycle_deg) / se
    return est, se, z


def test_stated_uncertainty_is_calibrated(run600, clean180):
    """Over 12 seeds the stated stderr is neither too small nor wildly pessimistic.

    Measured (20 seeds, 100-119, `python -m swingspring_mj.analysis.study_tracked_accuracy`):
    RMS of error/stderr 0.94, stated/actual scatter 1.08 (docs/measuring_a_real_spring.md).
    """
    est, se, z = _calibration(
        run600, clean180, duration=180.0, fps=15, noise=1e-3, drop=0.1, seeds=range(100, 112)
    )
    # too small would show as |z| > 3 (probability 0.3 % per seed for a Gaussian)
    assert np.all(np.abs(z) < 3.5)
    assert 0.4 < np.sqrt(np.mean(z**2)) < 2.0
    # not wildly pessimistic: the stated stderr against the actual scatter across seeds
    ratio = float(np.median(se) / np.std(est, ddof=1))
    assert 0.4 < ratio < 3.0


def test_stated_uncertainty_is_calibrated_10_minutes(run600, clean600):
    """The same at the 10-minute target (stderr ~0.006 deg: a bias of 0.01 deg would show).

    Measured (20 seeds, 100-119, `python -m swingspring_mj.analysis.study_tracked_accuracy`):
    RMS z 1.24, max |z| 2.2, stated/actual 0.77, mean bias -5e-4 deg.
    """
    est, se, z = _calibration(
        run600, clean600, duration=600.0, fps=30, noise=5e-4, drop=0.03, seeds=range(100, 110)
    )
    assert np.all(np.abs(z) < 3.5)
    assert 0.4 < float(np.median(se) / np.std(est, ddof=1)) < 3.0


def test_degrades_gracefully_with_noise(run600, clean180):
    """Error and stated stderr grow with the noise; a warning where it stops being trustworthy."""
    stated, errors, warned = [], [], []
    noises = (2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 2e-2)
    for noise in noises:
        r = _measure(degrade(run600, duration=180.0, fps=30, noise_m=noise, drop=0.05, seed=3))
        stated.append(r.precession_per_cycle_stderr_deg)
        errors.append(abs(r.precession_per_cycle_deg - clean180.precession_per_cycle_deg))
        warned.append(any("uncertain" in w for w in r.warnings))
    assert np.all(np.diff(stated) > 0)  # the stated uncertainty grows monotonically
    # roughly in proportion to the noise once it dominates the model error (x 10 in noise from
    # 2 to 20 mm: x 23 in stderr, as the azimuth error also grows with the envelope noise)
    assert 5.0 < stated[-1] / stated[3] < 50.0
    for e, s in zip(errors, stated, strict=True):
        assert e < 3.0 * s  # every error within its stated uncertainty
    assert not any(warned[:4])  # trustworthy up to 2 mm on a 5 cm swing
    assert warned[-1]  # 20 mm noise on a 5 cm swing: flagged


@pytest.mark.parametrize(
    ("length", "detuning", "fps", "noise", "drop", "jitter", "seed"),
    [
        (0.3, 0.98, 60, 5e-4, 0.05, 0.1, 4),
        (0.5, 1.02, 25, 5e-4, 0.05, 0.1, 5),
        (0.4, 1.0, 30, 2e-4, 0.0, 0.0, 6),  # no drops, no jitter: uniform frames
        (0.35, 0.99, 60, 2e-3, 0.15, 0.2, 7),  # the issue's worst: 2 mm, 15 % dropped
    ],
)
def test_other_springs_and_frame_rates(length, detuning, fps, noise, drop, jitter, seed):
    """Lab springs of other lengths, up to 2 % detuned either way, 25-60 fps, 5 minutes."""
    params = lab_spring(l=length, detuning=detuning)
    state = lab_state(params, x0=0.03 * length)
    clean = _clean_value(params, state, 300.0)
    run = clean_run(params, state, 301.0)
    d = degrade(run, duration=300.0, fps=fps, noise_m=noise, drop=drop, jitter=jitter, seed=seed)
    r = _measure(d)
    err = r.precession_per_cycle_deg - clean.precession_per_cycle_deg
    assert abs(err) < 0.1
    assert abs(err) < 3.0 * r.precession_per_cycle_stderr_deg
    assert abs(r.modulation_period_s / clean.modulation_period_s - 1.0) < 0.005
    # the swing frequency is the nonlinear one, up to 3 % below the linear omega_R / 2 pi at
    # these amplitudes (measured 0.970 for l = 0.3 m, 5 cm swings); no parameter warning
    assert r.swing_frequency_hz == pytest.approx(params.omega_R / (2 * math.pi), rel=0.04)
    assert not any("parameters" in w for w in _measure(d, params=params).warnings)


def test_with_z_gives_bounce_frequency_and_tuning(run600):
    r = _measure(degrade(run600, duration=180.0, keep_z=True, seed=7))
    assert len(r.centre_m) == 3
    # the observed vertical frequency is 2 f_swing plus one phase slip per modulation cycle
    # (1.612 Hz = 2 x 0.7813 + 1 / 20.05 s here): the tuning of the observed frequencies is
    # within a few per cent of 1, not the linear 1.01
    assert r.tuning == pytest.approx(1.0, abs=0.05)
    assert r.bounce_frequency_hz == pytest.approx(2 * r.swing_frequency_hz, rel=0.05)


def test_long_gap_and_outliers(run600, clean180):
    """A 2 s hole and tracker glitches (5 cm jumps) do not throw the unwrapping."""
    d = degrade(run600, duration=180.0, seed=8)
    keep = (d["t"] < 60.0) | (d["t"] > 62.0)
    d = {k: v[keep] for k, v in d.items()}
    rng = np.random.default_rng(8)
    bad = rng.choice(d["t"].size, 5, replace=False)
    d["x"] = d["x"].copy()
    d["x"][bad] += 0.05
    r = _measure(d)
    assert any("gaps up to 2" in w for w in r.warnings)
    # outliers inflate the noise estimate of their windows, so the tolerance is loose
    assert r.precession_per_cycle_deg == pytest.approx(clean180.precession_per_cycle_deg, abs=0.5)
    steps = np.asarray(r.steps_deg)
    assert np.all(np.abs(steps - clean180.precession_per_cycle_deg) < 5.0)  # no 180-degree slip


def test_unwrap_ignores_noisy_windows():
    """A noisy window (any value, large stated error) never moves the branch."""
    truth = np.radians(np.linspace(0.0, 400.0, 200))
    az = (truth + np.pi / 2) % np.pi - np.pi / 2
    sigma = np.full(truth.size, 0.01)
    rng = np.random.default_rng(0)
    noisy = rng.choice(truth.size, 40, replace=False)
    az[noisy] = rng.uniform(-np.pi / 2, np.pi / 2, noisy.size)
    sigma[noisy] = 1.0
    out = _unwrap_robust(az, sigma)
    good = np.setdiff1d(np.arange(truth.size), noisy)
    np.testing.assert_allclose(out[good], truth[good], atol=1e-12)


def _plateau_draws(rng, n_draws, s, tau=0.0, step=23.0):
    """Plateau azimuths ``p_i = i step + sum(eta) + e_i``: errors ``e_i ~ N(0, s_i)`` shared by
    neighbouring steps, genuine step variation ``eta ~ N(0, tau)``; shape (n_draws, n + 1)."""
    n = s.size - 1
    eta = rng.normal(0.0, tau, (n_draws, n)) if tau > 0 else np.zeros((n_draws, n))
    truth = np.concatenate([np.zeros((n_draws, 1)), np.cumsum(step + eta, axis=1)], axis=1)
    return truth + rng.normal(0.0, 1.0, (n_draws, n + 1)) * s


def test_mean_step_error_is_right_for_steps_that_share_plateaus():
    """Neighbouring steps share a plateau (anticorrelated errors): the windowed method's mean
    step error ``sqrt(s_first^2 + s_last^2) / n`` and the expected step variance behind both the
    genuine-scatter term and the irregular-steps warning are right (Monte Carlo, unequal
    errors). The warning used to take ``(sum - step_err[0]^2 / 2) / (n - 1)``: 20 % off here."""
    rng = np.random.default_rng(1)
    s = np.array([1.0, 1.0, 1.0, 3.0])  # n = 3 steps, one noisy end plateau
    p = _plateau_draws(rng, 40_000, s)
    steps = np.diff(p, axis=1)
    step_err = np.sqrt(s[:-1] ** 2 + s[1:] ** 2)
    observed = float(np.mean(np.var(steps, axis=1, ddof=1)))
    expected = _expected_step_variance(step_err, s[0], s[-1])
    assert observed == pytest.approx(expected, rel=0.03)  # 5.33
    old = (float(np.sum(step_err**2)) - float(step_err[0] ** 2) / 2) / 2  # 6.5
    assert abs(old / observed - 1.0) > 0.15
    # the stated error of the mean step matches the scatter of the mean steps
    means = (p[:, -1] - p[:, 0]) / 3
    _, _, _, stderr, _ = _mean_and_error(p[0], s)
    assert float(np.std(means)) == pytest.approx(math.sqrt(1 + 9) / 3, rel=0.03)
    # one draw's stderr adds its chance excess scatter; on average it stays near the truth
    stated = [_mean_and_error(row, s)[3] for row in p[:4000]]
    assert 0.9 < float(np.sqrt(np.mean(np.square(stated)))) / float(np.std(means)) < 1.3
    assert stderr is not None
    # an end's error unknown (a maximum whose parabola failed): the scatter, read as
    # anticorrelated; an inner one's: the mean does not see it, the ends' errors are used
    times = np.cumsum(20.0 + np.diff(rng.normal(0.0, 0.05, 16)))
    s_t = np.full(times.size, 0.05)
    s_t[0] = np.nan
    steps_t, _, _, err_t, var_t = _mean_and_error(times, s_t)
    assert err_t == _lag1_mean_error(steps_t) and math.isnan(var_t)
    assert err_t < float(np.std(steps_t, ddof=1) / math.sqrt(steps_t.size))
    s_t[0], s_t[3] = 0.05, np.nan
    _, _, _, err_t, var_t = _mean_and_error(times, s_t)
    assert var_t == 0.0 and err_t == pytest.approx(math.sqrt(2.0) * 0.05 / (times.size - 1))


@pytest.mark.parametrize("n", [8, 14, 29])
def test_conic_error_of_the_mean_accounts_for_shared_plateaus(n):
    """The conic method states no plateau error, so the mean step's error comes from the steps'
    scatter; ``std / sqrt(n)`` treats the steps as independent and, when the scatter is the
    plateaus' (anticorrelated steps), overstates the error by ~sqrt(n / 2). The lag-1 estimate
    is far less pessimistic then and never optimistic on average with a genuine variation."""
    rng = np.random.default_rng(n)
    s = np.ones(n + 1)
    for tau, lo, hi in ((0.0, 0.3, 0.8), (1.0, 0.6, 1.25), (3.0, 0.7, 1.25)):
        p = _plateau_draws(rng, 3000, s, tau=tau)
        steps = np.diff(p, axis=1)
        err = (p[:, -1] - p[:, 0]) / n - 23.0
        new = np.array([_lag1_mean_error(d) for d in steps])
        old = np.std(steps, axis=1, ddof=1) / math.sqrt(n)
        z_new = float(np.sqrt(np.mean((err / new) ** 2)))
        z_old = float(np.sqrt(np.mean((err / old) ** 2)))
        assert lo < z_new < hi, (tau, z_new)
        if tau == 0.0:  # old: RMS z 0.39 (n = 8) to 0.19 (n = 29), 2.6-5 times too pessimistic
            assert z_new > (1.3 if n >= 14 else 1.1) * z_old
    assert _lag1_mean_error([1.0]) is None
    assert _lag1_mean_error([2.0, 2.0, 2.0, 2.0]) == 0.0


def test_conic_error_on_a_clean_run(clean180, clean600):
    """On the clean run the conic steps are anticorrelated (lag-1 correlation ~ -0.5: the scatter
    is the plateaus'), and the stated error of the 3-minute mean covers its difference from the
    10-minute mean."""
    d = np.asarray(clean600.steps_deg)
    dc = d - d.mean()
    assert float(np.sum(dc[1:] * dc[:-1]) / np.sum(dc * dc)) < -0.3
    assert _lag1_mean_error(d) < 0.8 * float(np.std(d, ddof=1) / math.sqrt(d.size))
    diff = abs(clean180.precession_per_cycle_deg - clean600.precession_per_cycle_deg)
    assert diff < 3.0 * _lag1_mean_error(clean180.steps_deg)


@pytest.mark.parametrize("target_deg", [90.0, -90.0, 89.99, 90.01])
def test_plateau_at_plus_minus_90_degrees(target_deg):
    """A plateau exactly at the +-90 degree branch cut of the azimuth: the same steps."""
    traj = read_any(SAMPLE_PATH, units="mm")
    t, x, y = traj.t, traj.x, traj.y
    base = measure_arrays(t, x, y)
    for k in (0, 7, base.n_cycles):  # the first, a middle and the last plateau
        a = math.radians(target_deg - base.plateau_azimuth_deg[k])
        r = measure_arrays(t, x * math.cos(a) - y * math.sin(a), x * math.sin(a) + y * math.cos(a))
        assert r.n_cycles == base.n_cycles and r.warnings == base.warnings
        np.testing.assert_allclose(r.steps_deg, base.steps_deg, atol=1e-9)
        turned = r.plateau_azimuth_deg - base.plateau_azimuth_deg - math.degrees(a)
        np.testing.assert_allclose((turned + 90.0) % 180.0 - 90.0, 0.0, atol=1e-9)


# --------------------------------------------------------------------------- method choice


def test_auto_uses_conic_for_clean_simulations_and_windowed_for_data(spring, run600, clean180):
    clean = simulate("exact", lab_state(spring), spring, duration=180.0, sample_dt=0.02)
    r = measure_trajectory(clean)
    assert r.method == "conic"
    assert (
        r.precession_per_cycle_deg == clean180.precession_per_cycle_deg
    )  # the very same measurement
    w = measure_trajectory(clean, method="windowed")
    assert w.method == "windowed"
    # the two estimators agree on a clean run (the windowed one states ~0.005 deg)
    assert w.precession_per_cycle_deg == pytest.approx(clean180.precession_per_cycle_deg, abs=0.01)
    data = trajectory_from_arrays(**degrade(run600, duration=180.0, seed=9))
    d = measure_trajectory(data, warn=False)
    assert d.method == "windowed"
    # the per-step table: a +- column with numbers where the fit gives them, none for the conic
    # fit (which has no error per step) - and never a "nan"
    conic_cycles = r.table().split("cycle  plateau")[1]
    assert "+-" not in conic_cycles.splitlines()[0] and "no error per step" in conic_cycles
    windowed_cycles = d.table().split("cycle  plateau")[1]
    assert "+- (deg)" in windowed_cycles.splitlines()[0]
    assert "one standard error of the step" in windowed_cycles
    for table in (r.table(), w.table(), d.table()):
        assert "nan" not in table.lower()


@pytest.mark.parametrize("sample_dt", [0.05, 0.1, 0.2, 0.4])
def test_project_npz_at_any_sampling_is_measured_as_precession_does(tmp_path, sample_dt):
    """A stored simulation is measured by the conic fit at every sampling the conic fit takes
    (5-40 samples per swing here): 0.2 s (10 per swing) used to go to the windowed fit, so
    ``measure`` disagreed with ``precession`` between 0.1 s and 0.4 s, where it agreed."""
    traj = simulate("exact", duration=600.0, sample_dt=sample_dt)  # the paper's case
    npz = write_trajectory(traj, tmp_path / "run.npz")
    r = measure_trajectory(read_any(npz), warn=False)
    ref = measure_precession(traj)
    assert r.method == "conic"
    assert r.precession_per_cycle_deg == ref.precession_per_cycle_deg
    assert r.modulation_period_s == ref.modulation_period_s
    # the same numbers as bare data (no engine, no parameters): the data rule applies
    data = trajectory_from_arrays(traj.t, traj.x, traj.y, traj.z)
    expected = "conic" if sample_dt <= 0.1 else "windowed"
    if sample_dt < 0.4:
        assert measure_trajectory(data, warn=False).method == expected


def test_coarse_simulation_falls_back_to_the_conic_fit():
    """5 samples per swing: too few for the windowed model (third harmonic), fine for conic."""
    traj = simulate("exact", duration=600.0, sample_dt=0.4)  # the paper's case
    r = measure_trajectory(traj, warn=False)
    assert r.method == "conic" and any("could not run" in w for w in r.warnings)
    assert r.precession_per_cycle_deg == measure_precession(traj).precession_per_cycle_deg
    with pytest.raises(SwingSpringError, match="higher frame rate"):
        measure_trajectory(traj, method="windowed")


def test_conic_on_noisy_data_is_what_the_issue_describes(run600, clean180):
    """The paper's three-point fit on 30 fps data with 0.5 mm noise: far off (hence windowed)."""
    data = trajectory_from_arrays(**degrade(run600, duration=180.0, seed=10))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            conic = measure_trajectory(data, method="conic", warn=False)
        except SwingSpringError:
            return  # it may not even find the cycles
    windowed = measure_trajectory(data, method="windowed", warn=False)
    err_w = abs(windowed.precession_per_cycle_deg - clean180.precession_per_cycle_deg)
    err_c = abs(conic.precession_per_cycle_deg - clean180.precession_per_cycle_deg)
    assert err_c > 10 * err_w


def test_params_are_checked_against_the_data(run600):
    d = degrade(run600, duration=180.0, seed=11)
    good = _measure(d, params=lab_spring())
    assert not any("parameters" in w for w in good.warnings)
    bad = _measure(d, params=lab_spring(l=0.3))
    assert any("do not match the data" in w for w in bad.warnings)


# --------------------------------------------------------------------------- files and CLI


@pytest.fixture(scope="module")
def clip_csv(tmp_path_factory, run600):
    path = tmp_path_factory.mktemp("clips") / "clip.csv"
    return write_csv(path, degrade(run600, duration=180.0, seed=12))


def test_cli_table_json_and_plot(clip_csv, tmp_path, capsys):
    png = tmp_path / "clip.png"
    code, out, _ = run_cli(capsys, str(clip_csv), "--units", "mm", "--plot", str(png))
    assert code == 0
    assert "precession per cycle" in out and "modulation period" in out
    assert png.stat().st_size > 10_000
    assert not list(tmp_path.glob(".*part"))  # written atomically
    code, out, _ = run_cli(capsys, str(clip_csv), "--units", "mm", "--json")
    assert code == 0
    obj = json.loads(out)
    assert tuple(obj) == JSON_KEYS
    assert obj["method"] == "windowed" and obj["bounce_frequency_hz"] is None
    assert obj["gaps"]["count"] > 0 and obj["samples"] > 4000
    assert obj["centre_m"] == pytest.approx([0.0832, -0.0417], abs=3e-4)


def test_columns_units_and_delimiters(clip_csv, tmp_path):
    ref = read_any(clip_csv, units="mm")
    lines = clip_csv.read_text().splitlines()
    rows = [ln.split(",") for ln in lines[2:]]
    # a TSV with other names, times in ms, positions in cm, a title line above the header
    tsv = tmp_path / "clip.tsv"
    tsv.write_text(
        "mass A\nframe_time\tbob_x\tbob_y\n"
        + "\n".join(
            f"{1e3 * float(t):.1f}\t{float(x) / 10:.4f}\t{float(y) / 10:.4f}" for t, x, y in rows
        )
    )
    got = read_any(tsv, columns="frame_time,bob_x,bob_y", units="cm", time_units="ms")
    np.testing.assert_allclose(got.t, ref.t, atol=1e-4)
    np.testing.assert_allclose(got.pos[:, :2], ref.pos[:, :2], atol=1e-6)
    assert np.all(np.isnan(got.z))
    # units written in the header are used; semicolons with decimal commas; column numbers
    semi = tmp_path / "clip_semi.txt"
    semi.write_text(
        "Time [s];X (mm);Y (mm)\n"
        + "\n".join(
            f"{t.replace('.', ',')};{x.replace('.', ',')};{y.replace('.', ',')}" for t, x, y in rows
        )
    )
    np.testing.assert_allclose(read_any(semi).pos[:, :2], ref.pos[:, :2], atol=1e-9)
    np.testing.assert_allclose(read_any(semi, columns="1,2,3", units="mm").t, ref.t)


def test_project_files_are_read(spring, tmp_path, clean180):
    traj = simulate("exact", lab_state(spring), spring, duration=180.0, sample_dt=0.02)
    npz = write_trajectory(traj, tmp_path / "run.npz")
    r = measure_trajectory(read_any(npz))
    assert r.method == "conic" and r.precession_per_cycle_deg == clean180.precession_per_cycle_deg
    csv = write_trajectory(traj, tmp_path / "run.csv")
    back = read_any(csv)
    assert back.engine == "data" and np.all(np.isfinite(back.z)) and np.all(np.isfinite(back.vel))
    r = measure_trajectory(back, warn=False)
    assert r.precession_per_cycle_deg == pytest.approx(clean180.precession_per_cycle_deg, abs=0.01)
    assert r.tuning is not None


def test_shipped_sample_is_reproducible_and_measurable(tmp_path):
    """The README's sample file is what the script makes, and measures as documented."""
    from swingspring_mj.analysis.make_tracked_sample import make_sample

    again = make_sample(tmp_path / "again.csv")
    assert again.read_bytes() == SAMPLE_PATH.read_bytes()
    r = measure_trajectory(read_any(SAMPLE_PATH, units="mm"), warn=False)
    assert r.method == "windowed" and r.n_cycles == 14 and r.warnings == []
    assert r.precession_per_cycle_deg == pytest.approx(23.07, abs=0.05)


def test_from_arrays_python_api(run600):
    d = degrade(run600, duration=180.0, seed=13)
    traj = trajectory_from_arrays(d["t"], d["x"], d["y"])
    r = measure_trajectory(traj, warn=False)
    assert r.as_dict()["cycles"] == r.n_cycles
    assert json.loads(r.to_json())["method"] == "windowed"
    assert "precession per cycle" in r.table()


# --------------------------------------------------------------------------- bad input


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


_FRAMES = np.arange(9000) / 30.0  # 5 minutes at 30 fps
_GAPPED = _FRAMES[(_FRAMES < 20.0) | (_FRAMES >= 280.0)]


def _table(t, x, y):
    rows = (f"{a:.6f},{b:.6f},{c:.6f}" for a, b, c in zip(t, x, y, strict=True))
    return "t,x,y\n" + "\n".join(rows)


@pytest.mark.parametrize(
    ("name", "content", "expected"),
    [
        ("readme.csv", "just some words\nand more words\n", "is not a trajectory"),
        ("binary.csv", b"\x00\x01\x02binary", "binary"),
        ("nohead.csv", "a,b,c\n1,2,3\n" * 30, "no column named 't' or 'x' or 'y'"),
        ("few.csv", _table(np.arange(10) * 0.03, np.zeros(10), np.zeros(10)), "only 10 rows"),
        (
            "back.csv",
            _table([0.0, 0.1, 0.05, *list(np.arange(3, 40) * 0.1)], np.ones(40), np.ones(40)),
            "the time goes back at line 4",
        ),
        (
            "dup.csv",
            _table([0.0, 0.1, 0.1, *list(np.arange(3, 40) * 0.1)], np.ones(40), np.ones(40)),
            "duplicate time t = 0.1 s at lines 3 and 4",
        ),
        ("nan_t.csv", "t,x,y\n" + "nan,1,2\n" + "1,2,3\n" * 30, "has no time"),
        ("word.csv", "t,x,y\n" + "0,1,2\n" * 5 + "1,abc,3\n", "x = 'abc' is not a number"),
        ("garbage.npz", b"not a zip", "is not a swingspring .npz trajectory"),
        ("header.csv", "t,x,y\n", "holds a header (t,x,y) but no data rows"),
        ("onecol.csv", "t\n" + "0.1\n" * 30, "has a single column ('t')"),
        ("nohead1.csv", "0.1\n" * 30, "has no header line"),
        (
            "allnan.csv",
            "t,x,y\n" + "".join(f"{0.03 * i:.2f},nan,\n" for i in range(30)),
            "has only 0 rows with a time and a position (30 rows have a time but no position)",
        ),
        (
            "cells.csv",
            "t,x,y\n" + "".join(f"{0.03 * i:.2f},1\n" for i in range(30)),
            "30 rows have a time but no position",
        ),
        ("const.csv", _table(np.arange(40) * 0.03, np.ones(40), np.ones(40)), "no horizontal"),
        (
            "gap.csv",
            _table(_GAPPED, 0.05 * np.cos(4.9 * _GAPPED), 0.01 * np.sin(4.9 * _GAPPED)),
            "the record has a gap of 260 s (from t = 19.97 s to 280 s), 87 % of its length",
        ),
        ("drift.csv", _table(_FRAMES, 1e-3 * _FRAMES, 2e-3 * _FRAMES), "x and y do not swing"),
        (
            "commas.csv",  # decimal commas in a comma-delimited table: was "duplicate time t = 0"
            _table(_FRAMES, 0.05 * np.cos(4.9 * _FRAMES), 0.01 * np.sin(4.9 * _FRAMES))
            .replace(",", ";")
            .replace(".", ",")
            .replace(";", ","),
            "has 6 comma-separated fields but the header (t,x,y) names 3",
        ),
    ],
)
def test_bad_files_are_one_line_errors(tmp_path, capsys, name, content, expected):
    path = tmp_path / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    code, out, err = run_cli(capsys, str(path))
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("swingspring: error: ")
    assert expected in err


def test_times_in_milliseconds_without_their_unit_are_flagged(clip_csv, tmp_path, capsys):
    """Times in ms read as s: a swing period of ~1300 s, a pendulum of 400 km; a warning."""
    lines = clip_csv.read_text().splitlines()
    rows = [ln.split(",") for ln in lines[2:]]
    ms = tmp_path / "ms.csv"
    ms.write_text("t,x,y\n" + "\n".join(f"{1e3 * float(t):.1f},{x},{y}" for t, x, y in rows))
    code, out, _ = run_cli(capsys, str(ms), "--units", "mm")
    assert code == 0 and "if the times are not in seconds, give their unit" in out
    code, out, _ = run_cli(capsys, str(ms), "--units", "mm", "--time-units", "ms")
    assert code == 0 and "not in seconds" not in out


def test_missing_positions_are_dropped_frames(run600, tmp_path):
    d = degrade(run600, duration=180.0, seed=14)
    path = write_csv(tmp_path / "holes.csv", d)
    lines = path.read_text().splitlines()
    for i in range(10, 400, 37):  # blank out x or y in a few rows, as Tracker does
        t, x, y = lines[i].split(",")
        lines[i] = f"{t},,{y}" if i % 2 else f"{t},{x},NaN"
    path.write_text("\n".join(lines) + "\n")
    traj = read_any(path, units="mm")
    assert traj.n == len(lines) - 2 - 11
    r = measure_trajectory(traj, warn=False)
    assert any("11 of" in w and "dropped frames" in w for w in r.warnings)


def test_physically_unmeasurable_motions(spring, tmp_path, capsys):
    # fewer than two modulation cycles
    run = clean_run(spring, lab_state(spring), 40.0)
    short = write_csv(tmp_path / "short.csv", degrade(run, duration=35.0, seed=15))
    code, _, err = run_cli(capsys, str(short), "--units", "mm")
    assert code == 2 and "fewer than two modulation cycles" in err and "record at least" in err
    # pure bouncing: no swing plane
    bounce = clean_run(spring, InitialState((0.0, 0.0, 0.024), (0.0, 0.0, 0.0)), 181.0)
    path = write_csv(tmp_path / "bounce.csv", degrade(bounce, duration=180.0, keep_z=True))
    code, _, err = run_cli(capsys, str(path), "--units", "mm")
    assert code == 2 and "no horizontal swing" in err and "z oscillates" in err
    # a planar swing: measured, with a warning that it does not precess
    planar = clean_run(spring, InitialState((0.012, 0.0, 0.024), (0.0, 0.0, 0.0)), 181.0)
    path = write_csv(tmp_path / "planar.csv", degrade(planar, duration=180.0))
    code, out, _ = run_cli(capsys, str(path), "--units", "mm")
    assert code == 0 and "warning: the swing is planar" in out
    # a frame rate too low for the swing
    path = write_csv(tmp_path / "slow.csv", degrade(run, duration=35.0, fps=4))
    code, _, err = run_cli(capsys, str(path), "--units", "mm")
    assert code == 2 and "film at a higher frame rate" in err


def test_unknown_option_values(clip_csv, capsys, tmp_path):
    code, _, err = run_cli(capsys, str(clip_csv), "--columns", "t,x,nope")
    assert code == 2 and "no column 'nope'" in err and "its columns are: t, x, y" in err
    # the library speaks of quantities; the CLI adds the flag that sets them
    with pytest.raises(SwingSpringError, match="position unit 'inch' is not known") as exc:
        read_tabular(clip_csv, units="inch")
    assert "--" not in str(exc.value) and describe_error(exc.value).endswith("(set with --units)")
    with pytest.raises(SwingSpringError, match="time unit 'h' is not known") as exc:
        read_tabular(clip_csv, time_units="h")
    assert describe_error(exc.value).endswith("(set with --time-units)")
    with pytest.raises(SwingSpringError, match="method 'best' is not known") as exc:
        measure_trajectory(read_any(clip_csv, units="mm"), method="best")
    assert describe_error(exc.value).endswith("(set with --method)")
    code, _, err = run_cli(capsys, str(clip_csv), "--columns", "t,x")
    assert code == 2 and "3 or 4 names" in err and err.rstrip().endswith("(set with --columns)")
    code, _, err = run_cli(capsys, str(clip_csv), "--gravity", "9.81")
    assert code == 2 and "add --length" in err


def test_nan_and_repeated_times_in_arrays_are_errors_naming_the_sample():
    t = np.arange(100) * 0.03
    x = np.sin(t)
    x[17] = np.nan
    with pytest.raises(SwingSpringError, match=r"x\[17\] = nan is not finite: drop the samples"):
        measure_arrays(t, x, np.cos(t))
    t[5] = t[4]
    with pytest.raises(SwingSpringError, match=r"the time repeats t\[4\] = 0.12 s at t\[5\]"):
        measure_arrays(t, np.sin(t), np.cos(t))


def test_params_mismatch_speaks_of_quantities_not_flags(run600):
    bad = _measure(degrade(run600, duration=180.0, seed=11), params=lab_spring(l=0.3))
    (msg,) = [w for w in bad.warnings if "do not match" in w]
    assert "--" not in msg and "length l and gravity g" in msg


def test_project_npz_is_measured_as_precession_measures_it(tmp_path, capsys):
    """``auto`` picks the conic fit for the project's own clean run: ``measure FILE.npz`` gives
    the numbers of ``precession`` with the same engine and duration, bit for bit."""
    npz = tmp_path / "a.npz"
    assert cli_main(["simulate", "--engine", "exact", "--duration", "600", "--out", str(npz)]) == 0
    capsys.readouterr()
    code, out, _ = run_cli(capsys, str(npz), "--json")
    assert code == 0
    measured = json.loads(out)
    assert cli_main(["precession", "--engine", "exact", "--duration", "600", "--json"]) == 0
    reference = json.loads(capsys.readouterr().out)
    assert measured["method"] == "conic" and measured["warnings"] == []
    for key in (
        "precession_per_cycle_deg",
        "precession_steps_deg",
        "modulation_period_s",
        "cycles",
        "plateau_times_s",
        "plateau_azimuth_deg",
    ):
        assert measured[key] == reference[key], key


def test_cli_warnings_for_dropped_frames(run600, tmp_path, capsys):
    """NaN cells at the CLI: measured, with the dropped frames named in a warning (exit 0)."""
    path = write_csv(tmp_path / "nan.csv", degrade(run600, duration=180.0, seed=16))
    lines = path.read_text().splitlines()
    for i in range(10, 300, 29):
        t, _, y = lines[i].split(",")
        lines[i] = f"{t},nan,{y}"
    path.write_text("\n".join(lines) + "\n")
    code, out, err = run_cli(capsys, str(path), "--units", "mm", "--json")
    assert code == 0 and "left out as dropped frames" in err
    assert any("10 of" in w for w in json.loads(out)["warnings"])


def test_no_traceback_from_the_console(tmp_path):
    bad = _write(tmp_path / "bad.csv", "t,x,y\n0,1,2\n")
    proc = subprocess.run(
        [sys.executable, "-m", "swingspring_mj", "measure", str(bad)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1


# --------------------------------------------------------------------------- across springs


@pytest.mark.parametrize(("length", "tuning"), [(0.3, 0.99), (0.4, 1.01), (0.6, 1.005)])
def test_stated_uncertainty_is_calibrated_across_springs(length, tuning):
    """RMS(error / stated stderr) of the step and of the period within 0.7-1.3 on each of three
    lab springs, pooled over 15 fps / 1 mm / 10 % dropped, 30 fps / 0.3 mm / none and 60 fps /
    2 mm / 5 % (8 seeds each). The study (``analysis/study_tracked_calibration.py --seeds 200
    --first-seed 2000``) gives 0.98 / 0.92, 1.00 / 0.99 and 0.97 / 0.95 (step / period, each
    +-0.03; every cell 0.89-1.05, every mean z within 1.7 of its error of 0); before the
    plateau and maximum errors were the noise's (not the fits' misfit, with the overlap of the
    windows) and a chance excess of the steps' scatter was no longer added, 0.66 / 0.36, 0.87 /
    0.62 and 0.73 / 0.70."""
    from swingspring_mj.analysis.study_tracked_calibration import rms, z_scores

    res = z_scores(length, tuning, seeds=range(8))
    zs = np.concatenate([v[0] for v in res.values()])
    zp = np.concatenate([v[1] for v in res.values()])
    assert 0.7 <= rms(zs) <= 1.3
    assert 0.7 <= rms(zp) <= 1.3


def test_a_random_walk_of_minutes_is_not_told_to_record_longer(tmp_path, capsys):
    # 300 s of a 2-D random walk whose strongest motion has a 74 s period (4 per record): it was
    # told "record for at least a few minutes"
    rng = np.random.default_rng(6)
    t = np.arange(9000) / 30.0
    x, y = (np.cumsum(rng.normal(size=t.size)) * 1e-3 for _ in range(2))
    path = _write(tmp_path / "walk.csv", _table(t, x, y))
    code, out, err = run_cli(capsys, str(path))
    assert code == 2 and out == ""
    assert "random walk or a slow drift" in err and "a few minutes" not in err
    assert "over 300 s their strongest motion has a period of 74.1 s" in err
