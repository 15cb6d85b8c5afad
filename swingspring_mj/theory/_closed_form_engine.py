"""The ``closed-form`` engine: the reduced Jacobi-elliptic solution of section 3, reconstructed.

The solution itself is :class:`~swingspring_mj.theory._closed_form.ClosedFormSolution`; this module
turns it into a :class:`Trajectory` with the same sampling, reconstruction and reporting as the
``modulation`` engine. The closed form exists for the resonant equations only, so detuned
parameters are refused (the ``modulation`` engine carries the detuning instead).
"""

from __future__ import annotations

import math

from swingspring_mj.core._envelopes import envelopes_from_state, warn_if_large_amplitude
from swingspring_mj.core._errors import InputError
from swingspring_mj.core._params import PAPER_PARAMS, SpringParams
from swingspring_mj.core._sampling import DEFAULT_SAMPLE_DT, Sampling
from swingspring_mj.core._state import PAPER_STATE, InitialState
from swingspring_mj.core._trajectory import Trajectory
from swingspring_mj.theory._closed_form import ClosedFormSolution

__all__ = ["RESONANCE_RTOL", "check_resonant", "closed_form_solution", "simulate_closed_form"]

RESONANCE_RTOL = 1e-9
"""Largest ``|omega_Z / (2 omega_R) - 1|`` accepted as resonant by the closed form."""


def check_resonant(params: SpringParams, engine: str = "closed-form") -> None:
    """Refuse parameters off the 2:1:1 resonance for an engine that assumes it."""
    if not params.is_resonant(RESONANCE_RTOL):
        raise InputError(
            f"the {engine} engine solves the resonant modulation equations, but the tuning "
            f"ratio omega_Z / (2 omega_R) = {params.tuning:.9g} differs from 1; use the "
            "modulation engine (which carries the detuning) or choose k = 4 m g / l "
            f"= {4 * params.m * params.g / params.l:.9g} N/m",
            parameter="engine",
        )


def closed_form_solution(state: InitialState, params: SpringParams) -> ClosedFormSolution:
    """The closed-form solution for a physical initial state (resonant parameters only)."""
    check_resonant(params)
    state.check_for(params)
    env0 = envelopes_from_state(state.pos, state.vel, params.omega_R)
    return ClosedFormSolution(env0, params.kappa)


def simulate_closed_form(
    state: InitialState = PAPER_STATE,
    params: SpringParams = PAPER_PARAMS,
    *,
    duration: float,
    sample_dt: float = DEFAULT_SAMPLE_DT,
) -> Trajectory:
    """Evaluate the closed-form envelopes at the sample times and reconstruct the motion."""
    # the trajectory's module (and scipy's integrators) only when a trajectory is asked for
    from swingspring_mj.theory._modulation import envelope_trajectory

    solution = closed_form_solution(state, params)
    warn_if_large_amplitude(solution.env0, params, "closed-form")
    sampling = Sampling.make(duration, sample_dt)
    t = sampling.times
    env = solution.envelopes(t)
    settings = {
        "sample_dt": sampling.sample_dt,
        "branch": solution.kind,
        # JSON has no infinity: an infinite period (homoclinic orbit, pure vertical) is null
        "modulation_period_s": solution.period_s if math.isfinite(solution.period_s) else None,
    }
    return envelope_trajectory("closed-form", t, env, state, params, settings)
