"""The precession measured from videos the project did not render with MuJoCo: the targets of
``swingspring track`` (docs/film_your_spring.md).

Run::

    nice -n 5 python -m swingspring_mj.analysis.study_video --out video_study/

Cases (lab spring of the shipped tracked sample: ``l = 0.4 m``, bounce 1 % above twice the
swing, 1.2 cm out and 2.4 cm up; the ``exact`` engine; 960x720, 30 fps with 0.1-frame
timestamp jitter, H.264 crf 23, motion blur over half a frame, 3 grey levels of sensor noise,
drawn by :mod:`swingspring_mj.analysis.synth_video`):

- ``floor``: a camera on the floor 0.9 m below the rest position, looking up (0.5 deg off
  vertical), 5 minutes, tracked with ``--scale --view up``;
- ``oblique``: a camera 0.9 m away at 50 deg elevation, 5 minutes, nine plane points (a 3x3 grid
  of +-6 cm in the rest plane) clicked with 0.5 px Gaussian error, ``--plane-points``;
- ``floor_2min`` and ``oblique_2min``: the first two minutes of each (``--end 120``).

For each: the precession per cycle measured on the tracked CSV (``swingspring measure``'s
windowed method) against the truth, the same measurement on the true positions at the same
frame times (so the difference is what the video path adds), with the stated standard error
and the error in units of it; the engine's own conic value of the whole run is printed too.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from swingspring_mj.analysis import synth_video as sv
from swingspring_mj.analysis.make_tracked_sample import clean_run, lab_spring, lab_state
from swingspring_mj.measure._files import measure_file
from swingspring_mj.measure._tracked import measure_arrays


def _truth_only(run, cam, video: Path, duration: float) -> sv.RenderedClip:
    """The truth of a clip rendered earlier (same times and trajectory), without drawing it."""
    from scipy.interpolate import CubicHermiteSpline

    t = sv.frame_times(duration, 30.0, 0.1)
    world = CubicHermiteSpline(run.t, run.pos, run.vel)(t)
    radius = cam.K[0, 0] * 0.012 / cam.depth(world)
    ok = np.ones(t.size, bool)
    return sv.RenderedClip(video, t, cam.project(world), world, radius, cam, "reused", ok)


def _truth(clip: sv.RenderedClip, end: float | None):
    sel = np.ones(clip.t.size, bool) if end is None else clip.t <= end
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return measure_arrays(clip.t[sel], clip.world[sel, 0], clip.world[sel, 1])


def _row(name: str, csv: Path, clip: sv.RenderedClip, end: float | None, seconds: float) -> dict:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        got = measure_file(csv, warn=False)
    true = _truth(clip, end)
    err = got.precession_per_cycle_deg - true.precession_per_cycle_deg
    se = got.precession_per_cycle_stderr_deg
    return {
        "case": name,
        "measured_deg": got.precession_per_cycle_deg,
        "stated_stderr_deg": se,
        "truth_deg": true.precession_per_cycle_deg,
        "truth_stderr_deg": true.precession_per_cycle_stderr_deg,
        "error_deg": err,
        "error_in_stderr": err / se if se else math.nan,
        "cycles": got.n_cycles,
        "noise_mm": 1e3 * got.noise_m,
        "track_s": seconds,
    }


def bounce_leak(duration: float = 300.0, noise_m: float = 1e-4, seed: int = 3) -> list[dict]:
    """What the windowed measurement does with the bounce seen by an oblique camera.

    A camera at elevation ``e`` sees the bob's height ``z`` as a horizontal shift ``z cot e``
    away from it (in the rest plane, along the camera's horizontal direction). The true
    ``x, y`` (30 fps, ``noise_m`` Gaussian noise) are measured as they are and with that shift
    added for ``e`` = 50 and 30 deg along ``y`` and along the diagonal; returns one row each.
    """
    params = lab_spring()
    run = clean_run(params, lab_state(params), duration + 1.0)
    from scipy.interpolate import CubicHermiteSpline

    t = np.arange(0.0, duration, 1.0 / 30.0)
    x, y, z = CubicHermiteSpline(run.t, run.pos, run.vel)(t).T
    rng = np.random.default_rng(seed)
    nx, ny = rng.normal(0.0, noise_m, (2, t.size))
    rows = []
    for label, elev, direction in (
        ("none", None, (0.0, 0.0)),
        ("50 deg, along y", 50.0, (0.0, 1.0)),
        ("50 deg, diagonal", 50.0, (math.sqrt(0.5), math.sqrt(0.5))),
        ("30 deg, along y", 30.0, (0.0, 1.0)),
    ):
        k = 0.0 if elev is None else 1.0 / math.tan(math.radians(elev))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = measure_arrays(t, x + k * direction[0] * z + nx, y + k * direction[1] * z + ny)
        rows.append(
            {
                "leak": label,
                "measured_deg": r.precession_per_cycle_deg,
                "stated_stderr_deg": r.precession_per_cycle_stderr_deg,
                "noise_mm": 1e3 * r.noise_m,
                "cycles": r.n_cycles,
            }
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="folder for the clips, CSVs and results.json")
    ap.add_argument("--duration", type=float, default=300.0, help="clip length, s (300)")
    ap.add_argument("--leak-only", action="store_true", help="only the bounce-leak check")
    ap.add_argument("--reuse", action="store_true", help="track the clips already in --out")
    args = ap.parse_args(argv)
    print("bounce leak of an oblique camera (true x, y + z cot(elevation), 0.1 mm noise):")
    leak = bounce_leak(args.duration)
    base = leak[0]["measured_deg"]
    for r in leak:
        print(
            f"  {r['leak']:18s} {r['measured_deg']:9.4f} +- {r['stated_stderr_deg']:.4f} deg "
            f"(change {r['measured_deg'] - base:+.4f}), noise estimate {r['noise_mm']:.3f} mm"
        )
    if args.leak_only:
        return 0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    params = lab_spring()
    run = clean_run(params, lab_state(params), args.duration + 2.0)
    from swingspring_mj import measure_precession

    conic = measure_precession(run).precession_per_cycle_deg
    rng = np.random.default_rng(5)
    rows = []
    cams = {
        "floor": sv.floor_camera(960, 720, distance=0.9, hfov_deg=40.0),
        "oblique": sv.oblique_camera(960, 720, elevation_deg=50.0, distance=0.9, hfov_deg=40.0),
    }
    grid = np.array([[x, y, 0.0] for y in (-0.06, 0.0, 0.06) for x in (-0.06, 0.0, 0.06)])
    for name, cam in cams.items():
        video = out / f"{name}.mp4"
        t0 = time.perf_counter()
        ball = sv.Ball() if name == "oblique" else sv.Ball(colour=(60, 210, 235))
        if args.reuse and video.exists():
            clip = _truth_only(run, cam, video, args.duration)
        else:
            clip = sv.render_clip(
                run,
                cam,
                video,
                duration=args.duration,
                fps=30.0,
                jitter=0.1,
                ball=ball,
                plane_marks=grid if name == "oblique" else None,
            )
        print(
            f"{name}: rendered {clip.t.size} frames in {time.perf_counter() - t0:.0f} s "
            f"({clip.encoder}), ball radius {clip.radius_px.mean():.1f} px"
        )
        if name == "floor":
            # the scale in the rest plane: its distance from the camera over the focal length
            depth = float(cam.depth(np.zeros((1, 3)))[0])
            opts = ["--scale", f"{depth / float(cam.K[0, 0]):.10g}", "--view", "up"]
        else:
            uv = cam.project(grid) + rng.normal(0.0, 0.5, (len(grid), 2))
            pts = out / "plane_points.csv"
            pts.write_text(
                "u,v,x,y\n"
                + "".join(
                    f"{a:.2f},{b:.2f},{p[0]:g},{p[1]:g}\n"
                    for (a, b), p in zip(uv, grid, strict=True)
                )
            )
            opts = ["--plane-points", str(pts)]
        for end in (None, 120.0):
            label = name if end is None else f"{name}_2min"
            csv = out / f"{label}.csv"
            extra = [] if end is None else ["--end", f"{end:g}"]
            t0 = time.perf_counter()
            # the command as a user runs it (a fresh process: its memory and time are its own)
            status = subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "swingspring_mj",
                    "track",
                    str(video),
                    "--out",
                    str(csv),
                    "--force",
                    *opts,
                    *extra,
                ],
                check=False,
            ).returncode
            if status != 0:
                raise SystemExit(f"track failed on {label}")
            rows.append(_row(label, csv, clip, end, time.perf_counter() - t0))
    print(f"\nengine (exact), conic fit over the whole run: {conic:.4f} deg per cycle\n")
    print(
        f"{'case':14s} {'measured':>10s} {'+-':>7s} {'truth':>10s} {'error':>8s} "
        f"{'err/se':>7s} {'cycles':>6s} {'noise mm':>8s}"
    )
    for r in rows:
        print(
            f"{r['case']:14s} {r['measured_deg']:10.4f} {r['stated_stderr_deg']:7.4f} "
            f"{r['truth_deg']:10.4f} {r['error_deg']:+8.4f} {r['error_in_stderr']:+7.2f} "
            f"{r['cycles']:6d} {r['noise_mm']:8.3f}"
        )
    (out / "results.json").write_text(
        json.dumps({"engine_conic_deg": conic, "cases": rows, "bounce_leak": leak}, indent=2)
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
