"""Precession per modulation cycle: synthetic steps, the paper's case, sign, sampling, edges."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from reference import FIRST_ORDER_PERIOD_S, FIRST_ORDER_STEP_DEG
from scipy.integrate import solve_ivp
from scipy.special import erf

from swingspring_mj import SwingSpringError
from swingspring_mj.measure._ellipse import instantaneous_ellipse
from swingspring_mj.measure._precession import horizontal_envelope, precession

W = np.pi  # paper case omega_R, rad/s
KAPPA = 3.0 * np.pi / 4.0  # lam / (4 omega_R) with lam = l0 omega_Z^2 / l^2 = 3 pi^2, 1/(m s)
PAPER_A0, PAPER_B0, PAPER_C0 = 0.006 + 0j, -0.00489j / np.pi, 0.012 + 0j  # envelopes at t = 0


def synthetic(
    *,
    T: float = 1000.0,
    dt: float = 0.05,
    step_deg: float = 30.0,
    Tm: float = 160.0,
    sigma: float = 6.0,
    theta0_deg: float = 10.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``x + i y = S(t) e^{i Theta(t)} (A cos wt + i B sin wt)``, A = 1 m, B = 0.3 m.

    ``S = 0.3 + 0.7 sin^2(pi t / Tm)`` has minima at ``k Tm`` and maxima at ``(k + 1/2) Tm``;
    ``Theta`` rises by ``step_deg`` in an erf-shaped burst of width ``sigma`` at each minimum
    ``k >= 1`` and is flat (to ``erfc(80/6) ~ 1e-79``) on the plateaus.
    """
    t = np.arange(0.0, T + dt / 2, dt)
    S = 0.3 + 0.7 * np.sin(np.pi * t / Tm) ** 2
    k = np.arange(1, int(T / Tm) + 2)
    bursts = 0.5 * (1.0 + erf((t[:, None] - k[None, :] * Tm) / sigma)).sum(axis=1)
    theta = np.radians(theta0_deg + step_deg * bursts)
    z = S * np.exp(1j * theta) * (np.cos(W * t) + 0.3j * np.sin(W * t))
    return t, z.real, z.imag, theta


def modulation(
    *, T: float = 1000.0, dt: float = 0.05, a0: complex = PAPER_A0, b0: complex = PAPER_B0
) -> tuple[np.ndarray, ...]:
    """Paper eqs. (2.8)-(2.10), i a' = kappa a* c, i b' = kappa b* c, i c' = kappa/4 (a^2+b^2),
    integrated in physical seconds and reconstructed: x = Re[a e^{i w t}], y = Re[b e^{i w t}]."""

    def rhs(_t: float, s: np.ndarray) -> np.ndarray:
        a, b, c = s[0] + 1j * s[1], s[2] + 1j * s[3], s[4] + 1j * s[5]
        da = -1j * KAPPA * np.conj(a) * c
        db = -1j * KAPPA * np.conj(b) * c
        dc = -0.25j * KAPPA * (a * a + b * b)
        return np.array([da.real, da.imag, db.real, db.imag, dc.real, dc.imag])

    t = np.arange(0.0, T + dt / 2, dt)
    s0 = [a0.real, a0.imag, b0.real, b0.imag, PAPER_C0.real, PAPER_C0.imag]
    sol = solve_ivp(rhs, (0.0, t[-1]), s0, t_eval=t, method="DOP853", rtol=1e-11, atol=1e-15)
    a = sol.y[0] + 1j * sol.y[1]
    b = sol.y[2] + 1j * sol.y[3]
    phase = np.exp(1j * W * t)
    return t, (a * phase).real, (b * phase).real, a, b


@pytest.fixture(scope="module")
def paper_signal() -> tuple[np.ndarray, ...]:
    return modulation()


