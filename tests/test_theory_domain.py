"""Every theory prediction carries its domain (issue 20, deliverable 4).

The second order's error estimate (``theory/_domain.py``) is the next order's correction: the
third-order normal form (``theory/_normal_form3.py``: the quintic resonant terms and the
map's second-order terms, a numeric Lie transform) minus the second order, times
``1 + 3 sqrt(N)/l``, plus ``C (sqrt(N)/l)^3`` times the geometric mean of the step (period) and
its sensitivity to the state (``C`` 0.16 and 0.07, from the calibration seeds 2, 3 and 5 only).
Because the map's terms depend on where on its orbit a state starts, the estimate follows the
second order's phase-dependent error (the paper's orbit started 20-140 s later: errors 7.4e-4
to 2.0e-2 deg, estimates 1.09-1.23x of them). It is checked against the exact engine on states
it was not calibrated on (seed 11 of ``analysis/study_theory_error.random_state``, and the
paper's state and orbit), each against the study's reference (60 cycles at half the
integrator's default step, error bars 3e-7 deg and 3e-8 s at the paper's state, far below the
errors checked): it covers the true error and exceeds it by at most 10x; the first order's
estimate (its distance from the third order plus the third order's own error) likewise. Held
out (seeds 7, 9 and 13, 120 states each) 99.2-100 % of the steps and 99.2-100 % of the periods
are within 1-10x; the rest are states where the third order is off by more than half its own
correction (``docs/second_order.md``). The hostile states of item 7 get a warning with their
numbers.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import swingspring_mj as ss
from swingspring_mj.analysis.study_theory_error import CYCLES, REFINE_FACTOR, reference
from swingspring_mj.theory import TheoryDomainWarning, first_order_prediction, theory_domain
from swingspring_mj.theory._normal_form2 import (
    _bracket_w3,
    full_variables,
    normal_form,
    second_order_prediction,
)
from swingspring_mj.theory._normal_form3 import _map, normal_form3, third_order_prediction

# held-out states (analysis/study_theory_error.random_state, seed 11): (pos, vel, tuning)
HELD_OUT = [
    ((0.016172, -0.003742, 0.00793), (0.02117, 0.020804, 0.004831), 0.98514),
    ((0.018364, -0.008451, 0.021339), (0.01158, -0.032432, 0.032934), 1.0),
    ((0.00213, -0.009052, -0.001146), (0.011362, 0.012055, 0.018378), 1.0),
    ((-0.010759, 0.009406, 0.004421), (-0.017501, 0.012361, -0.053114), 0.99868),
    ((-0.027187, 0.001605, 0.046931), (0.003548, 0.012886, 0.051706), 1.0),
    ((-0.000912, 0.002255, -0.004946), (-0.01017, -0.010073, -0.017225), 0.98761),
]


def _check_covered(p, ref, factor: float = 10.0) -> None:
    """``p``'s estimates cover its true errors against ``ref`` (the study's reference: step,
    period, their error bars) and exceed them by at most ``factor``. The references resolve the
    errors to 5 % (their bars are 1e-8 to 0.025 of the errors here); "covers" allows the bar,
    as the study does: held-out case 5's step estimate is 1.02x its error of 4.38e-4 +- 1.1e-5
    deg (the third order's own error, 7e-6 deg, is at the reference's resolution)."""
    step, period, bar_step, bar_t, _ = ref
    err_step = abs(p.precession_per_cycle_deg - step)
    err_period = abs(p.modulation_period_s - period)
    assert bar_step < 0.05 * err_step and bar_t < 0.05 * err_period
    assert err_step - bar_step <= p.precession_error_deg <= factor * err_step
    assert err_period - bar_t <= p.modulation_period_error_s <= factor * err_period


@pytest.mark.parametrize("case", range(len(HELD_OUT)))
def test_the_estimate_covers_the_error_of_held_out_states(case):
    pos, vel, tuning = HELD_OUT[case]
    params = ss.SpringParams(k=(2.0 * tuning * math.pi) ** 2)
    state = ss.InitialState(pos, vel)
    p2 = second_order_prediction(state, params)
    p1 = first_order_prediction(state, params)
    assert not p2.domain_warnings
    # 240 cycles (the study's refined reference): case 5's error is 4.39e-4 +- 4.4e-5 deg at 60
    ref = reference(state, params, p2.modulation_period_s, REFINE_FACTOR * CYCLES)
    # not more than 10x: the estimate is the next order's correction (1.0-3.4x on these:
    # second order step 1.02-3.4x, period 1.05-1.32x; first order 1.0-1.24x; session 7's
    # estimate: step up to 8.4x)
    for p in (p2, p1):
        _check_covered(p, ref)


# session 7's held-out tails (seeds 7 and 9 of the study, states 79, 77 and 31): (pos, vel, k,
# cycles of the reference). At 4x the paper's amplitude its ``1.1 (sqrt(N)/l)^3 |step_2|`` was
# 11x and 13x the step's error; on the nearly circular swing stepping -89.5 deg, 28x
TAILS = [
    (
        (-0.013544102049753155, 0.0061580338408435305, -0.006020904120907478),
        (-0.024363212945268695, -0.09839819079226808, 0.2865447265504176),
        38.4015303388239,
        CYCLES,
    ),
    (
        (0.028595409171055686, -0.0003973658904740829, -0.04586228877645706),
        (0.04885435210750143, -0.033241242781457694, -0.050226250198126404),
        39.47841760435743,
        CYCLES,
    ),
    (
        (0.0003075000010255501, -0.009392411011400694, 7.080496306687813e-05),
        (0.02529624227414098, -0.0013737712435497825, -0.0019903298951160007),
        39.47841760435743,
        REFINE_FACTOR * CYCLES,
    ),
]


@pytest.mark.parametrize("case", range(len(TAILS)))
def test_the_estimate_at_4x_the_amplitude_and_near_90_deg_is_within_5x(case):
    # the third order's own error as 3 sqrt(N)/l |P3 - P2| plus 0.16 (sqrt(N)/l)^3 times the
    # geometric mean of the step and its sensitivity: measured 3.4x, 4.4x and 1.9x (steps),
    # 1.48x, 1.43x, 1.04x (periods). The third state's reference (240 cycles, 5 s of CPU)
    # resolves its step error of 6.8e-6 deg to 1.2e-6 (17 %): "covers" allows that bar
    pos, vel, k, cycles = TAILS[case]
    state, params = ss.InitialState(pos, vel), ss.SpringParams(k=k)
    p2 = second_order_prediction(state, params)
    ref = reference(state, params, p2.modulation_period_s, cycles)
    err_step = abs(p2.precession_per_cycle_deg - ref[0])
    err_period = abs(p2.modulation_period_s - ref[1])
    assert ref[2] < 0.2 * err_step and ref[3] < 0.01 * err_period
    assert err_step - ref[2] <= p2.precession_error_deg <= 5.0 * err_step
    assert err_period - ref[3] <= p2.modulation_period_error_s <= 5.0 * err_period
    assert not p2.domain_warnings


@pytest.fixture(scope="module")
def paper_exact():
    """The study's reference of the paper's state (60 second-order cycles on ``exact``: step,
    period, their error bars 3.2e-7 deg and 3.4e-8 s) and its first 8.2 cycles' trajectory."""
    p2 = second_order_prediction(ss.PAPER_STATE, ss.PAPER_PARAMS, domain=False)
    traj = ss.simulate("exact", duration=8.2 * p2.modulation_period_s)
    return traj, reference(ss.PAPER_STATE, ss.PAPER_PARAMS, p2.modulation_period_s)


