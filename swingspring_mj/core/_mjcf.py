"""The MJCF file of any swinging spring: the model the engine runs, for any MuJoCo user.

:func:`model_spec` is the ``MjSpec`` the ``mujoco`` engine compiles for ``params`` and
``options`` (point mass or real spring), with the engine's default time step and two
keyframes: ``paper`` (the paper's initial state, the coil straight, as the engine starts it)
and ``rest`` (hanging at rest). :func:`model_xml` writes it as MJCF at full precision (MuJoCo's
``to_xml`` keeps 6 significant digits, which would not be the engine's model), checked to
compile to the same numbers; ``python -m mujoco.viewer --mjcf FILE.xml`` opens it.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._mujoco_gl import import_mujoco
from swingspring_mj.core._params import PAPER_PARAMS, SpringParams, require_params
from swingspring_mj.core._sampling import DEFAULT_SAMPLE_DT, Sampling
from swingspring_mj.core._state import PAPER_STATE
from swingspring_mj.core.real_spring.options import POINT_MASS, SpringOptions

mujoco = import_mujoco()  # whatever MUJOCO_GL holds: writing a model needs no GL

__all__ = ["model_spec", "model_xml", "write_model"]

# compiled arrays that must come out of the written file exactly as out of the spec
_CHECKED = (
    "body_mass",
    "body_ipos",
    "body_inertia",
    "body_pos",
    "jnt_stiffness",
    "qpos_spring",
    "dof_damping",
    "geom_size",
    "geom_pos",
    "site_pos",
    "key_qpos",
    "key_qvel",
    "body_quat",
    "jnt_axis",
    "dof_armature",
    "dof_frictionloss",
    "geom_fluid",
    "tendon_stiffness",
    "tendon_lengthspring",
    "tendon_damping",
    "tendon_armature",
    "wrap_prm",
)


def model_spec(
    params: SpringParams = PAPER_PARAMS,
    options: SpringOptions = POINT_MASS,
    *,
    dt: float | None = None,
    sample_dt: float = DEFAULT_SAMPLE_DT,
) -> tuple[mujoco.MjSpec, float]:
    """The ``MjSpec`` the ``mujoco`` engine runs for ``params`` and ``options``, and its step.

    Parameters
    ----------
    params : SpringParams
        Bob mass, equilibrium length (pivot to bob centre), gravity, stiffness.
    options : SpringOptions
        Coil, bob and losses (the paper's point mass by default).
    dt : float, optional
        Time step, s (default: the engine's, 1.25 ms; for a segmented coil the largest that
        divides ``sample_dt`` within its fastest mode's limit).
    sample_dt : float
        The sample interval the default step must divide, s.

    Returns
    -------
    spec : MjSpec
        With ``option.timestep = dt`` and the keyframes ``paper`` and ``rest``.
    dt : float
        The time step, s.
    """
    from swingspring_mj.core._model import build_spec
    from swingspring_mj.core.real_spring.engine import _real_model, real_state_to_qpos_qvel

    require_params(params)
    if not isinstance(options, SpringOptions):
        raise InputError(
            f"options = {options!r} is not a real spring; give SpringOptions(...)",
            parameter="options",
        )
    sampling = Sampling.make(sample_dt, sample_dt)
    model, dt = _real_model(params, options, "RK4", dt, sampling)
    spec = build_spec(params, options=options)
    spec.option.timestep = dt
    if not options.is_point_mass:
        # the engine's initial state: the coil straight from the pivot to the bob
        qpos, qvel = real_state_to_qpos_qvel(
            PAPER_STATE.pos, PAPER_STATE.vel, params, options, model
        )
        key = spec.key("paper")
        key.qpos, key.qvel = qpos, qvel
        rest = spec.key("rest")
        rest.qpos, rest.qvel = model.qpos0.copy(), np.zeros(model.nv)
    return spec, dt


def _fmt(values: Any, count: int | None = None) -> str:
    flat = np.ravel(np.asarray(values, dtype=float))
    return " ".join(repr(float(v)) for v in flat[:count])


def _count(el: ET.Element, attr: str) -> int:
    return len(el.attrib[attr].split())


def _full_precision(root: ET.Element, spec: mujoco.MjSpec) -> None:
    """Rewrite the numbers of ``to_xml``'s tree ``root`` from ``spec`` at full precision."""
    opt = root.find("option")
    if opt is not None:
        for attr in ("timestep", "density", "viscosity"):
            if attr in opt.attrib:
                opt.set(attr, _fmt(getattr(spec.option, attr)))
        if "gravity" in opt.attrib:
            opt.set("gravity", _fmt(spec.option.gravity))
    finders = {"body": spec.body, "joint": spec.joint, "site": spec.site, "geom": spec.geom}
    for tag, find in finders.items():
        for el in root.iter(tag):
            obj = find(el.get("name")) if el.get("name") else None
            if obj is None:
                continue
            for attr in ("pos", "size", "stiffness", "springref", "damping", "armature"):
                if attr in el.attrib:
                    el.set(attr, _fmt(getattr(obj, attr), _count(el, attr)))
            inertial = el.find("inertial") if tag == "body" else None
            if inertial is not None:
                inertial.set("pos", _fmt(obj.ipos))
                inertial.set("mass", _fmt(obj.mass))
                if "diaginertia" in inertial.attrib:
                    inertial.set("diaginertia", _fmt(obj.inertia))
    for el in root.iter("spatial"):  # the tendon coil's segments
        tendon = spec.tendon(el.get("name")) if el.get("name") else None
        if tendon is None:
            continue
        for attr in ("stiffness", "springlength", "damping"):
            if attr in el.attrib:
                el.set(attr, _fmt(getattr(tendon, attr), _count(el, attr)))
    fixed = list(root.iter("fixed"))  # the tree tendon coil's bends: armature, coefficients
    if fixed:
        model = spec.compile()
        for el in fixed:
            tid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, el.get("name"))
            if "armature" in el.attrib:
                el.set("armature", _fmt(model.tendon_armature[tid]))
            adr = int(model.tendon_adr[tid])
            for k, joint in enumerate(el.findall("joint")):  # in the order of the wraps
                joint.set("coef", _fmt(model.wrap_prm[adr + k]))
    for el in root.iter("key"):
        key = spec.key(el.get("name"))
        for attr in ("qpos", "qvel"):
            values = np.ravel(getattr(key, attr))
            if values.size:
                el.set(attr, _fmt(values))


def model_xml(spec: mujoco.MjSpec) -> str:
    """``spec`` as MJCF text at full precision, checked to compile to the same model.

    Raises
    ------
    InputError
        If the written file would not be the same model (a number MuJoCo's writer rounds that
        this module does not restore).
    """
    root = ET.fromstring(spec.to_xml())
    _full_precision(root, spec)
    ET.indent(root)
    text = ET.tostring(root, encoding="unicode") + "\n"
    want = spec.compile()
    got = mujoco.MjModel.from_xml_string(text)
    same = all(
        np.array_equal(getattr(want, name), getattr(got, name)) for name in _CHECKED
    ) and np.array_equal(want.opt.gravity, got.opt.gravity)
    for attr in ("timestep", "density", "viscosity", "integrator"):
        same = same and getattr(want.opt, attr) == getattr(got.opt, attr)
    if not same:
        raise InputError(  # pragma: no cover - a guard on MuJoCo's writer
            "MuJoCo's MJCF writer changed a number of the model; the file would not be the "
            "engine's model"
        )
    return text


def write_model(
    path: str | os.PathLike,
    params: SpringParams = PAPER_PARAMS,
    options: SpringOptions = POINT_MASS,
    *,
    dt: float | None = None,
    force: bool = False,
) -> tuple[Path, float]:
    """Write the MJCF of the spring ``params``/``options`` to ``path`` (``.xml``), atomically.

    See :func:`model_spec` (``dt``: the time step, s; default the engine's). Refuses an existing
    file without ``force``. Returns the path and the time step written, s.
    """
    from swingspring_mj.core._io import atomic_output, check_output_path

    out = check_output_path(path, force=force, extensions=(".xml",))
    spec, step = model_spec(params, options, dt=dt)
    text = model_xml(spec)
    with atomic_output(out, "w") as fh:
        fh.write(text)
    return out, step
