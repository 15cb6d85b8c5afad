"""The camera's centre flows from ``track`` to ``fit``: where a calibration fixes it, ``track``
computes it (the plane points' pose, or ``D = f s`` on the axis of a ``--scale`` camera),
writes it into the CSV's header and its JSON, ``read_any`` reads it into
``settings["camera_position_m"]`` and ``fit`` projects its bob from it unless told otherwise
(docs/fit.md, the camera's projection). Before, the user had to type ``--camera-position``
and a clip fitted without it was 11-27 interval half-widths off in its frequencies."""

from __future__ import annotations

import json

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2")

from swingspring_mj import SwingSpringError  # noqa: E402
from swingspring_mj.analysis import synth_video as sv  # noqa: E402
from swingspring_mj.cli import main  # noqa: E402
from swingspring_mj.measure import _tabular  # noqa: E402
from swingspring_mj.measure._tabular import read_any  # noqa: E402
from swingspring_mj.video._calibration import CameraCalibration  # noqa: E402
from swingspring_mj.video._mapping import camera_centre, pixel_map  # noqa: E402

#: Plane points: a 3x3 grid 20 cm across around the rest position (what a printed sheet gives).
GRID = np.array([[x, y] for y in (-0.1, 0.0, 0.1) for x in (-0.1, 0.0, 0.1)])


def _calibration(cam: sv.PinholeCamera) -> CameraCalibration:
    return CameraCalibration(
        (cam.width, cam.height), cam.K.copy(), cam.dist.astype(float), 0.0, 0, (0, 0), 0.0
    )


def _points(cam: sv.PinholeCamera, noise_px: float = 0.0, seed: int = 0) -> np.ndarray:
    uv = cam.project(np.column_stack([GRID, np.zeros(len(GRID))]))
    uv = uv + np.random.default_rng(seed).normal(0.0, noise_px, uv.shape)
    return np.column_stack([uv, GRID])


CAMERAS = {
    # a floor camera 0.8 m below, tipped 2 deg; the same 0.7 m below through a 70 deg lens with
    # barrel distortion; an oblique camera at 35 deg 0.7 m away (above the plane, z > 0)
    "floor": lambda: sv.floor_camera(640, 480, distance=0.8, tilt_deg=2.0),
    "floor, distorting lens": lambda: sv.floor_camera(
        640, 480, distance=0.7, hfov_deg=70.0, dist=(-0.22, 0.0, 0.0, 0.0, 0.0)
    ),
    "oblique": lambda: sv.oblique_camera(640, 480, elevation_deg=35.0, distance=0.7),
}


@pytest.mark.parametrize("name", list(CAMERAS))
def test_the_pose_of_exact_plane_points_is_the_camera_s_centre(name):
    """Exact points of a known camera give its centre to 1e-7 m (measured: 2e-14 m; the
    tolerance is the refinement's convergence and rounding, far below any physical effect and
    far below what a sign slip or a wrong handedness would cost: the camera's whole distance).
    A floor camera comes out below the plane (z < 0), an oblique one above it: the plane
    points' x, y are right-handed seen from above, so z is up. The map's own centre (what
    track writes) is the same."""
    cam = CAMERAS[name]()
    pts, calib = _points(cam), _calibration(cam)
    got = camera_centre(pts, calib)
    assert np.max(np.abs(got - cam.centre)) < 1e-7, (got, cam.centre)
    assert np.sign(got[2]) == np.sign(cam.centre[2])
    pm = pixel_map(width=cam.width, height=cam.height, plane_points=pts, camera=calib)
    assert np.max(np.abs(np.array(pm.camera_centre_m) - cam.centre)) < 1e-7
    assert "pose" in pm.camera_centre_source
    # without the calibration the focal length, so the distance, is unknown: no centre
    pm = pixel_map(width=cam.width, height=cam.height, plane_points=pts)
    assert pm.camera_centre_m is None and pm.camera_centre_source is None


@pytest.mark.parametrize("name", ["floor", "oblique"])
def test_the_pose_of_clicked_plane_points_is_near_the_camera_s_centre(name):
    """Points clicked to 0.3 px (one seed): the centre within 25 mm across and 3 mm in height.
    Measured over 200 seeds, RMS: the floor camera 4.9, 4.7 mm across and 0.45 mm in height (a
    level view of a small grid fixes the tilt, so the foot, only by its faint keystone), the
    oblique one 0.7, 0.4, 0.7 mm; the tolerances are about 5 of those RMS. Across, 25 mm off
    moves a 2.4 cm bounce's projection at 0.8 m by 0.75 mm at most."""
    cam = CAMERAS[name]()
    got = camera_centre(_points(cam, 0.3, seed=5), _calibration(cam))
    err = got - cam.centre
    assert np.all(np.abs(err[:2]) < 0.025) and abs(err[2]) < 0.003, err


