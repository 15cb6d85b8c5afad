"""The ``swingspring measure FILE`` command: the precession per cycle of a stored or tracked
trajectory file (the project's own runs or a filmed spring's tracked bob).

``--sample`` measures the tracked sample shipped inside the package (package data of
``swingspring_mj.analysis``, the repository's ``analysis/data/tracked_sample.csv``) and
``--write-sample FILE`` copies it out, so both work from a wheel, in any folder.
"""

from __future__ import annotations

import argparse
import json
import sys
from importlib import resources
from pathlib import Path

from swingspring_mj.cli._common import add_flags
from swingspring_mj.core._errors import InputError
from swingspring_mj.core._params import SpringParams
from swingspring_mj.measure._units import LENGTH_UNITS, METHODS, TIME_UNITS

#: Gravity assumed when only ``--length`` is given, m/s^2.
STANDARD_GRAVITY = 9.81

#: The shipped sample's name and position unit (its times are in s).
SAMPLE_NAME = "tracked_sample.csv"
SAMPLE_UNITS = "mm"


def sample_path() -> Path:
    """The shipped tracked sample (a simulated camera clip of a lab spring, ``t`` s, ``x, y`` mm;
    made by ``python -m swingspring_mj.analysis.make_tracked_sample``)."""
    return Path(str(resources.files("swingspring_mj.analysis"))) / "data" / SAMPLE_NAME


def _write_sample(out: str, force: bool) -> None:
    """Copy the shipped sample to ``out`` (checked first; written atomically)."""
    from swingspring_mj.core._io import atomic_output, check_output_path

    path = check_output_path(out, force=force, extensions=(".csv",), parameter="write_sample")
    data = sample_path().read_bytes()
    with atomic_output(path, "wb") as fh:
        fh.write(data)
    print(
        f"wrote {out}: the tracked sample (t in s, x y in {SAMPLE_UNITS}); measure it with "
        f"swingspring measure {out} --units {SAMPLE_UNITS}"
    )


def _input_of(args: argparse.Namespace) -> tuple[str | Path, str | None, str]:
    """The file to measure, its position unit and the title of its plot."""
    if args.sample:
        if args.file is not None:
            raise InputError(
                f"give a file ({args.file!r}) or --sample (the shipped sample), not both"
            )
        if args.units or args.time_units or args.columns:
            raise InputError(
                "--sample reads the shipped sample with its own columns and units (t s, x y "
                f"{SAMPLE_UNITS}); leave out --columns, --units and --time-units"
            )
        return sample_path(), SAMPLE_UNITS, f"{SAMPLE_NAME} (the shipped sample)"
    if args.file is None:
        raise InputError(
            "give the trajectory file to measure, or --sample for the shipped tracked sample "
            "(--write-sample FILE.csv copies it out)"
        )
    return args.file, args.units, Path(args.file).name


def _check_params(args: argparse.Namespace) -> SpringParams | None:
    if args.length is None:
        if any(v is not None for v in (args.gravity, args.stiffness, args.mass)):
            raise InputError(
                "--gravity, --stiffness and --mass check the data only together with --length "
                "(the equilibrium length, m); add --length"
            )
        return None
    from swingspring_mj.core._validate import positive_finite

    # checked before the resonant stiffness 4 m g / l is formed from them (--length 0)
    length = positive_finite(args.length, "--length (the equilibrium length)", "m")
    g = STANDARD_GRAVITY if args.gravity is None else args.gravity
    m = 1.0 if args.mass is None else args.mass
    if args.stiffness is None:
        g = positive_finite(g, "--gravity", "m/s^2")
        m = positive_finite(m, "--mass", "kg")
        k = 4.0 * m * g / length
    else:
        k = args.stiffness
    return SpringParams(m=m, l=length, g=g, k=k)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``measure`` sub-command to the ``swingspring`` parser."""
    p = subparsers.add_parser(
        "measure",
        help="measure the precession per cycle of a stored or tracked trajectory file",
        description="Precession per modulation cycle, modulation period and their standard "
        "errors of a trajectory file: the project's .npz/.csv or any CSV/TSV table with a "
        "header (e.g. a Tracker or OpenCV export of a filmed spring; x-y only is fine).",
    )
    add_flags(
        p,
        columns="--columns",
        units="--units",
        time_units="--time-units",
        method="--method",
        write_sample="--write-sample",
    )
    p.add_argument("file", metavar="FILE", nargs="?", help=".npz, .csv, .tsv or .txt table")
    p.add_argument(
        "--sample",
        action="store_true",
        help="measure the shipped tracked sample instead of a file (a simulated 30 fps camera "
        f"clip of a lab spring, x-y in {SAMPLE_UNITS})",
    )
    p.add_argument(
        "--write-sample",
        metavar="FILE.csv",
        help="write the shipped tracked sample to FILE.csv and exit (measure it with "
        f"--units {SAMPLE_UNITS})",
    )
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
    p.add_argument(
        "--force", action="store_true", help="overwrite an existing --plot or --write-sample file"
    )
    g = p.add_argument_group("spring parameters to check the data against (optional)")
    g.add_argument("--length", type=float, metavar="L", help="equilibrium length, m")
    g.add_argument("--gravity", type=float, metavar="G", help="gravity, m/s^2 (9.81)")
    g.add_argument("--stiffness", type=float, metavar="K", help="spring constant, N/m")
    g.add_argument("--mass", type=float, metavar="M", help="bob mass, kg")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``swingspring measure``; returns the exit status (errors raise SwingSpringError)."""
    if args.write_sample is not None:
        if args.file is not None or args.sample:
            given = repr(args.file) if args.file is not None else "--sample"
            raise InputError(
                f"--write-sample writes the shipped sample and exits; give it without {given}"
            )
        _write_sample(args.write_sample, args.force)
        return 0
    from swingspring_mj.measure._files import measure_file

    source, units, title = _input_of(args)
    params = _check_params(args)
    if args.plot:
        from swingspring_mj.core._io import check_output_path
        from swingspring_mj.measure._tracked_plot import PLOT_EXTENSIONS

        check_output_path(args.plot, force=args.force, extensions=PLOT_EXTENSIONS, parameter="plot")
    result = measure_file(
        source,
        columns=args.columns,
        units=units,
        time_units=args.time_units,
        method=args.method,
        params=params,
        warn=False,
    )
    if args.plot:
        from swingspring_mj.measure._tracked_plot import plot_tracked

        plot_tracked(result, args.plot, force=args.force, title=title)
    if args.json:
        print(json.dumps(result.as_dict(), indent=2))
    else:
        print(result.table())
        if args.plot:
            print(f"\nwrote {args.plot}")
    for w in result.warnings if args.json else ():
        print(f"swingspring: warning: {w}", file=sys.stderr)
    return 0
