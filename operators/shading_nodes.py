# SPDX-License-Identifier: GPL-3.0-or-later
"""The "Codim Shading" Geometry Nodes group: docs/MODEL.md's shading sum (eqs. 1, 3, 5, 6 and 8)
built from Blender's own nodes, so Blender's compiled, multi-threaded evaluator lights what it
draws (after every modifier, per object, in every frame and render) with no Python running.

It reproduces, for 3-space lighting, exactly what ``bake.compute`` does with the numpy engine
(``codim_addon.shading.shade``), which is the reference the tests hold it to (within 1/255). The
sum is evaluated in the object's own space when its transform (Self Object) is a similarity, the
usual case, so that no point is transformed, else in world space (:class:`_Space`). A surface's
normal is Blender's vertex normal, or for Codim objects the cross product of the pushed-forward
analytic tangents kept as ``ndstore.TANGENT`` attributes (turned to the side of the vertex
normal); a fibre's tangent is a kept one (analytic, or the bake's polyline tangent of hair drawn
as its data) or Blender's curve tangent (:func:`_fibre_frame`). Fur is conditioned and attenuated
by its stored root normals and coat depths, or, for hair from Blender's own hair node groups and
fur changed by modifiers, by the surface's vertex normals sampled at ``surface_uv_coordinate``
(Sample UV Surface) and the strand's height above its root's tangent plane. Costly operations
(Power, Exponent, square roots) are kept to one per term: benchmarks/README.md has their costs.
Lamps are the scene's (``scene_data``'s mapping: Sun, Point, Spot, Area, the falloff evaluated at
the centre of the object's world bounding box): each is an Object Info node, so moving or turning
one re-lights at once, and its colour, power and spot shape reach the tree through plain
(non-expression) drivers, which Blender evaluates without Python. The view
is the Active Camera (perspective: per-point directions toward it; orthographic, read through a
driver on the scene camera's type: its +Z axis). Terms a scene does not use are behind switches on
single values, which Geometry Nodes evaluates lazily: no specular work when Specular is 0, no
attenuation without a coat density.

One group per scene (its lamps are the scene's), tagged with the scene's name; :func:`build`
(re)creates its nodes whenever the set of lamps or their types change (``live_shading`` watches).
The modifier's inputs are the object's settings (:data:`INPUTS`).
"""

import math

import bpy

from . import ndstore

GROUP_NAME = "Codim Shading"
SCENE_TAG = ndstore.LIVE_SCENE
SIGNATURE_TAG = ndstore.LIVE_SIGNATURE  # see :func:`signature`
VERSION = 3
"""Bumped when the node layout changes, so groups saved by older versions are rebuilt."""

ROOT_NONE, ROOT_STORED, ROOT_SURFACE = 0, 1, 2
"""Values of the "Root Normals" input: plain fibres, Codim fur (stored), sampled on the surface."""

INPUTS = (
    # (name, socket type, default, description)
    ("Color", "NodeSocketColor", (1.0, 0.25, 0.30, 1.0), "Base colour C of the diffuse and ambient terms"),
    ("Ambient", "NodeSocketFloat", 0.1, "Ambient coefficient k_a"),
    ("Diffuse", "NodeSocketFloat", 0.5, "Diffuse coefficient k_d"),
    ("Specular", "NodeSocketFloat", 0.0, "Specular coefficient k_s (0 skips the term)"),
    ("Shininess", "NodeSocketFloat", 20.0, "Specular exponent e"),
    ("Specular Color", "NodeSocketColor", (1.0, 1.0, 1.0, 1.0), "Colour C_s of the highlight"),
    ("Exponent", "NodeSocketFloat", 1.0, "Diffuse exponent p (eq. 5): p(k, 3) for automatic compensation"),
    ("Self-Shadowing", "NodeSocketBool", True, "Surfaces lit one-sided, fibres conditioned by their root (eq. 6)"),
    ("Density", "NodeSocketFloat", 0.0, "Coat density rho of fur (eq. 8); 0 turns attenuation off"),
    ("Analytic Frame", "NodeSocketBool", False, "Use the tangents Codim keeps (analytic, or polyline)"),
    ("Root Normals", "NodeSocketInt", 0, "Fibres: 0 none, 1 stored with Codim fur, 2 sampled on the surface"),
    ("Surface", "NodeSocketObject", None, "The surface hair grows from (for sampled root normals)"),
    ("UV Map", "NodeSocketString", "UVMap", "The surface's UV map that surface_uv_coordinate refers to"),
)

