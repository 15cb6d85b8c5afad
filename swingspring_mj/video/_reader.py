"""Reading a video one frame at a time, with the container's timestamps.

OpenCV's FFmpeg backend (``opencv-python-headless``, the ``track`` extra) decodes the frames;
only the current frame is held, so memory does not grow with the clip. Each frame's time is
``CAP_PROP_POS_MSEC`` read after the frame is decoded: in the FFmpeg backend that is the
frame's presentation timestamp (its ``best_effort_timestamp`` in the stream's time base,
measured from the first frame), not ``index / fps``, so a phone's variable frame rate is
kept. (PyAV's ``frame.pts * time_base`` gives the same numbers; OpenCV was chosen because the
tracker needs it anyway, so one package does both.) The times are checked to increase: a
frame whose time is not after the previous one is skipped and counted; a clip with no usable
timestamps is refused.

A file that cannot be opened is diagnosed from its first bytes and its container header:
not a video at all, a truncated MP4/MOV (no ``moov`` atom), a container without video frames,
or a video stream whose codec this build cannot decode (named by its four-character code).
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._io import check_input_file

__all__ = ["MAX_VIDEO_BYTES", "FrameTimes", "VideoReader", "import_cv2"]

#: Largest video file accepted (a 10-minute 4K phone clip is about 3 GiB).
MAX_VIDEO_BYTES = 64 * 2**30
#: A clip whose timestamps step back or repeat more often than this fraction is refused.
MAX_BAD_TIMESTAMP_FRACTION = 0.05


def import_cv2():
    """OpenCV, quiet (its log lines would break the one-line errors), or a clear error."""
    try:
        import cv2
    except ImportError:
        raise InputError(
            "reading video needs OpenCV: pip install opencv-python-headless (or the project's "
            "'track' extra: pip install -e '.[track]')"
        ) from None
    try:
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
    except AttributeError:  # pragma: no cover - very old OpenCV
        pass
    return cv2


_MAGIC = (
    (b"RIFF", 8, b"AVI ", "AVI"),
    (b"\x1a\x45\xdf\xa3", None, None, "Matroska/WebM (MKV)"),
)


def _container(head: bytes) -> str | None:
    """The container named by a file's first bytes, or None."""
    if len(head) >= 8 and head[4:8] in (b"ftyp", b"moov", b"mdat", b"wide", b"free", b"skip"):
        return "MP4/MOV"
    for magic, off, second, name in _MAGIC:
        if head.startswith(magic) and (off is None or head[off : off + 4] == second):
            return name
    return None


def _mp4_atoms(path: Path) -> dict[str, bytes]:
    """Top-level atoms of an MP4/MOV: name -> payload (``moov`` only, up to 64 MiB)."""
    out: dict[str, bytes] = {}
    size = path.stat().st_size
    with open(path, "rb") as fh:
        pos = 0
        while pos + 8 <= size:
            fh.seek(pos)
            hdr = fh.read(16)
            n, name = int.from_bytes(hdr[:4], "big"), hdr[4:8].decode("latin-1")
            head = 8
            if n == 1:
                n, head = int.from_bytes(hdr[8:16], "big"), 16
            elif n == 0:
                n = size - pos
            if n < head:
                break
            if name == "moov" and n <= 64 * 2**20:
                fh.seek(pos + head)
                out[name] = fh.read(n - head)
            else:
                out.setdefault(name, b"")
            pos += n
    return out


def _diagnose(path: Path) -> str:
    """Why OpenCV could not open ``path`` as a video (one clause, with the fix)."""
    with open(path, "rb") as fh:
        head = fh.read(64)
    kind = _container(head)
    if kind is None:
        return (
            f"{str(path)!r} is not a video: it starts with no MP4/MOV, AVI or MKV header; give "
            "the camera's video file (MP4, MOV, AVI or MKV)"
        )
    if kind == "MP4/MOV":
        atoms = _mp4_atoms(path)
        if "moov" not in atoms:
            return (
                f"{str(path)!r} is a truncated MP4/MOV: it has no 'moov' index (the recording "
                "was cut off or is still being written); copy the file again from the camera"
            )
        moov = atoms["moov"]
        if b"vide" not in moov:
            return f"{str(path)!r} holds no video stream (zero frames): give a clip with video"
        i = moov.find(b"stsz")
        if i >= 0 and int.from_bytes(moov[i + 12 : i + 16], "big") == 0:
            return f"{str(path)!r} has a video stream with zero frames: give a clip with frames"
        i = moov.find(b"stsd")
        codec = moov[i + 16 : i + 20].decode("latin-1") if i >= 0 else "?"
        return _codec_message(path, kind, codec)
    codec = "?"
    if kind == "AVI":
        with open(path, "rb") as fh:
            data = fh.read(1 << 16)
        i = data.find(b"vids")
        if i >= 0:
            codec = data[i + 4 : i + 8].decode("latin-1")
    return _codec_message(path, kind, codec)


def _codec_message(path: Path, kind: str, codec: str) -> str:
    named = f" {codec!r}" if codec.strip("?\x00 ") else ""
    return (
        f"{str(path)!r} is an {kind} file whose video codec{named} cannot be decoded by this "
        "OpenCV build; re-encode it to H.264 (e.g. ffmpeg -i IN -c:v libx264 OUT.mp4)"
    )


