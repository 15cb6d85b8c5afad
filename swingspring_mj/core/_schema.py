"""The one declarative description of what a run takes: every input once, as data.

Each input of the spring (:class:`~swingspring_mj.SpringParams`), of the real spring
(:class:`~swingspring_mj.SpringOptions`) and of a run (:class:`RunSettings`) is a dataclass
field whose metadata is an :class:`Option`: its unit, description, default, bounds, command-line
flag and sweep-file key. The library validates through :func:`check_value` (one message shape),
the CLI builds its argument groups and ``--help`` from it (``cli/_common.add_options``), the sweep
files their keys, units and checks (``analysis/sweep/spec.py``), and the docs their option tables
(:func:`option_table`). The constants the inputs share live here too: standard air, MuJoCo's
integrators, the bob shapes and the segments of a massive coil.

This module imports nothing heavy (no MuJoCo, no numpy): the CLI's ``--help`` reads it.
"""

from __future__ import annotations

import dataclasses
import numbers
from dataclasses import dataclass
from typing import Any

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._validate import finite, non_negative_finite, positive_finite

__all__ = [
    "BOB_SHAPES",
    "COIL_MODELS",
    "DEFAULT_INTEGRATOR",
    "INTEGRATORS",
    "MASSIVE_COIL_SEGMENTS",
    "MAX_SEGMENTS",
    "STANDARD_AIR",
    "STANDARD_AIR_DENSITY",
    "STANDARD_AIR_VISCOSITY",
    "Option",
    "RunSettings",
    "check_value",
    "default_segments",
    "format_number",
    "option",
    "option_table",
    "options_of",
]

# ------------------------------------------------------------------------------- constants
STANDARD_AIR_DENSITY = 1.204
"""Density of air at 20 degC and 1 atm, kg/m^3."""
STANDARD_AIR_VISCOSITY = 1.81e-5
"""Dynamic viscosity of air at 20 degC, Pa s."""
STANDARD_AIR = {"density_kg_m3": STANDARD_AIR_DENSITY, "viscosity_pa_s": STANDARD_AIR_VISCOSITY}
"""Air at 20 degC and 1 atm: density 1.204 kg/m^3, dynamic viscosity 1.81e-5 Pa s."""

INTEGRATORS: tuple[str, ...] = ("Euler", "implicit", "implicitfast", "RK4")
"""MuJoCo's integrators by the names its XML uses (``core._spring_options.MJ_INTEGRATORS``
maps them to MuJoCo's enum)."""
DEFAULT_INTEGRATOR = "RK4"
"""The model's integrator (``models/swinging_spring.xml``)."""

BOB_SHAPES: tuple[str, ...] = ("sphere", "cylinder")
"""Shapes of a finite bob; a cylinder hangs with its axis vertical."""

COIL_MODELS: tuple[str, ...] = ("auto", "chain", "tendons", "tree")
"""Models of a massive coil: chosen from the physics, the ball-joint chain, the spring tendons
(every ring's tilt on the bob), the spring tendons on a tree of nodes (each ring's tilt with
its own segment, the chain's modes)."""

MAX_SEGMENTS = 256
"""Most segments a coil model may have."""

MASSIVE_COIL_SEGMENTS = 16
"""Segments of a massive coil when none are given (the CLI, sweeps, ``tune``)."""


def format_number(x: float) -> str:
    """``x`` as help texts write it: ``%g`` without the exponent's leading zero (``1.81e-5``)."""
    return f"{x:g}".replace("e-0", "e-").replace("e+0", "e+")


def default_segments(spring_mass_kg: object) -> int:
    """Segments of a coil when none are given: :data:`MASSIVE_COIL_SEGMENTS` for a massive
    coil, 1 for a massless one (a bad mass is refused by ``SpringOptions``, not here)."""
    heavy = isinstance(spring_mass_kg, (int, float)) and not isinstance(spring_mass_kg, bool)
    return MASSIVE_COIL_SEGMENTS if heavy and spring_mass_kg > 0.0 else 1


# ---------------------------------------------------------------------------------- options
@dataclass(frozen=True)
class Option:
    """What one input is: the metadata of a schema field.

    Attributes
    ----------
    label : str
        The quantity in words as messages name it (``"spring mass"``, ``"mass m"``).
    unit : str
        Its unit as messages and ``--help`` write it (``"kg"``, ``"N m/rad"``; ``""``: none).
    cf_unit : str
        Its unit as result files write it (CF style: ``"N m-1"``, ``"1"``).
    description : str
        One line for ``--help``, the sweep keys and the docs (``"mass of the coil"``).
    note : str
        How the default reads (``"0: massless"``), in parentheses after the description.
    kind : {"float", "int", "choice", "bool"}
        The type of value.
    bound : {"positive", "non_negative", "finite", None}
        The numeric range (``float`` kinds).
    choices : tuple of str
        The allowed values of a ``choice``.
    maximum : int, optional
        The largest allowed ``int``.
    flag, metavar : str, optional
        The command-line flag that sets it and its value's name.
    cli_default : Any
        The parser's default when it differs from the library's (``None``: decided from the
        other options, e.g. the segments of a massive coil); ``"same"``: the library's.
    sweep_key : str, optional
        The key of a sweep file (``[base]``, ``[axes]``) that sets it.
    """

    label: str
    unit: str
    cf_unit: str
    description: str
    note: str = ""
    kind: str = "float"
    bound: str | None = "non_negative"
    choices: tuple[str, ...] = ()
    maximum: int | None = None
    flag: str | None = None
    metavar: str | None = None
    cli_default: Any = "same"
    sweep_key: str | None = None

    @property
    def help(self) -> str:
        """The ``--help`` line: ``description, unit (note)``."""
        unit = f", {self.unit}" if self.unit else ""
        note = f" ({self.note})" if self.note else ""
        return f"{self.description}{unit}{note}"


