"""One chunk: every engine on a few points, measured; the task every executor runs.

:func:`run_points` is the runner itself ("points x engines -> runs"): ``mujoco`` runs its
points batched through :func:`~swingspring_mj.core._mujoco_engine.simulate_mujoco` (one
``rollout`` per parameter set), the ODE engines run point by point, and every run is measured by
:func:`~swingspring_mj.measure._measure.measure_precession` with its conservation ratios and, when
``mujoco`` is among the engines, its errors against the ``mujoco`` run of the same point.
:func:`run_chunk` turns the runs of one chunk into plain records (the chunk file); the studies
use :func:`run_points` directly.
"""

from __future__ import annotations

import math
import os
import time
import warnings
from dataclasses import dataclass, field
from typing import Any

from swingspring_mj.core._errors import InputError, RunFailed, SwingSpringError
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._state import InitialState

__all__ = ["RUN_VARIABLES", "Run", "run_chunk", "run_points"]

# (name, units, long name); integers (cycles, bridged) use -1 for "not measured"
RUN_VARIABLES: tuple[tuple[str, str, str], ...] = (
    ("modulation_period_s", "s", "measured modulation period (mean spacing of the plateaus)"),
    ("precession_per_cycle_deg", "degree", "mean precession of the swing plane per cycle"),
    ("precession_step_std_deg", "degree", "sample standard deviation of the per-cycle steps"),
    ("cycles", "1", "complete modulation cycles measured (-1: not measured)"),
    ("azimuth_total_deg", "degree", "azimuth change between the first and the last plateau"),
    ("azimuth_series_change_deg", "degree", "azimuth change over the whole run"),
    ("degenerate_triples_bridged", "1", "degenerate conic-fit triples bridged (-1: n/a)"),
    ("energy_ratio", "1", "final / initial energy (the engine's energy_kind)"),
    ("energy_max_rel_drift", "1", "max |E(t) - E(0)| / |E(0)| over the run"),
    ("angular_momentum_ratio", "1", "final / initial vertical angular momentum"),
    ("H_ratio", "1", "final / initial H (detuning-corrected); envelope engines only"),
    ("J_ratio", "1", "final / initial J; envelope engines only"),
    ("N_ratio", "1", "final / initial N; envelope engines only"),
    ("max_position_error_m", "m", "max |r(t) - r_mujoco(t)| over the run"),
    ("final_position_error_m", "m", "|r - r_mujoco| at the last sample"),
    ("max_azimuth_error_deg", "degree", "max |azimuth - azimuth_mujoco| (conic fit)"),
)
INT_VARIABLES = {"cycles", "degenerate_triples_bridged"}
_CONSERVATION = (
    "energy_ratio",
    "energy_max_rel_drift",
    "angular_momentum_ratio",
    "H_ratio",
    "J_ratio",
    "N_ratio",
)


@dataclass(eq=False)
class Run:
    """One engine on one point: what :func:`run_points` returns.

    ``trajectory`` is None when the run failed; ``result`` (the
    :class:`~swingspring_mj.measure.PrecessionResult`) is None when the run or its measurement
    failed; ``status`` is ``"ok"`` or the reason; ``caught`` the warnings the run raised (their
    categories kept); ``values`` the numbers of :data:`RUN_VARIABLES` (NaN or -1 where not
    available).
    """

    point: int
    engine: str
    trajectory: Any
    result: Any
    status: str
    caught: list[warnings.WarningMessage] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    values: dict[str, float] = field(default_factory=dict)

    def record(self) -> dict[str, Any]:
        """The chunk file's record of this run (plain data)."""
        return {
            "point": self.point,
            "engine": self.engine,
            "status": self.status,
            "warning": "; ".join(dict.fromkeys(self.notes)),
            "values": self.values,
        }


def nan_values() -> dict[str, float]:
    """Every run variable "not available": NaN, or -1 for the integers."""
    return {name: (-1 if name in INT_VARIABLES else math.nan) for name, _, _ in RUN_VARIABLES}


def num(value: Any) -> float:
    """``value`` as a float, NaN for None."""
    return math.nan if value is None else float(value)


def _measure(traj, *, theory_notes: bool = True) -> tuple[dict[str, float], Any, str]:
    """Measured numbers of one trajectory, its PrecessionResult (or None) and the status.

    The numbers are the result's own (the fields :func:`precession_report` copies), without
    the rest of the report: its theory, decay and branches are not part of a sweep's record
    and cost ~15 ms per run. ``theory_notes``: issue the warnings the report's theory line
    issues (its domain warnings, part of the run's ``warning``), as the report did; False for
    the reference run, whose measurement warnings :func:`run_points` drops.
    """
    from swingspring_mj.measure._measure import conservation_ratios, measure_precession

    values = nan_values()
    ratios = conservation_ratios(traj)
    values.update({k: ratios[k] for k in _CONSERVATION})
    try:
        result = measure_precession(traj)
    except SwingSpringError as exc:
        return values, None, f"measurement failed: {exc}"
    if theory_notes:
        _issue_theory_warnings(traj)
    values.update(
        modulation_period_s=num(result.modulation_period_s),
        precession_per_cycle_deg=num(result.precession_per_cycle_deg),
        precession_step_std_deg=num(result.step_std_deg),
        cycles=int(result.n_cycles),
        azimuth_total_deg=num(result.total_change_deg),
        azimuth_series_change_deg=num(result.series_change_deg),
        degenerate_triples_bridged=int(result.n_bridged),
    )
    return values, result, "ok"


