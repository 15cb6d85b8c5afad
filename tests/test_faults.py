"""Hostile input to the core and the engines (issue 14): one clear error, no traceback, no
runaway, no silent wrong answer, nothing left in the working folder."""

from __future__ import annotations

import dataclasses
import math
import os

import mujoco
import numpy as np
import pytest

from swingspring_mj import (
    PAPER_PARAMS,
    PAPER_STATE,
    InitialState,
    InputError,
    RunFailed,
    SpringParams,
    SwingSpringError,
)
from swingspring_mj._engines import (
    ENGINES,
    check_result,
    check_run,
    energy_bound,
    estimate_run,
    simulate,
)
from swingspring_mj._run_checks import (
    DEFAULT_BUDGET,
    MAX_RUN_SECONDS,
    MEMORY_BUDGET_BYTES,
    Budget,
    mujoco_step_seconds,
)
from swingspring_mj.cli import main
from swingspring_mj.core import _model, _ode
from swingspring_mj.core._fast import integrate_separable
from swingspring_mj.core._sampling import Sampling

THROUGH_PIVOT = "the bob passed through the pivot at t = "
OUT_OF_RANGE = "far outside the swinging spring's range"


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def assert_clean_refusal(code, err, *needles, status=2):
    # 2: bad input (InputError); 1: a run that failed (RunFailed)
    assert code == status, err
    assert "Traceback" not in err and "Warning" not in err
    # one error line (after the warnings and status lines the command may print first)
    lines = err.strip().splitlines()
    assert lines[-1].startswith("swingspring: error: ")
    assert not any(line.startswith("swingspring: error: ") for line in lines[:-1])
    for needle in needles:
        assert needle in err, err


# ----------------------------------------------------------------------------- 1. budget
@pytest.mark.parametrize(
    "argv, needles",
    [
        (["--length", "1e308"], ["pivot height 2 l = inf", "(set with --length)"]),
        (["--duration", "1e15"], ["would keep 2e+16 samples", "PiB", "(set with --duration)"]),
        (["--sample-dt", "1e-10", "--dt", "1e-10"], ["would keep 1e+13 samples"]),
        # 2e8 samples, 22 GiB: more than the budget and, on the test machine, than half its RAM
        (["--duration", "1e7"], ["would keep 2e+08 samples (22.4 GiB)"]),
        (["--dt", "1e-9"], ["would take about", "RK4 steps of 1e-09 s", "(set with --allow-long)"]),
        (["--duration", "1e6", "--sample-dt", "1"], ["would take about 3.", "--allow-long"]),
    ],
)
def test_runaway_runs_are_refused_up_front_with_the_estimate(
    tmp_path, capsys, monkeypatch, argv, needles
):
    from swingspring_mj import _engines

    def no_run(engine):
        raise AssertionError(f"the {engine} engine was started: not refused up front")

    # refused before any work: no engine's runner is even looked up
    monkeypatch.setattr(_engines.Engine, "runner", property(lambda info: no_run(info.name)))
    out_file = tmp_path / "x.npz"
    code, _, err = run(capsys, "simulate", *argv, "--out", str(out_file))
    assert_clean_refusal(code, err, *needles)
    assert os.listdir(tmp_path) == []


def test_the_override_lifts_the_budget_but_not_the_memory_of_the_machine():
    long = {"duration": 1e6, "sample_dt": 1.0}
    with pytest.raises(SwingSpringError, match="would take about") as info:
        check_run("mujoco", PAPER_STATE, PAPER_PARAMS, **long)
    assert info.value.parameter == "allow_long" and "--" not in str(info.value)
    check_run("mujoco", PAPER_STATE, PAPER_PARAMS, **long, allow_long=True)
    with pytest.raises(SwingSpringError, match="this computer's memory"):
        check_run(
            "mujoco", PAPER_STATE, PAPER_PARAMS, duration=1e15, sample_dt=0.05, allow_long=True
        )


def test_the_estimate_counts_samples_memory_and_steps():
    sampling = Sampling.make(1000.0, 0.05)
    mj = estimate_run("mujoco", PAPER_PARAMS, sampling)
    assert mj.samples == 20001 and mj.memory_bytes == 20001 * 120
    assert mj.steps == pytest.approx(800_000)
    assert 1.0 < mj.seconds < MAX_RUN_SECONDS  # the paper's run takes ~10 s
    exact = estimate_run("exact", PAPER_PARAMS, sampling)
    assert exact.steps == pytest.approx(40_000) and exact.seconds < 1.0
    batch = estimate_run("mujoco", PAPER_PARAMS, sampling, nstates=100)
    assert batch.memory_bytes == 100 * mj.memory_bytes < MEMORY_BUDGET_BYTES
    for engine in ENGINES:  # every engine within the budget for the paper's run
        check_run(engine, PAPER_STATE, PAPER_PARAMS, duration=1000.0)


