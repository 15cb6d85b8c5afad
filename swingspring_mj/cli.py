"""The ``swingspring`` command line.

Every command speaks physical units (s, m, kg, N/m, degrees). Bad input exits with status 2 and
a one-line message, never a traceback; an interrupted run exits with 130 and leaves no file.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import time
import warnings
from collections.abc import Callable, Sequence

import numpy as np

from ._errors import SwingSpringError

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


# ----------------------------------------------------------------------------- shared options
def _add_params(p: argparse.ArgumentParser) -> None:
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


def _add_run(p: argparse.ArgumentParser, *, duration: float = 1000.0) -> None:
    g = p.add_argument_group("run")
    g.add_argument(
        "--ic",
        type=float,
        nargs=6,
        metavar=("X", "Y", "Z", "VX", "VY", "VZ"),
        help="initial state in paper coordinates (m, m/s; z up from equilibrium); "
        "default the paper's 0.006 0 0.012 0 0.00489 0",
    )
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
        help="MuJoCo RK4 time step, s (0.00125); the fixed step of exact/cubic",
    )
    g.add_argument(
        "--sample-dt",
        type=float,
        default=0.05,
        metavar="S",
        help="output sampling interval, s; a multiple of --dt (0.05)",
    )


def _params(args: argparse.Namespace):
    from ._params import SpringParams

    return SpringParams(m=args.mass, l=args.length, g=args.gravity, k=args.stiffness)


def _state(args: argparse.Namespace):
    from ._state import PAPER_STATE, InitialState

    return PAPER_STATE if args.ic is None else InitialState.from_array(args.ic)


def _run(args: argparse.Namespace, engine: str):
    from ._engines import simulate

    return simulate(
        engine,
        _state(args),
        _params(args),
        duration=args.duration,
        sample_dt=args.sample_dt,
        dt=args.dt,
    )


# ----------------------------------------------------------------------------- commands
def cmd_info(args: argparse.Namespace) -> int:
    from ._envelopes import envelopes_from_state, invariants

    params = _params(args)
    state = _state(args)
    print("swinging spring parameters")
    for key, unit in (("m", "kg"), ("l", "m"), ("g", "m/s^2"), ("k", "N/m")):
        print(f"  {key:<9} = {getattr(params, key):.10g} {unit}")
    print("derived")
    units = {
        "omega_R": "rad/s",
        "omega_Z": "rad/s",
        "l0": "m",
        "lambda": "1/(m s^2)",
        "kappa": "1/(m s)",
        "tuning": "(omega_Z / 2 omega_R)",
        "period_R": "s",
        "period_Z": "s",
    }
    for key, value in params.derived().items():
        print(f"  {key:<9} = {value:.10g} {units[key]}")
    print("initial state (paper coordinates)")
    print(f"  pos = {state.pos} m, vel = {state.vel} m/s")
    inv = invariants(envelopes_from_state(state.pos, state.vel, params.omega_R))
    print("invariants (numerical-results normalisation)")
    print(f"  H = {float(inv.H):.6g} m^3, J = {float(inv.J):.6g} m^2, N = {float(inv.N):.6g} m^2")
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    from ._io import TRAJECTORY_EXTENSIONS, check_output_path, write_trajectory

    check_output_path(args.out, force=args.force, extensions=TRAJECTORY_EXTENSIONS)
    start = time.perf_counter()
    traj = _run(args, args.engine)
    wall = time.perf_counter() - start
    path = write_trajectory(traj, args.out, force=args.force)
    e0 = traj.energy[0]
    drift = np.max(np.abs(traj.energy - e0)) / abs(e0) if e0 else float("nan")
    h0 = traj.angular_momentum[0]
    print(f"engine        {traj.engine}")
    print(f"samples       {traj.n} over {traj.duration:g} s (every {args.sample_dt:g} s)")
    print(f"energy        {e0:.10g} J ({traj.energy_kind})")
    print(f"  max |dE|/E  {drift:.3g}")
    if h0:
        dh = np.max(np.abs(traj.angular_momentum - h0)) / abs(h0)
        print(f"ang. momentum {h0:.10g} kg m^2/s, max |dh|/h {dh:.3g}")
    print(f"wall time     {wall:.2f} s")
    print(f"wrote         {path}")
    return 0


def cmd_precession(args: argparse.Namespace) -> int:
    from ._measure import measure_precession, precession_report

    start = time.perf_counter()
    traj = _run(args, args.engine)
    result = measure_precession(traj, azimuth=args.azimuth)
    report = precession_report(traj, result)
    report["wall_time_s"] = time.perf_counter() - start
    if args.json:
        print(dumps(report))
        return 0
    inv = report["invariants"]
    theory = report["theory"]
    print(
        f"engine                 {traj.engine}  ({traj.duration:g} s, sampled every "
        f"{report['sample_dt_s']:g} s; azimuth from the {result.azimuth_source} fit)"
    )
    print(
        f"invariants             H = {inv['H']:.4g} m^3, J = {inv['J']:.4g} m^2, "
        f"N = {inv['N']:.4g} m^2"
    )
    print(f"modulation period      {result.cycle_length_s:.4f} s (measured)", end="")
    if theory["modulation_period_s"] is not None:
        print(f"   closed form {theory['modulation_period_s']:.4f} s")
    else:
        print()
    print(f"precession per cycle   {result.mean_step_deg:+.5f} deg (measured)", end="")
    if theory["precession_per_cycle_deg"] is not None:
        print(f"   Lynch's Theta per period {theory['precession_per_cycle_deg']:+.5f} deg")
    else:
        print()
    print(f"cycles                 {result.n_cycles}")
    print(
        f"azimuth change         {result.total_change_deg:+.4f} deg between the first and "
        f"last plateau ({result.series_change_deg:+.4f} deg over the whole run)"
    )
    print(f"degenerate triples     {result.n_bridged} bridged")
    print()
    print("  cycle   plateau time (s)   azimuth (deg)   step (deg)")
    steps = [float("nan"), *result.steps_deg]
    for i, (tp, az) in enumerate(
        zip(result.plateau_times_s, result.plateau_azimuth_deg, strict=True)
    ):
        step = "" if i == 0 else f"{steps[i]:+12.5f}"
        print(f"  {i:5d}   {tp:16.3f}   {az:13.5f}   {step}")
    cons = report["conservation"]
    if cons is not None:
        print()
        print(
            "conservation (final / initial): "
            + ", ".join(f"{k} {v:.12f}" for k, v in cons.items() if v is not None)
        )
    return 0


# ----------------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    from ._engines import ENGINES

    parser = argparse.ArgumentParser(
        prog="swingspring",
        description="The resonant swinging spring (Holm & Lynch) in MuJoCo, with reference "
        "engines and the stepwise-precession analysis.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("info", help="parameters, derived quantities and invariants")
    _add_params(p)
    p.add_argument(
        "--ic",
        type=float,
        nargs=6,
        metavar=("X", "Y", "Z", "VX", "VY", "VZ"),
        help="initial state (default the paper's)",
    )
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("simulate", help="run one engine and write its trajectory")
    p.add_argument("--engine", choices=ENGINES, default="mujoco", help="engine (mujoco)")
    _add_run(p)
    _add_params(p)
    p.add_argument(
        "--out",
        required=True,
        metavar="FILE",
        help=".npz (t, pos, vel, meta) or .csv (t,x,y,z,vx,vy,vz)",
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("precession", help="measure the stepwise precession per modulation cycle")
    p.add_argument("--engine", choices=ENGINES, default="mujoco", help="engine (mujoco)")
    _add_run(p)
    _add_params(p)
    p.add_argument(
        "--azimuth",
        choices=("conic", "ellipse"),
        default="conic",
        help="azimuth from the three-point conic fit of x, y (any engine; default) "
        "or the instantaneous ellipse of the envelopes (modulation, closed-form)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_precession)

    registered = []
    for entry in _EXTRA_COMMANDS:
        register = entry.resolve() if isinstance(entry, _LazyCommand) else entry
        if register not in registered:  # the same command listed twice is added once
            registered.append(register)
            register(sub)
    return parser


class _LazyCommand:
    """A sub-command defined in ``module``'s ``register(subparsers)``, imported only when the
    parser is built (so ``swingspring info`` does not import the renderers or xarray)."""

    def __init__(self, module: str) -> None:
        self.module = module

    def resolve(self) -> Callable[[argparse._SubParsersAction], None]:
        import importlib

        return importlib.import_module(self.module).register


_EXTRA_COMMANDS: list = [
    _LazyCommand("swingspring_mj._compare"),
    _LazyCommand("swingspring_mj._sweep"),
    _LazyCommand("analysis.precession_map"),
    _LazyCommand("analysis.reproduce"),
    _LazyCommand("swingspring_mj._render"),
    _LazyCommand("swingspring_mj._swing_plane"),
]
"""Sub-commands defined outside this module, each added by its ``register(subparsers)``."""


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"swingspring: warning: {message}", file=sys.stderr)


def _terminate(signum, frame) -> None:
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``swingspring`` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    warnings.showwarning = _show_warning
    # a terminated run cleans up like an interrupted one (no half-written output)
    signal.signal(signal.SIGTERM, _terminate)
    try:
        return int(args.func(args) or 0)
    except SwingSpringError as exc:
        print(f"swingspring: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("swingspring: interrupted; no output was written", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return 0


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj)}")


def dumps(obj) -> str:
    """JSON with numpy scalars and arrays converted."""
    return json.dumps(obj, default=_json_default, indent=2)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
