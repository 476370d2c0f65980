"""Engine half of fur generation (MODEL.md, "Mixed dimensions: conditioning, equation (6)" and "Fur
attenuation, equations (7) and (8)"): straight fibres protruding from any triangulated surface, as
in Illustration 3. The Blender layer reads the emitter mesh into arrays, calls these functions and
writes a hair ``Curves`` object: :func:`sample_surface` picks seeded roots uniformly by area
(optionally weighted by a per-vertex weight such as a vertex group), :func:`interpolate` carries
vertex attributes (positions, normals) to the roots, :func:`strand_directions` and
:func:`strand_lengths` shape the strands, :func:`strand_points` builds their points and
:func:`coat_depth` gives every point its depth h = H - y below the coat's top (eqs. 7-8), measured
perpendicular to the tangent plane at the root. Everything is vectorised numpy, seeded through
``np.random.default_rng(seed)`` so the same arguments always give the same fur, float64 out. The
roots of hair that already exists (found by UV, or kept at growth) are :mod:`fur_roots`'
(:func:`locate_uv`, :func:`sampled_roots`, :func:`indexed_roots`), re-exported here.
"""

from __future__ import annotations

import numpy as np

from .arrays import integer, real_array, real_number
from .fur_roots import UV_EDGE, indexed_roots, locate_uv, sampled_roots

__all__ = [
    "CHUNK",
    "UV_EDGE",
    "barycentric",
    "coat_depth",
    "face_normals",
    "grow_strands",
    "interpolate",
    "locate_uv",
    "root_normals",
    "sampled_roots",
    "indexed_roots",
    "sample_surface",
    "seeds",
    "strand_directions",
    "strand_lengths",
    "strand_points",
    "triangle_areas",
    "uv_tangents",
]


def _unit_rows(name, a):
    norm = np.linalg.norm(a, axis=-1, keepdims=True)
    if np.any(norm == 0):
        raise ValueError(f"{name} contains zero-length vectors")
    return a / norm


def _triangles(triangles, nverts):
    tri = np.asarray(triangles)
    if tri.ndim != 2 or tri.shape[1] != 3:
        raise ValueError(f"triangles must have shape (T, 3), got {tri.shape}")
    if len(tri) == 0:
        raise ValueError("the surface has no triangles")
    if not np.issubdtype(tri.dtype, np.integer):
        raise ValueError(f"triangles must be integer vertex indices, got dtype {tri.dtype}")
    if tri.min() < 0 or tri.max() >= nverts:
        raise ValueError(f"triangle vertex indices must lie in [0, {nverts}), got [{tri.min()}, {tri.max()}]")
    return tri.astype(np.int64)


def triangle_areas(points, triangles):
    """Areas (T,) of triangles in any dimension n >= 2, from the Gram determinant
    0.5 sqrt(|a|^2 |b|^2 - (a.b)^2) (MODEL.md, "Fur attenuation": roots uniform by area)."""
    p = real_array(points, "points", np.float64, 2)
    tri = _triangles(triangles, len(p))
    a = p[tri[:, 1]] - p[tri[:, 0]]
    b = p[tri[:, 2]] - p[tri[:, 0]]
    aa = np.einsum("ij,ij->i", a, a)
    bb = np.einsum("ij,ij->i", b, b)
    ab = np.einsum("ij,ij->i", a, b)
    return 0.5 * np.sqrt(np.maximum(aa * bb - ab * ab, 0.0))


