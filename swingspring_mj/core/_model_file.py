"""A swinging spring from an MJCF file: ``--model FILE.xml`` of the commands that run MuJoCo.

:func:`load_model_file` compiles a file written by ``swingspring model`` (any spring, point
mass or real) or ``swingspring fit --save-model`` (the identified point mass with its losses),
checks that it is a swinging spring the project can run (its names: the site ``pivot``, the
body ``bob`` with the site ``bob_site``, the sensors ``bob_pos``/``bob_vel`` on it and the
joints of the point mass or of a coil) and reads from the compiled model itself:

* the physics ``m, l, g, k`` (the bob's mass, the pivot-to-bob-centre length at rest, gravity,
  the stiffness of the whole spring) and, for a real spring, its coil and bob
  (:class:`~swingspring_mj.core.real_spring.options.SpringOptions`, checked by rebuilding the
  model from them: the file must be the project's real spring for those values);
* its losses as they are in the file (slide or segment damping, MuJoCo's fluid density and
  viscosity), which the run keeps;
* its keyframes, the initial states it offers (``fit_start`` first, else the first one).

:func:`run_model_file` steps the file's own model with the one MuJoCo runner
(:mod:`swingspring_mj.core._mujoco_runner`: the chunked ``rollout`` and its check after every
chunk); ``simulate("mujoco", ..., model_file=...)`` reaches it. The other engines and the
theory take :meth:`ModelFile.equivalent_point_mass`, the rule of every real spring: the point
mass at the true ``l`` with the file's own two small-oscillation frequencies.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._mujoco_gl import import_mujoco
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._sampling import DEFAULT_SAMPLE_DT, Sampling, check_time_step
from swingspring_mj.core._state import PAPER_STATE, InitialState, paper_to_qpos_qvel
from swingspring_mj.core._trajectory import OwnFrequencies, Trajectory
from swingspring_mj.core.real_spring.options import SpringOptions

mujoco = import_mujoco()  # whatever MUJOCO_GL holds: computing needs no GL

__all__ = ["START_KEY", "ModelFile", "load_model_file", "run_model_file"]

START_KEY = "fit_start"
"""The keyframe a run of the file starts from when present (``swingspring fit --save-model``
writes it: the identified state at the start of the clip); else the file's first keyframe."""

_FIX = "write the file with swingspring model or swingspring fit --save-model"

# compiled arrays a real-spring file must share with the project's model of the options read
# from it (the numbers that make its dynamics and its drawing)
_SAME = (
    "body_mass",
    "body_ipos",
    "body_inertia",
    "body_pos",
    "jnt_type",
    "jnt_axis",
    "jnt_stiffness",
    "qpos_spring",
    "dof_damping",
    "geom_type",
    "geom_size",
    "geom_pos",
    "geom_fluid",
    "site_pos",
    "tendon_stiffness",
    "tendon_lengthspring",
    "tendon_damping",
    "tendon_armature",
)
_INTEGRATOR_NAMES = {"mjINT_EULER": "Euler", "mjINT_RK4": "RK4", "mjINT_IMPLICIT": "implicit"}
_INTEGRATOR_NAMES["mjINT_IMPLICITFAST"] = "implicitfast"


def _id(model: mujoco.MjModel, kind: str, name: str) -> int:
    return mujoco.mj_name2id(model, getattr(mujoco.mjtObj, f"mjOBJ_{kind}"), name)


