"""Movies: MuJoCo renders and swing-plane animations decode back, show the physics, and every
bad request fails cleanly before any work.

Rendering tests are skipped (with the reason) when no OpenGL backend works; MP4 tests when
imageio-ffmpeg is missing. Frames are few and small so the whole file runs in well under a
minute on two cores.
"""

from __future__ import annotations

import io
import math
import os

import numpy as np
import pytest

import swingspring_mj as ss
from swingspring_mj import SwingSpringError, cli
from swingspring_mj.analysis.movies import _video
from swingspring_mj.analysis.movies import render as _render


def run(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="session")
def ffmpeg():
    return pytest.importorskip("imageio_ffmpeg")


def read_mp4(path):
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    frames = [np.frombuffer(f, dtype=np.uint8).reshape(h, w, 3) for f in reader]
    return meta, np.stack(frames)


def read_gif(path):
    from PIL import Image

    with Image.open(path) as im:
        frames = []
        for k in range(im.n_frames):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB")))
        return np.stack(frames), im.info.get("loop")


def assert_moving_pictures(frames):
    """Not blank, and the picture changes as the bob moves."""
    assert frames.std() > 10.0
    diffs = [np.abs(frames[k].astype(int) - frames[0].astype(int)).mean() for k in (1, -1)]
    assert min(diffs) > 0.2, diffs


@pytest.fixture(scope="session")
def long_run():
    """The paper's case for 400 s with MuJoCo: two plateaus one modulation cycle apart."""
    traj = ss.simulate("mujoco", duration=400.0)
    return traj, ss.measure_precession(traj)


# ----------------------------------------------------------------------------- render
def test_render_mp4_decodes_to_the_planned_frames(tmp_path, capsys, gl, ffmpeg):
    out = tmp_path / "spring.mp4"
    # 4 s at speed 1 and 5 fps: frames at 0, 0.2, ..., 4 s
    code, text, err = run(
        capsys, "render", "--duration", 4, "--speed", 1, "--fps", 5, "--width", 160,
        "--height", 90, "--out", out,
    )  # fmt: skip
    assert code == 0, err
    assert "21 frames, 160x90" in text and f"wrote         {out}" in text
    meta, frames = read_mp4(out)
    assert meta["size"] == (160, 90) and meta["fps"] == pytest.approx(5.0)
    assert frames.shape == (21, 90, 160, 3)
    assert_moving_pictures(frames)
    assert sorted(os.listdir(tmp_path)) == ["spring.mp4"]  # no temporary left behind


def test_render_gif_single_view_decodes(tmp_path, capsys, gl):
    out = tmp_path / "spring.gif"
    code, _text, err = run(
        capsys, "render", "--duration", 3, "--speed", 1, "--fps", 4, "--width", 96,
        "--height", 96, "--view", "side", "--out", out,
    )  # fmt: skip
    assert code == 0, err
    frames, loop = read_gif(out)
    assert frames.shape == (13, 96, 96, 3) and loop == 0
    assert_moving_pictures(frames)


def test_gif_frames_match_the_rendered_frames(tmp_path, gl):
    """The GIF (global palette, changed rectangles, transparency) decodes to the frames."""
    traj = ss.simulate("mujoco", duration=2.0)
    request = _video.check_movie_request(tmp_path / "m.gif", width=120, height=68, force=False)
    timing = _video.plan_timing(2.0, ext=".gif", fps=5.0, speed=1.0, force=False)
    with _render.SpringRenderer(traj, width=120, height=68, speed=1.0) as r:
        direct = np.stack([r.frame(t) for t in timing.times])
    _render.render_movie(traj, request, timing, progress=False)
    frames, _ = read_gif(request.path)
    assert frames.shape == direct.shape
    # 255 colours for the whole movie: each pixel within a palette step of its source
    err = np.abs(frames.astype(int) - direct.astype(int))
    assert np.median(err) <= 4 and np.percentile(err, 99) <= 40


