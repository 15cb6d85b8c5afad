"""Study: how much spring mass can a builder ignore? Precession and period against ``M/m``.

The paper's spring (``k = 4 pi^2 N/m``, unstretched length ``L0 = 0.75 m``, ``g = pi^2``) made
real by a coil of mass ``M`` (segmented, :class:`SpringOptions`), started from the paper's state
(bob position and velocity). Two ways of choosing the bob for each mass ratio ``M/m``:

* **re-tuned**: the bob mass from :func:`~swingspring_mj.core._tune.tune` for that coil (a
  fixed point, so that ``M/m`` is the ratio on the axis): the linearised model is exactly at
  ``f_Z = 2 f_R``;
* **point-mass tuning**: the paper's bob ``m = k L0 / (3 g) = 1 kg`` with ``M = ratio * m``:
  the coil's mass detunes it (the tuning ratio of that model is printed).

Each run is the MuJoCo rollout of the segmented spring (RK4; 8 segments from ``M/m = 0.05``, 4
or 2 for lighter coils; dt = 2 ms unless the coil's fastest mode needs less), measured by the
same conic-fit precession as every other study; the point mass's values are the reference. A
step that cannot be measured (the modulation too shallow: detuning of ~1 % already does that)
is NaN. The runs are sweep points with the real-spring keys (``spring_mass``, ``segments``) and
their own ``dt``, run and measured by the sweep's runner, one chunk per run on the sweep's local
executor (all cores; :func:`~swingspring_mj.analysis.study_runs.run_records`): every run has
its own bob and coil, so no two share a MuJoCo batch.

Run: ``python -m swingspring_mj.analysis.study_spring_mass [--quick] [--out DIR] [--workers N]``;
writes ``spring_mass.png`` and ``spring_mass.json`` and prints the table.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._spring_options import SpringOptions, equilibrium_length
from swingspring_mj.core._state import PAPER_STATE
from swingspring_mj.core._tune import small_oscillations, tune

from ._style import DPI, new_figure, style
from .study_runs import point, run_records, workers_arg

__all__ = ["FIGURE_NAME", "Row", "compute", "draw", "main"]

FIGURE_NAME = "spring_mass.png"
K = 4.0 * math.pi**2
L0 = 0.75
G = math.pi**2
RATIOS = (0.0, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5)
QUICK_RATIOS = (0.0, 0.005, 0.1)
SEGMENTS, QUICK_SEGMENTS = 8, 4
DURATION, QUICK_DURATION = 560.0, 400.0
DTS = (0.002, 0.00125, 0.001, 0.0005)
"""Time steps tried, largest first: the largest with omega_max dt <= 1.5 is used."""
SAMPLE_DT = 0.05
"""Output interval, s."""


def segments_for(ratio: float, segments: int) -> int:
    """Fewer segments for a light coil: its mass matters only through the M/3 rule there, and
    light segments make the axial modes fast (``~2 n sqrt(k/M)``)."""
    if ratio >= 0.05:
        return segments
    return min(segments, 4 if ratio >= 0.01 else 2)


@dataclass(frozen=True)
class Row:
    ratio: float
    case: str
    bob_mass_kg: float
    segments: int
    tuning: float
    step_deg: float
    period_s: float


def retuned_bob(ratio: float, segments: int) -> float:
    """Bob mass ``m`` with ``tune(M = ratio m)`` resonant: a fixed point (contraction ~ratio/2)."""
    m = K * L0 / (3.0 * G)
    if ratio == 0.0:
        return m
    for _ in range(60):
        new = tune(
            stiffness_n_per_m=K,
            rest_length_m=L0,
            spring_mass_kg=ratio * m,
            segments=segments,
            gravity_m_s2=G,
        ).bob_mass_kg
        if abs(new - m) < 1e-12 * m:
            break
        m = new
    return m


def _options(ratio: float, m: float, segments: int) -> SpringOptions:
    if ratio == 0.0:
        return SpringOptions()
    return SpringOptions(spring_mass_kg=ratio * m, segments=segments)


def _run(job: tuple[float, str, float, int, float]) -> tuple[SpringParams, SpringOptions, float]:
    """The spring, the coil and the time step (s) of one job ``(ratio, case, m, segments,
    duration)``: the largest of :data:`DTS` with ``omega_max dt <= 1.5`` for the coil's fastest
    mode (2 ms for the point mass)."""
    ratio, _, m, segments, _ = job
    opts = _options(ratio, m, segments)
    params = SpringParams(m=m, l=equilibrium_length(L0, m, G, K, opts.spring_mass_kg), g=G, k=K)
    dt = DTS[0]
    if not opts.is_point_mass:
        from swingspring_mj.core._model import build_model
        from swingspring_mj.core._tune import fastest_mode

        w = fastest_mode(build_model(params, options=opts))
        dt = next((d for d in DTS if w * d <= 1.5), DTS[-1])
    return params, opts, dt


def compute(*, quick: bool = False, workers: int | None = None) -> list[Row]:
    """Every ratio in both cases, on the sweep's runner; the rows in job order."""
    ratios = QUICK_RATIOS if quick else RATIOS
    segments = QUICK_SEGMENTS if quick else SEGMENTS
    duration = QUICK_DURATION if quick else DURATION
    m_pm = K * L0 / (3.0 * G)
    jobs = []
    for r in ratios:
        n = segments_for(r, segments)
        jobs.append((r, "re-tuned", retuned_bob(r, n), n, duration))
        if r > 0.0:
            jobs.append((r, "point-mass tuning", m_pm, n, duration))
    tasks, settings = [], []
    for i, job in enumerate(jobs):
        params, opts, dt = _run(job)
        settings.append((params, opts))
        p = point(i, PAPER_STATE, params, job[4], sample_dt=SAMPLE_DT, dt=dt, options=opts)
        tasks.append((["mujoco"], p))
    # the heaviest runs first (segments / dt), so the workers finish together
    order = sorted(range(len(jobs)), key=lambda i: -jobs[i][3] / (tasks[i][1]["dt"] or 1.0))
    records = run_records([tasks[i] for i in order], workers=workers)
    values = {recs[0]["point"]: recs[0]["values"] for recs in records}
    rows = []
    for i, ((ratio, case, m, segs, _), (params, opts)) in enumerate(
        zip(jobs, settings, strict=True)
    ):
        v = values[i]
        rows.append(
            Row(
                ratio,
                case,
                m,
                segs if ratio else 1,
                small_oscillations(params, opts).tuning,
                v["precession_per_cycle_deg"],
                v["modulation_period_s"],
            )
        )
    return rows


