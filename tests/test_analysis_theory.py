"""The theory figures (paper Figs. 1-6): data consistent with the equations, figures written.

Each study's ``compute(quick=True)`` is checked against the equation it draws; each figure is
drawn, written with ``save_figure`` and read back. Tolerances are stated with their reasons.
Fast: the whole file runs in seconds (no timing asserts).
"""

from __future__ import annotations

import dataclasses
import itertools
import os

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import matplotlib.image as mpimg
from matplotlib.figure import Figure
from scipy.integrate import solve_ivp
from scipy.optimize import least_squares, minimize

from swingspring_mj.analysis import THEORY_STUDIES, _headless, load_study
from swingspring_mj.analysis import fig01_model as fig01
from swingspring_mj.analysis import fig02_critical_plane as fig02
from swingspring_mj.analysis import fig03_zplane as fig03
from swingspring_mj.analysis import fig04_qphase as fig04
from swingspring_mj.analysis import fig05_tricorn as fig05
from swingspring_mj.analysis import fig06_threewave_surfaces as fig06
from swingspring_mj.analysis._style import DPI
from swingspring_mj.theory import threewave_invariants, to_threewave

# Quantities of order 1 computed in a handful of floating-point operations: rounding is a few
# 1e-16, so 1e-12 leaves four orders of margin without hiding a wrong formula (which would be
# off by O(1e-2) or more).
ROUND = 1e-12


def assert_close(actual, desired, atol, rtol=0.0):
    """``assert_allclose`` with ``desired`` broadcast to ``actual``'s shape."""
    actual = np.asarray(actual)
    np.testing.assert_allclose(actual, np.broadcast_to(desired, actual.shape), rtol=rtol, atol=atol)


@pytest.fixture(scope="module")
def headless():
    return _headless.configure_headless()


@pytest.fixture(scope="module")
def data():
    """``compute(quick=True)`` of every study, computed once for the module."""
    _headless.configure_headless()
    return {name: load_study(name).compute(quick=True) for name in THEORY_STUDIES}


# --------------------------------------------------------------------------- data and drawing
# Axes that draw() fills with data (lines, collections or images), per study; colour bars count
# (they hold the colour mesh).
DATA_AXES = {
    "fig01_model": 3,  # side view at two instants, top view (when rendering is available)
    "fig02_critical_plane": 1,
    "fig03_zplane": 2,  # the portrait and its colour bar
    "fig04_qphase": 2,  # J = 0 and J = 0.25
    "fig05_tricorn": 1,
    "fig06_threewave_surfaces": 5,  # the profiles and four surfaces
}
# Fields that mark "none" with NaN, as their docstrings say (fig04: no saddle for J != 0).
NAN_FIELDS = {"fig04_qphase": {"saddle", "curves", "roots"}, "fig06_threewave_surfaces": {"orbits"}}


def _float_fields(d):
    for f in dataclasses.fields(d):
        v = getattr(d, f.name)
        if isinstance(v, np.ndarray) and v.dtype.kind in "fc":
            yield f.name, v
        elif isinstance(v, float):
            yield f.name, np.asarray(v)


@pytest.mark.parametrize("name", THEORY_STUDIES)
def test_study_data_is_finite_and_drawn(name, data, headless):
    """``compute(quick=True)`` gives finite numbers, and ``draw`` puts them on the expected axes."""
    mod = load_study(name)
    d = data[name]
    fields = dict(_float_fields(d))
    assert fields, "a study returns numbers"
    for field, v in fields.items():
        assert not np.isinf(v).any(), (name, field)
        if field in NAN_FIELDS.get(name, set()):
            assert np.isfinite(v).any(), (name, field)
        else:
            assert np.isfinite(v).all(), (name, field)
    fig = mod.draw(d)
    with_data = [ax for ax in fig.axes if ax.lines or ax.collections or ax.images]
    rendered = name != "fig01_model" or headless.available
    assert len(with_data) == (DATA_AXES[name] if rendered else 0)
    for ax in with_data:
        xy = [np.asarray(line.get_xydata(), dtype=float) for line in ax.lines]
        if xy:  # every line drawn has finite points (NaN breaks a line, which is allowed)
            assert all(np.isfinite(p).any() for p in xy if p.size), (name, ax)
    # the figure's lines carry the data: some plotted value is one computed by compute()
    plotted = np.concatenate(
        [np.ravel(line.get_xydata()) for ax in with_data for line in ax.lines] or [np.zeros(0)]
    )
    if plotted.size:
        computed = np.concatenate([np.ravel(v) for v in fields.values()])
        assert np.isin(plotted[np.isfinite(plotted)], computed).any(), name