def test_synthetic_steps_are_recovered() -> None:
    t, x, y, _ = synthetic()
    res = precession(t, x, y, omega_R=W)
    assert res.n_cycles == 5 and res.n_partial == 0 and res.n_bridged == 0
    # Maxima of S at (k + 1/2) Tm; the parabola refinement of a sin^2 peak is exact to ~1e-9.
    assert_allclose(res.plateau_times_s, 80.0 + 160.0 * np.arange(6), atol=1e-6)
    assert_allclose(res.modulation_period_s, 160.0, rtol=1e-9)
    # Theta is flat on the plateaus, so only the conic fit's fast wobble (+-0.07 deg at 0.2 s,
    # averaging to < 1e-3 deg over the window) remains: 2e-3 deg per step.
    assert_allclose(res.steps_deg, 30.0, atol=2e-3)
    assert_allclose(res.plateau_azimuth_deg, 10.0 + 30.0 * np.arange(6), atol=2e-3)
    assert_allclose(res.total_change_deg, 150.0, atol=2e-3)
    # The whole series spans six bursts (minima at 160 ... 960 s; the last ends by 1000 s).
    assert_allclose(res.series_change_deg, 180.0, atol=0.05)  # end-period means: wobble
    assert res.step_std_deg < 1e-3


def test_reversed_sense_gives_negative_steps() -> None:
    t, x, y, _ = synthetic(step_deg=-30.0, theta0_deg=-5.0)
    res = precession(t, x, -y, omega_R=W)  # mirror too: both the sense and the rotation flip
    assert_allclose(res.steps_deg, 30.0, atol=2e-3)  # mirror of a -30 deg step is +30 deg
    res = precession(t, x, y, omega_R=W)
    assert_allclose(res.steps_deg, -30.0, atol=2e-3)
    assert res.precession_per_cycle_deg < 0 and res.total_change_deg < 0


@pytest.mark.parametrize("step_deg", [5.0, 75.0, 120.0])
def test_steps_of_other_sizes(step_deg: float) -> None:
    """Steps beyond 90 degrees are fine: the azimuth is unwrapped sample by sample."""
    t, x, y, _ = synthetic(step_deg=step_deg, T=600.0)
    res = precession(t, x, y, omega_R=W)
    assert_allclose(res.steps_deg, step_deg, atol=2e-3)  # as in the 30-degree test


@pytest.mark.parametrize("dt", [0.01, 0.02, 0.1, 0.2])
def test_insensitive_to_sampling_interval(dt: float, paper_signal: tuple) -> None:
    """0.01-0.2 s (200 to 10 samples per pendular period) give the same steps."""
    t, x, y, _ = synthetic(dt=dt)
    assert_allclose(precession(t, x, y, omega_R=W).steps_deg, 30.0, atol=2e-3)  # see above
    ref = precession(*paper_signal[:3], omega_R=W)
    t2, x2, y2, _, _ = modulation(dt=dt)
    res = precession(t2, x2, y2, omega_R=W)
    # Measured: mean step 29.964725 deg at every interval, per-step spread <= 4e-4 deg at 0.2 s
    # (the plateau windows hold ten samples per period); 2e-3 deg leaves a margin of 5.
    assert_allclose(res.steps_deg, ref.steps_deg, atol=2e-3)
    assert_allclose(res.modulation_period_s, ref.modulation_period_s, atol=0.01)  # peak refinement


def test_paper_case(paper_signal: tuple) -> None:
    t, x, y, a, b = paper_signal
    res = precession(t, x, y, omega_R=W)
    # Paper: "close to 30 degrees" per cycle, cycle "approximately 167 seconds", six cycles
    # and 180 degrees in 1000 s. Measured here the first-order theory's 29.9647 deg and
    # 167.20 s (5 complete steps between the 6 maxima); the amplitudes are periodic, so the
    # steps agree to 1e-6 deg.
    assert res.n_cycles == 5 and res.n_bridged == 0
    assert_allclose(res.precession_per_cycle_deg, FIRST_ORDER_STEP_DEG, atol=1e-3)
    assert res.step_std_deg < 1e-4
    assert_allclose(res.modulation_period_s, FIRST_ORDER_PERIOD_S, atol=0.05)
    assert_allclose(res.total_change_deg, 5 * res.precession_per_cycle_deg, rtol=1e-12)
    assert 170.0 < res.series_change_deg < 185.0  # ~180 deg over 1000 s, as in the paper
    # The envelope is the paper's S = sqrt(|a|^2 + |b|^2) (Fig. 9), up to the one-period mean
    # of its slow change (relative ~ (T/Tm)^2 ~ 1e-3) and the held ends.
    S = np.sqrt(np.abs(a) ** 2 + np.abs(b) ** 2)
    assert_allclose(res.envelope[40:-40], S[40:-40], rtol=5e-3)


