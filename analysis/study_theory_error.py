"""Study: the theory's error estimate against the full point mass on random states.

Random initial states (seeded) on the paper's spring and on springs detuned by up to 2 %:
normal-form amplitudes ``sqrt(N) / l`` of 0.012, 0.025, 0.05 and 0.1 (half to four times the
paper's), random complex envelopes (the second swing component scaled by 0.05-1, so ``|J|/N``
spans 0-0.5). Each state runs on ``exact`` for 8.2 second-order modulation periods and is
measured by ``measure_precession``; states whose measured steps scatter by more than a fifth of
the theory's error (or 1e-4 deg) are left out (the measurement, not the theory, limits them).
For each state: the true errors of the second and first order (step, deg; period, s), the
estimates of :func:`swingspring_mj.theory.theory_domain`, and their ratio; and the error of the
third-order prediction (:mod:`swingspring_mj.theory._normal_form3`, the estimate's reference)
against the second order's.

Seed 2 (160 states) is the calibration set of ``theory/_domain.py`` (the form of the
third-order estimate was chosen on it; seeds 3 and 5 were looked at while choosing, seed 7 is
held out). ``python -m swingspring_mj.analysis.study_theory_error [--seed N] [--states M]``
(about 1 min for 160 states on one core).
"""

from __future__ import annotations

import argparse
import math
import warnings

import numpy as np

import swingspring_mj as ss
from swingspring_mj.theory._normal_form2 import (
    first_order_prediction,
    second_order_prediction,
    theory_domain,
)
from swingspring_mj.theory._normal_form3 import third_order_prediction

CYCLES = 8.2
AMPLITUDES = (0.0124, 0.0248, 0.0496, 0.0992)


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


def study(seed: int, states: int) -> np.ndarray:
    """Rows ``(err2_step, est2_step, err2_T, est2_T, err1_step, est1_step, err1_T, est1_T,
    err3_step, err3_T)`` (the last two: the third-order prediction's own errors, NaN where it
    is not available)."""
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
                traj = ss.simulate("exact", st, params, duration=CYCLES * p2.modulation_period_s)
                m = ss.measure_precession(traj)
            except ss.SwingSpringError:
                continue
        dom = theory_domain(st, params, p2=p2, p1=p1)
        try:
            p3 = third_order_prediction(st, params)
            err3 = (
                abs(p3.precession_per_cycle_deg - m.precession_per_cycle_deg),
                abs(p3.modulation_period_s - m.modulation_period_s),
            )
        except ValueError:
            err3 = (math.nan, math.nan)
        e2 = abs(p2.precession_per_cycle_deg - m.precession_per_cycle_deg)
        if not m.step_std_deg < max(0.2 * e2, 1e-4):
            continue
        rows.append(
            (
                e2,
                dom.precession_error_deg,
                abs(p2.modulation_period_s - m.modulation_period_s),
                dom.modulation_period_error_s,
                abs(p1.precession_per_cycle_deg - m.precession_per_cycle_deg),
                dom.first_order_precession_error_deg,
                abs(p1.modulation_period_s - m.modulation_period_s),
                dom.first_order_modulation_period_error_s,
                *err3,
            )
        )
    return np.array(rows)


def summary(rows: np.ndarray) -> list[str]:
    """One line per quantity: coverage, share within 10x, median and 90th percentile ratio."""
    out = []
    names = ("second-order step", "second-order period", "first-order step", "first-order period")
    for k, name in enumerate(names):
        ratio = rows[:, 2 * k + 1] / rows[:, 2 * k]
        out.append(
            f"{name:20s} covered {np.mean(ratio >= 1):5.1%}  within 1-10x "
            f"{np.mean((ratio >= 1) & (ratio <= 10)):5.1%}  median estimate/error "
            f"{np.median(ratio):6.3g}  90th percentile {np.quantile(ratio, 0.9):6.3g}  "
            f"smallest {ratio.min():.3g}"
        )
    for k, name in ((0, "step"), (2, "period")):
        gain = rows[:, 8 + k // 2] / rows[:, k]
        out.append(
            f"third-order {name:7s} prediction: |error| / second order's: median "
            f"{np.nanmedian(gain):.3g}, 90th percentile {np.nanquantile(gain, 0.9):.3g}, "
            f"smaller on {np.nanmean(gain < 1):5.1%}"
        )
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=7, help="7: held out (2: calibration)")
    ap.add_argument("--states", type=int, default=120)
    args = ap.parse_args(argv)
    rows = study(args.seed, args.states)
    print(f"seed {args.seed}: {len(rows)} states")
    for line in summary(rows):
        print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
