# SPDX-License-Identifier: GPL-3.0-or-later
"""Writing a fur object: the strands grown in numpy become a Blender hair ``Curves`` object attached
to its emitter the way Blender's own hair is (``surface``, ``surface_uv_map``, the CURVE attribute
``surface_uv_coordinate`` from the roots' barycentric UVs, parented to the emitter with an identity
local transform), with what the bake and the live group read per point: the unit outward root
normal in local space (``ndstore.ROOT_NORMAL``) and the coat's depth above each point
(``ndstore.COAT_DEPTH``: h = H - y along the root normal, 0 at the tip), per strand the triangle its
root lies in (``ndstore.ROOT_VERTEX``, ``ROOT_WEIGHTS``), and ``Object.codim`` set to kind 'FUR' with
k = 1 and its surface. Fur on an n-D surface also keeps its n-D points and root tangent planes.
"""

import bpy
import numpy as np
from mathutils import Matrix

from ..data import ndstore
from ..view import view_attach, view_projection

UV_ATTRIBUTE = ndstore.SURFACE_UV


def attach(obj, surface, uv_name):
    """Attach a hair object to its emitter the way Blender's own hair is: surface, UV map, parent
    with identity local transform (so the hair moves with the surface)."""
    obj.data.surface = surface
    if uv_name is not None:
        obj.data.surface_uv_map = uv_name
    obj.parent = surface
    obj.matrix_parent_inverse = Matrix.Identity(4)
    obj.matrix_basis = Matrix.Identity(4)


def set_codim(obj, surface, n):
    """``obj``'s Codim settings as fur of ``surface`` lit in n-space (and one material slot)."""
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


def write_fur_attributes(curves, root_normals, depth):
    """The per-point root normals (P, 3) and coat depths (P,) the bake conditions and attenuates by."""
    ndstore.write_attribute(curves, ndstore.ROOT_NORMAL, root_normals, kind="FLOAT_VECTOR")
    ndstore.write_attribute(curves, ndstore.COAT_DEPTH, depth)


def write_root_uv(curves, root_uv):
    """The roots' UVs (S, 2) as :data:`UV_ATTRIBUTE`, which Blender's hair tools read."""
    attribute = curves.attributes.get(UV_ATTRIBUTE) or curves.attributes.new(UV_ATTRIBUTE, "FLOAT2", "CURVE")
    attribute.data.foreach_set("vector", root_uv.astype(np.float32).ravel())


def _write_root_triangles(curves, vertices, weights, surface_points):
    """Per strand, the surface's triangle its root lies in (vertex indices) and the barycentric
    weights there, and the surface's vertex count: the live group reads the root normals of deformed
    fur off the surface's evaluated mesh by index (``ndstore.ROOT_VERTEX``)."""
    for j in range(3):
        ndstore.write_attribute(curves, ndstore.ROOT_VERTEX.format(j), vertices[:, j].astype(np.int32), "INT", "CURVE")
    ndstore.write_attribute(curves, ndstore.ROOT_WEIGHTS, weights.astype(np.float32), "FLOAT_VECTOR", "CURVE")
    for name, value in ((ndstore.SURFACE_POINTS, surface_points), (ndstore.STRANDS, len(vertices))):
        ndstore.write_attribute(curves, name, np.full(len(vertices), value, dtype=np.int32), "INT", "CURVE")


def new_curves(name, grown, per, radius, root_vertices, bary, surface_points):
    """A new hair ``Curves`` data-block ``name`` holding ``grown`` (a ``fur_growth.Grown`` of
    strands of ``per`` points; each array is dropped from it once written, to keep the peak memory
    of a large coat down): its points, strand ``radius``, root normals and coat depths, root UVs,
    the roots' triangles (``root_vertices`` (S, 3), ``bary`` (S, 3), the surface's
    ``surface_points``) and n-D points."""
    count = len(bary)
    curves = bpy.data.hair_curves.new(name)
    curves.add_curves([per] * count)
    curves.position_data.foreach_set("vector", grown.points.ravel())
    grown.points = None
    ndstore.write_attribute(curves, "radius", np.full(count * per, float(radius), dtype=np.float32))
    write_fur_attributes(curves, grown.point_normals, grown.depth)
    grown.point_normals = grown.depth = None
    if grown.root_uv is not None:
        attribute = curves.attributes.new(UV_ATTRIBUTE, "FLOAT2", "CURVE")
        attribute.data.foreach_set("vector", grown.root_uv.ravel())
    _write_root_triangles(curves, root_vertices, bary, surface_points)
    if grown.nd_points is not None:
        ndstore.write_nd(curves, grown.nd_points)
    return curves


def project_root_normals(obj, root_frame):
    """Fur grown in n-space: keep each strand's n-D tangent plane at its root (``root_frame``
    (S, 2, n)) and write ROOT_NORMAL as the normal of the *projected* surface at the root, oriented
    toward the projected strand (``view_projection.fur_root_normals``; every re-projection pushes it forward
    again, so the normal follows the view)."""
    curves = obj.data
    ndstore.write_root_frame(curves, root_frame)
    normals = view_projection.fur_root_normals(obj, ndstore.read_positions(curves))
    ndstore.write_attribute(curves, ndstore.ROOT_NORMAL, normals, kind="FLOAT_VECTOR")
    view_attach.mark_projected(obj)
