"""The windowed measurement's cheaper parts give the numbers of what they replace.

* :func:`swingspring_mj.measure._peaks.find_peaks` finds the peaks (and prominences) of
  :func:`scipy.signal.find_peaks`, ties and plateaus included, without importing scipy;
* the coarse spectrum (:class:`~swingspring_mj.measure._tracked_fits._GridSpectrum`: an FFT 4x
  shorter and the bins around its peaks summed directly) finds the bin, and the frequency to
  rounding, of the zero-padded FFT it replaces, whenever the band holds a peak;
* measuring tracked data imports no scipy.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from swingspring_mj.measure._peaks import find_peaks
from swingspring_mj.measure._tracked_fits import _dft_bins, _GridSpectrum


def _series(rng: np.random.Generator, kind: int, n: int) -> np.ndarray:
    if kind == 0:
        return rng.standard_normal(n)
    if kind == 1:  # plateaus and ties
        return np.round(2.0 * rng.standard_normal(n))
    if kind == 2:  # a modulated oscillation with noise: an envelope's shape
        i = np.arange(n)
        return np.sin(i * rng.uniform(0.01, 0.5)) * (1 + 0.3 * np.sin(0.013 * i)) + 0.05 * (
            rng.standard_normal(n)
        )
    x = rng.standard_normal(n)  # NaN end a base, as in scipy
    x[rng.random(n) < 0.05] = np.nan
    return x


def test_peaks_are_scipys() -> None:
    from scipy.signal import find_peaks as scipy_find_peaks

    rng = np.random.default_rng(3)
    for trial in range(800):
        x = _series(rng, trial % 4, int(rng.integers(0, 300)))
        prominence = [None, 0.0, float(rng.uniform(0.0, 2.0))][trial % 3]
        distance = [None, 1, float(rng.uniform(1.0, 20.0)), int(rng.integers(1, 30))][
            (trial // 3) % 4
        ]
        want, wprops = scipy_find_peaks(x, prominence=prominence, distance=distance)
        got, props = find_peaks(x, prominence=prominence, distance=distance)
        assert np.array_equal(got, want), (trial, prominence, distance)
        if prominence is not None:
            assert np.array_equal(props["prominences"], wprops["prominences"])


def test_peaks_refuse_what_scipy_refuses() -> None:
    with pytest.raises(ValueError, match="distance"):
        find_peaks(np.zeros(5), distance=0.5)
    with pytest.raises(ValueError, match="1-D"):
        find_peaks(np.zeros((2, 3)))


def _full_fft_peak(t, us, fmin, fmax):
    """The replaced search: the peak bin of the 4x zero-padded FFT, parabola on its logs."""
    dt = float(np.median(np.diff(t)))
    grid = np.arange(t[0], t[-1], dt)
    nfft = 1 << math.ceil(math.log2(grid.size * 4))
    power = 0.0
    for u in us:
        ug = np.interp(grid, t, u)
        power = power + np.abs(np.fft.rfft(ug - ug.mean(), nfft)) ** 2
    freqs = np.fft.rfftfreq(nfft, dt)
    band = np.flatnonzero((freqs >= fmin) & (freqs <= fmax))
    i = band[int(np.argmax(power[band]))]
    a, b, c = np.log(power[i - 1 : i + 2] + 1e-300)
    shift = 0.5 * (a - c) / (a - 2.0 * b + c) if a - 2.0 * b + c < 0 else 0.0
    return i, float(i * freqs[1] + np.clip(shift, -0.5, 0.5) * freqs[1])


def test_dft_bins_are_the_fft_bins() -> None:
    rng = np.random.default_rng(5)
    for n in (7, 100, 1001, 4099):
        u = rng.standard_normal(n)
        nfft = 1 << math.ceil(math.log2(4 * n))
        k = rng.integers(0, nfft // 2 + 1, 12)
        want = np.fft.rfft(u, nfft)[k]
        assert np.allclose(_dft_bins(u, k, nfft), want, rtol=0, atol=1e-12 * np.sum(np.abs(u)))


@pytest.mark.parametrize("seed", range(6))
def test_coarse_spectrum_finds_the_full_ffts_peak(seed: int) -> None:
    """Swings (precessing, modulated, with a bounce seen in x, y or a drift), irregularly
    sampled with dropped frames: the same bin, the frequency to 1e-13, in the swing's band and
    in the half band where a bounce seen as the swing puts the swing itself."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(300, 30000))
    fps = rng.uniform(15.0, 240.0)
    t = np.cumsum(rng.uniform(0.9, 1.1, n) / fps)
    t = t[rng.random(n) > 0.05]
    f, fp = rng.uniform(0.3, 2.0), rng.uniform(0.001, 0.05)
    env = 1 + 0.7 * np.sin(2 * math.pi * t / rng.uniform(10.0, 60.0))
    x = env * np.cos(2 * math.pi * (f + fp) * t) + 0.3 * np.cos(2 * math.pi * (f - fp) * t)
    y = env * np.sin(2 * math.pi * (f + fp) * t)
    if seed % 3 == 1:  # the bounce of an oblique camera, stronger than the swing
        x = 0.6 * x + np.cos(4 * math.pi * f * t + 1.0)
    if seed % 3 == 2:  # a drift of the camera
        x = x + 0.01 * t
    us = [u + 0.05 * rng.standard_normal(t.size) for u in (x, y)]
    us = [u - u.mean() for u in us]
    dt = float(np.median(np.diff(t)))
    spectrum = _GridSpectrum(t, us, dt)
    span = t[-1] - t[0]
    i0, f0 = _full_fft_peak(t, us, 3.0 / span, 0.5 / dt)
    assert spectrum.peak_bin(3.0 / span, 0.5 / dt) == i0
    assert spectrum.peak_hz(3.0 / span, 0.5 / dt) == pytest.approx(f0, rel=1e-13, abs=0)
    if seed % 3 == 1:  # the swing in the half band of the bounce's peak
        i1, f1 = _full_fft_peak(t, us, 0.4 * f0, 0.6 * f0)
        assert spectrum.peak_bin(0.4 * f0, 0.6 * f0) == i1
        assert spectrum.peak_hz(0.4 * f0, 0.6 * f0) == pytest.approx(f1, rel=1e-13, abs=0)


