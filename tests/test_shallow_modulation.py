"""Shallow and weak modulations are measured (issue 20, deliverable 2).

The paper's state on the exact engine with ``omega_Z / omega_R`` = 1.98 (a 3.8 % deep
modulation whose envelope ripple used to be taken for its maxima), 2.03 and 2.05 (weak
modulations whose steps, 0.48 deg at 2.05, were read 1.3 % off), 1000 s at the default
tolerance, against references of the same engine at a 10x tighter tolerance (rtol 1e-13,
atol 1e-15) over 10000 s (54, 130 and 235 cycles: the ends' reading errors divided by the cycle
count), measured by the same ``measure_precession``. The 1000-s runs, measured (reference):
1.98: 178.8685 s (178.8694), 164.07497 deg (164.07576); 2.03: 76.10520 s (76.10514), 1.763195
deg (1.763200); 2.05: 42.27454 s (42.27467), 0.479436 deg (0.479386). Each run takes about 5 s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from swingspring_mj import PAPER_STATE, SpringParams, SwingSpringError, measure_precession, simulate
from swingspring_mj.measure._precession import precession

# ratio omega_Z / omega_R -> (reference period s, reference step deg)
REFERENCE = {
    1.98: (178.86940, 164.075761),
    2.03: (76.10514, 1.763200),
    2.05: (42.27467, 0.479386),
}


@pytest.mark.parametrize("ratio", sorted(REFERENCE))
def test_detuned_paper_state_within_a_thousandth_of_a_degree(ratio):
    params = SpringParams(k=(ratio * math.pi) ** 2)
    traj = simulate("exact", PAPER_STATE, params, duration=1000.0)
    res = measure_precession(traj)
    period, step = REFERENCE[ratio]
    assert res.precession_per_cycle_deg == pytest.approx(step, abs=1e-3)
    assert res.modulation_period_s == pytest.approx(period, abs=0.05)


def test_an_unmodulated_ellipse_is_refused_with_its_depth():
    # a uniformly precessing ellipse: the swing amplitude does not change, no cycles
    t = np.arange(0.0, 600.0, 0.05)
    turn = 0.01 * t
    u, v = 0.05 * np.cos(math.pi * t), 0.02 * np.sin(math.pi * t)
    x, y = u * np.cos(turn) - v * np.sin(turn), u * np.sin(turn) + v * np.cos(turn)
    with pytest.raises(SwingSpringError, match=r"not modulated \(relative depth"):
        precession(t, x, y, omega_R=math.pi)
