"""The ``modulation`` engine: the averaged (three-wave) equations (2.8)-(2.10), physical time.

    i a' = kappa a* c,    i b' = kappa b* c,    i c' = (kappa / 4)(a^2 + b^2) - sigma c,

with ``kappa = lam / (4 omega_R)`` (1/(m s)) and the detuning ``sigma = omega_Z - 2 omega_R``
(rad/s). The paper has ``sigma = 0`` (exact 2:1:1 resonance). Off resonance the vertical
envelope ``c`` of ``z = Re[c e^{2 i omega_R t}]`` also turns at the frequency mismatch: the
linear vertical motion is ``Re[c0 e^{i omega_Z t}]``, i.e. ``c = c0 e^{i sigma t}``, and
averaging the Lagrangian with the fast phase ``2 omega_R t`` adds exactly ``-sigma c``. With
detuning ``N`` and ``J`` stay invariant and ``H`` is replaced by
``H_sigma = H - (2 sigma / kappa) |c|^2``.

The envelopes start from the paper's formulas (``a0 = x0 - i x0'/omega_R``, ...; off resonance
``c0 = z0 - i z0'/omega_Z``, the envelope of the linear vertical motion above,
:func:`initial_envelopes`) and the motion is reconstructed with eqs. (2.5)-(2.7), the velocity
including the slow envelope derivatives.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swingspring_mj.core._envelopes import (
    envelopes_from_state,
    invariants,
    reconstruct,
    warn_if_large_amplitude,
)
from swingspring_mj.core._ode import integrate, max_evaluations
from swingspring_mj.core._params import PAPER_PARAMS, SpringParams
from swingspring_mj.core._sampling import DEFAULT_SAMPLE_DT, Sampling
from swingspring_mj.core._state import PAPER_STATE, InitialState
from swingspring_mj.core._trajectory import Trajectory

__all__ = [
    "AVERAGED_ENERGY_KIND",
    "detuning",
    "effective_H",
    "initial_envelopes",
    "modulation_derivatives",
    "simulate_modulation",
]

AVERAGED_ENERGY_KIND = (
    "fast-phase averaged quadratic energy m omega_R^2 N / 2; angular momentum m omega_R J"
)

MODULATION_RTOL = 1e-13
# envelopes are ~1e-2 m; 1e-17 m absolute keeps the error relative to the invariants ~1e-13
MODULATION_ATOL = 1e-17


def detuning(params: SpringParams) -> float:
    """``sigma = omega_Z - 2 omega_R``, rad/s (0 at the paper's resonance)."""
    return params.omega_Z - 2.0 * params.omega_R


def effective_H(env: ArrayLike, params: SpringParams) -> NDArray[np.float64]:
    """The conserved ``H_sigma = H - (2 sigma/kappa)|c|^2`` (m^3); equals ``H`` at resonance."""
    env = np.asarray(env, dtype=complex)
    inv = invariants(env)
    return inv.H - 2.0 * detuning(params) / params.kappa * np.abs(env[..., 2]) ** 2


def modulation_derivatives(env: ArrayLike, params: SpringParams) -> NDArray[np.complex128]:
    """``(a', b', c')`` of eqs. (2.8)-(2.10) with detuning, m/s; ``env`` shape (..., 3)."""
    env = np.asarray(env, dtype=complex)
    a, b, c = env[..., 0], env[..., 1], env[..., 2]
    kap, sig = params.kappa, detuning(params)
    da = -1j * kap * np.conj(a) * c
    db = -1j * kap * np.conj(b) * c
    dc = -1j * (0.25 * kap * (a * a + b * b) - sig * c)
    return np.stack([da, db, dc], axis=-1)


def _rhs(params: SpringParams, sigma: float | None = None):
    kap = params.kappa
    sig = detuning(params) if sigma is None else sigma

    def rhs(_t: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        # y = (Re a, Im a, Re b, Im b, Re c, Im c); physical time t
        a = complex(y[0], y[1])
        b = complex(y[2], y[3])
        c = complex(y[4], y[5])
        da = -1j * kap * a.conjugate() * c
        db = -1j * kap * b.conjugate() * c
        dc = -1j * (0.25 * kap * (a * a + b * b) - sig * c)
        return np.array([da.real, da.imag, db.real, db.imag, dc.real, dc.imag])

    return rhs


def initial_envelopes(state: InitialState, params: SpringParams) -> NDArray[np.complex128]:
    """The engine's envelopes ``(a0, b0, c0)`` (m) at ``t = 0``, shape (3,): the paper's formulas
    (:func:`~swingspring_mj.core._envelopes.envelopes_from_state`), except that off resonance
    the vertical one is ``c0 = z0 - i vz0 / omega_Z``.

    With the detuning term the linear vertical motion is ``c = c0 e^{i sigma t}``, i.e.
    ``z = Re[c0 e^{i omega_Z t}]``, whose velocity at ``t = 0`` is ``omega_Z Im(-c0)``: only
    this ``c0`` starts the motion at the state's own ``vz0``. The resonant formula
    ``z0 - i vz0 / (2 omega_R)`` started a bounce of ``omega_Z / omega_R = 2.2`` at 1.1 times
    its velocity and amplitude. At resonance the two are the same (and this is the paper's).
    """
    env0 = envelopes_from_state(state.pos, state.vel, params.omega_R)
    if detuning(params) != 0.0:
        env0[2] = complex(state.pos[2], -state.vel[2] / params.omega_Z)
    return env0


def integrate_envelopes(
    env0: ArrayLike,
    t: NDArray[np.float64],
    params: SpringParams,
    *,
    rtol: float = MODULATION_RTOL,
    atol: float = MODULATION_ATOL,
    sigma: float | None = None,
) -> NDArray[np.complex128]:
    """Envelopes ``(a, b, c)`` at times ``t`` (s) from ``env0`` at ``t[0]``; complex (n, 3).

    ``sigma`` overrides the detuning (rad/s) taken from ``params``; the tests use ``0`` to show
    what the resonant equations would get wrong off resonance.
    """
    env0 = np.asarray(env0, dtype=complex)
    y0 = np.column_stack([env0.real, env0.imag]).ravel()
    y = integrate(
        _rhs(params, sigma),
        y0,
        t,
        rtol=rtol,
        atol=atol,
        max_evaluations=max_evaluations(t.shape[0]),
        what="the modulation equations",
    )
    return y[:, 0::2] + 1j * y[:, 1::2]


def envelope_trajectory(
    engine: str,
    t: NDArray[np.float64],
    env: NDArray[np.complex128],
    state: InitialState,
    params: SpringParams,
    settings: dict,
) -> Trajectory:
    """Reconstruct x, y, z from envelopes and package them as a :class:`Trajectory`."""
    env_dot = modulation_derivatives(env, params)
    pos, vel = reconstruct(env, t, params.omega_R, env_dot)
    inv = invariants(env)
    return Trajectory(
        t=t,
        pos=pos,
        vel=vel,
        energy=0.5 * params.m * params.omega_R**2 * inv.N,
        angular_momentum=params.m * params.omega_R * inv.J,
        engine=engine,
        params=params,
        initial_state=state,
        settings=settings,
        envelopes=env,
        energy_kind=AVERAGED_ENERGY_KIND,
    )


def simulate_modulation(
    state: InitialState = PAPER_STATE,
    params: SpringParams = PAPER_PARAMS,
    *,
    duration: float,
    sample_dt: float = DEFAULT_SAMPLE_DT,
    rtol: float = MODULATION_RTOL,
    atol: float = MODULATION_ATOL,
) -> Trajectory:
    """Integrate the modulation equations and reconstruct the motion.

    Off resonance the detuning term is carried (see the module docstring). Draws
    :class:`SmallAmplitudeWarning` when ``sqrt(N)`` exceeds ``0.1 l``.
    """
    state.check_for(params)
    sampling = Sampling.make(duration, sample_dt)
    t = sampling.times
    env0 = initial_envelopes(state, params)
    warn_if_large_amplitude(env0, params, "modulation")
    env = integrate_envelopes(env0, t, params, rtol=rtol, atol=atol)
    settings = {
        "sample_dt": sampling.sample_dt,
        "method": "DOP853",
        "rtol": rtol,
        "atol": atol,
        "detuning_rad_s": detuning(params),
    }
    return envelope_trajectory("modulation", t, env, state, params, settings)
