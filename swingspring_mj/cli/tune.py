"""The ``swingspring tune`` command: the bob mass (or the stiffness) that makes a real spring
resonant, from the small-oscillation modes of the MuJoCo model itself."""

from __future__ import annotations

import argparse
import shlex

from swingspring_mj.cli._common import add_flags, dumps
from swingspring_mj.cli._model_file import add_model_option
from swingspring_mj.cli._spring_options import add_spring_options


def register(sub: argparse._SubParsersAction) -> None:
    from swingspring_mj.cli import COMMANDS  # the one help line of the command

    p = sub.add_parser(
        "tune",
        help=COMMANDS["tune"][1],
        description="From what a builder can measure (the spring's stiffness, mass and "
        "unstretched length, the bob's shape), find the bob mass that makes the vertical mode "
        "twice the swing mode (or, with --bob-mass, the stiffness), from the linearised MuJoCo "
        "model. Prints the point-mass answer m = k L0 / (3 g) beside it, the sensitivity of "
        "the tuning and the simulate command of the tuned spring. With --model FILE.xml: "
        "re-tune the bob mass of the file's spring (its stiffness, rest length, gravity, coil "
        "and bob kept).",
    )
    # tune's parameters (SwingSpringError.parameter) -> its flags
    add_flags(
        p,
        rest_length_m="--rest-length",
        stiffness_n_per_m="--stiffness",
        bob_mass_kg="--bob-mass",
        gravity_m_s2="--gravity",
    )
    g = p.add_argument_group("the spring")
    g.add_argument(
        "--rest-length",
        type=float,
        default=None,
        metavar="L0",
        help="unstretched length of the coil, m (pivot to the bob's centre); required "
        "unless --model",
    )
    g.add_argument(
        "--stiffness",
        type=float,
        default=None,
        metavar="K",
        help="spring constant, N/m: solve for the bob mass",
    )
    g.add_argument(
        "--bob-mass",
        type=float,
        default=None,
        metavar="KG",
        help="bob mass, kg: solve for the stiffness instead",
    )
    g.add_argument("--gravity", type=float, default=9.81, metavar="G", help="gravity, m/s^2 (9.81)")
    add_spring_options(p, air=False)
    add_model_option(
        p,
        start=False,
        help="re-tune the bob mass of the spring of an MJCF file (swingspring model --out, "
        "swingspring fit --save-model): its stiffness, rest length, gravity, coil and bob kept, "
        "its losses left out (the tuning is of the lossless model). Not with --rest-length, "
        "--stiffness, --bob-mass, --gravity or the real-spring options",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def simulate_command(result, options) -> str:
    """The ``swingspring simulate`` command line of the tuned spring."""
    words = [
        "swingspring",
        "simulate",
        "--mass",
        f"{result.bob_mass_kg:.10g}",
        "--length",
        f"{result.equilibrium_length_m:.10g}",
        "--stiffness",
        f"{result.stiffness_n_per_m:.10g}",
        "--gravity",
        f"{result.gravity_m_s2:.10g}",
    ]
    if options.spring_mass_kg > 0.0:
        words += ["--spring-mass", f"{options.spring_mass_kg:g}"]
        words += ["--segments", str(result.segments)]
    if options.bending_stiffness_nm_per_rad > 0.0:
        words += ["--bending-stiffness", f"{options.bending_stiffness_nm_per_rad:g}"]
    if options.bob_radius_m > 0.0:
        words += ["--bob-radius", f"{options.bob_radius_m:g}", "--bob-shape", options.bob_shape]
        if options.bob_height_m > 0.0:
            words += ["--bob-height", f"{options.bob_height_m:g}"]
    if options.spring_mass_kg > 0.0 and options.coil_radius_m != 0.02:
        words += ["--coil-radius", f"{options.coil_radius_m:g}"]
    if options.coil_model != "auto":  # the model it was tuned on
        words += ["--coil-model", options.coil_model]
    words += ["--out", "tuned.npz"]
    return shlex.join(words)


#: Estimated run time (s) above which tune says so up front and reports each linearisation.
ANNOUNCE_S = 10.0


def _announce_cost(spring: dict, options):
    """For a long tune (a finely segmented coil): the estimate on stderr up front and a progress
    callback that prints each linearisation; None for a quick one."""
    import sys
    import time

    from swingspring_mj.core._params import SpringParams
    from swingspring_mj.core._tune import TUNE_EVALUATIONS, linearisation_cost_s

    if options.segments < 32:  # 0.1 s per linearisation at 32 segments: never long
        return None
    g, l0 = spring["gravity_m_s2"], spring["rest_length_m"]
    # the point-mass guess of the answer: the cost hardly depends on m and k
    if spring["stiffness_n_per_m"] is not None:
        k = spring["stiffness_n_per_m"]
        m = k * l0 / (3.0 * g)
    else:
        m = spring["bob_mass_kg"]
        k = 3.0 * m * g / l0
    from swingspring_mj.core.real_spring.geometry import equilibrium_length

    guess = SpringParams(m=m, l=equilibrium_length(l0, m, g, k, options.spring_mass_kg), g=g, k=k)
    each = linearisation_cost_s(guess, options)
    total = TUNE_EVALUATIONS * each
    if total < ANNOUNCE_S:
        return None
    print(
        f"swingspring: note: tuning a coil of {options.segments} segments takes about "
        f"{total:.0f} s: about {TUNE_EVALUATIONS} linearisations of the model of {each:.3g} s "
        "each (fewer segments are much faster: the cost grows faster than the square of the "
        "count); progress below",
        file=sys.stderr,
        flush=True,
    )
    start = time.perf_counter()

    def report(i: int, ratio: float) -> None:
        elapsed = time.perf_counter() - start
        left = max(0.0, (TUNE_EVALUATIONS - i) * elapsed / i)
        print(
            f"swingspring: tune: linearisation {i} of about {TUNE_EVALUATIONS} (tuning ratio "
            f"{ratio:.9g}), {elapsed:.0f} s elapsed, about {left:.0f} s left",
            file=sys.stderr,
            flush=True,
        )

    return report


def _file_spring(args: argparse.Namespace, mf) -> tuple[dict, object, dict]:
    """``(tune's spring keywords, options, the model_file report)`` of ``--model``: the file's
    stiffness, rest length ``L0 = l - (m + M/2) g / k``, gravity, coil and bob; the bob mass is
    solved for. The file's losses do not enter (the tuning is of the lossless linearised
    model, as without a file)."""
    from swingspring_mj.core._errors import InputError
    from swingspring_mj.core.real_spring.geometry import rest_length
    from swingspring_mj.core.real_spring.options import SpringOptions

    for flag, value in (("--stiffness", args.stiffness), ("--bob-mass", args.bob_mass)):
        if value is not None:
            raise InputError(
                f"{flag} conflicts with --model {mf.path}: tune re-tunes the bob mass of the "
                f"file's spring at the file's stiffness; leave out {flag}, or leave out --model",
                parameter="model",
            )
    if args.rest_length is not None:
        raise InputError(
            f"--rest-length conflicts with --model {mf.path}: the file sets the rest length "
            "(L0 = l - (m + M/2) g / k); leave it out, or leave out --model",
            parameter="model",
        )
    params = mf.params
    # the coil and bob (tune_keywords takes no losses: the tuning is of the lossless model)
    options = SpringOptions() if mf.options is None else mf.options
    own = mf.own_frequencies
    swing, bounce = (
        (params.omega_R, params.omega_Z) if own is None else (own.swing_rad_s, own.bounce_rad_s)
    )
    spring = {
        "rest_length_m": rest_length(params, options),
        "stiffness_n_per_m": params.k,
        "bob_mass_kg": None,
        "gravity_m_s2": params.g,
    }
    report = {
        "path": str(mf.path),
        "kind": mf.kind,
        "description": mf.describe(),
        "bob_mass_kg": params.m,
        "tuning_ratio": bounce / (2.0 * swing),
        "losses": dict(mf.losses),
    }
    return spring, options, report


def _six(value: float) -> str:
    """Six decimals, as the table prints its values; below 1e-3 six significant digits (a
    2.5e-8 kg bob is not "0.000000 kg")."""
    return f"{value:.6f}" if abs(value) >= 1e-3 else f"{value:.6g}"


def run(args: argparse.Namespace) -> int:
    from swingspring_mj.cli._model_file import model_file_from
    from swingspring_mj.cli._spring_options import spring_options_from
    from swingspring_mj.core._errors import InputError
    from swingspring_mj.core._tune import tune, tune_keywords

    mf = model_file_from(args)  # refuses --gravity and the real-spring options beside it
    file_report = None
    if mf is not None:
        spring, options, file_report = _file_spring(args, mf)
    else:
        if args.rest_length is None:
            raise InputError(
                "the rest length is missing: give --rest-length L0 (the coil unstretched, m), "
                "or --model FILE.xml to re-tune a file's spring",
                parameter="rest_length_m",
            )
        if (args.stiffness is None) == (args.bob_mass is None):
            raise InputError(
                "give exactly one of --stiffness K (to find the bob mass) and --bob-mass KG (to "
                "find the stiffness)"
            )
        options = spring_options_from(args)  # checks every option, with its flag
        spring = {
            "rest_length_m": args.rest_length,
            "stiffness_n_per_m": args.stiffness,
            "bob_mass_kg": args.bob_mass,
            "gravity_m_s2": float(args.gravity),
        }
    progress = _announce_cost(spring, options)
    result = tune(**spring, **tune_keywords(options), progress=progress)
    command = simulate_command(result, options)
    if args.json:
        out = result.as_json()
        if file_report is not None:
            out["model_file"] = file_report
        out.update(
            bob_radius_m=options.bob_radius_m,
            bob_shape=options.bob_shape,
            bob_height_m=options.bob_height_m,
            coil_radius_m=options.coil_radius_m,
            bending_stiffness_nm_per_rad=options.bending_stiffness_nm_per_rad,
            coil_model=options.coil_model,
            simulate_command=command,
        )
        print(dumps(out))
        return 0
    solved = "bob mass" if result.solved_for == "bob_mass" else "stiffness"
    coil = (
        f"{result.spring_mass_kg:g} kg coil in {result.segments} segments"
        if result.spring_mass_kg > 0.0
        else "massless coil"
    )
    bob = (
        f"{options.bob_shape} bob of radius {options.bob_radius_m:g} m"
        if options.bob_radius_m > 0.0
        else "point bob"
    )
    if file_report is not None:
        print(f"model file    {file_report['path']} ({file_report['description']})")
        print(
            f"  as it is    bob mass {_six(file_report['bob_mass_kg'])} kg, tuning "
            f"{file_report['tuning_ratio']:.9f} (its stiffness, rest length, gravity, coil and "
            "bob kept; its losses do not enter the tuning)"
        )
    print(f"tuned for     f_bounce = 2 f_swing: solved for the {solved} ({coil}, {bob})")
    print(f"bob mass      {_six(result.bob_mass_kg)} kg")
    print(
        f"point mass    {_six(result.point_mass_bob_mass_kg)} kg  (m = k L0 / (3 g), massless "
        "spring, point bob)"
    )
    print(f"stiffness     {result.stiffness_n_per_m:.6g} N/m")
    print(f"length        {_six(result.equilibrium_length_m)} m at rest (pivot to bob centre)")
    print(f"swing         {_six(result.swing_frequency_hz)} Hz")
    print(f"bounce        {_six(result.bounce_frequency_hz)} Hz")
    print(f"tuning        {result.tuning_ratio:.9f}  (f_bounce / (2 f_swing))")
    print(
        f"sensitivity   {result.ratio_per_gram:+.4g} per gram added to the bob "
        f"({result.ratio_per_gram * 100:+.3g} % per gram)"
    )
    print(f"simulate with {command}")
    return 0