def ignorable_ratio(rows: list[Row], rel: float = 0.05) -> float:
    """Largest ``M/m`` (linear interpolation) below which the point-mass-tuned spring's step
    stays within ``rel`` of the point mass's."""
    ref = next(r.step_deg for r in rows if r.ratio == 0.0)
    pts = sorted((r.ratio, abs(r.step_deg / ref - 1.0)) for r in rows if r.case != "re-tuned")
    prev = (0.0, 0.0)
    for x, dev in pts:
        if not dev <= rel:
            x0, d0 = prev
            return x0 + (rel - d0) * (x - x0) / (dev - d0) if math.isfinite(dev) else x0
        prev = (x, dev)
    return math.inf


def table(rows: list[Row]) -> str:
    lines = [
        f"{'M/m':>6} {'case':<18}{'bob kg':>10}{'n':>4}{'tuning':>10}{'step deg':>10}"
        f"{'period s':>10}"
    ]
    for r in sorted(rows, key=lambda r: (r.case, r.ratio)):
        lines.append(
            f"{r.ratio:>6g} {r.case:<18}{r.bob_mass_kg:>10.5f}{r.segments:>4d}{r.tuning:>10.5f}"
            f"{r.step_deg:>10.3f}{r.period_s:>10.2f}"
        )
    return "\n".join(lines)


def draw(rows: list[Row], fig: Figure | None = None) -> Figure:
    ref = next(r for r in rows if r.ratio == 0.0)
    with style():
        fig = new_figure(10.0, 3.8, fig)
        axes = fig.subplots(1, 2)
        for case, marker in (("re-tuned", "o-"), ("point-mass tuning", "s--")):
            sel = sorted(
                [r for r in rows if r.case == case or (r.ratio == 0.0)], key=lambda r: r.ratio
            )
            x = np.array([r.ratio for r in sel])
            axes[0].plot(x, [r.step_deg for r in sel], marker, label=case, ms=4)
            axes[1].plot(x, [r.period_s for r in sel], marker, label=case, ms=4)
        for ax, value, label in (
            (axes[0], ref.step_deg, "precession per cycle (deg)"),
            (axes[1], ref.period_s, "modulation period (s)"),
        ):
            ax.axhline(value, color="0.5", lw=0.8, ls=":", label="point mass")
            ax.set_xscale("symlog", linthresh=1e-3, linscale=0.3)
            ax.set_xlim(left=0.0)
            ax.set_xlabel("spring mass / bob mass  M/m")
            ax.set_ylabel(label)
        axes[0].legend()
        fig.suptitle("A massive coil: re-tuned with tune, or at the point-mass tuning")
    return fig


def main(argv: list[str] | None = None) -> int:
    from swingspring_mj.analysis._headless import save_figure
    from swingspring_mj.core._io import write_json

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="three ratios, 4 segments, 400 s")
    parser.add_argument("--out", type=Path, default=Path("docs"), help="figure folder")
    parser.add_argument(
        "--workers", type=workers_arg, default=None, help="processes (default: all cores)"
    )
    parser.add_argument(
        "--from-json", type=Path, default=None, help="redraw from a saved spring_mass.json"
    )
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    args.out.mkdir(parents=True, exist_ok=True)
    if args.from_json is not None:
        rows = [Row(**r) for r in json.loads(args.from_json.read_text())]
    else:
        rows = compute(quick=args.quick, workers=args.workers)
        write_json(args.out / "spring_mass.json", [asdict(r) for r in rows], indent=1)
    print(table(rows))
    for rel in (0.02, 0.05, 0.1):
        print(
            f"point-mass tuning: step within {rel:.0%} of the point mass for M/m < "
            f"{ignorable_ratio(rows, rel):.3g}"
        )
    (path,) = save_figure(draw(rows), args.out / Path(FIGURE_NAME).stem, dpi=DPI)
    print(f"wrote {path} in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
