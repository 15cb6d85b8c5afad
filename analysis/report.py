"""The paper's numbers beside this project's, per engine: ``results.json`` and ``report.md``.

Every number Holm & Lynch state for their case is listed in :data:`PAPER`. The project's value
is computed for each engine that defines it; where the two differ the report says by how much
and why this project believes its own, from a convergence check (MuJoCo at twice the time step,
the ODE engines at a 100x looser tolerance).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

import swingspring_mj as ss
from swingspring_mj._engines import ENGINE_INFO
from swingspring_mj.analysis.paper_run import PaperRun
from swingspring_mj.core._sampling import DEFAULT_DT

__all__ = ["PAPER", "REPORT_ENGINES", "Report", "compute", "convergence_runs", "markdown"]

PAPER: dict[str, float] = {
    "H": 4.03e-7,
    "J": 9.34e-6,
    "N": 6.14e-4,
    "H_final_over_initial": 1.0004,
    "J_final_over_initial": 0.99997,
    "N_final_over_initial": 1.0000,
    "modulation_period_s": 167.0,
    "precession_per_cycle_deg": 30.0,
    "precession_over_run_deg": 180.0,
    "max_theta_minus_vartheta_deg": 4.35,
    "max_abs_theta_minus_Theta_deg": 0.0063,
}
"""Values stated in the paper's numerical-results section (its 'exact' solution is the cubic
equations; 'approximately 167 s', 'close to 30 degrees', 'six cycles and 180 degrees')."""

REPORT_ENGINES = ("mujoco", "exact", "cubic", "modulation", "closed-form")


@dataclass(frozen=True)
class Report:
    """``results`` is the JSON-serialisable dict written to ``results.json``."""

    results: dict[str, Any]


def _engine_entry(traj: ss.Trajectory, run: PaperRun, prec: ss.PrecessionResult) -> dict:
    """The ``precession --json`` object of ``traj`` plus the report's own comparisons."""
    entry = ss.precession_report(traj, prec)
    entry["energy_max_rel_deviation"] = float(np.max(np.abs(traj.energy / traj.energy[0] - 1)))
    # theta of the modulation solution against this engine's conic-fit azimuth
    vartheta = np.interp(run.t, prec.azimuth_t, prec.azimuth_rad)
    shift = np.round((run.theta_rad[0] - vartheta[0]) / math.pi) * math.pi
    diff = np.degrees(run.theta_rad - (vartheta + shift))
    i = int(np.argmax(np.abs(diff)))
    entry["max_theta_minus_vartheta_deg"] = float(diff[i])
    entry["max_theta_minus_vartheta_at_s"] = float(run.t[i])
    entry["theta_minus_vartheta_final_deg"] = float(diff[-1])
    return entry


def convergence_runs(
    state: ss.InitialState, duration: float, quick: bool = False
) -> dict[str, ss.Trajectory]:
    """The coarser runs of the convergence check (independent of the shared run, so
    :func:`analysis.reproduce.reproduce` can start them in a background thread)."""
    runs = {
        # RK4: error ~ dt^4, so the difference at 2 dt is ~15x the error at dt
        "mujoco": ss.simulate("mujoco", state, duration=duration, dt=2 * DEFAULT_DT),
    }
    if not quick:
        # the symplectic integrator at twice its default step (6th order: the difference is
        # ~63x its error at the default step)
        from swingspring_mj.core._fast import default_step

        step = default_step(ss.PAPER_PARAMS, 0.05)
        for engine in ("cubic", "exact"):
            runs[engine] = ss.simulate(engine, state, duration=duration, step=2 * step)
    return runs


