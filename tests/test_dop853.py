"""The project's DOP853 (``core/_dop853.py``) is scipy's ``solve_ivp(method="DOP853")`` on a
time grid to the bit, so the engines that use it (modulation, modulation2, the adaptive exact
and cubic runs) give the numbers they gave with scipy, without importing ``scipy.integrate``
(issue 24.5)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from swingspring_mj import PAPER_PARAMS, PAPER_STATE, InitialState, SpringParams
from swingspring_mj.core._dop853 import TOO_SMALL_STEP, dop853
from swingspring_mj.core._errors import RunFailed
from swingspring_mj.core._ode import integrate


def _scipy(fun, y0, t, **kw):
    sol = solve_ivp(fun, (float(t[0]), float(t[-1])), y0, method="DOP853", t_eval=t, **kw)
    return sol.status, sol.message, sol.y


def _same(fun, y0, t, **kw) -> np.ndarray:
    status, message, y = dop853(fun, y0, t, **kw)
    s_status, s_message, s_y = _scipy(fun, y0, t, **kw)
    assert status == s_status == 0, (message, s_message)
    assert y.shape == s_y.shape
    assert y.tobytes() == s_y.tobytes()  # bit for bit, not close
    return y


def _oscillator(omega: float, damping: float):
    def rhs(_t, y):
        return np.array([y[1], -(omega**2) * y[0] - damping * y[1] + 0.1 * np.sin(y[0]) ** 3])

    return rhs


@pytest.mark.parametrize("seed", range(6))
def test_random_problems_give_scipys_bits(seed):
    rng = np.random.default_rng(seed)
    omega, damping = rng.uniform(0.5, 5.0), rng.uniform(0.0, 0.3)
    y0 = rng.normal(size=2)
    t = np.linspace(0.0, rng.uniform(5.0, 60.0), int(rng.integers(2, 400)))
    rtol = 10.0 ** rng.uniform(-13, -4)
    kw = {"rtol": rtol, "atol": rtol * 1e-3}
    if seed % 2:
        kw["max_step"] = rng.uniform(0.05, 1.0)
    _same(_oscillator(omega, damping), y0, t, **kw)


def test_the_modulation_equations_give_scipys_bits():
    from swingspring_mj.core._envelopes import envelopes_from_state
    from swingspring_mj.theory._modulation import MODULATION_ATOL, MODULATION_RTOL, _rhs

    for tuning in (0.98, 1.0, 1.013):
        params = SpringParams.with_tuning(tuning)
        env0 = envelopes_from_state(PAPER_STATE.pos, PAPER_STATE.vel, params.omega_R)
        y0 = np.column_stack([env0.real, env0.imag]).ravel()
        t = np.arange(0.0, 300.0 + 1e-9, 0.05)
        _same(_rhs(params), y0, t, rtol=MODULATION_RTOL, atol=MODULATION_ATOL)


def test_a_failed_step_fails_as_scipys():
    def blows_up(_t, y):
        return np.array([y[0] ** 2])

    t = np.linspace(0.0, 2.0, 11)
    status, message, y = dop853(blows_up, np.array([1.0]), t, rtol=1e-8, atol=1e-10)
    s_status, s_message, s_y = _scipy(blows_up, np.array([1.0]), t, rtol=1e-8, atol=1e-10)
    assert (status, message) == (s_status, s_message) == (-1, TOO_SMALL_STEP)
    assert y.tobytes() == s_y.tobytes()
    with pytest.raises(RunFailed, match="less than spacing"):
        integrate(blows_up, np.array([1.0]), t, rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize(
    ("engine", "options"),
    [("modulation", {}), ("modulation2", {}), ("exact", {"rtol": 1e-10, "atol": 1e-13})],
)
def test_engines_keep_their_numbers(monkeypatch, engine, options):
    """Whole engine runs: the arrays scipy's solver gives in their place."""
    from swingspring_mj import simulate

    state = InitialState.from_array([0.01, 0.002, 0.015, 0.0, 0.004, -0.001])
    kw = {"duration": 120.0, "sample_dt": 0.05, **options}
    ours = simulate(engine, state, PAPER_PARAMS, **kw)
    calls = []

    def dop853_of_scipy(fun, y0, t_eval, *, rtol, atol, max_step=np.inf):
        calls.append(1)
        return _scipy(fun, y0, t_eval, rtol=rtol, atol=atol, max_step=max_step)

    monkeypatch.setattr("swingspring_mj.core._dop853.dop853", dop853_of_scipy)
    theirs = simulate(engine, state, PAPER_PARAMS, **kw)
    assert calls  # scipy integrated the second run
    assert ours.pos.tobytes() == theirs.pos.tobytes()
    assert ours.vel.tobytes() == theirs.vel.tobytes()


def test_a_modulation_run_imports_no_scipy_integrate():
    code = (
        "import sys; from swingspring_mj import simulate; simulate('modulation', duration=50.0); "
        "print('scipy.integrate' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


@pytest.mark.parametrize("seed", range(4))
def test_the_measurements_numpy_filters_are_scipys(seed):
    """The running maximum and median of the conic fit and the cumulative trapezoid of the
    envelope: scipy's values to the bit (ties, windows longer than the series included)."""
    from scipy.integrate import cumulative_trapezoid
    from scipy.ndimage import maximum_filter1d, median_filter

    from swingspring_mj.measure._conic import _running_max, _running_median
    from swingspring_mj.measure._precession import _cumulative_trapezoid

    rng = np.random.default_rng(seed)
    for n in (2, 3, 7, 50, 1001, 20000):
        a = rng.normal(size=n)
        a[rng.integers(0, n, n // 3)] = 0.5  # ties
        for size in (3, 7, 41, 2001):
            assert (
                _running_max(a, size).tobytes()
                == maximum_filter1d(a, size, mode="nearest").tobytes()
            )
            assert (
                _running_median(a, size).tobytes()
                == median_filter(a, size, mode="nearest").tobytes()
            )
        t = np.cumsum(rng.uniform(0.01, 0.1, size=n))
        assert (
            _cumulative_trapezoid(a, t).tobytes()
            == cumulative_trapezoid(a, t, initial=0.0).tobytes()
        )


def test_a_measurement_imports_no_scipy():
    code = (
        "import sys; from swingspring_mj import simulate; from swingspring_mj.measure._measure "
        "import measure_precession; measure_precession(simulate('mujoco', duration=400.0)); "
        "heavy = ('scipy.integrate', 'scipy.ndimage'); "
        "print(sorted(m for m in sys.modules if m.startswith(heavy)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
