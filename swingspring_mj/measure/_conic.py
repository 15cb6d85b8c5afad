"""Three-point central-conic fit of a sampled horizontal trajectory (Holm & Lynch, section 6).

For every three consecutive samples ``(x_k, y_k)``, ``k = i-1, i, i+1``, the central conic

    P~ x^2 + 2 Q~ x y + R~ y^2 = 1

through them is found by solving the 3x3 linear system with rows ``(x_k^2, 2 x_k y_k, y_k^2)``
(all systems at once, by Cramer's rule with cross products). The azimuth ``vartheta`` of the
major axis and the semi-axes come from the eigen-decomposition of ``K = [[P~, Q~], [Q~, R~]]``:
the major axis is the eigenvector of the *smallest* eigenvalue ``mu_min`` (semi-major
``1/sqrt(mu_min)``), so ``vartheta = 1/2 atan2(-2 Q~, R~ - P~)``, measured from +x towards +y,
the same convention as :func:`swingspring_mj.measure._ellipse.instantaneous_ellipse`.

Each fit is attributed to the time of the centre sample of its triple.

Degenerate triples
------------------
The data are first divided by their largest radius, so every criterion below is dimensionless
and independent of the amplitude. With ``phi_k`` the polar angles of the three points, the
determinant of the system is ``D = 2 r_0^2 r_1^2 r_2^2 sin(phi_1 - phi_0) sin(phi_2 - phi_1)
sin(phi_2 - phi_0)``; a central conic cannot be fixed by points that share a direction through
the origin. Each triple is classified, in this order (the *line scatter* of a triple is the
square root of the ratio of the small to the large eigenvalue of the scatter matrix
``sum [x, y]^T [x, y]`` of its three points: their relative distance from the best line
through the origin):

1. **planar** - line scatter below ``line_tol`` (1e-9): the three points lie on one line
   through the origin, a planar swing (``J = 0``). The azimuth is the principal direction of
   the three points; the semi-minor axis is set to 0 and the semi-major axis to the local data
   scale (below). Valid fits, counted in ``n_line``, not bridged.
2. **singular** - ``|D| / (2 r_0^2 r_1^2 r_2^2) < min_spread`` (two points in the same or
   opposite direction, e.g. a repeated sample, or a point at the origin).
3. **not_ellipse** - ``K`` is not positive definite (hyperbola, parallel lines, or an
   imaginary conic) or the solution is not finite.
4. **too_large** - the semi-major axis exceeds ``max_axis_ratio`` times the local data scale,
   the largest radius of the data within one pendular period around the triple (a well-fitted
   ellipse has a semi-major axis equal to that radius to a few per cent).
5. A triple of class 2-4 whose line scatter is below ``fallback_line_tol`` (1e-4) is the tip
   of an ellipse too thin to resolve (``B/A`` below about 1e-3): it becomes a **line** fit
   like class 1 (error against the true major axis a few times ``B/A``, at most about
   ``2 fallback_line_tol`` rad, measured 1.8e-4 rad for ``B/A = 1e-4``) instead of being
   bridged.
6. **outlier** - after steps 1-5 the azimuth of an accepted fit differs from the running median
   of 7 fits (robust to three consecutive bad fits, which one bad sample produces) by more than
   ``outlier_deg``.

The remaining triples of classes 2-4, and those of class 6, are *bridged*: their azimuth is
linearly interpolated in time between the neighbouring accepted fits (on the accepted fits'
azimuth unwrapped modulo pi, so the interpolation never crosses the 180-degree wrap), and held
constant beyond the first and last accepted fit; their semi-axes are interpolated likewise.
The result carries the mask, the count and the count per class. A gap in which the true
azimuth turns by more than 90 degrees cannot be bridged correctly; the sampling must resolve
the rotation anyway.

Cost: a few vectorised passes over the samples (no Python loop), about 10 ms for 20,000
samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swingspring_mj.core._errors import InputError
from swingspring_mj.measure._ellipse import squared_eccentricity

__all__ = ["ConicFit", "conic_fit"]

#: Odd length of the running median used to flag outlying fits: a bad sample spoils the three
#: triples that contain it, and a median over 7 ignores up to 3 of them.
_OUTLIER_WINDOW = 7
#: Data-scale window (samples) when no pendular frequency is given: one pendular period at the
#: paper's sampling (2 s at 0.05 s).
_DEFAULT_SCALE_WINDOW = 41


@dataclass(frozen=True, eq=False)
class ConicFit:
    """Three-point conic fits of a trajectory, one per interior sample.

    Attributes
    ----------
    t : ndarray, shape (n - 2,)
        Time of the centre sample of each triple, s.
    azimuth_rad : ndarray, shape (n - 2,)
        Azimuth ``vartheta`` of the major axis from +x towards +y, rad, unwrapped in time
        (continuous; equal to the fitted axis direction modulo pi).
    semi_major, semi_minor : ndarray, shape (n - 2,)
        Semi-axes of the fitted ellipse, m (``semi_minor = 0`` for line fits).
    bridged : ndarray of bool, shape (n - 2,)
        True where the triple was degenerate and its values were interpolated.
    line : ndarray of bool, shape (n - 2,)
        True where the three points were collinear with the origin and the line direction was
        used (a planar swing, or the unresolvable tip of a very thin ellipse); not bridged.
    n_bridged : int
        Number of bridged triples, ``bridged.sum()``.
    n_line : int
        Number of line fits, ``line.sum()``.
    reasons : dict of str to int
        Bridged triples per class: ``singular``, ``not_ellipse``, ``too_large``, ``outlier``.
    criteria : dict of str to float
        The thresholds used (``line_tol``, ``fallback_line_tol``, ``min_spread``,
        ``max_axis_ratio``, ``outlier_deg`` (NaN if disabled), ``scale_window`` in samples).
    """

    t: NDArray[np.float64]
    azimuth_rad: NDArray[np.float64]
    semi_major: NDArray[np.float64]
    semi_minor: NDArray[np.float64]
    bridged: NDArray[np.bool_]
    line: NDArray[np.bool_]
    n_bridged: int
    n_line: int
    reasons: dict[str, int] = field(default_factory=dict)
    criteria: dict[str, float] = field(default_factory=dict)

    @property
    def azimuth_deg(self) -> NDArray[np.float64]:
        """Unwrapped azimuth, degrees."""
        return np.degrees(self.azimuth_rad)

    @property
    def e2(self) -> NDArray[np.float64]:
        """Squared eccentricity ``1 - (semi_minor/semi_major)^2``."""
        return squared_eccentricity(self.semi_major, self.semi_minor)


def _validate_series(
    t: ArrayLike, x: ArrayLike, y: ArrayLike, *, min_samples: int, who: str
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Check ``t, x, y`` are finite 1-D series of one length with increasing times."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or x.shape != t.shape or y.shape != t.shape:
        raise InputError(
            f"{who} needs 1-D arrays t, x, y of one length; got shapes {t.shape}, {x.shape}, "
            f"{y.shape}: pass Trajectory.t, Trajectory.x, Trajectory.y"
        )
    if t.size < min_samples:
        raise InputError(
            f"{who} needs at least {min_samples} samples; got {t.size}: use a longer run or a "
            "finer sampling interval"
        )
    for name, arr in (("t", t), ("x", x), ("y", y)):
        if not np.all(np.isfinite(arr)):
            bad = int(np.argmax(~np.isfinite(arr)))
            raise InputError(
                f"{name}[{bad}] = {arr[bad]!r} passed to {who} is not finite; only finite "
                "samples are allowed: the run probably diverged, shorten it or reduce the time "
                "step"
            )
    if np.any(np.diff(t) <= 0.0):
        bad = int(np.argmax(np.diff(t) <= 0.0))
        raise InputError(
            f"the times passed to {who} must increase strictly; t[{bad}] = {t[bad]!r} s is "
            f"followed by t[{bad + 1}] = {t[bad + 1]!r} s: sort the samples and drop duplicates"
        )
    return t, x, y


def _check_positive(name: str, value: float, hint: str) -> float:
    v = float(value)
    if not math.isfinite(v) or v <= 0.0:
        raise InputError(
            f"{name} = {value!r} is not allowed: it must be positive and finite ({hint})"
        )
    return v


def _bridge(
    t: NDArray[np.float64], values: NDArray[np.float64], good: NDArray[np.bool_]
) -> NDArray[np.float64]:
    """Linear interpolation of ``values`` from the ``good`` samples, held beyond the ends."""
    return np.interp(t, t[good], values[good])


@dataclass(frozen=True)
class _Options:
    """The validated thresholds of :func:`conic_fit` (see there); ``outlier_deg`` may be None."""

    line_tol: float
    fallback_line_tol: float
    min_spread: float
    max_axis_ratio: float
    outlier_deg: float | None

    @classmethod
    def check(
        cls,
        line_tol: float,
        fallback_line_tol: float,
        min_spread: float,
        max_axis_ratio: float,
        outlier_deg: float | None,
    ) -> _Options:
        return cls(
            line_tol=_check_positive("line_tol", line_tol, "a small relative tolerance, e.g. 1e-9"),
            fallback_line_tol=_check_positive(
                "fallback_line_tol", fallback_line_tol, "a small relative tolerance, e.g. 1e-4"
            ),
            min_spread=_check_positive("min_spread", min_spread, "a small number, e.g. 1e-12"),
            max_axis_ratio=_check_positive("max_axis_ratio", max_axis_ratio, "e.g. 2.0"),
            outlier_deg=None
            if outlier_deg is None
            else _check_positive("outlier_deg", outlier_deg, "degrees, e.g. 2.0, or None"),
        )


def _running_max(a: NDArray[np.float64], size: int) -> NDArray[np.float64]:
    """``scipy.ndimage.maximum_filter1d(a, size, mode="nearest")`` for an odd ``size``, without
    importing ``scipy.ndimage`` (~0.2 s of CPU in every process that measures; issue 24.5).

    A maximum is one of the values, so the result is the same to the bit; in O(n) (van Herk /
    Gil-Werman): blocks of ``size`` samples, the running maxima from each block's start and
    from its end, and each window's maximum from the two blocks it spans.
    """
    if not np.all(np.isfinite(a)):  # NaN ordering is scipy's own: let scipy do it
        from scipy.ndimage import maximum_filter1d

        return maximum_filter1d(a, size=size, mode="nearest")
    n, half = a.size, size // 2
    padded = np.pad(a, half, mode="edge")
    blocks = np.full(-(-padded.size // size) * size, -np.inf)
    blocks[: padded.size] = padded
    blocks = blocks.reshape(-1, size)
    from_start = np.maximum.accumulate(blocks, axis=1).ravel()
    from_end = np.maximum.accumulate(blocks[:, ::-1], axis=1)[:, ::-1].ravel()
    return np.maximum(from_end[:n], from_start[size - 1 : size - 1 + n])


def _running_median(a: NDArray[np.float64], size: int) -> NDArray[np.float64]:
    """``scipy.ndimage.median_filter(a, size, mode="nearest")`` of 1-D ``a`` for an odd
    ``size``: the middle one of each window's values (the same bits), without scipy."""
    if not np.all(np.isfinite(a)):
        from scipy.ndimage import median_filter

        return median_filter(a, size=size, mode="nearest")
    half = size // 2
    windows = np.lib.stride_tricks.sliding_window_view(np.pad(a, half, mode="edge"), size)
    return np.partition(windows, half, axis=1)[:, half]


