"""``fit_real_clip``: identify the user's own real spring (massive coil, finite bob) of a clip.

The user knows the bob's mass, the coil's mass and the bob's size (weighed and measured) and
gives them as the real-spring options every other command takes (``--spring-mass``,
``--segments``, ``--bob-radius``, ...: :class:`~swingspring_mj.core.real_spring.options.
SpringOptions`). What is unknown are the spring's stiffness ``k`` and its equilibrium length
``l`` (pivot to bob centre; the rest length ``L0 = l - (m + M/2) g / k``), the losses and the
origin offset. Steps (docs/fit.md, "Fitting your own spring"):

1. **The point-mass fit** (:func:`~swingspring_mj.fit._fit.fit_clip`, cheap): windows, every
   window's bob state, the two frequencies, the losses and the offset.
2. **Start** ``k, l``: the real spring whose own small-oscillation frequencies
   (:func:`~swingspring_mj.core._tune.small_oscillations`) are the point fit's (Newton on the
   linearisation).
3. **Solve** the same multiple-shooting problem with the real-spring MJCF
   (:mod:`swingspring_mj.core.real_spring.build`) stepped by ``mujoco.rollout``: shared
   ``k, l``, spring damping, drags and offsets, every window started from its bob state with
   the coil straight (:func:`~swingspring_mj.core.real_spring.engine.real_state_to_qpos_qvel`).
4. **Report** the identified real spring's own frequencies (``small_oscillations`` of the
   fitted model, intervals through its Jacobian in ``k, l``), the tuning ratio, ``k``, ``l``
   and ``L0`` with intervals, the decay times of its linearisation with the fitted losses,
   the model's precession (MuJoCo run of the identified real spring) and the theory's: the
   point mass at the true ``l`` with the real spring's two frequencies (the equivalent point
   mass of ``precession``, :func:`~swingspring_mj.measure._measure.theory_params`).

Losses in the real-spring model: the spring damping is the coil's own (slide or tendon
damping ``n b`` per segment: ``b`` for the whole spring, the schema's ``damping_ns_per_m``);
the linear and quadratic drag act on the bob alone, through MuJoCo's ellipsoid fluid model on
its geom (viscous ``c`` and blunt drag ``c2`` per unit of the option viscosity and density,
calibrated on a free body of the same geom: ``6 pi mu r`` for a sphere; a point bob gets a
0.1 mm drag geom ``bob_drag``, whose viscous torque its tiny spin inertia survives); the
coil's nodes carry a vanishing ellipsoid geom each (``coil_nodrag_i``) so that the fluid model
leaves them alone (without a geom MuJoCo's inertia-box model would drag them too).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError, RunFailed, SwingSpringError
from swingspring_mj.core._mujoco_gl import import_mujoco
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core.real_spring.build import add_bob_drag_geoms
from swingspring_mj.fit._names import ALIASES, SHARED, check_names

mujoco = import_mujoco()

__all__ = ["REAL_ALIASES", "REAL_SHARED", "RealSpring", "fit_real_clip"]

REAL_SHARED = ("stiffness_n_per_m", "length_m", *SHARED[2:])
"""The real fit's shared vector: stiffness ``k`` (N/m) and equilibrium length ``l`` (m, pivot
to bob centre) in place of the point mass's two frequencies; the rest as :data:`SHARED`."""

REAL_ALIASES = {"stiffness": "stiffness_n_per_m", "length": "length_m"}
"""Short names of the real fit's own parameters (``--fixed stiffness=...``)."""

#: RK4 step of the real fit: omega_Z dt = 0.1 (the frequency bias (omega dt)^4 / 120 = 8e-7,
#: the numerical bounce damping 1e-6 /s: neither is compensated, both far below the intervals
#: of a clip of minutes), and at most 1.5 / omega of the coil's fastest mode (RK4's stability
#: limit is 2.83; the engine's MAX_OMEGA_DT is 1.8).
REAL_OMEGA_DT = 0.1
FASTEST_OMEGA_DT = 1.5
_REAL_ITERS = 15
_FD_REL = 1e-5  # relative step of d(frequencies)/d(k, l): small_oscillations is ~1e-10 exact


