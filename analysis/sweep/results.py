"""The result of a sweep: one NetCDF file (xarray) and a CSV table beside it, from the records."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from swingspring_mj.analysis.sweep.chunk import INT_VARIABLES, RUN_VARIABLES, num
from swingspring_mj.analysis.sweep.executors import import_extra
from swingspring_mj.analysis.sweep.spec import AXES, COMPONENTS, OPTION_KEYS, UNITS, SweepSpec
from swingspring_mj.core._io import software_versions
from swingspring_mj.core._params import SpringParams

__all__ = ["csv_path_for", "csv_text", "dataset", "netcdf_bytes", "netcdf_engine"]


def dataset(spec: SweepSpec, records: list[dict[str, Any]]):
    """The xarray Dataset of a finished sweep (coordinates, per-point and per-run variables)."""
    xr = import_extra("xarray")
    data_vars, coords, attrs = _contents(spec, records)
    return xr.Dataset(data_vars=data_vars, coords=coords, attrs=attrs)


def netcdf_bytes(spec: SweepSpec, records: list[dict[str, Any]], engine: str) -> bytes:
    """The NetCDF file of a finished sweep, in memory.

    With the ``netcdf4`` engine the file is written by netCDF4 directly, laid out as xarray's
    ``to_netcdf`` lays out :func:`dataset` (the same dimensions, variables, types, fill values,
    attributes and ``coordinates`` attributes, in the same order; tests/test_sweep.py compares
    the two): xarray itself costs a sweep ~1.5 s of CPU to import, most of it pandas and the
    dask and distributed modules it loads whenever they are installed (issue 24.5).
    """
    if engine != "netcdf4":
        return bytes(dataset(spec, records).to_netcdf(engine=engine))
    import netCDF4

    data_vars, coords, attrs = _contents(spec, records)
    variables = {**data_vars, **coords}  # xarray's order: the data, then the coordinates
    variables = {k: _variable(k, v) for k, v in variables.items()}
    dims: dict[str, int] = {}
    for dim_names, values, _ in variables.values():
        for d, n in zip(dim_names, values.shape, strict=True):
            dims.setdefault(d, n)
    # xarray's CF encoding: a coordinate that is not a dimension (an axis along "point") is
    # named in the "coordinates" attribute of every variable that has its dimensions
    extra = sorted(k for k in coords if variables[k][0] != (k,))
    nc = netCDF4.Dataset("<sweep>", mode="w", format="NETCDF4", memory=0)
    try:
        for key, value in attrs.items():
            nc.setncattr(key, value)
        for d, n in dims.items():
            nc.createDimension(d, n)
        for name, (dim_names, values, var_attrs) in variables.items():
            var_attrs = dict(var_attrs)
            listed = [
                c
                for c in extra
                if name not in extra
                and name not in dim_names
                and set(variables[c][0]) <= set(dim_names)
            ]
            if listed:
                var_attrs["coordinates"] = " ".join(listed)
            text = values.dtype.kind in "UO"
            var = nc.createVariable(
                name,
                str if text else values.dtype,
                dim_names,
                zlib=False,
                complevel=4,
                shuffle=True,
                fletcher32=False,
                contiguous=False,
                chunksizes=None,
                endian="native",
                least_significant_digit=None,
                fill_value=np.nan if values.dtype.kind == "f" else None,
            )
            var.setncatts(var_attrs)
            var.set_auto_maskandscale(False)
            var[...] = values.astype(object) if text else values
    except BaseException:
        nc.close()
        raise
    return bytes(nc.close())


def _variable(name: str, v: Any) -> tuple[tuple[str, ...], np.ndarray, dict[str, Any]]:
    """``(dims, values, attrs)`` of a data variable or coordinate as :func:`_contents` gives
    it (a tuple, or a bare list or array: a dimension coordinate)."""
    if isinstance(v, tuple):
        dim_names, values, *rest = v
        dim_names = (dim_names,) if isinstance(dim_names, str) else tuple(dim_names)
        return dim_names, np.asarray(values), dict(rest[0]) if rest else {}
    values = np.asarray(v)
    if values.dtype.kind == "U":
        values = values.astype(str)
    return (name,), values, {}


def _contents(
    spec: SweepSpec, records: list[dict[str, Any]]
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """The data variables, coordinates and attributes of the sweep's result."""
    data_vars = {**_run_variables(spec, records), **_point_variables(spec)}
    ok = int(sum(r["status"] == "ok" for r in records))
    attrs = {
        "title": f"swingspring-mj sweep {spec.name!r}",
        "description": spec.description,
        "source": "swingspring-mj sweep (Holm & Lynch resonant swinging spring)",
        "sweep_file": spec.source,
        "sweep_mode": spec.mode,
        "engines": " ".join(spec.engines),
        "sweep_spec": json.dumps(spec.normalised(), sort_keys=True),
        "sweep_spec_sha256": spec.spec_hash,
        "versions": json.dumps(software_versions(), sort_keys=True),
        "runs": len(records),
        "runs_ok": ok,
        "comment": "precession per modulation cycle from the conic-fit azimuth of every engine; "
        "errors are against the mujoco run of the same point (NaN without one); status 'ok' "
        "or the reason a run or its measurement failed",
    }
    fixed = fixed_options(spec)
    if fixed:
        # the real spring's fixed options (swept ones are coordinates); sweeps/README.md
        attrs["spring_options"] = json.dumps(fixed, sort_keys=True)
        attrs.update({f"spring_option_{k}": _attr(v) for k, v in fixed.items()})
    if "integrator" in spec.base:
        attrs["integrator"] = spec.base["integrator"]  # MuJoCo's (the model's RK4 when absent)
    return data_vars, _coordinates(spec), attrs


