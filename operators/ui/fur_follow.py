# SPDX-License-Identifier: GPL-3.0-or-later
"""Fur that follows a deforming surface, as Blender's own hair does: on a surface that deforms (an
Armature, shape keys, deforming modifiers: ``subject.may_deform``) fur is grown on the rest shape
(the surface's data), the surface keeps its ``rest_position``, and the fur's first modifier,
:data:`FOLLOW_MODIFIER`, runs Blender's Deform Curves on Surface, which moves each strand with its
root's triangle found by the UV map; live shading then lights it per frame on the deformed
surface's normals. This module builds that shared group, finds and adds the modifier, and says in
the panel what the fur follows.
"""

import bpy

from ..data import ndstore

FOLLOW_MODIFIER = "Codim Follow Surface"
"""The Geometry Nodes modifier through which fur follows its deforming surface (a contract)."""
FOLLOW_GROUP = "Codim Follow Surface"


def _follow_group():
    """The shared group of :data:`FOLLOW_MODIFIER`: Blender's Deform Curves on Surface, which moves
    each strand with its root's triangle from the surface's ``rest_position`` to the surface as
    drawn (armature, shape keys, deforming modifiers), found by the curves' ``surface_uv_coordinate``
    on the surface's ``surface_uv_map``: how Blender's own hair follows a character."""
    tree = next((t for t in bpy.data.node_groups if t.get(ndstore.NODE_GROUP) == FOLLOW_GROUP and not t.library), None)
    if tree is not None:
        return tree
    tree = bpy.data.node_groups.new(FOLLOW_GROUP, "GeometryNodeTree")
    tree[ndstore.NODE_GROUP] = FOLLOW_GROUP
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    inputs, outputs = tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")
    deform = tree.nodes.new("GeometryNodeDeformCurvesOnSurface")
    inputs.location, deform.location, outputs.location = (-250, 0), (0, 0), (250, 0)
    tree.links.new(inputs.outputs[0], deform.inputs[0])
    tree.links.new(deform.outputs[0], outputs.inputs[0])
    return tree


def follows(obj):
    """The modifier through which hair ``obj`` follows its surface's deformation, or None."""
    if obj is None or obj.type != "CURVES":
        return None
    for mod in obj.modifiers:
        group = getattr(mod, "node_group", None)
        if mod.type == "NODES" and group is not None and group.get(ndstore.NODE_GROUP) == FOLLOW_GROUP:
            return mod
    return None


def no_uv_map(surface):
    """The error for a deforming ``surface`` without a UV map (Deform Curves on Surface finds roots by it)."""
    return ValueError(
        f"'{surface.name}' deforms but has no UV map: fur follows a deforming surface by its UV "
        "map (add one: UV > Unwrap), or apply its modifiers and shape keys first"
    )


def follow_surface(obj, surface):
    """Make fur ``obj`` follow ``surface`` as it deforms, as Blender's own hair does: the surface
    keeps its ``rest_position`` (``add_rest_position_attribute``) and the fur gets
    :data:`FOLLOW_MODIFIER` first in its stack. Raises ValueError when the surface has no UV map
    (Deform Curves on Surface finds roots by it)."""
    if obj.data.surface_uv_map not in surface.data.uv_layers:
        raise no_uv_map(surface)
    surface.add_rest_position_attribute = True
    mod = follows(obj) or obj.modifiers.new(FOLLOW_MODIFIER, "NODES")
    mod.node_group = _follow_group()
    obj.modifiers.move(list(obj.modifiers).index(mod), 0)
    return mod


def following_text(obj):
    """What the panel says of fur that follows its surface (None for other objects)."""
    if follows(obj) is None or obj.data.surface is None:
        return None
    return f"Follows '{obj.data.surface.name}' as it deforms (Deform Curves on Surface), lit per frame"