def test_the_paper_state_is_covered_within_10x(paper_exact):
    p2 = second_order_prediction(ss.PAPER_STATE, ss.PAPER_PARAMS)
    p1 = first_order_prediction(ss.PAPER_STATE, ss.PAPER_PARAMS)
    ref = paper_exact[1]
    # error 3.91e-4 deg, estimate 5.31e-4 (1.36x; 8.75e-4 in session 7, 2.2x; 0.019 in session
    # 5, 49x); error 3.28e-3 s, estimate 3.59e-3 s (1.10x; 3.62e-3 in session 7)
    _check_covered(p2, ref)
    assert p2.precession_error_deg / abs(p2.precession_per_cycle_deg - ref[0]) < 1.6
    assert p2.modulation_period_error_s / abs(p2.modulation_period_s - ref[1]) < 1.3
    # the first order: 0.2205 deg and 0.1944 s against 0.2203 deg and 0.1940 s (1.001x, 1.002x)
    _check_covered(p1, ref, factor=1.01)
    assert not p2.domain_warnings and not p1.domain_warnings
    # the third order itself is 18x (step) and 73x (period) closer: 2.2e-5 deg, 4.5e-5 s
    p3 = third_order_prediction(ss.PAPER_STATE, ss.PAPER_PARAMS)
    assert abs(p3.precession_per_cycle_deg - ref[0]) < 0.1 * abs(
        p2.precession_per_cycle_deg - ref[0]
    )
    assert abs(p3.modulation_period_s - ref[1]) < 0.1 * abs(p2.modulation_period_s - ref[1])