@dataclass(frozen=True, eq=False)
class ModelFile:
    """A swinging spring read from an MJCF file (:func:`load_model_file`).

    Attributes
    ----------
    path : Path
        The file.
    model : MjModel
        The file compiled as it is (viewer parts kept); :meth:`compute_model` is what runs.
    params : SpringParams
        Bob mass ``m`` (kg), length ``l`` pivot to bob centre at rest (m), gravity ``g``
        (m/s^2), stiffness ``k`` of the whole spring (N/m), read from the model.
    kind : {"point", "chain", "tendons", "tree"}
        The point mass of the project's XML, or a coil (:func:`~.real_spring.geometry.coil_kind`).
    options : SpringOptions or None
        The real spring the coil is (read from the model, rebuilt and compared); None for the
        point mass, whose losses ``SpringOptions`` cannot all hold (fluid drag on a point bob).
    losses : dict
        As in the file: ``spring_damping_n_s_per_m`` (the whole spring's), ``swing_damping``
        (N m s/rad on the swing joint), ``air_density_kg_m3``, ``air_viscosity_pa_s``.
    keyframes : tuple of str
        The keyframes' names, in file order.
    own_frequencies : OwnFrequencies or None
        The coil's own swing and bounce frequencies (linearised model, rad/s); None for the
        point mass (``sqrt(g/l)``, ``sqrt(k/m)``).
    timestep : float
        The file's time step, s.
    integrator : str
        The file's integrator (``RK4``, ``Euler``, ``implicit``, ``implicitfast``).
    """

    path: Path
    model: mujoco.MjModel
    params: SpringParams
    kind: str
    options: SpringOptions | None
    losses: dict[str, float]
    keyframes: tuple[str, ...]
    own_frequencies: OwnFrequencies | None
    timestep: float
    integrator: str
    _key_states: dict[str, tuple[NDArray, NDArray, InitialState]] = field(
        default_factory=dict, repr=False
    )

    @property
    def is_real(self) -> bool:
        """A coil (the chain, the tendons or the tree), not the XML's point mass."""
        return self.kind != "point"

    @property
    def lossy(self) -> bool:
        return any(v != 0.0 for v in self.losses.values())

    @property
    def start_key(self) -> str | None:
        """The keyframe a run starts from without ``--ic``: :data:`START_KEY`, else the first."""
        if START_KEY in self.keyframes:
            return START_KEY
        return self.keyframes[0] if self.keyframes else None

    def key_state(self, name: str) -> tuple[NDArray, NDArray, InitialState]:
        """``qpos``, ``qvel`` of the keyframe ``name`` and the bob's state in paper
        coordinates (m, m/s from the equilibrium)."""
        if name not in self.keyframes:
            have = ", ".join(self.keyframes) or "none"
            raise InputError(
                f"{self.path} has no keyframe {name!r}; its keyframes: {have}", parameter="key"
            )
        return self._key_states[name]

    def start(self, key: str | None = None) -> InitialState:
        """The bob's initial state of the keyframe ``key`` (default :attr:`start_key`; the
        paper's state when the file has none)."""
        name = key or self.start_key
        return PAPER_STATE if name is None else self.key_state(name)[2]

    def equivalent_point_mass(self) -> SpringParams:
        """The spring the other engines and the theory take: the point mass at the true ``l``
        with the file's own swing and bounce frequencies (a real spring's rule,
        :meth:`SpringParams.with_frequencies` at
        :func:`~swingspring_mj.measure._measure.swing_length`); the point mass itself."""
        if self.own_frequencies is None:
            return self.params
        own = self.own_frequencies
        return self.params.with_frequencies(
            own.swing_rad_s, own.bounce_rad_s, length=self.swing_length
        )

    @property
    def swing_length(self) -> float:
        """The length the theory takes, m: ``sqrt(l^2 + rho^2)``, ``rho^2 = I / m`` the bob's
        own rotary inertia per unit mass about a horizontal axis (0 for a point bob). The rule
        of :func:`~swingspring_mj.measure._measure.swing_length` (the core cannot import the
        measurement; ``tests/test_model_file.py`` checks that the two agree)."""
        if self.options is None or self.options.bob_radius_m == 0.0:
            return self.params.l
        rho2 = float(self.options.bob_inertia(self.params.m)[0]) / self.params.m
        return math.sqrt(self.params.l**2 + rho2)

    def run(self, states=None, **kwargs):
        """:func:`run_model_file` of this file (``simulate_mujoco`` calls it, so the engine
        needs no import of this module)."""
        return run_model_file(self, states, **kwargs)

    def compute_model(self, dt: float | None = None) -> mujoco.MjModel:
        """The file's model as the engines step it (:func:`~._model.strip_for_compute`: no
        visual tendon, no energy flag, no constraint stage; the same dynamics), at ``dt``
        (s; default the file's)."""
        from swingspring_mj.core._model import _has_constraints, strip_for_compute

        spec = mujoco.MjSpec.from_file(str(self.path))
        if _has_constraints(self.model):  # limits or friction: keep the constraint stage
            tendon = spec.tendon("spring_coil")
            if tendon is not None:
                spec.delete(tendon)
        else:
            strip_for_compute(spec)
        model = spec.compile()
        model.opt.timestep = self.timestep if dt is None else dt
        return model

    def qpos_qvel(self, state: InitialState, model: mujoco.MjModel) -> tuple[NDArray, NDArray]:
        """The file's ``qpos``, ``qvel`` of the bob state ``state``: a keyframe's own when
        ``state`` is a keyframe's, else the coil straight from the pivot to the bob (as the
        engines start it)."""
        for qpos, qvel, s in self._key_states.values():
            if s == state:
                return qpos, qvel
        if self.options is None:
            return paper_to_qpos_qvel(state.pos, state.vel, self.params)
        from swingspring_mj.core.real_spring.engine import real_state_to_qpos_qvel

        return real_state_to_qpos_qvel(state.pos, state.vel, self.params, self.options, model)

    def describe(self) -> str:
        """``point mass, spring damping 0.01 N s/m`` or the real spring's options in words."""
        options = self.options
        what = "point mass" if options is None else options.describe()
        words = {
            "spring_damping_n_s_per_m": ("spring damping", "N s/m"),
            "swing_damping": ("swing damping", "N m s/rad"),
            "air_density_kg_m3": ("fluid density", "kg/m^3"),
            "air_viscosity_pa_s": ("fluid viscosity", "Pa s"),
        }
        for key, value in self.losses.items():
            said = options is not None and (
                key == "spring_damping_n_s_per_m" or (key.startswith("air") and options.has_air)
            )
            if value and not said:  # the losses the options' words do not name
                label, unit = words[key]
                what += (
                    f", {label} {value:.6g} {unit} (inertia-box drag)"
                    if key.startswith("air")
                    else f", {label} {value:.6g} {unit}"
                )
        return what


