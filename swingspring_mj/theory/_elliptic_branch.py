"""The elliptic branch of the closed form (``H != 0``): ``Q(t)`` by ``sn^2`` and the phases.

Internal times: ``s = kappa t`` (m s) and the elliptic argument ``u`` with ``du/ds = nu``.

* **Amplitude**: with the roots ``e1 <= e2 <= e3`` of the Q-cubic (:mod:`._qcubic`),
  ``Q = e1 + (e2 - e1) sn^2(u | m)``, ``m = (e2 - e1)/(e3 - e1)``,
  ``du/dtau = sqrt(e3 - e1)/2``; each amplitude ``|Z|^2, |A|^2, |B|^2`` is written between its
  turning-point values, ``X = X1 cn^2 + X2 sn^2`` (no cancellation anywhere). The period of
  ``Q`` is ``2 K(m)`` in ``u``.
* **Phase reconstruction** (paper eq. after Qeqn): ``dxi/ds = -H3/|A|^2``,
  ``deta/ds = -H3/|B|^2``. Their quadratures are incomplete elliptic integrals of the third
  kind, evaluated with Carlson's ``R_J`` on one half period plus whole periods (exact to
  rounding, vectorised).
* **zeta** from ``d|Z|^2/ds = -2 H3 tan(zeta)`` and ``H3 = |A||B||Z| cos(zeta)``, i.e.
  ``Z ∝ H3 - i Y`` with ``Y = Im(A B C*) = (1/2) d|Z|^2/ds`` taken, sign included, from the
  elliptic solution (so the branch of ``zeta`` is never ambiguous).

Lynch's precession angle is ``Theta = [xi(t) - eta(t) - xi(0) + eta(0)]/2`` exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.theory._carlson import rj
from swingspring_mj.theory._jacobi import ellipk_accurate, elliptic_F, jacobi, pi_reduced
from swingspring_mj.theory._qcubic import Centre, TurningPoints, turning_points, zero_centres

__all__ = ["elliptic_branch"]


@dataclass(frozen=True)
class _Elliptic:
    """H != 0. Internal times: s = kappa t (m s) and the elliptic argument u, du/ds = nu."""

    N3: float  # three-wave N, m^2
    H3: float  # three-wave H, m^3
    m: float  # elliptic parameter (scipy's m = k^2) = amp / (amp + gap)
    m1: float  # 1 - m
    K: float  # K(m); Q has period 2K in u
    nu: float  # du/ds, 1/m
    u0: float  # u at s = 0
    xi0: float  # arg A0
    eta0: float  # arg B0
    W: tuple[float, float]  # |Z|^2 at (e1, e2): |Z|^2 = W1 cn^2 + W2 sn^2, m^2
    A2: tuple[float, float]  # |A|^2 at (e1, e2), m^2
    B2: tuple[float, float]  # |B|^2 at (e1, e2), m^2
    Y_amp: float  # Y = Im(A B C*) = Y_amp sn cn dn, m^3
    IA_full: float  # int over one period 2K of du / (1 - nA sn^2)
    IB_full: float

    def _n(self, X: tuple[float, float]) -> tuple[float, float]:
        """Characteristic ``n`` and ``1 - n`` of ``X = X1 (1 - n sn^2)``."""
        return (X[0] - X[1]) / X[0], X[1] / X[0]

    def _phase_integrals(self, ur, sn, cn, dn, k) -> tuple[NDArray, NDArray]:
        nA, rA = self._n(self.A2)
        nB, rB = self._n(self.B2)
        IA = pi_reduced(ur, sn, cn, dn, nA, rA)
        IB = pi_reduced(ur, sn, cn, dn, nB, rB)
        if math.isfinite(self.K):
            IA = IA + k * self.IA_full
            IB = IB + k * self.IB_full
        return IA, IB

    @cached_property
    def _I0(self) -> tuple[float, float]:
        """The phase integrals from 0 to ``u0``: on the first evaluation, not on construction
        (the period and the step need none; their vectorised ``Pi`` imports scipy)."""
        sn, cn, dn, k, ur = jacobi(np.array([self.u0]), self.m1, self.K)
        IA0, IB0 = self._phase_integrals(ur, sn, cn, dn, k)
        return float(IA0[0]), float(IB0[0])

    def evaluate(self, s: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
        """``(A, B, C, Q, Theta)`` at rescaled times ``s = kappa t`` (m s)."""
        u = self.u0 + self.nu * s  # u-time
        sn, cn, dn, k, ur = jacobi(u, self.m1, self.K)
        sn2, cn2 = sn * sn, cn * cn
        # each amplitude between its turning-point values: no cancellation anywhere
        W = self.W[0] * cn2 + self.W[1] * sn2
        A2 = self.A2[0] * cn2 + self.A2[1] * sn2
        B2 = self.B2[0] * cn2 + self.B2[1] * sn2
        Y = self.Y_amp * sn * cn * dn  # (1/2) d|Z|^2/ds, sign included, m^3
        IA, IB = self._phase_integrals(ur, sn, cn, dn, k)
        # s-time: dxi/ds = -H3/|A|^2, ds = du/nu, 1/|A|^2 = 1/(A2_1 (1 - nA sn^2))
        IA0, IB0 = self._I0
        dxi = -self.H3 / (self.nu * self.A2[0]) * (IA - IA0)
        deta = -self.H3 / (self.nu * self.B2[0]) * (IB - IB0)
        xi = self.xi0 + dxi
        eta = self.eta0 + deta
        # e^{i zeta} = Z/|Z| = (H3 - i Y)/(|A||B||Z|), and |H3 - i Y| = |A||B||Z| >= |H3| > 0
        ezeta = (self.H3 - 1j * Y) / np.hypot(self.H3, Y)
        A = np.sqrt(A2) * np.exp(1j * xi)
        B = np.sqrt(B2) * np.exp(1j * eta)
        C = np.sqrt(W) * ezeta * np.exp(1j * (xi + eta))
        Q = 2.0 * W / self.N3
        return A, B, C, Q, 0.5 * (dxi - deta)  # Theta = int (xi' - eta')/2

    def period_s(self, kappa: float) -> float:
        """Period of ``Q`` in physical time, s: ``2K`` in u-time, ``du/dt = nu kappa``."""
        return 2.0 * self.K / (self.nu * kappa)

    def theta_per_period(self) -> float:
        """Lynch's Theta over one period of Q (2K in u), rad."""
        if not math.isfinite(self.K):
            return math.nan
        return -0.5 * self.H3 / self.nu * (self.IA_full / self.A2[0] - self.IB_full / self.B2[0])

    def sense_defined(self) -> bool:
        """``H != 0``: the sense of the turn is that of ``J H``, defined: True."""
        return True

    def burst_width_s(self, kappa: float) -> float:
        """Full width at half maximum of the precession burst, s.

        The swing plane turns fastest where the smaller of ``|A|^2, |B|^2`` passes its minimum
        ``X2`` (at ``Q = e2``, ``u = K``), the term ``H3 / (2 X)`` of ``Theta' = (xi' - eta')/2``
        dominating there. With ``X = X1 cn^2 + X2 sn^2`` its half maximum is at ``cn^2 = c2 =
        X2 / (X1 - X2)``, i.e. ``am(u) = phi`` with ``cos^2 phi = c2``; the half width is
        ``K - F(phi) = F(psi)`` with ``tan phi tan psi = 1 / sqrt(m1)`` (Legendre's complement,
        no cancellation), ``sin^2 psi = c2 / (c2 + (1 - c2) m1)``. Near ``H = 0`` (steps near
        90 degrees) the burst is a Lorentzian of this width, containing half the turn, and
        shrinks in proportion to ``H``. Where the rate never falls to half its peak
        (``c2 >= 1``) the burst fills the period: the period is returned.
        """
        ratios = [X[1] / X[0] if X[0] > 0.0 else 1.0 for X in (self.A2, self.B2)]
        X = (self.A2, self.B2)[int(np.argmin(ratios))]
        if not math.isfinite(self.K) or X[0] <= X[1]:
            return self.period_s(kappa)
        c2 = X[1] / (X[0] - X[1])
        if c2 >= 1.0:
            return self.period_s(kappa)
        den = c2 + (1.0 - c2) * self.m1
        half = elliptic_F(c2 / den, (1.0 - c2) * self.m1 / den, self.m1)
        return 2.0 * half / (self.nu * kappa)


