"""``fit_clip``: identify the swinging spring of a clip with ``mujoco.sysid`` by multiple shooting.

Steps (docs/fit.md):

1. **Measure** the clip (:func:`~swingspring_mj.measure._tracked.measure_arrays`): swing
   frequency, centre, noise, envelope, modulation period and the measured precession per cycle.
2. **Start** every window from a local harmonic fit (:mod:`swingspring_mj.fit._start`); the
   vertical state of an x-y clip from the energy exchange, its phase from a grid.
3. **Solve** by multiple shooting (:class:`~swingspring_mj.fit._shooting.Shooting`) in stages:
   short windows (six swing periods) first, where the observed carrier frequency (about 1 %
   from the small-oscillation one) is close enough for Levenberg-Marquardt, then windows doubled
   until they span a modulation cycle (at least twenty swing periods), each stage starting
   from the last one's states. Each solve is ``mujoco.sysid.optimize``
   (:func:`~swingspring_mj.fit._solve.solve`). The last stage joins its windows (continuity:
   each window's end state is the next one's start, a residual of its own), so the whole
   clip constrains every window's state and the shared parameters, as one trajectory would.
4. **Intervals** from the Jacobian at the optimum (``mujoco.sysid.calculate_intervals``):
   95 % Student-t half-widths with the residual's own variance; a parameter the data do not
   determine gets an infinite (or wider than its range) interval and is reported undetermined.
5. **Compare**: the identified spring run by MuJoCo over the clip from the first window's
   state and measured like the clip (the model's precession), the second-order theory at the
   identified frequencies and length for every window's state (the theory's), each with its
   uncertainty propagated from the fit's covariance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError, RunFailed, SwingSpringError
from swingspring_mj.fit._names import ALIASES, DEFAULT_FREE, check_names
from swingspring_mj.fit._shooting import (
    DYNAMIC,
    OMEGA_DT,
    SHARED,
    Shooting,
    Windows,
    aligned_step,
    fit_model,
    join_weights,
    spring_params,
)
from swingspring_mj.fit._solve import Solution, import_sysid, solve
from swingspring_mj.fit._start import harmonic_state, phase_grid, vertical_guess

__all__ = ["ALIASES", "DEFAULT_FREE", "FitResult", "fit_clip", "parameter_index"]

_FIRST_WINDOW_PERIODS = 6.0
_FINAL_WINDOW_PERIODS = 20.0
_PHASES = 8
_NOISE_MARGIN = 1.2  # a fit whose RMS exceeds the noise by more than this "does not reach it"

#: The bob masses the fit takes, kg: a milligram to a tonne. The mass only scales the losses
#: (forces), but MuJoCo's model carries it: 1e300 kg overflows its inertias and the losses'
#: bounds, and no bob a camera films lies outside this.
MASS_RANGE_KG = (1e-6, 1e3)
#: The gravities the fit takes, m/s^2: from a small moon's (Ceres 0.28) to four times
#: Jupiter's. Gravity gives the length ``l = g / omega_R^2``; beyond this range no lab stands.
GRAVITY_RANGE_M_S2 = (0.1, 100.0)


def _physical(
    value: float, bounds: tuple[float, float], what: str, unit: str, key: str, fix: str
) -> float:
    """``value`` (positive, finite) inside ``bounds``, else an InputError naming the range and
    ``fix``."""
    lo, hi = bounds
    if not lo <= value <= hi:
        raise InputError(
            f"{what} = {value:g} {unit} is outside the range a filmed spring can have "
            f"({lo:g} to {hi:g} {unit}); {fix}",
            parameter=key,
        )
    return value


def parameter_index(name: str) -> int:
    """Index in :data:`SHARED` of a parameter name or alias, or an InputError naming them."""
    full = ALIASES.get(name, name)
    if full not in SHARED:
        raise InputError(
            f"the fit has no parameter {name!r}; choose from {', '.join(ALIASES)} (or their "
            f"full names {', '.join(SHARED)})",
            parameter="free",
        )
    return SHARED.index(full)


@dataclass
class FitResult:
    """The identified spring, its intervals and the precession comparison (``fit --json``).

    Every ``*_ci95`` is ``[low, high]`` (the 95 % interval) or None where the parameter was
    fixed; ``undetermined`` lists the free parameters whose interval is infinite or wider than
    their plausible range (their value is not a measurement). With ``train_until``:
    ``held_back`` lists the held-back cycles (predicted and measured step, their errors, the
    difference and its pull) and ``held_back_mean`` their mean and chi-square (docs/fit.md,
    "Held-back cycles").
    """

    swing_frequency_hz: float
    swing_frequency_hz_ci95: list[float] | None
    bounce_frequency_hz: float
    bounce_frequency_hz_ci95: list[float] | None
    tuning_ratio: float
    tuning_ratio_ci95: list[float] | None
    spring_damping_n_s_per_m: float | None
    spring_damping_n_s_per_m_ci95: list[float] | None
    linear_drag_n_s_per_m: float | None
    linear_drag_n_s_per_m_ci95: list[float] | None
    quadratic_drag_kg_per_m: float | None
    quadratic_drag_kg_per_m_ci95: list[float] | None
    offset_m: list[float]
    offset_m_ci95: list[list[float] | None]
    swing_decay_time_s: float | None
    swing_decay_time_s_ci95: list[float | None] | None
    bounce_decay_time_s: float | None
    bounce_decay_time_s_ci95: list[float | None] | None
    length_m: float
    stiffness_n_per_m: float
    mass_kg: float
    gravity_m_s2: float
    residual_rms_m: float
    noise_m: float
    reaches_noise: bool
    converged: bool
    status: str
    precession_per_cycle_deg: float
    precession_per_cycle_stderr_deg: float | None
    model_precession_per_cycle_deg: float | None
    model_precession_per_cycle_stderr_deg: float | None
    theory_precession_per_cycle_deg: float | None
    theory_precession_per_cycle_stderr_deg: float | None
    windows: int
    window_s: float
    samples: int
    windows_joined: bool
    free: list[str]
    undetermined: list[str]
    warnings: list[str]
    train_until_s: float | None = None
    held_back: list[dict[str, float | None]] | None = None
    held_back_mean: dict[str, Any] | None = None
    #: the second order's own estimated error of its mean over the windows' states at the
    #: identified spring (deg; :mod:`swingspring_mj.theory._domain`), apart from the fit's
    #: propagated stderr
    theory_precession_per_cycle_error_deg: float | None = None
    # ---- the real spring's own keys (empty for the point mass: its JSON is unchanged)
    extra_keys: dict[str, Any] = field(default_factory=dict, repr=False)
    # ---- not in the JSON object: what the plot and --save-model need
    extra: dict[str, Any] = field(default_factory=dict, repr=False)

    def as_dict(self) -> dict[str, Any]:
        """The JSON object (every field but ``extra``, with ``extra_keys`` merged in; NaN and
        inf as null)."""
        out = {k: v for k, v in self.__dict__.items() if k not in ("extra", "extra_keys")}
        out.update(self.extra_keys)
        return _clean(out)

    def to_json(self, indent: int | None = 2) -> str:
        import json

        return json.dumps(self.as_dict(), indent=indent)


def _clean(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if isinstance(value, float | np.floating):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


# --------------------------------------------------------------------------- the clip


@dataclass
class _Clip:
    t: NDArray[np.float64]
    obs: NDArray[np.float64]  # (n, d), m
    measured: Any  # TrackedResult of the whole clip

    @property
    def has_z(self) -> bool:
        return self.obs.shape[1] == 3


def _measure(t, x, y, z):
    from swingspring_mj.measure._tracked import measure_arrays

    return measure_arrays(t, x, y, z)


#: the largest swing amplitude the fit takes, as a fraction of the swing length g / omega_R^2
#: (well beyond the project's theories, 0.1-0.8 l, but below a bob swinging over its pivot)
MAX_SWING_OVER_LENGTH = 1.0


def _check_scale(measured: Any, gravity: float) -> None:
    """Refuse a clip whose swing is larger than the pendulum its own swing frequency implies
    (``l = g / omega_R^2``): positions in the wrong unit (millimetres read as metres), not a
    swinging spring. MuJoCo would otherwise diverge on every window and the fit return
    nonsense with infinite intervals."""
    f = float(measured.swing_frequency_hz)
    amp = float(measured.settings.get("swing_amplitude_m", math.nan))
    if not (f > 0.0 and math.isfinite(amp)):
        return
    length = gravity / (2.0 * math.pi * f) ** 2
    if amp > MAX_SWING_OVER_LENGTH * length:
        hint = next(
            (
                f"; positions in {unit} would give {amp * scale:.3g} m: give --units {unit}"
                for unit, scale in (("mm", 1e-3), ("cm", 1e-2))
                if amp * scale <= MAX_SWING_OVER_LENGTH * length
            ),
            "",
        )
        raise InputError(
            f"the clip swings {amp:.3g} m, {amp / length:.3g} times the length g / omega_R^2 = "
            f"{length:.3g} m that its swing frequency {f:.4g} Hz implies: no spring swings "
            f"beyond its pivot, so the positions are in another unit{hint}",
            parameter="units",
        )


def _camera(camera_m: Any, has_z: bool, swing_m: float) -> NDArray | None:
    """The camera's centre (3,), m, checked: three finite numbers, off the rest plane by more
    than the bob's swing (a camera inside the swing sees no projection), an x-y clip."""
    if camera_m is None:
        return None
    from swingspring_mj.core._validate import vectors

    c = np.asarray(vectors(camera_m, "camera position", 3, "m", parameter="camera_m"), float)
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise InputError(
            f"camera position = {camera_m!r}: give three finite numbers x, y, z, m",
            parameter="camera_m",
        )
    if has_z:
        raise InputError(
            "the clip has a z column (a 3-D tracker, not one camera's projection): leave the "
            "camera position out",
            parameter="camera_m",
        )
    least = max(0.05, 2.0 * swing_m)
    if not abs(c[2]) >= least:
        raise InputError(
            f"the camera position's height z = {c[2]:g} m lies within {least:.3g} m of the bob's "
            "rest plane (z = 0): give its height above the plane (negative below it: a floor "
            "camera 0.9 m below is 0,0,-0.9), m",
            parameter="camera_m",
        )
    return c


