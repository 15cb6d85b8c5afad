"""The real swinging spring (massive coil, finite bob, losses) against exact answers.

Each check pairs an option of :class:`SpringOptions` with a result known in closed form:
the continuum vertical mode ``beta tan(beta) = M/m``, the physical pendulum, the damped
oscillator, MuJoCo's documented ellipsoid drag law and the energy balance with the dissipated
power. Frequencies come from the linearised MuJoCo model (:func:`small_oscillations`); the
time-domain checks run the same model with ``mujoco.rollout``.
"""

from __future__ import annotations

import math
import re

import mujoco
import numpy as np
import pytest
from conftest import zero_crossing_frequency
from scipy.integrate import cumulative_trapezoid, quad, solve_ivp

from swingspring_mj import (
    PAPER_PARAMS,
    PAPER_STATE,
    InitialState,
    OwnFrequencies,
    SpringParams,
    SwingSpringError,
)
from swingspring_mj.core._model import build_model
from swingspring_mj.core._mujoco_engine import simulate_mujoco
from swingspring_mj.core._sampling import DEFAULT_DT
from swingspring_mj.core._spring_options import (
    MAX_OMEGA_DT,
    SEGMENTED_DT,
    STANDARD_AIR,
    SpringOptions,
    check_real_time_step,
    default_real_time_step,
    equilibrium_length,
    rest_length,
    run_real_spring,
    segment_lengths,
)
from swingspring_mj.core._tune import (
    continuum_vertical_omega,
    fastest_mode,
    small_oscillations,
    tune,
)

G, K, L0 = PAPER_PARAMS.g, PAPER_PARAMS.k, PAPER_PARAMS.l0


def hanging(m: float, spring_mass: float = 0.0, l0: float = L0) -> SpringParams:
    """The paper's spring (k, g, L0) with bob ``m`` and coil ``M``, at its equilibrium length."""
    return SpringParams(m=m, l=equilibrium_length(l0, m, G, K, spring_mass), g=G, k=K)


# ----------------------------------------------------------------- the default is unchanged
def _model_arrays(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    out = {}
    for name in dir(model):
        if name.startswith("_"):
            continue
        value = getattr(model, name)
        if isinstance(value, np.ndarray):
            out[name] = value
    return out


def test_default_options_build_the_point_mass_model_bit_for_bit():
    for params in (PAPER_PARAMS, SpringParams(m=0.3, l=0.5, k=20.0)):
        plain = _model_arrays(build_model(params))
        with_opts = _model_arrays(build_model(params, options=SpringOptions()))
        assert plain.keys() == with_opts.keys()
        for name, arr in plain.items():
            assert np.array_equal(arr, with_opts[name]), name
        assert (
            build_model(params).opt.timestep
            == build_model(params, options=SpringOptions()).opt.timestep
        )


def test_default_options_give_the_identical_trajectory():
    ref = simulate_mujoco(PAPER_STATE, duration=20.0)
    same = simulate_mujoco(PAPER_STATE, duration=20.0, options=SpringOptions())
    assert np.array_equal(ref.pos, same.pos) and np.array_equal(ref.vel, same.vel)
    assert np.array_equal(ref.energy, same.energy)
    # the real-spring runner on the default model steps the same rollout: same positions,
    # and MuJoCo's energy equals the exact formula to the rounding of its absolute energy
    # (~20 J of gravity and spring, minus the resting value: ~1e-14 J)
    real = run_real_spring(PAPER_STATE, duration=20.0).trajectory
    assert np.array_equal(ref.pos, real.pos)
    assert np.max(np.abs(real.energy - ref.energy)) < 1e-13


@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [
        ({"spring_mass_kg": -0.1}, "spring_mass_kg"),
        ({"spring_mass_kg": float("nan")}, "spring_mass_kg"),
        ({"spring_mass_kg": 0.1, "segments": 0}, "segments"),
        ({"spring_mass_kg": 0.1, "segments": 2.5}, "segments"),
        ({"segments": 4}, "spring_mass_kg"),
        ({"bob_radius_m": -1.0}, "bob_radius_m"),
        ({"bending_stiffness_nm_per_rad": -1.0}, "bending_stiffness_nm_per_rad"),
        ({"damping_ns_per_m": "x"}, "damping_ns_per_m"),
        ({"air_density_kg_m3": 1.2}, "bob_radius_m"),
        ({"bob_radius_m": 0.05, "bob_shape": "cube"}, "bob_shape"),
        ({"spring_mass_kg": 0.1, "coil_radius_m": 0.0}, "coil_radius_m"),
    ],
)
def test_bad_options_are_refused_with_the_parameter(kwargs, parameter):
    # the library names the quantity (parameter=), never a flag: the CLI adds the flag
    with pytest.raises(SwingSpringError) as info:
        SpringOptions(**kwargs)
    assert info.value.parameter == parameter
    assert "--" not in str(info.value)


