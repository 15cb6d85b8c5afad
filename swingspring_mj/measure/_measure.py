"""Precession of a :class:`Trajectory`, whatever engine made it, and its JSON report.

:func:`measure_precession` runs the one algorithm of :mod:`swingspring_mj.measure._precession`
on the horizontal motion. By default the azimuth comes from the three-point conic fit of the sampled
``x, y`` for every engine (so engines are compared by the same yardstick); ``azimuth="ellipse"``
uses the instantaneous ellipse of the envelopes instead (envelope engines only).
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from swingspring_mj.core._envelopes import envelopes_from_state, invariants
from swingspring_mj.core._errors import InputError, SwingSpringError
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._trajectory import Trajectory
from swingspring_mj.measure._decay import DecayTrend, decay_note, decay_trend, residual_scatter
from swingspring_mj.measure._ellipse import instantaneous_ellipse
from swingspring_mj.measure._precession import (
    AMBIGUOUS_JUMP_DEG,
    AMBIGUOUS_STEP_MARGIN_DEG,
    MIN_BURST_IN_PERIODS,
    MIN_CYCLES,
    RUN_CYCLES,
    PrecessionResult,
    precession,
)
from swingspring_mj.theory._closed_form_engine import RESONANCE_RTOL, closed_form_solution
from swingspring_mj.theory._modulation import effective_H
from swingspring_mj.theory._prediction import (
    closed_form_prediction,
    second_order_entries,
    theory_domain_entries,
    theory_entries,
)

__all__ = [
    "ENVELOPE_ENGINES",
    "EQUIVALENT_POINT_MASS",
    "IRREGULAR_STEP_FLOOR_DEG",
    "IRREGULAR_STEP_REL",
    "MIN_CYCLES",
    "STEP_BRANCH",
    "AmbiguousSenseWarning",
    "DecayingMotionWarning",
    "IrregularPrecessionWarning",
    "check_azimuth_source",
    "closed_form_prediction",
    "conservation_ratios",
    "irregularity",
    "linear_frequencies",
    "measure_precession",
    "precession_decay",
    "precession_report",
    "second_order_entries",
    "sense_ambiguity",
    "shortest_cycle_s",
    "step_branches",
    "theory_domain_entries",
    "theory_params",
    "theory_prediction",
]

IRREGULAR_STEP_REL = 0.25
"""Spread of the steps, as a fraction of the mean step (its principal value, the smallest turn
equivalent modulo 180 degrees), above which :class:`IrregularPrecessionWarning` is issued.

