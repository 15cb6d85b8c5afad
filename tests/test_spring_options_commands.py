"""The real-spring options on the commands that issue 13 left without them: ``precession-map``
(the spot checks run the real spring, the map stays the point-mass closed form), ``reproduce``
(refuses them, naming the paper's idealisation and what to use instead) and ``info`` (the real
spring's small-oscillation frequencies, tuning, rest length and node masses).

Every physical number is checked against something independent of the model it comes from:
the detuned modulation equations, the physical pendulum, the continuum coil, ``tune``.
"""

from __future__ import annotations

import json
import math

import pytest
from reference import FIRST_ORDER_STEP_DEG
from scipy.optimize import brentq

import swingspring_mj as ss
from swingspring_mj import SpringOptions, cli
from swingspring_mj.analysis import precession_map as pm

K = 4.0 * math.pi**2
G = math.pi**2
L0 = 0.75


def run(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_refusal(code: int, err: str) -> None:
    assert code == 2
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err
    assert err.startswith("swingspring: error: ")


# ---------------------------------------------------------------------------- precession-map
BOB_RADIUS = 0.05


def test_map_spot_checks_run_the_real_spring(tmp_path, capsys):
    # One spot check (Jc, h) = (0.253, 0.242) at sqrt(N) = 0.015 m, 524 s of MuJoCo on a
    # point-mass spring with a 5 cm spherical bob. The finite bob slows the swing (a physical
    # pendulum, omega_R^2 = g l / (l^2 + I/m)) and so detunes the paper's spring; its effect on
    # the step is predicted independently of MuJoCo by the modulation equations of a point-mass
    # spring with the same detuning (omega_Z / 2 omega_R the real spring's). Measured: MuJoCo
    # 59.964 deg, detuned modulation 59.709 deg (0.26 deg apart: the amplitude's O(sqrt(N)/l)
    # departure, 0.30 deg at this point for the point mass, and the bob's rotary coupling,
    # O(I / m l^2) = 1e-3 relative), the point-mass theory 71.742 deg: an effect of -11.8 deg.
    # The tolerance is the map's 0.5 deg for the amplitude's departure; the effect is 24x it.
    out = tmp_path / "map.png"
    argv = ["precession-map", "--out", out, "--grid", 4, "--spot-checks", 1]
    code, text, err = run(capsys, *argv, "--bob-radius", BOB_RADIUS, "--json")
    assert code == 0, err
    data = json.loads(text)
    assert data["spring_options"]["bob_radius_m"] == BOB_RADIUS
    assert SpringOptions(**data["spring_options"]) == SpringOptions(bob_radius_m=BOB_RADIUS)
    assert "point-mass closed form" in data["map_model"]
    assert "real spring" in data["spot_model"] and "no tolerance" in data["spot_model"]
    assert data["spot_tolerance_deg"] is None  # the point mass's tolerance is not claimed
    (check,) = data["spot_checks"]
    assert check["error"] is None
    state = ss.InitialState.from_array(check["ic"])
    params = ss.PAPER_PARAMS
    # the theory column is the point-mass closed form, as without options
    sol = ss.theory.closed_form_solution(state, params)
    assert check["theory_deg"] == pytest.approx(math.degrees(sol.precession_per_period), abs=1e-9)
    # the real spring, predicted by the detuned modulation equations (no MuJoCo)
    inertia = 0.4 * params.m * BOB_RADIUS**2
    omega_r = math.sqrt(params.g * params.l / (params.l**2 + inertia / params.m))
    omega_z = math.sqrt(params.k / params.m)
    tuning = omega_z / (2.0 * omega_r)
    detuned = ss.SpringParams(
        m=params.m, l=params.l, g=params.g, k=params.m * (2 * math.pi * tuning) ** 2
    )
    traj = ss.simulate("modulation", state, detuned, duration=check["duration_s"])
    predicted = ss.measure_precession(traj).precession_per_cycle_deg
    assert check["mujoco_deg"] == pytest.approx(predicted, abs=pm.SPOT_TOLERANCE_DEG)
    effect = check["mujoco_deg"] - check["theory_deg"]
    assert effect < -20 * pm.SPOT_TOLERANCE_DEG  # the options reached the model
    assert check["difference_deg"] == pytest.approx(effect, abs=1e-9)

    # the table says the same in words (the run is cached in this process)
    code, text, err = run(capsys, *argv, "--bob-radius", BOB_RADIUS, "--force")
    assert code == 0, err
    assert "map: the point-mass closed form" in text
    assert "real spring (bob radius 0.05 m" in text and "no tolerance claimed" in text
    assert f"{check['mujoco_deg']:+13.4f}" in text


def test_map_without_options_is_the_point_mass(tmp_path, capsys):
    code, text, err = run(
        capsys, "precession-map", "--out", tmp_path / "m.png", "--grid", 4, "--spot-checks", 0,
        "--json",
    )  # fmt: skip
    assert code == 0, err
    data = json.loads(text)
    assert data["spring_options"] is None
    assert data["spot_tolerance_deg"] == pm.SPOT_TOLERANCE_DEG
    assert "point mass" in data["spot_model"]
    assert data["paper_point"]["theta_deg"] == pytest.approx(FIRST_ORDER_STEP_DEG, abs=1e-4)


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--spring-mass", -1], "--spring-mass"),
        (["--spring-mass", "nan"], "--spring-mass"),
        (["--segments", 3], "--spring-mass"),
        (["--air"], "--bob-radius"),
        (["--bob-radius", 0.6], "--bob-radius"),
        (["--spring-mass", 10], "cannot hang"),
        (["--bob-radius", 0.03, "--damping", "inf"], "--damping"),
        # a 10 g coil in 16 segments: its fastest mode (2000 rad/s) needs dt <= 0.9 ms (the
        # default fits the step to it; a step given is checked)
        (
            ["--spring-mass", 0.01, "--dt", 0.00125, "--spot-checks", 1],
            "too coarse for the fastest",
        ),
        (
            ["--bob-radius", 0.05, "--dt", 0.0007, "--spot-checks", 1],
            "e.g. 0.000625 s (set with --dt)",
        ),
        (["--dt", -1, "--spot-checks", 1], "--dt"),
        (["--dt", 0.001], "add --spot-checks N or drop --dt"),  # the map alone has no step
    ],
)
def test_map_refuses_bad_spring_options_before_any_run(tmp_path, capsys, argv, words):
    out = tmp_path / "m.png"
    code, _, err = run(capsys, "precession-map", "--out", out, "--grid", 4, *argv)
    assert_one_line_refusal(code, err)
    assert words in err
    assert not out.exists()