# --------------------------------------------------------------------------- Fig. 2
def test_fig02_semi_ellipses_conserve_N(data):
    d = data["fig02_critical_plane"]
    for ells, Ns in ((d.ellipses_main, d.N_main), (d.ellipses_other, np.ones(len(d.psi_other)))):
        re, im, R = ells[..., 0], ells[..., 1], ells[..., 2]
        assert_close(R**2 + 2 * (re**2 + im**2), Ns[:, None], rtol=0, atol=ROUND)
        # end points on the plane C (R = 0) at |C| = sqrt(N/2): c0 and -c0, antipodal
        assert_close(R[:, [0, -1]], 0.0, atol=1e-7)  # sqrt of rounding ~1e-8
        assert_close(ells[:, 0, :2], -ells[:, -1, :2], atol=ROUND)
        assert_close(np.hypot(re[:, 0], im[:, 0]), np.sqrt(Ns / 2), atol=ROUND)
    # every main semi-ellipse lies in the vertical plane at psi_main
    e_perp = np.array([-np.sin(d.psi_main), np.cos(d.psi_main)])
    assert_close(d.ellipses_main[..., :2] @ e_perp, 0.0, atol=ROUND)


def test_fig02_exact_orbits_are_heteroclinic_solutions(data):
    d = data["fig02_critical_plane"]
    # sampled exact orbit: N = R^2 + 2|C|^2 constant, H = J = 0, on its semi-ellipse
    assert_close(d.orbits_N, d.N_main[:, None], rtol=0, atol=ROUND)
    assert_close(d.orbits_H, 0.0, atol=ROUND)
    assert_close(d.orbits_J, 0.0, atol=ROUND)
    orb = d.orbits_main
    N_orb = orb[..., 2] ** 2 + 2 * (orb[..., 0] ** 2 + orb[..., 1] ** 2)
    assert_close(N_orb, d.N_main[:, None], atol=ROUND)
    # and it is a solution of the three-wave equations: integrate from s = -2 to s = 2
    c0, psi = 0.6, 0.7
    A0, B0, C0 = fig02.heteroclinic_orbit(c0, psi, np.array([-2.0]), phi1=0.4)

    def rhs(_s, y):
        A, B, C = y[0] + 1j * y[1], y[2] + 1j * y[3], y[4] + 1j * y[5]
        dA, dB, dC = fig02.threewave_rhs(A, B, C)
        return [dA.real, dA.imag, dB.real, dB.imag, dC.real, dC.imag]

    y0 = [A0[0].real, A0[0].imag, B0[0].real, B0[0].imag, C0[0].real, C0[0].imag]
    sol = solve_ivp(rhs, (-2.0, 2.0), y0, rtol=1e-11, atol=1e-13, method="DOP853")
    A1, B1, C1 = fig02.heteroclinic_orbit(c0, psi, np.array([2.0]), phi1=0.4)
    y1 = np.array([A1[0].real, A1[0].imag, B1[0].real, B1[0].imag, C1[0].real, C1[0].imag])
    # rtol 1e-11 over a time of 4 with growth rate |c0| < 1: error ~1e-10, bound 1e-8
    assert_close(sol.y[:, -1], y1, atol=1e-8)
    # C runs along the line through the origin at azimuth psi, from c0 = -|c0| e^(i psi)
    far = fig02.heteroclinic_orbit(c0, psi, np.array([-40.0, 40.0]))[2]
    assert_close(far, [-c0 * np.exp(1j * psi), c0 * np.exp(1j * psi)], atol=1e-12)


# --------------------------------------------------------------------------- Fig. 3
def _threewave_H(Z1, Z2, N):
    """``H3 = Re(A B C*)`` of the ``J = 0`` state with reduced ``Z = Z1 + i Z2`` (``xi = eta = 0``),
    from the core's invariants: independent of the figure's formula."""
    A = B = np.sqrt(0.5 * N - Z1**2 - Z2**2)
    return threewave_invariants(np.array([A, B, complex(Z1, Z2)]))[0]


