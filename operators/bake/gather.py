# SPDX-License-Identifier: GPL-3.0-or-later
"""Gathering what a bake lights: for one object, the points, frames, root normals and coat depths
the engine shades (:class:`Geometry`), as :func:`subject.subject` says the object is lit, and the
n-D light and view of objects lit in n-space. Like glTF-Blender-IO's gathering, it reads Blender
and writes nothing; ``bake`` shades what it gathers and ``bake_write`` writes the colours.

What is drawn is what is baked: when an object's modifiers or shape keys move its points (deform
modifiers such as Armature, Lattice, Simple Deform or Displace, shape keys; the evaluated geometry
has as many points as ``obj.data``), :func:`drawn` gives the evaluated positions and they are lit
with the frames of the drawn geometry: the evaluated vertex normals of a mesh, the polyline
tangents of the evaluated points of curves (a Codim object then loses its analytic frames in
3-space, which no longer describe what is drawn; lit in n-space, n > 3, it keeps its n-D
coordinates and the bake says that the drawn deformation is not lit). Fibres find their root
normals as ``subject`` says: Codim fur drawn as its data its stored ones (``ndstore.ROOT_NORMAL``;
n-D fur's as its View modifier draws them, pushed forward through the current view) and coat
depths; hair attached to a surface (Blender's own, and Codim fur whose points deform) the
surface's vertex normals as drawn, sampled at each strand's ``surface_uv_coordinate``
(``codim_addon.fur_roots.sampled_roots``), with depths measured from the strand's tip, as the live group
samples them. An object whose evaluated points equal its data's (no modifiers, no shape keys, or
ones that move nothing; Codim's own live-shading modifier never does) takes exactly the
undeformed path. Modifiers that change the number of points (Subdivision Surface, generators,
hair node groups) are refused with :class:`BakeError`: turn on Live shading or apply them. The
depsgraph is the caller's or ``bpy.context.evaluated_depsgraph_get()``. What is computed from the
drawn positions is kept in ``bake_cache``.
"""

from dataclasses import dataclass

import bpy
import numpy as np

from ...codim_addon import frames, projection, shading, transforms
from ...codim_addon import fur as engine_fur
from ..data import codim_modifiers, ndstore, scene_data, subject
from ..data import objects as blender_objects
from ..nodes import view_nodes
from ..view import lighting_frames, nd_objects, view_projection
from . import cache as bake_cache
from . import checks


class BakeError(ValueError):
    """A bake the user can fix (its message says how); nothing was written."""


def bakeable(obj):
    """Whether ``obj`` can be baked: a mesh or hair curves object with at least one point."""
    try:
        return obj is not None and obj.type in {"MESH", "CURVES"} and ndstore.point_count(obj.data) > 0
    except (ReferenceError, KeyError):
        return False


def _matrix(obj, depsgraph):
    if depsgraph is not None:
        try:
            obj = obj.evaluated_get(depsgraph)
        except (RuntimeError, ReferenceError):
            pass
    m = np.array(obj.matrix_world, dtype=np.float64)
    linear = m[:3, :3]
    if not np.isfinite(m).all() or np.linalg.det(linear) == 0:  # the size-relative test: checks.refusal
        raise BakeError(f"'{obj.name}' has a zero or invalid scale: apply a non-zero scale before baking")
    return linear.astype(np.float32), m[:3, 3].astype(np.float32)


def _finite(obj, array, what="coordinates"):
    if not np.isfinite(array).all():
        bad = int(np.count_nonzero(~np.isfinite(array).reshape(len(array), -1).all(axis=1)))
        raise BakeError(
            f"'{obj.name}': {bad} point{'s have' if bad != 1 else ' has'} non-finite {what} "
            "(NaN or infinity): fix the geometry before baking"
        )


def _vertex_normals(mesh):
    normals = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertex_normals.foreach_get("vector", normals)
    return normals.reshape(-1, 3)


def _drawn_normals(obj, depsgraph=None, linear=None):
    """Vertex normals (N, 3) of ``obj``'s mesh as drawn before the user's modifiers: for an object
    the View modifier draws (its data positions are not what is drawn), the evaluated mesh's, when
    it has the data's points; else the data's. In world space (not unit) with ``linear``, the
    object's 3 x 3 map."""
    normals = _object_normals(obj, depsgraph)
    return normals if linear is None else transforms.apply(normals, np.linalg.inv(linear).T)


