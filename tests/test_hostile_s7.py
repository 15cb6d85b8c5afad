"""Hostile inputs, session 7: hand-edited and foreign model files (``--model FILE.xml``), ``fit``'s
``--free``/``--fixed``, ``tune`` and ``info`` at the edges of floating point, and the Python API
given the wrong types. Each is a one-line refusal naming the value, never a traceback, a hang
or MuJoCo's own warning text."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
from cli_refusal import refusal as _refusal

import swingspring_mj as ss
from swingspring_mj.cli import main
from swingspring_mj.core._mjcf import write_model

ENV = {**os.environ, "MUJOCO_GL": "egl"}


@pytest.fixture(scope="module")
def point_xml(tmp_path_factory) -> str:
    path, _ = write_model(tmp_path_factory.mktemp("p") / "p.xml")
    return path.read_text()


@pytest.fixture(scope="module")
def chain_xml(tmp_path_factory) -> str:
    options = ss.SpringOptions(spring_mass_kg=0.1, segments=2, bob_radius_m=0.03)
    path, _ = write_model(tmp_path_factory.mktemp("r") / "r.xml", ss.PAPER_PARAMS, options)
    return path.read_text()


def _edited(tmp_path: Path, text: str, old: str, new: str, name: str = "edited.xml") -> Path:
    assert old in text, old
    path = tmp_path / name
    path.write_text(text.replace(old, new, 1))
    return path


# ---------------------------------------------- 1. physics MuJoCo runs and the project does not
# Each of these compiled and was accepted; the runs then failed with "start from a smaller initial
# state or a smaller time step" (the wrong fix), or ran a different spring under the project's
# name (the tendon's force dropped, the damper switched off while its damping was reported).
_SWING = '<joint name="swing" type="ball" />'
_SLIDE_END = 'axis="0 0 -1" />'
_POINT_EDITS = {
    "armature": (_SLIDE_END, 'axis="0 0 -1" armature="0.3" />', "armature"),
    "limits": (_SLIDE_END, 'axis="0 0 -1" range="-0.01 0.01" limited="true" />', "limits"),
    "friction": (_SLIDE_END, 'axis="0 0 -1" frictionloss="0.1" />', "frictionloss"),
    "gravity off": ('energy="enable"', 'energy="enable" gravity="disable"', 'gravity="disable"'),
    "damper off": ('energy="enable"', 'energy="enable" damper="disable"', 'damper="disable"'),
    "gravcomp": ('<body name="bob" ', '<body name="bob" gravcomp="0.5" ', "gravcomp"),
    "actuator": (
        "<sensor>",
        '<actuator><position joint="spring" kp="100" /></actuator><sensor>',
        "actuators (1)",
    ),
    "equality": (
        "<sensor>",
        '<equality><joint joint1="spring" polycoef="0 0 0 0 0" /></equality><sensor>',
        "equality constraints (1)",
    ),
    "swing stiffness": (_SWING, '<joint name="swing" type="ball" stiffness="5" />', "stiffness"),
    "tendon force": ('springlength="-1.0"', 'stiffness="10" springlength="0.5"', "its tendon"),
    "bob inertia": ('diaginertia="1e-12 1e-12 1e-12"', 'diaginertia="0.1 0.1 0.1"', "inertia"),
    "negative damping": (_SLIDE_END, 'axis="0 0 -1" damping="-0.01" />', "damping -0.01"),
    "negative density": ('integrator="RK4"', 'integrator="RK4" density="-5"', "density -5"),
    "zero step": ('timestep="0.00125"', 'timestep="0"', "time step (option timestep) 0 s"),
    "negative step": ('timestep="0.00125"', 'timestep="-0.001"', "-0.001 s is not positive"),
}


@pytest.mark.parametrize("case", sorted(_POINT_EDITS))
def test_a_point_file_with_physics_the_project_lacks_is_refused(capsys, tmp_path, point_xml, case):
    old, new, words = _POINT_EDITS[case]
    path = _edited(tmp_path, point_xml, old, new)
    err = _refusal(capsys, ["info", "--model", str(path)])
    assert "edited.xml is not a swinging spring the project can run" in err
    assert words in err, err


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        ('type="slide"', 'type="slide" armature="0.2"', "armature"),
        ("<sensor>", '<actuator><motor joint="slide_1" /></actuator><sensor>', "actuators"),
        ('energy="enable"', 'energy="enable" spring="disable"', 'spring="disable"'),
    ],
)
def test_a_coil_file_with_physics_the_project_lacks_is_refused(
    capsys, tmp_path, chain_xml, old, new, words
):
    """A coil's rebuild-and-compare did not look at these (a result was printed for armature)."""
    path = _edited(tmp_path, chain_xml, old, new)
    assert words in _refusal(capsys, ["info", "--model", str(path)])


