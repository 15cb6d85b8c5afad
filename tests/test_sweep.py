"""Sweeps: validation before any run, deterministic results on every executor, resumable chunks.

Every sweep here is tiny: a few points of the averaged or cubic engines (milliseconds each) and
a few short MuJoCo runs at large amplitude, where the modulation period is short (~167 s /
scale) so that ~2.7 cycles take 450 s / scale of simulated time (50-75 s, ~1 s of stepping).
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import default_sigint
from reference import FIRST_ORDER_STEP_DEG

from swingspring_mj import PAPER_PARAMS, PAPER_STATE, SwingSpringError, cli
from swingspring_mj.analysis.sweep import load_sweep, parse_sweep, run_sweep
from swingspring_mj.core._envelopes import envelopes_from_state, invariants


@pytest.fixture(scope="module")
def xr():
    """xarray: the tests that run sweeps need the sweep extra (validation tests do not)."""
    return pytest.importorskip("xarray", reason="the sweep extra is not installed")


# the CLI's sweep command, as a subprocess
SWEEP_CMD = [sys.executable, "-m", "swingspring_mj", "sweep"]

# averaged and cubic engines only: milliseconds per run
FAST = """
[sweep]
name = "fast"
engines = ["modulation", "cubic"]
mode = "list"
chunk_size = 2

[base]
duration = 600.0

[axes]
scale = [0.9, 1.0, 1.1]
J_over_N = [0.01, 0.0152, 0.02]
"""

# four chunks of one point, each with a short MuJoCo run
WITH_MUJOCO = """
[sweep]
name = "resume"
engines = ["mujoco", "modulation", "cubic"]
chunk_size = 1

[base]
duration = 450.0                     # s at scale 1: ~2.7 modulation cycles at every scale
duration_scaling = "inverse-scale"

