# SPDX-License-Identifier: GPL-3.0-or-later
"""Codim: Banks' illumination in diverse codimensions for Blender.

This file only wires the Blender half (``operators/``) into Blender; the engine lives in
``codim_addon/`` and never imports bpy.
"""

from . import operators


def register():
    operators.register()


def unregister():
    operators.unregister()
