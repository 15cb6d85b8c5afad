"""The Q-cubic of the reduced motion (paper eq. Qeqn) and its roots: the one home of both.

In the three-wave normalisation ``N3 = N/2``, ``J3 = J``, ``H3 = H/4`` (envelope ``H, J, N`` of
:func:`swingspring_mj.core._envelopes.invariants`) the fraction of the action in the vertical
mode, ``Q = 2|Z|^2 / N3 = 4|c|^2 / N``, obeys

    (dQ/dtau)^2 = P(Q) = Q^3 - 2 Q^2 + (1 - jc^2) Q + 2 E = Q ((Q - 1)^2 - jc^2) + 2 E

in ``tau = sqrt(N) kappa t``, with the two dimensionless invariants

* ``jc = J3 / N3 = 2 J / N`` in ``[-1, 1]``: the paper's scaled angular momentum ``𝒥`` of the
  Q-equation. It is **twice** the ``J / N`` of the user normalisation (the ``J_over_N`` of the
  sweeps and studies); :func:`jc_from_invariants` is the one conversion.
* ``E = -4 H3^2 / N3^3 = -2 H^2 / N^3 <= 0``: the paper's scaled energy ``ℰ``.

``f(Q) = P(Q) - 2E = Q((Q - 1)^2 - jc^2)`` vanishes at ``Q = 0, 1 - jc, 1 + jc`` (where one of
``|Z|^2, |B|^2, |A|^2`` vanishes) and is largest on ``[0, 1 - |jc|]`` at
``Q* = (2 - sqrt(1 + 3 jc^2)) / 3`` (:func:`q_star`), the relative equilibrium. The motion has
``e1 <= Q <= e2`` for the roots ``e1 <= e2 <= e3`` of ``P``.

The roots are computed re-centred on several points where the coefficients are known without
cancellation (:class:`Centre`), so (near-)double roots keep full relative accuracy.
Everything here is dimensionless (``Q`` and its shifts ``d``) except the turning-point
amplitudes ``|Z|^2, |A|^2, |B|^2`` (m^2). No time appears.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swingspring_mj.core._errors import InputError

__all__ = [
    "jc_from_invariants",
    "q_cubic",
    "q_roots",
    "q_roots_from_invariants",
    "q_saddle",
    "q_star",
]

_EPS = float(np.finfo(float).eps)


# --------------------------------------------------------------------------- the formulas
def jc_from_invariants(J: ArrayLike, N: ArrayLike) -> NDArray[np.float64] | float:
    """The paper's scaled angular momentum ``jc = 2 J / N`` (``= J3 / N3``), dimensionless.

    Parameters
    ----------
    J : float or array_like
        ``Im{a b*}``, m^2 (envelope normalisation).
    N : float or array_like
        ``|a|^2 + |b|^2 + 4|c|^2``, m^2; positive.

    Returns
    -------
    float or ndarray
        ``2 J / N`` in ``[-1, 1]``; twice the ``J / N`` (``J_over_N``) of the sweeps.
    """
    return 2.0 * J / N


def q_cubic(Q: ArrayLike, jc: float, E: float = 0.0) -> NDArray[np.float64]:
    """``P(Q) = Q ((Q - 1)^2 - jc^2) + 2 E``, the right-hand side of the Q-equation.

    Parameters
    ----------
    Q : float or array_like
        ``4|c|^2 / N``, dimensionless.
    jc : float
        ``2 J / N`` (not ``J / N``), dimensionless.
    E : float
        ``-2 H^2 / N^3 <= 0``, dimensionless; ``E = 0`` gives ``f(Q)`` (the ``H = 0`` motions).

    Returns
    -------
    ndarray
        ``(dQ/dtau)^2``, shape of ``Q``.
    """
    Q = np.asarray(Q, dtype=float)
    return Q * ((Q - 1.0) ** 2 - jc * jc) + 2.0 * E


def q_star(jc: float) -> float:
    """``Q* = (2 - sqrt(1 + 3 jc^2)) / 3``: the maximum of ``f`` on ``[0, 1 - |jc|]``.

    The relative equilibrium (``Q`` constant) of ``jc = 2 J / N``; inside every orbit.
    """
    return (2.0 - math.sqrt(1.0 + 3.0 * jc * jc)) / 3.0


def q_saddle(jc: float) -> float:
    """``(2 + sqrt(1 + 3 jc^2)) / 3``: the other zero of ``f'``, a minimum of ``f``.

    Inside the accessible interval ``[0, 1 - |jc|]`` only for ``jc = 0``, where it is ``Q = 1``:
    purely vertical motion, the saddle of the reduced phase plane.
    """
    return (2.0 + math.sqrt(1.0 + 3.0 * jc * jc)) / 3.0


def q_roots(jc: float, E: float) -> tuple[float, float, float]:
    """Roots ``e1 <= e2 <= e3`` of ``P(Q)`` from the dimensionless ``jc = 2J/N`` and ``E``.

    The same roots as :func:`q_roots_from_invariants` for ``N = 1``, ``J = jc / 2``,
    ``H = sqrt(-E / 2)``.

    Raises
    ------
    SwingSpringError
        If ``|jc| > 1``, ``E > 0``, or ``E < -f(Q*)/2`` (no real motion).
    """
    E = float(E)
    if not (math.isfinite(E) and E <= 0.0):
        raise InputError(
            f"scaled energy E = -2 H^2 / N^3 = {E!r} is not allowed: it must be finite and <= 0",
            parameter="E",
        )
    return q_roots_from_invariants(math.sqrt(-0.5 * E), 0.5 * float(jc), 1.0)


# --------------------------------------------------------------------------- the roots
@dataclass(frozen=True)
class Centre:
    """The Q-cubic re-centred on ``Q = qc``: ``P(qc + d) = d^3 + f2 d^2 + f1 d + f0``.

    Each centre is a point where the coefficients are known without cancellation: the initial
    point ``Q0`` (``f0 = (dQ/dtau)^2`` there) and the three zeros of
    ``f(Q) = Q((Q-1)^2 - jc^2)``, where one of ``|Z|^2, |B|^2, |A|^2`` vanishes (``f0 = 2E``).
    Roots near a centre come out accurate relative to their distance from it, so each
    amplitude at a turning point is taken from the centre where it is best known.
    ``W, A2, B2`` are ``|Z|^2, |A|^2, |B|^2`` at ``Q = qc`` (m^2); ``f1_scale`` bounds the
    terms summed in ``f1`` (its rounding error is ``~ eps f1_scale``); ``off = Qref - qc``,
    computed without cancellation, relates the centre to the first (reference) centre.
    """

    qc: float
    f0: float
    f1: float
    f2: float
    f1_scale: float
    W: float
    A2: float
    B2: float
    off: float = 0.0


def _newton(c: Centre, d: float, iters: int) -> float:
    """Polish a root of the centred cubic by Newton steps that lower the residual."""
    g = ((d + c.f2) * d + c.f1) * d + c.f0
    for _ in range(iters):
        dg = (3.0 * d + 2.0 * c.f2) * d + c.f1
        if dg == 0.0 or g == 0.0:
            break
        d_new = d - g / dg
        g_new = ((d_new + c.f2) * d_new + c.f1) * d_new + c.f0
        if abs(g_new) >= abs(g):
            break
        d, g = d_new, g_new
    return d


def _stable_quadratic(p: float, r: float) -> tuple[float, float]:
    """Real roots of ``x^2 + p x + r`` (discriminant clipped at 0), without cancellation."""
    disc = max(p * p - 4.0 * r, 0.0)
    big = -0.5 * (p + math.copysign(math.sqrt(disc), p))
    small = r / big if big != 0.0 else 0.0
    return (big, small)


def _centre_roots(c: Centre) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Sorted roots ``d`` of the centred cubic and an estimate of their rounding errors.

    The most isolated root is found first (trigonometric formula, Newton polish); the other
    two come from the deflated quadratic, so a close pair near the centre keeps full relative
    accuracy (relative equilibria, near-homoclinic and near-vertical orbits).
    """
    f0, f1, f2 = c.f0, c.f1, c.f2
    if f0 == 0.0:
        d = sorted((0.0, *_stable_quadratic(f2, f1)))
    else:
        shift = f2 / 3.0  # d = y - f2/3 gives y^3 + p y + q = 0
        p = f1 - f2 * f2 / 3.0
        q = 2.0 * f2**3 / 27.0 - f2 * f1 / 3.0 + f0
        if p < 0.0:
            rad = 2.0 * math.sqrt(-p / 3.0)
            th = math.acos(min(1.0, max(-1.0, 3.0 * q / (p * rad)))) / 3.0
            ys = [rad * math.cos(th - 2.0 * math.pi * k / 3.0) for k in range(3)]
        else:  # (near-)triple root
            ys = [float(np.cbrt(-q))] * 3
        est = sorted(_newton(c, y - shift, 4) for y in ys)
        iso = 2 if est[1] - est[0] <= est[2] - est[1] else 0
        di = _newton(c, est[iso], 12)
        if di == 0.0:
            pair = _stable_quadratic(f2, f1)
        else:
            r = -f0 / di  # product of the other two roots
            # sum of the other two, -p: two Vieta forms; take the one with less rounding
            pa, ea = f2 + di, abs(f2) + abs(di)
            pb = (r - f1) / di
            eb = (abs(r) + c.f1_scale) / abs(di)
            pair = _stable_quadratic(pa if ea <= eb else pb, r)
        d = sorted((di, *pair))
    d = np.array(d)
    noise = 4.0 * _EPS * (np.abs(d) ** 3 + abs(f2) * d * d + c.f1_scale * np.abs(d) + abs(f0))
    g1 = np.abs((3.0 * d + 2.0 * f2) * d + f1)
    g2 = np.abs(3.0 * d + f2)
    # first-order root error noise/|g'|, going over to sqrt(noise/|g''/2|) at a double root
    err = 2.0 * noise / (g1 + np.sqrt(g1 * g1 + 4.0 * noise * g2) + 1e-300)
    return d, err