_SIN_FLOOR = 1e-30  # codim_addon.model.SIN_FLOOR
_MIN_DISTANCE = 1e-3  # scene_data.MIN_DISTANCE


# ------------------------------------------------------------------------------------------------
# a small builder, so the graph below reads like the formulas it evaluates


class _Builder:
    def __init__(self, tree):
        self.tree = tree
        self.column = 0

    def node(self, idname, inputs=(), **props):
        node = self.tree.nodes.new(idname)
        for key, value in props.items():
            setattr(node, key, value)
        for key, value in inputs:
            self.set(node.inputs[key], value)
        node.location = (200 * (self.column // 40), -120 * (self.column % 40))
        self.column += 1
        return node

    def set(self, socket, value):
        if isinstance(value, bpy.types.NodeSocket):
            self.tree.links.new(value, socket)
        elif value is not None:
            socket.default_value = value

    @staticmethod
    def output(node, name):
        return next(s for s in node.outputs if s.name == name and s.enabled)

    def math(self, operation, a, b=0.0, c=0.0):
        return self.node("ShaderNodeMath", [(0, a), (1, b), (2, c)], operation=operation).outputs[0]

    def clamp(self, a):
        """a clamped to [0, 1]."""
        return self.node("ShaderNodeMath", [(0, a), (1, 0.0)], operation="MAXIMUM", use_clamp=True).outputs[0]

    def vec(self, operation, a, b=(0.0, 0.0, 0.0), c=None, scale=None):
        inputs = [(0, a), (1, b), (2, c)]
        if scale is not None:
            inputs.append(("Scale", scale))
        node = self.node("ShaderNodeVectorMath", inputs, operation=operation)
        scalar = operation in {"DOT_PRODUCT", "LENGTH", "DISTANCE"}
        return self.output(node, "Value" if scalar else "Vector")

    def dot(self, a, b):
        return self.vec("DOT_PRODUCT", a, b)

    def unit(self, a):
        """a / |a| (0 for 0), by the inverse square root of a . a: half the cost of the Normalize
        operation, whose per-element work Blender does not vectorise."""
        return self.scale(a, self.math("INVERSE_SQRT", self.dot(a, a)))

    def scale(self, a, s):
        return self.vec("SCALE", a, scale=s)

    def switch(self, kind, condition, false, true):
        node = self.node("GeometryNodeSwitch", input_type=kind)
        self.set(node.inputs[0], condition)
        self.set(node.inputs[1], false)
        self.set(node.inputs[2], true)
        return node.outputs[0]

    def compare(self, operation, a, b):
        node = self.node("FunctionNodeCompare", [(0, a), (1, b)], data_type="FLOAT", operation=operation)
        if operation in {"EQUAL", "NOT_EQUAL"}:
            node.inputs["Epsilon"].default_value = 0.0
        return node.outputs[0]

    def boolean(self, operation, a, b=False):
        return self.node("FunctionNodeBooleanMath", [(0, a), (1, b)], operation=operation).outputs[0]

    def attribute(self, name, kind="FLOAT_VECTOR"):
        return self.node("GeometryNodeInputNamedAttribute", [("Name", name)], data_type=kind).outputs[0]

    def info(self, obj):
        return self.node("GeometryNodeObjectInfo", [("Object", obj)], transform_space="ORIGINAL")

    def point(self, matrix, vector):
        return self.node("FunctionNodeTransformPoint", [(0, vector), (1, matrix)]).outputs[0]

    def direction(self, matrix, vector):
        return self.node("FunctionNodeTransformDirection", [(0, vector), (1, matrix)]).outputs[0]

    def inverse(self, matrix):
        return self.node("FunctionNodeInvertMatrix", [(0, matrix)]).outputs[0]

    def matmul(self, a, b):
        return self.node("FunctionNodeMatrixMultiply", [(0, a), (1, b)]).outputs[0]

    def normal_matrix(self, matrix):
        inverse = self.node("FunctionNodeInvertMatrix", [(0, matrix)]).outputs[0]
        return self.node("FunctionNodeTransposeMatrix", [(0, inverse)]).outputs[0]

    def at_index(self, value, index, kind="FLOAT_VECTOR"):
        node = self.node("GeometryNodeFieldAtIndex", data_type=kind, domain="POINT")
        self.set(node.inputs["Index"], index)
        self.set(node.inputs["Value"], value)
        return node.outputs[0]

    def driven_value(self, name, default, id_type, target, path):
        """A Value node whose value is a plain (non-expression) driver reading ``target``'s ``path``."""
        node = self.node("ShaderNodeValue", name=name, label=name)
        node.outputs[0].default_value = default
        fcurve = self.tree.driver_add(f'nodes["{node.name}"].outputs[0].default_value')
        driver = fcurve.driver
        driver.type = "AVERAGE"
        variable = driver.variables.new()
        variable.type = "SINGLE_PROP"
        variable.targets[0].id_type = id_type
        variable.targets[0].id = target
        variable.targets[0].data_path = path
        return node.outputs[0]


# ------------------------------------------------------------------------------------------------
# the scene's lamps, as scene_data maps them


def signature(scene, lamps):
    """What a group is built for: its version, the lamps (name, type) and, without lamps, whether
    the default light follows a camera."""
    parts = [str(VERSION)] + [f"{lamp.name}:{lamp.data.type}" for lamp in lamps]
    if not lamps:
        parts.append(f"camera:{scene.camera is not None}")
    return "|".join(parts)


class _Light:
    """A light as fields: ``l`` toward the light (per point or one value) and its RGB ``I``."""

    def __init__(self, direction, intensity):
        self.l = direction
        self.I = intensity


def _lamp_constants(b, lamp, index):
    """The per-lamp values every component shares: its Object Info, axis and driven RGB power."""
    data = lamp.data
    info = b.info(lamp)
    prefix = f"Lamp {index}"
    rgb = b.node(
        "ShaderNodeCombineXYZ",
        [
            (i, b.driven_value(f"{prefix} {c}", float(data.color[i]), "LIGHT", data, f"color[{i}]"))
            for i, c in enumerate("RGB")
        ],
    ).outputs[0]
    lamp_constants = {
        "type": data.type,
        "axis": b.unit(b.direction(info.outputs["Transform"], (0.0, 0.0, 1.0))),  # it shines along -Z
        "position": info.outputs["Location"],
        "rgb": b.scale(rgb, b.driven_value(f"{prefix} Power", float(data.energy), "LIGHT", data, "energy")),
    }
    if data.type == "SPOT":
        size = b.driven_value(f"{prefix} Spot Size", float(data.spot_size), "LIGHT", data, "spot_size")
        blend = b.driven_value(f"{prefix} Spot Blend", float(data.spot_blend), "LIGHT", data, "spot_blend")
        cos_half = b.math("COSINE", b.math("MULTIPLY", size, 0.5))
        lamp_constants["cos_half"] = cos_half
        lamp_constants["smooth"] = b.math("MULTIPLY", b.math("SUBTRACT", 1.0, cos_half), blend)
    return lamp_constants


def _lamp(b, lamp, space, P, centre):
    """One lamp lighting the points P (in ``space``): scene_data's mapping, the falloff at the
    centre of the world bounding box."""
    axis, rgb = lamp["axis"], lamp["rgb"]
    if lamp["type"] == "SUN":
        return _Light(space.world_direction(axis), b.vec("MAXIMUM", rgb))
    position = lamp["position"]
    direction = b.unit(b.vec("SUBTRACT", space.world_point(position), P))
    offset = b.vec("SUBTRACT", centre, position)
    r = b.math("MAXIMUM", b.vec("LENGTH", offset), _MIN_DISTANCE)
    r2 = b.math("MULTIPLY", r, r)
    cos_theta = b.math("DIVIDE", b.dot(b.scale(axis, -1.0), offset), r)
    if lamp["type"] == "AREA":
        factor = b.math("DIVIDE", b.math("MAXIMUM", cos_theta, 0.0), b.math("MULTIPLY", r2, math.pi))
    else:
        factor = b.math("DIVIDE", 1.0, b.math("MULTIPLY", r2, 4.0 * math.pi))
        if lamp["type"] == "SPOT":  # Cycles' smooth cone: smoothstep(0, smooth, cos_theta - cos_half)
            x = b.math("SUBTRACT", cos_theta, lamp["cos_half"])
            t = b.clamp(b.math("DIVIDE", x, b.math("MAXIMUM", lamp["smooth"], _SIN_FLOOR)))
            step = b.math("MULTIPLY", b.math("MULTIPLY", t, t), b.math("MULTIPLY_ADD", t, -2.0, 3.0))
            factor = b.math("MULTIPLY", factor, b.math("MULTIPLY", step, b.compare("GREATER_THAN", x, 0.0)))
    return _Light(direction, b.vec("MAXIMUM", b.scale(rgb, factor)))


def _default_light(b, scene, camera_transform, space):
    if scene.camera is not None:
        s = 1.0 / math.sqrt(3.0)
        direction = b.unit(b.direction(camera_transform, (-s, s, s)))
    else:
        direction = tuple(c / math.sqrt(3.0) for c in (-1.0, -1.0, 1.0))
    return _Light(space.world_direction(direction), (1.0, 1.0, 1.0))


# ------------------------------------------------------------------------------------------------
# where the sum is evaluated


class _Space:
    """The space the sum is evaluated in. Dot products of unit vectors, and with them every term of
    the sum, are the same in world space and in the object's own space whenever the object's
    transform M is a similarity (s times a rotation or reflection, the bake's ``_similarity_scale``
    test): there the per-point work needs no transform at all, and only the lamps and the camera,
    single values, are taken into the object's space. Any other M (a non-uniform scale, a shear)
    is evaluated in world space, with positions and tangents through M and normals through its
    inverse transpose, as the bake does. ``length`` turns the space's lengths into world lengths."""

    def __init__(self, b, M, *, world, scale=None):
        self.b, self.M, self.world = b, M, world
        if world:
            self.NM = b.normal_matrix(M)
            self.length = 1.0
        else:
            self.inverse = b.inverse(M)
            self.length = scale

    def position(self, position):
        return self.b.point(self.M, position) if self.world else position

    def tangent(self, vector):
        return self.b.direction(self.M, vector) if self.world else vector

    def normal(self, vector):
        return self.b.direction(self.NM, vector) if self.world else vector

    def world_point(self, point):
        """A world point (one value: a lamp's or the camera's position) in this space."""
        return point if self.world else self.b.point(self.inverse, point)

    def world_direction(self, direction):
        """A world unit direction (one value) in this space, unit."""
        return direction if self.world else self.b.unit(self.b.direction(self.inverse, direction))

    def world_normal_matrix(self, normal_matrix):
        """A matrix taking another object's normals to world space, composed to take them here."""
        return normal_matrix if self.world else self.b.matmul(self.inverse, normal_matrix)


def _similarity(b, M):
    """(is M a similarity, its scale s): the bake's test, M^T M = s^2 I within 1e-6 s^2."""
    columns = [b.direction(M, axis) for axis in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))]
    squares = [b.dot(c, c) for c in columns]
    s2 = b.math("DIVIDE", b.math("ADD", b.math("ADD", squares[0], squares[1]), squares[2]), 3.0)
    error = 0.0
    for value in [b.math("SUBTRACT", q, s2) for q in squares] + [
        b.dot(columns[i], columns[j]) for i, j in ((0, 1), (0, 2), (1, 2))
    ]:
        error = b.math("MAXIMUM", error, b.math("ABSOLUTE", value))
    similar = b.boolean(
        "AND", b.compare("GREATER_THAN", s2, 0.0), b.compare("LESS_EQUAL", error, b.math("MULTIPLY", s2, 1e-6))
    )
    return similar, b.math("SQRT", s2)