def test_map_library_takes_the_options_and_refuses_a_wrong_type():
    with pytest.raises(ss.SwingSpringError, match="SpringOptions") as info:
        pm.run_spot_checks([(0.3, 0.5)], options={"bob_radius_m": 0.05})
    assert info.value.parameter == "options"
    # the default options are the point mass: the tolerance is stated
    data = pm.compute(grid=4, spot_checks=0, options=SpringOptions())
    assert data.spring_options is None and data.spot_tolerance_deg == pm.SPOT_TOLERANCE_DEG


# ---------------------------------------------------------------------------- reproduce
@pytest.mark.parametrize(
    "argv",
    [
        ["--spring-mass", 0.1],
        ["--bob-radius", 0.03, "--air"],
        ["--damping", 0.01],
        ["--segments", 4],
        ["--spring-mass", -1],  # a bad value is refused too, not ignored
    ],
)
def test_reproduce_refuses_a_real_spring_with_the_reason_and_the_way(tmp_path, capsys, argv):
    out = tmp_path / "results"
    code, text, err = run(capsys, "reproduce", "--quick", "--out", out, *argv)
    assert_one_line_refusal(code, err)
    assert "paper's idealisation" in err and "point mass on a massless, lossless spring" in err
    flags = " ".join(str(a) for a in argv)
    assert f"swingspring compare {flags}" in err and f"swingspring precession {flags}" in err
    assert text == "" and not out.exists()  # refused before any work


def test_reproduce_help_says_the_options_are_refused(capsys):
    with pytest.raises(SystemExit):
        cli.main(["reproduce", "--help"])
    text = capsys.readouterr().out
    assert "refused" in text and "--spring-mass" in text
    assert "--air-density" not in text  # parsed, not offered


# ---------------------------------------------------------------------------- info
def info_json(capsys, *argv) -> dict:
    code, out, err = run(capsys, "info", *argv, "--json")
    assert code == 0, err
    return json.loads(out)


def continuum_omega(k: float, m: float, spring_mass: float) -> float:
    """Vertical mode of a uniform coil with a tip mass: ``beta tan(beta) = M/m``,
    ``omega = beta sqrt(k/M)`` (written here independently of the library)."""
    ratio = spring_mass / m
    beta = brentq(lambda b: b * math.tan(b) - ratio, 1e-9, math.pi / 2 - 1e-9, xtol=1e-15)
    return beta * math.sqrt(k / spring_mass)


def test_info_without_options_is_unchanged(capsys):
    code, plain, _ = run(capsys, "info")
    assert code == 0 and "real spring" not in plain
    # an option at its default value is the point mass: the same table
    code, same, _ = run(capsys, "info", "--spring-mass", 0, "--segments", 1)
    assert code == 0 and same == plain
    data = info_json(capsys)
    assert data["real_spring"] is None
    assert data["params"] == ss.PAPER_PARAMS.as_dict()
    assert data["derived"]["tuning"] == pytest.approx(1.0, abs=1e-15)
    assert data["invariants"]["H"] == pytest.approx(4.02926e-07, rel=1e-5)


