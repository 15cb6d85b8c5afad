"""Precession of the swing plane: rotating-frame modulation equations and the rate Omega.

Holm & Lynch, section "The Precession of the swing plane" (rotating coordinates, averaged
Lagrangian for slow rotation, the instantaneous ellipse). All public functions speak physical
time ``t`` (s) and rates in rad/s; the paper writes these formulas in the rescaled time
``s = kappa t`` (m s), so every rate below carries a factor ``kappa`` (1/(m s)).

* Rotating-frame modulation equations (paper eqs. Adot-rot, Bdot-rot, Cdot-rot). In the paper's
  time ``s`` they read ``i a_s = a* c + i Omega_s b``, ``i b_s = b* c - i Omega_s a``,
  ``i c_s = (a^2 + b^2)/4``. Multiplying by ``kappa`` (``d/dt = kappa d/ds``) with the physical
  rate ``Omega = kappa Omega_s`` (rad/s):

      i a' = kappa a* c + i Omega b,   i b' = kappa b* c - i Omega a,   i c' = (kappa/4)(a^2 + b^2).

  ``Omega > 0`` is a frame turning counter-clockwise (from +x to +y): the rotating-frame
  envelopes of an inertial solution are ``a_r = cos(Theta) a + sin(Theta) b``,
  ``b_r = -sin(Theta) a + cos(Theta) b``, ``c_r = c`` with ``Theta' = Omega``.
* Pattern-evocation rate (paper eq. OmegaGen), the one that makes the bracket of eq. Factors
  vanish and so keeps ``|ab|`` constant: ``Omega = -2 kappa Im{a b c*} / (|a|^2 - |b|^2)``.
* Lynch's rate (paper eq. OmegaSpec): ``Omega = 2 kappa J H / ((N - 4|c|^2)^2 - 4 J^2)``,
  a function of ``|c|`` alone. In the three-wave variables it equals ``(xi' - eta')/2``
  exactly (``(N - 4|c|^2)^2 - 4 J^2 = 16 |A|^2 |B|^2``), i.e. the rate of the azimuth
  ``(arg A - arg B)/2`` of the instantaneous ellipse, for every solution of the modulation
  equations - not only under the ansatz ``alpha - beta = pi/2`` for which it was derived.
* The precession per modulation period, ``Theta = 2 int_{Q1}^{Q2} Omega / |dQ/dt| dQ``, by
  quadrature in ``Q`` with ``Q = e1 + (e2 - e1) sin^2(phi)`` removing the endpoint singularities.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline

from swingspring_mj.core._envelopes import invariants
from swingspring_mj.core._errors import InputError
from swingspring_mj.theory._branches import turns_through_circle
from swingspring_mj.theory._closed_form import ClosedFormSolution, _check_kappa
from swingspring_mj.theory._qcubic import turning_points_from_invariants

__all__ = [
    "omega_general",
    "omega_lynch",
    "rotating_frame_rhs",
    "theta_lynch",
    "theta_per_period_exact",
]

OmegaLike = float | Callable[[float, NDArray[np.complex128]], float]


def _envelopes(env: ArrayLike, name: str = "env") -> NDArray[np.complex128]:
    try:
        e = np.asarray(env, dtype=complex)
    except (TypeError, ValueError):
        raise InputError(
            f"{name} = {env!r} is not numeric; give complex envelopes (a, b, c) in m with shape "
            "(3,) or (n, 3)"
        ) from None
    if e.ndim == 0 or e.shape[-1] != 3:
        raise InputError(
            f"{name} has shape {e.shape}; the last axis must hold (a, b, c) (length 3); pass an "
            "array of shape (3,) or (n, 3)"
        )
    return e


def rotating_frame_rhs(
    t: float, env: ArrayLike, omega_of_t: OmegaLike, kappa: float
) -> NDArray[np.complex128]:
    """Right-hand side of the rotating-frame modulation equations, physical time.

    ``a' = -i kappa a* c + Omega b``, ``b' = -i kappa b* c - Omega a``,
    ``c' = -i (kappa/4)(a^2 + b^2)`` (paper eqs. Adot-rot to Cdot-rot times ``kappa``).

    Parameters
    ----------
    t : float
        Time, s.
    env : array_like of complex, shape (3,)
        Rotating-frame envelopes ``(a, b, c)``, m.
    omega_of_t : float or callable
        Frame rotation rate ``Omega``, rad/s (counter-clockwise positive): a constant, or
        ``omega_of_t(t, env) -> float`` evaluated at the current time and rotating-frame state
        (e.g. ``lambda t, e: omega_general(e, kappa)``).
    kappa : float
        Coupling, 1/(m s).

    Returns
    -------
    ndarray of complex, shape (3,)
        ``(da/dt, db/dt, dc/dt)``, m/s. Complex, so it can be passed directly to
        ``scipy.integrate.solve_ivp`` with a complex initial value.
    """
    e = _envelopes(env)
    if e.shape != (3,):
        raise InputError(
            f"env has shape {e.shape}; rotating_frame_rhs takes one state of shape (3,); loop "
            "over states or call omega_general/omega_lynch for arrays"
        )
    a, b, c = e
    omega = float(omega_of_t(t, e)) if callable(omega_of_t) else float(omega_of_t)
    return np.array(
        [
            -1j * kappa * np.conj(a) * c + omega * b,
            -1j * kappa * np.conj(b) * c - omega * a,
            -0.25j * kappa * (a * a + b * b),
        ]
    )


def omega_general(env: ArrayLike, kappa: float) -> NDArray[np.float64] | float:
    """Pattern-evocation rate ``Omega = -2 kappa Im{a b c*} / (|a|^2 - |b|^2)``, rad/s.

    Paper eq. OmegaGen (rescaled time) times ``kappa``. Evaluated on the state it is applied
    to (in the rotating-frame equations: the rotating-frame envelopes).

    Parameters
    ----------
    env : array_like of complex, shape (..., 3)
        Envelopes ``(a, b, c)``, m.
    kappa : float
        Coupling, 1/(m s).

    Returns
    -------
    float or ndarray, shape (...)
        rad/s. Where ``|a| = |b|`` the rate is undefined: ``+-inf`` (signed like the
        numerator) if ``Im{a b c*} != 0``, ``nan`` if it is also zero. No warning is raised.
    """
    e = _envelopes(env)
    a, b, c = e[..., 0], e[..., 1], e[..., 2]
    num = -2.0 * kappa * np.imag(a * b * np.conj(c))
    den = np.abs(a) ** 2 - np.abs(b) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        out = num / den
    return out[()] if out.ndim == 0 else out


def omega_lynch(env: ArrayLike, kappa: float) -> NDArray[np.float64] | float:
    """Lynch's rate ``Omega = 2 kappa J H / ((N - 4|c|^2)^2 - 4 J^2)``, rad/s.

    Paper eq. OmegaSpec (rescaled time) times ``kappa``, with ``H, J, N`` of the same state.
    The denominator equals ``(|a|^2 + |b|^2)^2 - 4 J^2 >= (|a|^2 - |b|^2)^2`` and vanishes only
    for circular horizontal motion, where ``H = 0``; the rate is returned as ``0`` wherever
    ``J H = 0`` (so never nan).

    Parameters
    ----------
    env : array_like of complex, shape (..., 3)
        Envelopes ``(a, b, c)``, m.
    kappa : float
        Coupling, 1/(m s).

    Returns
    -------
    float or ndarray, shape (...)
        rad/s.
    """
    e = _envelopes(env)
    inv = invariants(e)
    a, b = e[..., 0], e[..., 1]
    S = np.abs(a) ** 2 + np.abs(b) ** 2  # = N - 4|c|^2 without the cancellation
    num = 2.0 * kappa * inv.J * inv.H
    den = S * S - 4.0 * inv.J**2
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(num == 0.0, 0.0, num / np.where(den == 0.0, np.nan, den))
    out = np.asarray(out, dtype=float)
    return out[()] if out.ndim == 0 else out


def _gauss_graded(f: Callable[[NDArray], NDArray], b: float, finest: float) -> float:
    """``int_0^b f`` by 20-point Gauss-Legendre on panels graded geometrically towards ``0``.

    Panels ``[2^-(k+1) b, 2^-k b]`` down to a width below ``finest``, then ``[0, that]``:
    features of any width ``>= finest`` at ``0`` (the Lorentzian peaks of the near-degenerate
    cases) are resolved to rounding with a few hundred evaluations. The variable is the
    distance from the peak, so nodes near it carry no absolute rounding of the peak position.
    """
    x, w = np.polynomial.legendre.leggauss(20)
    levels = max(1, math.ceil(math.log2(b / max(finest, 1e-300))) + 4)
    edges = np.append(0.0, b * 0.5 ** np.arange(levels, -1, -1))
    lo, hi = edges[:-1], edges[1:]
    half = 0.5 * (hi - lo)
    nodes = (0.5 * (hi + lo))[:, None] + half[:, None] * x[None, :]
    return float(np.sum(half[:, None] * w[None, :] * f(nodes)))


def theta_per_period_exact(H: float, J: float, N: float, kappa: float) -> float:
    """Lynch's precession angle over one modulation period, rad, by quadrature in ``Q``.

    ``Theta = 2 int_{e1}^{e2} Omega(Q) / |dQ/dt| dQ`` with ``Omega`` from
    :func:`omega_lynch` (a function of ``Q = 4|c|^2/N`` only) and ``|dQ/dt|`` from the
    Q-equation, ``(dQ/dtau)^2 = (Q - e1)(e2 - Q)(e3 - Q)``, ``tau = sqrt(N) kappa t``. The
    substitution ``Q = e1 + (e2 - e1) sin^2(phi)`` removes the inverse-square-root endpoint
    singularities::

        Theta = (4 / sqrt(N)) int_0^{pi/2} Omega_s(Q(phi)) / sqrt(e3 - Q(phi)) dphi,
        Omega_s = J H / (8 |A|^2 |B|^2)   (rescaled-time rate; |A|^2, |B|^2 of Q in m^2),

    so ``kappa`` cancels: the result does not depend on it (it is validated only). Paper case:
    about 30 degrees. For ``J = 0`` the result is ``0``. As ``H -> 0`` at fixed ``J != 0`` it
    tends to ``sign(J H) 90`` degrees, the limit of a burst that turns the ellipse through a
    right angle while ``|B|`` (or ``|A|``) nearly vanishes; on ``H = 0`` itself the burst is a
    jump through a circular swing, and the result is that turn, ``pi/2`` of undefined sense (as
    :attr:`ClosedFormSolution.precession_per_period`), or ``0`` for circular swinging
    (``|J| = N/2``), which never turns.

    Parameters
    ----------
    H, J, N : float
        Invariants in the envelope normalisation, m^3, m^2, m^2.
    kappa : float
        Coupling, 1/(m s) (must be positive).

    Returns
    -------
    float
        rad.
    """
    _check_kappa(kappa)
    tp = turning_points_from_invariants(H, J, N)
    H, J = float(H), float(J)
    if J == 0.0:
        return 0.0
    if H == 0.0:  # the limit of the Lorentzian burst: a right-angle jump, sense undefined
        return 0.5 * math.pi if turns_through_circle(2.0 * J, float(N)) else 0.0
    span = tp.amp + tp.gap  # e3 - e1
    A1, A2 = tp.A2
    B1, B2 = tp.B2

    def integrand(psi: NDArray) -> NDArray:
        # psi = pi/2 - phi: the distance from the turning point e2, where the peaks sit
        s2 = np.cos(psi) ** 2  # sin^2(phi)
        c2 = np.sin(psi) ** 2  # cos^2(phi), accurate near the peak
        absA2 = A1 * c2 + A2 * s2  # |A|^2 between its turning values, m^2
        absB2 = B1 * c2 + B2 * s2
        return (J * H / 8.0) / (absA2 * absB2 * np.sqrt(span * c2 + tp.gap * s2))

    # widths of the peaks at phi = pi/2 (Q = e2): sqrt of the |A|^2, |B|^2 and e3 - Q ratios
    finest = min(math.sqrt(A2 / A1), math.sqrt(B2 / B1), math.sqrt(tp.gap / span), 1.0) * 1e-3
    return 4.0 / math.sqrt(N) * _gauss_graded(integrand, 0.5 * math.pi, finest)


def theta_lynch(
    t: ArrayLike, env: ArrayLike, kappa: float, *, atol: float | None = 1e-7
) -> NDArray[np.float64]:
    """Precession angle ``Theta(t) = int Omega_lynch dt``, rad.

    Two modes, by the shape of ``env``:

    * ``env`` of shape (3,): initial envelopes at ``t = 0``. ``Theta`` is exact (closed-form
      phases, :meth:`ClosedFormSolution.theta_lynch`) and ``Theta(0) = 0``.
    * ``env`` of shape (n, 3): envelopes sampled at the times ``t`` (from any engine).
      :func:`omega_lynch` of each sample is integrated with a cubic spline (4th order) from
      ``t[0]``, where ``Theta = 0``. The same integral on every other sample estimates the
      error (Richardson, ``|Theta_h - Theta_2h| / 15``); if it exceeds ``atol`` a
      :class:`SwingSpringError` says so (sample more finely, pass the initial envelopes for
      the exact result, or set ``atol=None`` to skip the check).

    Parameters
    ----------
    t : array_like, shape (n,)
        Times, s; strictly increasing in the sampled mode (at least 7 samples).
    env : array_like of complex, shape (3,) or (n, 3)
        Envelopes, m.
    kappa : float
        Coupling, 1/(m s).
    atol : float or None, keyword-only
        Largest accepted estimated quadrature error, rad (sampled mode only; the default
        ``1e-7`` rad is ``6e-6`` degrees, far below the paper's ``0.0063`` degrees).

    Returns
    -------
    ndarray, shape (n,)
        rad.
    """
    e = _envelopes(env)
    kappa = _check_kappa(kappa)
    tt = np.asarray(t, dtype=float)
    if e.shape == (3,):
        return ClosedFormSolution(e, kappa).theta_lynch(tt)
    if e.ndim != 2 or tt.ndim != 1 or e.shape[0] != tt.shape[0]:
        raise InputError(
            f"env has shape {e.shape} and t has shape {tt.shape}; the sampled mode needs env of "
            "shape (n, 3) at the n times t (or pass initial envelopes of shape (3,))"
        )
    if tt.size < 7 or not np.all(np.diff(tt) > 0.0) or not np.all(np.isfinite(tt)):
        raise InputError(
            f"t must be finite, strictly increasing and hold at least 7 samples (got {tt.size}); "
            "sort the samples or pass initial envelopes of shape (3,) for the exact result"
        )
    omega = np.asarray(omega_lynch(e, kappa), dtype=float)  # rad/s at each sample
    theta = CubicSpline(tt, omega).antiderivative()(tt)
    theta = theta - theta[0]
    if atol is not None:
        coarse = CubicSpline(tt[::2], omega[::2]).antiderivative()(tt[::2])
        est = float(np.max(np.abs(theta[::2] - (coarse - coarse[0])))) / 15.0
        if est > atol:
            raise InputError(
                f"the integral of Omega_lynch on these samples is uncertain by about {est:.3g} "
                f"rad (> atol = {atol:g} rad): the samples are too sparse for the precession "
                "bursts; sample more finely, pass the initial envelopes (shape (3,)) for the "
                "exact closed-form Theta, or set atol=None to skip this check"
            )
    return theta