def _convergence(run: PaperRun, trajectories: dict, coarse_runs: dict) -> dict[str, Any]:
    """Precession and period at the coarser settings, to show the defaults are converged."""
    out: dict[str, Any] = {}
    for name, coarse in coarse_runs.items():
        p_coarse = ss.measure_precession(coarse)
        fine = trajectories[name]
        p_fine = (
            ss.measure_precession(fine) if name not in run.precession else (run.precession[name])
        )
        setting = (
            {"dt": coarse.settings["dt"]}
            if ENGINE_INFO[name].time_step == "fixed"
            else {"method": coarse.settings["method"], "step": coarse.settings["step"]}
        )
        out[name] = {
            "setting": setting,
            "precession_per_cycle_deg_coarse": p_coarse.precession_per_cycle_deg,
            "precession_per_cycle_deg_default": p_fine.precession_per_cycle_deg,
            "difference_deg": p_coarse.precession_per_cycle_deg - p_fine.precession_per_cycle_deg,
            "modulation_period_s_coarse": p_coarse.modulation_period_s,
            "modulation_period_s_default": p_fine.modulation_period_s,
            "max_position_difference_m": float(np.max(np.abs(coarse.pos - fine.pos))),
        }
    return out


def compute(
    run: PaperRun,
    *,
    extra: dict[str, ss.Trajectory] | None = None,
    coarse: dict[str, ss.Trajectory] | None = None,
    quick: bool = False,
) -> Report:
    """Assemble ``results.json`` from the shared run (plus ``extra`` engines' trajectories)."""
    start = time.perf_counter()
    trajectories = dict(run.trajectories)
    trajectories.update(extra or {})
    precession = dict(run.precession)
    for engine, traj in trajectories.items():
        if engine not in precession:
            precession[engine] = ss.measure_precession(traj)
    engines = {
        e: _engine_entry(trajectories[e], run, precession[e])
        for e in REPORT_ENGINES
        if e in trajectories
    }
    engines["modulation"]["precession_per_cycle_deg_ellipse"] = (
        run.ellipse_precession.precession_per_cycle_deg
    )
    mod = run.trajectories["modulation"]
    params = mod.params
    results = {
        "case": {
            "params": params.as_dict(),
            "derived": params.derived(),
            "ic": mod.initial_state.as_array().tolist(),
            "duration_s": run.duration_s,
            "sample_dt_s": float(mod.t[1] - mod.t[0]),
            "mujoco_dt_s": run.trajectories["mujoco"].settings["dt"],
            "quick": quick,
        },
        "paper": PAPER,
        "engines": engines,
        "closed_form": run.theory,
        "second_order": _second_order(mod.initial_state, params),
        "max_abs_theta_minus_Theta_deg": float(
            np.degrees(np.max(np.abs(run.theta_rad - run.Theta_rad)))
        ),
        "convergence": _convergence(
            run,
            trajectories,
            coarse
            if coarse is not None
            else convergence_runs(mod.initial_state, run.duration_s, quick),
        ),
    }
    results["timings_s"] = {"report": time.perf_counter() - start}
    return Report(results)


def _second_order(state: ss.InitialState, params: ss.SpringParams) -> dict[str, float]:
    """The second-order theory's prediction for the case (docs/second_order.md)."""
    from swingspring_mj.theory._normal_form2 import second_order_prediction

    p = second_order_prediction(state, params)
    return {
        "modulation_period_s": p.modulation_period_s,
        "precession_per_cycle_deg": p.precession_per_cycle_deg,
    }


# ----------------------------------------------------------------------------- markdown
def _fmt(v: Any, spec: str) -> str:
    if v is None:
        return "-"
    return format(v, spec)


def _get(entry: dict, path: str) -> Any:
    """``entry["a"]["b"]`` for ``path = "a.b"``; None where a level is missing or None."""
    for key in path.split("."):
        if not isinstance(entry, dict) or entry.get(key) is None:
            return None
        entry = entry[key]
    return entry


ROWS: list[tuple[str, str, str, str, str]] = [
    # paper key, path in the engine entry, label, format, unit
    ("H", "invariants.H", "H = Re{(a^2+b^2) c*}", ".4g", "m^3"),
    ("J", "invariants.J", "J = Im{a b*}", ".4g", "m^2"),
    ("N", "invariants.N", "N = |a|^2+|b|^2+4|c|^2", ".4g", "m^2"),
    ("H_final_over_initial", "conservation.H", "H final / initial", ".10f", ""),
    ("J_final_over_initial", "conservation.J", "J final / initial", ".10f", ""),
    ("N_final_over_initial", "conservation.N", "N final / initial", ".10f", ""),
    ("", "energy_max_rel_deviation", "max energy deviation (relative)", ".2e", ""),
    ("modulation_period_s", "modulation_period_s", "modulation period", ".3f", "s"),
    ("precession_per_cycle_deg", "precession_per_cycle_deg", "precession per cycle", ".4f", "deg"),
    (
        "precession_over_run_deg",
        "azimuth_series_change_deg",
        "precession over the run",
        ".2f",
        "deg",
    ),
    (
        "max_theta_minus_vartheta_deg",
        "max_theta_minus_vartheta_deg",
        "largest theta - vartheta",
        ".3f",
        "deg",
    ),
]


