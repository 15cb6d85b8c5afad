"""The camera experiment of :mod:`swingspring_mj.analysis.monodromy_lab`: the fade time, the
tracked measurement of a real spring's loop point, the loop's change and its margin."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swingspring_mj.analysis import monodromy as mono
from swingspring_mj.analysis import monodromy_lab as lab
from swingspring_mj.analysis import study_air_drag as air


def _decay(tau: float, t_end: float) -> air.AirDragData:
    t = np.arange(0.0, t_end, 0.5)
    n = 1.0 / (1.0 + t / tau) ** 2  # quadratic drag: the amplitude goes as 1 / (1 + t/tau)
    z = np.zeros(0)
    return air.AirDragData(t, n, n, n, n, z, z, 1.0, 0.5, 1.0, t_end, 5.0, 0.0)


def test_the_fade_time_is_when_the_swing_energy_halves():
    assert air.half_time_s(_decay(2000.0, 3000.0)) == pytest.approx(
        (math.sqrt(2.0) - 1.0) * 2000.0, rel=1e-4
    )
    assert math.isnan(air.half_time_s(_decay(2000.0, 500.0)))  # never halves in the run


def test_the_short_coil_is_retuned_with_its_mass_ratio():
    res, opts, big_m = lab.tuned_coil(lab.COILS[2])
    assert big_m / res.bob_mass_kg == pytest.approx(0.3, rel=1e-6)
    assert res.tuning_ratio == pytest.approx(1.0, abs=1e-9)
    assert opts.has_air and opts.segments == 4


@pytest.fixture(scope="module")
def demo_point():
    """One point of the demo coil's encircling loop at the demonstration amplitude, 150 s."""
    coil = lab.COILS[0]
    res, options, _ = lab.tuned_coil(coil)
    params = res.params()
    N = (lab.SCALE * math.sqrt(mono.paper_N()) * params.l) ** 2
    jc, eta = mono.loop_plane_points("around", mono.DEFAULT_RADIUS, mono.MIN_POINTS)[2]
    state = mono.state_at(float(jc), float(eta), N, params)
    return lab._run_point(state, params, options, 150.0, lab.SEED)


def test_the_camera_clip_measures_the_step_of_the_full_record(demo_point):
    p = demo_point
    assert p["status"] == "ok" and p["camera_cycles"] >= 2
    # the tracked measurement of the degraded clip agrees with the clean record's step
    assert abs(p["camera_step_deg"] - p["clean_step_deg"]) < 3 * p["camera_stderr_deg"] + 0.005
    assert p["camera_noise_m"] == pytest.approx(lab.NOISE_M, rel=0.25)
    assert p["camera_samples"] < 150.0 * lab.FPS  # frames were dropped
    assert p["cycles_needed"] is not None and p["stderr_at_needed_deg"] <= lab.RESOLVED_DEG


def test_the_loop_summary_counts_the_turn_and_its_margin():
    n = mono.MIN_POINTS
    true = np.linspace(80.0, -250.0, n)  # a step falling by 30 deg per point: -360 closed
    seen = [float(v) for v in 90.0 - np.mod(90.0 - true, 180.0)]
    rows = [
        {
            "index": k,
            "camera_step_deg": seen[k] + 0.01,
            "camera_stderr_deg": 0.02,
            "second_order_step_deg": seen[k],
            "step_at_needed_deg": seen[k],
            "next_order_estimate_deg": 0.01,
            "cycles_needed": 2,
        }
        for k in range(n)
    ]
    out = lab._loop_summary(rows)
    assert out["change_deg"] == pytest.approx(-360.0)
    assert out["monodromy_number"] == -1
    gaps = np.abs(np.diff(np.append(true, true[0] - 360.0)))
    assert out["worst_margin_deg"] == pytest.approx(90.0 - gaps.max())
    assert out["worst_margin_in_stderr"] == pytest.approx(
        (90.0 - gaps.max()) / math.hypot(0.02, 0.02)
    )
    assert out["max_abs_camera_minus_point_mass_deg"] == pytest.approx(0.0, abs=1e-9)
    assert out["cycles_needed_max"] == 2 and out["unresolved"] == []


def test_an_unknown_coil_is_refused(capsys):
    with pytest.raises(SystemExit) as exc:
        lab.main(["--coils", "nope", "--out", "unused"])
    assert exc.value.code == 2
    assert "unknown coil 'nope'" in capsys.readouterr().err


def test_the_json_is_strict():
    out = lab._plain({"a": math.nan, "b": [np.float64(1.5), np.int64(2)], "c": None})
    assert out == {"a": None, "b": [1.5, 2], "c": None}
