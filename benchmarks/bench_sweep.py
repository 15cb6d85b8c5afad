"""Sweep throughput: simulated seconds per wall second, 1 vs 2 local workers, and Dask overhead.

    python benchmarks/bench_sweep.py            # 256 MuJoCo runs of 1000 s (about an hour)
    python benchmarks/bench_sweep.py --quick    # 16 runs of 100 s (about a minute)

Every configuration runs the same sweep (MuJoCo only, the paper's parameters, initial states
scaled by 0.95-1.05 so that no two points are equal) through :func:`run_sweep`, so the timings
include everything a user waits for: starting the workers, stepping, measuring the precession
of every run, writing the chunks and assembling the NetCDF result.

* ``bare``: one ``simulate_mujoco`` call on one chunk's states in this process, scaled to the
  whole sweep: the stepping alone, the floor of the single-worker time.
* ``local 1``: the chunks one after another in this process (``--workers 1``).
* ``local 2``: a pool of two worker processes (``--workers 2``); speedup target >= 1.8.
* ``dask 2``: a ``dask.distributed.LocalCluster`` of two single-threaded worker processes,
  started before the clock; overhead against ``local 2`` target < 5 % at chunks of >= 1 s.

Timings are wall-clock on a shared machine: other jobs running at the same time slow some
configurations more than others, so repeat and compare the best figures.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import warnings
from pathlib import Path


def sweep_text(runs: int, duration: float, chunk_size: int) -> str:
    return f"""
[sweep]
name = "bench"
engines = ["mujoco"]
chunk_size = {chunk_size}
[base]
duration = {duration!r}
[axes]
scale = {{ start = 0.95, stop = 1.05, num = {runs} }}
"""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="16 runs of 100 s")
    parser.add_argument("--runs", type=int, help="runs in the sweep (256; quick 16)")
    parser.add_argument("--duration", type=float, help="simulated s per run (1000; quick 100)")
    parser.add_argument("--chunk-size", type=int, help="points per chunk (4; quick 2)")
    parser.add_argument("--no-dask", action="store_true", help="skip the Dask configuration")
    args = parser.parse_args(argv)
    runs = args.runs or (16 if args.quick else 256)
    duration = args.duration or (100.0 if args.quick else 1000.0)
    chunk_size = args.chunk_size or (2 if args.quick else 4)

    from swingspring_mj import PAPER_PARAMS
    from swingspring_mj._mujoco_engine import simulate_mujoco
    from swingspring_mj._state import InitialState
    from swingspring_mj._sweep import parse_sweep, run_sweep

    warnings.simplefilter("ignore")
    spec = parse_sweep(sweep_text(runs, duration, chunk_size), "bench.toml")
    simulated = runs * duration
    rows: list[tuple[str, float, str]] = []

    states = [InitialState.from_array(p["ic"]) for p in spec.chunk_points(0)]
    start = time.perf_counter()
    simulate_mujoco(states, PAPER_PARAMS, duration=duration, nthread=1)
    bare_chunk = time.perf_counter() - start
    bare = bare_chunk * runs / len(states)
    rows.append(("bare simulate_mujoco, 1 thread (scaled)", bare, ""))
    print(
        f"{runs} MuJoCo runs of {duration:g} s, {spec.n_chunks} chunks of {chunk_size} "
        f"({bare_chunk:.2f} s of stepping per chunk)",
        flush=True,
    )

    with tempfile.TemporaryDirectory() as tmp:
        walls = {}
        for workers in (1, 2):
            start = time.perf_counter()
            run_sweep(spec, Path(tmp) / f"local{workers}.nc", workers=workers, progress=False)
            walls[workers] = time.perf_counter() - start
            print(f"  local {workers}: {walls[workers]:.1f} s", flush=True)
        rows.append(("local, 1 worker (this process)", walls[1], ""))
        rows.append(
            (
                "local, 2 worker processes",
                walls[2],
                f"speedup {walls[1] / walls[2]:.2f}x (target >= 1.8)",
            )
        )
        if not args.no_dask:
            from distributed import LocalCluster

            with LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
            ) as cluster:
                start = time.perf_counter()
                run_sweep(
                    spec,
                    Path(tmp) / "dask.nc",
                    scheduler=cluster.scheduler_address,
                    progress=False,
                )
                wall = time.perf_counter() - start
            print(f"  dask 2: {wall:.1f} s", flush=True)
            rows.append(
                (
                    "dask LocalCluster, 2 workers x 1 thread",
                    wall,
                    f"overhead vs local 2: {100 * (wall / walls[2] - 1):+.1f} % (target < 5 %)",
                )
            )

    print()
    print("| configuration | wall (s) | simulated s per wall s | note |")
    print("| --- | --- | --- | --- |")
    for name, wall, note in rows:
        print(f"| {name} | {wall:.1f} | {simulated / wall:,.0f} | {note} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
