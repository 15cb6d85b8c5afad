"""The geometry of a hanging real spring: node masses, segment lengths, the pivot height.

Segment ``i`` (from the top) carries the weight below it, ``T_i = g sum_{j >= i} mu_j``, so its
equilibrium length is ``L0/n + T_i/(n k)``: the hanging coil is stretched non-uniformly. The
total stretch sums exactly to ``(m + M/2) g / k``, so the equilibrium distance pivot-to-bob-centre
is ``l = L0 + (m + M/2) g / k``. No MuJoCo here.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core.real_spring.options import SpringOptions

__all__ = [
    "PIVOT_HEIGHT_IN_L",
    "check_bob_size",
    "coil_kind",
    "equilibrium_length",
    "node_masses",
    "pendular_moment",
    "pivot_height",
    "rest_length",
    "segment_lengths",
    "tilt_inertia",
    "tilt_split",
]

# The pivot hangs at 2 l above the world origin (the floor in scene.xml), so the bob swings
# at mid height whatever the length.
PIVOT_HEIGHT_IN_L = 2.0


def pivot_height(params: SpringParams) -> float:
    """World height of the pivot, m."""
    return PIVOT_HEIGHT_IN_L * params.l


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


#: Densest fluid the air drag may be given, kg/m^3: above every liquid at room temperature
#: (mercury: 13 534 kg/m^3); standard air is 1.204.
MAX_FLUID_DENSITY = 1.5e4


def check_bob_size(params: SpringParams, options: SpringOptions) -> None:
    """Refuse a bob whose top would reach the pivot's half of the length, and a fluid that the
    bob would float in.

    The bob reaches ``bob_radius`` (a sphere) or half its height (a cylinder, axis vertical)
    above its centre, which hangs ``l`` below the pivot; either must stay below ``l/2`` so the
    swinging bob stays clear of the pivot and of the coil above it. The air (or fluid) must be
    less dense than the bob (``m`` over its volume) and at most :data:`MAX_FLUID_DENSITY`:
    denser, the bob floats and MuJoCo's drag drives the run to NaN in its first steps.
    """
    if options.bob_shape == "cylinder" and options.bob_radius_m > 0.0:
        half = 0.5 * options.bob_height
        if half >= 0.5 * params.l:
            raise InputError(
                f"bob height {options.bob_height:g} m is too large: a cylinder whose centre "
                f"hangs l = {params.l:.4g} m below the pivot must be shorter than l, else its "
                "top comes closer to the pivot than l/2; give a shorter bob height or a "
                "longer spring",
                parameter="bob_height_m",
            )
    if options.bob_radius_m >= 0.5 * params.l:
        raise InputError(
            f"bob radius {options.bob_radius_m:g} m is too large: it must be below l/2 = "
            f"{0.5 * params.l:.4g} m (l = {params.l:.4g} m, pivot to bob centre), else the bob "
            "reaches the pivot; give a smaller bob radius",
            parameter="bob_radius_m",
        )
    rho = options.air_density_kg_m3
    if rho > 0.0 and options.bob_radius_m > 0.0:
        bob = params.m / options.bob_volume
        if rho > MAX_FLUID_DENSITY or rho >= bob:
            raise InputError(
                f"air density {rho:g} kg/m^3 is not physical for this bob: it must be below "
                f"the bob's own density {bob:.4g} kg/m^3 (m = {params.m:g} kg in "
                f"{options.bob_volume:.4g} m^3), which a bob that does not float needs, and at "
                f"most {MAX_FLUID_DENSITY:g} kg/m^3 (denser than any liquid); standard air is "
                "1.204 kg/m^3",
                parameter="air_density_kg_m3",
            )


def _check_geometry(params: SpringParams, options: SpringOptions) -> float:
    l0 = rest_length(params, options)
    if l0 <= 0.0:
        raise InputError(
            f"the coil's unstretched length L0 = l - (m + M/2) g / k = {l0:.6g} m is not positive "
            f"for l = {params.l:g} m, m = {params.m:g} kg, M = {options.spring_mass_kg:g} kg, "
            f"k = {params.k:g} N/m: the coil cannot hang that long; use a longer length l, a "
            "stiffer spring k or a lighter coil"
        )
    check_bob_size(params, options)
    return l0


def segment_lengths(params: SpringParams, options: SpringOptions) -> NDArray[np.float64]:
    """Equilibrium lengths of the segments from the top, m, shape (n,); they sum to ``l``."""
    l0 = _check_geometry(params, options)
    n = options.segments
    tension = params.g * np.cumsum(node_masses(params, options)[::-1])[::-1]
    return l0 / n + tension / (n * params.k)


def tilt_inertia(params: SpringParams, options: SpringOptions) -> float:
    """Rotary inertia that tilts with the coil, kg m^2: the rings' ``sum mu_i r_c^2 / 2`` and
    the bob's own across its axis (0 for a point bob)."""
    n = options.segments
    rings = 0.5 * options.spring_mass_kg * options.coil_radius_m**2 * (n - 0.5) / n
    bob = float(options.bob_inertia(params.m)[0]) if options.bob_radius_m > 0.0 else 0.0
    return rings + bob