def trail_axis_deg(img):
    """Angle of the principal axis of the trail's pixels, degrees from +x towards +y (world).

    The trail is amber (red high, green between, blue low); the bob is red-orange (green low)
    and the background black, so neither is selected. Image rows grow downwards while the top
    camera has world +y up, hence the minus sign.
    """
    f = img.astype(float)
    r, g, b = f[..., 0], f[..., 1], f[..., 2]
    mask = (r > 120) & (g > 0.55 * r) & (g < 0.95 * r) & (b < 0.45 * r)
    rows, cols = np.nonzero(mask)
    assert rows.size > 100, "trail not found in the top view"
    x = cols - cols.mean()
    y = -(rows - rows.mean())
    evals, evecs = np.linalg.eigh(np.cov(np.vstack([x, y])))
    major = evecs[:, np.argmax(evals)]
    return math.degrees(math.atan2(major[1], major[0]))


def wrap180(deg):
    """Reduce an axis angle (defined modulo 180 degrees) to [-90, 90)."""
    return (deg + 90.0) % 180.0 - 90.0


def test_top_view_trail_turns_with_the_measured_azimuth(long_run, gl):
    traj, res = long_run
    t0, t1 = res.plateau_times_s[:2]
    assert t1 - t0 == pytest.approx(167.0, abs=2.0)  # one modulation cycle
    # Trail = the last 10 s (5 swings) around each plateau; axis off so only the trail counts.
    with _render.SpringRenderer(
        traj, width=240, height=240, view="top", trail=10.0, overlay=False, axis=False
    ) as r:
        angles = [trail_axis_deg(r.frame(t)) for t in (t0, t1)]
    step_image = wrap180(angles[1] - angles[0])
    # the measured step is 29.744 deg; the image resolves the axis to ~0.1 deg
    assert step_image == pytest.approx(res.steps_deg[0], abs=1.0)
    # and the orientation itself is right (x right, y up): the plateau azimuths
    for angle, plateau in zip(angles, res.plateau_azimuth_deg[:2], strict=True):
        assert wrap180(angle - plateau) == pytest.approx(0.0, abs=1.0)


def bob_mask(img):
    """Pixels of the bob's red-orange sphere (rgba 0.85 0.25 0.15): red high, green and blue
    low (its highlight reaches g = 0.53 r); not the blue coil or floor, nor grey."""
    f = img.astype(float)
    r, g, b = f[..., 0], f[..., 1], f[..., 2]
    return (r > 100) & (g < 0.6 * r) & (b < 0.45 * r)


def camera_pixel(panel, point, width, height):
    """Pixel ``(column, row)`` (rows down) of a world ``point`` (m) in ``panel``, and the scale
    there (pixels per metre), from the free camera's definition alone: MuJoCo's camera frame
    (forward and up from azimuth and elevation, the eye ``distance`` behind ``lookat``) and the
    panel's field: ``fovy`` degrees (perspective) or ``fovy`` metres of view height
    (orthographic)."""
    cam = panel.camera
    az, el = math.radians(cam.azimuth), math.radians(cam.elevation)
    fwd = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    up = np.array([-math.sin(el) * math.cos(az), -math.sin(el) * math.sin(az), math.cos(el)])
    right = np.cross(fwd, up)
    d = np.asarray(point, dtype=float) - (np.asarray(cam.lookat) - cam.distance * fwd)
    if panel.orthographic:
        px_per_m = height / panel.fovy
    else:
        px_per_m = height / (2.0 * (d @ fwd) * math.tan(math.radians(panel.fovy) / 2.0))
    return width / 2 + (d @ right) * px_per_m, height / 2 - (d @ up) * px_per_m, px_per_m


