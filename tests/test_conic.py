"""Three-point conic fit (numerical-results section): exactness, tracking and degeneracies."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.ndimage import uniform_filter1d

from swingspring_mj import SwingSpringError
from swingspring_mj.measure._conic import conic_fit
from swingspring_mj.measure._ellipse import wrap_azimuth

W = np.pi  # paper case omega_R, rad/s
DT = 0.05  # engines' default sampling interval, s


def fixed_ellipse(
    theta0: float, A: float, B: float, *, sense: int = 1, T: float = 20.0, dt: float = DT
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Samples of the ellipse with major axis at theta0 (rad) and semi-axes A >= B (m)."""
    t = np.arange(0.0, T, dt)
    z = np.exp(1j * theta0) * (A * np.cos(W * t + 0.3) + 1j * sense * B * np.sin(W * t + 0.3))
    return t, z.real, z.imag


@pytest.mark.parametrize("theta0_deg", [-89.0, -30.0, 0.0, 35.0, 90.0])
@pytest.mark.parametrize("sense", [1, -1])
def test_fixed_ellipse_is_recovered_exactly(theta0_deg: float, sense: int) -> None:
    theta0 = np.radians(theta0_deg)
    t, x, y = fixed_ellipse(theta0, 0.02, 0.008, sense=sense)
    fit = conic_fit(t, x, y, omega_R=W)
    assert fit.n_bridged == 0 and fit.n_line == 0
    assert_allclose(fit.t, t[1:-1])  # each fit belongs to the centre sample of its triple
    # The three points lie exactly on the ellipse, so only rounding remains; at 9 degrees of
    # phase per sample the 3x3 systems have condition numbers ~1e3, hence 1e-10, not 1e-15.
    assert np.abs(wrap_azimuth(fit.azimuth_rad - theta0)).max() < 1e-10
    assert np.ptp(fit.azimuth_rad) < 1e-10  # and the unwrapped series stays on one branch
    assert_allclose(fit.semi_major, 0.02, rtol=1e-10)
    assert_allclose(fit.semi_minor, 0.008, rtol=1e-10)
    assert_allclose(fit.e2, 1 - 0.4**2, rtol=1e-10)


@pytest.mark.parametrize("dt", [0.01, 0.2, 0.45])
def test_fixed_ellipse_any_sampling_interval(dt: float) -> None:
    """The fit does not use the sampling interval: exact for 1.8 to 81 degrees per sample."""
    t, x, y = fixed_ellipse(0.4, 0.03, 0.001, dt=dt)
    fit = conic_fit(t, x, y, omega_R=W)
    assert fit.n_bridged == 0
    # Thin ellipse (B/A = 1/30) at fine sampling: systems are worse conditioned (~1e7).
    assert np.abs(wrap_azimuth(fit.azimuth_rad - 0.4)).max() < 1e-8
    assert_allclose(fit.semi_major, 0.03, rtol=1e-8)


def test_slowly_precessing_ellipse_is_tracked_through_many_turns() -> None:
    """x + i y = e^{i (Omega t + phi0)} (A cos wt + i B sin wt): azimuth = Omega t + phi0."""
    omega, phi0 = 0.05, 0.2  # rad/s: 10 rad (3.2 half-turns) in 200 s
    t = np.arange(0.0, 200.0, DT)
    z = np.exp(1j * (omega * t + phi0)) * (0.02 * np.cos(W * t) + 1j * 0.007 * np.sin(W * t))
    fit = conic_fit(t, z.real, z.imag, omega_R=W)
    assert fit.n_bridged == 0
    err = fit.azimuth_rad - (omega * fit.t + phi0)
    # Unwrapped with no 180-degree slips, and within the kinematic wobble: a rotating ellipse
    # is not a fixed ellipse over a triple; the error is first order in Omega/w (measured
    # 0.25 Omega/w), with period 1/2 of the fast period, and bounded here by 0.5 Omega/w.
    assert np.abs(err).max() < 0.5 * omega / W
    # Averaged over one pendular period (40 samples) the wobble cancels to ~1e-6 rad.
    assert np.abs(uniform_filter1d(err, 40)[40:-40]).max() < 2e-5


def test_planar_swing_gives_the_line_azimuth() -> None:
    """J = 0: the three points are collinear with the origin; the line direction is used."""
    psi = np.radians(-50.0)
    t = np.arange(0.0, 30.0, DT)
    s = 0.015 * np.cos(W * t + 0.1) * (1 + 0.2 * np.sin(0.05 * t))  # modulated, still planar
    fit = conic_fit(t, s * np.cos(psi), s * np.sin(psi), omega_R=W)
    assert fit.n_bridged == 0
    assert fit.n_line == t.size - 2  # every triple is a line fit, none bridged
    assert np.abs(wrap_azimuth(fit.azimuth_rad - psi)).max() < 1e-12  # rounding only
    assert np.all(fit.semi_minor == 0.0)
    # Semi-major = largest sampled radius within one period: samples 9 degrees of phase apart
    # come within cos(4.5 deg) of the tip, and the amplitude drifts by < 1% per period.
    assert_allclose(fit.semi_major, np.abs(s).max() * np.ones_like(fit.t), rtol=0.25)
    local = np.abs(s)[1:-1]
    assert np.all(fit.semi_major >= local * (1 - 1e-12))


