# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading the scene's lamps and camera into the engine's lights and view, in world space.

The lamps are the ones Cycles lights with both in the viewport's Rendered mode and in a render
(:func:`lamps`): a lamp counts unless it, or a collection it is in, is excluded from the view
layer, disabled in renders or hidden (the eye, or disabled in viewports); lamps of collection
instances (lamp rigs) count where their instances stand (:func:`instanced_lamps`: the bake's; live
shading has one Object Info per lamp object, and says it does not see them). Each lamp's colour
times its strength is mapped to the model's I_source as Cycles would brighten a white diffuse
surface relative to a Sun of strength 1 (measured on Cycles 5.0: a point lamp of P watts at
distance r lights like a Sun of strength P / (4 pi r^2); a small area lamp facing the surface like
one of P / (pi r^2)):

- Sun: directional, toward the light = the lamp's +Z axis (it shines along -Z); I_source = strength.
- Point: positional (per point l = normalize(lamp - p)); I_source = P / (4 pi r^2).
- Spot: as a point lamp, times Cycles' smooth cone mask, smoothstep over Spot Blend.
- Area: positional at its centre; I_source = P max(cos theta, 0) / (pi r^2), theta the angle between
  its -Z axis and the object (one-sided, shape and spread ignored).

The mapping is described once, in ``codim_addon.equations.lamp``, which live shading's nodes
evaluate too; here it is evaluated with numpy. The engine takes one colour per light, so the falloff
with distance, the spot mask and the area cosine are evaluated once per object, at r = the distance
from the lamp to the centre of the object's bounding box (at least ``equations.MIN_DISTANCE``), not
per point; the lamp's soft-shadow radius is ignored. A scene without lamps gets
:data:`DEFAULT_LIGHT`: white, I_source = 1, directional from the upper left in front of the camera
(the light of the paper's figures), or from the front upper left of the world (-X, -Y, +Z) when
there is no camera either; callers say so to the user. The view is the scene camera: perspective
(and panoramic) cameras give an eye position (per-point view directions), orthographic ones a single
direction toward the camera (its +Z axis).
"""

import bpy
import numpy as np

from ...codim_addon import equations, shading
from ...codim_addon.numpy_builder import NumpyBuilder

DEFAULT_LIGHT = "no lamps in the scene: lit by a default white light from the upper left"
"""The note given when the default light is used."""


def _matrix(obj, depsgraph=None):
    if depsgraph is not None:
        try:
            obj = obj.evaluated_get(depsgraph)
        except (RuntimeError, ReferenceError):
            pass
    return np.array(obj.matrix_world, dtype=np.float64)


LAMP_TYPES = frozenset(equations.LAMP_TYPES)


def view_layer_of(scene, view_layer=None):
    """``view_layer``, else the window's when it shows ``scene``, else the scene's first."""
    if view_layer is not None:
        return view_layer
    try:
        if bpy.context.scene == scene and bpy.context.view_layer is not None:
            return bpy.context.view_layer
    except (AttributeError, ReferenceError):
        pass
    return scene.view_layers[0]


def depsgraph(scene, depsgraph=None):
    """``depsgraph``, or the evaluated depsgraph of ``scene``'s view layer: the window's (the usual
    case) or, for another scene, its first view layer's (made and evaluated on demand)."""
    if depsgraph is not None:
        return depsgraph
    context = bpy.context
    if context.scene == scene and context.view_layer is not None:
        return context.evaluated_depsgraph_get()
    with context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
        return bpy.context.evaluated_depsgraph_get()


def _rendered(layer, found):
    """Collect into ``found`` the collections of ``layer`` (a layer collection) and its children
    that are in no excluded collection and none disabled in renders."""
    if layer.exclude or layer.collection.hide_render:
        return
    found.add(layer.collection)
    for child in layer.children:
        _rendered(child, found)


def _in_any(obj, collections):
    """Whether ``obj`` is directly in one of ``collections`` (looked up by name in each, not
    through ``Object.users_collection``, which searches every collection of the file)."""
    for collection in collections:
        found = collection.objects.get(obj.name)
        if found == obj or (found is not None and obj.library is not None and obj in collection.objects.values()):
            return True
    return False


def _lit_by(obj, rendered, view_layer):
    """Whether Cycles lights with (or draws) ``obj`` in the viewport and in renders: it is not
    disabled in renders, is in one of the ``rendered`` collections and is visible in the viewport."""
    if obj.hide_render or not _in_any(obj, rendered):
        return False
    try:
        return obj.visible_get(view_layer=view_layer)
    except (RuntimeError, TypeError):
        return False


def lamps(scene, view_layer=None):
    """The lamp objects of ``scene`` that light a bake and live shading: every Sun, Point, Spot and
    Area lamp Cycles lights with both in the viewport and in renders of ``view_layer``
    (:func:`view_layer_of`): not in a collection excluded from it, disabled in renders or hidden,
    not hidden itself."""
    view_layer = view_layer_of(scene, view_layer)
    rendered = set()
    _rendered(view_layer.layer_collection, rendered)
    return [
        o for o in scene.objects if o.type == "LIGHT" and o.data.type in LAMP_TYPES and _lit_by(o, rendered, view_layer)
    ]


def _holds_lamps(collection, seen):
    """Whether ``collection`` (with its children and the collections it instances) holds a lamp."""
    if collection is None or collection.name_full in seen:
        return False
    seen.add(collection.name_full)
    for o in collection.all_objects:
        if o.type == "LIGHT" and o.data.type in LAMP_TYPES and not o.hide_render:
            return True
        if o.instance_type == "COLLECTION" and _holds_lamps(o.instance_collection, seen):
            return True
    return False


def lamp_instancers(scene, view_layer=None):
    """The collection instances of ``scene`` (lit by, per :func:`lamps`' rule) whose collections
    hold lamps: lamp rigs, which light the bake where they stand and which live shading does not see."""
    view_layer = view_layer_of(scene, view_layer)
    rendered = set()
    _rendered(view_layer.layer_collection, rendered)
    return [
        o
        for o in scene.objects
        if o.instance_type == "COLLECTION"
        and _lit_by(o, rendered, view_layer)
        and _holds_lamps(o.instance_collection, set())
    ]


class PlacedLamp:
    """A lamp where an instance puts it: its lamp data, its world matrix and the instancer's name.
    Read like a lamp object (``data``, ``matrix_world``, ``evaluated_get``)."""

    def __init__(self, data, matrix_world, name):
        self.data, self.matrix_world, self.name = data, matrix_world, name

    def evaluated_get(self, _depsgraph):
        return self


def instanced_lamps(scene, depsgraph=None, view_layer=None):
    """The lamps of ``scene``'s lamp rigs (:func:`lamp_instancers`) as :class:`PlacedLamp`, where
    the evaluated ``depsgraph`` (default: the view layer's) puts their instances. The depsgraph's
    instances are walked only when the scene has lamp rigs."""
    instancers = lamp_instancers(scene, view_layer)
    if not instancers:
        return []
    names = {o.name_full for o in instancers}
    if depsgraph is None:
        try:
            depsgraph = (
                bpy.context.evaluated_depsgraph_get()
                if bpy.context.scene == scene
                else view_layer_of(scene, view_layer).depsgraph
            )
        except (AttributeError, RuntimeError, ReferenceError):
            return []
    placed = []
    for instance in depsgraph.object_instances:
        if not instance.is_instance or instance.object.type != "LIGHT":
            continue
        parent = instance.parent
        lamp = instance.object.original
        if parent is None or parent.original.name_full not in names or lamp.hide_render:
            continue
        if lamp.data.type in LAMP_TYPES:
            matrix = instance.matrix_world.copy()
            placed.append(PlacedLamp(lamp.data, matrix, f"{parent.original.name}/{lamp.name}"))
    return placed


def _unit(v):
    v = np.asarray(v, dtype=np.float64)
    length = float(np.linalg.norm(v))
    return v / length if length > 0 else v


def _light(lamp, centre):
    """The engine's light of ``lamp`` (an ``equations.Lamp`` of numbers), by ``equations.lamp``."""
    b = NumpyBuilder()
    direction, colour = equations.lamp(
        b, lamp.kind, lamp.colour, lamp.power, lamp.matrix, lamp.axis, lamp.spot_size, lamp.spot_blend,
        centre, np.zeros(3), None,
    )  # fmt: skip
    colour = tuple(float(c) for c in colour)
    if lamp.kind == equations.SUN:
        return shading.Light(color=colour, direction=tuple(float(c) for c in direction))
    return shading.Light(color=colour, position=tuple(float(c) for c in b.transform_point(lamp.matrix, np.zeros(3))))


def _lamp_light(lamp, centre, depsgraph=None):
    data = lamp.data
    spot = {}
    if data.type == "SPOT":
        spot = {"spot_size": float(data.spot_size), "spot_blend": float(data.spot_blend)}
    described = equations.Lamp(
        equations.LAMP_TYPES[data.type], tuple(data.color), float(data.energy), _matrix(lamp, depsgraph), **spot
    )
    return _light(described, np.asarray(centre, dtype=np.float64))


def default_light(scene, depsgraph=None):
    """The light used when the scene has no lamps (see the module docstring)."""
    camera = scene.camera
    lamp = equations.default_lamp(None if camera is None else _matrix(camera, depsgraph))
    return _light(lamp, np.zeros(3))


def scene_lights(scene, centre=(0.0, 0.0, 0.0), depsgraph=None):
    """World-space engine lights for an object whose bounding box is centred at ``centre``.
    Returns (lights, used_default): the scene's lamps and those of its lamp rigs, or
    ``[default_light(scene)]`` and True when it has none."""
    found = lamps(scene) + instanced_lamps(scene, depsgraph)
    if not found:
        return [default_light(scene, depsgraph)], True
    return [_lamp_light(lamp, centre, depsgraph) for lamp in found], False


def has_positional(scene):
    """Whether any lamp of ``scene`` is positional (its light depends on where the object is)."""
    return any(lamp.data.type != "SUN" for lamp in lamps(scene) + instanced_lamps(scene))


def needs_view(settings, coat):
    """The term of an object's ``settings`` that needs a view ('Specular', or 'Coat Density' for
    fur with a ``coat``), or None: without a camera the bake refuses it and live shading says so."""
    lit = settings.k_diffuse > 0 or settings.k_specular > 0
    if settings.k_specular > 0 and any(c > 0 for c in settings.specular_color):
        return "Specular"
    if coat and lit and settings.density > 0:
        return "Coat Density"
    return None


def scene_view(scene, depsgraph=None):
    """The scene camera as the engine's view: {'eye': position} for a perspective or panoramic
    camera, {'view': direction toward the camera} for an orthographic one, or None without a camera."""
    camera = scene.camera
    if camera is None:
        return None
    m = _matrix(camera, depsgraph)
    if getattr(camera.data, "type", "PERSP") == "ORTHO":
        return {"view": tuple(_unit(m[:3, 2]))}
    return {"eye": tuple(m[:3, 3])}
