"""Closed-form (reduced) solution of the modulation equations (Holm & Lynch, "Reduction of the
system & Reconstruction of the solution").

The modulation equations (2.8)-(2.10), in physical time ``t`` (s),

    i a' = kappa a* c,    i b' = kappa b* c,    i c' = (kappa / 4)(a^2 + b^2),

become the three-wave equations (2.11)-(2.13) ``i A' = B* C, i B' = C A*, i C' = A B`` for
``A = (a + i b)/2, B = (a - i b)/2, C = c`` in the rescaled time ``s = kappa t`` (units m s).
They are solved exactly, in pieces:

* **Reduction** (paper eqs. TransA-TransC): ``A = |A| e^{i xi}``, ``B = |B| e^{i eta}``,
  ``C = Z e^{i(xi + eta)}``, ``Z = |Z| e^{i zeta}``; Manley-Rowe ``|A|^2 = N3+ - |Z|^2``,
  ``|B|^2 = N3- - |Z|^2``.
* **The Q-cubic and its roots** (:mod:`._qcubic`, paper eq. Qeqn): ``Q = 2|Z|^2 / N3 =
  4|c|^2 / N`` obeys ``(dQ/dtau)^2 = Q^3 - 2 Q^2 + (1 - jc^2) Q + 2E`` with ``jc = J3/N3 =
  2J/N`` (twice the ``J/N`` of the sweeps), ``E = -4 H3^2 / N3^3 = -2 H^2 / N^3`` and
  ``tau = sqrt(2 N3) s = sqrt(N) kappa t``. (All factors checked against a direct integration
  in ``tests/test_closed_form.py``; the paper's formula is right when read in the three-wave
  normalisation ``H3, N3, J3``.)
* **Jacobi functions** (:mod:`._jacobi`) and **the elliptic branch** ``H != 0``
  (:mod:`._elliptic_branch`): ``Q = e1 + (e2 - e1) sn^2(u | m)`` and the phase reconstruction.
* **The special branches** (:mod:`._branches`): ``H = 0`` by the rigid-body reduction (paper
  eq. SpeCaseOne; horizontal, circular and homoclinic motion), the vertical equilibrium, rest.

Lynch's precession rate (paper eq. OmegaSpec) is ``Omega = (xi' - eta')/2`` exactly, so the
precession angle is ``Theta(t) = [xi(t) - eta(t) - xi(0) + eta(0)]/2`` - which is also exactly
the change of the azimuth ``(xi - eta)/2`` of the instantaneous ellipse (paper subsection
"The instantaneous ellipse", eq. ElAzimuth).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swingspring_mj.core._envelopes import (
    Invariants,
    from_threewave,
    invariants,
    threewave_invariants,
    to_threewave,
)
from swingspring_mj.core._errors import InputError
from swingspring_mj.theory._branches import Branch, select_branch

__all__ = ["ClosedFormSolution"]


def _check_env0(env0: ArrayLike) -> NDArray[np.complex128]:
    try:
        e = np.asarray(env0, dtype=complex)
    except (TypeError, ValueError):
        raise InputError(
            f"initial envelopes {env0!r} are not numbers; give a complex array (a0, b0, c0) in m, "
            "e.g. from swingspring_mj.envelopes_from_state"
        ) from None
    if e.shape != (3,):
        raise InputError(
            f"initial envelopes have shape {e.shape}; exactly (3,) is allowed: pass (a0, b0, c0) "
            "in m for one state (take env[0] of an (n, 3) array)"
        )
    if not np.all(np.isfinite(e)):
        raise InputError(
            f"initial envelopes {e.tolist()} contain inf or nan; only finite values (m) are "
            "allowed; check the initial state they were computed from"
        )
    e = e.copy()
    e.setflags(write=False)
    return e


def _check_kappa(kappa: float) -> float:
    try:
        k = float(kappa)
    except (TypeError, ValueError):
        raise InputError(
            f"kappa = {kappa!r} is not a number; give a positive finite value in 1/(m s), "
            "e.g. SpringParams().kappa"
        ) from None
    if not math.isfinite(k) or k <= 0.0:
        raise InputError(
            f"kappa = {kappa!r} 1/(m s) is not allowed: it must be positive and finite "
            "(kappa = lam / (4 omega_R); use SpringParams(...).kappa)"
        )
    return k


def _times(t: ArrayLike) -> NDArray[np.float64]:
    try:
        tt = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"times {t!r} are not numbers; give a float or an array of times in s"
        ) from None
    if not np.all(np.isfinite(tt)):
        raise InputError(
            "times contain inf or nan; only finite times (s) are allowed; drop those entries"
        )
    return tt


@dataclass(frozen=True, eq=False)
class _ReducedMotion:
    """What the reduction gives from initial envelopes: the branch, the invariants, the roots
    of the Q-cubic, the period and Lynch's precession per period (no evaluation in time).

    The base of :class:`ClosedFormSolution` (see there for the parameters and the branches).
    """

    env0: NDArray[np.complex128]
    kappa: float
    _branch: Branch = field(init=False, repr=False)
    _inv: Invariants = field(init=False, repr=False)
    _roots: tuple[float, float, float] = field(init=False, repr=False)
    _kind: str = field(init=False, repr=False)

    def __post_init__(self) -> None:
        env0 = _check_env0(self.env0)
        object.__setattr__(self, "env0", env0)
        object.__setattr__(self, "kappa", _check_kappa(self.kappa))
        inv = invariants(env0)
        object.__setattr__(self, "_inv", Invariants(float(inv.H), float(inv.J), float(inv.N)))
        A0, B0, C0 = (complex(v) for v in to_threewave(env0))
        H3, N3, J3 = (float(v) for v in threewave_invariants(to_threewave(env0)))
        kind, branch, roots = select_branch(A0, B0, C0, H3, N3, J3)
        object.__setattr__(self, "_branch", branch)
        object.__setattr__(self, "_roots", roots)
        object.__setattr__(self, "_kind", kind)

    @property
    def kind(self) -> str:
        """Branch: ``"elliptic"``, ``"rigid-body"``, ``"vertical"`` or ``"rest"``."""
        return self._kind

    @property
    def invariants(self) -> Invariants:
        """``H`` (m^3), ``J`` (m^2), ``N`` (m^2) in the envelope normalisation."""
        return self._inv

    @property
    def H(self) -> float:
        """``Re{(a^2 + b^2) c*}``, m^3."""
        return float(self._inv.H)

    @property
    def J(self) -> float:
        """``Im{a b*}``, m^2."""
        return float(self._inv.J)

    @property
    def N(self) -> float:
        """``|a|^2 + |b|^2 + 4|c|^2``, m^2."""
        return float(self._inv.N)

    @property
    def q_roots(self) -> tuple[float, float, float]:
        """Roots ``e1 <= e2 <= e3`` of the Q-cubic (dimensionless); ``e1 <= Q(t) <= e2``.

        Accurate also for (near-)double roots: they are computed re-centred on ``Q(0)``.
        """
        return self._roots

    @property
    def period_s(self) -> float:
        """Modulation period, s: the period of ``Q`` and of ``|c|``.

        ``2 K(m) / (du/dt)``; ``math.inf`` on the homoclinic orbit (``H = J = 0``) and for the
        vertical and rest equilibria. For the relative equilibria (``Q`` constant) it is the
        small-oscillation period of neighbouring orbits.
        """
        return self._branch.period_s(self.kappa)

    @property
    def precession_per_period(self) -> float:
        """Lynch's precession angle ``Theta`` over one modulation period, rad.

        Exact (complete elliptic integrals of the third kind); equal to the change of the
        azimuth of the instantaneous ellipse over a period. For ``H = 0`` with ``0 < |J| < N/2``
        the orbit passes through a circular swing once per period, where the major axis jumps
        to the other axis: ``pi/2``, the limit ``sign(J H) pi/2`` of ``H -> 0+-`` (the two
        limits are alike modulo ``pi``), whose sense is undefined at ``H = 0``
        (:attr:`precession_sense_defined` is False). ``0`` for planar (``J = 0``) and circular
        (``|J| = N/2``) motion and the equilibria.
        """
        return self._branch.theta_per_period()

    @property
    def precession_sense_defined(self) -> bool:
        """False when :attr:`precession_per_period` is a right angle of undefined sense
        (``H = 0``, ``0 < |J| < N/2``); True otherwise (the sense is that of ``J H``)."""
        return self._branch.sense_defined()

    @property
    def precession_burst_width_s(self) -> float:
        """Duration of the burst in which the swing plane turns, s: the full width at half
        maximum of the precession rate around its peak (which lies at the maximum of ``|c|``,
        the minimum of the swing envelope), containing about half the turn.

        Shrinks in proportion to ``H`` as the step tends to 90 degrees (``0`` on ``H = 0``,
        an instantaneous jump); the whole period when the rate never halves; NaN without a
        turn (planar, circular motion, equilibria). The sampling interval that follows the
        turn is a fraction of it (the measurement's advice: a quarter).
        """
        return self._branch.burst_width_s(self.kappa)


@dataclass(frozen=True, eq=False)
class ClosedFormSolution(_ReducedMotion):
    """Exact solution of the modulation equations (2.8)-(2.10) from initial envelopes.

    Immutable; everything is computed once on construction and every method is vectorised.
    All public times are physical seconds; envelopes are in the user normalisation
    ``x = Re[a e^{i omega_R t}]``, ``y = Re[b e^{i omega_R t}]``, ``z = Re[c e^{2 i omega_R t}]``.
    The constants of the motion (:attr:`kind`, :attr:`invariants`, :attr:`q_roots`,
    :attr:`period_s`, :attr:`precession_per_period`) come from :class:`_ReducedMotion`.

    Parameters
    ----------
    env0 : array_like of complex, shape (3,)
        Initial envelopes ``(a0, b0, c0)`` at ``t = 0``, m.
    kappa : float
        Coupling ``lam / (4 omega_R)``, 1/(m s) (paper: ``3 pi / 4``).

    Notes
    -----
    Branches (attribute :attr:`kind`; :mod:`swingspring_mj.theory._branches`):

    ``"elliptic"``
        ``H != 0``, including the relative equilibria (``Q`` constant, e.g. the cup- and
        cap-like states ``c = +-sqrt(N/12)``, ``a = 2 sqrt(2) c``, ``b = 0`` for ``J = 0``); their
        ``period_s`` is the small-oscillation period of nearby orbits.
    ``"rigid-body"``
        ``H = 0`` with some horizontal motion: initially horizontal (``c0 = 0``), circular
        conical (``J = +-N/2``, constant envelopes) and, for ``J = 0``, the homoclinic orbit to
        the purely vertical state (``period_s = inf``, ``Q -> 1`` as ``t -> +-inf``).
    ``"vertical"``
        ``a = b = 0``: an unstable equilibrium; ``Q = 1``, ``period_s = inf``.
    ``"rest"``
        ``a = b = c = 0``; ``Q = 0`` by convention, ``period_s = inf``.

    Lynch's rate (paper eq. OmegaSpec) vanishes for ``H = 0`` except at the instants where the
    ellipse is a circle (``|A|`` or ``|B|`` passes through zero), where its azimuth jumps by 90
    degrees: :meth:`theta_lynch` (the integral of the rate) is zero there, while
    :attr:`precession_per_period` reports the turn through the circle, 90 degrees of undefined
    sense (the limit of ``H -> 0+-`` is ``+-90`` degrees times the sign of ``J``).
    """

    def _eval(self, t: ArrayLike) -> tuple[NDArray, ...]:
        tt = _times(t)
        s = self.kappa * np.ravel(tt)  # rescaled time s = kappa t, m s
        return tt.shape, self._branch.evaluate(s)

    def envelopes(self, t: ArrayLike) -> NDArray[np.complex128]:
        """Envelopes ``(a, b, c)`` at times ``t``.

        Parameters
        ----------
        t : float or array_like, shape (n,)
            Times, s (any sign).

        Returns
        -------
        ndarray of complex, shape (n, 3)
            ``a, b, c`` in m (``np.shape(t) + (3,)`` in general; ``(3,)`` for scalar ``t``).
        """
        shape, (A, B, C, _, _) = self._eval(t)
        return from_threewave(np.stack([A, B, C], axis=-1)).reshape(*shape, 3)

    def envelope_derivatives(self, t: ArrayLike) -> NDArray[np.complex128]:
        """Slow derivatives ``(da/dt, db/dt, dc/dt)`` at times ``t``, m/s.

        From the modulation equations (2.8)-(2.10) applied to :meth:`envelopes`:
        ``a' = -i kappa a* c``, ``b' = -i kappa b* c``, ``c' = -i (kappa/4)(a^2 + b^2)``.

        Returns
        -------
        ndarray of complex, shape (n, 3)
        """
        env = self.envelopes(t)
        a, b, c = env[..., 0], env[..., 1], env[..., 2]
        k = self.kappa
        return np.stack(
            [-1j * k * np.conj(a) * c, -1j * k * np.conj(b) * c, -0.25j * k * (a * a + b * b)],
            axis=-1,
        )

    def Q(self, t: ArrayLike) -> NDArray[np.float64]:
        """``Q = 4|c|^2 / N`` (``= 2|Z|^2/N3``) at times ``t`` (s); shape of ``t``."""
        shape, (_, _, _, Q, _) = self._eval(t)
        return Q.reshape(shape)

    def theta_lynch(self, t: ArrayLike) -> NDArray[np.float64]:
        """Lynch's precession angle ``Theta(t) = int_0^t Omega_lynch dt'``, rad; shape of ``t``.

        Exact: ``Omega_lynch = 2 kappa J H / ((N - 4|c|^2)^2 - 4 J^2) = (dxi/dt - deta/dt)/2``,
        so ``Theta`` is half the change of ``arg A - arg B``, obtained from the closed-form
        phases. ``0`` when ``H = 0`` (the rate vanishes; the right-angle jumps of the azimuth
        at the circular instants are not in it, see :attr:`precession_per_period`).
        """
        shape, (_, _, _, _, theta) = self._eval(t)
        return theta.reshape(shape)