def sample_surface(points, triangles, count, *, seed=0, weights=None, area_weighted=True):
    """Seeded fur roots on a triangulated surface (MODEL.md, "Fur attenuation"). Returns
    (tri_index (count,) int64, ascending, barycentric (count, 3) float64). Each root falls in a
    triangle with probability proportional to its area (or uniformly per triangle when
    area_weighted=False) times the mean of its three vertex ``weights`` (V,) (non-negative, e.g. a
    vertex group): the counts per triangle are one multinomial draw, and the roots come grouped by
    triangle. The point is uniform inside its triangle (barycentric (1 - s, s (1 - r), s r),
    s = sqrt of a uniform). A triangle whose vertices all have weight 0 gets no roots."""
    p = real_array(points, "points", np.float64, 2)
    tri = _triangles(triangles, len(p))
    count = integer(count, "count", 1)
    prob = triangle_areas(p, tri) if area_weighted else np.ones(len(tri))
    if area_weighted and not prob.sum() > 0:
        raise ValueError("the surface has zero total area")
    if weights is not None:
        w = np.asarray(weights, dtype=np.float64)
        if w.shape != (len(p),):
            raise ValueError(f"weights must have one value per vertex ({len(p)},), got shape {w.shape}")
        if not np.all(np.isfinite(w)) or np.any(w < 0):
            raise ValueError("weights must be finite and non-negative")
        prob = prob * w[tri].mean(axis=1)
        if not prob.sum() > 0:
            raise ValueError("every triangle has zero weight (or zero area): nowhere to grow fur")
    rng = np.random.default_rng(seed)
    # How many roots each triangle gets (one multinomial draw, exact), then the triangles in order:
    # O(T + count) and the roots come out grouped by triangle, which keeps later gathers local.
    per_triangle = rng.multinomial(count, prob / prob.sum())
    tri_index = np.repeat(np.arange(len(tri), dtype=np.int64), per_triangle)
    r = rng.random((2, count))
    s = np.sqrt(r[0])
    bary = np.empty((count, 3))
    np.multiply(s, r[1], out=bary[:, 2])
    np.subtract(s, bary[:, 2], out=bary[:, 1])
    np.subtract(1.0, s, out=bary[:, 0])
    return tri_index, bary


def interpolate(values, triangles, tri_index, barycentric):
    """Barycentric interpolation of per-vertex ``values`` (V, d) at sampled roots: (count, d)
    (MODEL.md, "Fur attenuation"; e.g. root positions, or vertex normals to renormalise)."""
    vals = real_array(values, "values", np.float64, 2)
    tri = _triangles(triangles, len(vals))
    idx = np.asarray(tri_index)
    bary = real_array(barycentric, "barycentric", np.float64, 2)
    if bary.shape != (len(idx), 3):
        raise ValueError(f"barycentric must have shape ({len(idx)}, 3), got {bary.shape}")
    if len(idx) and (idx.min() < 0 or idx.max() >= len(tri)):
        raise ValueError("tri_index out of range")
    corners = tri[idx]  # (count, 3) vertex indices
    out = vals[corners[:, 0]] * bary[:, 0:1]
    out += vals[corners[:, 1]] * bary[:, 1:2]
    out += vals[corners[:, 2]] * bary[:, 2:3]
    return out


def _perpendicular(d, q):
    """Component of q orthogonal to unit rows d, normalised; rows where it vanishes get a
    coordinate axis orthogonalised against d instead."""
    q = q - np.einsum("ij,ij->i", q, d)[:, None] * d
    norm = np.linalg.norm(q, axis=1)
    bad = norm <= 1e-9
    if np.any(bad):
        axis = np.zeros_like(d[bad])
        axis[np.arange(len(axis)), np.argmin(np.abs(d[bad]), axis=1)] = 1.0
        alt = axis - np.einsum("ij,ij->i", axis, d[bad])[:, None] * d[bad]
        q[bad] = alt
        norm[bad] = np.linalg.norm(alt, axis=1)
    return q / norm[:, None]


