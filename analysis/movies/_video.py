"""Shared movie machinery: request checks, frame timing, trajectory sampling, encoders.

Both movie commands (``render``, the MuJoCo scene; ``swing-plane``, the matplotlib top view)
turn a :class:`~swingspring_mj.Trajectory` into frames at the times ``k * speed / fps``
(simulated seconds) and stream them into an encoder:

- **MP4** (H.264, ``yuv420p``) through ``imageio-ffmpeg``, which ships its own ``ffmpeg``
  binary (no system ffmpeg needed); width and height must be even.
- **GIF** through Pillow (a dependency of matplotlib): one global 255-colour palette taken from
  a few frames spread over the movie, and every later frame stored as the rectangle that
  changed, with unchanged pixels transparent, so memory stays at one frame and the file small.
  GIF delays are whole hundredths of a second; they are distributed so that the average rate
  is exactly ``fps`` (at most 50 frames per second: browsers slow down faster GIFs).

Every check on the request (extension, size, rate, number of frames, existing file) runs
before any simulation or rendering. The movie is written through the project's one atomic
writer (:func:`swingspring_mj.core._io.atomic_path`): a failed or interrupted run leaves nothing.
Errors name the quantity at fault with ``parameter`` (``fps``, ``speed``, ``width``,
``height``, ``trail``, ``force``); the CLI adds its flag.
"""

from __future__ import annotations

import contextlib
import errno
import math
import os
import subprocess
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Protocol

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.analysis._progress import ProgressLine
from swingspring_mj.core._errors import InputError, SwingSpringError
from swingspring_mj.core._io import atomic_output, atomic_path, check_output_path
from swingspring_mj.core._trajectory import Trajectory
from swingspring_mj.core._validate import non_negative_finite, positive_finite

__all__ = [
    "DEFAULT_MOVIE_SECONDS",
    "MAX_FRAMES",
    "VIDEO_EXTENSIONS",
    "MovieRequest",
    "MovieTiming",
    "azimuth_series",
    "check_movie_request",
    "check_trail",
    "default_speed",
    "interpolate_state",
    "open_video_writer",
    "plan_timing",
    "trail_samples",
]

VIDEO_EXTENSIONS = (".mp4", ".gif")
DEFAULT_FPS = {".mp4": 30.0, ".gif": 20.0}
MAX_FRAMES = 10_000
#: Frames no movie gets, even with ``force`` (14 h at 20 frames/s; more was a numpy
#: "Maximum allowed size exceeded" traceback, or days of rendering).
HARD_MAX_FRAMES = 1_000_000
"""A movie of more frames than this is refused unless ``force`` allows it."""
DEFAULT_MOVIE_SECONDS = 60.0
"""Without a ``speed`` it is the smallest 1-2-5 value that keeps the movie this short, s."""
MAX_SIDE = 4096
"""Largest accepted width or height, pixels."""
MAX_GIF_FPS = 50.0
"""GIF delays below 2/100 s are slowed down to 1/10 s by most browsers."""


# ----------------------------------------------------------------------------- request checks
@dataclass(frozen=True)
class MovieRequest:
    """A validated output request: where, what format, how big."""

    path: Path
    ext: str
    width: int
    height: int


def check_trail(trail: float) -> float:
    """The length of the fading trail of the bob, simulated s: zero (none) or positive."""
    return non_negative_finite(trail, "trail length", "s", parameter="trail")


def _check_side(value: int | None, name: str) -> None:
    """A frame width or height (``name``), pixels: a positive integer up to :data:`MAX_SIDE`."""
    if value is None:
        return
    if int(value) != value or value <= 0:
        raise InputError(
            f"frame {name} = {value!r} pixels: the frame size must be a positive integer",
            parameter=name,
        )
    if value > MAX_SIDE:
        raise InputError(
            f"frame {name} = {value} pixels: at most {MAX_SIDE} pixels", parameter=name
        )


