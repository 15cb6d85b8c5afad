"""Study: MuJoCo's integrators on the paper's swinging spring - accuracy, drift and cost.

The paper's state and parameters (point mass, the unchanged model) stepped by each of MuJoCo's
integrators - ``Euler`` (MuJoCo's default: semi-implicit, velocities first), ``implicit``,
``implicitfast`` and ``RK4`` - over time steps from 0.25 to 10 ms. For every run:

* the error of the precession per modulation cycle and of the modulation period against the
  ``exact`` engine (the full nonlinear equations, 6th-order symplectic at a fixed small step),
  both measured by the same conic-fit yardstick on the same samples;
* the energy drift over the run (``max |E - E0| / E0``, the runner's ``energy_max_rel_drift``
  of the full energy of the samples; MuJoCo's own ``data.energy``, which the study read before
  it moved to the runner, agrees to its round-off, 7e-12 of ``E0``);
* the cost per simulated second (CPU s of stepping / simulated s, one thread).

The runs are sweep points with the sweep's ``integrator`` and ``dt`` keys, run and measured by
the sweep's runner, one chunk per run on the sweep's local executor (all cores;
:func:`~swingspring_mj.analysis.study_runs.run_records`), the ``exact`` reference among them.
The cost is a timing, so it is not taken from those runs (several share the cores, and a run's
CPU time there includes its measurement): a separate, small timed pass afterwards runs each
integrator and step in this process, single-threaded, for :data:`TIMING_STEPS` steps
(:func:`~swingspring_mj.core._mujoco_engine.simulate_mujoco`, the stepping and sampling the
runner's runs do), and keeps the best CPU time of :data:`TIMING_REPEATS`.

Run: ``python -m swingspring_mj.analysis.study_integrators [--quick] [--out DIR] [--workers N]``.
It writes ``integrators.png`` and ``integrators.json`` and prints the table and the
recommendation. The full study (1000 s runs) takes ~2.2 minutes on 2 cores, ``--quick`` (400 s,
four steps) ~30 s; of these the timed pass takes ~10 s and ~3 s.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from swingspring_mj.core._params import PAPER_PARAMS
from swingspring_mj.core._state import PAPER_STATE

from ._style import DPI, new_figure, style
from .study_runs import point, run_records, workers_arg

__all__ = [
    "FIGURE_NAME",
    "INTEGRATORS",
    "Row",
    "compute",
    "draw",
    "main",
    "recommend",
    "runs",
    "step_cost",
]

FIGURE_NAME = "integrators.png"
INTEGRATORS = ("Euler", "implicit", "implicitfast", "RK4")
"""MuJoCo's integrators in the order of the table (the sweep's ``integrator`` names)."""
DTS_MS = (0.25, 0.5, 1.0, 2.5, 5.0, 10.0)
QUICK_DTS_MS = (0.5, 1.25, 5.0, 10.0)
DURATION = 1000.0
QUICK_DURATION = 400.0
SAMPLE_DT = 0.05
TIMING_STEPS = 40_000
"""Steps of each timed run (10 s of simulated time at 0.25 ms, 400 s at 10 ms): long enough that
building the model and the per-call overheads vanish against the stepping."""
QUICK_TIMING_STEPS = 20_000
TIMING_REPEATS = 3
"""Timed runs per integrator and step; the best (least CPU) is kept."""


@dataclass(frozen=True)
class Row:
    integrator: str
    dt_ms: float
    step_deg: float
    step_error_deg: float
    period_s: float
    period_error_s: float
    energy_drift: float
    cost_s_per_s: float


def _relative_cost(integrator: str, dt_ms: float) -> float:
    """Rough CPU of a run, for starting the slowest first: RK4's step costs ~4 Euler steps."""
    return (4.0 if integrator == "RK4" else 1.0) / dt_ms


def runs(
    *, quick: bool = False, workers: int | None = None
) -> tuple[dict[tuple[str, float], dict], float, float]:
    """Every integrator at every step, and the exact reference, on the sweep's runner.

    Returns the measured values of each run (the sweep's run variables, NaN where the run or
    its measurement failed) by ``(integrator, dt_ms)``, and the reference's step (deg) and
    modulation period (s).
    """
    duration = QUICK_DURATION if quick else DURATION
    dts = QUICK_DTS_MS if quick else DTS_MS
    combos = sorted(
        ((name, dt) for name in INTEGRATORS for dt in dts),
        key=lambda c: _relative_cost(*c),
        reverse=True,
    )
    tasks = [(["exact"], point(0, PAPER_STATE, PAPER_PARAMS, duration, sample_dt=SAMPLE_DT))]
    tasks += [
        (
            ["mujoco"],
            point(
                i + 1,
                PAPER_STATE,
                PAPER_PARAMS,
                duration,
                sample_dt=SAMPLE_DT,
                dt=dt_ms * 1e-3,
                integrator=name,
            ),
        )
        for i, (name, dt_ms) in enumerate(combos)
    ]
    # the exact run (~1 s) after the two slowest, so that it does not hold up the start
    tasks.insert(min(2, len(tasks) - 1), tasks.pop(0))
    records = run_records(tasks, workers=workers)
    by_index = {recs[0]["point"]: recs[0] for recs in records}
    ref = by_index[0]["values"]
    values = {combo: by_index[i + 1]["values"] for i, combo in enumerate(combos)}
    return values, ref["precession_per_cycle_deg"], ref["modulation_period_s"]


