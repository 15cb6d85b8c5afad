"""Every path of issue 24 against its floor, measured in the same run, as a ratio.

    python benchmarks/bench_floors.py [--quick] [--json FILE] [--only NAME ...]

Each figure is the project's path and a floor timed side by side in this process (CPU time,
best of a few, interleaved), so the ratio does not depend on the machine's load as much as
either time does:

* ``point_mass_step``: 1000 s of the paper's spring by ``simulate("mujoco")`` against MuJoCo's
  bare ``rollout`` of the same model (``bench_mujoco.bare_rollout_seconds``), per step.
* ``read_csv``: :func:`read_any` of a tracked CSV (``--rows``: 2M; 200k with ``--quick``)
  against ``np.loadtxt`` of the same file (target: within 2x).
* ``measure``: :func:`measure_trajectory` on the same samples against the arithmetic it
  cannot avoid, one pass of the windowed fits over the record at the measured frequency
  (``_fit_windows``: the design matrices and normal equations of every window; the
  measurement makes two such passes, one at the coarse and one at the refined frequency, plus
  the bounce check on every fourth window and the plateaus); also its peak memory above the
  read trajectory (``tracemalloc``; target for 2M samples: the whole command under 5 s and
  400 MB).
* ``read_csv_z``, ``measure_z``, ``measure_command_z`` (``--only measurement_z
  measure_command_z``): the same on a table with a z column (``t,x,y,z``, as a camera that
  sees the height or a simulation writes it): the bounce check and frequency added, a fourth
  column read.
* ``closed_form_command``: ``swingspring precession --engine closed-form`` (a fresh
  interpreter, wall time, best of N) against ``python -c "import numpy"`` (target 0.3 s).
* ``sweep``: the CPU time of ``swingspring sweep --workers 1`` (one process, so every cost
  is counted: start-up, imports, parsing, measuring, writing; the package's bytecode compiled
  beforehand, as an installed package's is, even under ``PYTHONDONTWRITEBYTECODE``) against
  the bare simulations of its points (target: overhead under 5 % at 9+ points);
  ``sweeps/tuning.toml`` (9 x 1000 s; ``--quick``: 200 s, too short to measure the
  precession, so that part is left out). Also
  ``sweep_pool``: the same sweep with ``--workers 2`` (the forkserver pool), the CPU of its
  whole process tree (Linux: this process a child subreaper, so the forkserver and its workers,
  orphaned when the sweep exits, are reaped here and counted by ``RUSAGE_CHILDREN``). Each
  also gives ``outside_chunks_s``: the tree's CPU less what its chunks recorded (start-up,
  imports outside the chunks, parsing, writing; with one worker the compute imports fall in
  the first chunk), steadier than the overhead, which is a difference of two long timings.
  Two more floors, because on a shared machine the CPU of the same simulation moves by several
  per cent with what runs beside it: ``pool_floor_s``, the bare simulations run two at a time
  in a pool as the sweep's workers run them (two processes at once on 2 cores each take a few
  per cent more CPU: the hardware's cost), and ``simulations_in_run_s``, the CPU of the
  sweep's own simulations as its chunks timed them (``simulate_cpu_s``), in the same processes
  at the same moments: ``overhead_in_run_percent`` is everything else (start-up, imports,
  the pool, measuring, comparing, writing) against them, immune to the load.
* coil figures (issue 24.1-2): taken from ``bench_real_spring.floor_figures()`` and
  ``bench_mujoco.floor_figures()`` when those functions exist (each returns
  ``{name: {"project_s": .., "floor_s": .., "ratio": .., "floor": "what"}}``); else listed as
  ``not measured``.

``python benchmarks/perf_table.py FILE.json`` writes the table of ``docs/performance.md``
from this output (and prints the README's short table).
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc
import warnings
from collections.abc import Callable
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))


def _cpu_best(fn: Callable[[], object], repeat: int) -> float:
    best = math.inf
    for _ in range(repeat):
        c0 = time.process_time()
        fn()
        best = min(best, time.process_time() - c0)
    return best


def _pair(project: Callable, floor: Callable, repeat: int) -> tuple[float, float]:
    """Best CPU times of ``project`` and ``floor``, interleaved."""
    p = f = math.inf
    for _ in range(repeat):
        p = min(p, _cpu_best(project, 1))
        f = min(f, _cpu_best(floor, 1))
    return p, f


def _entry(project: float, floor: float, what: str, **extra) -> dict:
    return {
        "project_s": project,
        "floor_s": floor,
        "ratio": project / floor,
        "floor": what,
        **extra,
    }


# --------------------------------------------------------------------------- point mass


def point_mass_step(quick: bool) -> dict:
    from bench_mujoco import bare_rollout_seconds

    from swingspring_mj import simulate

    duration = 100.0 if quick else 1000.0
    nstep = duration / 0.00125

    def project():
        simulate("mujoco", duration=duration)

    p, f = _pair(project, lambda: bare_rollout_seconds(duration), 2 if quick else 3)
    return _entry(
        p / nstep,
        f / nstep,
        "bare mujoco rollout of the same model",
        unit="s per RK4 step",
        duration_s=duration,
    )


# --------------------------------------------------------------------------- measurement


def _tracked_csv(rows: int, folder: Path, z: bool = False) -> Path:
    from swingspring_mj.analysis.make_tracked_sample import (
        clean_run,
        degrade,
        lab_spring,
        lab_state,
        write_csv,
    )

    fps, drop = 200.0, 0.03
    duration = rows / (fps * (1.0 - drop)) + 2.0
    params = lab_spring()
    run = clean_run(params, lab_state(params), duration + 1.0, sample_dt=0.02)
    data = degrade(run, duration=duration, fps=fps, noise_m=5e-4, drop=drop, keep_z=z)
    return write_csv(folder / "tracked.csv", {k: v[:rows] for k, v in data.items()})


def measurement(quick: bool, rows: int | None, z: bool = False) -> dict:
    """``read_csv`` and ``measure`` (``read_csv_z`` and ``measure_z`` with ``z``: the table has a
    z column)."""
    import numpy as np

    from swingspring_mj.measure._tabular import read_any
    from swingspring_mj.measure._tracked import measure_trajectory
    from swingspring_mj.measure._tracked_fits import _fit_windows

    rows = rows or (200_000 if quick else 2_000_000)
    repeat = 2 if quick or rows > 500_000 else 3
    with tempfile.TemporaryDirectory() as tmp:
        path = _tracked_csv(rows, Path(tmp), z)
        p, f = _pair(
            lambda: read_any(path, units="mm"),
            lambda: np.loadtxt(path, delimiter=",", skiprows=2),
            repeat,
        )
        columns = "t,x,y,z" if z else "t,x,y"
        read = _entry(
            p, f, "np.loadtxt of the same file", rows=rows, columns=columns, target_ratio=2.0
        )
        traj = read_any(path, units="mm")
    t = np.asarray(traj.t)
    xy = np.column_stack([traj.x - np.mean(traj.x), traj.y - np.mean(traj.y)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        done = measure_trajectory(traj, warn=False)
    omega = 2.0 * math.pi * done.swing_frequency_hz
    period = 2.0 * math.pi / omega
    half = 0.5 * done.settings["window_periods"] * period
    centres = np.arange(t[0] + half, t[-1] - half + 1e-12, 0.5 * period)
    dt = float(np.median(np.diff(t)))

    def fit_pass():
        _fit_windows(t, xy, centres, half, omega, period, False, dt)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p, f = _pair(lambda: measure_trajectory(traj, warn=False), fit_pass, repeat)
        tracemalloc.start()
        base = tracemalloc.get_traced_memory()[0]
        measure_trajectory(traj, warn=False)
        peak = tracemalloc.get_traced_memory()[1] - base
        tracemalloc.stop()
    meas = _entry(
        p,
        f,
        "one pass of its windowed fits",
        samples=rows,
        columns=columns,
        us_per_sample=1e6 * p / rows,
        peak_mb_above_data=peak / 2**20,
    )
    sfx = "_z" if z else ""
    return {f"read_csv{sfx}": read, f"measure{sfx}": meas}


#: Runs the command given and prints its CPU time (s) and peak RSS (kB, Linux): the command is
#: started from this small interpreter, not from the benchmark, whose memory (the 2M-row table
#: it made) a forked child's peak RSS would count until its exec.
_LAUNCH = (
    "import resource, subprocess, sys\n"
    "subprocess.run(sys.argv[1:], check=True, capture_output=True)\n"
    "r = resource.getrusage(resource.RUSAGE_CHILDREN)\n"
    "print(r.ru_utime + r.ru_stime, r.ru_maxrss)\n"
)


def measure_command(rows: int, z: bool = False, repeat: int = 3) -> dict:
    """``swingspring measure FILE`` end to end in a fresh interpreter: wall, CPU and peak RSS
    (``z``: of a table with a z column), the run of least CPU of ``repeat`` (the machine is
    shared) and the largest peak RSS of them."""
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        path = _tracked_csv(rows, Path(tmp), z)
        cmd = [sys.executable, "-m", "swingspring_mj.cli", "measure", str(path), "--units", "mm"]
        for _ in range(repeat):
            w0 = time.perf_counter()
            out = subprocess.run(
                [sys.executable, "-c", _LAUNCH, *cmd], check=True, capture_output=True, text=True
            )
            wall = time.perf_counter() - w0
            cpu, maxrss = out.stdout.split()
            runs.append((float(cpu), wall, float(maxrss) / 1024))
    cpu, wall, _ = min(runs)
    return {
        "rows": rows,
        "columns": "t,x,y,z" if z else "t,x,y",
        "wall_s": wall,
        "cpu_s": cpu,
        "cpu_s_runs": [r[0] for r in runs],
        "peak_rss_mb": max(r[2] for r in runs),
        "target_s": 5.0,
        "target_mb": 400.0,
    }


# --------------------------------------------------------------------------- closed form


def _wall_best(cmd: list[str], repeat: int) -> float:
    best = math.inf
    for _ in range(repeat):
        w0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        best = min(best, time.perf_counter() - w0)
    return best


def closed_form_command(quick: bool) -> dict:
    repeat = 5 if quick else 9  # start-ups are cheap; the best of a few is the figure
    cli = [sys.executable, "-m", "swingspring_mj.cli", "precession", "--engine", "closed-form"]
    p = f = math.inf
    for _ in range(repeat):  # interleaved
        p = min(p, _wall_best(cli, 1))
        f = min(f, _wall_best([sys.executable, "-c", "import numpy"], 1))
    return _entry(p, f, "python -c 'import numpy' (start-up)", target_s=0.3, unit="s wall")


# --------------------------------------------------------------------------- sweep


_PR_SET_CHILD_SUBREAPER = 36  # linux/prctl.h


def _subreaper(on: bool) -> bool:
    """Make this process the reaper of its orphaned descendants (Linux); False elsewhere."""
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(_PR_SET_CHILD_SUBREAPER, int(on), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _tree_cpu(
    cmd: list[str], env: dict[str, str] | None = None
) -> tuple[float, float, subprocess.CompletedProcess]:
    """CPU (s) of ``cmd`` and of every process it started, its wall time (s) and its result.

    A sweep's pool workers are children of the forkserver, which outlives the sweep by a
    moment and is reaped by nobody the sweep waits for: as a subreaper this process inherits
    it (and any worker it left) and waits for all of them before reading ``RUSAGE_CHILDREN``.
    """
    if not _subreaper(True):
        raise RuntimeError("no child subreaper on this system: the pool's CPU is not counted")
    try:
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        w0 = time.perf_counter()
        res = subprocess.run(cmd, capture_output=True, text=True, env=env)
        wall = time.perf_counter() - w0
        while True:  # the orphans: the forkserver, its workers, the resource tracker
            try:
                os.wait()
            except ChildProcessError:
                break
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    finally:
        _subreaper(False)
    return (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), wall, res


def _chunks_cpu(out: Path, key: str = "cpu_s") -> float:
    """The CPU (s) the chunks of the sweep that wrote ``out`` recorded (``--keep-chunks``):
    their whole (``cpu_s``) or their simulations' alone (``simulate_cpu_s``)."""
    files = out.parent.glob(f"{out.name}.chunks/chunk_*.json")
    return sum(json.loads(p.read_text())["timing"][key] for p in files)


