"""The lab camera of ``swingspring render --camera``: the truth beside the movie is where the bob
is in the picture, the floor camera mirrors the sense, blur, noise and compression do what they
say (seeded), the chessboard's corners are where the intrinsics put them, and bad requests fail
before any work with one line (exit 2).

Frames are small (at most 320x240) and few; rendering tests skip without an OpenGL backend,
MP4 tests without imageio-ffmpeg, the OpenCV corner test without cv2.
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

import swingspring_mj as ss
from swingspring_mj import cli
from swingspring_mj.analysis.movies import _chessboard as cb
from swingspring_mj.analysis.movies import labcam as lc
from swingspring_mj.analysis.movies._video import interpolate_state
from swingspring_mj.core._params import PAPER_PARAMS

W, H = 320, 240


def run(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def swing():
    """A wide, nearly circular swing, counter-clockwise seen from above (x towards y)."""
    omega = PAPER_PARAMS.omega_R
    state = ss.InitialState(pos=(0.12, 0.0, 0.0), vel=(0.0, 0.9 * 0.12 * omega, 0.0))
    return ss.simulate("exact", state, duration=2.5)


def bob_centroid(img: np.ndarray) -> tuple[float, float, int]:
    """Centroid (u, v) px and area of the orange pixels (the bob's colour, any shading)."""
    f = img.astype(np.int32)
    r, g, b = f[..., 0], f[..., 1], f[..., 2]
    mask = (r > 90) & (r - b > 60) & (g < 0.8 * r) & (g > b)
    vv, uu = np.nonzero(mask)
    return float(uu.mean()), float(vv.mean()), int(mask.sum())


def signed_area(x: np.ndarray, y: np.ndarray) -> float:
    """Shoelace area of a closed path: positive when it turns counter-clockwise."""
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


# ----------------------------------------------------------------------------- geometry
def test_intrinsics_follow_the_field_of_view_and_the_size():
    cam = lc.lab_camera(PAPER_PARAMS, width=640, height=480, preset="oblique", fov=60.0)
    assert cam.fy == pytest.approx(240.0 / math.tan(math.radians(30.0)))
    assert cam.fx == cam.fy
    assert (cam.cx, cam.cy) == (319.5, 239.5)
    np.testing.assert_allclose(cam.rotation @ cam.rotation.T, np.eye(3), atol=1e-12)
    # the look-at point is on the optical axis: the image centre
    np.testing.assert_allclose(cam.project(cam.look_at), [319.5, 239.5], atol=1e-9)
    # the oblique preset: 50 deg above the bob's rest position, 1.5 l away
    off = cam.position - np.array([0.0, 0.0, 1.0])
    assert np.linalg.norm(off) == pytest.approx(1.5)
    assert math.degrees(math.asin(off[2] / 1.5)) == pytest.approx(50.0)


def test_plane_homography_is_the_projection_of_the_plane():
    cam = lc.lab_camera(PAPER_PARAMS, width=W, height=H, preset="oblique", azimuth=-60.0)
    h = cam.plane_homography(1.0)
    xy = np.array([[0.1, -0.05], [-0.2, 0.1], [0.0, 0.0]])
    hom = h @ np.column_stack([xy, np.ones(3)]).T
    np.testing.assert_allclose(
        (hom[:2] / hom[2]).T, cam.project(np.column_stack([xy, np.ones(3)])), atol=1e-9
    )
    pts, spacing = lc.plane_points(cam, np.array([0.0, 0.0, 1.0]), 0.12)
    assert pts.shape == (9, 4) and spacing == pytest.approx(0.1)
    np.testing.assert_allclose(
        pts[:, :2], cam.project(np.column_stack([pts[:, 2:], np.ones(9)])), atol=1e-9
    )
    noisy, _ = lc.plane_points(cam, np.array([0.0, 0.0, 1.0]), 0.12, noise_px=0.5, seed=3)
    err = noisy[:, :2] - pts[:, :2]
    assert 0.1 < np.std(err) < 1.0 and np.array_equal(noisy[:, 2:], pts[:, 2:])


def test_floor_camera_sees_x_mirrored():
    cam = lc.lab_camera(PAPER_PARAMS, width=W, height=H, preset="floor")
    u0, v0 = cam.project([0.0, 0.0, 1.0])
    u_x, v_x = cam.project([0.1, 0.0, 1.0])
    u_y, v_y = cam.project([0.0, 0.1, 1.0])
    assert u_x < u0 and v_x == pytest.approx(v0)  # +x to the left
    assert v_y < v0 and u_y == pytest.approx(u0)  # +y up


# ----------------------------------------------------------------------------- renders
@pytest.mark.parametrize(("preset", "tol"), [("floor", 0.4), ("side", 0.4), ("oblique", 1.0)])
def test_truth_is_where_the_bob_is_in_the_frame(gl, swing, preset, tol):
    """The projected truth against the bob's colour centroid: a few tenths of a pixel (the
    oblique camera: the spring in front of the bob's upper half pulls the centroid down by
    ~0.5 px)."""
    cam = lc.lab_camera(PAPER_PARAMS, width=W, height=H, preset=preset)
    with lc.LabRenderer(swing, cam) as r:
        for k, t in enumerate((0.0, 0.4, 0.9, 1.6)):
            img, centre = r.frame(t, k)
            assert img.shape == (H, W, 3) and img.dtype == np.uint8
            u, v, area = bob_centroid(img)
            assert area > 100
            np.testing.assert_allclose([u, v], cam.project(centre), atol=tol)
            pos, _ = interpolate_state(swing, t)
            np.testing.assert_allclose(centre, pos + np.array([0.0, 0.0, 1.0]), atol=1e-9)


def test_floor_camera_turns_a_counter_clockwise_swing_clockwise(gl, swing):
    cam = lc.lab_camera(PAPER_PARAMS, width=W, height=H, preset="floor")
    times = np.linspace(0.0, 2.0, 9)[:-1]  # one pendular period
    track, world = [], []
    with lc.LabRenderer(swing, cam) as r:
        for k, t in enumerate(times):
            img, centre = r.frame(float(t), k)
            track.append(bob_centroid(img)[:2])
            world.append(centre[:2])
    track, world = np.array(track), np.array(world)
    assert signed_area(world[:, 0], world[:, 1]) > 0  # counter-clockwise from above
    # the picture with its y up: clockwise
    assert signed_area(track[:, 0], -track[:, 1]) < 0


def test_motion_blur_smears_along_the_motion(gl, swing):
    """At the swing's turning points the bob is slow, at its centre fast: a 1/30 s exposure
    stretches the image along the velocity, and a zero exposure is the sharp render."""
    cam = lc.lab_camera(PAPER_PARAMS, width=W, height=H, preset="floor", fov=30.0)
    sharp = lc.check_exposure(30.0)
    blur = lc.check_exposure(30.0, exposure=1 / 30, subframes=8)
    t = 0.5  # a quarter period: the bob crosses the y axis moving along -x, fast
    with lc.LabRenderer(swing, cam, sharp) as r:
        img0, _ = r.frame(t, 0)
        np.testing.assert_array_equal(img0, r.sharp(t))
        r.exposure = blur
        img1, centre = r.frame(t, 0)

    u, v = np.rint(cam.project(centre)).astype(int)

    def edges(img):
        """Steepest step of the bob's colour along the row and the column through its
        centre (across its left/right and its top/bottom edges), grey levels per px."""
        c = img[..., 0].astype(np.float64) - img[..., 2]
        return np.abs(np.diff(c[v, :])).max(), np.abs(np.diff(c[:, u])).max()

    (du0, dv0), (du1, dv1) = edges(img0), edges(img1)
    _, vel = interpolate_state(swing, t)
    assert abs(vel[0]) > 3 * abs(vel[1])  # moving along x: along u in the floor camera
    assert du1 < 0.5 * du0  # the edges across the motion smeared over several pixels
    assert dv1 > 0.7 * dv0  # the edges along it hardly
    # the blurred centroid is still the truth (the exposure is centred on t)
    np.testing.assert_allclose(bob_centroid(img1)[:2], cam.project(centre), atol=0.5)


def test_the_blurred_square_matches_the_full_picture(gl, swing):
    """Blur renders only a square around the bob through an off-axis frustum: its pixels are
    the full picture's, so the seam is invisible."""
    cam = lc.lab_camera(PAPER_PARAMS, width=W, height=H, preset="oblique")
    with lc.LabRenderer(swing, cam, quality="medium") as r:
        centre = r.pose(0.7)
        full = r.views.draw()
        u0, v0, size = r.blur_box(centre[None, :])
        assert size < H // 2 and 0 <= u0 <= W - size and 0 <= v0 <= H - size
        crop = r.views.draw(crop=(u0, v0, size))
    diff = np.abs(crop.astype(int) - full[v0 : v0 + size, u0 : u0 + size])
    assert diff.max() <= 2


def test_exposure_averages_in_linear_light_and_the_noise_is_seeded():
    black = np.zeros((4, 4, 3), np.uint8)
    white = np.full((4, 4, 3), 255, np.uint8)
    mean = lc.expose([black, white], lc.Exposure(exposure_s=0.01, subframes=2), 0)
    assert np.all(mean == round(255 * 0.5 ** (1 / 2.2)))  # 186, not 128
    grey = np.full((200, 200, 3), 128, np.uint8)
    read = lc.Exposure(noise=5.0, seed=1)
    a, b = lc.expose([grey], read, 7), lc.expose([grey], read, 7)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, lc.expose([grey], read, 8))  # frame by frame
    assert not np.array_equal(a, lc.expose([grey], lc.Exposure(noise=5.0, seed=2), 7))
    assert np.std(a.astype(float)) == pytest.approx(5.0, rel=0.05)
    assert abs(np.mean(a.astype(float)) - 128) < 0.1
    # shot noise: a Poisson count of full_well * linear electrons
    well = 1000.0
    shot = lc.expose([grey], lc.Exposure(full_well=well), 0).astype(float)
    lin = (128 / 255) ** 2.2
    expect = 255 / 2.2 * lin ** (1 / 2.2 - 1) * math.sqrt(lin / well)
    assert np.std(shot) == pytest.approx(expect, rel=0.05)
    dark = lc.expose([np.full((200, 200, 3), 20, np.uint8)], lc.Exposure(full_well=well), 0)
    assert np.std(dark.astype(float)) > expect  # relatively noisier where it is dark


