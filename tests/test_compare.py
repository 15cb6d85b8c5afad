"""The ``compare`` command: every engine from the paper's state, measured by one yardstick.

The paper's 1000 s case runs once per module (five engines, ~25 s on the project machine);
every check below reads that one comparison.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from reference import STEP_DEG

from swingspring_mj import ENGINES, PAPER_PARAMS, PAPER_STATE, SpringParams, cli
from swingspring_mj.analysis.compare import compare_engines, error_series

# Precession per modulation cycle (degrees) of the paper's case, 1000 s sampled every 0.05 s,
# conic-fit azimuth (the table in swingspring_mj/_precession.py): the averaged equations give
# Lynch's Theta, the cubic equations add their O(eps^2) correction, and the full nonlinear
# motion (MuJoCo and the independent exact ODE, equal to 1e-8 m) precesses 0.22 deg less.
EXPECTED_STEP_DEG = {
    e: STEP_DEG[e] for e in ("mujoco", "exact", "cubic", "modulation", "closed-form")
}
# the rigid body's and the cubic's values are rounded to 1e-4 deg; the measurement is repeatable
# to < 1e-5 deg
STEP_TOL_DEG = 1e-3

PRECESSION_KEYS = {
    "engine",
    "ic",
    "params",
    "derived",
    "duration_s",
    "sample_dt_s",
    "invariants",
    "modulation_period_s",
    "precession_per_cycle_deg",
    "precession_step_std_deg",
    "precession_steps_deg",
    "cycles",
    "azimuth_total_deg",
    "azimuth_series_change_deg",
    "azimuth_largest_jump_deg",
    "plateau_times_s",
    "plateau_azimuth_deg",
    "degenerate_triples_bridged",
    "azimuth_source",
    "conservation",
    "energy_conservation",
    "theory",
    "decay",
    "step_branch",
    "precession_per_cycle_principal_deg",
    "precession_per_cycle_alternative_deg",
    "wall_time_s",
}
ERROR_KEYS = {"max_position_error_m", "final_position_error_m", "max_azimuth_error_deg"}


@pytest.fixture(scope="module")
def paper_json(tmp_path_factory):
    """``swingspring compare --duration 1000 --json --plot FILE`` on the paper's case."""
    import contextlib
    import io

    plot = tmp_path_factory.mktemp("compare") / "compare.png"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = cli.main(["compare", "--duration", "1000", "--json", "--plot", str(plot)])
    assert code == 0
    return json.loads(buf.getvalue()), plot


def test_json_is_keyed_by_engine_with_precession_keys_and_errors(paper_json):
    data, _ = paper_json
    assert list(data) == list(ENGINES)
    for name, entry in data.items():
        assert entry["engine"] == name
        assert set(entry) == PRECESSION_KEYS | ERROR_KEYS, name


def test_precession_per_cycle_of_each_engine(paper_json):
    data, _ = paper_json
    for name, expected in EXPECTED_STEP_DEG.items():
        assert data[name]["precession_per_cycle_deg"] == pytest.approx(expected, abs=STEP_TOL_DEG)
        assert data[name]["cycles"] == 5
        # the total is the sum of the steps between the first and the last plateau
        assert data[name]["azimuth_total_deg"] == pytest.approx(
            sum(data[name]["precession_steps_deg"]), abs=1e-9
        )