class RealSpring:
    """The real spring of ``options`` (losses taken out: the fit identifies them) for the bob
    mass ``m`` (kg) under gravity ``g`` (m/s^2): the stepped models of shared vectors (order
    :data:`REAL_SHARED`) and the straight-coil start of bob states, for
    :class:`~swingspring_mj.fit._shooting.Shooting`."""

    def __init__(self, m: float, g: float, options) -> None:
        self.m, self.g = m, g
        self.options = replace(
            options, damping_ns_per_m=0.0, air_density_kg_m3=0.0, air_viscosity_pa_s=0.0
        )
        self._params: dict[int, tuple[mujoco.MjModel, SpringParams]] = {}
        self._units: dict[tuple, tuple[float, float]] = {}

    # ------------------------------------------------------------------ the model
    def params(self, shared: NDArray) -> SpringParams:
        """``m, l, g, k`` of a shared vector (``k = shared[0]``, ``l = shared[1]``)."""
        return SpringParams(m=self.m, l=float(shared[1]), g=self.g, k=float(shared[0]))

    def drag_units(self, geom) -> tuple[float, float]:
        """Linear drag per unit viscosity (N s/m per Pa s) and quadratic drag per unit density
        (kg/m per kg/m^3) along x of the bob's geom ``geom`` (an ``MjsGeom``; a point bob's
        drawn sphere is ``0.05 l``: its size moves with ``l``), measured on a free body of
        that geom."""
        key = (int(geom.type), tuple(float(v) for v in geom.size))
        if key not in self._units:
            probe = mujoco.MjSpec()
            body = probe.worldbody.add_body(name="probe", pos=[0, 0, 1])
            body.add_freejoint()
            g = body.add_geom(type=geom.type, size=geom.size, mass=1.0)
            g.fluid_ellipsoid = 1.0
            g.fluid_coefs = [0.5, 0.0, 0.0, 0.0, 0.0]
            probe.option.gravity = [0, 0, 0]
            model = probe.compile()
            data = mujoco.MjData(model)
            out = []
            for visc, dens in ((1.0, 0.0), (0.0, 1.0)):
                model.opt.viscosity, model.opt.density = visc, dens
                mujoco.mj_resetData(model, data)
                data.qvel[0] = 1.0
                mujoco.mj_forward(model, data)
                out.append(-float(data.qfrc_fluid[0]))
            if len(self._units) > 1024:
                self._units.clear()
            self._units[key] = (out[0], out[1])
        return self._units[key]

    def spec(self, shared: NDArray, *, compute: bool = True, save: bool = False) -> mujoco.MjSpec:
        """The ``MjSpec`` of the real spring with the losses of ``shared`` (``save``: the
        file of ``swingspring model``, with its keyframes and the engine's time step; the
        drag geoms only where a drag is set)."""
        from swingspring_mj.core._model import build_spec

        params = self.params(shared)
        b, c, c2 = (float(v) for v in shared[2:5])
        if save:
            from swingspring_mj.core._mjcf import model_spec

            spec, _ = model_spec(params, self.options)
        else:
            spec = build_spec(params, options=self.options, compute=compute)
        n = self.options.segments
        for i in range(1, n + 1):
            joint = spec.joint(f"slide_{i}")
            target = joint if joint is not None else spec.tendon(f"segment_{i}")
            damping = np.zeros_like(np.asarray(target.damping, dtype=float))
            damping.flat[0] = n * b
            target.damping = damping if damping.ndim else n * b
        if save and c == 0.0 and c2 == 0.0:
            return spec
        geom = add_bob_drag_geoms(spec, self.options)
        unit_c, unit_c2 = self.drag_units(geom)
        spec.option.viscosity = c / unit_c
        spec.option.density = c2 / unit_c2
        return spec

    def model(self, shared: NDArray, timestep: float) -> mujoco.MjModel:
        """The compiled model stepped by the fit (RK4 at ``timestep``, s)."""
        try:
            model = self.spec(shared).compile()
        except SwingSpringError:
            raise
        except Exception as exc:  # MuJoCo's compiler: say which spring
            raise InputError(
                f"MuJoCo cannot build the real spring k = {shared[0]:g} N/m, l = "
                f"{shared[1]:g} m: {' '.join(str(exc).split())}"
            ) from None
        model.opt.timestep = timestep
        if len(self._params) > 256:  # the models of one Jacobian are what predict() needs
            self._params.clear()
        self._params[id(model)] = (model, self.params(shared))
        return model

    def _of(self, model: mujoco.MjModel) -> SpringParams:
        return self._params[id(model)][1]

    def initial(self, model: mujoco.MjModel, states: NDArray) -> NDArray[np.float64]:
        """Full-physics states (W, nstate) of the (W, 6) bob states, the coil straight."""
        from swingspring_mj.core._mujoco_runner import physics_states
        from swingspring_mj.core.real_spring.engine import real_state_to_qpos_qvel

        params = self._of(model)
        pairs = [real_state_to_qpos_qvel(s[:3], s[3:], params, self.options, model) for s in states]
        return physics_states(model, pairs)

    def rest_height(self, model: mujoco.MjModel) -> float:
        """The bob's height at rest, m (pivot at ``2 l``, bob ``l`` below it)."""
        from swingspring_mj.core.real_spring.geometry import pivot_height

        params = self._of(model)
        return pivot_height(params) - params.l

    def restart_jump(
        self, shared: NDArray, state: NDArray, length: float, timestep: float
    ) -> tuple[float, float]:
        """The bob-state jump that restarting the coil straight is worth, (m, m/s) RMS over
        the components: the real spring run from the bob ``state`` (6,) for two windows of
        ``length`` s (RK4 at ``timestep``, a divisor of it), against the same run restarted
        at the second window from its bob state with the coil straight; the jump is the
        least-squares change of that restart's bob state that best takes the difference out
        over the second window (what a join of the bob's state alone cannot carry: the coil's
        own modes)."""
        from swingspring_mj.fit._shooting import Shooting, Windows

        n = round(length / timestep)
        t = np.arange(2 * n + 1) * timestep
        second = np.arange(n, 2 * n + 1, 2)
        model = self.model(shared, timestep)
        one = Shooting(
            t,
            np.zeros((t.size, 3)),
            Windows(starts=np.zeros(1), length=2 * n * timestep, index=[second]),
            self.m,
            self.g,
            timestep,
            spring=self,
        )
        through = one.predict([model], [shared], [state[None, :]])[0][0]
        two = Shooting(
            t,
            np.zeros((t.size, 3)),
            Windows(
                starts=np.array([0.0, n * timestep]),
                length=n * timestep,
                index=[np.arange(0), second],
            ),
            self.m,
            self.g,
            timestep,
            spring=self,
            joins=np.ones(6),
        )
        states = np.array([state, np.zeros(6)])
        states[1] = two._rollout([model], [shared], [states])[1][0][0]
        # the second window restarted straight, and displaced along each bob-state component
        h = np.array([1e-7, 1e-7, 1e-7, 1e-6, 1e-6, 1e-6])
        trials = [states] + [states + np.outer([0.0, 1.0], h[q] * np.eye(6)[q]) for q in range(6)]
        preds = two.predict([model] * 7, [shared] * 7, trials)
        base = preds[0][1]
        diff = (base - through).ravel()
        jac = np.column_stack([((p[1] - base) / h[q]).ravel() for q, p in enumerate(preds[1:])])
        jump, *_ = np.linalg.lstsq(jac, -diff, rcond=None)
        return (
            float(np.sqrt(np.mean(jump[:3] ** 2))),
            float(np.sqrt(np.mean(jump[3:] ** 2))),
        )

    # ------------------------------------------------------------------ its frequencies
    def frequencies(self, k: float, l: float) -> tuple[float, float]:
        """The real spring's own swing and bounce frequencies, Hz."""
        from swingspring_mj.core._tune import small_oscillations

        modes = small_oscillations(self.params([k, l]), self.options)
        return modes.swing_hz, modes.bounce_hz

    def frequency_jacobian(self, k: float, l: float) -> NDArray[np.float64]:
        """``d(f_R, f_Z) / d(k, l)``, (2, 2), Hz per N/m and per m (central differences)."""
        jac = np.empty((2, 2))
        for c, (dk, dl) in enumerate(((_FD_REL * k, 0.0), (0.0, _FD_REL * l))):
            up = np.array(self.frequencies(k + dk, l + dl))
            down = np.array(self.frequencies(k - dk, l - dl))
            jac[:, c] = (up - down) / (2.0 * (dk + dl))
        return jac

    def invert(self, f_r: float, f_z: float) -> tuple[float, float]:
        """``k, l`` whose own frequencies are ``f_r, f_z`` (Hz): Newton from the point mass's
        ``l = g / omega_R^2``, ``k = m omega_Z^2``."""
        k, l = self.m * (2 * math.pi * f_z) ** 2, self.g / (2 * math.pi * f_r) ** 2
        target = np.array([f_r, f_z])
        for _ in range(8):
            f = np.array(self.frequencies(k, l))
            if np.all(np.abs(f - target) <= 1e-12 * target):
                break
            step = np.linalg.solve(self.frequency_jacobian(k, l), target - f)
            k, l = k + step[0], l + step[1]
        return float(k), float(l)

    def time_step(self, shared: NDArray) -> float:
        """The fit's RK4 step, s: ``omega_Z dt = 0.1`` and within the coil's fastest mode."""
        from swingspring_mj.core._tune import fastest_mode

        f_z = self.frequencies(shared[0], shared[1])[1]
        model = self.model(shared, 1e-3)
        return min(REAL_OMEGA_DT / (2 * math.pi * f_z), FASTEST_OMEGA_DT / fastest_mode(model))

    def equivalent_point_mass(self, shared: NDArray) -> SpringParams:
        """The point mass the theory takes for the real spring of ``shared``: its own two
        frequencies at its true length (``sqrt(l^2 + rho^2)`` for a finite bob), as
        ``precession`` does (:func:`~swingspring_mj.measure._measure.theory_params`)."""
        from swingspring_mj.measure._measure import swing_length

        params = self.params(shared)
        f_r, f_z = self.frequencies(shared[0], shared[1])
        return params.with_frequencies(
            2 * math.pi * f_r, 2 * math.pi * f_z, length=swing_length(params, self.options)
        )

    # ------------------------------------------------------------------ its losses
    def decay_rates(self, shared: NDArray) -> tuple[float, float]:
        """Amplitude decay rates (1/s) of the slowest swing and bounce modes of the
        linearisation about rest with the losses of ``shared`` (the quadratic drag vanishes
        there): ``-Re s`` of the eigenvalue whose ``Im s`` is nearest each mode's frequency."""
        model = self.model(shared, 1e-3)
        f_r, f_z = self.frequencies(shared[0], shared[1])
        data = mujoco.MjData(model)
        nv = model.nv
        eps = 1e-6
        dq = np.zeros((nv, nv))
        dv = np.zeros((nv, nv))
        for j in range(nv):
            cols = []
            for sign in (1.0, -1.0):
                step = np.zeros(nv)
                step[j] = sign * eps
                qpos = model.qpos0.copy()
                mujoco.mj_integratePos(model, qpos, step, 1.0)
                mujoco.mj_resetData(model, data)
                data.qpos[:] = qpos
                mujoco.mj_forward(model, data)
                a_q = data.qacc.copy()
                mujoco.mj_resetData(model, data)
                data.qvel[j] = sign * eps
                mujoco.mj_forward(model, data)
                cols.append((a_q, data.qacc.copy()))
            dq[:, j] = (cols[0][0] - cols[1][0]) / (2 * eps)
            dv[:, j] = (cols[0][1] - cols[1][1]) / (2 * eps)
        a = np.block([[np.zeros((nv, nv)), np.eye(nv)], [dq, dv]])
        s = np.linalg.eigvals(a)
        out = []
        for f in (f_r, f_z):
            w = 2 * math.pi * f
            pick = s[np.argmin(np.abs(s.imag - w))]
            out.append(-float(pick.real))
        return out[0], out[1]


