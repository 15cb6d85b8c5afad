"""The ``swingspring swing-plane`` command: the animated swing plane (top view)."""

from __future__ import annotations

import argparse

from swingspring_mj.analysis.movies.swing_plane import check_swing_plane_state, render_swing_plane
from swingspring_mj.cli._common import checked_run
from swingspring_mj.cli._model_file import add_model_option, file_line, run_spring
from swingspring_mj.cli._movie_options import (
    add_movie_command,
    checked_movie,
    print_movie_summary,
    run_for_movie,
)
from swingspring_mj.cli._spring_options import check_spring_run


def run(args: argparse.Namespace) -> int:
    """``swingspring swing-plane``: validate everything, simulate, draw, encode."""
    request, timing = checked_movie(args)
    mf = None
    if args.model is None:
        params, state = checked_run(args)
        options = check_spring_run(args)
    else:  # the file's spring: mujoco runs the file, the other engines its equivalent
        from swingspring_mj._engines import check_run
        from swingspring_mj.cli._common import run_settings

        spring = run_spring(args)
        check_run(args.engine, spring.state, spring.params, **run_settings(args), **spring.kwargs)
        params, state, options, mf = spring.params, spring.state, None, spring.model_file
    check_swing_plane_state(state)
    traj, sim_wall, _ = run_for_movie(args, params, state, options, mf)
    summary = render_swing_plane(traj, request, timing, trail=args.trail)
    print_movie_summary(traj, sim_wall, request, timing)
    if mf is not None:
        print(file_line(args, mf, args.engine))
    print(f"ellipse       from the {summary['source']}, trail {args.trail:g} s")
    print(f"draw time     {summary['wall_s']:.1f} s ({summary['fps']:.1f} frames/s)")
    print(f"wrote         {request.path}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``swing-plane`` sub-command."""
    p = subparsers.add_parser(
        "swing-plane",
        help="animated top view (MP4 or GIF): path, instantaneous ellipse, azimuth trace",
        description="Animate the horizontal projection of a run with matplotlib (headless): "
        "the recent path, the instantaneous ellipse and its major axis, and the azimuth "
        "against time.",
    )
    add_movie_command(p, trail=8.0, engine_help="engine")
    add_model_option(p)
    p.set_defaults(func=run)