def _ring_tilt_inertias(params: SpringParams, options: SpringOptions) -> NDArray[np.float64]:
    """The chain's rotary inertia across the axis that tilts with segment ``i``, kg m^2, shape
    (n,): node ``i``'s ring ``mu_i r_c^2 / 2``, the last with the bob's own (a point bob's
    ``1e-12 m l^2``, as :func:`~.build._node_inertia` gives it)."""
    n = options.segments
    mu = np.full(n, options.spring_mass_kg / n)
    mu[-1] = options.spring_mass_kg / (2 * n)
    inertia = 0.5 * mu * options.coil_radius_m**2
    if options.bob_radius_m > 0.0:
        inertia[-1] += float(options.bob_inertia(params.m)[0])
    else:
        inertia[-1] += 1e-12 * params.m * params.l**2
    return inertia


def tilt_split(
    params: SpringParams, options: SpringOptions
) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
    """How the tendon coil carries the chain's rotary inertia: ``(c, b, lever)``.

    The chain tilts node ``i``'s inertia ``I_i`` (:func:`_ring_tilt_inertias`) with its own
    segment; to second order about the hanging rest its kinetic energy is
    ``sum_i b_i |L_i w + dxi_i|^2 / 2``, with ``b_i = I_i / L_i^2`` (kg), ``w`` the tilt rate
    of the line from the pivot to the bob and ``dxi_i`` the rate of segment ``i``'s sideways
    offset across that line. The tendon coil carries

    * ``c`` (kg m^2) on a body that tilts with the pivot-to-bob line: exact for a straight coil
      at any amplitude and stretch, ``c = l^2 / sum(1 / b_i)``, the largest part of
      ``sum I_i`` that leaves a non-negative rest (the whole of it when every ``I_i / L_i``
      is the same; ``1 - 1/(2n)`` of it with the half ring at the bob);
    * the rest as the armature ``b_i`` of segment ``i``'s sideways offset plus ``lever_i``
      (m) times the line's tilt, ``lever_i = L_i - l / (b_i sum(1 / b_j))``: that makes the
      two sums equal for every motion to second order (the chain's modes exactly).

    ``lever`` is 0 for a uniform coil (then the armature sees the bending alone).
    """
    inertia = _ring_tilt_inertias(params, options)
    lengths = segment_lengths(params, options)
    b = inertia / lengths**2
    total = float(np.sum(1.0 / b))
    c = float(np.sum(lengths)) ** 2 / total
    lever = lengths - float(np.sum(lengths)) / (b * total)
    return c, b, lever


def pendular_moment(params: SpringParams, options: SpringOptions) -> float:
    """Moment of inertia of the hanging coil's node masses and the bob about the pivot,
    ``sum mu_i D_i^2``, kg m^2 (``D_i``: node ``i``'s distance from the pivot at rest)."""
    depth = np.cumsum(segment_lengths(params, options))
    return float(np.sum(node_masses(params, options) * depth**2))


def coil_kind(params: SpringParams, options: SpringOptions) -> str:
    """The coil model that :func:`~.build.apply_spring_options` builds: ``"chain"``,
    ``"tendons"`` or ``"tree"``.

    A forced ``options.coil_model`` is kept (``"tree"`` only so: ``"auto"`` never takes it).
    ``"auto"`` takes the tendon coil (a diagonal mass matrix, ~3x faster per step) where it is
    the chain's physics: a coil of two or more segments without bending stiffness (only the
    chain's ball joints carry it) and with a point bob. The criterion is the rotary inertia that
    tilts with the coil (:func:`tilt_inertia`): the tendon coil carries it on its bob, tilting
    with the line from the pivot, where the chain tilts each node's with its own segment. The
    two agree where the coil stays straight in the swing: the rings' inertia spread along it
    shifts the swing frequency by 6e-9 (``M = 0.1 kg``, ``r_c = 2 cm``; at most 3e-4 of
    ``tilt_inertia / pendular_moment`` in general), but a finite bob rocks on the coil's end
    (the swing 6.6e-6 off for a 3 cm sphere): that takes the chain. One segment is the XML's
    ball and slide either way: the chain. See docs/real_spring.md, "Coil models".

    The bound kept: in the coil's own vibrations (started by the straight initial coil) the
    rings tilt with the pivot's line, so the tendon coil's bob path leaves the chain's by about
    ``6.2e-6 (r_c / 1 mm)^2`` of the swing amplitude per 1000 s, at most about 1.3e-4 (the tuned
    16-segment spring of 0.1 kg), while the precession and the modulation period agree to 3e-6
    deg and 2e-5 s at the default 2 cm rings. Below 1e-5 of the amplitude over 1000 s that holds
    for ``r_c`` up to about 1.2 mm; beyond, the tree tendon coil (``coil_model="tree"``: each
    ring tilts with its own segment, 2e-7 at 2 cm; per step 2.0 times the tendon coil's and 0.75
    times the chain's at 16 segments) or the chain (``coil_model="chain"``, the cheaper of the
    two below about 10 segments).
    """
    if options.coil_model != "auto":
        return options.coil_model
    plain = options.bending_stiffness_nm_per_rad == 0.0 and options.bob_radius_m == 0.0
    return "tendons" if plain and options.segments > 1 else "chain"
