"""Study: precession per cycle and modulation period against the angular momentum, fixed N.

A one-parameter family through the paper's state at fixed ``N = |a|^2 + |b|^2 + 4|c|^2``
(the averaged energy ``m omega_R^2 N / 2``): the vertical state ``z0, zdot0`` and the horizontal
amplitude ``h^2 = |a|^2 + |b|^2`` are kept, and ``h`` is shared between a swing along ``x`` and
a ``y`` velocity,

    x0 = h cos(theta),  y0 = 0,  vx0 = 0,  vy0 = omega_R h sin(theta),

so ``J = Im{a b*} = h^2 sin(2 theta) / 2`` runs from ``-h^2/2`` to ``+h^2/2`` (a circular
swing) and ``H = Re{(a^2 + b^2) c*} = h^2 cos(2 theta) z0`` (for the paper's ``zdot0 = 0``).
The paper's state is the member ``theta = arctan(vy0 / (omega_R x0))``, ``J/N = 0.0152``.

Physics the figure shows (closed form, confirmed by every engine):

* ``J = 0`` (planar swing) gives no precession; the step is odd in ``J`` (mirror ``y -> -y``).
* The step grows from 0 to 90 degrees as ``J/N`` goes to its circular limit, where
  ``H -> 0``: the motion passes ever closer to a circular (conical) swing once per cycle, where
  the ellipse's major axis turns by nearly 90 degrees. At the limit itself (``H = 0``, a
  circle) the azimuth is undefined; the closed form reports 0 there.
* The period barely changes (167.5 s at ``J = 0`` to 166.2 s near the circular limit).

The full energy of the family is not exactly constant (the cubic term ``lambda (x^2+y^2) z / 2``
differs between members); ``energy_J`` records it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from matplotlib.figure import Figure

import swingspring_mj as ss
from swingspring_mj.analysis._style import new_figure, style
from swingspring_mj.analysis.study_amplitude import ENGINES
from swingspring_mj.analysis.study_runs import (
    CYCLES,
    Table,
    closed_form_columns,
    run_jobs,
    run_mujoco_batch,
)
from swingspring_mj.core._errors import InputError
from swingspring_mj.core._state import j_over_n_limit, state_with_j_over_n

__all__ = [
    "FIGURE_NAME",
    "TITLE",
    "AngularMomentumData",
    "compute",
    "draw",
    "j_over_n_limit",
    "state_with_j_over_n",
]

FIGURE_NAME = "study_angular_momentum"
TITLE = "Precession per cycle and modulation period against the angular momentum (fixed N)"

FULL_FRACTIONS = tuple(float(v) for v in np.linspace(-0.98, 0.98, 13))
"""Full study: ``J/N`` as these fractions of the circular limit, plus the paper's point."""
QUICK_FRACTIONS = (0.0,)
"""Quick study: ``J = 0`` plus the paper's point."""
THEORY_POINTS = 401


@dataclass(frozen=True)
class AngularMomentumData:
    """Per member (shape (n,), sorted by ``J/N``): measured steps (deg) and periods (s).

    ``j_over_n`` is ``J/N``; ``states`` (n, 6) the initial states; ``energy_J`` their full
    energy relative to rest (J). ``step_deg[engine]``, ``period_s[engine]``,
    ``errors[engine]`` for ``mujoco``, ``cubic``, ``modulation``. ``theory_*`` is the closed
    form on a dense grid of ``J/N`` strictly inside the circular limits; ``closed_form_*`` the
    closed form at the members. ``paper_index`` is the paper's state.
    """

    j_over_n: np.ndarray
    j_over_n_limit: float
    N_m2: float
    states: np.ndarray
    energy_J: np.ndarray
    duration_s: np.ndarray
    step_deg: dict[str, np.ndarray]
    step_std_deg: dict[str, np.ndarray]
    period_s: dict[str, np.ndarray]
    errors: dict[str, tuple[str | None, ...]]
    closed_form_step_deg: np.ndarray
    closed_form_period_s: np.ndarray
    theory_j_over_n: np.ndarray
    theory_step_deg: np.ndarray
    theory_period_s: np.ndarray
    paper_index: int
    timings_s: dict[str, float] = field(default_factory=dict)


