# SPDX-License-Identifier: GPL-3.0-or-later
"""Where Codim keeps its data on Blender objects, and moving it between Blender and numpy.

An object made by Codim keeps its n-D coordinates and analytic derivatives as generic float
attributes on the POINT domain of its mesh or hair curves (``codim_p0 .. codim_p{n-1}`` and
``codim_d{j}_{i}``, component i of the derivative along parameter j), so the object can be
re-projected and re-lit at any time, and so Blender interpolates them when the user edits the mesh.
The number of points and faces they were written for is kept with them: when the user's edits
change it, the derivatives are no longer exact and callers fall back to discrete frames from the
(interpolated) n-D coordinates. Fur keeps, per point, the outward surface normal at its strand's
root and the depth of the coat above the point; fur grown in n-space also keeps, per strand, its
surface's n-D tangent plane at the root, so that root normal can follow the projection. Everything
moves with ``foreach_get`` / ``foreach_set`` on float32 arrays, never per element.

This module owns every name Codim stores on Blender data (attributes and ID properties); the
other modules import the names from here (docs/ARCHITECTURE.md, "Saved keys").
"""

import numpy as np

SHADING = "codim_shading"
"""The baked colour: FLOAT_COLOR on the POINT domain."""
LIVE_MODIFIER = "Codim Shading"
"""The Geometry Nodes modifier of live shading (``live_switch``), which stores SHADING on the
evaluated geometry and never moves a point."""
VIEW_MODIFIER = "Codim View"
"""The Geometry Nodes modifier of the n-D view (``view_nodes``), first in an n-D object's stack:
it draws the stored n-D data through the view its inputs hold."""
BEHIND = "codim_behind"
"""Evaluated n-D objects: the point lies at or behind an n-D eye (BOOLEAN, POINT; drawn at the origin)."""
FOLDED = "codim_folded"
"""Evaluated n-D surfaces: the projection folds the surface at the point, its pushed-forward
tangents (nearly) dependent (BOOLEAN, POINT; ``frames.FOLD``)."""
LIGHT = "codim_light"
"""Scene custom property: the direction toward the n-D light (8 floats), ``Scene.codim.light_direction``."""
LIGHT_STRENGTH = "codim_light_strength"
"""Scene custom property: the n-D light's intensity, ``Scene.codim.light_intensity``."""
SETTING = "codim_{}"
"""Object custom property: the material setting ``Object.codim.<name>`` (``codim_color``,
``codim_k_diffuse``, ...; ``settings.INPUTS``), which drives the live modifiers' inputs."""
ROOT_NORMAL = "codim_root_normal"
"""Fur: outward unit normal of the surface at the strand's root (FLOAT_VECTOR, POINT)."""
COAT_DEPTH = "codim_depth"
"""Fur: thickness h = H - y of the coat above the point, along the root normal (FLOAT, POINT)."""

TANGENT = "codim_tangent_{}"
"""Live objects drawn as their data: unit tangent j at the point, object space (FLOAT_VECTOR,
POINT), which the Geometry Nodes shading reads: Codim objects' pushed-forward analytic tangents
(stored by the Codim View modifier on what it draws, for n > 3), and hair's polyline tangent
(j = 0), rewritten when its points change (``live_inputs.keep_strand_tangents``)."""
REST = "codim_rest"
"""Live objects: the position each point had when its kept tangents (``TANGENT``) were computed,
object space (FLOAT_VECTOR, POINT): written with them (``live_inputs``; the Codim View modifier
stores it on what it draws), compared by the live group with the points it receives (kept frames
and stored root normals only where they are equal: the tree, not Python, decides)."""
ROOT_VERTEX = "codim_root_v{}"
"""Fur grown by Codim: the surface's vertex j (0-2) of the triangle its root lies in (INT, CURVE),
with ``ROOT_WEIGHTS``: the root normal of deformed fur read off the surface's evaluated mesh by
index (no UV lookup per evaluation), while that mesh has ``SURFACE_POINTS`` vertices."""
ROOT_WEIGHTS = "codim_root_weights"
"""Fur grown by Codim: the root's barycentric weights in that triangle (FLOAT_VECTOR, CURVE)."""
SURFACE_UV = "surface_uv_coordinate"
"""Blender's hair attached to a surface: each root's UV on the surface's UV map (FLOAT2, CURVE),
which Blender's hair tools, Deform Curves on Surface and Codim's sampled root normals read."""
SURFACE_POINTS = "codim_surface_points"
"""Fur grown by Codim: the number of vertices of the surface it was grown on (INT, CURVE)."""
STRANDS = "codim_strands"
"""Fur grown by Codim: the number of strands grown (INT, CURVE): strands that modifiers make
(Interpolate Hair Curves' children) carry the attributes above mixed, and are found by the UV."""
DRAWN_FRAMES = "codim_drawn_frames"
"""What the live group chose (BOOLEAN, POINT, on the evaluated geometry only): True where a point
is lit with the frames (and, fur, the root normals) of what is drawn, False where with the kept
ones (``TANGENT``, ``ROOT_NORMAL``)."""
LIVE_SCENE = "codim_live_scene"
"""Custom property of the live shading node group: the name of the scene whose lamps it holds."""
LIVE_SIGNATURE = "codim_live_signature"
"""Custom property of the live shading node group: the lamps and camera it was built for."""
NODE_GROUP = "codim_group"
"""Custom property of every node group Codim builds: the name of what it was built from
("Codim Shading", "Codim Sum", an ``equations.Group``), whatever the group is called now."""
NODE_HASH = "codim_hash"
"""Custom property of a shared node group ("Codim Split", "Codim Lamp Term"): the hash of its
text dump (``text.content_hash``), its version."""

