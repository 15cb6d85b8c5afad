"""Real-spring benchmarks (issues 13, 24): tune, 1000 s of the 16-segment spring, step cost.

Run: ``python benchmarks/bench_real_spring.py [--quick] [--json FILE]``. Prints a table:

* ``tune`` wall time for the point mass and for a 16-segment coil (target < 2 s);
* the time of a 1000 s run of the 16-segment spring (``M = 0.1 kg``, re-tuned bob) on one
  thread with RK4 at the default step of a segmented coil (2.5 ms here,
  ``default_real_time_step``) and at the point-mass model's 1.25 ms, and with semi-implicit
  Euler at 1.25 ms, for both coil models (``coil_model``: the ball-joint ``chain``, the
  spring ``tendons``, the default here; target < 15 s CPU for the tendons at the default
  step, issue 24);
* the two coils side by side over the same 1000 s (the default step): the bob path of the
  tendon coil against the chain's, relative to the swing amplitude (target 1e-5), their
  precession per cycle and modulation period, for the default 2 cm coil and for a thin one
  (``r_c = 0.1 mm``, its rings' inertia negligible); the same for the tree tendon coil
  (``coil_model="tree"``: the rings' tilt as tendon armature, the chain's modes);
* the cost per step (bare ``mj_step``) of the three coils against the point-mass model.

Times are CPU seconds of this process (``time.process_time``), and the runs' wall time beside
them: on a shared machine the wall time also counts the other users' load.

Figures, not asserts: timings belong here, never in tests.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import mujoco
import numpy as np

from swingspring_mj.core._model import build_model
from swingspring_mj.core._params import PAPER_PARAMS
from swingspring_mj.core._spring_options import INTEGRATORS, SpringOptions, run_real_spring
from swingspring_mj.core._state import PAPER_STATE
from swingspring_mj.core._tune import small_oscillations, tune

K, L0, G = PAPER_PARAMS.k, PAPER_PARAMS.l0, PAPER_PARAMS.g
SPRING_MASS = 0.1


def _best(fn, repeat: int) -> float:
    """Best CPU time (this process) of ``repeat`` calls, s: on a shared machine the wall time
    also counts the other users' load."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def tune_seconds(spring_mass: float, segments: int | None, repeat: int = 3) -> float:
    return _best(
        lambda: tune(
            stiffness_n_per_m=K,
            rest_length_m=L0,
            spring_mass_kg=spring_mass,
            segments=segments,
            gravity_m_s2=G,
        ),
        repeat,
    )


def step_cost_us(model: mujoco.MjModel, integrator: str, nstep: int = 4000) -> float:
    """Bare ``mj_step`` cost, microseconds (best of 3)."""
    model.opt.integrator = INTEGRATORS[integrator]
    data = mujoco.MjData(model)
    data.qvel[0] = 0.01

    def go():
        for _ in range(nstep):
            mujoco.mj_step(model, data)

    return _best(go, 3) / nstep * 1e6


def _modes(params, out: dict) -> None:
    """Swing and bounce of the 16-segment coil: the chain, the tendon coil, the tendon coil
    with its tilting rotary inertia left out (``build.TILT_ON_BOB = False``) and the tree
    tendon coil (``coil_model="tree"``)."""
    from swingspring_mj.core import _model
    from swingspring_mj.core.real_spring import build

    modes = {}
    for label, coil, tilt in (
        ("chain", "chain", True),
        ("tendons", "tendons", True),
        ("tendons_no_tilt", "tendons", False),
        ("tendons_tree", "tree", True),
    ):
        build.TILT_ON_BOB = tilt
        _model._compiled.cache_clear()
        opts = SpringOptions(spring_mass_kg=SPRING_MASS, segments=16, coil_model=coil)
        modes[label] = small_oscillations(params, opts)
    build.TILT_ON_BOB = True
    _model._compiled.cache_clear()
    chain = modes["chain"]
    for label in ("tendons", "tendons_no_tilt", "tendons_tree"):
        swing = modes[label].swing_rad_s / chain.swing_rad_s - 1.0
        bounce = modes[label].bounce_rad_s / chain.bounce_rad_s - 1.0
        second = modes[label].swing_all_rad_s[1] / chain.swing_all_rad_s[1] - 1.0
        out[f"modes_{label}_swing_rel"] = swing
        out[f"modes_{label}_bounce_rel"] = bounce
        out[f"modes_{label}_second_swing_rel"] = second
        print(
            f"modes, {label} against the chain: swing {swing:+.3g}, bounce {bounce:+.3g}, "
            f"second swing mode {second:+.3g}"
        )


def _tree_runs(params, duration: float, out: dict) -> dict:
    """The tree tendon coil (``coil_model="tree"``) of 16 segments over ``duration`` at the
    default step, for the 2 cm and the 0.1 mm coil: ``{r_c: trajectory}``, its CPU time in
    ``out``."""
    runs = {}
    for rc in (0.02, 1e-4):
        opts = SpringOptions(
            spring_mass_kg=SPRING_MASS, segments=16, coil_radius_m=rc, coil_model="tree"
        )
        c0 = time.process_time()
        runs[rc] = run_real_spring(
            PAPER_STATE, params, opts, duration=duration, nthread=1
        ).trajectory
        cpu = time.process_time() - c0
        out[f"run_{duration:g}s_16seg_tree_rc{rc * 1e3:g}mm_cpu_s"] = cpu
        print(
            f"{duration:g} s of the 16-segment tree tendon coil, r_c {rc * 1e3:g} mm: "
            f"{cpu:.1f} s CPU"
        )
    return runs


