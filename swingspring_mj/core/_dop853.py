"""Dormand-Prince 8(5,3) with its 7th-order dense output: scipy's ``solve_ivp(method="DOP853")``
on a time grid, step for step and bit for bit, without importing ``scipy.integrate``.

Importing ``scipy.integrate`` costs ~0.4 s of CPU (it loads ``scipy.optimize``,
``scipy.linalg``, ``scipy.sparse`` and ``scipy.special`` for its other solvers): more than a
modulation run itself, paid again by every process that computes one, e.g. each worker of a
sweep (issue 24.5). This module is the same algorithm as scipy 1.17's ``DOP853`` class and
``solve_ivp`` loop (``scipy/integrate/_ivp/rk.py``, ``common.py``, ``ivp.py``; BSD-3-Clause,
Copyright (c) 2001-2002 Enthought, Inc. 2003, SciPy Developers), reduced to what
:func:`swingspring_mj.core._ode.integrate` uses: a real state, scalar tolerances, output at
increasing times ``t_eval``, no events. The same numpy operations in the same order give the
same bits (``tests/test_dop853.py`` compares it with scipy's own solver).

The coefficients are Hairer's (``dop853_coefficients.py`` of scipy, unchanged).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

__all__ = ["TOO_SMALL_STEP", "dop853"]

TOO_SMALL_STEP = "Required step size is less than spacing between numbers."
"""scipy's message when the step size underflows (the integration fails)."""

SAFETY = 0.9
MIN_FACTOR = 0.2  # minimum allowed decrease in a step size
MAX_FACTOR = 10  # maximum allowed increase in a step size
EPS = np.finfo(float).eps

# ---- the coefficients: scipy/integrate/_ivp/dop853_coefficients.py, as they are
N_STAGES = 12
N_STAGES_EXTENDED = 16
INTERPOLATOR_POWER = 7

C = np.array(
    [
        0.0,
        0.526001519587677318785587544488e-01,
        0.789002279381515978178381316732e-01,
        0.118350341907227396726757197510,
        0.281649658092772603273242802490,
        0.333333333333333333333333333333,
        0.25,
        0.307692307692307692307692307692,
        0.651282051282051282051282051282,
        0.6,
        0.857142857142857142857142857142,
        1.0,
        1.0,
        0.1,
        0.2,
        0.777777777777777777777777777778,
    ]
)

A = np.zeros((N_STAGES_EXTENDED, N_STAGES_EXTENDED))
A[1, 0] = 5.26001519587677318785587544488e-2

A[2, 0] = 1.97250569845378994544595329183e-2
A[2, 1] = 5.91751709536136983633785987549e-2

A[3, 0] = 2.95875854768068491816892993775e-2
A[3, 2] = 8.87627564304205475450678981324e-2

A[4, 0] = 2.41365134159266685502369798665e-1
A[4, 2] = -8.84549479328286085344864962717e-1
A[4, 3] = 9.24834003261792003115737966543e-1

A[5, 0] = 3.7037037037037037037037037037e-2
A[5, 3] = 1.70828608729473871279604482173e-1
A[5, 4] = 1.25467687566822425016691814123e-1

A[6, 0] = 3.7109375e-2
A[6, 3] = 1.70252211019544039314978060272e-1
A[6, 4] = 6.02165389804559606850219397283e-2
A[6, 5] = -1.7578125e-2

A[7, 0] = 3.70920001185047927108779319836e-2
A[7, 3] = 1.70383925712239993810214054705e-1
A[7, 4] = 1.07262030446373284651809199168e-1
A[7, 5] = -1.53194377486244017527936158236e-2
A[7, 6] = 8.27378916381402288758473766002e-3

A[8, 0] = 6.24110958716075717114429577812e-1
A[8, 3] = -3.36089262944694129406857109825
A[8, 4] = -8.68219346841726006818189891453e-1
A[8, 5] = 2.75920996994467083049415600797e1
A[8, 6] = 2.01540675504778934086186788979e1
A[8, 7] = -4.34898841810699588477366255144e1

A[9, 0] = 4.77662536438264365890433908527e-1
A[9, 3] = -2.48811461997166764192642586468
A[9, 4] = -5.90290826836842996371446475743e-1
A[9, 5] = 2.12300514481811942347288949897e1
A[9, 6] = 1.52792336328824235832596922938e1
A[9, 7] = -3.32882109689848629194453265587e1
A[9, 8] = -2.03312017085086261358222928593e-2

