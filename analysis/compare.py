"""Every engine from one initial state, measured by one yardstick and compared against MuJoCo.

:func:`compare_engines` runs the engines (``closed-form`` only at resonance; it is skipped with
the reason otherwise), measures each trajectory with
:func:`~swingspring_mj.measure._measure.measure_precession` (conic-fit azimuth for every engine) and
reports, per engine, the ``precession --json`` object of
:func:`~swingspring_mj.measure._measure.precession_report` plus its errors against the ``mujoco``
trajectory:

* **position error** ``|r_engine(t) - r_mujoco(t)|`` (m) at the common sample times (every
  engine samples at ``k * sample_dt``);
* **azimuth error** ``Theta_engine(t) - Theta_mujoco(t)`` (degrees): the two unwrapped conic-fit
  azimuth series (``PrecessionResult.azimuth_rad`` on ``azimuth_t``) linearly interpolated onto
  the trajectory sample times inside both series, with the two branches (azimuth is defined
  modulo 180 degrees) aligned at the first common time.

The summary numbers are the maximum and final position error and the maximum absolute azimuth
error; the time series go into the ``--plot`` figure. :func:`errors_vs_reference` is shared
with the sweeps (:mod:`swingspring_mj.analysis.sweep`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError, SwingSpringError
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._state import InitialState
from swingspring_mj.core._trajectory import Trajectory
from swingspring_mj.measure._precession import PrecessionResult

__all__ = [
    "PLOT_EXTENSIONS",
    "REFERENCE_ENGINE",
    "CompareResult",
    "EngineComparison",
    "ErrorSeries",
    "compare_engines",
    "comparison_figure",
    "error_series",
    "errors_vs_reference",
]

REFERENCE_ENGINE = "mujoco"
"""The engine every other one is compared against."""

PLOT_EXTENSIONS = (".png", ".pdf", ".svg")


# ----------------------------------------------------------------------------- errors
@dataclass(frozen=True, eq=False)
class ErrorSeries:
    """Errors of one trajectory against the reference, as functions of time.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times of the position error, s.
    position_m : ndarray, shape (n,)
        ``|r - r_ref|``, m.
    azimuth_t : ndarray, shape (k,)
        Times of the azimuth error, s (sample times inside both azimuth series); empty when
        either precession measurement is missing.
    azimuth_deg : ndarray, shape (k,)
        Azimuth minus reference azimuth, degrees (branches aligned at ``azimuth_t[0]``).
    """

    t: NDArray[np.float64]
    position_m: NDArray[np.float64]
    azimuth_t: NDArray[np.float64]
    azimuth_deg: NDArray[np.float64]

    def summary(self) -> dict[str, float | None]:
        """``max_position_error_m``, ``final_position_error_m``, ``max_azimuth_error_deg``."""
        az = float(np.max(np.abs(self.azimuth_deg))) if self.azimuth_deg.size else None
        return {
            "max_position_error_m": float(np.max(self.position_m)),
            "final_position_error_m": float(self.position_m[-1]),
            "max_azimuth_error_deg": az,
        }


def error_series(
    traj: Trajectory,
    ref: Trajectory,
    result: PrecessionResult | None = None,
    ref_result: PrecessionResult | None = None,
) -> ErrorSeries:
    """Position and azimuth error of ``traj`` against ``ref`` as functions of time.

    Parameters
    ----------
    traj, ref : Trajectory
        The trajectory and the reference, from the same initial state and sampling.
    result, ref_result : PrecessionResult, optional
        Their precession measurements (for the azimuth series); without both the azimuth
        error is empty.
    """
    if traj.n == ref.n and np.array_equal(traj.t, ref.t):
        t = ref.t
        d = traj.pos - ref.pos
    else:
        # different sampling: compare on the reference times inside both runs
        t = ref.t[ref.t <= traj.t[-1]]
        if t.size == 0:
            raise InputError(
                f"the {traj.engine} and {ref.engine} trajectories share no sample time"
            )
        d = np.column_stack([np.interp(t, traj.t, traj.pos[:, j]) for j in range(3)])
        d -= ref.pos[: t.size]
    position = np.sqrt(np.sum(d * d, axis=1))
    if result is None or ref_result is None:
        empty = np.empty(0)
        return ErrorSeries(t=t, position_m=position, azimuth_t=empty, azimuth_deg=empty)
    lo = max(result.azimuth_t[0], ref_result.azimuth_t[0])
    hi = min(result.azimuth_t[-1], ref_result.azimuth_t[-1])
    grid = ref.t[(ref.t >= lo) & (ref.t <= hi)]
    if grid.size == 0:
        empty = np.empty(0)
        return ErrorSeries(t=t, position_m=position, azimuth_t=empty, azimuth_deg=empty)
    az = np.interp(grid, result.azimuth_t, result.azimuth_rad)
    az_ref = np.interp(grid, ref_result.azimuth_t, ref_result.azimuth_rad)
    diff = az - az_ref
    # the azimuth is defined modulo pi: put both unwrapped series on the same branch
    diff -= math.pi * round(diff[0] / math.pi)
    return ErrorSeries(t=t, position_m=position, azimuth_t=grid, azimuth_deg=np.degrees(diff))


def errors_vs_reference(
    traj: Trajectory,
    ref: Trajectory,
    result: PrecessionResult | None = None,
    ref_result: PrecessionResult | None = None,
) -> dict[str, float | None]:
    """Summary errors of ``traj`` against ``ref`` (see :func:`error_series`).

    Returns
    -------
    dict
        ``max_position_error_m`` and ``final_position_error_m`` (m), ``max_azimuth_error_deg``
        (degrees; ``None`` without both precession measurements).
    """
    return error_series(traj, ref, result, ref_result).summary()


# ----------------------------------------------------------------------------- comparison
@dataclass(frozen=True, eq=False)
class EngineComparison:
    """One engine's part of a comparison.

    ``report`` is the ``precession --json`` object plus ``wall_time_s`` and the summary errors
    against the reference (``None`` when skipped or failed); ``skipped``/``error`` give the
    reason when the engine was not run or its run or measurement failed.
    """

    engine: str
    trajectory: Trajectory | None = None
    result: PrecessionResult | None = None
    report: dict[str, Any] | None = None
    errors: ErrorSeries | None = None
    skipped: str | None = None
    error: str | None = None

    def as_json(self) -> dict[str, Any]:
        if self.skipped is not None:
            return {"engine": self.engine, "skipped": self.skipped}
        if self.report is None:
            return {"engine": self.engine, "error": self.error}
        return self.report


@dataclass(frozen=True, eq=False)
class CompareResult:
    """The comparison: one :class:`EngineComparison` per engine, in the order run."""

    engines: dict[str, EngineComparison] = field(default_factory=dict)
    reference: str = REFERENCE_ENGINE

    def as_json(self) -> dict[str, Any]:
        """One object keyed by engine name (the ``compare --json`` output)."""
        return {name: c.as_json() for name, c in self.engines.items()}


def _closed_form_skip_reason(params: SpringParams) -> str | None:
    from swingspring_mj.theory._closed_form_engine import RESONANCE_RTOL

    if params.is_resonant(RESONANCE_RTOL):
        return None
    return (
        f"not resonant: the closed form needs omega_Z / (2 omega_R) = 1 to within "
        f"{RESONANCE_RTOL:g}, here {params.tuning:.9g} (the modulation engine carries the detuning)"
    )


def _equivalent_point_mass(params: SpringParams, options: Any) -> SpringParams:
    """The point mass at the real spring's length with its own small-oscillation frequencies."""
    from swingspring_mj.core._tune import small_oscillations
    from swingspring_mj.measure._measure import swing_length

    modes = small_oscillations(params, options)
    return params.with_frequencies(
        modes.swing_rad_s, modes.bounce_rad_s, length=swing_length(params, options)
    )


