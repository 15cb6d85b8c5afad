"""The fit's parameter names (no imports: ``swingspring fit --help`` stays light)."""

from __future__ import annotations

__all__ = ["ALIASES", "DEFAULT_FREE", "SHARED"]

SHARED = (
    "swing_frequency_hz",
    "bounce_frequency_hz",
    "spring_damping_n_s_per_m",
    "linear_drag_n_s_per_m",
    "quadratic_drag_kg_per_m",
    "offset_x_m",
    "offset_y_m",
    "offset_z_m",
)
"""The shared parameters of every window, in the order of the fit's shared vector."""

ALIASES = {
    "swing_frequency": "swing_frequency_hz",
    "bounce_frequency": "bounce_frequency_hz",
    "spring_damping": "spring_damping_n_s_per_m",
    "linear_drag": "linear_drag_n_s_per_m",
    "quadratic_drag": "quadratic_drag_kg_per_m",
    "offset_x": "offset_x_m",
    "offset_y": "offset_y_m",
    "offset_z": "offset_z_m",
}
"""Short names accepted by ``--free`` / ``--fixed``, besides the full names of :data:`SHARED`."""

DEFAULT_FREE = (
    "swing_frequency_hz",
    "bounce_frequency_hz",
    "spring_damping_n_s_per_m",
    "linear_drag_n_s_per_m",
    "offset_x_m",
    "offset_y_m",
    "offset_z_m",
)
"""Identified unless ``--free`` says otherwise (``offset_z_m`` only with z; the quadratic drag
only on request: a 5-minute clip hardly separates it from the linear one)."""
