"""The ``swingspring precession`` command: measure the stepwise precession per modulation cycle."""

from __future__ import annotations

import argparse
import time

from swingspring_mj.cli._common import (
    add_engine,
    add_params,
    add_run,
    dumps,
    note_duration,
    run_settings,
)
from swingspring_mj.cli._model_file import add_model_option, file_report, run_spring
from swingspring_mj.cli._spring_options import add_spring_options
from swingspring_mj.core._errors import InputError

HELP = "measure the stepwise precession per modulation cycle"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("precession", help=HELP, description=HELP)
    add_engine(p)
    add_run(p)
    add_params(p)
    add_spring_options(p)
    add_model_option(p)
    p.add_argument(
        "--azimuth",
        choices=("conic", "ellipse"),
        default="conic",
        help="azimuth from the three-point conic fit of x, y (any engine; default) "
        "or the instantaneous ellipse of the envelopes (modulation, closed-form)",
    )
    p.add_argument(
        "--trajectory",
        action="store_true",
        help="closed-form: evaluate its motion over --duration s and measure it like the other "
        "engines (default: the period and the step from the invariants, no trajectory)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _formula(args: argparse.Namespace, start: float) -> int:
    """``--engine closed-form`` without ``--trajectory``: the modulation period and the step
    from the invariants of the initial state (complete elliptic integrals), and the
    second-order theory beside them; microseconds of work, no trajectory and no fit."""
    from swingspring_mj.core._envelopes import (
        envelopes_from_state,
        invariants,
        warn_if_large_amplitude,
    )
    from swingspring_mj.theory._closed_form_engine import check_resonant
    from swingspring_mj.theory._prediction import theory_entries

    _refuse_run_flags(args)
    spring = run_spring(args)
    state, params = spring.state, spring.params
    check_resonant(params)  # the refusals of the closed-form engine, before any work
    state.check_for(params)
    env0 = envelopes_from_state(state.pos, state.vel, params.omega_R)
    warn_if_large_amplitude(env0, params, "closed-form")
    theory = first = theory_entries(state, params)
    inv = invariants(env0).as_dict()
    report = {
        "engine": "closed-form",
        "method": "formula",
        "ic": [*state.pos, *state.vel],
        "params": params.as_dict(),
        "derived": params.derived(),
        "invariants": inv,
        "modulation_period_s": first["modulation_period_s"],
        "precession_per_cycle_deg": first["precession_per_cycle_deg"],
        "precession_per_cycle_sense_defined": first["precession_per_cycle_sense_defined"],
        "theory": theory,
        "wall_time_s": time.perf_counter() - start,
    }
    if spring.model_file is not None:
        report["model_file"] = file_report(args, spring.model_file, "closed-form")
    if args.json:
        print(dumps(report))
        return 0
    print(
        "engine                 closed-form  (the formula: period and step from the invariants; "
        "--trajectory evaluates the motion and measures it)"
    )
    print(
        f"invariants             H = {inv['H']:.4g} m^3, J = {inv['J']:.4g} m^2, "
        f"N = {inv['N']:.4g} m^2"
    )
    period, step = first["modulation_period_s"], first["precession_per_cycle_deg"]
    if period is None or step is None:
        print("modulation period      infinite (no modulation cycle: no step to report)")
    else:
        print(f"modulation period      {period:.4f} s (closed form){_error(theory, '', 's')}")
        print(
            f"precession per cycle   {step:+.5f} deg (closed form, Lynch's Theta)"
            f"{_error(theory, '', 'deg')}"
        )
    if first["precession_per_cycle_sense_defined"] is False:
        print(
            f"{'':<22} (H = 0: the orbit passes through a circular swing once per cycle and "
            "turns there by a right angle; its sense, the sign of J H as H -> 0, is "
            "undefined at H = 0: +-90 deg)"
        )
    period2 = theory["second_order_modulation_period_s"]
    step2 = theory["second_order_precession_per_cycle_deg"]
    if period2 is not None and step2 is not None:
        err_t = theory["second_order_modulation_period_error_s"]
        err_s = theory["second_order_precession_per_cycle_error_deg"]
        error = (
            ""
            if err_t is None or err_s is None
            else f" (estimated error +-{err_t:.2g} s, +-{err_s:.2g} deg)"
        )
        print(f"{'second-order theory':<22} {period2:.4f} s, {step2:+.5f} deg per cycle{error}")
    for text in theory["domain_warnings"]:
        print(f"{'theory domain':<22} {text}")
    return 0


def _refuse_run_flags(args: argparse.Namespace) -> None:
    """The formula evaluates no trajectory: a run's ``--dt``, ``--duration``, ``--sample-dt``
    or ``--allow-long`` given beside it would be ignored, so they are refused by name."""
    from swingspring_mj.core._schema import RunSettings

    default = RunSettings()
    given = [
        flag
        for flag, value, unset in (
            ("--dt", args.dt, default.dt),
            ("--duration", args.duration, default.duration),
            ("--sample-dt", args.sample_dt, default.sample_dt),
            ("--allow-long", args.allow_long, default.allow_long),
        )
        if value != unset
    ]
    if not given:
        return
    named = " and ".join(given)
    if "--dt" in given:
        raise InputError(
            "--dt is a time step, and the closed form has none: without --trajectory its "
            "period and step come from the invariants of the initial state, with it its "
            f"solution is evaluated at the sample times; drop {named}"
        )
    raise InputError(
        f"{named} {'sets' if len(given) == 1 else 'set'} the run of a trajectory, and "
        "--engine closed-form evaluates none: its period and step come from the invariants "
        "of the initial state; add --trajectory to evaluate its motion over --duration and "
        f"measure it, or drop {named}"
    )


def _error(theory: dict, prefix: str, unit: str) -> str:
    """`` (estimated error +-x UNIT)`` of one order's period (``s``) or step (``deg``)."""
    key = (
        f"{prefix}modulation_period_error_s"
        if unit == "s"
        else (f"{prefix}precession_per_cycle_error_deg")
    )
    value = theory.get(key)
    return "" if value is None else f" (estimated error +-{value:.2g} {unit})"


def run(args: argparse.Namespace) -> int:
    if args.engine == "closed-form" and not args.trajectory:
        return _formula(args, time.perf_counter())
    from swingspring_mj._engines import simulate
    from swingspring_mj.measure._measure import (
        check_azimuth_source,
        measure_precession,
        precession_report,
    )
    from swingspring_mj.measure._precession import check_sampling_interval

    spring = run_spring(args)
    options = spring.options
    check_azimuth_source(args.engine, args.azimuth)  # before the run, not after it
    if options is None and spring.model_file is None:
        # the point mass swings at omega_R: a sampling the measurement refuses, before the run
        check_sampling_interval(args.sample_dt, spring.params.omega_R)
    start = time.perf_counter()
    traj = simulate(args.engine, spring.state, spring.params, **run_settings(args), **spring.kwargs)
    note_duration(args)
    result = measure_precession(traj, azimuth=args.azimuth)
    report = precession_report(traj, result)
    report["wall_time_s"] = time.perf_counter() - start
    if options is not None:  # the point-mass report keeps its keys unchanged
        report["spring_options"] = options.as_dict()
    if "coil_model" in (traj.settings or {}):  # the coil built (auto's choice resolved)
        report["coil_model"] = traj.settings["coil_model"]
    mf = spring.model_file
    if mf is not None:
        report["model_file"] = file_report(args, mf, args.engine)
    if args.json:
        print(dumps(report))
        return 0
    inv = report["invariants"]
    theory = report["theory"]
    print(
        f"engine                 {traj.engine}  ({traj.duration:g} s, sampled every "
        f"{report['sample_dt_s']:g} s; azimuth from the {result.azimuth_source} fit)"
    )
    if mf is not None:
        info = report["model_file"]
        print(
            f"model file             {mf.path} ({info['description']}; runs "
            f"{info['engine_runs']}; from {info['start']})"
        )
    print(
        f"invariants             H = {inv['H']:.4g} m^3, J = {inv['J']:.4g} m^2, "
        f"N = {inv['N']:.4g} m^2"
    )
    real = report.get("real_spring_frequencies")
    if real is not None:
        print(
            f"real spring            swing {real['swing_rad_s']:.6g} rad/s, bounce "
            f"{real['bounce_rad_s']:.6g} rad/s, tuning {real['tuning']:.6g} (linearised "
            "MuJoCo model); the theory below is the equivalent point mass (the true l, "
            "g = omega_R^2 l, k = m omega_Z^2)"
        )
    decay = report["decay"]
    mean = " (measured; record mean of a decaying run)" if decay["decaying"] else " (measured)"
    print(f"modulation period      {result.modulation_period_s:.4f} s{mean}")
    print(f"precession per cycle   {result.precession_per_cycle_deg:+.5f} deg{mean}")
    principal = report["precession_per_cycle_principal_deg"]
    other = report["precession_per_cycle_alternative_deg"]
    if other is not None or abs(principal - result.precession_per_cycle_deg) > 1e-9:
        both = "" if other is None else f", or {other:+.5f} deg in the other sense"
        print(
            f"{'':<22} (the whole turn; modulo 180 deg {principal:+.5f} deg{both}; theory on "
            "the same branch)"
        )
    for label, prefix in (("first-order theory", ""), ("second-order theory", "second_order_")):
        period = theory[f"{prefix}modulation_period_s"]
        step = theory[f"{prefix}precession_per_cycle_deg"]
        if period is not None and step is not None:
            err_t = theory[f"{prefix}modulation_period_error_s"]
            err_s = theory[f"{prefix}precession_per_cycle_error_deg"]
            error = (
                ""
                if err_t is None or err_s is None
                else f" (estimated error +-{err_t:.2g} s, +-{err_s:.2g} deg)"
            )
            print(f"{label:<22} {period:.4f} s, {step:+.5f} deg per cycle{error}")
        if not prefix and theory["precession_per_cycle_sense_defined"] is False:
            print(
                f"{'':<22} (H = 0: the orbit passes through a circular swing once per cycle and "
                "turns there by a right angle; its sense, the sign of J H as H -> 0, is "
                "undefined at H = 0: +-90 deg)"
            )
    for text in theory["domain_warnings"]:
        print(f"{'theory domain':<22} {text}")
    print(f"cycles                 {result.n_cycles}")
    if decay["decaying"]:
        tau, tau_err = decay["decay_time_s"], decay["decay_time_stderr_s"]

        def trend(key: str, unit: str) -> str:
            value, err = decay[f"{key}_slope_{unit}"], decay[f"{key}_slope_stderr_{unit}"]
            return "n/a" if value is None else f"{value:+.3g} +- {err:.2g}"

        print(
            f"decay                  swing amplitude to {decay['amplitude_ratio']:.3g} of its "
            f"first maximum, decay time {tau:.4g} +- {tau_err:.2g} s; cycle length "
            f"{trend('cycle', 's_per_cycle')} s per cycle, step {trend('step', 'deg_per_cycle')} "
            "deg per cycle"
        )
    print(
        f"azimuth change         {result.total_change_deg:+.4f} deg between the first and "
        f"last plateau ({result.series_change_deg:+.4f} deg over the whole run)"
    )
    print(f"degenerate triples     {result.n_bridged} bridged")
    print()
    print("  cycle   plateau time (s)   azimuth (deg)   step (deg)")
    steps = [float("nan"), *result.steps_deg]
    for i, (tp, az) in enumerate(
        zip(result.plateau_times_s, result.plateau_azimuth_deg, strict=True)
    ):
        step = "" if i == 0 else f"{steps[i]:+12.5f}"
        print(f"  {i:5d}   {tp:16.3f}   {az:13.5f}   {step}")
    cons = report["conservation"]
    if cons is not None:
        print()
        print(
            "conservation (final / initial): "
            + ", ".join(f"{k} {v:.12f}" for k, v in cons.items() if v is not None)
        )
    return 0