def test_scale_with_a_calibration_puts_the_camera_on_its_axis():
    """``--scale s`` with a calibration: the camera is ``D = f s`` from the plane on the axis
    through the principal point, the plane's origin: ``(0, 0, -f s)`` looking up, ``+f s``
    looking down (f the mean of fx and fy). Exact by construction (1e-12 m: rounding)."""
    cam = sv.floor_camera(640, 480, distance=0.8)
    calib = _calibration(cam)
    calib.camera_matrix[1, 1] = calib.camera_matrix[0, 0] * 1.002  # non-square pixels
    f = 0.5 * (calib.camera_matrix[0, 0] + calib.camera_matrix[1, 1])
    s = 1.3e-3
    for view, sign in (("up", -1.0), ("down", 1.0)):
        pm = pixel_map(width=640, height=480, scale=s, view=view, camera=calib)
        assert np.allclose(pm.camera_centre_m, (0.0, 0.0, sign * f * s), rtol=0, atol=1e-12)
        assert pm.to_world(calib.camera_matrix[:2, 2][None])[0] == pytest.approx((0, 0), abs=1e-12)
        assert pixel_map(width=640, height=480, scale=s, view=view).camera_centre_m is None


# ------------------------------------------------------------------ the header line: read_any
def _table(path, camera_lines=(), *, gap: bool = False, z: bool = False) -> None:
    rng = np.random.default_rng(1)
    t = np.arange(300) / 30.0
    head = ["# swingspring track clip.mp4: t s (container timestamps); x y m", *camera_lines]
    rows = []
    for i, tt in enumerate(t):
        cells = [f"{tt:.6f}", f"{0.02 * np.sin(5 * tt) + 1e-4 * rng.normal():.8g}"]
        cells.append("" if gap and i == 100 else f"{0.01 * np.cos(5 * tt):.8g}")
        if z:
            cells.append(f"{0.01 * np.cos(10 * tt):.8g}")
        rows.append(",".join(cells))
    header = "t,x,y,z" if z else "t,x,y"
    path.write_text("\n".join([*head, header, *rows]) + "\n")


LINE = "# camera centre x y z m: 0.00400001 -0.003 -0.812345678 (the plane points' pose; z up)"


@pytest.mark.parametrize("reader", ["numpy", "pandas", "line by line"])
def test_the_camera_line_is_read_into_the_settings_by_every_reader(tmp_path, monkeypatch, reader):
    """Before: the line was a comment like any other, the centre lost. Now every reader path
    (numpy's C reader, pandas' for big tables, line by line for a table with an empty cell)
    gives ``settings["camera_position_m"]`` exactly as written, and the rest as before."""
    if reader == "pandas":
        pytest.importorskip("pandas")
        monkeypatch.setattr(_tabular, "PANDAS_MIN_BYTES", 0)
    (tmp_path / "plain").mkdir()
    path, plain = tmp_path / "clip.csv", tmp_path / "plain" / "clip.csv"
    _table(path, [LINE], gap=reader == "line by line")
    _table(plain, gap=reader == "line by line")
    traj, ref = read_any(path), read_any(plain)
    assert traj.settings["camera_position_m"] == [0.00400001, -0.003, -0.812345678]
    assert "camera_position_m" not in ref.settings  # a table without it: as before
    rest = {k: v for k, v in traj.settings.items() if k not in ("camera_position_m", "source")}
    assert rest == {k: v for k, v in ref.settings.items() if k != "source"}
    assert np.array_equal(traj.t, ref.t) and np.array_equal(traj.pos, ref.pos, equal_nan=True)


@pytest.mark.parametrize(
    "lines, words",
    [
        (["# camera centre x y z m: 0.1 -0.2"], ("line 2 of", "is not three numbers")),
        (["# camera centre x y z m: 0 0 nan"], ("line 2 of", "is not three numbers")),
        ([LINE, LINE], ("lines 2 and 3", "both give a camera centre")),
    ],
)
def test_a_bad_camera_line_is_refused_with_its_line(tmp_path, lines, words):
    path = tmp_path / "clip.csv"
    _table(path, lines)
    with pytest.raises(SwingSpringError, match=words[0]) as info:
        read_any(path)
    assert words[1] in str(info.value)


