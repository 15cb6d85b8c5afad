"""The ``swingspring precession-map`` command: the closed-form precession per cycle over the
scaled invariants, with MuJoCo spot checks."""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

# the defaults come from a module that imports nothing: --help stays instant
from swingspring_mj.analysis._map_defaults import (
    DEFAULT_GRID,
    DEFAULT_SPOT_CHECKS,
    FORMATS,
    MAX_GRID,
    MAX_SPOT_CHECKS,
    SPOT_SQRT_N_M,
    SPOT_TOLERANCE_DEG,
    SUGGESTED_SPOT_CHECKS,
)
from swingspring_mj.cli._common import add_flags, dumps
from swingspring_mj.cli._model_file import add_model_option
from swingspring_mj.cli._spring_options import add_spring_options, spring_options_from
from swingspring_mj.core._errors import InputError


def run(args: argparse.Namespace) -> int:
    """``swingspring precession-map``: compute, draw and write the map; print a summary."""
    from swingspring_mj.cli._model_file import model_file_from, spring_as_options
    from swingspring_mj.core._io import atomic_output, check_output_path

    mf = model_file_from(args)  # refuses the real-spring options beside it
    options = spring_options_from(args)  # every value checked, with its flag
    options = None if options.is_point_mass else options
    params, dt = None, args.dt
    if mf is not None:  # the spot checks run the file's spring; the map is the closed form
        params, options, dt = spring_as_options(args, mf, "precession-map")
    out = check_output_path(args.out, force=args.force, extensions=FORMATS)
    if not 2 <= args.grid <= MAX_GRID:
        raise InputError(f"--grid {args.grid}: give 2..{MAX_GRID} cells per axis")
    if not 0 <= args.spot_checks <= MAX_SPOT_CHECKS:
        raise InputError(f"--spot-checks {args.spot_checks}: give 0..{MAX_SPOT_CHECKS}")
    if args.dt is not None and not args.spot_checks:
        raise InputError(
            f"--dt {args.dt:g} is the time step of the MuJoCo spot checks, and there are none "
            "(the map is the closed form): add --spot-checks N or drop --dt"
        )
    if not (math.isfinite(args.amplitude) and 0.0 < args.amplitude <= 0.1):
        raise InputError(
            f"--amplitude {args.amplitude!r} m: give a spot-check envelope scale sqrt(N) in "
            "(0, 0.1] m, where the modulation theory applies on the paper's 1 m spring"
        )
    from swingspring_mj.analysis._headless import configure_headless
    from swingspring_mj.analysis.precession_map import compute, draw

    configure_headless()
    start = time.perf_counter()
    data = compute(
        grid=args.grid,
        spot_checks=args.spot_checks,
        sqrt_N=args.amplitude,
        options=options,
        dt=dt,
        progress=not args.quiet,
        **({} if params is None else {"params": params}),
    )
    fig = draw(data)
    t0 = time.perf_counter()
    with atomic_output(out) as fh:
        fig.savefig(fh, format=out.suffix.lower().lstrip("."), dpi=150)
    data.timings_s["figure"] = time.perf_counter() - t0
    data.timings_s["total"] = time.perf_counter() - start
    summary = {"figure": str(Path(out)), **data.summary()}
    if mf is not None:
        from swingspring_mj.cli._model_file import file_report

        summary["model_file"] = {
            **file_report(args, mf, "mujoco"),
            "start": "each spot check's own state (the file's keyframes are not used)",
        }
    if args.json:
        print(dumps(summary))
        return 0
    print(f"precession map written to {out} ({args.grid} x {args.grid} cells)")
    if mf is not None:
        print(f"  spot checks' spring: the model file {mf.path} ({mf.describe()})")
    print("  map: the point-mass closed form (Lynch's Theta of the modulation equations)")
    print(f"  x: {summary['x_axis']}")
    print(f"  y: {summary['y_axis']}")
    lo, hi = summary["theta_range_deg"]
    print(
        f"  Theta per cycle from {lo:+.3f} to {hi:+.3f} deg; {summary['masked_cells']} cells masked"
    )
    print(
        f"  paper's point Jc = {data.paper_jc:.5f}, h = {data.paper_h:.5f}: "
        f"{data.paper_deg:.4f} deg"
    )
    print(f"  monodromy: Theta's lift changes by {data.monodromy_deg:+.2f} deg round J = H = 0")
    if data.spot_checks and options is None:
        print(
            f"  spot checks on MuJoCo (sqrt(N) = {args.amplitude:g} m), tolerance "
            f"{SPOT_TOLERANCE_DEG:g} deg:"
        )
    elif data.spot_checks:
        print(
            f"  spot checks on MuJoCo's real spring ({options.describe()}; sqrt(N) = "
            f"{args.amplitude:g} m) against the point-mass closed form;"
        )
        print(
            "  the differences hold the real spring's effect, no tolerance claimed (the "
            f"{SPOT_TOLERANCE_DEG:g} deg tolerance is for the point mass):"
        )
    if data.spot_checks:
        print("       Jc        h    theory (deg)   mujoco (deg)   diff (deg)   period (s)")
        for s in data.spot_checks:
            if s.error is None:
                print(
                    f"  {s.jc:+7.3f}  {s.h:+7.3f}  {s.theory_deg:+13.4f}  {s.mujoco_deg:+13.4f}"
                    f"  {s.difference_deg:+11.4f}  {s.mujoco_period_s:11.2f}"
                )
            else:
                print(f"  {s.jc:+7.3f}  {s.h:+7.3f}  {s.theory_deg:+13.4f}  failed: {s.error}")
    if not data.spot_checks and options is not None:
        print(
            "  the real-spring options apply to the MuJoCo spot checks only, and there are "
            "none: add --spot-checks N"
        )
    if not data.spot_checks:
        print(
            f"  no MuJoCo spot checks (--spot-checks {SUGGESTED_SPOT_CHECKS} compares "
            f"{SUGGESTED_SPOT_CHECKS} MuJoCo runs with the map, ~4 s of CPU each)"
        )
    spots = data.timings_s.get("spot checks", 0.0)
    print(
        f"  time {data.timings_s['total']:.1f} s (map {data.timings_s['map']:.1f} s"
        + (f", spot checks {spots:.1f} s)" if data.spot_checks else ")")
    )
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``precession-map`` sub-command to the ``swingspring`` parser (once)."""
    p = subparsers.add_parser(
        "precession-map",
        help="map of the precession per cycle over the scaled invariants (MuJoCo checks on "
        "request)",
        description="Lynch's Theta per modulation period (closed form) over Jc = 2J/N and "
        "h = H/H_max(Jc), with the jumps of the rotation number marked; MuJoCo spot checks on "
        "request (--spot-checks). "
        "With the real-spring options (--spring-mass, --bob-radius, --air, ...) the spot checks "
        "run the real spring; the map stays the point-mass closed form, so the differences are "
        "the real spring's effect and no tolerance is claimed for them (a segmented coil's "
        "runs take several times longer).",
    )
    add_flags(p, grid="--grid", spot_checks="--spot-checks", sqrt_N="--amplitude")
    p.add_argument("--out", required=True, metavar="FILE", help="figure: .png, .pdf or .svg")
    p.add_argument(
        "--grid",
        type=int,
        default=DEFAULT_GRID,
        metavar="N",
        help=f"cells per axis ({DEFAULT_GRID})",
    )
    p.add_argument(
        "--spot-checks",
        type=int,
        default=DEFAULT_SPOT_CHECKS,
        metavar="K",
        help=f"MuJoCo runs compared with the map ({DEFAULT_SPOT_CHECKS}: the map alone); "
        f"each runs 2.7 modulation periods, ~490 s of MuJoCo time and ~4 s of CPU: "
        f"{SUGGESTED_SPOT_CHECKS} take under a minute on an idle core",
    )
    p.add_argument(
        "--amplitude",
        type=float,
        default=SPOT_SQRT_N_M,
        metavar="M",
        help=f"envelope scale sqrt(N) of the spot checks, m ({SPOT_SQRT_N_M:g})",
    )
    p.add_argument(
        "--dt",
        type=float,
        default=None,
        metavar="S",
        help="MuJoCo RK4 step of the spot checks, s (0.00125; a segmented coil: at most "
        "0.0025, fitted to its fastest mode); must divide 0.05 s",
    )
    add_spring_options(p)
    add_model_option(
        p,
        start=False,
        help="run the spot checks on the spring of an MJCF file (swingspring model --out): its "
        "parameters and real-spring options at its time step; the map stays the closed form. "
        "Not with the real-spring options",
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--quiet",
        action="store_true",
        help="no progress line for the spot checks (stderr: a bar on a terminal, else a line "
        "every 10 s)",
    )
    p.set_defaults(func=run)
