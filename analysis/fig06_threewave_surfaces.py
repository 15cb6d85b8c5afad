"""Figure 6: three-wave surfaces, surfaces of revolution about the Q axis (paper section 3.3).

Reduced phase space with axes ``X = sqrt(2) H / N^(3/2)`` (the scaled ``H``),
``Y = sqrt(2) Im{(a^2 + b^2) c*} / N^(3/2)`` and ``Q = 4|c|^2/N`` in the project's notation
(envelope invariants ``H, J, N``; ``J`` below stands for ``Jc = 2J/N``; all dimensionless). The
paper's three-wave ``X = 2 Re(A B C*)/N3^(3/2)``, ``Y = 2 Im(A B C*)/N3^(3/2)``,
``Q = 2|Z|^2/N3`` are the same numbers (``A B C* = (a^2 + b^2) c* / 4``, ``N3 = N/2``). From
the invariants,

    X^2 + Y^2 = (1/2) [Q^3 - 2 Q^2 + (1 - J^2) Q] = -V(Q),      0 <= Q <= 1 - |J|,

a surface of revolution whose radius at height ``Q`` is ``sqrt(-V(Q))``. Since
``X^2 = 2 H^2 / N^3 = -E`` is constant, a motion is the intersection of its surface with a plane
``X = X0``, on which ``Y^2 = (1/2)(dQ/dtau)^2``: the closed curves of Fig. 4 scaled by
``1/sqrt(2)``. The surfaces for larger ``|J|`` lie inside those for smaller ``|J|`` (``-V``
decreases with ``J^2``), so they foliate the volume inside the ``J = 0`` surface.

Both ends of each surface are closed smoothly by the parametrisation
``Q = (1 - |J|) sin^2(theta/2)``, ``theta`` in ``[0, pi]``: near a simple zero of ``-V`` the radius
grows like ``sqrt(Q - Q_end)``, which is linear in ``theta``. For ``J = 0`` the top end ``Q = 1``
is a double zero, a conical point (the purely vertical motion).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from swingspring_mj.analysis._style import label_3d_axes, new_figure, style
from swingspring_mj.analysis.fig04_qphase import NOTATION, closed_curve, potential

__all__ = ["FIGURE_NAME", "J_VALUES", "TITLE", "ThreeWaveData", "compute", "draw", "radius"]

FIGURE_NAME = "fig06_threewave_surfaces"
TITLE = "Three-wave surfaces of revolution about the Q axis for Jc = 2J/N = 0, 0.1, 0.2, 0.3"

J_VALUES = np.array([0.0, 0.1, 0.2, 0.3])
"""``Jc = 2J/N`` (the theory's ``jc``; the paper's ``J3/N3``) of the surfaces (its caption)."""

X_PLANE = 0.15
"""``X0`` of the drawn plane of constant ``X`` (``E = -X0^2 = -0.0225``, inside Fig. 4's range)."""


def radius(Q: np.ndarray | float, J: float) -> np.ndarray:
    """``sqrt(-V(Q))``, the radius of the surface of revolution at height ``Q``."""
    return np.sqrt(np.maximum(-potential(Q, J), 0.0))


@dataclass(frozen=True)
class ThreeWaveData:
    """Data of Fig. 6 (dimensionless).

    Attributes
    ----------
    J_values : ndarray, shape (S,)
        ``J`` of each surface.
    Q : ndarray, shape (S, n)
        Heights along each surface's generating curve, from 0 to ``1 - |J|``.
    R : ndarray, shape (S, n)
        Radii ``sqrt(-V(Q))`` there.
    phi : ndarray, shape (m,)
        Azimuths of the surface grid, 0 to 2 pi, rad.
    X, Y, Zq : ndarray, shape (S, n, m)
        The surfaces ``X = R cos(phi)``, ``Y = R sin(phi)``, height ``Q``.
    X_plane : float
        ``X0`` of the drawn plane of constant ``X``.
    orbits : ndarray, shape (S, M, 3)
        ``(X0, Y, Q)`` along the intersection of each surface with the plane ``X = X0``: a motion
        with ``E = -X0^2`` (NaN if the plane misses the surface).
    """

    J_values: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    phi: np.ndarray
    X: np.ndarray
    Y: np.ndarray
    Zq: np.ndarray
    X_plane: float
    orbits: np.ndarray


def compute(quick: bool = False) -> ThreeWaveData:
    """The four surfaces and their sections by the plane ``X = X0``; ``quick``: coarser grids."""
    n, m, M = (41, 37, 161) if quick else (81, 73, 401)
    theta = np.linspace(0.0, np.pi, n)
    Q = np.stack([(1.0 - abs(J)) * np.sin(0.5 * theta) ** 2 for J in J_VALUES])
    R = np.stack([radius(q, J) for q, J in zip(Q, J_VALUES, strict=True)])
    phi = np.linspace(0.0, 2.0 * np.pi, m)
    X = R[:, :, None] * np.cos(phi)
    Y = R[:, :, None] * np.sin(phi)
    Zq = np.broadcast_to(Q[:, :, None], X.shape).copy()
    orbits = np.full((len(J_VALUES), M, 3), np.nan)
    for i, J in enumerate(J_VALUES):
        curve = closed_curve(J, -(X_PLANE**2), M)
        if curve is not None:
            orbits[i] = np.stack(
                [np.full(M, X_PLANE), curve[:, 1] / np.sqrt(2.0), curve[:, 0]], axis=-1
            )
    return ThreeWaveData(
        J_values=J_VALUES.copy(),
        Q=Q,
        R=R,
        phi=phi,
        X=X,
        Y=Y,
        Zq=Zq,
        X_plane=X_PLANE,
        orbits=orbits,
    )


def draw(data: ThreeWaveData, fig: Figure | None = None) -> Figure:
    """Draw Fig. 6 (one 3-D panel per surface, and their generating curves) on a new Figure."""
    from matplotlib import cm
    from matplotlib.colors import LightSource
    from matplotlib.lines import Line2D

    with style():
        fig = new_figure(11.0, 7.0, fig)
        grid = fig.add_gridspec(2, 3, width_ratios=(1.0, 1.0, 1.05))
        colours = cm.viridis(np.linspace(0.0, 0.8, len(data.J_values)))
        light = LightSource(azdeg=225, altdeg=35)
        handles = []
        ax2 = fig.add_subplot(grid[:, 2])
        for i, J in enumerate(data.J_values):
            ax = fig.add_subplot(grid[i // 2, i % 2], projection="3d", computed_zorder=False)
            ax.plot_surface(
                data.X[i],
                data.Y[i],
                data.Zq[i],
                color=colours[i],
                alpha=0.55,
                linewidth=0,
                antialiased=True,
                shade=True,
                lightsource=light,
                rasterized=True,
            )
            orbit = data.orbits[i]
            if np.all(np.isfinite(orbit)):
                ax.plot(orbit[:, 0], orbit[:, 1], orbit[:, 2], color="#c1121f", lw=1.8)
            # the outline of the meridian section Y = 0, as on the right
            for sign in (1.0, -1.0):
                ax.plot(sign * data.R[i], 0.0 * data.R[i], data.Q[i], color="k", lw=0.6)
            lim = 0.28
            ax.set_xlim(-lim, lim)
            ax.set_ylim(-lim, lim)
            ax.set_zlim(0.0, 1.0)
            ax.set_box_aspect((1.0, 1.0, 1.25), zoom=0.95)
            ax.view_init(elev=20.0, azim=-58.0)
            for axis in (ax.xaxis, ax.yaxis):
                axis.set_ticks([-0.2, 0.0, 0.2])
            ax.zaxis.set_ticks([0.0, 0.5, 1.0])
            label_3d_axes(ax, r"$\mathcal{X}$", r"$\mathcal{Y}$", r"$\mathcal{Q}$", pad=0.0)
            ax.set_title(rf"$J_c = {J:.1f}$", pad=-4.0)
            label = rf"$J_c = {J:.1f}$"
            handles.append(Line2D([], [], color=colours[i], lw=2.5, label=label))
            ax2.plot(data.R[i], data.Q[i], color=colours[i], lw=1.8)
            ax2.plot(-data.R[i], data.Q[i], color=colours[i], lw=1.8)
        ax2.axvline(data.X_plane, color="#c1121f", ls="--", lw=0.9)
        ax2.text(
            data.X_plane + 0.006,
            0.03,
            rf"plane $\mathcal{{X}} = {data.X_plane:g}$",
            color="#c1121f",
            fontsize=9,
        )
        ax2.axvline(0.0, color="0.8", lw=0.6)
        ax2.set_xlim(-0.3, 0.3)
        ax2.set_ylim(0.0, 1.02)
        ax2.set_xlabel(r"radius $\pm\sqrt{-\mathcal{V}(\mathcal{Q})}$  (dimensionless)")
        ax2.set_ylabel(r"$\mathcal{Q} = 4|c|^2/N$  (dimensionless)")
        ax2.set_title(
            "generating curves (section $\\mathcal{Y} = 0$):\nnested, the $J_c = 0$ "
            "surface outermost",
            fontsize=10,
        )
        ax2.legend(handles=handles, loc="upper right", fontsize=9)
        fig.suptitle(
            r"Fig. 6: three-wave surfaces "
            r"$\mathcal{X}^2 + \mathcal{Y}^2 = -\mathcal{V}(\mathcal{Q})$ "
            r"about the $\mathcal{Q}$ axis, "
            r"$0 \leq \mathcal{Q} \leq 1 - |J_c|$; "
            r"$\mathcal{X} = \sqrt{2}\,H/N^{3/2}$, "
            r"$\mathcal{Y} = \sqrt{2}\,\mathrm{Im}[(a^2+b^2)c^*]/N^{3/2}$ (dimensionless)"
            "\n"
            f"red: the motion with $\\mathcal{{E}} = {-(data.X_plane**2):.4f}$, the section by "
            f"the plane $\\mathcal{{X}} = {data.X_plane:g}$"
        )
        fig.supxlabel(
            NOTATION
            + r"; $\mathcal{X}, \mathcal{Y} = 2\,(\mathrm{Re}, \mathrm{Im})(ABC^*)/N_3^{3/2}$",
            fontsize=8.0,
            color="0.3",
        )
    return fig
