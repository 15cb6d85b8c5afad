"""Hostile inputs (issue 20, deliverable 7): each is a one-line error, a refusal with its
reason, a warning with the numbers, or a correct result - never a traceback or a hang."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from swingspring_mj.cli import main as cli_main

ENV = {**os.environ, "MUJOCO_GL": "egl"}


def run(capsys, *argv):
    code = cli_main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def run_console(*argv, env=None, timeout=120, cwd=None):
    """The console script in a subprocess (for environment variables and process hooks)."""
    return subprocess.run(
        [sys.executable, "-m", "swingspring_mj", *argv],
        capture_output=True,
        text=True,
        env={**ENV, **(env or {})},
        timeout=timeout,
        cwd=cwd,
    )


# ------------------------------------------------------------- 1. --length 0, MPLBACKEND=bogus


@pytest.mark.parametrize(
    ("flags", "named"),
    [
        (["--length", "0"], "--length"),
        (["--length", "-0.4"], "--length"),
        (["--length", "nan"], "--length"),
        (["--length", "0.6", "--gravity", "0"], "--gravity"),
        (["--length", "0.6", "--mass", "-2"], "--mass"),
    ],
)
def test_measure_refuses_a_length_that_is_not_positive(capsys, flags, named):
    code, out, err = run(capsys, "measure", "--sample", *flags)
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1 and named in err and "positive and finite" in err


def test_measure_plot_ignores_a_bogus_mplbackend(tmp_path):
    """The figure is drawn on Agg: an unknown MPLBACKEND does not matter."""
    png = tmp_path / "fig.png"
    res = run_console("measure", "--sample", "--plot", str(png), env={"MPLBACKEND": "no-such"})
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
