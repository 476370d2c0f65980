# SPDX-License-Identifier: GPL-3.0-or-later
"""Live shading turned on and off. On (``Object.codim.live``, :func:`on_live_changed`), the object
gets the Geometry Nodes modifier "Codim Shading" (``MODIFIER``) last in its stack, pointed at the
group of the scene it is in, its material inputs driven by the object's settings (``settings``)
and its other inputs synced (:func:`sync`), the "Codim Shading" display material, and, for
meshes, an active ``codim_shading`` colour attribute so Solid mode shows what the modifier stores
(:func:`enable`); the View modifier's n-space light follows (:func:`_sync_view`). Off, the colours
the modifier showed are kept in the data as a bake (``shown``; through modifiers that change the
number of points, corrected until they show what Live showed; refused while a linked duplicate
would then show other colours), then the modifier goes (:func:`disable`). A modifier applied or
removed by hand turns Live off with a note (:func:`_turned_off`). A file saved with live objects
shows, re-lights and renders them without Codim.
"""

import bpy
import numpy as np

from ..data import codim_modifiers, materials, ndstore, scene_data, shown, subject
from ..nodes import settings, view_nodes
from ..view import nd_objects, view_attach, view_projection
from .live_group import _rebind, group
from .live_inputs import (
    _analytic,
    _keep_rest,
    _kept,
    _set_inputs,
    _show_attribute,
    _strands,
    inputs,
    keep_strand_tangents,
)
from .live_problems import why_not_live
from .live_stack import _remember_stack, move_last

MODIFIER = ndstore.LIVE_MODIFIER
"""The name of the live-shading modifier (a contract: scripts look for it)."""


def sync(obj, scene=None):
    """Bring ``obj``'s live modifier up to date with its settings (and its frames), or take it off
    when the object can no longer be live. Returns the modifier or None."""
    mod = codim_modifiers.live_modifier(obj)
    if mod is None:
        return None
    reason = why_not_live(obj)
    if reason is not None:
        disable(obj)
        _untick(obj)
        obj.codim.note = f"Live off: {reason}"
        return None
    if scene is not None and mod.node_group is None:  # its group was deleted: Live is still on
        mod.node_group = group(scene)
    if mod.node_group is None:
        return mod
    if scene is not None:
        _rebind(obj, mod, scene)
        if codim_modifiers.view_modifier(obj) is not None:
            view_nodes.ensure_light(scene)  # its n-D light drivers read the scene's
            view_nodes.repair_light(obj)  # appended from a file saved before they did
    changed = settings.drive(obj, mod, 2 if obj.type == "MESH" else 1, 3)
    changed = _set_inputs(mod, inputs(obj)) or changed
    if _sync_view(obj) or changed:
        obj.update_tag()
    return mod


def _sync_view(obj):
    """The View modifier's n-space light: on while ``obj`` is live and lit in n-space, with its
    material and p(k, n) of n-space. Returns whether an input changed."""
    view = codim_modifiers.view_modifier(obj)
    if view is None and codim_modifiers.live_modifier(obj) is not None and nd_objects.lit_in_own_space(obj):
        view = view_attach.attach_view(obj)
    if view is None or view.node_group is None:
        return False
    changed = settings.drive(obj, view, view_nodes.wanted_k(obj), obj.codim.ambient_dimension)
    lit = obj.codim.space == "AMBIENT" and codim_modifiers.live_modifier(obj) is not None
    return _set_inputs(view, {view_nodes.LIT: lit}) or changed


