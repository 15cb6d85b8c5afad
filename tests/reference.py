"""Reference numbers of the paper's case (``PAPER_STATE``, ``PAPER_PARAMS``), each with its source.

The tests import them from here (``from reference import ...``) instead of repeating the
digits; a test keeps its own tolerance, which says how close that engine or method must come.
Four kinds of source:

- **the paper** (Holm & Lynch, "Stepwise precession of the resonant swinging spring", SIAM J.
  Appl. Dyn. Syst., 2002, section 6, the text in ``../shared/paper/``): "the precession angle
  between horizontal excursions is close to 30 degrees", "the modulation period is
  approximately 167 seconds; thus, the instantaneous ellipse rotates through six cycles and
  180 degrees in 1000 seconds".
- **the first-order theory, exactly**: the modulation (three-wave) equations solved in closed
  form, ``theory.closed_form_solution(PAPER_STATE, PAPER_PARAMS)``: the period from the
  elliptic functions, Lynch's precession per period from two independent exact routes (Carlson
  ``R_J`` in the closed form, a quadrature over ``Q`` in ``tests/test_rotating.py``) that agree
  to 5e-14 deg. The ``modulation`` and ``closed-form`` engines, measured by the conic fit, must
  reproduce them.
- **the second-order theory's prediction**: ``theory.second_order_prediction(PAPER_STATE,
  PAPER_PARAMS)`` (``docs/second_order.md``), a formula, not a run.
- **the independent reference for the rigid body**: the ``exact`` engine (the full nonlinear
  point mass, integrated without MuJoCo by the compiled symplectic integrator, converged: its
  result does not move with the step), measured by the conic fit over the paper's 1000 s. MuJoCo
  agrees to 1e-4 deg (doubling its RK4 step changes the step by 1.6e-6 deg, ``reproduce``'s
  convergence check).

The cubic engine's values have no independent source: they are the cubic Lagrangian's own
measured numbers (regression values), which the first-order theory approaches to 2e-4 deg.
"""

from __future__ import annotations

# ----------------------------------------------------------------------------- the paper
PAPER_STEP_DEG = 30.0
"""Precession per modulation cycle the paper states: "close to 30 degrees"."""

PAPER_PERIOD_S = 167.0
"""Modulation period the paper states: "approximately 167 seconds"."""

PAPER_RUN_S = 1000.0
"""The paper's run: 1000 s, "six cycles and 180 degrees"."""

# ----------------------------------------------------------------------------- first-order theory
FIRST_ORDER_STEP_DEG = 29.964727895982108
"""Lynch's precession per period, deg: ``degrees(closed_form_solution(...).precession_per_period)``
(exact within the first-order theory; ``reproduce`` reports it as 29.964728)."""

FIRST_ORDER_PERIOD_S = 167.2009366725027
"""Modulation period of the first-order theory, s: ``closed_form_solution(...).period_s``."""

# ----------------------------------------------------------------------------- second-order theory
SECOND_ORDER_STEP_DEG = 29.74478791833921
"""Precession per cycle the second-order normal form predicts, deg:
``second_order_prediction(...).precession_per_cycle_deg``."""

SECOND_ORDER_PERIOD_S = 167.0036465015998
"""Modulation period the second-order normal form predicts, s:
``second_order_prediction(...).modulation_period_s``."""

# ----------------------------------------------------------------------------- the rigid body
RIGID_BODY_STEP_DEG = 29.7444
"""Precession per cycle of the full point mass, deg: the ``exact`` engine over 1000 s, conic
fit (29.74440; MuJoCo gives the same to 1e-4)."""

RIGID_BODY_PERIOD_S = 167.0069
"""Modulation period of the full point mass, s: the ``exact`` engine (MuJoCo: 167.007)."""

# ----------------------------------------------------------------------------- the cubic engine
CUBIC_STEP_DEG = 29.9648
"""Precession per cycle of the cubic Lagrangian (``cubic`` engine, conic fit over 1000 s), deg:
a measured regression value (29.96485 with the shallow-modulation measurement; 29.96486 before),
within 2e-4 deg of :data:`FIRST_ORDER_STEP_DEG`."""

STEP_DEG = {
    "mujoco": RIGID_BODY_STEP_DEG,
    "exact": RIGID_BODY_STEP_DEG,
    "cubic": CUBIC_STEP_DEG,
    "modulation": FIRST_ORDER_STEP_DEG,
    "closed-form": FIRST_ORDER_STEP_DEG,
    "modulation2": SECOND_ORDER_STEP_DEG,
}
"""Each engine's precession per cycle at the paper's case, deg (from the sources above)."""
