# SPDX-License-Identifier: GPL-3.0-or-later
"""Points moved in Edit Mode kept where they were moved. Edit Mode edits the data's positions, which
the View modifier replaces by the projection of the n-D points, so a move would snap back. The
data's positions show the view kept in ``ndstore.VIEW_KEY`` (the Add operators, a Join and a
re-projection write both): a point off that projection was moved there in Edit Mode by the
difference, on what is drawn (the modifier's result is the cage), and :func:`place_moved` places it
in n-space where it is now drawn, through the inverse of the view with its depth kept
(``projection.lift``); the data then shows the current view again. Points added or removed in Edit
Mode (subdivide, extrude) take the n-D coordinates Blender interpolates, and the note says when
moves of the same session were not kept. A Codim object of 3-space draws its data's positions
themselves: :func:`keep_moved_in_3_space` makes points moved there (Edit or Sculpt Mode, a script)
its stored coordinates, and marks it edited, so it is lit with the frames of what is drawn.
"""

import numpy as np

from ...codim_addon import projection
from ..data import codim_modifiers, ndstore
from ..nodes import view_nodes
from .joins import _seen
from .lighting_frames import EDITED_CURVES_NOTE, EDITED_NOTE, keep_frames
from .nd_objects import describes_data
from .view_projection import _key_view, project_points, show_view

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
    # moved: off by more than float32 rounds each coordinate and the view's arithmetic at each point
    # (not by the largest point's size: a point drawn large near the eye hid small moves elsewhere)
    size = np.maximum(np.abs(expected).max(axis=1, keepdims=True), 1.0)
    moved = (np.abs(delta) > 1e-5 * np.maximum(np.abs(expected), 1.0) + 1e-6 * size).any(axis=1)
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


def keep_moved_in_3_space(obj):
    """Make the points of a Codim object of 3-space that were moved off its stored coordinates
    (``ndstore.POSITION``) those coordinates, and mark it edited (``ndstore.mark_edited``): its
    analytic derivatives no longer describe it, and live and baked it is lit with the frames of
    what is drawn (``subject.subject``). Returns how many points had moved."""
    data = obj.data
    if obj.codim.kind == "FUR" or obj.codim.ambient_dimension != 3 or not describes_data(obj):
        return 0
    points, _ = ndstore.read_nd(data, 3, dtype=np.float32)
    positions = ndstore.read_positions(data)
    if points is None or points.shape != positions.shape:
        return 0
    count = int(np.count_nonzero((points != positions).any(axis=1)))
    if count:
        ndstore.write_nd_points(data, positions)
        ndstore.mark_edited(data)
        data.update_tag()
        obj.codim.note = EDITED_NOTE if obj.type == "MESH" else EDITED_CURVES_NOTE
    return count
