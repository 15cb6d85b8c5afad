"""The ``mujoco`` engine: the MJCF swinging spring stepped with ``mujoco.rollout``.

Long runs are stepped in chunks into reused buffers and only the output samples are kept, so
memory grows with the samples kept, not with the steps. A batch of initial states runs in one
``rollout`` call per chunk on all cores. The chunk loop, its check and the sensor layout are
the shared runner's (:mod:`swingspring_mj.core._mujoco_runner`); a real spring
(``options=SpringOptions(...)``) runs
:func:`~swingspring_mj.core.real_spring.engine.simulate_real_spring`.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._model import build_model, params_from_model, pivot_height
from swingspring_mj.core._mujoco_gl import import_mujoco
from swingspring_mj.core._mujoco_runner import (
    TARGET_CHUNK_STEPS,
    chunk_checker,
    install_warning_handler,
    physics_states,
    rollout_chunks,
    run_settings,
    sensor_slices,
)
from swingspring_mj.core._params import PAPER_PARAMS, SpringParams
from swingspring_mj.core._physics import FULL_ENERGY_KIND, angular_momentum, full_energy
from swingspring_mj.core._sampling import (
    DEFAULT_SAMPLE_DT,
    Sampling,
    check_time_step,
    default_time_step,
)
from swingspring_mj.core._schema import DEFAULT_INTEGRATOR, INTEGRATORS
from swingspring_mj.core._state import (
    PAPER_STATE,
    InitialState,
    paper_to_qpos_qvel,
)
from swingspring_mj.core._trajectory import Trajectory
from swingspring_mj.core.real_spring.build import INTEGRATORS as MJ_INTEGRATORS
from swingspring_mj.core.real_spring.engine import simulate_real_spring

mujoco = import_mujoco()  # whatever MUJOCO_GL holds: computing needs no GL
rollout = importlib.import_module("mujoco.rollout")

__all__ = [
    "DEFAULT_INTEGRATOR",
    "check_integrator",
    "rollout_chunks",
    "run_settings",
    "simulate_mujoco",
]


def check_integrator(name: object) -> str:
    """``name`` if it is one of MuJoCo's integrators (``RK4``, ``Euler``, ``implicit``,
    ``implicitfast``, spelled as MuJoCo's XML spells them), else a :class:`SwingSpringError`."""
    if not isinstance(name, str) or name not in INTEGRATORS:
        raise InputError(
            f"integrator {name!r} is not one of MuJoCo's integrators; choose one of "
            f"{', '.join(INTEGRATORS)} (the model's default is {DEFAULT_INTEGRATOR})",
            parameter="integrator",
        )
    return name


def _initial_states(
    model: mujoco.MjModel, params: SpringParams, states: Sequence[InitialState]
) -> NDArray[np.float64]:
    """Full-physics MuJoCo states of the paper-coordinate ``states``, (nbatch, nstate)."""
    return physics_states(model, [paper_to_qpos_qvel(s.pos, s.vel, params) for s in states])


def _step(
    model: mujoco.MjModel,
    params: SpringParams,
    states: Sequence[InitialState],
    sampling: Sampling,
    stride: int,
    nthread: int,
    chunk_steps: int,
) -> NDArray[np.float64]:
    """Step every state in ``rollout`` chunks; the sensor rows at the samples,
    (nbatch, n, nsensordata). Each chunk is checked before the next one runs."""
    check_chunk = chunk_checker(model, params)
    init = _initial_states(model, params, states)
    samples, _ = rollout_chunks(model, init, sampling, stride, nthread, chunk_steps, check_chunk)
    return samples


def _trajectories(
    model: mujoco.MjModel,
    params: SpringParams,
    states: Sequence[InitialState],
    t: NDArray[np.float64],
    samples: NDArray[np.float64],
    settings: dict,
) -> list[Trajectory]:
    """One :class:`Trajectory` per state from the sensor rows ``samples`` (nbatch, n, nsensor)."""
    sensors = sensor_slices(model)
    equilibrium = np.array([0.0, 0.0, pivot_height(params) - params.l])
    out = []
    for i, s in enumerate(states):
        pos = samples[i, :, sensors["bob_pos"]] - equilibrium
        vel = samples[i, :, sensors["bob_vel"]]
        out.append(
            Trajectory(
                t=t,
                pos=pos,
                vel=vel,
                energy=full_energy(pos, vel, params),
                angular_momentum=angular_momentum(pos, vel, params),
                engine="mujoco",
                params=params,
                initial_state=s,
                settings=settings,
                energy_kind=FULL_ENERGY_KIND,
            )
        )
    return out