# ------------------------------------------------------------------------------------- loading
def load_model_file(path: str | os.PathLike) -> ModelFile:
    """Compile the MJCF file ``path`` and read the swinging spring it holds.

    Parameters
    ----------
    path : str or PathLike
        An MJCF file written by ``swingspring model`` (or :func:`~swingspring_mj.write_model`)
        or ``swingspring fit --save-model``.

    Returns
    -------
    ModelFile
        Its parameters, kind, real-spring options, losses, keyframes, time step and
        integrator; ``simulate("mujoco", mf.start(), mf.params, model_file=mf)`` runs it, the
        other engines take :meth:`ModelFile.equivalent_point_mass`.

    Raises
    ------
    InputError
        The file is missing or MuJoCo cannot compile it (MuJoCo's message with the file name),
        or it is not a swinging spring the project can run (one line naming what is missing or
        what differs from the project's model).
    """
    from swingspring_mj.core._mujoco_runner import install_warning_handler

    if not isinstance(path, (str, os.PathLike)):  # was a TypeError of Path()
        raise InputError(
            f"model file {path!r} ({type(path).__name__}) is not a path; give the MJCF file's "
            "path (a str or Path)",
            parameter="model",
        )
    p = Path(path)
    if p.is_dir():
        raise InputError(f"model file {p} is a folder; give an MJCF file (.xml)", parameter="model")
    if not p.is_file():
        raise InputError(f"model file {p} not found; give an MJCF file (.xml)", parameter="model")
    # the parser's warnings (a NaN in the XML) would go to the console and MUJOCO_LOG.TXT
    install_warning_handler()
    try:
        model = mujoco.MjModel.from_xml_path(str(p))
    except Exception as exc:  # MuJoCo's parser and compiler raise ValueError with their text
        message = " ".join(str(exc).split())
        raise InputError(f"MuJoCo cannot read the model file {p}: {message}") from None
    _require_names(p, model)
    _require_modelled(p, model)
    if _id(model, "JOINT", "spring") >= 0:
        kind, params, options = "point", _point_params(p, model), None
        _require_point_mass(p, model, params)
    else:
        kind, params, options = _real_spring(p, model)
    losses = _losses(model, kind, options)
    own = None
    if options is not None:
        from swingspring_mj.core._tune import small_oscillations

        modes = small_oscillations(params, options, model=model)
        own = OwnFrequencies(swing_rad_s=modes.swing_rad_s, bounce_rad_s=modes.bounce_rad_s)
    integrator = _INTEGRATOR_NAMES[mujoco.mjtIntegrator(int(model.opt.integrator)).name]
    mf = ModelFile(
        path=p,
        model=model,
        params=params,
        kind=kind,
        options=options,
        losses=losses,
        keyframes=tuple(
            mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_KEY, i) or f"key{i}"
            for i in range(model.nkey)
        ),
        own_frequencies=own,
        timestep=float(model.opt.timestep),
        integrator=integrator,
    )
    mf._key_states.update(_key_states(mf))
    return mf


def _not_runnable(path: Path, what: str) -> InputError:
    return InputError(
        f"{path} is not a swinging spring the project can run: {what}; {_FIX}", parameter="model"
    )


