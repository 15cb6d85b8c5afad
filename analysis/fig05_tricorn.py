"""Figure 5: the tricorn, the surface of the H = 0 motions in (Jc, Q, dQ/dtau) (paper section 3.2).

Dimensionless variables as in Fig. 4, in the project's notation: ``Q = 4|c|^2/N``,
``Jc = 2J/N`` (the theory's ``jc``) and ``tau = sqrt(N) kappa t`` with the envelope invariants
``J, N``; the paper's three-wave ``Q = 2|Z|^2/N3``, ``J3/N3`` and ``tau = sqrt(2 N3) kappa t``
are the same numbers (``N3 = N/2``, ``J3 = J``, ``|Z| = |c|``). In the formulas below ``J``
stands for ``Jc``. ``H = 0`` means ``E = 0``, so eq. (2.23) becomes

    F(J, Q, P) = P^2 - Q ((1 - Q)^2 - J^2) = 0,     P = dQ/dtau,  |J| <= 1,  0 <= Q <= 1 - |J|.

Each plane of constant ``J`` cuts it in the closed ``E = 0`` curve of Fig. 4, traced exactly as
``Q = (1 - |J|) sin^2(theta/2)``, ``P = ((1 - |J|)/2) sin(theta) sqrt(1 + |J| - Q)``. Its
outline in the ``(J, Q)`` plane is the triangle ``|J| <= 1 - Q``, hence the tricorn hat.

Singular points (``F = 0`` and ``grad F = 0``): ``dF/dP = 2P = 0``, ``dF/dJ = 2 Q J = 0`` and
``dF/dQ = 2Q(1 - Q) - ((1 - Q)^2 - J^2) = 0``. With ``Q = 0`` the last gives ``J = +-1``; with
``J = 0`` (``Q != 0``), ``F = 0`` forces ``Q = 1`` where ``dF/dQ = 0`` too. So there are exactly
three: the homoclinic point H.P. ``(J, Q, P) = (0, 1, 0)`` -- all the action in the vertical
mode, purely vertical oscillation, unstable -- and ``(+-1, 0, 0)``, all the action in one
circular horizontal mode: the spring tracing a cone clockwise or anticlockwise, stable.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from swingspring_mj.analysis._style import label_3d_axes, new_figure, style
from swingspring_mj.analysis.fig04_qphase import NOTATION
from swingspring_mj.theory._qcubic import q_cubic

__all__ = ["FIGURE_NAME", "TITLE", "TricornData", "compute", "draw", "grad_F", "implicit_F"]

FIGURE_NAME = "fig05_tricorn"
TITLE = "Tricorn surface of the H = 0 motions in (Jc = 2J/N, Q, dQ/dtau)"


def implicit_F(J: np.ndarray, Q: np.ndarray, P: np.ndarray) -> np.ndarray:
    """``F = P^2 - Q((1 - Q)^2 - J^2)``; the tricorn is ``F = 0`` (``E = 0`` in eq. 2.23)."""
    J, Q, P = (np.asarray(v, dtype=float) for v in (J, Q, P))
    return P * P - q_cubic(Q, J, 0.0)


def grad_F(J: np.ndarray, Q: np.ndarray, P: np.ndarray) -> np.ndarray:
    """``(dF/dJ, dF/dQ, dF/dP)``, stacked on the last axis."""
    J, Q, P = (np.asarray(v, dtype=float) for v in (J, Q, P))
    dJ = 2.0 * Q * J
    dQ = 2.0 * Q * (1.0 - Q) - ((1.0 - Q) ** 2 - J * J)
    return np.stack(np.broadcast_arrays(dJ, dQ, 2.0 * P), axis=-1)


def section(J: float, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(Q, dQ/dtau)`` of the ``E = 0`` curve at ``J`` for parameters ``theta`` in [0, 2 pi]."""
    a = 1.0 - abs(J)
    Q = a * np.sin(0.5 * theta) ** 2
    P = 0.5 * a * np.sin(theta) * np.sqrt(np.maximum(1.0 + abs(J) - Q, 0.0))
    return Q, P


@dataclass(frozen=True)
class TricornData:
    """Data of Fig. 5 (dimensionless).

    Attributes
    ----------
    J, Q, P : ndarray, shape (nJ, ntheta)
        The surface ``F = 0`` on a ``(J, theta)`` grid; ``J`` includes 0 and +-1 exactly.
    stripe_J : ndarray, shape (S,)
        ``J`` of the drawn constant-``J`` sections.
    stripes : ndarray, shape (S, M, 2)
        ``(Q, dQ/dtau)`` along each section (closed).
    singular_points : ndarray, shape (3, 3)
        ``(J, Q, dQ/dtau)`` of H.P. ``(0, 1, 0)`` and the conical motions ``(+-1, 0, 0)``.
    singular_labels : tuple of str
        Their names.
    singular_grad : ndarray, shape (3, 3)
        ``grad F`` at the singular points (zero: they are where the surface is not smooth).
    """

    J: np.ndarray
    Q: np.ndarray
    P: np.ndarray
    stripe_J: np.ndarray
    stripes: np.ndarray
    singular_points: np.ndarray
    singular_labels: tuple[str, ...]
    singular_grad: np.ndarray


