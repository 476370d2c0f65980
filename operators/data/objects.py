# SPDX-License-Identifier: GPL-3.0-or-later
"""Plain functions that turn engine samples into Blender objects: a mesh for a surface (polygons,
'UVMap' UVs, the n-D coordinates and derivatives kept with :func:`ndstore.write_nd`) and a hair
``Curves`` object for curves and fibres (with a per-point 'radius' so Cycles draws thin strands;
closed curves repeat their first point at the end so the strand draws closed). Everything moves
with numpy and ``foreach_set``; no per-element Python loops. These helpers register no classes:
the Add operators, the fur operator and scripts import and call them. What an object is to Codim
(:func:`is_codim`, the (k, n) it is lit with) is answered here too.
"""

import bpy
import numpy as np

from ...codim_addon import model
from . import ndstore


def is_codim(obj):
    """Whether ``obj`` is a Codim object: a mesh or hair curves object whose ``Object.codim.kind``
    is set (made by an Add operator or the fur operator). An ordinary object that was only baked is
    not one."""
    return obj is not None and obj.type in {"MESH", "CURVES"} and obj.codim.kind != "NONE"


def dimensions(obj):
    """(k, n) the object is lit with: its Codim settings, or a surface / fibre in 3-space for an
    ordinary mesh / curves object."""
    if obj.codim.kind == "NONE":
        return (2 if obj.type == "MESH" else 1), 3
    return obj.codim.manifold_dimension, obj.codim.ambient_dimension


def compensation_text(obj):
    """The label telling what exponent of sin(alpha) the object's compensation uses."""
    settings = obj.codim
    if settings.compensation == "NONE":
        return "Plain diffuse: p = 1"
    if settings.compensation == "CUSTOM":
        return f"Custom: p = {settings.exponent:.4g}"
    k, n = dimensions(obj)
    try:
        return f"p({k}, {n}) = {model.compensation_exponent(k, n):.4g}"
    except ValueError:
        return f"k = {k} must be smaller than n = {n}"


def _link(obj, collection):
    if collection is None:
        collection = bpy.context.collection
    collection.objects.link(obj)
    return obj


def _set_kind(obj, kind, n, k):
    settings = obj.codim
    settings.kind = kind
    settings.ambient_dimension = int(n)
    settings.manifold_dimension = int(k)


def new_mesh_object(name, sampled, positions3d, collection=None):
    """A mesh object for the surface ``sampled`` (a ``codim_addon.geometry.Sampled`` with k = 2,
    ``loops``, ``loop_totals`` and optionally per-corner ``uv``), drawn at ``positions3d`` (N, 3),
    linked to ``collection`` (default: the context collection). Its n-D points and derivatives are
    stored with ``ndstore.write_nd``; ``Object.codim`` gets kind 'SURFACE', n and k."""
    positions3d = np.ascontiguousarray(positions3d, dtype=np.float32).reshape(-1, 3)
    loops = np.ascontiguousarray(sampled.loops, dtype=np.int32)
    totals = np.ascontiguousarray(sampled.loop_totals, dtype=np.int32)
    starts = np.zeros(len(totals), dtype=np.int32)
    np.cumsum(totals[:-1], out=starts[1:])

    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(positions3d))
    mesh.vertices.foreach_set("co", positions3d.ravel())
    mesh.loops.add(len(loops))
    mesh.loops.foreach_set("vertex_index", loops)
    mesh.polygons.add(len(totals))
    mesh.polygons.foreach_set("loop_start", starts)
    mesh.update(calc_edges=True)
    if sampled.uv is not None:
        layer = mesh.uv_layers.new(name="UVMap")
        layer.data.foreach_set("uv", np.ascontiguousarray(sampled.uv, dtype=np.float32).ravel())
    mesh.validate(clean_customdata=False)
    ndstore.write_nd(mesh, sampled.points, sampled.derivatives)
    mesh.update()

    obj = bpy.data.objects.new(name, mesh)
    _set_kind(obj, "SURFACE", sampled.n, sampled.k)
    return _link(obj, collection)


def close_strands(values, counts, cyclic):
    """Repeat each closed strand's first row at its end. ``values`` (P, ...) are the strands
    concatenated, ``counts`` (S,) points per strand, ``cyclic`` a bool or (S,) bools. Returns
    (values (P + closed strands, ...), counts). Used so a closed curve draws as a closed strand."""
    counts = np.asarray(counts, dtype=np.int64)
    closed = np.broadcast_to(np.asarray(cyclic, dtype=bool), counts.shape)
    if not closed.any():
        return np.asarray(values), counts
    starts = np.cumsum(counts) - counts
    ends = starts + counts
    values = np.asarray(values)
    out = np.insert(values, ends[closed], values[starts[closed]], axis=0)
    return out, counts + closed


