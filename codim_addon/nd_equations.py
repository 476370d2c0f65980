"""MODEL.md's n-D view and n-space sum, described once, as ``equations`` describes the 3-space sum:
the rotation in coordinate planes (MODEL.md, "Projection from n-space"), the projection to 3-space
with its pushed-forward tangents and its eyes, the orthonormal tangent frame of the rotated
derivatives (Gram-Schmidt), the view directions toward the n-D eye, and the sum of eqs. (1)-(5)
for any k < n with the one n-D light, whose terms (sin^p, clamp(S)^e) are ``equations``' own. An
n-D vector is a list of n scalars of the builder (per-point fields or single values), so both
backends run it with their scalar operations: ``numpy_builder`` (the core tests hold it to
``projection`` and ``model``) and ``operators/node_builder`` (the "Codim View" modifier's group,
which puts the view and the n-space light on what Blender draws without Python). Fur, whose
strands keep their n-D points but no derivatives, is seen by :func:`fur_view`: the bake's polyline
tangents (``frames.polyline_tangents``) of its rotated and projected points, and each strand's
root normal pushed forward from the n-D root tangent plane it keeps (``view_projection.fur_root_normals``);
the strand structure (a point's neighbours, its strand's root and tip) is read with the builder's
``strand_step``, ``curve_offset``, ``strand_first``, ``strand_size`` and ``at_point`` (:func:`strands`).
"""

import functools

from . import equations
from .projection import DEFAULT_DISTANCE, plane_names, planes

BEHIND = 1e-6
"""A point is at or behind an eye when d - x_m <= BEHIND d (``projection.project``'s float64 bound)."""


# ------------------------------------------------------------------------------------------------
# groups of n-D vectors: an n-D vector "x" of size n is the scalar sockets x1 .. xn


def _components(name, size):
    return [f"{name}{i + 1}" for i in range(size)]


def _sockets(items):
    """``equations.Group`` sockets of items (name, size) (an n-D vector) or (name, kind, default)."""
    out = []
    for item in items:
        out.extend((c, "FLOAT", 0.0) for c in _components(*item)) if len(item) == 2 else out.append(item)
    return tuple(out)


def _vector_group(name, inputs, outputs, body, description):
    """A group whose n-D vectors reach ``body(b, **values)`` as lists and come back from it as
    lists (a dict by output name): the node builder makes it one node group, of a few hundred
    nodes at most, which Blender builds far faster than one tree of thousands."""

    def function(b, **g):
        values = {item[0]: [g[c] for c in _components(*item)] if len(item) == 2 else g[item[0]] for item in inputs}
        results = body(b, **values)
        out = {}
        for item in outputs:
            value = results[item[0]]
            out.update(zip(_components(*item), value)) if len(item) == 2 else out.update({item[0]: value})
        return out

    return equations.Group(name, _sockets(inputs), _sockets(outputs), function, description)


def _call(b, group, outputs, **values):
    """Call a :func:`_vector_group` with lists for its vectors; returns its outputs (lists for vectors)."""
    names = {item[0] for item in group.inputs}
    inputs = {}
    for name, value in values.items():
        inputs.update({name: value} if name in names else zip(_components(name, len(value)), value))
    out = b.call(group, **inputs)
    return {item[0]: [out[c] for c in _components(*item)] if len(item) == 2 else out[item[0]] for item in outputs}


# ------------------------------------------------------------------------------------------------
# the rotation: R = G_last ... G_1, the planes in ``projection.planes(n)`` order


def _turn(b, c, s, x_i, x_j):
    """One plane's rotation of a vector's two components: e_i -> c e_i + s e_j."""
    return {"x_i'": b.mul_add(b.mul(s, -1.0), x_j, b.mul(c, x_i)), "x_j'": b.mul_add(s, x_i, b.mul(c, x_j))}


TURN = equations.Group(
    "Codim Turn",
    inputs=(("cos", "FLOAT", 1.0), ("sin", "FLOAT", 0.0), ("x_i", "FLOAT", 0.0), ("x_j", "FLOAT", 0.0)),
    outputs=(("x_i'", "FLOAT", 0.0), ("x_j'", "FLOAT", 0.0)),
    function=lambda b, **i: _turn(b, i["cos"], i["sin"], i["x_i"], i["x_j"]),
    description="A rotation in one coordinate plane (i, j): x_i' = c x_i - s x_j, x_j' = s x_i + c x_j",
)


