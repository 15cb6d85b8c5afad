"""Import MuJoCo for computing, whatever ``MUJOCO_GL`` holds - when the program asks for it.

``import mujoco`` imports its OpenGL-context module, which reads ``MUJOCO_GL`` and raises
``RuntimeError: invalid value for environment variable MUJOCO_GL`` for a value it does not know
(``MUJOCO_GL=nonsense``). Commands that draw nothing (``info``, ``simulate``, ``precession``,
``compare``, ``sweep``, ``measure``) must not depend on it. Importing this module, or calling
:func:`import_mujoco`, changes nothing in ``os.environ``: the programs that want the tolerance
ask for it with :func:`prepare_mujoco_import` before anything imports mujoco (the console
entry point, a sweep's chunk task). It imports mujoco at once with ``MUJOCO_GL=disable`` when
the user's value would be refused and puts the user's value back afterwards, so a later render
(:mod:`swingspring_mj.analysis._headless`) still sees it, probes it and reports what to set
instead; with an acceptable value it does nothing (start-up stays light).
"""

from __future__ import annotations

import os
import platform
import sys
from types import ModuleType

__all__ = [
    "KNOWN_BACKENDS",
    "import_mujoco",
    "known_backends",
    "prepare_mujoco_import",
    "refused_backend",
]

#: Values MuJoCo's ``gl_context`` accepts on every system ("" = its default).
_COMMON = ("disable", "disabled", "off", "false", "0", "enable", "enabled", "on", "true", "1")
_COMMON += ("glfw", "")
#: The backends it accepts on each system, besides :data:`_COMMON`.
KNOWN_BACKENDS: dict[str, tuple[str, ...]] = {
    "Linux": ("glx", "egl", "osmesa"),
    "Windows": ("wgl",),
    "Darwin": ("cgl",),
}


def known_backends(system: str | None = None) -> tuple[str, ...]:
    """The rendering backends MuJoCo knows on ``system`` (default this one), e.g. ``egl``."""
    return ("glfw", *KNOWN_BACKENDS.get(system or platform.system(), ()))


def refused_backend(value: str | None = None) -> str | None:
    """``MUJOCO_GL`` (normalised, default the environment's) if ``import mujoco`` would refuse it.

    ``None`` when the value is acceptable (or unset). Mirrors the check in
    ``mujoco/rendering/classic/gl_context.py``.
    """
    raw = os.environ.get("MUJOCO_GL", "") if value is None else value
    normalised = raw.lower().strip()
    if normalised in _COMMON or normalised in KNOWN_BACKENDS.get(platform.system(), ()):
        return None
    return normalised


def import_mujoco() -> ModuleType:
    """``mujoco``, imported as it is (``os.environ`` untouched); once imported, returned as is.

    Raises
    ------
    RuntimeError
        If ``MUJOCO_GL`` holds a value ``import mujoco`` refuses and :func:`prepare_mujoco_import`
        was not called first: the message names the value, the accepted ones and the fixes.
    """
    module = sys.modules.get("mujoco")
    if module is not None:
        return module
    refused = refused_backend()
    if refused is not None:
        accepted = ", ".join(known_backends())
        raise RuntimeError(
            f"MUJOCO_GL={refused!r} is not a rendering backend MuJoCo knows ({accepted}, or "
            "disable); unset it or set one of those, or call "
            "swingspring_mj.core._mujoco_gl.prepare_mujoco_import() before the first use of "
            "MuJoCo to compute without rendering"
        )
    import mujoco

    return mujoco


def prepare_mujoco_import() -> bool:
    """Make MuJoCo importable for computing whatever ``MUJOCO_GL`` holds; True if it imported it.

    Called by the programs that compute (the console entry point, a sweep's chunk task) before
    anything imports mujoco. When ``MUJOCO_GL`` holds a value ``import mujoco`` would refuse,
    imports mujoco now with ``MUJOCO_GL=disable`` (rendering disabled) and restores the user's
    value in ``os.environ`` afterwards, so it is still there for a renderer to probe and
    report. Otherwise (an acceptable or unset value, or mujoco already imported) it does
    nothing and imports nothing.
    """
    if "mujoco" in sys.modules or refused_backend() is None:
        return False
    user_value = os.environ["MUJOCO_GL"]
    os.environ["MUJOCO_GL"] = "disable"
    try:
        import mujoco  # noqa: F401
    finally:
        os.environ["MUJOCO_GL"] = user_value
    return True