@dataclass(frozen=True)
class TurningPoints:
    """Roots of the Q-cubic and the amplitudes at the turning points ``e1`` and ``e2``.

    ``amp = e2 - e1`` and ``gap = e3 - e2`` are each taken from one centre (dimensionless);
    ``W, A2, B2`` are pairs ``(value at e1, value at e2)`` of ``|Z|^2, |A|^2, |B|^2``, m^2.
    """

    e: tuple[float, float, float]
    amp: float
    gap: float
    W: tuple[float, float]
    A2: tuple[float, float]
    B2: tuple[float, float]


def turning_points(centres: list[Centre], N3: float) -> TurningPoints:
    sols = [_centre_roots(c) for c in centres]
    half = 0.5 * N3
    e = []
    for i in range(3):
        j = min(range(len(centres)), key=lambda k: sols[k][1][i])
        e.append(centres[j].qc + float(sols[j][0][i]))

    def best(attr: str, sign: float, i: int) -> float:
        vals = []
        for c, (d, err) in zip(centres, sols, strict=True):
            x0 = getattr(c, attr)
            error = 2.0 * _EPS * abs(x0) + half * (err[i] + _EPS * abs(d[i]))
            vals.append((error, x0 + sign * half * float(d[i])))
        return max(min(vals)[1], 0.0)

    def diff(i: int, j: int) -> float:
        # e_j - e_i from one centre, or across two centres via e - Qref = d - off
        cands = []
        for ci, (c1, (d1, r1)) in enumerate(zip(centres, sols, strict=True)):
            for cj, (c2, (d2, r2)) in enumerate(zip(centres, sols, strict=True)):
                if ci == cj:
                    cands.append((r1[i] + r1[j], float(d1[j] - d1[i])))
                else:
                    error = r1[i] + r2[j] + 2.0 * _EPS * (abs(c1.off) + abs(c2.off))
                    cands.append((error, float((d2[j] - c2.off) - (d1[i] - c1.off))))
        return max(min(cands)[1], 0.0)

    e.sort()
    return TurningPoints(
        e=(e[0], e[1], e[2]),
        amp=diff(0, 1),
        gap=diff(1, 2),
        W=(best("W", 1.0, 0), best("W", 1.0, 1)),
        A2=(best("A2", -1.0, 0), best("A2", -1.0, 1)),
        B2=(best("B2", -1.0, 0), best("B2", -1.0, 1)),
    )