A[10, 0] = -9.3714243008598732571704021658e-1
A[10, 3] = 5.18637242884406370830023853209
A[10, 4] = 1.09143734899672957818500254654
A[10, 5] = -8.14978701074692612513997267357
A[10, 6] = -1.85200656599969598641566180701e1
A[10, 7] = 2.27394870993505042818970056734e1
A[10, 8] = 2.49360555267965238987089396762
A[10, 9] = -3.0467644718982195003823669022

A[11, 0] = 2.27331014751653820792359768449
A[11, 3] = -1.05344954667372501984066689879e1
A[11, 4] = -2.00087205822486249909675718444
A[11, 5] = -1.79589318631187989172765950534e1
A[11, 6] = 2.79488845294199600508499808837e1
A[11, 7] = -2.85899827713502369474065508674
A[11, 8] = -8.87285693353062954433549289258
A[11, 9] = 1.23605671757943030647266201528e1
A[11, 10] = 6.43392746015763530355970484046e-1

A[12, 0] = 5.42937341165687622380535766363e-2
A[12, 5] = 4.45031289275240888144113950566
A[12, 6] = 1.89151789931450038304281599044
A[12, 7] = -5.8012039600105847814672114227
A[12, 8] = 3.1116436695781989440891606237e-1
A[12, 9] = -1.52160949662516078556178806805e-1
A[12, 10] = 2.01365400804030348374776537501e-1
A[12, 11] = 4.47106157277725905176885569043e-2

A[13, 0] = 5.61675022830479523392909219681e-2
A[13, 6] = 2.53500210216624811088794765333e-1
A[13, 7] = -2.46239037470802489917441475441e-1
A[13, 8] = -1.24191423263816360469010140626e-1
A[13, 9] = 1.5329179827876569731206322685e-1
A[13, 10] = 8.20105229563468988491666602057e-3
A[13, 11] = 7.56789766054569976138603589584e-3
A[13, 12] = -8.298e-3

A[14, 0] = 3.18346481635021405060768473261e-2
A[14, 5] = 2.83009096723667755288322961402e-2
A[14, 6] = 5.35419883074385676223797384372e-2
A[14, 7] = -5.49237485713909884646569340306e-2
A[14, 10] = -1.08347328697249322858509316994e-4
A[14, 11] = 3.82571090835658412954920192323e-4
A[14, 12] = -3.40465008687404560802977114492e-4
A[14, 13] = 1.41312443674632500278074618366e-1

A[15, 0] = -4.28896301583791923408573538692e-1
A[15, 5] = -4.69762141536116384314449447206
A[15, 6] = 7.68342119606259904184240953878
A[15, 7] = 4.06898981839711007970213554331
A[15, 8] = 3.56727187455281109270669543021e-1
A[15, 12] = -1.39902416515901462129418009734e-3
A[15, 13] = 2.9475147891527723389556272149
A[15, 14] = -9.15095847217987001081870187138


B = A[N_STAGES, :N_STAGES]

E3 = np.zeros(N_STAGES + 1)
E3[:-1] = B.copy()
E3[0] -= 0.244094488188976377952755905512
E3[8] -= 0.733846688281611857341361741547
E3[11] -= 0.220588235294117647058823529412e-1

E5 = np.zeros(N_STAGES + 1)
E5[0] = 0.1312004499419488073250102996e-1
E5[5] = -0.1225156446376204440720569753e1
E5[6] = -0.4957589496572501915214079952
E5[7] = 0.1664377182454986536961530415e1
E5[8] = -0.3503288487499736816886487290
E5[9] = 0.3341791187130174790297318841
E5[10] = 0.8192320648511571246570742613e-1
E5[11] = -0.2235530786388629525884427845e-1

