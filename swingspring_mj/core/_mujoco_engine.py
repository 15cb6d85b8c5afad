"""The ``mujoco`` engine: the MJCF swinging spring stepped with ``mujoco.rollout``.

Long runs are stepped in chunks into reused buffers and only the output samples are kept, so
memory grows with the samples kept, not with the steps. A batch of initial states runs in one
``rollout`` call per chunk on all cores.

``rollout`` records, for step ``j``, the state *after* the step and the sensor values computed
in the forward pass *before* it (RK4's intermediate stages skip the sensors). Sensor row ``j`` is
therefore the bob at time ``j * dt``, and row 0 is the initial state itself.
"""

from __future__ import annotations

import collections
import importlib
import os
import re
import threading
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError, RunFailed
from swingspring_mj.core._model import build_model, params_from_model, pivot_height
from swingspring_mj.core._mujoco_gl import import_mujoco
from swingspring_mj.core._params import PAPER_PARAMS, SpringParams
from swingspring_mj.core._physics import FULL_ENERGY_KIND, angular_momentum, full_energy
from swingspring_mj.core._sampling import DEFAULT_DT, DEFAULT_SAMPLE_DT, Sampling, check_time_step
from swingspring_mj.core._schema import DEFAULT_INTEGRATOR, INTEGRATORS
from swingspring_mj.core._state import (
    PAPER_STATE,
    InitialState,
    paper_to_qpos_qvel,
    pivot_clearance,
    through_pivot_error,
)
from swingspring_mj.core._trajectory import Trajectory

mujoco = import_mujoco()  # whatever MUJOCO_GL holds: computing needs no GL
rollout = importlib.import_module("mujoco.rollout")

__all__ = [
    "DEFAULT_INTEGRATOR",
    "check_integrator",
    "rollout_chunks",
    "run_settings",
    "simulate_mujoco",
]


_STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS
# Steps per rollout call and state: large enough that the per-call cost vanishes against the
# stepping, small enough that the buffers of the whole batch stay in cache-friendly MBs.
_TARGET_CHUNK_STEPS = 20_000
# At most this many doubles in the rollout output buffers (state + sensors, all states): 8 MB.
_BUFFER_DOUBLES = 1_000_000
# A bob farther than this many lengths from the pivot has diverged.
_DIVERGED_IN_L = 100.0


def _sensor_slices(model: mujoco.MjModel) -> dict[str, slice]:
    out = {}
    for name in ("bob_pos", "bob_vel"):
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
        if sid < 0:
            raise InputError(f"the model lacks the sensor {name!r}")
        adr, dim = int(model.sensor_adr[sid]), int(model.sensor_dim[sid])
        out[name] = slice(adr, adr + dim)
    return out


# MuJoCo's warnings go to MUJOCO_LOG.TXT in the working folder and to the console unless a
# user handler is set: the handler keeps their text (with MuJoCo's time) for the error message.
_warning_texts: collections.deque[str] = collections.deque(maxlen=64)
_handler_lock = threading.Lock()


def _keep_warning(text: str) -> None:
    _warning_texts.append(text)


def _install_warning_handler() -> None:
    """Route MuJoCo's warnings to :func:`_keep_warning`, unless the caller has a handler."""
    with _handler_lock:
        if mujoco.get_mju_user_warning() is None:
            mujoco.set_mju_user_warning(_keep_warning)


def _mujoco_time(text: str) -> float | None:
    found = re.search(r"Time = ([-+0-9.eE]+)", text)
    return float(found.group(1).rstrip(".")) if found else None


def _check_warnings(datas: Sequence[mujoco.MjData], t_reached: float, dt: float) -> None:
    for data in datas:
        for i, w in enumerate(data.warning):
            if w.number > 0:
                name = mujoco.mjtWarning(i).name
                text = _warning_texts[-1] if _warning_texts else ""
                t = _mujoco_time(text)
                when = f"at t = {t:g} s" if t is not None else f"before t = {t_reached:g} s"
                raise RunFailed(
                    f"the MuJoCo run failed {when}: MuJoCo warned {name} ({w.number} times"
                    f"{': ' + text.rstrip('.') if text else ''}); the state is far outside the "
                    "swinging spring's range or the time step is too coarse: try a smaller time "
                    f"step dt (now {dt:g} s) or a smaller initial state",
                    parameter="dt",
                )


