"""Jacobi elliptic functions and the elliptic integrals of the closed form, to full accuracy.

``sn, cn, dn`` from the complementary parameter ``m1 = 1 - m`` (so orbits near the homoclinic
one, ``m1 -> 0``, keep their accuracy), with the argument reduced to one period and reflected
near its quarter points; ``K``, ``F`` and the reduced ``Pi`` in Carlson's forms. The argument
``u`` is the elliptic time of the branches (dimensionless). The scalar integrals (``K``, ``F``)
use :mod:`._carlson` (``math`` only: the formula path imports no scipy); the vectorised ``Pi``
of the trajectories imports ``scipy.special`` when first called.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.theory._carlson import ellipk_m1, rf

__all__ = ["ellipk_accurate", "elliptic_F", "jacobi", "pi_reduced", "sncndn"]


def sncndn(v: NDArray[np.float64], m1: float) -> tuple[NDArray, NDArray, NDArray]:
    """``sn, cn, dn (v | m)`` from the complementary parameter ``m1 = 1 - m > 0``.

    Descending Gauss transformation (the AGM of ``1`` and ``sqrt(m1)``; Numerical Recipes'
    ``sncndn``). Unlike scipy's ``ellipj``, which takes ``m`` and so cannot resolve ``m1``
    below ``eps``, this keeps ~1e-15 relative accuracy of all three for ``|v| <= K/2`` at any
    ``m1`` (checked against mpmath for ``m1`` from 0.9 down to 1e-14).
    """
    a, emc = 1.0, m1
    em: list[float] = []
    en: list[float] = []
    c = 1.0
    for _ in range(40):
        em.append(a)
        emc = math.sqrt(emc)
        en.append(emc)
        c = 0.5 * (a + emc)
        if abs(a - emc) <= 1e-15 * a:
            break
        emc *= a
        a = c
    w = v * c
    sn0, cn0 = np.sin(w), np.cos(w)
    nz = sn0 != 0.0
    ratio = np.where(nz, cn0 / np.where(nz, sn0, 1.0), 0.0)
    cc = c * ratio
    dn = np.ones_like(v)
    for b, e in zip(reversed(em), reversed(en), strict=True):
        ratio = ratio * cc
        cc = cc * dn
        dn = (e + ratio) / (b + ratio)
        ratio = cc / b
    mag = 1.0 / np.sqrt(cc * cc + 1.0)
    sn = np.where(sn0 >= 0.0, mag, -mag)
    cn = cc * sn
    return np.where(nz, sn, 0.0), np.where(nz, cn, 1.0), np.where(nz, dn, 1.0)


def jacobi(
    u: NDArray[np.float64], m1: float, K: float
) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
    """``sn, cn, dn`` of the reduced argument and the reduction, for any real ``u``.

    ``u = ur + 2K k`` with ``ur in [-K, K)``; returns ``(sn(ur), cn(ur), dn(ur), k, ur)``
    (``sn, cn`` of ``u`` itself are ``(-1)^k`` times these). For ``|ur| > K/2`` the
    reflection ``v = K - |ur|``, ``sn = cd(v)``, ``cn = sqrt(m1) sd(v)``, ``dn = sqrt(m1) nd(v)``
    keeps the relative accuracy of ``cn`` and ``dn`` where they are small. ``K = inf``
    (``m1 = 0``) gives ``tanh, sech, sech`` without reduction.
    """
    if not math.isfinite(K):
        sech = 1.0 / np.cosh(u)
        return np.tanh(u), sech, sech, np.zeros_like(u), u
    k = np.floor((u + K) / (2.0 * K))
    ur = u - 2.0 * K * k
    a = np.abs(ur)
    near = a > 0.5 * K
    snv, cnv, dnv = sncndn(np.where(near, K - a, a), m1)
    sq = math.sqrt(m1)
    sn = np.where(near, cnv / dnv, snv) * np.sign(ur)
    cn = np.where(near, sq * snv / dnv, cnv)
    dn = np.where(near, sq / dnv, dnv)
    return sn, cn, dn, k, ur


def ellipk_accurate(m: float, m1: float) -> float:
    """``K(m)`` from whichever of ``m``, ``m1 = 1 - m`` is accurate; ``inf`` at ``m = 1``."""
    if m1 <= 0.0:
        return math.inf
    # the AGM takes sqrt(m1): from 1 - m where m is the accurate one (no loss: m <= 1/2)
    return ellipk_m1(1.0 - m if m <= 0.5 else m1)


def elliptic_F(s2: float, c2: float, m1: float) -> float:
    """``F(phi | m)`` for ``phi in [0, pi/2]`` from ``sin^2 phi``, ``cos^2 phi`` and ``m1``.

    Carlson's form ``sin(phi) R_F(cos^2 phi, 1 - m sin^2 phi, 1)`` with
    ``1 - m sin^2 phi = cos^2 phi + m1 sin^2 phi``: no loss near ``phi = pi/2, m = 1``.
    """
    if s2 <= 0.0:
        return 0.0
    return math.sqrt(s2) * rf(c2, c2 + m1 * s2, 1.0)


def pi_reduced(ur: NDArray, sn: NDArray, cn: NDArray, dn: NDArray, n: float, r: float) -> NDArray:
    """``int_0^ur du / (1 - n sn^2)`` for ``ur in [-K, K]`` (u-time), ``r = 1 - n``.

    ``Pi(n; am ur | m) = ur + (n/3) sn^3 R_J(cn^2, dn^2, 1, 1 - n sn^2)`` (DLMF 19.25.14), with
    ``1 - n sn^2 = cn^2 + r sn^2`` free of cancellation when ``r`` is tiny.
    """
    if n == 0.0:
        return np.asarray(ur, dtype=float)
    from scipy.special import elliprj  # vectorised; the trajectories only

    sn2 = sn * sn
    return ur + (n / 3.0) * sn2 * sn * elliprj(cn * cn, dn * dn, 1.0, cn * cn + r * sn2)
