"""Movie benchmarks (issue 6): frames per second of ``render`` and ``swing-plane``.

Run: ``python benchmarks/bench_render.py [--quick] [--frames N] [--json FILE] [--labcam]``.
Prints a table. Figures, not asserts: timings belong here, never in tests. ``--labcam`` times
only the lab camera (``render --camera``, issue 21) at 960x720: sharp, with a 1/60 s exposure
of 8 sub-frames and 2 grey levels of noise, and the H.264 encoding of such a movie.

For each configuration it times a stretch of frames drawn from the paper's 1000 s MuJoCo run
(the simulation itself is timed separately) and encoded to a real file, and estimates the wall
time of the issue's target movie: 60 s at 30 fps (1800 frames) of the 1000 s run, plus the
simulation. Rendering uses software OpenGL (Mesa llvmpipe under EGL or OSMesa) on this 2-core
machine; other jobs run concurrently, so each figure is the best of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np

import swingspring_mj as ss
from swingspring_mj.analysis.movies import _video
from swingspring_mj.analysis.movies import render as _render
from swingspring_mj.analysis.movies import swing_plane as _swing_plane

TARGET_FRAMES = 1800  # 60 s at 30 fps
WIDTH, HEIGHT = 640, 360


def _best(fn, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def time_frames(make, times, repeat: int) -> float:
    """Best wall time per frame of ``make(times) -> frames`` drawing without encoding, s."""
    with make() as drawer:
        drawer.frame(times[0])  # warm up (context, fonts, first-time allocations)
        return _best(lambda: [drawer.frame(t) for t in times], repeat) / len(times)


def time_movie(render, traj, ext: str, n_frames: int, repeat: int) -> float:
    """Wall time per frame of drawing + encoding a whole ``n_frames`` movie, s.

    Includes the fixed costs (renderer, azimuth fit, GIF palette frames, encoder start and
    finish) spread over the frames, so the extrapolation to 1800 frames is an upper bound.
    """
    fps = _video.DEFAULT_FPS[ext]
    speed = traj.duration / (TARGET_FRAMES / 30.0)  # the 1000 s run in 60 s at 30 fps
    timing = _video.MovieTiming(
        duration=n_frames * speed / fps, fps=fps, speed=speed, n_frames=n_frames
    )
    with tempfile.TemporaryDirectory() as tmp:

        def once():
            req = _video.check_movie_request(
                os.path.join(tmp, f"m{ext}"), width=WIDTH, height=HEIGHT, force=True
            )
            render(traj, req, timing, progress=False)

        return _best(once, repeat) / n_frames


def time_cli(command: str) -> float:
    """Wall time of the real command for the target movie (1000 s run, 60 s at 30 fps), s."""
    from swingspring_mj import cli

    with tempfile.TemporaryDirectory() as tmp:
        argv = [command, "--duration", "1000", "--fps", "30", "--speed", f"{1000 / 60:.10g}"]
        argv += ["--out", os.path.join(tmp, "m.mp4")]
        t0 = time.perf_counter()
        code = cli.main(argv)
        wall = time.perf_counter() - t0
    if code != 0:
        raise SystemExit(f"{command} failed with status {code}")
    return wall


LAB_WIDTH, LAB_HEIGHT = 960, 720


def lab_rows(row, n: int, repeat: int) -> None:
    """The lab camera's figures (960x720, a 5 cm swing of 5 s): drawing only, and one movie
    encoded (MP4, CRF 20), per frame."""
    from swingspring_mj.analysis.movies import labcam

    state = ss.InitialState(pos=(0.05, 0.0, 0.02), vel=(0.0, 0.1, 0.0))
    traj = ss.simulate("exact", state, duration=5.0)
    times = np.arange(n) / 30.0
    cases = [
        ("floor", "low", 0.0),
        ("floor", "medium", 0.0),
        ("floor", "low", 1 / 60),
        ("floor", "medium", 1 / 60),
        ("oblique", "medium", 0.0),
        ("oblique", "medium", 1 / 60),
    ]
    print(f"{'case (960x720, lab camera)':40s} {'ms/frame':>8s} {'frames/s':>8s}")
    for preset, quality, exposure in cases:
        cam = labcam.lab_camera(traj.params, width=LAB_WIDTH, height=LAB_HEIGHT, preset=preset)
        ex = labcam.check_exposure(30.0, exposure=exposure, noise=2.0 if exposure else 0.0)

        def make(cam=cam, ex=ex, quality=quality):
            return labcam.LabRenderer(traj, cam, ex, quality=quality)

        with make() as r:
            r.frame(0.0, 0)  # warm up
            per = _best(lambda r=r: [r.frame(float(t), k) for k, t in enumerate(times)], repeat)
        blur = f", blur 1/{1 / exposure:.0f} s x8 + noise" if exposure else ", sharp"
        row(f"--camera {preset} --quality {quality}{blur}", per / n, est=False)
    cam = labcam.lab_camera(traj.params, width=LAB_WIDTH, height=LAB_HEIGHT, preset="floor")
    ex = labcam.check_exposure(30.0, exposure=1 / 60, noise=2.0)
    timing = _video.MovieTiming(duration=(n - 1) / 30.0, fps=30.0, speed=1.0, n_frames=n)
    with tempfile.TemporaryDirectory() as tmp:
        req = _video.check_movie_request(
            os.path.join(tmp, "lab.mp4"), width=LAB_WIDTH, height=LAB_HEIGHT, force=True
        )
        t0 = time.perf_counter()
        labcam.render_lab_movie(traj, req, timing, cam, ex, quality="low", progress=False)
        per = (time.perf_counter() - t0) / n
    row(f"floor low blur + MP4 + truth, {n} fr", per, est=False)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer frames, one repeat")
    ap.add_argument("--frames", type=int, default=None, help="frames per timing (60)")
    ap.add_argument("--repeat", type=int, default=None, help="repeats, best taken (2)")
    ap.add_argument(
        "--full",
        action="store_true",
        help="also run the real commands for the 60 s target movie end to end (minutes)",
    )
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    ap.add_argument("--labcam", action="store_true", help="only the lab camera's figures")
    args = ap.parse_args(argv)
    n = args.frames or (20 if args.quick else 60)
    n_movie = 60 if args.quick else 300
    repeat = args.repeat or (1 if args.quick else 2)

    backend = _render.ensure_rendering()
    rows = []

    def row(name, per_frame_s, est=True):
        fps = 1.0 / per_frame_s
        entry = {"case": name, "ms_per_frame": 1e3 * per_frame_s, "fps": fps}
        if est:
            entry["est_s"] = sim_s + TARGET_FRAMES * per_frame_s
        rows.append(entry)
        tail = f" {entry['est_s']:10.0f}" if est else ""
        print(f"{name:40s} {1e3 * per_frame_s:8.1f} {fps:8.1f}{tail}")

    if args.labcam:
        print(f"MUJOCO_GL={backend}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}")
        lab_rows(row, 10 if args.quick else 30, repeat)
        if args.json:
            with open(args.json, "w") as fh:
                json.dump({"backend": backend, "rows": rows}, fh, indent=2)
        return 0
    t0 = time.perf_counter()
    traj = ss.simulate("mujoco", duration=1000.0)
    sim_s = time.perf_counter() - t0
    times = np.linspace(100.0, 1000.0 * n / TARGET_FRAMES + 100.0, n)
    print(f"MUJOCO_GL={backend}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}")
    print(f"1000 s mujoco run: {sim_s:.1f} s; {n} frames per timing, best of {repeat}")
    print()

    print(f"{'case (640x360)':40s} {'ms/frame':>8s} {'frames/s':>8s} {'60 s movie':>10s}")
    for view in ("both", "side", "top"):
        for quality in ("low", "medium", "high"):
            if args.quick and quality == "high":
                continue

            def make(view=view, quality=quality):
                return _render.SpringRenderer(
                    traj, width=WIDTH, height=HEIGHT, view=view, quality=quality, speed=16.7
                )

            row(f"render --view {view} --quality {quality}", time_frames(make, times, repeat))
    for ext in (".mp4", ".gif"):
        per = time_movie(_render.render_movie, traj, ext, n_movie, 1)
        row(f"render both medium + {ext[1:].upper()}, {n_movie} fr", per)

    def make_plane():
        return _swing_plane.SwingPlaneAnimator(traj, width=WIDTH, height=HEIGHT, speed=16.7)

    row("swing-plane (draw only)", time_frames(make_plane, times, repeat))
    for ext in (".mp4", ".gif"):
        per = time_movie(_swing_plane.render_swing_plane, traj, ext, n_movie, 1)
        row(f"swing-plane + {ext[1:].upper()}, {n_movie} fr", per)
    print()
    print(
        f"'60 s movie' = the 1000 s simulation ({sim_s:.0f} s) + {TARGET_FRAMES} frames (60 s at "
        "30 fps) at that rate, in s; target < 180 s"
    )
    print()
    lab_rows(row, 10 if args.quick else 30, repeat)
    full = {}
    if args.full:
        print()
        for command in ("render", "swing-plane"):
            full[command] = time_cli(command)
            print(
                f"{command} --duration 1000 (60 s MP4 at 30 fps), end to end: {full[command]:.0f} s"
            )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(
                {"backend": backend, "sim_s": sim_s, "rows": rows, "full_s": full}, fh, indent=2
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
