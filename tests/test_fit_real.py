"""``swingspring fit`` with the real-spring options: the user's own spring (massive coil,
finite bob) identified from its clip.

One 100 s clip of the project's real-spring MJCF (2-segment coil of 0.02 kg under a 0.2 kg
bob of radius 2 cm, tuned 1.5 % off resonance, hidden k, l and losses, 0.5 mm noise, 3 %
dropped frames, offset origin, x-y only): recovered within its 95 % intervals through the
command line (a single seed: the tolerance is the interval itself, which at 95 % makes a
miss of one of the ~10 checked values at a fixed seed possible in principle; seed 7 is
deterministic and was not chosen for passing). The same clip with a coil ten times too
heavy does not reach the noise and says so. The point-mass limit (a coil of 1 mg) agrees with
the point fit. Trained on the first 60 s (``--train-until``), the identified real spring
predicts the held-back cycle. CPU: ~21 s, ~19 s, ~18 s and ~14 s (one core).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("mujoco.sysid")
pytest.importorskip("absl")

from swingspring_mj.analysis.fit_clips import model_run, real_run
from swingspring_mj.analysis.make_tracked_sample import degrade, lab_spring, lab_state, write_csv
from swingspring_mj.cli import main as cli_main
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core.real_spring.options import SpringOptions

COIL = SpringOptions(spring_mass_kg=0.02, segments=2, bob_radius_m=0.02)
DAMPING, DRAG = 3e-4, 8e-4
SPRING_FLAGS = ["--spring-mass", "0.02", "--segments", "2", "--bob-radius", "0.02"]


def _inside(ci, value) -> bool:
    return ci is not None and ci[0] <= value <= ci[1]


@pytest.fixture(scope="module")
def real_clip():
    """The hidden spring: the real spring whose own frequencies are the lab spring's swing and
    1.015 times twice it (k, l by Newton on small_oscillations)."""
    from swingspring_mj.fit._real import RealSpring

    base = lab_spring(detuning=1.0)
    spring = RealSpring(base.m, base.g, COIL)
    f_r = base.omega_R / (2 * math.pi)
    k, l = spring.invert(f_r, 2 * f_r * 1.015)
    params = SpringParams(m=base.m, l=l, g=base.g, k=k)
    run = real_run(params, COIL, lab_state(params), 101.0, spring_damping=DAMPING, linear_drag=DRAG)
    clip = degrade(run, duration=100.0, offset_m=(0.05, -0.03, 0.0), seed=7)
    return params, clip, run


def _fit_cli(tmp_path, capsys, clip, flags, extra=()):
    path = tmp_path / "clip.csv"
    write_csv(path, clip)
    argv = ["fit", str(path), "--units", "mm", "--mass", "0.2", "--json", *flags, *extra]
    assert cli_main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_real_clip_recovered_within_intervals(real_clip, tmp_path, capsys):
    import mujoco

    from swingspring_mj.core._model import build_model
    from swingspring_mj.core._tune import small_oscillations
    from swingspring_mj.core.real_spring.geometry import rest_length

    params, clip, _ = real_clip
    xml, png = tmp_path / "real.xml", tmp_path / "real.png"
    out = _fit_cli(
        tmp_path, capsys, clip, SPRING_FLAGS, ["--save-model", str(xml), "--plot", str(png)]
    )
    assert png.stat().st_size > 10_000
    assert out["model"] == "real_spring" and out["converged"] and out["reaches_noise"]
    assert out["residual_rms_m"] <= 1.05 * out["noise_m"]
    modes = small_oscillations(params, COIL)
    assert _inside(out["stiffness_n_per_m_ci95"], params.k)
    assert _inside(out["length_m_ci95"], params.l)
    assert _inside(out["rest_length_m_ci95"], rest_length(params, COIL))
    assert _inside(out["swing_frequency_hz_ci95"], modes.swing_hz)
    assert _inside(out["bounce_frequency_hz_ci95"], modes.bounce_hz)
    assert _inside(out["tuning_ratio_ci95"], modes.tuning)
    assert abs(out["tuning_ratio"] - 1.015) < 1e-3
    assert _inside(out["spring_damping_n_s_per_m_ci95"], DAMPING)
    assert _inside(out["linear_drag_n_s_per_m_ci95"], DRAG)
    assert _inside(out["offset_m_ci95"][0], 0.05) and _inside(out["offset_m_ci95"][1], -0.03)
    # the reported frequencies are the identified model's own (its linearisation), to the
    # round-off of small_oscillations' differences (~1e-10 relative)
    fitted = SpringParams(m=0.2, l=out["length_m"], g=params.g, k=out["stiffness_n_per_m"])
    own = small_oscillations(fitted, COIL)
    assert out["swing_frequency_hz"] == pytest.approx(own.swing_hz, rel=1e-9)
    assert out["bounce_frequency_hz"] == pytest.approx(own.bounce_hz, rel=1e-9)
    for key in ("model_precession_per_cycle_deg", "theory_precession_per_cycle_deg"):
        assert out[key] is not None and out[key.replace("_deg", "_stderr_deg")] is not None
    # --save-model: swingspring model's structure (names, keyframes) plus fit_start
    saved = mujoco.MjModel.from_xml_path(str(xml))
    plain = build_model(params, options=COIL)
    for obj, count in (
        (mujoco.mjtObj.mjOBJ_BODY, plain.nbody),
        (mujoco.mjtObj.mjOBJ_JOINT, plain.njnt),
    ):
        for i in range(count):
            assert mujoco.mj_name2id(saved, obj, mujoco.mj_id2name(plain, obj, i)) >= 0
    for name in ("paper", "rest", "fit_start", "bob_pos"):
        kind = mujoco.mjtObj.mjOBJ_SENSOR if name == "bob_pos" else mujoco.mjtObj.mjOBJ_KEY
        assert mujoco.mj_name2id(saved, kind, name) >= 0
    assert saved.nq == plain.nq and saved.nv == plain.nv
    assert saved.opt.viscosity > 0.0  # the identified linear drag
    # ... and every command takes it (--model FILE.xml): the loader reads back the fitted
    # spring and its losses exactly (the same file, so to the printed digits of the MJCF)
    from swingspring_mj.core._model_file import load_model_file

    mf = load_model_file(xml)
    assert mf.params.k == pytest.approx(out["stiffness_n_per_m"], rel=1e-12)
    assert mf.params.l == pytest.approx(out["length_m"], rel=1e-12)
    assert mf.start_key == "fit_start"
    assert mf.losses["air_viscosity_pa_s"] == saved.opt.viscosity


def test_coil_mass_far_off_does_not_reach_the_noise(real_clip):
    """A coil given as 0.2 kg (ten times the clip's): the fit still matches the two
    frequencies (k and l absorb them) but not the coupling; it says so (residual 1.31 times
    the noise at this seed with the windows joined, 1.25 before the joins; the margin is 1.2)
    rather than handing out a silent number."""
    from swingspring_mj.fit._real import fit_real_clip

    params, clip, _ = real_clip
    heavy = SpringOptions(spring_mass_kg=0.2, segments=2, bob_radius_m=0.02)
    res = fit_real_clip(
        clip["t"],
        clip["x"],
        clip["y"],
        mass=params.m,
        gravity=params.g,
        options=heavy,
        compare=False,
    )
    assert not res.reaches_noise
    assert res.residual_rms_m > 1.2 * res.noise_m
    assert any("does not reach the clip's noise" in w for w in res.warnings)


def test_point_mass_limit_agrees_with_the_point_fit():
    """A coil of 1 mg (M/m = 5e-6) on one segment, the bob a point: the real fit of a
    point-mass clip gives the point fit's frequencies to a tenth of their intervals, its
    length ``g / omega_R^2`` to 1e-4, its residual to 1e-4 and its losses to a tenth of their
    intervals (the coil's mass moves the frequencies by ~1e-6 relative; the losses' models
    differ only by the drag geom's viscous torque, ``D^2/3`` per unit speed)."""
    from swingspring_mj.fit import fit_clip
    from swingspring_mj.fit._real import fit_real_clip

    params = lab_spring(detuning=1.015)
    run = model_run(params, lab_state(params), 61.0, spring_damping=3e-4, linear_drag=8e-4)
    clip = degrade(run, duration=60.0, seed=3)
    point = fit_clip(
        clip["t"], clip["x"], clip["y"], mass=params.m, gravity=params.g, compare=False
    )
    tiny = SpringOptions(spring_mass_kg=1e-6)
    real = fit_real_clip(
        clip["t"],
        clip["x"],
        clip["y"],
        mass=params.m,
        gravity=params.g,
        options=tiny,
        compare=False,
    )
    assert real.converged and real.reaches_noise
    for key in (
        "swing_frequency_hz",
        "bounce_frequency_hz",
        "spring_damping_n_s_per_m",
        "linear_drag_n_s_per_m",
    ):
        half = 0.5 * np.diff(getattr(point, key + "_ci95"))[0]
        assert abs(getattr(real, key) - getattr(point, key)) < 0.1 * half, key
        real_half = 0.5 * np.diff(getattr(real, key + "_ci95"))[0]
        assert real_half == pytest.approx(half, rel=0.05), key
    assert real.length_m == pytest.approx(point.length_m, rel=1e-4)
    assert real.residual_rms_m == pytest.approx(point.residual_rms_m, rel=1e-4)


def test_real_spring_held_back_cycles_predicted(real_clip, tmp_path, capsys):
    """``--train-until 60`` with the real-spring options: the identified real spring, run by
    MuJoCo from the last training window's state, predicts the held-back step within 3 of the
    combined error of the measured one, and within 3 of its own (propagated) error of the
    true step (the same frames without noise). ~15 s CPU."""
    from swingspring_mj.measure._tracked import measure_arrays

    _, clip, run = real_clip
    out = _fit_cli(tmp_path, capsys, clip, SPRING_FLAGS, ["--train-until", "60"])
    assert out["model"] == "real_spring" and out["train_until_s"] == 60.0
    assert out["converged"] and out["reaches_noise"]
    assert out["samples"] < clip["t"].size  # fitted on the training part only
    clean = degrade(run, duration=100.0, offset_m=(0.05, -0.03, 0.0), seed=7, noise_m=0.0)
    truth = measure_arrays(clean["t"], clean["x"], clean["y"])
    assert out["held_back"]
    for row in out["held_back"]:
        assert row["start_s"] >= 60.0
        assert 0 < row["predicted_stderr_deg"] < 1.0
        comb = math.hypot(row["predicted_stderr_deg"], row["measured_stderr_deg"])
        assert row["difference_stderr_deg"] == pytest.approx(comb, rel=1e-9)
        assert abs(row["difference_pull"]) < 3
        j = int(np.argmin(np.abs(truth.plateau_times_s[:-1] - row["start_s"])))
        assert abs(row["predicted_deg"] - truth.steps_deg[j]) < 3 * row["predicted_stderr_deg"]
    m = out["held_back_mean"]
    assert m["cycles"] == len(out["held_back"]) and m["errors_propagated"]
    assert abs(m["difference_pull"]) < 3


def test_real_spring_bad_input_exits_2(real_clip, tmp_path, capsys):
    _, clip, _ = real_clip
    path = tmp_path / "clip.csv"
    write_csv(path, clip)
    assert (
        cli_main(
            [
                "fit",
                str(path),
                "--units",
                "mm",
                "--mass",
                "0.2",
                *SPRING_FLAGS,
                "--train-until",
                "500",
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert "Traceback" not in err and "--train-until 500 s must lie inside the clip" in err
    for extra in (
        ["--fixed", "swing_frequency=0.8"],
        ["--free", "bounce_frequency,linear_drag"],
    ):
        assert (
            cli_main(["fit", str(path), "--units", "mm", "--mass", "0.2", *SPRING_FLAGS, *extra])
            == 2
        )
        err = capsys.readouterr().err
        assert "Traceback" not in err and ("real spring" in err or "stiffness" in err)
    # the losses are identified, not given
    with pytest.raises(SystemExit) as exc:  # not an option of fit: argparse's exit 2
        cli_main(["fit", str(path), *SPRING_FLAGS, "--damping", "1e-3"])
    assert exc.value.code == 2
