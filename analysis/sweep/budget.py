"""The cost of a sweep, estimated from its axes before any point is built, and its limits.

A grid of a few long axes multiplies into more points than fit in memory; building them (and
resolving each: the closed form, the checks) would hang before the first run. So the points
are *counted* from the axes first (:func:`count_axis_values` before an axis is materialised,
then the product of the axis lengths), and the work is estimated from the axis values alone:
integrator steps ``duration / dt`` per run of an integrating engine, samples
``duration / sample_dt`` per run of an engine that evaluates at the samples. The estimate of a
grid factorises over its axes (each point's steps are a product of one factor per axis), so it
costs one pass over each axis, not over the grid.

A sweep beyond :data:`MAX_RUNS` runs, :data:`MAX_STEPS` estimated steps or
:data:`MAX_CHUNK_BYTES` of samples held at once is refused unless ``allow_long``; beyond
:data:`MAX_POINTS` points (or :data:`MAX_AXIS_VALUES` values on one axis) it is refused even
then, since every resolved point is held in memory.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swingspring_mj._run_checks import MUJOCO_STEP_SECONDS, mujoco_step_seconds
from swingspring_mj.core._errors import InputError
from swingspring_mj.core._params import PAPER_PARAMS
from swingspring_mj.core._sampling import DEFAULT_DT, default_step_divisor

__all__ = [
    "MAX_AXIS_VALUES",
    "MAX_CHUNK_BYTES",
    "MAX_POINTS",
    "MAX_RUNS",
    "MAX_STEPS",
    "SweepEstimate",
    "check_budget",
    "count_points",
    "estimate",
]

MAX_RUNS = 20_000
"""Runs (points x engines) beyond which a sweep needs ``allow_long``."""

MAX_STEPS = 1e9
"""Estimated steps (all runs) beyond which a sweep needs ``allow_long``: about four hours of
one core at MuJoCo's ~15 us per RK4 step."""

MAX_CHUNK_BYTES = 2 * 1024**3
"""Samples of one chunk (its MuJoCo batch is held at once) beyond which ``allow_long`` is needed."""

MAX_POINTS = 1_000_000
"""Points beyond which a sweep is refused even with ``allow_long`` (each is held in memory,
~1.5 kB, and resolved before any run, ~2 ms each)."""

MAX_AXIS_VALUES = MAX_POINTS
"""Values of one axis beyond which it is refused before its values are made."""

STEP_SECONDS = MUJOCO_STEP_SECONDS
"""Wall time per step or sample used for the time estimate, s (MuJoCo's RK4 step on the
project's 2-core machine under load, the upper end; the other engines cost less)."""

BYTES_PER_SAMPLE = 15 * 8
"""Memory per kept sample, bytes (t, position, velocity, energy, angular momentum and three
complex envelopes, float64)."""

# engines that step an integrator (cost ~ duration / dt) and those that evaluate the solution
# at the samples (cost ~ duration / sample_dt)
SAMPLE_ENGINES = frozenset({"modulation", "modulation2", "closed-form"})


def segment_cost(segments: float, coil: str = "chain") -> float:
    """Per-step cost of a ``segments``-segment coil relative to the point mass, 1.

    The library's cost model (:func:`swingspring_mj._run_checks.mujoco_step_seconds`, fitted to
    the bare steps measured side by side) of the ``coil`` model: ``"chain"`` 9.9 at 16 segments,
    43 at 32; ``"tendons"`` 4.0 at 16, 7.2 at 32; 1 for one segment.
    """
    return mujoco_step_seconds(max(1, round(segments)), coil) / mujoco_step_seconds(1)


def coil_model(base: dict[str, Any], axes: dict[str, tuple[float, ...]]) -> str:
    """The coil model every segmented point of the sweep builds, or ``"chain"`` (the dearer)
    when some point may build it.

    A sweep's coil is ``auto`` (:func:`~swingspring_mj.core.real_spring.geometry.coil_kind`):
    the tendon coil without bending stiffness and with a point bob; so ``"tendons"`` when both
    are 0 in ``[base]`` and neither is an axis.
    """
    plain = all(
        key not in axes and float(base.get(key, 0.0)) == 0.0
        for key in ("bending_stiffness", "bob_radius")
    )
    return "tendons" if plain else "chain"


@dataclass(frozen=True)
class SweepEstimate:
    """The size and the estimated work of a sweep.

    Attributes
    ----------
    points, runs : int
        Points, and runs (points x engines).
    simulated_s : float
        Simulated time of all runs, s.
    steps : float
        Integrator steps (or samples, for the engines that evaluate at the samples) of all runs.
    chunk_bytes : float
        Largest memory of the samples of one chunk of one engine, bytes.
    """

    points: int
    runs: int
    simulated_s: float
    steps: float
    chunk_bytes: float

    @property
    def wall_s(self) -> float:
        """Estimated time on one core, s."""
        return self.steps * STEP_SECONDS

    def describe(self) -> str:
        engines = self.runs // max(self.points, 1)
        return (
            f"{self.points:,} points x {engines} engine{'s' if engines != 1 else ''} = "
            f"{self.runs:,} runs, {self.simulated_s:.3g} simulated s, ~{self.steps:.3g} steps "
            f"(about {_duration(self.wall_s)} of one core), up to {_bytes(self.chunk_bytes)} "
            "of samples per chunk"
        )


