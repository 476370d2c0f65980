# SPDX-License-Identifier: GPL-3.0-or-later
"""The Geometry Nodes backend of ``codim_addon.equations``: each builder operation becomes one of
Blender's nodes (Math, Vector Math, Compare, Boolean Math, Switch, the matrix nodes), inside a
labelled Frame per equation (:meth:`NodeBuilder.frame`), with MODEL.md's variable names as node
labels (:meth:`NodeBuilder.name`); a described ``equations.Group`` becomes a node group, built once
and shared (:meth:`NodeBuilder.call`). Operations on constants are folded in Python, a Switch on a
constant condition is its branch. :func:`layout` places a tree's nodes left to right by their depth
in the sum; :func:`dump` prints a tree (and the groups it uses) as text, whose hash
(:func:`content_hash`) is a group's version. Sockets are returned as they are; Python numbers,
bools and 3-tuples are constants; :class:`Driven` is a constant that a plain (non-expression)
driver keeps equal to an RNA property, evaluated by Blender without Python.
"""

import contextlib
import hashlib
from dataclasses import dataclass

import bpy
import numpy as np

from ...codim_addon.numpy_builder import NumpyBuilder
from ..data import ndstore

GROUP_TAG = ndstore.NODE_GROUP
HASH_TAG = ndstore.NODE_HASH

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
_SWITCH_TYPES = {
    "VALUE": "FLOAT",
    "VECTOR": "VECTOR",
    "RGBA": "VECTOR",
    "BOOLEAN": "BOOLEAN",
    "INT": "INT",
    "MATRIX": "MATRIX",
    "GEOMETRY": "GEOMETRY",
}
_FOLD = NumpyBuilder()


@dataclass(frozen=True)
class Driven:
    """A constant kept equal to ``id.path`` (``index`` for one component of an array) by a driver."""

    id_type: str
    id: object
    path: str
    default: object
    index: int = -1


ACTIVE_SCENE = "ACTIVE_SCENE"
"""``plain_driver``'s id type for the scene being evaluated (a Context Property variable, Blender
3.6 and newer): the driver names no scene, so each scene that draws the owner gives its own value,
and appending the owner brings no scene along."""


def plain_driver(owner, path, index, id_type, source, source_path):
    """A driver (no Python) keeping ``owner``'s ``path`` (component ``index``, or None) equal to
    ``source``'s ``source_path`` (with ``id_type`` :data:`ACTIVE_SCENE`: the evaluated scene's, no
    ``source``), through an identity F-curve: Blender 5 gives a new driver the keys (0, 0) and
    (1, 1), which snap values within 1e-4 of them (:func:`make_identity`)."""
    owner.driver_remove(path, -1 if index is None else index)
    fcurve = owner.driver_add(path) if index is None else owner.driver_add(path, index)
    make_identity(fcurve)
    driver = fcurve.driver
    driver.type = "AVERAGE"
    variable = driver.variables.new()
    target = variable.targets[0]
    if id_type == ACTIVE_SCENE:
        variable.type = "CONTEXT_PROP"
        target.context_property = ACTIVE_SCENE
    else:
        variable.type = "SINGLE_PROP"
        target.id_type = id_type
        target.id = source
    target.data_path = source_path
    return fcurve


def reads_scene(variable, path_prefix=""):
    """Whether a driver variable reads a scene's ``path_prefix...``: a scene it names, or the
    evaluated one (:data:`ACTIVE_SCENE`)."""
    target = variable.targets[0]
    if not target.data_path.startswith(path_prefix):
        return False
    if variable.type == "CONTEXT_PROP":
        return target.context_property == ACTIVE_SCENE
    return variable.type == "SINGLE_PROP" and target.id_type == "SCENE"


