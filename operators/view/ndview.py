# SPDX-License-Identifier: GPL-3.0-or-later
"""The n-D view: how an object living in n-space is rotated and projected into the 3D positions
Blender draws.

Design note: the view lives PER OBJECT (``Object.codim.rotation``, ``projection``,
``eye_distance``), not per scene. Objects of different ambient dimension share no space (a
rotation in the xw plane means nothing to a 5-D curve or a 3-D mesh), so a scene-wide n-D camera
would have to be one per dimension anyway; once an object is in 3-space, Blender's own transforms
already place and arrange it; and per-object settings animate with ordinary per-object keyframes
and drivers. Fur grown on a surface is seen through its surface's view, so a coat always stays on
its surface.

What Blender draws is the "Codim View" modifier's (``view_nodes``), first in the stack, which
holds the view settings as its inputs: nothing in Python runs when the view turns, is keyframed or
driven, so a file plays in any Blender. :func:`attach_view` gives an object its modifier (the Add
operators, fur, files saved before it existed). This module computes the same view in numpy for the
bake, the exact reference: :func:`project_object` and :func:`projected_frames` (positions from the
stored n-D coordinates, never from earlier 3D positions, so no error accumulates), :func:`nd_frames`
for lighting in n-space. A view that puts points at or behind the n-D eye is refused by the bake
with the reason (the modifier draws those points at the origin and flags them). For n <= 3 the 3D
positions are the points themselves. Points joined in from 3-space (Ctrl+J) are first placed in
n-space where they are drawn (:func:`embed_joined`).
"""

from typing import NamedTuple

import bpy
import numpy as np
from bpy.app.handlers import persistent

from ...codim_addon import frames, projection
from ..data import codim_modifiers, handlers, ndstore, objects
from ..nodes import drivers, view_nodes

VIEW_PRECISION = 1e-5
"""Relative precision of what the View modifier draws against ``project_object`` (float32 against
float64; the tests hold it to this)."""
EDITED_NOTE = "Mesh edited: using discrete frames from the n-D coordinates"
EDITED_CURVES_NOTE = "Curves edited: using discrete tangents from the n-D coordinates"


# ------------------------------------------------------------------------------------------------
# view settings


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


def _view_key(obj):
    n = obj.codim.ambient_dimension
    if n <= 3:
        return f"{n}"
    angles, mode, distance = view_settings(obj)
    return f"{n}|{mode}|{distance!r}|" + ",".join(repr(float(a)) for a in angles)


# ------------------------------------------------------------------------------------------------
# projection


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


def mark_projected(obj):
    """Record that ``obj``'s data positions show its current view (for objects built already
    projected, e.g. by the Add operators), and give it its View modifier (:func:`attach_view`)."""
    obj.data[ndstore.VIEW_KEY] = _view_key(obj)
    attach_view(obj)


def _set_error(obj, message):
    obj.codim.note = message
    obj.data[ndstore.VIEW_ERROR] = message


def reproject(obj, *, fur=True):
    """Re-project ``obj`` from its n-D data and write its 3D positions into its data (and those of
    fur attached to it when ``fur``): what the View modifier draws, kept in the data (e.g. for
    Edit Mode and for exporters that read the data). Raises ValueError, leaving the object
    unchanged, when it cannot be projected; a note left by an earlier failed projection is
    cleared on success. Returns the positions written."""
    embed_joined(obj)  # points joined in 3-space first get n-D coordinates of where they are drawn
    data = obj.data
    live = ndstore.TANGENT.format(0) in data.attributes and obj.codim.kind != "FUR"
    positions, tangents = projected_frames(obj) if live else project_object(obj, with_tangents=False)
    normals = fur_root_normals(obj, positions) if obj.codim.kind == "FUR" else None
    ndstore.write_positions(data, positions)
    if live:
        _write_tangents(data, tangents)
    if normals is not None:
        ndstore.write_attribute(data, ndstore.ROOT_NORMAL, normals, kind="FLOAT_VECTOR")
    data[ndstore.VIEW_KEY] = _view_key(obj)
    if ndstore.VIEW_ERROR in data:
        if obj.codim.note == data[ndstore.VIEW_ERROR]:
            obj.codim.note = ""
        del data[ndstore.VIEW_ERROR]
    if fur:
        for other in attached_fur(obj):
            try:
                reproject(other)
            except ValueError as error:
                _set_error(other, str(error))
    return positions


