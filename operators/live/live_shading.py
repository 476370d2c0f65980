# SPDX-License-Identifier: GPL-3.0-or-later
"""Live shading: ``Object.codim.live`` puts the model on what Blender draws, as a Geometry Nodes
modifier named "Codim Shading", last in the object's stack (``shading_nodes`` builds its group).

On, the object gets the modifier (its material inputs driven by the object's settings, which live
in its custom properties, ``settings``; the other inputs re-synced whenever the object changes;
pointed at the group of the scene it is in), the "Codim Shading" display material, and, for meshes,
a ``codim_shading`` colour attribute made active so Solid mode shows what the modifier stores.
While an object is drawn as its data, Codim keeps its tangents as attributes: Codim objects their
pushed-forward analytic tangents (``ndview.write_tangents``), the frames the bake uses; hair the
bake's polyline tangents (:func:`keep_strand_tangents`), recomputed whenever the depsgraph reports
its points changed (deformed by modifiers or shape keys, objects are lit with the frames of what is
drawn, as the bake does). Off, the colours the modifier showed are kept in the data as a bake
(``shown``; where modifiers change the number of points the note says why they cannot be), then the
modifier goes.
Codim n-D objects lit in n-space ('AMBIENT') are lit by their "Codim View" modifier (``view_nodes``:
the n-D light on the rotated n-D frames, stored before the user's modifiers, where the bake colours
the points too), and the live modifier's "n-Space" input keeps that colour; other objects lit in
"n-space" (3-space objects in their own coordinates) are not live, and :func:`why_not_live` says so,
as it says why any other object cannot be live. Blender re-evaluates the modifier itself whenever
the object, its surface, a lamp or the camera changes; a
``depsgraph_update_post`` handler rebuilds a scene's group when lamps are added, removed or change
type (the only changes that need Python), and a ``load_post`` handler rebuilds groups saved by an
older version. A file saved with live objects shows, re-lights and renders them without Codim.
"""

import zlib

import bpy
import numpy as np
from bpy.app.handlers import persistent

from ...codim_addon import frames
from ..data import codim_modifiers, handlers, materials, modifier_inputs, ndstore, objects, scene_data, shown, subject
from ..nodes import drivers, settings, shading_nodes, view_nodes
from ..view import ndview

MODIFIER = ndstore.LIVE_MODIFIER
"""The name of the live-shading modifier (a contract: scripts look for it)."""

AMBIENT_NOTE = (
    "lit in n-space, its own: Live lights Codim's objects there and others in the scene's 3-space; "
    "bake it (or use Auto Re-Bake), or set Lit In to 3-Space"
)


def why_not_live(obj):
    """Why ``obj`` cannot be live (a sentence for the panel), or None when it can."""
    if obj is None or obj.type not in {"MESH", "CURVES"}:
        return "Live shading lights mesh and hair curves objects"
    if obj.library is not None or obj.data.library is not None:
        return "linked from a library: make a Library Override to shade it live"
    reason = ndview.dimension_refusal(obj)
    if reason is not None:
        return reason
    if obj.codim.space == "AMBIENT" and not (ndview.needs_view(obj) or ndview.lit_in_own_space(obj)):
        return AMBIENT_NOTE
    if obj.type == "MESH" and not len(obj.data.polygons):
        return "a mesh without faces: Live shades surfaces; bake it (loose edges are lit as curves)"
    return None


def is_last(obj):
    """Whether the live modifier is the last one of the stack (what it shades is what is drawn)."""
    mod = codim_modifiers.live_modifier(obj)
    return mod is None or obj.modifiers[-1] == mod


def move_last(obj):
    mod = codim_modifiers.live_modifier(obj)
    if mod is not None and not is_last(obj):
        obj.modifiers.move(list(obj.modifiers).index(mod), len(obj.modifiers) - 1)


_stacks = {}
"""Object (``session_uid``) -> the ``persistent_uid`` of each of its modifiers when last seen."""