# ------------------------------------------------------------------------------------------------
# the shading sum


class _Frame:
    """How one kind of geometry splits a direction x into tangent and normal parts (eqs. 1, 3),
    with Blender's cheap operations: a cross product or a Power costs seven to nine vector additions
    (benchmarks/README.md, "Live shading")."""

    def __init__(self, b, f, is_normal):
        self.b, self.f, self.is_normal = b, f, is_normal

    def split(self, x):
        """(projection a = f . x, |x_N|^2): a^2 for a normal; for a tangent t, the explicit
        residual x - a t squared (never 1 - a^2, per MODEL.md's numerics)."""
        b = self.b
        a = b.dot(self.f, x)
        if self.is_normal:
            return a, b.math("MULTIPLY", a, a)
        residual = b.vec("MULTIPLY_ADD", self.f, b.math("MULTIPLY", a, -1.0), x)
        return a, b.dot(residual, residual)

    def sin_power(self, a, square, p):
        """|x_N|^p = (|x_N|^2)^(p/2) (eqs. 1, 5); for p = 1 (surfaces in 3-space, and any object
        without compensation) the norm itself, with no Power."""
        b = self.b
        norm = b.math("ABSOLUTE", a) if self.is_normal else b.math("SQRT", square)
        power = b.math("POWER", square, b.math("MULTIPLY", p, 0.5))
        return b.switch("FLOAT", b.compare("EQUAL", p, 1.0), power, norm)

    def specular_cosine(self, al, l_square, av, v_square, l, v):
        """S = |l_N| |v_N| - l_T . v_T (eq. 3), one square root for the product of the norms."""
        b = self.b
        product = b.math("MULTIPLY", al, av)
        if self.is_normal:  # |l_N| |v_N| = |a_l a_v|, and l_T . v_T = l . v - a_l a_v
            return b.math("SUBTRACT", b.math("ABSOLUTE", product), b.math("SUBTRACT", b.dot(l, v), product))
        return b.math("SUBTRACT", b.math("SQRT", b.math("MULTIPLY", l_square, v_square)), product)


