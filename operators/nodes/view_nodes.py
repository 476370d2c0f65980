# SPDX-License-Identifier: GPL-3.0-or-later
"""The "Codim View" modifier on an object: first in its stack, with its group for the object's n and
kind (``view_group``), so a file plays, re-lights and renders its n-D animation in any Blender, with
or without Codim. The modifier's inputs are the truth the file keeps: ``Object.codim.rotation``,
``projection`` and ``eye_distance`` read and write them (:func:`read`, :func:`write`, from
``properties``), keyframes and drivers animate them as plain modifier inputs, and the n-D light's
inputs are driven by the scene's ``ndstore.LIGHT`` custom properties (``Scene.codim.light_direction``,
:func:`drive_light`), fur's view inputs by its surface's (:func:`drive_view`). Keyframes made on
``codim.rotation`` or ``Scene.codim.light_direction`` (scripts, older files) are moved onto the
inputs and the custom properties (:func:`migrate_animation`); the points the view draws at or behind
an eye and the folds it makes are counted and said (:func:`behind_count`, :func:`folded_count`)."""

import bpy
import numpy as np

from ...codim_addon.projection import DEFAULT_DISTANCE, plane_names
from ..data import codim_modifiers, modifier_inputs, ndstore
from . import drivers, node_builder, settings, view_group
from .view_group import DEFAULT_LIGHT, EYE, FUR, ORTHOGRAPHIC, STRANDS, STRENGTH, light_name, planes
from .view_group import LIT as LIT  # the modifier's inputs by name, as view_nodes.LIT too

MODIFIER = ndstore.VIEW_MODIFIER


_identifiers = {}
"""(group pointer, content hash) -> its inputs' identifiers: a View group never changes once built."""


def identifiers(mod):
    """Input name -> identifier of the modifier's group."""
    tree = mod.node_group
    if tree is None:
        return {}
    key = (tree.as_pointer(), tree.get(node_builder.HASH_TAG))
    found = _identifiers.get(key) if key[1] is not None else None
    if found is None:
        found = {
            item.name: item.identifier
            for item in tree.interface.items_tree
            if item.item_type == "SOCKET" and item.in_out == "INPUT" and item.socket_type != "NodeSocketGeometry"
        }
        if key[1] is not None:
            _identifiers[key] = found
    return found


def read(mod, name, default=None):
    identifier = identifiers(mod).get(name)
    value = None if identifier is None else modifier_inputs.read(mod, identifier)
    return default if value is None else value


def write(mod, name, value):
    identifier = identifiers(mod).get(name)
    if identifier is not None:
        return modifier_inputs.write(mod, identifier, value)
    return False


def path(obj, name):
    """The animation path (from the object) of the View modifier's input ``name``, or None."""
    mod = codim_modifiers.view_modifier(obj)
    identifier = identifiers(mod).get(name) if mod is not None else None
    return None if identifier is None else modifier_inputs.path(mod, identifier)


def wanted_k(obj):
    """The rows of derivatives the view reads: a mesh's k, 1 for curves."""
    return 1 if obj.type == "CURVES" else int(obj.codim.manifold_dimension)


def is_fur(obj):
    """Whether ``obj`` is n-D fur for the view: curves of kind 'FUR', or curves whose data keeps
    n-D points but no derivatives (``codim_d0_*``); its group is the fur variant (``FUR``)."""
    if obj.type != "CURVES":
        return False
    return obj.codim.kind == "FUR" or ndstore.DERIVATIVE.format(0, 0) not in obj.data.attributes


def _group_kind(obj):
    if not is_fur(obj) or int(obj.codim.ambient_dimension) <= 3:
        return wanted_k(obj)
    return FUR if obj.codim.kind == "FUR" else STRANDS  # fur's strands are open, a curve's may close


def draws_fibre_tangents(obj):
    """Whether ``obj``'s View modifier draws its strands' polyline tangents and root normals
    (the fur group), so nothing needs to keep them in its data."""
    mod = codim_modifiers.view_modifier(obj)
    tree = mod.node_group if mod is not None else None
    tag = str(tree.get(node_builder.GROUP_TAG, "")) if tree is not None else ""
    return tag.endswith((f" {view_group.kind_name(FUR)}", f" {view_group.kind_name(STRANDS)}"))


def ensure(obj, values=None):
    """Give ``obj`` (a Codim n-D mesh or curves object, n > 3) its View modifier, a new one first in
    the stack, with its group for its n and k; ``values`` (name -> value) for a new one. Returns it."""
    n = int(obj.codim.ambient_dimension)
    tree = view_group.build(n, _group_kind(obj))
    mod = codim_modifiers.view_modifier(obj)
    new = mod is None
    if new:
        mod = obj.modifiers.new(MODIFIER, "NODES")
        mod.show_in_editmode = True
        mod.show_on_cage = True
    if mod.node_group != tree:
        before = identifiers(mod)
        old = {name: read(mod, name) for name in before}
        paths = {name: modifier_inputs.path(mod, identifier) for name, identifier in before.items()}
        mod.node_group = tree
        for name, value in old.items():
            if value is not None:
                write(mod, name, value)
        _retarget(obj, {paths[name]: path(obj, name) for name in paths if name in identifiers(mod)})
    for name, value in (values or {}).items():
        write(mod, name, value)
    index = list(obj.modifiers).index(mod)
    if index and new:  # a new one goes first; the user's order of an existing stack is theirs (and
        obj.modifiers.move(index, 0)  # a file plays the same without Codim, which reorders nothing)
    return mod


