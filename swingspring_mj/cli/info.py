"""The ``swingspring info`` command: parameters, derived quantities, invariants and the theory.

With the real-spring options (``--spring-mass``, ``--bob-radius``, ...) it adds the real
spring's small-oscillation frequencies from the linearised MuJoCo model (the modes ``swingspring
tune`` uses), its tuning ratio, the coil's rest length and its node masses. The theory (the
first-order closed form and the second order, with their error estimates and domain warnings:
``theory._prediction.theory_entries``, the numbers of ``precession --engine closed-form``) is
that of the point mass, or beside a real spring that of its equivalent point mass (the true l
with the real spring's two frequencies, as ``precession`` takes it). Without the options it
imports neither MuJoCo nor scipy (``tests/test_startup.py``).
"""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING, Any

from swingspring_mj.cli._common import add_ic, add_params, dumps, params_from, state_from
from swingspring_mj.cli._model_file import (
    add_model_option,
    file_report,
    file_state,
    model_file_from,
)
from swingspring_mj.cli._spring_options import (
    add_spring_options,
    real_spring_asked,
    spring_options_from,
)

if TYPE_CHECKING:
    from swingspring_mj.core._params import SpringParams

HELP = "parameters, derived quantities, invariants and the theory's period and step"

UNITS = {
    "omega_R": "rad/s",
    "omega_Z": "rad/s",
    "l0": "m",
    "lambda": "1/(m s^2)",
    "kappa": "1/(m s)",
    "tuning": "(omega_Z / 2 omega_R)",
    "period_R": "s",
    "period_Z": "s",
}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "info",
        help=HELP,
        description="The spring's parameters, derived quantities (the point mass's "
        "frequencies, l0, lambda, kappa), the invariants H, J, N of the initial state and the "
        "theory's modulation period and precession per cycle (first-order closed form and "
        "second order, with their estimated errors and domain warnings; the numbers of "
        "precession --engine closed-form). With the real-spring options (--spring-mass, "
        "--bob-radius, ...) also the real spring's small-oscillation frequencies from the "
        "linearised MuJoCo model (as swingspring tune), its tuning ratio, the coil's rest "
        "length and its node masses, and the theory is that of its equivalent point mass (the "
        "true l with the real spring's frequencies: g = omega_R^2 l, k = m omega_Z^2), as "
        "precession takes it.",
    )
    add_params(p)
    add_ic(p, help="initial state (default the paper's)")
    add_spring_options(p)
    add_model_option(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--model-path",
        nargs="?",
        const="scene",
        choices=("scene", "spring"),
        help="print the path of the shipped MJCF file and exit: scene (the default: the spring "
        "with floor, light and cameras, for python -m mujoco.viewer --mjcf PATH) or spring "
        "(the bare model)",
    )
    p.set_defaults(func=run)


def real_spring_info(params, options) -> dict[str, Any]:
    """The real spring's numbers (the ``real_spring`` object of ``info --json``).

    Frequencies are the undamped small-oscillation modes of the linearised MuJoCo model about
    rest (:func:`~swingspring_mj.core._tune.small_oscillations`; losses act on velocities and
    do not enter), Hz and rad/s; masses in kg, lengths in m.
    """
    from swingspring_mj.core._spring_options import (
        coil_kind,
        node_masses,
        rest_length,
        segment_lengths,
    )
    from swingspring_mj.core._tune import small_oscillations
    from swingspring_mj.measure._measure import swing_length

    segment_lengths(params, options)  # refuses a coil that cannot hang, a bob too large
    if options.segments >= 32:  # 0.1 s at 32 segments, 15 s at 128, about 2 min at 256
        import sys

        from swingspring_mj.core._tune import linearisation_cost_s

        cost = linearisation_cost_s(params, options)
        if cost >= 10.0:
            print(
                f"swingspring: note: linearising the model of {options.segments} segments "
                f"takes about {cost:.0f} s (the cost grows faster than the square of the "
                "segment count)",
                file=sys.stderr,
                flush=True,
            )
    modes = small_oscillations(params, options)
    masses = node_masses(params, options)
    n = options.segments
    return {
        "spring_options": options.as_dict(),
        "description": options.describe(),
        "coil_model": coil_kind(params, options),  # the coil built (auto's choice resolved)
        "swing_frequency_hz": modes.swing_hz,
        "bounce_frequency_hz": modes.bounce_hz,
        "swing_rad_s": modes.swing_rad_s,
        "bounce_rad_s": modes.bounce_rad_s,
        "tuning_ratio": modes.tuning,
        "point_mass_tuning_ratio": params.derived()["tuning"],
        "rest_length_m": rest_length(params, options),
        "equilibrium_length_m": params.l,
        "nodes": n,
        "node_mass_inner_kg": float(masses[0]) if n > 1 else None,
        "node_mass_bob_kg": float(masses[-1]),
        "moving_mass_kg": float(masses.sum()),
        "coil_mass_at_pivot_kg": options.spring_mass_kg / (2 * n),
        # the point mass at this l with these frequencies: the theory `precession` and
        # `compare` set beside it
        "equivalent_point_mass": params.with_frequencies(
            modes.swing_rad_s, modes.bounce_rad_s, length=swing_length(params, options)
        ).as_dict(),
    }


