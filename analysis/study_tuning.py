"""Study: precession per cycle and modulation period against the tuning ``omega_Z / (2 omega_R)``.

The paper's state on springs detuned from the 2:1:1 resonance: ``k = 4 r^2 m g / l`` at the
paper's ``m, l, g`` (:meth:`SpringParams.with_tuning`), so ``omega_Z / (2 omega_R) = r``
(``l0`` and ``kappa`` follow from ``k``).
The ``modulation`` engine carries the detuning ``sigma = omega_Z - 2 omega_R`` (the closed form
refuses detuned parameters); ``mujoco`` is the full motion. Each MuJoCo run lasts
``CYCLES`` modulation periods as measured on a long modulation run (5 % margin).

What detuning does (measured on the full study, 0.98 to 1.02):

* The modulation depth falls on both sides (``|c|`` min/max rises from 0.05 at resonance
  to 0.95 at ``r = 1.02``); the period first grows for ``r < 1`` (to ~250 s near
  ``r = 0.992``), then shrinks on both sides (~55 s at ``r = 0.98`` and ``1.02``).
* The step is a rotation angle defined modulo 180 degrees. Followed continuously in ``r`` from
  resonance (column ``branch_deg``) it falls from 30 degrees to ~0.9 degrees at ``r = 1.02`` and
  rises to ~179 degrees (i.e. ``-1`` degree modulo 180) at ``r = 0.98``, fastest where the
  period peaks.
* The azimuth change measured along the motion (``step_deg``: the plateau differences of the
  time-unwrapped azimuth) jumps by 180 degrees between ``r = 0.985`` and ``0.986``: there the
  orbit passes closest to a circular swing and the ~90-degree turn of the ellipse there
  switches direction - the same jump as across ``H = 0`` on the resonant precession map.
* Near ``r = 0.99`` the modulation is so shallow (``S`` max/min ~ 1.04) that the full motion's
  fast ripple hides it; :func:`~swingspring_mj.analysis.study_runs.measure` records such runs
  as failed.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from matplotlib.figure import Figure

import swingspring_mj as ss
from swingspring_mj.analysis._style import new_figure, style
from swingspring_mj.analysis.study_runs import (
    CYCLES,
    StudyRun,
    Table,
    run_jobs,
    run_mujoco_batch,
)
from swingspring_mj.core._errors import InputError
from swingspring_mj.theory._closed_form_engine import RESONANCE_RTOL
from swingspring_mj.theory._modulation import detuning

__all__ = [
    "FIGURE_NAME",
    "TITLE",
    "TuningData",
    "compute",
    "draw",
    "params_for_tuning",
    "unwrap_branch",
]

FIGURE_NAME = "study_tuning"
TITLE = r"Precession per cycle and modulation period against the tuning $\omega_Z / (2\omega_R)$"

ENGINES = ("mujoco", "modulation")
FULL_TUNING = tuple(float(v) for v in np.round(np.linspace(0.98, 1.02, 17), 12))
QUICK_TUNING = (0.98, 1.0, 1.02)
FULL_THEORY_POINTS = 81
MODULATION_RUN_S = 1500.0
"""Length of each modulation run, s (>= 6 cycles over the whole range)."""
QUICK_MODULATION_RUN_S = 600.0
"""The same in quick mode (3.6 resonant cycles)."""
MUJOCO_MARGIN = 1.05
"""MuJoCo runs last ``CYCLES * MUJOCO_MARGIN`` modulation periods (the full motion's period
differs from the averaged one by up to ~1 %)."""
FLIP_DEG = 90.0
"""Neighbouring measured steps differing by more than this are a 180-degree flip."""


def params_for_tuning(r: float, base: ss.SpringParams = ss.PAPER_PARAMS) -> ss.SpringParams:
    """The spring of ``base``'s ``m, l, g`` with ``omega_Z / (2 omega_R) = r``."""
    return ss.SpringParams.with_tuning(r, m=base.m, l=base.l, g=base.g)


def unwrap_branch(values: np.ndarray, ref: int, period: float = 180.0) -> np.ndarray:
    """``values + k_i period`` continuous along the array outward from index ``ref``.

    Each value is shifted by the multiple of ``period`` that brings it nearest the previous
    finite value on its way out from ``ref``; NaNs stay NaN.
    """
    v = np.asarray(values, dtype=float).copy()
    for order in (range(ref + 1, v.size), range(ref - 1, -1, -1)):
        last = v[ref]
        for i in order:
            if not math.isfinite(v[i]):
                continue
            if math.isfinite(last):
                v[i] -= period * round((v[i] - last) / period)
            last = v[i]
    return v


def _nearest_branch(values: np.ndarray, targets: np.ndarray, period: float = 180.0):
    v = np.asarray(values, dtype=float).copy()
    ok = np.isfinite(v) & np.isfinite(targets)
    v[ok] -= period * np.round((v[ok] - targets[ok]) / period)
    return v


