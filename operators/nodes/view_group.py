# SPDX-License-Identifier: GPL-3.0-or-later
"""The "Codim View" modifier's node group: the n-D view (and the n-space light) of a Codim n-D object
as Geometry Nodes. One group per n and kind ("Codim View 4D surface", "... curve", "... fur"),
shared, known by its content hash (``node_builder.build_group``): ``codim_addon.nd_equations``
emitted by ``node_builder``. It reads the stored n-D points and derivatives (``codim_p{i}``,
``codim_d{j}_{i}``), rotates them by the modifier's angles (one input per coordinate plane,
``projection.plane_names(n)``), projects them (perspective with the eye distance, or orthographic)
to the positions Blender draws, keeps the pushed-forward tangents as ``ndstore.TANGENT`` (a curve's
unit) for live shading in 3-space and flags points at or behind an eye (``ndstore.BEHIND``; they are
drawn at the origin, never NaN) and the folds of a surface (``ndstore.FOLDED``). n-D fur keeps its
n-D points but no derivatives: its group ("fur") stores the bake's polyline tangents of the
projected strands and each strand's root normal, its stored n-D root tangent plane pushed forward
(``nd_equations.fur_view``), which live shading's conditioning and coat read, and lights fibres in
n-space by the polyline tangents of the rotated n-D strands; in the viewport it draws the strands as
the polylines they are lit as (not Catmull-Rom curves, which Blender evaluates at 12 points a
segment after every turn). With "Lit in n-Space" on it also stores ``codim_shading``: MODEL.md's
sum in n-space with the n-D light. ``view_nodes`` puts the group on objects and keeps its inputs."""

import contextlib

import numpy as np

from ...codim_addon import equations, frames, nd_equations
from ...codim_addon.projection import AXIS_LETTERS, DEFAULT_DISTANCE, plane_names
from ..data import codim_modifiers, ndstore
from . import node_builder, shading_nodes

_FOLD = np.format_float_scientific(frames.FOLD, trim="-", exp_digits=1)
"""``frames.FOLD`` as the fold's Frame label writes it ("1e-4")."""

DEFAULT_LIGHT = (0.7, 0.6, 0.38, 0.0, 0.0, 0.0, 0.0, 0.0)
"""``Scene.codim.light_direction``'s default: the light of the paper's Illustration 1."""

_GEOMETRY = ("Geometry", "GEOMETRY", None)
_ANGLE = {"subtype": "ANGLE", "min_value": -3.4028234663852886e38}
_ANY = {"min_value": -3.4028234663852886e38}
MATERIAL = tuple(shading_nodes.MATERIAL)
"""The live modifier's inputs that the n-space light takes too (``shading_nodes.INPUTS``)."""

ORTHOGRAPHIC, EYE, LIT, STRENGTH = "Orthographic", "Eye Distance", "Lit in n-Space", "Light Strength"
SELF_SHADOWING = "Self-Shadowing"


def light_name(i):
    return f"Light {AXIS_LETTERS[i]}"


def planes(n):
    """The names of the view's angle inputs: ``projection.plane_names(n)``; none for n = 3, where
    Blender's own rotation turns the object."""
    return plane_names(n) if n > 3 else []


def inputs(n):
    """The group's inputs for n-space: the angles, the projection, the n-D light, the material."""
    angles = [(name, "FLOAT", 0.0, f"Rotation angle in the {name} plane of {n}-space", _ANGLE) for name in planes(n)]
    toward = "of the direction toward the n-D light"
    light = [
        (light_name(i), "FLOAT", DEFAULT_LIGHT[i], f"Component {AXIS_LETTERS[i]} {toward}", _ANY) for i in range(n)
    ]
    material = [item for item in shading_nodes.INPUTS if item[0] in MATERIAL or (n == 3 and item[0] == SELF_SHADOWING)]
    return (
        _GEOMETRY,
        *angles,
        (ORTHOGRAPHIC, "BOOLEAN", False, "Drop each extra axis instead of projecting it through an eye"),
        (EYE, "FLOAT", DEFAULT_DISTANCE, "Distance of the n-D eye along each extra axis", {"min_value": 0.01}),
        (LIT, "BOOLEAN", False, "Store MODEL.md's sum in n-space, lit by the n-D light, as codim_shading"),
        *light,
        (STRENGTH, "FLOAT", 1.0, "Intensity I_source of the n-D light"),
        *material,
    )


FUR, STRANDS = "fur", "strands"
"""The kind of the group of n-D fur: strands with n-D points and no derivatives (``fur_view``)."""


def kind_name(k):
    return {1: "curve", 2: "surface", FUR: FUR, STRANDS: "curve without derivatives"}.get(k, f"k = {k}")


