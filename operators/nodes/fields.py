# SPDX-License-Identifier: GPL-3.0-or-later
"""The node builder's operations on the geometry being evaluated, beyond arithmetic: its named
attributes (:meth:`FieldOperations.attribute`, ``exists``), values captured once
(:meth:`~FieldOperations.capture`) and read at other points (``at_point``: Evaluate at Index), and
the structure of strands (``strand_first``, ``strand_size``, ``curve_offset``, ``strand_step``,
``per_strand``: Points of Curve, Offset Point in Curve, Spline Parameter, Evaluate on Domain). A
mixin of ``node_builder.NodeBuilder``, whose ``node``, ``set``, ``input``, ``output`` and
arithmetic it uses; the nodes a build needs once (a strand's points, a point's index) are made once
per builder."""

import bpy

from .sockets import is_constant, kind_of


class FieldOperations:
    """The ``codim_addon.builder.Builder`` operations on fields and strands, as Geometry Nodes."""

    def at_point(self, value, index):
        """``value`` (a field, evaluated on the points) at the point ``index``: Evaluate at Index."""
        if is_constant(value):
            return value
        kind = "FLOAT_VECTOR" if kind_of(value) == "VECTOR" else "FLOAT"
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
        key = (
            "offset",
            offset if is_constant(offset) else offset.node.name,
            None if start is None else start.node.name,
        )
        node = self._cached(key, lambda: self.node("GeometryNodeOffsetPointInCurve"))
        self.set(self.input(node, "Offset"), offset)
        if start is not None:
            self.set(self.input(node, "Point Index"), start)
        return self.output(node, "Point Index"), self.output(node, "Is Valid Offset")

    def per_strand(self, values):
        """``values`` (3 scalar fields the same on every point of a strand: they read the strand's
        data, and points at its ends) evaluated once per strand, not per point: one Evaluate on
        Domain (Curve) of their vector, read back on the points."""
        if all(is_constant(v) for v in values):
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
        fields = [v for v in values if not is_constant(v)]
        if not fields or self.geometry is None:
            return list(values)
        node = self.node("GeometryNodeCaptureAttribute", domain="POINT")
        for i, value in enumerate(fields):
            node.capture_items.new(self._CAPTURE_TYPES[kind_of(value)], f"v{i}")
        self.set(node.inputs[0], self.geometry)
        for i, value in enumerate(fields):
            self.set(self.input(node, f"v{i}"), value)
        self.geometry = node.outputs[0]
        captured = iter([self.output(node, f"v{i}") for i in range(len(fields))])
        return [v if is_constant(v) else next(captured) for v in values]

    def attribute(self, name, kind="FLOAT_VECTOR"):
        """The named attribute ``name`` of the geometry being evaluated (0 where it has none)."""
        return self.node("GeometryNodeInputNamedAttribute", [("Name", name)], data_type=kind).outputs[0]

    def exists(self, name):
        """Whether the geometry being evaluated has the attribute ``name``."""
        node = self.node("GeometryNodeInputNamedAttribute", [("Name", name)], data_type="FLOAT")
        return self.output(node, "Exists")
