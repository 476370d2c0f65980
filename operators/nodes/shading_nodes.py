# SPDX-License-Identifier: GPL-3.0-or-later
"""The "Codim Shading" Geometry Nodes group: docs/MODEL.md's shading sum as described once in
``codim_addon.equations``, emitted as Blender's own nodes by ``node_builder``, so Blender's
compiled, multi-threaded evaluator lights what it draws (after every modifier, per object, in
every frame and render) with no Python running. The tests hold it to the numpy bake within 1/255.

Per scene two groups: "Codim Shading", the modifier's (its inputs are the object's settings,
:data:`INPUTS`), which splits the geometry into its mesh and its curves and stores on each the
colour of one "Codim Sum" group node (Fibre off and on); and "Codim Sum", the scene's: what is lit
read from Blender (this module: the object's space, its frame, fur's roots, the view, the falloff
centre) and then ``equations.shade``, whose lamp terms are one "Codim Lamp Term" group node per
lamp (the shared ``equations.LAMP_TERM``, with "Codim Split" inside), in "Codim Lamps 1-8" groups
of up to eight, each fed by the lamp's Object Info and plain drivers on its colour, power and spot
shape. The sum runs in the object's own space when
its transform is a similarity (``equations.similarity``, the bake's test), else in world space:
the choice is a Switch on one value at the sum's inputs, which Geometry Nodes evaluates lazily, as
it does the switches on Fibre, Specular and the coat. A surface's frame is Blender's vertex normal,
or for Codim objects the cross product of the pushed-forward analytic tangents kept as
``ndstore.TANGENT`` (turned outward by the vertex normal, MODEL.md eq. 6b); a fibre's a kept tangent (analytic,
or the bake's polyline tangent of hair drawn as its data) or, wherever the points it receives moved
from where those were computed (``ndstore.REST``), the same polyline tangent of the drawn points. Fur is
conditioned and attenuated by its stored root normals and coat depths, or, for hair from Blender's
own hair node groups and fur whose points moved, by the surface's vertex normals at each root
(Codim fur: by the triangle and weights it was grown at, :func:`_indexed_normal`; other hair: at
``surface_uv_coordinate``) and the strand's height above its root's tangent plane.

:func:`ensure_group` builds a scene's groups for its lamps (``scene_data.lamps``) whenever they
change (names and types), always into new groups that replace the old ones only once complete: a
failure part-way leaves the old ones working and raises :class:`BuildError`. A group's version is
its content: :func:`stale` compares a saved group's text dump (``node_builder.dump``) with what this
version builds, so a layout change rebuilds saved groups with no hand-kept number.
"""

import bpy

from ...codim_addon import equations, frames
from ..data import modifier_inputs, ndstore, subject
from . import node_builder
from .node_builder import Driven

GROUP_NAME = "Codim Shading"
SUM_NAME = "Codim Sum"
SCENE_TAG = ndstore.LIVE_SCENE
SIGNATURE_TAG = ndstore.LIVE_SIGNATURE  # see :func:`signature`


INPUTS = (
    # (name, kind, default, description)
    ("Color", "COLOR", (1.0, 0.25, 0.30, 1.0), "Base colour C of the diffuse and ambient terms"),
    ("Ambient", "FLOAT", 0.1, "Ambient coefficient k_a"),
    ("Diffuse", "FLOAT", 0.5, "Diffuse coefficient k_d"),
    ("Specular", "FLOAT", 0.0, "Specular coefficient k_s (0 skips the term)"),
    ("Shininess", "FLOAT", 20.0, "Specular exponent e"),
    ("Specular Color", "COLOR", (1.0, 1.0, 1.0, 1.0), "Colour C_s of the highlight"),
    ("Exponent", "FLOAT", 1.0, "Diffuse exponent p (eq. 5): p(k, 3) for automatic compensation"),
    ("Self-Shadowing", "BOOLEAN", True, "Surfaces lit one-sided (eq. 6a), fibres conditioned by their root (eq. 6)"),
    ("Density", "FLOAT", 0.0, "Coat density rho of fur (eq. 8); 0 turns attenuation off"),
    ("Analytic Frame", "BOOLEAN", False, "Use the tangents Codim keeps (analytic, or polyline)"),
    ("Root Normals", "INT", 0, "Fibres: 0 none, 1 stored with Codim fur, 2 sampled on the surface"),
    ("Surface", "OBJECT", None, "The surface hair grows from (for sampled root normals)"),
    ("UV Map", "STRING", "UVMap", "The surface's UV map that surface_uv_coordinate refers to"),
)

