"""Study: is the stated uncertainty of a tracked clip calibrated across springs? (issue 20.6)

Three lab springs (``l`` = 0.3, 0.4 and 0.6 m, tuned 0.99, 1.01 and 1.005, started at 3 % of
their length), 4-minute clips cut from the clean ``exact`` run by
:func:`swingspring_mj.analysis.make_tracked_sample.degrade` under three conditions each (15 fps,
1 mm noise, 10 % dropped; 30 fps, 0.3 mm, none dropped; 60 fps, 2 mm, 5 % dropped), ``seeds``
noise seeds per condition. For every clip ``z = (measured - clean) / stated stderr`` of the
step and of the period, against the project's measurement of the clean, densely sampled run
of the same length (:func:`measure_precession`); a calibrated error has ``RMS(z) ~ 1``.

``python -m swingspring_mj.analysis.study_tracked_calibration [--seeds 20]`` (about 15 s of
CPU for 20 seeds).
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

from swingspring_mj import measure_precession
from swingspring_mj._engines import simulate
from swingspring_mj.analysis.make_tracked_sample import clean_run, degrade, lab_spring, lab_state
from swingspring_mj.measure._tracked import TrackedMeasurementWarning, measure_arrays

SPRINGS = {"0.3 m": (0.3, 0.99), "0.4 m": (0.4, 1.01), "0.6 m": (0.6, 1.005)}
"""name -> (length m, tuning omega_Z / (2 omega_R))."""
CONDITIONS = ((15, 1e-3, 0.10), (30, 3e-4, 0.0), (60, 2e-3, 0.05))
"""(frames per second, noise m, share of frames dropped)."""
DURATION_S = 240.0


def z_scores(
    length: float, tuning: float, conditions=CONDITIONS, seeds=range(20), duration=DURATION_S
) -> dict[tuple[int, float, float], tuple[np.ndarray, np.ndarray]]:
    """Per condition, the z of the step and of the period over ``seeds``."""
    params = lab_spring(l=length, detuning=tuning)
    state = lab_state(params, x0=0.03 * length)
    clean = measure_precession(simulate("exact", state, params, duration=duration, sample_dt=0.02))
    run = clean_run(params, state, duration + 1.0)
    out = {}
    for fps, noise, drop in conditions:
        zs, zp = [], []
        for seed in seeds:
            d = degrade(run, duration=duration, fps=fps, noise_m=noise, drop=drop, seed=seed)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", TrackedMeasurementWarning)
                r = measure_arrays(d["t"], d["x"], d["y"])
            zs.append(
                (r.precession_per_cycle_deg - clean.precession_per_cycle_deg)
                / r.precession_per_cycle_stderr_deg
            )
            zp.append(
                (r.modulation_period_s - clean.modulation_period_s) / r.modulation_period_stderr_s
            )
        out[(fps, noise, drop)] = (np.array(zs), np.array(zp))
    return out


def rms(z: np.ndarray) -> float:
    """Root mean square."""
    return float(np.sqrt(np.mean(np.square(z))))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    args = ap.parse_args(argv)
    print("spring  fps  noise  dropped   RMS z step  mean z step   RMS z period  mean z period")
    for name, (length, tuning) in SPRINGS.items():
        res = z_scores(length, tuning, seeds=range(1000, 1000 + args.seeds))
        for (fps, noise, drop), (zs, zp) in res.items():
            print(
                f"{name}  {fps:3d}  {noise * 1e3:3.1f} mm  {drop:4.0%}   {rms(zs):10.2f}  "
                f"{zs.mean():+11.2f}   {rms(zp):12.2f}  {zp.mean():+13.2f}"
            )
        zs = np.concatenate([v[0] for v in res.values()])
        zp = np.concatenate([v[1] for v in res.values()])
        print(f"{name}  all conditions          {rms(zs):10.2f}  {'':11s}   {rms(zp):12.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
