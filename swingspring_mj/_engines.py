"""One entry point for every engine: :func:`simulate`."""

from __future__ import annotations

import importlib
import numbers
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from swingspring_mj._run_checks import (
    DEFAULT_BUDGET,
    Budget,
    RunEstimate,
    check_budget,
    check_trajectory,
    drift_bound,
    estimate_cost,
)
from swingspring_mj.core._errors import InputError
from swingspring_mj.core._params import PAPER_PARAMS, SpringParams
from swingspring_mj.core._sampling import (
    DEFAULT_SAMPLE_DT,
    Sampling,
    check_time_step,
    default_time_step,
)
from swingspring_mj.core._state import PAPER_STATE, InitialState
from swingspring_mj.core._trajectory import Trajectory
from swingspring_mj.core.real_spring.options import SpringOptions

__all__ = [
    "ENGINES",
    "ENGINE_INFO",
    "Engine",
    "check_engine_options",
    "check_result",
    "check_run",
    "energy_bound",
    "engine_info",
    "estimate_run",
    "simulate",
    "simulate_batch",
]


@dataclass(frozen=True)
class Engine:
    """What one engine is: its runner, what it takes, what it returns, what it costs.

    Attributes
    ----------
    name : str
        The name ``simulate`` takes.
    module, function : str
        Where its runner ``function(state, params, *, duration, sample_dt, **options)`` lives;
        imported on first use, so listing the engines costs nothing.
    options : tuple of str
        The keyword options it takes beyond ``duration``, ``sample_dt``, ``dt``, ``allow_long``;
        any other is refused with this list.
    time_step : {"fixed", "step_or_cap", None}
        What ``dt`` is: the fixed step of its integrator (``mujoco``), the fixed step of the
        symplectic integrator or the cap of the adaptive one (``exact``, ``cubic``), or
        nothing (the approximations: a ``dt`` is refused, never ignored).
    envelopes : bool
        Its trajectories carry the envelopes ``A, B`` (the approximations).
    adaptive : bool
        It can integrate adaptively (``rtol``, ``atol``).
    real_spring : bool
        It takes a real spring (``options=SpringOptions(...)``); the others model the
        paper's point mass only.
    batched : bool
        Its runner steps a batch of states in one call (``simulate_batch``).
    watches_steps : bool
        It checks the pivot at every step while it runs (the others are checked on the samples
        and the chords between them).
    cost : {"rk4", "splitting", "modulation", "closed_form"}
        Its cost model in :func:`estimate_run` (:mod:`swingspring_mj._run_checks`).
    drift_period : {"Z", "R"}
        The period per which an adaptive run drifts by ``rtol`` (the fastest it resolves: the
        vertical one of the rigid body, the pendular one of the envelopes).
    conserved : {"energy", "N"}
        What its equations conserve, which the result check watches: the energy, or the
        envelopes' ``N`` (``modulation2``, whose energy is that of the reconstructed motion).
    """

    name: str
    module: str
    function: str
    options: tuple[str, ...]
    time_step: str | None
    envelopes: bool
    adaptive: bool
    real_spring: bool
    batched: bool
    watches_steps: bool
    cost: str
    drift_period: str
    conserved: str = "energy"

    @property
    def runner(self) -> Callable[..., Trajectory]:
        return getattr(importlib.import_module(self.module), self.function)

    def check_options(self, options: Mapping[str, Any]) -> None:
        """Refuse an option this engine does not take, with its own list."""
        unknown = [k for k in options if k not in self.options]
        if unknown:
            takes = f"its options: {', '.join(self.options)}" if self.options else "it takes none"
            raise InputError(
                f"the {self.name} engine takes no option {unknown[0]!r}; {takes}",
                parameter=unknown[0],
            )