MATERIAL = {
    "Color": "C",
    "Ambient": "k_a",
    "Diffuse": "k_d",
    "Specular": "k_s",
    "Shininess": "e",
    "Specular Color": "C_s",
    "Exponent": "p",
}
"""The inputs that are the material, and MODEL.md's names for them."""


def material_of(g):
    """The material of a group's inputs ``g`` by MODEL.md's names (``equations.shade``'s ``material``)."""
    return {symbol: g[name] for name, symbol in MATERIAL.items()}


NSPACE = "n-Space"
_NSPACE = (NSPACE, "BOOLEAN", False, "Lit in n-space: keep the colour the Codim View modifier stores")

_GEOMETRY = ("Geometry", "GEOMETRY", None)
_SUM_INPUTS = (_GEOMETRY, *INPUTS, ("Fibre", "BOOLEAN", False, "Light the curves (fibres), not the mesh"))
_SUM_OUTPUTS = (("Colour", "VECTOR", (0.0, 0.0, 0.0)), ("Drawn Frames", "BOOLEAN", False))
_Z = (0.0, 0.0, 1.0)


class BuildError(RuntimeError):
    """Building a scene's shading groups failed; the groups it had are unchanged."""


def signature(scene, lamps):
    """What a scene's groups are built for: the lamps (name, type) and, without lamps, whether the
    default light follows a camera."""
    parts = [f"{lamp.name}:{lamp.data.type}" for lamp in lamps]
    if not lamps:
        parts.append(f"camera:{scene.camera is not None}")
    return "|".join(parts)


# ------------------------------------------------------------------------------------------------
# what is lit, read from Blender


def _space(b, M):
    """(similar, to_space, normal matrix, length scale): the sum's space is the object's own when
    its transform M is a similarity (``equations.similarity``), else world space."""
    columns = [b.transform_direction(M, axis) for axis in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), _Z)]
    similar, s = equations.similarity(b, *columns)
    with b.frame("the sum's space: the object's own when M is a similarity"):
        inverse = b.name(b.invert(M), "M^-1")
        to_space = b.name(b.select(similar, None, inverse), "world to space")
        normal_matrix = b.name(b.transpose(inverse), "M^-T")
        length = b.name(b.select(similar, 1.0, s), "length scale")
    return similar, to_space, normal_matrix, length


def _in_space(b, similar, matrix, value, unit=False, point=False):
    """``value`` (object space) in the sum's space: through ``matrix`` when it is world space."""
    world = b.transform_point(matrix, value) if point else b.transform_direction(matrix, value)
    return b.select(similar, b.unit(world) if unit else world, value)


def _as_data(b, g):
    """Whether the points the group receives are those the kept frames were computed from: every
    point at its stored rest position (``ndstore.REST``, bitwise, as the bake compares what is
    drawn with the data), found in one pass (the largest squared distance). A single value, so
    the Switches on it evaluate only the branch they take: modifiers before Codim's that move no
    point keep the fast path, any that moves one lights what is drawn; viewport and render each
    decide on what they evaluate."""
    with b.frame("drawn as its data: every P at its rest position"):
        rest = b.attribute(ndstore.REST)
        offset = b.vsub(b.node("GeometryNodeInputPosition").outputs[0], rest)
        largest = b.node("GeometryNodeAttributeStatistic", data_type="FLOAT", domain="POINT")
        b.set(largest.inputs["Geometry"], g["Geometry"])
        # a single value (a field would switch per point, evaluating both branches): no rest, moved
        b.set(b.input(largest, "Attribute"), b.select(b.exists(ndstore.REST), 1.0, b.dot(offset, offset)))
        return b.name(b.logical_not(b.greater(b.output(largest, "Max"), 0.0)), "as its data")