def sweep_overhead(quick: bool) -> dict:
    """CPU of ``swingspring sweep --workers 1`` (one process: every cost counted) against the
    bare simulations of its points (``simulate`` of each engine, in this warm process); and the
    same sweep in a pool of 2 workers, the CPU of the whole process tree."""
    from swingspring_mj import InitialState, SpringParams, simulate
    from swingspring_mj.analysis.sweep.parse import load_sweep

    toml = HERE.parent / "sweeps" / "tuning.toml"
    duration = 200.0 if quick else None
    spec = load_sweep(toml, duration=duration) if duration else load_sweep(toml)

    def bare() -> None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for pt in spec.points:
                for engine in spec.engines:
                    simulate(
                        engine,
                        InitialState.from_array(pt["ic"]),
                        SpringParams(**pt["params"]),
                        duration=pt["duration"],
                        sample_dt=pt["sample_dt"],
                    )

    bare()  # warm: imports and caches are the sweep's overhead, not the floor's
    floor = _cpu_best(bare, 1)
    pool_floor = _bare_in_pool(spec)

    with tempfile.TemporaryDirectory() as tmp:
        # every process reads compiled bytecode, as an installed package's do (pip compiles
        # it): under PYTHONDONTWRITEBYTECODE (set on some machines, e.g. CI sandboxes) each
        # process would compile the package's sources again, ~0.2 s of CPU each; a short
        # sweep first writes the bytecode into a private cache
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env["PYTHONPYCACHEPREFIX"] = str(Path(tmp) / "pycache")
        cmd = [sys.executable, "-m", "swingspring_mj.cli", "sweep", str(toml), "--workers", "1"]
        cmd += ["--out", str(Path(tmp) / "sweep.nc"), "--quiet", "--keep-chunks"]
        warm = [*cmd, "--duration", "20", "--force"]
        warm[warm.index("--out") + 1] = str(Path(tmp) / "warm.nc")
        warm[warm.index("--workers") + 1] = "2"
        subprocess.run(warm, capture_output=True, env=env)
        cmd += ["--duration", str(duration)] if duration else []
        total, wall, res = _tree_cpu(cmd, env)
        if res.returncode not in (0, 1):
            raise RuntimeError(res.stderr.strip()[-300:])
        chunks = _chunks_cpu(Path(tmp) / "sweep.nc")
        sims = _chunks_cpu(Path(tmp) / "sweep.nc", "simulate_cpu_s")
        pool_cmd = list(cmd)
        pool_cmd[pool_cmd.index("--workers") + 1] = "2"
        pool_cmd[pool_cmd.index("--out") + 1] = str(Path(tmp) / "pool.nc")
        try:
            pool_total, pool_wall, pool_res = _tree_cpu(pool_cmd, env)
            pool = None if pool_res.returncode in (0, 1) else pool_res.stderr.strip()[-200:]
            pool_chunks = _chunks_cpu(Path(tmp) / "pool.nc")
            pool_sims = _chunks_cpu(Path(tmp) / "pool.nc", "simulate_cpu_s")
        except RuntimeError as exc:
            pool, pool_total, pool_wall, pool_chunks = str(exc), math.nan, math.nan, math.nan
            pool_sims = math.nan

    floor = min(floor, _cpu_best(bare, 1))  # the best of one pass before, one after
    pool_floor = min(pool_floor, _bare_in_pool(spec))
    what = dict(points=len(spec.points), point_duration_s=spec.points[0]["duration"])
    figures = {
        "sweep": _entry(
            total,
            floor,
            "the bare simulations of its points",
            **what,
            wall_s=wall,
            outside_chunks_s=total - chunks,
            overhead_percent=100.0 * (total - floor) / floor,
            target_percent=5.0,
            simulations_in_run_s=sims,
            overhead_in_run_percent=100.0 * (total - sims) / sims,
        )
    }
    if pool is not None:
        figures["sweep_pool"] = {"status": f"failed: {pool}"}
    else:
        figures["sweep_pool"] = _entry(
            pool_total,
            floor,
            "the bare simulations of its points",
            **what,
            workers=2,
            wall_s=pool_wall,
            outside_chunks_s=pool_total - pool_chunks,
            overhead_percent=100.0 * (pool_total - floor) / floor,
            target_percent=5.0,
            pool_floor_s=pool_floor,
            overhead_vs_pool_floor_percent=100.0 * (pool_total - pool_floor) / pool_floor,
            simulations_in_run_s=pool_sims,
            overhead_in_run_percent=100.0 * (pool_total - pool_sims) / pool_sims,
        )
    return figures


