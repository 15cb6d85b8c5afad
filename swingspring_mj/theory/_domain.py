"""Where the modulation theory holds: an error estimate from the next order and stated bounds.

Every prediction of the theory (first order: the closed form and ``first_order_prediction``;
second order: ``second_order_prediction`` and the ``modulation2`` engine) carries

* an **error estimate** against the full point mass (``exact``), from the next order:

  - second order: the **third-order correction** ``P3 - P2``
    (:mod:`._normal_form3`: the quintic resonant terms of the normal form and the map's
    second-order terms ``{zeta, W4} + {{zeta, W3}, W3} / 2``, the Lie transform carried one
    order further), plus the third order's own error: one order smaller than its correction,
    and the size of a third-order term, ``s^3`` times the geometric mean of the prediction and
    its sensitivity to the state (a neglected term moves the prediction directly and through
    the state it starts from)::

        delta_step   = (1 + 3 s) |step_3 - step_2| + 0.16 s^3 sqrt(|step_2| S_step)  deg
        delta_period = (1 + 3 s) |T_3 - T_2|       + 0.07 s^3 sqrt(T_2 S_T)          s

    ``s = sqrt(N) / l``, ``N = |a|^2 + |b|^2 + 4 |c|^2`` of the normal-form state, ``S_step =
    |d step_2 / d ln zeta|`` (deg) and ``S_T = |d T_2 / d ln zeta|`` (s) the sensitivities
    below. The constants (:data:`C_ORDER`, :data:`C_THIRD_STEP`, :data:`C_THIRD_PERIOD`) are
    the largest that the third order's own error needs on the calibration states (seeds 2, 3
    and 5 of ``analysis/study_theory_error.py``, 400 states; never the held-out seeds 7, 9
    and 13), over the states whose third-order error their references resolve to 10 % and is
    below half its correction (225 steps, 383 periods; the others are the second order right
    by accident, or nearly, below), rounded up: 0.159 and 0.0685 with ``C_ORDER`` 3 (1, 2 and
    5 tried: 3 and 5 leave the fewest calibration states beyond 10x, 3 the lower median).
    Where a sensitivity is not finite the term is session 7's, ``1.1 s^3 |step_2|`` and
    ``0.12 s^3 T_2``.

    Until session 8 the estimate was ``(1 + s) |P3 - P2| + C s^3 |P2|`` (``C`` 1.1 and 0.12
    from seed 2). The step's ``C`` was set by states whose large correction made the third
    order's own error large: that error is ``s |P3 - P2|`` times a median 0.7 and up to 25 on
    the calibration states, not ``s^3 |step|`` times one constant (fitted: ``err_3 ~ s^1.9
    |step|^0.5 |P3 - P2|^0.4``, scatter a factor 2.3), and ``1.1 s^3 |step_2|`` then
    exceeded the true error 11-60x on 9 states at 4x the paper's amplitude (0.02-0.1 deg
    against 1-6e-3; now within 8.6x) and 28x for a nearly circular swing stepping -89.5 deg
    (1.9e-4 against 6.8e-6; its sensitivity is 7 deg; now 1.9x). Also
    tried on the calibration states (steps beyond 10x among 400, with ``C_ORDER`` 3): ``s^3
    |step_2|`` (3), ``s^3 (|step_2| + w S_step)`` for ``w`` 0.03-1 (3-8), ``s^3 |step_2| + w
    s^4 S_step`` (7-11), ``s^2 sqrt(|step_2| |step_3 - step_2|)`` (2, but 99.7 % covered),
    ``s^2 |step_2 - step_1|`` (179), ``s^3`` times 90 deg (22); in session 7 the neglected
    order from the ratio of successive orders, ``|P3 - P2|^2 / |P2 - P1|`` (its ratio to the
    third order's error scatters by a factor 14: ``|P2 - P1|`` carries the first order's own,
    different map).

    **The second order right by accident.** Where the second order's error is below a tenth
    of the third-order correction, the third order is off by at least 0.9 of its own
    correction. What an estimate from the next order sees (``P2``, ``P3``, the size, the
    sensitivities) is what it sees on the common state whose truth lies near ``P3`` and whose
    error is ``|P3 - P2|``; an estimate that covers that state is at least ``|P3 - P2|``, more
    than 10x the accidental error, and only the fourth order could tell the two apart. Of 753
    resolved steps (seeds 2, 3, 5, 7, 9, 13) 2 are such (0.27 +- 0.19 %), of 760 periods 1
    (0.13 +- 0.13 %); the estimate exceeds their errors 44-400x. The other tails are nearly
    such states, the third order off by more than half its correction (2.4 +- 0.6 % of the
    steps, 0.7 +- 0.3 % of the periods): the size term, which covers the states whose
    correction vanishes by accident (the third order off by 14x its correction), then
    exceeds their errors 12-20x.
    The map's terms depend on where on its orbit (fast and slow phase) a state starts, and so
    does the second order's error (the paper's orbit started 20-140 s later: 7.4e-4 to
    2.0e-2 deg, while the true step is one number); the third-order correction follows it
    (estimates 1.09-1.23x of those step errors, 1.08-1.17x of the period's), which an
    estimate from the orbit's size cannot.
    Where the third order is not available (its map does not invert, or its reduced motion
    has no period) the size of the neglected terms stands in, ``N / l^2`` relative
    propagated through the prediction and its sensitivity to the state::

        delta_step   = C_STEP   (N / l^2) (|step| + |d step / d ln zeta|)
                       + C_NEXT (sqrt(N) / l) |step_2 - step_1|                  deg
        delta_period = C_PERIOD (N / l^2) (T      + |d T    / d ln zeta|)        s

    (``d / d ln zeta``: the RMS over the six real directions of a relative change of the
    normal-form envelopes, finite differences of the reduced quadrature, which grows without
    bound at a separatrix; constants about the smallest that cover the error of 160 random
    states on the exact engine, ``analysis/study_theory_error.py`` seed 2; this bound is loose
    by a median 6x, up to 50x at the paper's state);
  - first order: its distance from the third order plus the third order's own error, the
    last two terms above (``|P1 - P3| + 3 s |P3 - P2| + C s^3 sqrt(|P2| S)``); until session 7
    the second-order correction plus the second order's estimate, ``|P2 - P1| + delta_2``,
    which the triangle inequality makes larger: where the first order happens to lie near the
    true value (its error and the second-order correction of opposite sign) it exceeded the
    error by up to 55x on the calibration states (now at most 8.9x on seeds 2 and 3, 19x on a
    seed-5 period whose first order is 50x closer than the second). Without the third order:
    ``|P2 - P1| + delta_2``.

  Checked on 3 x 120 held-out states (``analysis/study_theory_error.py --seed 7``, ``--seed
  9``, ``--seed 13``, the last first run after the form and constants were fixed: relative
  amplitudes 0.012-0.1, tunings 0.98-1.02, ``|J|/N`` up to 0.5; references of 60 or 240
  cycles with an error bar per state, median 3-4e-6 deg and 2-3e-7 s): the second order's
  step estimate covers every step the references resolve and is within 1-10x on 99.2-100 %
  (median 1.19-1.23x; session 7's form: 95.0-98.3 %, median 1.30-1.37x); the period's covers
  all and is within 1-10x on 99.2-100 % (median 1.11-1.14x); the first order's covers all and
  is within 1-10x on all (median 1.00-1.01x). The held-out states beyond 10x (2 steps, 18x
  and 20x; 1 period, 12x) have the third order off by more than half its correction (above).
  At the paper's state the second order's estimate is 5.31e-4 deg and 3.59e-3 s against
  errors of 3.91e-4 deg and 3.28e-3 s (1.36x, 1.10x; session 7: 8.75e-4 deg and 3.62e-3 s),
  the first order's 0.2205 deg and 0.1944 s against 0.2203 deg and 0.1940 s.

* **warnings past stated bounds** (:class:`TheoryDomainWarning`, the numbers in the text):

  - amplitude: relative amplitude ``sqrt(N) / l`` above :data:`MAX_RELATIVE_AMPLITUDE` (0.1,
    four times the paper's 0.025): the expansion is in ``sqrt(N) / l``; at 20x the paper's
    amplitude the ``modulation2`` motion's energy moves by 5.5 % and its vertical angular
    momentum, exact by symmetry, by 3.2 %;
  - detuning: ``|omega_Z / (2 omega_R) - 1|`` above :data:`MAX_DETUNING` (10 %), or a predicted
    modulation shorter than ``MIN_CYCLE_IN_PERIODS`` (5) pendular periods, or shallower than
    0.1 %: a beat of a detuned spring, which ``precession`` refuses, not a stepwise precession
    (at ``omega_Z / omega_R`` = 1.2 and 3.0 the theory's "cycle" is 2.5 and 2.0 s);
  - separatrix: the period's relative sensitivity ``|d T / d ln zeta| / T`` above
    :data:`MAX_PERIOD_SENSITIVITY` (5; 0.03-1.3 for 90 % of random states): the orbit passes
    near the ``H = 0`` separatrix, where the period diverges and the step jumps between
    ``+90`` and ``-90`` deg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "C_NEXT",
    "C_ORDER",
    "C_PERIOD",
    "C_STEP",
    "C_THIRD_PERIOD",
    "C_THIRD_PERIOD_SIZE",
    "C_THIRD_STEP",
    "C_THIRD_STEP_SIZE",
    "MAX_DETUNING",
    "MAX_PERIOD_SENSITIVITY",
    "MAX_RELATIVE_AMPLITUDE",
    "MIN_CYCLE_IN_PERIODS",
    "MIN_DEPTH",
    "TheoryDomain",
    "TheoryDomainWarning",
    "assess",
]

#: Step error per unit ``N / l^2`` and per degree of step plus sensitivity (measured, see above;
#: the size estimate, used only where the third order is not available).
C_STEP = 0.2
#: Step error per unit ``sqrt(N) / l`` and per degree of second-order correction (measured).
C_NEXT = 0.5
#: The third order's own error per unit ``sqrt(N) / l`` of its correction ``|P3 - P2|``: the
#: ratio of successive orders is ``sqrt(N) / l`` times a number that reaches 3 (chosen with the
#: constants below on the calibration states, seeds 2, 3 and 5 of
#: ``analysis/study_theory_error.py``; 1, 2 and 5 tried).
C_ORDER = 3.0
#: The third order's own error beyond ``C_ORDER (sqrt(N) / l) |P3 - P2|``, in units of
#: ``(sqrt(N) / l)^3`` times the geometric mean of the step and its sensitivity to the state,
#: ``sqrt(|step_2| |d step / d ln zeta|)``: the largest the calibration states need (0.159 over
#: the 225 states whose third-order error their references resolve to 10 % and is below half
#: its correction), rounded up.
C_THIRD_STEP = 0.16
#: The same for the period, ``(sqrt(N) / l)^3 sqrt(T_2 |d T / d ln zeta|)`` (0.0685 over 383
#: calibration states).
C_THIRD_PERIOD = 0.07
#: Where a sensitivity is not finite (a neighbour of the state has no period): the third order's
#: own error beyond ``C_ORDER (sqrt(N) / l) |P3 - P2|`` as ``(sqrt(N) / l)^3`` times the step
#: (the period) alone, the session-7 constants (the calibration states need 0.36 and 0.093).
C_THIRD_STEP_SIZE = 1.1
C_THIRD_PERIOD_SIZE = 0.12
#: Period error per unit ``N / l^2`` and per second of period plus sensitivity (measured).
C_PERIOD = 0.31
#: Largest relative amplitude ``sqrt(N) / l`` without a warning (4x the paper's 0.0248).
MAX_RELATIVE_AMPLITUDE = 0.1
#: Largest ``|omega_Z / (2 omega_R) - 1|`` without a warning: the measurement's floor
#: (a beat of period ``2 pi / |sigma|`` is shorter than ``MIN_CYCLE_IN_PERIODS`` pendular periods
#: beyond it).
MAX_DETUNING = 0.1
#: Largest relative sensitivity of the period to the state, ``|dT / d ln zeta| / T``, without a
#: warning of a nearby separatrix.
MAX_PERIOD_SENSITIVITY = 5.0
#: Shortest modulation the measurement takes as cycles, pendular periods (as
#: ``measure._precession.MIN_CYCLE_IN_PERIODS``; repeated here, theory does not import measure).
MIN_CYCLE_IN_PERIODS = 5.0
#: Shallowest modulation of the swing amplitude the measurement takes, (max - min) / max.
MIN_DEPTH = 1e-3


class TheoryDomainWarning(UserWarning):
    """A theory prediction past a stated bound of its domain (amplitude, detuning, nearness to a
    separatrix); the message gives the numbers and the error estimate."""


@dataclass(frozen=True)
class TheoryDomain:
    """The domain of one prediction: its estimated errors and the bounds it is past.

    Attributes
    ----------
    relative_amplitude : float
        ``sqrt(N) / l`` of the normal-form state (the expansion parameter).
    detuning : float
        ``omega_Z / (2 omega_R) - 1``.
    period_sensitivity : float
        ``|dT / d ln zeta| / T``: relative change of the second-order period per relative
        change of the state (large near a separatrix; inf where a neighbour has no period).
    period_in_pendular : float
        Second-order modulation period in pendular periods ``2 pi / omega_R``.
    depth : float
        Depth of the modulation of the swing amplitude, (max - min) / max.
    precession_error_deg, modulation_period_error_s : float
        Estimated ``|second order - exact|``, deg and s.
    first_order_precession_error_deg, first_order_modulation_period_error_s : float
        Estimated ``|first order - exact|``, deg and s.
    warnings : tuple of str
        One text per bound the state is past (empty inside the domain).
    """

    relative_amplitude: float
    detuning: float
    period_sensitivity: float
    period_in_pendular: float
    depth: float
    precession_error_deg: float
    modulation_period_error_s: float
    first_order_precession_error_deg: float
    first_order_modulation_period_error_s: float
    warnings: tuple[str, ...]

    def as_dict(self) -> dict[str, object]:
        """JSON-ready (non-finite numbers as None)."""

        def num(v: float) -> float | None:
            return float(v) if math.isfinite(v) else None

        return {
            "relative_amplitude": num(self.relative_amplitude),
            "detuning": num(self.detuning),
            "period_sensitivity": num(self.period_sensitivity),
            "period_in_pendular_periods": num(self.period_in_pendular),
            "modulation_depth": num(self.depth),
            "second_order_precession_per_cycle_error_deg": num(self.precession_error_deg),
            "second_order_modulation_period_error_s": num(self.modulation_period_error_s),
            "precession_per_cycle_error_deg": num(self.first_order_precession_error_deg),
            "modulation_period_error_s": num(self.first_order_modulation_period_error_s),
            "warnings": list(self.warnings),
        }


def _depth(p2) -> float:
    """(max - min) / max of the swing amplitude ``sqrt(|A|^2 + |B|^2) ~ sqrt(S - 2 X)``."""
    x1, x2 = p2.X_range
    s = 0.5 * p2.N
    top, bottom = s - 2.0 * x1, s - 2.0 * x2
    if top <= 0.0:
        return 0.0
    return 1.0 - math.sqrt(max(bottom, 0.0) / top)


def _principal_deg(d: float) -> float:
    """``d`` (deg) mapped into ``[-180, 180)``: steps are angles."""
    return (d + 180.0) % 360.0 - 180.0


def assess(params, p2, p1, s_step: float, s_period: float, p3=None) -> TheoryDomain:
    """The :class:`TheoryDomain` of the reductions ``p2`` (second order), ``p1`` (first
    order) and ``p3`` (third order, :func:`._normal_form3.third_order_prediction`; None where it
    is not available) of one state on ``params``, given the second order's sensitivities to the
    state (``|d step / d ln zeta|`` deg, ``|d T / d ln zeta|`` s; computed by
    :func:`swingspring_mj.theory.theory_domain`, which is the entry point)."""
    eps2 = p2.N / params.l**2
    amp = math.sqrt(eps2)
    detuning = params.omega_Z / (2.0 * params.omega_R) - 1.0
    pendular = 2.0 * math.pi / params.omega_R
    period, step = p2.modulation_period_s, p2.precession_per_cycle_deg
    finite = math.isfinite(period) and math.isfinite(step)
    if finite:
        correction = p1.precession_per_cycle_deg - step
        correction = abs(correction) if math.isfinite(correction) else 0.0
        # the size of the neglected terms at any phase of the orbit
        size_step = C_STEP * eps2 * (abs(step) + s_step) + C_NEXT * amp * correction
        size_period = C_PERIOD * eps2 * (period + s_period)
        sens = s_period / period
        step3 = period3 = math.nan
        if p3 is not None and math.isfinite(p3.modulation_period_s):
            # on the second order's branch
            step3 = step + _principal_deg(p3.precession_per_cycle_deg - step)
            period3 = p3.modulation_period_s
        third = math.isfinite(step3) and math.isfinite(period3)
        if third:
            # the third order's own error: one order smaller than its correction, plus a
            # third-order term's size, the prediction's own and through its sensitivity to
            # the state (geometric mean; constants from the calibration states)
            amp3 = amp**3
            if math.isfinite(s_step):
                size3_step = C_THIRD_STEP * amp3 * math.sqrt(abs(step) * s_step)
            else:
                size3_step = C_THIRD_STEP_SIZE * amp3 * abs(step)
            if math.isfinite(s_period):
                size3_period = C_THIRD_PERIOD * amp3 * math.sqrt(period * s_period)
            else:
                size3_period = C_THIRD_PERIOD_SIZE * amp3 * period
            own_step = C_ORDER * amp * abs(step3 - step) + size3_step
            own_period = C_ORDER * amp * abs(period3 - period) + size3_period
            # the next order's correction plus that
            err_step = abs(step3 - step) + own_step
            err_period = abs(period3 - period) + own_period
        else:
            err_step, err_period = size_step, size_period
    else:
        err_step = err_period = sens = math.inf
        third = False
    if finite and math.isfinite(p1.modulation_period_s) and third:
        # the first order against the third, plus the third order's own error
        err1_step = abs(p1.precession_per_cycle_deg - step3) + own_step
        err1_period = abs(p1.modulation_period_s - period3) + own_period
    elif finite and math.isfinite(p1.modulation_period_s):
        err1_step = abs(step - p1.precession_per_cycle_deg) + err_step
        err1_period = abs(period - p1.modulation_period_s) + err_period
    else:
        err1_step = err1_period = math.inf
    depth = _depth(p2) if finite else 0.0
    in_periods = period / pendular if math.isfinite(period) else math.inf
    estimate = (
        f"estimated errors of the second order +-{err_step:.2g} deg and +-{err_period:.2g} s "
        f"(first order +-{err1_step:.2g} deg, +-{err1_period:.2g} s)"
    )
    warnings: list[str] = []
    if amp > MAX_RELATIVE_AMPLITUDE:
        warnings.append(
            f"the relative amplitude sqrt(N)/l = {amp:.3g} is above the theory's bound "
            f"{MAX_RELATIVE_AMPLITUDE:g} ({amp / 0.0248:.3g}x the paper's): the modulation "
            f"theory expands in it, and the second order's motion (modulation2) no longer "
            f"keeps the energy and the vertical angular momentum (they move by about "
            f"{0.2 * eps2:.2g} relative); {estimate}; use the exact or mujoco engine"
        )
    # a spring tuned to the bound itself is inside it: with_tuning(1.1) is 10 % and 9e-17
    # in floating point, with_tuning(0.9) 10 % less 2e-17
    detuned = abs(detuning) > MAX_DETUNING * (1.0 + 1e-9)
    short = in_periods < MIN_CYCLE_IN_PERIODS or (finite and depth < MIN_DEPTH)
    if short and math.isfinite(period):
        what = (
            f"the predicted modulation lasts {period:.4g} s = {in_periods:.3g} pendular periods "
            f"with a depth of {100.0 * depth:.3g} %"
        )
        why = (
            f"the spring is detuned by {100.0 * detuning:+.3g} % (omega_Z/(2 omega_R) = "
            f"{1.0 + detuning:.4g}; bound +-{100.0 * MAX_DETUNING:g} %) and {what}: this is "
            "the beat of a detuned spring, which exchanges little energy between bounce and "
            "swing"
            if detuned or (abs(detuning) > 1e-9 and in_periods * abs(detuning) > 0.3)
            else (
                f"{what}: the swing and the modulation no longer have separate time scales"
                if in_periods < MIN_CYCLE_IN_PERIODS
                else f"{what}: a nearly steady motion (close to a relative equilibrium) whose "
                "swing amplitude hardly changes"
            )
        )
        warnings.append(
            f"{why}, not a stepwise precession (the measurement, `precession`, refuses "
            f"modulations shorter than {MIN_CYCLE_IN_PERIODS:g} pendular periods or shallower "
            f"than {100.0 * MIN_DEPTH:g} %); its 'step' {step:+.4g} deg is no precession per "
            "cycle"
        )
    elif detuned:
        warnings.append(
            f"the spring is detuned by {100.0 * detuning:+.3g} % (omega_Z/(2 omega_R) = "
            f"{1.0 + detuning:.4g}), beyond the theory's bound +-{100.0 * MAX_DETUNING:g} %; "
            f"{estimate}"
        )
    if finite and sens > MAX_PERIOD_SENSITIVITY:
        warnings.append(
            f"the state is near a separatrix (the H = 0 orbit through a circular swing, or "
            f"an equilibrium's): a relative change of the state by 1e-3 moves the period by "
            f"{100.0 * 1e-3 * sens:.2g} % (sensitivity {sens:.3g}, bound "
            f"{MAX_PERIOD_SENSITIVITY:g}); there the period diverges and the step jumps "
            f"between +90 and -90 deg; {estimate}"
        )
    return TheoryDomain(
        relative_amplitude=amp,
        detuning=detuning,
        period_sensitivity=sens,
        period_in_pendular=in_periods,
        depth=depth,
        precession_error_deg=err_step,
        modulation_period_error_s=err_period,
        first_order_precession_error_deg=err1_step,
        first_order_modulation_period_error_s=err1_period,
        warnings=tuple(warnings),
    )
