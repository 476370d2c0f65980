# SPDX-License-Identifier: GPL-3.0-or-later
"""The colours Live shows, kept in the object's data: what the command line's ``bake`` writes for a
live object, and what turning Live off leaves behind. A live object's "Codim Shading" modifier
(``ndstore.LIVE_MODIFIER``) stores ``codim_shading`` on the geometry Blender draws;
:func:`evaluated_colours` reads that attribute from the evaluated object, and :func:`keep` writes it
into ``obj.data`` with :func:`write_colours`, the one writer of colours into an object's data,
which the bake calls too (the attribute, made active, the display material, a Curves object's
viewport colour), so an exporter that ignores modifiers, an older tool or Blender without the
modifier shows exactly what Live showed. That is exact where the drawn geometry has as many points
as the data; where modifiers change the count (Subdivision Surface, generators), ``live_switch``
keeps the colours those modifiers then show as Live showed (:func:`drawn_colours` reads them) and
says how far they are. Reading is one ``foreach_get``; the caller gives the evaluated depsgraph.
"""

import numpy as np

from . import codim_modifiers, materials, ndstore, subject

SAME_COLOUR = 0.5 / 255.0
"""Colours closer than half an 8-bit level look the same (linked duplicates may share them)."""
PLACEHOLDER = 1.0
"""The value of every channel of the attribute Live leaves on a mesh for Solid mode until a bake."""


def _count_changed(obj, expected, drawn):
    what = subject.what_changes(obj)
    return (
        f"'{obj.name}': {what} the number of points ({expected:,} to {drawn:,}), so the colours Live "
        "shows cannot be kept on its data: apply the modifiers and bake, or keep Live on"
    )


def evaluated_colours(obj, depsgraph):
    """(colours (N, 4) float32, None) of what ``obj``'s live modifier shows in ``depsgraph``, N the
    data's points, or (None, the reason they cannot be kept on its data)."""
    if obj.type not in {"MESH", "CURVES"} or codim_modifiers.live_modifier(obj) is None:
        return None, f"'{obj.name}' is not live"
    try:
        evaluated = obj.evaluated_get(depsgraph)
    except (RuntimeError, ReferenceError, AttributeError, TypeError) as error:
        return None, f"'{obj.name}' could not be evaluated ({error})"
    if not evaluated.is_evaluated:  # not in the depsgraph (disabled in viewports): the data as it is
        return None, f"'{obj.name}' is not drawn (disabled in viewports), so the colours Live shows cannot be read"
    data = evaluated.data
    attribute = data.attributes.get(ndstore.SHADING) if data is not None else None
    if attribute is None or attribute.domain != "POINT" or attribute.data_type != "FLOAT_COLOR":
        return None, f"'{obj.name}': its live modifier shows no colours (is it enabled in the viewport?)"
    expected = ndstore.point_count(obj.data)
    drawn = len(attribute.data)
    if drawn != expected:
        return None, _count_changed(obj, expected, drawn)
    rgba = np.empty(drawn * 4, dtype=np.float32)
    attribute.data.foreach_get("color", rgba)
    return rgba.reshape(-1, 4), None


def drawn_colours(obj, depsgraph):
    """The ``codim_shading`` (M, 4) float32 that ``obj`` draws in ``depsgraph`` (whatever the point
    count), or None when it draws none."""
    try:
        data = obj.evaluated_get(depsgraph).data
    except (RuntimeError, ReferenceError, AttributeError, TypeError):
        return None
    attribute = data.attributes.get(ndstore.SHADING) if data is not None else None
    if attribute is None or attribute.domain != "POINT" or attribute.data_type != "FLOAT_COLOR":
        return None
    rgba = np.empty(len(attribute.data) * 4, dtype=np.float32)
    attribute.data.foreach_get("color", rgba)
    return rgba.reshape(-1, 4)


def is_placeholder(data):
    """Whether ``data`` holds the all-white ``codim_shading`` Live leaves for Solid mode."""
    rgba = ndstore.read_attribute(data, ndstore.SHADING, 4)
    return rgba is not None and len(rgba) > 0 and bool(np.all(rgba == PLACEHOLDER))


def keep(obj, depsgraph):
    """Write the colours ``obj``'s live modifier shows in ``depsgraph`` into its data (see the
    module notes). Returns (points written, None) or (0, the reason nothing was written)."""
    rgba, reason = evaluated_colours(obj, depsgraph)
    if rgba is None:
        return 0, reason
    write_colours(obj, rgba)
    return len(rgba), None


def write_colours(obj, rgba):
    """Write the colours ``rgba`` (N, 4) float32 into ``obj``'s data and show them, as a bake and
    :func:`keep` do: the ``codim_shading`` attribute (FLOAT_COLOR per point), made the active and
    render colour attribute, the display material, and for hair curves, which Solid mode cannot
    show attributes of, their mean colour as the viewport colour."""
    data = obj.data
    ndstore.write_attribute(data, ndstore.SHADING, rgba, "FLOAT_COLOR", "POINT")
    materials.make_active(data)
    if not materials.has_display_material(obj):
        materials.ensure_display_material(obj)
    if obj.type == "CURVES":
        # the mean colour, as one BLAS product (a strided numpy mean over the rows costs 7x more)
        mean = np.ones(len(rgba), dtype=rgba.dtype) @ rgba / max(len(rgba), 1)
        materials.set_viewport_color(obj, mean[:3])
    data.update_tag()
