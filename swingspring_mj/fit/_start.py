"""Starting values of the fit from ``measure``'s own estimates: no user guess.

The swing frequency, the centre (origin offset), the noise and the swing envelope come from the
windowed measurement (:func:`~swingspring_mj.measure._tracked.measure_arrays`); each window's
horizontal state from a local harmonic fit at its start (one least-squares fit of
``c + a cos + b sin`` at the swing frequency over the first two swing periods); the vertical
state from the bounce in ``z`` where the clip has it, else from energy exchange (the bounce
amplitude that the swing envelope's drop below its maximum has gone into, ``A_Z^2 =
(S_max^2 - S^2) / 4``) with its phase chosen per window from a grid by the residual.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["harmonic_state", "phase_grid", "vertical_guess"]


def harmonic_state(
    t: NDArray, u: NDArray, t0: float, omega: float, span: float
) -> tuple[float, float]:
    """Value and rate at ``t0`` of the best ``c + a cos(omega (t - t0)) + b sin(...)`` through
    the samples ``u`` in ``[t0, t0 + span]`` (s, rad/s): ``(c + a, omega b)`` (the offset ``c``
    included; the caller subtracts its centre)."""
    sel = (t >= t0) & (t <= t0 + span)
    if np.count_nonzero(sel) < 6:
        sel = np.argsort(np.abs(t - t0))[:12]
    tau = t[sel] - t0
    A = np.column_stack([np.ones_like(tau), np.cos(omega * tau), np.sin(omega * tau), tau])
    coef, *_ = np.linalg.lstsq(A, u[sel], rcond=None)
    return float(coef[0] + coef[1]), float(omega * coef[2] + coef[3])


def vertical_guess(env_t: NDArray, env: NDArray, starts: NDArray) -> NDArray[np.float64]:
    """Vertical amplitudes (m) at the window starts, ``(W,)``, from the swing envelope ``env``
    (m) at ``env_t`` (s): the energy the swing has lost from its maximum is in the bounce (equal
    energies: ``omega_Z^2 A_Z^2 = omega_R^2 (S_max^2 - S^2)`` with ``omega_Z = 2 omega_R``),
    floored at 5 % of the maximum so that no window starts without a bounce."""
    s_max = float(np.max(env)) if env.size else 0.0
    s = np.interp(starts, env_t, env) if env.size else np.zeros_like(starts)
    return np.sqrt(np.maximum(s_max**2 - s**2, 0.0) / 4.0 + (0.05 * s_max) ** 2)


def phase_grid(n: int) -> NDArray[np.float64]:
    """``n`` phases evenly over a turn, rad."""
    return 2.0 * math.pi * np.arange(n) / n
