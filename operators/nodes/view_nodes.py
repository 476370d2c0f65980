# SPDX-License-Identifier: GPL-3.0-or-later
"""The "Codim View" modifier: the n-D view (and the n-space light) of a Codim n-D object as
Geometry Nodes, first in its stack, so a file plays, re-lights and renders its n-D animation in any
Blender, with or without Codim. Its group ("Codim View 4D surface", "... curve", "... fur"; one per
n and kind, shared, known by its content hash) is ``codim_addon.nd_equations`` emitted by
``node_builder``: it reads the stored n-D points and derivatives (``codim_p{i}``, ``codim_d{j}_{i}``),
rotates them by the modifier's angles (one input per coordinate plane, ``projection.plane_names(n)``),
projects them (perspective with the eye distance, or orthographic) to the positions Blender draws,
keeps the pushed-forward tangents as ``ndstore.TANGENT`` (a curve's unit) for live shading in
3-space and flags points at or behind an eye (``ndstore.BEHIND``; they are drawn at the origin,
never NaN). n-D fur keeps its n-D points but no derivatives: its group ("fur") stores the bake's
polyline tangents of the projected strands and each strand's root normal, its stored n-D root
tangent plane pushed forward (``nd_equations.fur_view``), which live shading's conditioning and
coat read, and lights fibres in n-space by the polyline tangents of the rotated n-D strands; in the
viewport it draws the strands as the polylines they are lit as (not Catmull-Rom curves, which
Blender evaluates at 12 points a segment after every turn). With "Lit in n-Space" on it also stores
``codim_shading``: MODEL.md's sum in n-space with the n-D light.

The modifier's inputs are the truth the file keeps: ``Object.codim.rotation``, ``projection`` and
``eye_distance`` read and write them (``properties``), keyframes and drivers animate them as plain
modifier inputs, and the n-D light's inputs are driven by the scene's ``ndstore.LIGHT`` custom
properties (``Scene.codim.light_direction``), fur's view inputs by its surface's. Keyframes made on
``codim.rotation`` or ``Scene.codim.light_direction`` (scripts, older files) are moved onto the
inputs and the custom properties (:func:`migrate_animation`).
"""

import contextlib

import bpy
import numpy as np

from ...codim_addon import equations, nd_equations
from ...codim_addon.projection import AXIS_LETTERS, DEFAULT_DISTANCE, plane_names
from ..data import codim_modifiers, modifier_inputs, ndstore
from . import node_builder, settings, shading_nodes

MODIFIER = ndstore.VIEW_MODIFIER
DEFAULT_LIGHT = (0.7, 0.6, 0.38, 0.0, 0.0, 0.0, 0.0, 0.0)
"""``Scene.codim.light_direction``'s default: the light of the paper's Illustration 1."""

_GEOMETRY = ("Geometry", "GEOMETRY", None)
_ANGLE = {"subtype": "ANGLE", "min_value": -3.4028234663852886e38}
_ANY = {"min_value": -3.4028234663852886e38}
MATERIAL = tuple(shading_nodes.MATERIAL)
"""The live modifier's inputs that the n-space light takes too (``shading_nodes.INPUTS``)."""

ORTHOGRAPHIC, EYE, LIT, STRENGTH = "Orthographic", "Eye Distance", "Lit in n-Space", "Light Strength"
SELF_SHADOWING = "Self-Shadowing"


def light_name(i):
    return f"Light {AXIS_LETTERS[i]}"


def planes(n):
    """The names of the view's angle inputs: ``projection.plane_names(n)``; none for n = 3, where
    Blender's own rotation turns the object."""
    return plane_names(n) if n > 3 else []