def fixed_options(spec: SweepSpec) -> dict[str, Any]:
    """The real-spring option keys given in ``[base]``, as the file gives them."""
    return {k: spec.base[k] for k in sorted(OPTION_KEYS) if k in spec.base}


def _attr(value: Any) -> Any:
    # netCDF attributes hold numbers and strings, not booleans
    return int(value) if isinstance(value, bool) else value


def _run_variables(spec: SweepSpec, records: list[dict[str, Any]]) -> dict[str, Any]:
    """The per-run variables, shape (engine, *point shape): numbers, status and warnings."""
    shape = spec.shape
    n_e = len(spec.engines)
    engine_index = {e: i for i, e in enumerate(spec.engines)}
    run_dims = ("engine", *spec.dims)
    run = {
        name: np.full((n_e, spec.n_points), -1 if name in INT_VARIABLES else np.nan)
        for name, _, _ in RUN_VARIABLES
    }
    status = np.full((n_e, spec.n_points), "missing", dtype=object)
    note = np.full((n_e, spec.n_points), "", dtype=object)
    for r in records:
        i, j = engine_index[r["engine"]], r["point"]
        for name, value in r["values"].items():
            run[name][i, j] = value
        status[i, j] = r["status"]
        note[i, j] = r["warning"]

    data_vars: dict[str, Any] = {}
    for name, units, long_name in RUN_VARIABLES:
        arr = run[name].astype(np.int32 if name in INT_VARIABLES else float)
        attrs = {"units": units, "long_name": long_name}
        data_vars[name] = (run_dims, arr.reshape((n_e, *shape)), attrs)
    data_vars["status"] = (
        run_dims,
        status.astype(str).reshape((n_e, *shape)),
        {"long_name": "'ok', or why the run or its measurement failed"},
    )
    data_vars["warning"] = (
        run_dims,
        note.astype(str).reshape((n_e, *shape)),
        {"long_name": "warnings raised by the run (e.g. amplitude outside the averaged theory)"},
    )
    return data_vars


# name -> (value of a point, units, long name): the per-point variables
_POINT_VARIABLES: dict[str, tuple[Any, str, str]] = {
    "m": (lambda p: p["params"]["m"], "kg", "bob mass"),
    "l": (lambda p: p["params"]["l"], "m", "equilibrium length"),
    "g": (lambda p: p["params"]["g"], "m s-2", "gravity"),
    "k": (lambda p: p["params"]["k"], "N m-1", "spring constant"),
    "tuning": (
        lambda p: SpringParams(**p["params"]).tuning,
        "1",
        "tuning ratio omega_Z / (2 omega_R)",
    ),
    "duration_s": (lambda p: p["duration"], "s", "simulated time"),
    "sample_dt_s": (lambda p: p["sample_dt"], "s", "output sampling interval"),
    "dt_s": (
        lambda p: math.nan if p["dt"] is None else p["dt"],
        "s",
        "time step given (NaN: engine defaults, MuJoCo 0.00125 s, exact/cubic adaptive)",
    ),
    "H0": (lambda p: p["invariants"]["H"], "m3", "initial H = Re{(a^2+b^2) c*}"),
    "J0": (lambda p: p["invariants"]["J"], "m2", "initial J = Im{a b*}"),
    "N0": (lambda p: p["invariants"]["N"], "m2", "initial N = |a|^2+|b|^2+4|c|^2"),
    "theory_modulation_period_s": (
        lambda p: num(p["theory"]["modulation_period_s"]),
        "s",
        "closed-form modulation period (NaN off resonance)",
    ),
    "theory_precession_per_cycle_deg": (
        lambda p: num(p["theory"]["precession_per_cycle_deg"]),
        "degree",
        "Lynch's precession per period, closed form (NaN off resonance)",
    ),
}


