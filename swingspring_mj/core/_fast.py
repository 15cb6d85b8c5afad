"""Fast fixed-step symplectic integration of the ``exact`` and ``cubic`` equations.

Both systems are separable Hamiltonians per unit mass, ``H = |v|^2 / 2 + V(q)``, in paper
coordinates (``z`` up from the equilibrium point, pivot at ``z = l``):

- ``exact``: ``V = g z + omega_Z^2 ((r - l0)^2 - (l - l0)^2) / 2`` with ``r = |(x, y, z - l)|``,
  force per mass ``-omega_Z^2 (1 - l0/r) (x, y, z - l) - g e_z`` (as :func:`._exact.exact_rhs`);
- ``cubic``: ``V = (omega_R^2 (x^2 + y^2) + omega_Z^2 z^2) / 2 - lam (x^2 + y^2) z / 2``
  (Holm & Lynch eqs. 2.2-2.4, as :func:`._cubic.cubic_rhs`).

They are integrated with a symmetric splitting ("kick" ``v += b h F(q)``, "drift"
``q += a h v``) of fixed step ``h`` that divides the output interval exactly, so samples fall
on the exact times ``k * sample_dt`` with no interpolation. The default scheme is Blanes & Moan's
6th-order Runge-Kutta-Nystrom splitting ``SRKN_11^b`` (J. Comput. Appl. Math. 142 (2002) 313,
table 3): 11 force evaluations per step (the last kick's force is reused by the next step). On
the paper's 1000 s case it reaches a given position error with about 1.5x fewer force
evaluations than the best 8th-order compositions of Stormer-Verlet (Kahan-Li s=17, McLachlan
s=15) and about 3.5x fewer than Kahan-Li's 6th-order s=9 composition; ``benchmarks/bench_fast.py``
and the module's tests hold the measurements.

Being symplectic, the schemes keep the energy error bounded with no secular drift, and since
both potentials are axisymmetric every kick and drift conserves ``x vy - y vx`` exactly, so the
angular momentum is conserved to round-off.

The kernels are compiled with numba (``@njit(cache=True, fastmath=False)``, batches in parallel
with ``prange``; 16 ms CPU per state per 1000 s of the paper's case). numba is optional: it is
imported on first use, and where it is missing the same kernel runs as plain Python for small
batches (~0.4 s per state per 1000 s) and a numpy version vectorised over the batch for large
ones (~0.09 s per state per 1000 s at 256 states), both with the same floating-point operations
in the same order (results measured bitwise equal), after a one-time :class:`SlowPathWarning`.
"""

from __future__ import annotations

import importlib.util
import math
import threading
import types
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swingspring_mj.core._errors import InputError, RunFailed
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._sampling import DEFAULT_SAMPLE_DT, STEPS_PER_VERTICAL_PERIOD_MIN, Sampling
from swingspring_mj.core._state import pivot_clearance, through_pivot_error
from swingspring_mj.core._validate import positive_finite

__all__ = [
    "DEFAULT_SCHEME",
    "HAVE_NUMBA",
    "SCHEMES",
    "SYSTEMS",
    "SlowPathWarning",
    "active_backend",
    "default_step",
    "integrate_separable",
    "separable_energy",
    "use_numpy_fallback",
]

SYSTEMS = ("exact", "cubic")
_SYSTEM_ID = {"exact": 0, "cubic": 1}


# ----------------------------------------------------------------------------- schemes
@dataclass(frozen=True)
class Scheme:
    """A symmetric splitting ``K(b_0 h) D(a_0 h) K(b_1 h) ... D(a_{m-1} h) K(b_m h)``.

    ``kick`` has ``m + 1`` entries, ``drift`` ``m``; a zero kick is skipped. ``steps_per_period``
    sets the default step ``T_Z / steps_per_period`` (before rounding to divide the sample
    interval); it is chosen so that the paper's 1000 s case stays within 1e-9 m.
    """

    name: str
    order: int
    kick: tuple[float, ...]
    drift: tuple[float, ...]
    steps_per_period: int
    reference: str

    @property
    def force_evaluations(self) -> int:
        """Force evaluations per step (a leading kick reuses the previous step's last force)."""
        nonzero = sum(1 for b in self.kick if b != 0.0)
        return nonzero - 1 if self.kick[0] != 0.0 else nonzero

    def eval_after(self) -> NDArray[np.bool_]:
        """``True`` after drift ``i`` where the force at the new position is needed."""
        m = len(self.drift)
        return np.array(
            [self.kick[i + 1] != 0.0 or (i == m - 1 and self.kick[0] != 0.0) for i in range(m)]
        )


