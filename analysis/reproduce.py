"""``swingspring reproduce``: every figure and number of the paper, headless, in one command.

Runs the studies (one module per figure, each with ``compute`` and ``draw``), writes
``figNN_<what>.<fmt>``, ``results.json`` and ``report.md`` into the output folder. Everything is
written into a hidden staging folder beside it (``.<out>.partial-<pid>``) and moved into place
only when the whole set is complete, with interrupts held off during the moves: an interrupted
or failed run leaves the output folder as it was (and removes the folder if the run created
it), so "no output was written" is true. A staging folder left by a killed run (its process
gone) is removed by the next run into the same folder (the clean-up the atomic writer uses for
its ``.part`` files, :func:`swingspring_mj.core._io.remove_stale_temporaries`). A non-empty output
folder is refused without ``force``. A full disk or a read-only file system is one error naming
the path and the cause; a figure that could not be rendered is a warning on stderr.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import re
import shutil
import signal
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from swingspring_mj.core._errors import InputError, SwingSpringError
from swingspring_mj.core._io import chained_os_error, remove_stale_temporaries, write_error

__all__ = ["FIGURE_MODULES", "reproduce"]

FIGURE_MODULES = (
    "fig01_model",
    "fig02_critical_plane",
    "fig03_zplane",
    "fig04_qphase",
    "fig05_tricorn",
    "fig06_threewave_surfaces",
    "fig07_horizontal",
    "fig08_vertical",
    "fig09_envelopes",
    "fig10_azimuth",
)
"""The studies, in the paper's figure order; Figs. 7-10 share one run of the paper's case."""

_SHARED_RUN = {"fig07_horizontal", "fig08_vertical", "fig09_envelopes", "fig10_azimuth"}
FORMATS = ("png", "pdf", "svg")


def _check_out(out: Path, force: bool) -> None:
    if out.exists() and not out.is_dir():
        raise InputError(f"output folder {str(out)!r} is a file; give a folder", parameter="out")
    if out.is_dir() and any(out.iterdir()) and not force:
        raise InputError(
            f"output folder {str(out)!r} is not empty; allow overwriting the files reproduce "
            "writes there (force), or choose another folder",
            parameter="force",
        )
    parent = out.parent if str(out.parent) else Path(".")
    if not out.exists() and not parent.is_dir():
        raise InputError(
            f"cannot create {str(out)!r}: {str(parent)!r} does not exist", parameter="out"
        )
    # the staging folder is made beside the output folder, so its parent must be writable
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(
            f"cannot write {str(out)!r}: the folder {str(parent)!r} is not writable",
            parameter="out",
        )


_STAGE_MARK = ".partial-"


def _stage_name(out: Path, pid: int) -> Path:
    return out.parent / f".{out.name}{_STAGE_MARK}{pid}"


def _remove_stale_stages(out: Path) -> None:
    """Remove staging folders of earlier runs into ``out`` whose process is gone (SIGKILL)."""
    pattern = re.compile(re.escape(f".{out.name}{_STAGE_MARK}") + r"(?P<pid>\d+)")
    remove_stale_temporaries(out.parent, pattern)


@contextlib.contextmanager
def _signals_held():
    """Hold SIGINT and SIGTERM back (delivered on exit) while the output is moved into place."""
    held = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextlib.contextmanager
def staged_output(out: Path):
    """A staging folder for ``out``'s files: moved into ``out`` on success, removed otherwise."""
    _remove_stale_stages(out)
    stage = _stage_name(out, os.getpid())
    shutil.rmtree(stage, ignore_errors=True)
    try:
        stage.mkdir(parents=False)
    except OSError as err:  # read-only file system, no space for a folder entry, ...
        raise write_error(stage, err) from err
    created = False
    moved: list[Path] = []
    target = out
    try:
        yield stage
        # the output folder is created only now, so a failed run never leaves an empty one
        with _signals_held():
            created = not out.exists()
            out.mkdir(exist_ok=True)
            for f in sorted(stage.iterdir()):
                target = out / f.name
                os.replace(f, target)
                moved.append(target)
            stage.rmdir()
    except BaseException as exc:
        shutil.rmtree(stage, ignore_errors=True)
        if isinstance(exc, SwingSpringError) and str(stage) in str(exc) and not moved:
            # a write into the staging folder failed: name the file the user asked for
            raise type(exc)(
                f"{str(exc).replace(str(stage), str(out))}; {str(out)!r} was left as it was",
                parameter=exc.parameter,
            ) from exc
        err = chained_os_error(exc) if isinstance(exc, Exception) else None
        if err is None or isinstance(exc, SwingSpringError):
            raise
        # a move failed: say what is already in place, and remove the folder if we made it
        if created and not moved:
            with contextlib.suppress(OSError):
                out.rmdir()
        error = write_error(target, err)
        if moved:
            error = InputError(
                f"{error}; {len(moved)} of the files are already in {str(out)!r} "
                f"({', '.join(p.name for p in moved)})"
            )
        raise error from exc