def test_the_estimate_follows_where_on_its_orbit_a_state_starts(paper_exact):
    # the paper's orbit started later: the second order's error changes 28-fold along it
    # (7.4e-4 deg at 20 s, 2.0e-2 at 110 s), the true step and period do not
    traj, ref = paper_exact
    for t in (20.0, 60.0, 110.0):
        i = int(np.argmin(np.abs(traj.t - t)))
        q = second_order_prediction(ss.InitialState(tuple(traj.pos[i]), tuple(traj.vel[i])))
        # measured 1.09-1.23x (step) and 1.08-1.14x (period) at 20, 60 and 110 s (session 7's
        # estimate: 1.05-1.64x and 1.03-1.11x)
        _check_covered(q, ref, factor=2.0)


def test_the_third_order_normal_form_reproduces_the_second_order_one():
    # the numeric Lie transform against the sympy derivation's generated coefficients and map
    for tuning in (1.0, 0.985):
        params = ss.SpringParams(k=(2.0 * tuning * math.pi) ** 2)
        nf2, nf3 = normal_form(params), normal_form3(params)
        for name in ("k3", "d_AA", "d_AB", "d_AC", "d_CC"):
            assert getattr(nf3, name) == pytest.approx(getattr(nf2, name), rel=1e-12, abs=1e-12)
        zeta = full_variables(ss.PAPER_STATE.pos, ss.PAPER_STATE.vel, params)
        first = _bracket_w3(zeta, nf2)
        # the second-order map adds terms one order (~sqrt(N)/l = 0.025) smaller
        diff = np.abs(_map(zeta, nf3) - first)
        assert np.all(diff < 0.1 * np.max(np.abs(first)))
        assert np.all(diff > 0.0)
        # scaling the state by 2 scales the second-order terms by 8 (cubic in the amplitude)
        assert np.abs(_map(2.0 * zeta, nf3) - _bracket_w3(2.0 * zeta, nf2)) == pytest.approx(
            8.0 * diff, rel=1e-9
        )