def _bare_point(point: dict, engines: list[str]) -> float:
    """CPU (s) of the bare simulations of one sweep point (every engine), in this process."""
    from swingspring_mj import InitialState, SpringParams, simulate

    c0 = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for engine in engines:
            simulate(
                engine,
                InitialState.from_array(point["ic"]),
                SpringParams(**point["params"]),
                duration=point["duration"],
                sample_dt=point["sample_dt"],
            )
    return time.process_time() - c0


def _bare_in_pool(spec) -> float:
    """CPU (s) of the bare simulations of the sweep's points run two at a time, as the sweep's
    pool of 2 workers runs them (one point per task, the same order): two processes computing at
    once on 2 cores each take a few per cent more CPU for the same work (shared caches, memory
    bandwidth, clock), which is the hardware's cost, not the sweep's. Forked from this warm
    process (imports and caches are not counted), each simulation timed inside its worker."""
    import multiprocessing
    from functools import partial

    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(2) as pool:
        work = partial(_bare_point, engines=list(spec.engines))
        return float(sum(pool.map(work, spec.points, chunksize=1)))


# --------------------------------------------------------------------------- the coil helper's


def coil_figures(quick: bool) -> dict:
    """The coil paths (issue 24.1-2), where their benchmark modules provide them."""
    out: dict = {}
    for module in ("bench_real_spring", "bench_mujoco"):
        fn = getattr(importlib.import_module(module), "floor_figures", None)
        if fn is None:
            out[f"coil ({module}.floor_figures)"] = {
                "status": "not measured: the coil paths of issue 24.1-2 add floor_figures() here"
            }
            continue
        out.update(fn(quick=quick))
    return out