def needs_view(obj):
    """Whether ``obj`` is a Codim n-D object (n > 3) that the View modifier draws."""
    return _describes_data(obj) and obj.codim.ambient_dimension > 3


def _describes_data(obj):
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
    if not _describes_data(obj):
        return False
    settings = obj.codim
    return settings.kind != "FUR" and settings.ambient_dimension == 3 and settings.space == "AMBIENT"


def attach_view(obj, scene=None, view=None):
    """Give the Codim n-D object ``obj`` its View modifier (first in the stack), with the view it
    has (``view``: (angles, mode, distance); else an older file's saved settings, for objects made
    before the modifier existed), its n-D
    light driven by ``scene``'s (default: the first scene it is in), fur's view by its surface's,
    and keyframes on ``Object.codim``'s view moved onto the modifier. Returns the modifier, or
    None for objects without an n-D view (n > 3) or an n-space light (:func:`lit_in_own_space`)."""
    if not (needs_view(obj) or lit_in_own_space(obj)):
        return None
    values = None
    if codim_modifiers.view_modifier(obj) is None:
        angles, mode, distance = view or view_settings(obj)  # read before the modifier takes them over
        n = obj.codim.ambient_dimension
        values = dict(zip(projection.plane_names(n), (float(a) for a in angles)))
        values.update({view_nodes.ORTHOGRAPHIC: mode == "ORTHOGRAPHIC", view_nodes.EYE: distance})
    mod = view_nodes.ensure(obj, values)
    if scene is None:
        scene = obj.users_scene[0] if obj.users_scene else bpy.context.scene
    view_nodes.drive_light(obj, scene)
    keep_frames(obj)
    owner = view_owner(obj)
    if owner is not obj and needs_view(owner):
        attach_view(owner, scene)
        view_nodes.drive_view(obj, owner)
    view_nodes.migrate_animation(obj)
    remember(obj)
    return mod


def on_view_changed(obj, context=None):
    """Update callback of the view settings: the View modifier redraws the object by itself; an
    object made before it existed gets it now. Never raises into Blender."""
    try:
        if needs_view(obj) and codim_modifiers.view_modifier(obj) is None:
            attach_view(obj, getattr(context, "scene", None))
    except Exception as error:  # an update callback must not raise into Blender
        try:
            obj.codim.note = f"Could not set up the n-D view: {error}"
        except Exception:
            pass


# ------------------------------------------------------------------------------------------------
# frames for lighting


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
        return frames.polyline_tangents(points, objects.curve_counts(data), objects.curve_cyclic(data))
    if k != 2:
        raise ValueError(f"'{obj.name}': discrete frames of a mesh need k = 2, got k = {k}")
    loops, totals = objects.mesh_polygons(data)
    if not len(totals):
        raise ValueError(f"'{obj.name}' has no faces to build tangent planes from")
    triangles = frames.triangulate_polygons(loops, totals)
    return frames.mesh_tangent_frames(points, triangles)


classes = ()


# ------------------------------------------------------------------------------------------------
# points joined in 3-space: e.g. an ordinary mesh joined into a Clifford torus with Ctrl+J. Blender
# fills their n-D coordinates with zeros, so the next n-D turn would draw them all at the origin:
# embed_joined places them at x_4 = ... = x_n = 0 in the coordinates of the view they were joined in
# (projection.embed), which that view projects back exactly, so nothing moves until the next turn,
# which then turns them with the object. (A drawn point is the image of a whole line of n-D points;
# the 3-flat the eye looks along is the one choice that needs no depth.) Their derivatives stay
# unknown: the object is lit with discrete frames, as after any edit. It runs when an edited Codim
# object's geometry changes (a depsgraph handler), before a re-projection and before a bake, once
# per change of the point count (kept in ndstore.JOINED).


