"""The monodromy experiment on real springs, as a camera would record it.

The loops of :mod:`swingspring_mj.analysis.monodromy` (round the critical value ``J = H = 0``
and beside it, in the plane ``(jc = 2J/N, h = H/N^{3/2})``) run on re-tuned real springs -
massive coil, finite bob, standard air - for as long as a real run lasts, and are measured from
what a camera would record, with the project's tracked-clip measurement.

Springs (:data:`COILS`)
-----------------------
Three coils, each with its bob mass re-tuned to the 2:1 resonance by
:func:`~swingspring_mj.core._tune.tune` (real inertia included), ``g = 9.81 m/s^2``, standard air
on the bob and the coil (MuJoCo's ellipsoid fluid model):

* ``demo``: the air-drag study's demonstration spring (``k = 4 pi^2 N/m``, rest length 0.75 m,
  a 20 g coil in 2 segments, a sphere bob of radius 3 cm): ``M/m = 0.02``;
* ``heavy``: the same coil with ``M/m = 0.1`` (4 segments);
* ``short``: a 30 cm coil, ``k = 24.5 N/m``, ``M/m = 0.3`` (4 segments), a 2 cm sphere bob.

For ``M/m`` fixed the bob mass is a fixed point (``m = tune(M = ratio m)``), iterated to 1e-9.
The theory beside each spring is its *equivalent point mass*
(:func:`~swingspring_mj.measure._measure.theory_params`: the real spring's own swing and
bounce frequencies at its true length, :meth:`~swingspring_mj.SpringParams.with_frequencies`);
the loop states are realised for it (:func:`~swingspring_mj.analysis.monodromy.state_at`).

Amplitude
---------
The loops at ``sqrt(N) / l = SCALE x 0.024788`` (``SCALE = 5``: the air-drag study's
demonstration amplitude, the paper's state five times larger: ``sqrt(N) = 12.4 cm`` on the 1 m
spring); each point's swing and bounce amplitudes (the largest horizontal distance from the
rest point and the largest ``|z|`` over its first modulation period, cm) are printed.

How long a real run lasts
-------------------------
From the air-drag study (:func:`swingspring_mj.analysis.study_air_drag.compute`): the same
spring, tuned the same way, started from the paper's state at the same ``sqrt(N)/l``, and the
time in which the swing energy ``N`` (two-period mean of the envelopes) halves
(:func:`~swingspring_mj.analysis.study_air_drag.half_time_s`): the **fade time**. After it the
point has left the ``N`` it was started at (its swing is half as wide, its modulation slower):
what follows is another point. Air drag is quadratic in the speed, so the fade time goes as
``1 / sqrt(N)`` and the modulation period as well: the number of cycles a run holds does not
depend on the amplitude (the study's run: ``N(t)/N0 = 1/(1 + t/tau)^2`` to 1 %). A coil's
internal damping is linear instead: its fade time does not shrink with the amplitude.
``--damping`` adds the study's steel-coil damping (0.01 N s/m, a bounce Q of ~600) as a fourth
case.

The camera
----------
Every point is run on MuJoCo (the sweep runner's :func:`~swingspring_mj.analysis.sweep.chunk.
run_points`, in this process, one point after the other) for the fade time and degraded as a
tracker would see it (:func:`~swingspring_mj.analysis.make_tracked_sample.degrade`): 30 fps
with 0.1-frame time jitter, 0.5 mm Gaussian noise per coordinate, 3 % of the frames dropped,
an offset origin, ``x`` and ``y`` only (a camera above the spring). The clip is measured by
:func:`~swingspring_mj.measure._tracked.measure_trajectory` on a data trajectory
(:func:`~swingspring_mj.measure._tabular.trajectory_from_arrays`), the path of ``swingspring
measure clip.csv``: the mean step and its stated standard error.

Cycles needed: the clip cut just after its ``n``-th step (half-way between plateau ``n`` and
``n + 1`` of the whole clip), measured again, for ``n = 1, 2, ...``; the first ``n`` whose
stated standard error is at most :data:`RESOLVED_DEG` (the issue's per-point tolerance) is the
number of cycles the point needs.

Is the monodromy visible?
-------------------------
The camera steps of each loop are followed round it by the unwrapping rule of
:func:`~swingspring_mj.analysis.monodromy.lift`. A lift goes wrong only when a measured
difference of neighbours is off by more than ``90 deg`` minus the true difference; the margin
printed is, for the worst pair of neighbours, ``(90 - |lifted difference|) / sqrt(s_i^2 +
s_j^2)`` (in standard errors) and in degrees.

Run: ``python -m swingspring_mj.analysis.monodromy_lab [--points N] [--coils demo,heavy,short]
[--damping] [--out DIR]`` (writes ``monodromy_lab.png``, ``monodromy_lab.json`` and
``monodromy_lab.txt``).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import swingspring_mj as ss
from swingspring_mj.analysis import monodromy as mono
from swingspring_mj.analysis.precession_map import principal_deg

__all__ = [
    "COILS",
    "RESOLVED_DEG",
    "SCALE",
    "Coil",
    "compute",
    "draw",
    "fade_time",
    "main",
    "tuned_coil",
]

SCALE = 5.0
"""Amplitude of the loops in units of the paper's (the air-drag study's demonstration one)."""
RESOLVED_DEG = 0.05
"""A point's step counts as resolved once its stated standard error is at most this (deg)."""
FPS, NOISE_M, DROP = 30.0, 5e-4, 0.03
SEED = 20261218
FADE_RUN_S = 1500.0
"""Length of the air-drag run that finds the fade time, s (extended once when ``N`` has not
halved by then)."""
G = 9.81
STEEL_DAMPING = 0.01
"""The air-drag study's coil damping, N s/m (bounce quality factor ~600)."""


