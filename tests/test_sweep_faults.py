"""Sweeps under faults: huge grids, two sweeps on one output, a killed sweep, bad schedulers.

Signals wait for an observable event (a lock file, a chunk file), never a fixed sleep; the
bounds on time are generous (a few times the timeout plus the start-up of Python).
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from swingspring_mj import SwingSpringError
from swingspring_mj.analysis.sweep import parse as parse_module
from swingspring_mj.analysis.sweep import parse_sweep, run_sweep
from swingspring_mj.analysis.sweep.budget import MAX_POINTS, MAX_STEPS
from swingspring_mj.analysis.sweep.lock import OutputLock, lock_path_for

SWEEP_CMD = [sys.executable, "-m", "swingspring_mj", "sweep"]
ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}

# averaged engine only: milliseconds per run
FAST = """
[sweep]
engines = ["modulation"]
chunk_size = 1
[base]
duration = 600.0
[axes]
scale = [0.9, 1.0]
"""

# a few seconds of MuJoCo stepping per chunk: long enough to act while it runs
SLOW = """
[sweep]
engines = ["mujoco"]
chunk_size = 1
[base]
duration = 2000.0
[axes]
scale = [1.0, 1.1, 1.2, 1.3, 1.4, 1.5]
"""


def wait_for(condition, what: str, timeout: float = 120.0, proc=None) -> None:
    """Poll ``condition`` until it holds (an observable event), failing after ``timeout``."""
    end = time.monotonic() + timeout
    while not condition():
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"the sweep exited ({proc.returncode}) before {what}")
        if time.monotonic() > end:
            pytest.fail(f"no {what} after {timeout:g} s")
        time.sleep(0.05)


# ----------------------------------------------------------------------------- the budget
def test_huge_grid_is_refused_from_its_axes_before_any_point_is_built(monkeypatch):
    def no_points(*args, **kwargs):
        raise AssertionError("a point was built before the budget check")

    monkeypatch.setattr(parse_module, "resolve_point", no_points)
    text = (
        '[sweep]\nengines = ["mujoco", "modulation"]\n[axes]\n'
        "scale = { start = 0.5, stop = 1.5, num = 1000 }\n"
        "tuning = { start = 0.99, stop = 1.01, num = 1000 }\n"
        "J_over_N = { start = 0.0, stop = 0.02, num = 1000 }\n"
    )
    for allow_long in (False, True):  # too many points to hold: refused even when allowed
        with pytest.raises(SwingSpringError) as info:
            parse_sweep(text, "huge.toml", allow_long=allow_long)
        assert "1,000,000,000 points x 2 engines" in str(info.value)
        assert f"{MAX_POINTS:,} points" in str(info.value)


def test_axis_of_too_many_values_is_refused_before_it_is_made():
    text = (
        '[sweep]\nengines = ["modulation"]\n[axes]\nscale = { start = 1, stop = 2, step = 1e-12 }\n'
    )
    expected = r"line 4: \[axes\] scale.step: the range has 1e\+12"
    with pytest.raises(SwingSpringError, match=expected):
        parse_sweep(text, "long.toml", allow_long=True)


LONG = """
[sweep]
engines = ["mujoco"]
chunk_size = 1
[base]
duration = 2000000.0
[axes]
scale = [1.0, 2.0]
"""


def test_costly_sweep_needs_an_explicit_override(tmp_path):
    with pytest.raises(SwingSpringError) as info:
        parse_sweep(LONG, "long.toml")
    assert info.value.parameter == "allow_long"
    message = str(info.value)
    assert "2 runs" in message and "3.2e+09 steps" in message and f"{MAX_STEPS:.3g}" in message
    spec = parse_sweep(LONG, "long.toml", allow_long=True)
    assert spec.estimate.steps == pytest.approx(2 * 2e6 / 0.00125)

    path = tmp_path / "long.toml"
    path.write_text(LONG)
    refused = subprocess.run(
        [*SWEEP_CMD, str(path), "--check"], capture_output=True, text=True, env=ENV
    )
    assert refused.returncode == 2, refused.stderr
    assert "(set with --allow-long)" in refused.stderr and "Traceback" not in refused.stderr
    allowed = subprocess.run(
        [*SWEEP_CMD, str(path), "--check", "--allow-long"], capture_output=True, text=True, env=ENV
    )
    assert allowed.returncode == 0, allowed.stderr
    assert "estimate  2 points x 1 engine = 2 runs" in allowed.stdout


# ----------------------------------------------------------------------------- the lock
def test_live_lock_refuses_naming_its_holder_and_touches_nothing(tmp_path, xr):
    out = tmp_path / "r.nc"
    held = OutputLock(out)
    held.acquire()  # this process: alive
    before = lock_path_for(out).read_text()
    with pytest.raises(SwingSpringError, match=f"process {os.getpid()} on "):
        run_sweep(parse_sweep(FAST), out, workers=1, progress=False)
    assert lock_path_for(out).read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.nc.lock"]
    held.release()
    assert not lock_path_for(out).exists()


def test_stale_lock_of_a_killed_run_is_taken_over(tmp_path, xr):
    out = tmp_path / "r.nc"
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()  # its pid is now free
    lock_path_for(out).write_text(
        json.dumps({"pid": gone.pid, "host": socket.gethostname(), "started": "1"})
    )
    outcome = run_sweep(parse_sweep(FAST), out, workers=1, progress=False)
    assert outcome.runs == 2 and out.exists()
    assert not lock_path_for(out).exists()


def test_second_sweep_on_the_same_output_refuses_cleanly(tmp_path, xr):
    sweep = tmp_path / "slow.toml"
    sweep.write_text(SLOW)
    out = tmp_path / "r.nc"
    first = subprocess.Popen(
        [*SWEEP_CMD, str(sweep), "--out", str(out), "--workers", "1", "--quiet"],
        env=ENV,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        wait_for(lock_path_for(out).exists, "lock file", proc=first)
        second = subprocess.run(
            [*SWEEP_CMD, str(sweep), "--out", str(out), "--workers", "1", "--quiet"],
            env=ENV,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert second.returncode == 2, second.stderr
        assert f"another sweep (process {first.pid} on " in second.stderr
        assert "Traceback" not in second.stderr
    finally:
        first.send_signal(signal.SIGKILL)
        first.wait()
    # the killed run's lock is stale now: it does not block a resume
    assert lock_path_for(out).exists()
    lock = OutputLock(out)
    lock.acquire()
    assert json.loads(lock_path_for(out).read_text())["pid"] == os.getpid()
    lock.release()


# ----------------------------------------------------------------------------- SIGKILL
def _descendants(pid: int) -> set[int]:
    """Every process below ``pid`` (Linux /proc)."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                ppid = int((entry / "stat").read_text().rsplit(")", 1)[-1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry.name))
    found, todo = set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            if child not in found:
                found.add(child)
                todo.append(child)
    return found


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[-1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_workers_die_with_a_killed_sweep(tmp_path, xr):
    sweep = tmp_path / "slow.toml"
    sweep.write_text(SLOW)
    out = tmp_path / "r.nc"
    chunks = tmp_path / "r.nc.chunks"
    proc = subprocess.Popen(
        [*SWEEP_CMD, str(sweep), "--out", str(out), "--workers", "2", "--quiet"], env=ENV
    )
    try:
        wait_for(lambda: any(chunks.glob("chunk_*.json")), "chunk file", proc=proc)
        workers = _descendants(proc.pid)
        assert len(workers) >= 3  # forkserver, two workers (and the resource tracker)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    end = time.monotonic() + 30.0
    while any(_running(p) for p in workers) and time.monotonic() < end:
        time.sleep(0.1)
    assert not [p for p in workers if _running(p)]


# ----------------------------------------------------------------------------- Dask
@pytest.fixture
def silent_server():
    """A TCP server that accepts connections and never says a word."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    accepted: list[socket.socket] = []

    def serve() -> None:
        while True:
            try:
                accepted.append(server.accept()[0])
            except OSError:
                return

    threading.Thread(target=serve, daemon=True).start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    server.close()
    for conn in accepted:
        conn.close()


def test_silent_server_is_refused_within_the_timeout(silent_server, tmp_path, xr):
    pytest.importorskip("distributed")
    timeout = 2.0
    start = time.monotonic()
    with pytest.raises(SwingSpringError, match="did not answer as a Dask scheduler"):
        run_sweep(
            parse_sweep(FAST),
            tmp_path / "r.nc",
            scheduler=silent_server,
            connect_timeout=timeout,
            progress=False,
        )
    assert time.monotonic() - start < 5 * timeout
    assert not list(tmp_path.iterdir())  # no chunk folder, no lock


@pytest.mark.parametrize("address", ["silent", "tcp://10.255.255.1:8786", "tcp://127.0.0.1:9"])
def test_bad_scheduler_gives_one_line_from_the_cli(address, silent_server, tmp_path):
    pytest.importorskip("distributed")
    sweep = tmp_path / "fast.toml"
    sweep.write_text(FAST)
    address = silent_server if address == "silent" else address
    result = subprocess.run(
        [
            *SWEEP_CMD,
            str(sweep),
            "--out",
            str(tmp_path / "r.nc"),
            "--scheduler",
            address,
            "--connect-timeout",
            "2",
        ],
        env=ENV,
        capture_output=True,
        text=True,
        timeout=120,  # the whole attempt is bounded: this only guards against a hang
    )
    assert result.returncode == 2, result.stderr
    assert "cannot reach the Dask scheduler" in result.stderr and "within 2 s" in result.stderr
    assert "Traceback" not in result.stderr and "Exception ignored" not in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fast.toml"]


@pytest.fixture(scope="module")
def xr():
    return pytest.importorskip("xarray", reason="the sweep extra is not installed")


def test_estimate_of_a_list_sweep_sums_its_points():
    text = (
        '[sweep]\nengines = ["mujoco", "modulation"]\nmode = "list"\n'
        '[base]\nduration_scaling = "inverse-scale"\n'
        "[axes]\nscale = [1.0, 2.0]\nduration = [1000.0, 800.0]\n"
    )
    est = parse_sweep(text, "list.toml").estimate
    simulated = 1000.0 + 800.0 / 2.0
    assert est.points == 2 and est.runs == 4
    assert est.simulated_s == pytest.approx(2 * simulated)
    assert est.steps == pytest.approx(simulated / 0.00125 + simulated / 0.05)


def test_estimate_of_a_grid_factorises_over_its_axes():
    text = (
        '[sweep]\nengines = ["mujoco"]\n'
        '[base]\nduration = 1000.0\nduration_scaling = "inverse-scale"\n'
        "[axes]\nscale = [1.0, 2.0]\ndt = [0.00125, 0.0025]\nJ_over_N = [0.0, 0.01, 0.0152]\n"
    )
    spec = parse_sweep(text, "grid.toml")
    steps = sum(p["duration"] / p["dt"] for p in spec.points)
    assert spec.estimate.points == spec.n_points == 12
    assert spec.estimate.steps == pytest.approx(steps)
    assert spec.estimate.simulated_s == pytest.approx(sum(p["duration"] for p in spec.points))


@pytest.mark.parametrize("address", ["notanaddress", "tcp://localhost:99999", "tcp://host"])
def test_malformed_scheduler_address_is_refused_before_connecting(address, tmp_path, xr):
    pytest.importorskip("distributed")
    with pytest.raises(SwingSpringError, match="is not one") as info:
        run_sweep(parse_sweep(FAST), tmp_path / "r.nc", scheduler=address, progress=False)
    assert info.value.parameter == "scheduler"
    assert not list(tmp_path.iterdir())


def test_lock_of_a_reused_pid_or_garbage_is_stale(tmp_path):
    out = tmp_path / "r.nc"
    path = lock_path_for(out)
    # this pid is alive, but the process that wrote the lock started at another time
    path.write_text(json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "started": "0"}))
    lock = OutputLock(out)
    lock.acquire()
    assert json.loads(path.read_text())["pid"] == os.getpid()
    lock.release()
    path.write_text("[1, 2")  # a torn lock, long ago
    os.utime(path, (0, 0))
    with OutputLock(out):
        assert json.loads(path.read_text())["pid"] == os.getpid()
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_run_through_the_pivot_is_a_failed_point_not_data(tmp_path):
    """The same result check as every engine's: the sweep records the run as failed, says why
    in its status, and keeps no numbers for it."""
    import csv

    from swingspring_mj.cli import main

    f = tmp_path / "pivot.toml"
    f.write_text(
        '[sweep]\nname = "pivot"\nengines = ["mujoco"]\nmode = "list"\n[base]\nduration = 20.0\n'
        "ic = [0.0, 0.0, 0.0, 0.0, 0.0, 20.0]\n[axes]\nscale = [1.0]\n"
    )
    out = tmp_path / "pv.nc"
    # its only run failed, so the sweep failed (exit 1), but the result is written
    assert main(["sweep", str(f), "--out", str(out), "--workers", "1", "--quiet"]) == 1
    (row,) = list(csv.DictReader(open(tmp_path / "pv.csv")))
    assert row["status"].startswith("run failed: the bob passed through the pivot")
    assert row["precession_per_cycle_deg"] == ""


@pytest.mark.parametrize("mode", ["grid", "list"])
def test_estimate_counts_mujocos_default_step_of_each_spring(mode):
    # MuJoCo's default step follows the vertical period (1.25 ms / n on springs faster than the
    # paper's): a 5 cm spring takes 5 times the steps, which the estimate counted at 1.25 ms
    from swingspring_mj.core._params import SpringParams
    from swingspring_mj.core._sampling import default_time_step

    text = (
        f'[sweep]\nengines = ["mujoco"]\nmode = "{mode}"\n'
        "[base]\nduration = 100.0\nsample_dt = 0.02\nscale = 0.04\n"
        "[axes]\nl = [0.05, 0.1, 1.0]\ntuning = [1.0, 1.02, 0.99]\n"
    )
    spec = parse_sweep(text, f"{mode}.toml")
    steps = sum(p["duration"] / default_time_step(SpringParams(**p["params"])) for p in spec.points)
    assert spec.estimate.points == spec.n_points == (9 if mode == "grid" else 3)
    assert spec.estimate.steps == pytest.approx(steps, rel=1e-12)
    # 1.25 ms for every point would be 100 s / 1.25 ms per point
    assert steps > 2 * spec.n_points * 100.0 / 0.00125
