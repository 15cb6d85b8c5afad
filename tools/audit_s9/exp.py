"""Audit of the experimenter's path on springs the tests do not use (session 9, labaudit).

python /tmp/labaudit/exp.py CASE [--out DIR]

Each case: a truth run (exact engine, or exact + losses), a synthetic video (OpenCV renderer,
analysis/synth_video.py), then the CLI as a user runs it: track -> measure --json -> fit --json,
every number compared with the truth and the printed uncertainty.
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
from types import SimpleNamespace

import numpy as np

from swingspring_mj import measure_precession, simulate
from swingspring_mj.analysis import synth_video as sv
from swingspring_mj.analysis.make_tracked_sample import lab_spring
from swingspring_mj.core._state import InitialState
from swingspring_mj.measure._tracked import measure_arrays

PY = sys.executable


def cli(*args: str, ok: tuple[int, ...] = (0,)) -> subprocess.CompletedProcess:
    t0 = time.process_time()
    r = subprocess.run(
        ["nice", "-n", "5", PY, "-m", "swingspring_mj", *args], capture_output=True, text=True
    )
    if r.returncode not in ok:
        print("FAILED", args, r.returncode, r.stdout[-2000:], r.stderr[-3000:])
        raise SystemExit(1)
    for line in r.stderr.splitlines():
        print("   stderr:", line[:400])
    return r


CASES = {
    # name: spring, state, camera, clip
    "long_floor": dict(
        l=0.8, detuning=1.0, m=0.35, x0=0.02, push=0.3, duration=170.0,
        cam=("floor", dict(width=640, height=480, distance=1.3, hfov_deg=45.0, tilt_deg=2.0)),
        fps=25.0, jitter=0.15, colour=(60, 200, 60), radius=0.015, drop=0.0,
    ),
    "short_detuned_oblique": dict(
        l=0.25, detuning=0.975, m=0.1, x0=0.008, push=0.25, duration=100.0,
        cam=("oblique", dict(width=480, height=360, elevation_deg=35.0, distance=0.7,
                              azimuth_deg=-60.0, hfov_deg=50.0)),
        fps=60.0, jitter=0.05, colour=(220, 120, 30), radius=0.008, drop=0.0,
    ),
    "dropped_frames": dict(
        l=0.5, detuning=1.02, m=0.2, x0=0.015, push=0.2, duration=140.0,
        cam=("oblique", dict(width=480, height=360, elevation_deg=65.0, distance=1.0,
                              azimuth_deg=30.0, hfov_deg=45.0)),
        fps=20.0, jitter=0.1, colour=(200, 60, 200), radius=0.012, drop=0.12,
    ),
    "wide_lens": dict(
        l=0.6, detuning=0.99, m=0.25, x0=0.025, push=0.2, duration=130.0,
        cam=("floor", dict(width=640, height=480, distance=0.7, hfov_deg=70.0, tilt_deg=1.0,
                            dist=(-0.22, 0.06, 0.0, 0.0, 0.0))),
        fps=30.0, jitter=0.1, colour=(40, 200, 240), radius=0.012, drop=0.0, calib=True,
    ),
    "short_clip": dict(
        l=0.4, detuning=1.01, m=0.2, x0=0.012, push=0.26, duration=50.0,
        cam=("floor", dict(width=480, height=360, distance=0.8, hfov_deg=50.0, tilt_deg=1.0)),
        fps=30.0, jitter=0.1, colour=(40, 90, 230), radius=0.012, drop=0.0,
    ),
}


def truth_run(c: dict, duration: float):
    params = lab_spring(l=c["l"], detuning=c["detuning"], m=c["m"])
    st = InitialState(
        (c["x0"], 0.0, 2.0 * c["x0"]), (0.0, c["push"] * params.omega_R * c["x0"], 0.0)
    )
    run = simulate("exact", st, params, duration=duration, sample_dt=0.005)
    return params, st, run


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("case", choices=list(CASES))
    ap.add_argument("--out", default="/tmp/labaudit/runs")
    ap.add_argument("--no-fit", action="store_true")
    args = ap.parse_args()
    c = CASES[args.case]
    out = Path(args.out) / args.case
    out.mkdir(parents=True, exist_ok=True)
    params, st, run = truth_run(c, c["duration"] + 2.0)
    res = {"case": args.case, "spring": params.as_dict(), "tuning": params.tuning}
    kind, kw = c["cam"]
    cam = sv.floor_camera(**kw) if kind == "floor" else sv.oblique_camera(**kw)
    rng = np.random.default_rng(7)
    n = round(c["duration"] * c["fps"])
    hide = rng.random(n) < c["drop"]
    if c["drop"]:
        hide[n // 3 : n // 3 + int(1.5 * c["fps"])] = True  # a hand in front for 1.5 s
    grid_step = 0.05 if c["l"] >= 0.4 else 0.03
    grid = np.array(
        [[x, y, 0.0] for y in (-grid_step, 0, grid_step) for x in (-grid_step, 0, grid_step)]
    )
    video = out / "clip.mp4"
    t0 = time.process_time()
    clip = sv.render_clip(
        SimpleNamespace(t=run.t, pos=run.pos, vel=run.vel, params=params),
        cam,
        video,
        duration=c["duration"],
        fps=c["fps"],
        jitter=c["jitter"],
        ball=sv.Ball(radius=c["radius"], colour=c["colour"]),
        plane_marks=grid if kind == "oblique" else None,
        hide=hide,
    )
    print(f"rendered {clip.t.size} frames ({clip.encoder}) in {time.process_time() - t0:.0f} s"
          f" CPU, ball {clip.radius_px.mean():.1f} px, hidden {int(hide.sum())}")
    if kind == "floor":
        depth = float(cam.depth(np.zeros((1, 3)))[0])
        opts = ["--scale", f"{depth / float(cam.K[0, 0]):.10g}", "--view", "up"]
    else:
        uv = cam.project(grid) + rng.normal(0.0, 0.5, (len(grid), 2))
        pts = out / "plane.csv"
        pts.write_text("u,v,x,y\n" + "".join(
            f"{a:.2f},{b:.2f},{p[0]:g},{p[1]:g}\n" for (a, b), p in zip(uv, grid, strict=True)))
        opts = ["--plane-points", str(pts)]
    if c.get("calib"):
        import cv2

        brng = np.random.default_rng(11)
        boards = []
        for k in range(12):
            rv = np.array([brng.uniform(-0.5, 0.5), brng.uniform(-0.5, 0.5), brng.uniform(-0.3, 0.3)])
            tv = np.array([brng.uniform(-0.1, 0.0), brng.uniform(-0.07, 0.0), brng.uniform(0.3, 0.42)])
            bp = out / f"board{k:02d}.png"
            cv2.imwrite(str(bp), sv.render_chessboard(cam, (9, 6), 0.02, rv, tv, seed=k))
            boards.append(str(bp))
        calib = out / "calib.json"
        r = cli("calibrate", *boards, "--board", "9x6", "--square", "0.02", "--out", str(calib),
                "--force")
        print(r.stdout[-1500:])
        cj = json.loads(calib.read_text())
        K = np.array(cj["camera_matrix"])
        print("calib fx", K[0, 0], "truth", cam.K[0, 0], "cx", K[0, 2], "truth", cam.K[0, 2],
              "cy", K[1, 2], cam.K[1, 2], "k1", cj["dist_coeffs"][0], "truth", cam.dist[0],
              "k2", cj["dist_coeffs"][1], cam.dist[1])
        res["calib"] = cj
        opts += ["--camera", str(calib)]
    colour_opt = []
    csv = out / "clip.csv"
    r = cli("track", str(video), "--out", str(csv), "--force", *opts, *colour_opt, "--json")
    tr = json.loads(r.stdout)["track"]
    res["track"] = {k: tr.get(k) for k in ("frames_read", "frames_found", "frames_rejected", "frames_missing",
                                           "pixel_noise_px")}
    print("track:", res["track"])
    # truths: the same measurement on the true positions at the frame times, and the conic fit
    # of the clean dense run over the same span
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        vis = clip.visible
        tm = measure_arrays(clip.t[vis], clip.world[vis, 0], clip.world[vis, 1])
        clean = simulate("exact", st, params, duration=c["duration"], sample_dt=0.02)
        conic = measure_precession(clean)
    r = cli("measure", str(csv), "--json")
    m = json.loads(r.stdout)
    rows = []
    rows.append(("step deg/cycle (vs true frames)", tm.precession_per_cycle_deg,
                 m["precession_per_cycle_deg"], m["precession_per_cycle_stderr_deg"], 1.0))
    rows.append(("step deg/cycle (vs clean conic)", conic.precession_per_cycle_deg,
                 m["precession_per_cycle_deg"], m["precession_per_cycle_stderr_deg"], 1.0))
    rows.append(("modulation period s (vs true frames)", tm.modulation_period_s,
                 m["modulation_period_s"], m["modulation_period_stderr_s"], 1.0))
    rows.append(("modulation period s (vs clean conic)", conic.modulation_period_s,
                 m["modulation_period_s"], m["modulation_period_stderr_s"], 1.0))
    res["measure"] = {k: m[k] for k in ("precession_per_cycle_deg",
                                        "precession_per_cycle_stderr_deg", "modulation_period_s",
                                        "modulation_period_stderr_s", "cycles",
                                        "swing_frequency_hz", "noise_m", "warnings")}
    res["truth_frames"] = {"step": tm.precession_per_cycle_deg,
                           "step_se": tm.precession_per_cycle_stderr_deg,
                           "period": tm.modulation_period_s, "cycles": tm.n_cycles}
    res["truth_conic"] = {"step": conic.precession_per_cycle_deg,
                          "period": conic.modulation_period_s}
    print("measure warnings:", m["warnings"])
    if not args.no_fit:
        r = cli("fit", str(csv), "--mass", f"{c['m']:g}", "--gravity", f"{params.g:g}", "--json")
        f = json.loads(r.stdout)
        res["fit"] = f
        fr, fz = params.omega_R / (2 * math.pi), params.omega_Z / (2 * math.pi)
        for name, key, truth in (
            ("swing frequency Hz", "swing_frequency_hz", fr),
            ("bounce frequency Hz", "bounce_frequency_hz", fz),
            ("tuning", "tuning_ratio", params.tuning),
            ("spring damping N s/m", "spring_damping_n_s_per_m", 0.0),
            ("linear drag N s/m", "linear_drag_n_s_per_m", 0.0),
        ):
            ci = f.get(key + "_ci95")
            v = f.get(key)
            hw = None if ci is None or None in ci else 0.5 * (ci[1] - ci[0])
            rows.append((f"fit {name} (95% ci)", truth, v, hw, 1.96))
        rows.append(("fit length m", params.l, f["length_m"], None, 1))
        rows.append(("fit stiffness N/m", params.k, f["stiffness_n_per_m"], None, 1))
        print("fit:", f["status"], "reaches noise", f["reaches_noise"], "rms",
              f["residual_rms_m"], "noise", f["noise_m"], "warnings", f["warnings"])
        print("fit precessions: meas", f["precession_per_cycle_deg"],
              f["precession_per_cycle_stderr_deg"], "model", f["model_precession_per_cycle_deg"],
              f["model_precession_per_cycle_stderr_deg"], "theory",
              f["theory_precession_per_cycle_deg"], f["theory_precession_per_cycle_stderr_deg"],
              f["theory_precession_per_cycle_error_deg"])
    print(f"\n{'quantity':40s} {'truth':>14s} {'recovered':>14s} {'+-':>10s}  z   covers")
    for name, truth, got, se, _ in rows:
        if got is None:
            print(f"{name:40s} {truth:14.7g} {'None':>14s}")
            continue
        z = (got - truth) / se if se else math.nan
        cover = "yes" if abs(z) <= 1.0 else ("2s" if abs(z) <= 2 else "NO")
        print(f"{name:40s} {truth:14.7g} {got:14.7g} {se if se else math.nan:10.3g} {z:+5.2f} {cover}")
    res["rows"] = rows
    (out / "result.json").write_text(json.dumps(res, indent=1, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
