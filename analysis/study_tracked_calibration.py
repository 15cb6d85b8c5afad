"""Study: is the stated uncertainty of a tracked clip calibrated across springs? (issue 20.6)

Three lab springs (``l`` = 0.3, 0.4 and 0.6 m, tuned 0.99, 1.01 and 1.005, started at 3 % of
their length), 4-minute clips cut from the clean ``exact`` run by
:func:`swingspring_mj.analysis.make_tracked_sample.degrade` under three conditions each (15 fps,
1 mm noise, 10 % dropped; 30 fps, 0.3 mm, none dropped; 60 fps, 2 mm, 5 % dropped), ``seeds``
noise seeds per condition. For every clip ``z = (measured - clean) / stated stderr`` of the
step and of the period, against the project's measurement of the clean, densely sampled run
of the same length (:func:`measure_precession`); a calibrated error has ``RMS(z) ~ 1``.

``python -m swingspring_mj.analysis.study_tracked_calibration [--seeds 20] [--first-seed 1000]
[--lengths 0.4 ...] [--fps 30 ...] [--clean]`` (about 15 s of CPU for 20 seeds over the nine
cells): ``--lengths`` and ``--fps`` pick springs and conditions (each condition has its own
frame rate). Each RMS is printed with its sampling error (from the spread of ``z^2``: about
``RMS / sqrt(2 n)`` for ``n`` seeds, 16 % at 20). ``--clean`` adds, per cell, the windowed
measurement of the same frames without noise or dropped frames, minus the clean conic value,
in units of the median stated error: the part of the error that is no noise.
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np

from swingspring_mj import SwingSpringError, measure_precession
from swingspring_mj._engines import simulate
from swingspring_mj.analysis.make_tracked_sample import clean_run, degrade, lab_spring, lab_state
from swingspring_mj.measure._tracked import TrackedMeasurementWarning, measure_arrays

SPRINGS = {"0.3 m": (0.3, 0.99), "0.4 m": (0.4, 1.01), "0.6 m": (0.6, 1.005)}
"""name -> (length m, tuning omega_Z / (2 omega_R))."""
CONDITIONS = ((15, 1e-3, 0.10), (30, 3e-4, 0.0), (60, 2e-3, 0.05))
"""(frames per second, noise m, share of frames dropped)."""
DURATION_S = 240.0


def z_scores(
    length: float,
    tuning: float,
    conditions=CONDITIONS,
    seeds=range(20),
    duration=DURATION_S,
    varied: dict | None = None,
) -> dict[tuple[int, float, float], tuple[np.ndarray, np.ndarray]]:
    """Per condition, the z of the step and of the period over ``seeds`` (a clip the
    measurement refuses, such as one whose dropped frames leave a long gap, has none) on
    clips of ``duration`` (s). ``varied``, if given, receives per condition how many clips
    had a genuine step-to-step variation added to the stated error of the step and of the
    period (``settings["step_variation_deg"]``, ``["cycle_variation_s"]``)."""
    params = lab_spring(l=length, detuning=tuning)
    state = lab_state(params, x0=0.03 * length)
    clean = measure_precession(simulate("exact", state, params, duration=duration, sample_dt=0.02))
    run = clean_run(params, state, duration + 1.0)
    out = {}
    for fps, noise, drop in conditions:
        zs, zp = [], []
        n_step = n_cycle = 0
        for seed in seeds:
            d = degrade(run, duration=duration, fps=fps, noise_m=noise, drop=drop, seed=seed)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", TrackedMeasurementWarning)
                try:
                    r = measure_arrays(d["t"], d["x"], d["y"])
                except SwingSpringError:  # a clip measure refuses (a long gap): no z, counted
                    continue
            n_step += bool(r.settings["step_variation_deg"])
            n_cycle += bool(r.settings["cycle_variation_s"])
            zs.append(
                (r.precession_per_cycle_deg - clean.precession_per_cycle_deg)
                / r.precession_per_cycle_stderr_deg
            )
            zp.append(
                (r.modulation_period_s - clean.modulation_period_s) / r.modulation_period_stderr_s
            )
        out[(fps, noise, drop)] = (np.array(zs), np.array(zp))
        if varied is not None:
            varied[(fps, noise, drop)] = (n_step, n_cycle)
    return out


def rms(z: np.ndarray) -> float:
    """Root mean square."""
    return float(np.sqrt(np.mean(np.square(z))))


def rms_error(z: np.ndarray) -> float:
    """The sampling error of :func:`rms` over ``len(z)`` independent values: the standard
    error of the mean of ``z^2`` carried through the square root (``RMS / sqrt(2 n)`` for a
    Gaussian ``z``)."""
    z2 = np.square(np.asarray(z, dtype=float))
    return float(np.std(z2, ddof=1) / np.sqrt(z2.size) / (2.0 * np.sqrt(np.mean(z2))))


def noiseless_offsets(
    length: float, tuning: float, conditions=CONDITIONS, duration=DURATION_S, seeds=range(1)
) -> dict[tuple[int, float, float], tuple[float, float, float, float]]:
    """Per condition, the windowed measurement of the clips' frames without noise and without
    dropped frames (the jittered frame times of ``seeds``, mean over them) minus the clean
    conic value: the step (deg) and the period (s), and the median stated errors of the noisy
    clips of the first seed (deg, s)."""
    params = lab_spring(l=length, detuning=tuning)
    state = lab_state(params, x0=0.03 * length)
    clean = measure_precession(simulate("exact", state, params, duration=duration, sample_dt=0.02))
    run = clean_run(params, state, duration + 1.0)
    out = {}
    for fps, noise, drop in conditions:
        ds, dp, ss, sp = [], [], [], []
        for seed in seeds:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", TrackedMeasurementWarning)
                d0 = degrade(run, duration=duration, fps=fps, noise_m=0.0, drop=0.0, seed=seed)
                r0 = measure_arrays(d0["t"], d0["x"], d0["y"])
                d = degrade(run, duration=duration, fps=fps, noise_m=noise, drop=drop, seed=seed)
                r = measure_arrays(d["t"], d["x"], d["y"])
            ds.append(r0.precession_per_cycle_deg - clean.precession_per_cycle_deg)
            dp.append(r0.modulation_period_s - clean.modulation_period_s)
            ss.append(r.precession_per_cycle_stderr_deg)
            sp.append(r.modulation_period_stderr_s)
        out[(fps, noise, drop)] = (
            float(np.mean(ds)),
            float(np.mean(dp)),
            float(np.median(ss)),
            float(np.median(sp)),
        )
    return out


def _stats(z: np.ndarray) -> str:
    """``RMS +- its error  mean +- its error`` of ``z``."""
    mean_err = z.std(ddof=1) / np.sqrt(z.size)
    return f"{rms(z):5.2f} +- {rms_error(z):4.2f}  {z.mean():+5.2f} +- {mean_err:4.2f}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="noise seeds per cell (default 20)")
    ap.add_argument("--first-seed", type=int, default=1000, help="the first seed (default 1000)")
    lengths = sorted({v[0] for v in SPRINGS.values()})
    ap.add_argument(
        "--lengths", type=float, nargs="+", choices=lengths, default=lengths, metavar="L",
        help=f"springs by length, m (default all: {', '.join(map(str, lengths))})",
    )  # fmt: skip
    rates = [c[0] for c in CONDITIONS]
    ap.add_argument(
        "--fps", type=int, nargs="+", choices=rates, default=rates,
        help="conditions by frame rate (default all)",
    )  # fmt: skip
    ap.add_argument(
        "--duration", type=float, default=DURATION_S, metavar="S",
        help=f"clip length, s (default {DURATION_S:g}; at least 120)",
    )  # fmt: skip
    ap.add_argument(
        "--clean", action="store_true",
        help="also the windowed measurement of the noise-free frames against the clean value",
    )  # fmt: skip
    args = ap.parse_args(argv)
    if not args.duration >= 120.0:
        ap.error(
            f"--duration {args.duration:g}: a clip needs at least 120 s (several modulation "
            "cycles of up to ~30 s); give --duration 120 or more"
        )
    conditions = tuple(c for c in CONDITIONS if c[0] in args.fps)
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    print(
        f"{args.duration:g} s clips, seeds {seeds.start}-{seeds.stop - 1} ({len(seeds)} per "
        "cell); RMS +- sampling error; varied: clips with a genuine variation added (step, period)"
    )
    print(
        "spring  fps  noise  dropped     RMS z step  mean z step     RMS z period  mean z period"
        "  varied"
    )
    for name, (length, tuning) in SPRINGS.items():
        if length not in args.lengths:
            continue
        varied: dict = {}
        res = z_scores(
            length, tuning, conditions=conditions, seeds=seeds, duration=args.duration,
            varied=varied,
        )  # fmt: skip
        for (fps, noise, drop), (zs, zp) in res.items():
            refused = f"  ({len(seeds) - zs.size} clips refused)" if zs.size < len(seeds) else ""
            vs, vp = varied[(fps, noise, drop)]
            print(
                f"{name}  {fps:3d}  {noise * 1e3:3.1f} mm  {drop:4.0%}   {_stats(zs)}   "
                f"{_stats(zp)}  {vs:3d} {vp:3d}{refused}"
            )
        zs = np.concatenate([v[0] for v in res.values()])
        zp = np.concatenate([v[1] for v in res.values()])
        print(
            f"{name}  all conditions          {rms(zs):5.2f} +- {rms_error(zs):4.2f}  "
            f"{'':13s}   {rms(zp):5.2f} +- {rms_error(zp):4.2f}"
        )
        if args.clean:
            for (fps, _, _), (ds, dp, ss, sp) in noiseless_offsets(
                length, tuning, conditions=conditions, duration=args.duration
            ).items():
                print(
                    f"{name}  {fps:3d}  noise-free frames: step {ds:+.2e} deg = {ds / ss:+.2f} "
                    f"stated errors, period {dp:+.2e} s = {dp / sp:+.2f} stated errors"
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