def joined_view_rotation(obj):
    """The n x n rotation of the view ``obj``'s positions were last projected with (read from
    ``ndstore.VIEW_KEY``; the current view when that is missing or for another n)."""
    key = _key_view(obj) if codim_modifiers.view_modifier(obj) is None else None  # a modifier draws the current view
    if key is not None and obj.codim.ambient_dimension > 3:
        return projection.rotation_matrix(obj.codim.ambient_dimension, key[0])
    return view_rotation(obj)


def _candidate(obj):
    if obj is None or obj.type not in {"MESH", "CURVES"} or obj.mode == "EDIT" or obj.library is not None:
        return False
    settings = obj.codim
    data = obj.data
    if settings.kind not in {"SURFACE", "CURVE"} or data.library is not None or "position" not in data.attributes:
        return False
    if not ndstore.edited(data) or list(data.get(ndstore.JOINED, []))[:2] == ndstore.counts(data):
        return False
    return ndstore.has_nd(data, settings.ambient_dimension)


def embed_joined(obj, gone=None):
    """Give the points of ``obj`` that have no n-D coordinates (all zero) but are drawn away from
    the origin the n-D coordinates of where they are drawn. Returns how many were placed (0 when
    none, or ``obj`` is not an edited Codim surface or curve) and says so in ``obj.codim.note``."""
    if not _candidate(obj):
        return 0
    data = obj.data
    n = obj.codim.ambient_dimension
    parts = place_joined_parts(obj, gone)
    points, _ = ndstore.read_nd(data, n)
    drawn = ndstore.read_positions(data).astype(np.float64)
    placed = ~points.any(axis=1) & drawn.any(axis=1)
    count = int(np.count_nonzero(placed))
    data[ndstore.JOINED] = ndstore.counts(data) + [count + parts]
    if not count:
        return parts
    points[placed] = projection.embed(drawn[placed], joined_view_rotation(obj))
    ndstore.write_nd_points(data, points)
    if codim_modifiers.view_modifier(obj) is not None:
        show_view(obj)
    plural = "s" if count != 1 else ""
    obj.codim.note = (
        f"{count:,} joined point{plural} had no {n}-D coordinates: placed in {n}-space where "
        f"{'they are' if plural else 'it is'} drawn, so n-D turns move them with the object "
        "(lit with discrete frames)"
    )
    return count + parts


# ------------------------------------------------------------------------------------------------
# n-D objects joined into another (Ctrl+J), and a View modifier applied, removed or left without
# its group. Join removes the objects it joins and keeps their n-D coordinates, which the joined
# object's view would draw through its own view, at its location: so Codim remembers where each
# n-D object it draws was last seen (its matrix and view, when the depsgraph last updated it, as
# Blender's Join reads its matrix), finds a removed one's points in the joined data by its first
# n-D point, and places them in n-space where they were drawn: the drawn position through the
# inverse of the joined object's view, each point's depths in its own view kept
# (``projection.lift``). A View modifier applied or removed, or its group deleted, is given back
# before the depsgraph evaluates (no invalid drivers), with the view last seen.


class _Seen(NamedTuple):
    name: str
    matrix: np.ndarray
    n: int
    view: tuple
    count: int
    first: np.ndarray
    data: str = ""
    keys: tuple = None
    """(action, slot identifier, {F-curve path: View input}) when its view is keyed: a Join at
    another frame than the one it was last seen at reads its view from the keys."""


_seen = {}
"""Object ``session_uid`` -> :class:`_Seen`: each n-D object the View modifier draws, as last seen."""