def test_the_estimate_of_a_segmented_coil_counts_its_dearer_steps():
    from swingspring_mj import SpringOptions

    # the bare RK4 step of a 16-segment chain measured at 10.4 times the point mass's (72.0
    # against 6.95 us, _run_checks.CHAIN_STEP_US_MEASURED); the cost model within 10 %
    assert mujoco_step_seconds(16) / mujoco_step_seconds(1) == pytest.approx(10.4, rel=0.1)
    assert mujoco_step_seconds(1) == 15e-6  # MUJOCO_STEP_SECONDS, the point mass
    sampling = Sampling.make(40_000.0, 0.05)
    coil = {"options": SpringOptions(spring_mass_kg=0.1, segments=16, coil_model="chain")}
    point = estimate_run("mujoco", PAPER_PARAMS, sampling)
    chain = estimate_run("mujoco", PAPER_PARAMS, sampling, options=coil)
    assert chain.seconds == pytest.approx(point.seconds * mujoco_step_seconds(16) / 15e-6)
    # 40,000 s: ~8 minutes for the point mass, over an hour for the chain at 1.25 ms
    assert point.seconds < MAX_RUN_SECONDS < chain.seconds
    assert "148 us each (16-segment chain)" in chain.what


@pytest.mark.parametrize("index, segments", list(enumerate((4, 8, 16, 32))))
def test_the_estimate_of_a_coil_follows_its_models_measured_step(index, segments):
    from swingspring_mj import SpringOptions
    from swingspring_mj._run_checks import (
        CHAIN_STEP_US_MEASURED,
        MUJOCO_STEP_SECONDS,
        POINT_STEP_US_MEASURED,
        TENDON_STEP_US_MEASURED,
        TREE_STEP_US_MEASURED,
    )
    from swingspring_mj.core.real_spring.geometry import coil_kind

    # the cost model of a measured run: its steps at the bare step measured for its coil model
    # (beside the point mass's, in one run of the benchmark), with the margin the point mass's
    # estimate keeps over its own measured step (15 us against ~5.6: the upper end, a loaded
    # machine); the estimate must be within 15 % of it (the fits' error), for every model
    margin = MUJOCO_STEP_SECONDS * 1e6 / POINT_STEP_US_MEASURED
    sampling = Sampling.make(100.0, 0.05)
    auto = SpringOptions(spring_mass_kg=0.1, segments=segments)  # a point bob: the tendons
    assert coil_kind(PAPER_PARAMS, auto) == "tendons"
    stiff = dataclasses.replace(auto, bending_stiffness_nm_per_rad=1e-3)  # only the chain has it
    assert coil_kind(PAPER_PARAMS, stiff) == "chain"
    tree = dataclasses.replace(auto, coil_model="tree")  # only when asked for
    for options, measured_us in (
        (auto, TENDON_STEP_US_MEASURED[index]),
        (stiff, CHAIN_STEP_US_MEASURED[index]),
        (tree, TREE_STEP_US_MEASURED[index]),
    ):
        est = estimate_run(
            "mujoco", PAPER_PARAMS, sampling, dt=2.5e-3, options={"options": options}
        )
        assert est.steps == pytest.approx(40_000)
        model_s = est.steps * measured_us * 1e-6 * margin
        assert est.seconds == pytest.approx(model_s, rel=0.15), (options, est.what)
        assert f"({segments}-segment {'tree tendon coil' if options is tree else ''}" in est.what
    forced = dataclasses.replace(auto, coil_model="chain")  # a forced model is counted as such
    assert estimate_run(
        "mujoco", PAPER_PARAMS, sampling, options={"options": forced}
    ).seconds == pytest.approx(
        estimate_run("mujoco", PAPER_PARAMS, sampling, options={"options": stiff}).seconds
    )