def expression_driver(owner, path, index, expression, variables):
    """A driver keeping ``owner``'s ``path`` (component ``index``, or None) equal to ``expression``
    of ``variables`` ((name, id type, id, data path) each), through an identity F-curve. The
    expression must be a simple one (arithmetic, comparisons, ``a if c else b``, min, max), which
    Blender evaluates without Python, so it plays where scripts may not run."""
    owner.driver_remove(path, -1 if index is None else index)
    fcurve = owner.driver_add(path) if index is None else owner.driver_add(path, index)
    make_identity(fcurve)
    driver = fcurve.driver
    driver.type = "SCRIPTED"
    for name, id_type, source, source_path in variables:
        variable = driver.variables.new()
        variable.name = name
        variable.type = "SINGLE_PROP"
        variable.targets[0].id_type = id_type
        variable.targets[0].id = source
        variable.targets[0].data_path = source_path
    driver.expression = expression
    return fcurve


def make_identity(fcurve):
    """Make a driver's F-curve pass its driver's value through exactly: no keys (Blender 5's
    default (0, 0), (1, 1) return exactly 0 for values within 1e-4 of 0), only a new Generator
    modifier (the identity polynomial 0 + 1 x, what Blender 4 gives a new driver)."""
    fcurve.keyframe_points.clear()
    for modifier in list(fcurve.modifiers):
        fcurve.modifiers.remove(modifier)
    fcurve.modifiers.new("GENERATOR")


def has_default_keys(fcurve):
    """Whether a driver's F-curve maps its value through Blender 5's default keys (0, 0), (1, 1)
    and nothing else (a driver Codim made before :func:`make_identity`)."""
    points = [tuple(point.co) for point in fcurve.keyframe_points]
    return points == [(0.0, 0.0), (1.0, 1.0)] and not len(fcurve.modifiers)


def repair_drivers(owner, prefix=""):
    """Make identity (:func:`make_identity`) ``owner``'s plain drivers on paths starting with
    ``prefix`` that still map through Blender 5's default keys (made by Codim before it cleared
    them, in files saved then). Returns how many it repaired."""
    anim = getattr(owner, "animation_data", None)
    repaired = 0
    for fcurve in anim.drivers if anim is not None else ():
        driver = fcurve.driver
        plain = driver.type == "AVERAGE" and len(driver.variables) == 1
        plain = plain and driver.variables[0].type in {"SINGLE_PROP", "CONTEXT_PROP"}
        settings = [v.targets[0].data_path.startswith('["codim_') for v in driver.variables]
        plain = plain or (driver.type == "SCRIPTED" and bool(settings) and all(settings))  # p's expression
        if plain and fcurve.data_path.startswith(prefix) and has_default_keys(fcurve):
            make_identity(fcurve)
            repaired += 1
    return repaired


def _constant(value):
    return not isinstance(value, (bpy.types.NodeSocket, Driven))


def _kind(value):
    """The Switch type that carries ``value`` (a socket or a constant)."""
    if isinstance(value, bpy.types.NodeSocket):
        return _SWITCH_TYPES[value.type]
    if isinstance(value, (bool, np.bool_)):
        return "BOOLEAN"
    if isinstance(value, (tuple, list, np.ndarray)):
        return "VECTOR"
    return "FLOAT"


