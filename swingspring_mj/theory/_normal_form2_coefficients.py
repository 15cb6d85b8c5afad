"""GENERATED FILE - do not edit. Coefficients of the second-order normal form.

Regenerate with ``python -m swingspring_mj.theory._derive_normal_form2`` (sympy derivation in
``swingspring_mj/theory/_derive_normal_form2.py``; the docstring there explains every step).

Normal-form Hamiltonian per unit mass in three-wave variables (m), rotating frame::

    K = omega_R sigma |C|^2 + k3 (A B C* + A* B* C)
        + d_AA (|A|^4 + |B|^4) + d_AB |A|^2 |B|^2 + d_AC (|A|^2 + |B|^2) |C|^2 + d_CC |C|^4,

with ``{A, A*} = {B, B*} = {C, C*} = i / omega_R``. ``W3_TERMS`` lists the generator of the
near-identity transformation as ``(powers of (a, a*, b, b*, c, c*), coefficient function)``
in the full (non-rotating) variables ``a = x - i p_x/omega_R``, ...,
``c = sqrt(omega_Z/(2 omega_R)) (z - i p_z/omega_Z)``.
"""

from __future__ import annotations

import math

__all__ = ["W3_TERMS", "normal_form_coefficients"]


def _freqs(m: float, l: float, g: float, k: float) -> tuple[float, float]:
    return math.sqrt(g / l), math.sqrt(k / m)


def normal_form_coefficients(m: float, l: float, g: float, k: float) -> dict:
    """``k3`` (1/(m s^2)) and ``d_AA, d_AB, d_AC, d_CC`` (1/(m^2 s^2)), per unit mass."""
    omega_R, omega_Z = _freqs(m, l, g, k)
    return {
        "k3": (1 / 4)
        * math.sqrt(2)
        * math.sqrt(omega_R)
        * (omega_R**2 - omega_Z**2)
        / (l * math.sqrt(omega_Z)),
        "d_AA": (1 / 8) * omega_R**2 * (-(omega_R**2) + omega_Z**2) / (l**2 * omega_Z**2),
        "d_AB": (1 / 8)
        * (
            -4 * omega_R**5
            - 3 * omega_R**4 * omega_Z
            + 2 * omega_R**2 * omega_Z**3
            + 4 * omega_R * omega_Z**4
            + omega_Z**5
        )
        / (l**2 * omega_Z**2 * (2 * omega_R + omega_Z)),
        "d_AC": (1 / 8)
        * (
            7 * omega_R**4
            + 4 * omega_R**3 * omega_Z
            - 6 * omega_R**2 * omega_Z**2
            - 4 * omega_R * omega_Z**3
            - omega_Z**4
        )
        / (l**2 * omega_Z * (2 * omega_R + omega_Z)),
        "d_CC": 0,
    }


# the generator W3 of the near-identity transformation, monomial by monomial
W3_TERMS = (
    (
        (0, 0, 0, 2, 0, 1),
        lambda omega_R, omega_Z, l: complex(
            0,
            (1 / 16)
            * math.sqrt(2)
            * math.sqrt(omega_R)
            * (omega_R**2 - omega_Z**2)
            / (l * math.sqrt(omega_Z) * (2 * omega_R + omega_Z)),
        ),
    ),
    (
        (0, 0, 1, 1, 0, 1),
        lambda omega_R, omega_Z, l: complex(
            0,
            (1 / 8)
            * math.sqrt(2)
            * math.sqrt(omega_R)
            * (omega_R**2 - omega_Z**2)
            / (l * omega_Z ** (3 / 2)),
        ),
    ),
    (
        (0, 0, 1, 1, 1, 0),
        lambda omega_R, omega_Z, l: complex(
            0,
            (1 / 8)
            * math.sqrt(2)
            * math.sqrt(omega_R)
            * (-(omega_R**2) + omega_Z**2)
            / (l * omega_Z ** (3 / 2)),
        ),
    ),
    (
        (0, 0, 2, 0, 1, 0),
        lambda omega_R, omega_Z, l: complex(
            0,
            (1 / 16)
            * math.sqrt(2)
            * math.sqrt(omega_R)
            * (-(omega_R**2) + omega_Z**2)
            / (l * math.sqrt(omega_Z) * (2 * omega_R + omega_Z)),
        ),
    ),
    (
        (0, 2, 0, 0, 0, 1),
        lambda omega_R, omega_Z, l: complex(
            0,
            (1 / 16)
            * math.sqrt(2)
            * math.sqrt(omega_R)
            * (omega_R**2 - omega_Z**2)
            / (l * math.sqrt(omega_Z) * (2 * omega_R + omega_Z)),
        ),
    ),
    (
        (1, 1, 0, 0, 0, 1),
        lambda omega_R, omega_Z, l: complex(
            0,
            (1 / 8)
            * math.sqrt(2)
            * math.sqrt(omega_R)
            * (omega_R**2 - omega_Z**2)
            / (l * omega_Z ** (3 / 2)),
        ),
    ),
    (
        (1, 1, 0, 0, 1, 0),
        lambda omega_R, omega_Z, l: complex(
            0,
            (1 / 8)
            * math.sqrt(2)
            * math.sqrt(omega_R)
            * (-(omega_R**2) + omega_Z**2)
            / (l * omega_Z ** (3 / 2)),
        ),
    ),
    (
        (2, 0, 0, 0, 1, 0),
        lambda omega_R, omega_Z, l: complex(
            0,
            (1 / 16)
            * math.sqrt(2)
            * math.sqrt(omega_R)
            * (-(omega_R**2) + omega_Z**2)
            / (l * math.sqrt(omega_Z) * (2 * omega_R + omega_Z)),
        ),
    ),
)
"""``(powers of (a, a*, b, b*, c, c*), coefficient(omega_R, omega_Z, l))`` of W3, 1/(m s)."""