def _remember_stack(obj):
    _stacks[obj.session_uid] = frozenset(m.persistent_uid for m in obj.modifiers)


def keep_order(obj):
    """After the user added a modifier to the live ``obj`` (Blender adds it last, after Codim's
    Shading, where it would change what is drawn after it was lit): Codim's Shading last again, and
    its View first. A stack the user reorders without adding is left as it is (the panel says when
    Codim's Shading is not last, with the button). Returns whether it moved a modifier."""
    before = _stacks.get(obj.session_uid)
    _remember_stack(obj)
    if before is None or _stacks[obj.session_uid] <= before:
        return False
    moved = not is_last(obj)
    move_last(obj)
    view = codim_modifiers.view_modifier(obj)
    if view is not None and obj.modifiers[0] != view:
        obj.modifiers.move(list(obj.modifiers).index(view), 0)
        moved = True
    return moved


def _lit(obj):
    """What live shading lights ``obj`` as while it is drawn as its data: the bake's
    :func:`subject.subject` in 3-space, undeformed. Whether it is drawn as its data is the
    group's to decide (``shading_reads.as_data``, from the points it receives, against
    ``ndstore.REST``), never Python's from the list of modifiers."""
    return subject.subject(obj, deformed=False, space="PROJECTED")


def _analytic(obj):
    """Whether ``obj`` is lit with Codim's analytic frames while drawn as its data: a Codim curve or
    surface (deformed or generated, the group lights it with the frames of what is drawn, as the
    bake does)."""
    return _lit(obj).frames == subject.ANALYTIC


def _strands(obj):
    """Whether ``obj`` is hair, whose fibre tangents live shading keeps for while it is drawn as its data."""
    return _lit(obj).frames == subject.KEPT


def _keep_rest(data, positions=None):
    """Keep the positions the kept tangents were computed from (``ndstore.REST``), which the group
    compares with the points it receives."""
    if positions is None:
        positions = ndstore.read_positions(data)
    ndstore.write_attribute(data, ndstore.REST, positions, "FLOAT_VECTOR")


_kept = {}
"""Hair data (``session_uid``) -> CRC-32 of the positions its kept strand tangents were computed
from, or None when they could not be (positions not finite)."""


def keep_strand_tangents(obj, positions=None, crc=None):
    """Keep ``obj``'s strand tangents as the ``ndstore.TANGENT`` attribute (object space): the
    bake's polyline tangents (``frames.polyline_tangents``), so live equals the bake also on
    unevenly spaced points, where Blender's curve tangents (chord bisectors) differ by more than
    an 8-bit level. ``positions`` and their ``crc`` when the caller has them. Returns whether
    they were kept."""
    data = obj.data
    if not len(data.curves):  # hair that modifiers make (Blender's hair node groups): nothing to keep
        _kept[data.session_uid] = None
        return False
    if positions is None:
        positions = ndstore.read_positions(data)
    if crc is None:
        crc = zlib.crc32(positions)
    try:
        tangent, _ = frames.polyline_tangents(positions, objects.curve_counts(data), objects.curve_cyclic(data))
    except ValueError:  # positions not finite: Blender's curve tangents, the bake refuses
        _kept[data.session_uid] = None
        return False
    ndstore.write_attribute(data, ndstore.TANGENT.format(0), tangent[:, 0], "FLOAT_VECTOR")
    _keep_rest(data, positions)
    data.update_tag()  # 4.2 does not re-evaluate for an attribute written from a handler alone
    _kept[data.session_uid] = crc
    return True


def _check_strand_tangents(obj, data_changed):
    """Keep ``obj``'s strand tangents in step with its positions: recomputed when they changed
        (``data_changed``: the depsgraph reported its data) or were never computed in this session
        (a file just opened, an undo), in Object Mode; in Edit or Sculpt Mode a stroke would wait for
        them, so the group's polyline tangents of the drawn points stand in (it sees them off their rest
    positions) until the object is back in Object Mode."""
    uid = obj.data.session_uid
    if (uid in _kept and not data_changed) or not len(obj.data.curves):
        return
    positions = ndstore.read_positions(obj.data)
    crc = zlib.crc32(positions)
    if uid in _kept and _kept[uid] == crc:
        return
    if obj.mode == "OBJECT":
        keep_strand_tangents(obj, positions, crc)
    else:
        _kept.pop(uid, None)