def test_the_budget_is_an_argument_with_the_default_limits(tmp_path, capsys):
    assert DEFAULT_BUDGET == Budget(MEMORY_BUDGET_BYTES, MAX_RUN_SECONDS)
    # the paper's 1000 s run: ~10 s of MuJoCo and 2.4 MB of samples (the estimate above)
    run = {"duration": 1000.0, "sample_dt": 0.05}
    check_run("mujoco", PAPER_STATE, PAPER_PARAMS, **run)
    with pytest.raises(SwingSpringError, match=r"more than the limit of 1 s") as err:
        check_run("mujoco", PAPER_STATE, PAPER_PARAMS, **run, budget=Budget(seconds=1.0))
    assert err.value.parameter == "allow_long"
    with pytest.raises(SwingSpringError, match=r"more than the budget of 1 MiB"):
        simulate("exact", duration=1000.0, budget=Budget(memory_bytes=2**20))
    one_second = Budget(seconds=1.0)
    check_run("mujoco", PAPER_STATE, PAPER_PARAMS, **run, budget=one_second, allow_long=True)
    # the command line passes it on (main's keyword, for tests and embedding programs)
    argv = ["simulate", "--duration", "1000", "--out", str(tmp_path / "r.npz")]
    assert main(argv, budget=Budget(seconds=1.0)) == 2
    assert "more than the limit of 1 s" in capsys.readouterr().err
    assert os.listdir(tmp_path) == []
    for bad in (0.0, -1.0, math.nan, "1", True):
        with pytest.raises(SwingSpringError, match="is not a positive number"):
            Budget(seconds=bad)
    with pytest.raises(SwingSpringError, match="is not a Budget"):
        check_run("exact", PAPER_STATE, PAPER_PARAMS, **run, budget=3600.0)


def test_overflowing_sample_counts_are_refused_not_raised():
    with pytest.raises(SwingSpringError, match="more than any computer holds"):
        Sampling.make(1e308, 1e-300)


@pytest.mark.parametrize("command", ["simulate", "precession", "compare", "render", "swing-plane"])
def test_every_running_command_has_the_override(capsys, command):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    assert "--allow-long" in capsys.readouterr().out


# ----------------------------------------------------------------------------- 2. small springs
SMALL = SpringParams(m=0.01, l=0.1, g=9.81, k=3.924)  # a 10 g bob on a 10 cm spring, resonant


def test_a_small_spring_builds_and_its_inertia_stays_negligible():
    model = _model.build_model(SMALL)
    bob = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "bob")
    assert np.all(model.body_inertia[bob] >= 10 * mujoco.mjMINVAL)
    # the MuJoCo run agrees with the exact engine (no inertia at all) to 6e-8 of the amplitude
    # at a fine step: the inertia floor changes the pendular moment by 1e-9 only
    scale = np.sqrt(SMALL.g / SMALL.l) / np.pi
    state = InitialState((0.0006, 0.0, 0.0012), (0.0, 0.000489 * scale, 0.0))
    a = simulate("mujoco", state, SMALL, duration=20.0, dt=0.000625)
    b = simulate("exact", state, SMALL, duration=20.0, rtol=1e-13, atol=1e-16)
    assert np.max(np.abs(a.pos - b.pos)) < 1e-6 * np.max(np.abs(b.pos))


def test_the_paper_model_keeps_the_files_inertia_exactly():
    from_file = mujoco.MjModel.from_xml_path(str(_model.MODEL_PATH))
    built = _model.build_model(PAPER_PARAMS)
    assert np.array_equal(built.body_inertia, from_file.body_inertia)
    assert _model.bob_inertia(PAPER_PARAMS) == 1e-12


def test_mujoco_errors_never_reach_the_user_raw(monkeypatch):
    def broken(self):
        raise ValueError("Error: something MuJoCo did not like")

    monkeypatch.setattr(mujoco.MjSpec, "compile", broken)
    params = SpringParams(m=1.2345, l=1.0, g=9.81, k=50.0)  # not in the model cache
    with pytest.raises(SwingSpringError, match=r"MuJoCo cannot build the spring with m = 1\.2345"):
        _model.build_model(params)
    with pytest.raises(SwingSpringError, match="below the 1e-13 kg MuJoCo can simulate") as info:
        _model.build_model(SpringParams(m=1e-16, l=0.1, g=9.81, k=1e-13))
    assert info.value.parameter == "m"


# ----------------------------------------------------------------------------- 3, 7. the pivot
UP_THROUGH = InitialState((0.0, 0.0, 0.0), (0.0, 0.0, 50.0))


@pytest.mark.filterwarnings("ignore::swingspring_mj.SmallAmplitudeWarning")
@pytest.mark.parametrize(
    "engine, options",
    [
        ("exact", {}),
        ("exact", {"method": "DOP853"}),
        ("exact", {"scheme": "leapfrog", "step": 0.001}),
        ("cubic", {}),
        ("mujoco", {}),
    ],
)
def test_every_engine_refuses_the_bob_through_the_pivot(engine, options):
    with pytest.raises(SwingSpringError, match=THROUGH_PIVOT) as info:
        simulate(engine, UP_THROUGH, duration=10.0, **options)
    assert OUT_OF_RANGE in str(info.value) and info.value.parameter == "state"
    # a failed run, not bad input: the CLI exits 1
    assert isinstance(info.value, RunFailed) and not isinstance(info.value, ValueError)