# --------------------------------------------------------------------------- the fit


def _real_names(free: list[str] | None, fixed: dict[str, float] | None):
    """Split ``--free``/``--fixed`` into the point pre-fit's and the real fit's own (k, l)."""
    own_free, own_fixed = None, {}
    point_free, point_fixed = None, {}
    for name, value in (fixed or {}).items():
        full = REAL_ALIASES.get(name, name)
        if full in REAL_SHARED[:2]:
            own_fixed[full] = value
        elif ALIASES.get(name, name) in SHARED[:2]:
            raise InputError(
                f"--fixed {name}: with a real spring the fit identifies the stiffness and the "
                "length, whose own frequencies are reported; fix stiffness=N_PER_M or "
                "length=M instead",
                parameter="fixed",
            )
        else:
            point_fixed[name] = value
    if free is not None:
        own_free, point_free = [], []
        for name in free:
            full = REAL_ALIASES.get(name, name)
            if full in REAL_SHARED[:2]:
                own_free.append(REAL_SHARED.index(full))
            elif ALIASES.get(name, name) in SHARED[:2]:
                raise InputError(
                    f"--free {name}: with a real spring the free parameters are stiffness and "
                    "length (their frequencies are reported), not the frequencies",
                    parameter="free",
                )
            else:
                point_free.append(name)
        point_free += ["swing_frequency", "bounce_frequency"]
    return own_free, own_fixed, point_free, point_fixed


