"""The one home of the numeric input checks: every library function validates through these,
so every message has the same shape (the quantity, its value and unit, what is allowed, the fix)
and carries ``parameter`` for the CLI to name its flag."""

from __future__ import annotations

import math

from swingspring_mj.core._errors import InputError

__all__ = ["finite", "non_negative_finite", "positive_finite"]


def _number(value: object, what: str, unit: str, parameter: str | None) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise InputError(
            f"{what} = {value!r} is not a number; give a finite value in {unit}",
            parameter=parameter,
        ) from None
    return v


def finite(value: object, what: str, unit: str, *, parameter: str | None = None) -> float:
    """``value`` as a float; refuses non-numbers, NaN and infinities."""
    v = _number(value, what, unit, parameter)
    if not math.isfinite(v):
        raise InputError(
            f"{what} = {value!r} {unit} is not allowed: it must be finite", parameter=parameter
        )
    return v


def positive_finite(value: object, what: str, unit: str, *, parameter: str | None = None) -> float:
    """``value`` as a float > 0; refuses zero, negatives, NaN, infinities and non-numbers.

    ``what`` names the quantity in words (``"mass m"``), ``unit`` its unit (``"kg"``),
    ``parameter`` the keyword of the API (``"m"``), which the CLI turns into its flag.
    """
    v = _number(value, what, unit, parameter)
    if not math.isfinite(v) or v <= 0.0:
        raise InputError(
            f"{what} = {value!r} {unit} is not allowed: it must be positive and finite",
            parameter=parameter,
        )
    return v


def non_negative_finite(
    value: object, what: str, unit: str, *, parameter: str | None = None
) -> float:
    """``value`` as a float >= 0 (e.g. a trail length, a damping coefficient)."""
    v = _number(value, what, unit, parameter)
    if not math.isfinite(v) or v < 0.0:
        raise InputError(
            f"{what} = {value!r} {unit} is not allowed: it must be zero or positive and finite",
            parameter=parameter,
        )
    return v
