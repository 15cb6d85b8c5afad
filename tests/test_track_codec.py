"""The tracked centre against the projected truth on a small bob coded without H.264's
prediction between frames (session 9's 65 deg audit: docs/film_your_spring.md)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.interpolate import CubicHermiteSpline

cv2 = pytest.importorskip("cv2")
pytest.importorskip("imageio_ffmpeg")  # H.264 with its key-frame interval

from swingspring_mj.analysis import synth_video as sv  # noqa: E402
from swingspring_mj.video._mapping import pixel_map  # noqa: E402
from swingspring_mj.video._reader import VideoReader  # noqa: E402
from swingspring_mj.video._track import track_video  # noqa: E402

FPS = 20.0
DURATION = 40.0  # 800 frames: the loop turns 390 deg, over ever new pixels
F_SWING = 0.7  # Hz: the audit's spring (l = 0.5 m)
SUBFRAMES, EXPOSURE = 5, 0.5  # render_clip's defaults
SCALE_TOL = 1.5e-3  # half the audit's 0.3 %: a tracker at fault would show


def _orbit() -> SimpleNamespace:
    """An elliptic swing in the rest plane turning by 14 deg a cycle (the audit's spring),
    with a bounce at twice its frequency (m, s): it crosses the image's pixel grid and
    background at ever new places, as a real spring does (a fixed loop would repeat one
    fixed pattern of the codec's errors)."""
    t = np.arange(0.0, DURATION + 1.0, 0.005)
    w = 2.0 * math.pi * F_SWING
    turn = math.radians(14.0) * F_SWING  # rad/s
    a, b, c = 0.07, 0.045, 0.01
    p = np.column_stack([a * np.cos(w * t), b * np.sin(w * t)])
    dp = np.column_stack([-a * w * np.sin(w * t), b * w * np.cos(w * t)])
    cs, sn = np.cos(turn * t), np.sin(turn * t)
    x, y = cs * p[:, 0] - sn * p[:, 1], sn * p[:, 0] + cs * p[:, 1]
    vx = cs * dp[:, 0] - sn * dp[:, 1] - turn * y
    vy = sn * dp[:, 0] + cs * dp[:, 1] + turn * x
    z, vz = c * np.cos(2 * w * t), -2 * c * w * np.sin(2 * w * t)
    return SimpleNamespace(
        t=t,
        pos=np.column_stack([x, y, z]),
        vel=np.column_stack([vx, vy, vz]),
        params=SimpleNamespace(l=0.5),
    )


def _scale_error(tmp_path, keyint: int | None) -> tuple[float, float, float]:
    """The tracked centre's radial scale error about the swing's image centre (1: a shrink
    of 1 % is -0.01), its standard error and the residual RMS (px)."""
    cam = sv.oblique_camera(
        480, 360, elevation_deg=65.0, distance=1.0, azimuth_deg=30.0, hfov_deg=45.0
    )
    clip = sv.render_clip(
        _orbit(),
        cam,
        tmp_path / f"clip{keyint}.mp4",
        duration=DURATION,
        fps=FPS,
        jitter=0.1,
        ball=sv.Ball(radius=0.012, colour=(200, 60, 200)),  # 7 px, the audit's purple ball
        keyint=keyint,
        subframes=SUBFRAMES,
        exposure=EXPOSURE,
    )
    tr = track_video(
        VideoReader(clip.path), pixel_map(width=480, height=360, scale=1e-3, view="down")
    )
    assert tr.frames_found >= 0.98 * clip.t.size
    # the truth: the centre of the ball's footprint over the exposure (the mean of the drawn
    # sub-frame centres), not the mid-exposure projection: the blur's own shrink (a sinc
    # factor, -0.2 % of the bounce here) is the exposure's, the same in any camera
    orbit = _orbit()
    spline = CubicHermiteSpline(orbit.t, orbit.pos, orbit.vel)
    offsets = ((np.arange(SUBFRAMES) + 0.5) / SUBFRAMES - 0.5) * EXPOSURE / FPS
    t = clip.t[tr.frame_index]
    truth = np.mean([cam.project(spline(t + o)) for o in offsets], axis=0)
    d = np.column_stack([tr.u, tr.v]) - truth
    rel = truth - truth.mean(axis=0)
    # d = s rel + (du, dv): one scale for both axes, a constant offset each (shading, chroma)
    A = np.zeros((2 * len(d), 3))
    A[0::2, 0], A[1::2, 0] = rel[:, 0], rel[:, 1]
    A[0::2, 1] = A[1::2, 2] = 1.0
    coef, *_ = np.linalg.lstsq(A, d.ravel(), rcond=None)
    res = d.ravel() - A @ coef
    se = res.std() / math.sqrt(float(np.sum(rel**2)))
    return float(coef[0]), float(se), float(res.std())


def test_tracked_centre_has_no_scale_error_on_an_intra_only_clip(tmp_path):
    s, se, rms = _scale_error(tmp_path, keyint=1)
    print(f"intra only: scale error {s:+.5f} +- {se:.5f}, residual {rms:.3f} px")
    # measured -0.05 %, -0.01 %, -0.09 % (+- 0.03 %) with the seeds 1, 2, 3 of the background
    # and noise (the raw frames before the encoder: 0.00 % +- 0.01 %); the codec's errors are
    # a pattern of where the ball falls on the pixel grid and background, so the statistical
    # error understates them. The inter-coded clip (the default) is not tested: its shrink,
    # -0.2 % to -0.6 % on the audit's 140 s clip, is -0.22 %, 0.00 % and -0.10 % here
    assert abs(s) < SCALE_TOL, (s, se)


@pytest.mark.parametrize("keyint", [0, 2.5, True])
def test_keyint_refused(tmp_path, keyint):
    cam = sv.oblique_camera(64, 48)
    with pytest.raises(ValueError, match=f"keyint = {keyint!r}: give a whole number"):
        sv.render_clip(_orbit(), cam, tmp_path / "x.mp4", duration=0.2, keyint=keyint)
    assert not (tmp_path / "x.mp4").exists()