def _require_names(path: Path, model: mujoco.MjModel) -> None:
    for kind, name in (("SITE", "pivot"), ("BODY", "bob"), ("SITE", "bob_site")):
        if _id(model, kind, name) < 0:
            raise _not_runnable(path, f"it has no {kind.lower()} {name!r}")
    site = _id(model, "SITE", "bob_site")
    if int(model.site_bodyid[site]) != _id(model, "BODY", "bob"):
        raise _not_runnable(path, "its site 'bob_site' is not on the body 'bob'")
    for name, sensor in (("bob_pos", "FRAMEPOS"), ("bob_vel", "FRAMELINVEL")):
        sid = _id(model, "SENSOR", name)
        want = getattr(mujoco.mjtSensor, f"mjSENS_{sensor}")
        if sid < 0 or int(model.sensor_type[sid]) != want or int(model.sensor_objid[sid]) != site:
            raise _not_runnable(
                path, f"it has no sensor {name!r} ({sensor.lower()} of the site 'bob_site')"
            )
    g = np.asarray(model.opt.gravity, dtype=float)
    if g[0] != 0.0 or g[1] != 0.0 or not g[2] < 0.0:
        raise _not_runnable(path, f"its gravity {g.tolist()} m/s^2 is not straight down (0 0 -g)")
    if np.any(model.opt.wind != 0.0):
        raise _not_runnable(path, "it has wind (option wind), which the project does not model")


def _require_modelled(path: Path, model: mujoco.MjModel) -> None:
    """Refuse what MuJoCo would run but the project's spring has not: the engines, the
    energy check and the theory would not know of it (the point mass is not compared with a
    rebuilt model, and a coil's comparison covers its own arrays only)."""
    dt = float(model.opt.timestep)
    if not (math.isfinite(dt) and dt > 0.0):
        raise _not_runnable(path, f"its time step (option timestep) {dt:g} s is not positive")
    parts = [
        (model.nu > 0, f"actuators ({model.nu})"),
        (model.neq > 0, f"equality constraints ({model.neq})"),
        (np.any(model.jnt_limited) or np.any(model.tendon_limited), "joint or tendon limits"),
        (
            np.any(model.dof_frictionloss) or np.any(model.tendon_frictionloss),
            "dry friction (frictionloss)",
        ),
        (np.any(model.dof_armature), "armature"),
        (np.any(model.body_gravcomp), "gravity compensation (gravcomp)"),
    ]
    flags = int(model.opt.disableflags)
    for name in ("gravity", "spring", "damper"):
        bit = int(getattr(mujoco.mjtDisableBit, f"mjDSBL_{name.upper()}"))
        parts.append((bool(flags & bit), f'<flag {name}="disable"/>'))
    found = [what for present, what in parts if present]
    if found:
        raise _not_runnable(
            path,
            f"it has {', '.join(found)}, which the project's spring has not (the engines, the "
            "energy check and the theory would not know of it); remove it",
        )
    losses = {
        "damping": min(
            np.min(model.dof_damping, initial=0.0), np.min(model.tendon_damping, initial=0.0)
        ),
        "fluid density": float(model.opt.density),
        "fluid viscosity": float(model.opt.viscosity),
    }
    for what, value in losses.items():
        if value < 0.0:
            raise _not_runnable(
                path,
                f"its {what} {value:g} is negative, which feeds energy in (a passive spring only "
                "loses it); give 0 or more",
            )


def _require_point_mass(path: Path, model: mujoco.MjModel, params: SpringParams) -> None:
    """The point mass's dynamics beyond ``m, l, g, k`` as the project builds them: the bob's
    negligible inertia, no stiffness on the swing joint, no force in the visual tendon (which
    the engines drop)."""
    from swingspring_mj.core._model import bob_inertia

    bob = _id(model, "BODY", "bob")
    inertia = np.asarray(model.body_inertia[bob], dtype=float)
    want = bob_inertia(params)
    if not np.allclose(inertia, want, rtol=1e-9, atol=0.0):
        raise _not_runnable(
            path,
            f"its point bob has the inertia {inertia.tolist()} kg m^2, not the negligible "
            f"{want:g} kg m^2 of the project's point mass (a finite bob is a real spring: "
            "swingspring model --bob-radius)",
        )
    swing = _id(model, "JOINT", "swing")
    if np.any(np.ravel(model.jnt_stiffness[swing]) != 0.0):
        raise _not_runnable(path, "its swing joint has a stiffness (the pendulum has none)")
    if np.any(model.tendon_stiffness != 0.0) or np.any(model.tendon_damping != 0.0):
        raise _not_runnable(
            path,
            "its tendon has a stiffness or damping (the point mass's tendon only draws the "
            "spring, and the engines drop it)",
        )


def _joint(path: Path, model: mujoco.MjModel, name: str, kind: str) -> int:
    j = _id(model, "JOINT", name)
    want = getattr(mujoco.mjtJoint, f"mjJNT_{kind.upper()}")
    if j < 0 or int(model.jnt_type[j]) != want:
        raise _not_runnable(path, f"it has no {kind} joint {name!r}")
    return j


