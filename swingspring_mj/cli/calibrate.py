"""The ``swingspring calibrate IMAGES... --board COLSxROWS --square M --out CALIB.json``
command: a camera's intrinsics and lens distortion from chessboard images (OpenCV), for
``swingspring track --camera``."""

from __future__ import annotations

import argparse
import warnings

from swingspring_mj.cli._common import add_flags, dumps


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``calibrate`` sub-command."""
    p = subparsers.add_parser(
        "calibrate",
        help="camera intrinsics and lens distortion from chessboard images",
        description="Calibrate a camera from photos (or video frames) of a printed chessboard "
        "at the video's resolution: OpenCV's findChessboardCorners, cornerSubPix and "
        "calibrateCamera. Writes the JSON file that swingspring track --camera reads.",
    )
    add_flags(p, board="--board", square="--square", camera="--out")
    p.add_argument("images", nargs="+", metavar="IMAGES", help="chessboard images (PNG, JPEG)")
    p.add_argument(
        "--board",
        required=True,
        metavar="COLSxROWS",
        help="inner corners per row and per column (a board of 10x7 squares: 9x6)",
    )
    p.add_argument("--square", required=True, type=float, metavar="M", help="side of one square, m")
    p.add_argument("--out", required=True, metavar="CALIB.json", help="the calibration file")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out")
    p.add_argument("--json", action="store_true", help="print the calibration as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``swingspring calibrate``; returns the exit status."""
    from swingspring_mj.core._io import check_output_path, write_json
    from swingspring_mj.video._calibration import calibrate_images, parse_board

    out = check_output_path(args.out, force=args.force, extensions=(".json",))
    board = parse_board(args.board)
    calib, missed = calibrate_images(args.images, board, args.square)
    write_json(out, calib.as_dict(), indent=2)
    if missed:
        warnings.warn(
            f"the board was not found in {len(missed)} of {len(args.images)} images "
            f"({', '.join(missed[:5])}{', ...' if len(missed) > 5 else ''}); they were left out",
            stacklevel=1,
        )
    if args.json:
        print(dumps(calib.as_dict()))
        return 0
    K = calib.camera_matrix
    print(
        f"images        {calib.images_used} of {len(args.images)} used "
        f"({calib.image_size[0]}x{calib.image_size[1]} px, board {board[0]}x{board[1]} "
        f"inner corners, squares {args.square:g} m)"
    )
    err = calib.stderr

    def pm(value: float, key: str, digits: int = 2) -> str:
        """``value`` with its standard deviation (px)."""
        return f"{value:.{digits}f}" + ("" if err is None else f" +- {err[key]:.2g}")

    print(f"focal length  fx {pm(K[0, 0], 'fx')} px, fy {pm(K[1, 1], 'fy')} px")
    print(f"centre        cx {pm(K[0, 2], 'cx')} px, cy {pm(K[1, 2], 'cy')} px")
    print(
        "distortion    k1 k2 p1 p2 k3 = "
        + " ".join(
            f"{v:.5g}" + ("" if err is None else f" +- {e:.2g}")
            for v, e in zip(
                calib.dist_coeffs, (err or {}).get("dist_coeffs", [0.0] * 5), strict=True
            )
        )
    )
    if err is not None:
        print("              (+-: one standard deviation, from the corners' scatter)")
    print(f"reprojection  {calib.rms_reprojection_px:.3f} px RMS")
    print(f"wrote         {out}")
    return 0
