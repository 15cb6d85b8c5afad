"""Coverage of ``swingspring fit``'s 95 % intervals over seeds (issue 22, validation).

    python -m swingspring_mj.analysis.study_fit_coverage [--seeds N] [--duration S] [--json FILE]

For each seed a lab spring (analysis/make_tracked_sample.py's, ``l = 0.4 m``, ``m = 0.2 kg``)
with hidden parameters drawn at random - detuning ``omega_Z / (2 omega_R)`` in 0.985-1.025,
spring damping 0-4e-4 N s/m, linear drag 2e-4-1.2e-3 N s/m, origin offset within 10 cm, start
8-14 mm out - is run by the project's own MJCF (analysis/fit_clips.py ``model_run``) and by the
``exact`` engine's equations with the same losses (``exact_run``), degraded to a camera clip (30
fps, jitter, 0.5 mm noise, 3 % dropped frames, x-y only) and fitted. Printed: per parameter
and source the fraction of seeds whose truth lies in the 95 % interval (near 0.95 when the
intervals are right), the median |error| / half-width, and the failures. The fits run one at a
time in this process (a study of the estimator, not of the machine).
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

NAMES = (
    "swing_frequency_hz",
    "bounce_frequency_hz",
    "tuning_ratio",
    "spring_damping_n_s_per_m",
    "linear_drag_n_s_per_m",
)


def draw(rng: np.random.Generator):
    from swingspring_mj.analysis.make_tracked_sample import lab_spring, lab_state

    detuning = rng.uniform(0.985, 1.025)
    params = lab_spring(detuning=detuning)
    state = lab_state(params, x0=rng.uniform(0.008, 0.014), push=rng.uniform(0.1, 0.4))
    truth = {
        "swing_frequency_hz": params.omega_R / (2 * math.pi),
        "bounce_frequency_hz": params.omega_Z / (2 * math.pi),
        "tuning_ratio": detuning,
        "spring_damping_n_s_per_m": rng.uniform(0.0, 4e-4),
        "linear_drag_n_s_per_m": rng.uniform(2e-4, 1.2e-3),
    }
    offset = (*rng.uniform(-0.1, 0.1, 2), 0.0)
    return params, state, truth, offset


def one(source: str, seed: int, duration: float) -> dict:
    from swingspring_mj.analysis.fit_clips import exact_run, model_run
    from swingspring_mj.analysis.make_tracked_sample import degrade
    from swingspring_mj.fit import fit_clip

    rng = np.random.default_rng(seed)
    params, state, truth, offset = draw(rng)
    make = exact_run if source == "exact" else model_run
    run = make(
        params,
        state,
        duration + 1.0,
        spring_damping=truth["spring_damping_n_s_per_m"],
        linear_drag=truth["linear_drag_n_s_per_m"],
    )
    clip = degrade(run, duration=duration, offset_m=offset, seed=seed + 1)
    t0 = time.process_time()
    res = fit_clip(clip["t"], clip["x"], clip["y"], mass=params.m, gravity=params.g, compare=False)
    out = {"source": source, "seed": seed, "cpu_s": time.process_time() - t0}
    out["converged"] = res.converged
    out["reaches_noise"] = res.reaches_noise
    for name in NAMES:
        value = getattr(res, name)
        ci = getattr(res, name + "_ci95")
        out[name] = {
            "truth": truth[name],
            "value": value,
            "ci95": ci,
            "inside": ci is not None and ci[0] <= truth[name] <= ci[1],
            "z": (value - truth[name]) / (0.5 * (ci[1] - ci[0]))
            if ci and value is not None
            else None,
        }
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=30, help="seeds per source (30)")
    ap.add_argument("--first-seed", type=int, default=0, help="first seed (0)")
    ap.add_argument("--duration", type=float, default=100.0, help="clip length, s (100)")
    ap.add_argument("--sources", default="model,exact", help="model,exact")
    ap.add_argument("--json", metavar="FILE", help="write every fit's numbers as JSON")
    args = ap.parse_args(argv)
    rows, failures = [], []
    sources = args.sources.split(",")
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        for source in sources:
            try:
                row = one(source, 1000 + seed, args.duration)
            except Exception as exc:  # a study records a failure and goes on
                failures.append({"source": source, "seed": 1000 + seed, "error": str(exc)[:200]})
                print(f"{source} seed {seed}: failed ({str(exc)[:80]})", flush=True)
                continue
            rows.append(row)
            flags = " ".join(
                f"{n.split('_')[0]}:{'in' if row[n]['inside'] else 'OUT'}" for n in NAMES
            )
            print(f"{source} seed {seed}: {row['cpu_s']:.1f} s CPU, {flags}", flush=True)
    print(f"\n{len(rows)} fits, {len(failures)} failures, duration {args.duration:g} s")
    for source in args.sources.split(","):
        sel = [r for r in rows if r["source"] == source]
        if not sel:
            continue
        cpu = np.median([r["cpu_s"] for r in sel])
        print(f"\nsource {source}: {len(sel)} fits, median CPU {cpu:.1f} s")
        print(
            f"  converged {sum(r['converged'] for r in sel)}, reach the noise "
            f"{sum(r['reaches_noise'] for r in sel)}"
        )
        for name in NAMES:
            inside = [r[name]["inside"] for r in sel]
            zs = [abs(r[name]["z"]) for r in sel if r[name]["z"] is not None]
            print(
                f"  {name:28s} coverage {np.mean(inside):.2f} ({sum(inside)}/{len(inside)}), "
                f"median |err|/half-width {np.median(zs):.2f}"
            )
    for f in failures:
        print("failed:", f)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"rows": rows, "failures": failures}, fh, indent=2, default=float)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
