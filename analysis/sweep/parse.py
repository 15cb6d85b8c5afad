"""Reading a sweep file: the tables, their keys, the axes and every point, before any run.

:func:`load_sweep` parses and validates the *whole* file: unknown keys, wrong types, empty
ranges and every point's parameters, state and sampling, each refusal naming the key and its
line (``sweeps/README.md`` has the schema).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from swingspring_mj.analysis.sweep._toml import SweepFile
from swingspring_mj.analysis.sweep.axes import axis_values
from swingspring_mj.analysis.sweep.budget import check_budget, estimate
from swingspring_mj.analysis.sweep.points import resolve_point
from swingspring_mj.analysis.sweep.spec import (
    AXES,
    BASE_ONLY,
    BOB_SHAPES,
    DEFAULT_CHUNK_SIZE,
    DEFAULTS,
    DURATION_SCALINGS,
    INTEGRATORS,
    POSITIVE,
    SWEEP_KEYS,
    SweepSpec,
    describe,
)
from swingspring_mj.core._errors import InputError, SwingSpringError
from swingspring_mj.core._state import PAPER_STATE
from swingspring_mj.measure._run_length import RUN_CYCLES  # light: no scipy in the parent

__all__ = ["load_sweep", "parse_sweep"]


def load_sweep(
    path: str | os.PathLike, *, allow_long: bool = False, duration: float | None = None
) -> SweepSpec:
    """Read and validate a sweep file; refusals name the key and its line.

    The points are counted and their work estimated from the axes before any is built
    (:mod:`.budget`): a sweep beyond the limits is refused unless ``allow_long``.
    ``duration`` (s) replaces the file's ``[base] duration`` (a quick look at a long sweep;
    ``duration_scaling`` still applies); it is part of the sweep, so of its hash.

    Raises
    ------
    SwingSpringError
        For an unreadable file, invalid TOML, unknown keys, wrong types, empty ranges, a
        sweep beyond the budget, or any point whose parameters, state or sampling an engine
        would refuse.
    """
    from swingspring_mj.core._io import MAX_SWEEP_BYTES, read_input_bytes

    path = Path(path)
    if not os.path.lexists(path):
        raise InputError(f"sweep file {str(path)!r} does not exist")
    # a device, a FIFO or a huge file is refused before it is read (/dev/zero has no end)
    raw = read_input_bytes(path, "sweep file", MAX_SWEEP_BYTES)
    try:
        # utf-8-sig: a byte-order mark (Windows editors write one) is not TOML's first statement
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"cannot read the sweep file {str(path)!r}: {exc}") from None
    return parse_sweep(text, str(path), allow_long=allow_long, duration=duration)


def parse_sweep(
    text: str,
    source: str = "<sweep>",
    *,
    allow_long: bool = False,
    duration: float | None = None,
) -> SweepSpec:
    """Validate a sweep given as TOML text (see :func:`load_sweep`)."""
    f = SweepFile(text, source)
    for key in f.data:
        if key not in ("sweep", "base", "axes"):
            raise f.fail(
                (key,), f"unknown table or key {key!r}; a sweep file has [sweep], [base], [axes]"
            )
    sweep, base_raw, axes_raw = f.table("sweep"), f.table("base"), f.table("axes")
    f.unknown("sweep", sweep, SWEEP_KEYS)
    f.unknown("base", base_raw, set(AXES) | BASE_ONLY)
    for key in axes_raw:
        if key in BASE_ONLY:
            raise f.fail(
                ("axes", key),
                f"{key!r} is not a number to sweep: fix it in [base] (one sweep file per value)",
            )
    f.unknown("axes", axes_raw, AXES)
    if duration is not None:
        base_raw = _override_duration(source, base_raw, axes_raw, duration)
    header = _sweep_table(f, sweep)
    _check_exclusive(f, base_raw, axes_raw)
    base = _base_values(f, base_raw, axes_raw)
    axes = _axes_values(f, axes_raw, header["mode"])
    engines = header.pop("engines")
    _check_integrator_engines(f, engines, base)
    # count and cost first, from the axes: a huge grid is refused before it is built
    cost = estimate(engines, header["mode"], header["chunk_size"], base, axes)
    check_budget(cost, source, allow_long=allow_long)
    points, notes = _points(f, engines, base, axes, header["mode"])
    _check_point_mass_engines(f, engines, points)
    return SweepSpec(
        **header,
        engines=tuple(engines),
        base=base,
        axes=axes,
        points=points,
        source=source,
        warnings=tuple(notes),
        estimate=cost,
    )


def _sweep_table(f: SweepFile, sweep: dict[str, Any]) -> dict[str, Any]:
    """``name``, ``description``, ``engines`` (a list), ``mode`` and ``chunk_size``."""
    from swingspring_mj._engines import ENGINES

    name = f.string(("sweep", "name"), sweep.get("name", Path(f.source).stem))
    description = f.string(("sweep", "description"), sweep.get("description", ""))
    if "engines" not in sweep:
        raise f.fail(("sweep",), f"[sweep] needs engines = [...] (from {', '.join(ENGINES)})")
    engines = sweep["engines"]
    if not isinstance(engines, list) or not engines:
        raise f.fail(
            ("sweep", "engines"), f"give a non-empty list of engines from {', '.join(ENGINES)}"
        )
    for e in engines:
        f.string(("sweep", "engines"), e, tuple(ENGINES))
    if len(set(engines)) != len(engines):
        raise f.fail(("sweep", "engines"), "an engine is listed twice")
    mode = f.string(("sweep", "mode"), sweep.get("mode", "grid"), ("grid", "list"))
    chunk_size = f.whole(
        ("sweep", "chunk_size"), sweep.get("chunk_size", DEFAULT_CHUNK_SIZE), minimum=1
    )
    return {
        "name": name,
        "description": description,
        "engines": engines,
        "mode": mode,
        "chunk_size": chunk_size,
    }


def _override_duration(
    source: str, base_raw: dict[str, Any], axes_raw: dict[str, Any], duration: float
) -> dict[str, Any]:
    """``[base]`` with ``duration`` (s) in place of the file's; refused for a swept duration."""
    if isinstance(duration, bool) or not isinstance(duration, (int, float)):
        raise InputError(
            f"duration {duration!r} is not allowed: give a number of seconds",
            parameter="duration",
        )
    if not (math.isfinite(duration) and duration > 0):
        raise InputError(
            f"duration = {duration!r} s is not allowed: it must be positive and finite",
            parameter="duration",
        )
    if "duration" in axes_raw:
        raise InputError(
            f"{source}: the duration is swept in [axes], so it cannot be replaced by one "
            "value; run the file as it is, or edit its [axes] duration",
            parameter="duration",
        )
    return {**base_raw, "duration": float(duration)}


