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


def no_bounce_reason(t: NDArray, z: NDArray, f_swing: float) -> str | None:
    """Why ``z`` (m, shape (n,), at the times ``t``, s) shows no bounce near ``2 f_swing``
    (Hz), or None when it does.

    The trend (a straight line in time: a drifting camera, or a column that is the time
    itself) is removed; what is left must vary and hold at least
    :data:`BOUNCE_BAND_FRACTION` of its variance within :data:`BOUNCE_BAND` of the swing
    frequency (on the samples interpolated to their median interval). Pure noise, a constant
    and a slow drift do not: a bounce frequency fitted to them would be invented.
    """
    scale = max(float(np.max(np.abs(z))), 1e-300)
    resid = z - np.polyval(np.polyfit(t - t[0], z, 1), t - t[0]) if np.ptp(z) > 0 else z * 0.0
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
    power = np.abs(np.fft.rfft(zg - zg.mean())) ** 2
    freqs = np.fft.rfftfreq(grid.size, dt)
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


def _dft_power(t: NDArray, us: list[NDArray], f: float) -> float:
    e = np.exp(-2j * math.pi * f * t)
    return float(sum(abs(np.dot(u, e)) ** 2 for u in us))


def _peak_frequency(
    t: NDArray, us: list[NDArray], fmin: float, fmax: float, *, refine: bool = True
) -> float:
    """Frequency (Hz) of the largest spectral peak of ``us`` in ``[fmin, fmax]``.

    The peak of the zero-padded FFT of the data interpolated onto the median interval
    (parabolic interpolation between bins); with ``refine``, then maximised on the
    non-uniform DFT of the samples themselves (golden section within +-1 bin).
    """
    dt = float(np.median(np.diff(t)))
    grid = np.arange(t[0], t[-1], dt)
    if grid.size < 8:
        raise InputError("the record is too short to estimate a frequency")
    nfft = 1 << math.ceil(math.log2(grid.size * 4))
    power = np.zeros(nfft // 2 + 1)
    for u in us:
        ug = np.interp(grid, t, u)
        power += np.abs(np.fft.rfft(ug - ug.mean(), nfft)) ** 2
    freqs = np.fft.rfftfreq(nfft, dt)
    band = (freqs >= fmin) & (freqs <= fmax)
    if not np.any(band):
        raise InputError("no frequency band to search: the record is too short")
    i = int(np.flatnonzero(band)[np.argmax(power[band])])
    df = freqs[1] - freqs[0]
    if not refine:
        if 0 < i < power.size - 1:
            a, b, c = np.log(power[i - 1 : i + 2] + 1e-300)
            den = a - 2.0 * b + c
            shift = 0.5 * (a - c) / den if den < 0 else 0.0
            return float(freqs[i] + np.clip(shift, -0.5, 0.5) * df)
        return float(freqs[i])
    # Golden-section refinement on the samples themselves (no resampling), +-1 bin.
    lo, hi = max(freqs[i] - df, 1e-9), freqs[i] + df
    gr = (math.sqrt(5.0) - 1.0) / 2.0
    uc = [u - u.mean() for u in us]
    a, b = hi - gr * (hi - lo), lo + gr * (hi - lo)
    pa, pb = _dft_power(t, uc, a), _dft_power(t, uc, b)
    for _ in range(20):
        if pa > pb:
            hi, b, pb = b, a, pa
            a = hi - gr * (hi - lo)
            pa = _dft_power(t, uc, a)
        else:
            lo, a, pa = a, b, pb
            b = lo + gr * (hi - lo)
            pb = _dft_power(t, uc, b)
    return 0.5 * (lo + hi)


def swing_frequency_hz(t: ArrayLike, x: ArrayLike, y: ArrayLike) -> float:
    """Coarse swing frequency of the horizontal motion, Hz (spectral peak of ``x`` and ``y``).

    Searches between 3 cycles per record and the Nyquist frequency of the median interval.
    :func:`measure_arrays` refines it from the phase of the fitted swing.
    """
    t = np.asarray(t, dtype=float)
    dt = float(np.median(np.diff(t)))
    span = float(t[-1] - t[0])
    return _peak_frequency(
        t, [np.asarray(x, float), np.asarray(y, float)], 3.0 / span, 0.5 / dt, refine=False
    )


# --------------------------------------------------------------------------- window fits


def _basis(tt: NDArray, omega: float, width: float, even: bool = False) -> NDArray:
    """Design matrix of the windowed model (module docstring, step 3); ``tt = t - t_c``.

    With ``even``, ``cos 2 phi, sin 2 phi`` and their linear change in the window follow the
    third harmonic (columns 7-10): the bounce that an oblique camera adds to the apparent
    horizontal motion (a spring's own horizontal motion has only odd harmonics of the swing).
    """
    ph = omega * tt
    c, s = np.cos(ph), np.sin(ph)
    r = tt / width
    c3 = c * (4.0 * c * c - 3.0)  # cos 3 phi
    s3 = s * (3.0 - 4.0 * s * s)  # sin 3 phi
    cols = [np.ones_like(tt), c, s, r * c, r * s, c3, s3]
    if even:
        c2, s2 = 2.0 * c * c - 1.0, 2.0 * s * c  # cos 2 phi, sin 2 phi
        cols += [c2, s2, r * c2, r * s2]
    return np.column_stack([*cols, r * r * c, r * r * s])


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


def _fit_windows(
    t: NDArray,
    xy: NDArray,
    centres: NDArray,
    half: float,
    omega: float,
    period: float,
    even: bool = False,
) -> _Fits:
    """Fit every window at once (padded to the longest window, padding weighted 0).

    A window is skipped (NaN) when it has fewer than ``max(3 x 9, half its nominal samples)``
    samples (``3 x 13`` with ``even``) or a hole longer than a third of a period (its phase
    would not be covered). ``even`` adds the ``2 omega`` terms of :func:`_basis` to both models.
    """
    ncol, nnoise = _NCOL + _NEVEN * even, _NCOL_NOISE + _NEVEN * even
    k = centres.size
    lo = np.searchsorted(t, centres - half, side="left")
    hi = np.searchsorted(t, centres + half, side="left")
    nn = hi - lo
    dt_med = float(np.median(np.diff(t)))
    need = max(3 * nnoise, int(0.5 * 2.0 * half / dt_med))
    L = max(int(nn.max()) if k else 0, 1)
    idx = lo[:, None] + np.arange(L)[None, :]
    mask = idx < hi[:, None]
    idx = np.minimum(idx, t.size - 1)
    tt = np.where(mask, t[idx] - centres[:, None], 0.0)
    # largest hole: between samples inside the window, and from the window's edges
    inner = np.where(mask[:, 1:], tt[:, 1:] - tt[:, :-1], 0.0).max(axis=1) if L > 1 else 0.0
    first = np.where(nn > 0, t[np.minimum(lo, t.size - 1)] - (centres - half), 2.0 * half)
    last = np.where(nn > 0, (centres + half) - t[np.maximum(hi - 1, 0)], 2.0 * half)
    hole = np.maximum(inner, np.maximum(first, last))
    ok = (nn >= need) & (hole <= period / 3.0)
    w = mask & ok[:, None]
    F = _basis(tt.ravel(), omega, 2.0 * half, even).reshape(k, L, nnoise) * w[..., None]
    seg = xy[idx] * w[..., None]  # (k, L, 2)
    G9 = np.einsum("kli,klj->kij", F, F)
    b9 = np.einsum("kli,klc->kic", F, seg)
    yy = np.einsum("klc,klc->kc", seg, seg)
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
    az, sigma = _azimuth_and_error(M, cov, s2)
    sigma[~ok] = np.inf
    az[~ok] = np.nan
    env = np.sqrt(np.sum(np.where(ok[:, None, None], M, 0.0) ** 2, axis=(1, 2)))
    env[~ok] = np.nan
    amp2 = None
    if even:
        amp2 = np.sqrt(np.sum(coef7[:, _NCOL : _NCOL + 2, :] ** 2, axis=(1, 2)))  # at t_c
        amp2[~ok] = np.nan
    return _Fits(centres, M, off, az, sigma, env, np.sqrt(noise2), nn, amp2)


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


def _refine_max(tc: NDArray, s: NDArray, i: int, half: float) -> tuple[float, float]:
    """Vertex time of a least-squares parabola of ``s`` within ``+-half`` of ``tc[i]``, and
    its standard error (NaN if the fit has no spare degrees of freedom)."""
    sel = (np.abs(tc - tc[i]) <= half) & np.isfinite(s)
    if sel.sum() < 5:
        return float(tc[i]), math.nan
    tt = tc[sel] - tc[i]
    coef, cov = np.polyfit(tt, s[sel], 2, cov=True)
    c2, c1, _ = coef
    if c2 >= 0.0:
        return float(tc[i]), math.nan
    tv = -c1 / (2.0 * c2)
    if abs(tv) > half:
        return float(tc[i]), math.nan
    g = np.array([c1 / (2.0 * c2 * c2), -1.0 / (2.0 * c2), 0.0])
    var = float(g @ cov @ g)
    return float(tc[i] + tv), math.sqrt(max(var, 0.0))


def _expected_step_variance(step_err: NDArray, s_first: float, s_last: float) -> float:
    """Expected sample variance (ddof=1) of steps that vary only by their plateaus' errors.

    ``step_err`` (n,): ``sqrt(s_i^2 + s_{i+1}^2)``; ``s_first``, ``s_last``: the end plateaus'
    errors. Consecutive steps share a plateau (covariance ``-s_i^2``), so the sum of squares
    about the mean loses ``n Var(mean) = (s_first^2 + s_last^2) / n``, not ``sum / n``.
    """
    n = step_err.size
    return (float(np.sum(step_err**2)) - float(s_first**2 + s_last**2) / n) / (n - 1)


def _mean_and_error(p: NDArray, s: NDArray) -> tuple[NDArray, NDArray, float, float | None]:
    """Steps of the sequence ``p`` with errors ``s`` and the mean step with its stderr."""
    steps = np.diff(p)
    n = steps.size
    step_err = np.sqrt(s[:-1] ** 2 + s[1:] ** 2)
    mean = float((p[-1] - p[0]) / n)
    if not np.all(np.isfinite(s)):
        var_meas = math.nan
    else:
        var_meas = float(s[0] ** 2 + s[-1] ** 2) / n**2
    excess = 0.0
    if n >= 2:
        expected = _expected_step_variance(step_err, s[0], s[-1])
        observed = float(np.var(steps, ddof=1))
        if math.isfinite(expected):
            excess = max(0.0, observed - expected)
        else:
            excess = observed
    if not math.isfinite(var_meas):
        # errors unknown (a maximum whose parabola failed): from the scatter, which is
        # anticorrelated like the errors (neighbouring steps share an end)
        err = _lag1_mean_error(steps)
    else:
        err = math.sqrt(var_meas + excess / n)
    return steps, step_err, mean, err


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
