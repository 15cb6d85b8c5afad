"""The paper reproduction: study data at quick scale, figure files, results.json, folder rules."""

from __future__ import annotations

import json

import matplotlib.image as mpimg
import numpy as np
import pytest
from conftest import default_sigint, sigint_state
from reference import FIRST_ORDER_PERIOD_S, FIRST_ORDER_STEP_DEG, STEP_DEG

from swingspring_mj import SwingSpringError
from swingspring_mj.analysis import fig07_horizontal, fig08_vertical, fig09_envelopes, fig10_azimuth
from swingspring_mj.analysis.paper_run import run_paper_case
from swingspring_mj.analysis.reproduce import FIGURE_MODULES, reproduce
from swingspring_mj.cli import main


@pytest.fixture(scope="module")
def quick_run():
    return run_paper_case(quick=True)


def test_shared_run_data_match_the_engine_tests(quick_run):
    run = quick_run
    # the same numbers as tests/test_measure.py, on the 420 s run (two whole steps)
    for engine in ("modulation", "cubic", "mujoco"):
        step = run.precession[engine].precession_per_cycle_deg
        assert step == pytest.approx(STEP_DEG[engine], abs=1e-3), engine
    # Lynch's Theta equals the ellipse azimuth (exact identity, rounding only)
    assert np.max(np.abs(run.theta_rad - run.Theta_rad)) < 1e-9


def test_figure_data_functions(quick_run):
    h = fig07_horizontal.compute(run=quick_run)
    assert set(h.xy_m) == {"mujoco", "cubic", "modulation"}
    assert np.max(np.abs(h.xy_m["mujoco"])) == pytest.approx(0.0247, abs=0.001)  # max S
    v = fig08_vertical.compute(run=quick_run)
    assert v.t_s[-1] == pytest.approx(FIRST_ORDER_PERIOD_S, abs=0.1)  # first modulation cycle
    assert np.max(np.abs(v.z_m["modulation"])) <= np.max(v.envelope_m) + 1e-12
    e = fig09_envelopes.compute(run=quick_run)
    # N = S^2 + 4 C^2 is the invariant of the envelopes
    n = e.S_m**2 + 4 * e.C_m**2
    assert np.ptp(n) < 1e-12 * n[0]
    assert np.all((e.e2 >= 0) & (e.e2 <= 1))
    a = fig10_azimuth.compute(run=quick_run)
    # the cubic's conic-fit azimuth stays within half a degree of theta (measured 0.45 deg)
    assert np.max(np.abs(a.difference_deg("cubic"))) < 0.6


def test_fig09_legends_cover_no_curve(quick_run):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = fig09_envelopes.draw(fig09_envelopes.compute(run=quick_run))
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.draw(renderer)  # lays the figure out
    for ax in fig.axes:
        legend = ax.get_legend()
        assert legend is not None
        # beside the panel, right of its data area: no curve can lie under it
        assert legend.get_window_extent(renderer).x0 >= ax.get_window_extent(renderer).x1


def test_quick_reproduce_writes_every_file(tmp_path):
    out = tmp_path / "res"
    results = reproduce(out, formats=("png", "pdf"), quick=True, log=lambda *_: None)
    names = sorted(p.name for p in out.iterdir())
    assert "results.json" in names and "report.md" in names
    for module in FIGURE_MODULES:
        assert any(n.startswith(module) and n.endswith(".png") for n in names), module
        assert any(n.startswith(module) and n.endswith(".pdf") for n in names), module
    assert not [n for n in names if n.startswith(".")]  # no temporary files left
    for png in out.glob("*.png"):
        img = mpimg.imread(png)
        # a real figure: at least 600 px wide and not one flat colour
        assert img.shape[1] >= 600 and img.shape[0] >= 400, png.name
        assert float(np.var(img[..., :3])) > 1e-3, png.name
    data = json.loads((out / "results.json").read_text())
    assert data == json.loads(json.dumps(results))
    assert set(data["engines"]) == {"mujoco", "exact", "cubic", "modulation", "closed-form"}
    assert "| precession per cycle (deg) | 30 |" in (out / "report.md").read_text()


def test_reproduce_refuses_a_non_empty_folder(tmp_path, capsys):
    (tmp_path / "mine.txt").write_text("keep")
    assert main(["reproduce", "--out", str(tmp_path), "--quick"]) == 2
    err = capsys.readouterr().err
    assert "not empty" in err and "--force" in err
    assert [p.name for p in tmp_path.iterdir()] == ["mine.txt"]
    with pytest.raises(SwingSpringError, match="is a file"):
        reproduce(tmp_path / "mine.txt", quick=True)


