# SPDX-License-Identifier: GPL-3.0-or-later
"""Live shading's handlers. Blender re-evaluates the live modifier itself whenever the object, its
surface, a lamp or the camera changes; after each depsgraph update these do what needs Python: the
scene's group rebuilt when its lamps changed, drivers reading the camera re-evaluated when it
switched, and each updated live object's stack order, kept strand tangents and inputs brought up to
date (Live off where its modifier was applied or removed). Camera markers are followed on frame
changes, and the live objects of a scene that changes frame for the first time are synced (a
Full Copy's, which no depsgraph update reports); a file opened has its groups rebuilt where
another version built them, their drivers repaired and its live objects synced.
"""

import bpy
from bpy.app.handlers import persistent

from ..data import codim_modifiers, handlers, ndstore
from ..nodes import drivers, shading_nodes, view_nodes
from . import live_switch
from .live_group import _cameras, _check_camera, _lamps_of, live_objects, update_scene
from .live_inputs import _analytic, _check_strand_tangents, _keep_rest, _strands, keep_strand_tangents
from .live_stack import keep_order, remember_stacks
from .live_switch import _turned_off, sync

_scenes = set()
"""The scenes (``session_uid``) whose live objects were all synced once (:func:`_sync_unseen`)."""


def _sync_unseen(scene):
    """Sync the live objects of ``scene`` the first time it changes frame: New Scene > Full Copy
    makes objects that no depsgraph update reports, bound to the group of the scene they were
    copied from, whose lamps may not be the copy's; the copy changes frame once made (read after
    the frame: Blender 4.2 crashes inside Full Copy when they are read before it)."""
    if scene.session_uid in _scenes:
        return
    _scenes.add(scene.session_uid)
    for obj in live_objects(scene):
        if obj.library is None:
            sync(obj, scene)


@persistent
def _on_depsgraph_update(scene, depsgraph):
    try:
        # read the updates first: a rebuild removes the old groups, which the updates may name
        changed = {
            u.id.original for u in depsgraph.updates if isinstance(u.id, bpy.types.Curves) and u.is_updated_geometry
        }
        objects = [u.id.original for u in depsgraph.updates if isinstance(u.id, bpy.types.Object)]
        update_scene(scene)
        _check_camera(scene)
        for obj in objects:  # e.g. a modifier added before the live one: re-check inputs
            if obj.type not in {"MESH", "CURVES"} or obj.library:
                continue  # linked objects cannot be changed here
            if codim_modifiers.is_live(obj):
                keep_order(obj)
                if _strands(obj) and not view_nodes.draws_fibre_tangents(obj):
                    _check_strand_tangents(obj, obj.data in changed)
                sync(obj, scene)
            elif obj.codim.live and not live_switch._toggling:
                _turned_off(obj)
    except Exception as error:  # a handler must never break the interface
        print(f"Codim: updating live shading failed: {error}")


@persistent
def _on_frame_change(scene, depsgraph=None):
    try:  # markers bound to cameras switch the active camera on frame changes
        _check_camera(scene)
        _sync_unseen(scene)
    except Exception as error:
        print(f"Codim: updating live shading failed: {error}")


@persistent
def _on_load(*_args):
    _cameras.clear()
    _lamps_of.clear()
    remember_stacks({obj for scene in bpy.data.scenes for obj in live_objects(scene)})
    for scene in bpy.data.scenes:
        _scenes.add(scene.session_uid)  # all synced here
        try:
            update_scene(scene, check_content=True)
            for tree in shading_nodes.scene_trees(scene):
                drivers.repair_drivers(tree)
            for obj in live_objects(scene):
                _keep_rest_of_older_file(obj)
                if obj.library is None:  # files saved before the settings drove the inputs
                    sync(obj, scene)
        except Exception as error:
            print(f"Codim: updating live shading failed: {error}")


def _keep_rest_of_older_file(obj):
    """A live Codim object of 3-space saved before the group compared points with their rest
    positions keeps its analytic tangents but no ``ndstore.REST``: its data's positions are those
    they were computed from; hair's tangents are computed again with theirs."""
    attributes = obj.data.attributes
    if obj.library is None and ndstore.REST not in attributes and ndstore.TANGENT.format(0) in attributes:
        if _analytic(obj) and codim_modifiers.view_modifier(obj) is None:
            _keep_rest(obj.data)
        elif _strands(obj) and not view_nodes.draws_fibre_tangents(obj) and obj.mode == "OBJECT":
            keep_strand_tangents(obj)


_handlers = (
    (bpy.app.handlers.depsgraph_update_post, _on_depsgraph_update),
    (bpy.app.handlers.frame_change_post, _on_frame_change),
    (bpy.app.handlers.load_post, _on_load),
)


def register():
    handlers.attach(_handlers)


def unregister():
    handlers.detach(_handlers)
