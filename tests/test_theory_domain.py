"""Every theory prediction carries its domain (issue 20, deliverable 4).

The error estimate (``theory/_domain.py``: the size of the neglected terms, ``N / l^2`` times the
prediction and its sensitivity to the state, constants from the calibration states of
``analysis/study_theory_error.py``, seed 2) is checked against the exact engine on states it was
not calibrated on (seed 11 of the same generator, and the paper's state): it covers the true
error; the first order's estimate (the second-order correction plus the second order's own)
exceeds it by at most 10x. The second order's estimate exceeds its error by more than 10x on
about 40 % of all states (held-out seed 3, 120 states: step median 7.3x, within 10x for 58 %;
period median 3.6x, 76 %), the paper's state among them (0.019 deg against 3.9e-4): its error
depends on where on its orbit a state starts, which
an estimate from the orbit's size and sensitivity does not see. The hostile states of item 7 get
a warning with their numbers.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import swingspring_mj as ss
from swingspring_mj.theory import TheoryDomainWarning, first_order_prediction, theory_domain
from swingspring_mj.theory._normal_form2 import second_order_prediction

# held-out states (analysis/study_theory_error.random_state, seed 11): (pos, vel, tuning)
HELD_OUT = [
    ((0.016172, -0.003742, 0.00793), (0.02117, 0.020804, 0.004831), 0.98514),
    ((0.018364, -0.008451, 0.021339), (0.01158, -0.032432, 0.032934), 1.0),
    ((0.00213, -0.009052, -0.001146), (0.011362, 0.012055, 0.018378), 1.0),
    ((-0.010759, 0.009406, 0.004421), (-0.017501, 0.012361, -0.053114), 0.99868),
    ((-0.027187, 0.001605, 0.046931), (0.003548, 0.012886, 0.051706), 1.0),
    ((-0.000912, 0.002255, -0.004946), (-0.01017, -0.010073, -0.017225), 0.98761),
]


def _errors(state: ss.InitialState, params: ss.SpringParams):
    p2 = second_order_prediction(state, params)
    p1 = first_order_prediction(state, params)
    traj = ss.simulate("exact", state, params, duration=8.2 * p2.modulation_period_s)
    m = ss.measure_precession(traj)
    return p2, p1, m


@pytest.mark.parametrize("case", range(len(HELD_OUT)))
def test_the_estimate_covers_the_error_of_held_out_states(case):
    pos, vel, tuning = HELD_OUT[case]
    params = ss.SpringParams(k=(2.0 * tuning * math.pi) ** 2)
    p2, p1, m = _errors(ss.InitialState(pos, vel), params)
    assert not p2.domain_warnings
    for p in (p2, p1):
        err_step = abs(p.precession_per_cycle_deg - m.precession_per_cycle_deg)
        err_period = abs(p.modulation_period_s - m.modulation_period_s)
        assert p.precession_error_deg >= err_step
        assert p.modulation_period_error_s >= err_period
    # the first order's estimate is tight: its error is the second-order correction
    err1 = abs(p1.precession_per_cycle_deg - m.precession_per_cycle_deg)
    assert p1.precession_error_deg <= 10.0 * err1


def test_the_paper_state_is_covered():
    p2, p1, m = _errors(ss.PAPER_STATE, ss.PAPER_PARAMS)
    err = abs(p2.precession_per_cycle_deg - m.precession_per_cycle_deg)  # 3.9e-4 deg
    assert err <= p2.precession_error_deg <= 100.0 * err  # 0.019 deg: 49x
    err_t = abs(p2.modulation_period_s - m.modulation_period_s)  # 3.3e-3 s
    assert err_t <= p2.modulation_period_error_s <= 20.0 * err_t  # 0.047 s
    err1 = abs(p1.precession_per_cycle_deg - m.precession_per_cycle_deg)  # 0.220 deg
    assert err1 <= p1.precession_error_deg <= 1.5 * err1
    assert not p2.domain_warnings and not p1.domain_warnings


def test_twenty_times_the_paper_amplitude_warns_with_its_numbers():
    with pytest.warns(TheoryDomainWarning, match=r"relative amplitude sqrt\(N\)/l = 0\.488"):
        p = second_order_prediction(ss.PAPER_STATE.scaled(20.0))
    assert p.precession_error_deg > 1.0  # 6.9 deg: the estimate says it too


@pytest.mark.parametrize("ratio", [1.2, 3.0])
def test_a_beat_of_a_detuned_spring_is_not_returned_as_a_precession_silently(ratio):
    params = ss.SpringParams(k=(ratio * math.pi) ** 2)  # 0.6x and 1.5x the resonant ratio 2
    with pytest.warns(TheoryDomainWarning, match=r"beat of a detuned spring") as rec:
        second_order_prediction(ss.PAPER_STATE, params)
    text = str(rec[0].message)
    assert "pendular periods" in text and f"{100.0 * (ratio / 2.0 - 1.0):+.3g} %" in text


def test_a_state_near_the_separatrix_warns():
    # H = 0 and J -> 0: the orbit through the vertical springing, whose period diverges
    state = ss.InitialState((0.006, 0.0, 0.0), (0.0, 4.89e-5, 0.0754))
    dom = theory_domain(state, ss.PAPER_PARAMS)
    assert dom.period_sensitivity > 5.0
    assert any("near a separatrix" in w for w in dom.warnings)


def test_an_amplitude_near_the_length_is_refused_or_warned():
    # 0.8 l: warned (amplitude, and a modulation of 2.4 pendular periods); far beyond, the map
    # does not invert and the theory refuses
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        second_order_prediction(ss.PAPER_STATE.scaled(0.8 / 0.0248))
    assert any(issubclass(w.category, TheoryDomainWarning) for w in rec)
    with pytest.raises(ss.SwingSpringError, match="beyond the second-order normal form"):
        second_order_prediction(ss.PAPER_STATE.scaled(10.0 / 0.0248))


def test_precession_json_and_text_carry_the_estimate(capsys):
    from swingspring_mj.cli import main

    assert main(["precession", "--engine", "exact", "--duration", "420"]) == 0
    out = capsys.readouterr().out
    assert "second-order theory    167.0036 s, +29.74479 deg per cycle (estimated error" in out
    assert main(["precession", "--engine", "exact", "--duration", "420", "--json"]) == 0
    import json

    theory = json.loads(capsys.readouterr().out)["theory"]
    assert theory["second_order_precession_per_cycle_error_deg"] == pytest.approx(0.019, rel=0.05)
    assert theory["modulation_period_error_s"] == pytest.approx(0.244, rel=0.05)
    assert theory["domain_warnings"] == []
    assert np.isclose(theory["domain"]["relative_amplitude"], 0.02477, rtol=1e-3)