def test_impossible_geometry_is_refused():
    # a coil so heavy that its own weight stretches it beyond l: L0 <= 0
    with pytest.raises(SwingSpringError, match="unstretched length"):
        segment_lengths(PAPER_PARAMS, SpringOptions(spring_mass_kg=7.0, segments=4))
    with pytest.raises(SwingSpringError, match="bob radius") as info:
        segment_lengths(PAPER_PARAMS, SpringOptions(bob_radius_m=0.6))
    assert info.value.parameter == "bob_radius_m"


def test_other_engines_refuse_a_real_spring():
    from swingspring_mj._engines import check_engine_options

    check_engine_options("mujoco", SpringOptions(spring_mass_kg=0.1))
    check_engine_options("exact", SpringOptions())
    check_engine_options("exact", None)
    with pytest.raises(SwingSpringError) as info:
        check_engine_options("exact", SpringOptions(spring_mass_kg=0.1, segments=4))
    message = str(info.value)
    assert message.startswith("the exact engine models the point-mass spring")
    assert "spring mass 0.1 kg" in message and "4 segments" in message
    assert "need the mujoco engine" in message and "\n" not in message


def test_coarse_time_step_for_a_light_coil_is_refused():
    # 16 segments of a 1 g coil: the fastest axial mode is ~2 n sqrt(k/M) ~ 6000 rad/s
    opts = SpringOptions(spring_mass_kg=0.001, segments=16)
    with pytest.raises(SwingSpringError, match="time step") as info:
        run_real_spring(PAPER_STATE, hanging(1.0, 0.001), opts, duration=1.0, dt=DEFAULT_DT)
    assert info.value.parameter == "dt"
    # the limit the message states (rounded down) is a step the check accepts
    limit = float(re.search(r"needs dt <= ([0-9.e-]+) s", str(info.value)).group(1))
    model = build_model(hanging(1.0, 0.001), options=opts)
    check_real_time_step(model, limit, opts)
    assert "leave dt unset for the default" in str(info.value)


# ----------------------------------------------------------------- the default time step
def test_default_step_of_a_segmented_coil():
    w = 600.0  # rad/s: 2.5 ms resolves it (omega dt = 1.5)
    assert default_real_time_step(w, 0.05) == SEGMENTED_DT == 2 * DEFAULT_DT
    # a sample interval 2.5 ms does not divide: the largest step below that does
    assert default_real_time_step(w, 0.00375) == pytest.approx(0.00375 / 2, rel=1e-15)
    # a spring faster than the paper's (T_Z = 0.5 s): 2.5 ms would be T_Z/200, so the
    # point-mass step; T_Z = 0.75 s is the edge (T_Z/300)
    assert default_real_time_step(w, 0.05, period_z=0.5) == DEFAULT_DT
    assert default_real_time_step(w, 0.05, period_z=0.75) == SEGMENTED_DT
    assert default_real_time_step(w, 0.05, period_z=0.74) == DEFAULT_DT
    # a fast coil: the largest step dividing the sample interval with omega dt <= MAX_OMEGA_DT
    for w in (800.0, 899.0, 1500.0, 6000.0, 1e5):
        for sample_dt in (0.05, 0.01, 0.0375):
            dt = default_real_time_step(w, sample_dt)
            steps = round(sample_dt / dt)
            assert sample_dt / dt == pytest.approx(steps, rel=1e-12)
            assert w * dt <= MAX_OMEGA_DT < w * sample_dt / (steps - 1) or steps == 1
    assert default_real_time_step(899.0, 0.05) == pytest.approx(0.002, rel=1e-15)  # not 1.25 ms


def test_default_step_adapts_to_a_light_coil_and_single_segments_keep_the_model_step():
    # the 1 g coil refused above at 1.25 ms runs at the default, at a step that resolves it
    opts = SpringOptions(spring_mass_kg=0.001, segments=16)
    params = hanging(1.0, 0.001)
    traj = run_real_spring(PAPER_STATE, params, opts, duration=0.2).trajectory
    dt = traj.settings["dt"]
    w = fastest_mode(build_model(params, options=opts))
    assert w * dt <= MAX_OMEGA_DT < 2 * w * dt
    # a spring twice as fast as the paper's (T_Z = 0.5 s): stepped as finely as the point mass
    fast = run_real_spring(
        PAPER_STATE, hanging(0.25, 0.05), SpringOptions(spring_mass_kg=0.05, segments=4),
        duration=0.2,
    )  # fmt: skip
    assert fast.trajectory.settings["dt"] == DEFAULT_DT
    # one segment (finite bob, losses) is the cheap 4-dof model: the strict model step
    bob = SpringOptions(bob_radius_m=0.05, damping_ns_per_m=0.01)
    assert run_real_spring(PAPER_STATE, duration=0.2, options=bob).trajectory.settings[
        "dt"
    ] == pytest.approx(DEFAULT_DT, rel=0, abs=0)


