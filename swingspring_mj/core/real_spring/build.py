"""The real spring as ``MjSpec`` edits: the chain that replaces the point mass of the XML.

See :mod:`swingspring_mj.core._spring_options` for the model (segments, masses, joints, the bob,
air and damping); :func:`apply_spring_options` edits a spec of
:func:`swingspring_mj.core._model.build_spec` in place, :func:`coil_points` draws the coil.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from swingspring_mj.core._mujoco_gl import import_mujoco
from swingspring_mj.core._params import SpringParams
from swingspring_mj.core._schema import INTEGRATORS as INTEGRATOR_NAMES
from swingspring_mj.core.real_spring.geometry import (
    coil_kind,
    node_masses,
    pivot_height,
    rest_length,
    segment_lengths,
    tilt_split,
)
from swingspring_mj.core.real_spring.options import SpringOptions

mujoco = import_mujoco()  # whatever MUJOCO_GL holds: building needs no GL

__all__ = ["INTEGRATORS", "add_bob_drag_geoms", "apply_spring_options", "coil_points"]

#: m: the coil nodes' fluid geoms of a fitted drag (a viscous drag ~1e-12 of the bob's)
NODRAG_SIZE = 1e-9
#: m: a point bob's drag geom of a fitted drag
POINT_DRAG_SIZE = 1e-4

_ENUM_NAMES = {
    "Euler": "mjINT_EULER",
    "implicit": "mjINT_IMPLICIT",
    "implicitfast": "mjINT_IMPLICITFAST",
    "RK4": "mjINT_RK4",
}
INTEGRATORS = {name: getattr(mujoco.mjtIntegrator, _ENUM_NAMES[name]) for name in INTEGRATOR_NAMES}
"""MuJoCo's integrators (the names of :data:`~swingspring_mj.core._schema.INTEGRATORS`, as its
XML spells them) -> its enum."""


def _first(current, value: float):
    """``value`` in the form of the spec attribute ``current`` (a scalar, or a vector whose
    first entry is the linear coefficient and the rest zero)."""
    arr = np.zeros_like(np.asarray(current, dtype=float))
    if arr.ndim == 0:
        return float(value)
    arr.flat[0] = value
    return arr


def apply_spring_options(spec: mujoco.MjSpec, params: SpringParams, options: SpringOptions) -> None:
    """Replace the point mass of a swinging-spring ``spec`` by the real spring of ``options``.

    ``spec`` must come from :func:`swingspring_mj.core._model.build_spec` for ``params`` (pivot at
    ``2 l``); it is edited in place: the body ``bob`` and the tendon ``spring_coil`` are
    replaced by the segmented coil of :func:`~.geometry.coil_kind`, with node sites
    ``node_1..node_{n-1}`` and ``bob_site``, the tendon ``spring_coil`` from the pivot to the
    bob again (for the viewer), and the sensors ``bob_pos``/``bob_vel`` on the new
    ``bob_site``:

    ``"chain"``
        Nested bodies ``coil_1..coil_{n-1}`` and ``bob``, joints ``ball_i``/``slide_i``
        (:func:`_add_chain`): bending stiffness, the rings' and the bob's rotary inertia.
    ``"tendons"``
        Bodies ``coil_i``/``bob`` on the world, each on three slides ``x_i, y_i, z_i``, joined
        by the spatial tendons ``segment_i`` (:func:`_add_tendon_coil`): a diagonal mass matrix.
    ``"tree"``
        The frame ``coil_frame`` on the hinges ``tilt_x``/``tilt_y`` with the bob on its slide,
        the nodes on slides in a tree, the same spatial tendons and the rings' tilt as the
        armature of the fixed tendons ``bend_x_i``/``bend_y_i`` (:func:`_add_tendon_coil_tree`).

    :func:`coil_points` gives the polyline of the segmented coil for a renderer.
    """
    spec.delete(spec.tendon("spring_coil"))
    spec.delete(spec.body("bob"))
    if options.has_air:
        spec.option.density = options.air_density_kg_m3
        spec.option.viscosity = options.air_viscosity_pa_s
    kind = coil_kind(params, options)
    if kind == "tendons":
        _add_tendon_coil(spec, params, options)
    elif kind == "tree":
        _add_tendon_coil_tree(spec, params, options)
    else:
        _add_chain(spec, params, options)
    # The drawn spring stays the pivot-to-bob tendon of the XML: a tendon through every node
    # would cost ~20 % of each step (its moment arms span all dofs). The segmented coil is
    # drawn from the node sites instead (coil_points). The engines' compute model drops it.
    tendon = spec.add_tendon(name="spring_coil", width=0.008, rgba=[0.2, 0.45, 0.85, 1])
    tendon.wrap_site("pivot")
    tendon.wrap_site("bob_site")
    # deleting the bob deleted the sensors on its site: the same two again, on the new one
    for name, kind in (
        ("bob_pos", mujoco.mjtSensor.mjSENS_FRAMEPOS),
        ("bob_vel", mujoco.mjtSensor.mjSENS_FRAMELINVEL),
    ):
        old = spec.sensor(name)
        if old is not None:
            spec.delete(old)
        spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname="bob_site")


def _node_inertia(params: SpringParams, options: SpringOptions, i: int) -> NDArray[np.float64]:
    """Principal inertia of node ``i`` (0-based; the last is the bob) about its centre, kg m^2,
    shape (3,): the ring of the coil radius, plus the bob's own at the end."""
    n = options.segments
    last = i == n - 1
    rc = options.coil_radius_m
    coil_mu = options.spring_mass_kg / (2 * n if last else n)
    ring = coil_mu * rc**2 * np.array([0.5, 0.5, 1.0])
    if not last:
        return ring
    if options.bob_radius_m > 0.0:
        return options.bob_inertia(params.m) + ring
    return np.full(3, 1e-12 * params.m * params.l**2) + ring


