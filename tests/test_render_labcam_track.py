"""End to end: videos rendered by ``swingspring render --camera`` tracked by ``swingspring
track``, and rendered chessboards calibrated by ``swingspring calibrate``, against the truth the
renderer wrote beside them.

The tracked path is compared with the truth *as a camera can know it*: the ray through the
bob's projected centre ``(u, v)`` met with the horizontal plane through the rest position
(the inverse of the truth's plane homography). The bob's bounce moves it off that plane, and
the camera cannot tell (a floor camera 0.38 m below sees a 2 cm rise as a 5 % larger swing);
that is the method's error, not the tracker's, and is measured separately.

Skipped without OpenCV (the ``track`` extra), imageio-ffmpeg or an OpenGL backend.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from swingspring_mj import cli

pytest.importorskip("cv2")
pytest.importorskip("imageio_ffmpeg")
pytest.importorskip("swingspring_mj.video")

# the lab spring of analysis/make_tracked_sample.py (l = 0.4 m, bounce 1 % above twice the
# swing), 5 cm out and 2 cm up, pushed sideways: the swing wider than the 4 cm bob, which
# track's automatic colour needs (its background is the median of the first seconds; a swing
# narrower than the bob leaves the bob in it: with 1.2 cm the floor clip's bob is not found)
SPRING = ("--mass", "0.2", "--length", "0.4", "--gravity", "9.81", "--stiffness", "20.014362",
          "--ic", "0.05", "0", "0.02", "0", "0.064", "0", "--engine", "exact")  # fmt: skip


def run(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def table(path):
    with open(path) as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def in_plane(meta, u, v):
    """World x, y (m) where the rays through pixels ``u, v`` meet the truth's rest plane."""
    h = np.linalg.inv(np.array(meta["plane"]["homography_world_xy_to_px"]))
    q = h @ np.vstack([u, v, np.ones_like(u)])
    return (q[:2] / q[2]).T


def render_and_track(tmp_path, capsys, preset, seconds, track_opts, *extra, exposure="0.0167"):
    clip = tmp_path / f"{preset}.mp4"
    code, _, err = run(capsys, "render", "--camera", preset, *SPRING, "--duration", seconds,
                       "--width", "320", "--height", "240", "--quality", "low",
                       "--exposure", exposure, "--noise", "2", "--crf", "23", "--out", clip,
                       *extra)  # fmt: skip
    assert code == 0, err
    meta = json.loads((tmp_path / f"{preset}.truth.json").read_text())
    truth = table(tmp_path / f"{preset}.truth.csv")
    out = tmp_path / f"{preset}.csv"
    code, text, err = run(capsys, "track", clip, "--out", out, "--json", *track_opts(meta))
    assert code == 0, err
    summary = json.loads(text)["track"]
    return meta, truth, table(out), summary


def matched(truth, tracked):
    """The truth's rows at the tracked frames' times."""
    idx = np.searchsorted(truth["t"], tracked["t"] - 1e-4)
    assert np.allclose(truth["t"][idx], tracked["t"], atol=1e-3)
    return {k: v[idx] for k, v in truth.items()}


def test_floor_camera_tracked_with_scale_and_view_up(tmp_path, capsys, gl):
    """The floor camera tracked with ``--scale (d / f) --view up``: every frame found, the
    sense of the swing kept, the path within 0.6 mm RMS of the truth in the rest plane. At
    1.5 mm/px that is 0.4 px: the tracker's own noise on this clip (blur, 2 grey levels of
    noise, CRF 23) is ~0.2 px (measured 0.18-0.24 px against the truth, and its estimate
    pixel_noise_px ~0.15 px), and the shading of the lit ball shifts its colour centroid with
    the position by up to ~0.3 px (a 2 % larger swing along v, measured). ``--view up`` reads
    the mirror image as seen from above *turned by 180 deg* (x along -u, y along +v for this
    camera, whose image up is world +y): a rotation, so angles differ by a constant and the
    sense and the precession are the truth's."""

    def opts(meta):
        d = meta["rest_position_m"][2] - meta["camera"]["position_m"][2]
        return ["--scale", f"{d / meta['camera']['fy']:.10g}", "--view", "up"]

    meta, truth, got, summary = render_and_track(tmp_path, capsys, "floor", "4", opts)
    assert summary["frames_found"] == summary["frames_read"] == truth["t"].size
    ref = matched(truth, got)
    want = in_plane(meta, ref["u"], ref["v"])
    have = np.column_stack([got["x"], got["y"]])
    # the linear map from the truth to the tracked path: a half turn, scale 1
    a, *_ = np.linalg.lstsq(want - want.mean(0), have - have.mean(0), rcond=None)
    np.testing.assert_allclose(a, -np.eye(2), atol=0.03)
    assert np.linalg.det(a) > 0  # a rotation: the sense is kept
    err = have + want
    assert np.sqrt(np.mean(np.sum(err**2, axis=1))) < 0.6e-3
    # the detected centres against the truth's pixels: within a pixel in every frame
    duv = np.hypot(got["u"] - ref["u"], got["v"] - ref["v"])
    assert np.max(duv) < 1.0
    assert summary["pixel_noise_px"] < 0.3
    # what the bounce does to a vertical camera: the true x, y differ from the rest-plane
    # reading by the rise over the distance (here up to 2 cm / 0.38 m of the swing)
    true_xy = np.column_stack([ref["x"], ref["y"]])
    d = meta["rest_position_m"][2] - meta["camera"]["position_m"][2]
    dz = ref["z"] - meta["rest_position_m"][2]
    np.testing.assert_allclose(want * (d + dz)[:, None] / d, true_xy, atol=1e-6)


