"""Run every benchmark, print one table and write one JSON file.

    python benchmarks/run_all.py [--quick] [--json benchmarks/latest.json] [--only NAME ...]

Each benchmark is its own script (``bench_*.py``, runnable alone) started in a fresh
interpreter, so one's warm caches and threads do not flatter the next; each writes its figures
as JSON, collected here. The ``reproduce`` entry times ``swingspring reproduce`` end to end,
by stage. Figures only: nothing here is a pass/fail test.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
BENCHMARKS = {
    "startup": "bench_startup.py",
    "mujoco": "bench_mujoco.py",
    "fast": "bench_fast.py",
    "sweep": "bench_sweep.py",
    "render": "bench_render.py",
    "precession_map": "bench_precession_map.py",
    "tracked": "bench_tracked.py",
    "normal_form2": "bench_normal_form2.py",
    "real_spring": "bench_real_spring.py",
    # issue 24.1: the coil constructions tried for the chain's path at the tendon coil's cost
    "coil_constructions": "bench_coil_constructions.py",
    "monodromy": "bench_monodromy.py",
    # every path of issue 24 as a ratio against its floor (benchmarks/perf_table.py writes
    # docs/performance.md's table from it)
    "floors": "bench_floors.py",
    "fit": "bench_fit.py",
}


def _run_script(name: str, script: str, quick: bool) -> dict:
    path = HERE / script
    if not path.exists():
        return {"status": f"missing {script}"}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.json"
        cmd = [sys.executable, str(path), "--json", str(out)] + (["--quick"] if quick else [])
        start = time.perf_counter()
        res = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - start
        if res.returncode != 0:
            tail = (res.stderr or res.stdout).strip().splitlines()[-3:]
            return {"status": "failed", "error": " | ".join(tail), "wall_s": wall}
        data = json.loads(out.read_text()) if out.exists() else {}
        return {"status": "ok", "wall_s": wall, "figures": data, "stdout": res.stdout}


def _run_reproduce(quick: bool) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [
            sys.executable,
            "-m",
            "swingspring_mj.cli",
            "reproduce",
            "--out",
            str(Path(tmp) / "res"),
        ] + (["--quick"] if quick else [])
        start = time.perf_counter()
        res = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - start
        if res.returncode != 0:
            return {"status": "failed", "error": res.stderr.strip()[-300:], "wall_s": wall}
        results = json.loads((Path(tmp) / "res" / "results.json").read_text())
        return {"status": "ok", "wall_s": wall, "figures": results["timings_s"]}


def _flatten(prefix: str, obj, out: dict) -> None:
    if isinstance(obj, dict):
        for k, v in obj.items():
            _flatten(f"{prefix}.{k}" if prefix else str(k), v, out)
    elif isinstance(obj, (int, float)) and not isinstance(obj, bool):
        out[prefix] = obj
    elif isinstance(obj, str) and len(obj) < 60:
        out[prefix] = obj


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="each benchmark's quick variant")
    ap.add_argument("--json", metavar="FILE", default=None, help="write everything here")
    ap.add_argument(
        "--only", nargs="*", choices=[*BENCHMARKS, "reproduce"], help="run only these benchmarks"
    )
    args = ap.parse_args()
    names = args.only or [*BENCHMARKS, "reproduce"]
    machine = {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
        "cores": os.cpu_count(),
        "load_average_at_start": os.getloadavg()[0],
    }
    results: dict = {"machine": machine, "quick": args.quick, "benchmarks": {}}
    for name in names:
        print(f"running {name} ...", file=sys.stderr, flush=True)
        entry = (
            _run_reproduce(args.quick)
            if name == "reproduce"
            else _run_script(name, BENCHMARKS[name], args.quick)
        )
        results["benchmarks"][name] = entry
    print(f"machine: {machine}")
    for name, entry in results["benchmarks"].items():
        print(f"\n== {name}: {entry['status']} ({entry.get('wall_s', 0):.1f} s wall)")
        if entry["status"] != "ok":
            print(f"   {entry.get('error', '')}")
            continue
        flat: dict = {}
        _flatten("", entry.get("figures", {}), flat)
        width = max((len(k) for k in flat), default=0)
        for k, v in flat.items():
            print(f"   {k:<{width}}  {v:.4g}" if isinstance(v, float) else f"   {k:<{width}}  {v}")
    if args.json:
        for entry in results["benchmarks"].values():
            entry.pop("stdout", None)
        Path(args.json).write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
