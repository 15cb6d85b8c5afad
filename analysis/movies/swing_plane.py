"""Animated top view of the swing plane: ``swingspring swing-plane``.

A matplotlib movie of the horizontal projection of any engine's run, drawn headlessly: the
figure is a plain :class:`matplotlib.figure.Figure` on an Agg canvas (no pyplot, no GUI
backend, no ``FuncAnimation``). The static parts (axes, ticks, labels) are drawn once; every
frame restores that background and draws only the moving artists (blitting), then the canvas
buffer goes to the encoder of :mod:`swingspring_mj.analysis.movies._video`.

Left panel, the horizontal plane (mm): the recent path of the bob (fading with age), the
instantaneous ellipse at the frame time and its major axis (the azimuth, a double arrow: the
axis is defined modulo 180 degrees), and the bob. The ellipse comes from the modulation
envelopes when the engine carries them (``modulation``, ``closed-form``: the instantaneous
ellipse of paper eq. InstEll) and otherwise from the three-point conic fit of the sampled
``x, y`` (the azimuth :func:`~swingspring_mj.measure_precession` uses). Right panel: the
unwrapped azimuth against time, growing as the movie plays; when the run spans enough
modulation cycles, each measured plateau is marked once it has been passed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.analysis.movies._video import (
    AzimuthSeries,
    MovieTiming,
    azimuth_series,
    check_trail,
    encode_frames,
    interpolate_state,
    trail_samples,
)
from swingspring_mj.core._errors import InputError, SwingSpringError
from swingspring_mj.core._state import InitialState
from swingspring_mj.core._trajectory import Trajectory

__all__ = ["SwingPlaneAnimator", "check_swing_plane_state", "render_swing_plane"]

_PATH_RGB = (0.85, 0.33, 0.1)
_ELLIPSE_RGB = (0.12, 0.47, 0.71)
_AXIS_RGB = (0.17, 0.63, 0.17)
_ELLIPSE_POINTS = 121
_ELLIPSE_STYLE = {"color": _ELLIPSE_RGB, "lw": 0.9, "ls": (0, (4, 2))}


def check_swing_plane_state(state: InitialState) -> None:
    """Refuse an initial state without horizontal displacement or velocity: its motion stays a
    vertical bounce and has no swing plane (checked before any simulation)."""
    if not any(state.pos[:2]) and not any(state.vel[:2]):
        raise InputError(
            f"the initial state {(*state.pos, *state.vel)} has no horizontal displacement or "
            "velocity, so the motion stays a vertical bounce and there is no swing plane to "
            "draw; give x, y, vx or vy a non-zero value",
            parameter="state",
        )


@dataclass(frozen=True)
class _Layout:
    """The static figure: the plane (left, mm) and the azimuth against time (right)."""

    fig: object  # matplotlib.figure.Figure
    canvas: object  # FigureCanvasAgg
    plane: object  # Axes, x and y in mm
    azimuth: object  # Axes, t in s and azimuth in degrees
    dpi: float


def _layout(traj: Trajectory, series: AzimuthSeries, width: int, height: int) -> _Layout:
    """Figure, canvas and the two axes, sized ``width x height`` pixels, labelled and limited."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    dpi = height / 3.6
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    r_mm = 1e3 * float(np.max(np.hypot(traj.x, traj.y)))
    lim = 1.12 * r_mm
    # left: the plane, square; right: azimuth against time
    left_w = min(0.42, 0.78 * height / width)
    ax = fig.add_axes((0.1, 0.12, left_w, 0.78))
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.axhline(0.0, color="0.85", lw=0.6, zorder=0)
    ax.axvline(0.0, color="0.85", lw=0.6, zorder=0)
    ax.tick_params(labelsize="small")
    az_deg = np.degrees(series.azimuth_rad)
    x0 = 0.1 + left_w + 0.11
    ax2 = fig.add_axes((x0, 0.12, 0.97 - x0, 0.78))
    ax2.set_xlim(0.0, traj.duration)
    lo, hi = float(az_deg.min()), float(az_deg.max())
    pad = max(5.0, 0.06 * (hi - lo))
    ax2.set_ylim(lo - pad, hi + pad)
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel(f"azimuth (deg, {series.source})")
    ax2.grid(True, lw=0.4, color="0.9")
    ax2.tick_params(labelsize="small")
    fig.text(0.02, 0.955, f"swing plane, {traj.engine} engine", fontsize="medium", va="center")
    return _Layout(fig, canvas, ax, ax2, dpi)


