"""The ``swingspring render`` command: a MuJoCo movie of the spring, headless; with
``--camera``, what a lab camera sees and the truth beside it; with ``--chessboard``, a rendered
calibration image set."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from swingspring_mj.analysis.movies.render import (
    QUALITIES,
    VIEWS,
    check_exaggeration,
    ensure_rendering,
    render_movie,
)
from swingspring_mj.cli._common import add_flags, checked_run
from swingspring_mj.cli._model_file import add_model_option
from swingspring_mj.cli._movie_options import (
    add_movie_command,
    checked_movie,
    print_movie_summary,
    run_for_movie,
)
from swingspring_mj.cli._spring_options import check_spring_run
from swingspring_mj.core._errors import InputError

# the lab camera's options (None: not given), for "needs --camera"
_LAB_OPTIONS = {
    "camera_pos": "--camera-pos",
    "look_at": "--look-at",
    "azimuth": "--azimuth",
    "elevation": "--elevation",
    "distance": "--distance",
    "fov": "--fov",
    "roll": "--roll",
    "exposure": "--exposure",
    "subframes": "--subframes",
    "noise": "--noise",
    "shot_noise": "--shot-noise",
    "seed": "--seed",
    "crf": "--crf",
    "plane_noise": "--plane-noise",
    "chessboard": "--chessboard",
    "square": "--square",
    "poses": "--poses",
    "out_dir": "--out-dir",
}


def run(args: argparse.Namespace) -> int:
    """``swingspring render``: validate everything, simulate, render, encode."""
    if args.camera is None:
        given = [flag for dest, flag in _LAB_OPTIONS.items() if getattr(args, dest) is not None]
        if given:
            raise InputError(
                f"{', '.join(given)} describe a lab camera: add --camera floor|oblique|side "
                "(the preset whose settings they change)",
                parameter="camera",
            )
        if args.out is None:
            raise InputError("the movie to write is missing: give --out FILE (.mp4 or .gif)")
        return _run_movie(args)
    if args.chessboard is not None:
        return _run_chessboard(args)
    for dest in ("square", "poses", "out_dir"):
        if getattr(args, dest) is not None:
            raise InputError(
                f"{_LAB_OPTIONS[dest]} belongs to the calibration images: add --chessboard "
                "COLSxROWS (or leave it out)",
                parameter="chessboard",
            )
    if args.out is None:
        raise InputError("the movie to write is missing: give --out FILE (.mp4 or .gif)")
    return _run_lab_movie(args)


def _run_movie(args: argparse.Namespace) -> int:
    request, timing = checked_movie(args)
    if args.exaggerate is not None:
        check_exaggeration(args.exaggerate)
    params = state = None
    if args.model is None:
        params, state = checked_run(args)
    # the spring options import mujoco, which reads MUJOCO_GL: choose the backend first
    backend = ensure_rendering()
    params, state, options, mf = _spring(args, params, state)
    traj, sim_wall, qpos = run_for_movie(args, params, state, options, mf)
    options = options if mf is None else mf.options  # a file's coil is drawn from its nodes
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
    _print_file(args, mf)
    print(f"render time   {summary['wall_s']:.1f} s ({summary['fps']:.1f} frames/s)")
    print(f"wrote         {request.path}")
    return 0


def _spring(args: argparse.Namespace, params, state):
    """``(params, state, options, model_file)`` of the movie's run: the options' (checked by
    the caller: ``params``, ``state``), or with ``--model`` the file's (loaded after the
    rendering backend is chosen; mujoco runs the file, the other engines its equivalent point
    mass)."""
    if args.model is None:
        return params, state, check_spring_run(args), None
    from swingspring_mj._engines import check_run
    from swingspring_mj.cli._common import run_settings
    from swingspring_mj.cli._model_file import run_spring

    spring = run_spring(args)
    check_run(args.engine, spring.state, spring.params, **run_settings(args), **spring.kwargs)
    return spring.params, spring.state, None, spring.model_file


def _print_file(args: argparse.Namespace, mf) -> None:
    if mf is not None:
        from swingspring_mj.cli._model_file import file_line

        print(file_line(args, mf, args.engine))


def _xyz(text: str | None, what: str, parameter: str):
    if text is None:
        return None
    parts = str(text).replace(";", ",").split(",")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != 3:
        raise InputError(
            f"{what} {text!r}: give X,Y,Z in metres (world frame: floor z = 0, the bob at rest "
            "at 0,0,l)",
            parameter=parameter,
        )
    return values


def _camera(args: argparse.Namespace, params, width: int, height: int):
    from swingspring_mj.analysis.movies.labcam import lab_camera

    return lab_camera(
        params,
        width=width,
        height=height,
        preset=args.camera,
        position=_xyz(args.camera_pos, "camera position", "camera_pos"),
        look_at=_xyz(args.look_at, "look-at point", "look_at"),
        azimuth=args.azimuth,
        elevation=args.elevation,
        distance=args.distance,
        fov=args.fov,
        roll=args.roll,
    )


def _exposure(args: argparse.Namespace, fps: float):
    from swingspring_mj.analysis.movies.labcam import check_exposure

    return check_exposure(
        fps,
        exposure=args.exposure or 0.0,
        subframes=args.subframes,
        noise=args.noise or 0.0,
        full_well=args.shot_noise or 0.0,
        seed=0 if args.seed is None else args.seed,
    )


def _check_crf(crf: int | None, ext: str) -> int:
    if crf is None:
        return 20
    if ext != ".mp4":
        raise InputError("the H.264 quality applies to .mp4 movies only", parameter="crf")
    if not 0 <= crf <= 51:
        raise InputError(
            f"CRF = {crf}: x264's constant rate factor is 0 (best) to 51 (worst); 18-28 is "
            "usual, 20 the default",
            parameter="crf",
        )
    return crf


def _run_lab_movie(args: argparse.Namespace) -> int:
    from swingspring_mj.analysis.movies.labcam import check_truth_paths, render_lab_movie
    from swingspring_mj.core._io import trajectory_meta

    if args.speed is not None and args.speed != 1.0:
        raise InputError(
            f"speed = {args.speed:g}: a lab camera records in real time (one movie second per "
            "simulated second); leave the speed out",
            parameter="speed",
        )
    args.speed = 1.0
    from swingspring_mj.analysis.movies._video import DEFAULT_FPS, MAX_FRAMES

    fps = args.fps if args.fps is not None else DEFAULT_FPS.get(Path(args.out).suffix.lower(), 30.0)
    frames = math.floor(args.duration * fps * (1.0 + 1e-12)) + 1 if fps > 0 else 0
    if frames > MAX_FRAMES and not args.force and math.isfinite(args.duration):
        raise InputError(
            f"a lab camera records in real time: {args.duration:g} s at {fps:g} frames/s makes "
            f"{frames:,} frames, more than {MAX_FRAMES:,}; shorten the duration to "
            f"{(MAX_FRAMES - 1) / fps:.0f} s or less, or allow that many frames (force)",
            parameter="duration",
        )
    request, timing = checked_movie(args)
    crf = _check_crf(args.crf, request.ext)
    exposure = _exposure(args, timing.fps)
    plane_noise = 0.0 if args.plane_noise is None else args.plane_noise
    if not plane_noise >= 0.0 or plane_noise == float("inf"):
        raise InputError(
            f"plane-point clicking error = {plane_noise!r} px: zero or positive",
            parameter="plane_noise",
        )
    exaggerate = 1.0 if args.exaggerate is None else check_exaggeration(args.exaggerate)
    params = state = camera = None
    if args.model is None:
        params, state = checked_run(args)
        camera = _camera(args, params, request.width, request.height)
    check_truth_paths(request.path, force=args.force)
    backend = ensure_rendering()
    params, state, options, mf = _spring(args, params, state)
    if mf is not None:
        camera = _camera(args, params, request.width, request.height)
    traj, sim_wall, qpos = run_for_movie(args, params, state, options, mf)
    options = options if mf is None else mf.options
    meta = trajectory_meta(traj)
    meta.pop("versions", None)
    summary = render_lab_movie(
        traj,
        request,
        timing,
        camera,
        exposure,
        exaggerate=exaggerate,
        quality=args.quality,
        crf=crf,
        plane_noise=plane_noise,
        options=options,
        qpos=qpos,
        run_info=meta,
        force=args.force,
    )
    print_movie_summary(traj, sim_wall, request, timing)
    print(f"camera        {camera.describe()}")
    print(
        f"exposure      {exposure.exposure_s:g} s ({exposure.subframes} sub-frames), noise "
        f"{exposure.noise:g} grey levels, shot noise "
        + (f"{exposure.full_well:g} e- full well" if exposure.full_well else "off")
        + f", seed {exposure.seed}"
        + (f", H.264 CRF {crf}" if request.ext == ".mp4" else "")
    )
    print(
        f"scene         motion x{exaggerate:g}, bob radius {summary['bob_radius_px']:.1f} px at "
        f"rest, quality {args.quality} (MUJOCO_GL={backend})"
    )
    if options is not None:
        print(f"real spring   {options.describe()} (coil drawn from its nodes)")
    _print_file(args, mf)
    print(f"render time   {summary['wall_s']:.1f} s ({summary['fps']:.1f} frames/s)")
    print(f"wrote         {request.path}")
    paths = summary["paths"]
    print(f"truth         {paths['truth_csv']} (t,x,y,z,u,v per frame), {paths['truth_json']}")
    print(
        f"plane points  {paths['plane_csv']} (3x3 grid, {summary['plane_spacing_m']:g} m "
        f"spacing); intrinsics {paths['camera_json']}"
    )
    return 0


def _run_chessboard(args: argparse.Namespace) -> int:
    from swingspring_mj.analysis.movies._chessboard import (
        check_out_dir,
        parse_board,
        render_chessboard_set,
    )
    from swingspring_mj.analysis.movies._video import check_movie_request
    from swingspring_mj.analysis.movies.labcam import check_exposure
    from swingspring_mj.cli._common import params_from

    if args.out is not None:
        raise InputError(
            "--chessboard writes images into --out-dir, not a movie: leave --out out",
            parameter="out",
        )
    if args.out_dir is None:
        raise InputError(
            "the calibration images need a folder: give --out-dir DIR", parameter="out_dir"
        )
    for dest in ("exposure", "subframes", "crf", "plane_noise"):
        if getattr(args, dest) is not None:
            raise InputError(
                f"{_LAB_OPTIONS[dest]} applies to movies, not to the still calibration images",
                parameter=dest,
            )
    board = parse_board(args.chessboard)
    square = 0.025 if args.square is None else args.square
    poses = 15 if args.poses is None else args.poses
    out_dir = check_out_dir(args.out_dir, poses, force=args.force)
    # the frame size is checked as for a movie (any extension: PNG images)
    request = check_movie_request("size.gif", width=args.width, height=args.height, force=True)
    width, height = request.width, request.height
    params = params_from(args)
    camera = _camera(args, params, width, height)
    exposure = check_exposure(
        1.0,
        noise=args.noise or 0.0,
        full_well=args.shot_noise or 0.0,
        seed=0 if args.seed is None else args.seed,
    )
    backend = ensure_rendering()
    summary = render_chessboard_set(
        params,
        camera,
        out_dir,
        board=board,
        square=float(square),
        poses=poses,
        exposure=exposure,
        quality=args.quality,
        seed=exposure.seed,
    )
    lo, hi = summary["distance_m"]
    print(f"camera        {camera.describe()} (MUJOCO_GL={backend})")
    print(
        f"chessboard    {board[0]}x{board[1]} inner corners, {square:g} m squares, "
        f"{len(summary['images'])} poses at {lo:.2f}-{hi:.2f} m"
    )
    print(f"render time   {summary['wall_s']:.1f} s")
    print(
        f"wrote         {out_dir}/board_00.png ... ({len(summary['images'])} images), "
        f"camera_truth.json, corners.csv, poses.json"
    )
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``render`` sub-command."""
    p = subparsers.add_parser(
        "render",
        help="MuJoCo movie (MP4 or GIF) of the spring: side and top views, trail, overlay; "
        "or what a lab camera sees (--camera), or calibration images (--chessboard)",
        description="Render the MuJoCo scene along a run, headlessly (EGL, else OSMesa): a "
        "side view of the stretching spring and a top view of the swing plane, a fading trail "
        "of the bob, and the time and the swing plane's azimuth (conic fit) overlaid. With "
        "--camera: one lab camera at real time and true scale, with motion blur, sensor noise "
        "and H.264 compression, and the truth beside the movie (NAME.truth.csv/.json, "
        "NAME.plane.csv, NAME.camera.json). With --camera and --chessboard: calibration images "
        "of a chessboard and the camera's true intrinsics, in --out-dir.",
    )
    add_flags(
        p,
        exaggerate="--exaggerate",
        view="--view",
        quality="--quality",
        **dict(_LAB_OPTIONS, camera="--camera"),
    )
    add_movie_command(p, trail=8.0, engine_help="engine of the run")
    add_model_option(p)
    for action in p._actions:  # --chessboard writes a folder, not a movie
        if "--out" in action.option_strings:
            action.required = False
            action.help = "output movie: .mp4 (H.264) or .gif (required, except with --chessboard)"
    g = p.add_argument_group("scene")
    g.add_argument("--view", choices=VIEWS, default="both", help="cameras (both: side by side)")
    g.add_argument(
        "--exaggerate",
        "--zoom",
        type=float,
        default=None,
        metavar="E",
        help="draw the displacement from equilibrium E times larger (default: a 1-2-5 value "
        "making the largest swing ~l/4; 1 = true scale, the lab camera's default)",
    )
    g.add_argument(
        "--quality",
        choices=QUALITIES,
        default="medium",
        help="low: no shadows; medium: 1024 shadow map (default); high: 4096 map, 4x MSAA",
    )
    _add_lab_options(p)
    p.set_defaults(func=run)