def _surface_frame(b, g, space):
    """Unit normals of a surface, turned outward (to the side of Blender's vertex normals, which
    follow the face winding) for its one-sided light."""
    vertex = b.node("GeometryNodeInputNormal").outputs[0]
    if space.world:
        vertex = b.unit(space.normal(vertex))
    t0 = space.tangent(b.attribute(ndstore.TANGENT.format(0)))
    t1 = space.tangent(b.attribute(ndstore.TANGENT.format(1)))
    cross = b.vec("CROSS_PRODUCT", t0, t1)
    analytic = b.unit(cross)
    degenerate = b.compare("LESS_EQUAL", b.vec("LENGTH", cross), 1e-20)
    analytic = b.switch("VECTOR", degenerate, analytic, vertex)
    inward = b.compare("LESS_THAN", b.dot(analytic, vertex), 0.0)
    analytic = b.switch("VECTOR", inward, analytic, b.scale(analytic, -1.0))
    return b.switch("VECTOR", g["Analytic Frame"], vertex, analytic)


def _fibre_frame(b, g, space):
    """Unit fibre tangents: the ones Codim keeps (``ndstore.TANGENT``, unit: the analytic tangents
    of its n-D curves, or the bake's polyline tangents of hair drawn as its data, which
    ``live_shading`` keeps in step with the positions), or Blender's own curve tangents for hair
    that modifiers make or change. On a polyline those are the bisector of the two chords
    (one-sided at the ends), which is the bake's chord-length central difference wherever the
    points are evenly spaced, as on the strands of Blender's hair node groups; on unevenly spaced
    points the two differ to second order, by more than 1/255 on bent strands. Reading kept
    tangents costs what Blender's own cost (benchmarks/README.md); the bake's formula built from
    nodes cost 0.28 s more per update of 4.8M points."""
    curve = b.node("GeometryNodeInputTangent").outputs[0]
    kept = b.attribute(ndstore.TANGENT.format(0))  # unit (``ndview.write_tangents``, ``live_shading``)
    if space.world:
        curve, kept = b.unit(space.tangent(curve)), b.unit(space.tangent(kept))
    return b.switch("VECTOR", g["Analytic Frame"], curve, kept)


