# SPDX-License-Identifier: GPL-3.0-or-later
"""The "Codim Shading" Geometry Nodes group: docs/MODEL.md's shading sum as described once in
``codim_addon.equations``, emitted as Blender's own nodes by ``node_builder``, so Blender's
compiled, multi-threaded evaluator lights what it draws (after every modifier, per object, in
every frame and render) with no Python running. The tests hold it to the numpy bake within 1/255.

Per scene two groups: "Codim Shading", the modifier's (its inputs are the object's settings,
:data:`INPUTS`), which splits the geometry into its mesh and its curves and stores on each the
colour of one "Codim Sum" group node (Fibre off and on); and "Codim Sum", the scene's: what is lit,
read from Blender (``shading_reads``: the object's space, its frame, fur's roots, the view, the
falloff centre, the lamps), and then ``equations.shade``, whose lamp terms are one "Codim Lamp Term"
group node per lamp (the shared ``equations.LAMP_TERM``, with "Codim Split" inside), in "Codim Lamps
1-8" groups of up to eight, each fed by the lamp's Object Info and plain drivers on its colour, power
and spot shape. The sum runs in the object's own space when its transform is a similarity, else in
world space: the choice is a Switch on one value at the sum's inputs, which Geometry Nodes evaluates
lazily, as it does the switches on Fibre, Specular and the coat.

:func:`ensure_group` builds a scene's groups for its lamps (``scene_data.lamps``) whenever they
change (names and types), always into new groups that replace the old ones only once complete: a
failure part-way leaves the old ones working and raises :class:`BuildError`. A group's version is
its content: :func:`stale` compares a saved group's text dump (``text.dump``) with what this
version builds, so a layout change rebuilds saved groups with no hand-kept number.
"""

import bpy

from ...codim_addon import equations
from ..data import modifier_inputs, ndstore, subject
from . import node_builder, shading_reads, sockets, text

GROUP_NAME = "Codim Shading"
SUM_NAME = "Codim Sum"
SCENE_TAG = ndstore.LIVE_SCENE
SIGNATURE_TAG = ndstore.LIVE_SIGNATURE  # see :func:`signature`


INPUTS = (
    # (name, kind, default, description)
    ("Color", "COLOR", (1.0, 0.25, 0.30, 1.0), "Base colour C of the diffuse and ambient terms"),
    ("Ambient", "FLOAT", 0.1, "Ambient coefficient k_a"),
    ("Diffuse", "FLOAT", 0.5, "Diffuse coefficient k_d"),
    ("Specular", "FLOAT", 0.0, "Specular coefficient k_s (0 skips the term)"),
    ("Shininess", "FLOAT", 20.0, "Specular exponent e"),
    ("Specular Color", "COLOR", (1.0, 1.0, 1.0, 1.0), "Colour C_s of the highlight"),
    ("Exponent", "FLOAT", 1.0, "Diffuse exponent p (eq. 5): p(k, 3) for automatic compensation"),
    ("Self-Shadowing", "BOOLEAN", True, "Surfaces lit one-sided (eq. 6a), fibres conditioned by their root (eq. 6)"),
    ("Density", "FLOAT", 0.0, "Coat density rho of fur (eq. 8); 0 turns attenuation off"),
    ("Analytic Frame", "BOOLEAN", False, "Use the tangents Codim keeps (analytic, or polyline)"),
    ("Root Normals", "INT", 0, "Fibres: 0 none, 1 stored with Codim fur, 2 sampled on the surface"),
    ("Surface", "OBJECT", None, "The surface hair grows from (for sampled root normals)"),
    ("UV Map", "STRING", "UVMap", "The surface's UV map that surface_uv_coordinate refers to"),
)

MATERIAL = {
    "Color": "C",
    "Ambient": "k_a",
    "Diffuse": "k_d",
    "Specular": "k_s",
    "Shininess": "e",
    "Specular Color": "C_s",
    "Exponent": "p",
}
"""The inputs that are the material, and MODEL.md's names for them."""


def material_of(g):
    """The material of a group's inputs ``g`` by MODEL.md's names (``equations.shade``'s ``material``)."""
    return {symbol: g[name] for name, symbol in MATERIAL.items()}


NSPACE = "n-Space"
_NSPACE = (NSPACE, "BOOLEAN", False, "Lit in n-space: keep the colour the Codim View modifier stores")

_GEOMETRY = ("Geometry", "GEOMETRY", None)
_SUM_INPUTS = (_GEOMETRY, *INPUTS, ("Fibre", "BOOLEAN", False, "Light the curves (fibres), not the mesh"))
_SUM_OUTPUTS = (("Colour", "VECTOR", (0.0, 0.0, 0.0)), ("Drawn Frames", "BOOLEAN", False))


class BuildError(RuntimeError):
    """Building a scene's shading groups failed; the groups it had are unchanged."""