def _retarget(obj, moves):
    """Point ``obj``'s keyframes and drivers on the old paths of ``moves`` (old -> new) at the new ones."""
    anim = obj.animation_data
    if anim is None:
        return
    for fcurves in fcurve_lists(anim):
        for fcurve in fcurves:
            new = moves.get(fcurve.data_path)
            if new is not None and new != fcurve.data_path:
                fcurve.data_path = new


def dimension(mod, default):
    """The n whose view ``mod``'s group draws (from how many coordinate planes it turns), which is
    the object's own n unless that was set unlike its data; ``default`` for a group with none."""
    count = sum(1 for name in identifiers(mod) if name in _PLANES)
    return int(round((1 + (1 + 8 * count) ** 0.5) / 2)) if count else default


_PLANES = set(plane_names(8))


def view_values(mod, n):
    """(angles (n (n - 1) / 2,), projection 'PERSPECTIVE' or 'ORTHOGRAPHIC', eye distance) of ``mod``."""
    angles = np.array([float(read(mod, name, 0.0)) for name in plane_names(n)], dtype=np.float64)
    mode = "ORTHOGRAPHIC" if read(mod, ORTHOGRAPHIC, False) else "PERSPECTIVE"
    return angles, mode, float(read(mod, EYE, DEFAULT_DISTANCE))


# ------------------------------------------------------------------------------------------------
# drivers: the scene's n-D light, a surface's view


def ensure_light(scene):
    """The scene's n-D light as plain custom properties (``ndstore.LIGHT``, ``ndstore.LIGHT_STRENGTH``),
    which play and drive in any Blender; made with the defaults (or ``Scene.codim``'s saved values) when missing."""
    settings = scene.codim
    if ndstore.LIGHT not in scene:
        scene[ndstore.LIGHT] = [float(c) for c in ndstore.saved(settings, "light_direction", DEFAULT_LIGHT)]
        ui = scene.id_properties_ui(ndstore.LIGHT)
        ui.update(description="Codim: direction toward the n-D light (the first n components, normalised)")
    if ndstore.LIGHT_STRENGTH not in scene:
        scene[ndstore.LIGHT_STRENGTH] = float(ndstore.saved(settings, "light_intensity", 1.0))
        ui = scene.id_properties_ui(ndstore.LIGHT_STRENGTH)
        ui.update(description="Codim: intensity of the n-D light", min=0.0, soft_max=4.0)


def drive_light(obj, scene):
    """Drive ``obj``'s n-D light inputs by the n-D light of the scene being evaluated (a driver of
    the active scene, ``drivers.ACTIVE_SCENE``: an object in two scenes is lit in each by its
    own, a copied or appended one by the scene it is in); ``scene``'s light is made if missing."""
    ensure_light(scene)
    n = int(obj.codim.ambient_dimension)
    active = drivers.ACTIVE_SCENE
    for i in range(n):
        target = path(obj, light_name(i))
        if target is not None:
            drivers.plain_driver(obj, target, None, active, None, f'["{ndstore.LIGHT}"][{i}]')
    target = path(obj, STRENGTH)
    if target is not None:
        drivers.plain_driver(obj, target, None, active, None, f'["{ndstore.LIGHT_STRENGTH}"]')


def repair_light(obj):
    """Drive ``obj``'s n-D light inputs by the evaluated scene (:func:`drive_light`) where a file
    saved before drove them by a scene it names (which lit it by that scene in every other, and
    which File > Append brought along). Returns whether any was repaired."""
    anim = obj.animation_data
    target = path(obj, STRENGTH)
    fcurve = anim.drivers.find(target) if anim is not None and target is not None else None
    variables = fcurve.driver.variables if fcurve is not None else ()
    if not any(v.type == "SINGLE_PROP" and v.targets[0].id_type == "SCENE" for v in variables):
        return False
    scene = variables[0].targets[0].id
    drive_light(obj, scene if isinstance(scene, bpy.types.Scene) else bpy.context.scene)
    return True


def drive_view(fur, surface):
    """Drive fur's view inputs by its surface's, so the coat is seen through the surface's view."""
    n = int(fur.codim.ambient_dimension)
    for name in (*plane_names(n), ORTHOGRAPHIC, EYE):
        target, source = path(fur, name), path(surface, name)
        if target is not None and source is not None:
            drivers.plain_driver(fur, target, None, "OBJECT", surface, source)


# ------------------------------------------------------------------------------------------------
# keyframes and drivers made on Object.codim's view settings


