# SPDX-License-Identifier: GPL-3.0-or-later
"""The Geometry Nodes backend of ``codim_addon.equations`` (``codim_addon.builder.Builder``, as
``numpy_builder.NumpyBuilder`` is its numpy one): each builder operation becomes one of Blender's
nodes (Math, Vector Math, Compare, Boolean Math, Switch, the matrix nodes; the field and strand
operations are :mod:`fields`'), inside a labelled Frame per equation (:meth:`NodeBuilder.frame`),
with MODEL.md's variable names as node labels (:meth:`NodeBuilder.name`); a described
``equations.Group`` becomes a node group, built once and shared (:meth:`NodeBuilder.call`,
:func:`build_group`: found again by its content hash, ``text.content_hash``), laid out by
``layout.layout``. Operations on constants are evaluated in Python (constant folding), a Switch on a
constant condition is its branch. Sockets are returned as they are; Python numbers, bools and
3-tuples are constants; ``drivers.Driven`` is a constant that a plain driver keeps equal to an RNA
property, evaluated by Blender without Python.
"""

import contextlib

import bpy
import numpy as np

from ...codim_addon.numpy_builder import NumpyBuilder
from ..data import ndstore
from .drivers import Driven, plain_driver
from .fields import FieldOperations
from .layout import layout
from .sockets import is_constant, kind_of, new_interface, socket_value
from .text import content_hash

GROUP_TAG = ndstore.NODE_GROUP
HASH_TAG = ndstore.NODE_HASH

_CONSTANTS = NumpyBuilder()
"""Evaluates an operation whose arguments are all constants, in Python (constant folding): the
numpy backend's value is the node's, and no node is made."""


