"""Study: the second-order modulation theory against the rigid body.

For several initial states (the paper's and two with other ``J/N`` and ``H``, on the paper's
spring, and the paper's state on a spring detuned by 0.5 %) scaled by ``s = 0.25 .. 4``
(positions and velocities):

* the rigid body: ``exact`` everywhere, ``mujoco`` at a few points (``--mujoco``);
* the ``cubic`` engine (paper eqs. 2.2-2.4);
* the first-order theory (closed form / reduced first-order normal form: scale invariant);
* the second-order theory: the reduced solution :func:`second_order_prediction` and the
  ``modulation2`` engine, measured like the rigid body.

Every trajectory is measured by the same yardstick, :func:`measure_precession`, and lasts about
``CYCLES`` first-order modulation periods (which scale like ``1/s``). The errors against
``exact`` are fitted by a power law ``|err| = C s^p`` over ``s = 0.5 .. 4`` (the log-log slope
``p``); the first-order error should have ``p ~ 1``, the second-order error ``p ~ 2``.

Run ``python -m swingspring_mj.analysis.study_second_order [figure.png] [--quick] [--mujoco]``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass

import numpy as np

import swingspring_mj as ss
from swingspring_mj.theory._normal_form2 import (
    first_order_prediction,
    second_order_prediction,
    simulate_modulation2,
)

SCALES = (0.25, 0.5, 1.0, 2.0, 3.0, 4.0)
CYCLES = 8.2
SAMPLE_DT = 0.05
FIT_RANGE = (0.5, 4.0)
DETUNED = ss.SpringParams(m=1.0, l=1.0, g=math.pi**2, k=4.0 * math.pi**2 * 1.005**2)
"""The paper's spring detuned by 0.5 % (omega_Z = 1.005 x 2 omega_R)."""
CASES = {
    "paper": (ss.PAPER_STATE, ss.PAPER_PARAMS),
    # twice the paper's angular momentum (J/N 0.030 instead of 0.015)
    "high-J": (ss.InitialState((0.006, 0.0, 0.012), (0.0, 0.00978, 0.0)), ss.PAPER_PARAMS),
    # more swing, less bounce, a vertical velocity (other H and J/N)
    "swing": (ss.InitialState((0.009, 0.0, 0.006), (0.0, 0.0049, 0.01)), ss.PAPER_PARAMS),
    # the paper's state on a detuned spring (sigma = 0.0314 rad/s)
    "detuned": (ss.PAPER_STATE, DETUNED),
}


@dataclass(frozen=True)
class Row:
    state: str
    scale: float
    duration_s: float
    exact: tuple[float, float]  # (precession per cycle deg, period s)
    mujoco: tuple[float, float] | None
    cubic: tuple[float, float]
    first: tuple[float, float]
    second: tuple[float, float]  # reduced solution
    modulation2: tuple[float, float]  # engine, measured


def _measure(traj) -> tuple[float, float]:
    r = ss.measure_precession(traj)
    return float(r.precession_per_cycle_deg), float(r.modulation_period_s)


def run_case(name: str, state, params, scale: float, *, mujoco: bool) -> Row:
    st = state.scaled(scale)
    p1 = first_order_prediction(st, params)
    p2 = second_order_prediction(st, params)
    duration = SAMPLE_DT * math.ceil(CYCLES * p1.modulation_period_s / SAMPLE_DT)
    kw = {"duration": duration, "sample_dt": SAMPLE_DT}
    ex = _measure(ss.simulate("exact", st, params, **kw))
    mj = _measure(ss.simulate("mujoco", st, params, **kw)) if mujoco else None
    cu = _measure(ss.simulate("cubic", st, params, **kw))
    m2 = _measure(simulate_modulation2(st, params, **kw))
    return Row(
        name,
        scale,
        duration,
        ex,
        mj,
        cu,
        (p1.precession_per_cycle_deg, p1.modulation_period_s),
        (p2.precession_per_cycle_deg, p2.modulation_period_s),
        m2,
    )


def power_law(scales, errors) -> tuple[float, float]:
    """Least-squares ``log|err| = log C + p log s``; returns ``(p, C)``."""
    s = np.asarray(scales, dtype=float)
    e = np.abs(np.asarray(errors, dtype=float))
    p, logc = np.polyfit(np.log(s), np.log(e), 1)
    return float(p), float(math.exp(logc))


def compute(*, quick: bool = False, mujoco_points=((1.0,), ("paper",))) -> list[Row]:
    rows = []
    cases = {"paper": CASES["paper"]} if quick else CASES
    scales = (0.5, 1.0, 2.0, 4.0) if quick else SCALES
    mj_scales, mj_states = mujoco_points
    for name, (st, params) in cases.items():
        for s in scales:
            mj = s in mj_scales and name in mj_states
            rows.append(run_case(name, st, params, s, mujoco=mj))
    return rows


def slopes(rows: list[Row]) -> dict[str, dict[str, tuple[float, float]]]:
    """Per state: log-log slopes of the first- and second-order errors against ``exact``."""
    out = {}
    for name in dict.fromkeys(r.state for r in rows):
        sel = [r for r in rows if r.state == name and FIT_RANGE[0] <= r.scale <= FIT_RANGE[1]]
        s = [r.scale for r in sel]
        res = {}
        for key, idx in (("precession", 0), ("period", 1)):
            e1 = [r.first[idx] - r.exact[idx] for r in sel]
            e2 = [r.second[idx] - r.exact[idx] for r in sel]
            if idx == 1:  # relative period error
                e1 = [e / r.exact[1] for e, r in zip(e1, sel, strict=True)]
                e2 = [e / r.exact[1] for e, r in zip(e2, sel, strict=True)]
            res[f"first_{key}"] = power_law(s, e1)
            res[f"second_{key}"] = power_law(s, e2)
        out[name] = res
    return out


