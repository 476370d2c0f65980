# SPDX-License-Identifier: GPL-3.0-or-later
"""Legacy hair particles to Codim fur: :func:`convert_particle_hair` runs Blender's own converter on
an emitter's hair particle system (children included), attaches the hair ``Curves`` object it makes
to the emitter like generated fur and gives it the root normals and coat depths the fibre bake
reads. Finding the emitter triangle under each converted root is a BVH lookup per root (mathutils
has no batched query): a loop run only when converting, never when baking.
"""

import bpy
import numpy as np

from ...codim_addon import fur as engine
from ..data import ndstore
from . import emitter as emitters
from . import fur_write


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

    co, tris, _, normals = emitters.mesh_arrays(surface_obj)
    tree = BVHTree.FromPolygons(co.tolist(), tris.tolist(), all_triangles=True)
    found = [tree.find_nearest(p) for p in roots.tolist()]
    index = np.array([-1 if f[2] is None else f[2] for f in found], dtype=np.int64)
    if np.any(index < 0):
        raise ValueError("some hair roots are not near the emitter surface")
    near = np.array([f[0][:] for f in found], dtype=np.float64)
    bary = engine.barycentric(co, tris, index, near)
    return co, tris, normals, index, bary


def _convert(emitter, system):
    """Blender's converter run on ``system``; returns the new hair object."""
    before = set(bpy.data.objects)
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
    return created[0]


def _strands(emitter, obj):
    """The converted hair's points in the emitter's local space (P, 3), points per strand (S,),
    per-strand root normals (S, 3), per-point coat depths (P,), root triangles and barycentric
    coordinates, and the emitter's UV map (name, per-loop UVs)."""
    curves = obj.data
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
    return points, counts, root_normals, depth, index, bary, emitters.uv_arrays(emitter.data)


def convert_particle_hair(emitter, *, particle_system="", radius=None, hide_particles=True):
    """Convert ``emitter``'s legacy hair particle system (children included) into a hair
    ``Curves`` object with Blender's own converter, attach it to the emitter like generated fur
    (surface, UV map and coordinates, parent) and give it ROOT_NORMAL (the emitter's interpolated
    vertex normal at the nearest surface point to each strand's first point) and COAT_DEPTH, so it
    bakes like ``fur.make_fur``'s fur. ``hide_particles`` hides the particle system's modifier in
    the viewport and render so the hair is not drawn twice. Returns the new object."""
    emitters.check_surface(emitter)
    system = _hair_system(emitter, particle_system)
    view_layer = bpy.context.view_layer
    obj = _convert(emitter, system)
    curves = obj.data
    try:
        points, counts, root_normals, depth, index, bary, (uv_name, uv) = _strands(emitter, obj)
    except Exception:
        bpy.data.objects.remove(obj)
        if curves.users == 0:
            bpy.data.hair_curves.remove(curves)
        raise
    ndstore.write_positions(curves, points)
    if radius is not None:
        ndstore.write_attribute(curves, "radius", np.full(len(points), float(radius), dtype=np.float32))
    fur_write.write_fur_attributes(curves, np.repeat(root_normals.astype(np.float32), counts, axis=0), depth)
    if uv is not None:
        fur_write.write_root_uv(curves, engine.interpolate(uv, emitters.mesh_arrays(emitter)[2], index, bary))
    fur_write.attach(obj, emitter, uv_name)
    fur_write.set_codim(obj, emitter, 3)
    if hide_particles:
        for modifier in emitter.modifiers:
            if modifier.type == "PARTICLE_SYSTEM" and modifier.particle_system == system:
                modifier.show_viewport = False
                modifier.show_render = False
    view_layer.update()
    return obj
