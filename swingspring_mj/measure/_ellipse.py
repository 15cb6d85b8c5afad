"""The instantaneous ellipse of the horizontal motion (Holm & Lynch, section 5.4).

With the envelope convention ``x = Re[a e^{i w t}] = |a| cos(w t + alpha)``,
``y = Re[b e^{i w t}] = |b| cos(w t + beta)`` and ``a, b`` frozen over one fast period, the
horizontal motion traces the central ellipse (paper eq. InstEll)

    P x^2 + 2 Q x y + R y^2 = S,   P = |b|^2,  Q = -|ab| cos(alpha - beta),  R = |a|^2,  S = J^2,

with ``J = Im{a b*}``. Equivalently it is the image of the unit circle under the real 2x2 matrix

    M = [[Re a, Im a],
         [Re b, Im b]],     (x, y) = M (cos w t, -sin w t),

so its semi-axes are the singular values of ``M`` and its covariance-like matrix is

    C = M M^T = [[|a|^2, Re(a b*)], [Re(a b*), |b|^2]] = J^2 [[P, Q], [Q, R]]^{-1}.

This module works with ``C`` directly, which needs no division by ``J`` and so also covers the
degenerate ``J = 0`` case (a line segment, planar swing):

* azimuth of the **major** axis, measured from +x towards +y (paper eq. ElAzimuth, on the branch
  that selects the major axis)::

      theta = 1/2 atan2(2 Re(a b*), |a|^2 - |b|^2)  in (-pi/2, pi/2],

  i.e. ``tan 2 theta = 2Q/(P - R) = 2|ab| cos(alpha - beta) / (|a|^2 - |b|^2)`` as in the paper;
* semi-major axis ``A1 = sqrt(lambda_max(C))`` and semi-minor axis ``A2 = |J| / A1`` (since
  ``det C = J^2``; this is free of the cancellation in ``lambda_min``). These equal the paper's
  eq. SemiAxes ``A1 = J / sqrt(P cos^2 theta + Q sin 2 theta + R sin^2 theta)`` (and ``A2``
  likewise) for ``J != 0``;
* area ``pi A1 A2 = pi |J|``, squared eccentricity ``e^2 = 1 - (A2/A1)^2``.

Sense of traversal: ``J > 0`` is counter-clockwise (from +x towards +y), the same sign as the
angular momentum ``x ydot - y xdot``.

Circular motion (``|a| = |b|``, ``Re(a b*) = 0``): the azimuth is undefined. When the ellipse
is a circle to within rounding (``hypot((|a|^2 - |b|^2)/2, Re ab*) <= 16 eps (|a|^2 + |b|^2)``,
i.e. ``e2`` below about 1e-13) ``azimuth_rad = 0`` is returned, with ``e2 ~ 0``; nearly
circular ellipses get the (ill-conditioned) atan2 value. Callers should judge an azimuth by
``e2``: it is meaningful only where ``e2`` is not small. A motionless point (``a = b = 0``)
gives ``A1 = A2 = 0``, ``e2 = 0``, ``azimuth_rad = 0``.

All angles are in radians unless a name ends in ``_deg``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swingspring_mj.core._errors import InputError

#: Relative size of ``lambda_max - lambda_min`` (vs ``|a|^2 + |b|^2``) below which the ellipse
#: is a circle to within rounding (``e2 < ~1e-13``) and its azimuth is reported as 0.
_CIRCLE_RTOL = 16 * np.finfo(float).eps

__all__ = [
    "InstantaneousEllipse",
    "ellipse_from_state",
    "instantaneous_ellipse",
    "squared_eccentricity",
    "unwrap_azimuth",
    "wrap_azimuth",
]


@dataclass(frozen=True, eq=False)
class InstantaneousEllipse:
    """The instantaneous ellipse of the horizontal motion at each sample.

    All arrays have the broadcast shape of the input envelopes, ``(n,)`` for a series.

    Attributes
    ----------
    azimuth_rad : ndarray
        Angle of the major axis from +x towards +y, rad, in ``(-pi/2, pi/2]`` (defined modulo
        pi; use :func:`unwrap_azimuth` for a continuous series). 0 for a circle (to within
        rounding).
    semi_major : ndarray
        Semi-major axis ``A1`` (paper eq. SemiAxes), m.
    semi_minor : ndarray
        Semi-minor axis ``A2 >= 0``, m; 0 for planar motion (``J = 0``).
    J : ndarray
        Angular-momentum invariant ``Im{a b*}``, m^2 (sign gives the sense of traversal).
    P, Q, R, S : ndarray
        Coefficients of paper eq. InstEll, ``P x^2 + 2 Q x y + R y^2 = S``: ``P = |b|^2``,
        ``Q = -|ab| cos(alpha - beta)``, ``R = |a|^2`` (m^2) and ``S = J^2`` (m^4).
    """

    azimuth_rad: NDArray[np.float64]
    semi_major: NDArray[np.float64]
    semi_minor: NDArray[np.float64]
    J: NDArray[np.float64]
    P: NDArray[np.float64]
    Q: NDArray[np.float64]
    R: NDArray[np.float64]
    S: NDArray[np.float64]

    @property
    def azimuth_deg(self) -> NDArray[np.float64]:
        """Azimuth of the major axis, degrees, in ``(-90, 90]``."""
        return np.degrees(self.azimuth_rad)

    @property
    def e2(self) -> NDArray[np.float64]:
        """Squared eccentricity ``1 - (A2/A1)^2`` (paper Fig. 9); 0 for circles and points."""
        return squared_eccentricity(self.semi_major, self.semi_minor)

    @property
    def eccentricity(self) -> NDArray[np.float64]:
        """Eccentricity ``sqrt(e2)``, dimensionless."""
        return np.sqrt(self.e2)

    @property
    def area(self) -> NDArray[np.float64]:
        """Area ``pi A1 A2`` (``= pi |J|``), m^2."""
        return np.pi * self.semi_major * self.semi_minor


def squared_eccentricity(semi_major: ArrayLike, semi_minor: ArrayLike) -> NDArray[np.float64]:
    """``e^2 = 1 - (semi_minor / semi_major)^2``; 0 where the ellipse is a point."""
    semi_major = np.asarray(semi_major, dtype=float)
    ratio = np.divide(semi_minor, semi_major, out=np.ones_like(semi_major), where=semi_major > 0)
    return 1.0 - ratio**2


def instantaneous_ellipse(a: ArrayLike, b: ArrayLike) -> InstantaneousEllipse:
    """Instantaneous ellipse of the envelopes ``a, b`` (paper eqs. InstEll, ElAzimuth, SemiAxes).

    Parameters
    ----------
    a, b : array_like of complex, broadcastable, e.g. shape (n,)
        Horizontal envelopes, m, with ``x = Re[a e^{i w t}]``, ``y = Re[b e^{i w t}]``. Any
        common unit phase factor (such as ``e^{i w t}``) leaves the ellipse unchanged.

    Returns
    -------
    InstantaneousEllipse

    Raises
    ------
    SwingSpringError
        If ``a`` or ``b`` contain non-finite values.
    """
    a = np.asarray(a, dtype=complex)
    b = np.asarray(b, dtype=complex)
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise InputError(
            "the envelopes a, b passed to instantaneous_ellipse contain NaN or inf; only finite "
            "values are allowed: check the engine run that produced them (divergence?)"
        )
    a, b = np.broadcast_arrays(a, b)
    aa = np.abs(a) ** 2  # R
    bb = np.abs(b) ** 2  # P
    ab = a * np.conj(b)
    cross = np.real(ab)  # |ab| cos(alpha - beta) = -Q
    J = np.imag(ab)
    half_diff = 0.5 * (aa - bb)
    # Eigenvalues of C = [[|a|^2, Re ab*], [Re ab*, |b|^2]]: the largest is A1^2.
    lam_max = 0.5 * (aa + bb) + np.hypot(half_diff, cross)
    semi_major = np.sqrt(lam_max)
    # det C = J^2, so A2 = |J| / A1 exactly (no cancellation, no division by J).
    semi_minor = np.divide(
        np.abs(J), semi_major, out=np.zeros_like(semi_major), where=semi_major > 0
    )
    # Rounding can push A2 a hair above A1 for circles; keep the ordering.
    semi_minor = np.minimum(semi_minor, semi_major)
    # Major-axis branch: the eigenvector of C for lam_max has angle 1/2 atan2(2 C01, C00 - C11).
    azimuth = 0.5 * np.arctan2(2.0 * cross, aa - bb)
    # A circle to within rounding has no axis: report 0 rather than the angle of rounding noise.
    circle = np.hypot(half_diff, cross) <= _CIRCLE_RTOL * (aa + bb)
    azimuth = np.where(circle, 0.0, azimuth)
    return InstantaneousEllipse(
        azimuth_rad=azimuth,
        semi_major=semi_major,
        semi_minor=semi_minor,
        J=J,
        P=bb,
        Q=-cross,
        R=aa,
        S=J**2,
    )


def ellipse_from_state(
    x: ArrayLike, y: ArrayLike, vx: ArrayLike, vy: ArrayLike, omega_R: float
) -> InstantaneousEllipse:
    """Osculating ellipse of a sampled state, for engines that carry no envelopes.

    Uses ``a e^{i w t} = x - i vx / w`` and ``b e^{i w t} = y - i vy / w`` (the envelopes up to
    a common phase factor, which the ellipse does not depend on). For the modulation engines
    this is the instantaneous ellipse exactly; for the full nonlinear motion it is the ellipse
    of the linear pendulum through the current state, which wobbles at the fast frequencies.

    Parameters
    ----------
    x, y : array_like, shape (n,)
        Horizontal position, m.
    vx, vy : array_like, shape (n,)
        Horizontal velocity, m/s.
    omega_R : float
        Pendular frequency, rad/s.

    Returns
    -------
    InstantaneousEllipse
    """
    w = float(omega_R)
    if not np.isfinite(w) or w <= 0.0:
        raise InputError(
            f"omega_R = {omega_R!r} rad/s is not allowed: it must be positive and finite "
            "(use SpringParams.omega_R)"
        )
    a = np.asarray(x, dtype=float) - 1j * np.asarray(vx, dtype=float) / w
    b = np.asarray(y, dtype=float) - 1j * np.asarray(vy, dtype=float) / w
    return instantaneous_ellipse(a, b)


def wrap_azimuth(theta: ArrayLike) -> NDArray[np.float64]:
    """Reduce an azimuth (rad), defined modulo pi, to ``[-pi/2, pi/2)``."""
    theta = np.asarray(theta, dtype=float)
    return (theta + 0.5 * np.pi) % np.pi - 0.5 * np.pi


def unwrap_azimuth(theta: ArrayLike) -> NDArray[np.float64]:
    """Unwrap an azimuth series defined modulo pi (180 degrees) into a continuous one.

    Between consecutive samples the change is taken as the representative in
    ``[-pi/2, pi/2)``, so the sampling must resolve the rotation (less than 90 degrees between
    samples). The first sample is kept as it is.

    Parameters
    ----------
    theta : array_like, shape (n,)
        Azimuth, rad, any branch.

    Returns
    -------
    ndarray, shape (n,)
        Continuous azimuth, rad, equal to ``theta`` modulo pi.
    """
    theta = np.asarray(theta, dtype=float)
    if theta.ndim != 1:
        raise InputError(
            f"unwrap_azimuth needs a 1-D series; got shape {theta.shape}: pass one series, "
            "or apply it along each row"
        )
    if theta.size == 0:
        return theta.copy()
    if not np.all(np.isfinite(theta)):
        raise InputError(
            "the azimuth series passed to unwrap_azimuth contains NaN or inf; only finite "
            "values can be unwrapped: bridge or drop the bad samples first"
        )
    return np.unwrap(theta, period=np.pi)
