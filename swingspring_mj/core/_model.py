"""The MJCF swinging spring: locating, building with other parameters, reading back.

``models/swinging_spring.xml`` holds the paper's case. :func:`build_model` edits it through
``mujoco.MjSpec`` for other parameters (never by string templating), and
:func:`params_from_model` reads ``m, l, g, k`` back from a compiled ``MjModel`` so that the
equations the other engines use cannot drift from what MuJoCo simulates.
"""

from __future__ import annotations

import copy
import functools
import math
from importlib import resources
from pathlib import Path

import numpy as np

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._mujoco_gl import import_mujoco
from swingspring_mj.core._params import PAPER_PARAMS, SpringParams, require_params
from swingspring_mj.core._state import PAPER_STATE, paper_to_qpos_qvel
from swingspring_mj.core.real_spring.build import apply_spring_options
from swingspring_mj.core.real_spring.geometry import PIVOT_HEIGHT_IN_L, pivot_height

mujoco = import_mujoco()  # whatever MUJOCO_GL holds: computing needs no GL


__all__ = [
    "BOB_INERTIA_IN_ML2",
    "BOB_INERTIA_MIN",
    "MODEL_DIR",
    "MODEL_PATH",
    "PIVOT_HEIGHT_IN_L",
    "SCENE_PATH",
    "bob_inertia",
    "build_model",
    "build_spec",
    "model_path",
    "params_from_model",
    "pivot_height",
    "strip_for_compute",
]


def _model_dir() -> Path:
    # the MJCF files are package data of swingspring_mj.models (the repository's models/ folder,
    # mapped into the package by pyproject.toml), so a wheel finds them from any folder
    return Path(str(resources.files("swingspring_mj.models")))


MODEL_DIR = _model_dir()
MODEL_PATH = MODEL_DIR / "swinging_spring.xml"
SCENE_PATH = MODEL_DIR / "scene.xml"


def model_path(*, scene: bool = False) -> Path:
    """Path of the shipped MJCF file: the bare spring, or with ``scene=True`` the scene that
    includes it (floor, light, cameras; for ``python -m mujoco.viewer --mjcf PATH``)."""
    return SCENE_PATH if scene else MODEL_PATH


# MuJoCo refuses moving bodies lighter than mjMINVAL; keep the same margin as for the inertia
_MASS_MIN = 100.0 * mujoco.mjMINVAL

BOB_INERTIA_IN_ML2 = 1e-12
"""The bob is a point mass; MuJoCo needs a non-zero inertia, which is set to this fraction of
the pendular moment ``m l^2`` (the XML's 1e-12 kg m^2 for the paper's case)."""

BOB_INERTIA_MIN = 100.0 * mujoco.mjMINVAL
"""Floor of the bob's inertia, kg m^2: MuJoCo refuses moving bodies with an inertia below
``mjMINVAL`` (1e-15), so the inertia never goes below 100 times that (a margin against
rounding in the compiler). Above the floor (``m l^2 > 0.1 kg m^2``) the inertia changes the
pendular moment by 1e-12 relative; below it by ``1e-13 / (m l^2)``, e.g. 1e-9 for a 10 g bob on
a 10 cm spring and 1e-6 only from ``m l^2 = 1e-7 kg m^2`` (1 g on 1 cm) down."""


def bob_inertia(params: SpringParams) -> float:
    """Diagonal inertia of the bob about its centre, kg m^2: ``1e-12 m l^2``, at least 1e-13."""
    return max(BOB_INERTIA_IN_ML2 * params.m * params.l**2, BOB_INERTIA_MIN)


def _check_model_file(path: Path) -> None:
    if not path.is_file():
        raise InputError(
            f"model file {path} not found: the installation of swingspring_mj is incomplete "
            "(its package data swingspring_mj/models is missing); reinstall the package"
        )