def run(args: argparse.Namespace) -> int:
    if args.model_path is not None:
        from swingspring_mj.core._errors import InputError
        from swingspring_mj.core._model import model_path

        if real_spring_asked(args) or args.model is not None:  # the shipped point mass
            raise InputError(
                "--model-path prints the shipped MJCF file, the paper's point mass; leave out "
                "the real-spring options (a real spring's model is built by simulate and render)"
            )
        print(model_path(scene=args.model_path == "scene"))
        return 0
    from swingspring_mj.core._envelopes import envelopes_from_state, invariants
    from swingspring_mj.core._errors import SwingSpringError
    from swingspring_mj.core._params import SpringParams
    from swingspring_mj.theory._prediction import theory_entries

    mf = model_file_from(args) if args.model is not None else None  # the point mass: no MuJoCo
    params = params_from(args) if mf is None else mf.params
    state = state_from(args) if mf is None else file_state(args, mf)
    # the same checks as every command that runs: a state info describes could be simulated
    state.check_for(params)
    real = None
    if mf is not None and mf.options is not None:
        real = real_spring_info(params, mf.options)
    elif mf is None and real_spring_asked(args):
        options = spring_options_from(args)  # every value checked, with its flag
        if not options.is_point_mass:
            real = real_spring_info(params, options)
    inv = invariants(envelopes_from_state(state.pos, state.vel, params.omega_R))
    # the theory precession sets beside this spring: the point mass itself, or the real
    # spring's equivalent point mass (the true l with its two frequencies)
    theory_params = params if real is None else SpringParams(**real["equivalent_point_mass"])
    try:
        theory = theory_entries(state, theory_params)
    except SwingSpringError as exc:  # a state beyond the theory's domain: described, not refused
        theory = theory_refused(str(exc))
    theory_model = None
    if real is not None:
        from swingspring_mj.measure._measure import EQUIVALENT_POINT_MASS

        theory_model = EQUIVALENT_POINT_MASS
    file_info = None if mf is None else model_file_info(args, mf, real)
    if args.json:
        out = {
            "params": params.as_dict(),
            "derived": params.derived(),
            "ic": state.as_array().tolist(),
            "invariants": {"H": float(inv.H), "J": float(inv.J), "N": float(inv.N)},
            "real_spring": real,
            "theory": theory,
            "theory_model": theory_model,
        }
        if file_info is not None:  # the options' object keeps its keys unchanged
            out["model_file"] = file_info
        print(dumps(out))
        return 0
    print("swinging spring parameters")
    for key, unit in (("m", "kg"), ("l", "m"), ("g", "m/s^2"), ("k", "N/m")):
        print(f"  {key:<9} = {getattr(params, key):.10g} {unit}")
    print("derived")
    for key, value in params.derived().items():
        print(f"  {key:<9} = {value:.10g} {UNITS[key]}")
    print("initial state (paper coordinates)")
    print(f"  pos = {state.pos} m, vel = {state.vel} m/s")
    print("invariants (numerical-results normalisation)")
    print(f"  H = {float(inv.H):.6g} m^3, J = {float(inv.J):.6g} m^2, N = {float(inv.N):.6g} m^2")
    if real is not None:
        print_real_spring(real, params.derived())
    if file_info is not None:
        print_model_file(file_info, frequencies=real is None)
    print_theory(theory, theory_params, real is not None)
    return 0


