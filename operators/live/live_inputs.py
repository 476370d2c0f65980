# SPDX-License-Identifier: GPL-3.0-or-later
"""What the live modifier is told about an object besides its material settings, and the tangents
Codim keeps for it. :func:`inputs` gives whether it is lit with kept frames, its root normals, the
surface and UV map of hair, and Lit In; :func:`_set_inputs` writes only those that differ (each
write re-evaluates the object). While an object is drawn as its data, Codim keeps its tangents as
attributes, the frames the bake uses: Codim objects' pushed-forward analytic tangents
(``view_projection.write_tangents``), hair's polyline tangents (:func:`keep_strand_tangents`, recomputed
when the depsgraph reports its points changed), with the positions they were computed from
(``ndstore.REST``), against which the group decides from the points it receives whether they still
apply (deformed by modifiers or shape keys, an object is lit with the frames of what is drawn).
"""

import zlib

import numpy as np

from ...codim_addon import frames
from ..data import materials, modifier_inputs, ndstore, objects, subject
from ..nodes import shading_nodes, view_nodes


def _lit(obj):
    """What live shading lights ``obj`` as while it is drawn as its data: the bake's
    :func:`subject.subject` in 3-space, undeformed. Whether it is drawn as its data is the
    group's to decide (``shading_nodes._as_data``, from the points it receives, against
    ``ndstore.REST``), never Python's from the list of modifiers."""
    return subject.subject(obj, deformed=False, space="PROJECTED")


def _analytic(obj):
    """Whether ``obj`` is lit with Codim's analytic frames while drawn as its data: a Codim curve or
    surface (deformed or generated, the group lights it with the frames of what is drawn, as the
    bake does)."""
    return _lit(obj).frames == subject.ANALYTIC


def _strands(obj):
    """Whether ``obj`` is hair, whose fibre tangents live shading keeps for while it is drawn as its data."""
    return _lit(obj).frames == subject.KEPT


def _keep_rest(data, positions=None):
    """Keep the positions the kept tangents were computed from (``ndstore.REST``), which the group
    compares with the points it receives."""
    if positions is None:
        positions = ndstore.read_positions(data)
    ndstore.write_attribute(data, ndstore.REST, positions, "FLOAT_VECTOR")


_kept = {}
"""Hair data (``session_uid``) -> CRC-32 of the positions and closed flags its kept strand tangents
were computed from (:func:`_crc`), or None when they could not be (positions not finite)."""


def _crc(positions, cyclic):
    """CRC-32 of what kept strand tangents are computed from: the positions and the closed flags
    (Blender's ``cyclic``, set in Edit Mode or by a script, moves no point)."""
    return zlib.crc32(np.packbits(cyclic).tobytes(), zlib.crc32(positions))


def keep_strand_tangents(obj, positions=None, crc=None):
    """Keep ``obj``'s strand tangents as the ``ndstore.TANGENT`` attribute (object space): the
    bake's polyline tangents (``frames.polyline_tangents``), so live equals the bake also on
    unevenly spaced points, where Blender's curve tangents (chord bisectors) differ by more than
    an 8-bit level. ``positions`` and their ``crc`` when the caller has them. Returns whether
    they were kept."""
    data = obj.data
    if not len(data.curves):  # hair that modifiers make (Blender's hair node groups): nothing to keep
        _kept[data.session_uid] = None
        return False
    if positions is None:
        positions = ndstore.read_positions(data)
    cyclic = objects.curve_cyclic(data, positions)
    if crc is None:
        crc = _crc(positions, cyclic)
    try:
        tangent, _ = frames.polyline_tangents(positions, objects.curve_counts(data), cyclic)
    except ValueError:  # positions not finite: Blender's curve tangents, the bake refuses
        _kept[data.session_uid] = None
        return False
    ndstore.write_attribute(data, ndstore.TANGENT.format(0), tangent[:, 0], "FLOAT_VECTOR")
    _keep_rest(data, positions)
    data.update_tag()  # 4.2 does not re-evaluate for an attribute written from a handler alone
    _kept[data.session_uid] = crc
    return True


def _check_strand_tangents(obj, data_changed):
    """Keep ``obj``'s strand tangents in step with its positions: recomputed when they changed
        (``data_changed``: the depsgraph reported its data) or were never computed in this session
        (a file just opened, an undo), in Object Mode; in Edit or Sculpt Mode a stroke would wait for
        them, so the group's polyline tangents of the drawn points stand in (it sees them off their rest
    positions) until the object is back in Object Mode."""
    uid = obj.data.session_uid
    if (uid in _kept and not data_changed) or not len(obj.data.curves):
        return
    positions = ndstore.read_positions(obj.data)
    crc = _crc(positions, objects.curve_cyclic(obj.data, positions))
    if uid in _kept and _kept[uid] == crc:
        return
    if obj.mode == "OBJECT":
        keep_strand_tangents(obj, positions, crc)
    else:
        _kept.pop(uid, None)


def _kept_frame(obj):
    """Whether ``obj`` has tangents Codim keeps (Codim's analytic ones, hair's polyline tangents),
    which the group uses wherever the points it receives are those they were computed from
    (``ndstore.REST``; a note, not a choice: the group makes that)."""
    if _analytic(obj) or (_strands(obj) and view_nodes.draws_fibre_tangents(obj)):
        return True  # n-D fur: its View modifier stores the strands' polyline tangents
    return _strands(obj) and ndstore.TANGENT.format(0) in obj.data.attributes


def _root_normals(obj):
    """What fibres have for root normals (``subject.Subject.roots`` drawn as its data): the stored
    ones of Codim fur (exact, also for n-D fur; the group samples the surface instead wherever the
    points it receives moved), the surface sampled at ``surface_uv_coordinate`` (Blender's own
    hair), or none."""
    return _lit(obj).roots


def inputs(obj):
    """The modifier's input values for ``obj`` that are not material settings, by input name
    (``shading_nodes.INPUTS``): the material's inputs are driven by the object's custom properties
    (``settings.drive``), which are the truth."""
    values = {
        "Analytic Frame": _kept_frame(obj),
        "Root Normals": _root_normals(obj),
        "Surface": None,
        "UV Map": "UVMap",
        shading_nodes.NSPACE: obj.codim.space == "AMBIENT",
    }
    if obj.type == "CURVES":
        values["Surface"] = obj.data.surface
        values["UV Map"] = obj.data.surface_uv_map or "UVMap"
    return values


def _set_inputs(mod, values):
    """Write ``values`` into the modifier's inputs, only those that differ (each write re-evaluates
    the object). Returns whether anything changed."""
    changed = False
    for item in mod.node_group.interface.items_tree:
        if item.item_type != "SOCKET" or item.in_out != "INPUT" or item.name not in values:
            continue
        value = values[item.name]
        if item.socket_type == "NodeSocketObject":
            pass
        elif isinstance(value, tuple):
            value = [float(c) for c in value]
        elif item.socket_type == "NodeSocketBool":
            value = bool(value)
        elif item.socket_type == "NodeSocketInt":
            value = int(value)
        elif item.socket_type != "NodeSocketString":
            value = float(value)
        changed = modifier_inputs.write(mod, item.identifier, value) or changed
    return changed


def _show_attribute(obj):
    """Meshes: a ``codim_shading`` colour attribute on the data, active, so Solid mode shows the
    one the modifier stores (a bake's colours, when there are some, are kept)."""
    data = obj.data
    if obj.type != "MESH":
        return
    if ndstore.SHADING not in data.attributes:
        data.color_attributes.new(ndstore.SHADING, "FLOAT_COLOR", "POINT")
    materials.make_active(data)
