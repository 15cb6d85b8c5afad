"""The instantaneous ellipse (paper eqs. InstEll, ElAzimuth, SemiAxes) against closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from swingspring_mj import SwingSpringError
from swingspring_mj.core._envelopes import reconstruct
from swingspring_mj.measure._ellipse import (
    ellipse_from_state,
    instantaneous_ellipse,
    unwrap_azimuth,
    wrap_azimuth,
)

W = np.pi  # paper case omega_R, rad/s


def envelopes_of(theta0: float, A: float, B: float, phase: float, sense: int) -> tuple:
    """Envelopes ``a, b`` of the ellipse with major axis at ``theta0`` and semi-axes A >= B.

    In the ellipse's own axes ``x' = A cos(w t + phase)``, ``y' = sense B sin(w t + phase)``;
    rotating by ``theta0`` gives ``a = e^{i phase} (A cos th + i s B sin th)``,
    ``b = e^{i phase} (A sin th - i s B cos th)`` and ``J = s A B``.
    """
    e = np.exp(1j * phase)
    c, s = np.cos(theta0), np.sin(theta0)
    a = e * (A * c + 1j * sense * B * s)
    b = e * (A * s - 1j * sense * B * c)
    return a, b


def angle_diff_mod_pi(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return wrap_azimuth(np.asarray(u) - np.asarray(v))


@pytest.mark.parametrize("sense", [1, -1])
def test_azimuth_of_known_ellipse(sense: int) -> None:
    theta0 = np.radians(np.array([-89.9, -60.0, -30.0, 0.0, 1e-7, 17.0, 45.0, 89.0, 90.0]))
    A, B = 0.02, 0.005
    for phase in (0.0, 0.7, -2.5):
        a, b = envelopes_of(theta0, A, B, phase, sense)
        ell = instantaneous_ellipse(a, b)
        # Closed form through atan2 of exactly representable sums: rounding only (~1e-16).
        assert np.abs(angle_diff_mod_pi(ell.azimuth_rad, theta0)).max() < 1e-12
        assert_allclose(ell.semi_major, A, rtol=1e-12)  # rounding only
        assert_allclose(ell.semi_minor, B, rtol=1e-12)
        assert_allclose(ell.J, sense * A * B, rtol=1e-12)
        assert np.all(ell.azimuth_rad > -np.pi / 2) and np.all(ell.azimuth_rad <= np.pi / 2)


def test_azimuth_matches_direct_plot_of_motion() -> None:
    """Check the sign conventions against x = |a| cos(wt + alpha), y = |b| cos(wt + beta)."""
    rng = np.random.default_rng(1)
    phases = np.linspace(0.0, 2.0 * np.pi, 400_001)
    for _ in range(20):
        a, b = rng.normal(size=2) + 1j * rng.normal(size=2)
        x = np.abs(a) * np.cos(phases + np.angle(a))
        y = np.abs(b) * np.cos(phases + np.angle(b))
        k = np.argmax(x * x + y * y)
        ell = instantaneous_ellipse(a, b)
        # The farthest sampled point is within half a phase step (8e-6 rad) of the tip, so its
        # polar angle is within that of the major axis (the tip is where the radius is stationary).
        assert abs(angle_diff_mod_pi(np.arctan2(y[k], x[k]), ell.azimuth_rad)) < 2e-5
        assert_allclose(np.hypot(x[k], y[k]), ell.semi_major, rtol=1e-9)  # quadratic in 8e-6
        # The nearest point is also stationary, but its error grows like (A1/A2)^2 dphi^2.
        assert_allclose(np.hypot(x, y).min(), ell.semi_minor, rtol=1e-7)
        # The sense of traversal follows J: counter-clockwise (h = x ydot - y xdot > 0) for J > 0.
        h = np.mean(x * np.gradient(y) - y * np.gradient(x))
        assert np.sign(h) == np.sign(ell.J)


def test_semi_axes_are_singular_values_and_area_is_pi_abs_J() -> None:
    rng = np.random.default_rng(2)
    a = rng.normal(size=500) + 1j * rng.normal(size=500)
    b = rng.normal(size=500) + 1j * rng.normal(size=500)
    ell = instantaneous_ellipse(a, b)
    M = np.stack([np.stack([a.real, a.imag], -1), np.stack([b.real, b.imag], -1)], -2)
    sv = np.linalg.svd(M, compute_uv=False)
    # Both are backward-stable; the closed form loses at most a few ulps per operation.
    assert_allclose(ell.semi_major, sv[:, 0], rtol=1e-12)
    assert_allclose(ell.semi_minor, sv[:, 1], rtol=1e-10, atol=1e-14)
    J = np.imag(a * np.conj(b))
    assert_allclose(ell.area, np.pi * np.abs(J), rtol=1e-12)  # A2 = |J|/A1 by construction
    assert_allclose(ell.e2, 1.0 - (sv[:, 1] / sv[:, 0]) ** 2, rtol=1e-10, atol=1e-14)


def test_paper_coefficients_and_semi_axes_formula() -> None:
    rng = np.random.default_rng(3)
    a = rng.normal(size=50) + 1j * rng.normal(size=50)
    b = rng.normal(size=50) + 1j * rng.normal(size=50)
    ell = instantaneous_ellipse(a, b)
    alpha, beta = np.angle(a), np.angle(b)
    assert_allclose(ell.P, np.abs(b) ** 2, rtol=1e-14)
    assert_allclose(ell.R, np.abs(a) ** 2, rtol=1e-14)
    assert_allclose(ell.Q, -np.abs(a * b) * np.cos(alpha - beta), rtol=1e-12, atol=1e-14)
    assert_allclose(ell.S, ell.J**2, rtol=1e-14)
    # Points of the motion satisfy P x^2 + 2 Q x y + R y^2 = S (eq. InstEll).
    ph = np.linspace(0.0, 2.0 * np.pi, 37)[:, None]
    x = np.abs(a) * np.cos(ph + alpha)
    y = np.abs(b) * np.cos(ph + beta)
    lhs = ell.P * x**2 + 2.0 * ell.Q * x * y + ell.R * y**2
    assert_allclose(lhs, np.broadcast_to(ell.S, lhs.shape), rtol=1e-9)  # cancellation in lhs
    # Paper eq. SemiAxes, with |J| and theta the major-axis azimuth.
    th = ell.azimuth_rad
    P, Q, R, J = ell.P, ell.Q, ell.R, np.abs(ell.J)
    A1 = J / np.sqrt(P * np.cos(th) ** 2 + Q * np.sin(2 * th) + R * np.sin(th) ** 2)
    A2 = J / np.sqrt(P * np.sin(th) ** 2 - Q * np.sin(2 * th) + R * np.cos(th) ** 2)
    assert_allclose(A1, ell.semi_major, rtol=1e-9)  # the paper's form cancels for thin ellipses
    assert_allclose(A2, ell.semi_minor, rtol=1e-9)
    # Paper eq. ElAzimuth: tan 2 theta = 2Q / (P - R).
    assert_allclose(np.tan(2 * th), 2 * Q / (P - R), rtol=1e-9)


def test_planar_swing_is_a_line_segment() -> None:
    """J = 0: a degenerate ellipse; no division by J, no warning."""
    psi = np.radians(np.array([-75.0, 0.0, 33.0, 90.0]))
    amp = 0.01 * np.exp(0.4j)  # any complex amplitude: the phases of a and b are equal
    a, b = amp * np.cos(psi), amp * np.sin(psi)
    with np.errstate(all="raise"):
        ell = instantaneous_ellipse(a, b)
        e2 = ell.e2
    # J = Im(a b*) is zero up to rounding of the complex products (~1e-16 of |a b|).
    assert np.all(ell.semi_minor <= 1e-15 * ell.semi_major)
    assert_allclose(ell.J, 0.0, atol=1e-19)
    # Real envelopes give J = 0 exactly, and then A2 = 0 exactly.
    assert np.all(instantaneous_ellipse(a.real, b.real).semi_minor == 0.0)
    assert_allclose(ell.semi_major, 0.01, rtol=1e-14)
    assert_allclose(e2, 1.0)
    assert np.abs(angle_diff_mod_pi(ell.azimuth_rad, psi)).max() < 1e-14
    assert np.all(ell.area <= 1e-15 * ell.semi_major**2)  # pi |J|, zero up to rounding


def test_circle_and_point() -> None:
    """Circular motion: azimuth undefined, documented as 0 with e2 = 0; a point: all zero."""
    a = np.array([0.01, 0.01 * np.exp(1.1j)])
    b = -1j * a  # counter-clockwise circle
    ell = instantaneous_ellipse(a, b)
    assert_allclose(ell.semi_major, 0.01, rtol=1e-14)
    assert_allclose(ell.semi_minor, 0.01, rtol=1e-14)
    assert_allclose(ell.e2, 0.0, atol=1e-14)
    assert np.all(ell.azimuth_rad == 0.0)  # circle to within rounding: documented value 0
    with np.errstate(all="raise"):
        pt = instantaneous_ellipse(0.0, 0.0)
        assert float(pt.semi_major) == 0.0 and float(pt.semi_minor) == 0.0
        assert float(pt.e2) == 0.0 and float(pt.azimuth_rad) == 0.0


def test_ellipse_from_state_equals_envelope_ellipse() -> None:
    a, b = envelopes_of(np.radians(25.0), 0.02, 0.004, 0.3, 1)
    t = np.linspace(0.0, 3.0, 31)
    env = np.stack([np.full(t.shape, a), np.full(t.shape, b), np.zeros(t.shape, complex)], -1)
    pos, vel = reconstruct(env, t, W)
    ell = ellipse_from_state(pos[:, 0], pos[:, 1], vel[:, 0], vel[:, 1], W)
    assert np.abs(angle_diff_mod_pi(ell.azimuth_rad, np.radians(25.0))).max() < 1e-12
    assert_allclose(ell.semi_major, 0.02, rtol=1e-12)
    assert_allclose(ell.semi_minor, 0.004, rtol=1e-12)
    with pytest.raises(SwingSpringError, match="omega_R"):
        ellipse_from_state(pos[:, 0], pos[:, 1], vel[:, 0], vel[:, 1], 0.0)


def test_unwrap_azimuth_follows_rotation_through_many_turns() -> None:
    t = np.linspace(0.0, 100.0, 5001)
    theta = 0.2 + 0.31 * t - 0.002 * t**2  # turns forward, then back, across the +-90 wrap
    wrapped = wrap_azimuth(theta)
    assert np.abs(wrapped).max() <= np.pi / 2
    assert_allclose(unwrap_azimuth(wrapped), theta, atol=1e-12)
    # Any branch of the input (mod pi) unwraps to the same continuous curve up to k pi.
    shifted = wrapped + np.pi * np.random.default_rng(4).integers(-3, 4, size=t.size)
    out = unwrap_azimuth(shifted)
    assert_allclose(out - out[0], theta - theta[0], atol=1e-12)


def test_bad_input_raises() -> None:
    with pytest.raises(SwingSpringError, match="NaN or inf"):
        instantaneous_ellipse(np.array([1.0, np.nan]), np.array([1.0, 1.0]))
    with pytest.raises(SwingSpringError, match="1-D"):
        unwrap_azimuth(np.zeros((2, 2)))
    with pytest.raises(SwingSpringError, match="NaN or inf"):
        unwrap_azimuth(np.array([0.0, np.inf]))
