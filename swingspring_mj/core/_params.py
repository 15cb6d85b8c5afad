"""Physical parameters of the swinging spring and the quantities derived from them.

Conventions (Holm & Lynch, section 2): ``omega_R = sqrt(g/l)`` is the pendular frequency,
``omega_Z = sqrt(k/m)`` the vertical (elastic) frequency, ``l0 = l - m g / k`` the unstretched
length, ``lam = l0 omega_Z**2 / l**2`` the cubic coupling of the Lagrangian (per unit mass) and
``kappa = lam / (4 omega_R)`` the coupling of the modulation equations (units 1/(m s)).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._schema import check_value, option, options_of

__all__ = ["PAPER_PARAMS", "SpringParams", "require_params"]

# derived quantities that must be positive and finite (the engines divide by them and the
# model places the pivot at 2 l): name in messages -> how to compute it
_DERIVED: dict[str, Callable[[SpringParams], float]] = {
    "pivot height 2 l": lambda p: 2.0 * p.l,
    "moment m l^2": lambda p: p.m * p.l**2,
    "static stretch m g / k": lambda p: p.spring_stretch,
    "pendular frequency omega_R": lambda p: p.omega_R,
    "vertical frequency omega_Z": lambda p: p.omega_Z,
    "coupling lambda": lambda p: p.lam,
    "coupling kappa": lambda p: p.kappa,
    "pendular period": lambda p: p.period_R,
    "vertical period": lambda p: p.period_Z,
}


def _blame(params: SpringParams) -> str:
    """The defining parameter farthest from 1 in magnitude (the likely culprit of an overflow)."""
    return max("mlgk", key=lambda key: abs(math.log10(getattr(params, key))))


def _check_derived(params: SpringParams) -> None:
    """Refuse parameters whose derived quantities overflow or underflow in floating point
    (e.g. ``l = 1e308``: the pivot height ``2 l`` and ``m l^2`` are infinite), before any
    engine divides by them."""
    for name, compute in _DERIVED.items():
        try:
            value = compute(params)
        except (OverflowError, ZeroDivisionError):
            value = math.inf
        if not (math.isfinite(value) and value > 0.0):
            raise InputError(
                f"the {name} = {value:g} is not a positive finite number for m = {params.m:g} "
                f"kg, l = {params.l:g} m, g = {params.g:g} m/s^2, k = {params.k:g} N/m: the values "
                "are beyond the range of floating point; give values nearer to 1 in SI units",
                parameter=_blame(params),
            )


@dataclass(frozen=True)
class SpringParams:
    """Mass, equilibrium length, gravity and spring constant, validated on construction.

    Parameters
    ----------
    m : float
        Mass of the bob, kg.
    l : float
        Length of the spring at equilibrium (pivot to hanging bob), m.
    g : float
        Gravitational acceleration, m/s^2.
    k : float
        Spring constant, N/m.

    Notes
    -----
    The default values are the paper's case: ``m = 1, l = 1, g = pi^2, k = 4 pi^2``, so that
    ``omega_R = pi``, ``omega_Z = 2 pi`` and ``l0 = 0.75 m``.
    """

    m: float = option(
        1.0,
        label="mass m",
        unit="kg",
        cf_unit="kg",
        description="bob mass",
        note="1",
        bound="positive",
        flag="--mass",
        metavar="M",
        sweep_key="m",
    )
    l: float = option(
        1.0,
        label="length l",
        unit="m",
        cf_unit="m",
        description="equilibrium length",
        note="1",
        bound="positive",
        flag="--length",
        metavar="L",
        sweep_key="l",
    )
    g: float = option(
        math.pi**2,
        label="gravity g",
        unit="m/s^2",
        cf_unit="m s-2",
        description="gravity",
        note="pi^2",
        bound="positive",
        flag="--gravity",
        metavar="G",
        sweep_key="g",
    )
    k: float = option(
        4.0 * math.pi**2,
        label="stiffness k",
        unit="N/m",
        cf_unit="N m-1",
        description="spring constant",
        note="4 pi^2",
        bound="positive",
        flag="--stiffness",
        metavar="K",
        sweep_key="k",
    )

    def __post_init__(self) -> None:
        for key, (opt, _) in options_of(SpringParams).items():
            object.__setattr__(self, key, check_value(key, opt, getattr(self, key)))
        if self.l0 <= 0.0:
            k_min = self.m * self.g / self.l
            raise InputError(
                f"the unstretched length l0 = l - m g / k = {self.l0:.6g} m is not positive for "
                f"m = {self.m:g} kg, l = {self.l:g} m, g = {self.g:g} m/s^2, k = {self.k:g} N/m: "
                f"the spring would have to push the bob; use a stiffness k > m g / l = {k_min:.6g} "
                "N/m or change m, g or l",
                parameter="k",
            )
        _check_derived(self)

    # ----------------------------------------------------------------- derived quantities
    @property
    def omega_R(self) -> float:
        """Pendular (swing) angular frequency ``sqrt(g/l)``, rad/s."""
        return math.sqrt(self.g / self.l)

    @property
    def omega_Z(self) -> float:
        """Elastic (vertical) angular frequency ``sqrt(k/m)``, rad/s."""
        return math.sqrt(self.k / self.m)

    @property
    def l0(self) -> float:
        """Unstretched length of the spring ``l - m g / k``, m."""
        return self.l - self.m * self.g / self.k

    @property
    def lam(self) -> float:
        """Cubic coupling ``lambda = l0 omega_Z^2 / l^2`` of the Lagrangian (2.1), 1/(m s^2)."""
        return self.l0 * self.omega_Z**2 / self.l**2

    @property
    def kappa(self) -> float:
        """Modulation coupling ``kappa = lambda / (4 omega_R)`` of eqs. (2.8)-(2.10), 1/(m s)."""
        return self.lam / (4.0 * self.omega_R)

    @property
    def tuning(self) -> float:
        """Tuning ratio ``omega_Z / (2 omega_R)``; exactly 1 at the 2:1:1 resonance."""
        return self.omega_Z / (2.0 * self.omega_R)

    @property
    def period_R(self) -> float:
        """Period of the linear pendular mode ``2 pi / omega_R``, s."""
        return 2.0 * math.pi / self.omega_R

    @property
    def period_Z(self) -> float:
        """Period of the linear vertical mode ``2 pi / omega_Z``, s."""
        return 2.0 * math.pi / self.omega_Z

    @property
    def spring_stretch(self) -> float:
        """Static stretch of the spring at equilibrium ``m g / k = l - l0``, m."""
        return self.m * self.g / self.k

    def is_resonant(self, rtol: float = 1e-9) -> bool:
        """True when ``omega_Z = 2 omega_R`` to relative tolerance ``rtol``."""
        return abs(self.tuning - 1.0) <= rtol

    def as_dict(self) -> dict[str, float]:
        """The four defining parameters, SI units."""
        return {"m": self.m, "l": self.l, "g": self.g, "k": self.k}

    def derived(self) -> dict[str, float]:
        """The derived quantities, SI units, keyed by name."""
        return {
            "omega_R": self.omega_R,
            "omega_Z": self.omega_Z,
            "l0": self.l0,
            "lambda": self.lam,
            "kappa": self.kappa,
            "tuning": self.tuning,
            "period_R": self.period_R,
            "period_Z": self.period_Z,
        }

    @classmethod
    def with_tuning(
        cls, tuning: float, *, m: float = 1.0, l: float = 1.0, g: float = math.pi**2
    ) -> SpringParams:
        """The spring of mass ``m`` (kg), length ``l`` (m) and gravity ``g`` (m/s^2) whose
        tuning ratio ``omega_Z / (2 omega_R)`` is ``tuning``: ``k = 4 tuning^2 m g / l`` (N/m).

        ``omega_Z^2 = k / m = 4 tuning^2 omega_R^2``; ``l0`` and ``kappa`` follow from ``k``.
        A classmethod, not a copy of an existing spring: the stiffness of a given ``m, l, g``
        may be too soft to hold the bob while the tuned one is not.

        Raises
        ------
        SwingSpringError
            For a value that is not positive and finite (``parameter`` ``"tuning"``, ``"m"``,
            ``"l"`` or ``"g"``), or a tuning so low that the spring cannot hold the bob
            (``l0 <= 0``, i.e. ``tuning <= 1/2``).
        """
        from swingspring_mj.core._validate import positive_finite

        r = positive_finite(tuning, "tuning ratio", "(omega_Z / (2 omega_R))", parameter="tuning")
        m = positive_finite(m, "mass m", "kg", parameter="m")
        l = positive_finite(l, "length l", "m", parameter="l")
        g = positive_finite(g, "gravity g", "m/s^2", parameter="g")
        # this order of the products is the one the sweep files were made with (bit for bit)
        return cls(m=m, l=l, g=g, k=4.0 * r**2 * m * g / l)

    def with_frequencies(
        self, omega_R: float, omega_Z: float, *, length: float | None = None
    ) -> SpringParams:
        """The point mass ``m`` at this length ``l`` (or ``length``, m) that swings at
        ``omega_R`` and bounces at ``omega_Z`` (rad/s): ``g = omega_R^2 l`` (an effective
        gravity), ``k = m omega_Z^2``.

        The *equivalent point mass* of a real spring (massive coil, finite bob) whose own
        small-oscillation frequencies these are and whose bob hangs ``l`` below the pivot (to
        its centre, at rest): the paper's theory at the frequencies the spring has and at its
        true length. The point-mass motion depends on ``omega_R``, ``omega_Z`` and ``l`` only
        (``l0 = l (1 - omega_R^2 / omega_Z^2)``, ``kappa = (omega_Z^2 - omega_R^2) / (4 l
        omega_R)``), and the length is what the coupling scales with: the bob's excursion in
        metres is a swing angle ``x / l`` and a relative stretch ``z / l`` whatever the coil's
        mass does to the frequencies. (The Rayleigh picture of a uniform coil of mass ``M``:
        about a third of it moves with the bob, all of it feels gravity, so the swing has
        ``omega_R^2 = g (m + M/2) / ((m + M/3) l)`` - a larger effective gravity, not a
        shorter pendulum. A point mass at ``g / omega_R^2 < l`` gets the step right but the
        modulation period short by 1.5-5.8 % at ``M/m`` = 0.1-0.5; at the true ``l`` it is
        within 0.03-0.42 %.) A finite bob's own rotational inertia ``m rho^2`` enters the
        swing's inertia but not the pull on the spring: its coupling is that of the length
        ``sqrt(l^2 + rho^2)``, which the caller passes as ``length``
        (:func:`~swingspring_mj.measure._measure.swing_length`). For the point mass's own
        frequencies and length it is the point mass itself.
        """
        from swingspring_mj.core._validate import positive_finite

        w_r = positive_finite(omega_R, "swing frequency omega_R", "rad/s", parameter="omega_R")
        w_z = positive_finite(omega_Z, "bounce frequency omega_Z", "rad/s", parameter="omega_Z")
        l = self.l if length is None else positive_finite(length, "length", "m", parameter="l")
        if w_r == self.omega_R and w_z == self.omega_Z and l == self.l:
            return self
        return SpringParams(m=self.m, l=l, g=w_r**2 * l, k=self.m * w_z**2)


PAPER_PARAMS = SpringParams()
"""The case of Holm & Lynch's numerical section: m = 1 kg, l = 1 m, g = pi^2, k = 4 pi^2."""


def require_params(value: object, name: str = "params") -> SpringParams:
    """``value`` if it is a :class:`SpringParams`, else an :class:`InputError` naming ``name``
    (``build_model("paper")`` would fail inside on ``"paper".m``)."""
    if not isinstance(value, SpringParams):
        raise InputError(
            f"{name} = {value!r} (a {type(value).__name__}) is not a spring; give "
            "SpringParams(m=, l=, g=, k=) (e.g. PAPER_PARAMS)",
            parameter=name,
        )
    return value
