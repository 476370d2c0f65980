"""MODEL.md's shading sum, described once: the frame split (eqs. 1 and 3), the diffuse term and its
compensation (eqs. 1 and 5), the specular term (eq. 3), conditioning (eq. 6) and the one-sided
surface (eq. 6a), fur attenuation (eq. 8), the scene lamps' mapping to I_source (Sun, Point, Spot,
Area, as ``operators/scene_data`` describes it) and the similarity test that picks the space the sum
is evaluated in. Each function takes a *builder* ``b`` and values that the builder made or took in:
:class:`codim_addon.numpy_builder.NumpyBuilder` evaluates the description on numpy arrays (the core
tests hold it to ``model.py``; the bake reads lamps through it), and ``operators/node_builder``
emits it as labelled Geometry Nodes in a Frame per equation, with :data:`SPLIT`,
:data:`POWER` and :data:`LAMP_TERM` as node groups (live shading). Values are scalars or 3-vectors, per point (fields)
or single values; conditions that select a branch are single values (Python bools, or a group's
boolean inputs), so Geometry Nodes evaluates only the branch taken and the numpy builder may skip
the other. This is the 3-space sum live shading evaluates (one frame vector: a surface's unit
normal or a fibre's unit tangent); ``shading.shade`` is the bake's hand-optimised kernel for any
k < n, tested against this description.
"""

import math
from dataclasses import dataclass

from .frames import CLEAR, FOLD
from .model import SIN_FLOOR

MIN_DISTANCE = 1e-3
"""Smallest lamp-to-object distance (metres) in a lamp's falloff, so a lamp inside an object stays finite."""

LAMP_TYPES = {"POINT": 0, "SUN": 1, "SPOT": 2, "AREA": 4}
"""Blender's light types and their numbers (what a driver on ``Light.type`` reads)."""

POINT, SUN, SPOT, AREA = 0, 1, 2, 4


@dataclass(frozen=True)
class Group:
    """A named piece of the description that a builder may emit once and call many times (a node
    group): ``function(b, **inputs)`` returns a dict of ``outputs``. ``inputs`` and ``outputs`` are
    (name, kind, default) with kind 'FLOAT', 'VECTOR', 'BOOLEAN', 'INT' or 'MATRIX'."""

    name: str
    inputs: tuple
    outputs: tuple
    function: object
    description: str = ""
    shared: bool = True
    """Whether the group's content depends only on the description (one node group for every
    scene), not on what it was made for (a scene's lamps)."""


# ------------------------------------------------------------------------------------------------
# eqs. 1 and 3: the tangent/normal split


def _split(b, f, x, fibre):
    """Split the unit direction x by the frame vector f: the projection a = f . x and |x_N|^2, for a
    surface's normal f a^2, for a fibre's tangent f the squared explicit residual x - a f (never
    1 - a^2: MODEL.md's numerics). The fused 3-space form of ``nd_equations.split`` (a test holds
    the two together)."""
    with b.frame("eqs. 1, 3: x = x_T + x_N"):
        a = b.name(b.dot(f, x), "a = f . x")
        residual = b.name(b.vmul_add(f, b.mul(a, -1.0), x), "x_N = x - a t")
        residual_squared = b.dot(residual, residual)
        squared = b.name(b.select(fibre, residual_squared, b.mul(a, a)), "|x_N|^2")
        along_normal = b.absolute(a)  # a surface's |x_N| = |n . x|
        norm = b.select(fibre, b.sqrt(residual_squared), along_normal)
        return {"a": a, "x_N^2": squared, "|x_N|": b.name(norm, "|x_N|")}


SPLIT = Group(
    "Codim Split",
    inputs=(("f", "VECTOR", (0.0, 0.0, 1.0)), ("x", "VECTOR", (0.0, 0.0, 1.0)), ("Fibre", "BOOLEAN", False)),
    outputs=(("a", "FLOAT", 0.0), ("x_N^2", "FLOAT", 0.0), ("|x_N|", "FLOAT", 0.0)),
    function=lambda b, **i: _split(b, i["f"], i["x"], i["Fibre"]),
    description="eqs. 1, 3: a unit direction x split by the frame vector f (a surface's normal, a fibre's tangent)",
)