def test_conic_and_instantaneous_ellipse_agree_per_cycle(paper_signal: tuple) -> None:
    t, x, y, a, b = paper_signal
    conic = precession(t, x, y, omega_R=W)
    ell = precession(t, x, y, omega_R=W, azimuth_rad=instantaneous_ellipse(a, b).azimuth_rad)
    assert ell.azimuth_source == "given" and conic.azimuth_source == "conic"
    assert_allclose(conic.plateau_times_s, ell.plateau_times_s)  # same envelope, same maxima
    # Brief: ~0.02 degree. Measured 1e-5 deg: on the reconstructed motion each triple lies on
    # an ellipse that differs from the instantaneous one only by the slow drift over 0.1 s.
    assert_allclose(conic.plateau_azimuth_deg, ell.plateau_azimuth_deg, atol=0.02)
    assert_allclose(conic.steps_deg, ell.steps_deg, atol=1e-3)


def test_given_azimuth_on_its_own_times(paper_signal: tuple) -> None:
    t, x, y, a, b = paper_signal
    az = instantaneous_ellipse(a, b).azimuth_rad
    full = precession(t, x, y, omega_R=W, azimuth_rad=az)
    sub = precession(t, x, y, omega_R=W, azimuth_rad=az[::4], azimuth_t=t[::4])
    # Every fourth sample of the same series: the plateau means change by the discretisation
    # of a slowly varying function over 33 s windows, ~1e-5 deg.
    assert_allclose(sub.steps_deg, full.steps_deg, atol=1e-3)
    with pytest.raises(SwingSpringError, match="one azimuth per sample"):
        precession(t, x, y, omega_R=W, azimuth_rad=az[:-1])


def test_negative_J_precesses_the_other_way() -> None:
    t, x, y, _, _ = modulation(b0=-PAPER_B0)  # the mirror image: J -> -J
    res = precession(t, x, y, omega_R=W)
    assert_allclose(res.precession_per_cycle_deg, -FIRST_ORDER_STEP_DEG, atol=1e-3)  # the mirror


def test_planar_swing_does_not_precess() -> None:
    psi = np.radians(40.0)
    t, x, y, _, _ = modulation(a0=0.006 * np.cos(psi) + 0j, b0=0.006 * np.sin(psi) + 0j)
    res = precession(t, x, y, omega_R=W)
    assert res.n_cycles >= 4 and res.n_bridged == 0
    # J = 0 keeps b/a real and constant: the swing stays on the 40-degree line to rounding.
    assert_allclose(res.steps_deg, 0.0, atol=1e-9)
    assert_allclose(res.plateau_azimuth_deg, 40.0, atol=1e-9)


def test_partial_cycles_at_the_edges_are_not_counted() -> None:
    t, x, y, _ = synthetic()
    # Start inside the first plateau (window +-16 s around 80 s) and stop inside the last.
    sel = (t >= 75.0) & (t <= 885.0)
    res = precession(t[sel], x[sel], y[sel], omega_R=W)
    assert res.plateau_times_s[0] > 200.0 and res.plateau_times_s[-1] < 800.0
    assert res.n_cycles == 3
    assert_allclose(res.steps_deg, 30.0, atol=2e-3)  # as in the full-run test