def _duration(seconds: float) -> str:
    for unit, size in (("years", 365.25 * 86400), ("days", 86400), ("h", 3600), ("min", 60)):
        if seconds >= size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.3g} s"


def _bytes(n: float) -> str:
    for unit, size in (("TiB", 1024**4), ("GiB", 1024**3), ("MiB", 1024**2), ("kiB", 1024)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.3g} B"


def count_points(axes_lengths: dict[str, int], mode: str) -> int:
    """Points of a sweep from its axis lengths: their product (grid) or the common length."""
    if not axes_lengths:
        return 1
    if mode == "list":
        return max(axes_lengths.values())
    return math.prod(axes_lengths.values())


def _reduce(
    axes: dict[str, tuple[float, ...]],
    values: dict[str, float],
    powers: dict[str, int],
    mode: str,
    n_points: int,
    how: str,
) -> float:
    """Sum (``how = "sum"``) or max over the points of the product of ``name ** power``.

    On a grid each point's product has one factor per axis, so the sum over the grid is the
    product of the sums over the axes (an axis not in ``powers`` counts its length), the max
    the product of the maxes; a list sweep is summed point by point.
    """
    reduce = np.sum if how == "sum" else np.max
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        if mode == "list" and axes:
            total = np.ones(n_points)
            for name, power in powers.items():
                given = axes[name] if name in axes else (values[name],) * n_points
                column = np.asarray(given, dtype=float)
                total = total * column**power
            return float(reduce(total))
        total = 1.0
        for name, power in powers.items():
            if name not in axes:
                total *= float(np.float64(values[name]) ** power)
        for name, vals in axes.items():
            total *= float(reduce(np.asarray(vals, dtype=float) ** powers.get(name, 0)))
        return total


#: The keys that make a point's spring (analysis/sweep/points.py ``_params``): MuJoCo's
#: default step follows its vertical period.
SPRING_KEYS = ("m", "l", "g", "k", "tuning")


def _default_step_factor(values: dict[str, Any], columns: dict[str, NDArray]) -> NDArray:
    """``n`` of MuJoCo's default step ``DEFAULT_DT / n`` (``core._sampling.default_time_step``:
    1 for the paper's spring and slower ones, more for a faster one) of the springs given by
    ``columns`` (the spring keys that vary, broadcast against each other) and ``values``."""

    def get(key: str, default: float) -> NDArray:
        return np.asarray(columns[key] if key in columns else values.get(key, default), float)

    m = get("m", PAPER_PARAMS.m)
    with np.errstate(all="ignore"):
        if "tuning" in columns or "tuning" in values:
            # k = m (2 tuning omega_R)^2: T_Z = T_R / (2 tuning), T_R = 2 pi sqrt(l / g)
            period_r = 2.0 * np.pi * np.sqrt(get("l", PAPER_PARAMS.l) / get("g", PAPER_PARAMS.g))
            period_z = period_r / (2.0 * get("tuning", 1.0))
        else:
            period_z = 2.0 * np.pi * np.sqrt(m / get("k", PAPER_PARAMS.k))
        n = default_step_divisor(period_z)
    # a value the point's own checks refuse (NaN, negative) counts as the paper's step here
    return np.where(np.isfinite(n) & (n >= 1.0), n, 1.0) * np.ones_like(m)


def _mujoco_default_steps(
    axes: dict[str, tuple[float, ...]],
    values: dict[str, Any],
    run: dict[str, int],
    mode: str,
    n_points: int,
) -> float:
    """MuJoCo's steps over the points at its default step, which follows each point's spring
    (``sum duration / (DEFAULT_DT / n)``): in a list the ``n`` of each point; on a grid the
    spring axes folded into one axis of their combinations' ``n`` (their product's length, so
    the counts stay), or, beyond :data:`MAX_POINTS` combinations, the largest ``n`` for every
    point (the period falls monotonically along each spring axis: the fastest spring is a
    corner of their box), an upper bound."""
    varying = [k for k in SPRING_KEYS if k in axes]
    powers = {**run, "dt": -1, "_step_factor": 1}
    if mode == "list" and axes:
        cols = {k: np.asarray(axes[k], float) for k in varying}
        factor = _default_step_factor(values, cols) * np.ones(n_points)
        return _reduce(
            {**axes, "_step_factor": tuple(factor)}, values, powers, mode, n_points, "sum"
        )
    if math.prod(len(axes[k]) for k in varying) > MAX_POINTS:
        corners = np.meshgrid(*([min(axes[k]), max(axes[k])] for k in varying), indexing="ij")
        top = _default_step_factor(values, dict(zip(varying, corners, strict=True)))
        bound = {**values, "_step_factor": float(np.max(top))}
        return _reduce(axes, bound, powers, mode, n_points, "sum")
    grids = np.meshgrid(*(np.asarray(axes[k], float) for k in varying), indexing="ij")
    factor = _default_step_factor(values, dict(zip(varying, grids, strict=True))).ravel()
    folded = {k: v for k, v in axes.items() if k not in varying}
    folded["_step_factor"] = tuple(factor)
    return _reduce(folded, values, powers, mode, n_points, "sum")