# ----------------------------------------------------------------------------- the command
def read_mp4(path):
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    return np.stack([np.frombuffer(f, dtype=np.uint8).reshape(h, w, 3) for f in reader])


def read_truth(path):
    with open(path) as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


LAB = ("render", "--engine", "exact", "--ic", "0.1", "0", "0.02", "0", "0.2", "0",
       "--width", "160", "--height", "120", "--quality", "low")  # fmt: skip


def test_render_camera_writes_the_movie_and_the_truth(tmp_path, capsys, gl):
    pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / "clip.mp4"
    code, text, err = run(capsys, *LAB, "--camera", "floor", "--duration", "1", "--out", out,
                          "--noise", "2", "--seed", "4")  # fmt: skip
    assert code == 0, err
    assert "floor at" in text and "clip.truth.csv" in text
    frames = read_mp4(out)
    truth = read_truth(tmp_path / "clip.truth.csv")
    assert frames.shape == (31, 120, 160, 3)
    np.testing.assert_allclose(truth["t"], np.arange(31) / 30, atol=1e-6)
    assert truth["x"][0] == pytest.approx(0.1) and truth["z"][0] == pytest.approx(1.02)
    for k in (0, 15, 30):  # after H.264 the centroid is still the truth
        u, v, _ = bob_centroid(frames[k])
        assert abs(u - truth["u"][k]) < 0.5 and abs(v - truth["v"][k]) < 0.5
    meta = json.loads((tmp_path / "clip.truth.json").read_text())
    cam = json.loads((tmp_path / "clip.camera.json").read_text())
    assert meta["format"] == "swingspring-labcam-truth" and meta["fps"] == 30.0
    assert cam["format"] == "swingspring-camera-calibration" and cam["image_size"] == [160, 120]
    assert cam == meta["camera_calibration"]
    assert meta["exposure"]["seed"] == 4 and meta["compression"]["crf"] == 20
    h = np.array(meta["plane"]["homography_world_xy_to_px"])
    with open(tmp_path / "clip.plane.csv") as fh:
        pts = np.array([[float(c) for c in r] for r in csv.reader(
            line for line in fh if not line.startswith("#")) if r[0] != "u"])  # fmt: skip
    assert pts.shape == (9, 4)
    hom = h @ np.column_stack([pts[:, 2:], np.ones(9)]).T
    np.testing.assert_allclose((hom[:2] / hom[2]).T, pts[:, :2], atol=1e-3)
    # the same request gives the same movie and truth (the noise is seeded)
    again = tmp_path / "again.mp4"
    assert run(capsys, *LAB, "--camera", "floor", "--duration", "1", "--out", again,
               "--noise", "2", "--seed", "4")[0] == 0  # fmt: skip
    np.testing.assert_array_equal(read_mp4(again), frames)
    assert (tmp_path / "again.truth.csv").read_text().split("\n", 1)[1] == (
        tmp_path / "clip.truth.csv"
    ).read_text().split("\n", 1)[1]
    # existing truth files are refused without --force, the movie name being new
    (tmp_path / "third.plane.csv").write_text("x")
    code, _, err = run(capsys, *LAB, "--camera", "floor", "--duration", "1",
                       "--out", tmp_path / "third.mp4")  # fmt: skip
    assert code == 2 and "third.plane.csv" in err and "already exists" in err
    assert not (tmp_path / "third.mp4").exists()


