"""Shared adaptive ODE integration for the reference engines (scipy ``solve_ivp``, imported
when first used: a process that only runs MuJoCo or measures does not pay for
``scipy.integrate``; a sweep's forkserver imports it once for all its workers)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError, RunFailed

__all__ = ["integrate", "max_evaluations"]


def max_evaluations(samples: int) -> int:
    """Right-hand-side calls allowed to the modulation equations for ``samples`` output samples.

    The run budget prices them at 200 us per sample (measured: 1-40 evaluations of ~4 us per
    sample up to 30 times the paper's amplitude); 100 per sample and 1e5 at least keep a run
    within about twice that estimate plus 0.5 s, and stop one that grows stiff.
    """
    return 100 * int(samples) + 100_000


def integrate(
    rhs: Callable[[float, NDArray[np.float64]], NDArray[np.float64]],
    y0: NDArray[np.float64],
    t_eval: NDArray[np.float64],
    *,
    rtol: float,
    atol: float,
    method: str = "DOP853",
    max_step: float = np.inf,
    max_evaluations: int | None = None,
    what: str = "the ODE",
) -> NDArray[np.float64]:
    """Integrate ``y' = rhs(t, y)`` from ``t_eval[0]`` and return ``y`` at ``t_eval``, (n, dim).

    Sample values come from the method's dense output (DOP853's is 7th order), so the output
    sampling does not restrict the step size. ``max_evaluations`` bounds the calls of ``rhs``:
    beyond it the run fails with :class:`RunFailed` (an adaptive solver facing equations that
    grow stiff shrinks its step without end; the budget's estimate does not cover that).
    """
    if not (0.0 < rtol < 1.0) or not np.isfinite(rtol):
        raise InputError(f"rtol = {rtol!r} must be in (0, 1)", parameter="rtol")
    if not (atol > 0.0) or not np.isfinite(atol):
        raise InputError(f"atol = {atol!r} must be positive and finite", parameter="atol")
    if max_evaluations is not None:
        rhs = _bounded(rhs, max_evaluations, what)
    from scipy.integrate import solve_ivp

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
        raise RunFailed(f"integration of {what} failed: {sol.message}")
    y = sol.y.T
    if not np.all(np.isfinite(y)):
        raise RunFailed(f"integration of {what} produced non-finite values (diverged)")
    return y


def _bounded(
    rhs: Callable[[float, NDArray[np.float64]], NDArray[np.float64]], limit: int, what: str
) -> Callable[[float, NDArray[np.float64]], NDArray[np.float64]]:
    """``rhs`` that raises :class:`RunFailed` on its call number ``limit + 1``."""
    calls = 0

    def counted(t: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        nonlocal calls
        calls += 1
        if calls > limit:
            raise RunFailed(
                f"integration of {what} stopped after {limit} evaluations at t = {t:.6g} s: "
                "the equations grew too stiff for the step (an amplitude far beyond the "
                "theory's domain); use a smaller amplitude or the exact engine"
            )
        return rhs(t, y)

    return counted


def solve_reference_engine(
    system: str,
    rhs: Callable[[float, NDArray[np.float64]], NDArray[np.float64]],
    y0: NDArray[np.float64],
    params,
    sampling,
    *,
    method: str | None,
    rtol: float | None,
    atol: float | None,
    max_step: float,
    step: float | None,
    scheme: str | None,
    default_rtol: float,
    default_atol: float,
) -> tuple[NDArray[np.float64], dict]:
    """States at the sample times for the ``exact`` or ``cubic`` engine, and the settings used.

    ``method=None`` picks the compiled symplectic integrator (:mod:`swingspring_mj.core._fast`)
    unless an adaptive option (``rtol``, ``atol``, ``max_step``) is given, which selects
    scipy's DOP853 (kept as the reference the tests compare against).
    """
    from swingspring_mj.core._fast import (
        DEFAULT_SCHEME,
        active_backend,
        default_step,
        integrate_separable,
    )

    adaptive_options = rtol is not None or atol is not None or np.isfinite(max_step)
    if method is None:
        method = "DOP853" if adaptive_options else "symplectic"
    if method == "symplectic":
        if adaptive_options:
            raise InputError(
                "rtol, atol and max_step apply to an adaptive method (method='DOP853'); the "
                "symplectic method takes a fixed time step (step=, the time step dt of simulate)",
                parameter="method",
            )
        scheme = scheme or DEFAULT_SCHEME
        h = default_step(params, sampling.sample_dt, scheme) if step is None else float(step)
        y = integrate_separable(
            system,
            params,
            y0,
            duration=sampling.duration,
            sample_dt=sampling.sample_dt,
            step=h,
            scheme=scheme,
        )
        settings = {
            "sample_dt": sampling.sample_dt,
            "method": "symplectic",
            "scheme": scheme,
            "step": h,
            "backend": active_backend(),
        }
        return y, settings
    if step is not None or scheme is not None:
        raise InputError(
            f"step= and scheme= belong to method='symplectic', not {method!r} (which takes "
            "rtol, atol, max_step)",
            parameter="method",
        )
    rtol = default_rtol if rtol is None else rtol
    atol = default_atol if atol is None else atol
    y = integrate(
        rhs,
        y0,
        sampling.times,
        rtol=rtol,
        atol=atol,
        method=method,
        max_step=max_step,
        what=f"the {system} equations",
    )
    settings = {
        "sample_dt": sampling.sample_dt,
        "method": method,
        "rtol": rtol,
        "atol": atol,
        "max_step": None if np.isinf(max_step) else max_step,
    }
    return y, settings