def _too_short(t: NDArray, exc: Exception) -> None:
    """Re-raise the measurement's refusal as the fit's: what can and cannot be identified."""
    span = float(t[-1] - t[0])
    text = str(exc)
    if "plateau" in text or "short" in text or "modulation" in text or "cycle" in text:
        raise InputError(
            f"the clip cannot be fitted: {text.rstrip('.')}. From a clip shorter than two "
            "modulation cycles (or without modulation) only the swing frequency and the origin "
            "offset are determined; the bounce frequency, the tuning, the losses and the "
            f"precession need at least two complete modulation cycles (the clip spans {span:g} s)"
        ) from None
    raise exc


# --------------------------------------------------------------------------- stages


def _window_counts(span: float, f_swing: float, period: float) -> list[int]:
    final_len = min(span, max(period, _FINAL_WINDOW_PERIODS / f_swing))
    w_final = max(1, round(span / final_len))
    counts = [w_final]
    while span / counts[-1] > 1.9 * _FIRST_WINDOW_PERIODS / f_swing:
        counts.append(counts[-1] * 2)
    return counts[::-1]


def _starting_states(
    clip: _Clip, win: Windows, shared: NDArray, phases: NDArray
) -> NDArray[np.float64]:
    """(W, 6) paper-coordinate states at the window starts (vertical phase ``phases``)."""
    w_r = 2 * math.pi * shared[0]
    w_z = 2 * math.pi * shared[1]
    f = shared[0]
    meas = clip.measured
    amp = vertical_guess(meas.envelope_t, meas.envelope_m, win.starts)
    out = np.zeros((win.count, 6))
    for k, s in enumerate(win.starts):
        out[k, 0], out[k, 3] = harmonic_state(clip.t, clip.obs[:, 0] - shared[5], s, w_r, 2 / f)
        out[k, 1], out[k, 4] = harmonic_state(clip.t, clip.obs[:, 1] - shared[6], s, w_r, 2 / f)
        if clip.has_z:
            out[k, 2], out[k, 5] = harmonic_state(
                clip.t, clip.obs[:, 2] - shared[7], s, w_z, 4 / shared[1]
            )
        else:
            out[k, 2] = amp[k] * math.cos(phases[k])
            out[k, 5] = -amp[k] * w_z * math.sin(phases[k])
    return out


def _grid_states(shoot: Shooting, clip: _Clip, shared: NDArray) -> NDArray[np.float64]:
    """Each window's vertical phase: the best of a grid by the window's residual."""
    win = shoot.windows
    if clip.has_z:
        return _starting_states(clip, win, shared, np.zeros(win.count))
    model = fit_model(shoot.m, shoot.g, shared, timestep=shoot.dt)
    candidates = [
        _starting_states(clip, win, shared, np.full(win.count, ph)) for ph in phase_grid(_PHASES)
    ]
    preds = shoot.predict([model] * len(candidates), [shared] * len(candidates), candidates)
    cost = np.array(
        [
            [np.sum((p - clip.obs[ix]) ** 2) for p, ix in zip(pred, win.index, strict=True)]
            for pred in preds
        ]
    )
    pick = np.argmin(cost, axis=0)
    return np.array([candidates[pick[k]][k] for k in range(win.count)])


