"""``swingspring monodromy`` and :mod:`swingspring_mj.analysis.monodromy`: the step followed round
the critical value J = H = 0 and beside it, against the theory, and the refusals."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import swingspring_mj as ss
from swingspring_mj.analysis import monodromy as mono
from swingspring_mj.cli import main
from swingspring_mj.cli import monodromy as cli_mono
from swingspring_mj.core._errors import InputError

# a fast configuration: the fewest points, the exact point-mass equations, 3.7 cycles per point
# (two steps: a stated error)
FAST = {"points": mono.MIN_POINTS, "engine": "exact", "duration_cycles": 3.7, "workers": 1}
#: The exact engine follows the second-order theory to 0.013 deg at every point of both loops
#: (measured); the stated tolerance leaves a margin of 4.
STEP_TOLERANCE_DEG = 0.05


@pytest.fixture(scope="module")
def fast_result():
    return mono.compute(**FAST, paths=False)


def test_cli_defaults_agree_with_the_analysis():
    assert cli_mono.DEFAULT_POINTS == mono.DEFAULT_POINTS
    assert cli_mono.DEFAULT_RADIUS == mono.DEFAULT_RADIUS
    assert cli_mono.DEFAULT_CYCLES == mono.DEFAULT_CYCLES


def test_the_rule_realises_the_loop_points_constants_of_motion():
    N = mono.paper_N()
    assert math.sqrt(N) == pytest.approx(0.024787553, rel=1e-6)
    for loop in mono.LOOPS:
        for jc, eta in mono.loop_plane_points(loop, 0.08, 12):
            st = mono.state_at(jc, eta, N, ss.PAPER_PARAMS)
            c = mono.constants_of_motion(st, ss.PAPER_PARAMS)
            assert c["N"] == pytest.approx(N, rel=1e-9)
            assert c["jc"] == pytest.approx(jc, abs=1e-9)
            assert c["eta"] == pytest.approx(eta, abs=1e-9)


def test_lift_follows_modulo_180_and_counts_the_turns():
    # a step decreasing by 30 deg per point, seen modulo 180: one full turn is -360 deg
    true = -30.0 * np.arange(12) + 10.0
    seen = 90.0 - np.mod(90.0 - true, 180.0)
    lifted = mono.lift(seen)
    assert lifted[-1] - lifted[0] == pytest.approx(-360.0)
    np.testing.assert_allclose(lifted[:-1], true)
    # a missing point is skipped
    seen[3] = np.nan
    assert mono.lift(seen)[-1] - mono.lift(seen)[0] == pytest.approx(-360.0)


def test_the_theory_predicts_monodromy_number_minus_one_round_the_critical_value(fast_result):
    around, beside = fast_result.loops["around"], fast_result.loops["beside"]
    assert around.monodromy_number == -1
    assert around.theory_change_deg == pytest.approx(-360.0, abs=1e-9)
    assert around.second_order_change_deg == pytest.approx(-360.0, abs=1e-9)
    assert beside.monodromy_number == 0
    assert beside.theory_change_deg == pytest.approx(0.0, abs=1e-9)


def test_the_exact_engine_shows_the_monodromy_and_follows_the_second_order_theory(fast_result):
    around, beside = fast_result.loops["around"], fast_result.loops["beside"]
    # the change round a loop is a multiple of 180 deg; a step off by 1 deg would not change it,
    # so the tolerance of 1 deg is the and the per-point check below is the sharp one
    assert around.change_deg == pytest.approx(around.theory_change_deg, abs=1.0)
    assert beside.change_deg == pytest.approx(0.0, abs=1.0)
    for loop in (around, beside):
        assert all(p.error is None for p in loop.points)
        assert np.max(np.abs(loop.deviations_deg)) < STEP_TOLERANCE_DEG
        # the lifted measured steps lie on the second-order lift, point by point
        np.testing.assert_allclose(loop.lifted_deg, loop.second_lifted_deg, atol=STEP_TOLERANCE_DEG)


def test_the_steps_are_within_their_stated_errors_including_the_theorys(fast_result):
    # the second order's own error, measured at other amplitudes and carried over as N^1
    te = fast_result.params["theory_error"]
    assert te["applies"] and 1.9 < te["exponent_q"] < 2.1
    for loop in fast_result.loops.values():
        se = loop.stated_error()
        assert se["of"] == mono.MIN_POINTS and se["all_met"]
        # the sharp check: once the next-order estimate is added the residual is 1e-4 deg
        assert se["max_abs_residual_after_next_order_deg"] < 1e-3
        for p in loop.points:
            # the theory's error is the deviation's size here (the exact engine has no other)
            assert p.theory_step_error_deg == pytest.approx(
                abs(p.step_deg - p.second_order_step_deg), abs=1e-3
            )
            assert p.as_dict()["within_stated_error"] is True


def test_a_rule_that_ignores_the_theorys_error_would_fail(fast_result):
    # without theory_step_error the 0.01 deg deviations are tens of step errors: the check
    # above is not empty
    ratios = [
        abs(p.step_deg - p.second_order_step_deg) / p.step_stderr_deg
        for loop in fast_result.loops.values()
        for p in loop.points
        if p.step_stderr_deg > 0
    ]
    assert max(ratios) > 10 * mono.STATED_ERROR_K


def test_the_theory_error_is_carried_by_the_measured_power_and_a_failed_reference_dropped():
    f = mono.ERROR_SCALE_FACTOR
    c = np.array([0.01, -0.004, 0.002, 0.008])
    lo, hi = c / f**2, c * f**2  # an O(N) error seen at N/2 and 2N
    hi[3] = -89.9  # a step near 90 deg read with the other sense
    est, err, q = mono._carry(lo, hi, f)
    assert q == pytest.approx(2.0)
    np.testing.assert_allclose(est, c)
    np.testing.assert_allclose(err[:3], np.abs(c[:3]))
    assert err[3] == pytest.approx(2 * abs(c[3]))  # the other reference alone, doubled


@pytest.mark.parametrize("scale", [0.0, -1.0, math.nan, 9.0])
def test_a_bad_amplitude_scale_is_refused(scale):
    with pytest.raises(InputError, match="scale"):
        mono.check_scale(scale)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"radius": 0.0}, "reaches the critical value"),
        ({"radius": -0.05}, "reaches the critical value"),
        ({"radius": math.nan}, "reaches the critical value"),
        ({"radius": 0.19}, "outside the physical region"),
        ({"points": 4}, ">= 12"),
        ({"points": 11}, ">= 12"),
        ({"duration_cycles": 2.0}, "longer than the run"),
        ({"engine": "nope"}, "not known"),
    ],
)
def test_bad_loops_are_refused_before_any_run(kwargs, match):
    args = {**FAST, **kwargs}
    with pytest.raises(InputError, match=match):
        mono.compute(**args)


def test_a_loop_whose_step_turns_too_fast_between_points_is_refused():
    # 8 points round the critical value: the closed-form step changes by 79 deg between the two
    # points beside H = 0, too much to be followed modulo 180 deg
    N = mono.paper_N()
    steps = []
    for jc, eta in mono.loop_plane_points("around", mono.DEFAULT_RADIUS, 8):
        st = mono.state_at(jc, eta, N, ss.PAPER_PARAMS)
        steps.append(
            math.degrees(ss.theory.closed_form_solution(st, ss.PAPER_PARAMS).precession_per_period)
        )
    with pytest.raises(InputError, match="give more points"):
        mono._check_gaps("around", np.array(steps), 8)


@pytest.mark.parametrize(
    ("flags", "match"),
    [
        (["--radius", "0"], "critical value"),
        (["--radius", "0.3"], "physical region"),
        (["--points", "3"], "too few"),
        (["--duration-cycles", "1"], "longer than the run"),
    ],
)
def test_cli_refusals_are_one_line_with_exit_2(tmp_path, capsys, flags, match):
    code = main(["monodromy", *flags, "--out", str(tmp_path / "m.png")])
    err = capsys.readouterr().err
    assert code == 2
    assert match in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "m.png").exists()


def test_cli_json_schema_and_resume(tmp_path, capsys):
    out = tmp_path / "m.png"
    argv = ["monodromy", "--points", "12", "--engine", "modulation2", "--duration-cycles", "2.7"]
    argv += ["--workers", "1", "--out", str(out), "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert out.exists() and set(data) >= {"params", "loops"}
    for name in ("around", "beside"):
        loop = data["loops"][name]
        assert {"change_deg", "theory_change_deg", "points"} <= set(loop)
        assert len(loop["points"]) == 12
        for p in loop["points"]:
            assert len(p["state"]) == 6
            for key in ("jc", "h", "step_deg", "step_stderr_deg", "theory_step_deg"):
                assert key in p
            assert "second_order_step_deg" in p
            assert p["theory_step_error_deg"] > 0 and "within_stated_error" in p
    assert "rule" in data["params"]["theory_error"]
    assert data["loops"]["around"]["change_deg"] == pytest.approx(-360.0, abs=1.0)
    assert data["loops"]["beside"]["change_deg"] == pytest.approx(0.0, abs=1.0)
    saved = sorted((tmp_path / "m.png.runs").glob("*.json"))
    assert len(saved) == 24 + 2 * 24  # the points, and the theory error's exact runs at 2 scales
    # a rerun takes every point from the store (same numbers)
    assert main([*argv, "--force"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["loops"] == data["loops"]


@pytest.mark.slow
def test_mujoco_loops_follow_the_second_order_theory(tmp_path):
    res = mono.compute(points=mono.MIN_POINTS, engine="mujoco", paths=False)
    for loop in res.loops.values():
        assert np.nanmax(np.abs(loop.deviations_deg)) < 0.05
    assert res.loops["around"].change_deg == pytest.approx(-360.0, abs=1.0)
    assert res.loops["beside"].change_deg == pytest.approx(0.0, abs=1.0)


def test_a_real_spring_on_an_engine_without_one_is_refused(tmp_path, capsys):
    argv = [
        "monodromy",
        "--engine",
        "exact",
        "--bob-radius",
        "0.03",
        "--out",
        str(tmp_path / "m.png"),
    ]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "mujoco engine only" in err and len(err.strip().splitlines()) == 1


def test_retune_without_a_real_spring_is_refused(tmp_path, capsys):
    assert main(["monodromy", "--retune", "--out", str(tmp_path / "m.png")]) == 2
    err = capsys.readouterr().err
    assert "no real-spring option" in err and len(err.strip().splitlines()) == 1


def test_the_retuned_real_spring_is_resonant():
    opts = ss.SpringOptions(spring_mass_kg=0.02, segments=2, bob_radius_m=0.03)
    tuned = mono.retuned(opts)
    assert tuned.tuning_ratio == pytest.approx(1.0, abs=1e-9)
    assert tuned.stiffness_n_per_m == ss.PAPER_PARAMS.k
    assert tuned.bob_mass_kg == pytest.approx(0.99048, abs=1e-5)


def test_one_helper_maps_the_spring_options_to_the_tune_keywords():
    import dataclasses
    import inspect

    from swingspring_mj.core._tune import tune, tune_keywords

    opts = ss.SpringOptions(
        spring_mass_kg=0.05,
        segments=3,
        bob_radius_m=0.02,
        bob_shape="cylinder",
        bob_height_m=0.04,
        coil_radius_m=0.015,
        bending_stiffness_nm_per_rad=0.001,
    )
    kw = tune_keywords(opts)
    # every option that tune() takes, and only those, with the option's own value
    shared = {f.name for f in dataclasses.fields(ss.SpringOptions)} & set(
        inspect.signature(tune).parameters
    )
    assert set(kw) == shared
    assert all(kw[name] == getattr(opts, name) for name in kw)


def test_the_table_claims_the_stated_errors_only_for_the_theorys_spring(fast_result, capsys):
    # the theory is the paper's point mass: a file's or a real spring's loops differ from it by
    # their own physics, and "within stated errors: 0 of 12, largest ratio 395" read like a
    # failed check (session 9's audit)
    cli_mono._print_table(fast_result)
    out = capsys.readouterr().out
    assert out.count("within stated errors (|step - second order|") == 2
    assert "not claimed" not in out
    spring = {**fast_result.params["run_spring"], "k": 40.0}
    other = mono.MonodromyResult(
        params={**fast_result.params, "run_spring": spring}, loops=fast_result.loops
    )
    cli_mono._print_table(other)
    out = capsys.readouterr().out
    assert out.count("within stated errors: not claimed") == 2 and "k = 40 N/m" in out
