# SPDX-License-Identifier: GPL-3.0-or-later
"""The orthonormal tangent frames an object is lit with in its own n-space (:func:`nd_frames`): the
stored analytic derivatives where they hold, else discrete frames (``frames.mesh_tangent_frames`` on
the triangulated faces, ``frames.polyline_tangents`` on curves) once the mesh or curves were edited,
with the note saying so; and :func:`keep_frames`, which writes those frames where the View modifier
reads the derivatives wherever the analytic ones are not them (an edited object, degenerate points
such as a sphere's poles), so what the modifier draws and lights live is what the bake lights.
"""

import numpy as np

from ...codim_addon import frames
from ..data import codim_modifiers, ndstore, objects
from ..nodes import view_nodes

EDITED_NOTE = "Mesh edited: using discrete frames from the n-D coordinates"


EDITED_CURVES_NOTE = "Curves edited: using discrete tangents from the n-D coordinates"


def nd_frames(obj):
    """Points and orthonormal tangent frames of ``obj`` in its own n-space, for lighting.

    Returns (points (N, n), frame (N, k, n), degenerate (N,) bool, analytic bool). Points are the
    stored n-D coordinates, not rotated by the view (apply :func:`view_rotation` to points and
    frame rows alike to see them as projected); objects without n-D data and n = 3 use their 3D
    positions. ``analytic``: the frame comes from the stored analytic derivatives (where those are
    degenerate, e.g. at a sphere's poles, a mesh uses its discrete frame at those vertices). When
    the mesh or curves were edited since Codim made them the derivatives no longer apply: the
    frame is discrete (``frames.mesh_tangent_frames`` on the triangulated polygons for k = 2,
    ``frames.polyline_tangents`` for curves), ``analytic`` is False and ``obj.codim.note`` says so.
    Raises ValueError for objects that are neither meshes nor hair curves."""
    settings = obj.codim
    data = obj.data
    n, k = settings.ambient_dimension, settings.manifold_dimension
    if obj.type not in {"MESH", "CURVES"}:
        raise ValueError(f"'{obj.name}' is a {obj.type.lower()} object: Codim lights meshes and hair curves")
    if obj.type == "CURVES":
        k = 1
    points, derivatives = ndstore.read_nd(data, n, k)
    if points is None:
        if n != 3:
            raise ValueError(f"'{obj.name}' has no stored {n}-D coordinates: it was not made by Codim")
        points = ndstore.read_positions(data).astype(np.float64)
    elif n == 3 and ndstore.edited(data):
        points = ndstore.read_positions(data).astype(np.float64)  # the user's edits are the truth

    if derivatives is not None:
        frame, degenerate = frames.tangent_frame(derivatives)
        if degenerate.any() and obj.type == "MESH" and k == 2:
            discrete, bad = _discrete(obj, points, k)
            frame[degenerate] = discrete[degenerate]
            degenerate = degenerate & bad
        return points, frame, degenerate, True

    frame, degenerate = _discrete(obj, points, k)
    if ndstore.edited(data) and not list(data.get(ndstore.JOINED, []))[2:] > [0]:  # else embed_joined's note
        settings.note = EDITED_NOTE if obj.type == "MESH" else EDITED_CURVES_NOTE
    return points, frame, degenerate, False


def _discrete(obj, points, k):
    data = obj.data
    if obj.type == "CURVES":
        return frames.polyline_tangents(points, objects.curve_counts(data), objects.curve_cyclic(data, points))
    if k != 2:
        raise ValueError(f"'{obj.name}': discrete frames of a mesh need k = 2, got k = {k}")
    loops, totals = objects.mesh_polygons(data)
    if not len(totals):
        raise ValueError(f"'{obj.name}' has no faces to build tangent planes from")
    triangles = frames.triangulate_polygons(loops, totals)
    return frames.mesh_tangent_frames(points, triangles)


def keep_frames(obj):
    """Where the View modifier reads the derivatives, the frames the bake lights with wherever the
    stored analytic derivatives are not them (:func:`nd_frames`): an edited object's discrete
    frames, at every point, and at degenerate points of an unedited one (a pole, a cusp of a
    formula) the frame the bake puts there. So what the modifier draws and lights live is what
    the bake lights. The stamp stays: ``ndstore.read_nd`` still treats edited data as no longer
    analytic. Returns whether anything was written."""
    data = obj.data
    if codim_modifiers.view_modifier(obj) is None or obj.codim.kind == "FUR":  # fur: its strands' polylines
        return False
    n, k = obj.codim.ambient_dimension, view_nodes.wanted_k(obj)
    _, derivatives = ndstore.read_nd(data, n, k)
    if derivatives is not None and not frames.tangent_frame(derivatives)[1].any():
        return False
    try:
        _, frame, _, _ = nd_frames(obj)
    except ValueError:  # no faces left to build frames from: the bake and Live refuse it, and say why
        return False
    for j in range(frame.shape[1]):
        for i in range(frame.shape[2]):
            ndstore.write_attribute(data, ndstore.DERIVATIVE.format(j, i), frame[:, j, i])
    data.update_tag()  # 4.2 does not re-evaluate for an attribute written from a handler alone
    return True