_ODE = ("method", "rtol", "atol", "max_step", "step", "scheme")
_TABLE = (
    Engine(
        name="mujoco",
        module="swingspring_mj.core._mujoco_engine",
        function="simulate_mujoco",
        options=("nthread", "chunk_steps", "options", "integrator", "model_file"),
        time_step="fixed",
        envelopes=False,
        adaptive=False,
        real_spring=True,
        batched=True,
        watches_steps=True,
        cost="rk4",
        drift_period="Z",
    ),
    Engine(
        name="exact",
        module="swingspring_mj.core._exact",
        function="simulate_exact",
        options=_ODE,
        time_step="step_or_cap",
        envelopes=False,
        adaptive=True,
        real_spring=False,
        batched=False,
        watches_steps=True,
        cost="splitting",
        drift_period="Z",
    ),
    Engine(
        name="cubic",
        module="swingspring_mj.core._cubic",
        function="simulate_cubic",
        options=_ODE,
        time_step="step_or_cap",
        envelopes=False,
        adaptive=True,
        real_spring=False,
        batched=False,
        watches_steps=False,
        cost="splitting",
        drift_period="Z",
    ),
    Engine(
        name="modulation",
        module="swingspring_mj.theory._modulation",
        function="simulate_modulation",
        options=("rtol", "atol"),
        time_step=None,
        envelopes=True,
        adaptive=True,
        real_spring=False,
        batched=False,
        watches_steps=False,
        cost="modulation",
        drift_period="R",
    ),
    Engine(
        name="closed-form",
        module="swingspring_mj.theory._closed_form_engine",
        function="simulate_closed_form",
        options=(),
        time_step=None,
        envelopes=True,
        adaptive=False,
        real_spring=False,
        batched=False,
        watches_steps=False,
        cost="closed_form",
        drift_period="R",
    ),
    Engine(
        name="modulation2",
        module="swingspring_mj.theory._normal_form2",
        function="simulate_modulation2",
        options=("rtol", "atol"),
        time_step=None,
        envelopes=True,
        adaptive=True,
        real_spring=False,
        batched=False,
        watches_steps=False,
        cost="modulation",
        drift_period="R",
        conserved="N",
    ),
)

ENGINE_INFO: Mapping[str, Engine] = MappingProxyType({e.name: e for e in _TABLE})
"""Engine name -> its :class:`Engine`. A new engine is one entry here plus its module."""

ENGINES: tuple[str, ...] = tuple(ENGINE_INFO)
"""Engine names: the rigid body (``mujoco``, ``exact``) and the approximations."""


def engine_info(engine: object) -> Engine:
    """The :class:`Engine` of the name ``engine``, else an :class:`InputError`."""
    if not isinstance(engine, str) or engine not in ENGINE_INFO:
        raise InputError(
            f"unknown engine {engine!r}; choose one of {', '.join(ENGINES)}", parameter="engine"
        )
    return ENGINE_INFO[engine]


def check_engine_options(engine: str, options: SpringOptions | None) -> None:
    """Refuse a real spring (non-default ``options``) for an engine that models the point mass.

    The reference and theory engines model the paper's point mass on a massless, lossless
    spring only; running them with a coil, a finite bob or losses would silently ignore them.
    """
    if engine_info(engine).real_spring or options is None or options.is_point_mass:
        return
    takers = ", ".join(e.name for e in _TABLE if e.real_spring)
    raise InputError(
        f"the {engine} engine models the point-mass spring; the options ({options.describe()}) "
        f"need the {takers} engine",
        parameter="engine",
    )


def estimate_run(
    engine: str,
    params: SpringParams,
    sampling: Sampling,
    *,
    dt: float | None = None,
    nstates: int = 1,
    options: Mapping[str, Any] | None = None,
) -> RunEstimate:
    """Samples, memory, steps and wall time of a run of ``engine`` (validated settings), by
    its cost model (:func:`swingspring_mj._run_checks.estimate_cost`)."""
    return estimate_cost(
        engine_info(engine), params, sampling, dt=dt, nstates=nstates, options=options
    )


def check_result(traj: Trajectory) -> Trajectory:
    """Refuse a trajectory that is not a result, with what its engine watches and delivers
    (:func:`~swingspring_mj._run_checks.check_trajectory`); returns ``traj`` unchanged
    otherwise."""
    return check_trajectory(traj, engine_info(traj.engine))


def energy_bound(traj: Trajectory) -> tuple[float, str]:
    """The largest energy drift ``traj``'s integrator delivers, and why
    (:func:`~swingspring_mj._run_checks.drift_bound`)."""
    return drift_bound(traj, engine_info(traj.engine))


def _kind(value: object) -> str:
    name = type(value).__name__
    return f"{value!r} ({'an' if name[0] in 'aeiou' else 'a'} {name})"