def _fd_grad(f, z, h=1e-6):
    """Central finite differences of ``f(Z1, Z2)`` at ``z``."""
    return np.array(
        [(f(*(z + h * e)) - f(*(z - h * e))) / (2 * h) for e in (np.eye(2)[0], np.eye(2)[1])]
    )


def test_fig03_equilibria_are_critical_points(data):
    d = data["fig03_zplane"]
    H = lambda z1, z2: float(_threewave_H(z1, z2, d.N))  # noqa: E731
    # critical points of the three-wave H by finite differences (truncation h^2 ~ 1e-12,
    # rounding eps/h ~ 1e-10: 1e-8 is loose; a point 0.01 away has |grad| ~ 0.02)
    for z in d.equilibria:
        assert np.linalg.norm(_fd_grad(H, z)) < 1e-8
        assert np.linalg.norm(_fd_grad(H, z + np.array([0.01, 0.0]))) > 1e-2
    # and the extrema: maximising / minimising the three-wave H from elsewhere in the disc
    # lands on them
    for z_eq, sign, start in (
        (d.equilibria[0], -1, [0.2, 0.3]),
        (d.equilibria[1], 1, [-0.5, -0.2]),
    ):
        res = minimize(
            lambda z, s=sign: s * H(*z),
            start,
            method="Nelder-Mead",
            options={"xatol": 1e-10, "fatol": 1e-14},
        )
        assert_close(res.x, z_eq, atol=1e-6)
    # the figure's gradient is the gradient of its Hamiltonian (checked off the equilibria too)
    rng = np.random.default_rng(5)
    for z in rng.uniform(-0.4, 0.4, (10, 2)):
        assert_close(fig03.grad_H(*z, d.N), _fd_grad(H, z), atol=1e-8)
    # they are the extrema of H inside the disc: H = +-(N/3) sqrt(N/6)
    assert_close(d.equilibria_H, np.array([1.0, -1.0]) * (d.N / 3) * np.sqrt(d.N / 6), atol=ROUND)
    z = rng.uniform(-1, 1, (20000, 2))
    z = z[np.sum(z**2, axis=1) <= d.N / 2]
    assert np.max(np.abs(fig03.hamiltonian(z[:, 0], z[:, 1], d.N))) <= d.equilibria_H[0]


def test_fig03_level_curves(data):
    d = data["fig03_zplane"]
    H = fig03.hamiltonian(d.curves[..., 0], d.curves[..., 1], d.N)
    assert_close(H, np.broadcast_to(d.H_levels[:, None], H.shape), atol=ROUND)
    np.testing.assert_array_equal(d.curves[:, 0], d.curves[:, -1])  # closed
    assert np.all(np.sum(d.curves**2, axis=-1) < d.N / 2)  # inside |Z|^2 = N/2 when H != 0
    # the boundary circle and the imaginary axis are the level H = 0
    assert_close(fig03.hamiltonian(*d.circle.T, d.N), 0.0, atol=ROUND)
    np.testing.assert_array_equal(d.homoclinic[:, 0], 0.0)
    assert_close(np.abs(d.homoclinic[:, 1]), np.sqrt(d.N / 2), atol=ROUND)
    # the flow (Hamilton's equations) is tangent to the level curves: v . grad H = 0
    g = fig03.grad_H(d.arrow_points[:, 0], d.arrow_points[:, 1], d.N)
    assert_close(np.sum(g * d.arrow_velocity, axis=-1), 0.0, atol=ROUND)


