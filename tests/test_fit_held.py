"""``swingspring fit`` with a held loss the clip contradicts (issue 22, today's audit).

A loss held by ``--fixed`` far above the clip's own decay (a drag of 1 N s/m on a 0.2 kg bob:
the swing gone in 2 m / c = 0.4 s, against a clip that does not decay) used to run for minutes,
its trial models going unstable. Now: refused at once with the decay it implies and the value
to hold; a trial rollout that goes unstable is a rejected step (NaN residual), never a state
MuJoCo reset; each solve's trial rollouts are bounded. Cheap: one 61 s clip sampled at 50 Hz,
measured once per test; no full fit runs here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("mujoco.sysid")
pytest.importorskip("absl")

from swingspring_mj.analysis.fit_clips import model_run
from swingspring_mj.analysis.make_tracked_sample import degrade, lab_spring, lab_state, write_csv
from swingspring_mj.cli import main as cli_main


@pytest.fixture(scope="module")
def lossless_clip():
    """61 s of the project's MJCF without losses (three modulation cycles), as a tracker's
    mm CSV would give it: the swing does not decay."""
    params = lab_spring()
    run = model_run(params, lab_state(params), 61.0, sample_dt=0.02)
    return params, degrade(run, duration=60.0, seed=5)


@pytest.fixture
def no_rollout(monkeypatch):
    """Fail the test if the fit gets as far as its multiple shooting (a refusal must come
    first, from the measurement alone)."""
    import swingspring_mj.fit._fit as fit_mod

    def refuse(*args, **kwargs):
        raise AssertionError("the fit started its rollouts")

    monkeypatch.setattr(fit_mod, "Shooting", refuse)


@pytest.mark.parametrize(
    ("fixed", "words"),
    [
        (["--fixed", "linear_drag=1"], ["linear_drag=1 N s/m", "2 m / c = 0.4 s"]),
        (["--fixed", "spring_damping=1"], ["spring_damping=1 N s/m", "about 0.8 s"]),
        (["--fixed", "quadratic_drag=6"], ["quadratic_drag=6 kg/m", "decay in about"]),
        # the real spring's point pre-fit holds the same loss: refused the same way
        (
            ["--fixed", "linear_drag=1", "--spring-mass", "0.02", "--segments", "2"],
            ["linear_drag=1 N s/m", "2 m / c = 0.4 s"],
        ),
    ],
)
def test_a_held_loss_the_clip_contradicts_is_refused_at_once(
    tmp_path, capsys, lossless_clip, no_rollout, fixed, words
):
    _, clip = lossless_clip
    path = write_csv(tmp_path / "clip.csv", clip)
    assert cli_main(["fit", str(path), "--units", "mm", "--mass", "0.2", *fixed]) == 2
    err = capsys.readouterr().err
    for word in [*words, "does not decay measurably", "at most", "or leave it free"]:
        assert word in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_held_loss_check_refuses_warns_or_passes(lossless_clip):
    """The thresholds: a swing decay time below a tenth of the clip's (here its span, 60 s: it
    does not decay) is refused, below half of it warned about, above it passed silently."""
    from swingspring_mj.core._errors import InputError
    from swingspring_mj.fit._fit import _Clip, _measure, held_loss_check

    params, clip = lossless_clip
    t, obs = clip["t"], 1e-3 * np.column_stack([clip["x"], clip["y"]])  # the CSV's mm in m
    measured = _measure(t, obs[:, 0], obs[:, 1], None)
    assert not measured.decay["decaying"]
    c = _Clip(t=t, obs=obs, measured=measured)
    span = float(t[-1] - t[0])
    free = [0, 1, 2, 5, 6]  # the linear drag held

    def check(tau):  # hold the drag whose swing decay time 2 m / c is tau
        shared = np.array([0.78, 1.56, 0.0, 2 * params.m / tau, 0.0, 0.0, 0.0, 0.0])
        return held_loss_check(c, shared, free, params.m)

    with pytest.raises(InputError, match="times longer"):
        check(0.09 * span)
    assert "may keep the fit from the clip's noise" in check(0.3 * span)
    assert check(0.6 * span) is None
    shared = np.array([0.78, 1.56, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # a drag held at 0: no loss
    assert held_loss_check(c, shared, free, params.m) is None
    # a held loss at the float range's end (its decay time 0 s): said so, without numpy's
    # overflow warnings or "inf times longer ... at most 0"
    import warnings

    shared = np.array([0.78, 1.56, 0.0, 0.0, 1e308, 0.0, 0.0, 0.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InputError, match="beyond any swing") as exc:
            held_loss_check(c, shared, [0, 1, 2, 3, 5, 6], params.m)
    assert "inf" not in str(exc.value) and "at most 0" not in str(exc.value)


def _shooting(clip, params, windows=2):
    from swingspring_mj.fit._shooting import OMEGA_DT, Shooting, Windows

    t = clip["t"][clip["t"] <= 20.0]
    obs = 1e-3 * np.column_stack([clip["x"], clip["y"]])[: t.size]
    dt = OMEGA_DT / params.omega_Z
    return Shooting(t, obs, Windows.split(t, windows), params.m, params.g, dt)


def test_an_unstable_trial_is_a_rejected_step_not_a_reset_state(lossless_clip):
    """A drag beyond explicit RK4's stability at the fit's step (c / m dt = 3 > 2.785, the
    stability limit on the negative real axis) makes MuJoCo warn and reset the data, so its
    rollout is finite but wrong: flagged, it gives a NaN residual (mujoco.minimize retries a
    non-finite trial with more regularisation) and predict() raises RunFailed. The same
    windows with a drag of 1 N s/m (c / m dt = 0.1, the audit's held value) run stably:
    that held value was never the time step's fault."""
    from swingspring_mj.core._errors import RunFailed
    from swingspring_mj.core._mujoco_runner import install_warning_handler

    install_warning_handler()  # MuJoCo's warnings off the console
    params, clip = lossless_clip
    shoot = _shooting(clip, params)
    f_r, f_z = params.omega_R / (2 * math.pi), params.omega_Z / (2 * math.pi)
    states = np.array([[0.02, 0.0, 0.0, 0.0, 0.05, 0.0]] * 2)
    c_unstable = 3.0 * params.m / shoot.dt
    stable = np.array([f_r, f_z, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    unstable = stable.copy()
    unstable[3] = c_unstable
    assert np.all(np.isfinite(shoot.residual(stable, states)))
    assert np.all(np.isnan(shoot.residual(unstable, states)))
    with pytest.raises(RunFailed, match="unstable"):
        shoot.predict([shoot.model(unstable)], [unstable], [states])
    # a solve that starts there has no step to take: said at once, not retried
    from swingspring_mj.fit._solve import solve

    with pytest.raises(RunFailed, match="starting model goes unstable"):
        solve(shoot, unstable, states, [0, 1], [], {}, 0.02, noise_m=5e-4, max_iters=2)


def test_each_solve_is_bounded_when_every_trial_is_rejected(lossless_clip, monkeypatch):
    """Every trial step rejected (a NaN residual away from the start): mujoco.minimize would
    raise its regulariser by 10^0.1 per trial, 140 trials per iteration; the solve stops after
    EVALS_PER_ITER * max_iters trial rollouts at the best point seen (the start), says so and
    still gives finite intervals' inputs (the Jacobian there)."""
    from swingspring_mj.fit import _solve

    params, clip = lossless_clip
    shoot = _shooting(clip, params)
    f_r, f_z = params.omega_R / (2 * math.pi), params.omega_Z / (2 * math.pi)
    shared0 = np.array([f_r, f_z, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    states0 = np.array([[0.02, 0.0, 0.0, 0.0, 0.05, 0.0]] * 2)
    real = shoot.residual
    calls = []

    def residual(shared, states):
        calls.append(1)
        r = real(shared, states)
        return r if np.array_equal(states, states0) else np.full_like(r, np.nan)

    monkeypatch.setattr(shoot, "residual", residual)
    sol = _solve.solve(
        shoot,
        shared0,
        states0,
        [0, 1],
        list(range(6)),
        {0: (0.5, 1.0), 1: (1.0, 2.0)},
        0.02,
        noise_m=5e-4,
        max_iters=2,
    )
    budget = _solve.EVALS_PER_ITER * 2
    assert "trial rollouts used up" in sol.status and not sol.converged
    # the budget's evaluations, plus the best point's and the final residual's
    assert len(calls) <= budget + 3
    np.testing.assert_array_equal(sol.states, states0)
    assert np.all(np.isfinite(sol.residual)) and np.all(np.isfinite(sol.jacobian))


def test_a_real_spring_the_point_prefit_leaves_anti_damped_is_refused_with_the_held_loss():
    """The real spring (--spring-mass 0.02 --segments 2) started from a point pre-fit that
    offset a held drag with a negative spring damping (the sample with linear_drag=0.006:
    -0.00827 N s/m): its coil's own modes grow, MuJoCo resets the run; the fit says so with
    the held loss and its fix, instead of fitting reset states. The same spring without the
    negative damping runs."""
    from types import SimpleNamespace

    from swingspring_mj.cli import build_parser
    from swingspring_mj.cli._spring_options import spring_options_from
    from swingspring_mj.core._errors import InputError, RunFailed
    from swingspring_mj.core._mujoco_runner import install_warning_handler
    from swingspring_mj.fit._real import RealSpring, _cannot_start
    from swingspring_mj.fit._shooting import aligned_step

    install_warning_handler()
    args = build_parser("fit").parse_args(
        ["fit", "clip.csv", "--spring-mass", "0.02", "--segments", "2"]
    )
    spring = RealSpring(0.2, 9.81, spring_options_from(args))
    k0, l0 = spring.invert(0.788782, 1.589416)
    state = np.array([0.04, 0.0, 0.005, 0.0, 0.15, 0.0])
    shared = np.array([k0, l0, 0.0, 0.006, 0.0, 0.0, 0.0, 0.0])
    dt = aligned_step(25.0, spring.time_step(shared))
    assert np.all(np.isfinite(spring.restart_jump(shared, state, 25.0, dt)))
    shared[2] = -0.00827
    with pytest.raises(RunFailed, match="unstable"):
        spring.restart_jump(shared, state, 25.0, dt)
    held = (
        "the held linear_drag=0.006 N s/m makes the swing amplitude decay in 2 m / c = 66.7 s, "
        "but the clip's swing does not decay measurably over its 300 s: the held value may "
        "keep the fit from the clip's noise"
    )
    point = SimpleNamespace(residual_rms_m=8.47e-3, noise_m=4.94e-4, warnings=[held])
    exc = _cannot_start(point, shared)
    assert isinstance(exc, InputError) and exc.parameter == "fixed"
    for words in ("-0.00827 N s/m is negative", "linear_drag=0.006", "leave it free", "8.47 mm"):
        assert words in str(exc)
    point.warnings = []  # nothing held: a failed run, with what to try
    assert isinstance(_cannot_start(point, shared), RunFailed)
