"""The physics away from the paper's spring: other lengths, gravities and masses.

The motion of the point mass depends on ``omega_R``, ``omega_Z`` and ``l`` only, and the
paper's state scaled by ``l`` (positions) and ``l omega_R / pi`` (velocities) is the paper's
motion in units of ``l`` and ``1 / omega_R``: the steps (degrees) must be the paper's and every
time must be the paper's times ``pi / omega_R``. A default that is fixed in seconds or metres
where it should follow the spring breaks that.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from swingspring_mj import PAPER_PARAMS, PAPER_STATE, InitialState, SpringParams, simulate
from swingspring_mj.core._sampling import DEFAULT_DT, default_time_step
from swingspring_mj.theory._prediction import theory_entries

# a 10 cm lab spring with a 50 g bob, a 3 m spring on the Moon, a 1 cm spring (m, l, g)
SPRINGS = {"lab": (0.05, 0.1, 9.81), "moon": (2.0, 3.0, 1.62), "tiny": (1.0, 0.01, 9.81)}


def scaled(m: float, l: float, g: float) -> tuple[SpringParams, InitialState, float]:
    """The resonant spring, the paper's state scaled to it and the time scale ``pi / omega_R``."""
    params = SpringParams.with_tuning(1.0, m=m, l=l, g=g)
    scale_t = math.pi / params.omega_R
    pos = np.array(PAPER_STATE.pos) * l
    vel = np.array(PAPER_STATE.vel) * l / scale_t
    return params, InitialState(tuple(pos), tuple(vel)), scale_t


@pytest.mark.parametrize("name", list(SPRINGS))
def test_the_theory_scales_with_the_spring(name: str) -> None:
    """First and second order, their error estimates: steps equal, times in proportion
    (measured to 1e-12 relative, the estimates from finite differences to 1e-7)."""
    paper = theory_entries(PAPER_STATE, PAPER_PARAMS)
    params, state, scale_t = scaled(*SPRINGS[name])
    other = theory_entries(state, params)
    for key in ("precession_per_cycle_deg", "second_order_precession_per_cycle_deg"):
        assert other[key] == pytest.approx(paper[key], rel=1e-10), key
    for key in ("modulation_period_s", "second_order_modulation_period_s"):
        assert other[key] == pytest.approx(paper[key] * scale_t, rel=1e-10), key
    assert other["second_order_modulation_period_error_s"] == pytest.approx(
        paper["second_order_modulation_period_error_s"] * scale_t, rel=1e-6
    )


def test_mujocos_default_step_follows_the_vertical_period() -> None:
    """The XML's 1.25 ms is ``T_Z / 800`` of the paper's spring, and was used for every spring:
    on the 1 cm spring (``T_Z = 0.1 s``, 80 steps a period) MuJoCo ran 3.6e-8 m from ``exact``
    within 20 s (6e-5 m of swing) and its energy moved by 3.3e-5 of itself, against 1.5e-9
    over 1000 s for the paper. A spring with fewer than 640 steps a period at 1.25 ms now gets
    the largest ``1.25 ms / n`` not above ``T_Z / 640`` (the paper's energy criterion, 1e-8 over
    its six modulation cycles, at 2.4 times its error; here 0.15625 ms, so every sampling 1.25 ms
    divides still runs): 2.3e-11 m and 1.3e-9, bounds 5e-10 m and 1e-8 (RK4's error at 640
    steps a period, with room for the exact engine's own). The paper's spring, the slower ones
    and those up to 1.25 times faster keep 1.25 ms bit for bit."""
    assert default_time_step(PAPER_PARAMS) == DEFAULT_DT
    assert default_time_step(scaled(*SPRINGS["moon"])[0]) == DEFAULT_DT
    # the whole +-10 % detuning domain keeps the paper's step; 1.26 times faster does not
    for tuning in (0.9, 1.1, 1.25):
        assert default_time_step(SpringParams.with_tuning(tuning)) == DEFAULT_DT, tuning
    assert default_time_step(SpringParams.with_tuning(1.26)) == DEFAULT_DT / 2
    for name in ("lab", "tiny"):
        params = scaled(*SPRINGS[name])[0]
        n = round(DEFAULT_DT / default_time_step(params))
        assert default_time_step(params) == DEFAULT_DT / n
        assert DEFAULT_DT / n <= params.period_Z / 640 < DEFAULT_DT / (n - 1), name
    params, state, _ = scaled(*SPRINGS["tiny"])
    ref = simulate("exact", state, params, duration=20.0, sample_dt=0.04)
    mj = simulate("mujoco", state, params, duration=20.0, sample_dt=0.04)
    assert mj.settings["dt"] == DEFAULT_DT / 8
    assert float(np.max(np.linalg.norm(mj.pos - ref.pos, axis=1))) < 5e-10
    assert float(np.ptp(mj.energy) / mj.energy[0]) < 1e-8