def compute(quick: bool = False) -> TricornData:
    """The tricorn surface; ``quick`` uses a coarser grid."""
    nJ, nt = (41, 61) if quick else (81, 121)
    J_axis = np.linspace(-1.0, 1.0, nJ)  # odd count: J = 0 (the pinch at H.P.) is on the grid
    theta = np.linspace(0.0, 2.0 * np.pi, nt)
    Q = np.empty((nJ, nt))
    P = np.empty((nJ, nt))
    for i, J in enumerate(J_axis):
        Q[i], P[i] = section(J, theta)
    Q[:, -1], P[:, -1] = Q[:, 0], P[:, 0]  # sin(2 pi) is 2e-16, not 0: closed exactly
    stripe_J = np.array([-0.8, -0.6, -0.4, -0.2, 0.0, 0.2, 0.4, 0.6, 0.8])
    theta_fine = np.linspace(0.0, 2.0 * np.pi, 4 * nt)
    stripes = np.stack([np.stack(section(J, theta_fine), axis=-1) for J in stripe_J])
    stripes[:, -1] = stripes[:, 0]
    points = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    return TricornData(
        J=np.broadcast_to(J_axis[:, None], Q.shape).copy(),
        Q=Q,
        P=P,
        stripe_J=stripe_J,
        stripes=stripes,
        singular_points=points,
        singular_labels=("H.P. (vertical oscillation)", "conical, J = +1", "conical, J = -1"),
        singular_grad=grad_F(points[:, 0], points[:, 1], points[:, 2]),
    )


def draw(data: TricornData, fig: Figure | None = None) -> Figure:
    """Draw Fig. 5 on a new (or the given) Figure."""
    from matplotlib.colors import LightSource, to_rgba

    with style():
        fig = new_figure(7.6, 6.0, fig)
        ax = fig.add_subplot(1, 1, 1, projection="3d", computed_zorder=False)
        colours = np.empty((*data.J[:-1, :-1].shape, 4))
        colours[...] = to_rgba("#9ecae1", alpha=0.5)
        ax.plot_surface(
            data.J,
            data.Q,
            data.P,
            facecolors=colours,
            rstride=1,
            cstride=1,
            linewidth=0,
            antialiased=True,
            shade=True,
            lightsource=LightSource(azdeg=300, altdeg=40),
            rasterized=True,
        )
        for J, curve in zip(data.stripe_J, data.stripes, strict=True):
            ax.plot(
                np.full(curve.shape[0], J),
                curve[:, 0],
                curve[:, 1],
                color="k" if J == 0 else "0.15",
                lw=1.6 if J == 0 else 0.7,
            )
        pts = data.singular_points
        ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], s=36, c="k", depthshade=False, zorder=10)
        offsets = [(0.0, 0.0, 0.07), (0.08, 0.0, -0.02), (-0.08, 0.0, -0.02)]
        labels = ["H.P.", "cone\n" + r"$J_c = +1$", "cone\n" + r"$J_c = -1$"]
        aligns = ["center", "left", "right"]
        for p, off, text, ha in zip(pts, offsets, labels, aligns, strict=True):
            ax.text(*(p + np.array(off)), text, fontsize=10, ha=ha, va="center", zorder=11)
        label_3d_axes(
            ax,
            r"$J_c = 2J/N$",
            r"$\mathcal{Q} = 4|c|^2/N$",
            r"$d\mathcal{Q}/d\tau$, $\tau = \sqrt{N}\,\kappa t$",
            pad=6.0,
        )
        ax.set_xlim(-1.0, 1.0)
        ax.set_ylim(0.0, 1.0)
        ax.set_zlim(-0.4, 0.4)
        ax.set_box_aspect((2.0, 1.2, 0.9))
        ax.view_init(elev=32.0, azim=-52.0)
        ax.set_title(
            "Fig. 5: tricorn surface of the $H = 0$ motions, "
            r"$(d\mathcal{Q}/d\tau)^2 = \mathcal{Q}\,[(1-\mathcal{Q})^2 - J_c^2]$"
            "\nlines: sections of constant $J_c$ (the motions), thick: "
            "$J_c = 0$ (homoclinic); dots: the three singular points",
            fontsize=10.5,
        )
        fig.supxlabel(NOTATION, fontsize=8.0, color="0.3")
    return fig