# ------------------------------------------------------------------- track writes the line
@pytest.fixture(scope="module")
def video(tmp_path_factory):
    """A 2 s clip of a floor camera 0.9 m below (160x120), its calibration and exact points."""
    from swingspring_mj.analysis.make_tracked_sample import clean_run, lab_spring, lab_state

    params = lab_spring(detuning=1.0)
    run = clean_run(params, lab_state(params, x0=0.025), 3.0)
    folder = tmp_path_factory.mktemp("camvideo")
    cam = sv.floor_camera(160, 120, distance=0.9, hfov_deg=32.0)
    clip = sv.render_clip(
        run, cam, folder / "floor.mp4", duration=2.0, ball=sv.Ball(colour=(60, 210, 235))
    )
    calib = folder / "calib.json"
    calib.write_text(json.dumps(cam.calibration()))
    uv = cam.project(np.column_stack([GRID, np.zeros(len(GRID))]))
    points = folder / "points.csv"
    points.write_text(
        "u,v,x,y\n"
        + "".join(f"{a:.6f},{b:.6f},{x:g},{y:g}\n" for (a, b), (x, y) in zip(uv, GRID, strict=True))
    )
    return clip, cam, calib, points


def _camera_line(path) -> list[float] | None:
    for line in path.read_text().splitlines():
        if line.startswith("# camera centre x y z m:"):
            return [float(v) for v in line.split(":")[1].split()[:3]]
    return None