# First 3 coefficients are computed separately.
D = np.zeros((INTERPOLATOR_POWER - 3, N_STAGES_EXTENDED))
D[0, 0] = -0.84289382761090128651353491142e1
D[0, 5] = 0.56671495351937776962531783590
D[0, 6] = -0.30689499459498916912797304727e1
D[0, 7] = 0.23846676565120698287728149680e1
D[0, 8] = 0.21170345824450282767155149946e1
D[0, 9] = -0.87139158377797299206789907490
D[0, 10] = 0.22404374302607882758541771650e1
D[0, 11] = 0.63157877876946881815570249290
D[0, 12] = -0.88990336451333310820698117400e-1
D[0, 13] = 0.18148505520854727256656404962e2
D[0, 14] = -0.91946323924783554000451984436e1
D[0, 15] = -0.44360363875948939664310572000e1

D[1, 0] = 0.10427508642579134603413151009e2
D[1, 5] = 0.24228349177525818288430175319e3
D[1, 6] = 0.16520045171727028198505394887e3
D[1, 7] = -0.37454675472269020279518312152e3
D[1, 8] = -0.22113666853125306036270938578e2
D[1, 9] = 0.77334326684722638389603898808e1
D[1, 10] = -0.30674084731089398182061213626e2
D[1, 11] = -0.93321305264302278729567221706e1
D[1, 12] = 0.15697238121770843886131091075e2
D[1, 13] = -0.31139403219565177677282850411e2
D[1, 14] = -0.93529243588444783865713862664e1
D[1, 15] = 0.35816841486394083752465898540e2

D[2, 0] = 0.19985053242002433820987653617e2
D[2, 5] = -0.38703730874935176555105901742e3
D[2, 6] = -0.18917813819516756882830838328e3
D[2, 7] = 0.52780815920542364900561016686e3
D[2, 8] = -0.11573902539959630126141871134e2
D[2, 9] = 0.68812326946963000169666922661e1
D[2, 10] = -0.10006050966910838403183860980e1
D[2, 11] = 0.77771377980534432092869265740
D[2, 12] = -0.27782057523535084065932004339e1
D[2, 13] = -0.60196695231264120758267380846e2
D[2, 14] = 0.84320405506677161018159903784e2
D[2, 15] = 0.11992291136182789328035130030e2

D[3, 0] = -0.25693933462703749003312586129e2
D[3, 5] = -0.15418974869023643374053993627e3
D[3, 6] = -0.23152937917604549567536039109e3
D[3, 7] = 0.35763911791061412378285349910e3
D[3, 8] = 0.93405324183624310003907691704e2
D[3, 9] = -0.37458323136451633156875139351e2
D[3, 10] = 0.10409964950896230045147246184e3
D[3, 11] = 0.29840293426660503123344363579e2
D[3, 12] = -0.43533456590011143754432175058e2
D[3, 13] = 0.96324553959188282948394950600e2
D[3, 14] = -0.39177261675615439165231486172e2
D[3, 15] = -0.14972683625798562581422125276e3

# ---- the method (scipy's DOP853 class attributes)
_A = A[:N_STAGES, :N_STAGES]
_B = B
_C = C[:N_STAGES]
_A_EXTRA = A[N_STAGES + 1 :]
_C_EXTRA = C[N_STAGES + 1 :]
_ERROR_EXPONENT = -1 / (7 + 1)  # error estimator order 7


def _norm(x: NDArray[np.float64]) -> float:
    """RMS norm (scipy's ``common.norm``)."""
    return np.linalg.norm(x) / x.size**0.5


def _initial_step(fun, t0, y0, t_bound, max_step, f0, direction, rtol, atol) -> float:
    """scipy's ``select_initial_step`` (error estimator order 7)."""
    if y0.size == 0:
        return np.inf
    interval_length = abs(t_bound - t0)
    if interval_length == 0.0:
        return 0.0
    scale = atol + np.abs(y0) * rtol
    d0 = _norm(y0 / scale)
    d1 = _norm(f0 / scale)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval_length)
    y1 = y0 + h0 * direction * f0
    f1 = fun(t0 + h0 * direction, y1)
    d2 = _norm((f1 - f0) / scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1 / (7 + 1))
    return min(100 * h0, h1, interval_length, max_step)


def _error_norm(K, h, scale) -> float:
    """DOP853's error norm (its 5th- and 3rd-order estimators)."""
    err5 = np.dot(K.T, E5) / scale
    err3 = np.dot(K.T, E3) / scale
    err5_norm_2 = np.linalg.norm(err5) ** 2
    err3_norm_2 = np.linalg.norm(err3) ** 2
    if err5_norm_2 == 0 and err3_norm_2 == 0:
        return 0.0
    denom = err5_norm_2 + 0.01 * err3_norm_2
    return np.abs(h) * err5_norm_2 / np.sqrt(denom * len(scale))