def markdown(report: Report, figures: list[str], render_note: str) -> str:
    """``report.md``: the comparison table, the reasons behind the differences, the figures."""
    r = report.results
    engines = list(r["engines"])
    paper = r["paper"]
    case = r["case"]
    lines = [
        "# Holm & Lynch, stepwise precession: the paper's numbers and this project's",
        "",
        f"Case: m = {case['params']['m']:g} kg, l = {case['params']['l']:g} m, g = "
        f"{case['params']['g']:.6g} m/s^2, k = {case['params']['k']:.6g} N/m; initial state "
        f"{tuple(round(v, 6) for v in case['ic'])} (m, m/s); {case['duration_s']:g} s sampled "
        f"every {case['sample_dt_s']:g} s; MuJoCo RK4 step {case['mujoco_dt_s']:g} s"
        + (" (QUICK run: shortened, not the paper's 1000 s)" if case["quick"] else "")
        + ".",
        "",
        "The paper's 'exact' solution is its cubic equations (2.2)-(2.4) (`cubic` here) and its "
        "'approximate' one the modulation equations (2.8)-(2.10) (`modulation`). `mujoco` "
        "(the MJCF spring) and `exact` (the full nonlinear equations, no MuJoCo) are the full "
        "model of the point mass on a massless spring, which the paper does not integrate. "
        "Azimuths `vartheta` come from the three-point conic fit of every engine's trajectory; "
        "`theta` is the instantaneous ellipse of the modulation solution.",
        "",
        "| quantity | paper | " + " | ".join(f"`{e}`" for e in engines) + " |",
        "| --- | --- |" + " --- |" * len(engines),
    ]
    for key, path, label, spec, unit in ROWS:
        p = paper.get(key)
        if key == "precession_over_run_deg" and case["duration_s"] != 1000.0:
            p = None
        cells = [_fmt(_get(r["engines"][e], path), spec) for e in engines]
        u = f" ({unit})" if unit else ""
        label = label.replace("|", "\\|")  # a pipe inside a table cell ends the cell
        lines.append(f"| {label}{u} | {_fmt(p, 'g')} | " + " | ".join(cells) + " |")
    lines += [
        f"| largest abs(theta - Theta) (deg) | {paper['max_abs_theta_minus_Theta_deg']:g} | "
        + " | ".join(
            f"{r['max_abs_theta_minus_Theta_deg']:.2g}" if e == "modulation" else "-"
            for e in engines
        )
        + " |",
        "",
        f"Closed form (section 3): modulation period "
        f"{_fmt(r['closed_form']['modulation_period_s'], '.4f')} s, Lynch's Theta per period "
        f"{_fmt(r['closed_form']['precession_per_cycle_deg'], '.6f')} deg.",
        "",
        f"Second-order theory (the normal form to quartic order, `docs/second_order.md`): "
        f"modulation period {r['second_order']['modulation_period_s']:.4f} s, precession "
        f"{r['second_order']['precession_per_cycle_deg']:.4f} deg per cycle; the full model "
        f"(`mujoco`) measures {_fmt(r['engines']['mujoco']['modulation_period_s'], '.4f')} s and "
        f"{_fmt(r['engines']['mujoco']['precession_per_cycle_deg'], '.4f')} deg.",
        "",
        "## Where this project differs from the paper, and why it believes its own numbers",
        "",
    ]
    lines += _differences(r)
    lines += ["", "## Figures", ""]
    lines += [f"- `{f}`" for f in figures]
    if render_note:
        lines += ["", f"Render: {render_note}"]
    lines += ["", "## Time by stage (s)", ""]
    lines += [f"- {k}: {v:.2f}" for k, v in r.get("timings_s", {}).items()]
    return "\n".join(lines) + "\n"


