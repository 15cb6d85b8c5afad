"""Physical quantities of a state of the point-mass spring, shared by every engine.

The full energy relative to the resting state is
``E = m [ |v|^2 / 2 + g z + omega_Z^2 ((r - l0)^2 - (l - l0)^2) / 2 ]`` with ``r`` the distance
from the pivot ``(0, 0, l)`` (paper coordinates, z up from the equilibrium point).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swingspring_mj.core._params import SpringParams

__all__ = ["FULL_ENERGY_KIND", "angular_momentum", "full_energy"]

FULL_ENERGY_KIND = "full energy relative to the resting state"


def _inputs(pos: object, vel: object, params: object):
    """The public functions' arguments checked: (..., 3) positions and velocities, a spring."""
    from swingspring_mj.core._params import require_params
    from swingspring_mj.core._validate import vectors

    return (
        vectors(pos, "pos", 3, "m"),
        vectors(vel, "vel", 3, "m/s"),
        require_params(params),
    )


def full_energy(pos: ArrayLike, vel: ArrayLike, params: SpringParams) -> NDArray[np.float64]:
    """Full energy of the spring relative to rest, J; ``pos``, ``vel`` (..., 3) paper coords."""
    pos, vel, params = _inputs(pos, vel, params)
    rod = pos - np.array([0.0, 0.0, params.l])
    r = np.linalg.norm(rod, axis=-1)
    w2 = params.omega_Z**2
    # (r - l0)^2 - (l - l0)^2 factored as (r - l)(r + l - 2 l0) to avoid cancellation
    spring = 0.5 * w2 * (r - params.l) * (r + params.l - 2.0 * params.l0)
    kinetic = 0.5 * np.sum(vel * vel, axis=-1)
    return params.m * (kinetic + params.g * pos[..., 2] + spring)


def angular_momentum(pos: ArrayLike, vel: ArrayLike, params: SpringParams) -> NDArray[np.float64]:
    """Vertical angular momentum ``m (x vy - y vx)``, kg m^2/s; inputs (..., 3)."""
    pos, vel, params = _inputs(pos, vel, params)
    return params.m * (pos[..., 0] * vel[..., 1] - pos[..., 1] * vel[..., 0])