def theory_refused(reason: str) -> dict[str, Any]:
    """The ``theory`` object of ``info --json`` where the theory refuses the state (an
    amplitude beyond its domain): the keys of
    :func:`~swingspring_mj.theory._prediction.theory_entries`, every number None, ``domain``
    None and the refusal as the one ``domain_warnings`` text."""
    keys = (
        "modulation_period_s",
        "precession_per_cycle_deg",
        "precession_per_cycle_sense_defined",
        "second_order_modulation_period_s",
        "second_order_precession_per_cycle_deg",
        "precession_per_cycle_error_deg",
        "modulation_period_error_s",
        "second_order_precession_per_cycle_error_deg",
        "second_order_modulation_period_error_s",
        "domain",
    )
    return {**dict.fromkeys(keys), "domain_warnings": [reason]}


def print_theory(theory: dict[str, Any], theory_params: SpringParams, real: bool) -> None:
    """The theory's block of the ``info`` table: ``theory`` of
    :func:`~swingspring_mj.theory._prediction.theory_entries` at ``theory_params`` (the point
    mass, or the real spring's equivalent point mass if ``real``)."""
    from swingspring_mj.theory._closed_form_engine import RESONANCE_RTOL

    resonant = theory_params.is_resonant(RESONANCE_RTOL)
    if real:
        which = (
            "of the equivalent point mass above: the true l, g = omega_R^2 l, k = m omega_Z^2, "
            "as precession sets beside the real spring"
        )
    else:
        which = "of the point mass" + (": precession --engine closed-form" if resonant else "")

    print(f"theory ({which})")
    numbers = (theory["modulation_period_s"], theory["second_order_modulation_period_s"])
    if theory["domain"] is None and theory["domain_warnings"] and numbers == (None, None):
        # the theory refuses the state: say why, once
        print(f"  {'none':<9} : {theory['domain_warnings'][0]}")
        return

    def error(prefix: str) -> str:
        err_t = theory[f"{prefix}modulation_period_error_s"]
        err_s = theory[f"{prefix}precession_per_cycle_error_deg"]
        if err_t is None or err_s is None:
            return ""
        return f"estimated error +-{err_t:.2g} s, +-{err_s:.2g} deg"

    period, step = theory["modulation_period_s"], theory["precession_per_cycle_deg"]
    if period is not None and step is not None:
        err = error("")
        print(
            f"  {'1st order':<9} = {period:.4f} s, {step:+.5f} deg per cycle (closed form, "
            f"Lynch's Theta{'; ' + err if err else ''})"
        )
        if theory["precession_per_cycle_sense_defined"] is False:
            print(
                f"  {'':<9}   (H = 0: the orbit passes through a circular swing once per cycle "
                "and turns there by a right angle; its sense, the sign of J H as H -> 0, is "
                "undefined at H = 0: +-90 deg)"
            )
    elif not resonant:
        print(
            f"  {'1st order':<9} = none: the closed form assumes the 2:1 resonance, and the "
            f"tuning is {theory_params.tuning:.10g} (the second order carries the detuning)"
        )
    else:
        print(f"  {'1st order':<9} = none: no finite modulation period (no step to report)")
    period2 = theory["second_order_modulation_period_s"]
    step2 = theory["second_order_precession_per_cycle_deg"]
    if period2 is not None and step2 is not None:
        err = error("second_order_")
        print(
            f"  {'2nd order':<9} = {period2:.4f} s, {step2:+.5f} deg per cycle"
            f"{f' ({err})' if err else ''}"
        )
    else:
        print(f"  {'2nd order':<9} = none: no finite modulation period (no step to report)")
    for text in theory["domain_warnings"]:
        print(f"  {'domain':<9} : {text}")


