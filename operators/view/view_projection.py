# SPDX-License-Identifier: GPL-3.0-or-later
"""The projection of an object's n-D points and frames into the 3-space Blender draws, in numpy: the
bake's exact reference for what the View modifier draws (to ``VIEW_PRECISION``). Positions come
from the stored n-D coordinates, never from earlier 3D positions, so no error accumulates
(:func:`project_points`, :func:`project_object`, :func:`drawn_positions`); tangents are pushed
forward from the analytic derivatives or, once the object was edited, from its discrete frames
(:func:`projected_frames`, :func:`write_tangents`); n-D fur's root normals from the root tangent
planes it keeps (:func:`fur_root_normals`). A view that puts points at or behind an n-D eye raises
ValueError with the reason; for n <= 3 the positions are the points themselves. The data's
positions record the view they show in ``ndstore.VIEW_KEY`` (:func:`show_view`), against which a
Join or a move in Edit Mode is recognised.
"""

import numpy as np

from ...codim_addon import projection
from ..data import codim_modifiers, ndstore, objects
from ..nodes import view_nodes
from .lighting_frames import nd_frames
from .nd_objects import needs_view, view_settings

VIEW_PRECISION = 1e-5
"""Relative precision of what the View modifier draws against ``project_object`` (float32 against
float64; the tests hold it to this)."""


def _view_key(obj):
    n = obj.codim.ambient_dimension
    if n <= 3:
        return f"{n}"
    angles, mode, distance = view_settings(obj)
    return f"{n}|{mode}|{distance!r}|" + ",".join(repr(float(a)) for a in angles)


def project_points(points, derivatives, angles, mode, distance):
    """Rotate n-D ``points`` (N, n) (and ``derivatives`` (N, k, n) or None) by ``angles`` and
    project them to 3-space. Returns (positions (N, 3), tangents (N, k, 3) or None); raises
    ValueError when points lie at or behind an n-D eye. n <= 3: the points, zero-padded, as they
    are."""
    points = np.asarray(points, dtype=np.float64)
    n = points.shape[1]
    if n <= 3:
        pad = 3 - n
        positions = np.pad(points, ((0, 0), (0, pad)))
        tangents = (
            None if derivatives is None else np.pad(np.asarray(derivatives, np.float64), ((0, 0), (0, 0), (0, pad)))
        )
        return positions, tangents
    R = projection.rotation_matrix(n, angles)
    rotated = projection.rotate(points, R)
    rotated_t = None if derivatives is None else projection.rotate(np.asarray(derivatives, np.float64), R)
    result = projection.project(rotated, rotated_t, mode=mode, distance=distance, on_behind="mask")
    if result.behind.any():
        count = int(np.count_nonzero(result.behind))
        first = np.count_nonzero(rotated[:, -1] >= distance * (1.0 - 1e-6))
        eye = f"the {n}D eye" if first else "one of the lower-dimensional eyes"
        raise ValueError(view_nodes.behind_text(count, n, distance, eye))
    return result.points, result.tangents


def _stored(obj, with_derivatives=True):
    settings = obj.codim
    data = obj.data
    n, k = settings.ambient_dimension, settings.manifold_dimension
    if obj.type not in {"MESH", "CURVES"} or not ndstore.has_nd(data, n):
        raise ValueError(f"'{obj.name}' has no stored {n}-D coordinates: it was not made by Codim")
    return ndstore.read_nd(data, n, k if with_derivatives else None)


def project_object(obj, tangents=None, *, with_tangents=True):
    """3D positions (N, 3) and pushed-forward tangents (N, k, 3) of ``obj`` from its stored n-D
    data and its view (``view_settings``). ``tangents`` (N, k, n): push these forward instead of
    the stored derivatives (e.g. the discrete frames of :func:`nd_frames`); the tangents returned
    are None when neither is available (the stored derivatives are dropped once the mesh was
    edited) or ``with_tangents`` is False. Raises ValueError with a user-facing message when the
    object has no n-D data or points lie at or behind the n-D eye."""
    points, derivatives = _stored(obj, with_derivatives=with_tangents and tangents is None)
    if tangents is not None:
        derivatives = np.asarray(tangents, dtype=np.float64)
    angles, mode, distance = view_settings(obj)
    return project_points(points, derivatives, angles, mode, distance)


