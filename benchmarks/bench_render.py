"""Movie benchmarks (issue 6): frames per second of ``render`` and ``swing-plane``.

Run: ``python benchmarks/bench_render.py [--quick] [--frames N] [--json FILE]``. Prints a table.
Figures, not asserts: timings belong here, never in tests.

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
from swingspring_mj import _render, _swing_plane, _video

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


def time_movie(render, traj, ext: str, n_frames: int, repeat: int) -> tuple[float, float]:
    """Drawing + encoding a movie: ``(fixed, per_frame)`` wall times, s.

    Times movies of ``n_frames`` and ``2 n_frames`` frames; the difference is the marginal
    cost per frame, the rest the fixed cost (renderer, azimuth fit, encoder start and end).
    """
    fps = _video.DEFAULT_FPS[ext]
    speed = traj.duration / (TARGET_FRAMES / 30.0)  # the 1000 s run in 60 s at 30 fps

    def movie_seconds(n: int) -> float:
        timing = _video.MovieTiming(duration=n * speed / fps, fps=fps, speed=speed, n_frames=n)
        with tempfile.TemporaryDirectory() as tmp:

            def once():
                req = _video.check_movie_request(
                    os.path.join(tmp, f"m{ext}"), width=WIDTH, height=HEIGHT, force=True
                )
                render(traj, req, timing, progress=False)

            return _best(once, repeat)

    short, long = movie_seconds(n_frames), movie_seconds(2 * n_frames)
    per_frame = max(long - short, 1e-9) / n_frames
    return max(short - n_frames * per_frame, 0.0), per_frame


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer frames, one repeat")
    ap.add_argument("--frames", type=int, default=None, help="frames per timing (60)")
    ap.add_argument("--repeat", type=int, default=None, help="repeats, best taken (2)")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args(argv)
    n = args.frames or (20 if args.quick else 60)
    repeat = args.repeat or (1 if args.quick else 2)

    backend = _render.ensure_rendering()
    t0 = time.perf_counter()
    traj = ss.simulate("mujoco", duration=1000.0)
    sim_s = time.perf_counter() - t0
    times = np.linspace(100.0, 1000.0 * n / TARGET_FRAMES + 100.0, n)
    print(f"MUJOCO_GL={backend}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}")
    print(f"1000 s mujoco run: {sim_s:.1f} s; {n} frames per timing, best of {repeat}")
    print()
    rows = []

    def row(name, per_frame_s, fixed_s=None):
        fps = 1.0 / per_frame_s
        est = sim_s + (fixed_s or 0.0) + TARGET_FRAMES * per_frame_s
        rows.append(
            {
                "case": name,
                "ms_per_frame": 1e3 * per_frame_s,
                "fps": fps,
                "fixed_s": fixed_s,
                "est_s": est,
            }
        )
        fixed = "" if fixed_s is None else f"{fixed_s:8.1f}"
        print(f"{name:36s} {1e3 * per_frame_s:8.1f} {fps:8.1f} {fixed:>8s} {est:10.0f}")

    print(
        f"{'case (640x360)':36s} {'ms/frame':>8s} {'frames/s':>8s} {'fixed s':>8s} "
        f"{'60 s movie':>10s}"
    )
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
        fixed, per = time_movie(_render.render_movie, traj, ext, n, repeat)
        row(f"render both medium + {ext[1:].upper()} encode", per, fixed)

    def make_plane():
        return _swing_plane.SwingPlaneAnimator(traj, width=WIDTH, height=HEIGHT, speed=16.7)

    row("swing-plane (draw only)", time_frames(make_plane, times, repeat))
    for ext in (".mp4", ".gif"):
        fixed, per = time_movie(_swing_plane.render_swing_plane, traj, ext, n, repeat)
        row(f"swing-plane + {ext[1:].upper()} encode", per, fixed)
    print()
    print(
        f"'60 s movie' = the 1000 s simulation ({sim_s:.0f} s) + fixed cost + {TARGET_FRAMES} "
        "frames (60 s at 30 fps), in s; target < 180 s"
    )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"backend": backend, "sim_s": sim_s, "rows": rows}, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
