"""``swingspring fit``: identification of clips with hidden parameters (issue 22).

Cheap by design (clips of 60-100 s, one seed each; the coverage over many seeds is
analysis/study_fit_coverage.py's): a clip of the project's own MJCF with losses, detuning, an
offset origin, noise and dropped frames is recovered within its intervals, trained on its first
part and predicting the rest; a clip of the independent ``exact`` engine with added losses goes
through the command line (``--json`` keys, ``--save-model``, ``--plot``); bad input exits 2 with
a message saying what can be identified.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("mujoco.sysid")
pytest.importorskip("absl")

from swingspring_mj.analysis.fit_clips import exact_run, model_run
from swingspring_mj.analysis.make_tracked_sample import (
    degrade,
    lab_spring,
    lab_state,
    write_csv,
)
from swingspring_mj.cli import main as cli_main
from swingspring_mj.measure._tracked import measure_arrays

JSON_KEYS = {
    "swing_frequency_hz",
    "swing_frequency_hz_ci95",
    "bounce_frequency_hz",
    "bounce_frequency_hz_ci95",
    "tuning_ratio",
    "tuning_ratio_ci95",
    "spring_damping_n_s_per_m",
    "linear_drag_n_s_per_m",
    "quadratic_drag_kg_per_m",
    "residual_rms_m",
    "noise_m",
    "precession_per_cycle_deg",
    "precession_per_cycle_stderr_deg",
    "model_precession_per_cycle_deg",
    "model_precession_per_cycle_stderr_deg",
    "theory_precession_per_cycle_deg",
    "theory_precession_per_cycle_stderr_deg",
    "theory_precession_per_cycle_error_deg",
}


def _inside(ci, value) -> bool:
    return ci is not None and ci[0] <= value <= ci[1]


@pytest.fixture(scope="module")
def model_clip():
    """The project's MJCF, detuned 1.5 %, spring damping 3e-4 N s/m, linear drag 8e-4 N s/m."""
    params = lab_spring(detuning=1.015)
    run = model_run(params, lab_state(params), 101.0, spring_damping=3e-4, linear_drag=8e-4)
    clip = degrade(run, duration=100.0, offset_m=(0.05, -0.03, 0.0), seed=7)
    return params, clip, run


def test_model_clip_recovered_and_held_back_predicted(model_clip):
    from swingspring_mj.fit import fit_clip

    params, clip, run = model_clip
    res = fit_clip(
        clip["t"], clip["x"], clip["y"], mass=params.m, gravity=params.g, train_until=60.0
    )
    f_r, f_z = params.omega_R / (2 * math.pi), params.omega_Z / (2 * math.pi)
    assert res.converged and res.reaches_noise
    assert _inside(res.swing_frequency_hz_ci95, f_r)
    assert _inside(res.bounce_frequency_hz_ci95, f_z)
    assert _inside(res.tuning_ratio_ci95, 1.015)
    assert abs(res.tuning_ratio - 1.015) < 1e-3
    assert _inside(res.linear_drag_n_s_per_m_ci95, 8e-4)
    assert _inside(res.spring_damping_n_s_per_m_ci95, 3e-4)
    assert _inside(res.offset_m_ci95[0], 0.05) and _inside(res.offset_m_ci95[1], -0.03)
    assert res.residual_rms_m == pytest.approx(5e-4, rel=0.1)
    # the windows are joined into one trajectory: every join's defect (window j's end minus
    # window j + 1's start) is far below what the window's own data fix its state to
    sol, shoot = res.extra["solution"], res.extra["shooting"]
    assert res.windows_joined and res.windows >= 2
    defects = shoot.join_defects(sol.shared, sol.states)
    assert np.all(np.abs(defects) < 1e-2 * sol.sigma_states[1:])
    # the held-back cycles: predicted by the model trained on the first 60 s; the differences
    # from the measured steps within 3 of their combined errors (the prediction's propagated
    # from the fit, the measurement's), and the predictions within 3 of their own errors of
    # the true steps (the same frames without noise)
    assert res.held_back
    clean = degrade(run, duration=100.0, offset_m=(0.05, -0.03, 0.0), seed=7, noise_m=0.0)
    truth = measure_arrays(clean["t"], clean["x"], clean["y"])
    for row in res.held_back:
        assert row["start_s"] >= 60.0
        assert 0 < row["predicted_stderr_deg"] < 1.0
        comb = math.hypot(row["predicted_stderr_deg"], row["measured_stderr_deg"])
        assert row["difference_stderr_deg"] == pytest.approx(comb, rel=1e-9)
        assert row["difference_pull"] == pytest.approx(row["difference_deg"] / comb, rel=1e-9)
        assert abs(row["difference_pull"]) < 3
        j = int(np.argmin(np.abs(truth.plateau_times_s[:-1] - row["start_s"])))
        assert abs(row["predicted_deg"] - truth.steps_deg[j]) < 3 * row["predicted_stderr_deg"]
    m = res.held_back_mean
    assert m["cycles"] == len(res.held_back) and m["errors_propagated"]
    assert abs(m["difference_pull"]) < 3
    assert m["chi2"] < 16.3  # the 99.9 % quantile for 3 degrees of freedom (at most 3 cycles)
    assert m["chi2_dof"] <= 3


