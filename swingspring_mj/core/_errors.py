"""The exceptions of the package: bad input, and a run that failed.

:class:`SwingSpringError` is the base a caller catches for anything the package refuses or
fails at; :class:`InputError` (also a ``ValueError``) is a value the package cannot take, found
before anything runs; :class:`RunFailed` (also a ``RuntimeError``) is a run that was started on
valid input and did not produce a result: it diverged, the bob went through the pivot, or an
invariant drifted beyond what its integrator delivers. The CLI exits 2 for the first and 1 for
the second, each with one line and no traceback.
"""

from __future__ import annotations

__all__ = ["InputError", "RunFailed", "SwingSpringError"]


class SwingSpringError(Exception):
    """Bad input or a failed run, with a message that names the value and the fix.

    The message speaks of physical quantities (``duration``, ``mass m``), never of command-line
    flags: ``parameter`` names the quantity at fault (the keyword of the Python API, e.g.
    ``"duration"``, ``"m"``, ``"state"``), and the CLI, which alone knows its flags, adds the
    flag to the message. The CLI catches exactly this type and prints it without a traceback.
    """

    def __init__(self, message: str, *, parameter: str | None = None) -> None:
        super().__init__(message)
        self.parameter = parameter


class InputError(SwingSpringError, ValueError):
    """A value the package cannot take (type, range, combination), refused before any run."""


class RunFailed(SwingSpringError, RuntimeError):
    """A run on valid input that produced no result: it diverged, went through the pivot, or
    broke its invariants. ``parameter`` names what to change (``"dt"``, ``"state"``)."""
