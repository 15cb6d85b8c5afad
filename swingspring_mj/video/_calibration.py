"""Camera calibration from chessboard images, and its JSON file.

:func:`calibrate_images` runs OpenCV's chessboard calibration: ``findChessboardCorners`` on
each image, ``cornerSubPix`` to refine the corners, ``calibrateCamera`` over every image where
the whole board was found (a pinhole with the five distortion coefficients ``k1 k2 p1 p2
k3``). The file (``swingspring calibrate ... --out CALIB.json``) is exactly::

    {"format": "swingspring-camera-calibration", "version": 1, "image_size": [w, h],
     "camera_matrix": [[fx, 0, cx], [0, fy, cy], [0, 0, 1]],
     "dist_coeffs": [k1, k2, p1, p2, k3], "rms_reprojection_px": float,
     "images_used": int, "board": [cols, rows], "square_m": float,
     "stderr": {"fx": float, "fy": float, "cx": float, "cy": float,
                "dist_coeffs": [k1, k2, p1, p2, k3]}}

``stderr`` (optional: files without it read as before) holds the standard deviations of the
intrinsics that ``cv2.calibrateCameraExtended`` estimates from the corners' scatter (px, and
the distortion coefficients' own units). ``board`` counts the *inner* corners (OpenCV's
pattern size), ``square_m`` is the side of one square. :func:`load_calibration` reads it back
and refuses anything else with one line.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._io import read_input_bytes

__all__ = [
    "FORMAT",
    "CameraCalibration",
    "calibrate_images",
    "load_calibration",
    "parse_board",
    "undistort_points",
]

FORMAT = "swingspring-camera-calibration"
VERSION = 1
#: Fewest images with the whole board found.
MIN_IMAGES = 3
#: Inner corners per side of a board accepted (OpenCV's detector needs more than 2).
BOARD_CORNERS = (3, 100)
#: The side of a square accepted, m.
SQUARE_RANGE_M = (1e-4, 10.0)
#: Smallest image side searched for the board, px.
MIN_IMAGE_PX = 16
#: Largest standard deviation of fx or fy accepted, relative (tilted boards: 0.3-0.8 %).
MAX_FOCAL_SPREAD = 0.05
#: Smallest diagonal field of view accepted, deg (a long telephoto lens: about 5).
MIN_FOV_DEG = 1.0
_MAX_FILE_BYTES = 1 << 20
#: the intrinsics' standard deviations in ``stderr`` besides ``dist_coeffs``
_STDERR_KEYS = ("fx", "fy", "cx", "cy")
_KEYS = (
    "format",
    "version",
    "image_size",
    "camera_matrix",
    "dist_coeffs",
    "rms_reprojection_px",
    "images_used",
    "board",
    "square_m",
)


@dataclass(frozen=True)
class CameraCalibration:
    """A camera's intrinsics (px) and distortion, as in the JSON file."""

    image_size: tuple[int, int]
    camera_matrix: NDArray[np.float64]  # (3, 3)
    dist_coeffs: NDArray[np.float64]  # (5,)
    rms_reprojection_px: float
    images_used: int
    board: tuple[int, int]
    square_m: float
    #: standard deviations of fx, fy, cx, cy (px) and of the five distortion coefficients
    #: (module docstring); None when unknown (a file without them, a renderer's true camera)
    stderr: dict[str, Any] | None = None

    def as_dict(self) -> dict[str, Any]:
        """The JSON object (module docstring), key order as documented."""
        out = {
            "format": FORMAT,
            "version": VERSION,
            "image_size": [int(self.image_size[0]), int(self.image_size[1])],
            "camera_matrix": [[float(v) for v in row] for row in self.camera_matrix],
            "dist_coeffs": [float(v) for v in self.dist_coeffs],
            "rms_reprojection_px": float(self.rms_reprojection_px),
            "images_used": int(self.images_used),
            "board": [int(self.board[0]), int(self.board[1])],
            "square_m": float(self.square_m),
        }
        if self.stderr is not None:
            out["stderr"] = {
                **{k: float(self.stderr[k]) for k in _STDERR_KEYS},
                "dist_coeffs": [float(v) for v in self.stderr["dist_coeffs"]],
            }
        return out

    def undistort(self, uv: NDArray) -> NDArray[np.float64]:
        """Pixel points ``(n, 2)`` with the lens distortion removed (same camera matrix)."""

        pts = np.asarray(uv, np.float64).reshape(-1, 1, 2)
        if pts.shape[0] == 0:
            return pts.reshape(0, 2)
        return undistort_points(pts, self.camera_matrix, self.dist_coeffs, self.camera_matrix)

    def distort(self, uv: NDArray) -> NDArray[np.float64]:
        """Undistorted pixel points ``(n, 2)`` back to the camera's distorted image."""
        import cv2

        K = self.camera_matrix
        pts = np.asarray(uv, np.float64).reshape(-1, 2)
        xn = (pts - K[:2, 2]) / np.array([K[0, 0], K[1, 1]])
        obj = np.column_stack([xn, np.ones(len(xn))]).reshape(-1, 1, 3)
        out, _ = cv2.projectPoints(obj, np.zeros(3), np.zeros(3), K, self.dist_coeffs)
        return out.reshape(-1, 2)


