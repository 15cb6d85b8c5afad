"""The command line: outputs, summaries and every kind of bad input."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest
from conftest import default_sigint, sigint_state

from swingspring_mj import read_trajectory
from swingspring_mj.cli import COMMANDS, main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_info_prints_the_paper_case(capsys):
    code, out, _ = run(capsys, "info")
    assert code == 0
    assert "omega_R   = 3.141592654" in out
    assert "l0        = 0.75 m" in out
    assert "H = 4.02926e-07" in out and "J = 9.33921e-06" in out and "N = 0.000614423" in out


def test_simulate_npz_round_trip(tmp_path, capsys):
    out_file = tmp_path / "run.npz"
    code, out, _ = run(
        capsys, "simulate", "--engine", "mujoco", "--duration", "5", "--out", str(out_file)
    )
    assert code == 0 and "wrote" in out
    with np.load(out_file) as data:
        assert data["t"].shape == (101,)
        assert data["pos"].shape == (101, 3) and data["vel"].shape == (101, 3)
        meta = json.loads(str(data["meta"]))
    assert meta["engine"] == "mujoco"
    assert meta["dt"] == 0.00125 and meta["params"]["k"] == pytest.approx(4 * np.pi**2)
    assert set(meta["versions"]) >= {"mujoco", "numpy", "scipy", "swingspring_mj"}
    traj = read_trajectory(out_file)
    np.testing.assert_allclose(traj.pos[0], [0.006, 0, 0.012])


def test_simulate_csv_header_and_first_row(tmp_path, capsys):
    out_file = tmp_path / "exact.csv"
    code, _, _ = run(
        capsys,
        "simulate",
        "--engine",
        "exact",
        "--ic",
        "0.006",
        "0",
        "0.012",
        "0",
        "0.00489",
        "0",
        "--duration",
        "2",
        "--out",
        str(out_file),
    )
    assert code == 0
    lines = out_file.read_text().splitlines()
    assert lines[0] == "t,x,y,z,vx,vy,vz"
    np.testing.assert_allclose(
        [float(v) for v in lines[1].split(",")], [0, 0.006, 0, 0.012, 0, 0.00489, 0]
    )
    assert len(lines) == 1 + 41


@pytest.mark.parametrize(
    "argv, needle, flag",
    [
        (["--mass", "-1"], "mass m", "--mass"),
        (["--length", "0"], "length l", "--length"),
        (["--gravity", "nan"], "gravity g", "--gravity"),
        (["--stiffness", "inf"], "stiffness k", "--stiffness"),
        (["--stiffness", "5"], "use a stiffness k > m g / l", "--stiffness"),
        (["--ic", "0", "nan", "0", "0", "0", "0"], "not finite", "--ic"),
        (["--ic", "0", "0", "1.5", "0", "0", "0"], "above the pivot", "--ic"),
        (["--duration", "0"], "duration", "--duration"),
        (["--duration", "-5"], "duration", "--duration"),
        (["--dt", "0.2"], "largest allowed is T_Z/20 = 0.05 s", "--dt"),
        # the pair does not fit: the message says so and points at the sample interval
        (["--dt", "0.003"], "not a multiple of the time step", "--sample-dt"),
        (["--sample-dt", "0.051"], "not a multiple of the time step", "--sample-dt"),
    ],
)
def test_bad_input_exits_2_with_a_message(tmp_path, capsys, argv, needle, flag):
    out_file = tmp_path / "x.npz"
    code, _, err = run(capsys, "simulate", "--duration", "1", *argv, "--out", str(out_file))
    assert code == 2
    assert needle in err
    # the library's message names no flag; the CLI adds the flag of the value at fault
    assert err.rstrip().endswith(f"(set with {flag})")
    assert err.count("--") == 1
    assert "Traceback" not in err
    assert not out_file.exists()
    assert os.listdir(tmp_path) == []  # no partial output either


def test_output_file_rules(tmp_path, capsys):
    existing = tmp_path / "keep.npz"
    existing.write_bytes(b"precious")
    code, _, err = run(capsys, "simulate", "--duration", "1", "--out", str(existing))
    assert code == 2 and "already exists" in err and "--force" in err
    assert existing.read_bytes() == b"precious"
    code, _, _ = run(capsys, "simulate", "--duration", "1", "--out", str(existing), "--force")
    assert code == 0 and existing.read_bytes() != b"precious"

    code, _, err = run(capsys, "simulate", "--duration", "1", "--out", str(tmp_path / "a.h5"))
    assert code == 2 and "allowed: .npz, .csv" in err
    code, _, err = run(
        capsys, "simulate", "--duration", "1", "--out", str(tmp_path / "missing" / "a.npz")
    )
    assert code == 2 and "does not exist" in err


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write anywhere")
def test_unwritable_folder(tmp_path, capsys):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    code, _, err = run(capsys, "simulate", "--duration", "1", "--out", str(locked / "a.npz"))
    assert code == 2 and "not writable" in err


def test_unwritable_path_as_root_too(tmp_path, capsys):
    # a path through a regular file cannot be written by anyone, root included
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, _, err = run(capsys, "simulate", "--duration", "1", "--out", str(blocker / "a.npz"))
    assert code == 2 and "does not exist" in err


class _StderrWatch:
    """Read a process's stderr in a thread; wait for the first line that contains a needle."""

    def __init__(self, stream, needle: str) -> None:
        self.lines: list[str] = []
        self.seen = threading.Event()
        self._needle = needle
        self._thread = threading.Thread(target=self._read, args=(stream,), daemon=True)
        self._thread.start()

    def _read(self, stream) -> None:
        for line in stream:
            self.lines.append(line)
            if self._needle in line:
                self.seen.set()

    def text(self) -> str:
        self._thread.join(timeout=10)
        return "".join(self.lines)


