"""How a :class:`~swingspring_mj.measure._tracked.TrackedResult` is shown: the JSON object, the
one-line summary and the table that ``swingspring measure`` prints."""

from __future__ import annotations

import math
from typing import Any

from swingspring_mj.measure._result import MEASUREMENT_JSON_KEYS

# the result is a TrackedResult (measure/_tracked.py), which imports this module: it is typed
# by what it has here, not imported (no import cycle, not even for the type checker)
TrackedResult = Any

__all__ = ["JSON_KEYS", "result_dict", "result_summary", "result_table"]

JSON_KEYS = (
    "precession_per_cycle_deg",
    "precession_per_cycle_stderr_deg",
    "precession_steps_deg",
    "modulation_period_s",
    "modulation_period_stderr_s",
    "cycles",
    "swing_frequency_hz",
    "bounce_frequency_hz",
    "tuning",
    "plateau_times_s",
    "plateau_azimuth_deg",
    "centre_m",
    "noise_m",
    "samples",
    "gaps",
    "method",
    "warnings",
    "decay",
)
"""The keys of :meth:`TrackedResult.as_dict`, in order (the ``measure --json`` object)."""

#: The attribute behind each JSON key where the two differ (two keys predate the names that
#: every precession measurement shares, :mod:`swingspring_mj.measure._result`).
_ATTRIBUTE = {key: name for name, key in MEASUREMENT_JSON_KEYS.items() if key != name}


def _plain(value: Any) -> Any:
    """A JSON value: arrays as lists of floats, a non-finite float as None."""
    import numpy as np

    if isinstance(value, np.ndarray):
        return [float(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def result_dict(result: TrackedResult, *, details: bool = False) -> dict[str, Any]:
    """The JSON object: exactly :data:`JSON_KEYS`; ``details=True`` adds the error arrays."""
    out: dict[str, Any] = {
        key: _plain(getattr(result, _ATTRIBUTE.get(key, key))) for key in JSON_KEYS
    }
    if details:
        out["details"] = {
            "step_stderr_deg": _plain(result.step_stderr_deg),
            "plateau_azimuth_stderr_deg": _plain(result.plateau_azimuth_stderr_deg),
            "plateau_halfwidth_s": _plain(float(result.plateau_halfwidth_s)),
            "maxima_times_s": _plain(result.maxima_times_s),
            "settings": result.settings,
        }
    return out


def result_summary(result: TrackedResult) -> str:
    """One line: mean step with its error, cycles, period."""
    err = result.precession_per_cycle_stderr_deg
    pm = f" +- {err:.2g}" if err is not None else ""
    return (
        f"{result.precession_per_cycle_deg:+.4f}{pm} deg/cycle over {result.n_cycles} cycles of "
        f"{result.modulation_period_s:.4g} s ({result.method})"
    )


def _value(v: float | None, spec: str, unit: str) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{v:{spec}}{unit}"


def _pm(err: float | None, unit: str) -> str:
    return "" if err is None else f" +- {err:.2g}{unit}"


def _summary_rows(r: TrackedResult) -> list[tuple[str, str]]:
    """The table's head: (label, value) pairs."""
    centre = ", ".join(f"{1e3 * c:.2f}" for c in r.centre_m)
    return [
        ("method", r.method),
        ("samples", f"{r.samples} ({r.gaps['count']} gaps, longest {r.gaps['longest_s']:.3g} s)"),
        ("swing frequency", _value(r.swing_frequency_hz, ".5f", " Hz")),
        ("bounce frequency", _value(r.bounce_frequency_hz, ".5f", " Hz")),
        ("tuning f_b / 2 f_s", _value(r.tuning, ".5f", "")),
        ("centre", f"({centre}) mm"),
        ("noise", f"{1e3 * r.noise_m:.3g} mm"),
        (
            "modulation period",
            _value(r.modulation_period_s, ".4f", " s") + _pm(r.modulation_period_stderr_s, " s"),
        ),
        ("cycles", str(r.n_cycles)),
        (
            "precession per cycle",
            _value(r.precession_per_cycle_deg, "+.4f", " deg")
            + _pm(r.precession_per_cycle_stderr_deg, " deg"),
        ),
    ]


def _cycle_lines(r: TrackedResult) -> list[str]:
    """One line per plateau: time, azimuth and the step into it, with its error where known.

    The ``+-`` column (one standard error of each step, from the plateau fits of the windowed
    method) is left out when no step has one: the conic fit of a simulation or of clean data
    gives per-step values only; the error of their mean above comes from their scatter.
    """
    errors = [float(e) for e in r.step_stderr_deg]
    with_err = any(math.isfinite(e) for e in errors)
    head = f"{'cycle':>5}  {'plateau t (s)':>13}  {'azimuth (deg)':>13}  {'step (deg)':>10}"
    lines = [head + (f"  {'+- (deg)':>8}" if with_err else "")]
    for i, (tp, az) in enumerate(zip(r.plateau_times_s, r.plateau_azimuth_deg, strict=True)):
        line = f"{i:>5}  {tp:>13.3f}  {az:>13.3f}"
        if i > 0:
            line += f"  {r.steps_deg[i - 1]:>+10.3f}"
            if with_err:
                se = errors[i - 1] if i - 1 < len(errors) else math.nan
                line += f"  {se:>8.2g}" if math.isfinite(se) else f"  {'n/a':>8}"
        lines.append(line)
    if with_err:
        lines.append("+-: one standard error of the step, from the fits of its two plateaus")
    else:
        lines.append(
            f"(no error per step from the {r.method} fit; the +- of the mean is from the "
            "steps' scatter)"
        )
    return lines


def result_table(result: TrackedResult) -> str:
    """The human-readable table printed by ``swingspring measure``, warnings last."""
    rows = _summary_rows(result)
    width = max(len(k) for k, _ in rows)
    lines = [f"{k:<{width}}  {v}" for k, v in rows]
    lines += ["", *_cycle_lines(result)]
    lines += [f"warning: {w}" for w in result.warnings]
    return "\n".join(lines)
