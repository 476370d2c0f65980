"""The numpy backend of ``equations`` (``builder.Builder``): each operation evaluated at once on numpy
arrays, with the safe conventions of Blender's math nodes (a division by 0 gives 0, the inverse
square root of 0 gives 0, the square root and logarithm of a non-positive number 0), so the values
equal what the node tree computes. Per-point scalars have shape (N, 1), vectors (N, 3); single
values are Python numbers, shape (1,) scalars, (3,) vectors and (4, 4) matrices (None, an unlinked
matrix socket, is the identity), so numpy's broadcasting mixes them as Geometry Nodes mixes fields
and single values. A condition that is a single value picks its branch; a per-point one selects per
point. Frames and labels are no-ops, groups are plain calls. ``dtype`` float64 (the default) is the
exact reference; float32 is Blender's precision. ``strands`` (counts (S,), closed flags (S,) or a
bool) gives per-point values the structure of curves for ``curve_offset``, ``strand_step``,
``strand_first``, ``strand_size`` and ``at_point`` (the nodes' Offset Point in Curve, Spline
Parameter, Points of Curve and Evaluate at Index).
"""

import contextlib

import numpy as np


class NumpyBuilder:
    def __init__(self, dtype=np.float64, strands=None):
        self.dtype = np.dtype(dtype)
        self._strands = None
        if strands is not None:
            counts, cyclic = strands
            counts = np.asarray(counts, dtype=np.int64)
            cyclic = np.broadcast_to(np.asarray(cyclic, dtype=bool), counts.shape)
            first = np.repeat(np.cumsum(counts) - counts, counts)
            total = np.repeat(counts, counts)
            closed = np.repeat(cyclic, counts)
            self._strands = (first, total, closed, np.arange(len(first)) - first)

    def _a(self, x):
        if isinstance(x, np.ndarray) and x.dtype == bool:
            return x
        return np.asarray(x, dtype=self.dtype)

    # structure: nothing to build
    def frame(self, label):
        return contextlib.nullcontext()

    def name(self, value, label):
        return value

    def call(self, group, **inputs):
        return group.function(self, **inputs)

    # curves: the strand structure of per-point values (indices are (N, 1) like any scalar)
    def _topology(self):
        if self._strands is None:
            raise ValueError("this NumpyBuilder has no strands: give it strands=(counts, cyclic)")
        return self._strands

    def _index(self, index):
        return np.rint(np.broadcast_to(self._a(index), (len(self._topology()[0]), 1))[:, 0]).astype(np.int64)

    def strand_first(self):
        """The index of the first point of each point's strand (Points of Curve)."""
        return self._a(self._topology()[0][:, None])

    def strand_size(self):
        """The number of points of each point's strand."""
        return self._a(self._topology()[1][:, None])

    def curve_offset(self, offset, start=None):
        """(the index of the point ``offset`` along the strand from ``start`` (default: each point),
        whether it lies on the strand; wrapping on strands closed as Blender closes them, ``cyclic``):
        Offset Point in Curve. Where it does not exist the index is ``start``'s."""
        first, total, closed, _ = self._topology()
        start = np.arange(len(first)) if start is None else self._index(start)
        offset = self._index(offset)
        base, size = first[start], total[start]
        moved = start - base + offset
        inside = (moved >= 0) & (moved < size)
        valid = inside | closed[start]
        index = np.where(valid, base + np.mod(moved, np.maximum(size, 1)), start)
        return self._a(index[:, None]), valid[:, None]

    def per_strand(self, values):
        """Values the same on every point of a strand, evaluated once per strand: as they are."""
        return list(values)

    def strand_step(self, offset):
        """(the index of the point ``offset`` along each point's strand, whether it lies on the
        strand; where not, the point's own index), never wrapping (``cyclic`` unread)."""
        first, total, _, place = self._topology()
        moved = place + int(offset)
        valid = (moved >= 0) & (moved < total)
        index = np.where(valid, np.arange(len(first)) + int(offset), np.arange(len(first)))
        return self._a(index[:, None]), valid[:, None]

    def at_point(self, value, index):
        """``value`` (per point) at the point ``index``: Evaluate at Index."""
        value = self._a(value)
        return value[self._index(index)] if value.ndim and value.shape[0] > 1 else value

    # scalars (and, elementwise, vectors)
    def add(self, a, b):
        return self._a(a) + self._a(b)

    def sub(self, a, b):
        return self._a(a) - self._a(b)

    def mul(self, a, b):
        return self._a(a) * self._a(b)

    def div(self, a, b):
        a, b = np.broadcast_arrays(self._a(a), self._a(b))
        with np.errstate(all="ignore"):
            return np.where(b == 0, self.dtype.type(0), a / np.where(b == 0, 1, b))

    def mul_add(self, a, b, c):
        return self._a(a) * self._a(b) + self._a(c)

    def maximum(self, a, b):
        return np.maximum(self._a(a), self._a(b))

    def minimum(self, a, b):
        return np.minimum(self._a(a), self._a(b))

    def absolute(self, a):
        return np.abs(self._a(a))

    def sqrt(self, a):
        return np.sqrt(np.maximum(self._a(a), 0))

    def inverse_sqrt(self, a):
        a = self._a(a)
        with np.errstate(all="ignore"):
            return np.where(a > 0, 1 / np.sqrt(np.where(a > 0, a, 1)), self.dtype.type(0))

    def power(self, a, b):
        a, b = np.broadcast_arrays(self._a(a), self._a(b))
        with np.errstate(all="ignore"):
            return np.where((a < 0) & (b != np.round(b)), self.dtype.type(0), np.power(a, b))

    def floor(self, a):
        return np.floor(self._a(a))

    def exp(self, a):
        with np.errstate(over="ignore"):
            return np.exp(self._a(a))

    def log(self, a):
        a = self._a(a)
        with np.errstate(all="ignore"):
            return np.where(a > 0, np.log(np.where(a > 0, a, 1)), self.dtype.type(0))

    def cos(self, a):
        return np.cos(self._a(a))

    def sin(self, a):
        return np.sin(self._a(a))

    def clamp01(self, a):
        return np.clip(self._a(a), 0, 1)

    # comparisons and logic
    def greater(self, a, b):
        return np.asarray(self._a(a) > self._a(b))

    def less_equal(self, a, b):
        return np.asarray(self._a(a) <= self._a(b))

    def equal(self, a, b):
        return np.asarray(self._a(a) == self._a(b))

    def logical_and(self, a, b):
        return np.logical_and(a, b)

    def logical_or(self, a, b):
        return np.logical_or(a, b)

    def logical_not(self, a):
        return np.logical_not(a)

    def select(self, condition, if_true, if_false):
        c = np.asarray(condition)
        if c.size == 1:
            return self._a(if_true if bool(c.reshape(-1)[0]) else if_false)
        return np.where(c, self._a(if_true), self._a(if_false))

    def capture(self, values):
        """Values kept once evaluated: arrays already are."""
        return list(values)

    # vectors
    def combine(self, x, y, z):
        parts = np.broadcast_arrays(*(self._a(c) for c in (x, y, z)))
        return np.concatenate([np.reshape(c, c.shape[:-1] + (1,)) if c.ndim else c.reshape(1) for c in parts], axis=-1)

    def separate(self, v):
        v = self._a(v)
        return tuple(v[..., i : i + 1] for i in range(3))

    def dot(self, a, b):
        return np.sum(self._a(a) * self._a(b), axis=-1, keepdims=True)

    def length(self, a):
        return np.sqrt(self.dot(a, a))

    def unit(self, a):
        return self._a(a) * self.inverse_sqrt(self.dot(a, a))

    def vadd(self, a, b):
        return self._a(a) + self._a(b)

    def vsub(self, a, b):
        return self._a(a) - self._a(b)

    def vmul(self, a, b):
        return self._a(a) * self._a(b)

    def vscale(self, a, s):
        return self._a(a) * self._a(s)

    def vmul_add(self, a, b, c):
        return self._a(a) * self._a(b) + self._a(c)

    def vmaximum(self, a, b):
        return np.maximum(self._a(a), self._a(b))

    def vminimum(self, a, b):
        return np.minimum(self._a(a), self._a(b))

    def cross(self, a, b):
        return np.cross(self._a(a), self._a(b))

    # matrices (4 x 4, acting on column vectors)
    def transform_point(self, matrix, p):
        if matrix is None:  # an unlinked matrix socket: the identity
            return self._a(p)
        m = self._a(matrix)
        return self._a(p) @ m[:3, :3].T + m[:3, 3]

    def transform_direction(self, matrix, d):
        if matrix is None:
            return self._a(d)
        return self._a(d) @ self._a(matrix)[:3, :3].T

    def invert(self, matrix):
        return np.linalg.inv(self._a(matrix))