def split(b, f, x, fibre):
    """(a, |x_N|^2, |x_N|) of the unit direction ``x`` split by the unit frame vector ``f``:
    ``fibre`` says whether f is a tangent (k = 1) or a normal (k = 2; then |x_N| = |a|, no square
    root). MODEL.md eqs. (1) and (3)."""
    out = b.call(SPLIT, f=f, x=x, Fibre=fibre)
    return out["a"], out["x_N^2"], out["|x_N|"]


# ------------------------------------------------------------------------------------------------
# the terms of one light


def diffuse(b, x_N2, x_N, p):
    """sin^p(alpha) = (|l_N|^2)^(p/2), the norm |l_N| = ``x_N`` itself when p = 1: eqs. (1) and (5)."""
    with b.frame("eqs. 1, 5: sin^p(alpha) = |l_N|^p"):
        return b.name(b.select(b.equal(p, 1.0), x_N, power(b, x_N2, b.mul(p, 0.5))), "sin^p")


def specular_cosine(b, al, l_N, av, v_N, l, v, fibre):
    """S = |l_N| |v_N| - l_T . v_T (eq. 3): l_T . v_T = a_l a_v for a tangent, l . v - a_l a_v for a
    normal; the norms are the square roots the diffuse term and the view already took (v inside T
    needs no case)."""
    with b.frame("eq. 3: S = |l_N||v_N| - l_T . v_T"):
        product = b.mul(al, av)
        tangential = b.select(fibre, product, b.sub(b.dot(l, v), product))
        return reflection_cosine(b, l_N, v_N, b.name(tangential, "l_T . v_T"))


def reflection_cosine(b, l_N, v_N, tangential):
    """S = v . r = |l_N| |v_N| - l_T . v_T (eq. 3), the cosine between v and the reflection nearest
    to it, from the norms and ``tangential`` = l_T . v_T; the 3-space sum (:func:`specular_cosine`)
    and the n-space sum (``nd_equations``) both end here."""
    return b.name(b.sub(b.mul(l_N, v_N), tangential), "S")


def add_highlight(b, colour, rgb, amount, specular):
    """``colour`` + ``rgb`` ``amount``, the specular term of "Putting it together" added where
    ``specular`` (k_s > 0) holds, else ``colour`` as it is (so k_s = 0 costs nothing); both sums
    add their highlights through it."""
    return b.select(specular, b.vmul_add(rgb, amount, colour), colour)


WHOLE_BITS = 10
"""Whole exponents below 2^WHOLE_BITS are raised by squaring (:data:`POWER`)."""


def _power(b, x, e):
    """x^e for x in [0, 1]: for a whole e in [0, 2^WHOLE_BITS), the product of the squares x^(2^i)
    of e's set bits (a multiplication per square and per bit, a tenth of what Power costs per
    point; switches on single values, so the squares above e's top bit are never evaluated), else
    Power. The bits are taken from the top (e >= 2^i, subtract it): what remains is 0 exactly when
    e is whole and below the bound."""
    with b.frame("x^e: squares for a whole e"):
        bits = []
        rest = e
        for i in reversed(range(WHOLE_BITS)):
            bit = b.greater(rest, 2.0**i - 0.5)
            rest = b.select(bit, b.sub(rest, 2.0**i), rest)
            bits.append(bit)
        result = None
        square = x
        for i, bit in enumerate(reversed(bits)):
            if i:
                square = b.mul(square, square)
            result = b.select(
                bit, square if result is None else b.mul(result, square), 1.0 if result is None else result
            )
        return {"x^e": b.select(b.equal(rest, 0.0), result, b.power(x, e))}


POWER = Group(
    "Codim Power",
    inputs=(("x", "FLOAT", 0.0), ("e", "FLOAT", 1.0)),
    outputs=(("x^e", "FLOAT", 0.0),),
    function=lambda b, **i: _power(b, i["x"], i["e"]),
    description="x^e for x in [0, 1]: by squaring for a whole exponent e, else Power",
)


def power(b, x, e):
    """x^e for x in [0, 1] (:data:`POWER`)."""
    return b.call(POWER, x=x, e=e)["x^e"]


def highlight(b, S, e):
    """clamp(S)^e, the specular term of eq. (3) (S <= 1)."""
    return b.name(power(b, b.clamp01(S), e), "clamp(S)^e")


def conditioning(b, nl):
    """clamp(n . l): a fibre conditioned by its surface's outward normal n, eq. (6)."""
    with b.frame("eq. 6: clamp(n . l)"):
        return b.name(b.maximum(nl, 0.0), "clamp(n . l)")