def _roots(b, g, space, P):
    """Root normals (unit) and coat depths h (world lengths) of fibres, stored or sampled on the
    surface. A stored depth is a displacement along the stored normal: in world space it scales
    by the length of that normal through M (the bake's ``_fur_inputs``), by s in a similarity."""
    local = b.unit(b.attribute(ndstore.ROOT_NORMAL))
    depth = b.math("MAXIMUM", b.attribute(ndstore.COAT_DEPTH, "FLOAT"), 0.0)
    if space.world:
        stored_normal = b.unit(space.normal(local))
        stored_depth = b.math("MULTIPLY", depth, b.vec("LENGTH", space.tangent(local)))
    else:
        stored_normal = local
        stored_depth = b.math("MULTIPLY", depth, space.length)

    surface = b.info(g["Surface"])
    # the surface's vertex normals, interpolated inside the face (as fur.make_fur's roots are):
    # evaluated on the point domain, since 4.2 gives face normals on the face corners sampled
    vertex_normal = b.node(
        "GeometryNodeFieldOnDomain",
        [(0, b.node("GeometryNodeInputNormal").outputs[0])],
        domain="POINT",
        data_type="FLOAT_VECTOR",
    ).outputs[0]
    sample = b.node("GeometryNodeSampleUVSurface", data_type="FLOAT_VECTOR")
    b.set(sample.inputs["Mesh"], surface.outputs["Geometry"])
    b.set(sample.inputs["Value"], vertex_normal)
    b.set(sample.inputs["Source UV Map"], b.attribute(g["UV Map"]))
    b.set(sample.inputs["Sample UV"], b.attribute("surface_uv_coordinate"))
    curve = b.node("GeometryNodeCurveOfPoint")
    points = b.node("GeometryNodePointsOfCurve", [("Curve Index", curve.outputs["Curve Index"])])
    to_here = space.world_normal_matrix(b.normal_matrix(surface.outputs["Transform"]))
    sampled_normal = b.unit(b.direction(to_here, sample.outputs[0]))
    last = b.math("SUBTRACT", b.math("SUBTRACT", points.outputs["Total"], 1.0), curve.outputs["Index in Curve"])
    tip = b.at_index(P, b.math("ADD", b.node("GeometryNodeInputIndex").outputs[0], last))
    sampled_depth = b.math("MAXIMUM", b.dot(b.vec("SUBTRACT", tip, P), sampled_normal), 0.0)
    if not space.world:
        sampled_depth = b.math("MULTIPLY", sampled_depth, space.length)

    on_surface = b.compare("EQUAL", g["Root Normals"], float(ROOT_SURFACE))
    return (
        b.switch("VECTOR", on_surface, stored_normal, sampled_normal),
        b.switch("FLOAT", on_surface, stored_depth, sampled_depth),
    )


