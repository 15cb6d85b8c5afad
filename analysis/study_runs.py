"""The runs of the studies: ``(state, spring, duration)`` jobs on one engine, measured.

The studies run on the sweep's runner (:func:`~swingspring_mj.analysis.sweep.chunk.run_points`:
MuJoCo batched per parameter set and run length, the ODE engines one by one, every run measured
by :func:`~swingspring_mj.measure_precession`); this module turns the jobs into sweep points and
the runs into :class:`Measurement` by the studies' rules, and caches the results per process
(the paper's case is shared by the studies and the precession map).

Studies whose runs differ in more than the initial state (a time step, an integrator, a coil
per run: :mod:`.study_integrators`, :mod:`.study_spring_mass`) cannot share a MuJoCo batch, so
:func:`run_records` runs them as the sweep runs its chunks - one chunk per point, on the
sweep's local executor (a process pool, :func:`~swingspring_mj.analysis.sweep.executors.
local_executor`) - and returns the chunk records (the numbers of
:data:`~swingspring_mj.analysis.sweep.chunk.RUN_VARIABLES`); :func:`point` builds their points.

The studies' rules are the measurement's: a run is recorded as failed (``error`` set, NaN
numbers) when it or its measurement fails - which includes maxima closer than
:data:`~swingspring_mj.measure._precession.MIN_CYCLE_IN_PERIODS` pendular periods (the fast
ripple of a nearly unmodulated motion or a detuned spring's beat, not a modulation cycle) - or
when its steps scatter (:func:`~swingspring_mj.measure._measure.irregularity`).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

import swingspring_mj as ss
from swingspring_mj.analysis.sweep.chunk import Run, run_points
from swingspring_mj.core._errors import InputError, SwingSpringError
from swingspring_mj.core._sampling import DEFAULT_SAMPLE_DT, Sampling
from swingspring_mj.measure._measure import IrregularPrecessionWarning, irregularity
from swingspring_mj.measure._precession import RUN_CYCLES

if TYPE_CHECKING:
    from swingspring_mj.core._spring_options import SpringOptions

__all__ = [
    "CYCLES",
    "Job",
    "Measurement",
    "StudyRun",
    "Table",
    "check_cycles",
    "clear_cache",
    "closed_form_columns",
    "measure",
    "point",
    "run_jobs",
    "run_mujoco_batch",
    "run_records",
    "sample_dt_for",
    "workers_arg",
]

CYCLES = 2.7
"""Run length in closed-form modulation periods: two complete steps plus the plateau windows."""

Job = tuple[ss.InitialState, ss.SpringParams, float]
"""One run of a study: initial state, spring and duration (s)."""

_LONG_RUN_S = 5000.0
_CACHE: dict[tuple, StudyRun] = {}
_CACHE_MAX = 512


@dataclass(frozen=True)
class Measurement:
    """The precession of one run (NaN and ``error`` set when it could not be measured).

    ``step_deg`` and ``step_std_deg`` in degrees (signed plateau differences, mean and spread),
    ``period_s`` the measured modulation cycle (s), ``duration_s`` the run length (s).
    """

    step_deg: float = math.nan
    step_std_deg: float = math.nan
    period_s: float = math.nan
    n_cycles: int = 0
    duration_s: float = math.nan
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


@dataclass(frozen=True)
class StudyRun:
    """One job's outcome: its :class:`Measurement`, whether the engine warned that the
    amplitude is outside the small-amplitude theory, and ``c_ratio`` = min/max of ``|c|``
    over the run (1: unmodulated; NaN without envelopes)."""

    measurement: Measurement
    small_amplitude: bool = False
    c_ratio: float = math.nan


def check_cycles(cycles: float) -> float:
    """``cycles`` (closed-form periods per run) if a step can be measured in that many."""
    if not cycles >= RUN_CYCLES:
        raise InputError(
            f"cycles = {cycles:g}: at least {RUN_CYCLES:g} periods are needed",
            parameter="cycles",
        )
    return cycles


def closed_form_columns(
    states: Sequence[ss.InitialState], params: ss.SpringParams
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The closed form at every state: Lynch's Theta per period (deg), the modulation period (s)
    and ``N`` (m^2), each of shape (len(states),). Raises off resonance."""
    step, period, n = (np.empty(len(states)) for _ in range(3))
    for i, st in enumerate(states):
        sol = ss.theory.closed_form_solution(st, params)
        step[i], period[i], n[i] = math.degrees(sol.precession_per_period), sol.period_s, sol.N
    return step, period, n