# --------------------------------------------------------------------------- construction
def _start_centre(A0: complex, B0: complex, C0: complex) -> Centre:
    """The Q-cubic re-centred on the initial point ``Q0``, written with the initial amplitudes.

    tau-time: ``dQ/dtau = (2/N3) (d|Z|^2/ds) / sqrt(2 N3)``, so ``(dQ/dtau)^2 = 8 Y0^2 / N3^3``
    with ``Y0 = Im(A0 B0 C0*)``; ``f'(Q0)`` and ``f''(Q0)/2`` from the (accurate) initial
    ``|A|^2, |B|^2, |Z|^2`` (m^2).
    """
    A2_0, B2_0, W0 = abs(A0) ** 2, abs(B0) ** 2, abs(C0) ** 2  # m^2
    N3 = (A2_0 + W0) + (B2_0 + W0)  # N3+ + N3-, summed as in elliptic_branch
    Y0 = (A0 * B0 * C0.conjugate()).imag  # (1/2) d|Z|^2/ds at s = 0, m^3
    n2 = N3 * N3
    return Centre(
        qc=2.0 * W0 / N3,
        f0=8.0 * Y0 * Y0 / N3**3,
        f1=4.0 * (A2_0 * B2_0 - W0 * (A2_0 + B2_0)) / n2,
        f2=2.0 * (W0 - A2_0 - B2_0) / N3,
        f1_scale=4.0 * (A2_0 * B2_0 + W0 * (A2_0 + B2_0)) / n2,
        W=W0,
        A2=A2_0,
        B2=B2_0,
    )


