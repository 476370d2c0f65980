"""Engine half of fur generation (MODEL.md, "Mixed dimensions: conditioning, equation (6)" and "Fur
attenuation, equations (7) and (8)"): straight fibres protruding from any triangulated surface, as
in Illustration 3. The Blender layer reads the emitter mesh into arrays, calls these functions and
writes a hair ``Curves`` object: :func:`sample_surface` picks seeded roots uniformly by area
(optionally weighted by a per-vertex weight such as a vertex group), :func:`interpolate` carries
vertex attributes (positions, normals) to the roots, :func:`strand_directions` and
:func:`strand_lengths` shape the strands, :func:`strand_points` builds their points and
:func:`coat_depth` gives every point its depth h = H - y below the coat's top (eqs. 7-8), measured
perpendicular to the tangent plane at the root. Everything is vectorised numpy, seeded through
``np.random.default_rng(seed)`` so the same arguments always give the same fur, float64 out.
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np

__all__ = [
    "coat_depth",
    "interpolate",
    "sample_surface",
    "strand_directions",
    "strand_lengths",
    "strand_points",
    "triangle_areas",
]


def _count(name, value, minimum=1):
    if isinstance(value, bool) or not isinstance(value, Integral) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _vectors(name, value, ndim=2):
    a = np.asarray(value, dtype=np.float64)
    if a.ndim != ndim:
        raise ValueError(f"{name} must be a {ndim}-D array, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return a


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
    p = _vectors("points", points)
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
    p = _vectors("points", points)
    tri = _triangles(triangles, len(p))
    count = _count("count", count)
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
    vals = _vectors("values", values)
    tri = _triangles(triangles, len(vals))
    idx = np.asarray(tri_index)
    bary = _vectors("barycentric", barycentric)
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
    nrm = _unit_rows("normals", _vectors("normals", normals))
    if isinstance(blend, bool) or not isinstance(blend, Real) or not 0.0 <= blend <= 1.0:
        raise ValueError(f"blend must be in [0, 1], got {blend!r}")
    if isinstance(jitter, bool) or not isinstance(jitter, Real) or not 0.0 <= jitter <= np.pi:
        raise ValueError(f"jitter must be an angle in [0, pi], got {jitter!r}")
    d = nrm
    if blend > 0.0:
        if tangents is None:
            raise ValueError("blend > 0 needs a tangent field (tangents)")
        tan = _vectors("tangents", tangents)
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
    count = _count("count", count)
    if isinstance(length, bool) or not isinstance(length, Real) or not (np.isfinite(length) and length > 0):
        raise ValueError(f"length must be a positive finite number, got {length!r}")
    if isinstance(randomness, bool) or not isinstance(randomness, Real) or not 0.0 <= randomness <= 1.0:
        raise ValueError(f"randomness must be in [0, 1], got {randomness!r}")
    if randomness == 0.0:
        return np.full(count, float(length))
    rng = np.random.default_rng(seed)
    return float(length) * (1.0 - randomness * rng.random(count))


def strand_points(roots, directions, lengths, segments):
    """Points (S * (segments + 1), n) of straight strands root + t * length * direction,
    t = 0, 1/segments, ..., 1, strand after strand (every strand has segments + 1 points, the
    root first, the tip last) (MODEL.md, "Fur attenuation", Illustration 3)."""
    r = _vectors("roots", roots)
    d = _vectors("directions", directions)
    ln = np.asarray(lengths, dtype=np.float64)
    segments = _count("segments", segments)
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
    p = _vectors("points", points)
    r = _vectors("roots", roots)
    nrm = _unit_rows("root_normals", _vectors("root_normals", root_normals))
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