def _bounds(shared0: NDArray, scale_m: float, m: float) -> dict[int, tuple[float, float]]:
    w_r = 2 * math.pi * shared0[0]
    loss = 2.0 * m * w_r  # a damping rate of the swing frequency itself: far beyond any spring
    return {
        0: (0.7 * shared0[0], 1.3 * shared0[0]),
        1: (0.7 * shared0[1], 1.3 * shared0[1]),
        2: (-loss, loss),
        # MuJoCo's fluid model ignores negative viscosity and density: the drags are >= 0
        3: (0.0, loss),
        4: (0.0, loss / scale_m),
        5: (shared0[5] - 20 * scale_m, shared0[5] + 20 * scale_m),
        6: (shared0[6] - 20 * scale_m, shared0[6] + 20 * scale_m),
        7: (shared0[7] - 20 * scale_m, shared0[7] + 20 * scale_m),
    }


# --------------------------------------------------------------------------- the fit


def fit_clip(
    t: NDArray,
    x: NDArray,
    y: NDArray,
    z: NDArray | None = None,
    *,
    mass: float = 1.0,
    gravity: float = 9.80665,
    free: list[str] | None = None,
    fixed: dict[str, float] | None = None,
    train_until: float | None = None,
    max_iters: int = 40,
    compare: bool = True,
    join_windows: bool = True,
    camera_m: Any = None,
) -> FitResult:
    """Identify the point-mass spring of a clip (module docstring).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Times, s (any spacing; gaps and dropped frames allowed).
    x, y : ndarray, shape (n,)
        Horizontal positions in the clip's frame, m (origin anywhere).
    z : ndarray, shape (n,), optional
        Vertical position, m.
    mass : float
        Bob mass, kg (the losses are forces: they scale with it; the frequencies do not),
        within :data:`MASS_RANGE_KG`.
    gravity : float
        Gravity, m/s^2 (gives the length ``l = g / omega_R^2``), within
        :data:`GRAVITY_RANGE_M_S2`.
    free : list of str, optional
        Shared parameters to identify (names or :data:`ALIASES`); default :data:`DEFAULT_FREE`
        (``offset_z`` only with z).
    fixed : dict, optional
        Parameters held at a value (name -> value, SI units); a fixed name is not free.
    train_until : float, optional
        Fit only the samples up to this time, s, and predict the held-back cycles.
    max_iters : int
        Levenberg-Marquardt iterations per stage.
    compare : bool
        Run the model and the theory for the precession comparison (default True).
    join_windows : bool
        Join the last stage's windows into one trajectory (default True; False: every
        window's state free of its neighbours', the fit of earlier versions, for studies).
    camera_m : sequence of 3 floats, optional
        The centre of the camera that filmed an x-y clip, in the clip's frame, m (its rest
        plane is ``z = 0``, ``z`` up: a floor camera ``D`` below the origin is ``(0, 0, -D)``).
        The model's bob is then projected from it onto the rest plane, as the tracker's map
        did (:class:`~swingspring_mj.fit._shooting.Shooting`); without it a camera's
        perspective (the bounce's ``z / D`` magnification) biases the frequencies.

    Returns
    -------
    FitResult

    Raises
    ------
    InputError
        A clip too short or without modulation (saying what could be identified), an unknown
        parameter name, a bad value.
    """
    import_sysid()
    from swingspring_mj.core._validate import positive_finite

    check_names(free, fixed)
    mass = positive_finite(mass, "bob mass", "kg", parameter="m")
    mass = _physical(
        mass, MASS_RANGE_KG, "bob mass", "kg", "m", "give the bob's weighed mass in kg"
    )
    gravity = positive_finite(gravity, "gravity", "m/s^2", parameter="g")
    gravity = _physical(
        gravity,
        GRAVITY_RANGE_M_S2,
        "gravity",
        "m/s^2",
        "g",
        "give the local gravity in m/s^2 (9.81 on Earth)",
    )
    t = np.asarray(t, dtype=float)
    cols = [np.asarray(x, dtype=float), np.asarray(y, dtype=float)]
    if z is not None:
        cols.append(np.asarray(z, dtype=float))
    try:
        measured = _measure(t, cols[0], cols[1], cols[2] if z is not None else None)
    except SwingSpringError as exc:
        _too_short(t, exc)
        raise
    _check_scale(measured, gravity)
    camera = _camera(camera_m, z is not None, float(measured.settings.get("swing_amplitude_m", 0)))
    obs = np.column_stack(cols)
    full_clip = _Clip(t=t, obs=obs, measured=measured)
    if train_until is not None:
        train_until = float(train_until)
        keep = t <= train_until
        if not (t[0] < train_until < t[-1]):
            raise InputError(
                f"--train-until {train_until:g} s must lie inside the clip ({t[0]:g} to "
                f"{t[-1]:g} s)",
                parameter="train_until",
            )
        try:
            train_meas = _measure(
                t[keep], obs[keep, 0], obs[keep, 1], obs[keep, 2] if z is not None else None
            )
        except SwingSpringError as exc:
            raise InputError(
                f"the training part (up to {train_until:g} s) cannot be measured: {exc}; train "
                "on a longer part",
                parameter="train_until",
            ) from None
        clip = _Clip(t=t[keep], obs=obs[keep], measured=train_meas)
    else:
        clip = full_clip
    free_idx, shared0 = _parameters(clip, free, fixed, mass)
    scale_m = float(clip.measured.settings.get("swing_amplitude_m", 0.03))
    held = held_loss_check(clip, shared0, free_idx, mass)
    warnings = list(measured.warnings)
    if held is not None:
        warnings.append(held)
    sol, shoot = _stages(
        clip,
        shared0,
        free_idx,
        mass,
        gravity,
        scale_m,
        max_iters,
        join_windows=join_windows,
        camera=camera,
    )
    res = _result(
        full_clip, clip, sol, shoot, mass, gravity, scale_m, warnings, train_until, compare
    )
    if camera is not None:  # only then: the JSON of a clip without one is unchanged
        res.extra_keys["camera_position_m"] = [float(v) for v in camera]
    return res


