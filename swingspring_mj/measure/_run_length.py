"""How long a run must last for its precession to be measured, in modulation cycles, and how
short a modulation cycle may be: a light module (no scipy), so that the sweep's parent process
checks its points' durations and sampling without importing the measurement, and the windowed
measurement of tracked data runs without scipy (:mod:`._precession` re-exports them)."""

from __future__ import annotations

__all__ = ["MIN_CYCLE_IN_PERIODS", "MIN_SAMPLES_PER_PERIOD", "RUN_CYCLES"]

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

#: Fewest samples per pendular period ``2 pi / omega_R`` the measurement takes: the sampling
#: interval may be at most a fifth of a period. The three-point conic fit needs three samples
#: in three directions through the centre, and at a quarter period the first and third sample
#: of every triple are antipodal (phases 0 and 180 degrees): the fit is degenerate there and
#: ill-conditioned close to it, whatever the sampling of the slow motion. Paper's spring,
#: ``exact``, 1000 s, step error against 40 samples per period: below 2e-5 deg down to 5
#: samples, 5e-5 at 4.2, 3.5e-3 at 4.1 and 8e-3 at 4 (889 triples bridged, steps scattering
#: by 0.46 deg); at 4 times the paper's amplitude 8e-6 deg at 5 and 35 deg (the sign lost) at
#: 4; a 1 cm spring at the default 0.05 s (4.0 samples) was off by 0.035 deg without a word.
MIN_SAMPLES_PER_PERIOD = 5.0
