"""How long a run must last for its precession to be measured, in modulation cycles: a light
module (no scipy), so that the sweep's parent process checks its points' durations without
importing the measurement (:mod:`._precession` re-exports it)."""

from __future__ import annotations

__all__ = ["RUN_CYCLES"]

#: Run length recommended per modulation cycle (and the shortest a sweep point should last): two
#: cycles plus the plateau windows and the rise to the first maximum.
RUN_CYCLES = 2.5
