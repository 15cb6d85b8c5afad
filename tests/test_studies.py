"""The amplitude, angular-momentum and tuning studies (``compute(quick=True)`` each).

Each quick study runs MuJoCo on a few states only (the paper's own state is run once and
shared through the studies' cache); the three together take ~20-30 s on the project machine.
The reference numbers are those of ``tests/reference.py`` (with their sources): for the
paper's case the conic-fit step per cycle is 29.9647 deg (modulation), 29.9649 deg (cubic) and
29.7444 deg (mujoco), and the modulation period 167.2 s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.figure import Figure
from reference import FIRST_ORDER_PERIOD_S, FIRST_ORDER_STEP_DEG, RIGID_BODY_STEP_DEG, STEP_DEG

import swingspring_mj as ss
from swingspring_mj.analysis import study_amplitude, study_angular_momentum, study_tuning
from swingspring_mj.theory._modulation import integrate_envelopes

PAPER_STEP_DEG = {e: STEP_DEG[e] for e in ("modulation", "cubic", "mujoco")}
# quoted to 1e-4 deg; the runs here last 2.7 periods instead of the engine tests' 1000 s, which
# changes the mean step by < 2e-5 deg (each step of these runs is the same to 1e-4 deg)
STEP_TOL_DEG = 1e-3
PAPER_PERIOD_S = FIRST_ORDER_PERIOD_S


@pytest.fixture(scope="module")
def amplitude():
    return study_amplitude.compute(quick=True)


@pytest.fixture(scope="module")
def angular():
    return study_angular_momentum.compute(quick=True)


@pytest.fixture(scope="module")
def tuning():
    return study_tuning.compute(quick=True)


def _axes_labelled(fig: Figure) -> None:
    axes = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert axes
    for ax in axes:
        if ax.get_xlabel() or ax.get_ylabel():
            continue
        raise AssertionError(f"an axis without labels: {ax}")


# ----------------------------------------------------------------------------- amplitude
def test_amplitude_paper_case(amplitude):
    i = int(np.flatnonzero(amplitude.s == 1.0)[0])
    for engine, expected in PAPER_STEP_DEG.items():
        assert amplitude.step_deg[engine][i] == pytest.approx(expected, abs=STEP_TOL_DEG), engine
        assert amplitude.errors[engine][i] is None
    assert amplitude.closed_form_step_deg[i] == pytest.approx(FIRST_ORDER_STEP_DEG, abs=1e-4)
    assert amplitude.closed_form_period_s[i] == pytest.approx(PAPER_PERIOD_S, abs=0.05)
    assert amplitude.period_s["modulation"][i] == pytest.approx(PAPER_PERIOD_S, abs=0.05)
    # the full motion's cycle is 0.1 % shorter (167.01 s, swingspring_mj/_precession.py)
    assert amplitude.period_s["mujoco"][i] == pytest.approx(167.01, abs=0.05)
    assert amplitude.sqrt_N_m[i] == pytest.approx(math.sqrt(6.1442e-4), rel=1e-4)


def test_modulation_theory_independent_of_amplitude(amplitude):
    # The modulation equations i a' = kappa a* c, i b' = kappa b* c, i c' = kappa (a^2+b^2)/4
    # are homogeneous of degree 2, so a -> s a, t -> t/s maps solutions to solutions: the
    # scaled state runs through the same reduced orbit s times faster. The step per cycle is an
    # angle that depends on the scaled invariants 2J/N and H^2/N^3 only (both unchanged by the
    # scaling), so it cannot depend on s, and the period is exactly T(1)/s.
    cf = amplitude.closed_form_step_deg
    assert np.ptp(cf) < 1e-9
    assert np.allclose(amplitude.closed_form_period_s * amplitude.s, PAPER_PERIOD_S, atol=0.05)
    assert np.ptp(amplitude.closed_form_period_s * amplitude.s) < 1e-9
    # measured on the reconstructed motion by the conic-fit yardstick: the same to 1e-5 deg up
    # to s = 2 (at s = 4 the fast and slow time scales are only 20x apart: 1.5e-4 deg)
    mod = amplitude.step_deg["modulation"]
    assert np.all(np.abs(mod[amplitude.s <= 2] - cf[0]) < 1e-5)
    assert np.all(np.abs(mod - cf[0]) < 5e-4)


def test_modulation_equations_scale_exactly():
    # the symmetry itself, on a direct integration: env(s * env0; t / s) = s * env(env0; t)
    env0 = ss.theory.envelopes_from_state(ss.PAPER_STATE.pos, ss.PAPER_STATE.vel, math.pi)
    t = np.linspace(0.0, 200.0, 101)
    base = integrate_envelopes(env0, t, ss.PAPER_PARAMS)
    for s in (0.1, 3.0):
        scaled = integrate_envelopes(s * env0, t / s, ss.PAPER_PARAMS)
        assert np.allclose(scaled / s, base, rtol=0, atol=1e-11)


def test_cubic_minus_modulation_shrinks_with_amplitude(amplitude):
    f = amplitude.fit("cubic", "modulation")
    d = np.abs(f.value)
    s = amplitude.s
    # small amplitudes: first order in eps ~ kappa |c| / omega_R ~ s, as averaging predicts.
    # Measured 0.93 on s = 0.05, 0.1 (the full study: 0.95 on s = 0.01..0.1, the local slope
    # rising to 0.97 as s -> 0; the s^2 term of opposite sign pulls it below 1)
    assert d[s == 0.05][0] < d[s == 0.1][0] < d[s == 0.25][0]
    assert f.small is not None and 0.8 < f.small.exponent < 1.1
    # larger amplitudes: the second-order term takes over (measured 2.6 on s = 2, 4; 2.3 on
    # s = 2.5..10 in the full study); it cancels the first-order one near s = 1
    assert f.large is not None and 1.8 < f.large.exponent < 3.2
    assert f.c1 > 0 and f.c2 < 0
    assert 0.8 < -f.c1 / f.c2 < 1.3
    # the relative period difference: first order too (measured 0.98)
    p = amplitude.fit("cubic", "modulation", "period")
    assert p.small is not None and 0.8 < p.small.exponent < 1.1


def test_mujoco_minus_cubic_is_first_order(amplitude):
    # The quartic terms of the full Lagrangian shift the frequencies by O(s^2): an effective
    # detuning, which matters relative to the coupling rate kappa sqrt(N) ~ s. So the full
    # motion departs from the cubic one at relative order s, not s^2: measured 0.97 on s = 1..4
    # (0.97 on 0.1..10 in the full study), prefactor -0.22 deg.
    f = amplitude.fit("mujoco", "cubic")
    assert f.all is not None and f.all.n_points == 3
    assert 0.8 < f.all.exponent < 1.2
    assert f.c1 == pytest.approx(-0.22, abs=0.03)
    assert np.all(f.value[np.isfinite(f.value)] < 0)  # the full motion precesses less
    g = amplitude.fit("mujoco", "modulation")
    assert 0.8 < g.all.exponent < 1.2
    # below the mujoco range nothing was run, and that is recorded
    assert all(e.startswith("not run") for e in np.array(amplitude.errors["mujoco"])[:3])
    exps = amplitude.exponents()
    assert exps["mujoco-cubic precession all"] == pytest.approx(f.all.exponent)


def test_small_amplitude_warning_recorded():
    # sqrt(N) = 0.0248 s m; the theory warns above 0.1 l = 0.1 m, i.e. s > 4.03
    data = study_amplitude.compute(s_values=(4.0, 5.0), mujoco_s_min=100.0)
    assert data.small_amplitude_warning.tolist() == [False, True]
    assert np.all(np.isfinite(data.step_deg["modulation"]))


def test_amplitude_figure(amplitude):
    fig = study_amplitude.draw(amplitude)
    assert isinstance(fig, Figure) and len(fig.axes) == 4
    _axes_labelled(fig)
    assert "deg" in fig.axes[0].get_ylabel() and "(s)" in fig.axes[1].get_ylabel()
    texts = " ".join(t.get_text() for ax in fig.axes for t in ax.get_legend().get_texts())
    assert "slope" in texts  # the measured exponents are in the figure


def test_fit_power_law_recovers_exponent():
    s = np.geomspace(0.1, 10, 7)
    p = study_amplitude.fit_power_law(s, -3.0 * s**1.5)
    assert p.exponent == pytest.approx(1.5) and p.prefactor == pytest.approx(3.0)
    assert study_amplitude.fit_power_law([1.0], [2.0]) is None


# ----------------------------------------------------------------------------- angular momentum
def test_angular_momentum_paper_point_and_planar_swing(angular):
    p = angular.paper_index
    assert angular.j_over_n[p] == pytest.approx(9.3392e-6 / 6.1442e-4, rel=1e-4)
    for engine, expected in PAPER_STEP_DEG.items():
        assert angular.step_deg[engine][p] == pytest.approx(expected, abs=STEP_TOL_DEG), engine
    assert angular.closed_form_period_s[p] == pytest.approx(PAPER_PERIOD_S, abs=0.05)
    z = int(np.flatnonzero(angular.j_over_n == 0.0)[0])
    # J = 0: the motion stays in one vertical plane, which cannot turn
    for engine in ("cubic", "modulation"):
        assert abs(angular.step_deg[engine][z]) < 1e-6, engine
    assert angular.closed_form_step_deg[z] == 0.0
    assert angular.errors["mujoco"][z].startswith("not run")  # quick: MuJoCo on the paper only
    # the family keeps N (and the vertical state): all members have the paper's N
    for st in angular.states:
        inv = ss.theory.invariants(ss.theory.envelopes_from_state(st[:3], st[3:], math.pi))
        assert inv.N == pytest.approx(angular.N_m2, rel=1e-12)


def test_angular_momentum_theory_curve(angular):
    j, th = angular.theory_j_over_n, angular.theory_step_deg
    # odd in J (mirror y -> -y), monotonic, reaching +-90 deg at the circular limit (H -> 0)
    assert np.allclose(th, -th[::-1], atol=1e-9)
    assert np.all(np.diff(th) > 0)
    assert th[-1] > 89.0 and th[0] < -89.0
    assert np.all(np.abs(j) < angular.j_over_n_limit)
    assert angular.j_over_n_limit == pytest.approx(
        (0.006**2 + (0.00489 / math.pi) ** 2) / (2 * 6.14422e-4), rel=1e-4
    )
    fig = study_angular_momentum.draw(angular)
    assert len(fig.axes) == 2
    _axes_labelled(fig)


def test_planar_swing_stays_planar_on_mujoco():
    # J = 0 on MuJoCo: the swing stays in the x-z plane exactly (mirror symmetry y -> -y of the
    # model), so its plane cannot precess; 50 s shows it without a full measurement
    st = study_angular_momentum.state_with_j_over_n(ss.PAPER_STATE, ss.PAPER_PARAMS, 0.0)
    assert st.pos[1] == st.vel[1] == 0.0
    traj = ss.simulate("mujoco", st, ss.PAPER_PARAMS, duration=50.0)
    assert np.max(np.abs(traj.y)) < 1e-15 and np.max(np.abs(traj.x)) > 5e-3


def test_state_with_j_over_n_reproduces_paper_state():
    p = ss.PAPER_PARAMS
    st = study_angular_momentum.state_with_j_over_n(ss.PAPER_STATE, p, 9.3392119e-6 / 6.1442280e-4)
    assert np.allclose(st.as_array(), ss.PAPER_STATE.as_array(), atol=1e-9)
    with pytest.raises(ss.SwingSpringError, match="out of reach"):
        study_angular_momentum.state_with_j_over_n(ss.PAPER_STATE, p, 0.04)


# ----------------------------------------------------------------------------- tuning
def test_tuning_resonant_point_is_the_paper_case(tuning):
    i = int(np.flatnonzero(tuning.tuning == 1.0)[0])
    assert tuning.sigma_rad_s[i] == 0.0
    assert tuning.step_deg["modulation"][i] == pytest.approx(FIRST_ORDER_STEP_DEG, abs=STEP_TOL_DEG)
    assert tuning.step_deg["mujoco"][i] == pytest.approx(RIGID_BODY_STEP_DEG, abs=STEP_TOL_DEG)
    assert tuning.resonant_step_deg == pytest.approx(FIRST_ORDER_STEP_DEG, abs=1e-4)
    assert tuning.period_s["modulation"][i] == pytest.approx(PAPER_PERIOD_S, abs=0.05)


def test_tuning_detuned_motion(tuning):
    r = tuning.tuning
    assert r.tolist() == [0.98, 1.0, 1.02]
    # detuning by 2 % (|sigma| ~ 2 kappa sqrt(N)) makes the modulation shallow and fast:
    # |c| varies by ~1.5-5 % instead of 95 %, the period drops from 167 s to ~55 s
    assert tuning.c_ratio[1] < 0.1 and np.all(tuning.c_ratio[[0, 2]] > 0.9)
    for e in study_tuning.ENGINES:
        assert np.all(np.isfinite(tuning.step_deg[e])), tuning.errors[e]
        assert np.all(np.abs(tuning.period_s[e][[0, 2]] - 55.0) < 2.0)
    # and the step nearly vanishes: 0.9 deg at r = 1.02, -0.7 deg at 0.98 (modulation),
    # with MuJoCo within 0.1 deg of the averaged equations there
    mod, mj = tuning.step_deg["modulation"], tuning.step_deg["mujoco"]
    assert mod[2] == pytest.approx(0.890, abs=0.01) and mod[0] == pytest.approx(-0.705, abs=0.01)
    assert np.all(np.abs(mj[[0, 2]] - mod[[0, 2]]) < 0.1)
    assert np.sign(tuning.sigma_scaled).tolist() == [-1.0, 0.0, 1.0]
    fig = study_tuning.draw(tuning)
    _axes_labelled(fig)


def test_closed_form_refuses_detuned_parameters():
    with pytest.raises(ss.SwingSpringError, match=r"not resonant|differs from 1"):
        ss.theory.closed_form_solution(ss.PAPER_STATE, study_tuning.params_for_tuning(1.01))


def test_unwrap_branch_follows_steps_modulo_180():
    raw = np.array([-1.7, 177.8, 166.0, np.nan, 81.7, 29.96, 16.2])
    out = study_tuning.unwrap_branch(raw, ref=5)
    assert np.allclose(out[[0, 1, 2, 4, 5, 6]], [178.3, 177.8, 166.0, 81.7, 29.96, 16.2])
    assert np.isnan(out[3])


def test_unmeasurable_run_is_recorded_not_raised():
    # r = 0.99: the modulation of the full motion is shallow (S max/min ~ 1.04) but regular; it
    # used to be refused as ripple and is measured since issue 20 (164.07 deg per 178.87 s)
    traj = ss.simulate("exact", ss.PAPER_STATE, study_tuning.params_for_tuning(0.99), duration=400)
    m = study_amplitude.measure(traj)
    assert m.ok and abs(m.step_deg - 164.07) < 0.05
    # and a run shorter than two cycles (the paper's case, cut to 250 s) likewise
    paper = ss.simulate("modulation", ss.PAPER_STATE, ss.PAPER_PARAMS, duration=500.0)
    assert study_amplitude.measure(paper).ok
    short = study_amplitude.measure(paper, duration=250.0)
    assert not short.ok and short.duration_s == 250.0 and "cycle" in short.error


# ----------------------------------------------------------------------------- single homes
def _real_invariants(state: ss.InitialState, omega: float) -> tuple[float, float]:
    """``J`` and ``N`` from the positions and velocities themselves (no envelopes):
    ``J = (x vy - y vx) / omega`` (the vertical angular momentum over ``m omega``) and
    ``N = x^2 + y^2 + (vx^2 + vy^2) / omega^2 + 4 z^2 + vz^2 / omega^2``."""
    (x, y, z), (vx, vy, vz) = state.pos, state.vel
    j = (x * vy - y * vx) / omega
    n = x * x + y * y + (vx * vx + vy * vy) / omega**2 + 4 * z * z + vz * vz / omega**2
    return j, n


@pytest.mark.parametrize(
    "base",
    [
        ss.PAPER_STATE,
        ss.InitialState((0.003, -0.004, 0.02), (0.01, 0.002, -0.03)),  # every component set
        ss.InitialState((0.0, 0.01, -0.005), (0.0, 0.0, 0.0)),  # a swing along y, J = 0
    ],
)
def test_state_with_j_over_n_gives_the_requested_J_over_N(base):
    params = ss.SpringParams(m=0.7, l=1.3, g=9.81, k=30.0)  # off the paper's case and detuned
    w = math.sqrt(params.g / params.l)
    _, n0 = _real_invariants(base, w)
    (x, y, _), (vx, vy, _) = base.pos, base.vel
    limit = (x * x + y * y + (vx * vx + vy * vy) / w**2) / (2.0 * n0)  # a circular swing
    assert study_angular_momentum.j_over_n_limit(base, params) == pytest.approx(limit, rel=1e-12)
    for fraction in (-1.0, -0.6, 0.0, 0.25, 0.999, 1.0):
        target = fraction * limit
        st = study_angular_momentum.state_with_j_over_n(base, params, target)
        j, n = _real_invariants(st, w)
        assert n == pytest.approx(n0, rel=1e-12)
        assert j / n == pytest.approx(target, rel=1e-9, abs=1e-15)
        assert (st.pos[2], st.vel[2]) == (base.pos[2], base.vel[2])  # the vertical state kept
    with pytest.raises(ss.SwingSpringError, match="out of reach") as info:
        study_angular_momentum.state_with_j_over_n(base, params, 1.01 * limit + 1e-9)
    assert info.value.parameter == "j_over_n"


@pytest.mark.parametrize("r", [0.6, 0.98, 1.0, 1.013, 1.5])
@pytest.mark.parametrize(("m", "length", "g"), [(1.0, 1.0, math.pi**2), (0.3, 2.5, 9.81)])
def test_with_tuning_gives_the_requested_tuning_ratio(r, m, length, g):
    p = ss.SpringParams.with_tuning(r, m=m, l=length, g=g)
    assert (p.m, p.l, p.g) == (m, length, g)
    omega_z, omega_r = math.sqrt(p.k / m), math.sqrt(g / length)  # from the definitions
    assert omega_z / (2.0 * omega_r) == pytest.approx(r, rel=1e-14)
    base = ss.SpringParams(m=m, l=length, g=g, k=4 * m * g / length)
    assert study_tuning.params_for_tuning(r, base) == p


def test_with_tuning_refuses_what_cannot_be_a_spring():
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ss.SwingSpringError) as info:
            ss.SpringParams.with_tuning(bad)
        assert info.value.parameter == "tuning"
    with pytest.raises(ss.SwingSpringError, match="unstretched length"):
        ss.SpringParams.with_tuning(0.5)  # k = m g / l: l0 = 0
