"""Small-oscillation modes of the MuJoCo swinging spring and the tuning to build one.

:func:`small_oscillations` linearises the compiled MuJoCo model (point mass or real spring,
:class:`~swingspring_mj.core.real_spring.options.SpringOptions`) about its resting state: at zero
velocity the accelerations are ``qacc = -M^{-1} K dq`` to first order, so central finite
differences of MuJoCo's own ``qacc`` (``mj_forward``) in every degree of freedom give
``A = M^{-1} K`` and its eigenvalues are the squared angular frequencies. The hanging chain is
straight at rest, so by symmetry the swings in one vertical plane (the balls' rotations about
their local ``x`` axes) decouple from the stretches (the slides) to first order: the **swing**
mode is the slowest eigenvalue of the first block, the **bounce** (vertical) mode the slowest of
the second.

:func:`tune` answers a builder's first question: from the spring's stiffness, mass and
unstretched length and the bob's shape, which bob mass (or which stiffness for a given bob)
puts the bounce at twice the swing frequency. It root-finds the tuning ratio
``f_bounce / (2 f_swing) = 1`` of the linearised MuJoCo model; the equilibrium length follows
the bob mass, ``l = L0 + (m + M/2) g / k``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._model import build_model
from swingspring_mj.core._mujoco_gl import import_mujoco
from swingspring_mj.core._params import SpringParams, require_params
from swingspring_mj.core._schema import default_segments
from swingspring_mj.core._validate import positive_finite
from swingspring_mj.core.real_spring.geometry import equilibrium_length
from swingspring_mj.core.real_spring.options import POINT_MASS, SpringOptions

mujoco = import_mujoco()  # whatever MUJOCO_GL holds: computing needs no GL

__all__ = [
    "TUNE_EVALUATIONS",
    "Modes",
    "TuneResult",
    "continuum_vertical_omega",
    "fastest_mode",
    "linearisation_cost_s",
    "small_oscillations",
    "tune",
    "tune_keywords",
]

#: Linearisations a :func:`tune` typically takes: 11-15 for the root (brentq to 1e-12) and 3 for
#: the result and its slope (14 and 18 counted on 8-segment coils).
TUNE_EVALUATIONS = 18

# Relative finite-difference step: the accelerations are smooth; central differences at 1e-6
# have truncation ~1e-12 and round-off ~1e-10 relative.
_FD_EPS = 1e-6


def _qacc_jacobian(model: mujoco.MjModel, dofs: NDArray[np.int_] | None = None) -> NDArray:
    """``d qacc / d q`` at rest (``qpos0``, zero velocity) in the listed dofs (all by default)."""
    data = mujoco.MjData(model)
    nv = model.nv
    dofs = np.arange(nv) if dofs is None else np.asarray(dofs)
    jac = np.empty((dofs.size, dofs.size))
    dq = np.zeros(nv)
    for c, j in enumerate(dofs):
        cols = []
        for sign in (1.0, -1.0):
            dq[:] = 0.0
            dq[j] = sign * _FD_EPS
            qpos = model.qpos0.copy()
            mujoco.mj_integratePos(model, qpos, dq, 1.0)
            mujoco.mj_resetData(model, data)
            data.qpos[:] = qpos
            mujoco.mj_forward(model, data)
            cols.append(data.qacc[dofs].copy())
        jac[:, c] = (cols[0] - cols[1]) / (2.0 * _FD_EPS)
    return jac


def _planar_dofs(model: mujoco.MjModel) -> tuple[NDArray[np.int_], NDArray[np.int_]]:
    """qvel indices of the swing in the y-z plane (the balls' local-x rotations; the tendon
    coil's nodes' slides along y and the tree coil's hinge about x) and of the stretch (the
    slides along z), top to bottom; the slides along x (the other swing plane) are left out."""
    balls, slides = [], []
    for j in range(model.njnt):
        adr = int(model.jnt_dofadr[j])
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_BALL:
            balls.append(adr)  # rotation about the local x axis: swing in the y-z plane
        elif model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
            if np.abs(model.jnt_axis[j])[0] == 1.0:
                balls.append(adr)  # the tendon coil's frame tilting about x: the same plane
        elif model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE:
            axis = np.abs(model.jnt_axis[j])
            if axis[2] == 1.0:
                slides.append(adr)
            elif axis[1] == 1.0:
                balls.append(adr)  # a node on world slides: y is the same swing plane
    return np.array(balls), np.array(slides)


def _omegas(a: NDArray) -> NDArray[np.float64]:
    """Angular frequencies (ascending, rad/s) of the linearisation ``qacc = -a dq``.

    The eigenvalues of ``a`` carry an absolute rounding error of about ``eps * max(w^2)``: a
    stiff coil (bending modes 1e10 times the swing's ``w^2``) loses its slow swing in it. The
    eigenvalues of ``a^-1`` are accurate to ``eps * max(1/w^2)`` instead, so each mode is taken
    from whichever of the two is accurate for it: the inverse below the geometric mean of the
    extremes, the direct problem above.
    """
    w2 = np.sort(np.linalg.eigvals(a).real)
    if w2.size > 1 and w2[-1] > 0.0:
        inv = np.linalg.eigvals(np.linalg.inv(a)).real
        if np.all(inv > 0.0):  # a stable rest (the hanging spring): every w^2 > 0
            w2_slow = np.sort(1.0 / inv)
            slow = w2_slow < math.sqrt(w2_slow[0] * w2[-1])
            w2 = np.where(slow, w2_slow, w2)
    return np.sqrt(np.clip(w2, 0.0, None))


@dataclass(frozen=True)
class Modes:
    """Small-oscillation frequencies of the model about rest.

    Attributes
    ----------
    swing_rad_s, bounce_rad_s : float
        Slowest swing (pendular) and slowest bounce (vertical) angular frequencies, rad/s.
    swing_all_rad_s, bounce_all_rad_s : ndarray
        All planar swing and all axial frequencies, ascending, rad/s.
    coupling : float
        Largest swing-stretch entry of the linearisation relative to the largest entry (0 by
        symmetry; a check).
    """

    swing_rad_s: float
    bounce_rad_s: float
    swing_all_rad_s: NDArray[np.float64]
    bounce_all_rad_s: NDArray[np.float64]
    coupling: float

    @property
    def swing_hz(self) -> float:
        return self.swing_rad_s / (2.0 * math.pi)

    @property
    def bounce_hz(self) -> float:
        return self.bounce_rad_s / (2.0 * math.pi)

    @property
    def tuning(self) -> float:
        """``f_bounce / (2 f_swing)``: 1 at the 2:1:1 resonance."""
        return self.bounce_rad_s / (2.0 * self.swing_rad_s)


def small_oscillations(
    params: SpringParams, options: SpringOptions = POINT_MASS, *, model: mujoco.MjModel = None
) -> Modes:
    """Swing and bounce frequencies of the MuJoCo model of ``params`` and ``options``.

    ``model`` may be passed instead of being built (it must hang at rest in ``qpos0``).
    """
    if model is None:
        require_params(params)
        model = build_model(params, options=options)
    balls, slides = _planar_dofs(model)
    dofs = np.concatenate([balls, slides])
    a = -_qacc_jacobian(model, dofs)
    nb = balls.size
    swing = _omegas(a[:nb, :nb])
    bounce = _omegas(a[nb:, nb:])
    scale = float(np.max(np.abs(a)))
    coupling = float(max(np.max(np.abs(a[:nb, nb:])), np.max(np.abs(a[nb:, :nb])))) / scale
    return Modes(
        swing_rad_s=float(swing[0]),
        bounce_rad_s=float(bounce[0]),
        swing_all_rad_s=swing,
        bounce_all_rad_s=bounce,
        coupling=coupling,
    )


def linearisation_cost_s(params: SpringParams, options: SpringOptions = POINT_MASS) -> float:
    """Estimated seconds of one :func:`small_oscillations` of this spring's model: two forward
    evaluations per planar degree of freedom (the central differences), each timed on the
    built model (the best of three), plus the build itself. A coil of ``n`` segments has about
    ``2 n`` planar dofs and a forward evaluation grows faster than ``n^2`` (0.5, 2.4 and 12 ms
    at 32, 64 and 128 segments): 0.1 s, 0.9 s and 15 s; 256 segments about two minutes."""
    import time

    start = time.perf_counter()
    model = build_model(params, options=options)
    build = time.perf_counter() - start
    data = mujoco.MjData(model)
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        mujoco.mj_forward(model, data)
        best = min(best, time.perf_counter() - t0)
    balls, slides = _planar_dofs(model)
    return build + 2.0 * (balls.size + slides.size) * best


def fastest_mode(model: mujoco.MjModel) -> float:
    """Largest small-oscillation angular frequency of ``model`` about rest (all dofs), rad/s."""
    a = -_qacc_jacobian(model)
    return float(np.sqrt(max(float(np.max(np.linalg.eigvals(a).real)), 0.0)))


def continuum_vertical_omega(k: float, m: float, spring_mass: float) -> float:
    """Vertical angular frequency of a uniform massive spring with a tip mass, rad/s.

    The lowest root of ``beta tan(beta) = M / m`` with ``beta = omega sqrt(M / k)`` (the
    wave equation on the coil, fixed at the pivot, the tip mass as boundary condition); for
    ``M -> 0`` it is ``sqrt(k / (m + M/3))``, the familiar ``M/3`` rule.
    """
    if spring_mass == 0.0:
        return math.sqrt(k / m)
    ratio = spring_mass / m
    from scipy.optimize import brentq  # imported when needed: ~0.1 s

    beta = brentq(lambda b: b * math.tan(b) - ratio, 1e-12, math.pi / 2 - 1e-12, xtol=1e-15)
    return beta * math.sqrt(k / spring_mass)


@dataclass(frozen=True)
class TuneResult:
    """The tuned swinging spring (``as_json`` gives the ``tune --json`` object).

    Attributes
    ----------
    bob_mass_kg, stiffness_n_per_m : float
        The bob mass and spring stiffness of the resonant spring (one of them was solved for).
    point_mass_bob_mass_kg : float
        The paper's answer ``m = k L0 / (3 g)`` for the same stiffness (point mass, massless
        spring).
    swing_frequency_hz, bounce_frequency_hz : float
        The two mode frequencies of the tuned MuJoCo model, Hz.
    tuning_ratio : float
        ``f_bounce / (2 f_swing)`` of the tuned model (1 to the root finder's tolerance).
    ratio_per_gram : float
        Change of ``tuning_ratio`` per gram added to the bob, 1/g (negative: a heavier bob
        lowers the bounce more than the swing).
    equilibrium_length_m : float
        Pivot to bob centre at rest, m.
    rest_length_m, spring_mass_kg, gravity_m_s2 : float
        The inputs.
    solved_for : str
        ``"bob_mass"`` or ``"stiffness"``.
    """

    bob_mass_kg: float
    stiffness_n_per_m: float
    point_mass_bob_mass_kg: float
    swing_frequency_hz: float
    bounce_frequency_hz: float
    tuning_ratio: float
    ratio_per_gram: float
    equilibrium_length_m: float
    rest_length_m: float
    spring_mass_kg: float
    gravity_m_s2: float
    segments: int
    solved_for: str

    def params(self) -> SpringParams:
        """The tuned spring as :class:`SpringParams` (``l`` = pivot to bob centre)."""
        return SpringParams(
            m=self.bob_mass_kg,
            l=self.equilibrium_length_m,
            g=self.gravity_m_s2,
            k=self.stiffness_n_per_m,
        )

    def as_json(self) -> dict[str, float | int | str]:
        return asdict(self)


def _solve_bob_mass(
    off: Callable[[float], float], k: float, l0: float, g: float, big_m: float, xtol: float
) -> float:
    """The bob mass, kg, where ``off(m) = tuning - 1`` vanishes, bracketed about the
    point-mass rule ``k l0 / (3 g)`` (stiffness ``k`` N/m, rest length ``l0`` m, gravity ``g``
    m/s^2, coil ``big_m`` kg)."""
    m_pm = k * l0 / (3.0 * g)
    lo, hi = m_pm * 1e-2, m_pm * 10.0
    f_lo, f_hi = off(lo), off(hi)
    if f_lo < 0.0:
        raise InputError(
            f"no bob mass tunes this spring: with k = {k:g} N/m, L0 = {l0:g} m and a coil of "
            f"{big_m:g} kg even a bob of {lo:.3g} kg bounces at only "
            f"{2 * (f_lo + 1):.4g} x the swing frequency (2 needed); use a lighter or stiffer "
            "spring"
        )
    if f_hi > 0.0:
        raise InputError(
            f"no bob mass up to {hi:.3g} kg tunes this spring (ratio {2 * (f_hi + 1):.4g}); "
            "check the stiffness and the rest length"
        )
    from scipy.optimize import brentq  # imported when needed: ~0.1 s

    return brentq(off, lo, hi, xtol=xtol * m_pm, rtol=1e-14)


def _solve_stiffness(
    off: Callable[[float], float], m: float, l0: float, g: float, big_m: float, xtol: float
) -> float:
    """The stiffness, N/m, where ``off(k) = tuning - 1`` vanishes, bracketed about the
    point-mass rule ``3 m g / l0`` (bob ``m`` kg, the rest as :func:`_solve_bob_mass`)."""
    k_pm = 3.0 * m * g / l0
    lo, hi = k_pm * 0.1, k_pm * 100.0
    if off(lo) > 0.0 or off(hi) < 0.0:
        raise InputError(
            f"no stiffness between {lo:.3g} and {hi:.3g} N/m tunes a bob of {m:g} kg on a "
            f"coil of {big_m:g} kg and L0 = {l0:g} m; check the inputs"
        )
    from scipy.optimize import brentq  # imported when needed: ~0.1 s

    return brentq(off, lo, hi, xtol=xtol * k_pm, rtol=1e-14)


def tune_keywords(options: SpringOptions) -> dict[str, float | int | str]:
    """The keywords of :func:`tune` that a :class:`SpringOptions` sets: the coil (mass,
    segments, radius, bending stiffness, coil model) and the bob (radius, shape, height).

    The losses (air, damping) are not among them: the tuning is of the linearised, lossless
    model. The one place that maps options to ``tune`` (``swingspring tune``, ``swingspring
    monodromy --retune``), so a new option reaches every caller.
    """
    return {
        "spring_mass_kg": options.spring_mass_kg,
        "segments": options.segments,
        "bob_radius_m": options.bob_radius_m,
        "bob_shape": options.bob_shape,
        "bob_height_m": options.bob_height_m,
        "coil_radius_m": options.coil_radius_m,
        "bending_stiffness_nm_per_rad": options.bending_stiffness_nm_per_rad,
        "coil_model": options.coil_model,
    }


def tune(
    *,
    rest_length_m: float,
    stiffness_n_per_m: float | None = None,
    bob_mass_kg: float | None = None,
    spring_mass_kg: float = 0.0,
    segments: int | None = None,
    bob_radius_m: float = 0.0,
    bob_shape: str = "sphere",
    bob_height_m: float = 0.0,
    coil_radius_m: float = 0.02,
    bending_stiffness_nm_per_rad: float = 0.0,
    gravity_m_s2: float = 9.81,
    xtol: float = 1e-12,
    coil_model: str = "auto",
    progress: Callable[[int, float], None] | None = None,
) -> TuneResult:
    """The bob mass (or the stiffness) that makes a real spring resonant (``f_Z = 2 f_R``).

    Give the stiffness to solve for the bob mass, or the bob mass to solve for the stiffness.

    Parameters
    ----------
    rest_length_m : float
        Unstretched length of the coil ``L0``, m (to the bob's centre).
    stiffness_n_per_m, bob_mass_kg : float
        Exactly one of them: the other is solved for.
    spring_mass_kg : float
        Mass of the coil, kg.
    segments : int, optional
        Segments of the coil model (default 16 for a massive coil, else 1).
    bob_radius_m, bob_shape, bob_height_m, coil_radius_m, bending_stiffness_nm_per_rad, coil_model
        As in :class:`SpringOptions`.
    gravity_m_s2 : float
        Gravity, m/s^2.
    xtol : float
        Relative tolerance of the root on the solved quantity.
    progress : callable, optional
        Called after every linearisation with its number (from 1) and the tuning ratio it gave
        (about :data:`TUNE_EVALUATIONS` calls; each costs :func:`linearisation_cost_s`).

    Raises
    ------
    SwingSpringError
        On bad input, or when no bob mass can tune the spring (a coil so heavy that even a
        massless bob bounces below twice the swing frequency).
    """
    l0 = positive_finite(rest_length_m, "rest length L0", "m", parameter="rest_length_m")
    g = positive_finite(gravity_m_s2, "gravity g", "m/s^2", parameter="gravity_m_s2")
    if (stiffness_n_per_m is None) == (bob_mass_kg is None):
        raise InputError(
            "give exactly one of the stiffness k (to find the bob mass) and the bob mass m (to "
            "find the stiffness)",
            parameter="stiffness_n_per_m",
        )
    if segments is None:
        spring_mass_kg = SpringOptions(spring_mass_kg=spring_mass_kg).spring_mass_kg  # checked
        segments = default_segments(spring_mass_kg)
    options = SpringOptions(
        spring_mass_kg=spring_mass_kg,
        segments=segments,
        bob_radius_m=bob_radius_m,
        bob_shape=bob_shape,
        bob_height_m=bob_height_m,
        coil_radius_m=coil_radius_m,
        bending_stiffness_nm_per_rad=bending_stiffness_nm_per_rad,
        coil_model=coil_model,
    )
    big_m = options.spring_mass_kg

    def spring(m: float, k: float) -> SpringParams:
        return SpringParams(m=m, l=equilibrium_length(l0, m, g, k, big_m), g=g, k=k)

    count = [0]

    def tuning(m: float, k: float) -> float:
        params = spring(m, k)
        modes = small_oscillations(params, options)
        if not modes.swing_rad_s > 0.0:  # was a ZeroDivisionError
            raise InputError(
                f"MuJoCo's model of this spring has no swing (bob {m:.3g} kg, l = {params.l:.3g} "
                f"m, k = {k:g} N/m): it is too small for the model, whose bob keeps an inertia "
                "of at least 1e-13 kg m^2 (the least MuJoCo steps); give a larger rest length "
                f"L0 (now {l0:g} m) or a heavier bob (a stiffer spring)",
                parameter="rest_length_m",
            )
        ratio = modes.tuning
        count[0] += 1
        if progress is not None:
            progress(count[0], ratio)
        return ratio

    if stiffness_n_per_m is not None:
        k = positive_finite(stiffness_n_per_m, "stiffness k", "N/m", parameter="stiffness_n_per_m")
        m = _solve_bob_mass(lambda x: tuning(x, k) - 1.0, k, l0, g, big_m, xtol)
        solved = "bob_mass"
    else:
        m = positive_finite(bob_mass_kg, "bob mass m", "kg", parameter="bob_mass_kg")
        k = _solve_stiffness(lambda x: tuning(m, x) - 1.0, m, l0, g, big_m, xtol)
        solved = "stiffness"
    params = spring(m, k)
    modes = small_oscillations(params, options)
    dm = 1e-4 * m
    slope = (tuning(m + dm, k) - tuning(m - dm, k)) / (2.0 * dm)  # per kg
    return TuneResult(
        bob_mass_kg=m,
        stiffness_n_per_m=k,
        point_mass_bob_mass_kg=k * l0 / (3.0 * g),
        swing_frequency_hz=modes.swing_hz,
        bounce_frequency_hz=modes.bounce_hz,
        tuning_ratio=modes.tuning,
        ratio_per_gram=slope * 1e-3,
        equilibrium_length_m=params.l,
        rest_length_m=l0,
        spring_mass_kg=big_m,
        gravity_m_s2=g,
        segments=options.segments,
        solved_for=solved,
    )
