"""The closed form's elliptic integrals with ``math`` only (``theory/_carlson.py``) against
mpmath (the truth, 30 digits) and ``scipy.special`` (the implementation they replace on the
formula path), over the parameters the closed form passes them."""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest
import scipy.special as sp

from swingspring_mj.theory._carlson import ellipk_m1, rc, rf, rj
from swingspring_mj.theory._jacobi import ellipk_accurate, elliptic_F

RTOL = 2e-15  # a few ulps: what the duplication algorithm gives
rng = np.random.default_rng(24)


def _rel(value: float, ref) -> float:
    return abs(float((mp.mpf(value) - ref) / ref))


@pytest.fixture(autouse=True)
def _digits():
    with mp.workdps(30):
        yield


def test_K_from_the_AGM():
    # m1 = 1 - m from the circular limit (m1 = 1) down to the homoclinic one (m1 -> 0)
    m1s = np.concatenate([10.0 ** rng.uniform(-15, 0, 300), rng.uniform(0, 1, 100), [1.0]])
    for m1 in m1s:
        assert _rel(ellipk_m1(m1), mp.ellipk(1 - mp.mpf(m1))) < RTOL, m1
        assert abs(ellipk_m1(m1) - sp.ellipkm1(m1)) < RTOL * sp.ellipkm1(m1), m1
    # from m where m is the accurate one, as the branches pass it
    for m in rng.uniform(0, 0.5, 100):
        assert abs(ellipk_accurate(m, 1.0 - m) - sp.ellipk(m)) < RTOL * sp.ellipk(m), m
    assert ellipk_accurate(1.0, 0.0) == math.inf


def test_RF_and_F():
    for _ in range(300):
        x, y, z = 10.0 ** rng.uniform(-12, 1, 3)
        x = 0.0 if rng.random() < 0.3 else x
        assert _rel(rf(x, y, z), mp.elliprf(x, y, z)) < RTOL, (x, y, z)
        assert abs(rf(x, y, z) - sp.elliprf(x, y, z)) < RTOL * sp.elliprf(x, y, z), (x, y, z)
    # F(phi | m) near phi = pi/2, m = 1: K - F small, no loss
    for s2, m1 in [(0.3, 0.5), (1.0 - 1e-12, 1e-13), (1e-20, 0.9)]:
        ref = mp.ellipf(mp.asin(mp.sqrt(s2)), 1 - mp.mpf(m1))
        assert _rel(elliptic_F(s2, 1.0 - s2, m1), ref) < RTOL
    assert elliptic_F(0.0, 1.0, 0.5) == 0.0


def test_RC_both_sides_and_far_apart():
    for x, y in [(1.0, 1e-20), (1.0, 0.5), (1.0, 1.0 + 1e-7), (1e-3, 5.0), (2.0, 2.0), (0.0, 3.0)]:
        assert _rel(rc(x, y), mp.elliprc(x, y)) < RTOL, (x, y)


def test_RJ_general_and_the_complete_Pi():
    for _ in range(400):
        x, y, z, p = 10.0 ** rng.uniform(-12, 1, 4)
        x = 0.0 if rng.random() < 0.3 else x
        assert _rel(rj(x, y, z, p), mp.elliprj(x, y, z, p)) < RTOL, (x, y, z, p)
    # 2 Pi(n | m) = 2K + (2n/3) R_J(0, m1, 1, r), r = 1 - n down to near-circular swings
    worse = 0
    for _ in range(300):
        m1, r = 10.0 ** rng.uniform(-14, 0, 2)
        ref = mp.elliprj(0, m1, 1, r)
        ours, theirs = rj(0.0, m1, 1.0, r), sp.elliprj(0.0, m1, 1.0, r)
        assert _rel(ours, ref) < RTOL, (m1, r)
        # scipy within RTOL of ours, or farther from the truth than ours: its elliprj errs by
        # up to ~4e-14 relative for small p (or small m1)
        assert abs(ours - theirs) <= float(ref) * (RTOL + _rel(theirs, ref)), (m1, r)
        worse += _rel(theirs, ref) > RTOL
    assert worse < 0.2 * 300  # mostly the two agree to a few ulps


def test_closed_form_theta_near_a_circular_swing():
    # |A|^2 passes within 1e-25 m^2 of zero: the step and Theta(t) come from R_J at p ~ 1e-19,
    # where scipy's elliprj erred by 4e-7 rad in Theta; within 1e-12 rad of mpmath's integrals
    from swingspring_mj.theory._closed_form import ClosedFormSolution

    env0 = 0.01 * np.array([1.0, 1j * (1 - 1e-10), 0.1 + 0.1j])
    theta = float(ClosedFormSolution(env0, 3 * math.pi / 4).theta_lynch(np.array([37.0]))[0])
    assert abs(theta - -0.3926987859985724) < 1e-12