def fcurve_lists(anim):
    """The F-curve collections of ``anim`` (animation data): its action's (for its slot, on
    releases with layered actions) and its drivers."""
    lists = []
    action = getattr(anim, "action", None)
    if action is not None:
        if hasattr(action, "layers") and len(getattr(action, "layers", ())):
            from bpy_extras import anim_utils

            bag = anim_utils.action_get_channelbag_for_slot(action, anim.action_slot)
            if bag is not None:
                lists.append(bag.fcurves)
        elif hasattr(action, "fcurves"):
            lists.append(action.fcurves)
    lists.append(anim.drivers)
    return lists


def _target(owner, fcurve):
    """(path, index) an F-curve on ``Object.codim``'s view (``codim.rotation[i]``, ``projection``,
    ``eye_distance``: the View modifier's input) or ``Scene.codim``'s n-D light (the scene's custom
    properties) moves to, or None."""
    if isinstance(owner, bpy.types.Scene):
        if fcurve.data_path == "codim.light_direction":
            return f'["{ndstore.LIGHT}"]', fcurve.array_index
        return (f'["{ndstore.LIGHT_STRENGTH}"]', 0) if fcurve.data_path == "codim.light_intensity" else None
    moved = settings.migrate_target(owner, fcurve)
    if moved is not None:
        return moved
    names = plane_names(int(owner.codim.ambient_dimension))
    if fcurve.data_path == "codim.rotation":
        name = names[fcurve.array_index] if fcurve.array_index < len(names) else None
    else:
        name = {"codim.projection": ORTHOGRAPHIC, "codim.eye_distance": EYE}.get(fcurve.data_path)
    target = path(owner, name) if name is not None else None
    return None if target is None else (target, 0)


def _beyond_planes(owner, fcurve):
    """Whether ``fcurve`` keys an angle of ``codim.rotation`` past the planes of the object's View
    (which has n (n - 1) / 2 of ``Object.codim.rotation``'s 28): it never moves anything."""
    if (
        fcurve.data_path != "codim.rotation"
        or isinstance(owner, bpy.types.Scene)
        or codim_modifiers.view_modifier(owner) is None
    ):
        return False
    return fcurve.array_index >= len(planes(int(owner.codim.ambient_dimension)))


def migrate_animation(owner):
    """Move keyframes and drivers on an object's n-D view settings or a scene's n-D light (which
    no Blender without Codim can play, and which would fight the modifier in Codim) onto the View
    modifier's inputs and the scene's custom properties. Returns how many F-curves moved."""
    anim = owner.animation_data
    if anim is None:
        return 0
    if isinstance(owner, bpy.types.Scene):
        ensure_light(owner)
    moved = 0
    for fcurves in fcurve_lists(anim):
        for fcurve in [f for f in fcurves if f.data_path.startswith("codim.")]:
            if _beyond_planes(owner, fcurve):  # keyframe_insert("codim.rotation") keys all 28
                fcurves.remove(fcurve)
                moved += 1
                continue
            target = _target(owner, fcurve)
            if target is None:
                continue
            existing = next((f for f in fcurves if (f.data_path, f.array_index) == target), None)
            if existing is None:
                fcurve.data_path, fcurve.array_index = target
            else:  # both were keyed: the keys join the other curve
                for point in fcurve.keyframe_points:
                    existing.keyframe_points.insert(point.co[0], point.co[1])
                fcurves.remove(fcurve)
            moved += 1
    return moved


# ------------------------------------------------------------------------------------------------
# points at or behind an eye


def folded_text(count):
    """The sentence for a view that folds a surface at ``count`` points."""
    noun = "point" if count == 1 else "points"
    return (
        f"This view folds the surface at {count:,} {noun} (no normal there): lit in 3-space by the "
        "normals Blender draws there"
    )


def behind_text(count, n, distance, eye=None):
    """The sentence for ``count`` points at or behind ``eye`` (default: an n-D eye)."""
    eye = eye or f"an eye of the {n}D view"
    noun = "point lies" if count == 1 else "points lie"
    return f"{count:,} {noun} at or behind {eye} at distance {distance:g}: increase Eye Distance"


def _flags(obj, context, name):
    """The evaluated BOOLEAN point attribute ``name`` of ``obj`` (None when it has none)."""
    depsgraph = (context or bpy.context).evaluated_depsgraph_get()
    data = obj.evaluated_get(depsgraph).data
    attribute = data.attributes.get(name) if data is not None else None
    if attribute is None:
        return None
    values = np.zeros(len(attribute.data), dtype=bool)
    attribute.data.foreach_get("value", values)
    return values


def behind_count(obj, context=None):
    """How many points the View modifier drew at the origin, at or behind an eye (0 when none)."""
    values = _flags(obj, context, ndstore.BEHIND)
    return 0 if values is None else int(np.count_nonzero(values))


def folded_count(obj, context=None):
    """At how many points the projection folds the surface: flagged folded and not at or behind
    an eye (those are drawn at the origin, their tangents zero: no fold of the surface)."""
    folded = _flags(obj, context, ndstore.FOLDED)
    if folded is None:
        return 0
    behind = _flags(obj, context, ndstore.BEHIND)
    return int(np.count_nonzero(folded if behind is None else folded & ~behind))