def test_nearly_planar_swing_uses_line_fits_at_the_tips() -> None:
    """B/A = 1e-4: tips are unresolvable as conics; line fits there keep the azimuth exact."""
    t, x, y = fixed_ellipse(0.7, 0.02, 2e-6, T=30.0)
    fit = conic_fit(t, x, y, omega_R=W)
    assert fit.n_bridged == 0
    assert 0 < fit.n_line < t.size - 2
    # Line fits err by a few times B/A (documented bound ~2 fallback_line_tol; measured
    # 1.8e-4 rad = 0.01 degree); the conic fits in between are exact.
    err = np.abs(wrap_azimuth(fit.azimuth_rad - 0.7))
    assert err.max() < 2 * fit.criteria["fallback_line_tol"]
    assert err[~fit.line].max() < 1e-9


def test_injected_degenerate_triples_are_bridged() -> None:
    theta0 = np.radians(35.0)
    t, x, y = fixed_ellipse(theta0, 0.02, 0.008, T=60.0)
    x, y = x.copy(), y.copy()
    x[101], y[101] = x[100], y[100]  # a repeated sample
    x[300], y[300] = 0.0, 0.0  # a sample at the origin
    for j, k in enumerate(range(500, 503)):  # three samples on a chord: collinear points
        s = (j + 1) / 4
        x[k], y[k] = (1 - s) * x[499] + s * x[503], (1 - s) * y[499] + s * y[503]
    x[700], y[700] = 5 * x[700], 5 * y[700]  # a wild sample far outside the data
    x[900], y[900] = -x[899], -y[899]  # a sample antipodal to its neighbour
    fit = conic_fit(t, x, y, omega_R=W)

    assert np.all(np.isfinite(fit.azimuth_rad))
    assert np.all(np.isfinite(fit.semi_major)) and np.all(np.isfinite(fit.semi_minor))
    assert fit.n_bridged == int(fit.bridged.sum()) == sum(fit.reasons.values())
    centre = np.flatnonzero(fit.bridged) + 1  # sample index of each bridged triple's centre
    # Mathematically singular triples (two points in one direction through the origin, or a
    # point at the origin) must all be caught.
    for k in (100, 101, 299, 300, 301, 899, 900):
        assert k in centre
    # Every triple that contains the wild sample is rejected (too large, hyperbola or outlier).
    assert {699, 700, 701} <= set(centre)
    assert fit.reasons["singular"] >= 7
    # Nothing far from the injections is touched.
    assert set(centre) <= set(range(99, 103)) | set(range(298, 303)) | set(range(498, 505)) | set(
        range(698, 703)
    ) | set(range(898, 902))
    # Triples with one chord point can still be valid ellipses, slightly tilted: those pass,
    # bounded by the outlier test (2 degrees, measured 0.98); everywhere else exact.
    err_deg = np.degrees(np.abs(wrap_azimuth(fit.azimuth_rad - theta0)))
    assert err_deg.max() < fit.criteria["outlier_deg"]
    assert np.degrees(np.abs(np.diff(fit.azimuth_rad))).max() < fit.criteria["outlier_deg"]
    away = np.ones(t.size - 2, bool)
    for k in (100, 300, 501, 700, 900):
        away[max(k - 6, 0) : k + 6] = False
    assert err_deg[away].max() < 1e-8


def test_bridging_interpolates_across_the_wrap() -> None:
    """A gap straddling +-90 degrees is interpolated on the unwrapped azimuth, not through 0."""
    omega = 0.5  # rad/s: fast enough to cross the wrap within a few samples
    t = np.arange(0.0, 12.0, DT)
    z = np.exp(1j * (omega * t + 1.45)) * (0.02 * np.cos(W * t) + 1j * 0.005 * np.sin(W * t))
    x, y = z.real.copy(), z.imag.copy()
    k = int(np.argmin(np.abs(wrap_azimuth(omega * t + 1.45) - np.pi / 2)))  # at the wrap
    x[k], y[k] = 0.0, 0.0
    fit = conic_fit(t, x, y, omega_R=W)
    assert fit.n_bridged >= 3
    assert np.all(np.abs(np.diff(fit.azimuth_rad)) < 0.05)  # no 180-degree excursion
    # Within the kinematic wobble of a rotating ellipse (0.5 Omega/w, see above).
    assert np.abs(fit.azimuth_rad - (omega * fit.t + 1.45)).max() < 0.5 * omega / W


def test_bad_input_raises() -> None:
    t, x, y = fixed_ellipse(0.0, 0.02, 0.01)
    with pytest.raises(SwingSpringError, match="one length"):
        conic_fit(t, x[:-1], y)
    with pytest.raises(SwingSpringError, match="at least 3 samples"):
        conic_fit(t[:2], x[:2], y[:2])
    with pytest.raises(SwingSpringError, match="increase strictly"):
        conic_fit(t[::-1], x, y)
    xn = x.copy()
    xn[5] = np.nan
    with pytest.raises(SwingSpringError, match=r"x\[5\]"):
        conic_fit(t, xn, y)
    with pytest.raises(SwingSpringError, match="no horizontal motion"):
        conic_fit(t, 0 * x, 0 * y)
    with pytest.raises(SwingSpringError, match="omega_R"):
        conic_fit(t, x, y, omega_R=-1.0)
    # Samples on a straight line that misses the origin: no central ellipse through any triple.
    with pytest.raises(SwingSpringError, match="no acceptable fit"):
        conic_fit(t, np.full_like(t, 0.01), 0.01 * np.sin(W * t), omega_R=W)