@pytest.mark.parametrize("view", ["top", "side"])
def test_view_shows_the_bob_where_its_camera_puts_it(gl, view):
    """The bob is drawn as a disc of its drawn size centred on its projected position, and
    nothing else in the view has its colour; the top view's background is the dark sky (no
    pivot mount or floor in front of the swing). MuJoCo 4.1 put the top view's eye above the
    pivot mount and rescaled its field: a grey panel without the bob."""
    traj = ss.simulate("mujoco", duration=20.0)
    t = 17.5
    w = h = 160
    with _render.SpringRenderer(
        traj, width=w, height=h, view=view, trail=0.0, overlay=False, axis=False,
        quality="low",
    ) as r:  # fmt: skip
        img = r.frame(t)
        scene = r._scene
        bob_world = scene.equilibrium + r.exaggerate * _video.interpolate_state(traj, t)[0]
        drawn = np.array(r.data.geom_xpos[scene.bob_geom])
    (panel,) = scene.panels
    np.testing.assert_allclose(drawn, bob_world, atol=1e-9)  # posed where the trail says
    col, row, px_per_m = camera_pixel(panel, bob_world, w, h)
    radius_px = scene.bob_radius * panel.bob_scale * px_per_m
    assert 3.0 < radius_px < 20.0  # a disc the test can measure, well inside the frame
    assert radius_px < col < w - radius_px and radius_px < row < h - radius_px
    mask = bob_mask(img)
    rows, cols = np.nonzero(mask)
    # the disc's area and centre (pixel k spans k .. k + 1)
    assert rows.size == pytest.approx(math.pi * radius_px**2, rel=0.35)
    assert math.hypot(cols.mean() + 0.5 - col, rows.mean() + 0.5 - row) < 0.25 * radius_px
    assert mask[int(row), int(col)]
    # nothing of the bob's colour beyond its disc
    far = np.hypot(cols + 0.5 - col, rows + 0.5 - row) > radius_px + 2.0
    assert not far.any(), f"{far.sum()} bob-coloured pixels outside the disc"
    if view == "top":
        outside = np.hypot(*np.mgrid[0:h, 0:w] + 0.5 - np.array([row, col])[:, None, None])
        assert np.median(img[outside > 2.0 * radius_px]) < 20  # black, not the grey mount


# ----------------------------------------------------------------------------- swing-plane
def test_swing_plane_mp4_decodes(tmp_path, capsys, ffmpeg):
    out = tmp_path / "plane.mp4"
    code, text, err = run(
        capsys, "swing-plane", "--engine", "modulation", "--duration", 400, "--speed", 40,
        "--fps", 2, "--width", 320, "--height", 180, "--out", out,
    )  # fmt: skip
    assert code == 0, err
    assert "from the envelopes" in text
    _meta, frames = read_mp4(out)
    assert frames.shape == (21, 180, 320, 3)
    assert_moving_pictures(frames)


@pytest.mark.parametrize("engine", ss.ENGINES)
def test_swing_plane_every_engine(tmp_path, capsys, engine):
    out = tmp_path / f"{engine}.gif"
    code, _text, err = run(
        capsys, "swing-plane", "--engine", engine, "--duration", 6, "--speed", 2, "--fps", 2,
        "--width", 160, "--height", 90, "--out", out,
    )  # fmt: skip
    assert code == 0, err
    frames, _ = read_gif(out)
    assert frames.shape == (7, 90, 160, 3)
    assert_moving_pictures(frames)


# ----------------------------------------------------------------------------- bad input
@pytest.fixture
def no_simulation(monkeypatch):
    """Fail the test if anything simulates: bad input must be refused before any work."""

    def forbidden(*args, **kwargs):
        raise AssertionError("simulate() was called for a request that should be refused")

    monkeypatch.setattr(ss._engines, "simulate", forbidden)


