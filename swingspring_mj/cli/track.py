"""The ``swingspring track VIDEO --out clip.csv`` command: the bob's path from a video.

Every option is checked before the video is decoded (the outputs, the plane points, the
calibration, the colour and the region); the CSV, and the overlay movie, are written
atomically and only when everything succeeded (with ``--measure``, the measurement too).
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path

from swingspring_mj.cli._common import add_flags, dumps
from swingspring_mj.core._errors import InputError


def _ints(text: str, n: int, what: str, parameter: str) -> tuple[int, ...]:
    try:
        vals = tuple(int(p) for p in text.split(","))
    except ValueError:
        vals = ()
    if len(vals) != n:
        raise InputError(
            f"{what} = {text!r}: give {n} integers separated by commas", parameter=parameter
        )
    return vals


def _colour(text: str | None):
    from swingspring_mj.video._detect import ColourModel

    if text is None or text.strip().lower() == "auto":
        return None
    rgb = _ints(text, 3, "bob colour", "bob_color")
    if any(not 0 <= c <= 255 for c in rgb):
        raise InputError(
            f"bob colour = {text!r}: each of R,G,B must be 0-255", parameter="bob_color"
        )
    return ColourModel.from_rgb(rgb)  # type: ignore[arg-type]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``track`` sub-command."""
    p = subparsers.add_parser(
        "track",
        help="track the bob in a video (MP4/MOV/AVI/MKV) into a t,x,y CSV for measure",
        description="Find the bob in every frame of a video of a swinging spring and write "
        "its path in the horizontal plane through its rest position (t,x,y in s and m, plus "
        "the image centre u,v and a quality), readable by swingspring measure. Frames "
        "without the bob are left out and counted.",
    )
    add_flags(
        p,
        plane_points="--plane-points",
        camera="--camera",
        scale="--scale",
        view="--view",
        bob_color="--bob-color",
        roi="--roi",
        start="--start",
        end="--end",
        overlay="--overlay",
        board="--board",
    )
    p.add_argument("video", metavar="VIDEO", help="the video file (MP4, MOV, AVI, MKV)")
    p.add_argument("--out", required=True, metavar="FILE.csv", help="the tracked path (CSV)")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    g = p.add_argument_group("pixels to metres (default: image pixels, with a warning)")
    g.add_argument(
        "--plane-points",
        metavar="FILE",
        help="CSV u,v,x,y: four or more image points (px) and their coordinates in "
        "the bob's rest plane (m, seen from above); a homography",
    )
    g.add_argument(
        "--camera",
        metavar="CALIB.json",
        help="camera calibration from swingspring calibrate: points are undistorted first",
    )
    g.add_argument(
        "--scale",
        type=float,
        metavar="M_PER_PX",
        help="size of a pixel in the rest plane, m, for a vertical camera axis",
    )
    g.add_argument(
        "--view",
        choices=("up", "down"),
        help="with --scale: the camera looks up at the bob (mirror image, corrected) or down on it",
    )
    g.add_argument(
        "--max-reprojection",
        type=float,
        default=2.0,
        metavar="PX",
        help="largest RMS reprojection error of the plane points accepted, px (2)",
    )
    g = p.add_argument_group("finding the bob")
    g.add_argument(
        "--bob-color",
        default="auto",
        metavar="auto|R,G,B",
        help="the bob's colour (auto: the moving blob of the first seconds)",
    )
    g.add_argument("--roi", metavar="X,Y,W,H", help="search only this rectangle, px")
    g.add_argument("--start", type=float, metavar="S", help="first time to track, s")
    g.add_argument("--end", type=float, metavar="S", help="last time to track, s")
    g.add_argument("--threads", type=int, metavar="N", help="decoder threads (OpenCV's choice)")
    g = p.add_argument_group("results")
    g.add_argument(
        "--measure",
        action="store_true",
        help="measure the precession of the tracked path and print it too",
    )
    g.add_argument(
        "--overlay",
        metavar="FILE.mp4",
        help="the video with the detected centre, swing plane and azimuth drawn",
    )
    g.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``swingspring track``; returns the exit status (errors raise SwingSpringError)."""
    from swingspring_mj.core._io import atomic_path, check_output_path
    from swingspring_mj.video._calibration import load_calibration
    from swingspring_mj.video._mapping import pixel_map, read_plane_points
    from swingspring_mj.video._reader import VideoReader, import_cv2

    import_cv2()
    out = check_output_path(args.out, force=args.force, extensions=(".csv",))
    if args.overlay is not None:
        check_output_path(args.overlay, force=args.force, extensions=(".mp4",), parameter="overlay")
        if check_output_path(args.overlay, force=True).resolve() == out.resolve():
            raise InputError("--overlay and --out name the same file", parameter="overlay")
    video = Path(args.video)
    for name, path in (("out", out), ("overlay", args.overlay)):
        # --force allows overwriting outputs, never the clip being read (its only copy)
        if path is not None and video.exists() and Path(path).resolve() == video.resolve():
            flag = "--out" if name == "out" else "--overlay"
            raise InputError(
                f"{flag} {str(path)!r} is the video being tracked: give another file name",
                parameter=name,
            )
    colour = _colour(args.bob_color)
    roi = _ints(args.roi, 4, "roi", "roi") if args.roi is not None else None
    if not (math.isfinite(args.max_reprojection) and args.max_reprojection > 0):
        raise InputError(f"--max-reprojection {args.max_reprojection!r}: give a number of px > 0")
    if args.threads is not None and not 1 <= args.threads <= 64:
        raise InputError(f"--threads {args.threads}: give 1 to 64 decoder threads")
    points = read_plane_points(args.plane_points) if args.plane_points else None
    camera = load_calibration(args.camera) if args.camera else None
    reader = VideoReader(args.video, start=args.start, end=args.end, threads=args.threads)
    pmap = pixel_map(
        width=reader.width,
        height=reader.height,
        plane_points=points,
        plane_source=args.plane_points or "",
        camera=camera,
        scale=args.scale,
        view=args.view,
        max_reprojection_px=args.max_reprojection,
    )
    from swingspring_mj.video._track import track_video

    result = track_video(reader, pmap, colour=colour, roi=roi)
    summary = result.summary()
    measured = None
    with atomic_path(out, keep_suffix=True) as tmp:
        with open(tmp, "w") as fh:
            result.write_csv(fh, str(args.video))
        if args.measure or args.overlay:
            from swingspring_mj.measure._files import measure_file

            try:
                measured = measure_file(tmp, warn=False)
            except InputError as exc:
                if args.measure:
                    raise InputError(
                        f"tracked {result.frames_found} of {result.frames_read} frames, but the "
                        f"path cannot be measured: {exc}"
                    ) from None
                summary["overlay_note"] = f"no swing plane drawn: {exc}"
        if args.overlay:
            from swingspring_mj.analysis.movies.track_overlay import write_overlay

            write_overlay(reader, args.overlay, result, measured, force=args.force)
    for w in result.warnings:
        warnings.warn(w, stacklevel=1)
    if args.json:
        obj = {"track": summary, "out": str(out)}
        if args.measure and measured is not None:
            obj["measurement"] = measured.as_dict()
        print(dumps(obj))
    else:
        _print_summary(summary, result, out, args)
        if args.measure and measured is not None:
            print()
            print(measured.table())
    if measured is not None and args.measure and args.json:
        for w in measured.warnings:
            print(f"swingspring: warning: {w}", file=sys.stderr)
    return 0


def _print_summary(s: dict, result, out, args: argparse.Namespace) -> None:
    ft = s["frame_times"]
    print(
        f"video         {s['video']['path']} ({s['video']['width']}x{s['video']['height']}, "
        f"codec {s['video']['codec']})"
    )
    print(
        f"frames        {s['frames_read']} read, {s['frames_found']} found, "
        f"{s['frames_missing']} without the bob, {s['frames_rejected']} rejected"
    )
    if ft["fps_median"]:
        print(
            f"frame rate    {ft['fps_median']:.3f}/s median, {ft['fps_mean']:.3f}/s mean; "
            f"intervals {1e3 * ft['interval_min_s']:.2f}-{1e3 * ft['interval_max_s']:.2f} ms "
            "(container timestamps)"
        )
    rgb = ",".join(map(str, s["bob_colour_rgb"]))
    print(
        f"bob           colour RGB {rgb} ({s['bob_colour_source']}), median quality "
        f"{s['quality_median']:.2f}"
    )
    if s["pixel_noise_px"] is not None:
        print(f"pixel noise   {s['pixel_noise_px']:.3g} px per coordinate (estimated)")
    for note in result.pixel_map.notes:
        print(f"map           {note}")
    pm = result.pixel_map
    if pm.camera_centre_m is not None:
        xyz = ", ".join(f"{v:.4g}" for v in pm.camera_centre_m)
        print(
            f"camera        centre {xyz} m in the rest plane's frame, z up "
            f"({pm.camera_centre_source}); in the CSV's header, for swingspring fit"
        )
    elif pm.kind != "image":
        print(
            "camera        centre unknown without --camera CALIB.json (for swingspring fit give "
            "--camera-position X,Y,Z)"
        )
    if "overlay_note" in s:
        print(f"overlay       {s['overlay_note']}")
    print(f"wrote         {out}" + (f" and {args.overlay}" if args.overlay else ""))
