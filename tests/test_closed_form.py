"""The closed-form solution against a direct integration of the modulation equations.

Physics first: every comparison is with an independent high-accuracy integration (DOP853,
rtol 1e-13) of paper eqs. (2.8)-(2.10) written out here on the real 6-vector, or with an
analytic limit (relative equilibria, the homoclinic tanh law, constant equilibria).
"""

from __future__ import annotations

import dataclasses
import math
from functools import cache

import numpy as np
import pytest
from reference import FIRST_ORDER_PERIOD_S, PAPER_PERIOD_S, PAPER_STEP_DEG
from scipy.integrate import solve_ivp

from swingspring_mj import SwingSpringError
from swingspring_mj.theory import from_threewave, invariants, to_threewave
from swingspring_mj.theory._closed_form import ClosedFormSolution
from swingspring_mj.theory._qcubic import q_roots_from_invariants

KAPPA = 3.0 * math.pi / 4.0  # paper case: lam = l0 omega_Z^2 / l^2 = 3 pi^2, omega_R = pi
PAPER_ENV = (0.006 + 0j, -0.00489j / math.pi, 0.012 + 0j)  # x0 = 0.006, ydot0 = 0.00489, z0 = 0.012
GENERIC_ENV = (0.004 + 0.003j, -0.002 + 0.0025j, 0.006 - 0.009j)  # all complex, H, J != 0
T_RUN = 1000.0  # s, the paper's run


def modulation_rhs(t: float, y: np.ndarray, kappa: float) -> list[float]:
    """Eqs. (2.8)-(2.10) in physical time on y = (Re a, Im a, Re b, Im b, Re c, Im c)."""
    a, b, c = y[0] + 1j * y[1], y[2] + 1j * y[3], y[4] + 1j * y[5]
    da = -1j * kappa * np.conj(a) * c
    db = -1j * kappa * np.conj(b) * c
    dc = -0.25j * kappa * (a * a + b * b)
    return [da.real, da.imag, db.real, db.imag, dc.real, dc.imag]


