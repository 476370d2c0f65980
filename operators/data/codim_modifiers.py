# SPDX-License-Identifier: GPL-3.0-or-later
"""Codim's own modifiers and node groups, recognised wherever they are: the live Shading modifier
and group, the n-D View modifier and group. Groups are known by the tags Codim stores on them
(``ndstore.LIVE_SCENE`` on a Shading group, ``ndstore.NODE_GROUP`` naming a View group), modifiers
by their group, whatever either is named; a modifier whose group was deleted by its name. Both the
bake and live shading ask these questions, so they are answered here once, below both."""

from . import ndstore

VIEW_GROUP_PREFIX = "Codim View"
"""The start of every View group's name and of its ``ndstore.NODE_GROUP`` tag."""


def _named(modifier, base):
    """Whether ``modifier`` is named ``base`` or ``base.001``... (Blender's numbering)."""
    name = modifier.name
    return name == base or (name.startswith(base + ".") and name[len(base) + 1 :].isdigit())


def is_shading_group(tree):
    """Whether ``tree`` is a Codim shading group (known by its scene tag, whatever it is named)."""
    return tree is not None and tree.bl_idname == "GeometryNodeTree" and ndstore.LIVE_SCENE in tree


def is_view_group(tree):
    """Whether ``tree`` is a Codim View group (known by its tag)."""
    return tree is not None and str(tree.get(ndstore.NODE_GROUP, "")).startswith(VIEW_GROUP_PREFIX)


def lost_live_modifier(modifier):
    """Whether ``modifier`` is a live modifier whose group was deleted: a Geometry Nodes modifier
    without a group, named "Codim Shading" (or "Codim Shading.001"... when a modifier of the user's
    held the name)."""
    return modifier.type == "NODES" and modifier.node_group is None and _named(modifier, ndstore.LIVE_MODIFIER)


def is_live_modifier(modifier):
    """Whether ``modifier`` is Codim's live-shading modifier, which never changes what is drawn:
    known by its group, whatever it is named."""
    return modifier.type == "NODES" and (is_shading_group(modifier.node_group) or lost_live_modifier(modifier))


def is_view_modifier(modifier):
    """Whether ``modifier`` is a Codim View modifier (known by its group; or named so, its group lost)."""
    if modifier.type != "NODES":
        return False
    if is_view_group(modifier.node_group):
        return True
    name = modifier.name
    return modifier.node_group is None and (
        name == ndstore.VIEW_MODIFIER or name.startswith(ndstore.VIEW_MODIFIER + ".")
    )


def live_modifier(obj):
    """The object's live-shading modifier, or None: the Geometry Nodes modifier whose group is a
    Codim shading group, whatever the modifier is named (a modifier of the user's named "Codim
    Shading" is not it); or, its group deleted, the first :func:`lost_live_modifier`."""
    lost = None
    for modifier in obj.modifiers:
        if modifier.type != "NODES":
            continue
        if is_shading_group(modifier.node_group):
            return modifier
        if lost is None and lost_live_modifier(modifier):
            lost = modifier
    return lost


def is_live(obj):
    """Whether ``obj`` is shaded live (a mesh or hair curves object with a live modifier)."""
    return obj is not None and obj.type in {"MESH", "CURVES"} and live_modifier(obj) is not None


def view_modifier(obj):
    """The object's View modifier, or None."""
    return next((m for m in getattr(obj, "modifiers", ()) if is_view_modifier(m)), None)