class NodeBuilder(FieldOperations):
    """Builds into ``tree``; ``groups`` caches the node groups of described ``equations.Group``s
    (shared by the builders of one build, so each is built once)."""

    def __init__(self, tree, groups=None):
        self.tree = tree
        self.groups = {} if groups is None else groups
        self._frames = []
        self.drivers = []
        self._curve_nodes = {}

    # -------------------------------------------------------------------------------- structure

    def node(self, idname, inputs=(), **props):
        node = self.tree.nodes.new(idname)
        if self._frames:
            node.parent = self._frames[-1]
        for key, value in props.items():
            setattr(node, key, value)
        for key, value in inputs:
            self.set(node.inputs[key], value)
        return node

    def set(self, socket, value):
        if isinstance(value, bpy.types.NodeSocket):
            if value.id_data != self.tree:
                raise ValueError(f"{value.node.name}.{value.name} is in {value.id_data.name}, not {self.tree.name}")
            self.tree.links.new(value, socket)
        elif isinstance(value, Driven):
            socket.default_value = socket_value(socket, value.default)
            self.drive(socket, value)
        elif isinstance(value, tuple) and any(isinstance(c, Driven) for c in value):
            socket.default_value = socket_value(socket, [c.default if isinstance(c, Driven) else c for c in value])
            for c in value:
                if isinstance(c, Driven):
                    self.drive(socket, c)
        elif value is not None:
            socket.default_value = socket_value(socket, value)

    def drive(self, socket, value):
        """A plain driver keeping ``socket``'s value equal to ``value.id``'s ``value.path``."""
        node = socket.node
        index = list(node.inputs).index(socket) if not socket.is_output else None
        path = f'nodes["{node.name}"].inputs[{index}].default_value'
        if socket.is_output:
            path = f'nodes["{node.name}"].outputs[0].default_value'
        index = value.index if value.index >= 0 else None
        self.drivers.append(plain_driver(self.tree, path, index, value.id_type, value.id, value.path))

    @staticmethod
    def output(node, name):
        socket = next((s for s in node.outputs if s.name == name and s.enabled), None)
        if socket is None:
            raise LookupError(f"node {node.bl_idname} has no enabled output {name!r}")
        return socket

    @staticmethod
    def input(node, name):
        socket = next((s for s in node.inputs if s.name == name and s.enabled), None)
        if socket is None:
            raise LookupError(f"node {node.bl_idname} has no enabled input {name!r}")
        return socket

    @contextlib.contextmanager
    def frame(self, label):
        """Nodes made inside the block go into a Frame labelled ``label`` (nested blocks nest)."""
        frame = self.tree.nodes.new("NodeFrame")
        frame.label = label
        frame.name = label
        frame.label_size = 16
        if self._frames:
            frame.parent = self._frames[-1]
        self._frames.append(frame)
        try:
            yield frame
        finally:
            self._frames.pop()
            if not any(n.parent == frame for n in self.tree.nodes):
                self.tree.nodes.remove(frame)

    def name(self, value, label):
        """Label the node making ``value`` (a MODEL.md variable name; a group node's label names
        its group until then); constants stay as they are."""
        if isinstance(value, bpy.types.NodeSocket) and (
            not value.node.label or value.node.label == _group_label(value.node)
        ):
            value.node.label = label
        return value

    def call(self, group, **inputs):
        """The described ``group`` (``equations.Group``) as a group node: built once per build (or
        found, when a group of the same content exists), linked to ``inputs``."""
        tree = self.groups.get(group.name)
        if tree is None:
            tree = build_group(group, self.groups)
        node = self.node("GeometryNodeGroup", node_tree=tree)
        node.label = _group_label(node)
        for name, _kind, _default in group.inputs:
            self.set(node.inputs[name], inputs[name])
        return {name: node.outputs[name] for name, _kind, _default in group.outputs}

    # -------------------------------------------------------------------------------- operations

    def _on_constants(self, operation, *args):
        """The numpy backend's ``operation`` of ``args`` when all are constants, else None."""
        if all(is_constant(a) for a in args):
            value = getattr(_CONSTANTS, operation)(*args)
            value = np.asarray(value)
            if value.dtype == bool:
                return bool(value.reshape(-1)[0])
            return tuple(float(c) for c in value.reshape(-1)) if value.size == 3 else float(value.reshape(-1)[0])
        return None

    def _math(self, numpy, operation, *args, clamp=False):
        constant = self._on_constants(numpy, *args)
        if constant is not None:
            return constant
        node = self.node("ShaderNodeMath", operation=operation, use_clamp=clamp)
        for i, a in enumerate(args):
            self.set(node.inputs[i], a)
        if operation == "LOGARITHM":
            node.inputs[1].default_value = float(np.e)
        return node.outputs[0]

    def _vec(self, numpy, operation, *args, scale=None):
        constant = self._on_constants(numpy, *args) if scale is None else self._on_constants(numpy, *args, scale)
        if constant is not None:
            return constant
        node = self.node("ShaderNodeVectorMath", operation=operation)
        for i, a in enumerate(args):
            self.set(node.inputs[i], a)
        if scale is not None:
            self.set(self.input(node, "Scale"), scale)
        scalar = operation in {"DOT_PRODUCT", "LENGTH"}
        return self.output(node, "Value" if scalar else "Vector")

    def add(self, a, b):
        return self._math("add", "ADD", a, b)

    def sub(self, a, b):
        return self._math("sub", "SUBTRACT", a, b)

    def mul(self, a, b):
        return self._math("mul", "MULTIPLY", a, b)

    def div(self, a, b):
        return self._math("div", "DIVIDE", a, b)

    def mul_add(self, a, b, c):
        return self._math("mul_add", "MULTIPLY_ADD", a, b, c)

    def maximum(self, a, b):
        return self._math("maximum", "MAXIMUM", a, b)

    def minimum(self, a, b):
        return self._math("minimum", "MINIMUM", a, b)

    def absolute(self, a):
        return self._math("absolute", "ABSOLUTE", a)

    def sqrt(self, a):
        return self._math("sqrt", "SQRT", a)

    def inverse_sqrt(self, a):
        return self._math("inverse_sqrt", "INVERSE_SQRT", a)

    def power(self, a, b):
        return self._math("power", "POWER", a, b)

    def floor(self, a):
        return self._math("floor", "FLOOR", a)

    def exp(self, a):
        return self._math("exp", "EXPONENT", a)

    def log(self, a):
        return self._math("log", "LOGARITHM", a)

    def cos(self, a):
        return self._math("cos", "COSINE", a)

    def sin(self, a):
        return self._math("sin", "SINE", a)

    def clamp01(self, a):
        constant = self._on_constants("clamp01", a)
        if constant is not None:
            return constant
        return self._math("maximum", "MAXIMUM", a, 0.0, clamp=True)

    def _compare(self, numpy, operation, a, b):
        constant = self._on_constants(numpy, a, b)
        if constant is not None:
            return constant
        node = self.node("FunctionNodeCompare", data_type="FLOAT", operation=operation)
        self.set(node.inputs[0], a)
        self.set(node.inputs[1], b)
        if operation == "EQUAL":
            self.input(node, "Epsilon").default_value = 0.0
        return node.outputs[0]

    def greater(self, a, b):
        return self._compare("greater", "GREATER_THAN", a, b)

    def less_equal(self, a, b):
        return self._compare("less_equal", "LESS_EQUAL", a, b)

    def equal(self, a, b):
        return self._compare("equal", "EQUAL", a, b)

    def _boolean(self, operation, *args):
        if all(is_constant(a) for a in args):
            return {"AND": all, "OR": any}.get(operation, lambda a: not a[0])(args)
        if operation == "OR" and any(is_constant(a) and a for a in args):
            return True
        if operation == "OR" and any(is_constant(a) for a in args):
            return next(a for a in args if not is_constant(a))
        if operation == "AND" and any(is_constant(a) and not a for a in args):
            return False
        if operation == "AND" and any(is_constant(a) for a in args):
            return next(a for a in args if not is_constant(a))
        node = self.node("FunctionNodeBooleanMath", operation=operation)
        for i, a in enumerate(args):
            self.set(node.inputs[i], a)
        return node.outputs[0]

    def logical_and(self, a, b):
        return self._boolean("AND", a, b)

    def logical_or(self, a, b):
        return self._boolean("OR", a, b)

    def logical_not(self, a):
        return self._boolean("NOT", a)

    def select(self, condition, if_true, if_false):
        if is_constant(condition):
            return if_true if condition else if_false
        kinds = {kind_of(v) for v in (if_false, if_true) if v is not None}
        kind = next(k for k in ("GEOMETRY", "MATRIX", "VECTOR", "FLOAT", "INT", "BOOLEAN") if k in kinds)
        node = self.node("GeometryNodeSwitch", input_type=kind)
        self.set(node.inputs[0], condition)
        self.set(node.inputs[1], if_false)  # Switch's False socket
        self.set(node.inputs[2], if_true)
        return node.outputs[0]

    def combine(self, x, y, z):
        if all(is_constant(c) for c in (x, y, z)):
            return (float(x), float(y), float(z))
        return self.node("ShaderNodeCombineXYZ", [(0, x), (1, y), (2, z)]).outputs[0]

    def separate(self, v):
        if is_constant(v):
            return tuple(float(c) for c in v)
        return tuple(self.node("ShaderNodeSeparateXYZ", [(0, v)]).outputs[:3])

    def dot(self, a, b):
        return self._vec("dot", "DOT_PRODUCT", a, b)

    def length(self, a):
        return self._vec("length", "LENGTH", a)

    def unit(self, a):
        return self.vscale(a, self.inverse_sqrt(self.dot(a, a)))

    def vadd(self, a, b):
        return self._vec("vadd", "ADD", a, b)

    def vsub(self, a, b):
        return self._vec("vsub", "SUBTRACT", a, b)

    def vmul(self, a, b):
        return self._vec("vmul", "MULTIPLY", a, b)

    def vscale(self, a, s):
        return self._vec("vscale", "SCALE", a, scale=s)

    def vmul_add(self, a, b, c):
        return self._vec("vmul_add", "MULTIPLY_ADD", a, b, c)

    def vmaximum(self, a, b):
        return self._vec("vmaximum", "MAXIMUM", a, b)

    def vminimum(self, a, b):
        return self._vec("vminimum", "MINIMUM", a, b)

    def cross(self, a, b):
        return self._vec("cross", "CROSS_PRODUCT", a, b)

    def transform_point(self, matrix, p):
        if matrix is None:
            return p
        return self.node("FunctionNodeTransformPoint", [(0, p), (1, matrix)]).outputs[0]

    def transform_direction(self, matrix, d):
        if matrix is None:
            return d
        return self.node("FunctionNodeTransformDirection", [(0, d), (1, matrix)]).outputs[0]

    def invert(self, matrix):
        return self.node("FunctionNodeInvertMatrix", [(0, matrix)]).outputs[0]

    def transpose(self, matrix):
        return self.node("FunctionNodeTransposeMatrix", [(0, matrix)]).outputs[0]


