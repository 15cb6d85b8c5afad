"""Figure 4: the reduced phase plane (Q, dQ/dtau) for Jc = 0 and Jc = 0.25 (paper section 3.1).

Dimensionless variables of eq. (2.23) in the project's notation (the envelope invariants
``H, J, N`` of the CLI and the JSON): ``Q = 4|c|^2/N`` (fraction of the action in the vertical
mode), ``Jc = 2J/N`` (the theory's ``jc``; twice the ``J_over_N`` of the sweeps),
``E = -2 H^2/N^3 <= 0`` and ``tau = sqrt(N) kappa t``. The paper writes the same numbers in the
three-wave normalisation (``N3 = N/2``, ``J3 = J``, ``H3 = H/4``, ``|Z| = |c|``):
``Q = 2|Z|^2/N3``, ``J = J3/N3``, ``E = -4 H3^2/N3^3``, ``tau = sqrt(2 N3) kappa t``. Each is
equal to its counterpart (to rounding, along integrated modulation solutions), so this is the
paper's Fig. 4 with the axes named as everywhere else in the project. The vertical amplitude
obeys

    (dQ/dtau)^2 = P(Q) = Q^3 - 2 Q^2 + (1 - Jc^2) Q + 2 E,     i.e.  (1/2) Q'^2 + V(Q) = E,
    V(Q) = -(1/2) [Q^3 - 2 Q^2 + (1 - Jc^2) Q],

with zeros of ``V`` at ``Q = 0, 1 - Jc, 1 + Jc``. The physically accessible interval is
``0 <= Q <= 1 - |Jc|`` (``|A|^2, |B|^2 >= 0``). On it ``V <= 0`` with its minimum at the root of
``V'(Q) = 0``, ``Q* = (2 - sqrt(1 + 3 Jc^2)) / 3``: the centre (relative equilibrium, Lynch's
elliptic-parabolic solution). A closed curve exists for ``V(Q*) <= E <= 0``; for ``E < V(Q*)``
there is none. The curve for ``E`` lies between the two smallest roots ``q1 <= q2`` of ``P``
and is traced as ``Q = q1 + (q2 - q1) sin^2(theta/2)``,
``dQ/dtau = ((q2 - q1)/2) sin(theta) sqrt(q3 - Q)``, ``theta`` in ``[0, 2 pi]``, which is exact at
the turning points and closes exactly. For ``Jc = 0``, ``E = 0`` the roots are ``0, 1, 1``: the
homoclinic orbit through ``Q = 0`` that reaches the saddle ``Q = 1`` (purely vertical motion).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from swingspring_mj.analysis._style import new_figure, style
from swingspring_mj.core._errors import SwingSpringError
from swingspring_mj.theory._qcubic import q_cubic, q_roots, q_saddle, q_star

__all__ = [
    "E_VALUES",
    "FIGURE_NAME",
    "J_VALUES",
    "NOTATION",
    "TITLE",
    "QPhaseData",
    "centre",
    "closed_curve",
    "compute",
    "cubic",
    "cubic_roots",
    "draw",
    "potential",
]

FIGURE_NAME = "fig04_qphase"
TITLE = "Reduced phase plane dQ/dtau against Q for Jc = 2J/N = 0 and 0.25"

NOTATION = (
    r"$H, J, N$: the envelope invariants of the CLI and JSON, $N = |a|^2 + |b|^2 + 4|c|^2$."
    "\n"
    r"The paper's three-wave $\mathcal{Q} = 2|Z|^2/N_3$, $\mathcal{J} = J_3/N_3$, "
    r"$\mathcal{E} = -4H_3^2/N_3^3$, $\tau = \sqrt{2N_3}\,\kappa t$ are the same numbers "
    r"($N_3 = N/2$, $J_3 = J$, $H_3 = H/4$, $|Z| = |c|$)"
)
"""The figure's note on its notation and the paper's (the same values)."""

E_VALUES = np.array([-0.0635, -0.0529, -0.0423, -0.0317, -0.0212, -0.0106, 0.0])
"""The paper's caption list of ``E`` (dimensionless)."""

J_VALUES = np.array([0.0, 0.25])
"""``Jc = 2J/N`` (the theory's ``jc``; the paper's ``J3/N3``) of the two panels."""


def cubic(Q: np.ndarray | float, J: float, E: float) -> np.ndarray:
    """``P(Q)`` of eq. (2.23) (:func:`~swingspring_mj.theory._qcubic.q_cubic`); ``J`` is ``jc``."""
    return q_cubic(Q, J, E)