def group_name(n, k):
    return f"{codim_modifiers.VIEW_GROUP_PREFIX} {n}D {kind_name(k)}"


def _read(b, n, k):
    """The stored n-D point x and, for a k-manifold, its derivatives; for fur its strand's n-D root
    tangent plane (CURVE domain, read on the points)."""
    with b.frame("the stored n-D point and derivatives"):
        x = [b.name(b.attribute(ndstore.POSITION.format(i), "FLOAT"), f"x_{i + 1}") for i in range(n)]
        rows, name = (2, ndstore.ROOT_FRAME) if k in (FUR, STRANDS) else (k, ndstore.DERIVATIVE)
        rows = [[b.attribute(name.format(j, i), "FLOAT") for i in range(n)] for j in range(rows)]
    return x, rows


def _function(n, k):
    def function(b, **g):
        if k in (FUR, STRANDS):
            return _strands_function(b, n, k, g)
        x, rows = _read(b, n, k)
        angles = [g[name] for name in planes(n)]
        rx, rd, point, tangents, behind = nd_equations.view(
            b, x=x, derivatives=rows, angles=angles, orthographic=g[ORTHOGRAPHIC], d=g[EYE]
        )
        drawn = _draw(b, g["Geometry"], n, point, behind)
        geometry = _for_3_space(b, drawn, n, k, tangents)
        return {"Geometry": b.select(g[LIT], _lit(b, drawn, n, k, g, rx, rd), geometry)}

    return function


def _strands_function(b, n, k, g):
    """The view of n-D strands without derivatives (fur, or curves): lit in n-space, what
    :func:`nd_equations.strand_view` gives; else what lighting in 3-space reads. Each is built on
    a geometry of its own, so what one captures is never kept for the other."""
    x, rows = _read(b, n, k)
    orthographic, d = g[ORTHOGRAPHIC], g[EYE]
    angles = [g[name] for name in planes(n)]
    closable = k == STRANDS
    b.geometry = g["Geometry"]  # where the strands' neighbours are captured
    with b.frame("lit in n-space: the strands' view"):
        rx, rd, point, behind = nd_equations.strand_view(
            b, x=x, angles=angles, orthographic=orthographic, d=d, closable=closable
        )
    lit = _lit(b, _draw(b, b.geometry, n, point, behind), n, k, g, rx, rd)
    with b.frame("fur or curves: what the data keeps"):
        fur = b.name(b.exists(ndstore.ROOT_NORMAL), "fur")
        stored = [b.name(c, "n_stored") for c in b.separate(b.attribute(ndstore.ROOT_NORMAL))]
        kept = (stored, b.exists(ndstore.ROOT_FRAME.format(0, 0)))
    b.geometry = g["Geometry"]
    _, _, point, tangents, normal, behind = nd_equations.fur_view(
        b, x=x, root_frame=rows, angles=angles, orthographic=orthographic, d=d, fur=fur, stored_normal=kept,
        closable=closable,
    )  # fmt: skip
    geometry = _for_3_space(b, _draw(b, b.geometry, n, point, behind), n, k, tangents, normal)
    geometry = b.select(g[LIT], lit, geometry)
    return {"Geometry": _polylines(b, geometry) if k == FUR else geometry}


def _polylines(b, geometry):
    """In the viewport, fur's strands drawn as the polylines they are lit as (``frames.polyline_tangents``),
    not as Blender's default Catmull-Rom curves: those Blender evaluates at 12 points a segment after
    every turn (on 1,000,000 strands of 3 points, 25,000,000 points: most of a live turn). Codim's
    fur is straight in n-space, and so in 3-space (a projection keeps lines), where both draw the
    same line. A render keeps the curves' own type; curves without derivatives keep it always."""
    with b.frame("in the viewport: drawn as polylines"):
        poly = b.node("GeometryNodeCurveSplineType", [("Curve", geometry)], spline_type="POLY")
        viewport = b.node("GeometryNodeIsViewport").outputs[0]
        return b.select(viewport, poly.outputs[0], geometry)


def _draw(b, geometry, n, point, behind):
    """``geometry`` drawn at the 3-space points (n > 3; in 3-space the object is drawn as its
    data), with the points at or behind an eye flagged."""
    with b.frame("what Blender draws: P") if n > 3 else contextlib.nullcontext():
        if n > 3:
            node = b.node("GeometryNodeSetPosition", [("Geometry", geometry)])
            b.set(node.inputs["Position"], b.combine(*point))
            geometry = node.outputs[0]
        if behind is not False:
            geometry = _store(b, geometry, ndstore.BEHIND, behind, "BOOLEAN")
    return geometry


