"""The theory beside a real spring: the point mass at the true length with the coil's own
frequencies (:meth:`SpringParams.with_frequencies`), against the MuJoCo chain.

Re-tuned coils (``k = 4 pi^2`` N/m, ``L0 = 0.75`` m, ``g = pi^2``, 6 segments) of 0.1, 0.22 and
0.5 times the bob's mass, 600 s from the paper's state (2-3 modulation cycles). Measured
(second-order theory minus chain): period +0.025 %, +0.110 %, +0.416 %, step +0.0005, +0.005,
+0.006 deg; the point mass of length ``g / omega_R^2`` (the earlier choice) had the period
-1.5 %, -3.0 %, -5.8 % off. Each case takes about 8 s of CPU.
"""

from __future__ import annotations

import math

import pytest

from swingspring_mj import PAPER_STATE, measure_precession, tune
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._spring_options import SpringOptions, run_real_spring
from swingspring_mj.measure._measure import precession_report, theory_params
from swingspring_mj.theory import second_order_prediction

K, L0, G, SEGMENTS = 4.0 * math.pi**2, 0.75, math.pi**2, 6


# coils of 0.1, 0.22 and 0.5 times the tuned bob's mass (0.952, 0.901, 0.799 kg)
@pytest.mark.parametrize("spring_mass", [0.0952, 0.198, 0.4])
def test_the_theory_at_the_true_length_gets_the_chains_period_and_step(spring_mass):
    res = tune(
        stiffness_n_per_m=K,
        rest_length_m=L0,
        spring_mass_kg=spring_mass,
        segments=SEGMENTS,
        gravity_m_s2=G,
    )
    params, opts = res.params(), SpringOptions(spring_mass_kg=spring_mass, segments=SEGMENTS)
    traj = run_real_spring(PAPER_STATE, params, opts, duration=600.0).trajectory
    measured = measure_precession(traj)
    assert measured.n_cycles >= 2
    theory = precession_report(traj, measured)["theory"]
    period = theory["second_order_modulation_period_s"]
    step = theory["second_order_precession_per_cycle_deg"]
    assert period == pytest.approx(measured.modulation_period_s, rel=5e-3)
    assert step == pytest.approx(measured.precession_per_cycle_deg, abs=0.05)
    # the theory's spring: the chain's length and frequencies, an effective gravity
    eq = theory_params(traj)
    assert eq.l == params.l and eq.m == params.m
    assert eq.g == pytest.approx(traj.own_frequencies.swing_rad_s**2 * params.l, rel=1e-15)
    assert eq.g > params.g  # all of the coil feels gravity, a third of it moves with the bob
    # the point mass of length g / omega_R^2 misses the period by more than 1 %
    short = SpringParams(m=params.m, l=params.g / eq.omega_R**2, g=params.g, k=eq.k)
    naive = second_order_prediction(PAPER_STATE, short).modulation_period_s
    assert naive < 0.99 * measured.modulation_period_s


def test_a_finite_bob_takes_the_length_of_its_swing_inertia():
    # A tuned 0.2 m sphere on a massless coil, 600 s: the chain's period is within 0.1 % of the
    # theory at sqrt(l^2 + 2 r^2 / 5) (measured +0.089 %); at l itself it is -0.70 % off.
    r = 0.2
    res = tune(stiffness_n_per_m=K, rest_length_m=L0, bob_radius_m=r, gravity_m_s2=G)
    params, opts = res.params(), SpringOptions(bob_radius_m=r)
    traj = run_real_spring(PAPER_STATE, params, opts, duration=600.0).trajectory
    measured = measure_precession(traj)
    eq = theory_params(traj)
    assert eq.l == pytest.approx(math.sqrt(params.l**2 + 0.4 * r**2), rel=1e-15)
    theory = precession_report(traj, measured)["theory"]
    period = theory["second_order_modulation_period_s"]
    assert period == pytest.approx(measured.modulation_period_s, rel=1.5e-3)
    step = theory["second_order_precession_per_cycle_deg"]
    assert step == pytest.approx(measured.precession_per_cycle_deg, abs=0.05)
    at_l = params.with_frequencies(eq.omega_R, eq.omega_Z)
    naive = second_order_prediction(PAPER_STATE, at_l).modulation_period_s
    assert naive < 0.995 * measured.modulation_period_s
