"""A rendered calibration image set: a chessboard seen by the lab camera from several poses.

``swingspring render --camera PRESET --chessboard COLSxROWS --square M --poses N --out-dir DIR``
writes ``DIR/board_00.png ...`` (PNG, lossless), ``DIR/camera_truth.json`` (the camera's true
intrinsics in the layout ``swingspring calibrate`` writes, so they compare key by key) and
``DIR/corners.csv`` (``image, i, j, X, Y, u, v``: every inner corner's board coordinates, m,
and its true pixel position) with ``DIR/poses.json`` (each board pose, world frame).

The board has ``COLS x ROWS`` inner corners, so ``(COLS + 1) x (ROWS + 1)`` squares of side
``M`` metres, on a white card with a one-square margin (OpenCV's detector needs the white
border). Inner corner ``(i, j)`` is at ``(i M, j M, 0)`` on the board, ``i`` along the board's
x axis (``COLS`` corners), ``j`` along its y axis. The board stands between the camera and the
spring, which is hidden (the lab room stays as the background), at a distance where it covers
about 60 % of the picture, tilted up to ~35 deg about both axes, turned and shifted, differently
in every image (seeded). Each image is rendered at four times the size and averaged 4 x 4 (the
edges anti-aliased; the pixel grid and so the intrinsics unchanged: see ``_labcam_camera``).
Only the noise of :class:`~.labcam.Exposure` applies (the board does not move).
"""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.analysis.movies._labcam_camera import LabCamera
from swingspring_mj.core._errors import InputError
from swingspring_mj.core._io import atomic_output

__all__ = ["check_board", "check_out_dir", "parse_board", "render_chessboard_set"]

_MAX_POSES = 100
_MAX_CORNERS = 40
_SUPERSAMPLE = 4


def parse_board(text: str) -> tuple[int, int]:
    """``"9x6"`` -> ``(9, 6)``: inner corners along the board's two sides."""
    m = re.fullmatch(r"\s*(\d+)\s*[xX*]\s*(\d+)\s*", str(text))
    if not m:
        raise InputError(
            f"chessboard {text!r}: give the inner corners as COLSxROWS, e.g. 9x6",
            parameter="chessboard",
        )
    return check_board(int(m.group(1)), int(m.group(2)))


def check_board(cols: int, rows: int) -> tuple[int, int]:
    """Inner corners: each from 3 to 40 (OpenCV's detector, which ``calibrate`` runs on these
    images, needs more than 2), and not square (a square board's corners have no unique order
    for a detector)."""
    for n in (cols, rows):
        if not 3 <= n <= _MAX_CORNERS:
            raise InputError(
                f"chessboard {cols}x{rows}: each side needs 3 to {_MAX_CORNERS} inner corners",
                parameter="chessboard",
            )
    if cols == rows:
        raise InputError(
            f"chessboard {cols}x{rows}: a square board's corners can be read in four orders; "
            f"use different sides, e.g. {cols}x{cols - 1}",
            parameter="chessboard",
        )
    return cols, rows


def check_out_dir(out_dir: str | os.PathLike, poses: int, *, force: bool) -> Path:
    """The output folder: created if missing (its parent must exist); existing images or truth
    files in it refused without ``force``."""
    if int(poses) != poses or not 3 <= poses <= _MAX_POSES:
        raise InputError(
            f"poses = {poses!r}: a whole number from 3 to {_MAX_POSES} (OpenCV's calibration "
            "needs at least 3 views; 10 to 20 is usual)",
            parameter="poses",
        )
    d = Path(out_dir)
    if d.exists() and not d.is_dir():
        raise InputError(f"output folder {str(d)!r} is a file; give a folder", parameter="out_dir")
    if not d.exists():
        if not d.parent.is_dir():
            raise InputError(
                f"cannot create {str(d)!r}: its parent folder does not exist; create it first",
                parameter="out_dir",
            )
        return d
    taken = [p.name for p in d.iterdir() if re.fullmatch(r"board_\d+\.png", p.name)]
    taken += [n for n in ("camera_truth.json", "corners.csv", "poses.json") if (d / n).exists()]
    if taken and not force:
        raise InputError(
            f"output folder {str(d)!r} already holds {', '.join(sorted(taken)[:3])}"
            f"{' ...' if len(taken) > 3 else ''}; allow overwriting (force) or choose another",
            parameter="force",
        )
    return d


