"""``--model FILE.xml``: the spring of an MJCF file, run by the one MuJoCo runner.

A file written by ``swingspring model`` is read back to the parameters and real-spring options
it was written from, and its run is the engine's run of those options *bit for bit* (the same
compiled model from the same state: no tolerance is needed, and any would hide a difference
in what the file holds). A ``swingspring fit --save-model`` file (the point mass with its
losses and the keyframe ``fit_start``) runs with its losses and starts from its keyframe.
Bad files and options that conflict with a file are refused with one line.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import swingspring_mj as ss
from swingspring_mj.cli import main
from swingspring_mj.core._mjcf import model_xml, write_model
from swingspring_mj.core._model_file import load_model_file, run_model_file
from swingspring_mj.core.real_spring.engine import simulate_real_spring
from swingspring_mj.measure._measure import swing_length

LARGE = ss.InitialState(pos=(0.06, 0.0, 0.12), vel=(0.0, 0.0489, 0.0))
"""Ten times the paper's state: a modulation cycle of about 17 s, three cycles in 60 s."""


def _fit_file(path, damping: float = 0.02, linear_drag: float = 1e-3) -> ss.SpringParams:
    """A file as ``swingspring fit --save-model`` writes it (its own builder: the point mass
    with slide damping, fluid drag and the keyframe ``fit_start``), detuned 0.2 %."""
    from swingspring_mj.fit._shooting import fit_spec, spring_params

    shared = np.array([0.5, 1.002, damping, linear_drag, 0.0])
    spec = fit_spec(1.0, 9.81, shared)
    params = spring_params(1.0, 9.81, 0.5, 1.002)
    key = spec.add_key()
    key.name = "fit_start"
    key.qpos, key.qvel = ss.paper_to_qpos_qvel(LARGE.pos, LARGE.vel, params)
    path.write_text(model_xml(spec))
    return params


