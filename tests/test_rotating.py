"""Precession of the swing plane: rotating frame, Omega_general, Omega_lynch and Theta.

Physics first: the rotating-frame equations are checked against rotated inertial solutions,
the pattern-evocation constraint (paper eq. Factors) is checked on integrations with the rate
of eq. OmegaGen, and Lynch's Theta (eq. OmegaSpec) is compared with the azimuth of the
instantaneous ellipse and with an exact per-period quadrature.
"""

from __future__ import annotations

import math
import warnings
from functools import cache

import numpy as np
import pytest
from reference import FIRST_ORDER_STEP_DEG
from scipy.integrate import solve_ivp

from swingspring_mj import SwingSpringError
from swingspring_mj.theory import invariants
from swingspring_mj.theory._closed_form import ClosedFormSolution
from swingspring_mj.theory._rotating import (
    omega_general,
    omega_lynch,
    rotating_frame_rhs,
    theta_lynch,
    theta_per_period_exact,
)

KAPPA = 3.0 * math.pi / 4.0  # paper case, 1/(m s)
PAPER_ENV = (0.006 + 0j, -0.00489j / math.pi, 0.012 + 0j)  # alpha0 - beta0 = pi/2
GENERIC_ENV = (0.004 + 0.003j, -0.002 + 0.0025j, 0.006 - 0.009j)
T_RUN = 1000.0


def modulation_rhs(t: float, y: np.ndarray, kappa: float) -> np.ndarray:
    """Inertial eqs. (2.8)-(2.10), physical time, complex state (a, b, c)."""
    a, b, c = y
    return np.array(
        [
            -1j * kappa * np.conj(a) * c,
            -1j * kappa * np.conj(b) * c,
            -0.25j * kappa * (a * a + b * b),
        ]
    )


def solve(rhs, env0, t_eval, **kw):
    e0 = np.asarray(env0, dtype=complex)
    sol = solve_ivp(
        rhs,
        (t_eval[0], t_eval[-1]),
        e0,
        method="DOP853",
        t_eval=t_eval,
        rtol=1e-13,
        atol=1e-16 * float(np.max(np.abs(e0))),  # envelopes ~1e-2 m
        **kw,
    )
    assert sol.success
    return sol.y.T


@cache
def inertial_run(env0: tuple[complex, ...], t_end: float, n: int):
    t = np.linspace(0.0, t_end, n)
    return t, solve(modulation_rhs, env0, t, args=(KAPPA,))


