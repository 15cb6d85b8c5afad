"""Monodromy of the stepwise precession: the step followed round two loops of the invariants.

Dullin, Giacobbe & Cushman (Physica D 190, 2004) showed that the precession per modulation cycle
is a rotation number of the integrable (averaged) motion and, because of Hamiltonian monodromy,
not a single-valued function of the constants of motion: followed continuously round a loop
that encircles the critical value of the pure vertical bounce (the pinched torus, ``J = H = 0``)
it does not come back to its start, but changes by ``-360 deg`` (counter-clockwise). This
module runs that loop, and one beside it, on an engine and compares it with the theory.

The plane
---------
The loops lie in the plane of the constants of motion at the paper's ``N`` (the ``N`` of
:data:`~swingspring_mj.PAPER_STATE`, ``sqrt(N) = 0.02479 m``), in the coordinates

* ``jc = 2 J / N`` (the paper's scaled angular momentum, ``J3/N3``), and
* ``eta = H / N^{3/2}`` (the modulation Hamiltonian scaled by the only scale-free factor;
  ``|eta| <= H_max(jc, 1) = sqrt(f(Q*)/4)``, ``1/sqrt(27) = 0.19245`` at ``jc = 0``).

Both are invariant under the scaling ``a -> s a, t -> t/s`` of the modulation equations, so the
step depends on ``(jc, eta)`` alone. The critical value is the origin.

* **around**: the circle of radius ``R`` about the origin, ``(jc, eta) = R (cos a, sin a)``;
* **beside**: the same circle about ``(3 R, 0)``: it crosses ``H = 0`` twice but encircles no
  critical value.

Both are run counter-clockwise, ``a_k = 2 pi (k + 1/2) / n`` (``k = 0 .. n-1``), so no point
lies on ``H = 0`` (the rigid-body orbits through a circular swing, where the step's sense is
undefined) and the first point sits just above the positive ``jc`` axis.

The state of a loop point
-------------------------
Every ``(jc, eta)`` is realised by :func:`~swingspring_mj.theory._scaled.realise` with its
defaults: at ``t = 0`` the bounce holds the fraction ``Q = 4 |c|^2 / N = Q*(jc)`` of ``N`` (the
maximum of ``f``, inside every orbit), the two circular components of the swing
``A = (a + i b)/2``, ``B = (a - i b)/2`` are real and positive (equal swing phases: the swing
ellipse has its major axis on ``x`` and the bob is at its end), ``Q`` is increasing, and the
relative phase ``phi = arg A + arg B - arg C`` is carried by the bounce alone: ``C = |C|
e^{-i phi}`` with ``cos(phi) = H / H_max(jc, N) = eta / H_max(jc, 1)``. The physical state is
``x = Re a``, ``xdot = -omega_R Im a`` (and ``2 omega_R`` for ``c``),
:func:`~swingspring_mj.analysis.precession_map.state_from_envelopes`. The constants of motion
printed for each point are computed back from that state
(:func:`~swingspring_mj.theory.envelopes_from_state`).

Runs and measurement
--------------------
Each point runs ``duration_cycles`` of its own closed-form modulation period (default 2.7: two
complete steps and the plateau windows) on the chosen engine, on the sweep's runner
(:func:`~swingspring_mj.analysis.sweep.chunk.run_chunk`, one chunk per point, in a process
pool of ``workers``; each finished point is saved in ``<out>.runs/`` so an interrupted run
resumes where it stopped). The step is :func:`~swingspring_mj.measure_precession`'s mean step,
its error the standard error ``std / sqrt(cycles)`` of the per-cycle steps.

The unwrapping rule
-------------------
A step is an angle of the swing ellipse's axis: defined modulo 180 deg. Along a loop the steps
are lifted one after the other: each lifted value is the representative, modulo 180, nearest to
the previous lifted value (``np.unwrap`` with period 180), starting from the principal value at
the first point; closing the loop lifts the first point's step once more, and the change round
the loop is that last lift minus the first. This is unambiguous when consecutive steps differ by
well under 90 deg; the points are refused if the theory's steps of consecutive points differ by
more than :data:`MAX_THEORY_GAP_DEG`. Points that could not be measured are skipped (the next
one is lifted against the last measured one) and listed.

The theory
----------
The closed form (first order, Lynch's Theta of the modulation equations,
:func:`~swingspring_mj.theory.closed_form_solution`) and the second-order theory
(:func:`~swingspring_mj.theory.second_order_prediction`) at every point and on a dense loop
(:data:`DENSE_FACTOR` times as many points), lifted by the same rule; the monodromy number is
their change round the loop over 360 deg (``-1`` counter-clockwise round the critical value,
``0`` beside it).

Within stated errors
--------------------
A measured step is compared with the second order within the errors of both: ``|step - second
order| <= k sqrt(stderr^2 + theory_error^2)`` (``k`` = :data:`STATED_ERROR_K`). The theory's
error is measured on the exact point-mass equations at two other amplitudes and carried to the
run's by the power of the amplitude it is seen to grow with (:func:`theory_errors`; 2.0: an
``O(N)`` next order). Each point carries ``theory_step_error_deg``, ``next_order_estimate_deg``,
``stated_error_ratio`` and ``within_stated_error``; each loop its ``stated_error`` check and the
largest residual once the next-order estimate is added to the second order. The rule is the
point mass's: for a real spring it is reported, not claimed.

Command line: ``swingspring monodromy`` (:mod:`swingspring_mj.cli.monodromy`); the camera
experiment on real springs: :mod:`swingspring_mj.analysis.monodromy_lab`.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

import swingspring_mj as ss
from swingspring_mj.analysis.precession_map import principal_deg, state_from_envelopes
from swingspring_mj.analysis.study_runs import point as sweep_point
from swingspring_mj.analysis.study_runs import sample_dt_for
from swingspring_mj.core._errors import InputError
from swingspring_mj.theory._scaled import h_max, realise

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from swingspring_mj.core._spring_options import SpringOptions

__all__ = [
    "BESIDE_CENTRE",
    "DEFAULT_CYCLES",
    "DEFAULT_POINTS",
    "DEFAULT_RADIUS",
    "DENSE_FACTOR",
    "ENGINES",
    "ERROR_SCALE_FACTOR",
    "H_LIMIT",
    "MAX_REFERENCE_DEV_DEG",
    "MAX_SCALE",
    "MAX_THEORY_GAP_DEG",
    "MIN_CYCLES",
    "MIN_POINTS",
    "STATED_ERROR_K",
    "LoopPoint",
    "LoopResult",
    "MonodromyEstimate",
    "MonodromyResult",
    "check_cost",
    "check_inputs",
    "check_scale",
    "compute",
    "constants_of_motion",
    "draw",
    "estimate_cost",
    "lift",
    "loop_plane_points",
    "paper_N",
    "retuned",
    "state_at",
    "theory_errors",
]

DEFAULT_POINTS = 24
MIN_POINTS = 12
"""Fewest points per loop: with fewer, consecutive steps differ by tens of degrees near the
critical value and the unwrapping (modulo 180) is no longer safe against measurement errors."""
DEFAULT_RADIUS = 0.08
"""Radius of the loops in the ``(jc, eta)`` plane: periods 135-157 s at the paper's ``N``."""
BESIDE_CENTRE = 3.0
"""Centre of the loop beside the critical value, ``(BESIDE_CENTRE * R, 0)``."""
DEFAULT_CYCLES = 3.7
MIN_CYCLES = 2.5
"""Shortest run per point, in its closed-form modulation periods (two steps need 2.5)."""
MAX_CYCLES = 40.0
MAX_SCALE = 8.0
"""Largest amplitude of the loops in units of the paper's (``sqrt(N) = 0.198 l``)."""
H_LIMIT = 0.95
"""Largest ``|H| / H_max`` of a loop point: nearer to 1 the motion is a relative equilibrium
(no modulation to measure)."""
MAX_THEORY_GAP_DEG = 60.0
"""Largest change of the theory's step between consecutive loop points: a measured step would
have to be off by 30 deg for the unwrapping (modulo 180) to pick the wrong neighbour."""
DENSE_FACTOR = 8
ERROR_SCALE_FACTOR = math.sqrt(2.0)
"""The theory's own error is measured with the exact engine at ``scale / f`` and ``scale * f``
(``f`` this factor): module docstring, "Within stated errors"."""
MAX_REFERENCE_DEV_DEG = 5.0
"""A reference run of :func:`theory_errors` whose step is further than this from the second
order (deg) has failed: the theory's error is 1.3 deg at the largest reference amplitude (11.3x)."""
STATED_ERROR_K = 2.0
"""The rule ``|step - second order| <= k sqrt(stderr^2 + theory_error^2)`` with this ``k``."""
ENGINES = ("mujoco", "exact", "cubic", "modulation", "modulation2", "closed-form")
LOOPS = ("around", "beside")
PATH_POINTS = 4


