"""Shallow and weak modulations are measured (issue 20, deliverable 2), without bias.

The paper's state on the exact engine at ``omega_Z / omega_R`` = 2 and, detuned, 1.98 (a 3.8 %
deep modulation whose envelope ripple used to be taken for its maxima), 2.03 and 2.05 (weak
modulations whose steps, 0.48 deg at 2.05, were read 1.3 % off), 1000 s at the default
tolerance, against references of the same engine at a 10x tighter tolerance (rtol 1e-13,
atol 1e-15) over 10000 s (60, 54, 130 and 235 cycles: the ends' reading errors divided by the
cycle count), measured by the same ``measure_precession``. The 1000-s runs, measured
(reference): 2: 167.006923 s (167.006923), 29.7443952 deg (29.7443969); 1.98: 178.86937 s
(178.86939), 164.075729 deg (164.075748); 2.03: 76.105144 s (76.105144), 1.7632078 deg
(1.7631997); 2.05: 42.274679 s (42.274681), 0.4793795 deg (0.4793808). The issue's targets are
1e-3 deg and 0.05 s per cycle; the test holds the measurement to 1e-4 deg and 1e-4 s (the
maxima read on the once-smoothed envelope, centred on the sample, put the paper state's cycle
4.4e-4 s and the step at 1.98 7.8e-4 deg off). Each run takes about 5 s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from swingspring_mj import PAPER_STATE, SpringParams, SwingSpringError, measure_precession, simulate
from swingspring_mj.measure._precession import precession

# ratio omega_Z / omega_R -> (reference period s, reference step deg)
REFERENCE = {
    2.0: (167.006923, 29.7443969),
    1.98: (178.869389, 164.0757477),
    2.03: (76.105144, 1.7631997),
    2.05: (42.274681, 0.4793808),
}


@pytest.mark.parametrize("ratio", sorted(REFERENCE))
def test_paper_state_and_detuned_within_a_ten_thousandth(ratio):
    params = SpringParams(k=(ratio * math.pi) ** 2)
    traj = simulate("exact", PAPER_STATE, params, duration=1000.0)
    res = measure_precession(traj)
    period, step = REFERENCE[ratio]
    assert res.precession_per_cycle_deg == pytest.approx(step, abs=1e-4)
    assert res.modulation_period_s == pytest.approx(period, abs=1e-4)


def test_an_unmodulated_ellipse_is_refused_with_its_depth():
    # a uniformly precessing ellipse: the swing amplitude does not change, no cycles
    t = np.arange(0.0, 600.0, 0.05)
    turn = 0.01 * t
    u, v = 0.05 * np.cos(math.pi * t), 0.02 * np.sin(math.pi * t)
    x, y = u * np.cos(turn) - v * np.sin(turn), u * np.sin(turn) + v * np.cos(turn)
    with pytest.raises(SwingSpringError, match=r"not modulated \(relative depth"):
        precession(t, x, y, omega_R=math.pi)
