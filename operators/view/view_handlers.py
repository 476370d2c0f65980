# SPDX-License-Identifier: GPL-3.0-or-later
"""The n-D View's handlers, which keep what is drawn what Codim believes through Blender's data
operations: before the depsgraph evaluates, a View modifier applied, removed or left without its
group is given back (so no driver is left invalid; also the View of the surface fur is seen
through, when a Join took that surface out of the scene); after it, points joined in are placed in
n-space, moves made in Edit Mode kept (in n-space, or as the stored points of a Codim object of
3-space), and every object drawn is remembered for the next Join; keyframes made on
``Object.codim``'s view settings or ``Scene.codim``'s n-D light move onto the View modifiers'
inputs and the scenes' properties (on updates, frame changes, saving and rendering); and a file
saved by an older version gets its View modifiers, groups and drivers brought up to date on
opening.
"""

import bpy
from bpy.app.handlers import persistent

from ..data import codim_modifiers, handlers
from ..nodes import drivers, view_nodes
from .edit_moves import keep_moved_in_3_space, place_moved
from .joins import _candidate, _seen, _take_gone, embed_joined, place_joined_parts, remember, stored_seen
from .lighting_frames import keep_frames
from .nd_objects import needs_view, view_owner
from .view_attach import _restore_view, attach_view

classes = ()


_scenes = set()
"""The scenes (``session_uid``) whose objects were all remembered: the objects of one not among them
may be unseen (New Scene > Full Copy makes them without an update Codim sees)."""


def _lost_view(obj):
    """Whether ``obj``'s View modifier or its group is gone."""
    mod = codim_modifiers.view_modifier(obj)
    return mod is None or mod.node_group is None


@persistent
def _restore_before_update(scene=None, *_args):
    """Before the depsgraph evaluates: n-D objects whose View modifier or its group is gone get it
    back (in a scene not yet seen also those this session has not seen, with their stored view)."""
    try:
        if isinstance(scene, bpy.types.Scene) and scene.session_uid not in _scenes:
            for obj in scene.objects:
                if obj.session_uid in _seen or obj.library is not None or not needs_view(obj):
                    continue
                seen = stored_seen(obj)
                if seen is not None:
                    _restore_view(obj, seen)
        for uid, seen in list(_seen.items()):
            obj = bpy.data.objects.get(seen.name)
            if obj is None or obj.session_uid != uid or not needs_view(obj) or obj.library is not None:
                continue
            if _lost_view(obj):
                _restore_view(obj, seen)
            owner = view_owner(obj)  # fur's View reads its surface's, also one joined out of the scene
            if owner != obj and _lost_view(owner) and needs_view(owner) and owner.library is None:
                owner_seen = _seen.get(owner.session_uid) or stored_seen(owner)
                if owner_seen is not None:
                    _restore_view(owner, owner_seen)
    except Exception as error:  # a handler must never break the interface
        print(f"Codim: giving an n-D object its View modifier back failed: {error}")


@persistent
def _embed_joined_on_update(scene, depsgraph):
    try:
        updated, everything, edited = [], False, set()
        gone = _take_gone(scene) if _seen else {}
        for update in depsgraph.updates:
            obj = update.id.original
            everything = everything or isinstance(obj, bpy.types.Scene)
            if isinstance(obj, (bpy.types.Mesh, bpy.types.Curves)) and update.is_updated_geometry:
                edited.add(obj.session_uid)
            if not isinstance(obj, bpy.types.Object):
                continue
            updated.append(obj)
            if update.is_updated_geometry and _candidate(obj):
                embed_joined(obj, gone)
                keep_frames(obj)
            elif update.is_updated_geometry and gone:  # an n-D object joined into another mesh
                place_joined_parts(obj, gone)
        layer = getattr(bpy.context, "view_layer", None)
        active = layer.objects.active if layer is not None else None
        editing = {o.data.session_uid for o in updated if o.mode == "EDIT" and o.data is not None}
        # the data changed, the object not in Edit Mode: points moved there? The active object first,
        # the one edited: its linked duplicates (each seen through its own view) then find none moved,
        # and none of them takes a move while the data is still edited (curves are, in Edit Mode)
        for obj in sorted(updated, key=lambda o: o != active):
            if obj.type in {"MESH", "CURVES"} and obj.data.session_uid in edited - editing:
                if needs_view(obj):
                    place_moved(obj)
                else:
                    keep_moved_in_3_space(obj)
        for obj in scene.objects if everything or scene.session_uid not in _scenes else updated:
            remember(obj)  # a selection updates the scene; a scene not yet seen may hold unseen objects
        _scenes.add(scene.session_uid)
    except Exception as error:  # a handler must never break the interface
        print(f"Codim: placing joined points in n-space failed: {error}")