# ----------------------------------------------------------------------------- the loops
def paper_N() -> float:
    """``N`` (m^2) of the paper's state (``sqrt(N) = 0.02479 m``)."""
    p = ss.PAPER_PARAMS
    env = ss.theory.envelopes_from_state(ss.PAPER_STATE.pos, ss.PAPER_STATE.vel, p.omega_R)
    return float(ss.theory.invariants(env).N)


def loop_plane_points(loop: str, radius: float, n: int) -> np.ndarray:
    """The ``n`` points ``(jc, eta)`` of a loop, shape (n, 2), counter-clockwise from
    ``a = pi / n`` (module docstring)."""
    a = 2.0 * math.pi * (np.arange(n) + 0.5) / n
    cx = 0.0 if loop == "around" else BESIDE_CENTRE * radius
    return np.column_stack([cx + radius * np.cos(a), radius * np.sin(a)])


def state_at(jc: float, eta: float, N: float, params: ss.SpringParams) -> ss.InitialState:
    """The physical state (paper coordinates) realising ``(jc, eta = H / N^{3/2})`` at ``N``
    (m^2) by the module's rule."""
    h = eta / h_max(jc, 1.0)
    return state_from_envelopes(realise(jc, h, N), params)


def constants_of_motion(state: ss.InitialState, params: ss.SpringParams) -> dict[str, float]:
    """``N`` (m^2), ``J`` (m^2), ``H`` (m^3), ``jc = 2J/N``, ``eta = H/N^{3/2}`` and
    ``h = H/H_max`` of ``state``, computed from the state itself (its envelopes)."""
    env = ss.theory.envelopes_from_state(state.pos, state.vel, params.omega_R)
    inv = ss.theory.invariants(env)
    N, J, H = float(inv.N), float(inv.J), float(inv.H)
    jc = float(ss.theory.jc_from_invariants(J, N))
    return {
        "N": N,
        "J": J,
        "H": H,
        "jc": jc,
        "eta": H / N**1.5,
        "h": H / h_max(jc, N),
    }


def lift(values_deg: Sequence[float], close: bool = True) -> np.ndarray:
    """The unwrapping rule: ``values`` (deg, modulo 180) lifted in order, each the
    representative nearest the previous lift; ``close`` appends the first value lifted once
    more (so ``out[-1] - out[0]`` is the change round the loop). NaN entries stay NaN and are
    skipped."""
    v = np.asarray(values_deg, dtype=float)
    if close:
        v = np.append(v, v[0])
    out = np.full(v.shape, np.nan)
    prev = None
    for i, x in enumerate(v):
        if not math.isfinite(x):
            continue
        if prev is None:
            out[i] = float(principal_deg(x))
        else:
            out[i] = prev + float(principal_deg(x - prev))
        prev = out[i]
    return out


def _change(lifted: np.ndarray) -> float:
    return float(lifted[-1] - lifted[0]) if np.isfinite(lifted[[0, -1]]).all() else math.nan


# ----------------------------------------------------------------------------- checks
def _theory_step(state: ss.InitialState, params: ss.SpringParams) -> tuple[float, float, float]:
    """Closed-form step (deg), its period (s) and the second-order step (deg) at ``state``."""
    sol = ss.theory.closed_form_solution(state, params)
    # the loops circle the H = 0 critical value by design, so every point would warn of the
    # separatrix; the estimate is theory_domain(state, params) where a caller wants it
    second = ss.theory.second_order_prediction(state, params, domain=False)
    return (
        math.degrees(sol.precession_per_period),
        float(sol.period_s),
        float(second.precession_per_cycle_deg),
    )


def _max_radius(n: int) -> float:
    """Largest radius whose loops stay where the modulation is measurable (bisection)."""
    lo, hi = 1e-4, 1.0 / (BESIDE_CENTRE + 1.0)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _inside(mid, n) else (lo, mid)
    return lo


def _inside(radius: float, n: int) -> bool:
    for loop in LOOPS:
        for jc, eta in loop_plane_points(loop, radius, n):
            if abs(jc) >= 1.0 or abs(eta) > H_LIMIT * h_max(jc, 1.0):
                return False
    return True


