"""``swingspring calibrate``: a chessboard drawn through a known distorting camera from several
poses (analysis/synth_video.py, an independent OpenCV renderer), the intrinsics and the
distortion recovered, the JSON format exactly as documented, and every bad file refused."""

from __future__ import annotations

import json

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2")

from swingspring_mj.analysis import synth_video as sv  # noqa: E402
from swingspring_mj.cli import main  # noqa: E402
from swingspring_mj.core._errors import InputError  # noqa: E402
from swingspring_mj.video._calibration import FORMAT, load_calibration  # noqa: E402

DIST = (-0.12, 0.05, 0.0, 0.0, 0.0)
KEYS = [
    "format",
    "version",
    "image_size",
    "camera_matrix",
    "dist_coeffs",
    "rms_reprojection_px",
    "images_used",
    "board",
    "square_m",
    "stderr",
]


@pytest.fixture(scope="module")
def boards(tmp_path_factory):
    folder = tmp_path_factory.mktemp("boards")
    cam = sv.floor_camera(480, 360, hfov_deg=50, dist=DIST)
    rng = np.random.default_rng(3)
    paths = []
    for k in range(8):
        rv = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3)])
        tv = np.array([rng.uniform(-0.08, 0.0), rng.uniform(-0.06, 0.0), rng.uniform(0.33, 0.45)])
        p = folder / f"board{k}.png"
        cv2.imwrite(str(p), sv.render_chessboard(cam, (9, 6), 0.02, rv, tv, seed=k))
        paths.append(str(p))
    return cam, paths


def test_recovers_intrinsics_and_distortion(boards, tmp_path, capsys):
    cam, paths = boards
    out = tmp_path / "calib.json"
    assert main(["calibrate", *paths, "--board", "9x6", "--square", "0.02", "--out", str(out)]) == 0
    obj = json.loads(out.read_text())
    assert list(obj) == KEYS
    assert obj["format"] == FORMAT and obj["version"] == 1
    assert obj["image_size"] == [480, 360] and obj["board"] == [9, 6]
    assert obj["images_used"] == 8 and obj["square_m"] == 0.02
    K = np.array(obj["camera_matrix"])
    assert K[0, 1] == 0 and K[1, 0] == 0 and list(K[2]) == [0, 0, 1]
    assert K[0, 0] == pytest.approx(cam.K[0, 0], rel=0.01)
    assert K[1, 1] == pytest.approx(cam.K[1, 1], rel=0.01)
    assert abs(K[0, 2] - cam.K[0, 2]) < 4 and abs(K[1, 2] - cam.K[1, 2]) < 4
    assert obj["dist_coeffs"][0] == pytest.approx(DIST[0], abs=0.02)
    assert obj["rms_reprojection_px"] < 0.3
    # the standard deviations OpenCV estimates from the corners' scatter, printed with the
    # intrinsics: the truth within 4 of them (the rendered corners have no lens-model error,
    # so the scatter is the whole error; measured 0.04-1.2 sigma on these 8 boards)
    err = obj["stderr"]
    assert set(err) == {"fx", "fy", "cx", "cy", "dist_coeffs"} and len(err["dist_coeffs"]) == 5
    for i, key in enumerate(("fx", "fy")):
        assert 0 < err[key] < 0.01 * K[i, i]
        assert abs(K[i, i] - cam.K[i, i]) < 4 * err[key], (key, K[i, i], cam.K[i, i], err[key])
    for i, key in enumerate(("cx", "cy")):
        assert abs(K[i, 2] - cam.K[i, 2]) < 4 * err[key], (key, K[i, 2], cam.K[i, 2], err[key])
    assert abs(obj["dist_coeffs"][0] - DIST[0]) < 4 * err["dist_coeffs"][0]
    printed = capsys.readouterr().out
    assert f"fx {K[0, 0]:.2f} +- {err['fx']:.2g} px" in printed
    calib = load_calibration(out)
    assert calib.stderr == err  # read back
    # the recovered model undistorts like the true one over the whole image, corners (where
    # no board was seen) included, to 2.5 px
    grid = np.stack(np.meshgrid(np.linspace(15, 465, 7), np.linspace(15, 345, 5)), -1)
    pts = grid.reshape(-1, 2)
    from swingspring_mj.video._calibration import CameraCalibration

    truth = CameraCalibration((480, 360), cam.K, np.array(DIST), 0.0, 0, (0, 0), 0.0)
    # compare in the true camera's pixels: normalised rays times the true focal length
    a = (calib.undistort(pts) - K[:2, 2]) / np.diag(K)[:2]
    b = (truth.undistort(pts) - cam.K[:2, 2]) / np.diag(cam.K)[:2]
    assert np.max(np.abs(a - b)) * cam.K[0, 0] < 2.5
    assert "reprojection" in printed


def test_refusals(boards, tmp_path, capsys):
    _, paths = boards
    out = tmp_path / "c.json"
    out.write_text("keep")
    # --out existing without --force: refused, the file untouched
    assert main(["calibrate", *paths, "--board", "9x6", "--square", "0.02", "--out", str(out)]) == 2
    assert out.read_text() == "keep"
    assert "already exists" in capsys.readouterr().err
    # the wrong board (squares counted instead of inner corners): not found, nothing written
    new = tmp_path / "d.json"
    assert (
        main(["calibrate", *paths, "--board", "10x7", "--square", "0.02", "--out", str(new)]) == 2
    )
    err = capsys.readouterr().err
    assert "found in 0 of 8" in err and "Traceback" not in err and not new.exists()
    assert main(["calibrate", *paths, "--board", "9", "--square", "0.02", "--out", str(new)]) == 2
    assert main(["calibrate", *paths, "--board", "9x6", "--square", "-1", "--out", str(new)]) == 2
    not_image = tmp_path / "x.png"
    not_image.write_text("no")
    assert (
        main(["calibrate", str(not_image), "--board", "9x6", "--square", "0.02", "--out", str(new)])
        == 2
    )
    assert not new.exists()


@pytest.mark.parametrize(
    "content, why",
    [
        ("not json at all", "not JSON"),
        ('{"foo": 1}', "format"),
        (json.dumps({"format": FORMAT, "version": 2}), "version"),
        (json.dumps({"format": FORMAT, "version": 1}), "missing"),
    ],
)
def test_load_refuses_other_files(tmp_path, content, why):
    p = tmp_path / "c.json"
    p.write_text(content)
    with pytest.raises(InputError, match="is not a camera calibration") as err:
        load_calibration(p)
    assert why in str(err.value)


def test_load_refuses_bad_matrix(tmp_path, boards):
    cam = boards[0]
    obj = cam.calibration()
    obj["camera_matrix"] = [[1, 0, 0], [0, 1, 0], [0, 0, 2]]
    p = tmp_path / "c.json"
    p.write_text(json.dumps(obj))
    with pytest.raises(InputError, match="camera_matrix"):
        load_calibration(p)
    obj = cam.calibration()
    obj["dist_coeffs"] = [0, 0]
    p.write_text(json.dumps(obj))
    with pytest.raises(InputError, match="dist_coeffs"):
        load_calibration(p)