def undistort_points(
    pts: NDArray, K: NDArray, dist: NDArray, P: NDArray | None
) -> NDArray[np.float64]:
    """``cv2.undistortPoints`` iterated to convergence (40 iterations or 1e-10), ``(n, 2)``:
    pixels of the undistorted image with ``P``, normalised coordinates without. OpenCV 4 names
    this overload ``undistortPointsIter``; OpenCV 5 takes the criteria in ``undistortPoints``."""
    import cv2

    pts = np.asarray(pts, np.float64).reshape(-1, 1, 2)
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-10)
    if hasattr(cv2, "undistortPointsIter"):
        out = cv2.undistortPointsIter(pts, K, dist, None, P, crit)
    else:
        out = cv2.undistortPoints(pts, K, dist, None, None, P, crit)
    return np.asarray(out, float).reshape(-1, 2)


def parse_board(text: str) -> tuple[int, int]:
    """``"9x6"`` -> ``(9, 6)``: inner corners per row and per column (at least 2 each)."""
    parts = str(text).lower().replace("*", "x").split("x")
    try:
        cols, rows = (int(p) for p in parts)
    except ValueError:
        raise InputError(
            f"board = {text!r}: give the inner corners as COLSxROWS, e.g. 9x6",
            parameter="board",
        ) from None
    return check_board((cols, rows), text)


def check_board(board: object, text: object = None) -> tuple[int, int]:
    """``board`` as (cols, rows) of inner corners, each :data:`BOARD_CORNERS` (OpenCV's
    detector needs 3 or more; more than 100 a side is a typo, and its corner table alone
    would be gigabytes)."""
    lo, hi = BOARD_CORNERS
    shown = text if text is not None else board
    try:
        cols, rows = (int(c) for c in board)  # type: ignore[union-attr]
        ok = all(float(c) == int(c) for c in board)  # type: ignore[union-attr]
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok or not (lo <= cols <= hi and lo <= rows <= hi):
        raise InputError(
            f"board = {shown!r}: a chessboard has {lo} to {hi} inner corners per side (COLSxROWS,"
            " e.g. 9x6 for a board of 10x7 squares)",
            parameter="board",
        )
    return cols, rows


