"""The one result type every engine returns."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._state import InitialState

__all__ = ["OwnFrequencies", "Trajectory"]

#: The ``settings`` keys that mirror the typed fields (the serialised form: files written by
#: :func:`~swingspring_mj.save_trajectory` keep them, and files written before the fields
#: existed load into them).
_SWING_KEY, _BOUNCE_KEY, _KNOWN_KEY = "swing_rad_s", "bounce_rad_s", "params_known"


@dataclass(frozen=True)
class OwnFrequencies:
    """A spring's own small-oscillation frequencies, from its linearised model.

    A real spring (massive coil, finite bob) swings and bounces at neither ``sqrt(g/l)`` nor
    ``sqrt(k/m)``; these are the frequencies it has.

    Attributes
    ----------
    swing_rad_s : float
        Pendular (swing) angular frequency, rad/s.
    bounce_rad_s : float
        Vertical (bounce) angular frequency, rad/s.
    """

    swing_rad_s: float
    bounce_rad_s: float

    def __post_init__(self) -> None:
        for name in ("swing_rad_s", "bounce_rad_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
                raise TypeError(f"OwnFrequencies.{name} must be a number; got {value!r}")
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(
                    f"OwnFrequencies.{name} = {value!r} rad/s; a frequency must be finite and > 0"
                )


def _frozen(a: NDArray | None) -> NDArray | None:
    if a is None:
        return None
    if isinstance(a, np.ndarray) and a.ndim and a.size and not any(a.strides):
        # a constant (measured data's NaN velocities): a read-only broadcast of a copy of its
        # value, not n copies (2M samples: 48 MB)
        return np.broadcast_to(np.array(a.flat[0], dtype=a.dtype), a.shape)
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A sampled trajectory of the swinging spring in paper coordinates.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times, s; ``t[0] = 0`` is the initial state.
    pos : ndarray, shape (n, 3)
        ``(x, y, z)`` from the equilibrium point, m, ``z`` upward.
    vel : ndarray, shape (n, 3)
        Velocities, m/s.
    energy : ndarray, shape (n,)
        Energy in J, with the definition that fits the engine (``energy_kind``): the full
        energy relative to the resting state for ``mujoco`` and ``exact``; ``m`` times the cubic
        ``E`` of section 2 for ``cubic``; the full energy of the reconstructed motion for the
        modulation-theory engines.
    angular_momentum : ndarray, shape (n,)
        Vertical angular momentum ``m (x vy - y vx)``, kg m^2/s.
    engine : str
        Name of the engine that made it.
    params : SpringParams
        The parameters used (read back from the compiled model for ``mujoco``).
    initial_state : InitialState
        The state at ``t = 0``.
    settings : dict
        The numerical settings (time step, tolerances, ...), JSON-serialisable.
    envelopes : ndarray of complex, shape (n, 3) or None
        The modulation envelopes ``(a, b, c)`` in m (``x = Re[a exp(i omega_R t)]``, ...), for
        the engines that carry them.
    energy_kind : str
        What ``energy`` means, in words.
    own_frequencies : OwnFrequencies or None
        The spring's own small-oscillation frequencies, rad/s, where ``params`` do not give
        them (a real spring's run: from its linearised MuJoCo model); None where the
        parameters' ``omega_R``, ``omega_Z`` are the frequencies (the point mass, the theory
        engines, data).
    params_known : bool
        False for measured data, whose ``params`` are placeholders (the reader does not know
        the spring); True for a simulation.

    Notes
    -----
    ``settings`` mirrors the two typed fields under the keys ``"swing_rad_s"``,
    ``"bounce_rad_s"`` and ``"params_known"`` (the latter only when False): that is the form a
    saved trajectory keeps, and a ``settings`` that carries those keys (a file written before
    the fields, a reader that records them there) fills the fields. A field and a ``settings``
    key that disagree are refused.
    """

    t: NDArray[np.float64]
    pos: NDArray[np.float64]
    vel: NDArray[np.float64]
    energy: NDArray[np.float64]
    angular_momentum: NDArray[np.float64]
    engine: str
    params: SpringParams
    initial_state: InitialState
    settings: dict[str, Any] = field(default_factory=dict)
    envelopes: NDArray[np.complex128] | None = None
    energy_kind: str = ""
    own_frequencies: OwnFrequencies | None = None
    params_known: bool = True

    def __post_init__(self) -> None:
        self._sync_settings()
        n = np.shape(self.t)[0]
        for name, shape in (
            ("pos", (n, 3)),
            ("vel", (n, 3)),
            ("energy", (n,)),
            ("angular_momentum", (n,)),
        ):
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"Trajectory.{name} has shape {np.shape(getattr(self, name))}")
        if self.envelopes is not None and np.shape(self.envelopes) != (n, 3):
            raise ValueError(f"Trajectory.envelopes has shape {np.shape(self.envelopes)}")
        for name in ("t", "pos", "vel", "energy", "angular_momentum", "envelopes"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))

    def _sync_settings(self) -> None:
        """Fill the typed fields from ``settings`` and mirror them into it (class Notes)."""
        settings, changed = dict(self.settings or {}), False
        own = self.own_frequencies
        if own is not None and not isinstance(own, OwnFrequencies):
            raise TypeError(
                f"Trajectory.own_frequencies must be an OwnFrequencies or None; got {own!r}"
            )
        stored = (settings.get(_SWING_KEY), settings.get(_BOUNCE_KEY))
        if own is None and None not in stored:
            own = OwnFrequencies(float(stored[0]), float(stored[1]))
        elif own is not None:
            if stored != (None, None) and stored != (own.swing_rad_s, own.bounce_rad_s):
                raise ValueError(
                    f"Trajectory.own_frequencies {own} disagrees with settings "
                    f"{_SWING_KEY}, {_BOUNCE_KEY} = {stored}; give one of them"
                )
            changed = stored == (None, None)
            settings[_SWING_KEY], settings[_BOUNCE_KEY] = own.swing_rad_s, own.bounce_rad_s
        if not isinstance(self.params_known, (bool, np.bool_)):
            raise TypeError(f"Trajectory.params_known must be a bool; got {self.params_known!r}")
        known = bool(self.params_known) and bool(settings.get(_KNOWN_KEY, True))
        if not known and settings.get(_KNOWN_KEY, True) is not False:
            settings[_KNOWN_KEY], changed = False, True
        if changed:
            object.__setattr__(self, "settings", settings)
        object.__setattr__(self, "own_frequencies", own)
        object.__setattr__(self, "params_known", known)

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.t.shape[0])

    @property
    def duration(self) -> float:
        """Time of the last sample, s."""
        return float(self.t[-1])

    @property
    def x(self) -> NDArray[np.float64]:
        return self.pos[:, 0]

    @property
    def y(self) -> NDArray[np.float64]:
        return self.pos[:, 1]

    @property
    def z(self) -> NDArray[np.float64]:
        return self.pos[:, 2]

    def __repr__(self) -> str:
        return (
            f"Trajectory(engine={self.engine!r}, n={self.n}, duration={self.duration:g} s, "
            f"envelopes={'yes' if self.envelopes is not None else 'no'})"
        )
