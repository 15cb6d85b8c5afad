"""The ``swingspring monodromy`` command: the stepwise precession followed round a loop about
the critical value ``J = H = 0`` (the pinched torus) and one beside it, measured on an engine
and compared with the first- and second-order theory (:mod:`swingspring_mj.analysis.monodromy`)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from swingspring_mj.cli._common import add_flags, dumps
from swingspring_mj.cli._model_file import add_model_option
from swingspring_mj.cli._spring_options import add_spring_options, spring_options_from
from swingspring_mj.core._errors import InputError

# the defaults are repeated here so that --help does not import the analysis (numpy, mujoco);
# tests/test_monodromy.py checks they agree with swingspring_mj.analysis.monodromy
DEFAULT_POINTS = 24
DEFAULT_RADIUS = 0.08
DEFAULT_CYCLES = 3.7
FORMATS = (".png", ".pdf", ".svg")


def _fmt(x: float, spec: str = "+9.3f") -> str:
    return format(x, spec) if math.isfinite(x) else "      n/a"


def _theorys_spring(params: dict) -> bool:
    """Whether the loops ran the theory's spring: the paper's point mass (``params`` of the
    result: ``run_spring`` the spring run, ``spring`` the theory's, ``spring_options``)."""
    return params.get("spring_options") is None and params["run_spring"] == params["spring"]


def _run_spring(params: dict) -> str:
    """The spring the loops ran, in words: the real spring's description, or the point mass's
    parameters."""
    if params.get("spring_options") is not None:
        return params["spring_model"]
    rs = params["run_spring"]
    return (
        f"a point mass of m = {rs['m']:.6g} kg, l = {rs['l']:.6g} m, g = {rs['g']:.6g} m/s^2, "
        f"k = {rs['k']:.6g} N/m"
    )


def _print_table(res) -> None:
    print(
        f"plane: jc = 2J/N, h = H/N^(3/2) at the paper's N (sqrt(N) = "
        f"{res.params['sqrt_N_m']:.5f} m); critical value (0, 0)"
    )
    print(f"engine: {res.params['engine']}, {res.params['spring_model']}")
    print(f"state of each point: {res.params['state_rule']}")
    print(f"unwrapping: {res.params['unwrapping']}")
    for name, loop in res.loops.items():
        print(f"\n{name} loop ({res.params['loops'][name]}):")
        print(
            "   k      jc        h    from the state: 2J/N     H/N^1.5  period(s)  "
            "step(deg) +-stderr   lifted  1st order  2nd order  meas-2nd  theory-err  ratio"
        )
        dev = loop.deviations_deg
        for k, p in enumerate(loop.points):
            c = p.constants
            line = (
                f"  {k:2d} {p.jc:+7.4f} {p.eta:+8.4f}        {c['jc']:+9.5f} {c['eta']:+11.5f}"
                f" {p.period_s:9.1f}  {_fmt(p.step_deg)} {_fmt(p.step_stderr_deg, '7.3f')}"
                f" {_fmt(loop.lifted_deg[k], '+8.2f')} {p.theory_step_deg:+10.3f} "
                f"{p.second_order_step_deg:+10.3f} {_fmt(dev[k], '+9.4f')}"
                f"  {_fmt(p.theory_step_error_deg, '10.4f')} {_fmt(p.stated_error_ratio, '6.2f')}"
            )
            print(line + (f"  excluded: {p.error}" if p.error else ""))
        finite = [abs(d) for d in dev if math.isfinite(d)]
        print(
            f"  change round the loop: measured {_fmt(loop.change_deg, '+.2f')} deg; theory "
            f"{loop.theory_change_deg:+.2f} deg (closed form), "
            f"{loop.second_order_change_deg:+.2f} deg (second order); monodromy number "
            f"{loop.monodromy_number:+d}"
        )
        if finite:
            print(
                f"  max |measured - second order| = {max(finite):.4f} deg over "
                f"{len(finite)} of {len(dev)} points"
            )
        se = loop.stated_error()
        if se["of"] and not _theorys_spring(res.params):
            # the theory is the paper's point mass: a real spring or a file's other spring
            # differs from it by its own physics, which no stated error of the theory covers
            print(
                f"  within stated errors: not claimed: the loops ran another spring than the "
                f"theory's (the paper's point mass): {_run_spring(res.params)}; the deviations "
                f"hold their difference (the rule's largest ratio would be {se['max_ratio']:.3g})"
            )
        elif se["of"]:
            resid = se["max_abs_residual_after_next_order_deg"]
            print(
                f"  within stated errors ({se['rule']}): {se['met']} of {se['of']} points, "
                f"largest ratio {se['max_ratio']:.2f} (k = {se['k']:g}); after the next-order "
                f"estimate the largest residual is {resid:.4f} deg"
            )
        else:
            print("  within stated errors: not checked (one step per point has no stated error)")


def file_spring(args: argparse.Namespace, mf):
    """``(run_params, options, dt)`` of ``--model``
    (:func:`~swingspring_mj.cli._model_file.spring_as_options`); the loops' states and the
    theory stay the paper's, as with the real-spring options."""
    from swingspring_mj.cli._model_file import spring_as_options

    if args.retune:
        raise InputError(
            f"--retune conflicts with --model {mf.path}: --retune re-tunes the paper's coil; "
            "re-tune the file's spring with swingspring tune --model FILE.xml and write it with "
            "swingspring model",
            parameter="model",
        )
    return spring_as_options(args, mf, "monodromy", args.engine)


def _check_cost(args: argparse.Namespace, mono, run_params, options, dt) -> None:
    """The loops' estimated CPU time, before any point runs: refused beyond the budget (unless
    --allow-long), said on stderr when it is long (as ``tune`` and ``sweep --dry-run`` do)."""
    import os
    import sys

    est = mono.estimate_cost(
        points=args.points,
        radius=args.radius,
        engine=args.engine,
        duration_cycles=args.duration_cycles,
        run_params=run_params,
        options=options,
        dt=dt,
    )
    mono.check_cost(est, allow_long=args.allow_long)
    if est.cpu_s > mono.ANNOUNCE_S:
        workers = args.workers or os.cpu_count() or 1
        print(
            f"swingspring: note: the loops take {est.describe(workers)} (an upper estimate; "
            "points already in the figure's .runs/ folder are not run again)",
            file=sys.stderr,
            flush=True,
        )


def run(args: argparse.Namespace) -> int:
    """``swingspring monodromy``: run both loops, draw and write the figure, print the table."""
    from swingspring_mj.cli._model_file import model_file_from
    from swingspring_mj.core._io import atomic_output, check_output_path

    mf = model_file_from(args)  # refuses the real-spring options beside it
    options = spring_options_from(args)  # every value checked, with its flag
    options = None if options.is_point_mass else options
    out = check_output_path(args.out, force=args.force, extensions=FORMATS)
    from swingspring_mj.analysis import monodromy as mono

    mono.check_inputs(args.points, args.radius, args.duration_cycles, args.engine)
    if args.workers is not None and args.workers < 1:
        raise InputError(
            f"workers = {args.workers}: give a whole number of processes >= 1 (or leave it out: "
            "all cores)",
            parameter="workers",
        )
    from swingspring_mj.analysis._headless import configure_headless

    configure_headless()
    store = None if args.no_resume else out.with_name(out.name + ".runs")
    run_params = None
    dt = args.dt
    if mf is not None:
        run_params, options, dt = file_spring(args, mf)
    elif dt is not None:
        # every point's run would refuse it (exit 0 with a figure of failed points): the
        # engine's own check of the step, once, before any point runs
        from swingspring_mj._engines import check_run
        from swingspring_mj.core._params import PAPER_PARAMS
        from swingspring_mj.core._state import PAPER_STATE

        check_run(args.engine, PAPER_STATE, PAPER_PARAMS, duration=1.0, sample_dt=0.05, dt=dt)
    if mf is None and args.retune:
        if options is None:
            raise InputError(
                "--retune re-tunes a real spring's bob mass, and no real-spring option is given: "
                "add --spring-mass, --bob-radius, ... or drop --retune"
            )
        run_params = mono.retuned(options).params()
    _check_cost(args, mono, run_params, options, dt)
    res = mono.compute(
        run_params=run_params,
        points=args.points,
        radius=args.radius,
        engine=args.engine,
        duration_cycles=args.duration_cycles,
        options=options,
        dt=dt,
        workers=args.workers,
        store=store,
        allow_long=True,  # checked above, with the estimate said
    )
    fig = mono.draw(res)
    with atomic_output(out) as fh:
        fig.savefig(fh, format=out.suffix.lower().lstrip("."), dpi=130)
    summary = {"figure": str(Path(out)), **res.as_dict()}
    if mf is not None:
        from swingspring_mj.cli._model_file import file_report

        summary["model_file"] = {
            **file_report(args, mf, args.engine),
            "start": "each point's own state of the loop (the file's keyframes are not used)",
        }
    if args.json:
        print(dumps(summary))
        return 0
    _print_table(res)
    print(f"\nfigure written to {out}; time {res.timings_s['total']:.1f} s")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``monodromy`` sub-command to the ``swingspring`` parser."""
    p = subparsers.add_parser(
        "monodromy",
        help="the precession step followed round the pinched torus J = H = 0 (monodromy)",
        description="Run a loop of initial states about the critical value J = H = 0 of the "
        "pure vertical bounce, and one beside it, in the plane (jc = 2J/N, h = H/N^(3/2)) at "
        "the paper's N; measure each point's step, follow it round each loop (modulo 180 deg) "
        "and compare the change round each loop with the closed form and the second-order "
        "theory (monodromy number -1 round the critical value, 0 beside it).",
    )
    add_flags(
        p,
        points="--points",
        radius="--radius",
        engine="--engine",
        duration_cycles="--duration-cycles",
        workers="--workers",
    )
    p.add_argument("--out", required=True, metavar="FILE", help="figure: .png, .pdf or .svg")
    p.add_argument(
        "--points", type=int, default=DEFAULT_POINTS, metavar="N", help="points per loop (24)"
    )
    p.add_argument(
        "--radius",
        type=float,
        default=DEFAULT_RADIUS,
        metavar="R",
        help=f"radius of both loops in the (jc, h) plane ({DEFAULT_RADIUS:g}); the loop beside "
        "is centred at (3R, 0)",
    )
    p.add_argument(
        "--engine",
        default="mujoco",
        help="mujoco (default), exact, cubic, modulation, modulation2 or closed-form",
    )
    p.add_argument(
        "--duration-cycles",
        type=float,
        default=DEFAULT_CYCLES,
        metavar="C",
        help=f"run length of each point in its closed-form modulation periods "
        f"({DEFAULT_CYCLES:g}: three plateaus, two steps and their spread)",
    )
    p.add_argument("--dt", type=float, default=None, metavar="S", help="the engine's time step, s")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="processes running the points (default: all cores)",
    )
    add_spring_options(p)
    p.add_argument(
        "--retune",
        action="store_true",
        help="re-tune the bob mass of the real spring (the paper's coil: k = 4 pi^2 N/m, "
        "L0 = 0.75 m) to the 2:1 resonance; the states and the theory stay the paper's",
    )
    p.add_argument(
        "--no-resume",
        action="store_true",
        help="do not keep or reuse the finished points in FILE.runs/",
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing figure")
    p.add_argument(
        "--allow-long",
        action="store_true",
        help="run loops beyond the budget (more than 20,000 runs or about four hours of CPU, "
        "estimated before the runs)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_model_option(
        p,
        start=False,
        help="run the loops on the spring of an MJCF file (swingspring model --out): its "
        "parameters and real-spring options at its time step (the other engines: its "
        "equivalent point mass); the states and the theory stay the paper's. Not with the "
        "real-spring options or --retune",
    )
    p.set_defaults(func=run)
