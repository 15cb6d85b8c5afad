"""The estimators behind :mod:`swingspring_mj.measure._tracked` (its module docstring gives the
algorithm): the swing frequency from the spectrum, the windowed least-squares ellipse fits with
their azimuth errors, the unwrapping that noisy windows cannot throw, the refined maxima of the
envelope, and the mean of a sequence of steps that share their ends, with its standard error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swingspring_mj.core._errors import InputError

__all__ = [
    "BOUNCE_BAND",
    "BOUNCE_BAND_FRACTION",
    "RELIABLE_SIGMA_RAD",
    "no_bounce_reason",
    "swing_frequency_hz",
]

#: Azimuth standard error (rad) below which a window may move the unwrapping reference.
RELIABLE_SIGMA_RAD = math.radians(15.0)


#: Band (in units of the swing frequency) where the bounce of a swinging spring must lie.
BOUNCE_BAND = (1.5, 2.5)
#: Least part of the variance of ``z`` (its trend removed) that lies in :data:`BOUNCE_BAND`
#: for ``z`` to count as bouncing (white noise puts only ``f_swing / f_Nyquist`` there).
BOUNCE_BAND_FRACTION = 0.5


# --------------------------------------------------------------------------- frequency


#: Grid samples up to which :func:`no_bounce_reason` takes the FFT of the grid's own length;
#: a longer grid is zero-padded to a 5-smooth length (at most a few per cent longer). An awkward
#: length costs Bluestein's algorithm: 2M samples with a prime factor of 3167 took 0.7 s and
#: 250 MB more than 2^21 points. The padding moves the band's share of a noisy z by up to
#: about 1e-3 (the spectrum sampled at other frequencies); shorter records keep their value.
_EXACT_FFT_MAX = 1 << 18


def no_bounce_reason(t: NDArray, z: NDArray, f_swing: float) -> str | None:
    """Why ``z`` (m, shape (n,), at the times ``t``, s) shows no bounce near ``2 f_swing``
    (Hz), or None when it does.

    The trend (a straight line in time: a drifting camera, or a column that is the time
    itself) is removed; what is left must vary and hold at least
    :data:`BOUNCE_BAND_FRACTION` of its variance within :data:`BOUNCE_BAND` of the swing
    frequency (on the samples interpolated to their median interval; beyond
    :data:`_EXACT_FFT_MAX` of them, in the FFT zero-padded to a 5-smooth length). Pure noise, a
    constant and a slow drift do not: a bounce frequency fitted to them would be invented.
    """
    scale = max(float(np.max(np.abs(z))), 1e-300)
    resid = _detrended(t, z) if np.ptp(z) > 0 else z * 0.0
    rms = float(np.sqrt(np.mean(resid**2)))
    lo, hi = BOUNCE_BAND[0] * f_swing, BOUNCE_BAND[1] * f_swing
    where = f"near twice the swing frequency (2 x {f_swing:.4g} Hz)"
    if not np.all(np.isfinite(resid)) or rms <= 1e-9 * scale:
        return (
            f"z has no bounce {where}: it is constant or a straight line in time (rms "
            f"{1e3 * rms:.3g} mm about its trend); no bounce frequency or tuning is reported"
        )
    dt = float(np.median(np.diff(t)))
    grid = np.arange(t[0], t[-1], dt)
    zg = np.interp(grid, t, resid)
    del grid
    zg -= zg.mean()
    nfft = zg.size if zg.size <= _EXACT_FFT_MAX else _smooth_length(zg.size)
    part = np.fft.rfft(zg, nfft)
    del zg
    power = part.real**2 + part.imag**2
    del part
    freqs = np.fft.rfftfreq(nfft, dt)
    total = float(np.sum(power[1:]))
    band = (freqs >= lo) & (freqs <= hi)
    fraction = float(np.sum(power[band])) / total if total > 0 else 0.0
    if fraction >= BOUNCE_BAND_FRACTION:
        return None
    return (
        f"z has no bounce {where}: only {100 * fraction:.3g} % of its variation (rms "
        f"{1e3 * rms:.3g} mm about its trend) lies within {lo:.3g}-{hi:.3g} Hz, where a bounce "
        f"puts at least {100 * BOUNCE_BAND_FRACTION:.0f} %; no bounce frequency or tuning is "
        "reported (check that the z column is the bob's height)"
    )


def _detrended(t: NDArray, z: NDArray) -> NDArray:
    """``z`` less its least-squares straight line in ``t`` (the line through the means, with
    the slope of the centred sums: no (n, 2) design matrix)."""
    tc = t - float(np.mean(t))
    zm = float(np.mean(z))
    slope = float(np.dot(tc, z - zm)) / float(np.dot(tc, tc))
    tc *= slope
    tc += zm
    return np.subtract(z, tc, out=tc)


def _smooth_length(n: int) -> int:
    """The smallest ``2^a 3^b 5^c >= n``: a length the FFT handles without Bluestein's
    algorithm (within a few per cent of ``n``)."""
    best = 1 << max(0, (n - 1).bit_length())
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            # the least power of two that brings p35 to n or above
            m = p35 << max(0, (-(-n // p35) - 1).bit_length())
            best = min(best, m)
            p35 *= 3
        p5 *= 5
    return best


def _dft_power(t: NDArray, us: list[NDArray], f: float) -> float:
    e = np.exp(-2j * math.pi * f * t)
    return float(sum(abs(np.dot(u, e)) ** 2 for u in us))


#: The coarse spectrum of :class:`_GridSpectrum` holds every ``_COARSE``-th bin of the
#: zero-padded FFT (the padding is at least 4x, so its bins stay within the record's resolution).
_COARSE = 4
#: The bins around a coarse bin are searched one by one when it holds at least this fraction
#: of the band's highest coarse bin: a peak half a coarse bin (at most half the record's
#: resolution) from the nearest coarse bin keeps sinc^2(1/2) = 0.41 of its power there.
_NEAR_FRACTION = 0.25
#: A band whose highest coarse bin is below this many times their median holds no peak, only
#: noise (the highest of a million bins of white noise: about 20 times their median).
_PEAKED = 100.0
#: Coarse bins (the highest) searched around in a band with a peak, and in a band of noise,
#: whose highest bin is noise whichever it is (the half band of a spring without a bounce).
_MAX_NEAR = 64
_NOISE_NEAR = 4


def _dft_bins(u: NDArray, k: NDArray, nfft: int) -> NDArray:
    """``sum_n u_n exp(-2 pi i k n / nfft)`` for each bin ``k``: the bins ``k`` of
    ``np.fft.rfft(u, nfft)`` (``u`` shape (n,), real, ``k`` integer (m,)), to rounding.

    With ``n = b q + r`` the sum factorises into ``b x m`` and ``q x m`` phase tables and one
    matrix product with ``u`` as a ``q x b`` matrix (2M samples, 50 bins: 20 ms); the phases are
    reduced modulo ``nfft`` in integers, so they are exact before the exponential.
    """
    n = u.size
    k = np.asarray(k, dtype=np.int64)
    b = max(1, math.isqrt(n))
    q = n // b
    w = 2.0 * math.pi / nfft
    er = np.exp(-1j * w * ((np.arange(b, dtype=np.int64)[:, None] * k) % nfft))
    eq = np.exp(-1j * w * (((b * np.arange(q, dtype=np.int64))[:, None] * k) % nfft))
    head = u[: q * b].reshape(q, b)
    inner = head @ er.real + 1j * (head @ er.imag)  # (q, m)
    out = np.einsum("qm,qm->m", eq, inner)
    if q * b < n:
        nt = np.arange(q * b, n, dtype=np.int64)
        out += u[q * b :] @ np.exp(-1j * w * ((nt[:, None] * k) % nfft))
    return out


class _GridSpectrum:
    """The power ``sum_u |U(f)|^2`` of centred series on the median interval, searched for its
    peak as on the bins ``i df`` of their FFT zero-padded to at least 4x the record
    (``df = 1 / (nfft dt)``, a quarter of the record's resolution or finer).

    That FFT is not computed (2M samples: 2^23 points, 134 MB a spectrum). An FFT
    :data:`_COARSE` times shorter gives every fourth bin (the same frequencies: the record is
    still zero-padded); the bins of its highest lobes, where the peak must be, are then summed
    directly (:func:`_dft_bins`). The bin found and the powers around it are those of the full
    FFT to rounding (a few 1e-16 relative), so the peak frequency is the same to the last digit
    or two, at a quarter of the memory and a fifth of the time; one spectrum serves every band
    searched.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Times, s, increasing.
    us : list of ndarray, shape (n,)
        The series; each is interpolated onto ``t[0] + j dt`` and its mean removed.
    dt : float
        The grid's interval, s (the median sampling interval).
    """

    def __init__(self, t: NDArray, us: list[NDArray], dt: float) -> None:
        grid = np.arange(t[0], t[-1], dt)
        if grid.size < 8:
            raise InputError("the record is too short to estimate a frequency")
        self.nfft = 1 << math.ceil(math.log2(grid.size * 4))
        self.nbin = self.nfft // 2 + 1
        self.df = 1.0 / (self.nfft * dt)
        self.series = []
        for u in us:
            ug = np.interp(grid, t, u)
            ug -= ug.mean()
            self.series.append(ug)
        del grid
        # every _COARSE-th bin: bin j of the shorter FFT is bin _COARSE j of the long one
        self.coarse = np.zeros(self.nfft // _COARSE // 2 + 1)
        for ug in self.series:
            part = np.fft.rfft(ug, self.nfft // _COARSE)
            self.coarse += part.real**2 + part.imag**2
            del part
        self._power: dict[int, float] = {}  # fine bin -> power
        self._peaks: dict[tuple[int, int], int] = {}  # band (first, last bin) -> peak bin

    def power(self, bins: ArrayLike) -> NDArray:
        """The power at the (fine) ``bins``, summed directly (and remembered)."""
        bins = np.asarray(bins, dtype=np.int64)
        new = np.array(sorted({int(b) for b in bins} - set(self._power)), dtype=np.int64)
        if new.size:
            total = np.zeros(new.size)
            for ug in self.series:
                x = _dft_bins(ug, new, self.nfft)
                total += x.real**2 + x.imag**2
            self._power.update(zip(new.tolist(), total.tolist(), strict=True))
        return np.array([self._power[int(b)] for b in bins])

    def band(self, fmin: float, fmax: float) -> tuple[int, int]:
        """The first and last bins (``i df``, as ``numpy.fft.rfftfreq``) within ``[fmin, fmax]``."""
        df = self.df
        lo = max(0, math.ceil(fmin / df) - 1)
        while lo * df < fmin:
            lo += 1
        hi = min(self.nbin - 1, math.floor(fmax / df) + 1)
        while hi >= 0 and hi * df > fmax:
            hi -= 1
        if lo > hi:
            raise InputError("no frequency band to search: the record is too short")
        return lo, hi

    def peak_bin(self, fmin: float, fmax: float) -> int:
        """The bin of the highest power within ``[fmin, fmax]`` (Hz).

        The bins around every coarse bin that holds at least :data:`_NEAR_FRACTION` of the
        band's highest (the :data:`_MAX_NEAR` highest of them) are summed directly and the
        highest taken: the full FFT's bin whenever the band holds a peak. In a band of noise
        (:data:`_PEAKED`) only the :data:`_NOISE_NEAR` highest coarse bins are searched around:
        a bin of noise, not necessarily the full FFT's.
        """
        lo, hi = self.band(fmin, fmax)
        if (lo, hi) in self._peaks:
            return self._peaks[lo, hi]
        c = _COARSE
        j_lo, j_hi = -(-lo // c), hi // c  # the coarse bins inside the band
        if j_lo > j_hi:  # a band narrower than a coarse bin: all its bins
            bins = np.arange(lo, hi + 1)
        else:
            inside = self.coarse[j_lo : j_hi + 1]
            top = float(np.max(inside))
            # one coarse bin beyond each end too, so that a lobe across an end is seen
            e_lo, e_hi = max(j_lo - 1, 0), min(j_hi + 1, self.coarse.size - 1)
            near = np.flatnonzero(self.coarse[e_lo : e_hi + 1] >= _NEAR_FRACTION * top) + e_lo
            peaked = top >= _PEAKED * float(np.median(inside))
            most = _MAX_NEAR if peaked else _NOISE_NEAR
            if near.size > most:
                near = near[np.argsort(self.coarse[near], kind="stable")[-most:]]
            # the fine bins between each such coarse bin and its two neighbours
            bins = np.unique((c * near[:, None] + np.arange(1 - c, c)).ravel())
            bins = bins[(bins >= lo) & (bins <= hi)]
        self._peaks[lo, hi] = int(bins[int(np.argmax(self.power(bins)))])
        return self._peaks[lo, hi]

    def peak_hz(self, fmin: float, fmax: float) -> float:
        """Frequency (Hz) of the highest power within ``[fmin, fmax]``: its bin, refined by a
        parabola through the logarithms of the powers of it and its two neighbours."""
        i = self.peak_bin(fmin, fmax)
        if 0 < i < self.nbin - 1:
            a, b, c = np.log(self.power([i - 1, i, i + 1]) + 1e-300)
            den = a - 2.0 * b + c
            shift = 0.5 * (a - c) / den if den < 0 else 0.0
            return float(i * self.df + np.clip(shift, -0.5, 0.5) * self.df)
        return float(i * self.df)


def _peak_frequency(
    t: NDArray,
    us: list[NDArray],
    fmin: float,
    fmax: float,
    *,
    refine: bool = True,
    dt: float | None = None,
    spectrum: _GridSpectrum | None = None,
) -> float:
    """Frequency (Hz) of the largest spectral peak of ``us`` in ``[fmin, fmax]``.

    The peak of the zero-padded FFT of the data interpolated onto the median interval ``dt``
    (s; computed when not given) (parabolic interpolation between bins;
    :class:`_GridSpectrum`, or ``spectrum`` when it is already made of these series); with
    ``refine``, then maximised on the non-uniform DFT of the samples themselves (golden section
    within +-1 bin).
    """
    if spectrum is None:
        if dt is None:
            dt = float(np.median(np.diff(t)))
        spectrum = _GridSpectrum(t, us, dt)
    if not refine:
        return spectrum.peak_hz(fmin, fmax)
    i, df = spectrum.peak_bin(fmin, fmax), spectrum.df
    # Golden-section refinement on the samples themselves (no resampling), +-1 bin.
    lo_f, hi_f = max(i * df - df, 1e-9), i * df + df
    gr = (math.sqrt(5.0) - 1.0) / 2.0
    uc = [u - u.mean() for u in us]
    a, b = hi_f - gr * (hi_f - lo_f), lo_f + gr * (hi_f - lo_f)
    pa, pb = _dft_power(t, uc, a), _dft_power(t, uc, b)
    for _ in range(20):
        if pa > pb:
            hi_f, b, pb = b, a, pa
            a = hi_f - gr * (hi_f - lo_f)
            pa = _dft_power(t, uc, a)
        else:
            lo_f, a, pa = a, b, pb
            b = lo_f + gr * (hi_f - lo_f)
            pb = _dft_power(t, uc, b)
    return 0.5 * (lo_f + hi_f)


def swing_frequency_hz(
    t: ArrayLike,
    x: ArrayLike,
    y: ArrayLike,
    *,
    dt: float | None = None,
    spectrum: _GridSpectrum | None = None,
) -> float:
    """Coarse swing frequency of the horizontal motion, Hz (spectral peak of ``x`` and ``y``).

    Searches between 3 cycles per record and the Nyquist frequency of the median interval
    ``dt`` (s; computed from ``t`` when not given). :func:`measure_arrays` refines it from the
    phase of the fitted swing. ``spectrum``: the :class:`_GridSpectrum` of ``x, y`` on ``dt``,
    when the caller searches it again.
    """
    t = np.asarray(t, dtype=float)
    if dt is None:
        dt = float(np.median(np.diff(t)))
    span = float(t[-1] - t[0])
    return _peak_frequency(
        t,
        [np.asarray(x, float), np.asarray(y, float)],
        3.0 / span,
        0.5 / dt,
        refine=False,
        dt=dt,
        spectrum=spectrum,
    )


# --------------------------------------------------------------------------- window fits


#: Columns of the azimuth model (the first 7 of :func:`_basis`).
_NCOL = 7
#: Columns of the noise model: adds a quadratic change of amplitude and phase within the window,
#: so the residual is the tracking noise and not the motion's curvature (0.12 mm -> 0.015 mm RMS
#: on a noiseless 5 cm lab swing); not used for the azimuth, whose variance it would raise.
_NCOL_NOISE = 9
#: Columns the ``even`` model adds (cos 2 phi, sin 2 phi and their linear change).
_NEVEN = 4


@dataclass
class _Fits:
    tc: NDArray  # window centres, s
    M: NDArray  # (k, 2, 2): [[Ax, Bx], [Ay, By]]
    offset: NDArray  # (k, 2)
    az: NDArray  # azimuth, rad, in (-pi/2, pi/2]
    sigma: NDArray  # azimuth standard error, rad
    env: NDArray  # S = |M|_F, m
    rms: NDArray  # residual RMS of the noise model per coordinate (k, 2), m
    n: NDArray  # samples per window
    even: NDArray | None = None  # amplitude of the 2 omega terms per window (k,), m (with even)
    env_sigma: NDArray | None = None  # standard error of env from the noise alone, m


def _azimuth_and_error(M: NDArray, covAB: NDArray, s2: NDArray) -> tuple[NDArray, NDArray]:
    """Azimuth of ``C = M M^T`` and its linearised standard error.

    ``M`` (k, 2, 2), ``covAB`` (k, 2, 2): the ``(F^T F)^{-1}`` block of ``(A, B)`` (shared by x
    and y), ``s2`` (k, 2): residual variances of x and y.
    """
    ax, bx, ay, by = M[:, 0, 0], M[:, 0, 1], M[:, 1, 0], M[:, 1, 1]
    u = 2.0 * (ax * ay + bx * by)
    v = ax * ax + bx * bx - ay * ay - by * by
    az = 0.5 * np.arctan2(u, v)
    q = u * u + v * v
    with np.errstate(divide="ignore", invalid="ignore"):
        # d theta = (v du - u dv) / (2 q); du, dv per coefficient (module docstring)
        gx = (
            np.stack([(v * 2 * ay - u * 2 * ax), (v * 2 * by - u * 2 * bx)], axis=-1)
            / (2 * q)[:, None]
        )
        gy = (
            np.stack([(v * 2 * ax + u * 2 * ay), (v * 2 * bx + u * 2 * by)], axis=-1)
            / (2 * q)[:, None]
        )
        var = s2[:, 0] * np.einsum("ki,kij,kj->k", gx, covAB, gx) + s2[:, 1] * np.einsum(
            "ki,kij,kj->k", gy, covAB, gy
        )
    sigma = np.sqrt(np.where(np.isfinite(var) & (var >= 0), var, np.inf))
    return az, sigma


#: Samples (window x padded length) per block of :func:`_fit_windows`: the blocks' design
#: matrices stay a few MB whatever the record's length (2M samples: 8M window samples).
_BLOCK_ROWS = 1 << 17


class _Block:
    """Work arrays of one block of windows (:func:`_fit_windows`), allocated once and reused:
    fresh arrays of this size cost more in page faults than the arithmetic done in them."""

    def __init__(self, rows: int, length: int, columns: int = _NCOL_NOISE) -> None:
        shape = (rows, length)
        self.idx = np.empty(shape, dtype=np.intp)
        self.off = np.empty(shape, dtype=bool)
        self.tt = np.empty(shape)
        self.tmp = np.empty(shape)
        self.r = np.empty(shape)
        self.dtt = np.empty((rows, max(length - 1, 1)))
        # the design matrices (transposed) and the two coordinates below them
        self.A = np.empty((rows, columns + 2, length))
        self.AAt = np.empty((rows, columns + 2, columns + 2))

    def view(self, rows: int) -> _Block:
        """The first ``rows`` windows' part of every array (the last, shorter block)."""
        out = object.__new__(_Block)
        for name, arr in vars(self).items():
            setattr(out, name, arr[:rows])
        return out


def _basis(
    tt: NDArray, off: NDArray, omega: float, width: float, wk: _Block, even: bool = False
) -> NDArray:
    """Design matrices of the windowed model (module docstring, step 3), transposed, in
    ``wk.A[:, :m]``: ``tt = t - t_c`` (s) of a block of windows, shape (k, L) -> (k, m, L),
    ``m`` = 9 (13 with ``even``); zero where ``off`` (the padding, where ``tt`` is 0).

    With ``even``, ``cos 2 phi, sin 2 phi`` and their linear change in the window follow the
    third harmonic (columns 7-10): the bounce that an oblique camera adds to the apparent
    horizontal motion (a spring's own horizontal motion has only odd harmonics of the swing).
    """
    m = _NCOL_NOISE + _NEVEN * even
    F, tmp, r = wk.A[:, :m], wk.tmp, wk.r
    c, s = F[:, 1], F[:, 2]
    np.multiply(tt, omega, out=tmp)  # phi
    np.cos(tmp, out=c)
    np.copyto(c, 0.0, where=off)  # every other column is then 0 there too (sin 0 = 0, r = 0)
    np.sin(tmp, out=s)
    np.logical_not(off, out=F[:, 0])  # the constant, 1 in the window, 0 in its padding
    np.divide(tt, width, out=r)
    np.multiply(r, c, out=F[:, 3])
    np.multiply(r, s, out=F[:, 4])
    np.multiply(c, 4.0, out=tmp)  # cos 3 phi = c (4 c c - 3)
    np.multiply(tmp, c, out=tmp)
    np.subtract(tmp, 3.0, out=tmp)
    np.multiply(c, tmp, out=F[:, 5])
    np.multiply(s, 4.0, out=tmp)  # sin 3 phi = s (3 - 4 s s)
    np.multiply(tmp, s, out=tmp)
    np.subtract(3.0, tmp, out=tmp)
    np.multiply(s, tmp, out=F[:, 6])
    if even:
        np.multiply(c, c, out=tmp)  # cos 2 phi = 2 c c - 1 (-1 in the padding: zeroed)
        np.multiply(tmp, 2.0, out=tmp)
        np.subtract(tmp, 1.0, out=F[:, 7])
        np.copyto(F[:, 7], 0.0, where=off)
        np.multiply(s, c, out=tmp)  # sin 2 phi = 2 s c
        np.multiply(tmp, 2.0, out=F[:, 8])
        np.multiply(r, F[:, 7], out=F[:, 9])
        np.multiply(r, F[:, 8], out=F[:, 10])
    np.multiply(r, r, out=tmp)
    np.multiply(tmp, c, out=F[:, m - 2])
    np.multiply(tmp, s, out=F[:, m - 1])
    return F


def _fit_windows(
    t: NDArray,
    xy: NDArray,
    centres: NDArray,
    half: float,
    omega: float,
    period: float,
    even: bool = False,
    dt_med: float | None = None,
) -> _Fits:
    """Fit every window (the normal equations of all windows, a block of them at a time,
    each padded to the longest window with the padding weighted 0).

    A window is skipped (NaN) when it has fewer than ``max(3 x 9, half its nominal samples)``
    samples (``3 x 13`` with ``even``) or a hole longer than a third of a period (its phase
    would not be covered). ``even`` adds the ``2 omega`` terms of :func:`_basis` to both models.
    ``dt_med``: the median sampling interval (s), when the caller has it.
    """
    ncol, nnoise = _NCOL + _NEVEN * even, _NCOL_NOISE + _NEVEN * even
    k = centres.size
    lo = np.searchsorted(t, centres - half, side="left")
    hi = np.searchsorted(t, centres + half, side="left")
    nn = hi - lo
    if dt_med is None:
        dt_med = float(np.median(np.diff(t)))
    need = max(3 * nnoise, int(0.5 * 2.0 * half / dt_med))
    L = max(int(nn.max()) if k else 0, 1)
    first = np.where(nn > 0, t[np.minimum(lo, t.size - 1)] - (centres - half), 2.0 * half)
    last = np.where(nn > 0, (centres + half) - t[np.maximum(hi - 1, 0)], 2.0 * half)
    G9 = np.empty((k, nnoise, nnoise))
    b9 = np.empty((k, nnoise, 2))
    yy = np.empty((k, 2))
    ok = (nn >= need) & (first <= period / 3.0) & (last <= period / 3.0)
    # the padding of every window points one past the samples, at zero positions
    n = t.size
    xs = [np.append(xy[:, c], 0.0) for c in range(2)]
    tx = np.append(t, t[-1])
    step = max(1, _BLOCK_ROWS // L)
    work = _Block(min(step, k), L, nnoise)
    ar = np.arange(L)
    for j0 in range(0, k, step):
        j = slice(j0, min(j0 + step, k))
        wk = work if j.stop - j0 == step else work.view(j.stop - j0)
        idx, off, tt, A = wk.idx, wk.off, wk.tt, wk.A
        np.add(lo[j, None], ar[None, :], out=idx)
        np.greater_equal(idx, hi[j, None], out=off)
        np.copyto(idx, n, where=off)
        np.take(tx, idx, out=tt)
        np.subtract(tt, centres[j, None], out=tt)
        np.copyto(tt, 0.0, where=off)
        # the largest hole between samples inside the window (the edges' holes: above)
        if L > 1:
            np.subtract(tt[:, 1:], tt[:, :-1], out=wk.dtt)
            np.copyto(wk.dtt, 0.0, where=off[:, 1:])
            ok[j] &= wk.dtt.max(axis=1) <= period / 3.0
        _basis(tt, off, omega, 2.0 * half, wk, even)
        np.take(xs[0], idx, out=A[:, nnoise])
        np.take(xs[1], idx, out=A[:, nnoise + 1])
        # one product gives the normal matrix F^T F, the right-hand sides F^T u and u.u
        np.matmul(A, np.swapaxes(A, 1, 2), out=wk.AAt)
        G9[j] = wk.AAt[:, :nnoise, :nnoise]
        b9[j] = wk.AAt[:, :nnoise, nnoise:]
        yy[j] = np.diagonal(wk.AAt[:, nnoise:, nnoise:], axis1=1, axis2=2)
    eye = np.eye(nnoise)
    G9[~ok] = eye  # keep the batched solves regular; these windows are discarded
    G7 = G9[:, :ncol, :ncol]
    inv7 = np.linalg.inv(G7)
    coef7 = inv7 @ b9[:, :ncol, :]
    coef9 = np.linalg.solve(G9, b9)
    # residual sums of squares of least-squares fits: y.y - coef.b
    rss7 = np.maximum(yy - np.einsum("kic,kic->kc", coef7, b9[:, :ncol, :]), 0.0)
    rss9 = np.maximum(yy - np.einsum("kic,kic->kc", coef9, b9), 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        s2 = rss7 / (nn - ncol)[:, None]
        noise2 = rss9 / (nn - nnoise)[:, None]
    M = np.transpose(coef7[:, 1:3, :], (0, 2, 1)).copy()  # rows x, y; columns A (cos), B (sin)
    off = coef7[:, 0, :].copy()
    cov = inv7[:, 1:3, 1:3]
    M[~ok] = np.nan
    off[~ok] = np.nan
    s2[~ok] = np.nan
    noise2[~ok] = np.nan
    # The random error is the noise's: the residual variance of the 9-column model (with the
    # curvature terms), not the 7-column fit's, whose residuals on a clean motion are mostly its
    # own deterministic misfit (plateau azimuths of a 0.3 mm clip were stated 2-5x too uncertain).
    var = np.minimum(s2, noise2)
    az, sigma = _azimuth_and_error(M, cov, var)
    sigma[~ok] = np.inf
    az[~ok] = np.nan
    env = np.sqrt(np.sum(np.where(ok[:, None, None], M, 0.0) ** 2, axis=(1, 2)))
    env[~ok] = np.nan
    amp2 = None
    if even:
        amp2 = np.sqrt(np.sum(coef7[:, _NCOL : _NCOL + 2, :] ** 2, axis=(1, 2)))  # at t_c
        amp2[~ok] = np.nan
    with np.errstate(divide="ignore", invalid="ignore"):
        # S = |M|_F: dS = sum_c (A_c dA_c + B_c dB_c) / S, (A_c, B_c) of coordinate c with
        # covariance var_c (F^T F)^-1 (the (A, B) block)
        g = M / env[:, None, None]  # (k, 2 coords, 2 coefs)
        env_var = np.einsum("kci,kij,kcj->k", g, cov, g * var[:, :, None])
    env_sigma = np.sqrt(np.where(ok, env_var, np.nan))
    return _Fits(centres, M, off, az, sigma, env, np.sqrt(noise2), nn, amp2, env_sigma)


def _unwrap_robust(az: NDArray, sigma: NDArray) -> NDArray:
    """Unwrap ``az`` (mod pi) against the last reliable value (module docstring, step 4)."""
    out = np.full_like(az, np.nan)
    ok = np.isfinite(az)
    reliable = ok & (sigma < RELIABLE_SIGMA_RAD)
    if not np.any(reliable):
        return out
    start = int(np.argmax(reliable))
    for direction in (1, -1):
        ref = az[start]
        rng = range(start, az.size) if direction == 1 else range(start, -1, -1)
        for j in rng:
            if not ok[j]:
                continue
            val = az[j] + math.pi * round((ref - az[j]) / math.pi)
            out[j] = val
            if reliable[j]:
                ref = val
    return out


def _refine_frequency(fits: _Fits, unwrapped: NDArray, omega: float) -> float:
    """Correct ``omega`` by the drift of the phase of the major-axis oscillation."""
    ok = np.isfinite(unwrapped) & (fits.sigma < RELIABLE_SIGMA_RAD)
    if ok.sum() < 4:
        return omega
    th = unwrapped[ok]
    M = fits.M[ok]
    # component along the major axis: p = u.(A) - i u.(B); its phase drifts at (omega_true - omega)
    ua = np.cos(th) * M[:, 0, 0] + np.sin(th) * M[:, 1, 0]
    ub = np.cos(th) * M[:, 0, 1] + np.sin(th) * M[:, 1, 1]
    tc = fits.tc[ok]
    # Each window's phase origin is its centre t_c: u(t) = Re[p e^{i omega (t - t_c)}], and for a
    # swing at omega' the fitted p turns as e^{i omega' t_c}; p e^{-i omega t_c} turns at the
    # small rate omega' - omega, which the regression measures.
    phase = np.unwrap(np.angle((ua - 1j * ub) * np.exp(-1j * omega * tc)))
    w = np.hypot(ua, ub)
    slope = np.polyfit(tc, phase, 1, w=w)[0]
    return omega + float(slope)


# --------------------------------------------------------------------------- maxima


#: Envelope windows per swing period on the fine grid around each maximum
#: (:func:`_refine_maxima`). The windowed envelope keeps a ripple at 2 and 4 times the swing
#: frequency (92-96 and 4-8 % of its power, up to 0.25 % of the modulation's range): on the
#: half-period grid of the short windows it aliases to a slow offset, different at every maximum,
#: that moved single maxima by 5-16 ms and noise-free periods by up to 2.5 ms (issue 20).
PEAK_GRID_PER_PERIOD = 8
#: Windows of the fine grid averaged into each envelope value: half a swing period, so the
#: ripple at 2, 4 and 6 times the swing frequency cancels.
PEAK_RIPPLE_AVERAGE = PEAK_GRID_PER_PERIOD // 2
#: Vertex iterations of :func:`_refine_max` (each moves the window onto the last vertex).
_VERTEX_PASSES = 20


def _refine_max(
    tc: NDArray,
    s: NDArray,
    centre: float,
    half: float,
    s_sigma: NDArray | None = None,
    window_s: float | None = None,
    smooth: int = 1,
) -> tuple[float, float]:
    """Vertex time (s) of a least-squares parabola of ``s`` (m) over a window of ``+-half``
    (s) centred on that vertex, and its standard error (NaN when no parabola with a maximum
    inside the window fits).

    ``tc`` (n,): the times of ``s``, evenly spaced (s). ``s`` is first averaged over
    ``smooth`` neighbouring values (times: the mean of theirs). The window starts centred on
    ``centre`` and moves onto each vertex until the vertex is its centre; its edges are soft
    (a value's weight ramps from 1 to 0 over one interval across them, so the vertex moves
    continuously with the window). A window centred on a sample instead puts the vertex off
    centre by up to half an interval, differently at every maximum, and the parabola's misfit
    to a peak that is no parabola then moves the vertex with the sampling phase.

    With ``s_sigma`` (the noise's standard error of each ``s``, m) and ``window_s`` (the length
    of the windows ``s`` comes from, s) the error is the noise's, propagated through the
    average and the fit with the correlation of overlapping windows (``1 - |dt| / window_s``:
    the share of samples two windows have in common): the parabola's own residuals are mostly
    its misfit to the peak, the same in every cycle, and stated the period 2-4x too uncertain.
    Without them, the fit's covariance.
    """
    tc = np.asarray(tc, dtype=float)
    s = np.asarray(s, dtype=float)
    k = max(int(smooth), 1)
    kernel = np.full(k, 1.0 / k)
    tm = np.convolve(tc, kernel, mode="valid")
    sm = np.convolve(s, kernel, mode="valid")  # local: a NaN spoils k values only
    finite = np.isfinite(sm)
    dt = float(tm[-1] - tm[0]) / (tm.size - 1) if tm.size > 1 else math.inf
    fail = (float(centre), math.nan)
    vertex = float(centre)
    for _ in range(_VERTEX_PASSES):
        sel = np.flatnonzero((np.abs(tm - vertex) <= half + dt) & finite)
        if sel.size < 5:
            return fail
        tt = tm[sel] - vertex
        w = np.clip((half - np.abs(tt)) / dt + 0.5, 0.0, 1.0)
        X = np.stack([tt * tt, tt, np.ones_like(tt)], axis=1)
        Xw = X * w[:, None]
        A = np.linalg.solve(X.T @ Xw, Xw.T)  # weighted least squares: coef = A s
        c2, c1, c0 = A @ sm[sel]
        if c2 >= 0.0:
            return fail
        tv = -c1 / (2.0 * c2)
        if abs(tv) > half:
            return fail
        vertex += tv
        if abs(tv) <= 1e-6 * dt:
            break
    g = np.array([c1 / (2.0 * c2 * c2), -1.0 / (2.0 * c2), 0.0])
    if s_sigma is not None and window_s is not None:
        # coef = G s on the values before the average: each row of A spread over its k values
        Aq = np.zeros((3, sm.size))
        Aq[:, sel] = A
        G = np.stack([np.convolve(row, kernel, mode="full") for row in Aq])
        used = np.flatnonzero(np.any(G != 0.0, axis=0))
        sig = np.asarray(s_sigma, dtype=float)[used]
        if np.all(np.isfinite(sig)):
            ti = tc[used]
            corr = np.clip(1.0 - np.abs(ti[:, None] - ti[None, :]) / window_s, 0.0, None)
            Gu = G[:, used]
            var = float(g @ (Gu @ (corr * np.outer(sig, sig)) @ Gu.T) @ g)
            return vertex, math.sqrt(max(var, 0.0))
    resid = sm[sel] - X @ np.array([c2, c1, c0])
    cov = A @ A.T * float(w @ resid**2) / max(sel.size - 3, 1)
    var = float(g @ cov @ g)
    return vertex, math.sqrt(max(var, 0.0))


def _refine_maxima(
    t: NDArray,
    xy: NDArray,
    fits: _Fits,
    peaks: NDArray,
    half: float,
    omega: float,
    window_half: float,
    even: bool = False,
    dt_med: float | None = None,
) -> tuple[NDArray, NDArray]:
    """The refined times of the envelope's maxima and their standard errors, s (NaN error
    where the parabola fails; the time is then the short window's).

    ``fits``: the short windows (every half period, half-length ``window_half``, s, at
    ``omega``, rad/s, with the ``even`` terms if set); ``peaks``: the indices of the windows at
    the envelope's maxima. Around each, windows are fitted in between the short ones, on a grid
    of :data:`PEAK_GRID_PER_PERIOD` per swing period (every ``PEAK_GRID_PER_PERIOD / 2``-th is
    a short window, reused) over ``+-half`` plus what the average and the search need; their
    envelope, averaged over half a period (:data:`PEAK_RIPPLE_AVERAGE` windows: the ripple
    cancels), gives the vertex of a parabola over ``+-half`` (s) centred on itself
    (:func:`_refine_max`). A vertex that leaves the grid's reach (more than a quarter period
    from where it started) gets a new grid around the short window nearest it, twice at most.
    """
    period = 2.0 * math.pi / omega
    per_hop = PEAK_GRID_PER_PERIOD // 2  # fine steps per short-window hop (half a period)
    step = period / PEAK_GRID_PER_PERIOD
    reach = 0.25 * period  # how far the vertex may move from the grid's centre
    # the soft window's edge interval, the average's half span and the reach, beyond +-half
    extra = step + 0.5 * (PEAK_RIPPLE_AVERAGE - 1) * step + reach
    n_side = math.ceil((half + extra) / step)
    m = np.arange(-n_side, n_side + 1)
    own = m % per_hop == 0  # the grid points that are short windows
    tmax = fits.tc[peaks].astype(float)
    err = np.full(tmax.size, math.nan)
    centre_idx = np.asarray(peaks, dtype=np.intp).copy()
    todo = np.arange(tmax.size)
    for _ in range(3):
        if todo.size == 0:
            break
        # the short windows' own values where they exist; the points in between are fitted
        idx = centre_idx[todo, None] + m[None, own] // per_hop
        inside = (idx >= 0) & (idx < fits.tc.size)
        grid = fits.tc[centre_idx[todo], None] + step * m[None, :]
        env = np.full(grid.shape, np.nan)
        sig = np.full(grid.shape, np.nan)
        env[:, own] = np.where(inside, fits.env[np.clip(idx, 0, fits.tc.size - 1)], np.nan)
        sig[:, own] = np.where(inside, fits.env_sigma[np.clip(idx, 0, fits.tc.size - 1)], np.nan)
        new = np.broadcast_to(~own[None, :], grid.shape).copy()
        new[:, own] = ~inside
        part = _fit_windows(t, xy, grid[new], window_half, omega, period, even, dt_med)
        env[new], sig[new] = part.env, part.env_sigma
        again = []
        for row, j in enumerate(todo):
            start = float(grid[row, n_side])
            tv, te = _refine_max(
                grid[row], env[row], start, half, sig[row], 2.0 * window_half, PEAK_RIPPLE_AVERAGE
            )
            tmax[j], err[j] = tv, te
            if math.isfinite(te) and abs(tv - start) > reach:
                nearest = int(np.argmin(np.abs(fits.tc - tv)))
                if nearest != centre_idx[j]:
                    centre_idx[j] = nearest
                    again.append(j)
        todo = np.array(again, dtype=np.intp)
    return tmax, err


def _expected_step_variance(step_err: NDArray, s_first: float, s_last: float) -> float:
    """Expected sample variance (ddof=1) of steps that vary only by their plateaus' errors.

    ``step_err`` (n,): ``sqrt(s_i^2 + s_{i+1}^2)``; ``s_first``, ``s_last``: the end plateaus'
    errors. Consecutive steps share a plateau (covariance ``-s_i^2``), so the sum of squares
    about the mean loses ``n Var(mean) = (s_first^2 + s_last^2) / n``, not ``sum / n``.
    """
    n = step_err.size
    return (float(np.sum(step_err**2)) - float(s_first**2 + s_last**2) / n) / (n - 1)


#: Standard errors of its own null scatter by which the steps' lag-structure excess
#: (:func:`_lag_excess`) must exceed 0 to count as a genuine step-to-step variation.
VARIATION_SIGNIFICANCE = 2.0


def _lag_excess(steps: NDArray, s: NDArray) -> tuple[float, float, float]:
    """The statistic behind the genuine-variation term of :func:`_mean_and_error`.

    ``steps`` (n,): ``p_{i+1} - p_i``; ``s`` (n + 1,): the errors of the ``p``. A step is
    ``mu + eta_i + e_{i+1} - e_i``: a genuine variation ``eta`` (variance ``tau^2``) and the
    independent errors ``e`` of the two plateaus it joins, so neighbouring steps have
    covariance ``-s_{i+1}^2``. The lag-0 and lag-1 sums of the centred steps ``c``,
    ``Q = (sum c_i^2 + 2 sum c_i c_{i+1}) / (n - 1)``, cancel the plateaus' share to the ends:
    ``E[Q] = tau^2 + E_0`` with ``E_0`` of order ``s^2 / n``, whatever the errors' scale. The
    excess of the steps' variance over the stated errors instead grows with any misstatement
    of them: at 100 cycles a 5 % underestimate of the maxima's time errors (2 mm noise) made
    it significant on 15 % of clips, which then stated the period ~6x too uncertain.

    Returns ``(Q, E_0, sd_0)``: the statistic and its mean and standard deviation without a
    genuine variation, for Gaussian ``e`` (exact: ``Q`` is a quadratic form ``e^T K e``, ``K``
    banded plus rows and columns at the two ends, so ``E = sum K_ii s_i^2`` and ``Var = 2 sum
    K_ij^2 s_i^2 s_j^2`` cost O(n)).
    """
    n = steps.size
    c = steps - float(np.mean(steps))
    q = (float(np.sum(c * c)) + 2.0 * float(np.sum(c[1:] * c[:-1]))) / (n - 1)
    e0, var0 = _lag_form_moments(s)
    return q, e0 / (n - 1), math.sqrt(max(var0, 0.0)) / (n - 1)


def _lag_form_moments(s: NDArray) -> tuple[float, float]:
    """Mean and variance of ``sum c_i^2 + 2 sum c_i c_{i+1}`` (``c``: the centred steps of
    ``p = e``, ``e_i ~ N(0, s_i^2)`` independent, ``s`` shape (n + 1,), n >= 2).

    With ``d = D e`` (``(D e)_i = e_{i+1} - e_i``), ``W = I + T`` (``T``: ones beside the
    diagonal), ``u = (-1, 0, ..., 0, 1)``, ``w = W 1`` and ``c = (D - 1 u^T / n) e``, the form
    is ``e^T K e``, ``K = D^T W D - (g u^T + u g^T) / n + (1^T w) u u^T / n^2``, ``g = D^T w``:
    a pentadiagonal matrix plus entries in the rows and columns 0 and n only.
    """
    s2 = np.asarray(s, dtype=float) ** 2
    big = s2.size
    n = big - 1
    # the band of D^T W D: sum d_i^2 + 2 sum d_i d_{i+1}, as e^T K e with K symmetric
    k0 = np.zeros(big)
    k1 = np.zeros(max(big - 1, 0))  # K[i, i + 1]
    k2 = np.zeros(max(big - 2, 0))  # K[i, i + 2]
    k0[:-1] += 1.0
    k0[1:] += 1.0
    k1 -= 1.0
    if n >= 2:
        k1[1:] += 1.0
        k1[:-1] += 1.0
        k0[1:-1] -= 2.0
        k2 -= 1.0
    w = np.ones(n)
    w[1:] += 1.0
    w[:-1] += 1.0
    g = np.zeros(big)
    g[1:] += w
    g[:-1] -= w
    u = np.zeros(big)
    u[0], u[n] = -1.0, 1.0
    omega = float(np.sum(w))

    def row(i: int) -> NDArray:
        """Row ``i`` of K (0 or n), dense."""
        r = -(g[i] * u + u[i] * g) / n + omega * u[i] * u / n**2
        r[i] += k0[i]
        for k, band in ((1, k1), (2, k2)):
            if i + k <= n:
                r[i + k] += band[i]
            if i - k >= 0:
                r[i - k] += band[i - k]
        return r

    r0, rn = row(0), row(n)
    mean = float(np.sum(k0[1:-1] * s2[1:-1])) + r0[0] * s2[0] + rn[n] * s2[n]
    # sum_ij K_ij^2 s_i^2 s_j^2: rows 0 and n in full, their columns in the rows between, and
    # the band among the rows between
    inner = s2[1:-1]
    total = s2[0] * float(np.sum(r0**2 * s2)) + s2[n] * float(np.sum(rn**2 * s2))
    total += float(np.sum((r0[1:-1] ** 2 * s2[0] + rn[1:-1] ** 2 * s2[n]) * inner))
    total += float(np.sum(k0[1:-1] ** 2 * inner**2))
    total += 2.0 * float(np.sum(k1[1:-1] ** 2 * inner[:-1] * inner[1:]))
    total += 2.0 * float(np.sum(k2[1:-1] ** 2 * inner[:-2] * inner[2:]))
    return mean, 2.0 * total


def _mean_and_error(p: NDArray, s: NDArray) -> tuple[NDArray, NDArray, float, float | None, float]:
    """Steps of the sequence ``p`` with errors ``s``, the mean step with its stderr, and the
    genuine variation's variance added to it (0 when the steps' scatter is their errors';
    NaN when an end's error is unknown).

    The mean is ``(p_last - p_first) / n``: its error is the end plateaus' ``sqrt(s_first^2 +
    s_last^2) / n``. A genuine step-to-step variation ``tau^2`` (:func:`_lag_excess`) adds
    ``tau^2 / n`` when it exceeds 0 by :data:`VARIATION_SIGNIFICANCE` of its null scatter.
    """
    steps = np.diff(p)
    n = steps.size
    step_err = np.sqrt(s[:-1] ** 2 + s[1:] ** 2)
    mean = float((p[-1] - p[0]) / n)
    if not (math.isfinite(float(s[0])) and math.isfinite(float(s[-1]))):
        # an end's error unknown (a maximum whose parabola failed): from the scatter, which
        # is anticorrelated like the errors (neighbouring steps share an end)
        return steps, step_err, mean, _lag1_mean_error(steps), math.nan
    var_meas = float(s[0] ** 2 + s[-1] ** 2) / n**2
    excess = 0.0
    if n >= 3:  # two centred steps sum to zero: their lag sums carry nothing
        # an inner error unknown: the mean does not see it, and the lag sums cancel any one
        # plateau's own error, so only their null scatter needs a value: the others' median
        finite = np.isfinite(s)
        s_null = s if np.all(finite) else np.where(finite, s, float(np.median(s[finite])))
        q, q0, sd0 = _lag_excess(steps, s_null)
        if sd0 > 0.0 and q - q0 > VARIATION_SIGNIFICANCE * sd0:
            excess = q - q0
    return steps, step_err, mean, math.sqrt(var_meas + excess / n), excess


def _lag1_mean_error(steps: ArrayLike) -> float | None:
    """Standard error of the mean of ``steps`` whose errors are correlated by shared plateaus.

    For the conic method, which states no per-plateau error. A step is ``mu + eta_i + e_{i+1} -
    e_i``: a genuine variation ``eta`` (variance ``tau^2``) and the errors ``e`` of the two
    plateaus it joins (variance ``sigma^2``), so neighbouring steps have covariance ``-sigma^2``
    and the mean ``(p_last - p_first) / n`` has variance ``2 sigma^2 / n^2 + tau^2 / n``, not the
    ``(2 sigma^2 + tau^2) / n`` of independent steps (which on a clean run, where the scatter is
    the plateaus', overstates the error by ``sqrt(n / 2)``). ``sigma^2`` is estimated from the
    lag-1 autocovariance, taken one standard error (``gamma_0 / sqrt(n)``) towards zero so that a
    chance negative correlation does not make the error optimistic. Fewer than 4 steps: the
    correlation cannot be estimated, so ``std / sqrt(n)``; fewer than 2: None.
    """
    d = np.asarray(steps, dtype=float)
    n = d.size
    if n < 2 or not np.all(np.isfinite(d)):
        return None
    if n < 4:
        return float(np.std(d, ddof=1) / math.sqrt(n))
    dc = d - float(np.mean(d))
    gamma0 = float(np.sum(dc * dc)) / (n - 1)
    gamma1 = float(np.sum(dc[1:] * dc[:-1])) / (n - 1)
    sigma2 = min(max(-gamma1 - gamma0 / math.sqrt(n), 0.0), 0.5 * gamma0)
    return math.sqrt((gamma0 - 2.0 * sigma2 * (1.0 - 1.0 / n)) / n)