@dataclass(frozen=True)
class TuningData:
    """Per tuning ratio ``r`` (shape (n,)): measured steps (deg) and periods (s).

    ``step_deg[engine]`` is the measured plateau difference (the time-unwrapped azimuth);
    ``branch_deg[engine]`` the same angle modulo 180 degrees followed continuously in ``r`` from
    resonance (mujoco on the modulation's branch); ``errors[engine]`` ``None`` or the failure.
    ``sigma_rad_s`` is the detuning ``omega_Z - 2 omega_R``, ``sigma_scaled`` that over the
    coupling rate ``kappa sqrt(N)``; ``c_ratio`` min/max of ``|c|`` on the modulation run (1 =
    unmodulated); ``flips`` the index pairs between which the modulation's ``step_deg`` jumps by
    180 degrees. ``theory_*`` is a denser modulation-only scan (equal to the members in quick
    mode). ``resonant_step_deg`` / ``resonant_period_s`` the closed form at ``r = 1``.
    """

    tuning: np.ndarray
    sigma_rad_s: np.ndarray
    sigma_scaled: np.ndarray
    duration_s: np.ndarray
    step_deg: dict[str, np.ndarray]
    branch_deg: dict[str, np.ndarray]
    step_std_deg: dict[str, np.ndarray]
    period_s: dict[str, np.ndarray]
    errors: dict[str, tuple[str | None, ...]]
    c_ratio: np.ndarray
    flips: tuple[tuple[int, int], ...]
    theory_tuning: np.ndarray
    theory_branch_deg: np.ndarray
    theory_period_s: np.ndarray
    resonant_step_deg: float
    resonant_period_s: float
    timings_s: dict[str, float] = field(default_factory=dict)


def _scan(rs, state, base, duration) -> list[StudyRun]:
    """Modulation runs of ``state`` for ``duration`` s at every tuning ratio of ``rs``."""
    return run_jobs("modulation", [(state, params_for_tuning(r, base), duration) for r in rs])


def _branches(step: dict[str, np.ndarray], ref: int) -> dict[str, np.ndarray]:
    """The steps modulo 180 degrees followed continuously from ``ref``: the modulation's own
    branch, mujoco on the modulation's (on its own where the modulation failed)."""
    mod_branch = unwrap_branch(step["modulation"], ref)
    branch = {"modulation": mod_branch, "mujoco": _nearest_branch(step["mujoco"], mod_branch)}
    missing = ~np.isfinite(mod_branch) & np.isfinite(step["mujoco"])
    if missing.any():
        own = unwrap_branch(step["mujoco"], ref)
        branch["mujoco"][missing] = own[missing]
    return branch


def _flips(step: np.ndarray) -> tuple[tuple[int, int], ...]:
    """Index pairs of neighbouring measured steps that differ by more than :data:`FLIP_DEG`."""
    finite = np.flatnonzero(np.isfinite(step))
    return tuple(
        (int(i), int(j)) for i, j in itertools.pairwise(finite) if abs(step[j] - step[i]) > FLIP_DEG
    )


def _theory_scan(rs: np.ndarray, state, params, duration: float):
    """The denser modulation-only scan: ratios, branch (deg) and period (s) on
    :data:`FULL_THEORY_POINTS` ratios from ``rs[0]`` to ``rs[-1]`` (1 included)."""
    th_r = np.linspace(rs[0], rs[-1], FULL_THEORY_POINTS)
    th_r[np.argmin(np.abs(th_r - 1.0))] = 1.0
    th_mods = [r.measurement for r in _scan(th_r, state, params, duration)]
    th_period = np.array([m.period_s for m in th_mods])
    th_step = np.array([m.step_deg for m in th_mods])
    return th_r, unwrap_branch(th_step, int(np.argmin(np.abs(th_r - 1.0)))), th_period