def _compare_coils(chain, tendons, coil_radius: float, out: dict, tag: str = "") -> None:
    """The tendon coil's bob against the chain's over the same run: the largest distance
    relative to the largest swing amplitude of the chain, and the measured precession
    (``tag``: a prefix of the keys, ``"tree_"`` for the tree tendon coil)."""
    from swingspring_mj.measure._measure import measure_precession

    amp = float(np.max(np.hypot(chain.x, chain.y)))
    dist = np.linalg.norm(tendons.pos - chain.pos, axis=1)
    tag = f"{tag}coils_rc{coil_radius * 1e3:g}mm"
    out[f"{tag}_bob_distance_m"] = float(dist.max())
    out[f"{tag}_bob_distance_in_amplitude"] = float(dist.max()) / amp
    coil = "the tree tendon coil's" if tag.startswith("tree") else "tendons'"
    line = (
        f"coil radius {coil_radius * 1e3:g} mm: {coil} bob within {dist.max():.3g} m of the "
        f"chain's = {dist.max() / amp:.3g} of the swing amplitude {amp:.4g} m"
    )
    try:
        m = {c: measure_precession(t) for c, t in (("chain", chain), ("tendons", tendons))}
    except Exception as exc:  # a short --quick run: too few cycles to measure
        print(f"{line}; precession not measured ({exc})")
        return
    for c, res in m.items():
        out[f"{tag}_{c}_step_deg"] = res.precession_per_cycle_deg
        out[f"{tag}_{c}_period_s"] = res.modulation_period_s
    print(
        f"{line}; step {m['chain'].precession_per_cycle_deg:.6f} / "
        f"{m['tendons'].precession_per_cycle_deg:.6f} deg, period "
        f"{m['chain'].modulation_period_s:.5f} / {m['tendons'].modulation_period_s:.5f} s "
        "(chain / tendons)"
    )


def _bare_rollout_cpu(model: mujoco.MjModel, init: np.ndarray, nstep: int) -> float:
    """CPU seconds of one bare ``rollout`` of ``nstep`` steps from the full-physics state
    ``init`` (every state kept, nothing else): the floor of a run of that model."""
    from mujoco import rollout

    data = mujoco.MjData(model)
    c0 = time.process_time()
    rollout.rollout(model, data, init[None, :], nstep=nstep)
    return time.process_time() - c0