def _symmetric(outer: list[float], centre: float) -> tuple[float, ...]:
    return (*outer, centre, *outer[::-1])


def _from_leapfrog(gammas: tuple[float, ...]) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Kick and drift coefficients of the composition of kick-drift-kick leapfrogs."""
    g = list(gammas)
    kick = [g[0] / 2, *((g[i] + g[i + 1]) / 2 for i in range(len(g) - 1)), g[-1] / 2]
    return tuple(kick), tuple(g)


def _blanes_moan_srkn11b() -> Scheme:
    # Blanes & Moan (2002), table 3, SRKN_11^b: order 6 for y'' = F(y), BAB form.
    b = [0.0414649985182624, 0.198128671918067, -0.0400061921041533, 0.0752539843015807]
    b.append(-0.0115113874206879)
    a = [0.123229775946271, 0.290553797799558, -0.127049212625417, -0.246331761062075]
    a.append(0.357208872795928)
    b_c = 0.5 - math.fsum(b)
    a_c = 1.0 - 2.0 * math.fsum(a)
    return Scheme(
        name="blanes-moan-6",
        order=6,
        kick=(*b, b_c, b_c, *b[::-1]),
        drift=_symmetric(a, a_c),
        # T_Z/32: the 1e-9 m target of the paper's 1000 s case is reached at T_Z/25.7 (max
        # error 4.5e-9 m at T_Z/20, 6th order); 32 leaves a factor 3.8 for any rounding of h
        steps_per_period=32,
        reference="Blanes & Moan, J. Comput. Appl. Math. 142 (2002) 313, SRKN_11^b",
    )


def _kahan_li_8() -> Scheme:
    # Kahan & Li (1997), s = 17 composition of Stormer-Verlet, order 8 (Hairer, Lubich &
    # Wanner, Geometric Numerical Integration, 2nd ed., V.3.2).
    g = [0.13020248308889008088, 0.56116298177510838456, -0.38947496264484728641]
    g += [0.15884190655515560090, -0.39590389413323757734, 0.18453964097831570709]
    g += [0.25837438768632204729, 0.29501172360931029887]
    kick, drift = _from_leapfrog(_symmetric(g, 1.0 - 2.0 * math.fsum(g)))
    return Scheme(
        name="kahan-li-8",
        order=8,
        kick=kick,
        drift=drift,
        # max error 7.0e-9 m at T_Z/20 on the paper's 1000 s case, 8th order -> 1e-9 m at T_Z/25.5
        steps_per_period=32,
        reference="Kahan & Li, Math. Comp. 66 (1997) 1089, s = 17",
    )


def _leapfrog() -> Scheme:
    return Scheme(
        name="leapfrog",
        order=2,
        kick=(0.5, 0.5),
        drift=(1.0,),
        # 2nd order: max error 6.3e-5 m at T_Z/1280 on the paper's 1000 s case, so the 1e-9 m
        # target needs ~T_Z/3.2e5; for checks and teaching, not for production runs
        steps_per_period=400_000,
        reference="Stormer-Verlet (kick-drift-kick)",
    )


SCHEMES: dict[str, Scheme] = {
    s.name: s for s in (_blanes_moan_srkn11b(), _kahan_li_8(), _leapfrog())
}
"""The available splitting schemes by name."""

DEFAULT_SCHEME = "blanes-moan-6"


# ----------------------------------------------------------------------------- backends
def _numba_spec_found() -> bool:
    try:
        return importlib.util.find_spec("numba") is not None
    except (ImportError, ValueError):
        return False


HAVE_NUMBA: bool = _numba_spec_found()
"""Whether numba can be used: found without importing it, corrected on first use if the import
fails."""


class SlowPathWarning(RuntimeWarning):
    """numba is unavailable (or the numpy fallback is forced): the slow path is in use."""


_lock = threading.Lock()
_force_fallback = False
_warned = False
_nb_run_one = None
_nb_run_batch = None
# numba compiles `prange` from the name bound here when it compiles the batch kernel; in plain
# Python it is `range`, so the kernels also run (slowly) uncompiled.
numba_prange = range


def use_numpy_fallback(enable: bool = True) -> bool:
    """Force (``True``) or release (``False``) the numpy fallback; returns the previous setting.

    For testing the path taken where numba is not installed.
    """
    global _force_fallback
    previous = _force_fallback
    _force_fallback = bool(enable)
    return previous


def _load_numba() -> bool:
    """Import numba and compile (or load from cache) the kernels; ``False`` if impossible."""
    global HAVE_NUMBA, _nb_acc, _nb_run_one, _nb_run_batch, numba_prange
    if _nb_run_one is not None:
        return True
    if not HAVE_NUMBA:
        return False
    with _lock:
        if _nb_run_one is not None:
            return True
        try:
            import numba
        except ImportError:
            HAVE_NUMBA = False
            return False
        numba_prange = numba.prange
        jit = numba.njit(cache=True, fastmath=False, nogil=True)
        _nb_acc = jit(_acc_kernel)
        _nb_run_one = jit(_run_one_kernel)
        _nb_run_batch = numba.njit(cache=True, fastmath=False, nogil=True, parallel=True)(
            _run_batch_kernel
        )
    return True


def active_backend() -> str:
    """``"numba"`` or ``"numpy"``: the backend :func:`integrate_separable` uses by default."""
    if not _force_fallback and _load_numba():
        return "numba"
    return "numpy"


def _warn_slow_path() -> None:
    global _warned
    if _warned:
        return
    _warned = True
    why = "forced by use_numpy_fallback()" if _force_fallback else "numba is not installed"
    warnings.warn(
        f"swingspring-mj: the symplectic integrator is running its slow numba-free path ({why}); "
        "install numba (pip install 'swingspring-mj[fast]') for the compiled path, ~25x faster "
        "for one state and more for batches",
        SlowPathWarning,
        stacklevel=3,
    )


# ----------------------------------------------------------------------------- kernels
# The kernels are plain Python here and compiled by _load_numba(). The parameter vector is
# p = (omega_Z^2, l, g, omega_R^2, lam, g / omega_Z^2, closest approach to the pivot).


def _acc_kernel(sysid, x, y, z, p):
    """Force per unit mass at ``(x, y, z)``; the cancellation-free form for ``exact``."""
    if sysid == 0:
        w2 = p[0]
        l = p[1]
        g = p[2]
        stretch = p[5]  # l - l0 = g / omega_Z^2
        rho2 = x * x + y * y
        dz = z - l
        r = math.sqrt(rho2 + dz * dz)
        # r - l = (r^2 - l^2) / (r + l) without cancellation; the spring pull on z minus g
        # is -g (r - (l - z)) / r - omega_Z^2 (r - l) dz / r, with r - (l - z) = rho2/(r + l - z)
        below = r + l - z
        if not (r >= p[6] and below > 0.0):
            # at the pivot, or on the axis above it (reached only through the pivot): no step
            # resolves the 1/r force; NaN marks the samples and integrate_separable reports it
            return math.nan, math.nan, math.nan
        rml = (rho2 + z * (z - 2.0 * l)) / (r + l)
        c = -w2 * (rml + stretch) / r
        return c * x, c * y, -(w2 * rml * dz + g * rho2 / below) / r
    wz2 = p[0]
    wr2 = p[3]
    lam = p[4]
    c = lam * z - wr2
    return c * x, c * y, 0.5 * lam * (x * x + y * y) - wz2 * z


# The force kernel the step kernel calls, looked up as a global: the plain Python function until
# _load_numba() compiles it (numba resolves the name when it compiles _run_one_kernel).
_nb_acc = _acc_kernel


def _run_one_kernel(sysid, p, y0, nsamples, nsub, kick, drift, eval_after, out):
    """Integrate one state; ``out`` (nsamples, 6) receives the state every ``nsub`` steps."""
    x = y0[0]
    y = y0[1]
    z = y0[2]
    vx = y0[3]
    vy = y0[4]
    vz = y0[5]
    out[0, 0] = x
    out[0, 1] = y
    out[0, 2] = z
    out[0, 3] = vx
    out[0, 4] = vy
    out[0, 5] = vz
    ax, ay, az = _nb_acc(sysid, x, y, z, p)
    m = len(drift)
    for k in range(1, nsamples):
        for _ in range(nsub):
            for i in range(m):
                b = kick[i]
                if b != 0.0:
                    vx += b * ax
                    vy += b * ay
                    vz += b * az
                a = drift[i]
                x += a * vx
                y += a * vy
                z += a * vz
                if eval_after[i]:
                    ax, ay, az = _nb_acc(sysid, x, y, z, p)
            b = kick[m]
            if b != 0.0:
                vx += b * ax
                vy += b * ay
                vz += b * az
        out[k, 0] = x
        out[k, 1] = y
        out[k, 2] = z
        out[k, 3] = vx
        out[k, 4] = vy
        out[k, 5] = vz


# The same step kernel for plain Python, bound to the Python force kernel for good (the module
# global `_nb_acc` becomes numba's dispatcher once numba is loaded).
_py_run_one = types.FunctionType(
    _run_one_kernel.__code__, {**globals(), "_nb_acc": _acc_kernel}, "_py_run_one"
)


def _run_batch_kernel(sysid, p, y0, nsamples, nsub, kick, drift, eval_after, out):
    """:func:`_run_one_kernel` over the rows of ``y0`` (nbatch, 6), in parallel."""
    for j in numba_prange(y0.shape[0]):
        _nb_run_one(sysid, p, y0[j], nsamples, nsub, kick, drift, eval_after, out[j])


def _numpy_acc(sysid, x, y, z, p):
    """:func:`_acc_kernel` on arrays, with the same operations in the same order."""
    if sysid == 0:
        w2, l, g, stretch = p[0], p[1], p[2], p[5]
        rho2 = x * x + y * y
        dz = z - l
        r = np.sqrt(rho2 + dz * dz)
        # through the pivot: NaN, as in the compiled kernel (and no division warnings)
        below = r + l - z
        r = np.where((r >= p[6]) & (below > 0.0), r, np.nan)
        with np.errstate(divide="ignore", invalid="ignore"):
            rml = (rho2 + z * (z - 2.0 * l)) / (r + l)
            c = -w2 * (rml + stretch) / r
            return c * x, c * y, -(w2 * rml * dz + g * rho2 / below) / r
    wz2, wr2, lam = p[0], p[3], p[4]
    c = lam * z - wr2
    return c * x, c * y, 0.5 * lam * (x * x + y * y) - wz2 * z


# Below this batch size the fallback runs the scalar kernel in plain Python per state (~0.4 ms
# per state per simulated second, paper case); from it on, the numpy version vectorised over the
# batch, whose cost (~13 ms per simulated second for the whole batch, numpy call overhead) breaks
# even with the scalar loop at ~32 states (measured).
_SCALAR_MAX_BATCH = 32


def _fallback_run(sysid, p, y0, nsamples, nsub, kick, drift, eval_after, out):
    """The numba-free path: both variants do the same operations as the compiled kernel."""
    if y0.shape[0] >= _SCALAR_MAX_BATCH:
        _numpy_run(sysid, p, y0, nsamples, nsub, kick, drift, eval_after, out)
        return
    args = (p.tolist(), nsamples, nsub, kick.tolist(), drift.tolist(), eval_after.tolist())
    pl, n, ns, kl, dl, el = args
    for j in range(y0.shape[0]):
        _py_run_one(sysid, pl, y0[j].tolist(), n, ns, kl, dl, el, out[j])


def _numpy_run(sysid, p, y0, nsamples, nsub, kick, drift, eval_after, out):
    """Vectorised over the batch: ``y0`` (nbatch, 6), ``out`` (nbatch, nsamples, 6)."""
    x, y, z, vx, vy, vz = (y0[:, i].copy() for i in range(6))
    out[:, 0, :] = y0
    ax, ay, az = _numpy_acc(sysid, x, y, z, p)
    kick = [float(b) for b in kick]
    drift = [float(a) for a in drift]
    m = len(drift)
    for k in range(1, nsamples):
        for _ in range(nsub):
            for i in range(m):
                b = kick[i]
                if b != 0.0:
                    vx += b * ax
                    vy += b * ay
                    vz += b * az
                a = drift[i]
                x += a * vx
                y += a * vy
                z += a * vz
                if eval_after[i]:
                    ax, ay, az = _numpy_acc(sysid, x, y, z, p)
            b = kick[m]
            if b != 0.0:
                vx += b * ax
                vy += b * ay
                vz += b * az
        for i, u in enumerate((x, y, z, vx, vy, vz)):
            out[:, k, i] = u


# ----------------------------------------------------------------------------- public API
def _check_system(system: str) -> int:
    if not isinstance(system, str) or system not in _SYSTEM_ID:
        raise InputError(
            f"system = {system!r} is not known; the symplectic path integrates one of "
            f"{', '.join(repr(s) for s in SYSTEMS)}"
        )
    return _SYSTEM_ID[system]


def _check_scheme(scheme: str) -> Scheme:
    if not isinstance(scheme, str) or scheme not in SCHEMES:
        raise InputError(
            f"scheme = {scheme!r} is not known; choose one of {', '.join(repr(s) for s in SCHEMES)}"
        )
    return SCHEMES[scheme]


def _check_params(params: SpringParams) -> SpringParams:
    if not isinstance(params, SpringParams):
        raise InputError(f"params must be a SpringParams, got {type(params).__name__}: {params!r}")
    return params


def _param_vector(params: SpringParams) -> NDArray[np.float64]:
    w2 = params.omega_Z**2
    return np.array(
        [
            w2,
            params.l,
            params.g,
            params.omega_R**2,
            params.lam,
            params.g / w2,
            pivot_clearance(params),
        ]
    )


def default_step(
    params: SpringParams,
    sample_dt: float = DEFAULT_SAMPLE_DT,
    scheme: str = DEFAULT_SCHEME,
) -> float:
    """Default time step, s: ``sample_dt / ceil(sample_dt / (T_Z / steps_per_period))``.

    The largest step not above the scheme's target ``T_Z / steps_per_period`` that divides
    ``sample_dt`` exactly. For the default scheme and the paper's case (``T_Z = 1 s``) with
    ``sample_dt = 0.05 s`` this is 0.025 s (measured final and maximum position errors over
    1000 s: 5.6e-11 m and 7.1e-11 m).
    """
    params = _check_params(params)
    sch = _check_scheme(scheme)
    sample_dt = positive_finite(sample_dt, "sample_dt", "s", parameter="sample_dt")
    target = params.period_Z / sch.steps_per_period
    nsub = max(1, math.ceil(sample_dt / target * (1.0 - 1e-12)))
    return sample_dt / nsub


def _steps_per_sample(step: float, sample_dt: float, params: SpringParams) -> int:
    h = positive_finite(step, "step", "s", parameter="dt")
    h_max = params.period_Z / STEPS_PER_VERTICAL_PERIOD_MIN
    if h > h_max * (1.0 + 1e-12):
        raise InputError(
            f"step = {h:g} s is too coarse to resolve the vertical period T_Z = "
            f"{params.period_Z:.6g} s; the largest allowed is T_Z/{STEPS_PER_VERTICAL_PERIOD_MIN}"
            f" = {h_max:.6g} s",
            parameter="dt",
        )
    ratio = sample_dt / h
    nsub = round(ratio)
    if nsub < 1 or abs(ratio - nsub) > 1e-9 * ratio:
        raise InputError(
            f"step = {h:g} s does not divide the sample interval sample_dt = {sample_dt:g} s "
            f"(ratio {ratio:.9g}); use step = sample_dt / n for an integer n, e.g. "
            f"{sample_dt / max(1, math.ceil(ratio)):.9g} s",
            parameter="dt",
        )
    return nsub


def _check_states(states: ArrayLike, params: SpringParams, sysid: int) -> NDArray[np.float64]:
    try:
        arr = np.array(states, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            "states must be numbers (x, y, z, vx, vy, vz) in m and m/s, shape (6,) or (n, 6)"
        ) from None
    if arr.ndim not in (1, 2) or arr.shape[-1] != 6 or arr.size == 0:
        raise InputError(
            f"states has shape {arr.shape}; give one state (6,) or a batch (n, 6) of "
            "(x, y, z, vx, vy, vz) in m and m/s"
        )
    batch = np.ascontiguousarray(arr.reshape(-1, 6))
    bad = np.nonzero(~np.all(np.isfinite(batch), axis=1))[0]
    if bad.size:
        raise InputError(
            f"states {bad[:5].tolist()}{'...' if bad.size > 5 else ''} are not finite; every "
            "state needs six finite numbers"
        )
    if sysid == 0:
        high = np.nonzero(batch[:, 2] >= params.l)[0]
        if high.size:
            i = int(high[0])
            raise InputError(
                f"state {i} has z = {batch[i, 2]:g} m, at or above the pivot at z = l = "
                f"{params.l:g} m above the equilibrium point; keep z < {params.l:g} m",
                parameter="state",
            )
    return batch


def integrate_separable(
    system: str,
    params: SpringParams,
    states: ArrayLike,
    *,
    duration: float,
    sample_dt: float = DEFAULT_SAMPLE_DT,
    step: float | None = None,
    scheme: str = DEFAULT_SCHEME,
    backend: str | None = None,
) -> NDArray[np.float64]:
    """Integrate the ``exact`` or ``cubic`` equations with a fixed-step symplectic splitting.

    Parameters
    ----------
    system : {"exact", "cubic"}
        The full nonlinear spring pendulum, or Holm & Lynch's cubic equations (2.2)-(2.4).
    params : SpringParams
        Physical parameters.
    states : array_like, shape (6,) or (nbatch, 6)
        Initial ``(x, y, z, vx, vy, vz)`` in paper coordinates, m and m/s.
    duration : float
        Run length, s. Samples are at ``t = k * sample_dt``, ``k = 0 .. n - 1`` with
        ``n = Sampling.make(duration, sample_dt).n`` (last sample not beyond ``duration``).
    sample_dt : float
        Output interval, s.
    step : float, optional
        Time step, s; must divide ``sample_dt`` and be at most ``T_Z / 20``. Default
        :func:`default_step` (0.025 s for the paper's case: ~7e-11 m error over 1000 s).
    scheme : str
        A key of :data:`SCHEMES`: ``"blanes-moan-6"`` (default), ``"kahan-li-8"``,
        ``"leapfrog"``.
    backend : {None, "numba", "numpy"}
        ``None`` picks numba when available (else numpy with a one-time
        :class:`SlowPathWarning`); ``"numba"`` refuses to run without it; ``"numpy"`` runs the
        vectorised fallback.

    Returns
    -------
    ndarray, shape (n, 6) for one state, (nbatch, n, 6) for a batch
        ``(x, y, z, vx, vy, vz)`` at the sample times, m and m/s. Memory is
        ``48 * nbatch * n`` bytes.
    """
    sysid = _check_system(system)
    params = _check_params(params)
    sch = _check_scheme(scheme)
    sampling = Sampling.make(duration, sample_dt)
    h = default_step(params, sampling.sample_dt, scheme) if step is None else step
    nsub = _steps_per_sample(h, sampling.sample_dt, params)
    h = sampling.sample_dt / nsub
    batch = _check_states(states, params, sysid)
    single = np.ndim(states) == 1 or np.shape(states) == (6,)

    if backend is None:
        use_numba = active_backend() == "numba"
        if not use_numba:
            _warn_slow_path()
    elif backend == "numba":
        if not _load_numba():
            raise InputError(
                "backend = 'numba' but numba cannot be imported; install it "
                "(pip install 'swingspring-mj[fast]') or use backend = None or 'numpy'"
            )
        use_numba = True
    elif backend == "numpy":
        use_numba = False
    else:
        raise InputError(
            f"backend = {backend!r} is not known; use None (automatic), 'numba' or 'numpy'"
        )

    p = _param_vector(params)
    kick = np.array(sch.kick) * h
    drift = np.array(sch.drift) * h
    eval_after = sch.eval_after()
    nb = batch.shape[0]
    out = np.empty((nb, sampling.n, 6))
    if use_numba and nb == 1:
        _nb_run_one(sysid, p, batch[0], sampling.n, nsub, kick, drift, eval_after, out[0])
    elif use_numba:
        _nb_run_batch(sysid, p, batch, sampling.n, nsub, kick, drift, eval_after, out)
    else:
        _fallback_run(sysid, p, batch, sampling.n, nsub, kick, drift, eval_after, out)

    _check_finite(out, sysid, params, sampling.sample_dt, h)
    return out[0] if single else out


def _check_finite(
    out: NDArray[np.float64], sysid: int, params: SpringParams, sample_dt: float, step: float
) -> None:
    """Refuse a run with non-finite samples ``out`` (nbatch, n, 6), naming the first bad state
    and the time: for ``exact`` the bob's passage through the pivot (the kernels' NaN)."""
    finite_rows = np.all(np.isfinite(out[:, -1, :]), axis=1)
    bad = np.nonzero(~finite_rows)[0]
    if not bad.size:
        return
    first = int(bad[0])
    k = int(np.argmin(np.all(np.isfinite(out[first]), axis=1)))
    t = k * sample_dt
    which = f"state {first}: " if out.shape[0] > 1 else ""
    if sysid == 0:
        raise through_pivot_error(
            t,
            params,
            f"{which}seen by the exact equations between the samples at t = "
            f"{t - sample_dt:.6g} and {t:.6g} s",
        )
    raise RunFailed(
        f"the symplectic integration of the cubic equations diverged (non-finite values) "
        f"before t = {t:.6g} s for states {bad[:5].tolist()}{'...' if bad.size > 5 else ''}: "
        f"the cubic potential is unbounded, so large amplitudes escape (step {step:g} s); "
        "reduce the amplitude",
        parameter="state",
    )


def separable_energy(system: str, params: SpringParams, y: ArrayLike) -> NDArray[np.float64]:
    """Energy per unit mass ``|v|^2/2 + V(q)`` of states ``y`` (..., 6), J/kg.

    For ``exact`` it is the full energy relative to rest, written without cancellation
    (``(r - l0)^2 - (l - l0)^2 = (r - l)(r - l + 2 (l - l0))`` with ``r - l`` from
    ``(r^2 - l^2)/(r + l)``), so round-off stays ~1e-16 of the oscillation energy; for ``cubic``
    it is the cubic energy ``E`` of section 2.
    """
    sysid = _check_system(system)
    params = _check_params(params)
    y = np.asarray(y, dtype=float)
    x, yy, z = y[..., 0], y[..., 1], y[..., 2]
    kinetic = 0.5 * (y[..., 3] ** 2 + y[..., 4] ** 2 + y[..., 5] ** 2)
    rho2 = x * x + yy * yy
    if sysid == 0:
        w2, l = params.omega_Z**2, params.l
        stretch = params.g / w2
        r = np.sqrt(rho2 + (z - l) ** 2)
        rml = (rho2 + z * (z - 2.0 * l)) / (r + l)
        potential = params.g * z + 0.5 * w2 * rml * (rml + 2.0 * stretch)
    else:
        potential = (
            0.5 * (params.omega_R**2 * rho2 + params.omega_Z**2 * z * z)
            - 0.5 * params.lam * rho2 * z
        )
    return kinetic + potential