def _issue_theory_warnings(traj) -> None:
    """Issue again the warnings of the theory beside ``traj``
    (:func:`~swingspring_mj.measure._measure.theory_prediction`), computed once per initial
    state and spring (every engine of a point shares them)."""
    from swingspring_mj.measure._measure import theory_params

    params = theory_params(traj)
    key = (
        tuple(traj.initial_state.pos),
        tuple(traj.initial_state.vel),
        tuple(params.as_dict().items()),
    )
    for category, message in _theory_warnings(key, traj):
        warnings.warn(message, category, stacklevel=2)


_THEORY_WARNINGS: dict[tuple, tuple[tuple[type[Warning], str], ...]] = {}
"""The theory's warnings per (initial state, spring) key, for the life of the process."""


def _theory_warnings(key: tuple, traj) -> tuple[tuple[type[Warning], str], ...]:
    from swingspring_mj.measure._measure import theory_prediction

    found = _THEORY_WARNINGS.get(key)
    if found is None:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            theory_prediction(traj)
        found = tuple((w.category, str(w.message)) for w in caught)
        if len(_THEORY_WARNINGS) > 64:  # a sweep's points come a few at a time: keep it small
            _THEORY_WARNINGS.clear()
        _THEORY_WARNINGS[key] = found
    return found


def _run_mujoco(points: list[dict[str, Any]], nthread: int | None) -> dict[int, Any]:
    """MuJoCo trajectories (or the SwingSpringError) of ``points``, batched per parameter set,
    run length, sampling, time step, real-spring options and integrator."""
    from swingspring_mj.core._mujoco_engine import DEFAULT_INTEGRATOR, simulate_mujoco
    from swingspring_mj.core._spring_options import SpringOptions

    groups: dict[tuple, list[dict[str, Any]]] = {}
    for p in points:
        options = p.get("options")
        options_key = None if options is None else tuple(sorted(options.items()))
        integrator = p.get("integrator") or DEFAULT_INTEGRATOR
        key = (
            tuple(p["params"].values()),
            p["duration"],
            p["sample_dt"],
            p["dt"],
            options_key,
            integrator,
        )
        groups.setdefault(key, []).append(p)
    out: dict[int, Any] = {}
    for group in groups.values():
        first = group[0]
        params = SpringParams(**first["params"])
        kw = {
            "duration": first["duration"],
            "sample_dt": first["sample_dt"],
            "dt": first["dt"],  # None: the model's default (a segmented coil's own)
            "nthread": nthread,
            "integrator": first.get("integrator") or DEFAULT_INTEGRATOR,
        }
        if first.get("options") is not None:  # a real spring: one batch per identical options
            kw["options"] = SpringOptions(**first["options"])
        states = [InitialState.from_array(p["ic"]) for p in group]
        try:
            trajs = simulate_mujoco(states, params, **kw)
            out.update({p["index"]: tr for p, tr in zip(group, trajs, strict=True)})
        except SwingSpringError:
            # one bad state fails the batch: rerun one by one to find it (each state's
            # trajectory does not depend on its batch, so the numbers are the same)
            for p, s in zip(group, states, strict=True):
                try:
                    out[p["index"]] = simulate_mujoco(s, params, **kw)
                except SwingSpringError as exc:
                    out[p["index"]] = exc
    # the result check every engine gets through simulate(): an energy error beyond what RK4
    # delivers, or a pass through the pivot, is a failed run (its status says why), not data
    from swingspring_mj._engines import check_result

    for index, traj in list(out.items()):
        if not isinstance(traj, Exception):
            try:
                check_result(traj)
            except SwingSpringError as exc:
                out[index] = exc
    return out


def _simulate(engine: str, p: dict[str, Any]):
    """One ODE engine's trajectory of point ``p``, or the error that stopped it.

    At a real-spring point (non-default options) the engine, which models the point mass only,
    does not run: the error is :func:`check_engine_options`' refusal (a failed run); nor at a
    point that sets MuJoCo's integrator (not RK4), which the engine does not use.
    """
    from swingspring_mj._engines import ENGINE_INFO, check_engine_options, simulate
    from swingspring_mj.core.real_spring.options import SpringOptions

    info = ENGINE_INFO[engine]
    try:
        integrator = p.get("integrator") or "RK4"
        if integrator != "RK4" and "integrator" not in info.options:
            raise InputError(
                f"the {engine} engine integrates its own equations, not MuJoCo's model: the "
                f"integrator {integrator!r} applies to the mujoco engine only",
                parameter="integrator",
            )
        if p.get("options") is not None:
            check_engine_options(engine, SpringOptions(**p["options"]))
        return simulate(
            engine,
            InitialState.from_array(p["ic"]),
            SpringParams(**p["params"]),
            duration=p["duration"],
            sample_dt=p["sample_dt"],
            # a sweep's dt is the step of the engines that have one (sweeps/README.md)
            dt=p["dt"] if info.time_step else None,
        )
    except SwingSpringError as exc:
        return exc
    except Exception as exc:  # a bug must not lose the sweep: record it
        return RunFailed(f"{type(exc).__name__}: {exc}")