def _shade(b, g, space, centre, lamps, scene, view, material, *, fibres):
    """The colour field (RGB, clamped to [0, 1]) of one component, evaluated in ``space``:
    MODEL.md "Putting it together"."""
    P = space.position(b.node("GeometryNodeInputPosition").outputs[0])
    if fibres:
        frame = _Frame(b, _fibre_frame(b, g, space), is_normal=False)
    else:
        frame = _Frame(b, _surface_frame(b, g, space), is_normal=True)

    eye, camera_z, ortho, camera_transform = view
    v = b.switch("VECTOR", ortho, b.unit(b.vec("SUBTRACT", space.world_point(eye), P)), space.world_direction(camera_z))
    kdC, ksCs, ambient, specular_on, exponent, shininess = material
    av, v_square = frame.split(v)

    if fibres:
        fur_on = b.compare("GREATER_THAN", g["Root Normals"], 0.5)
        condition_on = b.boolean("AND", fur_on, g["Self-Shadowing"])
        attenuation_on = b.boolean("AND", fur_on, b.compare("GREATER_THAN", g["Density"], 0.0))
        normal, height = _roots(b, g, space, P)
        log_keep = b.math("LOGARITHM", b.math("SUBTRACT", 1.0, g["Density"]), math.e)
        hl = b.math("MULTIPLY", height, log_keep)  # h log(1 - rho) <= 0
        out = b.math("DIVIDE", hl, b.math("MAXIMUM", b.math("ABSOLUTE", b.dot(normal, v)), _SIN_FLOOR))
    else:
        one_sided = g["Self-Shadowing"]

    lights = [_lamp(b, lamp, space, P, centre) for lamp in lamps]
    if not lights:
        lights = [_default_light(b, scene, camera_transform, space)]

    colour = ambient
    for light in lights:
        al, l_square = frame.split(light.l)
        diffuse = frame.sin_power(al, l_square, exponent)  # sin^p (eqs. 1, 5)
        S = frame.specular_cosine(al, l_square, av, v_square, light.l, v)
        highlight = b.math("POWER", b.clamp(S), shininess)  # clamp(S)^e (eq. 3), S <= 1
        if fibres:
            nl = b.dot(normal, light.l)
            into = b.math("DIVIDE", hl, b.math("MAXIMUM", b.math("ABSOLUTE", nl), _SIN_FLOOR))
            attenuation = b.switch("FLOAT", attenuation_on, 1.0, b.math("EXPONENT", b.math("ADD", into, out)))
            conditioned = b.switch("FLOAT", condition_on, 1.0, b.math("MAXIMUM", nl, 0.0))  # eq. 6
            weight = b.math("MULTIPLY", conditioned, attenuation)  # eq. 8
        else:
            weight = b.switch("FLOAT", one_sided, 1.0, b.compare("GREATER_THAN", al, 0.0))
        # I (k_d C sin^p + k_s C_s clamp(S)^e) w, with the constant colours I k_d C, I k_s C_s
        colour = b.vec("MULTIPLY_ADD", b.vec("MULTIPLY", light.I, kdC), b.math("MULTIPLY", diffuse, weight), colour)
        specular = b.vec(
            "MULTIPLY_ADD", b.vec("MULTIPLY", light.I, ksCs), b.math("MULTIPLY", highlight, weight), colour
        )
        colour = b.switch("VECTOR", specular_on, colour, specular)
    return b.vec("MAXIMUM", b.vec("MINIMUM", colour, (1.0, 1.0, 1.0)))


