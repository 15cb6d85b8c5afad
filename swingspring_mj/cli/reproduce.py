"""The ``swingspring reproduce`` command: every figure and number of the paper, headless.

It reproduces the paper, whose model is the point mass on a massless, lossless spring, and
refuses the real-spring options with what to use instead (``compare``, ``precession``): its
figures, its report's reasoning (the rigid body against the cubic equations, ``mujoco`` checked
against ``exact``) and its convergence check are about that idealisation.
"""

from __future__ import annotations

import argparse
import shlex

from swingspring_mj.analysis.reproduce import FORMATS, reproduce
from swingspring_mj.cli._spring_options import add_spring_options, asked_flags

REFUSAL = (
    "reproduce does not take {flags}: it reproduces the paper's figures and numbers, which are "
    "for the paper's idealisation (a point mass on a massless, lossless spring); for the real "
    "spring run `swingspring compare {flags}` (every engine against it; --plot for a figure) or "
    "`swingspring precession {flags}`"
)


def run(args: argparse.Namespace) -> int:
    from swingspring_mj.core._errors import InputError

    flags = asked_flags(args)
    if flags:  # before any work
        raise InputError(REFUSAL.format(flags=shlex.join(flags)))
    formats = ("png",) if args.format == "png" else ("png", args.format)
    reproduce(args.out, formats=formats, quick=args.quick, force=args.force)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``reproduce`` sub-command to the ``swingspring`` parser."""
    p = sub.add_parser(
        "reproduce",
        help="every figure and number of the paper, headless",
        description="Every figure and number of the paper, headless: ten figures, report.md "
        "and results.json. The paper's model is the point mass on a massless, lossless "
        "spring, so the real-spring options (--spring-mass, --bob-radius, --air, ...) are "
        "refused here: run the real spring with `swingspring compare` or `swingspring "
        "precession` and the same options.",
    )
    p.add_argument("--out", default="results", metavar="DIR", help="output folder (results/)")
    p.add_argument(
        "--format", choices=FORMATS, default="png", help="figure format besides PNG (png)"
    )
    p.add_argument("--quick", action="store_true", help="a shortened case (420 s) for smoke tests")
    p.add_argument("--force", action="store_true", help="write into a non-empty folder")
    # parsed so that they are refused with the reason, not as unknown words; not in --help
    add_spring_options(p, hidden=True)
    p.set_defaults(func=run)