def _parameters(
    clip: _Clip, free: list[str] | None, fixed: dict[str, float] | None, mass: float
) -> tuple[list[int], NDArray[np.float64]]:
    meas = clip.measured
    f_r = float(meas.swing_frequency_hz)
    f_z = float(meas.bounce_frequency_hz) if meas.bounce_frequency_hz else 2.0 * f_r
    # the swing amplitude's decay time gives the linear drag's start (amplitude e-folds in 2 m / c)
    decay = (meas.decay or {}).get("decay_time_s")
    drag0 = 2.0 * mass / decay if decay and math.isfinite(decay) and decay > 0 else 0.0
    centre = list(meas.centre_m) + [0.0] * (3 - len(meas.centre_m))
    shared0 = np.array([f_r, f_z, 0.0, drag0, 0.0, *centre[:3]])
    names = list(DEFAULT_FREE) if free is None else [SHARED[parameter_index(n)] for n in free]
    if not clip.has_z and "offset_z_m" in names:
        names.remove("offset_z_m")
        if free is not None and "offset_z_m" in [ALIASES.get(n, n) for n in free]:
            raise InputError(
                "offset_z cannot be fitted: the clip has no z column; drop it from --free",
                parameter="free",
            )
    for name, value in (fixed or {}).items():
        p = parameter_index(name)
        if not math.isfinite(float(value)):
            raise InputError(f"--fixed {name}={value} is not a finite number", parameter="fixed")
        shared0[p] = float(value)
        if SHARED[p] in names:
            names.remove(SHARED[p])
    free_idx = sorted(SHARED.index(n) for n in names)
    own = (f_r, f_z)
    for p in (0, 1):
        if shared0[p] <= 0:
            raise InputError(
                f"{SHARED[p]} must be positive, got {shared0[p]:g}: hold it at a positive "
                "frequency (Hz), or leave it free to start from the clip's own",
                parameter="fixed",
            )
        ratio = shared0[p] / own[p]
        if not 1.0 / HELD_FREQUENCY_FACTOR <= ratio <= HELD_FREQUENCY_FACTOR:
            # 1e-300 Hz overflowed into "length l = nan (set with --length)", a flag fit lacks
            raise InputError(
                f"{SHARED[p]} held at {shared0[p]:g} Hz is {ratio:.3g} times the clip's own "
                f"{own[p]:.4g} Hz: no model so far off can follow the clip; hold it within a "
                f"factor of {HELD_FREQUENCY_FACTOR:g} of that (check the unit: Hz, not rad/s), or "
                "leave it free",
                parameter="fixed",
            )
    if shared0[1] <= shared0[0]:
        # a spring hangs stretched only with the bounce above the swing (l0 = l - g / w_Z^2 > 0);
        # was "l0 ... is not positive ... (set with --stiffness)", a flag fit lacks
        raise InputError(
            f"the held frequencies leave the bounce ({shared0[1]:.4g} Hz) at or below the swing "
            f"({shared0[0]:.4g} Hz): no spring hanging at rest has that; check the values held "
            "(Hz, not rad/s) or leave one free",
            parameter="fixed",
        )
    return free_idx, shared0


#: A held frequency further than this factor from the clip's own is refused (2 pi: rad/s
#: given as Hz).
HELD_FREQUENCY_FACTOR = 3.0


#: A held loss whose swing decay time is below this fraction of the clip's own (or of the
#: clip's span, where the clip does not decay measurably) is refused: the model's swing would
#: die long before the clip's does, no start or step can follow the clip, and the trials
#: only probe models that run away (docs/fit.md, "Bad input"). Between this and 1 the fit
#: runs and says which held value the clip contradicts.
HELD_DECAY_REFUSE = 0.1

_LOSS_UNITS = {2: "N s/m", 3: "N s/m", 4: "kg/m"}
_SHORT = {full: short for short, full in ALIASES.items()}


def held_swing_decay(
    shared: NDArray, held: list[int], mass: float, f_swing: float, amplitude_m: float
) -> float:
    """Swing amplitude decay time, s, of the held losses ``held`` (indices 2-4 of
    :data:`SHARED`) of ``shared``: the rate ``c / 2m`` of the linear drag, about half the
    bounce's ``b / 2m`` for the spring damping (it drains the swing only while the energy is
    in the bounce, about half the time), and for the quadratic drag the linear drag
    ``8 c2 omega A / (3 pi)`` that loses the same energy per cycle at the swing amplitude
    ``amplitude_m``; inf with no held loss."""
    w = 2.0 * math.pi * f_swing
    # Python floats: a held value near the float range overflows to inf (decay time 0), quietly
    c_eff = {
        2: 0.5 * float(shared[2]),
        3: float(shared[3]),
        4: 8.0 * float(shared[4]) * w * amplitude_m / (3.0 * math.pi),
    }
    c = sum(c_eff[p] for p in held)
    return 2.0 * mass / c if c > 0 else math.inf


def held_loss_check(clip: _Clip, shared0: NDArray, free_idx: list[int], mass: float) -> str | None:
    """Refuse held losses (``--fixed``) that contradict the clip's own decay, or the warning
    for one that may (None if none is held or the clip allows it).

    The held losses' swing decay time (:func:`held_swing_decay`) against the clip's own
    (``measure``'s decay of the swing amplitude; a clip that does not decay measurably: its
    span, a lower bound of it): below :data:`HELD_DECAY_REFUSE` of it, an InputError naming
    the held values, the decay they imply and the fix; below half of it, a warning (the fit
    runs).
    """
    held = [p for p in (2, 3, 4) if p not in free_idx and shared0[p] > 0.0]
    if not held:
        return None
    meas = clip.measured
    amp = float(meas.settings.get("swing_amplitude_m", math.nan))
    tau = held_swing_decay(shared0, held, mass, float(shared0[0]), amp)
    if not math.isfinite(tau):
        return None
    span = float(clip.t[-1] - clip.t[0])
    decay = (meas.decay or {}).get("decay_time_s")
    if decay is not None and math.isfinite(decay) and decay > 0:
        own, clip_says = float(decay), f"the clip's own swing decays in {float(decay):.3g} s"
    else:
        own, clip_says = span, f"the clip's swing does not decay measurably over its {span:.3g} s"
    if tau >= 0.5 * own:  # within a factor 2: the clip's decay is not that precise
        return None
    values = ", ".join(f"{_SHORT[SHARED[p]]}={shared0[p]:g} {_LOSS_UNITS[p]}" for p in held)
    implied = f"the held {values} makes the swing amplitude decay in about {tau:.3g} s"
    if len(held) == 1 and held[0] == 3:
        implied = f"the held {values} makes the swing amplitude decay in 2 m / c = {tau:.3g} s"
    # the held values scaled to the clip's own decay time
    fix = " and ".join(
        f"{_SHORT[SHARED[p]]} at most {shared0[p] * tau / own:.2g} {_LOSS_UNITS[p]}" for p in held
    )
    if tau <= 0.0:  # the held loss overflows the float range
        raise InputError(
            f"the held {values} is beyond any swing (its decay time is below the float range), "
            f"but {clip_says}: hold a loss many orders of magnitude smaller (check the unit and "
            "--mass), or leave it free",
            parameter="fixed",
        )
    if tau < HELD_DECAY_REFUSE * own:
        raise InputError(
            f"{implied}, but {clip_says} ({own / tau:.3g} times longer): no model with that "
            f"loss can follow the clip; hold {fix} (check the unit and --mass), or leave it "
            "free",
            parameter="fixed",
        )
    return f"{implied}, but {clip_says}: the held value may keep the fit from the clip's noise"


