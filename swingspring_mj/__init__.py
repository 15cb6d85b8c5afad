"""swingspring-mj: the resonant swinging spring of Holm & Lynch in MuJoCo, with reference engines.

This namespace is the core API, in physical units (s, m, kg, rad/s): parameters and states,
the real spring (``SpringOptions``, ``tune``, ``small_oscillations``, ``write_model``), a
spring read from its MJCF file (``load_model_file``, ``ModelFile``),
``simulate`` / ``simulate_batch`` over the engines (``ENGINE_INFO``), ``Trajectory``,
``measure_precession`` and its result, the MJCF model, file I/O, errors (``InputError``,
``RunFailed``) and warnings. The theory (envelopes, modulation
equations, closed form, rotating frame) is :mod:`swingspring_mj.theory`; the measurement's
building blocks (conic fit, instantaneous ellipse) are :mod:`swingspring_mj.measure`.

Names are imported lazily, so ``import swingspring_mj`` costs almost nothing until used.
"""

from __future__ import annotations

from swingspring_mj._lazy import lazy_namespace
from swingspring_mj._version import __version__ as __version__

_EXPORTS = {
    "PAPER_PARAMS": "swingspring_mj.core._params",
    "SpringParams": "swingspring_mj.core._params",
    "PAPER_STATE": "swingspring_mj.core._state",
    "InitialState": "swingspring_mj.core._state",
    "paper_to_qpos_qvel": "swingspring_mj.core._state",
    "qpos_qvel_to_paper": "swingspring_mj.core._state",
    "Trajectory": "swingspring_mj.core._trajectory",
    "OwnFrequencies": "swingspring_mj.core._trajectory",
    "SwingSpringError": "swingspring_mj.core._errors",
    "InputError": "swingspring_mj.core._errors",
    "RunFailed": "swingspring_mj.core._errors",
    "SmallAmplitudeWarning": "swingspring_mj.core._envelopes",
    "full_energy": "swingspring_mj.core._physics",
    "angular_momentum": "swingspring_mj.core._physics",
    "read_trajectory": "swingspring_mj.core._io",
    "write_trajectory": "swingspring_mj.core._io",
    "build_model": "swingspring_mj.core._model",
    "build_spec": "swingspring_mj.core._model",
    "params_from_model": "swingspring_mj.core._model",
    "model_path": "swingspring_mj.core._model",
    "SpringOptions": "swingspring_mj.core.real_spring.options",
    "RunSettings": "swingspring_mj.core._schema",
    "tune": "swingspring_mj.core._tune",
    "TuneResult": "swingspring_mj.core._tune",
    "small_oscillations": "swingspring_mj.core._tune",
    "Modes": "swingspring_mj.core._tune",
    "model_spec": "swingspring_mj.core._mjcf",
    "write_model": "swingspring_mj.core._mjcf",
    "ModelFile": "swingspring_mj.core._model_file",
    "load_model_file": "swingspring_mj.core._model_file",
    "ENGINES": "swingspring_mj._engines",
    "ENGINE_INFO": "swingspring_mj._engines",
    "Engine": "swingspring_mj._engines",
    "check_run": "swingspring_mj._engines",
    "simulate": "swingspring_mj._engines",
    "simulate_batch": "swingspring_mj._engines",
    "PrecessionResult": "swingspring_mj.measure._precession",
    "PrecessionMeasurement": "swingspring_mj.measure._result",
    "IrregularPrecessionWarning": "swingspring_mj.measure._measure",
    "measure_precession": "swingspring_mj.measure._measure",
    "precession_report": "swingspring_mj.measure._measure",
    "TrackedResult": "swingspring_mj.measure._tracked",
    "TrackedMeasurementWarning": "swingspring_mj.measure._tracked",
    "measure_trajectory": "swingspring_mj.measure._tracked",
    "measure_file": "swingspring_mj.measure._files",
    "read_any": "swingspring_mj.measure._tabular",
    "read_tabular": "swingspring_mj.measure._tabular",
    "trajectory_from_arrays": "swingspring_mj.measure._tabular",
}

# Names of the first release that now live in a sub-namespace: still found, with a warning.
_MOVED = {
    **dict.fromkeys(
        [
            "ClosedFormSolution",
            "closed_form_solution",
            "Invariants",
            "envelopes_from_state",
            "from_threewave",
            "invariants",
            "reconstruct",
            "threewave_invariants",
            "to_threewave",
            "omega_general",
            "omega_lynch",
            "rotating_frame_rhs",
            "theta_lynch",
            "theta_per_period_exact",
        ],
        "swingspring_mj.theory",
    ),
    **dict.fromkeys(
        [
            "ConicFit",
            "conic_fit",
            "InstantaneousEllipse",
            "instantaneous_ellipse",
            "unwrap_azimuth",
            "horizontal_envelope",
            "precession",
            "theory_prediction",
        ],
        "swingspring_mj.measure",
    ),
}

__all__ = sorted([*_EXPORTS, "__version__"])
__getattr__, __dir__ = lazy_namespace(
    __name__, _EXPORTS, _MOVED, submodules=("core", "theory", "measure", "analysis", "cli")
)
