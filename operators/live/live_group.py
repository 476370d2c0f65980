# SPDX-License-Identifier: GPL-3.0-or-later
"""The scene's "Codim Shading" group, which the live modifiers of its objects share: built for the
scene's lamps (:func:`group`) and rebuilt when lamps are added, removed or change type, the only
changes that need Python, a failed rebuild said in the notes of the scene's live objects
(:func:`update_scene`); a modifier pointed at the group of the scene its object is in when its
group is another scene's (New Scene > Full Copy) or no scene's of this file (File > Append, with a
note naming the lamps Append brought in; :func:`lit_by`, :func:`_rebind`); and the drivers that
read the camera re-evaluated when the active camera changes (:func:`_check_camera`).
"""

import bpy

from ..data import codim_modifiers, ndstore, scene_data
from ..nodes import drivers, shading_nodes


def group(scene):
    """The scene's shading group, built (or rebuilt) for its current lamps."""
    tree, _ = shading_nodes.ensure_group(scene, scene_data.lamps(scene))
    return tree


def _scene_of(mod):
    """The scene whose lamps ``mod``'s group is built for, or None."""
    tree = mod.node_group
    return bpy.data.scenes.get(tree.get(ndstore.LIVE_SCENE, "")) if tree is not None else None


APPENDED_NOTE = (
    "Appended with the lamps its live shading used ({lamps}): Blender put them in scene '{scene}', whose lamps "
    "light it now; delete them if they are not wanted"
)


def _group_lamps(tree):
    """The lamp objects ``tree`` (a scene's "Codim Shading") lights with: its lamps' Object Info
    nodes, in the groups it uses (a built group never changes: kept by its session id)."""
    found = _lamps_of.get(tree.session_uid)
    if found is None:
        found, todo, seen = [], [tree], set()
        while todo:
            each = todo.pop()
            if each is None or each.session_uid in seen:
                continue
            seen.add(each.session_uid)
            for node in each.nodes:
                if node.bl_idname == "GeometryNodeGroup":
                    todo.append(node.node_tree)
                elif node.bl_idname == "GeometryNodeObjectInfo":
                    lamp = node.inputs["Object"].default_value
                    if lamp is not None and lamp.type == "LIGHT":
                        found.append(lamp)
        _lamps_of[tree.session_uid] = found
    return found


_lamps_of = {}
"""Shading group (``session_uid``) -> the lamp objects it lights with (:func:`_group_lamps`)."""


def _in_scene(obj, scene):
    return scene is not None and scene.objects.get(obj.name) == obj


def lit_by(mod):
    """The scene whose lamps ``mod``'s group lights with, or None when it is no scene's of this
    file: its lamps are not all in the scene it was built for (appended from another file with its
    group, or linked from a library)."""
    tagged = _scene_of(mod)
    if tagged is None:
        return None
    try:
        lamps = _group_lamps(mod.node_group)
        return tagged if all(_in_scene(lamp, tagged) for lamp in lamps) else None
    except ReferenceError:  # a lamp deleted since it was kept: look again
        _lamps_of.pop(mod.node_group.session_uid, None)
        return tagged if all(_in_scene(lamp, tagged) for lamp in _group_lamps(mod.node_group)) else None


def _rebind(obj, mod, scene):
    """Point ``obj``'s live modifier at ``scene``'s own group when its group is another scene's
    that ``obj`` is not in (New Scene > Full Copy) or no scene's of this file (File > Append):
    it is lit by the lamps of the scene it is in. A group left without users goes, with what only
    it used (lamps it held are then the user's). Returns whether it was rebound."""
    if mod.node_group is None or obj.library is not None or not _in_scene(obj, scene):
        return False
    scenes = lit_by(mod)
    if scenes is not None and shading_nodes.find_group(scenes) != mod.node_group:
        scenes = None  # a second group tagged with the scene's name: appended from a scene named alike
    if scenes is not None and _in_scene(obj, scenes):
        return False
    stale = mod.node_group
    if scenes is None:
        stale[ndstore.LIVE_SCENE] = ""  # no scene's: never found as one's again
        brought = sorted(lamp.name for lamp in _group_lamps(stale) if _in_scene(lamp, scene))
        if brought:  # Append put the lamps its group held into this scene, where they light everything
            names = ", ".join(f"'{name}'" for name in brought)
            obj.codim.note = APPENDED_NOTE.format(lamps=names, scene=scene.name)
    mod.node_group = group(scene)
    if stale.users == 0:
        shading_nodes.remove_unused(keep={mod.node_group, *shading_nodes.scene_trees(scene)})
    return True


def live_objects(scene):
    return [obj for obj in scene.objects if codim_modifiers.is_live(obj)]


_failed = set()
"""Names of the scenes whose last rebuild failed (their live objects' notes say why)."""


BUILD_FAILED = "Live shading could not follow the scene's lamps ({error}); it shows the light of the lamps before"


def update_scene(scene, check_content=False):
    """Rebuild ``scene``'s group when its lamps changed (with ``check_content`` also when it is not
    what this version builds: a file saved by another version). Returns whether it was rebuilt. A
    failed rebuild leaves the group as it was and says why in the note of the scene's live objects."""
    if shading_nodes.find_group(scene) is None:
        return False
    try:
        _, rebuilt = shading_nodes.ensure_group(scene, scene_data.lamps(scene), check_content=check_content)
    except shading_nodes.BuildError as error:
        _failed.add(scene.name)
        for obj in live_objects(scene):
            obj.codim.note = BUILD_FAILED.format(error=error)
        raise
    if scene.name in _failed:  # built again: the notes of the failure go
        _failed.discard(scene.name)
        for obj in live_objects(scene):
            if obj.codim.note.startswith(BUILD_FAILED.partition("(")[0]):
                obj.codim.note = ""
    return rebuilt


_cameras = {}
"""Scene (``session_uid``) -> its active camera (``session_uid``) when last seen."""


def _check_camera(scene):
    """Re-evaluate the drivers of ``scene``'s group that read its camera when the active camera is
    another one: switching it rebuilds the depsgraph's relations but does not re-evaluate a driver
    whose value (the camera's type) comes from the new camera."""
    camera = scene.camera.session_uid if scene.camera is not None else None
    if _cameras.get(scene.session_uid, camera) == camera:
        _cameras[scene.session_uid] = camera
        return
    _cameras[scene.session_uid] = camera
    for tree in shading_nodes.scene_trees(scene):
        for fcurve in tree.animation_data.drivers if tree.animation_data is not None else ():
            driver = fcurve.driver
            if any(drivers.reads_scene(v, "camera") for v in driver.variables):
                driver.type = driver.type  # marks the driver for re-evaluation
