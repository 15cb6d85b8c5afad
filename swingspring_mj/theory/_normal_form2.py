"""Second-order modulation theory of the swinging spring: the ``modulation2`` engine.

The normal form (derived with sympy in :mod:`._derive_normal_form2`, coefficients generated into
:mod:`._normal_form2_coefficients`) is, per unit mass, in three-wave variables
``A = (a + i b)/2``, ``B = (a - i b)/2``, ``C = c`` (envelopes in m, rotating frame
``x ~ Re[a e^{i omega_R t}]``, ``z ~ Re[c e^{2 i omega_R t}]``)::

    K = omega_R sigma X + k3 (A B C* + c.c.) + f(u, v, X),    u = |A|^2, v = |B|^2, X = |C|^2,
    f = d_AA (u^2 + v^2) + d_AB u v + d_AC (u + v) X + d_CC X^2,

with brackets ``{A, A*} = {B, B*} = {C, C*} = i/omega_R``. Physical time (seconds) throughout::

    A' = (i/omega_R) [k3 B* C + f_u A],
    B' = (i/omega_R) [k3 A* C + f_v B],
    C' = (i/omega_R) [k3 A B + (omega_R sigma + f_X) C].

``k3 = -kappa omega_R`` gives back the first-order equations (2.8)-(2.10); the ``d`` terms are the
self- and cross-frequency shifts of second order (the quartic potential and the cubic terms'
own second-order effect, including the mean stretch of the spring under the swing).
Conserved: ``N = |a|^2 + |b|^2 + 4|c|^2``, ``J = Im(a b*) = u - v`` and ``K`` itself.

The normal-form variables are not the paper's envelopes of the physical state: the
near-identity map ``zeta_phys = zeta' + {zeta', W3}`` (first order in the generator ``W3``, the
order the theory needs) relates them, in the full (non-rotating) variables
``a = x - i v_x/omega_R``, ``b = y - i v_y/omega_R``,
``c = sqrt(omega_Z/(2 omega_R)) (z - i v_z/omega_Z)`` (at resonance ``c = z - i v_z/(2 omega_R)``).
The engine maps the physical initial state to normal-form variables (inverting the map by
fixed-point iteration, so the round trip is exact to rounding), integrates, and maps back at
every sample. The reconstructed ``z`` carries the mean stretch ``~ (x^2 + y^2)`` and the
second harmonics of the swing.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._params import PAPER_PARAMS, SpringParams
from swingspring_mj.core._physics import full_energy
from swingspring_mj.core._sampling import DEFAULT_SAMPLE_DT, Sampling
from swingspring_mj.core._state import PAPER_STATE, InitialState
from swingspring_mj.core._trajectory import Trajectory

from ._normal_form2_coefficients import W3_TERMS, normal_form_coefficients
from ._normal_form_parts import _GL64, _gauss_graded, _padd, _pval, full_variables

__all__ = [
    "ENGINE_NAME",
    "NormalForm2",
    "SecondOrderPrediction",
    "conserved_quantities",
    "first_order_prediction",
    "from_normal_form",
    "full_variables",
    "modulation2_derivatives",
    "normal_form",
    "second_order_prediction",
    "simulate_modulation2",
    "state_from_full",
    "theory_domain",
    "to_normal_form",
]

ENGINE_NAME = "modulation2"
MODULATION2_RTOL = 1e-13
# envelopes ~1e-2 m; 1e-17 m absolute keeps the invariants' relative error ~1e-13 (as modulation)
MODULATION2_ATOL = 1e-17
ENERGY_KIND = "full energy of the reconstructed motion relative to the resting state"


@dataclass(frozen=True)
class NormalForm2:
    """The normal-form coefficients for one set of parameters (per unit mass, SI units).

    ``k3`` (1/(m s^2)) couples the three waves, ``d_AA, d_AB, d_AC, d_CC`` (1/(m^2 s^2)) are the
    quartic frequency-shift coefficients, ``sigma = omega_Z - 2 omega_R`` (rad/s) the detuning,
    ``w3`` the generator's monomials ``(powers of (a, a*, b, b*, c, c*), coefficient)``.
    """

    omega_R: float
    omega_Z: float
    sigma: float
    k3: float
    d_AA: float
    d_AB: float
    d_AC: float
    d_CC: float
    w3: tuple[tuple[tuple[int, ...], complex], ...]
    first_order: bool = False

    @property
    def z_scale(self) -> float:
        """``z = z_scale Re c``: ``sqrt(2 omega_R / omega_Z)`` (1 at resonance)."""
        return math.sqrt(2.0 * self.omega_R / self.omega_Z)

    def truncated(self) -> NormalForm2:
        """The first-order theory in the same variables: no shifts, identity map."""
        return NormalForm2(
            self.omega_R,
            self.omega_Z,
            self.sigma,
            self.k3,
            0.0,
            0.0,
            0.0,
            0.0,
            (),
            True,
        )


_CACHE: dict[tuple[float, float, float, float], NormalForm2] = {}


def normal_form(params: SpringParams) -> NormalForm2:
    """The :class:`NormalForm2` of ``params`` (cached)."""
    key = (params.m, params.l, params.g, params.k)
    nf = _CACHE.get(key)
    if nf is None:
        wR, wZ = params.omega_R, params.omega_Z
        try:
            co = normal_form_coefficients(*key)
            w3 = tuple((tuple(p), complex(fn(wR, wZ, params.l))) for p, fn in W3_TERMS)
        except (OverflowError, ZeroDivisionError):  # powers of the frequencies up to the 7th
            from swingspring_mj.core._errors import InputError

            raise InputError(
                f"the second-order normal form of m = {params.m:g} kg, l = {params.l:g} m, g = "
                f"{params.g:g} m/s^2, k = {params.k:g} N/m (omega_R = {wR:.3g}, omega_Z = "
                f"{wZ:.3g} rad/s) is beyond the range of floating point; give values nearer to "
                "1 in SI units",
                parameter="m",
            ) from None
        nf = NormalForm2(
            omega_R=wR,
            omega_Z=wZ,
            sigma=wZ - 2.0 * wR,
            k3=float(co["k3"]),
            d_AA=float(co["d_AA"]),
            d_AB=float(co["d_AB"]),
            d_AC=float(co["d_AC"]),
            d_CC=float(co["d_CC"]),
            w3=w3,
        )
        _CACHE[key] = nf
    return nf


# ----------------------------------------------------------------------------- the map
def state_from_full(zeta: ArrayLike, params: SpringParams) -> tuple[NDArray, NDArray]:
    """Inverse of :func:`full_variables`: positions (m) and velocities (m/s), (..., 3) each."""
    zeta = np.asarray(zeta, dtype=complex)
    wR, wZ = params.omega_R, params.omega_Z
    s = math.sqrt(2.0 * wR / wZ)
    pos = np.stack([zeta[..., 0].real, zeta[..., 1].real, s * zeta[..., 2].real], axis=-1)
    vel = np.stack(
        [
            -wR * zeta[..., 0].imag,
            -wR * zeta[..., 1].imag,
            -math.sqrt(2.0 * wR * wZ) * zeta[..., 2].imag,
        ],
        axis=-1,
    )
    return pos, vel


def _bracket_w3(zeta: NDArray, nf: NormalForm2) -> NDArray:
    """``{zeta_j, W3}`` at ``zeta`` (..., 3): ``(2i/omega_R) dW/da*``, ... ``(i/omega_R) dW/dc*``.

    Hand-differentiated monomials of :data:`W3_TERMS` (the generated generator)."""
    out = np.zeros(zeta.shape, dtype=complex)
    if not nf.w3:
        return out
    vals = (
        zeta[..., 0],
        np.conj(zeta[..., 0]),
        zeta[..., 1],
        np.conj(zeta[..., 1]),
        zeta[..., 2],
        np.conj(zeta[..., 2]),
    )
    nu = (nf.omega_R, nf.omega_R, 2.0 * nf.omega_R)
    for powers, coef in nf.w3:
        for j in range(3):
            q = powers[2 * j + 1]  # power of the conjugate variable
            if q == 0:
                continue
            term = coef * q
            for idx, e in enumerate(powers):
                e_eff = e - 1 if idx == 2 * j + 1 else e
                if e_eff:
                    term = term * vals[idx] ** e_eff
            out[..., j] += 2j / nu[j] * term
    return out


def from_normal_form(zeta_nf: ArrayLike, params: SpringParams) -> NDArray:
    """Physical full variables from normal-form ones: ``zeta' + {zeta', W3}``, (..., 3)."""
    zeta_nf = np.asarray(zeta_nf, dtype=complex)
    return zeta_nf + _bracket_w3(zeta_nf, normal_form(params))


def to_normal_form(zeta: ArrayLike, params: SpringParams, *, iterations: int = 60) -> NDArray:
    """Normal-form full variables of physical ones: the exact inverse of :func:`from_normal_form`.

    Fixed-point iteration ``zeta' <- zeta - {zeta', W3}``; each pass gains a factor of the
    relative amplitude (~1e-2 at the paper's state), so a few passes reach rounding.
    """
    zeta = np.asarray(zeta, dtype=complex)
    nf = normal_form(params)
    out = zeta.copy()
    scale = float(np.max(np.abs(zeta), initial=0.0))
    tol = 2.0 * np.finfo(float).eps * max(scale, 1e-300)
    change = 0.0
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging pass is refused below
        for _ in range(iterations):
            new = zeta - _bracket_w3(out, nf)
            change = float(np.max(np.abs(new - out), initial=0.0))
            done = change <= tol
            out = new
            if done:
                break
    # Beyond the theory's domain (relative amplitude ~1) the passes diverge instead of
    # shrinking; a last change above sqrt(eps) of the amplitude is no inverse.
    if not (np.all(np.isfinite(out)) and change <= math.sqrt(np.finfo(float).eps) * scale):
        raise InputError(
            f"the state's envelope amplitude {scale:.3g} m (relative {scale / params.l:.3g} of "
            f"the length {params.l:g} m) is beyond the second-order normal form's domain: the "
            "near-identity map does not invert there; give a smaller amplitude (below ~0.1 of "
            "the length) or use the exact engine",
            parameter="state",
        )
    return out


# ----------------------------------------------------------------------------- equations
def _threewave(env: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    a, b, c = env[..., 0], env[..., 1], env[..., 2]
    return 0.5 * (a + 1j * b), 0.5 * (a - 1j * b), c


def _shifts(nf: NormalForm2, u, v, X):
    fu = 2.0 * nf.d_AA * u + nf.d_AB * v + nf.d_AC * X
    fv = 2.0 * nf.d_AA * v + nf.d_AB * u + nf.d_AC * X
    fX = nf.d_AC * (u + v) + 2.0 * nf.d_CC * X
    return fu, fv, fX


def modulation2_derivatives(
    env: ArrayLike, params: SpringParams, *, first_order: bool = False
) -> NDArray:
    """``(a', b', c')`` (m/s) of the second-order envelope equations, rotating frame; (..., 3)."""
    env = np.asarray(env, dtype=complex)
    nf = normal_form(params)
    if first_order:
        nf = nf.truncated()
    A, B, C = _threewave(env)
    u, v, X = np.abs(A) ** 2, np.abs(B) ** 2, np.abs(C) ** 2
    fu, fv, fX = _shifts(nf, u, v, X)
    iw = 1j / nf.omega_R
    dA = iw * (nf.k3 * np.conj(B) * C + fu * A)
    dB = iw * (nf.k3 * np.conj(A) * C + fv * B)
    dC = iw * (nf.k3 * A * B + (nf.omega_R * nf.sigma + fX) * C)
    return np.stack([dA + dB, 1j * (dB - dA), dC], axis=-1)


def conserved_quantities(env: ArrayLike, params: SpringParams) -> dict[str, NDArray]:
    """``N`` (m^2), ``J`` (m^2) and the normal-form energy ``K`` (m^2/s^2, per unit mass) of
    normal-form envelopes ``env`` (..., 3), rotating frame."""
    env = np.asarray(env, dtype=complex)
    nf = normal_form(params)
    A, B, C = _threewave(env)
    u, v, X = np.abs(A) ** 2, np.abs(B) ** 2, np.abs(C) ** 2
    K = (
        nf.omega_R * nf.sigma * X
        + 2.0 * nf.k3 * np.real(A * B * np.conj(C))
        + nf.d_AA * (u * u + v * v)
        + nf.d_AB * u * v
        + nf.d_AC * (u + v) * X
        + nf.d_CC * X * X
    )
    a, b, c = env[..., 0], env[..., 1], env[..., 2]
    N = np.abs(a) ** 2 + np.abs(b) ** 2 + 4.0 * np.abs(c) ** 2
    J = np.imag(a * np.conj(b))
    return {"N": N, "J": J, "K": K}


def _rhs(nf: NormalForm2):
    iw = 1j / nf.omega_R
    k3, dAA, dAB, dAC, dCC = nf.k3, nf.d_AA, nf.d_AB, nf.d_AC, nf.d_CC
    wsig = nf.omega_R * nf.sigma

    def rhs(_t: float, y: NDArray) -> NDArray:
        # y = (Re A, Im A, Re B, Im B, Re C, Im C); physical time, s
        A = complex(y[0], y[1])
        B = complex(y[2], y[3])
        C = complex(y[4], y[5])
        u = A.real * A.real + A.imag * A.imag
        v = B.real * B.real + B.imag * B.imag
        X = C.real * C.real + C.imag * C.imag
        dA = iw * (k3 * B.conjugate() * C + (2.0 * dAA * u + dAB * v + dAC * X) * A)
        dB = iw * (k3 * A.conjugate() * C + (2.0 * dAA * v + dAB * u + dAC * X) * B)
        dC = iw * (k3 * A * B + (wsig + dAC * (u + v) + 2.0 * dCC * X) * C)
        return np.array([dA.real, dA.imag, dB.real, dB.imag, dC.real, dC.imag])

    return rhs


def initial_envelopes(
    state: InitialState, params: SpringParams, *, first_order: bool = False
) -> NDArray:
    """Normal-form envelopes ``(a, b, c)`` (m) at ``t = 0`` of a physical state, shape (3,).

    ``first_order=True`` skips the near-identity map (the first-order theory's envelopes).
    """
    zeta = full_variables(state.pos, state.vel, params)
    return zeta if first_order else to_normal_form(zeta, params)


def integrate_envelopes2(
    env0: ArrayLike,
    t: NDArray,
    params: SpringParams,
    *,
    rtol: float = MODULATION2_RTOL,
    atol: float = MODULATION2_ATOL,
    first_order: bool = False,
) -> NDArray:
    """Normal-form envelopes at the times ``t`` (s) from ``env0`` at ``t[0]``; complex (n, 3)."""
    # scipy's integrators only here: the reduced solution (the theory lines) is quadrature
    from swingspring_mj.core._ode import integrate, max_evaluations

    nf = normal_form(params)
    if first_order:
        nf = nf.truncated()
    A, B, C = _threewave(np.asarray(env0, dtype=complex))
    y0 = np.array([A.real, A.imag, B.real, B.imag, C.real, C.imag], dtype=float)
    y = integrate(
        _rhs(nf),
        y0,
        t,
        rtol=rtol,
        atol=atol,
        max_evaluations=max_evaluations(t.shape[0]),
        what="the second-order modulation eqs",
    )
    A, B, C = y[:, 0] + 1j * y[:, 1], y[:, 2] + 1j * y[:, 3], y[:, 4] + 1j * y[:, 5]
    return np.stack([A + B, -1j * (A - B), C], axis=-1)


def reconstruct2(
    env: ArrayLike, t: ArrayLike, params: SpringParams, *, first_order: bool = False
) -> tuple[NDArray, NDArray]:
    """Physical positions (m) and velocities (m/s), (n, 3), from normal-form envelopes."""
    env = np.asarray(env, dtype=complex)
    t = np.asarray(t, dtype=float)
    wR = params.omega_R
    phase = np.exp(1j * np.outer(t, [wR, wR, 2.0 * wR]))
    zeta_nf = env * phase
    zeta = zeta_nf if first_order else from_normal_form(zeta_nf, params)
    return state_from_full(zeta, params)


def simulate_modulation2(
    state: InitialState = PAPER_STATE,
    params: SpringParams = PAPER_PARAMS,
    *,
    duration: float,
    sample_dt: float = DEFAULT_SAMPLE_DT,
    rtol: float = MODULATION2_RTOL,
    atol: float = MODULATION2_ATOL,
) -> Trajectory:
    """Integrate the second-order modulation equations and reconstruct the motion.

    The physical initial state is mapped to normal-form variables, the envelope equations are
    integrated (DOP853, physical time) and every sample is mapped back to ``x, y, z``. The
    trajectory's ``envelopes`` are the **normal-form** envelopes (rotating frame), whose
    ``N``, ``J`` and ``K`` (:func:`conserved_quantities`) are conserved to rounding.
    """
    state.check_for(params)
    sampling = Sampling.make(duration, sample_dt)
    t = sampling.times
    env0 = initial_envelopes(state, params)
    import warnings

    from ._domain import TheoryDomainWarning

    for text in theory_domain(state, params).warnings:  # the bounds of the second order
        warnings.warn(f"modulation2: {text}", TheoryDomainWarning, stacklevel=2)
    env = integrate_envelopes2(env0, t, params, rtol=rtol, atol=atol)
    pos, vel = reconstruct2(env, t, params)
    # the first sample is the given state to rounding (the map is inverted exactly)
    settings = {
        "sample_dt": sampling.sample_dt,
        "method": "DOP853",
        "rtol": rtol,
        "atol": atol,
        "detuning_rad_s": params.omega_Z - 2.0 * params.omega_R,
        "envelopes": "normal-form (second order), rotating frame",
    }
    return Trajectory(
        t=t,
        pos=pos,
        vel=vel,
        energy=full_energy(pos, vel, params),
        angular_momentum=params.m * (pos[:, 0] * vel[:, 1] - pos[:, 1] * vel[:, 0]),
        engine=ENGINE_NAME,
        params=params,
        initial_state=state,
        settings=settings,
        envelopes=env,
        energy_kind=ENERGY_KIND,
    )


# ----------------------------------------------------------------------------- reduction
@dataclass(frozen=True)
class SecondOrderPrediction:
    """Reduced solution of the (second- or first-order) normal form.

    Attributes
    ----------
    modulation_period_s : float
        Period of ``|c|^2`` (s); ``inf`` at a relative equilibrium.
    precession_per_cycle_deg : float
        Change of ``theta = (arg A - arg B)/2`` over one period, deg.
    X_range : tuple of float
        Turning values of ``|c|^2`` (m^2).
    N, J, K : float
        The conserved quantities of the normal-form initial state.
    order : int
        1 or 2.
    precession_error_deg, modulation_period_error_s : float
        Estimated ``|this order - exact|`` (deg, s) from the size of the neglected terms
        (:mod:`._domain`); NaN when not computed (``domain=False``), inf without a period.
    domain_warnings : tuple of str
        The bounds of the theory's domain the state is past (amplitude, detuning, nearness
        to a separatrix), each with its numbers; also issued as
        :class:`~swingspring_mj.theory.TheoryDomainWarning`.
    """

    modulation_period_s: float
    precession_per_cycle_deg: float
    X_range: tuple[float, float]
    N: float
    J: float
    K: float
    order: int
    precession_error_deg: float = math.nan
    modulation_period_error_s: float = math.nan
    domain_warnings: tuple[str, ...] = ()


def _reduce(env0: NDArray, nf: NormalForm2, order: int) -> SecondOrderPrediction:
    A, B, C = _threewave(env0)
    u0, v0, X0 = abs(A) ** 2, abs(B) ** 2, abs(C) ** 2
    J = float(u0 - v0)
    S = float(u0 + v0 + 2.0 * X0)
    h0 = float(np.real(A * B * np.conj(C)))
    # polynomials in X (coefficients lowest degree first)
    u = np.array([0.5 * (S + J), -1.0])  # |A|^2
    v = np.array([0.5 * (S - J), -1.0])  # |B|^2
    Xp = np.array([0.0, 1.0])
    uv = np.convolve(u, v)
    f = _padd(
        nf.d_AA * (np.convolve(u, u) + np.convolve(v, v)),
        nf.d_AB * uv,
        nf.d_AC * np.convolve(u + v, Xp),
        np.array([0.0, 0.0, nf.d_CC]),
    )
    K = nf.omega_R * nf.sigma * X0 + 2.0 * nf.k3 * h0 + float(_pval(f, X0))
    # Re(A B C*) as a function of X, from K = omega_R sigma X + 2 k3 h + f
    h = _padd(np.array([K, -nf.omega_R * nf.sigma]), -f) / (2.0 * nf.k3)
    Q = _padd(np.convolve(uv, Xp), -np.convolve(h, h))  # (omega_R X' / (2 k3))^2
    N = 2.0 * S
    scale = max(S, 1e-300)
    q = np.trim_zeros(Q, "b")
    roots = np.roots(q[::-1])
    real = np.sort(roots[np.abs(roots.imag) <= 1e-9 * scale].real)
    Xmax = 0.5 * (S - abs(J))
    # the interval of Q >= 0 holding X0 (X0 may sit on a turning point)
    X1, X2 = None, None
    tol = 1e-9 * scale
    for lo, hi in itertools.pairwise(real):
        if lo - tol <= X0 <= hi + tol and _pval(Q, 0.5 * (lo + hi)) > 0.0:
            X1, X2 = float(max(lo, 0.0)), float(min(hi, Xmax))
            break
    if X1 is None or X2 - X1 <= 1e-12 * scale:
        # a relative equilibrium (steady swing or bounce): no modulation
        return SecondOrderPrediction(math.inf, math.nan, (X0, X0), N, J, float(K), order)
    # a (near-)double root at a turning point is a separatrix (e.g. the pure bounce, the
    # planar swing with H = J = 0): the approach takes infinitely long. Rounding splits such
    # a root by ~sqrt(eps) of the scale, so two roots within 1e-6 of the scale count as one.
    for e in (X1, X2):
        if np.count_nonzero(np.abs(roots - e) < 1e-6 * scale) >= 2:
            return SecondOrderPrediction(math.inf, math.nan, (X1, X2), N, J, float(K), order)
    # Q = (X - X1)(X2 - X) R(X); X = X1 + (X2 - X1)(1 - cos psi)/2 removes the endpoints
    R = np.polydiv(q[::-1], np.array([-1.0, X1 + X2, -X1 * X2]))[0][::-1]
    coef = nf.omega_R / abs(nf.k3)
    x, w = _GL64
    psi = 0.5 * math.pi * (x + 1.0)
    Xs = X1 + 0.5 * (X2 - X1) * (1.0 - np.cos(psi))
    period = coef * 0.5 * math.pi * float(np.sum(w / np.sqrt(_pval(R, Xs))))
    shift = 2.0 * nf.d_AA - nf.d_AB

    def integrand(dpsi: NDArray) -> NDArray:
        # dpsi = pi - psi: distance from the top X2, where |A|^2 or |B|^2 is smallest
        Xq = X2 - 0.5 * (X2 - X1) * (1.0 - np.cos(dpsi))
        rate = J / (2.0 * nf.omega_R) * (-nf.k3 * _pval(h, Xq) / _pval(uv, Xq) + shift)
        return rate / np.sqrt(_pval(R, Xq))  # d theta/dt (rad/s) times dt/dpsi, up to coef

    umin = min(float(_pval(u, X2)), float(_pval(v, X2)))
    finest = min(1.0, math.sqrt(max(umin, 1e-300) / scale)) * 1e-3
    # At H = 0 a turning point has |A|^2 |B|^2 = 0 and Re(A B C*) = 0: the nodes nearest it
    # can round to 0/0. The step is then NaN (H = 0 is reported as its limit elsewhere); numpy
    # is kept from printing its own warning about it to the user.
    with np.errstate(invalid="ignore", divide="ignore"):
        theta = coef * _gauss_graded(integrand, math.pi, finest) if J != 0.0 else 0.0
    return SecondOrderPrediction(period, math.degrees(theta), (X1, X2), N, J, float(K), order)


#: Relative change of the normal-form envelopes in the sensitivity's finite differences.
_SENSITIVITY_DELTA = 1e-4


def _sensitivity(env0, nf, p2) -> tuple[float, float]:
    """RMS over six real directions of ``d step / d ln zeta`` (deg) and ``d T / d ln zeta``
    (s): finite differences of the reduced quadrature at a relative change
    :data:`_SENSITIVITY_DELTA`."""
    delta = _SENSITIVITY_DELTA
    scale = float(np.sqrt(np.sum(np.abs(env0) ** 2)))
    d_step, d_period = [], []
    for j in range(3):
        for unit in (1.0, 1j):
            env = np.array(env0, dtype=complex)
            env[j] += delta * scale * unit
            with np.errstate(all="ignore"):  # a neighbour beyond a turning point: inf, below
                q = _reduce(env, nf, 2)
            d_step.append((q.precession_per_cycle_deg - p2.precession_per_cycle_deg) / delta)
            d_period.append((q.modulation_period_s - p2.modulation_period_s) / delta)
    with np.errstate(invalid="ignore", over="ignore"):
        s_step = float(np.sqrt(np.mean(np.square(d_step))))
        s_period = float(np.sqrt(np.mean(np.square(d_period))))
    return (
        s_step if math.isfinite(s_step) else math.inf,
        s_period if math.isfinite(s_period) else math.inf,
    )


def theory_domain(state: InitialState, params: SpringParams, p2=None, p1=None):
    """The error estimates and domain warnings of the theory at ``state`` on ``params``
    (:mod:`swingspring_mj.theory._domain`).

    Parameters
    ----------
    state : InitialState
        Physical initial state (paper coordinates).
    params : SpringParams
        The point-mass spring.
    p2, p1 : SecondOrderPrediction, optional
        The second- and first-order reductions if already computed (without their domain).

    Returns
    -------
    TheoryDomain
    """
    from ._domain import assess

    nf = normal_form(params)
    env0 = initial_envelopes(state, params)
    if p2 is None:
        p2 = _reduce(env0, nf, 2)
    if p1 is None:
        p1 = _reduce(initial_envelopes(state, params, first_order=True), nf.truncated(), 1)
    finite = math.isfinite(p2.modulation_period_s) and math.isfinite(p2.precession_per_cycle_deg)
    s_step, s_period = _sensitivity(env0, nf, p2) if finite else (math.inf, math.inf)
    p3 = None
    if finite:
        from ._normal_form3 import third_order_prediction

        try:
            with np.errstate(all="ignore"):  # no third order: the size estimate alone
                p3 = third_order_prediction(state, params)
        except (ValueError, ArithmeticError, np.linalg.LinAlgError):
            p3 = None
    return assess(params, p2, p1, s_step, s_period, p3)


def _with_domain(
    p: SecondOrderPrediction, state: InitialState, params: SpringParams, p2, p1
) -> SecondOrderPrediction:
    """``p`` with its error estimate and domain warnings (issued, one per bound)."""
    import warnings

    from ._domain import TheoryDomainWarning

    dom = theory_domain(state, params, p2=p2, p1=p1)
    first = p.order == 1
    for text in dom.warnings:
        warnings.warn(
            f"{'first' if first else 'second'}-order theory: {text}",
            TheoryDomainWarning,
            stacklevel=3,
        )
    return dataclasses.replace(
        p,
        precession_error_deg=dom.first_order_precession_error_deg
        if first
        else dom.precession_error_deg,
        modulation_period_error_s=dom.first_order_modulation_period_error_s
        if first
        else dom.modulation_period_error_s,
        domain_warnings=dom.warnings,
    )


def second_order_prediction(
    state: InitialState = PAPER_STATE,
    params: SpringParams = PAPER_PARAMS,
    *,
    domain: bool = True,
) -> SecondOrderPrediction:
    """Modulation period and precession per cycle of the second-order theory, by quadrature.

    The physical state is mapped to the normal form; with ``N``, ``J`` and ``K`` fixed the motion
    reduces to one degree of freedom in ``X = |C|^2``:
    ``(omega_R X' / (2 k3))^2 = u v X - h(X)^2`` (a quartic, ``h = Re(A B C*)`` quadratic in
    ``X`` through the shifts) and ``theta' = J (-k3 h/(u v) + 2 d_AA - d_AB) / (2 omega_R)``.

    With ``domain`` (default) the prediction carries its error estimate against the full point
    mass and its domain warnings (:func:`~swingspring_mj.theory.theory_domain`: the
    third-order correction and six more quadratures, about 7 ms in all), each also issued as a
    :class:`~swingspring_mj.theory.TheoryDomainWarning`.
    """
    nf = normal_form(params)
    p = _reduce(initial_envelopes(state, params), nf, 2)
    return _with_domain(p, state, params, p, None) if domain else p


def first_order_prediction(
    state: InitialState = PAPER_STATE,
    params: SpringParams = PAPER_PARAMS,
    *,
    domain: bool = True,
) -> SecondOrderPrediction:
    """The same reduction for the first-order theory (no shifts, envelopes of the state);
    with ``domain``, its error estimate (the second-order correction plus the second order's
    own estimate) and domain warnings."""
    nf = normal_form(params).truncated()
    p = _reduce(initial_envelopes(state, params, first_order=True), nf, 1)
    return _with_domain(p, state, params, None, p) if domain else p