def test_twenty_times_the_paper_amplitude_warns_with_its_numbers():
    with pytest.warns(TheoryDomainWarning, match=r"relative amplitude sqrt\(N\)/l = 0\.488"):
        p = second_order_prediction(ss.PAPER_STATE.scaled(20.0))
    # 1.13 deg (3.5 in session 7, 6.9 from the size alone): the estimate says it
    assert p.precession_error_deg > 0.5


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
    # the next order's correction and the third order's own error: 5.31e-4 deg and 3.59e-3 s
    # (the errors are 3.91e-4 deg, 3.28e-3 s; session 7: 8.75e-4 deg, 3.62e-3 s); the first
    # order's distance from the third plus that own error: 0.2205 deg and 0.1944 s (its errors
    # 0.2203 deg, 0.1940 s). The tolerance, 0.3 % (0.1 % for the first order): a 10 % change of
    # the step's or the period's calibrated constant moves the second order's estimate by 2.5 %
    # and 0.34 %, of C_ORDER by 0.5 % and 0.7 %
    theory_step = theory["second_order_precession_per_cycle_error_deg"]
    assert theory_step == pytest.approx(5.31e-4, rel=3e-3)
    assert theory["second_order_modulation_period_error_s"] == pytest.approx(3.593e-3, rel=3e-3)
    assert theory["precession_per_cycle_error_deg"] == pytest.approx(0.2205, rel=1e-3)
    assert theory["modulation_period_error_s"] == pytest.approx(0.1944, rel=1e-3)
    assert theory["domain_warnings"] == []
    assert np.isclose(theory["domain"]["relative_amplitude"], 0.02477, rtol=1e-3)


def test_the_study_reference_bar_bounds_the_slope_and_unresolved_states_stay_apart():
    from swingspring_mj.analysis.study_theory_error import COLUMNS, line_fit, summary

    # plateaus on a line of slope 2.5 deg per cycle, each off it by at most 1e-3 deg: as along
    # a quasi-periodic orbit (the bar is 60x the slope's error), and in the pattern that tilts
    # the fitted line most, low in the first half and high in the second (the bar is 0.976x the
    # error there: the residuals from the tilted line understate the offsets)
    n = 40
    i = np.arange(n + 1)
    for off, margin in ((1e-3 * np.sin(2.4 * i), 1.0), (np.where(i < n / 2, -1e-3, 1e-3), 0.97)):
        slope, bar = line_fit(2.5 * i + off)
        assert margin * abs(slope - 2.5) <= bar <= 4.0 * 1e-3 / n
    # one resolved state (error 100x its bar) and one below its reference's resolution: the
    # second is reported with its bar and does not count as a miss
    rows = np.ones((2, len(COLUMNS)))
    col = {name: k for k, name in enumerate(COLUMNS)}
    rows[:, col["bar_step"]] = rows[:, col["bar_T"]] = 1e-6
    rows[:, col["err2_step"]] = (1e-4, 1e-6)
    rows[:, col["est2_step"]] = (2e-4, 1e-8)  # the second would be a miss of 100x
    line = summary(rows)[0]
    assert "  1 resolved: covered 100.0%" in line
    assert "1 below their reference's resolution (error bars 1e-06-1e-06 deg" in line


def test_the_study_recomputes_the_estimates_from_its_stored_states():
    from swingspring_mj.analysis.study_theory_error import COLUMNS, reestimate, states_of

    # a row holds its state and spring: --reestimate recomputes the estimates without exact
    col = {name: k for k, name in enumerate(COLUMNS)}
    rows = np.zeros((1, len(COLUMNS)))
    for name, v in zip(("x", "y", "z"), ss.PAPER_STATE.pos, strict=True):
        rows[0, col[name]] = v
    for name, v in zip(("vx", "vy", "vz"), ss.PAPER_STATE.vel, strict=True):
        rows[0, col[name]] = v
    rows[0, col["k"]] = ss.PAPER_PARAMS.k
    ((state, params),) = states_of(rows)
    assert state.pos == ss.PAPER_STATE.pos and params.k == ss.PAPER_PARAMS.k
    dom = theory_domain(ss.PAPER_STATE, ss.PAPER_PARAMS)
    out = reestimate(rows)
    assert out[0, col["est2_step"]] == dom.precession_error_deg
    assert out[0, col["est2_T"]] == dom.modulation_period_error_s
    assert out[0, col["est1_step"]] == dom.first_order_precession_error_deg
    assert out[0, col["est1_T"]] == dom.first_order_modulation_period_error_s