def enable(obj, scene):
    """Make ``obj`` live in ``scene`` (raises ValueError with :func:`why_not_live`'s reason)."""
    reason = why_not_live(obj)
    if reason is not None:
        raise ValueError(f"'{obj.name}' cannot be live: {reason}")
    if view_attach.attach_view(obj, scene) is not None and obj.codim.ambient_dimension > 3:
        pass  # the View modifier draws the tangents
    elif _analytic(obj):
        view_projection.write_tangents(obj)
        _keep_rest(obj.data)
    elif _strands(obj):
        keep_strand_tangents(obj)
    mod = codim_modifiers.live_modifier(obj) or obj.modifiers.new(MODIFIER, "NODES")
    mod.node_group = group(scene)
    move_last(obj)
    _remember_stack(obj)
    _show_attribute(obj)
    if not materials.has_display_material(obj):
        materials.ensure_display_material(obj)
    materials.use_standard_view(scene)
    sync(obj)
    if obj.codim.note.startswith("Live off"):
        obj.codim.note = ""
    return mod


def disable(obj):
    """Take the live modifier off ``obj`` (and the View modifier's n-space light), and the tangents
    kept for it (so re-projections stop writing them); nothing of the user's changes."""
    mod = codim_modifiers.live_modifier(obj)
    if mod is not None:
        settings.undrive(obj, mod)
        obj.modifiers.remove(mod)
        _sync_view(obj)
    _kept.pop(obj.data.session_uid, None)
    attributes = obj.data.attributes
    for name in (ndstore.TANGENT.format(0), ndstore.TANGENT.format(1), ndstore.REST):
        attribute = attributes.get(name)
        if attribute is not None:
            attributes.remove(attribute)


def _scene(context):
    return getattr(context, "scene", None) or bpy.context.scene


_toggling = False


def on_live_changed(obj, context):
    """Update callback of ``Object.codim.live``: add or remove the modifier. A refusal turns the
    toggle back off (without calling this again) and says why in the object's note."""
    global _toggling
    if _toggling:
        return
    _toggling = True
    try:
        if obj.codim.live:
            try:
                scene = _scene(context)
                enable(obj, scene)
                materials.show_attribute_colors(getattr(context, "screen", None), scene.codim.set_flat_lighting, scene)
            except ValueError as error:
                obj.codim.note = str(error)
                obj.codim.live = False
        elif _keep_shown(obj, _scene(context)):
            disable(obj)
        else:  # Live stays on: turning it off would show a linked duplicate colours not its own
            obj.codim.live = True
    finally:
        _toggling = False


def _untick(obj):
    """Turn the Live toggle off without its callback (the modifier is already gone)."""
    global _toggling
    if not obj.codim.live:
        return
    was, _toggling = _toggling, True
    try:
        obj.codim.live = False
    finally:
        _toggling = was


def _keep_shown(obj, scene):
    """Live going off: the colours the modifier shows are written into the data (``shown.keep``),
    so the object looks as it did a moment before. Where modifiers change the number of points,
    the colours written are those the modifiers then show as Live showed (:func:`_keep_through`;
    the note gives the difference when it exceeds an 8-bit level); where they cannot be kept the
    all-white attribute left for Solid mode goes and the note says why. Returns False, writing
    nothing, when a linked duplicate not shaded live would show these colours and shows others
    (:func:`_twin_refusal`): Live then stays on."""
    if not codim_modifiers.is_live(obj):
        return True
    if scene is None or obj.name not in scene.objects:
        scene = next(iter(obj.users_scene), None)
    if scene is None:
        reason = "it is in no scene, so the colours Live showed cannot be read"
    else:
        depsgraph = scene_data.depsgraph(scene)
        rgba, reason = shown.evaluated_colours(obj, depsgraph)
        refusal = _twin_refusal(obj, rgba) if rgba is not None else None
        if refusal is not None:
            obj.codim.note = refusal
            return False
        drawn = shown.drawn_colours(obj, depsgraph) if rgba is None else None
        if drawn is not None and len(drawn) != ndstore.point_count(obj.data):  # modifiers change the count
            reason = _keep_through(obj, scene)
        else:
            reason = shown.keep(obj, depsgraph)[1]
    if reason is None:
        return True
    if shown.is_placeholder(obj.data):
        obj.data.attributes.remove(obj.data.attributes[ndstore.SHADING])
    obj.codim.note = f"Live off: {reason}"
    return True


