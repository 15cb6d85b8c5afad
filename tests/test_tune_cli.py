"""``swingspring tune`` and the real-spring options of the commands: the point-mass answer, a
massive coil against the continuum equation, the JSON keys, and bad values refused with the
flag named (exit 2, no traceback)."""

from __future__ import annotations

import json
import math
import shlex

import numpy as np
import pytest
from scipy.optimize import brentq

from swingspring_mj import PAPER_PARAMS, PAPER_STATE, cli

K = 4.0 * math.pi**2
L0 = 0.75
G = math.pi**2


def run(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def tune_json(capsys, *argv) -> dict:
    code, out, err = run(capsys, "tune", *argv, "--json")
    assert code == 0, err
    return json.loads(out)


def continuum_omega(k: float, m: float, spring_mass: float) -> float:
    """The vertical mode of a uniform coil with a tip mass: the lowest root of
    ``beta tan(beta) = M/m``, ``omega = beta sqrt(k/M)`` (written here independently)."""
    ratio = spring_mass / m
    beta = brentq(lambda b: b * math.tan(b) - ratio, 1e-9, math.pi / 2 - 1e-9, xtol=1e-15)
    return beta * math.sqrt(k / spring_mass)


def test_point_mass_answer_is_k_l0_over_3g(capsys):
    res = tune_json(capsys, "--stiffness", K, "--rest-length", L0, "--gravity", G)
    exact = K * L0 / (3.0 * G)
    assert res["point_mass_bob_mass_kg"] == pytest.approx(exact, rel=1e-15)
    # a massless coil and a point bob: the MuJoCo model's answer is the paper's
    assert res["bob_mass_kg"] == pytest.approx(exact, rel=1e-9)
    assert res["swing_frequency_hz"] == pytest.approx(0.5, rel=1e-9)
    assert res["bounce_frequency_hz"] == pytest.approx(1.0, rel=1e-9)
    assert res["tuning_ratio"] == pytest.approx(1.0, abs=1e-9)
    # d(tuning)/dm = -3/8 per kg for the paper's spring
    assert res["ratio_per_gram"] == pytest.approx(-3.75e-4, rel=1e-4)


@pytest.mark.parametrize("spring_mass", [0.1, 0.3])
def test_massive_coil_matches_the_continuum_at_the_tuned_frequencies(capsys, spring_mass):
    res = tune_json(
        capsys, "--stiffness", K, "--rest-length", L0, "--gravity", G, "--spring-mass", spring_mass
    )
    assert res["segments"] == 16
    m = res["bob_mass_kg"]
    bounce = 2.0 * math.pi * res["bounce_frequency_hz"]
    # the target: within 0.05 % of the continuum at n = 16
    assert bounce == pytest.approx(continuum_omega(K, m, spring_mass), rel=5e-4)
    # and resonant: the bounce at twice the swing
    assert res["bounce_frequency_hz"] == pytest.approx(2.0 * res["swing_frequency_hz"], rel=1e-9)
    # the coil lightens the bob: m + M/2 close to the point-mass answer, not m itself
    assert m < res["point_mass_bob_mass_kg"]
    assert m + 0.5 * spring_mass == pytest.approx(res["point_mass_bob_mass_kg"], rel=2e-3)


def test_json_keys_and_the_ready_command(capsys):
    res = tune_json(
        capsys,
        "--stiffness",
        K,
        "--rest-length",
        L0,
        "--spring-mass",
        0.05,
        "--segments",
        4,
        "--bob-radius",
        0.03,
    )
    for key in (
        "bob_mass_kg",
        "point_mass_bob_mass_kg",
        "swing_frequency_hz",
        "bounce_frequency_hz",
        "tuning_ratio",
        "ratio_per_gram",
        "stiffness_n_per_m",
        "rest_length_m",
        "spring_mass_kg",
        "gravity_m_s2",
        "segments",
        "bob_radius_m",
        "simulate_command",
    ):
        assert key in res
    assert res["segments"] == 4 and res["bob_radius_m"] == 0.03
    words = shlex.split(res["simulate_command"])
    assert words[:2] == ["swingspring", "simulate"]
    assert float(words[words.index("--mass") + 1]) == pytest.approx(res["bob_mass_kg"], rel=1e-9)
    assert "--spring-mass" in words and "--bob-radius" in words


def test_solving_for_the_stiffness_inverts(capsys):
    first = tune_json(capsys, "--stiffness", K, "--rest-length", L0, "--spring-mass", 0.1)
    back = tune_json(
        capsys, "--bob-mass", first["bob_mass_kg"], "--rest-length", L0, "--spring-mass", 0.1
    )
    assert back["solved_for"] == "stiffness"
    assert back["stiffness_n_per_m"] == pytest.approx(K, rel=1e-8)


def test_text_output_names_everything(capsys):
    code, out, err = run(capsys, "tune", "--stiffness", K, "--rest-length", L0, "--gravity", G)
    assert code == 0, err
    for word in ("bob mass", "point mass", "swing", "bounce", "tuning", "per gram", "simulate"):
        assert word in out


@pytest.mark.parametrize(
    ("argv", "flag"),
    [
        (["--stiffness", K, "--rest-length", -1], "--rest-length"),
        (["--stiffness", "nan", "--rest-length", L0], "--stiffness"),
        (["--stiffness", 0, "--rest-length", L0], "--stiffness"),
        (["--bob-mass", -2, "--rest-length", L0], "--bob-mass"),
        (["--stiffness", K, "--rest-length", L0, "--gravity", "inf"], "--gravity"),
        (["--stiffness", K, "--rest-length", L0, "--spring-mass", -0.1], "--spring-mass"),
        (
            ["--stiffness", K, "--rest-length", L0, "--spring-mass", 0.1, "--segments", 0],
            "--segments",
        ),
        (["--stiffness", K, "--rest-length", L0, "--segments", 4], "--spring-mass"),
        (["--stiffness", K, "--rest-length", L0, "--bob-radius", -0.1], "--bob-radius"),
        (
            ["--stiffness", K, "--rest-length", L0, "--bending-stiffness", "nan"],
            "--bending-stiffness",
        ),
        (["--rest-length", L0], "--bob-mass"),
        (["--stiffness", K, "--bob-mass", 1, "--rest-length", L0], "--stiffness"),
    ],
)
def test_bad_values_exit_2_with_the_flag(capsys, argv, flag):
    code, _out, err = run(capsys, "tune", *argv)
    assert code == 2
    assert flag in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


# ------------------------------------------------------- the real-spring options of the commands
@pytest.mark.parametrize(
    ("argv", "flag"),
    [
        (["--spring-mass", -1], "--spring-mass"),
        (["--spring-mass", 0.1, "--segments", 1000], "--segments"),
        (["--air"], "--bob-radius"),
        (["--bob-radius", 0.03, "--air-density", -1], "--air-density"),
        (["--bob-radius", 0.03, "--air-viscosity", "nan"], "--air-viscosity"),
        (["--damping", "inf"], "--damping"),
        (["--spring-mass", 0.1, "--coil-radius", 0], "--coil-radius"),
        (["--bob-radius", 0.03, "--bob-shape", "cylinder", "--bob-height", -1], "--bob-height"),
        (["--engine", "exact", "--spring-mass", 0.1], "--engine"),
    ],
)
@pytest.mark.parametrize("command", ["simulate", "precession", "compare"])
def test_bad_spring_options_exit_2_before_any_run(tmp_path, capsys, command, argv, flag):
    extra = ["--out", tmp_path / "t.npz"] if command == "simulate" else []
    if command == "compare" and "--engine" in argv:
        pytest.skip("compare runs mujoco with the options and the others as a point mass")
    code, _out, err = run(capsys, command, "--duration", 10, *argv, *extra)
    assert code == 2
    assert flag in err and "Traceback" not in err
    assert not (tmp_path / "t.npz").exists()


def test_other_engines_are_refused_with_one_line(tmp_path, capsys):
    code, _out, err = run(
        capsys, "simulate", "--engine", "cubic", "--spring-mass", 0.1, "--segments", 4,
        "--duration", 10, "--out", tmp_path / "t.npz",
    )  # fmt: skip
    assert code == 2
    assert "the cubic engine models the point-mass spring" in err
    assert "spring mass 0.1 kg, 4 segments" in err and "need the mujoco engine" in err


def test_simulate_runs_the_real_spring(tmp_path, capsys):
    out_file = tmp_path / "real.npz"
    code, out, err = run(
        capsys, "simulate", "--spring-mass", 0.05, "--segments", 4, "--bob-radius", 0.03,
        "--air", "--damping", 0.01, "--duration", 20, "--out", out_file,
    )  # fmt: skip
    assert code == 0, err
    assert "real spring" in out and "standard" not in err
    with np.load(out_file, allow_pickle=False) as f:
        assert f["pos"].shape == (401, 3)


def test_precession_json_of_a_real_spring(capsys):
    code, out, err = run(
        capsys, "precession", "--spring-mass", 0.002, "--segments", 2, "--duration", 400, "--json"
    )
    assert code == 0, err
    report = json.loads(out)
    assert report["spring_options"]["spring_mass_kg"] == 0.002
    assert report["spring_options"]["segments"] == 2
    # a light coil at the point-mass tuning: still the stepwise precession
    assert report["cycles"] >= 1


def test_compare_runs_mujoco_real_and_the_others_as_its_equivalent_point_mass(capsys):
    # A 2 g coil in 2 segments at the point-mass tuning: its own frequencies detune it (the
    # tuning of the linearised model, not 1). exact runs the point mass with those frequencies,
    # which precesses like the coil far more closely than the point mass of the same m, l, k.
    from swingspring_mj import SpringOptions, simulate
    from swingspring_mj.core._tune import small_oscillations
    from swingspring_mj.measure._measure import EQUIVALENT_POINT_MASS, measure_precession

    code, out, err = run(
        capsys, "compare", "--engines", "mujoco", "exact", "--spring-mass", 0.002,
        "--segments", 2, "--duration", 400, "--json",
    )  # fmt: skip
    assert code == 0, err
    res = json.loads(out)
    assert res["mujoco"]["spring_options"]["spring_mass_kg"] == 0.002
    assert res["exact"]["spring_model"] == EQUIVALENT_POINT_MASS
    modes = small_oscillations(PAPER_PARAMS, SpringOptions(spring_mass_kg=0.002, segments=2))
    eq = PAPER_PARAMS.with_frequencies(modes.swing_rad_s, modes.bounce_rad_s)
    assert res["exact"]["params"] == pytest.approx(eq.as_dict(), rel=1e-12)
    real = res["mujoco"]["precession_per_cycle_deg"]
    equivalent = res["exact"]["precession_per_cycle_deg"]
    same_params = measure_precession(
        simulate("exact", PAPER_STATE, PAPER_PARAMS, duration=400.0)
    ).precession_per_cycle_deg
    assert abs(equivalent - real) < 0.1 * abs(same_params - real), (real, equivalent, same_params)
    # what is left is the coil's own effect: small for a 2 g coil at the true length (1.4e-8 m
    # over 400 s; the point mass of length g / omega_R^2 drifted by more than 1e-6 m)
    assert 0.0 < res["exact"]["max_position_error_m"] < 1e-7


def test_a_long_tune_says_its_cost_up_front_and_reports_progress(capsys, monkeypatch):
    # issue 20.7: --segments 256 ran for more than 600 s without a word; here the threshold is
    # lowered so that a 32-segment coil (0.1 s per linearisation) shows the same messages
    from swingspring_mj.cli import main
    from swingspring_mj.cli import tune as tune_cli

    monkeypatch.setattr(tune_cli, "ANNOUNCE_S", 0.0)
    argv = ["tune", "--rest-length", "0.75", "--stiffness", "40", "--spring-mass", "0.1"]
    assert main([*argv, "--segments", "32"]) == 0
    err = capsys.readouterr().err
    assert "tuning a coil of 32 segments takes about" in err
    assert "linearisations of the model of" in err
    assert "tune: linearisation 1 of about 18" in err and "s left" in err
    # below 32 segments nothing is said
    assert main([*argv, "--segments", "8"]) == 0
    assert capsys.readouterr().err == ""


def test_the_linearisation_cost_estimate_grows_with_the_segments():
    from swingspring_mj import SpringParams
    from swingspring_mj.core._tune import linearisation_cost_s
    from swingspring_mj.core.real_spring.options import SpringOptions

    small = linearisation_cost_s(SpringParams(), SpringOptions(spring_mass_kg=0.1, segments=8))
    large = linearisation_cost_s(SpringParams(), SpringOptions(spring_mass_kg=0.1, segments=64))
    assert 0.0 < small < large