def test_higher_crf_compresses_more_and_loses_more(tmp_path, capsys, gl):
    pytest.importorskip("imageio_ffmpeg")
    cam = lc.lab_camera(PAPER_PARAMS, width=160, height=120, preset="oblique")
    traj = ss.simulate("exact", ss.InitialState(pos=(0.1, 0, 0.02), vel=(0, 0.2, 0)),
                       duration=0.3)  # fmt: skip
    with lc.LabRenderer(traj, cam, quality="low") as r:
        sharp = np.stack([r.sharp(k / 30) for k in range(10)])
    errors, sizes = [], []
    for crf in (10, 38):
        out = tmp_path / f"c{crf}.mp4"
        code, _, err = run(capsys, *LAB, "--camera", "oblique", "--duration", "0.3",
                           "--crf", crf, "--out", out)  # fmt: skip
        assert code == 0, err
        errors.append(np.abs(read_mp4(out).astype(float) - sharp).mean())
        sizes.append(out.stat().st_size)
    assert sizes[1] < 0.7 * sizes[0]
    assert errors[1] > 1.5 * errors[0]


# ----------------------------------------------------------------------------- chessboard
@pytest.fixture(scope="module")
def board_set(tmp_path_factory, gl):
    out = tmp_path_factory.mktemp("calib") / "set"
    cam = lc.lab_camera(PAPER_PARAMS, width=W, height=H, preset="floor")
    summary = cb.render_chessboard_set(PAPER_PARAMS, cam, out, board=(7, 5), square=0.03, poses=4)
    return cam, out, summary


