"""The ``swingspring sweep`` command: a TOML sweep file into one NetCDF result, resumably."""

from __future__ import annotations

import argparse
import os
import sys

from swingspring_mj.analysis.sweep import EXTRA, SweepSpec, load_sweep, run_sweep
from swingspring_mj.cli._common import EXIT_RUN_FAILED, add_flags
from swingspring_mj.cli._model_file import add_model_refusal, refuse_model_file
from swingspring_mj.core._errors import InputError


def _print_plan(spec: SweepSpec) -> None:
    print(f"sweep {spec.name!r} from {spec.source}: valid")
    if spec.description:
        print(f"  {spec.description}")
    print(f"  engines   {', '.join(spec.engines)}")
    print(f"  mode      {spec.mode}: {spec.n_points} points, shape {spec.shape}")
    for name, values in spec.axes.items():
        shown = ", ".join(f"{v:g}" for v in values[:6]) + (", ..." if len(values) > 6 else "")
        print(f"  axis      {name} ({len(values)}): {shown}")
    total = sum(p["duration"] for p in spec.points)
    print(
        f"  runs      {spec.n_points * len(spec.engines)} in {spec.n_chunks} chunks of "
        f"{spec.chunk_size} points; {total:g} simulated s per engine"
    )
    if spec.estimate is not None:
        print(f"  estimate  {spec.estimate.describe()}")


def _list_examples() -> None:
    from swingspring_mj.sweeps import example_description, example_names, examples_dir

    names = example_names()
    width = max(len(n) for n in names)
    for name in names:
        print(f"{name:<{width}}  {example_description(name)}")
    print(
        f"\nin {examples_dir()} (README.md there: the sweep file's format); run one with "
        "swingspring sweep --example NAME --out FILE.nc, print it with --show-example NAME"
    )


def _sweep_file(args: argparse.Namespace) -> str:
    """The sweep file to run: the given one, or the shipped example's."""
    if args.example is None:
        if args.file is None:
            raise InputError(
                "give a sweep file (SWEEP.toml) or a shipped example with --example NAME "
                "(swingspring sweep --list-examples lists them)"
            )
        return args.file
    if args.file is not None:
        raise InputError(f"give a sweep file ({args.file!r}) or --example {args.example}, not both")
    from swingspring_mj.sweeps import example_path

    return str(example_path(args.example))


def _print_only(args: argparse.Namespace, flag: str) -> None:
    """``--list-examples`` / ``--show-example`` print and exit: refuse a sweep to run beside."""
    given = {
        "SWEEP.toml": args.file,
        "--example": args.example,
        "--list-examples": args.list_examples,
        "--show-example": args.show_example,
    }
    others = [f for f, value in given.items() if f != flag and value not in (None, False)]
    if others:
        raise InputError(f"{flag} prints and exits; give it without {' or '.join(others)}")