def test_the_numpy_fallback_refuses_it_too():
    with pytest.raises(SwingSpringError, match=THROUGH_PIVOT):
        integrate_separable(
            "exact", PAPER_PARAMS, UP_THROUGH.as_array(), duration=5.0, backend="numpy"
        )


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--ic", "0", "0", "0", "0", "0", "20", "--duration", "20"],
        ["simulate", "--ic", "0", "0", "-100", "0", "0", "0", "--duration", "20"],
        ["simulate", "--engine", "exact", "--ic", "0", "0", "0", "0", "0", "50"],
        ["simulate", "--engine", "cubic", "--ic", "0", "0", "0", "0", "0", "50"],
        ["precession", "--engine", "exact", "--ic", "0", "0", "0", "0", "0", "50"],
        ["compare", "--ic", "0", "0", "0", "0", "0", "50", "--duration", "20"],
    ],
)
def test_runs_through_the_pivot_exit_1(tmp_path, capsys, monkeypatch, argv):
    monkeypatch.chdir(tmp_path)
    extra = ["--out", "x.npz"] if argv[0] == "simulate" else []
    code, _, err = run(capsys, *argv, *extra)
    assert_clean_refusal(code, err, THROUGH_PIVOT, OUT_OF_RANGE, status=1)
    assert os.listdir(tmp_path) == []  # no output, no MUJOCO_LOG.TXT


def test_an_energy_drift_beyond_the_integrator_is_not_a_result():
    good = simulate("mujoco", duration=50.0)
    assert check_result(good) is good
    bound, why = energy_bound(good)
    assert "RK4" in why and bound < 1e-7 * abs(good.energy[0]) + 1e-8
    drifted = good.energy + np.linspace(0.0, 1e-3, good.n) * good.energy[0]
    bad = dataclasses.replace(good, energy=drifted)
    with pytest.raises(SwingSpringError, match="is not a result: its energy drifted by"):
        check_result(bad)


@pytest.mark.parametrize(
    "engine, options",
    [
        ("mujoco", {"dt": 0.05}),  # the coarsest step allowed: 14 % drift over 1000 s, honest
        ("exact", {"scheme": "leapfrog", "step": 0.05}),
        ("exact", {"rtol": 1e-6}),
        ("cubic", {}),
        ("modulation", {}),
        ("closed-form", {}),
        ("modulation2", {}),  # its reconstructed energy varies by ~1e-3; its N is what it keeps
    ],
)
def test_legitimate_runs_pass_the_result_check(engine, options):
    state = PAPER_STATE.scaled(3.0)  # 3 cm swings, within the cubic theory's range
    simulate(engine, state, duration=1000.0, **options)


def test_a_drift_of_n_is_not_a_result_for_the_second_order_equations():
    good = simulate("modulation2", duration=200.0)
    env = good.envelopes * np.sqrt(np.linspace(1.0, 1.0 + 1e-6, good.n))[:, None]
    with pytest.raises(SwingSpringError, match="its invariant N drifted by"):
        check_result(dataclasses.replace(good, envelopes=env))


def test_the_rest_state_prints_no_nan(tmp_path, capsys):
    code, out, _ = run(
        capsys,
        "simulate",
        "--ic",
        "0",
        "0",
        "0",
        "0",
        "0",
        "0",
        "--duration",
        "5",
        "--out",
        str(tmp_path / "rest.npz"),
    )
    assert code == 0 and "nan" not in out and "max |dE|/E  -" in out


# ----------------------------------------------------------------------------- 8. info
@pytest.mark.parametrize(
    "argv",
    [
        ["--ic", "0", "0", "1", "0", "0", "0"],
        ["--ic", "0", "0", "0.999", "0", "0", "0"],
        ["--ic", "0", "0", "0", "1e150", "0", "0"],
        ["--length", "1e308"],
        ["--mass", "1e-300", "--stiffness", "1e300"],
    ],
)
def test_info_validates_like_simulate(tmp_path, capsys, argv):
    code, _, info_err = run(capsys, "info", *argv)
    assert_clean_refusal(code, info_err)
    code, _, sim_err = run(capsys, "simulate", *argv, "--out", str(tmp_path / "x.npz"))
    assert code == 2 and sim_err == info_err


