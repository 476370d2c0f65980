# SPDX-License-Identifier: GPL-3.0-or-later
"""Points that reach an n-D object from 3-space, e.g. an ordinary mesh joined into a Clifford torus
with Ctrl+J: Blender fills their n-D coordinates (``codim_p*``) with zeros, so the next n-D turn
would draw them all at the origin. :func:`embed_joined` places them into n-space where they are
drawn: at x_4 = ... = x_n = 0 in the coordinates of the view they were joined in
(``codim_addon.projection.embed``), which that view projects back exactly, for perspective and
orthographic views alike, so nothing moves until the next turn, which then turns them with the
object. (The projection cannot be inverted in general: a drawn point is the image of a whole line
of n-D points; the 3-flat the eye looks along is the one choice that needs no depth.) Their
derivatives stay unknown, so the object is lit with discrete frames, as after any edit; the
object's note says how many points were placed.

It runs when an edited Codim object's geometry changes (a ``depsgraph_update_post`` handler), before
a re-projection (``ndview.reproject``) and before a bake, and does its work once per change of the
point count (kept in :data:`ndview.JOINED_KEY`). Points the user moved in 3-space keep following
their n-D coordinates, as before.
"""

import bpy
import numpy as np
from bpy.app.handlers import persistent

from ..codim_addon import projection
from . import handlers, ndstore, ndview


def joined_view_rotation(obj):
    """The n x n rotation of the view ``obj``'s positions were last projected with (read from
    ``ndview.VIEW_KEY``; the current view when that is missing or for another n)."""
    n = obj.codim.ambient_dimension
    key = str(obj.data.get(ndview.VIEW_KEY, ""))
    parts = key.split("|")
    if n > 3 and len(parts) == 4 and parts[0] == str(n):
        try:
            angles = np.array([float(a) for a in parts[3].split(",")], dtype=np.float64)
            if len(angles) == n * (n - 1) // 2:
                return projection.rotation_matrix(n, angles)
        except ValueError:
            pass
    return ndview.view_rotation(obj)


def _candidate(obj):
    if obj is None or obj.type not in {"MESH", "CURVES"} or obj.mode == "EDIT" or obj.library is not None:
        return False
    settings = obj.codim
    data = obj.data
    if settings.kind not in {"SURFACE", "CURVE"} or data.library is not None or "position" not in data.attributes:
        return False
    if not ndstore.edited(data) or list(data.get(ndview.JOINED_KEY, []))[:2] == ndstore.counts(data):
        return False
    return ndstore.has_nd(data, settings.ambient_dimension)


def embed_joined(obj):
    """Give the points of ``obj`` that have no n-D coordinates (all zero) but are drawn away from
    the origin the n-D coordinates of where they are drawn. Returns how many were placed (0 when
    none, or ``obj`` is not an edited Codim surface or curve) and says so in ``obj.codim.note``."""
    if not _candidate(obj):
        return 0
    data = obj.data
    n = obj.codim.ambient_dimension
    points, _ = ndstore.read_nd(data, n)
    drawn = ndstore.read_positions(data).astype(np.float64)
    placed = ~points.any(axis=1) & drawn.any(axis=1)
    count = int(np.count_nonzero(placed))
    data[ndview.JOINED_KEY] = ndstore.counts(data) + [count]
    if not count:
        return 0
    points[placed] = projection.embed(drawn[placed], joined_view_rotation(obj))
    ndstore.write_nd_points(data, points)
    plural = "s" if count != 1 else ""
    obj.codim.note = (f"{count:,} joined point{plural} had no {n}-D coordinates: placed in {n}-space where "
                      f"{'they are' if plural else 'it is'} drawn, so n-D turns move them with the object "
                      "(lit with discrete frames)")
    return count


@persistent
def _on_depsgraph_update(scene, depsgraph):
    try:
        for update in depsgraph.updates:
            obj = update.id.original
            if isinstance(obj, bpy.types.Object) and update.is_updated_geometry and _candidate(obj):
                embed_joined(obj)
    except Exception as error:  # a handler must never break the interface
        print(f"Codim: placing joined points in n-space failed: {error}")


_handlers = ((bpy.app.handlers.depsgraph_update_post, _on_depsgraph_update),)

classes = ()


def register():
    handlers.attach(_handlers)


def unregister():
    handlers.detach(_handlers)
