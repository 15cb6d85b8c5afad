"""Validation of run length, time step and output sampling, shared by every engine."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._validate import positive_finite

__all__ = [
    "DEFAULT_DT",
    "DEFAULT_SAMPLE_DT",
    "MAX_SAMPLES",
    "STEPS_PER_VERTICAL_PERIOD_DEFAULT",
    "STEPS_PER_VERTICAL_PERIOD_MIN",
    "Sampling",
    "default_step_divisor",
    "default_time_step",
]

DEFAULT_SAMPLE_DT = 0.05
"""Default output sampling interval, s (40 samples per pendular period of the paper's case)."""

DEFAULT_DT = 0.00125
"""Default MuJoCo time step, s (the XML's; 800 RK4 steps per vertical period of the paper: the
largest round step that keeps the energy error of the 1000 s run below 1e-8 relative); a
faster spring takes :func:`default_time_step`."""

STEPS_PER_VERTICAL_PERIOD_DEFAULT = 640
"""Fewest RK4 steps per vertical period ``T_Z`` of MuJoCo's default step
(:func:`default_time_step`). :data:`DEFAULT_DT` is ``T_Z / 800`` of the paper's spring, chosen
to keep the energy error of its 1000 s run (six modulation cycles) below 1e-8 (1.5e-9
measured); RK4's error grows as ``(omega_Z dt)^4`` per unit ``omega_Z t``, so a step fixed in
seconds loses accuracy on a faster spring (a 1 cm spring, ``T_Z = 0.1 s``, at 1.25 ms: 80
steps a period, its step 1.2e-3 deg off the ``exact`` engine's over 3.6 modulation cycles and
its energy moving by 3.3e-5 in 20 s). 640 steps keep the same criterion on every spring
(``(800/640)^4 = 2.4`` times the paper's error: 3.7e-9), and let 1.25 ms stand for springs up
to 1.25 times faster than the paper's, the whole +-10 % detuning domain among them."""

STEPS_PER_VERTICAL_PERIOD_MIN = 20
"""A time step must resolve the vertical period T_Z = 2 pi / omega_Z with at least this many
steps (RK4's phase error per period is then ~1e-4 rad; coarser steps are refused)."""

MAX_SAMPLES = 1e18
"""Sample counts from here on are refused outright (near the range of a 64-bit integer, 8 EB
per stored quantity); below it the run budget of :func:`swingspring_mj.check_run` decides, with
an estimate of the memory."""

# Tolerance for "sample_dt is a multiple of dt": relative, well above float rounding.
_MULTIPLE_RTOL = 1e-9


def max_time_step(params: SpringParams) -> float:
    """Largest time step allowed for ``params``: ``T_Z / 20``, s."""
    return params.period_Z / STEPS_PER_VERTICAL_PERIOD_MIN


def default_step_divisor(period_z: ArrayLike) -> NDArray[np.float64]:
    """``n`` of MuJoCo's default step ``DEFAULT_DT / n`` for vertical periods ``period_z`` (s,
    any shape): 1 while :data:`DEFAULT_DT` is at most ``T_Z /``
    :data:`STEPS_PER_VERTICAL_PERIOD_DEFAULT`, else the fewest whole ``n`` that make it so."""
    target = np.asarray(period_z, dtype=float) / STEPS_PER_VERTICAL_PERIOD_DEFAULT
    with np.errstate(divide="ignore", invalid="ignore"):
        n = np.ceil(DEFAULT_DT / target * (1.0 - 1e-12))
    return np.where(DEFAULT_DT <= target * (1.0 + 1e-9), 1.0, n)


def default_time_step(params: SpringParams) -> float:
    """MuJoCo's time step when none is given, s: :data:`DEFAULT_DT` (the XML's 1.25 ms) while it
    is at most ``T_Z / 640`` (:data:`STEPS_PER_VERTICAL_PERIOD_DEFAULT`: the paper's spring,
    every slower one and those up to 1.25 times faster), else the largest ``1.25 ms / n``
    (``n`` a whole number, :func:`default_step_divisor`) not above ``T_Z / 640``.

    Every spring thus runs at the paper's accuracy criterion (its energy error per modulation
    cycle at most 2.4 times the paper's), and the step divides every sample interval that
    1.25 ms divides (the default 0.05 s among them): a sampling that runs on the paper's spring
    runs on any, and the step does not depend on it (a model file written with it,
    ``swingspring model``, runs at any of them). The paper's spring and those up to 1.25 times
    faster keep the XML's step bit for bit.
    """
    return DEFAULT_DT / float(default_step_divisor(params.period_Z))


def check_time_step(dt: float, params: SpringParams) -> float:
    """Validate an integrator time step against the vertical period; returns it as float."""
    dt = positive_finite(dt, "time step dt", "s", parameter="dt")
    dt_max = max_time_step(params)
    if dt > dt_max * (1.0 + 1e-12):
        raise InputError(
            f"time step dt = {dt:g} s is too coarse to resolve the vertical period "
            f"T_Z = {params.period_Z:.6g} s; the largest allowed is T_Z/"
            f"{STEPS_PER_VERTICAL_PERIOD_MIN} = {dt_max:.6g} s",
            parameter="dt",
        )
    return dt


@dataclass(frozen=True)
class Sampling:
    """Output times of a run: ``n`` samples every ``sample_dt`` seconds from ``t = 0``.

    The last sample is at the largest multiple of ``sample_dt`` not beyond ``duration``.
    """

    duration: float
    sample_dt: float
    n: int

    @classmethod
    def make(cls, duration: float, sample_dt: float = DEFAULT_SAMPLE_DT) -> Sampling:
        duration = positive_finite(duration, "duration", "s", parameter="duration")
        sample_dt = positive_finite(
            sample_dt, "sample interval sample_dt", "s", parameter="sample_dt"
        )
        if sample_dt > duration:
            raise InputError(
                f"sample interval {sample_dt:g} s is longer than the duration {duration:g} s; "
                "choose a sample interval sample_dt <= duration",
                parameter="sample_dt",
            )
        intervals = duration / sample_dt * (1.0 + 1e-12)
        if not intervals < MAX_SAMPLES:
            # refused here, before any array (or an int of an infinite float) is made; the run
            # budget (swingspring_mj.check_run) refuses far smaller counts with an estimate
            raise InputError(
                f"a duration of {duration:g} s sampled every {sample_dt:g} s would keep "
                f"{intervals:.3g} samples, more than any computer holds (the limit is "
                f"{MAX_SAMPLES:.0e}); "
                "shorten the duration or sample less often",
                parameter="duration",
            )
        n = math.floor(intervals) + 1
        return cls(duration=duration, sample_dt=sample_dt, n=n)

    @property
    def times(self) -> NDArray[np.float64]:
        """Sample times ``k * sample_dt``, s, shape (n,)."""
        return np.arange(self.n, dtype=float) * self.sample_dt

    def steps_per_sample(self, dt: float) -> int:
        """``sample_dt / dt`` as an integer; refuses a sample interval that is not a multiple."""
        ratio = self.sample_dt / dt
        stride = round(ratio)
        if stride < 1 or abs(ratio - stride) > _MULTIPLE_RTOL * ratio:
            lower = max(1, math.floor(ratio)) * dt
            raise InputError(
                f"sample interval {self.sample_dt:g} s is not a multiple of the time step "
                f"{dt:g} s (ratio {ratio:.6g}); use e.g. a sample interval of {lower:g} s or a "
                "time step dt that divides it",
                parameter="sample_dt",
            )
        return stride