def remember(obj):
    """Keep where ``obj`` (a Codim object: an n-D one its View modifier draws, or one of 3-space,
    drawn as its data) is seen now, for a Join."""
    if not _describes_data(obj):
        return
    n = int(obj.codim.ambient_dimension)
    mod = codim_modifiers.view_modifier(obj)
    if n > 3 and (mod is None or mod.node_group is None):
        return
    if obj.mode != "OBJECT" or "position" not in obj.data.attributes:  # Edit Mode: the view it is edited in
        seen = _seen.get(obj.session_uid)
        if seen is not None and n > 3:
            view = view_nodes.view_values(mod, n)
            _seen[obj.session_uid] = seen._replace(view=view, matrix=np.array(obj.matrix_world, dtype=np.float64))
        return
    count = ndstore.point_count(obj.data)
    if n < 3:
        return
    attributes = obj.data.attributes
    first = np.array(
        [attributes[ndstore.POSITION.format(i)].data[0].value if count else 0.0 for i in range(n)], dtype=np.float32
    )  # an object without points is remembered too: its View modifier is given back
    view = view_nodes.view_values(mod, n) if n > 3 else (np.zeros(0), "PERSPECTIVE", 4.0)
    matrix = np.array(obj.matrix_world, dtype=np.float64)
    _seen[obj.session_uid] = _Seen(obj.name, matrix, n, view, count, first, obj.data.name, _keys(obj, n))


def _keys(obj, n):
    anim = obj.animation_data
    if n <= 3 or anim is None or anim.action is None:
        return None
    names = (*projection.plane_names(n), view_nodes.ORTHOGRAPHIC, view_nodes.EYE)
    paths = {view_nodes.path(obj, name): name for name in names}
    slot = getattr(anim, "action_slot", None)
    return anim.action.name, getattr(slot, "identifier", ""), paths


def _view_at(seen, frame):
    """The view of the removed object ``seen`` at ``frame``: its keys evaluated there, else as seen."""
    if seen.keys is None:
        return seen.view
    name, identifier, paths = seen.keys
    action = bpy.data.actions.get(name)
    if action is None:
        return seen.view
    if hasattr(action, "layers") and len(getattr(action, "layers", ())):
        from bpy_extras import anim_utils

        slot = next((s for s in action.slots if s.identifier == identifier), None)
        bag = anim_utils.action_get_channelbag_for_slot(action, slot) if slot is not None else None
        fcurves = bag.fcurves if bag is not None else ()
    else:
        fcurves = getattr(action, "fcurves", ())
    angles, mode, distance = np.array(seen.view[0], dtype=np.float64), seen.view[1], seen.view[2]
    planes = projection.plane_names(seen.n)
    for fcurve in fcurves:
        name = paths.get(fcurve.data_path)
        if name in planes:
            angles[planes.index(name)] = fcurve.evaluate(frame)
        elif name == view_nodes.EYE:
            distance = float(fcurve.evaluate(frame))
        elif name == view_nodes.ORTHOGRAPHIC:
            mode = "ORTHOGRAPHIC" if fcurve.evaluate(frame) >= 0.5 else "PERSPECTIVE"
    return angles, mode, distance


def _joined_transform(obj, seen, part):
    """The affine map (4, 3) Blender's Join took the removed object's data positions through into
    ``obj``'s space, found from its data (still in the file until saved), or None."""
    mesh = bpy.data.meshes.get(seen.data) if seen.data else None
    if mesh is None or "position" not in mesh.attributes or ndstore.point_count(mesh) != seen.count:
        return None
    source = np.hstack([ndstore.read_positions(mesh).astype(np.float64), np.ones((seen.count, 1))])
    target = ndstore.read_positions(obj.data)[part].astype(np.float64)
    if np.linalg.matrix_rank(source) < 4:
        return None
    transform, *_ = np.linalg.lstsq(source, target, rcond=None)
    size = max(1.0, float(np.abs(target).max()))
    return transform if np.abs(source @ transform - target).max() <= 1e-4 * size else None


def _part_start(points, seen, start, taken):
    """Where the points of the removed object ``seen`` begin in joined ``points`` (from ``start``)."""
    rows = np.flatnonzero((points[start:].astype(np.float32) == seen.first).all(axis=1)) + start
    for row in rows:
        if row + seen.count <= len(points) and not any(row < b and a < row + seen.count for a, b in taken):
            return int(row)
    return None