def _spring_of(
    engine: str, params: SpringParams, point_mass: SpringParams
) -> tuple[SpringParams, bool]:
    """The spring ``engine`` runs (the real one's parameters if it takes a real spring, else the
    equivalent point mass) and whether it is the real spring."""
    from swingspring_mj._engines import ENGINE_INFO

    real = ENGINE_INFO[engine].real_spring
    return (params if real else point_mass), real


def _settings_of(engine: str, settings: dict[str, Any]) -> dict[str, Any]:
    """The run settings of ``engine``: a time step only for an engine that has one (the
    approximations solve their equations without one)."""
    from swingspring_mj._engines import ENGINE_INFO

    if ENGINE_INFO[engine].time_step is None:
        return {**settings, "dt": None}
    return settings


def compare_engines(
    state: InitialState,
    params: SpringParams,
    *,
    duration: float,
    sample_dt: float = 0.05,
    dt: float | None = None,
    engines: tuple[str, ...] | None = None,
    allow_long: bool = False,
    options: Any = None,
    model_file: Any = None,
) -> CompareResult:
    """Run ``engines`` (default all) from ``state`` and compare each with ``mujoco``.

    Parameters
    ----------
    state, params
        Initial state (paper coordinates) and parameters.
    duration, sample_dt : float
        Run length and sampling interval, s (the same for every engine).
    dt : float, optional
        MuJoCo's RK4 step, s (caps the adaptive step of ``exact``/``cubic``); the engines
        without a time step (the approximations) run without it.
    engines : tuple of str, optional
        Engines to run, default :data:`~swingspring_mj.ENGINES`. ``closed-form`` off resonance
        is skipped with the reason.
    allow_long : bool
        Run even beyond the budget of :func:`~swingspring_mj.check_run`.
    options : SpringOptions, optional
        A real spring (massive coil, finite bob, losses) for the ``mujoco`` run. The other
        engines model the paper's point mass only: they run its *equivalent point mass*, the
        bob on a massless spring at the real spring's length ``l`` with its own swing and bounce
        frequencies (:meth:`SpringParams.with_frequencies` of the linearised MuJoCo model,
        effective gravity ``omega_R^2 l``; the point mass of
        the same ``params`` would be detuned by the coil), so their errors against ``mujoco``
        are what the coil, the bob's size and the losses do beyond setting the frequencies.
        The ``mujoco`` report gets the key ``spring_options``, every other engine's
        ``spring_model`` (:data:`~swingspring_mj.measure._measure.EQUIVALENT_POINT_MASS`).
    model_file : ModelFile, optional
        An MJCF file (:func:`~swingspring_mj.core._model_file.load_model_file`; ``params`` are
        then its own and ``options`` None): ``mujoco`` runs the file itself (its losses as they
        are), the other engines its equivalent point mass
        (:meth:`~swingspring_mj.core._model_file.ModelFile.equivalent_point_mass`, without
        losses). The ``mujoco`` report gets the key ``model_file`` (the path).

    Returns
    -------
    CompareResult
        An engine whose run or measurement fails is recorded with its ``error``; if no engine
        could be measured the first error is raised.

    Raises
    ------
    SwingSpringError
        For bad input (validated before any run), or when no engine could be measured.
    """
    from swingspring_mj._engines import ENGINE_INFO, ENGINES, check_run, simulate
    from swingspring_mj.measure._measure import (
        EQUIVALENT_POINT_MASS,
        measure_precession,
        precession_report,
    )
    from swingspring_mj.measure._precession import check_sampling_interval

    names = tuple(ENGINES) if engines is None else tuple(dict.fromkeys(engines))
    unknown = [e for e in names if e not in ENGINES]
    if unknown or not names:
        raise InputError(
            f"unknown engine(s) {', '.join(map(repr, unknown)) or '(none given)'}; choose from "
            f"{', '.join(ENGINES)}"
        )
    real_spring = options is not None and not options.is_point_mass
    if model_file is not None:
        if real_spring:
            raise InputError("a model file holds its own spring: give no options with it")
        params, real_spring = model_file.params, model_file.is_real or model_file.lossy
        point_mass = model_file.equivalent_point_mass()
        mujoco_extra = {"model_file": model_file}
    else:
        point_mass = _equivalent_point_mass(params, options) if real_spring else params
        mujoco_extra = {"options": options} if real_spring else {}
    # validate everything, for every engine, before the first (long) run
    settings = {"duration": duration, "sample_dt": sample_dt, "dt": dt, "allow_long": allow_long}
    for name in names:
        spring, real = _spring_of(name, params, point_mass)
        check_run(
            name, state, spring, **_settings_of(name, settings), **(mujoco_extra if real else {})
        )
    if not real_spring:  # every run swings at omega_R: a sampling the measurement refuses
        check_sampling_interval(sample_dt, point_mass.omega_R)

    out: dict[str, EngineComparison] = {}
    runs: dict[str, tuple[Trajectory, PrecessionResult | None, dict[str, Any] | None]] = {}
    first_error: SwingSpringError | None = None
    for name in names:
        if name == "closed-form":
            reason = _closed_form_skip_reason(point_mass)
            if reason is not None:
                out[name] = EngineComparison(name, skipped=reason)
                continue
        start = time.perf_counter()
        try:
            spring, real = _spring_of(name, params, point_mass)
            extra = mujoco_extra if real else {}
            traj = simulate(name, state, spring, **_settings_of(name, settings), **extra)
        except SwingSpringError as exc:
            first_error = first_error or exc
            out[name] = EngineComparison(name, error=f"run failed: {exc}")
            continue
        try:
            result = measure_precession(traj)
            report = precession_report(traj, result)
        except SwingSpringError as exc:
            first_error = first_error or exc
            runs[name] = (traj, None, None)
            out[name] = EngineComparison(name, trajectory=traj, error=f"measurement failed: {exc}")
            continue
        report["wall_time_s"] = time.perf_counter() - start
        if model_file is not None and ENGINE_INFO[name].real_spring:
            report["model_file"] = str(model_file.path)
        elif model_file is not None and real_spring:
            report["spring_model"] = (
                EQUIVALENT_POINT_MASS if model_file.is_real else "the file's point mass, no losses"
            )
        elif real_spring:
            if ENGINE_INFO[name].real_spring:
                report["spring_options"] = options.as_dict()
            else:
                report["spring_model"] = EQUIVALENT_POINT_MASS
        runs[name] = (traj, result, report)

    if first_error is not None and all(r[2] is None for r in runs.values()):
        # nothing measured at all (e.g. every run too short): bad input, say how to fix it
        raise first_error
    ref = runs.get(REFERENCE_ENGINE)
    for name, (traj, result, report) in runs.items():
        errors = None
        if ref is not None:
            errors = error_series(traj, ref[0], result, ref[1])
            if report is not None:
                report.update(errors.summary())
        if report is not None:
            out[name] = EngineComparison(
                name, trajectory=traj, result=result, report=report, errors=errors
            )
        else:
            out[name] = EngineComparison(
                name, trajectory=traj, errors=errors, error=out[name].error
            )
    order = {n: i for i, n in enumerate(names)}
    return CompareResult(engines=dict(sorted(out.items(), key=lambda kv: order[kv[0]])))


