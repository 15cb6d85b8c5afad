"""The ``swingspring`` command line: one module per command in this package.

Every command speaks physical units (s, m, kg, N/m, degrees). Bad input exits with status 2 and
a one-line message, never a traceback; a run that failed (diverged, through the pivot) exits with
1 and one line; an interrupted run exits with 130 and leaves no file.

Two entry points: :func:`main` runs one command line and returns its exit status, changing no
process-wide state (for tests and for programs that embed the command line);
:func:`console_main`, the ``swingspring`` console script and ``python -m swingspring_mj``, first
installs the process's hooks (SIGINT and SIGTERM raise :class:`Interrupted`, so a terminated
run cleans up like an interrupted one; warnings print as one ``swingspring: warning:`` line;
MuJoCo imports whatever ``MUJOCO_GL`` holds) and then runs :func:`main`.

The table :data:`COMMANDS` names each command's module and one-line help. Only the module of
the command being run is imported (``swingspring --help`` imports none of them), so start-up
stays fast whatever the heavy commands need. A new command is one module with
``register(subparsers)`` (which adds its sub-parser with ``set_defaults(func=run)``) and one line
here.
"""

from __future__ import annotations

import argparse
import importlib
import re
import signal
import sys
import warnings
from collections.abc import Sequence
from typing import TYPE_CHECKING

from swingspring_mj.cli._common import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    describe_error,
    dumps,
    exit_status,
)

if TYPE_CHECKING:
    from swingspring_mj._run_checks import Budget

__all__ = [
    "COMMANDS",
    "EXIT_BAD_INPUT",
    "EXIT_INTERRUPTED",
    "Interrupted",
    "build_parser",
    "console_main",
    "dumps",
    "install_process_hooks",
    "main",
]

COMMANDS: dict[str, tuple[str, str]] = {
    "info": ("info", "parameters, derived quantities and invariants"),
    "simulate": ("simulate", "run one engine and write its trajectory"),
    "precession": ("precession", "measure the stepwise precession per modulation cycle"),
    "measure": (
        "measure",
        "measure the precession per cycle of a stored or tracked trajectory file",
    ),
    "compare": ("compare", "run every engine from one state and compare them with mujoco"),
    "tune": ("tune", "the bob mass (or stiffness) that makes a real spring resonant"),
    "model": ("model", "write the MJCF file of a spring (point mass or real) for MuJoCo's viewer"),
    "sweep": ("sweep", "run a sweep file (engines x axes) into one NetCDF result, resumably"),
    "precession-map": (
        "precession_map",
        "map of the precession per cycle over the scaled invariants, with MuJoCo checks",
    ),
    "reproduce": ("reproduce", "every figure and number of the paper, headless"),
    "render": (
        "render",
        "MuJoCo movie (MP4 or GIF) of the spring: side and top views, trail, overlay",
    ),
    "swing-plane": (
        "swing_plane",
        "animated top view (MP4 or GIF): path, instantaneous ellipse, azimuth trace",
    ),
    "monodromy": ("monodromy", "the precession step followed round the pinched torus (monodromy)"),
    "track": ("track", "track the bob in a video (MP4/MOV/AVI/MKV) into a t,x,y CSV for measure"),
    "calibrate": ("calibrate", "camera intrinsics and lens distortion from chessboard images"),
}
"""Command name -> (module in this package, one-line help)."""