def _take_gone(scene=None):
    """The remembered objects that no longer exist or are in no scene (a Join removes them, or
    only unlinks one another object still points at, e.g. a surface with fur), taken out of the
    memory."""
    scene = scene or bpy.context.scene
    gone = {}
    for uid, seen in list(_seen.items()):
        obj = bpy.data.objects.get(seen.name)
        if obj is None or obj.session_uid != uid:
            gone[uid] = _seen.pop(uid)
        elif (scene is None or scene.objects.get(seen.name) is None) and not obj.users_scene:
            gone[uid] = _seen.pop(uid)
    return gone


def _drawn_there(obj, points, seen, part):
    """Where the removed object ``seen`` drew its n-D ``points`` (rows ``part`` of ``obj``'s data),
    in ``obj``'s space, and their depths in its view (None, None when some lay at or behind its
    eye: it drew them at the origin)."""
    angles, mode, distance = _view_at(seen, bpy.context.scene.frame_current) if seen.n > 3 else seen.view
    if seen.n <= 3:  # drawn as its points
        rotated, drawn = points, points
    else:
        rotated = projection.rotate(points, projection.rotation_matrix(seen.n, angles))
        result = projection.project(rotated, mode=mode, distance=distance, on_behind="mask")
        if result.behind.any():
            return None, None
        drawn = result.points
    depths = projection.stage_depths(rotated, mode=mode, distance=distance)
    transform = _joined_transform(obj, seen, part)
    if transform is not None:
        return drawn @ transform[:3] + transform[3], depths
    matrix = np.array(obj.matrix_world, dtype=np.float64)
    if abs(np.linalg.det(matrix[:3, :3])) <= 1e-300:  # a scale of 0: its space holds no drawn place
        return None, None
    world = drawn @ seen.matrix[:3, :3].T + seen.matrix[:3, 3]
    to_local = np.linalg.inv(matrix)
    return world @ to_local[:3, :3].T + to_local[:3, 3], depths


def place_joined_parts(obj, gone=None):
    """Place the points of n-D objects joined into ``obj`` (removed by the Join; ``gone``, default
    those found removed now) where they were drawn: in n-space through ``obj``'s view with their
    depths kept, or, ``obj`` being no n-D object, as its positions; says so in the note. Returns
    how many points were placed."""
    gone = _take_gone() if gone is None else gone
    if not gone or obj.type != "MESH" or "position" not in obj.data.attributes:
        return 0
    nd = needs_view(obj) and codim_modifiers.view_modifier(obj) is not None
    own = _seen.get(obj.session_uid)
    n = int(obj.codim.ambient_dimension)
    if nd and (own is None or own.n != n):
        return 0
    data = obj.data
    positions = None if nd else ndstore.read_positions(data).astype(np.float64)
    taken, names, placed, points = [], [], 0, None
    for uid, seen in list(gone.items()):
        if not seen.count:
            continue
        points = ndstore.read_nd(data, n if nd else seen.n)[0] if not nd or points is None else points
        if points is None or (nd and seen.n > n) or (not nd and seen.n <= 3):
            continue
        start = _part_start(points[:, : seen.n], seen, own.count if nd else 0, taken)
        if start is None:
            continue
        part = slice(start, start + seen.count)
        local, depths = _drawn_there(obj, points[part, : seen.n], seen, part)
        if local is None:
            continue
        if nd and seen.n < n:  # an object of 3-space, drawn as its data: placed on the 3-flat the eye looks along
            local, depths = ndstore.read_positions(data)[part].astype(np.float64), np.zeros((seen.count, n - 3))
        if nd:
            angles, mode, distance = view_settings(obj)
            R = projection.rotation_matrix(n, angles)
            points[part] = projection.lift(local, depths, R, mode=mode, distance=distance)
        else:
            positions[part] = local
        taken.append((start, start + seen.count))
        names.append(f"'{seen.name}'")
        placed += seen.count
        del gone[uid]
    if not placed:
        return 0
    if nd:
        ndstore.write_nd_points(data, points)
        show_view(obj)
        obj.codim.note = (
            f"{', '.join(names)} joined: {placed:,} points placed in {n}-space where they were drawn (their depth "
            "in their own view kept), so n-D turns move them with this object's view (lit with discrete frames)"
        )
        remember(obj)
    else:
        ndstore.write_positions(data, positions)
        obj.codim.note = (
            f"{', '.join(names)} joined into this object, which has no n-D view: {placed:,} points kept where "
            "they were drawn (they no longer turn in n-space)"
        )
    return placed


