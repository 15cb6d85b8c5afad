"""The ``swingspring measure FILE`` command: the precession per cycle of a stored or tracked
trajectory file (the project's own runs or a filmed spring's tracked bob)."""

from __future__ import annotations

import argparse
import json
import sys

from swingspring_mj.cli._common import add_flags
from swingspring_mj.core._errors import InputError
from swingspring_mj.core._params import SpringParams
from swingspring_mj.measure._units import LENGTH_UNITS, METHODS, TIME_UNITS

#: Gravity assumed when only ``--length`` is given, m/s^2.
STANDARD_GRAVITY = 9.81


def _check_params(args: argparse.Namespace) -> SpringParams | None:
    if args.length is None:
        if any(v is not None for v in (args.gravity, args.stiffness, args.mass)):
            raise InputError(
                "--gravity, --stiffness and --mass check the data only together with --length "
                "(the equilibrium length, m); add --length"
            )
        return None
    g = STANDARD_GRAVITY if args.gravity is None else args.gravity
    m = 1.0 if args.mass is None else args.mass
    k = 4.0 * m * g / args.length if args.stiffness is None else args.stiffness
    return SpringParams(m=m, l=args.length, g=g, k=k)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``measure`` sub-command to the ``swingspring`` parser."""
    p = subparsers.add_parser(
        "measure",
        help="measure the precession per cycle of a stored or tracked trajectory file",
        description="Precession per modulation cycle, modulation period and their standard "
        "errors of a trajectory file: the project's .npz/.csv or any CSV/TSV table with a "
        "header (e.g. a Tracker or OpenCV export of a filmed spring; x-y only is fine).",
    )
    add_flags(p, columns="--columns", units="--units", time_units="--time-units", method="--method")
    p.add_argument("file", metavar="FILE", help=".npz, .csv, .tsv or .txt table")
    p.add_argument(
        "--columns",
        metavar="T,X,Y[,Z]",
        help="the file's names (or 1-based numbers) of the time and position columns",
    )
    p.add_argument("--units", choices=tuple(LENGTH_UNITS), help="position unit (m)")
    p.add_argument("--time-units", choices=tuple(TIME_UNITS), help="time unit (s)")
    p.add_argument(
        "--method",
        choices=METHODS,
        default="auto",
        help="windowed least squares (data), the paper's three-point conic fit, or auto: conic "
        "for clean uniformly and densely sampled series, windowed otherwise (auto)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE", help="figure: .png, .pdf or .svg")
    p.add_argument("--force", action="store_true", help="overwrite an existing --plot file")
    g = p.add_argument_group("spring parameters to check the data against (optional)")
    g.add_argument("--length", type=float, metavar="L", help="equilibrium length, m")
    g.add_argument("--gravity", type=float, metavar="G", help="gravity, m/s^2 (9.81)")
    g.add_argument("--stiffness", type=float, metavar="K", help="spring constant, N/m")
    g.add_argument("--mass", type=float, metavar="M", help="bob mass, kg")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``swingspring measure``; returns the exit status (errors raise SwingSpringError)."""
    from swingspring_mj.measure._files import measure_file

    params = _check_params(args)
    if args.plot:
        from swingspring_mj.core._io import check_output_path
        from swingspring_mj.measure._tracked_plot import PLOT_EXTENSIONS

        check_output_path(args.plot, force=args.force, extensions=PLOT_EXTENSIONS)
    result = measure_file(
        args.file,
        columns=args.columns,
        units=args.units,
        time_units=args.time_units,
        method=args.method,
        params=params,
        warn=False,
    )
    if args.plot:
        from swingspring_mj.measure._tracked_plot import plot_tracked

        plot_tracked(result, args.plot, force=args.force, title=str(args.file))
    if args.json:
        print(json.dumps(result.as_dict(), indent=2))
    else:
        print(result.table())
        if args.plot:
            print(f"\nwrote {args.plot}")
    for w in result.warnings if args.json else ():
        print(f"swingspring: warning: {w}", file=sys.stderr)
    return 0
