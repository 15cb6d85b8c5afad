"""The ``swingspring fit CLIP`` command: identify the spring of a clip with MuJoCo's
``mujoco.sysid`` (multiple shooting of the point-mass MJCF; docs/fit.md)."""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING

from swingspring_mj.cli._common import add_flags
from swingspring_mj.cli._spring_options import add_spring_options
from swingspring_mj.core._errors import InputError
from swingspring_mj.measure._units import LENGTH_UNITS, TIME_UNITS

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from swingspring_mj.core._trajectory import Trajectory
    from swingspring_mj.core.real_spring.options import SpringOptions
    from swingspring_mj.fit._fit import FitResult

#: Gravity when --gravity is not given, m/s^2 (the lab's; the paper's case is pi^2).
STANDARD_GRAVITY = 9.81


def _fixed(pairs: list[str]) -> dict[str, float]:
    out: dict[str, float] = {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = None
        if not sep or number is None:
            raise InputError(
                f"--fixed {pair!r} is not NAME=VALUE with a number (e.g. --fixed spring_damping=0)",
                parameter="fixed",
            )
        if name.strip() in out:  # a short and a full name: fit._names.check_names
            raise InputError(
                f"--fixed holds {name.strip()} twice ({name.strip()}={out[name.strip()]:g}, "
                f"{pair}); give each parameter once",
                parameter="fixed",
            )
        out[name.strip()] = number
    return out


#: ``camera_position_from`` of the JSON: where the camera's centre came from.
FROM_OPTION, FROM_TABLE = "--camera-position", "the tracked table"


def _camera_position(text: str | None) -> list[float] | None:
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3:
        raise InputError(
            f"--camera-position {text!r} is not X,Y,Z: give three numbers in m (a floor camera "
            "0.9 m below the bob's rest position: 0,0,-0.9)",
            parameter="camera_m",
        )
    return values


def _free(text: str | None) -> list[str] | None:
    if text is None:
        return None
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise InputError("--free needs at least one parameter name", parameter="free")
    return names


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``fit`` sub-command to the ``swingspring`` parser."""
    from swingspring_mj.fit._names import ALIASES, DEFAULT_FREE

    p = subparsers.add_parser(
        "fit",
        help="identify the spring of a clip (frequencies, losses, offset) with mujoco.sysid",
        description="Identify a MuJoCo model of the spring from a tracked or simulated clip "
        "(t,x,y[,z]; any file `measure` reads): the two small-oscillation frequencies, the "
        "losses and the origin offset with 95 %% intervals, by multiple shooting with "
        "mujoco.sysid, started from measure's own estimates; then the measured precession per "
        "cycle beside the identified model's and the second-order theory's. With the real-spring "
        "options (your spring's coil mass, segments, bob radius, ...: weighed and measured) "
        "the fit identifies that real spring's stiffness and length instead (docs/fit.md). "
        "Needs the extra swingspring-mj[fit] (mujoco[sysid]).",
    )
    add_flags(
        p,
        columns="--columns",
        units="--units",
        time_units="--time-units",
        free="--free",
        fixed="--fixed",
        train_until="--train-until",
        save_model="--save-model",
        m="--mass",
        g="--gravity",
        camera_m="--camera-position",
    )
    p.add_argument("clip", metavar="CLIP", help=".npz, .csv, .tsv or .txt table")
    p.add_argument("--columns", metavar="T,X,Y[,Z]", help="time and position columns")
    p.add_argument("--units", choices=tuple(LENGTH_UNITS), help="position unit (m)")
    p.add_argument("--time-units", choices=tuple(TIME_UNITS), help="time unit (s)")
    p.add_argument(
        "--mass", type=float, default=1.0, metavar="M", help="bob mass, kg (1; scales the losses)"
    )
    p.add_argument(
        "--gravity",
        type=float,
        default=None,
        metavar="G",
        help=f"gravity, m/s^2 ({STANDARD_GRAVITY}; a project .npz: its own); gives l = g/w_R^2",
    )
    p.add_argument(
        "--free",
        metavar="NAMES",
        help="comma-separated parameters to identify, of "
        + ", ".join(ALIASES)
        + " (default: "
        + ", ".join(n for n in ALIASES if ALIASES[n] in DEFAULT_FREE)
        + "; with the real-spring options stiffness and length in place of the two "
        "frequencies)",
    )
    p.add_argument(
        "--fixed",
        metavar="NAME=VALUE",
        action="append",
        default=[],
        help="hold a parameter at a value, SI units (repeatable)",
    )
    p.add_argument(
        "--train-until",
        type=float,
        metavar="S",
        help="fit the clip up to S seconds and predict the steps of the held-back cycles",
    )
    p.add_argument(
        "--camera-position",
        metavar="X,Y,Z",
        help="the centre of the camera that filmed the clip, m, in the clip's frame (its rest "
        "plane z = 0, z up): the fit projects its bob from there onto that plane as the "
        "tracker did; a floor camera D below the bob with track --scale is 0,0,-D. Without it "
        "a camera's perspective (the bounce's z/D magnification) biases the frequencies. "
        "Default: the centre in the table's header (track writes it when --camera CALIB.json "
        "fixes it); 'none' or --no-camera-position: no projection",
    )
    p.add_argument(
        "--no-camera-position",
        action="store_true",
        help="take the clip's positions as the bob's, without the camera's projection, even "
        "where the table's header gives the camera's centre",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE", help="figure: .png, .pdf or .svg")
    p.add_argument("--save-model", metavar="FILE.xml", help="write the identified MJCF")
    p.add_argument("--force", action="store_true", help="overwrite --plot / --save-model files")
    # the user's own spring (weighed and measured): the options of every other command; the
    # losses are not among them (the fit identifies them)
    add_spring_options(p, air=False)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``swingspring fit``; returns the exit status (errors raise SwingSpringError)."""
    import numpy as np

    from swingspring_mj.core._io import check_output_path
    from swingspring_mj.fit._solve import import_sysid

    import_sysid()
    if args.plot:
        check_output_path(
            args.plot, force=args.force, extensions=(".png", ".pdf", ".svg"), parameter="plot"
        )
    if args.save_model:
        check_output_path(
            args.save_model, force=args.force, extensions=(".xml",), parameter="save_model"
        )
    free, fixed = _free(args.free), _fixed(args.fixed)
    off = args.no_camera_position or (args.camera_position or "").strip().lower() == "none"
    if args.no_camera_position and args.camera_position is not None:
        raise InputError(
            f"--camera-position {args.camera_position} and --no-camera-position contradict "
            "each other: give one",
            parameter="camera_m",
        )
    camera = None if off else _camera_position(args.camera_position)
    from swingspring_mj.fit._names import check_names

    check_names(free, fixed, cli=True)
    from swingspring_mj.core._mujoco_runner import install_warning_handler

    # the fit's trial models may go unstable: MuJoCo's warnings stay off the console and out
    # of MUJOCO_LOG.TXT (the shooting sees the reset they cause: fit._shooting.unstable_rows)
    install_warning_handler()
    from swingspring_mj.cli._spring_options import real_spring_asked, spring_options_from

    options = spring_options_from(args) if real_spring_asked(args) else None
    if options is not None and options.is_point_mass:
        options = None
    from swingspring_mj.measure._tabular import read_any

    traj = read_any(args.clip, columns=args.columns, units=args.units, time_units=args.time_units)
    gravity = args.gravity
    if gravity is None:
        gravity = traj.params.g if traj.params_known else STANDARD_GRAVITY
    z = traj.pos[:, 2] if np.any(np.isfinite(traj.pos[:, 2])) else None
    source = FROM_OPTION if camera is not None else None
    if camera is None and not off and "camera_position_m" in traj.settings:
        # the centre track found from the calibration (an explicit option wins, none turns it off)
        camera, source = list(traj.settings["camera_position_m"]), FROM_TABLE
    try:
        result = _fit(args, traj, z, options, gravity, free, fixed, camera)
    except InputError as exc:
        if source == FROM_TABLE and getattr(exc, "parameter", None) == "camera_m":
            raise InputError(
                f"{exc} (the camera centre of the table's header; --no-camera-position leaves it "
                "out)",
                parameter="camera_m",
            ) from None
        raise
    if source is not None:
        result.extra_keys["camera_position_from"] = source
    if args.plot:
        from swingspring_mj.fit._report import plot_fit

        plot_fit(result, args.plot, title=str(args.clip))
    if args.save_model:
        from swingspring_mj.fit._report import save_model

        save_model(result, args.save_model)
    if args.json:
        print(json.dumps(result.as_dict(), indent=2))
    else:
        from swingspring_mj.fit._report import fit_table

        print(fit_table(result))
        for what, path in (("plot", args.plot), ("model", args.save_model)):
            if path:
                print(f"wrote {path} ({what})")
    for w in result.warnings:
        print(f"swingspring: warning: {w}", file=sys.stderr)
    return 0


def _fit(
    args: argparse.Namespace,
    traj: Trajectory,
    z: NDArray | None,
    options: SpringOptions | None,
    gravity: float,
    free: list[str] | None,
    fixed: dict[str, float],
    camera: list[float] | None,
) -> FitResult:
    """The point-mass or the real-spring fit of the clip ``traj`` (the options of ``run``;
    ``camera``: the camera's centre, m, or None)."""
    from swingspring_mj.fit._fit import fit_clip

    clip = (traj.t, traj.pos[:, 0], traj.pos[:, 1], z)
    common = {
        "mass": args.mass,
        "gravity": gravity,
        "free": free,
        "fixed": fixed,
        "train_until": args.train_until,
        "camera_m": camera,
    }
    if options is None:
        return fit_clip(*clip, **common)
    from swingspring_mj.fit._real import fit_real_clip

    return fit_real_clip(*clip, options=options, **common)