def fit_real_clip(
    t: NDArray,
    x: NDArray,
    y: NDArray,
    z: NDArray | None = None,
    *,
    mass: float,
    options,
    gravity: float = 9.80665,
    free: list[str] | None = None,
    fixed: dict[str, float] | None = None,
    train_until: float | None = None,
    max_iters: int = _REAL_ITERS,
    compare: bool = True,
    camera_m=None,
):
    """Identify the real spring of ``options`` (known coil, bob; module docstring) of a clip.

    Parameters
    ----------
    t, x, y, z
        As :func:`~swingspring_mj.fit._fit.fit_clip` (s, m).
    mass : float
        Bob mass, kg (known: the coil's mass is in ``options``).
    options : SpringOptions
        The spring's coil and bob (its losses, air and damping, must be left at zero: the fit
        identifies them).
    gravity : float
        Gravity, m/s^2.
    free, fixed
        As :func:`~swingspring_mj.fit._fit.fit_clip`, with ``stiffness`` and ``length`` in
        place of the two frequencies.
    train_until : float, optional
        Fit only the samples up to this time, s, and predict the held-back cycles with the
        identified real spring (as :func:`~swingspring_mj.fit._fit.fit_clip`).
    max_iters : int
        Levenberg-Marquardt iterations of the real-spring solve.
    camera_m : sequence of 3 floats, optional
        The camera's centre in the clip's frame, m (as :func:`~swingspring_mj.fit._fit.fit_clip`).
    compare : bool
        Run the model and the theory for the precession comparison.

    Returns
    -------
    FitResult
        With ``model = "real_spring"`` and the real keys (``stiffness_n_per_m_ci95``,
        ``length_m_ci95``, ``rest_length_m[_ci95]``, ``spring_options``) in its JSON.
    """
    from swingspring_mj.fit._fit import _NOISE_MARGIN, fit_clip
    from swingspring_mj.fit._shooting import Shooting, aligned_step, join_weights
    from swingspring_mj.fit._solve import solve

    if options.is_point_mass:
        raise InputError("the real-spring fit needs a real spring; give spring options")
    if options.damping_ns_per_m or options.has_air:
        raise InputError(
            "the fit identifies the losses: leave --damping and the air out (hold a loss "
            "with --fixed spring_damping=VALUE or --fixed linear_drag=VALUE)",
            parameter="damping_ns_per_m",
        )
    check_names(free, fixed)
    own_free, own_fixed, point_free, point_fixed = _real_names(free, fixed)
    point = fit_clip(
        t,
        x,
        y,
        z,
        mass=mass,
        gravity=gravity,
        free=point_free,
        fixed=point_fixed,
        train_until=train_until,
        compare=False,
        camera_m=camera_m,
    )
    psol, pshoot = point.extra["solution"], point.extra["shooting"]
    # the whole clip and the part fitted (the same without train_until)
    full, clip = point.extra["clip"], point.extra["train_clip"]
    spring = RealSpring(point.mass_kg, point.gravity_m_s2, options)
    k0, l0 = spring.invert(psol.shared[0], psol.shared[1])
    shared0 = np.array([k0, l0, *psol.shared[2:]])
    for name, value in own_fixed.items():
        shared0[REAL_SHARED.index(name)] = value
    free_idx = (
        list(psol.free_shared)
        if own_free is None
        else sorted(set(p for p in psol.free_shared if p >= 2) | set(own_free))
    )
    free_idx = [p for p in free_idx if REAL_SHARED[p] not in own_fixed]
    from swingspring_mj.fit._fit import _bounds

    scale_m = float(clip.measured.settings.get("swing_amplitude_m", 0.03))
    bounds = _bounds(psol.shared, scale_m, mass)
    bounds[0] = (0.8 * k0, 1.25 * k0)
    bounds[1] = (0.8 * l0, 1.25 * l0)
    dt = spring.time_step(shared0)
    joins = None
    if pshoot.joins is not None:
        # joined as the point fit's windows: on the bob's state (the coil starts every window
        # straight, its own modes are not carried over; they swing the bob below the noise)
        dt = aligned_step(pshoot.windows.length, dt)
        # the model's own discontinuity: the coil restarted straight at every window
        try:
            jump = spring.restart_jump(shared0, psol.states[0], pshoot.windows.length, dt)
        except RunFailed:
            raise _cannot_start(point, shared0) from None
        joins = join_weights(spring.frequencies(k0, l0)[1], float(clip.measured.noise_m), jump)
    shoot = Shooting(
        clip.t,
        clip.obs,
        pshoot.windows,
        spring.m,
        spring.g,
        dt,
        spring=spring,
        joins=joins,
        camera=pshoot.camera,
    )
    cost = _cost_s(shoot, shared0, psol.states, len(free_idx), max_iters)
    if cost > _MAX_COST_S:
        raise InputError(
            f"the real-spring fit of this clip would take about {cost / 3600:.1f} h of CPU "
            f"({opts_text(spring)}: RK4 at {1e3 * dt:.3g} ms, {shoot.nstep} steps per window); "
            "give fewer segments (--segments 2 to 4 describe a coil of up to a few tenths of "
            "the bob's mass), or fit a shorter clip",
            parameter="segments",
        )
    try:
        sol = solve(
            shoot,
            shared0,
            psol.states,
            free_idx,
            list(range(6)),
            bounds,
            scale_m,
            noise_m=float(clip.measured.noise_m),
            max_iters=max_iters,
            names=REAL_SHARED,
        )
    except RunFailed:  # its start cannot run (a trial that cannot is a rejected step)
        raise _cannot_start(point, shared0) from None
    return _real_result(
        point, full, clip, sol, shoot, spring, bounds, _NOISE_MARGIN, compare, train_until
    )


