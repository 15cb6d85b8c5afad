"""The table of ``swingspring fit``, its figure (``--plot``) and the identified MJCF
(``--save-model``)."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.fit._fit import FitResult

__all__ = ["fit_table", "held_back_lines", "plot_fit", "save_model"]


def _pm(value, ci, spec: str, scale: float = 1.0, unit: str = "") -> str:
    if value is None:
        if ci is not None:
            return (
                f"undetermined (95 % interval {ci[0] * scale:{spec}} to {ci[1] * scale:{spec}}"
                f"{unit})"
            )
        return "not fitted"
    if ci is None:
        return f"{value * scale:{spec}}{unit} (fixed)"
    half = 0.5 * (ci[1] - ci[0]) * scale
    return f"{value * scale:{spec}} +- {half:.2g}{unit}"


def _seconds(value: float) -> str:
    """A decay time: tenths of a second up to 10^4 s, four significant digits beyond (a
    decay time of days is known to a few per cent at best)."""
    return f"{value:.1f}" if abs(value) < 1e4 else f"{value:.4g}"


def _decay_text(value, ci) -> str:
    if ci is None:
        return "not fitted" if value is None else f"{_seconds(value)} s"
    if ci[0] is None:
        return "no decay: the fitted loss rate is <= 0 within its interval"
    if value is None or ci[1] is None:
        return f"no decay resolved: longer than {_seconds(ci[0])} s (95 %)"
    return f"{_seconds(value)} s (95 %: {_seconds(ci[0])} to {_seconds(ci[1])} s)"


def _err(value, err, spec=".3f") -> str:
    if value is None:
        return "-"
    return f"{value:+{spec}} +- {err:.3f}" if err is not None else f"{value:+{spec}}"


def _own_error(err: float | None) -> str:
    # the +- before it is the fit's propagated error; the theory's own (next-order) estimate
    # is a different error and is named apart, so the two are not read as one
    return "" if err is None else f" (the theory's own error +-{err:.2g})"


def held_back_lines(res: FitResult) -> list[str]:
    """The held-back comparison of ``--train-until``: per cycle the predicted step (its error
    propagated from the fit) beside the measured one (its standard error), the difference in
    units of the combined error, then the mean over the held-back cycles and the chi-square."""
    lines = [
        f"held-back cycles (trained up to {res.train_until_s:g} s; deg per cycle, standard "
        "errors):",
        f"  {'cycle from':>10s}  {'predicted':>16s}  {'measured':>16s}  {'pred - meas':>16s}"
        "  in sigma",
    ]

    def cell(value, err) -> str:
        return f"{value:+8.3f} +- {err:.3f}" if err is not None else f"{value:+8.3f}" + " " * 9

    def pull(value) -> str:
        return f"{value:+5.2f}" if value is not None and math.isfinite(value) else "  -"

    if not res.held_back:
        lines.append("  none: no complete cycle after the training part (see the warnings)")
    for row in res.held_back or []:
        lines.append(
            f"  {row['start_s']:8.2f} s  {cell(row['predicted_deg'], row['predicted_stderr_deg'])}"
            f"  {cell(row['measured_deg'], row['measured_stderr_deg'])}"
            f"  {cell(row['difference_deg'], row.get('difference_stderr_deg'))}"
            f"  {pull(row.get('difference_pull'))}"
        )
    m = res.held_back_mean
    if m:
        label = f"mean of {m['cycles']}"
        lines.append(
            f"  {label:>10s}  {cell(m['predicted_deg'], m['predicted_stderr_deg'])}"
            f"  {cell(m['measured_deg'], m['measured_stderr_deg'])}"
            f"  {cell(m['difference_deg'], m['difference_stderr_deg'])}"
            f"  {pull(m['difference_pull'])}"
        )
        if m["chi2"] is not None and math.isfinite(m["chi2"]):
            lines.append(
                f"  chi-square of the differences {m['chi2']:.2f} for {m['chi2_dof']} "
                f"cycle{'s' if m['chi2_dof'] != 1 else ''} (their full covariance: "
                "neighbouring measured steps share a plateau)"
            )
    return lines


def fit_table(res: FitResult) -> str:
    """The human-readable report (95 % intervals as +- half-widths)."""
    r = res
    rows = [
        (
            "swing frequency",
            _pm(r.swing_frequency_hz, r.swing_frequency_hz_ci95, ".6f", unit=" Hz"),
        ),
        (
            "bounce frequency",
            _pm(r.bounce_frequency_hz, r.bounce_frequency_hz_ci95, ".6f", unit=" Hz"),
        ),
        ("tuning w_Z/(2 w_R)", _pm(r.tuning_ratio, r.tuning_ratio_ci95, ".6f")),
        (
            "length, stiffness",
            f"l = {r.length_m:.5f} m, k = {r.stiffness_n_per_m:.5g} N/m (m = {r.mass_kg:g} kg, "
            f"g = {r.gravity_m_s2:g} m/s^2)",
        ),
        (
            "spring damping",
            _pm(r.spring_damping_n_s_per_m, r.spring_damping_n_s_per_m_ci95, ".3g", unit=" N s/m"),
        ),
        (
            "linear drag",
            _pm(r.linear_drag_n_s_per_m, r.linear_drag_n_s_per_m_ci95, ".3g", unit=" N s/m"),
        ),
        (
            "quadratic drag",
            _pm(r.quadratic_drag_kg_per_m, r.quadratic_drag_kg_per_m_ci95, ".3g", unit=" kg/m"),
        ),
        ("swing decay time", _decay_text(r.swing_decay_time_s, r.swing_decay_time_s_ci95)),
        ("bounce decay time", _decay_text(r.bounce_decay_time_s, r.bounce_decay_time_s_ci95)),
        (
            "origin offset",
            ", ".join(
                _pm(v, c, ".2f", 1e3, " mm")
                for v, c in zip(r.offset_m, r.offset_m_ci95, strict=True)
            ),
        ),
        *(
            [
                (
                    "camera at",
                    ", ".join(f"{v:g}" for v in camera)
                    + " m (the bob projected from it"
                    + (
                        f"; from {source})"
                        if (source := r.extra_keys.get("camera_position_from"))
                        else ")"
                    ),
                )
            ]
            if (camera := r.extra_keys.get("camera_position_m")) is not None
            else []
        ),
        (
            "residual RMS",
            f"{1e3 * r.residual_rms_m:.3f} mm against the clip's noise {1e3 * r.noise_m:.3f} mm "
            f"({'reaches' if r.reaches_noise else 'does NOT reach'} it)",
        ),
        (
            "fit",
            f"{r.windows} {'joined ' if r.windows_joined else ''}windows of {r.window_s:.1f} s, "
            f"{r.samples} samples, "
            f"{'converged' if r.converged else 'NOT converged'} ({r.status})",
        ),
    ]
    steps = [
        ("measured (clip)", _err(r.precession_per_cycle_deg, r.precession_per_cycle_stderr_deg)),
        (
            "model (MuJoCo run)",
            _err(r.model_precession_per_cycle_deg, r.model_precession_per_cycle_stderr_deg),
        ),
        (
            "theory (2nd order)",
            _err(r.theory_precession_per_cycle_deg, r.theory_precession_per_cycle_stderr_deg)
            + _own_error(r.theory_precession_per_cycle_error_deg),
        ),
    ]
    real = r.extra_keys.get("model") == "real_spring"
    if real:
        x = r.extra_keys
        rows[3] = (
            "stiffness, length",
            _pm(r.stiffness_n_per_m, x["stiffness_n_per_m_ci95"], ".6g")
            + " N/m, l = "
            + _pm(r.length_m, x["length_m_ci95"], ".5f")
            + " m, L0 = "
            + _pm(x["rest_length_m"], x["rest_length_m_ci95"], ".5f")
            + f" m (m = {r.mass_kg:g} kg, g = {r.gravity_m_s2:g} m/s^2)",
        )
        from swingspring_mj.core.real_spring.options import SpringOptions

        what = "real spring: " + SpringOptions(**x["spring_options"]).describe()
        theory = "; theory: the point mass at the true l with these frequencies"
    else:
        what, theory = "point mass", ""
    lines = [f"identified spring ({what}; 95 % intervals{theory}):"]
    lines += [f"  {label:20s} {text}" for label, text in rows]
    lines += ["", "precession per modulation cycle (deg; standard errors):"]
    lines += [f"  {label:20s} {text}" for label, text in steps]
    if res.train_until_s is not None:
        lines += ["", *held_back_lines(res)]
    return "\n".join(lines)


def plot_fit(res: FitResult, path: str | Path, *, title: str = "") -> None:
    """Data and fit overlaid: x-y path, swing-plane azimuth and swing amplitude against time
    (the clip's measurement beside the identified model's run), and the residuals."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    clip = res.extra["train_clip"]
    full = res.extra["clip"]
    shoot = res.extra["shooting"]
    sol = res.extra["solution"]
    meas = full.measured
    model_meas = res.extra.get("model_measured")
    path_pred = res.extra.get("model_path")
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    ax = axes[0, 0]
    off = np.asarray(res.offset_m[:2])
    ax.plot(
        (full.obs[:, 0] - off[0]) * 1e3,
        (full.obs[:, 1] - off[1]) * 1e3,
        ".",
        ms=1,
        color="0.6",
        label="clip",
    )
    if path_pred is not None:
        ax.plot(
            (path_pred[:, 0] - off[0]) * 1e3,
            (path_pred[:, 1] - off[1]) * 1e3,
            lw=0.4,
            color="C3",
            label="identified model",
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title("path from the equilibrium point")
    ax = axes[0, 1]
    ax.plot(meas.series_t, meas.series_azimuth_deg, ".", ms=2, color="0.5", label="clip")
    if model_meas is not None:
        ax.plot(model_meas.series_t, model_meas.series_azimuth_deg, lw=1, color="C3", label="model")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("swing-plane azimuth (deg)")
    ax.legend(fontsize=8)
    ax = axes[1, 0]
    ax.plot(meas.envelope_t, meas.envelope_m * 1e3, ".", ms=2, color="0.5", label="clip")
    if model_meas is not None:
        ax.plot(model_meas.envelope_t, model_meas.envelope_m * 1e3, lw=1, color="C3", label="model")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("swing amplitude (mm)")
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    r = sol.residual.reshape(-1, clip.obs.shape[1])
    tt = np.concatenate([clip.t[ix] for ix in shoot.windows.index])
    for j, name in enumerate("xyz"[: r.shape[1]]):
        ax.plot(tt, r[:, j] * 1e3, ".", ms=1, label=name)
    for s in shoot.windows.starts:
        ax.axvline(s, color="0.85", lw=0.5)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("fit - clip (mm)")
    ax.set_title(
        f"residuals: RMS {1e3 * res.residual_rms_m:.3f} mm, noise {1e3 * res.noise_m:.3f} mm"
    )
    ax.legend(fontsize=8, markerscale=6)
    fig.suptitle(
        (title + ": " if title else "")
        + f"f_R {res.swing_frequency_hz:.5f} Hz, f_Z {res.bounce_frequency_hz:.5f} Hz, tuning "
        f"{res.tuning_ratio:.5f}"
    )
    fig.tight_layout()
    fig.savefig(str(path), dpi=120)
    plt.close(fig)


def save_model(res: FitResult, path: str | Path) -> None:
    """The identified spring as an MJCF file (the project's point mass with its losses, the
    MJCF's own time step, keyframes ``paper``, ``rest`` and ``fit_start``: the first window's
    state)."""
    from swingspring_mj.core._io import atomic_output
    from swingspring_mj.core._mjcf import model_xml
    from swingspring_mj.core._state import paper_to_qpos_qvel
    from swingspring_mj.fit._shooting import fit_spec, spring_params

    sol = res.extra["solution"]
    if "spring" in res.extra:
        _save_real(res, path)
        return
    shared = _passive(res, sol.shared)
    spec = fit_spec(res.mass_kg, res.gravity_m_s2, shared)
    params = spring_params(res.mass_kg, res.gravity_m_s2, sol.shared[0], sol.shared[1])
    qpos, qvel = paper_to_qpos_qvel(sol.states[0, :3], sol.states[0, 3:], params)
    key = spec.add_key()
    key.name = "fit_start"
    key.qpos = qpos
    key.qvel = qvel
    spec.modelname = "swinging_spring_fit"
    # MuJoCo's to_xml keeps 6 digits: the project's writer restores full precision and checks
    # that the file compiles to the same model
    xml = model_xml(spec)
    comment = (
        "<!-- identified by swingspring fit (mujoco.sysid): "
        f"f_R = {res.swing_frequency_hz!r} Hz, f_Z = {res.bounce_frequency_hz!r} Hz, "
        f"spring damping {float(shared[2])!r} N s/m (slide damping), linear drag "
        f"{float(shared[3])!r} N s/m and quadratic drag {float(shared[4])!r} kg/m (MuJoCo's "
        "inertia-box fluid model: option viscosity and density on the bob's box) -->\n"
    )
    if math.isfinite(res.residual_rms_m):
        comment += f"<!-- residual RMS {res.residual_rms_m!r} m, noise {res.noise_m!r} m -->\n"
    with atomic_output(Path(path), "w") as fh:
        fh.write(comment + xml)


def _passive(res: FitResult, shared: NDArray[np.float64]) -> NDArray[np.float64]:
    """``shared`` with a negative fitted spring damping set to 0 for the file, with a warning
    that gives the fitted value and its interval: a passive spring only loses energy, MuJoCo
    and the model-file loader refuse a negative damping (the drags are bounded at 0 in the fit
    already)."""
    out = np.array(shared, dtype=float)
    if out[2] < 0.0:
        ci = res.spring_damping_n_s_per_m_ci95
        within = ci is not None and ci[0] <= 0.0 <= ci[1]
        interval = f" (95 % interval {ci[0]:.3g} to {ci[1]:.3g})" if ci is not None else ""
        warnings.warn(
            f"the fitted spring damping {out[2]:.3g} N s/m{interval} is negative, which no "
            "passive spring has; the saved model keeps 0"
            + (
                " (the interval holds 0)"
                if within
                else ": the clip and the spring's options disagree (check --units, the masses "
                "and the bob's size)"
            ),
            stacklevel=2,
        )
        out[2] = 0.0
    return out


def _save_real(res: FitResult, path: str | Path) -> None:
    """The identified real spring as ``swingspring model --spring-mass ...`` writes it (the
    same bodies, joints, sensors, keyframes ``paper`` and ``rest``, the engine's time step),
    with the identified stiffness and length, the losses (slide or tendon damping; the bob's
    drag through the ellipsoid fluid model, the coil's nodes kept out of it by vanishing
    geoms ``coil_nodrag_i``) and the keyframe ``fit_start``: the first window's state, the
    coil straight."""
    from swingspring_mj.core._io import atomic_output
    from swingspring_mj.core._mjcf import model_xml
    from swingspring_mj.core.real_spring.engine import real_state_to_qpos_qvel

    sol = res.extra["solution"]
    spring = res.extra["spring"]
    shared = _passive(res, sol.shared)
    spec = spring.spec(shared, save=True)
    model = spec.compile()
    params = spring.params(sol.shared)
    qpos, qvel = real_state_to_qpos_qvel(
        sol.states[0, :3], sol.states[0, 3:], params, spring.options, model
    )
    key = spec.add_key()
    key.name = "fit_start"
    key.qpos = qpos
    key.qvel = qvel
    xml = model_xml(spec)
    x = res.extra_keys
    comment = (
        "<!-- identified by swingspring fit (mujoco.sysid), real spring "
        f"({spring.options.describe()}): k = {res.stiffness_n_per_m!r} N/m, l = "
        f"{res.length_m!r} m (L0 = {x['rest_length_m']!r} m); own frequencies f_R = "
        f"{res.swing_frequency_hz!r} Hz, f_Z = {res.bounce_frequency_hz!r} Hz; spring damping "
        f"{float(shared[2])!r} N s/m (n times it on each segment), linear drag "
        f"{float(shared[3])!r} N s/m and quadratic drag {float(shared[4])!r} kg/m on the bob "
        "(MuJoCo's ellipsoid "
        "fluid model: option viscosity and density) -->\n"
    )
    if math.isfinite(res.residual_rms_m):
        comment += f"<!-- residual RMS {res.residual_rms_m!r} m, noise {res.noise_m!r} m -->\n"
    with atomic_output(Path(path), "w") as fh:
        fh.write(comment + xml)
