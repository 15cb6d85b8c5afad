"""What every command shares: the parameter and run options, turning them into library
objects, the flag of each library parameter, JSON output and the exit statuses.

This is the only place in the project that knows flag names.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any

EXIT_RUN_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130

_FLAGS_DEST = "_library_flags"  # the namespace entry of a command's own parameter -> flag


def _schema_flags() -> dict[str, str]:
    """Library parameter -> flag of every schema field (spring, real spring, run)."""
    from swingspring_mj.core._params import SpringParams
    from swingspring_mj.core._schema import RunSettings, options_of
    from swingspring_mj.core.real_spring.options import SpringOptions

    return {
        name: opt.flag
        for cls in (SpringParams, RunSettings, SpringOptions)
        for name, (opt, _) in options_of(cls).items()
        if opt.flag is not None
    }


FLAGS: Mapping[str, str] = MappingProxyType(
    {
        **_schema_flags(),
        "state": "--ic",
        "engine": "--engine",
        "force": "--force",
        "out": "--out",
        "plot": "--plot",  # the figure beside a command's result (measure, compare, fit)
        "azimuth": "--azimuth",
    }
)
"""Library parameter (``SwingSpringError.parameter``) -> the flag that sets it, for the flags
every command shares (the schema's and a few more); read-only.

A command's own flags are registered on its parser with :func:`add_flags` when it is built."""


def add_flags(parser: argparse.ArgumentParser, **flags: str) -> None:
    """Register ``parameter=flag`` pairs of one command on its parser (e.g.
    ``exaggerate="--exaggerate"``); :func:`describe_error` finds them in the parsed namespace."""
    known = dict(parser.get_default(_FLAGS_DEST) or {})
    known.update(flags)
    parser.set_defaults(**{_FLAGS_DEST: known})


def command_flags(args: argparse.Namespace | None = None) -> dict[str, str]:
    """Library parameter -> flag: :data:`FLAGS` and the flags of the command that parsed
    ``args`` (of every command when ``args`` is None, which builds the whole parser)."""
    if args is not None:
        return {**FLAGS, **(getattr(args, _FLAGS_DEST, None) or {})}
    from swingspring_mj.cli import build_parser

    parser = build_parser()
    out = dict(FLAGS)
    for action in parser._subparsers._group_actions if parser._subparsers else ():
        for sub in getattr(action, "choices", {}).values():
            out.update(sub.get_default(_FLAGS_DEST) or {})
    return out


def exit_status(exc: Exception) -> int:
    """The exit status of a library error: 1 for a run that failed
    (:class:`~swingspring_mj.RunFailed`), 2 for bad input (anything else)."""
    from swingspring_mj.core._errors import RunFailed

    return EXIT_RUN_FAILED if isinstance(exc, RunFailed) else EXIT_BAD_INPUT


def describe_error(exc: Exception, args: argparse.Namespace | None = None) -> str:
    """The one-line message of a library error, with the flag of the value at fault (among the
    flags of the command that parsed ``args``; of any command when not given)."""
    message = str(exc)
    flag = command_flags(args).get(getattr(exc, "parameter", None) or "")
    if flag and flag not in message:
        message = f"{message} (set with {flag})"
    return message


def dest_of(flag: str) -> str:
    """The namespace attribute of ``flag`` (as argparse makes it: ``--spring-mass`` ->
    ``spring_mass``)."""
    return flag.lstrip("-").replace("-", "_")


def cli_default(opt: Any, default: Any) -> Any:
    """The parser's default of a schema field (its own ``cli_default``, else the library's)."""
    return default if opt.cli_default == "same" else opt.cli_default


def add_options(
    group: Any,
    cls: type,
    *,
    names: Sequence[str] | None = None,
    defaults: dict[str, Any] | None = None,
    hidden: bool = False,
) -> None:
    """Arguments for the fields of the schema dataclass ``cls`` (``SpringParams``,
    ``RunSettings``, ``SpringOptions``): flag, type, default, metavar and ``--help`` line from
    each field's :class:`~swingspring_mj.core._schema.Option`.

    ``names`` picks fields (in field order), ``defaults`` overrides the parser's default of some
    (``duration=20.0``), ``hidden`` parses them without listing them in ``--help``.
    """
    from swingspring_mj.core._schema import format_number, options_of

    for name, (opt, default) in options_of(cls).items():
        if opt.flag is None or (names is not None and name not in names):
            continue
        value = (defaults or {}).get(name, cli_default(opt, default))
        note = opt.note or (format_number(value) if isinstance(value, float) else "")
        unit = f", {opt.unit}" if opt.unit else ""
        text = f"{opt.description}{unit}" + (f" ({note})" if note else "")
        kw: dict[str, Any] = {"help": argparse.SUPPRESS if hidden else text}
        if opt.kind == "bool":
            group.add_argument(opt.flag, action="store_true", **kw)
        elif opt.kind == "choice":
            group.add_argument(opt.flag, choices=opt.choices, default=value, **kw)
        else:
            kind = int if opt.kind == "int" else float
            group.add_argument(opt.flag, type=kind, default=value, metavar=opt.metavar, **kw)


def add_params(p: argparse.ArgumentParser) -> None:
    """``--mass --length --gravity --stiffness`` (default the paper's case)."""
    from swingspring_mj.core._params import SpringParams

    add_options(p.add_argument_group("spring parameters (default: the paper's case)"), SpringParams)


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
    from swingspring_mj.core._schema import RunSettings

    g = p.add_argument_group("run")
    add_ic(g)
    add_options(g, RunSettings, names=("duration", "dt"), defaults={"duration": duration})
    add_options(g, RunSettings, names=("sample_dt", "allow_long"))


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
    from swingspring_mj.core._schema import RunSettings, options_of

    settings = {
        name: getattr(args, dest_of(opt.flag)) for name, (opt, _) in options_of(RunSettings).items()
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
