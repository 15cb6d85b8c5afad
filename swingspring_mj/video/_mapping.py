"""Pixels to metres in the horizontal plane through the bob's rest position.

Three maps, chosen by the options of ``swingspring track``:

- **plane points** (``--plane-points FILE``, CSV ``u,v,x,y``: four or more image points, px,
  and their world coordinates in that plane, m, seen from above with ``x, y`` right-handed):
  a homography fitted by least squares over all points (``cv2.findHomography``, method 0).
  Its reprojection error (the world points mapped back into the image against the clicked
  ones, RMS and largest, px) is reported; above ``max_reprojection_px`` the map is refused.
  Fewer than four points, or points on one line, are refused: they fix no homography.
- **scale** (``--scale M_PER_PX --view up|down``): a camera whose optical axis is vertical;
  ``x = s (u - c_u)``, and ``y = -s (v - c_v)`` looking down, ``y = +s (v - c_v)`` looking up:
  a camera below the bob sees it from underneath, a mirror image, and flipping ``y`` restores
  the sense seen from above (the tool says so).
- **image** (none of them): ``x = u``, ``y = h - 1 - v`` in pixels (x right, y up), with a
  warning that lengths, angles and the sense are the image's.

With a camera calibration (``--camera CALIB.json``) every pixel point - the plane points and
the bob - is undistorted first (``cv2.undistortPointsIter``), so the homography is exact for a
pinhole and straight lines stay straight. The inverse map (world to distorted pixels) draws
the overlay.

**The camera's centre.** A tracked position is where the ray from the camera through the bob
meets the rest plane, so ``swingspring fit`` needs the camera's centre to model what was seen
(docs/fit.md). With a calibration it follows from the map (``PixelMap.camera_centre_m``: ``x, y``
in the plane's coordinates, ``z`` up from it, m; a floor camera has ``z < 0``):

- plane points: the camera's pose from the points and the intrinsics (:func:`camera_centre`:
  ``cv2.solvePnP``, the planar IPPE solution refined by Levenberg-Marquardt on the distorted
  pixels), ``C = -R^T t``; ``z`` is up because the points' ``x, y`` are right-handed seen from
  above, so ``x cross y`` is up;
- ``--scale``: the camera lies on the optical axis through the principal point (the plane's
  origin), ``D = f s`` from the plane (``f`` the mean of ``fx, fy``, px): ``(0, 0, -D)``
  looking up, ``(0, 0, +D)`` looking down.

Without a calibration the focal length is unknown and so is the centre: none is given (no
guess).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._io import read_input_bytes
from swingspring_mj.video._calibration import CameraCalibration

__all__ = [
    "DEFAULT_MAX_REPROJECTION_PX",
    "PixelMap",
    "camera_centre",
    "pixel_map",
    "read_plane_points",
]

#: Largest RMS reprojection error (px) of the plane points accepted by default.
DEFAULT_MAX_REPROJECTION_PX = 2.0
#: The ``--scale`` accepted, m/px: 0.1 um (a microscope) to 1 m (a 1920 px view 2 km wide).
SCALE_RANGE_M_PER_PX = (1e-7, 1.0)
#: Points whose spread across their best line is below this fraction of their spread along it
#: count as collinear.
COLLINEAR_RATIO = 0.02


@dataclass
class PixelMap:
    """A pixel -> plane map (module docstring).

    ``kind`` is ``"homography"``, ``"scale"`` or ``"image"``; ``units`` ``"m"`` or ``"px"``;
    ``notes`` the lines the tool prints about it (mirror, image coordinates, 4 points);
    ``camera_centre_m`` the camera's centre ``(x, y, z)`` in the plane's frame (m, ``z`` up)
    where the calibration fixes it (module docstring), else None, and
    ``camera_centre_source`` how it was found.
    """

    kind: str
    units: str
    H: NDArray[np.float64] = field(default_factory=lambda: np.eye(3))
    camera: CameraCalibration | None = None
    reprojection_rms_px: float | None = None
    reprojection_max_px: float | None = None
    notes: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    view: str | None = None
    scale_m_per_px: float | None = None
    camera_centre_m: tuple[float, float, float] | None = None
    camera_centre_source: str | None = None

    def _undistort(self, uv: NDArray) -> NDArray:
        uv = np.asarray(uv, float).reshape(-1, 2)
        return uv if self.camera is None else self.camera.undistort(uv)

    def to_world(self, uv: NDArray) -> NDArray[np.float64]:
        """Plane coordinates ``(n, 2)`` (m, or px for ``image``) of pixel points ``(n, 2)``."""
        p = self._undistort(uv)
        q = np.column_stack([p, np.ones(len(p))]) @ self.H.T
        return q[:, :2] / q[:, 2:3]

    def to_image(self, xy: NDArray) -> NDArray[np.float64]:
        """Pixel points (distorted image) of plane points ``(n, 2)``."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        q = np.column_stack([xy, np.ones(len(xy))]) @ np.linalg.inv(self.H).T
        p = q[:, :2] / q[:, 2:3]
        return p if self.camera is None else self.camera.distort(p)

    def local_scale(self, uv: NDArray) -> float:
        """Metres (or px) per pixel near ``uv`` (2,): the map's mean stretch there."""
        uv = np.asarray(uv, float).reshape(1, 2)
        d = np.array([[0.5, 0.0], [-0.5, 0.0], [0.0, 0.5], [0.0, -0.5]])
        w = self.to_world(uv + d)
        return float(0.5 * (np.linalg.norm(w[0] - w[1]) + np.linalg.norm(w[2] - w[3])))

    def summary(self) -> dict:
        """The map's part of the ``--json`` summary."""
        return {
            "kind": self.kind,
            "units": self.units,
            "view": self.view,
            "scale_m_per_px": self.scale_m_per_px,
            "undistorted": self.camera is not None,
            "reprojection_rms_px": self.reprojection_rms_px,
            "reprojection_max_px": self.reprojection_max_px,
            "homography": self.H.tolist(),
        }