@pytest.mark.slow
def test_full_scale_results_hold_the_paper_case(tmp_path):
    results = reproduce(tmp_path / "full", quick=False, log=lambda *_: None)
    eng = results["engines"]
    # the theory issue's values and tolerances
    assert results["closed_form"]["modulation_period_s"] == pytest.approx(
        FIRST_ORDER_PERIOD_S, abs=1e-3
    )
    for e in ("modulation", "closed-form"):
        for k in "HJN":
            assert eng[e]["conservation"][k] == pytest.approx(1.0, abs=1e-10)
        assert eng[e]["precession_per_cycle_deg"] == pytest.approx(FIRST_ORDER_STEP_DEG, abs=1e-3)
        assert eng[e]["cycles"] == 5
    assert eng["cubic"]["precession_per_cycle_deg"] == pytest.approx(
        eng["modulation"]["precession_per_cycle_deg"], abs=0.02
    )
    assert eng["mujoco"]["precession_per_cycle_deg"] == pytest.approx(
        eng["exact"]["precession_per_cycle_deg"], abs=1e-4
    )
    assert results["max_abs_theta_minus_Theta_deg"] < 1e-6
    assert eng["mujoco"]["energy_max_rel_deviation"] < 1e-8
    assert abs(results["convergence"]["mujoco"]["difference_deg"]) < 1e-4


def test_interrupted_reproduce_leaves_nothing(tmp_path):
    """SIGINT after the first figure: exit 130, no output folder, no staging folder."""
    import os
    import signal
    import subprocess
    import sys

    out = tmp_path / "res"
    proc = subprocess.Popen(
        [sys.executable, "-m", "swingspring_mj", "reproduce", "--quick", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
        preexec_fn=default_sigint,
    )
    # an observable event, not a fixed sleep: the first figure has been written (into staging),
    # long after console_main installed the hooks, with the other figures still to come
    seen = next((line for line in iter(proc.stdout.readline, "") if "wrote fig01" in line), None)
    if seen is None:  # the run ended before its first figure: say why
        proc.wait(timeout=120)
        pytest.fail(f"no figure was written (exit {proc.returncode}): {proc.stderr.read()}")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, f"{err} ({sigint_state()})"
    assert "Traceback" not in err
    assert not out.exists()
    assert os.listdir(tmp_path) == []


def test_stale_staging_folder_of_a_killed_run_is_removed(tmp_path):
    from swingspring_mj.analysis.reproduce import _remove_stale_stages, _stage_name

    out = tmp_path / "res"
    dead = _stage_name(out, 2**22 + 12345)  # above Linux's default pid_max: never alive
    dead.mkdir()
    (dead / "fig01_model.png").write_bytes(b"half")
    _remove_stale_stages(out)
    assert not dead.exists()


def test_a_figure_that_cannot_be_rendered_is_said_on_stderr(tmp_path, monkeypatch, capsys):
    """No GL backend: Fig. 1 becomes a notice, and stderr says so (it used to be silent)."""
    from swingspring_mj.analysis import _headless, fig01_model

    down = _headless.HeadlessStatus(None, "MuJoCo offscreen rendering is unavailable: egl: ...")
    monkeypatch.setattr(_headless, "configure_headless", lambda **kw: down)
    monkeypatch.setattr(fig01_model, "configure_headless", lambda **kw: down)
    out = tmp_path / "res"
    # main() leaves the warning to Python's warnings (the console script prints it on stderr
    # as "swingspring: warning: ..."; tests/test_cli.py checks that format)
    with pytest.warns(UserWarning, match="Fig. 1 not rendered: MuJoCo offscreen rendering is"):
        assert main(["reproduce", "--quick", "--out", str(out)]) == 0
    assert (out / "fig01_model.png").is_file()
    assert "Fig. 1 not rendered" in (out / "report.md").read_text()


def test_reproduce_refuses_a_read_only_parent_before_work(tmp_path, monkeypatch, capsys):
    import os

    real_access = os.access
    monkeypatch.setattr(
        os, "access", lambda p, mode: False if str(p) == str(tmp_path) else real_access(p, mode)
    )
    assert main(["reproduce", "--quick", "--out", str(tmp_path / "res")]) == 2
    assert "is not writable" in capsys.readouterr().err
    assert os.listdir(tmp_path) == []