def _scale_window(t: NDArray[np.float64], omega_R: float | None) -> int:
    """Odd window (samples) of the local data scale: one pendular period ``2 pi / omega_R``."""
    if omega_R is None:
        return _DEFAULT_SCALE_WINDOW
    w = _check_positive("omega_R", omega_R, "rad/s; use SpringParams.omega_R")
    dt = float(np.median(np.diff(t)))
    window = math.ceil(2.0 * math.pi / w / dt)
    return max(3, window | 1)  # odd, so the window is centred


def _normalised(
    x: NDArray[np.float64], y: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float]:
    """``(x, y, r)`` in units of the largest radius, and that radius (m).

    In these units every threshold of :func:`conic_fit` is dimensionless.
    """
    r_all = np.hypot(x, y)
    scale = float(r_all.max())
    if scale == 0.0:
        raise InputError(
            "conic_fit got x = y = 0 at every sample: there is no horizontal motion, so no swing "
            "plane or azimuth exists; give the initial state a horizontal displacement"
        )
    return x / scale, y / scale, r_all / scale, scale


def _line_fits(
    u: NDArray[np.float64], v: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Line scatter and direction (rad) of the best line through the origin, per triple.

    From the scatter matrix ``sum [x, y]^T [x, y]`` of the three points (dimensionless data).
    """
    sxx = u[:-2] ** 2 + u[1:-1] ** 2 + u[2:] ** 2
    syy = v[:-2] ** 2 + v[1:-1] ** 2 + v[2:] ** 2
    sxy = u[:-2] * v[:-2] + u[1:-1] * v[1:-1] + u[2:] * v[2:]
    s_half = np.hypot(0.5 * (sxx - syy), sxy)
    s_max = 0.5 * (sxx + syy) + s_half
    s_min = np.maximum(0.5 * (sxx + syy) - s_half, 0.0)
    line_scatter = np.sqrt(np.divide(s_min, s_max, out=np.ones_like(s_max), where=s_max > 0))
    return line_scatter, 0.5 * np.arctan2(2.0 * sxy, sxx - syy)


@dataclass(frozen=True)
class _Conics:
    """Conic fits of all triples (dimensionless data): masks, azimuth (rad) and semi-axes."""

    singular: NDArray[np.bool_]
    not_ellipse: NDArray[np.bool_]
    too_large: NDArray[np.bool_]
    ok: NDArray[np.bool_]
    azimuth: NDArray[np.float64]
    semi_major: NDArray[np.float64]
    semi_minor: NDArray[np.float64]


def _conic_fits(
    u: NDArray[np.float64],
    v: NDArray[np.float64],
    r: NDArray[np.float64],
    planar: NDArray[np.bool_],
    local_scale: NDArray[np.float64],
    opts: _Options,
) -> _Conics:
    """Solve every triple's 3x3 system by Cramer's rule and classify the failures (2-4)."""
    # Rows (u^2, 2uv, v^2) of the three samples of every triple.
    rows = np.stack([u * u, 2.0 * u * v, v * v], axis=-1)
    m0, m1, m2 = rows[:-2], rows[1:-1], rows[2:]
    c12 = np.cross(m1, m2)
    c20 = np.cross(m2, m0)
    c01 = np.cross(m0, m1)
    det = np.einsum("ij,ij->i", m0, c12)
    r2prod = (r[:-2] * r[1:-1] * r[2:]) ** 2
    spread = np.divide(np.abs(det), 2.0 * r2prod, out=np.zeros_like(det), where=r2prod > 0)
    # p = M^{-1} (1, 1, 1) = (c12 + c20 + c01) / det.
    singular = ~planar & (spread < opts.min_spread)
    safe_det = np.where(singular | planar | (det == 0.0), 1.0, det)
    p = (c12 + c20 + c01) / safe_det[:, None]
    P, Q, R = p[:, 0], p[:, 1], p[:, 2]
    mu_half = np.hypot(0.5 * (P - R), Q)
    mu_min = 0.5 * (P + R) - mu_half
    mu_max = 0.5 * (P + R) + mu_half
    attempted = ~planar & ~singular
    with np.errstate(invalid="ignore", divide="ignore"):
        finite = np.isfinite(mu_min) & np.isfinite(mu_max)
        not_ellipse = attempted & ~(finite & (mu_min > 0.0))
        ok = attempted & ~not_ellipse
        semi_major = np.where(ok, 1.0 / np.sqrt(np.where(ok, mu_min, 1.0)), 0.0)
        semi_minor = np.where(ok, 1.0 / np.sqrt(np.where(ok, mu_max, 1.0)), 0.0)
    too_large = ok & (semi_major > opts.max_axis_ratio * local_scale)
    return _Conics(
        singular=singular,
        not_ellipse=not_ellipse,
        too_large=too_large,
        ok=ok & ~too_large,
        azimuth=0.5 * np.arctan2(-2.0 * Q, R - P),
        semi_major=semi_major,
        semi_minor=semi_minor,
    )


def _bridged_azimuth(
    tc: NDArray[np.float64],
    azimuth: NDArray[np.float64],
    good: NDArray[np.bool_],
    counts: dict[str, int],
) -> NDArray[np.float64]:
    """Azimuth (rad) unwrapped among the ``good`` fits and interpolated across the others."""
    if not np.any(good):
        raise InputError(
            f"conic_fit found no acceptable fit among {good.size} triples (singular: "
            f"{counts['singular']}, not an ellipse: {counts['not_ellipse']}, too large: "
            f"{counts['too_large']}): the samples do not trace a central ellipse; check "
            "that x, y are measured from the equilibrium point and that the sampling "
            "interval is well below half a pendular period"
        )
    # Unwrap the accepted fits among themselves, then interpolate: never across the wrap.
    unwrapped = np.unwrap(azimuth[good], period=np.pi)
    return np.interp(tc, tc[good], unwrapped)


def _reject_outliers(
    tc: NDArray[np.float64],
    azimuth: NDArray[np.float64],
    good: NDArray[np.bool_],
    counts: dict[str, int],
    outlier_deg: float | None,
) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
    """``(bridged azimuth, good, outlier)`` after dropping fits far from the running median."""
    az = _bridged_azimuth(tc, azimuth, good, counts)
    outlier = np.zeros_like(good)
    if outlier_deg is not None and az.size >= _OUTLIER_WINDOW:
        med = _running_median(az, _OUTLIER_WINDOW)
        outlier = good & (np.abs(az - med) > math.radians(outlier_deg))
        if np.any(outlier):
            good = good & ~outlier
            az = _bridged_azimuth(tc, azimuth, good, counts)
    return az, good, outlier


def conic_fit(
    t: ArrayLike,
    x: ArrayLike,
    y: ArrayLike,
    *,
    omega_R: float | None = None,
    line_tol: float = 1e-9,
    fallback_line_tol: float = 1e-4,
    min_spread: float = 1e-12,
    max_axis_ratio: float = 2.0,
    outlier_deg: float | None = 2.0,
) -> ConicFit:
    """Fit a central conic to every three consecutive samples and track its major axis.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times, s, strictly increasing (need not be uniform).
    x, y : array_like, shape (n,)
        Horizontal position, m.
    omega_R : float, optional
        Pendular frequency, rad/s. Sets the window of the local data scale to one pendular
        period ``2 pi / omega_R``; without it the window is 41 samples (one period at the
        paper's 0.05 s sampling).
    line_tol : float
        Line scatter below which a triple is planar and its line direction is used outright.
        Default 1e-9 (rounding-level scatter of an exactly planar swing is ~1e-16).
    fallback_line_tol : float
        Line scatter below which a triple whose conic fit fails is given its line direction
        instead of being bridged (the tips of very thin ellipses). Default 1e-4.
    min_spread : float
        Smallest accepted ``|sin dphi_01 sin dphi_12 sin dphi_02|`` (the system determinant
        normalised by the radii). Default 1e-12: the paper case at 0.05 s has at least 3e-8.
    max_axis_ratio : float
        Largest accepted ratio of the semi-major axis to the local data scale. Default 2: on
        the paper case (modulation and full cubic equations) the ratio stays within 0.97-1.01.
    outlier_deg : float or None
        Largest accepted deviation of an azimuth from the running median of 7 fits, degrees;
        None disables the test. Default 2: the fits on the paper case deviate by at most
        0.03 degrees.

    Returns
    -------
    ConicFit

    Raises
    ------
    SwingSpringError
        For malformed input, or if no triple gives an acceptable fit (e.g. no horizontal
        motion at all).
    """
    t, x, y = _validate_series(t, x, y, min_samples=3, who="conic_fit")
    opts = _Options.check(line_tol, fallback_line_tol, min_spread, max_axis_ratio, outlier_deg)
    u, v, r, scale = _normalised(x, y)
    window = _scale_window(t, omega_R)
    local_scale = _running_max(r, window)[1:-1]

    line_scatter, line_azimuth = _line_fits(u, v)
    planar = line_scatter < opts.line_tol
    conics = _conic_fits(u, v, r, planar, local_scale, opts)
    # A failed conic whose points are nearly collinear with the origin (a thin ellipse's tip)
    # still has a good direction: use the line rather than bridging.
    line = planar | ((line_scatter < opts.fallback_line_tol) & ~conics.ok)
    counts = {
        name: int((getattr(conics, name) & ~line).sum())
        for name in ("singular", "not_ellipse", "too_large")
    }
    azimuth = np.where(line, line_azimuth, conics.azimuth)
    semi_major = np.where(line, local_scale, conics.semi_major)
    semi_minor = np.where(line, 0.0, conics.semi_minor)
    tc = t[1:-1]
    az, good, outlier = _reject_outliers(tc, azimuth, line | conics.ok, counts, opts.outlier_deg)

    bridged = ~good
    return ConicFit(
        t=tc,
        azimuth_rad=az,
        semi_major=_bridge(tc, semi_major, good) * scale,
        semi_minor=_bridge(tc, semi_minor, good) * scale,
        bridged=bridged,
        line=line & good,
        n_bridged=int(bridged.sum()),
        n_line=int((line & good).sum()),
        reasons={**counts, "outlier": int(outlier.sum())},
        criteria={
            "line_tol": opts.line_tol,
            "fallback_line_tol": opts.fallback_line_tol,
            "min_spread": opts.min_spread,
            "max_axis_ratio": opts.max_axis_ratio,
            "outlier_deg": math.nan if opts.outlier_deg is None else opts.outlier_deg,
            "scale_window": float(window),
        },
    )