def _add_node_geoms(
    body: mujoco.MjsBody,
    i: int,
    node: NDArray,
    lengths: NDArray,
    params: SpringParams,
    options: SpringOptions,
) -> None:
    """Site, bob geom or air-drag geom of node ``i`` (0-based) at ``node`` in ``body``."""
    n = options.segments
    last = i == n - 1
    body.add_site(
        name="bob_site" if last else f"node_{i + 1}",
        pos=node,
        size=[0.01 if last else 0.005, 0, 0],
        rgba=[1, 1, 1, 1] if last else [0.2, 0.45, 0.85, 1],
    )
    if last:
        _add_bob_geom(body, node, params, options)
    elif options.has_air:
        # the coil between the midpoints of the segments above and below this node
        half = 0.25 * (lengths[i] + lengths[i + 1])
        coil = body.add_geom(
            name=f"coil_drag_{i + 1}",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            pos=node,
            size=[options.coil_radius_m, half, 0.0],
            rgba=[0.2, 0.45, 0.85, 0.25],
        )
        coil.fluid_ellipsoid = 1.0


#: The tendon coil's bob carries the rotary inertia that tilts with the coil (True), or sits on
#: three world slides like the other nodes, every node's inertia idle (False: the benchmark's
#: switch, to measure what the tilting inertia does; ``benchmarks/bench_real_spring.py``).
TILT_ON_BOB = True


def _add_tendon_coil(spec: mujoco.MjSpec, params: SpringParams, options: SpringOptions) -> None:
    """The coil model ``"tendons"``: ``n`` point masses on world slides joined by ``n`` spring
    tendons (no bending stiffness).

    Node ``i < n`` is a body on the world at its hanging position with three world-axis slides
    ``x_i, y_i, z_i`` (qpos 0 at rest) and mass ``mu_i`` (:func:`~.geometry.node_masses`) at
    its origin: no joint couples two nodes, the mass matrix is diagonal. Segment ``i`` is the
    spatial tendon ``segment_i`` from the node above (the pivot for the first) to node ``i``
    with stiffness ``n k``, damping ``n c`` and spring length ``L0 / n``: the forces of the
    chain's slides. The bob (node ``n``) hangs from the pivot like the XML's point mass, on the
    ball ``swing_n`` and the slide ``stretch_n`` (no stiffness: its tendon pulls it), and
    carries the rotary inertia that tilts with the coil (:func:`~.geometry.tilt_inertia`: every
    ring's and its own), tilting with the line from the pivot to the bob: exact for a straight
    coil (the swing at small amplitude), where the chain tilts each ring with its own segment.
    Not here: bending stiffness (:func:`~.geometry.coil_kind` takes the chain for it).
    """
    lengths = segment_lengths(params, options)
    mu = node_masses(params, options)
    n = options.segments
    height = pivot_height(params)
    depth = np.cumsum(lengths)
    axes = {"x": [1.0, 0.0, 0.0], "y": [0.0, 1.0, 0.0], "z": [0.0, 0.0, 1.0]}
    above = "pivot"
    for i in range(n):
        last = i == n - 1
        name = "bob" if last else f"coil_{i + 1}"
        inertia = _node_inertia(params, options, i)
        if last and TILT_ON_BOB:
            body = spec.worldbody.add_body(name=name, pos=[0.0, 0.0, height])
            body.childclass = "swinging_spring"
            body.add_joint(name=f"swing_{n}", type=mujoco.mjtJoint.mjJNT_BALL)
            body.add_joint(
                name=f"stretch_{n}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0.0, 0.0, -1.0]
            )
            node = np.array([0.0, 0.0, -depth[i]])
            # every node's rotary inertia (tilt_inertia, and a point bob's 1e-12 m l^2)
            inertia = np.sum([_node_inertia(params, options, j) for j in range(n)], axis=0)
        else:
            body = spec.worldbody.add_body(name=name, pos=[0.0, 0.0, height - depth[i]])
            body.childclass = "swinging_spring"
            for axis_name, axis in axes.items():
                body.add_joint(
                    name=f"{axis_name}_{i + 1}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis
                )
            node = np.zeros(3)
        body.explicitinertial = True
        body.mass = float(mu[i])
        body.ipos = node
        body.inertia = inertia
        _add_node_geoms(body, i, node, lengths, params, options)
        site = "bob_site" if last else f"node_{i + 1}"
        _add_segment_tendon(spec, i + 1, above, site, params, options)
        above = site


