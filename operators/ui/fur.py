# SPDX-License-Identifier: GPL-3.0-or-later
"""Fur: hair ``Curves`` objects growing from any mesh, ready for Codim's fibre bake (MODEL.md eqs. 6-8).

:func:`make_fur` reads the emitter into numpy arrays (vertices, loop triangles, vertex normals, UVs),
lets the engine (``codim_addon.fur``) place seeded roots uniformly by area and shape straight
strands, and writes a Blender hair object attached the way Blender's own hair is (``surface``,
``surface_uv_map``, ``surface_uv_coordinate``, parented to the emitter), plus the two per-point
attributes the bake needs: the outward root normal (``ndstore.ROOT_NORMAL``) and the depth of the
coat above each point (``ndstore.COAT_DEPTH``). On Codim's n-D surfaces the strands grow in n-space
and keep their n-D points (``ndstore.write_nd``) so the n-D view re-projects them with the surface.
:func:`convert_particle_hair` turns a legacy hair particle system into the same kind of object with
Blender's own converter. Everything on the generate path is vectorised; the two exceptions, reading
a vertex group and finding the emitter triangle under each converted particle root, are loops that
Blender's API leaves no way around and are documented where they happen.
"""

import bpy
import numpy as np
from bpy.props import EnumProperty, FloatProperty, IntProperty, StringProperty
from mathutils import Matrix

from ...codim_addon import frames, presets
from ...codim_addon import fur as engine
from ..data import ndstore, subject
from ..live import live_switch
from ..view import nd_objects, view_attach, view_projection
from . import add

DIRECTIONS = (
    ("NORMAL", "Normal", "Strands stand along the surface normal (the paper's straight fibres)"),
    ("MERIDIAN", "Meridian", "Strands follow the north-south field: the direction toward +Z in the tangent plane"),
    ("UV", "UV", "Strands follow the direction of increasing U of the active UV map"),
    ("ATTRIBUTE", "Attribute", "Strands follow a per-vertex vector attribute of the mesh, in the tangent plane"),
)

UV_ATTRIBUTE = "surface_uv_coordinate"


# ------------------------------------------------------------------------------------------------
# reading the emitter