def test_default_step_of_a_segmented_coil_follows_the_bob_like_a_fine_step():
    # 8 segments of a 0.1 kg coil (re-tuned bob), 100 s from the paper's state: the default
    # 2.5 ms against a 4x finer step: measured 1.7e-7 m, 7e-6 of the 0.025 m swing (n = 16:
    # 1.8e-7 m; over 1000 s 6e-7 m against a 0.3 ms run); a 5 ms step gives 3.1e-5. The
    # bound, 1e-5 of the swing (~1e-5 rad of azimuth), is 20 times finer than the 0.01 deg
    # a step is measured to, and catches a default twice as coarse.
    opts = SpringOptions(spring_mass_kg=0.1, segments=8)
    params = tune(
        stiffness_n_per_m=K, rest_length_m=L0, spring_mass_kg=0.1, segments=8, gravity_m_s2=G
    ).params()
    coarse = run_real_spring(PAPER_STATE, params, opts, duration=100.0).trajectory
    fine = run_real_spring(
        PAPER_STATE, params, opts, duration=100.0, dt=SEGMENTED_DT / 4
    ).trajectory
    assert coarse.settings["dt"] == SEGMENTED_DT
    swing = float(np.max(np.hypot(fine.pos[:, 0], fine.pos[:, 1])))
    error = float(np.max(np.linalg.norm(coarse.pos - fine.pos, axis=1)))
    assert error < 1e-5 * swing, (error, swing)


# ----------------------------------------------------------------------- the hanging chain
def test_chain_hangs_at_rest_with_the_bob_at_l():
    opts = SpringOptions(spring_mass_kg=0.3, segments=8, bob_radius_m=0.05)
    params = hanging(1.0, 0.3)
    assert sum(segment_lengths(params, opts)) == pytest.approx(params.l, rel=1e-14)
    assert rest_length(params, opts) == pytest.approx(L0, rel=1e-14)
    model = build_model(params, options=opts)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    # at qpos0 the accelerations vanish (every slide's springref balances the weight below)
    assert np.max(np.abs(data.qacc)) < 1e-12
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "bob_site")
    assert data.site_xpos[site] == pytest.approx([0, 0, params.l], abs=1e-14)
    run = run_real_spring(InitialState((0, 0, 0), (0, 0, 0)), params, opts, duration=5.0)
    assert np.max(np.abs(run.trajectory.pos)) < 1e-12


def test_straight_initial_state_reaches_the_bob():
    opts = SpringOptions(spring_mass_kg=0.2, segments=6)
    params = hanging(1.0, 0.2)
    run = run_real_spring(PAPER_STATE, params, opts, duration=0.05, sample_dt=0.05)
    tr = run.trajectory
    assert tr.pos[0] == pytest.approx(PAPER_STATE.pos, abs=1e-14)
    assert tr.vel[0] == pytest.approx(PAPER_STATE.vel, abs=1e-14)


# --------------------------------------------------- vertical mode of the massive coil
VERTICAL_N = (4, 8, 16, 32)
VERTICAL_RATIOS = (0.1, 0.25, 0.5)


def _vertical_errors(ratio: float, coil: str = "auto") -> np.ndarray:
    m, big_m = 1.0, ratio
    exact = continuum_vertical_omega(K, m, big_m)
    errs = []
    for n in VERTICAL_N:
        modes = small_oscillations(
            hanging(m, big_m), SpringOptions(spring_mass_kg=big_m, segments=n, coil_model=coil)
        )
        errs.append(abs(modes.bounce_rad_s / exact - 1.0))
    return np.array(errs)


def test_continuum_equation_reduces_to_the_m_over_3_rule():
    # beta tan beta = M/m: for small M/m, omega^2 = k / (m + M/3) (1 + O((M/m)^2))
    for r in (1e-4, 1e-3):
        w = continuum_vertical_omega(K, 1.0, r)
        assert w == pytest.approx(math.sqrt(K / (1.0 + r / 3.0)), rel=r**2)
    # the number: the rule alone is 0.07 % off at M/m = 0.25 (0.060 %)
    off = math.sqrt(K / (1.0 + 0.25 / 3.0)) / continuum_vertical_omega(K, 1.0, 0.25) - 1.0
    assert 5e-4 < off < 7e-4


