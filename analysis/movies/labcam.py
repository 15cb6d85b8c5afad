"""Test videos the project makes itself: what a lab camera sees, and the truth beside it.

``swingspring render --camera floor|oblique|side`` draws the scene (``models/scene.xml`` in a
room: a tiled floor, grey walls, a white ceiling, a bracket holding the pivot, soft lights) with
one pinhole camera (:mod:`._labcam_camera`: pose, vertical field of view, resolution) at real
time (one movie second per simulated second) and the displacement at true scale unless
``exaggerate`` says otherwise. The bob is a saturated orange ball, the spring a steel-grey line
from an opaque mount of its scale.

What a real camera adds, in this order, per frame:

1. **Exposure** (motion blur): the frame at time ``t`` integrates ``[t - e/2, t + e/2]``;
   ``subframes`` sharp renders at the midpoints of equal slices are averaged in linear light
   (8-bit values decoded with gamma 2.2, averaged, encoded again). ``e = 0``: one sharp render.
   The first and last frames' exposures are clipped to the run (the bob waits at its first and
   last positions).
2. **Sensor noise**, seeded per frame (``numpy.random.default_rng((seed, frame))``, so a frame's
   noise does not depend on which frames were drawn before it): shot noise, a Poisson count of
   ``full_well`` photo-electrons at full scale (in linear light; 0 = off), then Gaussian read
   noise of ``noise`` grey levels (8-bit values); rounded and clipped to 0..255.
3. **Compression**: H.264 (``libx264``, ``yuv420p``) at the constant rate factor ``crf``.

The truth (:func:`write_truth`), beside the movie ``NAME.mp4``:

- ``NAME.truth.csv``: ``frame, t, x, y, z, u, v`` per frame: the time (s, the exposure's
  middle), the bob's centre as drawn (world frame, m; x and y are the paper's), and its
  projection (pixels, OpenCV's convention: ``(0, 0)`` the centre of the top-left pixel). The
  projected centre of a sphere is not the centre of its image: off the axis the image is an
  ellipse whose centre lies ``~ (r/d)^2`` of the distance from the image centre further out
  (0.25 px at 100 px off-axis for the floor preset); the spring and shading shift a colour
  centroid further; the truth is the projection, not a centroid.
- ``NAME.truth.json``: the camera (pose, intrinsics, field of view), exposure, noise and
  compression, the run (engine, parameters, initial state), the rest position, the homography
  of the horizontal plane through it and the column notes.
- ``NAME.plane.csv``: ``u, v, x, y``: nine points of a 3 x 3 grid in that plane (world x, y,
  m) and their pixels, optionally with a clicking error (``plane_noise`` px, seeded) - what
  ``swingspring track --plane-points`` reads.
- ``NAME.camera.json``: the true intrinsics in the layout of ``swingspring calibrate``.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.analysis._progress import ProgressLine
from swingspring_mj.analysis.movies._labcam_camera import (
    CAMERA_PRESETS,
    ROOM_HALF_L,
    ROOM_HEIGHT_L,
    LabCamera,
    lab_camera,
)
from swingspring_mj.analysis.movies._scene import QUALITIES, Scene, ViewRenderer
from swingspring_mj.analysis.movies._video import (
    MovieRequest,
    MovieTiming,
    interpolate_state,
    open_video_writer,
)
from swingspring_mj.core._errors import InputError
from swingspring_mj.core._io import atomic_output, check_output_path
from swingspring_mj.core._trajectory import Trajectory

__all__ = [
    "BOB_RGB",
    "CAMERA_PRESETS",
    "Exposure",
    "LabCamera",
    "LabRenderer",
    "check_exposure",
    "lab_camera",
    "plane_points",
    "render_lab_movie",
    "truth_paths",
]

#: The bob's colour in the lab scene (RGB of the material, 0..1): saturated orange.
BOB_RGB = (1.0, 0.42, 0.04)
#: The spring's (and a segmented coil's) colour: steel grey.
SPRING_RGB = (0.62, 0.63, 0.66)
_GAMMA = 2.2
_MAX_SUBFRAMES = 64
_DEFAULT_SUBFRAMES = 8


# ----------------------------------------------------------------------------- exposure
@dataclass(frozen=True)
class Exposure:
    """How a frame is exposed and what the sensor adds.

    Attributes
    ----------
    exposure_s : float
        Exposure time, s (0: instantaneous), at most the frame interval.
    subframes : int
        Sharp renders averaged over the exposure (1 when ``exposure_s`` is 0).
    noise : float
        Gaussian read noise, standard deviation in 8-bit grey levels.
    full_well : float
        Photo-electrons at full scale for the shot noise; 0 for none.
    seed : int
        Seed of the noise.
    """

    exposure_s: float = 0.0
    subframes: int = 1
    noise: float = 0.0
    full_well: float = 0.0
    seed: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {
            "exposure_s": self.exposure_s,
            "subframes": self.subframes,
            "read_noise_grey_levels": self.noise,
            "shot_noise_full_well_electrons": self.full_well,
            "seed": self.seed,
        }


def check_exposure(
    fps: float,
    *,
    exposure: float = 0.0,
    subframes: int | None = None,
    noise: float = 0.0,
    full_well: float = 0.0,
    seed: int = 0,
) -> Exposure:
    """Validate the exposure and the noise for a movie of ``fps`` frames/s.

    Raises
    ------
    SwingSpringError
        An exposure that is negative or longer than the frame interval ``1 / fps``, a number of
        sub-frames outside ``1 .. 64``, a negative noise or full well, a seed that is not a
        non-negative integer.
    """
    e = float(exposure)
    interval = 1.0 / float(fps)
    if not math.isfinite(e) or e < 0.0:
        raise InputError(
            f"exposure = {exposure!r} s: must be zero (sharp) or positive", parameter="exposure"
        )
    if e > interval * (1.0 + 1e-9):
        raise InputError(
            f"exposure = {e:g} s is longer than the frame interval 1/{fps:g} = {interval:.4g} s: "
            "a camera cannot expose a frame for longer than it has; use at most "
            f"{interval:.4g} s (half of it, {interval / 2:.4g} s, is a 180-degree shutter)",
            parameter="exposure",
        )
    if subframes is None:
        n = _DEFAULT_SUBFRAMES if e > 0.0 else 1
    else:
        if int(subframes) != subframes or not 1 <= subframes <= _MAX_SUBFRAMES:
            raise InputError(
                f"sub-frames = {subframes!r}: a whole number from 1 to {_MAX_SUBFRAMES} (sharp "
                f"renders averaged over the exposure; {_DEFAULT_SUBFRAMES} by default)",
                parameter="subframes",
            )
        n = int(subframes) if e > 0.0 else 1
    for value, what, parameter in (
        (noise, "read noise", "noise"),
        (full_well, "full well", "shot_noise"),
    ):
        if not math.isfinite(float(value)) or float(value) < 0.0:
            raise InputError(
                f"{what} = {value!r}: must be zero (none) or positive", parameter=parameter
            )
    if int(seed) != seed or seed < 0:
        raise InputError(f"seed = {seed!r}: a non-negative whole number", parameter="seed")
    return Exposure(e, n, float(noise), float(full_well), int(seed))


_TO_LINEAR = ((np.arange(256, dtype=np.float64) / 255.0) ** _GAMMA).astype(np.float32)


def _to_display(linear: NDArray[np.float32]) -> NDArray[np.float32]:
    """Linear light (0..1) -> 8-bit display values (float, unrounded)."""
    return 255.0 * np.power(np.clip(linear, 0.0, 1.0), 1.0 / _GAMMA, dtype=np.float32)


def average_linear(subframes: list[NDArray[np.uint8]]) -> NDArray[np.float32]:
    """The mean of uint8 images (shape (h, w, 3)) in linear light (0..1), float32."""
    linear = _TO_LINEAR[subframes[0]].copy()
    for img in subframes[1:]:
        linear += _TO_LINEAR[img]
    if len(subframes) > 1:
        linear /= len(subframes)
    return linear


def develop(
    display: NDArray[np.float32] | NDArray[np.uint8], exposure: Exposure, index: int
) -> NDArray[np.uint8]:
    """Display values (0..255, float32 or uint8, shape (h, w, 3)) -> uint8 with the sensor
    noise of frame ``index``: shot noise in linear light, then the read noise, rounded once."""
    rng = np.random.default_rng((exposure.seed, index))
    if exposure.full_well > 0.0:
        linear = np.power(np.asarray(display, np.float32) / 255.0, _GAMMA, dtype=np.float32)
        linear = rng.poisson(linear * exposure.full_well).astype(np.float32) / exposure.full_well
        display = _to_display(linear)
    if exposure.noise > 0.0:
        noise = rng.standard_normal(size=display.shape, dtype=np.float32)
        noise *= exposure.noise
        display = noise + display
    if display.dtype == np.uint8:
        return display
    return np.clip(np.rint(display), 0, 255).astype(np.uint8)


def expose(subframes: list[NDArray[np.uint8]], exposure: Exposure, index: int) -> NDArray[np.uint8]:
    """Average the sharp ``subframes`` (uint8, shape (h, w, 3)) in linear light and add the
    sensor noise of frame ``index``; returns uint8 of the same shape."""
    if len(subframes) == 1:
        return develop(subframes[0], exposure, index)
    return develop(_to_display(average_linear(subframes)), exposure, index)


# ----------------------------------------------------------------------------- the scene
def build_lab_scene(params, *, width: int, height: int, quality: str = "medium", options=None):
    """``models/scene.xml`` for ``params`` in a lab room (walls, ceiling, bracket, lights),
    the bob orange, the floor not reflective; returns a :class:`~._scene.Scene` without
    panels (the lab camera sets the OpenGL camera itself)."""
    import mujoco

    from swingspring_mj.core._model import build_spec

    if quality not in QUALITIES:
        raise InputError(
            f"quality {quality!r}: choose one of {', '.join(QUALITIES)}", parameter="quality"
        )
    if options is not None and options.is_point_mass:
        options = None
    l = float(params.l)
    spec = build_spec(params, scene=True, options=options)
    wb = spec.worldbody
    box = mujoco.mjtGeom.mjGEOM_BOX
    half, top, t = ROOM_HALF_L * l, ROOM_HEIGHT_L * l, 0.01 * l

    def add_box(name: str, pos, size, rgba) -> None:
        g = wb.add_geom(name=name, type=box, pos=pos, size=size, rgba=rgba)
        g.contype = 0
        g.conaffinity = 0

    add_box("lab_ceiling", [0, 0, top + t], [half, half, t], [0.9, 0.9, 0.88, 1])
    wall = [0.74, 0.75, 0.77, 1]
    add_box("lab_wall_px", [half + t, 0, top / 2], [t, half, top / 2], wall)
    add_box("lab_wall_mx", [-half - t, 0, top / 2], [t, half, top / 2], wall)
    add_box("lab_wall_py", [0, half + t, top / 2], [half, t, top / 2], wall)
    add_box("lab_wall_my", [0, -half - t, top / 2], [half, t, top / 2], wall)
    pivot_top = 2.04 * l  # the pivot mount's top (set below)
    add_box(
        "lab_bracket",
        [0, 0, 0.5 * (pivot_top + top)],
        [0.015 * l, 0.015 * l, 0.5 * (top - pivot_top)],
        [0.3, 0.3, 0.32, 1],
    )
    # soft lights from the sides and below, so the bob is lit from wherever it is seen
    for p in ((2.0, -2.0, 1.0), (-2.0, -1.0, 0.3), (0.5, 2.0, 0.2), (-1.0, 1.5, 2.5)):
        pos = np.array(p) * l
        d = np.array([0.0, 0.0, l]) - pos
        light = wb.add_light(pos=pos, dir=d / np.linalg.norm(d), diffuse=[0.32, 0.32, 0.32])
        light.castshadow = False
    spec.geom("bob_sphere").rgba = [*BOB_RGB, 1.0]
    # a steel spring and an opaque steel mount of the spring's scale (the movie's translucent
    # 24 cm plate lets its top camera see through; here it would be a large dark square
    # behind the bob): the bob is the one saturated thing that moves
    spec.tendon("spring_coil").rgba = [*SPRING_RGB, 1.0]
    mount = spec.geom("pivot_mount")
    mount.size = [0.04 * l, 0.04 * l, 0.02 * l]
    mount.pos = [0.0, 0.0, 2.02 * l]
    mount.rgba = [0.5, 0.5, 0.53, 1.0]
    model = spec.compile()
    samples, shadowsize, _ = {
        "low": (0, 0, False),
        "medium": (0, 1024, False),
        "high": (4, 4096, True),
    }[quality]
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, int(width))
    model.vis.global_.offheight = max(model.vis.global_.offheight, int(height))
    model.vis.quality.offsamples = samples
    if shadowsize:
        model.vis.quality.shadowsize = shadowsize
    mat = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_MATERIAL, "grid")
    if mat >= 0:  # a mirror floor would show a second, reflected bob to a colour tracker
        model.mat_reflectance[mat] = 0.0
    bob = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "bob_sphere")
    tendon = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, "spring_coil")
    # a spring wire of the spring's scale (radius 0.004 l): the model's 8 mm radius is a thick
    # rod on a short spring
    model.tendon_width[tendon] = 0.004 * l
    coil_width = 0.0
    if options is not None:
        coil_width = float(model.tendon_width[tendon])
        model.tendon_group[tendon] = 3  # the segmented coil is drawn instead
    bob_radius = float(model.geom_size[bob][0])
    return Scene(
        model,
        (),
        np.array([0.0, 0.0, l]),
        bob,
        bob_radius,
        0.0,
        False,
        options=options,
        coil_width=coil_width,
    ), shadowsize > 0


class LabViews(ViewRenderer):
    """:class:`~._scene.ViewRenderer` for one lab camera: the OpenGL camera is set from the
    :class:`LabCamera` directly (the same on every MuJoCo), the bob at its own size."""

    def __init__(self, scene: Scene, camera: LabCamera, *, shadow: bool, scale: int = 1) -> None:
        import mujoco

        super().__init__(scene, camera.height * scale)
        self.camera = camera
        self.shadow = shadow
        w, h = camera.width * scale, camera.height * scale
        scene.model.vis.global_.offwidth = max(scene.model.vis.global_.offwidth, w)
        scene.model.vis.global_.offheight = max(scene.model.vis.global_.offheight, h)
        self._renderer = mujoco.Renderer(scene.model, h, w, max_geom=4000)
        self._free = mujoco.MjvCamera()
        self._free.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.option = mujoco.MjvOption()
        self.scale = scale
        self._crop: tuple[int, Any] | None = None
        l = float(scene.equilibrium[2])
        self.near, self.far = 0.01 * l, 15.0 * l

    def set_camera(self, camera: LabCamera) -> None:
        """Use another pose (same size)."""
        self.camera = camera

    def draw(self, extra=None, crop: tuple[int, int, int] | None = None) -> NDArray[np.uint8]:
        """The lab camera's view of the posed scene, uint8, shape ``(h, w, 3)``; ``extra(scn)``
        adds geoms after ``update_scene``.

        ``crop = (u0, v0, size)``: only the ``size x size`` pixels from column ``u0``, row
        ``v0`` (an off-axis frustum through exactly those pixels' edges, so they match the
        full picture's), shape ``(size, size, 3)``.
        """
        mj, scene, cam = self._mj, self.scene, self.camera
        if crop is None:
            r = self._renderer
        else:
            r = self._crop_renderer(crop[2])
        r.update_scene(self.data, self._free, self.option)
        scn = r.scene
        near = self.near
        if crop is None:
            half_h = near * math.tan(math.radians(cam.fov_deg) / 2.0)
            centre, half_w, bottom, top = 0.0, 0.0, -half_h, half_h
        else:  # the crop's pixel edges on the near plane (pixel i spans i - 0.5 .. i + 0.5)
            s = self.scale
            u0, v0, size = crop
            fx, fy = cam.fx * s, cam.fy * s
            cx, cy = (cam.width * s - 1) / 2.0, (cam.height * s - 1) / 2.0
            left, right = (u0 - 0.5 - cx) / fx * near, (u0 + size - 0.5 - cx) / fx * near
            top, bottom = -(v0 - 0.5 - cy) / fy * near, -(v0 + size - 0.5 - cy) / fy * near
            centre, half_w = 0.5 * (left + right), 0.5 * (right - left)
        for view in range(2):  # mono rendering averages the two eyes: the same pose for both
            gl = scn.camera[view]
            gl.pos[:] = cam.position
            gl.forward[:] = cam.forward
            gl.up[:] = cam.up
            gl.frustum_center = centre
            gl.frustum_width = half_w  # 0: the half width follows the viewport's aspect ratio
            gl.frustum_bottom = bottom
            gl.frustum_top = top
            gl.frustum_near = near
            gl.frustum_far = self.far
            gl.orthographic = 0
        if scene.options is not None:
            self._add_coil(scn)
        if extra is not None:
            extra(scn)
        scn.flags[mj.mjtRndFlag.mjRND_SHADOW] = self.shadow
        scn.flags[mj.mjtRndFlag.mjRND_REFLECTION] = False
        return r.render()

    @property
    def crop_size(self) -> int:
        """Side of the crop renderer's square, px (0 before the first crop)."""
        return 0 if self._crop is None else self._crop[0]

    def _crop_renderer(self, size: int):
        import mujoco

        if self._crop is None or self._crop[0] != size:
            if self._crop is not None:
                self._crop[1].close()
            # the context's offscreen buffer is as large as the model says: a full-size buffer
            # costs a full-size clear and read per crop, so size it for the crop
            vis = self.scene.model.vis.global_
            full = (vis.offwidth, vis.offheight)
            vis.offwidth, vis.offheight = size, size
            try:
                self._crop = (size, mujoco.Renderer(self.scene.model, size, size, max_geom=4000))
            finally:
                vis.offwidth, vis.offheight = full
        return self._crop[1]

    def _add_coil(self, scn) -> None:
        """The segmented coil as steel capsules (the movie's are blue)."""
        start = scn.ngeom
        super()._add_coil(scn)
        for i in range(start, scn.ngeom):
            scn.geoms[i].rgba[:] = (*SPRING_RGB, 1.0)

    def bob_position(self) -> NDArray[np.float64]:
        """World position of the bob's centre as posed, m."""
        return np.array(self.data.geom_xpos[self.scene.bob_geom], dtype=float)

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self._renderer.close()
            if self._crop is not None:
                self._crop[1].close()
        super().close()


def _chain_qpos_at(model, tt, qpos, t: float) -> NDArray[np.float64]:
    """The chain's ``qpos`` at ``t`` (s), linear between samples along ``mj_differentiatePos``
    (as ``SpringRenderer`` poses it)."""
    import mujoco

    t = min(max(t, float(tt[0])), float(tt[-1]))
    i = int(np.clip(np.searchsorted(tt, t, side="right") - 1, 0, tt.size - 2))
    s = (t - tt[i]) / (tt[i + 1] - tt[i])
    dq = np.zeros(model.nv)
    mujoco.mj_differentiatePos(model, dq, 1.0, qpos[i], qpos[i + 1])
    q = qpos[i].copy()
    mujoco.mj_integratePos(model, q, s * dq, 1.0)
    return q


class LabRenderer:
    """Frames of a run as the lab camera sees them, with exposure and noise.

    Parameters
    ----------
    traj : Trajectory
        The run (paper coordinates).
    camera : LabCamera
        The camera (its ``width, height`` are the frame size).
    exposure : Exposure
        Blur and noise.
    exaggerate : float
        Display scale of the displacement (1: true scale, the default of the lab camera).
    quality : {"low", "medium", "high"}
        Shadows and multisampling.
    options, qpos
        A real spring (``SpringOptions``) and its sampled chain states, as for
        :class:`~.render.SpringRenderer`.

    Use as a context manager (or call :meth:`close`).
    """

    def __init__(
        self,
        traj: Trajectory,
        camera: LabCamera,
        exposure: Exposure | None = None,
        *,
        exaggerate: float = 1.0,
        quality: str = "medium",
        options=None,
        qpos: NDArray[np.float64] | None = None,
    ) -> None:
        from swingspring_mj.analysis.movies.render import _limit_exaggeration, chain_states

        if options is not None and options.is_point_mass:
            options = None
        if options is not None and qpos is None:
            qpos = chain_states(traj, options)
        self.traj = traj
        self.camera = camera
        self.exposure = exposure or Exposure()
        self.exaggerate = _limit_exaggeration(traj, exaggerate)
        self.options = options
        self._qpos = None if qpos is None else np.asarray(qpos, dtype=float)
        scene, shadow = build_lab_scene(
            traj.params,
            width=camera.width,
            height=camera.height,
            quality=quality,
            options=options,
        )
        self.scene = scene
        self.views = LabViews(scene, camera, shadow=shadow)
        self.rest_position = self._rest_position()

    def _rest_position(self) -> NDArray[np.float64]:
        model = self.scene.model
        if self._qpos is not None:
            self.views.pose_chain(np.array(model.qpos0))
        else:
            self.views.pose(np.zeros(3), self.traj.params)
        return self.views.bob_position()

    def pose(self, t: float) -> NDArray[np.float64]:
        """Pose the bob (and chain) at ``t`` (s); returns the bob's centre, world m."""
        if self._qpos is not None:
            q = _chain_qpos_at(self.scene.model, self.traj.t, self._qpos, float(t))
            self.views.pose_chain(q, self.exaggerate)
        else:
            pos, _ = interpolate_state(self.traj, float(t))
            self.views.pose(self.exaggerate * pos, self.traj.params)
        return self.views.bob_position()

    def sharp(self, t: float) -> NDArray[np.uint8]:
        """One instantaneous render at ``t`` (s), uint8, shape ``(height, width, 3)``."""
        self.pose(t)
        return self.views.draw()

    def frame(self, t: float, index: int = 0) -> tuple[NDArray[np.uint8], NDArray[np.float64]]:
        """Frame ``index`` exposed around ``t`` (s): ``(image, bob centre at t in world m)``.

        With an exposure, only a square around the bob's path during it (the bob, its
        neighbourhood, :meth:`blur_box`) is rendered ``subframes`` times and averaged; the rest
        of the picture is the sharp render at ``t``. The spring and the bob's shadow are thus
        blurred only near the bob (they move far less than it elsewhere); a path too long
        for a square of half the picture's height blurs the whole picture.
        """
        ex = self.exposure
        e, n = ex.exposure_s, ex.subframes
        if not (e > 0.0 and n > 1):
            img = self.sharp(t)
            return develop(img, ex, index), self.views.bob_position()
        times = t + e * ((np.arange(n) + 0.5) / n - 0.5)
        path = np.array([self.pose(tk) for tk in times])
        truth = self.pose(t)
        box = self.blur_box(np.vstack([path, truth]))
        if box is None:
            subs = [self.sharp(tk) for tk in times]
            self.pose(t)
            return expose(subs, ex, index), truth
        u0, v0, size = box
        display = self.views.draw().astype(np.float32)
        crops = []
        for tk in times:
            self.pose(tk)
            crops.append(self.views.draw(crop=box))
        self.pose(t)
        display[v0 : v0 + size, u0 : u0 + size] = _to_display(average_linear(crops))
        return develop(display, ex, index), truth

    def blur_box(self, centres: NDArray[np.float64]) -> tuple[int, int, int] | None:
        """The square ``(u0, v0, size)`` px that holds the bob at all ``centres`` (world m)
        with a margin, inside the picture; None when it would be over half the picture's
        shorter side (then the whole picture is blurred)."""
        cam = self.camera
        uv = cam.project(centres)
        if not np.all(np.isfinite(uv)):
            return None
        dist = np.linalg.norm(centres - cam.position, axis=1)
        # the sphere's outline (up to 1/cos of the off-axis angle wider) plus shading margin
        r_px = float(np.max(self.scene.bob_radius * cam.fy / dist)) * 1.3 + 6.0
        lo, hi = uv.min(axis=0) - r_px, uv.max(axis=0) + r_px
        size = math.ceil(float(np.max(hi - lo)))
        size += (-size) % 16
        if size > min(cam.width, cam.height) // 2:
            return None
        # the largest square so far: one renderer (a new one only when the path grows)
        size = max(size, self.views.crop_size)
        mid = 0.5 * (lo + hi)
        u0 = int(np.clip(round(mid[0] - size / 2), 0, cam.width - size))
        v0 = int(np.clip(round(mid[1] - size / 2), 0, cam.height - size))
        return u0, v0, size

    def drawn_positions(self, times: NDArray[np.float64]) -> NDArray[np.float64]:
        """Approximate drawn bob centres at ``times`` (world m, shape (n, 3)) for the checks
        before rendering: the rest position plus the scaled displacement."""
        pos, _ = interpolate_state(self.traj, np.asarray(times, dtype=float))
        return self.rest_position + self.exaggerate * pos

    def close(self) -> None:
        self.views.close()

    def __enter__(self) -> LabRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# ----------------------------------------------------------------------------- checks
def check_camera_sees_bob(
    camera: LabCamera, centres: NDArray[np.float64], bob_radius: float, near: float
) -> dict[str, Any]:
    """Refuse a camera inside (or grazing) the bob's path or one that does not see the bob at
    rest (``centres[0]``... the first row is the rest position); warn about frames with the bob
    (partly) out of the picture. Returns the counts."""
    dist = np.linalg.norm(centres - camera.position, axis=1)
    closest = float(np.min(dist))
    if closest <= bob_radius + near:
        raise InputError(
            f"the camera at ({', '.join(f'{c:g}' for c in camera.position)}) m comes within "
            f"{closest:.3g} m of the bob's centre, inside the bob (radius {bob_radius:.3g} m, "
            f"plus the {near:.3g} m near clip): move it further away",
            parameter="camera_pos",
        )
    uv = camera.project(centres)
    rest = uv[:1]
    if not camera.in_frame(rest)[0]:
        raise InputError(
            f"the camera does not see the bob at rest (it projects to u, v = "
            f"{rest[0, 0]:.1f}, {rest[0, 1]:.1f} px in a {camera.width}x{camera.height} image): "
            "point it at the bob (look-at point) or widen the field of view",
            parameter="camera",
        )
    r_px = bob_radius * camera.fy / dist
    inside = camera.in_frame(uv[1:], margin=0.0)
    whole = np.all(
        [
            camera.in_frame(uv[1:] + off * r_px[1:, None], 0.0)
            for off in ((1, 0), (-1, 0), (0, 1), (0, -1))
        ],
        axis=0,
    )
    return {
        "frames": int(uv.shape[0] - 1),
        "centre_out": int(np.sum(~inside)),
        "partly_out": int(np.sum(~whole)),
    }


# ----------------------------------------------------------------------------- truth
def truth_paths(movie: str | os.PathLike) -> dict[str, Path]:
    """The truth files beside ``movie``: ``truth_csv``, ``truth_json``, ``plane_csv``,
    ``camera_json`` (``NAME.truth.csv`` and so on)."""
    p = Path(movie)
    stem = p.with_suffix("")
    return {
        "truth_csv": Path(f"{stem}.truth.csv"),
        "truth_json": Path(f"{stem}.truth.json"),
        "plane_csv": Path(f"{stem}.plane.csv"),
        "camera_json": Path(f"{stem}.camera.json"),
    }


def check_truth_paths(movie: str | os.PathLike, *, force: bool) -> dict[str, Path]:
    """:func:`truth_paths`, each checked like the movie (existing files refused without
    ``force``)."""
    return {k: check_output_path(v, force=force) for k, v in truth_paths(movie).items()}


def _nice_floor(x: float) -> float:
    decade = 10.0 ** math.floor(math.log10(x))
    for base in (5.0, 2.0, 1.0):
        if base * decade <= x * (1.0 + 1e-12):
            return base * decade
    return decade


def plane_points(
    camera: LabCamera,
    rest: NDArray[np.float64],
    reach: float,
    *,
    noise_px: float = 0.0,
    seed: int = 0,
) -> tuple[NDArray[np.float64], float]:
    """Nine points of a 3 x 3 grid in the horizontal plane through ``rest`` (m): rows
    ``u, v, x, y`` (px, px, m, m; shape (9, 4)) and the grid's spacing (m).

    The spacing is the largest 1-2-5 value not above ``reach`` (the largest horizontal swing
    as drawn, m) whose nine points all lie at least 5 px inside the image. ``noise_px`` adds
    a seeded Gaussian error to ``u, v`` (a hand clicking them).
    """
    spacing = _nice_floor(max(reach, 1e-6))
    h = camera.plane_homography(float(rest[2]))
    for _ in range(60):
        gx, gy = np.meshgrid([-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0])
        xy = np.column_stack([rest[0] + spacing * gx.ravel(), rest[1] + spacing * gy.ravel()])
        pts = np.column_stack([xy, np.full(9, rest[2])])
        uv = camera.project(pts)
        if np.all(camera.in_frame(uv, margin=5.0)):
            break
        spacing = _nice_floor(spacing * 0.99)
    else:  # pragma: no cover - the rest position is in the frame, so a small grid fits
        raise InputError("no grid of plane points fits in the image")
    hom = h @ np.column_stack([xy, np.ones(9)]).T
    uv = (hom[:2] / hom[2]).T
    if noise_px > 0.0:
        rng = np.random.default_rng((seed, 2**32 - 1))
        uv = uv + rng.normal(0.0, noise_px, size=uv.shape)
    return np.column_stack([uv, xy]), spacing


def _write_csv(fh, header: list[str], rows, comments: list[str]) -> None:
    for c in comments:
        fh.write(f"# {c}\n")
    w = csv.writer(fh, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)


# ----------------------------------------------------------------------------- movie
def render_lab_movie(
    traj: Trajectory,
    request: MovieRequest,
    timing: MovieTiming,
    camera: LabCamera,
    exposure: Exposure,
    *,
    exaggerate: float = 1.0,
    quality: str = "medium",
    crf: int = 20,
    plane_noise: float = 0.0,
    options=None,
    qpos: NDArray[np.float64] | None = None,
    progress: bool | None = None,
    run_info: dict[str, Any] | None = None,
    force: bool = False,
) -> dict[str, Any]:
    """Render the lab camera's movie of ``traj`` into ``request`` and write the truth beside it
    (:func:`truth_paths`); all files appear together, only on success.

    Returns a summary: frames, wall time (s), frames/s, the truth's paths, the plane grid's
    spacing (m), the counts of frames with the bob out of the picture.
    """
    paths = check_truth_paths(request.path, force=force)
    times = timing.times
    with LabRenderer(
        traj,
        camera,
        exposure,
        exaggerate=exaggerate,
        quality=quality,
        options=options,
        qpos=qpos,
    ) as renderer:
        bob_radius = renderer.scene.bob_radius
        drawn = renderer.drawn_positions(times)
        counts = check_camera_sees_bob(
            camera, np.vstack([renderer.rest_position, drawn]), bob_radius, renderer.views.near
        )
        if counts["partly_out"]:
            warnings.warn(
                f"the bob is partly out of the picture in {counts['partly_out']} of "
                f"{counts['frames']} frames (its centre in {counts['centre_out']}): widen the "
                "field of view or move the camera back",
                stacklevel=2,
            )
        rest = renderer.rest_position
        reach = float(np.max(np.hypot(drawn[:, 0] - rest[0], drawn[:, 1] - rest[1])))
        pts, spacing = plane_points(
            camera, rest, max(reach, 2.0 * bob_radius), noise_px=plane_noise, seed=exposure.seed
        )
        truth = np.empty((times.size, 3))
        start = time.perf_counter()
        with contextlib.ExitStack() as stack:
            files = {k: stack.enter_context(atomic_output(p, "w")) for k, p in paths.items()}
            sink = stack.enter_context(open_video_writer(request, timing.fps, crf=crf))
            bar = stack.enter_context(
                ProgressLine(
                    times.size, f"render {request.path.name}", unit="frame", enabled=progress
                )
            )
            for k, tk in enumerate(times):
                img, truth[k] = renderer.frame(float(tk), k)
                sink.write(img)
                bar.update()
            wall = time.perf_counter() - start
            record = _TruthRecord(
                times=times,
                centres=truth,
                pixels=camera.project(truth),
                plane_points=pts,
                plane_spacing=spacing,
                plane_noise=plane_noise,
                rest=rest,
                bob_radius=bob_radius,
                exaggerate=renderer.exaggerate,
                crf=crf,
                counts=counts,
                run_info=run_info or {},
                quality=quality,
            )
            _write_truth(files, paths, request, timing, camera, exposure, record)
    return {
        "frames": int(times.size),
        "wall_s": wall,
        "fps": times.size / wall if wall > 0 else float("nan"),
        "paths": paths,
        "plane_spacing_m": spacing,
        "bob_radius_px": float(bob_radius * camera.fy / np.linalg.norm(rest - camera.position)),
        **counts,
    }


@dataclass(frozen=True)
class _TruthRecord:
    """What the truth files say about one rendered movie, besides its camera and timing.

    ``times`` (n,) s; ``centres`` (n, 3) m, world frame; ``pixels`` (n, 2) px, their pinhole
    projection; ``plane_points`` (k, 4) u, v px and x, y m on a grid of ``plane_spacing`` m
    with a clicking error of ``plane_noise`` px; ``rest`` (3,) m, the bob's rest position;
    ``bob_radius`` m; ``exaggerate``, ``crf``, ``quality`` as rendered; ``counts`` the frames
    with the bob out of the picture; ``run_info`` the run's own description.
    """

    times: NDArray[np.float64]
    centres: NDArray[np.float64]
    pixels: NDArray[np.float64]
    plane_points: NDArray[np.float64]
    plane_spacing: float
    plane_noise: float
    rest: NDArray[np.float64]
    bob_radius: float
    exaggerate: float
    crf: int
    counts: dict[str, int]
    run_info: dict[str, Any]
    quality: str


def _write_truth(files, paths, request, timing, camera, exposure, record: _TruthRecord) -> None:
    """The four truth files (see the module notes) into the open ``files``."""
    times, truth, uv, rest = record.times, record.centres, record.pixels, record.rest
    pts, spacing, plane_noise = record.plane_points, record.plane_spacing, record.plane_noise
    bob_radius, exaggerate, crf = record.bob_radius, record.exaggerate, record.crf
    counts, run_info, quality = record.counts, record.run_info, record.quality
    name = request.path.name
    _write_csv(
        files["truth_csv"],
        ["frame", "t", "x", "y", "z", "u", "v"],
        (
            [
                k,
                f"{t:.6f}",
                f"{p[0]:.9f}",
                f"{p[1]:.9f}",
                f"{p[2]:.9f}",
                f"{q[0]:.4f}",
                f"{q[1]:.4f}",
            ]
            for k, (t, p, q) in enumerate(zip(times, truth, uv, strict=True))
        ),
        [
            f"swingspring lab-camera truth of {name}: the bob's centre per frame",
            "t s (middle of the exposure); x y z m, world frame (floor z = 0, z up; x and y "
            "are the paper's, z the paper's + l)",
            "u v px: its pinhole projection, (0, 0) = centre of the top-left pixel, v down",
        ],
    )
    _write_csv(
        files["plane_csv"],
        ["u", "v", "x", "y"],
        ([f"{r[0]:.4f}", f"{r[1]:.4f}", f"{r[2]:.6f}", f"{r[3]:.6f}"] for r in pts),
        [
            f"plane points of {name}: the horizontal plane z = {rest[2]:.6f} m through the "
            f"bob's rest position; a {spacing:g} m grid",
            f"u v px (clicking error {plane_noise:g} px), x y m (world = paper)",
        ],
    )
    json.dump(camera.calibration_dict(), files["camera_json"], indent=2)
    files["camera_json"].write("\n")
    meta = {
        "format": "swingspring-labcam-truth",
        "version": 1,
        "movie": name,
        "files": {k: p.name for k, p in paths.items()},
        "frames": int(times.size),
        "fps": timing.fps,
        "frame_interval_s": 1.0 / timing.fps,
        "width": camera.width,
        "height": camera.height,
        "camera": camera.pose_dict(),
        "camera_calibration": camera.calibration_dict(),
        "exposure": exposure.to_dict(),
        "compression": {"codec": "libx264", "pix_fmt": "yuv420p", "crf": int(crf)}
        if request.ext == ".mp4"
        else {"codec": "gif"},
        "quality": quality,
        "exaggerate": exaggerate,
        "bob_radius_m": bob_radius,
        "rest_position_m": rest.tolist(),
        "plane": {
            "z_m": float(rest[2]),
            "homography_world_xy_to_px": camera.plane_homography(float(rest[2])).tolist(),
            "grid_spacing_m": spacing,
            "clicking_error_px": plane_noise,
        },
        "bob_out_of_picture": {"centre": counts["centre_out"], "partly": counts["partly_out"]},
        "columns": {
            "frame": "frame index, 0-based",
            "t": "s, the middle of the frame's exposure (k / fps)",
            "x,y,z": "m, the bob's centre as drawn, world frame (floor z = 0, z up); the "
            "paper's coordinates are these minus (0, 0, l)",
            "u,v": "px, the pinhole projection of the bob's centre; (0, 0) is the centre of "
            "the top-left pixel, u right, v down",
        },
        "run": run_info,
    }
    json.dump(meta, files["truth_json"], indent=2, default=_json_default)
    files["truth_json"].write("\n")


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON: {type(obj).__name__}")