def inputs(n):
    """The group's inputs for n-space: the angles, the projection, the n-D light, the material."""
    angles = [(name, "FLOAT", 0.0, f"Rotation angle in the {name} plane of {n}-space", _ANGLE) for name in planes(n)]
    toward = "of the direction toward the n-D light"
    light = [
        (light_name(i), "FLOAT", DEFAULT_LIGHT[i], f"Component {AXIS_LETTERS[i]} {toward}", _ANY) for i in range(n)
    ]
    material = [item for item in shading_nodes.INPUTS if item[0] in MATERIAL or (n == 3 and item[0] == SELF_SHADOWING)]
    return (
        _GEOMETRY,
        *angles,
        (ORTHOGRAPHIC, "BOOLEAN", False, "Drop each extra axis instead of projecting it through an eye"),
        (EYE, "FLOAT", DEFAULT_DISTANCE, "Distance of the n-D eye along each extra axis", {"min_value": 0.01}),
        (LIT, "BOOLEAN", False, "Store MODEL.md's sum in n-space, lit by the n-D light, as codim_shading"),
        *light,
        (STRENGTH, "FLOAT", 1.0, "Intensity I_source of the n-D light"),
        *material,
    )


FUR, STRANDS = "fur", "strands"
"""The kind of the group of n-D fur: strands with n-D points and no derivatives (``fur_view``)."""


def _kind_name(k):
    return {1: "curve", 2: "surface", FUR: FUR, STRANDS: "curve without derivatives"}.get(k, f"k = {k}")


def group_name(n, k):
    return f"{codim_modifiers.VIEW_GROUP_PREFIX} {n}D {_kind_name(k)}"


def _read(b, n, k):
    """The stored n-D point x and, for a k-manifold, its derivatives; for fur its strand's n-D root
    tangent plane (CURVE domain, read on the points)."""
    with b.frame("the stored n-D point and derivatives"):
        x = [b.name(b.attribute(ndstore.POSITION.format(i), "FLOAT"), f"x_{i + 1}") for i in range(n)]
        rows, name = (2, ndstore.ROOT_FRAME) if k in (FUR, STRANDS) else (k, ndstore.DERIVATIVE)
        rows = [[b.attribute(name.format(j, i), "FLOAT") for i in range(n)] for j in range(rows)]
    return x, rows


def _function(n, k):
    def function(b, **g):
        if k in (FUR, STRANDS):
            return _strands_function(b, n, k, g)
        x, rows = _read(b, n, k)
        angles = [g[name] for name in planes(n)]
        rx, rd, point, tangents, behind = nd_equations.view(
            b, x=x, derivatives=rows, angles=angles, orthographic=g[ORTHOGRAPHIC], d=g[EYE]
        )
        drawn = _draw(b, g["Geometry"], n, point, behind)
        geometry = _for_3_space(b, drawn, n, k, tangents)
        return {"Geometry": b.select(g[LIT], geometry, _lit(b, drawn, n, k, g, rx, rd))}

    return function


def _strands_function(b, n, k, g):
    """The view of n-D strands without derivatives (fur, or curves): lit in n-space, what
    :func:`nd_equations.strand_view` gives; else what lighting in 3-space reads. Each is built on
    a geometry of its own, so what one captures is never kept for the other."""
    x, rows = _read(b, n, k)
    orthographic, d = g[ORTHOGRAPHIC], g[EYE]
    angles = [g[name] for name in planes(n)]
    closable = k == STRANDS
    b.geometry = g["Geometry"]  # where the strands' neighbours are captured
    with b.frame("lit in n-space: the strands' view"):
        rx, rd, point, behind = nd_equations.strand_view(
            b, x=x, angles=angles, orthographic=orthographic, d=d, closable=closable
        )
    lit = _lit(b, _draw(b, b.geometry, n, point, behind), n, k, g, rx, rd)
    with b.frame("fur or curves: what the data keeps"):
        fur = b.name(b.exists(ndstore.ROOT_NORMAL), "fur")
        stored = [b.name(c, "n_stored") for c in b.separate(b.attribute(ndstore.ROOT_NORMAL))]
        kept = (stored, b.exists(ndstore.ROOT_FRAME.format(0, 0)))
    b.geometry = g["Geometry"]
    _, _, point, tangents, normal, behind = nd_equations.fur_view(
        b, x=x, root_frame=rows, angles=angles, orthographic=orthographic, d=d, fur=fur, stored_normal=kept,
        closable=closable,
    )  # fmt: skip
    geometry = _for_3_space(b, _draw(b, b.geometry, n, point, behind), n, k, tangents, normal)
    geometry = b.select(g[LIT], geometry, lit)
    return {"Geometry": _polylines(b, geometry) if k == FUR else geometry}