class NodeBuilder:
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
            socket.default_value = _socket_value(socket, value.default)
            self.drive(socket, value)
        elif isinstance(value, tuple) and any(isinstance(c, Driven) for c in value):
            socket.default_value = _socket_value(socket, [c.default if isinstance(c, Driven) else c for c in value])
            for c in value:
                if isinstance(c, Driven):
                    self.drive(socket, c)
        elif value is not None:
            socket.default_value = _socket_value(socket, value)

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

    def _fold(self, operation, *args):
        if all(_constant(a) for a in args):
            value = getattr(_FOLD, operation)(*args)
            value = np.asarray(value)
            if value.dtype == bool:
                return bool(value.reshape(-1)[0])
            return tuple(float(c) for c in value.reshape(-1)) if value.size == 3 else float(value.reshape(-1)[0])
        return None

    def _math(self, fold, operation, *args, clamp=False):
        folded = self._fold(fold, *args)
        if folded is not None:
            return folded
        node = self.node("ShaderNodeMath", operation=operation, use_clamp=clamp)
        for i, a in enumerate(args):
            self.set(node.inputs[i], a)
        if operation == "LOGARITHM":
            node.inputs[1].default_value = float(np.e)
        return node.outputs[0]

    def _vec(self, fold, operation, *args, scale=None):
        folded = self._fold(fold, *args) if scale is None else self._fold(fold, *args, scale)
        if folded is not None:
            return folded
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
        folded = self._fold("clamp01", a)
        if folded is not None:
            return folded
        return self._math("maximum", "MAXIMUM", a, 0.0, clamp=True)

    def _compare(self, fold, operation, a, b):
        folded = self._fold(fold, a, b)
        if folded is not None:
            return folded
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
        if all(_constant(a) for a in args):
            return {"AND": all, "OR": any}.get(operation, lambda a: not a[0])(args)
        if operation == "OR" and any(_constant(a) and a for a in args):
            return True
        if operation == "OR" and any(_constant(a) for a in args):
            return next(a for a in args if not _constant(a))
        if operation == "AND" and any(_constant(a) and not a for a in args):
            return False
        if operation == "AND" and any(_constant(a) for a in args):
            return next(a for a in args if not _constant(a))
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
        if _constant(condition):
            return if_true if condition else if_false
        kinds = {_kind(v) for v in (if_false, if_true) if v is not None}
        kind = next(k for k in ("GEOMETRY", "MATRIX", "VECTOR", "FLOAT", "INT", "BOOLEAN") if k in kinds)
        node = self.node("GeometryNodeSwitch", input_type=kind)
        self.set(node.inputs[0], condition)
        self.set(node.inputs[1], if_false)  # Switch's False socket
        self.set(node.inputs[2], if_true)
        return node.outputs[0]

    def combine(self, x, y, z):
        if all(_constant(c) for c in (x, y, z)):
            return (float(x), float(y), float(z))
        return self.node("ShaderNodeCombineXYZ", [(0, x), (1, y), (2, z)]).outputs[0]

    def separate(self, v):
        if _constant(v):
            return tuple(float(c) for c in v)
        return tuple(self.node("ShaderNodeSeparateXYZ", [(0, v)]).outputs[:3])

    # -------------------------------------------------------------------------------- curves

    def at_point(self, value, index):
        """``value`` (a field, evaluated on the points) at the point ``index``: Evaluate at Index."""
        if _constant(value):
            return value
        kind = "FLOAT_VECTOR" if _kind(value) == "VECTOR" else "FLOAT"
        node = self.node("GeometryNodeFieldAtIndex", data_type=kind, domain="POINT")
        self.set(self.input(node, "Index"), index)
        self.set(self.input(node, "Value"), value)
        return self.output(node, "Value")

    def _cached(self, key, make):
        if key not in self._curve_nodes:
            self._curve_nodes[key] = make()
        return self._curve_nodes[key]

    def _strand_points(self):
        def make():
            curve = self.node("GeometryNodeCurveOfPoint")
            return self.node("GeometryNodePointsOfCurve", [("Curve Index", self.output(curve, "Curve Index"))])

        return self._cached("points", make)

    def strand_first(self):
        """The index of the first point of each point's strand: Curve of Point, Points of Curve."""
        return self.output(self._strand_points(), "Point Index")

    def strand_size(self):
        """The number of points of each point's strand."""
        return self.output(self._strand_points(), "Total")

    def curve_offset(self, offset, start=None):
        """(the index of the point ``offset`` along the strand from ``start`` (default: each point),
        whether it lies on the strand, or the strand is cyclic): Offset Point in Curve."""
        key = ("offset", offset if _constant(offset) else offset.node.name, None if start is None else start.node.name)
        node = self._cached(key, lambda: self.node("GeometryNodeOffsetPointInCurve"))
        self.set(self.input(node, "Offset"), offset)
        if start is not None:
            self.set(self.input(node, "Point Index"), start)
        return self.output(node, "Point Index"), self.output(node, "Is Valid Offset")

    def per_strand(self, values):
        """``values`` (3 scalar fields the same on every point of a strand: they read the strand's
        data, and points at its ends) evaluated once per strand, not per point: one Evaluate on
        Domain (Curve) of their vector, read back on the points."""
        if all(_constant(v) for v in values):
            return list(values)
        node = self.node("GeometryNodeFieldOnDomain", data_type="FLOAT_VECTOR", domain="CURVE")
        self.set(self.input(node, "Value"), self.combine(*values))
        return list(self.separate(self.output(node, "Value")))

    def strand_step(self, offset):
        """(the index of the point ``offset`` (a constant) along each point's strand, whether it
        lies on the strand; where not, the point's own index): the point's place on its strand
        (Spline Parameter's Index) against the strand's size (Spline Length's Point Count), cheaper
        than Offset Point in Curve, and never wrapping (Blender's cyclic flag unread: Codim closes a
        strand by repeating its first point, ``objects.close_strands``). The index is Integer
        Math's (Blender 4.3 on) or Offset Point in Curve's (4.2, whose Math would round indices
        above 2^24)."""
        offset = int(offset)
        local = self.output(self._cached("local", lambda: self.node("GeometryNodeSplineParameter")), "Index")
        size = self.output(self._cached("size", lambda: self.node("GeometryNodeSplineLength")), "Point Count")
        valid = True
        if offset < 0:
            valid = self.greater(local, -offset - 0.5)
        if offset > 0:
            valid = self.logical_and(valid, self.greater(self.sub(size, offset + 0.5), local))
        index = self.output(self._cached("index", lambda: self.node("GeometryNodeInputIndex")), "Index")
        if hasattr(bpy.types, "FunctionNodeIntegerMath"):
            moved = self.node("FunctionNodeIntegerMath", [(0, index), (1, offset)], operation="ADD").outputs[0]
        else:
            moved, _ = self.curve_offset(float(offset))
        return self.select(valid, moved, index), valid

    geometry = None
    """The geometry the fields are evaluated on, where :meth:`capture` stores what it captures."""

    _CAPTURE_TYPES = {"FLOAT": "FLOAT", "VECTOR": "VECTOR", "INT": "INT", "BOOLEAN": "BOOLEAN"}

    def capture(self, values):
        """``values`` (fields) evaluated once on :attr:`geometry`'s points and kept (Capture
        Attribute), so fields read at other points (:meth:`at_point`) read them, not evaluate
        them again per lookup. Returns the captured values (constants as they are)."""
        fields = [v for v in values if not _constant(v)]
        if not fields or self.geometry is None:
            return list(values)
        node = self.node("GeometryNodeCaptureAttribute", domain="POINT")
        for i, value in enumerate(fields):
            node.capture_items.new(self._CAPTURE_TYPES[_kind(value)], f"v{i}")
        self.set(node.inputs[0], self.geometry)
        for i, value in enumerate(fields):
            self.set(self.input(node, f"v{i}"), value)
        self.geometry = node.outputs[0]
        captured = iter([self.output(node, f"v{i}") for i in range(len(fields))])
        return [v if _constant(v) else next(captured) for v in values]

    def attribute(self, name, kind="FLOAT_VECTOR"):
        """The named attribute ``name`` of the geometry being evaluated (0 where it has none)."""
        return self.node("GeometryNodeInputNamedAttribute", [("Name", name)], data_type=kind).outputs[0]

    def exists(self, name):
        """Whether the geometry being evaluated has the attribute ``name``."""
        node = self.node("GeometryNodeInputNamedAttribute", [("Name", name)], data_type="FLOAT")
        return self.output(node, "Exists")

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

    def matmul(self, a, b):
        return self.node("FunctionNodeMatrixMultiply", [(0, a), (1, b)]).outputs[0]


