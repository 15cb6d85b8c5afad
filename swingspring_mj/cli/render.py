"""The ``swingspring render`` command: a MuJoCo movie of the spring, headless."""

from __future__ import annotations

import argparse

from swingspring_mj.analysis.movies.render import (
    QUALITIES,
    VIEWS,
    check_exaggeration,
    ensure_rendering,
    render_movie,
)
from swingspring_mj.cli._common import add_flags, checked_run
from swingspring_mj.cli._movie_options import (
    add_movie_command,
    checked_movie,
    print_movie_summary,
    run_for_movie,
)
from swingspring_mj.cli._spring_options import check_spring_run


def run(args: argparse.Namespace) -> int:
    """``swingspring render``: validate everything, simulate, render, encode."""
    request, timing = checked_movie(args)
    if args.exaggerate is not None:
        check_exaggeration(args.exaggerate)
    params, state = checked_run(args)
    # the spring options import mujoco, which reads MUJOCO_GL: choose the backend first
    backend = ensure_rendering()
    options = check_spring_run(args)
    traj, sim_wall, qpos = run_for_movie(args, params, state, options)
    summary = render_movie(
        traj,
        request,
        timing,
        view=args.view,
        exaggerate=args.exaggerate,
        trail=args.trail,
        quality=args.quality,
        options=options,
        qpos=qpos,
    )
    print_movie_summary(traj, sim_wall, request, timing)
    print(
        f"view          {args.view}, motion x{summary['exaggerate']:g}, trail {args.trail:g} s, "
        f"quality {args.quality} (MUJOCO_GL={backend})"
    )
    if options is not None:
        print(f"real spring   {options.describe()} (coil drawn from its nodes)")
    print(f"render time   {summary['wall_s']:.1f} s ({summary['fps']:.1f} frames/s)")
    print(f"wrote         {request.path}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``render`` sub-command."""
    p = subparsers.add_parser(
        "render",
        help="MuJoCo movie (MP4 or GIF) of the spring: side and top views, trail, overlay",
        description="Render the MuJoCo scene along a run, headlessly (EGL, else OSMesa): a "
        "side view of the stretching spring and a top view of the swing plane, a fading trail "
        "of the bob, and the time and the swing plane's azimuth (conic fit) overlaid.",
    )
    add_flags(p, exaggerate="--exaggerate", view="--view", quality="--quality")
    add_movie_command(p, trail=8.0, engine_help="engine of the run")
    g = p.add_argument_group("scene")
    g.add_argument("--view", choices=VIEWS, default="both", help="cameras (both: side by side)")
    g.add_argument(
        "--exaggerate",
        "--zoom",
        type=float,
        default=None,
        metavar="E",
        help="draw the displacement from equilibrium E times larger (default: a 1-2-5 value "
        "making the largest swing ~l/4; 1 = true scale)",
    )
    g.add_argument(
        "--quality",
        choices=QUALITIES,
        default="medium",
        help="low: no shadows; medium: 1024 shadow map (default); high: 4096 map, 4x MSAA",
    )
    p.set_defaults(func=run)