SAMPLING = "codim_sampling"
"""Object ID property: which preset family sampled the object ('torus3', 'clifford', 'sphere',
'bumpy_torus', 'torus_curve', 'meridian_fibres'), written by the Add operators; ``quality`` checks
it at bake time."""
RESOLUTION = "codim_resolution"
"""Object ID property: (nu, nv) of a surface, (points, turns) of a wound curve, (points per fibre,)."""
VIEW_KEY = "codim_view"
"""ID property on the object data: the view settings the positions were last projected with (``view_projection``)."""
VIEW_ERROR = "codim_view_error"
"""ID property on the object data: why the last re-projection failed, while it stands (``view_attach.reproject``)."""
JOINED = "codim_joined"
"""ID property on the object data: [points, faces, points placed] when ``joins.embed_joined`` last looked for
points that came without n-D coordinates (its note, not ``lighting_frames.EDITED_NOTE``, then tells the user)."""
MATERIAL_TAG = "codim_display"
"""Custom property marking Codim's display material (``materials``)."""

ROOT_FRAME = "codim_root_d{}_{}"
"""n-D fur: component i of the surface's tangent j at the strand's root (FLOAT, CURVE domain), which
the View modifier's fur group reads."""
_ROOT_FRAME = ROOT_FRAME
POSITION = "codim_p{}"
"""Component i of the stored n-D point (FLOAT, POINT), which the View modifier reads."""
DERIVATIVE = "codim_d{}_{}"
"""Component i of the stored analytic derivative along parameter j (FLOAT, POINT)."""
_POSITION, _DERIVATIVE = POSITION, DERIVATIVE
_STAMP = "codim_counts"


def point_count(data):
    """Number of points (mesh vertices or curve points), also of a mesh in Edit Mode (whose
    attributes are then its edit mesh's, without "position")."""
    return len(data.vertices) if hasattr(data, "vertices") else len(data.points)


def _counts(data):
    faces = len(data.polygons) if hasattr(data, "polygons") else len(data.curves)
    return [point_count(data), faces]


def read_attribute(data, name, width=1, dtype=np.float32):
    """Attribute ``name`` as an (N,) or (N, width) array, or None when the data has none."""
    attribute = data.attributes.get(name)
    if attribute is None:
        return None
    key = {1: "value", 3: "vector", 4: "color"}[width]
    values = np.empty(len(attribute.data) * width, dtype=np.float32)
    attribute.data.foreach_get(key, values)
    values = values.astype(dtype, copy=False)
    return values if width == 1 else values.reshape(-1, width)


def write_attribute(data, name, values, kind="FLOAT", domain="POINT"):
    """Write ``values`` ((N,) or (N, width)) into attribute ``name``, creating or replacing it so its
    type and domain are as asked."""
    attribute = data.attributes.get(name)
    if attribute is not None and (attribute.data_type != kind or attribute.domain != domain):
        data.attributes.remove(attribute)
        attribute = None
    if attribute is None:
        attribute = data.attributes.new(name, kind, domain)
    key = {"FLOAT": "value", "INT": "value", "FLOAT_VECTOR": "vector", "FLOAT_COLOR": "color"}[kind]
    dtype = np.int32 if kind == "INT" else np.float32
    attribute.data.foreach_set(key, np.ascontiguousarray(values, dtype=dtype).ravel())
    return attribute


def read_positions(data):
    """The 3D positions Blender draws, (N, 3) float32."""
    return read_attribute(data, "position", 3)


