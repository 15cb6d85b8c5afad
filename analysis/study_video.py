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
import time
import warnings
from pathlib import Path

import numpy as np

from swingspring_mj.analysis import synth_video as sv
from swingspring_mj.analysis.make_tracked_sample import clean_run, lab_spring, lab_state
from swingspring_mj.cli import main as cli_main
from swingspring_mj.measure._files import measure_file
from swingspring_mj.measure._tracked import measure_arrays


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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="folder for the clips, CSVs and results.json")
    ap.add_argument("--duration", type=float, default=300.0, help="clip length, s (300)")
    args = ap.parse_args(argv)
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
            status = cli_main(["track", str(video), "--out", str(csv), "--force", *opts, *extra])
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
        json.dumps({"engine_conic_deg": conic, "cases": rows}, indent=2)
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
