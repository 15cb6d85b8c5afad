"""A real swinging spring: massive coil, finite bob, losses, built with ``MjSpec``.

:class:`SpringOptions` describes what the paper's idealisation leaves out; ``SpringOptions()``
(all defaults) is the point mass on a massless, lossless spring, and the model built with it is
the unchanged ``models/swinging_spring.xml`` (bit for bit). Anything else is built by
:func:`apply_spring_options`, which replaces the one body of the XML by a chain:

Massive coil
    The coil of mass ``M`` (``spring_mass_kg``) is cut into ``n`` segments (``segments``). Each
    segment is a body whose frame starts at its top node, with a ball joint there (bending) and
    a slide joint along its own axis (stretch, stiffness ``n k`` so the chain's series stiffness
    is ``k``, damping ``n c`` for the same reason). The masses are the lumped-mass (trapezoid)
    discretisation of a uniform rod: ``M / n`` at every inner node and ``M / (2 n)`` at the end
    node, added to the bob (the half at the pivot does not move). This placement makes the
    chain's axial eigenfrequencies converge to the continuum's at ``O(1/n^2)``; putting the
    whole ``M/n`` of every segment at its lower end converges at ``O(1/n)`` only. Each node
    mass carries the rotary inertia of a ring of the coil radius ``r_c`` (``coil_radius_m``):
    ``mu r_c^2`` about the axis, ``mu r_c^2 / 2`` across it.
Equilibrium
    Segment ``i`` (from the top) carries the weight below it, ``T_i = g sum_{j >= i} mu_j``, so
    its equilibrium length is ``L0/n + T_i/(n k)``: the hanging coil is stretched non-uniformly.
    Each slide's ``springref`` is set so that ``s = 0`` is that length; the whole chain then
    hangs at rest in ``qpos0``. The total stretch sums exactly to ``(m + M/2) g / k``, so the
    equilibrium distance pivot-to-bob-centre is ``l = L0 + (m + M/2) g / k``.
Bending
    ``bending_stiffness_nm_per_rad`` is the coil's bending stiffness as a whole, ``B / L`` (a
    moment per radian of uniform bend); each of the ``n - 1`` inner ball joints gets ``n`` times
    it (joints in series, like the slides). The joint at the pivot stays free. Zero is a chain
    that bends freely; a large value is the rigid-bending limit (a physical pendulum).
Finite bob
    A sphere (or an upright cylinder) of radius ``bob_radius_m`` and mass ``m``, centred on the
    end of the coil at ``bob_site``, with its real inertia (``2/5 m r^2``; cylinder
    ``m (3 r^2 + h^2) / 12`` across, ``m r^2 / 2`` along the axis). Zero radius is the point
    mass of the paper.
Losses
    Air (``air_density_kg_m3``, ``air_viscosity_pa_s``; :data:`STANDARD_AIR`) acts through
    MuJoCo's ellipsoid fluid model on the bob's geom (its real shape) and, for a massive coil,
    on one cylinder geom of radius ``r_c`` per inner node, covering the coil between the
    midpoints of the two segments that meet there. ``damping_ns_per_m`` is the internal damping
    of the whole spring (force per unit stretch rate), ``n`` times it on every slide.

The parameters keep their meaning (:class:`~swingspring_mj.core._params.SpringParams`): ``m`` is the
bob's mass, ``k`` the whole spring's stiffness, ``g`` gravity, and ``l`` the equilibrium distance
from the pivot to the bob's centre. For a massive coil ``params.l0 = l - m g / k`` is *not* the
coil's unstretched length; that is :func:`rest_length` ``= l - (m + M/2) g / k``. Paper
coordinates are unchanged: the bob (``bob_site``, sensors ``bob_pos``/``bob_vel``) from its
equilibrium point, ``l`` below the pivot, ``z`` up.

:func:`simulate_real_spring` runs such a model with ``mujoco.rollout`` in chunks and returns the
same :class:`~swingspring_mj.Trajectory` as the point-mass engine, with MuJoCo's own
energy and the total angular momentum of the system (the exact engine's formulas are for the
point mass only); :func:`run_real_spring` also returns the states and the dissipated power.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError, RunFailed
from swingspring_mj.core._model import build_model, pivot_height
from swingspring_mj.core._mujoco_gl import import_mujoco
from swingspring_mj.core._options import POINT_MASS, SpringOptions
from swingspring_mj.core._params import PAPER_PARAMS, SpringParams
from swingspring_mj.core._sampling import DEFAULT_DT, DEFAULT_SAMPLE_DT, Sampling, check_time_step
from swingspring_mj.core._schema import INTEGRATORS as INTEGRATOR_NAMES
from swingspring_mj.core._schema import MAX_SEGMENTS, STANDARD_AIR
from swingspring_mj.core._state import PAPER_STATE, InitialState, paper_to_qpos_qvel
from swingspring_mj.core._trajectory import Trajectory

mujoco = import_mujoco()  # whatever MUJOCO_GL holds: computing needs no GL

__all__ = [
    "INTEGRATORS",
    "MAX_OMEGA_DT",
    "MAX_SEGMENTS",
    "SEGMENTED_DT",
    "STANDARD_AIR",
    "RealRun",
    "SpringOptions",
    "apply_spring_options",
    "check_real_time_step",
    "coil_points",
    "default_real_time_step",
    "equilibrium_length",
    "node_masses",
    "real_state_to_qpos_qvel",
    "rest_length",
    "run_real_spring",
    "segment_lengths",
    "simulate_real_spring",
]

_ENUM_NAMES = {
    "Euler": "mjINT_EULER",
    "implicit": "mjINT_IMPLICIT",
    "implicitfast": "mjINT_IMPLICITFAST",
    "RK4": "mjINT_RK4",
}
INTEGRATORS = {name: getattr(mujoco.mjtIntegrator, _ENUM_NAMES[name]) for name in INTEGRATOR_NAMES}
"""MuJoCo's integrators (the names of :data:`~swingspring_mj.core._schema.INTEGRATORS`, as its
XML spells them) -> its enum."""

ENERGY_KIND = (
    "MuJoCo's data.energy (gravity + joint springs + kinetic) of the whole model (coil, bob) "
    "relative to the resting chain"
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
_DIVERGED_IN_L = 100.0
_STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS


# ------------------------------------------------------------------------------ the geometry
def node_masses(params: SpringParams, options: SpringOptions) -> NDArray[np.float64]:
    """Mass at nodes ``1..n`` (node ``n`` carries the bob), kg, shape (n,).

    The trapezoid (lumped-mass) rule of a uniform coil: ``M/n`` inside, ``M/(2n)`` at the end.
    """
    n = options.segments
    mu = np.full(n, options.spring_mass_kg / n)
    mu[-1] = params.m + options.spring_mass_kg / (2 * n)
    return mu


def rest_length(params: SpringParams, options: SpringOptions) -> float:
    """Unstretched length of the coil ``L0 = l - (m + M/2) g / k``, m."""
    return params.l - (params.m + 0.5 * options.spring_mass_kg) * params.g / params.k


def equilibrium_length(
    rest_length_m: float, m: float, g: float, k: float, spring_mass_kg: float = 0.0
) -> float:
    """Equilibrium distance pivot-to-bob ``l = L0 + (m + M/2) g / k`` of a hanging coil, m."""
    return rest_length_m + (m + 0.5 * spring_mass_kg) * g / k


def _check_geometry(params: SpringParams, options: SpringOptions) -> float:
    l0 = rest_length(params, options)
    if l0 <= 0.0:
        raise InputError(
            f"the coil's unstretched length L0 = l - (m + M/2) g / k = {l0:.6g} m is not positive "
            f"for l = {params.l:g} m, m = {params.m:g} kg, M = {options.spring_mass_kg:g} kg, "
            f"k = {params.k:g} N/m: the coil cannot hang that long; use a longer length l, a "
            "stiffer spring k or a lighter coil"
        )
    if options.bob_radius_m >= 0.5 * params.l:
        raise InputError(
            f"bob radius {options.bob_radius_m:g} m is too large: it must be below l/2 = "
            f"{0.5 * params.l:.4g} m (l = {params.l:.4g} m, pivot to bob centre), else the bob "
            "reaches the pivot; give a smaller bob radius",
            parameter="bob_radius_m",
        )
    return l0


def segment_lengths(params: SpringParams, options: SpringOptions) -> NDArray[np.float64]:
    """Equilibrium lengths of the segments from the top, m, shape (n,); they sum to ``l``."""
    l0 = _check_geometry(params, options)
    n = options.segments
    tension = params.g * np.cumsum(node_masses(params, options)[::-1])[::-1]
    return l0 / n + tension / (n * params.k)


def _first(current, value: float):
    """``value`` in the form of the spec attribute ``current`` (a scalar, or a vector whose
    first entry is the linear coefficient and the rest zero)."""
    arr = np.zeros_like(np.asarray(current, dtype=float))
    if arr.ndim == 0:
        return float(value)
    arr.flat[0] = value
    return arr


def apply_spring_options(spec: mujoco.MjSpec, params: SpringParams, options: SpringOptions) -> None:
    """Replace the point mass of a swinging-spring ``spec`` by the real spring of ``options``.

    ``spec`` must come from :func:`swingspring_mj.core._model.build_spec` for ``params`` (pivot at
    ``2 l``); it is edited in place: the body ``bob`` and the tendon ``spring_coil`` are
    replaced by the segmented chain (bodies ``coil_1..coil_{n-1}`` and ``bob``, joints
    ``ball_i``/``slide_i``, node sites ``node_i``, the last one ``bob_site``), the tendon
    ``spring_coil`` from the pivot to the bob again, and the sensors ``bob_pos``/``bob_vel``
    on the new ``bob_site``. :func:`coil_points` gives the polyline of the segmented coil for
    a renderer.
    """
    lengths = segment_lengths(params, options)
    mu = node_masses(params, options)
    n = options.segments
    height = pivot_height(params)
    rc = options.coil_radius_m
    spec.delete(spec.tendon("spring_coil"))
    spec.delete(spec.body("bob"))
    if options.has_air:
        spec.option.density = options.air_density_kg_m3
        spec.option.viscosity = options.air_viscosity_pa_s
    parent = spec.worldbody
    for i in range(n):
        last = i == n - 1
        body = parent.add_body(
            name="bob" if last else f"coil_{i + 1}",
            pos=[0.0, 0.0, height] if i == 0 else [0.0, 0.0, -lengths[i - 1]],
            childclass="swinging_spring",
        )
        ball = body.add_joint(name=f"ball_{i + 1}", type=mujoco.mjtJoint.mjJNT_BALL)
        if i > 0:
            ball.stiffness = _first(ball.stiffness, n * options.bending_stiffness_nm_per_rad)
        slide = body.add_joint(
            name=f"slide_{i + 1}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0.0, 0.0, -1.0]
        )
        slide.stiffness = _first(slide.stiffness, n * params.k)
        slide.springref = rest_length(params, options) / n - lengths[i]
        slide.damping = _first(slide.damping, n * options.damping_ns_per_m)
        node = np.array([0.0, 0.0, -lengths[i]])
        coil_mu = options.spring_mass_kg / (2 * n if last else n)
        ring = coil_mu * rc**2 * np.array([0.5, 0.5, 1.0])
        if last:
            if options.bob_radius_m > 0.0:
                inertia = options.bob_inertia(params.m) + ring
            else:
                inertia = np.full(3, 1e-12 * params.m * params.l**2) + ring
        else:
            inertia = ring
        body.explicitinertial = True
        body.mass = float(mu[i])
        body.ipos = node
        body.inertia = inertia
        body.add_site(
            name="bob_site" if last else f"node_{i + 1}",
            pos=node,
            size=[0.01 if last else 0.005, 0, 0],
            rgba=[1, 1, 1, 1] if last else [0.2, 0.45, 0.85, 1],
        )
        if last:
            _add_bob_geom(body, node, params, options)
        elif options.has_air:
            # the coil between the midpoints of the segments above and below this node
            half = 0.25 * (lengths[i] + lengths[i + 1])
            coil = body.add_geom(
                name=f"coil_drag_{i + 1}",
                type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                pos=node,
                size=[rc, half, 0.0],
                rgba=[0.2, 0.45, 0.85, 0.25],
            )
            coil.fluid_ellipsoid = 1.0
        parent = body
    # The drawn spring stays the pivot-to-bob tendon of the XML: a tendon through every node
    # would cost ~20 % of each step (its moment arms span all dofs). The segmented coil is
    # drawn from the node sites instead (coil_points).
    tendon = spec.add_tendon(name="spring_coil", width=0.008, rgba=[0.2, 0.45, 0.85, 1])
    tendon.wrap_site("pivot")
    tendon.wrap_site("bob_site")
    # deleting the bob deleted the sensors on its site: the same two again, on the new one
    for name, kind in (
        ("bob_pos", mujoco.mjtSensor.mjSENS_FRAMEPOS),
        ("bob_vel", mujoco.mjtSensor.mjSENS_FRAMELINVEL),
    ):
        old = spec.sensor(name)
        if old is not None:
            spec.delete(old)
        spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname="bob_site")


def _add_bob_geom(
    body: mujoco.MjsBody, node: NDArray, params: SpringParams, options: SpringOptions
) -> None:
    r = options.bob_radius_m
    if r == 0.0:
        body.add_geom(
            name="bob_sphere",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            pos=node,
            size=[0.05 * params.l, 0, 0],
            rgba=[0.85, 0.25, 0.15, 1],
        )
        return
    if options.bob_shape == "sphere":
        geom = body.add_geom(
            name="bob_sphere", type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=node, size=[r, 0, 0]
        )
    else:
        geom = body.add_geom(
            name="bob_sphere",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            pos=node,
            size=[r, 0.5 * options.bob_height, 0],
        )
    geom.rgba = [0.85, 0.25, 0.15, 1]
    if options.has_air:
        geom.fluid_ellipsoid = 1.0


def coil_points(model: mujoco.MjModel, data: mujoco.MjData) -> NDArray[np.float64]:
    """World positions of the pivot, the coil's nodes and the bob, m, shape (n + 1, 3).

    The polyline of the segmented coil after ``mj_kinematics``/``mj_forward`` (for a renderer);
    for the point-mass model it is the pivot and the bob.
    """
    names = ["pivot"]
    i = 1
    while mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"node_{i}") >= 0:
        names.append(f"node_{i}")
        i += 1
    names.append("bob_site")
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name) for name in names]
    return np.array([data.site_xpos[j] for j in ids])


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
    With one segment this is :func:`~swingspring_mj.core._state.paper_to_qpos_qvel`.
    """
    n = options.segments
    q1, v1 = paper_to_qpos_qvel(pos, vel, params)
    lengths = segment_lengths(params, options)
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


