"""Study: accuracy, calibration and graceful degradation of a tracked clip's measurement.

The tables of ``docs/measuring_a_real_spring.md`` ("Accuracy"), on the project's lab spring
(:func:`~swingspring_mj.analysis.make_tracked_sample.lab_spring`: l = 0.4 m, tuned 1.01,
started from ``lab_state``, a swing of up to ~5 cm), clips cut from the clean ``exact`` run
(601 s, every 0.01 s) by :func:`~swingspring_mj.analysis.make_tracked_sample.degrade` and
measured by :func:`~swingspring_mj.measure._tracked.measure_arrays` (the windowed method of
``swingspring measure``). The clean value is the project's conic measurement
(:func:`measure_precession`) of the densely sampled clean run over the same duration.

1. **Targets**: the two clips of ``tests/test_tracked.py`` (10 min, 30 fps, 0.5 mm, 3 %
   dropped, seed 1; 3 min, 15 fps, 1 mm, 10 % dropped, seed 2): error of the mean step, its
   stated error and the period's relative error.
2. **Calibration** over ``--seeds`` seeds (from 100) of three clips: RMS and largest
   ``|z|`` of ``z = error / stated error`` for the step and the period, the median stated
   error over the scatter across seeds ("stated/actual") and the mean error of the step.
3. **Noise**: 3 min at 30 fps, 5 % dropped, ``--noise-seeds`` seeds (from 300) per noise
   level: RMS error of the step, median stated error, RMS ``z`` of step and period, and how
   many clips warn ("uncertain", "irregular" or "poorly defined").

``python -m swingspring_mj.analysis.study_tracked_accuracy [--seeds 20] [--noise-seeds 10]``
(about a minute of CPU).
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

from swingspring_mj import measure_precession
from swingspring_mj._engines import simulate
from swingspring_mj.analysis.make_tracked_sample import clean_run, degrade, lab_spring, lab_state
from swingspring_mj.measure._tracked import TrackedMeasurementWarning, measure_arrays

TARGETS = ((600.0, 30, 5e-4, 0.03, 1), (180.0, 15, 1e-3, 0.10, 2))
"""The two target clips: (duration s, fps, noise m, share dropped, seed)."""
CALIBRATION = ((180.0, 15, 1e-3, 0.10), (600.0, 30, 5e-4, 0.03), (180.0, 30, 2e-3, 0.15))
"""The calibration clips: (duration s, fps, noise m, share dropped)."""
NOISES_M = (2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 3e-2)
WARNED = ("uncertain", "irregular", "poorly defined")


def _measure(run, *, duration, fps, noise, drop, seed):
    d = degrade(run, duration=duration, fps=fps, noise_m=noise, drop=drop, seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TrackedMeasurementWarning)
        return measure_arrays(d["t"], d["x"], d["y"])


def _rms(z) -> float:
    return float(np.sqrt(np.mean(np.square(z))))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="calibration seeds (default 20)")
    ap.add_argument("--noise-seeds", type=int, default=10, help="per noise level (default 10)")
    args = ap.parse_args(argv)
    params = lab_spring()
    state = lab_state(params)
    run = clean_run(params, state, 601.0)
    clean = {
        d: measure_precession(simulate("exact", state, params, duration=d, sample_dt=0.02))
        for d in (180.0, 600.0)
    }
    for d, c in clean.items():
        print(
            f"clean conic value, {d:.0f} s: {c.precession_per_cycle_deg:.4f} deg, "
            f"{c.modulation_period_s:.4f} s"
        )

    print("\ntargets: clip | error of the mean step | stated stderr | period error")
    for duration, fps, noise, drop, seed in TARGETS:
        r = _measure(run, duration=duration, fps=fps, noise=noise, drop=drop, seed=seed)
        c = clean[duration]
        print(
            f"{duration / 60:.0f} min, {fps} fps, {noise * 1e3:g} mm, {drop:.0%} dropped, seed "
            f"{seed} | {r.precession_per_cycle_deg - c.precession_per_cycle_deg:+.4f} deg | "
            f"{r.precession_per_cycle_stderr_deg:.4f} deg | "
            f"{(r.modulation_period_s / c.modulation_period_s - 1) * 100:+.4f} % "
            f"(stated {r.modulation_period_stderr_s / c.modulation_period_s * 100:.4f} %)"
        )

    seeds = range(100, 100 + args.seeds)
    print(
        f"\ncalibration, seeds {seeds.start}-{seeds.stop - 1}: clip | RMS z step | max |z| step "
        "| stated/actual step | mean bias step | RMS z period | max |z| period | "
        "stated/actual period"
    )
    for duration, fps, noise, drop in CALIBRATION:
        c = clean[duration]
        rs = [
            _measure(run, duration=duration, fps=fps, noise=noise, drop=drop, seed=s) for s in seeds
        ]
        est = np.array([r.precession_per_cycle_deg for r in rs])
        se = np.array([r.precession_per_cycle_stderr_deg for r in rs])
        per = np.array([r.modulation_period_s for r in rs])
        pse = np.array([r.modulation_period_stderr_s for r in rs])
        zs = (est - c.precession_per_cycle_deg) / se
        zp = (per - c.modulation_period_s) / pse
        print(
            f"{duration / 60:.0f} min, {fps} fps, {noise * 1e3:g} mm, {drop:.0%} dropped | "
            f"{_rms(zs):.2f} | {np.abs(zs).max():.1f} | "
            f"{np.median(se) / np.std(est, ddof=1):.2f} | "
            f"{np.mean(est - c.precession_per_cycle_deg):+.4f} deg | {_rms(zp):.2f} | "
            f"{np.abs(zp).max():.1f} | {np.median(pse) / np.std(per, ddof=1):.2f}"
        )

    nseeds = range(300, 300 + args.noise_seeds)
    print(
        f"\nnoise, 3 min, 30 fps, 5 % dropped, seeds {nseeds.start}-{nseeds.stop - 1}: noise mm "
        "| RMS error deg | median stated stderr deg | RMS z step | RMS z period | warned"
    )
    c = clean[180.0]
    for noise in NOISES_M:
        rs = [_measure(run, duration=180.0, fps=30, noise=noise, drop=0.05, seed=s) for s in nseeds]
        err = np.array([r.precession_per_cycle_deg - c.precession_per_cycle_deg for r in rs])
        se = np.array([r.precession_per_cycle_stderr_deg for r in rs])
        zp = [
            (r.modulation_period_s - c.modulation_period_s) / r.modulation_period_stderr_s
            for r in rs
        ]
        warned = sum(any(w in text for text in r.warnings for w in WARNED) for r in rs)
        print(
            f"{noise * 1e3:g} | {_rms(err):.3f} | {np.median(se):.3f} | {_rms(err / se):.2f} | "
            f"{_rms(zp):.2f} | {warned}/{len(rs)}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