def _kept_frame(obj):
    """Whether ``obj`` has tangents Codim keeps (Codim's analytic ones, hair's polyline tangents),
    which the group uses wherever the points it receives are those they were computed from
    (``ndstore.REST``; a note, not a choice: the group makes that)."""
    if _analytic(obj) or (_strands(obj) and view_nodes.draws_fibre_tangents(obj)):
        return True  # n-D fur: its View modifier stores the strands' polyline tangents
    return _strands(obj) and ndstore.TANGENT.format(0) in obj.data.attributes


def _root_normals(obj):
    """What fibres have for root normals (``subject.Subject.roots`` drawn as its data): the stored
    ones of Codim fur (exact, also for n-D fur; the group samples the surface instead wherever the
    points it receives moved), the surface sampled at ``surface_uv_coordinate`` (Blender's own
    hair), or none."""
    return _lit(obj).roots


def inputs(obj):
    """The modifier's input values for ``obj`` that are not material settings, by input name
    (``shading_nodes.INPUTS``): the material's inputs are driven by the object's custom properties
    (``settings.drive``), which are the truth."""
    values = {
        "Analytic Frame": _kept_frame(obj),
        "Root Normals": _root_normals(obj),
        "Surface": None,
        "UV Map": "UVMap",
        shading_nodes.NSPACE: obj.codim.space == "AMBIENT",
    }
    if obj.type == "CURVES":
        values["Surface"] = obj.data.surface
        values["UV Map"] = obj.data.surface_uv_map or "UVMap"
    return values


def _set_inputs(mod, values):
    """Write ``values`` into the modifier's inputs, only those that differ (each write re-evaluates
    the object). Returns whether anything changed."""
    changed = False
    for item in mod.node_group.interface.items_tree:
        if item.item_type != "SOCKET" or item.in_out != "INPUT" or item.name not in values:
            continue
        value = values[item.name]
        if item.socket_type == "NodeSocketObject":
            pass
        elif isinstance(value, tuple):
            value = [float(c) for c in value]
        elif item.socket_type == "NodeSocketBool":
            value = bool(value)
        elif item.socket_type == "NodeSocketInt":
            value = int(value)
        elif item.socket_type != "NodeSocketString":
            value = float(value)
        changed = modifier_inputs.write(mod, item.identifier, value) or changed
    return changed


def _show_attribute(obj):
    """Meshes: a ``codim_shading`` colour attribute on the data, active, so Solid mode shows the
    one the modifier stores (a bake's colours, when there are some, are kept)."""
    data = obj.data
    if obj.type != "MESH":
        return
    if ndstore.SHADING not in data.attributes:
        data.color_attributes.new(ndstore.SHADING, "FLOAT_COLOR", "POINT")
    materials.make_active(data)


def group(scene):
    """The scene's shading group, built (or rebuilt) for its current lamps."""
    tree, _ = shading_nodes.ensure_group(scene, scene_data.lamps(scene))
    return tree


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
    if view is None and codim_modifiers.live_modifier(obj) is not None and ndview.lit_in_own_space(obj):
        view = ndview.attach_view(obj)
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
    if ndview.attach_view(obj, scene) is not None and obj.codim.ambient_dimension > 3:
        pass  # the View modifier draws the tangents
    elif _analytic(obj):
        ndview.write_tangents(obj)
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


