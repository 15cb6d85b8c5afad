"""The held-back prediction of ``swingspring fit --train-until`` over noise seeds (issue 22).

    python -m swingspring_mj.analysis.study_held_back [--seeds N] [--json FILE]

The clip is the benchmark's (``benchmarks/bench_fit.py``): the lab spring run by the ``exact``
engine with spring damping 2e-4 N s/m and linear drag 8e-4 N s/m, 300 s at 30 fps with 10 %
frame-time jitter, 0.5 mm noise, 3 % frames dropped, offset origin, x-y only; every seed draws
new frame times, drops and noise on the same motion. Each seed is fitted on its first 180 s
(60 %) and predicts the later cycles. Per held-back cycle it records the predicted step and
its propagated error, the measured step and its standard error, and the *true* step: the same
frames without noise, measured the same way. Printed:

- how often the prediction is within 0.1 deg of the true step (the issue's target), and the
  pull ``(predicted - true) / predicted error`` (is the propagated error honest?);
- the pull ``(measured - true) / measured error`` (is ``measure``'s single-step error
  honest?);
- the pull ``(predicted - measured) / combined error`` that the report prints, and the
  chi-square of each seed's differences (their full covariance) against its degrees of
  freedom; the same for the mean over the held-back cycles.

Also per seed: the identified parameters' errors against the truth (the frequencies, the
tuning, the spring damping and the linear drag), in units of their stated 95 % half-widths.
``--no-joins``: the fit with every window's state free of its neighbours' (earlier versions'
fit, for comparison).

Cost: one 180 s fit and the model's runs per seed, about 15-40 s of CPU each.

``--measure-only``: no fit; the single steps' scatter about the noiseless clip's against
``measure``'s stated errors over the seeds, for each ``--plateau-fraction`` (the whole clip and
its part after 180 s); about 1 s of CPU per seed and fraction.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

SPRING_DAMPING = 2e-4
LINEAR_DRAG = 8e-4
DURATION_S = 300.0
TRAIN_S = 180.0


def _run():
    from swingspring_mj.analysis.fit_clips import exact_run
    from swingspring_mj.analysis.make_tracked_sample import lab_spring, lab_state

    params = lab_spring()
    state = lab_state(params)
    run = exact_run(
        params, state, DURATION_S + 1.0, spring_damping=SPRING_DAMPING, linear_drag=LINEAR_DRAG
    )
    return params, run


def _truth(params) -> dict[str, float]:
    f_r, f_z = params.omega_R / (2 * math.pi), params.omega_Z / (2 * math.pi)
    return {
        "swing_frequency_hz": f_r,
        "bounce_frequency_hz": f_z,
        "tuning_ratio": f_z / (2 * f_r),
        "spring_damping_n_s_per_m": SPRING_DAMPING,
        "linear_drag_n_s_per_m": LINEAR_DRAG,
    }


def one_seed(params, run, seed: int, join_windows: bool = True) -> dict:
    """Fit one seed's clip on its first :data:`TRAIN_S` s; the held-back rows with the truth
    and the identified parameters' errors."""
    from swingspring_mj.analysis.make_tracked_sample import degrade
    from swingspring_mj.fit import fit_clip
    from swingspring_mj.measure._tracked import measure_arrays

    clip = degrade(run, duration=DURATION_S, seed=seed)
    clean = degrade(run, duration=DURATION_S, seed=seed, noise_m=0.0)
    truth = measure_arrays(clean["t"], clean["x"], clean["y"])
    t0 = time.process_time()
    res = fit_clip(
        clip["t"],
        clip["x"],
        clip["y"],
        mass=params.m,
        gravity=params.g,
        train_until=TRAIN_S,
        join_windows=join_windows,
    )
    cpu = time.process_time() - t0
    errors = {}
    for name, true in _truth(params).items():
        value, ci = getattr(res, name), getattr(res, name + "_ci95")
        half = 0.5 * (ci[1] - ci[0]) if ci else math.nan
        err = (value if value is not None else math.nan) - true
        errors[name] = {"true": true, "error": err, "half_width": half, "z": err / half}
    rows = []
    for row in res.held_back or []:
        j = int(np.argmin(np.abs(truth.plateau_times_s[:-1] - row["start_s"])))
        rows.append({**row, "true_deg": float(truth.steps_deg[j])})
    return {
        "seed": seed,
        "cpu_s": cpu,
        "converged": res.converged,
        "residual_rms_m": res.residual_rms_m,
        "noise_m": res.noise_m,
        "parameters": errors,
        "rows": rows,
        "mean": res.held_back_mean,
    }