def _stages(
    clip: _Clip,
    shared0: NDArray,
    free_idx: list[int],
    mass: float,
    gravity: float,
    scale_m: float,
    max_iters: int,
    *,
    join_windows: bool = True,
    camera: NDArray | None = None,
) -> tuple[Solution, Shooting]:
    meas = clip.measured
    span = float(clip.t[-1] - clip.t[0])
    counts = _window_counts(span, shared0[0], float(meas.modulation_period_s))
    dt0 = OMEGA_DT / (2 * math.pi * shared0[1])
    bounds = _bounds(shared0, scale_m, mass)
    states = None
    shared = shared0.copy()
    sol = None
    shoot = None
    losses = {2, 3, 4}
    for n, count in enumerate(counts):
        win = Windows.split(clip.t, count)
        last = n == len(counts) - 1
        joins = join_weights(shared[1], float(meas.noise_m)) if (last and join_windows) else None
        # joined: a whole number of steps per window (the end of one is the next one's start)
        dt = dt0 if joins is None else aligned_step(win.length, dt0)
        shoot = Shooting(clip.t, clip.obs, win, mass, gravity, dt, joins=joins, camera=camera)
        if states is None:
            states = _grid_states(shoot, clip, shared)
        else:
            step = sol.states.shape[0] // count
            states = sol.states[::step][:count]
        # the losses only once the windows are long enough to see them decay
        free_now = free_idx if (last or n > 0) else [p for p in free_idx if p not in losses]
        sol = solve(
            shoot,
            shared,
            states,
            free_now,
            list(range(6)),
            bounds,
            scale_m,
            noise_m=float(meas.noise_m),
            max_iters=max_iters,
        )
        shared = sol.shared
    assert sol is not None and shoot is not None
    return sol, shoot


# --------------------------------------------------------------------------- the result


def _interval(value: float, half: float) -> list[float] | None:
    if not math.isfinite(value):
        return None
    return [value - half, value + half]


def _free_cov(sol: Solution, entries: list[int]) -> NDArray[np.float64]:
    return sol.cov[np.ix_(entries, entries)]


def _directions(cov: NDArray) -> list[NDArray]:
    """Principal one-sigma displacements of a covariance block."""
    if cov.size == 0:
        return []
    lam, vec = np.linalg.eigh(0.5 * (cov + cov.T))
    return [math.sqrt(l) * vec[:, i] for i, l in enumerate(lam) if l > 0 and math.isfinite(l)]


def _sigma_runs(
    shoot_args: tuple,
    sol: Solution,
    shared: NDArray,
    free: list[int],
    dyn: list[int],
    block: list[int],
    window: int,
    t: NDArray,
    start: float,
    spring=None,
) -> tuple[list[Any], bool]:
    """:func:`_run_and_measure` of the fit (``shared``, window ``window``'s state) and of the
    fit displaced by one sigma along each principal direction of the covariance of ``block``
    (the free dynamic parameters ``dyn``, then the window's state), for errors propagated
    through a MuJoCo run; and whether the displaced runs ran (if one does not, MuJoCo cannot
    run it: the fit's own run alone, False)."""
    shared_list, state_list = [shared], [sol.states[window]]
    for d in _directions(_free_cov(sol, block)):
        s2, st2 = shared.copy(), sol.states[window].copy()
        for j, i in enumerate(dyn):
            s2[free[i]] += d[j]
        st2 += d[len(dyn) :]
        shared_list.append(s2)
        state_list.append(st2)
    try:
        return _run_and_measure(shoot_args, shared_list, state_list, t, start, spring), True
    except RunFailed:
        try:
            runs = _run_and_measure(shoot_args, shared_list[:1], state_list[:1], t, start, spring)
        except RunFailed:  # the fit's own run goes unstable over the whole clip
            return [(None, None)], False
        return runs, False


def _run_and_measure(
    shoot_args: tuple,
    shared_list: list[NDArray],
    state_list: list[NDArray],
    t: NDArray,
    start: float,
    spring=None,
) -> list[Any]:
    """MuJoCo runs of the (shared, state) pairs from ``start`` over the samples ``t`` and the
    measurement of each (None where it cannot be measured); ``spring`` as
    :class:`~swingspring_mj.fit._shooting.Shooting`'s."""
    from swingspring_mj.measure._tracked import measure_arrays

    mass, gravity, dt = shoot_args
    sel = t >= start
    win = Windows(
        starts=np.array([start]), length=float(t[-1] - start), index=[np.flatnonzero(sel)]
    )
    shoot = Shooting(t, np.zeros((t.size, 2)), win, mass, gravity, dt, spring=spring)
    models = [shoot.model(sh) for sh in shared_list]
    preds = shoot.predict(models, shared_list, [s[None, :] for s in state_list])
    out = []
    for pred in preds:
        p = pred[0]
        try:
            out.append((measure_arrays(t[sel], p[:, 0], p[:, 1], None), p))
        except SwingSpringError:
            out.append((None, p))
    return out


def _result(
    full: _Clip,
    clip: _Clip,
    sol: Solution,
    shoot: Shooting,
    mass: float,
    gravity: float,
    scale_m: float,
    warnings: list[str],
    train_until: float | None,
    compare: bool,
) -> FitResult:
    sh = sol.shared
    free = sol.free_shared
    pos_of = {p: i for i, p in enumerate(free)}
    undetermined = undetermined_names(sol, _bounds(sh, scale_m, mass))

    def value(p: int) -> float | None:
        if p not in pos_of and SHARED[p] in ("quadratic_drag_kg_per_m",) and sh[p] == 0.0:
            return None
        return None if SHARED[p] in undetermined else float(sh[p])

    def ci(p: int) -> list[float] | None:
        if p not in pos_of:
            return None
        half = float(sol.ci_shared[p])
        return [float(sh[p]) - half, float(sh[p]) + half]

    # the t quantile of calculate_intervals: half-width / sigma
    tq = _t_quantile(sol)
    f_r, f_z = float(sh[0]), float(sh[1])
    tuning = f_z / (2 * f_r)
    grad = {0: -f_z / (2 * f_r**2), 1: 1 / (2 * f_r)}
    tun_var = _delta_var(sol, pos_of, grad)
    tuning_ci = _interval(tuning, tq * math.sqrt(tun_var)) if tun_var is not None else None
    # decay times: swing amplitude 2 m / c, bounce amplitude 2 m / (b + c)
    swing_tau, swing_tau_ci = _decay(sol, pos_of, mass, {3: 1.0}, tq)
    bounce_tau, bounce_tau_ci = _decay(sol, pos_of, mass, {2: 1.0, 3: 1.0}, tq)
    rms, noise, reaches = _fit_quality(
        sol, clip, sh, _NOISE_MARGIN, "the model (point mass, these losses) misses part", warnings
    )
    for name in undetermined:
        half = sol.ci_shared[SHARED.index(name)]
        warnings.append(
            f"{name} is undetermined by this clip (95 % interval +-{half:.3g}"
            " covers its whole plausible range); fix it with --fixed or record a longer clip"
        )
    meas = full.measured
    res = FitResult(
        swing_frequency_hz=f_r,
        swing_frequency_hz_ci95=ci(0),
        bounce_frequency_hz=f_z,
        bounce_frequency_hz_ci95=ci(1),
        tuning_ratio=tuning,
        tuning_ratio_ci95=tuning_ci,
        spring_damping_n_s_per_m=value(2),
        spring_damping_n_s_per_m_ci95=ci(2),
        linear_drag_n_s_per_m=value(3),
        linear_drag_n_s_per_m_ci95=ci(3),
        quadratic_drag_kg_per_m=None if 4 not in pos_of else value(4),
        quadratic_drag_kg_per_m_ci95=ci(4),
        offset_m=[float(v) for v in sh[5 : 5 + clip.obs.shape[1]]],
        offset_m_ci95=[ci(p) for p in range(5, 5 + clip.obs.shape[1])],
        swing_decay_time_s=swing_tau,
        swing_decay_time_s_ci95=swing_tau_ci,
        bounce_decay_time_s=bounce_tau,
        bounce_decay_time_s_ci95=bounce_tau_ci,
        length_m=spring_params(mass, gravity, f_r, f_z).l,
        stiffness_n_per_m=spring_params(mass, gravity, f_r, f_z).k,
        **_run_fields(mass, gravity, sol, meas, shoot, clip, rms, noise, reaches),
        free=[SHARED[p] for p in free],
        undetermined=undetermined,
        warnings=warnings,
        train_until_s=train_until,
    )
    res.extra.update(solution=sol, shooting=shoot, clip=full, train_clip=clip)
    if compare:
        _compare(res, full, clip, sol, shoot, mass, gravity, train_until)
    return res