def new_curves_object(
    name, points3d, counts, radius, collection=None, nd_points=None, nd_derivatives=None, *, cyclic=False, kind="CURVE"
):
    """A hair ``Curves`` object with strands of ``counts`` (S,) points each, drawn at ``points3d``
    (P, 3) (the strands concatenated), with a per-point 'radius' attribute (a number or (P,)
    array), linked to ``collection`` (default: the context collection).

    ``nd_points`` (P, n) and ``nd_derivatives`` (P, k, n), when given, are kept with
    ``ndstore.write_nd`` so the curves can be re-projected and lit in n-space; n is taken from
    them (3 otherwise). ``cyclic`` (bool or (S,) bools): those strands are closed; their first
    point (and n-D data) is repeated at the end, so Cycles draws them closed and Codim lights them
    closed (:func:`curve_cyclic`). ``Object.codim`` gets ``kind`` ('CURVE', or
    'FUR' for fibres), n and k = 1. Returns the object."""
    counts = np.asarray(counts, dtype=np.int64).ravel()
    points3d = np.asarray(points3d, dtype=np.float32).reshape(-1, 3)
    if int(counts.sum()) != len(points3d):
        raise ValueError(f"counts add up to {int(counts.sum())}, not {len(points3d)} points")
    radius = np.broadcast_to(np.asarray(radius, dtype=np.float32), (len(points3d),))
    closed = np.broadcast_to(np.asarray(cyclic, dtype=bool), counts.shape).copy()
    positions, new_counts = close_strands(points3d, counts, closed)
    radius, _ = close_strands(radius, counts, closed)

    curves = bpy.data.hair_curves.new(name)
    curves.add_curves(new_counts.tolist())
    curves.position_data.foreach_set("vector", np.ascontiguousarray(positions, dtype=np.float32).ravel())
    ndstore.write_attribute(curves, "radius", radius)

    n = 3
    if nd_points is not None:
        nd_points = np.asarray(nd_points, dtype=np.float64)
        n = nd_points.shape[1]
        nd_points, _ = close_strands(nd_points, counts, closed)
        if nd_derivatives is not None:
            nd_derivatives, _ = close_strands(np.asarray(nd_derivatives, dtype=np.float64), counts, closed)
        ndstore.write_nd(curves, nd_points, nd_derivatives)
    curves.update_tag()

    obj = bpy.data.objects.new(name, curves)
    _set_kind(obj, kind, n, 1)
    return _link(obj, collection)


def curve_counts(curves):
    """Points per strand (S,) int64 of a hair ``Curves`` datablock."""
    offsets = np.empty(len(curves.curves) + 1, dtype=np.int32)
    curves.curve_offset_data.foreach_get("value", offsets)
    return np.diff(offsets).astype(np.int64)


def curve_cyclic(curves, positions=None):
    """Per-strand closed flags (S,) bool of hair ``curves`` (its data or its evaluated curves), as
    the live group reads them (``shading_reads._strand_tangent``): Blender's own ``cyclic`` (Edit
    Mode's Toggle Cyclic, Set Spline Cyclic), or a strand of more than two points that ends on its
    first point (:func:`new_curves_object` closes strands so; a strand whose first point was moved
    since is open). ``positions`` (P, 3): the points of ``curves`` when the caller has read them."""
    count = len(curves.curves)
    offsets = np.empty(count + 1, dtype=np.int32)
    curves.curve_offset_data.foreach_get("value", offsets)
    if positions is None:
        positions = ndstore.read_positions(curves)
    first, last = offsets[:-1], offsets[1:] - 1
    flags = last - first > 1
    flags[flags] = (positions[first[flags]] == positions[last[flags]]).all(axis=1)
    attribute = curves.attributes.get("cyclic")
    if attribute is not None and attribute.domain == "CURVE" and attribute.data_type == "BOOLEAN":
        blender = np.zeros(count, dtype=bool)
        attribute.data.foreach_get("value", blender)
        flags = flags | blender
    return flags


def mesh_polygons(mesh):
    """(loop vertex indices (L,), corners per polygon (F,)) of a mesh, int64."""
    loops = np.empty(len(mesh.loops), dtype=np.int32)
    mesh.loops.foreach_get("vertex_index", loops)
    totals = np.empty(len(mesh.polygons), dtype=np.int32)
    mesh.polygons.foreach_get("loop_total", totals)
    return loops.astype(np.int64), totals.astype(np.int64)


def place(context, objects, location=None):
    """Put ``objects`` at ``location`` (default: the 3D cursor), select them alone and make the
    first one active."""
    if location is None:
        location = context.scene.cursor.location
    view_layer = context.view_layer
    for obj in view_layer.objects:
        if obj.select_get():
            obj.select_set(False)
    for obj in objects:
        obj.location = location
        obj.select_set(True)
    if objects:
        view_layer.objects.active = objects[0]