def one_sided(b, al):
    """[n . l > 0]: a closed surface lit on the side its outward normal faces only, eq. (6a)."""
    with b.frame("eq. 6a: [n . l > 0]"):
        return b.name(b.greater(al, 0.0), "[n . l > 0]")


def path_factor(b, nx):
    """1 / max(|n . x|, floor): a coat's path length per unit of depth toward x, d / h (eq. 8)."""
    return b.div(1.0, b.maximum(b.absolute(nx), SIN_FLOOR))


def log_keep(b, rho):
    """log(1 - rho), the log of what a unit length of coat lets through (eq. 8)."""
    return b.log(b.sub(1.0, rho))


def attenuation(b, h_log, in_factor, out_factor):
    """(1 - rho)^(d_in + d_out) = exp(h log(1 - rho) (1/sin_in + 1/sin_out)), eq. (8)."""
    with b.frame("eq. 8: (1 - rho)^(d_in + d_out)"):
        return b.name(b.exp(b.mul(h_log, b.add(in_factor, out_factor))), "(1 - rho)^d")


# ------------------------------------------------------------------------------------------------
# lamps: scene_data's mapping of Blender's lamps to the model's l and I_source


def lamp(b, kind, colour, power, matrix, axis, spot_size, spot_blend, centre, P, to_space):
    """One lamp as the model's light: (l toward the light, in the sum's space, unit; its RGB
    I_source). ``kind`` is a number of :data:`LAMP_TYPES`; ``matrix`` is the lamp's world matrix and
    ``axis`` the direction it shines from in its own space (+Z: it shines along -Z); ``centre`` is
    the centre of the lit object's world bounding box, where the falloff is evaluated; ``P`` the
    points in the sum's space and ``to_space`` the matrix taking world values there. With
    I = colour * power: Sun: I. Point: I / (4 pi r^2). Spot: the point lamp times Cycles' smooth
    cone, smoothstep(0, (1 - cos(size/2)) blend, cos(theta) - cos(size/2)). Area:
    I max(cos(theta), 0) / (pi r^2); theta is the angle between -axis and the object."""
    with b.frame("lamp: l and I_source"):
        position = b.name(b.transform_point(matrix, (0.0, 0.0, 0.0)), "lamp position")
        axis = b.name(b.unit(b.transform_direction(matrix, axis)), "lamp axis")
        sun = b.equal(kind, float(SUN))
        to_lamp = b.unit(b.vsub(b.transform_point(to_space, position), P))
        toward = b.select(sun, b.unit(b.transform_direction(to_space, axis)), to_lamp)
        offset = b.vsub(centre, position)
        r = b.name(b.maximum(b.length(offset), MIN_DISTANCE), "r")
        r2 = b.mul(r, r)
        cos_theta = b.name(b.div(b.dot(b.vscale(axis, -1.0), offset), r), "cos theta")
        point = b.div(1.0, b.mul(r2, 4.0 * math.pi))
        cos_half = b.cos(b.mul(spot_size, 0.5))
        x = b.sub(cos_theta, cos_half)
        t = b.clamp01(b.div(x, b.maximum(b.mul(b.sub(1.0, cos_half), spot_blend), SIN_FLOOR)))
        cone = b.mul(b.mul(b.mul(t, t), b.sub(3.0, b.mul(t, 2.0))), b.greater(x, 0.0))
        area = b.div(b.maximum(cos_theta, 0.0), b.mul(r2, math.pi))
        factor = b.select(
            b.equal(kind, float(AREA)),
            area,
            b.select(b.equal(kind, float(SPOT)), b.mul(point, cone), point),
        )
        rgb = b.vscale(colour, power)
        intensity = b.vmaximum(b.vscale(rgb, b.select(sun, 1.0, factor)), (0.0, 0.0, 0.0))
        return b.name(toward, "l"), b.name(intensity, "I_source")