def calibrate_images(
    images: Sequence[str | os.PathLike],
    board: tuple[int, int],
    square_m: float,
) -> tuple[CameraCalibration, list[str]]:
    """Calibrate a camera from chessboard images (module docstring).

    Parameters
    ----------
    images : sequence of path-like
        Photos or video frames of the board (PNG, JPEG, ...), all of one size.
    board : (cols, rows)
        Inner corners per row and per column.
    square_m : float
        Side of one square, m.

    Returns
    -------
    CameraCalibration, list of str
        The calibration and the images where the board was not found.
    """
    import cv2

    from swingspring_mj.video._reader import import_cv2

    import_cv2()
    if not (isinstance(square_m, (int, float)) and math.isfinite(square_m) and square_m > 0):
        raise InputError(
            f"square = {square_m!r} m: give the side of one square in metres (> 0)",
            parameter="square",
        )
    lo, hi = SQUARE_RANGE_M
    if not lo <= square_m <= hi:
        raise InputError(
            f"square = {square_m!r} m: give the side of one square in metres, {lo:g} to {hi:g} "
            "(a printed board: 0.01 to 0.05)",
            parameter="square",
        )
    cols, rows = check_board(board)
    obj = np.zeros((cols * rows, 3), np.float32)
    obj[:, :2] = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * square_m
    obj_pts, img_pts, missed = [], [], []
    size: tuple[int, int] | None = None
    criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)
    for name in images:
        data = read_input_bytes(name, "calibration image", 256 * 2**20)
        try:
            img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_GRAYSCALE)
        except cv2.error:  # an empty file: OpenCV asserts instead of returning None
            img = None
        if img is None:
            raise InputError(f"{os.fspath(name)!r} is not an image OpenCV can read (PNG, JPEG)")
        here = (img.shape[1], img.shape[0])
        if size is None:
            size = here
        elif here != size:
            raise InputError(
                f"{os.fspath(name)!r} is {here[0]}x{here[1]} px but the first image is "
                f"{size[0]}x{size[1]}: give images of one camera at one resolution"
            )
        if min(here) < MIN_IMAGE_PX:
            raise InputError(
                f"{os.fspath(name)!r} is {here[0]}x{here[1]} px: too small to hold a chessboard "
                f"(at least {MIN_IMAGE_PX} px a side); give photos at the video's resolution"
            )
        flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
        found, corners = cv2.findChessboardCorners(img, (cols, rows), flags)
        if not found:
            missed.append(os.fspath(name))
            continue
        corners = cv2.cornerSubPix(img, corners, (5, 5), (-1, -1), criteria)
        obj_pts.append(obj)
        img_pts.append(corners)
    if len(img_pts) < MIN_IMAGES:
        raise InputError(
            f"the {cols}x{rows} board was found in {len(img_pts)} of {len(images)} images; "
            f"calibration needs at least {MIN_IMAGES} (check --board: it counts inner corners, "
            "one fewer than the squares per side; show the whole board, tilted, in each image)",
            parameter="board",
        )
    assert size is not None
    rms, K, dist, _, _, std, *_ = cv2.calibrateCameraExtended(obj_pts, img_pts, size, None, None)
    # boards all facing the camera (none tilted) leave the focal length undetermined: OpenCV
    # still returns one (1e9 px for a 320 px image), with a standard deviation to match
    spreads = np.array([std[0, 0] / K[0, 0], std[1, 0] / K[1, 1]], float)
    # the diagonal's field of view, deg (a focal length of 1e9 px: 0.00002 deg)
    fov = math.degrees(2.0 * math.atan(math.hypot(*size) / (2.0 * max(K[0, 0], K[1, 1]))))
    if not (
        math.isfinite(rms)
        and np.all(np.isfinite(spreads))
        and np.all(spreads <= MAX_FOCAL_SPREAD)
        and fov >= MIN_FOV_DEG
    ):
        raise InputError(
            f"the focal length is undetermined by these {len(img_pts)} images (fx = "
            f"{K[0, 0]:.4g} +- {float(std[0, 0]):.2g} px, fy = {K[1, 1]:.4g} +- "
            f"{float(std[1, 0]):.2g} px, a field of view of {fov:.2g} deg; at most "
            f"{100 * MAX_FOCAL_SPREAD:g} % and at least {MIN_FOV_DEG:g} deg are accepted): "
            "photograph the board tilted 20-45 deg in different directions, not facing the "
            "camera",
            parameter="images",
        )
    calib = CameraCalibration(
        image_size=size,
        camera_matrix=np.asarray(K, float),
        dist_coeffs=np.asarray(dist, float).ravel()[:5],
        rms_reprojection_px=float(rms),
        images_used=len(img_pts),
        board=(cols, rows),
        square_m=float(square_m),
        # OpenCV's order: fx, fy, cx, cy, k1, k2, p1, p2, k3, then the models not fitted here
        stderr={
            **{k: float(std[i, 0]) for i, k in enumerate(_STDERR_KEYS)},
            "dist_coeffs": [float(v) for v in np.asarray(std, float).ravel()[4:9]],
        },
    )
    return calib, missed