def test_the_files_the_project_writes_still_load(tmp_path, point_xml, chain_xml):
    """The refusals above leave the project's own files, lossy ones included, alone."""
    damped = _edited(tmp_path, point_xml, _SLIDE_END, 'axis="0 0 -1" damping="0.01" />')
    assert ss.load_model_file(damped).losses["spring_damping_n_s_per_m"] == 0.01
    air = _edited(
        tmp_path, point_xml, 'integrator="RK4"', 'integrator="RK4" density="1.2"', "a.xml"
    )
    assert ss.load_model_file(air).losses["air_density_kg_m3"] == 1.2
    euler = _edited(tmp_path, chain_xml, 'integrator="RK4"', 'integrator="Euler"', "e.xml")
    assert ss.load_model_file(euler).integrator == "Euler"


# ------------------------------------------------------------- 2. the file's own time step
def test_a_zero_time_step_was_a_traceback_in_precession(capsys, tmp_path, point_xml):
    path = _edited(tmp_path, point_xml, 'timestep="0.00125"', 'timestep="0"')
    err = _refusal(capsys, ["precession", "--model", str(path), "--duration", "10"])
    assert "is not positive" in err


def test_the_budget_counts_the_files_own_time_step(capsys, tmp_path, point_xml):
    """A 1e-7 s step: the estimate took the default 1.25 ms and the run went on for hours."""
    path = _edited(tmp_path, point_xml, 'timestep="0.00125"', 'timestep="1e-7"')
    argv = ["simulate", "--model", str(path), "--duration", "400"]
    err = _refusal(capsys, [*argv, "--out", str(tmp_path / "x.npz")])
    assert "RK4 steps of 1e-07 s" in err and "--allow-long" in err
    assert not (tmp_path / "x.npz").exists()


def test_a_step_too_coarse_for_the_bounce_is_said_as_such(capsys, tmp_path, point_xml):
    """Was "use a sample interval of 0.5 s", which only led to the next refusal."""
    path = _edited(tmp_path, point_xml, 'timestep="0.00125"', 'timestep="0.5"')
    err = _refusal(capsys, ["precession", "--model", str(path), "--duration", "10"])
    assert "time step dt = 0.5 s is too coarse to resolve the vertical period" in err
    assert "--dt" in err and "sample interval" not in err


# ------------------------------------------------------------- 3. MuJoCo's parser warning
def test_a_nan_in_the_file_leaves_no_log_and_no_warning_text(tmp_path, point_xml):
    """MuJoCo's "WARNING: XML contains a 'NaN'" went to the console and to MUJOCO_LOG.TXT in
    the working folder (a subprocess: no handler installed by other tests)."""
    path = _edited(tmp_path, point_xml, 'qvel="0.004949301448756832', 'qvel="nan')
    res = subprocess.run(
        [sys.executable, "-m", "swingspring_mj", "info", "--model", path.name],
        capture_output=True,
        text=True,
        env=ENV,
        cwd=tmp_path,
        timeout=120,
    )
    assert res.returncode == 2
    assert res.stderr.startswith("swingspring: error: ") and res.stderr.count("\n") == 1
    assert "keyframe 'paper'" in res.stderr and "not finite" in res.stderr
    assert "WARNING" not in res.stderr + res.stdout
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


# ------------------------------------------------------------- 4. fit --free / --fixed
@pytest.mark.parametrize(
    ("argv", "words"),
    [
        # a traceback of mujoco.minimize ("cannot reshape array of size 146 into shape (145,1)")
        (["--free", "swing_frequency,swing_frequency_hz"], "--free names swing_frequency_hz twice"),
        # the last value was taken silently
        (["--fixed", "linear_drag=0", "--fixed", "linear_drag=1"], "holds linear_drag twice"),
        (
            ["--fixed", "linear_drag=0", "--fixed", "linear_drag_n_s_per_m=1"],
            "holds linear_drag_n_s_per_m twice",
        ),
        # held silently although --free asked to identify it
        (
            ["--free", "swing_frequency", "--fixed", "swing_frequency_hz=0.78"],
            "both identified (--free swing_frequency) and held",
        ),
        # an energy source accepted and fitted
        (["--fixed", "linear_drag=-1"], "holds a loss negative"),
        (["--fixed", "quadratic_drag=-0.1"], "holds a loss negative"),
    ],
)
def test_fit_names_given_twice_or_both_ways_are_refused(capsys, tmp_path, argv, words):
    pytest.importorskip("mujoco.sysid")
    clip = tmp_path / "clip.csv"
    clip.write_text(
        "t,x,y\n" + "".join(f"{0.04 * i:.2f},{0.05 * np.cos(0.2 * i):.5f},0\n" for i in range(50))
    )
    assert words in _refusal(capsys, ["fit", str(clip), *argv])