@pytest.mark.parametrize("command", ["render", "swing-plane"])
@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--out", "{d}/m.avi"], "movies are written as .mp4 or .gif"),
        (["--out", "{d}/m"], "extension '(none)'"),
        (["--out", "{d}/m.mp4", "--width", "0"], "positive integer (set with --width)"),
        (["--out", "{d}/m.mp4", "--width", "-64"], "positive integer (set with --width)"),
        (["--out", "{d}/m.mp4", "--height", "0"], "positive integer (set with --height)"),
        (
            ["--out", "{d}/m.mp4", "--width", "161", "--height", "90"],
            "even width and height; got 161x90: use e.g. 162x90 pixels (set with --width)",
        ),
        (["--out", "{d}/m.gif", "--width", "99999"], "at most 4096 pixels (set with --width)"),
        (
            ["--out", "{d}/m.mp4", "--fps", "0"],
            "frame rate = 0.0 frames/s is not allowed: it must be positive and finite "
            "(set with --fps)",
        ),
        (["--out", "{d}/m.mp4", "--fps", "nan"], "must be positive and finite (set with --fps)"),
        (["--out", "{d}/m.gif", "--fps", "60"], "at most 50 frames per second"),
        (["--out", "{d}/m.mp4", "--speed", "-1"], "speed = -1.0 simulated s per movie s"),
        (["--out", "{d}/m.mp4", "--speed", "1"], "more than 10,000: lower the frame rate"),
        (
            ["--out", "{d}/m.mp4", "--speed", "1"],
            "raise the speed to at least 3 (set with --speed)",
        ),
        (["--out", "{d}/m.mp4", "--trail", "-1"], "trail length = -1.0 s"),
        (["--out", "{d}/m.mp4", "--trail", "-1"], "(set with --trail)"),
        (["--out", "{d}/m.mp4", "--duration", "0"], "duration = 0.0 s"),
        (["--out", "{d}/m.mp4", "--duration", "0"], "(set with --duration)"),
        (["--out", "{d}/m.mp4", "--duration", "20", "--sample-dt", "0.051"], "not a multiple"),
        (["--out", "{d}/m.mp4", "--ic", "0", "0", "2", "0", "0", "0"], "above the pivot"),
        (["--out", "{d}/m.mp4", "--stiffness", "1"], "l0"),
        (["--out", "{d}/missing/m.mp4"], "does not exist"),
    ],
)
def test_bad_requests_fail_before_any_work(tmp_path, capsys, no_simulation, command, argv, message):
    argv = [a.format(d=tmp_path) for a in argv]
    code, _out, err = run(capsys, command, *argv)
    assert code == 2
    assert message in err and "Traceback" not in err
    assert err.startswith("swingspring: error: ")
    assert os.listdir(tmp_path) == []


def test_swing_plane_refuses_a_pure_bounce_before_work(tmp_path, capsys, no_simulation):
    code, _, err = run(
        capsys, "swing-plane", "--ic", 0, 0, 0.01, 0, 0, 0.001, "--out", tmp_path / "m.gif"
    )
    assert code == 2 and "no swing plane" in err and "(set with --ic)" in err


@pytest.mark.parametrize("command", ["render", "swing-plane"])
def test_existing_output_needs_force(tmp_path, capsys, no_simulation, command):
    out = tmp_path / "m.gif"
    out.write_bytes(b"keep me")
    code, _, err = run(capsys, command, "--out", out)
    assert code == 2 and "already exists; allow overwriting it explicitly" in err
    assert "(set with --force)" in err
    assert out.read_bytes() == b"keep me"


def test_render_refuses_an_exaggeration_that_reaches_the_pivot(tmp_path, capsys, gl):
    code, _, err = run(
        capsys, "render", "--duration", 3, "--speed", 1, "--fps", 2, "--exaggerate", 1000,
        "--out", tmp_path / "m.gif",
    )  # fmt: skip
    assert code == 2 and "exaggeration 1000 draws" in err and "or less" in err
    assert "(set with --exaggerate)" in err
    assert os.listdir(tmp_path) == []