PATHS = {
    "point_mass_step": point_mass_step,
    "measurement": None,  # read_csv and measure
    "closed_form_command": closed_form_command,
    "sweep": sweep_overhead,
    "coil": coil_figures,
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short runs (for run_all.py --quick)")
    ap.add_argument("--json", metavar="FILE", help="write the figures here")
    ap.add_argument("--rows", type=int, default=None, help="rows of the tracked CSV")
    extra = ["measure_command", "measurement_z", "measure_command_z"]
    ap.add_argument("--only", nargs="*", choices=[*PATHS, *extra])
    args = ap.parse_args(argv)
    names = args.only or [*PATHS, *extra]
    figures: dict = {}
    for name in names:
        print(f"measuring {name} ...", file=sys.stderr, flush=True)
        try:
            if name in ("measurement", "measurement_z"):
                figures.update(measurement(args.quick, args.rows, name.endswith("_z")))
            elif name in ("measure_command", "measure_command_z"):
                figures[name] = measure_command(
                    args.rows or (200_000 if args.quick else 2_000_000), name.endswith("_z")
                )
            elif name == "coil":
                figures.update(coil_figures(args.quick))
            elif name == "sweep":
                figures.update(sweep_overhead(args.quick))
            else:
                figures[name] = PATHS[name](args.quick)
        except Exception as exc:  # one failing path must not hide the others
            figures[name] = {"status": f"failed: {type(exc).__name__}: {exc}"[:200]}
    figures["machine"] = {
        "load_average": os.getloadavg()[0],
        "cores": os.cpu_count(),
        "quick": args.quick,
        "date": time.strftime("%Y-%m-%d"),
    }
    for name, entry in figures.items():
        if "ratio" in entry:
            print(
                f"{name:<22} {entry['project_s']:.4g} s against {entry['floor_s']:.4g} s "
                f"({entry['floor']}): {entry['ratio']:.2f}x"
            )
        else:
            shown = ", ".join(
                f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in entry.items()
            )
            print(f"{name:<22} {' '.join(shown.split())}")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