def _polylines(b, geometry):
    """In the viewport, fur's strands drawn as the polylines they are lit as (``frames.polyline_tangents``),
    not as Blender's default Catmull-Rom curves: those Blender evaluates at 12 points a segment after
    every turn (on 1,000,000 strands of 3 points, 25,000,000 points: most of a live turn). Codim's
    fur is straight in n-space, and so in 3-space (a projection keeps lines), where both draw the
    same line. A render keeps the curves' own type; curves without derivatives keep it always."""
    with b.frame("in the viewport: drawn as polylines"):
        poly = b.node("GeometryNodeCurveSplineType", [("Curve", geometry)], spline_type="POLY")
        viewport = b.node("GeometryNodeIsViewport").outputs[0]
        return b.select(viewport, geometry, poly.outputs[0])


def _draw(b, geometry, n, point, behind):
    """``geometry`` drawn at the 3-space points (n > 3; in 3-space the object is drawn as its
    data), with the points at or behind an eye flagged."""
    with b.frame("what Blender draws: P") if n > 3 else contextlib.nullcontext():
        if n > 3:
            node = b.node("GeometryNodeSetPosition", [("Geometry", geometry)])
            b.set(node.inputs["Position"], b.combine(*point))
            geometry = node.outputs[0]
        if behind is not False:
            geometry = _store(b, geometry, ndstore.BEHIND, behind, "BOOLEAN")
    return geometry


def _for_3_space(b, geometry, n, k, tangents, normal=None):
    """What live shading in 3-space reads (not evaluated while the object is lit in n-space): the
    tangents (a fibre's unit, as ``view_projection._write_tangents`` keeps it), root normals, folds."""
    if n <= 3:
        return geometry
    with b.frame("for the light in 3-space: the tangents, root normals, folds"):
        for j, t in enumerate(tangents):
            t = b.combine(*t)
            if k in (1, FUR, STRANDS):
                t = b.unit(t)
            geometry = _store(b, geometry, ndstore.TANGENT.format(j), t, "FLOAT_VECTOR")
        if normal is not None:
            geometry = _store(b, geometry, ndstore.ROOT_NORMAL, b.combine(*normal), "FLOAT_VECTOR")
        if k == 2:
            geometry = _store(b, geometry, ndstore.FOLDED, _folded(b, tangents), "BOOLEAN")
        geometry = _store(b, geometry, ndstore.REST, b.node("GeometryNodeInputPosition").outputs[0], "FLOAT_VECTOR")
    return geometry


def _lit(b, geometry, n, k, g, rx, rd):
    """``geometry`` with MODEL.md's sum in n-space (``codim_shading``) of the rotated point ``rx``
    and its rotated derivatives (or strand tangent) ``rd``."""
    frame = nd_equations.orthonormal(b, rd)
    v = nd_equations.view_direction(b, rx, g[ORTHOGRAPHIC], g[EYE])
    material = shading_nodes.material_of(g)
    light = _light(b, [g[light_name(i)] for i in range(n)])
    intensity = g[STRENGTH]
    if (n, k) == (3, 2):  # a surface of codimension 1 shadows itself, as the bake lights it
        intensity = b.mul(intensity, _one_sided(b, frame, light, g[SELF_SHADOWING]))
    colour = nd_equations.shade(b, frame=frame, v=v, light=light, intensity=intensity, material=material)
    with b.frame("lit in n-space: codim_shading"):
        return _store(b, geometry, ndstore.SHADING, colour, "FLOAT_COLOR")


