"""Initial states in paper coordinates and their conversion to MuJoCo's generalised coordinates.

Paper coordinates: ``x, y`` horizontal, ``z`` upward, all measured from the equilibrium point,
which hangs a distance ``l`` below the pivot. The pivot is therefore at ``(0, 0, l)``.

MuJoCo coordinates (``models/swinging_spring.xml``): a ball joint at the pivot followed by a
slide joint along the rotated body axis ``-z``. ``qpos = (qw, qx, qy, qz, s)`` where the
quaternion turns the downward vertical into the rod direction and ``s = r - l`` is the stretch of
the rod beyond its equilibrium length. ``qvel = (wx, wy, wz, sdot)`` with the ball's angular
velocity in the body (local) frame, as MuJoCo defines it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swingspring_mj.core._envelopes import envelopes_from_state
from swingspring_mj.core._errors import InputError, RunFailed
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._physics import full_energy
from swingspring_mj.core._validate import finite

__all__ = [
    "PAPER_STATE",
    "PIVOT_CLEARANCE_IN_L",
    "InitialState",
    "j_over_n_limit",
    "paper_to_qpos_qvel",
    "pivot_clearance",
    "qpos_qvel_to_paper",
    "state_with_j_over_n",
    "through_pivot_error",
]

PIVOT_CLEARANCE_IN_L = 0.01
"""A bob closer to the pivot than this fraction of ``l`` has left the swinging spring's range:
the spring force ``omega_Z^2 (1 - l0 / r)`` grows as ``1 / r`` there, no time step resolves the
passage, and MuJoCo's slide (``r = l + s``) changes sign. Every engine refuses such a run."""


@dataclass(frozen=True)
class InitialState:
    """Position and velocity of the bob in paper coordinates.

    Parameters
    ----------
    pos : array_like, shape (3,)
        ``(x, y, z)`` in m, from the equilibrium point, ``z`` upward.
    vel : array_like, shape (3,)
        ``(vx, vy, vz)`` in m/s.
    """

    pos: tuple[float, float, float] = (0.006, 0.0, 0.012)
    vel: tuple[float, float, float] = (0.0, 0.00489, 0.0)

    def __post_init__(self) -> None:
        for name, value in (("position", self.pos), ("velocity", self.vel)):
            try:
                if isinstance(value, (str, bytes, dict)):
                    raise TypeError
                # a bool is not a coordinate (True would be 1 m)
                if np.asarray(value, dtype=object).dtype.kind == "b" or any(
                    isinstance(v, (bool, np.bool_)) for v in np.ravel(np.asarray(value, object))
                ):
                    raise TypeError
                arr = np.asarray(value, dtype=float)
            except (TypeError, ValueError, OverflowError):
                raise InputError(
                    f"initial {name} {value!r} is not three numbers; give (x, y, z) in "
                    f"{'m' if name == 'position' else 'm/s'}",
                    parameter="state",
                ) from None
            if arr.shape != (3,):
                raise InputError(
                    f"initial {name} {value!r} must have exactly 3 components (x, y, z)",
                    parameter="state",
                )
            if not np.all(np.isfinite(arr)):
                raise InputError(
                    f"initial {name} {tuple(arr.tolist())} is not finite; give six finite numbers "
                    "X Y Z VX VY VZ (m and m/s)",
                    parameter="state",
                )
            object.__setattr__(self, "pos" if name == "position" else "vel", tuple(arr.tolist()))

    @classmethod
    def from_array(cls, ic: ArrayLike) -> InitialState:
        """Build from the six numbers ``(x, y, z, vx, vy, vz)`` (m, m/s)."""
        from swingspring_mj.core._validate import is_number

        # any shape of six numbers (e.g. (2, 3)); a bool, a string or None is refused by name
        flat = np.ravel(np.asarray(ic, dtype=object)).tolist()
        if isinstance(ic, (str, bytes)) or not all(is_number(v) for v in flat):
            raise InputError(
                f"state = {ic!r} is not six numbers; give X Y Z VX VY VZ (m and m/s)",
                parameter="state",
            )
        arr = np.asarray(flat, dtype=float)
        if arr.shape != (6,):
            raise InputError(
                f"an initial state needs six numbers X Y Z VX VY VZ, got {arr.size}",
                parameter="state",
            )
        return cls(tuple(arr[:3]), tuple(arr[3:]))

    def as_array(self) -> NDArray[np.float64]:
        """The state as ``(x, y, z, vx, vy, vz)``, shape (6,)."""
        return np.array([*self.pos, *self.vel], dtype=float)

    def scaled(self, factor: float) -> InitialState:
        """The state with positions and velocities multiplied by ``factor`` (a number)."""
        factor = finite(factor, "scale factor", "", parameter="factor")
        return InitialState.from_array(self.as_array() * factor)

    def check_for(self, params: SpringParams) -> None:
        """Refuse a state the spring cannot start from with ``params``.

        Refused: the bob at or above the pivot height ``z = l``, within
        ``PIVOT_CLEARANCE_IN_L * l`` of the pivot, or so far out that its energy overflows.
        """
        if self.pos[2] >= params.l:
            raise InputError(
                f"initial z = {self.pos[2]:g} m puts the bob at or above the pivot, which is at "
                f"z = l = {params.l:g} m above the equilibrium point; the spring cannot bend, so "
                f"keep z < {params.l:g} m",
                parameter="state",
            )
        pos, vel = np.array(self.pos), np.array(self.vel)
        with np.errstate(all="ignore"):
            r = float(np.linalg.norm(pos - np.array([0.0, 0.0, params.l])))
            energy = full_energy(pos, vel, params)
            # the invariants (H ~ amplitude^3, in m^3) must be finite too
            amplitude = max(float(np.linalg.norm(pos)), float(np.linalg.norm(vel)) / params.omega_R)
            cubed = np.float64(amplitude) ** 3 * params.lam
        if r < pivot_clearance(params):
            raise InputError(
                f"initial position {self.pos} m is {r:.3g} m from the pivot (0, 0, {params.l:g})"
                f" m, closer than {PIVOT_CLEARANCE_IN_L:g} l = {pivot_clearance(params):g} m; "
                "the swinging spring hangs about l below it",
                parameter="state",
            )
        if not (np.isfinite(energy) and np.isfinite(cubed)):
            raise InputError(
                f"initial state {self.pos} m, {self.vel} m/s is beyond the range of floating "
                f"point (its energy or invariants overflow) for a spring of length l = "
                f"{params.l:g} m; give positions and velocities of the size of l and l omega_R",
                parameter="state",
            )