def _group_label(node):
    """The label a group node of a described group has until :meth:`NodeBuilder.name` names it."""
    tree = getattr(node, "node_tree", None)
    return tree.get(GROUP_TAG, tree.name).removeprefix("Codim ") if tree is not None else None


def _socket_value(socket, value):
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


# ------------------------------------------------------------------------------------------------
# groups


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


# ------------------------------------------------------------------------------------------------
# layout and text


def layout(tree, dx=220.0, dy=170.0):
    """Place the nodes left to right by their depth (the longest chain of links from the group's
    input), each column top to bottom by Frame and then creation order, so every Frame is a band."""
    nodes = [n for n in tree.nodes if n.bl_idname != "NodeFrame"]
    inputs = {n.name: [] for n in nodes}
    for link in tree.links:
        inputs[link.to_node.name].append(link.from_node.name)
    depth = {}

    def column(name, seen=()):
        if name not in depth:
            depth[name] = 1 + max((column(f, (*seen, name)) for f in inputs[name] if f not in seen), default=-1)
        return depth[name]

    for n in nodes:
        column(n.name)
    last = max(depth.values(), default=0)
    for n in nodes:
        if n.bl_idname == "NodeGroupOutput":
            depth[n.name] = last + 1
    frames = [n.name for n in tree.nodes if n.bl_idname == "NodeFrame"]
    order = {n.name: i for i, n in enumerate(nodes)}

    def band(n):
        return frames.index(n.parent.name) + 1 if n.parent is not None else 0

    rows = {}
    for n in sorted(nodes, key=lambda n: (depth[n.name], band(n), order[n.name])):
        row = rows.get(depth[n.name], 0)
        rows[depth[n.name]] = row + 1
        n.location = (dx * depth[n.name], -dy * row)