def _node_tree(count: int) -> dict[int, int]:
    """The parent of each node ``1..count`` (0: the coil's frame) in a balanced binary tree
    whose in-order is ``1..count``, listed parents first.

    Two nodes that follow each other along the coil are then always one above the other in the
    tree, so a tendon through both stays within MuJoCo's sparse mass matrix (which keeps only a
    dof's ancestors); the tree is ``log2(count)`` deep, so the cost per step stays near ``O(n)``.
    """
    parent: dict[int, int] = {}

    def place(lo: int, hi: int, up: int) -> None:
        if lo > hi:
            return
        mid = (lo + hi + 1) // 2
        parent[mid] = up
        place(lo, mid - 1, mid)
        place(mid + 1, hi, mid)

    place(1, count, 0)
    return parent


def _offset_coefs(parent: dict[int, int], lower: int, upper: int) -> dict[int, float]:
    """Coefficients on the nodes' slides of ``xi_lower - xi_upper`` (a node's offset in the
    frame is the sum of its own and its ancestors' slides; node 0 and the bob: no offset)."""

    def path(j: int) -> list[int]:
        out = []
        while j in parent:
            out.append(j)
            j = parent[j]
        return out

    coefs: dict[int, float] = {}
    for sign, j in ((1.0, lower), (-1.0, upper)):
        for k in path(j):
            coefs[k] = coefs.get(k, 0.0) + sign
    return {k: v for k, v in coefs.items() if v != 0.0}