def test_render_refuses_nonpositive_exaggeration_before_work(tmp_path, capsys, no_simulation):
    code, _, err = run(capsys, "render", "--exaggerate", "0", "--out", tmp_path / "m.gif")
    assert code == 2 and "exaggeration = 0.0 times true scale is not allowed" in err
    assert "must be positive and finite (set with --exaggerate)" in err


def test_no_gl_backend_is_a_clear_error_before_work(tmp_path, capsys, no_simulation, monkeypatch):
    from swingspring_mj.analysis import _headless

    down = _headless.HeadlessStatus(
        None,
        "unavailable",
        (("egl", "cannot open display"), ("osmesa", "crashed with signal 11")),
    )
    monkeypatch.setattr(_headless, "configure_headless", lambda **kw: down)
    code, _, err = run(capsys, "render", "--out", tmp_path / "m.gif")
    assert code == 2 and "cannot render: MuJoCo offscreen rendering is unavailable" in err
    assert "egl:" in err and "osmesa:" in err
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("ext", [".gif", ".mp4"])
@pytest.mark.parametrize("exc", [RuntimeError("encoder failed"), KeyboardInterrupt()])
def test_no_partial_file_on_failure(tmp_path, ext, exc):
    if ext == ".mp4":
        pytest.importorskip("imageio_ffmpeg")
    request = _video.check_movie_request(tmp_path / f"m{ext}", width=64, height=36, force=False)
    frame = np.full((36, 64, 3), 128, dtype=np.uint8)
    with pytest.raises(type(exc)), _video.open_video_writer(request, 10.0) as sink:
        sink.write(frame)
        sink.write(frame[::-1].copy())
        raise exc
    assert os.listdir(tmp_path) == []


def test_wrong_frame_size_is_an_error_not_a_corrupt_movie(tmp_path):
    request = _video.check_movie_request(tmp_path / "m.gif", width=64, height=36, force=False)
    with pytest.raises(SwingSpringError, match="frame of shape"):
        with _video.open_video_writer(request, 10.0) as sink:
            sink.write(np.zeros((36, 63, 3), dtype=np.uint8))
    assert os.listdir(tmp_path) == []


# ----------------------------------------------------------------------------- helpers
@pytest.mark.parametrize(
    ("duration", "speed"), [(1000.0, 20.0), (340.0, 10.0), (60.0, 1.0), (30.0, 1.0), (61, 2.0)]
)
def test_default_speed_fits_a_minute(duration, speed):
    assert _video.default_speed(duration) == speed
    assert duration / speed <= _video.DEFAULT_MOVIE_SECONDS


def test_timing_of_the_issue_example():
    # 1000 s at --speed 40 and 30 fps: 25 s of movie, frames every 4/3 s of simulation
    timing = _video.plan_timing(1000.0, ext=".mp4", fps=None, speed=40.0, force=False)
    assert timing.n_frames == 751 and timing.movie_seconds == pytest.approx(25.03, abs=0.01)
    assert timing.times[-1] == pytest.approx(1000.0)
    # --force lifts the frame limit
    big = _video.plan_timing(1000.0, ext=".mp4", fps=30.0, speed=1.0, force=True)
    assert big.n_frames == 30_001


def test_hermite_interpolation_between_samples():
    """Interpolating 0.05 s samples reproduces a 0.0125 s run to < 1e-6 m (a 1 cm swing)."""
    coarse = ss.simulate("mujoco", duration=10.0, sample_dt=0.05)
    fine = ss.simulate("mujoco", duration=10.0, sample_dt=0.0125)
    pos, vel = _video.interpolate_state(coarse, fine.t)
    assert np.max(np.abs(pos - fine.pos)) < 1e-6
    assert np.max(np.abs(vel - fine.vel)) < 2e-5
    # exact at the samples
    pos, _ = _video.interpolate_state(coarse, coarse.t[:50])
    np.testing.assert_allclose(pos, coarse.pos[:50], rtol=0, atol=1e-15)