def _object_normals(obj, depsgraph):
    if nd_objects.needs_view(obj) and codim_modifiers.view_modifier(obj) is not None:
        try:
            scene = obj.users_scene[0] if obj.users_scene else bpy.context.scene
            mesh = obj.evaluated_get(scene_data.depsgraph(scene, depsgraph)).data
        except (RuntimeError, ReferenceError, AttributeError):
            mesh = None
        if mesh is not None and len(mesh.vertices) == len(obj.data.vertices):
            return _vertex_normals(mesh)
    return _vertex_normals(obj.data)


def _curve_offsets(curves):
    """The first point of each strand and the total, (S + 1,) int32 (strand counts are their differences)."""
    offsets = np.empty(len(curves.curves) + 1, dtype=np.int32)
    curves.curve_offset_data.foreach_get("value", offsets)
    return offsets


def _read_fur(obj):
    """Raw root normals (N, 3) and coat depths (N,) or None, as stored; n-D fur drawn by the View
    modifier (whose group pushes its root planes forward, ``view_nodes.draws_fibre_tangents``) has
    its normals as the current view shows them (``view_projection.fur_root_normals``), not the stored ones
    of the view it was grown or last re-projected in."""
    data = obj.data
    depth = ndstore.read_attribute(data, ndstore.COAT_DEPTH)
    if nd_objects.needs_view(obj) and view_nodes.draws_fibre_tangents(obj):
        normals = view_projection.fur_root_normals(obj, view_projection.drawn_positions(obj))
        if normals is not None:
            return normals, depth
    return ndstore.read_attribute(data, ndstore.ROOT_NORMAL, 3), depth


@dataclass
class Geometry:
    """What the engine lights: points (N, n), frame (N, rows, n) (normal rows when ``is_normal``),
    k, n; ``fur`` None or (root normals (N, 3), coat depths (N,) or None) in the same space;
    ``outward`` the outward unit normals (N, 3) of a mesh lit in 3-space when they are known
    already (None: :func:`outward` finds them); ``centre`` of the points' bounding box, filled
    when first needed; ``off_surface`` how many strands have roots sampled on a surface whose UV
    map does not hold them (``subject`` ``ROOT_SURFACE``)."""

    points: np.ndarray
    basis: np.ndarray
    is_normal: bool
    k: int
    n: int
    fur: tuple = None
    outward: np.ndarray = None
    centre: np.ndarray = None
    off_surface: int = 0

    def box_centre(self):
        if self.centre is None:  # per column: a strided (N, 3) reduction costs 4x more
            p = self.points
            lo = np.array([p[:, i].min() for i in range(p.shape[1])], dtype=p.dtype)
            hi = np.array([p[:, i].max() for i in range(p.shape[1])], dtype=p.dtype)
            self.centre = 0.5 * (lo + hi)
        return self.centre


def _count(data):
    try:
        return ndstore.point_count(data)
    except (KeyError, AttributeError, ReferenceError):  # no points at all: no position attribute
        return 0


def _changes_count(obj, count):
    what = subject.what_changes(obj)
    expected = ndstore.point_count(obj.data)
    return BakeError(
        f"'{obj.name}': {what} the number of points ({expected:,} to {count:,}), so a bake of its "
        "points cannot colour what is drawn: turn on Live shading (Object.codim.live, in the Codim "
        "sidebar's Bake panel) or apply the modifiers"
    )


def drawn(obj, scene, depsgraph):
    """(evaluated data, its positions (N, 3)) when ``obj`` draws points other than ``obj.data``'s
    (deform modifiers, shape keys), else (None, the data's positions or None when not read).
    Raises BakeError when what is drawn has another number of points."""
    if not subject.may_deform(obj):
        return None, None
    try:
        evaluated = obj.evaluated_get(scene_data.depsgraph(scene, depsgraph))
    except (RuntimeError, ReferenceError, AttributeError, TypeError, IndexError) as error:
        raise BakeError(
            f"'{obj.name}': its modifiers or shape keys could not be evaluated ({error}): "
            "bake it in a scene with a view layer, or apply them"
        ) from error
    data = evaluated.data
    count = _count(data) if data is not None else 0
    if count != ndstore.point_count(obj.data):
        raise _changes_count(obj, count)
    drawn = ndstore.read_positions(data)
    local = view_projection.drawn_positions(obj)
    if bake_cache.same(drawn, local) or _as_viewed(obj, data, drawn, local):
        return None, local
    return data, drawn