def _add_legend(ax, trail: float) -> None:
    """The key of the plane's artists (static: drawn into the background)."""
    from matplotlib.lines import Line2D

    ax.legend(
        handles=[
            Line2D([], [], color=_PATH_RGB, lw=1.3, label=f"path, last {trail:g} s"),
            Line2D([], [], **_ELLIPSE_STYLE, label="ellipse"),
            Line2D([], [], color=_AXIS_RGB, lw=1.2, label="major axis"),
        ],
        loc="upper left",
        fontsize="x-small",
        frameon=False,
        handlelength=1.6,
        borderaxespad=0.2,
    )


class _PlaneArtists:
    """The moving parts of the plane: fading path, instantaneous ellipse, major axis, bob."""

    def __init__(self, ax, dpi: float, traj: Trajectory, trail: float) -> None:
        from matplotlib.collections import LineCollection
        from matplotlib.patches import FancyArrowPatch

        self.traj, self.trail = traj, trail
        self.path = LineCollection([], linewidths=1.3, capstyle="round")
        ax.add_collection(self.path)
        (self.ellipse,) = ax.plot([], [], **_ELLIPSE_STYLE)
        self.arrow = FancyArrowPatch(
            (0, 0),
            (1, 0),
            arrowstyle="<|-|>",
            mutation_scale=8 * dpi / 100,
            color=_AXIS_RGB,
            lw=1.2,
        )
        ax.add_patch(self.arrow)
        (self.bob,) = ax.plot([], [], "o", color=_PATH_RGB, ms=4.5 * dpi / 100 * 1.3)
        self._theta = np.linspace(0.0, 2.0 * math.pi, _ELLIPSE_POINTS)

    def update(self, t: float, az: float, a: float, b: float) -> None:
        """Pose at ``t`` (s) with the ellipse of azimuth ``az`` (rad) and semi-axes ``a, b`` (m)."""
        pos, _ = interpolate_state(self.traj, t)
        cur = 1e3 * pos[:2]
        got = trail_samples(self.traj, t, self.trail)
        if got is not None:
            times, path = got
            pts = 1e3 * path[:, :2]
            seg = np.stack([pts[:-1], pts[1:]], axis=1)
            ages = (t - times[1:]) / self.trail
            rgba = np.empty((seg.shape[0], 4))
            rgba[:, :3] = _PATH_RGB
            rgba[:, 3] = np.clip(1.0 - ages, 0.0, 1.0) ** 1.5
            self.path.set_segments(seg)
            self.path.set_color(rgba)
        else:
            self.path.set_segments([])
        c, s = math.cos(az), math.sin(az)
        ex = 1e3 * (a * np.cos(self._theta))
        ey = 1e3 * (b * np.sin(self._theta))
        self.ellipse.set_data(c * ex - s * ey, s * ex + c * ey)
        half = 1e3 * a * 1.08
        self.arrow.set_positions((-half * c, -half * s), (half * c, half * s))
        self.bob.set_data([cur[0]], [cur[1]])


class _AzimuthArtists:
    """The moving parts of the azimuth panel: the trace so far, now, passed plateaus, and the
    read-out of the azimuth and the last measured step."""

    def __init__(self, ax, dpi: float, series: AzimuthSeries, plateaus) -> None:
        (self.trace,) = ax.plot([], [], color=_AXIS_RGB, lw=1.0)
        (self.now,) = ax.plot([], [], "o", color=_AXIS_RGB, ms=3.5 * dpi / 100 * 1.3)
        (self.plateau_marks,) = ax.plot(
            [], [], "s", mfc="none", mec="0.3", ms=4 * dpi / 100 * 1.3, mew=0.8
        )
        self.readout = ax.text(
            0.03, 0.95, "", transform=ax.transAxes, va="top", fontsize="small", color="0.2"
        )
        self._t, self._deg = series.t, np.degrees(series.azimuth_rad)
        self._plateaus = plateaus

    def update(self, t: float, az_now: float) -> None:
        """Trace up to ``t`` (s) ending at ``az_now`` (deg)."""
        k = int(np.searchsorted(self._t, t, side="right"))
        self.trace.set_data(np.append(self._t[:k], t), np.append(self._deg[:k], az_now))
        self.now.set_data([t], [az_now])
        step_txt = ""
        if self._plateaus is not None:
            pt, pa = self._plateaus
            done = pt <= t
            self.plateau_marks.set_data(pt[done], pa[done])
            steps = np.diff(pa[done])
            step_txt = f"\nlast step {steps[-1]:+.2f}\N{DEGREE SIGN}" if steps.size else ""
        self.readout.set_text(f"azimuth {az_now:+.2f}\N{DEGREE SIGN}{step_txt}")