@cache
def integrate(env0: tuple[complex, ...], t_end: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Reference envelopes at n equally spaced times in [0, t_end] (cached between tests)."""
    e0 = np.asarray(env0, dtype=complex)
    y0 = np.column_stack([e0.real, e0.imag]).ravel()
    t = np.linspace(0.0, t_end, n)
    scale = float(np.max(np.abs(e0)))
    sol = solve_ivp(
        modulation_rhs,
        (0.0, t_end),
        y0,
        method="DOP853",
        t_eval=t,
        rtol=1e-13,
        atol=1e-16 * scale,  # envelopes ~1e-2 m: keeps the absolute floor far below rtol
        args=(KAPPA,),
    )
    assert sol.success
    return t, sol.y[0::2].T + 1j * sol.y[1::2].T


def rel_err(x: np.ndarray, ref: np.ndarray) -> float:
    """max |x - ref| / max |ref| (the brief's envelope error measure)."""
    return float(np.max(np.abs(x - ref)) / np.max(np.abs(ref)))


def cubic(Q: np.ndarray, H: float, J: float, N: float) -> np.ndarray:
    """Q-equation right-hand side in the envelope normalisation (tau = sqrt(N) kappa t)."""
    Jc = 2.0 * J / N
    return Q**3 - 2.0 * Q**2 + (1.0 - Jc**2) * Q - 4.0 * H**2 / N**3


def _threewave_state(A2: float, B2: float, W: float, phases=(0.3, -1.1), sign: float = 1.0):
    """Envelopes with |A|^2, |B|^2, |C|^2 given and Z real (a turning point, Y = 0)."""
    xi, eta = phases
    A = math.sqrt(A2) * np.exp(1j * xi)
    B = math.sqrt(B2) * np.exp(1j * eta)
    C = sign * math.sqrt(W) * np.exp(1j * (xi + eta))
    return tuple(complex(v) for v in from_threewave(np.array([A, B, C])))


# ------------------------------------------------------------------ normalisation of Qeqn


def test_q_equation_factors_against_direct_integration():
    # Q = 4|c|^2/N, tau = sqrt(N) kappa t, Jc = 2J/N, 2E = -4H^2/N^3 (envelope normalisation;
    # in the three-wave one: Q = 2|Z|^2/N3, tau = sqrt(2 N3) s, E = -4 H3^2/N3^3 as in the paper).
    # Differentiate the *integrated* Q with the equations' own right-hand side, no closed form.
    _, env = integrate(PAPER_ENV, 400.0, 801)
    inv = invariants(np.asarray(PAPER_ENV))
    H, J, N = float(inv.H), float(inv.J), float(inv.N)
    c = env[:, 2]
    rhs = np.array(
        [modulation_rhs(0.0, np.column_stack([e.real, e.imag]).ravel(), KAPPA) for e in env]
    )
    dc = rhs[:, 4] + 1j * rhs[:, 5]
    Q = 4.0 * np.abs(c) ** 2 / N
    dQ_dt = 8.0 * np.real(np.conj(c) * dc) / N
    dQ_dtau = dQ_dt / (math.sqrt(N) * KAPPA)
    scale = float(np.max(dQ_dtau**2))
    # rtol 1e-13 integration: the residual is rounding-level relative to the cubic's size
    assert np.max(np.abs(dQ_dtau**2 - cubic(Q, H, J, N))) < 1e-10 * scale
    # the paper's symbols read naively with the envelope-normalised N (Q = 2|c|^2/N,
    # tau = sqrt(2N) t, Jc = J/N, E = -4H^2/N^3) do not satisfy the equation: document the trap
    Qn = 2.0 * np.abs(c) ** 2 / N
    naive = Qn**3 - 2 * Qn**2 + (1 - (J / N) ** 2) * Qn - 8 * H**2 / N**3
    dQn = 4.0 * np.real(np.conj(c) * dc) / N / (math.sqrt(2 * N) * KAPPA)
    assert np.max(np.abs(dQn**2 - naive)) > 1e-2 * float(np.max(np.abs(naive)))


def test_closed_form_q_and_its_derivative_match_integration():
    t, env = integrate(GENERIC_ENV, 400.0, 801)
    sol = ClosedFormSolution(GENERIC_ENV, KAPPA)
    N = sol.N
    Q_ref = 4.0 * np.abs(env[:, 2]) ** 2 / N
    # Q is O(1); the integration is good to ~1e-12 over this span
    np.testing.assert_allclose(sol.Q(t), Q_ref, rtol=0, atol=1e-10)
    # dQ/dt of the closed form (8th-order central differences, h = 0.25 s: truncation ~1e-12)
    # against the right-hand side of the modulation equations on the integrated state
    h = 0.25
    w = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])
    tt = t[10:-10]
    fd = sum(wk * sol.Q(tt + (k - 4) * h) for k, wk in enumerate(w)) / h
    dc = sol.envelope_derivatives(tt)[:, 2]
    c = sol.envelopes(tt)[:, 2]
    dQ = 8.0 * np.real(np.conj(c) * dc) / N
    assert np.max(np.abs(fd - dQ)) < 1e-9 * np.max(np.abs(dQ))


# ------------------------------------------------------------------ the paper case


def test_paper_case_invariants_period_and_precession():
    sol = ClosedFormSolution(PAPER_ENV, KAPPA)
    assert sol.kind == "elliptic"
    # the paper quotes three significant figures
    assert sol.H == pytest.approx(4.03e-7, rel=2e-3)
    assert sol.J == pytest.approx(9.34e-6, rel=2e-3)
    assert sol.N == pytest.approx(6.14e-4, rel=2e-3)
    # "the modulation period is approximately 167 seconds" (ours: 167.20 s)
    assert sol.period_s == pytest.approx(PAPER_PERIOD_S, abs=0.25)
    assert sol.period_s == pytest.approx(FIRST_ORDER_PERIOD_S, rel=1e-9)
    # "the precession angle between horizontal excursions is close to 30 degrees" (29.965)
    assert math.degrees(sol.precession_per_period) == pytest.approx(PAPER_STEP_DEG, abs=0.05)
    # "six cycles and 180 degrees in 1000 seconds"
    assert T_RUN / sol.period_s == pytest.approx(6.0, abs=0.05)


