"""``swingspring fit`` on the target clip: speed and accuracy against the issue's targets.

    python benchmarks/bench_fit.py [--quick] [--json FILE]

The clip: the lab spring of the shipped tracked sample (``l = 0.4 m``, ``m = 0.2 kg``, bounce
1 % above twice the swing; analysis/make_tracked_sample.py), run by the ``exact`` engine's
equations with losses added (analysis/fit_clips.py: spring damping 2e-4 N s/m, linear drag
8e-4 N s/m, i.e. amplitude decay times 500 s for the swing and 400 s for the bounce), 5
minutes, 30 fps with 10 % frame-time jitter, 0.5 mm noise, 3 % frames dropped, origin offset,
x-y only. The fit runs in this process on one thread (``OPENBLAS_NUM_THREADS=1`` is set before
numpy loads). Targets (issue 22): fitted in under 60 s; the swing and bounce frequencies within
1e-4 relative and within their 95 % intervals; the tuning ratio within 2e-4; a damping time of
300-600 s within 5 %; trained on the first 60 %, the held-back steps predicted within 0.1 deg
per cycle. That last one is judged against the *true* steps (the same frames without noise,
measured the same way): the clip's own measured steps carry ~0.17 deg of noise each at 0.5 mm
(docs/fit.md, "Held-back cycles"), so against them the report gives the differences in units of
the combined error instead. The prediction's propagated error is ~0.03 deg with the windows
joined (docs/fit.md, "Joins"; ~0.2 deg without); the distribution over seeds is ``python -m
swingspring_mj.analysis.study_held_back``.
``--quick``: a 2-minute clip (no targets judged). ``--real``: the real-spring fit (a 2-segment
0.02 kg coil under the 0.2 kg bob of 2 cm radius, the project's real-spring MJCF with the same
losses, tuned 1 % off; ``swingspring fit --spring-mass 0.02 --segments 2 --bob-radius 0.02``) of
the same kind of clip: its time and its recovery of k, l and the frequencies.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import json
import math
import time

import numpy as np

TARGET_S = 60.0
SPRING_DAMPING = 2e-4
LINEAR_DRAG = 8e-4


def make_clip(duration: float, seed: int = 20261218):
    from swingspring_mj.analysis.fit_clips import exact_run
    from swingspring_mj.analysis.make_tracked_sample import degrade, lab_spring, lab_state

    params = lab_spring()
    run = exact_run(
        params,
        lab_state(params),
        duration + 1.0,
        spring_damping=SPRING_DAMPING,
        linear_drag=LINEAR_DRAG,
    )
    clip = degrade(run, duration=duration, seed=seed)
    # the same frames without noise: the steps the clip would show with a perfect tracker
    clean = degrade(run, duration=duration, seed=seed, noise_m=0.0)
    return params, clip, clean


def real_case(duration: float, seed: int = 20261218) -> dict:
    """The real-spring fit of a clip of the real-spring MJCF: time and recovery."""
    from swingspring_mj.analysis.fit_clips import real_run
    from swingspring_mj.analysis.make_tracked_sample import degrade, lab_spring, lab_state
    from swingspring_mj.core._params import SpringParams
    from swingspring_mj.core._tune import small_oscillations
    from swingspring_mj.core.real_spring.options import SpringOptions
    from swingspring_mj.fit._real import RealSpring, fit_real_clip

    coil = SpringOptions(spring_mass_kg=0.02, segments=2, bob_radius_m=0.02)
    base = lab_spring(detuning=1.0)
    f_r = base.omega_R / (2 * math.pi)
    k, l = RealSpring(base.m, base.g, coil).invert(f_r, 2.02 * f_r)
    params = SpringParams(m=base.m, l=l, g=base.g, k=k)
    run = real_run(
        params,
        coil,
        lab_state(params),
        duration + 1.0,
        spring_damping=SPRING_DAMPING,
        linear_drag=LINEAR_DRAG,
    )
    clip = degrade(run, duration=duration, seed=seed)
    t0, w0 = time.process_time(), time.perf_counter()
    res = fit_real_clip(
        clip["t"], clip["x"], clip["y"], mass=params.m, gravity=params.g, options=coil
    )
    cpu, wall = time.process_time() - t0, time.perf_counter() - w0
    modes = small_oscillations(params, coil)
    x = res.extra_keys

    def inside(ci, v):
        return ci is not None and ci[0] <= v <= ci[1]

    return {
        "real_duration_s": duration,
        "real_fit_cpu_s": cpu,
        "real_fit_wall_s": wall,
        "real_time_step_s": x["time_step_s"],
        "real_windows": res.windows,
        "real_k_rel_error": res.stiffness_n_per_m / k - 1,
        "real_k_in_ci": inside(x["stiffness_n_per_m_ci95"], k),
        "real_l_rel_error": res.length_m / l - 1,
        "real_l_in_ci": inside(x["length_m_ci95"], l),
        "real_swing_rel_error": res.swing_frequency_hz / modes.swing_hz - 1,
        "real_swing_in_ci": inside(res.swing_frequency_hz_ci95, modes.swing_hz),
        "real_bounce_rel_error": res.bounce_frequency_hz / modes.bounce_hz - 1,
        "real_bounce_in_ci": inside(res.bounce_frequency_hz_ci95, modes.bounce_hz),
        "real_tuning_error": res.tuning_ratio - modes.tuning,
        "real_damping_in_ci": inside(res.spring_damping_n_s_per_m_ci95, SPRING_DAMPING),
        "real_drag_in_ci": inside(res.linear_drag_n_s_per_m_ci95, LINEAR_DRAG),
        "real_residual_rms_m": res.residual_rms_m,
        "real_noise_m": res.noise_m,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a 2-minute clip, no targets")
    ap.add_argument("--real", action="store_true", help="the real-spring fit instead")
    ap.add_argument("--json", metavar="FILE", help="write the figures as JSON")
    args = ap.parse_args(argv)
    if args.real:
        fig = real_case(120.0 if args.quick else 300.0)
        for key, value in fig.items():
            print(f"{key:32s} {value}")
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(fig, fh, indent=2, default=float)
        return 0
    from swingspring_mj.fit import fit_clip

    duration = 120.0 if args.quick else 300.0
    params, clip, clean = make_clip(duration)
    t0 = time.process_time()
    w0 = time.perf_counter()
    res = fit_clip(clip["t"], clip["x"], clip["y"], mass=params.m, gravity=params.g)
    cpu, wall = time.process_time() - t0, time.perf_counter() - w0
    f_r, f_z = params.omega_R / (2 * math.pi), params.omega_Z / (2 * math.pi)
    tuning = f_z / (2 * f_r)
    tau_r = 2 * params.m / LINEAR_DRAG
    tau_z = 2 * params.m / (LINEAR_DRAG + SPRING_DAMPING)

    def inside(ci, v):
        return ci is not None and ci[0] <= v <= ci[1]

    fig = {
        "duration_s": duration,
        "samples": int(clip["t"].size),
        "fit_cpu_s": cpu,
        "fit_wall_s": wall,
        "swing_rel_error": res.swing_frequency_hz / f_r - 1,
        "swing_in_ci": inside(res.swing_frequency_hz_ci95, f_r),
        "bounce_rel_error": res.bounce_frequency_hz / f_z - 1,
        "bounce_in_ci": inside(res.bounce_frequency_hz_ci95, f_z),
        "tuning_error": res.tuning_ratio - tuning,
        "tuning_in_ci": inside(res.tuning_ratio_ci95, tuning),
        "swing_decay_time_s": res.swing_decay_time_s,
        "swing_decay_rel_error": (res.swing_decay_time_s or math.nan) / tau_r - 1,
        "bounce_decay_time_s": res.bounce_decay_time_s,
        "bounce_decay_rel_error": (res.bounce_decay_time_s or math.nan) / tau_z - 1,
        "residual_rms_m": res.residual_rms_m,
        "noise_m": res.noise_m,
        "precession_per_cycle_deg": res.precession_per_cycle_deg,
        "model_precession_per_cycle_deg": res.model_precession_per_cycle_deg,
        "theory_precession_per_cycle_deg": res.theory_precession_per_cycle_deg,
    }
    if not args.quick:
        t1 = time.process_time()
        held = fit_clip(
            clip["t"],
            clip["x"],
            clip["y"],
            mass=params.m,
            gravity=params.g,
            train_until=0.6 * duration,
        )
        fig["train_cpu_s"] = time.process_time() - t1
        from swingspring_mj.measure._tracked import measure_arrays

        truth = measure_arrays(clean["t"], clean["x"], clean["y"])
        for row in held.held_back or []:
            j = int(np.argmin(np.abs(truth.plateau_times_s[:-1] - row["start_s"])))
            row["noiseless_deg"] = float(truth.steps_deg[j])
        rows = held.held_back or []
        vs_clean = [row["predicted_deg"] - row["noiseless_deg"] for row in rows]
        fig["held_back_cycles"] = len(rows)
        fig["held_back_max_abs_diff_vs_noiseless_deg"] = (
            float(np.max(np.abs(vs_clean))) if vs_clean else None
        )
        fig["held_back_max_abs_pull_vs_noiseless"] = (
            float(
                max(abs(d) / r["predicted_stderr_deg"] for d, r in zip(vs_clean, rows, strict=True))
            )
            if rows and all(r["predicted_stderr_deg"] for r in rows)
            else None
        )
        fig["held_back_max_abs_diff_deg"] = (
            float(max(abs(r["difference_deg"]) for r in rows)) if rows else None
        )
        fig["held_back_max_abs_pull"] = (
            float(max(abs(r["difference_pull"]) for r in rows)) if rows else None
        )
        fig["held_back_mean"] = held.held_back_mean
        fig["held_back_rows"] = rows
        fig["targets"] = targets = {
            "time_under_60_s": cpu < TARGET_S,
            "frequencies_within_1e-4": abs(fig["swing_rel_error"]) < 1e-4
            and abs(fig["bounce_rel_error"]) < 1e-4,
            "frequencies_within_ci": fig["swing_in_ci"] and fig["bounce_in_ci"],
            "tuning_within_2e-4": abs(fig["tuning_error"]) < 2e-4,
            "damping_time_within_5pct": abs(fig["swing_decay_rel_error"]) < 0.05
            and abs(fig["bounce_decay_rel_error"]) < 0.05,
            # the target: the prediction against the true steps
            "held_back_within_0.1_deg_of_noiseless": bool(vs_clean)
            and fig["held_back_max_abs_diff_vs_noiseless_deg"] < 0.1,
            # against the noisy clip's measured steps: consistent with the combined errors
            "held_back_within_2_sigma_of_measured": bool(rows)
            and fig["held_back_max_abs_pull"] < 2.0,
        }
    if "targets" in fig:
        fig["targets"] = {k: bool(v) for k, v in targets.items()}
    for key, value in fig.items():
        if key not in ("held_back_rows", "held_back_mean"):
            print(f"{key:40s} {value}")
    if fig.get("held_back_rows"):
        from swingspring_mj.fit._report import held_back_lines

        print("\n".join(held_back_lines(held)))
        for row in fig["held_back_rows"]:
            d = row["predicted_deg"] - row["noiseless_deg"]
            print(
                f"  cycle at {row['start_s']:7.2f} s: predicted - noiseless {d:+.3f} deg "
                f"({d / row['predicted_stderr_deg']:+.2f} of the predicted error)"
            )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(fig, fh, indent=2, default=float)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