def pivot_clearance(params: SpringParams) -> float:
    """Closest approach to the pivot a run may make, ``PIVOT_CLEARANCE_IN_L * l``, m."""
    return PIVOT_CLEARANCE_IN_L * params.l


def through_pivot_error(t: float, params: SpringParams, detail: str) -> RunFailed:
    """The one message of every engine for a bob that passes through (or at) the pivot.

    ``t`` is the time of the passage (s), ``detail`` says how the engine saw it.
    """
    return RunFailed(
        f"the bob passed through the pivot at t = {t:.6g} s; the state is far outside the "
        f"swinging spring's range ({detail}; the bob must stay {pivot_clearance(params):g} m = "
        f"{PIVOT_CLEARANCE_IN_L:g} l from the pivot); start from a smaller initial state",
        parameter="state",
    )


PAPER_STATE = InitialState()
"""Holm & Lynch's initial state: (0.006, 0, 0.012) m and (0, 0.00489, 0) m/s."""


def _horizontal_and_n(state: InitialState, params: SpringParams) -> tuple[float, float]:
    """``h^2 = |a|^2 + |b|^2`` and ``N = h^2 + 4 |c|^2`` of ``state``, m^2."""
    a, b, c = envelopes_from_state(state.pos, state.vel, params.omega_R)
    h2 = abs(a) ** 2 + abs(b) ** 2
    return h2, h2 + 4.0 * abs(c) ** 2


def j_over_n_limit(state: InitialState, params: SpringParams) -> float:
    """The largest ``|J/N|`` of the family of :func:`state_with_j_over_n` through ``state``.

    ``h^2 / (2 N)`` (a circular swing); 0 for a state at rest.
    """
    h2, n = _horizontal_and_n(state, params)
    return h2 / (2.0 * n) if n > 0 else 0.0


def state_with_j_over_n(state: InitialState, params: SpringParams, j_over_n: float) -> InitialState:
    """The state with ``J/N = j_over_n`` at the ``N`` and the vertical state of ``state``.

    The horizontal amplitude ``h^2 = |a|^2 + |b|^2`` is kept and shared between a swing along
    ``x`` and a ``y`` velocity: ``a = h cos(theta)``, ``b = -i h sin(theta)``, i.e.

        x0 = h cos(theta),  y0 = 0,  vx0 = 0,  vy0 = omega_R h sin(theta),

    which gives ``J = Im(a b*) = h^2 sin(2 theta) / 2``, so ``|J/N| <= h^2 / (2 N)``
    (:func:`j_over_n_limit`, a circular swing). ``z0`` and ``vz0`` are those of ``state``. For
    the paper's state at its own ``J/N = 0.0152`` this returns the paper's state.

    Parameters
    ----------
    state : InitialState
        The base state: supplies ``N``, ``h`` and the vertical state.
    params : SpringParams
        Supplies ``omega_R`` (rad/s) of the envelopes.
    j_over_n : float
        The requested ``J/N`` (dimensionless).

    Raises
    ------
    SwingSpringError
        When ``|j_over_n|`` exceeds the circular limit (``parameter="j_over_n"``).
    """
    h2, n = _horizontal_and_n(state, params)
    limit = j_over_n_limit(state, params)
    if abs(j_over_n) > limit * (1.0 + 1e-12):
        raise InputError(
            f"J/N = {j_over_n:g} is out of reach for this base state: at its N = {n:.6g} m^2 and "
            f"horizontal amplitude the largest |J/N| is {limit:.6g} (a circular swing); give "
            f"|J/N| <= {limit:.6g} or a base state with more horizontal motion",
            parameter="j_over_n",
        )
    if h2 == 0.0:
        return state
    theta = 0.5 * math.asin(max(-1.0, min(1.0, 2.0 * j_over_n * n / h2)))
    h = math.sqrt(h2)
    return InitialState(
        (h * math.cos(theta), 0.0, state.pos[2]),
        (0.0, params.omega_R * h * math.sin(theta), state.vel[2]),
    )