def step_cost(
    integrator: str, dt_ms: float, *, steps: int = TIMING_STEPS, repeats: int = TIMING_REPEATS
) -> float:
    """CPU seconds per simulated second of the paper's run with ``integrator`` at ``dt_ms`` ms:
    ``steps`` steps in this process on one thread, the best of ``repeats`` timings."""
    from swingspring_mj.core._mujoco_engine import simulate_mujoco

    dt = dt_ms * 1e-3
    duration = max(1, round(steps * dt / SAMPLE_DT)) * SAMPLE_DT
    best = math.inf
    for _ in range(repeats):
        t0 = time.process_time()
        simulate_mujoco(
            PAPER_STATE,
            PAPER_PARAMS,
            duration=duration,
            dt=dt,
            sample_dt=SAMPLE_DT,
            integrator=integrator,
            nthread=1,
        )
        best = min(best, time.process_time() - t0)
    return best / duration


def compute(
    *, quick: bool = False, workers: int | None = None, timing: bool = True
) -> tuple[list[Row], float, float]:
    """All runs, then the timed pass (``timing=False``: cost NaN); returns the rows in table
    order and the exact reference (step in degrees, period in s)."""
    values, ref_step, ref_period = runs(quick=quick, workers=workers)
    steps = QUICK_TIMING_STEPS if quick else TIMING_STEPS
    rows = []
    for name in INTEGRATORS:
        for dt_ms in sorted(dt for n, dt in values if n == name):
            v = values[(name, dt_ms)]
            step, period = v["precession_per_cycle_deg"], v["modulation_period_s"]
            ran = math.isfinite(v["energy_max_rel_drift"])  # NaN: the run itself failed
            cost = step_cost(name, dt_ms, steps=steps) if timing and ran else math.nan
            rows.append(
                Row(
                    integrator=name,
                    dt_ms=dt_ms,
                    step_deg=step,
                    step_error_deg=abs(step - ref_step),
                    period_s=period,
                    period_error_s=abs(period - ref_period),
                    energy_drift=v["energy_max_rel_drift"],
                    cost_s_per_s=cost,
                )
            )
    return rows, ref_step, ref_period


def recommend(rows: list[Row], step_tol_deg: float = 0.01, drift_tol: float = 1e-6) -> Row | None:
    """The cheapest run whose step error is below ``step_tol_deg`` and drift below ``drift_tol``."""
    ok = [
        r
        for r in rows
        if r.step_error_deg < step_tol_deg and r.energy_drift < drift_tol and r.cost_s_per_s > 0
    ]
    return min(ok, key=lambda r: r.cost_s_per_s) if ok else None


def table(rows: list[Row], ref_step: float, ref_period: float) -> str:
    lines = [
        f"exact reference: step {ref_step:.5f} deg, modulation period {ref_period:.4f} s",
        f"{'integrator':<13}{'dt ms':>7}{'step deg':>11}{'|d step|':>11}{'period s':>10}"
        f"{'|d period|':>12}{'drift':>10}{'cost s/s':>10}",
    ]
    for r in rows:
        lines.append(
            f"{r.integrator:<13}{r.dt_ms:>7g}{r.step_deg:>11.5f}{r.step_error_deg:>11.2e}"
            f"{r.period_s:>10.4f}{r.period_error_s:>12.2e}{r.energy_drift:>10.2e}"
            f"{r.cost_s_per_s:>10.2e}"
        )
    return "\n".join(lines)


def draw(rows: list[Row], fig: Figure | None = None) -> Figure:
    with style():
        fig = new_figure(12.0, 3.8, fig)
        axes = fig.subplots(1, 4)
        quantities = (
            ("step_error_deg", "|precession error| per cycle (deg)"),
            ("period_error_s", "|modulation period error| (s)"),
            ("energy_drift", "max |E - E0| / E0"),
            ("cost_s_per_s", "CPU s per simulated s"),
        )
        looks = {"Euler": "o-", "implicit": "s-", "implicitfast": "x--", "RK4": "d-"}
        for ax, (attr, label) in zip(axes, quantities, strict=True):
            for name in INTEGRATORS:
                sel = [r for r in rows if r.integrator == name]
                dt = np.array([r.dt_ms for r in sel])
                y = np.array([getattr(r, attr) for r in sel])
                y = np.where(y > 0, y, np.nan)
                ax.loglog(dt, y, looks[name], label=name, ms=4)
            ax.set_xlabel("time step (ms)")
            ax.set_title(label, fontsize=9.5)
        axes[0].legend(title="implicitfast = Euler here", title_fontsize=8)
        fig.suptitle("MuJoCo's integrators on the paper's swinging spring")
    return fig


def main(argv: list[str] | None = None) -> int:
    from swingspring_mj.analysis._headless import save_figure
    from swingspring_mj.core._io import write_json

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="400 s runs, four time steps")
    parser.add_argument("--out", type=Path, default=Path("docs"), help="figure folder")
    parser.add_argument(
        "--workers", type=workers_arg, default=None, help="processes (default: all cores)"
    )
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    rows, ref_step, ref_period = compute(quick=args.quick, workers=args.workers)
    print(table(rows, ref_step, ref_period))
    args.out.mkdir(parents=True, exist_ok=True)
    write_json(args.out / "integrators.json", rows_as_dicts(rows), indent=1)
    best = recommend(rows)
    if best is not None:
        print(
            f"recommendation (cheapest with |d step| < 0.01 deg and drift < 1e-6): "
            f"{best.integrator} at dt = {best.dt_ms:g} ms ({best.cost_s_per_s:.2e} s/s)"
        )
    (path,) = save_figure(draw(rows), args.out / Path(FIGURE_NAME).stem, dpi=DPI)
    print(f"wrote {path} in {time.perf_counter() - t0:.1f} s")
    return 0


def rows_as_dicts(rows: list[Row]) -> list[dict]:
    return [asdict(r) for r in rows]


if __name__ == "__main__":
    raise SystemExit(main())
