"""Sweep files with the real-spring options of issue 13 (massive coil, finite bob, losses).

One tiny MuJoCo sweep (two points, 75 s each at scale 6, where the modulation cycle is ~28 s)
runs through the whole runner; the other tests only parse, or run one chunk of point-mass
engines, which cost milliseconds.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import swingspring_mj as ss
from swingspring_mj import PAPER_PARAMS, PAPER_STATE, SpringOptions, SwingSpringError
from swingspring_mj.analysis.sweep import parse_sweep, run_sweep
from swingspring_mj.analysis.sweep.budget import segment_cost
from swingspring_mj.analysis.sweep.chunk import run_points
from swingspring_mj.analysis.sweep.store import ChunkStore

MASSIVE = """
[sweep]
name = "coil"
engines = ["mujoco"]
mode = "list"
chunk_size = 2

[base]
duration = 75.0
scale = 6.0
segments = 2

[axes]
spring_mass = [0.0, 0.02]
"""


@pytest.fixture(scope="module")
def xr():
    return pytest.importorskip("xarray", reason="the sweep extra is not installed")


def _line(text: str, start: str) -> int:
    return next(i for i, t in enumerate(text.splitlines(), 1) if t.startswith(start))


def test_a_massive_coil_sweep_detunes_the_spring_as_the_library_run_does(tmp_path, xr):
    spec = parse_sweep(MASSIVE, "coil.toml")
    # spring_mass = 0 is the point mass (one segment, whatever segments says)
    assert spec.points[0]["options"] is None
    assert spec.points[1]["options"] == SpringOptions(spring_mass_kg=0.02, segments=2).as_dict()
    out = tmp_path / "coil.nc"
    run_sweep(spec, out, workers=1, progress=False)
    with xr.open_dataset(out) as ds:
        assert list(ds["status"].values.ravel()) == ["ok", "ok"]
        swept = [float(x) for x in ds["precession_per_cycle_deg"].values.ravel()]
        assert ds["spring_mass"].attrs["units"] == "kg"
        assert list(ds["spring_mass"].values) == [0.0, 0.02]
        assert json.loads(ds.attrs["spring_options"]) == {"segments": 2.0}
        assert ds.attrs["spring_option_segments"] == 2.0
        assert json.loads(str(ds["spring_options"].values[1]))["segments"] == 2
    # the coil's mass detunes the spring: the steps change by degrees
    assert abs(swept[1] - swept[0]) > 1.0
    for point, options in ((0, None), (1, SpringOptions(spring_mass_kg=0.02, segments=2))):
        traj = ss.simulate(
            "mujoco",
            PAPER_STATE.scaled(6.0),
            PAPER_PARAMS,
            duration=75.0,
            sample_dt=0.05,
            options=options,
        )
        assert swept[point] == ss.measure_precession(traj).precession_per_cycle_deg
    csv = out.with_suffix(".csv").read_text().splitlines()
    assert "spring_mass" in csv[0].split(",") and "segments" in csv[0].split(",")


@pytest.mark.parametrize(
    ("table", "line_text", "why"),
    [
        ("base", "bending_stiffness = -1.0", "bending stiffness"),
        ("base", "bob_shape = 'cube'", "cube"),
        ("base", "air = 1", "true"),
        ("base", "air = true", "bob radius"),  # air acts on the bob's shape: needs a radius
        ("axes", "segments = [2, 2.5]", "whole number"),
        ("axes", "damping = [0.0, -0.1]", "damping"),
        ("base", "spring_mass = 7.0", "unstretched length"),  # the coil cannot hang that long
    ],
)
def test_a_bad_option_is_refused_at_its_key(table, line_text, why):
    key = line_text.split(" =")[0]
    text = f"""
[sweep]
engines = ["mujoco"]

[base]
duration = 75.0
{line_text if table == "base" else "spring_mass = 0.01"}

