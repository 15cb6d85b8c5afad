"""One entry point for every engine: :func:`simulate`."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from typing import Any

from swingspring_mj._run_checks import (
    DEFAULT_BUDGET,
    Budget,
    check_budget,
    check_result,
    estimate_run,
)
from swingspring_mj.core._errors import SwingSpringError
from swingspring_mj.core._params import PAPER_PARAMS, SpringParams
from swingspring_mj.core._sampling import (
    DEFAULT_DT,
    DEFAULT_SAMPLE_DT,
    Sampling,
    check_time_step,
)
from swingspring_mj.core._state import PAPER_STATE, InitialState
from swingspring_mj.core._trajectory import Trajectory

__all__ = ["ENGINES", "check_result", "check_run", "estimate_run", "simulate", "simulate_batch"]

# name -> (module, function); imported on first use, so listing the engines (the CLI's
# choices, --help) costs nothing. A new engine is one line here plus its module.
_RUNNERS: dict[str, tuple[str, str]] = {
    "mujoco": ("swingspring_mj.core._mujoco_engine", "simulate_mujoco"),
    "exact": ("swingspring_mj.core._exact", "simulate_exact"),
    "cubic": ("swingspring_mj.core._cubic", "simulate_cubic"),
    "modulation": ("swingspring_mj.theory._modulation", "simulate_modulation"),
    "closed-form": ("swingspring_mj.theory._closed_form_engine", "simulate_closed_form"),
    "modulation2": ("swingspring_mj.theory._normal_form2", "simulate_modulation2"),
}

ENGINES: tuple[str, ...] = tuple(_RUNNERS)
"""Engine names: the rigid body (``mujoco``, ``exact``) and the approximations."""


def _runner(engine: str) -> Callable[..., Trajectory]:
    module, function = _RUNNERS[engine]
    return getattr(importlib.import_module(module), function)


_ADAPTIVE = ("exact", "cubic")


def check_run(
    engine: str,
    state: InitialState,
    params: SpringParams,
    *,
    duration: float,
    sample_dt: float = DEFAULT_SAMPLE_DT,
    dt: float | None = None,
    allow_long: bool = False,
    budget: Budget = DEFAULT_BUDGET,
    nstates: int = 1,
    **options: Any,
) -> Sampling:
    """Every check :func:`simulate` makes, without running: call it before costly set-up.

    Refuses an unknown engine, a state the spring cannot start from (at or above the pivot,
    at it, or overflowing), a bad duration or sample interval, a time step coarser than
    ``T_Z / 20``, a sample interval that the time step (MuJoCo's default when ``dt`` is None)
    does not divide, and a run beyond the budget (:mod:`swingspring_mj._run_checks`: samples
    over 2 GiB or an estimated hour per state, unless ``allow_long``; samples beyond half the
    machine's memory always; ``budget`` sets other limits). ``nstates`` counts the states of a
    batch for the memory; ``options`` are the engine options of :func:`simulate` (they change
    the estimate). Returns the output sampling.
    """
    if engine not in _RUNNERS:
        raise SwingSpringError(
            f"unknown engine {engine!r}; choose one of {', '.join(ENGINES)}", parameter="engine"
        )
    if options.get("options") is not None:  # a real spring (SpringOptions): mujoco only
        from swingspring_mj.core._spring_options import check_engine_options

        check_engine_options(engine, options["options"])
    state.check_for(params)
    sampling = Sampling.make(duration, sample_dt)
    if dt is not None:
        sampling.steps_per_sample(check_time_step(dt, params))
    elif engine == "mujoco":
        sampling.steps_per_sample(DEFAULT_DT)
    estimate = estimate_run(engine, params, sampling, dt=dt, nstates=nstates, options=options)
    check_budget(estimate, engine, allow_long=allow_long, budget=budget)
    return sampling


def simulate(
    engine: str,
    state: InitialState = PAPER_STATE,
    params: SpringParams = PAPER_PARAMS,
    *,
    duration: float,
    sample_dt: float = DEFAULT_SAMPLE_DT,
    dt: float | None = None,
    allow_long: bool = False,
    budget: Budget = DEFAULT_BUDGET,
    **options: Any,
) -> Trajectory:
    """Run ``engine`` from ``state`` for ``duration`` seconds, sampled every ``sample_dt``.

    Parameters
    ----------
    engine : str
        One of :data:`ENGINES`.
    state, params
        Initial state (paper coordinates) and physical parameters.
    duration, sample_dt : float
        Run length and output interval, s.
    dt : float, optional
        MuJoCo's RK4 time step (default 0.00125 s; 0.0025 s for a segmented coil unless its
        fastest mode needs less). For ``exact`` and ``cubic`` it is the
        fixed step of their symplectic integrator (or caps the step of the adaptive one).
        Validated for every engine: at most ``T_Z / 20`` and dividing ``sample_dt``.
    allow_long : bool
        Run even beyond the budget of :func:`check_run` (2 GiB of samples, an estimated hour).
    budget : swingspring_mj._run_checks.Budget
        The limits of that budget (default :data:`~swingspring_mj._run_checks.DEFAULT_BUDGET`).
    **options
        Engine-specific options (``rtol``, ``atol``, ``nthread``, ...).

    Raises
    ------
    SwingSpringError
        For bad input or a run beyond the budget (before running), and for a run that is not
        a result (:func:`~swingspring_mj._run_checks.check_result`: the bob through the pivot,
        or an energy drift beyond what the integrator delivers).
    """
    run = {
        "duration": duration,
        "sample_dt": sample_dt,
        "dt": dt,
        "allow_long": allow_long,
        "budget": budget,
    }
    check_run(engine, state, params, **run, **options)
    if engine == "mujoco":
        traj = _runner("mujoco")(
            state, params, duration=duration, sample_dt=sample_dt, dt=dt, **options
        )
        return check_result(traj)
    if dt is not None and engine in _ADAPTIVE:
        # dt is the fixed step of the symplectic integrator, or caps the adaptive one
        adaptive = options.get("method") not in (None, "symplectic") or bool(
            {"rtol", "atol"} & options.keys()
        )
        options["max_step" if adaptive else "step"] = dt
    traj = _runner(engine)(state, params, duration=duration, sample_dt=sample_dt, **options)
    return check_result(traj)


def simulate_batch(
    engine: str,
    states: Sequence[InitialState],
    params: SpringParams = PAPER_PARAMS,
    *,
    duration: float,
    sample_dt: float = DEFAULT_SAMPLE_DT,
    dt: float | None = None,
    allow_long: bool = False,
    budget: Budget = DEFAULT_BUDGET,
    **options: Any,
) -> list[Trajectory]:
    """Run ``engine`` from each of ``states`` (same parameters and settings); one
    :class:`Trajectory` per state, in order.

    ``mujoco`` steps the whole batch in one ``rollout`` call per chunk on all cores (``nthread``
    to limit the threads); the other engines run one state after another. The budget of
    :func:`check_run` counts the samples of the whole batch and the time of one state.
    """
    states = list(states)
    if not states:
        raise SwingSpringError(
            "no initial states given; pass at least one InitialState", parameter="state"
        )
    run = {
        "duration": duration,
        "sample_dt": sample_dt,
        "dt": dt,
        "allow_long": allow_long,
        "budget": budget,
    }
    for state in states:
        check_run(engine, state, params, nstates=len(states), **run, **options)
    if engine == "mujoco":
        trajs = _runner("mujoco")(
            states, params, duration=duration, sample_dt=sample_dt, dt=dt, **options
        )
        return [check_result(traj) for traj in trajs]
    return [simulate(engine, s, params, **run, **options) for s in states]
