"""The ``cubic`` engine: Holm & Lynch's cubic-Lagrangian equations (2.2)-(2.4).

    x'' + omega_R^2 x = lam x z,   y'' + omega_R^2 y = lam y z,
    z'' + omega_Z^2 z = lam (x^2 + y^2) / 2,

per unit mass, in physical time. They conserve the cubic energy
``E = |v|^2/2 + (omega_R^2 (x^2+y^2) + omega_Z^2 z^2)/2 - lam (x^2+y^2) z / 2`` and
``h = x y' - y x'``; the trajectory reports ``m E`` (J) and ``m h`` (kg m^2/s).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swingspring_mj.core._envelopes import envelopes_from_state, warn_if_large_amplitude
from swingspring_mj.core._exact import run_separable_engine
from swingspring_mj.core._params import PAPER_PARAMS, SpringParams
from swingspring_mj.core._sampling import DEFAULT_SAMPLE_DT
from swingspring_mj.core._state import PAPER_STATE, InitialState
from swingspring_mj.core._trajectory import Trajectory

__all__ = ["CUBIC_ENERGY_KIND", "cubic_energy", "simulate_cubic"]

CUBIC_ENERGY_KIND = "m times the cubic energy E of section 2"


def cubic_energy(pos: ArrayLike, vel: ArrayLike, params: SpringParams) -> NDArray[np.float64]:
    """``m E`` of the cubic Lagrangian (section 2), J; inputs (..., 3) paper coordinates."""
    pos = np.asarray(pos, dtype=float)
    vel = np.asarray(vel, dtype=float)
    rho2 = pos[..., 0] ** 2 + pos[..., 1] ** 2
    z = pos[..., 2]
    e = (
        0.5 * np.sum(vel * vel, axis=-1)
        + 0.5 * (params.omega_R**2 * rho2 + params.omega_Z**2 * z * z)
        - 0.5 * params.lam * rho2 * z
    )
    return params.m * e


def cubic_rhs(params: SpringParams):
    """Right-hand side of eqs. (2.2)-(2.4), state ``(x, y, z, vx, vy, vz)``, SI units."""
    wr2, wz2, lam = params.omega_R**2, params.omega_Z**2, params.lam

    def rhs(_t: float, s: NDArray[np.float64]) -> NDArray[np.float64]:
        x, y, z = s[0], s[1], s[2]
        return np.array(
            [
                s[3],
                s[4],
                s[5],
                -wr2 * x + lam * x * z,
                -wr2 * y + lam * y * z,
                -wz2 * z + 0.5 * lam * (x * x + y * y),
            ]
        )

    return rhs


def simulate_cubic(
    state: InitialState = PAPER_STATE,
    params: SpringParams = PAPER_PARAMS,
    *,
    duration: float,
    sample_dt: float = DEFAULT_SAMPLE_DT,
    method: str | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    max_step: float = np.inf,
    step: float | None = None,
    scheme: str | None = None,
) -> Trajectory:
    """Integrate the cubic equations (2.2)-(2.4); arguments as :func:`simulate_exact`.

    The cubic Lagrangian is a small-amplitude expansion: a state whose envelope scale
    ``sqrt(N)`` exceeds ``0.1 l`` draws :class:`~swingspring_mj.SmallAmplitudeWarning`.
    """
    warn_if_large_amplitude(
        envelopes_from_state(state.pos, state.vel, params.omega_R), params, "cubic"
    )
    return run_separable_engine(
        "cubic",
        cubic_rhs(params),
        cubic_energy,
        CUBIC_ENERGY_KIND,
        state,
        params,
        duration=duration,
        sample_dt=sample_dt,
        method=method,
        rtol=rtol,
        atol=atol,
        max_step=max_step,
        step=step,
        scheme=scheme,
    )