def test_too_short_run_raises_with_the_needed_duration() -> None:
    t, x, y, _, _ = modulation(T=200.0)  # one maximum, at 83.6 s
    with pytest.raises(SwingSpringError, match="no precession step can be measured") as err:
        precession(t, x, y, omega_R=W)
    msg = str(err.value)
    assert "1 maximum" in msg and "200 s" in msg
    # Cycle estimated as twice the maximum-to-minimum distance, 2 (167.2 - 83.6) s.
    assert "about 167" in msg and "at least 41" in msg
    t, x, y, _, _ = modulation(T=60.0)
    with pytest.raises(SwingSpringError, match=r"at least 2\.5 modulation cycles"):
        precession(t, x, y, omega_R=W)


def test_unmodulated_motion_and_bad_sampling_raise() -> None:
    t = np.arange(0.0, 400.0, 0.05)
    z = np.exp(0.01j * t) * (0.02 * np.cos(W * t) + 0.005j * np.sin(W * t))
    with pytest.raises(SwingSpringError, match="not modulated"):
        precession(t, z.real, z.imag, omega_R=W)
    tc = np.arange(0.0, 1000.0, 0.6)
    with pytest.raises(SwingSpringError, match="too coarse"):
        precession(tc, np.cos(W * tc), np.sin(W * tc), omega_R=W)
    with pytest.raises(SwingSpringError, match="omega_R"):
        precession(t, z.real, z.imag, omega_R=0.0)
    with pytest.raises(SwingSpringError, match="no horizontal motion"):
        precession(t, 0 * t, 0 * t, omega_R=W)


def test_horizontal_envelope_of_fixed_ellipse() -> None:
    t = np.arange(0.0, 20.0, 0.05)
    S = horizontal_envelope(t, 0.02 * np.cos(W * t), 0.01 * np.sin(W * t), omega_R=W)
    # sqrt(A^2 + B^2); the trapezoid rule is exact for cos^2 over whole periods on the grid.
    assert_allclose(S, np.hypot(0.02, 0.01), rtol=1e-12)


# ------------------------------------------------------------------ issue 14: one cycle floor
def test_one_floor_for_the_cycle():
    # a modulation of S every 6 s (3 pendular periods of 2 s) is ripple, not cycles: refused,
    # and a caller's shorter min_cycle_s cannot lower the floor of MIN_CYCLE_IN_PERIODS = 5
    from swingspring_mj.measure._precession import MIN_CYCLE_IN_PERIODS

    assert MIN_CYCLE_IN_PERIODS == 5.0
    t, x, y, _ = synthetic(T=300.0, Tm=6.0, sigma=0.3)
    for min_cycle_s in (None, 1.0):
        with pytest.raises(SwingSpringError, match="fast ripple") as info:
            precession(t, x, y, omega_R=W, min_cycle_s=min_cycle_s)
        assert "3 pendular periods" in str(info.value) and info.value.parameter == "state"
    # told the vertical frequency of a detuned spring whose beat this is, it says so
    with pytest.raises(SwingSpringError, match="beat of a detuned spring") as info:
        precession(t, x, y, omega_R=W, omega_Z=2.0 * W - 2.0 * np.pi / 6.0)
    assert "tuning omega_Z/(2 omega_R) = 0.8333" in str(info.value)
    assert info.value.parameter == "k"
    # 12 s = 6 periods passes the floor and measures its steps (30 deg to < 0.05 deg: the
    # bursts, 0.3 s wide, are far from the plateaus even in so short a cycle)
    t, x, y, _ = synthetic(T=300.0, Tm=12.0, sigma=0.3)
    r = precession(t, x, y, omega_R=W)
    assert r.modulation_period_s == pytest.approx(12.0, abs=0.01)
    assert r.precession_per_cycle_deg == pytest.approx(30.0, abs=0.05)