def _for_3_space(b, geometry, n, k, tangents, normal=None):
    """What live shading in 3-space reads (not evaluated while the object is lit in n-space): the
    tangents (a fibre's unit, as ``view_projection._write_tangents`` keeps it), root normals, folds."""
    if n <= 3:
        return geometry
    with b.frame("for the light in 3-space: the tangents, root normals, folds"):
        for j, t in enumerate(tangents):
            t = b.combine(*t)
            if k in (1, FUR, STRANDS):
                t = b.unit(t)
            geometry = _store(b, geometry, ndstore.TANGENT.format(j), t, "FLOAT_VECTOR")
        if normal is not None:
            geometry = _store(b, geometry, ndstore.ROOT_NORMAL, b.combine(*normal), "FLOAT_VECTOR")
        if k == 2:
            geometry = _store(b, geometry, ndstore.FOLDED, _folded(b, tangents), "BOOLEAN")
        geometry = _store(b, geometry, ndstore.REST, b.node("GeometryNodeInputPosition").outputs[0], "FLOAT_VECTOR")
    return geometry


def _lit(b, geometry, n, k, g, rx, rd):
    """``geometry`` with MODEL.md's sum in n-space (``codim_shading``) of the rotated point ``rx``
    and its rotated derivatives (or strand tangent) ``rd``."""
    frame = nd_equations.orthonormal(b, rd)
    v = nd_equations.view_direction(b, rx, g[ORTHOGRAPHIC], g[EYE])
    material = shading_nodes.material_of(g)
    light = _light(b, [g[light_name(i)] for i in range(n)])
    intensity = g[STRENGTH]
    if (n, k) == (3, 2):  # a surface of codimension 1 shadows itself, as the bake lights it
        intensity = b.mul(intensity, _one_sided(b, frame, light, g[SELF_SHADOWING]))
    colour = nd_equations.shade(b, frame=frame, v=v, light=light, intensity=intensity, material=material)
    with b.frame("lit in n-space: codim_shading"):
        return _store(b, geometry, ndstore.SHADING, colour, "FLOAT_COLOR")


def _light(b, light):
    """The n-D light's direction divided by its largest component (``nd_equations.shade`` makes it
    unit): so components near 1e20, whose squares overflow float32, light as the bake's unit
    vector in float64 does (a zero light stays zero)."""
    with b.frame("l / max |l_i|: the light's squares finite in float32"):
        largest = b.absolute(light[0])
        for c in light[1:]:
            largest = b.maximum(largest, b.absolute(c))
        largest = b.name(largest, "max |l_i|")
        return [b.div(c, b.select(b.greater(largest, 0.0), largest, 1.0)) for c in light]


def _folded(b, tangents):
    """Where the projection folds the surface: its pushed-forward tangents (nearly) dependent, so it
    has no normal there (``frames.FOLD``, MODEL.md eq. 6b: lit in 3-space by its drawn normal)."""
    with b.frame(f"where the projection folds the surface: |t_0 x t_1| <= {_FOLD} max(|t_0|, |t_1|)^2"):
        _, _, folded = equations.fold(b, b.combine(*tangents[0]), b.combine(*tangents[1]))
        return folded


def _one_sided(b, frame, light, self_shadowing):
    """w = [n . l > 0] with Self-Shadowing on (eq. 6a), n the unit normal of the tangent rows
    turned to the side of Blender's vertex normal (``equations.to_side``: the face winding's side,
    outward on a closed surface, as ``gather.outward`` turns the bake's); else 1."""
    with b.frame("eq. 6a: a closed surface lit on its outward side"):
        normal = b.unit(b.cross(b.combine(*frame[0]), b.combine(*frame[1])))
        vertex = b.node("GeometryNodeInputNormal").outputs[0]
        outward = equations.to_side(b, normal, vertex)
        lit = equations.one_sided(b, b.dot(outward, b.unit(b.combine(*light))))
        return b.name(b.select(self_shadowing, lit, 1.0), "w")


def _store(b, geometry, name, value, kind):
    node = b.node("GeometryNodeStoreNamedAttribute", [(0, geometry)], data_type=kind, domain="POINT")
    b.set(node.inputs["Name"], name)
    b.set(b.input(node, "Value"), value)
    return node.outputs[0]


def description(n, k):
    """The described group of the view of a k-manifold in n-space (an ``equations.Group``);
    k = ``FUR`` for n-D fur."""
    return equations.Group(
        group_name(n, k),
        inputs=inputs(n),
        outputs=(_GEOMETRY,),
        function=_function(n, k),
        description=f"The n-D view of a {kind_name(k)} in {n}-space, and its light in n-space (MODEL.md)",
    )


def build(n, k):
    """The node group of the view of a k-manifold (or ``FUR``) in n-space, built once (or found)."""
    return node_builder.build_group(description(n, k), {})
