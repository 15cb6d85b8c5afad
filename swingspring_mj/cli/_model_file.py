"""``--model FILE.xml`` (and ``--key NAME``) of the commands that run or describe a spring: the
spring of an MJCF file written by ``swingspring model`` or ``swingspring fit --save-model``
(:func:`~swingspring_mj.core._model_file.load_model_file`).

The file sets the whole spring (``m, l, g, k``, the coil, the bob, the losses), so a physical
option given with it is refused by name; :func:`add_model_option` marks the parser defaults of
those options so that a value given on the command line is told from the default even when it
equals it. The run starts from ``--ic`` when given, else the file's keyframe ``--key`` (default
``fit_start``, else its first keyframe, else the paper's state).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Any

from swingspring_mj.cli._common import add_flags, params_from, state_from
from swingspring_mj.cli._spring_options import check_spring_run, engine_kwargs


class _DefaultFloat(float):
    """A parser default (not given on the command line), equal to its value."""


class _DefaultStr(str):
    """A parser default (not given on the command line), equal to its value."""


def _physical_flags() -> dict[str, str]:
    """Namespace attribute -> flag of every option the file sets (spring, real spring)."""
    from swingspring_mj.cli._common import dest_of
    from swingspring_mj.core._params import SpringParams
    from swingspring_mj.core._schema import options_of
    from swingspring_mj.core.real_spring.options import SpringOptions

    out = {
        dest_of(opt.flag): opt.flag
        for cls in (SpringParams, SpringOptions)
        for opt, _ in options_of(cls).values()
        if opt.flag is not None
    }
    out["air"] = "--air"
    return out


_MODEL_HELP = (
    "the spring of an MJCF file (swingspring model --out, swingspring fit --save-model): "
    "mujoco runs the file itself (its coil, bob, losses, time step); the other engines and the "
    "theory its equivalent point mass (the true l, the file's own swing and bounce "
    "frequencies). Not with the spring or real-spring options"
)


def add_model_option(
    p: argparse.ArgumentParser, *, start: bool = True, help: str | None = None
) -> None:
    """``--model FILE.xml`` (and with ``start`` ``--key NAME``; ``help`` its help line when
    the command does something else with the file than run it); call it after the spring and
    real-spring options are added, whose defaults it marks (:func:`given_flags`)."""
    g = p.add_argument_group("model file")
    g.add_argument("--model", metavar="FILE.xml", default=None, help=help or _MODEL_HELP)
    flags = {"model": "--model"}
    if start:
        g.add_argument(
            "--key",
            metavar="NAME",
            default=None,
            help="the file's keyframe to start from (default fit_start, else the first; --ic "
            "starts from a state of its own)",
        )
        flags["key"] = "--key"
    add_flags(p, **flags)
    physical = _physical_flags()
    for action in p._actions:
        if action.dest in physical:
            if isinstance(action.default, float):
                action.default = _DefaultFloat(action.default)
            elif isinstance(action.default, str):
                action.default = _DefaultStr(action.default)


def add_model_refusal(p: argparse.ArgumentParser, reason: str) -> None:
    """A hidden ``--model FILE.xml`` for a command that does not take a model file, so that
    :func:`refuse_model_file` refuses it with ``reason`` (not argparse's "unrecognized
    arguments")."""
    p.add_argument("--model", metavar="FILE.xml", default=None, help=argparse.SUPPRESS)
    p.set_defaults(model_refusal=reason)


def refuse_model_file(args: argparse.Namespace, command: str) -> None:
    """Refuse ``--model`` of a command registered with :func:`add_model_refusal`."""
    if getattr(args, "model", None) is not None:
        from swingspring_mj.core._errors import InputError

        raise InputError(
            f"swingspring {command} does not take --model {args.model}: {args.model_refusal}"
        )


def given_flags(args: argparse.Namespace) -> list[str]:
    """The spring and real-spring flags given on the command line (whatever their value)."""
    out = []
    for dest, flag in _physical_flags().items():
        value = getattr(args, dest, None)
        if value is None or value is False or isinstance(value, (_DefaultFloat, _DefaultStr)):
            continue
        out.append(flag)
    return out


def model_file_from(args: argparse.Namespace):
    """The :class:`~swingspring_mj.core._model_file.ModelFile` of ``--model`` (None without
    it), refused with any physical option beside it."""
    from swingspring_mj.core._errors import InputError

    path = getattr(args, "model", None)
    if path is None:
        if getattr(args, "key", None) is not None:
            raise InputError("--key picks a keyframe of a model file: add --model FILE.xml")
        return None
    given = given_flags(args)
    if given:
        raise InputError(
            f"{', '.join(given)} {'conflicts' if len(given) == 1 else 'conflict'} with --model "
            f"{path}: the file sets the whole spring (m, l, g, k, coil, bob, losses); leave "
            f"{'it' if len(given) == 1 else 'them'} out, or leave out --model",
            parameter="model",
        )
    from swingspring_mj.core._model_file import load_model_file

    return load_model_file(path)


def file_state(args: argparse.Namespace, mf):
    """The initial state of a run of ``mf``: ``--ic``, else the keyframe ``--key`` (default
    ``fit_start``, else the first), else the paper's."""
    from swingspring_mj.core._errors import InputError

    key = getattr(args, "key", None)
    if getattr(args, "ic", None) is not None:
        if key is not None:
            raise InputError("--ic and --key both give the initial state: give one of them")
        return state_from(args)
    return mf.start(key)


def start_label(args: argparse.Namespace, mf) -> str:
    """Where the run of ``mf`` starts, in words."""
    if getattr(args, "ic", None) is not None:
        return "--ic"
    key = getattr(args, "key", None) or mf.start_key
    return f"keyframe {key!r}" if key else "the paper's state (the file has no keyframe)"


def file_line(args: argparse.Namespace, mf, engine: str) -> str:
    """The ``model file`` line of a command's summary: the file, what it is, what ``engine``
    runs of it and where the run starts."""
    runs = "the file" if engine == "mujoco" else "its equivalent point mass"
    return f"model file    {mf.path} ({mf.describe()}; runs {runs}; from {start_label(args, mf)})"


@dataclass(frozen=True)
class RunSpring:
    """The spring of a run: ``params`` and ``state`` for the engine, its ``kwargs`` for
    :func:`~swingspring_mj.simulate` (``options=`` or ``model_file=``), the real-spring
    ``options`` of the flags (None with a file) and the ``model_file`` (or None)."""

    params: Any
    state: Any
    kwargs: dict
    options: Any
    model_file: Any


def run_spring(args: argparse.Namespace, engine: str | None = None) -> RunSpring:
    """The spring the run of ``engine`` (default ``--engine``) takes: the options' (the
    parameters and the real-spring options), or the file's with ``--model`` (mujoco runs the
    file; the other engines its equivalent point mass)."""
    from swingspring_mj._engines import engine_info

    engine = engine or args.engine
    mf = model_file_from(args)
    if mf is None:
        options = check_spring_run(args, engine)
        return RunSpring(params_from(args), state_from(args), engine_kwargs(options), options, None)
    if "model_file" in engine_info(engine).options:
        params, kwargs = mf.params, {"model_file": mf}
    else:
        params, kwargs = mf.equivalent_point_mass(), {}
    return RunSpring(params, file_state(args, mf), kwargs, None, mf)


def spring_as_options(args: argparse.Namespace, mf, command: str, engine: str = "mujoco"):
    """``(params, options, dt)`` of ``--model`` for a command whose runs are built from the
    parameters and real-spring options (in worker processes: ``monodromy``,
    ``precession-map``'s spot checks): the file's, which the loader checked the file to be the
    project's model of, at the file's time step unless ``--dt``; an engine other than mujoco
    takes the equivalent point mass. A file the options cannot rebuild (losses they do not
    hold, a fit's drag on the point bob; an integrator other than RK4) is refused."""
    from swingspring_mj.core._errors import InputError

    if engine != "mujoco":
        return mf.equivalent_point_mass(), None, args.dt
    options = mf.options
    held = dict.fromkeys(mf.losses, 0.0)
    if options is not None:
        held.update(
            spring_damping_n_s_per_m=options.damping_ns_per_m,
            air_density_kg_m3=options.air_density_kg_m3,
            air_viscosity_pa_s=options.air_viscosity_pa_s,
        )
    extra = [k for k, v in mf.losses.items() if v != held[k]]
    if extra or mf.integrator != "RK4":
        what = (
            f"losses ({', '.join(extra)}) are not those of real-spring options (a fit's drag "
            "on the point bob)"
            if extra
            else f"integrator is {mf.integrator}, not RK4"
        )
        raise InputError(
            f"{command} cannot run {mf.path}: its {what}, and its runs are built in worker "
            "processes from the spring's parameters and options; run the file with "
            "swingspring precession --model, or give real-spring options",
            parameter="model",
        )
    return mf.params, options, mf.timestep if args.dt is None else args.dt


def file_report(args: argparse.Namespace, mf, engine: str) -> dict[str, Any]:
    """The ``model_file`` object of a command's JSON output."""
    from swingspring_mj.measure._measure import EQUIVALENT_POINT_MASS

    runs = (
        "the file's own model"
        if engine == "mujoco"
        else (EQUIVALENT_POINT_MASS if mf.is_real else "the file's point mass without losses")
    )
    return {
        "path": str(mf.path),
        "kind": mf.kind,
        "description": mf.describe(),
        "params": mf.params.as_dict(),
        "spring_options": None if mf.options is None else mf.options.as_dict(),
        "losses": dict(mf.losses),
        "timestep_s": mf.timestep,
        "integrator": mf.integrator,
        "keyframes": list(mf.keyframes),
        "start": start_label(args, mf),
        "engine_runs": runs,
    }
