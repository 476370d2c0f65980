# SPDX-License-Identifier: GPL-3.0-or-later
"""What the "Codim Sum" group reads from Blender before ``equations.shade`` lights it (the node side
of the bake's ``gather``); each function takes the node builder ``b`` and builds into its tree, and
``shading_nodes`` puts them together. The sum's space is the object's own when its transform is a
similarity, else world space (:func:`space`); the points are drawn as their data when every one is
at its ``ndstore.REST`` position (:func:`as_data`). A surface's frame is Blender's vertex normal, or
for Codim objects the cross product of the pushed-forward tangents kept as ``ndstore.TANGENT``,
turned outward by MODEL.md eq. 6b (``equations.outward``); a fibre's is a kept tangent or, where the
points moved, the bake's polyline tangent of the drawn points. Fur's root normals and coat depths
are stored with Codim fur, or sampled on the surface at each root (Codim fur: by the triangle and
weights it was grown at, :func:`_indexed_normal`; other hair: at ``surface_uv_coordinate``), the
depth the strand's height above its root's tangent plane (``equations.coat_depth``). Then the view
toward the Active Camera, the falloff centre and each lamp as ``equations.Lamp``, through its Object
Info and plain drivers on its light data."""

from ...codim_addon import equations
from ..data import ndstore, subject
from .drivers import ACTIVE_SCENE, Driven

_Z = (0.0, 0.0, 1.0)
_CUSP = 2.0**-11.5
"""The square root of float32's epsilon: where the bake's polyline tangent of float32 points
(``polylines.polyline_tangents``) counts a point as a cusp and takes its forward chord."""


def space(b, M):
    """(similar, to_space, normal matrix, length scale): the sum's space is the object's own when
    its transform M is a similarity (``equations.similarity``), else world space."""
    columns = [b.transform_direction(M, axis) for axis in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), _Z)]
    similar, s = equations.similarity(b, *columns)
    with b.frame("the sum's space: the object's own when M is a similarity"):
        inverse = b.name(b.invert(M), "M^-1")
        to_space = b.name(b.select(similar, inverse, None), "world to space")
        normal_matrix = b.name(b.transpose(inverse), "M^-T")
        length = b.name(b.select(similar, s, 1.0), "length scale")
    return similar, to_space, normal_matrix, length


def in_space(b, similar, matrix, value, unit=False, point=False):
    """``value`` (object space) in the sum's space: through ``matrix`` when it is world space."""
    world = b.transform_point(matrix, value) if point else b.transform_direction(matrix, value)
    return b.select(similar, value, b.unit(world) if unit else world)


def as_data(b, g):
    """Whether the points the group receives are those the kept frames were computed from: every
    point at its stored rest position (``ndstore.REST``, bitwise, as the bake compares what is
    drawn with the data), found in one pass: the sum of the squared distances is 0 (a sum, since
    Attribute Statistic sorts every value for a Max; a non-finite sum counts as moved). A single
    value, so the Switches on it evaluate only the branch they take: modifiers before Codim's that move no
    point keep the fast path, any that moves one lights what is drawn; viewport and render each
    decide on what they evaluate."""
    with b.frame("drawn as its data: every P at its rest position"):
        rest = b.attribute(ndstore.REST)
        offset = b.vsub(b.node("GeometryNodeInputPosition").outputs[0], rest)
        # a single value (a field would switch per point, evaluating both branches): no rest, moved
        moved = _total(b, g["Geometry"], b.select(b.exists(ndstore.REST), b.dot(offset, offset), 1.0))
        return b.name(b.equal(moved, 0.0), "as its data")


def surface_frame(b, g, similar, M, NM, kept):
    """Unit outward normals: Blender's vertex normals m where ``kept`` is off, else the kept
    analytic tangents' c = t_0 x t_1 turned outward by m (``equations.outward``, MODEL.md eq. 6b;
    m where the projection folds the surface)."""
    with b.frame("surface: the unit normal f = n (eq. 6b)"):
        m = in_space(b, similar, NM, b.node("GeometryNodeInputNormal").outputs[0], unit=True)
        t0 = in_space(b, similar, M, b.attribute(ndstore.TANGENT.format(0)))
        t1 = in_space(b, similar, M, b.attribute(ndstore.TANGENT.format(1)))
        analytic = equations.outward(b, t0, t1, m, lambda values: _total(b, g["Geometry"], values))
        return b.name(b.select(kept, analytic, m), "n")