@pytest.mark.parametrize("coil", ["chain", "tendons", "tree"])
@pytest.mark.parametrize("ratio", VERTICAL_RATIOS)
def test_segmented_vertical_mode_converges_to_the_continuum_at_second_order(ratio, coil):
    # the coil models (the ball-joint chain, the spring tendons, the tree tendon coil)
    # against beta tan beta = M/m
    errs = _vertical_errors(ratio, coil)
    # target: 0.05 % at n = 16 for M/m up to 0.5 (measured: 0.003, 0.007, 0.013 %)
    assert errs[VERTICAL_N.index(16)] < 5e-4
    # better than the M/3 rule the continuum generalises
    rule = abs(math.sqrt(K / (1.0 + ratio / 3.0)) / continuum_vertical_omega(K, 1.0, ratio) - 1)
    assert errs[VERTICAL_N.index(16)] < rule
    # order from the log-log slope over n = 4..32: the trapezoid lumping is second order
    slope = np.polyfit(np.log(VERTICAL_N), np.log(errs), 1)[0]
    assert slope == pytest.approx(-2.0, abs=0.05)


def test_swing_and_bounce_decouple_at_rest():
    modes = small_oscillations(
        hanging(1.0, 0.2), SpringOptions(spring_mass_kg=0.2, segments=8, bob_radius_m=0.05)
    )
    assert modes.coupling < 1e-9


def test_linearisation_matches_mjd_transition_fd():
    # the same modes from MuJoCo's own discrete-time linearisation (it refuses RK4, so with
    # semi-implicit Euler): eigenvalues of A are exp(+-i theta), cos(theta) = 1 - (w dt)^2/2,
    # i.e. theta = w dt (1 + (w dt)^2 / 24 + ...); dt = 1e-4 s makes that 2e-7 at the bounce
    params, opts = hanging(1.0, 0.2), SpringOptions(spring_mass_kg=0.2, segments=4)
    model = build_model(params, timestep=1e-4, options=opts)
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    nv = model.nv
    a = np.zeros((2 * nv, 2 * nv))
    mujoco.mjd_transitionFD(model, data, 1e-7, True, a, None, None, None)
    dt = model.opt.timestep
    theta = np.abs(np.angle(np.linalg.eigvals(a)))
    omegas = np.sqrt(2.0 * (1.0 - np.cos(theta))) / dt  # invert cos(theta) = 1 - (w dt)^2/2
    modes = small_oscillations(params, opts)
    for w in (modes.swing_rad_s, modes.bounce_rad_s):
        assert np.min(np.abs(omegas - w)) < 1e-6 * w


# ------------------------------------------------------- swing: rigid coil, finite bob
def _physical_pendulum_omega(m: float, big_m: float, bob_i: float, rc: float) -> float:
    """Rigid coil + bob about the pivot: omega^2 = g (m l + M <d>) / (I_pivot)."""
    params = hanging(m, big_m)

    def d(xi):  # equilibrium distance from the pivot of the coil's material point xi
        return L0 * xi + G / K * (m * xi + big_m * (xi - xi**2 / 2.0))

    first = quad(d, 0.0, 1.0, epsabs=0, epsrel=1e-13)[0]
    second = quad(lambda x: d(x) ** 2, 0.0, 1.0, epsabs=0, epsrel=1e-13)[0]
    inertia = m * params.l**2 + bob_i + big_m * second + big_m * rc**2 / 2.0
    return math.sqrt(G * (m * params.l + big_m * first) / inertia)


# 1e10 N m/rad puts the bending modes ~1e10 above the swing's w^2, where the slow mode lives in
# the rounding of the fast ones unless the linearisation solves for it from the inverse
@pytest.mark.parametrize("bending", [1e8, 1e10])
def test_rigid_bending_swing_is_the_physical_pendulum(bending):
    m, big_m, r, rc = 1.0, 0.3, 0.05, 0.02
    exact = _physical_pendulum_omega(m, big_m, 0.4 * m * r**2, rc)
    errs = []
    ns = (4, 8, 16)
    for n in ns:
        opts = SpringOptions(
            spring_mass_kg=big_m,
            segments=n,
            bob_radius_m=r,
            coil_radius_m=rc,
            bending_stiffness_nm_per_rad=bending,
        )
        errs.append(abs(small_oscillations(hanging(m, big_m), opts).swing_rad_s / exact - 1))
    # the lumped masses integrate the coil's moments by the trapezoid rule: O(1/n^2)
    assert errs[-1] < 1e-4
    slope = np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert slope == pytest.approx(-2.0, abs=0.1)
    # a freely bending coil swings differently (a chain of pendulums; 8e-4 here): it matters
    free = SpringOptions(spring_mass_kg=big_m, segments=16, bob_radius_m=r, coil_radius_m=rc)
    assert abs(small_oscillations(hanging(m, big_m), free).swing_rad_s / exact - 1) > 5e-4