def zero_centres(
    N3p: float, N3m: float, J3: float, H3: float, ref: tuple[float, float, float]
) -> list[Centre]:
    """Centres at the zeros ``Q = 0, 1 - jc, 1 + jc`` of ``f``.

    ``N3+-`` and ``J3 = |A|^2 - |B|^2`` in m^2 (``J3`` passed separately: ``N3+ - N3-``
    loses it when ``|A|, |B| << |C|``), ``H3`` in m^3; ``ref = (|Z|^2, |A|^2, |B|^2)`` at the
    reference point ``Qref``, which gives the offsets ``Qref - qc`` without cancellation.
    """
    N3 = N3p + N3m
    jc = J3 / N3  # = 2 J / N
    two_E = -8.0 * H3 * H3 / N3**3  # 2E = -8 H3^2 / N3^3
    n2 = N3 * N3
    f1_0 = 4.0 * N3p * N3m / n2  # 1 - jc^2
    f1_m = -4.0 * J3 * N3m / n2  # -2 jc (1 - jc)
    f1_p = 4.0 * J3 * N3p / n2  # 2 jc (1 + jc)
    Wr, A2r, B2r = ref
    return [
        Centre(0.0, two_E, f1_0, -2.0, abs(f1_0), 0.0, N3p, N3m, 2.0 * Wr / N3),
        Centre(
            2.0 * N3m / N3, two_E, f1_m, 1.0 - 3.0 * jc, abs(f1_m), N3m, J3, 0.0, -2.0 * B2r / N3
        ),
        Centre(
            2.0 * N3p / N3, two_E, f1_p, 1.0 + 3.0 * jc, abs(f1_p), N3p, 0.0, -J3, -2.0 * A2r / N3
        ),
    ]