def _check_slide(
    state_buf: NDArray[np.float64], slide: int, params: SpringParams, nstep: int
) -> None:
    """Refuse a chunk in which the spring length ``r = l + s`` of any state fell below the
    pivot clearance (MuJoCo's slide passes through zero without complaint)."""
    r = params.l + state_buf[:, :nstep, slide]
    low = r < pivot_clearance(params)
    if np.any(low):
        b, j = np.argwhere(low)[0]
        which = f"state {b}: " if state_buf.shape[0] > 1 else ""
        raise through_pivot_error(
            float(state_buf[b, j, 0]),
            params,
            f"{which}MuJoCo's spring length l + s fell to {r[b, j]:.3g} m",
        )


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
    init = np.empty((len(states), mujoco.mj_stateSize(model, _STATE_SPEC)))
    scratch = mujoco.MjData(model)
    for i, s in enumerate(states):
        qpos, qvel = paper_to_qpos_qvel(s.pos, s.vel, params)
        mujoco.mj_resetData(model, scratch)
        scratch.qpos[:] = qpos
        scratch.qvel[:] = qvel
        mujoco.mj_getState(model, scratch, init[i], _STATE_SPEC)
    return init


def _slide_index(model: mujoco.MjModel) -> int:
    """Index of the slide ``s`` in a full-physics state: time first, then qpos."""
    spring = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "spring")
    return mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_TIME) + int(model.jnt_qposadr[spring])


