"""The ``swingspring measure --plot`` figure: what the measurement saw and what it concluded.

Three panels from one :class:`swingspring_mj.measure._tracked.TrackedResult`:

* **Azimuth staircase**: the unwrapped azimuth of the swing plane against time (windowed fits,
  or the conic fit), its standard-error band where known, the plateaus (bars over their windows
  at the plateau azimuths, with error bars) and each step written between them.
* **Horizontal path**: ``x, y`` about the estimated equilibrium point (mm), coloured by time,
  with the swing-plane direction of the first and last plateau.
* **Envelope**: the swing amplitude ``S(t)`` (mm) with the maxima of the plateaus marked and
  the cycle boundaries (the minima halfway between plateaus) as vertical lines; for a decaying
  record (``result.decay["decaying"]``) also the fitted ``S_0 exp(-t / tau)`` through the maxima,
  its decay time with the standard error in the legend.
* **Trends** (decaying records only, a fourth panel under the envelope): each step and each
  cycle length at the middle of its cycle against time, with their least-squares lines against
  the cycle number and the slopes (deg per cycle, s per cycle, with standard errors) of
  ``result.decay`` in the legend; the record means as dotted lines.

Matplotlib's Agg canvas (no display needed); written atomically (:func:`_io.atomic_output`).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._io import atomic_output, check_output_path

__all__ = ["PLOT_EXTENSIONS", "plot_tracked"]

PLOT_EXTENSIONS = (".png", ".pdf", ".svg")


def plot_tracked(result, path: str | os.PathLike, *, force: bool = False, title: str = "") -> Path:
    """Draw the three panels of ``result`` (a ``TrackedResult``) to ``path`` (.png/.pdf/.svg)."""
    path = check_output_path(path, force=force, extensions=PLOT_EXTENSIONS)
    FigureCanvasAgg, Figure = _agg_classes()

    decay = getattr(result, "decay", None) or {}
    decaying = bool(decay.get("decaying")) and result.n_cycles >= 2
    rows = 3 if decaying else 2
    fig = Figure(figsize=(12.0, 9.0 if decaying else 6.5), layout="constrained")
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(rows, 3)
    ax_az = fig.add_subplot(gs[0, :2])
    ax_path = fig.add_subplot(gs[:, 2])
    ax_env = fig.add_subplot(gs[1, :2], sharex=ax_az)
    _draw_azimuth(ax_az, result)
    _draw_envelope(ax_env, result, decay if decaying else None)
    if decaying:
        _draw_trends(fig.add_subplot(gs[2, :2], sharex=ax_az), result, decay)
    _draw_path(fig, ax_path, result)
    if title:
        fig.suptitle(title)
    fmt = path.suffix.lower().lstrip(".")
    try:
        with atomic_output(path, "wb") as fh:
            fig.savefig(fh, format=fmt, dpi=120)
    except OSError as exc:
        raise InputError(f"cannot write the plot {str(path)!r}: {exc}") from None
    return path


def _agg_classes():
    """Matplotlib's Agg canvas and ``Figure``, whatever ``MPLBACKEND`` holds.

    The figure is drawn on Agg directly, so the default backend is never used; but matplotlib
    validates ``MPLBACKEND`` when it is first imported and raises on an unknown name
    (``MPLBACKEND=bogus``). That first import is made without the variable, which is then
    put back as it was.
    """
    import sys

    saved = os.environ.get("MPLBACKEND")
    if "matplotlib" not in sys.modules and saved is not None:
        del os.environ["MPLBACKEND"]
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    finally:
        if saved is not None:
            os.environ["MPLBACKEND"] = saved
    return FigureCanvasAgg, Figure


def _draw_azimuth(ax, result) -> None:
    """The azimuth staircase: series, error band, plateaus with error bars, steps."""
    ts, az = result.series_t, result.series_azimuth_deg
    err = result.series_azimuth_stderr_deg
    ok = np.isfinite(az)
    ax.plot(ts[ok], az[ok], lw=0.8, color="0.35", label=f"azimuth ({result.method} fit)")
    band = ok & np.isfinite(err) & (err < 30.0)
    if np.any(band):
        ax.fill_between(
            ts,
            np.where(band, az - err, np.nan),
            np.where(band, az + err, np.nan),
            color="0.7",
            alpha=0.5,
            lw=0,
            label="+-1 standard error",
        )
    h = result.plateau_halfwidth_s
    pe = result.plateau_azimuth_stderr_deg
    for i, (tp, pa) in enumerate(
        zip(result.plateau_times_s, result.plateau_azimuth_deg, strict=True)
    ):
        ax.hlines(pa, tp - h, tp + h, color="C0", lw=3.0, label="plateaus" if i == 0 else None)
        if pe.size and np.isfinite(pe[i]):
            ax.errorbar(tp, pa, yerr=pe[i], color="C0", capsize=2, lw=1.0)
    for i, step in enumerate(result.steps_deg):
        t0, t1 = result.plateau_times_s[i], result.plateau_times_s[i + 1]
        a0, a1 = result.plateau_azimuth_deg[i], result.plateau_azimuth_deg[i + 1]
        ax.annotate(
            "",
            xy=(t1, a1),
            xytext=(t0, a0),
            arrowprops={"arrowstyle": "->", "color": "C3", "lw": 0.8},
        )
        if result.n_cycles <= 30:
            ax.text(
                0.5 * (t0 + t1),
                0.5 * (a0 + a1),
                f"{step:+.1f}",
                color="C3",
                fontsize=7,
                ha="right",
                va="bottom",
            )
    stderr = result.precession_per_cycle_stderr_deg
    pm = "" if stderr is None else f" $\\pm$ {stderr:.2g}"
    ax.set_title(
        f"precession {result.precession_per_cycle_deg:+.3f}{pm} deg per cycle, "
        f"{result.n_cycles} cycles of {result.modulation_period_s:.3f} s"
    )
    ax.set_ylabel("azimuth of the swing plane (deg)")
    # the staircase starts in one corner and leaves the other one free
    rising = result.precession_per_cycle_deg >= 0.0 or not result.n_cycles
    ax.legend(loc="upper left" if rising else "lower left", fontsize=8)
    ax.grid(alpha=0.3)


def _draw_envelope(ax, result, decay: dict | None = None) -> None:
    """The swing amplitude with the plateaus' maxima and the cycle boundaries (and, with
    ``decay``, the exponential through the maxima)."""
    ax.plot(
        result.envelope_t, 1e3 * result.envelope_m, color="C2", lw=1.0, label="swing amplitude S"
    )
    tp = result.plateau_times_s
    s_at = np.interp(tp, result.envelope_t, result.envelope_m)
    ax.plot(tp, 1e3 * s_at, "v", color="C0", ms=5, label="maxima (plateaus)")
    if decay is not None and decay.get("decay_time_s") and np.all(s_at > 0.0):
        # the same fit as the decay time: a line through ln S at the maxima
        slope, intercept = np.polyfit(tp, np.log(s_at), 1)
        tt = np.linspace(float(result.envelope_t[0]), float(result.envelope_t[-1]), 200)
        tau, err = decay["decay_time_s"], decay.get("decay_time_stderr_s")
        pm = "" if err is None else f" $\\pm$ {err:.2g}"
        ax.plot(
            tt,
            1e3 * np.exp(intercept + slope * tt),
            color="C1",
            lw=1.0,
            ls="-.",
            label=f"decay: $\\tau$ = {tau:.4g}{pm} s",
        )
    bounds = 0.5 * (tp[:-1] + tp[1:])
    for j, b in enumerate(bounds):
        ax.axvline(b, color="0.5", ls="--", lw=0.7, label="cycle boundaries" if j == 0 else None)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("S (mm)")
    # headroom above the maxima for the legend, which then covers no curve
    top = float(np.nanmax(result.envelope_m)) if result.envelope_m.size else math.nan
    if math.isfinite(top) and top > 0.0:
        ax.set_ylim(0.0, 1.3e3 * top)
    ax.legend(loc="upper center", ncols=3, fontsize=8, framealpha=0.9)
    ax.grid(alpha=0.3)


def _slope_label(name: str, decay: dict, key: str, unit: str) -> str:
    value, err = decay.get(f"{key}_slope_{unit}"), decay.get(f"{key}_slope_stderr_{unit}")
    if value is None:
        return name
    pm = "" if err is None else f" $\\pm$ {err:.2g}"
    return f"{name}: slope {value:+.3g}{pm} {unit.replace('_per_', ' per ')}"


def _draw_trends(ax, result, decay: dict) -> None:
    """Steps (left axis) and cycle lengths (right axis) against time with their trend lines."""
    tp = np.asarray(result.plateau_times_s, dtype=float)
    mid = 0.5 * (tp[:-1] + tp[1:])
    steps = np.asarray(result.steps_deg, dtype=float)
    cycles = np.diff(tp)
    k = np.arange(mid.size, dtype=float)
    ax.plot(mid, steps, "o", color="C3", ms=4)
    ax.axhline(float(np.mean(steps)), color="C3", ls=":", lw=0.8)
    if mid.size >= 3:
        ax.plot(mid, np.polyval(np.polyfit(k, steps, 1), k), color="C3", lw=1.0)
    ax.set_ylabel("step (deg)", color="C3")
    ax.set_xlabel("time (s): the middle of each cycle")
    ax.grid(alpha=0.3)
    tw = ax.twinx()
    tw.plot(mid, cycles, "s", color="C0", ms=4)
    tw.axhline(float(np.mean(cycles)), color="C0", ls=":", lw=0.8)
    if mid.size >= 3:
        tw.plot(mid, np.polyval(np.polyfit(k, cycles, 1), k), color="C0", lw=1.0)
    tw.set_ylabel("cycle length (s)", color="C0")
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color="C3", marker="o", lw=1.0),
        Line2D([], [], color="C0", marker="s", lw=1.0),
        Line2D([], [], color="0.4", ls=":", lw=0.8),
    ]
    labels = [
        _slope_label("step", decay, "step", "deg_per_cycle"),
        _slope_label("cycle length", decay, "cycle", "s_per_cycle"),
        "record means",
    ]
    ax.legend(handles, labels, loc="best", fontsize=8, framealpha=0.9)
    ax.set_title("decaying record: step and cycle length against time")


def _draw_path(fig, ax, result) -> None:
    """The horizontal path about the centre, coloured by time, with the first and last plane."""
    xy = 1e3 * result.path_xy
    n = xy.shape[0]
    step = max(1, n // 20000)
    sc = ax.scatter(
        xy[::step, 0],
        xy[::step, 1],
        c=result.path_t[::step],
        s=0.5,
        cmap="viridis",
        rasterized=True,
    )
    fig.colorbar(sc, ax=ax, label="time (s)", shrink=0.5, location="right")
    r = 1.05 * float(np.nanmax(np.abs(xy))) if n else 1.0
    for k, colour in ((0, "C0"), (-1, "C3")):
        if result.plateau_azimuth_deg.size:
            th = math.radians(float(result.plateau_azimuth_deg[k]))
            ax.plot(
                [-r * math.cos(th), r * math.cos(th)],
                [-r * math.sin(th), r * math.sin(th)],
                color=colour,
                lw=1.2,
                label=f"swing plane at {result.plateau_times_s[k]:.0f} s",
            )
    ax.set_aspect("equal")
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_xlabel("x - centre (mm)")
    ax.set_ylabel("y - centre (mm)")
    ax.set_title("horizontal path")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize=7)  # under the path