@pytest.mark.parametrize("env0", [PAPER_ENV, GENERIC_ENV], ids=["paper", "generic"])
def test_envelopes_match_integration_over_1000_s(env0):
    t, ref = integrate(env0, T_RUN, 2001)
    sol = ClosedFormSolution(env0, KAPPA)
    # brief's target 1e-9; measured ~4e-13 (paper) and ~2e-13 (generic), the integration's
    # own error at rtol 1e-13 over ~6 modulation periods
    assert rel_err(sol.envelopes(t), ref) < 1e-9


def test_envelope_derivatives_are_the_modulation_equations():
    t, ref = integrate(GENERIC_ENV, 300.0, 301)
    sol = ClosedFormSolution(GENERIC_ENV, KAPPA)
    d = sol.envelope_derivatives(t)
    d_ref = np.array(
        [modulation_rhs(0.0, np.column_stack([e.real, e.imag]).ravel(), KAPPA) for e in ref]
    )
    d_ref = d_ref[:, 0::2] + 1j * d_ref[:, 1::2]
    assert d.shape == (t.size, 3)
    assert rel_err(d, d_ref) < 1e-9  # same budget as the envelopes themselves
    # and they are the time derivatives of the closed-form envelopes (8th-order differences)
    h = 0.25
    w = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])
    tt = t[5:-5]
    fd = sum(wk * sol.envelopes(tt + (k - 4) * h) for k, wk in enumerate(w)) / h
    assert rel_err(fd, sol.envelope_derivatives(tt)) < 1e-9


def test_invariants_conserved_and_roots_bound_q():
    sol = ClosedFormSolution(GENERIC_ENV, KAPPA)
    t = np.linspace(-T_RUN, T_RUN, 4001)
    inv = invariants(sol.envelopes(t))
    # exact solution: only rounding (relative ~1e-14) moves H, J, N
    for got, want in ((inv.H, sol.H), (inv.J, sol.J), (inv.N, sol.N)):
        np.testing.assert_allclose(got, want, rtol=1e-12)
    e1, e2, e3 = sol.q_roots
    assert e1 <= e2 <= e3
    np.testing.assert_allclose(cubic(np.array(sol.q_roots), sol.H, sol.J, sol.N), 0, atol=1e-15)
    q = sol.Q(t)
    assert np.all(q >= e1 - 1e-14) and np.all(q <= e2 + 1e-14)
    # over one period Q reaches both turning points (grid of 4001 points over ~11 periods)
    tt = np.linspace(0.0, sol.period_s, 20001)
    assert sol.Q(tt).min() == pytest.approx(e1, abs=1e-7)
    assert sol.Q(tt).max() == pytest.approx(e2, abs=1e-7)
    assert q_roots_from_invariants(sol.H, sol.J, sol.N) == pytest.approx(sol.q_roots, abs=1e-14)


def test_period_is_the_period_of_abs_c_in_the_integration():
    # generic start (not at a turning point, so |c| changes at first order in time)
    sol = ClosedFormSolution(GENERIC_ENV, KAPPA)
    T = sol.period_s
    c0 = abs(GENERIC_ENV[2])
    _, ref = integrate(GENERIC_ENV, 2.0 * T, 3)  # t = 0, T, 2T
    # |c| returns after exactly one period (integration accuracy ~1e-12 relative)
    np.testing.assert_allclose(np.abs(ref[:, 2]), c0, rtol=1e-10)
    # and not after a slightly different time: |c| moves by ~1e-3 relative per second there
    _, off = integrate(GENERIC_ENV, T + 0.1, 2)
    assert abs(abs(off[1, 2]) - c0) > 1e-6 * c0


def test_restart_and_negative_times():
    # the solution is a flow: restarting from any state reproduces it, backwards as well
    sol = ClosedFormSolution(GENERIC_ENV, KAPPA)
    t = np.linspace(-500.0, 500.0, 1001)
    for t1 in (-321.0, 123.4, 999.0):
        again = ClosedFormSolution(sol.envelopes(t1), KAPPA)
        assert rel_err(again.envelopes(t - t1), sol.envelopes(t)) < 1e-12
    assert sol.envelopes(0.0) == pytest.approx(np.asarray(GENERIC_ENV), abs=1e-17)
    assert sol.envelopes(0.0).shape == (3,)
    assert sol.Q(np.zeros((2, 2))).shape == (2, 2)