def read_plane_points(path: str | os.PathLike) -> NDArray[np.float64]:
    """The ``u,v,x,y`` rows of a plane-points CSV (a header line and ``#`` comments allowed)."""
    path = Path(path)
    text = read_input_bytes(path, "plane-points file", 1 << 20).decode("utf-8", "replace")
    rows: list[list[float]] = []
    first = True
    for n, line in enumerate(text.splitlines(), 1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        parts = [p.strip() for p in s.replace(";", ",").replace("\t", ",").split(",")]
        try:
            vals = [float(p) for p in parts]
        except ValueError:
            if first:  # the header line
                first = False
                continue
            raise InputError(
                f"{str(path)!r} line {n}: {s!r} is not four numbers u,v,x,y (px, px, m, m)",
                parameter="plane_points",
            ) from None
        first = False
        if len(vals) != 4 or not all(math.isfinite(v) for v in vals):
            raise InputError(
                f"{str(path)!r} line {n}: {s!r} is not four finite numbers u,v,x,y",
                parameter="plane_points",
            )
        rows.append(vals)
    return np.array(rows, float).reshape(-1, 4)


def _collinear(p: NDArray) -> bool:
    c = p - p.mean(axis=0)
    sv = np.linalg.svd(c, compute_uv=False)
    return bool(sv[0] == 0 or sv[1] < COLLINEAR_RATIO * sv[0])


def camera_centre(points: NDArray, camera: CameraCalibration) -> NDArray[np.float64]:
    """The centre of the calibrated camera that saw the plane points, in their frame, m.

    Parameters
    ----------
    points : ndarray, shape (n, 4)
        ``u, v`` (px, in the distorted image as clicked) and ``x, y`` (m, in the rest plane,
        right-handed seen from above) of ``n >= 4`` points spanning the plane.
    camera : CameraCalibration
        The camera's intrinsics and distortion.

    Returns
    -------
    ndarray, shape (3,)
        ``(x, y, z)``, m: ``x, y`` in the points' frame, ``z`` up from their plane (the object
        frame's ``z = x cross y``), negative for a camera below it.

    Notes
    -----
    ``cv2.solvePnP`` with ``SOLVEPNP_IPPE`` (the planar pose, the better of its two solutions)
    refined by ``cv2.solvePnPRefineLM`` on the reprojection error in the distorted image (the
    pose with the fewest parameters, 6, that explains the points; the homography's 8 also fit
    the clicking noise). Both solutions put the plane in front of the camera.
    """
    import cv2

    obj = np.column_stack([points[:, 2:4], np.zeros(len(points))]).reshape(-1, 1, 3)
    img = np.ascontiguousarray(points[:, :2], np.float64).reshape(-1, 1, 2)
    K, dist = camera.camera_matrix.astype(np.float64), camera.dist_coeffs.astype(np.float64)
    ok, rvec, tvec = cv2.solvePnP(obj, img, K, dist, flags=cv2.SOLVEPNP_IPPE)
    if not ok:
        raise InputError(
            "the plane points and the calibration fix no camera pose: check the points and that "
            "--camera is this camera's calibration",
            parameter="plane_points",
        )
    rvec, tvec = cv2.solvePnPRefineLM(obj, img, K, dist, rvec, tvec)
    R, _ = cv2.Rodrigues(rvec)
    return -R.T @ tvec.reshape(3)


def _homography(
    points: NDArray, camera: CameraCalibration | None, max_rms: float, source: str
) -> PixelMap:
    import cv2

    n = len(points)
    if n < 4:
        raise InputError(
            f"{source}: {n} plane point(s); a homography needs at least four (u,v,x,y rows), "
            "better nine spread over the swing's area",
            parameter="plane_points",
        )
    uv, xy = points[:, :2], points[:, 2:]
    for what, p in (("world (x, y)", xy), ("image (u, v)", uv)):
        if _collinear(p):
            raise InputError(
                f"{source}: the {n} plane points lie on one line in {what}; they must span the "
                "plane (e.g. the corners and middle of a square around the rest position)",
                parameter="plane_points",
            )
        if n == 4:
            for skip in range(4):
                if _collinear(np.delete(p, skip, axis=0)):
                    raise InputError(
                        f"{source}: three of the four plane points lie on one line in {what}; "
                        "no homography is fixed by them: use four corners of a square (or more "
                        "points)",
                        parameter="plane_points",
                    )
    und = uv if camera is None else camera.undistort(uv)
    H, _ = cv2.findHomography(und, xy, 0)
    if H is None or not np.all(np.isfinite(H)):
        raise InputError(f"{source}: the plane points fix no homography", parameter="plane_points")
    back = np.column_stack([xy, np.ones(n)]) @ np.linalg.inv(H).T
    back = back[:, :2] / back[:, 2:3]
    if camera is not None:
        back = camera.distort(back)
    err = np.linalg.norm(back - uv, axis=1)
    rms, worst = float(np.sqrt(np.mean(err**2))), float(err.max())
    pm = PixelMap("homography", "m", H=H, camera=camera)
    pm.reprojection_rms_px, pm.reprojection_max_px = rms, worst
    if rms > max_rms:
        i = int(np.argmax(err))
        raise InputError(
            f"{source}: the homography's reprojection error is {rms:.3g} px RMS (largest "
            f"{worst:.3g} px, at point {i + 1}: u,v = {uv[i, 0]:g},{uv[i, 1]:g}), above "
            f"{max_rms:g} px: check that point's coordinates, that all points lie in the bob's "
            "rest plane, and give --camera for a distorting lens",
            parameter="plane_points",
        )
    pm.notes.append(
        f"homography from {n} plane points: reprojection error {rms:.3g} px RMS, largest "
        f"{worst:.3g} px" + (" (points undistorted with --camera)" if camera else "")
    )
    if camera is not None:
        pm.camera_centre_m = tuple(float(v) for v in camera_centre(points, camera))
        pm.camera_centre_source = "the plane points' pose with the calibration"
    if n == 4:
        pm.warnings.append(
            "four plane points fix the homography exactly, so its reprojection error (0) checks "
            "nothing: a misplaced point goes unnoticed; give more points"
        )
    return pm


def pixel_map(
    *,
    width: int,
    height: int,
    plane_points: NDArray | None = None,
    plane_source: str = "plane points",
    camera: CameraCalibration | None = None,
    scale: float | None = None,
    view: str | None = None,
    max_reprojection_px: float = DEFAULT_MAX_REPROJECTION_PX,
) -> PixelMap:
    """The pixel map of the options (module docstring); raises :class:`InputError`."""
    if camera is not None and tuple(camera.image_size) != (width, height):
        raise InputError(
            f"the camera calibration is for {camera.image_size[0]}x{camera.image_size[1]} px "
            f"images but the video is {width}x{height} px: calibrate at the video's resolution",
            parameter="camera",
        )
    if plane_points is not None and scale is not None:
        raise InputError(
            "give either --plane-points (any camera) or --scale with --view (a vertical "
            "camera axis), not both",
            parameter="scale",
        )
    if plane_points is not None:
        if view is not None:
            raise InputError(
                "--view goes with --scale; plane points carry the orientation themselves",
                parameter="view",
            )
        return _homography(
            np.asarray(plane_points, float), camera, max_reprojection_px, plane_source
        )
    if scale is not None:
        if not (math.isfinite(scale) and scale > 0):
            raise InputError(
                f"scale = {scale!r} m/px: give the size of one pixel in the bob's rest plane, "
                "m (> 0)",
                parameter="scale",
            )
        lo, hi = SCALE_RANGE_M_PER_PX
        if not lo <= scale <= hi:
            # a typo or a unit slip (px/m, mm): the tracked path would be nm or km across
            raise InputError(
                f"scale = {scale!r} m/px makes the {width} px wide view {scale * width:.3g} m "
                f"across: give the size of one pixel in the bob's rest plane in m, {lo:g} to "
                f"{hi:g} (a 1 m wide view of 1920 px: 0.00052)",
                parameter="scale",
            )
        if view not in ("up", "down"):
            raise InputError(
                "--scale needs --view up (a camera below the bob, looking up) or --view down "
                "(above it, looking down)",
                parameter="view",
            )
        if camera is not None:
            cu, cv_ = camera.camera_matrix[0, 2], camera.camera_matrix[1, 2]
        else:
            cu, cv_ = (width - 1) / 2.0, (height - 1) / 2.0
        sy = -scale if view == "down" else scale
        H = np.array([[scale, 0.0, -scale * cu], [0.0, sy, -sy * cv_], [0.0, 0.0, 1.0]])
        pm = PixelMap("scale", "m", H=H, camera=camera, view=view, scale_m_per_px=scale)
        if camera is not None:
            # a vertical optical axis through the principal point, which maps to the origin
            f = 0.5 * float(camera.camera_matrix[0, 0] + camera.camera_matrix[1, 1])
            depth = f * scale
            pm.camera_centre_m = (0.0, 0.0, -depth if view == "up" else depth)
            pm.camera_centre_source = f"--scale with the calibration's focal length {f:.6g} px"
        if view == "up":
            pm.notes.append(
                "--view up: a camera below the bob sees it mirrored; y is taken as +v (image "
                "down) so that x, y and the sense of the precession are those seen from above"
            )
        else:
            pm.notes.append("--view down: x is image right, y image up, as seen from above")
        return pm
    if view is not None:
        raise InputError("--view goes with --scale M_PER_PX; add --scale", parameter="view")
    H = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, height - 1.0], [0.0, 0.0, 1.0]])
    pm = PixelMap("image", "px", H=H, camera=camera)
    pm.warnings.append(
        "no --plane-points or --scale: x, y are image pixels (x right, y up), so lengths, "
        "angles and the sense of the precession are the image's, not the spring's (an oblique "
        "camera squeezes one axis; a camera looking up mirrors the sense)"
    )
    return pm