def check_movie_request(
    out: str | os.PathLike, *, width: int, height: int | None, force: bool
) -> MovieRequest:
    """Validate the output file and frame size; raises :class:`SwingSpringError`.

    Checks the extension first (so a typo costs nothing), then the size (positive, at most
    :data:`MAX_SIDE`, even for MP4), the encoder's availability and finally the path
    (existing file without ``force``, missing or unwritable folder).
    """
    path = Path(out)
    ext = path.suffix.lower()
    if ext not in VIDEO_EXTENSIONS:
        raise InputError(
            f"output file {str(path)!r} has the extension {path.suffix or '(none)'!r}; movies "
            f"are written as {' or '.join(VIDEO_EXTENSIONS)} (chosen by the extension)",
            parameter="out",
        )
    _check_side(width, "width")
    _check_side(height, "height")
    if height is None:
        height = max(2, 2 * round(width * 9 / 32))
    width, height = int(width), int(height)
    if ext == ".mp4":
        if width % 2 or height % 2:
            raise InputError(
                f"MP4 (H.264, yuv420p) needs an even width and height; got {width}x{height}: "
                f"use e.g. {width + width % 2}x{height + height % 2} pixels",
                parameter="width" if width % 2 else "height",
            )
        _require_ffmpeg()
    else:
        _require_pillow()
    path = check_output_path(path, force=force, extensions=VIDEO_EXTENSIONS)
    return MovieRequest(path=path, ext=ext, width=width, height=height)


def _require_ffmpeg() -> None:
    try:
        import imageio_ffmpeg
    except ImportError:
        raise InputError(
            "MP4 output needs the imageio-ffmpeg package (it brings its own ffmpeg): "
            "pip install 'swingspring-mj[video]', or write a .gif"
        ) from None
    try:
        imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError as err:
        raise InputError(f"imageio-ffmpeg found no ffmpeg executable: {err}") from None


def _require_pillow() -> None:
    try:
        import PIL.GifImagePlugin  # noqa: F401
    except ImportError:
        raise InputError("GIF output needs Pillow: pip install pillow") from None


# ----------------------------------------------------------------------------- timing
_NICE = (1.0, 2.0, 5.0)


def default_speed(duration: float, movie_seconds: float = DEFAULT_MOVIE_SECONDS) -> float:
    """Smallest speed of the 1-2-5 series (1, 2, 5, 10, 20, ...) with ``duration / speed <=
    movie_seconds``; 1 (real time) for runs shorter than ``movie_seconds``."""
    need = duration / movie_seconds
    if need <= 1.0:
        return 1.0
    decade = 10.0 ** math.floor(math.log10(need))
    for base in (*_NICE, 10.0):
        if base * decade >= need * (1.0 - 1e-12):
            return base * decade
    return 10.0 * decade  # pragma: no cover


@dataclass(frozen=True)
class MovieTiming:
    """Frame times of a movie.

    Attributes
    ----------
    duration : float
        Simulated time covered, s.
    fps : float
        Movie frames per second.
    speed : float
        Simulated seconds per movie second.
    n_frames : int
        Frames at ``k * speed / fps`` for ``k = 0 .. n_frames - 1`` (the last not beyond
        ``duration``).
    """

    duration: float
    fps: float
    speed: float
    n_frames: int

    @property
    def frame_dt(self) -> float:
        """Simulated time between frames, s."""
        return self.speed / self.fps

    @property
    def times(self) -> NDArray[np.float64]:
        """Simulated time of every frame, s, shape (n_frames,)."""
        return np.arange(self.n_frames, dtype=float) * self.frame_dt

    @property
    def movie_seconds(self) -> float:
        """Length of the movie, s."""
        return self.n_frames / self.fps


