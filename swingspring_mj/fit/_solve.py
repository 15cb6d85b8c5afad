"""One least-squares solve of a :class:`~swingspring_mj.fit._shooting.Shooting` problem with
``mujoco.sysid``: its ``Parameter``/``ParameterDict`` (names, bounds, frozen entries), its
``optimize`` (MuJoCo's own Levenberg-Marquardt, ``mujoco.minimize.least_squares``, here with the
colored Jacobian of the shooting problem) and its ``calculate_intervals`` (95 % intervals from
the Jacobian at the optimum, scaled by the residual's own variance)."""

from __future__ import annotations

import io
import math
import os
import re
import sys
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError, RunFailed
from swingspring_mj.fit._shooting import SHARED, Shooting

__all__ = ["Solution", "import_sysid", "solve"]

STATE_NAMES = ("x", "y", "z", "vx", "vy", "vz")


def import_sysid():
    """``mujoco.sysid``, or an InputError that names the extra to install."""
    try:
        import mujoco.sysid as sysid

        sysid.Parameter  # noqa: B018 - absent when the extra's dependencies are missing
        import scipy  # noqa: F401
    except (ImportError, AttributeError):
        raise InputError(
            "swingspring fit needs MuJoCo's system-identification toolbox mujoco.sysid and its "
            "dependencies (scipy, absl-py, ...), which are not installed; install the extra: "
            "pip install 'swingspring-mj[fit]' (or pip install 'mujoco[sysid]')"
        ) from None
    return sysid


@dataclass
class Solution:
    """The optimum of one solve.

    ``shared`` (len(SHARED),) and ``states`` (W, 6) at the optimum; ``sigma_shared``,
    ``ci_shared`` (95 % half-widths; NaN for fixed entries, inf for undetermined ones) and the
    same for the states; ``cov`` the covariance of the free vector (order: free shared, then
    window by window the free state components); ``residual`` the final residual of the data
    (m; sample by sample); ``joins`` the joins' weighted defects (m; empty without joins;
    :class:`~swingspring_mj.fit._shooting.Shooting`); ``status`` MuJoCo's termination message;
    ``converged`` whether the last Gauss-Newton step is below a tenth of every interval;
    ``iterations``.
    """

    shared: NDArray[np.float64]
    states: NDArray[np.float64]
    sigma_shared: NDArray[np.float64]
    ci_shared: NDArray[np.float64]
    sigma_states: NDArray[np.float64]
    cov: NDArray[np.float64]
    free_shared: list[int]
    free_state: list[int]
    residual: NDArray[np.float64]
    status: str
    converged: bool
    iterations: int
    jacobian: NDArray[np.float64]
    joins: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))


#: Residual evaluations (trial rollouts) per allowed iteration before a solve stops at its best
#: point: the fits that converge take 1-2 per iteration (the sample's two stages: 7 in 6
#: iterations, 4 in 3); the audit's held drag forced on the sample about 4 (142 in 39, 160 in
#: 39); with every trial step rejected mujoco.minimize takes up to 140 per iteration, which
#: over 40 iterations and a few stages would run for hours.
EVALS_PER_ITER = 5


class _BudgetExhausted(Exception):
    """The solve's trial rollouts are used up (:data:`EVALS_PER_ITER`)."""


def _steps(shared: NDArray, states: NDArray, free_shared, free_state, scale_m: float):
    """Forward-difference steps: 1e-6 relative for the frequencies, 1e-6 scale_m-ish for the
    rest (so each perturbs the positions by ~1e-6 of the swing, far above rounding)."""
    f = shared[0]
    typical = {
        0: 1e-7 * shared[0],
        1: 1e-7 * shared[1],
        2: 1e-7,
        3: 1e-7,
        4: 1e-6,
    }
    st = np.array([*(3 * [1e-6 * scale_m]), *(3 * [2e-6 * np.pi * f * scale_m])])
    return (
        np.array([typical.get(p, 1e-6 * scale_m) for p in free_shared]),
        st[free_state],
    )


def _converged(J: NDArray, r: NDArray, sigma: NDArray, pdict, opt_params) -> bool:
    """Whether the Gauss-Newton step still open at the optimum is below a tenth of every
    interval; entries at a bound whose step points out of the box are held there."""
    lo, hi = pdict.get_bounds()
    x = opt_params.as_vector()
    span = np.where(hi > lo, hi - lo, 1.0)
    keep = np.ones(x.size, dtype=bool)
    for _ in range(3):
        step = np.zeros(x.size)
        step[keep], *_ = np.linalg.lstsq(J[:, keep], -r, rcond=None)
        out = ((x - lo <= 1e-9 * span) & (step < 0)) | ((hi - x <= 1e-9 * span) & (step > 0))
        if not np.any(out & keep):
            break
        keep &= ~out
    finite = np.where(np.isfinite(sigma), sigma, np.inf)
    return bool(np.all(np.abs(step) <= 0.1 * finite))


