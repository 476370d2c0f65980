# SPDX-License-Identifier: GPL-3.0-or-later
"""Writing a bake: the colours ``bake`` computed go into the object's data as the colours Live
shows do (``shown.write_colours``: the ``codim_shading`` attribute, made the active and render
colour attribute, the "Codim Shading" display material, a hair object's mean colour as its viewport
colour). Data linked from a library gets a local copy first (``checks.make_data_local``). Called
only once every object of a bake was computed, so a refused bake writes nothing.
"""

from dataclasses import dataclass

import numpy as np

from ..data import shown
from . import checks


@dataclass
class Baked:
    """One object's computed bake: its colours (N, 4) float32 and the messages for the user."""

    obj: object
    rgba: np.ndarray
    messages: list


def write(baked):
    """Write ``baked``'s colours into its object's data and show them (``shown.write_colours``)."""
    shown.write_colours(baked.obj, baked.rgba)


def write_local(baked):
    """:func:`write`, after giving an object whose data is linked a local copy to hold the colours
    (``checks.make_data_local``); its message is added to the baked messages."""
    message = checks.make_data_local(baked.obj)
    if message:
        baked.messages.append(message)
    write(baked)
