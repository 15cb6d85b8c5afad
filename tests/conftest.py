"""Shared fixtures: the paper's case and a generic state with all six components non-zero."""

from __future__ import annotations

import signal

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


def default_sigint() -> None:
    """``preexec_fn`` of a child that a test interrupts: SIGINT at its default and unblocked.

    A child inherits its parent's signal disposition and mask, and Python keeps an inherited
    ``SIG_IGN`` for SIGINT (no KeyboardInterrupt). A CI run once saw three such children exit 0
    after SIGINT; whatever in the test process held SIGINT then, the child under test must not
    inherit it.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def sigint_state() -> str:
    """This process's SIGINT handler and whether it is blocked (for a failure message)."""
    blocked = signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, [])
    return f"parent SIGINT handler {signal.getsignal(signal.SIGINT)!r}, blocked {blocked}"


@pytest.fixture(scope="session")
def gl():
    """The MUJOCO_GL backend, or skip: rendering needs EGL or OSMesa (the movie tests)."""
    from swingspring_mj import SwingSpringError
    from swingspring_mj.analysis.movies import render as _render

    try:
        return _render.ensure_rendering()
    except SwingSpringError as err:
        pytest.skip(str(err))
