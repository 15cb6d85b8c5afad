"""One set of names for every precession measurement, and the typed fields of a trajectory.

A simulation's :class:`PrecessionResult` and a tracked clip's :class:`TrackedResult` both
implement :class:`PrecessionMeasurement`: the same attributes with the same meaning (issue 19,
deliverable 4). A trajectory carries its own small-oscillation frequencies and whether its
parameters are known as typed fields, mirrored into ``settings`` for the files.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from swingspring_mj import (
    OwnFrequencies,
    PrecessionMeasurement,
    PrecessionResult,
    TrackedResult,
    Trajectory,
    measure_file,
    measure_precession,
    measure_trajectory,
    precession_report,
    read_trajectory,
    simulate,
    trajectory_from_arrays,
    write_trajectory,
)
from swingspring_mj.cli.measure import sample_path
from swingspring_mj.measure._measure import linear_frequencies
from swingspring_mj.measure._result import MEASUREMENT_ATTRIBUTES, MEASUREMENT_JSON_KEYS


@pytest.fixture(scope="module")
def paper_run():
    return simulate("exact", duration=600.0, sample_dt=0.05)  # the paper's case, 3 cycles


@pytest.fixture(scope="module")
def simulated(paper_run):
    return measure_precession(paper_run)


@pytest.fixture(scope="module")
def tracked():
    return measure_file(sample_path(), warn=False)  # the shipped clip, windowed method


def _check_meaning(r: PrecessionMeasurement) -> None:
    """What every attribute means, checked on the numbers themselves."""
    assert isinstance(r, PrecessionMeasurement)
    steps, times, azimuth = (
        np.asarray(r.steps_deg),
        np.asarray(r.plateau_times_s),
        np.asarray(r.plateau_azimuth_deg),
    )
    assert isinstance(r.n_cycles, int) and r.n_cycles >= 2
    assert steps.shape == (r.n_cycles,)
    assert times.shape == azimuth.shape == (r.n_cycles + 1,)
    # a step is the turn from one plateau to the next; the precession is their mean
    np.testing.assert_allclose(np.diff(azimuth), steps, rtol=0, atol=1e-9)
    assert r.precession_per_cycle_deg == pytest.approx(float(np.mean(steps)), abs=1e-9)
    # the period is the mean spacing of the plateau maxima
    assert r.modulation_period_s == pytest.approx(float(np.mean(np.diff(times))), rel=1e-12)
    stderr = r.precession_per_cycle_stderr_deg
    assert stderr is None or (math.isfinite(stderr) and stderr > 0.0)


def test_both_results_expose_the_same_attributes_with_the_same_meaning(simulated, tracked):
    assert isinstance(simulated, PrecessionResult) and isinstance(tracked, TrackedResult)
    for r in (simulated, tracked):
        _check_meaning(r)
    assert simulated.precession_per_cycle_stderr_deg is None  # the conic fit gives none
    assert tracked.precession_per_cycle_stderr_deg > 0.0  # the windowed fit does
    # the shipped clip: the 23 degrees per cycle of its simulated lab spring
    assert tracked.precession_per_cycle_deg == pytest.approx(23.07, abs=0.05)


def test_a_simulation_measured_both_ways_gives_the_same_values(paper_run, simulated):
    """The conic method of ``measure_trajectory`` is ``measure_precession``: attribute by
    attribute, the same numbers under the same names."""
    via_tracked = measure_trajectory(paper_run, method="conic", warn=False)
    for name in MEASUREMENT_ATTRIBUTES:
        if name == "precession_per_cycle_stderr_deg":
            continue  # the tracked result adds the steps' error of the mean
        a, b = getattr(simulated, name), getattr(via_tracked, name)
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b), err_msg=name)


def test_the_json_reports_carry_the_attributes(paper_run, simulated, tracked):
    reports = (
        (simulated, json.loads(json.dumps(precession_report(paper_run, simulated)))),
        (tracked, json.loads(tracked.to_json())),
    )
    for r, report in reports:
        for name, key in MEASUREMENT_JSON_KEYS.items():
            value = getattr(r, name)
            if name == "precession_per_cycle_stderr_deg" and key not in report:
                assert value is None  # precession --json has no stderr key
                continue
            if isinstance(value, np.ndarray):
                value = [float(v) for v in value]
            assert report[key] == value, name


@pytest.mark.parametrize(
    ("old", "new"), [("precession_steps_deg", "steps_deg"), ("cycles", "n_cycles")]
)
def test_the_tracked_result_old_names_warn(tracked, old, new):
    with pytest.warns(DeprecationWarning, match=rf"TrackedResult\.{old} is now .*\.{new}"):
        value = getattr(tracked, old)
    np.testing.assert_array_equal(value, getattr(tracked, new))


# --------------------------------------------------------------------------- trajectories


def _bare(**kw) -> Trajectory:
    traj = simulate("exact", duration=2.0, sample_dt=0.5)
    return dataclasses.replace(traj, **kw)


def test_a_simulation_knows_its_parameters_and_data_do_not(paper_run):
    assert paper_run.params_known and paper_run.own_frequencies is None
    assert linear_frequencies(paper_run) == (paper_run.params.omega_R, paper_run.params.omega_Z)
    data = trajectory_from_arrays(paper_run.t, paper_run.x, paper_run.y)
    assert data.params_known is False
    assert data.settings["params_known"] is False  # the serialised form, as before


def test_own_frequencies_are_typed_and_mirrored_into_settings():
    own = OwnFrequencies(swing_rad_s=3.2, bounce_rad_s=6.4)
    traj = _bare(own_frequencies=own)
    assert traj.own_frequencies == own
    assert (traj.settings["swing_rad_s"], traj.settings["bounce_rad_s"]) == (3.2, 6.4)
    assert linear_frequencies(traj) == (3.2, 6.4)
    with pytest.raises(ValueError, match="disagrees with settings"):
        _bare(own_frequencies=own, settings={"swing_rad_s": 3.0, "bounce_rad_s": 6.4})
    with pytest.raises(ValueError, match=r"bounce_rad_s = -1.*finite and > 0"):
        OwnFrequencies(swing_rad_s=3.2, bounce_rad_s=-1.0)
    with pytest.raises(TypeError, match="params_known must be a bool"):
        _bare(params_known="no")


def test_settings_written_before_the_fields_fill_them(tmp_path):
    """A file of the first format (the frequencies and ``params_known`` only in ``settings``)
    loads into the typed fields; a written file keeps them."""
    old = _bare(settings={"swing_rad_s": 3.2, "bounce_rad_s": 6.4, "params_known": False})
    assert old.own_frequencies == OwnFrequencies(3.2, 6.4) and old.params_known is False
    back = read_trajectory(write_trajectory(old, tmp_path / "run.npz"))
    assert back.own_frequencies == old.own_frequencies and back.params_known is False
    # a simulation's settings stay as they were: no key added where the field is the default
    plain = _bare()
    assert "params_known" not in plain.settings and "swing_rad_s" not in plain.settings
