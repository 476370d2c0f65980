# SPDX-License-Identifier: GPL-3.0-or-later
"""Codim's settings: ``Object.codim`` (what an object is and how it is lit and viewed) and
``Scene.codim`` (the n-D light, baking options).

The property names are the scripting API named in docs/ARCHITECTURE.md and stay stable. The n-D
view settings (``rotation``, ``projection``, ``eye_distance``) and the n-D light
(``light_direction``, ``light_intensity``) are kept where any Blender plays them, the "Codim View"
modifier's inputs and the scene's custom properties, and the material settings (colour, k_a, k_d,
k_s, shininess, specular colour, compensation, exponent, self-shadowing, density) in the object's
custom properties, which drive the live modifiers' inputs (``settings``); these properties read and
write them there (get/set). The View modifier draws a changed view at once. Changing any other
setting syncs the live modifiers and asks the live re-bake (when the user turned it on) to refresh
the object. The callbacks are looked up lazily so this module can be registered first.
"""

import bpy
from bpy.props import (
    BoolProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from ..data import codim_modifiers, ndstore
from ..nodes import settings, view_nodes

MAX_DIMENSION = 8
"""Largest ambient dimension an object can have in Blender (the engine itself has no limit)."""

MAX_PLANES = MAX_DIMENSION * (MAX_DIMENSION - 1) // 2


# The n-D view lives in the "Codim View" modifier's inputs and the n-D light in the scene's custom
# properties (``view_nodes``), which every Blender plays; these properties read and write them. An
# object without the modifier (n <= 3, or not yet upgraded) keeps the values where a stored property
# of the same name kept them, so older files' values are found there (``ndstore.saved``).


def _get_rotation(self):
    mod = codim_modifiers.view_modifier(self.id_data)
    angles = [0.0] * MAX_PLANES
    if mod is None:
        saved = ndstore.saved(self, "rotation", angles)
        return [float(a) for a in list(saved)[:MAX_PLANES]] + [0.0] * (MAX_PLANES - len(saved))
    values = view_nodes.view_values(mod, view_nodes.dimension(mod, int(self.ambient_dimension)))[0]
    angles[: len(values)] = [float(a) for a in values]
    return angles


def _set_rotation(self, values):
    mod = codim_modifiers.view_modifier(self.id_data)
    if mod is None:
        ndstore.save(self, "rotation", [float(a) for a in values])
        return
    for name, value in zip(view_nodes.planes(view_nodes.dimension(mod, int(self.ambient_dimension))), values):
        view_nodes.write(mod, name, float(value))


def _view_input(key, name, default, kind):
    """get and set of a view setting kept as the View modifier's input ``name`` (as ``kind``); an
    object without the modifier keeps it stored as ``key``."""

    def get(self):
        mod = codim_modifiers.view_modifier(self.id_data)
        value = ndstore.saved(self, key, default) if mod is None else view_nodes.read(mod, name, default)
        return type(default)(value)

    def set(self, value):
        mod = codim_modifiers.view_modifier(self.id_data)
        if mod is None:
            ndstore.save(self, key, type(default)(value))
        else:
            view_nodes.write(mod, name, kind(value))

    return get, set


_get_projection, _set_projection = _view_input("projection", view_nodes.ORTHOGRAPHIC, 0, bool)
_get_eye, _set_eye = _view_input("eye_distance", view_nodes.EYE, 4.0, float)


def _view_changed(self, context):
    from ..view import view_attach

    view_attach.on_view_changed(self.id_data, context)


def _get_light(self):
    scene = self.id_data
    value = scene.get(ndstore.LIGHT)
    if value is None:
        return list(ndstore.saved(self, "light_direction", view_nodes.DEFAULT_LIGHT))
    return [float(c) for c in value]


def _set_light(self, values):
    view_nodes.ensure_light(self.id_data)
    self.id_data[ndstore.LIGHT] = [float(c) for c in values]


def _get_strength(self):
    value = self.id_data.get(ndstore.LIGHT_STRENGTH)
    return float(ndstore.saved(self, "light_intensity", 1.0) if value is None else value)


def _set_strength(self, value):
    view_nodes.ensure_light(self.id_data)
    self.id_data[ndstore.LIGHT_STRENGTH] = float(value)


_settings = {name: settings.accessors(name) for name in settings.ANIMATABLE}
"""The material settings live in the object's custom properties (``settings``), which drive the
live modifiers' inputs: keys, drivers and copies act on them in any Blender."""


def _setting_changed(self, context):
    """Sync the live modifiers and ask the live re-bake; never raises into Blender (which would
    print it and go on with a half-done sync): a failure is the object's note."""
    from ..bake import auto_rebake
    from ..live import live_switch

    try:
        live_switch.sync(self.id_data)
        auto_rebake.on_setting_changed(self.id_data, context)
    except Exception as error:  # an update callback must not raise into Blender
        self.note = f"Codim could not apply the change: {error}"


def _live_changed(self, context):
    from ..live import live_switch

    live_switch.on_live_changed(self.id_data, context)


def _scene_setting_changed(self, context):
    from ..bake import auto_rebake

    auto_rebake.on_scene_setting_changed(self.id_data, context)


SPACES = (
    ("AMBIENT", "n-Space", "Light the object in its own n-dimensional space, with the n-D light and eye"),
    ("PROJECTED", "3-Space", "Project the object to 3-space first, then light it with the scene's lamps and camera"),
)

COMPENSATIONS = (
    ("NONE", "None", "Plain diffuse, sin(alpha): thin objects in high dimensions look brighter than surfaces"),
    ("AUTO", "Automatic", "Raise sin(alpha) to p(k, n) so the object is as bright on average as a surface in 3-space"),
    ("CUSTOM", "Custom", "Raise sin(alpha) to the exponent given below"),
)

PROJECTIONS = (
    ("PERSPECTIVE", "Perspective", "Project each extra axis away through an eye at the given distance"),
    ("ORTHOGRAPHIC", "Orthographic", "Drop each extra axis"),
)

QUALITIES = (
    ("DRAFT", "Draft", "Cheapest sampling with RMS colour error below one 8-bit level (1/255): for blocking out"),
    ("PREVIEW", "Preview", "Cheapest sampling with 99 % of the object within one 8-bit level (p99 < 1/255)"),
    ("FINAL", "Final", "Max error below one 8-bit level where measured reachable, else twice Preview's sampling"),
)

KINDS = (
    ("NONE", "None", "Not made by Codim: baked as an ordinary mesh or curves object in 3-space"),
    ("SURFACE", "Surface", "A Codim manifold stored as a mesh"),
    ("CURVE", "Curve", "A Codim curve stored as hair curves"),
    ("FUR", "Fur", "Fibres growing from a surface"),
)


class CODIM_PG_object(bpy.types.PropertyGroup):
    """Per-object Codim settings (``Object.codim``)."""

    kind: EnumProperty(
        name="Kind", items=KINDS, default="NONE", description="What Codim made this object as; set by the Add operators"
    )
    ambient_dimension: IntProperty(
        name="Ambient Dimension (n)",
        min=2,
        max=MAX_DIMENSION,
        default=3,
        description="Dimension n of the space the object lives in",
        update=_setting_changed,
    )
    manifold_dimension: IntProperty(
        name="Manifold Dimension (k)",
        min=1,
        max=MAX_DIMENSION - 1,
        default=2,
        description="Dimension k of the object itself: 1 for a curve or fibre, 2 for a surface",
        update=_setting_changed,
    )
    space: EnumProperty(
        name="Lit In",
        items=SPACES,
        default="PROJECTED",
        update=_setting_changed,
        description="Where the illumination is computed",
    )

    color: FloatVectorProperty(
        get=_settings["color"][0],
        set=_settings["color"][1],
        name="Colour",
        subtype="COLOR",
        size=3,
        min=0.0,
        max=1.0,
        default=(1.0, 0.25, 0.30),
        update=_setting_changed,
        description="Base colour C of the diffuse and ambient terms",
    )
    specular_color: FloatVectorProperty(
        get=_settings["specular_color"][0],
        set=_settings["specular_color"][1],
        name="Specular Colour",
        subtype="COLOR",
        size=3,
        min=0.0,
        max=1.0,
        default=(1.0, 1.0, 1.0),
        update=_setting_changed,
        description="Colour of the highlight",
    )
    k_ambient: FloatProperty(
        get=_settings["k_ambient"][0],
        set=_settings["k_ambient"][1],
        name="Ambient",
        min=0.0,
        soft_max=1.0,
        default=0.1,
        update=_setting_changed,
        description="Ambient coefficient k_a: light everywhere, never shadowed",
    )
    k_diffuse: FloatProperty(
        get=_settings["k_diffuse"][0],
        set=_settings["k_diffuse"][1],
        name="Diffuse",
        min=0.0,
        soft_max=1.0,
        default=0.5,
        update=_setting_changed,
        description="Diffuse coefficient k_d: brightness that depends on the light only",
    )
    k_specular: FloatProperty(
        get=_settings["k_specular"][0],
        set=_settings["k_specular"][1],
        name="Specular",
        min=0.0,
        soft_max=1.0,
        default=0.0,
        update=_setting_changed,
        description="Specular coefficient k_s: highlights that depend on light and view "
        "(needs a camera); 0 skips the term",
    )
    shininess: FloatProperty(
        get=_settings["shininess"][0],
        set=_settings["shininess"][1],
        name="Shininess",
        min=1.0,
        soft_max=500.0,
        max=1.0e4,
        default=20.0,
        update=_setting_changed,
        description="Specular exponent e: higher gives smaller, sharper highlights",
    )

    compensation: EnumProperty(
        get=_settings["compensation"][0],
        set=_settings["compensation"][1],
        name="Compensation",
        items=COMPENSATIONS,
        default="NONE",
        update=_setting_changed,
        description="Correct the excess brightness of high codimension (eq. 5)",
    )
    exponent: FloatProperty(
        get=_settings["exponent"][0],
        set=_settings["exponent"][1],
        name="Exponent",
        min=0.0,
        soft_max=20.0,
        max=50.0,
        default=1.0,
        update=_setting_changed,
        description="Custom exponent p of sin(alpha) when Compensation is Custom",
    )

    condition: BoolProperty(
        get=_settings["condition"][0],
        set=_settings["condition"][1],
        name="Self-Shadowing",
        default=True,
        update=_setting_changed,
        description="Dark where the surface faces away from the light (eq. 6): fibres "
        "inherit it from their surface, a surface in 3-space is lit one-sided. "
        "Off: two-sided light, as the paper's local model (eq. 1)",
    )
    density: FloatProperty(
        get=_settings["density"][0],
        set=_settings["density"][1],
        name="Coat Density",
        min=0.0,
        max=0.999,
        soft_max=0.2,
        default=0.0,
        update=_setting_changed,
        description="Fraction of light the coat absorbs per unit length (rho): fur "
        "darkens toward its roots (eqs. 7-8); 0 turns attenuation off",
    )

    rotation: FloatVectorProperty(
        name="n-D Rotation",
        size=MAX_PLANES,
        subtype="NONE",
        unit="ROTATION",
        default=(0.0,) * MAX_PLANES,
        get=_get_rotation,
        set=_set_rotation,
        update=_view_changed,
        description="Rotation angle in each coordinate plane of n-space (for n = 4: xw, yw, zw, xy, xz, yz), "
        'applied before projecting to 3-space: the inputs of the object\'s "Codim View" modifier',
    )
    projection: EnumProperty(
        name="Projection",
        items=PROJECTIONS,
        default="PERSPECTIVE",
        get=_get_projection,
        set=_set_projection,
        update=_view_changed,
        description="How the extra dimensions are projected away",
    )
    eye_distance: FloatProperty(
        name="Eye Distance",
        min=0.01,
        soft_max=20.0,
        default=4.0,
        get=_get_eye,
        set=_set_eye,
        update=_view_changed,
        description="Distance of the n-D eye from the origin along each extra axis; "
        "every point must lie nearer than the eye",
    )

    live: BoolProperty(
        name="Live",
        default=False,
        update=_live_changed,
        description='Shade what Blender draws with a Geometry Nodes modifier ("Codim Shading", last in the '
        "stack): follows modifiers, shape keys, lamps and the camera at once, in every frame and "
        "render, also in a Blender without Codim. For objects lit in 3-space",
    )

    surface: PointerProperty(
        type=bpy.types.Object, name="Surface", description="For fur: the surface the fibres grow from"
    )
    note: StringProperty(
        name="Note", default="", description="Last message from Codim about this object (e.g. a fallback it used)"
    )
    modifiers_seen: StringProperty(
        name="Modifiers Seen",
        default="",
        options={"HIDDEN"},
        description="The modifiers (persistent IDs) Codim last saw on this live object, kept with it in the "
        "file and its copies: one the user adds after them is put before Codim's Shading",
    )


class CODIM_PG_scene(bpy.types.PropertyGroup):
    """Scene-wide Codim settings (``Scene.codim``)."""

    light_direction: FloatVectorProperty(
        name="n-D Light Direction",
        size=MAX_DIMENSION,
        subtype="NONE",
        default=view_nodes.DEFAULT_LIGHT,
        get=_get_light,
        set=_set_light,
        update=_scene_setting_changed,
        description="Direction toward the light for objects lit in n-space (normalised; the first n "
        "components are used), kept in the scene's custom property codim_light. The default is the "
        "light of the paper's Illustration 1",
    )
    light_intensity: FloatProperty(
        name="n-D Light Strength",
        min=0.0,
        soft_max=4.0,
        default=1.0,
        get=_get_strength,
        set=_set_strength,
        update=_scene_setting_changed,
        description="Intensity I_source of the n-D light",
    )
    auto_bake: BoolProperty(
        name="Auto Re-Bake",
        default=False,
        description="Re-bake Codim objects when lights, camera or Codim settings change",
    )
    set_standard_view: BoolProperty(
        name="Use Standard View Transform",
        default=True,
        description="On bake, set the scene's view transform to Standard so renders show the baked colours "
        "exactly (AgX and Filmic change them)",
    )
    set_flat_lighting: BoolProperty(
        name="Use Flat Lighting",
        default=True,
        description="On bake or Live, set Solid mode to Flat lighting with attribute colours, so the viewport "
        "shows the Codim colours as they are (Studio lighting lights them a second time)",
    )
    live_new_objects: BoolProperty(
        name="New Objects Live",
        default=True,
        description="Objects Codim adds (tori, curves, fur) start with Live shading when they are lit in 3-space",
    )
    last_bake_seconds: FloatProperty(
        name="Last Bake Time",
        default=0.0,
        options={"SKIP_SAVE"},
        description="Seconds the last bake from the Bake buttons took",
    )
    last_bake_points: IntProperty(
        name="Last Bake Points",
        default=0,
        options={"SKIP_SAVE"},
        description="Number of points the last bake from the Bake buttons coloured",
    )
    quality: EnumProperty(
        name="Quality",
        items=QUALITIES,
        default="PREVIEW",
        description="How finely new Codim objects are sampled when you do not set their resolution, and what "
        "the bake checks objects against (measured in benchmarks/README.md). Preview, the default, "
        "keeps 99 % of an object within one 8-bit level of the exact model (p99 < 1/255) at a few "
        "ms per bake; Draft only keeps the RMS error below 1/255 (edges and highlights show facets)",
    )


classes = (CODIM_PG_object, CODIM_PG_scene)


_register_classes, _unregister_classes = bpy.utils.register_classes_factory(classes)


def register():
    _register_classes()
    bpy.types.Object.codim = PointerProperty(type=CODIM_PG_object)
    bpy.types.Scene.codim = PointerProperty(type=CODIM_PG_scene)


def unregister():
    del bpy.types.Scene.codim
    del bpy.types.Object.codim
    _unregister_classes()
