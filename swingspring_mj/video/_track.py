"""Tracking the bob through a video: detections, plane coordinates, the CSV and the summary.

:func:`track_video` reads the clip twice at most: once over its first
:data:`~swingspring_mj.video._detect.AUTO_SECONDS` s to choose the bob's colour (unless it is
given), then every frame in ``[start, end]``, one at a time. Each frame gives one row or none:
a frame where the bob is not found, or is found but rejected by its quality
(:mod:`swingspring_mj.video._detect`), is left out and counted, never filled in.

The CSV (:meth:`TrackResult.write_csv`) has the columns ``t,x,y,u,v,quality``: time (s, the
container's timestamps), plane coordinates (m; px without a plane map), the detected centre
in the image (px, as detected, before undistortion) and the quality (0-1). ``swingspring
measure`` reads it unchanged. Where the calibration fixes the camera's centre
(:mod:`swingspring_mj.video._mapping`) a header comment gives it,
``# camera centre x y z m: X Y Z (how)``, which :func:`~swingspring_mj.measure.read_any` reads
into ``settings["camera_position_m"]`` and ``swingspring fit`` uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError
from swingspring_mj.measure._tabular import CAMERA_CENTRE_COMMENT
from swingspring_mj.video._detect import (
    AUTO_SAMPLES,
    AUTO_SECONDS,
    AUTO_SECONDS_LONG,
    BobDetector,
    ColourModel,
    choose_colour,
    reduced,
)
from swingspring_mj.video._mapping import PixelMap
from swingspring_mj.video._reader import VideoReader

__all__ = [
    "MIN_FOUND_FRACTION",
    "TrackResult",
    "pixel_noise",
    "track_video",
]


#: Below this fraction of frames with the bob a warning gives the numbers.
MIN_FOUND_FRACTION = 0.5


@dataclass
class TrackResult:
    """The tracked bob (found frames only) and the counts behind it."""

    t: NDArray[np.float64]
    u: NDArray[np.float64]
    v: NDArray[np.float64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    quality: NDArray[np.float64]
    frame_index: NDArray[np.int64]  # index among the frames read
    frames_read: int
    frames_rejected: int
    frames_missing: int
    colour: ColourModel
    pixel_map: PixelMap
    frame_times: dict[str, Any]
    video: dict[str, Any]
    warnings: list[str] = field(default_factory=list)

    @property
    def frames_found(self) -> int:
        return int(self.t.size)

    def summary(self) -> dict[str, Any]:
        """The ``--json`` object of the tracking (without the measurement)."""
        noise = pixel_noise(self.t, self.u, self.v)
        return {
            "video": self.video,
            "frames_read": self.frames_read,
            "frames_found": self.frames_found,
            "frames_rejected": self.frames_rejected,
            "frames_missing": self.frames_missing,
            "found_fraction": self.frames_found / self.frames_read if self.frames_read else 0.0,
            "bob_colour_rgb": list(self.colour.bgr[::-1]),
            "bob_colour_source": self.colour.source,
            "pixel_noise_px": noise,
            "quality_median": float(np.median(self.quality)) if self.quality.size else None,
            "frame_times": self.frame_times,
            "map": self.pixel_map.summary(),
            "reprojection_rms_px": self.pixel_map.reprojection_rms_px,
            "camera_centre_m": (
                None
                if self.pixel_map.camera_centre_m is None
                else list(self.pixel_map.camera_centre_m)
            ),
            "camera_centre_source": self.pixel_map.camera_centre_source,
            "warnings": list(self.warnings),
        }

    def write_csv(self, fh: IO[str], source: str) -> None:
        """The rows ``t,x,y,u,v,quality`` (module docstring) into the open text file ``fh``."""
        pm = self.pixel_map
        plane = {
            "homography": "m in the bob's rest plane (plane-point homography)",
            "scale": f"m in the bob's rest plane (--scale, --view {pm.view})",
            "image": "px, image coordinates (x right, y up): no plane map",
        }[pm.kind]
        fh.write(f"# swingspring track {source}: t s (container timestamps); x y {plane}\n")
        fh.write("# u v px: detected centre in the video image; quality 0-1\n")
        if pm.camera_centre_m is not None:
            xyz = " ".join(f"{v:.9g}" for v in pm.camera_centre_m)
            fh.write(f"{CAMERA_CENTRE_COMMENT} {xyz} ({pm.camera_centre_source}; z up)\n")
        fh.write("t,x,y,u,v,quality\n")
        for row in zip(self.t, self.x, self.y, self.u, self.v, self.quality, strict=True):
            fh.write(
                f"{row[0]:.6f},{row[1]:.8g},{row[2]:.8g},{row[3]:.4f},{row[4]:.4f},{row[5]:.3f}\n"
            )


def pixel_noise(t: NDArray, u: NDArray, v: NDArray) -> float | None:
    """Estimated tracking noise per image coordinate, px.

    Residuals of degree-5 polynomials in time fitted to blocks of 11 consecutive found frames
    (about a third of a swing period at 30 fps, where the motion's own curvature leaves
    below 0.05 px on a 100 px swing), scaled for the fitted degrees of freedom; the median
    over blocks (robust to a glitch). None with fewer than 3 blocks.
    """
    n, deg = 11, 5
    blocks = []
    for i0 in range(0, t.size - n + 1, n):
        tt = t[i0 : i0 + n] - t[i0 + n // 2]
        if tt[-1] - tt[0] > 1.5 * (n - 1) * float(np.median(np.diff(t))):
            continue  # a gap inside the block
        A = np.vander(tt / max(abs(tt[0]), abs(tt[-1]), 1e-9), deg + 1)
        for c in (u, v):
            _coef, res, *_ = np.linalg.lstsq(A, c[i0 : i0 + n], rcond=None)
            if res.size:
                blocks.append(math.sqrt(float(res[0]) / (n - deg - 1)))
    if len(blocks) < 6:
        return None
    return float(np.median(blocks))


def _parse_colour_sample(
    reader: VideoReader, roi, seconds: float = AUTO_SECONDS
) -> list[NDArray[np.uint8]]:
    """Reduced frames spread over the first ``seconds`` of the range, for the colour choice."""
    frames = []
    t0 = None
    every = max(1, round(seconds * max(reader.nominal_fps, 1.0) / AUTO_SAMPLES))
    for i, (t, frame) in enumerate(reader):
        t0 = t if t0 is None else t0
        if t - t0 > seconds:
            break
        if i % every == 0 and len(frames) < AUTO_SAMPLES:
            frames.append(reduced(frame, roi))
    return frames


def track_video(
    reader: VideoReader,
    pixel_map: PixelMap,
    *,
    colour: ColourModel | None = None,
    roi: tuple[int, int, int, int] | None = None,
) -> TrackResult:
    """Track the bob through ``reader``'s frames (module docstring).

    Parameters
    ----------
    reader : VideoReader
        The clip (its ``start``/``end`` choose the frames).
    pixel_map : PixelMap
        Pixels -> plane coordinates (:func:`swingspring_mj.video.pixel_map`).
    colour : ColourModel, optional
        The bob's colour (default: chosen automatically from the first seconds).
    roi : (x, y, w, h), optional
        Only this rectangle of each frame is searched, px.

    Raises
    ------
    InputError
        No moving bob to choose, or the bob found in no frame.
    """
    if roi is not None:
        x, y, w, h = roi
        if x < 0 or y < 0 or w < 4 or h < 4 or x + w > reader.width or y + h > reader.height:
            raise InputError(
                f"roi = {x},{y},{w},{h} is not inside the {reader.width}x{reader.height} px "
                "frame (X,Y of its top-left corner, W,H its size, at least 4 px)",
                parameter="roi",
            )
    if colour is None:
        try:
            colour = choose_colour(_parse_colour_sample(reader, roi))
        except InputError as short_error:
            # a motion that starts as a bounce (the paper's) hardly moves the bob across the
            # picture of a floor camera in its first seconds: look again over the first minute
            # (a clip of a few seconds has nothing more to show: its own error stands)
            frames = _parse_colour_sample(reader, roi, AUTO_SECONDS_LONG)
            if len(frames) < AUTO_SAMPLES // 2:
                raise short_error from None
            colour = choose_colour(frames, True)
    det = BobDetector(colour, reader.width, reader.height, roi)
    rows: list[tuple[float, float, float, float, int]] = []
    rejected = missing = 0
    read = 0
    for t, frame in reader:
        d = det.detect(t, frame)
        if d is None:
            missing += 1
        elif not d.accepted:
            rejected += 1
        else:
            rows.append((t, d.u, d.v, d.quality, read))
        read += 1
    arr = np.array(rows, float).reshape(-1, 5)
    video = {
        "path": str(reader.path),
        "width": reader.width,
        "height": reader.height,
        "codec": reader.codec,
        "nominal_fps": reader.nominal_fps,
        "start_s": reader.start,
        "end_s": reader.end,
    }
    warn: list[str] = list(pixel_map.warnings)
    if arr.shape[0] == 0:
        covered = (
            f", in {det.background_frames} of them the colour covers most of the image (the "
            "background, not the bob)"
            if det.background_frames
            else ""
        )
        raise InputError(
            f"the bob was found in none of the {read} frames (colour RGB "
            f"{','.join(map(str, colour.bgr[::-1]))}, {colour.source}; {missing} frames without "
            f"a region of that colour{covered}, {rejected} with one of the wrong size or "
            "shape): give --bob-color R,G,B of the bob and --roi X,Y,W,H around its swing",
            parameter="bob_color",
        )
    found = arr.shape[0]
    if found < MIN_FOUND_FRACTION * read:
        warn.append(
            f"the bob was found in only {found} of {read} frames ({100 * found / read:.0f} %; "
            f"{missing} without it, {rejected} rejected by size, roundness or contrast): the "
            "measurement sees large gaps; check --bob-color and --roi"
        )
    xy = pixel_map.to_world(arr[:, 1:3])
    return TrackResult(
        t=arr[:, 0],
        u=arr[:, 1],
        v=arr[:, 2],
        x=xy[:, 0],
        y=xy[:, 1],
        quality=arr[:, 3],
        frame_index=arr[:, 4].astype(np.int64),
        frames_read=read,
        frames_rejected=rejected,
        frames_missing=missing,
        colour=colour,
        pixel_map=pixel_map,
        frame_times=reader.times.stats(),
        video=video,
        warnings=warn,
    )