def _as_viewed(obj, data, drawn, local):
    """Whether ``drawn`` (the evaluated ``data``'s positions) is what the View modifier draws of
    ``obj``: no other modifier moved a point. Lit in 3-space, an n-D object's View keeps what it
    drew as ``ndstore.REST``, and the drawn points are its own where they are that, bitwise, as the
    live group decides (``shading_reads.as_data``): a test relative to the largest coordinate
    would miss a deformer's move of a part near the origin when another part lies far away
    (seed 13113: a lift of 0.05 under a tolerance of 22.5). Else ``local``, Codim's float64
    projection, up to the View's float32 arithmetic."""
    if codim_modifiers.view_modifier(obj) is None or not np.isfinite(drawn).all():
        return False
    if obj.codim.space == "PROJECTED" and nd_objects.needs_view(obj):
        rest = ndstore.read_attribute(data, ndstore.REST, 3)
        return rest is not None and np.array_equal(rest, drawn)
    scale = max(float(np.abs(local).max(initial=0.0)), 1e-30)
    return float(np.abs(drawn - local).max(initial=0.0)) <= view_projection.VIEW_PRECISION * scale


def _roots(lit, curves):
    """Where the root normals of the drawn ``curves`` lit as ``lit`` come from: ``lit.roots``, but
    Codim fur attached to a surface it cannot be found on (neither the triangles it was grown in,
    ``ndstore.ROOT_WEIGHTS``, nor UVs, ``ndstore.SURFACE_UV``) keeps its stored ones, as the live
    group lights it (``shading_reads.roots``)."""
    attributes = curves.attributes
    lost = ndstore.SURFACE_UV not in attributes and ndstore.ROOT_WEIGHTS not in attributes
    return subject.ROOT_STORED if lit.roots == subject.ROOT_SURFACE and lit.fur and lost else lit.roots


def _from_positions(obj, lit, depsgraph, drawn=None, local=None):
    """:class:`Geometry` from the 3-D positions Blender draws: ``obj.data``'s, or ``drawn`` (the
    evaluated data) with its positions ``local``; ``local`` may also be the data's positions
    already read. ``lit`` its :class:`subject.Subject`: in world space for 'PROJECTED', in object
    space for 'AMBIENT'; fibres with their roots as :func:`_roots` says. Reused from the cache
    when every input is the same as last time."""
    space = lit.space
    data = obj.data
    source = data if drawn is None else drawn
    if local is None:
        local = view_projection.drawn_positions(obj)
    projected = space == "PROJECTED"
    mesh = obj.type == "MESH"
    roots = subject.ROOT_NONE if mesh else _roots(lit, source)
    inputs = [local]
    if projected:
        linear, offset = _matrix(obj, depsgraph)
        inputs += [linear, offset]
    else:
        linear = offset = None
    if mesh:
        normals = _vertex_normals(source) if drawn is not None else _drawn_normals(obj, depsgraph)
        inputs.append(normals)
        if not projected:  # nothing to compute: the data as it is
            _finite(obj, local)
            return Geometry(local, normals[:, None, :], True, 2, 3, outward=normals)
    else:
        offsets = _curve_offsets(source)
        cyclic = blender_objects.curve_cyclic(source, local)
        inputs += [offsets, cyclic]
        if roots == subject.ROOT_STORED:
            inputs += list(_read_fur(obj))
        elif roots == subject.ROOT_SURFACE:
            inputs += list(_surface_inputs(obj, source, depsgraph))
    key = (obj.name_full, obj.type, space, drawn is not None)
    geometry = bake_cache.cached(key, inputs)
    if geometry is not None:
        return geometry

    _finite(obj, local)
    points = local if linear is None else transforms.apply(local, linear, offset)
    if mesh:
        normal = transforms.unit_rows(transforms.apply(normals, np.linalg.inv(linear).T))
        geometry = Geometry(points, normal[:, None, :], True, 2, 3, outward=normal)
    else:
        counts = np.diff(offsets).astype(np.int64)
        # of the object-space strands, then mapped (as live lights them, kept or drawn): under a
        # map that is no similarity the chord lengths' ratios, which weigh the differences, change
        tangent, _ = frames.polyline_tangents(local, counts, cyclic)
        if linear is not None:
            tangent = transforms.unit_rows(transforms.apply(tangent.reshape(-1, 3), linear)).reshape(tangent.shape)
        fur = None
        off_surface = 0
        if roots == subject.ROOT_STORED:
            normal, depth = inputs[-2:]
            _finite(obj, normal, "root normals")
            if depth is not None:
                _finite(obj, depth, "coat depths")
            fur = transforms.fur_to_world(normal.copy(), depth, linear)  # normalised in a copy: the input is kept
        elif roots == subject.ROOT_SURFACE:
            fur, off_surface = _sampled_roots(obj, points, counts, linear, *inputs[-4:])
        geometry = Geometry(points, tangent, False, 1, 3, fur=fur, off_surface=off_surface)
    bake_cache.keep(key, inputs, geometry)
    return geometry