def test_track_writes_the_camera_s_centre_where_the_calibration_fixes_it(video, tmp_path, capsys):
    """Before: the CSV, the JSON and the summary had no camera centre. Now: ``--plane-points``
    with ``--camera`` gives the pose's centre (the points written to 1e-6 px: within 1e-5 m),
    ``--scale`` with ``--camera`` gives ``(0, 0, -f s)``, and without ``--camera`` the centre
    is not written (the summary says how to give it)."""
    clip, cam, calib, points = video
    base = ["track", str(clip.path), "--bob-color", "235,210,60"]
    out = tmp_path / "pp.csv"
    argv = [*base, "--out", str(out), "--plane-points", str(points), "--camera", str(calib)]
    assert main([*argv, "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)["track"]
    assert np.max(np.abs(np.array(obj["camera_centre_m"]) - cam.centre)) < 1e-5
    assert np.max(np.abs(np.array(_camera_line(out)) - cam.centre)) < 1e-5
    assert read_any(out).settings["camera_position_m"] == _camera_line(out)
    scale = 1.5e-3
    out = tmp_path / "sc.csv"
    argv = [*base, "--out", str(out), "--scale", str(scale), "--view", "up", "--camera", str(calib)]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "camera        centre 0, 0, " in text and "for swingspring fit" in text
    assert _camera_line(out) == pytest.approx([0.0, 0.0, -cam.K[0, 0] * scale], abs=1e-9)
    out = tmp_path / "none.csv"
    assert main([*base, "--out", str(out), "--scale", str(scale), "--view", "up"]) == 0
    assert "centre unknown without --camera" in capsys.readouterr().out
    assert _camera_line(out) is None and "camera_position_m" not in read_any(out).settings


# ----------------------------------------------------------------------- fit takes the line
class _Stop(Exception):
    pass


@pytest.fixture
def spy(monkeypatch):
    """``fit_clip`` replaced by a stop that records the camera it was given (no fit runs)."""
    pytest.importorskip("mujoco.sysid")
    pytest.importorskip("absl")
    from swingspring_mj.fit import _fit, _real

    seen = {}

    def stopper(name):
        def stop(*args, camera_m=None, **kw):
            seen["camera_m"], seen["fit"] = camera_m, name
            raise _Stop

        return stop

    monkeypatch.setattr(_fit, "fit_clip", stopper("point mass"))
    monkeypatch.setattr(_real, "fit_real_clip", stopper("real spring"))
    return seen


def test_fit_takes_the_table_s_camera_unless_told_otherwise(spy, tmp_path):
    """Before: the table's line was ignored (and ``none``, ``--no-camera-position`` refused).
    Now the table's centre is taken when nothing is typed, an explicit ``--camera-position``
    wins, ``none`` and ``--no-camera-position`` turn it off, and a table without the line is
    fitted as before (no camera)."""
    table = [0.00400001, -0.003, -0.812345678]
    cases = [
        ([LINE], [], table),
        ([LINE], ["--camera-position", "0,0,-0.9"], [0.0, 0.0, -0.9]),
        ([LINE], ["--no-camera-position"], None),
        ([LINE], ["--camera-position", "none"], None),
        ([], [], None),
    ]
    for k, (lines, options, camera) in enumerate(cases):
        path = tmp_path / f"clip{k}.csv"
        _table(path, lines)
        spy.clear()
        with pytest.raises(_Stop):
            main(["fit", str(path), *options])
        assert spy["camera_m"] == camera, (lines, options)
    # the real-spring fit (a massive coil, two segments) takes the table's centre alike
    path = tmp_path / "real.csv"
    _table(path, [LINE])
    spy.clear()
    with pytest.raises(_Stop):
        main(["fit", str(path), "--spring-mass", "0.02", "--segments", "2"])
    assert spy == {"camera_m": table, "fit": "real spring"}


def test_fit_refuses_both_a_camera_and_none(capsys, tmp_path):
    pytest.importorskip("mujoco.sysid")
    path = tmp_path / "clip.csv"
    _table(path, [LINE])
    argv = ["fit", str(path), "--camera-position", "0,0,-1", "--no-camera-position"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "contradict" in err and err.count("\n") == 1


@pytest.fixture(scope="module")
def floor_rows():
    """The 50 s floor-camera clip of tests/test_lab_path_s9.py (D = 0.8 m: the bounce's
    perspective 3 %) as the rows of a tracked CSV, and the spring."""
    from test_lab_path_s9 import _floor_clip

    params, t, seen = _floor_clip()
    rows = "".join(f"{a:.6f},{x:.8g},{y:.8g}\n" for a, (x, y) in zip(t, seen, strict=True))
    return params, "t,x,y\n" + rows


def test_a_table_s_camera_that_cannot_be_says_where_it_came_from(capsys, tmp_path, floor_rows):
    """A camera line with the camera in the swing (1 cm above the rest plane): the fit's
    refusal names the table's header and the way out, in one line."""
    pytest.importorskip("mujoco.sysid")
    pytest.importorskip("absl")
    path = tmp_path / "clip.csv"
    path.write_text("# camera centre x y z m: 0 0 0.01\n" + floor_rows[1])
    assert main(["fit", str(path), "--mass", "0.2"]) == 2
    err = capsys.readouterr().err
    assert "of the bob's rest plane" in err and "--no-camera-position" in err, err
    assert err.count("\n") == 1


def test_fit_of_a_tracked_table_projects_from_its_camera(monkeypatch, tmp_path, capsys, floor_rows):
    """The 50 s floor-camera clip (``floor_rows``) written as track writes it, with the camera
    line and nothing typed: the
    fit projects its bob from the table's camera and every frequency lies within its 95 %
    interval (without the camera: 11 half-widths off, that test). The report and the JSON say
    where the camera came from. About 12 s of CPU."""
    pytest.importorskip("mujoco.sysid")
    pytest.importorskip("absl")
    import swingspring_mj.cli.fit as cli_fit
    from swingspring_mj.fit._report import fit_table

    params, rows = floor_rows
    path = tmp_path / "clip.csv"
    path.write_text("# camera centre x y z m: 0 0 -0.8 (test; z up)\n" + rows)
    kept = {}
    real = cli_fit._fit

    def keep(*args, **kw):
        kept["result"] = real(*args, **kw)
        return kept["result"]

    monkeypatch.setattr(cli_fit, "_fit", keep)
    argv = ["fit", str(path), "--mass", str(params.m), "--gravity", repr(params.g), "--json"]
    assert main(argv) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["camera_position_m"] == [0.0, 0.0, -0.8]
    assert obj["camera_position_from"] == "the tracked table"
    truth = {
        "swing_frequency_hz": params.omega_R / (2 * np.pi),
        "bounce_frequency_hz": params.omega_Z / (2 * np.pi),
    }
    for key, value in truth.items():
        lo, hi = obj[key + "_ci95"]
        assert lo <= value <= hi, (key, value, lo, hi)
    assert (
        "camera at            0, 0, -0.8 m (the bob projected from it; from the tracked table)"
        in (fit_table(kept["result"]))
    )
