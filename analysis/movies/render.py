"""MuJoCo movies of the swinging spring: ``swingspring render``.

Frames are drawn with ``mujoco.Renderer`` from ``models/scene.xml`` (built for the run's
parameters) along a stored trajectory: for every frame the bob's position is interpolated at
the frame time (cubic Hermite on the samples), turned into ``qpos`` with
:func:`~swingspring_mj.paper_to_qpos_qvel` and put through ``mj_forward``; physics is never
re-stepped at the frame rate. Two views, side by side or alone:

- **side**: a perspective camera looking along +y at the whole spring (x to the right, z up);
  the tendon ``spring_coil`` shows the spring stretch.
- **top**: an orthographic camera looking down the vertical onto the swing plane (x to the
  right, y up in the image), centred on the equilibrium point, with the equilibrium
  cross-hair and the swing plane's major axis (from the conic fit) drawn in.

The paper's amplitudes are ~1 cm on a 1 m spring, invisible at true scale (and hidden by the
bob's 5 cm sphere). The displacement from the equilibrium point is therefore drawn
**exaggerated** by a factor ``E`` (default: the 1-2-5 value that makes the largest excursion
about a quarter of the spring; ``exaggerate=1`` is true scale). The scaling is isotropic, so
angles (the azimuth) are unchanged; the overlay says ``motion x E``. The bob's sphere is
drawn smaller when the scaled excursion is small.

A fading **trail** of the bob (the last ``trail`` seconds) is drawn in the 3-D scene, so both
cameras project it; the overlay (time, azimuth from the conic fit of the whole run, speed,
exaggeration, view names) is drawn with Pillow. The parts live in their own modules:
:mod:`._scene` (model and cameras), :mod:`._trail` (the trail), :mod:`._overlay` (guides and
text); :class:`SpringRenderer` puts them together frame by frame.

Cost (software OpenGL, 2 cores; see ``benchmarks/bench_render.py``): shadows and
multisampling dominate. Quality ``medium`` (default) keeps shadows at a 1024 map without
multisampling; ``high`` is the model's own 4096 map with 4x multisampling; ``low`` drops
shadows and reflections.
"""

from __future__ import annotations

import math
import os
import warnings

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.analysis.movies._overlay import TextOverlay, TopViewGuides
from swingspring_mj.analysis.movies._scene import (
    QUALITIES,
    VIEWS,
    ViewRenderer,
    build_scene,
    check_look,
)
from swingspring_mj.analysis.movies._trail import TRAIL_RGB, Trail
from swingspring_mj.analysis.movies._video import (
    AzimuthSeries,
    MovieTiming,
    azimuth_series,
    check_trail,
    encode_frames,
    interpolate_state,
)
from swingspring_mj.core._errors import InputError
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._trajectory import Trajectory
from swingspring_mj.core._validate import positive_finite

__all__ = [
    "QUALITIES",
    "TRAIL_RGB",
    "VIEWS",
    "SpringRenderer",
    "auto_exaggeration",
    "chain_states",
    "check_exaggeration",
    "ensure_rendering",
    "render_movie",
]

#: Largest scaled excursion |E pos| accepted, in units of the equilibrium length l.
_MAX_SCALED_EXCURSION = 0.6
#: Target of the automatic exaggeration: largest horizontal excursion = this times l.
_AUTO_EXCURSION = 0.25


# ----------------------------------------------------------------------------- headless GL
def ensure_rendering() -> str:
    """Make MuJoCo render offscreen without a display; returns the ``MUJOCO_GL`` used.

    Uses :func:`swingspring_mj.analysis._headless.configure_headless` (EGL, then OSMesa, each
    probed in a subprocess so that a failed attempt cannot spoil this process).

    Raises
    ------
    SwingSpringError
        If neither backend can create an OpenGL context, naming the missing system library.
    """
    try:
        from swingspring_mj.analysis._headless import configure_headless
    except ImportError:  # the harness is not installed: choose like it would, without probing
        os.environ.setdefault("MUJOCO_GL", "egl")
        os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
        return os.environ["MUJOCO_GL"]
    asked = os.environ.get("MUJOCO_GL", "").strip().lower()
    result = configure_headless()
    if result.backend is not None and asked and asked != result.backend:
        warnings.warn(result.message, stacklevel=2)
    if result.backend is None:
        try:
            from swingspring_mj.analysis._headless import _explain

            reasons = "; ".join(_explain(b, r) for b, r in result.tried)
        except ImportError:  # pragma: no cover - older harness
            reasons = result.message
        raise InputError(
            f"cannot render: MuJoCo offscreen rendering is unavailable ({reasons}); "
            "swing-plane movies need no OpenGL"
        )
    return result.backend


