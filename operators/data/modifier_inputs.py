# SPDX-License-Identifier: GPL-3.0-or-later
"""A Geometry Nodes modifier's input values, read and written the same way on every Blender Codim
supports. Up to Blender 5.1 they are ID properties of the modifier (``mod["Socket_2"]``, with
``mod["Socket_2_use_attribute"]`` and ``mod["Socket_2_attribute_name"]`` for a field read from an
attribute); from 5.2 they are RNA structs, ``mod.properties.inputs.Socket_2`` with ``value``,
``type`` ('VALUE' or 'ATTRIBUTE') and ``attribute_name``, and the modifier takes no ID properties.
"""

import numpy as np


def _socket(mod, identifier):
    """The 5.2+ input struct of ``identifier``, or None where inputs are ID properties."""
    inputs = getattr(getattr(mod, "properties", None), "inputs", None)
    return None if inputs is None else getattr(inputs, identifier, None)


def read(mod, identifier):
    """The modifier's value for input ``identifier`` (a list for vectors and colours)."""
    socket = _socket(mod, identifier)
    value = socket.value if socket is not None else mod.get(identifier)
    if hasattr(value, "to_list"):
        return value.to_list()
    if not isinstance(value, (str, bytes)) and hasattr(value, "__len__"):
        return list(value)
    return value


def _same(old, new):
    """Whether ``old`` (as stored, floats maybe in float32) already is ``new``."""
    if isinstance(new, float) or (isinstance(new, list) and new and isinstance(new[0], float)):
        try:
            return bool(np.array_equal(np.float32(old), np.float32(new)))
        except (TypeError, ValueError):
            return False
    return old == new


def write(mod, identifier, value):
    """Set input ``identifier`` to ``value`` unless it already holds it (each write re-evaluates
    the object). Returns whether it changed."""
    if _same(read(mod, identifier), value):
        return False
    socket = _socket(mod, identifier)
    if socket is not None:
        socket.value = value
    else:
        mod[identifier] = value
    return True


def read_attribute(mod, identifier, name):
    """Make field input ``identifier`` read the attribute ``name`` instead of its value."""
    socket = _socket(mod, identifier)
    if socket is not None:
        socket.type = "ATTRIBUTE"
        socket.attribute_name = name
    else:
        mod[identifier + "_use_attribute"] = True
        mod[identifier + "_attribute_name"] = name


def path(mod, identifier):
    """The animation path, from the object, of input ``identifier`` (for keyframes and drivers)."""
    socket = _socket(mod, identifier)
    if socket is not None:
        return socket.path_from_id("value")
    return f'modifiers["{bpy_escape(mod.name)}"]["{identifier}"]'


def bpy_escape(name):
    """``name`` as it stands inside a quoted animation path."""
    return name.replace("\\", "\\\\").replace('"', '\\"')


def draw(layout, mod, identifier, text=None):
    """Draw input ``identifier`` in ``layout`` as the modifier panel does (keyable with the I key)."""
    socket = _socket(mod, identifier)
    if socket is not None:
        layout.prop(socket, "value", text=text)
    else:
        layout.prop(mod, f'["{identifier}"]', text=text)