@pytest.mark.parametrize(
    ("free", "fixed", "words"),
    [
        (["swing_frequency", "swing_frequency_hz"], None, "free=names swing_frequency_hz twice"),
        (["swing_frequency"], {"swing_frequency_hz": 0.78}, "both identified (free=swing"),
        (None, {"linear_drag": -1.0}, "fixed=linear_drag=-1 holds a loss negative"),
    ],
)
def test_the_python_fit_refuses_the_same_names_as_the_command(free, fixed, words):
    """``fit_clip`` and ``fit_real_clip`` check the names as the command does, before any
    work (the API used to give mujoco.minimize's reshape error, or hold a name silently)."""
    pytest.importorskip("mujoco.sysid")
    from swingspring_mj import SpringOptions
    from swingspring_mj.fit import fit_clip
    from swingspring_mj.fit._real import fit_real_clip

    t = np.arange(50) * 0.04
    x, y = 0.05 * np.cos(5 * t), np.zeros_like(t)
    with pytest.raises(ss.InputError, match=re.escape(words)):
        fit_clip(t, x, y, mass=0.2, free=free, fixed=fixed)
    options = SpringOptions(spring_mass_kg=0.02, segments=2)
    with pytest.raises(ss.InputError, match=re.escape(words)):
        fit_real_clip(t, x, y, mass=0.2, options=options, free=free, fixed=fixed)


def test_fit_keeps_mujocos_warnings_off_the_console(capfd, tmp_path, monkeypatch):
    """The fit's unstable trial models (e.g. --fixed linear_drag=1) printed MuJoCo's
    "WARNING: Nan, Inf or huge value in QPOS" hundreds of times and wrote MUJOCO_LOG.TXT."""
    pytest.importorskip("mujoco.sysid")
    import swingspring_mj.fit._fit as fit_module

    def unstable_fit(*args, **kwargs):
        model = mujoco.MjModel.from_xml_string(
            "<mujoco><worldbody><body><joint type='slide'/><geom size='0.1'/></body>"
            "</worldbody></mujoco>"
        )
        data = mujoco.MjData(model)
        data.qpos[0] = np.nan
        mujoco.mj_step(model, data)  # MuJoCo warns mjWARN_BADQPOS
        raise ss.InputError("stop here")

    monkeypatch.setattr(fit_module, "fit_clip", unstable_fit)
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(None)  # as in a fresh process
    monkeypatch.chdir(tmp_path)
    clip = tmp_path / "clip.csv"
    clip.write_text(
        "t,x,y\n" + "".join(f"{0.04 * i:.2f},{0.05 * np.cos(0.2 * i):.5f},0\n" for i in range(50))
    )
    try:
        code = main(["fit", str(clip)])
    finally:
        mujoco.set_mju_user_warning(previous)
    out, err = capfd.readouterr()
    assert code == 2 and "stop here" in err
    assert "WARNING" not in out + err
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


# ------------------------------------------------------------- 5. tune and info at the edges
def test_tune_of_a_spring_too_small_for_mujoco_is_refused(capsys):
    """Was a ZeroDivisionError: the linearised model of a 1 nm spring has no swing."""
    err = _refusal(capsys, ["tune", "--stiffness", "39.48", "--rest-length", "1e-9"])
    assert "too small for the model" in err and "--rest-length" in err


@pytest.mark.parametrize(
    "ic", [["1e-300", "0", "0", "0", "0", "0"], ["0", "0", "0", "1e-300", "1e-300", "0"]]
)
def test_info_of_an_amplitude_whose_square_underflows(capsys, ic):
    """Was a ZeroDivisionError in the closed form's branch; now what 1e-160 m gives."""
    code = main(["info", "--ic", *ic])
    out, err = capsys.readouterr()
    assert code == 0 and "Traceback" not in err
    assert "1st order = none" in out
    state = ss.InitialState.from_array([float(v) for v in ic])
    from swingspring_mj import theory

    with pytest.raises(ss.InputError, match="underflow"):
        theory.closed_form_solution(state, ss.PAPER_PARAMS)


def test_info_of_frequencies_whose_powers_overflow(capsys):
    """m = 1e-300 kg: omega_Z = 6e150 rad/s, whose cube was an OverflowError in the normal form."""
    code = main(["info", "--mass", "1e-300"])
    out, err = capsys.readouterr()
    assert code == 0 and "Traceback" not in err
    assert re.search(r"second-order normal form .* beyond the range of floating point", out)


# ------------------------------------------------------------- 6. the Python API, wrong types
def test_the_api_refuses_a_path_where_an_object_belongs(tmp_path):
    path, _ = write_model(tmp_path / "p.xml")
    with pytest.raises(ss.InputError, match=r"give load_model_file\('.*p.xml'\)"):
        ss.simulate("mujoco", duration=1.0, model_file=str(path))  # was an AttributeError
    with pytest.raises(ss.InputError, match="is not a Trajectory"):
        ss.measure_precession([0.0, 1.0])  # was an AttributeError
    for value in (3, None):
        with pytest.raises(ss.InputError, match="is not a path"):
            ss.load_model_file(value)  # was a TypeError


def test_a_folder_as_model_file_is_called_a_folder(capsys, tmp_path):
    """Was "model file ... not found" for a folder that exists."""
    err = _refusal(capsys, ["info", "--model", str(tmp_path)])
    assert "is a folder; give an MJCF file" in err
