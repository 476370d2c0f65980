# SPDX-License-Identifier: GPL-3.0-or-later
"""What a Blender without Codim renders right, said per object and written into the file.

A live object (its Codim Shading modifier, and a View object's node tree) is evaluated by Blender
itself: any Blender renders it right. A baked object keeps the colours of the frame it was baked
at: right on every frame unless something its light depends on changes from frame to frame (a
lamp or the camera for an object lit as drawn, the scene's Codim light, the object itself or the
surface its fur grows on; keyframes, or drivers that read the frame or something keyframed); then
only a Blender with Codim (its frame handler
re-bakes) or ``codim render`` (which bakes every frame) renders it right. A Codim object never
baked and not live has no Codim colours at all: only ``codim render`` renders it right.

Blender runs no Python from a file unless auto-run is allowed (``-y``), so a file cannot guard its
own render. Codim therefore writes what it needs into the file when it is saved, as the scene's
custom property :data:`KEY` (JSON ``{object: {"needs": "codim" | "render", "reason": text}}``),
readable by any Blender without Codim; ``codim info`` prints it and the farm jobs Codim ships
(``farm/``) read it on the worker and stop with one line naming the objects when the worker cannot
render them right.
"""

import json

import bpy
from bpy.app.handlers import persistent

from ..data import codim_modifiers, handlers, ndstore
from .bake import codim_objects

KEY = "codim_needs"
"""The scene custom property a saved file says what it needs in (absent: nothing)."""


def varies(id_data, seen=None):
    """Whether ``id_data``'s animation changes it from frame to frame: keyframes (an action), or a
    driver that reads the frame or something that varies (Codim's own drivers read the scene's
    n-D light: still unless the scene is animated)."""
    seen = set() if seen is None else seen
    animation = getattr(id_data, "animation_data", None)
    if animation is None or id_data.session_uid in seen:
        return False
    seen.add(id_data.session_uid)
    if animation.action is not None:
        return True
    for curve in animation.drivers:
        driver = curve.driver
        if driver.type == "SCRIPTED" and "frame" in driver.expression:
            return True
        targets = (target.id for variable in driver.variables for target in variable.targets)
        if any(target is not None and varies(target, seen) for target in targets):
            return True
    return False


def moves(obj):
    """Whether ``obj``, its data or a parent varies from frame to frame (:func:`varies`)."""
    while obj is not None:
        if varies(obj) or varies(obj.data):
            return True
        obj = obj.parent
    return False


def _cause(scene, obj, movers):
    """Why the light of the baked ``obj`` changes from frame to frame, or None: the scene's Codim
    light, a lamp or the camera for an object lit as drawn ('PROJECTED'; one lit in n-space sees
    the scene's n-D light and eye only), the object itself, the surface its fur grows on."""
    if varies(scene):
        return "the scene's Codim light is animated"
    if obj.codim.space == "PROJECTED" and movers:
        other = movers[0]
        if other.type == "LIGHT":
            return f"the lamp {other.name!r} is animated"
        return f"the camera {other.name!r} is animated (specular light follows the eye)"
    if moves(obj):
        return "it is animated (its transform, Codim settings or n-D view)"
    if obj.type == "CURVES" and moves(obj.codim.surface):
        return "the surface its fur grows on is animated"
    return None


def needs(scene):
    """``{object name: None | {"needs": "codim" | "render", "reason": text}}`` for every Codim object
    of ``scene``: None when a plain Blender renders it right."""
    movers = [o for o in scene.objects if o.type in {"LIGHT", "CAMERA"} and moves(o)]
    movers.sort(key=lambda o: (o.type != "LIGHT", o.name))
    found = {}
    for obj in codim_objects(scene):
        if codim_modifiers.is_live(obj):
            found[obj.name] = None
        elif ndstore.SHADING not in obj.data.attributes:
            found[obj.name] = {
                "needs": "render",
                "reason": "not baked and not live: only `codim render` gives it Codim's light",
            }
        elif (cause := _cause(scene, obj, movers)) is not None:
            found[obj.name] = {
                "needs": "codim",
                "reason": f"baked at one frame, but {cause}: a Blender without Codim renders every frame "
                "with that frame's colours",
            }
        else:
            found[obj.name] = None
    return found


def write(scene):
    """Write :data:`KEY` of ``scene`` from :func:`needs` (removed when nothing is needed)."""
    wanted = {name: need for name, need in needs(scene).items() if need}
    if wanted:
        text = json.dumps(wanted, sort_keys=True)
        if scene.get(KEY) != text:
            scene[KEY] = text
    elif KEY in scene:
        del scene[KEY]


@persistent
def _on_save(*_args):
    for scene in bpy.data.scenes:
        try:
            write(scene)
        except (AttributeError, ReferenceError, RuntimeError, TypeError):  # linked or half set up: leave it
            continue


_handlers = ((bpy.app.handlers.save_pre, _on_save),)

classes = ()


def register():
    handlers.attach(_handlers)


def unregister():
    handlers.detach(_handlers)