def simulate_mujoco(
    states: InitialState | Sequence[InitialState] = PAPER_STATE,
    params: SpringParams = PAPER_PARAMS,
    *,
    duration: float,
    dt: float | None = None,
    sample_dt: float = DEFAULT_SAMPLE_DT,
    nthread: int | None = None,
    chunk_steps: int = TARGET_CHUNK_STEPS,
    options=None,
    integrator: str = DEFAULT_INTEGRATOR,
    model_file=None,
) -> Trajectory | list[Trajectory]:
    """Run the MJCF model from one or many initial states.

    Parameters
    ----------
    states : InitialState or sequence of InitialState
        Initial state(s) in paper coordinates. A sequence returns a list of trajectories.
    params : SpringParams
        Physical parameters; the model is built from them through ``MjSpec`` and the values
        recorded in the trajectory are read back from the compiled model.
    duration : float
        Length of the run, s.
    dt : float, optional
        Time step, s; at most ``T_Z / 20``. Default: the model's 1.25 ms, or ``1.25 ms / n``
        not above ``T_Z / 640`` for a spring with ``T_Z < 0.8 s``
        (:func:`~swingspring_mj.core._sampling.default_time_step`); for a segmented coil
        2.5 ms unless its fastest mode needs less
        (:func:`~swingspring_mj.core.real_spring.engine.default_real_time_step`).
    sample_dt : float
        Output sampling interval, s; a multiple of ``dt``.
    nthread : int, optional
        Threads for a batch (default: all cores, at most one per state).
    chunk_steps : int
        Approximate steps per ``rollout`` call and state (memory/overhead trade-off); a
        large batch uses fewer, so the buffers stay under 8 MB.
    options : SpringOptions, optional
        A real spring (massive coil, finite bob, losses): run by
        :func:`swingspring_mj.core.real_spring.engine.simulate_real_spring`. ``None`` or
        ``SpringOptions()`` is the point-mass model, unchanged.
    integrator : {"RK4", "Euler", "implicit", "implicitfast"}
        MuJoCo's integrator (default the model's RK4). The others are first order: they are
        there to study (``analysis/study_integrators.py``), not for results; the result check
        of their runs watches the pivot only (see :func:`swingspring_mj._engines.check_result`).
    model_file : ModelFile, optional
        Run this MJCF file's own model instead
        (:func:`~swingspring_mj.core._model_file.run_model_file`: its losses as they are, its
        own time step and integrator unless ``dt``/``integrator`` say otherwise); ``params``
        must be the file's and ``options`` None.

    Returns
    -------
    Trajectory or list of Trajectory
        Energy is the full energy of the sampled states relative to rest
        (:func:`~swingspring_mj.core._physics.full_energy`); the tests check it against MuJoCo's own
        ``data.energy``. (MuJoCo's energy *sensors* are not used: inside ``rollout`` with RK4
        they report values from an intermediate stage, off by O(dt^3).)

    Raises
    ------
    SwingSpringError
        On bad input, any MuJoCo warning, or divergence.
    """
    integrator = check_integrator(integrator)
    if model_file is not None:
        return _run_file(
            model_file,
            states,
            params,
            options,
            integrator,
            duration=duration,
            dt=dt,
            sample_dt=sample_dt,
            nthread=nthread,
            chunk_steps=chunk_steps,
        )
    if options is not None and not options.is_point_mass:  # a real spring (SpringOptions)
        kw = {"duration": duration, "dt": dt, "sample_dt": sample_dt, "nthread": nthread}
        return simulate_real_spring(
            states, params, options, chunk_steps=chunk_steps, integrator=integrator, **kw
        )
    single = isinstance(states, InitialState)
    state_list = [states] if single else list(states)
    if not state_list:
        raise InputError("no initial states given", parameter="state")
    sampling = Sampling.make(duration, sample_dt)
    # 1.25 ms, or 1.25 ms / n <= T_Z / 640 for a faster spring
    dt = check_time_step(default_time_step(params) if dt is None else dt, params)
    stride = sampling.steps_per_sample(dt)
    for s in state_list:
        s.check_for(params)

    install_warning_handler()
    # the compute model: the viewer's tendon, the energy flag and the constraint stage off
    # (the energy is full_energy of the samples); the same dynamics bit for bit
    model = build_model(params, timestep=dt, compute=True)
    if integrator != DEFAULT_INTEGRATOR:
        model.opt.integrator = MJ_INTEGRATORS[integrator]
    used = params_from_model(model)
    nthread = nthread or min(os.cpu_count() or 1, len(state_list))
    samples = _step(model, used, state_list, sampling, stride, nthread, chunk_steps)
    settings = run_settings(dt, sampling, integrator, nthread)
    out = _trajectories(model, used, state_list, sampling.times, samples, settings)
    return out[0] if single else out


def _run_file(model_file, states, params, options, integrator, **kw):
    """:func:`simulate_mujoco` of a model file: its parameters, no other real spring."""
    if params != model_file.params:
        raise InputError(
            f"the parameters {params} are not those of the model file {model_file.path} "
            f"({model_file.params}); give the file's own (ModelFile.params)",
            parameter="params",
        )
    if options is not None and options != model_file.options:
        raise InputError(
            f"the model file {model_file.path} holds its own spring; give no options with it",
            parameter="options",
        )
    # the file's integrator unless another is asked for
    chosen = None if integrator == DEFAULT_INTEGRATOR else integrator
    runs = model_file.run(states, integrator=chosen, **kw)
    return [r.trajectory for r in runs] if isinstance(runs, list) else runs.trajectory