VIEW_RESTORED = (
    "'{name}': its Codim View modifier was {what}, which draws its {n}-D data: Codim gave it back with its view"
)


def _restore_view(obj, seen):
    """Give ``obj`` back the View modifier it lost (applied or removed) or the group its modifier
    lost, with the view ``seen`` last. Returns whether anything was done."""
    mod = codim_modifiers.view_modifier(obj)
    if mod is not None and mod.node_group is not None:
        return False
    values = dict(zip(projection.plane_names(seen.n), (float(a) for a in seen.view[0])))
    values.update({view_nodes.ORTHOGRAPHIC: seen.view[1] == "ORTHOGRAPHIC", view_nodes.EYE: seen.view[2]})
    if mod is None:
        data = obj.data
        applied = ndstore.point_count(data) == seen.count and ndstore.BEHIND in data.attributes
        for name in (ndstore.BEHIND, ndstore.FOLDED):  # what the modifier stored, applied into the data
            if name in data.attributes:
                data.attributes.remove(data.attributes[name])
        attach_view(obj, view=seen.view)
        if applied:  # the data now shows the view it was applied with
            data[ndstore.VIEW_KEY] = _view_key(obj)
        obj.codim.note = VIEW_RESTORED.format(name=obj.name, what="applied" if applied else "removed", n=seen.n)
    else:
        view_nodes.ensure(obj, values)
        view_nodes.drive_light(obj, obj.users_scene[0] if obj.users_scene else bpy.context.scene)
        keep_frames(obj)
    return True


# ------------------------------------------------------------------------------------------------
# points moved in Edit Mode. Edit Mode edits the data's positions, which the View modifier replaces
# by the projection of the n-D points: so a move would snap back. The data's positions are the
# projection of the n-D points with the view kept in ``ndstore.VIEW_KEY`` (the Add operators, a
# Join, a re-projection write both): a point whose position differs from it was moved there in
# Edit Mode, by that difference, on what is drawn (the modifier's result is the cage). It is
# placed in n-space where it is now drawn plus the move, through the inverse of the view with its
# depth kept (``projection.lift``), and the data shows the current view again. Points added or
# removed in Edit Mode (subdivide, extrude) take the n-D coordinates Blender interpolates.


MOVED_NOTE = (
    "{count:,} point{s} moved in Edit Mode: placed in {n}-space where {they} now drawn (the depth in the "
    "view kept), so n-D turns move {them} with the object (lit with discrete frames)"
)


COUNT_NOTE = (
    "Points were added or removed in Edit Mode: points moved in the same session are drawn where their "
    "n-D coordinates (interpolated by Blender) put them, not where they were moved; leave Edit Mode "
    "after adding or removing points, then move them"
)


def _moved_far(obj, key, n):
    """Whether points of ``obj`` lie further from the projection of their n-D points with the data's
    view ``key`` than interpolation explains (1% of the object's size): moved in Edit Mode."""
    points, _ = ndstore.read_nd(obj.data, n)
    try:
        expected, _ = project_points(points, None, *key)
    except ValueError:
        return False
    if not len(expected):
        return False
    size = max(1e-12, float(np.ptp(expected, axis=0).max()))
    return float(np.abs(ndstore.read_positions(obj.data) - expected).max()) > 1e-2 * size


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