# ------------------------------------------------------------------ special cases


@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["J<0", "J>0"])
def test_h_zero_rigid_body_reduction(sign):
    # a real, b imaginary, c imaginary: a^2 + b^2 real, times c* imaginary, so H = 0 exactly
    env0 = (0.006 + 0j, sign * 0.002j, 0.012j)
    sol = ClosedFormSolution(env0, KAPPA)
    assert sol.H == 0.0 and sol.kind == "rigid-body"
    Jc = 2.0 * abs(sol.J) / sol.N
    assert sol.q_roots == pytest.approx((0.0, 1.0 - Jc, 1.0 + Jc), abs=1e-15)
    t, ref = integrate(env0, T_RUN, 2001)
    assert rel_err(sol.envelopes(t), ref) < 1e-9  # measured ~2e-13
    # with H = 0 the phases of A, B are constant and one amplitude passes through zero and
    # changes sign (the ellipse turns through a circle), which the real reduction
    # X1' = -X2 X3, ... describes and a polar form could not; Lynch's rate vanishes
    abc = to_threewave(sol.envelopes(t))
    ratio = abc[:, :2] / abc[0, :2]  # real up to rounding
    assert np.max(np.abs(ratio.imag)) < 1e-12
    assert min(ratio[:, 0].real.min(), ratio[:, 1].real.min()) < -0.5
    assert np.all(sol.theta_lynch(t) == 0.0)
    # the turn per period is the right angle through the circle, of undefined sense (issue 14)
    assert sol.precession_per_period == 0.5 * math.pi and not sol.precession_sense_defined
    assert sol.precession_burst_width_s == 0.0  # an instantaneous jump
    assert math.isfinite(sol.period_s)


@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["J>0", "J<0"])
def test_h_zero_reports_the_limit_of_h_to_zero(sign):
    # H = 0 reports 90 deg (sense undefined); at H = +-eps the closed form gives sign(J H) 90
    # deg, approached linearly in H (the burst's width and the step's distance from 90 deg both
    # shrink in proportion to H), and its burst narrows in proportion to H too
    base = (0.006 + 0j, sign * 0.002j, 0.012j)
    at_zero = ClosedFormSolution(base, KAPPA)
    assert at_zero.H == 0.0 and math.degrees(at_zero.precession_per_period) == 90.0
    dev, width = {}, {}
    for eps in (1e-8, -1e-8, 1e-10, -1e-10):
        sol = ClosedFormSolution((base[0], base[1], base[2] + eps), KAPPA)
        assert sol.kind == "elliptic" and sol.precession_sense_defined
        limit = math.copysign(90.0, sol.J * sol.H)
        theta = math.degrees(sol.precession_per_period)
        assert abs(theta) == pytest.approx(
            abs(math.degrees(at_zero.precession_per_period)), abs=2e-3
        )
        assert math.copysign(1.0, theta) == math.copysign(1.0, limit)
        dev[eps], width[eps] = limit - theta, sol.precession_burst_width_s
    # odd in H: +-eps are time reversals of each other (rounding of the invariants: 1e-9 rel)
    assert dev[1e-8] == pytest.approx(-dev[-1e-8], rel=1e-6)
    # linear in H: a 100 times smaller H is 100 times closer (1 % allows the O(H^2) term)
    assert abs(dev[1e-10]) == pytest.approx(abs(dev[1e-8]) / 100.0, rel=1e-2)
    assert width[1e-10] == pytest.approx(width[1e-8] / 100.0, rel=1e-2)


def test_burst_width_matches_the_rate_profile():
    # the width at half maximum of Lynch's rate, from theta_lynch sampled finely around the peak
    # (near H = 0 the burst is a narrow Lorentzian); 1e-3 relative: the finite-difference rate
    # on a grid of width / 2000 and the other term of the rate (1/|A|^2, smooth) under the peak
    sol = ClosedFormSolution((0.006 + 0j, -0.002j, 0.012j + 1e-5), KAPPA)
    w = sol.precession_burst_width_s
    coarse = np.linspace(0.0, sol.period_s, 20001)
    t0 = coarse[np.argmax(np.abs(np.gradient(sol.theta_lynch(coarse), coarse)))]
    t = np.linspace(t0 - 3 * w, t0 + 3 * w, 12001)
    rate = np.abs(np.gradient(sol.theta_lynch(t), t))
    above = t[rate >= 0.5 * rate.max()]
    assert above[-1] - above[0] == pytest.approx(w, rel=1e-3)