def _rms(v) -> float:
    v = np.asarray(v, dtype=float)
    return float(np.sqrt(np.mean(v**2))) if v.size else math.nan


def summary(seeds: list[dict]) -> dict:
    rows = [r for s in seeds for r in s["rows"]]
    pred = np.array([r["predicted_deg"] for r in rows])
    perr = np.array([r["predicted_stderr_deg"] or math.nan for r in rows])
    meas = np.array([r["measured_deg"] for r in rows])
    merr = np.array([r["measured_stderr_deg"] for r in rows])
    true = np.array([r["true_deg"] for r in rows])
    pull = np.array([r["difference_pull"] for r in rows])
    chi2 = np.array([s["mean"]["chi2"] for s in seeds if s["mean"]])
    dof = np.array([s["mean"]["chi2_dof"] for s in seeds if s["mean"]])
    mean_pull = np.array([s["mean"]["difference_pull"] for s in seeds if s["mean"]])
    mean_true = []
    for s in seeds:
        if s["mean"]:
            t = np.mean([r["true_deg"] for r in s["rows"]])
            mean_true.append((s["mean"]["predicted_deg"] - t, s["mean"]["predicted_stderr_deg"]))
    par = {}
    for name in seeds[0]["parameters"]:
        e = np.array([s["parameters"][name]["error"] for s in seeds])
        h = np.array([s["parameters"][name]["half_width"] for s in seeds])
        ref = seeds[0]["parameters"][name]["true"]
        rel = name.endswith("_hz")
        par[name] = {
            ("error_rms_rel" if rel else "error_rms"): _rms(e / ref if rel else e),
            ("half_width_median_rel" if rel else "half_width_median"): float(
                np.median(h / ref if rel else h)
            ),
            "inside_95": f"{int(np.sum(np.abs(e) <= h))}/{e.size}",
        }
    return {
        "seeds": len(seeds),
        "cycles": int(pred.size),
        "parameters": par,
        "residual_over_noise_mean": float(
            np.mean([s["residual_rms_m"] / s["noise_m"] for s in seeds])
        ),
        "cpu_s_per_fit": float(np.mean([s["cpu_s"] for s in seeds])),
        "all_converged": all(s["converged"] for s in seeds),
        "pred_minus_true_max_abs_deg": float(np.max(np.abs(pred - true))),
        "pred_minus_true_rms_deg": _rms(pred - true),
        "pred_within_0.1_deg_of_true": f"{int(np.sum(np.abs(pred - true) < 0.1))}/{pred.size}",
        "pred_stderr_median_deg": float(np.nanmedian(perr)),
        "pull_pred_vs_true_rms": _rms((pred - true) / perr),
        "meas_minus_true_rms_deg": _rms(meas - true),
        "meas_stderr_rms_deg": _rms(merr),
        "pull_meas_vs_true_rms": _rms((meas - true) / merr),
        "pred_minus_meas_max_abs_deg": float(np.max(np.abs(pred - meas))),
        "pred_within_0.1_deg_of_meas": f"{int(np.sum(np.abs(pred - meas) < 0.1))}/{pred.size}",
        "pull_pred_vs_meas_mean": float(np.mean(pull)),
        "pull_pred_vs_meas_rms": _rms(pull),
        "pull_pred_vs_meas_within_2": f"{int(np.sum(np.abs(pull) < 2))}/{pull.size}",
        "chi2_sum": float(np.sum(chi2)),
        "chi2_dof_sum": int(np.sum(dof)),
        "mean_pull_rms": _rms(mean_pull),
        "mean_pred_minus_true_max_abs_deg": float(max(abs(a) for a, _ in mean_true)),
        "mean_pred_minus_true_pull_rms": _rms([a / e for a, e in mean_true]),
    }