def test_exact_clip_through_the_command_line(tmp_path, capsys):
    """The independent engine with added losses, as a tracker's CSV in mm."""
    params = lab_spring(detuning=0.99)
    run = exact_run(params, lab_state(params), 101.0, spring_damping=1e-4, linear_drag=6e-4)
    path = write_csv(tmp_path / "clip.csv", degrade(run, duration=100.0, seed=11))
    xml, png = tmp_path / "fit.xml", tmp_path / "fit.png"
    argv = ["fit", str(path), "--units", "mm", "--mass", "0.2", "--json"]
    argv += ["--save-model", str(xml), "--plot", str(png)]
    assert cli_main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert JSON_KEYS <= set(out)
    assert out["quadratic_drag_kg_per_m"] is None  # not fitted by default
    f_r, f_z = params.omega_R / (2 * math.pi), params.omega_Z / (2 * math.pi)
    assert _inside(out["swing_frequency_hz_ci95"], f_r)
    assert _inside(out["bounce_frequency_hz_ci95"], f_z)
    assert _inside(out["linear_drag_n_s_per_m_ci95"], 6e-4)
    assert _inside(out["spring_damping_n_s_per_m_ci95"], 1e-4)
    # the three precessions agree within their errors (and the second-order theory's error)
    meas, model = out["precession_per_cycle_deg"], out["model_precession_per_cycle_deg"]
    err = math.hypot(
        out["precession_per_cycle_stderr_deg"], out["model_precession_per_cycle_stderr_deg"]
    )
    assert abs(meas - model) < 3 * err
    assert abs(out["theory_precession_per_cycle_deg"] - meas) < 0.1 * abs(meas)
    # sharper: the theory's own (next-order) error is stated apart from the fit's propagated
    # one, and the two with the measurement's cover the difference (3 sigma for the random
    # parts; the own error is an estimate of a bias, added in full)
    own = out["theory_precession_per_cycle_error_deg"]
    assert 0 < own < 1.0
    theory_gap = abs(out["theory_precession_per_cycle_deg"] - meas)
    random = math.hypot(
        out["precession_per_cycle_stderr_deg"], out["theory_precession_per_cycle_stderr_deg"]
    )
    assert theory_gap < 3 * random + own
    # the saved MJCF: the project's spring with the identified frequencies and losses
    import mujoco

    from swingspring_mj.core._model import params_from_model

    model_xml = mujoco.MjModel.from_xml_path(str(xml))
    back = params_from_model(model_xml)
    assert back.omega_R / (2 * math.pi) == pytest.approx(out["swing_frequency_hz"], rel=1e-12)
    assert back.omega_Z / (2 * math.pi) == pytest.approx(out["bounce_frequency_hz"], rel=1e-12)
    assert model_xml.dof_damping[-1] == pytest.approx(out["spring_damping_n_s_per_m"], rel=1e-9)
    assert model_xml.opt.viscosity > 0
    assert mujoco.mj_name2id(model_xml, mujoco.mjtObj.mjOBJ_KEY, "fit_start") >= 0
    assert png.stat().st_size > 10_000


def _cli_error(capsys, argv) -> str:
    assert cli_main(argv) == 2
    return capsys.readouterr().err


def test_too_short_says_what_can_be_identified(tmp_path, capsys):
    params = lab_spring()
    run = model_run(params, lab_state(params), 16.0, sample_dt=0.005)
    path = write_csv(tmp_path / "short.csv", degrade(run, duration=15.0, seed=3))
    err = _cli_error(capsys, ["fit", str(path), "--units", "mm"])
    assert "only the swing frequency and the origin offset" in err
    assert "two complete modulation cycles" in err
    assert "Traceback" not in err


def test_positions_in_the_wrong_unit_are_refused(tmp_path, capsys):
    """A tracker's millimetres read as metres: a swing of tens of metres at a frequency that
    implies a 0.4 m pendulum is no swinging spring. One line naming the unit that fits,
    before any MuJoCo run (which would diverge on every window)."""
    params = lab_spring()
    run = model_run(params, lab_state(params), 61.0, sample_dt=0.02)
    path = write_csv(tmp_path / "clip.csv", degrade(run, duration=60.0, seed=5))
    err = _cli_error(capsys, ["fit", str(path), "--mass", "0.2"])  # the file is in mm
    assert "times the length g / omega_R^2" in err and "give --units mm" in err
    assert err.count("\n") == 1 and "WARNING" not in err and "Traceback" not in err