@dataclass
class FrameTimes:
    """What the reader saw of the clip's timing (s) and its frames."""

    read: int = 0  # frames decoded in [start, end]
    skipped_timestamps: int = 0  # frames whose time did not increase (left out)
    intervals: list[float] = field(default_factory=list)

    def stats(self) -> dict[str, float | int | None]:
        """Frame-rate statistics: mean and median rate (1/s), interval min/max/std (s)."""
        d = np.asarray(self.intervals)
        if d.size == 0:
            return {
                "fps_mean": None,
                "fps_median": None,
                "interval_min_s": None,
                "interval_max_s": None,
                "interval_std_s": None,
                "non_increasing_timestamps": self.skipped_timestamps,
            }
        return {
            "fps_mean": float(1.0 / d.mean()),
            "fps_median": float(1.0 / np.median(d)),
            "interval_min_s": float(d.min()),
            "interval_max_s": float(d.max()),
            "interval_std_s": float(d.std()),
            "non_increasing_timestamps": self.skipped_timestamps,
        }


class VideoReader:
    """Frames of a video file, one at a time, with their container timestamps.

    Parameters
    ----------
    path : str or path-like
        MP4, MOV, AVI or MKV (anything OpenCV's FFmpeg backend decodes).
    start, end : float, optional
        Only frames with ``start <= t <= end`` (s, the container's time) are yielded.
    threads : int, optional
        Decoder threads (default: OpenCV's choice; 1 for a one-core benchmark).

    Iterating yields ``(t, frame)``: ``t`` in s, ``frame`` a ``(h, w, 3)`` BGR ``uint8``
    array that is reused by the next frame (copy it to keep it).
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        start: float | None = None,
        end: float | None = None,
        threads: int | None = None,
    ) -> None:
        self.path = check_input_file(path, "video file", MAX_VIDEO_BYTES)
        if start is not None and not (math.isfinite(start) and start >= 0):
            raise InputError(f"start = {start!r} s: give a time >= 0", parameter="start")
        if end is not None and not math.isfinite(end):
            raise InputError(f"end = {end!r} s: give a finite time", parameter="end")
        if end is not None and end <= (start or 0.0):
            # an end at or before t = 0 (no --start) leaves no frame, like one before --start
            raise InputError(
                f"end = {end:g} s is not after start = {start or 0.0:g} s: give an end after "
                "the start",
                parameter="end",
            )
        self.start, self.end = start, end
        self.threads = threads
        self.cv2 = import_cv2()
        cap = self._open()
        self.width = int(cap.get(self.cv2.CAP_PROP_FRAME_WIDTH))
        self.height = int(cap.get(self.cv2.CAP_PROP_FRAME_HEIGHT))
        self.nominal_fps = float(cap.get(self.cv2.CAP_PROP_FPS))
        self.frame_count = int(cap.get(self.cv2.CAP_PROP_FRAME_COUNT))
        fourcc = int(cap.get(self.cv2.CAP_PROP_FOURCC)) & 0xFFFFFFFF
        self.codec = fourcc.to_bytes(4, "little").decode("latin-1").strip("\x00")
        cap.release()
        self.times = FrameTimes()

    def _open(self):
        cv2 = self.cv2
        params = [] if self.threads is None else [cv2.CAP_PROP_N_THREADS, int(self.threads)]
        cap = cv2.VideoCapture(str(self.path), cv2.CAP_FFMPEG, params)
        if not cap.isOpened():
            raise InputError(_diagnose(self.path))
        return cap

    @property
    def duration_s(self) -> float:
        """Nominal length (frame count / nominal rate), s; NaN when the container does not say."""
        if self.frame_count > 0 and self.nominal_fps > 0:
            return self.frame_count / self.nominal_fps
        return math.nan

    def __iter__(self) -> Iterator[tuple[float, NDArray[np.uint8]]]:
        cv2 = self.cv2
        cap = self._open()
        self.times = FrameTimes()
        prev = -math.inf
        decoded = 0
        frame = None
        try:
            while True:
                if not cap.grab():
                    break
                decoded += 1
                t = cap.get(cv2.CAP_PROP_POS_MSEC) / 1000.0
                if self.start is not None and t < self.start:
                    continue  # grabbed, never converted to BGR
                if self.end is not None and t > self.end:
                    break
                if not (t > prev):
                    self.times.skipped_timestamps += 1
                    self._check_timestamps()
                    continue
                ok, frame = cap.retrieve(frame)
                if not ok:
                    raise InputError(
                        f"{str(self.path)!r}: frame {decoded} (t = {t:.3f} s) could not be "
                        f"decoded (codec {self.codec!r}); re-encode the clip to H.264"
                    )
                if prev > -math.inf:
                    self.times.intervals.append(t - prev)
                prev = t
                self.times.read += 1
                yield t, frame
        finally:
            cap.release()
        if decoded == 0:
            raise InputError(
                f"{str(self.path)!r}: no frame could be decoded (codec {self.codec!r}; zero "
                "frames or an unsupported codec); re-encode the clip to H.264"
            )
        if self.times.read == 0:
            raise InputError(
                f"{str(self.path)!r}: no frame lies between start = {self.start or 0:g} s and "
                f"end = {self.end if self.end is not None else math.inf:g} s ({decoded} frames "
                f"decoded, up to t = {t:.3f} s); choose a range inside the clip",
                parameter="start",
            )

    def _check_timestamps(self) -> None:
        bad, n = self.times.skipped_timestamps, self.times.read + self.times.skipped_timestamps
        if n >= 20 and bad > MAX_BAD_TIMESTAMP_FRACTION * n:
            raise InputError(
                f"{str(self.path)!r}: {bad} of the first {n} frames have a timestamp that is not "
                "after the previous frame's; the container's frame times are unusable "
                "(re-mux the clip, e.g. ffmpeg -i IN -c copy OUT.mkv)"
            )