def _surface_frame(b, g, similar, M, NM, kept):
    """Unit outward normals: Blender's vertex normals m, or for Codim objects the kept analytic
    tangents' c = t_0 x t_1 turned outward as ``frames.outward_normals`` turns the bake's (MODEL.md
    eq. 6b: to m's side where m says it clearly, else to the side most of the surface takes; m
    where the tangents are dependent, a fold of the projection)."""
    with b.frame("surface: the unit normal f = n (eq. 6b)"):
        m = _in_space(b, similar, NM, b.node("GeometryNodeInputNormal").outputs[0], unit=True)
        t0 = _in_space(b, similar, M, b.attribute(ndstore.TANGENT.format(0)))
        t1 = _in_space(b, similar, M, b.attribute(ndstore.TANGENT.format(1)))
        c, size, fold = equations.fold(b, t0, t1)
        unit = b.vscale(c, b.div(1.0, b.select(fold, size, 1.0)))
        agree = b.name(b.dot(unit, m), "c . m")
        total = b.node("GeometryNodeAttributeStatistic", data_type="FLOAT", domain="POINT")
        b.set(total.inputs["Geometry"], g["Geometry"])
        b.set(b.input(total, "Attribute"), b.select(fold, agree, 0.0))
        most = b.name(b.select(b.greater(0.0, b.output(total, "Sum")), 1.0, -1.0), "most of the surface's side")
        clear = b.select(b.greater(0.0, agree), 1.0, -1.0)
        side = b.select(b.greater(frames.CLEAR, b.absolute(agree)), clear, most)
        analytic = b.select(fold, b.vscale(unit, side), m)
        return b.name(b.select(kept, m, analytic), "n")


def _fibre_frame(b, g, similar, M, kept):
    """Unit tangents: the ones Codim keeps (``ndstore.TANGENT``: the analytic tangents of its n-D
    curves, or the bake's polyline tangents of hair drawn as its data, kept in step by
    ``live_inputs``) where ``kept`` (the points are where they were computed), else the bake's
    polyline tangents of the drawn points (:func:`_strand_tangent`)."""
    with b.frame("fibre: the unit tangent f = t"):
        curve = _in_space(b, similar, M, _strand_tangent(b), unit=True)
        tangent = _in_space(b, similar, M, b.attribute(ndstore.TANGENT.format(0)), unit=True)
        return b.name(b.select(kept, curve, tangent), "t")


def _strand_tangent(b):
    """The tangent of the drawn strands as the bake computes it (``frames.polyline_tangents``): the
    chord-length central difference h_b e_f + h_f e_b, i.e. |b|^2 f + |f|^2 b of the chords f, b to
    the neighbours by index (wrapped on cyclic strands), the one chord at an open end; no capture,
    no evaluated curve."""
    with b.frame("fibre: chord-length central difference of the drawn points"):
        P = b.node("GeometryNodeInputPosition").outputs[0]
        index = b.node("GeometryNodeInputIndex").outputs[0]
        curve = b.node("GeometryNodeCurveOfPoint")
        i = b.output(curve, "Index in Curve")
        total = b.output(
            b.node("GeometryNodePointsOfCurve", [("Curve Index", b.output(curve, "Curve Index"))]), "Total"
        )
        first = b.sub(index, i)
        cyclic = b.attribute("cyclic", "BOOLEAN")
        after = b.select(b.greater(b.sub(total, 1.0), i), b.select(cyclic, i, 0.0), b.add(i, 1.0))
        before = b.select(b.greater(i, 0.0), b.select(cyclic, i, b.sub(total, 1.0)), b.sub(i, 1.0))
        ends = []
        for offset in (after, before):
            at = b.node("GeometryNodeFieldAtIndex", data_type="FLOAT_VECTOR", domain="POINT")
            b.set(at.inputs["Index"], b.add(first, offset))
            b.set(at.inputs["Value"], P)
            ends.append(at.outputs[0])
        f, back = b.vsub(ends[0], P), b.vsub(P, ends[1])
        ff, bb = b.dot(f, f), b.dot(back, back)
        central = b.vadd(b.vscale(f, bb), b.vscale(back, ff))
        inside = b.logical_and(b.greater(ff, 0.0), b.greater(bb, 0.0))
        return b.unit(b.name(b.select(inside, b.vadd(f, back), central), "h_b e_f + h_f e_b"))