@dataclass(frozen=True)
class Coil:
    """A lab spring: stiffness (N/m), rest length (m), coil-to-bob mass ratio, segments, sphere
    bob radius (m) and the coil's internal damping (N s/m)."""

    name: str
    stiffness: float
    rest_length: float
    mass_ratio: float
    segments: int
    bob_radius: float
    damping: float = 0.0
    spring_mass: float | None = None
    """Coil mass, kg (None: ``mass_ratio`` times the tuned bob)."""


COILS = (
    Coil("demo", 4.0 * math.pi**2, 0.75, 0.02, 2, 0.03, spring_mass=0.02),
    Coil("heavy", 4.0 * math.pi**2, 0.75, 0.1, 4, 0.03),
    Coil("short", 24.5, 0.30, 0.3, 4, 0.02),
)


def tuned_coil(coil: Coil) -> tuple[Any, ss.SpringOptions, float]:
    """The tuned spring (``TuneResult``), its options (standard air, the coil's damping) and
    the coil mass (kg): a fixed coil mass, or ``mass_ratio`` times the bob (fixed point)."""
    from swingspring_mj.core._tune import tune

    def tuned(big_m: float):
        return tune(
            stiffness_n_per_m=coil.stiffness,
            rest_length_m=coil.rest_length,
            spring_mass_kg=big_m,
            segments=coil.segments,
            bob_radius_m=coil.bob_radius,
            gravity_m_s2=G,
        )

    if coil.spring_mass is not None:
        big_m = coil.spring_mass
        res = tuned(big_m)
    else:
        m = coil.stiffness * coil.rest_length / (3.0 * G)
        for _ in range(40):  # contraction ~ratio/2
            res = tuned(coil.mass_ratio * m)
            if abs(res.bob_mass_kg - m) < 1e-9 * m:
                break
            m = res.bob_mass_kg
        big_m = coil.mass_ratio * m
    opts = ss.SpringOptions.with_standard_air(
        spring_mass_kg=big_m,
        segments=coil.segments,
        bob_radius_m=coil.bob_radius,
        damping_ns_per_m=coil.damping,
    )
    return res, opts, big_m