# ----------------------------------------------------------------------------- 16. the log file
def test_a_mujoco_divergence_leaves_no_log_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SwingSpringError, match="MuJoCo warned mjWARN_BADQACC"):
        simulate("mujoco", InitialState((0.0, 0.0, 0.0), (1e10, 0.0, 0.0)), duration=1.0)
    assert os.listdir(tmp_path) == []


# ----------------------------------------------------------------------------- 17. beyond a theory
# found by the fuzz below: velocities of 300-1000 m/s made the second-order normal form's
# near-identity map diverge to NaN (a raw ValueError from scipy), and its neighbours, tried
# while shrinking, made the envelope equations so stiff that DOP853 stepped for minutes
_FAR_BEYOND = (
    SpringParams(m=14.5, l=1.5, g=52.8, k=6.7 * 14.5 * 52.8 / 1.5),
    InitialState((0.081, 305.6, 0.0), (0.0, 0.0, 977.6)),
)


def test_an_amplitude_beyond_the_normal_form_is_refused_naming_it():
    params, state = _FAR_BEYOND
    with pytest.raises(InputError, match=r"envelope amplitude 306 m .*beyond the second-order"):
        simulate("modulation2", state, params, duration=389.2, sample_dt=0.05)


def test_a_solver_that_grows_stiff_is_stopped_with_run_failed():
    calls = []
    with pytest.raises(RunFailed, match="stopped after 100 evaluations"):
        _ode.integrate(
            lambda t, y: (calls.append(t), -1e6 * y)[1],  # steps of ~1e-6 s over 1000 s
            np.ones(2),
            np.linspace(0.0, 1e3, 3),
            rtol=1e-12,
            atol=1e-17,
            max_evaluations=100,
        )
    assert len(calls) == 100


# ----------------------------------------------------------------------------- fuzz
hypothesis = pytest.importorskip("hypothesis")
st = hypothesis.strategies

# any float a user could type: huge, tiny, negative, zero, non-finite
_ANY = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=1e-3, max_value=1e3),
    st.sampled_from([0.0, -1.0, 1e-300, 1e300, 1e308, 5e-324]),
)


def _mostly(plausible, weird=_ANY):
    """Three times in four a plausible value (so that runs start), else any float."""
    return st.tuples(st.integers(0, 3), plausible, weird).map(lambda c: c[2] if c[0] == 0 else c[1])


_SCALE = _mostly(st.floats(min_value=1e-2, max_value=1e2))
_AMPLITUDE = _mostly(st.floats(min_value=-0.3, max_value=0.3))


@pytest.mark.filterwarnings("ignore::swingspring_mj.SmallAmplitudeWarning")
@hypothesis.settings(max_examples=60, deadline=None, derandomize=True)
@hypothesis.given(
    engine=st.sampled_from(ENGINES),
    m=_SCALE,
    l=_SCALE,
    g=_SCALE,
    k_over_mg_l=_mostly(st.floats(min_value=0.9, max_value=10.0)),
    ic=st.lists(_AMPLITUDE, min_size=6, max_size=6),
    duration=_mostly(st.floats(min_value=0.05, max_value=20.0)),
    sample_dt=_mostly(st.sampled_from([0.05, 0.01, 0.1, 0.025])),
)
def test_fuzz_every_input_is_refused_cleanly_or_runs_within_the_budget(
    engine, m, l, g, k_over_mg_l, ic, duration, sample_dt
):
    """Any numbers: a SwingSpringError before or after the run, or a result; nothing else, and
    nothing estimated beyond a few seconds is started (the budget refuses what would run away)."""
    with np.errstate(all="ignore"):  # the test's own k may overflow: the library must say so
        k = float(np.float64(k_over_mg_l) * m * g / l) if l else math.inf
    try:
        params = SpringParams(m=m, l=l, g=g, k=k)
    except SwingSpringError:
        return
    try:
        state = InitialState.from_array(ic)
        estimate = estimate_run(engine, params, Sampling.make(duration, sample_dt))
        check_run(engine, state, params, duration=duration, sample_dt=sample_dt)
    except SwingSpringError as exc:
        assert str(exc)
        return
    if estimate.seconds > 2.0 or estimate.memory_bytes > 50e6:
        return  # within the budget, but too long for a unit test
    hypothesis.event("ran")
    try:
        traj = simulate(engine, state, params, duration=duration, sample_dt=sample_dt)
    except SwingSpringError:
        hypothesis.event("refused after the run")
        return
    assert np.all(np.isfinite(traj.pos)) and np.all(np.isfinite(traj.energy))