def floor_figures(quick: bool = False) -> dict:
    """The 16-segment coil (issue 24.1-2) against its floor, for ``bench_floors.py``: the
    engine's run (``run_real_spring``, one thread, the default step) of each coil model against
    a bare ``rollout`` of the same compute model over the same steps, the tendon coil
    against the ball-joint chain (target: 1000 s of the tendon coil under 15 s CPU), and the
    tree tendon coil (``coil_model="tree"``, the chain's path to 2e-7) against the chain: the
    two halves of issue 24.1's target, which no coil meets together
    (``bench_coil_constructions.py``). CPU s, best of two, the coils' runs interleaved;
    ``quick``: 100 s runs."""
    from swingspring_mj.core._sampling import Sampling
    from swingspring_mj.core.real_spring.engine import _initial_physics_states, _real_model

    duration = 100.0 if quick else 1000.0
    params = tune(
        stiffness_n_per_m=K,
        rest_length_m=L0,
        spring_mass_kg=SPRING_MASS,
        segments=16,
        gravity_m_s2=G,
    ).params()
    out: dict = {}
    cpu = dict.fromkeys(("tendons", "chain", "tree"), math.inf)
    for _ in range(2):  # interleaved, best of two: the machine is shared
        for coil in cpu:
            opts = SpringOptions(spring_mass_kg=SPRING_MASS, segments=16, coil_model=coil)
            cpu[coil] = min(
                cpu[coil],
                _best(
                    lambda opts=opts: run_real_spring(
                        PAPER_STATE, params, opts, duration=duration, nthread=1
                    ),
                    1,
                ),
            )
    for coil in ("tendons", "chain"):
        opts = SpringOptions(spring_mass_kg=SPRING_MASS, segments=16, coil_model=coil)
        sampling = Sampling.make(duration, 0.05)
        model, dt = _real_model(params, opts, "RK4", None, sampling, compute=True)
        init = _initial_physics_states(model, params, opts, [PAPER_STATE])[0]
        nstep = round(duration / dt)
        floor = min(_bare_rollout_cpu(model, init, nstep) for _ in range(2))
        out[f"16-segment {coil} coil, {duration:g} s (`simulate`)"] = {
            "project_s": cpu[coil],
            "floor_s": floor,
            "ratio": cpu[coil] / floor,
            "floor": f"bare mujoco rollout of the same compute model, {nstep} steps",
        }
    out[f"16-segment tendon coil against the chain, {duration:g} s"] = {
        "project_s": cpu["tendons"],
        "floor_s": cpu["chain"],
        "ratio": cpu["tendons"] / cpu["chain"],
        "floor": "the ball-joint chain's run; target: the tendon coil under "
        f"{15.0 * duration / 1000.0:g} s",
    }
    out[f"16-segment tree coil against the chain, {duration:g} s"] = {
        "project_s": cpu["tree"],
        "floor_s": cpu["chain"],
        "ratio": cpu["tree"] / cpu["chain"],
        "floor": "the ball-joint chain's run; the tree meets the chain's path (2e-7 of the "
        "amplitude in 1000 s, target 1e-5), not the time",
    }
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="100 s runs instead of 1000 s")
    parser.add_argument("--json", type=str, default=None, help="write the numbers here")
    args = parser.parse_args(argv)
    duration = 100.0 if args.quick else 1000.0
    out: dict[str, float] = {}
    out["tune_point_mass_s"] = tune_seconds(0.0, None)
    out["tune_16_segments_s"] = tune_seconds(SPRING_MASS, 16)
    res = tune(
        stiffness_n_per_m=K,
        rest_length_m=L0,
        spring_mass_kg=SPRING_MASS,
        segments=16,
        gravity_m_s2=G,
    )
    params = res.params()
    print(
        f"tune: point mass {out['tune_point_mass_s']:.3f} s, 16 segments "
        f"{out['tune_16_segments_s']:.3f} s (bob {res.bob_mass_kg:.5f} kg)"
    )
    _modes(params, out)
    trajectories = {}
    for coil in ("chain", "tendons"):
        opts = SpringOptions(spring_mass_kg=SPRING_MASS, segments=16, coil_model=coil)
        for integrator, dt in (("RK4", None), ("RK4", 0.00125), ("Euler", 0.00125)):
            t0, c0 = time.perf_counter(), time.process_time()
            run = run_real_spring(
                PAPER_STATE,
                params,
                opts,
                duration=duration,
                dt=dt,
                integrator=integrator,
                nthread=1,
            )
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            label = "default" if dt is None else f"{dt * 1e3:g}ms"
            if label == "default" and integrator == "RK4":
                trajectories[coil, 0.02] = run.trajectory
            dt = run.trajectory.settings["dt"]
            # the chain keeps the keys of issue 13's table; the tendon coil's carry its name
            key = f"run_{duration:g}s_16seg{'' if coil == 'chain' else '_' + coil}"
            key += f"_{integrator}_{label}"
            out[key + "_wall_s"] = wall
            out[key + "_cpu_s"] = cpu
            print(
                f"{duration:g} s of the 16-segment spring ({coil}), {integrator} dt = "
                f"{dt * 1e3:g} ms{' (the default)' if label == 'default' else ''}: "
                f"{cpu:.1f} s CPU, {wall:.1f} s wall "
                f"({cpu / (duration / dt) * 1e6:.1f} us CPU per step, all included)"
            )
    key = f"run_{duration:g}s_16seg"
    out["tendons_speedup_rk4_default"] = (
        out[key + "_RK4_default_cpu_s"] / out[key + "_tendons_RK4_default_cpu_s"]
    )
    for coil in ("chain", "tendons"):  # a thin coil: the two are the same physics
        opts = SpringOptions(
            spring_mass_kg=SPRING_MASS, segments=16, coil_radius_m=1e-4, coil_model=coil
        )
        trajectories[coil, 1e-4] = run_real_spring(
            PAPER_STATE, params, opts, duration=duration, nthread=1
        ).trajectory
    for rc in (0.02, 1e-4):
        _compare_coils(trajectories["chain", rc], trajectories["tendons", rc], rc, out)
    trees = _tree_runs(params, duration, out)
    for rc in (0.02, 1e-4):
        _compare_coils(trajectories["chain", rc], trees[rc], rc, out, tag="tree_")
    point = build_model(PAPER_PARAMS)
    for coil in ("chain", "tendons", "tree"):
        tag = "" if coil == "chain" else f"_{coil}"
        for n in (1, 4, 8, 16, 32):
            if n == 1 and coil != "chain":
                continue  # one segment is the chain (the XML's ball and slide)
            opts = SpringOptions(spring_mass_kg=SPRING_MASS, segments=n, coil_model=coil)
            model = point if n == 1 else build_model(params, options=opts, compute=True)
            for integrator in ("RK4", "Euler"):
                us = step_cost_us(model, integrator)
                out[f"step_us_n{n}{tag}_{integrator}"] = us
            print(
                f"segments {n:>2} {coil:>7} (nv {model.nv:>3}): RK4 "
                f"{out[f'step_us_n{n}{tag}_RK4']:7.2f} us/step, Euler "
                f"{out[f'step_us_n{n}{tag}_Euler']:6.2f} us/step, RK4 x"
                f"{out[f'step_us_n{n}{tag}_RK4'] / out['step_us_n1_RK4']:.1f} the point mass"
            )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