# ----------------------------------------------------------------------------- geometry
def _nice_floor(x: float) -> float:
    """Largest 1-2-5 value (..., 0.5, 1, 2, 5, 10, ...) not above ``x``."""
    decade = 10.0 ** math.floor(math.log10(x))
    for base in (5.0, 2.0, 1.0):
        if base * decade <= x * (1.0 + 1e-12):
            return base * decade
    return decade  # pragma: no cover


def auto_exaggeration(traj: Trajectory) -> float:
    """The default display scale of the motion: a 1-2-5 value (at least 1) that makes the
    largest horizontal excursion about a quarter of ``l`` (and the largest excursion of any
    kind at most 0.3 ``l``)."""
    l = traj.params.l
    r_max = float(np.max(np.hypot(traj.x, traj.y)))
    d_max = float(np.max(np.linalg.norm(traj.pos, axis=1)))
    if d_max == 0.0:
        return 1.0
    want = _AUTO_EXCURSION * l / r_max if r_max > 0 else math.inf
    want = min(want, 0.3 * l / d_max)
    return max(1.0, _nice_floor(want))


def check_exaggeration(exaggerate: float) -> float:
    """The display scale of the motion as a float: positive and finite."""
    return positive_finite(exaggerate, "exaggeration", "times true scale", parameter="exaggerate")


def _limit_exaggeration(traj: Trajectory, exaggerate: float) -> float:
    """``exaggerate``, checked, and refused if it would draw the bob up to the pivot."""
    e = check_exaggeration(exaggerate)
    d_max = float(np.max(np.linalg.norm(traj.pos, axis=1)))
    limit = _MAX_SCALED_EXCURSION * traj.params.l
    if e * d_max > limit:
        raise InputError(
            f"exaggeration {e:g} draws the largest excursion {d_max:.3g} m as {e * d_max:.3g} m, "
            f"more than {_MAX_SCALED_EXCURSION:g} l = {limit:.3g} m (the bob would swing up to "
            f"the pivot); use an exaggeration of {limit / d_max:.3g} or less",
            parameter="exaggerate",
        )
    return e


