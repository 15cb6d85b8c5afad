"""Precession per modulation cycle measured on *data*: tracked, noisy, unevenly sampled.

The paper's three-point conic fit (:mod:`swingspring_mj.measure._conic`) is exact for a clean
ellipse but, on tracked data, every fit sees the noise of three samples only: on 30 fps data with
0.5 mm noise it scatters by tens of degrees and its unwrapped azimuth runs away. This module
measures the same quantities (plateaus at the maxima of the swing amplitude, steps between
them) with estimators built for data. No spring parameters are needed; when they are given,
they are checked against the data.

Algorithm (``method="windowed"``)
---------------------------------
1. **Sampling**: the times must increase strictly; gaps are intervals longer than 1.5 times the
   median interval (dropped frames), counted and reported. Nothing is resampled for the fits.
   At least 7 samples per swing period are needed (the third harmonic of step 3 must stay
   below the Nyquist frequency).
2. **Swing frequency** ``f``: the peak of the power ``|X(f)|^2 + |Y(f)|^2`` (zero-padded FFT of
   the centred data linearly interpolated onto the median interval, padded to 4x, used only for
   this coarse search; parabolic interpolation between bins; its peak bin is found from an FFT
   4x shorter and the bins around it summed directly, the same bin and frequency to rounding),
   then corrected by the drift of the phase of the major-axis oscillation fitted in step 3, and
   the fits repeated once at the corrected frequency (so ``f`` is the frequency of the swing
   itself, not of one of the two circular components whose peaks the precession splits by
   ``+-`` the precession rate). The correction is one step, not iterated: the result moves with
   the coarse value (by about 0.06 of its relative change in the cycle slope, 3e-4 in ``f``),
   so the coarse value must be the same to the last digits for the numbers to repeat.
3. **Windowed least squares**: in windows of ``window_periods`` (default 2; more at low frame
   rates, so that a window holds at least 31 samples) swing periods, centred every half period,
   ``x`` and ``y`` are each fitted by

       u(t) = u0 + (A + A' s) cos phi + (B + B' s) sin phi + C cos 3 phi + D sin 3 phi,

   ``phi = 2 pi f (t - t_c)``, ``s = (t - t_c) / W``, on the samples themselves (any spacing,
   any gaps). ``u0`` is the centre (the camera's origin is not the equilibrium point), the
   ``s`` terms absorb a linear change of amplitude and a small frequency error within the
   window, and the third harmonic is the ``x z`` coupling of the spring. The ellipse at the
   window centre is ``M = [[A_x, B_x], [A_y, B_y]]`` (``(x, y) - centre = M (cos phi,
   sin phi)``): its major-axis azimuth is ``1/2 atan2(2 C01, C00 - C11)`` with ``C = M M^T``
   (the convention of :mod:`swingspring_mj.measure._ellipse`), its envelope ``S = |M|_F =
   sqrt(|a|^2 + |b|^2)`` and its ``J = det M``. The azimuth's standard error is the linear
   propagation of the coefficient covariance (residual variance times ``(F^T F)^{-1}``, per
   coordinate): it grows without bound as the ellipse becomes a circle, where the azimuth is
   undefined, so the uncertainty itself does the weighting by elongation. The residual variance
   taken is the smaller of this fit's and the noise estimate's of the same window: on a clean
   motion the 7-term fit's residuals are mostly its own misfit, the same in every cycle, which
   is no random error. The noise estimate
   is the residual RMS of the same fit with two more terms (``s^2 cos phi``, ``s^2 sin phi``:
   the motion's curvature within the window), median over the windows and coordinates; a
   window with fewer than ``max(27, half its nominal)`` samples or a hole longer than a third
   of a period is skipped.
4. **Unwrapping** (modulo 180 degrees): each window's azimuth is put on the branch nearest to a
   *reference*, the last window whose standard error is below ``15`` degrees; only such
   windows move the reference. A noisy window (or a run of them, near a circular ellipse or
   a gap) can therefore not throw the branch: an error is tolerated as long as it plus the
   true turn since the last reliable window stays below 90 degrees.
5. **Modulation cycles**: the maxima of the windowed envelope ``S`` with a prominence of at
   least ``min_prominence`` of its range and at least 5 swing periods apart, each refined by a
   least-squares parabola over ``+-10 %`` of a cycle (at least one period) centred on its own
   vertex (soft edges), through the envelope of windows fitted around the maximum eight per
   period and averaged over half a period: ``S`` keeps a ripple at 2 and 4 times the swing
   frequency, which on the half-period grid aliases to an offset different at every maximum
   (5-10 ms; noise-free periods 0.6-2.5 ms off, issue 20). The time's standard
   error is the envelope noise (each window's ``S`` error from its fit) propagated through the
   average and the parabola, with the correlation of overlapping windows (the share of samples
   they have in common), not the parabola's own residuals (its misfit to the peak).
6. **Plateaus**: around each maximum, one least-squares fit of the model of step 3 over a
   window of ``2 plateau_fraction`` cycles rounded to a whole number of periods (at least two,
   and 31 samples; otherwise the same window as
   :func:`swingspring_mj.measure._precession.precession`), its azimuth put on the
   branch of the unwrapped series at that time, its standard error from the covariance. A
   maximum whose window leaves the data is dropped (partial cycle).
7. **Steps and their errors**: ``step_i = p_{i+1} - p_i`` with standard error
   ``sqrt(s_i^2 + s_{i+1}^2)``. Consecutive steps share a plateau, so their errors are
   anticorrelated, and the mean step is ``(p_last - p_first) / n`` exactly: its measurement
   error is ``sqrt(s_first^2 + s_last^2) / n``. A genuine step-to-step variation ``tau^2`` is
   estimated from the steps' lag structure, ``Q = (sum c_i^2 + 2 sum c_i c_{i+1}) / (n - 1)``
   of the centred steps ``c``, in which the plateaus' share cancels whatever its scale
   (``E[Q] = tau^2 +`` an end term of order ``s^2 / n``); when ``Q`` exceeds its mean without
   a variation by two of its standard deviations (both exact for Gaussian plateau errors),
   ``tau^2 / n`` is added to the variance of the mean (an inner maximum without an error
   takes the others' median for that test; an end one's falls back to the scatter). The old
   test, the steps' variance above the stated errors', fired on 6 % of clips at any length and,
   at 100 cycles, on up to 17 %: it resolved a 5 % misstatement of the errors themselves.
   The reported ``precession_per_cycle_stderr_deg`` is therefore the error of the mean step of *this
   record* plus the sampling error of a varying step. The modulation period is
   ``(t_last - t_first) / n`` over the same plateaus (the definition of the conic method), its
   standard error built the same way from the maxima's time errors.

Bounce seen in x, y
-------------------
A spring's horizontal motion holds only odd harmonics of the swing, but a camera that does
not look along the vertical sees the bob's height too: an oblique camera at elevation ``e``
moves the apparent position by ``z cot e`` away from itself, a component at twice the swing
frequency as large as the swing (``cot 50 deg = 0.84``). Step 3's model leaves it in the
residual: the azimuth is not biased (it is orthogonal to the swing terms over the window),
but the stated errors and the noise estimate grow twenty-fold, and at low elevations the
spectral peak of step 2 is the bounce, not the swing. So (a) when the spectrum at half the
peak frequency holds at least ``HALF_PEAK_FRACTION`` of the peak's power, the swing is taken
there (a true swing has nothing below its frequency); (b) the windows are fitted once more
with ``cos 2 phi, sin 2 phi`` and their linear change added; when that component's median
amplitude exceeds ``EVEN_NOISE_FACTOR`` times its noise level and ``EVEN_FRACTION`` of the
envelope, every fit keeps those four columns, and a note says so. A record without such a
component (a camera looking along the vertical, any simulation) is measured exactly as
before. On the lab spring with 0.1 mm noise (``analysis/study_video.py --leak-only``): no
leak 23.0647 +- 0.0078 deg; 50 deg along y 23.0639 +- 0.0111 (without the terms 23.0777 +-
0.19); 30 deg 23.0660 +- 0.0192 (without them -0.12: the bounce taken for the swing).

Method rule (``method="auto"``)
-------------------------------
The three-point conic fit of :func:`swingspring_mj.measure._measure.measure_precession` stays the
default for clean, densely sampled simulations: ``auto`` chooses ``"conic"`` when the sampling
is uniform (every interval within ``1e-6`` of the median, so no gaps), the estimated noise is
below ``1e-3`` of the swing amplitude (the largest envelope), and the series is one of the
project's simulations (a :class:`Trajectory` of a registered engine with its parameters, e.g.
a ``.npz``: measured exactly as ``swingspring precession`` measures it, at any sampling) or has
at least 16 samples per swing period; otherwise ``"windowed"``. Both methods report the same
keys; for the conic method the standard errors come from the steps' scatter and its lag-1
autocorrelation (:func:`_lag1_mean_error`: neighbouring steps share a plateau, so ``std /
sqrt(n)`` would overstate the error of the mean; 0 for exactly repeating steps) because the
conic fit states no per-sample error. A simulation that the windowed fit refuses (fewer than 7
samples per swing) is measured by the conic fit, with a note; ``method="conic"`` on noisy data
warns that the result cannot be trusted.

Accuracy (``tests/test_tracked.py``, ``docs/measuring_a_real_spring.md``): on a 10-minute 30 fps
x-y clip with 0.5 mm noise, 3 % dropped frames and an offset origin the mean step is within
0.0014 deg of the clean run's (stated standard error 0.0043 deg), the modulation period within
0.003 %; over 20 noise seeds the error / stated error has an RMS of 0.86-1.25. Across three
lab springs (0.3, 0.4, 0.6 m; 15-60 fps, 0.3-2 mm, 0-10 % dropped, 200 seeds per cell,
``analysis/study_tracked_calibration.py``) the RMS is 0.92-1.05 for the step and 0.89-1.03 for
the period, every cell's mean within 1.7 of its error of 0 (0.66-0.87 and 0.36-0.70 before the
errors were the noise's; the period's mean -0.64 and +0.66 at 30 fps before the maxima of
step 5).

Sign: positive steps turn the swing plane from +x towards +y (as in the conic method).

Cost: one FFT (of 2^21 points for 2M samples), about 1000 small least-squares fits for 20,000
samples (see ``benchmarks/bench_tracked.py``); 2M samples: two passes of the window fits take
half the CPU, reading the table the rest (``docs/performance.md``); a z column adds the bounce
check (one FFT, of a 5-smooth length) and the bounce's window fits, solved together (2M
samples: 0.6 s). No scipy is imported for the windowed method
(:mod:`swingspring_mj.measure._peaks`).

Layout: this module runs the steps above (each stage a function: ``_find_swing``,
``_find_cycles``, ``_windowed_result``) and chooses the method; the estimators themselves live
in :mod:`swingspring_mj.measure._tracked_fits`, the JSON object and the table in
:mod:`swingspring_mj.measure._tracked_report`, the figure in
:mod:`swingspring_mj.measure._tracked_plot`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swingspring_mj.core._errors import InputError, SwingSpringError
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._trajectory import Trajectory
from swingspring_mj.measure._decay import DecayTrend, decay_note, decay_trend, residual_scatter
from swingspring_mj.measure._peaks import find_peaks
from swingspring_mj.measure._result import deprecated_alias
from swingspring_mj.measure._run_length import MIN_CYCLE_IN_PERIODS as _ONE_FLOOR
from swingspring_mj.measure._tracked_fits import (
    _NCOL_NOISE,
    RELIABLE_SIGMA_RAD,
    _expected_step_variance,
    _fit_windows,
    _Fits,
    _GridSpectrum,
    _lag1_mean_error,
    _mean_and_error,
    _refine_frequency,
    _refine_maxima,
    _unwrap_robust,
    no_bounce_reason,
    swing_frequency_hz,
)
from swingspring_mj.measure._tracked_report import (
    JSON_KEYS,
    result_dict,
    result_summary,
    result_table,
)
from swingspring_mj.measure._units import METHODS

__all__ = [
    "JSON_KEYS",
    "METHODS",
    "TrackedMeasurementWarning",
    "TrackedResult",
    "measure_arrays",
    "measure_trajectory",
    "swing_frequency_hz",
]


#: Fewest samples accepted at all.
MIN_SAMPLES = 20
#: Fewest samples per swing period: the model's third harmonic must stay below the Nyquist
#: frequency (more than 6 samples per period), else it aliases onto the swing itself.
MIN_SAMPLES_PER_PERIOD = 7.0
#: Fewest samples per fitted window, in units of the noise model's columns.
SAMPLES_PER_COLUMN = 3.5
#: A gap is an interval longer than this many median intervals.
GAP_FACTOR = 1.5
#: Shortest modulation cycle accepted, in swing periods: the one floor of _precession.
MIN_CYCLE_IN_PERIODS = _ONE_FLOOR
#: Half-width of the parabola that refines each maximum of S, in cycles.
REFINE_FRACTION = 0.1
#: Relative modulation depth of S (beyond the noise) below which it counts as unmodulated.
MIN_DEPTH = 0.02
#: ``auto`` picks the conic fit when the relative noise is below this (and sampling is clean).
AUTO_CONIC_NOISE = 1e-3
#: ``auto`` picks the conic fit only with at least this many samples per swing period.
AUTO_CONIC_SAMPLES_PER_PERIOD = 16.0
#: A record with a gap longer than this fraction of it is refused.
LONGEST_GAP_FRACTION = 0.25
#: A record of at least this length (s) whose spectrum peaks below this many cycles per
#: record does not swing at all (the peak is the lowest frequency searched, 3 cycles).
LONG_RECORD_S = 60.0
NO_SWING_IN_PERIODS = 4.0
#: Swing periods (s) outside this range are not a spring's pendulum (l from 1 cm to 100 m):
#: the times are probably not in seconds.
PLAUSIBLE_PERIOD_S = (0.2, 20.0)
#: Stated standard error of the mean step (deg) above which the result is flagged.
UNTRUSTWORTHY_STDERR_DEG = 0.5
#: ... or above this fraction of the mean step's magnitude.
UNTRUSTWORTHY_STDERR_FRACTION = 0.2
#: A plateau azimuth with a standard error above this (deg) is flagged.
PLATEAU_SIGMA_WARN_DEG = 5.0
#: A modulation cycle shorter than this many swing periods is flagged.
SHORT_CYCLE_IN_PERIODS = 10.0
#: Relative scatter of the cycle lengths above which the cycles are flagged as irregular.
CYCLE_SCATTER_WARN = 0.1
#: Relative frequency mismatch against given parameters that is flagged.
PARAMS_FREQ_RTOL = 0.05
#: A component of x, y at twice the swing frequency is fitted when its median windowed
#: amplitude exceeds this many times its noise level and this fraction of the swing envelope.
EVEN_NOISE_FACTOR = 5.0
EVEN_FRACTION = 0.02
#: The coarse swing frequency is halved when the spectrum at half of it holds at least this
#: fraction of the peak's power (the peak was a bounce seen in x, y, not the swing).
HALF_PEAK_FRACTION = 0.1
#: ... which is not looked for on the samples when, on the grid of the coarse spectrum, the half
#: band's peak holds less than a hundredth of that fraction.
GRID_MARGIN = 100.0


class TrackedMeasurementWarning(UserWarning):
    """The measurement ran but a number in it should not be trusted as it stands."""


@dataclass(frozen=True, eq=False)
class TrackedResult:
    """Precession per modulation cycle measured on a trajectory, with its uncertainties.

    The first 18 attributes are the ``measure --json`` keys (:data:`JSON_KEYS`; ``steps_deg``
    and ``n_cycles`` under the keys ``precession_steps_deg`` and ``cycles``), SI units and
    degrees; the rest carry the series behind them (for the plot and for checks). Implements
    :class:`~swingspring_mj.measure.PrecessionMeasurement`, the names a simulation's
    :class:`~swingspring_mj.measure._precession.PrecessionResult` has too; the first names of
    the steps and the count, ``precession_steps_deg`` and ``cycles``, still work with a
    :class:`DeprecationWarning`.

    Attributes
    ----------
    precession_per_cycle_deg : float
        Mean step of the swing-plane azimuth per modulation cycle, degrees (signed, + from +x
        towards +y).
    precession_per_cycle_stderr_deg : float or None
        Its standard error, degrees (see the module docstring, step 7).
    steps_deg : ndarray, shape (n,)
        The individual steps, degrees.
    modulation_period_s, modulation_period_stderr_s : float
        Mean spacing of the plateau maxima and its standard error, s.
    n_cycles : int
        Number of steps ``n``.
    swing_frequency_hz : float
        Frequency of the horizontal swing, Hz.
    bounce_frequency_hz, tuning : float or None
        Frequency of the vertical oscillation and ``f_bounce / (2 f_swing)`` (where z is
        present). The resonance locks the observed frequencies near 2:1, so ``tuning`` stays near
        1 even for a spring whose linear frequencies are a few per cent off.
    plateau_times_s, plateau_azimuth_deg : ndarray, shape (n + 1,)
        Times of the maxima with complete plateaus (s, in the data's time base) and the
        plateau azimuths (degrees, on the unwrapped branch).
    centre_m : list of float
        The estimated equilibrium point ``[x, y]`` (``[x, y, z]`` with z), in the data's frame, m.
    noise_m : float
        Estimated tracking noise, m (RMS residual of the windowed fits per coordinate).
    samples : int
        Number of samples used.
    gaps : dict
        ``{"count": int, "longest_s": float}``: intervals longer than 1.5 median intervals.
    method : str
        ``"windowed"`` or ``"conic"``.
    warnings : list of str
        Everything that limits trust in the numbers, one line each.
    decay : dict or None
        The swing amplitude's decay and the trends of step and cycle
        (:meth:`~swingspring_mj.measure._decay.DecayTrend.as_dict`: ``decaying``,
        ``amplitude_ratio``, ``decay_time_s`` and its stderr, ``step_slope_deg_per_cycle``,
        ``cycle_slope_s_per_cycle`` and their stderrs); with ``decaying`` the period and step
        are record means of a trend. None where no windowed cycles were measured.
    """

    precession_per_cycle_deg: float
    precession_per_cycle_stderr_deg: float | None
    steps_deg: NDArray[np.float64]
    modulation_period_s: float
    modulation_period_stderr_s: float | None
    n_cycles: int
    swing_frequency_hz: float
    bounce_frequency_hz: float | None
    tuning: float | None
    plateau_times_s: NDArray[np.float64]
    plateau_azimuth_deg: NDArray[np.float64]
    centre_m: list[float]
    noise_m: float
    samples: int
    gaps: dict[str, Any]
    method: str
    warnings: list[str]
    decay: dict[str, Any] | None = None
    # ---- series and details (not in the JSON object by default)
    step_stderr_deg: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    plateau_azimuth_stderr_deg: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    plateau_halfwidth_s: float = math.nan
    maxima_times_s: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    series_t: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    series_azimuth_deg: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    series_azimuth_stderr_deg: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    envelope_t: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    envelope_m: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    path_t: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    path_xy: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2)))
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def precession_steps_deg(self) -> NDArray[np.float64]:
        """Deprecated name of :attr:`steps_deg`."""
        return deprecated_alias(self, "precession_steps_deg", "steps_deg")

    @property
    def cycles(self) -> int:
        """Deprecated name of :attr:`n_cycles`."""
        return deprecated_alias(self, "cycles", "n_cycles")

    def as_dict(self, *, details: bool = False) -> dict[str, Any]:
        """The JSON object: exactly :data:`JSON_KEYS`; ``details=True`` adds the error arrays."""
        return result_dict(self, details=details)

    def to_json(self, *, details: bool = False, indent: int | None = 2) -> str:
        """:meth:`as_dict` as a JSON string (NaN written as null)."""
        import json

        return json.dumps(self.as_dict(details=details), indent=indent)

    def summary(self) -> str:
        """One line: mean step with its error, cycles, period."""
        return result_summary(self)

    def table(self) -> str:
        """The human-readable table printed by ``swingspring measure``."""
        return result_table(self)


# --------------------------------------------------------------------------- sampling checks


def _check_series(
    t: ArrayLike, x: ArrayLike, y: ArrayLike, z: ArrayLike | None
) -> tuple[NDArray, NDArray, NDArray, NDArray | None]:
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or x.shape != t.shape or y.shape != t.shape:
        raise InputError(
            f"the measurement needs 1-D arrays t, x, y of one length; got shapes {t.shape}, "
            f"{x.shape}, {y.shape}"
        )
    if z is not None:
        z = np.asarray(z, dtype=float)
        if z.shape != t.shape:
            raise InputError(f"z has shape {z.shape} but t has shape {t.shape}")
        if not np.any(np.isfinite(z)):
            z = None
    if t.size < MIN_SAMPLES:
        raise InputError(
            f"only {t.size} samples: the measurement needs at least {MIN_SAMPLES} (in practice "
            "a few modulation cycles at 15 or more samples per swing); give a longer record"
        )
    for name, arr in (("t", t), ("x", x), ("y", y), ("z", z)):
        if arr is not None and not np.all(np.isfinite(arr)):
            bad = int(np.argmax(~np.isfinite(arr)))
            raise InputError(
                f"{name}[{bad}] = {float(arr[bad])!r} is not finite: drop the samples with missing "
                "positions (dropped frames are fine) before measuring"
            )
    d = np.diff(t)
    if np.any(d <= 0.0):
        bad = int(np.argmax(d <= 0.0))
        what = "repeats" if d[bad] == 0.0 else "goes back from"
        raise InputError(
            f"the time {what} t[{bad}] = {float(t[bad])!r} s at t[{bad + 1}] = "
            f"{float(t[bad + 1])!r} s: times must increase strictly; sort the samples and drop "
            "duplicate frames"
        )
    return t, x, y, z


def _gaps(t: NDArray) -> tuple[dict[str, Any], float]:
    d = np.diff(t)
    med = float(np.median(d))
    big = d > GAP_FACTOR * med
    return {"count": int(big.sum()), "longest_s": float(d.max()) if d.size else 0.0}, med


# --------------------------------------------------------------------------- main entry


@dataclass(frozen=True)
class _Record:
    """The checked samples and their sampling (step 1 of the module docstring)."""

    t: NDArray  # times, s, strictly increasing
    x: NDArray  # positions as given, m
    y: NDArray
    z: NDArray | None
    gaps: dict[str, Any]  # {"count", "longest_s"}
    dt_med: float  # median sampling interval, s
    span: float  # t[-1] - t[0], s


@dataclass(frozen=True)
class _Swing:
    """The swing found in the data: its frequency and the windowed fits (steps 2-4)."""

    xy: NDArray  # (n, 2) positions about their mean, m
    centre: list[float]  # the equilibrium point [x, y]: the mean plus the fits' median offset, m
    omega: float  # refined swing angular frequency, rad/s
    period: float  # 2 pi / omega, s
    per_period: float  # samples per period at the coarse frequency
    window_periods: float  # the short windows' length actually used, swing periods
    fits: _Fits
    unwrapped: NDArray  # the windows' azimuths on one branch, rad
    good: NDArray  # bool mask of the fitted windows
    noise: float  # tracking noise per coordinate, m
    top: float  # largest windowed envelope S, m
    even: bool = False  # the 2 omega terms are fitted (a bounce seen in x, y)
    even_m: float = 0.0  # median amplitude of that component, m


@dataclass(frozen=True)
class _Cycles:
    """Maxima of the envelope and the plateaus around them (steps 5-6)."""

    maxima: NDArray  # refined times of every maximum, s
    kept: NDArray  # times of the maxima with complete plateaus, s
    kept_err: NDArray  # their standard errors, s
    cycle0: float  # mean spacing of the unrefined maxima, s
    halfwidth: float  # half-width of the plateau windows, s
    plate: _Fits  # one fit per kept maximum
    azimuth: NDArray  # plateau azimuths on the unwrapped branch, rad
    sigma: NDArray  # their standard errors, rad


def _no_swing_message(what: str, z: NDArray | None) -> str:
    return (
        f"{what}{_bounce_note(z)} - pure bouncing has no swing plane to precess; start the "
        "spring with a horizontal displacement"
    )


def _coarse_swing(rec: _Record) -> tuple[list[float], NDArray, float, float]:
    """Mean position, centred ``(x, y)``, coarse swing frequency (Hz) and samples per period.

    Raises when there is no horizontal motion, the sampling is too coarse for the swing or the
    record spans too few swings.
    """
    mean_xy = [float(np.mean(rec.x)), float(np.mean(rec.y))]
    xy = np.empty((rec.t.size, 2))  # the centred positions, made once (2M samples: 32 MB)
    xc, yc = xy[:, 0], xy[:, 1]
    np.subtract(rec.x, mean_xy[0], out=xc)
    np.subtract(rec.y, mean_xy[1], out=yc)
    if math.sqrt(float(np.mean(xc * xc + yc * yc))) < 1e-7:
        raise InputError(
            _no_swing_message("no horizontal motion: x and y are constant to 0.1 micrometre", rec.z)
        )
    _check_gaps(rec)
    # one spectrum for both searches (the swing's band and the half of it), then freed
    spectrum = _GridSpectrum(rec.t, [xc, yc], rec.dt_med)
    f0 = swing_frequency_hz(rec.t, xc, yc, dt=rec.dt_med, spectrum=spectrum)
    f0 = _swing_not_bounce(rec, xc, yc, f0, spectrum)
    del spectrum
    period = 1.0 / f0
    per_period = period / rec.dt_med
    if per_period < MIN_SAMPLES_PER_PERIOD:
        raise InputError(
            f"the sampling ({1.0 / rec.dt_med:.3g} samples/s) resolves the swing at {f0:.3g} Hz "
            f"with only {per_period:.2g} samples per period; need at least "
            f"{MIN_SAMPLES_PER_PERIOD:g} (the fit includes the third harmonic; 15 or more "
            "recommended): film at a higher frame rate"
        )
    if rec.span < NO_SWING_IN_PERIODS * period and rec.span >= LONG_RECORD_S:
        # the spectrum peaks at the lowest frequency searched: a drift, not a swing
        raise InputError(
            f"x and y do not swing: over {rec.span:.3g} s their spectrum has no peak above 3 "
            "cycles per record (a drift or a jump, not an oscillation); check that x and y are "
            "the bob's positions and t its times"
        )
    if rec.span < 10.0 * period and rec.span >= LONG_RECORD_S:
        # minutes of record whose strongest motion spans a tenth of it or more: a random walk
        # or a slow drift of the tracked point, not a swing (which is seconds long)
        raise InputError(
            f"x and y do not swing: over {rec.span:.3g} s their strongest motion has a period "
            f"of {period:.3g} s ({rec.span / period:.2g} per record) - a random walk or a slow "
            "drift, not a pendulum's swing of a few seconds; check that x and y are the bob's "
            "positions and t its times"
        )
    if rec.span < 10.0 * period:
        raise InputError(
            f"the record lasts {rec.span:.3g} s, only {rec.span / period:.2g} swing periods: a "
            "modulation cycle spans many swings, so record for at least a few minutes"
        )
    return mean_xy, xy, f0, per_period


def _swing_not_bounce(
    rec: _Record, xc: NDArray, yc: NDArray, f0: float, spectrum: _GridSpectrum | None = None
) -> float:
    """``f0``, or the peak near ``f0 / 2`` when that holds at least :data:`HALF_PEAK_FRACTION`
    of the power at ``f0``: a bounce seen in x, y (an oblique camera at a low elevation) can
    outweigh the swing, whose horizontal motion has no component below its own frequency.
    ``spectrum``: the :class:`_GridSpectrum` of ``xc, yc`` on the median interval, if made."""
    from swingspring_mj.measure._tracked_fits import _dft_power, _peak_frequency

    lo = max(0.4 * f0, 3.0 / rec.span)
    if lo >= 0.6 * f0:
        return f0
    try:
        f_half = _peak_frequency(
            rec.t, [xc, yc], lo, 0.6 * f0, refine=False, dt=rec.dt_med, spectrum=spectrum
        )
    except InputError:
        return f0
    if spectrum is not None:
        # the half band's highest bin far below the swing's on the grid: a component at f0 / 2
        # keeps 98 % of its power through the linear interpolation (14 or more samples per its
        # period) and noise differs by a few times (the shipped clip: 9e-6 on the grid, 5e-5
        # on the samples), so the samples' two DFTs (2M samples: 0.2 s) cannot reach the
        # fraction and are spared
        swing_bin = spectrum.peak_bin(3.0 / rec.span, 0.5 / rec.dt_med)
        half, top = spectrum.power([spectrum.peak_bin(lo, 0.6 * f0), swing_bin])
        if half < HALF_PEAK_FRACTION / GRID_MARGIN * top:
            return f0
    p0 = _dft_power(rec.t, [xc, yc], f0)
    if _dft_power(rec.t, [xc, yc], f_half) >= HALF_PEAK_FRACTION * p0:
        return f_half
    return f0


def _check_gaps(rec: _Record) -> None:
    """Refuse a record with a hole of a quarter of its length: two records, not one."""
    d = np.diff(rec.t)
    i = int(np.argmax(d))
    if d[i] > LONGEST_GAP_FRACTION * rec.span:
        raise InputError(
            f"the record has a gap of {d[i]:.4g} s (from t = {rec.t[i]:.4g} s to "
            f"{rec.t[i + 1]:.4g} s), {100 * d[i] / rec.span:.0f} % of its length: measure the "
            "stretches on either side separately"
        )


def _windowed_series(
    t: NDArray,
    xy: NDArray,
    omega: float,
    window_periods: float,
    even: bool = False,
    dt_med: float | None = None,
) -> tuple[_Fits, NDArray]:
    """The short windows' fits at ``omega`` (rad/s), every half period, and their unwrapping
    (``dt_med``: the median sampling interval, s, when known)."""
    per = 2.0 * math.pi / omega
    h = 0.5 * window_periods * per
    centres = np.arange(t[0] + h, t[-1] - h + 1e-12, 0.5 * per)
    fits = _fit_windows(t, xy, centres, h, omega, per, even, dt_med)
    return fits, _unwrap_robust(fits.az, fits.sigma)


def _even_component(
    t: NDArray,
    xy: NDArray,
    omega: float,
    window_periods: float,
    fits: _Fits,
    dt_med: float | None = None,
) -> float | None:
    """Median amplitude (m) of a component of ``x, y`` at twice the swing frequency, when it
    stands out (module docstring, "Bounce seen in x, y"); None when there is none."""
    # every fourth window (two swing periods apart) is enough to see it, at a quarter the cost
    per = 2.0 * math.pi / omega
    centres = fits.tc[::4]
    even = _fit_windows(t, xy, centres, 0.5 * window_periods * per, omega, per, True, dt_med)
    good = np.isfinite(even.env) & np.isfinite(fits.env[::4])
    if good.sum() < 10 or even.even is None:
        return None
    amp = float(np.median(even.even[good]))
    noise = float(np.nanmedian(fits.rms))
    floor = EVEN_NOISE_FACTOR * noise * math.sqrt(8.0 / float(np.median(fits.n[::4][good])))
    if amp > max(floor, EVEN_FRACTION * float(np.median(fits.env[::4][good]))):
        return amp
    return None


def _find_swing(rec: _Record, window_periods: float) -> _Swing:
    """Centre, swing frequency and windowed fits (steps 2-4); raises when there is no swing."""
    mean_xy, xy, f0, per_period = _coarse_swing(rec)
    # at low frame rates a window must span more periods to hold enough samples
    window_periods = max(window_periods, SAMPLES_PER_COLUMN * _NCOL_NOISE / per_period)
    omega = 2.0 * math.pi * f0
    fits, unwrapped = _windowed_series(rec.t, xy, omega, window_periods, dt_med=rec.dt_med)
    even_m = _even_component(rec.t, xy, omega, window_periods, fits, rec.dt_med)
    even = even_m is not None
    if even:
        window_periods = max(window_periods, SAMPLES_PER_COLUMN * (_NCOL_NOISE + 4) / per_period)
        fits, unwrapped = _windowed_series(rec.t, xy, omega, window_periods, even, rec.dt_med)
    omega = _refine_frequency(fits, unwrapped, omega)
    fits, unwrapped = _windowed_series(rec.t, xy, omega, window_periods, even, rec.dt_med)
    period = 2.0 * math.pi / omega
    good = np.isfinite(fits.env)
    if good.sum() < 10:
        raise InputError(
            "fewer than 10 swing windows could be fitted: the record has too many or too long "
            f"gaps (longest {rec.gaps['longest_s']:.3g} s against a swing period of "
            f"{period:.3g} s); measure a stretch without long gaps"
        )
    noise = float(np.nanmedian(fits.rms))
    offsets = fits.offset[good]
    centre = [
        mean_xy[0] + float(np.median(offsets[:, 0])),
        mean_xy[1] + float(np.median(offsets[:, 1])),
    ]
    top = float(np.max(fits.env[good]))
    # Noise of the windowed envelope: each of the four coefficients has variance ~ 2 s^2 / n, so
    # pure noise gives S ~ noise sqrt(8 / n); a swing must stand well above that.
    env_noise = noise * math.sqrt(8.0 / float(np.median(fits.n[good])))
    if top <= 5.0 * env_noise:
        raise InputError(
            _no_swing_message(
                f"no horizontal swing: its amplitude ({1e3 * top:.3g} mm) is at the noise level "
                f"({1e3 * noise:.3g} mm per sample)",
                rec.z,
            )
        )
    bottom = float(np.min(fits.env[good]))
    depth = (top - bottom) / top
    if depth < MIN_DEPTH + 4.0 * env_noise / top:
        raise InputError(
            f"the swing amplitude is not modulated (it varies by only {100 * depth:.2g} % over "
            f"{rec.span:.4g} s): there are no modulation cycles and no steps to measure; the "
            "spring is far from the 2:1 tuning or started without vertical motion - check the "
            "tuning (f_bounce = 2 f_swing) or start it bouncing as well as swinging"
        )
    return _Swing(
        xy,
        centre,
        omega,
        period,
        per_period,
        window_periods,
        fits,
        unwrapped,
        good,
        noise,
        top,
        even,
        even_m or 0.0,
    )


def _find_maxima(
    rec: _Record, sw: _Swing, min_prominence: float
) -> tuple[NDArray, NDArray, NDArray, float, float]:
    """The envelope's maxima (step 5): peak indices, refined times and their errors (s), the
    mean spacing of the peaks (s) and the prominence used (m)."""
    env_t, env = sw.fits.tc[sw.good], sw.fits.env[sw.good]
    bottom = float(np.min(env))
    hop = 0.5 * sw.period
    prominence = min_prominence * (sw.top - bottom)
    peaks, _ = find_peaks(
        env, prominence=prominence, distance=max(1, int(MIN_CYCLE_IN_PERIODS * sw.period / hop))
    )
    if peaks.size < 2:
        raise InputError(_too_short_message(rec.span, env_t, env, peaks, prominence))
    cycle0 = float(np.mean(np.diff(env_t[peaks])))
    if rec.span < 2.0 * cycle0:
        raise InputError(
            f"fewer than two modulation cycles: the record lasts {rec.span:.4g} s and the cycle "
            f"is about {cycle0:.4g} s; record at least {2.5 * cycle0:.0f} s (2.5 cycles)"
        )
    refine_half = max(sw.period, REFINE_FRACTION * cycle0)
    half_window = 0.5 * sw.window_periods * sw.period
    where = np.flatnonzero(sw.good)[peaks]  # the maxima's windows among all of them
    tmax, tmax_err = _refine_maxima(
        rec.t, sw.xy, sw.fits, where, refine_half, sw.omega, half_window, sw.even, rec.dt_med
    )
    return peaks, tmax, tmax_err, cycle0, prominence


def _find_cycles(
    rec: _Record, sw: _Swing, plateau_fraction: float, min_prominence: float
) -> _Cycles:
    """Maxima with complete plateaus and the plateau azimuths on the unwrapped branch (5-6)."""
    peaks, tmax, tmax_err, cycle0, prominence = _find_maxima(rec, sw, min_prominence)
    k_periods = max(
        2,
        round(2.0 * plateau_fraction * cycle0 / sw.period),
        math.ceil(SAMPLES_PER_COLUMN * _NCOL_NOISE / sw.per_period),
    )
    ph = 0.5 * k_periods * sw.period
    inside = (tmax - ph >= rec.t[0]) & (tmax + ph <= rec.t[-1])
    kept, kept_err = tmax[inside], tmax_err[inside]
    if kept.size < 2:
        env_t, env = sw.fits.tc[sw.good], sw.fits.env[sw.good]
        raise InputError(_too_short_message(rec.span, env_t, env, peaks, prominence, cycle0))
    plate = _fit_windows(rec.t, sw.xy, kept, ph, sw.omega, sw.period, sw.even, rec.dt_med)
    if not np.all(np.isfinite(plate.az)):
        bad = kept[~np.isfinite(plate.az)]
        raise InputError(
            "the plateau fit failed at t = "
            + ", ".join(f"{v:.4g} s" for v in bad)
            + ": too few samples there (a long gap in the record); measure a stretch without "
            "long gaps"
        )
    fin = np.isfinite(sw.unwrapped)
    if not np.any(fin):
        raise InputError(
            "the swing-plane azimuth is undefined in every window (its error exceeds "
            f"{math.degrees(RELIABLE_SIGMA_RAD):.0f} deg everywhere): the swing is nearly "
            "circular or lost in the noise; track more precisely or swing the spring flatter"
        )
    ref = np.interp(kept, sw.fits.tc[fin], sw.unwrapped[fin])
    p_az = plate.az + math.pi * np.round((ref - plate.az) / math.pi)
    return _Cycles(tmax, kept, kept_err, cycle0, ph, plate, p_az, plate.sigma)


def _precession_warnings(
    sw: _Swing,
    cy: _Cycles,
    steps: NDArray,
    step_err: NDArray,
    mean: float,
    stderr: float | None,
    trend: DecayTrend | None = None,
) -> list[str]:
    """Warnings about the steps themselves: uncertain, poorly defined, irregular, planar."""
    out: list[str] = []
    p_sig_deg = np.degrees(cy.sigma)
    planar = _is_planar(cy.plate)
    if (
        stderr is not None
        and (
            stderr > UNTRUSTWORTHY_STDERR_DEG
            or (abs(mean) > 0 and stderr > UNTRUSTWORTHY_STDERR_FRACTION * abs(mean))
        )
        and not planar
        and not (trend is not None and trend.decaying)
    ):
        out.append(
            f"the precession per cycle is uncertain: {mean:+.3g} +- {stderr:.2g} deg; the noise "
            f"({1e3 * sw.noise:.2g} mm) is large against the swing ({1e3 * sw.top:.3g} mm) or "
            "there are too few cycles - film more cycles or track more precisely"
        )
    if trend is not None and trend.decaying and stderr is not None and not planar:
        out.append(
            f"the precession per cycle's record mean is {mean:+.4g} +- {stderr:.2g} deg: its "
            "error is that of a drifting step (the decay), not only of the noise; the step's "
            "trend is the decay's step slope"
        )
    if np.any(p_sig_deg > PLATEAU_SIGMA_WARN_DEG):
        out.append(
            "a plateau azimuth is poorly defined (standard error up to "
            f"{float(np.max(p_sig_deg)):.2g} deg): the swing is nearly circular or noisy at a "
            "maximum, so its steps carry large errors"
        )
    n = steps.size
    if n < 2:
        out.append(
            "only one step (two complete plateaus): its error cannot be checked against the "
            "scatter of several steps; record more modulation cycles"
        )
    elif stderr is not None and n >= 3:
        expected = _expected_step_variance(step_err, p_sig_deg[0], p_sig_deg[-1])
        observed = float(np.var(steps, ddof=1))
        if trend is not None and trend.decaying:  # a drift is not a scatter
            observed = residual_scatter(steps) ** 2
        if observed > 9.0 * max(expected, 1e-12) and math.sqrt(observed) > 1.0:
            out.append(
                f"the steps scatter by {math.sqrt(observed):.2g} deg, more than their errors "
                "explain: the precession is not regular (irregular modulation or a disturbed "
                "spring), so the mean step does not characterise it"
            )
    if planar and stderr is not None and abs(mean) < max(3.0 * stderr, 0.5):
        out.append(
            f"the swing is planar (minor/major axis {float(_axis_ratio(cy.plate).max()):.2g}) "
            f"and the swing plane does not precess ({mean:+.2g} +- {stderr:.2g} deg per cycle): "
            "give the bob a small sideways push to see stepwise precession"
        )
    return out


def _record_warnings(
    rec: _Record, sw: _Swing, cy: _Cycles, period_mean: float, trend: DecayTrend | None = None
) -> list[str]:
    """Warnings about the cycles and the record: short or irregular cycles, gaps, noise; for a
    decaying record the cycles' scatter is taken about their trend (a drift is not noise)."""
    out: list[str] = []
    period = sw.period
    if cy.cycle0 < SHORT_CYCLE_IN_PERIODS * period:
        out.append(
            f"the modulation cycle ({cy.cycle0:.3g} s) spans only {cy.cycle0 / period:.2g} swing "
            "periods: plateaus and bursts are not separated, so the steps are not a stepwise "
            "precession; the spring is probably far from the 2:1 tuning"
        )
    spacing = np.diff(cy.kept)
    scatter = float(np.std(spacing, ddof=1)) if spacing.size >= 2 else 0.0
    if trend is not None and trend.decaying and spacing.size >= 3:
        scatter = residual_scatter(spacing)
    if spacing.size >= 2 and scatter > CYCLE_SCATTER_WARN * period_mean:
        out.append(
            f"the modulation cycles are irregular (their lengths scatter by "
            f"{100 * scatter / period_mean:.0f} %"
            + (" about their trend" if trend is not None and trend.decaying else "")
            + "): some maxima of the "
            "swing amplitude may be noise, so the cycles and steps are unreliable"
        )
    if rec.gaps["longest_s"] > 0.25 * period:
        out.append(
            f"the record has gaps up to {rec.gaps['longest_s']:.3g} s (a swing period is "
            f"{period:.3g} s): windows across them were skipped"
        )
    if not PLAUSIBLE_PERIOD_S[0] <= period <= PLAUSIBLE_PERIOD_S[1]:
        out.append(
            f"the swing period is {period:.3g} s, that of a pendulum "
            f"{9.81 * period**2 / (4 * math.pi**2):.3g} m long: if the times are not in seconds, "
            "give their unit"
        )
    unreliable = float(np.mean(sw.fits.sigma[sw.good] >= RELIABLE_SIGMA_RAD))
    if unreliable > 0.5:
        out.append(
            f"{100 * unreliable:.0f} % of the swing windows have an azimuth error above "
            f"{math.degrees(RELIABLE_SIGMA_RAD):.0f} deg: the azimuth series is mostly noise"
        )
    return out


def _params_warnings(params: SpringParams | None, omega: float) -> list[str]:
    """A warning when given parameters' pendular frequency does not match the data's swing."""
    if params is None:
        return []
    f_swing = omega / (2.0 * math.pi)
    f_par = params.omega_R / (2.0 * math.pi)
    if abs(f_swing / f_par - 1.0) <= PARAMS_FREQ_RTOL:
        return []
    l_data = params.g / omega**2
    return [
        f"the given parameters do not match the data: their pendular frequency is "
        f"{f_par:.4g} Hz but the data swing at {f_swing:.4g} Hz (l = g / omega^2 = "
        f"{l_data:.4g} m); check the given length l and gravity g"
    ]


def _vertical(
    rec: _Record, sw: _Swing, notes: list[str]
) -> tuple[float | None, float | None, list[float]]:
    """Bounce frequency (Hz), tuning ``f_b / 2 f_s`` and the ``z`` of the centre (if any);
    a ``z`` without a bounce near ``2 f_s`` gets None for both and a note in ``notes``."""
    if rec.z is None:
        return None, None, []
    centre = [float(np.mean(rec.z))]
    reason = no_bounce_reason(rec.t, rec.z, sw.omega / (2.0 * math.pi))
    if reason is not None:
        notes.append(reason)
        return None, None, centre
    zc = rec.z - centre[0]
    f_bounce = _bounce_frequency(rec.t, zc, sw.omega, sw.period, rec.dt_med)
    return f_bounce, f_bounce / (2.0 * (sw.omega / (2.0 * math.pi))), centre


#: Longest fitting window accepted, swing periods: a longer one spans a modulation cycle (tens
#: of swings), which the windows must resolve.
MAX_WINDOW_PERIODS = 50.0


def _in_range(
    value: object, name: str, lo: float, hi: float, unit: str, *, zero: bool = False
) -> float:
    """``value`` as a float in ``(lo, hi]`` (``[lo, hi]`` with ``zero``), else an
    :class:`InputError` naming ``name``."""
    from swingspring_mj.core._validate import is_number

    v = float(value) if is_number(value) else math.nan  # type: ignore[arg-type]
    if not (lo < v <= hi or (zero and v == lo)):
        above = f"{lo:g} or more" if zero else f"a number above {lo:g}"
        raise InputError(
            f"{name} = {value!r} is not allowed: give {above} and at most {hi:g} "
            f"({unit}), or leave it out for the default",
            parameter=name,
        )
    return v


def measure_arrays(
    t: ArrayLike,
    x: ArrayLike,
    y: ArrayLike,
    z: ArrayLike | None = None,
    *,
    params: SpringParams | None = None,
    window_periods: float = 2.0,
    plateau_fraction: float = 0.1,
    min_prominence: float = 0.2,
    notes: list[str] | None = None,
) -> TrackedResult:
    """The windowed least-squares measurement (module docstring) on raw arrays.

    Parameters
    ----------
    t : array_like, shape (n,)
        Times, s, strictly increasing (any spacing; gaps allowed).
    x, y : array_like, shape (n,)
        Horizontal position in any fixed frame (the origin need not be the equilibrium), m.
    z : array_like, shape (n,), optional
        Vertical position, m; gives the bounce frequency and the tuning.
    params : SpringParams, optional
        When given, their pendular frequency is checked against the data (a warning if they
        differ by more than 5 %); never used for the measurement itself.
    window_periods : float
        Length of the short fitting windows, swing periods (default 2).
    plateau_fraction : float
        Half-width of the plateau window in modulation cycles (default 0.1, as the conic
        method).
    min_prominence : float
        Smallest prominence of a maximum of the envelope, fraction of its range (default 0.2).
    notes : list of str, optional
        Warnings from an earlier stage (e.g. the file reader), carried into the result.

    Returns
    -------
    TrackedResult

    Raises
    ------
    SwingSpringError
        Malformed or too short input, sampling too coarse for the swing, no horizontal swing,
        no modulation, fewer than two complete plateaus; each message names the fix.
    """
    window_periods = _in_range(
        window_periods, "window_periods", 0.0, MAX_WINDOW_PERIODS, "swing periods"
    )
    plateau_fraction = _in_range(
        plateau_fraction, "plateau_fraction", 0.0, 0.5, "modulation cycles"
    )
    min_prominence = _in_range(
        min_prominence, "min_prominence", 0.0, 1.0, "of the envelope's range", zero=True
    )
    t, x, y, z = _check_series(t, x, y, z)
    gaps, dt_med = _gaps(t)
    rec = _Record(t, x, y, z, gaps, dt_med, float(t[-1] - t[0]))
    sw = _find_swing(rec, window_periods)
    cy = _find_cycles(rec, sw, plateau_fraction, min_prominence)
    settings = {"plateau_fraction": plateau_fraction, "min_prominence": min_prominence}
    return _windowed_result(rec, sw, cy, list(notes or []), params, settings)


def _windowed_result(
    rec: _Record,
    sw: _Swing,
    cy: _Cycles,
    notes: list[str],
    params: SpringParams | None,
    options: dict[str, float],
) -> TrackedResult:
    """Steps, period and their errors (step 7), the warnings, and the result."""
    steps, step_err, mean, stderr, step_var = _mean_and_error(
        np.degrees(cy.azimuth), np.degrees(cy.sigma)
    )
    _, _, period_mean, period_err, cycle_var = _mean_and_error(cy.kept, cy.kept_err)
    env_t, env = sw.fits.tc[sw.good], sw.fits.env[sw.good]
    trend = decay_trend(cy.kept, np.interp(cy.kept, env_t, env), steps)
    warn_list = [
        *notes,
        *([_even_note(sw)] if sw.even else []),
        *([decay_note(trend, mean, period_mean)] if trend.decaying else []),
        *_precession_warnings(sw, cy, steps, step_err, mean, stderr, trend),
        *_record_warnings(rec, sw, cy, period_mean, trend),
        *_params_warnings(params, sw.omega),
    ]
    f_bounce, tuning, centre_z = _vertical(rec, sw, warn_list)
    return TrackedResult(
        precession_per_cycle_deg=mean,
        precession_per_cycle_stderr_deg=stderr,
        steps_deg=steps,
        modulation_period_s=period_mean,
        modulation_period_stderr_s=period_err,
        n_cycles=int(steps.size),
        swing_frequency_hz=sw.omega / (2.0 * math.pi),
        bounce_frequency_hz=f_bounce,
        tuning=tuning,
        plateau_times_s=cy.kept,
        plateau_azimuth_deg=np.degrees(cy.azimuth),
        centre_m=[*sw.centre, *centre_z],
        noise_m=sw.noise,
        samples=int(rec.t.size),
        gaps=rec.gaps,
        method="windowed",
        warnings=warn_list,
        decay=trend.as_dict(),
        step_stderr_deg=step_err,
        plateau_azimuth_stderr_deg=np.degrees(cy.sigma),
        plateau_halfwidth_s=float(cy.halfwidth),
        maxima_times_s=cy.maxima,
        series_t=sw.fits.tc,
        series_azimuth_deg=np.degrees(sw.unwrapped),
        series_azimuth_stderr_deg=np.degrees(sw.fits.sigma),
        envelope_t=sw.fits.tc[sw.good],
        envelope_m=sw.fits.env[sw.good],
        path_t=rec.t,
        path_xy=np.column_stack([rec.x - sw.centre[0], rec.y - sw.centre[1]]),
        settings={
            "window_periods": sw.window_periods,
            **options,
            "window_s": sw.window_periods * sw.period,
            "noise_to_swing": sw.noise / sw.top,
            "swing_amplitude_m": sw.top,
            # the genuine step-to-step variation added to the stated errors (0: none
            # significant; None: the errors unknown, the scatter taken instead)
            "step_variation_deg": _root(step_var),
            "cycle_variation_s": _root(cycle_var),
        },
    )


def _root(variance: float) -> float | None:
    """The square root of a variance, None when it is not known (NaN)."""
    return math.sqrt(variance) if math.isfinite(variance) else None


def _even_note(sw: _Swing) -> str:
    return (
        f"x and y hold a component at twice the swing frequency ({1e3 * sw.even_m:.3g} mm, "
        f"{100 * sw.even_m / sw.top:.2g} % of the largest swing): the bounce seen by an oblique "
        "camera; it is fitted with the swing (2 f terms), so it neither turns the azimuth nor "
        "counts as noise"
    )


def _bounce_note(z: NDArray | None) -> str:
    if z is None:
        return ""
    return f" while z oscillates by {1e3 * math.sqrt(2.0) * float(np.std(z)):.3g} mm"


def _bounce_frequency(t: NDArray, zc: NDArray, omega: float, period: float, dt: float) -> float:
    """Mean frequency of the vertical oscillation, Hz.

    Windowed fits of ``z`` at ``2 omega`` (two swing periods, centred every half period, with
    the linear-in-time terms) and the drift of their phase, weighted by amplitude: the
    spectrum of ``z`` is split by its modulation into sidebands, so its highest peak need not
    be the carrier. The fits are solved together (:func:`_bounce_coefficients`).
    """
    half = max(period, 0.5 * SAMPLES_PER_COLUMN * 5 * dt)
    centres = np.arange(t[0] + half, t[-1] - half + 1e-12, 0.5 * period)
    lo = np.searchsorted(t, centres - half)
    hi = np.searchsorted(t, centres + half)
    use = hi - lo >= 15
    centres, lo, hi = centres[use], lo[use], hi[use]
    if centres.size < 4:
        return math.nan
    w2 = 2.0 * omega
    coef = _bounce_coefficients(t, zc, centres, lo, hi, w2, 2.0 * half)
    p = (coef[:, 1] - 1j * coef[:, 2]) * np.exp(-1j * w2 * centres)
    phase = np.unwrap(np.angle(p))
    slope = np.polyfit(centres, phase, 1, w=np.abs(p))[0]
    return float((w2 + slope) / (2.0 * math.pi))


#: Window samples (windows x the longest window) per block of :func:`_bounce_coefficients`:
#: its work arrays stay about 8 MB whatever the record's length.
_BOUNCE_BLOCK_ROWS = 1 << 17
#: A window whose normal matrix has a condition number above this is fitted by ``lstsq`` on
#: its samples instead: the normal equations square the design matrix's condition number, so
#: their error grows as it. Tracked windows have 25-70 (10-240 fps, up to 20 % of the frames
#: dropped); a window across a gap or a crowd of samples can have any.
_BOUNCE_MAX_COND = 1e3


def _bounce_coefficients(
    t: NDArray,
    zc: NDArray,
    centres: NDArray,
    lo: NDArray,
    hi: NDArray,
    w2: float,
    width: float,
) -> NDArray:
    """Least-squares coefficients of ``zc`` (m, shape (n,), at the times ``t``, s) in each
    window ``t[lo:hi]`` on ``1, cos psi, sin psi, r cos psi, r sin psi`` with ``psi = w2 (t -
    t_c)`` (``w2``, rad/s; ``t_c``: ``centres``, s) and ``r = (t - t_c) / width``: shape (k, 5).

    The normal equations of every window, a block of windows at a time, each padded to the
    longest window with zero rows (one matrix product gives ``F^T F`` and ``F^T z``), solved
    together: the same coefficients as ``lstsq`` on each window's samples to about 1e-14 of
    the window's largest (the design matrix is well conditioned: four bounce periods per
    window), at a third of the time (2M samples: 0.44 s against 1.5 s). A window whose normal
    matrix is ill-conditioned (:data:`_BOUNCE_MAX_COND`) is fitted by ``lstsq``.
    """
    k, n = centres.size, t.size
    L = int(np.max(hi - lo))
    step = max(1, _BOUNCE_BLOCK_ROWS // L)
    rows = min(step, k)
    # work arrays, allocated once: fresh ones per block cost more in page faults than the sums
    idx = np.empty((rows, L), dtype=np.intp)
    off = np.empty((rows, L), dtype=bool)
    tt = np.empty((rows, L))
    A = np.empty((rows, 6, L))  # the design matrices (transposed) and z below them
    AAt = np.empty((rows, 6, 6))
    G = np.empty((k, 5, 5))
    b = np.empty((k, 5))
    # the padding of every window points one past the samples, at zero z
    tx, zx = np.append(t, t[-1]), np.append(zc, 0.0)
    ar = np.arange(L)
    for j0 in range(0, k, step):
        j = slice(j0, min(j0 + step, k))
        m = j.stop - j0
        ii, oo, ta, Aa, Pa = idx[:m], off[:m], tt[:m], A[:m], AAt[:m]
        np.add(lo[j, None], ar[None, :], out=ii)
        np.greater_equal(ii, hi[j, None], out=oo)
        np.copyto(ii, n, where=oo)
        np.take(tx, ii, out=ta)
        np.subtract(ta, centres[j, None], out=ta)
        np.copyto(ta, 0.0, where=oo)  # so sin psi and r are 0 in the padding
        np.logical_not(oo, out=Aa[:, 0])
        np.multiply(ta, w2, out=Aa[:, 3])  # psi, overwritten below
        np.cos(Aa[:, 3], out=Aa[:, 1])
        np.copyto(Aa[:, 1], 0.0, where=oo)
        np.sin(Aa[:, 3], out=Aa[:, 2])
        np.divide(ta, width, out=ta)  # r
        np.multiply(ta, Aa[:, 1], out=Aa[:, 3])
        np.multiply(ta, Aa[:, 2], out=Aa[:, 4])
        np.take(zx, ii, out=Aa[:, 5])
        np.matmul(Aa, np.swapaxes(Aa, 1, 2), out=Pa)
        G[j] = Pa[:, :5, :5]
        b[j] = Pa[:, :5, 5]
    ev = np.linalg.eigvalsh(G)  # ascending; G is symmetric, positive semi-definite
    bad = ~(ev[:, 0] * _BOUNCE_MAX_COND >= ev[:, -1]) | ~(ev[:, -1] > 0)  # NaN too
    G[bad] = np.eye(5)  # keep the batched solve regular; these windows are fitted below
    coef = np.linalg.solve(G, b[:, :, None])[:, :, 0]
    for i in np.flatnonzero(bad):
        tw = t[lo[i] : hi[i]] - centres[i]
        r = tw / width
        cc, ss = np.cos(w2 * tw), np.sin(w2 * tw)
        F = np.column_stack([np.ones_like(tw), cc, ss, r * cc, r * ss])
        coef[i] = np.linalg.lstsq(F, zc[lo[i] : hi[i]], rcond=None)[0]
    return coef


def _axis_ratio(fits: _Fits) -> NDArray:
    sv = np.linalg.svd(fits.M, compute_uv=False)
    return sv[:, 1] / sv[:, 0]


def _is_planar(fits: _Fits) -> bool:
    return bool(np.all(_axis_ratio(fits) < 0.02))


def _too_short_message(
    span: float,
    env_t: NDArray,
    env: NDArray,
    peaks: NDArray,
    prominence: float,
    cycle: float | None = None,
) -> str:
    if cycle is None:
        troughs, _ = find_peaks(-env, prominence=prominence)
        marks = np.sort(np.concatenate([env_t[peaks], env_t[troughs]]))
        cycle = 2.0 * float(np.mean(np.diff(marks))) if marks.size >= 2 else None
    where = ", ".join(f"{env_t[p]:.4g} s" for p in peaks) or "none"
    advice = (
        f"the modulation cycle is about {cycle:.4g} s, so record at least {2.5 * cycle:.0f} s"
        if cycle
        else "record at least 2.5 modulation cycles"
    )
    return (
        f"fewer than two modulation cycles: the record lasts {span:.4g} s and has "
        f"{peaks.size} maxima of the swing amplitude (at {where}) but a step needs two with "
        f"complete plateaus; {advice}"
    )


# --------------------------------------------------------------------------- method choice


def _uniform(t: NDArray, d: NDArray | None = None, med: float | None = None) -> bool:
    """Every interval of ``t`` within ``1e-6`` of the median (``d``, ``med``: the intervals
    and their median, when known)."""
    d = np.diff(t) if d is None else d
    med = float(np.median(d)) if med is None else med
    return bool(np.all(np.abs(d - med) <= 1e-6 * med))


def measure_trajectory(
    traj: Trajectory,
    *,
    method: str = "auto",
    params: SpringParams | None = None,
    warn: bool = True,
    **options: Any,
) -> TrackedResult:
    """Precession per modulation cycle of a trajectory from any source, with uncertainties.

    Parameters
    ----------
    traj : Trajectory
        A simulation (any engine) or data read by :func:`swingspring_mj.measure._tabular.read_any`
        (``engine="data"``; ``z`` all NaN when the data have no z).
    method : {"auto", "conic", "windowed"}
        ``"windowed"``: the data-robust estimator of this module. ``"conic"``: the paper's
        three-point conic fit (:func:`swingspring_mj.measure_precession`). ``"auto"``
        (default) picks ``"conic"`` for clean, densely sampled series (module docstring, "Method
        rule") and ``"windowed"`` otherwise.
    params : SpringParams, optional
        Parameters to check the data against. Default: ``traj.params`` when the trajectory is a
        simulation (:attr:`~swingspring_mj.Trajectory.params_known`), else none.
    warn : bool
        Also issue each warning as a :class:`TrackedMeasurementWarning` (default True; the CLI
        passes False and prints ``result.warnings``).
    **options
        ``window_periods``, ``plateau_fraction``, ``min_prominence`` of :func:`measure_arrays`.
    """
    if method not in METHODS:
        raise InputError(
            f"the method {method!r} is not known; choose one of {', '.join(METHODS)}",
            parameter="method",
        )
    known = traj.params_known
    if params is None and known:
        params = traj.params
    notes = list(traj.settings.get("reader_warnings", []))
    z = traj.z if np.any(np.isfinite(traj.z)) else None
    simulation = _is_simulation(traj, known)
    try:
        windowed = measure_arrays(traj.t, traj.x, traj.y, z, params=params, notes=notes, **options)
    except SwingSpringError as exc:
        # a simulation the windowed fit cannot take (e.g. 4-6 samples per swing) may still be
        # measurable by the conic fit, which needs only 4 samples per period
        if method == "windowed" or not simulation:
            raise
        return _issued(_conic_result(traj, _stub_result(traj, notes, str(exc)), known), warn)
    chosen = _auto_method(traj, windowed, simulation) if method == "auto" else method
    result = windowed if chosen == "windowed" else _conic_result(traj, windowed, known)
    return _issued(result, warn)


def _issued(result: TrackedResult, warn: bool) -> TrackedResult:
    """``result``, its warnings also issued as :class:`TrackedMeasurementWarning` if ``warn``."""
    if warn:
        for w in result.warnings:
            warnings.warn(w, TrackedMeasurementWarning, stacklevel=3)
    return result


def _auto_method(traj: Trajectory, windowed: TrackedResult, simulation: bool) -> str:
    """The method rule (module docstring): ``"conic"`` for clean uniformly sampled series that
    are the project's own simulations or densely sampled, else ``"windowed"``."""
    d = np.diff(traj.t)
    med = float(np.median(d))
    per_period = (1.0 / windowed.swing_frequency_hz) / med
    clean = (
        _uniform(np.asarray(traj.t), d, med)
        and windowed.settings["noise_to_swing"] < AUTO_CONIC_NOISE
        and (simulation or per_period >= AUTO_CONIC_SAMPLES_PER_PERIOD)
    )
    return "conic" if clean else "windowed"


def _stub_result(traj: Trajectory, notes: list[str], why: str) -> TrackedResult:
    """What :func:`_conic_result` needs when the windowed fit could not run on a simulation."""
    t = np.asarray(traj.t)
    gaps, _ = _gaps(t)
    try:
        f = swing_frequency_hz(t, traj.x, traj.y)
    except SwingSpringError:
        f = traj.params.omega_R / (2.0 * math.pi)
    has_z = bool(np.all(np.isfinite(traj.z)))
    return TrackedResult(
        precession_per_cycle_deg=math.nan,
        precession_per_cycle_stderr_deg=None,
        steps_deg=np.zeros(0),
        modulation_period_s=math.nan,
        modulation_period_stderr_s=None,
        n_cycles=0,
        swing_frequency_hz=f,
        bounce_frequency_hz=None,
        tuning=None,
        plateau_times_s=np.zeros(0),
        plateau_azimuth_deg=np.zeros(0),
        centre_m=[0.0, 0.0, 0.0] if has_z else [0.0, 0.0],
        noise_m=math.nan,
        samples=int(t.size),
        gaps=gaps,
        method="windowed",
        warnings=[*notes, f"the windowed fit could not run ({why}); measured by the conic fit"],
        settings={"noise_to_swing": 0.0, "swing_amplitude_m": math.nan},
    )


def _conic_noise_note(w: TrackedResult) -> list[str]:
    """A warning when the noise the windowed fit estimated swamps the three-point fits."""
    if w.settings["noise_to_swing"] < AUTO_CONIC_NOISE:
        return []
    return [
        f"the three-point conic fit is dominated by noise here (noise "
        f"{1e3 * w.noise_m:.2g} mm on a {1e3 * w.settings['swing_amplitude_m']:.3g} mm "
        "swing): each fit sees the noise of three samples, so its steps cannot be "
        "trusted; use the windowed method"
    ]


def _is_simulation(traj: Trajectory, known: bool) -> bool:
    """A trajectory of an engine (with its spring known), not data from a reader
    (:data:`~swingspring_mj.measure._tabular.DATA_ENGINE`): measured exactly as ``precession``
    measures it, in paper coordinates."""
    from swingspring_mj.measure._tabular import DATA_ENGINE

    return known and traj.engine != DATA_ENGINE


def _conic_result(traj: Trajectory, w: TrackedResult, known: bool) -> TrackedResult:
    """The conic method's numbers in a :class:`TrackedResult` (frequencies etc. from ``w``)."""
    from swingspring_mj.measure._measure import measure_precession
    from swingspring_mj.measure._precession import precession

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if _is_simulation(traj, known):
            r = measure_precession(traj)
            cx, cy = 0.0, 0.0
        else:
            cx, cy = w.centre_m[0], w.centre_m[1]
            r = precession(
                traj.t, traj.x - cx, traj.y - cy, omega_R=2.0 * math.pi * w.swing_frequency_hz
            )
    notes = [str(c.message) for c in caught] + _conic_noise_note(w)
    n = r.n_cycles
    # steps (and cycle lengths) that share a plateau are anticorrelated
    stderr = _lag1_mean_error(r.steps_deg)
    perr = _lag1_mean_error(np.diff(r.plateau_times_s))
    centre = list(w.centre_m)
    if _is_simulation(traj, known):
        centre = [0.0, 0.0] + ([0.0] if len(centre) == 3 else [])
    t = np.asarray(traj.t)
    return TrackedResult(
        precession_per_cycle_deg=float(r.precession_per_cycle_deg),
        precession_per_cycle_stderr_deg=stderr,
        steps_deg=np.asarray(r.steps_deg),
        modulation_period_s=float(r.modulation_period_s),
        modulation_period_stderr_s=perr,
        n_cycles=int(n),
        swing_frequency_hz=w.swing_frequency_hz,
        bounce_frequency_hz=w.bounce_frequency_hz,
        tuning=w.tuning,
        plateau_times_s=np.asarray(r.plateau_times_s),
        plateau_azimuth_deg=np.asarray(r.plateau_azimuth_deg),
        centre_m=centre,
        noise_m=w.noise_m,
        samples=w.samples,
        gaps=w.gaps,
        method="conic",
        warnings=[*w.warnings, *notes],
        step_stderr_deg=np.full(n, math.nan),
        plateau_azimuth_stderr_deg=np.full(n + 1, math.nan),
        plateau_halfwidth_s=float(r.plateau_halfwidth_s),
        maxima_times_s=np.asarray(r.maxima_times_s),
        series_t=np.asarray(r.azimuth_t),
        series_azimuth_deg=np.degrees(r.azimuth_rad),
        series_azimuth_stderr_deg=np.full(r.azimuth_rad.shape, math.nan),
        envelope_t=t,
        envelope_m=np.asarray(r.envelope),
        path_t=t,
        path_xy=np.column_stack([traj.x - cx, traj.y - cy]),
        settings={**w.settings, "conic_bridged": int(r.n_bridged)},
    )
