"""What every command shares: the parameter and run options, turning them into library
objects, the flag of each library parameter, JSON output and the exit statuses.

This is the only place in the project that knows flag names.
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130

FLAGS: dict[str, str] = {
    "m": "--mass",
    "l": "--length",
    "g": "--gravity",
    "k": "--stiffness",
    "state": "--ic",
    "duration": "--duration",
    "dt": "--dt",
    "sample_dt": "--sample-dt",
    "engine": "--engine",
    "force": "--force",
    "out": "--out",
    "azimuth": "--azimuth",
    "allow_long": "--allow-long",
}
"""Library parameter (``SwingSpringError.parameter``) -> the flag that sets it.

Commands add their own entries with :func:`add_flags` when they register."""


def add_flags(**flags: str) -> None:
    """Register ``parameter=flag`` pairs of one command (e.g. ``exaggerate="--exaggerate"``)."""
    FLAGS.update(flags)


def describe_error(exc: Exception) -> str:
    """The one-line message of a library error, with the flag of the value at fault."""
    message = str(exc)
    flag = FLAGS.get(getattr(exc, "parameter", None) or "")
    if flag and flag not in message:
        message = f"{message} (set with {flag})"
    return message


def add_params(p: argparse.ArgumentParser) -> None:
    """``--mass --length --gravity --stiffness`` (default the paper's case)."""
    g = p.add_argument_group("spring parameters (default: the paper's case)")
    g.add_argument("--mass", type=float, default=1.0, metavar="M", help="bob mass, kg (1)")
    g.add_argument(
        "--length", type=float, default=1.0, metavar="L", help="equilibrium length, m (1)"
    )
    g.add_argument(
        "--gravity", type=float, default=math.pi**2, metavar="G", help="gravity, m/s^2 (pi^2)"
    )
    g.add_argument(
        "--stiffness",
        type=float,
        default=4 * math.pi**2,
        metavar="K",
        help="spring constant, N/m (4 pi^2)",
    )


def add_ic(p: argparse.ArgumentParser | Any, help: str | None = None) -> None:
    """``--ic X Y Z VX VY VZ``."""
    p.add_argument(
        "--ic",
        type=float,
        nargs=6,
        metavar=("X", "Y", "Z", "VX", "VY", "VZ"),
        help=help
        or "initial state in paper coordinates (m, m/s; z up from equilibrium); "
        "default the paper's 0.006 0 0.012 0 0.00489 0",
    )


def add_run(p: argparse.ArgumentParser, *, duration: float = 1000.0) -> None:
    """``--ic --duration --dt --sample-dt --allow-long``."""
    g = p.add_argument_group("run")
    add_ic(g)
    g.add_argument(
        "--duration",
        type=float,
        default=duration,
        metavar="S",
        help=f"simulated time, s ({duration:g})",
    )
    g.add_argument(
        "--dt",
        type=float,
        default=None,
        metavar="S",
        help=(
            "MuJoCo RK4 time step, s (0.00125; a segmented coil 0.0025 unless its fastest mode "
            "needs less); the fixed step of exact/cubic"
        ),
    )
    g.add_argument(
        "--sample-dt",
        type=float,
        default=0.05,
        metavar="S",
        help="output sampling interval, s; a multiple of --dt (0.05)",
    )
    g.add_argument(
        "--allow-long",
        action="store_true",
        help="run even beyond the budget (samples over 2 GiB, or an estimated hour of work)",
    )


def add_engine(p: argparse.ArgumentParser, *, what: str = "engine") -> None:
    """``--engine`` with the registry's names (default mujoco)."""
    from swingspring_mj._engines import ENGINES

    p.add_argument("--engine", choices=ENGINES, default="mujoco", help=f"{what} (mujoco)")


def params_from(args: argparse.Namespace):
    """The :class:`~swingspring_mj.SpringParams` of the parsed options."""
    from swingspring_mj.core._params import SpringParams

    return SpringParams(m=args.mass, l=args.length, g=args.gravity, k=args.stiffness)


def state_from(args: argparse.Namespace):
    """The :class:`~swingspring_mj.InitialState` of ``--ic`` (the paper's when absent)."""
    from swingspring_mj.core._state import PAPER_STATE, InitialState

    return PAPER_STATE if args.ic is None else InitialState.from_array(args.ic)


def checked_run(args: argparse.Namespace):
    """Parameters and state of the run, with every check of :func:`~swingspring_mj.check_run`
    made before any costly set-up."""
    from swingspring_mj._engines import check_run

    params, state = params_from(args), state_from(args)
    check_run(args.engine, state, params, **run_settings(args))
    return params, state


def run_settings(args: argparse.Namespace) -> dict[str, Any]:
    """The run options as keywords of :func:`~swingspring_mj.simulate` (and ``check_run``):
    ``duration``, ``sample_dt``, ``dt``, ``allow_long`` (and ``budget`` when
    :func:`swingspring_mj.cli.main` was given one).

    A duration that is not a whole number of sample intervals is not silently cut: after the
    run, :func:`note_duration` says that it ended at the last sample."""
    settings = {
        "duration": args.duration,
        "sample_dt": args.sample_dt,
        "dt": args.dt,
        "allow_long": args.allow_long,
    }
    if getattr(args, "budget", None) is not None:
        settings["budget"] = args.budget
    return settings


def note_duration(args: argparse.Namespace) -> None:
    """After a run: warn when ``--duration`` is not a whole number of ``--sample-dt`` (the run
    ended at the last sample before it), so a duration is never cut silently."""
    _warn_if_duration_is_cut(args.duration, args.sample_dt)


def _warn_if_duration_is_cut(duration: float, sample_dt: float) -> None:
    import warnings

    try:
        intervals = float(duration) / float(sample_dt)
    except (TypeError, ValueError, ZeroDivisionError, OverflowError):
        return  # the library's checks name the bad value
    if not (math.isfinite(intervals) and 1.0 <= intervals < 1e15):
        return
    whole = math.floor(intervals * (1.0 + 1e-12))
    if intervals - whole > 1e-9 * intervals:
        warnings.warn(
            f"--duration {duration:g} s is not a multiple of --sample-dt {sample_dt:g} s: the "
            f"run ends at the last sample, t = {whole * sample_dt:g} s",
            stacklevel=1,  # one place: said once however many times a command checks
        )


def run_engine(args: argparse.Namespace, engine: str | None = None):
    """Simulate the run the options describe; a :class:`~swingspring_mj.Trajectory`."""
    from swingspring_mj._engines import simulate

    traj = simulate(
        engine or args.engine, state_from(args), params_from(args), **run_settings(args)
    )
    note_duration(args)
    return traj


def _json_default(obj):
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj)}")


def dumps(obj) -> str:
    """JSON with numpy scalars and arrays converted."""
    return json.dumps(obj, default=_json_default, indent=2)