def test_oblique_camera_tracked_with_its_plane_points(tmp_path, capsys, gl):
    """The oblique camera with the nine plane points written beside it (clicked with 0.5 px
    error): the tracked path a near-constant offset from the truth in the rest plane (under
    2 mm: the spring covers part of the bob's upper half, which pulls the colour centroid down
    the picture by ~0.1-0.5 px) and within 1.2 mm RMS of it otherwise (0.76 mm measured: at
    1.8 mm/px across and 2.4 mm/px along the view, the tracker's ~0.2 px noise and the
    homography's error from the clicked points, ~0.2 px)."""

    def opts(meta):
        return ["--plane-points", str(tmp_path / "oblique.plane.csv")]

    meta, truth, got, summary = render_and_track(
        tmp_path, capsys, "oblique", "4", opts, "--plane-noise", "0.5", "--seed", "2"
    )
    assert summary["frames_found"] == summary["frames_read"] == truth["t"].size
    ref = matched(truth, got)
    want = in_plane(meta, ref["u"], ref["v"])
    err = np.column_stack([got["x"], got["y"]]) - want
    bias = err.mean(axis=0)
    assert np.hypot(*bias) < 2e-3
    assert np.sqrt(np.mean(np.sum((err - bias) ** 2, axis=1))) < 1.2e-3
    assert summary["reprojection_rms_px"] < 1.5


def test_calibrate_recovers_the_rendered_intrinsics(tmp_path, capsys, gl):
    """Twelve 640x480 images of a 9x6 board: ``calibrate`` (OpenCV, five distortion
    coefficients fitted) recovers fx, fy within 0.5 % and cx, cy within 2 px of the truth
    (the corners are found to ~0.1 px; the distortion terms trade with the focal length and
    the centre, which is what a real calibration's spread is too)."""
    out_dir = tmp_path / "calib"
    code, _, err = run(capsys, "render", "--camera", "floor", "--width", "640", "--height",
                       "480", "--chessboard", "9x6", "--square", "0.025", "--poses", "12",
                       "--out-dir", out_dir)  # fmt: skip
    assert code == 0, err
    calib = tmp_path / "calib.json"
    images = sorted(out_dir.glob("board_*.png"))
    code, _, err = run(capsys, "calibrate", *images, "--board", "9x6", "--square", "0.025",
                       "--out", calib)  # fmt: skip
    assert code == 0, err
    truth = json.loads((out_dir / "camera_truth.json").read_text())
    got = json.loads(calib.read_text())
    assert set(truth) <= set(got) and got["image_size"] == truth["image_size"]
    kt, kg = np.array(truth["camera_matrix"]), np.array(got["camera_matrix"])
    np.testing.assert_allclose([kg[0, 0], kg[1, 1]], [kt[0, 0], kt[1, 1]], rtol=5e-3)
    np.testing.assert_allclose([kg[0, 2], kg[1, 2]], [kt[0, 2], kt[1, 2]], atol=2.0)
    assert got["images_used"] == 12 and got["rms_reprojection_px"] < 0.25


@pytest.mark.slow
def test_floor_clip_measured_like_the_truth(tmp_path, capsys, gl):
    """A minute of the floor camera (1801 sharp frames, 320x240, H.264 CRF 23, 2 grey levels
    of noise), tracked and measured: the precession per cycle within one stated standard error
    of the same measurement on the truth's rest-plane path at the same frame times (what the
    video adds: measured 0.07 deg against a stated 0.22 deg), and within three of the
    measurement on the true x, y (the issue's honesty test; the bounce's perspective, which a
    vertical camera cannot remove, is inside it: measured 0.16 deg). ~40 s of CPU."""
    import warnings

    from swingspring_mj.measure._tracked import measure_arrays

    def opts(meta):
        d = meta["rest_position_m"][2] - meta["camera"]["position_m"][2]
        return ["--scale", f"{d / meta['camera']['fy']:.10g}", "--view", "up", "--measure"]

    # sharp frames: an exposure costs 8 more (small) renders per frame
    meta, truth, got, summary = render_and_track(
        tmp_path, capsys, "floor", "60", opts, exposure="0"
    )
    assert summary["frames_found"] == truth["t"].size
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tracked = measure_arrays(got["t"], got["x"], got["y"])
        plane = in_plane(meta, truth["u"], truth["v"])
        seen = measure_arrays(truth["t"], -plane[:, 0], -plane[:, 1])
        true = measure_arrays(truth["t"], truth["x"], truth["y"])
    se = tracked.precession_per_cycle_stderr_deg
    print(
        f"precession per cycle: tracked {tracked.precession_per_cycle_deg:.4f} +- {se:.4f}, "
        f"truth in the rest plane {seen.precession_per_cycle_deg:.4f}, true x, y "
        f"{true.precession_per_cycle_deg:.4f} deg"
    )
    assert abs(tracked.precession_per_cycle_deg - seen.precession_per_cycle_deg) < se
    assert abs(tracked.precession_per_cycle_deg - true.precession_per_cycle_deg) < 3 * se