def _colour(b, g, geometry, lamps, scene, view, material, *, fibres):
    """The colour field of one component: in the object's own space when its transform is a
    similarity, else in world space (:class:`_Space`); the switch on that one value is lazy, so
    only one of the two is evaluated."""
    M = b.info(b.node("GeometryNodeSelfObject").outputs[0]).outputs["Transform"]
    centre = None
    if any(lamp["type"] != "SUN" for lamp in lamps):  # falloff at the world bounding box's centre
        statistic = b.node("GeometryNodeAttributeStatistic", data_type="FLOAT_VECTOR", domain="POINT")
        b.set(statistic.inputs["Geometry"], geometry)
        b.set(
            next(s for s in statistic.inputs if s.name == "Attribute" and s.enabled),
            b.point(M, b.node("GeometryNodeInputPosition").outputs[0]),
        )
        centre = b.scale(b.vec("ADD", b.output(statistic, "Min"), b.output(statistic, "Max")), 0.5)
    similar, scale = _similarity(b, M)
    world = _shade(b, g, _Space(b, M, world=True), centre, lamps, scene, view, material, fibres=fibres)
    local = _shade(b, g, _Space(b, M, world=False, scale=scale), centre, lamps, scene, view, material, fibres=fibres)
    return b.switch("VECTOR", similar, world, local)


