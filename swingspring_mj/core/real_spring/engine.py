"""The run of a real spring: the coil model on the shared MuJoCo runner.

:func:`run_real_spring` builds the coil (:mod:`.build`: the ball-joint chain or the tendon coil,
:func:`~.geometry.coil_kind`) as the compute model, chooses its time step (the fastest
mode's limit, :func:`default_real_time_step`), starts the coil straight from the pivot to the
bob (:func:`real_state_to_qpos_qvel`) and steps it with the one chunk loop and chunk check of
:mod:`swingspring_mj.core._mujoco_runner`; it returns the same
:class:`~swingspring_mj.Trajectory` as the point-mass engine, with MuJoCo's own energy and the
total angular momentum of the system, plus the states and the dissipated power.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._model import build_model
from swingspring_mj.core._mujoco_gl import import_mujoco
from swingspring_mj.core._mujoco_runner import (
    chunk_checker,
    install_warning_handler,
    physics_states,
    rollout_chunks,
    run_settings,
    sensor_slices,
)
from swingspring_mj.core._params import PAPER_PARAMS, SpringParams
from swingspring_mj.core._sampling import (
    DEFAULT_DT,
    DEFAULT_SAMPLE_DT,
    Sampling,
    check_time_step,
    default_time_step,
)
from swingspring_mj.core._state import PAPER_STATE, InitialState, paper_to_qpos_qvel
from swingspring_mj.core._trajectory import OwnFrequencies, Trajectory
from swingspring_mj.core._tune import fastest_mode, small_oscillations
from swingspring_mj.core.real_spring.build import INTEGRATORS
from swingspring_mj.core.real_spring.geometry import coil_kind, pivot_height, segment_lengths
from swingspring_mj.core.real_spring.options import POINT_MASS, SpringOptions

mujoco = import_mujoco()  # whatever MUJOCO_GL holds: computing needs no GL

__all__ = [
    "MAX_OMEGA_DT",
    "SEGMENTED_DT",
    "RealRun",
    "check_real_time_step",
    "default_real_time_step",
    "real_state_to_qpos_qvel",
    "run_real_spring",
    "simulate_real_spring",
]

ENERGY_KIND = (
    "MuJoCo's data.energy (gravity + joint and tendon springs + kinetic) of the whole model "
    "(coil, bob) relative to the resting chain"
)
ANGULAR_MOMENTUM_KIND = "total vertical angular momentum of coil and bob about the pivot"

# Largest omega dt of the fastest mode: the explicit integrators' stability limits on the
# imaginary axis are 2 (semi-implicit Euler) and 2.83 (RK4); keep a margin below both.
MAX_OMEGA_DT = 1.8

SEGMENTED_STEPS_PER_PERIOD_Z = 300
"""Fewest steps per vertical period ``T_Z`` at which a segmented coil takes :data:`SEGMENTED_DT`.

RK4's error goes as ``(dt / T_Z)^4``: at ``T_Z/300`` it is 3.2 times that at ``T_Z/400``, where the
integrator study measured 1.7e-6 deg of step and 5e-8 of energy over 1000 s - still far inside
its recommendation (0.01 deg, 1e-6). A re-tuned coil has ``T_Z`` slightly below the paper's 1 s
(0.975 s for a 0.1 kg coil), so 2.5 ms is ``T_Z/390`` there."""

SEGMENTED_DT = 2.0 * DEFAULT_DT
"""Default time step of a segmented coil, s: 2.5 ms, ``T_Z / 400`` of the paper's spring.

The point-mass step (1.25 ms) is the strictest affordable one for a 4-dof model; the
16-segment chain costs ~15 times more per step. Measured on it (paper state, ``M = 0.1 kg``,
re-tuned, 1000 s against a 0.3125 ms run): the precession per cycle agrees to 4e-7 deg and
the modulation period to 1e-5 s at 2.5 ms, as at 1.25 ms. What grows with the step is the
numerical damping of the coil's internal vibrations (RK4 damps modes with ``omega dt`` near 1;
the chain's energy falls by 3.6e-6 of itself over 1000 s at 1.25 ms, 1.9e-5 at 2.5 ms,
5e-8 at 0.3125 ms), which does not reach the bob's motion. See docs/real_spring.md, "Time
step"."""