def signature(scene, lamps):
    """What a scene's groups are built for: the lamps (name, type) and, without lamps, whether the
    default light follows a camera."""
    parts = [f"{lamp.name}:{lamp.data.type}" for lamp in lamps]
    if not lamps:
        parts.append(f"camera:{scene.camera is not None}")
    return "|".join(parts)


def _sum(scene, lamps):
    """The scene's "Codim Sum": what is lit, read from Blender, then ``equations.shade``."""

    def function(b, **g):
        fibre = g["Fibre"]
        M = b.output(b.node("GeometryNodeObjectInfo", transform_space="ORIGINAL"), "Transform")
        b.set(M.node.inputs["Object"], b.node("GeometryNodeSelfObject").outputs[0])
        similar, to_space, NM, length = shading_reads.space(b, M)
        with b.frame("P: the points"):
            P = b.name(
                shading_reads.in_space(b, similar, M, b.node("GeometryNodeInputPosition").outputs[0], point=True), "P"
            )
        as_data = shading_reads.as_data(b, g)
        kept = b.name(b.logical_and(g["Analytic Frame"], as_data), "kept frames")
        surface_frame = shading_reads.surface_frame(b, g, similar, M, NM, kept)
        f = b.select(fibre, shading_reads.fibre_frame(b, g, similar, M, kept), surface_frame)
        n, h = shading_reads.roots(b, g, similar, M, NM, to_space, length, P, as_data)
        v = shading_reads.view(b, scene, to_space, P)
        # each lamp's Object Info and drivers are made in the Lamps group that lights with it
        found = [lambda b, lamp=lamp: shading_reads.lamp(b, lamp) for lamp in lamps] or [
            lambda b: shading_reads.default_lamp(b, scene)
        ]
        centre = (0.0, 0.0, 0.0)
        if any(lamp.data.type != "SUN" for lamp in lamps):
            centre = shading_reads.centre(b, g["Geometry"], M)
        roots = b.logical_and(fibre, b.greater(g["Root Normals"], 0.5))
        material = {**material_of(g), "Root Normals": roots}
        colour = equations.shade(
            b,
            P=P,
            f=f,
            fibre=fibre,
            v=v,
            n=n,
            h=h,
            rho=g["Density"],
            lamps=found,
            material=material,
            to_space=to_space,
            centre=centre,
            self_shadowing=g["Self-Shadowing"],
        )
        stored_roots = b.logical_and(fibre, b.equal(g["Root Normals"], float(subject.ROOT_STORED)))
        drawn = b.logical_not(b.logical_and(as_data, b.logical_or(kept, stored_roots)))
        return {"Colour": colour, "Drawn Frames": drawn}

    return function


def _shading(sum_tree):
    """The modifier's "Codim Shading": the mesh and the curves each get the colour of the sum."""

    def function(b, **g):
        parts = b.node("GeometryNodeSeparateComponents", [(0, g["Geometry"])])
        join = b.node("GeometryNodeJoinGeometry")
        for component, fibre in (("Mesh", False), ("Curve", True)):
            with b.frame(f"{component.lower()}: shaded as {'fibres' if fibre else 'a surface'}"):
                node = b.node("GeometryNodeGroup", node_tree=sum_tree)
                node.label = f"Sum ({component.lower()})"
                geometry = b.output(parts, component)
                b.set(node.inputs["Geometry"], geometry)
                for item in INPUTS:
                    b.set(node.inputs[item[0]], g[item[0]])
                b.set(node.inputs["Fibre"], fibre)
                store = b.node("GeometryNodeStoreNamedAttribute", [(0, geometry)], data_type="FLOAT_COLOR")
                store.domain = "POINT"
                b.set(store.inputs["Name"], ndstore.SHADING)
                b.set(b.input(store, "Value"), node.outputs["Colour"])
                choice = b.node("GeometryNodeStoreNamedAttribute", [(0, store.outputs[0])], data_type="BOOLEAN")
                choice.domain = "POINT"
                b.set(choice.inputs["Name"], ndstore.DRAWN_FRAMES)
                b.set(b.input(choice, "Value"), node.outputs["Drawn Frames"])
                b.set(join.inputs[0], choice.outputs[0])
        for other in parts.outputs:
            if other.name not in {"Mesh", "Curve"} and other.enabled:
                b.set(join.inputs[0], other)
        with b.frame("lit in n-space by the Codim View modifier: its colour kept"):
            return {"Geometry": b.select(g[NSPACE], g["Geometry"], join.outputs[0])}

    return function


# ------------------------------------------------------------------------------------------------
# building, and swapping complete groups in


def _new_tree(name, tag, inputs, outputs, function, groups):
    tree = bpy.data.node_groups.new(name, "GeometryNodeTree")
    try:
        tree[node_builder.GROUP_TAG] = tag
        sockets.new_interface(tree, inputs, outputs)
        node_builder.fill(tree, inputs, outputs, function, groups)
    except BaseException:
        bpy.data.node_groups.remove(tree)
        raise
    return tree