def _initial_argument(tp: TurningPoints, start: Centre, m1: float, Y0: float) -> float:
    """``u0`` with ``sn^2(u0) = (Q0 - e1)/(e2 - e1)``, on the half period of the sign of ``Y0``.

    ``(Q0 - e1)/(e2 - e1) = (W0 - W1)/(W2 - W1) = (A2_1 - A2_0)/(A2_1 - A2_2) = ...``; each side
    is taken from the amplitude that is smallest there (least cancellation).
    """
    init = (start.W, start.A2, start.B2)
    ends = (tp.W, tp.A2, tp.B2)
    i_lo = min(range(3), key=lambda i: max(init[i], ends[i][0]))
    i_hi = min(range(3), key=lambda i: max(init[i], ends[i][1]))
    below = abs(init[i_lo] - ends[i_lo][0])  # (N3/2)(Q0 - e1)
    above = abs(ends[i_hi][1] - init[i_hi])  # (N3/2)(e2 - Q0)
    tot = below + above
    u0 = elliptic_F(below / tot, above / tot, m1) if tot > 0.0 else 0.0
    # Q decreasing at t = 0: the half period where sn cn dn < 0
    return -u0 if Y0 < 0.0 else u0


def _period_integral(X: tuple[float, float], K: float, m1: float) -> float:
    """``int_{-K}^{K} du / (1 - n sn^2) = 2 Pi(n | m)`` for ``X = X1 (1 - n sn^2)``, Carlson."""
    n, r = (X[0] - X[1]) / X[0], X[1] / X[0]
    extra = (2.0 * n / 3.0) * rj(0.0, m1, 1.0, r) if n else 0.0
    return 2.0 * K + extra


def elliptic_branch(
    A0: complex, B0: complex, C0: complex, H3: float
) -> tuple[_Elliptic, tuple[float, float, float]]:
    """The elliptic branch from initial three-wave amplitudes (m) and ``H3 != 0`` (m^3).

    Returns the branch and the roots ``e1 <= e2 <= e3`` of the Q-cubic.
    """
    start = _start_centre(A0, B0, C0)
    N3p, N3m = start.A2 + start.W, start.B2 + start.W  # Manley-Rowe N3+, N3-
    N3 = N3p + N3m
    zeros = zero_centres(N3p, N3m, start.A2 - start.B2, H3, (start.W, start.A2, start.B2))
    tp = turning_points([start, *zeros], N3)
    span = tp.amp + tp.gap  # e3 - e1
    m, m1 = tp.amp / span, tp.gap / span
    K = ellipk_accurate(m, m1)
    nu = 0.5 * math.sqrt(span) * math.sqrt(2.0 * N3)  # du/ds = (du/dtau)(dtau/ds)
    Y0 = (A0 * B0 * C0.conjugate()).imag
    u0 = _initial_argument(tp, start, m1, Y0)
    branch = _Elliptic(
        N3=N3,
        H3=H3,
        m=m,
        m1=m1,
        K=K,
        nu=nu,
        u0=u0,
        xi0=math.atan2(A0.imag, A0.real),
        eta0=math.atan2(B0.imag, B0.real),
        W=tp.W,
        A2=tp.A2,
        B2=tp.B2,
        Y_amp=0.5 * N3 * tp.amp * nu,  # (1/2) d/ds [W1 cn^2 + W2 sn^2] / (sn cn dn)
        IA_full=_period_integral(tp.A2, K, m1),
        IB_full=_period_integral(tp.B2, K, m1),
    )
    return branch, tp.e