def strand_directions(normals, tangents=None, *, blend=0.0, jitter=0.0, seed=0):
    """Unit strand directions (S, n) (MODEL.md, eq. 6: fibres protrude from the surface with normal
    n). blend in [0, 1] turns the direction from the normal (0) to the tangent (1) through the angle
    blend * pi/2 (the tangent is first made orthogonal to the normal; where it is parallel, the
    direction stays the normal). jitter in [0, pi] tilts each direction by a seeded random angle
    phi with cos(phi) uniform in [cos(jitter), 1] (uniform over the spherical cap in 3-space)
    toward a random perpendicular."""
    nrm = _unit_rows("normals", real_array(normals, "normals", np.float64, 2))
    blend = real_number(blend, "blend", lo=0.0, hi=1.0)
    jitter = real_number(jitter, "jitter", lo=0.0, hi=np.pi)
    d = nrm
    if blend > 0.0:
        if tangents is None:
            raise ValueError("blend > 0 needs a tangent field (tangents)")
        tan = real_array(tangents, "tangents", np.float64, 2)
        if tan.shape != nrm.shape:
            raise ValueError(f"tangents shape {tan.shape} does not match normals {nrm.shape}")
        t = tan - np.einsum("ij,ij->i", tan, nrm)[:, None] * nrm
        tnorm = np.linalg.norm(t, axis=1)
        ok = tnorm > 1e-9 * np.maximum(np.linalg.norm(tan, axis=1), 1e-300)
        t = np.divide(t, tnorm[:, None], out=np.zeros_like(t), where=ok[:, None])
        theta = np.where(ok, blend * 0.5 * np.pi, 0.0)
        d = np.cos(theta)[:, None] * nrm + np.sin(theta)[:, None] * t
    if jitter > 0.0:
        rng = np.random.default_rng(seed)
        q = _perpendicular(d, rng.standard_normal(d.shape))
        cos_phi = 1.0 - rng.random(len(d)) * (1.0 - np.cos(jitter))
        sin_phi = np.sqrt(np.maximum(1.0 - cos_phi * cos_phi, 0.0))
        d = cos_phi[:, None] * d + sin_phi[:, None] * q
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def strand_lengths(count, length, *, randomness=0.0, seed=0):
    """Seeded strand lengths (count,) = length * (1 - randomness * U), U uniform in [0, 1)
    (MODEL.md, "Fur attenuation": the tip height H follows the length). randomness in [0, 1]."""
    count = integer(count, "count", 1)
    length = real_number(length, "length", lo=0.0, lo_open=True)
    randomness = real_number(randomness, "randomness", lo=0.0, hi=1.0)
    if randomness == 0.0:
        return np.full(count, float(length))
    rng = np.random.default_rng(seed)
    return float(length) * (1.0 - randomness * rng.random(count))


def strand_points(roots, directions, lengths, segments):
    """Points (S * (segments + 1), n) of straight strands root + t * length * direction,
    t = 0, 1/segments, ..., 1, strand after strand (every strand has segments + 1 points, the
    root first, the tip last) (MODEL.md, "Fur attenuation", Illustration 3)."""
    r = real_array(roots, "roots", np.float64, 2)
    d = real_array(directions, "directions", np.float64, 2)
    ln = np.asarray(lengths, dtype=np.float64)
    segments = integer(segments, "segments", 1)
    if d.shape != r.shape:
        raise ValueError(f"directions shape {d.shape} does not match roots {r.shape}")
    if ln.shape != (len(r),):
        raise ValueError(f"lengths must have shape ({len(r)},), got {ln.shape}")
    if not np.all(np.isfinite(ln)) or np.any(ln < 0):
        raise ValueError("lengths must be finite and non-negative")
    t = np.linspace(0.0, 1.0, segments + 1)
    pts = r[:, None, :] + (t[None, :, None] * ln[:, None, None]) * d[:, None, :]
    return pts.reshape(-1, r.shape[1])


def coat_depth(points, roots, root_normals, counts):
    """Depth h = H - y of every strand point below the top of the coat (MODEL.md eqs. 7-8), with
    y = (p - root) . n the point's height above the tangent plane at its root (n = unit root
    normal) and H the height of the strand's tip (its last point); clipped to >= 0. So h = H at
    the root and 0 at the tip. points (P, n) concatenated strands, counts (S,) points per strand."""
    p = real_array(points, "points", np.float64, 2)
    r = real_array(roots, "roots", np.float64, 2)
    nrm = _unit_rows("root_normals", real_array(root_normals, "root_normals", np.float64, 2))
    c = np.asarray(counts)
    if not np.issubdtype(c.dtype, np.integer) or c.shape != (len(r),):
        raise ValueError(f"counts must be ({len(r)},) integers, got shape {c.shape}, dtype {c.dtype}")
    if np.any(c < 1):
        raise ValueError("every strand needs at least one point")
    if int(c.sum()) != len(p):
        raise ValueError(f"counts add up to {int(c.sum())}, not {len(p)} points")
    if nrm.shape != r.shape or p.shape[1] != r.shape[1]:
        raise ValueError("points, roots and root_normals must share the dimension n")
    strand = np.repeat(np.arange(len(r)), c)
    y = np.einsum("ij,ij->i", p - r[strand], nrm[strand])
    tips = np.cumsum(c) - 1
    H = y[tips]
    return np.maximum(H[strand] - y, 0.0)


def seeds(seed):
    """Three independent seeds (roots, directions, lengths) from one user seed, so the draws of
    :func:`sample_surface`, :func:`strand_directions` and :func:`strand_lengths` do not correlate."""
    return [int(s) for s in np.random.SeedSequence(int(seed) & 0xFFFFFFFF).generate_state(3)]