def corners_of(out):
    with open(out / "corners.csv") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    by = {}
    for r in rows:
        by.setdefault(r["image"], []).append([float(r["u"]), float(r["v"])])
    return {k: np.array(v) for k, v in by.items()}


def test_chessboard_truth_is_in_the_calibration_layout(board_set):
    cam, out, summary = board_set
    truth = json.loads((out / "camera_truth.json").read_text())
    assert set(truth) == {"format", "version", "image_size", "camera_matrix", "dist_coeffs",
                          "rms_reprojection_px", "images_used", "board", "square_m"}  # fmt: skip
    assert truth["board"] == [7, 5] and truth["square_m"] == 0.03 and truth["images_used"] == 4
    np.testing.assert_allclose(truth["camera_matrix"], cam.camera_matrix)
    assert len(summary["images"]) == 4 and all((out / n).is_file() for n in summary["images"])


def test_chessboard_squares_are_where_the_intrinsics_put_them(board_set):
    """Without OpenCV: between four neighbouring corners the picture is black or white as the
    pattern says (the corners' pixels come from the true camera)."""
    from PIL import Image

    _, out, _ = board_set
    corners = corners_of(out)
    for name, uv in corners.items():
        img = np.asarray(Image.open(out / name).convert("L")).astype(float)
        grid = uv.reshape(5, 7, 2)
        for j in range(4):
            for i in range(6):
                c = grid[j : j + 2, i : i + 2].reshape(4, 2).mean(axis=0)
                value = img[round(c[1]), round(c[0])]
                # square (i, j) between corners i..i+1, j..j+1: black where i + j is even
                assert (value > 150) if (i + j) % 2 else (value < 60), (name, i, j, value)


def test_chessboard_corners_found_by_opencv_are_the_truth(board_set):
    cv2 = pytest.importorskip("cv2")
    _, out, _ = board_set
    for name, uv in corners_of(out).items():
        g = cv2.imread(str(out / name), cv2.IMREAD_GRAYSCALE)
        ok, found = cv2.findChessboardCorners(g, (7, 5))
        assert ok, name
        crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)
        found = cv2.cornerSubPix(g, found, (5, 5), (-1, -1), crit).reshape(-1, 2)
        if np.linalg.norm(found[0] - uv[0]) > np.linalg.norm(found[-1] - uv[0]):
            found = found[::-1]  # OpenCV may start from the other end
        assert np.max(np.abs(found - uv)) < 0.3, name