TWIN_NOTE = (
    "Live stays on: '{name}' shares its {kind} '{data}' with {names} (linked duplicates), which show other "
    "colours, and one {kind} holds one set of colours: make it single-user (Object > Relations > Make "
    "Single User > Object & Data) to turn Live off"
)


def _twin_refusal(obj, rgba):
    """Why ``obj``'s shown colours ``rgba`` cannot be written into its data: another object drawn
    with that data and not shaded live shows other colours (more than ``shown.SAME_COLOUR``
    apart), which it would show from then on. None when none does."""
    data = obj.data
    if data.users < 2:
        return None
    differ = []
    for other in bpy.data.objects:
        if other is obj or other.data != data or codim_modifiers.is_live(other):
            continue
        scene = next(iter(other.users_scene), None)
        theirs = None if scene is None else shown.drawn_colours(other, scene_data.depsgraph(scene))
        if theirs is None or theirs.shape != rgba.shape or np.abs(theirs - rgba).max() > shown.SAME_COLOUR:
            differ.append(f"'{other.name}'")
    if not differ:
        return None
    kind = obj.type.lower() if obj.type == "MESH" else "curves"
    return TWIN_NOTE.format(name=obj.name, kind=kind, data=data.name, names=", ".join(differ))


KEEP_STEPS = 6
"""Corrections of the colours kept through modifiers that change the point count (each one an
evaluation of the object)."""


def _keep_through(obj, scene):
    """Live off where ``obj``'s modifiers change its number of points: the live modifier goes and
    the data gets the colours that, carried through the modifiers, show what Live showed. Blender's
    modifiers keep the data's points first and carry attributes linearly, so the shown colours at
    those points are corrected by what the modifiers then show there (a few evaluations). Returns
    the note's reason when what they show is more than an 8-bit level from what Live showed, else
    None."""
    depsgraph = scene_data.depsgraph(scene)
    target = shown.drawn_colours(obj, depsgraph)
    data = obj.data
    count = ndstore.point_count(data)
    what = f"'{obj.name}': {subject.what_changes(obj)} the number of points ({count:,} to {len(target):,})"
    if target is None or len(target) < count:
        return f"{what}, so the colours Live shows cannot be kept on its data: apply the modifiers and bake"
    disable(obj)
    colours, worst = target[:count].copy(), None
    for _ in range(KEEP_STEPS):
        ndstore.write_attribute(data, ndstore.SHADING, np.clip(colours, 0.0, 1.0), "FLOAT_COLOR", "POINT")
        data.update_tag()
        now = shown.drawn_colours(obj, scene_data.depsgraph(scene))
        if now is None or now.shape != target.shape:
            return f"{what}, and they do not carry its colours: apply the modifiers and bake"
        residual = target - now
        worst = float(np.abs(residual).max())
        if worst <= shown.SAME_COLOUR:
            break
        colours = colours + residual[:count]
    materials.make_active(data)
    if not materials.has_display_material(obj):
        materials.ensure_display_material(obj)
    if worst <= 1.0 / 255.0:
        return None
    return (
        f"{what}: the colours kept on its data show through them {worst * 255:.1f}/255 from what Live "
        "showed (apply the modifiers and bake for the exact colours)"
    )


def start(obj, scene):
    """What the Add operators do with a new object: make it live when the scene wants new objects
    live (``Scene.codim.live_new_objects``) and it can be."""
    if scene.codim.live_new_objects and why_not_live(obj) is None:
        obj.codim.live = True


APPLIED_NOTE = (
    "Live off: its Codim Shading modifier was applied or removed, so the colours shown no longer "
    "follow the lamps; tick Live to shade it live again"
)


def _turned_off(obj):
    """Live is ticked but the modifier is gone (applied, or removed by hand): Live off, and why."""
    settings.undrive_missing(obj)
    disable(obj)
    _untick(obj)
    obj.codim.note = APPLIED_NOTE
