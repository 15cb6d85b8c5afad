"""swingspring-mj: the resonant swinging spring of Holm & Lynch in MuJoCo, with reference engines.

The public API speaks physical units (s, m, kg, rad/s). Implementation lives in private modules;
this file only re-exports.
"""

from ._closed_form import ClosedFormSolution
from ._closed_form_engine import closed_form_solution
from ._conic import ConicFit, conic_fit
from ._ellipse import InstantaneousEllipse, instantaneous_ellipse, unwrap_azimuth
from ._engines import ENGINES, simulate
from ._envelopes import (
    Invariants,
    envelopes_from_state,
    from_threewave,
    invariants,
    reconstruct,
    threewave_invariants,
    to_threewave,
)
from ._errors import SwingSpringError
from ._exact import angular_momentum, full_energy
from ._io import read_trajectory, write_trajectory
from ._measure import measure_precession, precession_report, theory_prediction
from ._model import (
    MODEL_PATH,
    SCENE_PATH,
    build_model,
    build_spec,
    params_from_model,
    pivot_height,
)
from ._modulation import SmallAmplitudeWarning
from ._params import PAPER_PARAMS, SpringParams
from ._precession import PrecessionResult, horizontal_envelope, precession
from ._rotating import (
    omega_general,
    omega_lynch,
    rotating_frame_rhs,
    theta_lynch,
    theta_per_period_exact,
)
from ._state import PAPER_STATE, InitialState, paper_to_qpos_qvel, qpos_qvel_to_paper
from ._trajectory import Trajectory

__version__ = "0.1.0"

__all__ = [
    "ENGINES",
    "MODEL_PATH",
    "PAPER_PARAMS",
    "PAPER_STATE",
    "SCENE_PATH",
    "ClosedFormSolution",
    "ConicFit",
    "InitialState",
    "InstantaneousEllipse",
    "Invariants",
    "PrecessionResult",
    "SmallAmplitudeWarning",
    "SpringParams",
    "SwingSpringError",
    "Trajectory",
    "__version__",
    "angular_momentum",
    "build_model",
    "build_spec",
    "closed_form_solution",
    "conic_fit",
    "envelopes_from_state",
    "from_threewave",
    "full_energy",
    "horizontal_envelope",
    "instantaneous_ellipse",
    "invariants",
    "measure_precession",
    "omega_general",
    "omega_lynch",
    "paper_to_qpos_qvel",
    "params_from_model",
    "pivot_height",
    "precession",
    "precession_report",
    "qpos_qvel_to_paper",
    "read_trajectory",
    "reconstruct",
    "rotating_frame_rhs",
    "simulate",
    "theory_prediction",
    "theta_lynch",
    "theta_per_period_exact",
    "threewave_invariants",
    "to_threewave",
    "unwrap_azimuth",
    "write_trajectory",
]
