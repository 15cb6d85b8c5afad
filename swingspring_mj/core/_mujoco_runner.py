"""The one MuJoCo runner of the point mass and the real spring.

``rollout`` records, for step ``j``, the state *after* the step and the sensor values computed
in the forward pass *before* it (RK4's intermediate stages skip the sensors). Sensor row ``j`` is
therefore the bob at time ``j * dt``, and row 0 is the initial state itself.

:func:`rollout_chunks` is the one chunk loop (reused buffers, only the samples kept),
:func:`chunk_checker` the one check after every chunk (MuJoCo's warnings, divergence, the bob
through the pivot), :func:`sensor_slices` the one sensor layout (``bob_pos``, ``bob_vel`` on
``bob_site``), :func:`physics_states` the initial full-physics states and :func:`run_settings`
what every MuJoCo run records. The engines (:mod:`swingspring_mj.core._mujoco_engine`, the
point mass; :mod:`swingspring_mj.core.real_spring.engine`, the chain) build their model and
initial states and call these.
"""

from __future__ import annotations

import collections
import importlib
import re
import threading
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError, RunFailed
from swingspring_mj.core._mujoco_gl import import_mujoco
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._sampling import Sampling
from swingspring_mj.core._state import pivot_clearance, through_pivot_error
from swingspring_mj.core.real_spring.geometry import pivot_height

mujoco = import_mujoco()  # whatever MUJOCO_GL holds: computing needs no GL
rollout = importlib.import_module("mujoco.rollout")

__all__ = [
    "STATE_SPEC",
    "TARGET_CHUNK_STEPS",
    "chunk_checker",
    "install_warning_handler",
    "physics_states",
    "rollout_chunks",
    "run_settings",
    "sensor_slices",
]

STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS
# Steps per rollout call and state: large enough that the per-call cost vanishes against the
# stepping, small enough that the buffers of the whole batch stay in cache-friendly MBs.
TARGET_CHUNK_STEPS = 20_000
# At most this many doubles in the rollout output buffers (state + sensors, all states): 8 MB.
_BUFFER_DOUBLES = 1_000_000
# A bob farther than this many lengths from the pivot has diverged.
_DIVERGED_IN_L = 100.0


def sensor_slices(model: mujoco.MjModel) -> dict[str, slice]:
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


def install_warning_handler() -> None:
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
    After every chunk ``check_chunk(datas, state_buf, sens_buf, nstep, block, t_reached)``
    (:func:`chunk_checker`) may refuse the run (``state_buf``, ``sens_buf``: the chunk's states
    and sensor rows at every step; ``block``: its sampled sensor rows; ``t_reached`` in s)
    before the next chunk runs. The point-mass engine and the real spring
    (:func:`~swingspring_mj.core.real_spring.engine.run_real_spring`) share this loop.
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
        check_chunk(datas, state_buf, sens_buf, nstep, samples[:, kept : kept + k], t_reached)
        init = state_buf[:, nstep - 1].copy()
        if kept_states is not None and kept + k < n:
            kept_states[:, kept + k] = init
        kept += k
    return samples, kept_states


def physics_states(
    model: mujoco.MjModel, qpos_qvel: Sequence[tuple[NDArray, NDArray]]
) -> NDArray[np.float64]:
    """Full-physics MuJoCo states (nbatch, nstate) of the ``(qpos, qvel)`` pairs."""
    init = np.empty((len(qpos_qvel), mujoco.mj_stateSize(model, STATE_SPEC)))
    scratch = mujoco.MjData(model)
    for i, (qpos, qvel) in enumerate(qpos_qvel):
        mujoco.mj_resetData(model, scratch)
        scratch.qpos[:] = qpos
        scratch.qvel[:] = qvel
        mujoco.mj_getState(model, scratch, init[i], STATE_SPEC)
    return init


def _slide_index(model: mujoco.MjModel) -> int | None:
    """Index of the point mass's slide ``s`` in a full-physics state (time first, then qpos),
    or None for a chain (no joint ``spring``)."""
    spring = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "spring")
    if spring < 0:
        return None
    return mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_TIME) + int(model.jnt_qposadr[spring])


def _check_bob_distance(
    sens_buf: NDArray[np.float64],
    state_buf: NDArray[np.float64],
    bob_pos: slice,
    params: SpringParams,
    nstep: int,
    dt: float,
) -> None:
    """Refuse a chunk in which the bob of any state came within the pivot clearance, from its
    position at every step (the chain: its coil can fold the bob onto the pivot)."""
    pivot = np.array([0.0, 0.0, pivot_height(params)])
    r = np.linalg.norm(sens_buf[:, :nstep, bob_pos] - pivot, axis=-1)
    low = r < pivot_clearance(params)
    if np.any(low):
        b, j = np.argwhere(low)[0]
        which = f"state {b}: " if sens_buf.shape[0] > 1 else ""
        raise through_pivot_error(
            float(state_buf[b, j, 0]) - dt,  # sensor row j is the state before step j
            params,
            f"{which}the bob came within {r[b, j]:.3g} m of the pivot",
        )


def chunk_checker(model: mujoco.MjModel, params: SpringParams) -> Callable[..., None]:
    """The one check after every chunk of a MuJoCo run, point mass or chain: the bob through
    the pivot (the point mass's spring length ``l + s``, which MuJoCo's slide passes through
    zero without complaint; the chain's bob distance from the pivot, at every step), any MuJoCo
    warning (with its text and time), and divergence (non-finite or runaway sensor rows)."""
    bob_pos = sensor_slices(model)["bob_pos"]
    slide = _slide_index(model)
    dt = float(model.opt.timestep)
    limit = _DIVERGED_IN_L * params.l + pivot_height(params)

    def check_chunk(datas, state_buf, sens_buf, nstep, block, t_reached) -> None:
        if slide is not None:
            _check_slide(state_buf, slide, params, nstep)
        else:
            _check_bob_distance(sens_buf, state_buf, bob_pos, params, nstep, dt)
        _check_warnings(datas, t_reached, dt)
        if not np.all(np.isfinite(block)) or np.any(np.abs(block[..., bob_pos]) > limit):
            raise RunFailed(
                f"the MuJoCo run diverged before t = {t_reached:g} s (non-finite or runaway "
                f"state); try a smaller time step dt (now {dt:g} s) or a smaller initial state",
                parameter="dt",
            )

    return check_chunk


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
