"""Stepwise precession of the swing plane, measured per modulation cycle.

One algorithm for every engine; it sees only the sampled horizontal motion ``t, x, y`` (and,
optionally, an azimuth series computed elsewhere, e.g. the instantaneous-ellipse azimuth of
an engine that carries envelopes).

Algorithm
---------
1. **Horizontal amplitude envelope** ``S(t) = sqrt(2 <x^2 + y^2>)``, the running mean taken
   over one pendular period ``2 pi / omega_R`` centred on each sample (from the cumulative
   trapezoid integral, interpolated at ``t -+ pi / omega_R``, so any sampling works; within
   half a period of either end, where no full window fits, the nearest full-window value is
   held, so the ends cannot fake a maximum). For envelope motion ``S = sqrt(|a|^2 + |b|^2)``, the
   paper's ``S`` of Fig. 9.
2. **Modulation cycles**: the maxima of ``S``, averaged twice more over one pendular period
   (a quadratic B-spline window of three periods: the fast ripple of ``S``, which outnumbers
   the maxima of a shallow modulation and moves their times, goes down by two more orders),
   with a prominence of at least ``min_prominence`` times the range of ``S`` (this ignores the
   residual ripple at the fast frequency), each refined by a least-squares parabola over +-5 %
   of a cycle (at least one pendular period), its window centred on the vertex with soft
   edges, so the reading does not move with the sampling grid. The cycle length is the mean
   spacing of the maxima that are kept (step 4).
   **One floor**: a cycle spans at least ``MIN_CYCLE_IN_PERIODS`` pendular periods. If the
   prominent maxima come closer than that on average, the motion is refused (the beat of a
   detuned spring, ``2 pi / |sigma|``, or noise, which exchange little energy between bounce
   and swing: no stepwise precession). A modulation of any depth above ``_MIN_DEPTH`` (0.1 %)
   whose smoothed maxima are periodic is measured (the paper's state at ``omega_Z / omega_R =
   1.98``: 3.8 % deep, 178.87 s); a shallower one is refused with its depth. Maxima closer than
   the floor, or than a caller's longer ``min_cycle_s``, are not separate cycles.
3. **Azimuth series**: the three-point conic fit of :func:`swingspring_mj.measure._conic.conic_fit`
   (degenerate triples bridged), unless an azimuth series is given; either way it is unwrapped
   modulo 180 degrees.
4. **Plateaus**: around each maximum the azimuth is quasi-constant (the swing plane turns in
   bursts near the *minima* of ``S``). The plateau azimuth is the 10 %-trimmed mean of the
   unwrapped azimuth over a window centred on the maximum, of width ``2 plateau_fraction``
   cycles rounded to a whole number of pendular periods (at least one), so the fast wobble of
   the conic fit averages out, moved from the mean time of the window's samples to the
   maximum itself along the azimuth's local slope (a cubic's, least squares): a plateau that
   still turns, as in a shallow modulation, is read at its maximum. **Edges**: a maximum
   whose window does not fit inside the azimuth series (a partial cycle at the start or the
   end) is discarded, and maxima that are not interior (the run starting or ending at a
   maximum) are not detected at all; only complete plateaus enter the steps.
5. **Steps**: differences of consecutive plateau azimuths (degrees, signed: positive means the
   swing plane turned from +x towards +y). ``precession_per_cycle_deg`` and its spread (sample
   standard deviation, NaN for a single step), the number of cycles (steps), the cycle length,
   and two totals: ``total_change_deg`` = last plateau minus first plateau (= the sum of the
   steps) and ``series_change_deg`` = the change of the azimuth over the whole series (mean
   over the last pendular period minus mean over the first; includes the partial cycles at the
   ends).
6. **Bursts**: per step, the largest change of the azimuth between consecutive accepted samples
   (``azimuth_largest_jump_deg``): above ``AMBIGUOUS_JUMP_DEG`` the sampling has not followed
   the turn, and for steps near 90 degrees its sense is then a guess (the measurement layer
   warns, :func:`swingspring_mj.measure._measure.sense_ambiguity`).

The sign of the steps is the sign of the precession rate ``Omega ~ J H`` (paper eq.
OmegaSpec): reversing the sense of rotation (``J -> -J``, e.g. ``y -> -y``) reverses the steps.
For planar motion (``J = 0``) the swing plane does not precess and the steps are 0.

Accuracy and sampling interval
------------------------------
Mean step (degrees) measured on 1000 s signals with ``omega_R = pi`` (``max dev`` = largest
deviation of a single synthetic step from 30 degrees; the last three columns are the paper's
case from the modulation equations (2.8)-(2.10), reconstructed, with the conic-fit and the
instantaneous-ellipse azimuth, and from the cubic equations (2.2)-(2.4) integrated with DOP853
at rtol 1e-11, with the conic fit):

=============  ===========  ========  ================  ==================  ============
sample_dt (s)  synthetic    max dev   modulation conic  modulation ellipse  cubic conic
=============  ===========  ========  ================  ==================  ============
0.01           30.000000    4e-13     29.964725         29.964725           29.964847
0.02           29.999991    5e-5      29.964725         29.964725           29.964852
0.05           30.000000    2e-14     29.964725         29.964725           29.964856
0.1            30.000000    3e-4      29.964725         29.964725           29.964833
0.2            30.000125    6e-4      29.964725         29.964725           29.964784
=============  ===========  ========  ================  ==================  ============

On the full nonlinear ``mujoco`` engine (paper case, default settings) the mean step is
29.74438, 29.74438 and 29.74438 degrees at 0.02, 0.05 and 0.2 s (spread < 1e-5 degrees),
cycle 167.01 s, with no bridged triple. (The table and this paragraph predate the smoothed
maxima and the plateaus read at the maxima, issue 20: on ``exact``, 1000 s, the step is now
29.7443967, 29.7443962, 29.7443952, 29.7443953 and 29.7443953 deg at 0.01, 0.02, 0.05, 0.1 and
0.2 s, the cycle 167.00692 s at each; the reference, 10000 s at rtol 1e-13, is 29.7443969 deg
and 167.006923 s. The once-smoothed envelope with the parabola centred on the sample read the
1000-s cycle as 167.0074 s and the ``modulation`` engine's as 167.20146 s; it is now
167.20094 s against the closed form's 167.200937 s, and the step 29.9647277 deg against
29.9647279.)

The synthetic signal is ``x + i y = S(t) e^{i Theta(t)} (A cos w t + i B sin w t)`` with
``Theta`` stepping by exactly 30 degrees in smooth bursts at the minima of ``S``. The cycle
length is 167.20 s (modulation) and 167.27 s (cubic) at every interval. On the modulation
signal the conic-fit and instantaneous-ellipse plateau azimuths differ by at most 3e-5
degrees (0.2 s) down to 2e-6 degrees (0.01 s). The result is insensitive to the sampling
interval because each conic fit is exact for an ellipse whatever the phase step between
samples and the plateau averages whole pendular periods; what remains is the conic fit's
fast wobble (+-0.07 degrees at 0.2 s on the synthetic signal, first order in the rate of
change of the ellipse), which the plateau mean reduces to < 1e-3 degrees. The sampling must
resolve the fast motion: an interval above a fifth of a pendular period
(``MIN_SAMPLES_PER_PERIOD``; 0.4 s in the paper case) is refused. At a quarter period the
first and third sample of every triple are antipodal, so every triple is degenerate, and close
to it the fit is ill-conditioned (the paper's case at 4.1 samples per period: 3.5e-3 deg off;
at 4, a quarter period, 8e-3 deg with the steps scattering by 0.46 deg, and 35 deg off at four
times the paper's amplitude); from 5 samples per period on the step is good to 2e-5 deg.

Cost: about 15-20 ms for 20,000 samples (the conic fit dominates).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swingspring_mj.core._errors import InputError, SwingSpringError
from swingspring_mj.core._sampling import DEFAULT_DT
from swingspring_mj.measure._conic import _check_positive, _validate_series, conic_fit
from swingspring_mj.measure._ellipse import unwrap_azimuth
from swingspring_mj.measure._peaks import find_peaks
from swingspring_mj.measure._result import deprecated_alias
from swingspring_mj.measure._run_length import (
    MIN_CYCLE_IN_PERIODS,
    MIN_SAMPLES_PER_PERIOD,
    RUN_CYCLES,
)

__all__ = [
    "AMBIGUOUS_JUMP_DEG",
    "AMBIGUOUS_STEP_MARGIN_DEG",
    "MIN_BURST_IN_PERIODS",
    "MIN_CYCLES",
    "MIN_CYCLE_IN_PERIODS",
    "MIN_SAMPLES_PER_PERIOD",
    "RUN_CYCLES",
    "PrecessionResult",
    "check_sampling_interval",
    "horizontal_envelope",
    "precession",
]

#: Fraction of the plateau samples cut at each end by the trimmed mean (robust to outliers).
_TRIM = 0.1


def trim_mean(a: ArrayLike, proportion: float) -> float:
    """Mean of ``a`` (1-D) without the ``int(proportion * n)`` lowest and highest values:
    :func:`scipy.stats.trim_mean`'s own steps (the same partition, the same mean, so the same
    bits), without importing ``scipy.stats`` (0.5-0.9 s of CPU in every sweep worker)."""
    a = np.asarray(a, dtype=np.float64)
    if a.size == 0:
        return math.nan
    low = int(proportion * a.size)
    high = a.size - low
    return np.mean(np.partition(a, (low, high - 1))[low:high])


#: Relative modulation depth of S below which the motion counts as unmodulated.
_MIN_DEPTH = 1e-3
#: Half-width of the parabola fit that refines each maximum, in cycles.
_REFINE_FRACTION = 0.05
#: Fewest modulation cycles a run must span for its step to be reported: one step needs a whole
#: cycle between two plateaus plus the rise to the first.
MIN_CYCLES = 2
#: Change of the azimuth between two consecutive accepted samples above which the sampling has
#: not followed a burst, degrees. The azimuth is defined modulo 180 degrees, so a change ``d``
#: and ``d -+ 180`` look alike and the unwrapping takes the nearer; near 90 degrees that is a
#: coin toss. Resolved bursts turn by at most ~13 degrees per sample (MuJoCo near ``H = 0``
#: sampled every 0.2 s; 3.3 at 0.05 s). An unresolved jump shows as nearly itself in the
#: envelopes' ellipse (60-80 deg) but the three-point conic fit spreads it over about four
#: samples (an 88-degree jump in 0.01 s, sampled every 0.05 s: 23 deg per sample).
AMBIGUOUS_JUMP_DEG = 15.0
#: Steps whose principal value lies within this of +-90 degrees are the ones whose sense can be
#: lost (orbits passing close to a circular swing, ``H -> 0``), degrees: an unresolved burst
#: at the coarsest accepted sampling (a fifth of a pendular period) still turns by > 80 degrees.
AMBIGUOUS_STEP_MARGIN_DEG = 10.0
#: Shortest burst, in pendular periods, whose sense the sampled path ``x, y`` carries: a faster
#: turn changes the shape of a nearly circular orbit within a fraction of one swing, and the
#: three-point conic fit follows it the wrong way (paper's spring, ``H -> 0``: right for bursts
#: of 0.77 s and longer, mixed at 0.51 s, wrong at 0.26 s and shorter, whatever the sampling).
MIN_BURST_IN_PERIODS = 1.0 / 3.0


@dataclass(frozen=True, eq=False)
class PrecessionResult:
    """Precession of the swing plane per modulation cycle.

    Implements :class:`~swingspring_mj.measure.PrecessionMeasurement` (the names a
    :class:`~swingspring_mj.TrackedResult` has too): ``precession_per_cycle_deg``,
    ``precession_per_cycle_stderr_deg`` (None: the conic fit gives no standard error),
    ``modulation_period_s``, ``steps_deg``, ``n_cycles``, ``plateau_times_s``,
    ``plateau_azimuth_deg``.

    Attributes
    ----------
    plateau_times_s : ndarray, shape (m,)
        Times of the maxima of horizontal excursion that have a complete plateau, s.
    plateau_azimuth_rad : ndarray, shape (m,)
        Azimuth of the swing plane on each plateau, rad (on the unwrapped series).
    steps_deg : ndarray, shape (m - 1,)
        Change of azimuth between consecutive plateaus, degrees (signed).
    precession_per_cycle_deg : float
        Mean of ``steps_deg``, degrees.
    step_std_deg : float
        Sample standard deviation of ``steps_deg``, degrees; NaN for a single step.
    modulation_period_s : float
        Mean spacing of the plateau times, s.
    n_cycles : int
        Number of complete cycles (steps), ``m - 1``.
    total_change_deg : float
        Last plateau azimuth minus first, degrees (= ``steps_deg.sum()``).
    series_change_deg : float
        Azimuth change over the whole series (mean over its last pendular period minus mean
        over its first), degrees; includes the partial cycles at both ends.
    maxima_times_s : ndarray
        All detected maxima of the horizontal amplitude, s, including those dropped as
        partial cycles.
    n_partial : int
        Number of detected maxima dropped because their plateau window left the series.
    plateau_halfwidth_s : float
        Half-width of the plateau window, s.
    azimuth_largest_jump_deg : ndarray, shape (m - 1,)
        Per step, the largest change of the azimuth between two consecutive accepted azimuth
        samples (across one sampling interval or one bridged gap) in the burst between the two
        plateaus, degrees (>= 0). Near 90 degrees the sense of the step is ambiguous: the
        azimuth is defined modulo 180 degrees and the unwrapping takes the nearer of ``d`` and
        ``d -+ 180`` (see :data:`AMBIGUOUS_JUMP_DEG`).
    azimuth_source : str
        ``"conic"`` (three-point conic fit) or ``"given"``.
    n_bridged : int
        Degenerate conic triples that were bridged (0 for a given azimuth).
    envelope : ndarray, shape (n,)
        Horizontal amplitude ``S(t)`` at the sample times, m.
    azimuth_t : ndarray, shape (k,)
        Times of the azimuth series used, s.
    azimuth_rad : ndarray, shape (k,)
        The unwrapped azimuth series used, rad.
    settings : dict
        ``omega_R``, ``plateau_fraction``, ``min_prominence``.
    """

    plateau_times_s: NDArray[np.float64]
    plateau_azimuth_rad: NDArray[np.float64]
    steps_deg: NDArray[np.float64]
    precession_per_cycle_deg: float
    step_std_deg: float
    modulation_period_s: float
    n_cycles: int
    total_change_deg: float
    series_change_deg: float
    maxima_times_s: NDArray[np.float64]
    n_partial: int
    plateau_halfwidth_s: float
    azimuth_largest_jump_deg: NDArray[np.float64]
    azimuth_source: str
    n_bridged: int
    envelope: NDArray[np.float64]
    azimuth_t: NDArray[np.float64]
    azimuth_rad: NDArray[np.float64]
    settings: dict[str, float] = field(default_factory=dict)

    @property
    def plateau_azimuth_deg(self) -> NDArray[np.float64]:
        """Plateau azimuths, degrees (``plateau_azimuth_rad`` in degrees)."""
        return np.degrees(self.plateau_azimuth_rad)

    @property
    def precession_per_cycle_stderr_deg(self) -> None:
        """Standard error of :attr:`precession_per_cycle_deg`: None, the conic fit of a
        simulation gives none (:attr:`step_std_deg` is the steps' spread)."""
        return None

    @property
    def mean_step_deg(self) -> float:
        """Deprecated name of :attr:`precession_per_cycle_deg` (the first release's)."""
        return deprecated_alias(self, "mean_step_deg", "precession_per_cycle_deg")

    @property
    def cycle_length_s(self) -> float:
        """Deprecated name of :attr:`modulation_period_s` (the first release's)."""
        return deprecated_alias(self, "cycle_length_s", "modulation_period_s")

    def summary(self) -> str:
        """One line: mean step, spread, cycles, cycle length, total."""
        return (
            f"{self.precession_per_cycle_deg:+.4f} deg/cycle (std {self.step_std_deg:.2g} deg) "
            "over "
            f"{self.n_cycles} cycles of {self.modulation_period_s:.4g} s; total "
            f"{self.total_change_deg:+.3f} deg"
        )


def horizontal_envelope(
    t: ArrayLike, x: ArrayLike, y: ArrayLike, *, omega_R: float
) -> NDArray[np.float64]:
    """Horizontal amplitude ``S = sqrt(2 <x^2 + y^2>)`` over one pendular period.

    Parameters
    ----------
    t : array_like, shape (n,)
        Times, s, strictly increasing.
    x, y : array_like, shape (n,)
        Horizontal position, m.
    omega_R : float
        Pendular frequency, rad/s; the running mean spans ``2 pi / omega_R`` centred on each
        sample (held at its nearest full-window value within half a period of the ends).

    Returns
    -------
    ndarray, shape (n,)
        ``S(t)``, m; equals ``sqrt(|a|^2 + |b|^2)`` for envelope motion.
    """
    t, x, y = _validate_series(t, x, y, min_samples=2, who="horizontal_envelope")
    w = _check_positive("omega_R", omega_R, "rad/s; use SpringParams.omega_R")
    half = math.pi / w
    F = _cumulative_trapezoid(x * x + y * y, t)
    if t[-1] - t[0] > 2.0 * half:
        # Near the ends a truncated window would pick up the fast ripple of x^2 + y^2 (and
        # fake maxima); hold the nearest full-window value there instead.
        tc = np.clip(t, t[0] + half, t[-1] - half)
        lo, hi = tc - half, tc + half
    else:
        lo, hi = np.full_like(t, t[0]), np.full_like(t, t[-1])
    mean = (np.interp(hi, t, F) - np.interp(lo, t, F)) / (hi - lo)
    return np.sqrt(2.0 * np.maximum(mean, 0.0))


def _cumulative_trapezoid(y: NDArray, t: NDArray) -> NDArray[np.float64]:
    """``scipy.integrate.cumulative_trapezoid(y, t, initial=0.0)`` of 1-D ``y``, the same
    operations (so the same bits) without importing ``scipy.integrate`` (~0.4 s of CPU in
    every process that measures; issue 24.5)."""
    res = np.cumsum(np.diff(t) * (y[1:] + y[:-1]) / 2.0)
    return np.concatenate((np.full((1,), 0.0, dtype=res.dtype), res))


def _smoothed(t: NDArray, env: NDArray, w: float) -> NDArray[np.float64]:
    """``env`` averaged twice more over one pendular period (each pass held at the ends as in
    :func:`horizontal_envelope`): the maxima of the modulation, without the fast ripple.

    ``S`` keeps a ripple at about twice the swing frequency, since the swing's own period is not
    exactly ``2 pi / omega_R`` (detuning, amplitude): 0.3 % of the modulation's range in the
    paper's case, 1-2 % at ``omega_Z / omega_R`` = 2.03-2.05, 12 % at 1.98, where the
    modulation is only 4 % deep. The ripple's maxima shift the parabola of each maximum
    (quantised plateau times, steps scattered by 0.12 deg at 2.05) or outnumber the
    modulation's (the motion at 1.98 was refused as ripple). Each running mean over one period
    multiplies a ripple at ``2 omega`` by about ``|omega / omega_R - 1|``: after one more pass
    (a triangular window of two periods) the maxima still jittered by 1-2 ms from cycle to
    cycle (the paper's state: 1000-s cycle 4.4e-4 s long); after two more (a quadratic
    B-spline window of three periods), by 0.02-0.2 ms. A symmetric window moves every maximum
    of a periodic modulation alike, so the spacing of the maxima is unchanged.
    """
    half = math.pi / w
    if t[-1] - t[0] <= 6.0 * half:
        return env
    out = env
    for n in (2.0, 3.0):  # the n-th running mean is held within n half-periods of the ends
        F = _cumulative_trapezoid(out, t)
        tc = np.clip(t, t[0] + n * half, t[-1] - n * half)
        out = (np.interp(tc + half, t, F) - np.interp(tc - half, t, F)) / (2.0 * half)
    return out


def _refine_peak(t: NDArray, s: NDArray, i: int, half: float) -> float:
    """Time of the vertex of a least-squares parabola through ``s`` within ``+-half`` of the
    maximum, s: the window is centred on the vertex (three passes from ``t[i]``) and its edges
    are soft (a sample's weight ramps from 1 to 0 over one sampling interval across them).

    A window centred on the sample ``t[i]`` puts the maximum up to half a sampling interval off
    centre, and a hard edge moves by a whole sample as the centre moves; on a peak that is not
    a parabola the vertex moves with either (the maxima of the paper's state jittered by
    0.1 ms, at ``omega_Z / omega_R = 1.98`` by 1 ms).
    """
    dt = float(np.median(np.diff(t)))
    centre = float(t[i])
    for _ in range(3):
        sel = np.abs(t - centre) <= half + dt
        if sel.sum() < 5:
            return centre
        tt = t[sel] - centre
        weight = np.clip((half - np.abs(tt)) / dt + 0.5, 0.0, 1.0)
        c2, c1, _ = np.polyfit(tt, s[sel], 2, w=np.sqrt(weight))
        if c2 >= 0.0:
            return centre
        tv = -c1 / (2.0 * c2)
        # A vertex outside the fitted stretch means the parabola is a poor model; keep the
        # centre.
        if abs(tv) > half:
            return centre
        centre += tv
    return centre


def _cycle_estimate(t: NDArray, env: NDArray, peaks: NDArray, prominence: float) -> float | None:
    """Best guess of the modulation cycle, s, from maxima and minima of the envelope."""
    if peaks.size >= 2:
        return float(np.mean(np.diff(t[peaks])))
    troughs, _ = find_peaks(-env, prominence=prominence)
    if peaks.size == 1 and troughs.size >= 1:
        nearest = troughs[np.argmin(np.abs(t[troughs] - t[peaks[0]]))]
        return 2.0 * abs(float(t[nearest] - t[peaks[0]]))
    if troughs.size >= 2:
        return float(np.mean(np.diff(t[troughs])))
    return None


def _too_short(
    t: NDArray,
    env: NDArray,
    peaks: NDArray,
    prominence: float,
    depth: float,
    kept: int | None = None,
    half: float | None = None,
) -> SwingSpringError:
    duration = float(t[-1] - t[0])
    if depth < _MIN_DEPTH:
        return InputError(
            f"no precession step can be measured: the horizontal amplitude is not modulated "
            f"(relative depth {depth:.2g} over {duration:g} s, need at least {_MIN_DEPTH:g}), "
            "so there are no modulation cycles; the motion is a uniformly precessing ellipse "
            "(or a pure swing) - measure the azimuth rate instead, or start closer to "
            "vertical springing"
        )
    where = ", ".join(f"{t[p]:.4g} s" for p in peaks)
    noun = "maximum" if peaks.size == 1 else "maxima"
    found = f"{peaks.size} {noun} of the horizontal amplitude" + (f" (at {where})" if where else "")
    if kept is not None and half is not None:
        found += (
            f", of which {kept} have a complete plateau window (+-{half:.4g} s inside the "
            "azimuth series)"
        )
    cycle = _cycle_estimate(t, env, peaks, prominence)
    if cycle is not None:
        advice = (
            f"the modulation cycle is about {cycle:.4g} s, so run for at least "
            f"{RUN_CYCLES * cycle:.4g} s (about {RUN_CYCLES:g} cycles)"
        )
    else:
        advice = (
            "the modulation cycle could not be estimated from this run; run for at least "
            f"{RUN_CYCLES:g} modulation cycles (about 420 s in the paper's case)"
        )
    return InputError(
        f"no precession step can be measured: the run lasts {duration:g} s and shows {found}; "
        f"a step needs two maxima with complete plateaus: {advice}"
    )


def _ripple_error(
    spacing_s: float, period: float, depth: float, omega_Z: float | None, w: float
) -> SwingSpringError:
    """The refusal of maxima of the horizontal amplitude closer than the one floor."""
    floor = (
        f"at least {MIN_CYCLE_IN_PERIODS:g} pendular periods, {MIN_CYCLE_IN_PERIODS * period:.4g} s"
    )
    what = (
        f"the maxima of the horizontal amplitude come every {spacing_s:.4g} s "
        f"({spacing_s / period:.3g} pendular periods; modulation depth (max - min) / max "
        f"{100.0 * depth:.3g} %)"
    )
    detuned = ""
    if omega_Z is not None and abs(omega_Z / (2.0 * w) - 1.0) > 1e-9:
        sigma = omega_Z - 2.0 * w
        tuning = omega_Z / (2.0 * w)
        beat = 2.0 * math.pi / abs(sigma)
        detuned = (
            f"the spring is detuned by {100.0 * (tuning - 1.0):+.3g} % (tuning "
            f"omega_Z/(2 omega_R) = {tuning:.4g}, sigma = omega_Z - 2 omega_R = {sigma:+.4g} "
            f"rad/s, beat period 2 pi/|sigma| = {beat:.4g} s)"
        )
        if abs(spacing_s - beat) < 0.3 * beat:
            return InputError(
                f"no stepwise precession to measure: {detuned}; {what}: this is the beat of a "
                "detuned spring, which exchanges little energy between bounce and swing, not a "
                f"modulation cycle ({floor}); tune the spring closer to omega_Z = 2 omega_R "
                f"(within {50.0 / MIN_CYCLE_IN_PERIODS:g} %)",
                parameter="k",
            )
    return InputError(
        f"no stepwise precession to measure: {what}: these maxima are not periodic "
        f"modulation cycles ({floor}) but fast ripple or noise on the swing amplitude"
        + (f"; {detuned}" if detuned else "")
        + "; start farther from a uniformly precessing ellipse (e.g. closer to vertical "
        "springing)" + (" or tune the spring closer to omega_Z = 2 omega_R" if detuned else ""),
        parameter="state",
    )


def _largest_jumps(
    az_t: NDArray, az: NDArray, accepted: NDArray, plateau_times: NDArray
) -> NDArray[np.float64]:
    """Per step between consecutive plateau times, the largest ``|change|`` of the unwrapped
    azimuth (rad in, degrees out) between consecutive accepted samples."""
    ta, aa = az_t[accepted], az[accepted]
    if ta.size < 2:
        return np.zeros(max(plateau_times.size - 1, 0))
    jump = np.degrees(np.abs(np.diff(aa)))
    mid = 0.5 * (ta[1:] + ta[:-1])
    out = np.zeros(max(plateau_times.size - 1, 0))
    for j in range(out.size):
        sel = (mid > plateau_times[j]) & (mid < plateau_times[j + 1])
        if sel.any():
            out[j] = float(jump[sel].max())
    return out


def _check_sampling(t: NDArray, w: float, period: float) -> None:
    """Refuse a sampling interval above ``1 / MIN_SAMPLES_PER_PERIOD`` of a pendular period:
    the fast swing unresolved, or the three-point conic fit (near-)degenerate."""
    try:
        check_sampling_interval(float(np.max(np.diff(t))), w)
    except InputError as exc:  # the samples' interval: not the sample_dt of a run to set
        raise InputError(str(exc)) from None


def check_sampling_interval(sample_dt: float, omega_R: float) -> None:
    """Refuse, before a run, a sampling interval ``sample_dt`` (s) that the measurement of a
    spring swinging at ``omega_R`` (rad/s) would refuse: more than a fifth of the pendular
    period ``2 pi / omega_R`` (:data:`MIN_SAMPLES_PER_PERIOD`).

    Raises
    ------
    SwingSpringError
        With ``parameter="sample_dt"`` and the interval to use.
    """
    period = 2.0 * math.pi / omega_R
    dt_allowed = period / MIN_SAMPLES_PER_PERIOD
    if sample_dt > dt_allowed * (1.0 + 1e-9):
        raise InputError(
            f"the sampling interval {sample_dt:g} s is too coarse for omega_R = {omega_R:g} "
            f"rad/s (pendular period {period:.4g} s): it must not exceed a fifth of the "
            f"pendular period ({dt_allowed:.4g} s; near a quarter period the first and third "
            "sample of each three-point conic fit are nearly antipodal and the fit "
            f"degenerates); sample more often, e.g. every {_round_down(dt_allowed):g} s",
            parameter="sample_dt",
        )


def _round_down(dt: float) -> float:
    """An interval to suggest below ``dt`` (s): a whole number of MuJoCo's default 1.25 ms
    (which every engine's default step divides), or below that two significant figures."""
    if dt >= DEFAULT_DT:
        return math.floor(dt / DEFAULT_DT * (1.0 + 1e-12)) * DEFAULT_DT
    scale = 10.0 ** (math.floor(math.log10(dt)) - 1)
    return math.floor(dt / scale * (1.0 + 1e-12)) * scale


@dataclass(frozen=True)
class _Cycles:
    """The maxima of the horizontal envelope taken as modulation cycles."""

    peaks: NDArray  # sample indices of the maxima
    maxima_times: NDArray  # their times refined by a parabola, s
    first_estimate: float  # mean spacing of the unrefined maxima, s
    prominence: float  # the prominence required of a maximum, m
    depth: float  # (max - min) / max of the envelope


def _find_cycles(
    t: NDArray,
    env: NDArray,
    period: float,
    min_prominence: float,
    min_cycle_s: float | None,
    omega_Z: float | None,
    w: float,
) -> _Cycles:
    """Steps 2 and 4's cycles: prominent maxima of ``env`` (smoothed, :func:`_smoothed`) at
    least the one floor apart."""
    env = _smoothed(t, env, w)
    top = float(env.max())
    if top == 0.0:
        raise InputError(
            "precession got x = y = 0 at every sample: there is no horizontal motion and no "
            "swing plane; give the initial state a horizontal displacement"
        )
    depth = (top - float(env.min())) / top
    prominence = min_prominence * (top - float(env.min()))
    if depth < _MIN_DEPTH:
        raise _too_short(t, env, np.array([], dtype=int), prominence, depth)
    # The one floor (MIN_CYCLE_IN_PERIODS): prominent maxima closer than that, on average, are
    # ripple (a detuned spring's beat, a shallow modulation's fast residue), not cycles.
    floor = MIN_CYCLE_IN_PERIODS * period
    every, _ = find_peaks(env, prominence=prominence)
    if every.size >= 2:
        spacing = float(t[every[-1]] - t[every[0]]) / (every.size - 1)
        if spacing < floor:
            raise _ripple_error(spacing, period, depth, omega_Z, w)
    shortest = floor if min_cycle_s is None else max(floor, float(min_cycle_s))
    min_distance = max(1, int(shortest / float(np.median(np.diff(t)))))
    peaks, _ = find_peaks(env, prominence=prominence, distance=min_distance)
    if peaks.size < 2:
        raise _too_short(t, env, peaks, prominence, depth)
    cycle0 = float(np.mean(np.diff(t[peaks])))
    refine_half = max(period, _REFINE_FRACTION * cycle0)
    tmax = np.array([_refine_peak(t, env, int(i), refine_half) for i in peaks])
    return _Cycles(peaks, tmax, cycle0, prominence, depth)


def _azimuth_series(
    t: NDArray,
    x: NDArray,
    y: NDArray,
    w: float,
    azimuth_rad: ArrayLike | None,
    azimuth_t: ArrayLike | None,
) -> tuple[NDArray, NDArray, str, int, NDArray]:
    """Step 3: times, unwrapped azimuth (rad), its source, bridged triples, accepted samples."""
    if azimuth_rad is None:
        fit = conic_fit(t, x, y, omega_R=w)
        return fit.t, fit.azimuth_rad, "conic", int(fit.n_bridged), ~fit.bridged
    az = np.asarray(azimuth_rad, dtype=float)
    az_t = t if azimuth_t is None else np.asarray(azimuth_t, dtype=float)
    if az.ndim != 1 or az_t.shape != az.shape:
        raise InputError(
            f"azimuth_rad has shape {az.shape} but its times have shape {az_t.shape}: give "
            "one azimuth per sample of t, or pass azimuth_t with the azimuth's own times"
        )
    if az.size < 2 or np.any(np.diff(az_t) <= 0.0) or not np.all(np.isfinite(az_t)):
        raise InputError(
            "azimuth_t must hold at least two finite, strictly increasing times (s); sort "
            "the azimuth series and drop duplicates"
        )
    return az_t, unwrap_azimuth(az), "given", 0, np.ones(az.size, dtype=bool)


def _plateau_azimuths(az_t: NDArray, az: NDArray, kept: NDArray, half: float) -> NDArray:
    """Step 4: the azimuth at each maximum ``tp``, rad: the trimmed mean over the plateau window,
    moved from the mean time of its samples to ``tp`` along the azimuth's straight-line trend.

    Without the trend a plateau that still turns (a shallow modulation: the paper's state at
    ``omega_Z / omega_R = 1.98`` turns by 0.9 deg/s at its maxima) is read at the mean time of
    its samples, up to half a sampling interval from ``tp`` (0.02 deg there); with it the
    reading is at ``tp`` itself, and a flat plateau is unchanged but for round-off.
    """
    plateau = np.empty(kept.size)
    for j, tp in enumerate(kept):
        sel = (az_t >= tp - half) & (az_t < tp + half)  # half-open: whole periods
        dt = az_t[sel] - tp
        slope = np.polyfit(dt, az[sel], 3)[2] if dt.size >= 5 else 0.0
        plateau[j] = trim_mean(az[sel], _TRIM) - slope * float(dt.mean())
    return plateau


def precession(
    t: ArrayLike,
    x: ArrayLike,
    y: ArrayLike,
    *,
    omega_R: float,
    azimuth_rad: ArrayLike | None = None,
    azimuth_t: ArrayLike | None = None,
    plateau_fraction: float = 0.1,
    min_prominence: float = 0.2,
    min_cycle_s: float | None = None,
    omega_Z: float | None = None,
) -> PrecessionResult:
    """Measure the stepwise precession of the swing plane per modulation cycle.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times, s, strictly increasing.
    x, y : array_like, shape (n,)
        Horizontal position, m.
    omega_R : float
        Pendular frequency, rad/s (``pi`` in the paper's case).
    azimuth_rad : array_like, shape (k,), optional
        A precomputed azimuth of the swing plane, rad, any branch (it is unwrapped modulo pi),
        e.g. ``instantaneous_ellipse(a, b).azimuth_rad``. Default: the three-point conic fit
        of ``x, y``.
    azimuth_t : array_like, shape (k,), optional
        Times of ``azimuth_rad``, s; default ``t`` (then ``k = n``).
    plateau_fraction : float
        Half-width of the plateau window in modulation cycles (default 0.1: the azimuth turns
        by about 0.1 degree within +-0.1 cycle of a maximum in the paper's case).
    min_prominence : float
        Smallest prominence of a maximum of the envelope, as a fraction of its range
        (default 0.2).
    min_cycle_s : float, optional
        Shortest modulation cycle expected, s (e.g. from the theory): maxima closer than this
        are not taken as separate cycles. It can only raise the one floor,
        ``MIN_CYCLE_IN_PERIODS`` pendular periods, never lower it.
    omega_Z : float, optional
        Vertical frequency, rad/s; only to say by how much the spring is detuned when the
        motion is refused as ripple.

    Returns
    -------
    PrecessionResult

    Raises
    ------
    SwingSpringError
        For malformed input, a sampling interval above a fifth of a pendular period
        (``MIN_SAMPLES_PER_PERIOD``), prominent
        maxima of the horizontal amplitude closer (on average) than ``MIN_CYCLE_IN_PERIODS``
        pendular periods (ripple, not modulation cycles: no stepwise precession), or a run
        with fewer than two complete plateaus (no step can be measured; the message says how
        long the run must be).
    """
    t, x, y = _validate_series(t, x, y, min_samples=3, who="precession")
    w = _check_positive("omega_R", omega_R, "rad/s; use SpringParams.omega_R")
    plateau_fraction = _check_positive("plateau_fraction", plateau_fraction, "e.g. 0.1 cycles")
    min_prominence = _check_positive("min_prominence", min_prominence, "e.g. 0.2")
    period = 2.0 * math.pi / w
    _check_sampling(t, w, period)
    env = horizontal_envelope(t, x, y, omega_R=w)
    cycles = _find_cycles(t, env, period, min_prominence, min_cycle_s, omega_Z, w)
    az_t, az, source, n_bridged, accepted = _azimuth_series(t, x, y, w, azimuth_rad, azimuth_t)

    # Plateau window: 2 h = a whole number (>= 1) of pendular periods.
    k_periods = max(1, round(2.0 * plateau_fraction * cycles.first_estimate / period))
    half = 0.5 * k_periods * period
    tmax = cycles.maxima_times
    inside = (tmax - half >= az_t[0]) & (tmax + half <= az_t[-1])
    kept = tmax[inside]
    if kept.size < 2:
        raise _too_short(
            t, env, cycles.peaks, cycles.prominence, cycles.depth, int(kept.size), half
        )
    plateau = _plateau_azimuths(az_t, az, kept, half)
    steps = np.degrees(np.diff(plateau))
    first = az[az_t <= az_t[0] + period]
    last = az[az_t >= az_t[-1] - period]
    return PrecessionResult(
        plateau_times_s=kept,
        plateau_azimuth_rad=plateau,
        steps_deg=steps,
        precession_per_cycle_deg=float(steps.mean()),
        step_std_deg=float(steps.std(ddof=1)) if steps.size >= 2 else math.nan,
        modulation_period_s=float(np.mean(np.diff(kept))),
        n_cycles=int(steps.size),
        total_change_deg=float(math.degrees(plateau[-1] - plateau[0])),
        series_change_deg=float(math.degrees(last.mean() - first.mean())),
        maxima_times_s=tmax,
        n_partial=int((~inside).sum()),
        plateau_halfwidth_s=float(half),
        azimuth_largest_jump_deg=_largest_jumps(np.asarray(az_t, dtype=float), az, accepted, kept),
        azimuth_source=source,
        n_bridged=int(n_bridged),
        envelope=env,
        azimuth_t=np.asarray(az_t, dtype=float),
        azimuth_rad=np.asarray(az, dtype=float),
        settings={
            "omega_R": w,
            "plateau_fraction": plateau_fraction,
            "min_prominence": min_prominence,
        },
    )
