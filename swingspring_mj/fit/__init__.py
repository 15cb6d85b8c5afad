"""Identify the swinging spring of a clip with MuJoCo's ``mujoco.sysid`` (``swingspring fit``).

See :mod:`swingspring_mj.fit._fit` and docs/fit.md. The names load lazily, so importing the
package (``swingspring fit --help``) imports neither MuJoCo nor scipy.
"""

from __future__ import annotations

import importlib
from typing import Any

from swingspring_mj.fit._names import ALIASES, DEFAULT_FREE, SHARED

__all__ = ["ALIASES", "DEFAULT_FREE", "SHARED", "FitResult", "fit_clip"]


def __getattr__(name: str) -> Any:
    if name in ("FitResult", "fit_clip"):
        return getattr(importlib.import_module("swingspring_mj.fit._fit"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