def problems(obj, scene):
    """What live shading of ``obj`` does not do as the bake would in ``scene``, as sentences for
    the panel (none for an object that is not live, or lit in n-space, where each scene's n-D light
    lights it): an object in several scenes, or linked from a library, is lit live by one scene's
    lamps (named) in all of them; lamps of collection instances light the bake, not Live; a term
    that needs a view, without a camera (the bake refuses it)."""
    mod = codim_modifiers.live_modifier(obj) if obj is not None else None
    if mod is None:
        return []
    found = []
    lamps_of = lit_by(mod) if mod.node_group is not None else scene
    lit = lamps_of or scene
    if obj.codim.space == "PROJECTED":
        if lamps_of is None:
            where = f" of '{obj.library.filepath}'" if obj.library is not None else ""
            tagged = mod.node_group.get(ndstore.LIVE_SCENE, "") or "another file"
            found.append(
                f"Live lights it with the lamps of scene '{tagged}'{where}, not of '{scene.name}': "
                "bake it here, or make it local (Object > Relations > Make Local)"
            )
        elif lamps_of != scene or len(obj.users_scene) > 1:
            others = ", ".join(f"'{s.name}'" for s in sorted(obj.users_scene, key=lambda s: s.name) if s != lamps_of)
            found.append(
                f"In scenes {others} too, Live lights it with the lamps of '{lamps_of.name}' (the camera is "
                "each scene's own): bake it there, or give each scene its own copy"
            )
    rigs = scene_data.lamp_instancers(lit)
    if rigs:
        names = ", ".join(f"'{o.name}'" for o in rigs)
        found.append(
            f"The lamps of collection instance {names} light the bake, not Live: "
            "Object > Apply > Make Instances Real to light it live"
        )
    if obj.codim.space == "AMBIENT" and subject.may_deform(obj):
        found.append(
            f"Lit in n-space from its n-D coordinates (as the bake lights it): {subject.what_changes(obj)} "
            "what is drawn, which is not lit; set Lit In to 3-Space to light what is drawn"
        )
    if scene.camera is None and obj.codim.space == "PROJECTED":
        attributes = obj.data.attributes
        coat = obj.type == "CURVES" and ndstore.ROOT_NORMAL in attributes and ndstore.COAT_DEPTH in attributes
        term = scene_data.needs_view(obj.codim, coat)
        if term is not None:
            found.append(f"{term} needs a view: add a camera (Add > Camera) or set {term} to 0")
    return found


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


def _turned_off(obj):
    """Live is ticked but the modifier is gone (applied, or removed by hand): Live off, and why."""
    settings.undrive_missing(obj)
    disable(obj)
    _untick(obj)
    obj.codim.note = APPLIED_NOTE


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
            elif obj.codim.live and not _toggling:
                _turned_off(obj)
    except Exception as error:  # a handler must never break the interface
        print(f"Codim: updating live shading failed: {error}")


@persistent
def _on_frame_change(scene, depsgraph=None):
    try:  # markers bound to cameras switch the active camera on frame changes
        _check_camera(scene)
    except Exception as error:
        print(f"Codim: updating live shading failed: {error}")


@persistent
def _on_load(*_args):
    _cameras.clear()
    _lamps_of.clear()
    _stacks.clear()
    for scene in bpy.data.scenes:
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


class CODIM_OT_live_move_last(bpy.types.Operator):
    """Move the Codim Shading modifier to the end of the stack, so it shades what Blender draws"""

    bl_idname = "codim.live_move_last"
    bl_label = "Move Codim Shading Last"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        obj = getattr(context, "active_object", None)
        return codim_modifiers.is_live(obj) and not is_last(obj)

    def execute(self, context):
        move_last(context.active_object)
        return {"FINISHED"}


_handlers = (
    (bpy.app.handlers.depsgraph_update_post, _on_depsgraph_update),
    (bpy.app.handlers.frame_change_post, _on_frame_change),
    (bpy.app.handlers.load_post, _on_load),
)

classes = (CODIM_OT_live_move_last,)

_register_classes, _unregister_classes = bpy.utils.register_classes_factory(classes)


def register():
    _register_classes()
    handlers.attach(_handlers)


def unregister():
    handlers.detach(_handlers)
    _unregister_classes()
