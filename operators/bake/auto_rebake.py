# SPDX-License-Identifier: GPL-3.0-or-later
"""Auto Re-Bake and animation: keeps baked Codim colours in step with the scene (named for the
panel's Auto Re-Bake; not live shading, ``Object.codim.live``, which is the ``live`` package).

With ``Scene.codim.auto_bake`` on, a ``depsgraph_update_post`` handler collects the objects a change
affects (a lamp or camera moved or edited: every Codim object of the scene; a Codim object moved or
its geometry changed, e.g. drawn through a turned n-D view: that object and the fur growing on
it; the scene's n-D light changed: the objects lit in n-space), and the property callbacks of
``Object.codim`` / ``Scene.codim`` do the same for settings. The changes are not baked at once:
:func:`mark_dirty` schedules a ``bpy.app.timers`` callback :data:`INTERVAL` seconds later, and
that one callback bakes everything collected meanwhile, so
dragging a lamp or a slider bakes at most once per interval and the interface stays responsive.
Objects with more than :data:`POINT_BUDGET` points are not re-baked live; their note says so.
Writing the colour attribute itself causes a depsgraph update; updates our own bakes cause are
ignored. For animation, a persistent ``frame_change_post`` handler re-bakes the animated Codim
objects on every frame, so playback, ``scene.frame_set`` and ``render(animation=True)`` show the
right colours (this does not depend on ``auto_bake`` and has no point budget: a render must be
right). Scripts and tests drive the throttle without waiting on real time through
:func:`mark_dirty`, :func:`pending`, :func:`flush` and :data:`stats`; headless Blender (the bpy
wheel, ``-b``) runs no timers at all.
"""

import contextlib

import bpy
from bpy.app.handlers import persistent

from ..data import codim_modifiers, handlers, ndstore
from . import bake, plain_render

INTERVAL = 0.1
"""Seconds between two live re-bake batches (the throttle)."""

POINT_BUDGET = 500_000
"""Objects with more points than this are skipped by the live re-bake (bake them manually)."""

TOO_LARGE = "too large for live re-bake: bake manually"
"""The note a skipped object gets."""

stats = {"batches": 0, "bakes": 0, "skipped": 0, "errors": 0, "frame_bakes": 0}
"""Counters since registration (or :func:`reset_stats`): live batches, live object bakes, objects
skipped for the point budget, failed bakes, and bakes done by the frame-change handler."""

_dirty = {}
"""Object name -> scene name, waiting for the next batch."""
_self_baked = {}
"""Objects we baked since the last depsgraph update -> whether the frame-change handler baked them.
Their geometry updates are our own; after a frame bake, so are their (animated) transforms."""
_baking = False
_suspended = 0


def looked_after(obj):
    """Whether the live re-bake looks after ``obj``: one ``codim.bake_all`` bakes (a bakeable Codim
    object, or one baked before), and not shaded live (its modifier follows the scene by itself)."""
    if obj is None or obj.type not in {"MESH", "CURVES"} or codim_modifiers.is_live(obj):
        return False
    try:
        return bake.in_bake_all(obj)
    except ReferenceError:  # a half-deleted object
        return False


def codim_objects(scene):
    """The objects of ``scene`` the live re-bake looks after: those ``codim.bake_all`` bakes, less
    those shaded live."""
    return [obj for obj in bake.codim_objects(scene) if not codim_modifiers.is_live(obj)]


def _with_fur(objects, scene):
    """``objects`` plus the fur of the scene that grows on any of them."""
    result = {obj.name: obj for obj in objects}
    surfaces = set(result)
    for obj in scene.objects:
        surface = obj.codim.surface if obj.type == "CURVES" else None
        if surface is not None and surface.name in surfaces and looked_after(obj):
            result[obj.name] = obj
    return list(result.values())