def fade_time(coil: Coil, big_m: float, scale: float, length: float) -> dict[str, Any]:
    """The fade time of ``coil`` (s) at the amplitude ``scale`` (units of the paper's ``sqrt(N) /
    l``) from the air-drag study: the time its swing energy ``N`` halves, from the paper's state
    at that amplitude (``length``: the spring's equilibrium length, m)."""
    from swingspring_mj.analysis import study_air_drag as air

    kw = {
        "scale": scale * length,  # the paper's state is for l = 1 m
        "damping": coil.damping,
        "stiffness": coil.stiffness,
        "rest_length": coil.rest_length,
        "spring_mass": big_m,
        "segments": coil.segments,
        "bob_radius": coil.bob_radius,
        "gravity": G,
    }
    # the study's own run length: the fade plus the two-period smoothing window at its end
    duration = FADE_RUN_S
    for _ in range(3):
        data = air.compute(duration=duration, **kw)
        half = air.half_time_s(data)
        if math.isfinite(half):
            break
        duration *= 2.5
    steps = data.steps_deg
    return {
        "fade_time_s": half,
        "study_run_s": duration,
        "study_steps_within_fade": int(np.sum(data.plateau_times_s[1:] <= half))
        if steps.size
        else 0,
        "study_first_step_deg": float(steps[0]) if steps.size else None,
        "study_step_at_fade_deg": (
            float(np.interp(half, data.plateau_times_s[1:], steps)) if steps.size else None
        ),
        "study_period_s": (
            float(np.mean(np.diff(data.plateau_times_s))) if data.plateau_times_s.size > 1 else None
        ),
        "energy_at_fade": float(np.interp(half, data.t, data.energy / data.energy[0])),
    }


# ----------------------------------------------------------------------------- one point
def _camera_clip(traj: ss.Trajectory, seed: int) -> dict[str, np.ndarray]:
    from swingspring_mj.analysis.make_tracked_sample import degrade

    return degrade(traj, fps=FPS, noise_m=NOISE_M, drop=DROP, seed=seed)


def _measure_clip(clip: dict[str, np.ndarray], end: float | None = None):
    """The tracked measurement of ``clip`` (cut at ``end`` s), as ``swingspring measure``
    does it; None when nothing could be measured."""
    from swingspring_mj.measure._tabular import trajectory_from_arrays
    from swingspring_mj.measure._tracked import measure_trajectory

    keep = slice(None) if end is None else clip["t"] <= end
    traj = trajectory_from_arrays(
        clip["t"][keep], clip["x"][keep], clip["y"][keep], source="camera"
    )
    try:
        return measure_trajectory(traj, method="auto", warn=False)
    except ss.SwingSpringError:
        return None


def _stderr(result) -> float:
    se = result.precession_per_cycle_stderr_deg
    return math.nan if se is None else float(se)


def _cycles_needed(clip: dict[str, np.ndarray], full) -> tuple[int | None, float, float]:
    """Fewest steps ``n`` whose clip (cut half-way to plateau ``n + 1``) gives a stated error
    <= :data:`RESOLVED_DEG`; with the step and its error there (None, NaN, NaN: never)."""
    times = np.asarray(full.plateau_times_s)
    for n in range(1, times.size):
        end = 0.5 * (times[n] + times[n + 1]) if n + 1 < times.size else None
        res = full if end is None else _measure_clip(clip, end)
        if res is None or res.n_cycles < 1:
            continue
        se = _stderr(res)
        if math.isfinite(se) and se <= RESOLVED_DEG:
            return res.n_cycles, float(res.precession_per_cycle_deg), se
    return None, math.nan, math.nan


def _run_point(state, params, options, duration, seed) -> dict[str, Any]:
    from swingspring_mj.analysis.study_runs import point
    from swingspring_mj.analysis.sweep.chunk import run_points

    p = point(0, state, params, duration, sample_dt=0.05, options=options)
    (run,) = run_points([p], ["mujoco"], nthread=1)
    out: dict[str, Any] = {"status": run.status}
    if run.trajectory is None:
        return out
    tr = run.trajectory
    clean = run.result
    out["clean_step_deg"] = math.nan if clean is None else float(clean.precession_per_cycle_deg)
    clip = _camera_clip(tr, seed)
    full = _measure_clip(clip)
    if full is None or full.n_cycles < 1:
        out["status"] = "the camera clip shows no complete step"
        return out
    n, step_n, se_n = _cycles_needed(clip, full)
    out.update(
        camera_step_deg=float(full.precession_per_cycle_deg),
        camera_stderr_deg=_stderr(full),
        camera_cycles=int(full.n_cycles),
        camera_period_s=float(full.modulation_period_s),
        camera_noise_m=float(full.noise_m),
        camera_decay=full.decay,
        camera_samples=int(full.samples),
        cycles_needed=n,
        step_at_needed_deg=step_n,
        stderr_at_needed_deg=se_n,
    )
    return out


