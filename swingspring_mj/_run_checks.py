"""What a run will cost before it starts, and whether its result is one after it ends.

:func:`estimate_cost` turns a run's settings into samples kept, memory, integrator steps and an
estimated wall time from measured per-step costs; :func:`check_budget` refuses what cannot fit
(unless ``allow_long``; the limits are a :class:`Budget`, :data:`DEFAULT_BUDGET` unless the
caller passes another). :func:`check_trajectory` refuses a finished trajectory whose energy drifted
beyond what its integrator delivers at its step, or whose bob passed through the pivot: such a
run is not a result, whatever the engine.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from swingspring_mj.core._errors import InputError, RunFailed
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._sampling import DEFAULT_DT, Sampling, default_time_step
from swingspring_mj.core._state import pivot_clearance, through_pivot_error
from swingspring_mj.core._trajectory import Trajectory

__all__ = [
    "DEFAULT_BUDGET",
    "MAX_RUN_SECONDS",
    "MEMORY_BUDGET_BYTES",
    "Budget",
    "RunEstimate",
    "check_budget",
    "check_trajectory",
    "drift_bound",
    "estimate_cost",
    "mujoco_step_seconds",
]

# ----------------------------------------------------------------------------- the budget
MEMORY_BUDGET_BYTES = 2 * 1024**3
"""Samples kept by one run (or one batch) beyond 2 GiB are refused unless ``allow_long``."""

MAX_RUN_SECONDS = 3600.0
"""Runs estimated to take longer than one hour (per state) are refused unless ``allow_long``."""


@dataclass(frozen=True)
class Budget:
    """The limits a run's estimate must stay within unless ``allow_long``.

    Attributes
    ----------
    memory_bytes : float
        Samples kept by one run (or batch), bytes (default :data:`MEMORY_BUDGET_BYTES`).
    seconds : float
        Estimated wall time per state, s (default :data:`MAX_RUN_SECONDS`).
    """

    memory_bytes: float = MEMORY_BUDGET_BYTES
    seconds: float = MAX_RUN_SECONDS

    def __post_init__(self) -> None:
        for name in ("memory_bytes", "seconds"):
            value = getattr(self, name)
            ok = isinstance(value, int | float) and not isinstance(value, bool)
            if not ok or not value > 0:
                raise InputError(
                    f"Budget.{name} = {value!r} is not a positive number; give the limit "
                    "in bytes (memory_bytes) or seconds (seconds)",
                    parameter="budget",
                )


DEFAULT_BUDGET = Budget()
"""2 GiB of samples and an hour per state: what :func:`check_budget` holds a run to by default."""

BYTES_PER_SAMPLE = 15 * 8
"""Memory kept per sample, bytes: t, pos (3), vel (3), energy, angular momentum and the three
complex envelopes (6), in float64. Working copies while the engine runs come on top."""

# Wall time per unit of work, s, measured on the project's 2-core test machine under load
# (benchmarks and a loop of runs of the paper's case, 2026-12, best of 3, single state):
# MuJoCo RK4 11-15 us per step (the upper value when every step is a sample); the compiled
# symplectic kernel 0.11 us per force evaluation for ``exact`` (0.04 us for ``cubic``);
# scipy's DOP853 at rtol 1e-12 0.011-0.014 s per vertical period; the modulation equations
# 10 us per sample at the paper's amplitude and 170 us at 30 times it (the second-order ones
# 4 us, and 34 us at 10 times it); the closed form 2.4 us per sample. The constants are the
# upper ends, so the estimate errs on the long side.
MUJOCO_STEP_SECONDS = 15e-6
# A segmented coil costs more per step, by its model (core.real_spring.geometry.coil_kind);
# the bare RK4 mj_step of the engines' compute model, CPU, measured side by side in one run
# (best of 3, a loaded 2-core machine, 2026-12-18; the script is in
# benchmarks/bench_real_spring.py, ``step_cost_us``): the point mass 6.95 us; the ball-joint
# chain (nv = 4 n) within 5 % of 4.56 + 0.571 nv + 1.05e-4 nv^3 us (the cubic term:
# factorising its dense mass matrix); the tendon coil (point masses joined by spring tendons,
# a diagonal mass matrix but for the bob's block) within 3 % of 6.38 + 1.357 n us; the tree
# tendon coil (``coil_model="tree"``: nodes on slides in a binary tree log2(n) deep, so its
# sparse mass matrix grows as n log n) within 0.1 % of 5.46 + 2.26 n + 0.229 n log2(n) us.
# The tree was measured in a later run (2026-12-18, 15:30 UTC, best of 3) beside the chain
# and the tendon coil at 4 to 32 segments and the point mass: its figures are scaled to the
# run above by 1.043, the geometric mean of the 8 ratios recorded / re-measured of the chain's
# and the tendon coil's figures (each 1.02-1.07; the point mass's 6.95 / 6.53 us: 1.064).
POINT_STEP_US_MEASURED = 6.95
"""The point mass's bare RK4 ``mj_step``, us, measured beside the coils' figures below."""
CHAIN_STEP_US_MEASURED = (13.65, 26.34, 71.99, 291.57)
"""The chain's bare RK4 ``mj_step``, us, at 4, 8, 16 and 32 segments (the same run)."""
TENDON_STEP_US_MEASURED = (11.68, 17.71, 27.66, 49.87)
"""The tendon coil's bare RK4 ``mj_step``, us, at 4, 8, 16 and 32 segments (the same run)."""
TREE_STEP_US_MEASURED = (16.34, 29.04, 56.30, 114.45)
"""The tree tendon coil's bare RK4 ``mj_step``, us, at 4, 8, 16 and 32 segments (measured
15.66, 27.84, 53.97, 109.72 in the later run, scaled to the run above by 1.043)."""
_CHAIN_STEP_US = (4.56, 0.571, 1.05e-4)
_TENDON_STEP_US = (6.38, 1.357)
_TREE_STEP_US = (5.46, 2.26, 0.229)
SYMPLECTIC_FORCE_SECONDS = 0.15e-6
ADAPTIVE_PERIOD_SECONDS = 0.02
MODULATION_SAMPLE_SECONDS = 200e-6
CLOSED_FORM_SAMPLE_SECONDS = 5e-6