@pytest.mark.parametrize(
    "env0",
    [(0.006 + 0j, 0j, 0.012j), (0.006 + 0j, -0.006j, 0j)],
    ids=["planar J=0 (homoclinic)", "circular |J|=N/2"],
)
def test_h_zero_without_a_turn_reports_zero(env0):
    # no turn: planar motion stays in its plane, a circular swing stays a circle
    sol = ClosedFormSolution(env0, KAPPA)
    assert sol.H == 0.0 and sol.precession_per_period == 0.0 and sol.precession_sense_defined


def test_homoclinic_orbit_infinite_period_tanh_law():
    env0 = (0.006 + 0j, 0j, 0.012j)  # J = 0, H = 0, Q0 = 0.941 inside (0, 1)
    sol = ClosedFormSolution(env0, KAPPA)
    assert sol.J == 0.0 and sol.H == 0.0
    assert sol.period_s == math.inf
    assert sol.q_roots == (0.0, 1.0, 1.0)
    t, ref = integrate(env0, 300.0, 601)
    # the orbit approaches the saddle (pure vertical): the integration stays accurate over
    # 300 s (the approach is only algebraic in error growth); measured ~2e-13
    assert rel_err(sol.envelopes(t), ref) < 1e-9
    # sech/tanh limit: Q = tanh^2(sqrt(N) kappa t / 2 + u0), X3 = sqrt(N3/2) tanh, N3 = N/2
    Q0 = sol.Q(0.0)
    rate = 0.5 * math.sqrt(sol.N) * KAPPA
    tt = np.linspace(-200.0, 200.0, 401)
    fits = [np.tanh(rate * tt + s * math.atanh(math.sqrt(Q0))) ** 2 for s in (1.0, -1.0)]
    assert min(np.max(np.abs(sol.Q(tt) - f)) for f in fits) < 1e-13
    # finite envelopes at any time; Q -> 1 (vertical) in both directions of time
    far = sol.Q(np.array([-1e4, 1e4]))
    assert np.all(np.isfinite(sol.envelopes(np.array([-1e4, 1e4]))))
    assert np.all(far > 1.0 - 1e-12)


def test_j_zero_planar_motion_stays_planar():
    env0 = (0.006 + 0j, 0j, 0.012 + 0j)  # swing in the x-z plane with H != 0
    sol = ClosedFormSolution(env0, KAPPA)
    assert sol.J == 0.0 and sol.H != 0.0 and sol.kind == "elliptic"
    t, ref = integrate(env0, T_RUN, 2001)
    env = sol.envelopes(t)
    assert rel_err(env, ref) < 1e-9  # measured ~5e-13
    assert np.max(np.abs(env[:, 1])) < 1e-15  # b stays zero: no precession without J
    assert np.max(np.abs(sol.theta_lynch(t))) < 1e-15