def _point_params(path: Path, model: mujoco.MjModel) -> SpringParams:
    """``m, l, g, k`` of the XML's point mass (ball ``swing`` and slide ``spring`` on ``bob``),
    checked to hang at rest at ``s = 0`` with the pivot at ``2 l``."""
    from swingspring_mj.core._model import params_from_model

    bob = _id(model, "BODY", "bob")
    for name, kind in (("swing", "ball"), ("spring", "slide")):
        j = _joint(path, model, name, kind)
        if int(model.jnt_bodyid[j]) != bob:
            raise _not_runnable(path, f"its joint {name!r} is not on the body 'bob'")
    if model.nq != 5 or model.nbody != 2:
        raise _not_runnable(
            path, f"its point mass has {model.nbody - 1} bodies and nq = {model.nq}"
        )
    try:
        params = params_from_model(model)
    except InputError as exc:
        raise _not_runnable(path, str(exc).split(";")[0]) from None
    pivot = float(model.site_pos[_id(model, "SITE", "pivot")][2])
    origin = model.body_pos[bob]
    if pivot != 2.0 * params.l or not np.array_equal(origin, [0.0, 0.0, pivot]):
        raise _not_runnable(
            path,
            f"its pivot (site at z = {pivot:g} m, bob frame at {origin.tolist()}) is not at "
            f"2 l = {2.0 * params.l:g} m",
        )
    return params


def _ratio(total: float, n: int) -> float:
    """``x`` with ``n * x == total`` where rounding allows (the builder multiplies by ``n``)."""
    x = total / n
    for candidate in (x, np.nextafter(x, math.inf), np.nextafter(x, -math.inf)):
        if float(candidate) * n == total:
            return float(candidate)
    return x


def _product(part: float, n: int) -> float:
    """``x`` with ``x / n == part`` where rounding allows (the builder divides by ``n``)."""
    x = part * n
    for candidate in (x, np.nextafter(x, math.inf), np.nextafter(x, -math.inf)):
        if float(candidate) / n == part:
            return float(candidate)
    return x


def _count(model: mujoco.MjModel, kind: str, pattern: str) -> int:
    n = 0
    while _id(model, kind, pattern.format(n + 1)) >= 0:
        n += 1
    return n


def _real_spring(path: Path, model: mujoco.MjModel) -> tuple[str, SpringParams, SpringOptions]:
    """The coil of a ``swingspring model`` real spring: its kind, ``m, l, g, k`` and options,
    read from the compiled model and checked by rebuilding it."""
    chain = _count(model, "JOINT", "slide_{}")
    tendons = _count(model, "TENDON", "segment_{}")
    if chain:
        kind, n = "chain", chain
        for i in range(1, n + 1):
            _joint(path, model, f"ball_{i}", "ball")
        slide = _id(model, "JOINT", "slide_1")
        stiffness = float(np.ravel(model.jnt_stiffness[slide])[0])
        damping = float(model.dof_damping[model.jnt_dofadr[slide]])
        bending = float(model.jnt_stiffness[_id(model, "JOINT", "ball_2")]) if n > 1 else 0.0
    elif tendons:
        kind, n = "tendons", tendons
        if _id(model, "JOINT", "tilt_x") >= 0:  # the tree tendon coil (coil_model="tree")
            kind = "tree"
            _joint(path, model, "tilt_x", "hinge")
            _joint(path, model, "tilt_y", "hinge")
        else:
            _joint(path, model, f"swing_{n}", "ball")
        _joint(path, model, f"stretch_{n}", "slide")
        seg = _id(model, "TENDON", "segment_1")
        stiffness = float(np.ravel(model.tendon_stiffness[seg])[0])
        damping = float(model.tendon_damping[seg])
        bending = 0.0
    else:
        raise _not_runnable(
            path,
            "it has neither the point mass's joints 'swing' and 'spring' nor a coil (joints "
            "ball_1/slide_1, or tendons segment_1)",
        )
    bob = _id(model, "BODY", "bob")
    coil = _id(model, "BODY", "coil_1")
    if n > 1 and coil < 0:
        raise _not_runnable(path, f"its coil of {n} segments has no body 'coil_1'")
    l = 0.5 * float(model.site_pos[_id(model, "SITE", "pivot")][2])
    g = -float(model.opt.gravity[2])
    k = _ratio(stiffness, n)
    geom = _id(model, "GEOM", "bob_sphere")
    if geom < 0:
        raise _not_runnable(path, "its bob has no geom 'bob_sphere'")
    size = model.geom_size[geom]
    bobs: list[dict[str, Any]] = []
    if int(model.geom_type[geom]) == int(mujoco.mjtGeom.mjGEOM_CYLINDER):
        h = 2.0 * float(size[1])
        bobs.append({"bob_radius_m": float(size[0]), "bob_shape": "cylinder", "bob_height_m": h})
    else:
        bobs += [{"bob_radius_m": 0.0}, {"bob_radius_m": float(size[0])}]
    base = {
        "segments": n,
        "bending_stiffness_nm_per_rad": _ratio(bending, n),
        "damping_ns_per_m": _ratio(damping, n),
        "air_density_kg_m3": float(model.opt.density),
        "air_viscosity_pa_s": float(model.opt.viscosity),
    }
    # the fluid as the project's air (on the bob's and the coil's geoms), else as MuJoCo's
    # inertia-box drag on the bodies (a fit's losses): then the options hold no air and the
    # file's fluid stays a loss of the file (ModelFile.losses), run as it is
    airs = [{}]
    if model.opt.density > 0.0 or model.opt.viscosity > 0.0:
        airs.append({"air_density_kg_m3": 0.0, "air_viscosity_pa_s": 0.0})
    differs, m = "no bob the project builds", float(model.body_mass[bob])
    for air, bob_fields in ((a, b) for a in airs for b in bobs):
        for m, spring_mass, coil_radius in _masses(model, bob, coil, n, l, bob_fields):
            try:
                params = SpringParams(m=m, l=l, g=g, k=k)
                options = SpringOptions(
                    **{**base, **air},
                    **bob_fields,
                    spring_mass_kg=spring_mass,
                    coil_radius_m=coil_radius,
                )
                options = _coil_model(params, options, kind)
            except InputError as exc:
                differs = str(exc)
                continue
            differs = _differs(model, params, options)
            if differs is None:
                return kind, params, options
    raise _not_runnable(
        path,
        f"it is not the project's real spring of m = {m:.6g} kg, l = {l:.6g} m, k = {k:.6g} N/m "
        f"and its coil ({differs})",
    )


