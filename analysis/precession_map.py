"""Precession map: the step per modulation cycle over the scaled invariants (closed form).

Axes
----
* ``Jc = 2J/N`` in ``(-1, 1)`` - the paper's scaled angular momentum ``jc`` of the Q-equation
  (``J3/N3``); the ``J/N`` (``J_over_N``) of the sweeps is half of it.
  ``|Jc| = 1`` is circular conical swinging.
* ``h = H / H_max(Jc, N)`` in ``[-1, 1]``; ``h = +-1`` are the relative equilibria (``Q``
  constant). The accessible region is the rectangle ``(-1, 1) x [-1, 1]``.

``H_max``, :func:`scaled_invariants` and :func:`realise` live in the theory
(:mod:`swingspring_mj.theory._scaled`) and are re-exported here for the map's users.
Both are scale-free: the modulation equations are invariant under ``a -> s a, t -> t/s``, so
the step depends on ``(Jc, h)`` only, and the period is ``T = tau_T / (kappa sqrt(N))`` with a
dimensionless ``tau_T(Jc, h)`` (the second panel).

Value
-----
The colour is Lynch's Theta per modulation period,
:attr:`~swingspring_mj.ClosedFormSolution.precession_per_period` - exactly the change of the
azimuth of the instantaneous ellipse over one period of ``Q``, which is what
:func:`~swingspring_mj.measure_precession` measures between plateaus. Each grid point is
realised by envelopes with the given invariants (:func:`realise`; any realisation gives the
same reduced motion, hence the same value, which the tests check).

Branches and jumps
------------------
Theta is a rotation number: an angle defined modulo 180 degrees (the ellipse's axis), and not
a single-valued smooth function of the invariants. The map shows the principal value in
``(-90, 90]`` with a cyclic colour map (so -90 and +90 have the same colour) and finds:

* ``J = 0``: no precession; Theta is odd in ``J`` and *continuous* across ``J = 0`` (for
  ``H != 0``), so this is a zero contour, not a jump.
* ``H = 0``: Theta tends to +90 degrees from one side and -90 from the other (for ``J > 0``,
  ``H -> 0+`` gives +90): the orbit passes ever closer to a circular swing once per cycle, where
  the major axis turns by nearly 90 degrees, in the sense of the sign of ``H``. Modulo 180 the
  two limits agree; the principal value jumps by 180 degrees. On ``H = 0`` itself (rigid-body
  branch) the orbit passes *through* a circle, where the azimuth jumps by a right angle of
  undefined sense: the closed form reports 90 degrees. Theta is also odd in ``H``:
  ``(a, b, c) -> (i a, i b, c)`` maps ``H -> -H``
  and the motion onto its time reversal (``H`` is the Hamiltonian of the modulation equations),
  so every step is undone.
* ``(Jc, h) = (0, 0)``: the homoclinic orbit to purely vertical bouncing (period infinite,
  logarithmically). Followed continuously around this point counter-clockwise, Theta changes
  by -360 degrees (the rotation number ``Theta / 2 pi`` by -1): Hamiltonian monodromy (Dullin,
  Giacobbe & Cushman 2004), so no continuous branch exists on any region around it.
  :func:`monodromy_lift_change_deg` measures this on a small circle.

Cells with a neighbour differing by more than :data:`JUMP_THRESHOLD_DEG` (the two rows beside
``H = 0`` away from the origin, and the cells around the origin, where the grid cannot resolve
the field) are masked in the colour map and the contours; the lines and the point above are
drawn explicitly.

Spot checks
-----------
At ``K`` points the motion is run on MuJoCo (the paper's spring, envelope scale
``sqrt(N) = 0.015 m`` by default, :data:`CYCLES` closed-form periods, batched with
``simulate_mujoco``) and measured with :func:`measure_precession`; the full motion departs from
the averaged theory by a relative ``O(sqrt(N) / l)`` (about 0.1-0.3 degrees here; the stated
tolerance is :data:`SPOT_TOLERANCE_DEG`). With real-spring ``options``
(:class:`~swingspring_mj.core._spring_options.SpringOptions`) the spot checks run the real
spring from the same states while the map stays the point-mass closed form: the differences
then hold the real spring's effect (a coil or a finite bob detunes the paper's spring), and no
tolerance is claimed for them (``spot_tolerance_deg`` is ``None``).

Command line: ``swingspring precession-map`` (:mod:`swingspring_mj.cli.precession_map`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

import swingspring_mj as ss
from swingspring_mj._engines import check_run
from swingspring_mj.analysis._map_defaults import (
    DEFAULT_GRID,
    DEFAULT_SPOT_CHECKS,
    FORMATS,
    MAX_GRID,
    MAX_SPOT_CHECKS,
    QUICK_GRID,
    SPOT_SQRT_N_M,
    SPOT_TOLERANCE_DEG,
)
from swingspring_mj.analysis.study_amplitude import CYCLES, run_mujoco_batch, sample_dt_for
from swingspring_mj.core._errors import InputError, SwingSpringError
from swingspring_mj.theory._closed_form import ClosedFormSolution
from swingspring_mj.theory._scaled import h_max, realise, scaled_invariants

if TYPE_CHECKING:  # matplotlib is imported when drawing only (keeps the CLI start fast)
    from matplotlib.figure import Figure

    from swingspring_mj.core._spring_options import SpringOptions

__all__ = [
    "DEFAULT_GRID",
    "DEFAULT_SPOT_CHECKS",
    "FIGURE_NAME",
    "FORMATS",
    "JUMP_THRESHOLD_DEG",
    "MAX_GRID",
    "MAX_SPOT_CHECKS",
    "SPOT_SQRT_N_M",
    "SPOT_TOLERANCE_DEG",
    "TITLE",
    "PrecessionMapData",
    "SpotCheck",
    "cell_centres",
    "compute",
    "draw",
    "h_max",
    "jump_mask",
    "monodromy_lift_change_deg",
    "paper_point",
    "precession_at",
    "principal_deg",
    "realise",
    "scaled_invariants",
    "spot_check_points",
    "state_from_envelopes",
]

FIGURE_NAME = "precession_map"
TITLE = "Precession per modulation cycle over the scaled invariants (closed form)"
MAP_MODEL = (
    "the point-mass closed form (Lynch's Theta of the modulation equations), whatever spring "
    "the spot checks run"
)

JUMP_THRESHOLD_DEG = 60.0
"""Neighbouring cells differing by more than this are masked (a jump the grid cannot resolve)."""
MONODROMY_RADIUS = 0.05


# ----------------------------------------------------------------------------- invariants
def principal_deg(theta_deg):
    """Angles (degrees) reduced modulo 180 into ``(-90, 90]``."""
    t = np.asarray(theta_deg, dtype=float)
    return 90.0 - np.mod(90.0 - t, 180.0)


def precession_at(jc: float, h: float, **realisation) -> tuple[float, float, str]:
    """Closed-form step (degrees, principal value), scaled period ``kappa sqrt(N) T``, branch.

    Computed at ``N = 1``, ``kappa = 1`` (the answer is scale-free); ``realisation`` is passed
    to :func:`realise`.
    """
    sol = ClosedFormSolution(realise(jc, h, 1.0, **realisation), 1.0)
    step = float(principal_deg(math.degrees(sol.precession_per_period)))
    return step, float(sol.period_s), sol.kind


def paper_point(
    state: ss.InitialState = ss.PAPER_STATE, params: ss.SpringParams = ss.PAPER_PARAMS
) -> tuple[float, float]:
    """``(Jc, h)`` of a physical state (the paper's: ``(0.03040, 0.13761)``)."""
    return scaled_invariants(ss.theory.envelopes_from_state(state.pos, state.vel, params.omega_R))


def cell_centres(n: int) -> np.ndarray:
    """``n`` cell centres in ``(-1, 1)``: ``-1 + (i + 1/2) 2/n``, exactly antisymmetric."""
    c = -1.0 + (np.arange(n) + 0.5) * (2.0 / n)
    return 0.5 * (c - c[::-1])


def jump_mask(theta_deg: np.ndarray, threshold_deg: float = JUMP_THRESHOLD_DEG) -> np.ndarray:
    """Cells (shape of ``theta_deg``, (ny, nx)) with a neighbour differing by > ``threshold``.

    Non-finite cells are masked too.
    """
    t = np.asarray(theta_deg, dtype=float)
    mask = ~np.isfinite(t)
    with np.errstate(invalid="ignore"):
        dx = np.abs(np.diff(t, axis=1)) > threshold_deg
        dy = np.abs(np.diff(t, axis=0)) > threshold_deg
    mask[:, :-1] |= dx
    mask[:, 1:] |= dx
    mask[:-1, :] |= dy
    mask[1:, :] |= dy
    return mask


def monodromy_lift_change_deg(radius: float = MONODROMY_RADIUS, n: int = 72) -> float:
    """Change of Theta followed continuously (mod 180) once round ``(0, 0)``, counter-clockwise.

    The circle ``(Jc, h) = r (cos a, sin a)`` is sampled at ``a = 2 pi (k + 1/2)/n`` (so no
    sample lies on ``H = 0``); consecutive values are unwrapped with period 180 degrees.
    """
    angles = 2.0 * math.pi * (np.arange(n + 1) + 0.5) / n
    vals = np.array([precession_at(radius * math.cos(a), radius * math.sin(a))[0] for a in angles])
    lift = np.unwrap(vals, period=180.0)
    return float(lift[-1] - lift[0])


# ----------------------------------------------------------------------------- spot checks
def spot_check_points(k: int) -> list[tuple[float, float]]:
    """``k`` deterministic points ``(Jc, h)`` spread over the map, away from the jumps.

    ``|Jc|`` in [0.1, 0.7] and ``|h|`` in [0.2, 0.8] (modulation deep enough to measure, not
    near-circular, not near ``H = 0``), filled by the additive recurrence of the plastic number
    (a low-discrepancy sequence), quadrants taken in turn.
    """
    if k < 0:
        raise InputError(f"the number of spot checks must be >= 0, not {k}")
    g = 1.32471795724474602596
    alpha = (1.0 / g, 1.0 / g**2)
    signs = ((1, 1), (-1, 1), (1, -1), (-1, -1))
    out = []
    for i in range(k):
        u = (0.5 + alpha[0] * (i + 1)) % 1.0
        v = (0.5 + alpha[1] * (i + 1)) % 1.0
        sx, sy = signs[i % 4]
        out.append((sx * (0.1 + 0.6 * u), sy * (0.2 + 0.6 * v)))
    return out


def state_from_envelopes(env, params: ss.SpringParams) -> ss.InitialState:
    """The physical state at ``t = 0`` of envelopes ``(a, b, c)`` (m): ``x = Re a``,
    ``xdot = -omega_R Im a`` and likewise (``2 omega_R`` for ``c``)."""
    env = np.asarray(env, dtype=complex)
    freq = np.array([1.0, 1.0, 2.0]) * params.omega_R
    return ss.InitialState(tuple(env.real), tuple(-freq * env.imag))


@dataclass(frozen=True)
class SpotCheck:
    """One MuJoCo run against the closed form at ``(jc, h)``.

    ``ic`` the initial state (m, m/s); ``theory_deg`` / ``theory_period_s`` the closed form;
    ``mujoco_deg`` / ``mujoco_period_s`` measured (NaN with ``error`` set if not measurable);
    ``difference_deg`` = mujoco - theory, reduced into (-90, 90].
    """

    jc: float
    h: float
    sqrt_N_m: float
    ic: tuple[float, ...]
    duration_s: float
    theory_deg: float
    theory_period_s: float
    mujoco_deg: float
    mujoco_period_s: float
    difference_deg: float
    error: str | None

    def as_dict(self) -> dict:
        return {
            "Jc": self.jc,
            "h": self.h,
            "sqrt_N_m": self.sqrt_N_m,
            "ic": list(self.ic),
            "duration_s": self.duration_s,
            "theory_deg": self.theory_deg,
            "theory_period_s": self.theory_period_s,
            "mujoco_deg": None if math.isnan(self.mujoco_deg) else self.mujoco_deg,
            "mujoco_period_s": None if math.isnan(self.mujoco_period_s) else self.mujoco_period_s,
            "difference_deg": None if math.isnan(self.difference_deg) else self.difference_deg,
            "error": self.error,
        }


def run_spot_checks(
    points: Sequence[tuple[float, float]],
    *,
    sqrt_N: float = SPOT_SQRT_N_M,
    params: ss.SpringParams = ss.PAPER_PARAMS,
    cycles: float = CYCLES,
    options: SpringOptions | None = None,
    dt: float | None = None,
    progress: bool | None = None,
) -> tuple[SpotCheck, ...]:
    """MuJoCo runs at ``points`` ``(Jc, h)``, one after the other, with a progress line.

    ``options`` makes MuJoCo run the real spring
    (:class:`~swingspring_mj.core._spring_options.SpringOptions`: coil, finite bob, losses) from
    the same states; the theory stays the point-mass closed form of ``params``, so the
    differences then hold the real spring's effect (no tolerance applies to them). ``None`` or
    the default options: the paper's point mass. ``dt`` is MuJoCo's RK4 step, s (``None``: its
    default; a light coil in many segments needs a finer one). Every run is checked before any
    runs (:func:`~swingspring_mj.check_run`; for a real spring also its time step against the
    coil's fastest mode). ``progress``: the progress line of the runs on stderr (``None``: only
    on a terminal; ``True``: also elsewhere, as a line every 10 s;
    :class:`~swingspring_mj.analysis._progress.ProgressLine`). Each run has its
    own duration, so none shares a MuJoCo batch with another and running them one by one (to
    count them) costs nothing; each trajectory is the same in or out of a batch.
    """
    if not (math.isfinite(sqrt_N) and 0.0 < sqrt_N <= 0.1 * params.l):
        raise InputError(
            f"spot-check amplitude sqrt(N) = {sqrt_N!r} m must be in (0, 0.1 l] = "
            f"(0, {0.1 * params.l:g}] m, where the modulation theory applies",
            parameter="sqrt_N",
        )
    options = _real_spring(options, params, dt)
    jobs, theory = [], []
    for jc, h in points:
        env = realise(jc, h, sqrt_N**2)
        state = state_from_envelopes(env, params)
        sol = ss.theory.closed_form_solution(state, params)
        theory.append((float(principal_deg(math.degrees(sol.precession_per_period))), sol.period_s))
        jobs.append((state, params, cycles * sol.period_s))
    for state, _, duration in jobs:  # before any run
        sample_dt = sample_dt_for(duration)
        try:
            check_run(
                "mujoco",
                state,
                params,
                duration=duration,
                sample_dt=sample_dt,
                dt=dt,
                options=options,
            )
        except SwingSpringError as exc:
            if exc.parameter != "sample_dt":
                raise
            # the spot checks choose their sampling: the time step is what to change
            finer = [s for s in _ROUND_STEPS if s <= dt] or [_ROUND_STEPS[-1]]
            raise InputError(
                f"time step dt = {dt:g} s does not divide the spot checks' sample interval "
                f"{sample_dt:g} s (0.1 s for runs beyond 5000 s); give a time step that "
                f"divides it, e.g. {finer[0]:g} s",
                parameter="dt",
            ) from exc
    from swingspring_mj.analysis._progress import ProgressLine

    results = []
    simulated = sum(job[2] for job in jobs)
    desc = f"{len(jobs)} spot checks ({simulated:.0f} s of MuJoCo)"
    with ProgressLine(len(jobs), desc, unit="run", enabled=progress, log_every_s=10.0) as bar:
        for job in jobs:
            results += run_mujoco_batch([job], options=options, dt=dt)
            bar.update()
    out = []
    for (jc, h), (state, _, dur), (th, tp), m in zip(points, jobs, theory, results, strict=True):
        diff = float(principal_deg(m.step_deg - th)) if m.ok else math.nan
        out.append(
            SpotCheck(
                jc=float(jc),
                h=float(h),
                sqrt_N_m=float(sqrt_N),
                ic=tuple(state.as_array().tolist()),
                duration_s=float(dur),
                theory_deg=th,
                theory_period_s=float(tp),
                mujoco_deg=m.step_deg,
                mujoco_period_s=m.period_s,
                difference_deg=diff,
                error=m.error,
            )
        )
    return tuple(out)


_ROUND_STEPS = (0.0025, 0.002, 0.00125, 0.001, 0.000625, 0.0005, 0.0004, 0.00025, 0.0002, 1e-4)
"""Time steps that divide both sample intervals of the spot checks (0.05 and 0.1 s), s."""


def _real_spring(
    options: SpringOptions | None, params: ss.SpringParams, dt: float | None = None
) -> SpringOptions | None:
    """``options`` if they describe a real spring that can hang as ``params`` says and run at
    the time step ``dt`` (s; ``None``: the default, which a segmented coil fits to its fastest
    mode), checked before any run (the coil's rest length, the bob's size, the coil's fastest
    mode against a given ``dt``); ``None`` for the point mass."""
    if options is None:
        return None
    from swingspring_mj.core._spring_options import SpringOptions, segment_lengths

    if not isinstance(options, SpringOptions):
        raise InputError(
            f"options = {options!r}: give a SpringOptions (or None for the point mass)",
            parameter="options",
        )
    if options.is_point_mass:
        return None
    segment_lengths(params, options)  # refuses a coil that cannot hang, a bob too large
    if options.segments > 1 and dt is not None:  # the chain's fastest mode bounds a given step
        from swingspring_mj.core._model import build_model
        from swingspring_mj.core._spring_options import check_real_time_step

        check_real_time_step(
            build_model(params, options=options), dt, options, period_z=params.period_Z
        )
    return options


# ----------------------------------------------------------------------------- the map
@dataclass(frozen=True)
class PrecessionMapData:
    """The map on cell centres ``jc`` (nx,) x ``h`` (ny,); arrays are (ny, nx).

    ``theta_deg``: Lynch's Theta per period, principal value in (-90, 90], degrees.
    ``period_scaled``: ``kappa sqrt(N) T`` (dimensionless; ``inf`` at the homoclinic point).
    ``rigid_body``: cells exactly on ``H = 0``. ``mask``: cells not drawn (a neighbour differs
    by more than ``threshold_deg``, or non-finite, or on ``H = 0``). ``paper_jc, paper_h`` and
    ``paper_deg``: the paper's state. ``monodromy_deg``: the change of Theta's continuous lift
    round the origin (:func:`monodromy_lift_change_deg`). ``spot_checks``: MuJoCo runs.
    ``spring_options``: the real spring the spot checks ran (``None``: the paper's point mass);
    the map itself is always the point-mass closed form. ``spot_tolerance_deg``: the stated
    agreement of the point-mass spot checks (``None`` with a real spring: no tolerance is
    claimed for it).
    """

    jc: np.ndarray
    h: np.ndarray
    theta_deg: np.ndarray
    period_scaled: np.ndarray
    rigid_body: np.ndarray
    mask: np.ndarray
    threshold_deg: float
    paper_jc: float
    paper_h: float
    paper_deg: float
    monodromy_deg: float
    spot_checks: tuple[SpotCheck, ...]
    spot_tolerance_deg: float | None
    timings_s: dict[str, float] = field(default_factory=dict)
    spring_options: SpringOptions | None = None

    @property
    def spot_model(self) -> str:
        """What the spot checks ran, in words."""
        if self.spring_options is None:
            return "MuJoCo, the paper's point mass on a massless, lossless spring"
        return (
            f"MuJoCo, the real spring ({self.spring_options.describe()}); the theory is the "
            "point-mass closed form, so the differences hold the real spring's effect and no "
            "tolerance is claimed"
        )

    def summary(self) -> dict:
        """A JSON-ready description (without the grid arrays)."""
        checks = [s.as_dict() for s in self.spot_checks]
        diffs = [abs(s.difference_deg) for s in self.spot_checks if s.error is None]
        return {
            "grid": [int(self.h.size), int(self.jc.size)],
            "x_axis": "Jc = 2J/N (three-wave J3/N3), cell centres in (-1, 1)",
            "y_axis": "h = H / H_max(Jc, N), H_max = sqrt(N^3 f(Q*)/4), cell centres in (-1, 1)",
            "value": "Lynch's Theta per modulation period (closed form), deg, principal value "
            "in (-90, 90]",
            "theta_range_deg": [float(np.nanmin(self.theta_deg)), float(np.nanmax(self.theta_deg))],
            "masked_cells": int(self.mask.sum()),
            "jump_threshold_deg": self.threshold_deg,
            "jumps": {
                "H = 0": "principal value jumps by 180 deg (limits +-90 deg; circular passage)",
                "J = 0": "Theta = 0, continuous (no jump)",
                "J = H = 0": "homoclinic orbit, period infinite; monodromy",
            },
            "monodromy_lift_change_deg": self.monodromy_deg,
            "paper_point": {"Jc": self.paper_jc, "h": self.paper_h, "theta_deg": self.paper_deg},
            "map_model": MAP_MODEL,
            "spring_options": (
                None if self.spring_options is None else self.spring_options.as_dict()
            ),
            "spot_model": self.spot_model,
            "spot_checks": checks,
            "spot_tolerance_deg": self.spot_tolerance_deg,
            "spot_max_abs_difference_deg": max(diffs) if diffs else None,
            "spot_failures": sum(1 for s in self.spot_checks if s.error is not None),
            "timings_s": self.timings_s,
        }


def _check_counts(quick: bool, grid: int | None, spot_checks: int | None) -> tuple[int, int]:
    """``(grid, spot_checks)`` with the quick / full defaults, or a SwingSpringError."""
    if grid is None:
        grid = QUICK_GRID if quick else DEFAULT_GRID
    if (
        isinstance(grid, bool)
        or not isinstance(grid, (int, np.integer))
        or not 2 <= grid <= MAX_GRID
    ):
        raise InputError(
            f"grid = {grid!r} cells per axis: give an integer in 2..{MAX_GRID}", parameter="grid"
        )
    if spot_checks is None:
        spot_checks = DEFAULT_SPOT_CHECKS
    if not 0 <= spot_checks <= MAX_SPOT_CHECKS:
        raise InputError(
            f"spot checks = {spot_checks}: give 0..{MAX_SPOT_CHECKS}", parameter="spot_checks"
        )
    return grid, spot_checks


def _fill_map(
    xs: np.ndarray, ys: np.ndarray, symmetric: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(theta_deg, period_scaled, rigid_body)`` on the cells ``ys`` x ``xs``, shape (ny, nx).

    Theta is odd in J (mirror y -> -y) and odd in H (time reversal, module docstring); the
    period is even in both. With symmetric axes (and ``symmetric``) one quadrant is computed
    and mirrored (the tests compare against the full computation).
    """
    theta = np.full((ys.size, xs.size), np.nan)
    period = np.full_like(theta, np.nan)
    rigid = np.zeros(theta.shape, dtype=bool)
    mirror = symmetric and _is_symmetric(xs) and _is_symmetric(ys)
    rows = np.flatnonzero(ys >= 0) if mirror else np.arange(ys.size)
    cols = np.flatnonzero(xs >= 0) if mirror else np.arange(xs.size)
    for i in rows:
        for j in cols:
            theta[i, j], period[i, j], kind = precession_at(float(xs[j]), float(ys[i]))
            rigid[i, j] = kind != "elliptic"
    if mirror:
        for i in rows:
            for j in cols:
                for ii, jj, sign in (
                    (i, xs.size - 1 - j, -1.0),
                    (ys.size - 1 - i, j, -1.0),
                    (ys.size - 1 - i, xs.size - 1 - j, 1.0),
                ):
                    theta[ii, jj] = float(principal_deg(sign * theta[i, j]))
                    period[ii, jj] = period[i, j]
                    rigid[ii, jj] = rigid[i, j]
    return theta, period, rigid


def compute(
    quick: bool = False,
    *,
    grid: int | None = None,
    jc: Sequence[float] | None = None,
    h: Sequence[float] | None = None,
    spot_checks: int | None = None,
    sqrt_N: float = SPOT_SQRT_N_M,
    params: ss.SpringParams = ss.PAPER_PARAMS,
    threshold_deg: float = JUMP_THRESHOLD_DEG,
    symmetric: bool = True,
    options: SpringOptions | None = None,
    dt: float | None = None,
    progress: bool | None = None,
) -> PrecessionMapData:
    """Evaluate the map (and the spot checks, if asked for).

    Parameters
    ----------
    quick : bool
        32 x 32 cells instead of 100 x 100.
    grid : int, optional
        Cells per axis (cell centres, so no cell lies on ``H = 0`` or ``J = 0`` for even
        ``grid``).
    jc, h : sequence of float, optional
        Explicit axes instead of the cell centres (``|jc| < 1``, ``|h| <= 1``).
    spot_checks : int, optional
        Number of MuJoCo spot checks (default 0, none: each runs ``CYCLES`` modulation periods,
        about 490 s of MuJoCo time and 4 s of CPU).
    sqrt_N : float
        Envelope scale of the spot checks, m.
    params : SpringParams
        Spring of the spot checks (resonant).
    threshold_deg : float
        Cells with a neighbour differing by more than this are masked.
    symmetric : bool
        On axes symmetric about 0, compute the quadrant ``Jc >= 0, h >= 0`` only and fill the
        others by ``Theta(-Jc, h) = Theta(Jc, -h) = -Theta(Jc, h)`` (4x faster).
    options : SpringOptions, optional
        The real spring of the spot checks (:func:`run_spot_checks`); the map stays the
        point-mass closed form. ``None`` (or the default options): the paper's point mass.
    dt : float, optional
        MuJoCo's RK4 step of the spot checks, s (its default when ``None``).
    progress : bool, optional
        The spot checks' progress line on stderr (``None``: only on a terminal; ``True``: also
        elsewhere, a line every 10 s; ``False``: none).
    """
    grid, spot_checks = _check_counts(quick, grid, spot_checks)
    if spot_checks:
        options = _real_spring(options, params, dt)  # before any work
    else:
        options = _real_spring(options, params)
    xs = cell_centres(grid) if jc is None else np.asarray(jc, dtype=float)
    ys = cell_centres(grid) if h is None else np.asarray(h, dtype=float)
    timings: dict[str, float] = {}

    t0 = time.perf_counter()
    theta, period, rigid = _fill_map(xs, ys, symmetric)
    timings["map"] = time.perf_counter() - t0
    mask = jump_mask(theta, threshold_deg) | rigid | ~np.isfinite(period)

    t0 = time.perf_counter()
    pjc, ph = paper_point(ss.PAPER_STATE, ss.PAPER_PARAMS)
    pdeg = precession_at(pjc, ph)[0]
    mono = monodromy_lift_change_deg()
    timings["paper point and monodromy"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    checks = (
        run_spot_checks(
            spot_check_points(spot_checks),
            sqrt_N=sqrt_N,
            params=params,
            options=options,
            dt=dt,
            progress=progress,
        )
        if spot_checks
        else ()
    )
    timings["spot checks"] = time.perf_counter() - t0
    return PrecessionMapData(
        jc=xs,
        h=ys,
        theta_deg=theta,
        period_scaled=period,
        rigid_body=rigid,
        mask=mask,
        threshold_deg=float(threshold_deg),
        paper_jc=pjc,
        paper_h=ph,
        paper_deg=pdeg,
        monodromy_deg=mono,
        spot_checks=checks,
        spot_tolerance_deg=SPOT_TOLERANCE_DEG if options is None else None,
        timings_s=timings,
        spring_options=options,
    )


# ----------------------------------------------------------------------------- drawing
_BOX = {"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.75}


def _is_symmetric(c: np.ndarray) -> bool:
    return bool(np.array_equal(c, -c[::-1]))


def _edges(c: np.ndarray) -> np.ndarray:
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])


def _features(ax, data: PrecessionMapData) -> None:
    ax.axhline(0.0, color="k", ls="--", lw=1.0)
    ax.axvline(0.0, color="k", ls=":", lw=0.9)
    ax.plot([0.0], [0.0], "*", color="gold", mec="k", ms=13, zorder=5)
    ax.plot([data.paper_jc], [data.paper_h], "D", color="white", mec="k", ms=6, zorder=5)
    ax.set_xlim(-1, 1)
    ax.set_ylim(-1, 1)
    ax.set_xlabel("scaled angular momentum Jc = 2J/N")
    ax.set_ylabel("scaled energy h = H / H_max(Jc)")


def _draw_theta(fig: Figure, ax, data: PrecessionMapData) -> None:
    """Left panel: Theta per cycle (masked jumps), its contours, the features, the spot checks."""
    xe, ye = _edges(data.jc), _edges(data.h)
    theta = np.ma.array(data.theta_deg, mask=data.mask)
    mesh = ax.pcolormesh(xe, ye, theta, cmap="twilight_shifted", vmin=-90, vmax=90, shading="flat")
    cb = fig.colorbar(mesh, ax=ax, ticks=np.arange(-90, 91, 30))
    cb.set_label("precession per modulation cycle Θ (deg, mod 180, in (−90, 90])")
    if data.jc.size >= 3 and data.h.size >= 3:
        cs = ax.contour(
            data.jc,
            data.h,
            theta,
            levels=np.arange(-75, 76, 15),
            colors="k",
            linewidths=0.5,
        )
        ax.clabel(cs, fmt="%d°", fontsize=7)
    _features(ax, data)
    n_masked = int(data.mask.sum())
    if not data.spot_checks:
        spots = "the closed form alone (no MuJoCo spot checks)"
    elif data.spring_options is None:
        spots = "spot checks: MuJoCo value (MuJoCo − theory)"
    else:
        spots = "spot checks: real-spring MuJoCo value (real spring − point-mass theory)"
    ax.set_title(
        f"Θ per cycle; {n_masked} cells masked (jump > {data.threshold_deg:g}° to a "
        f"neighbour)\n{spots}",
        fontsize=9.5,
    )
    _annotate_theta(ax, data)


def _annotate_theta(ax, data: PrecessionMapData) -> None:
    """The labels of the jumps, the homoclinic point, the paper's case and the spot checks."""
    ax.text(
        0.8,
        0.045,
        "H = 0: Θ jumps ±90° → ∓90°",
        fontsize=7.5,
        ha="center",
        bbox=_BOX,
        transform=ax.get_yaxis_transform(),
    )
    ax.text(0.02, -0.9, "J = 0:\nΘ = 0", fontsize=7.5, bbox=_BOX)
    ax.annotate(
        f"J = H = 0: homoclinic, T → ∞\nmonodromy: Θ lift {data.monodromy_deg:+.0f}° round it",
        (0.0, 0.0),
        xytext=(-0.95, 0.55),
        fontsize=7.5,
        arrowprops={"arrowstyle": "->", "lw": 0.7},
        bbox={"boxstyle": "round", "fc": "white", "alpha": 0.8},
    )
    ax.annotate(
        f"paper's case {data.paper_deg:.4f}°",
        (data.paper_jc, data.paper_h),
        xytext=(0.12, -0.2),
        fontsize=7.5,
        arrowprops={"arrowstyle": "-", "lw": 0.6},
        bbox=_BOX,
    )
    for s in data.spot_checks:
        ok = s.error is None
        ax.plot([s.jc], [s.h], "o" if ok else "x", color="k", mfc="white", ms=6, zorder=6)
        label = f"{s.mujoco_deg:.1f}° ({s.difference_deg:+.2f})" if ok else "failed"
        ax.annotate(
            label,
            (s.jc, s.h),
            xytext=(4, 4),
            textcoords="offset points",
            fontsize=6.5,
            zorder=6,
            bbox=_BOX,
        )


def _draw_period(fig: Figure, ax, data: PrecessionMapData) -> None:
    """Right panel: the scaled modulation period ``kappa sqrt(N) T`` and its contours."""
    from matplotlib.colors import Normalize

    xe, ye = _edges(data.jc), _edges(data.h)
    per = np.ma.array(data.period_scaled, mask=~np.isfinite(data.period_scaled))
    finite = per.compressed()
    norm = Normalize(vmin=float(finite.min()), vmax=float(finite.max())) if finite.size else None
    mesh2 = ax.pcolormesh(xe, ye, per, cmap="viridis", norm=norm, shading="flat")
    cb2 = fig.colorbar(mesh2, ax=ax)
    cb2.set_label("modulation period × κ√N (dimensionless)")
    if data.jc.size >= 3 and data.h.size >= 3 and finite.size:
        levels = np.geomspace(finite.min() * 1.02, finite.max() / 1.02, 9)
        cs2 = ax.contour(data.jc, data.h, per, levels=levels, colors="w", linewidths=0.5)
        ax.clabel(cs2, fmt="%.1f", fontsize=7)
    _features(ax, data)
    ax.set_title("modulation period (diverges at J = H = 0)\nT = value / (κ √N)", fontsize=9.5)


def draw(data: PrecessionMapData, fig: Figure | None = None) -> Figure:
    """Draw the map (Theta per cycle, the scaled period) on a new (or the given) Figure."""
    from swingspring_mj.analysis._style import new_figure, style

    with style():
        fig = new_figure(13.0, 6.2, fig)
        a1, a2 = fig.subplots(1, 2)
        _draw_theta(fig, a1, data)
        _draw_period(fig, a2, data)
        fig.suptitle(TITLE)
    return fig