def _indexed_normal(b, g, surface, normal):
    """The surface's vertex ``normal`` (a field on its points) at each root, by the triangle's
    vertices and barycentric weights stored at growth (``ndstore.ROOT_VERTEX``, ``ROOT_WEIGHTS``),
    once per strand, and whether it applies: stored, and the surface's evaluated mesh still has the
    vertices it was grown on (deformed, not remeshed)."""
    with b.frame("fur: the root normal by the root's triangle and weights"):
        geometry = b.output(surface, "Geometry")
        weights = b.separate(b.attribute(ndstore.ROOT_WEIGHTS))
        total = (0.0, 0.0, 0.0)
        for j, w in enumerate(weights):
            at = b.node("GeometryNodeSampleIndex", data_type="FLOAT_VECTOR", domain="POINT")
            b.set(at.inputs["Geometry"], geometry)
            b.set(b.input(at, "Value"), normal)
            b.set(at.inputs["Index"], b.attribute(ndstore.ROOT_VERTEX.format(j), "INT"))
            total = b.vadd(total, b.vscale(b.output(at, "Value"), w))
        per_strand = b.node("GeometryNodeFieldOnDomain", [(0, total)], domain="CURVE", data_type="FLOAT_VECTOR")
        same = True
        for name, counted, component in (
            (ndstore.SURFACE_POINTS, geometry, "MESH"),
            (ndstore.STRANDS, g["Geometry"], "CURVE"),
        ):
            size = b.node("GeometryNodeAttributeDomainSize", [(0, counted)], component=component)
            first = b.node("GeometryNodeSampleIndex", data_type="INT", domain="CURVE")
            b.set(first.inputs["Geometry"], g["Geometry"])
            b.set(b.input(first, "Value"), b.attribute(name, "INT"))  # 0 on hair grown otherwise
            count = b.output(size, "Point Count" if component == "MESH" else "Spline Count")
            same = b.logical_and(same, b.equal(count, b.output(first, "Value")))
        kept = b.node("GeometryNodeSampleIndex", data_type="BOOLEAN", domain="CURVE")
        b.set(kept.inputs["Geometry"], g["Geometry"])
        b.set(b.input(kept, "Value"), b.exists(ndstore.ROOT_WEIGHTS))  # one value, not a field
        return per_strand.outputs[0], b.logical_and(same, b.output(kept, "Value"))