def _surface_inputs(obj, curves, depsgraph):
    """What roots sampled on ``obj``'s attached surface come from, as the live group reads them:
    each strand's ``surface_uv_coordinate`` (S, 2) on ``curves`` (the drawn curves), and the
    surface as drawn (evaluated): its vertex normals at each triangle's corners (T, 3, 3) and
    UVs of the curves' ``surface_uv_map`` (T, 3, 2), object space, and its 3 x 3 linear map."""
    surface = obj.data.surface
    drawn = surface
    if depsgraph is not None:
        try:
            drawn = surface.evaluated_get(depsgraph)
        except (RuntimeError, ReferenceError):
            drawn = surface
    mesh = drawn.data
    mesh.calc_loop_triangles()
    count = len(mesh.loop_triangles)
    corners = np.empty(count * 3, dtype=np.int32)
    mesh.loop_triangles.foreach_get("loops", corners)
    vertices = np.empty(count * 3, dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", vertices)
    tri_normals = _vertex_normals(mesh)[vertices].reshape(-1, 3, 3)
    layer = mesh.uv_layers.get(obj.data.surface_uv_map or "UVMap")
    if layer is None:  # no such UV map: no root lies on it (Sample UV Surface finds none either)
        tri_uv = np.zeros((count, 3, 2), dtype=np.float32)
    else:
        uv = np.empty(len(mesh.loops) * 2, dtype=np.float32)
        layer.data.foreach_get("uv", uv)
        tri_uv = uv.reshape(-1, 2)[corners].reshape(-1, 3, 2)
    indexed = _root_triangles(curves, len(mesh.vertices))
    if indexed is not None:  # Codim fur on the surface it was grown on: by index, as live reads it
        vertices, weights = indexed
        linear = np.array(drawn.matrix_world, dtype=np.float64)[:3, :3]
        return weights, _vertex_normals(mesh)[vertices], None, linear
    attribute = curves.attributes.get(ndstore.SURFACE_UV)
    root_uv = np.full((len(curves.curves), 2), np.nan, dtype=np.float32)
    if attribute is not None and attribute.domain == "CURVE" and attribute.data_type == "FLOAT2":
        attribute.data.foreach_get("vector", root_uv.reshape(-1))
    linear = np.array(drawn.matrix_world, dtype=np.float64)[:3, :3]
    return root_uv, tri_normals, tri_uv, linear


def _root_triangles(curves, surface_points):
    """(vertices (S, 3), weights (S, 3)) of the roots of Codim fur (``ndstore.ROOT_VERTEX``) while
    ``curves`` are the strands grown on a surface that still has ``surface_points`` vertices, else
    None (the live group's test, ``shading_reads._indexed_normal``)."""

    def ints(name):
        attribute = curves.attributes.get(name)
        if attribute is None or attribute.data_type != "INT" or attribute.domain != "CURVE":
            return None
        values = np.empty(len(attribute.data), dtype=np.int32)
        attribute.data.foreach_get("value", values)
        return values

    count = len(curves.curves)
    grown = [ints(name) for name in (ndstore.SURFACE_POINTS, ndstore.STRANDS)]
    if not count or any(g is None or int(g[0]) != n for g, n in zip(grown, (surface_points, count))):
        return None
    vertices = [ints(ndstore.ROOT_VERTEX.format(j)) for j in range(3)]
    weights = ndstore.read_attribute(curves, ndstore.ROOT_WEIGHTS, 3)
    if weights is None or any(v is None for v in vertices):
        return None
    return np.clip(np.stack(vertices, axis=1), 0, max(surface_points - 1, 0)), weights


def _sampled_roots(obj, points, counts, linear, root_uv, tri_normals, tri_uv, surface_linear):
    """(root normals (N, 3), coat depths (N,)) float32 of hair sampled on its surface, in the space
    of ``points`` (world when ``linear``, the curves' own map, is given, else the curves' object
    space), and how many strands have no root on the surface's UV map."""
    to_space = np.linalg.inv(surface_linear).T  # the surface's normals to world space
    if linear is None:  # and on to the curves' object space (normals map by the transpose back)
        to_space = np.array(obj.matrix_world, dtype=np.float64)[:3, :3].T @ to_space
    normals = transforms.apply(tri_normals.reshape(-1, 3), to_space).reshape(-1, 3, 3)
    if tri_uv is None:  # by the roots' triangles: root_uv holds their weights, tri_normals their corners
        normal, depth, missing = engine_fur.indexed_roots(points, counts, normals, root_uv)
        return (normal.astype(np.float32), depth.astype(np.float32)), int(np.count_nonzero(missing))
    known = np.isfinite(root_uv).all(axis=1)
    uv = np.where(known[:, None], root_uv, np.float32(-1e30))  # no coordinate: on no triangle
    normal, depth, missing = engine_fur.sampled_roots(points, counts, normals, tri_uv, uv)
    return (normal.astype(np.float32), depth.astype(np.float32)), int(np.count_nonzero(missing))


def geometry(obj, lit, depsgraph, drawn=None, local=None):
    """The :class:`Geometry` of ``obj`` lit as ``lit`` (its :class:`subject.Subject`).
    ``drawn``, ``local``: what :func:`drawn` found (the evaluated data and its positions when
    deformed)."""
    if lit.wire:
        return _from_edges(obj, lit.space, depsgraph, drawn, local)
    if lit.frames != subject.ANALYTIC:
        return _from_positions(obj, lit, depsgraph, drawn, local)
    if lit.space == "AMBIENT":
        points, frame, _, _ = lighting_frames.nd_frames(obj)
        _finite(obj, points)
        R = nd_objects.view_rotation(obj)
        points = transforms.apply(points, R)
        frame = transforms.apply(frame, R)
        basis, is_normal = frames.smaller_space(frame)
        return Geometry(points, basis, is_normal, frame.shape[1], lit.n)
    linear, offset = _matrix(obj, depsgraph)
    positions, tangents = view_projection.projected_frames(obj)
    _finite(obj, positions)
    positions = positions.astype(np.float32)
    points = transforms.apply(positions, linear, offset)
    tangents = transforms.apply(tangents.astype(np.float32), linear)
    if tangents.shape[1] == 2:  # a surface: outward as the winding says, and its drawn normal at folds
        winding = transforms.unit_rows(_drawn_normals(obj, depsgraph, linear))
        normal, _ = frames.outward_normals(tangents, winding)
        return Geometry(points, normal[:, None, :], True, 2, 3, outward=normal)
    frame, _ = frames.tangent_frame(tangents)
    basis, is_normal = frames.smaller_space(frame)
    return Geometry(points, basis, is_normal, frame.shape[1], 3)


def _from_edges(obj, space, depsgraph, drawn=None, local=None):
    """:class:`Geometry` of a mesh of loose edges (no faces): curves, k = 1 in 3-space, with the
    tangent lines of its edges (``frames.edge_tangents``), not Blender's meaningless loose-vertex
    normals; in world space for 'PROJECTED', in object space for 'AMBIENT'."""
    source = obj.data if drawn is None else drawn
    if local is None:
        local = view_projection.drawn_positions(obj)
    _finite(obj, local)
    points = local
    if space == "PROJECTED":
        linear, offset = _matrix(obj, depsgraph)
        points = transforms.apply(local, linear, offset)
    tangent, _ = frames.edge_tangents(points, checks.edges(source))
    return Geometry(points, tangent.astype(np.float32), False, 1, 3)


def outward(obj, basis, space, depsgraph):
    """Outward unit normals (N, 3) of a surface in 3-space, for its self-shadowing: the normal rows
    of ``basis`` turned to agree with Blender's vertex normals, which follow the face winding
    (outward on Codim's closed surfaces and on ordinary closed meshes)."""
    reference = _drawn_normals(obj, depsgraph, _matrix(obj, depsgraph)[0] if space == "PROJECTED" else None)
    normal = basis[:, 0, :]
    inward = np.einsum("ij,ij->i", normal, reference) < 0
    return np.where(inward[:, None], -normal, normal)


def nd_light(obj, scene, n):
    direction = np.asarray(scene.codim.light_direction[:n], dtype=np.float64)
    if not np.linalg.norm(direction) > 0:
        raise BakeError(
            f"'{obj.name}' is lit in {n}-space but the n-D Light Direction has no components "
            f"in its first {n} axes: set Scene > Codim > n-D Light Direction"
        )
    intensity = float(scene.codim.light_intensity)
    return shading.Light(color=(intensity,) * 3, direction=tuple(direction))


def nd_view(obj, n):
    """The n-D eye (or view direction) of ``obj`` lit in n-space. Raises ValueError, as the
    projection does, when points lie at or behind an eye: what is drawn of them is no view."""
    _, mode, distance = nd_objects.view_settings(obj)
    if mode != "ORTHOGRAPHIC" and n > 3 and nd_objects.needs_view(obj):
        view_projection.project_object(obj, with_tangents=False)
    if mode == "ORTHOGRAPHIC":
        axis = np.zeros(n)
        axis[-1] = 1.0
        return {"view": tuple(axis)}
    return {"eye": tuple(projection.eye_position(n, distance))}
