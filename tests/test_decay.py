"""Decay detected and named (issue 20, deliverable 3): the swing amplitude's decay time, the
trends of step and cycle per cycle, the record means labelled as such, and "irregular" only
for cycles that scatter about their trend.

The clips: the lab spring of ``analysis/make_tracked_sample.py`` (l = 0.4 m, 1 % detuned) with
internal damping 0.003 N s/m on MuJoCo, 240 s: the swing amplitude falls to 0.53 of its first
maximum (decay time 314 +- 9 s), the cycle lengthens from 20.5 to 24.2 s (+0.467 s per cycle)
and the step drifts by -0.69 deg per cycle; noiseless, and as a 30 fps clip with 0.5 mm noise,
3 % dropped frames and 0.1-frame jitter. Without damping: 20.05 s cycles, no decay.
"""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

from swingspring_mj import SpringOptions
from swingspring_mj.analysis.make_tracked_sample import degrade, lab_spring, lab_state
from swingspring_mj.cli import main
from swingspring_mj.core._spring_options import run_real_spring
from swingspring_mj.measure._decay import decay_note, decay_trend
from swingspring_mj.measure._measure import DecayingMotionWarning
from swingspring_mj.measure._tracked import measure_arrays


def test_decay_trend_of_an_exponential():
    t = np.arange(6) * 20.0 + np.cumsum(np.arange(6) * 0.5)
    amplitude = 0.04 * np.exp(-t / 300.0)
    steps = 16.0 - 0.7 * np.arange(5)
    trend = decay_trend(t, amplitude, steps)
    assert trend.decaying
    assert trend.decay_time_s == pytest.approx(300.0, rel=1e-12)
    assert trend.decay_time_stderr_s == pytest.approx(0.0, abs=1e-6)
    assert trend.step_slope_deg_per_cycle == pytest.approx(-0.7, rel=1e-12)
    assert trend.cycle_slope_s_per_cycle == pytest.approx(0.5, rel=1e-12)
    # a constant amplitude, and one that falls by less than 1 %: no decay
    assert not decay_trend(t, np.full(6, 0.04), steps).decaying
    assert not decay_trend(t, 0.04 * np.exp(-t / 1e5), steps).decaying


def test_the_decay_note_says_when_too_few_cycles_leave_the_trends_unmeasured():
    # three maxima: a decay time (three points on the log-amplitude line) but only two cycle
    # lengths and two steps, too few for a slope with an error (_line needs three)
    t = np.array([0.0, 20.0, 41.0])
    trend = decay_trend(t, 0.04 * np.exp(-t / 150.0), np.array([16.0, 15.5]))
    assert trend.decaying and trend.cycle_slope_s_per_cycle is None
    note = decay_note(trend, 15.75, 20.5)
    assert "n/a" not in note
    assert "too few cycles to measure how the cycle length and the step change" in note
    assert "decay time 150 +- " in note
    # with the trends measured, both appear with their errors
    t = np.arange(6) * 20.0 + np.cumsum(np.arange(6) * 0.5)
    note = decay_note(decay_trend(t, 0.04 * np.exp(-t / 300.0), 16.0 - 0.7 * np.arange(5)), 15, 21)
    assert "the cycle length changes by +0.5 +- " in note and "the step by -0.7 +- " in note


def _clip(damping: float, noise_m: float) -> dict[str, np.ndarray]:
    params = lab_spring()
    options = SpringOptions(damping_ns_per_m=damping)
    traj = run_real_spring(
        lab_state(params), params, options, duration=240.0, sample_dt=0.01
    ).trajectory
    noisy = noise_m > 0.0
    return degrade(traj, noise_m=noise_m, drop=0.03 if noisy else 0.0, jitter=0.1 if noisy else 0.0)


@pytest.mark.parametrize("noise_m", [0.0, 5e-4])
def test_a_decaying_clip_is_named_decaying_not_irregular(noise_m):
    clip = _clip(0.003, noise_m)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = measure_arrays(clip["t"], clip["x"], clip["y"])
    decay = res.decay
    assert decay["decaying"]
    assert decay["amplitude_ratio"] == pytest.approx(0.53, abs=0.02)
    assert decay["decay_time_s"] == pytest.approx(314.0, rel=0.05)
    assert 0.0 < decay["decay_time_stderr_s"] < 0.1 * decay["decay_time_s"]
    # the cycle lengthens and the step drifts, each well beyond its error
    assert decay["cycle_slope_s_per_cycle"] == pytest.approx(0.46, abs=0.03)
    assert decay["cycle_slope_s_per_cycle"] > 10 * decay["cycle_slope_stderr_s_per_cycle"]
    assert decay["step_slope_deg_per_cycle"] == pytest.approx(-0.7, abs=0.1)
    assert abs(decay["step_slope_deg_per_cycle"]) > 3 * decay["step_slope_stderr_deg_per_cycle"]
    text = " | ".join(res.warnings)
    assert "the swing amplitude decays" in text and "record means of a trend" in text
    assert "irregular" not in text and "not regular" not in text
    assert "noise" not in text.split("record means")[0]
    obj = json.loads(res.to_json())
    assert obj["decay"] == pytest.approx(decay)