def test_errors_against_mujoco(paper_json):
    data, _ = paper_json
    ref = data["mujoco"]
    assert ref["max_position_error_m"] == 0.0 and ref["max_azimuth_error_deg"] == 0.0
    # exact and mujoco agree to 1e-8 m over 200 s (tests of the engines); 1000 s stays < 1e-7 m
    assert data["exact"]["max_position_error_m"] < 1e-7
    assert data["exact"]["max_azimuth_error_deg"] < 1e-4
    # the approximations drift: after five cycles their azimuth is ahead by about
    # 5 x (29.965 - 29.744) = 1.1 deg, and their positions differ at the mm level
    for name in ("cubic", "modulation", "closed-form"):
        assert 0.9 < data[name]["max_azimuth_error_deg"] < 1.5, name
        assert 1e-5 < data[name]["max_position_error_m"] < 1e-2, name
        assert data[name]["final_position_error_m"] <= data[name]["max_position_error_m"]
    # the closed form is the modulation engine's exact solution: the same motion
    assert data["closed-form"]["max_position_error_m"] == pytest.approx(
        data["modulation"]["max_position_error_m"], rel=1e-4
    )


def test_plot_written(paper_json):
    _, plot = paper_json
    assert plot.stat().st_size > 10_000
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(plot.parent.glob(".*.part"))  # atomic write left no temporary


def test_figure_gives_each_engine_one_colour_and_one_legend():
    from swingspring_mj.analysis.compare import comparison_figure

    # two subsets in different orders: an engine keeps its colour whichever others ran
    colours = {}
    for engines in (("mujoco", "cubic", "modulation"), ("modulation", "exact")):
        cmp = compare_engines(PAPER_STATE, PAPER_PARAMS, duration=420.0, engines=engines)
        fig = comparison_figure(cmp)
        lines = [ln for ax in fig.axes for ln in ax.get_lines() if not ln.get_label()[0] == "_"]
        assert {ln.get_label() for ln in lines} == set(engines)
        for ln in lines:
            colours.setdefault(ln.get_label(), set()).add(ln.get_color())
        assert all(ax.get_legend() is None for ax in fig.axes)  # one figure legend instead
        assert [t.get_text() for t in fig.legends[0].get_texts()] == list(engines)
    assert all(len(c) == 1 for c in colours.values()), colours
    assert len({next(iter(c)) for c in colours.values()}) == len(colours)


def test_plain_table_and_closed_form_skipped_off_resonance(capsys):
    detuned = ["--stiffness", str(4 * math.pi**2 * 1.01**2)]
    code = cli.main(
        ["compare", "--engines", "modulation", "closed-form", "--duration", "500", *detuned]
    )
    out = capsys.readouterr().out
    assert code == 0
    assert "closed-form  skipped" in out and "not resonant" in out and "1.01" in out
    assert "no mujoco run" in out
    assert "modulation" in out and "period (s)" in out


def test_skipped_engine_in_json(capsys):
    detuned = SpringParams(k=4 * math.pi**2 * 1.02**2)
    result = compare_engines(
        PAPER_STATE, detuned, duration=500.0, engines=("modulation", "closed-form")
    )
    data = result.as_json()
    assert "skipped" in data["closed-form"] and "not resonant" in data["closed-form"]["skipped"]
    assert "max_position_error_m" not in data["modulation"]  # no mujoco to compare with


def test_bad_input_exits_2_before_any_run(capsys):
    assert cli.main(["compare", "--duration", "-1"]) == 2
    assert "duration" in capsys.readouterr().err
    assert cli.main(["compare", "--plot", "figure.gif"]) == 2
    assert ".gif" in capsys.readouterr().err


def test_too_short_run_reports_how_long_to_run(capsys):
    code = cli.main(["compare", "--engines", "modulation", "--duration", "100"])
    assert code == 2
    assert "run for at least" in capsys.readouterr().err


def test_error_series_aligns_the_azimuth_branch():
    from swingspring_mj import measure_precession, simulate

    traj = simulate("modulation", PAPER_STATE, PAPER_PARAMS, duration=450.0)
    res = measure_precession(traj)
    shifted = dataclasses.replace(res, azimuth_rad=res.azimuth_rad + math.pi)
    errs = error_series(traj, traj, shifted, res)
    np.testing.assert_allclose(errs.azimuth_deg, 0.0, atol=1e-12)
    assert errs.summary()["max_position_error_m"] == 0.0