def _snapped(x: float, rel: float = 1e-8) -> list[float]:
    """The shortest decimal within ``rel`` of ``x``, then ``x``: a value solved from the
    model's sums and differences of masses and inertias is that close to the one written."""
    for digits in range(1, 16):
        short = float(f"{x:.{digits}g}")
        if abs(short - x) <= rel * abs(x):
            return [short, x] if short != x else [x]
    return [x]


def _masses(
    model: mujoco.MjModel, bob: int, coil: int, n: int, l: float, bob_fields: dict[str, Any]
):
    """Candidate ``(m, M, r_c)``: bob mass, coil mass (kg) and coil radius (m) of the model.

    Two or more segments: each inner node carries ``M / n`` and the rotary inertia
    ``(M / n) r_c^2 / 2`` of its windings, the bob's node ``m + M / 2n``. One segment: the bob's
    body carries both, ``m + M / 2`` and its own inertia ``m (A, A, B)`` plus the windings'
    ``M r_c^2 (1/4, 1/4, 1/2)``, so ``2 I_x - I_z = m (2 A - B)``: first the massless coil
    (``M = 0``), then ``m`` from the inertia.
    """
    mass = float(model.body_mass[bob])
    if n > 1:
        mu = float(model.body_mass[coil])
        spring_mass = _product(mu, n)
        ring = float(model.body_inertia[coil][0])
        bend = _id(model, "TENDON", "bend_x_1")
        if bend >= 0:  # the tree tendon coil: ring 1's tilt is the armature I_1 / L_1^2
            data = mujoco.MjData(model)
            mujoco.mj_kinematics(model, data)
            top = float(data.site_xpos[_id(model, "SITE", "pivot")][2])
            ring = float(model.tendon_armature[bend]) * (top - float(data.xpos[coil][2])) ** 2
        radius = math.sqrt(2.0 * ring / mu)
        # the bob: the shortest decimal that the builder's m + M / 2n gives back exactly
        bobs = [m for m in _snapped(mass - spring_mass / (2 * n), 1e-12)]
        bobs = [m for m in bobs if m + spring_mass / (2 * n) == mass] or bobs
        for m in bobs:
            for r_c in _snapped(radius):
                yield m, spring_mass, r_c
        return
    yield mass, 0.0, 0.02
    r = bob_fields["bob_radius_m"]
    if r == 0.0:
        a = b = 1e-12 * l**2
    elif bob_fields.get("bob_shape") == "cylinder":
        h = bob_fields["bob_height_m"]
        a, b = (3.0 * r**2 + h**2) / 12.0, 0.5 * r**2
    else:
        a = b = 0.4 * r**2
    inertia = np.asarray(model.body_inertia[bob], dtype=float)
    for m in _snapped(float(2.0 * inertia[0] - inertia[2]) / (2.0 * a - b)):
        spring_mass = 2.0 * (mass - m)
        windings = 2.0 * (float(inertia[2]) - m * b)  # M r_c^2
        if m > 0.0 and spring_mass > 0.0 and windings > 0.0:
            for M in _snapped(spring_mass):
                for r_c in _snapped(math.sqrt(windings / M)):
                    yield m, M, r_c