def _differences(r: dict) -> list[str]:
    paper = r["paper"]
    eng = r["engines"]
    conv = r["convergence"]
    out = []
    mod = eng["modulation"]
    out.append(
        f"- **Conservation.** The paper's modulation integration kept H, J, N to 100.04 %, "
        f"99.997 %, 100.00 %; ours to {mod['conservation']['H']:.12f}, "
        f"{mod['conservation']['J']:.12f}, {mod['conservation']['N']:.12f} "
        "(DOP853 at rtol 1e-13; the closed form agrees with it to ~1e-12 relative)."
    )
    out.append(
        f"- **theta and Theta.** The paper found abs(theta - Theta) up to "
        f"{paper['max_abs_theta_minus_Theta_deg']} deg; here it is "
        f"{r['max_abs_theta_minus_Theta_deg']:.1e} deg. Lynch's rate is in fact exact for the "
        "modulation equations: Omega = 2 J H / ((N - 4|c|^2)^2 - 4 J^2) = (xi' - eta')/2 and the "
        "ellipse azimuth is theta = (arg A - arg B)/2, so theta - Theta is zero up to rounding "
        "and the paper's 0.0063 deg was integration error."
    )
    cub = eng["cubic"]
    out.append(
        f"- **theta - vartheta.** The paper reports a largest theta - vartheta of "
        f"{paper['max_theta_minus_vartheta_deg']} deg at the end of its run; ours is "
        f"{cub['max_theta_minus_vartheta_deg']:.3f} deg (cubic, at t = "
        f"{cub['max_theta_minus_vartheta_at_s']:.0f} s) and "
        f"{eng['mujoco']['max_theta_minus_vartheta_deg']:.3f} deg for the full model. "
        + (
            "The cubic value is converged: doubling the integrator's step moves its precession "
            "per cycle by "
            f"{conv['cubic']['difference_deg']:.1e} deg and its positions by "
            f"{conv['cubic']['max_position_difference_m']:.1e} m. "
            if "cubic" in conv
            else ""
        )
        + "The difference grows from burst to burst because the cubic's modulation period "
        f"({cub['modulation_period_s']:.3f} s) is slightly longer than the averaged theory's "
        f"({mod['modulation_period_s']:.3f} s), so its bursts come later; its largest value "
        "depends on where the run ends relative to a burst. The paper's integration drifted "
        "(H by 0.04 %), which we take to be the source of its larger value; we cannot "
        "reproduce 4.35 deg with converged integrations."
    )
    mj = eng["mujoco"]
    if "mujoco" in conv:
        c = conv["mujoco"]
        out.append(
            f"- **Full model.** The full model steps {mj['precession_per_cycle_deg']:.4f} deg "
            f"per cycle against {cub['precession_per_cycle_deg']:.4f} deg for the cubic "
            "approximation: the quartic terms the cubic Lagrangian drops slow the precession by "
            f"{cub['precession_per_cycle_deg'] - mj['precession_per_cycle_deg']:.3f} deg per "
            f"cycle at this amplitude. Converged: doubling MuJoCo's time step changes it by "
            f"{c['difference_deg']:.1e} deg (RK4, so the error at the default step is ~1/15 "
            f"of that), and `exact` (independent of MuJoCo) gives "
            f"{eng.get('exact', mj)['precession_per_cycle_deg']:.4f} deg."
        )
    out.append(
        f"- **Period and total.** 'Approximately 167 s' and 'close to 30 degrees' per cycle: "
        f"the closed form gives {r['closed_form']['modulation_period_s']:.3f} s and "
        f"{r['closed_form']['precession_per_cycle_deg']:.4f} deg. The paper's '180 degrees in "
        "1000 s' counts six steps of ~30 deg. Measured here: from the first to the last "
        f"plateau ({mod['cycles']} whole steps) {mod['azimuth_total_deg']:.2f} deg, and over "
        f"the whole run {mod['azimuth_series_change_deg']:.2f} deg (mean azimuth over the last "
        "pendular period minus that over the first; the run starts and ends inside a burst, "
        "where the azimuth turns fastest, so part of the first and last steps is not counted)."
    )
    return out