def rollout_chunks(
    model: mujoco.MjModel,
    init: NDArray[np.float64],
    sampling: Sampling,
    stride: int,
    nthread: int,
    chunk_steps: int,
    check_chunk: Callable[..., None],
    *,
    keep_states: bool = False,
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Step the full-physics states ``init`` (nbatch, nstate) in ``rollout`` chunks.

    Returns the sensor rows at the samples, (nbatch, n, nsensordata), and with
    ``keep_states`` the full-physics states at the samples, (nbatch, n, nstate) (else None).
    After every chunk ``check_chunk(datas, state_buf, nstep, block, t_reached)`` may refuse
    the run (``block``: the chunk's sampled sensor rows; ``t_reached`` in s) before the next
    chunk runs. The point-mass engine and the real spring
    (:func:`~swingspring_mj.core._spring_options.run_real_spring`) share this loop.
    """
    datas = [mujoco.MjData(model) for _ in range(nthread)]
    nbatch, nstate = init.shape
    nsensor = model.nsensordata
    n = sampling.n
    samples = np.empty((nbatch, n, nsensor))
    kept_states = None
    if keep_states:
        kept_states = np.empty((nbatch, n, nstate))
        kept_states[:, 0] = init
    per_state = max(1, min(chunk_steps, _BUFFER_DOUBLES // (nbatch * (nstate + nsensor))))
    samples_per_chunk = max(1, per_state // stride)
    buf_steps = samples_per_chunk * stride
    state_buf = np.empty((nbatch, buf_steps, nstate))
    sens_buf = np.empty((nbatch, buf_steps, nsensor))
    kept = 0
    while kept < n:
        k = min(samples_per_chunk, n - kept)
        # the last chunk needs one step past its last sample only, not a full stride
        nstep = (k - 1) * stride + 1 if kept + k == n else k * stride
        if nstep != state_buf.shape[1]:
            # rollout writes its outputs as contiguous blocks: a shorter last chunk gets its
            # own buffers rather than a (non-contiguous) slice of the big ones
            state_buf = np.empty((nbatch, nstep, nstate))
            sens_buf = np.empty((nbatch, nstep, nsensor))
        rollout.rollout(model, datas, init, nstep=nstep, state=state_buf, sensordata=sens_buf)
        samples[:, kept : kept + k] = sens_buf[:, 0:nstep:stride][:, :k]
        if kept_states is not None:
            # state row j is after step j: the state at sample kept + q is row q * stride - 1
            rows = np.arange(1, k) * stride - 1
            kept_states[:, kept + 1 : kept + k] = state_buf[:, rows]
        t_reached = (kept + k - 1) * sampling.sample_dt
        check_chunk(datas, state_buf, nstep, samples[:, kept : kept + k], t_reached)
        init = state_buf[:, nstep - 1].copy()
        if kept_states is not None and kept + k < n:
            kept_states[:, kept + k] = init
        kept += k
    return samples, kept_states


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
    bob_pos = _sensor_slices(model)["bob_pos"]
    slide = _slide_index(model)
    dt = float(model.opt.timestep)
    limit = _DIVERGED_IN_L * params.l + pivot_height(params)

    def check_chunk(datas, state_buf, nstep, block, t_reached) -> None:
        _check_slide(state_buf, slide, params, nstep)
        _check_warnings(datas, t_reached, dt)
        if not np.all(np.isfinite(block)) or np.any(np.abs(block[..., bob_pos]) > limit):
            raise RunFailed(
                f"the MuJoCo run diverged before t = {t_reached:g} s (non-finite or runaway "
                f"state); try a smaller time step dt (now {dt:g} s) or a smaller initial state",
                parameter="dt",
            )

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
    sensors = _sensor_slices(model)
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


def run_settings(dt: float, sampling: Sampling, integrator: str, nthread: int) -> dict:
    """The ``Trajectory.settings`` every MuJoCo run records: time step and sample interval (s),
    integrator, MuJoCo's version, threads."""
    return {
        "dt": dt,
        "sample_dt": sampling.sample_dt,
        "integrator": integrator,
        "mujoco_version": mujoco.__version__,
        "nthread": nthread,
    }


def simulate_mujoco(
    states: InitialState | Sequence[InitialState] = PAPER_STATE,
    params: SpringParams = PAPER_PARAMS,
    *,
    duration: float,
    dt: float | None = None,
    sample_dt: float = DEFAULT_SAMPLE_DT,
    nthread: int | None = None,
    chunk_steps: int = _TARGET_CHUNK_STEPS,
    options=None,
    integrator: str = DEFAULT_INTEGRATOR,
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
        Time step, s; at most ``T_Z / 20``. Default: the model's 1.25 ms; for a segmented
        coil 2.5 ms unless its fastest mode needs less
        (:func:`~swingspring_mj.core._spring_options.default_real_time_step`).
    sample_dt : float
        Output sampling interval, s; a multiple of ``dt``.
    nthread : int, optional
        Threads for a batch (default: all cores, at most one per state).
    chunk_steps : int
        Approximate steps per ``rollout`` call and state (memory/overhead trade-off); a
        large batch uses fewer, so the buffers stay under 8 MB.
    options : SpringOptions, optional
        A real spring (massive coil, finite bob, losses): run by
        :func:`swingspring_mj.core._spring_options.simulate_real_spring`. ``None`` or
        ``SpringOptions()`` is the point-mass model, unchanged.
    integrator : {"RK4", "Euler", "implicit", "implicitfast"}
        MuJoCo's integrator (default the model's RK4). The others are first order: they are
        there to study (``analysis/study_integrators.py``), not for results; the result check
        of their runs watches the pivot only (see :func:`swingspring_mj._engines.check_result`).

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
    if options is not None and not options.is_point_mass:  # a real spring (SpringOptions)
        from swingspring_mj.core._spring_options import simulate_real_spring

        kw = {"duration": duration, "dt": dt, "sample_dt": sample_dt, "nthread": nthread}
        return simulate_real_spring(
            states, params, options, chunk_steps=chunk_steps, integrator=integrator, **kw
        )
    single = isinstance(states, InitialState)
    state_list = [states] if single else list(states)
    if not state_list:
        raise InputError("no initial states given", parameter="state")
    sampling = Sampling.make(duration, sample_dt)
    dt = check_time_step(DEFAULT_DT if dt is None else dt, params)
    stride = sampling.steps_per_sample(dt)
    for s in state_list:
        s.check_for(params)

    _install_warning_handler()
    model = build_model(params, timestep=dt)
    if integrator != DEFAULT_INTEGRATOR:
        from swingspring_mj.core._spring_options import INTEGRATORS as MJ_INTEGRATORS

        model.opt.integrator = MJ_INTEGRATORS[integrator]
    used = params_from_model(model)
    nthread = nthread or min(os.cpu_count() or 1, len(state_list))
    samples = _step(model, used, state_list, sampling, stride, nthread, chunk_steps)
    settings = run_settings(dt, sampling, integrator, nthread)
    out = _trajectories(model, used, state_list, sampling.times, samples, settings)
    return out[0] if single else out