def check_inputs(points: int, radius: float, duration_cycles: float, engine: str) -> None:
    """Refuse the loops that cannot be run or followed (each refusal one line, InputError)."""
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or points < MIN_POINTS:
        raise InputError(
            f"points = {points!r} per loop is too few to follow the step round it: give a whole "
            f"number >= {MIN_POINTS}",
            parameter="points",
        )
    if not (isinstance(radius, (int, float)) and math.isfinite(radius) and radius > 0.0):
        raise InputError(
            f"radius = {radius!r} reaches the critical value J = H = 0 (the pinched torus), "
            "where the modulation period is infinite: give a radius > 0 (default "
            f"{DEFAULT_RADIUS:g})",
            parameter="radius",
        )
    if not _inside(radius, points):
        raise InputError(
            f"radius = {radius:g} takes a loop point outside the physical region (|jc| < 1, "
            f"|H| <= {H_LIMIT:g} H_max): give a radius <= {_max_radius(points):.4f}",
            parameter="radius",
        )
    if not (math.isfinite(duration_cycles) and MIN_CYCLES <= duration_cycles <= MAX_CYCLES):
        raise InputError(
            f"duration cycles = {duration_cycles!r}: each point's modulation cycle would be "
            f"longer than the run can measure; give {MIN_CYCLES:g}..{MAX_CYCLES:g} of its "
            "periods (two steps need 2.5)",
            parameter="duration_cycles",
        )
    if engine not in ENGINES:
        raise InputError(
            f"engine = {engine!r} is not known: give one of {', '.join(ENGINES)}",
            parameter="engine",
        )


def check_scale(scale: float) -> None:
    """Refuse an amplitude scale outside ``0 < scale <= MAX_SCALE`` (InputError)."""
    if not (isinstance(scale, (int, float)) and math.isfinite(scale) and 0 < scale <= MAX_SCALE):
        raise InputError(
            f"scale = {scale!r}: the loops' amplitude in units of the paper's must be > 0 and "
            f"<= {MAX_SCALE:g} (sqrt(N)/l <= {MAX_SCALE * 0.0248:.2f}, where the expansion in "
            "the amplitude behind the theory still holds); give a smaller scale",
            parameter="scale",
        )


# ----------------------------------------------------------------------------- the cost
#: Points per loop whose periods the estimate computes (the period varies smoothly round a
#: loop, so a dozen give its mean to a few per cent).
ESTIMATE_SAMPLES = 12
#: CPU time of one run beyond its engine's, s: its chunk on the sweep's executor (the
#: measurement of the run, the record), its point's theory and its share of the dense loop's.
#: Measured (2026-12-18, one worker, a loaded 2-core machine): the 72 runs of 12 points per
#: loop at 2.5 cycles on ``exact`` took 3.0 s of CPU where the engine's cost model says 1.6 s,
#: 0.02 s more per run; on ``mujoco`` 42.8 s where this estimate says 96 s (MuJoCo's step is
#: costed at the cost model's upper 15 us; it ran at 6 us).
POINT_OVERHEAD_S = 0.03
#: An estimate above this (s of CPU) is announced before the runs start (``monodromy``'s note).
ANNOUNCE_S = 60.0


@dataclass(frozen=True)
class MonodromyEstimate:
    """The work of :func:`compute`, estimated before any point runs.

    Attributes
    ----------
    points : int
        Points per loop.
    runs : int
        Runs: both loops on the engine and the theory error's four reference loops on
        ``exact`` (``6 points``).
    simulated_s : float
        Simulated time of all runs, s.
    cpu_s : float
        Estimated CPU time of all runs, s (the engines' cost models,
        :func:`swingspring_mj._engines.estimate_run`, plus :data:`POINT_OVERHEAD_S` per run).
    """

    points: int
    runs: int
    simulated_s: float
    cpu_s: float

    def describe(self, workers: int | None = None) -> str:
        """``"6 x 24 = 144 runs, ... about 5.6 min of CPU"`` (and the wall time on ``workers``)."""
        from swingspring_mj.analysis.sweep.budget import _duration

        text = (
            f"{self.points:,} points per loop: {self.runs:,} runs (both loops and the theory "
            f"error's four reference loops), {self.simulated_s:.3g} simulated s, about "
            f"{_duration(self.cpu_s)} of CPU"
        )
        if workers is not None and workers > 1:
            text += f" (about {_duration(self.cpu_s / workers)} on {workers} processes)"
        return text


def estimate_cost(
    *,
    points: int = DEFAULT_POINTS,
    radius: float = DEFAULT_RADIUS,
    engine: str = "mujoco",
    duration_cycles: float = DEFAULT_CYCLES,
    params: ss.SpringParams = ss.PAPER_PARAMS,
    run_params: ss.SpringParams | None = None,
    options: SpringOptions | None = None,
    dt: float | None = None,
    scale: float = 1.0,
) -> MonodromyEstimate:
    """The work of :func:`compute` with these arguments (checked inputs), before it starts.

    Each run's length is ``duration_cycles`` of its point's closed-form period, computed at
    :data:`ESTIMATE_SAMPLES` points spread round each loop (the mean period times the points),
    and its cost the engine's own cost model at that length; the theory error's reference
    loops run on ``exact`` at the amplitudes ``scale / f`` and ``scale * f``.
    """
    from swingspring_mj._engines import estimate_run
    from swingspring_mj.core._sampling import Sampling

    run_params = params if run_params is None else run_params
    spring = {"options": options} if options is not None and not options.is_point_mass else {}
    f = ERROR_SCALE_FACTOR
    legs = [(scale, engine, run_params, dt, spring)]
    legs += [(s, "exact", params, None, {}) for s in (scale / f, scale * f)]
    simulated = cpu = 0.0
    for s, eng, rp, step, opts in legs:
        N = s**2 * paper_N()
        for loop in LOOPS:
            pts = loop_plane_points(loop, radius, points)
            pick = np.unique(np.linspace(0, points - 1, min(points, ESTIMATE_SAMPLES)).round())
            durations = []
            for k in pick.astype(int):
                st = state_at(float(pts[k, 0]), float(pts[k, 1]), N, params)
                durations.append(duration_cycles * _theory_step(st, params)[1])
            each = 0.0
            for d in durations:
                sampling = Sampling.make(d, sample_dt_for(d))
                each += estimate_run(eng, rp, sampling, dt=step, options=opts).seconds
            simulated += points * float(np.mean(durations))
            cpu += points * (each / len(durations) + POINT_OVERHEAD_S)
    return MonodromyEstimate(points=points, runs=6 * points, simulated_s=simulated, cpu_s=cpu)