def _roots(b, g, similar, M, NM, to_space, length, P, as_data):
    """Root normals n (unit) and coat depths h (world lengths) of fibres, stored with Codim fur or
    sampled on the surface at ``surface_uv_coordinate``. A stored depth is a displacement along the
    stored normal: in world space it scales by the length of that normal through M (the bake's
    ``transforms.fur_to_world``), by s in a similarity."""
    with b.frame("fur: root normal n and coat depth h"):
        local = b.attribute(ndstore.ROOT_NORMAL)  # unit as every writer stores it (tested)
        depth = b.maximum(b.attribute(ndstore.COAT_DEPTH, "FLOAT"), 0.0)
        stored_normal = _in_space(b, similar, NM, local, unit=True)
        stored_depth = b.mul(depth, b.select(similar, b.length(b.transform_direction(M, local)), length))

        surface = b.node("GeometryNodeObjectInfo", [("Object", g["Surface"])], transform_space="ORIGINAL")
        # the surface's vertex normals, interpolated inside the face (as fur.make_fur's roots are):
        # evaluated on the point domain, since 4.2 gives face normals on the face corners sampled
        vertex_normal = b.node(
            "GeometryNodeFieldOnDomain",
            [(0, b.node("GeometryNodeInputNormal").outputs[0])],
            domain="POINT",
            data_type="FLOAT_VECTOR",
        ).outputs[0]
        sample = b.node("GeometryNodeSampleUVSurface", data_type="FLOAT_VECTOR")
        b.set(sample.inputs["Mesh"], b.output(surface, "Geometry"))
        b.set(sample.inputs["Value"], vertex_normal)
        b.set(sample.inputs["Source UV Map"], b.attribute(g["UV Map"]))
        b.set(sample.inputs["Sample UV"], b.attribute("surface_uv_coordinate"))
        by_uv = b.node("GeometryNodeFieldOnDomain", [(0, b.output(sample, "Value"))], domain="CURVE")
        by_uv.data_type = "FLOAT_VECTOR"  # once per strand, not per point
        indexed, grown_here = _indexed_normal(b, g, surface, vertex_normal)
        found = b.select(grown_here, by_uv.outputs[0], indexed)
        surface_normal_matrix = b.transpose(b.invert(b.output(surface, "Transform")))
        to_here = b.select(similar, surface_normal_matrix, b.matmul(to_space, surface_normal_matrix))
        sampled_normal = b.unit(b.transform_direction(to_here, found))
        curve = b.node("GeometryNodeCurveOfPoint")
        points = b.node("GeometryNodePointsOfCurve", [("Curve Index", b.output(curve, "Curve Index"))])
        last = b.sub(b.sub(b.output(points, "Total"), 1.0), b.output(curve, "Index in Curve"))
        tip = b.node("GeometryNodeFieldAtIndex", data_type="FLOAT_VECTOR", domain="POINT")
        b.set(tip.inputs["Index"], b.add(b.node("GeometryNodeInputIndex").outputs[0], last))
        b.set(tip.inputs["Value"], P)
        sampled_depth = b.mul(b.maximum(b.dot(b.vsub(tip.outputs[0], P), sampled_normal), 0.0), length)

        # Codim fur whose points moved samples its surface, when it has one (an attached mesh)
        size = b.node("GeometryNodeAttributeDomainSize", [(0, b.output(surface, "Geometry"))])
        attached = b.greater(b.output(size, "Point Count"), 0.0)
        stored = b.equal(g["Root Normals"], float(subject.ROOT_STORED))
        moved = b.logical_and(b.logical_not(as_data), b.logical_and(attached, stored))
        on_surface = b.logical_or(b.equal(g["Root Normals"], float(subject.ROOT_SURFACE)), moved)
        normal = b.name(b.select(on_surface, stored_normal, sampled_normal), "n")
        return normal, b.name(b.select(on_surface, stored_depth, sampled_depth), "h")


def _view(b, scene, to_space, P):
    """Unit directions v toward the eye, in the sum's space: toward the Active Camera's position
    (perspective), or its +Z axis (orthographic, read through a driver on the camera's type)."""
    with b.frame("view: v toward the eye"):
        camera = b.node("GeometryNodeObjectInfo", transform_space="ORIGINAL")
        b.set(camera.inputs["Object"], b.node("GeometryNodeInputActiveCamera").outputs[0])
        active = scene.camera
        kind = {"ORTHO": 1.0, "PANO": 2.0}.get(getattr(active.data, "type", "") if active else "", 0.0)
        camera_type = b.node("ShaderNodeValue", label="Camera Type").outputs[0]
        b.set(camera_type, Driven(node_builder.ACTIVE_SCENE, None, "camera.data.type", kind))
        ortho = b.equal(camera_type, 1.0)  # 'PERSP' 0, 'ORTHO' 1, 'PANO' 2
        eye = b.transform_point(to_space, b.output(camera, "Location"))
        axis = b.transform_direction(to_space, b.transform_direction(b.output(camera, "Transform"), _Z))
        return b.name(b.select(ortho, b.unit(b.vsub(eye, P)), b.unit(axis)), "v")