def test_largest_jump_per_step():
    # the synthetic 30-deg bursts (erf of width 6 s) turn by at most 30 * 0.05 / (6 sqrt(pi))
    # = 0.14 deg per 0.05 s sample at their centre; the conic fit adds its fast wobble
    # (+-0.07 deg, module table), so < 0.3 deg
    t, x, y, _ = synthetic()
    r = precession(t, x, y, omega_R=W)
    assert r.azimuth_largest_jump_deg.shape == r.steps_deg.shape
    assert np.all(r.azimuth_largest_jump_deg > 0.1) and np.all(r.azimuth_largest_jump_deg < 0.3)
    # an unresolved 88-degree burst (width 0.01 s at 0.05 s sampling): the conic fit spreads
    # the jump over about four samples (measured 22.9 deg each), above AMBIGUOUS_JUMP_DEG
    from swingspring_mj.measure._precession import AMBIGUOUS_JUMP_DEG

    t, x, y, _ = synthetic(step_deg=88.0, sigma=0.01)
    r = precession(t, x, y, omega_R=W)
    assert np.all(r.azimuth_largest_jump_deg > 20.0)
    assert np.all(r.azimuth_largest_jump_deg > AMBIGUOUS_JUMP_DEG)


def test_sampling_near_a_quarter_period_is_refused_not_measured_wrong() -> None:
    """The paper's motion scaled to a 1 cm spring (omega_R = 31.3 rad/s, pendular period
    0.2006 s): at the default 0.05 s there are 4.0 samples per swing, where the first and
    third sample of every three-point conic fit are antipodal. The measurement used to accept
    it (the limit was a quarter period) and read 29.7097 deg and 16.7540 s without a warning,
    0.035 deg and 2.6 ms off the scaled paper values (29.74440 deg, 167.00692 s x pi /
    omega_R); the second order's own error is 5e-4 deg. It is now refused with the interval to
    use; at 0.04 s (5.0 samples per swing) the step is good to 1e-5 deg."""
    from swingspring_mj import InitialState, SpringParams, simulate
    from swingspring_mj.measure._measure import measure_precession

    length = 0.01
    params = SpringParams.with_tuning(1.0, m=1.0, l=length, g=9.81)
    scale_t = np.pi / params.omega_R  # paper seconds -> this spring's seconds
    paper_pos, paper_vel = np.array([0.006, 0.0, 0.012]), np.array([0.0, 0.00489, 0.0])
    state = InitialState(tuple(paper_pos * length), tuple(paper_vel * length / scale_t))
    coarse = simulate("exact", state, params, duration=60.0, sample_dt=0.05)
    with pytest.raises(SwingSpringError, match=r"too coarse.*fifth.*every 0\.04 s"):
        measure_precession(coarse)
    fine = measure_precession(simulate("exact", state, params, duration=60.0, sample_dt=0.04))
    # the paper's exact step and cycle (1000 s at 0.01-0.2 s: 29.7443953-29.7443967 deg) are
    # dimensionless and in pendular periods: the same on any spring at the same relative state
    assert fine.precession_per_cycle_deg == pytest.approx(29.744396, abs=1e-5)
    assert fine.modulation_period_s == pytest.approx(167.00692 * scale_t, rel=2e-6)


@pytest.mark.parametrize("command", ["precession", "compare"])
def test_a_sampling_the_measurement_refuses_is_refused_before_the_run(
    command: str, capsys, monkeypatch
) -> None:
    """The 1 cm spring at the default --sample-dt 0.05 s: ``precession`` and ``compare`` say so
    (exit 2, with the flag) before any engine runs, not after the simulation."""
    from swingspring_mj import _engines
    from swingspring_mj.cli import main

    def no_run(info):
        raise AssertionError(f"the {info.name} engine was started: not refused up front")

    monkeypatch.setattr(_engines.Engine, "runner", property(no_run))
    spring = ["--length", "0.01", "--gravity", "9.81", "--stiffness", "3924"]
    ic = ["--ic", "6e-5", "0", "1.2e-4", "0", "4.875e-4", "0", "--duration", "60"]
    extra = ["--engine", "exact"] if command == "precession" else ["--engines", "exact"]
    assert main([command, *extra, *spring, *ic]) == 2
    err = capsys.readouterr().err
    assert "fifth of the pendular period (0.04012 s" in err and "(set with --sample-dt)" in err