def _omega_max(model: mujoco.MjModel) -> float:
    from swingspring_mj.core._tune import fastest_mode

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
      vertical period, 1 s for the paper's spring), else the point-mass default 1.25 ms (a
      faster spring is stepped as finely as the point mass is), and
    * ``MAX_OMEGA_DT / omega_max``, what the coil's fastest mode (``omega_max``, rad/s) allows.

    A light coil therefore gets, say, 2 ms rather than a halving to 1.25 ms. Deterministic: a
    function of the model and the sample interval only.
    """
    wanted = SEGMENTED_DT if SEGMENTED_DT <= period_z / SEGMENTED_STEPS_PER_PERIOD_Z else DEFAULT_DT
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


def _sensor_slices(model: mujoco.MjModel) -> dict[str, slice]:
    out = {}
    for name in ("bob_pos", "bob_vel"):
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
        adr, dim = int(model.sensor_adr[sid]), int(model.sensor_dim[sid])
        out[name] = slice(adr, adr + dim)
    return out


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
    for j in range(ns):
        data.qpos[:] = qpos[j]
        data.qvel[:] = qvel[j]
        mujoco.mj_forward(model, data)
        energy[j] = data.energy[0] + data.energy[1] - e_rest
        power[j] = -float(np.dot(data.qfrc_damper + data.qfrc_fluid, data.qvel))
        mujoco.mj_subtreeVel(model, data)
        com, v = data.subtree_com[1], data.subtree_linvel[1]
        lz[j] = data.subtree_angmom[1][2] + m_tot * (com[0] * v[1] - com[1] * v[0])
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
    model, dt = _real_model(params, options, integrator, dt, sampling)
    stride = sampling.steps_per_sample(dt)
    # the energy is recomputed from the kept states below: the rollout need not fill it
    # (~12 % of a step of the 16-segment coil); it does not change the dynamics
    energy_bit = int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    model.opt.enableflags &= ~energy_bit
    nthread = nthread or min(os.cpu_count() or 1, len(state_list))
    init = _initial_physics_states(model, params, options, state_list)

    # the chunked rollout loop of the point-mass engine, keeping the states at the samples
    from swingspring_mj.core._mujoco_engine import rollout_chunks, run_settings

    samples, states_kept = rollout_chunks(
        model,
        init,
        sampling,
        stride,
        nthread,
        chunk_steps,
        _chunk_checker(params),
        keep_states=True,
    )
    model.opt.enableflags |= energy_bit
    settings = {
        **run_settings(dt, sampling, integrator, nthread),
        "spring_options": options.as_dict(),
        "angular_momentum_kind": ANGULAR_MOMENTUM_KIND,
        **_own_frequencies(model, params, options),
    }
    out = [
        _real_run(model, params, s, sampling.times, samples[i], states_kept[i], settings)
        for i, s in enumerate(state_list)
    ]
    return out[0] if single else out


def _real_model(
    params: SpringParams,
    options: SpringOptions,
    integrator: str,
    dt: float | None,
    sampling: Sampling,
) -> tuple[mujoco.MjModel, float]:
    """The compiled real spring with its integrator and time step, and the step, s.

    ``dt=None`` resolves to :func:`default_real_time_step` for a segmented coil, else the
    model's 1.25 ms; any step is checked against ``T_Z / 20``, the sample interval and the
    coil's fastest mode.
    """
    if dt is not None:
        dt = check_time_step(dt, params)
        sampling.steps_per_sample(dt)
    model = build_model(params, timestep=dt or DEFAULT_DT, options=options)
    model.opt.integrator = INTEGRATORS[integrator]
    omega_max = None if options.is_point_mass else _omega_max(model)
    if dt is None and options.segments > 1:
        dt = default_real_time_step(omega_max, sampling.sample_dt, params.period_Z)
    dt = check_time_step(dt or DEFAULT_DT, params)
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
    init = np.empty((len(states), mujoco.mj_stateSize(model, _STATE_SPEC)))
    scratch = mujoco.MjData(model)
    for i, s in enumerate(states):
        if options.is_point_mass:
            qpos, qvel = paper_to_qpos_qvel(s.pos, s.vel, params)
        else:
            qpos, qvel = real_state_to_qpos_qvel(s.pos, s.vel, params, options, model)
        mujoco.mj_resetData(model, scratch)
        scratch.qpos[:] = qpos
        scratch.qvel[:] = qvel
        mujoco.mj_getState(model, scratch, init[i], _STATE_SPEC)
    return init


def _chunk_checker(params: SpringParams):
    """The per-chunk check of a real-spring rollout: any MuJoCo warning, or divergence."""
    limit = _DIVERGED_IN_L * params.l + pivot_height(params)

    def check_chunk(datas, state_buf, nstep, block, t_reached) -> None:
        for data in datas:
            for wi, w in enumerate(data.warning):
                if w.number > 0:
                    raise RunFailed(
                        f"MuJoCo raised warning {mujoco.mjtWarning(wi).name} before t = "
                        f"{t_reached:g} s; the run is not trustworthy (try a smaller time step dt)",
                        parameter="dt",
                    )
        if not np.all(np.isfinite(block)) or np.any(np.abs(block) > limit):
            raise RunFailed(
                f"the MuJoCo run diverged before t = {t_reached:g} s (non-finite or runaway "
                "state); try a smaller time step dt or a smaller initial state",
                parameter="dt",
            )

    return check_chunk


def _own_frequencies(
    model: mujoco.MjModel, params: SpringParams, options: SpringOptions
) -> dict[str, float]:
    """The real spring's own swing and bounce frequencies, rad/s (``swing_rad_s``,
    ``bounce_rad_s``; not ``sqrt(g/l)``, ``sqrt(k/m)``): the measurement's pendular period and
    tuning. Empty for the point mass, whose parameters give them exactly."""
    if options.is_point_mass:
        return {}
    from swingspring_mj.core._tune import small_oscillations

    modes = small_oscillations(params, options, model=model)
    return {"swing_rad_s": modes.swing_rad_s, "bounce_rad_s": modes.bounce_rad_s}


def _real_run(
    model: mujoco.MjModel,
    params: SpringParams,
    state: InitialState,
    t: NDArray[np.float64],
    samples: NDArray[np.float64],
    states_kept: NDArray[np.float64],
    settings: dict,
) -> RealRun:
    """One state's :class:`RealRun` from its sensor samples (n, nsensordata) and kept
    full-physics states (n, nstate)."""
    sensors = _sensor_slices(model)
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
