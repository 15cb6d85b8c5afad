"""Study: the time step of a segmented coil - the bob converges, the chain's energy does not.

The 16-segment coil of ``M = 0.1 kg`` with the bob re-tuned by :func:`~swingspring_mj.tune`,
the paper's initial state, RK4 over a ladder of time steps against the finest step of the
ladder. For every step:

* the precession per modulation cycle and the modulation period (the conic-fit yardstick of
  :func:`~swingspring_mj.measure_precession`) and their differences from the reference;
* the largest distance between the bob's path and the reference's, m, over the run;
* the chain's energy change over the run, relative (MuJoCo's energy of the whole model);
* the CPU time of the run on one thread, s, and ``omega_max dt`` of the coil's fastest mode.

It is the evidence for the default step of a segmented coil
(:data:`~swingspring_mj.core._spring_options.SEGMENTED_DT`, docs/real_spring.md "Time step").
The runs are timed, so they run one after another in this process on one thread (not on the
sweep runner, whose batches share cores and would make the times meaningless).

Run: ``python -m swingspring_mj.analysis.study_chain_step [--quick] [--out DIR]``; writes
``chain_step.json`` into ``DIR`` (default ``docs``) and prints the table. The full study (1000 s,
six steps down to 0.3125 ms) takes ~10 minutes of one core, ``--quick`` (500 s, three steps)
~2 minutes.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from swingspring_mj.core._model import build_model
from swingspring_mj.core._params import PAPER_PARAMS
from swingspring_mj.core._spring_options import SpringOptions, run_real_spring
from swingspring_mj.core._state import PAPER_STATE, InitialState
from swingspring_mj.core._tune import fastest_mode, tune
from swingspring_mj.measure._measure import measure_precession

__all__ = ["DTS_MS", "QUICK_DTS_MS", "Row", "compute", "main", "table"]

DTS_MS = (0.3125, 0.625, 1.25, 1.5625, 2.0, 2.5)
QUICK_DTS_MS = (0.625, 1.25, 2.5)
DURATION = 1000.0
QUICK_DURATION = 500.0
SPRING_MASS = 0.1
SEGMENTS = 16


@dataclass(frozen=True)
class Row:
    """One time step; errors are against the finest step (zero on its own row)."""

    dt_ms: float
    omega_dt: float
    cpu_s: float
    step_deg: float
    step_error_deg: float
    period_s: float
    period_error_s: float
    path_error_m: float
    energy_change: float


def compute(
    *,
    quick: bool = False,
    dts_ms: tuple[float, ...] | None = None,
    duration: float | None = None,
    spring_mass_kg: float = SPRING_MASS,
    segments: int = SEGMENTS,
    state: InitialState = PAPER_STATE,
) -> list[Row]:
    """The rows of the study, finest step first (the reference).

    ``dts_ms`` (ms) and ``duration`` (s) default to the full or ``quick`` ladder; the coil is
    ``spring_mass_kg`` in ``segments`` with the paper's stiffness, rest length and gravity,
    the bob re-tuned to resonance.
    """
    dts = sorted(dts_ms or (QUICK_DTS_MS if quick else DTS_MS))
    duration = duration or (QUICK_DURATION if quick else DURATION)
    params = tune(
        stiffness_n_per_m=PAPER_PARAMS.k,
        rest_length_m=PAPER_PARAMS.l0,
        spring_mass_kg=spring_mass_kg,
        segments=segments,
        gravity_m_s2=PAPER_PARAMS.g,
        coil_model="chain",
    ).params()
    # the ball-joint chain, the study's subject (the tendon coil has the same fastest mode)
    options = SpringOptions(spring_mass_kg=spring_mass_kg, segments=segments, coil_model="chain")
    omega_max = fastest_mode(build_model(params, options=options))
    runs = []
    for dt_ms in dts:
        start = time.process_time()
        traj = run_real_spring(
            state, params, options, duration=duration, dt=dt_ms * 1e-3, nthread=1
        ).trajectory
        cpu = time.process_time() - start
        runs.append((dt_ms, cpu, traj, measure_precession(traj)))
    _, _, ref, ref_result = runs[0]
    rows = []
    for dt_ms, cpu, traj, result in runs:
        energy = traj.energy
        rows.append(
            Row(
                dt_ms=dt_ms,
                omega_dt=omega_max * dt_ms * 1e-3,
                cpu_s=cpu,
                step_deg=result.precession_per_cycle_deg,
                step_error_deg=result.precession_per_cycle_deg
                - ref_result.precession_per_cycle_deg,
                period_s=result.modulation_period_s,
                period_error_s=result.modulation_period_s - ref_result.modulation_period_s,
                path_error_m=float(np.max(np.linalg.norm(traj.pos - ref.pos, axis=1))),
                energy_change=float((energy[-1] - energy[0]) / energy[0]),
            )
        )
    return rows


def table(rows: list[Row]) -> str:
    """The rows as a Markdown table (the first row is the reference)."""
    lines = [
        "| dt (ms) | omega_max dt | CPU s | step (deg) | step error (deg) | period (s) | "
        "period error (s) | bob path error (m) | energy change |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        lines.append(
            f"| {r.dt_ms:g} | {r.omega_dt:.2f} | {r.cpu_s:.1f} | {r.step_deg:.7f} | "
            f"{r.step_error_deg:.1e} | {r.period_s:.6f} | {r.period_error_s:.1e} | "
            f"{r.path_error_m:.1e} | {r.energy_change:.1e} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    from swingspring_mj.core._io import write_json

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="500 s runs, three time steps")
    parser.add_argument("--out", type=Path, default=Path("docs"), help="folder for chain_step.json")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    rows = compute(quick=args.quick)
    print(table(rows))
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "chain_step.json"
    write_json(path, [asdict(r) for r in rows], indent=1)
    print(f"wrote {path} in {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