def _amplitudes(state, params, options, period: float) -> tuple[float, float]:
    """Largest horizontal distance and ``|z|`` (m) over the first modulation period."""
    kw: dict[str, Any] = {"duration": period, "sample_dt": 0.02, "options": options}
    tr = ss.simulate("mujoco", state, params, **kw)
    return float(np.max(np.hypot(tr.pos[:, 0], tr.pos[:, 1]))), float(np.max(np.abs(tr.pos[:, 2])))


# ----------------------------------------------------------------------------- one coil
def compute(
    coil: Coil,
    *,
    points: int = mono.MIN_POINTS,
    scale: float = SCALE,
    duration: float | None = None,
    log=print,
) -> dict[str, Any]:
    """Both loops of ``coil`` at ``scale``, every point run for the fade time (or ``duration``
    s, for a short check) and measured from its camera clip; a JSON-ready dict (module
    docstring)."""
    from swingspring_mj.core._tune import small_oscillations
    from swingspring_mj.measure._measure import swing_length

    t0 = time.perf_counter()
    res, options, big_m = tuned_coil(coil)
    run_params = res.params()
    modes = small_oscillations(run_params, options)
    theory = run_params.with_frequencies(
        modes.swing_rad_s, modes.bounce_rad_s, length=swing_length(run_params, options)
    )
    length = run_params.l
    fade = fade_time(coil, big_m, scale, length)
    T = fade["fade_time_s"] if duration is None else float(duration)
    log(
        f"[{coil.name}] bob {res.bob_mass_kg:.4f} kg, coil {big_m:.4f} kg (M/m "
        f"{big_m / res.bob_mass_kg:.3f}), l = {length:.4f} m, swing {modes.swing_hz:.4f} Hz; "
        f"fade time (N halves, air-drag study) {fade['fade_time_s']:.0f} s; each point runs "
        f"{T:.0f} s"
    )
    N = (scale * math.sqrt(mono.paper_N()) * length) ** 2
    terr = _theory_errors(points, scale, theory, length)
    loops: dict[str, Any] = {}
    seed = SEED
    for loop in mono.LOOPS:
        rows = []
        for k, (jc, eta) in enumerate(mono.loop_plane_points(loop, mono.DEFAULT_RADIUS, points)):
            st = mono.state_at(float(jc), float(eta), N, theory)
            first, period, second = mono._theory_step(st, theory)
            swing, bounce = _amplitudes(st, run_params, options, period)
            row: dict[str, Any] = {
                "index": k,
                "jc": float(jc),
                "h": float(eta),
                "state": [float(x) for x in st.as_array()],
                "period_s": period,
                "cycles_in_fade": T / period,
                "swing_amplitude_cm": 100 * swing,
                "bounce_amplitude_cm": 100 * bounce,
                "theory_step_deg": first,
                "second_order_step_deg": second,
                "next_order_estimate_deg": float(terr[loop]["estimate_deg"][k]),
                "theory_step_error_deg": float(terr[loop]["error_deg"][k]),
            }
            seed += 1
            row.update(_run_point(st, run_params, options, T, seed))
            rows.append(row)
            log(
                f"  {loop} #{k:2d}: period {period:6.1f} s ({T / period:4.1f} in the fade), "
                f"swing {100 * swing:5.2f} cm, bounce {100 * bounce:5.2f} cm; camera step "
                f"{row.get('camera_step_deg', math.nan):+8.3f} +- "
                f"{row.get('camera_stderr_deg', math.nan):.4f} over "
                f"{row.get('camera_cycles', 0)} cycles (clean "
                f"{row.get('clean_step_deg', math.nan):+8.3f}, 2nd order {second:+8.3f}); "
                f"resolved after {row.get('cycles_needed')}"
            )
        loops[loop] = _loop_summary(rows)
    return {
        "coil": {
            "name": coil.name,
            "stiffness_n_per_m": coil.stiffness,
            "rest_length_m": coil.rest_length,
            "spring_mass_kg": big_m,
            "mass_ratio": big_m / res.bob_mass_kg,
            "segments": coil.segments,
            "bob_radius_m": coil.bob_radius,
            "bob_mass_kg": res.bob_mass_kg,
            "equilibrium_length_m": length,
            "swing_hz": modes.swing_hz,
            "bounce_hz": modes.bounce_hz,
            "damping_ns_per_m": coil.damping,
            "air": "standard (MuJoCo ellipsoid fluid model, bob and coil)",
            "theory_params": theory.as_dict(),
        },
        "scale": scale,
        "theory_error_exponent": terr["exponent"],
        "sqrt_N_m": math.sqrt(N),
        "sqrt_N_over_l": math.sqrt(N) / length,
        "fade": fade,
        "camera": {
            "fps": FPS,
            "noise_m": NOISE_M,
            "dropped": DROP,
            "jitter_frames": 0.1,
            "coordinates": "x, y",
        },
        "resolved_deg": RESOLVED_DEG,
        "loops": loops,
        "run_s": T,
        "wall_s": time.perf_counter() - t0,
    }


