"""Complete and incomplete elliptic integrals of real arguments with ``math`` only.

``K`` by the arithmetic-geometric mean and Carlson's symmetric ``R_F`` and ``R_J`` by the
duplication algorithm (B. C. Carlson, "Numerical computation of real or complex elliptic
integrals", Numer. Algorithms 10 (1995) 13-26; DLMF 19.36.i), scalar; ``R_J``'s sum of ``R_C``
in the 1979 form (Numerical Recipes' ``rj``), which keeps full accuracy for small ``p``. They
serve the closed form's formula path (the period and the step from the invariants, issue 24.4)
so that it imports neither scipy nor anything heavy. Within ~1e-15 relative of mpmath, and of
``scipy.special`` (``ellipkm1``, ``elliprf``, ``elliprj``) where scipy is that accurate: its
``elliprj`` errs by up to ~4e-14 for ``p`` below ~1e-9 (``tests/test_carlson.py``). The
trajectories' vectorised integrals stay with scipy (:func:`._jacobi.pi_reduced`).
"""

from __future__ import annotations

import math

__all__ = ["ellipk_m1", "rc", "rf", "rj"]

# the tolerance r of Carlson's stopping rule: the truncation error of the series is below r
_R = 1e-17


def ellipk_m1(m1: float) -> float:
    """``K(m)`` from the complementary parameter ``m1 = 1 - m`` in ``(0, 1]``: ``pi / (2 AGM(1,
    sqrt(m1)))`` (no loss as ``m1 -> 0``, where ``K ~ ln(4 / sqrt(m1))``)."""
    a, b = 1.0, math.sqrt(m1)
    for _ in range(60):  # quadratic convergence: <= 7 steps for m1 >= 1e-300
        if a - b <= 1e-15 * a:  # then AGM = (a + b)/2 to O((a - b)^2)
            break
        a, b = 0.5 * (a + b), math.sqrt(a * b)
    return math.pi / (a + b)  # pi / (2 AGM), the mean of the last pair


def rf(x: float, y: float, z: float) -> float:
    """Carlson's ``R_F(x, y, z)`` for ``x, y, z >= 0``, at most one of them zero."""
    a0 = (x + y + z) / 3.0
    dx, dy = a0 - x, a0 - y  # the series below takes the initial differences
    q = (3.0 * _R) ** (-1.0 / 6.0) * max(abs(dx), abs(dy), abs(a0 - z))
    a, f = a0, 1.0  # f = 4^m
    while q >= f * abs(a):
        sx, sy, sz = math.sqrt(x), math.sqrt(y), math.sqrt(z)
        lam = sx * sy + sx * sz + sy * sz
        x, y, z, a = 0.25 * (x + lam), 0.25 * (y + lam), 0.25 * (z + lam), 0.25 * (a + lam)
        f *= 4.0
    X = dx / (f * a)
    Y = dy / (f * a)
    Z = -(X + Y)
    e2 = X * Y - Z * Z
    e3 = X * Y * Z
    poly = 1.0 - e2 / 10.0 + e3 / 14.0 + e2 * e2 / 24.0 - 3.0 * e2 * e3 / 44.0
    return poly / math.sqrt(a)


def rc(x: float, y: float) -> float:
    """Carlson's ``R_C(x, y)`` for ``x >= 0``, ``y > 0``, in closed form without loss: ``atan``
    for ``y > x``, ``log1p`` for ``y < x`` (accurate also for ``y << x``, where ``R_J`` with a
    small ``p`` needs it)."""
    d = x - y
    if d < 0.0:
        t = math.sqrt(-d)
        return math.atan(t / math.sqrt(x)) / t if x > 0.0 else 0.5 * math.pi / t
    if d > 0.0:
        sx, sy, t = math.sqrt(x), math.sqrt(y), math.sqrt(d)
        # log((sx + t) / sy) with (sx + t)/sy - 1 = (d / (sx + sy) + t) / sy
        return math.log1p((d / (sx + sy) + t) / sy) / t
    return 1.0 / math.sqrt(y)


def rj(x: float, y: float, z: float, p: float) -> float:
    """Carlson's ``R_J(x, y, z, p)`` for ``x, y, z >= 0`` (at most one zero) and ``p > 0``."""
    a0 = (x + y + z + 2.0 * p) / 5.0
    dx, dy, dz = a0 - x, a0 - y, a0 - z  # the series below takes the initial differences
    q = (0.25 * _R) ** (-1.0 / 6.0) * max(abs(dx), abs(dy), abs(dz), abs(a0 - p))
    a, f, s = a0, 1.0, 0.0  # f = 4^m
    while q >= f * abs(a):
        sx, sy, sz = math.sqrt(x), math.sqrt(y), math.sqrt(z)
        lam = sx * sy + sx * sz + sy * sz
        # 4^-m R_C(alpha, beta) (Carlson 1979; Numerical Recipes' rj): both arguments free of
        # cancellation, where 1995's R_C(1, 1 + e) loses 1 + e -> 0 for small p
        alpha = p * (sx + sy + sz) + sx * sy * sz
        s += rc(alpha * alpha, p * (p + lam) ** 2) / f
        x, y, z = 0.25 * (x + lam), 0.25 * (y + lam), 0.25 * (z + lam)
        p, a = 0.25 * (p + lam), 0.25 * (a + lam)
        f *= 4.0
    X = dx / (f * a)
    Y = dy / (f * a)
    Z = dz / (f * a)
    P = -0.5 * (X + Y + Z)
    xyz = X * Y * Z
    e2 = X * Y + X * Z + Y * Z - 3.0 * P * P
    e3 = xyz + 2.0 * e2 * P + 4.0 * P * P * P
    e4 = (2.0 * xyz + e2 * P + 3.0 * P * P * P) * P
    e5 = xyz * P * P
    poly = (
        1.0
        - 3.0 * e2 / 14.0
        + e3 / 6.0
        + 9.0 * e2 * e2 / 88.0
        - 3.0 * e4 / 22.0
        - 9.0 * e2 * e3 / 52.0
        + 3.0 * e5 / 26.0
    )
    return poly / (f * a * math.sqrt(a)) + 3.0 * s
