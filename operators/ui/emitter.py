# SPDX-License-Identifier: GPL-3.0-or-later
"""The mesh fur grows from, read into numpy arrays: its vertices, loop triangles and vertex normals,
its active UV map, a vertex group's weights, a per-vertex vector attribute, its world-space area and
whether it is one of Codim's n-D surfaces. Everything is ``foreach_get`` except the vertex group,
which Blender keeps outside the attribute system (documented where it is read).
"""

from dataclasses import dataclass

import numpy as np

from ...codim_addon import fur as engine
from ..data import ndstore


def check_surface(surface_obj):
    """Raise ValueError unless ``surface_obj`` is a mesh with faces."""
    if surface_obj is None or surface_obj.type != "MESH":
        raise ValueError("fur needs a mesh object to grow from (select a mesh and make it active)")
    if len(surface_obj.data.polygons) == 0:
        raise ValueError(f"'{surface_obj.name}' has no faces: fur grows from faces")


def mesh_arrays(obj):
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


@dataclass
class Emitter:
    """A mesh read for fur: vertices ``co`` (V, 3), triangles ``tris`` (T, 3), their loops
    ``loop_tris`` (T, 3), vertex ``normals`` (V, 3), the active UV map's name and per-loop ``uv``
    (L, 2) (both None without one)."""

    co: np.ndarray
    tris: np.ndarray
    loop_tris: np.ndarray
    normals: np.ndarray
    uv_name: str
    uv: np.ndarray


def read(obj):
    """``obj`` (a mesh with faces, :func:`check_surface`) as an :class:`Emitter`; ValueError when it
    has no triangles."""
    co, tris, loop_tris, normals = mesh_arrays(obj)
    if len(tris) == 0:
        raise ValueError(f"'{obj.name}' has no faces: fur grows from faces")
    return Emitter(co, tris, loop_tris, normals, *uv_arrays(obj.data))


def uv_arrays(mesh):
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


def vertex_vectors(mesh, name):
    """A per-vertex (POINT) FLOAT_VECTOR attribute (V, 3) float64."""
    attribute = mesh.attributes.get(name)
    if attribute is None or attribute.domain != "POINT" or attribute.data_type != "FLOAT_VECTOR":
        raise ValueError(f"the mesh has no per-vertex vector attribute named '{name}' (need FLOAT_VECTOR on POINT)")
    return ndstore.read_attribute(mesh, name, 3, dtype=np.float64)


def world_area(obj, co, tris, weights):
    """The area of ``obj``'s triangles in the scene (its world transform applied), each weighted by
    the mean of ``weights`` (a vertex group's, or None) over its corners."""
    m = np.array(obj.matrix_world, dtype=np.float64)
    world = co @ m[:3, :3].T + m[:3, 3]
    area = engine.triangle_areas(world, tris)
    if weights is not None:
        area = area * weights[tris].mean(axis=1)
    return float(area.sum())


def nd_dimension(obj):
    """The dimension n when ``obj`` is a Codim n-D surface (n > 3) with stored n-D points, else 3."""
    settings = obj.codim
    n = settings.ambient_dimension
    if settings.kind == "SURFACE" and n > 3 and ndstore.has_nd(obj.data, n):
        return n
    return 3
