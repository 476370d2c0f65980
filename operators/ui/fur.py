# SPDX-License-Identifier: GPL-3.0-or-later
"""Fur: hair ``Curves`` objects growing from any mesh, ready for Codim's fibre bake (MODEL.md eqs.
6-8). :func:`make_fur` runs the steps in order: check the arguments, read the emitter
(``emitter``), place seeded roots uniformly by area and draw the strands' lengths
(``codim_addon.fur``), grow the strands on one of two paths (``fur_growth``: along a field on any
mesh, or in n-space on a Codim n-D surface), write the hair object (``fur_write``) and, on a surface
that deforms, make it follow (``fur_follow``). :func:`particle_hair.convert_particle_hair` turns
legacy hair particles into the same kind of object. This module also holds the two operators and
the Add > Curve menu entries.
"""

import bpy
import numpy as np
from bpy.props import EnumProperty, FloatProperty, IntProperty, StringProperty

from ...codim_addon import fur as engine
from ...codim_addon import presets
from ..data import subject
from ..live import live_switch
from . import add_base, fur_follow, fur_growth, fur_write, particle_hair
from . import emitter as emitters

DIRECTIONS = (
    ("NORMAL", "Normal", "Strands stand along the surface normal (the paper's straight fibres)"),
    ("MERIDIAN", "Meridian", "Strands follow the north-south field: the direction toward +Z in the tangent plane"),
    ("UV", "UV", "Strands follow the direction of increasing U of the active UV map"),
    ("ATTRIBUTE", "Attribute", "Strands follow a per-vertex vector attribute of the mesh, in the tangent plane"),
)


def _check_options(surface_obj, direction, blend, radius):
    emitters.check_surface(surface_obj)
    if direction not in {d[0] for d in DIRECTIONS}:
        raise ValueError(f"direction must be one of {[d[0] for d in DIRECTIONS]}, got {direction!r}")
    if not 0.0 <= float(blend) <= 1.0:
        raise ValueError(f"blend must be in [0, 1], got {blend!r}")
    if not float(radius) > 0.0:
        raise ValueError(f"radius must be positive, got {radius!r}")


def _weights(surface_obj, vertex_group):
    """The vertex group's weights (V,), or None without one; ValueError when they are all 0."""
    weights = emitters.vertex_group_weights(surface_obj, vertex_group) if vertex_group else None
    if weights is not None and not weights.sum() > 0:
        raise ValueError(f"vertex group '{vertex_group}' has zero total weight: nowhere to grow fur")
    return weights


def _strand_count(surface_obj, emitter, weights, count, density, segments):
    """(count, segments) as ints: ``count``, or ``density`` times the weighted world-space area."""
    if density is not None and count is None:
        if not float(density) > 0:
            raise ValueError(f"density must be positive, got {density!r}")
        count = int(round(float(density) * emitters.world_area(surface_obj, emitter.co, emitter.tris, weights)))
        if count < 1:
            raise ValueError(f"a density of {density:g} per unit area gives no strands on '{surface_obj.name}'")
    if count is None or isinstance(count, bool) or int(count) != count or count < 1:
        raise ValueError(f"fur needs at least one strand, got count={count!r}")
    count, segments = int(count), int(segments)
    if segments < 1:
        raise ValueError(f"segments must be at least 1, got {segments!r}")
    return count, segments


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
    object (MODEL.md, "Mixed dimensions" and "Fur attenuation"), attached and given its per-point
    attributes as ``fur_write`` says.

    ``count`` strands, or ``density`` strands per unit of world-space area (weighted by the vertex
    group if one is given). Roots are uniform by area (times the vertex group's weight), seeded by
    ``seed``: the same arguments always give the same fur. Each strand has ``segments`` straight
    segments (1 is the paper's straight vectors) and length ``length`` * (1 - ``length_random`` * U)
    in the surface's local units. ``direction``: 'NORMAL' (the vertex normal at the root), 'MERIDIAN'
    (toward local +Z in the tangent plane, a sphere's north-south field; the normal at the poles),
    'UV' (d position / d u of the active UV map) or 'ATTRIBUTE' (the per-vertex vector attribute
    ``direction_attribute``); a field is made tangent and ``blend`` in [0, 1] lifts it toward the
    normal (through the angle (1 - blend) * 90 degrees from it). ``direction_random`` tilts every
    strand by a random angle up to that many radians. On a Codim n-D surface the strands grow in
    n-space (``fur_growth.grow_nd``, direction 'NORMAL' only); on a deforming surface the fur grows
    on the rest shape and follows it (``fur_follow``).

    Raises ValueError, before creating anything, for a missing or face-less mesh, a count of 0,
    a vertex group with zero total weight, a deforming surface without a UV map and any bad
    parameter.
    """
    _check_options(surface_obj, direction, blend, radius)
    emitter = emitters.read(surface_obj)
    weights = _weights(surface_obj, vertex_group)
    count, segments = _strand_count(surface_obj, emitter, weights, count, density, segments)
    seed_roots, seed_dirs, seed_lengths = engine.seeds(seed)
    index, bary = engine.sample_surface(emitter.co, emitter.tris, count, seed=seed_roots, weights=weights)
    lengths = engine.strand_lengths(count, float(length), randomness=float(length_random), seed=seed_lengths)
    n = emitters.nd_dimension(surface_obj)
    follow = n == 3 and subject.may_deform(surface_obj)
    if follow and emitter.uv_name is None:
        raise fur_follow.no_uv_map(surface_obj)
    if n > 3:
        if direction != "NORMAL":
            raise ValueError("fur on an n-D surface grows along its normal space: use direction 'NORMAL'")
        grown = fur_growth.grow_nd(surface_obj, emitter, index, bary, lengths, segments, direction_random, seed_dirs)
    else:
        grown = fur_growth.grow_3d(
            surface_obj,
            emitter,
            index,
            bary,
            lengths,
            segments,
            direction=direction,
            direction_attribute=direction_attribute,
            blend=blend,
            jitter=direction_random,
            seed=seed_dirs,
        )
    del lengths
    return _new_object(surface_obj, emitter, grown, index, bary, segments + 1, radius, n, follow, name, collection)


def _new_object(surface_obj, emitter, grown, index, bary, per, radius, n, follow, name, collection):
    """The fur object holding ``grown``, linked into ``collection`` (default: the surface's first),
    attached to ``surface_obj``, following it when ``follow``."""
    curves = fur_write.new_curves(
        name or f"{surface_obj.name} Fur", grown, per, radius, emitter.tris[index], bary, len(emitter.co)
    )
    obj = bpy.data.objects.new(curves.name, curves)
    if collection is None:
        collection = surface_obj.users_collection[0] if surface_obj.users_collection else bpy.context.collection
    collection.objects.link(obj)
    fur_write.attach(obj, surface_obj, emitter.uv_name)
    fur_write.set_codim(obj, surface_obj, n)
    if follow:
        fur_follow.follow_surface(obj, surface_obj)
    if n > 3:
        fur_write.project_root_normals(obj, grown.root_frame)
    curves.update_tag()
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
            obj = particle_hair.convert_particle_hair(context.active_object, particle_system=self.particle_system)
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
    add_base.draw_entries(self.layout, FUR_ENTRIES, prefix="Codim ")


classes = (CODIM_OT_add_fur, CODIM_OT_convert_particle_hair)


_register_classes, _unregister_classes = bpy.utils.register_classes_factory(classes)


def register():
    _register_classes()
    bpy.types.VIEW3D_MT_curve_add.append(_menu)


def unregister():
    bpy.types.VIEW3D_MT_curve_add.remove(_menu)
    _unregister_classes()