def check_types(
    state: object, params: object, options: object = None, allow_long: object = False
) -> None:
    """Refuse a value of the wrong type where a state, parameters, a real spring or a switch
    belongs (``simulate("mujoco", "paper")``), naming the argument and what it takes."""
    from swingspring_mj.core.real_spring.options import SpringOptions

    if not isinstance(state, InitialState):
        raise InputError(
            f"state = {_kind(state)} is not an initial state; give an InitialState (e.g. "
            "PAPER_STATE, InitialState(pos, vel) or InitialState.from_array(six numbers))",
            parameter="state",
        )
    if not isinstance(params, SpringParams):
        raise InputError(
            f"params = {_kind(params)} is not a spring; give SpringParams(m=, l=, g=, k=) "
            "(e.g. PAPER_PARAMS)",
            parameter="params",
        )
    if options is not None and not isinstance(options, SpringOptions):
        raise InputError(
            f"options = {_kind(options)} is not a real spring; give SpringOptions(...) (e.g. "
            "SpringOptions(**fields) for a dict of its fields) or None for the point mass",
            parameter="options",
        )
    if not isinstance(allow_long, bool):
        raise InputError(
            f"allow_long = {_kind(allow_long)} is not allowed: give True or False",
            parameter="allow_long",
        )


def check_count(value: object, name: str, what: str) -> int:
    """``value`` as a whole number >= 1 (a count of ``what``), else an :class:`InputError`."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise InputError(
            f"{name} = {value!r} is not allowed: give a whole number of {what} >= 1 (or None "
            "for the default)",
            parameter=name,
        )
    return int(value)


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
    info = engine_info(engine)
    info.check_options(options)
    check_types(state, params, options.get("options"), allow_long)
    model_file = options.get("model_file")
    if model_file is not None and not hasattr(model_file, "run"):  # a path, not a ModelFile
        raise InputError(
            f"model_file = {_kind(model_file)} is not a model file; give "
            f"load_model_file({model_file!r}) (a ModelFile)",
            parameter="model_file",
        )
    for count, what in (("nthread", "threads"), ("chunk_steps", "steps")):
        if options.get(count) is not None:
            check_count(options[count], count, what)
    # 0 (or False) states would pass any run under the budget
    nstates = check_count(nstates, "nstates", "states")
    if options.get("options") is not None:  # a real spring (SpringOptions)
        check_engine_options(engine, options["options"])
    state.check_for(params)
    sampling = Sampling.make(duration, sample_dt)
    if dt is not None:
        if info.time_step is None:
            stepped = ", ".join(e.name for e in _TABLE if e.time_step)
            how = (
                "it solves its equations with its own adaptive solver (rtol, atol)"
                if info.adaptive
                else "it evaluates its solution at the sample times"
            )
            raise InputError(
                f"the {engine} engine takes no time step dt: {how}; leave dt unset, or use an "
                f"engine with a time step ({stepped})",
                parameter="dt",
            )
        sampling.steps_per_sample(check_time_step(dt, params))
    elif info.time_step == "fixed":
        # a model file (ModelFile) runs at its own step: checked as a dt would be (too coarse
        # for the bounce is said as such, not as a sample interval to change)
        step = getattr(options.get("model_file"), "timestep", None) or default_time_step(params)
        sampling.steps_per_sample(check_time_step(step, params))
    estimate = estimate_cost(info, params, sampling, dt=dt, nstates=nstates, options=options)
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
    InputError
        For bad input or a run beyond the budget (before running).
    RunFailed
        For a run that is not a result (:func:`~swingspring_mj._run_checks.check_result`:
        divergence, the bob through the pivot, or an energy drift beyond what the integrator
        delivers).
    """
    run = {
        "duration": duration,
        "sample_dt": sample_dt,
        "dt": dt,
        "allow_long": allow_long,
        "budget": budget,
    }
    check_run(engine, state, params, **run, **options)
    info = ENGINE_INFO[engine]
    kw = _with_step(info, dt, options)
    traj = info.runner(state, params, duration=duration, sample_dt=sample_dt, **kw)
    return check_trajectory(traj, info)


def _with_step(info: Engine, dt: float | None, options: dict[str, Any]) -> dict[str, Any]:
    """The runner's keywords for the (checked) time step ``dt``: ``dt`` itself for a fixed-step
    engine; for ``exact``/``cubic`` the fixed step of the symplectic integrator, or the cap of
    the adaptive one; nothing for the approximations (``check_run`` refuses a given one)."""
    if info.time_step == "fixed":
        return {"dt": dt, **options}
    if dt is not None and info.time_step == "step_or_cap":
        adaptive = options.get("method") not in (None, "symplectic") or bool(
            {"rtol", "atol"} & options.keys()
        )
        return {**options, "max_step" if adaptive else "step": dt}
    return dict(options)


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
        raise InputError(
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
    info = ENGINE_INFO[engine]
    if info.batched:
        kw = _with_step(info, dt, options)
        trajs = info.runner(states, params, duration=duration, sample_dt=sample_dt, **kw)
        return [check_trajectory(traj, info) for traj in trajs]
    return [simulate(engine, s, params, **run, **options) for s in states]