def model_file_info(args: argparse.Namespace, mf, real: dict[str, Any] | None) -> dict[str, Any]:
    """The ``model_file`` object of ``info --json``: the file (:func:`file_report`), its own
    small-oscillation frequencies and tuning, its equivalent point mass and the decay time of
    the bounce its spring damping gives (``2 m / c``, s; None without)."""
    out = file_report(args, mf, "mujoco")
    if real is None:
        swing, bounce = mf.params.omega_R, mf.params.omega_Z
    else:
        swing, bounce = real["swing_rad_s"], real["bounce_rad_s"]
    c = mf.losses["spring_damping_n_s_per_m"]
    out.update(
        swing_rad_s=swing,
        bounce_rad_s=bounce,
        swing_frequency_hz=swing / (2.0 * math.pi),
        bounce_frequency_hz=bounce / (2.0 * math.pi),
        tuning_ratio=bounce / (2.0 * swing),
        equivalent_point_mass=mf.equivalent_point_mass().as_dict(),
        bounce_decay_time_s=2.0 * mf.params.m / c if c > 0.0 else None,
    )
    return out


def print_model_file(info: dict[str, Any], *, frequencies: bool = True) -> None:
    """The model file's block of the ``info`` table (``frequencies=False``: the real spring's
    block above gave them)."""
    print(f"model file {info['path']} ({info['kind']}: {info['description']})")
    if frequencies:
        _print_frequencies(info)
    losses = ", ".join(f"{k} {v:.6g}" for k, v in info["losses"].items() if v) or "none"
    print(f"  losses    = {losses}")
    if info["bounce_decay_time_s"] is not None:
        print(f"  bounce decay time 2 m / c = {info['bounce_decay_time_s']:.6g} s")
    print(
        f"  time step = {info['timestep_s']:g} s ({info['integrator']}); keyframes "
        f"{', '.join(info['keyframes']) or 'none'}; starts from {info['start']}"
    )


def _print_frequencies(info: dict[str, Any]) -> None:
    print(
        f"  swing     = {info['swing_frequency_hz']:.10g} Hz, bounce = "
        f"{info['bounce_frequency_hz']:.10g} Hz, tuning = {info['tuning_ratio']:.10g}"
    )
    eq = info["equivalent_point_mass"]
    print(
        f"  equivalent point mass: l = {eq['l']:.10g} m, g = {eq['g']:.10g} m/s^2, k = "
        f"{eq['k']:.10g} N/m (the other engines and the theory)"
    )


def print_real_spring(real: dict[str, Any], derived: dict[str, float]) -> None:
    """The real spring's block of the ``info`` table (``derived``: the point mass's)."""
    print(f"real spring (MuJoCo model: {real['description']})")
    print("  small oscillations of the linearised model (undamped), point mass beside:")
    for name, key, pm in (("swing", "swing", "omega_R"), ("bounce", "bounce", "omega_Z")):
        print(
            f"  {name:<9} = {real[f'{key}_frequency_hz']:.10g} Hz = {real[f'{key}_rad_s']:.10g} "
            f"rad/s (point mass {derived[pm]:.10g} rad/s)"
        )
    print(
        f"  tuning    = {real['tuning_ratio']:.10g} (f_bounce / 2 f_swing; point mass "
        f"{real['point_mass_tuning_ratio']:.10g})"
    )
    eq = real["equivalent_point_mass"]
    print(
        f"  equivalent point mass: l = {eq['l']:.10g} m, g = {eq['g']:.10g} m/s^2, k = "
        f"{eq['k']:.10g} N/m (the same length and frequencies; the theory precession and "
        "compare set beside it)"
    )
    print(
        f"  L0        = {real['rest_length_m']:.10g} m (the coil unstretched, "
        f"l - (m + M/2) g / k; at rest l = {real['equilibrium_length_m']:.10g} m)"
    )
    n = real["nodes"]
    if real["node_mass_inner_kg"] is None and real["coil_mass_at_pivot_kg"] == 0.0:
        print(f"  nodes     = 1: the bob, {real['node_mass_bob_kg']:.10g} kg (massless coil)")
        return
    inner = (
        f"{n - 1} inner nodes of {real['node_mass_inner_kg']:.6g} kg, "
        if real["node_mass_inner_kg"] is not None
        else ""
    )
    print(
        f"  nodes     = {n}: {inner}the bob's node {real['node_mass_bob_kg']:.10g} kg "
        f"(bob + M/2n); moving mass {real['moving_mass_kg']:.10g} kg "
        f"(+ {real['coil_mass_at_pivot_kg']:.6g} kg of coil at the pivot)"
    )
