"""The ``swingspring compare`` command: every engine from one state against mujoco."""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING

from swingspring_mj.cli._common import add_params, add_run, dumps, params_from, state_from
from swingspring_mj.cli._model_file import add_model_option, file_state, model_file_from
from swingspring_mj.cli._spring_options import add_spring_options, spring_options_from

if TYPE_CHECKING:
    from swingspring_mj.analysis.compare import CompareResult


def _fmt(value: float | None, spec: str) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return format(value, spec)


def print_table(
    comparison: CompareResult, duration: float, sample_dt: float, options=None, model_file=None
) -> None:
    ref = comparison.reference
    print(
        f"engines compared over {duration:g} s (sampled every {sample_dt:g} s); errors against "
        f"{ref}; azimuth from the conic fit"
    )
    header = (
        f"{'engine':<12} {'period (s)':>11} {'step (deg)':>11} {'std (deg)':>9} {'cycles':>6} "
        f"{'total (deg)':>11} {'max |dr| (m)':>12} {'final |dr|':>10} {'max daz (deg)':>13} "
        f"{'wall (s)':>8}"
    )
    print(header)
    print("-" * len(header))
    notes = []
    for name, c in comparison.engines.items():
        if c.skipped is not None:
            print(f"{name:<12} skipped")
            notes.append(f"{name}: skipped, {c.skipped}")
            continue
        if c.report is None:
            print(f"{name:<12} failed")
            notes.append(f"{name}: {c.error}")
            continue
        r = c.report
        print(
            f"{name:<12} {_fmt(r['modulation_period_s'], '11.4f')} "
            f"{_fmt(r['precession_per_cycle_deg'], '+11.5f')} "
            f"{_fmt(r['precession_step_std_deg'], '9.2g')} {r['cycles']:>6d} "
            f"{_fmt(r['azimuth_total_deg'], '+11.4f')} "
            f"{_fmt(r.get('max_position_error_m'), '12.3e')} "
            f"{_fmt(r.get('final_position_error_m'), '10.3e')} "
            f"{_fmt(r.get('max_azimuth_error_deg'), '13.4g')} {r['wall_time_s']:8.2f}"
        )
    theory = next((c.report["theory"] for c in comparison.engines.values() if c.report), None)
    if theory and theory["modulation_period_s"] is not None:
        print(
            f"{'theory':<12} {theory['modulation_period_s']:11.4f} "
            f"{theory['precession_per_cycle_deg']:+11.5f}   (closed-form period, Lynch's Theta"
            + _error(theory, "")
            + ")"
        )
    if theory and theory["second_order_modulation_period_s"] is not None:
        print(
            f"{'2nd order':<12} {theory['second_order_modulation_period_s']:11.4f} "
            f"{theory['second_order_precession_per_cycle_deg']:+11.5f}   (second-order theory"
            + _error(theory, "second_order_")
            + ")"
        )
    if theory:
        notes.extend(f"theory domain: {text}" for text in theory["domain_warnings"])
    if ref not in comparison.engines or comparison.engines[ref].trajectory is None:
        notes.append(f"no {ref} run: errors against {ref} are not available")
    if options is not None:
        notes.append(
            f"mujoco runs the real spring ({options.describe()}); the other engines model its "
            "equivalent point mass (the bob on a massless spring at the real spring's length "
            "with its own swing and bounce frequencies), so their errors are what the coil, the "
            "bob's size and the losses do beyond the frequencies"
        )
    if model_file is not None:
        other = (
            "its equivalent point mass (the true l, the file's own swing and bounce frequencies)"
            if model_file.is_real
            else "the same point mass"
        )
        losses = " without its losses" if model_file.lossy else ""
        notes.append(
            f"mujoco runs the model file {model_file.path} ({model_file.describe()}); the other "
            f"engines {other}{losses}"
        )
    for note in notes:
        print(f"note: {note}")


def _error(theory: dict, prefix: str) -> str:
    """``; estimated error +-dT s, +-dstep deg`` of one order of the theory, or nothing."""
    err_t = theory.get(f"{prefix}modulation_period_error_s")
    err_s = theory.get(f"{prefix}precession_per_cycle_error_deg")
    if err_t is None or err_s is None:
        return ""
    return f"; estimated error +-{err_t:.2g} s, +-{err_s:.2g} deg"


def run(args: argparse.Namespace) -> int:
    """The ``compare`` command."""
    from swingspring_mj.analysis.compare import (
        PLOT_EXTENSIONS,
        compare_engines,
        comparison_figure,
        write_figure,
    )

    if args.plot is not None:
        from swingspring_mj.core._io import check_output_path

        check_output_path(args.plot, force=args.force, extensions=PLOT_EXTENSIONS, parameter="plot")
    model_file = model_file_from(args)
    if model_file is None:
        options = spring_options_from(args)
        options = None if options.is_point_mass else options
        state, params = state_from(args), params_from(args)
    else:
        options, params = None, model_file.params
        state = file_state(args, model_file)
    comparison = compare_engines(
        state,
        params,
        duration=args.duration,
        sample_dt=args.sample_dt,
        dt=args.dt,
        engines=tuple(args.engines) if args.engines else None,
        allow_long=args.allow_long,
        options=options,
        model_file=model_file,
    )
    if args.plot is not None:
        path = write_figure(comparison_figure(comparison), args.plot, force=args.force)
    if args.json:
        print(dumps(comparison.as_json()))
    else:
        print_table(comparison, args.duration, args.sample_dt, options, model_file)
        if args.plot is not None:
            print(f"wrote {path}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``compare`` sub-command to the ``swingspring`` parser."""
    from swingspring_mj._engines import ENGINES

    p = subparsers.add_parser(
        "compare",
        help="run every engine from one state and compare them with mujoco",
        description="Run the engines from one initial state (closed-form only at resonance), "
        "measure each one's precession per modulation cycle and its position and azimuth error "
        "against mujoco. With the real-spring options (--spring-mass, --bob-radius, --air, "
        "...) mujoco runs the real spring and the other engines its equivalent point mass "
        "(at the real spring's length, with its own swing and bounce frequencies).",
    )
    p.add_argument(
        "--engines",
        nargs="+",
        choices=ENGINES,
        metavar="ENGINE",
        help=f"engines to run (default all: {' '.join(ENGINES)})",
    )
    add_run(p)
    add_params(p)
    add_spring_options(p)
    add_model_option(p)
    p.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object keyed by engine (the precession --json keys plus the errors)",
    )
    p.add_argument(
        "--plot",
        metavar="FILE",
        help="write a figure of the azimuths and errors against time (.png, .pdf, .svg)",
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing --plot file")
    p.set_defaults(func=run)
