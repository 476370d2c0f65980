# SPDX-License-Identifier: GPL-3.0-or-later
"""The "Codim" tab of the 3D View sidebar (N panel): Add (the quality preset, every generator),
Object (what the active object is and how it is lit: k, n, space, material, compensation with the exponent p(k, n) it
uses, self-shadowing and coat density for fibres, Codim's last note), View (the n-D rotation,
projection and eye, for objects in more than three dimensions), Light (the scene's n-D light, for
objects lit in n-space) and Bake (the active object's Live toggle or why it cannot be live, bake
buttons, quality preset, live re-bake, view transform and viewport lighting, last bake figures).
Each panel shows only when it applies to the active object; Add and Bake always show. Panels only
draw settings; the work is done by the operators they show.
"""

import bpy

from ...codim_addon import projection
from ..data import codim_modifiers, modifier_inputs, ndstore, objects
from ..live import live_problems, live_stack
from ..nodes import settings, view_nodes
from ..view import nd_objects
from . import add, add_base, fur, fur_follow

CATEGORY = "Codim"


def _active(context):
    return getattr(context, "active_object", None) or getattr(context, "object", None)


class _Panel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = CATEGORY


class CODIM_PT_add(_Panel, bpy.types.Panel):
    """Add Codim objects (always shown)."""

    bl_label = "Add"
    bl_idname = "CODIM_PT_add"

    def draw(self, context):
        self.layout.prop(context.scene.codim, "quality")
        add_base.draw_entries(self.layout.column(align=True), add.ADD_ENTRIES)
        column = self.layout.column(align=True)
        column.label(text="Fur on the active mesh:")
        add_base.draw_entries(column, fur.FUR_ENTRIES)


class CODIM_PT_object(_Panel, bpy.types.Panel):
    """How the active mesh or curves object is lit."""

    bl_label = "Object"
    bl_idname = "CODIM_PT_object"

    @classmethod
    def poll(cls, context):
        obj = _active(context)
        return obj is not None and obj.type in {"MESH", "CURVES"}

    def draw(self, context):
        obj = _active(context)
        settings = obj.codim
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        if settings.note:
            box = layout.box()
            box.label(text=settings.note, icon="INFO")

        if settings.kind == "NONE":
            what = "surface" if obj.type == "MESH" else "fibres"
            layout.label(text=f"Ordinary object: lit as {what} in 3-space")
        else:
            column = layout.column()
            # k and n describe the data Codim made (the bake refuses them once changed): shown, not edited
            column.label(text=f"k = {settings.manifold_dimension}, n = {settings.ambient_dimension}")
            column.prop(settings, "space")

        layout.use_property_decorate = True  # the material animates: its keys show
        column = layout.column()
        _setting(column, obj, "color")
        _setting(column, obj, "k_ambient")
        _setting(column, obj, "k_diffuse")
        _setting(column, obj, "k_specular")
        row = column.row()
        row.active = settings.k_specular > 0.0
        _setting(row, obj, "shininess")
        _setting(column, obj, "specular_color")

        column = layout.column()
        column.prop(settings, "compensation")  # an enum: its keys move onto codim_compensation
        if settings.compensation == "CUSTOM":
            _setting(column, obj, "exponent")
        column.label(text=objects.compensation_text(obj))

        if obj.type == "CURVES" or settings.kind in {"CURVE", "FUR"}:
            column = layout.column(heading="Fibres")
            if settings.kind == "FUR" or settings.surface is not None:
                column.prop(settings, "surface")
            _setting(column, obj, "condition")
            _setting(column, obj, "density")


def _setting(layout, obj, name):
    """Draw the material setting ``name`` where it lives, the object's custom property
    (``settings``), so the I key keys it there and its keys show; before it exists, the setting
    (which makes it)."""
    key = settings.key(name)
    if key in obj:
        layout.prop(obj, f'["{key}"]', text=obj.codim.bl_rna.properties[name].name)
    else:
        layout.prop(obj.codim, name)


