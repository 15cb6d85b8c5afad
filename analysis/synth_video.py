"""Lab-camera videos of a swinging spring drawn with OpenCV: an independent test renderer.

``swingspring track`` must be checked on videos the project did not make with its own MuJoCo
scene: a different renderer, other bobs and backgrounds. This module draws them in 2-D with
OpenCV and numpy from a truth trajectory (the ``exact`` engine):

1. **Camera**: a pinhole (:class:`PinholeCamera`: intrinsics, distortion ``k1 k2 p1 p2 k3``,
   pose) projects the bob's centre with :func:`cv2.projectPoints`; :func:`floor_camera` looks
   straight up from below the bob (its image is mirrored: image down is world ``+y``),
   :func:`oblique_camera` looks down at the rest position from an elevation angle.
2. **Scene**: a textured background (blurred noise, tiles and a few stripes, seeded), the
   spring as a dark line from the pivot to the bob, and the bob as a shaded ball (diffuse and
   specular, anti-aliased edge) of radius ``f R / depth`` pixels centred on the projected
   centre.
3. **Exposure**: the ball is drawn at ``subframes`` times spread over the exposure (centred
   on the frame's time) and averaged: motion blur.
4. **Sensor and codec**: Gaussian noise of ``noise_dn`` grey levels per channel, then H.264
   (``libx264``, ``yuv420p``) through imageio-ffmpeg's bundled ffmpeg; the frame times may
   jitter (``jitter`` frame intervals, a phone's variable frame rate), written as the
   container's timestamps. Without imageio-ffmpeg OpenCV's ``mp4v`` writer is used (constant
   rate only), and :func:`encoder_name` says so. The codec is lossy, and at these rates
   (``crf 23`` of a still, noisy background: about 0.01-0.1 bit per pixel) it moves a small
   ball's decoded centre: the coding of each frame's detail, and H.264's prediction of most
   frames from their neighbours, of which part of the difference is not coded, so that part of
   the decoded ball is its neighbours' copy: a temporal smoothing that pulls the tracked
   centre toward the swing's centre, by about 0.3 % of the distance from it for a 7 px ball at
   20 fps (session 9's 65 deg audit, docs/film_your_spring.md; the raw frames, before the
   encoder, show 0.05 %: the exposure's blur). ``keyint=1`` codes every frame on its own
   (intra only, as MJPG does): no smoothing, the frames' own coding errors remain.

The truth written beside each clip is the projected centre ``(u, v)`` of every frame and the
world position at its time.
"""

from __future__ import annotations

import math
import subprocess
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicHermiteSpline

from swingspring_mj.core._trajectory import Trajectory
from swingspring_mj.video._calibration import undistort_points

__all__ = [
    "Ball",
    "PinholeCamera",
    "RenderedClip",
    "encoder_name",
    "floor_camera",
    "frame_times",
    "oblique_camera",
    "render_chessboard",
    "render_clip",
]


@dataclass(frozen=True)
class PinholeCamera:
    """A pinhole camera: ``width x height`` pixels, intrinsics, distortion and pose.

    ``rvec, tvec`` map world points (m; z up, the bob's rest position at the origin) into the
    camera frame (OpenCV's: x right, y down, z along the optical axis).
    """

    width: int
    height: int
    K: NDArray[np.float64]
    dist: NDArray[np.float64]
    rvec: NDArray[np.float64]
    tvec: NDArray[np.float64]

    def project(self, pts: NDArray) -> NDArray[np.float64]:
        """Pixel coordinates ``(n, 2)`` of world points ``(n, 3)``, m (distortion applied)."""
        uv, _ = cv2.projectPoints(
            np.asarray(pts, np.float64).reshape(-1, 1, 3), self.rvec, self.tvec, self.K, self.dist
        )
        return uv.reshape(-1, 2)

    def depth(self, pts: NDArray) -> NDArray[np.float64]:
        """Depth along the optical axis of world points ``(n, 3)``, m."""
        R, _ = cv2.Rodrigues(self.rvec)
        return (np.asarray(pts, np.float64).reshape(-1, 3) @ R.T + self.tvec.ravel())[:, 2]

    @property
    def centre(self) -> NDArray[np.float64]:
        """The camera's position in world coordinates, m."""
        R, _ = cv2.Rodrigues(self.rvec)
        return -R.T @ self.tvec.ravel()

    def calibration(self) -> dict:
        """The camera's intrinsics as a ``swingspring calibrate`` JSON object (truth, not fit)."""
        return {
            "format": "swingspring-camera-calibration",
            "version": 1,
            "image_size": [self.width, self.height],
            "camera_matrix": self.K.tolist(),
            "dist_coeffs": [float(v) for v in self.dist.ravel()[:5]],
            "rms_reprojection_px": 0.0,
            "images_used": 0,
            "board": [0, 0],
            "square_m": 0.0,
        }