def _add_lab_options(p: argparse.ArgumentParser) -> None:
    from swingspring_mj.analysis.movies._labcam_camera import CAMERA_PRESETS

    g = p.add_argument_group(
        "lab camera",
        "what a camera in the lab sees, at real time and true scale (--view and --trail do "
        "not apply). Positions in metres, world frame: floor z = 0, the bob at rest at 0,0,l.",
    )
    g.add_argument(
        "--camera",
        default=None,
        metavar="PRESET",
        help="; ".join(f"{k}: {v.note}" for k, v in CAMERA_PRESETS.items())
        + " (the options below change it)",
    )
    g.add_argument(
        "--camera-pos",
        default=None,
        metavar="X,Y,Z",
        help="the camera's position, m (instead of azimuth/elevation/distance)",
    )
    g.add_argument(
        "--look-at",
        default=None,
        metavar="X,Y,Z",
        help="the point it looks at, m (default the bob at rest)",
    )
    g.add_argument(
        "--azimuth",
        type=float,
        default=None,
        metavar="DEG",
        help="direction from the look-at point to the camera, deg from +x to +y",
    )
    g.add_argument(
        "--elevation",
        type=float,
        default=None,
        metavar="DEG",
        help="the camera's angle above the horizontal at the look-at point, deg "
        "(-90: below, looking up; 50: above, looking down)",
    )
    g.add_argument(
        "--distance", type=float, default=None, metavar="M", help="from the look-at point, m"
    )
    g.add_argument(
        "--fov",
        type=float,
        default=None,
        metavar="DEG",
        help="vertical field of view, deg, in (0, 180)",
    )
    g.add_argument(
        "--roll",
        type=float,
        default=None,
        metavar="DEG",
        help="the camera turned clockwise about its axis, deg (0)",
    )
    g.add_argument(
        "--exposure",
        type=float,
        default=None,
        metavar="S",
        help="exposure time, s, at most 1/fps: motion blur (0: sharp)",
    )
    g.add_argument(
        "--subframes",
        type=int,
        default=None,
        metavar="N",
        help="sharp renders averaged over the exposure (8)",
    )
    g.add_argument(
        "--noise",
        type=float,
        default=None,
        metavar="SIGMA",
        help="Gaussian sensor noise, grey levels of 255 (0)",
    )
    g.add_argument(
        "--shot-noise",
        type=float,
        default=None,
        metavar="E",
        help="shot noise: photo-electrons at full scale, e.g. 2000 (0: none)",
    )
    g.add_argument("--seed", type=int, default=None, metavar="N", help="seed of the noise (0)")
    g.add_argument(
        "--crf",
        type=int,
        default=None,
        metavar="N",
        help="H.264 constant rate factor, 0 (best) to 51 (20)",
    )
    g.add_argument(
        "--plane-noise",
        type=float,
        default=None,
        metavar="PX",
        help="clicking error added to the plane points' pixels, px (0)",
    )
    c = p.add_argument_group("calibration images (with --camera)")
    c.add_argument(
        "--chessboard",
        default=None,
        metavar="COLSxROWS",
        help="render a chessboard of COLSxROWS inner corners instead of a movie",
    )
    c.add_argument(
        "--square", type=float, default=None, metavar="M", help="side of a square, m (0.025)"
    )
    c.add_argument(
        "--poses",
        type=int,
        default=None,
        metavar="N",
        help="images, each a different pose of the board (15)",
    )
    c.add_argument(
        "--out-dir",
        default=None,
        metavar="DIR",
        help="folder for board_NN.png, camera_truth.json, corners.csv, poses.json",
    )
