"""The branches of the closed form and the choice between them.

``"elliptic"`` (``H != 0``, :mod:`._elliptic_branch`) is the generic motion, including the
relative equilibria (double root ``e1 = e2``, ``Q`` constant). The special branches live here:

* **rigid body** (``H = 0`` with some horizontal motion; paper eq. SpeCaseOne):
  ``A = i X1 e^{i phi1}``, ``B = i X2 e^{i phi2}``, ``C = i X3 e^{i(phi1 + phi2)}`` with real
  ``X1' = -X2 X3, X2' = -X3 X1, X3' = X1 X2`` solved by ``sn, cn, dn``. It covers initially
  horizontal motion (``c0 = 0``), circular conical motion (``|J3| = N3``, constant envelopes)
  and, for ``J = 0``, the homoclinic orbit to the purely vertical state (``tanh, sech``;
  infinite period). There the envelopes may pass through zero, which the polar form of the
  elliptic branch cannot describe.
* **vertical** (``a = b = 0``, an unstable equilibrium, ``Q = 1``) and **rest**
  (``a = b = c = 0``, ``Q = 0`` by convention): constant envelopes.

Each branch has ``evaluate(s) -> (A, B, C, Q, Theta)`` at rescaled times ``s = kappa t`` (m s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.theory._elliptic_branch import _Elliptic, elliptic_branch
from swingspring_mj.theory._jacobi import ellipk_accurate, elliptic_F, jacobi

__all__ = ["CIRCULAR_RTOL", "Branch", "select_branch", "turns_through_circle"]

# |H3| below this multiple of eps |A||B||C| is rounding noise of an H = 0 state: take the exact
# rigid-body branch instead of an elliptic one with a numerically singular phase rate.
_H_ZERO_RTOL = 16.0 * float(np.finfo(float).eps)
# |J3| / N3 within this of 1 is circular swinging to the rounding of the invariants (the
# envelopes of a circular state are computed with a few ulps of error): the ellipse stays a
# circle and never turns.
CIRCULAR_RTOL = 4.0 * float(np.finfo(float).eps)


def turns_through_circle(J3: float, N3: float) -> bool:
    """True when an ``H = 0`` orbit passes through a circular swing once per modulation period:
    ``0 < |J3| < N3`` (``J = 0`` is the homoclinic orbit, ``|J3| = N3`` circular swinging)."""
    return J3 != 0.0 and abs(J3) < (1.0 - CIRCULAR_RTOL) * N3


@dataclass(frozen=True)
class _RigidBody:
    """H = 0 (paper eq. SpeCaseOne). Internal times: s = kappa t (m s), u with du/ds = rate."""

    N3: float
    phi1: float
    phi2: float
    big_is_A: bool  # J >= 0: X1 = Rb dn never vanishes; else X2 = Rb dn
    Rs: float  # radius of the circle X_small^2 + X3^2 = Rs^2, m
    Rb: float  # radius of the circle X_big^2 + X3^2 = Rb^2, m
    m: float  # (Rs/Rb)^2, 1 on the homoclinic orbit
    m1: float  # |J3| / Rb^2 = 1 - m
    K: float  # K(m), inf on the homoclinic orbit
    rate: float  # du/ds = Rb, 1/m
    u0: float
    turns: bool  # X_small passes through zero: the ellipse through a circle, once per period

    def evaluate(self, s: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
        """``(A, B, C, Q, Theta)`` at rescaled times ``s = kappa t`` (m s)."""
        u = self.u0 + self.rate * s  # u-time
        sn, cn, dn, k, _ = jacobi(u, self.m1, self.K)
        flip = 1.0 - 2.0 * np.mod(k, 2.0)  # sn, cn change sign every half period 2K
        X3 = self.Rs * sn * flip
        Xs = self.Rs * cn * flip
        Xb = self.Rb * dn
        X1, X2 = (Xb, Xs) if self.big_is_A else (Xs, Xb)
        A = 1j * X1 * np.exp(1j * self.phi1)
        B = 1j * X2 * np.exp(1j * self.phi2)
        C = 1j * X3 * np.exp(1j * (self.phi1 + self.phi2))
        Q = 2.0 * X3 * X3 / self.N3
        return A, B, C, Q, np.zeros_like(Q)

    def period_s(self, kappa: float) -> float:
        """Period of ``Q``, s (``2K`` in u-time, ``du/dt = Rb kappa``); ``inf`` if homoclinic."""
        return 2.0 * self.K / (self.rate * kappa) if math.isfinite(self.K) else math.inf

    def theta_per_period(self) -> float:
        """Turn of the swing plane per period, rad: ``pi/2`` when the orbit passes through a
        circular swing (:attr:`turns`), else 0.

        Lynch's rate ``~ J H`` vanishes for ``H = 0`` except at the instant ``X_small = 0``,
        where the ellipse is a circle and its major axis jumps to the other axis: a right angle,
        whose sense is undefined (``sign(J H)`` in the limit ``H -> 0``; alike modulo 180).
        """
        return 0.5 * math.pi if self.turns else 0.0

    def sense_defined(self) -> bool:
        """False when the turn per period is a right angle of undefined sense."""
        return not self.turns

    def burst_width_s(self, kappa: float) -> float:
        """Width of the precession burst, s: 0 (an instantaneous jump) when the orbit turns
        through a circle, NaN when it does not turn."""
        return 0.0 if self.turns else math.nan


@dataclass(frozen=True)
class _Constant:
    """Equilibria with constant envelopes: pure vertical motion (A = B = 0) and rest."""

    abc: NDArray[np.complex128]
    Q: float

    def evaluate(self, s: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
        ones = np.ones_like(s)
        A, B, C = (self.abc[i] * ones for i in range(3))
        return A, B, C, self.Q * ones, np.zeros_like(s)

    def period_s(self, kappa: float) -> float:
        """An equilibrium has no modulation: ``inf``, s."""
        return math.inf

    def theta_per_period(self) -> float:
        """No horizontal ellipse turns: 0, rad."""
        return 0.0

    def sense_defined(self) -> bool:
        """No turn, no ambiguity: True."""
        return True

    def burst_width_s(self, kappa: float) -> float:
        """No burst: NaN, s."""
        return math.nan


Branch = _Elliptic | _RigidBody | _Constant


def _rigid_body_phases(A0: complex, B0: complex, C0: complex) -> tuple[float, float, float]:
    """``(phi1, phi2, X3(0))`` with ``X1(0) = |A0| >= 0`` and ``X2(0) = |B0| >= 0``."""
    argA = math.atan2(A0.imag, A0.real)
    argB = math.atan2(B0.imag, B0.real)
    argC = math.atan2(C0.imag, C0.real)
    if A0 != 0.0 and B0 != 0.0:
        phi1, phi2 = argA - 0.5 * math.pi, argB - 0.5 * math.pi
    elif A0 != 0.0:  # B0 = 0: phi2 puts C0 on the real X3 axis
        phi1 = argA - 0.5 * math.pi
        phi2 = argC - 0.5 * math.pi - phi1
    else:  # A0 = 0, B0 != 0
        phi2 = argB - 0.5 * math.pi
        phi1 = argC - 0.5 * math.pi - phi2
    # X3 = C0 / (i e^{i(phi1+phi2)}); real up to rounding because H3 = 0
    X3 = (C0 * complex(math.cos(phi1 + phi2), -math.sin(phi1 + phi2)) * -1j).real
    return phi1, phi2, X3


def rigid_body_branch(A0: complex, B0: complex, C0: complex, J3: float) -> _RigidBody:
    """The ``H = 0`` branch from initial three-wave amplitudes (m) and ``J3`` (m^2)."""
    phi1, phi2, X3 = _rigid_body_phases(A0, B0, C0)
    X1, X2 = abs(A0), abs(B0)
    big_is_A = J3 >= 0.0
    Xs, Xb = (X2, X1) if big_is_A else (X1, X2)
    Rs2 = Xs * Xs + X3 * X3  # N3- (J >= 0) or N3+ (J < 0), m^2
    Rb2 = Xb * Xb + X3 * X3
    m1 = 0.0 if J3 == 0.0 else (Xb - Xs) * (Xb + Xs) / Rb2  # |J3| / Rb^2 = 1 - m
    m = 1.0 - m1 if m1 > 0.5 else Rs2 / Rb2
    K = ellipk_accurate(m, m1)
    Rs, Rb = math.sqrt(Rs2), math.sqrt(Rb2)
    if J3 == 0.0:  # homoclinic: one radius, despite rounding in |A0|, |B0|
        Rs = Rb = math.sqrt(0.5 * (Rs2 + Rb2))
    # (cn u0, sn u0) = (Xs, X3)/Rs with Xs >= 0, so am(u0) is in [-pi/2, pi/2]
    u0 = math.copysign(elliptic_F(X3 * X3 / Rs2, Xs * Xs / Rs2, m1), X3) if Rs2 else 0.0
    return _RigidBody(
        N3=Rs2 + Rb2,
        phi1=phi1,
        phi2=phi2,
        big_is_A=big_is_A,
        Rs=Rs,
        Rb=Rb,
        m=m,
        m1=m1,
        K=K,
        rate=Rb,
        u0=u0,
        turns=bool(math.isfinite(K) and turns_through_circle(J3, Rs2 + Rb2)),
    )


def select_branch(
    A0: complex, B0: complex, C0: complex, H3: float, N3: float, J3: float
) -> tuple[str, Branch, tuple[float, float, float]]:
    """``(kind, branch, roots of the Q-cubic)`` for initial three-wave amplitudes (m).

    ``H3`` (m^3), ``N3``, ``J3`` (m^2) are the three-wave invariants of ``(A0, B0, C0)``.
    """
    absA, absB, absC = abs(A0), abs(B0), abs(C0)
    if absA == 0.0 and absB == 0.0:
        kind = "rest" if absC == 0.0 else "vertical"
        Q = 0.0 if kind == "rest" else 1.0
        roots = (0.0, 0.0, 0.0) if kind == "rest" else (0.0, 1.0, 1.0)
        return kind, _Constant(np.array([A0, B0, C0]), Q), roots
    if not N3 > 0.0:  # was a ZeroDivisionError below
        from swingspring_mj.core._errors import InputError

        raise InputError(
            f"the envelope amplitudes (largest {max(absA, absB, absC):.3g} m) are too small for "
            "floating point: their squares, the invariants, underflow to 0 below about 1e-154 "
            "m; give a larger amplitude, or 0 for the rest state",
            parameter="state",
        )
    if abs(H3) <= _H_ZERO_RTOL * absA * absB * absC:
        jc = min(1.0, abs(J3) / N3)  # |2 J / N|: f(Q) = Q((Q - 1)^2 - jc^2) has the roots
        return "rigid-body", rigid_body_branch(A0, B0, C0, J3), (0.0, 1.0 - jc, 1.0 + jc)
    branch, roots = elliptic_branch(A0, B0, C0, H3)
    return "elliptic", branch, roots
