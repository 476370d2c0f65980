# SPDX-License-Identifier: GPL-3.0-or-later
"""Codim's Blender half: everything that touches bpy, in packages that import one way, lowest first:
``data`` (what Codim keeps in Blender's data), ``nodes`` (the node groups and their builder),
``view`` (the n-D View), then ``live`` (live shading) and ``bake`` (the bake), which never import
each other, then ``pipeline`` (command line, export hooks) and ``ui`` (settings, panel, operators).
The modules that register classes do so from their own classes tuple; this package registers them in
order and unregisters them in reverse. Operators stay thin: they read Blender data into numpy
arrays, call ``codim_addon`` and write the result back.
"""

from .bake import auto_rebake, bake, plain_render
from .live import live_handlers, live_stack
from .pipeline import cli, export
from .ui import add, fur, panel, properties
from .view import view_handlers

_modules = (
    properties,
    view_handlers,
    add,
    bake,
    export,
    fur,
    auto_rebake,
    live_stack,
    live_handlers,
    panel,
    plain_render,
    cli,
)
"""The modules that register something, in order."""


def register():
    for module in _modules:
        module.register()


def unregister():
    for module in reversed(_modules):
        module.unregister()