def _mesh_arrays(obj):
    """Vertices (V, 3), triangles (T, 3), triangle loops (T, 3), vertex normals (V, 3), float64."""
    if obj.mode == "EDIT":
        obj.update_from_editmode()
    mesh = obj.data
    mesh.calc_loop_triangles()
    nv, nt = len(mesh.vertices), len(mesh.loop_triangles)
    co = np.empty(nv * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    tris = np.empty(nt * 3, dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", tris)
    loops = np.empty(nt * 3, dtype=np.int32)
    mesh.loop_triangles.foreach_get("loops", loops)
    normals = np.empty(nv * 3, dtype=np.float32)
    mesh.vertex_normals.foreach_get("vector", normals)
    return (
        co.reshape(-1, 3).astype(np.float64),
        tris.reshape(-1, 3),
        loops.reshape(-1, 3),
        normals.reshape(-1, 3).astype(np.float64),
    )


def _uv_arrays(mesh):
    """The active UV map's name and per-loop UVs (L, 2) float64, or (None, None)."""
    layer = mesh.uv_layers.active
    if layer is None:
        return None, None
    uv = np.empty(len(mesh.loops) * 2, dtype=np.float32)
    layer.data.foreach_get("uv", uv)
    return layer.name, uv.reshape(-1, 2).astype(np.float64)


def vertex_group_weights(obj, name):
    """Weights (V,) of vertex group ``name`` (0 where a vertex is not in it). Blender keeps vertex
    groups outside the attribute system and offers no ``foreach_get`` for them, so this is a Python
    loop over the vertices' group memberships: only run when fur is generated with a vertex group,
    never on a bake path."""
    group = obj.vertex_groups.get(name)
    if group is None:
        raise ValueError(f"'{obj.name}' has no vertex group named '{name}'")
    index = group.index
    weights = np.zeros(len(obj.data.vertices))
    for vertex in obj.data.vertices:
        for element in vertex.groups:
            if element.group == index:
                weights[vertex.index] = element.weight
    return weights


def _vertex_vectors(mesh, name):
    """A per-vertex (POINT) FLOAT_VECTOR attribute (V, 3) float64."""
    attribute = mesh.attributes.get(name)
    if attribute is None or attribute.domain != "POINT" or attribute.data_type != "FLOAT_VECTOR":
        raise ValueError(f"the mesh has no per-vertex vector attribute named '{name}' (need FLOAT_VECTOR on POINT)")
    return ndstore.read_attribute(mesh, name, 3, dtype=np.float64)


# ------------------------------------------------------------------------------------------------
# geometry helpers (vectorised)


def _world_area(obj, co, tris, weights):
    m = np.array(obj.matrix_world, dtype=np.float64)
    world = co @ m[:3, :3].T + m[:3, 3]
    area = engine.triangle_areas(world, tris)
    if weights is not None:
        area = area * weights[tris].mean(axis=1)
    return float(area.sum())


def _nd_surface(obj):
    """The dimension n when ``obj`` is a Codim n-D surface (n > 3) with stored n-D points, else 3."""
    settings = obj.codim
    n = settings.ambient_dimension
    if settings.kind == "SURFACE" and n > 3 and ndstore.has_nd(obj.data, n):
        return n
    return 3


def project_like(surface, points):
    """Project n-D points to 3-space with ``surface``'s view (``view_projection``), the way the surface
    itself is projected; ValueError when any lies at or behind the n-D eye."""
    angles, mode, distance = nd_objects.view_settings(surface)
    return view_projection.project_points(points, None, angles, mode, distance)[0]


def _nd_strands(surface, tris, index, bary, lengths, segments, direction_random, seed):
    """Strands in n-space on a Codim n-D surface: the root interpolated on the n-D vertices, the
    direction the normal-space part of the radial direction p/|p| (exactly p/|p| on the Clifford
    torus, which lies on a 3-sphere), or the first normal-space axis where that part vanishes.
    Returns (n-D points (P, n), n-D root directions (S, n), n-D roots (S, n), the surface's
    orthonormal tangent planes at the roots (S, 2, n))."""
    n = surface.codim.ambient_dimension
    pts, ders = ndstore.read_nd(surface.data, n, k=2)
    roots = engine.interpolate(pts, tris, index, bary)
    if ders is not None:
        spans = engine.interpolate(ders.reshape(len(pts), -1), tris, index, bary).reshape(-1, 2, n)
    else:
        spans = np.stack([pts[tris[:, 1]] - pts[tris[:, 0]], pts[tris[:, 2]] - pts[tris[:, 0]]], axis=1)[index]
    frame, _ = frames.tangent_frame(spans)
    radial = roots - np.einsum("sk,skn->sn", np.einsum("sn,skn->sk", roots, frame), frame)
    length = np.linalg.norm(radial, axis=1)
    bad = length <= 1e-9 * np.maximum(np.linalg.norm(roots, axis=1), 1e-300)
    if np.any(bad):
        radial[bad] = frames.normal_frame(frame[bad])[:, 0]
        length[bad] = 1.0
    normal = radial / length[:, None]
    directions = engine.strand_directions(normal, jitter=direction_random, seed=seed)
    return engine.strand_points(roots, directions, lengths, segments), normal, roots, frame


# ------------------------------------------------------------------------------------------------
# writing the hair object


def _check_surface(surface_obj):
    if surface_obj is None or surface_obj.type != "MESH":
        raise ValueError("fur needs a mesh object to grow from (select a mesh and make it active)")
    if len(surface_obj.data.polygons) == 0:
        raise ValueError(f"'{surface_obj.name}' has no faces: fur grows from faces")


def _attach(obj, surface, uv_name):
    """Attach a hair object to its emitter the way Blender's own hair is: surface, UV map, parent
    with identity local transform (so the hair moves with the surface)."""
    obj.data.surface = surface
    if uv_name is not None:
        obj.data.surface_uv_map = uv_name
    obj.parent = surface
    obj.matrix_parent_inverse = Matrix.Identity(4)
    obj.matrix_basis = Matrix.Identity(4)


FOLLOW_MODIFIER = "Codim Follow Surface"
"""The Geometry Nodes modifier through which fur follows its deforming surface (a contract)."""
FOLLOW_GROUP = "Codim Follow Surface"


def _follow_group():
    """The shared group of :data:`FOLLOW_MODIFIER`: Blender's Deform Curves on Surface, which moves
    each strand with its root's triangle from the surface's ``rest_position`` to the surface as
    drawn (armature, shape keys, deforming modifiers), found by the curves' ``surface_uv_coordinate``
    on the surface's ``surface_uv_map``: how Blender's own hair follows a character."""
    tree = next((t for t in bpy.data.node_groups if t.get(ndstore.NODE_GROUP) == FOLLOW_GROUP and not t.library), None)
    if tree is not None:
        return tree
    tree = bpy.data.node_groups.new(FOLLOW_GROUP, "GeometryNodeTree")
    tree[ndstore.NODE_GROUP] = FOLLOW_GROUP
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    inputs, outputs = tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")
    deform = tree.nodes.new("GeometryNodeDeformCurvesOnSurface")
    inputs.location, deform.location, outputs.location = (-250, 0), (0, 0), (250, 0)
    tree.links.new(inputs.outputs[0], deform.inputs[0])
    tree.links.new(deform.outputs[0], outputs.inputs[0])
    return tree


def follows(obj):
    """The modifier through which hair ``obj`` follows its surface's deformation, or None."""
    if obj is None or obj.type != "CURVES":
        return None
    for mod in obj.modifiers:
        group = getattr(mod, "node_group", None)
        if mod.type == "NODES" and group is not None and group.get(ndstore.NODE_GROUP) == FOLLOW_GROUP:
            return mod
    return None


def follow_surface(obj, surface):
    """Make fur ``obj`` follow ``surface`` as it deforms, as Blender's own hair does: the surface
    keeps its ``rest_position`` (``add_rest_position_attribute``) and the fur gets
    :data:`FOLLOW_MODIFIER` first in its stack. Raises ValueError when the surface has no UV map
    (Deform Curves on Surface finds roots by it)."""
    if obj.data.surface_uv_map not in surface.data.uv_layers:
        raise ValueError(
            f"'{surface.name}' deforms but has no UV map: fur follows a deforming surface by its UV "
            "map (add one: UV > Unwrap), or apply its modifiers and shape keys first"
        )
    surface.add_rest_position_attribute = True
    mod = follows(obj) or obj.modifiers.new(FOLLOW_MODIFIER, "NODES")
    mod.node_group = _follow_group()
    obj.modifiers.move(list(obj.modifiers).index(mod), 0)
    return mod


def following_text(obj):
    """What the panel says of fur that follows its surface (None for other objects)."""
    if follows(obj) is None or obj.data.surface is None:
        return None
    return f"Follows '{obj.data.surface.name}' as it deforms (Deform Curves on Surface), lit per frame"


def _set_codim(obj, surface, n):
    settings = obj.codim
    settings.kind = "FUR"
    settings.manifold_dimension = 1
    settings.ambient_dimension = n
    settings.surface = surface
    if not settings.condition:
        settings.condition = True
    if n > 3 and settings.space != surface.codim.space:
        settings.space = surface.codim.space
    if len(obj.data.materials) == 0:
        obj.data.materials.append(None)


def _write_fur_attributes(curves, root_normals, depth):
    ndstore.write_attribute(curves, ndstore.ROOT_NORMAL, root_normals, kind="FLOAT_VECTOR")
    ndstore.write_attribute(curves, ndstore.COAT_DEPTH, depth)


def _write_root_triangles(curves, vertices, weights, surface_points):
    """Per strand, the surface's triangle its root lies in (vertex indices) and the barycentric
    weights there, and the surface's vertex count: the live group reads the root normals of deformed
    fur off the surface's evaluated mesh by index (``ndstore.ROOT_VERTEX``)."""
    for j in range(3):
        ndstore.write_attribute(curves, ndstore.ROOT_VERTEX.format(j), vertices[:, j].astype(np.int32), "INT", "CURVE")
    ndstore.write_attribute(curves, ndstore.ROOT_WEIGHTS, weights.astype(np.float32), "FLOAT_VECTOR", "CURVE")
    for name, value in ((ndstore.SURFACE_POINTS, surface_points), (ndstore.STRANDS, len(vertices))):
        ndstore.write_attribute(curves, name, np.full(len(vertices), value, dtype=np.int32), "INT", "CURVE")


def make_fur(
    surface_obj,
    *,
    count=None,
    density=None,
    length=0.1,
    segments=1,
    direction="NORMAL",
    direction_attribute="",
    blend=0.0,
    length_random=0.0,
    direction_random=0.0,
    radius=0.002,
    seed=0,
    vertex_group="",
    name=None,
    collection=None,
):
    """Grow straight fur on ``surface_obj`` (a mesh with faces) and return the new hair ``Curves``
    object (MODEL.md, "Mixed dimensions" and "Fur attenuation").

    ``count`` strands, or ``density`` strands per unit of world-space area (the surface's area in
    the scene, weighted by the vertex group if one is given). Roots are uniform by area (times the
    vertex group's weight), seeded by ``seed``: the same arguments always give the same fur.
    Each strand has ``segments`` straight segments (1 is the paper's straight vectors) and length
    ``length`` * (1 - ``length_random`` * U), in the surface's local units. ``direction`` picks the
    field the strands follow: 'NORMAL' (the vertex-normal at the root; ``blend`` is unused),
    'MERIDIAN' (toward the surface's local +Z in the tangent plane, the north-south field of a
    sphere, undefined at the poles where the strands keep to the normal), 'UV' (d position / d u
    of the active UV map) or
    'ATTRIBUTE' (the per-vertex vector attribute ``direction_attribute``, interpolated); a field
    is made tangent to the surface and ``blend`` in [0, 1] lifts it toward the normal (0 lies along
    the field, 1 stands along the normal, through the angle (1 - blend) * 90 degrees from the
    normal). ``direction_random`` tilts every strand by a random angle up to that many radians.

    The object is attached like Blender's own hair (``surface``, ``surface_uv_map``, the CURVE
    attribute ``surface_uv_coordinate`` from the roots' barycentric UVs, parented to the surface
    with an identity local transform) and carries, per point, ``ndstore.ROOT_NORMAL`` (unit
    outward surface normal at the root, local space) and ``ndstore.COAT_DEPTH`` (h = H - y along
    the root normal: the strand's height at the root, 0 at its tip), ``Object.codim.kind`` 'FUR'
    with k = 1 and ``surface`` set.

    On a Codim n-D surface (``codim.kind`` 'SURFACE', n > 3, stored n-D points) the strands grow
    in n-space from roots interpolated on the n-D vertices along the normal-space part of the
    radial direction (p/|p| for the Clifford torus) and keep their n-D points (``ndstore.write_nd``)
    so the n-D view re-projects them with the surface; the 3D points are projected with the
    surface's current view. ROOT_NORMAL is then the normal of the *projected* surface at the root
    (oriented toward the projected strand), what conditioning in 'PROJECTED' space needs: each
    strand keeps its surface's n-D tangent plane at the root (``ndstore.write_root_frame``), and
    every re-projection pushes it forward again (``view_projection.fur_root_normals``), so the normal
    follows the view. COAT_DEPTH is measured in n-space along the n-D strand normal, so it does not
    depend on the view. AMBIENT choice: lit in n-space, the fibres' tangents come from their stored
    n-D points and they are neither conditioned nor attenuated (an n-D surface of codimension > 1
    has no single outward normal to condition by; the bake says so).

    On a surface that deforms (an Armature, shape keys, deforming modifiers: ``subject.may_deform``)
    the fur is grown on its rest shape (its data) and follows it as Blender's own hair does
    (:func:`follow_surface`: Deform Curves on Surface from the surface's ``rest_position`` by the
    UV map), so it is lit live per frame on the deformed surface's normals.

    Raises ValueError, before creating anything, for a missing or face-less mesh, a count of 0,
    a vertex group with zero total weight, a deforming surface without a UV map and any bad
    parameter.
    """
    _check_surface(surface_obj)
    if direction not in {d[0] for d in DIRECTIONS}:
        raise ValueError(f"direction must be one of {[d[0] for d in DIRECTIONS]}, got {direction!r}")
    if not 0.0 <= float(blend) <= 1.0:
        raise ValueError(f"blend must be in [0, 1], got {blend!r}")
    if not float(radius) > 0.0:
        raise ValueError(f"radius must be positive, got {radius!r}")
    mesh = surface_obj.data
    co, tris, loop_tris, normals = _mesh_arrays(surface_obj)
    if len(tris) == 0:
        raise ValueError(f"'{surface_obj.name}' has no faces: fur grows from faces")
    weights = vertex_group_weights(surface_obj, vertex_group) if vertex_group else None
    if weights is not None and not weights.sum() > 0:
        raise ValueError(f"vertex group '{vertex_group}' has zero total weight: nowhere to grow fur")
    if density is not None and count is None:
        if not float(density) > 0:
            raise ValueError(f"density must be positive, got {density!r}")
        count = int(round(float(density) * _world_area(surface_obj, co, tris, weights)))
        if count < 1:
            raise ValueError(f"a density of {density:g} per unit area gives no strands on '{surface_obj.name}'")
    if count is None or isinstance(count, bool) or int(count) != count or count < 1:
        raise ValueError(f"fur needs at least one strand, got count={count!r}")
    count, segments = int(count), int(segments)
    if segments < 1:
        raise ValueError(f"segments must be at least 1, got {segments!r}")
    seed_roots, seed_dirs, seed_lengths = engine.seeds(seed)

    index, bary = engine.sample_surface(co, tris, count, seed=seed_roots, weights=weights)
    lengths = engine.strand_lengths(count, float(length), randomness=float(length_random), seed=seed_lengths)
    per = segments + 1
    uv_name, uv = _uv_arrays(mesh)
    n = _nd_surface(surface_obj)
    follow = n == 3 and subject.may_deform(surface_obj)
    if follow and uv_name is None:
        raise ValueError(
            f"'{surface_obj.name}' deforms but has no UV map: fur follows a deforming surface by its "
            "UV map (add one: UV > Unwrap), or apply its modifiers and shape keys first"
        )
    nd_points = None
    if n > 3:
        if direction != "NORMAL":
            raise ValueError("fur on an n-D surface grows along its normal space: use direction 'NORMAL'")
        nd_points, nd_normals, nd_roots, root_frame = _nd_strands(
            surface_obj, tris, index, bary, lengths, segments, float(direction_random), seed_dirs
        )
        points = project_like(surface_obj, nd_points).astype(np.float32)
        depth = engine.coat_depth(nd_points, nd_roots, nd_normals, np.full(count, per)).astype(np.float32)
        del nd_normals, nd_roots
        point_normals = np.zeros_like(points)  # the projected surface's, once the object exists (below)
        root_uv = engine.interpolate(uv, loop_tris, index, bary).astype(np.float32) if uv is not None else None
    else:
        field = None
        if direction == "UV":
            if uv is None:
                raise ValueError(f"direction 'UV' needs a UV map on '{surface_obj.name}'")
            field = engine.uv_tangents(co, tris, uv, loop_tris)
        elif direction == "ATTRIBUTE":
            if not direction_attribute:
                raise ValueError("direction 'ATTRIBUTE' needs the name of a vector attribute")
            field = _vertex_vectors(mesh, direction_attribute)
        domain = {"MERIDIAN": "CONSTANT", "UV": "TRIANGLE"}.get(direction, "VERTEX")
        if direction == "MERIDIAN":
            field = np.array([0.0, 0.0, 1.0])
        points, point_normals, depth, root_uv = engine.grow_strands(
            co,
            tris,
            normals,
            index,
            bary,
            lengths,
            segments,
            field=field,
            field_domain=domain,
            blend=float(blend),
            jitter=float(direction_random),
            seed=seed_dirs,
            uv=uv,
            uv_triangles=loop_tris,
        )
    del lengths

    curves = bpy.data.hair_curves.new(name or f"{surface_obj.name} Fur")
    curves.add_curves([per] * count)
    curves.position_data.foreach_set("vector", points.ravel())
    del points
    ndstore.write_attribute(curves, "radius", np.full(count * per, float(radius), dtype=np.float32))
    _write_fur_attributes(curves, point_normals, depth)
    del point_normals, depth
    if root_uv is not None:
        attribute = curves.attributes.new(UV_ATTRIBUTE, "FLOAT2", "CURVE")
        attribute.data.foreach_set("vector", root_uv.ravel())
    _write_root_triangles(curves, tris[index], bary, len(co))
    if nd_points is not None:
        ndstore.write_nd(curves, nd_points)
    obj = bpy.data.objects.new(curves.name, curves)
    if collection is None:
        collection = surface_obj.users_collection[0] if surface_obj.users_collection else bpy.context.collection
    collection.objects.link(obj)
    _attach(obj, surface_obj, uv_name)
    _set_codim(obj, surface_obj, n)
    if follow:
        follow_surface(obj, surface_obj)
    if n > 3:
        ndstore.write_root_frame(curves, root_frame)
        normals = view_projection.fur_root_normals(obj, ndstore.read_positions(curves))
        ndstore.write_attribute(curves, ndstore.ROOT_NORMAL, normals, kind="FLOAT_VECTOR")
        view_attach.mark_projected(obj)
    curves.update_tag()
    return obj


# ------------------------------------------------------------------------------------------------
# legacy particle hair


def _hair_system(obj, name):
    systems = [ps for ps in obj.particle_systems if ps.settings.type == "HAIR"]
    if name:
        systems = [ps for ps in systems if ps.name == name]
    if not systems:
        raise ValueError(f"'{obj.name}' has no hair particle system" + (f" named '{name}'" if name else ""))
    return systems[0]


def _nearest_roots(surface_obj, roots):
    """Triangle index and barycentric coordinates of the surface point nearest each root. The
    nearest-point query is a BVH tree lookup per root (mathutils offers no batched query); the
    rest (``engine.barycentric``) is vectorised. Only run when converting
    particle hair, never when baking."""
    from mathutils.bvhtree import BVHTree

    co, tris, _, normals = _mesh_arrays(surface_obj)
    tree = BVHTree.FromPolygons(co.tolist(), tris.tolist(), all_triangles=True)
    found = [tree.find_nearest(p) for p in roots.tolist()]
    index = np.array([-1 if f[2] is None else f[2] for f in found], dtype=np.int64)
    if np.any(index < 0):
        raise ValueError("some hair roots are not near the emitter surface")
    near = np.array([f[0][:] for f in found], dtype=np.float64)
    bary = engine.barycentric(co, tris, index, near)
    return co, tris, normals, index, bary


def convert_particle_hair(emitter, *, particle_system="", radius=None, hide_particles=True):
    """Convert ``emitter``'s legacy hair particle system (children included) into a hair
    ``Curves`` object with Blender's own converter, attach it to the emitter like generated fur
    (surface, UV map and coordinates, parent) and give it ROOT_NORMAL (the emitter's interpolated
    vertex normal at the nearest surface point to each strand's first point) and COAT_DEPTH, so it
    bakes like :func:`make_fur`'s fur. ``hide_particles`` hides the particle system's modifier in
    the viewport and render so the hair is not drawn twice. Returns the new object."""
    _check_surface(emitter)
    system = _hair_system(emitter, particle_system)
    before = set(bpy.data.objects)
    view_layer = bpy.context.view_layer
    with bpy.context.temp_override(
        active_object=emitter, object=emitter, selected_objects=[emitter], selected_editable_objects=[emitter]
    ):
        previous = emitter.particle_systems.active_index
        emitter.particle_systems.active_index = list(emitter.particle_systems).index(system)
        result = bpy.ops.curves.convert_from_particle_system()
        emitter.particle_systems.active_index = previous
    created = [o for o in bpy.data.objects if o not in before and o.type == "CURVES"]
    if result != {"FINISHED"} or not created:
        raise ValueError(f"Blender could not convert the particle hair of '{emitter.name}'")
    obj = created[0]
    curves = obj.data
    try:
        points = ndstore.read_positions(curves).astype(np.float64)
        offsets = np.empty(len(curves.curves) + 1, dtype=np.int32)
        curves.curve_offset_data.foreach_get("value", offsets)
        counts = np.diff(offsets).astype(np.int64)
        if len(counts) == 0 or np.any(counts < 1):
            raise ValueError(f"the particle hair of '{emitter.name}' has no strands")
        # the converter writes points in the emitter's local space on an object placed like it
        local = np.array(emitter.matrix_world.inverted() @ obj.matrix_world, dtype=np.float64)
        points = points @ local[:3, :3].T + local[:3, 3]
        roots = points[offsets[:-1]]
        co, tris, normals, index, bary = _nearest_roots(emitter, roots)
        root_normals = engine.root_normals(engine.interpolate(normals, tris, index, bary), co, tris, index)
        depth = engine.coat_depth(points, roots, root_normals, counts)
        uv_name, uv = _uv_arrays(emitter.data)
    except Exception:
        bpy.data.objects.remove(obj)
        if curves.users == 0:
            bpy.data.hair_curves.remove(curves)
        raise
    ndstore.write_positions(curves, points)
    if radius is not None:
        ndstore.write_attribute(curves, "radius", np.full(len(points), float(radius), dtype=np.float32))
    _write_fur_attributes(curves, np.repeat(root_normals.astype(np.float32), counts, axis=0), depth)
    if uv is not None:
        root_uv = engine.interpolate(uv, _mesh_arrays(emitter)[2], index, bary)
        attribute = curves.attributes.get(UV_ATTRIBUTE) or curves.attributes.new(UV_ATTRIBUTE, "FLOAT2", "CURVE")
        attribute.data.foreach_set("vector", root_uv.astype(np.float32).ravel())
    _attach(obj, emitter, uv_name)
    _set_codim(obj, emitter, 3)
    if hide_particles:
        for modifier in emitter.modifiers:
            if modifier.type == "PARTICLE_SYSTEM" and modifier.particle_system == system:
                modifier.show_viewport = False
                modifier.show_render = False
    view_layer.update()
    return obj


# ------------------------------------------------------------------------------------------------
# operators


def _progress(context):
    wm = context.window_manager if context.window is not None else None
    return wm


class CODIM_OT_add_fur(bpy.types.Operator):
    """Grow straight fur on the active mesh, ready for Codim's fibre bake"""

    bl_idname = "codim.add_fur"
    bl_label = "Add Codim Fur"
    bl_options = {"REGISTER", "UNDO"}

    count: IntProperty(name="Count", min=1, soft_max=1_000_000, default=10_000, description="Number of strands")
    length: FloatProperty(
        name="Length",
        min=1e-6,
        soft_max=1.0,
        default=0.1,
        subtype="DISTANCE",
        description="Strand length in the surface's local units",
    )
    segments: IntProperty(
        name="Segments",
        min=1,
        soft_max=16,
        default=1,
        options={"SKIP_SAVE"},
        description="Straight segments per strand (1: the paper's straight vectors); unless "
        "you set it, the scene's Quality preset chooses it for a coat without "
        "attenuation (Coat Density 0)",
    )
    direction: EnumProperty(
        name="Direction", items=DIRECTIONS, default="NORMAL", description="Field the strands follow"
    )
    direction_attribute: StringProperty(
        name="Attribute", default="", description="Per-vertex vector attribute for the Attribute direction"
    )
    blend: FloatProperty(
        name="Lift",
        min=0.0,
        max=1.0,
        default=0.0,
        subtype="FACTOR",
        description="Blend the tangent field with the normal: 0 lies along the field, 1 stands along the normal",
    )
    length_random: FloatProperty(
        name="Length Randomness",
        min=0.0,
        max=1.0,
        default=0.0,
        subtype="FACTOR",
        description="Shorten each strand by a random fraction up to this",
    )
    direction_random: FloatProperty(
        name="Direction Randomness",
        min=0.0,
        max=np.pi,
        default=0.0,
        subtype="ANGLE",
        description="Tilt each strand by a random angle up to this",
    )
    radius: FloatProperty(
        name="Radius", min=1e-7, soft_max=0.05, default=0.002, subtype="DISTANCE", description="Strand radius"
    )
    seed: IntProperty(name="Seed", min=0, default=0, description="Random seed: the same seed gives the same fur")
    vertex_group: StringProperty(
        name="Vertex Group", default="", description="Grow fur only where this vertex group has weight (optional)"
    )

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        for prop in ("count", "length", "segments", "direction"):
            layout.prop(self, prop)
        obj = context.active_object
        if self.direction == "ATTRIBUTE" and obj is not None and obj.type == "MESH":
            layout.prop_search(self, "direction_attribute", obj.data, "attributes")
        if self.direction != "NORMAL":
            layout.prop(self, "blend")
        for prop in ("length_random", "direction_random", "radius", "seed"):
            layout.prop(self, prop)
        if obj is not None and obj.type == "MESH":
            layout.prop_search(self, "vertex_group", obj, "vertex_groups")

    def execute(self, context):
        wm = _progress(context)
        if wm is not None:
            wm.progress_begin(0, 1)
        try:
            segments = self.segments
            if not self.properties.is_property_set("segments"):
                segments = presets.fur_segments(context.scene.codim.quality, 0.0)  # a new coat has rho = 0
            obj = make_fur(
                context.active_object,
                count=self.count,
                length=self.length,
                segments=segments,
                direction=self.direction,
                direction_attribute=self.direction_attribute,
                blend=self.blend,
                length_random=self.length_random,
                direction_random=self.direction_random,
                radius=self.radius,
                seed=self.seed,
                vertex_group=self.vertex_group,
                collection=context.collection,
            )
        except ValueError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        finally:
            if wm is not None:
                wm.progress_end()
        for other in context.selected_objects:
            other.select_set(False)
        obj.select_set(True)
        context.view_layer.objects.active = obj
        live_switch.start(obj, context.scene)
        return {"FINISHED"}


class CODIM_OT_convert_particle_hair(bpy.types.Operator):
    """Convert the active mesh's hair particle system into Codim fur (Blender's converter, then
    root normals and coat depth for the fibre bake)"""

    bl_idname = "codim.convert_particle_hair"
    bl_label = "Convert Particle Hair to Codim Fur"
    bl_options = {"REGISTER", "UNDO"}

    particle_system: StringProperty(
        name="Particle System", default="", description="Hair particle system to convert (empty: the first)"
    )

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT"

    def execute(self, context):
        try:
            obj = convert_particle_hair(context.active_object, particle_system=self.particle_system)
        except ValueError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        context.view_layer.objects.active = obj
        return {"FINISHED"}


FUR_ENTRIES = (
    # (operator, label, icon, properties), as add.ADD_ENTRIES
    ("codim.add_fur", "Fur", "STRANDS", {}),
    ("codim.convert_particle_hair", "Fur from Particle Hair", "PARTICLES", {}),
)
"""Fur's entries, in Add > Curve (as "Codim Fur", ...) and in the sidebar's Add panel."""


def _menu(self, context):
    self.layout.separator()
    add.draw_entries(self.layout, FUR_ENTRIES, prefix="Codim ")


classes = (CODIM_OT_add_fur, CODIM_OT_convert_particle_hair)


_register_classes, _unregister_classes = bpy.utils.register_classes_factory(classes)


def register():
    _register_classes()
    bpy.types.VIEW3D_MT_curve_add.append(_menu)


def unregister():
    bpy.types.VIEW3D_MT_curve_add.remove(_menu)
    _unregister_classes()