def _point_variables(spec: SweepSpec) -> dict[str, Any]:
    """The per-point variables (parameters, sampling, invariants, theory, initial state)."""
    shape, dims = spec.shape, spec.dims
    data_vars: dict[str, Any] = {}
    for name, (fn, units, long_name) in _POINT_VARIABLES.items():
        if name in spec.axes:
            continue  # already a coordinate of its own
        values = np.array([fn(p) for p in spec.points], dtype=float).reshape(shape)
        data_vars[name] = (dims, values, {"units": units, "long_name": long_name})
    if any(p.get("options") is not None for p in spec.points):
        options = [json.dumps(p.get("options"), sort_keys=True) for p in spec.points]
        data_vars["spring_options"] = (
            dims,
            np.array(options, dtype=str).reshape(shape),
            {"long_name": "the point's SpringOptions as JSON (null: the point mass)"},
        )
    ic = np.array([p["ic"] for p in spec.points]).reshape((*shape, 6))
    data_vars["ic"] = (
        (*dims, "component"),
        ic,
        {"units": "m, m s-1", "long_name": "initial state x, y, z, vx, vy, vz (paper coords)"},
    )
    return data_vars


def _coordinates(spec: SweepSpec) -> dict[str, Any]:
    """Engines, state components and the axes (their own dimensions, or along ``point``)."""
    coords: dict[str, Any] = {"engine": list(spec.engines), "component": list(COMPONENTS)}
    for name, values in spec.axes.items():
        attrs = {"units": UNITS[name], "long_name": AXES[name]}
        coords[name] = (name if spec.mode == "grid" else "point", np.array(values), attrs)
    if spec.mode == "list":
        coords["point"] = np.arange(spec.n_points)
    return coords


def csv_text(spec: SweepSpec, records: list[dict[str, Any]]) -> str:
    """One row per run: the axes, the point's parameters and state, the measured numbers."""
    by_point = {p["index"]: p for p in spec.points}
    names = [n for n, _, _ in RUN_VARIABLES]
    # a swept parameter is already a column of its own
    param_cols = [c for c in ("m", "l", "g", "k", "tuning") if c not in spec.axes]
    fixed = fixed_options(spec)  # the swept options are axis columns already
    integrator = ["integrator"] if "integrator" in spec.base else []
    header = [
        "engine",
        *(["point"] if spec.mode == "list" else []),
        *spec.axes,
        *param_cols,
        *fixed,
        "duration_s",
        "sample_dt_s",
        "dt_s",
        *integrator,
        *(f"{c}0" for c in COMPONENTS),
        "H0",
        "J0",
        "N0",
        "theory_modulation_period_s",
        "theory_precession_per_cycle_deg",
        *names,
        "status",
        "warning",
    ]

    def fmt(v: Any) -> str:
        if v is None:
            return ""
        if isinstance(v, float):
            return "" if math.isnan(v) else repr(v)
        return str(v)

    order = {e: i for i, e in enumerate(spec.engines)}
    rows = sorted(records, key=lambda r: (order[r["engine"]], r["point"]))
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        p = by_point[r["point"]]
        params = SpringParams(**p["params"])
        values = r["values"]
        w.writerow(
            [
                r["engine"],
                *([p["index"]] if spec.mode == "list" else []),
                *(fmt(p["coords"][a]) for a in spec.axes),
                *(fmt(params.tuning if c == "tuning" else p["params"][c]) for c in param_cols),
                *(fmt(v) for v in fixed.values()),
                fmt(p["duration"]),
                fmt(p["sample_dt"]),
                fmt(p["dt"]),
                *(p["integrator"] for _ in integrator),
                *(fmt(x) for x in p["ic"]),
                *(fmt(p["invariants"][k]) for k in ("H", "J", "N")),
                fmt(p["theory"]["modulation_period_s"]),
                fmt(p["theory"]["precession_per_cycle_deg"]),
                *(
                    ("" if values[n] == -1 else str(values[n]))
                    if n in INT_VARIABLES
                    else fmt(float(values[n]))
                    for n in names
                ),
                r["status"],
                r["warning"],
            ]
        )
    return buf.getvalue()


def netcdf_engine() -> str:
    for module, engine in (("netCDF4", "netcdf4"), ("h5netcdf", "h5netcdf")):
        with contextlib.suppress(ImportError):
            __import__(module)
            return engine
    import_extra("netCDF4")
    raise AssertionError("unreachable")


def csv_path_for(out: Path) -> Path:
    """The CSV table written beside the NetCDF file ``out``: ``<stem>.csv`` (a 255-byte
    ``<stem>.nc`` makes that 256 bytes: then its stem is cut and marked with a hash of the name,
    :func:`~swingspring_mj.core._io.sibling_name`)."""
    from swingspring_mj.core._io import sibling_name

    return out.with_name(sibling_name(out.stem, ".csv"))
