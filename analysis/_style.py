"""Shared look of the theory figures: one rc context, one figure factory, a few helpers."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import matplotlib
import numpy as np
from matplotlib.figure import Figure

__all__ = [
    "DPI",
    "RC",
    "label_3d_axes",
    "new_figure",
    "style",
]

DPI = 150
"""Raster resolution the harness uses; a figure of ``w x h`` inches is ``w*DPI x h*DPI`` px."""

RC: dict[str, object] = {
    "font.size": 10.0,
    "axes.titlesize": 11.0,
    "axes.labelsize": 10.5,
    "figure.titlesize": 12.0,
    "legend.fontsize": 8.5,
    "xtick.labelsize": 9.0,
    "ytick.labelsize": 9.0,
    "mathtext.fontset": "stix",
    "font.family": "STIXGeneral",
    "axes.linewidth": 0.8,
    "lines.linewidth": 1.3,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "xtick.top": True,
    "ytick.right": True,
    "legend.frameon": True,
    "legend.framealpha": 0.9,
    "savefig.facecolor": "white",
    "figure.facecolor": "white",
}


@contextlib.contextmanager
def style() -> Iterator[None]:
    """Apply :data:`RC` while artists are created (text sizes are fixed at creation)."""
    with matplotlib.rc_context(RC):
        yield


def new_figure(width: float, height: float, fig: Figure | None = None) -> Figure:
    """A constrained-layout :class:`~matplotlib.figure.Figure` of ``width x height`` inches.

    If ``fig`` is given it is cleared and resized instead (so ``draw(data, fig)`` can reuse one).
    """
    if fig is None:
        return Figure(figsize=(width, height), layout="constrained")
    fig.clear()
    fig.set_size_inches(width, height)
    fig.set_layout_engine("constrained")
    return fig


def label_3d_axes(ax, xlabel: str, ylabel: str, zlabel: str, pad: float = 4.0) -> None:
    """Label a 3-D axes with a little padding so the labels clear the tick labels."""
    ax.set_xlabel(xlabel, labelpad=pad)
    ax.set_ylabel(ylabel, labelpad=pad)
    ax.set_zlabel(zlabel, labelpad=pad)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.pane.set_alpha(0.0)
        axis._axinfo["grid"]["linewidth"] = 0.4
        axis._axinfo["grid"]["color"] = (0.6, 0.6, 0.6, 0.5)
    ax.tick_params(axis="both", which="major", pad=1.0)


def cos_spacing(n: int) -> np.ndarray:
    """``n`` points in [0, 1] bunched at both ends: ``(1 - cos(pi s)) / 2``.

    Used where a curve has square-root behaviour at its end points, so the parametrised curve
    is smooth and reaches the end points exactly.
    """
    return 0.5 * (1.0 - np.cos(np.linspace(0.0, np.pi, n)))