def test_interrupted_run_leaves_no_file_and_no_traceback(tmp_path):
    out_file = tmp_path / "long.npz"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "swingspring_mj.cli",
            "simulate",
            "--engine",
            "mujoco",
            "--duration",
            "5000",  # minutes of stepping: the signal always lands inside the run
            "--out",
            str(out_file),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=default_sigint,
    )
    # the status line comes once main() runs and the input is checked: a signal before main()
    # would kill Python without cleanup, which is not the path under test
    started = _StderrWatch(proc.stderr, "simulating 5000 s with the mujoco engine")
    try:
        assert started.seen.wait(timeout=120), f"the run never started: {started.text()}"
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=60)
    finally:
        proc.kill()
        proc.wait()
    err, out = started.text(), proc.stdout.read()
    assert proc.returncode == 130, f"{err} ({sigint_state()})"
    assert "Traceback" not in err and "interrupted" in err
    assert "wrote" not in out  # the signal landed inside the run, not after it
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("command", [None, *COMMANDS])
def test_help_for_every_command(command):
    argv = [] if command is None else [command]
    res = subprocess.run(
        [sys.executable, "-m", "swingspring_mj.cli", *argv, "--help"],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
    assert res.stderr == ""
    prog = " ".join(["swingspring", *argv])
    assert res.stdout.startswith(f"usage: {prog} "), res.stdout[:200]
    if command is not None:
        # the command's own parser, not the one-line entry of the top-level table: it documents
        # options beyond --help
        options = {w.strip("[],") for w in res.stdout.split() if w.startswith(("--", "[--"))}
        assert options - {"--help"}, res.stdout


def test_every_command_is_in_the_top_level_help():
    res = subprocess.run(
        [sys.executable, "-m", "swingspring_mj.cli", "--help"], capture_output=True, text=True
    )
    for name, (_, help_line) in COMMANDS.items():
        assert name in res.stdout
        assert " ".join(help_line.split()[:3]) in " ".join(res.stdout.split())


def test_a_duration_between_samples_is_said_not_silently_cut(tmp_path, capsys):
    out = tmp_path / "cut.npz"
    run = ["simulate", "--engine", "exact", "--duration", "10.03", "--sample-dt", "0.05"]
    with pytest.warns(UserWarning, match=r"not a multiple of --sample-dt.*t = 10 s"):
        code = main([*run, "--out", str(out)])
    assert code == 0


def test_negative_numbers_in_any_notation_are_values(tmp_path):
    out = tmp_path / "neg.npz"
    ic = ["-6e-3", "0", "1.2e-2", "0", "-4.89e-3", "0"]
    code = main(
        ["simulate", "--engine", "exact", "--duration", "5", "--ic", *ic, "--out", str(out)]
    )
    assert code == 0
    assert read_trajectory(out).initial_state.vel[1] == -4.89e-3
