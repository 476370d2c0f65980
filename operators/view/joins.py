# SPDX-License-Identifier: GPL-3.0-or-later
"""The n-D data kept right through Join (Ctrl+J). Points joined in from 3-space come without n-D
coordinates (Blender fills zeros, so the next turn would draw them at the origin):
:func:`embed_joined` places them at x_4 = ... = x_n = 0 in the coordinates of the view they were
joined in (``projection.embed``; a drawn point is the image of a whole line of n-D points, and the
3-flat the eye looks along is the one choice that needs no depth), which projects them back
exactly, so nothing moves until the next turn, which turns them with the object, lit with discrete
frames. It runs when an edited Codim object's geometry changes, before a re-projection and before
a bake, once per change of the point count (kept in ``ndstore.JOINED``). An n-D object joined into another
is removed by the Join, its n-D coordinates kept: Codim remembers where each object it draws was
last seen (:func:`remember`: its matrix, view, keys and first n-D point, as the depsgraph last
updated it), finds a removed one's points in the joined data and places them in n-space where they
were drawn, through the inverse of the joined object's view with each point's depths in its own
view kept (:func:`place_joined_parts`, ``projection.lift``); joined into an object without an n-D
view they keep the positions they were drawn at, and n-D coordinates that say the same
(:func:`_nd_as_drawn`).
"""

from typing import NamedTuple

import bpy
import numpy as np

from ...codim_addon import projection
from ..data import codim_modifiers, ndstore
from ..nodes import view_nodes
from .nd_objects import describes_data, needs_view, view_rotation, view_settings
from .view_projection import _key_view, show_view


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
    scenes: frozenset = frozenset()
    """The ``session_uid`` of each scene it was in: a Join in one of them removes it from that
    scene alone when it is in another too (New Scene > Linked Copy)."""


_seen = {}
"""Object ``session_uid`` -> :class:`_Seen`: each n-D object the View modifier draws, as last seen."""


def _drawn_as_it_was(obj):
    """Whether ``obj`` is a Codim object whose n was set otherwise than its data's, which its View
    modifier goes on drawing as it was (in its data's n)."""
    return (
        obj is not None
        and obj.type in {"MESH", "CURVES"}
        and obj.library is None
        and obj.codim.kind != "NONE"
        and ndstore.stored_dimension(obj.data) > 3
        and codim_modifiers.view_modifier(obj) is not None
    )


def remember(obj):
    """Keep where ``obj`` (a Codim object: an n-D one its View modifier draws, also in its data's n
    when its n was set otherwise, or one of 3-space, drawn as its data) is seen now, for a Join."""
    if not describes_data(obj) and not _drawn_as_it_was(obj):
        return
    n = int(ndstore.stored_dimension(obj.data))  # its settings' n, where they describe the data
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
    scenes = frozenset(scene.session_uid for scene in obj.users_scene)
    _seen[obj.session_uid] = _Seen(obj.name, matrix, n, view, count, first, obj.data.name, _keys(obj, n), scenes)
    if n > 3 and obj.library is None:
        _keep_view(obj, view)


_STORED = ("rotation", "projection", "eye_distance")
"""The view settings ``Object.codim`` reads from its stored properties when it has no View modifier."""


def _keep_view(obj, view):
    """Store ``view`` where ``Object.codim`` reads it without a View modifier (``ndstore.save``), when
    it changed: a copy of ``obj`` made without an update Codim sees (New Scene > Full Copy) carries
    it, so the copy's View modifier removed or applied is given back with it (:func:`stored_seen`)."""
    values = ([float(a) for a in view[0]], int(view[1] == "ORTHOGRAPHIC"), float(view[2]))
    for key, value in zip(_STORED, values):
        if ndstore.saved(obj.codim, key, None) != value:
            ndstore.save(obj.codim, key, value)


def stored_seen(obj):
    """``obj`` as :func:`remember` last stored its view with it (:func:`_keep_view`; for an object
    this session has not seen, e.g. a Full Copy's), or None when none was stored."""
    settings = obj.codim
    angles, mode, distance = (ndstore.saved(settings, key, None) for key in _STORED)
    if angles is None or mode is None or distance is None or "position" not in obj.data.attributes:
        return None
    n = int(settings.ambient_dimension)
    view = (np.array(angles[: n * (n - 1) // 2], dtype=np.float64), "ORTHOGRAPHIC" if mode else "PERSPECTIVE", distance)
    matrix = np.array(obj.matrix_world, dtype=np.float64)
    return _Seen(obj.name, matrix, n, view, ndstore.point_count(obj.data), np.zeros(n, np.float32), obj.data.name)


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
    """Where the points of the removed object ``seen`` begin in joined ``points`` (from ``start``):
    the last place that fits, as a Join appends what it joins after the data the object held, which
    may hold an earlier part with the same first point (a like torus joined before)."""
    rows = np.flatnonzero((points[start:].astype(np.float32) == seen.first).all(axis=1)) + start
    for row in rows[::-1]:
        if row + seen.count <= len(points) and not any(row < b and a < row + seen.count for a, b in taken):
            return int(row)
    return None


def _take_gone(scene=None):
    """The remembered objects that no longer exist, are in no scene, or left ``scene`` (default the
    context's) while in another (a Join removes them, or only unlinks one another object still
    points at, e.g. a surface with fur, or one a Linked Copy put in two scenes), taken out of the
    memory."""
    scene = scene or bpy.context.scene
    gone = {}
    for uid, seen in list(_seen.items()):
        obj = bpy.data.objects.get(seen.name)
        if obj is None or obj.session_uid != uid:
            gone[uid] = _seen.pop(uid)
        elif scene is None or scene.objects.get(seen.name) is None:
            if not obj.users_scene or (scene is not None and scene.session_uid in seen.scenes):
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


def _nd_as_drawn(obj):
    """Remove the n-D coordinates Join brought along into ``obj``, an object without an n-D view
    that draws its parts as their positions: a Codim object of 3-space keeps its (x, y, z) (an
    edited one is lit by what is drawn) and none beyond them, a mesh that is no Codim object none.
    Left stale, the next Join took them for the parts' n-D places."""
    settings = obj.codim
    n = int(settings.ambient_dimension) if settings.kind != "NONE" else 0
    if n > 3:  # an n-D Codim object without its View modifier (given back): its coordinates stand
        return
    for i in reversed(range(n, ndstore.stored_dimension(obj.data))):
        obj.data.attributes.remove(obj.data.attributes[ndstore.POSITION.format(i)])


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
    taken, names, placed, points, stale = [], [], 0, None, False
    for uid, seen in reversed(list(gone.items())):  # from the last part, as _part_start looks
        if not seen.count:
            continue
        points = ndstore.read_nd(data, n if nd else seen.n)[0] if not nd or points is None else points
        if points is None or (nd and seen.n > n):
            continue
        start = _part_start(points[:, : seen.n], seen, own.count if nd else 0, taken)
        if start is None:
            continue
        if not nd and seen.n <= 3:  # drawn as its positions already: only its coordinates are stale
            stale = True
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
        names.insert(0, f"'{seen.name}'")
        placed += seen.count
        del gone[uid]
    if not placed:
        if stale:
            _nd_as_drawn(obj)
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
        _nd_as_drawn(obj)
        obj.codim.note = (
            f"{', '.join(names)} joined into this object, which has no n-D view: {placed:,} points kept where "
            "they were drawn (they no longer turn in n-space)"
        )
    return placed
