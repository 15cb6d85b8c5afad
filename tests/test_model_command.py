"""``swingspring model``: the MJCF file of any spring is the model the mujoco engine runs.

The written file loads in plain MuJoCo, has the ``paper`` and ``rest`` keyframes, and a rollout
of it from ``paper`` gives the engine's bob path to round-off.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import swingspring_mj as ss
from swingspring_mj.cli import main
from swingspring_mj.core._model import pivot_height

DURATION = 5.0  # s: 100 samples, enough for round-off to show if the files' numbers differed

CASES = {
    "point mass": ([], ss.SpringParams(m=0.9, l=1.1, g=9.81, k=30.0), ss.SpringOptions()),
    "real spring": (
        ["--spring-mass", "0.1", "--segments", "4", "--bob-radius", "0.03", "--air"],
        ss.SpringParams(m=0.9, l=1.1, g=9.81, k=30.0),
        ss.SpringOptions.with_standard_air(spring_mass_kg=0.1, segments=4, bob_radius_m=0.03),
    ),
}


def _rollout_bob(model: mujoco.MjModel, n: int, stride: int) -> np.ndarray:
    """The bob_pos sensor at every ``stride``-th step from the ``paper`` key, shape (n, 3)."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(
        model, data, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "paper")
    )
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, "bob_pos")
    adr = int(model.sensor_adr[sid])
    out = np.empty((n, 3))
    for i in range(n):
        mujoco.mj_forward(model, data)  # the sensors of this state, as rollout records them
        out[i] = data.sensordata[adr : adr + 3]
        for _ in range(stride):
            mujoco.mj_step(model, data)
    return out


@pytest.mark.parametrize("case", CASES)
def test_the_written_model_is_the_engines(case, tmp_path, capsys):
    flags, params, options = CASES[case]
    path = tmp_path / "spring.xml"
    argv = ["model", "--mass", "0.9", "--length", "1.1", "--gravity", "9.81", "--stiffness", "30"]
    assert main([*argv, *flags, "--out", str(path)]) == 0
    assert "mujoco.viewer --mjcf" in capsys.readouterr().out
    model = mujoco.MjModel.from_xml_path(str(path))
    keys = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_KEY, i) for i in range(model.nkey)]
    assert keys == ["paper", "rest"]
    extra = {} if options.is_point_mass else {"options": options}
    traj = ss.simulate("mujoco", ss.PAPER_STATE, params, duration=DURATION, **extra)
    stride = round(traj.settings["sample_dt"] / model.opt.timestep)
    assert model.opt.timestep == traj.settings["dt"]
    bob = _rollout_bob(model, traj.n, stride)
    equilibrium = np.array([0.0, 0.0, pivot_height(params) - params.l])
    assert np.max(np.abs(bob - equilibrium - traj.pos)) < 1e-13 * params.l


def test_the_rest_key_hangs_at_rest(tmp_path):
    path, _ = ss.write_model(
        tmp_path / "m.xml", options=ss.SpringOptions(spring_mass_kg=0.1, segments=3)
    )
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(
        model, data, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "rest")
    )
    mujoco.mj_forward(model, data)
    assert np.max(np.abs(data.qacc)) < 1e-9