def _total(b, geometry, values):
    """The sum of the per-point ``values`` over ``geometry``'s points: Attribute Statistic's Sum."""
    total = b.node("GeometryNodeAttributeStatistic", data_type="FLOAT", domain="POINT")
    b.set(total.inputs["Geometry"], geometry)
    b.set(b.input(total, "Attribute"), values)
    return b.output(total, "Sum")


def fibre_frame(b, g, similar, M, kept):
    """Unit tangents: the ones Codim keeps (``ndstore.TANGENT``: the analytic tangents of its n-D
    curves, or the bake's polyline tangents of hair drawn as its data, kept in step by
    ``live_inputs``) where ``kept`` (the points are where they were computed), else the bake's
    polyline tangents of the drawn points (:func:`_strand_tangent`)."""
    with b.frame("fibre: the unit tangent f = t"):
        curve = in_space(b, similar, M, _strand_tangent(b), unit=True)
        tangent = in_space(b, similar, M, b.attribute(ndstore.TANGENT.format(0)), unit=True)
        return b.name(b.select(kept, tangent, curve), "t")


def _strand_tangent(b):
    """The tangent of the drawn strands as the bake computes it (``frames.polyline_tangents``): the
    chord-length central difference h_b e_f + h_f e_b, i.e. |b|^2 f + |f|^2 b of the chords f, b to
    the neighbours by index (wrapped on cyclic strands; across the seam of a strand closed by its
    repeated first point, :func:`_closed_by_repeat`), the one chord at an open end; no capture, no
    evaluated curve. (Offset Point in Curve would build the point-to-curve map once per output.)"""
    with b.frame("fibre: chord-length central difference of the drawn points"):
        P = b.node("GeometryNodeInputPosition").outputs[0]
        index = b.node("GeometryNodeInputIndex").outputs[0]
        curve = b.node("GeometryNodeCurveOfPoint")
        i = b.output(curve, "Index in Curve")
        total = b.output(
            b.node("GeometryNodePointsOfCurve", [("Curve Index", b.output(curve, "Curve Index"))]), "Total"
        )
        first = b.sub(index, i)
        last = b.sub(total, 1.0)
        cyclic = b.attribute("cyclic", "BOOLEAN")
        repeated = _closed_by_repeat(b, P)
        before_tip = b.greater(last, i)  # (each branch made before the Switch, as the dump numbers them)
        at_tip = b.select(repeated, 1.0, b.select(cyclic, 0.0, i))  # the tip's next: across the seam
        after = b.select(before_tip, b.add(i, 1.0), at_tip)
        after_root = b.greater(i, 0.0)
        closed_root = b.select(cyclic, last, i)
        at_root = b.select(repeated, b.sub(last, 1.0), closed_root)  # the root's previous: across the seam
        before = b.select(after_root, b.sub(i, 1.0), at_root)
        ends = [b.at_point(P, b.add(first, offset)) for offset in (after, before)]
        f, back = b.vsub(ends[0], P), b.vsub(P, ends[1])
        ff, bb = b.dot(f, f), b.dot(back, back)
        central = b.vadd(b.vscale(f, bb), b.vscale(back, ff))  # h_f h_b (h_b e_f + h_f e_b)
        # a cusp, where the strand turns back on itself (|h_b e_f + h_f e_b| / (h_f + h_b) within
        # the square root of float32's epsilon): the forward chord, as the bake takes it
        hf, hb = b.sqrt(ff), b.sqrt(bb)
        cusp = b.less_equal(b.length(central), b.mul(_CUSP, b.mul(b.mul(hf, hb), b.add(hf, hb))))
        inside = b.logical_and(b.greater(ff, 0.0), b.greater(bb, 0.0))
        central = b.select(cusp, f, central)
        return b.unit(b.name(b.select(inside, central, b.vadd(f, back)), "h_b e_f + h_f e_b"))