def _theory_errors(points: int, scale: float, theory: ss.SpringParams, length: float):
    """The point-mass theory's own next-order error at the loop points (exact engine, cheap):
    :func:`~swingspring_mj.analysis.monodromy.theory_errors`."""
    return mono.theory_errors(
        points=points,
        radius=mono.DEFAULT_RADIUS,
        duration_cycles=mono.DEFAULT_CYCLES,
        scale=scale,
        params=theory,
        workers=1,
        length_m=length,
    )


def resummarise(cases: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The loops' summaries (and the next-order estimates) of saved ``cases`` (the JSON this
    module writes) recomputed by the current code, the runs and clips kept as they are."""
    out = []
    for case in cases:
        case = dict(case)
        theory = ss.SpringParams(**case["coil"]["theory_params"])
        loops = case["loops"]
        points = len(loops["around"]["points"])
        terr = _theory_errors(points, case["scale"], theory, case["coil"]["equilibrium_length_m"])
        case["theory_error_exponent"] = terr["exponent"]
        new = {}
        for name in mono.LOOPS:
            rows = [dict(r) for r in loops[name]["points"]]
            for k, r in enumerate(rows):
                r["next_order_estimate_deg"] = float(terr[name]["estimate_deg"][k])
                r["theory_step_error_deg"] = float(terr[name]["error_deg"][k])
                for key in ("camera_step_deg", "camera_stderr_deg", "clean_step_deg"):
                    if key in r and r[key] is None:
                        r[key] = math.nan
            new[name] = _loop_summary(rows)
        case["loops"] = new
        out.append(case)
    return out


def _lifted(steps: list[float], reference: list[float]) -> np.ndarray:
    """The unwrapping rule on ``steps``, put on the branch of ``reference`` at the first
    measured point (as :func:`~swingspring_mj.analysis.monodromy.compute` does)."""
    lifted = mono.lift(steps)
    ref = mono.lift(reference)
    ok = np.flatnonzero(np.isfinite(lifted))
    if ok.size:
        lifted = lifted + 180.0 * round((ref[ok[0]] - lifted[ok[0]]) / 180.0)
    return lifted


def _loop_summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    cam = [r.get("camera_step_deg", math.nan) for r in rows]
    se = np.array([r.get("camera_stderr_deg", math.nan) for r in rows])
    second = [r["second_order_step_deg"] for r in rows]
    # each point's step at its cycles needed; the whole clip's where it never got there
    needed = [
        r["step_at_needed_deg"]
        if r.get("cycles_needed") is not None
        else r.get("camera_step_deg", math.nan)
        for r in rows
    ]
    lifted = _lifted(cam, second)
    lifted_needed = _lifted(needed, second)
    so = mono.lift(second)
    diffs = np.diff(lifted)
    se_closed = np.append(se, se[0])
    pair = np.hypot(se_closed[:-1], se_closed[1:])
    ok = np.isfinite(diffs) & np.isfinite(pair) & (pair > 0)
    margin_deg = 90.0 - np.abs(diffs)
    dev = np.array([float(principal_deg(c - s)) for c, s in zip(cam, second, strict=True)])
    fin = np.isfinite(dev)
    # minus the point mass's own next-order term: the real spring's and the decay's effect
    real = dev - np.array([r["next_order_estimate_deg"] for r in rows])
    counts = [r.get("cycles_needed") for r in rows]
    return {
        "change_deg": _change(lifted),
        "change_at_needed_cycles_deg": _change(lifted_needed),
        "second_order_change_deg": _change(so),
        "monodromy_number": round(_change(so) / 360.0),
        "lifted_camera_deg": [None if not math.isfinite(v) else float(v) for v in lifted],
        "worst_margin_deg": float(np.nanmin(margin_deg)) if np.isfinite(margin_deg).any() else None,
        "worst_margin_in_stderr": float(np.min(margin_deg[ok] / pair[ok])) if ok.any() else None,
        "max_abs_camera_minus_second_order_deg": float(np.max(np.abs(dev[fin])))
        if fin.any()
        else None,
        "max_abs_camera_minus_point_mass_deg": float(np.max(np.abs(real[fin])))
        if fin.any()
        else None,
        "max_camera_stderr_deg": float(np.nanmax(se)) if np.isfinite(se).any() else None,
        "cycles_needed_max": max((c for c in counts if c is not None), default=None),
        "unresolved": [r["index"] for r, c in zip(rows, counts, strict=True) if c is None],
        "points": rows,
    }


def _change(lifted: np.ndarray) -> float | None:
    return float(lifted[-1] - lifted[0]) if np.isfinite(np.asarray(lifted)[[0, -1]]).all() else None


# ----------------------------------------------------------------------------- output
def summary(case: dict[str, Any]) -> str:
    c = case["coil"]
    f = case["fade"]
    lines = [
        f"{c['name']}: k {c['stiffness_n_per_m']:.4g} N/m, rest length {c['rest_length_m']:g} m, "
        f"coil {c['spring_mass_kg']:.4f} kg in {c['segments']} segments (M/m "
        f"{c['mass_ratio']:.3f}), sphere bob r {100 * c['bob_radius_m']:g} cm, "
        f"{c['bob_mass_kg']:.4f} kg, l {c['equilibrium_length_m']:.4f} m, swing "
        f"{c['swing_hz']:.4f} Hz, damping {c['damping_ns_per_m']:g} N s/m, standard air",
        f"  loops at sqrt(N) = {100 * case['sqrt_N_m']:.2f} cm (sqrt(N)/l = "
        f"{case['sqrt_N_over_l']:.4f}, {case['scale']:g} x the paper's); fade time (N halves, "
        f"air-drag study) {f['fade_time_s']:.0f} s, {f['study_steps_within_fade']} steps of "
        f"the study's state in it",
    ]
    for name, loop in case["loops"].items():
        pts = loop["points"]
        per = [p["period_s"] for p in pts]
        sw = [p["swing_amplitude_cm"] for p in pts]
        bo = [p["bounce_amplitude_cm"] for p in pts]
        cyc = [p.get("camera_cycles", 0) for p in pts]
        lines.append(
            f"  {name}: periods {min(per):.1f}-{max(per):.1f} s, swing {min(sw):.1f}-"
            f"{max(sw):.1f} cm, bounce {min(bo):.1f}-{max(bo):.1f} cm; camera cycles "
            f"{min(cyc)}-{max(cyc)}; change {_f(loop['change_deg'])} deg "
            f"(at the cycles needed {_f(loop['change_at_needed_cycles_deg'])}; second order "
            f"{_f(loop['second_order_change_deg'])}); camera - 2nd order up to "
            f"{_f(loop['max_abs_camera_minus_second_order_deg'], '.3f')} deg (minus the point "
            f"mass's next order {_f(loop['max_abs_camera_minus_point_mass_deg'], '.3f')} deg); "
            "stated errors up "
            f"to {_f(loop['max_camera_stderr_deg'], '.4f')} deg; cycles needed (stderr <= "
            f"{RESOLVED_DEG:g} deg) up to {loop['cycles_needed_max']}, unresolved "
            f"{loop['unresolved'] or 'none'}; worst unwrapping margin "
            f"{_f(loop['worst_margin_deg'], '.1f')} deg = "
            f"{_f(loop['worst_margin_in_stderr'], '.0f')} stderr"
        )
    return "\n".join(lines)


def _plain(obj: Any) -> Any:
    """``obj`` with numpy numbers as Python ones and NaN as None (strict JSON)."""
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [_plain(v) for v in obj]
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def _f(x: float | None, spec: str = "+.2f") -> str:
    return "n/a" if x is None or not math.isfinite(x) else format(x, spec)


def draw(cases: list[dict[str, Any]]):
    """One row per case: the step round each loop (camera with stated errors, clean MuJoCo,
    second order of the equivalent point mass) and the cycles each point needs and has."""
    from swingspring_mj.analysis._style import new_figure, style

    with style():
        fig = new_figure(20.0, 3.7 * len(cases))
        grid = fig.subplots(len(cases), 4, squeeze=False)
        for row, case in zip(grid, cases, strict=True):
            for ax, name in zip(row[:2], mono.LOOPS, strict=True):
                _loop_panel(ax, case, name)
            _deviation_panel(row[2], case)
            _cycles_panel(row[3], case)
        fig.suptitle(
            "Monodromy of real springs in standard air, as a 30 fps x-y camera records it "
            f"(0.5 mm noise, {100 * DROP:g} % frames dropped), each point run for its spring's "
            "fade time",
            fontsize=11,
        )
    return fig


def _loop_panel(ax, case: dict[str, Any], name: str) -> None:
    loop = case["loops"][name]
    pts = loop["points"]
    n = len(pts)
    a = 360.0 * (np.arange(n) + 0.5) / n
    so = mono.lift([p["second_order_step_deg"] for p in pts])
    cam = np.array([np.nan if v is None else v for v in loop["lifted_camera_deg"]])
    se = np.array([p.get("camera_stderr_deg", np.nan) for p in pts])
    clean = _lifted([p.get("clean_step_deg", np.nan) for p in pts], list(so[:-1]))
    ax.plot(
        np.append(a, 360 + a[0]), so, "--", color="k", lw=1.0, label="2nd order (eq. point mass)"
    )
    ax.plot(a, clean[:-1], "s", mfc="none", color="0.4", ms=6, label="MuJoCo, full record")
    ok = np.isfinite(cam[:-1])
    ax.errorbar(
        a[ok],
        cam[:-1][ok],
        yerr=np.nan_to_num(se[ok]),
        fmt="o",
        ms=3.5,
        color="tab:red",
        capsize=2,
        label="camera (± stated error)",
    )
    if math.isfinite(cam[-1]):
        ax.plot([360 + a[0]], [cam[-1]], "D", mfc="none", mec="tab:red", ms=7)
    c = case["coil"]
    ax.set_title(
        f"{c['name']} (M/m {c['mass_ratio']:.2f}, l {c['equilibrium_length_m']:.2f} m, "
        f"damping {c['damping_ns_per_m']:g}), {name}: change {_f(loop['change_deg'])}°\n"
        f"max |camera − 2nd order| {_f(loop['max_abs_camera_minus_second_order_deg'], '.2f')}°,"
        f" unwrapping margin ≥ {_f(loop['worst_margin_deg'], '.0f')}°",
        fontsize=8.5,
    )
    ax.set_xlim(0, 375)
    ax.set_xticks(np.arange(0, 361, 90))
    ax.set_xlabel("loop angle (deg)", fontsize=8)
    ax.set_ylabel("step, followed (deg)", fontsize=8)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6.5, loc="best")


def _deviation_panel(ax, case: dict[str, Any]) -> None:
    """Camera (with its stated error) and clean MuJoCo steps minus the second order."""
    colours = {"around": "tab:red", "beside": "tab:blue"}
    offset = {"around": -2.0, "beside": 2.0}
    for name, loop in case["loops"].items():
        pts = loop["points"]
        n = len(pts)
        a = 360.0 * (np.arange(n) + 0.5) / n + offset[name]
        so = np.array([p["second_order_step_deg"] for p in pts])
        cam = np.array([p.get("camera_step_deg", np.nan) for p in pts])
        clean = np.array([p.get("clean_step_deg", np.nan) for p in pts])
        se = np.array([p.get("camera_stderr_deg", np.nan) for p in pts])
        d_cam = np.array([float(principal_deg(v)) for v in cam - so])
        d_clean = np.array([float(principal_deg(v)) for v in clean - so])
        ok = np.isfinite(d_cam)
        ax.errorbar(
            a[ok],
            d_cam[ok],
            yerr=np.nan_to_num(se[ok]),
            fmt="o",
            ms=3.5,
            capsize=2,
            color=colours[name],
            label=f"{name}: camera",
        )
        ax.plot(a, d_clean, "s", mfc="none", color=colours[name], ms=6, label=f"{name}: MuJoCo")
        nxt = [p["next_order_estimate_deg"] for p in pts]
        ax.plot(a, nxt, "_", color=colours[name], ms=9, mew=2, label=f"{name}: exact point mass")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlim(0, 360)
    ax.set_xticks(np.arange(0, 361, 90))
    ax.set_xlabel("loop angle (deg)", fontsize=8)
    ax.set_ylabel("step − 2nd order (deg)", fontsize=8)
    ax.set_title("the real spring's steps − the point-mass theory", fontsize=8.5)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6.5, loc="best")


def _cycles_panel(ax, case: dict[str, Any]) -> None:
    colours = {"around": "tab:red", "beside": "tab:blue"}
    for name, loop in case["loops"].items():
        pts = loop["points"]
        n = len(pts)
        a = 360.0 * (np.arange(n) + 0.5) / n
        have = [p["cycles_in_fade"] for p in pts]
        need = [np.nan if p.get("cycles_needed") is None else p["cycles_needed"] for p in pts]
        ax.plot(a, have, "-", color=colours[name], lw=1.0, label=f"{name}: periods in the run")
        ax.plot(a, need, "o", color=colours[name], ms=4, label=f"{name}: cycles needed")
    ax.set_ylim(0, None)
    ax.set_xlim(0, 360)
    ax.set_xticks(np.arange(0, 361, 90))
    ax.set_xlabel("loop angle (deg)", fontsize=8)
    ax.set_title(
        f"cycles: needed (stated error ≤ {RESOLVED_DEG:g}°) and in the run of "
        f"{case['run_s']:.0f} s (fade time {case['fade']['fade_time_s']:.0f} s)",
        fontsize=8.5,
    )
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=6.5, loc="best")


def main(argv: list[str] | None = None) -> int:
    from swingspring_mj.analysis._headless import configure_headless, save_figure

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=mono.MIN_POINTS, help="points per loop")
    parser.add_argument(
        "--coils", default=",".join(c.name for c in COILS), help="comma-separated coil names"
    )
    parser.add_argument(
        "--damping", action="store_true", help="add the demo coil with steel-coil damping"
    )
    parser.add_argument("--scale", type=float, default=SCALE, help="amplitude, paper's units")
    parser.add_argument(
        "--duration", type=float, default=None, help="run each point this long, s (a check)"
    )
    parser.add_argument(
        "--from-json",
        type=Path,
        default=None,
        metavar="FILE",
        help="recompute the summaries and the figure of a saved monodromy_lab.json (no runs)",
    )
    parser.add_argument("--out", type=Path, default=Path("docs"), help="output folder")
    args = parser.parse_args(argv)
    configure_headless()
    by_name = {c.name: c for c in COILS}
    names = [n for n in args.coils.split(",") if n]
    unknown = [n for n in names if n not in by_name]
    if unknown:
        parser.error(f"unknown coil {unknown[0]!r}: give some of {', '.join(by_name)}")
    coils = [by_name[n] for n in names]
    if args.damping:
        d = by_name["demo"]
        coils.append(
            Coil(
                "demo+damping",
                d.stiffness,
                d.rest_length,
                d.mass_ratio,
                d.segments,
                d.bob_radius,
                STEEL_DAMPING,
                d.spring_mass,
            )
        )
    mono.check_scale(args.scale)
    t0 = time.perf_counter()
    if args.from_json is not None:
        cases = resummarise(json.loads(args.from_json.read_text()))
    else:
        cases = [
            compute(c, points=args.points, scale=args.scale, duration=args.duration) for c in coils
        ]
    text = "\n".join(summary(c) for c in cases)
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "monodromy_lab.txt").write_text(text + "\n")
    (args.out / "monodromy_lab.json").write_text(json.dumps(_plain(cases), indent=1) + "\n")
    (path,) = save_figure(draw(cases), args.out / "monodromy_lab", dpi=110)
    print(f"wrote {path} in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