Regular motion scatters by far less: 1e-8 to 1e-3 of the step on the resonant spring (the
integrable theory has identical steps), at most 0.15 over the tuning study's 0.98-1.02 (the
modulation engine at 0.98). Beyond a quarter, a single step differs from the mean in its first
digit, and the mean does not describe the motion (e.g. 0.6 and 1.1 on springs detuned by 10 %,
whose shallow beat only ripples the azimuth)."""

IRREGULAR_STEP_FLOOR_DEG = 0.01
"""Smallest spread of the steps (deg) that counts as irregular, whatever the mean: the floor for
steps near zero (planar motion, ``J -> 0``), where a relative spread means nothing. Each plateau
azimuth carries the conic fit's residual wobble, below 1e-3 deg (the sampling table of
:mod:`swingspring_mj.measure._precession`), so a step, the difference of two, below 2e-3 deg;
regular runs scatter by at most 2e-4 deg. Five times the worst step error is noise, not motion."""


class DecayingMotionWarning(UserWarning):
    """The swing amplitude decays over the run: the step and the cycle are record means of a
    trend (:func:`precession_decay`, :mod:`swingspring_mj.measure._decay`)."""


class IrregularPrecessionWarning(UserWarning):
    """The measured steps scatter too much for their mean to describe the motion."""


class AmbiguousSenseWarning(UserWarning):
    """A step near 90 degrees whose sense (``d`` or ``d -+ 180``, alike modulo 180) is a guess:
    the sampling, or the azimuth source, did not follow the swing plane through its burst."""


ENVELOPE_ENGINES = ("modulation", "closed-form", "modulation2")
"""The engines whose trajectories carry envelopes ``(a, b, c)``: the instantaneous-ellipse
azimuth (``azimuth="ellipse"``) is available for these only."""

_AZIMUTH_SOURCES = ("conic", "ellipse")


def check_azimuth_source(engine: str, azimuth: str) -> None:
    """Refuse, before any run, an azimuth source that ``engine``'s trajectory cannot give.

    Parameters
    ----------
    engine : str
        Engine name (:data:`swingspring_mj.ENGINES`); names of other sources (e.g. tracked
        data) are checked on their trajectory by :func:`measure_precession`.
    azimuth : {"conic", "ellipse"}
        The azimuth source: the three-point conic fit of ``x, y`` (every engine) or the
        instantaneous ellipse of the envelopes (:data:`ENVELOPE_ENGINES`).

    Raises
    ------
    SwingSpringError
        With ``parameter="azimuth"``.
    """
    if azimuth not in _AZIMUTH_SOURCES:
        raise InputError(
            f"azimuth source {azimuth!r} is unknown: choose 'conic' (the three-point conic fit "
            "of x, y, any engine) or 'ellipse' (the instantaneous ellipse of the envelopes, "
            f"engines {', '.join(ENVELOPE_ENGINES)})",
            parameter="azimuth",
        )
    if azimuth == "ellipse" and engine not in ENVELOPE_ENGINES:
        raise InputError(_no_envelopes(engine), parameter="azimuth")


def _no_envelopes(engine: str) -> str:
    return (
        f"the azimuth source 'ellipse' (the instantaneous ellipse of the envelopes a, b) needs "
        f"an engine that carries envelopes ({', '.join(ENVELOPE_ENGINES)}); the {engine} "
        "engine gives positions only: take the azimuth source 'conic' (the three-point conic "
        "fit of x, y, for every engine)"
    )


def linear_frequencies(traj: Trajectory) -> tuple[float, float]:
    """``(omega_R, omega_Z)`` of ``traj``'s spring, rad/s: the pendular and vertical frequencies
    the measurement uses (the running mean over one pendular period, the detuning).

    A real spring's run records its own small-oscillation frequencies
    (:attr:`~swingspring_mj.Trajectory.own_frequencies`, from the linearised MuJoCo model): a
    massive coil or a finite bob swings and bounces at neither ``sqrt(g/l)`` nor ``sqrt(k/m)``.
    Otherwise the parameters' ``omega_R``, ``omega_Z``.
    """
    own = traj.own_frequencies
    if own is None:
        return traj.params.omega_R, traj.params.omega_Z
    return float(own.swing_rad_s), float(own.bounce_rad_s)


def shortest_cycle_s(traj: Trajectory) -> float:
    """A lower bound on the modulation cycle of ``traj``, s: ``0.4 x 2 pi / rate``.

    The envelopes exchange energy at the rate ``sqrt((kappa sqrt(N))^2 + sigma^2)`` (coupling
    and detuning; the paper's case: 0.058 rad/s and a cycle of 167 s = 1.6 x 2 pi / rate). The
    fastest modulation of the resonant three-wave motion, small oscillations about ``Q = 0``
    (``V''(Q) = 2 - 3 Q``), has period ``2 pi / (sqrt(2) kappa sqrt(N)) = 0.71 x 2 pi / rate``,
    so maxima of the horizontal excursion closer than ``0.4 x 2 pi / rate`` are fast ripple of
    a shallow modulation, not cycles.
    """
    state, params = traj.initial_state, theory_params(traj)  # a real spring's own frequencies
    n = float(invariants(envelopes_from_state(state.pos, state.vel, params.omega_R)).N)
    rate = math.hypot(params.kappa * math.sqrt(n), params.omega_Z - 2.0 * params.omega_R)
    if rate == 0.0:
        return 0.0
    return 0.4 * 2.0 * math.pi / rate


def measure_precession(traj: Trajectory, *, azimuth: str = "conic") -> PrecessionResult:
    """Precession per modulation cycle of ``traj``.

    Parameters
    ----------
    traj : Trajectory
        Any engine's trajectory; at least two modulation cycles long (else
        :class:`SwingSpringError` says how long it must be).
    azimuth : {"conic", "ellipse"}
        The azimuth source: the three-point conic fit of ``x, y`` (every engine), or the
        instantaneous ellipse of the envelopes (:data:`ENVELOPE_ENGINES`); check it before a
        run with :func:`check_azimuth_source`.

    Raises
    ------
    SwingSpringError
        Besides :func:`~swingspring_mj.measure._precession.precession`'s refusals (which include
        maxima closer than ``MIN_CYCLE_IN_PERIODS`` pendular periods: the ripple of a detuned
        spring, with its detuning in the message), a run shorter than ``MIN_CYCLES`` cycles.

    Warns
    -----
    DecayingMotionWarning
        The swing amplitude decays (:func:`precession_decay`): the step and cycle are record
        means of a trend.
    IrregularPrecessionWarning
        The steps scatter (:func:`irregularity`; for a decaying run, about their trend).
    AmbiguousSenseWarning
        The sampling did not follow a burst, so a step's sense is a guess
        (:func:`sense_ambiguity`).
    """
    if not isinstance(traj, Trajectory):  # was an AttributeError
        raise InputError(
            f"traj = {type(traj).__name__} is not a Trajectory; give the result of simulate(), "
            "read_trajectory(path) or trajectory_from_arrays(t, x, y)",
            parameter="traj",
        )
    check_azimuth_source(traj.engine, azimuth)
    if azimuth == "conic":
        az = None
    else:
        if traj.envelopes is None:
            raise InputError(_no_envelopes(traj.engine), parameter="azimuth")
        az = instantaneous_ellipse(traj.envelopes[:, 0], traj.envelopes[:, 1]).azimuth_rad
    omega_r, omega_z = linear_frequencies(traj)
    result = precession(
        traj.t,
        traj.x,
        traj.y,
        omega_R=omega_r,
        azimuth_rad=az,
        min_cycle_s=shortest_cycle_s(traj),
        omega_Z=omega_z,
    )
    # a run shorter than MIN_CYCLES cycles cannot show a step representative of the motion
    if traj.duration < MIN_CYCLES * result.modulation_period_s:
        raise InputError(
            f"no precession step can be measured: the run lasts {traj.duration:g} s, shorter "
            f"than {MIN_CYCLES} modulation cycles (cycle ~{result.modulation_period_s:.4g} s); "
            f"run for at least {RUN_CYCLES * result.modulation_period_s:.0f} s",
            parameter="duration",
        )
    irregular = irregularity(result, traj.engine)
    trend = precession_decay(traj, result)
    if trend.decaying:
        # a drift is not a scatter: irregular only if the steps scatter about their trend
        if irregular is not None and not _irregular_about_trend(result):
            irregular = None
        warnings.warn(
            decay_note(trend, result.precession_per_cycle_deg, result.modulation_period_s),
            DecayingMotionWarning,
            stacklevel=2,
        )
    if irregular is not None:
        warnings.warn(irregular, IrregularPrecessionWarning, stacklevel=2)
    ambiguous = sense_ambiguity(result, traj)
    if ambiguous is not None:
        warnings.warn(ambiguous, AmbiguousSenseWarning, stacklevel=2)
    return result


STEP_BRANCH = (
    "continuous: a step is the swing plane's whole turn between two plateaus (the azimuth, "
    "defined modulo 180 deg, unwrapped sample by sample), of any size and signed (+ from +x "
    "towards +y); the theory's steps are on the same branch; *_principal_deg is the step "
    "reduced modulo 180 deg into (-90, 90]; within 10 deg of +-90 deg the sense can be lost "
    "and *_alternative_deg gives the other sense (the principal value -+ 180 deg)"
)
"""The one branch convention of every step (``precession --json`` key ``step_branch``)."""


def step_branches(step_deg: float) -> tuple[float, float | None]:
    """The principal value of ``step_deg`` (modulo 180 deg, in ``(-90, 90]``) and, within
    ``AMBIGUOUS_STEP_MARGIN_DEG`` of +-90 deg, the turn of the other sense (``principal -+
    180``; else None): the :data:`STEP_BRANCH` convention. Near +-90 deg the two are the two
    candidate senses of the step (e.g. 85 and -95 deg)."""
    principal = _principal_deg(step_deg)
    if abs(abs(principal) - 90.0) > AMBIGUOUS_STEP_MARGIN_DEG:
        return principal, None
    return principal, principal - math.copysign(180.0, principal)


def precession_decay(traj: Trajectory, result: PrecessionResult) -> DecayTrend:
    """The decay of ``traj``'s swing amplitude and the trends of its steps and cycles
    (:func:`~swingspring_mj.measure._decay.decay_trend` at the plateau maxima of ``result``)."""
    amplitude = np.interp(result.plateau_times_s, traj.t, result.envelope)
    return decay_trend(result.plateau_times_s, amplitude, result.steps_deg)


def _irregular_about_trend(result: PrecessionResult) -> bool:
    """Whether the steps scatter about their straight-line trend by more than
    :func:`irregularity` allows about their mean."""
    turn = abs(_principal_deg(result.precession_per_cycle_deg))
    allowed = max(IRREGULAR_STEP_REL * turn, IRREGULAR_STEP_FLOOR_DEG)
    scatter = residual_scatter(result.steps_deg)
    return not math.isnan(scatter) and scatter > allowed


def _principal_deg(angle_deg: float) -> float:
    """``angle_deg`` reduced modulo 180 into ``(-90, 90]``: the smallest equivalent turn."""
    return 90.0 - (90.0 - angle_deg) % 180.0


def irregularity(result: PrecessionResult, engine: str) -> str | None:
    """Why the mean step of ``result`` does not characterise the motion, or None.

    The one rule of :func:`measure_precession` and the studies (the text of
    :class:`IrregularPrecessionWarning`): with two steps or more, their sample standard
    deviation exceeds :data:`IRREGULAR_STEP_REL` times the principal value of the mean step,
    or :data:`IRREGULAR_STEP_FLOOR_DEG` for steps near zero, whichever is larger. (The other
    rule, the floor of ``MIN_CYCLE_IN_PERIODS`` pendular periods for a cycle, is enforced by the
    measurement itself.)
    """
    if result.n_cycles < 2:
        return None
    turn = abs(_principal_deg(result.precession_per_cycle_deg))
    allowed = max(IRREGULAR_STEP_REL * turn, IRREGULAR_STEP_FLOOR_DEG)
    if result.step_std_deg > allowed:
        return (
            f"the precession steps of the {engine} run scatter by "
            f"{result.step_std_deg:.3g} deg (mean {result.precession_per_cycle_deg:.4g} deg over "
            f"{result.n_cycles} cycles of {result.modulation_period_s:.4g} s), more than "
            f"{IRREGULAR_STEP_REL:g} of the mean turn (or {IRREGULAR_STEP_FLOOR_DEG:g} deg): the "
            "motion is not a regular stepwise precession (shallow or irregular modulation), so "
            "the mean step does not characterise it"
        )
    return None


def _burst_width_s(traj: Trajectory) -> float | None:
    """The width of the precession burst of ``traj``, s, from the closed form, for the engines
    whose motion it is (``modulation``, ``closed-form`` at resonance); None otherwise (the full
    motion's bursts differ: near ``H = 0`` its effective ``H`` is not the first order's)."""
    if traj.engine not in ("modulation", "closed-form"):
        return None
    if not traj.params.is_resonant(RESONANCE_RTOL):
        return None
    try:
        sol = closed_form_solution(traj.initial_state, traj.params)
    except SwingSpringError:
        return None
    width = sol.precession_burst_width_s
    return float(width) if math.isfinite(width) else None


def sense_ambiguity(result: PrecessionResult, traj: Trajectory) -> str | None:
    """Why the sense of some steps of ``result`` is a guess, or None.

    The swing plane turns in a burst near each minimum of the swing envelope; its azimuth is
    defined modulo 180 degrees, so a turn ``d`` and ``d -+ 180`` look alike and, for steps near
    90 degrees (orbits passing close to a circular swing, ``H -> 0``; principal value within
    :data:`~swingspring_mj.measure._precession.AMBIGUOUS_STEP_MARGIN_DEG` of 90), the sense is
    only known if the burst was followed:

    * by the sampling: the azimuth changes by at most
      :data:`~swingspring_mj.measure._precession.AMBIGUOUS_JUMP_DEG` between accepted samples;
    * by the azimuth source: the path ``x, y`` (conic fit) does not carry the sense of a burst
      shorter than :data:`~swingspring_mj.measure._precession.MIN_BURST_IN_PERIODS` pendular
      periods, whatever the sampling; the envelopes' instantaneous ellipse does, sampled at a
      quarter of the burst.

    The burst's width is the closed form's (:attr:`ClosedFormSolution.precession_burst_width_s`)
    on the engines whose motion it is; elsewhere the sampling criterion alone applies. The
    message says what sampling (or azimuth source) would resolve it; the text of
    :class:`AmbiguousSenseWarning`.
    """
    steps = np.asarray(result.steps_deg, dtype=float)
    jumps = np.asarray(result.azimuth_largest_jump_deg, dtype=float)
    off90 = np.array([90.0 - abs(_principal_deg(float(v))) for v in steps])
    near = off90 < AMBIGUOUS_STEP_MARGIN_DEG
    if not near.any():
        return None
    dt = float(traj.t[1] - traj.t[0])
    period = traj.params.period_R
    width = _burst_width_s(traj)
    conic = result.azimuth_source == "conic"
    too_fast = width is not None and conic and width < MIN_BURST_IN_PERIODS * period
    unsampled = jumps > AMBIGUOUS_JUMP_DEG
    bad = np.flatnonzero(near & (unsampled | too_fast))
    if bad.size == 0:
        return None
    listed = ", ".join(f"{steps[i]:+.4g}" for i in bad[:4]) + (", ..." if bad.size > 4 else "")
    text = (
        f"the sense of {bad.size} of the {result.n_cycles} precession steps of the "
        f"{traj.engine} run is ambiguous (steps {listed} deg, within "
        f"{off90[bad].min():.2g} deg of 90): the swing plane turns through a nearly circular "
        "swing in a burst near the minimum of the swing envelope, and its azimuth is defined "
        "modulo 180 deg, so a turn of d and one of d -+ 180 deg look alike"
    )
    if width == 0.0:
        return (
            f"{text}; here H = 0: the orbit passes through a circular swing, the turn is "
            "instantaneous and its sense is undefined (for H -> 0+- it is the sign of J H: "
            "the theory's +-90 deg)"
        )
    if too_fast:
        return (
            f"{text}; the burst lasts about {width:.3g} s (the closed form's width at half "
            f"maximum of the precession rate), under {MIN_BURST_IN_PERIODS:.2g} of a pendular "
            f"period ({period:.3g} s): the path x, y does not carry the sense of so fast a turn "
            "at any sampling; take the azimuth source 'ellipse' (the envelopes) sampled at "
            f"most every {width / 4.0:.3g} s, or the theory's sense (the sign of J H)"
        )
    # a Lorentzian burst of width w (at half maximum) turning by 90 degrees peaks at 1/w rad/s:
    # sampling every w/4 follows it at <= 15 degrees per sample
    if width:
        advice = f"at most every {width / 4.0:.3g} s (a quarter of the burst's {width:.3g} s)"
    else:
        # from the data: a turn of |step| at <= the largest jump per sample spans at least
        # |step| / jump samples, and the sampling saw no more than that: an upper bound
        bound = max(abs(float(steps[i])) / float(jumps[i]) for i in bad) * dt
        advice = (
            f"more finely around it: it lasts at most about {bound:.3g} s (the step over the "
            f"largest turn per sample), so start below {bound / 10.0:.3g} s"
        )
    return (
        f"{text}; the sampling ({dt:g} s) did not follow the burst (the azimuth turns by up "
        f"to {jumps[bad].max():.3g} deg between accepted samples): sample {advice}, until it "
        f"turns by less than {AMBIGUOUS_JUMP_DEG:g} deg between samples"
    )


EQUIVALENT_POINT_MASS = (
    "equivalent point mass: the bob's mass m on a massless spring at the real spring's length l "
    "(pivot to bob centre at rest) with its own swing and bounce frequencies (effective gravity "
    "g = omega_R^2 l, k = m omega_Z^2)"
)
"""What the theory beside a real spring is (``precession --json`` ``theory_model``)."""


def swing_length(params: SpringParams, options: Any = None) -> float:
    """The length the theory beside a real spring takes, m: ``sqrt(l^2 + rho^2)``.

    ``l`` is the true pivot-to-bob-centre distance at rest and ``rho^2 = I / m`` the bob's own
    rotational inertia about a horizontal axis through its centre per unit mass (0 for a point
    bob: then exactly ``l``). The bob's rotation adds ``m rho^2`` to the swing's inertia but not
    to the centrifugal pull on the spring, so the swing-to-bounce coupling is that of the length
    ``l`` and the bounce-to-swing coupling that of ``(l^2 + rho^2) / l``; the modulation rate
    goes with their geometric mean. (Tuned bobs on a massless coil, 600 s: 0.1 and 0.2 m
    spheres, period +0.021 % and +0.089 % off the chain; at ``l`` itself -0.18 % and -0.70 %.)
    """
    if options is None or getattr(options, "bob_radius_m", 0.0) == 0.0:
        return params.l
    rho2 = float(options.bob_inertia(params.m)[0]) / params.m
    return math.sqrt(params.l**2 + rho2)


def theory_params(traj: Trajectory) -> SpringParams:
    """The point-mass spring the theory beside ``traj`` describes.

    For the point mass, ``traj.params``. For a real spring (its run records its own
    small-oscillation frequencies, :func:`linear_frequencies`), the :data:`EQUIVALENT_POINT_MASS`:
    the paper's theory has no coil, no finite bob and no losses, and the point mass of the same
    ``m, l, k`` swings and bounces at other frequencies (a re-tuned massive coil would look
    detuned by several per cent), so the theory is taken at the frequencies the spring has and
    at its true length (:meth:`SpringParams.with_frequencies`: the coupling scales as ``1 / l``;
    a point mass of length ``g / omega_R^2`` would get the modulation period 1.5-5.8 % short
    for a coil of 0.1-0.5 times the bob's mass).
    """
    omega_r, omega_z = linear_frequencies(traj)
    params = traj.params
    if (omega_r, omega_z) == (params.omega_R, params.omega_Z):
        return params
    spring = (traj.settings or {}).get("spring_options")
    options = None
    if spring is not None:
        from swingspring_mj.core.real_spring.options import SpringOptions

        options = SpringOptions(**spring)
    return params.with_frequencies(omega_r, omega_z, length=swing_length(params, options))


def theory_prediction(traj: Trajectory) -> dict[str, Any]:
    """The theory beside a measurement of ``traj`` (of :func:`theory_params`): the first-order
    closed form (:func:`closed_form_prediction`: ``modulation_period_s``,
    ``precession_per_cycle_deg``, ``precession_per_cycle_sense_defined``), the second-order
    theory (:func:`second_order_entries`: the period and step with ``second_order_``) and their
    error estimates and domain (:func:`theory_domain_entries`; the first-order errors are None
    where the closed form gives no value)."""
    return theory_entries(traj.initial_state, theory_params(traj))


def _ratio(final: float, initial: float) -> float:
    return math.nan if initial == 0 else float(final / initial)


def _max_rel_drift(series: np.ndarray) -> float:
    return float(np.max(np.abs(series - series[0])) / abs(series[0])) if series[0] else math.nan


def conservation_ratios(traj: Trajectory) -> dict[str, float]:
    """How well ``traj`` keeps its conserved quantities; NaN where a ratio is undefined.

    Returns
    -------
    dict of str to float
        ``energy_ratio`` and ``angular_momentum_ratio``: final / initial value (the engine's
        ``energy_kind``, the vertical angular momentum); ``energy_max_rel_drift`` and
        ``angular_momentum_max_rel_drift``: ``max |q(t) - q(0)| / |q(0)|`` over the run;
        ``H_ratio`` (detuning-corrected), ``J_ratio``, ``N_ratio``: final / initial invariant
        of the envelopes (NaN for engines without envelopes). All dimensionless.
    """
    e, h = traj.energy, traj.angular_momentum
    out = {
        "energy_ratio": _ratio(e[-1], e[0]),
        "energy_max_rel_drift": _max_rel_drift(e),
        "angular_momentum_ratio": _ratio(h[-1], h[0]),
        "angular_momentum_max_rel_drift": _max_rel_drift(h),
        "H_ratio": math.nan,
        "J_ratio": math.nan,
        "N_ratio": math.nan,
    }
    if traj.envelopes is not None:
        inv = invariants(traj.envelopes)
        h_eff = effective_H(traj.envelopes, traj.params)
        out.update(
            H_ratio=_ratio(h_eff[-1], h_eff[0]),
            J_ratio=_ratio(inv.J[-1], inv.J[0]),
            N_ratio=_ratio(inv.N[-1], inv.N[0]),
        )
    return out


def _or_none(value: float) -> float | None:
    return None if math.isnan(value) else value


def precession_report(traj: Trajectory, result: PrecessionResult) -> dict[str, Any]:
    """The ``precession --json`` object for ``traj`` and its measured ``result``."""
    for name, value, kind, fix in (
        ("traj", traj, Trajectory, "the result of simulate() or read_any()"),
        ("result", result, PrecessionResult, "measure_precession(traj)"),
    ):
        if not isinstance(value, kind):
            raise InputError(
                f"{name} = {type(value).__name__} is not a {kind.__name__}; give {fix}",
                parameter=name,
            )
    params = traj.params
    state = traj.initial_state
    theory = theory_params(traj)
    env0 = envelopes_from_state(state.pos, state.vel, theory.omega_R)
    inv0 = invariants(env0)
    ratios = conservation_ratios(traj)
    conservation = None
    if traj.engine == "modulation2" and traj.envelopes is not None:
        # the second-order equations keep N, J and their own K, not the first-order H
        from swingspring_mj.theory._normal_form2 import conserved_quantities

        cq = conserved_quantities(traj.envelopes, traj.params)
        conservation = {k: _or_none(_ratio(v[-1], v[0])) for k, v in cq.items()}
    elif traj.envelopes is not None:
        conservation = {q: _or_none(ratios[f"{q}_ratio"]) for q in ("H", "J", "N")}
    real = theory is not params  # a real spring: the theory is its equivalent point mass
    principal, alternative = step_branches(result.precession_per_cycle_deg)
    extra = {}
    if real:
        extra = {
            "theory_model": EQUIVALENT_POINT_MASS,
            "theory_params": theory.as_dict(),
            "real_spring_frequencies": {
                "swing_rad_s": theory.omega_R,
                "bounce_rad_s": theory.omega_Z,
                "tuning": theory.tuning,
            },
        }
    return {
        "engine": traj.engine,
        "ic": [*state.pos, *state.vel],
        "params": params.as_dict(),
        "derived": params.derived(),
        "duration_s": traj.duration,
        "sample_dt_s": float(traj.t[1] - traj.t[0]),
        "invariants": inv0.as_dict(),
        "modulation_period_s": result.modulation_period_s,
        "precession_per_cycle_deg": result.precession_per_cycle_deg,
        "precession_step_std_deg": None if math.isnan(result.step_std_deg) else result.step_std_deg,
        "precession_steps_deg": [float(v) for v in result.steps_deg],
        "cycles": result.n_cycles,
        "azimuth_total_deg": result.total_change_deg,
        "azimuth_series_change_deg": result.series_change_deg,
        "plateau_times_s": [float(v) for v in result.plateau_times_s],
        "plateau_azimuth_deg": [float(v) for v in result.plateau_azimuth_deg],
        "azimuth_largest_jump_deg": [float(v) for v in result.azimuth_largest_jump_deg],
        "degenerate_triples_bridged": result.n_bridged,
        "azimuth_source": result.azimuth_source,
        "conservation": conservation,
        "energy_conservation": {
            "energy": _or_none(ratios["energy_ratio"]),
            "angular_momentum": _or_none(ratios["angular_momentum_ratio"]),
            "energy_kind": traj.energy_kind,
        },
        "theory": theory_prediction(traj),
        # the swing amplitude's decay and the trends of step and cycle (issue 20): with decay,
        # the period and step above are record means
        "decay": precession_decay(traj, result).as_dict(),
        # one branch convention for every step (issue 20)
        "step_branch": STEP_BRANCH,
        "precession_per_cycle_principal_deg": principal,
        "precession_per_cycle_alternative_deg": alternative,
        **extra,
    }
