"""What a sweep's forkserver imports once, so that no worker pays for it on its first chunk
(issue 24.5): MuJoCo (without rendering), the engines' integrators (scipy's ``solve_ivp``
among them), the measurement and the comparison against the reference. A module that cannot
be imported here is imported by the chunk that needs it, which reports the error there.

The forkserver and its workers only compute, so MuJoCo is imported with ``MUJOCO_GL=disable``
(the user's value put back afterwards): with no GL backend named, ``import mujoco`` loads GLFW,
which starts a Python subprocess to read the GLFW library's version (~0.05 s of CPU).
"""

from __future__ import annotations

import contextlib
import importlib
import os
import sys

MODULES = (
    "swingspring_mj.analysis.sweep.chunk",
    "swingspring_mj._engines",
    "swingspring_mj.measure._measure",
    "swingspring_mj.core._mujoco_engine",
    "swingspring_mj.theory._modulation",
    "swingspring_mj.analysis.compare",
    "swingspring_mj.core._io",
    "scipy.integrate",  # the reference engines' solve_ivp: once here, not once per worker
)


def _import_mujoco_without_gl() -> None:
    if "mujoco" in sys.modules:
        return
    user_value = os.environ.get("MUJOCO_GL")
    os.environ["MUJOCO_GL"] = "disable"
    try:
        import mujoco  # noqa: F401
    finally:
        if user_value is None:
            del os.environ["MUJOCO_GL"]
        else:
            os.environ["MUJOCO_GL"] = user_value


with contextlib.suppress(Exception):
    _import_mujoco_without_gl()
for _name in MODULES:
    with contextlib.suppress(Exception):
        importlib.import_module(_name)
