"""Shared fixtures: the paper's case and a generic state with all six components non-zero."""

from __future__ import annotations

import numpy as np
import pytest

from swingspring_mj import PAPER_PARAMS, PAPER_STATE, InitialState

# All six components non-zero, amplitudes like the paper's (~1 cm), no special symmetry.
GENERIC_STATE = InitialState((0.004, -0.003, 0.01), (0.002, 0.004, -0.003))


@pytest.fixture(scope="session")
def paper_params():
    return PAPER_PARAMS


@pytest.fixture(scope="session")
def paper_state():
    return PAPER_STATE


@pytest.fixture(scope="session")
def generic_state():
    return GENERIC_STATE


def zero_crossing_frequency(t: np.ndarray, u: np.ndarray) -> float:
    """Angular frequency of an oscillation from its upward zero crossings (linear interpolation)."""
    i = np.nonzero((u[:-1] < 0) & (u[1:] >= 0))[0]
    tc = t[i] - u[i] * (t[i + 1] - t[i]) / (u[i + 1] - u[i])
    periods = np.diff(tc)
    return float(2 * np.pi / periods.mean())