def _look_at(eye: NDArray, target: NDArray, up: NDArray) -> tuple[NDArray, NDArray]:
    f = target - eye
    f = f / np.linalg.norm(f)
    r = np.cross(f, up)
    r = r / np.linalg.norm(r)
    d = np.cross(f, r)
    R = np.vstack([r, d, f])  # rows: image right, image down, optical axis
    rvec, _ = cv2.Rodrigues(R)
    return rvec.ravel(), -R @ eye


def _intrinsics(width: int, height: int, hfov_deg: float) -> NDArray:
    f = 0.5 * width / math.tan(math.radians(hfov_deg) / 2.0)
    return np.array([[f, 0.0, (width - 1) / 2.0], [0.0, f, (height - 1) / 2.0], [0.0, 0.0, 1.0]])


def floor_camera(
    width: int = 960,
    height: int = 720,
    *,
    distance: float = 0.9,
    hfov_deg: float = 40.0,
    tilt_deg: float = 0.5,
    dist: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0),
) -> PinholeCamera:
    """A camera on the floor ``distance`` m below the bob's rest position, looking up.

    Image right is world ``+x`` and image down world ``+y`` (a mirror image of the view from
    above); ``tilt_deg`` tips the optical axis about x (a camera never stands quite level).
    """
    eye = np.array([0.004, -0.003, -distance])
    tilt = math.radians(tilt_deg)
    target = eye + np.array([0.0, math.sin(tilt), math.cos(tilt)])
    rvec, tvec = _look_at(eye, target, np.array([0.0, -1.0, 0.0]))
    return PinholeCamera(
        width, height, _intrinsics(width, height, hfov_deg), np.array(dist, float), rvec, tvec
    )


def oblique_camera(
    width: int = 960,
    height: int = 720,
    *,
    elevation_deg: float = 50.0,
    distance: float = 0.9,
    azimuth_deg: float = -90.0,
    hfov_deg: float = 40.0,
    dist: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0),
) -> PinholeCamera:
    """A camera ``distance`` m from the rest position, ``elevation_deg`` above its horizontal
    plane, in the horizontal direction ``azimuth_deg`` from ``+x`` (default ``-y``), aimed at it."""
    el, az = math.radians(elevation_deg), math.radians(azimuth_deg)
    eye = distance * np.array(
        [math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)]
    )
    rvec, tvec = _look_at(eye, np.zeros(3), np.array([0.0, 0.0, 1.0]))
    return PinholeCamera(
        width, height, _intrinsics(width, height, hfov_deg), np.array(dist, float), rvec, tvec
    )


@dataclass(frozen=True)
class Ball:
    """The bob as drawn: radius (m), colour (BGR, 0-255) and the light's image direction."""

    radius: float = 0.012
    colour: tuple[int, int, int] = (40, 90, 230)  # BGR: an orange-red ball
    light: tuple[float, float, float] = (-0.4, -0.5, 0.77)


