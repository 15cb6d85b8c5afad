"""Figure 9: envelopes S and |c|; squared eccentricity and the precession rate (x 50).

Top: the horizontal envelope ``S = sqrt(|a|^2 + |b|^2)`` and the vertical ``C = |c|`` of the
modulation solution. Bottom: the squared eccentricity ``e^2 = 1 - A_min^2 / A_maj^2`` of the
instantaneous ellipse (eq. SemiAxes) and its angular velocity ``Omega = d theta / dt`` (rate of
change of the azimuth of eq. ElAzimuth), scaled by 50 as in the paper. The precession happens in
bursts where ``S`` is smallest and ``e^2`` drops.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from swingspring_mj.analysis._style import new_figure, style
from swingspring_mj.analysis.paper_run import PaperRun, run_paper_case

__all__ = ["FIGURE_NAME", "OMEGA_SCALE", "TITLE", "EnvelopeData", "compute", "draw"]

FIGURE_NAME = "fig09_envelopes"
TITLE = "Envelopes, eccentricity and precession rate of the modulation solution"
OMEGA_SCALE = 50.0


@dataclass(frozen=True)
class EnvelopeData:
    """Times (s); ``S``, ``|c|`` (m); ``e^2``; ``Omega`` (rad/s)."""

    t_s: np.ndarray
    S_m: np.ndarray
    C_m: np.ndarray
    e2: np.ndarray
    omega_rad_s: np.ndarray


def compute(quick: bool = False, run: PaperRun | None = None) -> EnvelopeData:
    run = run or run_paper_case(quick)
    return EnvelopeData(run.t, run.S_m, run.C_m, run.e2, run.omega_rad_s)


def draw(data: EnvelopeData, fig: Figure | None = None) -> Figure:
    with style():
        fig = new_figure(9.0, 6.0, fig)
        top, bottom = fig.subplots(2, 1, sharex=True)
        top.plot(data.t_s, data.S_m * 1e3, color="C0", label=r"$S=\sqrt{|a|^2+|b|^2}$")
        top.plot(data.t_s, data.C_m * 1e3, color="C3", ls="--", label=r"$C=|c|$")
        top.set_ylabel("envelope amplitude (mm)")
        # legends beside the axes: the curves fill each panel, wherever the run ends
        top.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
        top.set_ylim(bottom=0)
        bottom.plot(data.t_s, data.e2, color="C0", label=r"$e^2$ (dimensionless)")
        bottom.plot(
            data.t_s,
            OMEGA_SCALE * data.omega_rad_s,
            color="C2",
            ls="--",
            label=rf"${OMEGA_SCALE:g}\,\Omega$ (rad/s)",
        )
        bottom.set_ylabel(r"$e^2$ and $50\,\Omega$")
        bottom.set_xlabel("t (s)")
        bottom.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
        bottom.set_xlim(data.t_s[0], data.t_s[-1])
        fig.suptitle(TITLE)
    return fig