def test_library_errors_name_quantities_not_flags(tmp_path):
    """The library speaks of quantities and passes ``parameter``; only the CLI knows flags."""
    cases = [
        (lambda: _video.plan_timing(10.0, ext=".mp4", fps=0.0, speed=None, force=False), "fps"),
        (lambda: _video.plan_timing(10.0, ext=".gif", fps=60.0, speed=None, force=False), "fps"),
        (lambda: _video.plan_timing(1e5, ext=".mp4", fps=30.0, speed=1.0, force=False), "speed"),
        (lambda: _video.check_trail(-1.0), "trail"),
        (lambda: _render.check_exaggeration(float("inf")), "exaggerate"),
        (
            lambda: _video.check_movie_request(
                tmp_path / "m.mp4", width=161, height=90, force=False
            ),
            "width",
        ),
    ]
    for call, parameter in cases:
        with pytest.raises(SwingSpringError) as info:
            call()
        assert info.value.parameter == parameter
        assert "--" not in str(info.value), str(info.value)


def test_progress_quiet_unless_a_terminal(monkeypatch):
    from swingspring_mj.analysis._progress import ProgressLine

    quiet = io.StringIO()
    with ProgressLine(10, "x", stream=quiet) as bar:
        for _ in range(10):
            bar.update()
    assert quiet.getvalue() == ""
    # forced on, without tqdm: the own bar, ending at 100 %
    import builtins

    real_import = builtins.__import__

    def no_tqdm(name, *args, **kwargs):
        if name == "tqdm":
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_tqdm)
    loud = io.StringIO()
    with ProgressLine(10, "enc", unit="frame", stream=loud, enabled=True) as bar:
        for _ in range(10):
            bar.update()
    text = loud.getvalue()
    assert "enc 100%" in text and "10/10" in text and "frame/s" in text and text.endswith("\n")


def test_progress_log_lines_off_a_terminal(monkeypatch):
    """Off a terminal with ``log_every_s`` (the sweep's mode): plain lines, one at the end."""
    from swingspring_mj.analysis import _progress

    clock = iter(np.arange(0.0, 100.0, 1.0))  # each reading of the clock is 1 s later
    monkeypatch.setattr(_progress.time, "perf_counter", lambda: float(next(clock)))
    log = io.StringIO()
    bar = _progress.ProgressLine(
        30, "sweep", unit="run", initial=6, enabled=True, stream=log, log_every_s=10.0,
        count_failures=True,
    )  # fmt: skip
    for _ in range(24):
        bar.update(1, failed=1)
    bar.close()
    lines = log.getvalue().splitlines()
    # a line at the first update, then every 10 s, and the last at 30/30; no bar characters
    assert lines[0] == "sweep: 7/30 runs done (1 failed in this session), 1.0 s"
    assert lines[-1] == "sweep: 30/30 runs done (24 failed in this session), 24.0 s"
    assert len(lines) == 4 and "\r" not in log.getvalue()


def test_atomic_writer_honours_the_umask_and_cleans_up(tmp_path):
    from swingspring_mj.core._io import atomic_output

    old = os.umask(0o027)
    try:
        with atomic_output(tmp_path / "a.txt", "w") as fh:
            fh.write("done")
    finally:
        os.umask(old)
    assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o640
    for exc in (RuntimeError("failed"), KeyboardInterrupt()):
        with pytest.raises(type(exc)), atomic_output(tmp_path / "a.txt", "w") as fh:
            fh.write("half")
            raise exc
    assert os.listdir(tmp_path) == ["a.txt"] and (tmp_path / "a.txt").read_text() == "done"