def _centre(b, geometry, M):
    """The centre of the world bounding box of what is lit, where lamps' falloff is evaluated."""
    with b.frame("falloff at the world bounding box's centre"):
        statistic = b.node("GeometryNodeAttributeStatistic", data_type="FLOAT_VECTOR", domain="POINT")
        b.set(statistic.inputs["Geometry"], geometry)
        b.set(b.input(statistic, "Attribute"), b.transform_point(M, b.node("GeometryNodeInputPosition").outputs[0]))
        return b.name(b.vscale(b.vadd(b.output(statistic, "Min"), b.output(statistic, "Max")), 0.5), "centre")


def _lamp(b, lamp):
    """A scene lamp as ``equations.Lamp``: its Object Info and plain drivers on its light data."""
    data = lamp.data
    info = b.node("GeometryNodeObjectInfo", [("Object", lamp)], transform_space="ORIGINAL")
    info.label = lamp.name
    colour = tuple(Driven("LIGHT", data, f"color[{i}]", float(data.color[i]), i) for i in range(3))
    kind = equations.LAMP_TYPES[data.type]
    spot = {}
    if data.type == "SPOT":
        spot = {
            "spot_size": Driven("LIGHT", data, "spot_size", float(data.spot_size)),
            "spot_blend": Driven("LIGHT", data, "spot_blend", float(data.spot_blend)),
        }
    power = Driven("LIGHT", data, "energy", float(data.energy))
    return equations.Lamp(kind, colour, power, b.output(info, "Transform"), **spot)


def _default_lamp(b, scene):
    """``scene_data.default_light``: white, from the Active Camera's upper left, or the world's."""
    if scene.camera is None:
        return equations.default_lamp(None)
    camera = b.node("GeometryNodeObjectInfo", transform_space="ORIGINAL")
    b.set(camera.inputs["Object"], b.node("GeometryNodeInputActiveCamera").outputs[0])
    return equations.default_lamp(b.output(camera, "Transform"))


def _sum(scene, lamps):
    """The scene's "Codim Sum": what is lit, read from Blender, then ``equations.shade``."""

    def function(b, **g):
        fibre = g["Fibre"]
        M = b.output(b.node("GeometryNodeObjectInfo", transform_space="ORIGINAL"), "Transform")
        b.set(M.node.inputs["Object"], b.node("GeometryNodeSelfObject").outputs[0])
        similar, to_space, NM, length = _space(b, M)
        with b.frame("P: the points"):
            P = b.name(_in_space(b, similar, M, b.node("GeometryNodeInputPosition").outputs[0], point=True), "P")
        as_data = _as_data(b, g)
        kept = b.name(b.logical_and(g["Analytic Frame"], as_data), "kept frames")
        f = b.select(fibre, _surface_frame(b, g, similar, M, NM, kept), _fibre_frame(b, g, similar, M, kept))
        n, h = _roots(b, g, similar, M, NM, to_space, length, P, as_data)
        v = _view(b, scene, to_space, P)
        # each lamp's Object Info and drivers are made in the Lamps group that lights with it
        found = [lambda b, lamp=lamp: _lamp(b, lamp) for lamp in lamps] or [lambda b: _default_lamp(b, scene)]
        centre = (0.0, 0.0, 0.0)
        if any(lamp.data.type != "SUN" for lamp in lamps):
            centre = _centre(b, g["Geometry"], M)
        roots = b.logical_and(fibre, b.greater(g["Root Normals"], 0.5))
        material = {**material_of(g), "Root Normals": roots}
        colour = equations.shade(
            b,
            P=P,
            f=f,
            fibre=fibre,
            v=v,
            n=n,
            h=h,
            rho=g["Density"],
            lamps=found,
            material=material,
            to_space=to_space,
            centre=centre,
            self_shadowing=g["Self-Shadowing"],
        )
        stored_roots = b.logical_and(fibre, b.equal(g["Root Normals"], float(subject.ROOT_STORED)))
        drawn = b.logical_not(b.logical_and(as_data, b.logical_or(kept, stored_roots)))
        return {"Colour": colour, "Drawn Frames": drawn}

    return function


