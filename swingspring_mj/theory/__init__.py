"""Theory layer: the modulation (three-wave) equations, the closed-form Jacobi-elliptic
reduction (the Q-cubic and its roots, the scaled invariants ``jc = 2J/N`` and ``h``), the
rotating frame and Lynch's precession rate (paper sections 2-5).

Depends on :mod:`swingspring_mj.core` only. The public names live here, not in the top-level
namespace (which is the core API)::

    from swingspring_mj import theory
    sol = theory.closed_form_solution(state, params)
"""

from __future__ import annotations

from swingspring_mj._lazy import lazy_namespace

_EXPORTS = {
    "ClosedFormSolution": "swingspring_mj.theory._closed_form",
    "closed_form_solution": "swingspring_mj.theory._closed_form_engine",
    "RESONANCE_RTOL": "swingspring_mj.theory._closed_form_engine",
    "detuning": "swingspring_mj.theory._modulation",
    "h_max": "swingspring_mj.theory._scaled",
    "jc_from_invariants": "swingspring_mj.theory._qcubic",
    "q_cubic": "swingspring_mj.theory._qcubic",
    "q_roots": "swingspring_mj.theory._qcubic",
    "q_roots_from_invariants": "swingspring_mj.theory._qcubic",
    "q_saddle": "swingspring_mj.theory._qcubic",
    "q_star": "swingspring_mj.theory._qcubic",
    "realise": "swingspring_mj.theory._scaled",
    "scaled_invariants": "swingspring_mj.theory._scaled",
    "effective_H": "swingspring_mj.theory._modulation",
    "modulation_derivatives": "swingspring_mj.theory._modulation",
    "omega_general": "swingspring_mj.theory._rotating",
    "omega_lynch": "swingspring_mj.theory._rotating",
    "rotating_frame_rhs": "swingspring_mj.theory._rotating",
    "theta_lynch": "swingspring_mj.theory._rotating",
    "theta_per_period_exact": "swingspring_mj.theory._rotating",
    # the second-order theory (docs/second_order.md)
    "SecondOrderPrediction": "swingspring_mj.theory._normal_form2",
    "second_order_prediction": "swingspring_mj.theory._normal_form2",
    "first_order_prediction": "swingspring_mj.theory._normal_form2",
    "simulate_modulation2": "swingspring_mj.theory._normal_form2",
    "normal_form": "swingspring_mj.theory._normal_form2",
    # where the theory holds: error estimates and domain warnings (issue 20)
    "TheoryDomain": "swingspring_mj.theory._domain",
    "TheoryDomainWarning": "swingspring_mj.theory._domain",
    "theory_domain": "swingspring_mj.theory._normal_form2",
    # conventions of the envelopes live in the core; re-exported here where theory users look
    "Invariants": "swingspring_mj.core._envelopes",
    "envelopes_from_state": "swingspring_mj.core._envelopes",
    "from_threewave": "swingspring_mj.core._envelopes",
    "invariants": "swingspring_mj.core._envelopes",
    "reconstruct": "swingspring_mj.core._envelopes",
    "threewave_invariants": "swingspring_mj.core._envelopes",
    "to_threewave": "swingspring_mj.core._envelopes",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