def _value(socket):
    value = getattr(socket, "default_value", None)
    if value is None:
        return None
    if isinstance(value, (bool, int, str)):
        return repr(value)
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, bpy.types.ID):
        return f"<{value.name}>"
    try:
        return "(" + ", ".join(f"{float(c):.6g}" for c in value) + ")"
    except TypeError:
        return None


_PROPS = ("operation", "data_type", "input_type", "domain", "transform_space", "use_clamp", "component")


def dump(tree, seen=None):
    """``tree`` as text: its interface, each node (type, label, Frame, settings, unlinked inputs
    that are set), links and drivers, then each group it uses, once."""
    seen = set() if seen is None else seen
    seen.add(tree.name)
    lines = [f"tree {tree.get(GROUP_TAG, tree.name)!r}"]
    for item in tree.interface.items_tree:
        if item.item_type == "SOCKET":
            lines.append(f"  {item.in_out.lower()} {item.name!r} {item.socket_type}")
    names = {n.name: f"n{i}" for i, n in enumerate(tree.nodes)}
    used = []
    for n in tree.nodes:
        parts = [names[n.name], n.bl_idname]
        if n.label:
            parts.append(f"label={n.label!r}")
        if n.parent is not None:
            parts.append(f"in={names[n.parent.name]}")
        for prop in _PROPS:
            if hasattr(n, prop):
                parts.append(f"{prop}={getattr(n, prop)}")
        if getattr(n, "node_tree", None) is not None:
            parts.append(f"group={n.node_tree.get(GROUP_TAG, n.node_tree.name)!r}")
            used.append(n.node_tree)
        lines.append("  " + " ".join(str(p) for p in parts))
        for i, s in enumerate(n.inputs):
            if s.enabled and not s.is_linked and not s.hide_value:
                value = _value(s)
                if value is not None:
                    lines.append(f"    in {i} {s.name!r} = {value}")
    for link in tree.links:
        a, b = link.from_node, link.to_node
        lines.append(
            f"  link {names[a.name]}.{list(a.outputs).index(link.from_socket)} -> "
            f"{names[b.name]}.{list(b.inputs).index(link.to_socket)}"
        )
    if tree.animation_data is not None:
        for fcurve in tree.animation_data.drivers:
            for v in fcurve.driver.variables:
                t = v.targets[0]
                node_path = fcurve.data_path
                for name, short in names.items():
                    node_path = node_path.replace(f'nodes["{name}"]', f"{short}")
                target = t.id.name if t.id is not None else None
                source = f"{t.id_type} {target!r}" if v.type != "CONTEXT_PROP" else t.context_property
                lines.append(f"  driver {node_path}[{fcurve.array_index}] <- {source} {t.data_path}")
    for sub in used:
        if sub.name not in seen:
            lines.extend(dump(sub, seen).splitlines())
    return "\n".join(lines)


def content_hash(tree):
    """A short hash of :func:`dump`: the version of a group is its content."""
    return hashlib.sha256(dump(tree).encode()).hexdigest()[:16]