def _fit_quality(
    sol: Solution,
    clip: _Clip,
    shared: NDArray,
    margin: float,
    misses: str,
    warnings: list[str],
) -> tuple[float, float, bool]:
    """The residual RMS (m), the clip's noise (m) and whether the fit reaches it (within
    ``margin``), with the warnings both fits give: decay times of the linear terms only under
    quadratic drag, a residual above the noise (``misses``: which model misses part of the
    motion), no convergence."""
    if shared[4] != 0.0:
        warnings.append(
            "with quadratic drag the decay times are those of the linear terms only (the "
            "quadratic part grows with the amplitude)"
        )
    rms = float(np.sqrt(np.mean(sol.residual**2)))
    noise = float(clip.measured.noise_m)
    reaches = rms <= margin * noise
    if not reaches:
        warnings.append(
            f"the fit does not reach the clip's noise: residual RMS {1e3 * rms:.3g} mm against "
            f"a noise of {1e3 * noise:.3g} mm; {misses} of the motion, and the intervals, "
            "which assume the model describes the clip, may miss the truth by several of "
            "their widths (a filmed clip: give the camera's position, --camera-position)"
        )
    if not sol.converged:
        warnings.append(
            f"the fit did not converge ({sol.status} after {sol.iterations} iterations); the "
            f"best residual RMS is {1e3 * rms:.3g} mm; the numbers are the best point found"
        )
    return rms, noise, reaches


def _run_fields(
    mass: float,
    gravity: float,
    sol: Solution,
    meas: Any,
    shoot: Shooting,
    clip: _Clip,
    rms: float,
    noise: float,
    reaches: bool,
) -> dict[str, Any]:
    """The :class:`FitResult` fields the point and the real-spring fits fill alike: the bob
    and gravity, the residual against the noise, the solver's outcome, the clip's measured
    precession (the model's and the theory's are filled by :func:`_compare`) and the
    windows (whether joined into one trajectory)."""
    return {
        "mass_kg": mass,
        "gravity_m_s2": gravity,
        "residual_rms_m": rms,
        "noise_m": noise,
        "reaches_noise": reaches,
        "converged": sol.converged,
        "status": sol.status,
        "precession_per_cycle_deg": float(meas.precession_per_cycle_deg),
        "precession_per_cycle_stderr_deg": meas.precession_per_cycle_stderr_deg,
        "model_precession_per_cycle_deg": None,
        "model_precession_per_cycle_stderr_deg": None,
        "theory_precession_per_cycle_deg": None,
        "theory_precession_per_cycle_stderr_deg": None,
        "windows": shoot.windows.count,
        "window_s": float(shoot.windows.length),
        "samples": int(clip.t.size),
        "windows_joined": shoot.joins is not None,
    }


def undetermined_names(sol: Solution, bounds: dict[int, tuple[float, float]]) -> list[str]:
    """The free shared parameters the data do not determine: an infinite 95 % interval
    (``calculate_intervals`` gives inf where a null direction of the Jacobian touches the
    parameter) or one wider than half the parameter's plausible range ``bounds``."""
    out = []
    for p in sol.free_shared:
        half = sol.ci_shared[p]
        lo, hi = bounds[p]
        if not math.isfinite(half) or half > 0.5 * (hi - lo):
            out.append(SHARED[p])
    return out


def _t_quantile(sol: Solution) -> float:
    ok = [p for p in sol.free_shared if math.isfinite(sol.ci_shared[p]) and sol.sigma_shared[p] > 0]
    if not ok:
        return 1.96
    p = ok[0]
    return float(sol.ci_shared[p] / sol.sigma_shared[p])


def _delta_var(sol: Solution, pos_of: dict[int, int], grad: dict[int, float]) -> float | None:
    idx = [p for p in grad if p in pos_of]
    if not idx:
        return 0.0
    g = np.array([grad[p] for p in idx])
    c = _free_cov(sol, [pos_of[p] for p in idx])
    var = float(g @ c @ g)
    return var if math.isfinite(var) and var >= 0 else None


def _decay(
    sol: Solution, pos_of: dict[int, int], mass: float, terms: dict[int, float], tq: float
) -> tuple[float | None, list[float | None] | None]:
    """Amplitude decay time ``2 m / rate`` (s) of the loss rate ``sum w_p x_p`` and its 95 %
    interval, the rate's interval mapped through ``2 m / rate`` (an end at a rate <= 0 is
    None: no decay within the interval). The time itself is None where the rate is <= 0."""
    rate = float(sum(sol.shared[p] * w for p, w in terms.items()))
    var = _delta_var(sol, pos_of, dict(terms))
    tau = 2 * mass / rate if rate > 0 else None
    if var is None or not any(p in pos_of for p in terms):
        return tau, None
    half = tq * math.sqrt(var)
    hi_rate, lo_rate = rate + half, rate - half
    if hi_rate <= 0:
        return tau, [None, None]  # the whole interval of the rate is <= 0: no decay
    return tau, [2 * mass / hi_rate, 2 * mass / lo_rate if lo_rate > 0 else None]


