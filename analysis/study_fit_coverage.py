"""Coverage of ``swingspring fit``'s 95 % intervals over seeds (issue 22, validation).

    python -m swingspring_mj.analysis.study_fit_coverage [--seeds N] [--duration S]
        [--sources model,exact,real] [--json FILE]

For each seed a lab spring (analysis/make_tracked_sample.py's, ``l = 0.4 m``, ``m = 0.2 kg``)
with hidden parameters drawn at random - detuning ``omega_Z / (2 omega_R)`` in 0.985-1.025,
spring damping 0-4e-4 N s/m, linear drag 2e-4-1.2e-3 N s/m, origin offset within 10 cm, start
8-14 mm out - is run by the project's own MJCF (analysis/fit_clips.py ``model_run``) and by the
``exact`` engine's equations with the same losses (``exact_run``), degraded to a camera clip (30
fps, jitter, 0.5 mm noise, 3 % dropped frames, x-y only) and fitted. The ``real`` source is
tests/test_fit_real.py's clip with its hidden parameters drawn the same way: the project's
real-spring MJCF (a 2-segment coil of 0.02 kg under the 0.2 kg bob of radius 2 cm; ``real_run``)
fitted by ``fit_real_clip`` with that coil and bob (``--spring-mass 0.02 --segments 2
--bob-radius 0.02``), its ``k``, ``l`` and offsets checked too. Printed: per parameter and
source the fraction of seeds whose truth lies in the 95 % interval (near 0.95 when the
intervals are right; +- the binomial sampling error of a true 95 %), the mean and the RMS of
``z = error / sigma`` (0 and 1 when the intervals are right) with their sampling errors, and
the failures. The fits run one at a time in this process (a study of the estimator, not of the
machine).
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


#: the ``real`` source's coil and bob (tests/test_fit_real.py's: a 2-segment coil of 0.02 kg
#: under the 0.2 kg bob of radius 2 cm), given to the fit as the user would
REAL_COIL = dict(spring_mass_kg=0.02, segments=2, bob_radius_m=0.02)
REAL_NAMES = (
    "stiffness_n_per_m",
    "length_m",
    *NAMES,
    "offset_x_m",
    "offset_y_m",
)


def draw_real(rng: np.random.Generator):
    """A hidden real spring (tests/test_fit_real.py's clip with its parameters drawn): the
    real spring whose own swing frequency is the lab spring's and whose tuning is drawn in
    0.985-1.025 (``k, l`` by Newton on ``small_oscillations``), the losses and the offset as
    :func:`draw`, the start 8-14 mm out."""
    from swingspring_mj.analysis.make_tracked_sample import lab_spring, lab_state
    from swingspring_mj.core._params import SpringParams
    from swingspring_mj.core._tune import small_oscillations
    from swingspring_mj.core.real_spring.options import SpringOptions
    from swingspring_mj.fit._real import RealSpring

    coil = SpringOptions(**REAL_COIL)
    detuning = rng.uniform(0.985, 1.025)
    base = lab_spring(detuning=1.0)
    f_r = base.omega_R / (2 * math.pi)
    k, l = RealSpring(base.m, base.g, coil).invert(f_r, 2 * f_r * detuning)
    params = SpringParams(m=base.m, l=l, g=base.g, k=k)
    state = lab_state(params, x0=rng.uniform(0.008, 0.014), push=rng.uniform(0.1, 0.4))
    modes = small_oscillations(params, coil)
    offset = (*rng.uniform(-0.1, 0.1, 2), 0.0)
    truth = {
        "stiffness_n_per_m": k,
        "length_m": l,
        "swing_frequency_hz": modes.swing_hz,
        "bounce_frequency_hz": modes.bounce_hz,
        "tuning_ratio": modes.tuning,
        "spring_damping_n_s_per_m": rng.uniform(0.0, 4e-4),
        "linear_drag_n_s_per_m": rng.uniform(2e-4, 1.2e-3),
        "offset_x_m": offset[0],
        "offset_y_m": offset[1],
    }
    return params, coil, state, truth, offset


def _entry(truth: float, value, ci) -> dict:
    """Truth, value, interval, inside, and ``z = error / sigma`` (sigma the half-width / 1.96:
    the fits' t quantiles at their thousands of degrees of freedom)."""
    ok = ci is not None and value is not None and all(math.isfinite(c) for c in ci)
    return {
        "truth": truth,
        "value": value,
        "ci95": ci,
        "inside": bool(ci is not None and ci[0] <= truth <= ci[1]),
        "z": (value - truth) / (0.5 * (ci[1] - ci[0]) / 1.96) if ok else None,
    }


def restarted_run(params, coil, run, starts, length: float, damping: float, drag: float):
    """The real spring of ``run`` restarted straight at every window start ``starts`` (s;
    windows of ``length`` s, one more appended to run past the clip), the bob's state carried
    over: the fit's own model, with its restarts and exact joins (``real_restarted``)."""
    from scipy.interpolate import CubicHermiteSpline

    from swingspring_mj.analysis.fit_clips import Run
    from swingspring_mj.fit._real import RealSpring
    from swingspring_mj.fit._shooting import Shooting, Windows, aligned_step

    spring = RealSpring(params.m, params.g, coil)
    shared = np.array([params.k, params.l, damping, drag, 0.0, 0.0, 0.0, 0.0])
    count = len(starts) + 1
    per = round(length / 0.0025)  # samples every ~2.5 ms, as real_run
    t = starts[0] + np.arange(count * per + 1) * (length / per)
    index = [np.arange(k * per, (k + 1) * per + (k == count - 1)) for k in range(count)]
    win = Windows(starts=starts[0] + length * np.arange(count), length=length, index=index)
    dt = aligned_step(length, 0.00125)
    shoot = Shooting(
        t, np.zeros((t.size, 3)), win, params.m, params.g, dt, spring=spring, joins=np.ones(6)
    )
    model = shoot.model(shared)
    spline = CubicHermiteSpline(run.t, run.pos, run.vel)
    states = np.zeros((count, 6))
    states[0] = [*spline(starts[0]), *spline.derivative()(starts[0])]
    for k in range(count - 1):  # window k's end is window k + 1's start
        states[k + 1] = shoot._rollout([model], [shared], [states])[1][0][k]
    pos = np.concatenate(shoot.predict([model], [shared], [states])[0])
    # degrade's spline reaches the frames before the first start (a few ms) by its cubic
    return Run(t=t, pos=pos, vel=np.gradient(pos, t, axis=0, edge_order=2))


def one_real(seed: int, duration: float, restarted: bool = False) -> dict:
    """One ``real`` seed: the project's real-spring MJCF (analysis/fit_clips.py
    ``real_run``) degraded to a camera clip and fitted by ``fit_real_clip`` with the clip's
    own coil and bob. ``restarted`` (source ``real_restarted``, a diagnostic): the same
    spring and noise, its coil restarted straight at the windows that the point pre-fit of
    the clip chooses (:func:`restarted_run`), so that the fit's model is exact."""
    from swingspring_mj.analysis.fit_clips import real_run
    from swingspring_mj.analysis.make_tracked_sample import degrade
    from swingspring_mj.fit import fit_clip
    from swingspring_mj.fit._real import fit_real_clip

    rng = np.random.default_rng(seed)
    params, coil, state, truth, offset = draw_real(rng)
    run = real_run(
        params,
        coil,
        state,
        duration + 1.0,
        spring_damping=truth["spring_damping_n_s_per_m"],
        linear_drag=truth["linear_drag_n_s_per_m"],
    )
    clip = degrade(run, duration=duration, offset_m=offset, seed=seed + 1)
    if restarted:
        point = fit_clip(
            clip["t"], clip["x"], clip["y"], mass=params.m, gravity=params.g, compare=False
        )
        win = point.extra["shooting"].windows
        damping, drag = truth["spring_damping_n_s_per_m"], truth["linear_drag_n_s_per_m"]
        again = restarted_run(params, coil, run, win.starts, win.length, damping, drag)
        clip = degrade(again, duration=duration, offset_m=offset, seed=seed + 1)
    t0 = time.process_time()
    res = fit_real_clip(
        clip["t"],
        clip["x"],
        clip["y"],
        mass=params.m,
        gravity=params.g,
        options=coil,
        compare=False,
    )
    source = "real_restarted" if restarted else "real"
    out = {"source": source, "seed": seed, "cpu_s": time.process_time() - t0}
    out["converged"] = res.converged
    out["reaches_noise"] = res.reaches_noise
    if restarted:  # the restarts where the fit's windows start (the same frames, windows)
        fitted = res.extra["shooting"].windows
        out["windows_match"] = bool(
            fitted.length == win.length and np.array_equal(fitted.starts, win.starts)
        )
    keys = res.extra_keys
    for name in REAL_NAMES:
        if name.startswith("offset_"):
            i = 0 if name == "offset_x_m" else 1
            value, ci = res.offset_m[i], res.offset_m_ci95[i]
        elif name in ("stiffness_n_per_m", "length_m"):
            value, ci = getattr(res, name), keys[name + "_ci95"]
        else:
            value, ci = getattr(res, name), getattr(res, name + "_ci95")
        out[name] = _entry(truth[name], value, ci)
    return out


def one(source: str, seed: int, duration: float) -> dict:
    if source in ("real", "real_restarted"):
        return one_real(seed, duration, restarted=source == "real_restarted")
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
        out[name] = _entry(truth[name], value, ci)
    return out


def summary_line(name: str, rows: list[dict]) -> str:
    """One parameter's coverage of its 95 % intervals over ``rows`` with the binomial sampling
    error of right intervals' coverage ``sqrt(0.95 * 0.05 / n)``, the mean of ``z = error /
    sigma`` (+- its sampling error ``1 / sqrt(n)`` for right intervals) and RMS(z) (1 for
    right intervals; +- ``RMS / sqrt(2 n)``, the sampling error of a normal sample's RMS),
    and the median |error| / half-width (0.34 for right intervals)."""
    inside = [r[name]["inside"] for r in rows]
    zs = np.array([r[name]["z"] for r in rows if r[name]["z"] is not None])
    n, p = len(inside), float(np.mean(inside))
    cover = f"{p:.2f} +- {math.sqrt(0.95 * 0.05 / n):.2f} ({int(sum(inside))}/{n})"
    if not zs.size:
        return f"{name:28s} coverage {cover}"
    rms = float(np.sqrt(np.mean(zs**2)))
    return (
        f"{name:28s} {cover:22s} {np.mean(zs):+.2f} +- {1 / math.sqrt(zs.size):.2f}"
        f"        {rms:.2f} +- {rms / math.sqrt(2 * zs.size):.2f}"
        f"        {np.median(np.abs(zs)) / 1.96:.2f}"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=30, help="seeds per source (30)")
    ap.add_argument("--first-seed", type=int, default=0, help="first seed (0)")
    ap.add_argument("--duration", type=float, default=100.0, help="clip length, s (100)")
    ap.add_argument(
        "--sources",
        default="model,exact",
        help="comma-separated model,exact,real (model,exact): the point MJCF, the exact "
        "engine, the real-spring MJCF fitted by fit_real_clip",
    )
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
            names = REAL_NAMES if source.startswith("real") else NAMES
            flags = " ".join(
                f"{n.split('_')[0]}:{'in' if row[n]['inside'] else 'OUT'}" for n in names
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
        print(
            f"  {'parameter':28s} coverage (+-at 0.95)   mean z (+-1/sqrt n)   "
            "RMS z (+-RMS/sqrt 2n)   median |err|/half-width"
        )
        for name in REAL_NAMES if source.startswith("real") else NAMES:
            print("  " + summary_line(name, sel))
    for f in failures:
        print("failed:", f)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"rows": rows, "failures": failures}, fh, indent=2, default=float)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
