"""Study: precession per cycle and modulation period against the amplitude of the motion.

The paper's initial state times a scale ``s`` (positions and velocities both), on the paper's
spring, for ``mujoco`` (the full nonlinear motion), ``cubic`` (eqs. 2.2-2.4), ``modulation``
(eqs. 2.8-2.10, reconstructed) and the closed form (Lynch's Theta per period, the theory
reference). Each run lasts ``CYCLES`` closed-form modulation periods (the period grows like
``1/s``); every engine is measured by the same yardstick, :func:`measure_precession` (conic-fit
azimuth, plateau means).

Scale invariance of the modulation theory
-----------------------------------------
The modulation equations ``i a' = kappa a* c, i b' = kappa b* c, i c' = (kappa/4)(a^2+b^2)``
are quadratic, so ``a -> s a, t -> t/s`` maps solutions to solutions: the envelopes of the
scaled state trace the same reduced orbit ``s`` times faster. The precession per cycle (an
angle, a function of the scaled invariants ``2J/N`` and ``H^2/N^3`` only) is therefore
independent of ``s`` and the period is exactly ``T(1)/s``. What the scaling breaks is the
*approximation*: the cubic equations keep the non-resonant terms the averaging drops (relative
size ``eps ~ kappa |c| / omega_R``, proportional to ``s``), and the full motion adds the quartic
and higher terms of the Lagrangian.

Measured (full study, ``s`` from 0.01 to 10; mujoco from 0.1), precession per cycle:

* ``cubic - modulation = c1 s + c2 s^2`` with ``c1 = +2.98e-3`` and ``c2 = -2.82e-3`` degrees:
  log-log slope 0.95 over ``s = 0.01..0.1`` (the local slope rising to 0.97 at the small end:
  first order in ``eps``, as the averaging error should be) and 2.27 over ``s = 2.5..10`` (going
  over to 2); the two terms cancel near ``s = 1.05``, which is why the paper's case shows only
  1.4e-4 degrees. The relative period difference is first order too at small ``s`` (slope
  0.97, ``~4.95e-4 s``) and changes sign near ``s = 4.5``.
* ``mujoco - cubic = -0.224 s`` degrees (+0.003 s^2): slope 0.97 over ``s = 0.1..10``
  (``mujoco - modulation``: 1.00), i.e. first order, *not* second. The quartic terms shift the
  pendular and vertical frequencies by ``O(s^2)`` (an effective detuning); what matters for
  the three-wave dynamics is that shift relative to the coupling rate ``kappa sqrt(N) ~ s``,
  a relative effect of order ``s``. The relative period difference: slope 0.87 (1.02 for
  ``mujoco - modulation``).

The measured modulation step is the closed form's 29.96473 degrees to 3e-6 degrees up to
``s = 1`` and to 5.6e-4 degrees at ``s = 10``, where the fast and slow time scales are only 8x
apart and the conic-fit yardstick itself errs; the closed form is constant to 7e-14 degrees.
Cost of the full study: ~190 s on the project machine (MuJoCo, ~12,000 s simulated).

The runs go through the studies' runner :mod:`swingspring_mj.analysis.study_runs` (the
sweep's runner, results cached per process); :func:`fit_power_law` fits the differences.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

import swingspring_mj as ss
from swingspring_mj.analysis.study_runs import (
    CYCLES,
    Measurement,
    Table,
    check_cycles,
    clear_cache,
    closed_form_columns,
    measure,
    run_jobs,
    run_mujoco_batch,
    sample_dt_for,
)
from swingspring_mj.core._errors import InputError

if TYPE_CHECKING:  # matplotlib is imported when drawing only (keeps the CLI start fast)
    from matplotlib.figure import Figure

__all__ = [
    "CYCLES",
    "ENGINES",
    "FIGURE_NAME",
    "TITLE",
    "AmplitudeData",
    "DifferenceFit",
    "Measurement",
    "PowerLaw",
    "clear_cache",
    "compute",
    "draw",
    "fit_power_law",
    "measure",
    "run_mujoco_batch",
    "sample_dt_for",
]

FIGURE_NAME = "study_amplitude"
TITLE = "Precession per cycle and modulation period against the amplitude scale s"

ENGINES = ("mujoco", "cubic", "modulation")
"""Engines run by the studies (the closed form is evaluated directly as the theory)."""

FULL_S = tuple(float(10.0 ** (k / 5.0)) for k in range(-10, 6))
"""Scales of the full study: 0.01 to 10, five per decade (0.1, 1 and 10 exactly)."""
FULL_MUJOCO_S_MIN = 0.1
QUICK_S = (0.05, 0.1, 0.25, 1.0, 2.0, 4.0)
QUICK_MUJOCO_S_MIN = 1.0
# MuJoCo below s = 0.1 would need > 4500 s runs (~40 s each); cubic and modulation are cheap.

SMALL_S_MAX = 0.1 * (1.0 + 1e-9)
"""Fit window of the small-amplitude exponent: ``s <= 0.1``."""
LARGE_S_MIN = 2.0
"""Fit window of the large-amplitude exponent: ``s >= 2``."""


# ----------------------------------------------------------------------------- fits
@dataclass(frozen=True)
class PowerLaw:
    """``|d| ~ prefactor * s^exponent``, least squares in log-log over ``s_min..s_max``."""

    exponent: float
    prefactor: float
    s_min: float
    s_max: float
    n_points: int
    rms_log10_residual: float


def fit_power_law(
    s: Sequence[float], d: Sequence[float], *, s_min: float = 0.0, s_max: float = math.inf
) -> PowerLaw | None:
    """Fit ``log10 |d| = exponent log10 s + c`` on the finite, non-zero points in the window.

    ``None`` if fewer than two points qualify.
    """
    s = np.asarray(s, dtype=float)
    d = np.abs(np.asarray(d, dtype=float))
    keep = np.isfinite(s) & np.isfinite(d) & (d > 0) & (s >= s_min) & (s <= s_max)
    if keep.sum() < 2:
        return None
    x, y = np.log10(s[keep]), np.log10(d[keep])
    slope, icpt = np.polyfit(x, y, 1)
    resid = y - (slope * x + icpt)
    return PowerLaw(
        exponent=float(slope),
        prefactor=float(10.0**icpt),
        s_min=float(s[keep].min()),
        s_max=float(s[keep].max()),
        n_points=int(keep.sum()),
        rms_log10_residual=float(np.sqrt(np.mean(resid**2))),
    )


@dataclass(frozen=True)
class DifferenceFit:
    """One engine difference against ``s`` and its fitted exponents.

    ``quantity`` is ``"precession"`` (``value`` in degrees per cycle) or ``"period"``
    (``value`` relative: ``(T_first - T_second) / T_second``). ``all``, ``small`` (``s <= 0.1``)
    and ``large`` (``s >= 2``) are log-log fits of ``|value|`` (``None`` with fewer than two
    points); ``c1, c2`` fit ``value = c1 s + c2 s^2`` (least squares of ``value / s``), which
    shows the leading order and the cancellation where the sign changes.
    """

    first: str
    second: str
    quantity: str
    s: np.ndarray
    value: np.ndarray
    all: PowerLaw | None
    small: PowerLaw | None
    large: PowerLaw | None
    c1: float
    c2: float

    @property
    def label(self) -> str:
        return f"{self.first} − {self.second}"

    def as_dict(self) -> dict:
        def pl(p: PowerLaw | None):
            return None if p is None else dataclasses.asdict(p)

        return {
            "difference": f"{self.first} - {self.second}",
            "quantity": self.quantity,
            "unit": "deg" if self.quantity == "precession" else "relative",
            "exponent_all": pl(self.all),
            "exponent_small_s": pl(self.small),
            "exponent_large_s": pl(self.large),
            "c1": self.c1,
            "c2": self.c2,
        }


def _difference(first: str, second: str, quantity: str, s, a, b) -> DifferenceFit:
    s = np.asarray(s, dtype=float)
    value = a - b if quantity == "precession" else (a - b) / b
    keep = np.isfinite(value)
    c1 = c2 = math.nan
    if keep.sum() >= 2:
        c2, c1 = np.polyfit(s[keep], value[keep] / s[keep], 1)
    return DifferenceFit(
        first=first,
        second=second,
        quantity=quantity,
        s=s,
        value=value,
        all=fit_power_law(s, value),
        small=fit_power_law(s, value, s_max=SMALL_S_MAX),
        large=fit_power_law(s, value, s_min=LARGE_S_MIN),
        c1=float(c1),
        c2=float(c2),
    )


def second_order_columns(
    states: Sequence[ss.InitialState], params: ss.SpringParams
) -> tuple[np.ndarray, np.ndarray]:
    """The second-order theory at every state: precession per cycle (deg) and modulation period
    (s), each of shape (len(states),) (:func:`~swingspring_mj.theory.second_order_prediction`)."""
    from swingspring_mj.theory._normal_form2 import second_order_prediction

    preds = [second_order_prediction(st, params) for st in states]
    return (
        np.array([p.precession_per_cycle_deg for p in preds]),
        np.array([p.modulation_period_s for p in preds]),
    )


# ----------------------------------------------------------------------------- the study
@dataclass(frozen=True)
class AmplitudeData:
    """Per scale ``s`` (shape (n,)): measured steps (deg), spreads, periods (s) per engine.

    ``step_deg[engine]``, ``step_std_deg[engine]``, ``period_s[engine]``, ``errors[engine]``
    (``None`` or the failure's message) for ``mujoco``, ``cubic``, ``modulation``; NaN where an
    engine was not run (mujoco below ``mujoco_s_min``) or failed. ``closed_form_step_deg`` and
    ``closed_form_period_s`` are the first-order theory, ``second_order_step_deg`` and
    ``second_order_period_s`` the second-order one (``docs/second_order.md``); ``sqrt_N_m``
    the envelope scale (m);
    ``small_amplitude_warning`` where the theory warned (``sqrt(N) > 0.1 l``); ``fits`` the
    differences with their exponents; ``modulation_spread_deg`` the largest deviation of the
    measured modulation step from the closed form over all ``s`` and
    ``closed_form_spread_deg`` the spread of the closed form itself (rounding).
    """

    s: np.ndarray
    mujoco_s_min: float
    duration_s: np.ndarray
    sqrt_N_m: np.ndarray
    step_deg: dict[str, np.ndarray]
    step_std_deg: dict[str, np.ndarray]
    period_s: dict[str, np.ndarray]
    errors: dict[str, tuple[str | None, ...]]
    closed_form_step_deg: np.ndarray
    closed_form_period_s: np.ndarray
    second_order_step_deg: np.ndarray
    second_order_period_s: np.ndarray
    small_amplitude_warning: np.ndarray
    fits: tuple[DifferenceFit, ...]
    modulation_spread_deg: float
    closed_form_spread_deg: float
    timings_s: dict[str, float] = field(default_factory=dict)

    def fit(self, first: str, second: str, quantity: str = "precession") -> DifferenceFit:
        for f in self.fits:
            if (f.first, f.second, f.quantity) == (first, second, quantity):
                return f
        raise KeyError((first, second, quantity))

    def exponents(self) -> dict[str, float | None]:
        """``"<first>-<second> <quantity> <window>"`` -> measured log-log slope."""
        out: dict[str, float | None] = {}
        for f in self.fits:
            for window in ("all", "small", "large"):
                p = getattr(f, window)
                out[f"{f.first}-{f.second} {f.quantity} {window}"] = (
                    None if p is None else p.exponent
                )
        return out


def compute(
    quick: bool = False,
    *,
    s_values: Sequence[float] | None = None,
    mujoco_s_min: float | None = None,
    state: ss.InitialState = ss.PAPER_STATE,
    params: ss.SpringParams = ss.PAPER_PARAMS,
    cycles: float = CYCLES,
) -> AmplitudeData:
    """Run the amplitude study.

    Parameters
    ----------
    quick : bool
        ``s`` in (0.05, 0.1, 0.25, 1, 2, 4) with MuJoCo at ``s >= 1`` (~800 s of MuJoCo time)
        instead of 0.01..10 with MuJoCo at ``s >= 0.1`` (~12,000 s).
    s_values, mujoco_s_min
        Override the scales and the smallest scale run on MuJoCo.
    state, params
        Base state (scaled by ``s``) and spring.
    cycles : float
        Run length in closed-form periods (at least 2.5).
    """
    if s_values is None:
        s_values = QUICK_S if quick else FULL_S
    if mujoco_s_min is None:
        mujoco_s_min = QUICK_MUJOCO_S_MIN if quick else FULL_MUJOCO_S_MIN
    s = np.array(sorted(float(v) for v in s_values))
    if s.size < 2 or not np.all(s > 0) or not np.all(np.isfinite(s)):
        raise InputError("the amplitude study needs at least two positive scales s")
    check_cycles(cycles)
    n = s.size
    timings: dict[str, float] = {}

    t0 = time.perf_counter()
    states = [state.scaled(v) for v in s]
    cf_step, cf_period, cf_n = closed_form_columns(states, params)
    sqrt_n = np.sqrt(cf_n)
    duration = cycles * cf_period
    timings["closed-form"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    so_step, so_period = second_order_columns(states, params)
    timings["second-order"] = time.perf_counter() - t0

    jobs = [(st, params, float(d)) for st, d in zip(states, duration, strict=True)]
    table = Table(n, ENGINES)
    warned = np.zeros(n, dtype=bool)
    for engine in ("cubic", "modulation"):
        t0 = time.perf_counter()
        runs = run_jobs(engine, jobs)
        table.put(engine, range(n), [r.measurement for r in runs])
        warned |= [r.small_amplitude for r in runs]
        timings[engine] = time.perf_counter() - t0

    t0 = time.perf_counter()
    run_mj = [i for i in range(n) if s[i] >= mujoco_s_min * (1.0 - 1e-12)]
    table.not_run(
        "mujoco", [i for i in range(n) if i not in run_mj], f"not run (s < {mujoco_s_min:g})"
    )
    table.put("mujoco", run_mj, run_mujoco_batch([jobs[i] for i in run_mj]))
    timings["mujoco"] = time.perf_counter() - t0
    step, std, period = table.step, table.std, table.period

    fits = []
    for first, second in (("cubic", "modulation"), ("mujoco", "cubic"), ("mujoco", "modulation")):
        fits.append(_difference(first, second, "precession", s, step[first], step[second]))
        fits.append(_difference(first, second, "period", s, period[first], period[second]))
    # the second-order theory's error against the rigid body: ~s^2 where the first order's is s^1
    fits.append(_difference("mujoco", "second-order", "precession", s, step["mujoco"], so_step))
    fits.append(_difference("mujoco", "second-order", "period", s, period["mujoco"], so_period))
    mod_ok = np.isfinite(step["modulation"])
    return AmplitudeData(
        s=s,
        mujoco_s_min=float(mujoco_s_min),
        duration_s=duration,
        sqrt_N_m=sqrt_n,
        step_deg=step,
        step_std_deg=std,
        period_s=period,
        errors=table.errors,
        closed_form_step_deg=cf_step,
        closed_form_period_s=cf_period,
        second_order_step_deg=so_step,
        second_order_period_s=so_period,
        small_amplitude_warning=warned,
        fits=tuple(fits),
        modulation_spread_deg=float(np.max(np.abs(step["modulation"][mod_ok] - cf_step[0])))
        if mod_ok.any()
        else math.nan,
        closed_form_spread_deg=float(np.ptp(cf_step)),
        timings_s=timings,
    )


# ----------------------------------------------------------------------------- drawing
_COLOURS = {"mujoco": "C3", "cubic": "C0", "modulation": "C2", "closed-form": "k"}
_MARKERS = {"mujoco": "o", "cubic": "s", "modulation": "^"}
_PAIR_COLOURS = {
    ("cubic", "modulation"): "C0",
    ("mujoco", "cubic"): "C3",
    ("mujoco", "modulation"): "C1",
    ("mujoco", "second-order"): "C4",
}


def _slopes_text(f: DifferenceFit) -> str:
    parts = [
        f"{name}: {p.exponent:.2f}"
        for name, p in (("s≤0.1", f.small), ("s≥2", f.large), ("all", f.all))
        if p is not None
    ]
    return ", ".join(parts) if parts else "no fit"


def _draw_difference(ax, f: DifferenceFit, scale: float) -> None:
    colour = _PAIR_COLOURS[(f.first, f.second)]
    v = f.value * scale
    pos, neg = np.isfinite(v) & (v > 0), np.isfinite(v) & (v < 0)
    ax.loglog(f.s[np.isfinite(v)], np.abs(v[np.isfinite(v)]), color=colour, lw=0.8, alpha=0.6)
    ax.loglog(
        f.s[pos], v[pos], "o", color=colour, ms=4, label=f"{f.label} (slope {_slopes_text(f)})"
    )
    ax.loglog(f.s[neg], -v[neg], "o", mfc="white", color=colour, ms=4)
    for p in (f.small, f.large):
        if p is not None:
            xs = np.geomspace(p.s_min, p.s_max, 20)
            ax.loglog(xs, scale * p.prefactor * xs**p.exponent, color=colour, ls=":", lw=1.2)


def draw(data: AmplitudeData, fig: Figure | None = None) -> Figure:
    from swingspring_mj.analysis._style import new_figure, style

    with style():
        fig = new_figure(11.0, 8.0, fig)
        (a1, a2), (a3, a4) = fig.subplots(2, 2)
        s = data.s
        xs = np.geomspace(s.min(), s.max(), 200)
        a1.semilogx(
            xs,
            np.full_like(xs, data.closed_form_step_deg[0]),
            color="k",
            lw=1.0,
            label="closed form (Lynch's Θ per period)",
        )
        a2.semilogx(
            xs,
            np.full_like(xs, data.closed_form_period_s[0] * s[0]),
            color="k",
            lw=1.0,
            label="closed form (exactly ∝ 1/s)",
        )
        a1.semilogx(s, data.second_order_step_deg, color="C4", lw=1.2, ls="--")
        a1.semilogx([], [], color="C4", lw=1.2, ls="--", label="second-order theory")
        a2.semilogx(
            s, data.second_order_period_s * s, color="C4", lw=1.2, ls="--", label="second order"
        )
        for e in ENGINES:
            ok = np.isfinite(data.step_deg[e])
            a1.semilogx(
                s[ok],
                data.step_deg[e][ok],
                _MARKERS[e],
                color=_COLOURS[e],
                ms=5,
                mfc="none",
                label=e,
            )
            ok = np.isfinite(data.period_s[e])
            a2.semilogx(
                s[ok],
                data.period_s[e][ok] * s[ok],
                _MARKERS[e],
                color=_COLOURS[e],
                ms=5,
                mfc="none",
                label=e,
            )
        for ax in (a1, a2):
            if data.small_amplitude_warning.any():
                s_warn = s[data.small_amplitude_warning].min()
                ax.axvspan(s_warn, s.max() * 1.2, color="0.9", zorder=0)
                ax.text(s_warn, 0.03, " √N > 0.1 l", transform=ax.get_xaxis_transform(), fontsize=8)
            ax.set_xlabel("amplitude scale s (initial state = s × paper's)")
            ax.legend(loc="lower left")
        a1.set_ylabel("precession per modulation cycle (deg)")
        a1.set_title(
            f"modulation: independent of s (measured spread {data.modulation_spread_deg:.1e}°, "
            f"closed form {data.closed_form_spread_deg:.0e}°)"
        )
        a2.set_ylabel("modulation period × s (s)")
        a2.set_title("modulation period (theory: T ∝ 1/s)")
        for f in data.fits:
            (a3 if f.quantity == "precession" else a4).set_xscale("log")
            _draw_difference(a3 if f.quantity == "precession" else a4, f, 1.0)
        a3.set_ylabel("|difference in precession per cycle| (deg)")
        a4.set_ylabel("|relative difference in modulation period|")
        for ax in (a3, a4):
            ax.set_xlabel("amplitude scale s")
            ax.legend(loc="upper left", fontsize=7.5)
            ax.text(
                0.98,
                0.02,
                "filled: positive, open: negative; dotted: power-law fits",
                transform=ax.transAxes,
                ha="right",
                fontsize=7.5,
            )
        a3.set_title("engine differences (measured exponents in the legend)")
        a4.set_title("period differences, relative")
        fig.suptitle(TITLE)
    return fig
