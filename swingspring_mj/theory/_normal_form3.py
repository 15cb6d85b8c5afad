"""The third-order normal form: the error estimate of the second-order theory from the next order.

The second-order theory (:mod:`._normal_form2`) keeps the normal form through the quartic terms
and the near-identity map to first order in the generator ``W3``. What it neglects is one order
smaller, ``N / l^2`` relative:

* the **quintic resonant terms** of the normal form, which in three-wave variables can only be
  ``(A B C* + c.c.) (e_S (|A|^2 + |B|^2) + e_X |C|^2)`` (axial and reflection symmetry): the
  coupling ``k3`` becomes ``g(X) = k3 + e_S (S - 2X) + e_X X``, a change of the reduced motion
  that is the same all along an orbit;
* the **second-order terms of the map**, ``{zeta', W4} + {{zeta', W3}, W3} / 2``: they depend on
  where on its orbit (fast and slow phases) the state is, so the second-order theory's prediction
  changes along one orbit of the full motion while the true step and period do not (at the
  paper's state by 0.02 deg over a cycle).

This module carries the Lie transform one order further, numerically for the given spring
(polynomials as dictionaries ``powers of (a, a*, b, b*, c, c*) -> complex coefficient``;
the same steps as the sympy derivation in :mod:`._derive_normal_form2`, which they reproduce
for ``W3``, ``k3`` and the ``d`` coefficients)::

    W4 = sum over the non-resonant M of K4_full:  k_M M / (i Omega_M),
    K5 = res[ H5 + {H4, W3} + {H3, W4} + ({{H3, W3}, W3} + {{H2, W3}, W4} + {{H2, W4}, W3}) / 2
              + {{{H2, W3}, W3}, W3} / 6 ],

and reduces the third-order normal form by quadrature as the second order is reduced: with
``N``, ``J``, ``K`` fixed, ``dt = omega_R dX / sqrt(P(X))`` with the quintic
``P = 4 g^2 u v X - (K - omega_R sigma X - f)^2`` and ``theta' = J (-(K - omega_R sigma X - f) /
(2 u v) + 2 d_AA - d_AB) / (2 omega_R)``. The difference third minus second order is the
estimate of the second order's error (:mod:`._domain`); numpy only (no scipy), about 2 ms per
state after a one-time 10-20 ms per spring.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["NormalForm3", "normal_form3", "third_order_prediction", "to_normal_form3"]

Poly = dict[tuple[int, ...], complex]

_NVAR = 6


def _padd(*ps: Poly, scale: tuple[complex, ...] | None = None) -> Poly:
    out: Poly = {}
    for i, p in enumerate(ps):
        s = 1.0 if scale is None else scale[i]
        for m, cf in p.items():
            out[m] = out.get(m, 0.0) + s * cf
    return {m: cf for m, cf in out.items() if cf != 0.0}


def _pmul(p: Poly, q: Poly, max_degree: int) -> Poly:
    out: Poly = {}
    qs = [(m, c, sum(m)) for m, c in q.items()]
    for m1, c1 in p.items():
        room = max_degree - sum(m1)
        a0, a1, a2, a3, a4, a5 = m1
        for m2, c2, d2 in qs:
            if d2 > room:
                continue
            m = (a0 + m2[0], a1 + m2[1], a2 + m2[2], a3 + m2[3], a4 + m2[4], a5 + m2[5])
            out[m] = out.get(m, 0.0) + c1 * c2
    return out


def _degree_part(p: Poly, degree: int) -> Poly:
    return {m: cf for m, cf in p.items() if sum(m) == degree}


def _deriv(p: Poly, k: int) -> Poly:
    out: Poly = {}
    for m, cf in p.items():
        e = m[k]
        if e:
            mm = list(m)
            mm[k] = e - 1
            t = tuple(mm)
            out[t] = out.get(t, 0.0) + cf * e
    return out


def _charges(m: tuple[int, ...]) -> tuple[int, int, int]:
    return m[0] - m[1], m[2] - m[3], m[4] - m[5]


def _resonant(m: tuple[int, ...]) -> bool:
    na, nb, nc = _charges(m)
    return na + nb + 2 * nc == 0


@dataclass(frozen=True)
class NormalForm3:
    """The third-order normal form of one spring (per unit mass, SI units).

    ``k3, d_AA, d_AB, d_AC, d_CC`` as :class:`._normal_form2.NormalForm2`; ``e_S, e_X``
    (1/(m^3 s^2)) the quintic couplings; ``map_terms`` the second-order map
    ``{zeta_j, W3} + {zeta_j, W4} + {{zeta_j, W3}, W3} / 2`` per component ``j`` as
    ``(powers (n, 6) int array, coefficients (n,) complex array)``.
    """

    omega_R: float
    omega_Z: float
    sigma: float
    k3: float
    d_AA: float
    d_AB: float
    d_AC: float
    d_CC: float
    e_S: float
    e_X: float
    map_terms: tuple[tuple[NDArray, NDArray], ...]


class _Algebra:
    """Brackets ``{a, a*} = {b, b*} = 2i/omega_R``, ``{c, c*} = i/omega_R`` and frequencies."""

    def __init__(self, omega_R: float, omega_Z: float) -> None:
        self.wR, self.wZ = omega_R, omega_Z
        self.nu = (omega_R, omega_R, 2.0 * omega_R)

    def bracket(self, f: Poly, g: Poly) -> Poly:
        out: Poly = {}
        for j in range(3):
            k = 2j / self.nu[j]
            fz, fzc = _deriv(f, 2 * j), _deriv(f, 2 * j + 1)
            gz, gzc = _deriv(g, 2 * j), _deriv(g, 2 * j + 1)
            for p, s in ((_pmul(fz, gzc, 99), k), (_pmul(fzc, gz, 99), -k)):
                for m, cf in p.items():
                    out[m] = out.get(m, 0.0) + s * cf
        return {m: cf for m, cf in out.items() if cf != 0.0}

    def frequency(self, m: tuple[int, ...]) -> float:
        na, nb, nc = _charges(m)
        return self.wR * (na + nb) + self.wZ * nc

    def split(self, p: Poly) -> tuple[Poly, Poly]:
        """``(resonant part, generator removing the non-resonant part)``."""
        res, gen = {}, {}
        for m, cf in p.items():
            if _resonant(m):
                res[m] = cf
            else:
                gen[m] = cf / (1j * self.frequency(m))
        return res, gen


def _var(k: int, coef: complex = 1.0) -> Poly:
    m = [0] * _NVAR
    m[k] = 1
    return {tuple(m): coef}


def _hamiltonian(wR: float, wZ: float, l: float) -> tuple[Poly, Poly, Poly, Poly]:
    """``H2, H3, H4, H5`` per unit mass in ``(a, a*, b, b*, c, c*)`` (step 1-2 of the sympy
    derivation; the potential's Taylor series from ``r = l sqrt(1 + s)``)."""
    g = wR**2 * l
    l0 = l * (1.0 - wR**2 / wZ**2)
    zs = math.sqrt(2.0 * wR / wZ)
    x = _padd(_var(0, 0.5), _var(1, 0.5))
    y = _padd(_var(2, 0.5), _var(3, 0.5))
    z = _padd(_var(4, 0.5 * zs), _var(5, 0.5 * zs))
    deg = 5
    # s = (x^2 + y^2 - 2 l z + z^2) / l^2
    s = _padd(
        _pmul(x, x, deg),
        _pmul(y, y, deg),
        z,
        _pmul(z, z, deg),
        scale=(1 / l**2,) * 2 + (-2 / l, 1 / l**2),
    )
    # r = l sum binom(1/2, n) s^n
    r: Poly = {(0,) * _NVAR: l}
    sn: Poly = {(0,) * _NVAR: 1.0}
    binom = 1.0
    for n in range(1, deg + 1):
        binom *= (0.5 - (n - 1)) / n
        sn = _pmul(sn, s, deg)
        r = _padd(r, sn, scale=(1.0, l * binom))
    # V = omega_Z^2 (r^2 - 2 l0 r + l0^2) / 2 + g z, r^2 = l^2 (1 + s)
    r2 = _padd({(0,) * _NVAR: l**2}, s, scale=(1.0, l**2))
    V = _padd(r2, r, {(0,) * _NVAR: l0**2}, z, scale=(0.5 * wZ**2, -(wZ**2) * l0, 0.5 * wZ**2, g))
    H2 = {
        (1, 1, 0, 0, 0, 0): 0.5 * wR**2,
        (0, 0, 1, 1, 0, 0): 0.5 * wR**2,
        (0, 0, 0, 0, 1, 1): wR * wZ,
    }
    return H2, _degree_part(V, 3), _degree_part(V, 4), _degree_part(V, 5)


def _three_wave(p: Poly, degree: int) -> Poly:
    """``p`` in ``(A, A*, B, B*, C, C*)``: ``a = A + B``, ``b = -i (A - B)``, ``C = c``."""
    subs = (
        {(1, 0, 0, 0, 0, 0): 1.0, (0, 0, 1, 0, 0, 0): 1.0},  # a
        {(0, 1, 0, 0, 0, 0): 1.0, (0, 0, 0, 1, 0, 0): 1.0},  # a*
        {(1, 0, 0, 0, 0, 0): -1j, (0, 0, 1, 0, 0, 0): 1j},  # b
        {(0, 1, 0, 0, 0, 0): 1j, (0, 0, 0, 1, 0, 0): -1j},  # b*
        _var(4),
        _var(5),
    )
    out: Poly = {}
    for m, cf in p.items():
        term: Poly = {(0,) * _NVAR: cf}
        for k, e in enumerate(m):
            for _ in range(e):
                term = _pmul(term, subs[k], degree)
        out = _padd(out, term)
    return out


_CACHE: dict[tuple[float, float, float, float], NormalForm3] = {}


def normal_form3(params) -> NormalForm3:
    """The :class:`NormalForm3` of ``params`` (a :class:`~swingspring_mj.SpringParams`; cached)."""
    key = (params.m, params.l, params.g, params.k)
    nf = _CACHE.get(key)
    if nf is not None:
        return nf
    wR, wZ, l = params.omega_R, params.omega_Z, params.l
    alg = _Algebra(wR, wZ)
    H2, H3, H4, H5 = _hamiltonian(wR, wZ, l)
    br = alg.bracket
    K3, W3 = alg.split(H3)
    H2W3 = br(H2, W3)
    K4_full = _padd(H4, br(H3, W3), br(H2W3, W3), scale=(1.0, 1.0, 0.5))
    K4, W4 = alg.split(K4_full)
    H2W4 = br(H2, W4)
    H3W3 = br(H3, W3)
    K5_full = _padd(
        H5,
        br(H4, W3),
        br(H3, W4),
        br(H3W3, W3),
        br(H2W3, W4),
        br(H2W4, W3),
        br(br(H2W3, W3), W3),
        scale=(1.0, 1.0, 1.0, 0.5, 0.5, 0.5, 1.0 / 6.0),
    )
    K5 = {m: cf for m, cf in K5_full.items() if _resonant(m)}
    tw3, tw4, tw5 = _three_wave(K3, 3), _three_wave(K4, 4), _three_wave(K5, 5)
    scale4 = max(abs(v) for v in tw4.values())
    scale5 = max(abs(v) for v in tw5.values())

    def take(p: Poly, m: tuple[int, ...], scale: float) -> float:
        cf = p.pop(m, 0.0)
        if abs(cf.imag) > 1e-9 * scale:
            raise AssertionError(f"complex normal-form coefficient {cf} at {m}")
        return float(cf.real)

    k3 = take(tw3, (1, 0, 1, 0, 0, 1), 1.0)
    d = {
        "d_AA": take(tw4, (2, 2, 0, 0, 0, 0), scale4),
        "d_BB": take(tw4, (0, 0, 2, 2, 0, 0), scale4),
        "d_AB": take(tw4, (1, 1, 1, 1, 0, 0), scale4),
        "d_AC": take(tw4, (1, 1, 0, 0, 1, 1), scale4),
        "d_BC": take(tw4, (0, 0, 1, 1, 1, 1), scale4),
        "d_CC": take(tw4, (0, 0, 0, 0, 2, 2), scale4),
    }
    e = {
        "e_A": take(tw5, (2, 1, 1, 0, 0, 1), scale5),
        "e_B": take(tw5, (1, 0, 2, 1, 0, 1), scale5),
        "e_X": take(tw5, (1, 0, 1, 0, 1, 2), scale5),
        "e_Ac": take(tw5, (1, 2, 0, 1, 1, 0), scale5),
        "e_Bc": take(tw5, (0, 1, 1, 2, 1, 0), scale5),
        "e_Xc": take(tw5, (0, 1, 0, 1, 2, 1), scale5),
    }
    for left in (tw4, tw5):
        big = {m: cf for m, cf in left.items() if abs(cf) > 1e-9 * max(scale4, scale5)}
        if big:
            raise AssertionError(f"unexpected resonant terms survived: {big}")
    # the reflection y -> -y and the reality of K tie the coefficients
    sym = (
        (d["d_AA"], d["d_BB"]),
        (d["d_AC"], d["d_BC"]),
        (e["e_A"], e["e_B"]),
        (e["e_A"], e["e_Ac"]),
        (e["e_X"], e["e_Xc"]),
        (e["e_B"], e["e_Bc"]),
    )
    for p, q in sym:
        if abs(p - q) > 1e-9 * max(abs(p), abs(q), 1e-300):
            raise AssertionError(f"symmetry broken: {p} != {q}")
    # the second-order map, component by component
    terms = []
    for j in range(3):
        zj = _var(2 * j)
        b1 = br(zj, W3)
        t = _padd(b1, br(zj, W4), br(b1, W3), scale=(1.0, 1.0, 0.5))
        ms = sorted(t)
        terms.append(
            (np.array(ms, dtype=np.int64).reshape(-1, _NVAR), np.array([t[m] for m in ms]))
        )
    nf = NormalForm3(
        omega_R=wR,
        omega_Z=wZ,
        sigma=wZ - 2.0 * wR,
        k3=k3,
        d_AA=d["d_AA"],
        d_AB=d["d_AB"],
        d_AC=d["d_AC"],
        d_CC=d["d_CC"],
        e_S=e["e_A"],
        e_X=e["e_X"],
        map_terms=tuple(terms),
    )
    _CACHE[key] = nf
    return nf


def _map(zeta: NDArray, nf: NormalForm3) -> NDArray:
    """``{zeta_j, W3} + {zeta_j, W4} + {{zeta_j, W3}, W3} / 2`` at ``zeta`` (3,) complex."""
    vals = np.array(
        [zeta[0], np.conj(zeta[0]), zeta[1], np.conj(zeta[1]), zeta[2], np.conj(zeta[2])]
    )
    out = np.empty(3, dtype=complex)
    for j, (powers, coefs) in enumerate(nf.map_terms):
        out[j] = np.sum(coefs * np.prod(vals[None, :] ** powers, axis=1))
    return out


def to_normal_form3(zeta: NDArray, nf: NormalForm3, *, iterations: int = 60) -> NDArray:
    """Third-order normal-form variables of physical full variables ``zeta`` (3,): the inverse
    of ``zeta = zeta' + map(zeta')`` by fixed-point iteration (as
    :func:`._normal_form2.to_normal_form`); ValueError where it does not converge."""
    zeta = np.asarray(zeta, dtype=complex)
    out = zeta.copy()
    scale = float(np.max(np.abs(zeta), initial=0.0))
    tol = 2.0 * np.finfo(float).eps * max(scale, 1e-300)
    change = math.inf
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(iterations):
            new = zeta - _map(out, nf)
            change = float(np.max(np.abs(new - out), initial=0.0))
            out = new
            if change <= tol:
                break
    if not (np.all(np.isfinite(out)) and change <= math.sqrt(np.finfo(float).eps) * scale):
        raise ValueError("the third-order map does not invert at this amplitude")
    return out


@dataclass(frozen=True)
class ThirdOrderPrediction:
    """Modulation period (s) and precession per cycle (deg) of the third-order normal form;
    ``inf`` and NaN without a finite period."""

    modulation_period_s: float
    precession_per_cycle_deg: float


def _reduce3(env0: NDArray, nf: NormalForm3) -> ThirdOrderPrediction:
    """The reduced quadrature of the third-order normal form (module text), as
    :func:`._normal_form2._reduce` with the coupling ``g(X)``."""
    from ._normal_form_parts import _GL64, _gauss_graded, _pval
    from ._normal_form_parts import _padd as padd

    A = 0.5 * (env0[0] + 1j * env0[1])
    B = 0.5 * (env0[0] - 1j * env0[1])
    C = env0[2]
    u0, v0, X0 = abs(A) ** 2, abs(B) ** 2, abs(C) ** 2
    J = float(u0 - v0)
    S = float(u0 + v0 + 2.0 * X0)
    h0 = float(np.real(A * B * np.conj(C)))
    u = np.array([0.5 * (S + J), -1.0])
    v = np.array([0.5 * (S - J), -1.0])
    Xp = np.array([0.0, 1.0])
    uv = np.convolve(u, v)
    f = padd(
        nf.d_AA * (np.convolve(u, u) + np.convolve(v, v)),
        nf.d_AB * uv,
        nf.d_AC * np.convolve(u + v, Xp),
        np.array([0.0, 0.0, nf.d_CC]),
    )
    gX = np.array([nf.k3 + nf.e_S * S, nf.e_X - 2.0 * nf.e_S])  # coupling g(X)
    K = nf.omega_R * nf.sigma * X0 + 2.0 * float(_pval(gX, X0)) * h0 + float(_pval(f, X0))
    gh2 = padd(np.array([K, -nf.omega_R * nf.sigma]), -f)  # 2 g h as a polynomial in X
    P = padd(4.0 * np.convolve(np.convolve(gX, gX), np.convolve(uv, Xp)), -np.convolve(gh2, gh2))
    scale = max(S, 1e-300)
    nan = ThirdOrderPrediction(math.inf, math.nan)
    p = np.trim_zeros(P, "b")
    roots = np.roots(p[::-1])
    real = np.sort(roots[np.abs(roots.imag) <= 1e-9 * scale].real)
    Xmax = 0.5 * (S - abs(J))
    X1, X2 = None, None
    tol = 1e-9 * scale
    for lo, hi in itertools.pairwise(real):
        if lo - tol <= X0 <= hi + tol and _pval(P, 0.5 * (lo + hi)) > 0.0:
            X1, X2 = float(max(lo, 0.0)), float(min(hi, Xmax))
            break
    if X1 is None or X2 - X1 <= 1e-12 * scale:
        return nan
    for e in (X1, X2):
        if np.count_nonzero(np.abs(roots - e) < 1e-6 * scale) >= 2:
            return nan
    R = np.polydiv(p[::-1], np.array([-1.0, X1 + X2, -X1 * X2]))[0][::-1]
    x, w = _GL64
    psi = 0.5 * math.pi * (x + 1.0)
    Xs = X1 + 0.5 * (X2 - X1) * (1.0 - np.cos(psi))
    wR = nf.omega_R
    # period = 2 omega_R int_0^pi dpsi / sqrt(R)
    period = 2.0 * wR * 0.5 * math.pi * float(np.sum(w / np.sqrt(_pval(R, Xs))))
    shift = 2.0 * nf.d_AA - nf.d_AB

    def integrand(dpsi: NDArray) -> NDArray:
        Xq = X2 - 0.5 * (X2 - X1) * (1.0 - np.cos(dpsi))
        rate = J / (2.0 * wR) * (-0.5 * _pval(gh2, Xq) / _pval(uv, Xq) + shift)
        return rate / np.sqrt(_pval(R, Xq))

    umin = min(float(_pval(u, X2)), float(_pval(v, X2)))
    finest = min(1.0, math.sqrt(max(umin, 1e-300) / scale)) * 1e-3
    theta = 2.0 * wR * _gauss_graded(integrand, math.pi, finest) if J != 0.0 else 0.0
    return ThirdOrderPrediction(period, math.degrees(theta))


def third_order_prediction(state, params) -> ThirdOrderPrediction:
    """Modulation period (s) and precession per cycle (deg) of the third-order normal form at
    the physical ``state`` (an :class:`~swingspring_mj.InitialState`) on ``params``."""
    from ._normal_form_parts import full_variables

    nf = normal_form3(params)
    zeta = full_variables(state.pos, state.vel, params)
    return _reduce3(to_normal_form3(zeta, nf), nf)