@pytest.mark.parametrize(("shape", "height"), [("sphere", 0.0), ("cylinder", 0.3)])
def test_finite_bob_pendulum(shape, height):
    m, r = 1.0, 0.15
    opts = SpringOptions(bob_radius_m=r, bob_shape=shape, bob_height_m=height)
    params = hanging(m)
    i_bob = opts.bob_inertia(m)[0]
    exact = math.sqrt(G * params.l / (params.l**2 + i_bob / m))
    assert small_oscillations(params, opts).swing_rad_s == pytest.approx(exact, rel=1e-9)
    # the same in the time domain: a 0.1 mm swing for 20 periods (nonlinear shift ~1e-8)
    tr = run_real_spring(
        InitialState((1e-4, 0, 0), (0, 0, 0)), params, opts, duration=40.0, sample_dt=0.01
    ).trajectory
    assert zero_crossing_frequency(tr.t, tr.x) == pytest.approx(exact, rel=1e-5)


# ------------------------------------------------------------------------------- losses
def test_slide_damping_decays_a_pure_bounce_exactly():
    m, c = 1.0, 0.3
    params = hanging(m)
    opts = SpringOptions(damping_ns_per_m=c)
    z0 = 0.01
    tr = run_real_spring(
        InitialState((0, 0, z0), (0, 0, 0)), params, opts, duration=20.0, sample_dt=0.01
    ).trajectory
    gamma = c / (2 * m)
    wd = math.sqrt(K / m - gamma**2)
    exact = np.exp(-gamma * tr.t) * (z0 * np.cos(wd * tr.t) + gamma * z0 / wd * np.sin(wd * tr.t))
    # linear equation, RK4 at dt = T/800: error ~1e-12 m
    assert np.max(np.abs(tr.z - exact)) < 1e-10
    assert np.max(np.abs(tr.pos[:, :2])) == 0.0


@pytest.mark.parametrize("coil", ["chain", "tendons"])
def test_slide_damping_of_a_massive_coil_is_n_times_per_segment(coil):
    # the whole spring's damping c must give the same decay for one or many segments when the
    # coil's mass is negligible: compare the decay rate of the bounce mode in time
    opts1 = SpringOptions(damping_ns_per_m=0.2)
    opts = SpringOptions(spring_mass_kg=0.01, segments=4, damping_ns_per_m=0.2, coil_model=coil)
    model = build_model(hanging(1.0, 0.01), options=opts)
    if coil == "chain":
        slides = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE]
        assert np.allclose(model.dof_damping[model.jnt_dofadr[slides]], 4 * 0.2)
    else:  # the segments' tendons carry it, the slides none
        assert model.ntendon == 5  # four segments and the viewer's spring_coil
        assert np.allclose(model.tendon_damping[:4], 4 * 0.2)
        assert model.tendon_damping[4] == 0.0
        assert not np.any(model.dof_damping)
    assert build_model(hanging(1.0), options=opts1).dof_damping[3] == 0.2


def _documented_drag(v: float, r: float, rho: float, mu: float) -> float:
    """MuJoCo's ellipsoid model for a sphere translating without rotation along its velocity
    (docs, Fluid forces): f = -(C_blunt rho A_proj |v| + 6 pi mu r) v, A_proj = pi r^2,
    C_blunt = 0.5 (default fluidcoef); the slender and lift terms vanish for a sphere and the
    added-mass terms for a non-rotating body."""
    return -(0.5 * rho * math.pi * r**2 * abs(v) + 6.0 * math.pi * mu * r) * v


def test_fluid_force_on_the_bob_is_the_documented_law():
    r = 0.08
    opts = SpringOptions.with_standard_air(bob_radius_m=r)
    model = build_model(hanging(1.0), options=opts)
    data = mujoco.MjData(model)
    rho, mu = STANDARD_AIR["density_kg_m3"], STANDARD_AIR["viscosity_pa_s"]
    slide = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "slide_1")
    dof = model.jnt_dofadr[slide]
    for vz in (-0.5, 0.02, 1.3):
        data.qvel[:] = 0.0
        data.qvel[dof] = -vz  # the slide axis points down
        mujoco.mj_forward(model, data)
        # generalized force on the slide = -(vertical force)
        assert -data.qfrc_fluid[dof] == pytest.approx(_documented_drag(vz, r, rho, mu), rel=1e-12)