[axes]
scale = [6.0]
{line_text if table == "axes" else ""}
"""
    with pytest.raises(SwingSpringError) as info:
        parse_sweep(text, "bad.toml")
    message = str(info.value)
    assert f"bad.toml: line {_line(text, line_text)}: [{table}] {key}:" in message
    assert why in message and "--" not in message


def test_a_point_mass_engine_fails_at_the_real_spring_points_only():
    text = MASSIVE.replace('engines = ["mujoco"]', 'engines = ["modulation"]')
    spec = parse_sweep(text.replace("duration = 75.0", "duration = 600.0").replace("6.0", "1.0"))
    runs = run_points(spec.points, list(spec.engines))
    assert runs[0].status == "ok"
    assert runs[1].status.startswith("run failed: the modulation engine models the point-mass")
    assert "spring mass 0.02 kg" in runs[1].status and "need the mujoco engine" in runs[1].status


def test_a_point_mass_engine_is_refused_when_every_point_is_a_real_spring():
    text = MASSIVE.replace('engines = ["mujoco"]', 'engines = ["mujoco", "exact"]')
    text = text.replace("spring_mass = [0.0, 0.02]", "spring_mass = [0.01, 0.02]")
    with pytest.raises(SwingSpringError) as info:
        parse_sweep(text, "coil.toml")
    message = str(info.value)
    assert f"line {_line(text, 'engines')}: [sweep] engines:" in message
    assert "the exact engine models the point-mass spring" in message and "--" not in message


def test_a_changed_option_does_not_resume_old_chunks(tmp_path):
    spec = parse_sweep(MASSIVE, "coil.toml")
    changed = parse_sweep(MASSIVE.replace("segments = 2", "segments = 3"), "coil.toml")
    damped = parse_sweep(MASSIVE.replace("segments = 2", "segments = 2\ndamping = 0.01"))
    assert len({spec.spec_hash, changed.spec_hash, damped.spec_hash}) == 3
    out = tmp_path / "coil.nc"
    store = ChunkStore(out, spec)
    store.open(restart=False)
    store.save({"chunk": 0, "records": [{}, {}], "versions": {}, "timing": {}})
    with pytest.raises(SwingSpringError, match="different sweep"):
        ChunkStore(out, changed).open(restart=False)
    assert ChunkStore(out, changed).load(0) is None
    assert ChunkStore(out, spec).load(0) is not None


def test_the_budget_counts_the_segmented_coil():
    point = parse_sweep(
        MASSIVE.replace("spring_mass = [0.0, 0.02]", "scale = [6.0, 6.0]").replace(
            "scale = 6.0\nsegments = 2\n", ""
        )
    )
    coil = parse_sweep(
        MASSIVE.replace("spring_mass = [0.0, 0.02]", "spring_mass = [0.01, 0.02]").replace(
            "segments = 2", "segments = 16"
        )
    )
    # the chain's bare step measured at 10.4 times the point mass's (72.0 against 6.95 us); a
    # sweep's coil is auto: without bending stiffness and with a point bob, the tendon coil,
    # counted at its own cost (4.0 times the point mass's: 27.7 us)
    assert segment_cost(1) == 1.0 and segment_cost(16) == pytest.approx(10.4, rel=0.1)
    assert 1.0 < segment_cost(16, "tendons") < segment_cost(16) / 2
    assert coil.estimate.steps == pytest.approx(point.estimate.steps * segment_cost(16, "tendons"))
    stiff = parse_sweep(
        MASSIVE.replace("spring_mass = [0.0, 0.02]", "spring_mass = [0.01, 0.02]").replace(
            "segments = 2", "segments = 16\nbending_stiffness = 0.001"
        )
    )
    assert stiff.estimate.steps == pytest.approx(point.estimate.steps * segment_cost(16))


# ----------------------------------------------------------------------- MuJoCo's integrator
EULER = """
[sweep]
name = "euler"
engines = ["mujoco"]
mode = "list"
chunk_size = 2

[base]
duration = 75.0
scale = 6.0
integrator = "Euler"