def measurement_scatter(run, seeds: list[int], plateau_fraction: float) -> dict:
    """The measured single steps against the same frames without noise, over ``seeds``."""
    from swingspring_mj.analysis.make_tracked_sample import degrade
    from swingspring_mj.measure._tracked import measure_arrays

    err, stated, shift, late = [], [], [], []
    for seed in seeds:
        clip = degrade(run, duration=DURATION_S, seed=seed)
        clean = degrade(run, duration=DURATION_S, seed=seed, noise_m=0.0)
        m = measure_arrays(clip["t"], clip["x"], clip["y"], plateau_fraction=plateau_fraction)
        m0 = measure_arrays(clean["t"], clean["x"], clean["y"], plateau_fraction=plateau_fraction)
        ref = measure_arrays(clean["t"], clean["x"], clean["y"])
        n = min(m.steps_deg.size, m0.steps_deg.size, ref.steps_deg.size)
        err.append(m.steps_deg[:n] - m0.steps_deg[:n])
        stated.append(m.step_stderr_deg[:n])
        shift.append(m0.steps_deg[:n] - ref.steps_deg[:n])
        late.append(m.plateau_times_s[:n] >= TRAIN_S)
    e, s_, sh, h = (np.concatenate(v) for v in (err, stated, shift, late))
    return {
        "plateau_fraction": plateau_fraction,
        "steps": int(e.size),
        "error_rms_deg": _rms(e),
        "stated_rms_deg": _rms(s_),
        "pull_rms": _rms(e / s_),
        "held_back_part_steps": int(h.sum()),
        "held_back_part_error_rms_deg": _rms(e[h]),
        "held_back_part_stated_rms_deg": _rms(s_[h]),
        "held_back_part_pull_rms": _rms(e[h] / s_[h]),
        "noiseless_step_shift_max_deg": float(np.max(np.abs(sh))),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10, help="noise seeds (default 10)")
    ap.add_argument("--first-seed", type=int, default=20261218, help="the first seed")
    ap.add_argument("--json", metavar="FILE", help="write every row and the summary as JSON")
    ap.add_argument("--measure-only", action="store_true", help="no fit: the steps' scatter")
    ap.add_argument(
        "--no-joins", action="store_true", help="windows not joined (earlier versions' fit)"
    )
    ap.add_argument(
        "--plateau-fraction",
        type=float,
        nargs="+",
        default=[0.1],
        help="with --measure-only: plateau half-widths, cycles (default 0.1, measure's)",
    )
    args = ap.parse_args(argv)
    params, run = _run()
    if args.measure_only:
        seeds = list(range(args.first_seed, args.first_seed + args.seeds))
        rows = [measurement_scatter(run, seeds, pf) for pf in args.plateau_fraction]
        for row in rows:
            print(", ".join(f"{k} {v:.4g}" for k, v in row.items()), flush=True)
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(rows, fh, indent=2)
        return 0
    seeds = []
    for k in range(args.seeds):
        s = one_seed(params, run, args.first_seed + k, join_windows=not args.no_joins)
        seeds.append(s)
        for r in s["rows"]:
            print(
                f"seed {s['seed']} cycle {r['start_s']:7.2f} s: predicted {r['predicted_deg']:+.3f}"
                f" +- {r['predicted_stderr_deg'] or math.nan:.3f}, measured "
                f"{r['measured_deg']:+.3f} +- {r['measured_stderr_deg']:.3f}, true "
                f"{r['true_deg']:+.3f}, pull {r['difference_pull']:+.2f}",
                flush=True,
            )
    out = summary(seeds)
    for key, value in out.items():
        print(f"{key:36s} {value}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"summary": out, "seeds": seeds}, fh, indent=2, default=float)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