[axes]
scale = [6.0, 7.0, 8.0, 9.0]
"""


def values(path: Path):
    """The result without its attributes (which carry no numbers that could differ)."""
    import xarray

    return xarray.load_dataset(path).drop_attrs()


def assert_same(a: Path, b: Path) -> None:
    da, db = values(a), values(b)
    assert da.identical(db), (da, db)
    assert a.with_suffix(".csv").read_text() == b.with_suffix(".csv").read_text()


# ----------------------------------------------------------------------------- validation
BAD_FILES = [
    # (text, line, words the message must contain)
    (
        '[sweep]\nengines = ["modulation"]\n\n[base]\nmass = 2.0\n',
        5,
        ["[base] mass", "unknown key"],
    ),
    ('[sweep]\nengines = ["modulation"]\n[axes]\nscale = []\n', 4, ["[axes] scale", "empty"]),
    (
        '[sweep]\nengines = ["modulation"]\n[axes]\n\nscale = { start = 1, stop = 2, num = 0 }\n',
        5,
        ["scale.num", "empty range"],
    ),
    (
        '[sweep]\nengines = ["modulation"]\n[base]\nduration = "long"\n',
        4,
        ["[base] duration", "str", "number"],
    ),
    ('[sweep]\nengines = ["modulation", "rk4"]\n', 2, ["[sweep] engines", "'rk4'", "mujoco"]),
    (
        '[sweep]\nengines = ["modulation"]\n[base]\nk = 40.0\n[axes]\ntuning = [1.0, 1.01]\n',
        6,
        ["[axes] tuning", "'k' and 'tuning'"],
    ),
    # a spring too soft to hold the bob (l0 <= 0): SpringParams refuses it, at that point
    (
        '[sweep]\nengines = ["modulation"]\n[axes]\nk = [39.5, 9.0, 20.0]\n',
        4,
        ["[axes] k", "unstretched length", "k = 9"],
    ),
    # the bob above the pivot: InitialState.check_for refuses the scaled state
    (
        '[sweep]\nengines = ["modulation"]\n[axes]\nscale = [1.0, 100.0]\n',
        4,
        ["[axes] scale", "above the pivot", "scale = 100"],
    ),
    (
        '[sweep]\nengines = ["mujoco"]\n[base]\nsample_dt = 0.051\n',
        4,
        ["[base] sample_dt", "not a multiple", "a sample interval of 0.05 s"],
    ),
    (
        '[sweep]\nengines = ["modulation"]\nmode = "list"\n[axes]\nscale = [1, 2]\nm = [1, 2, 3]\n',
        6,
        ["[axes] m", "equal lengths"],
    ),
    ('[sweep]\nengines = ["modulation"]\n[axes]\nJ_over_N = [0.01, 0.04]\n', 4, ["out of reach"]),
    # the library names the quantity (parameter=); the sweep reports it at the file's key
    (
        '[sweep]\nengines = ["modulation"]\n[base]\nscale = 2.0\nJ_over_N = 0.04\n',
        5,
        ["[base] J_over_N", "out of reach"],
    ),
    (
        '[sweep]\nengines = ["modulation"]\n[base]\nm = 2.0\n[axes]\ntuning = [1.0, 0.45]\n',
        6,
        ["[axes] tuning", "unstretched length", "tuning = 0.45"],
    ),
    ('[sweep]\nengines = ["modulation"]\n[axes]\nscale = [1.0, 1.0]\n', 4, ["appears twice"]),
    # a reversed range is refused like an empty one (sweeps/README.md)
    (
        '[sweep]\nengines = ["modulation"]\n[axes]\nscale = { start = 2, stop = 1, num = 3 }\n',
        4,
        ["[axes] scale", "stop 1 < start 2"],
    ),
    ('[sweep]\nengines = ["modulation"]\n[axis]\nscale = [1.0]\n', 3, ["unknown table"]),
    ('[sweep]\nengines = ["modulation"\n', None, ["not a valid TOML", "Unclosed array"]),
]


@pytest.mark.parametrize(("text", "line", "words"), BAD_FILES)
def test_bad_sweep_file_refused_naming_the_line(text, line, words):
    with pytest.raises(SwingSpringError) as info:
        parse_sweep(text, "bad.toml")
    message = str(info.value)
    assert message.startswith("bad.toml: ")
    if line is not None:
        assert f"line {line}:" in message, message
    for word in words:
        assert word in message, message
    # the sweep file's keys, never the command line's options
    assert " --" not in message, message


def test_bad_file_refused_before_any_run(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(FAST + "\n[base]\nsample_dt = -1\n")  # a second [base]: invalid TOML
    out = tmp_path / "r.nc"
    assert cli.main(["sweep", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "not a valid TOML" in err and "Traceback" not in err
    bad.write_text(FAST.replace("duration = 600.0", "duration = 600.0\nsample_dt = 2.0"))
    assert cli.main(["sweep", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "line 10" in err and "fifth of the pendular period" in err
    assert not list(tmp_path.glob("r.*"))  # no result, no chunk folder


def test_check_prints_the_plan(tmp_path, capsys):
    f = tmp_path / "fast.toml"
    f.write_text(FAST)
    assert cli.main(["sweep", str(f), "--check"]) == 0
    out = capsys.readouterr().out
    assert "valid" in out and "3 points" in out and "6 in 2 chunks" in out


def test_example_sweep_files_are_valid():
    root = Path(__file__).resolve().parent.parent / "sweeps"
    amplitude = load_sweep(root / "amplitude.toml")
    scales = amplitude.axes["scale"]
    assert scales[0] == 0.1 and scales[-1] == 10.0 and len(scales) >= 9
    # every point covers >= 2.5 closed-form modulation cycles: no warning
    assert amplitude.warnings == ()
    for p in amplitude.points:
        assert p["duration"] >= 2.5 * p["theory"]["modulation_period_s"]
    tuning = load_sweep(root / "tuning.toml")
    assert tuning.axes["tuning"][0] == 0.98 and tuning.axes["tuning"][-1] == 1.02
    assert set(tuning.engines) == {"mujoco", "modulation"}
    am = load_sweep(root / "angular_momentum.toml")
    assert len(am.axes["J_over_N"]) >= 5


def test_J_over_N_keeps_N_and_reproduces_the_paper_state():
    spec = parse_sweep(
        '[sweep]\nengines = ["modulation"]\n[axes]\nJ_over_N = [0.0, 0.00152, 0.015199999, 0.03]\n'
    )
    env = envelopes_from_state(PAPER_STATE.pos, PAPER_STATE.vel, PAPER_PARAMS.omega_R)
    n0 = float(invariants(env).N)
    for p, target in zip(spec.points, spec.axes["J_over_N"], strict=True):
        inv = p["invariants"]
        assert inv["N"] == pytest.approx(n0, rel=1e-12)
        assert inv["J"] / inv["N"] == pytest.approx(target, rel=1e-9, abs=1e-15)
        assert p["ic"][2] == PAPER_STATE.pos[2]  # the vertical state is kept
    # at the paper's own J/N the construction returns the paper's state
    j_over_n = float(invariants(env).J) / n0
    spec = parse_sweep(f'[sweep]\nengines = ["modulation"]\n[base]\nJ_over_N = {j_over_n!r}\n')
    np.testing.assert_allclose(spec.points[0]["ic"], PAPER_STATE.as_array(), atol=1e-15)


def test_spec_hash_ignores_names_but_not_values():
    a = parse_sweep(FAST)
    b = parse_sweep(FAST.replace('name = "fast"', 'name = "other"\ndescription = "x"'))
    c = parse_sweep(FAST.replace("duration = 600.0", "duration = 601.0"))
    assert a.spec_hash == b.spec_hash != c.spec_hash
    assert a.with_chunk_size(3).spec_hash != a.spec_hash


# ----------------------------------------------------------------------------- results
@pytest.fixture(scope="module")
def fast_result(tmp_path_factory, xr):
    d = tmp_path_factory.mktemp("fast")
    spec = parse_sweep(FAST, "fast.toml")
    run_sweep(spec, d / "inline.nc", workers=1, progress=False)
    return spec, d


def test_result_file_describes_itself(fast_result, xr):
    spec, d = fast_result
    ds = xr.load_dataset(d / "inline.nc")
    assert ds.sizes["engine"] == 2 and ds.sizes["point"] == 3
    assert list(ds.engine.values) == ["modulation", "cubic"]
    np.testing.assert_array_equal(ds.scale.values, [0.9, 1.0, 1.1])
    assert (ds.status == "ok").all()
    assert ds.precession_per_cycle_deg.attrs["units"] == "degree"
    assert ds.attrs["sweep_spec_sha256"] == spec.spec_hash
    # the paper's point: the averaged equations' Theta (table of _precession.py)
    mid = ds.sel(point=1)
    assert float(mid.precession_per_cycle_deg.sel(engine="modulation")) == pytest.approx(
        FIRST_ORDER_STEP_DEG, abs=1e-3
    )
    assert float(mid.theory_precession_per_cycle_deg) == pytest.approx(
        FIRST_ORDER_STEP_DEG, abs=1e-3
    )
    # J and N of the averaged equations are conserved to ~1e-12
    assert np.all(np.abs(ds.N_ratio.sel(engine="modulation") - 1) < 1e-9)
    assert np.all(np.isnan(ds.N_ratio.sel(engine="cubic")))  # no envelopes
    assert np.all(ds.cycles >= 2)
    # no mujoco in the sweep: no errors against it
    assert np.all(np.isnan(ds.max_position_error_m))
    rows = (d / "inline.csv").read_text().splitlines()
    assert len(rows) == 1 + 6 and rows[0].startswith("engine,point,scale,J_over_N,m,")
    assert not (d / "inline.nc.chunks").exists()  # removed once the result is written


def _nc_layout(data: bytes) -> list:
    """Everything a NetCDF file holds, in its order: dimensions, attributes (with their types),
    variables (dimensions, type, attributes, storage) and every value, NaN included."""
    import netCDF4

    nc = netCDF4.Dataset("layout", memory=data)
    out: list = [nc.data_model, [(k, len(v), v.isunlimited()) for k, v in nc.dimensions.items()]]
    out.append([(k, type(nc.getncattr(k)).__name__, repr(nc.getncattr(k))) for k in nc.ncattrs()])
    for name, v in nc.variables.items():
        v.set_auto_maskandscale(False)
        arr = np.asarray(v[...], dtype=object if v.dtype is str else None)
        data_repr = [repr(x) for x in arr.ravel()] if v.dtype is str else arr.tobytes()
        attrs = [(k, repr(v.getncattr(k))) for k in v.ncattrs()]
        out.append((name, v.dimensions, str(v.dtype), attrs, v.chunking(), v.filters(), data_repr))
    nc.close()
    return out


@pytest.mark.parametrize("text", [FAST, WITH_MUJOCO], ids=["list", "grid"])
def test_result_is_laid_out_as_xarray_writes_it(text, xr):
    pytest.importorskip("netCDF4")
    from swingspring_mj.analysis.sweep.chunk import nan_values
    from swingspring_mj.analysis.sweep.results import dataset, netcdf_bytes

    spec = parse_sweep(text, "t.toml")
    records = []
    for p in spec.points:
        for i, engine in enumerate(spec.engines):
            values = nan_values()  # NaN and -1 where not measured; numbers at the odd points
            if p["index"] % 2:
                values.update(cycles=3 + i, precession_per_cycle_deg=math.pi * p["index"])
            status = "ok" if p["index"] % 2 else "measurement failed: too short (é)"
            records.append(
                {"point": p["index"], "engine": engine, "status": status, "warning": "ü" * i}
                | {"values": values}
            )
    # the sweep writes with netCDF4 directly (no xarray import): what xarray would write
    direct = netcdf_bytes(spec, records, "netcdf4")
    assert _nc_layout(direct) == _nc_layout(bytes(dataset(spec, records).to_netcdf()))
    assert xr.load_dataset(direct).identical(dataset(spec, records))


def test_same_inputs_same_numbers_on_every_local_executor(fast_result, tmp_path):
    spec, d = fast_result
    run_sweep(spec, tmp_path / "again.nc", workers=1, progress=False)
    assert_same(d / "inline.nc", tmp_path / "again.nc")
    run_sweep(spec, tmp_path / "pool.nc", workers=2, progress=False)
    assert_same(d / "inline.nc", tmp_path / "pool.nc")


def test_dask_cluster_gives_the_same_numbers(tmp_path, xr):
    distributed = pytest.importorskip("distributed")
    spec = parse_sweep(WITH_MUJOCO.replace("[6.0, 7.0, 8.0, 9.0]", "[8.0, 9.0]"), "dask.toml")
    run_sweep(spec, tmp_path / "local.nc", workers=1, progress=False)
    # one worker thread: the engines' warnings are captured per task, which is not thread-safe
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        outcome = run_sweep(
            spec, tmp_path / "dask.nc", scheduler=cluster.scheduler_address, progress=False
        )
    assert "Dask" in outcome.executor and outcome.chunks_computed == (0, 1)
    assert_same(tmp_path / "local.nc", tmp_path / "dask.nc")
    ds = values(tmp_path / "dask.nc")
    assert (ds.status == "ok").all()
    # errors against mujoco: zero for itself, finite for the approximations
    assert float(ds.max_position_error_m.sel(engine="mujoco").max()) == 0.0
    assert np.all(ds.max_azimuth_error_deg.sel(engine="cubic") > 0)
    # large amplitude: the averaged theory warns, the warning is kept with the run
    assert np.all(ds.warning.sel(engine="modulation").str.contains("small-amplitude|sqrt\\(N\\)"))


def test_unreachable_scheduler_fails_within_seconds(tmp_path, xr):
    pytest.importorskip("distributed")
    spec = parse_sweep(FAST)
    start = time.monotonic()
    with pytest.raises(SwingSpringError, match="cannot reach the Dask scheduler"):
        run_sweep(
            spec,
            tmp_path / "r.nc",
            scheduler="tcp://127.0.0.1:9",
            connect_timeout=1.0,
            progress=False,
        )
    assert time.monotonic() - start < 10.0
    assert not list(tmp_path.iterdir())


def test_failed_runs_are_recorded_and_the_sweep_goes_on(tmp_path, xr):
    text = """
    [sweep]
    engines = ["modulation", "closed-form"]
    mode = "list"
    chunk_size = 1
    [axes]
    tuning = [1.0, 1.01, 1.0]
    duration = [450.0, 450.0, 100.0]
    """
    spec = parse_sweep(text)
    assert spec.warnings and "fewer than 2.5 modulation cycles" in spec.warnings[0]
    outcome = run_sweep(spec, tmp_path / "r.nc", workers=1, progress=False)
    assert outcome.runs == 6 and outcome.runs_ok == 3
    ds = xr.load_dataset(tmp_path / "r.nc")
    status = ds.status
    assert status.sel(engine="modulation", point=0) == "ok"
    assert status.sel(engine="closed-form", point=0) == "ok"
    # detuned: the closed form does not exist there
    assert str(status.sel(engine="closed-form", point=1).values).startswith("run failed:")
    assert "tuning ratio" in str(status.sel(engine="closed-form", point=1).values)
    assert math.isnan(float(ds.precession_per_cycle_deg.sel(engine="closed-form", point=1)))
    assert status.sel(engine="modulation", point=1) == "ok"
    # too short to measure: the reason says how long to run; conservation is still there
    short = str(status.sel(engine="modulation", point=2).values)
    assert short.startswith("measurement failed:") and "run for at least" in short
    assert int(ds.cycles.sel(engine="modulation", point=2)) == -1
    assert float(ds.N_ratio.sel(engine="modulation", point=2)) == pytest.approx(1, abs=1e-9)


def test_missing_extra_is_named(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "xarray", None)  # import xarray now raises ImportError
    f = tmp_path / "fast.toml"
    f.write_text(FAST)
    assert cli.main(["sweep", str(f), "--out", str(tmp_path / "r.nc")]) == 2
    err = capsys.readouterr().err
    assert "xarray" in err and "pip install 'swingspring-mj[sweep]'" in err
    assert not list(tmp_path.glob("r.*"))


def test_existing_output_needs_force(fast_result, capsys):
    _, d = fast_result
    f = d / "fast.toml"
    f.write_text(FAST)
    assert cli.main(["sweep", str(f), "--out", str(d / "inline.nc")]) == 2
    assert "--force" in capsys.readouterr().err


# ----------------------------------------------------------------------------- resuming
def _start(args: list[str], cwd: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [*SWEEP_CMD, *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group: the workers go with it
        preexec_fn=default_sigint,
    )


def _interrupt_after_new_chunk(proc: subprocess.Popen, chunks: Path, before: int, sig) -> None:
    """Send ``sig`` once more than ``before`` chunk files exist; wait for the exit.

    The chunk file is the definite point (the sweep writes it long after its hooks are
    installed, with chunks still to run); the deadline only guards against a hang.
    """
    deadline = time.monotonic() + 600.0
    while len(list(chunks.glob("chunk_*.json"))) <= before:
        assert proc.poll() is None, f"the sweep exited ({proc.returncode}) before a new chunk"
        assert time.monotonic() < deadline, "no new chunk file in 600 s"
        time.sleep(0.02)  # a poll for the file, not a wait for the run
    assert proc.poll() is None, "the sweep finished before it could be interrupted"
    if sig == signal.SIGKILL:
        os.killpg(proc.pid, sig)
    else:
        proc.send_signal(sig)
    proc.wait(timeout=60)


def test_interrupted_sweep_resumes_and_matches_an_uninterrupted_one(tmp_path, capsys, xr):
    sweep = tmp_path / "resume.toml"
    sweep.write_text(WITH_MUJOCO)
    spec = load_sweep(sweep)
    run_sweep(spec, tmp_path / "whole.nc", workers=1, progress=False)
    out = tmp_path / "resumed.nc"
    chunks = tmp_path / "resumed.nc.chunks"
    args = [str(sweep), "--out", str(out), "--keep-chunks"]

    # 1. Ctrl-C after the first chunk (pool of two workers): exit 130, the chunks stay
    proc = _start([*args, "--workers", "2"], tmp_path)
    _interrupt_after_new_chunk(proc, chunks, 0, signal.SIGINT)
    err = proc.stderr.read()
    assert proc.returncode == 130, err
    assert "rerun the same command to resume" in err and "Traceback" not in err
    saved = sorted(chunks.glob("chunk_*.json"))
    assert 1 <= len(saved) < 4 and not out.exists()

    # 2. killed outright after one more chunk (one worker: chunks in order)
    proc = _start([*args, "--workers", "1"], tmp_path)
    _interrupt_after_new_chunk(proc, chunks, len(saved), signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
    saved = sorted(chunks.glob("chunk_*.json"))
    assert 2 <= len(saved) < 4 and not out.exists()
    stamps = {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in saved}

    # 3. a changed sweep file is refused, not mixed
    sweep.write_text(WITH_MUJOCO.replace("450.0", "460.0"))
    assert cli.main(["sweep", *args]) == 2
    err = capsys.readouterr().err
    assert "different sweep" in err and "--restart" in err

    # 4. the same file again: only the missing chunks are computed
    sweep.write_text(WITH_MUJOCO)
    assert cli.main(["sweep", *args]) == 0
    stdout = capsys.readouterr().out
    missing = 4 - len(saved)
    assert f"resuming: {len(saved)} saved; computing {missing} chunks" in stdout
    assert f"computed {missing} of 4 chunks" in stdout
    for p in saved:
        assert (p.stat().st_mtime_ns, p.read_bytes()) == stamps[p.name]  # not recomputed
    assert_same(tmp_path / "whole.nc", out)
    assert "sweep: 12/12 runs done" in stdout  # log lines: stdout is not a terminal

    # 5. --restart discards the chunks and recomputes everything, to the same numbers
    assert cli.main(["sweep", *args, "--restart", "--force", "--workers", "1"]) == 0
    assert "computed 4 of 4 chunks" in capsys.readouterr().out
    assert_same(tmp_path / "whole.nc", out)