def place_moved(obj):
    """Place the points of ``obj`` moved in Edit Mode in n-space where they are now drawn (module
    notes above). Returns how many were placed (0 also when the point count changed since the
    data's positions were projected)."""
    data = obj.data
    key = _key_view(obj)
    seen = _seen.get(obj.session_uid)
    n = int(obj.codim.ambient_dimension)
    if (
        key is None
        or obj.mode != "OBJECT"
        or "position" not in data.attributes
        or codim_modifiers.view_modifier(obj) is None
    ):
        return 0
    if obj.codim.kind == "FUR":  # seen through its surface's view: its strands are the fur's own
        return 0
    if seen is None:
        return 0
    if seen.count != ndstore.point_count(data):  # points added or removed: the data shows the view again
        if _moved_far(obj, key, n):
            obj.codim.note = COUNT_NOTE
        show_view(obj)
        return 0
    angles, mode, distance = view_nodes.view_values(codim_modifiers.view_modifier(obj), n)
    if not (np.array_equal(angles, seen.view[0]) and (mode, distance) == tuple(seen.view[1:])):
        return 0  # a turn: the depsgraph reports the data updated too, and nothing moved
    points, _ = ndstore.read_nd(data, n)
    try:
        expected, _ = project_points(points, None, *key)
    except ValueError:  # points behind the eye of the data's view: nothing to compare with
        return 0
    delta = ndstore.read_positions(data).astype(np.float64) - expected
    size = max(1.0, float(np.abs(expected).max()) if len(expected) else 1.0)
    moved = np.abs(delta).max(axis=1) > 1e-4 * size
    count = int(np.count_nonzero(moved))
    if not count:
        return 0
    R = projection.rotation_matrix(n, angles)
    rotated = projection.rotate(points[moved], R)
    drawn = projection.project(rotated, mode=mode, distance=distance, on_behind="mask").points
    depths = projection.stage_depths(rotated, mode=mode, distance=distance)
    points[moved] = projection.lift(drawn + delta[moved], depths, R, mode=mode, distance=distance)
    ndstore.write_nd_points(data, points)
    ndstore.mark_edited(data)
    data[ndstore.JOINED] = ndstore.counts(data) + [0]
    show_view(obj)
    keep_frames(obj)
    plural = count != 1
    they, them = ("they are", "them") if plural else ("it is", "it")
    obj.codim.note = MOVED_NOTE.format(count=count, s="s" if plural else "", n=n, they=they, them=them)
    return count


@persistent
def _restore_before_update(*_args):
    """Before the depsgraph evaluates: n-D objects whose View modifier or its group is gone get it back."""
    try:
        for uid, seen in list(_seen.items()):
            obj = bpy.data.objects.get(seen.name)
            if obj is None or obj.session_uid != uid or not needs_view(obj) or obj.library is not None:
                continue
            mod = codim_modifiers.view_modifier(obj)
            if mod is None or mod.node_group is None:
                _restore_view(obj, seen)
    except Exception as error:  # a handler must never break the interface
        print(f"Codim: giving an n-D object its View modifier back failed: {error}")


@persistent
def _embed_joined_on_update(scene, depsgraph):
    try:
        updated, everything, edited = [], False, set()
        gone = _take_gone(scene) if _seen else {}
        for update in depsgraph.updates:
            obj = update.id.original
            everything = everything or isinstance(obj, bpy.types.Scene)
            if isinstance(obj, (bpy.types.Mesh, bpy.types.Curves)) and update.is_updated_geometry:
                edited.add(obj.session_uid)
            if not isinstance(obj, bpy.types.Object):
                continue
            updated.append(obj)
            if update.is_updated_geometry and _candidate(obj):
                embed_joined(obj, gone)
                keep_frames(obj)
            elif update.is_updated_geometry and gone:  # an n-D object joined into another mesh
                place_joined_parts(obj, gone)
        for obj in updated:  # the data changed, the object not in Edit Mode: points moved there?
            if obj.type in {"MESH", "CURVES"} and obj.data.session_uid in edited and needs_view(obj):
                place_moved(obj)
        for obj in scene.objects if everything else updated:  # a selection updates the scene
            remember(obj)
    except Exception as error:  # a handler must never break the interface
        print(f"Codim: placing joined points in n-space failed: {error}")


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