def _check_exclusive(f: SweepFile, base_raw: dict[str, Any], axes_raw: dict[str, Any]) -> None:
    """A key is fixed or swept, not both; ``k``/``tuning`` and ``ydot0``/``J_over_N`` exclude."""
    for key in base_raw:
        if key in axes_raw:
            raise f.fail(
                ("axes", key),
                f"{key!r} is both fixed in [base] (line {f.lines.line(('base', key))}) and "
                "swept in [axes]; keep one",
            )
    present = set(base_raw) | set(axes_raw)
    for a, b in (("k", "tuning"), ("ydot0", "J_over_N")):
        if a in present and b in present:
            table = "axes" if b in axes_raw else "base"
            raise f.fail(
                (table, b),
                f"{a!r} and {b!r} both set the same thing; give one of them"
                + (" (tuning sets k = 4 tuning^2 m g / l)" if a == "k" else ""),
            )


def _base_values(f: SweepFile, base_raw: dict[str, Any], axes_raw: dict[str, Any]):
    """The fixed values, typed, with the defaults of what neither table sets."""
    base: dict[str, Any] = {}
    for key, value in base_raw.items():
        path = ("base", key)
        if key == "ic":
            if not isinstance(value, list) or len(value) != 6:
                raise f.fail(path, "give six numbers [x, y, z, vx, vy, vz] (m, m/s)")
            base["ic"] = [f.number(path, v) for v in value]
        elif key == "duration_scaling":
            base[key] = f.string(path, value, DURATION_SCALINGS)
        elif key == "bob_shape":
            base[key] = f.string(path, value, BOB_SHAPES)
        elif key == "integrator":
            base[key] = f.string(path, value)
            if value not in INTEGRATORS:
                raise f.fail(
                    path,
                    f"{value!r} is not one of MuJoCo's integrators; choose one of "
                    f"{', '.join(INTEGRATORS)} (spelled as MuJoCo's XML spells them; without "
                    "the key the model's RK4 runs)",
                )
        elif key == "air":
            if not isinstance(value, bool):
                raise f.fail(path, "give true (standard air) or false")
            base[key] = value
        else:
            base[key] = f.number(path, value, positive=key in POSITIVE)
    base.setdefault("ic", list(PAPER_STATE.as_array().tolist()))
    for key, value in DEFAULTS.items():
        if key not in axes_raw:
            base.setdefault(key, value)
    base.setdefault("duration_scaling", "none")
    if base["duration_scaling"] != "none" and "scale" not in set(base_raw) | set(axes_raw):
        raise f.fail(
            ("base", "duration_scaling"), "duration_scaling needs a scale (in [axes] or [base])"
        )
    return base