def drawn_positions(obj):
    """(N, 3) float32 positions of ``obj`` as drawn before any modifier of the user's: for an
    object the View modifier draws, Codim's projection of its n-D data (what the modifier
    computes, in float64); else its data's positions."""
    if needs_view(obj) and codim_modifiers.view_modifier(obj) is not None:
        return project_object(obj, with_tangents=False)[0].astype(np.float32)
    return ndstore.read_positions(obj.data)


def projected_frames(obj):
    """3D positions (N, 3) and pushed-forward tangents (N, k, 3) of ``obj`` as the bake lights it
    in 3-space: the analytic derivatives, or the discrete frames of :func:`nd_frames` once the
    object was edited. Raises ValueError like :func:`project_object`."""
    positions, tangents = project_object(obj)
    if tangents is None:
        _, frame, _, _ = nd_frames(obj)
        positions, tangents = project_object(obj, tangents=frame)
    return positions, tangents


def _write_tangents(data, tangents):
    if tangents.shape[1] == 1:  # a fibre's: unit, as live shading reads it
        length = np.linalg.norm(tangents[:, 0], axis=1, keepdims=True)
        tangents = np.divide(tangents, length[:, None], out=np.zeros_like(tangents), where=length[:, None] > 0)
    for j in range(tangents.shape[1]):
        ndstore.write_attribute(data, ndstore.TANGENT.format(j), tangents[:, j], "FLOAT_VECTOR")


def write_tangents(obj):
    """Keep ``obj``'s pushed-forward tangents as ``ndstore.TANGENT`` attributes (object space), for
    live shading; every later re-projection rewrites them."""
    _write_tangents(obj.data, projected_frames(obj)[1])


def fur_root_normals(obj, positions):
    """Per-point root normals (P, 3) of n-D fur ``obj`` as its surface is seen now: the root
    tangent planes it keeps (``ndstore.read_root_frame``) pushed forward through the projection,
    their cross product turned to the side the projected strand grows to. ``positions`` (P, 3)
    are the fur's projected points. None for fur without stored root planes (3D fur keeps the
    normals it was grown with)."""
    n = obj.codim.ambient_dimension
    frame = ndstore.read_root_frame(obj.data, n)
    if frame is None or n <= 3:
        return None
    counts = objects.curve_counts(obj.data)
    starts = np.concatenate(([0], np.cumsum(counts)[:-1]))
    points, _ = ndstore.read_nd(obj.data, n)
    angles, mode, distance = view_settings(obj)
    _, tangents = project_points(points[starts], frame, angles, mode, distance)
    normal = np.cross(tangents[:, 0], tangents[:, 1])
    grow = positions[starts + counts - 1] - positions[starts]
    normal[np.einsum("ij,ij->i", normal, grow) < 0] *= -1.0
    length = np.linalg.norm(normal, axis=1, keepdims=True)
    normal = np.divide(normal, length, out=np.zeros_like(normal), where=length > 0)
    return np.repeat(normal.astype(np.float32), counts, axis=0)


def _key_view(obj):
    """(angles, mode, distance) of ``ndstore.VIEW_KEY``, the view the data's positions show, or None."""
    parts = str(obj.data.get(ndstore.VIEW_KEY, "")).split("|")
    n = obj.codim.ambient_dimension
    if len(parts) != 4 or parts[0] != str(n):
        return None
    try:
        angles = np.array([float(a) for a in parts[3].split(",")], dtype=np.float64)
        return (angles, parts[1], float(parts[2])) if len(angles) == n * (n - 1) // 2 else None
    except ValueError:
        return None


def show_view(obj):
    """Write into ``obj``'s data the positions its View modifier draws now (Codim's projection of
    its n-D points) and record that view (``ndstore.VIEW_KEY``), so the data's positions differ from
    that projection only where the user moves points. Returns whether they were written (not while
    points lie at or behind an eye)."""
    try:
        positions = project_object(obj, with_tangents=False)[0]
    except ValueError:
        return False
    ndstore.write_positions(obj.data, positions)
    obj.data[ndstore.VIEW_KEY] = _view_key(obj)
    return True