def _texture(width: int, height: int, seed: int, tone: tuple[int, int, int]) -> NDArray[np.uint8]:
    """A lab background: blurred noise at two scales, tiles and a few pale stripes."""
    rng = np.random.default_rng(seed)
    img = np.empty((height, width, 3), np.float32)
    coarse = cv2.resize(
        rng.random((height // 40 + 2, width // 40 + 2)).astype(np.float32),
        (width, height),
        interpolation=cv2.INTER_CUBIC,
    )
    fine = cv2.GaussianBlur(rng.random((height, width)).astype(np.float32), (0, 0), 1.5)
    for c in range(3):
        img[:, :, c] = tone[c] * (0.75 + 0.35 * coarse) + 40.0 * (fine - 0.5)
    step = max(24, width // 12)
    img[::step, :, :] *= 0.8  # tile joints
    img[:, ::step, :] *= 0.8
    for _ in range(3):
        x0 = int(rng.integers(0, width))
        cv2.line(
            img,
            (x0, 0),
            (x0 + int(rng.integers(-width // 3, width // 3)), height - 1),
            (200.0, 205.0, 210.0),
            int(rng.integers(2, 6)),
        )
    return np.clip(img, 0, 255).astype(np.uint8)


def frame_times(duration: float, fps: float, jitter: float = 0.0) -> NDArray[np.float64]:
    """Frame times, s: ``(k + jitter sin(1.7 k)) / fps`` for ``k = 0, 1, ...`` (a phone's uneven
    frame times; strictly increasing for ``jitter < 0.5``). ffmpeg evaluates the same formula
    to write them as the container's timestamps."""
    k = np.arange(round(duration * fps), dtype=float)
    return (k + jitter * np.sin(1.7 * k)) / fps


def encoder_name() -> str:
    """``"libx264"`` when imageio-ffmpeg (the ``video`` extra) is installed, else ``"mp4v"``
    (OpenCV's MPEG-4 part 2 writer: constant frame rate only)."""
    try:
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return "mp4v"
    return "libx264"


class _Writer:
    """Frames into a video file: H.264 with timestamps ``(N + jitter sin(1.7 N)) / fps`` (a
    90 kHz time base) through the bundled ffmpeg, else OpenCV's ``mp4v`` at a constant rate."""

    def __init__(
        self,
        path: Path,
        width: int,
        height: int,
        fps: float,
        jitter: float,
        crf: int,
        keyint: int | None = None,
    ) -> None:
        self.encoder = encoder_name()
        if self.encoder == "mp4v" or path.suffix.lower() == ".avi":
            if jitter:
                raise ValueError("uneven frame times need H.264 through imageio-ffmpeg")
            if keyint is not None and path.suffix.lower() != ".avi":
                raise ValueError(
                    f"keyint = {keyint!r} needs H.264 through imageio-ffmpeg (or an .avi: MJPG "
                    "codes every frame on its own)"
                )
            self.encoder = "mp4v" if path.suffix.lower() != ".avi" else "MJPG"
            fourcc = cv2.VideoWriter_fourcc(*self.encoder)
            self._cv = cv2.VideoWriter(str(path), fourcc, fps, (width, height))
            self._proc = None
            return
        import imageio_ffmpeg

        pts = f"(N+{jitter!r}*sin(1.7*N))/({fps!r}*TB)"
        cmd = [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-loglevel",
            "error",
            "-y",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "bgr24",
            "-s",
            f"{width}x{height}",
            "-r",
            f"{fps!r}",
            "-i",
            "-",
            "-vf",
            f"settb=1/90000,setpts='{pts}'",
            "-fps_mode",
            "passthrough",
            "-enc_time_base",
            "1/90000",
            "-c:v",
            "libx264",
            "-preset",
            "veryfast",
            *(["-g", str(keyint)] if keyint is not None else []),
            "-crf",
            str(crf),
            "-pix_fmt",
            "yuv420p",
            "-threads",
            "1",
            "-video_track_timescale",
            "90000",
            str(path),
        ]
        self._proc = subprocess.Popen(cmd, stdin=subprocess.PIPE)

    def write(self, frame: NDArray[np.uint8]) -> None:
        if self._proc is None:
            self._cv.write(frame)
        else:
            self._proc.stdin.write(np.ascontiguousarray(frame).tobytes())

    def close(self) -> None:
        if self._proc is None:
            self._cv.release()
            return
        self._proc.stdin.close()
        if self._proc.wait() != 0:
            raise RuntimeError("ffmpeg failed to encode the clip")


@dataclass
class RenderedClip:
    """A rendered clip and its truth, one row per frame."""

    path: Path
    t: NDArray[np.float64]  # frame times, s (the container's timestamps)
    uv: NDArray[np.float64]  # projected bob centre, px (distorted image)
    world: NDArray[np.float64]  # bob position, m (z up from the rest position)
    radius_px: NDArray[np.float64]
    camera: PinholeCamera
    encoder: str
    visible: NDArray[np.bool_]


_NOISE_BANK = 12


def _ball_patch(
    bg: NDArray[np.uint8], centres: NDArray, radii: NDArray, ball: Ball
) -> tuple[NDArray[np.float32], int, int]:
    """The background patch with the ball drawn at each sub-frame centre, averaged."""
    h, w = bg.shape[:2]
    margin = float(np.max(radii)) + 3.0
    x0 = max(int(np.floor(np.min(centres[:, 0]) - margin)), 0)
    y0 = max(int(np.floor(np.min(centres[:, 1]) - margin)), 0)
    x1 = min(int(np.ceil(np.max(centres[:, 0]) + margin)) + 1, w)
    y1 = min(int(np.ceil(np.max(centres[:, 1]) + margin)) + 1, h)
    base = bg[y0:y1, x0:x1].astype(np.float32)
    if base.size == 0:
        return base, x0, y0
    yy, xx = np.mgrid[y0:y1, x0:x1].astype(np.float32)
    col = np.array(ball.colour, np.float32)
    light = np.array(ball.light, np.float32)
    light /= np.linalg.norm(light)
    acc = np.zeros_like(base)
    for (cu, cv_), r in zip(centres, radii, strict=True):
        dx, dy = (xx - cu) / r, (yy - cv_) / r
        d2 = dx * dx + dy * dy
        cover = np.clip((1.0 - np.sqrt(d2)) * r + 0.5, 0.0, 1.0)[..., None]
        nz = np.sqrt(np.clip(1.0 - d2, 0.0, 1.0))
        lam = np.clip(dx * light[0] + dy * light[1] + nz * light[2], 0.0, 1.0)
        spec = lam**40
        shade = (0.45 + 0.55 * lam)[..., None] * col + 140.0 * spec[..., None]
        acc += base * (1.0 - cover) + np.clip(shade, 0, 255) * cover
    return acc / len(centres), x0, y0


def render_clip(
    traj: Trajectory,
    camera: PinholeCamera,
    path: str | Path,
    *,
    duration: float,
    fps: float = 30.0,
    start: float = 0.0,
    ball: Ball | None = None,
    exposure: float = 0.5,
    subframes: int = 5,
    noise_dn: float = 3.0,
    jitter: float = 0.0,
    crf: int = 23,
    keyint: int | None = None,
    seed: int = 1,
    background: tuple[int, int, int] = (150, 140, 120),
    plane_marks: NDArray | None = None,
    hide: NDArray | None = None,
) -> RenderedClip:
    """Draw ``traj`` as seen by ``camera`` into ``path`` (module docstring); returns the truth.

    Parameters
    ----------
    traj : Trajectory
        The truth (paper coordinates: m, z up from the rest position; pivot at ``z = l``).
    camera : PinholeCamera
    path : str or Path
        ``.mp4`` (H.264, or mp4v without imageio-ffmpeg), ``.avi`` (MJPG).
    duration, fps, start : float
        Clip length (s), frame rate (1/s) and the truth time of its first frame (s).
    exposure : float
        Exposure time in frame intervals (motion blur), centred on each frame's time.
    subframes : int
        Ball positions averaged per frame.
    noise_dn : float
        Sensor noise, grey levels (of 255) per channel.
    jitter : float
        Frame-time wobble in frame intervals (:func:`frame_times`).
    crf : int
        H.264 quality (lower is better).
    keyint : int, optional
        H.264's largest distance between key frames, frames (default: libx264's, 250); ``1``
        codes every frame on its own: no prediction from the neighbours, whose copy of the
        ball otherwise smooths its decoded motion (module docstring).
    plane_marks : ndarray (n, 3), optional
        World points drawn as small white crosses (a grid laid in the bob's rest plane).
    hide : ndarray of bool (frames,), optional
        Frames in which the ball is not drawn (it left the picture, a hand in front of it).
    """
    ball = ball or Ball()
    path = Path(path)
    times = frame_times(duration, fps, jitter)
    rng = np.random.default_rng(seed)
    bg = _texture(camera.width, camera.height, seed, background)
    if plane_marks is not None:
        for u, v in camera.project(plane_marks):
            cv2.drawMarker(bg, (round(u), round(v)), (235, 235, 235), cv2.MARKER_CROSS, 9, 1)
    spline = CubicHermiteSpline(traj.t, traj.pos, traj.vel)
    pivot = np.array([[0.0, 0.0, traj.params.l]])
    pivot_uv = camera.project(pivot)[0]
    offsets = (np.arange(subframes) + 0.5) / subframes - 0.5
    hide = np.zeros(times.size, bool) if hide is None else np.asarray(hide, bool)
    # sensor noise: a bank of Gaussian fields, one drawn at random per frame, added with
    # saturation as its positive and negative parts (uint8 arithmetic keeps 960x720 cheap)
    bank = []
    for _ in range(_NOISE_BANK):
        n = rng.normal(0.0, noise_dn, bg.shape)
        bank.append((np.clip(n, 0, 255).astype(np.uint8), np.clip(-n, 0, 255).astype(np.uint8)))
    if keyint is not None and (isinstance(keyint, bool) or int(keyint) != keyint or keyint < 1):
        raise ValueError(f"keyint = {keyint!r}: give a whole number of frames >= 1 (1: intra only)")
    writer = _Writer(path, camera.width, camera.height, fps, jitter, crf, keyint)
    uv_all, world_all, rad_all = [], [], []
    try:
        for i, t in enumerate(times):
            sub_t = start + t + offsets * exposure / fps
            pos = spline(sub_t)
            mid = spline(start + t)[None, :]
            uv_all.append(camera.project(mid)[0])
            world_all.append(mid[0])
            rad_all.append(float(camera.K[0, 0] * ball.radius / camera.depth(mid)[0]))
            frame = bg.copy()
            if not hide[i]:
                centres = camera.project(pos)
                radii = camera.K[0, 0] * ball.radius / camera.depth(pos)
                a, b = pivot_uv, uv_all[-1]
                cv2.line(
                    frame,
                    (int(a[0] * 16), int(a[1] * 16)),
                    (int(b[0] * 16), int(b[1] * 16)),
                    (45, 45, 50),
                    2,
                    cv2.LINE_AA,
                    4,
                )
                patch, x0, y0 = _ball_patch(frame, centres, radii, ball)
                frame[y0 : y0 + patch.shape[0], x0 : x0 + patch.shape[1]] = np.clip(
                    patch + 0.5, 0, 255
                ).astype(np.uint8)
            pos_n, neg_n = bank[int(rng.integers(_NOISE_BANK))]
            frame = cv2.subtract(cv2.add(frame, pos_n), neg_n)
            writer.write(frame)
    except BaseException:
        writer.close()
        path.unlink(missing_ok=True)
        raise
    writer.close()
    return RenderedClip(
        path=path,
        t=times,
        uv=np.array(uv_all),
        world=np.array(world_all),
        radius_px=np.array(rad_all),
        camera=camera,
        encoder=writer.encoder,
        visible=~hide,
    )


def render_chessboard(
    camera: PinholeCamera,
    board: tuple[int, int],
    square_m: float,
    rvec: NDArray,
    tvec: NDArray,
    *,
    noise_dn: float = 2.0,
    supersample: int = 2,
    seed: int = 0,
) -> NDArray[np.uint8]:
    """A grey image of a chessboard (``board`` inner corners, squares of ``square_m`` m, a white
    margin of one square) at the pose ``rvec, tvec`` (board frame -> camera frame), seen by
    ``camera`` with its distortion: every (supersampled) pixel is undistorted into a ray and
    intersected with the board's plane."""
    w, h = camera.width, camera.height
    s = supersample
    grid = (np.stack(np.meshgrid(np.arange(w * s), np.arange(h * s)), -1) + 0.5) / s - 0.5
    rays = undistort_points(grid.reshape(-1, 2), camera.K, camera.dist, None)
    d = np.column_stack([rays, np.ones(len(rays))])
    R, _ = cv2.Rodrigues(np.asarray(rvec, float))
    t = np.asarray(tvec, float).ravel()
    n = R[:, 2]  # the board's normal in the camera frame
    lam = (n @ t) / (d @ n)
    p = lam[:, None] * d - t  # camera frame, relative to the board's origin
    q = p @ R  # board frame
    cols, rows = board
    i = np.floor(q[:, 0] / square_m) + 1  # the board's first corner is one square in
    j = np.floor(q[:, 1] / square_m) + 1
    inside = (i >= 0) & (i <= cols) & (j >= 0) & (j <= rows) & (lam > 0)
    margin = (i >= -1) & (i <= cols + 1) & (j >= -1) & (j <= rows + 1) & (lam > 0)
    val = np.full(len(q), 90.0)  # the room behind the board
    val[margin] = 235.0
    val[inside & ((i + j) % 2 == 0)] = 25.0
    img = val.reshape(h * s, w * s)
    img = cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA)
    rng = np.random.default_rng(seed)
    img = img + rng.normal(0.0, noise_dn, img.shape)
    return np.clip(img, 0, 255).astype(np.uint8)