def _lamp_term(b, **i):
    """One lamp's part of the sum, added to ``Colour In``: MODEL.md "Putting it together"."""
    l, intensity = lamp(
        b, i["Type"], i["Colour"], i["Power"], i["Lamp"], i["Axis"], i["Spot Size"], i["Spot Blend"], i["Centre"],
        i["P"], i["To Space"],
    )  # fmt: skip
    fibre = i["Fibre"]
    al, l_N2, l_N = split(b, i["f"], l, fibre)
    sin_p = diffuse(b, l_N2, l_N, i["p"])
    with b.frame("eqs. 6, 6a, 8: the light's weight w"):
        nl = b.name(b.dot(i["n"], l), "n . l")
        fur = b.mul(
            b.select(i["Conditioned"], conditioning(b, nl), 1.0),
            b.select(i["Attenuated"], attenuation(b, i["h log(1 - rho)"], path_factor(b, nl), i["1/sin_out"]), 1.0),
        )
        w = b.name(b.select(fibre, fur, b.select(i["Self-Shadowing"], one_sided(b, al), 1.0)), "w")
    S = specular_cosine(b, al, l_N, i["a_v"], i["|v_N|"], l, i["v"], fibre)
    with b.frame("I (k_d C sin^p + k_s C_s clamp(S)^e) w"):
        colour = b.vmul_add(b.vmul(intensity, i["k_d C"]), b.mul(sin_p, w), i["Colour In"])
        specular = b.mul(highlight(b, S, i["e"]), w)
        colour = add_highlight(b, colour, b.vmul(intensity, i["k_s C_s"]), specular, i["Specular"])
        return {"Colour Out": b.name(colour, "colour")}


_V = (0.0, 0.0, 0.0)
LAMP_TERM = Group(
    "Codim Lamp Term",
    inputs=(
        ("Colour In", "VECTOR", _V),
        ("Type", "INT", SUN),
        ("Colour", "VECTOR", (1.0, 1.0, 1.0)),
        ("Power", "FLOAT", 1.0),
        ("Lamp", "MATRIX", None),
        ("Axis", "VECTOR", (0.0, 0.0, 1.0)),
        ("Spot Size", "FLOAT", math.pi / 4.0),
        ("Spot Blend", "FLOAT", 0.15),
        ("Centre", "VECTOR", _V),
        ("To Space", "MATRIX", None),
        ("P", "VECTOR", _V),
        ("f", "VECTOR", (0.0, 0.0, 1.0)),
        ("Fibre", "BOOLEAN", False),
        ("v", "VECTOR", (0.0, 0.0, 1.0)),
        ("a_v", "FLOAT", 0.0),
        ("|v_N|", "FLOAT", 0.0),
        ("n", "VECTOR", (0.0, 0.0, 1.0)),
        ("Self-Shadowing", "BOOLEAN", False),
        ("Conditioned", "BOOLEAN", False),
        ("Attenuated", "BOOLEAN", False),
        ("h log(1 - rho)", "FLOAT", 0.0),
        ("1/sin_out", "FLOAT", 1.0),
        ("p", "FLOAT", 1.0),
        ("e", "FLOAT", 20.0),
        ("Specular", "BOOLEAN", False),
        ("k_d C", "VECTOR", _V),
        ("k_s C_s", "VECTOR", _V),
    ),
    outputs=(("Colour Out", "VECTOR", _V),),
    function=_lamp_term,
    description="One lamp's term of the sum: I_i cond_i atten_i (k_d C sin^p(alpha_i) + k_s C_s clamp(S_i)^e)",
)
"""One lamp's term; its inputs are the lamp (type, RGB power, axis, position, spot shape), the
shared per-point values (P, the frame vector f, the view v and its split, the root normal n, the
coat's h log(1 - rho) and 1/sin_out) and the material."""


@dataclass
class Lamp:
    """A lamp's inputs to :data:`LAMP_TERM` (values of the builder: numbers, or driven sockets)."""

    kind: object
    colour: object
    power: object
    matrix: object = None
    axis: object = (0.0, 0.0, 1.0)
    spot_size: object = math.pi / 4.0
    spot_blend: object = 0.15


_S = 1.0 / math.sqrt(3.0)
DEFAULT_CAMERA_AXIS = (-_S, _S, _S)
"""The default light's direction in camera space: from the upper left, toward the viewer."""
DEFAULT_WORLD_AXIS = (-_S, -_S, _S)
"""The default light's direction without a camera: from the world's left, front and top."""


def default_lamp(camera_matrix):
    """The light of a scene without lamps: a white Sun of strength 1 from the camera's upper left
    (``camera_matrix``, the camera's world matrix), or from :data:`DEFAULT_WORLD_AXIS` (None)."""
    if camera_matrix is None:
        return Lamp(SUN, (1.0, 1.0, 1.0), 1.0, None, DEFAULT_WORLD_AXIS)
    return Lamp(SUN, (1.0, 1.0, 1.0), 1.0, camera_matrix, DEFAULT_CAMERA_AXIS)