def _axes_values(f: SweepFile, axes_raw: dict[str, Any], mode: str):
    """The values of every axis; in ``list`` mode they must have equal lengths."""
    axes = {name: axis_values(f, name, raw, mode) for name, raw in axes_raw.items()}
    if mode == "list" and axes:
        lengths = {k: len(v) for k, v in axes.items()}
        if len(set(lengths.values())) > 1:
            first = next(iter(axes))
            other = next(k for k in axes if lengths[k] != lengths[first])
            raise f.fail(
                ("axes", other),
                f"mode = 'list' takes the axes together, so they need equal lengths: "
                f"{first} has {lengths[first]} values, {other} has {lengths[other]} (use "
                "mode = 'grid' for every combination)",
            )
    return axes


def _check_integrator_engines(f: SweepFile, engines: list[str], base: dict[str, Any]) -> None:
    """``integrator`` chooses MuJoCo's integrator: refused with any other engine, which steps
    its own equations with its own integrator (``dt`` is the one step setting they share)."""
    from swingspring_mj._engines import ENGINE_INFO

    if "integrator" not in base:
        return
    others = [e for e in engines if "integrator" not in ENGINE_INFO[e].options]
    if others:
        raise f.fail(
            ("base", "integrator"),
            f"integrator sets MuJoCo's integrator, which the {others[0]} engine does not use "
            "(it integrates its own equations); run this sweep with engines = ['mujoco'] only, "
            "or remove integrator",
        )


def _check_point_mass_engines(f: SweepFile, engines: list[str], points: list[dict]) -> None:
    """Refuse an engine that models the point mass only when *every* point is a real spring:
    none of its runs could succeed. (When some points are the point mass, its runs at the real
    spring's points are recorded as failed runs with the reason, and the others run.)"""
    from swingspring_mj._engines import ENGINE_INFO, check_engine_options
    from swingspring_mj.core.real_spring.options import SpringOptions

    others = [e for e in engines if not ENGINE_INFO[e].real_spring]
    if not others or not points or any(p.get("options") is None for p in points):
        return
    try:
        check_engine_options(others[0], SpringOptions(**points[0]["options"]))
    except SwingSpringError as exc:
        raise f.fail(
            ("sweep", "engines"),
            f"every point of this sweep is a real spring, and {exc}; run it with "
            "engines = ['mujoco'] only",
        ) from None


def _points(f: SweepFile, engines, base, axes, mode) -> tuple[list[dict[str, Any]], list[str]]:
    """Every point resolved, and a note on the points too short to measure."""

    names = list(axes)
    if mode == "list":
        combos = list(zip(*axes.values(), strict=True)) if axes else [()]
    else:
        combos = [
            tuple(axes[n][i] for n, i in zip(names, idx, strict=True))
            for idx in np.ndindex(*(len(axes[n]) for n in names))
        ]
    points = []
    short: list[str] = []
    for index, combo in enumerate(combos):
        coords = dict(zip(names, combo, strict=True))
        point = resolve_point(f, index, coords, engines, base, axes)
        period = point["theory"]["modulation_period_s"]
        if period is not None and point["duration"] < RUN_CYCLES * period:
            short.append(
                f"{describe(coords)}: {point['duration']:g} s < {RUN_CYCLES:g} x {period:.4g} s"
            )
        points.append(point)
    notes = []
    if short:
        notes.append(
            f"{len(short)} of {len(points)} points run for fewer than {RUN_CYCLES:g} modulation "
            f"cycles (closed-form estimate), so their precession cannot be measured "
            f"({'; '.join(short[:3])}{'; ...' if len(short) > 3 else ''}); lengthen "
            "duration or set duration_scaling = 'inverse-scale'"
        )
    return points, notes
