"""One sweep point from its axis values: parameters, initial state, sampling and the theory.

Each check is the library's own (:class:`SpringParams`, :class:`InitialState`, the sampling and
time-step rules of the engines); a refusal is reported at the sweep-file key that sets the value
at fault: the library names the quantity (``SwingSpringError.parameter``), :data:`KEYS_OF`
maps it to the keys that can set it, and the swept key wins over a fixed one.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from swingspring_mj.analysis.sweep._toml import KeyPath, SweepFile
from swingspring_mj.analysis.sweep.spec import (
    DEFAULT_INTEGRATOR,
    OPTION_FIELDS,
    OPTION_KEYS,
    describe,
)
from swingspring_mj.core._envelopes import envelopes_from_state, invariants
from swingspring_mj.core._errors import InputError, SwingSpringError
from swingspring_mj.core._params import PAPER_PARAMS, SpringParams
from swingspring_mj.core._sampling import Sampling, check_time_step, default_time_step
from swingspring_mj.core._state import InitialState, state_with_j_over_n
from swingspring_mj.measure._run_length import MIN_SAMPLES_PER_PERIOD

__all__ = ["KEYS_OF", "resolve_point"]

KEYS_OF: dict[str, tuple[str, ...]] = {
    "m": ("m",),
    "l": ("l",),
    "g": ("g",),
    "k": ("tuning", "k"),
    "tuning": ("tuning",),
    "state": ("J_over_N", "ydot0", "scale", "ic"),
    "j_over_n": ("J_over_N",),
    "duration": ("duration",),
    "sample_dt": ("sample_dt",),
    "dt": ("dt",),
    # the real spring's options (SpringOptions fields)
    "spring_mass_kg": ("spring_mass",),
    "segments": ("segments",),
    "bending_stiffness_nm_per_rad": ("bending_stiffness",),
    "bob_radius_m": ("bob_radius",),
    "bob_shape": ("bob_shape",),
    "bob_height_m": ("bob_height",),
    "coil_radius_m": ("coil_radius",),
    "air_density_kg_m3": ("air_density", "air"),
    "air_viscosity_pa_s": ("air_viscosity", "air"),
    "damping_ns_per_m": ("damping",),
    "integrator": ("integrator",),
}
"""Library parameter (``SwingSpringError.parameter``) -> the sweep-file keys that set it."""

_PARAM_KEYS = ("tuning", "k", "m", "l", "g")
_STATE_KEYS = ("J_over_N", "ydot0", "scale", "ic")
_SAMPLING_KEYS = ("dt", "sample_dt", "duration", "k", "m")
_OPTION_KEYS = (*OPTION_FIELDS, "air")

Fail = Callable[[tuple[str, ...], SwingSpringError], SwingSpringError]


def _blamer(f: SweepFile, coords: dict[str, float], axes: dict[str, Any]) -> Fail:
    """``fail(keys, exc)``: ``exc`` reported at the key that sets the value at fault.

    The keys of ``exc.parameter`` come first, then ``keys`` (the step that failed); of those, a
    swept key first, else one given in ``[base]``, else the table ``[base]``.
    """
    base = f.table("base")

    def fail(keys: tuple[str, ...], exc: SwingSpringError) -> SwingSpringError:
        candidates = KEYS_OF.get(exc.parameter or "", ()) + keys
        path: KeyPath = ("base",)
        for table, pool in (("axes", axes), ("base", base)):
            key = next((k for k in candidates if k in pool), None)
            if key is not None:
                path = (table, key)
                break
        at = f" (at the sweep point {describe(coords)})" if coords else ""
        return f.fail(path, f"{exc}{at}")

    return fail


def _params(v: dict[str, Any]) -> SpringParams:
    m = v.get("m", PAPER_PARAMS.m)
    l = v.get("l", PAPER_PARAMS.l)
    g = v.get("g", PAPER_PARAMS.g)
    if "tuning" in v:
        return SpringParams.with_tuning(v["tuning"], m=m, l=l, g=g)
    return SpringParams(m=m, l=l, g=g, k=v.get("k", PAPER_PARAMS.k))


def _state(v: dict[str, Any], params: SpringParams) -> InitialState:
    state = InitialState.from_array(v["ic"])
    if "ydot0" in v:
        state = InitialState(state.pos, (state.vel[0], v["ydot0"], state.vel[2]))
    if "J_over_N" in v:
        state = state_with_j_over_n(state, params, v["J_over_N"])
    state = state.scaled(v.get("scale", 1.0))
    state.check_for(params)
    return state


def _options(v: dict[str, Any]):
    """The :class:`SpringOptions` of a point, or None for the point mass (no option given, or
    every option at its default).

    ``segments`` counts the segments of a *massive* coil (default 16, as ``--segments``); a
    point with ``spring_mass = 0`` is a massless spring, one segment, whatever ``segments``
    says, so a sweep over ``spring_mass`` from 0 stays valid. ``air = true`` is standard air;
    ``air_density``/``air_viscosity`` override either value.
    """
    from swingspring_mj.core._schema import STANDARD_AIR, default_segments
    from swingspring_mj.core.real_spring.options import SpringOptions

    if not any(key in v for key in OPTION_KEYS):
        return None
    kw: dict[str, Any] = {
        OPTION_FIELDS[key]: v[key] for key in OPTION_FIELDS if key in v and key != "segments"
    }
    if v.get("air"):
        kw.setdefault("air_density_kg_m3", STANDARD_AIR["density_kg_m3"])
        kw.setdefault("air_viscosity_pa_s", STANDARD_AIR["viscosity_pa_s"])
    segments = v.get("segments")
    if segments is not None and not float(segments).is_integer():
        raise InputError(
            f"segments = {segments!r} is not allowed: give a whole number", parameter="segments"
        )
    if "spring_mass" not in v:
        if segments is not None:  # segments without a coil mass: SpringOptions says why
            kw["segments"] = int(segments)
    elif v["spring_mass"] != 0.0:
        kw["segments"] = default_segments(v["spring_mass"]) if segments is None else int(segments)
    options = SpringOptions(**kw)
    return None if options.is_point_mass else options


def _check_sampling(
    v: dict[str, Any], params: SpringParams, engines: list[str], duration: float
) -> None:
    sample_dt, dt = v["sample_dt"], v.get("dt")
    sampling = Sampling.make(duration, sample_dt)
    # the measurement's limit (swingspring_mj.measure._precession): the conic fit degenerates
    # near a quarter period
    coarsest = params.period_R / MIN_SAMPLES_PER_PERIOD
    if sample_dt > coarsest * (1.0 + 1e-9):
        raise InputError(
            f"sample_dt = {sample_dt:g} s is more than a fifth of the pendular period "
            f"({coarsest:.4g} s), too coarse to measure the precession",
            parameter="sample_dt",
        )
    if dt is not None:
        sampling.steps_per_sample(check_time_step(dt, params))
    elif "mujoco" in engines:
        default = default_time_step(params)
        try:
            sampling.steps_per_sample(check_time_step(default, params))
        except SwingSpringError as exc:
            raise InputError(
                f"with MuJoCo's default step {default:g} s: {exc}; set dt in [base]",
                parameter=exc.parameter,
            ) from None


@contextlib.contextmanager
def _in_range(fail: Fail, keys: tuple[str, ...]) -> Iterator[None]:
    """A refusal of the step at ``keys``, reported at its key; so is a value too large or too
    small to compute with (an overflow, a division by an underflowed zero)."""
    try:
        # numpy's overflow is an error here, not a warning and an inf further on
        with np.errstate(over="raise", divide="raise", invalid="raise"):
            yield
    except SwingSpringError as exc:
        raise fail(keys, exc) from None
    except (ArithmeticError, ValueError) as exc:
        why = InputError(
            f"the values are too large or too small to compute with ({type(exc).__name__}: "
            f"{exc}); give values of a physical size"
        )
        raise fail(keys, why) from None


def resolve_point(
    f: SweepFile,
    index: int,
    coords: dict[str, float],
    engines: list[str],
    base: dict[str, Any],
    axes: dict[str, Any],
) -> dict[str, Any]:
    """The point ``index`` (a :attr:`SweepSpec.points` entry) at the axis values ``coords``."""
    from swingspring_mj.theory._prediction import closed_form_prediction  # light: no scipy

    v = {**base, **coords}
    fail = _blamer(f, coords, axes)
    with _in_range(fail, _PARAM_KEYS):
        params = _params(v)
    with _in_range(fail, _STATE_KEYS):
        state = _state(v, params)
    duration = v["duration"]
    if v.get("duration_scaling") == "inverse-scale":
        duration = duration / v["scale"]
    with _in_range(fail, _SAMPLING_KEYS):
        _check_sampling(v, params, engines, duration)
    with _in_range(fail, _OPTION_KEYS):
        options = _options(v)
    if options is not None:
        with _in_range(fail, ("spring_mass", "l", "k", "m", "g")):
            _check_real_spring(options, params)
    with _in_range(fail, _STATE_KEYS):
        inv = invariants(envelopes_from_state(state.pos, state.vel, params.omega_R))
        if not all(math.isfinite(x) for x in inv.as_dict().values()):
            raise InputError("the invariants H, J, N of this state overflow")
    try:
        theory = closed_form_prediction(state, params)
    except ArithmeticError:
        # the theory is an estimate beside the runs, never a reason to refuse a point
        theory = {"modulation_period_s": None, "precession_per_cycle_deg": None}
    dt = v.get("dt")
    return {
        "index": index,
        "coords": coords,
        "params": params.as_dict(),
        "ic": [float(x) for x in state.as_array()],
        "duration": float(duration),
        "sample_dt": float(v["sample_dt"]),
        "dt": None if dt is None else float(dt),
        "invariants": {k: float(x) for k, x in inv.as_dict().items()},
        "theory": theory,
        # the real spring's options (SpringOptions fields), None for the point mass
        "options": None if options is None else options.as_dict(),
        # MuJoCo's integrator (mujoco only: parse refuses it with another engine)
        "integrator": v.get("integrator", DEFAULT_INTEGRATOR),
    }


def _check_real_spring(options, params: SpringParams) -> None:
    """The coil's geometry (its unstretched length must be positive, the bob must hang clear
    of the pivot), as the model build checks it, so a point the mujoco engine would refuse
    is refused here, at its key."""
    from swingspring_mj.core._spring_options import rest_length
    from swingspring_mj.core.real_spring.geometry import check_bob_size

    l0 = rest_length(params, options)
    if l0 <= 0.0:
        raise InputError(
            f"the coil's unstretched length L0 = l - (m + M/2) g / k = {l0:.6g} m is not "
            f"positive for spring mass M = {options.spring_mass_kg:g} kg: the coil cannot hang "
            "that long; use a longer length l, a stiffer spring k or a lighter coil",
            parameter="spring_mass_kg",
        )
    # a bob too large to hang clear of the pivot fails every run: refused here, at its key
    check_bob_size(params, options)