def run(args: argparse.Namespace) -> int:
    """The ``sweep`` command."""
    refuse_model_file(args, "sweep")
    if args.list_examples:
        _print_only(args, "--list-examples")
        _list_examples()
        return 0
    if args.show_example is not None:
        _print_only(args, "--show-example")
        from swingspring_mj.sweeps import example_path

        sys.stdout.write(example_path(args.show_example).read_text(encoding="utf-8"))
        return 0
    spec = load_sweep(_sweep_file(args), allow_long=args.allow_long, duration=args.duration)
    if args.chunk_size is not None:
        spec = spec.with_chunk_size(args.chunk_size, allow_long=args.allow_long)
    for note in spec.warnings:
        print(f"swingspring: warning: {note}", file=sys.stderr)
    if args.check:
        _print_plan(spec)
        return 0
    if args.out is None:
        raise InputError("give the result file with --out FILE.nc (or --check to validate)")
    outcome = run_sweep(
        spec,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        connect_timeout=args.connect_timeout,
        force=args.force,
        restart=args.restart,
        keep_chunks=args.keep_chunks,
        progress=not args.quiet,
    )
    failed = outcome.runs - outcome.runs_ok
    print(
        f"sweep {spec.name!r}: {outcome.runs} runs, {outcome.runs_ok} ok, {failed} failed "
        f"(see the status variable); computed {len(outcome.chunks_computed)} of "
        f"{outcome.chunks_total} chunks in {outcome.wall_s:.1f} s"
    )
    print(f"wrote {outcome.netcdf}")
    print(f"wrote {outcome.csv}")
    if outcome.runs > 0 and outcome.runs_ok == 0:
        # a result with no successful run is a failed sweep, not a success with notes
        print(
            f"swingspring: error: none of the {outcome.runs} runs gave a result (failed or "
            f"not measurable); their reasons are in the status variable of {outcome.netcdf} "
            f"(and column of {outcome.csv})",
            file=sys.stderr,
        )
        return EXIT_RUN_FAILED
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` sub-command to the ``swingspring`` parser."""
    p = subparsers.add_parser(
        "sweep",
        help="run a sweep file (engines x axes) into one NetCDF result, resumably",
        description="Run every engine over the points of a TOML sweep file, or of a shipped "
        "example (--example NAME; --list-examples lists them and says where they and the "
        "README.md of the format are; --show-example NAME prints one to copy and edit); "
        "finished chunks are saved, so an interrupted sweep resumes where it stopped; the "
        "result is one NetCDF file with a CSV table beside it. Needs the optional "
        f"dependencies: pip install 'swingspring-mj[{EXTRA}]'.",
    )
    add_flags(
        p,
        chunk_size="--chunk-size",
        workers="--workers",
        scheduler="--scheduler",
        connect_timeout="--connect-timeout",
        restart="--restart",
        allow_long="--allow-long",
        example="--example",
        duration="--duration",
    )
    p.add_argument("file", metavar="SWEEP.toml", nargs="?", help="the sweep file")
    p.add_argument(
        "--example",
        metavar="NAME",
        help="run the shipped example sweep NAME instead of a file (e.g. amplitude)",
    )
    p.add_argument(
        "--list-examples",
        action="store_true",
        help="list the shipped example sweeps, one line each, and exit",
    )
    p.add_argument(
        "--show-example", metavar="NAME", help="print the shipped example sweep NAME and exit"
    )
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="S",
        help="replace the file's [base] duration, s (a quick look at a long sweep; "
        "duration_scaling still applies; a different sweep, so it never resumes the full one)",
    )
    p.add_argument("--out", metavar="FILE.nc", help="result file (the .csv goes beside it)")
    p.add_argument("--check", action="store_true", help="validate the file, print the plan, exit")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help=f"local worker processes (default all cores: {os.cpu_count()}); 1 = this process",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the chunks on a Dask distributed cluster (e.g. tcp://host:8786)",
    )
    p.add_argument(
        "--connect-timeout",
        type=float,
        default=5.0,
        metavar="S",
        help="seconds to wait for the scheduler (5)",
    )
    p.add_argument(
        "--chunk-size", type=int, default=None, metavar="N", help="points per chunk (sweep file)"
    )
    p.add_argument("--force", action="store_true", help="overwrite existing result files")
    p.add_argument(
        "--restart", action="store_true", help="discard saved chunks instead of resuming"
    )
    p.add_argument(
        "--keep-chunks", action="store_true", help="keep <out>.chunks/ after writing the result"
    )
    p.add_argument(
        "--allow-long",
        action="store_true",
        help="run a sweep beyond the budget (more than 20,000 runs, ~1e9 estimated steps, or "
        "2 GiB of samples per chunk)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress output")
    add_model_refusal(
        p,
        "the sweep file's [base] table and axes set the spring of every point (m, l, g, k or "
        "tuning, spring_mass, segments, bob_radius, damping, ...), which one model file would "
        "fix; put the file's spring in the sweep file (swingspring info --model FILE.xml "
        "prints its values)",
    )
    p.set_defaults(func=run)