def test_air_drag_bounce_matches_the_drag_law_ode():
    # a bounce in a dense medium (rho = 60 kg/m^3, mu = 1e-3 Pa s) so the drag shows in 20 s;
    # the bob's ODE m z'' = -k z + f(z') solved by scipy to 1e-12 against MuJoCo's RK4
    r, rho, mu, m = 0.1, 60.0, 1e-3, 1.0
    opts = SpringOptions(bob_radius_m=r, air_density_kg_m3=rho, air_viscosity_pa_s=mu)
    params = hanging(m)
    z0 = 0.05
    tr = run_real_spring(
        InitialState((0, 0, z0), (0, 0, 0)), params, opts, duration=20.0, sample_dt=0.01
    ).trajectory
    sol = solve_ivp(
        lambda t, y: [y[1], (-K * y[0] + _documented_drag(y[1], r, rho, mu)) / m],
        (0.0, 20.0),
        [z0, 0.0],
        t_eval=tr.t,
        rtol=1e-12,
        atol=1e-15,
        method="DOP853",
    )
    assert np.max(np.abs(tr.z - sol.y[0])) < 1e-8
    assert abs(tr.z[-100:]).max() < 0.8 * z0  # and it did decay


def test_losses_decrease_energy_by_the_dissipated_power():
    params = hanging(1.0, 0.1)
    opts = SpringOptions.with_standard_air(
        spring_mass_kg=0.1, segments=4, bob_radius_m=0.05, damping_ns_per_m=0.05
    )
    st = InitialState((0.05, 0.0, 0.03), (0.0, 0.05, 0.0))
    run = run_real_spring(st, params, opts, duration=10.0, dt=0.001, sample_dt=0.001)
    e = run.trajectory.energy
    assert np.all(run.power >= 0.0)
    # monotonic to rounding: the losses are the only non-conservative forces
    assert np.max(np.diff(e)) < 1e-12 * e[0]
    assert e[-1] < 0.9 * e[0]
    dissipated = cumulative_trapezoid(run.power, run.trajectory.t, initial=0.0)
    # the energy lost equals the integrated power to the accuracy of the trapezoid rule on
    # 1 ms samples (~1e-7 relative of the loss)
    loss = e[0] - e
    assert np.max(np.abs(loss - dissipated)) < 1e-5 * loss[-1]


def test_no_losses_conserve_energy_and_angular_momentum_of_the_chain():
    params = hanging(1.0, 0.2)
    opts = SpringOptions(spring_mass_kg=0.2, segments=8, bob_radius_m=0.05)
    run = run_real_spring(PAPER_STATE, params, opts, duration=50.0, dt=0.001)
    tr = run.trajectory
    assert np.max(np.abs(tr.energy - tr.energy[0])) < 1e-6 * tr.energy[0]
    assert np.max(np.abs(tr.angular_momentum - tr.angular_momentum[0])) < 1e-9 * abs(
        tr.angular_momentum[0]
    )


# ---------------------------------------------------------------------------------- tune
def test_tune_point_mass_is_the_paper_rule():
    res = tune(stiffness_n_per_m=K, rest_length_m=L0, gravity_m_s2=G)
    assert res.bob_mass_kg == pytest.approx(K * L0 / (3 * G), rel=1e-9)
    assert res.point_mass_bob_mass_kg == pytest.approx(1.0, rel=1e-14)
    assert res.swing_frequency_hz == pytest.approx(0.5, rel=1e-9)
    assert res.bounce_frequency_hz == pytest.approx(1.0, rel=1e-9)
    # d tuning / dm for the point mass: tuning^2 = (k L0/(m g) + 1)/4 -> -3/8 per kg at m = 1
    assert res.ratio_per_gram == pytest.approx(-3.0 / 8.0 * 1e-3, rel=1e-5)
    keys = {
        "bob_mass_kg",
        "point_mass_bob_mass_kg",
        "swing_frequency_hz",
        "bounce_frequency_hz",
        "tuning_ratio",
        "ratio_per_gram",
    }
    assert keys <= res.as_json().keys()


def test_tune_massive_coil_is_resonant_and_inverts():
    res = tune(
        stiffness_n_per_m=K, rest_length_m=L0, spring_mass_kg=0.2, gravity_m_s2=G, bob_radius_m=0.05
    )
    opts = SpringOptions(spring_mass_kg=0.2, segments=16, bob_radius_m=0.05)
    modes = small_oscillations(res.params(), opts)
    assert modes.tuning == pytest.approx(1.0, abs=1e-9)
    assert res.bob_mass_kg < res.point_mass_bob_mass_kg  # the coil's mass stands in for bob
    # solving for the stiffness of that bob gives the stiffness back
    back = tune(
        bob_mass_kg=res.bob_mass_kg,
        rest_length_m=L0,
        spring_mass_kg=0.2,
        gravity_m_s2=G,
        bob_radius_m=0.05,
    )
    assert back.stiffness_n_per_m == pytest.approx(K, rel=1e-8)