def _coil_model(params: SpringParams, options: SpringOptions, kind: str) -> SpringOptions:
    """``options`` with the coil model ``auto`` if that builds ``kind``, else ``kind``;
    a bob height equal to the diameter as the default 0."""
    from swingspring_mj.core.real_spring.geometry import coil_kind

    if options.bob_shape == "cylinder" and options.bob_height_m == 2.0 * options.bob_radius_m:
        options = replace(options, bob_height_m=0.0)
    if coil_kind(params, options) != kind:
        options = replace(options, coil_model=kind)
    return options


def _differs(model: mujoco.MjModel, params: SpringParams, options: SpringOptions) -> str | None:
    """What differs between ``model`` and the project's model of ``params`` and ``options``
    (None: the same, to 1e-12 relative)."""
    from swingspring_mj.core._model import build_model, build_spec
    from swingspring_mj.core.real_spring.build import add_bob_drag_geoms

    try:
        wants = [build_model(params, options=options)]
        if options.air_density_kg_m3 == 0.0 and options.air_viscosity_pa_s == 0.0:
            # a fit's drag (swingspring fit --spring-mass ... --save-model): MuJoCo's fluid on
            # the bob's geom alone, the coil's nodes kept out by vanishing geoms
            spec = build_spec(params, options=options)
            add_bob_drag_geoms(spec, options)
            wants.append(spec.compile())
    except (InputError, ValueError) as exc:  # ValueError: MuJoCo's compiler
        return " ".join(str(exc).split())
    first = None
    for want in wants:
        differs = _difference(model, want)
        if differs is None:
            return None
        first = first or differs
    return first


def _difference(model: mujoco.MjModel, want: mujoco.MjModel) -> str | None:
    """What differs between the compiled ``model`` and ``want`` (None: the same, to 1e-12)."""
    for name in ("nq", "nv", "nbody", "njnt", "ngeom", "nsite", "ntendon"):
        if getattr(want, name) != getattr(model, name):
            return f"{name} {getattr(model, name)} where the project's has {getattr(want, name)}"
    for name in _SAME:
        a, b = np.asarray(getattr(model, name)), np.asarray(getattr(want, name))
        if not np.allclose(a, b, rtol=1e-12, atol=1e-15):
            return f"{name} differs"
    return None


def _losses(model: mujoco.MjModel, kind: str, options: SpringOptions | None) -> dict[str, float]:
    if options is not None:
        damping = options.damping_ns_per_m
        swing = 0.0  # the chain's swing joints carry no damping in the project's coil
    else:
        damping = float(model.dof_damping[model.jnt_dofadr[_id(model, "JOINT", "spring")]])
        swing = float(
            np.max(model.dof_damping[model.jnt_dofadr[_id(model, "JOINT", "swing")] :][:3])
        )
    return {
        "spring_damping_n_s_per_m": damping,
        "swing_damping": swing,
        "air_density_kg_m3": float(model.opt.density),
        "air_viscosity_pa_s": float(model.opt.viscosity),
    }


def _key_states(mf: ModelFile) -> dict[str, tuple[NDArray, NDArray, InitialState]]:
    """Every keyframe's ``qpos``, ``qvel`` and the bob's paper-coordinate state (from the
    sensors after ``mj_forward``; a keyframe that is exactly the engines' conversion of the
    paper's state is the paper's state)."""
    from swingspring_mj.core._mujoco_runner import sensor_slices
    from swingspring_mj.core.real_spring.geometry import pivot_height

    model = mf.model
    data = mujoco.MjData(model)
    sensors = sensor_slices(model)
    equilibrium = np.array([0.0, 0.0, pivot_height(mf.params) - mf.params.l])
    paper = mf.qpos_qvel(PAPER_STATE, model)
    out = {}
    for i, name in enumerate(mf.keyframes):
        qpos = np.array(model.key_qpos[i], dtype=float)
        qvel = np.array(model.key_qvel[i], dtype=float)
        if np.array_equal(qpos, paper[0]) and np.array_equal(qvel, paper[1]):
            state = PAPER_STATE
        else:
            mujoco.mj_resetData(model, data)
            data.qpos[:], data.qvel[:] = qpos, qvel
            mujoco.mj_forward(model, data)
            pos = data.sensordata[sensors["bob_pos"]] - equilibrium
            vel = data.sensordata[sensors["bob_vel"]].copy()
            try:
                state = InitialState(pos=tuple(map(float, pos)), vel=tuple(map(float, vel)))
            except InputError as exc:
                raise InputError(f"{mf.path}: keyframe {name!r}: {exc}") from None
        out[name] = (qpos, qvel, state)
    return out