@dataclass(frozen=True)
class RunEstimate:
    """The work of a run, estimated before it starts.

    Attributes
    ----------
    samples : int
        Samples kept per state.
    memory_bytes : float
        Memory of the samples of all states, bytes.
    steps : float
        Integrator steps per state (0 for the engines that evaluate at the samples only).
    seconds : float
        Estimated wall time per state, s.
    what : str
        How the time was estimated, in words (for messages).
    """

    samples: int
    memory_bytes: float
    steps: float
    seconds: float
    what: str


def _bytes(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if n < 1024 or unit == "PiB":
            return f"{n:.3g} {unit}"
        n /= 1024
    raise AssertionError  # unreachable


def _duration(seconds: float) -> str:
    for unit, size in (("years", 3.156e7), ("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.3g} s"


def _symplectic_step(params: SpringParams, sampling: Sampling, dt, options) -> tuple[float, int]:
    from swingspring_mj.core._fast import DEFAULT_SCHEME, SCHEMES, default_step

    scheme = SCHEMES.get(options.get("scheme") or DEFAULT_SCHEME, SCHEMES[DEFAULT_SCHEME])
    step = options.get("step") or dt
    if step is None:
        step = default_step(params, sampling.sample_dt, scheme.name)
    return float(step), max(1, scheme.force_evaluations)


def _adaptive(options: Mapping[str, Any]) -> bool:
    method = options.get("method")
    return method not in (None, "symplectic") or bool({"rtol", "atol", "max_step"} & options.keys())


def mujoco_step_seconds(segments: int = 1, coil: str = "chain") -> float:
    """Estimated wall time of one MuJoCo RK4 step of a coil in ``segments`` segments, s.

    :data:`MUJOCO_STEP_SECONDS` for the point mass (one segment, either ``coil``), scaled by
    the measured cost of the coil's bare step against the point mass's: the chain's
    (``coil="chain"``, cubic in its ``nv = 4 segments`` dofs: its dense mass matrix), the
    tendon coil's (``coil="tendons"``, linear in the segments) or the tree tendon coil's
    (``coil="tree"``, ``n log n``: its sparse mass matrix along the node tree).
    """
    n = max(1, int(segments))
    if coil not in ("chain", "tendons", "tree"):
        raise InputError(
            f"coil = {coil!r} is not a coil model; give 'chain', 'tendons' or 'tree'",
            parameter="coil",
        )
    if n == 1:
        return MUJOCO_STEP_SECONDS
    if coil == "tendons":
        a, b = _TENDON_STEP_US
        bare = a + b * n
    elif coil == "tree":
        a, b, c = _TREE_STEP_US
        bare = a + b * n + c * n * math.log2(n)
    else:
        a, b, c = _CHAIN_STEP_US
        bare = a + b * (4 * n) + c * (4 * n) ** 3
    return MUJOCO_STEP_SECONDS * bare / POINT_STEP_US_MEASURED


def _coil_model(params: SpringParams, spring: Any) -> str:
    """The coil model a run of these :class:`SpringOptions` builds (``"chain"`` for none)."""
    if spring is None or getattr(spring, "segments", 1) <= 1:
        return "chain"
    from swingspring_mj.core.real_spring.geometry import coil_kind

    return coil_kind(params, spring)


def estimate_cost(
    engine: Any,
    params: SpringParams,
    sampling: Sampling,
    *,
    dt: float | None = None,
    nstates: int = 1,
    options: Mapping[str, Any] | None = None,
) -> RunEstimate:
    """Samples, memory, steps and wall time of a run of ``engine`` (validated settings).

    ``dt`` is the time step (MuJoCo's default when None), ``options`` the engine options of
    :func:`swingspring_mj.simulate` (``scheme``, ``method``, ``step``, ...).
    """
    options = dict(options or {})
    n = sampling.n
    memory = float(n) * BYTES_PER_SAMPLE * nstates
    duration = sampling.duration
    if engine.cost == "rk4":
        # without dt: a model file's own step, else the point mass's default (1.25 ms, or
        # T_Z / 640 for a faster spring; a segmented coil's default is at most 2.5 ms, so this
        # errs on the long side)
        step = (
            dt or getattr(options.get("model_file"), "timestep", None) or default_time_step(params)
        )
        steps = duration / step
        spring = options.get("options") or getattr(options.get("model_file"), "options", None)
        segments = getattr(spring, "segments", 1)
        coil = _coil_model(params, spring)
        per_step = mujoco_step_seconds(segments, coil)
        names = {"tendons": "tendon coil", "tree": "tree tendon coil", "chain": "chain"}
        model = f" ({segments}-segment {names[coil]})"
        return RunEstimate(
            n,
            memory,
            steps,
            steps * per_step,
            f"{steps:.3g} RK4 steps of {step:g} s at ~{per_step * 1e6:.3g} us each"
            + (model if segments > 1 else ""),
        )
    if engine.cost == "splitting" and _adaptive(options):
        periods = duration / params.period_Z
        return RunEstimate(
            n,
            memory,
            0.0,
            periods * ADAPTIVE_PERIOD_SECONDS,
            f"{periods:.3g} vertical periods of adaptive integration at "
            f"~{ADAPTIVE_PERIOD_SECONDS:g} s each",
        )
    if engine.cost == "splitting":
        step, forces = _symplectic_step(params, sampling, dt, options)
        steps = duration / step
        per_step = forces * SYMPLECTIC_FORCE_SECONDS
        return RunEstimate(
            n,
            memory,
            steps,
            steps * per_step,
            f"{steps:.3g} symplectic steps of {step:g} s at ~{per_step * 1e6:.2g} us each",
        )
    modulation = engine.cost == "modulation"  # the first- and second-order equations
    per_sample = MODULATION_SAMPLE_SECONDS if modulation else CLOSED_FORM_SAMPLE_SECONDS
    return RunEstimate(
        n, memory, 0.0, n * per_sample, f"{n:.3g} samples at ~{per_sample * 1e6:g} us each"
    )


def _physical_memory() -> float | None:
    try:
        return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, OSError, ValueError):
        return None


def check_budget(
    estimate: RunEstimate,
    engine: str,
    *,
    allow_long: bool = False,
    budget: Budget = DEFAULT_BUDGET,
) -> None:
    """Refuse a run beyond the memory budget or the time limit, with the estimate.

    Beyond ``budget.memory_bytes`` or ``budget.seconds`` (:data:`DEFAULT_BUDGET`: 2 GiB, an
    hour) a run needs ``allow_long``; samples that would not fit in half the machine's memory
    are refused even then (the engines hold working copies besides).
    """
    if not isinstance(budget, Budget):
        raise InputError(
            f"budget = {budget!r} is not a Budget; pass swingspring_mj._run_checks.Budget(...)",
            parameter="budget",
        )
    kept = f"would keep {estimate.samples:.3g} samples ({_bytes(estimate.memory_bytes)})"
    physical = _physical_memory()
    if physical is not None and estimate.memory_bytes > physical / 2:
        raise InputError(
            f"the {engine} run {kept}, more than this computer's memory allows (half of "
            f"{_bytes(physical)}); shorten the duration or use a larger sample interval",
            parameter="duration",
        )
    if allow_long:
        return
    if estimate.memory_bytes > budget.memory_bytes:
        raise InputError(
            f"the {engine} run {kept}, more than the budget of {_bytes(budget.memory_bytes)}; "
            "shorten the duration, use a larger sample interval, or allow a long run explicitly",
            parameter="allow_long",
        )
    if estimate.seconds > budget.seconds:
        raise InputError(
            f"the {engine} run would take about {_duration(estimate.seconds)} on this machine "
            f"({estimate.what}), more than the limit of {_duration(budget.seconds)}; shorten "
            "the duration, use a larger time step, or allow a long run explicitly",
            parameter="allow_long",
        )


# ----------------------------------------------------------------------------- the result
SAFETY = 100.0
"""Margin of :func:`drift_bound` over each integrator's error law: large enough that no
legitimate run is refused (large swings, detuned springs), small enough that a run through the
pivot (energy errors of 3 % and 65 % in two such runs) never passes."""

ENERGY_FLOOR_IN_MGL = 1e-10
"""Absolute floor of the energy bound in units of ``m g l``: float64 round-off of positions
(~1e-16 l per operation, growing as the square root of the steps) makes energy errors of up to
~1e-12 m g l in a long run that no integrator can avoid."""


def _conserved(traj: Trajectory, engine: Any) -> tuple[np.ndarray, str, str, float]:
    """The quantity the engine's equations conserve (``engine.conserved``; an engine whose
    ``energy`` is that of the reconstructed motion conserves the envelopes' N instead): values
    (n,), name, unit and its round-off floor (in that unit)."""
    params = traj.params
    if engine.conserved == "N" and traj.envelopes is not None:
        from swingspring_mj.core._envelopes import invariants

        return invariants(traj.envelopes).N, "invariant N", "m^2", 1e-14 * params.l**2
    floor = ENERGY_FLOOR_IN_MGL * params.m * params.g * params.l
    return traj.energy, "energy", "J", floor


def drift_bound(traj: Trajectory, engine: Any) -> tuple[float, str]:
    """Largest error ``max |E - E0|`` of the conserved quantity (the energy, J; ``N`` in m^2 for
    the second-order modulation equations) that the trajectory's integrator can deliver, and
    why, from its settings:

    - MuJoCo's RK4 loses energy as ``|R(i w h)|^2 = 1 - (w h)^6 / 72`` per step on an
      oscillator of frequency ``w``, so ``(w h)^5 w t / 72`` relative after ``t`` (measured:
      1.55e-9 over 1000 s at the default step for the paper, formula 2.6e-9; the same ratio at
      4, 20 and 40 times the step, and at 10 and 30 times the paper's amplitude).
    - A symplectic splitting of order ``p`` keeps the energy error bounded (no drift) at
      ``O((w h)^p)``; measured 5e-12 (Blanes-Moan 6) and 0.023 (leapfrog at ``w h = 0.31``,
      a quarter of ``(w h)^2``).
    - An adaptive method drifts by ~``0.15-0.4 rtol`` per vertical period (DOP853, measured at
      rtol 1e-12, 1e-9, 1e-6): ``rtol`` per period.
    - The modulation equations conserve ``N``, the energy they report, exactly; their
      integrator keeps it to ``rtol`` per pendular period (measured 2e-12 over 500 periods at
      rtol 1e-13): ``rtol`` per pendular period. The same for ``N`` of the second-order
      equations (measured 5e-13). The closed form: 1e-9 (round-off, 1e-15),
      without the margin.

    Each law is multiplied by :data:`SAFETY`; ``w`` is the fastest linear frequency
    ``max(omega_Z, omega_R)``; to every bound is added the round-off floor
    (:data:`ENERGY_FLOOR_IN_MGL` ``m g l`` for the energy, ``1e-14 l^2`` for ``N``).
    """
    params, settings = traj.params, traj.settings
    values, _, _, floor = _conserved(traj, engine)
    w = max(params.omega_Z, params.omega_R)
    duration = float(traj.t[-1]) if traj.n else 0.0
    if engine.cost == "rk4":
        h = float(settings.get("dt", DEFAULT_DT))
        relative = SAFETY * (w * h) ** 5 * w * duration / 72.0
        why = f"RK4 at dt = {h:g} s loses ~(w dt)^5 w t / 72"
    elif settings.get("method") == "symplectic":
        from swingspring_mj.core._fast import SCHEMES

        h, scheme = float(settings["step"]), SCHEMES[settings["scheme"]]
        relative = SAFETY * (w * h) ** scheme.order
        why = f"the order-{scheme.order} splitting at step {h:g} s keeps ~(w h)^{scheme.order}"
    elif "rtol" in settings:
        period = params.period_Z if engine.drift_period == "Z" else params.period_R
        relative = SAFETY * float(settings["rtol"]) * max(1.0, duration / period)
        why = f"the adaptive integration at rtol = {settings['rtol']:g} drifts ~rtol per period"
    else:
        relative = 1e-9
        why = "the closed form is exact to round-off"
    return relative * abs(float(values[0])) + floor, why


# the samples are checked in blocks, so the temporaries stay small for long runs
_BLOCK = 1 << 20


def _closest_approach(traj: Trajectory, chords: bool) -> tuple[float, float]:
    """Smallest distance of the bob from the pivot (m) and when (s): over the samples, and with
    ``chords`` over the straight segments between them."""
    pivot = np.array([0.0, 0.0, traj.params.l])
    best, when = math.inf, 0.0
    for start in range(0, traj.n, _BLOCK):
        stop = min(traj.n, start + _BLOCK + 1)
        p = traj.pos[start:stop]
        rel = pivot - p
        dist = np.linalg.norm(rel, axis=1)
        u = np.zeros(len(p))
        if chords and len(p) > 1:
            d = np.diff(p, axis=0)
            dd = np.einsum("ij,ij->i", d, d)
            with np.errstate(divide="ignore", invalid="ignore"):
                u_seg = np.clip(np.einsum("ij,ij->i", rel[:-1], d) / dd, 0.0, 1.0)
            u_seg = np.where(dd > 0.0, u_seg, 0.0)
            dist[:-1] = np.minimum(dist[:-1], np.linalg.norm(rel[:-1] - u_seg[:, None] * d, axis=1))
            u[:-1] = u_seg
        k = int(np.argmin(dist))
        if dist[k] < best:
            best = float(dist[k])
            i = start + k
            when = float(traj.t[i])
            if i + 1 < traj.n:
                when += float(u[k]) * float(traj.t[i + 1] - traj.t[i])
    return best, when


def check_trajectory(traj: Trajectory, engine: Any) -> Trajectory:
    """Refuse a trajectory that is not a result: the bob passed within the pivot clearance,
    or the energy drifted beyond :func:`drift_bound`. Returns ``traj`` unchanged otherwise.

    The same rule for every engine; ``mujoco`` and ``exact`` also watch every step while they
    run, the others are checked here on the samples and the straight chords between them. The
    energy is not checked for a real spring (it may lose energy) nor for MuJoCo's first-order
    integrators (``Euler``, ``implicit``, ``implicitfast``: no error law to bound).
    """
    params = traj.params
    if not np.all(np.isfinite(traj.pos)) or not np.all(np.isfinite(traj.energy)):
        raise RunFailed(
            f"the {traj.engine} run produced non-finite values; the state is far outside the "
            "swinging spring's range: start from a smaller initial state",
            parameter="state",
        )
    closest, when = _closest_approach(traj, chords=not engine.watches_steps)
    if closest < pivot_clearance(params):
        raise through_pivot_error(
            when, params, f"the {traj.engine} run came within {closest:.3g} m of the pivot"
        )
    if (traj.settings or {}).get("spring_options") or (traj.settings or {}).get("losses"):
        # a real spring (coil, losses) or a model file with losses: its energy may fall, and
        # a coil's step is checked against its fastest mode by the run itself
        # (check_real_time_step)
        return traj
    if "integrator" in engine.options and (traj.settings or {}).get("integrator", "RK4") != "RK4":
        # MuJoCo's first-order integrators (Euler, implicit, implicitfast; studied in
        # analysis/study_integrators.py) follow no energy law like RK4's: they drift or damp by
        # 0.3 % to 77 % over 1000 s of the paper's motion at 0.25 to 10 ms (docs/integrators.txt),
        # so an energy bound would either pass anything or refuse the runs under study
        return traj
    bound, why = drift_bound(traj, engine)
    values, name, unit, _ = _conserved(traj, engine)
    drift = float(np.max(np.abs(values - values[0])))
    if drift > bound:
        q0 = abs(float(values[0]))
        relative = f" ({drift / q0:.3g} of its initial {q0:.6g} {unit})" if q0 else ""
        raise RunFailed(
            f"the {traj.engine} run is not a result: its {name} drifted by {drift:.3g} {unit}"
            f"{relative}, more than the {bound:.3g} {unit} its integrator delivers ({why}); "
            "the state is far outside the swinging spring's range or the step is too coarse: "
            "start from a smaller initial state or use a smaller time step",
            parameter="state",
        )
    return traj