def build_spec(
    params: SpringParams = PAPER_PARAMS,
    *,
    scene: bool = False,
    options=None,
    compute: bool = False,
) -> mujoco.MjSpec:
    """The swinging spring (or its scene) as an ``MjSpec`` set to ``params``.

    Every number derived from ``m, l, g, k`` is set here with the rule the XML comments state:
    pivot at ``2 l``, point mass ``l`` below the body origin, slide ``stiffness = k`` and
    ``springref = l0 - l = -m g / k`` so that ``s = 0`` is the equilibrium; the keyframe
    ``"paper"`` becomes the paper's initial state converted for ``params``.

    ``compute=True`` is the model the engines step (:func:`strip_for_compute`): the same
    physics without what only a viewer needs.
    """
    require_params(params)
    path = SCENE_PATH if scene else MODEL_PATH
    _check_model_file(path)
    if params.m < _MASS_MIN:
        raise InputError(
            f"mass m = {params.m:g} kg is below the {_MASS_MIN:g} kg MuJoCo can simulate (its "
            f"floor mjMINVAL = {mujoco.mjMINVAL:g}, with a margin); scale the problem to larger "
            "units or use the exact engine",
            parameter="m",
        )
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # MuJoCo's parser raises ValueError (and others) with its text
        raise InputError(f"MuJoCo cannot read the model file {path}: {exc}") from None
    spec.option.gravity = np.array([0.0, 0.0, -params.g])
    height = pivot_height(params)
    spec.site("pivot").pos = np.array([0.0, 0.0, height])
    spec.geom("pivot_mount").pos = np.array([0.0, 0.0, height + 0.02])
    bob = spec.body("bob")
    bob.pos = np.array([0.0, 0.0, height])
    bob.mass = params.m
    bob.ipos = np.array([0.0, 0.0, -params.l])
    bob.inertia = np.full(3, bob_inertia(params))
    spec.site("bob_site").pos = np.array([0.0, 0.0, -params.l])
    spec.geom("bob_sphere").pos = np.array([0.0, 0.0, -params.l])
    spec.geom("bob_sphere").size = np.array([0.05 * params.l, 0.0, 0.0])
    spring = spec.joint("spring")
    stiffness = np.zeros_like(np.asarray(spring.stiffness, dtype=float))
    stiffness.flat[0] = params.k
    spring.stiffness = stiffness if stiffness.ndim else float(params.k)
    spring.springref = params.l0 - params.l
    # the viewer's "paper" keyframe: the paper's state (in m, m/s) for these parameters (the XML
    # holds it for the paper's); "rest" (s = 0, nothing moving) holds for any parameters
    key = spec.key("paper")
    key.qpos, key.qvel = paper_to_qpos_qvel(PAPER_STATE.pos, PAPER_STATE.vel, params)
    if scene:
        # the scene's cameras scale with the length (see scene.xml)
        spec.camera("side").pos = np.array([0.0, -3.2 * params.l, 1.25 * params.l])
        spec.camera("top").pos = np.array([0.0, 0.0, 4.2 * params.l])
    if options is not None and not options.is_point_mass:  # a real spring (SpringOptions)
        apply_spring_options(spec, params, options)
    if compute:
        strip_for_compute(spec)
    return spec


#: The tendon the viewer draws from the pivot to the bob; it has no stiffness or damping.
VISUAL_TENDON = "spring_coil"


def strip_for_compute(spec: mujoco.MjSpec) -> None:
    """Edit ``spec`` in place into the model the engines step: the same physics, bit for bit.

    Removed: the visual tendon :data:`VISUAL_TENDON` (it carries no force, but MuJoCo computes
    its length and moment arms in every stage of every step: ~10 % of a point-mass RK4 step)
    and the energy flag (the engines compute the energy at the samples only, from the kept
    states). Disabled: the constraint stage (the spring has no contacts, limits or equalities;
    :func:`build_model` checks that). The viewer's model (``compute=False``: the scene,
    ``swingspring model``, the movies) keeps them. Together -20 % per point-mass RK4 step
    (``benchmarks/bench_mujoco.py``).
    """
    tendon = spec.tendon(VISUAL_TENDON)
    if tendon is not None:
        spec.delete(tendon)
    spec.option.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)