def reproduce(
    out: str | os.PathLike,
    *,
    formats: tuple[str, ...] = ("png",),
    quick: bool = False,
    force: bool = False,
    log=print,
) -> dict[str, Any]:
    """Write all figures, ``results.json`` and ``report.md`` into ``out``; returns the results."""
    from swingspring_mj.analysis._headless import configure_headless

    out = Path(out)
    for fmt in formats:
        if fmt not in FORMATS:
            raise InputError(
                f"format {fmt!r} is not one of {', '.join(FORMATS)}", parameter="format"
            )
    _check_out(out, force)
    asked = os.environ.get("MUJOCO_GL", "").strip().lower()
    status = configure_headless()
    log(f"headless: {status.message}")
    if status.available and asked and asked != status.backend:
        warnings.warn(status.message, stacklevel=2)  # the MUJOCO_GL set did not work
    with staged_output(out) as stage:
        results = _reproduce_into(stage, formats=formats, quick=quick, status=status, log=log)
    log(f"moved the files into {out} ({results['timings_s']['total']:.1f} s in all)")
    return results


def _reproduce_into(stage: Path, *, formats, quick: bool, status, log) -> dict[str, Any]:
    """Compute everything and write it into the staging folder ``stage``."""
    from swingspring_mj.analysis._headless import save_figure
    from swingspring_mj.analysis._style import DPI
    from swingspring_mj.core._io import atomic_output, write_json

    total = time.perf_counter()
    out = stage

    import swingspring_mj as ss
    from swingspring_mj.analysis.paper_run import FULL_DURATION_S, QUICK_DURATION_S, run_paper_case

    from . import report as report_mod

    timings: dict[str, float] = {}
    start = time.perf_counter()
    # The convergence runs (MuJoCo at twice the step, ...) are independent of the shared run:
    # MuJoCo's rollout releases the GIL, so they use the second core meanwhile.
    pool = ThreadPoolExecutor(max_workers=1)
    coarse_future = pool.submit(
        report_mod.convergence_runs,
        ss.PAPER_STATE,
        QUICK_DURATION_S if quick else FULL_DURATION_S,
        quick,
    )
    run = run_paper_case(quick)
    timings.update(run.timings_s)
    log(
        f"paper case: {run.duration_s:g} s on mujoco, cubic, modulation "
        f"({time.perf_counter() - start:.1f} s)"
    )

    extra = {}
    for engine in ("exact", "closed-form"):
        t0 = time.perf_counter()
        extra[engine] = ss.simulate(engine, duration=run.duration_s)
        timings[f"run_{engine}"] = time.perf_counter() - t0

    written: list[str] = []
    render_note = ""
    for name in FIGURE_MODULES:
        t0 = time.perf_counter()
        module = importlib.import_module(f"swingspring_mj.analysis.{name}")
        data = (
            module.compute(quick=quick, run=run)
            if name in _SHARED_RUN
            else module.compute(quick=quick)
        )
        note = getattr(data, "note", "") or getattr(data, "message", "")
        if name == "fig01_model" and not getattr(data, "available", True):
            render_note = f"Fig. 1 not rendered: {note}"
            warnings.warn(f"{render_note}; a notice is drawn in its place", stacklevel=2)
        fig = module.draw(data)
        paths = save_figure(fig, out / module.FIGURE_NAME, formats, dpi=DPI)
        written += [p.name for p in paths]
        timings[f"figure_{name}"] = time.perf_counter() - t0
        log(f"  wrote {', '.join(p.name for p in paths)} ({timings[f'figure_{name}']:.1f} s)")

    t0 = time.perf_counter()
    coarse = coarse_future.result()
    pool.shutdown()
    timings["convergence_wait"] = time.perf_counter() - t0
    rep = report_mod.compute(run, extra=extra, coarse=coarse, quick=quick)
    timings.update(rep.results.pop("timings_s"))
    timings["report_total"] = time.perf_counter() - t0
    timings["total"] = time.perf_counter() - total
    rep.results["timings_s"] = timings
    rep.results["figures"] = written
    rep.results["render"] = {"backend": status.backend, "message": status.message}
    write_json(out / "results.json", rep.results, indent=2, allow_nan=False, default=float)
    with atomic_output(out / "report.md", "w") as fh:
        fh.write(report_mod.markdown(rep, written, render_note))
    log(f"  wrote results.json and report.md ({timings['total']:.1f} s in all)")
    return rep.results
