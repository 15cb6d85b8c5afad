"""The three models of a massive coil (issue 24) and the engines' compute model.

The tendon coil (point masses on world slides joined by spring tendons, the tilting rotary
inertia on its bob) against the ball-joint chain: the choice of ``coil_model="auto"``, the
diagonal mass matrix, the same modes and the same bob path where they are the same physics,
its energy, angular momentum and damping. The tree tendon coil (``coil_model="tree"``: the
rings' tilt as tendon armature on a tree of nodes): MuJoCo's armature rule that needs the
tree, the chain's modes, its rest, start, energy, model file and command line. The compute model
(``build_model(compute=True)``): without the viewer's tendon, the energy flag and the
constraint stage, the same steps bit for bit. The continuum check (``beta tan beta = M/m``)
of the three coils is in test_real_spring.py.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import replace

import mujoco
import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._model import build_model
from swingspring_mj.core._params import PAPER_PARAMS, SpringParams
from swingspring_mj.core._state import PAPER_STATE, InitialState, paper_to_qpos_qvel
from swingspring_mj.core._tune import small_oscillations
from swingspring_mj.core.real_spring.engine import run_real_spring
from swingspring_mj.core.real_spring.geometry import (
    coil_kind,
    pendular_moment,
    segment_lengths,
    tilt_inertia,
)
from swingspring_mj.core.real_spring.options import SpringOptions

rollout = importlib.import_module("mujoco.rollout")

# the tuned spring of a 0.1 kg coil in 16 segments (swingspring tune, chain)
TUNED = SpringParams(m=0.9500075958, l=1.000001899, g=PAPER_PARAMS.g, k=PAPER_PARAMS.k)


def _opts(coil: str, **kw) -> SpringOptions:
    return SpringOptions(spring_mass_kg=kw.pop("spring_mass_kg", 0.1), coil_model=coil, **kw)


# ------------------------------------------------------------------------------ the choice
def test_auto_takes_the_tendons_where_they_are_the_chains_physics():
    p = PAPER_PARAMS
    assert coil_kind(p, SpringOptions(spring_mass_kg=0.1, segments=16)) == "tendons"
    # bending stiffness lives in the chain's ball joints only
    bent = SpringOptions(spring_mass_kg=0.1, segments=16, bending_stiffness_nm_per_rad=0.1)
    assert coil_kind(p, bent) == "chain"
    # a finite bob rocks on the coil's last segment
    assert coil_kind(p, SpringOptions(spring_mass_kg=0.1, segments=4, bob_radius_m=0.03)) == (
        "chain"
    )
    # one segment, and the paper's point mass: the XML's ball and slide
    assert coil_kind(p, SpringOptions(spring_mass_kg=0.1, segments=1)) == "chain"
    assert coil_kind(p, SpringOptions()) == "chain"
    # forced either way; the tree only so
    assert coil_kind(p, _opts("chain", segments=16)) == "chain"
    assert coil_kind(p, _opts("tendons", segments=4, bob_radius_m=0.03)) == "tendons"
    assert coil_kind(p, _opts("tree", segments=4, bob_radius_m=0.03)) == "tree"


def test_a_forced_coil_model_that_cannot_be_is_refused():
    for coil in ("tendons", "tree"):
        with pytest.raises(InputError, match=f"coil model '{coil}' has no bending") as err:
            _opts(coil, segments=4, bending_stiffness_nm_per_rad=0.1)
        assert err.value.parameter == "coil_model"
    with pytest.raises(InputError, match="needs a massive coil") as err:
        SpringOptions(coil_model="chain")
    assert err.value.parameter == "coil_model"
    # one segment is the chain's ball and slide (a one-segment tree's file could not tell its
    # bob's mass from its coil's: the frame carries no twist inertia)
    with pytest.raises(InputError, match="'tree' needs two or more segments") as err:
        _opts("tree", segments=1)
    assert err.value.parameter == "coil_model"
    with pytest.raises(InputError, match="coil model 'beads' is not known"):
        _opts("beads", segments=4)


def test_the_criterion_numbers():
    # the rings' inertia that tilts with the coil, against the pendular moment about the pivot
    o = SpringOptions(spring_mass_kg=0.1, segments=16)
    assert tilt_inertia(PAPER_PARAMS, o) == pytest.approx(0.5 * 0.1 * 0.02**2 * 15.5 / 16)
    eps = tilt_inertia(PAPER_PARAMS, o) / pendular_moment(PAPER_PARAMS, o)
    assert 1.5e-5 < eps < 2.5e-5


# --------------------------------------------------------------------------- the structure
def test_the_tendon_coil_has_a_diagonal_mass_matrix_and_hangs_at_rest():
    n = 8
    model = build_model(TUNED, options=_opts("tendons", segments=n))
    assert model.nv == 3 * (n - 1) + 4  # three slides a node, the bob's ball and slide
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert np.max(np.abs(data.qacc)) < 1e-9  # at rest in qpos0 (rounding of the tendons)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    off = full - np.diag(np.diag(full))
    nodes = 3 * (n - 1)
    assert not np.any(off[:nodes]) and not np.any(off[:, :nodes])  # nodes: diagonal
    chain = build_model(TUNED, options=_opts("chain", segments=n))
    # the chain's nested bodies: every dof couples to every other, the sparse matrix is full
    assert chain.nv == 4 * n and chain.nM == chain.nv * (chain.nv + 1) // 2
    assert model.nM < 3 * model.nv
    # the drawn coil hangs straight, node by node, as the chain's
    from swingspring_mj.core._spring_options import coil_points

    pts = coil_points(model, data)
    assert pts.shape == (n + 1, 3) and np.allclose(pts[:, :2], 0.0)
    lengths = segment_lengths(TUNED, _opts("tendons", segments=n))
    assert np.allclose(-np.diff(pts[:, 2]), lengths, rtol=1e-12)


def test_the_two_coils_have_the_same_modes():
    # the rings' tilting inertia on the tendon coil's bob: the swing to 1e-8, the bounce to
    # rounding (measured 5.9e-9 and 1.2e-11); without it the swing would be 1e-5 off
    w = {c: small_oscillations(TUNED, _opts(c, segments=16)) for c in ("chain", "tendons")}
    assert w["tendons"].swing_rad_s == pytest.approx(w["chain"].swing_rad_s, rel=1e-8)
    assert w["tendons"].bounce_rad_s == pytest.approx(w["chain"].bounce_rad_s, rel=1e-10)
    assert w["tendons"].coupling < 1e-9


def _paths(coil_radius: float, duration: float) -> tuple[np.ndarray, np.ndarray, float]:
    runs = [
        run_real_spring(
            PAPER_STATE,
            TUNED,
            _opts(c, segments=16, coil_radius_m=coil_radius),
            duration=duration,
            nthread=1,
        ).trajectory
        for c in ("chain", "tendons")
    ]
    amp = float(np.max(np.hypot(runs[0].x, runs[0].y)))
    return runs[0].pos, runs[1].pos, amp


def test_the_bob_follows_the_chain():
    # a thin coil (rings' inertia 1e-8 of the default): the same physics, the bob within 1e-5
    # of the swing amplitude (measured over 20 s: 3.6e-9; over 1000 s 6.4e-8,
    # benchmarks/bench_real_spring.py)
    chain, tendons, amp = _paths(1e-4, 20.0)
    assert np.max(np.linalg.norm(tendons - chain, axis=1)) < 1e-7 * amp
    # the default 2 cm coil: the rings tilt with their own segment in the chain, with the
    # pivot's line here; the coil's own vibrations differ by 9.1e-5 of the amplitude in 20 s
    # (1.1e-4 over 1000 s, bounded), 50x below the chain's 16-to-32-segment difference
    chain, tendons, amp = _paths(0.02, 20.0)
    assert np.max(np.linalg.norm(tendons - chain, axis=1)) < 2e-4 * amp


def test_the_tendon_coil_conserves_and_dissipates_like_the_chain():
    params = SpringParams(m=1.0, l=1.0, g=PAPER_PARAMS.g, k=PAPER_PARAMS.k)
    free = run_real_spring(PAPER_STATE, params, _opts("tendons", segments=8), duration=20.0)
    tr = free.trajectory
    # RK4 at the default 2.5 ms damps the coil's fastest vibrations a little (measured 1.9e-6
    # of the energy in 20 s, the chain the same; docs/real_spring.md, "Time step")
    assert np.max(np.abs(tr.energy - tr.energy[0])) < 3e-6 * tr.energy[0]
    assert np.max(np.abs(tr.angular_momentum - tr.angular_momentum[0])) < 1e-9 * abs(
        tr.angular_momentum[0]
    )
    assert np.all(free.power == 0.0)
    # the chain's energy of the same state: the same function of the same configuration
    chain = run_real_spring(PAPER_STATE, params, _opts("chain", segments=8), duration=0.05)
    assert chain.trajectory.energy[0] == pytest.approx(tr.energy[0], rel=1e-10)
    assert chain.trajectory.angular_momentum[0] == pytest.approx(tr.angular_momentum[0], rel=1e-10)
    # the tendons' damping: the energy lost is the integrated dissipated power
    st = InitialState((0.05, 0.0, 0.03), (0.0, 0.05, 0.0))
    opts = _opts("tendons", segments=4, damping_ns_per_m=0.05)
    run = run_real_spring(st, params, opts, duration=10.0, dt=0.001, sample_dt=0.001)
    e = run.trajectory.energy
    assert np.all(run.power >= 0.0) and e[-1] < 0.95 * e[0]
    loss = e[0] - e
    dissipated = cumulative_trapezoid(run.power, run.trajectory.t, initial=0.0)
    assert np.max(np.abs(loss - dissipated)) < 1e-5 * loss[-1]
    assert run.trajectory.settings["coil_model"] == "tendons"


def test_the_straight_initial_state_of_the_tendon_coil():
    opts = SpringOptions(spring_mass_kg=0.2, segments=6)
    st = InitialState((0.03, -0.02, 0.04), (0.01, 0.05, -0.02))
    for coil in ("chain", "tendons"):
        tr = run_real_spring(st, TUNED, _opts(coil, segments=6, spring_mass_kg=0.2), duration=0.05)
        assert tr.trajectory.pos[0] == pytest.approx(st.pos, abs=1e-14)
        assert tr.trajectory.vel[0] == pytest.approx(st.vel, abs=1e-14)
    assert opts.coil_model == "auto"


# ---------------------------------------------------------------- the tree tendon coil
def test_mujoco_keeps_tendon_armature_within_one_tree_only():
    # Why the rings' tilt is not the armature of x_i - x_(i-1) between nodes on world slides:
    # MuJoCo adds a tendon's armature a J'J to the mass matrix only where its sparse pattern
    # has an entry (a dof and its ancestors). Two bodies of separate trees lose the coupling
    # -a (kept: the diagonal a each); one below the other keep it. Should MuJoCo ever couple
    # separate trees, this fails and the nodes on world slides could carry the rings' tilt.
    def coupling(nested: bool) -> float:
        inner = '<body name="b"><joint name="x2" type="slide" axis="1 0 0"/>'
        inner += '<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body>'
        a = '<body name="a"><joint name="x1" type="slide" axis="1 0 0"/>'
        a += '<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>'
        bodies = a + inner + "</body>" if nested else a + "</body>" + inner
        xml = (
            f'<mujoco><worldbody>{bodies}</worldbody><tendon><fixed armature="0.5">'
            '<joint joint="x2" coef="1"/><joint joint="x1" coef="-1"/></fixed></tendon></mujoco>'
        )
        model = mujoco.MjModel.from_xml_string(xml)
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        full = np.zeros((2, 2))
        mujoco.mj_fullM(model, data, full)
        assert full[0, 0] >= 1.5 and full[1, 1] == pytest.approx(1.5)
        return float(full[0, 1])

    assert coupling(nested=False) == 0.0  # -0.5 dropped
    assert coupling(nested=True) == pytest.approx(1.0 - 0.5)  # the child's mass, less a


@pytest.mark.parametrize("coil_radius", [0.02, 0.05])
def test_the_tree_coil_has_every_mode_of_the_chain(coil_radius):
    # the rings tilt as the chain tilts them to second order about rest, so every swing
    # mode (the coil's bending modes too) is the chain's: measured 1.2e-11, the finite
    # differences of the linearisation; the default tendon coil's bending modes are 7e-4 to
    # 3e-2 off at 4 segments (it tilts every ring with the pivot's line)
    opts = {c: _opts(c, segments=4, coil_radius_m=coil_radius) for c in ("chain", "tree")}
    w = {c: small_oscillations(TUNED, o) for c, o in opts.items()}
    ratio = w["tree"].swing_all_rad_s / w["chain"].swing_all_rad_s
    assert np.max(np.abs(ratio - 1.0)) < 1e-9
    assert w["tree"].bounce_rad_s == pytest.approx(w["chain"].bounce_rad_s, rel=1e-9)


def test_the_tree_coil_hangs_at_rest_and_starts_straight():
    n = 16
    opts = _opts("tree", segments=n)
    model = build_model(TUNED, options=opts)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert np.max(np.abs(data.qacc)) < 1e-9
    # a node tree log2(n) deep: the sparse mass matrix grows as n log n, not n^2
    assert model.nv == 3 * n and model.nM < 12 * model.nv
    st = InitialState((0.03, -0.02, 0.04), (0.01, 0.05, -0.02))
    run = run_real_spring(st, TUNED, opts, duration=0.05)
    assert run.trajectory.pos[0] == pytest.approx(st.pos, abs=1e-14)
    assert run.trajectory.vel[0] == pytest.approx(st.vel, abs=1e-14)
    # every node on the line from the pivot to the bob, at D_j / l of the way
    from swingspring_mj.core._spring_options import coil_points
    from swingspring_mj.core.real_spring.engine import real_state_to_qpos_qvel

    data.qpos[:], data.qvel[:] = real_state_to_qpos_qvel(st.pos, st.vel, TUNED, opts, model)
    mujoco.mj_forward(model, data)
    pts = coil_points(model, data)
    depth = np.cumsum(segment_lengths(TUNED, opts))
    assert np.allclose(pts[1:] - pts[0], np.outer(depth / TUNED.l, pts[-1] - pts[0]), atol=1e-14)


def test_the_tree_coil_conserves_the_energy_like_the_chain():
    params = SpringParams(m=1.0, l=1.0, g=PAPER_PARAMS.g, k=PAPER_PARAMS.k)
    tr = run_real_spring(PAPER_STATE, params, _opts("tree", segments=8), duration=20.0)
    assert tr.trajectory.settings["coil_model"] == "tree"
    e = tr.trajectory.energy
    # MuJoCo's energy counts the tendons' armature; RK4 damps the fastest vibrations as in
    # the chain (measured 1.9e-6 in 20 s)
    assert np.max(np.abs(e - e[0])) < 3e-6 * e[0]
    chain = run_real_spring(PAPER_STATE, params, _opts("chain", segments=8), duration=0.05)
    assert chain.trajectory.energy[0] == pytest.approx(e[0], rel=1e-10)


def test_the_tree_coil_in_air_with_a_finite_bob():
    # the frame carries a vanishing fluid geom: without it MuJoCo's inertia-box drag took the
    # massless frame for a box of sqrt(c / mass) ~ 6 km and the first step was NaN
    params = SpringParams(m=1.0, l=1.0, g=PAPER_PARAMS.g, k=PAPER_PARAMS.k)
    opts = SpringOptions.with_standard_air(
        spring_mass_kg=0.1, segments=4, bob_radius_m=0.03, coil_model="tree"
    )
    run = run_real_spring(
        InitialState((0.05, 0.0, 0.03), (0.0, 0.05, 0.0)), params, opts, duration=4.0
    )
    e = run.trajectory.energy
    lost = e[0] - e[-1]
    dissipated = cumulative_trapezoid(run.power, run.trajectory.t, initial=0.0)[-1]
    # measured 1.1e-4 relative over 10 s: the trapezoid over 0.05 s samples
    assert lost > 0.0 and dissipated == pytest.approx(lost, rel=1e-3)
    # a finite bob tilts with the last segment as in the chain: the same modes (measured to
    # the printed digits; the default tendon coil's second swing mode is 7 % off)
    w = {c: small_oscillations(params, replace(opts, coil_model=c)) for c in ("chain", "tree")}
    ratio = w["tree"].swing_all_rad_s / w["chain"].swing_all_rad_s
    assert np.max(np.abs(ratio - 1.0)) < 1e-9


def test_a_tree_coil_file_reads_back_and_runs_bit_for_bit(tmp_path):
    from swingspring_mj.core._mjcf import write_model
    from swingspring_mj.core._model_file import load_model_file, run_model_file

    opts = SpringOptions(spring_mass_kg=0.1, segments=5, coil_radius_m=0.03, coil_model="tree")
    path, _ = write_model(tmp_path / "tree.xml", TUNED, opts)
    ref = run_real_spring(PAPER_STATE, TUNED, opts, duration=2.0).trajectory
    mf = load_model_file(path)
    assert mf.kind == "tree" and mf.options == opts and mf.params == TUNED
    run = run_model_file(mf, duration=2.0).trajectory
    for name in ("pos", "vel", "energy"):
        assert np.array_equal(getattr(run, name), getattr(ref, name)), name


def test_the_tree_coil_on_the_command_line_is_the_chain_and_its_file_is_itself(tmp_path, capsys):
    import json

    from swingspring_mj import cli

    def precession(*words: str) -> dict:
        assert cli.main(["precession", "--duration", "120", "--json", *words]) == 0
        return json.loads(capsys.readouterr().out)

    tree = precession("--spring-mass", "0.1", "--coil-model", "tree")
    chain = precession("--spring-mass", "0.1", "--coil-model", "chain")
    assert tree["coil_model"] == "tree" and chain["coil_model"] == "chain"
    assert tree["spring_options"]["coil_model"] == "tree"
    # The tree's bob leaves the chain's path by 2e-7 of the swing amplitude over 1000 s
    # (benchmarks/bench_real_spring.py), so its azimuth at a plateau (the horizontal swing near
    # its amplitude) by at most 2e-7 rad = 1.15e-5 deg, a step between two plateaus by twice
    # that; the modulation's phase by at most 2e-7 rad too, its period by 2e-7 T / 2 pi =
    # 1.4e-6 s. Measured over these 120 s: 1.1e-7 deg and 8e-8 s; the default tendon coil
    # (every ring's tilt on the bob) is 2.0e-4 deg and 3.5e-5 s off, so the bounds tell them apart.
    bound = 2e-7
    step = 2.0 * math.degrees(bound)
    assert tree["precession_per_cycle_deg"] == pytest.approx(
        chain["precession_per_cycle_deg"], abs=step
    )
    for a, b in zip(tree["plateau_azimuth_deg"], chain["plateau_azimuth_deg"], strict=True):
        assert a == pytest.approx(b, abs=math.degrees(bound))
    period = chain["modulation_period_s"]
    assert tree["modulation_period_s"] == pytest.approx(period, abs=bound * period / (2 * math.pi))
    # the saved model reads back as the tree and runs bit for bit as the options did
    path = tmp_path / "t.xml"
    words = ["model", "--spring-mass", "0.1", "--coil-model", "tree", "--out", str(path)]
    assert cli.main(words) == 0
    capsys.readouterr()
    loaded = precession("--model", str(path))
    assert loaded["coil_model"] == "tree" and loaded["model_file"]["kind"] == "tree"
    skip = {"wall_time_s", "spring_options", "model_file"}
    assert {k: v for k, v in loaded.items() if k not in skip} == {
        k: v for k, v in tree.items() if k not in skip
    }


# ------------------------------------------------------------------------- compute model
def _steps(model: mujoco.MjModel, qpos, qvel, nstep: int = 4000) -> np.ndarray:
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    data.qvel[:] = qvel
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    init = np.empty((1, mujoco.mj_stateSize(model, spec)))
    mujoco.mj_getState(model, data, init[0], spec)
    state, sensors = rollout.rollout(model, data, init, nstep=nstep)
    return np.concatenate([state[0], sensors[0]], axis=1)


@pytest.mark.parametrize(
    "options", [None, _opts("chain", segments=4), _opts("tendons", segments=4)]
)
def test_the_compute_model_steps_bit_for_bit_like_the_viewers(options):
    view = build_model(TUNED, options=options)
    comp = build_model(TUNED, options=options, compute=True)
    tendon = mujoco.mjtObj.mjOBJ_TENDON
    assert mujoco.mj_name2id(view, tendon, "spring_coil") >= 0
    assert mujoco.mj_name2id(comp, tendon, "spring_coil") < 0
    assert view.opt.enableflags & mujoco.mjtEnableBit.mjENBL_ENERGY
    assert not comp.opt.enableflags & mujoco.mjtEnableBit.mjENBL_ENERGY
    assert comp.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    assert not view.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    if options is None:
        qpos, qvel = paper_to_qpos_qvel(PAPER_STATE.pos, PAPER_STATE.vel, TUNED)
    else:
        from swingspring_mj.core.real_spring.engine import real_state_to_qpos_qvel

        qpos, qvel = real_state_to_qpos_qvel(PAPER_STATE.pos, PAPER_STATE.vel, TUNED, options, view)
    assert np.array_equal(_steps(view, qpos, qvel), _steps(comp, qpos, qvel))


def test_the_compute_model_is_no_scene():
    with pytest.raises(InputError, match="not a scene"):
        build_model(TUNED, scene=True, compute=True)
