# SPDX-License-Identifier: GPL-3.0-or-later
"""Values in Codim's node trees and the sockets that carry them: a value the node builder handles is
a socket, or a constant (a Python number, bool or 3-tuple, or a :class:`drivers.Driven`) that it
folds in Python or writes into an unlinked socket (:func:`socket_value`); :func:`kind_of` names the
Switch type that carries a value, :func:`is_constant` tells the two apart. :func:`new_interface`
gives a node group its input and output sockets from the (name, kind, default[, description[,
socket settings]]) tuples the descriptions (``equations.Group``) and Codim's groups list."""

import bpy
import numpy as np

from .drivers import Driven

SOCKET_TYPES = {
    "FLOAT": "NodeSocketFloat",
    "VECTOR": "NodeSocketVector",
    "BOOLEAN": "NodeSocketBool",
    "INT": "NodeSocketInt",
    "MATRIX": "NodeSocketMatrix",
    "COLOR": "NodeSocketColor",
    "OBJECT": "NodeSocketObject",
    "STRING": "NodeSocketString",
    "GEOMETRY": "NodeSocketGeometry",
}
"""A group interface's kind -> Blender's socket type."""

SWITCH_TYPES = {
    "VALUE": "FLOAT",
    "VECTOR": "VECTOR",
    "RGBA": "VECTOR",
    "BOOLEAN": "BOOLEAN",
    "INT": "INT",
    "MATRIX": "MATRIX",
    "GEOMETRY": "GEOMETRY",
}
"""A socket's type -> the Switch (and Capture Attribute) type that carries its value."""


def is_constant(value):
    """Whether ``value`` is a constant (not a socket, not driven): operations on it fold in Python."""
    return not isinstance(value, (bpy.types.NodeSocket, Driven))


def kind_of(value):
    """The Switch type that carries ``value`` (a socket or a constant)."""
    if isinstance(value, bpy.types.NodeSocket):
        return SWITCH_TYPES[value.type]
    if isinstance(value, (bool, np.bool_)):
        return "BOOLEAN"
    if isinstance(value, (tuple, list, np.ndarray)):
        return "VECTOR"
    return "FLOAT"


def socket_value(socket, value):
    """The constant ``value`` as ``socket``'s default value (a colour gets alpha 1)."""
    if isinstance(value, (tuple, list, np.ndarray)):
        values = [float(c) for c in value]
        if len(socket.default_value) == 4 and len(values) == 3:
            values.append(1.0)
        return values
    if socket.type == "BOOLEAN":
        return bool(value)
    if socket.type == "INT":
        return int(value)
    if socket.type in {"VECTOR", "RGBA"}:
        return [float(value)] * len(socket.default_value)
    return float(value) if isinstance(value, (int, float, np.floating, np.integer)) else value


def new_interface(tree, inputs, outputs):
    """Give ``tree`` the sockets (name, kind, default[, description[, socket settings]]) of
    ``inputs`` and ``outputs`` (float inputs with a description have a minimum of 0 unless their
    settings say otherwise)."""
    for items, in_out in ((inputs, "INPUT"), (outputs, "OUTPUT")):
        for item in items:
            name, kind, default = item[:3]
            socket = tree.interface.new_socket(name, in_out=in_out, socket_type=SOCKET_TYPES[kind])
            if len(item) > 3:
                socket.description = item[3]
            if default is not None and hasattr(socket, "default_value"):
                socket.default_value = default
            if kind == "FLOAT" and in_out == "INPUT" and len(item) > 3:
                socket.min_value = 0.0
            for key, value in (item[4] if len(item) > 4 else {}).items():
                setattr(socket, key, value)
