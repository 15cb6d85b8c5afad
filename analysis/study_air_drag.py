"""Study: a swinging spring in air - how many precession steps does a demonstration show?

A lecture-demonstration spring: stiffness ``k = 4 pi^2 N/m``, unstretched length 0.75 m,
``g = 9.81 m/s^2``, a sphere bob of radius 3 cm whose mass is tuned to the 2:1:1 resonance by
:func:`~swingspring_mj.core._tune.tune` (its real inertia included), a light coil (20 g, two
segments), standard air (MuJoCo's ellipsoid fluid model on the bob and coil) and optionally the
coil's internal damping (two runs: air alone, and air with ``--damping``, default 0.01 N s/m,
a bounce quality factor of ~600 typical of a steel coil). It starts from the paper's state
scaled up to demonstration amplitudes
(``--scale``, default 5: a 3 cm swing and a 6 cm bounce) and runs until the steps have gone.

Measured over time: the steps of the swing plane (plateau to plateau, conic-fit azimuth), the
modulation period (plateau spacing), and the invariants of the envelopes scaled to what a decay
that keeps the motion's shape would leave constant: ``N / N0`` (the energy of the swing in
amplitude^2), ``J / N`` and ``H / N^{3/2}`` (both constant for a uniform decay).

Each run is a sweep point with the real-spring keys (``spring_mass``, ``segments``,
``bob_radius``, ``air``, ``damping``), run and measured by the sweep's runner
(:func:`~swingspring_mj.analysis.sweep.chunk.run_points`) in this process, one after the other,
each a MuJoCo batch of one state on one thread (as the runner runs it anywhere). Not as chunks
on the sweep's process pool: the study needs each run's whole trajectory - the envelopes'
invariants and the energy at every sample, the plateau times and the steps of its precession -
and a chunk returns only the summary numbers of its runs; the two runs (air alone, air and
damping) are all there is to spread, and they differ in their coil, so they share no batch.

Run: ``python -m swingspring_mj.analysis.study_air_drag [--quick] [--scale S] [--damping NS_PER_M]
[--duration S] [--out DIR]``; writes ``air_drag.png`` and prints the steps and a summary.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from swingspring_mj.analysis.sweep.chunk import run_points
from swingspring_mj.core._envelopes import envelopes_from_state, invariants
from swingspring_mj.core._errors import InputError
from swingspring_mj.core._spring_options import SpringOptions
from swingspring_mj.core._state import PAPER_STATE
from swingspring_mj.core._tune import small_oscillations, tune

from ._style import DPI, new_figure, style
from .study_runs import point

__all__ = ["FIGURE_NAME", "AirDragData", "compute", "draw", "half_time_s", "main"]

FIGURE_NAME = "air_drag.png"
K, L0, G = 4.0 * math.pi**2, 0.75, 9.81
BOB_RADIUS = 0.03
SPRING_MASS, SEGMENTS = 0.02, 2
DEMO_S = 600.0
"""A demonstration's length: ten minutes of a lecture."""
SAMPLE_DT = 0.05
"""Output interval, s."""


@dataclass(frozen=True)
class AirDragData:
    t: NDArray[np.float64]
    n_scaled: NDArray[np.float64]
    j_scaled: NDArray[np.float64]
    h_scaled: NDArray[np.float64]
    energy: NDArray[np.float64]
    plateau_times_s: NDArray[np.float64]
    steps_deg: NDArray[np.float64]
    bob_mass_kg: float
    swing_hz: float
    bounce_hz: float
    duration: float
    scale: float
    damping: float


