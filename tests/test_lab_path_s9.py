"""The experimenter's path, session 9's audit: the leftovers of session 8 and what the audit of
``track -> measure -> fit -> monodromy`` on other springs and cameras found.

* ``fit --mass`` and ``--gravity`` are bounded physically (they were taken up to the float
  range: ``--mass 1e300`` ran the fit);
* ``monodromy`` estimates its CPU time before any point runs and refuses, unless
  ``--allow-long``, loops beyond the sweep's budget (``--points 100000`` started silently on
  days of work);
* a lone ``-`` (or ``+``) cell of a tracked table is refused with its line, as every other cell
  that is no number, by every reader (it was read as a dropped frame).
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from cli_refusal import refusal as _refusal

from swingspring_mj import SwingSpringError
from swingspring_mj.cli import main
from swingspring_mj.measure import _tabular
from swingspring_mj.measure._tabular import read_any


# ------------------------------------------------------------ 1. fit --mass / --gravity bounds
@pytest.mark.parametrize(
    "flag, value, allowed",
    [
        ("--mass", "1e300", "1e-06 to 1000 kg"),
        ("--mass", "1e-9", "1e-06 to 1000 kg"),
        ("--gravity", "1e300", "0.1 to 100 m/s^2"),
        ("--gravity", "1e-3", "0.1 to 100 m/s^2"),
    ],
)
def test_fit_refuses_a_mass_or_gravity_no_spring_has(capsys, tmp_path, flag, value, allowed):
    """Before: ``--mass 1e300`` and ``--gravity 1e300`` were accepted (positive and finite) and
    the fit ran on them. Now one line names the flag, the range and the unit, before the clip
    is measured."""
    pytest.importorskip("mujoco.sysid")
    pytest.importorskip("absl")
    clip = tmp_path / "clip.csv"
    assert main(["measure", "--write-sample", str(clip)]) == 0
    capsys.readouterr()
    _refusal(capsys, ["fit", clip, "--units", "mm", flag, value], flag, allowed)


def test_fit_takes_the_ends_of_the_physical_range():
    """The bounds are inclusive and refuse nothing a lab has (the paper's pi^2, the Moon's)."""
    from swingspring_mj.fit._fit import GRAVITY_RANGE_M_S2, MASS_RANGE_KG, _physical

    for value in (*MASS_RANGE_KG, 0.2):
        assert _physical(value, MASS_RANGE_KG, "bob mass", "kg", "m", "") == value
    for value in (*GRAVITY_RANGE_M_S2, 1.62, np.pi**2, 9.81):
        assert _physical(value, GRAVITY_RANGE_M_S2, "gravity", "m/s^2", "g", "") == value


# ------------------------------------------------------------- 2. monodromy's cost, up front
def test_monodromy_refuses_100000_points_up_front_with_the_estimate(capsys, tmp_path):
    """Before: ``--points 100000`` started without a word (600,000 runs). Now the estimate is
    made from a dozen points per loop and the loops are refused in well under a second of
    work beyond ``check_inputs``, naming the runs, the CPU time and ``--allow-long``."""
    out = tmp_path / "m.png"
    t0 = time.process_time()
    err = _refusal(
        capsys,
        ["monodromy", "--points", "100000", "--engine", "exact", "--out", out],
        "600,000 runs",
        "of CPU",
        "--allow-long",
    )
    assert time.process_time() - t0 < 20.0  # the refusal itself: no point ran
    assert not out.exists() and not (tmp_path / "m.png.runs").exists()
    assert "days" in err or "years" in err or " h " in err, err


def test_monodromy_estimate_is_a_real_upper_estimate():
    """The estimate of the default loops lies within a factor 3 above what they cost; here
    checked on the cheap ``exact`` engine at the fewest points against the measured CPU time of
    the runs (the process's own CPU, workers=1) and for the default mujoco loops against the
    engines' cost model alone (so a change of the model shows)."""
    from swingspring_mj.analysis import monodromy as mono

    est = mono.estimate_cost(points=mono.MIN_POINTS, engine="exact", duration_cycles=2.5)
    assert est.runs == 6 * mono.MIN_POINTS
    t0 = time.process_time()
    mono.compute(
        points=mono.MIN_POINTS, engine="exact", duration_cycles=2.5, workers=1, paths=False
    )
    cpu = time.process_time() - t0
    assert cpu <= est.cpu_s <= 3.0 * cpu + 5.0, (cpu, est)
    default = mono.estimate_cost()
    assert default.runs == 6 * mono.DEFAULT_POINTS
    # 48 mujoco runs of ~3.7 modulation periods (135-157 s) at 1.25 ms and ~15 us per step,
    # and 96 cheap exact runs: several minutes, below the announcement's minute only if
    # something is off
    assert mono.ANNOUNCE_S < default.cpu_s < 3600.0, default
    mono.check_cost(default)  # the defaults run without --allow-long


def test_monodromy_says_a_long_estimate_before_running(capsys, tmp_path, monkeypatch):
    """A long (allowed) estimate is said on stderr before the first point runs."""
    from swingspring_mj.analysis import monodromy as mono

    def stop(**kw):
        raise KeyboardInterrupt  # the runs would start here

    monkeypatch.setattr(mono, "compute", stop)
    monkeypatch.setattr(mono, "ANNOUNCE_S", 0.0)
    argv = ["monodromy", "--points", "12", "--engine", "exact", "--out", str(tmp_path / "m.png")]
    assert main(argv) == 130  # interrupted where the runs would start
    err = capsys.readouterr().err
    assert "swingspring: note: the loops take 12 points per loop: 72 runs" in err, err
    assert "of CPU" in err


# ------------------------------------------------------------- 3. a lone sign in a table
def _table(path, cell: str, row: int = 150, col: int = 1) -> None:
    rng = np.random.default_rng(3)
    t = np.arange(400) / 30.0
    rows = []
    for i, tt in enumerate(t):
        cells = [f"{tt:.4f}", f"{20 * np.sin(tt) + rng.normal():.3f}", f"{rng.normal():.3f}"]
        if i == row:
            cells[col] = cell
        rows.append(",".join(cells))
    path.write_text("t,x,y\n" + "\n".join(rows) + "\n")


@pytest.mark.parametrize("cell", ["-", "+", " - "])
@pytest.mark.parametrize("pandas", [False, True])
def test_a_lone_sign_is_refused_with_its_line_by_every_reader(tmp_path, monkeypatch, cell, pandas):
    """Before: ``-`` was read as a missing cell (a dropped frame, silently but for the count)
    while ``+``, ``.`` or ``--`` were refused as no number. A lone sign is what a spreadsheet's
    accounting format writes for 0, or what a cut-off export leaves: refused, naming its line,
    by the line-by-line and the pandas path alike (line 152: the header is line 1)."""
    if pandas:
        pytest.importorskip("pandas")
        monkeypatch.setattr(_tabular, "PANDAS_MIN_BYTES", 0)
    path = tmp_path / "clip.csv"
    _table(path, cell)
    with pytest.raises(SwingSpringError, match=r"line 152 of .*x = '[-+]' is a sign without"):
        read_any(path, units="mm")


@pytest.mark.parametrize("cell", ["-", "+"])
def test_a_lone_sign_in_the_first_data_row_names_that_row(tmp_path, cell):
    """The first data row decides where the header is: a row with a lone sign is still a row
    (not taken for the header, which would fail on its names)."""
    path = tmp_path / "clip.csv"
    _table(path, cell, row=0, col=2)
    with pytest.raises(SwingSpringError, match=r"line 2 of .*y = '[-+]' is a sign without"):
        read_any(path, units="mm")


def test_empty_and_nan_cells_stay_dropped_frames(tmp_path):
    """What is missing stays missing: an empty cell, ``nan``, ``NA``, ``null``."""
    for cell in ("", "nan", "NA", "null", "-nan"):
        path = tmp_path / "clip.csv"
        _table(path, cell)
        traj = read_any(path, units="mm")
        assert traj.t.size == 399, cell
        assert "left out as dropped frames" in traj.settings["reader_warnings"][0]


def test_the_cli_names_a_lone_sign_in_one_line(capsys, tmp_path):
    path = tmp_path / "clip.csv"
    _table(path, "-")
    _refusal(capsys, ["measure", path, "--units", "mm"], "line 152", "'-'", "empty")


# ------------------------------------------- 4. the fit of a filmed clip: the camera's projection
def _floor_clip(distance_m: float = 0.8, duration: float = 50.0, seed: int = 0):
    """A 50 s clip of the lab spring (l = 0.4 m, tuned 1.01, 1.2 cm out and 2.4 cm up) as a
    floor camera ``distance_m`` below the rest position maps it with ``track --scale --view
    up``: the bob's horizontal position times ``D / (D + z)``, 0.28 mm noise, 30 fps with 0.1
    frame jitter (the numbers of a 480x360 synthetic video of it, tracked)."""
    import warnings

    from scipy.interpolate import CubicHermiteSpline

    import swingspring_mj as ss
    from swingspring_mj.analysis.make_tracked_sample import lab_spring, lab_state

    params = lab_spring()
    run = ss.simulate("exact", lab_state(params), params, duration=duration + 2, sample_dt=0.005)
    k = np.arange(round(duration * 30.0))
    t = (k + 0.1 * np.sin(1.7 * k)) / 30.0
    w = CubicHermiteSpline(run.t, run.pos, run.vel)(t)
    seen = w[:, :2] * (distance_m / (distance_m + w[:, 2]))[:, None]
    rng = np.random.default_rng(seed)
    seen = seen + rng.normal(0.0, 2.8e-4, seen.shape)
    warnings.simplefilter("ignore")
    return params, t, seen


def test_the_fit_projects_its_bob_as_the_camera_saw_it():
    """Before: ``fit`` took a tracked clip's positions for the bob's horizontal position, but a
    floor camera D below sees the swing magnified by D / (D + z): the bounce's perspective.
    On this 50 s clip (D = 0.8 m, a 2.4 cm bounce: 3 %) the swing and bounce frequencies came
    out 11.4 and 10.6 half-widths of their 95 % intervals from the truth (-2.1e-3 and +5.7e-4
    relative), the residual within the noise (nothing said). With the camera's position
    (``camera_m``, ``--camera-position``) the model's bob is projected as the tracker's map
    did, and every frequency is within its interval (the fit of the same clip without the
    perspective: -0.22, +0.27 half-widths; with it, projected: -0.21, +0.26). Tolerances: the
    95 % intervals themselves (one seed; the truth inside them), and 3 half-widths as the
    least bias that shows the projection is needed (11 measured). About 12 s of CPU."""
    pytest.importorskip("mujoco.sysid")
    pytest.importorskip("absl")
    from swingspring_mj.fit._fit import fit_clip

    params, t, seen = _floor_clip()
    truth = {
        "swing_frequency_hz": params.omega_R / (2 * np.pi),
        "bounce_frequency_hz": params.omega_Z / (2 * np.pi),
        "tuning_ratio": params.tuning,
    }

    def pulls(res):
        out = {}
        for key, value in truth.items():
            lo, hi = getattr(res, key + "_ci95")
            out[key] = (getattr(res, key) - value) / (0.5 * (hi - lo))
        return out

    kw = {"mass": params.m, "gravity": params.g, "compare": False}
    res = fit_clip(t, seen[:, 0], seen[:, 1], camera_m=(0.0, 0.0, -0.8), **kw)
    projected = pulls(res)
    assert all(abs(p) <= 1.0 for p in projected.values()), projected
    assert res.as_dict()["camera_position_m"] == [0.0, 0.0, -0.8]
    from swingspring_mj.fit._report import fit_table

    assert "camera at            0, 0, -0.8 m" in fit_table(res)
    plain = pulls(fit_clip(t, seen[:, 0], seen[:, 1], **kw))
    assert abs(plain["swing_frequency_hz"]) > 3.0, plain


@pytest.mark.parametrize(
    "value, words",
    [
        ("0,0", "is not X,Y,Z"),
        ("a,b,c", "is not X,Y,Z"),
        ("0,0,nan", "three finite numbers"),
        ("0,0,0.01", "of the bob's rest plane (z = 0)"),
    ],
)
def test_a_bad_camera_position_is_one_line(capsys, tmp_path, value, words):
    pytest.importorskip("mujoco.sysid")
    pytest.importorskip("absl")
    clip = tmp_path / "clip.csv"
    assert main(["measure", "--write-sample", str(clip)]) == 0
    capsys.readouterr()
    _refusal(capsys, ["fit", clip, "--units", "mm", f"--camera-position={value}"], words)


def test_a_camera_position_with_a_z_column_is_refused():
    pytest.importorskip("mujoco.sysid")
    from swingspring_mj.fit._fit import fit_clip

    t = np.arange(3000) / 30.0
    x, y, z = 0.01 * np.cos(5 * t), 0.01 * np.sin(5 * t) * np.cos(0.3 * t), 0.01 * np.cos(10 * t)
    with pytest.raises(SwingSpringError, match="z column"):
        fit_clip(t, x, y, z, mass=0.2, gravity=9.81, camera_m=(0, 0, -1), compare=False)