def compute(
    quick: bool = False,
    *,
    fractions: Sequence[float] | None = None,
    state: ss.InitialState = ss.PAPER_STATE,
    params: ss.SpringParams = ss.PAPER_PARAMS,
    cycles: float = CYCLES,
    mujoco_all: bool | None = None,
) -> AngularMomentumData:
    """Run the angular-momentum study.

    Parameters
    ----------
    quick : bool
        ``J = 0`` and the paper's state, MuJoCo on the paper's state only (one ~450 s run,
        shared with the other studies), instead of 13 members from -0.98 to 0.98 of the
        circular limit plus the paper's state, all on MuJoCo.
    fractions : sequence of float, optional
        Members as fractions of the circular limit of ``|J/N|`` (in ``[-1, 1]``); the paper's
        state is always added.
    mujoco_all : bool, optional
        Run MuJoCo on every member (default unless ``quick``) or on the paper's state only.
    """
    fractions = QUICK_FRACTIONS if (fractions is None and quick) else fractions
    fractions = FULL_FRACTIONS if fractions is None else tuple(fractions)
    if any(not (-1.0 <= f <= 1.0) for f in fractions):
        raise InputError("fractions of the circular limit must lie in [-1, 1]")
    if not np.any(state.as_array()):
        raise InputError("the base state is at rest: N = 0")
    limit = j_over_n_limit(state, params)
    env0 = ss.theory.envelopes_from_state(state.pos, state.vel, params.omega_R)
    inv0 = ss.theory.invariants(env0)
    paper_j = float(inv0.J / inv0.N)
    members: dict[float, ss.InitialState] = {}
    for f in fractions:
        members[f * limit] = state_with_j_over_n(state, params, f * limit)
    members[paper_j] = state  # the base state itself, bit for bit (shares cached runs)
    j = np.array(sorted(members))
    states = [members[v] for v in j]
    n = j.size
    timings: dict[str, float] = {}

    t0 = time.perf_counter()
    cf_step, cf_period, _ = closed_form_columns(states, params)
    # uniform in the polarisation angle theta (J ~ sin 2 theta), to resolve the steep approach
    # to +-90 degrees at the circular limits
    tj = limit * np.sin(np.linspace(-0.5 * math.pi, 0.5 * math.pi, THEORY_POINTS)[1:-1])
    members_th = [state_with_j_over_n(state, params, float(v)) for v in tj]
    th_step, th_period, _ = closed_form_columns(members_th, params)
    timings["closed-form"] = time.perf_counter() - t0
    duration = cycles * cf_period

    jobs = [(st, params, float(d)) for st, d in zip(states, duration, strict=True)]
    table = Table(n, ENGINES)
    for engine in ("cubic", "modulation"):
        t0 = time.perf_counter()
        table.put(engine, range(n), [r.measurement for r in run_jobs(engine, jobs)])
        timings[engine] = time.perf_counter() - t0
    t0 = time.perf_counter()
    if mujoco_all is None:
        mujoco_all = not quick
    paper_index = int(np.flatnonzero(j == paper_j)[0])
    run_mj = list(range(n)) if mujoco_all else [paper_index]
    skipped = [i for i in range(n) if i not in run_mj]
    table.not_run("mujoco", skipped, "not run (quick study: MuJoCo on the paper's state only)")
    table.put("mujoco", run_mj, run_mujoco_batch([jobs[i] for i in run_mj]))
    timings["mujoco"] = time.perf_counter() - t0

    arr = np.array([st.as_array() for st in states])
    energy = ss.full_energy(arr[:, :3], arr[:, 3:], params)
    return AngularMomentumData(
        j_over_n=j,
        j_over_n_limit=limit,
        N_m2=float(inv0.N),
        states=arr,
        energy_J=np.asarray(energy, dtype=float),
        duration_s=duration,
        step_deg=table.step,
        step_std_deg=table.std,
        period_s=table.period,
        errors=table.errors,
        closed_form_step_deg=cf_step,
        closed_form_period_s=cf_period,
        theory_j_over_n=tj,
        theory_step_deg=th_step,
        theory_period_s=th_period,
        paper_index=paper_index,
        timings_s=timings,
    )


_COLOURS = {"mujoco": "C3", "cubic": "C0", "modulation": "C2"}
_MARKERS = {"mujoco": "o", "cubic": "s", "modulation": "^"}


def draw(data: AngularMomentumData, fig: Figure | None = None) -> Figure:
    with style():
        fig = new_figure(11.0, 4.6, fig)
        a1, a2 = fig.subplots(1, 2)
        a1.plot(data.theory_j_over_n, data.theory_step_deg, "k-", lw=1.0, label="closed form")
        a2.plot(data.theory_j_over_n, data.theory_period_s, "k-", lw=1.0, label="closed form")
        for e in ENGINES:
            ok = np.isfinite(data.step_deg[e])
            a1.plot(
                data.j_over_n[ok],
                data.step_deg[e][ok],
                _MARKERS[e],
                color=_COLOURS[e],
                mfc="none",
                ms=5,
                label=e,
            )
            ok = np.isfinite(data.period_s[e])
            a2.plot(
                data.j_over_n[ok],
                data.period_s[e][ok],
                _MARKERS[e],
                color=_COLOURS[e],
                mfc="none",
                ms=5,
                label=e,
            )
        p = data.paper_index
        a1.annotate(
            f"paper's state\n{data.step_deg['mujoco'][p]:.2f}° (mujoco)",
            (data.j_over_n[p], data.closed_form_step_deg[p]),
            xytext=(10, -28),
            textcoords="offset points",
            fontsize=8,
            arrowprops={"arrowstyle": "-", "lw": 0.6},
        )
        for ax in (a1, a2):
            for side in (-1.0, 1.0):
                ax.axvline(side * data.j_over_n_limit, color="0.6", ls=":", lw=0.8)
            ax.set_xlabel(
                f"angular momentum J/N (fixed N = {data.N_m2:.4g} m², circular limit ±"
                f"{data.j_over_n_limit:.4f})"
            )
            ax.legend(loc="best", fontsize=8)
        a1.axhline(0.0, color="0.8", lw=0.6, zorder=0)
        a1.set_ylabel("precession per modulation cycle (deg)")
        a1.set_title("J = 0: no precession; circular limit (H → 0): ±90°")
        a2.set_ylabel("modulation period (s)")
        a2.set_title("modulation period")
        fig.suptitle(TITLE)
    return fig
