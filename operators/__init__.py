# SPDX-License-Identifier: GPL-3.0-or-later
"""Codim's Blender half: everything that touches bpy.

Each submodule holds one concern (settings, add operators, bake, display materials, panels, live
re-bake and animation handlers, command line) and registers its own classes tuple; this package
registers the submodules in order and unregisters them in reverse. Operators stay thin: they read
Blender data into numpy arrays, call one function of ``codim_addon`` and write the result back.
"""

from . import add, auto_rebake, bake, cli, export, fur, live_shading, ndview, panel, plain_render, properties

_modules = (properties, ndview, add, bake, export, fur, auto_rebake, live_shading, panel, plain_render, cli)
"""The submodules that register something, in order; the others (ndstore, objects, scene_data,
materials, quality, shading_nodes, handlers, checks) hold plain functions."""


def register():
    for module in _modules:
        module.register()


def unregister():
    for module in reversed(_modules):
        module.unregister()
