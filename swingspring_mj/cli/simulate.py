"""The ``swingspring simulate`` command: run one engine and write its trajectory."""

from __future__ import annotations

import argparse
import sys
import time

from swingspring_mj.cli._common import (
    add_engine,
    add_params,
    add_run,
    note_duration,
    run_settings,
)
from swingspring_mj.cli._model_file import add_model_option, run_spring, start_label
from swingspring_mj.cli._spring_options import add_spring_options

HELP = "run one engine and write its trajectory"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help=HELP, description=HELP)
    add_engine(p)
    add_run(p)
    add_params(p)
    add_spring_options(p)
    add_model_option(p)
    p.add_argument(
        "--out",
        required=True,
        metavar="FILE",
        help=".npz (t, pos, vel, meta) or .csv (t,x,y,z,vx,vy,vz)",
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from swingspring_mj._engines import ENGINE_INFO, check_run, simulate
    from swingspring_mj.core._io import TRAJECTORY_EXTENSIONS, check_output_path, write_trajectory
    from swingspring_mj.measure._measure import conservation_ratios

    check_output_path(args.out, force=args.force, extensions=TRAJECTORY_EXTENSIONS)
    spring = run_spring(args)
    options = spring.options
    check_run(args.engine, spring.state, spring.params, **run_settings(args), **spring.kwargs)
    # once the input is known good: a status line on stderr (stdout keeps the summary) that
    # tells a user, a script or a test that the run has started
    print(
        f"swingspring: simulating {args.duration:g} s with the {args.engine} engine",
        file=sys.stderr,
        flush=True,
    )
    start = time.perf_counter()
    traj = simulate(args.engine, spring.state, spring.params, **run_settings(args), **spring.kwargs)
    wall = time.perf_counter() - start
    note_duration(args)
    path = write_trajectory(traj, args.out, force=args.force)
    ratios = conservation_ratios(traj)
    e0 = traj.energy[0]
    # the rest state has E = 0: no relative drift to print, give the absolute one
    if e0:
        drift = f"{ratios['energy_max_rel_drift']:.3g}"
    else:
        drift = f"- (E = 0; max |dE| = {float(abs(traj.energy).max()):.3g} J)"
    h0 = traj.angular_momentum[0]
    print(f"engine        {traj.engine}")
    if options is not None:
        print(f"real spring   {options.describe()}")
    mf = spring.model_file
    if mf is not None:
        runs = "the file" if spring.kwargs else "its equivalent point mass"
        print(
            f"model file    {mf.path} ({mf.describe()}; runs {runs}; from {start_label(args, mf)})"
        )
    print(f"samples       {traj.n} over {traj.duration:g} s (every {args.sample_dt:g} s)")
    step = (traj.settings or {}).get("dt")
    if "integrator" in ENGINE_INFO[traj.engine].options and step is not None:
        given = "given" if args.dt is not None else "default"
        print(f"time step     {step:g} s ({traj.settings.get('integrator', 'RK4')}, {given})")
    print(f"energy        {e0:.10g} J ({traj.energy_kind})")
    print(f"  max |dE|/E  {drift}")
    if h0:
        dh = ratios["angular_momentum_max_rel_drift"]
        print(f"ang. momentum {h0:.10g} kg m^2/s, max |dh|/h {dh:.3g}")
    print(f"wall time     {wall:.2f} s")
    print(f"wrote         {path}")
    return 0
