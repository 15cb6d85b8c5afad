"""The fit's parameter names (no imports: ``swingspring fit --help`` stays light)."""

from __future__ import annotations

__all__ = ["ALIASES", "DEFAULT_FREE", "SHARED", "check_names"]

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


_LOSSES = ("spring_damping_n_s_per_m", "linear_drag_n_s_per_m", "quadratic_drag_kg_per_m")


def check_names(
    free: list[str] | None, fixed: dict[str, float] | None, *, cli: bool = False
) -> None:
    """Refuse a parameter named twice in ``free`` or ``fixed`` (a short and a full name alike),
    in both, or a loss held negative; unknown names are the fit's to refuse.

    Raises :class:`~swingspring_mj.core._errors.InputError` naming the parameter; ``cli``
    words the message with the command's flags (``--free``, ``--fixed``) instead of the
    keywords of :func:`~swingspring_mj.fit.fit_clip`.
    """
    from swingspring_mj.core._errors import InputError

    free_word, fixed_word = ("--free ", "--fixed ") if cli else ("free=", "fixed=")
    aliases = {**ALIASES, "stiffness": "stiffness_n_per_m", "length": "length_m"}

    def full(name: str) -> str:
        return aliases.get(name, name)

    seen: dict[str, str] = {}
    for name in free or []:
        if full(name) in seen:
            raise InputError(
                f"{free_word}names {full(name)} twice ({seen[full(name)]}, {name}); give each "
                "parameter once",
                parameter="free",
            )
        seen[full(name)] = name
    held: dict[str, str] = {}
    for name, value in (fixed or {}).items():
        if full(name) in held:
            raise InputError(
                f"{fixed_word}holds {full(name)} twice ({held[full(name)]}, {name}={value:g}); "
                "give each parameter once",
                parameter="fixed",
            )
        held[full(name)] = f"{name}={value:g}"
        if full(name) in seen:
            raise InputError(
                f"{full(name)} is both identified ({free_word}{seen[full(name)]}) and held "
                f"({fixed_word}{name}={value:g}); drop it from one of them",
                parameter="fixed",
            )
        if full(name) in _LOSSES and value < 0.0:
            raise InputError(
                f"{fixed_word}{name}={value:g} holds a loss negative, which feeds energy in (a "
                "passive spring only loses it); give 0 or more",
                parameter="fixed",
            )