def _rotate(b, angles, vectors, n):
    vectors = [list(x) for x in vectors]
    for (i, j), name, angle in zip(planes(n), plane_names(n), angles):
        with b.frame(f"rotation in the {name} plane"):
            c, s = b.name(b.cos(angle), f"cos {name}"), b.name(b.sin(angle), f"sin {name}")
            for x in vectors:
                out = b.call(TURN, cos=c, sin=s, x_i=x[i], x_j=x[j])
                x[i], x[j] = out["x_i'"], out["x_j'"]
    return vectors


@functools.lru_cache(maxsize=None)
def rotation_group(n, count):
    """The rotation of ``count`` n-D vectors (the point and its derivatives) as one group."""
    names = [f"x{j}_" for j in range(count)]
    outputs = [(name, n) for name in names]

    def body(b, angles, **vectors):
        return dict(zip(names, _rotate(b, angles, [vectors[name] for name in names], n)))

    return _vector_group(
        f"Codim Rotation {n}D ({count} vectors)",
        [("angles", n * (n - 1) // 2), *outputs],
        outputs,
        body,
        f"R x for the point and its derivatives, R = G_last ... G_1 over the planes of {n}-space",
    )


def rotate(b, angles, vectors, n):
    """``vectors`` (lists of n scalars: points and tangent rows alike) rotated by the object's view,
    x -> R x, ``angles`` aligned with ``projection.planes(n)`` (``projection.rotation_matrix``)."""
    if n <= 3 or not len(angles):
        return [list(x) for x in vectors]
    vectors = [list(x) for x in vectors]
    names = [f"x{j}_" for j in range(len(vectors))]
    out = _call(b, rotation_group(n, len(vectors)), [(name, n) for name in names], angles=list(angles),
                **dict(zip(names, vectors)))  # fmt: skip
    return [out[name] for name in names]


# ------------------------------------------------------------------------------------------------
# the projection: n -> n-1 -> ... -> 3


def project(b, x, tangents, orthographic, d):
    """The rotated point ``x`` (n scalars) and tangent rows ``tangents`` (k lists of n) projected
    to 3-space as ``projection.project`` does: orthographically (drop the last axis) or in
    perspective through an eye at distance ``d`` on the last axis of each stage, s = d / (d - x_m),
    x -> s x_(<m), J t = s t_(<m) + t_m x' / (d - x_m). ``orthographic`` is a single value. A point
    at or behind an eye (d - x_m <= BEHIND d) becomes 0 with its tangents, as the engine's mask
    makes it. Returns (point (3 scalars), tangents (k lists of 3), behind (a condition))."""
    x, tangents = list(x), [list(t) for t in tangents]
    behind = False
    for m in range(len(x), 3, -1):
        names = [f"t{j}_" for j in range(len(tangents))]
        outputs = [("x", m - 1), *[(name, m - 1) for name in names], ("behind", "BOOLEAN", False)]
        out = _call(b, stage_group(m, len(tangents)), outputs, x=x, Orthographic=orthographic, d=d,
                    **dict(zip(names, tangents)))  # fmt: skip
        x, tangents = out["x"], [out[name] for name in names]
        behind = b.logical_or(behind, out["behind"]) if behind is not False else out["behind"]
    return x, tangents, behind


def _stage(b, x, tangents, orthographic, d, m):
    with b.frame(f"projection {m}D -> {m - 1}D: s = d / (d - x_{m})"):
        denom = b.name(b.sub(d, x[-1]), f"d - x_{m}")
        bad = b.logical_and(b.logical_not(orthographic), b.less_equal(denom, b.mul(d, BEHIND)))
        safe = b.select(bad, 1.0, denom)
        s = b.name(b.select(orthographic, 1.0, b.select(bad, 0.0, b.div(d, safe))), "s")
        g = b.name(b.select(orthographic, 0.0, b.select(bad, 0.0, b.div(1.0, safe))), "1 / (d - x_m)")
        x = [b.mul(c, s) for c in x[:-1]]
        tangents = [[b.mul_add(s, t_i, b.mul(b.mul(t[-1], g), x_i)) for t_i, x_i in zip(t[:-1], x)] for t in tangents]
        return x, tangents, b.name(bad, "behind the eye")


@functools.lru_cache(maxsize=None)
def stage_group(m, k):
    """One stage of the projection, m-space to (m - 1)-space, of a point and k tangents, as a group."""
    names = [f"t{j}_" for j in range(k)]

    def body(b, x, Orthographic, d, **tangents):
        x, out, bad = _stage(b, x, [tangents[name] for name in names], Orthographic, d, m)
        return {"x": x, "behind": bad, **dict(zip(names, out))}

    return _vector_group(
        f"Codim Projection {m}D -> {m - 1}D ({k} tangents)",
        [
            ("x", m),
            *[(name, m) for name in names],
            ("Orthographic", "BOOLEAN", False),
            ("d", "FLOAT", DEFAULT_DISTANCE),
        ],
        [("x", m - 1), *[(name, m - 1) for name in names], ("behind", "BOOLEAN", False)],
        body,
        f"x -> s x_(<{m}), s = d / (d - x_{m}); J t = s t_(<{m}) + t_{m} x' / (d - x_{m}) (or drop x_{m})",
    )


# ------------------------------------------------------------------------------------------------
# lighting in n-space


def ndot(b, x, y):
    """x . y of two n-D vectors (lists of scalars)."""
    total = b.mul(x[0], y[0])
    for a, c in zip(x[1:], y[1:]):
        total = b.mul_add(a, c, total)
    return total


def _scaled(b, x, s):
    return [b.mul(c, s) for c in x]


def orthonormal(b, rows):
    """Orthonormal rows spanning ``rows`` (k lists of n scalars), the first parallel to rows[0]:
    modified Gram-Schmidt (``frames.tangent_frame``, MODEL.md "Notation and convention"). A row
    that vanishes stays 0 (the engine fills such a degenerate slot with a coordinate axis; Codim
    stores the bake's frame there instead, ``operators/view/lighting_frames.keep_frames``)."""
    k, n = len(rows), len(rows[0])
    names = [f"t{j}_" for j in range(k)]
    out = _call(b, frame_group(n, k), [(name, n) for name in names], **dict(zip(names, [list(r) for r in rows])))
    return [out[name] for name in names]


@functools.lru_cache(maxsize=None)
def frame_group(n, k):
    """:func:`orthonormal` of k rows in n-space as a group."""
    names = [f"t{j}_" for j in range(k)]
    return _vector_group(
        f"Codim Gram-Schmidt {n}D (k = {k})",
        [(name, n) for name in names],
        [(name, n) for name in names],
        lambda b, **rows: dict(zip(names, _orthonormal(b, [rows[name] for name in names]))),
        "Orthonormal tangent rows spanning the rotated derivatives (modified Gram-Schmidt)",
    )


def _orthonormal(b, rows):
    out = []
    with b.frame("T: Gram-Schmidt on the rotated derivatives"):
        for j, row in enumerate(rows):
            for q in out:
                a = ndot(b, row, q)
                row = [b.mul_add(b.mul(a, -1.0), q_i, r_i) for q_i, r_i in zip(q, row)]
            out.append([b.name(c, f"t_{j}") for c in _scaled(b, row, b.inverse_sqrt(ndot(b, row, row)))])
    return out


def unit(b, x):
    """x / |x| (0 for 0)."""
    return _scaled(b, x, b.inverse_sqrt(ndot(b, x, x)))


def view_direction(b, x, orthographic, d):
    """Unit v toward the n-D eye from the rotated point ``x`` (``projection.view_directions``):
    (eye - x) / |eye - x| with the eye at d on the last axis, or e_n for an orthographic view."""
    with b.frame("v toward the n-D eye"):
        toward = unit(b, [b.mul(c, -1.0) for c in x[:-1]] + [b.sub(d, x[-1])])
        axis = [0.0] * (len(x) - 1) + [1.0]
        return [b.name(b.select(orthographic, a, t), "v") for t, a in zip(toward, axis)]


def split(b, frame, x):
    """(a_j = t_j . x, |x_N|^2, |x_N|) of a unit n-D direction by the orthonormal tangent rows
    ``frame``: the explicit residual x_N = x - sum a_j t_j (eqs. 1 and 3; MODEL.md's numerics).
    ``equations.split`` is its fused 3-space form (one frame vector, 3-vector operations);
    ``tests/core/test_nd_equations.py::test_the_3_space_split_is_the_n_space_split`` holds the two
    together."""
    with b.frame("eqs. 1, 3: x = x_T + x_N in n-space"):
        a = [ndot(b, t, x) for t in frame]
        residual = list(x)
        for a_j, t in zip(a, frame):
            residual = [b.mul_add(b.mul(a_j, -1.0), t_i, r_i) for t_i, r_i in zip(t, residual)]
        squared = b.name(ndot(b, residual, residual), "|x_N|^2")
        return a, squared, b.name(b.sqrt(squared), "|x_N|")


_MATERIAL = (
    ("C", "VECTOR", (1.0, 1.0, 1.0)),
    ("k_a", "FLOAT", 0.0),
    ("k_d", "FLOAT", 0.0),
    ("k_s", "FLOAT", 0.0),
    ("e", "FLOAT", 20.0),
    ("C_s", "VECTOR", (1.0, 1.0, 1.0)),
    ("p", "FLOAT", 1.0),
)


@functools.lru_cache(maxsize=None)
def sum_group(n, k):
    """:func:`shade` for k tangent rows in n-space as a group."""
    names = [f"t{j}_" for j in range(k)]

    def body(b, v, l, I, **g):  # noqa: E741
        material = {item[0]: g[item[0]] for item in _MATERIAL}
        frame = [g[name] for name in names]
        return {"colour": _shade(b, frame=frame, v=v, light=l, intensity=I, material=material)}

    return _vector_group(
        f"Codim n-Space Sum {n}D (k = {k})",
        [*[(name, n) for name in names], ("v", n), ("l", n), ("I", "FLOAT", 1.0), *_MATERIAL],
        [("colour", "VECTOR", (0.0, 0.0, 0.0))],
        body,
        "k_a C + I (k_d C sin^p(alpha) + k_s C_s clamp(S)^e) in n-space, for one n-D light",
    )


def shade(b, *, frame, v, light, intensity, material):
    """RGB of MODEL.md's "Putting it together" for one n-D light, clamped to [0, 1]:
    k_a C + I (k_d C sin^p(alpha) + k_s C_s clamp(S)^e), with sin^p and clamp(S)^e from
    ``equations`` and S = |l_N||v_N| - l_T . v_T, l_T . v_T = sum a_l,j a_v,j (eq. 3). ``frame``:
    orthonormal tangent rows; ``v``, ``light``: n-D directions (``light`` is made unit here; a
    zero light lights nothing); ``material`` as for ``equations.shade``, ``intensity`` the n-D
    light's strength."""
    k, n = len(frame), len(v)
    names = [f"t{j}_" for j in range(k)]
    values = {**dict(zip(names, [list(t) for t in frame])), "v": list(v), "l": list(light), "I": intensity}
    values.update({item[0]: material[item[0]] for item in _MATERIAL})
    return _call(b, sum_group(n, k), [("colour", "VECTOR", None)], **values)["colour"]


def _shade(b, *, frame, v, light, intensity, material):
    m = material
    with b.frame("l: the n-D light, unit"):
        l = [b.name(c, "l") for c in unit(b, light)]
    a_l, l_N2, l_N = split(b, frame, l)
    sin_p = equations.diffuse(b, l_N2, l_N, m["p"])
    colour = b.vmul_add(m["C"], b.mul(b.mul(sin_p, m["k_d"]), intensity), b.vscale(m["C"], m["k_a"]))
    with b.frame("eq. 3 in n-space: S = |l_N||v_N| - l_T . v_T"):
        a_v, _, v_N = split(b, frame, v)
        tangential = b.mul(a_l[0], a_v[0])
        for x, y in zip(a_l[1:], a_v[1:]):
            tangential = b.mul_add(x, y, tangential)
        S = equations.reflection_cosine(b, l_N, v_N, tangential)
        specular = b.mul(equations.highlight(b, S, m["e"]), b.mul(m["k_s"], intensity))
    colour = equations.add_highlight(b, colour, m["C_s"], specular, b.greater(m["k_s"], 0.0))
    return equations.clamp_colour(b, colour)


def view(b, *, x, derivatives, angles, orthographic, d=DEFAULT_DISTANCE):
    """The n-D view of one point: its rotated point and derivatives, and their projection.
    Returns (rotated x, rotated derivatives, 3-space point, pushed-forward tangents, behind)."""
    rotated = rotate(b, angles, [x, *derivatives], len(x))
    point, tangents, behind = project(b, rotated[0], rotated[1:], orthographic, d)
    return rotated[0], rotated[1:], point, tangents, behind


# ------------------------------------------------------------------------------------------------
# fur: strands with n-D points and no derivatives


def polyline_tangent(b, x, previous, following, has_previous, has_following, unit_length=True):
    """The unit tangent of a polyline at the point ``x`` (a list of scalars) from its neighbours
    ``previous`` and ``following`` (:func:`strands`; they wrap on closed strands), as
    ``frames.polyline_tangents`` (MODEL.md, "Notation and convention", k = 1): the
    chord-length central difference h_b e_f + h_f e_b (e_f, e_b the unit chords forward and back,
    h_f, h_b their lengths), the one-sided chord at an open end. ``has_previous``,
    ``has_following``: whether the neighbour exists. Coincident points and cusps, which the bake
    repairs, give the degenerate 0 here. ``unit_length`` False: the tangent's direction only, for
    what makes it unit itself (:func:`orthonormal`)."""
    with b.frame("t: chord-length central difference h_b e_f + h_f e_b"):
        forward = [b.sub(f, c) for f, c in zip(following, x)]
        backward = [b.sub(c, p) for p, c in zip(previous, x)]
        h_f2 = b.name(ndot(b, forward, forward), "h_f^2")
        h_b2 = b.name(ndot(b, backward, backward), "h_b^2")
        # h_b e_f + h_f e_b = (h_b^2 (p_(i+1) - p_i) + h_f^2 (p_i - p_(i-1))) / (h_f h_b), 0 where a chord is 0
        w_f = b.select(has_previous, b.select(has_following, h_b2, 0.0), 1.0)
        w_b = b.select(has_previous, b.select(has_following, h_f2, 1.0), 0.0)
        t = [b.mul_add(w_f, f, b.mul(w_b, k)) for f, k in zip(forward, backward)]
        return [b.name(c, "t") for c in (unit(b, t) if unit_length else t)]


def strands(b, x, closable=True):
    """The strand structure at each point, as the bake reads Codim's curves: (the previous and the
    following point's index, whether each exists). A strand whose last stored point ``x`` (n
    scalars) equals its first is closed (Codim repeats a closed strand's first point at its end,
    ``objects.close_strands``): its ends then take their neighbours across the seam, the points
    before the last and after the first, as ``frames.polyline_tangents`` does skipping the zero
    closing chord. ``closable`` False: strands are known open (fur), nothing is looked up for it.
    Builder operations: ``strand_step``, ``curve_offset``, ``strand_first``, ``strand_size``,
    ``at_point``."""
    with b.frame("the strand: neighbours, closed"):
        previous, has_previous = b.strand_step(-1)
        following, has_following = b.strand_step(1)
        if not closable:
            return (previous, has_previous), (following, has_following)
        first, tip = strand_ends(b)
        closed = b.greater(b.strand_size(), 2.0)
        for c in x:
            closed = b.logical_and(closed, b.equal(b.at_point(c, tip), b.at_point(c, first)))
        closed = b.name(closed, "closed")
        before_tip, _ = b.curve_offset(-1.0, tip)
        after_first, _ = b.curve_offset(1.0, first)
        previous = b.select(has_previous, previous, b.select(closed, before_tip, previous))
        following = b.select(has_following, following, b.select(closed, after_first, following))
        return (previous, b.logical_or(has_previous, closed)), (following, b.logical_or(has_following, closed))


def strand_ends(b):
    """(the index of each point's strand's first point, of its last point): its root and tip."""
    first = b.strand_first()
    tip, _ = b.curve_offset(b.sub(b.strand_size(), 1.0), first)
    return first, tip


def captured_strands(b, x, closable=True):
    """:func:`strands` kept once evaluated (``capture``), as every field read at a neighbour is."""
    (previous, has_previous), (following, has_following) = strands(b, x, closable)
    previous, has_previous, following, has_following = b.capture([previous, has_previous, following, has_following])
    return (previous, has_previous), (following, has_following)


def strand_tangent(b, x, structure, unit_length=True):
    """:func:`polyline_tangent` of the per-point vector ``x`` along its strand (``structure``
    from :func:`strands`)."""
    (previous, has_previous), (following, has_following) = structure[:2]
    before = [b.at_point(c, previous) for c in x]
    after = [b.at_point(c, following) for c in x]
    return polyline_tangent(b, x, before, after, has_previous, has_following, unit_length)


def cross(b, x, y):
    """x x y of two 3-vectors given as lists of scalars."""
    return [
        b.mul_add(x[1], y[2], b.mul(b.mul(x[2], y[1]), -1.0)),
        b.mul_add(x[2], y[0], b.mul(b.mul(x[0], y[2]), -1.0)),
        b.mul_add(x[0], y[1], b.mul(b.mul(x[1], y[0]), -1.0)),
    ]


def root_normal(b, tangents, grow):
    """The unit root normal of a strand in 3-space (``view_projection.fur_root_normals``): the cross
    product of the root tangent plane's two pushed-forward rows ``tangents``, turned toward the
    side ``grow`` (tip - root, 3-space) the strand grows to."""
    with b.frame("n: the projected root plane's normal, toward the strand"):
        normal = cross(b, tangents[0], tangents[1])
        away = b.greater(0.0, ndot(b, normal, grow))
        normal = [b.select(away, b.mul(c, -1.0), c) for c in normal]
        return [b.name(c, "n_root") for c in unit(b, normal)]


def strand_view(b, *, x, angles, orthographic, d=DEFAULT_DISTANCE, closable=True):
    """The n-D view of a point of n-D strands without derivatives, what lighting in n-space needs:
    (rotated x, [n-D tangent of the rotated strand, not unit], 3-space point, behind). The tangent
    is the stored strand's polyline tangent rotated with it: the rotation keeps the chord lengths,
    so it is the polyline tangent of the rotated strand, read from the stored points (``x``, n
    scalars), with no value evaluated again per lookup."""
    n = len(x)
    with b.frame("T in n-space: the stored strand's polyline tangent (rotated below)"):
        tangent = strand_tangent(b, x, captured_strands(b, x, closable), unit_length=False)
    rx, nd_tangent = rotate(b, angles, [x, tangent], n)
    point, _, behind = project(b, rx, [], orthographic, d)
    return rx, [nd_tangent], point, behind


def fur_view(
    b, *, x, root_frame, angles, orthographic, d=DEFAULT_DISTANCE, fur=True, stored_normal=None, closable=True
):
    """The n-D view of a point of n-D fur: ``x`` (n scalars) its stored point, ``root_frame`` (2
    lists of n) its strand's stored n-D root tangent plane (``ndstore.read_root_frame``).
    Returns (rotated x, [n-D tangent of the rotated strand], 3-space point, [3-space tangent],
    root normal (3), behind): what the bake lights, the n-D tangent in n-space, the 3-space
    tangent and the root normal in 3-space. The 3-space tangent is the polyline tangent of the
    projected strand where ``fur`` (a condition: the bake lights fur by the tangents of what is
    drawn), else the n-D tangent pushed forward (the bake's analytic path for curves without
    derivatives, ``view_projection.projected_frames``); both are the strand's direction on straight strands.
    ``stored_normal``: None, or (the stored root normal (3 scalars), a condition: the strand keeps
    its root plane); where it keeps none the root normal is the stored one."""
    n = len(x)
    structure = captured_strands(b, x, closable)
    first, tip = b.capture(list(strand_ends(b)))
    with b.frame("T in n-space: the stored strand's polyline tangent (rotated below)"):
        tangent = strand_tangent(b, x, structure)
    rx, nd_tangent = rotate(b, angles, [x, tangent], n)
    point, (pushed,), behind = project(b, rx, [nd_tangent], orthographic, d)
    point = b.capture(point)
    with b.frame("T in 3-space: the projected strand's polyline tangent"):
        polyline = strand_tangent(b, point, structure)
        tangent = [b.select(fur, q, p) for p, q in zip(pushed, polyline)]
    normal = b.per_strand(_root_normal(b, x, root_frame, point, (first, tip), angles, orthographic, d))
    if stored_normal is not None:
        normal = [b.select(stored_normal[1], c, s) for s, c in zip(stored_normal[0], normal)]
    return rx, [nd_tangent], point, [tangent], normal, behind


def _root_normal(b, x, root_frame, point, ends, angles, orthographic, d):
    """:func:`root_normal` of a point's strand: its stored root (``x`` at the strand's first
    point) and root plane rotated and projected, turned toward its projected tip (``point``, 3
    scalars, at the last point). What is read at the strand's ends is kept (``capture``), so what
    is computed from it is the same on all the strand's points (``per_strand``)."""
    first, tip = ends
    with b.frame("the strand's root and its growth in 3-space: tip - root"):
        root = [b.name(b.at_point(c, first), "x_root") for c in x]
        grow = [b.sub(b.at_point(c, tip), b.at_point(c, first)) for c in point]
        kept = b.capture(root + grow)
    root, grow = kept[: len(x)], kept[len(x) :]
    rroot, *rframe = rotate(b, angles, [root, *root_frame], len(x))
    _, root_tangents, _ = project(b, rroot, rframe, orthographic, d)
    return root_normal(b, root_tangents, grow)