def sample_dt_for(duration: float) -> float:
    """Output interval for a run of ``duration`` s: 0.05 s, or 0.1 s beyond 5000 s.

    The measured step is insensitive to the interval (``swingspring_mj.measure._precession``
    table); the coarser one keeps the very long small-amplitude runs at < 1 M samples.
    """
    return DEFAULT_SAMPLE_DT if duration <= _LONG_RUN_S else 2.0 * DEFAULT_SAMPLE_DT


def _by_the_rules(traj: ss.Trajectory, result: Any) -> Measurement:
    """The measurement of ``traj`` from its precession ``result``, by the studies' rules."""
    irregular = irregularity(result, traj.engine)
    if irregular is not None:
        return Measurement(duration_s=traj.duration, error=irregular)
    return Measurement(
        step_deg=float(result.precession_per_cycle_deg),
        step_std_deg=float(result.step_std_deg),
        period_s=float(result.modulation_period_s),
        n_cycles=int(result.n_cycles),
        duration_s=traj.duration,
    )


def _truncate(traj: ss.Trajectory, duration: float) -> ss.Trajectory:
    n = Sampling.make(duration, float(traj.t[1] - traj.t[0])).n
    if n >= traj.n:
        return traj
    cut = {
        name: getattr(traj, name)[:n] for name in ("t", "pos", "vel", "energy", "angular_momentum")
    }
    if traj.envelopes is not None:
        cut["envelopes"] = traj.envelopes[:n]
    return dataclasses.replace(traj, **cut)


def measure(traj: ss.Trajectory, duration: float | None = None) -> Measurement:
    """Measure ``traj`` (cut to ``duration`` s if given) by the studies' rules.

    Failures (too short, unmodulated, a cycle too short, steps that scatter) are returned with
    ``error`` set rather than raised.
    """
    if duration is not None:
        traj = _truncate(traj, duration)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IrregularPrecessionWarning)  # a rule of its own
            result = ss.measure_precession(traj)
    except SwingSpringError as exc:
        return Measurement(duration_s=traj.duration, error=str(exc))
    return _by_the_rules(traj, result)


def _study_run(run: Run, duration: float) -> StudyRun:
    """A runner's :class:`~swingspring_mj.analysis.sweep.chunk.Run` as a :class:`StudyRun`."""
    traj = run.trajectory
    warned = any(issubclass(w.category, ss.SmallAmplitudeWarning) for w in run.caught)
    if traj is None:
        return StudyRun(Measurement(duration_s=duration, error=run.status), warned)
    c_ratio = math.nan
    if traj.envelopes is not None:
        c = np.abs(traj.envelopes[:, 2])
        c_ratio = float(c.min() / c.max()) if c.max() > 0 else math.nan
    if run.result is None:
        m = Measurement(duration_s=traj.duration, error=run.status)
    else:
        m = _by_the_rules(traj, run.result)
    return StudyRun(m, warned, c_ratio)


def _key(
    engine: str, job: Job, sample_dt: float, options: dict | None = None, dt: float | None = None
) -> tuple:
    state, params, duration = job
    return (
        engine,
        tuple(state.as_array().tolist()),
        tuple(params.as_dict().values()),
        round(float(duration), 9),
        float(sample_dt),
        None if options is None else tuple(sorted(options.items())),
        None if dt is None else float(dt),
    )


def clear_cache() -> None:
    """Forget the runs cached by :func:`run_jobs`."""
    _CACHE.clear()


def run_jobs(
    engine: str,
    jobs: Sequence[Job],
    *,
    sample_dt: float | None = None,
    options: SpringOptions | None = None,
    dt: float | None = None,
) -> list[StudyRun]:
    """Run ``engine`` on every job (on the sweep's runner), measured; cached per process.

    ``sample_dt`` defaults to :func:`sample_dt_for` of each job's duration. MuJoCo runs the
    jobs of one spring and one duration as one batch, on all cores. ``options`` makes every
    run the real spring (:class:`~swingspring_mj.core._spring_options.SpringOptions`; MuJoCo
    only, the other engines refuse it as failed runs); ``None`` (or the default options) is the
    paper's point mass. ``dt`` is the engine's time step, s (``None``: its default).
    """
    opts = None if options is None or options.is_point_mass else options.as_dict()
    keys = [_key(engine, job, sample_dt or sample_dt_for(job[2]), opts, dt) for job in jobs]
    todo = {key: job for key, job in zip(keys, jobs, strict=True) if key not in _CACHE}
    points = [
        point(i, job[0], job[1], job[2], sample_dt=key[4], dt=dt, options=options)
        for i, (key, job) in enumerate(todo.items())
    ]
    runs = run_points(points, [engine], nthread=None) if points else []
    for key, p, run in zip(todo, points, runs, strict=True):
        if len(_CACHE) >= _CACHE_MAX:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = _study_run(run, p["duration"])
    return [_CACHE[key] for key in keys]