class SwingPlaneAnimator:
    """Draws swing-plane frames of a trajectory with matplotlib's Agg canvas.

    Parameters
    ----------
    traj : Trajectory
        Any engine's trajectory.
    width, height : int
        Frame size, pixels (the layout scales with the height).
    trail : float
        Length of the fading path, simulated s.
    speed : float, optional
        Simulated seconds per movie second, shown in the title.
    """

    def __init__(
        self,
        traj: Trajectory,
        *,
        width: int = 640,
        height: int = 360,
        trail: float = 8.0,
        speed: float | None = None,
    ) -> None:
        self.traj = traj
        self.width, self.height = int(width), int(height)
        self.trail = check_trail(trail)
        self.series: AzimuthSeries | None = azimuth_series(traj, prefer_envelopes=True)
        if self.series is None:
            raise InputError(
                "the run has no horizontal motion (x = y = 0 throughout): there is no swing "
                "plane to draw; give the initial state a horizontal displacement",
                parameter="state",
            )
        layout = _layout(traj, self.series, self.width, self.height)
        self.fig, self.canvas = layout.fig, layout.canvas
        self._plane = _PlaneArtists(layout.plane, layout.dpi, traj, self.trail)
        self._azimuth = _AzimuthArtists(layout.azimuth, layout.dpi, self.series, _plateaus(traj))
        self._clock = self.fig.text(0.97, 0.955, "", ha="right", va="center", fontsize="medium")
        self._speed = speed
        _add_legend(layout.plane, self.trail)
        p, z = self._plane, self._azimuth
        self._animated = (p.ellipse, p.arrow, p.path, p.bob, z.trace, z.now, z.plateau_marks)
        self._animated += (self._clock, z.readout)
        for artist in self._animated:
            artist.set_animated(True)
        self._background = self._draw_background(layout.dpi)

    def _draw_background(self, dpi: float):
        """Draw the static parts once; their pixels, restored before every frame."""
        self.canvas.draw()
        if self.canvas.get_width_height() != (self.width, self.height):  # pragma: no cover
            # rounding of the figure size in inches
            self.fig.set_size_inches(self.width / dpi + 1e-9, self.height / dpi + 1e-9)
            self.canvas.draw()
        return self.canvas.copy_from_bbox(self.fig.bbox)

    def frame(self, t: float) -> NDArray[np.uint8]:
        """The frame at simulated time ``t`` (s), shape ``(height, width, 3)``, uint8."""
        t = float(t)
        az, a, b = (float(v) for v in self.series.at(t))
        self._plane.update(t, az, a, b)
        self._azimuth.update(t, math.degrees(az))
        speed = f"  ({self._speed:g}\N{MULTIPLICATION SIGN})" if self._speed else ""
        self._clock.set_text(f"t = {t:.1f} s{speed}")
        self.canvas.restore_region(self._background)
        for artist in self._animated:
            (artist.axes or self.fig).draw_artist(artist)
        buf = np.asarray(self.canvas.buffer_rgba())
        return np.ascontiguousarray(buf[: self.height, : self.width, :3])

    def close(self) -> None:
        self.fig.clear()

    def __enter__(self) -> SwingPlaneAnimator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _plateaus(traj: Trajectory) -> tuple[NDArray, NDArray] | None:
    """Measured plateau times (s) and azimuths (deg) if the run spans enough cycles."""
    from swingspring_mj.measure._measure import measure_precession

    try:
        res = measure_precession(traj)
    except SwingSpringError:
        return None
    if res.plateau_times_s.size == 0:
        return None
    return np.asarray(res.plateau_times_s), np.asarray(res.plateau_azimuth_deg)


def render_swing_plane(
    traj: Trajectory,
    request,
    timing: MovieTiming,
    *,
    trail: float = 8.0,
    progress: bool | None = None,
) -> dict[str, float]:
    """Draw ``traj``'s swing-plane movie into ``request`` at ``timing``; returns a summary."""
    times = timing.times
    with SwingPlaneAnimator(
        traj, width=request.width, height=request.height, trail=trail, speed=timing.speed
    ) as anim:
        summary = encode_frames(
            anim.frame, times, request, timing.fps, label="swing-plane", progress=progress
        )
        summary["source"] = anim.series.source if anim.series is not None else "none"
    return summary
