"""``swingspring track`` on videos drawn by an independent OpenCV renderer (analysis/synth_video.py,
not MuJoCo): a floor camera looking up and an oblique camera at 50 deg with nine plane points
clicked to 0.5 px through a distorting lens. The tracked path against the projected truth, the
measured precession against the truth's, the mirror sense of ``--view up``, and the bad inputs
of issue 21."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2")

from swingspring_mj.analysis import synth_video as sv  # noqa: E402
from swingspring_mj.analysis.make_tracked_sample import clean_run, lab_spring, lab_state  # noqa: E402
from swingspring_mj.cli import main  # noqa: E402
from swingspring_mj.measure._files import measure_file  # noqa: E402
from swingspring_mj.measure._tracked import measure_arrays  # noqa: E402

DURATION = 36.0
GRID = np.array([[x, y, 0.0] for y in (-0.08, 0.0, 0.08) for x in (-0.08, 0.0, 0.08)])


@pytest.fixture(scope="module")
def run():
    params = lab_spring(detuning=1.0)
    return clean_run(params, lab_state(params, x0=0.025), DURATION + 2.0)


@pytest.fixture(scope="module")
def floor(run, tmp_path_factory):
    cam = sv.floor_camera(320, 240, distance=0.9, hfov_deg=32.0)
    path = tmp_path_factory.mktemp("floor") / "floor.mp4"
    clip = sv.render_clip(
        run, cam, path, duration=DURATION, jitter=0.1, ball=sv.Ball(colour=(60, 210, 235))
    )
    scale = float(cam.depth(np.zeros((1, 3)))[0]) / float(cam.K[0, 0])
    return clip, scale


@pytest.fixture(scope="module")
def oblique(run, tmp_path_factory):
    folder = tmp_path_factory.mktemp("oblique")
    cam = sv.oblique_camera(
        320, 240, elevation_deg=50.0, distance=0.9, hfov_deg=40.0, dist=(-0.1, 0.0, 0.0, 0.0, 0.0)
    )
    clip = sv.render_clip(
        run, cam, folder / "oblique.mp4", duration=DURATION, jitter=0.1, plane_marks=GRID
    )
    uv = cam.project(GRID) + np.random.default_rng(2).normal(0.0, 0.5, (len(GRID), 2))
    pts = folder / "points.csv"
    pts.write_text(
        "u,v,x,y\n"
        + "".join(
            f"{a:.3f},{b:.3f},{p[0]:g},{p[1]:g}\n" for (a, b), p in zip(uv, GRID, strict=True)
        )
    )
    calib = folder / "calib.json"
    calib.write_text(json.dumps(cam.calibration()))
    return clip, pts, calib


def _truth(clip):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return measure_arrays(clip.t, clip.world[:, 0], clip.world[:, 1])


def _read(csv):
    lines = [ln for ln in open(csv).read().splitlines() if not ln.startswith("#")]
    return np.genfromtxt(lines, delimiter=",", names=True)


def _check_path(clip, data):
    # every frame found, at its container time, and on the projected truth (sub-pixel)
    assert data.size == clip.t.size
    assert np.max(np.abs(data["t"] - clip.t)) < 1e-4
    err = np.column_stack([data["u"], data["v"]]) - clip.uv
    assert np.all(np.abs(err.mean(axis=0)) < 0.5)
    assert np.sqrt(np.mean((err - err.mean(axis=0)) ** 2)) < 0.5


def test_floor_camera_up(floor, tmp_path, capsys):
    clip, scale = floor
    out = tmp_path / "floor.csv"
    args = ["track", str(clip.path), "--out", str(out), "--scale", f"{scale:.10g}"]
    assert main([*args, "--view", "up", "--measure", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    s = obj["track"]
    assert s["frames_read"] == s["frames_found"] == clip.t.size
    assert s["frames_rejected"] == s["frames_missing"] == 0
    assert s["frame_times"]["fps_median"] == pytest.approx(30.0, rel=0.01)
    assert s["frame_times"]["interval_max_s"] > 1.1 / 30  # the uneven times were kept
    assert 0 < s["pixel_noise_px"] < 0.5
    _check_path(clip, _read(out))
    got, true = obj["measurement"], _truth(clip)
    assert got["cycles"] >= 2
    err = got["precession_per_cycle_deg"] - true.precession_per_cycle_deg
    assert abs(err) < 0.3 and abs(err) < 3 * got["precession_per_cycle_stderr_deg"]
    # the plane coordinates are the world's (scale and sense), as a camera D below sees a bob
    # z above the rest plane: magnified by D / (D + z) (the bounce's perspective, up to 5 %)
    data = _read(out)
    xy = np.column_stack([data["x"], data["y"]])
    D = scale * clip.camera.K[0, 0]
    seen = clip.world[:, :2] * (D / (D + clip.world[:, 2]))[:, None]
    d = xy - seen
    d -= d.mean(axis=0)  # the tilt and offset of the camera: a constant
    assert np.sqrt(np.mean(d**2)) < 5e-4 and np.max(np.abs(d)) < 2.5e-3  # 1.5 mm per px
    # --view down would be a camera above: the same video gives the mirrored sense
    down = tmp_path / "down.csv"
    assert main([*args[:-2], "--out", str(down), "--scale", f"{scale:.10g}", "--view", "down"]) == 0
    assert "seen from above" in capsys.readouterr().out
    mirrored = measure_file(down, warn=False).precession_per_cycle_deg
    assert mirrored == pytest.approx(-got["precession_per_cycle_deg"], abs=0.05)
    assert true.precession_per_cycle_deg > 0


def test_oblique_camera_plane_points(oblique, tmp_path, capsys):
    clip, pts, calib = oblique
    out, movie = tmp_path / "obl.csv", tmp_path / "overlay.mp4"
    assert (
        main(
            [
                "track",
                str(clip.path),
                "--out",
                str(out),
                "--plane-points",
                str(pts),
                "--camera",
                str(calib),
                "--measure",
                "--overlay",
                str(movie),
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "reprojection error" in text and "precession per cycle" in text
    _check_path(clip, _read(out))
    got, true = measure_file(out, warn=False), _truth(clip)
    err = got.precession_per_cycle_deg - true.precession_per_cycle_deg
    assert abs(err) < 1.0 and abs(err) < 3 * got.precession_per_cycle_stderr_deg
    cap = cv2.VideoCapture(str(movie))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == clip.t.size
    cap.release()


# ----------------------------------------------------------------------------- bad input


@pytest.fixture(scope="module")
def short(run, tmp_path_factory):
    """Three small clips: the bob always, in 40 % of the frames, never."""
    folder = tmp_path_factory.mktemp("short")
    cam = sv.floor_camera(160, 120, distance=0.9, hfov_deg=32.0)
    n = 90
    clips = {}
    for name, hide in (("ok", None), ("rare", np.arange(n) % 5 >= 2), ("none", np.ones(n, bool))):
        clips[name] = sv.render_clip(
            run,
            cam,
            folder / f"{name}.mp4",
            duration=n / 30,
            hide=hide,
            ball=sv.Ball(colour=(60, 210, 235)),
        )
    return clips


def _refused(capsys, argv, *phrases, out=None):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    for p in phrases:
        assert p in err, err
    if out is not None:
        assert not out.exists()
    return err


def test_not_a_video_bad_codec_zero_frames(tmp_path, capsys):
    out = tmp_path / "o.csv"
    text = tmp_path / "notes.mp4"
    text.write_text("hello, this is not a video\n" * 10)
    _refused(capsys, ["track", str(text), "--out", str(out)], "is not a video", out=out)
    # an AVI whose codec no decoder knows: OpenCV's MJPG writer, its fourcc renamed
    good = tmp_path / "mj.avi"
    w = cv2.VideoWriter(str(good), cv2.VideoWriter_fourcc(*"MJPG"), 30, (64, 48))
    for i in range(5):
        w.write(np.full((48, 64, 3), 40 * i, np.uint8))
    w.release()
    bad = tmp_path / "bad.avi"
    bad.write_bytes(good.read_bytes().replace(b"MJPG", b"ZQZQ"))
    _refused(capsys, ["track", str(bad), "--out", str(out)], "cannot be decoded", "ZQZQ", out=out)
    truncated = tmp_path / "cut.mp4"
    truncated.write_bytes(b"\x00\x00\x00\x20ftypisom" + bytes(200))
    _refused(capsys, ["track", str(truncated), "--out", str(out)], "truncated", out=out)
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    import subprocess

    zero = tmp_path / "zero.mp4"
    subprocess.run(
        [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-loglevel",
            "error",
            "-y",
            "-f",
            "lavfi",
            "-i",
            "color=c=black:s=64x48:r=30",
            "-frames:v",
            "0",
            "-c:v",
            "libx264",
            str(zero),
        ],
        check=True,
    )
    _refused(capsys, ["track", str(zero), "--out", str(out)], "zero frames", out=out)


def test_bob_never_found_or_rarely(short, tmp_path, capsys):
    out = tmp_path / "o.csv"
    _refused(
        capsys, ["track", str(short["none"].path), "--out", str(out)], "no moving bob", out=out
    )
    _refused(
        capsys,
        ["track", str(short["none"].path), "--out", str(out), "--bob-color", "235,210,60"],
        "found in none of the 90 frames",
        out=out,
    )
    with pytest.warns(UserWarning, match=r"found in only 36 of 90 frames \(40 %"):
        assert (
            main(["track", str(short["rare"].path), "--out", str(out), "--bob-color", "235,210,60"])
            == 0
        )
    assert _read(out).size == 36
    # an empty time range: zero frames to track
    _refused(
        capsys,
        ["track", str(short["ok"].path), "--out", str(tmp_path / "p.csv"), "--start", "50"],
        "no frame lies between",
        out=tmp_path / "p.csv",
    )


def test_plane_points_and_calibration_refused(short, tmp_path, capsys):
    video = str(short["ok"].path)
    out = tmp_path / "o.csv"
    pts = tmp_path / "p.csv"

    def points(rows):
        pts.write_text("u,v,x,y\n" + "".join(",".join(map(str, r)) + "\n" for r in rows))
        return ["track", video, "--out", str(out), "--plane-points", str(pts)]

    square = [(10, 10, 0, 0), (150, 10, 0.1, 0), (150, 110, 0.1, 0.1), (10, 110, 0, 0.1)]
    _refused(capsys, points(square[:3]), "3 plane point(s)", "at least four", out=out)
    line = [(10 + 20 * i, 10 + 10 * i, 0.02 * i, 0.01 * i) for i in range(5)]
    _refused(capsys, points(line), "lie on one line", out=out)
    off = [*square, (80, 60, 0.05, 0.05), (80, 10, 0.05, 0.0)]
    off[4] = (95, 75, 0.05, 0.05)  # 20 px from where the others put it
    _refused(
        capsys, points(off), "reprojection error", "--max-reprojection" if False else "px", out=out
    )
    with pytest.warns(UserWarning, match="four plane points fix the homography exactly"):
        assert main([*points(square), "--bob-color", "235,210,60"]) == 0
    out.unlink()
    calib = tmp_path / "c.json"
    calib.write_text('{"format": "something else"}')
    _refused(
        capsys,
        ["track", video, "--out", str(out), "--camera", str(calib)],
        "is not a camera calibration",
        out=out,
    )
    _refused(capsys, ["track", video, "--out", str(out), "--scale", "0.001"], "--view", out=out)


def test_out_exists_without_force(short, tmp_path, capsys):
    out = tmp_path / "o.csv"
    out.write_text("keep")
    _refused(capsys, ["track", str(short["ok"].path), "--out", str(out)], "already exists")
    assert out.read_text() == "keep"
    with pytest.warns(UserWarning, match="x, y are image pixels"):
        assert main(["track", str(short["ok"].path), "--out", str(out), "--force"]) == 0
    assert out.read_text().startswith("# swingspring track")


def test_bounce_seen_by_an_oblique_camera_is_fitted():
    """An oblique camera adds z cot(elevation) to the apparent horizontal motion: the swing is
    still found (not the bounce), the azimuth unbiased, the errors and noise not inflated."""
    from scipy.interpolate import CubicHermiteSpline

    params = lab_spring()
    run = clean_run(params, lab_state(params), 151.0)
    t = np.arange(0.0, 150.0, 1.0 / 30.0)
    x, y, z = CubicHermiteSpline(run.t, run.pos, run.vel)(t).T
    rng = np.random.default_rng(4)
    x, y = x + rng.normal(0, 1e-4, t.size), y + rng.normal(0, 1e-4, t.size)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plain = measure_arrays(t, x, y)
        leak = measure_arrays(t, x, y + z / np.tan(np.radians(30.0)))
    assert not any("twice the swing frequency" in w for w in plain.warnings)
    assert any("twice the swing frequency" in w for w in leak.warnings)
    assert leak.swing_frequency_hz == pytest.approx(plain.swing_frequency_hz, rel=1e-3)
    err = leak.precession_per_cycle_deg - plain.precession_per_cycle_deg
    assert abs(err) < 3 * leak.precession_per_cycle_stderr_deg
    # The bounce leaves the single steps alternating by about +-0.25 deg (deterministic: the same
    # for every noise seed), which the stated error takes in through the step-scatter rule (issue
    # 20.6): 0.037 deg against 0.0045 without the leak, over seeds 0-3; the mean stays within
    # 0.012 deg of the leak-free one (a quarter of the stated error).
    assert leak.precession_per_cycle_stderr_deg < 0.05
    assert abs(err) < 0.5 * leak.precession_per_cycle_stderr_deg
    assert leak.noise_m < 2 * plain.noise_m