def _command_in(argv: Sequence[str]) -> str | None:
    """The command named in ``argv`` (the first word that is not an option), if any."""
    for word in argv:
        if not word.startswith("-"):
            return word if word in COMMANDS else None
    return None


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; ``command`` gets its full sub-parser, the others a one-line entry.

    With ``command=None`` every sub-parser is built in full (for documentation and tests).
    """
    parser = argparse.ArgumentParser(
        prog="swingspring",
        description="The resonant swinging spring (Holm & Lynch) in MuJoCo, with reference "
        "engines and the stepwise-precession analysis.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, help_line) in COMMANDS.items():
        if command is None or name == command:
            importlib.import_module(f"{__name__}.{module}").register(sub)
        else:
            sub.add_parser(name, help=help_line)
    for p in (parser, *sub.choices.values()):
        # argparse takes "-1e-3" or "-inf" for an option, not a value (its own pattern knows
        # only "-1" and "-0.5"): a negative number in any notation is a value here
        p._negative_number_matcher = _NEGATIVE_NUMBER
    return parser


_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.I)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"swingspring: warning: {message}", file=sys.stderr)


class Interrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM, raised by the console script's signal handlers.

    A subclass, not :class:`KeyboardInterrupt` itself: under ``python -m``, CPython marks a
    ``KeyboardInterrupt`` that leaves code run by ``exec`` of a string (a dataclass or
    namedtuple being created, for example) as unhandled even when :func:`main` catches it
    later, and then ends the process by SIGINT (return code -2) instead of with the exit
    status 130. It checks the exact type only.
    """


def _interrupt(signum: int, frame) -> None:
    raise Interrupted(signal.Signals(signum).name)


def install_process_hooks() -> None:
    """The console script's process-wide hooks (never installed by :func:`main`).

    SIGINT and SIGTERM raise :class:`Interrupted` (a :class:`KeyboardInterrupt`), so a
    terminated run cleans up like an interrupted one (no half-written output) and exits with
    130 wherever the signal landed; an inherited ``SIG_IGN`` for SIGINT (a background job)
    stays. A warning prints as one ``swingspring: warning: ...`` line on stderr. MuJoCo is made
    importable whatever ``MUJOCO_GL`` holds (the commands that draw nothing need no GL;
    :func:`swingspring_mj.core._mujoco_gl.prepare_mujoco_import`).
    """
    from swingspring_mj.core._mujoco_gl import prepare_mujoco_import

    signal.signal(signal.SIGTERM, _interrupt)
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _interrupt)
    warnings.showwarning = _show_warning
    prepare_mujoco_import()


def console_main() -> int:
    """Entry point of the ``swingspring`` console script and of ``python -m swingspring_mj``.

    Installs the process's hooks (:func:`install_process_hooks`) before anything else, then
    runs :func:`main` on ``sys.argv``; returns its exit status.
    """
    install_process_hooks()
    return main()


def main(argv: Sequence[str] | None = None, *, budget: Budget | None = None) -> int:
    """Run one ``swingspring`` command line; returns the exit status.

    Changes no process-wide state (signal handlers, warning display): the console script
    (:func:`console_main`) installs those. Warnings reach Python's ``warnings`` machinery as
    they are (a test sees them with ``pytest.warns``).

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after ``swingspring`` (default ``sys.argv[1:]``).
    budget : swingspring_mj._run_checks.Budget, optional
        The limits a run's estimate must stay within unless ``--allow-long`` (default
        :data:`swingspring_mj._run_checks.DEFAULT_BUDGET`: 2 GiB of samples, an hour).

    Returns
    -------
    int
        0 on success, 2 for bad input, 130 when interrupted (``KeyboardInterrupt``).
    """
    from swingspring_mj.core._errors import SwingSpringError

    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(_command_in(argv) or "")
    args = parser.parse_args(argv)
    if budget is not None:
        args.budget = budget
    try:
        return int(args.func(args) or 0)
    except SwingSpringError as exc:
        print(f"swingspring: error: {describe_error(exc, args)}", file=sys.stderr)
        return exit_status(exc)
    except KeyboardInterrupt:
        print("swingspring: interrupted; no output was written", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return 0
    except OSError as exc:  # last line of defence: a file error the library did not word
        print(f"swingspring: error: {_describe_os_error(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT


def _describe_os_error(exc: OSError) -> str:
    """``PATH: CAUSE (errno NAME)`` (or the cause alone when no file is named)."""
    import errno
    import os

    cause = (exc.strerror or str(exc).strip() or type(exc).__name__).splitlines()[0]
    if exc.errno in errno.errorcode:
        cause = f"{cause} (errno {errno.errorcode[exc.errno]})"
    if exc.filename is None:
        return cause
    return f"{os.fsdecode(exc.filename)}: {cause}"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(console_main())