def point(
    index: int,
    state: ss.InitialState,
    params: ss.SpringParams,
    duration: float,
    *,
    sample_dt: float = DEFAULT_SAMPLE_DT,
    dt: float | None = None,
    options: Any = None,
    integrator: str = "RK4",
) -> dict[str, Any]:
    """A sweep point (the keys :func:`~swingspring_mj.analysis.sweep.chunk.run_points` reads)
    for one run: ``state`` of the spring ``params`` for ``duration`` s, sampled every
    ``sample_dt`` s, at MuJoCo's step ``dt`` s (None: the engine's default), with the real
    spring's :class:`~swingspring_mj.SpringOptions` ``options`` (None or the default: the point
    mass) and MuJoCo's ``integrator``."""
    real = options is not None and not options.is_point_mass
    return {
        "index": int(index),
        "params": params.as_dict(),
        "ic": [float(x) for x in state.as_array()],
        "duration": float(duration),
        "sample_dt": float(sample_dt),
        "dt": None if dt is None else float(dt),
        "options": options.as_dict() if real else None,
        "integrator": integrator,
    }


def run_records(
    tasks: Sequence[tuple[Sequence[str], dict[str, Any]]], *, workers: int | None = None
) -> list[list[dict[str, Any]]]:
    """The chunk records of every task ``(engines, point)``: one chunk per task, run by the
    sweep's local executor (``workers`` processes, default all cores; one task or one worker:
    in this process), the chunks started in the order given (put the slowest first).

    Returns, per task, one record per engine in its order: ``point``, ``engine``, ``status``
    (``"ok"`` or the reason), ``warning`` and ``values`` (the numbers of
    :data:`~swingspring_mj.analysis.sweep.chunk.RUN_VARIABLES`, NaN or -1 where not available).
    The numbers are those of :func:`~swingspring_mj.analysis.sweep.chunk.run_points` on the
    point (MuJoCo single-threaded in its chunk), wherever it runs.
    """
    from swingspring_mj.analysis.sweep.executors import local_executor

    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise InputError(
            f"workers = {workers!r} is not allowed: give a whole number >= 1 (or None: all cores)",
            parameter="workers",
        )
    payloads = [
        {"chunk": k, "engines": list(engines), "points": [p]}
        for k, (engines, p) in enumerate(tasks)
    ]
    out: list[list[dict[str, Any]]] = [[] for _ in payloads]
    executor = local_executor(len(payloads), workers)
    try:
        for result in executor.run(payloads):
            out[result["chunk"]] = result["records"]
    except BaseException:
        executor.close(interrupted=True)
        raise
    executor.close()
    return out


def workers_arg(text: str) -> int:
    """A study's ``--workers N`` (argparse ``type``): a whole number >= 1."""
    import argparse

    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed: give a whole number of processes >= 1"
        )
    return n


def run_mujoco_batch(
    jobs: Sequence[Job],
    *,
    sample_dt: float | None = None,
    options: SpringOptions | None = None,
    dt: float | None = None,
) -> list[Measurement]:
    """The :class:`Measurement` of MuJoCo runs of ``jobs`` (see :func:`run_jobs`); ``options``
    the real spring (``None``: the point mass), ``dt`` MuJoCo's time step (``None``: its
    default)."""
    runs = run_jobs("mujoco", jobs, sample_dt=sample_dt, options=options, dt=dt)
    return [r.measurement for r in runs]


class Table:
    """The per-engine columns of a study: step, spread, period (NaN until put) and errors."""

    def __init__(self, n: int, engines: Sequence[str]) -> None:
        self.step = {e: np.full(n, math.nan) for e in engines}
        self.std = {e: np.full(n, math.nan) for e in engines}
        self.period = {e: np.full(n, math.nan) for e in engines}
        self._errors: dict[str, list[str | None]] = {e: [None] * n for e in engines}

    def put(self, engine: str, rows: Sequence[int], measurements: Sequence[Measurement]) -> None:
        for i, m in zip(rows, measurements, strict=True):
            self.step[engine][i], self.std[engine][i] = m.step_deg, m.step_std_deg
            self.period[engine][i] = m.period_s
            self._errors[engine][i] = m.error

    def not_run(self, engine: str, rows: Sequence[int], why: str) -> None:
        for i in rows:
            self._errors[engine][i] = why

    @property
    def errors(self) -> dict[str, tuple[str | None, ...]]:
        return {e: tuple(v) for e, v in self._errors.items()}