# ------------------------------------------------------------------------------------------------
# the sum


LAMPS_PER_GROUP = 8
"""Lamp terms per "Codim Lamps" group: a node tree's links cost more the more sockets it holds,
so many lamps are built as several small trees (benchmarks/README.md, "Lamps")."""

_LAMP_INPUTS = ("Type", "Colour", "Power", "Lamp", "Axis", "Spot Size", "Spot Blend")
_SHARED_INPUTS = tuple(item for item in LAMP_TERM.inputs if item[0] not in _LAMP_INPUTS)


def lamps_group(lamps, first=0):
    """The terms of ``lamps`` (numbered from ``first``), each added to ``Colour In`` in turn: a
    group of its own, whose inputs are what every lamp term shares. A lamp may be a function of
    the builder returning its :class:`Lamp`, for values that must be made where the term is."""

    def function(b, **shared):
        colour = shared["Colour In"]
        for lamp_ in lamps:
            lamp_ = lamp_(b) if callable(lamp_) else lamp_
            own = {
                "Type": lamp_.kind,
                "Colour": lamp_.colour,
                "Power": lamp_.power,
                "Lamp": lamp_.matrix,
                "Axis": lamp_.axis,
                "Spot Size": lamp_.spot_size,
                "Spot Blend": lamp_.spot_blend,
            }
            colour = b.call(LAMP_TERM, **{**shared, **own, "Colour In": colour})["Colour Out"]
        return {"Colour Out": colour}

    return Group(
        f"Codim Lamps {first + 1}-{first + len(lamps)}",
        inputs=_SHARED_INPUTS,
        outputs=LAMP_TERM.outputs,
        function=function,
        description="The terms of the scene's lamps, one Lamp Term each",
        shared=False,
    )


def shade(b, *, P, f, fibre, v, n, lamps, material, to_space, centre, self_shadowing, h=0.0, rho=0.0):
    """RGB of MODEL.md's "Putting it together", clamped to [0, 1]:
    k_a C + sum_i I_i cond_i atten_i (k_d C sin^p(alpha_i) + k_s C_s clamp(S_i)^e).

    ``P`` points, ``f`` unit frame vectors (a surface's outward normal, ``fibre`` False, or a fibre's
    tangent), ``v`` unit directions toward the eye, all in the sum's space; ``to_space`` takes world
    values there. Fibres with a root normal ``n`` are conditioned (eq. 6) when ``self_shadowing``,
    attenuated (eq. 8) by a coat of density ``rho`` > 0 above them (depth ``h``); surfaces are lit
    one-sided (eq. 6a) when ``self_shadowing``. ``material`` is a dict: C, k_a, k_d, k_s, e (the
    shininess), C_s, p (the diffuse exponent), Root Normals (whether fibres have roots). ``lamps``
    are :class:`Lamp` (or functions of the builder returning one, see :func:`lamps_group`), at
    least one."""
    m = material
    with b.frame("material"):
        kdC = b.name(b.vscale(m["C"], m["k_d"]), "k_d C")
        ksCs = b.name(b.vscale(m["C_s"], m["k_s"]), "k_s C_s")
        colour = b.name(b.vscale(m["C"], m["k_a"]), "k_a C")
        specular = b.name(b.greater(m["k_s"], 0.0), "k_s > 0")
    a_v, _, v_N = split(b, f, v, fibre)
    with b.frame("eq. 8: the coat above each point"):
        roots = m["Root Normals"]
        conditioned = b.name(b.logical_and(roots, self_shadowing), "conditioned")
        attenuated = b.name(b.logical_and(roots, b.greater(rho, 0.0)), "attenuated")
        h_log = b.name(b.mul(h, log_keep(b, rho)), "h log(1 - rho)")
        out_factor = b.name(path_factor(b, b.dot(n, v)), "1/sin_out")
    shared = {
        "Colour In": colour,
        "Centre": centre,
        "To Space": to_space,
        "P": P,
        "f": f,
        "Fibre": fibre,
        "v": v,
        "a_v": a_v,
        "|v_N|": v_N,
        "n": n,
        "Self-Shadowing": self_shadowing,
        "Conditioned": conditioned,
        "Attenuated": attenuated,
        "h log(1 - rho)": h_log,
        "1/sin_out": out_factor,
        "p": m["p"],
        "e": m["e"],
        "Specular": specular,
        "k_d C": kdC,
        "k_s C_s": ksCs,
    }
    for first in range(0, len(lamps), LAMPS_PER_GROUP):
        shared["Colour In"] = b.call(lamps_group(lamps[first : first + LAMPS_PER_GROUP], first), **shared)["Colour Out"]
    return clamp_colour(b, shared["Colour In"])