@pytest.mark.parametrize("tuning", [0.9, 1.1, 0.8999, 1.1001])
def test_a_spring_tuned_to_the_detuning_bound_is_inside_it(tuning: float) -> None:
    """``omega_Z / omega_R`` = 1.8 and 2.2 are the bound +-10 % itself. In floating point
    ``with_tuning(1.1)`` is detuned by 10 % plus 9e-17 and drew "detuned by +10 %, beyond the
    theory's bound +-10 %" while ``with_tuning(0.9)`` (10 % less 2e-17) drew nothing; now both
    are inside, and a spring past the bound by 1e-4 warns on either side."""
    from swingspring_mj.theory import theory_domain

    dom = theory_domain(PAPER_STATE, SpringParams.with_tuning(tuning))
    beyond = [w for w in dom.warnings if "beyond the theory's bound" in w]
    assert len(beyond) == (0 if tuning in (0.9, 1.1) else 1), dom.warnings


@pytest.mark.parametrize("tuning", [0.9, 1.1])
def test_the_modulation_engine_starts_a_detuned_bounce_at_its_own_velocity(tuning: float) -> None:
    """A pure bounce from the equilibrium, ``vz0 = 0.01 m/s``, is linear
    (``z = (vz0 / omega_Z) sin(omega_Z t)``: along the axis the spring force is linear in the
    stretch; ``exact`` follows it to 3e-10 of the amplitude, its integrator's error). The
    modulation engine started it from the resonant envelope ``c0 = -i vz0 / (2 omega_R)``, at
    ``tuning`` times the velocity and amplitude (10 % off at ``omega_Z / omega_R`` = 2.2 and
    1.8); from ``c0 = -i vz0 / omega_Z`` it follows the linear motion to 3.4e-13 (bound 1e-11,
    DOP853 at rtol 1e-13 over 20 s)."""
    params = SpringParams.with_tuning(tuning)
    state = InitialState((0.0, 0.0, 0.0), (0.0, 0.0, 0.01))
    amplitude = 0.01 / params.omega_Z
    for engine, bound in (("modulation", 1e-11), ("exact", 1e-8)):
        traj = simulate(engine, state, params, duration=20.0, sample_dt=0.05)
        linear = amplitude * np.sin(params.omega_Z * traj.t)
        assert traj.vel[0, 2] == pytest.approx(0.01, rel=1e-12), engine
        assert float(np.max(np.abs(traj.pos[:, 2] - linear))) < bound * amplitude, engine


def test_a_segmented_coil_on_a_fast_spring_keeps_its_steps_per_period() -> None:
    """A segmented coil's default step is 2.5 ms where that is at most ``T_Z / 300`` (the
    integrator study's criterion), else 1.25 ms, which is coarser than ``T_Z / 300`` itself
    below ``T_Z = 0.375 s`` (a 10 cm spring, 0.317 s: ``T_Z / 254``; a 3 cm one: ``T_Z / 139``).
    There it is now the largest ``1.25 ms / n`` that is not; the paper's spring and those down
    to 0.375 s are unchanged (a coil whose fastest mode is slow: 600 rad/s)."""
    from swingspring_mj.core.real_spring.engine import SEGMENTED_DT, default_real_time_step

    assert default_real_time_step(600.0, 0.05) == SEGMENTED_DT
    assert default_real_time_step(600.0, 0.05, period_z=0.375) == DEFAULT_DT
    for period_z in (0.317, 0.3, 0.1, 0.0317):
        dt = default_real_time_step(600.0, 0.05, period_z=period_z)
        assert dt <= period_z / 300, period_z
        n = round(DEFAULT_DT / dt)
        assert dt == DEFAULT_DT / n and period_z / 300 < DEFAULT_DT / (n - 1), period_z
