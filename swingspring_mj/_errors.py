"""The one exception type the package raises for bad input or failed runs."""

from __future__ import annotations


class SwingSpringError(ValueError):
    """Bad input or a failed run, with a message that names the value and the fix.

    The CLI catches exactly this type and prints its message without a traceback.
    """
