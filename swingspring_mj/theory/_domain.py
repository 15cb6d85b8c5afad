"""Where the modulation theory holds: an error estimate from the next order and stated bounds.

Every prediction of the theory (first order: the closed form and ``first_order_prediction``;
second order: ``second_order_prediction`` and the ``modulation2`` engine) carries

* an **error estimate** against the full point mass (``exact``), from the next order:

  - second order: the **third-order correction** ``P3 - P2``
    (:mod:`._normal_form3`: the quintic resonant terms of the normal form and the map's
    second-order terms ``{zeta, W4} + {{zeta, W3}, W3} / 2``, the Lie transform carried one
    order further), plus the third order's own error, one order smaller than its correction
    and the size ``(sqrt(N) / l)^3`` of a third-order term::

        delta_step   = (1 + sqrt(N)/l) |step_3 - step_2| + 1.1  (sqrt(N)/l)^3 |step_2|  deg
        delta_period = (1 + sqrt(N)/l) |T_3 - T_2|       + 0.12 (sqrt(N)/l)^3 T_2       s

    ``N = |a|^2 + |b|^2 + 4 |c|^2`` of the normal-form state. The constants
    (:data:`C_THIRD_STEP`, :data:`C_THIRD_PERIOD`) are the largest that the third order's own
    error needs on the calibration states (seed 2 of ``analysis/study_theory_error.py``, never
    the held-out seeds), rounded up: 1.03 and 0.118. Also tried on them: the neglected order
    from the measured ratio of successive orders, ``|P3 - P2|^2 / |P2 - P1|`` (one standard
    deviation of its ratio to the third order's error is a factor 14, of ``(sqrt(N)/l)^3
    |step_2|``'s a factor 2.6: ``|P2 - P1|`` carries the first order's own, different map), and
    other scales of the step's term (``(sqrt(N)/l)^3`` times 90 deg, ``sqrt(90 |step_2|)`` or
    ``90 |sin step_2|``: more calibration steps beyond 10x; ``min(|step_2|, 180 - |step_2|)``:
    the same).
    The map's terms depend on where on its orbit (fast and slow phase) a state starts, and so
    does the second order's error (the paper's orbit started 20-140 s later: 7.4e-4 to
    2.0e-2 deg, while the true step is one number); the third-order correction follows it
    (estimates 1.05-1.64x of those step errors, 1.03-1.19x of the period's), which an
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
    last two terms above (``|P1 - P3| + sqrt(N)/l |P3 - P2| + C (sqrt(N)/l)^3 |P2|``); until
    session 7 the second-order correction plus the second order's estimate, ``|P2 - P1| +
    delta_2``, which the triangle inequality makes larger: where the first order happens to
    lie near the true value (its error and the second-order correction of opposite sign) it
    exceeded the error by up to 55x on the calibration states (now at most 5.9x). Without the
    third order: ``|P2 - P1| + delta_2``.

  Checked on 2 x 120 held-out states (``analysis/study_theory_error.py --seed 7``, ``--seed
  9``: relative amplitudes 0.012-0.1, tunings 0.98-1.02, ``|J|/N`` up to 0.5; references of 60
  or 240 cycles with an error bar per state, median 3-4e-6 deg and 2-3e-7 s): the second
  order's step estimate covers every step the references resolve and is within 1-10x on
  97.5-98.3 % (median 1.3-1.4x); the period's covers all and is within 1-10x on all (median
  1.07-1.09x); the first order's likewise all (median 1.00-1.01x). The steps beyond 10x are
  states whose third order is as far off as its correction (the second order accidentally
  right) or whose last term is large: 4x the paper's amplitude, or a step near 90 deg of a
  nearly circular swing (``docs/second_order.md``). At the paper's state the second order's
  estimate is 8.75e-4 deg and 3.62e-3 s against errors of 3.91e-4 deg and 3.28e-3 s (2.2x,
  1.10x), the first order's 0.2208 deg and 0.1944 s against 0.2203 deg and 0.1940 s.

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
    "C_PERIOD",
    "C_STEP",
    "C_THIRD_PERIOD",
    "C_THIRD_STEP",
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
#: The third order's own error beyond ``(sqrt(N) / l) |P3 - P2|``, in units of
#: ``(sqrt(N) / l)^3`` times the step: the largest the calibration states need (1.03, seed 2 of
#: ``analysis/study_theory_error.py``, the 89 states whose third-order error its references
#: resolve to 10 %), rounded up to two digits.
C_THIRD_STEP = 1.1
#: The same for the period, ``(sqrt(N) / l)^3`` times the period (the calibration needs 0.118 of
#: its 155 resolved states): a period's third-order error is a smaller share of the period than a
#: step's of the step.
C_THIRD_PERIOD = 0.12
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
            # the third order's own error: one order smaller than its correction, plus the
            # size of a third-order term (constants from the calibration states)
            own_step = amp * abs(step3 - step) + C_THIRD_STEP * amp**3 * abs(step)
            own_period = amp * abs(period3 - period) + C_THIRD_PERIOD * amp**3 * period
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
    detuned = abs(detuning) > MAX_DETUNING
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
