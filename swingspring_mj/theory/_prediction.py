"""The theory's period and step from the initial state, as formulas: the first-order closed
form (complete elliptic integrals of the invariants) and the second-order reduced solution
(quadrature), without a trajectory. The theory lines of ``precession``, ``compare`` and the
reports, and ``precession --engine closed-form`` itself (issue 24.4); light to import (numpy
and ``scipy.special`` only), so that a formula costs microseconds and its command no more than
the interpreter's start-up.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

from swingspring_mj.core._errors import SwingSpringError
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._state import InitialState
from swingspring_mj.theory._closed_form_engine import RESONANCE_RTOL, closed_form_solution

__all__ = [
    "closed_form_prediction",
    "second_order_entries",
    "theory_domain_entries",
    "theory_entries",
]


def closed_form_prediction(
    state: InitialState, params: SpringParams
) -> dict[str, float | bool | None]:
    """Closed-form modulation period (s) and Lynch's Theta per period (deg) from ``state``.

    ``precession_per_cycle_sense_defined`` is False where the sense of the step is undefined:
    ``H = 0`` with ``0 < |J| < N/2``, where the orbit passes through a circular swing once per
    cycle and the swing plane turns there by a right angle; the step is then reported as
    ``+90`` deg, the limit ``sign(J H) 90`` deg of ``H -> 0`` without its sign (alike modulo 180).

    ``None`` for all three off resonance (the closed form assumes it), for a state the closed
    form refuses and for an infinite period: the theory is an estimate beside a measurement,
    never a reason to fail one.
    """
    unknown: dict[str, float | bool | None] = {
        "modulation_period_s": None,
        "precession_per_cycle_deg": None,
        "precession_per_cycle_sense_defined": None,
    }
    if not params.is_resonant(RESONANCE_RTOL):
        return unknown
    try:
        sol = closed_form_solution(state, params)
    except SwingSpringError:
        return unknown
    if not math.isfinite(sol.period_s):
        return unknown
    return {
        "modulation_period_s": float(sol.period_s),
        "precession_per_cycle_deg": math.degrees(sol.precession_per_period),
        "precession_per_cycle_sense_defined": bool(sol.precession_sense_defined),
    }


def second_order_entries(state: InitialState, params: SpringParams) -> dict[str, float | None]:
    """The second-order theory's modulation period (s) and precession per cycle (deg) from
    ``state`` (:func:`~swingspring_mj.theory.second_order_prediction`), None where the reduced
    motion has no finite period or the theory refuses the state (an amplitude far beyond its
    domain; :func:`theory_domain_entries` gives the reason); detuned springs included."""
    from swingspring_mj.theory._normal_form2 import second_order_prediction

    try:  # the domain and a refusal's reason: theory_domain_entries
        p = second_order_prediction(state, params, domain=False)
    except SwingSpringError:
        return dict.fromkeys(
            ("second_order_modulation_period_s", "second_order_precession_per_cycle_deg")
        )
    finite = math.isfinite(p.modulation_period_s)
    return {
        "second_order_modulation_period_s": p.modulation_period_s if finite else None,
        "second_order_precession_per_cycle_deg": p.precession_per_cycle_deg if finite else None,
    }


def theory_domain_entries(state: InitialState, params: SpringParams) -> dict[str, Any]:
    """The theory's error estimates and domain warnings at ``state``
    (:func:`~swingspring_mj.theory.theory_domain`), each warning also issued once as a
    :class:`~swingspring_mj.theory.TheoryDomainWarning`.

    Keys: ``precession_per_cycle_error_deg``, ``modulation_period_error_s`` (first order),
    ``second_order_precession_per_cycle_error_deg``, ``second_order_modulation_period_error_s``
    (estimated ``|theory - exact|``, None where the theory has no finite period or refuses the
    state), ``domain`` (the bounds' quantities: ``relative_amplitude``, ``detuning``,
    ``period_sensitivity``, ``period_in_pendular_periods``, ``modulation_depth``) and
    ``domain_warnings`` (texts, empty inside the domain).
    """
    from swingspring_mj.theory._domain import TheoryDomainWarning
    from swingspring_mj.theory._normal_form2 import theory_domain

    keys = (
        "precession_per_cycle_error_deg",
        "modulation_period_error_s",
        "second_order_precession_per_cycle_error_deg",
        "second_order_modulation_period_error_s",
    )
    try:
        dom = theory_domain(state, params)
    except SwingSpringError as exc:
        return {**dict.fromkeys(keys), "domain": None, "domain_warnings": [str(exc)]}
    entries = dom.as_dict()
    for text in dom.warnings:
        warnings.warn(f"the theory beside this run: {text}", TheoryDomainWarning, stacklevel=2)
    return {
        **{k: entries[k] for k in keys},
        "domain": {
            k: entries[k]
            for k in (
                "relative_amplitude",
                "detuning",
                "period_sensitivity",
                "period_in_pendular_periods",
                "modulation_depth",
            )
        },
        "domain_warnings": entries["warnings"],
    }


def theory_entries(state: InitialState, params: SpringParams) -> dict[str, Any]:
    """The theory at ``state``: the first-order closed form (:func:`closed_form_prediction`:
    ``modulation_period_s``, ``precession_per_cycle_deg``,
    ``precession_per_cycle_sense_defined``), the second-order theory
    (:func:`second_order_entries`: the period and step with ``second_order_``) and their error
    estimates and domain (:func:`theory_domain_entries`; an order's errors are None where it
    gives no value)."""
    out: dict[str, Any] = {
        **closed_form_prediction(state, params),
        **second_order_entries(state, params),
        **theory_domain_entries(state, params),
    }
    if out["modulation_period_s"] is None:
        out["precession_per_cycle_error_deg"] = out["modulation_period_error_s"] = None
    if out["second_order_modulation_period_s"] is None:
        out["second_order_precession_per_cycle_error_deg"] = None
        out["second_order_modulation_period_error_s"] = None
    return out