def _light(b, light):
    """The n-D light's direction divided by its largest component (``nd_equations.shade`` makes it
    unit): so components near 1e20, whose squares overflow float32, light as the bake's unit
    vector in float64 does (a zero light stays zero)."""
    with b.frame("l / max |l_i|: the light's squares finite in float32"):
        largest = b.absolute(light[0])
        for c in light[1:]:
            largest = b.maximum(largest, b.absolute(c))
        largest = b.name(largest, "max |l_i|")
        return [b.div(c, b.select(b.greater(largest, 0.0), 1.0, largest)) for c in light]


def _folded(b, tangents):
    """Where the projection folds the surface: its pushed-forward tangents (nearly) dependent, so it
    has no normal there (``frames.FOLD``, MODEL.md eq. 6b: lit in 3-space by its drawn normal)."""
    with b.frame("where the projection folds the surface: |t_0 x t_1| <= 1e-4 max(|t_0|, |t_1|)^2"):
        _, _, folded = equations.fold(b, b.combine(*tangents[0]), b.combine(*tangents[1]))
        return folded


def _one_sided(b, frame, light, self_shadowing):
    """w = [n . l > 0] with Self-Shadowing on (eq. 6a), n the unit normal of the tangent rows
    turned to the side of Blender's vertex normal (which follows the face winding: outward on a
    closed surface, as ``gather.outward`` turns the bake's); else 1."""
    with b.frame("eq. 6a: a closed surface lit on its outward side"):
        normal = b.unit(b.cross(b.combine(*frame[0]), b.combine(*frame[1])))
        vertex = b.node("GeometryNodeInputNormal").outputs[0]
        outward = b.select(b.greater(0.0, b.dot(normal, vertex)), normal, b.vscale(normal, -1.0))
        lit = equations.one_sided(b, b.dot(outward, b.unit(b.combine(*light))))
        return b.name(b.select(self_shadowing, 1.0, lit), "w")


def _store(b, geometry, name, value, kind):
    node = b.node("GeometryNodeStoreNamedAttribute", [(0, geometry)], data_type=kind, domain="POINT")
    b.set(node.inputs["Name"], name)
    b.set(b.input(node, "Value"), value)
    return node.outputs[0]


def description(n, k):
    """The described group of the view of a k-manifold in n-space (an ``equations.Group``);
    k = ``FUR`` for n-D fur."""
    return equations.Group(
        group_name(n, k),
        inputs=inputs(n),
        outputs=(_GEOMETRY,),
        function=_function(n, k),
        description=f"The n-D view of a {_kind_name(k)} in {n}-space, and its light in n-space (MODEL.md)",
    )


def view_group(n, k):
    """The node group of the view of a k-manifold (or ``FUR``) in n-space, built once (or found)."""
    return node_builder.build_group(description(n, k), {})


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
    return tag.endswith((f" {_kind_name(FUR)}", f" {_kind_name(STRANDS)}"))


def ensure(obj, values=None):
    """Give ``obj`` (a Codim n-D mesh or curves object, n > 3) its View modifier, a new one first in
    the stack, with its group for its n and k; ``values`` (name -> value) for a new one. Returns it."""
    n = int(obj.codim.ambient_dimension)
    tree = view_group(n, _group_kind(obj))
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
    the active scene, ``node_builder.ACTIVE_SCENE``: an object in two scenes is lit in each by its
    own, a copied or appended one by the scene it is in); ``scene``'s light is made if missing."""
    ensure_light(scene)
    n = int(obj.codim.ambient_dimension)
    active = node_builder.ACTIVE_SCENE
    for i in range(n):
        target = path(obj, light_name(i))
        if target is not None:
            node_builder.plain_driver(obj, target, None, active, None, f'["{ndstore.LIGHT}"][{i}]')
    target = path(obj, STRENGTH)
    if target is not None:
        node_builder.plain_driver(obj, target, None, active, None, f'["{ndstore.LIGHT_STRENGTH}"]')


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
            node_builder.plain_driver(fur, target, None, "OBJECT", surface, source)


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
