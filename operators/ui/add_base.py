# SPDX-License-Identifier: GPL-3.0-or-later
"""What Codim's Add operators share: the operator base (poll in Object Mode, cancel with the error
on bad input, place the new objects at the 3D cursor selected and active, start live shading), the
resolution properties the scene's quality preset fills in unless the caller sets them
(``Scene.codim.quality``, ``codim_addon.presets``; not remembered between calls, so the preset
applies each time), the record of how an object was sampled for the bake-time check
(``quality.notes``), and the drawing of a table of Add entries shared by the menus and the panel.
"""

from bpy.props import FloatProperty, IntProperty

from ...codim_addon import presets
from ..data import ndstore, objects
from ..live import live_switch
from .properties import CODIM_PG_object


def object_default(name):
    """The default of ``Object.codim``'s property ``name``."""
    return CODIM_PG_object.bl_rna.properties[name].default


class AddOperator:
    """The base of an Add operator: :meth:`build` makes the objects, :meth:`execute` places them."""

    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT"

    def build(self, context):
        """Return the new objects (the first becomes active); raise ValueError for bad input."""
        raise NotImplementedError

    def execute(self, context):
        try:
            created = self.build(context)
        except ValueError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        objects.place(context, created[:1])
        for obj in created[1:]:
            obj.select_set(True)
        for obj in created:
            live_switch.start(obj, context.scene)
        return {"FINISHED"}


def resolution(name, default, minimum=3):
    """A resolution property (samples along u or v)."""
    return IntProperty(
        name=name,
        default=default,
        min=minimum,
        soft_max=512,
        max=4096,
        description=f"Number of samples along {name.split()[-1]}",
    )


PRESET_NOTE = "; unless you set it, the scene's Quality preset chooses it (Codim sidebar: Add)"


def preset_resolution(name, default):
    """A resolution the quality preset chooses unless the caller sets it (not remembered between
    calls, so the preset, not the last value, applies next time)."""
    return IntProperty(
        name=name,
        default=default,
        min=3,
        soft_max=512,
        max=4096,
        options={"SKIP_SAVE"},
        description=f"Number of samples along {name.split()[-1]}{PRESET_NOTE}",
    )


def scene_quality(context):
    """The scene's quality preset name ('DRAFT', 'PREVIEW' or 'FINAL')."""
    scene = getattr(context, "scene", None)
    return getattr(getattr(scene, "codim", None), "quality", "PREVIEW")


def chosen(op, prop, preset_value):
    """``op``'s ``prop`` when the caller set it explicitly, else ``preset_value``."""
    return getattr(op, prop) if op.properties.is_property_set(prop) else preset_value


def surface_resolution(op, context, surface, shininess=0.0):
    """(nu, nv) of an add operator: explicit resolution_u / resolution_v win, each on its own;
    the rest comes from the scene's quality preset for ``surface``."""
    nu, nv = presets.surface_resolution(surface, scene_quality(context), shininess)
    return chosen(op, "resolution_u", nu), chosen(op, "resolution_v", nv)


def tag(obj, sampling, resolution):
    """Record how ``obj`` was sampled, for the bake-time quality check."""
    obj[ndstore.SAMPLING] = sampling
    obj[ndstore.RESOLUTION] = [int(x) for x in resolution]
    return obj


def draw_preset(layout, op, context, surface):
    """The line saying which resolution the preset gives ``op`` for ``surface``."""
    nu, nv = surface_resolution(op, context, surface)
    label = presets.preset(scene_quality(context)).label
    layout.label(text=f"Using {nu} x {nv} ({label} preset unless set)", icon="INFO")


def length(name, default, description):
    """A length property."""
    return FloatProperty(name=name, default=default, min=1e-4, soft_max=10.0, unit="LENGTH", description=description)


def draw_entries(layout, entries, prefix=""):
    """Draw a table of entries (``add.ADD_ENTRIES``, ``fur.FUR_ENTRIES``) into ``layout``: one
    operator button per entry, its label after ``prefix``, its properties set."""
    for entry in entries:
        if entry is None:
            layout.separator()
            continue
        idname, label, icon, properties = entry
        button = layout.operator(idname, text=prefix + label, icon=icon)
        for key, value in properties.items():
            setattr(button, key, value)