def _bad(path: Path, why: str) -> InputError:
    return InputError(
        f"{str(path)!r} is not a camera calibration ({why}); make one with swingspring "
        "calibrate IMAGES... --board COLSxROWS --square M --out CALIB.json",
        parameter="camera",
    )


def _matrix(value: Any, shape: tuple[int, ...], path: Path, key: str) -> NDArray[np.float64]:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise _bad(path, f"{key!r} holds non-numbers") from None
    if arr.shape != shape or not np.all(np.isfinite(arr)):
        raise _bad(path, f"{key!r} must be {'x'.join(map(str, shape))} finite numbers")
    return arr


def load_calibration(path: str | os.PathLike) -> CameraCalibration:
    """Read and validate a ``swingspring calibrate`` JSON file; any other file is refused with
    one line (:class:`InputError`, ``parameter="camera"``)."""
    path = Path(path)
    raw = read_input_bytes(path, "camera calibration file", _MAX_FILE_BYTES)
    try:
        obj = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise _bad(path, "it is not JSON") from None
    if not isinstance(obj, dict) or obj.get("format") != FORMAT:
        raise _bad(path, f'no "format": "{FORMAT}"')
    if obj.get("version") != VERSION:
        raise _bad(path, f"version {obj.get('version')!r}; this version reads {VERSION}")
    missing = [k for k in _KEYS if k not in obj]
    if missing:
        raise _bad(path, f"missing {', '.join(missing)}")
    size = _matrix(obj["image_size"], (2,), path, "image_size")
    if np.any(size < 1) or np.any(size != np.round(size)):
        raise _bad(path, "'image_size' must be two positive integers")
    K = _matrix(obj["camera_matrix"], (3, 3), path, "camera_matrix")
    if K[0, 0] <= 0 or K[1, 1] <= 0 or np.any(K[1:, 0] != 0) or K[2, 1] != 0 or K[2, 2] != 1:
        raise _bad(path, "'camera_matrix' must be [[fx,0,cx],[0,fy,cy],[0,0,1]] with fx, fy > 0")
    dist = _matrix(obj["dist_coeffs"], (5,), path, "dist_coeffs")
    board = _matrix(obj["board"], (2,), path, "board")
    scalars = _matrix(
        [obj["rms_reprojection_px"], obj["images_used"], obj["square_m"]],
        (3,),
        path,
        "rms_reprojection_px, images_used, square_m",
    )
    del scalars
    stderr = None
    if "stderr" in obj:
        raw_err = obj["stderr"]
        if not isinstance(raw_err, dict) or any(
            k not in raw_err for k in (*_STDERR_KEYS, "dist_coeffs")
        ):
            raise _bad(path, "'stderr' must hold fx, fy, cx, cy and dist_coeffs")
        values = _matrix([raw_err[k] for k in _STDERR_KEYS], (4,), path, "stderr")
        dist_err = _matrix(raw_err["dist_coeffs"], (5,), path, "stderr's dist_coeffs")
        if np.any(values < 0) or np.any(dist_err < 0):
            raise _bad(path, "'stderr' holds a negative standard deviation")
        stderr = {
            **{k: float(v) for k, v in zip(_STDERR_KEYS, values, strict=True)},
            "dist_coeffs": [float(v) for v in dist_err],
        }
    return CameraCalibration(
        image_size=(int(size[0]), int(size[1])),
        camera_matrix=K,
        dist_coeffs=dist,
        rms_reprojection_px=float(obj["rms_reprojection_px"]),
        images_used=int(obj["images_used"]),
        board=(int(board[0]), int(board[1])),
        square_m=float(obj["square_m"]),
        stderr=stderr,
    )