def mark_dirty(objects, scene):
    """Queue ``objects`` (of ``scene``) for the next live re-bake batch and make sure one is scheduled."""
    for obj in objects:
        _dirty[obj.name] = scene.name
    if _dirty:
        _schedule()


def pending():
    """Names of the objects waiting for the next batch, sorted."""
    return sorted(_dirty)


def clear():
    """Forget every queued object."""
    _dirty.clear()
    _self_baked.clear()


def reset_stats():
    for key in stats:
        stats[key] = 0


def _schedule():
    if not bpy.app.timers.is_registered(_tick):
        bpy.app.timers.register(_tick, first_interval=INTERVAL)


def _tick():
    flush()
    return None  # one batch per scheduling: the next change schedules the next batch


def _bake(obj, scene, depsgraph=None, frame=False):
    """Bake one object, marking the depsgraph updates it causes as our own. Returns its points or
    None when the bake failed (the reason goes to the object's note)."""
    global _baking
    _baking = True
    try:
        points = bake.bake_object(obj, scene, depsgraph=depsgraph)
    except bake.BakeError as error:
        stats["errors"] += 1
        obj.codim.note = f"re-bake failed: {error}"
        return None
    finally:
        _baking = False
        _self_baked[obj.name] = frame or _self_baked.get(obj.name, False)
    return points


def flush(scene=None):
    """Run one live re-bake batch now: bake the queued objects (only those of ``scene`` when given)
    that fit :data:`POINT_BUDGET`, note the others. Returns the names baked."""
    if scene is not None:
        names = [name for name, owner in _dirty.items() if owner == scene.name]
    else:
        names = list(_dirty)
    if not names:
        return []
    stats["batches"] += 1
    baked = []
    for name in names:
        owner = bpy.data.scenes.get(_dirty.pop(name))
        obj = bpy.data.objects.get(name)
        if owner is None or obj is None or not looked_after(obj):
            continue
        if ndstore.point_count(obj.data) > POINT_BUDGET:
            stats["skipped"] += 1
            obj.codim.note = TOO_LARGE
            continue
        if _bake(obj, owner) is not None:
            stats["bakes"] += 1
            baked.append(name)
    return baked


def animated_objects(scene):
    """The Codim objects of ``scene`` whose colours can change from frame to frame: animated
    themselves (e.g. a keyframed n-D rotation) or their fur surface, or every one when a lamp, the
    camera or the scene's Codim light is animated."""
    objects = codim_objects(scene)
    if plain_render.varies(scene) or any(plain_render.moves(o) for o in scene.objects if o.type in {"LIGHT", "CAMERA"}):
        return objects
    return [o for o in objects if plain_render.moves(o) or (o.type == "CURVES" and plain_render.moves(o.codim.surface))]


@contextlib.contextmanager
def suspended():
    """Within this block the frame-change handler bakes nothing (the command line bakes explicitly)."""
    global _suspended
    _suspended += 1
    try:
        yield
    finally:
        _suspended -= 1


_NOT_SYNCED = {"rna_type", "name", "kind", "note", "surface"}


def _sync(original, evaluated):
    """Copy the animated values of the property group ``evaluated`` into ``original``, only those
    that differ (each write runs the property's update callback, e.g. the View modifier's input)."""
    for prop in original.bl_rna.properties:
        name = prop.identifier
        if name in _NOT_SYNCED or prop.type not in {"FLOAT", "INT", "BOOLEAN", "ENUM"} or prop.is_readonly:
            continue
        old, new = getattr(original, name), getattr(evaluated, name)
        if getattr(prop, "array_length", 0):
            old, new = tuple(old), tuple(new)
        if old != new:
            setattr(original, name, new)


def sync_render_state(scene, depsgraph, objects):
    """During an animation render Blender animates only the render depsgraph's copies, not the
    original data Codim reads: copy the animated Codim settings of ``objects`` and of ``scene`` from
    the evaluated copies, so the bake sees this frame's values."""
    if depsgraph is None or depsgraph.mode != "RENDER":
        return
    _sync(scene.codim, depsgraph.scene_eval.codim)
    for obj in objects:
        _sync(obj.codim, obj.evaluated_get(depsgraph).codim)


