"""MuJoCo engine benchmarks (issue 2): cost per step against bare rollout, batch scaling, memory.

The engine steps the compute model (``build_model(compute=True)``, issue 24); the viewer's
model (visual tendon, energy flag, constraint stage) is timed beside it.

Run: ``python benchmarks/bench_mujoco.py [--quick] [--json FILE]``. Prints a table. Figures, not
asserts: timings belong here, never in tests.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import mujoco
import numpy as np
from mujoco import rollout

from swingspring_mj import PAPER_PARAMS, PAPER_STATE, build_model, paper_to_qpos_qvel, simulate
from swingspring_mj.core._mujoco_engine import simulate_mujoco
from swingspring_mj.core._sampling import DEFAULT_DT


def _best(fn, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bare_rollout_seconds(
    duration: float, nbatch: int = 1, nthread: int = 1, *, compute: bool = True
) -> float:
    """Wall time of one bare ``rollout`` over all steps (every state kept, no post-processing)
    of the engine's compute model (``compute=False``: the viewer's model, with its visual
    tendon, energy flag and constraint stage, which the engine stepped before issue 24)."""
    model = build_model(PAPER_PARAMS, timestep=DEFAULT_DT, compute=compute)
    datas = [mujoco.MjData(model) for _ in range(nthread)]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    qpos, qvel = paper_to_qpos_qvel(PAPER_STATE.pos, PAPER_STATE.vel, PAPER_PARAMS)
    d = mujoco.MjData(model)
    d.qpos[:] = qpos
    d.qvel[:] = qvel
    init = np.empty((nbatch, mujoco.mj_stateSize(model, spec)))
    mujoco.mj_getState(model, d, init[0], spec)
    init[:] = init[0]
    nstep = round(duration / DEFAULT_DT)
    t0 = time.perf_counter()
    rollout.rollout(model, datas if nthread > 1 else datas[0], init, nstep=nstep)
    return time.perf_counter() - t0


def peak_memory_mb(duration: float) -> tuple[float, float]:
    """Peak RSS of a fresh interpreter before and after a ``duration`` s run, MB."""
    code = (
        "import resource, swingspring_mj as s, mujoco\n"
        "base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
        f"s.simulate('mujoco', duration={duration})\n"
        "print(base, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    base, peak = (int(v) / 1024 for v in out.stdout.split())
    return base, peak


def floor_figures(quick: bool = False) -> dict:
    """The compute model against the viewer's (issue 24.2), for ``bench_floors.py``: a bare
    ``rollout`` of the point mass's viewer model (visual tendon, energy flag, constraint stage)
    against one of the compute model the engine steps, same steps; wall s, best of three
    (one thread; ``quick``: 100 s runs, else 1000 s)."""
    duration = 100.0 if quick else 1000.0
    viewer = _best(lambda: bare_rollout_seconds(duration, compute=False), 3)
    compute = _best(lambda: bare_rollout_seconds(duration, compute=True), 3)
    return {
        f"point-mass viewer model against the compute model, {duration:g} s (wall)": {
            "project_s": viewer,
            "floor_s": compute,
            "ratio": viewer / compute,
            "floor": "bare rollout of the compute model the engine steps",
        }
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="shorter runs")
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = parser.parse_args()
    duration = 200.0 if args.quick else 1000.0
    repeat = 1 if args.quick else 3
    nstep = round(duration / DEFAULT_DT)

    bare = _best(lambda: bare_rollout_seconds(duration), repeat)
    proj = _best(lambda: simulate("mujoco", PAPER_STATE, duration=duration), repeat)
    # the viewer's model against the compute model, interleaved (issue 24: -12 to -16 %)
    viewer, compute = np.inf, np.inf
    for _ in range(repeat):
        viewer = min(viewer, bare_rollout_seconds(duration, compute=False))
        compute = min(compute, bare_rollout_seconds(duration))
    rows = {
        "steps": nstep,
        "bare_rollout_ns_per_step": bare / nstep * 1e9,
        "project_ns_per_step": proj / nstep * 1e9,
        "project_overhead_pct": (proj / bare - 1) * 100,
        "viewer_model_ns_per_step": viewer / nstep * 1e9,
        "compute_model_ns_per_step": compute / nstep * 1e9,
        "compute_model_saving_pct": (1 - compute / viewer) * 100,
    }

    nb = 64
    batch_duration = 10.0 if args.quick else 20.0
    states = [PAPER_STATE.scaled(0.5 + i / nb) for i in range(nb)]
    t1 = _best(lambda: simulate_mujoco(states, duration=batch_duration, nthread=1), repeat)
    t2 = _best(lambda: simulate_mujoco(states, duration=batch_duration, nthread=2), repeat)
    rows.update(
        {
            "batch_states": nb,
            "batch_sim_seconds_each": batch_duration,
            "batch_1thread_s": t1,
            "batch_2thread_s": t2,
            "batch_speedup_2_over_1": t1 / t2,
            "cores": os.cpu_count(),
        }
    )
    base, peak = peak_memory_mb(duration)
    rows.update({"rss_baseline_mb": base, "rss_peak_mb": peak, "rss_added_mb": peak - base})

    ref_dur = 200.0 if args.quick else 1000.0
    for engine in ("exact", "cubic", "modulation"):
        rows[f"{engine}_wall_s_{ref_dur:g}s"] = _best(
            lambda e=engine: simulate(e, PAPER_STATE, duration=ref_dur), 1
        )

    width = max(len(k) for k in rows)
    print(f"MuJoCo {mujoco.__version__}, {os.cpu_count()} cores, paper case, dt = {DEFAULT_DT} s")
    for key, value in rows.items():
        print(
            f"  {key:<{width}}  {value:.4g}"
            if isinstance(value, float)
            else f"  {key:<{width}}  {value}"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)


if __name__ == "__main__":
    main()