def test_tune_refuses_an_untunable_coil_and_bad_input():
    with pytest.raises(SwingSpringError, match="no bob mass"):
        tune(stiffness_n_per_m=K, rest_length_m=L0, spring_mass_kg=20.0, gravity_m_s2=G)
    with pytest.raises(SwingSpringError, match="exactly one"):
        tune(rest_length_m=L0)
    with pytest.raises(SwingSpringError, match="rest length") as info:
        tune(stiffness_n_per_m=K, rest_length_m=-1.0)
    assert info.value.parameter == "rest_length_m"


# --------------------------------------------------------------- every measurement works
@pytest.mark.slow
def test_tuned_massive_spring_precesses_like_the_point_mass():
    from swingspring_mj import measure_precession

    res = tune(
        stiffness_n_per_m=K, rest_length_m=L0, spring_mass_kg=0.05, segments=8, gravity_m_s2=G
    )
    opts = SpringOptions(spring_mass_kg=0.05, segments=8)
    tr = simulate_mujoco(PAPER_STATE, res.params(), duration=400.0, options=opts)
    assert tr.energy_kind.startswith("MuJoCo")
    pm = measure_precession(simulate_mujoco(PAPER_STATE, duration=400.0))
    real = measure_precession(tr)
    # a light coil (M/m = 0.053), re-tuned: the study measures -0.4 % on the step and the
    # period; 2 % leaves room for the shorter run
    assert real.precession_per_cycle_deg == pytest.approx(pm.precession_per_cycle_deg, rel=0.02)
    assert real.modulation_period_s == pytest.approx(pm.modulation_period_s, rel=0.02)


def test_simulate_passes_the_options_to_the_mujoco_engine():
    from swingspring_mj import simulate

    opts = SpringOptions(spring_mass_kg=0.1, segments=4, bob_radius_m=0.04)
    params = hanging(1.0, 0.1)
    tr = simulate("mujoco", PAPER_STATE, params, duration=2.0, options=opts)
    assert tr.engine == "mujoco" and tr.energy_kind.startswith("MuJoCo")
    assert tr.settings["spring_options"]["segments"] == 4
    assert tr.pos[0] == pytest.approx(PAPER_STATE.pos, abs=1e-14)


def test_coil_points_trace_the_chain():
    from swingspring_mj.core._spring_options import coil_points

    params, opts = hanging(1.0, 0.2), SpringOptions(spring_mass_kg=0.2, segments=5)
    model = build_model(params, options=opts)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    pts = coil_points(model, data)
    assert pts.shape == (6, 3)
    # hanging straight down from the pivot (2 l) to the bob (l), segment by segment
    assert np.allclose(pts[:, :2], 0.0)
    assert np.allclose(-np.diff(pts[:, 2]), segment_lengths(params, opts), rtol=1e-13)
    assert pts[-1, 2] == pytest.approx(params.l, abs=1e-14)


def test_coil_mass_is_lumped_by_the_trapezoid_rule():
    # M/n at the inner nodes, M/(2n) with the bob; the half at the pivot does not move
    params, opts = hanging(0.8, 0.4), SpringOptions(spring_mass_kg=0.4, segments=8)
    model = build_model(params, options=opts)
    masses = model.body_mass[1:]
    assert np.allclose(masses[:-1], 0.4 / 8, rtol=1e-15)
    assert masses[-1] == pytest.approx(0.8 + 0.4 / 16, rel=1e-15)


def test_chain_step_study_converges_at_rk4_order():
    # The study behind the default step, small: 4 segments, a 3x state (55 s modulation
    # period), 160 s, three steps. The bob's path must converge at RK4's order (measured 3.9
    # between 1.25 and 2.5 ms; the reference's own error is 16x smaller than the 1.25 ms run's),
    # the measured step by ~1e-6 deg (measured 3.4e-6 at 2.5 ms), and the chain's energy falls
    # (numerical damping of its internal modes), more at the coarser step.
    from swingspring_mj.analysis.study_chain_step import compute

    ref, mid, coarse = compute(
        dts_ms=(0.625, 1.25, 2.5), duration=160.0, segments=4, state=PAPER_STATE.scaled(3.0)
    )
    assert ref.path_error_m == 0.0 and ref.step_error_deg == 0.0
    assert 0.0 < mid.path_error_m < coarse.path_error_m
    assert math.log2(coarse.path_error_m / mid.path_error_m) > 3.0
    assert abs(mid.step_error_deg) < abs(coarse.step_error_deg) < 1e-4
    assert coarse.energy_change < mid.energy_change < 0.0