def _rot(axis: int, deg: float) -> NDArray[np.float64]:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def board_poses(
    camera: LabCamera, cols: int, rows: int, square: float, n: int, seed: int
) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """``n`` board poses ``(R_board_to_world, origin_world)`` with every inner corner (and the
    card) in the picture: tilts of up to ~35 deg cycling through the four quadrants, in-plane
    turns of up to 20 deg, shifts, seeded."""
    rng = np.random.default_rng((seed, 7))
    w, h = (cols + 3) * square, (rows + 3) * square  # the card, with its margin
    tan_y = math.tan(math.radians(camera.fov_deg) / 2.0)
    tan_x = tan_y * camera.width / camera.height
    depth = max(w / (0.6 * 2.0 * tan_x), h / (0.6 * 2.0 * tan_y))
    tilts = [
        (0, 0),
        (32, 0),
        (-32, 0),
        (0, 32),
        (0, -32),
        (24, 24),
        (-24, 24),
        (24, -24),
        (-24, -24),
    ]
    cam_to_world = camera.rotation.T
    centre_board = np.array([(cols - 1) * square / 2, (rows - 1) * square / 2, 0.0])
    card = np.array(
        [
            [x, y, 0.0]
            for x in (-2 * square, (cols + 1) * square)
            for y in (-2 * square, (rows + 1) * square)
        ]
    )
    poses = []
    for k in range(n):
        for attempt in range(200):
            shrink = 0.985**attempt
            ax, ay = tilts[k % len(tilts)]
            ax, ay = ax + rng.uniform(-4, 4), ay + rng.uniform(-4, 4)
            turn = rng.uniform(-20, 20)
            d = depth * rng.uniform(0.85, 1.2) / shrink
            sx = rng.uniform(-0.15, 0.15) * d * tan_x * shrink
            sy = rng.uniform(-0.15, 0.15) * d * tan_y * shrink
            # the board in the camera frame: facing the camera (its normal along -z_cam)
            r_cam = _rot(0, ax) @ _rot(1, ay) @ _rot(2, turn) @ np.diag([1.0, 1.0, 1.0])
            centre_cam = np.array([sx, sy, d])
            r_world = cam_to_world @ r_cam
            origin = camera.position + cam_to_world @ centre_cam - r_world @ centre_board
            world = (r_world @ card.T).T + origin
            if np.all(camera.in_frame(camera.project(world), margin=4.0)):
                break
        else:  # pragma: no cover - a small enough board always fits
            raise InputError("no chessboard pose fits in the picture; use a smaller square")
        poses.append((r_world, origin))
    return poses


def _add_board(scn, r_world, origin, cols: int, rows: int, square: float) -> None:
    """The card and its black squares as boxes in ``scn``."""
    import mujoco as mj

    def add(centre_board, half, rgba) -> None:
        if scn.ngeom >= scn.maxgeom:
            raise InputError(f"the chessboard needs more than {scn.maxgeom} geoms")
        g = scn.geoms[scn.ngeom]
        mj.mjv_initGeom(
            g,
            mj.mjtGeom.mjGEOM_BOX,
            np.asarray(half, dtype=float),
            r_world @ np.asarray(centre_board, dtype=float) + origin,
            r_world.ravel(),
            np.asarray(rgba, dtype=np.float32),
        )
        g.specular = 0.0
        g.shininess = 0.0
        g.reflectance = 0.0
        g.emission = 0.35  # evenly lit, as calibration boards are shot
        scn.ngeom += 1

    s = square
    thin = 1e-4 * s
    # the card 2 mm (0.08 s at 25 mm) behind the squares' plane, so the corners lie in that
    # plane; its front face towards the camera is the board's -z side
    x0, x1, y0, y1 = -2 * s, (cols + 1) * s, -2 * s, (rows + 1) * s
    depth = 0.08 * s
    add(
        [(x0 + x1) / 2, (y0 + y1) / 2, depth],
        [(x1 - x0) / 2, (y1 - y0) / 2, thin],
        [0.93, 0.93, 0.91, 1.0],
    )
    for a in range(-1, cols):
        for b in range(-1, rows):
            if (a + b) % 2 == 0:
                add(
                    [(a + 0.5) * s, (b + 0.5) * s, 0.0],
                    [s / 2, s / 2, thin],
                    [0.04, 0.04, 0.05, 1.0],
                )


