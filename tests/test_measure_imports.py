"""Measuring a trajectory imports no ``scipy.integrate`` or ``scipy.ndimage`` (issue 24.5): the
conic fit's running maximum and median and the envelope's cumulative trapezoid are numpy
functions that give scipy's values to the bit (the engines that integrate ODEs use scipy's own
``solve_ivp``)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest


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
