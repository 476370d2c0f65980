"""Roots of hair that already exists on a surface (MODEL.md, eq. (6) "Mixed dimensions:
conditioning" and eqs. (7)-(8) "Fur attenuation"): :func:`locate_uv` finds the triangle of a UV map
holding a strand's ``surface_uv_coordinate`` as Blender's Sample UV Surface does (within its
tolerance :data:`UV_EDGE`, refusing overlapping maps), vectorised through a uniform grid;
:func:`sampled_roots` (roots found by UV) and :func:`indexed_roots` (roots whose triangle and
barycentric weights were kept at growth) give each strand point the unit root normal that
conditions it and its depth below its strand's tip, as the live group samples them. ``fur``, which
grows fur, re-exports them.
"""

from __future__ import annotations

import numpy as np

from .arrays import real_array

__all__ = ["UV_EDGE", "indexed_roots", "locate_uv", "sampled_roots"]

UV_EDGE = 1e-5
"""How far outside a triangle (in barycentric weight) a UV may lie and still be on it, and how far
inside two triangles it must lie to be in both (an overlapping UV map): Blender's own tolerance
(``ReverseUVSampler``), so a root sampled here is the root Sample UV Surface finds."""

_PAIRS = 1 << 20
"""(root, candidate triangle) pairs :func:`locate_uv` tests at a time (a few tens of megabytes)."""


