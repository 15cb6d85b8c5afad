"""Pieces the second- and third-order normal forms share (``_normal_form2``,
``_normal_form3``): the full complex variables of a physical state and the polynomial and
quadrature helpers of their reduced motions. Its own module so that the two orders do not
import each other."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swingspring_mj.core._params import SpringParams

__all__ = ["full_variables"]


def full_variables(pos: ArrayLike, vel: ArrayLike, params: SpringParams) -> NDArray:
    """Full complex variables ``(a, b, c)`` (m) of physical states, shape (..., 3).

    ``a = x - i v_x/omega_R``, ``b = y - i v_y/omega_R``,
    ``c = sqrt(omega_Z/(2 omega_R)) (z - i v_z/omega_Z)``.
    """
    pos = np.asarray(pos, dtype=float)
    vel = np.asarray(vel, dtype=float)
    wR, wZ = params.omega_R, params.omega_Z
    a = pos[..., 0] - 1j * vel[..., 0] / wR
    b = pos[..., 1] - 1j * vel[..., 1] / wR
    c = math.sqrt(wZ / (2.0 * wR)) * (pos[..., 2] - 1j * vel[..., 2] / wZ)
    return np.stack([a, b, c], axis=-1)


_GL64 = np.polynomial.legendre.leggauss(64)
_GL20 = np.polynomial.legendre.leggauss(20)


def _gauss_graded(f, b: float, finest: float) -> float:
    """``int_0^b f`` by 20-point Gauss-Legendre on panels graded geometrically towards ``0``
    (as :func:`swingspring_mj.theory._rotating._gauss_graded`, with the nodes computed once)."""
    x, w = _GL20
    levels = max(1, math.ceil(math.log2(b / max(finest, 1e-300))) + 4)
    edges = np.append(0.0, b * 0.5 ** np.arange(levels, -1, -1))
    lo, hi = edges[:-1], edges[1:]
    half = 0.5 * (hi - lo)
    nodes = (0.5 * (hi + lo))[:, None] + half[:, None] * x[None, :]
    return float(np.sum(half[:, None] * w[None, :] * f(nodes)))


def _padd(*ps: NDArray) -> NDArray:
    """Sum of polynomials given as coefficient arrays, lowest degree first."""
    out = np.zeros(max(len(p) for p in ps))
    for p in ps:
        out[: len(p)] += p
    return out


def _pval(p: NDArray, x):
    """Horner evaluation of the lowest-first coefficients ``p`` at ``x``."""
    out = np.zeros_like(x, dtype=float) + p[-1]
    for cf in p[-2::-1]:
        out = out * x + cf
    return out
