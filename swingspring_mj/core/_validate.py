"""The one home of the numeric input checks: every library function validates through these,
so every message has the same shape (the quantity, its value and unit, what is allowed, the fix)
and carries ``parameter`` for the CLI to name its flag."""

from __future__ import annotations

import math

from swingspring_mj.core._errors import InputError

__all__ = ["finite", "is_number", "non_negative_finite", "positive_finite", "vectors"]


def is_number(value: object) -> bool:
    """True for a real number (int, float, a numpy scalar or 0-d array), False for a bool, a
    string, a container: a quantity is never ``True`` or ``"10"`` (which ``float`` accepts)."""
    if isinstance(value, (bool, str, bytes, bytearray, dict, list, tuple, set)):
        return False
    if getattr(value, "dtype", None) is not None and value.dtype.kind not in "iuf":
        return False  # a numpy bool, string or object
    return hasattr(value, "__float__")


def _number(value: object, what: str, unit: str, parameter: str | None) -> float:
    try:
        if not is_number(value):
            raise TypeError
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise InputError(
            f"{what} = {value!r} is not a number; give a finite value"
            + (f" in {unit}" if unit else ""),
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


def vectors(value: object, name: str, last: int, unit: str, *, parameter: str | None = None):
    """``value`` as a float array of shape ``(..., last)`` (one vector or a series of them);
    refuses strings, None, bools and other shapes with an :class:`InputError` naming ``name``
    (numpy's own error would be "could not convert string to float" or a broadcast)."""
    import numpy as np

    try:
        if value is None or isinstance(value, (str, bytes, dict)):
            raise TypeError
        raw = np.asarray(value)
        if raw.dtype.kind not in "iuf":
            raise TypeError  # bools, strings, objects
        arr = raw.astype(float)
    except (TypeError, ValueError, OverflowError):
        raise InputError(
            f"{name} = {value!r} is not an array of numbers; give {last} numbers ({unit}) per "
            f"sample, shape ({last},) or (n, {last})",
            parameter=parameter or name,
        ) from None
    if arr.ndim == 0 or arr.shape[-1] != last:
        raise InputError(
            f"{name} has shape {arr.shape}; give {last} numbers ({unit}) per sample, shape "
            f"({last},) or (n, {last})",
            parameter=parameter or name,
        )
    return arr
