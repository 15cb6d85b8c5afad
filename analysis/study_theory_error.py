"""Study: the theory's error estimate against the full point mass on random states.

Random initial states (seeded) on the paper's spring and on springs detuned by up to 2 %:
normal-form amplitudes ``sqrt(N) / l`` of 0.012, 0.025, 0.05 and 0.1 (half to four times the
paper's), random complex envelopes (the second swing component scaled by 0.05-1, so ``|J|/N``
spans 0-0.5). For each state: the true errors of the second and first order (step, deg; period,
s), the estimates of :func:`swingspring_mj.theory.theory_domain`, and their ratio; and the error
of the third-order prediction (:mod:`swingspring_mj.theory._normal_form3`, the estimate's
reference) against the second order's.

**The reference and its error bar.** Each state runs on ``exact`` for :data:`CYCLES` (60)
second-order modulation periods (at most :data:`MAX_DURATION_S`) at half the default step of
the symplectic integrator (``T_Z / 64``: its own error is below 1e-9 deg and 1e-8 s per cycle on
the states checked) and is measured by ``measure_precession``. A plateau's azimuth (time) is off
the orbit's straight line by a bounded amount that depends on where on its orbit the plateau
falls; the reference step (period) is the least-squares slope of the plateau azimuths (times)
against the cycle, and its error bar the worst case of that slope, ``sum |w_i| max |r|`` (about
``3 max |r| / n`` over ``n`` cycles), with ``w_i`` the slope's weights and ``r`` the residuals
from the fitted line (:func:`line_fit`). A reference whose bar is not below 1/20 of the second
order's error (step or period) is run again for four times as many cycles (:data:`REFINE`). A
state whose true error is not larger than :data:`RESOLVED` (3) times its reference's error bar is
**unresolved**: it is reported with the bar (its true error is below what the reference
resolves), not counted as a covered or missed state. A state whose exact steps change by degrees
from cycle to cycle (near the +-90 deg jump at a separatrix, where no single step exists; a step
bar above :data:`NO_STEP_DEG`) is reported apart too. Only states whose measurement fails (no
plateaus) are left out.

Seeds 2 (160 states), 3 and 5 (120 each) are the calibration set of ``theory/_domain.py`` (the
form of the estimate and its constants were chosen on them, in session 8; session 7 used seed 2
alone, session 6 looked at 3 and 5 while choosing); seeds 7, 9 and 13 (120 each) are held out,
13 first run after the form and the constants were fixed. ``python -m
swingspring_mj.analysis.study_theory_error [--seed N] [--states M] [--cycles C] [--save
FILE.npz] [--load FILE.npz [--reestimate]] [--cases]`` (about 1 min of CPU for 160 states). The
rows keep each state and spring (``x`` ... ``vz``, ``k``), so ``--load FILE.npz --reestimate``
recomputes the estimates by the current code against the stored references in seconds;
``--cases`` lists the states outside 1-10x with all their numbers.
"""

from __future__ import annotations

import argparse
import math
import warnings

import numpy as np

import swingspring_mj as ss
from swingspring_mj.core._fast import default_step
from swingspring_mj.theory._normal_form2 import (
    first_order_prediction,
    second_order_prediction,
    theory_domain,
)
from swingspring_mj.theory._normal_form3 import third_order_prediction

#: Second-order modulation periods per reference run.
CYCLES = 60.3
#: A reference whose error bar is not below 1/REFINE of the second order's error (step or
#: period) is run again for REFINE_FACTOR times as many cycles.
REFINE = 20.0
REFINE_FACTOR = 4.0
#: Longest reference run, s (40 cycles of the longest period the study takes, 2500 s).
MAX_DURATION_S = 100_000.0
#: A true error is resolved when it is more than this many times its reference's error bar
#: (then it is known to a third).
RESOLVED = 3.0
#: A step reference whose error bar is above this (deg) is no step (see :func:`_no_step`).
NO_STEP_DEG = 0.1
AMPLITUDES = (0.0124, 0.0248, 0.0496, 0.0992)

#: Columns of :func:`study`'s rows.
COLUMNS = (
    "err2_step",
    "est2_step",
    "err2_T",
    "est2_T",
    "err1_step",
    "est1_step",
    "err1_T",
    "est1_T",
    "err3_step",
    "err3_T",
    "bar_step",
    "bar_T",
    "n_cycles",
    "amp",
    "tuning",
    "j_over_n",
    "step2",
    "T2",
    "step1",
    "T1",
    "step3",
    "T3",
    "ref_step",
    "ref_T",
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "k",
)