def _cannot_start(point, shared0: NDArray) -> SwingSpringError:
    """The refusal of a real spring MuJoCo cannot run at the point pre-fit's values: what the
    pre-fit found (a negative spring damping feeds the coil's own modes, which no drag on the
    bob damps) and, where a held loss contradicts the clip, that loss and the fix."""
    b = float(shared0[2])
    why = (
        f"its spring damping {b:.3g} N s/m is negative and feeds the coil's own modes"
        if b < 0
        else f"spring damping {b:.3g} N s/m, linear drag {float(shared0[3]):.3g} N s/m"
    )
    text = (
        "the real-spring fit cannot start: MuJoCo's run of the real spring at the point "
        f"pre-fit's values goes unstable ({why}; the pre-fit's residual "
        f"{1e3 * point.residual_rms_m:.3g} mm against the clip's noise "
        f"{1e3 * point.noise_m:.3g} mm)"
    )
    held = [w for w in point.warnings if w.startswith("the held ")]
    if held:
        cause = held[0].split(": the held value")[0]
        return InputError(
            f"{text}: {cause}; hold a smaller value or leave it free", parameter="fixed"
        )
    return RunFailed(f"{text}; fit the point mass first (without the spring options)")


_MAX_COST_S = 3600.0  # CPU, s: a longer fit is refused with its estimate and the remedy


