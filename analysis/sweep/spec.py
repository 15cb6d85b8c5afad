"""What a sweep is: the keys a sweep file may set and :class:`SweepSpec`, the validated sweep."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field, replace
from typing import Any

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._schema import (
    BOB_SHAPES,
    DEFAULT_INTEGRATOR,
    RunSettings,
    options_of,
)
from swingspring_mj.core._schema import INTEGRATORS as _MUJOCO_INTEGRATORS
from swingspring_mj.core.real_spring.options import SpringOptions

__all__ = [
    "AXES",
    "BOB_SHAPES",
    "DEFAULT_CHUNK_SIZE",
    "DEFAULT_INTEGRATOR",
    "EXTRA",
    "INTEGRATORS",
    "SweepSpec",
]

EXTRA = "sweep"
"""The optional dependency group of the sweep command: ``pip install 'swingspring-mj[sweep]'``."""

DEFAULT_CHUNK_SIZE = 4
"""Points per chunk when the sweep file does not say."""

# the keys of the schema (SpringParams, RunSettings, SpringOptions): key -> (field, Option)
_SCHEMA_KEYS = {
    cls: {
        opt.sweep_key: (name, opt)
        for name, (opt, _) in options_of(cls).items()
        if opt.sweep_key is not None
    }
    for cls in (SpringParams, RunSettings, SpringOptions)
}
# the sweep's own keys: key -> (meaning, CF unit, must be positive)
_OWN_KEYS = {
    "scale": ("factor multiplying the base initial state (positions and velocities)", "1", True),
    "ydot0": ("initial y velocity of the base state before scaling, m/s", "m s-1", False),
    "J_over_N": (
        "J/N of the base state at fixed N and vertical state (see sweeps/README.md)",
        "1",
        False,
    ),
    "tuning": (
        "tuning ratio omega_Z / (2 omega_R) at fixed m, l, g (sets k = 4 tuning^2 m g / l)",
        "1",
        True,
    ),
}
_NUMERIC_OPTIONS = {
    key: field_opt
    for key, field_opt in _SCHEMA_KEYS[SpringOptions].items()
    if field_opt[1].kind in ("float", "int")
}
_AXIS_KEYS: dict[str, tuple[str, str, bool]] = {
    **{k: _OWN_KEYS[k] for k in ("scale", "ydot0", "J_over_N")},
    **{
        k: (o.help, o.cf_unit, o.bound == "positive")
        for k, (_, o) in _SCHEMA_KEYS[SpringParams].items()
    },
    "tuning": _OWN_KEYS["tuning"],
    **{
        k: (o.help, o.cf_unit, o.bound == "positive")
        for k, (_, o) in _SCHEMA_KEYS[RunSettings].items()
    },
    # the real spring (mujoco only): SpringOptions fields, see sweeps/README.md
    **{k: (o.help, o.cf_unit, o.bound == "positive") for k, (_, o) in _NUMERIC_OPTIONS.items()},
}

AXES: dict[str, str] = {key: meaning for key, (meaning, _, _) in _AXIS_KEYS.items()}
"""Names that can be swept (``[axes]``) or fixed (``[base]``), with their meaning and unit
(generated from the schema, :mod:`swingspring_mj.core._schema`, and the sweep's own keys)."""

UNITS: dict[str, str] = {key: unit for key, (_, unit, _) in _AXIS_KEYS.items()}
"""The unit of every axis, as the result file writes it (CF style)."""

POSITIVE = {key for key, (_, _, positive) in _AXIS_KEYS.items() if positive}
SWEEP_KEYS = {"name", "description", "engines", "mode", "chunk_size"}
BASE_ONLY = {"ic", "duration_scaling", "bob_shape", "air", "integrator"}
OPTION_FIELDS: dict[str, str] = {
    key: name for key, (name, _) in _SCHEMA_KEYS[SpringOptions].items()
}
"""Sweep-file key of a real-spring option -> its :class:`SpringOptions` field (``air`` aside:
``air = true`` is standard air, and ``air_density``/``air_viscosity`` override either value)."""
OPTION_KEYS = frozenset(OPTION_FIELDS) | {"air"}
INTEGRATORS = (DEFAULT_INTEGRATOR, *(n for n in _MUJOCO_INTEGRATORS if n != DEFAULT_INTEGRATOR))
"""MuJoCo's integrators by the names its XML uses (``integrator`` in ``[base]``, mujoco only;
the model's RK4, first, when not given)."""
DURATION_SCALINGS = ("none", "inverse-scale")
RANGE_KEYS = {"start", "stop", "num", "step", "spacing"}
COMPONENTS = ("x", "y", "z", "vx", "vy", "vz")
DEFAULTS = {"duration": 1000.0, "sample_dt": 0.05}


@dataclass(frozen=True, eq=False)
class SweepSpec:
    """A validated sweep: engines, fixed values, axes and every resolved point.

    Attributes
    ----------
    name, description : str
        From ``[sweep]`` (the name defaults to the file's stem).
    engines : tuple of str
        Engines run at every point, in file order.
    mode : {"grid", "list"}
        ``grid``: every combination of the axes (C order, the last axis fastest); ``list``: the
        axes have equal lengths and point ``i`` takes the ``i``-th value of each.
    chunk_size : int
        Points per chunk (one task, one chunk file).
    base : dict
        The fixed values, defaults filled in (``ic`` as six floats).
    axes : dict of str to tuple of float
        The swept values, in file order.
    points : list of dict
        Every point resolved: ``index``, ``coords`` (axis values), ``params`` (m, l, g, k),
        ``ic`` (six floats, after ``ydot0``/``J_over_N`` and ``scale``), ``duration``,
        ``sample_dt``, ``dt`` (None: engine defaults), ``invariants`` (H, J, N of ``ic``),
        ``theory`` (the closed form's period and step, None off resonance), ``options`` (the
        real spring's :class:`SpringOptions` fields, None for the point mass) and
        ``integrator`` (MuJoCo's, ``"RK4"`` unless ``[base]`` says).
    source : str
        The file it came from.
    warnings : tuple of str
        Notes for the user (e.g. points too short to measure), not refusals.
    estimate : SweepEstimate, optional
        Its size and estimated work (:mod:`.budget`), made before the points were built.
    """

    name: str
    description: str
    engines: tuple[str, ...]
    mode: str
    chunk_size: int
    base: dict[str, Any]
    axes: dict[str, tuple[float, ...]]
    points: list[dict[str, Any]] = field(repr=False)
    source: str = ""
    warnings: tuple[str, ...] = ()
    estimate: Any = field(default=None, repr=False)

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of the point array: one length per axis (grid) or ``(n,)`` (list)."""
        if self.mode == "list":
            return (len(self.points),)
        return tuple(len(v) for v in self.axes.values())

    @property
    def dims(self) -> tuple[str, ...]:
        """Dimension names of the point array: the axis names (grid) or ``("point",)``."""
        return ("point",) if self.mode == "list" else tuple(self.axes)

    @property
    def n_points(self) -> int:
        return len(self.points)

    @property
    def n_chunks(self) -> int:
        return math.ceil(self.n_points / self.chunk_size)

    def chunk_points(self, k: int) -> list[dict[str, Any]]:
        """The points of chunk ``k``."""
        return self.points[k * self.chunk_size : (k + 1) * self.chunk_size]

    def normalised(self) -> dict[str, Any]:
        """Everything that determines the numbers, JSON-serialisable (name/description not)."""
        return {
            "engines": list(self.engines),
            "mode": self.mode,
            "chunk_size": self.chunk_size,
            "base": self.base,
            "axes": {k: list(v) for k, v in self.axes.items()},
        }

    @property
    def spec_hash(self) -> str:
        """SHA-256 of the normalised sweep (sorted-key JSON, exact float reprs)."""
        text = json.dumps(self.normalised(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def with_chunk_size(self, chunk_size: int, *, allow_long: bool = False) -> SweepSpec:
        """The same sweep split into chunks of ``chunk_size`` points (within the budget of
        :mod:`.budget`: a chunk's samples are held at once)."""
        from swingspring_mj.analysis.sweep.budget import check_budget, estimate

        if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
            raise InputError(
                f"chunk size {chunk_size!r} is not allowed: give a whole number >= 1",
                parameter="chunk_size",
            )
        cost = estimate(list(self.engines), self.mode, chunk_size, self.base, self.axes)
        check_budget(cost, self.source, allow_long=allow_long)
        return replace(self, chunk_size=chunk_size, estimate=cost)


def describe(coords: dict[str, float]) -> str:
    """``scale = 2, tuning = 1.01``: a point by its axis values."""
    return ", ".join(f"{k} = {v:g}" for k, v in coords.items()) or "(the only point)"