@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["cup", "cap"])
def test_j_zero_relative_equilibria(sign):
    # Z = +-sqrt(N3/6): c0 = +-sqrt(N/12), a0 = 2 sqrt(2) |c0|, b0 = 0 (Vitt & Gorelik modes)
    N = 6e-4
    c0 = sign * math.sqrt(N / 12.0)
    env0 = (math.sqrt(2.0 * N / 3.0) + 0j, 0j, c0 + 0j)
    sol = ClosedFormSolution(env0, KAPPA)
    e1, e2, _ = sol.q_roots
    assert e1 == pytest.approx(1.0 / 3.0, abs=1e-14) and e2 == pytest.approx(e1, abs=1e-14)
    t = np.linspace(0.0, T_RUN, 2001)
    np.testing.assert_allclose(sol.Q(t), 1.0 / 3.0, rtol=0, atol=1e-14)  # no exchange
    # steady rotation of the envelopes: a = a0 e^{-i kappa c0 t}, c = c0 e^{-2 i kappa c0 t}
    exact = np.column_stack(
        [
            env0[0] * np.exp(-1j * KAPPA * c0 * t),
            np.zeros_like(t),
            c0 * np.exp(-2j * KAPPA * c0 * t),
        ]
    )
    assert rel_err(sol.envelopes(t), exact) < 1e-12  # phase drift ~ eps * kappa c0 t
    assert math.isfinite(sol.period_s)  # the small-oscillation period of neighbours


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_relative_equilibrium_with_angular_momentum(sign):
    # double root of the cubic for J != 0: Q* = (2 - sqrt(1 + 3 Jc^2)) / 3, Z real
    N3, Jc = 3e-4, 0.3
    Qs = (2.0 - math.sqrt(1.0 + 3.0 * Jc * Jc)) / 3.0
    W = 0.5 * N3 * Qs
    env0 = _threewave_state(0.5 * N3 * (1 + Jc) - W, 0.5 * N3 * (1 - Jc) - W, W, sign=sign)
    sol = ClosedFormSolution(env0, KAPPA)
    e1, e2, _ = sol.q_roots
    assert e2 - e1 < 1e-14
    t, ref = integrate(env0, T_RUN, 2001)
    np.testing.assert_allclose(sol.Q(t), Qs, rtol=0, atol=1e-14)
    assert rel_err(sol.envelopes(t), ref) < 1e-9  # measured ~3e-13
    # a steadily precessing ellipse: Lynch's Theta grows linearly, sign of J H
    th = sol.theta_lynch(t)
    np.testing.assert_allclose(th, th[-1] * t / t[-1], rtol=0, atol=1e-12)
    assert np.sign(th[-1]) == np.sign(sol.J * sol.H)


@pytest.mark.parametrize(
    "env0",
    [
        (math.sqrt(4e-4) * (1 + 1e-9) + 0j, 1e-10j, math.sqrt(5e-5) + 0j),  # near the cup
        (1e-7 + 0j, 2e-8j, 0.012 + 0j),  # near pure vertical: |a|, |b| ~ 1e-5 |c|
        (0.006 + 0j, 1e-9j, 0.012j + 1e-10),  # near the homoclinic orbit (H, J tiny)
        (0.006 + 0j, 0.002j, 0.012j + 1e-12),  # H ~ 1e-10 of its scale: |B| dips to ~1e-13
    ],
    ids=["near-cup", "near-vertical", "near-homoclinic", "near-H=0"],
)
def test_near_degenerate_orbits_degrade_gracefully(env0):
    sol = ClosedFormSolution(env0, KAPPA)
    assert sol.kind == "elliptic"
    t, ref = integrate(env0, 300.0, 601)
    env = sol.envelopes(t)
    assert np.all(np.isfinite(env)) and math.isfinite(sol.precession_per_period)
    # the roots are computed re-centred where they are accurate, the Jacobi functions from
    # the complementary parameter: measured 1e-13..3e-13 (an mpmath reference agrees to 1e-15)
    assert rel_err(env, ref) < 1e-9


def test_pure_vertical_is_a_constant_equilibrium():
    env0 = (0j, 0j, 0.012 - 0.005j)
    sol = ClosedFormSolution(env0, KAPPA)
    assert sol.kind == "vertical" and sol.period_s == math.inf
    t = np.linspace(-100.0, 100.0, 11)
    np.testing.assert_array_equal(sol.envelopes(t), np.tile(env0, (t.size, 1)))
    np.testing.assert_array_equal(sol.Q(t), 1.0)
    np.testing.assert_array_equal(sol.envelope_derivatives(t), 0.0)


def test_horizontal_start_leaves_the_plane():
    env0 = (0.006 + 0j, 0.003 + 0.002j, 0j)  # c0 = 0, so H = 0
    sol = ClosedFormSolution(env0, KAPPA)
    assert sol.kind == "rigid-body" and sol.Q(0.0) == 0.0
    t, ref = integrate(env0, T_RUN, 2001)
    assert rel_err(sol.envelopes(t), ref) < 1e-9  # measured ~5e-14
    assert sol.Q(t).max() > 0.5  # energy goes into the vertical mode


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_circular_conical_motion_stays_horizontal(sign):
    env0 = (0.006 + 0j, sign * 0.006j, 0j)  # circular: J = -+N/2, B = 0 or A = 0
    sol = ClosedFormSolution(env0, KAPPA)
    assert abs(sol.J) == pytest.approx(0.5 * sol.N, rel=1e-15)
    t = np.linspace(-T_RUN, T_RUN, 101)
    np.testing.assert_allclose(sol.envelopes(t), np.tile(env0, (t.size, 1)), rtol=0, atol=1e-18)
    np.testing.assert_array_equal(sol.Q(t), 0.0)


