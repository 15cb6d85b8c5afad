"""The real-spring options of every command that builds the MuJoCo model: a massive coil, a
finite bob and losses (:class:`~swingspring_mj.core._spring_options.SpringOptions`).

The options group, :func:`spring_options_from` (the parsed flags -> ``SpringOptions``, checked
by the library) and :func:`check_spring_run` (refuses the options for an engine that models the
point mass only, before any run). Flags, types, defaults and ``--help`` come from the schema
(:class:`~swingspring_mj.core.real_spring.options.SpringOptions` and its field metadata).
"""

from __future__ import annotations

import argparse

from swingspring_mj.cli._common import add_options, cli_default, dest_of
from swingspring_mj.core._schema import (
    STANDARD_AIR_DENSITY,
    STANDARD_AIR_VISCOSITY,
    default_segments,
    format_number,
    options_of,
)
from swingspring_mj.core.real_spring.options import SpringOptions

_SHAPE = ("spring_mass_kg", "segments", "bending_stiffness_nm_per_rad", "bob_radius_m")
_SHAPE += ("bob_shape", "bob_height_m", "coil_radius_m", "coil_model")
_AIR = ("air_density_kg_m3", "air_viscosity_pa_s")
_LOSSES = ("damping_ns_per_m",)


def add_spring_options(
    p: argparse.ArgumentParser, *, air: bool = True, hidden: bool = False
) -> None:
    """The real-spring options group (all default to the paper's point mass), generated from
    the :class:`~swingspring_mj.core.real_spring.options.SpringOptions` schema.

    ``air=False`` leaves out the loss options (``tune``: losses do not move the modes);
    ``hidden=True`` parses them without listing them in ``--help`` (a command that refuses them
    with its reason, ``reproduce``).
    """
    g = p.add_argument_group(
        "real spring (MuJoCo only; default: the paper's point mass on a massless, lossless spring)"
    )
    add_options(g, SpringOptions, names=_SHAPE, hidden=hidden)
    if not air:
        return
    g.add_argument(
        "--air",
        action="store_true",
        help=argparse.SUPPRESS
        if hidden
        else f"standard air (density {format_number(STANDARD_AIR_DENSITY)} kg/m^3, viscosity "
        f"{format_number(STANDARD_AIR_VISCOSITY)} Pa s) on the bob and the coil; needs "
        "--bob-radius",
    )
    add_options(g, SpringOptions, names=_AIR + _LOSSES, hidden=hidden)


_DEFAULTS = {
    **{
        dest_of(opt.flag): cli_default(opt, default)
        for opt, default in options_of(SpringOptions).values()
        if opt.flag is not None
    },
    "air": False,
}
"""The parser's defaults of the group (the paper's point mass)."""


def asked_flags(args: argparse.Namespace) -> list[str]:
    """The real-spring options given with a value other than the default, as command-line
    words (``["--spring-mass", "0.1", "--air"]``) - decided without importing MuJoCo.

    A value equal to the default (``--spring-mass 0``) is the point mass and not listed; a bad
    value (NaN, a negative mass) is listed, so that it is refused rather than ignored.
    """
    words: list[str] = []
    for dest, default in _DEFAULTS.items():
        value = getattr(args, dest, default)
        if (value is None and default is None) or (default is not None and value == default):
            continue
        words.append("--" + dest.replace("_", "-"))
        if isinstance(value, float):
            words.append(f"{value:g}")
        elif not isinstance(value, bool):  # --air is a switch
            words.append(str(value))
    return words


def real_spring_asked(args: argparse.Namespace) -> bool:
    """True if any real-spring option holds other than its default (:func:`asked_flags`), so a
    command that needs no model for the point mass (``info``) stays light."""
    return bool(asked_flags(args))


def spring_options_from(args: argparse.Namespace):
    """The :class:`~swingspring_mj.core._spring_options.SpringOptions` of the parsed flags.

    ``--segments`` defaults to 16 for a massive coil (as ``tune``) and 1 for a massless one;
    ``--air`` sets standard air, and ``--air-density``/``--air-viscosity`` override either
    value. Every value is checked by ``SpringOptions``.
    """
    values = {}
    for name, (opt, default) in options_of(SpringOptions).items():
        values[name] = getattr(args, dest_of(opt.flag), cli_default(opt, default))
    if values["segments"] is None:
        # a bad spring mass is refused by SpringOptions below; only pick the default here
        values["segments"] = default_segments(values["spring_mass_kg"])
    air = getattr(args, "air", False)
    for name, standard in zip(_AIR, (STANDARD_AIR_DENSITY, STANDARD_AIR_VISCOSITY), strict=True):
        if values[name] is None:
            values[name] = standard if air else 0.0
    return SpringOptions(**values)


def check_spring_run(args: argparse.Namespace, engine: str | None = None):
    """The options of the run, refused for an engine that models the point mass only.

    Returns the options (``None`` for the point mass, so the engines take their unchanged
    path); call it before any costly set-up.
    """
    from swingspring_mj._engines import check_engine_options

    options = spring_options_from(args)
    check_engine_options(engine or args.engine, options)
    return None if options.is_point_mass else options


def engine_kwargs(options) -> dict:
    """``options=`` for :func:`~swingspring_mj.simulate` when the spring is a real one."""
    return {} if options is None else {"options": options}
