"""The three real-spring studies of issue 13 on the sweep's runner: integrators, spring mass, air.

Each study is cut to a few short runs (monkeypatched settings) and checked two ways: against the
direct library run the study made before it moved to the runner (``run_real_spring`` and
``measure_precession``: the same numbers, bit for bit, since the runner runs the same rollout),
and against physics that does not depend on the runner (RK4's error law, the tuning of
``tune``, dissipation). Together ~15 s on the project machine.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from reference import RIGID_BODY_STEP_DEG

import swingspring_mj as ss
from swingspring_mj import tune
from swingspring_mj.analysis import study_air_drag, study_integrators, study_spring_mass
from swingspring_mj.analysis.study_runs import point, run_records, workers_arg
from swingspring_mj.core._spring_options import SpringOptions, run_real_spring


def _measured(traj: ss.Trajectory) -> tuple[float, float]:
    res = ss.measure_precession(traj)
    return res.precession_per_cycle_deg, res.modulation_period_s


# ------------------------------------------------------------------------------ integrators
@pytest.fixture(scope="module")
def integrator_rows():
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(study_integrators, "QUICK_DTS_MS", (5.0,))
        yield study_integrators.compute(quick=True, workers=1, timing=False)


def test_integrator_rows_are_the_library_runs(integrator_rows):
    rows, ref_step, ref_period = integrator_rows
    assert [r.integrator for r in rows] == ["Euler", "implicit", "implicitfast", "RK4"]
    duration = study_integrators.QUICK_DURATION
    exact = ss.simulate("exact", ss.PAPER_STATE, ss.PAPER_PARAMS, duration=duration)
    assert (ref_step, ref_period) == _measured(exact)
    for row in rows:
        # the study's old path: run_real_spring with MuJoCo's integrator, one thread
        run = run_real_spring(
            ss.PAPER_STATE,
            ss.PAPER_PARAMS,
            duration=duration,
            dt=row.dt_ms * 1e-3,
            sample_dt=study_integrators.SAMPLE_DT,
            integrator=row.integrator,
            nthread=1,
        )
        assert (row.step_deg, row.period_s) == _measured(run.trajectory), row.integrator
        assert row.step_error_deg == abs(row.step_deg - ref_step)
        # the drift is the runner's (the full energy of the samples); MuJoCo's data.energy of
        # the old path agrees to its round-off, ~1e-11 of E0 (docs: the RK4 rows below 1e-9)
        e = run.trajectory.energy
        assert row.energy_drift == pytest.approx(
            np.max(np.abs(e - e[0])) / e[0], rel=1e-6, abs=2e-11
        )
        assert math.isnan(row.cost_s_per_s)  # timing=False


def test_integrator_errors_follow_their_order(integrator_rows):
    rows, _, _ = integrator_rows
    by = {r.integrator: r for r in rows}
    # RK4 at 5 ms: 4th order, 2.7e-5 deg (docs/integrators.txt, 400 s); the first-order
    # integrators are degrees off at any step of the table
    assert by["RK4"].step_error_deg < 1e-4
    assert by["RK4"].energy_drift < 1e-5
    for name in ("Euler", "implicit", "implicitfast"):
        assert by[name].step_error_deg > 1.0, name
    # implicitfast is Euler on this model (no velocity-dependent forces): the same numbers
    assert by["implicitfast"].step_deg == by["Euler"].step_deg
    # implicit Euler damps the motion, semi-implicit Euler does not: they differ
    assert by["implicit"].step_deg != by["Euler"].step_deg


def test_the_cost_is_a_timing_of_its_own():
    cost = study_integrators.step_cost("Euler", 10.0, steps=200, repeats=1)
    assert math.isfinite(cost) and cost > 0.0


def test_recommend_takes_the_cheapest_accurate_run():
    row = study_integrators.Row
    rows = [
        row("RK4", 1.0, 29.7, 1e-6, 167.0, 1e-6, 1e-9, 5e-3),
        row("RK4", 2.5, 29.7, 1e-5, 167.0, 1e-5, 5e-8, 2e-3),
        row("RK4", 5.0, 29.7, 3e-5, 167.0, 5e-5, 2e-6, 1e-3),  # drifts too much
        row("Euler", 1.0, 40.3, 10.5, 176.0, 8.9, 1e-2, 1e-4),  # inaccurate
        row("RK4", 0.5, math.nan, math.nan, math.nan, math.nan, math.nan, math.nan),
    ]
    assert study_integrators.recommend(rows) is rows[1]
    assert study_integrators.recommend(rows[3:]) is None


def test_run_records_are_the_same_in_a_pool_and_in_this_process():
    # the sweep's executor: a chunk's numbers do not depend on where it runs
    tasks = [
        (["mujoco"], point(i, ss.PAPER_STATE.scaled(6.0), ss.PAPER_PARAMS, 75.0, dt=dt))
        for i, dt in enumerate((0.0025, 0.005))
    ]
    here = run_records(tasks, workers=1)
    pool = run_records(tasks, workers=2)
    assert [[r["point"] for r in recs] for recs in here] == [[0], [1]]
    for a, b in zip(here, pool, strict=True):
        assert a[0]["status"] == b[0]["status"] == "ok"
        assert a[0]["values"].keys() == b[0]["values"].keys()
        for key, value in a[0]["values"].items():
            assert value == b[0]["values"][key] or (
                math.isnan(value) and math.isnan(b[0]["values"][key])
            )
    with pytest.raises(ss.SwingSpringError, match="workers = 0 is not allowed"):
        run_records(tasks, workers=0)


def test_workers_argument_is_a_positive_whole_number():
    import argparse

    assert workers_arg("3") == 3
    for bad in ("0", "-1", "two"):
        with pytest.raises(argparse.ArgumentTypeError, match="whole number"):
            workers_arg(bad)


# ----------------------------------------------------------------------------- spring mass
@pytest.fixture(scope="module")
def spring_mass_rows():
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(study_spring_mass, "QUICK_RATIOS", (0.0, 0.005))
        yield study_spring_mass.compute(quick=True, workers=1)


def test_spring_mass_rows_are_the_library_runs(spring_mass_rows):
    assert [(r.ratio, r.case) for r in spring_mass_rows] == [
        (0.0, "re-tuned"),
        (0.005, "re-tuned"),
        (0.005, "point-mass tuning"),
    ]
    for row in spring_mass_rows:
        job = (row.ratio, row.case, row.bob_mass_kg, row.segments, study_spring_mass.QUICK_DURATION)
        params, opts, dt = study_spring_mass._run(job)
        assert (opts.segments, opts.spring_mass_kg) == (row.segments, row.ratio * row.bob_mass_kg)
        run = run_real_spring(
            ss.PAPER_STATE, params, opts, duration=job[4], dt=dt, sample_dt=0.05, nthread=1
        )
        assert (row.step_deg, row.period_s) == _measured(run.trajectory), row


def test_a_retuned_coil_stays_resonant_and_an_untuned_one_does_not(spring_mass_rows):
    point_mass, retuned, untuned = spring_mass_rows
    # tune's bob makes the linearised model resonant (the fixed point to 1e-12 in the mass)
    assert retuned.tuning == pytest.approx(1.0, abs=1e-9)
    assert retuned.bob_mass_kg < point_mass.bob_mass_kg  # the coil carries part of M/3
    # the paper's point mass: 29.744 deg, 167.0 s (tests/test_studies.py); a re-tuned 5 g coil
    # moves it by < 0.05 deg (docs/spring_mass.txt: 0.008 deg), the untuned one by > 2 deg
    assert point_mass.step_deg == pytest.approx(RIGID_BODY_STEP_DEG, abs=1e-3)
    assert abs(retuned.step_deg - point_mass.step_deg) < 0.05
    assert untuned.tuning < 0.9995 and abs(untuned.step_deg - point_mass.step_deg) > 2.0


# --------------------------------------------------------------------------------- air drag
@pytest.fixture(scope="module")
def air():
    return study_air_drag.compute(scale=5.0, damping=0.01, duration=200.0)


def test_air_drag_run_is_the_library_run(air):
    res = tune(
        stiffness_n_per_m=study_air_drag.K,
        rest_length_m=study_air_drag.L0,
        spring_mass_kg=study_air_drag.SPRING_MASS,
        segments=study_air_drag.SEGMENTS,
        bob_radius_m=study_air_drag.BOB_RADIUS,
        gravity_m_s2=study_air_drag.G,
    )
    opts = SpringOptions.with_standard_air(
        spring_mass_kg=study_air_drag.SPRING_MASS,
        segments=study_air_drag.SEGMENTS,
        bob_radius_m=study_air_drag.BOB_RADIUS,
        damping_ns_per_m=0.01,
    )
    run = run_real_spring(
        ss.PAPER_STATE.scaled(5.0), res.params(), opts, duration=200.0, dt=0.00125
    )
    np.testing.assert_array_equal(air.energy, run.trajectory.energy)
    from swingspring_mj.measure._measure import DecayingMotionWarning

    with pytest.warns(DecayingMotionWarning, match="record means of a trend"):  # issue 20
        prec = ss.measure_precession(run.trajectory)
    np.testing.assert_array_equal(air.steps_deg, prec.steps_deg)
    np.testing.assert_array_equal(air.plateau_times_s, prec.plateau_times_s)
    # the energy the runs lose is what the drag and the damping dissipate (power >= 0): the
    # energy integral of the power, trapezoid rule on 0.05 s samples, to 1 % of the loss
    lost = run.trajectory.energy[0] - run.trajectory.energy[-1]
    dissipated = float(np.sum(0.5 * (run.power[1:] + run.power[:-1])) * 0.05)
    assert lost > 0.0 and dissipated == pytest.approx(lost, rel=0.01)


def test_air_drag_decays_the_swing(air):
    # only losses: the energy never rises beyond round-off (1e-12 of E0) and N falls
    assert np.all(np.diff(air.energy) <= 1e-12 * air.energy[0])
    n = air.n_scaled[np.isfinite(air.n_scaled)]
    assert n[-1] < 0.9 and air.steps_deg.size >= 3
