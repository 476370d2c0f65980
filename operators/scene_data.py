# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading the scene's lamps and camera into the engine's lights and view, in world space.

Every lamp visible in the viewport and in renders counts; its colour times its strength, mapped to
the model's I_source as Cycles would brighten a white diffuse surface relative to a Sun of strength
1 (measured on Cycles 5.0: a point lamp of P watts at distance r lights like a Sun of strength P /
(4 pi r^2); a small area lamp facing the surface like one of P / (pi r^2)):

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

import numpy as np

from ..codim_addon import equations, shading
from ..codim_addon.numpy_builder import NumpyBuilder

DEFAULT_LIGHT = "no lamps in the scene: lit by a default white light from the upper left"
"""The note given when the default light is used."""


def _matrix(obj, depsgraph=None):
    if depsgraph is not None:
        try:
            obj = obj.evaluated_get(depsgraph)
        except (RuntimeError, ReferenceError):
            pass
    return np.array(obj.matrix_world, dtype=np.float64)


def _visible(obj):
    if obj.hide_render or obj.hide_viewport:
        return False
    try:
        return not obj.hide_get()
    except RuntimeError:  # not in the active view layer
        return True


def lamps(scene):
    """The lamp objects of ``scene`` that light a bake: every Sun, Point, Spot and Area lamp not
    hidden in the viewport or in renders."""
    return [
        o
        for o in scene.objects
        if o.type == "LIGHT" and o.data.type in {"SUN", "POINT", "SPOT", "AREA"} and _visible(o)
    ]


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
    Returns (lights, used_default): the scene's lamps, or ``[default_light(scene)]`` and True when
    it has none."""
    found = lamps(scene)
    if not found:
        return [default_light(scene, depsgraph)], True
    return [_lamp_light(lamp, centre, depsgraph) for lamp in found], False


def has_positional(scene):
    """Whether any lamp of ``scene`` is positional (its light depends on where the object is)."""
    return any(lamp.data.type != "SUN" for lamp in lamps(scene))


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
