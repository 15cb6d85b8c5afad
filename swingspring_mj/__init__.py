"""swingspring-mj: the resonant swinging spring of Holm & Lynch in MuJoCo, with reference engines.

The public API speaks physical units (s, m, kg, rad/s). Implementation lives in private modules;
this file only re-exports.
"""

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
from ._model import MODEL_PATH, SCENE_PATH, build_model, build_spec, params_from_model
from ._modulation import SmallAmplitudeWarning
from ._params import PAPER_PARAMS, SpringParams
from ._state import PAPER_STATE, InitialState, paper_to_qpos_qvel, qpos_qvel_to_paper
from ._trajectory import Trajectory

__version__ = "0.1.0"

__all__ = [
    "ENGINES",
    "MODEL_PATH",
    "PAPER_PARAMS",
    "PAPER_STATE",
    "SCENE_PATH",
    "InitialState",
    "Invariants",
    "SmallAmplitudeWarning",
    "SpringParams",
    "SwingSpringError",
    "Trajectory",
    "__version__",
    "angular_momentum",
    "build_model",
    "build_spec",
    "envelopes_from_state",
    "from_threewave",
    "full_energy",
    "invariants",
    "params_from_model",
    "paper_to_qpos_qvel",
    "qpos_qvel_to_paper",
    "read_trajectory",
    "reconstruct",
    "simulate",
    "threewave_invariants",
    "to_threewave",
    "write_trajectory",
]
