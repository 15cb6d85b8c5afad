"""Precession per cycle measured on every engine's trajectory, and the precession CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from reference import FIRST_ORDER_STEP_DEG

from swingspring_mj import PAPER_PARAMS, PAPER_STATE, SwingSpringError, simulate
from swingspring_mj.cli import main
from swingspring_mj.measure._measure import (
    AmbiguousSenseWarning,
    measure_precession,
    theory_prediction,
)

ENGINES = ("mujoco", "exact", "cubic", "modulation", "closed-form")


@pytest.fixture(scope="module")
def runs():
    return {e: simulate(e, PAPER_STATE, duration=1000.0) for e in ENGINES}


@pytest.fixture(scope="module")
def results(runs):
    return {e: measure_precession(tr) for e, tr in runs.items()}


def test_paper_case_period_and_step(results, runs):
    theory = theory_prediction(runs["modulation"])
    # the paper: "approximately 167 seconds", "close to 30 degrees", six cycles in 1000 s
    assert theory["modulation_period_s"] == pytest.approx(167.0, abs=1.0)
    assert theory["precession_per_cycle_deg"] == pytest.approx(30.0, abs=0.1)
    for e, r in results.items():
        assert r.n_cycles == 5, e  # 6 plateaus fit completely in 1000 s
        assert r.precession_per_cycle_deg == pytest.approx(30.0, abs=0.3), e


def test_closed_form_period_equals_measured_periods(results, runs):
    period = theory_prediction(runs["modulation"])["modulation_period_s"]
    # modulation / closed form: same equations, so only the peak location limits the
    # measurement (parabola refinement on 0.05 s samples): 1e-4 relative (measured 1e-6)
    for e in ("modulation", "closed-form"):
        assert results[e].modulation_period_s == pytest.approx(period, rel=1e-4), e
    # cubic: its true modulation period differs from the averaged theory by O(kappa|c|/wR)^2
    # (measured +3.9e-4 relative, shrinking with the amplitude), so 1e-3 here
    assert results["cubic"].modulation_period_s == pytest.approx(period, rel=1e-3)


def test_conic_fit_of_cubic_tracks_modulation_ellipse(results, runs):
    ellipse = measure_precession(runs["modulation"], azimuth="ellipse")
    # the bound: 0.02 degrees per cycle (measured 1.3e-4)
    assert results["cubic"].precession_per_cycle_deg == pytest.approx(
        ellipse.precession_per_cycle_deg, abs=0.02
    )
    # and Lynch's Theta per period (closed form, exact quadrature) equals the ellipse's step
    theta = theory_prediction(runs["modulation"])["precession_per_cycle_deg"]
    assert ellipse.precession_per_cycle_deg == pytest.approx(theta, abs=1e-5)


def test_rigid_body_engines_agree_and_differ_from_cubic(results):
    # mujoco and exact are the same physics: same step to 1e-4 degrees (measured 1e-7)
    assert results["mujoco"].precession_per_cycle_deg == pytest.approx(
        results["exact"].precession_per_cycle_deg, abs=1e-4
    )
    # the rigid body steps ~0.22 degrees less per cycle than the cubic approximation: the
    # quartic terms the cubic Lagrangian drops (measured 29.744 vs 29.965)
    assert (
        0.1
        < results["cubic"].precession_per_cycle_deg - results["mujoco"].precession_per_cycle_deg
        < 0.4
    )


def test_steps_are_stable_from_cycle_to_cycle(results):
    for e, r in results.items():
        # integrable (or nearly) motion: every cycle steps the same (measured spread < 1e-4)
        assert r.step_std_deg < 1e-3, e


@pytest.mark.parametrize("engine", ["modulation", "cubic"])
def test_insensitive_to_sampling_interval(engine):
    steps = [
        measure_precession(simulate(engine, duration=1000.0, sample_dt=dt)).precession_per_cycle_deg
        for dt in (0.02, 0.05, 0.2)
    ]
    # each conic fit is exact for an ellipse and the plateau averages whole pendular
    # periods; measured spread 7e-5 degrees over 0.02-0.2 s
    assert np.ptp(steps) < 1e-3


def test_short_run_refuses_to_report_a_step():
    with pytest.raises(SwingSpringError, match="no precession step can be measured"):
        measure_precession(simulate("modulation", duration=300.0))


def test_cli_precession_json_keys(capsys):
    code = main(
        [
            "precession",
            "--engine",
            "modulation",
            "--ic",
            "0.006",
            "0",
            "0.012",
            "0",
            "0.00489",
            "0",
            "--json",
        ]
    )
    out, _ = capsys.readouterr()
    assert code == 0
    rep = json.loads(out)
    for key in (
        "engine",
        "ic",
        "params",
        "invariants",
        "modulation_period_s",
        "precession_per_cycle_deg",
        "precession_steps_deg",
        "cycles",
        "azimuth_total_deg",
        "conservation",
    ):
        assert key in rep
    assert set(rep["invariants"]) == {"H", "J", "N"}
    assert set(rep["conservation"]) == {"H", "J", "N"}
    for v in rep["conservation"].values():
        assert v == pytest.approx(1.0, abs=1e-10)
    assert rep["cycles"] == 5 and len(rep["precession_steps_deg"]) == 5


def test_cli_precession_table_and_short_error(capsys):
    assert main(["precession", "--engine", "closed-form"]) == 0
    out, _ = capsys.readouterr()
    assert f"precession per cycle   {FIRST_ORDER_STEP_DEG:+.4f}" in out
    assert main(["precession", "--engine", "modulation", "--duration", "200"]) == 2
    _, err = capsys.readouterr()
    assert "no precession step can be measured" in err and "Traceback" not in err


def test_shallow_detuned_modulation_is_measured():
    # omega_Z = 0.99 * 2 omega_R: the full motion's modulation is only 3.8 % deep, and the fast
    # ripple of the envelope (12 % of its range) used to outnumber its maxima (refused as
    # "ripple"); the smoothed envelope finds the 178.87 s cycle (issue 20). Steps within
    # 0.002 deg of each other; tests/test_shallow_modulation.py checks them against a reference.
    from swingspring_mj import SpringParams

    params = SpringParams(k=4 * np.pi**2 * 0.99**2)
    traj = simulate("exact", PAPER_STATE, params, duration=600.0)
    res = measure_precession(traj)
    assert res.n_cycles >= 2 and res.step_std_deg < 0.005
    assert res.modulation_period_s == pytest.approx(178.87, abs=0.05)


# ------------------------------------------------------------------ issue 14: physics edges
def test_detuned_beat_is_refused_with_the_tuning():
    # k = 30 N/m: tuning 0.872, the beat of the detuning (2 pi/|sigma| = 7.8 s, 3.9 pendular
    # periods) is below the one floor of MIN_CYCLE_IN_PERIODS = 5 periods: no stepwise
    # precession (it used to report -0.0098 deg per "cycle" over 49 of them, with no warning)
    from swingspring_mj import SpringParams

    for params in (SpringParams(k=30.0), SpringParams.with_tuning(1.2)):
        traj = simulate("modulation", PAPER_STATE, params, duration=400.0)
        with pytest.raises(SwingSpringError, match="beat of a detuned spring") as info:
            measure_precession(traj)
        assert f"tuning omega_Z/(2 omega_R) = {params.tuning:.4g}" in str(info.value)
        assert info.value.parameter == "k"


def test_detuned_cli_refuses_in_one_line(capsys):
    argv = ["precession", "--engine", "modulation", "--stiffness", "30", "--duration", "300"]
    assert main(argv) == 2
    _, err = capsys.readouterr()
    assert err.count("\n") == 1 and "detuned" in err and "--stiffness" in err


def test_irregularity_is_relative_with_an_absolute_floor(results):
    from dataclasses import replace

    from swingspring_mj.measure._measure import irregularity

    base = results["modulation"]  # 5 regular steps of 29.96 deg

    def flagged(mean: float, std: float) -> bool:
        return (
            irregularity(replace(base, precession_per_cycle_deg=mean, step_std_deg=std), "x")
            is not None
        )

    assert not flagged(29.96, 2e-4)  # the paper's case: regular
    assert flagged(0.1, 0.05)  # half the step: irregular (the old 1-deg rule missed it)
    assert not flagged(0.1, 0.02)  # a fifth: below IRREGULAR_STEP_REL = 0.25
    assert flagged(179.0, 0.5)  # 179 deg is a turn of -1 deg: scatter half of it
    assert not flagged(0.0, 0.005)  # steps near zero: below the 0.01 deg floor is noise
    assert flagged(0.0, 0.02)
    assert irregularity(replace(base, n_cycles=1, step_std_deg=float("nan")), "x") is None


def test_detuned_by_ten_percent_is_a_regular_beat():
    # tuning 0.9: the beat (10.0 s) just passes the floor. Its steps used to scatter by more
    # than their mean (-0.014 +- 0.015 deg: the plateaus were read up to half a sample from the
    # maxima); read at the maxima they are regular, -0.0133 +- 0.0014 deg over 58 cycles, so
    # no "irregular" warning (issue 20: irregular only for irregular cycles)
    import warnings

    from swingspring_mj import SpringParams
    from swingspring_mj.measure._measure import IrregularPrecessionWarning

    traj = simulate("modulation", PAPER_STATE, SpringParams.with_tuning(0.9), duration=600.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", IrregularPrecessionWarning)
        res = measure_precession(traj)
    assert res.step_std_deg < 0.25 * abs(res.precession_per_cycle_deg)
    assert res.modulation_period_s == pytest.approx(10.02, abs=0.01)


H0_STATE = (0.006, 0.0, 0.0, 0.0, 0.00489, 0.0754)  # a0 real, b0 and c0 imaginary: H = 0


def _state(z0: float):
    from swingspring_mj import InitialState

    x, y, _, vx, vy, vz = H0_STATE
    return InitialState((x, y, z0), (vx, vy, vz))


def test_sense_near_ninety_degrees_is_flagged():
    import warnings

    from swingspring_mj.measure import AmbiguousSenseWarning
    from swingspring_mj.theory import closed_form_solution

    # H ~ 3e-11: the closed form turns by +89.992 deg in a 0.005 s burst, far shorter than a
    # swing; the path's conic fit follows it the other way (-90.008 deg) at any sampling
    state = _state(1e-6)
    sol = closed_form_solution(state, PAPER_PARAMS)
    assert math.degrees(sol.precession_per_period) == pytest.approx(89.9917, abs=1e-3)
    traj = simulate("modulation", state, duration=420.0)
    with pytest.warns(AmbiguousSenseWarning, match=r"0\.00512 s.*azimuth source 'ellipse'"):
        conic = measure_precession(traj)
    assert conic.precession_per_cycle_deg == pytest.approx(-90.0083, abs=1e-3)  # the wrong sense
    # the envelopes' ellipse at 0.05 s turns by ~80 deg per sample: flagged, with the sampling
    # that follows the burst (a quarter of it)
    with pytest.warns(AmbiguousSenseWarning, match=r"at most every 0\.00128 s"):
        measure_precession(traj, azimuth="ellipse")
    # ... and sampled that finely it follows the burst: the theory's sense, no warning
    fine = simulate("modulation", state, duration=400.0, sample_dt=0.00125)
    with warnings.catch_warnings():
        warnings.simplefilter("error", AmbiguousSenseWarning)
        ell = measure_precession(fine, azimuth="ellipse")
    assert ell.precession_per_cycle_deg == pytest.approx(89.9917, abs=1e-3)
    # H = 0 exactly: the sense is undefined, and said so
    with pytest.warns(AmbiguousSenseWarning, match="sense is undefined"):
        measure_precession(simulate("modulation", _state(0.0), duration=420.0))


def test_resolved_turn_near_ninety_degrees_is_not_flagged():
    import warnings

    from swingspring_mj.measure import AmbiguousSenseWarning

    # the full motion from the H = 0 state turns by 86.25 deg in bursts it resolves (3.3 deg per
    # 0.05 s sample): a step near 90 deg whose sense is known
    traj = simulate("mujoco", _state(0.0), duration=420.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", AmbiguousSenseWarning)
        r = measure_precession(traj)
    assert r.precession_per_cycle_deg == pytest.approx(86.25, abs=0.01)
    assert np.all(r.azimuth_largest_jump_deg < 5.0)


def test_h_zero_theory_reports_the_limit(capsys):
    argv = ["precession", "--engine", "modulation", "--ic", *map(str, H0_STATE), "--json"]
    with pytest.warns(AmbiguousSenseWarning, match="sense is undefined"):
        assert main(argv) == 0
    out, _ = capsys.readouterr()
    theory = json.loads(out)["theory"]
    assert theory["precession_per_cycle_deg"] == 90.0
    assert theory["precession_per_cycle_sense_defined"] is False
    with pytest.warns(AmbiguousSenseWarning, match="sense is undefined"):
        assert main(["precession", "--engine", "modulation", "--ic", *map(str, H0_STATE)]) == 0
    out, _ = capsys.readouterr()
    assert "+90.00000 deg per cycle" in out and "undefined at H = 0" in out


def test_paper_theory_sense_is_defined(runs):
    assert theory_prediction(runs["modulation"])["precession_per_cycle_sense_defined"] is True


def test_azimuth_source_checked_before_the_run(monkeypatch, capsys):
    from swingspring_mj.measure._measure import ENVELOPE_ENGINES, check_azimuth_source

    with pytest.raises(SwingSpringError, match="azimuth source 'ellipse'") as info:
        check_azimuth_source("mujoco", "ellipse")
    assert info.value.parameter == "azimuth" and "azimuth='conic'" not in str(info.value)
    with pytest.raises(SwingSpringError, match="azimuth source 'polar' is unknown"):
        check_azimuth_source("modulation", "polar")
    for engine in ENVELOPE_ENGINES:
        check_azimuth_source(engine, "ellipse")

    def no_run(*args, **kwargs):
        raise AssertionError("the engine ran before the azimuth source was checked")

    monkeypatch.setattr("swingspring_mj._engines.simulate", no_run)
    assert main(["precession", "--azimuth", "ellipse"]) == 2
    _, err = capsys.readouterr()
    assert "azimuth source 'ellipse'" in err and "--azimuth" in err and err.count("\n") == 1


def test_envelope_engines_are_the_engines_with_envelopes():
    from swingspring_mj import ENGINES
    from swingspring_mj.measure._measure import ENVELOPE_ENGINES

    for engine in ENGINES:
        traj = simulate(engine, PAPER_STATE, duration=1.0)
        assert (traj.envelopes is not None) == (engine in ENVELOPE_ENGINES), engine


def test_unresolved_burst_without_theory_gets_a_data_bound():
    # no theory for this source (the engine name of tracked data): an 88-deg burst 0.01 s wide
    # sampled every 0.05 s (the conic fit spreads it over ~4 samples, 23 deg each) is flagged,
    # with an upper bound on its duration from the data: 88 / 22.9 samples of 0.05 s = 0.19 s
    from types import SimpleNamespace

    from scipy.special import erf

    from swingspring_mj.measure._measure import sense_ambiguity
    from swingspring_mj.measure._precession import precession

    w = np.pi

    def synthetic(sigma: float) -> tuple[np.ndarray, ...]:
        # tests/test_precession.synthetic: S modulated over 160 s, 88-deg erf bursts at minima
        t = np.arange(0.0, 1000.0 + 0.025, 0.05)
        S = 0.3 + 0.7 * np.sin(np.pi * t / 160.0) ** 2
        k = np.arange(1, 8)
        bursts = 0.5 * (1.0 + erf((t[:, None] - k[None, :] * 160.0) / sigma)).sum(axis=1)
        z = S * np.exp(1j * np.radians(10.0 + 88.0 * bursts))
        z = z * (np.cos(w * t) + 0.3j * np.sin(w * t))
        return t, z.real, z.imag

    t, x, y = synthetic(0.01)
    result = precession(t, x, y, omega_R=w)
    fake = SimpleNamespace(t=t, engine="tracked", params=PAPER_PARAMS, duration=float(t[-1]))
    text = sense_ambiguity(result, fake)
    assert text is not None and "within 2 deg of 90" in text
    assert "it lasts at most about 0.192 s" in text
    # the same turn spread over 6 s is followed (0.4 deg per sample): no warning
    t, x, y = synthetic(6.0)
    assert sense_ambiguity(precession(t, x, y, omega_R=w), fake) is None
