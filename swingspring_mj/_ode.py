"""Shared adaptive ODE integration for the reference engines (scipy ``solve_ivp``)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from ._errors import SwingSpringError

__all__ = ["integrate"]


def integrate(
    rhs: Callable[[float, NDArray[np.float64]], NDArray[np.float64]],
    y0: NDArray[np.float64],
    t_eval: NDArray[np.float64],
    *,
    rtol: float,
    atol: float,
    method: str = "DOP853",
    max_step: float = np.inf,
    what: str = "the ODE",
) -> NDArray[np.float64]:
    """Integrate ``y' = rhs(t, y)`` from ``t_eval[0]`` and return ``y`` at ``t_eval``, (n, dim).

    Sample values come from the method's dense output (DOP853's is 7th order), so the output
    sampling does not restrict the step size.
    """
    if not (0.0 < rtol < 1.0) or not np.isfinite(rtol):
        raise SwingSpringError(f"rtol = {rtol!r} must be in (0, 1)")
    if not (atol > 0.0) or not np.isfinite(atol):
        raise SwingSpringError(f"atol = {atol!r} must be positive and finite")
    sol = solve_ivp(
        rhs,
        (float(t_eval[0]), float(t_eval[-1])),
        y0,
        method=method,
        t_eval=t_eval,
        rtol=rtol,
        atol=atol,
        max_step=max_step,
    )
    if sol.status != 0 or sol.y.shape[1] != t_eval.shape[0]:
        raise SwingSpringError(f"integration of {what} failed: {sol.message}")
    y = sol.y.T
    if not np.all(np.isfinite(y)):
        raise SwingSpringError(f"integration of {what} produced non-finite values (diverged)")
    return y