def bake_frame(scene, depsgraph=None):
    """What the frame-change handler does: re-bake the animated Codim objects of ``scene`` (in an
    animation render, after taking this frame's animated settings from ``depsgraph``). Returns the
    names baked."""
    baked = []
    objects = animated_objects(scene)
    sync_render_state(scene, depsgraph, objects)
    for obj in objects:
        if _bake(obj, scene, depsgraph, frame=True) is not None:
            stats["frame_bakes"] += 1
            baked.append(obj.name)
            _dirty.pop(obj.name, None)
    return baked


# ----------------------------------------------------------------------------- handlers


@persistent
def _on_frame_change(scene, depsgraph=None):
    if _suspended or _baking:
        return
    bake_frame(scene, depsgraph)


@persistent
def _on_depsgraph_update(scene, depsgraph):
    if _baking:
        return
    own = dict(_self_baked)
    _self_baked.clear()
    if not scene.codim.auto_bake:
        return
    everything = False
    changed = []
    for update in depsgraph.updates:
        data = update.id.original
        if isinstance(data, bpy.types.Object):
            moved = update.is_updated_transform or update.is_updated_geometry
            if data.type in {"LIGHT", "CAMERA"}:
                everything = everything or moved
            elif moved and looked_after(data):
                if data.name in own and (own[data.name] or not update.is_updated_transform):
                    continue  # the update our own bake (or this frame's bake) caused
                changed.append(data)
        elif isinstance(data, (bpy.types.Light, bpy.types.Camera)):
            everything = True
        elif isinstance(data, bpy.types.Scene) and data == scene and _light_changed(scene):
            changed.extend(obj for obj in codim_objects(scene) if obj.codim.space == "AMBIENT")
    if everything:  # except what the frame-change handler has just baked with this very state
        mark_dirty([obj for obj in codim_objects(scene) if not own.get(obj.name)], scene)
    elif changed:
        mark_dirty(_with_fur(changed, scene), scene)


_lights = {}
"""Scene (``session_uid``) -> the n-D light it had at the last depsgraph update (its custom
properties, ``ndstore.LIGHT``, which the panel edits and keyframes play without a callback)."""


def _light_changed(scene):
    light = (tuple(scene.get(ndstore.LIGHT, ())), scene.get(ndstore.LIGHT_STRENGTH))
    before = _lights.get(scene.session_uid, light)
    _lights[scene.session_uid] = light
    return light != before


@persistent
def _on_load(*_args):
    clear()
    _lights.clear()


def _context_scene(context):
    return getattr(context, "scene", None) or bpy.context.scene


def on_setting_changed(obj, context):
    """``Object.codim`` changed (property update callback): queue ``obj`` and its fur when auto-bake is on."""
    scene = _context_scene(context)
    if scene is None or not scene.codim.auto_bake or obj.name not in scene.objects or not looked_after(obj):
        return
    mark_dirty(_with_fur([obj], scene), scene)


def on_scene_setting_changed(scene, context):
    """``Scene.codim`` changed (the n-D light): queue the objects lit in n-space when auto-bake is on."""
    if not scene.codim.auto_bake:
        return
    mark_dirty([obj for obj in codim_objects(scene) if obj.codim.space == "AMBIENT"], scene)


_handlers = (
    (bpy.app.handlers.frame_change_post, _on_frame_change),
    (bpy.app.handlers.depsgraph_update_post, _on_depsgraph_update),
    (bpy.app.handlers.load_post, _on_load),
)

classes = ()


def register():
    clear()
    reset_stats()
    handlers.attach(_handlers)


def unregister():
    handlers.detach(_handlers)
    if bpy.app.timers.is_registered(_tick):
        bpy.app.timers.unregister(_tick)
    clear()
