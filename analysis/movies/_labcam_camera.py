"""The lab camera's geometry: a pinhole camera with a pose, a field of view and a resolution.

Conventions (the ones OpenCV uses, so the truth compares directly with a calibration):

- **World frame**: the MuJoCo scene's, in metres: the floor is ``z = 0``, z up, the pivot at
  ``(0, 0, 2 l)``, the bob at rest at ``(0, 0, l)``. The paper's coordinates are the world's
  minus ``(0, 0, l)``, so ``x`` and ``y`` are the same in both.
- **Camera frame**: x to the right of the image, y down, z along the optical axis (forward).
  ``R`` (world -> camera) has the rows ``right, -up, forward``; a world point ``X`` is at
  ``R (X - C)`` in the camera frame, ``C`` the camera's position; ``t = -R C``.
- **Pixels**: ``u`` to the right, ``v`` down, ``(0, 0)`` the *centre* of the top-left pixel, so
  the image spans ``-0.5 .. width - 0.5``; the principal point is the image centre
  ``cx = (width - 1) / 2``, ``cy = (height - 1) / 2``.
- **Intrinsics**: square pixels, no skew, no distortion; ``fov`` is the *vertical* field of
  view (MuJoCo's ``fovy``), ``fy = (height / 2) / tan(fov / 2)`` and ``fx = fy``.

A camera is given either by its position or by ``azimuth, elevation, distance`` around the
look-at point (default the bob's rest position): ``azimuth`` the direction from the look-at point
to the camera, degrees from +x towards +y; ``elevation`` the camera's angle above the horizontal
through the look-at point, degrees (+50: above, looking down; -90: straight below, looking up).
The image's up is the projection of world +z; a camera looking straight up or down has world +y
as its image's up (the floor camera: +y up and +x to the *left*, the mirror image of the view from
above). ``roll`` turns the camera clockwise about its optical axis (seen from behind it),
degrees, so the picture turns counter-clockwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swingspring_mj.core._errors import InputError

__all__ = [
    "CAMERA_PRESETS",
    "CameraPreset",
    "LabCamera",
    "lab_camera",
]


@dataclass(frozen=True)
class CameraPreset:
    """A named camera set-up, lengths in units of the equilibrium length ``l``."""

    azimuth_deg: float
    elevation_deg: float
    distance_l: float
    fov_deg: float
    note: str


CAMERA_PRESETS: dict[str, CameraPreset] = {
    # a phone on the floor below the bob, lens up (0.05 l above the floor); 50 deg vertical is
    # a phone's main camera in landscape
    "floor": CameraPreset(0.0, -90.0, 0.95, 50.0, "on the floor below the bob, looking up"),
    # on a tripod or a shelf, 1.5 l from the bob, 50 deg above the horizontal
    "oblique": CameraPreset(-90.0, 50.0, 1.5, 40.0, "1.5 l away, 50 deg above, looking down"),
    # level with the bob, 2 l away on the -y side: the swing seen edge-on along y
    "side": CameraPreset(-90.0, 0.0, 2.0, 40.0, "2 l away, level with the bob"),
}

# the lab's walls are at |x|, |y| = ROOM_HALF_L l, its ceiling at ROOM_HEIGHT_L l
ROOM_HALF_L = 4.0
ROOM_HEIGHT_L = 3.0


def _vector(value: ArrayLike, what: str, parameter: str) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size != 3 or not np.all(np.isfinite(arr)):
        raise InputError(
            f"{what} = {value!r}: give three finite numbers X,Y,Z in metres (world frame)",
            parameter=parameter,
        )
    return arr


def _angle(value: float | None, default: float, what: str, parameter: str) -> float:
    if value is None:
        return default
    v = float(value)
    if not math.isfinite(v):
        raise InputError(f"{what} = {value!r} deg: must be finite", parameter=parameter)
    return v


@dataclass(frozen=True)
class LabCamera:
    """A pinhole camera in the lab (see the module notes for the conventions).

    Attributes
    ----------
    position : ndarray, shape (3,)
        Optical centre in the world frame, m.
    rotation : ndarray, shape (3, 3)
        World -> camera rotation; rows: right, down, forward (unit vectors in the world).
    fov_deg : float
        Vertical field of view, degrees, in (0, 180).
    width, height : int
        Image size, pixels.
    look_at : ndarray, shape (3,)
        The point the optical axis goes through, m.
    preset : str or None
        The preset it started from.
    """

    position: NDArray[np.float64]
    rotation: NDArray[np.float64]
    fov_deg: float
    width: int
    height: int
    look_at: NDArray[np.float64]
    preset: str | None = None
    _extra: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    # ------------------------------------------------------------------ intrinsics
    @property
    def fy(self) -> float:
        """Focal length in pixels, vertical: ``(height / 2) / tan(fov / 2)``."""
        return 0.5 * self.height / math.tan(math.radians(self.fov_deg) / 2.0)

    @property
    def fx(self) -> float:
        """Focal length in pixels, horizontal (square pixels: ``fx = fy``)."""
        return self.fy

    @property
    def cx(self) -> float:
        """Principal point, pixels from the centre of the left pixel: ``(width - 1) / 2``."""
        return 0.5 * (self.width - 1)

    @property
    def cy(self) -> float:
        """Principal point, pixels from the centre of the top pixel: ``(height - 1) / 2``."""
        return 0.5 * (self.height - 1)

    @property
    def camera_matrix(self) -> NDArray[np.float64]:
        """``K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]``, shape (3, 3)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def translation(self) -> NDArray[np.float64]:
        """``t = -R C``: the world origin in the camera frame, m, shape (3,)."""
        return -self.rotation @ self.position

    @property
    def rvec(self) -> NDArray[np.float64]:
        """``R`` as a rotation vector (axis times angle, rad; OpenCV's ``rvec``), shape (3,)."""
        from scipy.spatial.transform import Rotation

        return Rotation.from_matrix(self.rotation).as_rotvec()

    @property
    def forward(self) -> NDArray[np.float64]:
        return self.rotation[2]

    @property
    def up(self) -> NDArray[np.float64]:
        return -self.rotation[1]

    @property
    def right(self) -> NDArray[np.float64]:
        return self.rotation[0]

    @property
    def fov_x_deg(self) -> float:
        """Horizontal field of view, degrees."""
        return math.degrees(2.0 * math.atan(0.5 * self.width / self.fx))

    # ------------------------------------------------------------------ projection
    def to_camera(self, points: ArrayLike) -> NDArray[np.float64]:
        """World points (m, shape (..., 3)) in the camera frame (m, shape (..., 3))."""
        p = np.asarray(points, dtype=float)
        return (p - self.position) @ self.rotation.T

    def project(self, points: ArrayLike) -> NDArray[np.float64]:
        """Pixel coordinates ``(u, v)`` of world points (m, shape (..., 3)), shape (..., 2);
        NaN for points not in front of the camera."""
        pc = self.to_camera(points)
        z = pc[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = self.fx * pc[..., 0] / z + self.cx
            v = self.fy * pc[..., 1] / z + self.cy
        uv = np.stack([u, v], axis=-1)
        uv[z <= 0.0] = np.nan
        return uv

    def in_frame(self, uv: NDArray[np.float64], margin: float = 0.0) -> NDArray[np.bool_]:
        """Which pixel positions (shape (..., 2)) lie in the image, ``margin`` px inside."""
        u, v = uv[..., 0], uv[..., 1]
        return (
            np.isfinite(u)
            & (u >= -0.5 + margin)
            & (u <= self.width - 0.5 - margin)
            & (v >= -0.5 + margin)
            & (v <= self.height - 0.5 - margin)
        )

    def plane_homography(self, z0: float) -> NDArray[np.float64]:
        """The homography of the horizontal plane ``z = z0`` (m): ``(u, v, 1) ~ H (x, y, 1)``,
        world ``x, y`` in m, normalised to ``H[2, 2] = 1``; shape (3, 3).

        ``H = K [r1, r2, z0 r3 + t]`` with ``r_i`` the columns of ``R``.
        """
        r = self.rotation
        h = self.camera_matrix @ np.column_stack(
            [r[:, 0], r[:, 1], z0 * r[:, 2] + self.translation]
        )
        if abs(h[2, 2]) < 1e-15:  # the plane goes through the optical centre
            raise InputError(
                f"the camera at height {self.position[2]:g} m is in the plane z = {z0:g} m: the "
                "plane is seen edge-on and has no homography; raise or lower the camera",
                parameter="camera",
            )
        return h / h[2, 2]

    def pose_dict(self) -> dict[str, Any]:
        """The pose and intrinsics as JSON-ready numbers (see the module notes)."""
        return {
            "position_m": self.position.tolist(),
            "look_at_m": self.look_at.tolist(),
            "rotation_world_to_camera": self.rotation.tolist(),
            "rvec": self.rvec.tolist(),
            "translation_m": self.translation.tolist(),
            "forward": self.forward.tolist(),
            "up": self.up.tolist(),
            "fov_y_deg": self.fov_deg,
            "fov_x_deg": self.fov_x_deg,
            "fx": self.fx,
            "fy": self.fy,
            "cx": self.cx,
            "cy": self.cy,
            "width": self.width,
            "height": self.height,
            "preset": self.preset,
            **self._extra,
        }

    def calibration_dict(
        self, *, board: tuple[int, int] | None = None, square_m: float = 0.0, images_used: int = 0
    ) -> dict[str, Any]:
        """The true intrinsics in the layout ``swingspring calibrate`` writes (no distortion,
        zero reprojection error; without a board: ``board [0, 0]``, ``square_m`` 0)."""
        return {
            "format": "swingspring-camera-calibration",
            "version": 1,
            "image_size": [self.width, self.height],
            "camera_matrix": self.camera_matrix.tolist(),
            "dist_coeffs": [0.0, 0.0, 0.0, 0.0, 0.0],
            "rms_reprojection_px": 0.0,
            "images_used": int(images_used),
            "board": list(board) if board is not None else [0, 0],
            "square_m": float(square_m),
        }

    def describe(self) -> str:
        p = ", ".join(f"{c:.3f}" for c in self.position)
        a = ", ".join(f"{c:.3f}" for c in self.look_at)
        name = f"{self.preset} " if self.preset else ""
        return (
            f"{name}at ({p}) m looking at ({a}) m, fov {self.fov_deg:g} deg vertical, "
            f"fx = fy = {self.fx:.2f} px"
        )


def _frame_from(forward: NDArray[np.float64], roll_deg: float) -> NDArray[np.float64]:
    """World -> camera rotation for an optical axis ``forward`` (unit) and a roll (deg)."""
    z = np.array([0.0, 0.0, 1.0])
    right = np.cross(forward, z)
    if np.linalg.norm(right) < 1e-9:  # looking straight up or down: world +y is the image's up
        right = np.cross(forward, np.array([0.0, 1.0, 0.0]))
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    if roll_deg:
        c, s = math.cos(math.radians(roll_deg)), math.sin(math.radians(roll_deg))
        # the camera turns clockwise seen from behind: its right turns towards its down
        right, up = c * right - s * up, s * right + c * up
    return np.stack([right, -up, forward])


def lab_camera(
    params,
    *,
    width: int,
    height: int,
    preset: str | None = None,
    position: ArrayLike | None = None,
    look_at: ArrayLike | None = None,
    azimuth: float | None = None,
    elevation: float | None = None,
    distance: float | None = None,
    fov: float | None = None,
    roll: float | None = None,
) -> LabCamera:
    """The lab camera of a preset (:data:`CAMERA_PRESETS`) and/or explicit settings.

    Parameters
    ----------
    params : SpringParams
        The spring (its length ``l`` sets the rest position and the presets' distances).
    width, height : int
        Image size, pixels.
    preset : str, optional
        ``"floor"``, ``"oblique"`` or ``"side"``; its azimuth, elevation, distance and field of
        view are the defaults of the settings below (without a preset: ``"side"``'s).
    position : array_like, shape (3,), optional
        The camera's position, m (world frame); replaces azimuth, elevation and distance.
    look_at : array_like, shape (3,), optional
        The point the optical axis goes through, m (default the bob's rest ``(0, 0, l)``).
    azimuth, elevation : float, optional
        Degrees (see the module notes).
    distance : float, optional
        From the look-at point, m.
    fov : float, optional
        Vertical field of view, degrees, in (0, 180).
    roll : float, optional
        Clockwise turn of the camera about its optical axis (seen from behind), degrees
        (default 0).

    Raises
    ------
    SwingSpringError
        For an unknown preset, a position given with azimuth/elevation/distance, a field of
        view outside (0, 180), a camera at the look-at point, outside the lab or under the
        floor.
    """
    l = float(params.l)
    if preset is not None and preset not in CAMERA_PRESETS:
        raise InputError(
            f"camera preset {preset!r}: choose one of {', '.join(CAMERA_PRESETS)} (or give "
            "the position/azimuth/elevation/distance yourself)",
            parameter="camera",
        )
    base = CAMERA_PRESETS[preset or "side"]
    fov_deg = _angle(fov, base.fov_deg, "field of view", "fov")
    if not 0.0 < fov_deg < 180.0:
        raise InputError(
            f"field of view = {fov_deg:g} deg: a pinhole camera's vertical field of view must "
            "lie strictly between 0 and 180 deg (a phone's is ~50)",
            parameter="fov",
        )
    target = (
        np.array([0.0, 0.0, l]) if look_at is None else _vector(look_at, "look-at point", "look_at")
    )
    if position is not None:
        given = [
            n
            for n, v in (("azimuth", azimuth), ("elevation", elevation), ("distance", distance))
            if v is not None
        ]
        if given:
            raise InputError(
                f"the camera position and its {', '.join(given)} were both given: give either "
                "a position or azimuth/elevation/distance around the look-at point",
                parameter="camera_pos",
            )
        pos = _vector(position, "camera position", "camera_pos")
    else:
        az = _angle(azimuth, base.azimuth_deg, "azimuth", "azimuth")
        el = _angle(elevation, base.elevation_deg, "elevation", "elevation")
        if not -90.0 <= el <= 90.0:
            raise InputError(
                f"elevation = {el:g} deg: between -90 (below, looking up) and 90 (above, "
                "looking down)",
                parameter="elevation",
            )
        d = base.distance_l * l if distance is None else float(distance)
        if not (math.isfinite(d) and d > 0.0):
            raise InputError(
                f"camera distance = {distance!r} m: must be positive and finite",
                parameter="distance",
            )
        a, e = math.radians(az), math.radians(el)
        pos = target + d * np.array(
            [math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)]
        )
        pos[np.abs(pos) < 1e-12] = 0.0
    offset = target - pos
    dist = float(np.linalg.norm(offset))
    if dist < 1e-6 * l:
        raise InputError(
            f"the camera at {pos.tolist()} m is at the look-at point: move it or look elsewhere",
            parameter="camera_pos",
        )
    half, top = ROOM_HALF_L * l, ROOM_HEIGHT_L * l
    if pos[2] <= 0.0 or pos[2] >= top or max(abs(pos[0]), abs(pos[1])) >= half:
        raise InputError(
            f"the camera at ({pos[0]:g}, {pos[1]:g}, {pos[2]:g}) m is outside the lab (floor "
            f"z = 0, ceiling z = {top:g} m, walls at |x|, |y| = {half:g} m): place it inside",
            parameter="camera_pos",
        )
    roll_deg = _angle(roll, 0.0, "roll", "roll")
    rot = _frame_from(offset / dist, roll_deg)
    return LabCamera(
        position=pos,
        rotation=rot,
        fov_deg=fov_deg,
        width=int(width),
        height=int(height),
        look_at=target,
        preset=preset,
        _extra={"roll_deg": roll_deg},
    )
