"""What a real swinging spring adds to the paper's point mass: :class:`SpringOptions`.

A light module (no MuJoCo): the CLI builds and checks the options before it loads the model,
and every field's unit, bounds, flag and sweep key are its schema metadata
(:mod:`swingspring_mj.core._schema`). The model that the options describe is built by
:mod:`swingspring_mj.core._spring_options`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._schema import (
    BOB_SHAPES,
    COIL_MODELS,
    MAX_SEGMENTS,
    STANDARD_AIR,
    STANDARD_AIR_DENSITY,
    STANDARD_AIR_VISCOSITY,
    check_value,
    format_number,
    option,
    options_of,
)

__all__ = ["POINT_MASS", "SpringOptions"]


#: Least mass (kg) and rotary inertia (kg m^2) of one coil node: 100x MuJoCo's mjMINVAL.
MIN_COIL_NODE = 1e-13


@dataclass(frozen=True)
class SpringOptions:
    """What a real swinging spring adds to the paper's point mass on a massless spring.

    Every field is in SI units and validated on construction; ``SpringOptions()`` is the paper's
    idealisation (and builds the unchanged XML model).

    Parameters
    ----------
    spring_mass_kg : float
        Mass ``M`` of the coil, kg (0: massless).
    segments : int
        Number ``n`` of segments the coil is cut into (1 for a massless coil).
    bending_stiffness_nm_per_rad : float
        Bending stiffness of the whole coil ``B / L``, N m/rad (0: bends freely); each inner
        joint gets ``n`` times it.
    bob_radius_m : float
        Radius of the bob, m (0: point mass).
    bob_shape : {"sphere", "cylinder"}
        Shape of a finite bob; a cylinder hangs with its axis vertical.
    bob_height_m : float
        Height of a cylindrical bob, m (0: its diameter).
    coil_radius_m : float
        Radius of the coil's windings, m: the rotary inertia of the coil's node masses and the
        radius of its air-drag geoms (massive coil only).
    air_density_kg_m3, air_viscosity_pa_s : float
        Air density (kg/m^3) and dynamic viscosity (Pa s) for MuJoCo's ellipsoid fluid model
        (0, 0: no air). :meth:`with_standard_air` sets :data:`STANDARD_AIR`.
    coil_model : {"auto", "chain", "tendons", "tree"}
        How a massive coil is modelled: ``"chain"`` nested bodies on ball and slide joints
        (bending stiffness, each ring's rotary inertia tilting with its segment; a dense mass
        matrix), ``"tendons"`` point masses on slides joined by spring tendons (a diagonal
        mass matrix, ~3x faster; no bending stiffness; every ring's tilt on the bob),
        ``"tree"`` the spring tendons on a frame hinged at the pivot with the nodes in a tree
        (each ring's tilt with its own segment as tendon armature: the chain's modes, a finite
        bob's rocking too; no bending stiffness; two or more segments; cheaper per step than
        the chain above ~10 segments). ``"auto"`` takes the tendons for a coil of two or more
        segments without bending stiffness and with a point bob (a finite bob's rotary inertia
        rocks on the coil's end), else the chain; it never takes the tree
        (:func:`~swingspring_mj.core.real_spring.geometry.coil_kind`).
    damping_ns_per_m : float
        Internal damping of the whole spring, N s/m (force per unit stretch rate).
    """

    spring_mass_kg: float = option(
        0.0,
        label="spring mass",
        unit="kg",
        cf_unit="kg",
        description="mass of the coil",
        note="0: massless",
        flag="--spring-mass",
        metavar="KG",
        sweep_key="spring_mass",
    )
    segments: int = option(
        1,
        label="segments",
        unit="",
        cf_unit="1",
        description="segments of the coil model",
        note="16 for a massive coil, else 1",
        kind="int",
        bound=None,
        maximum=MAX_SEGMENTS,
        flag="--segments",
        metavar="N",
        cli_default=None,
        sweep_key="segments",
    )
    bending_stiffness_nm_per_rad: float = option(
        0.0,
        label="bending stiffness",
        unit="N m/rad",
        cf_unit="N m rad-1",
        description="bending stiffness of the whole coil B/L",
        note="0: bends freely",
        flag="--bending-stiffness",
        metavar="NM_PER_RAD",
        sweep_key="bending_stiffness",
    )
    bob_radius_m: float = option(
        0.0,
        label="bob radius",
        unit="m",
        cf_unit="m",
        description="bob radius",
        note="0: a point",
        flag="--bob-radius",
        metavar="M",
        sweep_key="bob_radius",
    )
    bob_shape: str = option(
        "sphere",
        label="bob shape",
        unit="",
        cf_unit="",
        description="shape of a finite bob",
        note="sphere; a cylinder hangs axis vertical",
        kind="choice",
        bound=None,
        choices=BOB_SHAPES,
        flag="--bob-shape",
        sweep_key="bob_shape",
    )
    bob_height_m: float = option(
        0.0,
        label="bob height",
        unit="m",
        cf_unit="m",
        description="height of a cylindrical bob",
        note="0: its diameter",
        flag="--bob-height",
        metavar="M",
        sweep_key="bob_height",
    )
    coil_radius_m: float = option(
        0.02,
        label="coil radius",
        unit="m",
        cf_unit="m",
        description="radius of the coil's windings",
        note="0.02: rotary inertia, drag geoms",
        flag="--coil-radius",
        metavar="M",
        sweep_key="coil_radius",
    )
    air_density_kg_m3: float = option(
        0.0,
        label="air density",
        unit="kg/m^3",
        cf_unit="kg m-3",
        description="air density",
        note=f"0, or {format_number(STANDARD_AIR_DENSITY)} with standard air",
        flag="--air-density",
        metavar="KG_M3",
        cli_default=None,
        sweep_key="air_density",
    )
    air_viscosity_pa_s: float = option(
        0.0,
        label="air viscosity",
        unit="Pa s",
        cf_unit="Pa s",
        description="air dynamic viscosity",
        note=f"0, or {format_number(STANDARD_AIR_VISCOSITY)} with standard air",
        flag="--air-viscosity",
        metavar="PA_S",
        cli_default=None,
        sweep_key="air_viscosity",
    )
    damping_ns_per_m: float = option(
        0.0,
        label="spring damping",
        unit="N s/m",
        cf_unit="N s m-1",
        description="internal damping of the whole spring (slide damping)",
        note="0",
        flag="--damping",
        metavar="NS_PER_M",
        sweep_key="damping",
    )

    coil_model: str = option(
        "auto",
        label="coil model",
        unit="",
        cf_unit="",
        description="model of a massive coil",
        note="auto: tendons for a point bob and no bending stiffness, else chain; tree: the "
        "tendons with each ring's tilt, the chain's physics without bending stiffness and "
        "cheaper than it above ~10 segments, for rings over ~1.2 mm",
        kind="choice",
        bound=None,
        choices=COIL_MODELS,
        flag="--coil-model",
    )

    def __post_init__(self) -> None:
        # the field name is the parameter the CLI maps to its flag
        for name, (opt, _) in options_of(SpringOptions).items():
            object.__setattr__(self, name, check_value(name, opt, getattr(self, name)))
        if self.spring_mass_kg == 0.0 and self.segments > 1:
            raise InputError(
                f"segments = {self.segments} needs a massive coil: a massless spring is one "
                "segment; give a spring mass > 0 kg or one segment",
                parameter="spring_mass_kg",
            )
        if self.has_air and self.bob_radius_m == 0.0:
            raise InputError(
                "air drag acts on the bob's shape, but the bob is a point (bob radius 0); give "
                "a bob radius > 0 m together with the air",
                parameter="bob_radius_m",
            )
        if self.spring_mass_kg > 0.0 and self.coil_radius_m == 0.0:
            raise InputError(
                "a massive coil needs a coil radius > 0 m (the rotary inertia of its windings)",
                parameter="coil_radius_m",
            )
        if self.spring_mass_kg > 0.0:
            self._check_coil_not_too_light()
        if self.coil_model != "auto" and self.spring_mass_kg == 0.0:
            raise InputError(
                f"coil model {self.coil_model!r} needs a massive coil: a massless spring has no "
                "coil to model; give a spring mass > 0 kg or leave the coil model at auto",
                parameter="coil_model",
            )
        if self.coil_model == "tree" and self.segments < 2:
            raise InputError(
                f"coil model 'tree' needs two or more segments, but segments = {self.segments}: "
                "one segment is the XML's ball and slide (the chain's); give segments >= 2 or "
                "the coil model chain",
                parameter="coil_model",
            )
        if self.coil_model in ("tendons", "tree") and self.bending_stiffness_nm_per_rad > 0.0:
            raise InputError(
                f"coil model {self.coil_model!r} has no bending stiffness, but bending stiffness "
                f"{self.bending_stiffness_nm_per_rad:g} N m/rad is given; use the coil model "
                "chain (or auto) for a stiff coil, or bending stiffness 0",
                parameter="coil_model",
            )

    def _check_coil_not_too_light(self) -> None:
        """Refuse a coil so light that MuJoCo cannot integrate its nodes.

        Each of the ``n`` nodes above the bob carries ``M/n`` and the rotary inertia
        ``(M/n) rc^2 / 2`` of its windings; MuJoCo refuses a moving body whose mass or inertia
        is below its ``mjMINVAL`` (1e-15). Both must be at least :data:`MIN_COIL_NODE` (100x
        that): such a coil is refused, not silently treated as massless (give 0 for that).
        """
        n, rc = self.segments, self.coil_radius_m
        node = self.spring_mass_kg / n
        if node >= MIN_COIL_NODE and 0.5 * node * rc**2 >= MIN_COIL_NODE:
            return
        least = 1.01 * MIN_COIL_NODE * n * max(1.0, 2.0 / rc**2)  # 1 % up: shown rounded
        raise InputError(
            f"spring mass {self.spring_mass_kg:g} kg is too light for {n} segments and coil "
            f"radius {rc:g} m: each node would carry {node:.3g} kg and {0.5 * node * rc**2:.3g} "
            f"kg m^2, below the least {MIN_COIL_NODE:g} of the model (MuJoCo refuses a moving "
            "body under 1e-15); give a spring mass of "
            f"at least {least:.2g} kg, or 0 kg for a massless spring",
            parameter="spring_mass_kg",
        )

    def describe(self) -> str:
        """The non-default fields in words (``"spring mass 0.1 kg, 4 segments"``)."""
        parts = []
        for name, (opt, default) in options_of(SpringOptions).items():
            value = getattr(self, name)
            if value == default:
                continue
            if opt.kind == "int":
                parts.append(f"{value} {opt.label}")
            elif name == "bob_shape":
                parts.append(f"{value} bob")
            elif opt.kind == "choice":
                parts.append(f"{opt.label} {value}")
            else:
                parts.append(f"{opt.label} {value:g} {opt.unit}")
        return ", ".join(parts) or "none (the point mass)"

    # -------------------------------------------------------------------------------- helpers
    @classmethod
    def with_standard_air(cls, **kwargs: Any) -> SpringOptions:
        """Options with :data:`STANDARD_AIR` (other fields as keyword arguments)."""
        return cls(
            air_density_kg_m3=STANDARD_AIR["density_kg_m3"],
            air_viscosity_pa_s=STANDARD_AIR["viscosity_pa_s"],
            **kwargs,
        )

    @property
    def is_point_mass(self) -> bool:
        """True for the paper's idealisation (every field at its default)."""
        return self == SpringOptions()

    @property
    def has_air(self) -> bool:
        return self.air_density_kg_m3 > 0.0 or self.air_viscosity_pa_s > 0.0

    @property
    def bob_height(self) -> float:
        """Height of a cylindrical bob, m (its diameter when not given)."""
        return self.bob_height_m or 2.0 * self.bob_radius_m

    @property
    def bob_volume(self) -> float:
        """Volume of the finite bob, m^3 (0 for a point)."""
        r = self.bob_radius_m
        if self.bob_shape == "cylinder":
            return math.pi * r**2 * self.bob_height
        return 4.0 / 3.0 * math.pi * r**3

    def bob_inertia(self, m: float):
        """Principal moments of inertia of the bob about its centre (x, y, z), kg m^2, shape
        (3,)."""
        import numpy as np

        r = self.bob_radius_m
        if self.bob_shape == "sphere":
            return np.full(3, 0.4 * m * r**2)
        h = self.bob_height
        across = m * (3.0 * r**2 + h**2) / 12.0
        return np.array([across, across, 0.5 * m * r**2])

    def as_dict(self) -> dict[str, float | int | str]:
        """The fields, JSON-serialisable."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


POINT_MASS = SpringOptions()
"""The paper's idealisation: a point mass on a massless, lossless spring."""