def _add_tendon_coil_tree(
    spec: mujoco.MjSpec, params: SpringParams, options: SpringOptions
) -> None:
    """The coil model ``"tree"``: the spring tendons with each ring's tilt (no bending
    stiffness either).

    The body ``coil_frame`` turns about the pivot on the hinges ``tilt_x``, ``tilt_y`` (about
    the world x axis, then its own y axis): its axis is the line from the pivot to the bob,
    which hangs on its slide ``stretch_n`` (the child body ``bob``). The nodes ``1..n-1``
    (bodies ``coil_i``, mass ``mu_i`` of :func:`~.geometry.node_masses`) sit in the frame on
    three slides ``x_i, y_i, z_i`` along its axes, each relative to its parent in the balanced
    tree of :func:`_node_tree` (qpos 0 at rest). Segment ``i`` is the spatial tendon
    ``segment_i`` from the node above (the pivot for the first) to node ``i``, with stiffness
    ``n k``, damping ``n c`` and spring length ``L0 / n``: the forces of the chain's slides.

    The rotary inertia the chain tilts with each segment (every ring's, the bob's) is carried
    as :func:`~.geometry.tilt_split` says: ``c`` on the frame (exact for the straight coil at
    any amplitude), the rest as the armature of the fixed tendons ``bend_x_i``, ``bend_y_i``
    (segment ``i``'s sideways offset in the frame plus its lever times the frame's tilt): the
    chain's kinetic energy to second order about rest, so every mode of the chain (measured to
    1e-11). Why a tree and not the nodes on world slides: MuJoCo adds a tendon's armature to
    the mass matrix only between a dof and its ancestors, so two nodes of separate trees
    would lose their coupling (``tests/test_coil_models.py``). The tree costs 2.0 times the
    step of ``"tendons"`` and 0.75 times the chain's at 16 segments (docs/real_spring.md,
    "Coil models"). Not here: bending stiffness.
    """
    lengths = segment_lengths(params, options)
    mu = node_masses(params, options)
    n = options.segments
    depth = np.cumsum(lengths)
    tiny = 1e-12 * params.m * params.l**2  # kg m^2: MuJoCo needs some inertia on every body
    c, armature, lever = tilt_split(params, options)
    frame = spec.worldbody.add_body(
        name="coil_frame", pos=[0.0, 0.0, pivot_height(params)], childclass="swinging_spring"
    )
    frame.add_joint(name="tilt_x", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[1.0, 0.0, 0.0])
    frame.add_joint(name="tilt_y", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 1.0, 0.0])
    frame.explicitinertial = True
    frame.mass = 1e-12 * params.m  # at the pivot: it neither moves nor weighs
    frame.ipos = [0.0, 0.0, 0.0]
    # the bob and the nodes carry `tiny` each, tilting with the frame too
    frame.inertia = [max(c - n * tiny, tiny), max(c - n * tiny, tiny), tiny]
    # a vanishing fluid geom: else MuJoCo's inertia-box drag would see the frame as a box of
    # sqrt(c / mass), kilometres, in any air or fitted drag
    nodrag = frame.add_geom(
        name="coil_frame_nodrag",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[NODRAG_SIZE, 0, 0],
        contype=0,
        conaffinity=0,
        group=5,
        rgba=[0, 0, 0, 0],
    )
    nodrag.fluid_ellipsoid = 1.0
    nodrag.fluid_coefs = [0.0] * 5
    bodies = {0: frame}
    parent = _node_tree(n - 1)
    for j, up in parent.items():
        body = bodies[up].add_body(
            name=f"coil_{j}",
            pos=[0.0, 0.0, -(depth[j - 1] - (depth[up - 1] if up else 0.0))],
            childclass="swinging_spring",
        )
        for axis_name, axis in (("x", [1.0, 0.0, 0.0]), ("y", [0.0, 1.0, 0.0])):
            body.add_joint(name=f"{axis_name}_{j}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis)
        body.add_joint(name=f"z_{j}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0.0, 0.0, 1.0])
        bodies[j] = body
    bob = frame.add_body(name="bob", childclass="swinging_spring")
    bob.add_joint(name=f"stretch_{n}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0.0, 0.0, -1.0])
    bodies[n] = bob
    for i in range(1, n + 1):
        body = bodies[i]
        node = np.array([0.0, 0.0, -depth[-1]]) if i == n else np.zeros(3)
        body.explicitinertial = True
        body.mass = float(mu[i - 1])
        body.ipos = node
        body.inertia = [tiny, tiny, tiny]
        _add_node_geoms(body, i - 1, node, lengths, params, options)
    above = "pivot"
    for i in range(1, n + 1):
        site = "bob_site" if i == n else f"node_{i}"
        _add_segment_tendon(spec, i, above, site, params, options)
        above = site
    for i in range(1, n + 1):
        coefs = _offset_coefs(parent, i, i - 1)
        # world x of a point at depth D below the pivot: xi_x - D tilt_y; world y: xi_y + D tilt_x
        for axis_name, hinge, sign in (("x", "tilt_y", -1.0), ("y", "tilt_x", 1.0)):
            bend = spec.add_tendon(name=f"bend_{axis_name}_{i}", group=5)
            bend.armature = float(armature[i - 1])
            if lever[i - 1] != 0.0:
                bend.wrap_joint(hinge, sign * float(lever[i - 1]))
            for k, coef in sorted(coefs.items()):
                bend.wrap_joint(f"{axis_name}_{k}", coef)


def _add_segment_tendon(
    spec: mujoco.MjSpec,
    i: int,
    above: str,
    site: str,
    params: SpringParams,
    options: SpringOptions,
) -> None:
    """Segment ``i`` (1-based) of a tendon coil: the spatial tendon ``segment_i`` from the site
    ``above`` to ``site`` with the chain's slide forces, stiffness ``n k``, damping ``n c`` and
    spring length ``L0 / n``."""
    n = options.segments
    rest = rest_length(params, options) / n
    tendon = spec.add_tendon(name=f"segment_{i}", width=0.004, rgba=[0.2, 0.45, 0.85, 1])
    tendon.stiffness = _first(tendon.stiffness, n * params.k)
    tendon.damping = _first(tendon.damping, n * options.damping_ns_per_m)
    tendon.springlength = np.array([rest, rest])
    tendon.wrap_site(above)
    tendon.wrap_site(site)


def _add_chain(spec: mujoco.MjSpec, params: SpringParams, options: SpringOptions) -> None:
    """The coil as a chain of ``n`` nested bodies, each on a ball and a slide joint."""
    lengths = segment_lengths(params, options)
    mu = node_masses(params, options)
    n = options.segments
    height = pivot_height(params)
    parent = spec.worldbody
    for i in range(n):
        last = i == n - 1
        body = parent.add_body(
            name="bob" if last else f"coil_{i + 1}",
            pos=[0.0, 0.0, height] if i == 0 else [0.0, 0.0, -lengths[i - 1]],
            childclass="swinging_spring",
        )
        ball = body.add_joint(name=f"ball_{i + 1}", type=mujoco.mjtJoint.mjJNT_BALL)
        if i > 0:
            ball.stiffness = _first(ball.stiffness, n * options.bending_stiffness_nm_per_rad)
        slide = body.add_joint(
            name=f"slide_{i + 1}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0.0, 0.0, -1.0]
        )
        slide.stiffness = _first(slide.stiffness, n * params.k)
        slide.springref = rest_length(params, options) / n - lengths[i]
        slide.damping = _first(slide.damping, n * options.damping_ns_per_m)
        node = np.array([0.0, 0.0, -lengths[i]])
        body.explicitinertial = True
        body.mass = float(mu[i])
        body.ipos = node
        body.inertia = _node_inertia(params, options, i)
        _add_node_geoms(body, i, node, lengths, params, options)
        parent = body


def _add_bob_geom(
    body: mujoco.MjsBody, node: NDArray, params: SpringParams, options: SpringOptions
) -> None:
    r = options.bob_radius_m
    if r == 0.0:
        body.add_geom(
            name="bob_sphere",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            pos=node,
            size=[0.05 * params.l, 0, 0],
            rgba=[0.85, 0.25, 0.15, 1],
        )
        return
    if options.bob_shape == "sphere":
        geom = body.add_geom(
            name="bob_sphere", type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=node, size=[r, 0, 0]
        )
    else:
        geom = body.add_geom(
            name="bob_sphere",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            pos=node,
            size=[r, 0.5 * options.bob_height, 0],
        )
    geom.rgba = [0.85, 0.25, 0.15, 1]
    if options.has_air:
        geom.fluid_ellipsoid = 1.0


def add_bob_drag_geoms(spec: mujoco.MjSpec, options: SpringOptions) -> mujoco.MjsGeom:
    """Edit ``spec`` (a real spring without air) so that MuJoCo's ellipsoid fluid model drags
    the bob alone: the bob's geom (a point bob: a new 0.1 mm geom ``bob_drag``) takes the
    fluid, every coil node a vanishing geom ``coil_nodrag_i`` that keeps the fluid model off
    it. The drag of a fit (``swingspring fit --spring-mass ...``, its ``--save-model`` files;
    the viscosity and density are the caller's); returns the bob's fluid geom.

    Why a separate geom for a point bob: its drawn sphere (0.05 l) would feel the ellipsoid
    model's viscous torque too, pi D^3 mu omega, on a spin inertia of ~1e-12 m l^2 (a damping
    rate of ~1e3 /s that no explicit step survives); a small geom carries the same force with a
    torque D^2 / 3 of it per unit speed.
    """

    def fluid_sphere(body, name: str, size: float, pos, coefs: list[float]):
        # an invisible, contact-free sphere that only MuJoCo's ellipsoid fluid model sees
        geom = body.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[size, 0, 0],
            pos=pos,
            contype=0,
            conaffinity=0,
            group=5,
            rgba=[0, 0, 0, 0],
        )
        geom.fluid_ellipsoid = 1.0
        geom.fluid_coefs = coefs
        return geom

    drag = [0.5, 0.0, 0.0, 0.0, 0.0]
    geom = spec.geom("bob_sphere")
    if options.bob_radius_m == 0.0:
        geom = fluid_sphere(spec.body("bob"), "bob_drag", POINT_DRAG_SIZE, geom.pos, drag)
    else:
        geom.fluid_ellipsoid = 1.0
        geom.fluid_coefs = drag
    for i in range(1, options.segments):
        body = spec.body(f"coil_{i}")
        fluid_sphere(body, f"coil_nodrag_{i}", NODRAG_SIZE, body.ipos, [0.0] * 5)
    return geom


def coil_points(model: mujoco.MjModel, data: mujoco.MjData) -> NDArray[np.float64]:
    """World positions of the pivot, the coil's nodes and the bob, m, shape (n + 1, 3).

    The polyline of the segmented coil after ``mj_kinematics``/``mj_forward`` (for a renderer);
    for the point-mass model it is the pivot and the bob.
    """
    names = ["pivot"]
    i = 1
    while mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"node_{i}") >= 0:
        names.append(f"node_{i}")
        i += 1
    names.append("bob_site")
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name) for name in names]
    return np.array([data.site_xpos[j] for j in ids])