def test_a_real_spring_is_measured_at_its_own_frequencies():
    # A 0.1 kg coil in 4 segments, bob re-tuned: it swings at 3.167 rad/s and bounces at twice
    # that, not at sqrt(g/l) = 3.142 and sqrt(k/m) = 6.446 (tuning 1.026 by the point-mass
    # formulas). The run records the linearised frequencies and the measurement uses them.
    from swingspring_mj.measure._measure import linear_frequencies

    res = tune(
        stiffness_n_per_m=K, rest_length_m=L0, spring_mass_kg=0.1, segments=4, gravity_m_s2=G
    )
    params = res.params()
    opts = SpringOptions(spring_mass_kg=0.1, segments=4)
    traj = run_real_spring(PAPER_STATE, params, opts, duration=1.0).trajectory
    modes = small_oscillations(params, opts)
    assert linear_frequencies(traj) == (modes.swing_rad_s, modes.bounce_rad_s)
    assert traj.own_frequencies == OwnFrequencies(modes.swing_rad_s, modes.bounce_rad_s)
    swing, bounce = linear_frequencies(traj)
    assert swing == pytest.approx(2 * math.pi * res.swing_frequency_hz, rel=1e-12)
    assert bounce / (2 * swing) == pytest.approx(1.0, abs=1e-8)  # tuned, as tune says
    assert params.omega_Z / (2 * params.omega_R) > 1.02  # what the point-mass formulas say
    # the point mass keeps the parameters' frequencies (and its numbers, bit for bit)
    point = simulate_mujoco(PAPER_STATE, duration=1.0)
    assert linear_frequencies(point) == (PAPER_PARAMS.omega_R, PAPER_PARAMS.omega_Z)
    assert point.own_frequencies is None and point.params_known


def test_the_theory_beside_a_real_spring_is_its_equivalent_point_mass():
    # The re-tuned 0.1 kg coil in 4 segments, 600 s from the paper's state. By the formulas of
    # the point mass with the same m, l, k it is detuned (omega_Z / 2 omega_R = 1.026), and
    # that theory predicts a 0.44 deg step in 41 s; the point mass with the coil's own swing and
    # bounce frequencies is resonant, and its second-order step is within 0.01 deg of the
    # measured one (measured 0.003 deg: the coil's mass changes the cubic coupling a little).
    from swingspring_mj.measure._measure import (
        EQUIVALENT_POINT_MASS,
        measure_precession,
        precession_report,
        second_order_entries,
        theory_params,
    )

    res = tune(
        stiffness_n_per_m=K, rest_length_m=L0, spring_mass_kg=0.1, segments=4, gravity_m_s2=G
    )
    params, opts = res.params(), SpringOptions(spring_mass_kg=0.1, segments=4)
    traj = run_real_spring(PAPER_STATE, params, opts, duration=600.0).trajectory
    eq = theory_params(traj)
    swing, bounce = traj.own_frequencies.swing_rad_s, traj.own_frequencies.bounce_rad_s
    assert eq.omega_R == pytest.approx(swing, rel=1e-12)
    assert eq.omega_Z == pytest.approx(bounce, rel=1e-12)
    assert eq.m == params.m and eq.l == params.l  # the true length, an effective gravity
    measured = measure_precession(traj)
    report = precession_report(traj, measured)
    assert report["theory_model"] == EQUIVALENT_POINT_MASS
    assert report["real_spring_frequencies"]["tuning"] == pytest.approx(1.0, abs=1e-8)
    step = report["theory"]["second_order_precession_per_cycle_deg"]
    assert abs(step - measured.precession_per_cycle_deg) < 0.01
    naive = second_order_entries(PAPER_STATE, params)["second_order_precession_per_cycle_deg"]
    assert abs(naive - measured.precession_per_cycle_deg) > 10.0
    # the point mass: its own parameters, and no real-spring keys in its report
    point = simulate_mujoco(PAPER_STATE, duration=600.0)
    assert theory_params(point) is point.params
    assert "theory_model" not in precession_report(point, measure_precession(point))


def test_with_frequencies_is_the_point_mass_with_those_frequencies():
    eq = PAPER_PARAMS.with_frequencies(3.1, 6.5)
    assert eq.omega_R == pytest.approx(3.1, rel=1e-15) and eq.omega_Z == pytest.approx(
        6.5, rel=1e-15
    )
    # the same bob at the same length: the frequencies set the effective gravity
    assert eq.m == PAPER_PARAMS.m and eq.l == PAPER_PARAMS.l
    assert eq.g == pytest.approx(3.1**2 * PAPER_PARAMS.l, rel=1e-15)
    # the point mass's own frequencies give it back
    assert PAPER_PARAMS.with_frequencies(PAPER_PARAMS.omega_R, PAPER_PARAMS.omega_Z) is PAPER_PARAMS
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(SwingSpringError, match="swing frequency") as info:
            PAPER_PARAMS.with_frequencies(bad, 6.0)
        assert info.value.parameter == "omega_R"