def compute(
    quick: bool = False,
    *,
    tuning: Sequence[float] | None = None,
    state: ss.InitialState = ss.PAPER_STATE,
    params: ss.SpringParams = ss.PAPER_PARAMS,
    cycles: float = CYCLES,
) -> TuningData:
    """Run the tuning study.

    Parameters
    ----------
    quick : bool
        ``r`` in (0.98, 1, 1.02) (two new MuJoCo runs of ~150 s; ``r = 1`` is the paper's case,
        shared) instead of 17 ratios from 0.98 to 1.02 and a modulation scan of 81.
    tuning : sequence of float, optional
        The ratios ``omega_Z / (2 omega_R)``; must include 1 (the reference of the branch).
    params : SpringParams
        Supplies ``m, l, g``; ``k`` is set from each ratio.
    """
    if tuning is None:
        tuning_values = QUICK_TUNING if quick else FULL_TUNING
    else:
        tuning_values = tuple(float(r) for r in tuning)
    rs = np.array(sorted(tuning_values))
    ref = int(np.argmin(np.abs(rs - 1.0)))
    if abs(rs[ref] - 1.0) > RESONANCE_RTOL:
        raise InputError("the tuning ratios must include 1 (the resonant reference)")
    rs[ref] = 1.0
    timings: dict[str, float] = {}
    plist = [params_for_tuning(float(r), params) for r in rs]
    plist[ref] = params_for_tuning(1.0, params)

    t0 = time.perf_counter()
    sol = ss.theory.closed_form_solution(state, plist[ref])
    res_step, res_period = math.degrees(sol.precession_per_period), sol.period_s
    mod_run = QUICK_MODULATION_RUN_S if quick else MODULATION_RUN_S
    mod_runs = _scan(rs, state, params, mod_run)
    mods = [r.measurement for r in mod_runs]
    c_ratio = np.array([r.c_ratio for r in mod_runs])
    timings["modulation"] = time.perf_counter() - t0

    duration = np.array(
        [cycles * (m.period_s * MUJOCO_MARGIN if m.ok else 1.5 * res_period) for m in mods]
    )
    duration[ref] = cycles * res_period  # the same run as the other studies' paper case
    t0 = time.perf_counter()
    mj = run_mujoco_batch([(state, p, float(d)) for p, d in zip(plist, duration, strict=True)])
    timings["mujoco"] = time.perf_counter() - t0

    table = Table(rs.size, ENGINES)
    table.put("modulation", range(rs.size), mods)
    table.put("mujoco", range(rs.size), mj)
    branch = _branches(table.step, ref)
    if quick or tuning is not None:
        th_r, th_branch, th_period = rs, branch["modulation"], table.period["modulation"]
    else:
        t0 = time.perf_counter()
        th_r, th_branch, th_period = _theory_scan(rs, state, params, mod_run)
        timings["modulation scan"] = time.perf_counter() - t0

    inv = ss.theory.invariants(ss.theory.envelopes_from_state(state.pos, state.vel, params.omega_R))
    sig = np.array([detuning(p) for p in plist])
    return TuningData(
        tuning=rs,
        sigma_rad_s=sig,
        sigma_scaled=np.array(
            [s / (p.kappa * math.sqrt(inv.N)) for s, p in zip(sig, plist, strict=True)]
        ),
        duration_s=duration,
        step_deg=table.step,
        branch_deg=branch,
        step_std_deg=table.std,
        period_s=table.period,
        errors=table.errors,
        c_ratio=c_ratio,
        flips=_flips(table.step["modulation"]),
        theory_tuning=np.asarray(th_r, dtype=float),
        theory_branch_deg=np.asarray(th_branch, dtype=float),
        theory_period_s=np.asarray(th_period, dtype=float),
        resonant_step_deg=res_step,
        resonant_period_s=res_period,
        timings_s=timings,
    )


def draw(data: TuningData, fig: Figure | None = None) -> Figure:
    with style():
        fig = new_figure(11.0, 4.8, fig)
        a1, a2 = fig.subplots(1, 2)
        r = data.tuning
        a1.plot(
            data.theory_tuning,
            data.theory_branch_deg,
            "-",
            color="C2",
            lw=1.0,
            label="modulation (with detuning)",
        )
        a2.plot(
            data.theory_tuning,
            data.theory_period_s,
            "-",
            color="C2",
            lw=1.0,
            label="modulation (with detuning)",
        )
        for e, colour, marker in (("mujoco", "C3", "o"), ("modulation", "C2", "^")):
            ok = np.isfinite(data.branch_deg[e])
            a1.plot(r[ok], data.branch_deg[e][ok], marker, color=colour, mfc="none", ms=5, label=e)
            ok = np.isfinite(data.period_s[e])
            a2.plot(r[ok], data.period_s[e][ok], marker, color=colour, mfc="none", ms=5, label=e)
            bad = ~np.isfinite(data.step_deg[e])
            for x in r[bad]:
                for ax in (a1, a2):
                    ax.axvline(x, color=colour, ls=":", lw=0.8)
            if bad.any():
                a1.plot([], [], ":", color=colour, label=f"{e}: not measurable")
        a1.plot([1.0], [data.resonant_step_deg], "k*", ms=8, label="closed form at resonance")
        a2.plot([1.0], [data.resonant_period_s], "k*", ms=8, label="closed form at resonance")
        for i, j in data.flips:
            x = 0.5 * (r[i] + r[j])
            a1.axvline(x, color="0.5", ls="--", lw=0.8)
            a1.text(
                x,
                0.97,
                " measured turn\n flips by 180°",
                transform=a1.get_xaxis_transform(),
                fontsize=7.5,
                va="top",
            )
        a1.set_ylim(-10, 190)
        a1.set_yticks(np.arange(0, 181, 30))
        a1.set_ylabel("precession per cycle, mod 180° (deg)")
        a1.set_title("branch followed continuously from resonance")
        a2.set_ylabel("modulation period (s)")
        a2.set_title("modulation period")
        for ax in (a1, a2):
            ax.set_xlabel(r"tuning $\omega_Z / (2\omega_R)$ (k varied at fixed m, l, g)")
            ax.legend(loc="best", fontsize=7.5)
            scale = float(np.polyfit(r, data.sigma_scaled, 1)[0])
            top = ax.secondary_xaxis(
                "top", functions=(lambda x, a=scale: a * (x - 1.0), lambda y, a=scale: 1.0 + y / a)
            )
            top.set_xlabel("detuning σ / (κ √N)", fontsize=8.5)
        fig.suptitle(TITLE)
    return fig