def plan_timing(
    duration: float,
    *,
    ext: str,
    fps: float | None,
    speed: float | None,
    force: bool,
    max_frames: int = MAX_FRAMES,
) -> MovieTiming:
    """Validate rate and speed and count the frames; refuses more than ``max_frames``.

    Parameters
    ----------
    duration : float
        Simulated time, s (validated by the caller or here: positive and finite).
    ext : str
        ``".mp4"`` or ``".gif"`` (sets the default rate and the GIF limit).
    fps, speed : float or None
        Movie rate and simulated seconds per movie second; ``None`` for the defaults.
    force : bool
        Allow more than ``max_frames`` frames.

    Raises
    ------
    SwingSpringError
        With ``parameter`` ``"duration"``, ``"fps"`` or ``"speed"``.
    """
    duration = positive_finite(duration, "duration", "s", parameter="duration")
    if fps is not None:
        fps = positive_finite(fps, "frame rate", "frames/s", parameter="fps")
    else:
        fps = DEFAULT_FPS[ext]
    if ext == ".gif" and fps > MAX_GIF_FPS:
        raise InputError(
            f"frame rate = {fps:g} frames/s: a GIF plays at most {MAX_GIF_FPS:g} frames per "
            "second (its delays are whole hundredths of a second and browsers slow down shorter "
            f"ones); use {MAX_GIF_FPS:g} or less, or write an .mp4",
            parameter="fps",
        )
    if speed is not None:
        speed = positive_finite(speed, "speed", "simulated s per movie s", parameter="speed")
    else:
        speed = default_speed(duration)
    frames = duration * fps / speed * (1.0 + 1e-12)
    if frames >= HARD_MAX_FRAMES:
        raise InputError(
            f"{duration:g} s at speed {speed:g} (simulated s per movie s) and {fps:g} frames/s "
            f"makes {frames:.3g} frames ({frames / fps:.3g} s of movie), more than "
            f"{HARD_MAX_FRAMES:,} even with force: raise the speed to at least "
            f"{duration * fps / (HARD_MAX_FRAMES - 1):.3g} or lower the frame rate",
            parameter="speed",
        )
    n_frames = math.floor(frames) + 1
    if n_frames > max_frames and not force:
        raise InputError(
            f"{duration:g} s at speed {speed:g} (simulated s per movie s) and {fps:g} frames/s "
            f"makes {n_frames:,} frames ({n_frames / fps:.0f} s of movie), more than "
            f"{max_frames:,}: lower the frame rate, allow that many frames explicitly (force), "
            f"or raise the speed to at least {duration * fps / (max_frames - 1):.3g}",
            parameter="speed",
        )
    return MovieTiming(duration=duration, fps=fps, speed=speed, n_frames=n_frames)


