"""Monodromy benchmark (issue 23): the default figure, 24 points per loop on MuJoCo.

Run: ``python benchmarks/bench_monodromy.py [--points N] [--engine E] [--workers W] [--out FILE]
[--json FILE]``.

Prints the wall time of each stage and the CPU time of this process and of the runs' chunks
(each chunk times itself in the pool's worker; ``getrusage`` of the children does not see the
forkserver's workers); on a shared machine the CPU time is the honest measure: the figure's cost
on 2 idle cores is the runs' CPU time / 2 plus this process's CPU time. Target: the
default figure in under 5 minutes on 2 cores. Figures, not asserts: timings belong here, never
in tests. Every point is recomputed (no resume store).
"""

from __future__ import annotations

import argparse
import json
import resource
import time


def _cpu() -> float:
    """CPU time of this process, s (the pool's workers are counted by their chunks)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    return own.ru_utime + own.ru_stime


def main() -> None:
    from swingspring_mj.analysis import monodromy as mono

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=mono.DEFAULT_POINTS)
    parser.add_argument("--engine", default="mujoco")
    parser.add_argument("--workers", type=int, default=2, help="processes (2)")
    parser.add_argument("--out", default=None, help="also write the figure here (.png)")
    parser.add_argument("--json", metavar="FILE", help="also write the timings as JSON")
    parser.add_argument(
        "--quick", action="store_true", help=f"{mono.MIN_POINTS} points per loop (the fewest)"
    )
    args = parser.parse_args()
    if args.quick:
        args.points = mono.MIN_POINTS
    from swingspring_mj.analysis._headless import configure_headless

    configure_headless()
    wall0, cpu0 = time.perf_counter(), _cpu()
    res = mono.compute(points=args.points, engine=args.engine, workers=args.workers)
    t0 = time.perf_counter()
    fig = mono.draw(res)
    if args.out:
        fig.savefig(args.out, dpi=130)
    t_draw = time.perf_counter() - t0
    wall = time.perf_counter() - wall0
    own_cpu = _cpu() - cpu0
    cpu = own_cpu + res.timings_s["runs_cpu"]
    simulated = sum(p.duration_s for loop in res.loops.values() for p in loop.points)
    print(f"monodromy figure: {args.points} points per loop, {args.engine}, {args.workers} workers")
    for stage, t in res.timings_s.items():
        kind = "CPU (the runs' chunks)" if stage == "runs_cpu" else "wall"
        print(f"  {stage:<16s} {t:8.1f} s {kind}")
    print(f"  {'draw + save':<16s} {t_draw:8.1f} s wall")
    print(
        f"  total            {wall:8.1f} s wall, {cpu:.1f} s CPU ({own_cpu:.1f} s this "
        f"process, {res.timings_s['runs_cpu']:.1f} s the runs' chunks)"
    )
    print(f"  simulated        {simulated:8.0f} s of motion over {2 * args.points} points")
    print(
        f"  estimate on 2 idle cores: {own_cpu + res.timings_s['runs_cpu'] / 2:.0f} s (the "
        "runs' CPU shared by 2 workers, the rest serial); target < 300 s"
    )
    for name, loop in res.loops.items():
        dev = [abs(d) for d in loop.deviations_deg if d == d]
        print(
            f"  {name}: change {loop.change_deg:+.2f} deg (theory {loop.theory_change_deg:+.2f}), "
            f"max |step - second order| {max(dev):.4f} deg"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(
                {
                    "wall_s": wall,
                    "cpu_s": cpu,
                    "stages_s": {**res.timings_s, "draw": t_draw},
                    "simulated_s": simulated,
                },
                fh,
                indent=2,
            )


if __name__ == "__main__":
    main()