def write_positions(data, positions):
    """Set the 3D positions Blender draws from an (N, 3) array. Meshes take them through their
    vertices, which also marks the vertex normals for recomputing (written through the "position"
    attribute, the mesh keeps the normals of its old positions until it is reloaded)."""
    values = np.ascontiguousarray(positions, dtype=np.float32).ravel()
    if hasattr(data, "vertices"):
        data.vertices.foreach_set("co", values)
    else:
        data.attributes["position"].data.foreach_set("vector", values)
    data.update_tag()


def write_nd(data, points, derivatives=None):
    """Store n-D coordinates (N, n) and, optionally, derivatives (N, k, n) on ``data`` and stamp
    them with the current point and face counts."""
    points = np.asarray(points)
    for i in range(points.shape[1]):
        write_attribute(data, _POSITION.format(i), points[:, i])
    if derivatives is not None:
        derivatives = np.asarray(derivatives)
        for j in range(derivatives.shape[1]):
            for i in range(derivatives.shape[2]):
                write_attribute(data, _DERIVATIVE.format(j, i), derivatives[:, j, i])
    data[_STAMP] = _counts(data)


def read_nd(data, n, k=None, dtype=np.float64):
    """The stored n-D coordinates (N, n) and derivatives (N, k, n), or None for either that is
    missing. Derivatives are None, too, when the mesh or curves were edited since they were
    written (point or face count changed): they would no longer be exact."""
    columns = [read_attribute(data, _POSITION.format(i), dtype=dtype) for i in range(n)]
    if any(c is None for c in columns):
        return None, None
    points = np.stack(columns, axis=1)
    derivatives = None
    if k and list(data.get(_STAMP, [])) == _counts(data):
        parts = [[read_attribute(data, _DERIVATIVE.format(j, i), dtype=dtype) for i in range(n)] for j in range(k)]
        if all(c is not None for row in parts for c in row):
            derivatives = np.stack([np.stack(row, axis=1) for row in parts], axis=1)
    return points, derivatives


def has_nd(data, n):
    """Whether ``data`` holds all n stored n-D coordinates."""
    return all(_POSITION.format(i) in data.attributes for i in range(n))


def edited(data):
    """Whether the user changed the point or face count since Codim wrote the n-D data."""
    return _STAMP in data and list(data[_STAMP]) != _counts(data)


def mark_edited(data):
    """Record that points of ``data`` moved since its derivatives were written (they no longer
    apply there): it counts as :func:`edited` from now on."""
    data[_STAMP] = [-1, -1]


def write_root_frame(curves, frame):
    """Store n-D fur's root tangent planes, (S, 2, n): one per strand (CURVE domain)."""
    frame = np.asarray(frame)
    for j in range(frame.shape[1]):
        for i in range(frame.shape[2]):
            write_attribute(curves, _ROOT_FRAME.format(j, i), frame[:, j, i], domain="CURVE")


def read_root_frame(curves, n, dtype=np.float64):
    """The stored root tangent planes (S, 2, n) of n-D fur, or None when there are none."""
    parts = [[read_attribute(curves, _ROOT_FRAME.format(j, i), dtype=dtype) for i in range(n)] for j in range(2)]
    if any(c is None for row in parts for c in row):
        return None
    return np.stack([np.stack(row, axis=1) for row in parts], axis=1)


def counts(data):
    """[points, faces or strands] of ``data`` now (what :func:`write_nd` stamps)."""
    return _counts(data)


def stored_dimension(data, most=16):
    """n of the n-D coordinates stored on ``data`` (``codim_p0`` ...), 0 when there are none."""
    n = 0
    while n <= most and _POSITION.format(n) in data.attributes:
        n += 1
    return n


def write_nd_points(data, points):
    """Rewrite the stored n-D coordinates (N, n) alone, keeping the stamp: derivatives written for
    other counts stay unused (see :func:`read_nd`)."""
    points = np.asarray(points)
    for i in range(points.shape[1]):
        write_attribute(data, _POSITION.format(i), points[:, i])


def saved(group, name, default):
    """The value a stored registered property ``name`` of ``group`` (a property group) holds in
    the file, or ``default``: how a property that now reads elsewhere finds an older file's value."""
    system = group.bl_system_properties_get() if hasattr(group, "bl_system_properties_get") else group
    value = system.get(name) if system is not None else None
    if value is None:
        return default
    return value.to_list() if hasattr(value, "to_list") else value


def save(group, name, value):
    """Keep ``value`` where :func:`saved` finds it."""
    system = group.bl_system_properties_get(do_create=True) if hasattr(group, "bl_system_properties_get") else group
    system[name] = value