# ----------------------------------------------------------------------------- sampling
def interpolate_state(
    traj: Trajectory, times: NDArray[np.float64] | float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Position and velocity at arbitrary times by cubic Hermite interpolation of the samples.

    The samples carry both position and velocity, so the interpolant matches both at every
    sample; its error is at most ``h^4 max|x''''| / 384`` (for the paper's case at 0.05 s
    sampling, < 1e-6 m against a 1 cm swing). Times outside ``[t0, t_end]`` are clipped.

    Returns
    -------
    pos, vel : ndarray, shape (..., 3)
        m and m/s.
    """
    t = traj.t
    tq = np.clip(np.asarray(times, dtype=float), t[0], t[-1])
    i = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, t.size - 2)
    h = (t[i + 1] - t[i])[..., None]
    s = ((tq - t[i])[..., None]) / h
    p0, p1 = traj.pos[i], traj.pos[i + 1]
    m0, m1 = traj.vel[i] * h, traj.vel[i + 1] * h
    s2, s3 = s * s, s * s * s
    pos = (
        (2 * s3 - 3 * s2 + 1) * p0
        + (s3 - 2 * s2 + s) * m0
        + (-2 * s3 + 3 * s2) * p1
        + (s3 - s2) * m1
    )
    vel = ((6 * s2 - 6 * s) * p0 + (3 * s2 - 4 * s + 1) * m0 + (6 * s - 6 * s2) * p1) / h + (
        (3 * s2 - 2 * s) * m1
    ) / h
    return pos, vel


def trail_samples(
    traj: Trajectory, t: float, length: float, *, max_points: int = 1500
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Times and positions of the trail ending at ``t``: the last ``length`` seconds.

    The points are evenly spaced, interpolated with :func:`interpolate_state` at the finer of
    the sampling interval and 1/40 of a pendular period (so a coarse ``sample_dt`` still
    gives a smooth curve), at most ``max_points``; the last point is the position at ``t``.
    ``None`` for a zero length or at ``t = t0``.

    Returns
    -------
    times : ndarray, shape (k,)
        s, increasing, ``times[-1] = t``.
    pos : ndarray, shape (k, 3)
        m, paper coordinates.
    """
    t0 = max(float(traj.t[0]), t - length)
    if length <= 0.0 or t <= t0:
        return None
    sample_dt = float(traj.t[1] - traj.t[0]) if traj.n > 1 else length
    step = min(sample_dt, traj.params.period_R / 40.0)
    n = min(max_points, math.ceil((t - t0) / step) + 1)
    times = np.linspace(t0, t, max(n, 2))
    pos, _ = interpolate_state(traj, times)
    return times, pos


@dataclass(frozen=True)
class AzimuthSeries:
    """The swing plane's azimuth and semi-axes over a run, ready to interpolate.

    Attributes
    ----------
    t : ndarray, shape (k,)
        Times, s.
    azimuth_rad : ndarray, shape (k,)
        Major-axis azimuth from +x towards +y, rad, unwrapped (continuous) in time.
    semi_major, semi_minor : ndarray, shape (k,)
        Semi-axes of the ellipse, m.
    source : str
        ``"conic fit"`` (three-point conic fit of the sampled ``x, y``, any engine) or
        ``"envelopes"`` (instantaneous ellipse of the modulation envelopes).
    """

    t: NDArray[np.float64]
    azimuth_rad: NDArray[np.float64]
    semi_major: NDArray[np.float64]
    semi_minor: NDArray[np.float64]
    source: str

    def at(self, times: NDArray[np.float64] | float) -> tuple[NDArray, NDArray, NDArray]:
        """``(azimuth_rad, semi_major, semi_minor)`` interpolated linearly at ``times``."""
        return (
            np.interp(times, self.t, self.azimuth_rad),
            np.interp(times, self.t, self.semi_major),
            np.interp(times, self.t, self.semi_minor),
        )


def azimuth_series(traj: Trajectory, *, prefer_envelopes: bool = False) -> AzimuthSeries | None:
    """The azimuth of the swing plane, measured once over the whole run.

    By default from the three-point conic fit of ``x, y`` (the same azimuth
    :func:`~swingspring_mj.measure_precession` uses, for every engine); with
    ``prefer_envelopes`` and an engine that carries envelopes, from their instantaneous
    ellipse. ``None`` when there is no horizontal motion (no swing plane exists).
    """
    from swingspring_mj.measure._conic import conic_fit
    from swingspring_mj.measure._ellipse import instantaneous_ellipse, unwrap_azimuth

    if prefer_envelopes and traj.envelopes is not None:
        ell = instantaneous_ellipse(traj.envelopes[:, 0], traj.envelopes[:, 1])
        return AzimuthSeries(
            t=np.asarray(traj.t),
            azimuth_rad=unwrap_azimuth(ell.azimuth_rad),
            semi_major=np.asarray(ell.semi_major),
            semi_minor=np.asarray(ell.semi_minor),
            source="envelopes",
        )
    try:
        fit = conic_fit(traj.t, traj.x, traj.y, omega_R=traj.params.omega_R)
    except SwingSpringError:
        return None
    return AzimuthSeries(
        t=fit.t,
        azimuth_rad=fit.azimuth_rad,
        semi_major=fit.semi_major,
        semi_minor=fit.semi_minor,
        source="conic fit",
    )


# ----------------------------------------------------------------------------- encoders
class FrameSink(Protocol):
    def write(self, frame: NDArray[np.uint8]) -> None: ...


class _Mp4Encoder:
    """H.264 through imageio-ffmpeg's bundled ffmpeg (frames piped, encoded in parallel)."""

    def __init__(self, path: Path, width: int, height: int, fps: float, crf: int = 20) -> None:
        import imageio_ffmpeg

        self._size = (width, height)
        self._gen = imageio_ffmpeg.write_frames(
            str(path),
            (width, height),
            fps=fps,
            codec="libx264",
            pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p",
            quality=None,
            macro_block_size=1,  # sizes are checked even; never let ffmpeg rescale
            ffmpeg_log_level="error",
            output_params=["-crf", str(int(crf)), "-preset", "medium", "-movflags", "+faststart"],
        )
        self._gen.send(None)
        self._folder = path.parent
        # imageio-ffmpeg ignores ffmpeg's exit status (a full disk gave a truncated movie and
        # "wrote"): keep its process, suspended in the generator, to check the status
        frame = self._gen.gi_frame
        proc = frame.f_locals.get("p") if frame is not None else None
        self._proc: subprocess.Popen | None = proc if isinstance(proc, subprocess.Popen) else None

    def write(self, frame: NDArray[np.uint8]) -> None:
        try:
            self._gen.send(np.ascontiguousarray(frame[:, :, :3], dtype=np.uint8))
        except OSError as err:  # ffmpeg has stopped (its pipe is closed): say why
            raise self._failure() from err

    def finish(self) -> None:
        self._gen.close()
        if self._proc is not None and self._proc.poll() not in (0, None):
            raise self._failure()

    def _failure(self) -> Exception:
        """The error for ffmpeg having stopped: a full disk as ``OSError(ENOSPC)``."""
        status = None
        if self._proc is not None:
            try:
                status = self._proc.wait(timeout=30)
            except subprocess.TimeoutExpired:  # pragma: no cover - ffmpeg hangs
                self._proc.kill()
        try:
            fs = os.statvfs(self._folder)
            full = (fs.f_bfree if os.geteuid() == 0 else fs.f_bavail) == 0
        except (OSError, AttributeError):
            full = False
        if full:  # the atomic writer words it with the movie's path and removes the temporary
            return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return InputError(
            f"ffmpeg could not encode the movie (exit status {status}; its message is above)"
        )

    def abort(self) -> None:
        with contextlib.suppress(Exception):
            self._gen.close()


class _GifEncoder:
    """Animated GIF streamed frame by frame, with one global palette and changed rectangles.

    The palette (255 colours; index 255 is the transparent "unchanged" index) comes from
    ``palette_frames`` (or the first frame). Frames are mapped to it without dithering, so a
    pixel that does not change keeps its index and is stored as transparent.
    """

    _TRANSPARENT = 255

    def __init__(
        self,
        fh: IO[bytes],
        width: int,
        height: int,
        fps: float,
        palette_frames: Sequence[NDArray[np.uint8]] | None,
    ) -> None:
        self._fh = fh
        self._size = (width, height)
        self._fps = fps
        self._palette_frames = palette_frames
        self._palette_img = None
        self._prev: NDArray[np.uint8] | None = None
        self._k = 0

    def _header(self) -> bytes:
        w, h = self._size
        return (
            b"GIF89a"
            + w.to_bytes(2, "little")
            + h.to_bytes(2, "little")
            + bytes([0xF7, 0, 0])  # global table of 256 colours, 8 bits, background 0
            + self._palette_bytes
            + b"!\xff\x0bNETSCAPE2.0\x03\x01\x00\x00\x00"  # loop forever
        )

    def _delay_cs(self) -> int:
        # whole hundredths, distributed so the average rate is exactly fps
        k = self._k
        return max(2, round(100 * (k + 1) / self._fps) - round(100 * k / self._fps))

    def write(self, frame: NDArray[np.uint8]) -> None:
        from PIL import GifImagePlugin, Image

        frame = np.ascontiguousarray(frame[:, :, :3], dtype=np.uint8)
        if self._palette_img is None:
            self._palette_img, self._palette_bytes = _global_palette(
                self._palette_frames or [frame]
            )
            self._fh.write(self._header())
        idx = np.asarray(
            Image.fromarray(frame).quantize(palette=self._palette_img, dither=Image.Dither.NONE)
        ).copy()
        idx[idx == self._TRANSPARENT] = 0  # same colour; keep 255 for "unchanged"
        params: dict[str, Any] = {"duration": 10 * self._delay_cs(), "disposal": 1}
        if self._prev is None:
            x0, y0, sub = 0, 0, idx
        else:
            x0, y0, sub = _changed_rectangle(idx, self._prev, self._TRANSPARENT)
            params["transparency"] = self._TRANSPARENT
        self._prev = idx
        im = Image.frombytes("P", (sub.shape[1], sub.shape[0]), np.ascontiguousarray(sub).tobytes())
        for chunk in GifImagePlugin.getdata(im, offset=(int(x0), int(y0)), **params):
            self._fh.write(chunk)
        self._k += 1

    def finish(self) -> None:
        if self._palette_img is None:
            raise InputError("no frame was written to the GIF")
        self._fh.write(b";")

    def abort(self) -> None:
        pass


def _global_palette(frames: Sequence[NDArray[np.uint8]]) -> tuple[Any, bytes]:
    """A 256-entry palette (a ``P`` image and its RGB bytes) of 255 median-cut colours of
    ``frames``; index 255 duplicates colour 0 and is left for the transparent index."""
    from PIL import Image

    sample = np.concatenate([np.asarray(f)[::2, ::2, :3] for f in frames], axis=0)
    quant = Image.fromarray(np.ascontiguousarray(sample)).quantize(
        colors=255, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE
    )
    pal = list(quant.getpalette() or [])[: 3 * 255]
    pal += pal[:3] * ((3 * 255 - len(pal)) // 3)  # pad to 255 colours with colour 0
    # index 255 duplicates colour 0, so the nearest-colour search never picks it first
    pal += pal[:3]
    img = Image.new("P", (1, 1))
    img.putpalette(pal)
    return img, bytes(pal)


def _changed_rectangle(
    idx: NDArray[np.uint8], prev: NDArray[np.uint8], transparent: int
) -> tuple[int, int, NDArray[np.uint8]]:
    """``(x0, y0, sub)``: the smallest rectangle of palette indices ``idx`` that differs from
    ``prev``, unchanged pixels in it set to ``transparent`` (one transparent pixel if nothing
    changed)."""
    changed = idx != prev
    rows = np.flatnonzero(changed.any(axis=1))
    cols = np.flatnonzero(changed.any(axis=0))
    if rows.size == 0:
        return 0, 0, np.full((1, 1), transparent, dtype=np.uint8)
    y0, y1, x0, x1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
    sub = idx[y0:y1, x0:x1].copy()
    sub[~changed[y0:y1, x0:x1]] = transparent
    return int(x0), int(y0), sub


@contextlib.contextmanager
def open_video_writer(
    request: MovieRequest,
    fps: float,
    *,
    palette_frames: Callable[[], Sequence[NDArray[np.uint8]]] | None = None,
    crf: int = 20,
) -> Iterator[FrameSink]:
    """Encode frames into ``request.path`` atomically; yields an object with ``write(frame)``.

    Frames are ``(height, width, 3)`` (or 4, alpha ignored) ``uint8`` arrays. The movie is
    written through :func:`~swingspring_mj.core._io.atomic_path` and becomes
    ``request.path`` only when the ``with`` block ends without an exception.

    Parameters
    ----------
    request : MovieRequest
        From :func:`check_movie_request`.
    fps : float
        Frames per second.
    palette_frames : callable, optional
        GIF only: returns a few representative frames to build the global palette from
        (called once, before the first frame is encoded); default the first frame.
    crf : int
        MP4 only: x264's constant rate factor, 0 (best) .. 51 (worst); 20 by default.
    """
    with contextlib.ExitStack() as stack:
        encoder: _Mp4Encoder | _GifEncoder
        if request.ext == ".mp4":
            # ffmpeg writes to a file name and picks the container by its extension
            tmp = stack.enter_context(atomic_path(request.path, keep_suffix=True))
            encoder = _Mp4Encoder(tmp, request.width, request.height, fps, crf)
        else:
            fh = stack.enter_context(atomic_output(request.path, "wb"))
            frames = palette_frames() if palette_frames is not None else None
            encoder = _GifEncoder(fh, request.width, request.height, fps, frames)
        try:
            yield _CheckedSink(encoder, request.width, request.height)
            encoder.finish()
        except BaseException:
            encoder.abort()
            raise


class _CheckedSink:
    """Passes frames on after checking their shape (a wrong size would corrupt the stream)."""

    def __init__(self, encoder: _Mp4Encoder | _GifEncoder, width: int, height: int) -> None:
        self._encoder = encoder
        self._shape = (height, width)
        self.frames = 0

    def write(self, frame: NDArray[np.uint8]) -> None:
        if frame.shape[:2] != self._shape or frame.ndim != 3 or frame.shape[2] not in (3, 4):
            raise InputError(
                f"internal error: frame of shape {frame.shape} for a {self._shape[1]}x"
                f"{self._shape[0]} movie"
            )
        self._encoder.write(frame)
        self.frames += 1


def encode_frames(
    frame: Callable[[float], NDArray[np.uint8]],
    times: NDArray[np.float64],
    request: MovieRequest,
    fps: float,
    *,
    label: str,
    progress: bool | None = None,
) -> dict[str, float]:
    """Draw ``frame(t)`` at every movie time ``t`` (s) and encode it into ``request``.

    The GIF palette is taken from four frames spread over the movie. Returns the frame count,
    the wall time of drawing plus encoding (s) and the frames per second.
    """

    def palette_frames():
        picks = np.unique(np.linspace(0, times.size - 1, 4).round().astype(int))
        return [frame(times[k]) for k in picks]

    start = time.perf_counter()
    with (
        open_video_writer(request, fps, palette_frames=palette_frames) as sink,
        ProgressLine(
            times.size, f"{label} {request.path.name}", unit="frame", enabled=progress
        ) as bar,
    ):
        for tk in times:
            sink.write(frame(tk))
            bar.update()
    wall = time.perf_counter() - start
    return {
        "frames": float(times.size),
        "wall_s": wall,
        "fps": times.size / wall if wall > 0 else float("nan"),
    }
