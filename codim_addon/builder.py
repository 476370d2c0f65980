"""The builder interface, written down once: the operations MODEL.md's description (``equations``,
``nd_equations``) is written in, and what each means. Two backends implement :class:`Builder`:
``numpy_builder.NumpyBuilder`` evaluates each operation at once on numpy arrays (the reference the
core tests hold to ``model``), and the Blender layer's node builder emits each as Geometry Nodes
(the live trees). Values are per-point fields or single values, mixed as Geometry Nodes mixes them;
scalars and 3-vectors are distinct kinds (the ``v`` operations take vectors); matrices are 4 x 4
acting on column vectors, None the identity. Divisions, square roots and logarithms are safe as
Blender's math nodes are (0 where undefined). Tests hold both backends to this interface, signature
by signature, and the description to it: it calls nothing else.
"""

import inspect
from typing import Protocol


class Builder(Protocol):
    # structure: what the tree reads like
    def frame(self, label):
        """A context manager: what is built inside belongs to one equation's Frame, ``label``."""

    def name(self, value, label):
        """``value`` labelled ``label`` (a named reroute in the tree); returns the value."""

    def call(self, group, **inputs):
        """``group`` (an ``equations.Group``) applied to ``inputs``: a dict of its outputs."""

    # scalars (and, elementwise, vectors)
    def add(self, a, b):
        """a + b"""

    def sub(self, a, b):
        """a - b"""

    def mul(self, a, b):
        """a b"""

    def div(self, a, b):
        """a / b, 0 where b = 0"""

    def mul_add(self, a, b, c):
        """a b + c"""

    def maximum(self, a, b):
        """max(a, b)"""

    def minimum(self, a, b):
        """min(a, b)"""

    def absolute(self, a):
        """|a|"""

    def sqrt(self, a):
        """sqrt(a), 0 for a <= 0"""

    def inverse_sqrt(self, a):
        """1 / sqrt(a), 0 for a <= 0"""

    def power(self, a, b):
        """a^b, 0 for a negative a and a fractional b"""

    def floor(self, a):
        """floor(a)"""

    def exp(self, a):
        """e^a"""

    def log(self, a):
        """ln(a), 0 for a <= 0"""

    def cos(self, a):
        """cos(a)"""

    def sin(self, a):
        """sin(a)"""

    def clamp01(self, a):
        """a clamped to [0, 1]"""

    # comparisons and logic
    def greater(self, a, b):
        """a > b"""

    def less_equal(self, a, b):
        """a <= b"""

    def equal(self, a, b):
        """a == b"""

    def logical_and(self, a, b):
        """a and b"""

    def logical_or(self, a, b):
        """a or b"""

    def logical_not(self, a):
        """not a"""

    def select(self, condition, if_true, if_false):
        """``if_true`` where ``condition`` holds, else ``if_false`` (numpy.where's order; the node
        builder links them to Switch's True and False sockets)."""

    def capture(self, values):
        """``values`` (a list) kept as evaluated, so later reads do not evaluate them again."""

    # vectors
    def combine(self, x, y, z):
        """The vector (x, y, z)."""

    def separate(self, v):
        """The components (x, y, z) of ``v``."""

    def dot(self, a, b):
        """a . b"""

    def length(self, a):
        """|a|"""

    def unit(self, a):
        """a / |a|, 0 for a zero vector"""

    def vadd(self, a, b):
        """a + b"""

    def vsub(self, a, b):
        """a - b"""

    def vmul(self, a, b):
        """a * b componentwise"""

    def vscale(self, a, s):
        """s a"""

    def vmul_add(self, a, b, c):
        """a * b + c componentwise"""

    def vmaximum(self, a, b):
        """max(a, b) componentwise"""

    def vminimum(self, a, b):
        """min(a, b) componentwise"""

    def cross(self, a, b):
        """a x b"""

    # matrices (4 x 4, acting on column vectors; None the identity)
    def transform_point(self, matrix, p):
        """M p, translation included"""

    def transform_direction(self, matrix, d):
        """M d, translation left out"""

    def invert(self, matrix):
        """M^-1"""

    # curves: per-point values with the structure of strands (indices are per-point scalars)
    def strand_first(self):
        """The index of the first point of each point's strand (Points of Curve)."""

    def strand_size(self):
        """The number of points of each point's strand."""

    def curve_offset(self, offset, start=None):
        """(the index of the point ``offset`` along the strand from ``start``, default each point,
        whether it lies on the strand), wrapping on closed strands (Offset Point in Curve)."""

    def strand_step(self, offset):
        """(the index of the point ``offset`` along each point's strand, whether it lies on the
        strand; where not, the point's own index), never wrapping."""

    def per_strand(self, values):
        """``values`` (a list), the same on every point of a strand, evaluated once per strand."""

    def at_point(self, value, index):
        """The per-point ``value`` at the point ``index`` (Evaluate at Index)."""


OPERATIONS = tuple(name for name in vars(Builder) if not name.startswith("_"))
"""The operations of :class:`Builder`, in the order written above."""


def mismatches(backend):
    """What the class ``backend`` lacks of :class:`Builder`: a sentence per operation it does not
    have, or has with other parameters (names, kinds and defaults, ``self`` included)."""
    found = []
    for name in OPERATIONS:
        mine = getattr(backend, name, None)
        if mine is None:
            found.append(f"{backend.__name__} has no {name}")
            continue
        want, got = inspect.signature(getattr(Builder, name)), inspect.signature(mine)
        if list(want.parameters.values()) != list(got.parameters.values()):
            found.append(f"{backend.__name__}.{name}{got} is not Builder.{name}{want}")
    return found
