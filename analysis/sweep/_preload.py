"""What a sweep's forkserver imports once, so that no worker pays for it on its first chunk
(issue 24.5): MuJoCo (made importable for computing whatever ``MUJOCO_GL`` holds), the engines'
integrators, the measurement and the comparison against the reference. A module that cannot be
imported here is imported by the chunk that needs it, which reports the error there."""

from __future__ import annotations

import contextlib
import importlib

MODULES = (
    "swingspring_mj.analysis.sweep.chunk",
    "swingspring_mj._engines",
    "swingspring_mj.measure._measure",
    "swingspring_mj.core._mujoco_engine",
    "swingspring_mj.theory._modulation",
    "swingspring_mj.analysis.compare",
    "swingspring_mj.core._io",
)

with contextlib.suppress(Exception):
    from swingspring_mj.core._mujoco_gl import prepare_mujoco_import

    prepare_mujoco_import()
for _name in MODULES:
    with contextlib.suppress(Exception):
        importlib.import_module(_name)