def _build(scene, lamps):
    """A new, complete pair (Codim Shading, Codim Sum) for ``scene`` lit by ``lamps``."""
    groups = {}
    sum_tree = _new_tree(f"{SUM_NAME} ({scene.name})", SUM_NAME, _SUM_INPUTS, _SUM_OUTPUTS, _sum(scene, lamps), groups)
    try:
        tree = _new_tree(
            GROUP_NAME, GROUP_NAME, (_GEOMETRY, *INPUTS, _NSPACE), (_GEOMETRY,), _shading(sum_tree), groups
        )
    except BaseException:
        bpy.data.node_groups.remove(sum_tree)
        raise
    tree[SCENE_TAG] = scene.name
    tree[SIGNATURE_TAG] = signature(scene, lamps)
    return tree


def find_group(scene):
    """The shading group of ``scene``, or None."""
    return next(
        (t for t in bpy.data.node_groups if t.get(SCENE_TAG) == scene.name and t.bl_idname == "GeometryNodeTree"), None
    )


def scene_trees(scene):
    """``scene``'s shading group and the groups it uses (its sum, its lamps, the shared ones)."""
    found, todo = [], [find_group(scene)]
    while todo:
        tree = todo.pop()
        if tree is not None and tree not in found:
            found.append(tree)
            todo.extend(n.node_tree for n in tree.nodes if n.bl_idname == "GeometryNodeGroup")
    return found


def _sum_of(tree):
    return next((n.node_tree for n in tree.nodes if n.bl_idname == "GeometryNodeGroup"), None)


def _swap(old, new):
    """Put the complete ``new`` in the place of ``old``: every modifier using ``old`` uses ``new``
    (with the input values it held), ``old`` and its sum are removed and ``new`` takes its name."""
    old_ids, new_ids = _identifiers(old), _identifiers(new)
    for obj in bpy.data.objects:
        for mod in obj.modifiers:
            if mod.type == "NODES" and mod.node_group == old:
                values = {name: modifier_inputs.read(mod, identifier) for name, identifier in old_ids.items()}
                mod.node_group = new
                for name, value in values.items():
                    if name in new_ids and value is not None:
                        modifier_inputs.write(mod, new_ids[name], value)
    name = old.name
    bpy.data.node_groups.remove(old)
    _remove_unused(keep={new, _sum_of(new)})
    new.name = name
    sum_tree = _sum_of(new)
    if sum_tree is not None:
        sum_tree.name = f"{SUM_NAME} ({new[SCENE_TAG]})"


def _identifiers(tree):
    return {
        item.name: item.identifier
        for item in tree.interface.items_tree
        if item.item_type == "SOCKET" and item.in_out == "INPUT" and item.socket_type != "NodeSocketGeometry"
    }


def build(scene, lamps):
    """Build ``scene``'s groups for ``lamps`` and swap them in; returns the new "Codim Shading".
    Raises :class:`BuildError` (the old groups unchanged) when building fails part-way."""
    try:
        new = _build(scene, lamps)
    except Exception as error:
        raise BuildError(f"building the live shading of scene '{scene.name}' failed: {error!r}") from error
    old = next((t for t in bpy.data.node_groups if t != new and t.get(SCENE_TAG) == scene.name), None)
    if old is not None:
        _swap(old, new)
    return new


def stale(tree, scene, lamps):
    """Whether the saved ``tree`` differs from what this version builds for ``scene`` and ``lamps``
    (its text dump, so any change of layout counts). Builds a candidate, and removes it."""
    before = set(bpy.data.node_groups)
    candidate = _build(scene, lamps)
    try:
        return text.dump(candidate) != text.dump(tree)
    finally:
        bpy.data.node_groups.remove(candidate)
        _remove_unused(only=set(bpy.data.node_groups) - before)


def _remove_unused(keep=(), only=None):
    """Remove Codim's node groups that nothing uses (in ``only`` when given), but ``keep``: what a
    removed group used may become unused in turn."""
    while True:
        unused = [
            t
            for t in bpy.data.node_groups
            if t not in keep
            and (only is None or t in only)
            and t.get(node_builder.GROUP_TAG)
            and t.users == 0
            and t.library is None
        ]
        if not unused:
            return
        for tree in unused:
            bpy.data.node_groups.remove(tree)


def remove_unused(keep=()):
    """Remove Codim's node groups nothing uses any more, but ``keep``."""
    _remove_unused(keep=set(keep))


def ensure_group(scene, lamps, check_content=False):
    """The shading group of ``scene``, built (or rebuilt) when its lamps changed, and with
    ``check_content`` also when its content is not what this version builds. Returns (group,
    rebuilt)."""
    tree = find_group(scene)
    if tree is not None and tree.get(SIGNATURE_TAG) == signature(scene, lamps):
        if not check_content or not stale(tree, scene, lamps):
            return tree, False
    return build(scene, lamps), True