def opts_text(spring: RealSpring) -> str:
    return spring.options.describe()


def _cost_s(shoot, shared: NDArray, states: NDArray, n_free: int, max_iters: int) -> float:
    """Estimated CPU of the real solve, s: a timed rollout of one window for 1 % of its steps
    scaled to the Jacobian's rollouts (free shared plus 6 state columns plus the residual,
    every window) times the iterations (a third of ``max_iters``: the point fit's start is
    close)."""
    import time

    from mujoco import rollout

    model = shoot.model(shared)
    init = shoot.spring.initial(model, states[:1])
    nstep = max(20, shoot.nstep // 100)
    start = time.process_time()
    rollout.rollout([model], shoot._data(model), init, nstep=nstep, persistent_pool=False)
    per_step = (time.process_time() - start) / nstep
    shoot._datas = None  # the Shooting's own data is made for its models
    per_rollout = per_step * shoot.nstep * shoot.windows.count
    return per_rollout * (n_free + 7) * max(3, max_iters // 3)


def _real_result(
    point, full, clip, sol, shoot, spring: RealSpring, bounds, margin, compare, train_until
):
    """The :class:`~swingspring_mj.fit._fit.FitResult` of the real solve ``sol``: ``clip``
    the part fitted, ``full`` the whole clip (its measured precession and, with
    ``train_until``, its held-back cycles; the same clip without)."""
    from swingspring_mj.core.real_spring.geometry import rest_length
    from swingspring_mj.fit._fit import (
        FitResult,
        _delta_var,
        _fit_quality,
        _run_fields,
        _t_quantile,
    )

    sh = sol.shared
    free = sol.free_shared
    pos_of = {p: i for i, p in enumerate(free)}
    undetermined = []
    for p in free:
        half = sol.ci_shared[p]
        lo, hi = bounds[p]
        if not math.isfinite(half) or half > 0.5 * (hi - lo):
            undetermined.append(REAL_SHARED[p])
    tq = _t_quantile(sol)
    k, l = float(sh[0]), float(sh[1])
    f_r, f_z = spring.frequencies(k, l)
    jac = spring.frequency_jacobian(k, l)
    tuning = f_z / (2 * f_r)

    def ci_of(value: float, grad: dict[int, float]) -> list[float] | None:
        if not any(p in pos_of for p in grad):
            return None
        var = _delta_var(sol, pos_of, grad)
        if var is None:
            return [-math.inf, math.inf]
        half = tq * math.sqrt(var)
        return [value - half, value + half]

    def ci(p: int) -> list[float] | None:
        return ci_of(float(sh[p]), {p: 1.0})

    def value(p: int) -> float | None:
        if p == 4 and p not in pos_of and sh[p] == 0.0:
            return None
        return None if REAL_SHARED[p] in undetermined else float(sh[p])

    grad_fr = {0: jac[0, 0], 1: jac[0, 1]}
    grad_fz = {0: jac[1, 0], 1: jac[1, 1]}
    grad_t = {c: jac[1, c] / (2 * f_r) - f_z * jac[0, c] / (2 * f_r**2) for c in (0, 1)}
    params = spring.params(sh)
    opts = spring.options
    l0 = rest_length(params, opts)
    grad_l0 = {0: (params.m + 0.5 * opts.spring_mass_kg) * params.g / k**2, 1: 1.0}
    # decay times of the linearisation: rates linear in the spring damping and the linear drag
    rates = np.array(spring.decay_rates(sh))
    weights = {}
    for p in (2, 3):
        h = 1e-3 * 2.0 * spring.m * 2 * math.pi * f_r
        s2 = sh.copy()
        s2[p] += h
        weights[p] = (np.array(spring.decay_rates(s2)) - rates) / h
    warnings = list(full.measured.warnings)
    taus = []
    for mode in (0, 1):
        rate = float(rates[mode])
        tau = 1.0 / rate if rate > 0 else None
        grad = {p: float(weights[p][mode]) for p in (2, 3)}
        var = _delta_var(sol, pos_of, grad) if any(p in pos_of for p in grad) else None
        if var is None:
            taus.append((tau, None))
            continue
        half = tq * math.sqrt(var)
        hi_r, lo_r = rate + half, rate - half
        if hi_r <= 0:
            taus.append((tau, [None, None]))
        else:
            taus.append((tau, [1.0 / hi_r, 1.0 / lo_r if lo_r > 0 else None]))
    misses = (
        f"the real spring of these options ({opts.describe()}) with these losses misses part "
        "(check the spring mass, the bob's size and mass)"
    )
    rms, noise, reaches = _fit_quality(sol, clip, sh, margin, misses, warnings)
    for name in undetermined:
        half = sol.ci_shared[REAL_SHARED.index(name)]
        warnings.append(
            f"{name} is undetermined by this clip (95 % interval +-{half:.3g}"
            " covers its whole plausible range); fix it with --fixed or record a longer clip"
        )
    meas = full.measured
    dim = clip.obs.shape[1]
    res = FitResult(
        swing_frequency_hz=f_r,
        swing_frequency_hz_ci95=ci_of(f_r, grad_fr),
        bounce_frequency_hz=f_z,
        bounce_frequency_hz_ci95=ci_of(f_z, grad_fz),
        tuning_ratio=tuning,
        tuning_ratio_ci95=ci_of(tuning, grad_t),
        spring_damping_n_s_per_m=value(2),
        spring_damping_n_s_per_m_ci95=ci(2),
        linear_drag_n_s_per_m=value(3),
        linear_drag_n_s_per_m_ci95=ci(3),
        quadratic_drag_kg_per_m=None if 4 not in pos_of else value(4),
        quadratic_drag_kg_per_m_ci95=ci(4),
        offset_m=[float(v) for v in sh[5 : 5 + dim]],
        offset_m_ci95=[ci(p) for p in range(5, 5 + dim)],
        swing_decay_time_s=taus[0][0],
        swing_decay_time_s_ci95=taus[0][1],
        bounce_decay_time_s=taus[1][0],
        bounce_decay_time_s_ci95=taus[1][1],
        length_m=l,
        stiffness_n_per_m=k,
        **_run_fields(spring.m, spring.g, sol, meas, shoot, clip, rms, noise, reaches),
        free=[REAL_SHARED[p] for p in free],
        undetermined=undetermined,
        warnings=warnings,
        train_until_s=train_until,
    )
    res.extra_keys = {
        "model": "real_spring",
        "spring_options": opts.as_dict(),
        "stiffness_n_per_m_ci95": ci(0),
        "length_m_ci95": ci(1),
        "rest_length_m": l0,
        "rest_length_m_ci95": ci_of(l0, grad_l0),
        "time_step_s": shoot.dt,
        "point_mass_fit": {
            "swing_frequency_hz": point.swing_frequency_hz,
            "bounce_frequency_hz": point.bounce_frequency_hz,
            "residual_rms_m": point.residual_rms_m,
        },
    }
    if shoot.camera is not None:
        res.extra_keys["camera_position_m"] = [float(v) for v in shoot.camera]
    res.extra.update(solution=sol, shooting=shoot, clip=full, train_clip=clip, spring=spring)
    if compare:
        from swingspring_mj.fit._fit import _compare

        _compare(
            res,
            full,
            clip,
            sol,
            shoot,
            spring.m,
            spring.g,
            train_until,
            spring=spring,
            names=REAL_SHARED,
            params_of=spring.equivalent_point_mass,
        )
    return res
