"""The defaults and limits of the precession map (:mod:`swingspring_mj.analysis.precession_map`),
in a module that imports nothing, so that ``swingspring precession-map --help`` stays instant."""

from __future__ import annotations

__all__ = [
    "DEFAULT_GRID",
    "DEFAULT_SPOT_CHECKS",
    "FORMATS",
    "MAX_GRID",
    "MAX_SPOT_CHECKS",
    "QUICK_GRID",
    "SPOT_SQRT_N_M",
    "SPOT_TOLERANCE_DEG",
    "SUGGESTED_SPOT_CHECKS",
]

DEFAULT_GRID = 100
QUICK_GRID = 32
MAX_GRID = 1000
DEFAULT_SPOT_CHECKS = 0
"""The map alone by default: the spot checks are MuJoCo runs of minutes, made on request."""
SUGGESTED_SPOT_CHECKS = 10
"""The spot checks the help suggests (and the test runs): 4,885 s of MuJoCo time in all, 41 s
of CPU (measured; 2-3 min of wall time on a loaded 2-core machine)."""
MAX_SPOT_CHECKS = 50
SPOT_SQRT_N_M = 0.015
"""Envelope scale ``sqrt(N)`` of the spot checks, m (0.6 of the paper's 0.0248 m)."""
SPOT_TOLERANCE_DEG = 0.5
"""Stated agreement of MuJoCo with the closed form at the spot checks' amplitude, degrees (the
paper's point mass; a real spring's spot checks claim no tolerance)."""
FORMATS = (".png", ".pdf", ".svg")
"""Figure formats of the map."""