class CODIM_PT_view(_Panel, bpy.types.Panel):
    """How an object in more than three dimensions is rotated and projected to 3-space."""

    bl_label = "n-D View"
    bl_idname = "CODIM_PT_view"

    @classmethod
    def poll(cls, context):
        obj = _active(context)
        return objects.is_codim(obj) and obj.codim.ambient_dimension > 3

    def draw(self, context):
        obj = _active(context)
        settings = obj.codim
        n = settings.ambient_dimension
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = True
        owner = nd_objects.view_owner(obj)
        mod = codim_modifiers.view_modifier(owner)
        if mod is None or mod.node_group is None:  # not set up yet: the settings, which set it up
            column = layout.column(align=True, heading="Rotation")
            for index, name in enumerate(projection.plane_names(n)):
                column.prop(settings, "rotation", index=index, text=name)
            column = layout.column()
            column.prop(settings, "projection")
            column.prop(settings, "eye_distance")
            return
        if owner is not obj:
            layout.label(text=f"Seen through the view of '{owner.name}'", icon="LINKED")
        ids = view_nodes.identifiers(mod)
        column = layout.column(align=True, heading="Rotation")
        for name in projection.plane_names(n):
            modifier_inputs.draw(column, mod, ids[name], text=name)
        column = layout.column()
        modifier_inputs.draw(column, mod, ids[view_nodes.ORTHOGRAPHIC])
        row = column.row()
        row.active = not settings.projection == "ORTHOGRAPHIC"
        modifier_inputs.draw(row, mod, ids[view_nodes.EYE])
        behind = view_nodes.behind_count(obj, context)
        if behind:
            layout.label(text=view_nodes.behind_text(behind, n, settings.eye_distance), icon="ERROR")
        folded = view_nodes.folded_count(obj, context) if settings.space == "PROJECTED" else 0
        if folded:
            layout.label(text=view_nodes.folded_text(folded), icon="INFO")


class CODIM_PT_light(_Panel, bpy.types.Panel):
    """The scene's n-D light, for objects lit in their own n-space."""

    bl_label = "n-D Light"
    bl_idname = "CODIM_PT_light"

    @classmethod
    def poll(cls, context):
        obj = _active(context)
        return objects.is_codim(obj) and obj.codim.space == "AMBIENT"

    def draw(self, context):
        n = _active(context).codim.ambient_dimension
        scene = context.scene
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = True
        if ndstore.LIGHT not in scene or ndstore.LIGHT_STRENGTH not in scene:
            settings = scene.codim  # not set up yet: the settings, which set it up
            column = layout.column(align=True, heading="Toward Light")
            for index in range(n):
                column.prop(settings, "light_direction", index=index, text=projection.AXIS_LETTERS[index])
            layout.prop(settings, "light_intensity")
            return
        column = layout.column(align=True, heading="Toward Light")
        for index in range(n):
            column.prop(scene, f'["{ndstore.LIGHT}"]', index=index, text=projection.AXIS_LETTERS[index])
        layout.prop(scene, f'["{ndstore.LIGHT_STRENGTH}"]', text="n-D Light Strength")


def draw_live(layout, obj, scene=None):
    """The active object's Live toggle, or why it cannot be live; a warning with a fix when a
    modifier was added after the live one, and what Live does not do as the bake would
    (``live_problems.problems``)."""
    if obj is None or obj.type not in {"MESH", "CURVES"}:
        return
    box = layout.box()
    reason = live_problems.why_not_live(obj)
    if reason is not None and not obj.codim.live:
        box.label(text=f"Live: {reason}", icon="INFO")
        return
    box.prop(obj.codim, "live", icon="SHADING_RENDERED")
    if fur_follow.following_text(obj):
        box.label(text=fur_follow.following_text(obj), icon="MOD_SIMPLEDEFORM")
    if codim_modifiers.is_live(obj) and not live_stack.is_last(obj):
        box.label(text="A modifier comes after Codim Shading: it is not shaded", icon="ERROR")
        box.operator("codim.live_move_last", icon="TRIA_DOWN_BAR")
    for problem in live_problems.problems(obj, scene or bpy.context.scene):
        box.label(text=problem, icon="ERROR")


class CODIM_PT_bake(_Panel, bpy.types.Panel):
    """Bake the Codim colours (always shown)."""

    bl_label = "Bake"
    bl_idname = "CODIM_PT_bake"

    def draw(self, context):
        settings = context.scene.codim
        layout = self.layout
        draw_live(layout, _active(context), context.scene)
        column = layout.column(align=True)
        column.operator("codim.bake", text="Bake Selected", icon="SHADING_RENDERED")
        if hasattr(bpy.types, "CODIM_OT_bake_all"):
            column.operator("codim.bake_all", text="Bake All", icon="SHADING_RENDERED")
        column = layout.column()
        column.prop(settings, "quality")
        column.prop(settings, "auto_bake")
        column.prop(settings, "live_new_objects")
        column.prop(settings, "set_standard_view")
        column.prop(settings, "set_flat_lighting")
        if settings.last_bake_points:
            column.label(text=f"Last bake: {settings.last_bake_points:,} points")
            column.label(text=f"in {settings.last_bake_seconds:.2f} s")
        else:
            column.label(text="Not baked yet")


classes = (CODIM_PT_add, CODIM_PT_object, CODIM_PT_view, CODIM_PT_light, CODIM_PT_bake)

register, unregister = bpy.utils.register_classes_factory(classes)