def _smooth(u: NDArray, width: int) -> NDArray:
    if width <= 1:
        return u
    kernel = np.ones(width) / width
    out = np.convolve(u, kernel, mode="same")
    out[: width // 2] = np.nan  # the window leaves the series: no mean there
    out[len(out) - width // 2 :] = np.nan
    return out


def compute(
    *,
    scale: float = 5.0,
    damping: float = 0.0,
    duration: float = 3000.0,
    dt: float = 0.00125,
    stiffness: float = K,
    rest_length: float = L0,
    spring_mass: float = SPRING_MASS,
    segments: int = SEGMENTS,
    bob_radius: float = BOB_RADIUS,
    gravity: float = G,
) -> AirDragData:
    """One run of the tuned demonstration spring in standard air (coil damping ``damping``
    N s/m), the paper's state times ``scale``, for ``duration`` s at MuJoCo's step ``dt`` s;
    its invariants over time (two-period means) and its steps. The spring (stiffness N/m,
    rest length m, coil mass kg and segments, sphere bob radius m, gravity m/s^2) defaults to
    the study's demonstration spring; another coil (``analysis/monodromy_lab.py``) gets its
    own bob mass tuned the same way."""
    res = tune(
        stiffness_n_per_m=stiffness,
        rest_length_m=rest_length,
        spring_mass_kg=spring_mass,
        segments=segments,
        bob_radius_m=bob_radius,
        gravity_m_s2=gravity,
    )
    params = res.params()
    opts = SpringOptions.with_standard_air(
        spring_mass_kg=spring_mass,
        segments=segments,
        bob_radius_m=bob_radius,
        damping_ns_per_m=damping,
    )
    modes = small_oscillations(params, opts)
    state = PAPER_STATE.scaled(scale)
    p = point(0, state, params, duration, sample_dt=SAMPLE_DT, dt=dt, options=opts)
    (run,) = run_points([p], ["mujoco"], nthread=None)
    if run.trajectory is None:
        raise InputError(f"the air-drag study's {run.status}")
    tr = run.trajectory
    env = envelopes_from_state(tr.pos, tr.vel, modes.swing_rad_s, tr.t)
    inv = invariants(env)
    width = round(2.0 * (2 * math.pi / modes.swing_rad_s) / float(tr.t[1] - tr.t[0]))
    n = _smooth(np.asarray(inv.N), width)
    j = _smooth(np.asarray(inv.J), width)
    h = _smooth(np.asarray(inv.H), width)
    if run.result is not None:  # measured by the runner (None: no step could be measured)
        plateaus, steps = run.result.plateau_times_s, run.result.steps_deg
    else:
        plateaus, steps = np.array([]), np.array([])
    return AirDragData(
        t=tr.t,
        n_scaled=n / n[width],
        j_scaled=(j / n) / (j[width] / n[width]),
        h_scaled=(h / n**1.5) / (h[width] / n[width] ** 1.5),
        energy=tr.energy,
        plateau_times_s=np.asarray(plateaus),
        steps_deg=np.asarray(steps),
        bob_mass_kg=res.bob_mass_kg,
        swing_hz=modes.swing_hz,
        bounce_hz=modes.bounce_hz,
        duration=duration,
        scale=scale,
        damping=damping,
    )


def half_time_s(data: AirDragData) -> float:
    """When the swing energy ``N`` (the two-period mean of the envelopes') has fallen to half
    its start, s (linear interpolation; NaN if it never does within the run)."""
    n = data.n_scaled
    below = np.flatnonzero(np.isfinite(n) & (n <= 0.5))
    if below.size == 0:
        return math.nan
    i = int(below[0])
    return float(np.interp(0.5, [n[i], n[i - 1]], [data.t[i], data.t[i - 1]]))


def summary(data: AirDragData) -> str:
    lines = [
        f"bob {data.bob_mass_kg:.4f} kg (sphere r = {BOB_RADIUS} m), swing {data.swing_hz:.4f} "
        f"Hz, bounce {data.bounce_hz:.4f} Hz; paper state x {data.scale:g}; damping "
        f"{data.damping:g} N s/m; standard air",
        f"{'step':>4}{'at s':>10}{'step deg':>10}{'period s':>10}{'N/N0':>8}",
    ]
    times = data.plateau_times_s
    for i, step in enumerate(data.steps_deg):
        t_end = times[i + 1]
        n_at = float(np.interp(t_end, data.t, data.n_scaled))
        lines.append(
            f"{i + 1:>4}{t_end:>10.1f}{step:>10.2f}{times[i + 1] - times[i]:>10.1f}{n_at:>8.3f}"
        )
    in_demo = int(np.sum(times[1:] <= DEMO_S)) if times.size > 1 else 0
    half = half_time_s(data)
    lines.append(
        f"{data.steps_deg.size} steps in {data.duration:g} s; {in_demo} within a {DEMO_S:g} s "
        f"demonstration; N (swing energy) halves after ~{half:.0f} s; energy "
        f"{data.energy[-1] / data.energy[0]:.3f} of the start at the end"
    )
    return "\n".join(lines)


def draw(cases: list[AirDragData], fig: Figure | None = None) -> Figure:
    with style():
        fig = new_figure(11.0, 3.6 * len(cases), fig)
        grid = fig.subplots(len(cases), 2, squeeze=False)
        for (ax1, ax2), data in zip(grid, cases, strict=True):
            _draw_case(ax1, ax2, data)
        fig.suptitle("A tuned demonstration spring decaying in standard air")
    return fig


def _draw_case(ax1, ax2, data: AirDragData) -> None:
    ax1.plot(data.t, data.n_scaled, label="$N/N_0$")
    ax1.plot(data.t, data.j_scaled, label="$(J/N)$ scaled")
    ax1.plot(data.t, data.h_scaled, label="$(H/N^{3/2})$ scaled")
    ax1.plot(data.t, data.energy / data.energy[0], "k:", lw=0.8, label="$E/E_0$")
    ax1.set_xlabel("time (s)")
    ax1.set_title(
        f"invariants of the envelopes (2-period mean); coil damping {data.damping:g} N s/m",
        fontsize=9.5,
    )
    ax1.legend()
    times = data.plateau_times_s
    if data.steps_deg.size:
        ax2.plot(times[1:], data.steps_deg, "o-", label="step (deg)")
        ax2.set_ylabel("precession step (deg)")
        ax3 = ax2.twinx()
        ax3.plot(times[1:], np.diff(times), "s--", color="C1", label="period (s)")
        ax3.set_ylabel("modulation period (s)", color="C1")
    ax2.axvline(DEMO_S, color="0.5", ls=":", lw=0.8)
    ax2.set_xlabel("time (s)")
    ax2.set_title("steps and modulation period", fontsize=9.5)


def main(argv: list[str] | None = None) -> int:
    from swingspring_mj.analysis._headless import save_figure

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="1000 s instead of 3000 s")
    parser.add_argument("--scale", type=float, default=5.0, help="paper state x this")
    parser.add_argument(
        "--damping",
        type=float,
        default=0.01,
        help="coil damping of the second run, N s/m (default 0.01: a bounce Q of ~600)",
    )
    parser.add_argument("--duration", type=float, default=None, help="run length, s")
    parser.add_argument("--out", type=Path, default=Path("docs"), help="figure folder")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    duration = args.duration or (1000.0 if args.quick else 3000.0)
    cases = []
    for damping in (0.0, args.damping):
        data = compute(scale=args.scale, damping=damping, duration=duration)
        print(summary(data))
        cases.append(data)
    (path,) = save_figure(draw(cases), args.out / Path(FIGURE_NAME).stem, dpi=DPI)
    print(f"wrote {path} in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