def _engine_run(engine: str, p: dict[str, Any], traj, ref, ref_measured) -> Run:
    """The run of ``engine`` on ``p`` from its trajectory (or error), measured."""
    from swingspring_mj.analysis.compare import REFERENCE_ENGINE, errors_vs_reference

    if isinstance(traj, Exception):
        return Run(p["index"], engine, None, None, f"run failed: {traj}", values=nan_values())
    if engine == REFERENCE_ENGINE:
        values, result, status = ref_measured
        values = dict(values)
    else:
        values, result, status = _measure(traj)
    if ref_measured is not None:
        errors = errors_vs_reference(traj, ref, result, ref_measured[1])
        values.update({k: num(x) for k, x in errors.items()})
    return Run(p["index"], engine, traj, result, status, values=values)


def run_points(
    points: list[dict[str, Any]],
    engines: list[str],
    *,
    nthread: int | None = 1,
    timing: dict[str, float] | None = None,
) -> list[Run]:
    """Every engine on every point (point-major order), measured.

    ``points`` are :attr:`SweepSpec.points` entries (``index``, ``params``, ``ic``,
    ``duration``, ``sample_dt``, ``dt``, and if given ``options`` and ``integrator`` are used);
    ``nthread`` the MuJoCo threads of a batch (1 in a chunk: the parallelism is across chunks;
    None: all cores). ``timing``, if given, receives ``simulate_cpu_s``: the CPU (s) of the
    simulations alone, the points' own cost against which the sweep's overhead is measured
    (``benchmarks/bench_floors.py``).
    """
    from swingspring_mj.analysis.compare import REFERENCE_ENGINE

    runs = []
    sim_cpu = 0.0
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        c0 = time.process_time()
        mujoco_runs = _run_mujoco(points, nthread) if REFERENCE_ENGINE in engines else {}
        sim_cpu += time.process_time() - c0
        mujoco_caught = list(caught)
        caught.clear()
        for p in points:
            ref = mujoco_runs.get(p["index"])
            ref_measured = None
            if ref is not None and not isinstance(ref, Exception):
                ref_measured = _measure(ref, theory_notes=False)
            for engine in engines:
                caught.clear()  # (this drops the warnings of measuring the reference)
                c0 = time.process_time()
                traj = ref if engine == REFERENCE_ENGINE else _simulate(engine, p)
                sim_cpu += time.process_time() - c0
                run = _engine_run(engine, p, traj, ref, ref_measured)
                run.caught = (mujoco_caught if engine == REFERENCE_ENGINE else []) + list(caught)
                run.notes = [str(w.message) for w in run.caught]
                runs.append(run)
    if timing is not None:
        timing["simulate_cpu_s"] = sim_cpu
    return runs


def run_chunk(payload: dict[str, Any]) -> dict[str, Any]:
    """Run every engine on the points of one chunk; returns the chunk's records.

    Parameters
    ----------
    payload : dict
        ``chunk`` (its number), ``engines`` and ``points`` (resolved points of a
        :class:`SweepSpec`). Plain data, so any executor can ship it.

    Returns
    -------
    dict
        ``chunk``; ``records``: one dict per (point, engine) with ``point``, ``engine``,
        ``status`` (``"ok"`` or the reason), ``warning`` and ``values`` (see
        :data:`RUN_VARIABLES`; NaN or -1 where not available); ``versions`` of the software
        that ran it; ``timing`` (``wall_s``, ``cpu_s``, ``worker``; not part of the result).
    """
    import socket

    from swingspring_mj.core._io import software_versions
    from swingspring_mj.core._mujoco_gl import prepare_mujoco_import

    prepare_mujoco_import()  # a worker computes whatever MUJOCO_GL it inherited
    wall0, cpu0 = time.perf_counter(), time.process_time()
    sim: dict[str, float] = {}
    runs = run_points(payload["points"], list(payload["engines"]), timing=sim)
    records = [run.record() for run in runs]
    # timing is kept in the chunk file for throughput studies; it is not part of the result
    timing = {
        "wall_s": time.perf_counter() - wall0,
        "cpu_s": time.process_time() - cpu0,
        "simulate_cpu_s": sim["simulate_cpu_s"],
        "worker": f"{socket.gethostname()}:{os.getpid()}",
    }
    return {
        "chunk": payload["chunk"],
        "records": records,
        "versions": software_versions(),
        "timing": timing,
    }
