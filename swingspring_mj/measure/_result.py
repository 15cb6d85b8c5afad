"""The one set of names every precession measurement answers to.

A simulation measured by :func:`swingspring_mj.measure_precession` gives a
:class:`~swingspring_mj.measure._precession.PrecessionResult`; a trajectory or a tracked clip
measured by :func:`swingspring_mj.measure_trajectory` gives a
:class:`~swingspring_mj.TrackedResult`. Each carries details of its own method, and both
implement :class:`PrecessionMeasurement`: the same attribute names, units and meaning for the
seven numbers the JSON reports share. Code that only needs the measurement takes a
``PrecessionMeasurement`` and works with either.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

if TYPE_CHECKING:  # no numpy at import: the JSON report module imports this one
    import numpy as np
    from numpy.typing import NDArray

__all__ = ["MEASUREMENT_ATTRIBUTES", "MEASUREMENT_JSON_KEYS", "PrecessionMeasurement"]

#: The attributes of :class:`PrecessionMeasurement`, in the order of the JSON reports.
MEASUREMENT_ATTRIBUTES = (
    "precession_per_cycle_deg",
    "precession_per_cycle_stderr_deg",
    "modulation_period_s",
    "steps_deg",
    "n_cycles",
    "plateau_times_s",
    "plateau_azimuth_deg",
)

#: The key each attribute has in the ``precession --json``, ``compare --json`` and
#: ``measure --json`` objects (two keys predate the attribute names and stay as they are).
MEASUREMENT_JSON_KEYS = {
    **{name: name for name in MEASUREMENT_ATTRIBUTES},
    "steps_deg": "precession_steps_deg",
    "n_cycles": "cycles",
}


@runtime_checkable
class PrecessionMeasurement(Protocol):
    """A measured precession of the swing plane per modulation cycle.

    Implemented by :class:`~swingspring_mj.measure._precession.PrecessionResult` (a
    simulation, the three-point conic fit) and :class:`~swingspring_mj.TrackedResult` (any
    trajectory or tracked clip, the windowed or the conic method). A plateau is the interval
    around a maximum of the horizontal swing amplitude, where the swing plane holds still; a
    step is the turn of the plane from one plateau to the next.

    Attributes
    ----------
    precession_per_cycle_deg : float
        Mean step per modulation cycle, degrees (signed, + from +x towards +y); NaN where no
        cycle was measured.
    precession_per_cycle_stderr_deg : float or None
        Its standard error, degrees; None where the method gives none (the conic fit of a
        simulation, whose steps are exact up to the sampling).
    modulation_period_s : float
        Mean spacing of the plateau maxima, s.
    steps_deg : ndarray, shape (n_cycles,)
        The individual steps, degrees (JSON key ``precession_steps_deg``).
    n_cycles : int
        Number of complete cycles, the steps' count (JSON key ``cycles``).
    plateau_times_s : ndarray, shape (n_cycles + 1,)
        Times of the maxima with complete plateaus, s.
    plateau_azimuth_deg : ndarray, shape (n_cycles + 1,)
        Azimuth of the swing plane on each plateau, degrees, on the unwrapped branch.
    """

    @property
    def precession_per_cycle_deg(self) -> float: ...

    @property
    def precession_per_cycle_stderr_deg(self) -> float | None: ...

    @property
    def modulation_period_s(self) -> float: ...

    @property
    def steps_deg(self) -> NDArray[np.float64]: ...

    @property
    def n_cycles(self) -> int: ...

    @property
    def plateau_times_s(self) -> NDArray[np.float64]: ...

    @property
    def plateau_azimuth_deg(self) -> NDArray[np.float64]: ...


def deprecated_alias(result: Any, old: str, new: str) -> Any:
    """``getattr(result, new)``, with a :class:`DeprecationWarning` that ``old`` is now
    ``new`` (one name per quantity, the same for every measurement)."""
    cls = type(result).__name__
    warnings.warn(
        f"{cls}.{old} is now {cls}.{new} (one name per quantity, the same for every precession "
        "measurement: see swingspring_mj.measure.PrecessionMeasurement)",
        DeprecationWarning,
        stacklevel=3,
    )
    return getattr(result, new)
