"""The analysis harness: one small module per study, each runnable on its own.

Every study module has the same shape, which ``swingspring reproduce`` relies on:

* ``FIGURE_NAME`` (``"figNN_<what>"``) and ``TITLE``;
* ``compute(quick: bool = False)`` -> a frozen dataclass of plain numpy arrays and floats (no
  drawing; tests check it without rendering);
* ``draw(data, fig=None)`` -> a :class:`matplotlib.figure.Figure` (created directly, not through
  pyplot, so it is headless-safe).

:mod:`analysis._headless` selects matplotlib's Agg backend and a working ``MUJOCO_GL``
(``configure_headless``) and writes figures atomically (``save_figure``).

This file imports nothing heavy: load a study with :func:`load_study`.
"""

from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["THEORY_STUDIES", "load_study"]

THEORY_STUDIES: tuple[str, ...] = (
    "fig01_model",
    "fig02_critical_plane",
    "fig03_zplane",
    "fig04_qphase",
    "fig05_tricorn",
    "fig06_threewave_surfaces",
)
"""The paper's Figs. 1-6: the model and the phase-space geometry of section 3."""


def load_study(name: str) -> ModuleType:
    """Import the study module ``analysis.<name>`` (e.g. ``"fig03_zplane"``)."""
    return importlib.import_module(f"{__name__}.{name}")
