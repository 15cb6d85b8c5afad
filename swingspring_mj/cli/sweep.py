"""The ``swingspring sweep`` command: a TOML sweep file into one NetCDF result, resumably."""

from __future__ import annotations

import argparse
import os
import sys

from swingspring_mj.analysis.sweep import EXTRA, SweepSpec, load_sweep, run_sweep
from swingspring_mj.cli._common import add_flags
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


def run(args: argparse.Namespace) -> int:
    """The ``sweep`` command."""
    spec = load_sweep(args.file, allow_long=args.allow_long)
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
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` sub-command to the ``swingspring`` parser."""
    p = subparsers.add_parser(
        "sweep",
        help="run a sweep file (engines x axes) into one NetCDF result, resumably",
        description="Run every engine over the points of a TOML sweep file (see "
        "sweeps/README.md); finished chunks are saved, so an interrupted sweep resumes where it "
        "stopped; the result is one NetCDF file with a CSV table beside it. Needs the optional "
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
    )
    p.add_argument("file", metavar="SWEEP.toml", help="the sweep file")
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
    p.set_defaults(func=run)