def test_info_frequencies_are_tunes_and_the_continuums(capsys):
    spring_mass = 0.1
    code, out, err = run(
        capsys, "tune", "--stiffness", K, "--rest-length", L0, "--gravity", G,
        "--spring-mass", spring_mass, "--json",
    )  # fmt: skip
    assert code == 0, err
    tuned = json.loads(out)
    m, l = tuned["bob_mass_kg"], tuned["equilibrium_length_m"]
    real = info_json(
        capsys, "--mass", repr(m), "--length", repr(l), "--gravity", repr(G), "--stiffness",
        repr(K), "--spring-mass", spring_mass,
    )["real_spring"]  # fmt: skip
    # the same linearised model as tune's (same spring to the last digit: rounding only)
    assert real["swing_frequency_hz"] == pytest.approx(tuned["swing_frequency_hz"], rel=1e-12)
    assert real["bounce_frequency_hz"] == pytest.approx(tuned["bounce_frequency_hz"], rel=1e-12)
    assert real["tuning_ratio"] == pytest.approx(1.0, abs=1e-9)  # tune's root tolerance
    assert real["swing_rad_s"] == pytest.approx(2 * math.pi * real["swing_frequency_hz"])
    # the bounce against the continuum coil: the 16-segment chain is within 5e-4 of it
    # (O(1/n^2); 7e-5 measured at M/m = 0.25, tests/test_real_spring.py)
    assert real["bounce_rad_s"] == pytest.approx(continuum_omega(K, m, spring_mass), rel=5e-4)
    # the geometry: the rest length tune started from, the trapezoid rule of the coil's mass
    assert real["rest_length_m"] == pytest.approx(L0, rel=1e-12)
    assert real["equilibrium_length_m"] == l
    assert real["nodes"] == 16
    assert real["node_mass_inner_kg"] == pytest.approx(spring_mass / 16, rel=1e-15)
    assert real["node_mass_bob_kg"] == pytest.approx(m + spring_mass / 32, rel=1e-15)
    assert real["moving_mass_kg"] == pytest.approx(m + spring_mass * (1 - 1 / 32), rel=1e-14)
    assert real["coil_mass_at_pivot_kg"] == pytest.approx(spring_mass / 32, rel=1e-15)
    assert real["spring_options"]["spring_mass_kg"] == spring_mass
    # the equivalent point mass swings at g / l and bounces at k / m as the real spring does
    eq = real["equivalent_point_mass"]
    assert math.sqrt(eq["g"] / eq["l"]) == pytest.approx(real["swing_rad_s"], rel=1e-13)
    assert math.sqrt(eq["k"] / eq["m"]) == pytest.approx(real["bounce_rad_s"], rel=1e-13)
    # the coil lowers the bounce: without it the tuned (lighter) bob would bounce too fast
    assert real["point_mass_tuning_ratio"] > 1.01


def test_info_finite_bob_is_the_physical_pendulum(capsys):
    r = 0.05
    code, text, err = run(capsys, "info", "--bob-radius", r, "--air")
    assert code == 0, err
    for words in ("real spring (MuJoCo model: bob radius 0.05 m", "swing", "bounce", "tuning"):
        assert words in text
    real = info_json(capsys, "--bob-radius", r, "--air")["real_spring"]
    p = ss.PAPER_PARAMS
    # omega^2 = g l / (l^2 + I/m), I = 2/5 m r^2; the finite differences of the linearisation
    # are good to ~1e-10 relative (core/_tune.py)
    exact = math.sqrt(p.g * p.l / (p.l**2 + 0.4 * r**2))
    assert real["swing_rad_s"] == pytest.approx(exact, rel=1e-8)
    # the bounce of a point-mass spring is untouched by the bob's size; air acts on velocities
    # and does not enter the modes
    assert real["bounce_rad_s"] == pytest.approx(p.omega_Z, rel=1e-8)
    assert real["tuning_ratio"] == pytest.approx(p.omega_Z / (2 * exact), rel=1e-8)
    assert real["nodes"] == 1 and real["node_mass_inner_kg"] is None
    assert real["spring_options"]["air_density_kg_m3"] == 1.204


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--spring-mass", -1], "--spring-mass"),
        (["--spring-mass", "nan"], "--spring-mass"),
        (["--segments", 3], "--spring-mass"),
        (["--spring-mass", 0.1, "--segments", 1000], "--segments"),
        (["--air"], "--bob-radius"),
        (["--spring-mass", 10], "cannot hang"),
        (["--spring-mass", 0.1, "--coil-radius", 0], "--coil-radius"),
        (["--bob-radius", 0.6], "--bob-radius"),
    ],
)
def test_info_refuses_bad_spring_options(capsys, argv, words):
    code, out, err = run(capsys, "info", *argv)
    assert_one_line_refusal(code, err)
    assert words in err and out == ""


def test_map_leaves_a_light_coils_step_to_the_default():
    # without --dt a segmented coil's step is fitted to its fastest mode when it runs, so the
    # check before the runs refuses only a step that was given
    coil = SpringOptions(spring_mass_kg=0.01, segments=16)
    assert pm._real_spring(coil, ss.PAPER_PARAMS) is coil
    with pytest.raises(ss.SwingSpringError, match="too coarse") as info:
        pm._real_spring(coil, ss.PAPER_PARAMS, dt=0.00125)
    assert info.value.parameter == "dt"
