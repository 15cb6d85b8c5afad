"""Clips with known ("hidden") parameters for validating ``swingspring fit``.

Two independent sources, degraded like a camera clip by
:func:`swingspring_mj.analysis.make_tracked_sample.degrade` (frames at 30 fps with jitter,
Gaussian noise, dropped frames, an offset origin, x-y only unless asked):

- :func:`model_run`: the project's own point-mass MJCF with losses (the fit's model, built by
  :func:`swingspring_mj.fit._shooting.fit_model`, stepped at the MJCF's own 1.25 ms);
- :func:`exact_run`: the ``exact`` engine's equations (:func:`swingspring_mj.core._exact.exact_rhs`,
  no MuJoCo) with the losses added (spring damping along the rod, linear and quadratic drag on
  the bob, ``-c2 |v| v``), integrated by scipy's DOP853 at rtol 1e-11.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._state import InitialState

__all__ = ["Run", "exact_run", "hidden_truth", "model_run", "real_run"]


@dataclass
class Run:
    """A clean run: ``t`` (n,), ``pos``, ``vel`` (n, 3) in paper coordinates (what ``degrade``
    reads), its ``duration``."""

    t: NDArray[np.float64]
    pos: NDArray[np.float64]
    vel: NDArray[np.float64]

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])


def hidden_truth(
    params: SpringParams, spring_damping: float, linear_drag: float, offset=(0.0832, -0.0417, 0.0)
) -> NDArray[np.float64]:
    """The fit's shared vector (order :data:`swingspring_mj.fit._shooting.SHARED`) of a spring."""
    return np.array(
        [
            params.omega_R / (2 * math.pi),
            params.omega_Z / (2 * math.pi),
            spring_damping,
            linear_drag,
            0.0,
            *offset,
        ]
    )


def model_run(
    params: SpringParams,
    state: InitialState,
    duration: float,
    *,
    spring_damping: float = 0.0,
    linear_drag: float = 0.0,
    sample_dt: float = 0.0025,
) -> Run:
    """The project's point-mass MJCF with losses, stepped at its own 1.25 ms (RK4), sampled
    every ``sample_dt`` (velocities by central differences, 3e-5 relative at 2.5 ms)."""
    from swingspring_mj.fit._shooting import Shooting, Windows

    truth = hidden_truth(params, spring_damping, linear_drag, offset=(0.0, 0.0, 0.0))
    t = np.arange(0.0, duration + 0.5 * sample_dt, sample_dt)
    win = Windows(starts=np.array([0.0]), length=float(t[-1]), index=[np.arange(t.size)])
    shoot = Shooting(t, np.zeros((t.size, 3)), win, params.m, params.g, 0.00125)
    st = np.array([[*state.pos, *state.vel]])
    # the MJCF's own step: RK4 dispersion ~1e-10 there, no compensation
    from swingspring_mj.fit._shooting import fit_model

    model = fit_model(params.m, params.g, truth, timestep=0.00125, compensate=False)
    pos = shoot.predict([model], [truth], [st])[0][0]
    # velocities by the same interpolation's derivative are not kept: difference the positions
    vel = np.gradient(pos, t, axis=0, edge_order=2)
    return Run(t=t, pos=pos, vel=vel)


def exact_run(
    params: SpringParams,
    state: InitialState,
    duration: float,
    *,
    spring_damping: float = 0.0,
    linear_drag: float = 0.0,
    quadratic_drag: float = 0.0,
    sample_dt: float = 0.01,
) -> Run:
    """The exact engine's equations plus losses (forces per unit mass ``/ m``), DOP853."""
    from scipy.integrate import solve_ivp

    from swingspring_mj.core._exact import exact_rhs

    rhs0 = exact_rhs(params)
    m, l = params.m, params.l

    def rhs(t, s):
        out = rhs0(t, s)
        d = np.array([s[0], s[1], s[2] - l])
        u = d / np.linalg.norm(d)
        v = s[3:]
        force = -spring_damping * np.dot(v, u) * u - linear_drag * v
        force -= quadratic_drag * np.linalg.norm(v) * v
        out[3:] += force / m
        return out

    t = np.arange(0.0, duration + 0.5 * sample_dt, sample_dt)
    sol = solve_ivp(
        rhs,
        (0.0, float(t[-1])),
        np.array([*state.pos, *state.vel]),
        method="DOP853",
        t_eval=t,
        rtol=1e-11,
        atol=1e-13,
    )
    y = sol.y.T
    return Run(t=sol.t, pos=y[:, :3], vel=y[:, 3:])


def real_run(
    params: SpringParams,
    options,
    state: InitialState,
    duration: float,
    *,
    spring_damping: float = 0.0,
    linear_drag: float = 0.0,
    sample_dt: float = 0.0025,
    timestep: float = 0.00125,
) -> Run:
    """The project's real-spring MJCF (``options``: coil, bob) with the fit's losses (spring
    damping along the coil, linear drag on the bob: :class:`swingspring_mj.fit._real.
    RealSpring`), the coil straight at the start, RK4 at ``timestep`` (the point mass's own
    1.25 ms: the fit steps 5-7 times coarser), sampled every ``sample_dt``."""
    from swingspring_mj.fit._real import RealSpring
    from swingspring_mj.fit._shooting import Shooting, Windows

    spring = RealSpring(params.m, params.g, options)
    shared = np.array([params.k, params.l, spring_damping, linear_drag, 0.0, 0.0, 0.0, 0.0])
    t = np.arange(0.0, duration + 0.5 * sample_dt, sample_dt)
    win = Windows(starts=np.array([0.0]), length=float(t[-1]), index=[np.arange(t.size)])
    shoot = Shooting(t, np.zeros((t.size, 3)), win, params.m, params.g, timestep, spring=spring)
    st = np.array([[*state.pos, *state.vel]])
    pos = shoot.predict([shoot.model(shared)], [shared], [st])[0][0]
    vel = np.gradient(pos, t, axis=0, edge_order=2)
    return Run(t=t, pos=pos, vel=vel)