def test_an_undamped_clip_has_no_decay():
    clip = _clip(0.0, 5e-4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = measure_arrays(clip["t"], clip["x"], clip["y"])
    assert not res.decay["decaying"] and res.decay["decay_time_s"] is None
    assert not any("decays" in w for w in res.warnings)
    assert abs(res.decay["cycle_slope_s_per_cycle"]) < 0.01


@pytest.mark.slow  # three runs: 1000 s of MuJoCo twice and 420 s of exact (~30 s)
def test_a_damping_run_reports_its_decay(capsys):
    argv = ["precession", "--damping", "0.003", "--duration", "1000"]
    # in-process main() installs no warning display (the console script does): catch it here
    with pytest.warns(DecayingMotionWarning, match="the swing amplitude decays"):
        assert main([*argv, "--json"]) == 0
    out = capsys.readouterr()
    decay = json.loads(out.out)["decay"]
    assert decay["decaying"] and decay["amplitude_ratio"] < 0.7
    assert math.isfinite(decay["decay_time_s"]) and decay["decay_time_stderr_s"] > 0
    assert decay["cycle_slope_s_per_cycle"] > 3 * decay["cycle_slope_stderr_s_per_cycle"]
    with pytest.warns(DecayingMotionWarning):
        assert main(argv) == 0
    text = capsys.readouterr().out
    assert "record mean of a decaying run" in text and "decay time" in text
    # the undamped point mass: no decay
    assert main(["precession", "--engine", "exact", "--duration", "420", "--json"]) == 0
    assert not json.loads(capsys.readouterr().out)["decay"]["decaying"]


def test_one_branch_convention_for_steps():
    # the principal value modulo 180 deg and, near +-90 deg, both senses (issue 20)
    from swingspring_mj.measure._measure import STEP_BRANCH, step_branches

    assert step_branches(164.07) == (pytest.approx(-15.93), None)
    assert step_branches(29.7) == (pytest.approx(29.7), None)
    assert step_branches(85.0) == (pytest.approx(85.0), pytest.approx(-95.0))
    assert step_branches(-95.0) == (pytest.approx(85.0), pytest.approx(-95.0))
    assert step_branches(90.0) == (pytest.approx(90.0), pytest.approx(-90.0))
    assert "continuous" in STEP_BRANCH


def test_the_plot_of_a_decaying_clip_shows_the_decay_and_the_trends(tmp_path):
    from swingspring_mj.measure._tracked_plot import plot_tracked

    clip = _clip(0.003, 5e-4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = measure_arrays(clip["t"], clip["x"], clip["y"])
    captured = {}
    import matplotlib.figure

    original = matplotlib.figure.Figure.savefig

    def keep(fig, *args, **kwargs):
        captured["fig"] = fig
        return original(fig, *args, **kwargs)

    matplotlib.figure.Figure.savefig = keep
    try:
        path = plot_tracked(res, tmp_path / "decay.png")
    finally:
        matplotlib.figure.Figure.savefig = original
    assert path.stat().st_size > 10_000
    legends = [ax.get_legend() for ax in captured["fig"].axes if ax.get_legend()]
    labels = [t.get_text() for legend in legends for t in legend.texts]
    text = " | ".join(labels)
    tau, err = res.decay["decay_time_s"], res.decay["decay_time_stderr_s"]
    assert f"= {tau:.4g}" in text and f"{err:.2g} s" in text  # the decay time and its error
    slope = res.decay["cycle_slope_s_per_cycle"]
    assert f"cycle length: slope {slope:+.3g}" in text and "s per cycle" in text
    assert "step: slope" in text and "deg per cycle" in text
    # a clip without decay keeps the three panels (and the path's colour bar)
    still = _clip(0.0, 5e-4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plain = measure_arrays(still["t"], still["x"], still["y"])
    matplotlib.figure.Figure.savefig = keep
    try:
        plot_tracked(plain, tmp_path / "plain.png")
    finally:
        matplotlib.figure.Figure.savefig = original
    assert not any("decay" in ax.get_title() for ax in captured["fig"].axes)
    assert len(captured["fig"].axes) == 4