def clamp_colour(b, colour):
    """The sum's RGB clamped to [0, 1] (MODEL.md, "Putting it together"); the 3-space and the
    n-space sum both end here."""
    with b.frame("clamp to [0, 1]"):
        return b.name(b.vmaximum(b.vminimum(colour, (1.0, 1.0, 1.0)), (0.0, 0.0, 0.0)), "colour")


# ------------------------------------------------------------------------------------------------
# the space the sum is evaluated in


def similarity(b, x, y, z):
    """(whether the linear map with columns x, y, z is a similarity s R, its scale s): M^T M = s^2 I
    within 1e-6 s^2, s^2 the mean of the squared column lengths. In a similarity every dot product
    of unit vectors, and with them every term of the sum, is the same in world space and in the
    object's own space, where no point needs transforming."""
    with b.frame("similarity: M^T M = s^2 I"):
        squares = [b.dot(c, c) for c in (x, y, z)]
        s2 = b.div(b.add(b.add(squares[0], squares[1]), squares[2]), 3.0)
        error = 0.0
        for value in [b.sub(q, s2) for q in squares] + [b.dot(x, y), b.dot(x, z), b.dot(y, z)]:
            error = b.maximum(error, b.absolute(value))
        similar = b.logical_and(b.greater(s2, 0.0), b.less_equal(error, b.mul(s2, 1e-6)))
        return b.name(similar, "similar"), b.name(b.sqrt(s2), "s")


def fold(b, t0, t1):
    """MODEL.md eq. 6b's test of a surface's tangents t0, t1 (vectors): (c = t0 x t1, |c|, whether
    the projection folds it there: |c| <= FOLD max(|t0|, |t1|)^2), as ``frames.outward_normals``."""
    c = b.cross(t0, t1)
    size = b.length(c)
    longest = b.maximum(b.length(t0), b.length(t1))
    return c, size, b.name(b.less_equal(size, b.mul(b.mul(longest, longest), FOLD)), "fold")


# ------------------------------------------------------------------------------------------------
# a surface's outward side, fur's coat depth


def outward(b, t0, t1, m, total):
    """MODEL.md eq. 6b: the unit outward normal of a surface drawn from its tangents t0, t1, by the
    unit normal m of its face winding: c/|c| (c = t0 x t1) turned to m's side where
    |c/|c| . m| >= ``frames.CLEAR`` (m says clearly which side), else to the side most of the
    surface takes (the sign of ``total(values)``, the backend's sum over the surface, of c/|c| . m
    at the points not folded); m itself where the projection folds the surface (:func:`fold`).
    ``frames.outward_normals`` is the bake's fused form, held to this by tests/core/test_equations.py."""
    c, size, folded = fold(b, t0, t1)
    unit = b.vscale(c, b.div(1.0, b.select(folded, 1.0, size)))
    agree = b.name(b.dot(unit, m), "c . m")
    most = b.select(b.greater(0.0, total(b.select(folded, 0.0, agree))), -1.0, 1.0)
    most = b.name(most, "most of the surface's side")
    clear = b.select(b.greater(0.0, agree), -1.0, 1.0)
    side = b.select(b.greater(CLEAR, b.absolute(agree)), most, clear)
    return b.select(folded, m, b.vscale(unit, side))


def to_side(b, normal, reference):
    """``normal`` turned to the side of ``reference`` (Blender's vertex normal, which follows the
    face winding: outward on a closed surface): -normal where normal . reference < 0 (MODEL.md
    eq. 6a's outward side of a surface lit in n-space). The bake's ``gather.outward`` is its numpy
    form, held to this by tests/blender/test_node_builder.py."""
    return b.select(b.greater(0.0, b.dot(normal, reference)), b.vscale(normal, -1.0), normal)


def coat_depth(b, tip, P, n):
    """MODEL.md eq. 8's coat depth h of a fur point P: the height of its strand's ``tip`` above P
    along the unit root normal n, max((tip - P) . n, 0). ``fur.sampled_roots`` and
    ``fur.indexed_roots`` are the bake's fused form, held to this by tests/core/test_equations.py."""
    return b.maximum(b.dot(b.vsub(tip, P), n), 0.0)