[axes]
dt = [0.00125, 0.0025]
"""


def test_simulate_mujoco_steps_with_the_integrator_it_is_given():
    # independent of rollout: MuJoCo's own mj_step loop with the model's integrator set to
    # semi-implicit Euler. The same arithmetic, so the bob agrees to round-off (1e-12 m after
    # 400 steps), while the Euler and RK4 runs already differ by ~1e-6 m there
    import mujoco

    from swingspring_mj.core._model import build_model, pivot_height
    from swingspring_mj.core._mujoco_engine import simulate_mujoco
    from swingspring_mj.core._state import paper_to_qpos_qvel

    dt, n = 0.00125, 400
    kw = {"duration": n * dt, "dt": dt, "sample_dt": n * dt}
    euler = simulate_mujoco(PAPER_STATE, PAPER_PARAMS, integrator="Euler", **kw)
    rk4 = simulate_mujoco(PAPER_STATE, PAPER_PARAMS, **kw)
    model = build_model(PAPER_PARAMS, timestep=dt)
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = paper_to_qpos_qvel(PAPER_STATE.pos, PAPER_STATE.vel, PAPER_PARAMS)
    mujoco.mj_step(model, data, nstep=n)
    mujoco.mj_forward(model, data)
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, "bob_pos")
    adr = int(model.sensor_adr[sid])
    equilibrium = np.array([0.0, 0.0, pivot_height(PAPER_PARAMS) - PAPER_PARAMS.l])
    bob = data.sensordata[adr : adr + 3] - equilibrium
    assert np.max(np.abs(bob - euler.pos[-1])) < 1e-12
    assert np.max(np.abs(rk4.pos[-1] - euler.pos[-1])) > 1e-7
    assert euler.settings["integrator"] == "Euler" and rk4.settings["integrator"] == "RK4"


def test_an_unknown_integrator_is_refused_by_the_library():
    from swingspring_mj.core._mujoco_engine import simulate_mujoco

    with pytest.raises(SwingSpringError) as info:
        simulate_mujoco(PAPER_STATE, PAPER_PARAMS, duration=1.0, integrator="rk4")
    assert info.value.parameter == "integrator"
    message = str(info.value)
    assert "'rk4'" in message and "choose one of Euler, implicit, implicitfast, RK4" in message


def test_the_sweeps_integrator_names_are_mujocos():
    from swingspring_mj.analysis.sweep.spec import INTEGRATORS as NAMES
    from swingspring_mj.core._spring_options import INTEGRATORS

    assert set(NAMES) == set(INTEGRATORS) and NAMES[0] == "RK4"  # the default first


def test_an_integrator_sweep_runs_each_point_with_it_as_the_library_run_does(tmp_path, xr):
    spec = parse_sweep(EULER, "euler.toml")
    assert [p["integrator"] for p in spec.points] == ["Euler", "Euler"]
    out = tmp_path / "euler.nc"
    run_sweep(spec, out, workers=1, progress=False)
    from swingspring_mj.core._mujoco_engine import simulate_mujoco

    with xr.open_dataset(out) as ds:
        # Euler's energy error (~1e-3 over 75 s) is far beyond RK4's bound: the runs are still
        # results (the energy check does not apply to the first-order integrators)
        assert list(ds["status"].values.ravel()) == ["ok", "ok"]
        assert ds.attrs["integrator"] == "Euler"
        swept = [float(x) for x in ds["precession_per_cycle_deg"].values.ravel()]
        drift = [float(x) for x in ds["energy_max_rel_drift"].values.ravel()]
    for i, dt in enumerate((0.00125, 0.0025)):
        traj = simulate_mujoco(
            PAPER_STATE.scaled(6.0), PAPER_PARAMS, duration=75.0, dt=dt, integrator="Euler"
        )
        assert swept[i] == ss.measure_precession(traj).precession_per_cycle_deg
        assert drift[i] > 1e-4  # RK4 at these steps: < 1e-9
    header, first = out.with_suffix(".csv").read_text().splitlines()[:2]
    assert first.split(",")[header.split(",").index("integrator")] == "Euler"


def test_points_of_different_integrators_run_in_different_batches():
    # same spring, state, sampling and step: only the integrator tells the runs apart
    spec = parse_sweep(EULER, "euler.toml")
    rk4 = parse_sweep(EULER.replace('integrator = "Euler"\n', ""), "rk4.toml")
    assert "integrator" not in rk4.normalised()["base"]  # a file without it: as before
    assert rk4.points[0]["integrator"] == "RK4"
    points = [spec.points[0], {**rk4.points[0], "index": 1}]
    runs = run_points(points, ["mujoco"])
    assert [r.status for r in runs] == ["ok", "ok"]
    assert [r.trajectory.settings["integrator"] for r in runs] == ["Euler", "RK4"]
    # the paper's state x 6 at 1.25 ms: Euler's step is degrees off RK4's (docs/integrators.txt)
    steps = [r.values["precession_per_cycle_deg"] for r in runs]
    assert abs(steps[0] - steps[1]) > 0.5
    assert runs[1].values["energy_max_rel_drift"] < 1e-8


def test_an_ode_engine_does_not_run_a_point_with_mujocos_integrator():
    point = {**parse_sweep(EULER, "euler.toml").points[0], "duration": 600.0, "ic": None}
    point["ic"] = [float(x) for x in PAPER_STATE.as_array()]
    (run,) = run_points([point], ["exact"])
    assert run.trajectory is None
    assert "the exact engine integrates its own equations" in run.status
    assert "'Euler' applies to the mujoco engine only" in run.status


def test_the_integrator_is_part_of_the_resume_hash():
    spec = parse_sweep(EULER, "euler.toml")
    rk4 = parse_sweep(EULER.replace('"Euler"', '"RK4"'), "euler.toml")
    implicit = parse_sweep(EULER.replace('"Euler"', '"implicit"'), "euler.toml")
    assert len({spec.spec_hash, rk4.spec_hash, implicit.spec_hash}) == 3


@pytest.mark.parametrize(
    ("replace", "line_start", "table", "why"),
    [
        ('"Euler"', "integrator", "base", "'rk4' is not one of MuJoCo's integrators"),
        ('"Euler"', "integrator", "base", "is a int; give a string"),
        ('["mujoco"]', "integrator", "base", "which the exact engine does not use"),
        ("[axes]", "integrator", "axes", "is not a number to sweep: fix it in [base]"),
    ],
)
def test_a_bad_integrator_is_refused_at_its_key(replace, line_start, table, why):
    if "rk4" in why:
        text = EULER.replace(replace, '"rk4"')
    elif "int" in why:
        text = EULER.replace(replace, "4")
    elif "exact" in why:
        text = EULER.replace(replace, '["mujoco", "exact"]')
    else:
        text = EULER.replace('integrator = "Euler"\n', "").replace(
            "[axes]\n", '[axes]\nintegrator = ["RK4", "Euler"]\n'
        )
    with pytest.raises(SwingSpringError) as info:
        parse_sweep(text, "bad.toml")
    message = str(info.value)
    assert f"bad.toml: line {_line(text, line_start)}: [{table}] integrator:" in message
    assert why in message and "--" not in message
