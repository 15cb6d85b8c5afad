"""The MuJoCo side of ``render``: the scene model sized for the run and the cameras.

:func:`build_scene` loads ``models/scene.xml`` for the run's parameters and adapts it to the
movie: the offscreen buffer and the shadow map (quality), the bob's sphere (smaller when the
scaled excursion is small) and the spring's tendon width. It then places one camera per view:

- **side**: perspective, looking along +y at the whole spring (x to the right, z up);
- **top**: orthographic, looking down the vertical onto the swing plane (x to the right, y up
  in the image), centred on the equilibrium point.

A real spring (:class:`~swingspring_mj.core._spring_options.SpringOptions`) is built into the
scene too: the segmented chain is posed from its stored ``qpos`` (:meth:`ViewRenderer.pose_chain`)
and its coil drawn as capsules along :func:`~swingspring_mj.core._spring_options.coil_points`
(the straight pivot-to-bob tendon is hidden); a finite bob keeps its real size and shape.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._errors import InputError
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._trajectory import Trajectory

__all__ = [
    "QUALITIES",
    "VIEWS",
    "Panel",
    "Scene",
    "ViewRenderer",
    "build_scene",
    "check_look",
    "set_gl_cameras",
]

VIEWS = ("both", "side", "top")
QUALITIES = ("low", "medium", "high")
# offscreen multisamples, shadow-map size (0: shadows off), floor reflection
_QUALITY = {
    "low": (0, 0, False),
    "medium": (0, 1024, False),
    "high": (4, 4096, True),
}
_SIDE_FOVY_DEG = 45.0
_SIDE_ELEVATION_DEG = -8.0


@dataclass(frozen=True)
class Panel:
    """One view of the frame: its camera and how it is drawn."""

    name: str
    width: int  # pixels
    camera: object  # mujoco.MjvCamera
    option: object  # mujoco.MjvOption
    fovy: float  # degrees (perspective) or metres of view height (orthographic)
    shadow: bool
    reflection: bool
    decorations: bool  # equilibrium cross-hair and azimuth axis (top view)
    bob_scale: float  # the bob's sphere drawn this much larger (side: far; top: zoomed in)
    orthographic: bool = False  # parallel projection (top view); ``fovy`` is then in metres


@dataclass(frozen=True)
class Scene:
    """The adapted scene model and the views of a movie.

    Attributes
    ----------
    model : mujoco.MjModel
        ``models/scene.xml`` built for the run, resized for the movie.
    panels : tuple of Panel
        The views, left to right.
    equilibrium : ndarray, shape (3,)
        The equilibrium point in world coordinates, m.
    bob_geom : int
        Id of the bob's sphere geom.
    bob_radius : float
        Radius the bob's sphere is drawn with, m.
    scaled_r : float
        Largest scaled horizontal excursion (at least 0.02 l), m.
    reflection : bool
        Whether the quality draws the floor's reflection.
    """

    model: object
    panels: tuple[Panel, ...]
    equilibrium: NDArray[np.float64]
    bob_geom: int
    bob_radius: float
    scaled_r: float
    reflection: bool
    options: object = None  # SpringOptions of a real spring, None for the point mass
    coil_width: float = 0.0  # radius of the drawn coil's capsules, m

    @property
    def real_bob(self) -> bool:
        """The bob is finite: drawn at its real size and shape."""
        return self.options is not None and self.options.bob_radius_m > 0.0


def check_look(view: str, quality: str) -> None:
    """Refuse a ``view`` not in :data:`VIEWS` or a ``quality`` not in :data:`QUALITIES`."""
    if view not in VIEWS:
        raise InputError(f"view {view!r}: choose one of {', '.join(VIEWS)}", parameter="view")
    if quality not in QUALITIES:
        raise InputError(
            f"quality {quality!r}: choose one of {', '.join(QUALITIES)}", parameter="quality"
        )


def build_scene(
    traj: Trajectory,
    *,
    exaggerate: float,
    view: str,
    quality: str,
    width: int,
    height: int,
    options=None,
) -> Scene:
    """The scene model and cameras for movie frames of ``width x height`` pixels of ``traj``
    drawn with the displacement scaled by ``exaggerate``; ``view`` in :data:`VIEWS`,
    ``quality`` in :data:`QUALITIES` (both checked by the caller); ``options`` a real spring
    (``SpringOptions``, not the point mass) or None."""
    import mujoco

    from swingspring_mj.core._model import build_model

    l = traj.params.l
    samples, shadowsize, reflection = _QUALITY[quality]
    if options is not None and options.is_point_mass:
        options = None
    model = build_model(traj.params, scene=True, options=options)
    widths = [width // 2, width - width // 2] if view == "both" else [width]
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, max(widths))
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    model.vis.quality.offsamples = samples
    if shadowsize:
        model.vis.quality.shadowsize = shadowsize

    # Extents of the (scaled) motion, for the cameras and the sizes of things.
    r_max = float(np.max(np.hypot(traj.x, traj.y)))
    scaled_r = max(exaggerate * r_max, 0.02 * l)  # a pure bounce still gets a sensible frame
    bob = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "bob_sphere")
    d_max = float(np.max(np.linalg.norm(traj.pos, axis=1)))
    tendon = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, "spring_coil")
    model.tendon_width[tendon] = max(float(model.tendon_width[tendon]), 0.006 * l)
    coil_width = 0.0
    if options is not None and options.bob_radius_m > 0.0:
        bob_radius = options.bob_radius_m  # the finite bob at its real size
    else:
        bob_radius = min(float(model.geom_size[bob][0]), 0.1 * max(scaled_r, exaggerate * d_max))
        model.geom_size[bob][0] = bob_radius
    if options is not None:
        # the segmented coil is drawn as capsules along its nodes; the straight
        # pivot-to-bob tendon would hide its bend (group 3 is not drawn by default)
        coil_width = float(model.tendon_width[tendon])
        model.tendon_group[tendon] = 3

    z_lo = l + exaggerate * float(np.min(traj.z)) - bob_radius
    z_hi = 2.0 * l + 0.12 * l  # the pivot mount, and room for the overlay above it
    equilibrium = np.array([0.0, 0.0, l])
    panels = []
    for name, w in zip(["side", "top"] if view == "both" else [view], widths, strict=True):
        aspect = w / height
        if name == "side":
            panels.append(_side_panel(w, z_lo, z_hi, scaled_r, bob_radius, aspect, shadowsize > 0))
        else:
            panels.append(_top_panel(w, equilibrium, scaled_r, bob_radius, aspect))
    return Scene(
        model,
        tuple(panels),
        equilibrium,
        bob,
        bob_radius,
        scaled_r,
        reflection,
        options=options,
        coil_width=coil_width,
    )


def _side_panel(
    width: int,
    z_lo: float,
    z_hi: float,
    scaled_r: float,
    bob_radius: float,
    aspect: float,
    shadow: bool,
) -> Panel:
    """The perspective side view framing heights ``z_lo .. z_hi`` (m) and the swing."""
    import mujoco as mj

    cam = mj.MjvCamera()
    cam.type = mj.mjtCamera.mjCAMERA_FREE
    half_h = 0.5 * (z_hi - z_lo) * 1.08
    half_w = (scaled_r + bob_radius) * 1.15
    tan_v = math.tan(math.radians(_SIDE_FOVY_DEG) / 2)
    # The nearest point of the swing is ~scaled_r closer to the camera than the axis.
    distance = max(half_h / tan_v, half_w / (tan_v * aspect)) + scaled_r
    cam.lookat[:] = (0.0, 0.0, 0.5 * (z_lo + z_hi))
    cam.distance = distance
    cam.azimuth = 90.0  # looking along +y: x to the right, z up
    cam.elevation = _SIDE_ELEVATION_DEG
    opt = mj.MjvOption()
    return Panel("side", width, cam, opt, _SIDE_FOVY_DEG, shadow, True, False, 1.5)


def _top_panel(
    width: int,
    equilibrium: NDArray[np.float64],
    scaled_r: float,
    bob_radius: float,
    aspect: float,
) -> Panel:
    """The orthographic top view centred on the equilibrium point."""
    import mujoco as mj

    l = float(equilibrium[2])
    cam = mj.MjvCamera()
    cam.type = mj.mjtCamera.mjCAMERA_FREE
    cam.orthographic = 1
    cam.lookat[:] = equilibrium
    # below the pivot mount (from 2 l up), above any scaled bob position (at most 1.6 l)
    cam.distance = 0.9 * l
    cam.azimuth = 90.0  # with elevation -90: x to the right, y up in the image
    cam.elevation = -90.0
    opt = mj.MjvOption()
    opt.geomgroup[0] = 0  # no floor: a dark, uniform background for the trail
    opt.tendongroup[:] = 0  # the rod seen end-on would cover the trail
    # a pure bounce has no horizontal extent: still frame a few bob radii around it
    half = (max(scaled_r, 3.0 * bob_radius) + bob_radius) * 1.2
    view_h = 2.0 * half / min(1.0, aspect)
    return Panel("top", width, cam, opt, view_h, False, False, True, 0.6, orthographic=True)


def set_gl_cameras(scn, model, panel: Panel) -> None:
    """Set the OpenGL cameras of ``scn`` (after ``update_scene``) for the free camera of
    ``panel``, the same on every MuJoCo.

    ``update_scene`` turns the orthographic top camera into a different OpenGL camera on each
    MuJoCo (measured for this panel: ``lookat`` at 1 m, ``distance`` 0.9 m, ``fovy`` 0.53):

    - 3.x: a free camera's ``orthographic`` is ignored (``vis.global.orthographic`` decides):
      a perspective view of ``fovy`` degrees, 8 mm across at the bob, which is not in it;
    - 4.0: the eye ``distance`` above ``lookat``, a view ``fovy`` metres high (as meant);
    - 4.1: the eye at a fixed 4.5 m, above the pivot mount (which then fills the view), and a
      view ``2 distance tan(fovy / 2)`` high with ``fovy`` in degrees.

    Both views are therefore set here from the panel alone, with the 4.0 convention: the eye at
    ``lookat - distance * forward``, forward and up from the azimuth and elevation as
    ``mjv_cameraFrame`` defines them, the clip planes of ``vis.map.znear, zfar`` (times
    ``stat.extent``), a half height of ``fovy / 2`` m (orthographic) or ``znear tan(fovy / 2)``
    (perspective, ``fovy`` in degrees; what every version computes), and the half width from
    the viewport's aspect ratio (``frustum_width = 0``). Mono rendering averages the two eyes,
    so both get the same pose (no stereo offset).
    """
    cam = panel.camera
    az, el = math.radians(float(cam.azimuth)), math.radians(float(cam.elevation))
    forward = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    up = np.array([-math.sin(el) * math.cos(az), -math.sin(el) * math.sin(az), math.cos(el)])
    pos = np.asarray(cam.lookat, dtype=float) - float(cam.distance) * forward
    extent = float(model.stat.extent)
    near = float(model.vis.map.znear) * extent
    far = float(model.vis.map.zfar) * extent
    if panel.orthographic:
        half_h = 0.5 * panel.fovy
    else:
        half_h = near * math.tan(math.radians(panel.fovy) / 2.0)
    for view in range(2):
        gl = scn.camera[view]
        gl.pos[:] = pos
        gl.forward[:] = forward
        gl.up[:] = up
        gl.frustum_center = 0.0
        gl.frustum_width = 0.0  # 0: the half width follows the viewport's aspect ratio
        gl.frustum_bottom = -half_h
        gl.frustum_top = half_h
        gl.frustum_near = near
        gl.frustum_far = far
        gl.orthographic = int(panel.orthographic)


class SceneLines(Protocol):
    """Lines added to a view after ``update_scene`` (the trail, the top view's guides)."""

    def add(self, scn, t: float) -> None: ...


class ViewRenderer:
    """Poses the bob in a :class:`Scene` and draws its views with ``mujoco.Renderer`` (one per
    panel width); :meth:`close` frees the OpenGL contexts."""

    def __init__(self, scene: Scene, height: int) -> None:
        import mujoco

        self._mj = mujoco
        self.scene = scene
        self.data = mujoco.MjData(scene.model)
        self._renderers = {
            w: mujoco.Renderer(scene.model, height, w, max_geom=4000)
            for w in sorted({panel.width for panel in scene.panels})
        }

    def pose(self, pos: NDArray[np.float64], params: SpringParams) -> None:
        """Put the bob at ``pos`` (paper coordinates as drawn, i.e. scaled, m), at rest."""
        from swingspring_mj.core._state import paper_to_qpos_qvel

        qpos, _ = paper_to_qpos_qvel(pos, np.zeros(3), params)
        self.data.qpos[:] = qpos
        self.data.qvel[:] = 0.0
        self._mj.mj_forward(self.scene.model, self.data)

    def pose_chain(self, qpos: NDArray[np.float64], exaggerate: float = 1.0) -> None:
        """Pose the chain of a real spring at ``qpos`` (true scale), at rest, with its
        displacement from the resting chain drawn ``exaggerate`` times larger.

        The displacement is the generalised one (``mj_differentiatePos`` from ``qpos0``: the
        balls' rotation vectors and the slides' stretches), scaled and integrated back, so every
        segment turns and stretches ``exaggerate`` times more; to first order the bob lands at
        ``exaggerate`` times its displacement, where the trail is drawn.
        """
        mj, model = self._mj, self.scene.model
        q = np.asarray(qpos, dtype=float)
        if exaggerate != 1.0:
            dq = np.zeros(model.nv)
            mj.mj_differentiatePos(model, dq, 1.0, model.qpos0, q)
            q = model.qpos0.copy()
            mj.mj_integratePos(model, q, exaggerate * dq, 1.0)
        self.data.qpos[:] = q
        self.data.qvel[:] = 0.0
        mj.mj_forward(model, self.data)

    def _add_coil(self, scn) -> None:
        """The coil's polyline (pivot, nodes, bob) as capsules in ``scn``."""
        from swingspring_mj.core._spring_options import coil_points

        mj = self._mj
        points = coil_points(self.scene.model, self.data)
        rgba = np.array([0.2, 0.45, 0.85, 1.0], dtype=np.float32)
        for a, b in itertools.pairwise(points):
            if scn.ngeom >= scn.maxgeom:
                return
            g = scn.geoms[scn.ngeom]
            mj.mjv_initGeom(
                g, mj.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba
            )
            mj.mjv_connector(g, mj.mjtGeom.mjGEOM_CAPSULE, self.scene.coil_width, a, b)
            scn.ngeom += 1

    def render(self, panel: Panel, t: float, lines: Sequence[SceneLines]) -> NDArray[np.uint8]:
        """The view ``panel`` of the posed bob with ``lines`` at time ``t`` (s) added, shape
        ``(height, panel.width, 3)``, uint8."""
        mj, scene = self._mj, self.scene
        renderer = self._renderers[panel.width]
        scene.model.vis.global_.fovy = panel.fovy
        renderer.update_scene(self.data, panel.camera, panel.option)
        scn = renderer.scene
        set_gl_cameras(scn, scene.model, panel)
        if not scene.real_bob:  # a point bob is drawn at a size that suits the view
            bob_size = scene.bob_radius * panel.bob_scale
            for i in range(scn.ngeom):
                g = scn.geoms[i]
                if g.objtype == mj.mjtObj.mjOBJ_GEOM and g.objid == scene.bob_geom:
                    g.size[:] = bob_size
        if scene.options is not None and not panel.decorations:
            self._add_coil(scn)  # side view only: the top view sees the coil end-on
        scn.flags[mj.mjtRndFlag.mjRND_SHADOW] = panel.shadow
        scn.flags[mj.mjtRndFlag.mjRND_REFLECTION] = panel.reflection and scene.reflection
        for item in lines:
            item.add(scn, t)
        return renderer.render()

    def close(self) -> None:
        for r in self._renderers.values():
            r.close()
        self._renderers = {}