def test_trail_is_smooth_even_for_coarse_sampling():
    traj = ss.simulate("mujoco", duration=20.0, sample_dt=0.2)
    times, pos = _video.trail_samples(traj, 15.0, 8.0)
    # 1/40 of the 2 s pendular period, not the 0.2 s samples
    assert np.diff(times) == pytest.approx(0.05, rel=1e-9)
    assert times[0] == pytest.approx(7.0) and times[-1] == 15.0
    np.testing.assert_allclose(pos[-1], _video.interpolate_state(traj, 15.0)[0])
    assert _video.trail_samples(traj, 0.0, 8.0) is None
    assert _video.trail_samples(traj, 5.0, 0.0) is None


@pytest.mark.parametrize("value", ["osmesa", "nonsense"])
def test_an_unusable_mujoco_gl_falls_back_and_says_so(tmp_path, gl, value):
    """MUJOCO_GL=osmesa without libOSMesa (or a value MuJoCo does not know) renders with a
    backend that works here and says on stderr what was wrong and what to set."""
    import ctypes.util
    import subprocess
    import sys

    if value == "osmesa" and ctypes.util.find_library("OSMesa") is not None:
        pytest.skip("libOSMesa is installed: MUJOCO_GL=osmesa is usable here")
    out = tmp_path / "m.gif"
    env = {**os.environ, "MUJOCO_GL": value}
    env.pop("SWINGSPRING_MUJOCO_GL_PROBED", None)
    env.pop("PYOPENGL_PLATFORM", None)
    argv = ["render", "--duration", "1", "--width", "64", "--quality", "low", "--out", str(out)]
    proc = subprocess.run(
        [sys.executable, "-m", "swingspring_mj", *argv],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert out.is_file() and "Traceback" not in proc.stderr
    assert f"the MUJOCO_GL={value!r} that was set did not work" in proc.stderr
    assert "unset it" in proc.stderr
    if value == "nonsense":
        assert "is not a rendering backend MuJoCo knows" in proc.stderr


def test_render_draws_the_segmented_coil_of_a_real_spring(tmp_path, capsys, gl):
    """A 4-segment coil with a finite bob renders to GIF, and its frames are not the point
    mass's: the coil's capsules along the nodes and the real-size bob are drawn."""
    common = ["--duration", 2, "--speed", 1, "--fps", 4, "--width", 96, "--height", 96,
              "--view", "side", "--exaggerate", 10]  # fmt: skip
    point, real = tmp_path / "point.gif", tmp_path / "real.gif"
    code, _text, err = run(capsys, "render", *common, "--out", point)
    assert code == 0, err
    code, text, err = run(
        capsys, "render", *common, "--spring-mass", 0.2, "--segments", 4, "--bob-radius", 0.04,
        "--out", real,
    )  # fmt: skip
    assert code == 0, err
    assert "real spring   spring mass 0.2 kg, 4 segments" in text
    frames_point, _ = read_gif(point)
    frames_real, _ = read_gif(real)
    assert frames_real.shape == frames_point.shape == (9, 96, 96, 3)
    assert_moving_pictures(frames_real)
    diff = np.abs(frames_real.astype(int) - frames_point.astype(int)).mean(axis=(1, 2, 3))
    assert np.all(diff > 0.5), diff
    # the chain is posed from the stored states: the drawn bob sits where the trail says
    from swingspring_mj.core._spring_options import SpringOptions, coil_points, run_real_spring

    opts = SpringOptions(spring_mass_kg=0.2, segments=4, bob_radius_m=0.04)
    run_ = run_real_spring(ss.PAPER_STATE, ss.PAPER_PARAMS, opts, duration=2.0)
    with _render.SpringRenderer(
        run_.trajectory, width=96, height=96, view="side", exaggerate=10.0, options=opts,
        qpos=run_.qpos,
    ) as r:  # fmt: skip
        r.frame(1.0)
        points = coil_points(r.model, r.data)
    assert points.shape == (5, 3)
    bob = points[-1] - np.array([0.0, 0.0, ss.PAPER_PARAMS.l])
    expected = 10.0 * run_.trajectory.pos[20]
    assert np.linalg.norm(bob - expected) < 0.05 * np.linalg.norm(expected)
