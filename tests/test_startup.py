"""Start-up stays light: the package and the quick commands import no heavy library.

A behavioural guard, not a timing (``benchmarks/bench_startup.py`` measures the seconds): MuJoCo
and scipy take most of a cold start, so ``import swingspring_mj``, ``swingspring --help`` and
``swingspring info`` must not import them. Each case runs in a fresh interpreter, since this
test session has long imported both.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

HEAVY = ("mujoco", "scipy")
SWEEPS = Path(__file__).resolve().parents[1] / "sweeps"

# run `code`, then print the top-level names of every imported module on the last line
_PROBE = """\
import sys
try:
{code}
finally:
    sys.stdout.flush()
    print("modules:" + " ".join(sorted({{m.split(".")[0] for m in sys.modules}})), file=sys.stderr)
"""

CASES = {
    "import swingspring_mj": "import swingspring_mj",
    # the lazy public names resolve on first use only, not on import
    "import swingspring_mj and list its names": "import swingspring_mj\ndir(swingspring_mj)",
    "swingspring --help": "from swingspring_mj.cli import main\nmain(['--help'])",
    # the console entry point's hooks import nothing heavy (MuJoCo only for a refused MUJOCO_GL)
    "console script: swingspring info": (
        "import sys\nsys.argv = ['swingspring', 'info']\n"
        "from swingspring_mj.cli import console_main\nconsole_main()"
    ),
    "swingspring info": "from swingspring_mj.cli import main\nmain(['info'])",
    "swingspring info --json": "from swingspring_mj.cli import main\nmain(['info', '--json'])",
    # the point mass's values of the real-spring options need no model either
    "swingspring info --spring-mass 0": (
        "from swingspring_mj.cli import main\nmain(['info', '--spring-mass', '0'])"
    ),
    # the closed form as a formula: complete elliptic integrals with math only (issue 24.4)
    "swingspring precession --engine closed-form": (
        "from swingspring_mj.cli import main\nmain(['precession', '--engine', 'closed-form'])"
    ),
    # a sweep's parent parses and plans without the measurement (the workers import it)
    "swingspring sweep FILE --check": (
        "from swingspring_mj.cli import main\n"
        f"main(['sweep', {str(SWEEPS / 'tuning.toml')!r}, '--check'])"
    ),
    # --help of every command builds its parser only (its defaults from light modules)
    **{
        f"swingspring {name} --help": (
            f"from swingspring_mj.cli import main\ntry:\n    main([{name!r}, '--help'])\n"
            "except SystemExit:\n    pass"
        )
        for name in ("precession-map", "reproduce", "compare", "precession", "simulate")
    },
}


def imported_modules(code: str, cwd) -> set[str]:
    """Top-level names of the modules a fresh interpreter holds after running ``code``."""
    body = "\n".join("    " + line for line in code.splitlines())
    res = subprocess.run(
        [sys.executable, "-c", _PROBE.format(code=body)],
        capture_output=True,
        text=True,
        cwd=cwd,  # an empty folder: no file there can shadow a module
        timeout=60,
    )
    last = res.stderr.strip().splitlines()[-1]
    assert last.startswith("modules:"), res.stderr
    assert res.returncode == 0, res.stderr
    return set(last.removeprefix("modules:").split())


@pytest.mark.parametrize("case", CASES)
def test_quick_paths_import_neither_mujoco_nor_scipy(case, tmp_path):
    modules = imported_modules(CASES[case], tmp_path)
    assert "swingspring_mj" in modules
    assert not modules & set(HEAVY), f"{case} imported {sorted(modules & set(HEAVY))}"


def test_info_of_a_real_spring_builds_the_model(tmp_path):
    # the guard can fail: info with a real spring linearises the MuJoCo model
    code = "from swingspring_mj.cli import main\nmain(['info', '--spring-mass', '0.1'])"
    assert "mujoco" in imported_modules(code, tmp_path)


def test_the_probe_sees_a_heavy_import(tmp_path):
    # the guard can fail: a command that needs MuJoCo shows up as importing it
    run = "main(['simulate', '--engine', 'mujoco', '--duration', '1', '--out', 'x.npz'])"
    code = "from swingspring_mj.cli import main\n" + run
    assert "mujoco" in imported_modules(code, tmp_path)
