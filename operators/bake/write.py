# SPDX-License-Identifier: GPL-3.0-or-later
"""Writing a bake: the colours ``bake`` computed go into the ``codim_shading`` colour attribute
(``ndstore.SHADING``, FLOAT_COLOR per point), made the active and render colour attribute, with
the "Codim Shading" display material (``materials``); hair curves also get their mean colour as
the viewport colour. Data linked from a library gets a local copy first (``checks.make_data_local``).
Called only once every object of a bake was computed, so a refused bake writes nothing.
"""

from dataclasses import dataclass

import numpy as np

from ..data import materials, ndstore
from . import checks


@dataclass
class Baked:
    """One object's computed bake: its colours (N, 4) float32 and the messages for the user."""

    obj: object
    rgba: np.ndarray
    messages: list


def write(baked):
    """Write ``baked``'s colours into its object's data and show them (display material, active
    colour attribute; for hair curves the mean colour as the viewport colour)."""
    obj = baked.obj
    data = obj.data
    ndstore.write_attribute(data, ndstore.SHADING, baked.rgba, "FLOAT_COLOR", "POINT")
    materials.make_active(data)
    if not materials.has_display_material(obj):
        materials.ensure_display_material(obj)
    if obj.type == "CURVES":
        # the mean colour, as one BLAS product (a strided numpy mean over the rows costs 7x more)
        mean = np.ones(len(baked.rgba), dtype=baked.rgba.dtype) @ baked.rgba / max(len(baked.rgba), 1)
        materials.set_viewport_color(obj, mean[:3])
    data.update_tag()


def write_local(baked):
    """:func:`write`, after giving an object whose data is linked a local copy to hold the colours
    (``checks.make_data_local``); its message is added to the baked messages."""
    message = checks.make_data_local(baked.obj)
    if message:
        baked.messages.append(message)
    write(baked)
