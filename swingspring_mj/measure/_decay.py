"""Decay of a modulation: the swing amplitude's decay time and the trends of step and cycle.

A lossy spring (air drag, damping, a real clip) loses swing amplitude from cycle to cycle; its
modulation cycle lengthens (the modulation rate goes with the amplitude) and its step drifts.
The record mean of the steps and of the cycle lengths is then the mean of a trend, not a
property of the spring: :func:`decay_trend` measures the trend, and :func:`decay_note` names it.

* **Decay time** ``tau``: least-squares line through ``ln S_i`` against the times ``t_i`` of the
  maxima of the swing amplitude ``S`` (``S_i = S_0 exp(-t_i / tau)``), its standard error from
  the residuals (propagated: ``stderr(tau) = tau^2 stderr(slope)``).
* **Step and cycle-length trends**: least-squares lines through the steps and the cycle lengths
  against the cycle number, slopes (deg per cycle, s per cycle) with their standard errors.
* **Decaying**: at least :data:`MIN_MAXIMA` maxima, the amplitude falls by more than
  :data:`MIN_DECAY` over the record and the slope of ``ln S`` differs from 0 by more than
  :data:`SIGNIFICANCE` standard errors. Lossless runs fall by 1e-5 or less (RK4's damping).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "MIN_DECAY",
    "MIN_MAXIMA",
    "SIGNIFICANCE",
    "DecayTrend",
    "decay_note",
    "decay_trend",
    "residual_scatter",
]

#: Fewest maxima (plateaus) for a trend: a line through two points has no error.
MIN_MAXIMA = 3
#: Smallest relative fall of the swing amplitude over the record that counts as decay.
MIN_DECAY = 0.01
#: Standard errors by which the decay rate must differ from 0.
SIGNIFICANCE = 3.0


@dataclass(frozen=True)
class DecayTrend:
    """The trends of a modulated record (see the module docstring).

    Attributes
    ----------
    decaying : bool
        Whether the swing amplitude decays (significantly and by more than ``MIN_DECAY``).
    amplitude_ratio : float or None
        Swing amplitude at the last maximum over that at the first.
    decay_time_s, decay_time_stderr_s : float or None
        ``tau`` of ``S ~ exp(-t / tau)`` and its standard error, s (None with fewer than
        ``MIN_MAXIMA`` maxima or no decay; a growing amplitude gives a negative ``tau``).
    step_slope_deg_per_cycle, step_slope_stderr_deg_per_cycle : float or None
        Slope of the steps against the cycle number and its standard error (three steps or more).
    cycle_slope_s_per_cycle, cycle_slope_stderr_s_per_cycle : float or None
        Slope of the cycle lengths against the cycle number and its standard error.
    """

    decaying: bool
    amplitude_ratio: float | None
    decay_time_s: float | None
    decay_time_stderr_s: float | None
    step_slope_deg_per_cycle: float | None
    step_slope_stderr_deg_per_cycle: float | None
    cycle_slope_s_per_cycle: float | None
    cycle_slope_stderr_s_per_cycle: float | None

    def as_dict(self) -> dict[str, float | bool | None]:
        """The JSON object (``precession --json`` and ``measure --json`` key ``decay``)."""
        return {
            "decaying": self.decaying,
            "amplitude_ratio": self.amplitude_ratio,
            "decay_time_s": self.decay_time_s,
            "decay_time_stderr_s": self.decay_time_stderr_s,
            "step_slope_deg_per_cycle": self.step_slope_deg_per_cycle,
            "step_slope_stderr_deg_per_cycle": self.step_slope_stderr_deg_per_cycle,
            "cycle_slope_s_per_cycle": self.cycle_slope_s_per_cycle,
            "cycle_slope_stderr_s_per_cycle": self.cycle_slope_stderr_s_per_cycle,
        }


def _line(x: np.ndarray, y: np.ndarray) -> tuple[float, float] | None:
    """Slope of the least-squares line through ``(x, y)`` and its standard error (None for
    fewer than three points); the error from the residuals, 0 for collinear points."""
    if x.size < 3 or not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        return None
    xc = x - x.mean()
    sxx = float(np.sum(xc * xc))
    if sxx == 0.0:
        return None
    slope = float(np.sum(xc * (y - y.mean())) / sxx)
    resid = y - y.mean() - slope * xc
    err = math.sqrt(float(np.sum(resid * resid)) / (x.size - 2) / sxx)
    return slope, err


def residual_scatter(values: ArrayLike) -> float:
    """Sample standard deviation of ``values`` about their least-squares line against the
    index (NaN for fewer than three): the scatter a trend does not explain."""
    v = np.asarray(values, dtype=float)
    if v.size < 3:
        return math.nan
    n = np.arange(v.size, dtype=float)
    slope, intercept = np.polyfit(n, v, 1)
    resid = v - (slope * n + intercept)
    return float(math.sqrt(np.sum(resid * resid) / (v.size - 2)))


def decay_trend(times_s: ArrayLike, amplitude_m: ArrayLike, steps_deg: ArrayLike) -> DecayTrend:
    """The trends of a record from its maxima.

    Parameters
    ----------
    times_s : array_like, shape (m,)
        Times of the maxima with complete plateaus, s.
    amplitude_m : array_like, shape (m,)
        Swing amplitude at those maxima, m (> 0).
    steps_deg : array_like, shape (m - 1,)
        The steps between consecutive plateaus, degrees.

    Returns
    -------
    DecayTrend
    """
    t = np.asarray(times_s, dtype=float)
    a = np.asarray(amplitude_m, dtype=float)
    steps = np.asarray(steps_deg, dtype=float)
    ratio = float(a[-1] / a[0]) if a.size >= 2 and a[0] > 0 else None
    tau = tau_err = None
    decaying = False
    fit = _line(t, np.log(a)) if np.all(a > 0) else None
    if fit is not None and fit[0] != 0.0:
        slope, err = fit
        tau, tau_err = -1.0 / slope, err / slope**2
        decaying = (
            slope < 0.0
            and ratio is not None
            and ratio < 1.0 - MIN_DECAY
            and abs(slope) > SIGNIFICANCE * err
        )
    step_fit = _line(np.arange(steps.size, dtype=float), steps)
    cycles = np.diff(t)
    cycle_fit = _line(np.arange(cycles.size, dtype=float), cycles)
    return DecayTrend(
        decaying=bool(decaying),
        amplitude_ratio=ratio,
        decay_time_s=tau if decaying else None,
        decay_time_stderr_s=tau_err if decaying else None,
        step_slope_deg_per_cycle=None if step_fit is None else step_fit[0],
        step_slope_stderr_deg_per_cycle=None if step_fit is None else step_fit[1],
        cycle_slope_s_per_cycle=None if cycle_fit is None else cycle_fit[0],
        cycle_slope_stderr_s_per_cycle=None if cycle_fit is None else cycle_fit[1],
    )


def _pm(value: float | None, err: float | None, spec: str) -> str:
    if value is None:
        return "n/a"
    return f"{value:{spec}}" + ("" if err is None else f" +- {err:.2g}")


def decay_note(trend: DecayTrend, step_mean_deg: float, period_mean_s: float) -> str:
    """One line naming the decay of ``trend`` and what the record means are.

    A trend that too few cycles leave unmeasured (a slope needs three cycles) is said so in
    words rather than printed as a number.
    """
    tau = _pm(trend.decay_time_s, trend.decay_time_stderr_s, ".4g")
    cycle = trend.cycle_slope_s_per_cycle
    step = trend.step_slope_deg_per_cycle
    if cycle is None and step is None:
        trends = "too few cycles to measure how the cycle length and the step change"
    else:
        parts = []
        if cycle is not None:
            c = _pm(cycle, trend.cycle_slope_stderr_s_per_cycle, "+.3g")
            parts.append(f"the cycle length changes by {c} s per cycle")
        if step is not None:
            d = _pm(step, trend.step_slope_stderr_deg_per_cycle, "+.3g")
            parts.append(f"the step by {d} deg per cycle")
        trends = " and ".join(parts)
    return (
        f"the swing amplitude decays (to {trend.amplitude_ratio:.3g} of its first maximum; "
        f"decay time {tau} s): {trends}, so the period {period_mean_s:.4g} s and the step "
        f"{step_mean_deg:+.4g} deg are record means of a trend, not constants of the spring"
    )