def solve(
    shoot: Shooting,
    shared0: NDArray[np.float64],
    states0: NDArray[np.float64],
    free_shared: list[int],
    free_state: list[int],
    bounds_shared: dict[int, tuple[float, float]],
    scale_m: float,
    *,
    noise_m: float,
    max_iters: int = 40,
    names: tuple[str, ...] = SHARED,
) -> Solution:
    """Least squares over the free shared entries and the free state components of every
    window, starting at ``shared0``, ``states0`` (W, 6); ``names`` the shared entries' names
    (the point mass's :data:`SHARED`, or the real spring's)."""
    sysid = import_sysid()
    W = shoot.windows.count
    pdict = sysid.ParameterDict()
    for p, name in enumerate(names):
        lo, hi = bounds_shared.get(p, (shared0[p] - 1.0, shared0[p] + 1.0))
        pdict.add(sysid.Parameter(name, shared0[p], lo, hi, frozen=p not in free_shared))
    span = 50.0 * scale_m
    for k in range(W):
        for q, comp in enumerate(STATE_NAMES):
            v = states0[k, q]
            wide = span if q < 3 else span * 2 * np.pi * shared0[0]
            pdict.add(
                sysid.Parameter(
                    f"window{k}_{comp}", v, v - wide, v + wide, frozen=q not in free_state
                )
            )
    # the ParameterDict orders the free entries: shared first, then window by window
    state_keys = [[f"window{k}_{STATE_NAMES[q]}" for q in range(6)] for k in range(W)]

    def unpack(pd) -> tuple[NDArray, NDArray]:
        shared = np.array([float(pd[name].value[0]) for name in names])
        states = np.array([[float(pd[key].value[0]) for key in row] for row in state_keys])
        return shared, states

    h_sh, h_st = _steps(shared0, states0, free_shared, free_state, scale_m)
    budget = EVALS_PER_ITER * max_iters
    best: dict = {"cost": math.inf, "x": None, "count": 0}

    def residual_fn(x, params, **_):
        best["count"] += 1
        if best["count"] > budget:
            raise _BudgetExhausted
        params.update_from_vector(np.asarray(x, dtype=float).ravel())
        shared, states = unpack(params)
        r = shoot.residual(shared, states)
        cost = float(r @ r)
        if best["count"] == 1 and not math.isfinite(cost):  # minimize's first call: the start
            raise RunFailed(
                "the fit's starting model goes unstable in MuJoCo (its rollout resets or "
                "diverges); check the held values (--fixed) and the clip's units",
                parameter="fixed",
            )
        if cost < best["cost"]:  # NaN (an unstable trial) never is
            best.update(cost=cost, x=np.array(x, dtype=float).ravel())
        # MuJoCo's minimize passes x as a column and wants the residual as one
        return [r.reshape(-1, 1) if np.ndim(x) > 1 else r], None, None

    work = pdict.copy()

    def jacobian(x, r):
        work.update_from_vector(np.asarray(x, dtype=float).ravel())
        shared, states = unpack(work)
        return shoot.jacobian(
            shared, states, free_shared, free_state, np.asarray(r).ravel(), h_sh, h_st
        )

    out = io.StringIO()
    from absl import logging as absl_logging

    # sysid warns through absl when a drag starts at its bound 0 (a lossless start, on
    # purpose); its other messages stay. Restored at once: no process-wide change.
    level = absl_logging.get_verbosity()
    absl_logging.set_verbosity(absl_logging.ERROR)
    jac = None
    try:
        opt_params, result = sysid.optimize(
            pdict,
            residual_fn,
            optimizer="mujoco",
            verbose=False,
            max_iters=max_iters,
            jacobian=jacobian,
            x_scale="jac",
            # with x_scale="jac" the gradient is J^T r over the column norms: a step of a
            # fraction q of the intervals leaves a gradient of about q times the noise
            gtol=0.01 * noise_m,
            output=out,
        )
    except _BudgetExhausted:
        # every trial rejected or barely better (a model that cannot follow the clip, its
        # steps probing unstable regions): stop at the best point seen, not after thousands
        # of rollouts (mujoco.minimize raises its regulariser by 10^0.1 per rejected trial,
        # up to 140 trials per iteration)
        opt_params = pdict.copy()
        if best["x"] is not None:
            opt_params.update_from_vector(best["x"])
        shared, states = unpack(opt_params)
        r = shoot.residual(shared, states)
        jac = jacobian(opt_params.as_vector(), r)
    finally:
        absl_logging.set_verbosity(level)
    text = out.getvalue()
    if os.environ.get("SWINGSPRING_FIT_DEBUG"):
        print(text[-2000:], file=sys.stderr)
    found = re.search(r"Terminated after (\d+) iterations: ([^y]*)", text)
    iterations = int(found.group(1)) if found else max_iters
    status = found.group(2).strip() if found else "unknown"
    if jac is not None:
        iterations = len(re.findall(r"^iter:", text, flags=re.M))
        status = f"its budget of {budget} trial rollouts used up"
    shared, states = unpack(opt_params)
    r = shoot.residual(shared, states)
    J = np.asarray(result.jac) if jac is None else np.asarray(jac)
    # the joins are rows of their own: a hard equality held by a penalty counts one row per
    # constraint, which leaves n - p = (data rows) - (free entries the joins leave free)
    cov, ci = sysid.calculate_intervals([r], J)
    sigma = np.sqrt(np.maximum(np.diag(cov), 0.0))
    # undetermined: calculate_intervals gives inf where a null direction touches the entry
    sigma = np.where(np.isfinite(ci), sigma, np.inf)
    n_sh = len(free_shared)
    sigma_shared = np.full(len(names), np.nan)
    ci_shared = np.full(len(names), np.nan)
    sigma_shared[free_shared] = sigma[:n_sh]
    ci_shared[free_shared] = ci[:n_sh]
    sigma_states = np.full((W, 6), np.nan)
    if free_state:
        sigma_states[:, free_state] = sigma[n_sh:].reshape(W, len(free_state))
    converged = _converged(J, r, sigma, pdict, opt_params)
    return Solution(
        shared=shared,
        states=states,
        sigma_shared=sigma_shared,
        ci_shared=ci_shared,
        sigma_states=sigma_states,
        cov=cov,
        free_shared=list(free_shared),
        free_state=list(free_state),
        residual=r[: shoot.n_data],
        joins=r[shoot.n_data :],
        status=status,
        converged=converged,
        iterations=iterations,
        jacobian=J,
    )