def test_no_modulation(tmp_path, capsys):
    """A swing with no bounce and no exchange: nothing to identify the spring by."""
    t = np.arange(0.0, 120.0, 1 / 30)
    rng = np.random.default_rng(1)
    x = 0.02 * np.cos(2 * math.pi * 0.78 * t) + rng.normal(0, 5e-4, t.size)
    y = 0.002 * np.sin(2 * math.pi * 0.78 * t) + rng.normal(0, 5e-4, t.size)
    path = write_csv(tmp_path / "flat.csv", {"t": t, "x": x, "y": y})
    err = _cli_error(capsys, ["fit", str(path), "--units", "mm"])
    assert "cannot be fitted" in err and "modulation" in err


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--free", "stiffness"], ["no parameter 'stiffness'", "--free"]),
        (["--fixed", "linear_drag"], ["NAME=VALUE"]),
        (["--free", "offset_z"], ["no z column"]),
        (["--train-until", "500"], ["inside the clip"]),
    ],
)
def test_bad_options(tmp_path, capsys, model_clip, argv, words):
    _, clip, _ = model_clip
    path = tmp_path / "clip.csv"
    if not path.exists():
        write_csv(path, clip)
    err = _cli_error(capsys, ["fit", str(path), "--units", "mm", *argv])
    for word in words:
        assert word in err


def test_not_converged_says_so_with_best_residual(model_clip):
    from swingspring_mj.fit import fit_clip

    params, clip, _ = model_clip
    keep = clip["t"] <= 60.0
    res = fit_clip(
        clip["t"][keep],
        clip["x"][keep],
        clip["y"][keep],
        mass=params.m,
        gravity=params.g,
        max_iters=1,
        compare=False,
    )
    assert not res.converged
    assert any("did not converge" in w and "best residual RMS" in w for w in res.warnings)


def test_undetermined_parameter_reported_with_interval():
    """A parameter whose Jacobian column the others span exactly: calculate_intervals gives an
    infinite interval, the fit calls it undetermined and prints the interval, not a number."""
    import mujoco.sysid as sysid

    from swingspring_mj.fit._fit import undetermined_names
    from swingspring_mj.fit._solve import Solution

    rng = np.random.default_rng(0)
    J = rng.normal(size=(200, 3))
    J[:, 2] = 2.0 * J[:, 1]  # the third parameter moves the residual exactly as the second
    r = rng.normal(0, 1e-3, 200)
    cov, ci = sysid.calculate_intervals([r], J)
    assert np.isfinite(ci[0]) and not np.isfinite(ci[2])
    shared = np.array([0.8, 1.6, 1e-4, 5e-4, 0.0, 0.0, 0.0, 0.0])
    ci_shared = np.full(8, np.nan)
    ci_shared[[0, 2, 3]] = ci
    sol = Solution(
        shared=shared,
        states=np.zeros((1, 6)),
        sigma_shared=ci_shared / 1.97,
        ci_shared=ci_shared,
        sigma_states=np.zeros((1, 6)),
        cov=cov,
        free_shared=[0, 2, 3],
        free_state=[],
        residual=r,
        status="test",
        converged=True,
        iterations=1,
        jacobian=J,
    )
    bounds = {0: (0.5, 1.0), 2: (-1.0, 1.0), 3: (0.0, 1.0)}
    names = undetermined_names(sol, bounds)
    assert "linear_drag_n_s_per_m" in names and "swing_frequency_hz" not in names


def test_a_negative_fitted_damping_is_saved_as_zero_with_a_warning():
    """A passive spring only loses energy: a negative fitted spring damping (within noise of 0,
    or a sign that the options contradict the clip) is written to the MJCF as 0, which MuJoCo
    and the model-file loader accept, and the warning gives the fitted value."""
    from types import SimpleNamespace

    from swingspring_mj.fit._report import _passive

    shared = np.array([0.5, 1.0, -2e-4, 1e-3, 0.0, 0.0, 0.0, 0.0])
    res = SimpleNamespace(spring_damping_n_s_per_m_ci95=[-5e-4, 1e-4])
    with pytest.warns(UserWarning, match=r"-0\.0002 N s/m .*keeps 0 \(the interval holds 0\)"):
        out = _passive(res, shared)
    assert out[2] == 0.0 and shared[2] == -2e-4  # the fit's own vector untouched
    np.testing.assert_array_equal(np.delete(out, 2), np.delete(shared, 2))
    res = SimpleNamespace(spring_damping_n_s_per_m_ci95=[-3e-3, -1e-3])
    with pytest.warns(UserWarning, match="disagree"):
        _passive(res, shared)
    shared[2] = 1e-4  # a positive damping passes unchanged, without a warning
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        np.testing.assert_array_equal(_passive(res, shared), shared)