def option(default: Any, **meta: Any) -> Any:
    """A dataclass field with ``default`` and its :class:`Option` as metadata."""
    return dataclasses.field(default=default, metadata={"option": Option(**meta)})


def options_of(cls: type) -> dict[str, tuple[Option, Any]]:
    """Field name -> (its :class:`Option`, its default) of a schema dataclass, in field order."""
    return {
        f.name: (f.metadata["option"], f.default)
        for f in dataclasses.fields(cls)
        if "option" in f.metadata
    }


def check_value(name: str, opt: Option, value: object) -> Any:
    """``value`` checked against ``opt`` (type, bounds, choices), in its canonical type.

    Refuses with an :class:`InputError` whose ``parameter`` is ``name`` (the keyword, which the
    CLI turns into the flag); the message names the quantity, its value and unit, what is
    allowed and the fix.
    """
    if opt.kind == "choice":
        if not isinstance(value, str) or value not in opt.choices:
            raise InputError(
                f"{opt.label} {value!r} is not known; choose one of {', '.join(opt.choices)}",
                parameter=name,
            )
        return value
    if opt.kind == "bool":
        if not isinstance(value, bool):
            raise InputError(
                f"{name} = {value!r} is not allowed: give True or False", parameter=name
            )
        return value
    if opt.kind == "int":
        # a whole number given as one (not 2.0, not True): a count, never a rounded float
        ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
        if ok:
            n = int(value)  # type: ignore[call-overload]
            ok = 1 <= n and (opt.maximum is None or n <= opt.maximum)
        if not ok:
            top = f" to {opt.maximum}" if opt.maximum is not None else " or more"
            raise InputError(
                f"{name} = {value!r} is not allowed: give a whole number from 1{top}",
                parameter=name,
            )
        return n
    check = {"positive": positive_finite, "non_negative": non_negative_finite}.get(
        opt.bound or "", finite
    )
    return check(value, opt.label, opt.unit, parameter=name)


def option_table(cls: type) -> str:
    """The Markdown table of a schema dataclass's inputs (for the docs): keyword, flag, sweep
    key, unit, default, description."""
    rows = [
        "| keyword | flag | sweep key | unit | default | meaning |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for name, (opt, default) in options_of(cls).items():
        shown = "" if default is None else f"{default:g}" if isinstance(default, float) else default
        rows.append(
            f"| `{name}` | `{opt.flag or ''}` | `{opt.sweep_key or ''}` | {opt.unit or '1'} | "
            f"{shown} | {opt.description}{f' ({opt.note})' if opt.note else ''} |"
        )
    return "\n".join(rows)


# ----------------------------------------------------------------------------- run settings
DEFAULT_DURATION = 1000.0
"""Default run length of the commands, s (the paper's 1000 s)."""


@dataclass(frozen=True)
class RunSettings:
    """The settings of one run that every engine takes (validated by ``check_run``).

    Parameters
    ----------
    duration : float
        Simulated time, s.
    sample_dt : float
        Output sampling interval, s.
    dt : float, optional
        Time step, s (None: the engine's default).
    allow_long : bool
        Run even beyond the budget of ``check_run``.
    """

    duration: float = option(
        DEFAULT_DURATION,
        label="duration",
        unit="s",
        cf_unit="s",
        description="simulated time",
        bound="positive",
        flag="--duration",
        metavar="S",
        sweep_key="duration",
    )
    sample_dt: float = option(
        0.05,
        label="sample interval sample_dt",
        unit="s",
        cf_unit="s",
        description="output sampling interval",
        note="0.05; a multiple of the time step",
        bound="positive",
        flag="--sample-dt",
        metavar="S",
        sweep_key="sample_dt",
    )
    dt: float | None = option(
        None,
        label="time step dt",
        unit="s",
        cf_unit="s",
        description="MuJoCo RK4 time step",
        note=(
            "0.00125, or 0.00125/n <= T_Z/640 for a spring with T_Z < 0.8 s; a segmented coil "
            "0.0025 unless its fastest mode needs less; the fixed step of exact/cubic, or caps "
            "their adaptive step"
        ),
        bound="positive",
        flag="--dt",
        metavar="S",
        sweep_key="dt",
    )
    allow_long: bool = option(
        False,
        label="allow_long",
        unit="",
        cf_unit="1",
        description="run even beyond the budget (samples over 2 GiB, or an estimated hour of work)",
        kind="bool",
        bound=None,
        flag="--allow-long",
    )

    def __post_init__(self) -> None:
        for name, (opt, _) in options_of(RunSettings).items():
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, check_value(name, opt, value))

    def as_kwargs(self) -> dict[str, Any]:
        """The settings as keywords of ``simulate`` and ``check_run``."""
        return {name: getattr(self, name) for name in options_of(RunSettings)}