class _Solver:
    """scipy's ``DOP853`` solver object, forward in time, real state, scalar tolerances."""

    def __init__(self, fun, t0: float, y0, t_bound: float, max_step: float, rtol, atol):
        y0 = np.asarray(y0).astype(float, copy=False)
        if y0.ndim != 1:
            raise ValueError("`y0` must be 1-dimensional.")
        if not np.isfinite(y0).all():
            raise ValueError("All components of the initial state `y0` must be finite.")
        self._user_fun = fun
        self.t_old = None
        self.t = t0
        self.y = y0
        self.t_bound = t_bound
        self.direction = np.sign(t_bound - t0) if t_bound != t0 else 1
        self.n = self.y.size
        self.status = "running"
        self.nfev = 0
        self.y_old = None
        if max_step <= 0:
            raise ValueError("`max_step` must be positive.")
        self.max_step = max_step
        if np.any(rtol < 100 * EPS):
            warnings.warn(
                "At least one element of `rtol` is too small. "
                f"Setting `rtol = np.maximum(rtol, {100 * EPS})`.",
                stacklevel=3,
            )
            rtol = np.maximum(rtol, 100 * EPS)
        atol = np.asarray(atol)
        if atol.ndim > 0 and atol.shape != (self.n,):
            raise ValueError("`atol` has wrong shape.")
        if np.any(atol < 0):
            raise ValueError("`atol` must be positive.")
        self.rtol, self.atol = rtol, atol
        self.f = self.fun(self.t, self.y)
        self.h_abs = _initial_step(
            self.fun, self.t, self.y, t_bound, max_step, self.f, self.direction, rtol, atol
        )
        self.K_extended = np.empty((N_STAGES_EXTENDED, self.n), dtype=self.y.dtype)
        self.K = self.K_extended[: N_STAGES + 1]
        self.h_previous = None

    def fun(self, t, y):
        self.nfev += 1
        return np.asarray(self._user_fun(t, y), dtype=float)

    def step(self) -> str | None:
        """One accepted step (``OdeSolver.step``); the failure's message, if any."""
        if self.n == 0 or self.t == self.t_bound:
            self.t_old = self.t
            self.t = self.t_bound
            self.status = "finished"
            return None
        t = self.t
        success, message = self._step_impl()
        if not success:
            self.status = "failed"
        else:
            self.t_old = t
            if self.direction * (self.t - self.t_bound) >= 0:
                self.status = "finished"
        return message

    def _rk_step(self, t, y, f, h):
        K = self.K
        K[0] = f
        for s, (a, c) in enumerate(zip(_A[1:], _C[1:], strict=True), start=1):
            dy = np.dot(K[:s].T, a[:s]) * h
            K[s] = self.fun(t + c * h, y + dy)
        y_new = y + h * np.dot(K[:-1].T, _B)
        f_new = self.fun(t + h, y_new)
        K[-1] = f_new
        return y_new, f_new

    def _step_impl(self):
        t = self.t
        y = self.y
        max_step = self.max_step
        rtol = self.rtol
        atol = self.atol
        min_step = 10 * np.abs(np.nextafter(t, self.direction * np.inf) - t)
        if self.h_abs > max_step:
            h_abs = max_step
        elif self.h_abs < min_step:
            h_abs = min_step
        else:
            h_abs = self.h_abs
        step_accepted = False
        step_rejected = False
        while not step_accepted:
            if h_abs < min_step:
                return False, TOO_SMALL_STEP
            h = h_abs * self.direction
            t_new = t + h
            if self.direction * (t_new - self.t_bound) > 0:
                t_new = self.t_bound
            h = t_new - t
            h_abs = np.abs(h)
            y_new, f_new = self._rk_step(t, y, self.f, h)
            scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
            error_norm = _error_norm(self.K, h, scale)
            if error_norm < 1:
                if error_norm == 0:
                    factor = MAX_FACTOR
                else:
                    factor = min(MAX_FACTOR, SAFETY * error_norm**_ERROR_EXPONENT)
                if step_rejected:
                    factor = min(1, factor)
                h_abs *= factor
                step_accepted = True
            else:
                h_abs *= max(MIN_FACTOR, SAFETY * error_norm**_ERROR_EXPONENT)
                step_rejected = True
        self.h_previous = h
        self.y_old = y
        self.t = t_new
        self.y = y_new
        self.h_abs = h_abs
        self.f = f_new
        return True, None

    def dense_values(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        """The last step's dense output at the times ``t`` (1-D) inside it, (n, len(t))."""
        if self.t == self.t_old:  # no step was made (t_eval of one time): scipy's constant
            return np.repeat(self.y[:, None], len(t), axis=1)
        K = self.K_extended
        h = self.h_previous
        for s, (a, c) in enumerate(zip(_A_EXTRA, _C_EXTRA, strict=True), start=N_STAGES + 1):
            dy = np.dot(K[:s].T, a[:s]) * h
            K[s] = self.fun(self.t_old + c * h, self.y_old + dy)
        F = np.empty((INTERPOLATOR_POWER, self.n), dtype=self.y_old.dtype)
        f_old = K[0]
        delta_y = self.y - self.y_old
        F[0] = delta_y
        F[1] = h * f_old - delta_y
        F[2] = 2 * delta_y - h * (self.f + f_old)
        F[3:] = h * np.dot(D, K)
        # Dop853DenseOutput: h is t - t_old there, the same number as h_previous
        x = (np.asarray(t) - self.t_old) / (self.t - self.t_old)
        x = x[:, None]
        y = np.zeros((len(x), len(self.y_old)), dtype=self.y_old.dtype)
        for i, f in enumerate(reversed(F)):
            y += f
            if i % 2 == 0:
                y *= x
            else:
                y *= 1 - x
        y += self.y_old
        return y.T


def dop853(
    fun: Callable[[float, NDArray[np.float64]], NDArray[np.float64]],
    y0: NDArray[np.float64],
    t_eval: NDArray[np.float64],
    *,
    rtol: float,
    atol: float,
    max_step: float = np.inf,
) -> tuple[int, str | None, NDArray[np.float64]]:
    """Integrate ``y' = fun(t, y)`` from ``t_eval[0]`` to ``t_eval[-1]`` as
    ``solve_ivp(fun, (t_eval[0], t_eval[-1]), y0, method="DOP853", t_eval=t_eval, ...)`` does.

    Parameters
    ----------
    fun : callable
        ``fun(t, y) -> dy/dt``, ``y`` real of shape (dim,).
    y0 : ndarray, shape (dim,)
        The state at ``t_eval[0]``.
    t_eval : ndarray, shape (n,)
        Increasing output times.
    rtol, atol : float
        Relative and absolute tolerances (scalars).
    max_step : float
        Largest step.

    Returns
    -------
    status : int
        0 when the end was reached, -1 when a step failed (``message`` says why).
    message : str or None
        The failure's message (scipy's wording).
    y : ndarray, shape (dim, k)
        The values at the first ``k`` output times (all ``n`` when ``status`` is 0), as
        ``solve_ivp``'s ``y``.
    """
    t0, tf = float(t_eval[0]), float(t_eval[-1])
    t_eval = np.asarray(t_eval)
    if t_eval.ndim != 1:
        raise ValueError("`t_eval` must be 1-dimensional.")
    if np.any(t_eval < min(t0, tf)) or np.any(t_eval > max(t0, tf)):
        raise ValueError("Values in `t_eval` are not within `t_span`.")
    if np.any(np.diff(t_eval) <= 0):
        raise ValueError("Values in `t_eval` are not properly sorted (increasing).")
    solver = _Solver(fun, t0, y0, tf, max_step, rtol, atol)
    ys = []
    t_eval_i = 0
    status = None
    message = None
    while status is None:
        message = solver.step()
        if solver.status == "finished":
            status = 0
        elif solver.status == "failed":
            status = -1
            break
        t_eval_i_new = np.searchsorted(t_eval, solver.t, side="right")
        t_eval_step = t_eval[t_eval_i:t_eval_i_new]
        if t_eval_step.size > 0:
            ys.append(solver.dense_values(t_eval_step))
            t_eval_i = t_eval_i_new
    y = np.hstack(ys) if ys else np.empty((solver.n, 0))
    return status, message, y
