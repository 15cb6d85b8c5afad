"""The ``swingspring model`` command: the MJCF file of any spring, point mass or real."""

from __future__ import annotations

import argparse

from swingspring_mj.cli._common import add_params, params_from
from swingspring_mj.cli._spring_options import add_spring_options


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``model`` sub-command to the ``swingspring`` parser."""
    from swingspring_mj.cli import COMMANDS  # the one help line of the command

    p = subparsers.add_parser(
        "model",
        help=COMMANDS["model"][1],
        description="Write the MuJoCo model (MJCF) that the mujoco engine runs for the given "
        "spring and real-spring options, at full precision, with the engine's default time step "
        "and the keyframes 'paper' (the paper's initial state, the coil straight) and 'rest'. "
        "Open it with: python -m mujoco.viewer --mjcf FILE.xml; simulate, precession, compare, "
        "render and info take it back with --model FILE.xml.",
    )
    p.add_argument("--out", required=True, metavar="FILE.xml", help="the MJCF file to write")
    p.add_argument("--force", action="store_true", help="overwrite an existing file")
    p.add_argument(
        "--dt",
        type=float,
        default=None,
        metavar="S",
        help="time step, s (the engine's default: 0.00125; a segmented coil's own)",
    )
    add_params(p)
    add_spring_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """``swingspring model``: check the spring, write its MJCF."""
    from swingspring_mj.cli._spring_options import spring_options_from
    from swingspring_mj.core._mjcf import write_model

    params = params_from(args)
    options = spring_options_from(args)
    path, dt = write_model(args.out, params, options, dt=args.dt, force=args.force)
    print(f"wrote {path} ({options.describe()}; time step {dt:g} s; keyframes paper, rest)")
    print(f"open it with: python -m mujoco.viewer --mjcf {path}")
    return 0
