"""Measurement layer: the instantaneous ellipse, the three-point conic fit and the stepwise
precession per modulation cycle, on any :class:`~swingspring_mj.Trajectory`.

Depends on :mod:`swingspring_mj.core` and :mod:`swingspring_mj.theory` (for the theory value
printed beside a measurement). ``measure_precession`` is re-exported at the top level.
"""

from __future__ import annotations

from swingspring_mj._lazy import lazy_namespace

_EXPORTS = {
    "ConicFit": "swingspring_mj.measure._conic",
    "conic_fit": "swingspring_mj.measure._conic",
    "InstantaneousEllipse": "swingspring_mj.measure._ellipse",
    "instantaneous_ellipse": "swingspring_mj.measure._ellipse",
    "unwrap_azimuth": "swingspring_mj.measure._ellipse",
    "PrecessionMeasurement": "swingspring_mj.measure._result",
    "PrecessionResult": "swingspring_mj.measure._precession",
    "horizontal_envelope": "swingspring_mj.measure._precession",
    "precession": "swingspring_mj.measure._precession",
    "IrregularPrecessionWarning": "swingspring_mj.measure._measure",
    "AmbiguousSenseWarning": "swingspring_mj.measure._measure",
    "check_azimuth_source": "swingspring_mj.measure._measure",
    "measure_precession": "swingspring_mj.measure._measure",
    "precession_report": "swingspring_mj.measure._measure",
    "theory_prediction": "swingspring_mj.measure._measure",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