def _quat_from_down(u: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit quaternions (w, x, y, z) of the shortest rotation taking ``(0, 0, -1)`` to ``u``.

    ``u`` has shape (..., 3) and unit rows; the rotation has no twist about the rod, which is
    the choice that makes the conversion invertible. Singular only for ``u = (0, 0, 1)``
    (bob straight above the pivot), which :class:`InitialState` refuses.
    """
    # q = (1 + d.u, d x u) normalised, with d = (0, 0, -1): d.u = -uz, d x u = (uy, -ux, 0).
    w = 1.0 - u[..., 2]
    q = np.stack([w, u[..., 1], -u[..., 0], np.zeros_like(w)], axis=-1)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _rotate(q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotate vectors ``v`` (..., 3) by unit quaternions ``q`` (..., 4)."""
    w = q[..., :1]
    r = q[..., 1:]
    t = 2.0 * np.cross(r, v)
    return v + w * t + np.cross(r, t)


def paper_to_qpos_qvel(
    pos: ArrayLike, vel: ArrayLike, params: SpringParams
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Convert paper-coordinate positions and velocities to MuJoCo ``qpos`` and ``qvel``.

    Parameters
    ----------
    pos, vel : array_like, shape (..., 3)
        Bob position from the equilibrium point (m) and velocity (m/s), ``z`` upward.
    params : SpringParams
        Supplies the equilibrium length ``l`` (pivot at ``z = l``).

    Returns
    -------
    qpos : ndarray, shape (..., 5)
        Ball quaternion ``(w, x, y, z)`` and slide stretch ``s = r - l`` (m).
    qvel : ndarray, shape (..., 4)
        Ball angular velocity in the body frame (rad/s) and stretch rate (m/s).
    """
    from swingspring_mj.core._params import require_params
    from swingspring_mj.core._validate import vectors

    pos, vel = vectors(pos, "pos", 3, "m"), vectors(vel, "vel", 3, "m/s")
    params = require_params(params)
    rod = pos - np.array([0.0, 0.0, params.l])  # pivot -> bob
    r = np.linalg.norm(rod, axis=-1, keepdims=True)
    u = rod / r
    quat = _quat_from_down(u)
    rdot = np.sum(vel * u, axis=-1, keepdims=True)
    omega_world = np.cross(rod, vel) / r**2  # the swing part; no twist about the rod
    q_conj = quat * np.array([1.0, -1.0, -1.0, -1.0])
    omega_local = _rotate(q_conj, omega_world)
    qpos = np.concatenate([quat, r - params.l], axis=-1)
    qvel = np.concatenate([omega_local, rdot], axis=-1)
    return qpos, qvel


def qpos_qvel_to_paper(
    qpos: ArrayLike, qvel: ArrayLike, params: SpringParams
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Inverse of :func:`paper_to_qpos_qvel`: MuJoCo state to paper position and velocity.

    ``qpos`` (..., 5) and ``qvel`` (..., 4) as there; returns ``pos`` and ``vel`` (..., 3) in m
    and m/s. Any twist of the ball about the rod does not move the bob and is ignored.
    """
    from swingspring_mj.core._params import require_params
    from swingspring_mj.core._validate import vectors

    qpos = vectors(qpos, "qpos", 5, "quaternion w x y z, then the slide in m")
    qvel = vectors(qvel, "qvel", 4, "ball rad/s x y z, then the slide in m/s")
    params = require_params(params)
    quat = qpos[..., :4] / np.linalg.norm(qpos[..., :4], axis=-1, keepdims=True)
    r = params.l + qpos[..., 4:5]
    u = _rotate(quat, np.broadcast_to(np.array([0.0, 0.0, -1.0]), (*quat.shape[:-1], 3)))
    rod = r * u
    omega_world = _rotate(quat, qvel[..., :3])
    vel = qvel[..., 3:4] * u + np.cross(omega_world, rod)
    pos = rod + np.array([0.0, 0.0, params.l])
    return pos, vel
