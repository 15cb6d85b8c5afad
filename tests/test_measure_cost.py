"""The windowed measurement's cheaper parts give the numbers of what they replace.

* :func:`swingspring_mj.measure._peaks.find_peaks` finds the peaks (and prominences) of
  :func:`scipy.signal.find_peaks`, ties and plateaus included, without importing scipy;
* the coarse spectrum (:class:`~swingspring_mj.measure._tracked_fits._GridSpectrum`: an FFT 4x
  shorter and the bins around its peaks summed directly) finds the bin, and the frequency to
  rounding, of the zero-padded FFT it replaces, whenever the band holds a peak;
* measuring tracked data imports no scipy;
* with a z column: the bounce's window fits, solved together, are ``lstsq``'s one at a time
  (a near-singular window still by ``lstsq``); the bounce check keeps the full-length FFT's
  share of the band up to 2^18 grid samples and zero-pads beyond; 2M samples of z cost under
  150 MB more.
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


# --------------------------------------------------------------------------- the z column


def _loop_bounce(t, zc, omega, period, dt):
    """The replaced bounce frequency: ``lstsq`` on each window's samples, one at a time."""
    from swingspring_mj.measure._tracked import SAMPLES_PER_COLUMN

    half = max(period, 0.5 * SAMPLES_PER_COLUMN * 5 * dt)
    centres = np.arange(t[0] + half, t[-1] - half + 1e-12, 0.5 * period)
    lo = np.searchsorted(t, centres - half)
    hi = np.searchsorted(t, centres + half)
    ph, amp, tc = [], [], []
    w2 = 2.0 * omega
    for c, i0, i1 in zip(centres, lo, hi, strict=True):
        if i1 - i0 < 15:
            continue
        tt = t[i0:i1] - c
        r = tt / (2.0 * half)
        cc, ss = np.cos(w2 * tt), np.sin(w2 * tt)
        F = np.column_stack([np.ones_like(tt), cc, ss, r * cc, r * ss])
        coef = np.linalg.lstsq(F, zc[i0:i1], rcond=None)[0]
        p = (coef[1] - 1j * coef[2]) * np.exp(-1j * w2 * c)
        ph.append(np.angle(p))
        amp.append(abs(p))
        tc.append(c)
    if len(tc) < 4:
        return math.nan
    slope = np.polyfit(np.array(tc), np.unwrap(np.array(ph)), 1, w=np.array(amp))[0]
    return float((w2 + slope) / (2.0 * math.pi))