def face_normals(points, triangles):
    """Unit normals (T, 3) of triangles in 3-space, (b - a) x (c - a), winding kept; zero rows for
    degenerate triangles (MODEL.md, "Fur attenuation": the normal of the tangent plane at a root)."""
    p = real_array(points, "points", np.float64, 2)
    tri = _triangles(triangles, len(p))
    n = np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > 0)


def root_normals(interpolated, points, triangles, tri_index):
    """Unit outward normals (S, 3) at fur roots (MODEL.md eq. 6, "Fur attenuation"): the roots'
    barycentric vertex normals ``interpolated`` (S, 3) normalised, and where they cancel
    (|n| <= 1e-12) the normal of the root's triangle (zero if that is degenerate too). Normalises
    ``interpolated`` in place when it is a float64 array, and returns it."""
    nrm = (
        interpolated
        if isinstance(interpolated, np.ndarray) and interpolated.dtype == np.float64
        else real_array(interpolated, "interpolated", np.float64, 2)
    )
    length = np.linalg.norm(nrm, axis=1, keepdims=True)
    bad = length[:, 0] <= 1e-12
    if np.any(bad):
        nrm[bad] = face_normals(points, np.asarray(triangles)[np.asarray(tri_index)[bad]])
        length[bad] = np.maximum(np.linalg.norm(nrm[bad], axis=1, keepdims=True), 1e-300)
    nrm /= length
    return nrm


def uv_tangents(points, triangles, uv, uv_triangles):
    """Per-triangle d position / d u (T, 3) from a UV map (MODEL.md eq. 6: a tangent field for the
    strands to follow): ``uv`` (L, 2) per corner, ``uv_triangles`` (T, 3) the corners of each
    triangle. Zero where the triangle's UVs are degenerate."""
    co = real_array(points, "points", np.float64, 2)
    tri = _triangles(triangles, len(co))
    uv = real_array(uv, "uv", np.float64, 2)
    corners = _triangles(uv_triangles, len(uv))
    e1 = co[tri[:, 1]] - co[tri[:, 0]]
    e2 = co[tri[:, 2]] - co[tri[:, 0]]
    d1 = uv[corners[:, 1]] - uv[corners[:, 0]]
    d2 = uv[corners[:, 2]] - uv[corners[:, 0]]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    t = e1 * d2[:, 1:2] - e2 * d1[:, 1:2]
    ok = np.abs(det) > 1e-20
    return np.divide(t, det[:, None], out=np.zeros_like(t), where=ok[:, None])


def barycentric(points, triangles, tri_index, near):
    """Barycentric coordinates (S, 3) of the points ``near`` (S, 3) in triangles ``tri_index``
    (MODEL.md, "Fur attenuation": a converted strand's root on its surface), from the normal
    equations of near - a = w1 (b - a) + w2 (c - a); clipped to [0, 1] and renormalised, so a point
    off the triangle gets the nearest convex combination's weights."""
    co = real_array(points, "points", np.float64, 2)
    tri = _triangles(triangles, len(co))
    index = np.asarray(tri_index)
    near = real_array(near, "near", np.float64, 2)
    a, b, c = co[tri[index, 0]], co[tri[index, 1]], co[tri[index, 2]]
    v0, v1, v2 = b - a, c - a, near - a
    d00, d01, d11 = (np.einsum("ij,ij->i", x, y) for x, y in ((v0, v0), (v0, v1), (v1, v1)))
    d20, d21 = np.einsum("ij,ij->i", v2, v0), np.einsum("ij,ij->i", v2, v1)
    den = d00 * d11 - d01 * d01
    den = np.where(np.abs(den) > 0, den, 1.0)
    w1 = (d11 * d20 - d01 * d21) / den
    w2 = (d00 * d21 - d01 * d20) / den
    bary = np.clip(np.stack([1.0 - w1 - w2, w1, w2], axis=1), 0.0, 1.0)
    bary /= bary.sum(axis=1, keepdims=True)
    return bary


CHUNK = 1 << 18
"""Strands :func:`grow_strands` makes per chunk: keeps the float64 temporaries in cache-sized
blocks, and fixes how the jitter's random stream is split, so results do not depend on the machine."""

