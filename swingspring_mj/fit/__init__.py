"""Identify the swinging spring of a clip with MuJoCo's ``mujoco.sysid`` (``swingspring fit``).

See :mod:`swingspring_mj.fit._fit` and docs/fit.md.
"""

from swingspring_mj.fit._fit import ALIASES, DEFAULT_FREE, FitResult, fit_clip

__all__ = ["ALIASES", "DEFAULT_FREE", "FitResult", "fit_clip"]