def _json(capsys, argv) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def _error(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err
    return err


def test_point_file_is_the_engine_bit_for_bit(tmp_path):
    path, _ = write_model(tmp_path / "p.xml")
    mf = load_model_file(path)
    assert (mf.kind, mf.options, mf.params, mf.lossy) == ("point", None, ss.PAPER_PARAMS, False)
    assert mf.start() is ss.PAPER_STATE  # the keyframe "paper" is the paper's state
    run = ss.simulate("mujoco", mf.start(), mf.params, duration=50.0, model_file=mf)
    ref = ss.simulate("mujoco", duration=50.0)
    assert run.settings["model_file"] == str(path)
    for name in ("pos", "vel", "energy", "angular_momentum"):
        assert np.array_equal(getattr(run, name), getattr(ref, name)), name


@pytest.mark.parametrize(
    "options",
    [
        ss.SpringOptions(spring_mass_kg=0.1),  # the 16-segment tendon coil
        ss.SpringOptions.with_standard_air(
            spring_mass_kg=0.1,
            segments=4,
            bob_radius_m=0.03,
            bob_shape="cylinder",
            damping_ns_per_m=0.002,
        ),
        ss.SpringOptions(
            spring_mass_kg=0.05,
            segments=3,
            bending_stiffness_nm_per_rad=0.01,
            coil_radius_m=0.03,
            damping_ns_per_m=0.001,
        ),
        ss.SpringOptions(damping_ns_per_m=0.003),  # losses alone: the one-segment chain
    ],
    ids=["tendons", "cylinder-air", "bending", "damping"],
)
def test_real_file_reads_back_and_runs_bit_for_bit(tmp_path, options):
    params = ss.SpringParams(m=0.9, l=1.1, g=9.81, k=30.0)
    path, _ = write_model(tmp_path / "r.xml", params, options)
    mf = load_model_file(path)
    assert mf.options == options and mf.params == params
    run = run_model_file(mf, duration=4.0).trajectory
    ref = simulate_real_spring(ss.PAPER_STATE, params, options, duration=4.0)
    assert run.own_frequencies == ref.own_frequencies
    assert mf.swing_length == swing_length(params, options)  # the core's copy of the rule
    for name in ("pos", "vel", "energy", "angular_momentum"):
        assert np.array_equal(getattr(run, name), getattr(ref, name)), name


def test_precession_of_files_as_of_the_options(tmp_path, capsys):
    """The acceptance numbers: ``model --out`` then ``precession --model`` gives the step and
    the period of ``precession`` with the same options, bit for bit (short runs here)."""
    point = tmp_path / "p.xml"
    assert main(["model", "--out", str(point)]) == 0
    real = tmp_path / "r.xml"
    opts = ["--spring-mass", "0.1", "--segments", "2", "--bob-radius", "0.03", "--damping", "0.01"]
    assert main(["model", "--out", str(real), *opts]) == 0
    capsys.readouterr()
    for argv, duration in (([], "400"), (opts, "100")):
        path = real if argv else point
        run = ["precession", "--duration", duration, "--json"]
        got = _json(capsys, [*run, "--model", str(path)])
        want = _json(capsys, [*run, *argv])
        for key in ("modulation_period_s", "precession_steps_deg", "theory", "decay"):
            assert got[key] == want[key], key
        assert got["model_file"]["start"] == "keyframe 'paper'"


def test_fit_file_runs_with_its_losses(tmp_path, capsys):
    path = tmp_path / "fit.xml"
    params = _fit_file(path)
    mf = load_model_file(path)
    assert mf.kind == "point" and mf.start_key == "fit_start"
    assert mf.losses["spring_damping_n_s_per_m"] == 0.02 and mf.losses["air_viscosity_pa_s"] > 0
    assert mf.params.omega_Z / mf.params.omega_R == pytest.approx(2 * 1.002, rel=1e-12)
    assert np.allclose(mf.start().pos, LARGE.pos, rtol=0, atol=1e-15)
    out = _json(capsys, ["precession", "--model", str(path), "--duration", "60", "--json"])
    assert out["params"] == params.as_dict()
    assert out["decay"]["decaying"]  # the losses as in the file
    assert 100.0 < out["decay"]["decay_time_s"] < 1000.0
    assert out["model_file"]["losses"]["spring_damping_n_s_per_m"] == 0.02
    # the other engines run the same point mass without losses: no decay
    exact = ["precession", "--model", str(path), "--engine", "exact", "--duration", "60"]
    assert not _json(capsys, [*exact, "--json"])["decay"]["decaying"]
    info = _json(capsys, ["info", "--model", str(path), "--json"])["model_file"]
    assert info["bounce_decay_time_s"] == pytest.approx(2 * 1.0 / 0.02)
    assert info["tuning_ratio"] == pytest.approx(1.002, rel=1e-12)
    assert info["keyframes"] == ["paper", "rest", "fit_start"]


def test_compare_and_info_take_a_real_file(tmp_path, capsys):
    options = ss.SpringOptions(spring_mass_kg=0.1, segments=2, bob_radius_m=0.03)
    path, _ = write_model(tmp_path / "r.xml", ss.PAPER_PARAMS, options)
    info = _json(capsys, ["info", "--model", str(path), "--json"])
    assert info["model_file"]["tuning_ratio"] == info["real_spring"]["tuning_ratio"]
    assert (
        info["model_file"]["equivalent_point_mass"] == info["real_spring"]["equivalent_point_mass"]
    )
    argv = ["compare", "--engines", "mujoco", "exact", "--duration", "40", "--json"]
    argv += ["--ic", *map(str, (*LARGE.pos, *LARGE.vel))]
    got = _json(capsys, [*argv, "--model", str(path)])
    want = _json(capsys, [*argv, "--spring-mass", "0.1", "--segments", "2", "--bob-radius", "0.03"])
    assert got["mujoco"]["model_file"] == str(path)
    for engine in ("mujoco", "exact"):
        for key in ("precession_steps_deg", "max_position_error_m", "params"):
            assert got[engine][key] == want[engine][key], (engine, key)


def test_bad_files_and_conflicts_are_refused(tmp_path, capsys):
    path, _ = write_model(tmp_path / "p.xml")
    text = path.read_text()
    run = ["simulate", "--duration", "1", "--out", str(tmp_path / "x.npz")]
    err = _error(capsys, [*run, "--model", str(path), "--mass", "1"])
    assert "--mass conflicts with --model" in err  # even at the file's own value
    err = _error(capsys, [*run, "--model", str(path), "--spring-mass", "0.1", "--air"])
    assert "--spring-mass, --air conflict with --model" in err
    cases = {
        "nosensor.xml": (text.replace('name="bob_vel"', 'name="v"'), "no sensor 'bob_vel'"),
        "nojoint.xml": (text.replace('name="spring"', 'name="s"'), "nor a coil"),
        "nobob.xml": (text.replace('name="bob"', 'name="b"'), "no body 'bob'"),
        "stiff.xml": (text.replace('stiffness="39.47', 'stiffness="49.47'), "springref"),
        "broken.xml": ("<mujoco><worldbody><body", "MuJoCo cannot read the model file"),
    }
    for name, (content, words) in cases.items():
        bad = tmp_path / name
        bad.write_text(content)
        err = _error(capsys, [*run, "--model", str(bad)])
        assert words in err and name in err, err
    options = ss.SpringOptions(spring_mass_kg=0.1, segments=2)
    real, _ = write_model(tmp_path / "r.xml", ss.PAPER_PARAMS, options)
    edited = tmp_path / "edited.xml"
    edited.write_text(real.read_text().replace('mass="0.05"', 'mass="0.06"', 1))
    assert "not the project's real spring" in _error(capsys, [*run, "--model", str(edited)])
    assert "no keyframe 'nokey'" in _error(capsys, [*run, "--model", str(path), "--key", "nokey"])
    assert "add --model" in _error(capsys, [*run, "--key", "paper"])
    ic = ["--ic", "0.01", "0", "0", "0", "0", "0", "--key", "paper"]
    assert "give one of them" in _error(capsys, [*run, "--model", str(path), *ic])


def test_simulate_from_a_keyframe_and_other_engines(tmp_path, capsys):
    path, _ = write_model(tmp_path / "p.xml", ss.PAPER_PARAMS)
    out = tmp_path / "rest.npz"
    argv = ["simulate", "--model", str(path), "--key", "rest", "--duration", "2"]
    assert main([*argv, "--out", str(out)]) == 0
    assert "from keyframe 'rest'" in capsys.readouterr().out
    traj = ss.read_trajectory(out)
    assert np.all(traj.pos == 0.0)  # hanging at rest
    options = ss.SpringOptions(spring_mass_kg=0.1, segments=2)
    real, _ = write_model(tmp_path / "r.xml", ss.PAPER_PARAMS, options)
    mf = load_model_file(real)
    eq = mf.equivalent_point_mass()
    assert eq.l == 1.0 and math.isclose(eq.omega_R, mf.own_frequencies.swing_rad_s, rel_tol=1e-15)
    out = tmp_path / "eq.npz"
    assert (
        main(
            [
                "simulate",
                "--model",
                str(real),
                "--engine",
                "exact",
                "--duration",
                "2",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    assert ss.read_trajectory(out).params == eq


def test_coil_with_inertia_box_drag_keeps_it_as_a_loss(tmp_path):
    """A coil whose fluid is MuJoCo's inertia-box drag (no fluid geoms: a fit's losses) reads
    as the coil without air, the fluid kept as a loss of the file and in its run."""
    from swingspring_mj.core._mjcf import model_spec

    options = ss.SpringOptions(spring_mass_kg=0.1, segments=2, damping_ns_per_m=0.002)
    spec, _ = model_spec(ss.PAPER_PARAMS, options)
    spec.option.viscosity, spec.option.density = 0.5, 10.0
    path = tmp_path / "drag.xml"
    path.write_text(model_xml(spec))
    mf = load_model_file(path)
    assert mf.options == options and mf.losses["air_viscosity_pa_s"] == 0.5
    assert "fluid viscosity 0.5 Pa s (inertia-box drag)" in mf.describe()
    traj = run_model_file(mf, duration=10.0).trajectory
    assert traj.settings["losses"]["air_density_kg_m3"] == 10.0
    assert traj.energy[-1] < 0.5 * traj.energy[0]  # the drag acts


def test_render_takes_a_model_file(tmp_path, capsys, gl):
    path = tmp_path / "fit.xml"
    _fit_file(path)
    out = tmp_path / "fit.gif"
    argv = ["render", "--model", str(path), "--duration", "1", "--fps", "4", "--width", "64"]
    assert main([*argv, "--out", str(out)]) == 0
    assert "from keyframe 'fit_start'" in capsys.readouterr().out
    assert out.stat().st_size > 0