FIELD_DOMAINS = ("CONSTANT", "TRIANGLE", "VERTEX")
"""Where a tangent field lives: one vector for every root, one per triangle, one per vertex."""


def grow_strands(
    points,
    triangles,
    normals,
    tri_index,
    barycentric,
    lengths,
    segments,
    *,
    field=None,
    field_domain="VERTEX",
    blend=0.0,
    jitter=0.0,
    seed=0,
    uv=None,
    uv_triangles=None,
):
    """Straight strands on a surface in 3-space (MODEL.md eqs. 6-8, "Fur attenuation"), chunk by
    chunk (:data:`CHUNK` strands) into float32 arrays. Roots at ``tri_index`` / ``barycentric`` on
    the mesh ``points`` (V, 3), ``triangles`` (T, 3) with vertex ``normals`` (V, 3); ``lengths``
    (S,); ``segments`` per strand. Each strand leaves along its root normal (:func:`root_normals`),
    turned toward the tangent ``field`` (None: the normal; a (3,) vector for every root, or (T, 3)
    per triangle or (V, 3) per vertex as ``field_domain`` says) so that ``blend`` 0 lies along the
    field and 1 stands along the normal, then tilted by a random angle up to ``jitter``, seeded by
    ``seed`` per chunk. Returns points (S (segments + 1), 3), per-point root normals (same shape),
    coat depths (S (segments + 1),) (eqs. 7-8, equal to :func:`coat_depth` of these strands) and
    the roots' UVs (S, 2) when ``uv`` (L, 2) and ``uv_triangles`` (T, 3) are given, else None."""
    co = real_array(points, "points", np.float64, 2)
    nrm_v = real_array(normals, "normals", np.float64, 2)
    if field_domain not in FIELD_DOMAINS:
        raise ValueError(f"field_domain must be one of {list(FIELD_DOMAINS)}, got {field_domain!r}")
    segments = integer(segments, "segments", 1)
    tris, index, bary = np.asarray(triangles), np.asarray(tri_index), np.asarray(barycentric)
    lengths = np.asarray(lengths, dtype=np.float64)
    count, per = len(index), segments + 1
    out_points = np.empty((count, per, 3), dtype=np.float32)
    point_normals = np.empty((count, per, 3), dtype=np.float32)
    depth = np.empty((count, per), dtype=np.float32)
    root_uv = None if uv is None else np.empty((count, 2), dtype=np.float32)
    rest = 1.0 - np.linspace(0.0, 1.0, per)
    both = np.concatenate([co, nrm_v], axis=1)  # one gather for positions and normals
    engine_blend = 0.0 if field is None else 1.0 - float(blend)
    chunk_seeds = np.random.SeedSequence(seed).spawn(-(-count // CHUNK))
    for c, start in enumerate(range(0, count, CHUNK)):
        sl = slice(start, min(start + CHUNK, count))
        idx, bc = index[sl], bary[sl]
        pn = interpolate(both, tris, idx, bc)
        roots = pn[:, :3]
        nrm = root_normals(pn[:, 3:], co, tris, idx)
        tangents = None
        if field is not None and field_domain == "CONSTANT":
            tangents = np.broadcast_to(np.asarray(field, dtype=np.float64), nrm.shape)
        elif field is not None and field_domain == "TRIANGLE":
            tangents = field[idx]
        elif field is not None:
            tangents = interpolate(field, tris, idx, bc)
        chunk_seed = int(chunk_seeds[c].generate_state(1)[0])
        d = strand_directions(nrm, tangents, blend=engine_blend, jitter=jitter, seed=chunk_seed)
        out_points[sl] = strand_points(roots, d, lengths[sl], segments).reshape(-1, per, 3)
        point_normals[sl] = nrm[:, None, :]
        # coat_depth for straight strands in closed form: the tip's height above the root's
        # tangent plane is H = length (d . n) and a point a fraction t along sits at t H, so
        # h = (1 - t) H (clipped at 0 like coat_depth; tests check the two agree)
        height = lengths[sl] * np.einsum("ij,ij->i", d, nrm)
        np.maximum(height[:, None] * rest[None, :], 0.0, out=depth[sl], casting="unsafe")
        if uv is not None:
            root_uv[sl] = interpolate(uv, uv_triangles, idx, bc)
    return out_points.reshape(-1, 3), point_normals.reshape(-1, 3), depth.ravel(), root_uv
