# SPDX-License-Identifier: GPL-3.0-or-later
"""What a bake checks and repairs before it writes: scenes a user makes without thinking
twice get a right bake or one clear refusal that changes nothing.

Refused (:func:`refusal` returns the sentence the bake raises as its error): an object linked from
a library (its data cannot be saved in this file: make a Library Override), a Codim object whose k
or n no longer match the data Codim made (``ndstore.stored_dimension``), a Codim surface whose faces
were deleted, a mesh of loose vertices only, and a transform whose scale is zero or too flat for
float32 beside the object's size (``codim_addon.transforms``). Linked duplicates share one mesh,
which can hold one bake: :func:`shared_refusal` refuses them unless every one of them not shaded
live would get the same colours. Repaired: an object whose mesh is linked (a library override keeps
its mesh in the library) gets a local copy of it to hold the colours (:func:`make_data_local`, which
says so), and Bake pressed in Edit Mode leaves it for Object Mode while it bakes (:func:`object_mode`)
so it bakes what the user sees and the colours are not overwritten when Edit Mode ends. Meshes of
loose edges are lit as curves (k = 1), in ``bake``. None of these functions raises: they return
messages; ``bake`` owns :class:`bake.BakeError`.
"""

import contextlib

import bpy
import numpy as np

from ...codim_addon import transforms
from ..data import codim_modifiers, shown
from ..view import nd_objects

SAME_COLOUR = shown.SAME_COLOUR
"""Linked duplicates may share one bake when their colours differ by less than half an 8-bit level."""


def _library_name(idblock):
    library = idblock.library
    return bpy.path.basename(library.filepath) or library.name


def _transform_refusal(obj):
    matrix = np.array(obj.matrix_world, dtype=np.float64)
    corners = np.array([tuple(c) for c in obj.bound_box], dtype=np.float64)
    size = float(np.ptp(corners, axis=0).max()) if np.isfinite(corners).all() else 0.0
    reason = transforms.scale_problem(matrix[:3, :3], size, matrix[:3, 3])
    if reason is None:
        return None
    return f"'{obj.name}': {reason}: give it a non-zero scale (Object > Transform > Scale) before baking"


def refusal(obj):
    """Why ``obj`` (a mesh or hair curves object) cannot be baked as it is, as one sentence naming
    it once, or None. Reads only settings, counts and its matrix."""
    if obj.library is not None:
        return (
            f"'{obj.name}' is linked from the library '{_library_name(obj)}', so its colours cannot be saved "
            "in this file: make a Library Override (Object > Library Override > Make) and bake that"
        )
    reason = nd_objects.dimension_refusal(obj)
    if reason is not None:
        return reason
    if obj.type == "MESH" and not len(obj.data.polygons) and not len(obj.data.edges):
        return (
            f"'{obj.name}' has only loose vertices (no edges or faces): there is no curve or surface to "
            "light; give it edges or faces"
        )
    return _transform_refusal(obj)


def edges(mesh):
    """The (E, 2) vertex indices of ``mesh``'s edges."""
    pairs = np.empty(len(mesh.edges) * 2, dtype=np.int32)
    mesh.edges.foreach_get("vertices", pairs)
    return pairs.reshape(-1, 2)


# ------------------------------------------------------------------------------------------------
# linked duplicates


def sharers(obj, scene):
    """The other objects of ``scene`` drawn with ``obj``'s data and not shaded live (live ones
    shade themselves and never show the baked attribute)."""
    if obj.data.users < 2:
        return []
    return [o for o in scene.objects if o is not obj and o.data == obj.data and not codim_modifiers.is_live(o)]


def shared_refusal(obj, rgba, others):
    """``others`` [(object, colours)] drawn with ``obj``'s data: a refusal naming them unless all
    colours agree with ``rgba`` to :data:`SAME_COLOUR`, else None."""
    differ = [
        o
        for o, colours in others
        if colours.shape != rgba.shape or not np.allclose(colours, rgba, rtol=0.0, atol=SAME_COLOUR)
    ]
    if not differ:
        return None
    names = ", ".join(f"'{o.name}'" for o in differ)
    return (
        f"'{obj.name}' shares its {obj.type.lower()} '{obj.data.name}' with {names} (linked duplicates), "
        f"and they are lit differently: one {obj.type.lower()} data-block holds one bake. Turn on Live "
        "shading for them (each is then lit where it stands), or make them single-user (Object > "
        "Relations > Make Single User > Object & Data) and bake again"
    )


# ------------------------------------------------------------------------------------------------
# repairs


def make_data_local(obj):
    """When ``obj`` is local but its data is linked from a library (as after Make Library Override,
    which keeps the mesh in the library), give it a local copy of the data, so the colours are
    saved with this file. Returns the message for the user, or None when nothing was needed."""
    data = obj.data
    if obj.library is not None or data.library is None:
        return None
    library = _library_name(data)
    copy = data.copy()
    obj.data = copy
    return (
        f"'{obj.name}': its {obj.type.lower()} '{data.name}' is linked from '{library}', which cannot hold the "
        f"colours: the bake gave it a local copy, '{copy.name}' (edits of it in the library no longer reach "
        "this object)"
    )


@contextlib.contextmanager
def object_mode(context):
    """Within this block the objects in Edit Mode are in Object Mode, their edits written to their
    data (what the user sees is what is baked); afterwards Edit Mode comes back, reading the data
    with its new colours. Outside Edit Mode it does nothing."""
    mode = getattr(context, "mode", "OBJECT")
    editing = mode.startswith("EDIT") and getattr(context, "active_object", None) is not None
    if editing:
        bpy.ops.object.mode_set(mode="OBJECT")
    try:
        yield
    finally:
        if editing:
            bpy.ops.object.mode_set(mode="EDIT")