# ----------------------------------------------------------------------------- bad input
BAD = [
    (("--camera", "ceiling"), "camera preset 'ceiling': choose one of floor, oblique, side"),
    (("--camera", "floor", "--fov", "0"), "strictly between 0 and 180"),
    (("--camera", "floor", "--fov", "180"), "strictly between 0 and 180"),
    (("--camera", "floor", "--camera-pos", "0,0,1.02"), "inside the bob"),
    (("--camera", "floor", "--exposure", "0.05"), "longer than the frame interval"),
    (("--camera", "floor", "--fps", "60", "--exposure", "0.02"), "longer than the frame"),
    (("--camera", "floor", "--exposure", "-1"), "must be zero (sharp) or positive"),
    (("--camera", "floor", "--subframes", "0", "--exposure", "0.01"), "from 1 to 64"),
    (("--camera", "floor", "--speed", "5"), "records in real time"),
    (("--camera", "floor", "--duration", "400"), "12,001 frames, more than 10,000"),
    (("--camera", "floor", "--crf", "60"), "0 (best) to 51"),
    (("--camera", "floor", "--noise", "-2"), "read noise = -2.0"),
    (("--fov", "40"), "describe a lab camera: add --camera"),
    (("--camera", "oblique", "--camera-pos", "1,1,1", "--azimuth", "10"), "either a position"),
    (("--camera", "oblique", "--elevation", "120"), "between -90"),
    (("--camera", "oblique", "--camera-pos", "0,0,-0.5"), "outside the lab"),
    (("--camera", "oblique", "--camera-pos", "1,2"), "give X,Y,Z"),
    (("--camera", "oblique", "--look-at", "0,0,1", "--camera-pos", "0,0,1"), "look-at point"),
    (("--camera", "side", "--camera-pos", "0,-2,1", "--look-at", "0,-3,1"), "does not see the bob"),
    (("--camera", "floor", "--square", "0.02"), "add --chessboard"),
]


@pytest.mark.parametrize(("extra", "message"), BAD)
def test_bad_lab_requests_fail_before_any_work(tmp_path, capsys, gl, extra, message):
    out = tmp_path / "bad.mp4"
    code, text, err = run(capsys, *LAB, "--duration", "0.2", "--out", out, *extra)
    assert code == 2, (text, err)
    assert message in err, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


BAD_BOARD = [
    (("--chessboard", "9x9"), "square board"),
    (("--chessboard", "nine"), "COLSxROWS"),
    (("--chessboard", "9x1"), "3 to 40 inner corners"),
    (("--chessboard", "9x2"), "3 to 40 inner corners"),
    (("--chessboard", "9x6", "--poses", "2"), "from 3 to 100"),
    (("--chessboard", "9x6", "--square", "0"), "side of a square"),
    (("--chessboard", "9x6", "--exposure", "0.01"), "not to the still calibration images"),
    (("--chessboard", "9x6", "--out", "x.mp4"), "leave --out out"),
]


@pytest.mark.parametrize(("extra", "message"), BAD_BOARD)
def test_bad_chessboard_requests(tmp_path, capsys, gl, extra, message):
    out_dir = tmp_path / "calib"
    code, _, err = run(capsys, "render", "--camera", "floor", "--width", "160", "--height",
                       "120", "--out-dir", out_dir, *extra)  # fmt: skip
    assert code == 2 and message in err, err
    assert not out_dir.exists()


def test_chessboard_command(tmp_path, capsys, gl):
    out_dir = tmp_path / "calib"
    argv = ("render", "--camera", "oblique", "--width", "160", "--height", "120",
            "--chessboard", "6x4", "--square", "0.04", "--poses", "3",
            "--out-dir", out_dir)  # fmt: skip
    code, text, err = run(capsys, *argv)
    assert code == 0, err
    assert "6x4 inner corners" in text
    assert sorted(p.name for p in out_dir.iterdir()) == [
        "board_00.png", "board_01.png", "board_02.png", "camera_truth.json", "corners.csv",
        "poses.json",
    ]  # fmt: skip
    code, _, err = run(capsys, *argv)  # again: refused without --force
    assert code == 2 and "already holds" in err
    assert run(capsys, *argv, "--force")[0] == 0
