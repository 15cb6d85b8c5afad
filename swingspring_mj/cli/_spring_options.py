"""The real-spring options of every command that builds the MuJoCo model: a massive coil, a
finite bob and losses (:class:`~swingspring_mj.core._spring_options.SpringOptions`).

The options group, :func:`spring_options_from` (the parsed flags -> ``SpringOptions``, checked
by the library) and :func:`check_spring_run` (refuses the options for an engine that models the
point mass only, before any run). The flags of the library's parameters are registered here.
"""

from __future__ import annotations

import argparse

from swingspring_mj.cli._common import add_flags

# SpringOptions / tune parameters (SwingSpringError.parameter) -> the flags that set them
add_flags(
    spring_mass_kg="--spring-mass",
    segments="--segments",
    bending_stiffness_nm_per_rad="--bending-stiffness",
    bob_radius_m="--bob-radius",
    bob_shape="--bob-shape",
    bob_height_m="--bob-height",
    coil_radius_m="--coil-radius",
    air_density_kg_m3="--air-density",
    air_viscosity_pa_s="--air-viscosity",
    damping_ns_per_m="--damping",
)

STANDARD_AIR_DENSITY = 1.204
STANDARD_AIR_VISCOSITY = 1.81e-5


def add_spring_options(
    p: argparse.ArgumentParser, *, air: bool = True, hidden: bool = False
) -> None:
    """The real-spring options group (all default to the paper's point mass).

    ``air=False`` leaves out the loss options (``tune``: losses do not move the modes);
    ``hidden=True`` parses them without listing them in ``--help`` (a command that refuses them
    with its reason, ``reproduce``).
    """
    g = p.add_argument_group(
        "real spring (MuJoCo only; default: the paper's point mass on a massless, lossless spring)"
    )
    if hidden:
        g = _Hidden(g)
    g.add_argument(
        "--spring-mass", type=float, default=0.0, metavar="KG", help="mass of the coil, kg (0)"
    )
    g.add_argument(
        "--segments",
        type=int,
        default=None,
        metavar="N",
        help="segments of the coil model (16 for a massive coil, else 1)",
    )
    g.add_argument(
        "--bending-stiffness",
        type=float,
        default=0.0,
        metavar="NM_PER_RAD",
        help="bending stiffness of the whole coil B/L, N m/rad (0: bends freely)",
    )
    g.add_argument(
        "--bob-radius", type=float, default=0.0, metavar="M", help="bob radius, m (0: a point)"
    )
    g.add_argument(
        "--bob-shape",
        choices=("sphere", "cylinder"),
        default="sphere",
        help="shape of a finite bob (sphere; a cylinder hangs axis vertical)",
    )
    g.add_argument(
        "--bob-height",
        type=float,
        default=0.0,
        metavar="M",
        help="height of a cylindrical bob, m (0: its diameter)",
    )
    g.add_argument(
        "--coil-radius",
        type=float,
        default=0.02,
        metavar="M",
        help="radius of the coil's windings, m (0.02): rotary inertia, drag geoms",
    )
    if not air:
        return
    g.add_argument(
        "--air",
        action="store_true",
        help=f"standard air (density {STANDARD_AIR_DENSITY:g} kg/m^3, viscosity "
        f"{STANDARD_AIR_VISCOSITY:g} Pa s) on the bob and the coil; needs --bob-radius",
    )
    g.add_argument(
        "--air-density",
        type=float,
        default=None,
        metavar="KG_M3",
        help="air density, kg/m^3 (0, or 1.204 with --air)",
    )
    g.add_argument(
        "--air-viscosity",
        type=float,
        default=None,
        metavar="PA_S",
        help="air viscosity, Pa s (0, or 1.81e-5 with --air)",
    )
    g.add_argument(
        "--damping",
        type=float,
        default=0.0,
        metavar="NS_PER_M",
        help="internal damping of the spring (slide damping), N s/m (0)",
    )


class _Hidden:
    """An argument group whose arguments parse but do not show in ``--help``."""

    def __init__(self, group) -> None:
        self._group = group

    def add_argument(self, *names: str, **kwargs):
        kwargs["help"] = argparse.SUPPRESS
        return self._group.add_argument(*names, **kwargs)


_DEFAULTS = {
    "spring_mass": 0.0,
    "segments": None,
    "bending_stiffness": 0.0,
    "bob_radius": 0.0,
    "bob_shape": "sphere",
    "bob_height": 0.0,
    "coil_radius": 0.02,
    "air": False,
    "air_density": None,
    "air_viscosity": None,
    "damping": 0.0,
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
    from swingspring_mj.core._spring_options import SpringOptions

    spring_mass = args.spring_mass
    segments = args.segments
    if segments is None:
        # a bad spring mass is refused by SpringOptions below; only pick the default here
        heavy = isinstance(spring_mass, float) and spring_mass > 0.0
        segments = 16 if heavy else 1
    air = getattr(args, "air", False)
    density = getattr(args, "air_density", None)
    viscosity = getattr(args, "air_viscosity", None)
    if density is None:
        density = STANDARD_AIR_DENSITY if air else 0.0
    if viscosity is None:
        viscosity = STANDARD_AIR_VISCOSITY if air else 0.0
    return SpringOptions(
        spring_mass_kg=spring_mass,
        segments=segments,
        bending_stiffness_nm_per_rad=args.bending_stiffness,
        bob_radius_m=args.bob_radius,
        bob_shape=args.bob_shape,
        bob_height_m=args.bob_height,
        coil_radius_m=args.coil_radius,
        air_density_kg_m3=density,
        air_viscosity_pa_s=viscosity,
        damping_ns_per_m=getattr(args, "damping", 0.0),
    )


def check_spring_run(args: argparse.Namespace, engine: str | None = None):
    """The options of the run, refused for an engine that models the point mass only.

    Returns the options (``None`` for the point mass, so the engines take their unchanged
    path); call it before any costly set-up.
    """
    from swingspring_mj.core._spring_options import check_engine_options

    options = spring_options_from(args)
    check_engine_options(engine or args.engine, options)
    return None if options.is_point_mass else options


def engine_kwargs(options) -> dict:
    """``options=`` for :func:`~swingspring_mj.simulate` when the spring is a real one."""
    return {} if options is None else {"options": options}
