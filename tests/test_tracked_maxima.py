"""The maxima of the windowed envelope (issue 20): their times, hence the modulation period, do
not move with the sampling phase of the envelope.

The short windows' envelope keeps a small ripple at 2 and 4 times the swing frequency. On their
half-period grid it aliased to a slow offset, different at every maximum: single maxima moved
by 5-10 ms and noise-free periods by 0.6-1.4 ms per cycle at 30 fps, a bias of -0.64 and +0.66
of the stated error on two lab springs. Each maximum now comes from a grid of eight windows
per period around it, averaged over half a period, with a parabola centred on its own vertex.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from swingspring_mj import measure_precession
from swingspring_mj._engines import simulate
from swingspring_mj.analysis.make_tracked_sample import clean_run, degrade, lab_spring, lab_state
from swingspring_mj.measure._tracked import TrackedMeasurementWarning, measure_arrays
from swingspring_mj.measure._tracked_fits import _refine_max


def _peak(t: np.ndarray, ripple: float = 0.0) -> np.ndarray:
    """A symmetric peak at t = 0.3 s that is no parabola (a modulation's cosine, cycle 20 s),
    with a ripple at 1.6 Hz (a swing of 0.8 Hz) of ``ripple`` times its range."""
    return (
        1.0
        + 0.5 * np.cos(2.0 * math.pi * (t - 0.3) / 20.0)
        + ripple * np.cos(2.0 * math.pi * 1.6 * t)
    )


def test_vertex_does_not_move_with_the_sampling_phase():
    """On grids of five phases the vertex is the peak's to 1.6e-5 s (the soft edges on a fixed
    grid), where a parabola centred on the highest sample is off by -0.34 to +0.32 ms and moves
    with the phase."""
    step = 0.625 / 8  # 16 per swing period of 1.25 s
    half = 2.0  # the measurement's 10 % of a cycle
    new, old = [], []
    for phase in (0.0, 0.2, 0.45, 0.7, 0.95):
        t = np.arange(-60, 61) * step + phase * step
        s = _peak(t)
        i = int(np.argmax(s))
        new.append(_refine_max(t, s, float(t[i]), half)[0] - 0.3)
        # the old estimate: one parabola over the samples within +-half of the highest one
        sel = np.abs(t - t[i]) <= half
        c2, c1, _ = np.polyfit(t[sel] - t[i], s[sel], 2)
        old.append(t[i] - c1 / (2.0 * c2) - 0.3)
    assert np.max(np.abs(new)) < 3e-5
    assert np.ptp(old) > 10.0 * np.ptp(new)


def test_ripple_averaged_over_half_a_period_cancels():
    """A ripple at twice the swing frequency (0.3 % of the range; the envelope's reaches
    0.25 %) moves the vertex by up to 0.7 ms on a grid of eight per period unless the values
    are averaged over half a swing period (then within 0.09 ms: the soft edges on this coarser
    grid)."""
    step = 1.25 / 8
    plain, averaged = [], []
    for offset in (0.0, 0.03, 0.07, 0.11):
        t = np.arange(-60, 61) * step + offset
        s = _peak(t, ripple=3e-3)
        plain.append(_refine_max(t, s, 0.0, 2.0)[0] - 0.3)
        averaged.append(_refine_max(t, s, 0.0, 2.0, smooth=4)[0] - 0.3)
    assert np.max(np.abs(plain)) > 5e-4
    assert np.max(np.abs(averaged)) < 1.5e-4


def test_vertex_error_is_the_noise_propagated():
    """The stated error of the vertex, through the average and the parabola, matches its
    scatter over noise draws of independent values (RMS z within 0.85-1.15 over 400 draws)."""
    rng = np.random.default_rng(5)
    t = np.arange(-40, 41) * 0.1
    sigma = np.full(t.size, 0.01)
    z = []
    for _ in range(400):
        s = _peak(t) + rng.normal(0.0, 0.01, t.size)
        tv, err = _refine_max(t, s, 0.3, 2.0, sigma, 1e-9, smooth=4)  # windows that share nothing
        z.append((tv - 0.3) / err)
    assert 0.85 < float(np.sqrt(np.mean(np.square(z)))) < 1.15


@pytest.mark.parametrize(("length", "tuning"), [(0.3, 0.99), (0.4, 1.01), (0.6, 1.005)])
def test_noise_free_period_has_no_bias(length, tuning):
    """Noise-free 4-minute clips of the calibration's three springs at 30 fps (seed 0's frame
    times, and the same clip cut 0.37 s later: another phase of the window grid): the period
    within 0.3 ms of the conic measurement of the clean run, each maximum within 3 ms of its
    maximum. Measured: -0.02, +0.03, -0.01 ms (cut: -0.19, +0.06, -0.05), maxima within
    0.7-1.7 ms; before, +0.57, -1.41, +0.74 ms (cut: -1.17, +0.70, +0.33), maxima 7.6-12.9 ms
    off."""
    params = lab_spring(l=length, detuning=tuning)
    state = lab_state(params, x0=0.03 * length)
    clean = measure_precession(simulate("exact", state, params, duration=240.0, sample_dt=0.02))
    run = clean_run(params, state, 241.0)
    d = degrade(run, duration=240.0, fps=30, noise_m=0.0, drop=0.0, seed=0)
    for cut in (0.0, 0.37):
        keep = d["t"] >= cut
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", TrackedMeasurementWarning)
            r = measure_arrays(d["t"][keep], d["x"][keep], d["y"][keep])
        assert r.n_cycles == clean.n_cycles
        assert abs(r.modulation_period_s - clean.modulation_period_s) < 3e-4
        assert np.max(np.abs(r.plateau_times_s - clean.plateau_times_s)) < 3e-3
