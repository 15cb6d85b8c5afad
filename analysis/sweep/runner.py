"""Running a sweep: the missing chunks on an executor, saved as they finish, then the result.

A rerun of the same sweep computes only the chunks that are not saved yet; an interrupted one
(Ctrl-C, SIGTERM) stops its workers at once and keeps every finished chunk.
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from swingspring_mj.analysis._progress import ProgressLine
from swingspring_mj.analysis.sweep.executors import (
    DaskExecutor,
    Executor,
    import_extra,
    local_executor,
)
from swingspring_mj.analysis.sweep.lock import OutputLock
from swingspring_mj.analysis.sweep.results import (
    csv_path_for,
    csv_text,
    netcdf_bytes,
    netcdf_engine,
)
from swingspring_mj.analysis.sweep.spec import SweepSpec
from swingspring_mj.analysis.sweep.store import ChunkStore
from swingspring_mj.core._errors import InputError
from swingspring_mj.core._io import atomic_output, check_output_path, software_versions

__all__ = ["SweepOutcome", "run_sweep"]


@dataclass(frozen=True)
class SweepOutcome:
    """What :func:`run_sweep` did: the files, the run counts, the chunks computed now."""

    netcdf: Path
    csv: Path
    runs: int
    runs_ok: int
    chunks_total: int
    chunks_computed: tuple[int, ...]
    wall_s: float
    executor: str


def run_sweep(
    spec: SweepSpec,
    out: str | os.PathLike,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    connect_timeout: float = 5.0,
    force: bool = False,
    restart: bool = False,
    keep_chunks: bool = False,
    progress: bool = True,
    stream=None,
) -> SweepOutcome:
    """Run (or resume) a validated sweep and write ``out`` (.nc) and its CSV table.

    Parameters
    ----------
    spec : SweepSpec
        From :func:`load_sweep`.
    out : path
        The NetCDF file; the CSV table goes beside it (same name, ``.csv``) and the finished
        chunks into ``<out>.chunks/`` until the result is assembled.
    workers : int, optional
        Local worker processes (default: all cores); 1 runs in this process. Ignored with
        ``scheduler``.
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://host:8786``) to run the chunks on.
    connect_timeout : float
        Seconds to wait for the scheduler.
    force : bool
        Replace existing output files.
    restart : bool
        Discard saved chunks instead of resuming from them.
    keep_chunks : bool
        Keep ``<out>.chunks/`` after the result is written (default: remove it).
    progress : bool
        Show a progress bar on a terminal, or log lines otherwise.

    Raises
    ------
    SwingSpringError
        Before any run: a missing optional dependency, an existing output without ``force``,
        saved chunks of a different sweep, an unreachable scheduler, another sweep writing
        the same output (its lock ``<out>.lock`` is live; a stale one is taken over).
    """
    stream = stream or sys.stdout
    start = time.monotonic()
    _check_extra()
    nc_engine = netcdf_engine()
    out = check_output_path(out, force=force, extensions=(".nc",))
    csv_out = check_output_path(csv_path_for(out), force=force, extensions=(".csv",))
    _check_options(workers, connect_timeout)

    # one sweep per output at a time: a second one would trip over the first one's chunks
    with OutputLock(out):
        store = ChunkStore(out, spec)
        # connect first: an unreachable cluster leaves no chunk folder behind
        executor: Executor | None = (
            DaskExecutor(scheduler, connect_timeout) if scheduler is not None else None
        )
        try:
            done = store.open(restart=restart)
            missing = [k for k in range(spec.n_chunks) if k not in done]
            if executor is None:
                executor = local_executor(len(missing), workers)
        except BaseException:
            if executor is not None:
                executor.close()
            raise
        computed = _compute(spec, store, executor, done, missing, progress, stream)

        records = _saved_records(spec, store)
        _write_result(spec, records, out, csv_out, force=force, nc_engine=nc_engine)
        if not keep_chunks:
            store.remove()
    return SweepOutcome(
        netcdf=out,
        csv=csv_out,
        runs=len(records),
        runs_ok=int(sum(r["status"] == "ok" for r in records)),
        chunks_total=spec.n_chunks,
        chunks_computed=tuple(sorted(computed)),
        wall_s=time.monotonic() - start,
        executor=executor.description,
    )


def _check_extra() -> None:
    """The sweep extra is installed (its readers need xarray), without importing xarray here:
    the result is written by netCDF4 itself (:func:`netcdf_bytes`), and importing xarray (with
    the pandas, dask and distributed modules it loads) would cost the sweep ~1.5 s of CPU."""
    import importlib.util

    try:
        found = importlib.util.find_spec("xarray") is not None
    except ValueError:  # a module entry of None (blocked): not importable
        found = False
    if not found:
        import_extra("xarray")  # the error that names the extra


def _check_options(workers: int | None, connect_timeout: float) -> None:
    if workers is not None and (isinstance(workers, bool) or workers < 1):
        raise InputError(f"workers = {workers!r}: give a whole number >= 1", parameter="workers")
    if not math.isfinite(connect_timeout) or connect_timeout <= 0:
        raise InputError(
            f"connect timeout {connect_timeout!r} s must be positive",
            parameter="connect_timeout",
        )


def _compute(
    spec: SweepSpec,
    store: ChunkStore,
    executor: Executor,
    done: set[int],
    missing: list[int],
    progress: bool,
    stream,
) -> list[int]:
    """Run the ``missing`` chunks on ``executor``, saving each as it finishes; their numbers.

    Closes ``executor``: when every chunk is done, or at once on any exception (Ctrl-C
    included), which stops the workers; the saved chunks stay.
    """
    n_runs = spec.n_points * len(spec.engines)
    if progress:
        resumed = f", resuming: {len(done)} saved" if done else ""
        print(
            f"sweep {spec.name!r}: {spec.n_points} points x {len(spec.engines)} engines = "
            f"{n_runs} runs in {spec.n_chunks} chunks{resumed}; computing {len(missing)} "
            f"chunks ({executor.description})",
            file=stream,
            flush=True,
        )
    done_runs = sum(len(spec.chunk_points(k)) for k in done) * len(spec.engines)
    bar = ProgressLine(
        n_runs,
        "sweep",
        unit="run",
        initial=done_runs,
        enabled=progress,
        stream=stream,
        log_every_s=10.0,
        count_failures=True,
    )
    payloads = [
        {"chunk": k, "engines": list(spec.engines), "points": spec.chunk_points(k)} for k in missing
    ]
    computed: list[int] = []
    try:
        here = software_versions()
        for result in executor.run(payloads):
            _check_versions(result, here)
            store.save(result)
            computed.append(result["chunk"])
            failed = sum(r["status"] != "ok" for r in result["records"])
            bar.update(len(result["records"]), failed=failed)
    except BaseException as exc:
        # stop the workers now rather than waiting for their chunks
        executor.close(interrupted=True)
        bar.close()
        if isinstance(exc, KeyboardInterrupt):
            saved = len(done) + len(computed)
            print(
                f"swingspring: sweep interrupted: {saved} of {spec.n_chunks} chunks are saved "
                f"in {store.dir}; rerun the same command to resume",
                file=sys.stderr,
            )
        raise
    bar.close()
    executor.close()
    return computed


def _check_versions(result: dict[str, Any], here: dict[str, str]) -> None:
    if result.get("versions") != here:
        # a cluster worker with other software would mix results: refuse
        raise InputError(
            f"chunk {result['chunk']} was computed with {result.get('versions')}, "
            f"but this client has {here}; install the same versions of "
            "swingspring-mj and mujoco on every worker"
        )


def _saved_records(spec: SweepSpec, store: ChunkStore) -> list[dict[str, Any]]:
    records = []
    for k in range(spec.n_chunks):
        data = store.load(k)
        if data is None:
            raise InputError(
                f"chunk {k} is missing or damaged in {str(store.dir)!r}; rerun to recompute it"
            )
        records.extend(data["records"])
    return records


def _write_result(spec, records, out: Path, csv_out: Path, *, force: bool, nc_engine: str):
    """Both files serialised in memory first, so a failure leaves neither behind."""
    nc_bytes = netcdf_bytes(spec, records, nc_engine)
    table = csv_text(spec, records)
    # check again: another process may have created the files meanwhile
    check_output_path(out, force=force, extensions=(".nc",))
    check_output_path(csv_out, force=force, extensions=(".csv",))
    with atomic_output(out, "wb") as fh:
        fh.write(nc_bytes)
    with atomic_output(csv_out, "w") as fh:
        fh.write(table)