def rotate(env: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Envelopes seen from a frame turned by theta (counter-clockwise): a_r, b_r, c."""
    a, b, c = env[:, 0], env[:, 1], env[:, 2]
    co, si = np.cos(theta), np.sin(theta)
    return np.column_stack([co * a + si * b, -si * a + co * b, c])


def azimuth(env: np.ndarray) -> np.ndarray:
    """Major-axis azimuth of the instantaneous ellipse, unwrapped modulo 180 degrees (rad).

    tan 2 theta = 2|ab| cos(alpha - beta) / (|a|^2 - |b|^2) (paper eq. ElAzimuth); atan2 of
    the two sides picks the major axis (checked in test_azimuth_formula_picks_major_axis).
    """
    a, b = env[:, 0], env[:, 1]
    two_theta = np.arctan2(2.0 * np.real(a * np.conj(b)), np.abs(a) ** 2 - np.abs(b) ** 2)
    return 0.5 * np.unwrap(two_theta)


def rel_err(x, ref):
    return float(np.max(np.abs(x - ref)) / np.max(np.abs(ref)))


# ------------------------------------------------------------------ rotating frame


def test_rotating_rhs_without_rotation_is_the_modulation_rhs():
    e = np.asarray(GENERIC_ENV)
    np.testing.assert_allclose(
        rotating_frame_rhs(0.0, e, 0.0, KAPPA), modulation_rhs(0.0, e, KAPPA), rtol=1e-15
    )
    # a callable rate sees (t, state)
    seen = []
    rotating_frame_rhs(2.5, e, lambda t, s: seen.append((t, s.copy())) or 0.0, KAPPA)
    assert seen[0][0] == 2.5 and np.array_equal(seen[0][1], e)


def test_constant_rotation_is_the_rotated_inertial_solution():
    # sign convention: Omega > 0 is a frame turning counter-clockwise, a_r = cos a + sin b, ...
    omega = 0.01  # rad/s
    t = np.linspace(0.0, 300.0, 301)
    rot = solve(lambda t, y: rotating_frame_rhs(t, y, omega, KAPPA), GENERIC_ENV, t)
    exact = rotate(ClosedFormSolution(GENERIC_ENV, KAPPA).envelopes(t), omega * t)
    assert rel_err(rot, exact) < 1e-10  # integration accuracy (rtol 1e-13) over 300 s


@cache
def pattern_run(env0: tuple[complex, ...], t_end: float, n: int):
    """Rotating-frame integration with Omega = omega_general of the current rotating state."""
    t = np.linspace(0.0, t_end, n)

    def rhs(t, y):
        return rotating_frame_rhs(t, y, lambda t, s: omega_general(s, KAPPA), KAPPA)

    return t, solve(rhs, env0, t)


@pytest.mark.parametrize(
    ("env0", "t_end"), [(PAPER_ENV, T_RUN), (GENERIC_ENV, 40.0)], ids=["paper", "generic"]
)
def test_pattern_evocation_rate_keeps_abs_ab_constant(env0, t_end):
    # eq. Factors: d|ab|^2/dt = -2 Re(ab*) [2 kappa Im(abc*) + Omega (|a|^2 - |b|^2)] = 0
    t, rot = pattern_run(env0, t_end, 401)
    a, b = rot[:, 0], rot[:, 1]
    # the rate is singular where |a| = |b|; the runs stay clear of it
    assert np.min(np.abs(np.abs(a) ** 2 - np.abs(b) ** 2)) > 1e-6
    ab = np.abs(a * b)
    np.testing.assert_allclose(ab, ab[0], rtol=1e-9)  # integration error only (measured 3e-13)
    # J and N are invariants of the rotating-frame equations too
    inv = invariants(rot)
    np.testing.assert_allclose(inv.J, inv.J[0], rtol=1e-10)
    np.testing.assert_allclose(inv.N, inv.N[0], rtol=1e-10)
    if env0 == GENERIC_ENV:  # Re(ab*) != 0 here, so the constraint is not trivially met
        assert abs(np.real(a[0] * np.conj(b[0]))) > 1e-2 * ab[0]
        free = solve(lambda t, y: rotating_frame_rhs(t, y, 0.0, KAPPA), env0, t)
        assert np.ptp(np.abs(free[:, 0] * free[:, 1])) > 1e-3 * ab[0]  # without it, |ab| moves


def test_general_rate_is_lynch_rate_for_quadrature_phases():
    # alpha - beta = pi/2 (paper case): Omega_general = Omega_lynch all along, Re(ab*) stays 0,
    # and the rotating-frame state is the inertial closed form turned by Theta_lynch(t)
    t, rot = pattern_run(PAPER_ENV, T_RUN, 401)
    og = omega_general(rot, KAPPA)
    ol = omega_lynch(rot, KAPPA)
    np.testing.assert_allclose(og, ol, rtol=0, atol=1e-9 * np.max(np.abs(ol)))
    assert np.max(np.abs(np.real(rot[:, 0] * np.conj(rot[:, 1])))) < 1e-12 * abs(PAPER_ENV[0]) ** 2
    sol = ClosedFormSolution(PAPER_ENV, KAPPA)
    exact = rotate(sol.envelopes(t), theta_lynch(t, PAPER_ENV, KAPPA))
    assert rel_err(rot, exact) < 1e-9  # integration accuracy over 1000 s (measured 2e-13)


# ------------------------------------------------------------------ precession angle


def test_theta_per_period_paper_case():
    sol = ClosedFormSolution(PAPER_ENV, KAPPA)
    th = theta_per_period_exact(sol.H, sol.J, sol.N, KAPPA)
    # "the precession angle between horizontal excursions is close to 30 degrees": 29.9647
    assert math.degrees(th) == pytest.approx(FIRST_ORDER_STEP_DEG, abs=1e-4)
    # two independent exact routes (Q-quadrature here, Carlson R_J in the closed form) agree
    # to rounding (measured 5e-14 deg)
    assert math.degrees(th - sol.precession_per_period) == pytest.approx(0.0, abs=1e-10)
    # kappa only rescales time: the angle per period does not depend on it
    assert theta_per_period_exact(sol.H, sol.J, sol.N, 2.0 * KAPPA) == pytest.approx(th, rel=1e-15)


@pytest.mark.parametrize("env0", [PAPER_ENV, GENERIC_ENV], ids=["paper", "generic"])
def test_integrated_omega_lynch_per_cycle_matches_exact(env0):
    sol = ClosedFormSolution(env0, KAPPA)
    T = sol.period_s
    exact = math.degrees(theta_per_period_exact(sol.H, sol.J, sol.N, KAPPA))
    # (1) Omega_lynch along the closed-form envelopes, cycle by cycle: the rate is smooth and
    # T-periodic, so the periodic trapezoid rule on 2000 points is exact to rounding
    n = 2000
    for k in range(int(T_RUN // T)):
        tk = k * T + np.arange(n) * (T / n)
        per = math.degrees(float(np.sum(omega_lynch(sol.envelopes(tk), KAPPA))) * T / n)
        assert per == pytest.approx(exact, abs=1e-6)  # brief: 1e-6 deg; measured 2e-13
    # (2) along an independent integration of the modulation equations, sampled every
    # T/2000 (< 0.1 s) and integrated by theta_lynch's spline (4th order); its own error
    # estimate is held below 1e-8 rad = 6e-7 deg (measured errors 2e-11 / 3e-10 deg)
    cycles, per = 5, 2000
    t = np.linspace(0.0, cycles * T, cycles * per + 1)
    env = solve(modulation_rhs, env0, t, args=(KAPPA,))
    theta = np.degrees(theta_lynch(t, env, KAPPA, atol=1e-8))
    np.testing.assert_allclose(np.diff(theta[::per]), exact, rtol=0, atol=1e-6)


def test_azimuth_of_instantaneous_ellipse_tracks_theta():
    # theta: azimuth of the ellipse of an independent integration; Theta: Lynch's angle,
    # exact from the closed form. The paper reports max |theta - Theta| = 0.0063 deg for its
    # integration. Here Omega_lynch = (xi' - eta')/2 is exactly the azimuth rate, so the two
    # agree to the integration error: measured 1.4e-11 deg over 1000 s (2.5e-14 deg with the
    # closed-form envelopes). Margin 1e-6 deg: far above rounding, far below the paper's value.
    t, env = inertial_run(PAPER_ENV, T_RUN, 20001)
    theta = azimuth(env)
    Theta = theta_lynch(t, PAPER_ENV, KAPPA)
    assert theta[0] == 0.0  # a0 real, b0 imaginary: the major axis starts on x
    diff = np.degrees(np.max(np.abs(theta - theta[0] - Theta)))
    assert diff < 1e-6
    # "the instantaneous ellipse rotates through six cycles and 180 degrees in 1000 seconds"
    # (1000 s is 5.98 periods starting just before a burst: 176.9 degrees)
    assert np.degrees(Theta[-1]) == pytest.approx(180.0, abs=5.0)


def test_azimuth_formula_picks_major_axis():
    # sample the fast phase of the horizontal motion x + i y for frozen envelopes
    t, env = inertial_run(PAPER_ENV, T_RUN, 201)
    phase = np.linspace(0.0, 2.0 * math.pi, 4001)[None, :]
    z = np.real(env[:, :1] * np.exp(1j * phase)) + 1j * np.real(env[:, 1:2] * np.exp(1j * phase))
    far = z[np.arange(len(t)), np.argmax(np.abs(z), axis=1)]
    # direction of the farthest point, modulo pi, against the formula (grid error ~ 1e-3 rad)
    d = np.angle(far) - azimuth(env)
    d = (d + 0.5 * math.pi) % math.pi - 0.5 * math.pi
    assert np.max(np.abs(d)) < 2e-3


def test_ellipse_area_is_pi_J():
    _, env = inertial_run(PAPER_ENV, T_RUN, 201)
    phase = np.linspace(0.0, 2.0 * math.pi, 257)[None, :-1]
    x = np.real(env[:, :1] * np.exp(1j * phase))
    y = np.real(env[:, 1:2] * np.exp(1j * phase))
    # shoelace area of the traced ellipse: exact for trigonometric polynomials (periodic
    # trapezoid), so equal to pi J to rounding; J > 0 means counter-clockwise (positive area)
    area = 0.5 * np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1)
    area *= (2.0 * math.pi / 256) / math.sin(2.0 * math.pi / 256)  # chord-to-arc factor
    J = float(invariants(np.asarray(PAPER_ENV)).J)
    np.testing.assert_allclose(area, math.pi * J, rtol=1e-10)


# ------------------------------------------------------------------ degenerate inputs


def test_rates_at_degenerate_states_are_safe():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # |a| = |b|: the pattern-evocation rate is undefined (inf with a numerator, nan without)
        assert math.isinf(omega_general((0.003 + 0j, 0.003j, 0.012j + 0.001), KAPPA))
        assert math.isnan(omega_general((0.003 + 0j, 0.003 + 0j, 0.0), KAPPA))
        # H = 0: Lynch's rate is zero, including circular motion where its denominator is 0
        assert omega_lynch((0.006 + 0j, 0.002j, 0.012j), KAPPA) == 0.0
        assert omega_lynch((0.006 + 0j, 0.006j, 0j), KAPPA) == 0.0
        assert omega_lynch((0j, 0j, 0j), KAPPA) == 0.0
    both = omega_lynch(np.array([PAPER_ENV, GENERIC_ENV]), KAPPA)
    assert both.shape == (2,) and np.all(np.isfinite(both))


@pytest.mark.parametrize(
    "env0",
    [
        (math.sqrt(4e-4) * (1 + 1e-9) + 0j, 1e-10j, math.sqrt(5e-5) + 0j),  # near the cup
        (1e-7 + 0j, 2e-8j, 0.012 + 0j),  # near pure vertical
        (0.006 + 0j, 0.002j, 0.012j + 1e-8),  # near H = 0
    ],
    ids=["near-cup", "near-vertical", "near-H=0"],
)
def test_theta_per_period_near_degenerate(env0):
    sol = ClosedFormSolution(env0, KAPPA)
    th = theta_per_period_exact(sol.H, sol.J, sol.N, KAPPA)
    # graded Gauss-Legendre resolves the narrow bursts: agrees with the closed form to
    # rounding of the invariants (measured <= 3e-10 deg)
    assert math.degrees(th - sol.precession_per_period) == pytest.approx(0.0, abs=1e-8)


def test_theta_per_period_tends_to_right_angle_as_h_vanishes():
    # the burst turns the ellipse through 90 degrees as |b| (or |a|) nearly vanishes
    for eps, sign in ((1e-8, 1.0), (-1e-8, -1.0)):
        sol = ClosedFormSolution((0.006 + 0j, -0.002j, 0.012j + eps), KAPPA)
        assert np.sign(sol.H * sol.J) == sign
        th = math.degrees(theta_per_period_exact(sol.H, sol.J, sol.N, KAPPA))
        assert th == pytest.approx(sign * 90.0, abs=1e-3)
    sol = ClosedFormSolution((0.006 + 0j, -0.002j, 0.012j), KAPPA)  # H = 0 exactly
    # on H = 0 the burst is a jump through a circle: the right angle, sense undefined, as the
    # closed form reports it; circular swinging (|J| = N/2) never turns
    assert theta_per_period_exact(sol.H, sol.J, sol.N, KAPPA) == 0.5 * math.pi
    assert sol.precession_per_period == 0.5 * math.pi
    assert theta_per_period_exact(0.0, 1e-4, 2e-4, KAPPA) == 0.0


def test_theta_lynch_sampled_mode_checks_its_accuracy():
    sol = ClosedFormSolution(PAPER_ENV, KAPPA)
    fine = np.linspace(0.0, 400.0, 4001)
    got = theta_lynch(fine, sol.envelopes(fine), KAPPA)
    np.testing.assert_allclose(got, sol.theta_lynch(fine), rtol=0, atol=1e-10)  # 4th order
    coarse = np.linspace(0.0, 400.0, 21)  # 20 s samples cannot resolve the ~30 s bursts
    with pytest.raises(SwingSpringError, match="too sparse"):
        theta_lynch(coarse, sol.envelopes(coarse), KAPPA)
    theta_lynch(coarse, sol.envelopes(coarse), KAPPA, atol=None)  # check disabled
    with pytest.raises(SwingSpringError, match="strictly increasing"):
        theta_lynch(fine[::-1], sol.envelopes(fine), KAPPA)
    with pytest.raises(SwingSpringError, match="shape"):
        theta_lynch(fine, sol.envelopes(fine)[:10], KAPPA)


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((4e-7, 1e-5, -1.0, KAPPA), "N must be positive"),
        ((4e-7, 1e-3, 6e-4, KAPPA), "J = "),
        ((1e-4, 1e-5, 6e-4, KAPPA), "too large"),
        ((4e-7, 1e-5, 6e-4, 0.0), "kappa"),
    ],
)
def test_theta_per_period_bad_input(args, match):
    with pytest.raises(SwingSpringError, match=match):
        theta_per_period_exact(*args)