_unkeyed = set()
"""Animation data already looked through and found without keys on ``codim.``: (its owner's
session id, its action's, its F-curve counts), so a frame change looks through nothing again until
keys are added. Session ids, unlike pointers, are never reused for a new object in a session."""


def _keyed_on_settings(obj, cached=True):
    anim = getattr(obj, "animation_data", None)
    if anim is None:
        return False
    lists = view_nodes.fcurve_lists(anim)
    action = getattr(anim, "action", None)
    key = (obj.session_uid, action.session_uid if action else 0, tuple(len(f) for f in lists))
    if cached and key in _unkeyed:
        return False
    keyed = any(f.data_path.startswith("codim.") for fcurves in lists for f in fcurves)
    if not keyed:
        _unkeyed.add(key)
    return keyed


def migrate_all(owners=None, cached=True):
    """Move keyframes made on ``Object.codim``'s view settings and ``Scene.codim``'s n-D light onto
    the View modifiers' inputs and the scenes' custom properties (``view_nodes.migrate_animation``)
    for ``owners`` (objects and scenes; default: all). ``cached``: skip animation data found without
    such keys before and unchanged in F-curve counts since. Returns how many F-curves moved."""
    moved = 0
    for owner in [*bpy.data.objects, *bpy.data.scenes] if owners is None else owners:
        keyed = _keyed_on_settings(owner, cached)
        if keyed:
            moved += view_nodes.migrate_animation(owner)
    return moved


@persistent
def _migrate_on_update(scene, depsgraph):
    try:
        kinds = (bpy.types.Object, bpy.types.Scene)
        updated = [u.id.original for u in depsgraph.updates if isinstance(u.id, kinds)]
        if updated:
            migrate_all(updated)
    except Exception as error:  # a handler must never break the interface
        print(f"Codim: moving n-D view keyframes onto the View modifier failed: {error}")


def _migrate_everything(cached):
    try:
        migrate_all(cached=cached)
    except Exception as error:  # never break saving, playback or rendering
        print(f"Codim: moving n-D view keyframes onto the View modifier failed: {error}")


@persistent
def _migrate_before_frame(*_args):
    _migrate_everything(cached=True)


@persistent
def _migrate_before_writing(*_args):
    """Before saving or rendering every owner is looked through: a key removed and another added
    between two looks leave the F-curve counts the cache knows."""
    _migrate_everything(cached=False)


@persistent
def _upgrade_on_load(*_args):
    """A file saved before the View modifier: its n-D objects get theirs, with their saved views;
    a View group saved by another version of Codim is replaced by this version's (its inputs kept)."""
    try:
        for obj in bpy.data.objects:
            if not needs_view(obj) or obj.library is not None:
                continue
            if codim_modifiers.view_modifier(obj) is None:
                attach_view(obj)
            elif codim_modifiers.is_view_group(codim_modifiers.view_modifier(obj).node_group):
                view_nodes.ensure(obj)
                view_nodes.repair_light(obj)
            drivers.repair_drivers(obj, f'modifiers["{view_nodes.MODIFIER}"]')
        migrate_all()
        _seen.clear()
        for obj in bpy.data.objects:
            remember(obj)
    except Exception as error:
        print(f"Codim: giving n-D objects their View modifier failed: {error}")


_handlers = (
    (bpy.app.handlers.depsgraph_update_pre, _restore_before_update),
    (bpy.app.handlers.depsgraph_update_post, _embed_joined_on_update),
    (bpy.app.handlers.depsgraph_update_post, _migrate_on_update),
    (bpy.app.handlers.frame_change_pre, _migrate_before_frame),
    (bpy.app.handlers.save_pre, _migrate_before_writing),
    (bpy.app.handlers.render_init, _migrate_before_writing),
    (bpy.app.handlers.load_post, _upgrade_on_load),
)


def register():
    handlers.attach(_handlers)


def unregister():
    handlers.detach(_handlers)
