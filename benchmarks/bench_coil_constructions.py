"""Coil constructions for issue 24.1: is there one with the chain's path at the tendon coil's cost?

Run: ``python benchmarks/bench_coil_constructions.py [--quick] [--rounds N] [--json FILE]``
(``--coarse-step``: only :func:`coarse_step_runs`, the tree coil and the chain at coarser steps)
(``nice -n 5`` on a shared machine). The tuned 16-segment 0.1 kg coil, 2 cm rings, the paper
state, RK4 at the default 2.5 ms, one thread. Three parts:

* the bare RK4 ``mj_step`` of every construction's compute model, interleaved, best of
  ``--rounds`` (the machine is shared: ratios against the chain of the same run are the figure);
* MuJoCo's stages of one evaluation (``mj_kinematics`` ... ``mj_forward``, each called alone,
  less a Python no-op), best of 6, for the constructions that show where the cost goes;
* 1000 s (``--quick``: 100 s) of the constructions that can run the engine, their CPU time and
  their bob path against the chain's (the largest distance in units of the chain's swing
  amplitude; target 1e-5 over 1000 s; and the same over the first half, to tell a drift from
  a saturated vibration).

The constructions (besides the project's ``chain``, ``tendons`` and ``tree``) are built here by
editing the project's spec or swapping its builder for the run (:func:`_swapped`), never
shipped:

``tree_without_bends``
    the tree coil without its 32 bend tendons: the frame carries ``c`` (97 % of the tilt
    inertia), tilting with the pivot-to-bob line, the rest of the rings' tilt left out;
``tree_ball_frame_without_bends`` (cost only)
    the same with the frame on one ball joint instead of the hinges ``tilt_x``/``tilt_y`` (one
    twist dof more; a fixed tendon cannot take a ball joint, so the bends' levers could not be
    built on it);
``tree_sparse_jacobian`` (cost only)
    the tree coil with ``opt.jacobian = mjJAC_SPARSE`` (MuJoCo's auto takes dense below 60 dofs);
``world_tree_without_bends`` (cost only)
    the nodes and the bob on world-axis slides nested in the balanced node tree (no frame):
    the floor of any node tree, which a tendon armature between neighbours needs;
``world_tree_linear_bends``
    the same with every ring's tilt as the armature ``I_i / L_i^2`` of the fixed tendons of
    its segment's world x and y offsets (the chain's tilt energy linearised about the vertical:
    no frame, no levers);
``world_tree_joint_armature``  (cost only)
    the same, but where a segment's two nodes are parent and child in the tree its bend is
    the joint armature of the child's slides (14 of the 32 bend tendons gone).

Figures, not asserts: timings belong here, never in tests.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import time
from collections.abc import Callable, Iterator

import mujoco
import numpy as np

from swingspring_mj.core import _model
from swingspring_mj.core._params import PAPER_PARAMS, SpringParams
from swingspring_mj.core._state import PAPER_STATE
from swingspring_mj.core.real_spring import build, engine
from swingspring_mj.core.real_spring.engine import run_real_spring
from swingspring_mj.core.real_spring.geometry import (
    _ring_tilt_inertias,
    node_masses,
    pivot_height,
    segment_lengths,
)
from swingspring_mj.core.real_spring.options import SpringOptions

#: the tuned spring of a 0.1 kg coil in 16 segments (``swingspring tune``, chain), as in
#: tests/test_coil_models.py
TUNED = SpringParams(m=0.9500075958, l=1.000001899, g=PAPER_PARAMS.g, k=PAPER_PARAMS.k)
SEGMENTS = 16
SPRING_MASS = 0.1


# ------------------------------------------------------------------------- the constructions
_TREE = build._add_tendon_coil_tree  # the project's tree builder, before any swap


def _tree_without_bends(spec, params, options) -> None:
    _TREE(spec, params, options)
    for tendon in list(spec.tendons):
        if tendon.name.startswith("bend_"):
            spec.delete(tendon)


def _world_tree(bends: str) -> Callable:
    """Builder of the world-axis node tree; ``bends``: ``"none"``, ``"tendons"`` (every bend a
    fixed tendon) or ``"joints"`` (parent-child bends as joint armature)."""

    def add(spec, params, options) -> None:
        lengths = segment_lengths(params, options)
        mu = node_masses(params, options)
        n = options.segments
        depth = np.cumsum(lengths)
        height = pivot_height(params)
        tiny = 1e-12 * params.m * params.l**2
        parent = build._node_tree(n)  # nodes 1..n, the bob n; 0 the pivot (no dof)
        bodies = {0: spec.worldbody}
        for j, up in parent.items():
            above = height - depth[up - 1] if up else 0.0
            body = bodies[up].add_body(
                name="bob" if j == n else f"coil_{j}",
                pos=[0.0, 0.0, height - depth[j - 1] - above],
                childclass="swinging_spring",
            )
            for name, axis in (("x", [1.0, 0, 0]), ("y", [0, 1.0, 0]), ("z", [0, 0, 1.0])):
                body.add_joint(name=f"{name}_{j}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis)
            body.explicitinertial = True
            body.mass = float(mu[j - 1])
            body.ipos = [0.0, 0.0, 0.0]
            body.inertia = [tiny] * 3
            build._add_node_geoms(body, j - 1, np.zeros(3), lengths, params, options)
            bodies[j] = body
        above = "pivot"
        for i in range(1, n + 1):
            site = "bob_site" if i == n else f"node_{i}"
            build._add_segment_tendon(spec, i, above, site, params, options)
            above = site
        if bends == "none":
            return
        b = _ring_tilt_inertias(params, options) / lengths**2
        armature: dict[str, float] = {}
        for i in range(1, n + 1):
            coefs = build._offset_coefs(parent, i, i - 1)
            for axis in ("x", "y"):
                if bends == "joints" and len(coefs) == 1:
                    ((k, coef),) = coefs.items()
                    key = f"{axis}_{k}"
                    armature[key] = armature.get(key, 0.0) + float(b[i - 1]) * coef**2
                    continue
                tendon = spec.add_tendon(name=f"bend_{axis}_{i}", group=5)
                tendon.armature = float(b[i - 1])
                for k, coef in sorted(coefs.items()):
                    tendon.wrap_joint(f"{axis}_{k}", coef)
        for name, value in armature.items():
            spec.joint(name).armature = value

    return add


def _world_tree_state(pos, vel, q1, v1, params, lengths, model):
    """The straight start of the world-axis node tree: node ``j`` at ``D_j / l`` of the way to
    the bob, with ``D_j / l`` of its velocity (the chain's start), each slide relative to its
    parent in the tree."""
    n = lengths.size
    depth = np.cumsum(lengths)
    bob = np.asarray(pos, dtype=float) - np.array([0.0, 0.0, params.l])
    v_bob = np.asarray(vel, dtype=float)
    offset = {0: (np.zeros(3), np.zeros(3))}
    for j in range(1, n + 1):
        frac = depth[j - 1] / params.l
        offset[j] = (frac * bob + np.array([0.0, 0.0, depth[j - 1]]), frac * v_bob)
    qpos = model.qpos0.copy()
    qvel = np.zeros(model.nv)
    for j, up in build._node_tree(n).items():
        for c, axis in enumerate("xyz"):
            qa, va = engine._joint_address(model, f"{axis}_{j}")
            qpos[qa] = offset[j][0][c] - offset[up][0][c]
            qvel[va] = offset[j][1][c] - offset[up][1][c]
    return qpos, qvel


#: label -> (coil_model, tendon-coil builder or None, tree builder or None)
BUILDERS: dict[str, tuple[str, Callable | None, Callable | None]] = {
    "chain": ("chain", None, None),
    "tendons": ("tendons", None, None),
    "tree": ("tree", None, None),
    "tree_without_bends": ("tree", None, _tree_without_bends),
    "world_tree_without_bends": ("tendons", _world_tree("none"), None),
    "world_tree_linear_bends": ("tendons", _world_tree("tendons"), None),
    "world_tree_joint_armature": ("tendons", _world_tree("joints"), None),
}
#: the constructions run over the whole duration against the chain
PATH_RUNS = ("tendons", "tree", "tree_without_bends", "world_tree_linear_bends")


@contextlib.contextmanager
def _swapped(label: str) -> Iterator[SpringOptions]:
    """The project's builder with ``label``'s construction in place (restored after): yields
    the options that build it."""
    coil, tendon_builder, tree_builder = BUILDERS[label]
    saved = (build._add_tendon_coil, build._add_tendon_coil_tree, engine._tendon_state)
    if tendon_builder is not None:
        build._add_tendon_coil = tendon_builder
        engine._tendon_state = _world_tree_state
    if tree_builder is not None:
        build._add_tendon_coil_tree = tree_builder
    _model._compiled.cache_clear()
    try:
        yield SpringOptions(spring_mass_kg=SPRING_MASS, segments=SEGMENTS, coil_model=coil)
    finally:
        build._add_tendon_coil, build._add_tendon_coil_tree, engine._tendon_state = saved
        _model._compiled.cache_clear()


def compute_models() -> dict[str, mujoco.MjModel]:
    """Every construction's compute model, RK4 (the two cost-only spec edits included)."""
    models = {}
    for label in BUILDERS:
        with _swapped(label) as options:
            models[label] = _model.build_model(TUNED, options=options, compute=True)
    with _swapped("tree_without_bends") as options:
        spec = _model.build_spec(TUNED, scene=False, options=options, compute=True)
    frame = spec.body("coil_frame")
    for name in ("tilt_x", "tilt_y"):
        spec.delete(spec.joint(name))
    frame.add_joint(name="tilt_ball", type=mujoco.mjtJoint.mjJNT_BALL)
    models["tree_ball_frame_without_bends"] = spec.compile()
    with _swapped("tree") as options:
        sparse = _model.build_spec(TUNED, scene=False, options=options, compute=True).compile()
    sparse.opt.jacobian = mujoco.mjtJacobian.mjJAC_SPARSE
    models["tree_sparse_jacobian"] = sparse
    for model in models.values():
        model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    return models


# ---------------------------------------------------------------------------- the figures
def step_costs(models: dict[str, mujoco.MjModel], rounds: int, nstep: int = 2000) -> dict:
    """Bare RK4 ``mj_step``, us, interleaved, best of ``rounds``."""
    datas = {}
    for label, model in models.items():
        data = mujoco.MjData(model)
        data.qvel[0] = 0.01
        datas[label] = data
    best = dict.fromkeys(models, math.inf)
    for _ in range(rounds):
        for label, model in models.items():
            data = datas[label]
            t0 = time.process_time()
            for _ in range(nstep):
                mujoco.mj_step(model, data)
            best[label] = min(best[label], (time.process_time() - t0) / nstep * 1e6)
    return best


STAGES = (
    "mj_kinematics",
    "mj_comPos",
    "mj_tendon",
    "mj_makeM",
    "mj_factorM",
    "mj_fwdVelocity",
    "mj_fwdAcceleration",
    "mj_forward",
)


def stage_costs(models: dict[str, mujoco.MjModel], labels, rounds: int = 6) -> dict:
    """us per call of each of :data:`STAGES` (less a Python no-op), best of ``rounds``."""
    nrep = 5000
    out = {}
    calls = {"noop": lambda m, d: None} | {s: getattr(mujoco, s) for s in STAGES}
    best = {(label, s): math.inf for label in labels for s in calls}
    datas = {}
    for label in labels:
        data = mujoco.MjData(models[label])
        data.qvel[0] = 0.01
        mujoco.mj_forward(models[label], data)
        datas[label] = data
    for _ in range(rounds):
        for label in labels:
            model, data = models[label], datas[label]
            for s, fn in calls.items():
                t0 = time.process_time()
                for _ in range(nrep):
                    fn(model, data)
                best[label, s] = min(best[label, s], (time.process_time() - t0) / nrep * 1e6)
    for label in labels:
        out[label] = {s: best[label, s] - best[label, "noop"] for s in STAGES}
    return out


def path_runs(duration: float) -> dict:
    """CPU s and the bob path against the chain's (in swing amplitudes) of :data:`PATH_RUNS`."""
    runs = {}
    for label in ("chain", *PATH_RUNS):
        with _swapped(label) as options:
            c0 = time.process_time()
            tr = run_real_spring(
                PAPER_STATE, TUNED, options, duration=duration, nthread=1
            ).trajectory
            runs[label] = (tr.pos, time.process_time() - c0)
    out = _against(runs, runs["chain"][0])
    return {"chain": {"cpu_s": runs["chain"][1]}, **{label: out[label] for label in PATH_RUNS}}


def _against(runs: dict, reference: np.ndarray) -> dict:
    """CPU s and the largest bob distance from ``reference`` (n, 3), in its swing amplitude,
    over the whole run and its first half, of each ``(pos, cpu_s)`` of ``runs``."""
    amp = float(np.max(np.hypot(reference[:, 0], reference[:, 1])))
    out = {}
    for key, (pos, cpu) in runs.items():
        dist = np.linalg.norm(pos - reference, axis=1)
        out[key] = {
            "cpu_s": cpu,
            "path_in_amplitude": float(dist.max()) / amp,
            "path_in_amplitude_first_half": float(dist[: dist.size // 2].max()) / amp,
        }
    return out


#: The coarser steps of :func:`coarse_step_runs` (divisors of the 0.05 s sample interval): the
#: 3.85 ms at which the tree coil's 1000 s would cost the 15 s of the issue's target.
COARSE_STEPS = (0.05 / 14, 0.05 / 13)


def coarse_step_runs(duration: float) -> dict:
    """The tree coil, and the chain, at :data:`COARSE_STEPS` against the chain at the default
    2.5 ms: can a coarser step buy the tree's time back? The engine's ``omega_max dt <= 1.8``
    rule is lifted for these runs (RK4 is stable to 2.83; the coil's fastest mode is at 2.4
    here)."""
    saved = engine.MAX_OMEGA_DT
    engine.MAX_OMEGA_DT = 2.75
    runs = {}
    try:
        for label, dt in (
            ("chain", None),
            ("tree", None),
            *(("tree", d) for d in COARSE_STEPS),
            ("chain", COARSE_STEPS[-1]),
        ):
            with _swapped(label) as options:
                c0 = time.process_time()
                tr = run_real_spring(
                    PAPER_STATE, TUNED, options, duration=duration, dt=dt, nthread=1
                ).trajectory
                step = engine.SEGMENTED_DT if dt is None else dt
                runs[f"{label} at {1e3 * step:.3g} ms"] = (tr.pos, time.process_time() - c0)
    finally:
        engine.MAX_OMEGA_DT = saved
    return _against(runs, next(iter(runs.values()))[0])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="100 s runs instead of 1000 s")
    parser.add_argument("--rounds", type=int, default=8, help="interleaved step-cost rounds")
    parser.add_argument("--json", type=str, default=None, help="write the numbers here")
    parser.add_argument(
        "--coarse-step",
        action="store_true",
        help="only the tree coil and the chain at steps coarser than 2.5 ms against the chain",
    )
    args = parser.parse_args(argv)
    duration = 100.0 if args.quick else 1000.0
    if args.coarse_step:
        coarse = coarse_step_runs(duration)
        print(f"{duration:g} s against the chain at 2.5 ms (RK4, one thread):")
        for key, p in coarse.items():
            print(
                f"  {key:22s} {p['cpu_s']:5.1f} s CPU, bob path {p['path_in_amplitude']:.2g} of "
                f"the amplitude (first half {p['path_in_amplitude_first_half']:.2g})"
            )
        if args.json:
            with open(args.json, "w") as fh:
                json.dump({"coarse_step": coarse}, fh, indent=2)
        return 0
    models = compute_models()
    steps = step_costs(models, args.rounds)
    print("bare RK4 mj_step of the compute model (best of interleaved rounds):")
    for label, us in steps.items():
        m = models[label]
        print(
            f"  {label:30s} nv {m.nv:3d} nM {m.nM:4d} tendons {m.ntendon:3d}: {us:6.1f} us "
            f"= {us / steps['chain']:.3f} x chain, {us / steps['tendons']:.2f} x tendons; "
            f"{us * 0.4:.1f} s per 1000 s"
        )
    labels = ("tendons", "world_tree_without_bends", "tree_without_bends", "tree", "chain")
    stages = stage_costs(models, labels)
    print("one evaluation's stages, us per call: " + " / ".join(labels))
    for s in STAGES:
        print(f"  {s:20s} " + " ".join(f"{stages[label][s]:6.2f}" for label in labels))
    paths = path_runs(duration)
    print(f"{duration:g} s against the chain ({paths['chain']['cpu_s']:.1f} s CPU):")
    for label in PATH_RUNS:
        p = paths[label]
        print(
            f"  {label:30s} {p['cpu_s']:5.1f} s CPU ({p['cpu_s'] / paths['chain']['cpu_s']:.2f}"
            f" x chain), bob path {p['path_in_amplitude']:.2g} of the amplitude (first half "
            f"{p['path_in_amplitude_first_half']:.2g})"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"step_us": steps, "stages_us": stages, "paths": paths}, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