def test_tracked_data_are_measured_without_scipy(tmp_path) -> None:
    """scipy.signal alone takes 1.4-1.8 s and 80 MB to import: measuring a table needs none."""
    code = (
        "import sys\n"
        "from swingspring_mj.cli.measure import sample_path\n"
        "from swingspring_mj.measure._files import measure_file\n"
        "r = measure_file(sample_path(), units='mm', warn=False)\n"
        "assert r.method == 'windowed' and r.n_cycles > 5, r.summary()\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] == 'scipy'))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=tmp_path
    )
    assert out.stdout.strip() == "[]", out.stdout


@pytest.mark.parametrize("seed", range(4))
def test_trim_mean_is_scipys_to_the_bit(seed: int) -> None:
    """The plateau azimuths' trimmed mean without scipy.stats: scipy's own partition and mean,
    so every reported step keeps its bits (sizes 1-400, with ties and outliers)."""
    from scipy.stats import trim_mean as scipy_trim_mean

    from swingspring_mj.measure._precession import _TRIM, trim_mean

    rng = np.random.default_rng(seed)
    for n in (*range(1, 25), 99, 100, 101, 400):
        a = rng.normal(size=n) * 10.0 ** rng.integers(-3, 3)
        a[rng.random(n) < 0.1] *= 50.0  # outliers
        a[: n // 4] = np.round(a[: n // 4], 1)  # ties
        assert trim_mean(a, _TRIM) == scipy_trim_mean(a, _TRIM)
    assert math.isnan(trim_mean(np.zeros(0), _TRIM))


def test_trajectories_are_measured_without_scipy_signal_or_stats(tmp_path) -> None:
    """A sweep worker measures every point's trajectory: scipy.signal and scipy.stats (0.5-1.2
    s of CPU to import) are not needed for it (scipy.integrate is, for the modulation engine)."""
    code = (
        "import sys, swingspring_mj as ss\n"
        "t = ss.simulate('mujoco', ss.PAPER_STATE, ss.PAPER_PARAMS, duration=400.0)\n"
        "r = ss.measure_precession(t)\n"
        "assert r.n_cycles >= 1, r.n_cycles\n"
        "print(sorted(m for m in sys.modules if m.startswith(('scipy.signal', 'scipy.stats'))))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=tmp_path
    )
    assert out.stdout.strip() == "[]", out.stdout
