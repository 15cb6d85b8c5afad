"""How long a run must last for its precession to be measured, in modulation cycles, and how
short a modulation cycle may be: a light module (no scipy), so that the sweep's parent process
checks its points' durations without importing the measurement, and the windowed measurement
of tracked data runs without scipy (:mod:`._precession` re-exports both)."""

from __future__ import annotations

__all__ = ["MIN_CYCLE_IN_PERIODS", "RUN_CYCLES"]

#: Run length recommended per modulation cycle (and the shortest a sweep point should last): two
#: cycles plus the plateau windows and the rise to the first maximum.
RUN_CYCLES = 2.5

#: Shortest modulation cycle accepted, in pendular periods (the paper's case: 84): the one floor
#: of every measurement. A modulation cycle spans many pendular periods (its rate
#: ``kappa sqrt(N) << omega_R``); maxima of the horizontal amplitude closer than this are the fast
#: ripple of a shallow modulation or the beat of a detuned spring (period ``2 pi / |sigma|``,
#: below this floor once ``|omega_Z / (2 omega_R) - 1| > 1 / (2 MIN_CYCLE_IN_PERIODS)``), which
#: exchange little energy between bounce and swing: no stepwise precession.
MIN_CYCLE_IN_PERIODS = 5.0