def potential(Q: np.ndarray | float, J: float) -> np.ndarray:
    """``V(Q) = -(1/2) [Q^3 - 2 Q^2 + (1 - J^2) Q]`` of eq. (3.2)."""
    return -0.5 * q_cubic(Q, J, 0.0)


def centre(J: float) -> tuple[float, float]:
    """``(Q*, V(Q*))``: the minimum of ``V`` on ``[0, 1 - |J|]``, the relative equilibrium."""
    q = q_star(J)
    return q, float(potential(q, J))


def cubic_roots(J: float, E: float) -> np.ndarray | None:
    """Sorted real roots ``q1 <= q2 <= q3`` of ``P``, or ``None`` if ``q1, q2`` are not real.

    The theory's roots (:func:`~swingspring_mj.theory._qcubic.q_roots`); ``None`` where no real
    motion has this ``E`` (``E < V(Q*)``).
    """
    try:
        return np.array(q_roots(J, E))
    except SwingSpringError:
        return None


def closed_curve(J: float, E: float, n: int = 401) -> np.ndarray | None:
    """The closed curve ``(Q, dQ/dtau)`` of energy ``E``, shape (n, 2), or ``None`` if none.

    First and last points coincide; the upper half (``dQ/dtau > 0``) runs from ``q1`` to ``q2``.
    """
    roots = cubic_roots(J, E)
    if roots is None:
        return None
    q1, q2, q3 = roots
    theta = np.linspace(0.0, 2.0 * np.pi, n)
    width = q2 - q1
    Q = q1 + width * np.sin(0.5 * theta) ** 2
    Qdot = 0.5 * width * np.sin(theta) * np.sqrt(np.maximum(q3 - Q, 0.0))
    Q[-1], Qdot[-1] = Q[0], Qdot[0]  # sin(2 pi) is 2e-16, not 0: close the curve exactly
    return np.stack([Q, Qdot], axis=-1)


@dataclass(frozen=True)
class QPhaseData:
    """Data of Fig. 4 (all dimensionless; ``Q = 4|c|^2/N``, ``tau = sqrt(N) kappa t``).

    Attributes
    ----------
    J_values : ndarray, shape (2,)
        ``Jc = 2J/N`` of the panels (0 and 0.25).
    E_values : ndarray, shape (7,)
        The caption's ``E`` values.
    exists : ndarray of bool, shape (2, 7)
        Whether a real closed curve exists, i.e. ``E >= V(Q*)`` (all do for these values).
    curves : ndarray, shape (2, 7, M, 2)
        ``(Q, dQ/dtau)`` along each closed curve; NaN where ``exists`` is False.
    roots : ndarray, shape (2, 7, 3)
        The roots ``q1 <= q2 <= q3`` of ``P`` (NaN where no curve).
    E_min : ndarray, shape (2,)
        ``V(Q*)``, the lowest ``E`` with a real motion for each ``J``.
    Q_centre : ndarray, shape (2,)
        ``Q*``, the centre (relative equilibrium) where ``V'(Q*) = 0``.
    Q_max : ndarray, shape (2,)
        ``1 - |J|``, the end of the accessible interval.
    saddle : ndarray, shape (2, 2)
        ``(Q, dQ/dtau)`` of the saddle in the accessible interval (``(1, 0)`` for ``J = 0``,
        purely vertical motion), NaN where there is none (``J != 0``: the second zero of
        ``V'`` is at ``Q > 1 - |J|``).
    """

    J_values: np.ndarray
    E_values: np.ndarray
    exists: np.ndarray
    curves: np.ndarray
    roots: np.ndarray
    E_min: np.ndarray
    Q_centre: np.ndarray
    Q_max: np.ndarray
    saddle: np.ndarray


def compute(quick: bool = False) -> QPhaseData:
    """The closed curves of Fig. 4; ``quick`` uses fewer points per curve."""
    n = 161 if quick else 601
    nJ, nE = len(J_VALUES), len(E_VALUES)
    curves = np.full((nJ, nE, n, 2), np.nan)
    roots = np.full((nJ, nE, 3), np.nan)
    exists = np.zeros((nJ, nE), dtype=bool)
    E_min = np.empty(nJ)
    Q_centre = np.empty(nJ)
    saddle = np.full((nJ, 2), np.nan)
    for i, J in enumerate(J_VALUES):
        Q_centre[i], E_min[i] = centre(J)
        q_s = q_saddle(J)
        if q_s <= 1.0 - abs(J) + 1e-15:
            saddle[i] = (q_s, 0.0)
        for k, E in enumerate(E_VALUES):
            curve = closed_curve(J, E, n)
            if curve is not None:
                exists[i, k] = True
                curves[i, k] = curve
                roots[i, k] = cubic_roots(J, E)
    return QPhaseData(
        J_values=J_VALUES.copy(),
        E_values=E_VALUES.copy(),
        exists=exists,
        curves=curves,
        roots=roots,
        E_min=E_min,
        Q_centre=Q_centre,
        Q_max=1.0 - np.abs(J_VALUES),
        saddle=saddle,
    )


