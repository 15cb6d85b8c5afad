"""Multiple shooting of the point-mass MJCF over windows of a clip, with shared parameters.

The clip is cut into ``W`` windows of equal length; each window starts from its own state
(position and velocity of the bob from the equilibrium point, paper coordinates) and all of
them share the spring's parameters (swing and bounce frequencies, losses) and the origin offset
of the clip. One ``mujoco.rollout`` call steps every window at once; the bob is read at the
clip's own sample times by cubic Hermite interpolation of the sensed positions and velocities
(error ~ ``A (omega dt)^4 / 384``, below 1e-9 m here), so uneven frame times and dropped frames
need no resampling of the data.

The Jacobian is finite differences with *colouring*: a window's state moves only that window's
residuals, so the same state component of every window is perturbed in one batch, and a
Jacobian costs ``n_shared_dynamic + 6`` rollouts of the clip, not ``n_shared + 6 W``; the origin
offsets enter linearly (their columns are exact).

**A camera's projection** (``camera``, x-y clips): a tracked clip's positions are where the
ray from the camera's centre through the bob meets the bob's rest plane, not the bob's
horizontal position: a bob ``z`` above that plane is seen ``(p - C) C_z / (C_z - z)`` from the
camera's foot ``C`` (a floor camera ``D`` below magnifies the swing by ``D / (D + z)``, an
oblique one adds ``z cot(elevation)`` along its line of sight). With the camera's centre ``C``
given in the clip's frame the prediction is that projection of the model's bob, and the
offsets' columns are differenced as the other shared parameters' (they are scaled by it).

**Joins** (continuity, the standard multiple-shooting formulation): with ``joins`` given, the
residual also holds, for every pair of consecutive windows, the end state of window ``j``'s
rollout minus window ``j + 1``'s start state (6 numbers, paper coordinates), times a weight
per component (:func:`join_weights`). The window length is then a whole number of steps
(:func:`aligned_step`), so the end state is a step of the rollout itself, not an
interpolation; the joins cost no rollout of their own (the end states come with the windows'
rollouts, and a window's join moves with its own state and the next window's start, whose
column is exact: ``-weight``), so the colouring stays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import RunFailed
from swingspring_mj.core._model import build_spec
from swingspring_mj.core._mujoco_gl import import_mujoco
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._state import paper_to_qpos_qvel
from swingspring_mj.fit._names import SHARED

mujoco = import_mujoco()

__all__ = [
    "DYNAMIC",
    "JOIN_SIGMA_OVER_NOISE",
    "OFFSETS",
    "SHARED",
    "Shooting",
    "Windows",
    "aligned_step",
    "fit_model",
    "join_weights",
    "spring_params",
    "unstable_rows",
]

# the shared parameters, in the order of the shared vector; DYNAMIC need rollouts to
# differentiate, OFFSETS enter the prediction linearly
DYNAMIC = SHARED[:5]
OFFSETS = SHARED[5:]
# RK4 step of the fit: omega_Z dt = 0.2. RK4 runs a harmonic oscillator at omega (1 - (omega
# dt)^4 / 120) (1.3e-5 slow here) and damps it by (omega dt)^6 / 144 per step (a decay time of
# ~5e4 s at 1.6 Hz, 1 % of a 500 s one); :func:`fit_model` sets the stepped model that much
# stiffer and less damped (:func:`rk4_dispersion`), which leaves the next order (~1e-7); the
# saved model (the MJCF's own 1.25 ms step) carries the identified values themselves.
OMEGA_DT = 0.2


def rk4_dispersion(theta: float) -> tuple[float, float]:
    """RK4 on ``u' = i omega u`` with ``theta = omega dt``: (relative frequency error, decay
    per step), from its amplification factor ``1 + i theta - theta^2/2 - i theta^3/6 +
    theta^4/24``."""
    re = 1.0 - theta**2 / 2.0 + theta**4 / 24.0
    im = theta - theta**3 / 6.0
    return math.atan2(im, re) / theta - 1.0, -0.5 * math.log(re * re + im * im)


def _compensated(f: float, dt: float) -> float:
    """The frequency, Hz, whose RK4 steps of ``dt`` oscillate at ``f``."""
    w = 2.0 * math.pi * f
    w_m = w
    for _ in range(3):
        w_m = w / (1.0 + rk4_dispersion(w_m * dt)[0])
    return w_m / (2.0 * math.pi)


STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS

#: The join's standard deviation, as a fraction of the clip's noise per coordinate (position;
#: velocity: that times omega_Z). The model is deterministic: its trajectory does not jump at a
#: window boundary (the stepped model's own joins are exact to rounding, ~1e-15 m, the grid
#: being aligned), so the physical value is zero - a hard equality. A penalty of 1e-3 of the
#: noise is that equality in effect: a window's own ~750 frames fix its state to about
#: ``noise sqrt(4 / 750) ~ 0.07 noise``, so a join weighs ~5e3 times more than the window's
#: data (the joins' remaining defects are ~1e-4 of the states' errors, and the intervals move
#: by less than 1e-6 relative), while the Jacobian's columns stay within a factor 1e3 of the
#: data's (``calculate_intervals``' eigenvalue floor is 1e-15 of the largest).
JOIN_SIGMA_OVER_NOISE = 1e-3


def unstable_rows(
    state: NDArray[np.float64], sens: NDArray[np.float64], init: NDArray[np.float64], span: float
) -> NDArray[np.bool_]:
    """Which rollouts (rows of ``mujoco.rollout``'s ``state`` (R, nstep, nstate) and ``sens``
    (R, nstep, nsensor); ``init`` (R, nstate) their full-physics starts) went unstable.

    MuJoCo answers a diverging state (a bad qacc, a huge qpos or qvel: its ``data.warning``
    counters) by resetting the data - time back to 0, the bob at rest - and stepping on, so
    an unstable trial is finite but wrong. The reset shows in the state's time (its first
    entry): a stable rollout ends ``span`` s (nstep steps) after its start."""
    end_time = state[:, -1, 0] - init[:, 0]
    reset = np.abs(end_time - span) > 1e-6 * max(span, 1.0)
    finite = np.all(np.isfinite(sens.reshape(sens.shape[0], -1)), axis=1)
    return reset | ~finite


def aligned_step(length: float, timestep: float) -> float:
    """The largest step, s, not above ``timestep`` that divides the window ``length`` (s) into a
    whole number of steps (so the end of one window's rollout is a step, at the next window's
    start)."""
    return length / math.ceil(length / timestep - 1e-9)


def join_weights(
    f_bounce: float, noise_m: float, extra: tuple[float, float] = (0.0, 0.0)
) -> NDArray[np.float64]:
    """The joins' weights (6,): residual metres per metre (position) and per m/s (velocity).

    The join's sigma is :data:`JOIN_SIGMA_OVER_NOISE` of the noise ``noise_m`` (m) in position
    and ``omega_Z = 2 pi f_bounce`` (Hz) times that in velocity, combined in quadrature with
    ``extra`` (m, m/s): a discontinuity of the model itself (the real spring's coil restarted
    straight at every window, :meth:`~swingspring_mj.fit._real.RealSpring.restart_jump`). The
    data's residual is in metres with the noise as its sigma, so a weight is noise / sigma: a
    defect of one sigma counts as one coordinate of one frame at the noise.
    """
    w_z = 2.0 * math.pi * f_bounce
    s_pos = math.hypot(JOIN_SIGMA_OVER_NOISE * noise_m, extra[0])
    s_vel = math.hypot(JOIN_SIGMA_OVER_NOISE * noise_m * w_z, extra[1])
    return noise_m / np.array([s_pos, s_pos, s_pos, s_vel, s_vel, s_vel])


def spring_params(m: float, g: float, f_swing: float, f_bounce: float) -> SpringParams:
    """The point mass ``m`` (kg) under gravity ``g`` (m/s^2) with the small-oscillation
    frequencies ``f_swing``, ``f_bounce`` (Hz): ``l = g / omega_R^2``, ``k = m omega_Z^2``."""
    w_r, w_z = 2.0 * math.pi * f_swing, 2.0 * math.pi * f_bounce
    return SpringParams(m=m, l=g / w_r**2, g=g, k=m * w_z**2)


def fit_model(
    m: float,
    g: float,
    shared: NDArray[np.float64],
    *,
    timestep: float | None = None,
    compensate: bool = True,
) -> mujoco.MjModel:
    """The project's point-mass MJCF (:func:`~swingspring_mj.core._model.build_spec`) with the
    shared parameters ``shared`` (order :data:`SHARED`) and its losses.

    Spring damping is the slide joint's damping (a force along the spring, N s/m). The drags
    act on the bob through MuJoCo's inertia-box fluid model: the bob's box (from its tiny
    inertia ``I``, side ``d = sqrt(6 I / m)``) feels ``-3 pi mu d v`` (viscosity ``mu``: a
    linear drag ``c = 3 pi mu d``, isotropic) and ``-rho d^2 |v_i| v_i / 2`` per axis of the
    bob's frame (density ``rho``: a quadratic drag ``c2 = rho d^2 / 2``).

    With ``timestep`` and ``compensate`` the frequencies are raised by RK4's dispersion
    ``(omega dt)^4 / 120`` so that the stepped model oscillates at ``shared``'s frequencies.
    """
    f_r, f_z = float(shared[0]), float(shared[1])
    b = float(shared[2])
    if timestep is not None and compensate:
        f_r, f_z = _compensated(f_r, timestep), _compensated(f_z, timestep)
        # the bounce's numerical decay rate, taken off the spring's damping (rate b / 2m)
        b -= 2.0 * m * rk4_dispersion(2 * math.pi * f_z * timestep)[1] / timestep
    model = fit_spec(m, g, np.array([f_r, f_z, b, *shared[3:]])).compile()
    if timestep is not None:
        model.opt.timestep = timestep
    return model


def fit_spec(m: float, g: float, shared: NDArray[np.float64]) -> mujoco.MjSpec:
    """The ``MjSpec`` of :func:`fit_model` as it stands (no step compensation), for
    ``--save-model``."""
    b = float(shared[2])
    params = spring_params(m, g, shared[0], shared[1])
    spec = build_spec(params)
    spring = spec.joint("spring")
    damping = np.zeros_like(np.asarray(spring.damping, dtype=float))
    damping.flat[0] = b
    spring.damping = damping if damping.ndim else b
    d = _box_side(params)
    spec.option.viscosity = float(shared[3]) / (3.0 * math.pi * d)
    spec.option.density = 2.0 * float(shared[4]) / d**2
    return spec


def _box_side(params: SpringParams) -> float:
    from swingspring_mj.core._model import bob_inertia

    return math.sqrt(6.0 * bob_inertia(params) / params.m)


def _model_params(model: mujoco.MjModel, m: float, g: float) -> SpringParams:
    """The point mass of a compiled fit model (its length and stiffness as stepped)."""
    l = float(-model.body_ipos[1][2])
    k = float(np.ravel(model.jnt_stiffness[1])[0])
    return SpringParams(m=m, l=l, g=g, k=k)


@dataclass(frozen=True)
class Windows:
    """The windows of a clip: ``starts`` (W,) s, ``length`` s; ``index[k]`` the samples of
    window ``k``."""

    starts: NDArray[np.float64]
    length: float
    index: list[NDArray[np.intp]]

    @classmethod
    def split(cls, t: NDArray[np.float64], count: int) -> Windows:
        t0, t1 = float(t[0]), float(t[-1])
        length = (t1 - t0) / count
        starts = t0 + length * np.arange(count)
        edges = np.searchsorted(t, starts[1:], side="left")
        index = [np.asarray(ix) for ix in np.split(np.arange(t.size), edges)]
        return cls(starts=starts, length=length, index=index)

    @property
    def count(self) -> int:
        return int(self.starts.size)


class Shooting:
    """Residuals and their colored finite-difference Jacobian for one clip and window set.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times, s.
    obs : ndarray, shape (n, d)
        Observed positions, m (``d = 2``: x, y; ``d = 3``: x, y, z).
    windows : Windows
    m, g : float
        Bob mass, kg, and gravity, m/s^2 (known).
    timestep : float
        RK4 step, s.
    spring : optional
        Another spring than the point mass (:class:`~swingspring_mj.fit._real.RealSpring`):
        its ``model(shared, timestep)`` builds the stepped model of a shared vector,
        ``initial(model, states)`` its full-physics start of each (W, 6) bob state and
        ``rest_height(model)`` the height of the bob's sensor at rest, m (the origin of the
        paper coordinates).
    joins : ndarray, shape (6,), optional
        Join the windows (module docstring): the weight of each state component's defect,
        residual m per m (position) and per m/s (velocity) (:func:`join_weights`). The
        window length must be a whole number of ``timestep`` (:func:`aligned_step`).
    camera : ndarray, shape (3,), optional
        The camera's centre in the clip's frame, m (its rest plane is ``z = 0``; ``C_z < 0``
        below it): the prediction is the bob's projection from it onto that plane (module
        docstring; x-y clips only).
    """

    def __init__(
        self,
        t: NDArray[np.float64],
        obs: NDArray[np.float64],
        windows: Windows,
        m: float,
        g: float,
        timestep: float,
        spring=None,
        joins: NDArray[np.float64] | None = None,
        camera: NDArray[np.float64] | None = None,
    ) -> None:
        self.t, self.obs, self.windows = t, obs, windows
        self.camera = None if camera is None else np.asarray(camera, float).reshape(3)
        if self.camera is not None and obs.shape[1] != 2:
            raise ValueError("a camera's projection is of x-y clips only")
        self.m, self.g, self.dt = m, g, timestep
        self.spring = spring
        self.dim = obs.shape[1]
        self.nstep = math.ceil(windows.length / timestep) + 2
        # the step of a window's rollout at the next window's start
        self.join_step = round(windows.length / timestep)
        self.joins = None if joins is None or windows.count < 2 else np.asarray(joins, float)
        if self.joins is not None and abs(self.join_step * timestep - windows.length) > (
            1e-9 * windows.length
        ):
            raise ValueError(
                f"joined windows of {windows.length:g} s need a step that divides them, got "
                f"{timestep:g} s; take aligned_step(length, timestep)"
            )
        # Hermite basis of every sample in its window (the step grid is fixed)
        self._rows: list[NDArray[np.intp]] = []
        self._basis: list[NDArray[np.float64]] = []
        for k, ix in enumerate(windows.index):
            u = (t[ix] - windows.starts[k]) / timestep
            i = np.clip(np.floor(u).astype(np.intp), 0, self.nstep - 2)
            s = u - i
            h00 = 2 * s**3 - 3 * s**2 + 1
            h10 = (s**3 - 2 * s**2 + s) * timestep
            h01 = -2 * s**3 + 3 * s**2
            h11 = (s**3 - s**2) * timestep
            self._rows.append(i)
            self._basis.append(np.stack([h00, h10, h01, h11]))
        self.n_data = sum(ix.size for ix in windows.index) * self.dim
        self.n_joins = 0 if self.joins is None else 6 * (windows.count - 1)
        self.n_res = self.n_data + self.n_joins
        self._datas = None

    # ------------------------------------------------------------------ rollouts
    def model(self, shared: NDArray) -> mujoco.MjModel:
        """The stepped model of the shared vector ``shared``."""
        if self.spring is not None:
            return self.spring.model(shared, self.dt)
        return fit_model(self.m, self.g, shared, timestep=self.dt)

    def _data(self, model: mujoco.MjModel) -> list:
        if self._datas is None:
            self._datas = [mujoco.MjData(model)]
        return self._datas

    def _initial(self, model: mujoco.MjModel, params: SpringParams, states: NDArray) -> NDArray:
        qpos, qvel = paper_to_qpos_qvel(states[:, :3], states[:, 3:], params)
        init = np.zeros((states.shape[0], mujoco.mj_stateSize(model, STATE_SPEC)))
        # full-physics state: time, qpos, qvel, act, ... (the point mass has no act)
        init[:, 1 : 1 + model.nq] = qpos
        init[:, 1 + model.nq : 1 + model.nq + model.nv] = qvel
        return init

    def predict(
        self, models: list[mujoco.MjModel], shared: list[NDArray], states: list[NDArray]
    ) -> list[list[NDArray]]:
        """Bob positions at the samples (paper coordinates plus offset), for each pair of a
        model and a (W, 6) state array: ``out[j][k]`` is (n_k, d) for window ``k``."""
        return self._rollout(models, shared, states)[0]

    def _rollout(
        self,
        models: list[mujoco.MjModel],
        shared: list[NDArray],
        states: list[NDArray],
        strict: bool = True,
    ) -> tuple[list[list[NDArray]], list[NDArray]]:
        """:meth:`predict`'s positions and, per pair, the (W, 6) paper-coordinate state of each
        window's rollout at ``join_step`` (the next window's start).

        A window whose rollout goes unstable (:func:`unstable_rows`) raises RunFailed, or with
        ``strict=False`` gives NaN positions and end state: the residual of an optimiser's trial
        step, which it rejects as a bad step."""
        from mujoco import rollout

        inits, model_list, lengths = [], [], []
        for model, st in zip(models, states, strict=True):
            if self.spring is not None:
                lengths.append(self.spring.rest_height(model))
                inits.append(self.spring.initial(model, st))
            else:
                params = _model_params(model, self.m, self.g)
                lengths.append(params.l)
                inits.append(self._initial(model, params, st))
            model_list.extend([model] * st.shape[0])
        init = np.concatenate(inits)
        state, sens = rollout.rollout(
            model_list, self._data(models[0]), init, nstep=self.nstep, persistent_pool=False
        )
        bad = unstable_rows(state, sens, init, self.nstep * self.dt)
        if np.any(bad):
            if strict:
                raise RunFailed(
                    "the fit's MuJoCo rollout went unstable (a MuJoCo warning reset the "
                    "simulation, or a non-finite state): the model at these parameters cannot "
                    "run; check the held values (--fixed), the spring options and the units",
                    parameter="fixed",
                )
            # a trial the optimiser must reject (mujoco.minimize retries a non-finite
            # objective with more regularisation), not a state to fit
            sens = sens.copy()
            sens[bad] = np.nan
        out, ends = [], []
        W = self.windows.count
        n = min(self.join_step, self.nstep - 1)
        for j, sh in enumerate(shared):
            block = sens[j * W : (j + 1) * W]
            pos = block[..., 0:3] - np.array([0.0, 0.0, lengths[j]])
            vel = block[..., 3:6]
            # sensor row i is the state at step i (sensors are computed before the step)
            ends.append(np.concatenate([pos[:, n], vel[:, n]], axis=1))
            per = []
            for k in range(W):
                i, b = self._rows[k], self._basis[k]
                p = b[0, :, None] * pos[k, i] + b[1, :, None] * vel[k, i]
                p += b[2, :, None] * pos[k, i + 1] + b[3, :, None] * vel[k, i + 1]
                if self.camera is None:
                    per.append(p[:, : self.dim] + sh[5 : 5 + self.dim])
                    continue
                # the ray from the camera's centre through the bob, met with the rest plane
                # (the clip's z = 0)
                c = self.camera
                scale = c[2] / (c[2] - p[:, 2])
                per.append(c[None, :2] + (p[:, :2] + sh[5:7] - c[None, :2]) * scale[:, None])
            out.append(per)
        return out, ends

    def residual(self, shared: NDArray, states: NDArray) -> NDArray[np.float64]:
        """Model minus data, m, flat (window by window, sample by sample, coordinate); then,
        with joins, the weighted join defects (pair by pair, state component)."""
        model = self.model(shared)
        pred, ends = self._rollout([model], [shared], [states], strict=False)
        return self._flat(pred[0], ends[0], states)

    def _flat(
        self, pred: list[NDArray], ends: NDArray | None = None, states: NDArray | None = None
    ) -> NDArray[np.float64]:
        data = [(p - self.obs[ix]).ravel() for p, ix in zip(pred, self.windows.index, strict=True)]
        if self.joins is not None and ends is not None:
            data.append(self._defects(ends, states).ravel())
        return np.concatenate(data)

    def _defects(self, ends: NDArray, states: NDArray) -> NDArray[np.float64]:
        """(W - 1, 6) weighted join defects: window j's end minus window j + 1's start."""
        return (ends[:-1] - states[1:]) * self.joins

    def join_defects(self, shared: NDArray, states: NDArray) -> NDArray[np.float64]:
        """(W - 1, 6) join defects, unweighted (m and m/s): window j's rollout at window
        j + 1's start minus that window's state (whether or not the residual holds them)."""
        model = self.model(shared)
        ends = self._rollout([model], [shared], [states])[1][0]
        return ends[:-1] - states[1:]

    def jacobian(
        self,
        shared: NDArray,
        states: NDArray,
        free_shared: list[int],
        free_state: list[int],
        r0: NDArray,
        steps_shared: NDArray,
        steps_state: NDArray,
        _retry: bool = True,
    ) -> NDArray[np.float64]:
        """Forward-difference Jacobian, (n_res, len(free_shared) + W len(free_state)): the
        free shared parameters' columns first, then window by window the free state
        components. ``steps_*`` are the difference steps of each free entry.

        A column whose perturbed rollout goes unstable (a trial at the edge of stability) is
        taken by a backward difference instead; one unstable both ways is zero (no slope the
        model can run)."""
        W = self.windows.count
        n_sh = len(free_shared)
        n_st = len(free_state)
        J = np.zeros((self.n_res, n_sh + W * n_st))
        models, sh_list, st_list, cols = [], [], [], []
        base = self.model(shared)
        for c, p in enumerate(free_shared):
            name = SHARED[p]
            if name in OFFSETS and self.camera is None:
                axis = OFFSETS.index(name)
                col = np.zeros((self.n_data // self.dim, self.dim))
                col[:, axis] = 1.0
                J[: self.n_data, c] = col.ravel()  # the joins do not see the offsets
                continue
            sh = shared.copy()
            sh[p] += steps_shared[c]
            models.append(self.model(sh))
            sh_list.append(sh)
            st_list.append(states)
            cols.append(("shared", c, steps_shared[c]))
        for c, q in enumerate(free_state):
            st = states.copy()
            st[:, q] += steps_state[c]
            models.append(base)
            sh_list.append(shared)
            st_list.append(st)
            cols.append(("state", c, steps_state[c]))
        if models:
            preds, ends = self._rollout(models, sh_list, st_list, strict=False)
            # window k's residual rows
            bounds = np.cumsum([0] + [ix.size * self.dim for ix in self.windows.index])
            r0_data = r0[: self.n_data]
            for (kind, c, h), pred, end, st in zip(cols, preds, ends, st_list, strict=True):
                if kind == "shared":
                    J[:, c] = (self._flat(pred, end, st) - r0) / h
                    continue
                diff = (self._flat(pred) - r0_data) / h
                for k in range(W):
                    rows = slice(bounds[k], bounds[k + 1])
                    J[rows, n_sh + k * n_st + c] = diff[rows]
                if self.joins is None:
                    continue
                # join j moves with window j's state through its end (this batch perturbs
                # every window's component at once, and each end sees only its own window's:
                # the defects against the unperturbed starts) and with window j + 1's start,
                # exactly: -weight
                q = free_state[c]
                dend = (self._defects(end, states) - r0[self.n_data :].reshape(-1, 6)) / h
                for j in range(W - 1):
                    rows = slice(self.n_data + 6 * j, self.n_data + 6 * (j + 1))
                    J[rows, n_sh + j * n_st + c] = dend[j]
                    J[self.n_data + 6 * j + q, n_sh + (j + 1) * n_st + c] = -self.joins[q]
        bad = ~np.all(np.isfinite(J), axis=0)
        if np.any(bad) and _retry:
            back = self.jacobian(
                shared, states, free_shared, free_state, r0, -steps_shared, -steps_state, False
            )
            J[:, bad] = back[:, bad]
            J[~np.isfinite(J)] = 0.0
        return J