def estimate(
    engines: list[str],
    mode: str,
    chunk_size: int,
    base: dict[str, Any],
    axes: dict[str, tuple[float, ...]],
) -> SweepEstimate:
    """The size and work of a sweep from its axis values and fixed values (no point built)."""
    n_points = count_points({k: len(v) for k, v in axes.items()}, mode)
    values = {"scale": 1.0, **base}
    default_step = values.get("dt") is None and "dt" not in axes
    values["dt"] = values.get("dt") or DEFAULT_DT
    # the run length of a point: duration, or duration / scale ("inverse-scale")
    run = {"duration": 1, "scale": -1 if base.get("duration_scaling") == "inverse-scale" else 0}

    def over_points(how: str, **powers: int) -> float:
        return _reduce(axes, values, {**run, **powers}, mode, n_points, how)

    simulated = over_points("sum")
    steps_dt = over_points("sum", dt=-1)
    steps_sample = over_points("sum", sample_dt=-1)
    samples_max = over_points("max", sample_dt=-1)
    steps = sum(steps_sample if e in SAMPLE_ENGINES else steps_dt for e in engines)
    if "mujoco" in engines and _massive(base, axes):
        # the segmented coil costs more per step: count a mujoco step as segment_cost(n) steps
        coil = coil_model(base, axes)
        values["segments"] = segment_cost(base.get("segments", 16), coil)
        cost_axes = dict(axes)
        if "segments" in axes:
            cost_axes["segments"] = tuple(segment_cost(n, coil) for n in axes["segments"])
        powers = {**run, "dt": -1, "segments": 1}
        mujoco_steps = _reduce(cost_axes, values, powers, mode, n_points, "sum")
        steps += mujoco_steps - steps_dt
    elif "mujoco" in engines and default_step:
        # the point mass at MuJoCo's default step: DEFAULT_DT / n on springs faster than the
        # paper's (core._sampling.default_time_step)
        steps += _mujoco_default_steps(axes, values, run, mode, n_points) - steps_dt
    return SweepEstimate(
        points=n_points,
        runs=n_points * len(engines),
        simulated_s=simulated * len(engines),
        steps=steps,
        chunk_bytes=samples_max * BYTES_PER_SAMPLE * min(chunk_size, n_points),
    )


def _massive(base: dict[str, Any], axes: dict[str, tuple[float, ...]]) -> bool:
    """Whether some point has a massive (segmented) coil; every point is then counted at the
    coil's cost (an upper bound where ``spring_mass`` sweeps through 0)."""
    masses = axes.get("spring_mass", (base.get("spring_mass", 0.0),))
    return any(m != 0.0 for m in masses)


def check_budget(est: SweepEstimate, source: str, *, allow_long: bool = False) -> None:
    """Refuse a sweep beyond the limits, with the estimate in the message.

    Raises
    ------
    SwingSpringError
        Beyond :data:`MAX_POINTS` points always; beyond :data:`MAX_RUNS` runs,
        :data:`MAX_STEPS` steps or :data:`MAX_CHUNK_BYTES` per chunk unless ``allow_long``
        (``parameter="allow_long"``).
    """
    if est.points > MAX_POINTS:
        raise InputError(
            f"{source}: the sweep has {est.describe()}: more than the {MAX_POINTS:,} points "
            "a sweep can hold (every point is resolved and kept before the first run); use "
            "fewer or shorter axes, or split it into several sweeps",
            parameter="axes",
        )
    if allow_long:
        return
    over = []
    if est.runs > MAX_RUNS:
        over.append(f"{MAX_RUNS:,} runs")
    if est.steps > MAX_STEPS:
        over.append(f"{MAX_STEPS:.3g} steps (~{_duration(MAX_STEPS * STEP_SECONDS)})")
    if est.chunk_bytes > MAX_CHUNK_BYTES:
        over.append(f"{_bytes(MAX_CHUNK_BYTES)} of samples per chunk")
    if over:
        raise InputError(
            f"{source}: the sweep has {est.describe()}: more than the limit of "
            f"{' and '.join(over)}; use fewer points, shorter runs, a larger sample_dt or a "
            "smaller chunk_size, or allow a long sweep explicitly",
            parameter="allow_long",
        )