def _shading(sum_tree):
    """The modifier's "Codim Shading": the mesh and the curves each get the colour of the sum."""

    def function(b, **g):
        parts = b.node("GeometryNodeSeparateComponents", [(0, g["Geometry"])])
        join = b.node("GeometryNodeJoinGeometry")
        for component, fibre in (("Mesh", False), ("Curve", True)):
            with b.frame(f"{component.lower()}: shaded as {'fibres' if fibre else 'a surface'}"):
                node = b.node("GeometryNodeGroup", node_tree=sum_tree)
                node.label = f"Sum ({component.lower()})"
                geometry = b.output(parts, component)
                b.set(node.inputs["Geometry"], geometry)
                for item in INPUTS:
                    b.set(node.inputs[item[0]], g[item[0]])
                b.set(node.inputs["Fibre"], fibre)
                store = b.node("GeometryNodeStoreNamedAttribute", [(0, geometry)], data_type="FLOAT_COLOR")
                store.domain = "POINT"
                b.set(store.inputs["Name"], ndstore.SHADING)
                b.set(b.input(store, "Value"), node.outputs["Colour"])
                choice = b.node("GeometryNodeStoreNamedAttribute", [(0, store.outputs[0])], data_type="BOOLEAN")
                choice.domain = "POINT"
                b.set(choice.inputs["Name"], ndstore.DRAWN_FRAMES)
                b.set(b.input(choice, "Value"), node.outputs["Drawn Frames"])
                b.set(join.inputs[0], choice.outputs[0])
        for other in parts.outputs:
            if other.name not in {"Mesh", "Curve"} and other.enabled:
                b.set(join.inputs[0], other)
        with b.frame("lit in n-space by the Codim View modifier: its colour kept"):
            return {"Geometry": b.select(g[NSPACE], join.outputs[0], g["Geometry"])}

    return function


# ------------------------------------------------------------------------------------------------
# building, and swapping complete groups in


def _new_tree(name, tag, inputs, outputs, function, groups):
    tree = bpy.data.node_groups.new(name, "GeometryNodeTree")
    try:
        tree[node_builder.GROUP_TAG] = tag
        node_builder.new_interface(tree, inputs, outputs)
        node_builder.fill(tree, inputs, outputs, function, groups)
    except BaseException:
        bpy.data.node_groups.remove(tree)
        raise
    return tree


def _build(scene, lamps):
    """A new, complete pair (Codim Shading, Codim Sum) for ``scene`` lit by ``lamps``."""
    groups = {}
    sum_tree = _new_tree(f"{SUM_NAME} ({scene.name})", SUM_NAME, _SUM_INPUTS, _SUM_OUTPUTS, _sum(scene, lamps), groups)
    try:
        tree = _new_tree(
            GROUP_NAME, GROUP_NAME, (_GEOMETRY, *INPUTS, _NSPACE), (_GEOMETRY,), _shading(sum_tree), groups
        )
    except BaseException:
        bpy.data.node_groups.remove(sum_tree)
        raise
    tree[SCENE_TAG] = scene.name
    tree[SIGNATURE_TAG] = signature(scene, lamps)
    return tree


def find_group(scene):
    """The shading group of ``scene``, or None."""
    return next(
        (t for t in bpy.data.node_groups if t.get(SCENE_TAG) == scene.name and t.bl_idname == "GeometryNodeTree"), None
    )