def _closed_by_repeat(b, P):
    """Whether each point's strand (of more than two points) ends on its first point: once per
    strand (Field on Domain, Curve), read on its points."""
    with b.frame("closed by its repeated first point"):
        points = b.node("GeometryNodePointsOfCurve")  # of the strand being evaluated
        tip = b.node("GeometryNodePointsOfCurve", [("Sort Index", -1)])
        repeated = b.greater(b.output(points, "Total"), 2.0)
        at_tip, at_root = b.at_point(P, b.output(tip, "Point Index")), b.at_point(P, b.output(points, "Point Index"))
        for t, r in zip(b.separate(at_tip), b.separate(at_root)):
            repeated = b.logical_and(repeated, b.equal(t, r))
        on_strand = b.node("GeometryNodeFieldOnDomain", [(0, repeated)], domain="CURVE", data_type="BOOLEAN")
        return on_strand.outputs[0]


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
        return per_strand.outputs[0], b.logical_and(same, _one_value(b, g, b.exists(ndstore.ROOT_WEIGHTS)))


def _one_value(b, g, exists):
    """``exists`` (an attribute's Exists, the same on every strand) as one value, not a field (a
    Switch on a field evaluates both branches)."""
    first = b.node("GeometryNodeSampleIndex", data_type="BOOLEAN", domain="CURVE")
    b.set(first.inputs["Geometry"], g["Geometry"])
    b.set(b.input(first, "Value"), exists)
    return b.output(first, "Value")


def roots(b, g, similar, M, NM, to_space, length, P, as_data):
    """Root normals n (unit) and coat depths h (world lengths) of fibres, stored with Codim fur or
    sampled on the surface at ``surface_uv_coordinate``. A stored depth is a displacement along the
    stored normal: in world space it scales by the length of that normal through M (the bake's
    ``transforms.fur_to_world``), by s in a similarity."""
    with b.frame("fur: root normal n and coat depth h"):
        local = b.attribute(ndstore.ROOT_NORMAL)  # unit as every writer stores it (tested)
        depth = b.maximum(b.attribute(ndstore.COAT_DEPTH, "FLOAT"), 0.0)
        stored_normal = in_space(b, similar, NM, local, unit=True)
        stored_depth = b.mul(depth, b.select(similar, length, b.length(b.transform_direction(M, local))))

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
        b.set(sample.inputs["Sample UV"], b.attribute(ndstore.SURFACE_UV))
        by_uv = b.node("GeometryNodeFieldOnDomain", [(0, b.output(sample, "Value"))], domain="CURVE")
        by_uv.data_type = "FLOAT_VECTOR"  # once per strand, not per point
        indexed, grown_here = _indexed_normal(b, g, surface, vertex_normal)
        has_uv = _one_value(b, g, b.exists(ndstore.SURFACE_UV))  # else no root found: (0, 0) is no UV
        found = b.select(grown_here, indexed, b.select(has_uv, by_uv.outputs[0], (0.0, 0.0, 0.0)))
        # to world by the surface's M^-T, then to the sum's space: one 3 x 3 map at a time (a product
        # of the two 4 x 4 matrices adds the outer product of their translations to its 3 x 3 part)
        world = b.transform_direction(b.transpose(b.invert(b.output(surface, "Transform"))), found)
        sampled_normal = b.unit(b.select(similar, b.transform_direction(to_space, world), world))
        curve = b.output(b.node("GeometryNodeCurveOfPoint"), "Curve Index")
        tip = b.node("GeometryNodePointsOfCurve", [("Curve Index", curve), ("Sort Index", -1)])  # its last
        sampled_depth = b.mul(
            equations.coat_depth(b, b.at_point(P, b.output(tip, "Point Index")), P, sampled_normal), length
        )

        # Codim fur whose points moved samples its surface, when it has one (an attached mesh) and
        # its strands can be found on it, by their triangles or UVs (else its stored normals, as
        # gather._roots lights it)
        size = b.node("GeometryNodeAttributeDomainSize", [(0, b.output(surface, "Geometry"))])
        locatable = b.logical_or(has_uv, _one_value(b, g, b.exists(ndstore.ROOT_WEIGHTS)))
        attached = b.logical_and(b.greater(b.output(size, "Point Count"), 0.0), locatable)
        stored = b.equal(g["Root Normals"], float(subject.ROOT_STORED))
        moved = b.logical_and(b.logical_not(as_data), b.logical_and(attached, stored))
        on_surface = b.logical_or(b.equal(g["Root Normals"], float(subject.ROOT_SURFACE)), moved)
        normal = b.name(b.select(on_surface, sampled_normal, stored_normal), "n")
        return normal, b.name(b.select(on_surface, sampled_depth, stored_depth), "h")


