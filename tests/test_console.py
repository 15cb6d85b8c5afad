"""The two entry points of the command line: ``main(argv)`` changes no process-wide state;
``console_main()`` (the ``swingspring`` script and ``python -m swingspring_mj``) installs the
process's hooks first and exits with 130 after an interrupt, wherever the signal landed.

The interrupt tests wait for a line the child prints once its hooks are installed and its
work has begun, then send the signal: nothing depends on the machine's load.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tomllib
import warnings
from pathlib import Path

import pytest
from conftest import default_sigint, sigint_state

from swingspring_mj import cli

ROOT = Path(__file__).resolve().parents[1]

# a run whose duration is not a whole number of samples: a warning, in a fraction of a second
WARNING_RUN = ["simulate", "--engine", "exact", "--duration", "10.03", "--sample-dt", "0.05"]
WARNING_LINE = "swingspring: warning: --duration 10.03 s is not a multiple of --sample-dt"


def test_main_changes_no_process_wide_state(tmp_path):
    import mujoco  # noqa: F401 (its EGL module sets PYOPENGL_PLATFORM on import: not main's doing)

    hooks = (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT))
    show, environ = warnings.showwarning, dict(os.environ)
    assert cli.main(["info"]) == 0
    with pytest.warns(UserWarning, match="not a multiple of --sample-dt"):
        assert cli.main([*WARNING_RUN, "--out", str(tmp_path / "r.npz")]) == 0
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == hooks
    assert warnings.showwarning is show
    assert dict(os.environ) == environ


def test_the_console_script_is_console_main():
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts == {"swingspring": "swingspring_mj.cli:console_main"}


@pytest.mark.parametrize("module", ["swingspring_mj", "swingspring_mj.cli"])
def test_python_m_is_the_console_script(tmp_path, module):
    """``python -m`` runs console_main: its warnings are one ``swingspring: warning:`` line."""
    out = tmp_path / "r.npz"
    res = subprocess.run(
        [sys.executable, "-m", module, *WARNING_RUN, "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    assert WARNING_LINE in res.stderr and "UserWarning" not in res.stderr
    assert out.is_file()


# A command that begins its work and then waits to be interrupted; run with ``python -m`` (the
# way that used to turn a caught Ctrl-C into death by SIGINT, return code -2).
_WAITING_COMMAND = """
import signal, sys
from swingspring_mj.cli import console_main, info

def run(args):
    print("ready", file=sys.stderr, flush=True)  # the hooks are installed, the work has begun
    signal.pause()  # a signal before this line raises at once: no window
    return 0

info.run = run
sys.argv = ["swingspring", "info"]
sys.exit(console_main())
"""

# A Ctrl-C that lands in code run by exec of a string (a dataclass or namedtuple being made,
# numba compiling): under -m, CPython marked such an interrupt as unhandled even though main()
# handled it, and the interpreter's exit killed itself with SIGINT (return code -2, issue 18).
# The signal is sent from inside the exec'd code, so it lands there every time.
_INTERRUPTED_IN_EXEC = """
import sys
from swingspring_mj.cli import console_main, info

def run(args):
    exec("import os, signal, time\\nos.kill(os.getpid(), signal.SIGINT)\\ntime.sleep(60)")

info.run = run
sys.argv = ["swingspring", "info"]
sys.exit(console_main())
"""


def _module(folder: Path, name: str, code: str) -> list[str]:
    (folder / f"{name}.py").write_text(code)
    return [sys.executable, "-m", name]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_an_interrupt_ends_the_command_with_130(tmp_path, sig):
    proc = subprocess.Popen(
        _module(tmp_path, "waiting_command", _WAITING_COMMAND),
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=default_sigint,
    )
    try:
        assert proc.stderr.readline() == "ready\n"
        proc.send_signal(sig)
        proc.wait(timeout=60)
        err = proc.stderr.read()
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 130, f"{err} ({sigint_state()})"
    assert err == "swingspring: interrupted; no output was written\n"


def test_an_interrupt_inside_exec_code_still_exits_130(tmp_path):
    res = subprocess.run(
        _module(tmp_path, "interrupted_in_exec", _INTERRUPTED_IN_EXEC),
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=default_sigint,
    )
    assert res.stderr == "swingspring: interrupted; no output was written\n"
    assert res.returncode == 130  # -2 when the handler raised KeyboardInterrupt itself
