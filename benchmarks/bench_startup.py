"""Start-up time of the command line: how long a user waits before anything happens.

    python benchmarks/bench_startup.py [--quick] [--repeat N] [--json FILE]

Times, in fresh interpreters, ``swingspring --help``, ``swingspring info``,
``swingspring simulate --help``, ``swingspring precession --engine closed-form`` (the closed form
as a formula, issue 24.4) and ``python -c "import swingspring_mj"``, and prints the best
and the median wall time of ``--repeat`` runs each (best of N is the figure to compare: the
others measure the machine's load). Each run starts the same way as the console script (``from
swingspring_mj.cli import main``) in an empty temporary folder, so no file of the working folder
shadows a module. It also lists which heavy libraries each command imported. The targets are
``--help`` and ``info`` under 0.4 s and the closed-form formula under 0.3 s.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time

TARGET_S = 0.4
FORMULA = "swingspring precession --engine closed-form"
FORMULA_TARGET_S = 0.3
HEAVY = ("mujoco", "scipy", "matplotlib", "numba", "xarray")

# what the console script runs, then the heavy modules it imported as stderr's last line
# (argparse's --help exits through SystemExit, hence the finally)
_CLI = f"""\
import sys
from swingspring_mj.cli import main
try:
    code = main(sys.argv[1:])
finally:
    heavy = sorted({{m.split(".")[0] for m in sys.modules}} & set({HEAVY!r}))
    sys.stdout.flush()
    print("heavy:" + ",".join(heavy), file=sys.stderr)
sys.exit(code)
"""
CASES: dict[str, list[str]] = {
    "swingspring --help": ["--help"],
    "swingspring info": ["info"],
    "swingspring simulate --help": ["simulate", "--help"],
    FORMULA: ["precession", "--engine", "closed-form"],
}
IMPORT_CASE = 'python -c "import swingspring_mj"'


def _command(case: str) -> list[str]:
    if case == IMPORT_CASE:
        return [sys.executable, "-c", "import swingspring_mj"]
    return [sys.executable, "-c", _CLI, *CASES[case]]


def time_case(case: str, repeat: int, cwd: str) -> dict:
    """Wall times of ``repeat`` fresh runs of one case, s; raises if a run fails."""
    times = []
    heavy = ""
    for _ in range(repeat):
        start = time.perf_counter()
        res = subprocess.run(_command(case), capture_output=True, text=True, cwd=cwd)
        times.append(time.perf_counter() - start)
        if res.returncode != 0:
            raise RuntimeError(f"{case} exited {res.returncode}: {res.stderr.strip()[-300:]}")
        lines = res.stderr.strip().splitlines()
        if lines and lines[-1].startswith("heavy:"):
            heavy = lines[-1].removeprefix("heavy:")
    return {
        "best_s": min(times),
        "median_s": statistics.median(times),
        "runs": repeat,
        "heavy_imports": (heavy or "none") if case != IMPORT_CASE else "n/a",
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="5 runs per case instead of 15")
    ap.add_argument("--repeat", type=int, default=None, help="runs per case (best of N)")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args(argv)
    repeat = args.repeat or (5 if args.quick else 15)
    results = {}
    with tempfile.TemporaryDirectory() as empty:
        for case in [*CASES, IMPORT_CASE]:
            results[case] = time_case(case, repeat, empty)

    width = max(len(c) for c in results)
    print(
        f"start-up, fresh interpreters, best and median of {repeat} runs (target {TARGET_S} s; "
        f"{FORMULA}: {FORMULA_TARGET_S} s)"
    )
    print(f"{'command':<{width}}  {'best s':>7}  {'median s':>8}  heavy modules imported")
    for case, r in results.items():
        print(f"{case:<{width}}  {r['best_s']:7.3f}  {r['median_s']:8.3f}  {r['heavy_imports']}")
    if args.json:
        with open(args.json, "w") as fh:
            targets = {"target_s": TARGET_S, "formula_target_s": FORMULA_TARGET_S}
            json.dump({**targets, "cases": results}, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