def scene_trees(scene):
    """``scene``'s shading group and the groups it uses (its sum, its lamps, the shared ones)."""
    found, todo = [], [find_group(scene)]
    while todo:
        tree = todo.pop()
        if tree is not None and tree not in found:
            found.append(tree)
            todo.extend(n.node_tree for n in tree.nodes if n.bl_idname == "GeometryNodeGroup")
    return found


def _sum_of(tree):
    return next((n.node_tree for n in tree.nodes if n.bl_idname == "GeometryNodeGroup"), None)


def _swap(old, new):
    """Put the complete ``new`` in the place of ``old``: every modifier using ``old`` uses ``new``
    (with the input values it held), ``old`` and its sum are removed and ``new`` takes its name."""
    old_ids, new_ids = _identifiers(old), _identifiers(new)
    for obj in bpy.data.objects:
        for mod in obj.modifiers:
            if mod.type == "NODES" and mod.node_group == old:
                values = {name: modifier_inputs.read(mod, identifier) for name, identifier in old_ids.items()}
                mod.node_group = new
                for name, value in values.items():
                    if name in new_ids and value is not None:
                        modifier_inputs.write(mod, new_ids[name], value)
    name = old.name
    bpy.data.node_groups.remove(old)
    _remove_unused(keep={new, _sum_of(new)})
    new.name = name
    sum_tree = _sum_of(new)
    if sum_tree is not None:
        sum_tree.name = f"{SUM_NAME} ({new[SCENE_TAG]})"


def _identifiers(tree):
    return {
        item.name: item.identifier
        for item in tree.interface.items_tree
        if item.item_type == "SOCKET" and item.in_out == "INPUT" and item.socket_type != "NodeSocketGeometry"
    }


def build(scene, lamps):
    """Build ``scene``'s groups for ``lamps`` and swap them in; returns the new "Codim Shading".
    Raises :class:`BuildError` (the old groups unchanged) when building fails part-way."""
    try:
        new = _build(scene, lamps)
    except Exception as error:
        raise BuildError(f"building the live shading of scene '{scene.name}' failed: {error!r}") from error
    old = next((t for t in bpy.data.node_groups if t != new and t.get(SCENE_TAG) == scene.name), None)
    if old is not None:
        _swap(old, new)
    return new


def stale(tree, scene, lamps):
    """Whether the saved ``tree`` differs from what this version builds for ``scene`` and ``lamps``
    (its text dump, so any change of layout counts). Builds a candidate, and removes it."""
    before = set(bpy.data.node_groups)
    candidate = _build(scene, lamps)
    try:
        return node_builder.dump(candidate) != node_builder.dump(tree)
    finally:
        bpy.data.node_groups.remove(candidate)
        _remove_unused(only=set(bpy.data.node_groups) - before)


def _remove_unused(keep=(), only=None):
    """Remove Codim's node groups that nothing uses (in ``only`` when given), but ``keep``: what a
    removed group used may become unused in turn."""
    while True:
        unused = [
            t
            for t in bpy.data.node_groups
            if t not in keep
            and (only is None or t in only)
            and t.get(node_builder.GROUP_TAG)
            and t.users == 0
            and t.library is None
        ]
        if not unused:
            return
        for tree in unused:
            bpy.data.node_groups.remove(tree)


def remove_unused(keep=()):
    """Remove Codim's node groups nothing uses any more, but ``keep``."""
    _remove_unused(keep=set(keep))


def ensure_group(scene, lamps, check_content=False):
    """The shading group of ``scene``, built (or rebuilt) when its lamps changed, and with
    ``check_content`` also when its content is not what this version builds. Returns (group,
    rebuilt)."""
    tree = find_group(scene)
    if tree is not None and tree.get(SIGNATURE_TAG) == signature(scene, lamps):
        if not check_content or not stale(tree, scene, lamps):
            return tree, False
    return build(scene, lamps), True