def _compare(
    res: FitResult,
    full: _Clip,
    clip: _Clip,
    sol: Solution,
    shoot: Shooting,
    mass: float,
    gravity: float,
    train_until: float | None,
    *,
    spring=None,
    names: tuple[str, ...] = SHARED,
    params_of=None,
) -> None:
    """The model's and the theory's precession, with propagated errors; the held-back steps.

    ``spring``, ``names`` and ``params_of`` (the theory's point mass of a shared vector) for
    another spring than the point mass (:mod:`swingspring_mj.fit._real`)."""
    sh, free = sol.shared, sol.free_shared
    n_sh = len(free)
    dyn = [
        i for i, p in enumerate(free) if SHARED[p] in DYNAMIC and names[p] not in res.undetermined
    ]
    args = (mass, gravity, shoot.dt)
    start = float(shoot.windows.starts[0])
    block = dyn + [n_sh + q for q in range(6)]
    runs, propagated = _sigma_runs(args, sol, sh, free, dyn, block, 0, full.t, start, spring)
    base, model_path = runs[0]
    if not propagated and model_path is not None:
        res.warnings.append(
            "the model's precession error could not be propagated (a one-sigma displacement of "
            "the fit does not run); it is given without an error"
        )
    res.extra["model_path"] = model_path
    res.extra["model_measured"] = base
    if model_path is None:
        res.warnings.append(
            "the identified model's own MuJoCo run over the clip goes unstable: no model precession"
        )
    elif base is None:
        res.warnings.append("the identified model's own run shows no measurable precession")
    else:
        res.model_precession_per_cycle_deg = float(base.precession_per_cycle_deg)
        deltas = [
            r.precession_per_cycle_deg - base.precession_per_cycle_deg
            for r, _ in runs[1:]
            if r is not None
        ]
        if len(runs) > 1:
            res.model_precession_per_cycle_stderr_deg = float(np.sqrt(np.sum(np.square(deltas))))
    _theory(res, sol, mass, gravity, names=names, params_of=params_of)
    if train_until is not None:
        _held_back(res, full, sol, shoot, args, train_until, spring=spring, names=names)


def _theory_step(params, state) -> float | None:
    from swingspring_mj.core._state import InitialState
    from swingspring_mj.theory._normal_form2 import second_order_prediction

    try:
        # the domain (and its warnings) once, in _theory: not at every perturbed state
        pred = second_order_prediction(InitialState(state[:3], state[3:]), params, domain=False)
    except (SwingSpringError, ValueError, ZeroDivisionError, FloatingPointError):
        return None
    v = float(pred.precession_per_cycle_deg)
    return v if math.isfinite(v) else None


def _theory(
    res: FitResult,
    sol: Solution,
    mass: float,
    gravity: float,
    *,
    names: tuple[str, ...] = SHARED,
    params_of=None,
) -> None:
    """Second-order theory at the identified frequencies and length, for every window's state
    (its constants of motion), averaged over the windows; errors from the frequencies'
    covariance (or, ``params_of`` given, that of the shared entries 0 and 1 it maps to the
    theory's point mass: a real spring's ``k, l``) and the windows' states, linearised
    together with their full covariance (joined windows' states are correlated)."""
    sh, free = sol.shared, sol.free_shared
    if params_of is None:

        def params_of(shared):
            return spring_params(mass, gravity, shared[0], shared[1])

    params = params_of(sh)
    steps = [_theory_step(params, s) for s in sol.states]
    good = [k for k, v in enumerate(steps) if v is not None]
    if not good:
        res.warnings.append("the second-order theory has no prediction for these states")
        return
    mean = float(np.mean([steps[k] for k in good]))
    # linearised over the frequencies and every window's state together, with their full
    # covariance: joined windows lie on one trajectory, so their states' errors are
    # correlated (and correlated with the frequencies'); each entry's change of the mean for
    # one sigma of it, then var = d^T R d with R the entries' correlation
    freq = [i for i, p in enumerate(free) if p in (0, 1) and names[p] not in res.undetermined]
    n_sh = len(free)
    entries = freq + [n_sh + 6 * k + q for k in good for q in range(6)]
    cov = _free_cov(sol, entries)
    sig = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    delta = np.zeros(len(entries))
    for e, i in enumerate(entries):
        if not (math.isfinite(sig[e]) and sig[e] > 0):
            continue
        if i < n_sh:
            s2 = sh.copy()
            s2[free[i]] += sig[e]
            p2 = params_of(s2)
            vals = [_theory_step(p2, sol.states[k]) for k in good]
            if all(v is not None for v in vals):
                delta[e] = float(np.mean(vals)) - mean
            continue
        k, q = divmod(i - n_sh, 6)
        state = sol.states[k].copy()
        state[q] += sig[e]
        v = _theory_step(params, state)
        if v is not None:
            delta[e] = (v - steps[k]) / len(good)
    ok = np.isfinite(sig) & (sig > 0)
    corr = cov[np.ix_(ok, ok)] / np.outer(sig[ok], sig[ok])
    var = max(float(delta[ok] @ corr @ delta[ok]), 0.0) if np.any(ok) else 0.0
    res.theory_precession_per_cycle_deg = mean
    res.theory_precession_per_cycle_stderr_deg = math.sqrt(var)
    from swingspring_mj.core._state import InitialState
    from swingspring_mj.theory._normal_form2 import theory_domain

    first = sol.states[good[0]]
    try:
        domain = theory_domain(InitialState(first[:3], first[3:]), params)
    except SwingSpringError as exc:
        res.warnings.append(f"second-order theory: {exc}")
    else:
        err = _own_error_of_mean(params, sol, good, steps)
        res.theory_precession_per_cycle_error_deg = float(err) if math.isfinite(err) else None
        # the domain's text quotes the first window's step estimate: the fit's theory is the
        # windows' mean, whose own error is printed beside it, so the text says that one
        first_window = f"second order +-{domain.precession_error_deg:.2g} deg"
        mean_windows = f"second order +-{err:.2g} deg (the windows' mean)"
        res.warnings.extend(
            f"second-order theory: {w.replace(first_window, mean_windows)}" for w in domain.warnings
        )


def _own_error_of_mean(params, sol, good: list[int], steps: list) -> float:
    """The second order's own error of the windows' mean step (deg): the windows' signed
    third-order corrections averaged plus the mean of their own-error terms (the second
    order's error changes with where on its orbit a state is and partly cancels in the mean:
    along the shipped sample's true orbit the windows' errors are -0.27 to +0.25 deg, their
    mean -0.025). Where a window has no third order: the mean of the windows' estimates."""
    from swingspring_mj.core._state import InitialState
    from swingspring_mj.theory._domain import _principal_deg
    from swingspring_mj.theory._normal_form2 import theory_domain
    from swingspring_mj.theory._normal_form3 import third_order_prediction

    ests, corrections = [], []
    for k in good:
        state = InitialState(sol.states[k][:3], sol.states[k][3:])
        try:
            ests.append(theory_domain(state, params).precession_error_deg)
            with np.errstate(all="ignore"):
                p3 = third_order_prediction(state, params).precession_per_cycle_deg
            corrections.append(_principal_deg(p3 - steps[k]))
        except (SwingSpringError, ValueError, ArithmeticError, np.linalg.LinAlgError):
            corrections.append(math.nan)
        if not math.isfinite(ests[-1]):
            return math.inf
    d = np.asarray(corrections)
    e = np.asarray(ests)
    if not np.all(np.isfinite(d)):
        return float(np.mean(e))  # |mean error| <= mean |error| <= mean estimate
    return float(abs(np.mean(d)) + np.mean(e - np.abs(d)))


