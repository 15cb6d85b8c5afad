"""The fast symplectic path for the exact and cubic engines: accuracy, order, invariants, backends.

References are Hairer's DOP853 (Fortran, via ``scipy.integrate.ode``) at rtol 1e-13, atol 1e-16 on
``exact_rhs`` / ``cubic_rhs``: the same method and tolerances as ``solve_ivp(method="DOP853")``
(which agrees with it to 4.5e-13 m over 1000 s, checked by the ``slow`` test below) at an eighth
of the cost, ~2 s per 1000 s run. Its own error, measured against rtol 1e-14, is ~5e-13 m.
"""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest
from conftest import GENERIC_STATE
from scipy.integrate import ode, solve_ivp

from swingspring_mj import PAPER_PARAMS, PAPER_STATE, SpringParams, SwingSpringError
from swingspring_mj.core import _fast as fast
from swingspring_mj.core._cubic import cubic_rhs
from swingspring_mj.core._exact import exact_rhs

DURATION = 1000.0
SAMPLE_DT = 0.05
RHS = {"exact": exact_rhs, "cubic": cubic_rhs}
STATES = {"paper": PAPER_STATE.as_array(), "generic": GENERIC_STATE.as_array()}


def dop853_reference(system: str, y0: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Fortran DOP853 at rtol 1e-13, atol 1e-16, sampled at ``t``; shape (len(t), 6)."""
    solver = ode(RHS[system](PAPER_PARAMS)).set_integrator(
        "dop853", rtol=1e-13, atol=1e-16, nsteps=10**9
    )
    solver.set_initial_value(y0, t[0])
    out = np.empty((t.size, 6))
    out[0] = y0
    for k in range(1, t.size):
        out[k] = solver.integrate(t[k])
        assert solver.successful()
    return out


@pytest.fixture(scope="module")
def references():
    t = np.arange(round(DURATION / SAMPLE_DT) + 1) * SAMPLE_DT
    refs = {}

    def get(system: str, case: str) -> np.ndarray:
        if (system, case) not in refs:
            refs[system, case] = dop853_reference(system, STATES[case], t)
        return refs[system, case]

    return get


def pos_errors(y: np.ndarray, ref: np.ndarray) -> tuple[float, float]:
    """Final and maximum position error, m."""
    d = np.abs(y[:, :3] - ref[:, :3])
    return float(d[-1].max()), float(d.max())


# ----------------------------------------------------------------------------- accuracy
@pytest.mark.parametrize("system", ["exact", "cubic"])
@pytest.mark.parametrize("case", ["paper", "generic"])
def test_default_step_within_1e9_m_over_1000_s(system, case, references):
    y = fast.integrate_separable(
        system, PAPER_PARAMS, STATES[case], duration=DURATION, sample_dt=SAMPLE_DT
    )
    ref = references(system, case)
    assert y.shape == ref.shape
    final, worst = pos_errors(y, ref)
    # The bound. Measured (default step 0.025 s): final/max 5.6e-11/7.1e-11 m (exact,
    # paper), 3.8e-11/5.9e-11 (exact, generic), 6.6e-11/7.1e-11 (cubic, paper),
    # 4.6e-11/5.9e-11 (cubic, generic): phase error of the 6th-order splitting, ~14x margin.
    assert final <= 1e-9
    assert worst <= 1e-9


def test_default_step_divides_sample_interval():
    assert fast.default_step(PAPER_PARAMS) == pytest.approx(0.025, rel=1e-15)
    for sample_dt in (0.01, 0.04, 0.05, 0.1, 0.3, 1.0):
        h = fast.default_step(PAPER_PARAMS, sample_dt)
        n = sample_dt / h
        assert abs(n - round(n)) < 1e-9
        # never above the scheme's target T_Z / 32, and at most one sub-step finer than it
        assert h <= PAPER_PARAMS.period_Z / 32 * (1 + 1e-12)
        assert sample_dt / h < sample_dt / (PAPER_PARAMS.period_Z / 32) + 1
    # the default scales with the vertical period: a 4x stiffer spring halves it
    stiff = SpringParams(k=16 * np.pi**2)
    assert fast.default_step(stiff, 1.0) == pytest.approx(fast.default_step(PAPER_PARAMS, 1.0) / 2)


@pytest.mark.slow
def test_against_solve_ivp_reference_over_1000_s():
    # the reference exactly: solve_ivp DOP853 rtol 1e-13, atol 1e-16 (~16 s)
    t = np.arange(round(DURATION / SAMPLE_DT) + 1) * SAMPLE_DT
    sol = solve_ivp(
        exact_rhs(PAPER_PARAMS),
        (0.0, t[-1]),
        STATES["paper"],
        method="DOP853",
        t_eval=t,
        rtol=1e-13,
        atol=1e-16,
    )
    y = fast.integrate_separable("exact", PAPER_PARAMS, STATES["paper"], duration=DURATION)
    final, worst = pos_errors(y, sol.y.T)
    # measured 5.6e-11 / 7.1e-11 m, as against the Fortran reference
    assert final <= 1e-9
    assert worst <= 1e-9
    # the two references agree to 4.5e-13 m (measured); 5e-12 allows for platform differences
    fortran = dop853_reference("exact", STATES["paper"], t)
    assert np.abs(fortran[:, :3] - sol.y.T[:, :3]).max() < 5e-12


@pytest.mark.parametrize("system", ["exact", "cubic"])
@pytest.mark.parametrize(
    ("scheme", "steps"),
    [
        # h = 1/n s so the 1 s samples fall on steps; the errors (4.5e-9 .. 7e-11 m for the 6th
        # order, 7e-9 .. 2.7e-11 m for the 8th) stay 50x above the reference's ~5e-13 m
        ("blanes-moan-6", [1 / 20, 1 / 24, 1 / 30, 1 / 40]),
        ("kahan-li-8", [1 / 20, 1 / 24, 1 / 30, 1 / 40]),
        ("leapfrog", [1 / 2000, 1 / 2400, 1 / 3000, 1 / 4000]),
    ],
)
def test_convergence_order(system, scheme, steps, references):
    ref = references(system, "paper")[:: round(1.0 / SAMPLE_DT)]  # every 1 s
    errs = []
    for h in steps:
        y = fast.integrate_separable(
            system,
            PAPER_PARAMS,
            STATES["paper"],
            duration=DURATION,
            sample_dt=1.0,
            step=h,
            scheme=scheme,
        )
        errs.append(pos_errors(y, ref)[1])
    slope = np.polyfit(np.log(steps), np.log(errs), 1)[0]
    order = fast.SCHEMES[scheme].order
    # measured slopes 6.01 (blanes-moan-6), 7.98-7.99 (kahan-li-8), 2.00 (leapfrog)
    assert order - 0.5 < slope < order + 0.5, (slope, errs)


@pytest.mark.parametrize("system", ["exact", "cubic"])
@pytest.mark.parametrize("scheme", ["blanes-moan-6", "kahan-li-8"])
def test_pure_vertical_bounce_is_harmonic(system, scheme):
    # With x = y = 0 both systems reduce exactly to z'' = -omega_Z^2 z (exact: the spring along
    # the vertical gives omega_Z^2 (l - z - l0) - g = -omega_Z^2 z), an analytic reference.
    w = PAPER_PARAMS.omega_Z
    z0, vz0 = 0.012, 0.01
    y = fast.integrate_separable(
        system, PAPER_PARAMS, [0, 0, z0, 0, 0, vz0], duration=DURATION, scheme=scheme
    )
    t = np.arange(y.shape[0]) * SAMPLE_DT
    z = z0 * np.cos(w * t) + vz0 / w * np.sin(w * t)
    # measured 9.1e-11 m (blanes-moan-6) and 3.5e-11 m (kahan-li-8): the splitting's phase
    # error on a linear oscillator, ~ (omega h)^p omega t times the amplitude
    assert np.abs(y[:, 2] - z).max() < 3e-10
    # no force ever acts horizontally: x and y stay exactly zero
    assert np.all(y[:, [0, 1, 3, 4]] == 0.0)


# ----------------------------------------------------------------------------- invariants
@pytest.mark.parametrize("system", ["exact", "cubic"])
@pytest.mark.parametrize("case", ["paper", "generic"])
def test_energy_bounded_without_drift_over_1e4_s(system, case):
    y = fast.integrate_separable(system, PAPER_PARAMS, STATES[case], duration=1e4)
    e = fast.separable_energy(system, PAPER_PARAMS, y)
    rel = np.abs(e - e[0]) / e[0]
    window = round(2000.0 / SAMPLE_DT)
    first, last = rel[:window].max(), rel[-window:].max()
    # Symplectic: the energy error oscillates with a bounded amplitude (measured 4.0e-12
    # relative in every case) instead of growing. A secular drift would make the last 2000 s
    # window's maximum ~5x the first's (linear growth from 2000 s to 10000 s); measured ratios
    # 0.98-1.03, so a factor 1.5 separates the two.
    assert last < 1.5 * first, (first, last)
    assert rel.max() < 2e-11


@pytest.mark.parametrize("system", ["exact", "cubic"])
def test_angular_momentum_conserved_to_round_off(system):
    # Both potentials are axisymmetric, so every kick is parallel to (x, y) in the horizontal
    # and every drift is along v: each sub-step conserves x vy - y vx exactly in real arithmetic.
    # Check with the leapfrog at the coarsest allowed step, whose energy error is 2% (the
    # splitting is far from the exact flow), and with the default scheme.
    for scheme, step in (("leapfrog", 0.05), ("blanes-moan-6", None)):
        y = fast.integrate_separable(
            system, PAPER_PARAMS, STATES["generic"], duration=1e4, scheme=scheme, step=step
        )
        lz = y[:, 0] * y[:, 4] - y[:, 1] * y[:, 3]
        # measured 3.6e-13 (leapfrog, 2e5 steps) and 1.1e-12 relative (4.4e6 sub-steps): a
        # random walk of rounding, ~sqrt(sub-steps) eps; a truncation error would be ~1e-2
        assert np.abs(lz - lz[0]).max() < 1e-11 * abs(lz[0])
    e = fast.separable_energy(system, PAPER_PARAMS, y)
    assert np.abs(e - e[0]).max() > 0.0  # the energy, by contrast, is not exact


# ----------------------------------------------------------------------------- backends
def batch_states() -> np.ndarray:
    rng = np.random.default_rng(7)
    base = np.array([STATES["paper"], STATES["generic"]])
    extra = base[rng.integers(0, 2, 6)] * rng.uniform(0.3, 1.5, (6, 6))
    return np.vstack([base, extra])


@pytest.mark.parametrize("system", ["exact", "cubic"])
def test_batch_equals_single_state_bitwise(system):
    states = batch_states()
    batch = fast.integrate_separable(system, PAPER_PARAMS, states, duration=200.0)
    assert batch.shape == (states.shape[0], 4001, 6)
    for j, s in enumerate(states):
        single = fast.integrate_separable(system, PAPER_PARAMS, s, duration=200.0)
        # same compiled kernel, same operations, no fast-math: identical bits
        np.testing.assert_array_equal(batch[j], single)
    # a (1, 6) batch keeps its batch axis
    assert fast.integrate_separable(system, PAPER_PARAMS, states[:1], duration=1.0).shape == (
        1,
        21,
        6,
    )


@pytest.mark.parametrize("system", ["exact", "cubic"])
def test_numpy_fallback_agrees_with_numba(system, monkeypatch):
    if not fast.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    states = batch_states()[:3]
    compiled = fast.integrate_separable(system, PAPER_PARAMS, states, duration=100.0)
    scalar = fast.integrate_separable(system, PAPER_PARAMS, states, duration=100.0, backend="numpy")
    monkeypatch.setattr(fast, "_SCALAR_MAX_BATCH", 1)  # force the vectorised variant
    vector = fast.integrate_separable(system, PAPER_PARAMS, states, duration=100.0, backend="numpy")
    # the same IEEE operations in the same order (numba without fast-math does not contract
    # to FMA): measured bitwise equal; 1e-13 m allows a platform whose libm sqrt differs
    np.testing.assert_allclose(scalar, compiled, rtol=0, atol=1e-13)
    np.testing.assert_allclose(vector, compiled, rtol=0, atol=1e-13)


def test_forced_fallback_warns_once():
    previous = fast.use_numpy_fallback(True)
    try:
        assert fast.active_backend() == "numpy"
        fast._warned = False
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            a = fast.integrate_separable("cubic", PAPER_PARAMS, STATES["paper"], duration=5.0)
            fast.integrate_separable("cubic", PAPER_PARAMS, STATES["paper"], duration=5.0)
        slow = [w for w in caught if issubclass(w.category, fast.SlowPathWarning)]
        assert len(slow) == 1
        assert "numba" in str(slow[0].message)
    finally:
        fast.use_numpy_fallback(previous)
    b = fast.integrate_separable("cubic", PAPER_PARAMS, STATES["paper"], duration=5.0)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-13)


def test_works_without_numba():
    # A fresh interpreter in which `import numba` fails, as where it is not installed.
    code = (
        "import sys, warnings; sys.modules['numba'] = None\n"
        "from swingspring_mj import PAPER_PARAMS, SwingSpringError\n"
        "from swingspring_mj.core import _fast as f\n"
        "assert not f.HAVE_NUMBA and f.active_backend() == 'numpy'\n"
        "with warnings.catch_warnings(record=True) as w:\n"
        "    warnings.simplefilter('always')\n"
        "    y = f.integrate_separable('exact', PAPER_PARAMS, [0.006, 0, 0.012, 0, 0.00489, 0],"
        " duration=20.0)\n"
        "assert any(issubclass(x.category, f.SlowPathWarning) for x in w)\n"
        "try:\n"
        "    f.integrate_separable('exact', PAPER_PARAMS, [0, 0, 0, 0, 0, 0], duration=1.0,"
        " backend='numba')\n"
        "except SwingSpringError as e:\n"
        "    assert 'numba' in str(e)\n"
        "else:\n"
        "    raise AssertionError('no error')\n"
        "print(repr(y[-1].tolist()))\n"
    )
    res = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False
    )
    assert res.returncode == 0, res.stderr
    last = np.array(eval(res.stdout.strip().splitlines()[-1]))
    y = fast.integrate_separable("exact", PAPER_PARAMS, STATES["paper"], duration=20.0)
    # same operations as the compiled kernel: measured bitwise equal
    np.testing.assert_allclose(last, y[-1], rtol=0, atol=1e-13)


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"system": "mujoco"}, "system = 'mujoco'"),
        ({"system": ["exact"]}, "is not known"),
        ({"params": {"m": 1.0}}, "SpringParams"),
        ({"states": np.zeros(5)}, r"shape \(5,\)"),
        ({"states": np.zeros((3, 7))}, r"shape \(3, 7\)"),
        ({"states": np.zeros((0, 6))}, r"shape \(0, 6\)"),
        ({"states": [0, 0, np.nan, 0, 0, 0]}, "not finite"),
        ({"states": "abc"}, "numbers"),
        ({"states": [0, 0, 1.0, 0, 0, 0]}, "pivot"),
        ({"duration": -1.0}, "duration"),
        ({"duration": 0.01}, "longer than the duration"),
        ({"sample_dt": 0.0}, "sample_dt"),
        ({"step": 0.03}, "does not divide"),
        ({"step": 0.1, "sample_dt": 0.1}, "too coarse"),
        ({"step": -0.01}, "positive"),
        ({"step": "x"}, "not a number"),
        ({"scheme": "rk4"}, "scheme = 'rk4'"),
        ({"backend": "cuda"}, "backend = 'cuda'"),
    ],
)
def test_bad_input_errors(kwargs, match):
    args = {
        "system": "exact",
        "params": PAPER_PARAMS,
        "states": STATES["paper"],
        "duration": 1.0,
        "sample_dt": SAMPLE_DT,
    }
    args.update(kwargs)
    system, params, states = args.pop("system"), args.pop("params"), args.pop("states")
    with pytest.raises(SwingSpringError, match=match):
        fast.integrate_separable(system, params, states, **args)


def test_default_step_bad_input():
    with pytest.raises(SwingSpringError, match="sample_dt = -1"):
        fast.default_step(PAPER_PARAMS, -1.0)
    with pytest.raises(SwingSpringError, match="scheme = 'rk4'"):
        fast.default_step(PAPER_PARAMS, 0.05, "rk4")


def test_cubic_allows_any_height_and_reports_divergence():
    # the cubic equations have no pivot; a large state escapes over the cubic potential's
    # saddle (lam z > omega_R^2 makes x unstable) and overflows, which is reported
    fast.integrate_separable("cubic", PAPER_PARAMS, [0, 0, 1.5, 0, 0, 0], duration=1.0)
    with pytest.raises(SwingSpringError, match="diverged"):
        fast.integrate_separable("cubic", PAPER_PARAMS, [0.1, 0, 2.0, 0, 0, 0], duration=200.0)


# ----------------------------------------------------------------------------- time reversal
@pytest.mark.parametrize(
    "scheme, dt",
    [("blanes-moan-6", None), ("kahan-li-8", None), ("leapfrog", 0.01)],
    ids=["default", "kahan-li-8", "coarse-leapfrog"],
)
@pytest.mark.parametrize("state", [PAPER_STATE, GENERIC_STATE], ids=["paper", "generic"])
def test_exact_engine_runs_back_to_its_initial_state(scheme, dt, state):
    """Forward 1000 s, reverse the velocity, 1000 s again: back at the start, reversed.

    A palindromic splitting of ``H = |v|^2 / 2 + V(q)`` is time-reversible: with ``R`` the
    velocity flip, ``R Phi_h R = Phi_h^-1`` holds exactly in exact arithmetic, at any step (the
    coarse leapfrog, cm away from the true motion, is as reversible as the 6th-order default).
    What remains is rounding. Its bound: every one of the ``2 n m`` drifts (``m`` per step,
    ``n`` steps each way) rounds each coordinate by at most ``eps / 2 * max|q|``, and each kick
    its velocity by ``eps / 2 * max|v|``; summed with no cancellation and no dynamical growth
    (the motion is near-integrable), that is ``2 n m eps / 2 * max|q|`` (2.3e-12 m for the
    default at the paper's state). Measured: 1.5e-15 m and 6e-15 m/s, the random walk of those
    roundings (their square root sum); a scheme that is not symmetric misses by its truncation
    error instead (DOP853 at rtol 1e-12: 1.3e-12 m and 2.4e-11 m/s).
    """
    import swingspring_mj as ss
    from swingspring_mj import InitialState

    run = {"duration": DURATION, "sample_dt": SAMPLE_DT, "scheme": scheme, "dt": dt}
    forward = ss.simulate("exact", state, PAPER_PARAMS, **run)
    turned = InitialState(tuple(forward.pos[-1]), tuple(-forward.vel[-1]))
    back = ss.simulate("exact", turned, PAPER_PARAMS, **run)

    n = round(DURATION / forward.settings["step"])
    m = len(fast.SCHEMES[scheme].drift)
    eps = np.finfo(float).eps
    q_tol = 2 * n * m * eps / 2 * np.abs(forward.pos).max()
    v_tol = 2 * n * (m + 1) * eps / 2 * np.abs(forward.vel).max()
    assert np.abs(back.pos[-1] - state.pos).max() < q_tol
    assert np.abs(back.vel[-1] + np.asarray(state.vel)).max() < v_tol
    # and the whole way back retraces the way out, sample by sample
    assert np.abs(back.pos[::-1] - forward.pos).max() < q_tol
    assert np.abs(back.vel[::-1] + forward.vel).max() < v_tol