def render_chessboard_set(
    params,
    camera: LabCamera,
    out_dir: Path,
    *,
    board: tuple[int, int],
    square: float,
    poses: int,
    exposure=None,
    quality: str = "medium",
    seed: int = 0,
) -> dict[str, Any]:
    """Render ``poses`` images of the chessboard ``board`` (inner corners ``cols, rows``,
    squares ``square`` m) with ``camera``; writes them and the truth into ``out_dir``.

    Returns a summary: the paths, the board's distance range (m) and the wall time (s).
    """
    import time

    from PIL import Image

    from swingspring_mj.analysis.movies.labcam import Exposure, LabViews, build_lab_scene, expose

    cols, rows = board
    if not (math.isfinite(square) and square > 0.0):
        raise InputError(
            f"square = {square!r} m: the side of a square, positive (e.g. 0.025)",
            parameter="square",
        )
    exposure = exposure or Exposure(seed=seed)
    sup = _SUPERSAMPLE
    scene, _ = build_lab_scene(
        params, width=camera.width * sup, height=camera.height * sup, quality=quality
    )
    pose_list = board_poses(camera, cols, rows, square, poses, seed)
    corners_board = np.array(
        [[i * square, j * square, 0.0] for j in range(rows) for i in range(cols)]
    )
    start = time.perf_counter()
    out_dir.mkdir(exist_ok=True)
    views = LabViews(scene, camera, shadow=False, scale=sup)
    names, corner_rows, pose_rows = [], [], []
    try:
        views.option.geomgroup[1] = 0  # the spring and bob are out of the way
        views.option.tendongroup[:] = 0
        views.pose(np.zeros(3), params)
        for k, (r_world, origin) in enumerate(pose_list):
            img = views.draw(
                lambda scn, r=r_world, o=origin: _add_board(scn, r, o, cols, rows, square)
            )
            small = img.reshape(camera.height, sup, camera.width, sup, 3).astype(np.float32)
            small = np.rint(small.mean(axis=(1, 3))).astype(np.uint8)
            small = expose([small], exposure, k)
            name = f"board_{k:02d}.png"
            with atomic_output(out_dir / name, "wb") as fh:
                Image.fromarray(small).save(fh, format="PNG")
            names.append(name)
            world = (r_world @ corners_board.T).T + origin
            uv = camera.project(world)
            for (i, j), xb, q in zip(
                [(i, j) for j in range(rows) for i in range(cols)], corners_board, uv, strict=True
            ):
                corner_rows.append(
                    [name, i, j, f"{xb[0]:.6f}", f"{xb[1]:.6f}", f"{q[0]:.4f}", f"{q[1]:.4f}"]
                )
            pose_rows.append(
                {
                    "image": name,
                    "rotation_board_to_world": r_world.tolist(),
                    "origin_world_m": origin.tolist(),
                    "distance_m": float(np.linalg.norm(world.mean(axis=0) - camera.position)),
                }
            )
    finally:
        views.close()
    truth = camera.calibration_dict(board=board, square_m=square, images_used=len(names))
    with atomic_output(out_dir / "camera_truth.json", "w") as fh:
        json.dump(truth, fh, indent=2)
        fh.write("\n")
    with atomic_output(out_dir / "corners.csv", "w") as fh:
        fh.write(
            f"# true inner corners of the {cols}x{rows} chessboard ({square:g} m squares): "
            "X Y m on the board, u v px ((0, 0) = centre of the top-left pixel)\n"
        )
        fh.write("image,i,j,X,Y,u,v\n")
        for row in corner_rows:
            fh.write(",".join(str(c) for c in row) + "\n")
    with atomic_output(out_dir / "poses.json", "w") as fh:
        json.dump(
            {
                "camera": camera.pose_dict(),
                "board": [cols, rows],
                "square_m": square,
                "poses": pose_rows,
            },
            fh,
            indent=2,
        )
        fh.write("\n")
    dists = [p["distance_m"] for p in pose_rows]
    return {
        "images": names,
        "out_dir": out_dir,
        "distance_m": (min(dists), max(dists)),
        "wall_s": time.perf_counter() - start,
    }
