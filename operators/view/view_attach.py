# SPDX-License-Identifier: GPL-3.0-or-later
"""The "Codim View" modifier (``view_nodes``) given to an object and kept with it.
:func:`attach_view` puts it first in the stack of a Codim n-D object (or of one of 3-space lit in
n-space), holding the object's view as its inputs, its n-D light driven by the scene's, fur's view
by its surface's, and keyframes on ``Object.codim``'s view moved onto it: nothing in Python runs
when the view turns, is keyed or driven, so a file plays in any Blender. :func:`mark_projected` and
:func:`reproject` keep the projection in the data too (for Edit Mode and exporters that read the
data), :func:`on_view_changed` is the view settings' update callback, and :func:`_restore_view`
gives back a View modifier that was applied, removed or left without its group, with the view last
seen.
"""

import bpy

from ...codim_addon import projection
from ..data import codim_modifiers, ndstore
from ..nodes import view_nodes
from .joins import embed_joined, remember
from .lighting_frames import keep_frames
from .nd_objects import attached_fur, lit_in_own_space, needs_view, view_owner, view_settings
from .view_projection import _view_key, _write_tangents, fur_root_normals, project_object, projected_frames


def mark_projected(obj):
    """Record that ``obj``'s data positions show its current view (for objects built already
    projected, e.g. by the Add operators), and give it its View modifier (:func:`attach_view`)."""
    obj.data[ndstore.VIEW_KEY] = _view_key(obj)
    attach_view(obj)


def _set_error(obj, message):
    obj.codim.note = message
    obj.data[ndstore.VIEW_ERROR] = message


def reproject(obj, *, fur=True):
    """Re-project ``obj`` from its n-D data and write its 3D positions into its data (and those of
    fur attached to it when ``fur``): what the View modifier draws, kept in the data (e.g. for
    Edit Mode and for exporters that read the data). Raises ValueError, leaving the object
    unchanged, when it cannot be projected; a note left by an earlier failed projection is
    cleared on success. Returns the positions written."""
    embed_joined(obj)  # points joined in 3-space first get n-D coordinates of where they are drawn
    data = obj.data
    live = ndstore.TANGENT.format(0) in data.attributes and obj.codim.kind != "FUR"
    positions, tangents = projected_frames(obj) if live else project_object(obj, with_tangents=False)
    normals = fur_root_normals(obj, positions) if obj.codim.kind == "FUR" else None
    ndstore.write_positions(data, positions)
    if live:
        _write_tangents(data, tangents)
    if normals is not None:
        ndstore.write_attribute(data, ndstore.ROOT_NORMAL, normals, kind="FLOAT_VECTOR")
    data[ndstore.VIEW_KEY] = _view_key(obj)
    if ndstore.VIEW_ERROR in data:
        if obj.codim.note == data[ndstore.VIEW_ERROR]:
            obj.codim.note = ""
        del data[ndstore.VIEW_ERROR]
    if fur:
        for other in attached_fur(obj):
            try:
                reproject(other)
            except ValueError as error:
                _set_error(other, str(error))
    return positions


def attach_view(obj, scene=None, view=None):
    """Give the Codim n-D object ``obj`` its View modifier (first in the stack), with the view it
    has (``view``: (angles, mode, distance); else an older file's saved settings, for objects made
    before the modifier existed), its n-D
    light driven by ``scene``'s (default: the first scene it is in), fur's view by its surface's,
    and keyframes on ``Object.codim``'s view moved onto the modifier. Returns the modifier, or
    None for objects without an n-D view (n > 3) or an n-space light (:func:`lit_in_own_space`)."""
    if not (needs_view(obj) or lit_in_own_space(obj)):
        return None
    values = None
    if codim_modifiers.view_modifier(obj) is None:
        angles, mode, distance = view or view_settings(obj)  # read before the modifier takes them over
        n = obj.codim.ambient_dimension
        values = dict(zip(projection.plane_names(n), (float(a) for a in angles)))
        values.update({view_nodes.ORTHOGRAPHIC: mode == "ORTHOGRAPHIC", view_nodes.EYE: distance})
    mod = view_nodes.ensure(obj, values)
    if scene is None:
        scene = obj.users_scene[0] if obj.users_scene else bpy.context.scene
    view_nodes.drive_light(obj, scene)
    keep_frames(obj)
    owner = view_owner(obj)
    if owner is not obj and needs_view(owner):
        attach_view(owner, scene)
        view_nodes.drive_view(obj, owner)
    view_nodes.migrate_animation(obj)
    remember(obj)
    return mod


def on_view_changed(obj, context=None):
    """Update callback of the view settings: the View modifier redraws the object by itself; an
    object made before it existed gets it now. Never raises into Blender."""
    try:
        if needs_view(obj) and codim_modifiers.view_modifier(obj) is None:
            attach_view(obj, getattr(context, "scene", None))
    except Exception as error:  # an update callback must not raise into Blender
        try:
            obj.codim.note = f"Could not set up the n-D view: {error}"
        except Exception:
            pass


VIEW_RESTORED = (
    "'{name}': its Codim View modifier was {what}, which draws its {n}-D data: Codim gave it back with its view"
)


def _restore_view(obj, seen):
    """Give ``obj`` back the View modifier it lost (applied or removed) or the group its modifier
    lost, with the view ``seen`` last. Returns whether anything was done."""
    mod = codim_modifiers.view_modifier(obj)
    if mod is not None and mod.node_group is not None:
        return False
    values = dict(zip(projection.plane_names(seen.n), (float(a) for a in seen.view[0])))
    values.update({view_nodes.ORTHOGRAPHIC: seen.view[1] == "ORTHOGRAPHIC", view_nodes.EYE: seen.view[2]})
    if mod is None:
        data = obj.data
        applied = ndstore.point_count(data) == seen.count and ndstore.BEHIND in data.attributes
        for name in (ndstore.BEHIND, ndstore.FOLDED):  # what the modifier stored, applied into the data
            if name in data.attributes:
                data.attributes.remove(data.attributes[name])
        attach_view(obj, view=seen.view)
        if applied:  # the data now shows the view it was applied with
            data[ndstore.VIEW_KEY] = _view_key(obj)
        obj.codim.note = VIEW_RESTORED.format(name=obj.name, what="applied" if applied else "removed", n=seen.n)
    else:
        view_nodes.ensure(obj, values)
        view_nodes.drive_light(obj, obj.users_scene[0] if obj.users_scene else bpy.context.scene)
        keep_frames(obj)
    return True