def _interface(tree):
    """The group's inputs and output (:data:`INPUTS`). Kept when they already match, so the values
    modifiers hold for them (stored by socket identifier) survive a rebuild."""
    wanted = [("Geometry", "INPUT", "NodeSocketGeometry")] + [(name, "INPUT", kind) for name, kind, _, _ in INPUTS]
    wanted.append(("Geometry", "OUTPUT", "NodeSocketGeometry"))
    have = [
        (item.name, item.in_out, item.socket_type) for item in tree.interface.items_tree if item.item_type == "SOCKET"
    ]
    if sorted(have) == sorted(wanted):
        return
    tree.interface.clear()
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    for name, kind, default, description in INPUTS:
        socket = tree.interface.new_socket(name, in_out="INPUT", socket_type=kind)
        socket.description = description
        if default is not None:
            socket.default_value = default
        if kind == "NodeSocketFloat":
            socket.min_value = 0.0
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")


def build(tree, scene, lamps):
    """(Re)build ``tree`` as the shading group of ``scene`` lit by ``lamps`` (``scene_data.lamps``)."""
    if tree.animation_data is not None:
        for fcurve in list(tree.animation_data.drivers):
            tree.animation_data.drivers.remove(fcurve)
    tree.nodes.clear()
    _interface(tree)
    b = _Builder(tree)
    group_in = b.node("NodeGroupInput")
    g = {socket.name: socket for socket in group_in.outputs if socket.name}

    kdC = b.scale(g["Color"], g["Diffuse"])
    ksCs = b.scale(g["Specular Color"], g["Specular"])
    ambient = b.scale(g["Color"], g["Ambient"])
    specular_on = b.compare("GREATER_THAN", g["Specular"], 0.0)
    material = (kdC, ksCs, ambient, specular_on, g["Exponent"], g["Shininess"])

    camera = b.info(b.node("GeometryNodeInputActiveCamera").outputs[0])
    camera_z = b.unit(b.direction(camera.outputs["Transform"], (0.0, 0.0, 1.0)))
    active = scene.camera
    kind = {"PERSP": 0.0, "ORTHO": 1.0, "PANO": 2.0}.get(getattr(active.data, "type", "") if active else "", 0.0)
    camera_type = b.driven_value("Camera Type", kind, "SCENE", scene, "camera.data.type")
    ortho = b.compare("EQUAL", camera_type, 1.0)  # 'PERSP' 0, 'ORTHO' 1, 'PANO' 2
    view = (camera.outputs["Location"], camera_z, ortho, camera.outputs["Transform"])

    lights = [_lamp_constants(b, lamp, i) for i, lamp in enumerate(lamps)]
    parts = b.node("GeometryNodeSeparateComponents", [(0, g["Geometry"])])
    join = b.node("GeometryNodeJoinGeometry")
    for component, fibres in (("Mesh", False), ("Curve", True)):
        geometry = parts.outputs[component]
        colour = _colour(b, g, geometry, lights, scene, view, material, fibres=fibres)
        store = b.node("GeometryNodeStoreNamedAttribute", [(0, geometry)], data_type="FLOAT_COLOR", domain="POINT")
        b.set(store.inputs["Name"], ndstore.SHADING)
        b.set(next(s for s in store.inputs if s.name == "Value" and s.enabled), colour)
        b.set(join.inputs[0], store.outputs[0])
    for other in parts.outputs:
        if other.name not in {"Mesh", "Curve"} and other.enabled:
            b.set(join.inputs[0], other)
    group_out = b.node("NodeGroupOutput")
    b.set(group_out.inputs[0], join.outputs[0])
    tree[SCENE_TAG] = scene.name
    tree[SIGNATURE_TAG] = signature(scene, lamps)
    return tree


def find_group(scene):
    """The shading group of ``scene``, or None."""
    return next(
        (t for t in bpy.data.node_groups if t.get(SCENE_TAG) == scene.name and t.bl_idname == "GeometryNodeTree"), None
    )


def ensure_group(scene, lamps):
    """The shading group of ``scene``, created or rebuilt when its lamps changed. Returns
    (group, rebuilt)."""
    tree = find_group(scene)
    if tree is not None and tree.get(SIGNATURE_TAG) == signature(scene, lamps):
        return tree, False
    if tree is None:
        name = GROUP_NAME if GROUP_NAME not in bpy.data.node_groups else f"{GROUP_NAME} ({scene.name})"
        tree = bpy.data.node_groups.new(name, "GeometryNodeTree")
    return build(tree, scene, lamps), True