def _group_label(node):
    """The label a group node of a described group has until :meth:`NodeBuilder.name` names it."""
    tree = getattr(node, "node_tree", None)
    return tree.get(GROUP_TAG, tree.name).removeprefix("Codim ") if tree is not None else None


# ------------------------------------------------------------------------------------------------
# groups


def fill(tree, inputs, outputs, function, groups):
    """Build ``function(b, **group inputs)`` (a dict of outputs) into the empty ``tree``."""
    b = NodeBuilder(tree, groups)
    group_in = b.node("NodeGroupInput")
    values = {item[0]: group_in.outputs[item[0]] for item in inputs}
    results = function(b, **values)
    group_out = b.node("NodeGroupOutput")
    for item in outputs:
        b.set(group_out.inputs[item[0]], results[item[0]])
    layout(tree)
    return b


_digests = {}
"""``equations.Group`` name -> the content hash of its group as this session builds it."""


def _existing(name, digest, exclude=None):
    return next(
        (
            t
            for t in bpy.data.node_groups
            if t != exclude and t.get(GROUP_TAG) == name and t.get(HASH_TAG) == digest and t.library is None
        ),
        None,
    )


def build_group(group, groups):
    """The node group of the described ``group``: an existing one of the same content, or the
    one just built (once per session, the content is known and a group of it is reused without
    building). Recorded in ``groups``."""
    tree = _existing(group.name, _digests[group.name]) if group.shared and group.name in _digests else None
    if tree is not None:
        groups[group.name] = tree
        return tree
    tree = bpy.data.node_groups.new(group.name, "GeometryNodeTree")
    tree[GROUP_TAG] = group.name
    try:
        tree.description = group.description
        new_interface(tree, group.inputs, group.outputs)
        fill(tree, group.inputs, group.outputs, group.function, groups)
    except BaseException:
        bpy.data.node_groups.remove(tree)
        raise
    if group.shared:  # one group of this content serves every build
        digest = _digests[group.name] = content_hash(tree)
        same = _existing(group.name, digest, exclude=tree)
        if same is not None:
            bpy.data.node_groups.remove(tree)
            tree = same
        else:
            tree[HASH_TAG] = digest
    groups[group.name] = tree
    return tree