def table(rows: list[Row]) -> str:
    head = (
        "| state | s | exact deg | mujoco deg | 1st deg | 2nd deg | modulation2 deg | "
        "err 1st | err 2nd | exact T s | 1st T s | 2nd T s | err T 1st | err T 2nd |"
    )
    lines = [head, "|" + " --- |" * 14]
    for r in rows:
        mj = f"{r.mujoco[0]:.5f}" if r.mujoco else "-"
        lines.append(
            f"| {r.state} | {r.scale:g} | {r.exact[0]:.5f} | {mj} | {r.first[0]:.5f} | "
            f"{r.second[0]:.5f} | {r.modulation2[0]:.5f} | {r.first[0] - r.exact[0]:+.5f} | "
            f"{r.second[0] - r.exact[0]:+.6f} | {r.exact[1]:.4f} | {r.first[1]:.4f} | "
            f"{r.second[1]:.4f} | {r.first[1] - r.exact[1]:+.4f} | "
            f"{r.second[1] - r.exact[1]:+.5f} |"
        )
    return "\n".join(lines)


def draw(rows: list[Row]):
    """The figure (a :class:`matplotlib.figure.Figure`, made without pyplot: headless-safe)."""
    from matplotlib.figure import Figure

    sel = [r for r in rows if r.state == "paper"]
    s = np.array([r.scale for r in sel])
    fig = Figure(figsize=(13.5, 4.2), layout="constrained")
    axes = fig.subplots(1, 3)
    ax = axes[0]
    ax.plot(s, [r.exact[0] for r in sel], "ko-", label="rigid body (exact)")
    mj = [(r.scale, r.mujoco[0]) for r in sel if r.mujoco]
    if mj:
        ax.plot(*zip(*mj, strict=True), "s", mfc="none", mec="C3", ms=9, label="mujoco")
    ax.plot(s, [r.cubic[0] for r in sel], "^--", color="C2", label="cubic engine")
    ax.plot(s, [r.first[0] for r in sel], "-", color="C0", label="first-order theory")
    ax.plot(s, [r.second[0] for r in sel], "x-", color="C1", label="second-order theory")
    ax.set_xlabel("amplitude / paper's")
    ax.set_ylabel("precession per cycle (deg)")
    ax.legend(fontsize=8)
    ax = axes[1]
    ax.plot(s, [r.exact[1] * r.scale for r in sel], "ko-", label="rigid body (exact)")
    ax.plot(s, [r.cubic[1] * r.scale for r in sel], "^--", color="C2", label="cubic engine")
    ax.plot(s, [r.first[1] * r.scale for r in sel], "-", color="C0", label="first order")
    ax.plot(s, [r.second[1] * r.scale for r in sel], "x-", color="C1", label="second order")
    ax.set_xlabel("amplitude / paper's")
    ax.set_ylabel("modulation period x amplitude (s)")
    ax.legend(fontsize=8)
    ax = axes[2]
    for name, mk in zip(dict.fromkeys(r.state for r in rows), "osdv", strict=False):
        rs = [r for r in rows if r.state == name]
        ss_ = np.array([r.scale for r in rs])
        ax.loglog(ss_, [abs(r.first[0] - r.exact[0]) for r in rs], mk + "-", color="C0")
        ax.loglog(ss_, [abs(r.second[0] - r.exact[0]) for r in rs], mk + "-", color="C1")
        ax.plot([], [], mk, color="k", label=name)
    ax.loglog(s, 0.22 * s, ":", color="C0", label="0.22 s (first order)")
    ax.loglog(s, 5e-4 * s**2, ":", color="C1", label="5e-4 s^2")
    ax.set_xticks([0.25, 0.5, 1, 2, 4], ["0.25", "0.5", "1", "2", "4"])
    ax.minorticks_off()
    ax.set_xlabel("amplitude / paper's")
    ax.set_ylabel("|theory - exact| (deg per cycle)")
    ax.legend(fontsize=8)
    fig.suptitle("Second-order modulation theory vs the rigid body (blue: 1st, orange: 2nd)")
    return fig


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("figure", nargs="?", help="write the figure here (png, pdf, svg)")
    ap.add_argument("--quick", action="store_true", help="the paper's state, four amplitudes")
    ap.add_argument(
        "--mujoco", action="store_true", help="mujoco at s = 0.5, 1, 2, 3 (paper state)"
    )
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    pts = ((0.5, 1.0, 2.0, 3.0), ("paper",)) if args.mujoco else ((1.0,), ("paper",))
    rows = compute(quick=args.quick, mujoco_points=pts)
    print(table(rows))
    print()
    print(f"log-log slopes of |theory - exact| over s = {FIT_RANGE[0]:g} .. {FIT_RANGE[1]:g}:")
    for name, res in slopes(rows).items():
        parts = ", ".join(f"{k} {p:.2f} (C {c:.3g})" for k, (p, c) in res.items())
        note = ""
        if name == "detuned":
            # sigma is fixed while kappa sqrt(N) ~ s: the shape of the motion changes with s,
            # so the scaled states are not one family and no power law is expected
            note = "  [not a scaling family: sigma fixed]"
        print(f"  {name}: {parts}{note}")
    print(f"wall time {time.perf_counter() - t0:.1f} s")
    if args.figure:
        from pathlib import Path

        from swingspring_mj.analysis._headless import save_figure

        target = Path(args.figure)
        fmt = target.suffix.lstrip(".") or "png"
        (written,) = save_figure(draw(rows), target.with_suffix(""), (fmt,), dpi=120)
        print(f"wrote {written}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