# ------------------------------------------------------------------------------------- running
@dataclass(frozen=True, eq=False)
class ModelRun:
    """A run of a model file: the trajectory, and for a coil the sampled ``qpos`` (n, nq)."""

    trajectory: Trajectory
    qpos: NDArray[np.float64] | None


def run_model_file(
    mf: ModelFile,
    states: InitialState | Sequence[InitialState] | None = None,
    *,
    duration: float,
    dt: float | None = None,
    sample_dt: float = DEFAULT_SAMPLE_DT,
    nthread: int | None = None,
    chunk_steps: int | None = None,
    integrator: str | None = None,
) -> ModelRun | list[ModelRun]:
    """Step the file's own model (its losses as they are) with the one MuJoCo runner.

    Parameters
    ----------
    mf : ModelFile
        The file (:func:`load_model_file`).
    states : InitialState or sequence of InitialState, optional
        The bob's initial state(s) in paper coordinates; a keyframe's state
        (:meth:`ModelFile.start`) starts from that keyframe's own ``qpos``, ``qvel``, any other
        as the engines start it (the coil straight). Default: :meth:`ModelFile.start`.
    duration, dt, sample_dt : float
        Run length, time step (default the file's) and output interval, s.
    nthread, chunk_steps : int, optional
        Threads for a batch; steps per ``rollout`` call.
    integrator : str, optional
        MuJoCo's integrator (default the file's).

    Returns
    -------
    ModelRun or list of ModelRun
        The trajectory has the engine name ``mujoco``, the file's ``params`` and, in
        ``settings``, ``model_file`` (the path) and, when the file has any, its ``losses``.
    """
    from swingspring_mj.core._mujoco_engine import _trajectories, check_integrator
    from swingspring_mj.core._mujoco_runner import (
        TARGET_CHUNK_STEPS,
        chunk_checker,
        install_warning_handler,
        physics_states,
        rollout_chunks,
        run_settings,
    )
    from swingspring_mj.core.real_spring.build import INTEGRATORS
    from swingspring_mj.core.real_spring.engine import check_real_time_step

    single = states is None or isinstance(states, InitialState)
    state_list = [mf.start() if states is None else states] if single else list(states)
    if not state_list:
        raise InputError("no initial states given", parameter="state")
    params = mf.params
    sampling = Sampling.make(duration, sample_dt)
    dt = check_time_step(mf.timestep if dt is None else dt, params)
    stride = sampling.steps_per_sample(dt)
    for s in state_list:
        s.check_for(params)
    model = mf.compute_model(dt)
    name = mf.integrator if integrator is None else check_integrator(integrator)
    model.opt.integrator = INTEGRATORS[name]
    if mf.options is not None and mf.options.segments > 1:
        check_real_time_step(model, dt, mf.options, period_z=params.period_Z)
    nthread = nthread or min(os.cpu_count() or 1, len(state_list))
    init = physics_states(model, [mf.qpos_qvel(s, model) for s in state_list])
    install_warning_handler()
    samples, kept = rollout_chunks(
        model,
        init,
        sampling,
        stride,
        nthread,
        chunk_steps or TARGET_CHUNK_STEPS,
        chunk_checker(model, params),
        keep_states=mf.is_real,
    )
    settings = {**run_settings(dt, sampling, name, nthread), "model_file": str(mf.path)}
    if mf.lossy:
        settings["losses"] = dict(mf.losses)
    if mf.is_real:
        from swingspring_mj.core.real_spring.engine import _real_run

        model.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)  # the samples' energy
        settings["spring_options"] = mf.options.as_dict()
        settings["coil_model"] = mf.kind
        t = sampling.times
        runs = [
            _real_run(model, params, s, t, samples[i], kept[i], settings, mf.own_frequencies)
            for i, s in enumerate(state_list)
        ]
        out = [ModelRun(r.trajectory, r.qpos) for r in runs]
    else:
        trajs = _trajectories(model, params, state_list, sampling.times, samples, settings)
        out = [ModelRun(traj, None) for traj in trajs]
    return out[0] if single else out