def _held_back(
    res: FitResult,
    full: _Clip,
    sol: Solution,
    shoot: Shooting,
    args: tuple,
    train_until: float,
    *,
    spring=None,
    names: tuple[str, ...] = SHARED,
) -> None:
    """The identified model run from the last training window over the held-back part; its
    steps beside the measured ones (matched by their plateau times), each with its error.
    ``spring`` and ``names`` as :func:`_compare`'s (the real spring's run and parameter names).

    The predicted steps' errors are propagated from the fit like the model's precession
    (:func:`_compare`): MuJoCo runs displaced along every principal one-sigma direction of the
    covariance of the dynamic parameters and the last window's state, each measured like the
    clip. The measured steps' errors are ``measure``'s (consecutive steps share a plateau, so
    they are anticorrelated). ``res.held_back_mean`` compares the mean over the held-back
    cycles, and the chi-square of the per-cycle differences uses their full covariance.
    """
    sh, free = sol.shared, sol.free_shared
    n_sh = len(free)
    last = shoot.windows.count - 1
    start = float(shoot.windows.starts[-1])
    # DYNAMIC by position (the real spring's k, l stand where the frequencies do)
    dyn = [
        i for i, p in enumerate(free) if SHARED[p] in DYNAMIC and names[p] not in res.undetermined
    ]
    block = dyn + [n_sh + 6 * last + q for q in range(6)]
    runs, propagated = _sigma_runs(args, sol, sh, free, dyn, block, -1, full.t, start, spring)
    if not propagated:
        res.warnings.append(
            "the held-back steps' prediction errors could not be propagated (a one-sigma "
            "displacement of the fit does not run); they are given without an error"
        )
    (pred, path), displaced = runs[0], [r for r, _ in runs[1:]]
    meas = full.measured
    rows: list[dict[str, float | None]] = []
    used: list[int] = []  # the measured steps compared
    deltas: list[list[float | None]] = []  # per row: each displaced run's step - the prediction
    if pred is not None:
        period = float(meas.modulation_period_s)
        for i, step in enumerate(meas.steps_deg):
            t0 = float(meas.plateau_times_s[i])
            if t0 < train_until:
                continue
            j = _matching_step(pred, t0, period)
            if j is None:
                continue
            p_step = float(pred.steps_deg[j])
            row_d = []
            for r in displaced:
                k = None if r is None else _matching_step(r, t0, period)
                row_d.append(None if k is None else float(r.steps_deg[k]) - p_step)
            used.append(i)
            deltas.append(row_d)
            rows.append(
                {
                    "start_s": t0,
                    "measured_deg": float(step),
                    "measured_stderr_deg": float(meas.step_stderr_deg[i]),
                    "predicted_deg": p_step,
                    "predicted_stderr_deg": None,
                    "difference_deg": p_step - float(step),
                }
            )
    if not rows:
        res.warnings.append(
            "no complete held-back cycle to predict after --train-until "
            f"{train_until:g} s; train on a shorter part"
        )
        res.held_back = rows
        res.extra["held_back_path"] = path
        return
    # the differences' covariance: the measured steps' (shared plateaus) plus the prediction's
    n = len(rows)
    s_p = np.asarray(meas.plateau_azimuth_stderr_deg, dtype=float)  # deg, per plateau
    lift = np.zeros((n, s_p.size))  # step = p[i + 1] - p[i]
    for r, i in enumerate(used):
        lift[r, i], lift[r, i + 1] = -1.0, 1.0
    cov_m = lift @ np.diag(s_p**2) @ lift.T
    # a direction whose displaced run lost one of the held-back plateaus is not propagated
    ok = [k for k in range(len(displaced)) if all(d[k] is not None for d in deltas)]
    dmat = np.array([[deltas[r][k] for k in ok] for r in range(n)], dtype=float).reshape(n, -1)
    propagated = len(ok) == len(displaced) and len(displaced) > 0
    if len(ok) < len(displaced):
        res.warnings.append(
            f"{len(displaced) - len(ok)} of the {len(displaced)} one-sigma displacements of the "
            "fit lose a held-back plateau; the predicted steps' errors leave them out"
        )
    cov_p = dmat @ dmat.T
    for r, row in enumerate(rows):
        row["predicted_stderr_deg"] = math.sqrt(cov_p[r, r]) if ok else None
        comb = math.sqrt(cov_m[r, r] + (cov_p[r, r] if ok else 0.0))
        row["difference_stderr_deg"] = comb
        row["difference_pull"] = row["difference_deg"] / comb if comb > 0 else math.nan
    diff = np.array([row["difference_deg"] for row in rows])
    w = np.full(n, 1.0 / n)
    var_pm = float(w @ cov_p @ w) if ok else math.nan
    var_mm = float(w @ cov_m @ w)
    var_d = var_mm + (var_pm if ok else 0.0)
    try:
        chi2 = float(diff @ np.linalg.solve(cov_m + cov_p, diff))
    except np.linalg.LinAlgError:
        chi2 = math.nan
    mean_d = float(np.mean(diff))
    res.held_back_mean = {
        "cycles": n,
        "predicted_deg": float(np.mean([row["predicted_deg"] for row in rows])),
        "predicted_stderr_deg": math.sqrt(var_pm) if ok else None,
        "measured_deg": float(np.mean([row["measured_deg"] for row in rows])),
        "measured_stderr_deg": math.sqrt(var_mm),
        "difference_deg": mean_d,
        "difference_stderr_deg": math.sqrt(var_d),
        "difference_pull": mean_d / math.sqrt(var_d) if var_d > 0 else math.nan,
        "chi2": chi2,
        "chi2_dof": n,
        "errors_propagated": propagated,
    }
    res.held_back = rows
    res.extra["held_back_path"] = path


def _matching_step(measured: Any, t0: float, period: float) -> int | None:
    """Index of the step of ``measured`` that starts at the plateau nearest ``t0`` (s), or None
    when no plateau lies within half a modulation ``period`` (s) of it."""
    starts = measured.plateau_times_s[:-1]
    if starts.size == 0:
        return None
    j = int(np.argmin(np.abs(starts - t0)))
    if abs(starts[j] - t0) > 0.5 * period or j >= measured.steps_deg.size:
        return None
    return j