def view(b, scene, to_space, P):
    """Unit directions v toward the eye, in the sum's space: toward the Active Camera's position
    (perspective), or its +Z axis (orthographic, read through a driver on the camera's type)."""
    with b.frame("view: v toward the eye"):
        camera = b.node("GeometryNodeObjectInfo", transform_space="ORIGINAL")
        b.set(camera.inputs["Object"], b.node("GeometryNodeInputActiveCamera").outputs[0])
        active = scene.camera
        kind = {"ORTHO": 1.0, "PANO": 2.0}.get(getattr(active.data, "type", "") if active else "", 0.0)
        camera_type = b.node("ShaderNodeValue", label="Camera Type").outputs[0]
        b.set(camera_type, Driven(ACTIVE_SCENE, None, "camera.data.type", kind))
        ortho = b.equal(camera_type, 1.0)  # 'PERSP' 0, 'ORTHO' 1, 'PANO' 2
        eye = b.transform_point(to_space, b.output(camera, "Location"))
        axis = b.transform_direction(to_space, b.transform_direction(b.output(camera, "Transform"), _Z))
        toward_eye = b.unit(b.vsub(eye, P))
        return b.name(b.select(ortho, b.unit(axis), toward_eye), "v")


def centre(b, geometry, M):
    """The centre of the world bounding box of what is lit, where lamps' falloff is evaluated: the
    Bounding Box of a point cloud (radius 0) of its points' world positions. (Attribute Statistic's
    Min and Max sort every coordinate; a curve's own bounds are those of its evaluated points.)"""
    with b.frame("falloff at the world bounding box's centre"):
        mesh, curve = (
            b.output(b.node("GeometryNodeAttributeDomainSize", [(0, geometry)], component=c), "Point Count")
            for c in ("MESH", "CURVE")
        )
        count = b.select(b.greater(mesh, 0.0), mesh, curve)  # a Sum receives one of them; integers
        world = b.node("GeometryNodeSampleIndex", data_type="FLOAT_VECTOR", domain="POINT")
        b.set(world.inputs["Geometry"], geometry)
        b.set(b.input(world, "Value"), b.transform_point(M, b.node("GeometryNodeInputPosition").outputs[0]))
        b.set(world.inputs["Index"], b.node("GeometryNodeInputIndex").outputs[0])
        points = b.node("GeometryNodePoints", [("Count", count), ("Radius", 0.0)])
        b.set(points.inputs["Position"], b.output(world, "Value"))
        box = b.node("GeometryNodeBoundBox", [(0, points.outputs[0])])
        return b.name(b.vscale(b.vadd(b.output(box, "Min"), b.output(box, "Max")), 0.5), "centre")


def lamp(b, lamp):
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


def default_lamp(b, scene):
    """``scene_data.default_light``: white, from the Active Camera's upper left, or the world's."""
    if scene.camera is None:
        return equations.default_lamp(None)
    camera = b.node("GeometryNodeObjectInfo", transform_space="ORIGINAL")
    b.set(camera.inputs["Object"], b.node("GeometryNodeInputActiveCamera").outputs[0])
    return equations.default_lamp(b.output(camera, "Transform"))
