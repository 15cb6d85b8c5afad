"""Scale-free invariants of the reduced motion: ``(jc, h)`` and envelopes that realise them.

The modulation equations are invariant under ``a -> s a, t -> t/s``, so the reduced motion (the
shape of ``Q(t)``, the precession per period) depends on two numbers only:

* ``jc = 2 J / N`` in ``(-1, 1)``: the paper's scaled angular momentum of the Q-equation
  (``J3 / N3``; **twice** the ``J / N`` of the sweeps and studies; converted by
  :func:`~swingspring_mj.theory._qcubic.jc_from_invariants`). ``|jc| = 1`` is circular conical
  swinging.
* ``h = H / H_max(jc, N)`` in ``[-1, 1]``, where ``H_max = sqrt(N^3 f(Q*) / 4)`` is the largest
  ``|H|`` of any motion with these ``J, N`` (``f(Q) = Q((Q - 1)^2 - jc^2)``, maximal at
  ``Q* = (2 - sqrt(1 + 3 jc^2)) / 3``). ``h = +-1`` are the relative equilibria.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swingspring_mj.core._envelopes import from_threewave, invariants
from swingspring_mj.core._errors import InputError
from swingspring_mj.theory._qcubic import jc_from_invariants, q_cubic, q_star

__all__ = ["h_max", "realise", "scaled_invariants"]


def _check_jc(jc: float) -> float:
    jc = float(jc)
    if not (math.isfinite(jc) and abs(jc) < 1.0):
        raise InputError(
            f"scaled angular momentum jc = 2J/N = {jc!r} is outside (-1, 1); |jc| = 1 is "
            "circular motion, where H_max = 0",
            parameter="jc",
        )
    return jc


def h_max(jc: float, N: float = 1.0) -> float:
    """The largest ``|H|`` (m^3) of any motion with ``jc = 2J/N`` (not ``J/N``) and ``N`` (m^2)."""
    jc = _check_jc(jc)
    return math.sqrt(N**3 * float(q_cubic(q_star(jc), jc)) / 4.0)


def scaled_invariants(env: ArrayLike) -> tuple[float, float]:
    """``(jc, h) = (2J/N, H / H_max(jc, N))`` of envelopes ``(a, b, c)`` (m), shape (3,)."""
    inv = invariants(np.asarray(env, dtype=complex))
    N = float(inv.N)
    jc = float(jc_from_invariants(float(inv.J), N))
    return jc, float(inv.H) / h_max(jc, N)


def _check_realisation(jc: float, h: float, N: float, q: float | None) -> tuple[float, float]:
    """``(h, q)`` clipped to their ranges, or a SwingSpringError naming the value at fault."""
    h = float(h)
    if not (math.isfinite(h) and abs(h) <= 1.0 + 1e-12):
        raise InputError(f"scaled energy h = H/H_max = {h!r} is outside [-1, 1]", parameter="h")
    if not (math.isfinite(N) and N > 0):
        raise InputError(f"N = {N!r} m^2 must be positive and finite", parameter="N")
    q = q_star(jc) if q is None else float(q)
    if not (0.0 < q < 1.0 - abs(jc)):
        raise InputError(f"q = {q!r} is outside (0, 1 - |jc|)", parameter="q")
    return max(-1.0, min(1.0, h)), q


def realise(
    jc: float,
    h: float,
    N: float = 1.0,
    *,
    q: float | None = None,
    descending: bool = False,
    rotation: float = 0.0,
    phase: float = 0.0,
) -> NDArray[np.complex128]:
    """Envelopes ``(a, b, c)`` (m), shape (3,), with ``2J/N = jc``, ``H/H_max = h`` and ``N``.

    In three-wave variables ``A = (a + i b)/2, B = (a - i b)/2, C = c``: ``|C|^2 = N q / 4``
    (so ``Q = 4|c|^2/N = q``), ``|A|^2, |B|^2`` from Manley-Rowe, and the relative phase
    ``phi = arg A + arg B - arg C`` from ``Re(A B C*) = H/4``. The default ``q = Q*`` (the
    maximum of ``f``, inside every orbit) gives ``cos(phi) = h`` exactly. Any ``q`` between the
    turning points ``e1 <= q <= e2`` realises the same invariants; ``descending`` takes the
    point where ``Q`` decreases (``Im(A B C*) < 0``); ``rotation`` (rad) turns the horizontal
    plane and ``phase`` (rad) shifts the fast phase - all leave ``H, J, N`` unchanged.
    """
    jc = _check_jc(jc)
    h, q = _check_realisation(jc, h, N, q)
    N3, J3 = 0.5 * N, 0.5 * jc * N
    W = 0.25 * N * q  # |C|^2
    A2, B2 = 0.5 * (N3 + J3) - W, 0.5 * (N3 - J3) - W
    H3 = 0.25 * h * h_max(jc, N)
    cos_phi = H3 / math.sqrt(A2 * B2 * W)
    if abs(cos_phi) > 1.0 + 1e-9:
        raise InputError(
            f"q = {q:g} is not between the turning points of the orbit (jc = {jc:g}, h = {h:g})",
            parameter="q",
        )
    phi = math.acos(max(-1.0, min(1.0, cos_phi)))
    if descending:
        phi = -phi
    C = math.sqrt(W) * complex(math.cos(-phi), math.sin(-phi))
    a, b, c = from_threewave(np.array([math.sqrt(A2), math.sqrt(B2), C]))
    cr, sr = math.cos(rotation), math.sin(rotation)
    a, b = a * cr - b * sr, a * sr + b * cr
    rot = complex(math.cos(phase), math.sin(phase))
    return np.array([a * rot, b * rot, c * rot * rot])