def draw(data: QPhaseData, fig: Figure | None = None) -> Figure:
    """Draw Fig. 4 (two panels) on a new (or the given) Figure."""
    from matplotlib import cm

    with style():
        fig = new_figure(10.0, 4.8, fig)
        axes = fig.subplots(1, 2, sharey=True)
        colours = cm.viridis(np.linspace(0.0, 0.88, len(data.E_values)))
        handles: dict[str, object] = {}  # curves first, then the markers
        markers: dict[str, object] = {}
        for i, (ax, J) in enumerate(zip(axes, data.J_values, strict=True)):
            for k, E in enumerate(data.E_values):
                if not data.exists[i, k]:
                    continue
                c = data.curves[i, k]
                homoclinic = E == 0.0 and np.isfinite(data.saddle[i, 0])
                (line,) = ax.plot(
                    c[:, 0],
                    c[:, 1],
                    color="#c1121f" if homoclinic else colours[k],
                    lw=2.0 if homoclinic else 1.3,
                    zorder=3 if homoclinic else 2,
                )
                label = rf"$\mathcal{{E}} = {E:.4f}$" if E != 0 else r"$\mathcal{E} = 0$ ($H = 0$)"
                if homoclinic:
                    label = r"$\mathcal{E} = 0$, $J_c = 0$: homoclinic"
                handles.setdefault(label, line)
            (mark,) = ax.plot(data.Q_centre[i], 0.0, "+", color="k", ms=9, mew=1.5, zorder=4)
            markers.setdefault(r"centre $\mathcal{Q}^*$ ($\mathcal{V}\,' = 0$)", mark)
            ax.annotate(
                rf"$\mathcal{{Q}}^* = {data.Q_centre[i]:.4f}$",
                xy=(data.Q_centre[i], 0.0),
                xytext=(data.Q_centre[i], -0.035),
                ha="center",
                va="top",
                fontsize=8.5,
            )
            if np.isfinite(data.saddle[i, 0]):
                (sad,) = ax.plot(*data.saddle[i], "o", mfc="white", mec="k", ms=6, zorder=5)
                markers.setdefault("saddle: purely vertical motion", sad)
            ax.axvline(data.Q_max[i], color="0.4", ls=":", lw=0.9)
            ax.text(
                data.Q_max[i] + 0.012,
                0.40,
                r"$\mathcal{Q} = 1 - |J_c|$",
                rotation=90,
                va="top",
                ha="left",
                fontsize=8.5,
                color="0.3",
            )
            ax.axhline(0.0, color="0.75", lw=0.6, zorder=1)
            ax.set_xlim(-0.03, 1.06)
            ax.set_ylim(-0.43, 0.43)
            ax.set_xlabel(r"$\mathcal{Q} = 4|c|^2/N$  (dimensionless)")
            ax.set_title(
                rf"$J_c = 2J/N = {J:g}$: closed curves need "
                rf"$\mathcal{{E}} \geq \mathcal{{V}}(\mathcal{{Q}}^*) = {data.E_min[i]:.4f}$"
            )
        axes[0].set_ylabel(r"$d\mathcal{Q}/d\tau$  (dimensionless, $\tau = \sqrt{N}\,\kappa t$)")
        handles.update(markers)
        fig.legend(
            list(handles.values()),
            list(handles.keys()),
            loc="outside right center",
            fontsize=8.5,
            title=r"$\mathcal{E} = -2H^2/N^3$",
            title_fontsize=8.5,
        )
        fig.supxlabel(NOTATION, fontsize=8.5, color="0.3")
        fig.suptitle(
            r"Fig. 4: $(d\mathcal{Q}/d\tau)^2 = \mathcal{Q}^3 - 2\mathcal{Q}^2 "
            r"+ (1 - J_c^2)\,\mathcal{Q} + 2\mathcal{E}$ on the accessible interval "
            r"$0 \leq \mathcal{Q} \leq 1 - |J_c|$"
        )
    return fig
