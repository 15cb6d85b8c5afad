"""What the ``swingspring render`` and ``swing-plane`` commands share: the run and movie
options, the checks of the request before any work, the timed run and the summary lines."""

from __future__ import annotations

import argparse
import time

from swingspring_mj.analysis._progress import status
from swingspring_mj.analysis.movies._video import (
    DEFAULT_MOVIE_SECONDS,
    MAX_FRAMES,
    MovieRequest,
    MovieTiming,
    check_movie_request,
    check_trail,
    plan_timing,
)
from swingspring_mj.cli._common import (
    add_engine,
    add_flags,
    add_params,
    add_run,
    note_duration,
    run_settings,
)
from swingspring_mj.cli._spring_options import add_spring_options


def add_movie_command(p: argparse.ArgumentParser, *, trail: float, engine_help: str) -> None:
    """``--engine``, the run, the spring parameters and the movie options of a movie command."""
    # the movie library's parameters (SwingSpringError.parameter) and the flags that set them
    add_flags(p, fps="--fps", speed="--speed", width="--width", height="--height", trail="--trail")
    add_engine(p, what=engine_help)
    add_run(p)
    add_params(p)
    add_spring_options(p)
    add_movie_options(p, trail=trail)


def add_movie_options(p: argparse.ArgumentParser, *, trail: float) -> None:
    """The output options both movie commands share (``--out``, size, rate, speed, force)."""
    g = p.add_argument_group("movie")
    g.add_argument(
        "--out", required=True, metavar="FILE", help="output movie: .mp4 (H.264) or .gif"
    )
    g.add_argument("--width", type=int, default=640, metavar="PX", help="width, pixels (640)")
    g.add_argument(
        "--height",
        type=int,
        default=None,
        metavar="PX",
        help="height, pixels (default 9/16 of the width, rounded to even)",
    )
    g.add_argument(
        "--fps",
        type=float,
        default=None,
        metavar="F",
        help="frames per second of the movie (30 for MP4, 20 for GIF)",
    )
    g.add_argument(
        "--speed",
        type=float,
        default=None,
        metavar="X",
        help="simulated seconds per movie second (default: the smallest of 1, 2, 5, 10, "
        f"20, ... that keeps the movie within {DEFAULT_MOVIE_SECONDS:g} s)",
    )
    g.add_argument(
        "--trail",
        type=float,
        default=trail,
        metavar="S",
        help=f"length of the fading trail of the bob, simulated s ({trail:g}; 0 for none)",
    )
    g.add_argument(
        "--force",
        action="store_true",
        help=f"overwrite an existing output file; allow more than {MAX_FRAMES:,} frames",
    )


def checked_movie(args: argparse.Namespace) -> tuple[MovieRequest, MovieTiming]:
    """The output file, frame size, frame times and trail of the options, all checked before
    any simulation or rendering."""
    request = check_movie_request(args.out, width=args.width, height=args.height, force=args.force)
    timing = plan_timing(
        args.duration, ext=request.ext, fps=args.fps, speed=args.speed, force=args.force
    )
    check_trail(args.trail)
    return request, timing


def run_for_movie(args: argparse.Namespace, params, state, options=None, model_file=None):
    """The run of the movie, timed: ``(trajectory, wall time in s, qpos)``.

    ``options`` (a real spring, checked against the engine by the caller) runs
    ``run_real_spring``, whose sampled ``qpos`` poses the whole chain in the movie; for the
    point mass ``qpos`` is None. ``model_file`` (``--model``) with the mujoco engine runs the
    file itself (a coil's ``qpos`` likewise).
    """
    from swingspring_mj._engines import check_result, simulate

    status(f"simulating {args.duration:g} s with the {args.engine} engine ...")
    start = time.perf_counter()
    if model_file is not None and args.engine == "mujoco":
        from swingspring_mj.core._model_file import run_model_file

        run = run_model_file(
            model_file, state, duration=args.duration, sample_dt=args.sample_dt, dt=args.dt
        )
        note_duration(args)
        return check_result(run.trajectory), time.perf_counter() - start, run.qpos
    if options is not None:
        from swingspring_mj.core._spring_options import run_real_spring

        run = run_real_spring(
            state,
            params,
            options,
            duration=args.duration,
            sample_dt=args.sample_dt,
            dt=args.dt,
        )
        return run.trajectory, time.perf_counter() - start, run.qpos
    traj = simulate(args.engine, state, params, **run_settings(args))
    note_duration(args)
    return traj, time.perf_counter() - start, None


def print_movie_summary(traj, sim_wall: float, request: MovieRequest, timing: MovieTiming) -> None:
    """The ``engine`` and ``movie`` lines of a movie command's report."""
    print(f"engine        {traj.engine} ({traj.duration:g} s simulated in {sim_wall:.1f} s)")
    print(
        f"movie         {timing.n_frames} frames, {request.width}x{request.height}, "
        f"{timing.fps:g} fps, {timing.movie_seconds:.1f} s at {timing.speed:g}x real time"
    )