def test_fig03_hamiltonian_is_the_threewave_one():
    """``H = Z1 (N/2 - |Z|^2)`` is ``Re(A B C*)`` for ``J = 0`` after the reduction."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        # J = 0: |A| = |B|; Z = C exp(-i(xi + eta))
        amp, xi, eta = rng.uniform(0.1, 0.6), *rng.uniform(0, 2 * np.pi, 2)
        C = complex(*rng.normal(size=2)) * 0.4
        A, B = amp * np.exp(1j * xi), amp * np.exp(1j * eta)
        H3, N3, J3 = threewave_invariants(np.array([A, B, C]))
        Z = C * np.exp(-1j * (xi + eta))
        scale = np.sqrt(N3)  # the figure is in units N = 1
        H_fig = fig03.hamiltonian(Z.real / scale, Z.imag / scale, 1.0) * N3**1.5
        assert abs(J3) < ROUND
        assert_close(H_fig, H3, rtol=1e-12, atol=ROUND)


# --------------------------------------------------------------------------- Fig. 4
def test_fig04_curves_satisfy_the_Q_equation_and_close(data):
    d = data["fig04_qphase"]
    assert d.exists.all()
    for i, J in enumerate(d.J_values):
        for k, E in enumerate(d.E_values):
            c = d.curves[i, k]
            resid = c[:, 1] ** 2 - fig04.cubic(c[:, 0], J, E)
            # roots polished to rounding; the residual is a sum of O(0.1) terms: 1e-10 is loose
            assert np.max(np.abs(resid)) < 1e-10, (J, E)
            np.testing.assert_array_equal(c[0], c[-1])
            assert c[:, 0].min() >= -ROUND
            assert c[:, 0].max() <= d.Q_max[i] + ROUND
            # the turning points q1, q2 (where dQ/dtau = 0) are on the curve, up to the rounding
            # of q1 + (q2 - q1)
            assert_close([c[:, 0].min(), c[:, 0].max()], d.roots[i, k, :2], atol=ROUND)


def test_fig04_homoclinic_and_centre(data):
    d = data["fig04_qphase"]
    i0 = int(np.flatnonzero(d.J_values == 0.0)[0])
    k0 = int(np.flatnonzero(d.E_values == 0.0)[0])
    c = d.curves[i0, k0]
    assert c[:, 0].min() == 0.0 and c[:, 0].max() == pytest.approx(1.0, abs=ROUND)
    assert_close(d.saddle[i0], [1.0, 0.0], atol=ROUND)
    assert np.isnan(d.saddle[1 - i0]).all()  # no saddle in the accessible interval for J != 0
    for i, J in enumerate(d.J_values):
        q = d.Q_centre[i]
        dV = -0.5 * (3 * q**2 - 4 * q + 1 - J**2)
        assert abs(dV) < ROUND
        # E_min = V(Q*) is the minimum of V on the accessible interval (grid check: 1e-6 is
        # the quadratic error of a 1e-4 grid at a minimum with V'' ~ 1)
        grid = np.linspace(0, 1 - abs(J), 10001)
        assert d.E_min[i] == pytest.approx(fig04.potential(grid, J).min(), abs=1e-6)
        assert d.E_min[i] <= d.E_values.min()  # so every caption value has a real curve
    # J = 0.25: the lowest caption value is within 1% of the bound; below the bound: no curve
    i1 = 1 - i0
    assert d.E_min[i1] == pytest.approx(-0.064131, abs=1e-6)
    assert fig04.closed_curve(0.25, d.E_min[i1] - 1e-3) is None
    assert fig04.cubic_roots(0.25, d.E_min[i1] - 1e-3) is None


def test_fig04_Q_equation_from_threewave_states():
    """The Q-equation with ``Q = 2|C|^2/N``, ``J = J/N``, ``E = -4H^2/N^3``, ``tau = sqrt(2N) s``
    holds identically for arbitrary three-wave states built from physical envelopes."""
    rng = np.random.default_rng(11)
    env = (rng.normal(size=(50, 3)) + 1j * rng.normal(size=(50, 3))) * 0.01  # a, b, c in m
    abc = to_threewave(env)
    H, N, J = threewave_invariants(abc)
    A, B, C = abc.T
    Q = 2 * np.abs(C) ** 2 / N
    # d|C|^2/ds = 2 Im(A B C*) from i C' = A B; dQ/dtau = (2/N) d|C|^2/ds / sqrt(2N)
    dQ_dtau = (2 / N) * 2 * np.imag(A * B * np.conj(C)) / np.sqrt(2 * N)
    rhs = np.array(
        [fig04.cubic(q, j, e) for q, j, e in zip(Q, J / N, -4 * H**2 / N**3, strict=True)]
    )
    assert_close(dQ_dtau**2, rhs, rtol=1e-9, atol=ROUND)


def test_fig04_axes_in_the_project_notation_are_the_papers_numbers():
    """The axes drawn as ``Q = 4|c|^2/N``, ``Jc = 2J/N``, ``E = -2H^2/N^3``,
    ``tau = sqrt(N) kappa t`` (envelope invariants) are the paper's three-wave values, and the
    Q-equation holds in them
    along an integrated modulation solution (physical time, the engine's equations)."""
    from swingspring_mj.core._params import PAPER_PARAMS as p
    from swingspring_mj.theory._modulation import integrate_envelopes, modulation_derivatives
    from swingspring_mj.theory._scaled import realise

    t = np.linspace(0.0, 400.0, 801)  # s: more than two modulation periods
    env = integrate_envelopes(realise(0.25, 0.5, 6e-4), t, p)  # Jc = 0.25 as in the right panel
    a, b, c = env.T
    N = np.abs(a) ** 2 + np.abs(b) ** 2 + 4 * np.abs(c) ** 2
    J = np.imag(a * np.conj(b))
    H = np.real((a * a + b * b) * np.conj(c))
    Q, Jc, E = 4 * np.abs(c) ** 2 / N, 2 * J / N, -2 * H**2 / N**3
    H3, N3, J3 = threewave_invariants(to_threewave(env))
    assert_close(Q, 2 * np.abs(c) ** 2 / N3, atol=ROUND)
    assert_close(Jc, J3 / N3, atol=ROUND)
    assert_close(E, -4 * H3**2 / N3**3, atol=ROUND)
    assert_close(np.sqrt(N), np.sqrt(2 * N3), atol=ROUND)
    dQ_dt = 8 * np.real(np.conj(c) * modulation_derivatives(env, p)[:, 2]) / N  # 1/s
    dQ_dtau = dQ_dt / (np.sqrt(N) * p.kappa)
    assert np.ptp(Q) > 0.5  # a wide orbit: the check is not near a fixed point
    assert_close(dQ_dtau**2, fig04.cubic(Q, Jc[0], E[0]), atol=1e-10)
    # reading the paper's formulas with the envelope N (sqrt(2N), J/N) is off by O(0.05)
    assert (
        np.max(np.abs((dQ_dt / (np.sqrt(2 * N) * p.kappa)) ** 2 - fig04.cubic(Q, Jc[0], E[0])))
        > 0.01
    )


# --------------------------------------------------------------------------- Fig. 5
def test_fig05_surface_is_E_zero(data):
    d = data["fig05_tricorn"]
    assert_close(fig05.implicit_F(d.J, d.Q, d.P), 0.0, atol=ROUND)
    assert_close(
        d.stripes[..., 1] ** 2 - fig04.cubic(d.stripes[..., 0], d.stripe_J[:, None], 0.0),
        0.0,
        atol=ROUND,
    )
    assert np.all(d.Q >= 0) and np.all(d.Q <= 1 - np.abs(d.J) + ROUND)


def _tricorn_F(J, Q, P):
    """``(dQ/dtau)^2 - P(Q)`` at ``E = 0``, written out from eq. (2.23) (not the figure's code)."""
    return P**2 - (Q**3 - 2 * Q**2 + (1 - J**2) * Q)


def _complex_step_grad(x, h=1e-30):
    """Gradient of the polynomial ``_tricorn_F`` by complex steps: exact to rounding."""
    return np.array([(_tricorn_F(*(x + 1j * h * e))).imag / h for e in np.eye(3)])


def test_fig05_three_singular_points(data):
    """The points where the surface ``F = 0`` is not smooth, found by a search from many starts
    (``F = 0`` and ``grad F = 0``), are exactly the three the figure marks."""
    d = data["fig05_tricorn"]

    def residual(x):
        return np.concatenate([[_tricorn_F(*x)], _complex_step_grad(x)])

    found = []
    for start in itertools.product(
        np.linspace(-1.3, 1.3, 6), np.linspace(-0.3, 1.3, 5), (-0.3, 0.3)
    ):
        sol = least_squares(residual, start, xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if np.max(np.abs(residual(sol.x))) < 1e-10:
            found.append(sol.x)
    found = np.array(found)
    # cluster: every solution is within 1e-6 of a marked point, and every marked point is hit
    dist = np.linalg.norm(found[:, None, :] - d.singular_points[None], axis=-1)
    assert dist.min(axis=1).max() < 1e-6
    assert set(dist.argmin(axis=1)) == {0, 1, 2}
    for p in d.singular_points:
        assert abs(_tricorn_F(*p)) < ROUND
        assert np.linalg.norm(_complex_step_grad(p)) < ROUND
    # the figure's F and grad F are these (so the smoothness check below uses the right ones)
    rng = np.random.default_rng(2)
    x = rng.uniform(-1, 1, (50, 3))
    assert_close(fig05.implicit_F(*x.T), _tricorn_F(*x.T), atol=ROUND)
    assert_close(fig05.grad_F(*x.T), np.array([_complex_step_grad(v) for v in x]), atol=ROUND)
    # elsewhere on the surface the gradient does not vanish: smooth away from the three points
    surf = np.stack([d.J, d.Q, d.P], axis=-1).reshape(-1, 3)
    dist = np.min(np.linalg.norm(surf[:, None, :] - d.singular_points[None], axis=-1), axis=1)
    g = np.linalg.norm(fig05.grad_F(*surf.T), axis=-1)
    assert g[dist > 0.05].min() > 1e-3


# --------------------------------------------------------------------------- Fig. 6
def test_fig06_radii_satisfy_the_cubic(data):
    d = data["fig06_threewave_surfaces"]
    for i, J in enumerate(d.J_values):
        rhs = 0.5 * (d.Q[i] ** 3 - 2 * d.Q[i] ** 2 + (1 - J**2) * d.Q[i])
        assert_close(d.R[i] ** 2, rhs, atol=ROUND)
        assert_close(d.X[i] ** 2 + d.Y[i] ** 2, rhs[:, None], atol=ROUND)
        assert d.Q[i, 0] == 0 and d.Q[i, -1] == pytest.approx(1 - J, abs=ROUND)
        assert_close(d.R[i, [0, -1]], 0.0, atol=1e-7)  # closed ends
        o = d.orbits[i]
        np.testing.assert_array_equal(o[:, 0], d.X_plane)
        assert_close(o[:, 0] ** 2 + o[:, 1] ** 2, -fig04.potential(o[:, 2], J), atol=ROUND)
    # nested: at every height the surface for larger |J| lies inside
    q = np.linspace(0, 0.7, 50)
    radii = np.array([fig06.radius(q, J) for J in d.J_values])
    assert np.all(np.diff(radii, axis=0) <= 0)


# --------------------------------------------------------------------------- Fig. 1
def test_fig01_render(data, headless):
    if not headless.available:
        pytest.skip(f"rendering unavailable: {headless.message}")
    d = data["fig01_model"]
    assert d.available and d.backend == headless.backend
    assert d.side.shape == (2, fig01.HEIGHT, fig01.WIDTH, 3) and d.side.dtype == np.uint8
    assert d.top.shape == d.side.shape
    for img in (*d.side, *d.top):
        assert img.astype(float).std() > 10  # not blank (a flat image has std 0)
    # two instants differ (the scaled bob moves ~120 px between them)
    assert np.mean(np.abs(d.side[0].astype(float) - d.side[1].astype(float))) > 0.05
    assert np.count_nonzero(np.any(d.side[0] != d.side[1], axis=-1)) > 200
    # the spring: pixels with the tendon's chromaticity (rgba 0.2 0.45 0.85; shading changes
    # the brightness, not the hue; sky and floor are >= 0.07 away), all on the segment from
    # the pivot to the bob (within 12 px: the tendon radius and the bob's size)
    rgb = np.array(fig01.SPRING_RGBA[:3])
    for img, bob in zip(d.side, d.bob_side, strict=True):
        f = img.astype(float)
        total = f.sum(axis=-1)
        chroma = f / np.maximum(total, 1.0)[..., None]
        spring = (np.abs(chroma - rgb / rgb.sum()).max(axis=-1) < 0.03) & (total > 150)
        rows, cols = np.nonzero(spring)
        assert spring.sum() > 200  # measured 700-1200
        lo = np.minimum(d.pivot_side, bob) - 12
        hi = np.maximum(d.pivot_side, bob) + 12
        assert cols.min() >= lo[0] and cols.max() <= hi[0]
        assert rows.min() >= lo[1] and rows.max() <= hi[1]
    # the bob (rgba 0.85 0.25 0.15) is where the projection of its position says
    for img, bob in zip(d.side, d.bob_side, strict=True):
        f = img.astype(float)
        red = (f[..., 0] > 120) & (f[..., 0] > 2.5 * f[..., 1]) & (f[..., 0] > 2.5 * f[..., 2])
        rows, cols = np.nonzero(red)
        assert red.sum() > 50
        assert_close([cols.mean(), rows.mean()], bob, atol=4)  # px; sphere ~20 px


def test_fig01_spring_is_visible(headless):
    if not headless.available:
        pytest.skip(f"rendering unavailable: {headless.message}")
    pos = np.array([[0.12, 0.0, 0.24]])  # paper state x20, as in the figure
    vel = np.zeros((1, 3))
    with_spring = fig01.render_frames(pos, vel)["side"][0].astype(float)
    without = fig01.render_frames(pos, vel, show_spring=False)["side"][0].astype(float)
    changed = np.abs(with_spring - without).sum(axis=-1) > 30
    # a 1 m tendon of radius 8 mm spans ~330 px by ~3 px at this framing
    assert changed.sum() > 300
    px = with_spring[changed]
    chroma = (px / px.sum(axis=1, keepdims=True)).mean(axis=0)
    rgb = np.array(fig01.SPRING_RGBA[:3])
    # shading scales the colour; the chromaticity stays that of rgba 0.2 0.45 0.85 (measured
    # 0.01 away); the sky and floor of the scene are 0.07 or more away
    assert_close(chroma, rgb / rgb.sum(), atol=0.03)


def test_fig01_without_rendering(monkeypatch):
    unavailable = _headless.HeadlessStatus(None, "rendering unavailable: test", ())
    monkeypatch.setattr(fig01, "configure_headless", lambda **_: unavailable)
    d = fig01.compute(quick=True)
    assert not d.available and d.side.shape[0] == 0 and "unavailable" in d.message
    fig = fig01.draw(d)
    assert isinstance(fig, Figure) and fig.texts  # a notice instead of images


# --------------------------------------------------------------------------- headless
def test_configure_headless_is_cached(headless):
    again = _headless.configure_headless()
    assert again is headless
    assert matplotlib.get_backend().lower() == "agg"
    if headless.available:
        assert os.environ["MUJOCO_GL"] == headless.backend
    assert headless.message


def test_configure_headless_reports_missing_library(monkeypatch):
    monkeypatch.setattr(_headless, "_STATUS", None)
    monkeypatch.setattr(_headless, "_probe", lambda backend: "could not create a context")
    monkeypatch.setattr(_headless.ctypes.util, "find_library", lambda name: None)
    monkeypatch.delenv(_headless._INHERITED, raising=False)
    monkeypatch.setenv("MUJOCO_GL", "egl")
    status = _headless.configure_headless()
    assert status.backend is None and not status.available
    assert "libEGL.so.1" in status.message and "libOSMesa.so" in status.message
    assert [b for b, _ in status.tried] == ["egl", "osmesa"]


# --------------------------------------------------------------------------- files
# Pixel variance of a figure in [0, 1] grey levels: a blank page is 0; these line drawings on
# white measure 0.01-0.2, so 2e-3 flags an empty or nearly empty figure.
MIN_VARIANCE = 2e-3


@pytest.mark.parametrize("name", THEORY_STUDIES)
def test_figure_file_written(name, data, tmp_path):
    mod = load_study(name)
    fig = mod.draw(data[name])
    assert isinstance(fig, Figure)
    assert fig._suptitle is not None or any(ax.get_title() for ax in fig.axes)
    (path,) = _headless.save_figure(fig, tmp_path / mod.FIGURE_NAME, formats=("png",), dpi=DPI)
    assert path == tmp_path / f"{name}.png"
    img = mpimg.imread(path)
    w, h = fig.get_size_inches() * DPI
    assert img.shape[:2] == (round(h), round(w))
    grey = img[..., :3].mean(axis=-1)
    assert grey.var() > MIN_VARIANCE
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{name}.png"]  # no temporaries


def test_save_figure_formats_and_atomicity(data, tmp_path):
    fig = fig03.draw(data["fig03_zplane"])
    paths = _headless.save_figure(fig, tmp_path / "sub" / "f", formats=("png", "pdf", "svg"))
    assert [p.suffix for p in paths] == [".png", ".pdf", ".svg"]
    assert paths[1].read_bytes()[:5] == b"%PDF-"
    assert b"<svg" in paths[2].read_bytes()[:2000]
    before = paths[0].read_bytes()
    with pytest.raises(ValueError):
        _headless.save_figure(fig, tmp_path / "sub" / "f", formats=("png", "nosuchformat"))
    # the failed format left no temporary file, and the earlier files are intact
    assert sorted(p.name for p in (tmp_path / "sub").iterdir()) == ["f.pdf", "f.png", "f.svg"]
    assert len(paths[0].read_bytes()) > 0 and paths[0].read_bytes()[:8] == before[:8]