def _has_constraints(model: mujoco.MjModel) -> bool:
    """Whether ``model`` has anything the constraint stage would solve (contacts excepted:
    the XML disables them)."""
    return bool(
        model.neq
        or np.any(model.jnt_limited)
        or np.any(model.tendon_limited)
        or np.any(model.dof_frictionloss)
        or np.any(model.tendon_frictionloss)
    )


@functools.lru_cache(maxsize=32)
def _compiled(
    params: SpringParams, scene: bool, options=None, compute: bool = False
) -> mujoco.MjModel:
    spec = build_spec(params, scene=scene, options=options, compute=compute)
    try:
        model = spec.compile()
    except Exception as exc:  # never MuJoCo's raw error: say which spring failed
        message = " ".join(str(exc).split())
        raise InputError(
            f"MuJoCo cannot build the spring with m = {params.m:g} kg, l = {params.l:g} m, "
            f"g = {params.g:g} m/s^2, k = {params.k:g} N/m: {message}"
        ) from None
    if compute and _has_constraints(model):  # pragma: no cover - a guard on the builders
        raise InputError("the compute model has constraints; it cannot skip their stage")
    return model


def build_model(
    params: SpringParams = PAPER_PARAMS,
    *,
    timestep: float | None = None,
    scene: bool = False,
    options=None,
    compute: bool = False,
) -> mujoco.MjModel:
    """Compile the swinging spring for ``params``; a fresh ``MjModel`` the caller may modify.

    Parameters
    ----------
    params : SpringParams
        Physical parameters.
    timestep : float, optional
        Integrator time step, s (the XML's 0.00125 s when omitted).
    scene : bool
        Compile ``scene.xml`` (floor, light, cameras) instead of the bare model.
    options : SpringOptions, optional
        A real spring (:func:`~swingspring_mj.core.real_spring.build.apply_spring_options`).
    compute : bool
        The model the engines step (:func:`strip_for_compute`: no visual tendon, no energy
        flag, no constraint stage; the same dynamics bit for bit); not with ``scene``.
    """
    if compute and scene:
        raise InputError("the compute model is not a scene; give compute=False with scene=True")
    model = _compiled(params, scene, options, compute)
    # MjModel is mutable; hand out a copy so the cache stays pristine.
    model = copy.copy(model)
    if timestep is not None:
        model.opt.timestep = timestep
    return model


def params_from_model(model: mujoco.MjModel) -> SpringParams:
    """Read ``m, l, g, k`` back from a compiled swinging-spring model.

    Raises
    ------
    SwingSpringError
        If the model's spring reference does not give the rest length ``l0 = l - m g / k``
        (the model would not hang at rest at the equilibrium the other engines assume).
    """
    if not isinstance(model, mujoco.MjModel):
        raise InputError(
            f"model = {model!r} (a {type(model).__name__}) is not a compiled MuJoCo model; give "
            "an MjModel (build_model(), or load_model_file(path).model for a file)",
            parameter="model",
        )
    bob = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "bob")
    spring = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "spring")
    if bob < 0 or spring < 0:
        raise InputError("the model has no body 'bob' or joint 'spring'; is it the spring?")
    m = float(model.body_mass[bob])
    l = float(-model.body_ipos[bob][2])
    g = float(-model.opt.gravity[2])
    k = float(np.ravel(model.jnt_stiffness[spring])[0])
    params = SpringParams(m=m, l=l, g=g, k=k)
    springref = float(model.qpos_spring[model.jnt_qposadr[spring]])
    if not math.isclose(springref, params.l0 - params.l, rel_tol=1e-12, abs_tol=1e-15):
        raise InputError(
            f"the model's springref {springref:g} m differs from l0 - l = {params.l0 - params.l:g}"
            " m; build the model with swingspring_mj.build_model(params)"
        )
    return params