def locate_uv(tri_uv, queries):
    """The triangle of a UV map holding each query UV, as Blender's Sample UV Surface finds it
    (MODEL.md eq. 6, "Fur attenuation": a hair strand's root from its ``surface_uv_coordinate``).
    ``tri_uv`` (T, 3, 2) the UVs of each triangle's corners, ``queries`` (S, 2). Returns
    (triangle (S,) int64, barycentric weights (S, 3) float64, found (S,) bool): the triangle
    whose weights lie least outside [0, 1] (within :data:`UV_EDGE`); not found when none does, or
    when the UV lies inside two triangles (an overlapping map). Vectorised through a uniform grid
    of about one triangle per cell over the map's bounding box."""
    tri = real_array(tri_uv, "tri_uv", np.float64, 3)
    if tri.shape[1:] != (3, 2):
        raise ValueError(f"tri_uv must have shape (T, 3, 2), got {tri.shape}")
    q = real_array(queries, "queries", np.float64, 2)
    if q.shape[1] != 2:
        raise ValueError(f"queries must have shape (S, 2), got {q.shape}")
    count = len(q)
    best_tri = np.zeros(count, dtype=np.int64)
    best_bary = np.zeros((count, 3))
    found = np.zeros(count, dtype=bool)
    if not len(tri) or not count:
        return best_tri, best_bary, found
    lo_t, hi_t = tri.min(axis=1), tri.max(axis=1)  # (T, 2) triangle bounds
    lo, hi = lo_t.min(axis=0), hi_t.max(axis=0)
    cells = int(np.clip(np.ceil(np.sqrt(len(tri))), 1, 2048))
    size = np.maximum(hi - lo, 1e-30) / cells

    def cell(uv):
        return np.clip(np.floor((uv - lo) / size), 0, cells - 1).astype(np.int64)

    margin = UV_EDGE * (hi_t - lo_t)  # a UV on an edge reaches the neighbouring cell's triangles
    c0, c1 = cell(lo_t - margin), cell(hi_t + margin)
    width = c1[:, 0] - c0[:, 0] + 1
    covered = width * (c1[:, 1] - c0[:, 1] + 1)
    owner = np.repeat(np.arange(len(tri)), covered)
    k = np.arange(len(owner)) - np.repeat(np.cumsum(covered) - covered, covered)
    pair_cell = (c0[owner, 1] + k // width[owner]) * cells + c0[owner, 0] + k % width[owner]
    order = np.argsort(pair_cell, kind="stable")
    cell_tri = owner[order]
    start = np.searchsorted(pair_cell[order], np.arange(cells * cells + 1))
    qc = cell(q)
    qcell = qc[:, 1] * cells + qc[:, 0]
    first, candidates = start[qcell], start[qcell + 1] - start[qcell]
    ends = np.cumsum(candidates)
    begin = 0
    while begin < count:  # blocks of roots with at most _PAIRS candidate pairs (at least one root)
        stop = max(int(np.searchsorted(ends, ends[begin] - candidates[begin] + _PAIRS, side="right")), begin + 1)
        n = candidates[begin:stop]
        root = np.repeat(np.arange(begin, stop), n)
        if len(root):
            offset = np.arange(len(root)) - np.repeat(np.cumsum(n) - n, n)
            t = cell_tri[first[root] + offset]
            a, b, c = tri[t, 0], tri[t, 1], tri[t, 2]
            v0, v1, v2 = b - a, c - a, q[root] - a
            den = v0[:, 0] * v1[:, 1] - v1[:, 0] * v0[:, 1]
            ok = den != 0
            den = np.where(ok, den, 1.0)
            w1 = (v2[:, 0] * v1[:, 1] - v1[:, 0] * v2[:, 1]) / den
            w2 = (v0[:, 0] * v2[:, 1] - v2[:, 0] * v0[:, 1]) / den
            bary = np.stack([1.0 - w1 - w2, w1, w2], axis=1)
            outside = np.where(ok, np.maximum(-bary, bary - 1.0).max(axis=1), np.inf)
            inside = np.bincount(root - begin, weights=outside < -UV_EDGE, minlength=stop - begin)
            pick = np.lexsort((outside, root))  # by root, then least outside first
            head = pick[np.searchsorted(root[pick], np.arange(begin, stop))[n > 0]]
            rows = root[head]
            best_tri[rows], best_bary[rows] = t[head], bary[head]
            found[rows] = (outside[head] < UV_EDGE) & (inside[rows - begin] <= 1)
        begin = stop
    return best_tri, best_bary, found


def sampled_roots(points, counts, tri_normals, tri_uv, root_uv):
    """Root normals and coat depths of hair attached to a surface, as the live group samples them
    (MODEL.md eqs. 6-8): each strand's root normal is the surface's vertex normals interpolated at
    its ``surface_uv_coordinate`` (:func:`locate_uv`), unit; each point's depth h = max((tip - p)
    . n, 0) is the height of its strand's tip above it, perpendicular to the tangent plane at the
    root. ``points`` (P, 3) concatenated strands in the space of the normals, ``counts`` (S,),
    ``tri_normals`` (T, 3, 3) the vertex normals at each triangle's corners, ``tri_uv`` (T, 3, 2),
    ``root_uv`` (S, 2). Returns (normals (P, 3), depths (P,), strands not on the UV map (S,) bool);
    those strands get zero normals (unconditioned light is zero, as live gives) and zero depths."""
    p = real_array(points, "points", np.float64, 2)
    c = np.asarray(counts)
    if not np.issubdtype(c.dtype, np.integer) or c.ndim != 1 or int(c.sum()) != len(p) or np.any(c < 1):
        raise ValueError(f"counts must be (S,) positive integers adding up to {len(p)} points")
    corner = real_array(tri_normals, "tri_normals", np.float64, 3)
    tri, bary, found = locate_uv(tri_uv, root_uv)
    if len(tri) != len(c):
        raise ValueError(f"root_uv has {len(tri)} rows for {len(c)} strands")
    normal = np.einsum("sk,skn->sn", bary, corner[tri]) if len(corner) else np.zeros((len(c), 3))
    return _roots_of(p, c, normal, found)


def indexed_roots(points, counts, corner_normals, weights):
    """:func:`sampled_roots` for fur whose roots' triangles and barycentric weights were kept at
    growth (MODEL.md eqs. 6-8; the live group's path for deformed Codim fur): ``corner_normals``
    (S, 3, 3) the surface's vertex normals at each strand's triangle's corners, ``weights`` (S, 3).
    Returns (normals (P, 3), depths (P,), strands without a normal (S,) bool)."""
    p = real_array(points, "points", np.float64, 2)
    c = np.asarray(counts)
    if not np.issubdtype(c.dtype, np.integer) or c.ndim != 1 or int(c.sum()) != len(p) or np.any(c < 1):
        raise ValueError(f"counts must be (S,) positive integers adding up to {len(p)} points")
    corner = real_array(corner_normals, "corner_normals", np.float64, 3)
    w = real_array(weights, "weights", np.float64, 2)
    if len(corner) != len(c) or len(w) != len(c):
        raise ValueError(f"corner_normals and weights need one row per strand ({len(c)})")
    return _roots_of(p, c, np.einsum("sk,skn->sn", w, corner), np.ones(len(c), dtype=bool))


def _roots_of(p, c, normal, found):
    """Unit root normals per point, depths below each strand's tip (eq. 8), and the strands
    without a normal, from the interpolated root normals (S, 3)."""
    length = np.linalg.norm(normal, axis=1, keepdims=True)
    ok = found & (length[:, 0] > 0)
    normal = np.divide(normal, length, out=np.zeros_like(normal), where=ok[:, None])
    per_point = np.repeat(normal, c, axis=0)
    tips = np.repeat(p[np.cumsum(c) - 1], c, axis=0)
    depth = np.maximum(np.einsum("ij,ij->i", tips - p, per_point), 0.0)
    return per_point, depth, ~ok