def random_state(rng: np.random.Generator) -> tuple[ss.InitialState, ss.SpringParams]:
    """One random state and spring (see the module text)."""
    tune = 1.0 + rng.choice([0.0, 0.0, rng.uniform(-0.02, 0.02)])
    params = ss.SpringParams(k=(2.0 * tune * math.pi) ** 2)
    amp = float(rng.choice(AMPLITUDES))
    v = rng.normal(size=6)
    a = complex(v[0], v[1])
    b = complex(v[2], v[3]) * rng.uniform(0.05, 1.0)
    c = complex(v[4], v[5]) * rng.uniform(0.3, 1.5)
    n = math.sqrt(abs(a) ** 2 + abs(b) ** 2 + 4.0 * abs(c) ** 2)
    a, b, c = a / n * amp, b / n * amp, c / n * amp
    w, wz = params.omega_R, params.omega_Z
    zs = math.sqrt(wz / (2.0 * w))
    pos = (a.real, b.real, c.real / zs)
    vel = (-w * a.imag, -w * b.imag, -wz * c.imag / zs)
    return ss.InitialState(pos, vel), params


def line_fit(values: np.ndarray) -> tuple[float, float]:
    """The least-squares slope of ``values`` against their index (per cycle) and its error bar
    ``sum |w_i| max |r|``: the largest error of that slope (weights ``w_i``) when each value is
    off the true straight line by at most the largest residual ``r`` from the fitted one (values
    that stray in the pattern that tilts the fitted line most, a jump halfway, make the slope's
    error 1.03x this bar; bounded scatter along a quasi-periodic orbit, a small fraction of it)."""
    i = np.arange(values.size, dtype=float)
    slope, offset = np.polyfit(i, values, 1)
    r = values - (slope * i + offset)
    w = (i - i.mean()) / np.sum((i - i.mean()) ** 2)
    return float(slope), float(np.sum(np.abs(w)) * np.max(np.abs(r)))


def reference(
    state: ss.InitialState, params: ss.SpringParams, period_s: float, cycles: float = CYCLES
) -> tuple[float, float, float, float, int]:
    """The exact engine's step (deg) and period (s) from ``state``, their error bars (deg, s;
    see the module text) and the number of cycles measured."""
    duration = min(cycles * period_s, MAX_DURATION_S)
    traj = ss.simulate(
        "exact", state, params, duration=duration, dt=0.5 * default_step(params), allow_long=True
    )
    m = ss.measure_precession(traj)
    step, bar_step = line_fit(np.degrees(m.plateau_azimuth_rad))
    period, bar_t = line_fit(np.asarray(m.plateau_times_s))
    return step, period, bar_step, bar_t, m.n_cycles


def study(seed: int, states: int, cycles: float = CYCLES) -> np.ndarray:
    """Rows with the :data:`COLUMNS` (``err3_*``, ``step3``, ``T3``: the third-order
    prediction, NaN where it is not available), one per state."""
    rng = np.random.default_rng(seed)
    rows = []
    while len(rows) < states:
        st, params = random_state(rng)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                p2 = second_order_prediction(st, params, domain=False)
                p1 = first_order_prediction(st, params, domain=False)
                if not math.isfinite(p2.modulation_period_s) or p2.modulation_period_s > 2500:
                    continue
                ref = reference(st, params, p2.modulation_period_s, cycles)
                if (
                    abs(p2.precession_per_cycle_deg - ref[0]) < REFINE * ref[2]
                    or abs(p2.modulation_period_s - ref[1]) < REFINE * ref[3]
                ) and cycles * p2.modulation_period_s < MAX_DURATION_S:
                    ref = reference(st, params, p2.modulation_period_s, REFINE_FACTOR * cycles)
                ref_step, ref_t, bar_step, bar_t, n = ref
            except ss.SwingSpringError:
                continue
        dom = theory_domain(st, params, p2=p2, p1=p1)
        try:
            p3 = third_order_prediction(st, params)
            step3, t3 = p3.precession_per_cycle_deg, p3.modulation_period_s
        except ValueError:
            step3 = t3 = math.nan
        step2, t2 = p2.precession_per_cycle_deg, p2.modulation_period_s
        step1, t1 = p1.precession_per_cycle_deg, p1.modulation_period_s
        n_nf = p2.N
        rows.append(
            (
                abs(step2 - ref_step),
                dom.precession_error_deg,
                abs(t2 - ref_t),
                dom.modulation_period_error_s,
                abs(step1 - ref_step),
                dom.first_order_precession_error_deg,
                abs(t1 - ref_t),
                dom.first_order_modulation_period_error_s,
                abs(step3 - ref_step),
                abs(t3 - ref_t),
                bar_step,
                bar_t,
                n,
                math.sqrt(n_nf) / params.l,
                params.omega_Z / (2.0 * params.omega_R),
                abs(p2.J) / n_nf,
                step2,
                t2,
                step1,
                t1,
                step3,
                t3,
                ref_step,
                ref_t,
                *st.pos,
                *st.vel,
                params.k,
            )
        )
    return np.array(rows)


