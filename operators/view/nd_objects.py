# SPDX-License-Identifier: GPL-3.0-or-later
"""Which objects the n-D View draws and the view each is seen through. A Codim mesh or curves object
whose k and n are its data's is drawn by its View modifier when n > 3 (:func:`needs_view`), or, of
3-space, lit by the n-D light in its own space (:func:`lit_in_own_space`); :func:`dimension_refusal`
says why a k or n set otherwise does not describe the data. The view lives per object
(``Object.codim.rotation``, ``projection``, ``eye_distance``), not per scene: objects of different
n share no space, once in 3-space Blender's own transforms place them, and per-object settings
animate with ordinary keyframes and drivers; fur on a surface is seen through its surface's view
(:func:`view_owner`), so a coat stays on its surface.
"""

import bpy
import numpy as np

from ...codim_addon import projection
from ..data import ndstore


def view_owner(obj):
    """The object whose view settings ``obj`` is seen through: its surface for fur attached to a
    surface, else the object itself."""
    settings = obj.codim
    if settings.kind == "FUR" and settings.surface is not None:
        return settings.surface
    return obj


def view_settings(obj):
    """(angles (n (n - 1) / 2,) in ``projection.planes(n)`` order, mode, eye distance) of the view
    ``obj`` is seen through, n = its ambient dimension."""
    n = obj.codim.ambient_dimension
    settings = view_owner(obj).codim
    count = n * (n - 1) // 2
    angles = np.array(settings.rotation[:count], dtype=np.float64)
    return angles, settings.projection, float(settings.eye_distance)


def view_rotation(obj):
    """The n x n rotation matrix of ``obj``'s view (identity for n <= 3, where Blender's own
    rotation applies). Points x of the object are seen at R x."""
    n = obj.codim.ambient_dimension
    if n <= 3:
        return np.eye(n)
    angles, _, _ = view_settings(obj)
    return projection.rotation_matrix(n, angles)


def attached_fur(surface):
    """Fur objects whose ``Object.codim.surface`` is ``surface`` and that keep n-D data."""
    return [
        o
        for o in bpy.data.objects
        if o is not surface
        and o.codim.kind == "FUR"
        and o.codim.surface == surface
        and o.type == "CURVES"
        and ndstore.has_nd(o.data, o.codim.ambient_dimension)
    ]


def needs_view(obj):
    """Whether ``obj`` is a Codim n-D object (n > 3) that the View modifier draws."""
    return describes_data(obj) and obj.codim.ambient_dimension > 3


def describes_data(obj):
    """Whether ``obj`` is a Codim mesh or curves object whose k and n are its data's: one whose
    Ambient or Manifold Dimension was set otherwise (the bake refuses it) is drawn as it was."""
    if obj is None or obj.type not in {"MESH", "CURVES"} or obj.library is not None:
        return False
    settings = obj.codim
    return (
        settings.kind != "NONE"
        and settings.manifold_dimension == _data_k(obj)
        and ndstore.stored_dimension(obj.data) == settings.ambient_dimension
    )


def _data_k(obj):
    """k of the data Codim makes as a mesh (a surface) or as curves."""
    return 2 if obj.type == "MESH" else 1


def dimension_refusal(obj):
    """Why the k or n set on the Codim object ``obj`` does not describe its data, or None."""
    settings = obj.codim
    if settings.kind == "NONE":
        return None
    stored = ndstore.stored_dimension(obj.data)
    k = _data_k(obj)
    what = "surface" if k == 2 else "curve"
    if stored and settings.ambient_dimension != stored:
        return (
            f"'{obj.name}' holds {stored}-D coordinates, but its Ambient Dimension is n = "
            f"{settings.ambient_dimension}: set it back to n = {stored} (k and n describe the data Codim made; "
            "for another dimension add a new object)"
        )
    if settings.manifold_dimension != k:
        return (
            f"'{obj.name}' is a {what}, k = {k}, but its Manifold Dimension is k = "
            f"{settings.manifold_dimension}: set it back to k = {k} (k and n describe the data Codim made)"
        )
    if obj.type == "MESH" and stored and not len(obj.data.polygons):
        return f"'{obj.name}' has no faces left to light as a surface: undo the deletion, or add the object again"
    return None


def lit_in_own_space(obj):
    """Whether ``obj`` is a Codim object of 3-space lit in its own space by the n-D light (Lit In
    n-Space), which its View modifier lights (it draws such an object as its data)."""
    if not describes_data(obj):
        return False
    settings = obj.codim
    return settings.kind != "FUR" and settings.ambient_dimension == 3 and settings.space == "AMBIENT"