def _bouncing(rng: np.random.Generator, n: int, fps: float):
    """Uneven times with dropped frames and a gap, and a modulated bounce near 2 f with noise."""
    t = np.cumsum(rng.uniform(0.8, 1.2, n) / fps)
    t = t[rng.random(n) > 0.05]
    t[t.size // 2 :] += 10.0  # a gap of 10 s: windows of every length, some skipped
    f = rng.uniform(0.5, 1.5)
    fb = 2.0 * f * rng.uniform(0.97, 1.03)
    env = 1.0 + 0.8 * np.sin(2 * math.pi * t / rng.uniform(20.0, 60.0))
    z = 0.02 * env * np.cos(2 * math.pi * fb * t + 0.3) + 1e-3 * rng.standard_normal(t.size)
    return t, z - z.mean(), f


@pytest.mark.parametrize("seed", range(5))
def test_bounce_fits_solved_together_are_the_loops(seed: int, monkeypatch) -> None:
    """The windows' normal equations, solved in blocks (small blocks here, so that several
    and a short last one are used): each window's coefficients those of ``lstsq`` to 1e-12 of
    the window's largest, and the bounce frequency the loop's to 1e-14."""
    from swingspring_mj.measure import _tracked as tr

    monkeypatch.setattr(tr, "_BOUNCE_BLOCK_ROWS", 2000 + 977 * seed)
    rng = np.random.default_rng(seed)
    fps = float(rng.uniform(15.0, 240.0))
    t, zc, f = _bouncing(rng, int(rng.integers(3000, 20000)), fps)
    omega, period, dt = 2 * math.pi * f, 1.0 / f, float(np.median(np.diff(t)))
    want = _loop_bounce(t, zc, omega, period, dt)
    got = tr._bounce_frequency(t, zc, omega, period, dt)
    assert got == pytest.approx(want, rel=1e-14, abs=0)
    half = max(period, 0.5 * tr.SAMPLES_PER_COLUMN * 5 * dt)
    centres = np.arange(t[0] + half, t[-1] - half, 0.5 * period)
    lo, hi = np.searchsorted(t, centres - half), np.searchsorted(t, centres + half)
    keep = hi - lo >= 15
    assert not np.all(keep)  # the gap's windows are skipped
    centres, lo, hi = centres[keep], lo[keep], hi[keep]
    coef = tr._bounce_coefficients(t, zc, centres, lo, hi, 2 * omega, 2 * half)
    for j in range(0, centres.size, 7):
        tt = t[lo[j] : hi[j]] - centres[j]
        r = tt / (2 * half)
        cc, ss = np.cos(2 * omega * tt), np.sin(2 * omega * tt)
        F = np.column_stack([np.ones_like(tt), cc, ss, r * cc, r * ss])
        ref = np.linalg.lstsq(F, zc[lo[j] : hi[j]], rcond=None)[0]
        assert np.max(np.abs(coef[j] - ref)) <= 1e-12 * np.max(np.abs(ref))


def test_a_near_singular_bounce_window_is_fitted_by_lstsq() -> None:
    """A window whose samples crowd into a sliver of one bounce period (the normal equations
    would lose every digit there) gets ``lstsq``'s coefficients, to the bit."""
    from swingspring_mj.measure._tracked import _bounce_coefficients

    rng = np.random.default_rng(11)
    t = np.sort(np.concatenate([np.linspace(0.0, 10.0, 400), 5.0 + 1e-6 * rng.random(30)]))
    z = np.cos(4.0 * t) + 1e-3 * rng.standard_normal(t.size)
    centres = np.array([2.0, 5.0, 8.0])
    lo = np.searchsorted(t, centres - 1.0)
    hi = np.searchsorted(t, centres + 1.0)
    lo[1], hi[1] = np.searchsorted(t, 5.0), np.searchsorted(t, 5.0 + 1e-6)  # the crowd only
    assert hi[1] - lo[1] == 30
    coef = _bounce_coefficients(t, z, centres, lo, hi, 4.0, 2.0)
    tt = t[lo[1] : hi[1]] - centres[1]
    cc, ss = np.cos(4.0 * tt), np.sin(4.0 * tt)
    F = np.column_stack([np.ones_like(tt), cc, ss, tt / 2.0 * cc, tt / 2.0 * ss])
    assert np.array_equal(coef[1], np.linalg.lstsq(F, z[lo[1] : hi[1]], rcond=None)[0])
    assert np.all(np.isfinite(coef))


def test_smooth_length_is_the_next_5_smooth_number() -> None:
    from swingspring_mj.measure._tracked_fits import _smooth_length

    def smooth(m: int) -> bool:
        for p in (2, 3, 5):
            while m % p == 0:
                m //= p
        return m == 1

    want = [next(m for m in range(n, 2 * n + 2) if smooth(m)) for n in range(1, 2000)]
    assert [_smooth_length(n) for n in range(1, 2000)] == want
    assert _smooth_length(2061717) == 2073600  # the 2M-row table's grid (3 7 31 3167)
    assert _smooth_length(1 << 21) == 1 << 21


def _band_fraction(t, z, f_swing, nfft=None):
    """The replaced bounce check's share of the band: polyfit trend, FFT of the grid's length."""
    resid = z - np.polyval(np.polyfit(t - t[0], z, 1), t - t[0])
    dt = float(np.median(np.diff(t)))
    grid = np.arange(t[0], t[-1], dt)
    zg = np.interp(grid, t, resid)
    nfft = grid.size if nfft is None else nfft
    power = np.abs(np.fft.rfft(zg - zg.mean(), nfft)) ** 2
    freqs = np.fft.rfftfreq(nfft, dt)
    band = (freqs >= 1.5 * f_swing) & (freqs <= 2.5 * f_swing)
    return float(np.sum(power[band])) / float(np.sum(power[1:]))


@pytest.mark.parametrize("long", [False, True])
def test_no_bounce_reason_band_share(long: bool, monkeypatch) -> None:
    """Up to 2^18 grid samples the share of the band is the full-length FFT's to rounding (the
    note prints the same digits); beyond, the FFT is zero-padded to a 5-smooth length and the
    share moves by less than 1e-3 (here 2^12, to keep the test short)."""
    from swingspring_mj.measure import _tracked_fits as tf

    if long:
        monkeypatch.setattr(tf, "_EXACT_FFT_MAX", 1 << 12)
    rng = np.random.default_rng(4)
    n = 12_001  # uneven times: a grid length of no use to a plain FFT
    t = np.cumsum(rng.uniform(0.9, 1.1, n) / 30.0)
    f = 0.8
    swing = 2e-3 * np.cos(2 * math.pi * 2.02 * f * t) + 0.02 * np.cos(2 * math.pi * f * t)
    for z in (rng.normal(0.0, 5e-4, n), 1e-4 * t + rng.normal(0.0, 5e-4, n), swing):
        grid = np.arange(t[0], t[-1], float(np.median(np.diff(t)))).size
        assert tf._smooth_length(grid) != grid
        want = _band_fraction(t, z, f)
        reason = tf.no_bounce_reason(t, z, f)
        if not long:
            assert want < 0.5 and reason is not None and f"only {100 * want:.3g} %" in reason
            continue
        got = _band_fraction(t, z, f, tf._smooth_length(grid))
        assert abs(got - want) < 1e-3
        assert (reason is None) == (got >= 0.5)
    bounce = 0.02 * np.cos(2 * math.pi * 2.02 * f * t) + rng.normal(0.0, 5e-4, n)
    assert _band_fraction(t, bounce, f) > 0.9
    assert tf.no_bounce_reason(t, bounce, f) is None


def test_z_path_of_2m_samples_is_cheap(tmp_path) -> None:
    """The bounce check and frequency of 2M samples (an awkward grid length, 2 x 999953) add
    under 150 MB to the peak memory (an FFT of that length alone takes 250 MB more) and fit
    the windows together (no per-window lstsq)."""
    code = (
        "import math, resource, numpy as np\n"
        "from unittest import mock\n"
        "from swingspring_mj.measure import _tracked as tr\n"
        "rng = np.random.default_rng(2)\n"
        "t = 0.0009 + np.arange(2_000_002) * 0.005 + rng.uniform(-5e-4, 5e-4, 2_000_002)\n"
        "z = 0.02 * np.cos(2 * math.pi * 1.6 * t) + 5e-4 * rng.standard_normal(t.size)\n"
        "assert np.arange(t[0], t[-1], float(np.median(np.diff(t)))).size == 2 * 999953\n"
        "base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
        "assert tr.no_bounce_reason(t, z, 0.79) is None\n"
        "with mock.patch('numpy.linalg.lstsq', side_effect=AssertionError('a loop')):\n"
        "    fb = tr._bounce_frequency(t, z - z.mean(), 2 * math.pi * 0.79, 1 / 0.79, 0.005)\n"
        "assert abs(fb - 1.6) < 1e-6, fb\n"
        "print((resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - base) / 1024)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=tmp_path
    )
    assert float(out.stdout) < 150.0, out.stdout
