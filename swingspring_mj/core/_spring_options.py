"""A real swinging spring: massive coil, finite bob, losses, built with ``MjSpec``.

:class:`SpringOptions` describes what the paper's idealisation leaves out; ``SpringOptions()``
(all defaults) is the point mass on a massless, lossless spring, and the model built with it is
the unchanged ``models/swinging_spring.xml`` (bit for bit). Anything else is built by
:func:`apply_spring_options`, which replaces the one body of the XML by a chain:

Coil models
    A massive coil is this chain, or for a point bob without bending stiffness the tendon coil
    (``coil_model``, :func:`coil_kind`): point masses on slides joined by spring tendons, the
    same masses, springs and equilibrium with a diagonal mass matrix (docs/real_spring.md,
    "Coil models").
Massive coil
    The coil of mass ``M`` (``spring_mass_kg``) is cut into ``n`` segments (``segments``). Each
    segment is a body whose frame starts at its top node, with a ball joint there (bending) and
    a slide joint along its own axis (stretch, stiffness ``n k`` so the chain's series stiffness
    is ``k``, damping ``n c`` for the same reason). The masses are the lumped-mass (trapezoid)
    discretisation of a uniform rod: ``M / n`` at every inner node and ``M / (2 n)`` at the end
    node, added to the bob (the half at the pivot does not move). This placement makes the
    chain's axial eigenfrequencies converge to the continuum's at ``O(1/n^2)``; putting the
    whole ``M/n`` of every segment at its lower end converges at ``O(1/n)`` only. Each node
    mass carries the rotary inertia of a ring of the coil radius ``r_c`` (``coil_radius_m``):
    ``mu r_c^2`` about the axis, ``mu r_c^2 / 2`` across it.
Equilibrium
    Segment ``i`` (from the top) carries the weight below it, ``T_i = g sum_{j >= i} mu_j``, so
    its equilibrium length is ``L0/n + T_i/(n k)``: the hanging coil is stretched non-uniformly.
    Each slide's ``springref`` is set so that ``s = 0`` is that length; the whole chain then
    hangs at rest in ``qpos0``. The total stretch sums exactly to ``(m + M/2) g / k``, so the
    equilibrium distance pivot-to-bob-centre is ``l = L0 + (m + M/2) g / k``.
Bending
    ``bending_stiffness_nm_per_rad`` is the coil's bending stiffness as a whole, ``B / L`` (a
    moment per radian of uniform bend); each of the ``n - 1`` inner ball joints gets ``n`` times
    it (joints in series, like the slides). The joint at the pivot stays free. Zero is a chain
    that bends freely; a large value is the rigid-bending limit (a physical pendulum).
Finite bob
    A sphere (or an upright cylinder) of radius ``bob_radius_m`` and mass ``m``, centred on the
    end of the coil at ``bob_site``, with its real inertia (``2/5 m r^2``; cylinder
    ``m (3 r^2 + h^2) / 12`` across, ``m r^2 / 2`` along the axis). Zero radius is the point
    mass of the paper.
Losses
    Air (``air_density_kg_m3``, ``air_viscosity_pa_s``; :data:`STANDARD_AIR`) acts through
    MuJoCo's ellipsoid fluid model on the bob's geom (its real shape) and, for a massive coil,
    on one cylinder geom of radius ``r_c`` per inner node, covering the coil between the
    midpoints of the two segments that meet there. ``damping_ns_per_m`` is the internal damping
    of the whole spring (force per unit stretch rate), ``n`` times it on every slide.

The parameters keep their meaning (:class:`~swingspring_mj.core._params.SpringParams`): ``m`` is the
bob's mass, ``k`` the whole spring's stiffness, ``g`` gravity, and ``l`` the equilibrium distance
from the pivot to the bob's centre. For a massive coil ``params.l0 = l - m g / k`` is *not* the
coil's unstretched length; that is :func:`rest_length` ``= l - (m + M/2) g / k``. Paper
coordinates are unchanged: the bob (``bob_site``, sensors ``bob_pos``/``bob_vel``) from its
equilibrium point, ``l`` below the pivot, ``z`` up.

The code is the package :mod:`swingspring_mj.core.real_spring` (``options``, ``geometry``,
``build``, ``engine``); this module keeps the names together for the callers that import them
from here. :func:`simulate_real_spring` runs such a model with ``mujoco.rollout`` in chunks and
returns the
same :class:`~swingspring_mj.Trajectory` as the point-mass engine, with MuJoCo's own
energy and the total angular momentum of the system (the exact engine's formulas are for the
point mass only); :func:`run_real_spring` also returns the states and the dissipated power.
"""

from __future__ import annotations

from swingspring_mj.core._schema import MAX_SEGMENTS, STANDARD_AIR
from swingspring_mj.core.real_spring.build import INTEGRATORS, apply_spring_options, coil_points
from swingspring_mj.core.real_spring.engine import (
    ANGULAR_MOMENTUM_KIND,
    ENERGY_KIND,
    MAX_OMEGA_DT,
    SEGMENTED_DT,
    SEGMENTED_STEPS_PER_PERIOD_Z,
    RealRun,
    _real_model,
    check_real_time_step,
    default_real_time_step,
    real_state_to_qpos_qvel,
    run_real_spring,
    simulate_real_spring,
)
from swingspring_mj.core.real_spring.geometry import (
    coil_kind,
    equilibrium_length,
    node_masses,
    rest_length,
    segment_lengths,
)
from swingspring_mj.core.real_spring.options import POINT_MASS, SpringOptions

__all__ = [
    "ANGULAR_MOMENTUM_KIND",
    "ENERGY_KIND",
    "INTEGRATORS",
    "MAX_OMEGA_DT",
    "MAX_SEGMENTS",
    "POINT_MASS",
    "SEGMENTED_DT",
    "SEGMENTED_STEPS_PER_PERIOD_Z",
    "STANDARD_AIR",
    "RealRun",
    "SpringOptions",
    "_real_model",
    "apply_spring_options",
    "check_real_time_step",
    "coil_kind",
    "coil_points",
    "default_real_time_step",
    "equilibrium_length",
    "node_masses",
    "real_state_to_qpos_qvel",
    "rest_length",
    "run_real_spring",
    "segment_lengths",
    "simulate_real_spring",
]