def test_rest_state():
    sol = ClosedFormSolution((0, 0, 0), KAPPA)
    assert sol.kind == "rest" and sol.period_s == math.inf
    assert np.all(sol.envelopes(np.array([0.0, 5.0])) == 0)


# ------------------------------------------------------------------ input checks


@pytest.mark.parametrize(
    ("env0", "kappa", "match"),
    [
        ((0.006, 0.0), KAPPA, "shape"),
        ((0.006, np.nan, 0.012), KAPPA, "inf or nan"),
        (("x", 0, 0), KAPPA, "not numbers"),
        (PAPER_ENV, 0.0, "kappa = 0.0"),
        (PAPER_ENV, -1.0, "positive"),
        (PAPER_ENV, math.inf, "finite"),
    ],
)
def test_bad_input_raises_swingspring_error(env0, kappa, match):
    with pytest.raises(SwingSpringError, match=match):
        ClosedFormSolution(env0, kappa)


def test_bad_times_and_immutability():
    sol = ClosedFormSolution(PAPER_ENV, KAPPA)
    with pytest.raises(SwingSpringError, match="inf or nan"):
        sol.envelopes([0.0, np.nan])
    with pytest.raises(dataclasses.FrozenInstanceError):
        sol.kappa = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        sol.env0[0] = 0.0
    with pytest.raises(SwingSpringError, match="J = "):
        q_roots_from_invariants(0.0, 1.0, 1.0)


# ------------------------------------------------------------------ the one home of the Q-cubic
def test_scaled_q_cubic_and_roots_agree_with_the_invariant_form():
    """``jc = 2J/N`` (not ``J/N``): the dimensionless cubic and roots are the envelope ones."""
    from swingspring_mj.theory import (
        jc_from_invariants,
        q_cubic,
        q_roots,
        q_star,
        scaled_invariants,
    )

    for env0 in (PAPER_ENV, GENERIC_ENV):
        inv = invariants(np.asarray(env0))
        H, J, N = float(inv.H), float(inv.J), float(inv.N)
        jc, E = jc_from_invariants(J, N), -2.0 * H**2 / N**3
        assert jc == pytest.approx(2.0 * J / N, rel=1e-15)
        assert scaled_invariants(np.asarray(env0))[0] == jc
        Q = np.linspace(-0.2, 1.2, 29)
        np.testing.assert_allclose(q_cubic(Q, jc, E), cubic(Q, H, J, N), atol=1e-14)
        roots = q_roots(jc, E)
        np.testing.assert_allclose(roots, q_roots_from_invariants(H, J, N), rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(cubic(np.array(roots), H, J, N), 0.0, atol=1e-13)
        # Q* is the maximum of f = P - 2E on [0, 1 - |jc|], inside the orbit [e1, e2]
        qs = q_star(jc)
        grid = np.linspace(0.0, 1.0 - abs(jc), 20001)
        assert q_cubic(qs, jc) >= q_cubic(grid, jc).max() - 1e-15
        assert roots[0] <= qs <= roots[1]
    with pytest.raises(SwingSpringError, match="E = "):
        q_roots(0.2, 0.01)  # E > 0: no motion
    with pytest.raises(SwingSpringError, match="too large"):
        q_roots(0.0, -1.0)  # below -f(Q*)/2


def test_detuned_parameters_name_the_engine_not_a_flag():
    import swingspring_mj as ss
    from swingspring_mj.theory import closed_form_solution

    params = ss.SpringParams(k=4.1 * math.pi**2)
    with pytest.raises(SwingSpringError) as info:
        closed_form_solution(ss.PAPER_STATE, params)
    assert info.value.parameter == "engine"
    assert "modulation engine" in str(info.value) and "--" not in str(info.value)