def test_join_jacobian_matches_brute_force_differences():
    """The joins' Jacobian columns (a window's end moves with its own state and the shared
    parameters; the next start enters with -weight, exactly), assembled with the colouring,
    equal plain forward differences of the whole residual, column by column; a chain of
    states set from each window's end has zero defects (the grid is aligned)."""
    from swingspring_mj.analysis.fit_clips import hidden_truth
    from swingspring_mj.fit._shooting import (
        OMEGA_DT,
        Shooting,
        Windows,
        aligned_step,
        join_weights,
    )

    params = lab_spring(detuning=1.01)
    run = model_run(params, lab_state(params), 21.0, spring_damping=2e-4, linear_drag=8e-4)
    clip = degrade(run, duration=20.0, seed=3)
    t, obs = clip["t"], np.column_stack([clip["x"], clip["y"]])
    win = Windows.split(t, 3)
    sh = hidden_truth(params, 2e-4, 8e-4)
    dt = aligned_step(win.length, OMEGA_DT / (2 * math.pi * sh[1]))
    shoot = Shooting(t, obs, win, params.m, params.g, dt, joins=join_weights(sh[1], 5e-4))
    states = np.zeros((3, 6))
    states[0] = [*run.pos[0], *run.vel[0]]
    for k in range(1, 3):  # each start from the previous window's end
        states[k] += shoot.join_defects(sh, states)[k - 1]
    assert np.max(np.abs(shoot.join_defects(sh, states))) == 0.0
    states[1, 0] += 2e-5  # a defect, so the join rows are not at zero
    r0 = shoot.residual(sh, states)
    assert r0.size == shoot.n_data + 12
    free_sh, free_st = [0, 1, 2, 3, 5, 6], list(range(6))
    h_sh = np.array([1e-7 * sh[0], 1e-7 * sh[1], 1e-7, 1e-7, 1e-6, 1e-6])
    h_st = np.array([3e-8, 3e-8, 3e-8, 1.5e-7, 1.5e-7, 1.5e-7])
    J = shoot.jacobian(sh, states, free_sh, free_st, r0, h_sh, h_st)
    brute = np.zeros_like(J)
    for c, p in enumerate(free_sh):
        s2 = sh.copy()
        s2[p] += h_sh[c]
        brute[:, c] = (shoot.residual(s2, states) - r0) / h_sh[c]
    for k in range(3):
        for c, q in enumerate(free_st):
            s3 = states.copy()
            s3[k, q] += h_st[c]
            brute[:, 6 + 6 * k + c] = (shoot.residual(sh, s3) - r0) / h_st[c]
    scale = np.max(np.abs(brute), axis=0)
    assert np.all(np.max(np.abs(J - brute), axis=0) <= 1e-6 * scale)


def test_the_theorys_own_error_is_that_of_the_windows_mean():
    # the fit's theory is the mean of the second order over the windows' states; its own error
    # changes with where on the orbit a state is (along the shipped sample's true orbit, at 25 s
    # steps: -0.27 to +0.25 deg, 8e-4 at the first, mean -0.025), so the first window's estimate
    # alone (0.018 deg) does not cover the mean's error; the windows' signed third-order
    # corrections averaged plus their own-error terms do (measured 0.090 deg, 3.6x)
    from types import SimpleNamespace

    import swingspring_mj as ss
    from swingspring_mj.analysis.study_theory_error import reference
    from swingspring_mj.fit._fit import _own_error_of_mean, _theory_step
    from swingspring_mj.theory import theory_domain

    params, state = lab_spring(), lab_state(lab_spring())
    traj = ss.simulate("exact", state, params, duration=300.0)
    idx = [int(np.argmin(np.abs(traj.t - t))) for t in np.arange(0.0, 300.0, 25.0)]
    states = [np.concatenate([traj.pos[i], traj.vel[i]]) for i in idx]
    steps = [_theory_step(params, s) for s in states]
    exact_step = reference(state, params, 20.05)[0]
    err = abs(float(np.mean(steps)) - exact_step)
    est = _own_error_of_mean(params, SimpleNamespace(states=states), list(range(12)), steps)
    assert err < est < 10.0 * err
    first = theory_domain(ss.InitialState(traj.pos[0], traj.vel[0]), params)
    assert first.precession_error_deg < err