# ----------------------------------------------------------------------------- figure
def comparison_figure(comparison: CompareResult):
    """A matplotlib :class:`~matplotlib.figure.Figure` (no pyplot) of the comparison.

    Three panels against time: the conic-fit azimuth of every engine (degrees), the position
    error against ``mujoco`` (m, log scale) and the azimuth error against ``mujoco`` (degrees).
    """
    from matplotlib.figure import Figure

    from swingspring_mj._engines import ENGINES

    fig = Figure(figsize=(8.0, 9.0), layout="constrained")
    ax_az, ax_dr, ax_daz = fig.subplots(3, 1, sharex=True)
    ref = comparison.reference
    for name, c in comparison.engines.items():
        # one colour per engine in every panel (and every comparison, whichever engines ran);
        # closed-form retraces modulation: dashed, so both stay visible
        colour = f"C{ENGINES.index(name) % 10}" if name in ENGINES else None
        style = {
            "lw": 1.0,
            "label": name,
            "color": colour,
            "ls": "--" if name == "closed-form" else "-",
        }
        if c.result is not None:
            ax_az.plot(c.result.azimuth_t, np.degrees(c.result.azimuth_rad), **style)
        if c.errors is not None and name != ref:
            pos = np.where(c.errors.position_m > 0, c.errors.position_m, np.nan)
            ax_dr.semilogy(c.errors.t, pos, **style)
            if c.errors.azimuth_deg.size:
                ax_daz.plot(c.errors.azimuth_t, c.errors.azimuth_deg, **style)
    ax_az.set_ylabel("azimuth of the swing plane (deg)")
    ax_az.set_title("conic-fit azimuth, unwrapped modulo 180 deg")
    ax_dr.set_ylabel(f"|r - r_{ref}| (m)")
    ax_daz.set_ylabel(f"azimuth - azimuth_{ref} (deg)")
    ax_daz.set_xlabel("t (s)")
    for ax in (ax_az, ax_dr, ax_daz):
        ax.grid(True, alpha=0.3)
    # one legend for the three panels, above them: it covers no curve
    handles, labels = ax_az.get_legend_handles_labels()
    seen = set(labels)
    for ax in (ax_dr, ax_daz):
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in seen:
                handles.append(h)
                labels.append(lab)
                seen.add(lab)
    if handles:
        fig.legend(handles, labels, loc="outside upper center", ncols=min(len(labels), 6))
    if ref not in comparison.engines or comparison.engines[ref].trajectory is None:
        for ax in (ax_dr, ax_daz):
            ax.text(0.5, 0.5, f"no {ref} run to compare with", ha="center", transform=ax.transAxes)
    return fig


def write_figure(fig, path: str | Path, *, force: bool = False) -> Path:
    """Save ``fig`` atomically to ``path`` (.png, .pdf or .svg)."""
    from swingspring_mj.core._io import atomic_output, check_output_path

    path = check_output_path(path, force=force, extensions=PLOT_EXTENSIONS)
    with atomic_output(path, "wb") as fh:
        fig.savefig(fh, format=path.suffix.lower().lstrip("."), dpi=120)
    return path
