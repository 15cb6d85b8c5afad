"""Real-spring benchmarks (issue 13): tune, a 1000 s run of the 16-segment spring, step cost.

Run: ``python benchmarks/bench_real_spring.py [--quick] [--json FILE]``. Prints a table:

* ``tune`` wall time for the point mass and for a 16-segment coil (target < 2 s);
* the time of a 1000 s run of the 16-segment spring (``M = 0.1 kg``, re-tuned bob) on one
  thread with RK4 at the default step of a segmented coil (2.5 ms here,
  ``default_real_time_step``) and at the point-mass model's 1.25 ms, and with semi-implicit
  Euler at 1.25 ms (target < 60 s on one core);
* the cost per step (bare ``mj_step``) of the chain against the point-mass model.

Times are CPU seconds of this process (``time.process_time``), and the runs' wall time beside
them: on a shared machine the wall time also counts the other users' load.

Figures, not asserts: timings belong here, never in tests.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import mujoco

from swingspring_mj.core._model import build_model
from swingspring_mj.core._params import PAPER_PARAMS
from swingspring_mj.core._spring_options import INTEGRATORS, SpringOptions, run_real_spring
from swingspring_mj.core._state import PAPER_STATE
from swingspring_mj.core._tune import tune

K, L0, G = PAPER_PARAMS.k, PAPER_PARAMS.l0, PAPER_PARAMS.g
SPRING_MASS = 0.1


def _best(fn, repeat: int) -> float:
    """Best CPU time (this process) of ``repeat`` calls, s: on a shared machine the wall time
    also counts the other users' load."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def tune_seconds(spring_mass: float, segments: int | None, repeat: int = 3) -> float:
    return _best(
        lambda: tune(
            stiffness_n_per_m=K,
            rest_length_m=L0,
            spring_mass_kg=spring_mass,
            segments=segments,
            gravity_m_s2=G,
        ),
        repeat,
    )


def step_cost_us(model: mujoco.MjModel, integrator: str, nstep: int = 4000) -> float:
    """Bare ``mj_step`` cost, microseconds (best of 3)."""
    model.opt.integrator = INTEGRATORS[integrator]
    data = mujoco.MjData(model)
    data.qvel[0] = 0.01

    def go():
        for _ in range(nstep):
            mujoco.mj_step(model, data)

    return _best(go, 3) / nstep * 1e6


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="100 s runs instead of 1000 s")
    parser.add_argument("--json", type=str, default=None, help="write the numbers here")
    args = parser.parse_args(argv)
    duration = 100.0 if args.quick else 1000.0
    out: dict[str, float] = {}
    out["tune_point_mass_s"] = tune_seconds(0.0, None)
    out["tune_16_segments_s"] = tune_seconds(SPRING_MASS, 16)
    res = tune(
        stiffness_n_per_m=K,
        rest_length_m=L0,
        spring_mass_kg=SPRING_MASS,
        segments=16,
        gravity_m_s2=G,
    )
    params = res.params()
    opts = SpringOptions(spring_mass_kg=SPRING_MASS, segments=16)
    print(
        f"tune: point mass {out['tune_point_mass_s']:.3f} s, 16 segments "
        f"{out['tune_16_segments_s']:.3f} s (bob {res.bob_mass_kg:.5f} kg)"
    )
    for integrator, dt in (("RK4", None), ("RK4", 0.00125), ("Euler", 0.00125)):
        t0, c0 = time.perf_counter(), time.process_time()
        run = run_real_spring(
            PAPER_STATE, params, opts, duration=duration, dt=dt, integrator=integrator, nthread=1
        )
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        label = "default" if dt is None else f"{dt * 1e3:g}ms"
        dt = run.trajectory.settings["dt"]
        key = f"run_{duration:g}s_16seg_{integrator}_{label}"
        out[key + "_wall_s"] = wall
        out[key + "_cpu_s"] = cpu
        print(
            f"{duration:g} s of the 16-segment spring, {integrator} dt = {dt * 1e3:g} ms"
            f"{' (the default)' if label == 'default' else ''}: "
            f"{cpu:.1f} s CPU, {wall:.1f} s wall "
            f"({cpu / (duration / dt) * 1e6:.1f} us CPU per step, all included)"
        )
    point = build_model(PAPER_PARAMS)
    for n in (1, 4, 8, 16, 32):
        model = (
            point
            if n == 1
            else build_model(params, options=SpringOptions(spring_mass_kg=SPRING_MASS, segments=n))
        )
        for integrator in ("RK4", "Euler"):
            us = step_cost_us(model, integrator)
            out[f"step_us_n{n}_{integrator}"] = us
        print(
            f"segments {n:>2} (nv {model.nv:>3}): RK4 {out[f'step_us_n{n}_RK4']:7.2f} us/step, "
            f"Euler {out[f'step_us_n{n}_Euler']:6.2f} us/step, RK4 x"
            f"{out[f'step_us_n{n}_RK4'] / out['step_us_n1_RK4']:.1f} the point mass"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