class SpringRenderer:
    """Renders frames of the swinging spring along a trajectory.

    Parameters
    ----------
    traj : Trajectory
        Any engine's trajectory (positions from the equilibrium point, paper coordinates).
    width, height : int
        Frame size, pixels. With ``view="both"`` each view is half the width.
    view : {"both", "side", "top"}
        Which cameras.
    exaggerate : float, optional
        Display scale of the displacement from the equilibrium point (default
        :func:`auto_exaggeration`).
    trail : float
        Length of the fading trail, simulated s (0 for none).
    quality : {"low", "medium", "high"}
        Shadows, reflections and multisampling (cost; see the module notes).
    overlay : bool
        Draw the text overlay.
    speed : float, optional
        Simulated seconds per movie second, shown in the overlay.
    azimuth : AzimuthSeries, optional
        The swing plane's azimuth (default: the conic fit of ``traj``, measured once).
    axis : bool
        Draw the equilibrium cross-hair and the major axis of the swing plane in the top view.

    Use as a context manager (or call :meth:`close`) to free the OpenGL context.
    """

    def __init__(
        self,
        traj: Trajectory,
        *,
        width: int = 640,
        height: int = 360,
        view: str = "both",
        exaggerate: float | None = None,
        trail: float = 8.0,
        quality: str = "medium",
        overlay: bool = True,
        speed: float | None = None,
        azimuth: AzimuthSeries | None = None,
        axis: bool = True,
        options=None,
        qpos: NDArray[np.float64] | None = None,
    ) -> None:
        check_look(view, quality)
        if options is not None and options.is_point_mass:
            options = None
        if options is not None and qpos is None:
            qpos = chain_states(traj, options)
        self.options = options
        self._qpos = None if qpos is None else np.asarray(qpos, dtype=float)
        self.traj = traj
        self.params: SpringParams = traj.params
        self.width, self.height = int(width), int(height)
        self.view = view
        self.trail = check_trail(trail)
        self.overlay = overlay
        self.axis = axis
        self.speed = speed
        self.exaggerate = _limit_exaggeration(
            traj, auto_exaggeration(traj) if exaggerate is None else exaggerate
        )
        self.azimuth = azimuth if azimuth is not None else azimuth_series(traj)
        scene = build_scene(
            traj,
            exaggerate=self.exaggerate,
            view=view,
            quality=quality,
            width=width,
            height=height,
            options=options,
        )
        self._scene = scene
        self._views = ViewRenderer(scene, self.height)
        self.model, self.data = scene.model, self._views.data
        trail_lines = Trail(traj, self.trail, self.exaggerate, scene.equilibrium, self.height)
        guides = TopViewGuides(scene, self.azimuth, self.exaggerate, self.height)
        # the guides first, so the trail is drawn over them
        self._lines = {
            p.name: ([guides] if p.decorations and axis else []) + [trail_lines]
            for p in scene.panels
        }
        self._text = TextOverlay(
            scene, self.width, self.height, self.exaggerate, speed, self.azimuth
        )

    def frame(self, t: float) -> NDArray[np.uint8]:
        """The frame at simulated time ``t`` (s), shape ``(height, width, 3)``, uint8."""
        t = float(t)
        if self._qpos is not None:
            self._views.pose_chain(self._chain_qpos(t), self.exaggerate)
        else:
            pos, _ = interpolate_state(self.traj, t)
            self._views.pose(self.exaggerate * pos, self.params)
        panels = self._scene.panels
        images = [self._views.render(p, t, self._lines[p.name]) for p in panels]
        img = images[0] if len(images) == 1 else np.hstack(images)
        return self._text.draw(img, t) if self.overlay else img

    def _chain_qpos(self, t: float) -> NDArray[np.float64]:
        """The chain's ``qpos`` at ``t`` (s): linear between samples (``mj_integratePos`` along
        the difference, so the balls' quaternions stay unit)."""
        import mujoco

        tt = self.traj.t
        t = min(max(t, float(tt[0])), float(tt[-1]))
        i = int(np.clip(np.searchsorted(tt, t, side="right") - 1, 0, tt.size - 2))
        s = (t - tt[i]) / (tt[i + 1] - tt[i])
        model = self.model
        dq = np.zeros(model.nv)
        mujoco.mj_differentiatePos(model, dq, 1.0, self._qpos[i], self._qpos[i + 1])
        q = self._qpos[i].copy()
        mujoco.mj_integratePos(model, q, s * dq, 1.0)
        return q

    def close(self) -> None:
        self._views.close()

    def __enter__(self) -> SpringRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def chain_states(traj: Trajectory, options) -> NDArray[np.float64]:
    """The chain's sampled ``qpos`` of a real-spring trajectory, re-simulated from its initial
    state and settings (the trajectory stores the bob only). Pass the ``qpos`` of
    :func:`~swingspring_mj.core._spring_options.run_real_spring` to skip this run."""
    from swingspring_mj.core._spring_options import run_real_spring

    settings = traj.settings or {}
    run = run_real_spring(
        traj.initial_state,
        traj.params,
        options,
        duration=traj.duration,
        dt=settings.get("dt"),  # None: the default step of these options
        sample_dt=settings.get("sample_dt", float(traj.t[1] - traj.t[0])),
        integrator=settings.get("integrator", "RK4"),
    )
    if run.qpos.shape[0] != traj.t.size:
        raise InputError(
            f"the re-simulated chain has {run.qpos.shape[0]} samples, the trajectory "
            f"{traj.t.size}; pass qpos= from run_real_spring"
        )
    return run.qpos


# ----------------------------------------------------------------------------- movie
def render_movie(
    traj: Trajectory,
    request,
    timing: MovieTiming,
    *,
    view: str = "both",
    exaggerate: float | None = None,
    trail: float = 8.0,
    quality: str = "medium",
    progress: bool | None = None,
    options=None,
    qpos: NDArray[np.float64] | None = None,
) -> dict[str, float]:
    """Render ``traj`` into the movie ``request`` (from ``check_movie_request``) at ``timing``.

    ``options`` (a real spring's ``SpringOptions``) draws the segmented coil and the finite
    bob, posed from ``qpos`` (the sampled states of ``run_real_spring``; re-simulated when
    not given).

    Returns a summary: frames, wall time of rendering and encoding (s), frames per second,
    the exaggeration used.
    """
    times = timing.times
    with SpringRenderer(
        traj,
        width=request.width,
        height=request.height,
        view=view,
        exaggerate=exaggerate,
        trail=trail,
        quality=quality,
        speed=timing.speed,
        options=options,
        qpos=qpos,
    ) as renderer:
        summary = encode_frames(
            renderer.frame, times, request, timing.fps, label="render", progress=progress
        )
        summary["exaggerate"] = renderer.exaggerate
    return summary