def _check_invariants(H: float, J: float, N: float) -> tuple[float, float, float]:
    H, J, N = float(H), float(J), float(N)
    if not (math.isfinite(H) and math.isfinite(J) and math.isfinite(N)) or N <= 0.0:
        raise InputError(
            f"invariants H = {H!r}, J = {J!r}, N = {N!r} are not allowed: N must be positive and "
            "all three finite; compute them from envelopes with swingspring_mj.invariants"
        )
    if abs(J) > 0.5 * N * (1.0 + 1e-12):
        raise InputError(
            f"J = {J:.6g} m^2 is not allowed for N = {N:.6g} m^2: |J| <= N/2 holds for all real "
            "envelopes; compute H, J, N from one state with swingspring_mj.invariants"
        )
    return H, max(-0.5 * N, min(0.5 * N, J)), N


def turning_points_from_invariants(H: float, J: float, N: float) -> TurningPoints:
    """Turning points from envelope-normalised ``H`` (m^3), ``J``, ``N`` (m^2)."""
    H, J, N = _check_invariants(H, J, N)
    N3, J3, H3 = 0.5 * N, J, 0.25 * H
    N3p, N3m = 0.5 * (N3 + J3), 0.5 * (N3 - J3)
    jc = J3 / N3  # = 2 J / N
    # add the maximum Q* of f, inside every orbit: a centre for orbits near relative equilibria
    Qs = q_star(jc)
    fs = float(q_cubic(Qs, jc))
    f0 = fs - 8.0 * H3 * H3 / N3**3
    if f0 < -1e-12 * max(fs, 1e-300):
        raise InputError(
            f"H = {H:.6g} m^3 is too large for J = {J:.6g} m^2 and N = {N:.6g} m^2: no real "
            "motion has these invariants (need 2 H^2 / N^3 <= f(Q*) / 2); compute them from one "
            "state with swingspring_mj.invariants"
        )
    f1 = (3.0 * Qs - 1.0) * (Qs - 1.0) - jc * jc
    W = 0.5 * N3 * Qs
    star = Centre(Qs, max(f0, 0.0), f1, 3.0 * Qs - 2.0, 4.0, W, N3p - W, N3m - W)
    return turning_points([star, *zero_centres(N3p, N3m, J3, H3, (W, N3p - W, N3m - W))], N3)


def q_roots_from_invariants(H: float, J: float, N: float) -> tuple[float, float, float]:
    """Roots ``e1 <= e2 <= e3`` of the Q-cubic from envelope-normalised invariants.

    ``P(Q) = Q^3 - 2Q^2 + (1 - jc^2) Q + 2E``, ``jc = 2J/N`` (not ``J/N``),
    ``E = -2H^2/N^3`` (paper eq.
    Qeqn in the envelope normalisation). The motion has ``e1 <= Q <= e2``.

    Parameters
    ----------
    H : float
        ``Re{(a^2 + b^2) c*}``, m^3.
    J : float
        ``Im{a b*}``, m^2.
    N : float
        ``|a|^2 + |b|^2 + 4|c|^2``, m^2; must be positive.

    Returns
    -------
    tuple of 3 floats
        Dimensionless roots, sorted.

    Raises
    ------
    SwingSpringError
        If ``N <= 0``, ``|J| > N/2`` or ``|H|`` too large for ``J`` (no real motion).
    """
    return turning_points_from_invariants(H, J, N).e
