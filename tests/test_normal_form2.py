"""Second-order modulation theory (issue 12): coefficients, limits, symmetries, the engine.

Tolerances are explained where they are set. "s" is the amplitude relative to the paper's state.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from reference import FIRST_ORDER_STEP_DEG, SECOND_ORDER_PERIOD_S, SECOND_ORDER_STEP_DEG
from scipy.optimize import brentq

import swingspring_mj as ss
from swingspring_mj.measure._measure import precession_report, theory_prediction
from swingspring_mj.theory import _normal_form2 as nf2
from swingspring_mj.theory._normal_form2_coefficients import W3_TERMS

PAPER = ss.PAPER_PARAMS
# a resonant dimensional case (the README's example) and a stiff, detuned one (tuning 2.27)
OTHER = ss.SpringParams(m=2.0, l=1.5, g=9.81, k=52.32)
STIFF = ss.SpringParams(m=1.0, l=1.0, g=9.81, k=200.0)
# resonant again (omega_Z = 2 omega_R) but dimensional: k = 4 m g / l
RES2 = ss.SpringParams(m=0.5, l=2.0, g=9.81, k=4.0 * 0.5 * 9.81 / 2.0)
ALL_PARAMS = (PAPER, OTHER, STIFF, RES2)


def _rotated(state: ss.InitialState, phi: float) -> ss.InitialState:
    c, s = math.cos(phi), math.sin(phi)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return ss.InitialState(tuple(R @ state.pos), tuple(R @ state.vel))


# ------------------------------------------------------------------------- coefficients
@pytest.mark.parametrize("params", ALL_PARAMS)
def test_cubic_coefficient_is_the_first_order_coupling(params):
    # at resonance k3 = -kappa omega_R exactly (eqs. 2.8-2.10); off resonance the envelope c
    # is normalised with omega_Z, which changes k3 by a factor 1 + O(sigma/omega_R)
    nf = nf2.normal_form(params)
    if params.is_resonant():
        assert nf.k3 == pytest.approx(-params.kappa * params.omega_R, rel=1e-14)
    else:
        assert nf.k3 == pytest.approx(
            -params.kappa * params.omega_R, rel=abs(nf.sigma) / nf.omega_R
        )


def test_first_order_equations_are_recovered():
    # with the shifts switched off, the envelope equations are eqs. (2.8)-(2.10) (resonance)
    from swingspring_mj.theory._modulation import modulation_derivatives

    rng = np.random.default_rng(1)
    env = (rng.normal(size=(5, 3)) + 1j * rng.normal(size=(5, 3))) * 0.01
    d1 = nf2.modulation2_derivatives(env, PAPER, first_order=True)
    np.testing.assert_allclose(d1, modulation_derivatives(env, PAPER), rtol=1e-13, atol=1e-19)


def test_resonant_coefficients_in_readable_form():
    # the rational numbers quoted in docs/second_order.md (resonance, units omega_R^2 / l^2)
    for params in (PAPER, OTHER, RES2):
        nf = nf2.normal_form(params)
        unit = params.omega_R**2 / params.l**2
        assert nf.d_AA / unit == pytest.approx(3 / 32, rel=1e-13)
        assert nf.d_AB / unit == pytest.approx(51 / 64, rel=1e-13)
        assert nf.d_AC / unit == pytest.approx(-57 / 64, rel=1e-13)
    # and the equations written in the envelopes a, b, c
    p = PAPER
    wR, l, kap = p.omega_R, p.l, p.kappa
    rng = np.random.default_rng(0)
    a, b, c = (rng.normal(size=3) + 1j * rng.normal(size=3)) * 0.01
    P = abs(a) ** 2 + abs(b) ** 2
    s2 = a * a + b * b
    da = -1j * kap * np.conj(a) * c
    da += 1j * wR / l**2 * (3 / 32 * P * a + 39 / 256 * s2 * np.conj(a) - 57 / 64 * abs(c) ** 2 * a)
    db = -1j * kap * np.conj(b) * c
    db += 1j * wR / l**2 * (3 / 32 * P * b + 39 / 256 * s2 * np.conj(b) - 57 / 64 * abs(c) ** 2 * b)
    dc = -1j * kap / 4 * s2 - 1j * wR / l**2 * 57 / 128 * P * c
    got = nf2.modulation2_derivatives(np.array([a, b, c]), p)
    np.testing.assert_allclose(got, [da, db, dc], rtol=1e-12, atol=1e-19)


def test_generator_is_real_and_nonresonant():
    # W3 is a real function (conjugate monomials carry conjugate coefficients) made of
    # non-resonant monomials only: the resonant ones stay in the normal form
    nf = nf2.normal_form(PAPER)
    terms = dict(nf.w3)
    for p, cf in terms.items():
        conj = (p[1], p[0], p[3], p[2], p[5], p[4])
        assert terms[conj] == pytest.approx(np.conj(cf), rel=1e-15)
        na, nb, nc = p[0] - p[1], p[2] - p[3], p[4] - p[5]
        assert na + nb + 2 * nc != 0
    assert len(W3_TERMS) == len(terms)


# ------------------------------------------------------------------------- exact limits
@pytest.mark.parametrize("params", ALL_PARAMS)
def test_pure_bounce_has_no_frequency_shift(params):
    # the vertical motion of a linear spring is exactly harmonic: the |C|^4 shift vanishes
    # and the generator has no purely vertical monomial (no c^3 terms), at every order the
    # normal form reaches; the engine then reproduces z0 cos(omega_Z t) to integration accuracy
    nf = nf2.normal_form(params)
    assert nf.d_CC == 0.0
    assert all(p[:4] != (0, 0, 0, 0) for p, _ in nf.w3)
    z0 = 0.05 * params.l
    st = ss.InitialState((0.0, 0.0, z0), (0.0, 0.0, 0.0))
    tp = params.period_Z
    tr = nf2.simulate_modulation2(st, params, duration=100 * tp, sample_dt=tp / 16)
    # 1e-10 of the amplitude over 100 vertical periods: DOP853 at rtol 1e-13
    np.testing.assert_allclose(tr.z, z0 * np.cos(params.omega_Z * tr.t), atol=1e-10 * z0)
    assert np.max(np.abs(tr.pos[:, :2])) == 0.0


def conical_pendulum(rho: float, params: ss.SpringParams) -> tuple[float, float]:
    """Exact steady circular swing of radius ``rho`` (m): angular frequency (rad/s) and the
    height of the bob above the equilibrium point (m, negative: the spring stretches).

    Force balance on the bob: the tension ``k (r - l0)`` along the rod of length ``r`` gives
    ``Omega^2 = omega_Z^2 (1 - l0/r)`` (horizontal) and ``Omega^2 h = g`` (vertical, ``h`` the
    depth below the pivot), with ``r^2 = rho^2 + h^2``.
    """
    w2, l0, g = params.omega_Z**2, params.l0, params.g

    def f(r):
        om2 = w2 * (1.0 - l0 / r)
        return r * r - rho * rho - (g / om2) ** 2

    r = brentq(f, params.l * (1.0 - 1e-9), params.l * 2.0, xtol=1e-16, rtol=1e-15)
    om2 = w2 * (1.0 - l0 / r)
    return math.sqrt(om2), params.l - g / om2


@pytest.mark.parametrize("params", ALL_PARAMS)
def test_conical_pendulum_frequency_shift(params):
    # circular orbit: A = rho, B = C = 0 is invariant and turns at
    # omega_R + f_u / omega_R = omega_R (1 + 2 d_AA rho^2 / omega_R^2). The exact force balance
    # (with the stretch it induces) gives Omega = omega_R (1 + c2 rho^2 + O(rho^4)): the
    # relative error of the predicted shift must fall like rho^2 (factor 4 per halving)
    nf = nf2.normal_form(params)
    errs = []
    for rho in (0.04 * params.l, 0.02 * params.l, 0.01 * params.l):
        om, _ = conical_pendulum(rho, params)
        shift_exact = om / params.omega_R - 1.0
        shift_nf = 2.0 * nf.d_AA * rho**2 / params.omega_R**2
        errs.append(abs(shift_nf / shift_exact - 1.0))
    assert errs[-1] < 2e-3  # O(rho^2/l^2) = 1e-4 with a modest constant
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.05)
    assert errs[1] / errs[2] == pytest.approx(4.0, rel=0.05)


@pytest.mark.parametrize("params", (PAPER, OTHER))
def test_conical_pendulum_state_maps_to_a_circle(params):
    # the exact relative equilibrium, mapped to the normal form, is the circular orbit B = C = 0
    # to O(rho^3) (the map removes the mean stretch of the spring); the engine started there
    # keeps the radius and turns at the exact Omega to O(rho^4)
    rho = 0.02 * params.l
    om, z = conical_pendulum(rho, params)
    st = ss.InitialState((rho, 0.0, z), (0.0, om * rho, 0.0))
    env = nf2.initial_envelopes(st, params)
    A, B, C = 0.5 * (env[0] + 1j * env[1]), 0.5 * (env[0] - 1j * env[1]), env[2]
    assert abs(B) < 1e-3 * rho and abs(C) < 1e-3 * rho  # (rho/l)^2 = 4e-4 relative
    assert abs(A) == pytest.approx(rho, rel=1e-3)
    period = 2.0 * math.pi / om
    tr = nf2.simulate_modulation2(st, params, duration=40 * period, sample_dt=period / 200)
    radius = np.hypot(tr.x, tr.y)
    assert np.ptp(radius) < 1e-3 * rho  # stays circular: ripple O(rho^3)
    # the mean height (stretch and rise of the bob, ~rho^2/l) is reproduced to O(rho^2)
    # relative; the ripple of z is the third-order part the map leaves out, O(rho/l) relative
    # (measured 0.5 rho/l)
    assert np.mean(tr.z) == pytest.approx(z, rel=1e-3)
    assert np.ptp(tr.z) < (rho / params.l) * abs(z)
    # the turning rate of the reconstructed motion against the exact one: the frequency
    # shift om - omega_R ~ 1e-4 omega_R is predicted to O(rho^2) relative
    phase = np.unwrap(np.arctan2(tr.y, tr.x))
    om_engine = np.polyfit(tr.t, phase, 1)[0]
    assert (om_engine - params.omega_R) == pytest.approx(om - params.omega_R, rel=2e-3)


def test_spherical_pendulum_guide_is_a_different_limit():
    # guide only (issue text): the rigid spherical pendulum's circular swing turns at
    # omega_R (1 + rho^2 / (4 l^2)); the spring's stretch lowers that. At resonance the normal
    # form gives 2 d_AA / omega_R^2 = 3/(16 l^2) < 1/(4 l^2)
    nf = nf2.normal_form(PAPER)
    assert 2.0 * nf.d_AA / PAPER.omega_R**2 == pytest.approx(3.0 / 16.0, rel=1e-14)
    stiff = ss.SpringParams(m=1.0, l=1.0, g=PAPER.g, k=1e8)
    nf_s = nf2.normal_form(stiff)
    assert 2.0 * nf_s.d_AA / stiff.omega_R**2 == pytest.approx(0.25, rel=1e-6)


def test_stiff_limit_is_the_spherical_pendulum():
    # an independent check of d_AB: for omega_Z >> 2 omega_R the vertical wave is far off
    # resonance and follows the swing adiabatically, C = -k3 A B / (omega_R sigma), adding
    # -k3^2 |A B|^2 / (omega_R sigma) to K. The ellipse then precesses at
    # J (2 d_AA - d_AB_eff) / (2 omega_R), which must become the rigid spherical pendulum's
    # apsidal rate (3/8) omega_R J / l^2 (J = A B for semi-axes A, B), in the direction of
    # the motion. Relative corrections are O(omega_R / omega_Z) = 3e-4 here.
    stiff = ss.SpringParams(m=1.0, l=1.3, g=PAPER.g, k=1e8)
    nf = nf2.normal_form(stiff)
    d_ab_eff = nf.d_AB - nf.k3**2 / (nf.omega_R * nf.sigma)
    rate_per_J = (2.0 * nf.d_AA - d_ab_eff) / (2.0 * nf.omega_R)
    assert rate_per_J == pytest.approx(0.375 * stiff.omega_R / stiff.l**2, rel=2e-3)


# ------------------------------------------------------------------------- the map
def test_map_round_trip_is_exact():
    rng = np.random.default_rng(2)
    z = (rng.normal(size=(50, 3)) + 1j * rng.normal(size=(50, 3))) * 0.02
    back = nf2.from_normal_form(nf2.to_normal_form(z, PAPER), PAPER)
    np.testing.assert_allclose(back, z, rtol=0, atol=1e-16)  # rounding of ~5e-2 m numbers
    pos, vel = nf2.state_from_full(nf2.full_variables(z.real, z.imag, OTHER), OTHER)
    np.testing.assert_allclose(pos, z.real, atol=1e-17)
    np.testing.assert_allclose(vel, z.imag, atol=1e-17)


def test_engine_starts_at_the_given_state():
    tr = nf2.simulate_modulation2(ss.PAPER_STATE, PAPER, duration=10.0)
    np.testing.assert_allclose(tr.pos[0], ss.PAPER_STATE.pos, atol=1e-17)
    np.testing.assert_allclose(tr.vel[0], ss.PAPER_STATE.vel, atol=1e-17)
    assert tr.engine == "modulation2" and tr.envelopes is not None


# ------------------------------------------------------------------------- conservation
@pytest.mark.parametrize("params", (PAPER, OTHER))
def test_conserved_quantities_to_rounding(params):
    # N, J and the normal-form energy K of the integrated envelopes; DOP853 at rtol 1e-13 over
    # ~6 modulation cycles holds them to ~1e-12 relative (the first-order engine's level)
    tr = nf2.simulate_modulation2(ss.PAPER_STATE, params, duration=1000.0)
    cq = nf2.conserved_quantities(tr.envelopes, params)
    for name, v in cq.items():
        assert np.max(np.abs(v - v[0])) <= 3e-12 * abs(v[0]), name


def test_derivatives_are_the_hamiltonian_vector_field():
    # the RHS is (i/omega_R) dK/dconj(A) etc.: check against finite differences of K
    rng = np.random.default_rng(3)
    env = (rng.normal(size=3) + 1j * rng.normal(size=3)) * 0.02
    d = nf2.modulation2_derivatives(env, OTHER)
    h = 1e-7

    def K(e):
        return nf2.conserved_quantities(e, OTHER)["K"]

    # a, b, c have brackets {a, a*} = {b, b*} = 2i/omega_R, {c, c*} = i/omega_R, so
    # a' = (2i/omega_R) dK/da* = (i/omega_R)(dK/dRe a + i dK/dIm a)
    nu = (1.0, 1.0, 0.5)
    for j in range(3):
        e1, e2, e3, e4 = (env.copy() for _ in range(4))
        e1[j] += h
        e2[j] -= h
        e3[j] += 1j * h
        e4[j] -= 1j * h
        dre = (K(e1) - K(e2)) / (2 * h)
        dim = (K(e3) - K(e4)) / (2 * h)
        expect = 1j / OTHER.omega_R * (dre + 1j * dim) * nu[j]
        assert d[j] == pytest.approx(expect, rel=1e-6, abs=1e-12)


# ------------------------------------------------------------------------- symmetries
def test_reflection_reverses_the_precession():
    # y -> -y maps J -> -J and the precession to its negative; the period is unchanged
    st = ss.PAPER_STATE
    mirror = ss.InitialState((st.pos[0], -st.pos[1], st.pos[2]), (st.vel[0], -st.vel[1], st.vel[2]))
    p, q = nf2.second_order_prediction(st, PAPER), nf2.second_order_prediction(mirror, PAPER)
    assert q.J == pytest.approx(-p.J, rel=1e-14)
    assert q.precession_per_cycle_deg == pytest.approx(-p.precession_per_cycle_deg, rel=1e-12)
    assert q.modulation_period_s == pytest.approx(p.modulation_period_s, rel=1e-12)


def test_rotation_invariance():
    # the normal form is axisymmetric: a rotated state has the same reduced solution and the
    # engine's trajectory is the rotated one (to the integrator's tolerance)
    phi = 0.7
    st = ss.PAPER_STATE
    rot = _rotated(st, phi)
    p, q = nf2.second_order_prediction(st, PAPER), nf2.second_order_prediction(rot, PAPER)
    assert q.precession_per_cycle_deg == pytest.approx(p.precession_per_cycle_deg, rel=1e-10)
    assert q.modulation_period_s == pytest.approx(p.modulation_period_s, rel=1e-10)
    t1 = nf2.simulate_modulation2(st, PAPER, duration=200.0)
    t2 = nf2.simulate_modulation2(rot, PAPER, duration=200.0)
    c, s = math.cos(phi), math.sin(phi)
    x = c * t1.x - s * t1.y
    y = s * t1.x + c * t1.y
    np.testing.assert_allclose(t2.x, x, atol=1e-10)  # 1e-8 of the 1e-2 m amplitude
    np.testing.assert_allclose(t2.y, y, atol=1e-10)
    np.testing.assert_allclose(t2.z, t1.z, atol=1e-10)


# ------------------------------------------------------------------------- reduced solution
@pytest.mark.parametrize("params", (PAPER, RES2))
def test_first_order_reduction_is_the_closed_form(params):
    # with the shifts off, the same quadrature is the closed form of section 3 (resonance)
    p1 = nf2.first_order_prediction(ss.PAPER_STATE, params)
    if not params.is_resonant():
        pytest.skip("the closed form assumes resonance")
    sol = ss.theory.closed_form_solution(ss.PAPER_STATE, params)
    assert p1.modulation_period_s == pytest.approx(sol.period_s, rel=1e-11)
    assert math.radians(p1.precession_per_cycle_deg) == pytest.approx(
        sol.precession_per_period, rel=1e-11
    )


@pytest.mark.parametrize(
    "state",
    [
        ss.InitialState((0.0, 0.0, 0.01), (0.0, 0.0, 0.0)),  # pure bounce: unstable equilibrium
        ss.InitialState((0.006, 0.0, 0.0), (0.0, 0.0, 0.0)),  # planar swing: H = J = 0 separatrix
        ss.InitialState((0.006, 0.0, 0.0), (0.0, 0.006 * math.pi, 0.0)),  # circular swing
    ],
)
def test_no_modulation_cycle(state):
    # relative equilibria and separatrices of the first-order theory have no finite
    # modulation period (as the closed form says). For the second order only the pure bounce
    # stays one: the swings started at z = 0 lack the mean stretch of the spring, so in
    # normal-form variables they carry a small C and modulate (slightly) after all
    assert nf2.first_order_prediction(state, PAPER).modulation_period_s == math.inf
    assert ss.theory.closed_form_solution(state, PAPER).precession_per_period == 0.0
    p2 = nf2.second_order_prediction(state, PAPER)
    if state.pos[0] == 0.0:
        assert p2.modulation_period_s == math.inf
    else:
        assert math.isfinite(p2.modulation_period_s)


def test_first_order_limit():
    # as s -> 0 the second-order prediction tends to the first-order one, the difference
    # shrinking like s (the shifts act for a time ~1/s): (P2 - P1)/s is constant to O(s)
    d = []
    dT = []
    for s in (0.1, 0.01, 0.001):
        st = ss.PAPER_STATE.scaled(s)
        p1 = nf2.first_order_prediction(st, PAPER)
        p2 = nf2.second_order_prediction(st, PAPER)
        d.append((p2.precession_per_cycle_deg - p1.precession_per_cycle_deg) / s)
        dT.append((p2.modulation_period_s - p1.modulation_period_s) / p1.modulation_period_s / s)
    assert d[1] == pytest.approx(d[2], rel=2e-3)
    assert d[0] == pytest.approx(d[2], rel=2e-2)
    assert dT[1] == pytest.approx(dT[2], rel=2e-2)
    # the engine approaches the first-order engine in the scaled sense: envelopes / s at
    # times t / s agree to O(s)
    errs = []
    for s in (0.1, 0.05):
        st = ss.PAPER_STATE.scaled(s)
        dur = 150.0 / s
        t2 = nf2.simulate_modulation2(st, PAPER, duration=dur, sample_dt=dur / 100)
        t1 = ss.simulate("modulation", st, PAPER, duration=dur, sample_dt=dur / 100)
        errs.append(np.max(np.abs(t2.envelopes - t1.envelopes)) / s)
    assert errs[1] / errs[0] == pytest.approx(0.5, rel=0.1)


def test_reduced_solution_matches_the_integrated_engine():
    # the quadrature against the engine measured by the project's yardstick: the map leaves
    # the per-cycle change unchanged (it is a function of the reduced state); the conic-fit
    # measurement itself scatters by ~1e-5 deg and 1e-3 s at the paper's state
    p2 = nf2.second_order_prediction(ss.PAPER_STATE, PAPER)
    m = ss.measure_precession(nf2.simulate_modulation2(ss.PAPER_STATE, PAPER, duration=1000.0))
    assert m.precession_per_cycle_deg == pytest.approx(p2.precession_per_cycle_deg, abs=1e-4)
    assert m.modulation_period_s == pytest.approx(p2.modulation_period_s, abs=2e-3)


def test_precession_report_has_both_theories():
    tr = nf2.simulate_modulation2(ss.PAPER_STATE, PAPER, duration=600.0)
    m = ss.measure_precession(tr)
    rep = precession_report(tr, m)
    th = rep["theory"]
    assert th["precession_per_cycle_deg"] == pytest.approx(FIRST_ORDER_STEP_DEG, abs=1e-3)
    assert th["second_order_precession_per_cycle_deg"] == pytest.approx(
        SECOND_ORDER_STEP_DEG, abs=1e-3
    )
    # the reduction without the shifts is the first-order closed form (an independent solution)
    p1 = nf2.first_order_prediction(ss.PAPER_STATE, PAPER)
    assert p1.precession_per_cycle_deg == pytest.approx(th["precession_per_cycle_deg"], abs=1e-9)
    assert p1.modulation_period_s == pytest.approx(th["modulation_period_s"], rel=1e-9)
    for v in rep["conservation"].values():
        assert v == pytest.approx(1.0, abs=3e-12)  # N, J, K of the engine's envelopes
    ell = ss.measure_precession(tr, azimuth="ellipse")  # the normal-form ellipse works too
    assert ell.precession_per_cycle_deg == pytest.approx(m.precession_per_cycle_deg, abs=1e-3)


def test_theory_entries():
    tr = nf2.simulate_modulation2(ss.PAPER_STATE, PAPER, duration=10.0)
    d = theory_prediction(tr)
    assert d["second_order_precession_per_cycle_deg"] == pytest.approx(
        SECOND_ORDER_STEP_DEG, abs=1e-3
    )
    assert d["second_order_modulation_period_s"] == pytest.approx(SECOND_ORDER_PERIOD_S, abs=1e-2)


# ------------------------------------------------------------------------- the rigid body
@pytest.mark.parametrize(
    ("scale", "tol_deg", "tol_s"),
    [(1.0, 0.01, 0.02), (2.0, 0.02, 0.02), (3.0, 0.05, 0.05)],
)
def test_second_order_predicts_the_rigid_body(scale, tol_deg, tol_s):
    # issue 12's targets: within 0.01 deg and 0.02 s at the paper's state (first order: 0.22
    # deg, 0.19 s), 0.02 deg at twice and 0.05 deg at three times the amplitude; measured
    # errors are 4e-4, 1.5e-3, 3.2e-3 deg. Exact engine (symplectic, <1e-10 m from the
    # adaptive reference), ~8 cycles each
    st = ss.PAPER_STATE.scaled(scale)
    p2 = nf2.second_order_prediction(st, PAPER)
    dur = 0.05 * round(8.2 * p2.modulation_period_s / 0.05)
    m = ss.measure_precession(ss.simulate("exact", st, PAPER, duration=dur))
    assert p2.precession_per_cycle_deg == pytest.approx(m.precession_per_cycle_deg, abs=tol_deg)
    assert p2.modulation_period_s == pytest.approx(m.modulation_period_s, abs=tol_s)
    p1 = nf2.first_order_prediction(st, PAPER)
    # an order of magnitude better than the first-order theory
    err1 = abs(p1.precession_per_cycle_deg - m.precession_per_cycle_deg)
    err2 = abs(p2.precession_per_cycle_deg - m.precession_per_cycle_deg)
    assert err2 < 0.1 * err1


def test_detuning_is_kept():
    # the paper's state on a spring detuned by 0.5 % (sigma = 0.031 rad/s, comparable to the
    # coupling rate): first order errs by 0.21 deg and 0.77 s, second order (measured) by
    # 6e-4 deg and 0.008 s; bounds leave room for the yardstick's scatter
    params = ss.SpringParams(m=1.0, l=1.0, g=math.pi**2, k=4.0 * math.pi**2 * 1.005**2)
    p2 = nf2.second_order_prediction(ss.PAPER_STATE, params)
    dur = 0.05 * round(8.2 * p2.modulation_period_s / 0.05)
    m = ss.measure_precession(ss.simulate("exact", ss.PAPER_STATE, params, duration=dur))
    assert p2.precession_per_cycle_deg == pytest.approx(m.precession_per_cycle_deg, abs=0.005)
    assert p2.modulation_period_s == pytest.approx(m.modulation_period_s, abs=0.03)


@pytest.mark.slow
def test_second_order_predicts_mujoco():
    # the MuJoCo model at the paper's state (29.7444 deg, 167.007 s), 1000 s (~5 s of MuJoCo)
    m = ss.measure_precession(ss.simulate("mujoco", ss.PAPER_STATE, PAPER, duration=1000.0))
    p2 = nf2.second_order_prediction(ss.PAPER_STATE, PAPER)
    assert p2.precession_per_cycle_deg == pytest.approx(m.precession_per_cycle_deg, abs=0.01)
    assert p2.modulation_period_s == pytest.approx(m.modulation_period_s, abs=0.02)


def test_error_scales_like_s_squared():
    # the log-log slope of |second order - exact| over s = 1..4 (paper's state) is ~2
    # (measured 1.9-2.0), the first-order error's ~1
    s_list = (1.0, 2.0, 4.0)
    e1, e2 = [], []
    for s in s_list:
        st = ss.PAPER_STATE.scaled(s)
        p1 = nf2.first_order_prediction(st, PAPER)
        p2 = nf2.second_order_prediction(st, PAPER)
        dur = 0.05 * round(8.2 * p2.modulation_period_s / 0.05)
        m = ss.measure_precession(ss.simulate("exact", st, PAPER, duration=dur))
        e1.append(abs(p1.precession_per_cycle_deg - m.precession_per_cycle_deg))
        e2.append(abs(p2.precession_per_cycle_deg - m.precession_per_cycle_deg))
    k1 = np.polyfit(np.log(s_list), np.log(e1), 1)[0]
    k2 = np.polyfit(np.log(s_list), np.log(e2), 1)[0]
    assert k1 == pytest.approx(1.0, abs=0.1)
    assert k2 == pytest.approx(2.0, abs=0.25)


@pytest.mark.slow
def test_generated_coefficients_are_up_to_date():
    # the committed module is what the sympy derivation writes (28 s of CPU, sympy: slow)
    from swingspring_mj.theory import _derive_normal_form2 as der

    assert der.main(["--check"]) == 0