_unkeyed = set()
"""Animation data already looked through and found without keys on ``codim.``: (its owner's
session id, its action's, its F-curve counts), so a frame change looks through nothing again until
keys are added. Session ids, unlike pointers, are never reused for a new object in a session."""


def _keyed_on_settings(obj, cached=True):
    anim = getattr(obj, "animation_data", None)
    if anim is None:
        return False
    lists = view_nodes.fcurve_lists(anim)
    action = getattr(anim, "action", None)
    key = (obj.session_uid, action.session_uid if action else 0, tuple(len(f) for f in lists))
    if cached and key in _unkeyed:
        return False
    keyed = any(f.data_path.startswith("codim.") for fcurves in lists for f in fcurves)
    if not keyed:
        _unkeyed.add(key)
    return keyed


def migrate_all(owners=None, cached=True):
    """Move keyframes made on ``Object.codim``'s view settings and ``Scene.codim``'s n-D light onto
    the View modifiers' inputs and the scenes' custom properties (``view_nodes.migrate_animation``)
    for ``owners`` (objects and scenes; default: all). ``cached``: skip animation data found without
    such keys before and unchanged in F-curve counts since. Returns how many F-curves moved."""
    moved = 0
    for owner in [*bpy.data.objects, *bpy.data.scenes] if owners is None else owners:
        keyed = _keyed_on_settings(owner, cached)
        if keyed:
            moved += view_nodes.migrate_animation(owner)
    return moved


@persistent
def _migrate_on_update(scene, depsgraph):
    try:
        kinds = (bpy.types.Object, bpy.types.Scene)
        updated = [u.id.original for u in depsgraph.updates if isinstance(u.id, kinds)]
        if updated:
            migrate_all(updated)
    except Exception as error:  # a handler must never break the interface
        print(f"Codim: moving n-D view keyframes onto the View modifier failed: {error}")


def _migrate_everything(cached):
    try:
        migrate_all(cached=cached)
    except Exception as error:  # never break saving, playback or rendering
        print(f"Codim: moving n-D view keyframes onto the View modifier failed: {error}")


@persistent
def _migrate_before_frame(*_args):
    _migrate_everything(cached=True)


@persistent
def _migrate_before_writing(*_args):
    """Before saving or rendering every owner is looked through: a key removed and another added
    between two looks leave the F-curve counts the cache knows."""
    _migrate_everything(cached=False)


@persistent
def _upgrade_on_load(*_args):
    """A file saved before the View modifier: its n-D objects get theirs, with their saved views;
    a View group saved by another version of Codim is replaced by this version's (its inputs kept)."""
    try:
        for obj in bpy.data.objects:
            if not needs_view(obj) or obj.library is not None:
                continue
            if codim_modifiers.view_modifier(obj) is None:
                attach_view(obj)
            elif codim_modifiers.is_view_group(codim_modifiers.view_modifier(obj).node_group):
                view_nodes.ensure(obj)
                view_nodes.repair_light(obj)
            drivers.repair_drivers(obj, f'modifiers["{view_nodes.MODIFIER}"]')
        migrate_all()
        _seen.clear()
        _scenes.clear()
        for obj in bpy.data.objects:
            remember(obj)
    except Exception as error:
        print(f"Codim: giving n-D objects their View modifier failed: {error}")


_handlers = (
    (bpy.app.handlers.depsgraph_update_pre, _restore_before_update),
    (bpy.app.handlers.depsgraph_update_post, _embed_joined_on_update),
    (bpy.app.handlers.depsgraph_update_post, _migrate_on_update),
    (bpy.app.handlers.frame_change_pre, _migrate_before_frame),
    (bpy.app.handlers.save_pre, _migrate_before_writing),
    (bpy.app.handlers.render_init, _migrate_before_writing),
    (bpy.app.handlers.load_post, _upgrade_on_load),
)


def register():
    handlers.attach(_handlers)


def unregister():
    handlers.detach(_handlers)