# -------------------------------------------------------------------------- initial states
def _dof_layout(model: mujoco.MjModel, n: int) -> tuple[list[int], list[int], list[int], list[int]]:
    """qpos and qvel addresses of the ball and slide joints of segments 1..n."""
    ball_q, slide_q, ball_v, slide_v = [], [], [], []
    for i in range(n):
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"ball_{i + 1}")
        s = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"slide_{i + 1}")
        if b < 0 or s < 0:
            raise InputError(
                f"the model lacks the joints ball_{i + 1}/slide_{i + 1}; build it with "
                "build_model(params, options=...)"
            )
        ball_q.append(int(model.jnt_qposadr[b]))
        slide_q.append(int(model.jnt_qposadr[s]))
        ball_v.append(int(model.jnt_dofadr[b]))
        slide_v.append(int(model.jnt_dofadr[s]))
    return ball_q, slide_q, ball_v, slide_v


def real_state_to_qpos_qvel(
    pos: Sequence[float],
    vel: Sequence[float],
    params: SpringParams,
    options: SpringOptions,
    model: mujoco.MjModel,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``qpos, qvel`` of the chain for a bob at ``pos`` with velocity ``vel`` (paper coords).

    The coil is straight from the pivot to the bob, every segment stretched by the same factor
    ``r / l`` from its equilibrium length, and it turns and stretches as one (every node moves
    with ``D_j / l`` times the bob's velocity, ``D_j`` its equilibrium distance from the pivot).
    With one segment this is :func:`~swingspring_mj.core._state.paper_to_qpos_qvel`; the
    tendon coil's nodes get the same positions and velocities (:func:`_tendon_state`).
    """
    n = options.segments
    q1, v1 = paper_to_qpos_qvel(pos, vel, params)
    lengths = segment_lengths(params, options)
    kind = coil_kind(params, options)
    if kind == "tendons":
        return _tendon_state(pos, vel, q1, v1, params, lengths, model)
    if kind == "tree":
        return _tree_state(pos, vel, params, lengths, model)
    ball_q, slide_q, ball_v, slide_v = _dof_layout(model, n)
    qpos = model.qpos0.copy()
    qvel = np.zeros(model.nv)
    scale = (params.l + q1[4]) / params.l
    qpos[ball_q[0] : ball_q[0] + 4] = q1[:4]
    qvel[ball_v[0] : ball_v[0] + 3] = v1[:3]
    for i in range(n):
        qpos[slide_q[i]] = lengths[i] * (scale - 1.0)
        qvel[slide_v[i]] = lengths[i] / params.l * v1[3]
    return qpos, qvel


def _joint_address(model: mujoco.MjModel, name: str) -> tuple[int, int]:
    """qpos and qvel address of the joint ``name``."""
    j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
    if j < 0:
        raise InputError(
            f"the model lacks the joint {name}; build it with build_model(params, options=...)"
        )
    return int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])


def _tendon_state(
    pos: Sequence[float],
    vel: Sequence[float],
    q1: NDArray,
    v1: NDArray,
    params: SpringParams,
    lengths: NDArray,
    model: mujoco.MjModel,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`real_state_to_qpos_qvel` of the tendon coil: node ``j`` at ``D_j / l`` of the
    way from the pivot to the bob, moving with ``D_j / l`` times its velocity; the bob on its
    ball and slide as the point mass (``q1, v1``: :func:`paper_to_qpos_qvel`)."""
    n = lengths.size
    depth = np.cumsum(lengths)
    qpos = model.qpos0.copy()
    qvel = np.zeros(model.nv)
    bob = np.asarray(pos, dtype=float) - np.array([0.0, 0.0, params.l])  # from the pivot
    v_bob = np.asarray(vel, dtype=float)
    on_ball = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"swing_{n}") >= 0
    for j in range(n - 1 if on_ball else n):
        frac = depth[j] / params.l
        for c, axis in enumerate("xyz"):
            qa, va = _joint_address(model, f"{axis}_{j + 1}")
            rest = 0.0 if axis != "z" else -depth[j]
            qpos[qa] = frac * bob[c] - rest
            qvel[va] = frac * v_bob[c]
    if not on_ball:  # pragma: no cover - the study's coil without the tilting inertia
        return qpos, qvel
    qa, va = _joint_address(model, f"swing_{n}")
    qs, vs = _joint_address(model, f"stretch_{n}")
    qpos[qa : qa + 4] = q1[:4]
    qvel[va : va + 3] = v1[:3]
    qpos[qs] = q1[4]
    qvel[vs] = v1[3]
    return qpos, qvel


def _tree_state(
    pos: Sequence[float],
    vel: Sequence[float],
    params: SpringParams,
    lengths: NDArray,
    model: mujoco.MjModel,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`real_state_to_qpos_qvel` of the tree tendon coil (``coil_model="tree"``): the
    frame's hinges ``tilt_x``, ``tilt_y`` and the bob's slide ``stretch_n`` put
    the bob at ``pos`` with ``vel``; node ``j`` sits on the frame's axis at ``D_j / l`` of the
    way to the bob (its slide ``z_j`` relative to its parent in the node tree), so it moves
    with ``D_j / l`` of the bob's velocity."""
    from swingspring_mj.core.real_spring.build import _node_tree

    n = lengths.size
    depth = np.concatenate([[0.0], np.cumsum(lengths)])
    p = np.asarray(pos, dtype=float) - np.array([0.0, 0.0, params.l])  # from the pivot
    v = np.asarray(vel, dtype=float)
    r = float(np.linalg.norm(p))
    # p = r (-sin b, sin a cos b, -cos a cos b): tilt_x = a about x, then tilt_y = b about y
    a = math.atan2(p[1], -p[2])
    b = math.atan2(-p[0], math.hypot(p[1], p[2]))
    sa, ca, sb, cb = math.sin(a), math.cos(a), math.sin(b), math.cos(b)
    jac = np.column_stack(
        [r * np.array([0.0, ca * cb, sa * cb]), r * np.array([-cb, -sa * sb, ca * sb]), p / r]
    )
    rates = np.linalg.solve(jac, v)
    qpos = model.qpos0.copy()
    qvel = np.zeros(model.nv)
    for name, q, dq in (("tilt_x", a, rates[0]), ("tilt_y", b, rates[1])):
        qa, va = _joint_address(model, name)
        qpos[qa], qvel[va] = q, dq
    qa, va = _joint_address(model, f"stretch_{n}")
    qpos[qa], qvel[va] = r - params.l, rates[2]
    for j, up in _node_tree(n - 1).items():
        qa, va = _joint_address(model, f"z_{j}")
        span = depth[j] - depth[up]  # the rest distance to the parent along the axis
        qpos[qa] = -span * (r / params.l - 1.0)
        qvel[va] = -span * rates[2] / params.l
    return qpos, qvel


def _omega_max(model: mujoco.MjModel) -> float:
    return fastest_mode(model)


def check_real_time_step(
    model: mujoco.MjModel,
    dt: float,
    options: SpringOptions,
    *,
    omega_max: float | None = None,
    period_z: float = PAPER_PARAMS.period_Z,
) -> float:
    """Refuse a time step that the fastest mode of the segmented coil makes unstable.

    The fastest small oscillation ``omega_max`` (from the linearisation about rest; pass it,
    rad/s, when already known) must have ``omega_max dt <= 1.8`` (explicit integrators go
    unstable at 2 to 2.83); ``period_z`` (s) is the vertical period, for the default step the
    message suggests. Returns ``omega_max`` in rad/s.
    """
    w = _omega_max(model) if omega_max is None else omega_max
    if w * dt > MAX_OMEGA_DT:
        limit = MAX_OMEGA_DT / w
        digits = 10.0 ** (math.floor(math.log10(limit)) - 2)
        limit = math.floor(limit / digits) * digits  # rounded down: the limit said is allowed
        raise InputError(
            f"time step dt = {dt:g} s is too coarse for the fastest mode of the "
            f"{options.segments}-segment coil (omega = {w:.4g} rad/s, period "
            f"{2 * math.pi / w:.3g} s): it needs dt <= {limit:.3g} s (leave dt unset for "
            f"the default, {default_real_time_step(w, DEFAULT_SAMPLE_DT, period_z):g} s at "
            "the default sampling), or fewer segments, or a heavier coil",
            parameter="dt",
        )
    return w


def default_real_time_step(
    omega_max: float, sample_dt: float, period_z: float = PAPER_PARAMS.period_Z
) -> float:
    """The time step of a segmented-coil run when none is given, s.

    The largest step that divides ``sample_dt`` (s) and is at most

    * :data:`SEGMENTED_DT` (2.5 ms) when that is at most ``T_Z / 300`` (``period_z``, s: the
      vertical period, 1 s for the paper's spring), else the point-mass model's 1.25 ms, or for
      a spring faster than ``T_Z = 0.375 s``, where that too would be coarser than ``T_Z / 300``,
      the largest ``1.25 ms / n`` that is not, and
    * ``MAX_OMEGA_DT / omega_max``, what the coil's fastest mode (``omega_max``, rad/s) allows.

    A light coil therefore gets, say, 2 ms rather than a halving to 1.25 ms. Deterministic: a
    function of the model and the sample interval only.
    """
    finest = period_z / SEGMENTED_STEPS_PER_PERIOD_Z
    if SEGMENTED_DT <= finest:
        wanted = SEGMENTED_DT
    else:  # 1.25 ms, or 1.25 ms / n <= T_Z / 300 below T_Z = 0.375 s (the same criterion)
        wanted = DEFAULT_DT / math.ceil(DEFAULT_DT / finest * (1.0 - 1e-12))
    if omega_max > 0.0:
        wanted = min(wanted, MAX_OMEGA_DT / omega_max)
    steps = max(1, math.ceil(sample_dt / wanted * (1.0 - 1e-12)))  # a whole number per sample
    if omega_max * (sample_dt / steps) > MAX_OMEGA_DT:  # the tolerance above, at the limit
        steps += 1
    return sample_dt / steps


# ---------------------------------------------------------------------------------- running
@dataclass(frozen=True, eq=False)
class RealRun:
    """A run of the real spring: the trajectory and what it does not carry.

    Attributes
    ----------
    trajectory : Trajectory
        Bob in paper coordinates, energy and angular momentum of the whole system.
    qpos, qvel : ndarray, shape (n, nq), (n, nv)
        The sampled MuJoCo states.
    power : ndarray, shape (n,)
        Power dissipated by the slide damping and the air, ``-(qfrc_damper + qfrc_fluid) . qvel``,
        W (>= 0).
    """

    trajectory: Trajectory
    qpos: NDArray[np.float64]
    qvel: NDArray[np.float64]
    power: NDArray[np.float64]


def _energy_power_lz(
    model: mujoco.MjModel, qpos: NDArray, qvel: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    e_rest = float(data.energy[0] + data.energy[1])
    ns = qpos.shape[0]
    energy = np.empty(ns)
    power = np.empty(ns)
    lz = np.empty(ns)
    m_tot = float(np.sum(model.body_mass))
    # the chain's bodies are one tree under body 1; the tendon coil's nodes hang from the
    # world, whose subtree holds them all
    tree = 1 if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, "segment_1") < 0 else 0
    for j in range(ns):
        data.qpos[:] = qpos[j]
        data.qvel[:] = qvel[j]
        mujoco.mj_forward(model, data)
        energy[j] = data.energy[0] + data.energy[1] - e_rest
        power[j] = -float(np.dot(data.qfrc_damper + data.qfrc_fluid, data.qvel))
        mujoco.mj_subtreeVel(model, data)
        com, v = data.subtree_com[tree], data.subtree_linvel[tree]
        lz[j] = data.subtree_angmom[tree][2] + m_tot * (com[0] * v[1] - com[1] * v[0])
    return energy, power, lz


def run_real_spring(
    states: InitialState | Sequence[InitialState] = PAPER_STATE,
    params: SpringParams = PAPER_PARAMS,
    options: SpringOptions = POINT_MASS,
    *,
    duration: float,
    dt: float | None = None,
    sample_dt: float = DEFAULT_SAMPLE_DT,
    integrator: str = "RK4",
    nthread: int | None = None,
    chunk_steps: int = 20_000,
) -> RealRun | list[RealRun]:
    """Run the real spring of ``options`` from one or many initial states.

    Parameters
    ----------
    states : InitialState or sequence of InitialState
        The bob's initial position and velocity in paper coordinates; the coil starts straight
        (see :func:`real_state_to_qpos_qvel`). A sequence returns a list.
    params : SpringParams
        Bob mass ``m``, equilibrium distance pivot-to-bob ``l``, gravity ``g``, stiffness ``k``.
    options : SpringOptions
        Coil, bob and losses (the point mass by default, with MuJoCo's energy).
    duration, dt, sample_dt : float
        Run length, time step and output interval, s (``sample_dt`` a multiple of ``dt``).
        ``dt=None`` is the model's 1.25 ms for a single segment, and for a segmented coil
        :func:`default_real_time_step` (2.5 ms unless the coil's fastest mode needs less).
    integrator : {"RK4", "Euler", "implicit", "implicitfast"}
        MuJoCo's integrator (the model's RK4 by default).
    nthread : int, optional
        Threads for a batch (default: all cores, at most one per state).
    chunk_steps : int
        Approximate steps per ``rollout`` call.

    Raises
    ------
    SwingSpringError
        On bad input, a time step too coarse for the coil, any MuJoCo warning, or divergence.
    """
    if integrator not in INTEGRATORS:
        raise InputError(
            f"integrator {integrator!r} is not known; choose one of {', '.join(INTEGRATORS)}"
        )
    single = isinstance(states, InitialState)
    state_list = [states] if single else list(states)
    if not state_list:
        raise InputError("no initial states given")
    sampling = Sampling.make(duration, sample_dt)
    for s in state_list:
        s.check_for(params)
    # the compute model: no visual tendon, no constraint stage, no energy in the steps (the
    # energy is computed from the kept states below: ~12 % of a step of the 16-segment coil)
    model, dt = _real_model(params, options, integrator, dt, sampling, compute=True)
    stride = sampling.steps_per_sample(dt)
    nthread = nthread or min(os.cpu_count() or 1, len(state_list))
    init = _initial_physics_states(model, params, options, state_list)

    # the one chunked rollout loop and chunk check, keeping the states at the samples
    install_warning_handler()
    samples, states_kept = rollout_chunks(
        model,
        init,
        sampling,
        stride,
        nthread,
        chunk_steps,
        chunk_checker(model, params),
        keep_states=True,
    )
    model.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)  # for the samples' energy
    settings = {
        **run_settings(dt, sampling, integrator, nthread),
        "spring_options": options.as_dict(),
        "coil_model": coil_kind(params, options),
        "angular_momentum_kind": ANGULAR_MOMENTUM_KIND,
    }
    own = _own_frequencies(model, params, options)
    out = [
        _real_run(model, params, s, sampling.times, samples[i], states_kept[i], settings, own)
        for i, s in enumerate(state_list)
    ]
    return out[0] if single else out


def _real_model(
    params: SpringParams,
    options: SpringOptions,
    integrator: str,
    dt: float | None,
    sampling: Sampling,
    *,
    compute: bool = False,
) -> tuple[mujoco.MjModel, float]:
    """The compiled real spring with its integrator and time step, and the step, s.

    ``dt=None`` resolves to :func:`default_real_time_step` for a segmented coil, else the
    point mass's :func:`~swingspring_mj.core._sampling.default_time_step` (the model's 1.25 ms;
    ``1.25 ms / n <= T_Z / 640`` on a spring with ``T_Z < 0.8 s``); any step is checked against
    ``T_Z / 20``, the sample interval and the coil's fastest mode. ``compute=True``: the
    engine's model without the viewer's parts
    (:func:`~swingspring_mj.core._model.strip_for_compute`).
    """
    if dt is not None:
        dt = check_time_step(dt, params)
        sampling.steps_per_sample(dt)
    point_step = default_time_step(params)  # 1.25 ms, or 1.25 ms / n <= T_Z / 640
    model = build_model(params, timestep=dt or point_step, options=options, compute=compute)
    model.opt.integrator = INTEGRATORS[integrator]
    omega_max = None if options.is_point_mass else _omega_max(model)
    if dt is None and options.segments > 1:
        dt = default_real_time_step(omega_max, sampling.sample_dt, params.period_Z)
    dt = check_time_step(dt or point_step, params)
    model.opt.timestep = dt
    if omega_max is not None:
        check_real_time_step(model, dt, options, omega_max=omega_max, period_z=params.period_Z)
    return model, dt


def _initial_physics_states(
    model: mujoco.MjModel,
    params: SpringParams,
    options: SpringOptions,
    states: Sequence[InitialState],
) -> NDArray[np.float64]:
    """MuJoCo's full-physics state of the straight coil for each bob state, shape (n, nstate)."""
    if options.is_point_mass:
        pairs = [paper_to_qpos_qvel(s.pos, s.vel, params) for s in states]
    else:
        pairs = [real_state_to_qpos_qvel(s.pos, s.vel, params, options, model) for s in states]
    return physics_states(model, pairs)


def _own_frequencies(
    model: mujoco.MjModel, params: SpringParams, options: SpringOptions
) -> OwnFrequencies | None:
    """The real spring's own swing and bounce frequencies, rad/s (not ``sqrt(g/l)``,
    ``sqrt(k/m)``): the measurement's pendular period and tuning. None for the point mass,
    whose parameters give them exactly."""
    if options.is_point_mass:
        return None
    modes = small_oscillations(params, options, model=model)
    return OwnFrequencies(swing_rad_s=modes.swing_rad_s, bounce_rad_s=modes.bounce_rad_s)


def _real_run(
    model: mujoco.MjModel,
    params: SpringParams,
    state: InitialState,
    t: NDArray[np.float64],
    samples: NDArray[np.float64],
    states_kept: NDArray[np.float64],
    settings: dict,
    own: OwnFrequencies | None,
) -> RealRun:
    """One state's :class:`RealRun` from its sensor samples (n, nsensordata) and kept
    full-physics states (n, nstate)."""
    sensors = sensor_slices(model)
    nq, nv = model.nq, model.nv
    # full-physics state = (time, qpos, qvel, act, ...)
    qpos = states_kept[:, 1 : 1 + nq]
    qvel = states_kept[:, 1 + nq : 1 + nq + nv]
    energy, power, lz = _energy_power_lz(model, qpos, qvel)
    equilibrium = np.array([0.0, 0.0, pivot_height(params) - params.l])
    traj = Trajectory(
        t=t,
        pos=samples[:, sensors["bob_pos"]] - equilibrium,
        vel=samples[:, sensors["bob_vel"]],
        energy=energy,
        angular_momentum=lz,
        engine="mujoco",
        params=params,
        initial_state=state,
        settings=settings,
        energy_kind=ENERGY_KIND,
        own_frequencies=own,
    )
    return RealRun(trajectory=traj, qpos=qpos.copy(), qvel=qvel.copy(), power=power)


def simulate_real_spring(
    states: InitialState | Sequence[InitialState] = PAPER_STATE,
    params: SpringParams = PAPER_PARAMS,
    options: SpringOptions = POINT_MASS,
    **kwargs,
) -> Trajectory | list[Trajectory]:
    """:func:`run_real_spring`, returning only the trajectory (or trajectories)."""
    runs = run_real_spring(states, params, options, **kwargs)
    if isinstance(runs, RealRun):
        return runs.trajectory
    return [r.trajectory for r in runs]
