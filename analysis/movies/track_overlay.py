"""The ``swingspring track --overlay`` movie: the video with the detected centre, the fitted
swing plane and its azimuth drawn on every frame (in the harness, beside the other movies: it
uses their writer).

The swing plane is the measurement's windowed ellipse (``series_azimuth_deg`` at
``series_t``, centred on the estimated rest position, half-length the swing envelope),
mapped back into the image through the inverse pixel map (distortion included). Without a
measurement (a clip too short for one) only the centre and its trail are drawn. H.264 through
the project's movie writer (atomic; odd frame sizes are padded by one pixel).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from swingspring_mj.analysis.movies._video import check_movie_request, open_video_writer
from swingspring_mj.video._reader import VideoReader
from swingspring_mj.video._track import TrackResult

__all__ = ["write_overlay"]

_TRAIL = 45  # detections in the trail


def write_overlay(
    reader: VideoReader,
    path: str | Path,
    track: TrackResult,
    measurement=None,
    *,
    force: bool = False,
) -> int:
    """Write the overlay movie to ``path`` (``.mp4``); returns the frames written."""
    import cv2

    w, h = reader.width + reader.width % 2, reader.height + reader.height % 2
    request = check_movie_request(path, width=w, height=h, force=force)
    fps = track.frame_times.get("fps_median") or reader.nominal_fps or 30.0
    by_frame = {int(i): k for k, i in enumerate(track.frame_index)}
    pm = track.pixel_map
    series = None
    if measurement is not None and len(getattr(measurement, "series_t", ())) >= 2:
        az = np.radians(np.asarray(measurement.series_azimuth_deg, float))
        ok = np.isfinite(az)
        if ok.sum() >= 2:
            env_t = np.asarray(measurement.envelope_t, float)
            env = np.asarray(measurement.envelope_m, float)
            series = (np.asarray(measurement.series_t, float)[ok], az[ok], env_t, env)
            centre = np.asarray(measurement.centre_m[:2], float)
    written = 0
    colour = (255, 255, 0)
    with open_video_writer(request, fps) as sink:
        for i, (t, frame) in enumerate(reader):
            img = frame
            if (w, h) != (frame.shape[1], frame.shape[0]):
                img = cv2.copyMakeBorder(
                    frame, 0, h - frame.shape[0], 0, w - frame.shape[1], cv2.BORDER_REPLICATE
                )
            else:
                img = frame.copy()
            k = by_frame.get(i)
            lo = k if k is not None else int(np.searchsorted(track.frame_index, i))
            trail = np.column_stack([track.u, track.v])[max(0, lo - _TRAIL) : lo + 1]
            if len(trail) >= 2:
                cv2.polylines(
                    img,
                    [np.round(trail * 4).astype(np.int32)],
                    False,
                    (0, 200, 255),
                    1,
                    cv2.LINE_AA,
                    2,
                )
            if k is not None:
                c = (round(track.u[k] * 4), round(track.v[k] * 4))
                cv2.drawMarker(img, (c[0] // 4, c[1] // 4), colour, cv2.MARKER_CROSS, 15, 1)
            text = f"t = {t:8.3f} s"
            if series is not None:
                st, az, env_t, env = series
                if st[0] <= t <= st[-1]:
                    theta = float(np.interp(t, st, az))
                    half = float(np.interp(t, env_t, env))
                    d = half * np.array([math.cos(theta), math.sin(theta)])
                    ends = pm.to_image(np.vstack([centre - d, centre, centre + d]))
                    if np.all(np.isfinite(ends)):
                        p = np.round(ends * 4).astype(np.int32)
                        cv2.line(img, tuple(p[0]), tuple(p[2]), (60, 255, 60), 2, cv2.LINE_AA, 2)
                    text += f"   swing plane azimuth {math.degrees(theta):7.2f} deg"
            cv2.putText(
                img, text, (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA
            )
            sink.write(img[:, :, ::-1])  # the writer takes RGB
            written += 1
    return written