def check_cost(est: MonodromyEstimate, *, allow_long: bool = False) -> None:
    """Refuse, unless ``allow_long``, loops beyond the sweep's budget: more than its
    :data:`~swingspring_mj.analysis.sweep.budget.MAX_RUNS` runs or the CPU time of its
    :data:`~swingspring_mj.analysis.sweep.budget.MAX_STEPS` MuJoCo steps (about four hours).

    Raises
    ------
    InputError
        With the estimate and the remedy (``parameter="allow_long"``).
    """
    from swingspring_mj.analysis.sweep.budget import MAX_RUNS, MAX_STEPS, STEP_SECONDS, _duration

    if allow_long:
        return
    limit_s = MAX_STEPS * STEP_SECONDS
    over = []
    if est.runs > MAX_RUNS:
        over.append(f"{MAX_RUNS:,} runs")
    if est.cpu_s > limit_s:
        over.append(f"{_duration(limit_s)} of CPU")
    if over:
        raise InputError(
            f"the loops would take {est.describe()}: more than the limit of "
            f"{' and '.join(over)} (a sweep's); use fewer points (the default "
            f"{DEFAULT_POINTS} resolve the monodromy) or fewer duration cycles, or allow a "
            "long run explicitly",
            parameter="allow_long",
        )


def _check_gaps(loop: str, steps: np.ndarray, points: int) -> None:
    gaps = np.abs(np.diff(lift(steps)))
    if gaps.max() > MAX_THEORY_GAP_DEG:
        raise InputError(
            f"points = {points} on the {loop} loop: the theory's step changes by "
            f"{gaps.max():.0f} deg between neighbours, more than {MAX_THEORY_GAP_DEG:g} deg, so "
            "the step cannot be followed modulo 180 deg: give more points",
            parameter="points",
        )


# ----------------------------------------------------------------------------- results
@dataclass(frozen=True)
class LoopPoint:
    """One loop point: its plane position, state (m, m/s), constants of motion, theory and
    measured step (deg; NaN and ``error`` set when not measured)."""

    angle: float
    jc: float
    eta: float
    state: tuple[float, ...]
    constants: dict[str, float]
    period_s: float
    duration_s: float
    theory_step_deg: float
    second_order_step_deg: float
    step_deg: float = math.nan
    step_stderr_deg: float = math.nan
    cycles: int = -1
    error: str | None = None
    next_order_deg: float = math.nan
    theory_step_error_deg: float = math.nan

    @property
    def stated_error_ratio(self) -> float:
        """``|step - second order| / sqrt(stderr^2 + theory_error^2)`` (NaN when unmeasured)."""
        dev = abs(float(principal_deg(self.step_deg - self.second_order_step_deg)))
        return dev / math.hypot(self.step_stderr_deg, self.theory_step_error_deg)

    def as_dict(self) -> dict[str, Any]:
        def num(x: float) -> float | None:
            return None if not math.isfinite(x) else float(x)

        ratio = self.stated_error_ratio

        return {
            "state": list(self.state),
            "jc": self.jc,
            "h": self.eta,
            "h_over_hmax": self.constants["h"],
            "constants": self.constants,
            "period_s": self.period_s,
            "duration_s": self.duration_s,
            "step_deg": num(self.step_deg),
            "step_stderr_deg": num(self.step_stderr_deg),
            "cycles": self.cycles,
            "theory_step_deg": self.theory_step_deg,
            "second_order_step_deg": self.second_order_step_deg,
            "next_order_estimate_deg": num(self.next_order_deg),
            "theory_step_error_deg": num(self.theory_step_error_deg),
            "stated_error_ratio": num(ratio),
            "within_stated_error": None if not math.isfinite(ratio) else ratio <= STATED_ERROR_K,
            "error": self.error,
        }


@dataclass(frozen=True)
class LoopResult:
    """One loop: its points, the lifted steps (deg; the last entry the first point lifted once
    more), the changes round it and the dense theory curves (angle (m,), steps (m,))."""

    name: str
    points: tuple[LoopPoint, ...]
    lifted_deg: np.ndarray
    theory_lifted_deg: np.ndarray
    second_lifted_deg: np.ndarray
    change_deg: float
    theory_change_deg: float
    second_order_change_deg: float
    monodromy_number: int
    dense_angle: np.ndarray
    dense_theory_deg: np.ndarray
    dense_second_deg: np.ndarray

    @property
    def deviations_deg(self) -> np.ndarray:
        """Measured minus second-order step at each point, reduced into (-90, 90], deg."""
        return np.array(
            [float(principal_deg(p.step_deg - p.second_order_step_deg)) for p in self.points]
        )

    def stated_error(self) -> dict[str, Any]:
        """The check of the rule (module docstring, "Within stated errors") over the measured
        points: how many meet it, the largest ratio, and the largest residual once the estimated
        next-order term is added to the second order (deg)."""
        ratios = np.array([p.stated_error_ratio for p in self.points])
        ok = np.isfinite(ratios)
        resid = np.array(
            [
                float(principal_deg(p.step_deg - p.second_order_step_deg - p.next_order_deg))
                for p in self.points
            ]
        )
        fin = np.isfinite(resid)
        return {
            "rule": f"|step - second order| <= {STATED_ERROR_K:g} sqrt(step_stderr^2 + "
            "theory_step_error^2)",
            "k": STATED_ERROR_K,
            "met": int(np.sum(ratios[ok] <= STATED_ERROR_K)),
            "of": int(ok.sum()),
            "all_met": bool(ok.any() and np.all(ratios[ok] <= STATED_ERROR_K)),
            "max_ratio": float(ratios[ok].max()) if ok.any() else None,
            "max_abs_residual_after_next_order_deg": (
                float(np.max(np.abs(resid[fin]))) if fin.any() else None
            ),
        }

    def as_dict(self) -> dict[str, Any]:
        dev = self.deviations_deg
        ok = np.isfinite(dev)
        return {
            "change_deg": None if not math.isfinite(self.change_deg) else self.change_deg,
            "theory_change_deg": self.theory_change_deg,
            "second_order_change_deg": self.second_order_change_deg,
            "monodromy_number": self.monodromy_number,
            "max_abs_step_deviation_deg": float(np.max(np.abs(dev[ok]))) if ok.any() else None,
            "stated_error": self.stated_error(),
            "excluded": [
                {"index": i, "error": p.error} for i, p in enumerate(self.points) if p.error
            ],
            "points": [p.as_dict() for p in self.points],
        }


@dataclass
class MonodromyResult:
    """Both loops, their parameters and timings (s), and the swing-plane paths
    (``paths``: list of ``(loop, index, x (k,), y (k,))`` in m)."""

    params: dict[str, Any]
    loops: dict[str, LoopResult]
    paths: list[tuple[str, int, np.ndarray, np.ndarray]] = field(default_factory=list)
    timings_s: dict[str, float] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {
            "params": self.params,
            "loops": {k: v.as_dict() for k, v in self.loops.items()},
            "timings_s": self.timings_s,
        }