def states_of(rows: np.ndarray) -> list[tuple[ss.InitialState, ss.SpringParams]]:
    """The initial state and spring of each row."""
    col = {name: k for k, name in enumerate(COLUMNS)}
    out = []
    for r in rows:
        pos = tuple(float(r[col[q]]) for q in ("x", "y", "z"))
        vel = tuple(float(r[col[q]]) for q in ("vx", "vy", "vz"))
        out.append((ss.InitialState(pos, vel), ss.SpringParams(k=float(r[col["k"]]))))
    return out


def reestimate(rows: np.ndarray) -> np.ndarray:
    """``rows`` with the estimates (``est2_*``, ``est1_*``) recomputed by the current
    :func:`swingspring_mj.theory.theory_domain` from the stored states (the references, the
    true errors, stay): a change of the estimate is checked without running ``exact`` again."""
    col = {name: k for k, name in enumerate(COLUMNS)}
    out = rows.copy()
    for i, (st, params) in enumerate(states_of(rows)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            dom = theory_domain(st, params)
        out[i, col["est2_step"]] = dom.precession_error_deg
        out[i, col["est2_T"]] = dom.modulation_period_error_s
        out[i, col["est1_step"]] = dom.first_order_precession_error_deg
        out[i, col["est1_T"]] = dom.first_order_modulation_period_error_s
    return out


def _no_step(rows: np.ndarray) -> np.ndarray:
    """The states whose exact plateau azimuths stray from a straight line by more than
    :data:`NO_STEP_DEG` (the steps change by degrees from cycle to cycle, or flip between the
    branches near +-90 deg): no single step to compare with."""
    return rows[:, COLUMNS.index("bar_step")] > NO_STEP_DEG


def _resolved(rows: np.ndarray, q: str) -> np.ndarray:
    """The states whose second-order error in ``q`` ("step" or "T") the reference resolves."""
    ok = rows[:, COLUMNS.index(f"err2_{q}")] > RESOLVED * rows[:, COLUMNS.index(f"bar_{q}")]
    return ok & ~_no_step(rows) if q == "step" else ok


def summary(rows: np.ndarray) -> list[str]:
    """Per quantity: the states whose true error the reference resolves, their coverage (also
    within the reference's error bar), share within 1-10x, median and 90th percentile ratio;
    the unresolved states with the resolution; the states without a single step."""
    col = {name: k for k, name in enumerate(COLUMNS)}
    out = []
    names = ("second-order step", "second-order period", "first-order step", "first-order period")
    no_step = _no_step(rows)
    for k, name in enumerate(names):
        q = "step" if k % 2 == 0 else "T"
        err, est, bar = rows[:, 2 * k], rows[:, 2 * k + 1], rows[:, col[f"bar_{q}"]]
        resolved = err > RESOLVED * bar
        if q == "step":
            resolved &= ~no_step
        ratio = est[resolved] / err[resolved]
        unit = "deg" if q == "step" else "s"
        within_bar = np.mean(est[resolved] >= err[resolved] - bar[resolved])
        line = (
            f"{name:20s} {resolved.sum():3d} resolved: covered {np.mean(ratio >= 1):6.1%} "
            f"({within_bar:6.1%} within the reference's bar)  within 1-10x "
            f"{np.mean((ratio >= 1) & (ratio <= 10)):6.1%}  median {np.median(ratio):5.3g}  "
            f"90th percentile {np.quantile(ratio, 0.9):5.3g}  range "
            f"{ratio.min():.3g}-{ratio.max():.3g}"
        )
        tight = ~resolved & ~no_step if q == "step" else ~resolved
        if tight.any():
            line += (
                f"; {tight.sum()} below their reference's resolution (error bars "
                f"{np.min(bar[tight]):.2g}-{np.max(bar[tight]):.2g} {unit}, true errors < "
                f"{np.max(err[tight] + bar[tight]):.2g} {unit}, estimates "
                f"{np.min(est[tight]):.2g}-{np.max(est[tight]):.2g} {unit})"
            )
        if q == "step" and no_step.any():
            line += (
                f"; {no_step.sum()} without a single step (reference error bars "
                f"{np.min(bar[no_step]):.2g}-{np.max(bar[no_step]):.2g} deg)"
            )
        out.append(line)
    for k, name in ((0, "step"), (2, "period")):
        gain = rows[:, 8 + k // 2] / rows[:, k]
        out.append(
            f"third-order {name:7s} prediction: |error| / second order's: median "
            f"{np.nanmedian(gain):.3g}, 90th percentile {np.nanquantile(gain, 0.9):.3g}, "
            f"smaller on {np.nanmean(gain < 1):5.1%}"
        )
    bars = rows[~no_step]
    out.append(
        f"reference: {int(rows[:, col['n_cycles']].min())}-{int(rows[:, col['n_cycles']].max())} "
        f"cycles; error bar median {np.median(bars[:, col['bar_step']]):.2g} deg "
        f"(largest {bars[:, col['bar_step']].max():.2g}), "
        f"{np.median(rows[:, col['bar_T']]):.2g} s (largest {rows[:, col['bar_T']].max():.2g})"
    )
    return out


def cases(rows: np.ndarray) -> list[str]:
    """One line per resolved second-order estimate outside 1-10x of its true error."""
    col = {name: k for k, name in enumerate(COLUMNS)}
    out = []
    for q, unit in (("step", "deg"), ("T", "s")):
        err, est = rows[:, col[f"err2_{q}"]], rows[:, col[f"est2_{q}"]]
        bar = rows[:, col[f"bar_{q}"]]
        for i in np.flatnonzero(_resolved(rows, q) & ((est < err) | (est > 10.0 * err))):
            p2, p3 = rows[i, col[f"{q}2"]], rows[i, col[f"{q}3"]]
            out.append(
                f"state {i:3d} {'step' if q == 'step' else 'period'}: estimate/error "
                f"{est[i] / err[i]:.3g} (error {err[i]:.3g} +- {bar[i]:.2g} {unit}, estimate "
                f"{est[i]:.3g}, |P3 - P2| {abs(p3 - p2):.3g}, third order's error "
                f"{rows[i, col[f'err3_{q}']]:.2g}); sqrt(N)/l {rows[i, col['amp']]:.3g}, "
                f"tuning {rows[i, col['tuning']]:.4f}, |J|/N {rows[i, col['j_over_n']]:.2f}, "
                f"second order {p2:.7g}, third {p3:.7g}, first "
                f"{rows[i, col[f'{q}1']]:.7g}, exact {rows[i, col[f'ref_{q}']]:.7g} {unit} "
                f"({int(rows[i, col['n_cycles']])} cycles); state pos "
                f"({', '.join(f'{rows[i, col[c]]:.6g}' for c in ('x', 'y', 'z'))}) vel "
                f"({', '.join(f'{rows[i, col[c]]:.6g}' for c in ('vx', 'vy', 'vz'))}), "
                f"k {rows[i, col['k']]:.8g}"
            )
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=7, help="7, 9: held out (2: calibration)")
    ap.add_argument("--states", type=int, default=120)
    ap.add_argument("--cycles", type=float, default=CYCLES, help="modulation periods per run")
    ap.add_argument("--save", help="write the rows (COLUMNS) to this .npz file")
    ap.add_argument("--load", help="summarise the rows of a --save file instead of running")
    ap.add_argument(
        "--reestimate",
        action="store_true",
        help="with --load: recompute the estimates from the stored states by the current code",
    )
    ap.add_argument(
        "--cases", action="store_true", help="list the states outside 1-10x, with their numbers"
    )
    args = ap.parse_args(argv)
    if args.load:
        with np.load(args.load) as saved:
            if tuple(saved["columns"]) != COLUMNS:
                raise SystemExit(f"{args.load} has other columns than this study's")
            rows = saved["rows"]
        if args.reestimate:
            rows = reestimate(rows)
    else:
        rows = study(args.seed, args.states, args.cycles)
    if args.save:
        np.savez(args.save, rows=rows, columns=np.array(COLUMNS))
    print(f"seed {args.seed}: {len(rows)} states")
    for line in summary(rows) + (cases(rows) if args.cases else []):
        print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