# ----------------------------------------------------------------------------- running
def _store_key(p: dict[str, Any], engine: str) -> str:
    from swingspring_mj.core._io import software_versions

    blob = json.dumps({"p": p, "e": engine, "v": software_versions()}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def _run(
    tasks: list[dict[str, Any]],
    engine: str,
    workers: int | None,
    store: Path | None,
    cpu: list[float],
) -> list[dict[str, Any]]:
    """The record of every point (run on the sweep's executor; saved and reused from
    ``store``); ``cpu[0]`` gains the CPU time (s) of the chunks run, wherever they ran."""
    from swingspring_mj.analysis.sweep.executors import local_executor
    from swingspring_mj.core._io import write_json

    records: list[dict[str, Any] | None] = [None] * len(tasks)
    keys = [_store_key(p, engine) for p in tasks]
    if store is not None:
        store.mkdir(exist_ok=True)
        for i, key in enumerate(keys):
            f = store / f"{key}.json"
            if f.exists():
                try:
                    records[i] = json.loads(f.read_text())["record"]
                except (OSError, ValueError, KeyError):
                    records[i] = None
    todo = [i for i, r in enumerate(records) if r is None]
    # slowest first, so the pool's last chunk is a short one
    todo.sort(key=lambda i: -tasks[i]["duration"])
    payloads = [
        {"chunk": i, "engines": [engine], "points": [dict(tasks[i], index=i)]} for i in todo
    ]
    if payloads:
        executor = local_executor(len(payloads), workers)
        try:
            for result in executor.run(payloads):
                k = result["chunk"]
                records[k] = result["records"][0]
                cpu[0] += float(result.get("timing", {}).get("cpu_s", 0.0))
                if store is not None:
                    write_json(store / f"{keys[k]}.json", {"record": records[k]})
        except BaseException:
            executor.close(interrupted=True)
            raise
        executor.close()
    return [r for r in records if r is not None]


def _measured(record: dict[str, Any]) -> tuple[float, float, int, str | None]:
    v = record["values"]
    step = float(v["precession_per_cycle_deg"])
    cycles = int(v["cycles"])
    if record["status"] != "ok" or not math.isfinite(step):
        return math.nan, math.nan, cycles, record["status"]
    std = float(v["precession_step_std_deg"])
    stderr = std / math.sqrt(cycles) if cycles >= 2 and math.isfinite(std) else math.nan
    return step, stderr, cycles, None


def theory_errors(
    *,
    points: int,
    radius: float,
    duration_cycles: float,
    scale: float,
    params: ss.SpringParams = ss.PAPER_PARAMS,
    workers: int | None = None,
    store: Path | None = None,
    cpu: list[float] | None = None,
    length_m: float = 1.0,
) -> dict[str, Any]:
    """The second-order theory's own error at every loop point (module docstring, "Within
    stated errors").

    The exact engine (the point mass's full equations) runs both loops at the amplitudes
    ``scale / f`` and ``scale * f`` (``f`` = :data:`ERROR_SCALE_FACTOR`); its step minus the
    second order is the theory's error there, ``e_lo`` and ``e_hi`` (deg, shape (points,) per
    loop). The error grows as a power ``q`` of the amplitude (the median over the points of
    ``log(e_hi / e_lo) / log(f^2)``; 2.0 measured: an ``O(N)`` term), so at ``scale`` it is
    ``e_lo f^q`` or ``e_hi f^-q``: their mean is the **next-order estimate** and half their
    difference its uncertainty; the **theory error** is ``|estimate| + uncertainty``. A reference
    deviation above :data:`MAX_REFERENCE_DEV_DEG` is a failed measurement (a step near ``+-90``
    deg read with the other sense): the estimate is then the other reference's alone, with an
    uncertainty as large as itself (NaN when both failed). The loops'
    ``N`` is ``(scale sqrt(N_paper) length_m)^2``: ``length_m`` (m) carries the paper's
    ``sqrt(N) / l`` to a spring of another length (1 for the paper's ``l = 1 m``).

    Returns
    -------
    dict
        ``scales`` (lo, hi), ``exponent`` ``q``, and per loop name ``estimate_deg``,
        ``error_deg``, ``lo_deg``, ``hi_deg`` (arrays of shape (points,), NaN where a reference
        run could not be measured).
    """
    cpu = [0.0] if cpu is None else cpu
    f = ERROR_SCALE_FACTOR
    scales = (scale / f, scale * f)
    tasks, seconds = [], []
    for s in scales:
        N = s**2 * paper_N() * length_m**2
        for loop in LOOPS:
            for jc, eta in loop_plane_points(loop, radius, points):
                st = state_at(float(jc), float(eta), N, params)
                _, period, so = _theory_step(st, params)
                duration = duration_cycles * period
                tasks.append(
                    sweep_point(len(tasks), st, params, duration, sample_dt=sample_dt_for(duration))
                )
                seconds.append(so)
    records = _run(tasks, "exact", workers, store, cpu)
    dev = np.array(
        [float(principal_deg(_measured(r)[0] - so)) for r, so in zip(records, seconds, strict=True)]
    ).reshape(2, len(LOOPS), points)
    lo, hi = dev[0], dev[1]
    est, err, q = _carry(lo, hi, f)
    out: dict[str, Any] = {"scales": scales, "exponent": q}
    for i, loop in enumerate(LOOPS):
        out[loop] = {"estimate_deg": est[i], "error_deg": err[i], "lo_deg": lo[i], "hi_deg": hi[i]}
    return out


def _carry(lo: np.ndarray, hi: np.ndarray, f: float) -> tuple[np.ndarray, np.ndarray, float]:
    """The next-order estimate and the theory error (deg, the shape of ``lo``) at the geometric
    mean of two amplitudes a factor ``f^2`` apart, from the deviations ``lo`` and ``hi`` there,
    and the exponent ``q`` (:func:`theory_errors`)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        q_all = np.log(np.abs(hi / lo)) / math.log(f**2)
    same = np.isfinite(q_all) & (np.sign(lo) == np.sign(hi))
    q = float(np.median(q_all[same])) if same.any() else 2.0
    from_lo, from_hi = lo * f**q, hi * f**-q
    est = 0.5 * (from_lo + from_hi)
    err = np.abs(est) + 0.5 * np.abs(from_lo - from_hi)
    # a failed reference (a step near +-90 deg read with the other sense): the other alone,
    # with an uncertainty as large as itself
    bad_lo, bad_hi = np.abs(lo) > MAX_REFERENCE_DEV_DEG, np.abs(hi) > MAX_REFERENCE_DEV_DEG
    only_lo, only_hi = bad_hi & ~bad_lo, bad_lo & ~bad_hi
    est = np.where(only_lo, from_lo, np.where(only_hi, from_hi, est))
    err = np.where(only_lo | only_hi, 2.0 * np.abs(est), err)
    both = bad_lo & bad_hi
    est[both], err[both] = math.nan, math.nan
    return est, err, q


def _dense(loop: str, radius: float, n: int, N: float, params: ss.SpringParams):
    m = n * DENSE_FACTOR
    pts = loop_plane_points(loop, radius, m)
    th, so = np.empty(m), np.empty(m)
    for i, (jc, eta) in enumerate(pts):
        st = state_at(jc, eta, N, params)
        th[i], _, so[i] = _theory_step(st, params)
    angle = 2.0 * math.pi * (np.arange(m) + 0.5) / m
    return angle, lift(th)[:-1], lift(so)[:-1]


def compute(
    *,
    points: int = DEFAULT_POINTS,
    radius: float = DEFAULT_RADIUS,
    engine: str = "mujoco",
    duration_cycles: float = DEFAULT_CYCLES,
    params: ss.SpringParams = ss.PAPER_PARAMS,
    run_params: ss.SpringParams | None = None,
    options: SpringOptions | None = None,
    dt: float | None = None,
    workers: int | None = None,
    store: Path | None = None,
    paths: bool = True,
    scale: float = 1.0,
    allow_long: bool = False,
) -> MonodromyResult:
    """Run both loops on ``engine`` and compare them with the theory.

    Parameters
    ----------
    points : int
        Points per loop (>= :data:`MIN_POINTS`).
    radius : float
        Radius ``R`` of both loops in the ``(jc, eta)`` plane (dimensionless).
    engine : str
        One of :data:`ENGINES`.
    duration_cycles : float
        Run length of each point in its closed-form modulation periods.
    params : SpringParams
        The (resonant) point-mass spring of the theory and of the states; the loops are at the
        paper's ``N``.
    run_params : SpringParams, optional
        The spring the engine runs (default ``params``): a real spring re-tuned to resonance
        (:func:`~swingspring_mj.tune`) with ``options``. The states and the theory stay those
        of ``params``; the differences then hold the real spring's effect.
    options : SpringOptions, optional
        A real spring for MuJoCo (the theory stays the point mass's).
    dt : float, optional
        The engine's time step, s (None: its default).
    workers : int, optional
        Processes of the pool (None: all cores).
    store : Path, optional
        Folder where each finished point is saved and from which a rerun takes it.
    paths : bool
        Rerun :data:`PATH_POINTS` points of the encircling loop for their swing-plane paths.
    scale : float
        Amplitude of the loops in units of the paper's: ``N = scale^2`` times the paper's
        ``N`` (the plane coordinates do not change; 0 < scale <= :data:`MAX_SCALE`).
    allow_long : bool
        Run loops beyond the budget of :func:`check_cost` (more than 20,000 runs or about four
        hours of CPU by :func:`estimate_cost`).
    """
    check_inputs(points, radius, duration_cycles, engine)
    check_scale(scale)
    if options is not None and not options.is_point_mass and engine != "mujoco":
        raise InputError(
            f"the real-spring options run on the mujoco engine only, not {engine!r}: drop them "
            "or give --engine mujoco",
            parameter="engine",
        )
    if not allow_long:
        cost = estimate_cost(
            points=points,
            radius=radius,
            engine=engine,
            duration_cycles=duration_cycles,
            params=params,
            run_params=run_params,
            options=options,
            dt=dt,
            scale=scale,
        )
        check_cost(cost)
    run_params = params if run_params is None else run_params
    t_start = time.perf_counter()
    N = scale**2 * paper_N()
    built: dict[str, list[dict[str, Any]]] = {}
    tasks: list[dict[str, Any]] = []
    for loop in LOOPS:
        rows = []
        for k, (jc, eta) in enumerate(loop_plane_points(loop, radius, points)):
            st = state_at(float(jc), float(eta), N, params)
            th, period, so = _theory_step(st, params)
            duration = duration_cycles * period
            rows.append(
                {
                    "angle": 2.0 * math.pi * (k + 0.5) / points,
                    "jc": float(jc),
                    "eta": float(eta),
                    "state": st,
                    "theory": th,
                    "second": so,
                    "period": period,
                    "duration": duration,
                }
            )
            tasks.append(
                sweep_point(
                    len(tasks),
                    st,
                    run_params,
                    duration,
                    sample_dt=sample_dt_for(duration),
                    dt=dt,
                    options=options,
                )
            )
        _check_gaps(loop, np.array([r["theory"] for r in rows]), points)
        built[loop] = rows
    timings = {"theory": time.perf_counter() - t_start}

    t0 = time.perf_counter()
    cpu = [0.0]
    records = _run(tasks, engine, workers, store, cpu)
    timings["runs"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    terr = theory_errors(
        points=points,
        radius=radius,
        duration_cycles=duration_cycles,
        scale=scale,
        params=params,
        workers=workers,
        store=store,
        cpu=cpu,
    )
    timings["theory error"] = time.perf_counter() - t0
    timings["runs_cpu"] = cpu[0]  # the chunks of both: the points and the theory error's

    t0 = time.perf_counter()
    loops: dict[str, LoopResult] = {}
    i = 0
    for loop in LOOPS:
        pts = []
        for k, r in enumerate(built[loop]):
            step, stderr, cycles, error = _measured(records[i])
            i += 1
            pts.append(
                LoopPoint(
                    angle=r["angle"],
                    jc=r["jc"],
                    eta=r["eta"],
                    state=tuple(float(x) for x in r["state"].as_array()),
                    constants=constants_of_motion(r["state"], params),
                    period_s=r["period"],
                    duration_s=r["duration"],
                    theory_step_deg=r["theory"],
                    second_order_step_deg=r["second"],
                    step_deg=step,
                    step_stderr_deg=stderr,
                    cycles=cycles,
                    error=error,
                    next_order_deg=float(terr[loop]["estimate_deg"][k]),
                    theory_step_error_deg=float(terr[loop]["error_deg"][k]),
                )
            )
        lifted = lift([p.step_deg for p in pts])
        th = lift([p.theory_step_deg for p in pts])
        so = lift([p.second_order_step_deg for p in pts])
        # lift the measured steps onto the theory's branch at the first point (a multiple of 180)
        first = next((j for j in range(len(pts)) if math.isfinite(lifted[j])), None)
        if first is not None:
            lifted = lifted + 180.0 * round((so[first] - lifted[first]) / 180.0)
        angle, dth, dso = _dense(loop, radius, points, N, params)
        theory_change = _change(th)
        loops[loop] = LoopResult(
            name=loop,
            points=tuple(pts),
            lifted_deg=lifted,
            theory_lifted_deg=th,
            second_lifted_deg=so,
            change_deg=_change(lifted),
            theory_change_deg=theory_change,
            second_order_change_deg=_change(so),
            monodromy_number=round(theory_change / 360.0),
            dense_angle=angle,
            dense_theory_deg=dth + 180.0 * round((th[0] - dth[0]) / 180.0),
            dense_second_deg=dso + 180.0 * round((so[0] - dso[0]) / 180.0),
        )
    timings["theory curves"] = time.perf_counter() - t0

    path_list = []
    if paths:
        t0 = time.perf_counter()
        path_list = _paths(loops["around"], engine, run_params, options, dt)
        timings["paths"] = time.perf_counter() - t0
    timings["total"] = time.perf_counter() - t_start
    run_params = {
        "points": points,
        "radius": radius,
        "engine": engine,
        "duration_cycles": duration_cycles,
        "scale": scale,
        "N_m2": N,
        "sqrt_N_m": math.sqrt(N),
        "spring": params.as_dict(),
        "run_spring": run_params.as_dict(),
        "spring_options": None if options is None else options.as_dict(),
        "spring_model": (
            "the paper's point mass on a massless, lossless spring"
            if options is None or options.is_point_mass
            else f"real spring: {options.describe()}; bob {run_params.m:.5g} kg"
        ),
        "dt": dt,
        "plane": "jc = 2J/N, h = H/N^(3/2) (eta in the docs), at N = scale^2 x the paper's N",
        "loops": {
            "around": f"circle of radius {radius:g} about (0, 0), counter-clockwise",
            "beside": f"circle of radius {radius:g} about ({BESIDE_CENTRE * radius:g}, 0), "
            "counter-clockwise",
        },
        "angles": "a_k = 2 pi (k + 1/2) / points",
        "state_rule": "realise(jc, H/H_max, N): Q = Q*(jc), A and B real positive (equal "
        "swing phases, ellipse axis on x), Q increasing, cos(phi) = H/H_max",
        "unwrapping": "each step lifted to the representative mod 180 deg nearest the "
        "previous lift; the change is the first point lifted again minus the first",
        "step_error": "std of the per-cycle steps / sqrt(cycles)",
        "theory_error": {
            "rule": f"|step - second order| <= {STATED_ERROR_K:g} sqrt(step_stderr^2 + "
            "theory_step_error^2) at every measured point",
            "theory_step_error": "the exact engine's step minus the second order, measured at "
            f"the amplitudes scale/{ERROR_SCALE_FACTOR:.4g} and scale*{ERROR_SCALE_FACTOR:.4g} "
            "and carried to scale as amplitude^q: |mean of the two| + half their difference",
            "reference_scales": list(terr["scales"]),
            "exponent_q": terr["exponent"],
            "applies": options is None or options.is_point_mass,
            "note": "the point mass's theory: for a real spring the rule is reported, not claimed",
        },
    }
    return MonodromyResult(run_params, loops, path_list, timings)


def _paths(
    loop: LoopResult,
    engine: str,
    params: ss.SpringParams,
    options: SpringOptions | None,
    dt: float | None,
) -> list[tuple[str, int, np.ndarray, np.ndarray]]:
    """Swing-plane paths ``x, y`` (m) of :data:`PATH_POINTS` points spread round ``loop``,
    over the same run as their step (the runner keeps numbers only, so these are rerun)."""
    n = len(loop.points)
    out = []
    for k in (round(j * n / PATH_POINTS) for j in range(PATH_POINTS)):
        p = loop.points[k]
        kw: dict[str, Any] = {"duration": p.duration_s, "sample_dt": 0.05}
        if dt is not None:
            kw["dt"] = dt
        if options is not None and not options.is_point_mass:
            kw["options"] = options
        try:
            traj = ss.simulate(engine, ss.InitialState.from_array(p.state), params, **kw)
        except ss.SwingSpringError:
            continue
        out.append((loop.name, k, traj.pos[:, 0].copy(), traj.pos[:, 1].copy()))
    return out


# ----------------------------------------------------------------------------- drawing
def _map_panel(fig, ax, res: MonodromyResult) -> None:
    from swingspring_mj.analysis.precession_map import jump_mask, precession_at

    R = float(res.params["radius"])
    # wide enough in jc that the map fills its panel with circles drawn round
    xs = np.linspace(-3.2 * R, (BESIDE_CENTRE + 3.2) * R, 120)
    ys = np.linspace(-1.6 * R, 1.6 * R, 44)
    theta = np.full((ys.size, xs.size), np.nan)
    for i, eta in enumerate(ys):
        for j, jc in enumerate(xs):
            hm = h_max(jc, 1.0)
            if abs(eta) < hm:
                theta[i, j] = precession_at(float(jc), float(eta / hm))[0]
    mask = jump_mask(theta)
    mesh = ax.pcolormesh(
        xs, ys, np.ma.array(theta, mask=mask), cmap="twilight_shifted", vmin=-90, vmax=90
    )
    cb = fig.colorbar(mesh, ax=ax, ticks=np.arange(-90, 91, 30))
    cb.set_label("closed-form step Θ (deg, mod 180)")
    ax.axhline(0.0, color="k", ls="--", lw=0.8)
    ax.plot([0], [0], "*", color="gold", mec="k", ms=14, zorder=6)
    colours = {"around": "tab:red", "beside": "tab:blue"}
    for name, loop in res.loops.items():
        a = np.linspace(0, 2 * math.pi, 200)
        cx = 0.0 if name == "around" else BESIDE_CENTRE * R
        ax.plot(cx + R * np.cos(a), R * np.sin(a), color=colours[name], lw=1.5, label=name)
        ax.plot(
            [p.jc for p in loop.points],
            [p.eta for p in loop.points],
            "o",
            color=colours[name],
            mec="k",
            ms=4,
        )
        p0 = loop.points[0]
        ax.annotate(
            "",
            (loop.points[2].jc, loop.points[2].eta),
            xytext=(p0.jc, p0.eta),
            arrowprops={"arrowstyle": "->", "color": colours[name], "lw": 1.5},
        )
    for _name, k, _, _ in res.paths:
        p = res.loops["around"].points[k]
        ax.annotate(f"#{k}", (p.jc, p.eta), xytext=(5, 5), textcoords="offset points", fontsize=8)
    ax.set_xlabel("jc = 2J/N")
    ax.set_ylabel("h = H / N$^{3/2}$")
    ax.set_title(
        "the loops on the closed-form precession map (white band: the jump of Θ at H = 0)\n"
        "★ J = H = 0: the pure vertical bounce, the pinched torus",
        fontsize=10,
    )
    ax.legend(loc="lower left", fontsize=8)
    ax.set_xlim(xs[0], xs[-1])
    ax.set_ylim(ys[0], ys[-1])
    ax.set_aspect("equal")


def _step_panel(ax, loop: LoopResult, engine: str) -> None:
    deg = np.degrees
    a = np.array([p.angle for p in loop.points])
    ax.plot(
        deg(loop.dense_angle),
        loop.dense_theory_deg,
        "-",
        color="0.55",
        lw=1.2,
        label="first order (closed form)",
    )
    ax.plot(
        deg(loop.dense_angle), loop.dense_second_deg, "--", color="k", lw=1.0, label="second order"
    )
    meas = loop.lifted_deg[:-1]
    err = np.array([p.step_stderr_deg for p in loop.points])
    ok = np.isfinite(meas)
    ax.errorbar(
        deg(a[ok]),
        meas[ok],
        yerr=np.nan_to_num(err[ok]),
        fmt="o",
        ms=4,
        color="tab:red",
        capsize=2,
        label=f"{engine} (± std. error)",
    )
    if math.isfinite(loop.lifted_deg[-1]):
        ax.plot(
            [360.0 + deg(a[0])],
            [loop.lifted_deg[-1]],
            "s",
            mfc="none",
            mec="tab:red",
            ms=7,
            label="first point, lifted again",
        )
    dev = np.abs(loop.deviations_deg)
    devtxt = ""
    if np.isfinite(dev).any():
        devtxt = f"max deviation from 2nd order {np.nanmax(dev):.3f}°"
    ax.set_title(
        f"{loop.name}: change {loop.change_deg:+.2f}° measured, {loop.theory_change_deg:+.2f}° "
        f"closed form,\n{loop.second_order_change_deg:+.2f}° second order (monodromy number "
        f"{loop.monodromy_number:+d}); {devtxt}",
        fontsize=9,
    )
    ax.set_xlabel("loop angle a (deg, counter-clockwise)")
    ax.set_ylabel("step, followed continuously (deg)")
    ax.set_xlim(0, 370)
    ax.set_xticks(np.arange(0, 361, 90))
    ax.legend(fontsize=7.5, loc="best")
    ax.grid(alpha=0.3)


def _deviation_panel(ax, res: MonodromyResult) -> None:
    """Measured minus second-order step along both loops, with the standard errors."""
    colours = {"around": "tab:red", "beside": "tab:blue"}
    offset = {"around": -1.5, "beside": 1.5}  # deg of loop angle, so the bars do not overlap
    for name, loop in res.loops.items():
        a = np.degrees([p.angle for p in loop.points]) + offset[name]
        err = np.array([p.step_stderr_deg for p in loop.points])
        dev = loop.deviations_deg
        ok = np.isfinite(dev)
        ax.errorbar(
            a[ok],
            dev[ok],
            yerr=np.nan_to_num(err[ok]),
            fmt="o-",
            ms=3.5,
            lw=0.8,
            capsize=2,
            color=colours[name],
            label=f"{name}: largest {np.max(np.abs(dev[ok])):.4f}°" if ok.any() else name,
        )
        bad = np.flatnonzero(~ok)
        if bad.size:
            ax.plot(a[bad], np.zeros(bad.size), "x", color=colours[name], ms=7)
    ax.axhline(0.0, color="k", lw=0.8)
    for lim in (-0.05, 0.05):
        ax.axhline(lim, color="0.5", ls=":", lw=0.9)
    ax.set_xlim(0, 360)
    ax.set_xticks(np.arange(0, 361, 90))
    ax.set_xlabel("loop angle a (deg, counter-clockwise)")
    ax.set_ylabel(f"{res.params['engine']} step − second order (deg)")
    ax.set_title(
        "measured step − second-order theory (± std. error; dotted: ±0.05° target)", fontsize=9
    )
    ax.legend(fontsize=7.5, loc="best")
    ax.grid(alpha=0.3)


def _paths_panel(fig, cell, res: MonodromyResult) -> None:
    """Swing-plane paths (top view, cm) of the rerun points."""
    sub = cell.subgridspec(2, 2, wspace=0.08, hspace=0.35)
    for j, (name, k, x, y) in enumerate(res.paths[:4]):
        ax = fig.add_subplot(sub[j // 2, j % 2])
        ax.plot(x * 100, y * 100, lw=0.3, color="tab:purple")
        lim = 1.05 * max(np.abs(x).max(), np.abs(y).max()) * 100
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=6.5)
        p = res.loops[name].points[k]
        ax.set_title(
            f"{name} #{k}: jc {p.jc:+.3f}, h {p.eta:+.3f}\nstep {p.step_deg:+.2f}° "
            f"({p.duration_s:.0f} s)",
            fontsize=7.5,
        )
    if res.paths:
        box = cell.get_position(fig)
        fig.text(
            0.5 * (box.x0 + box.x1),
            box.y0 - 0.085,
            "swing-plane paths x, y (cm) seen from above",
            ha="center",
            fontsize=9.5,
        )


def draw(res: MonodromyResult, fig: Figure | None = None) -> Figure:
    """The figure: the map with both loops, the step along each loop, the deviations from the
    second order, four swing-plane paths."""
    from swingspring_mj.analysis._style import new_figure, style

    with style():
        fig = new_figure(17.0, 9.0, fig)
        gs = fig.add_gridspec(
            2,
            3,
            top=0.86,
            hspace=0.28,
            wspace=0.25,
            width_ratios=[1.0, 1.0, 0.9],
            height_ratios=[1.15, 1.0],
        )
        _map_panel(fig, fig.add_subplot(gs[0, 0:2]), res)
        _paths_panel(fig, gs[0, 2], res)
        _step_panel(fig.add_subplot(gs[1, 0]), res.loops["around"], res.params["engine"])
        _step_panel(fig.add_subplot(gs[1, 1]), res.loops["beside"], res.params["engine"])
        _deviation_panel(fig.add_subplot(gs[1, 2]), res)
        fig.suptitle(
            f"Monodromy of the stepwise precession: {res.params['points']} points per loop, "
            f"radius {res.params['radius']:g}, {res.params['engine']}, sqrt(N) = "
            f"{res.params['sqrt_N_m'] * 100:.3f} cm (the paper's)\n{res.params['spring_model']}",
            fontsize=11,
        )
    return fig


def retuned(options: SpringOptions):
    """The paper's coil (``k = 4 pi^2`` N/m, rest length 0.75 m, ``g = pi^2``) with the real
    spring of ``options`` (coil mass, segments, bob, ...), its bob mass re-tuned to the 2:1
    resonance (:func:`~swingspring_mj.core._tune.tune`); a ``TuneResult``."""
    from swingspring_mj.core._tune import tune, tune_keywords

    p = ss.PAPER_PARAMS
    return tune(
        rest_length_m=p.l - p.m * p.g / p.k,
        stiffness_n_per_m=p.k,
        gravity_m_s2=p.g,
        **tune_keywords(options),
    )
