"""Orthonormal frames of the tangent space T and normal space N of a k-manifold in n-space (MODEL.md,
"Notation and convention"), built from parametric derivatives, polylines (curves, fur strands) or
triangle meshes, for the shading functions, which take T (or N, whichever is smaller) as an
``(..., k, n)`` stack of orthonormal rows. Every builder returns the frame together with a boolean
``degenerate`` mask flagging points where the input does not determine the tangent space (zero or
parallel derivatives, poles, coincident or doubling-back polyline points, isolated mesh vertices);
those points still receive a finite, valid orthonormal frame (a deterministic completion), so
downstream shading never sees NaN. Everything is vectorised over points; the only Python loops run
over the tiny fixed dimensions k and n. float32 and float64 inputs keep their dtype (other numeric
inputs become float64); wrong shapes, non-finite values and k >= n raise ValueError.
"""

import numpy as np

from .arrays import as_float, check_finite, check_tol, norm_rows
from .polylines import polyline_tangents

__all__ = [
    "tangent_frame",
    "polyline_tangents",
    "mesh_tangent_frames",
    "triangulate_polygons",
    "normal_frame",
    "smaller_space",
    "edge_tangents",
    "outward_normals",
]

# Largest number of elements of an (chunk, n, n) temporary before work is split into chunks.
_CHUNK_ELEMENTS = 1 << 21


def _check_frame(frame, name="frame"):
    f = as_float(frame, name)
    if f.ndim != 3:
        raise ValueError(f"{name} must have shape (N, k, n), got shape {f.shape}")
    _, k, n = f.shape
    if k < 1:
        raise ValueError(f"{name} must have at least one row (k >= 1), got k={k}")
    if k >= n:
        raise ValueError(f"manifold dimension k={k} must be less than the ambient dimension n={n} (k >= n)")
    check_finite(f, name)
    return f


def _chunks(count, n):
    step = max(1, _CHUNK_ELEMENTS // max(1, n * n))
    for start in range(0, count, step):
        yield slice(start, min(count, start + step))


def _complete(rows):
    """Unit vectors orthogonal to ``rows`` (M, k, n) (zero rows are ignored): the coordinate axis
    least aligned with the rows' span, Gram-Schmidt'ed twice. Its residual has squared norm at
    least 1 - k/n, so the result is always well conditioned."""
    m, _, n = rows.shape
    weight = np.einsum("mkn,mkn->mn", rows, rows)
    axis = np.argmin(weight, axis=1)
    e = np.zeros((m, n), dtype=rows.dtype)
    e[np.arange(m), axis] = 1
    for _ in range(2):
        e = e - np.einsum("mkn,mk->mn", rows, np.einsum("mkn,mn->mk", rows, e))
    return e / np.linalg.norm(e, axis=1, keepdims=True)


def tangent_frame(derivatives, tol=None):
    """Orthonormal tangent frame from parametric derivatives (MODEL.md, "Notation and convention":
    T spanned by dp/du_1 .. dp/du_k; a pushed-forward frame from ``projection.project`` is
    re-orthonormalised the same way).

    ``derivatives`` (N, k, n), 1 <= k < n -> ``(frame (N, k, n), degenerate (N,) bool)``.
    Modified Gram-Schmidt, done twice for float32 accuracy, so row 0 is parallel to dp/du_1 and
    rows 0..j span the first j+1 derivatives. A derivative whose residual (after removing the
    earlier rows) has norm <= ``tol`` times the largest derivative at that point is rank
    deficient (zero derivative, parallel derivatives, a pole); the point is flagged and the slot is
    filled, after all valid rows are placed, with the coordinate axis least aligned with the other
    rows, orthogonalised against them. ``tol`` defaults to sqrt(machine epsilon) of the dtype.
    The same function orthonormalises any stack of spanning vectors, e.g. normals.
    k = 1 and k = 2 (curves, surfaces) take a blocked fast path with one-coordinate-at-a-time
    formulas (same result to rounding).
    """
    d, tol = _tangent_inputs(derivatives, tol)
    count, k, n = d.shape
    if k > 2:
        return _tangent_fill(*_tangent_gram_schmidt(d, tol))
    q = np.empty_like(d)
    ok = np.empty((count, k), dtype=bool)
    for start in range(0, count, _TANGENT_BLOCK):
        sl = slice(start, min(count, start + _TANGENT_BLOCK))
        _tangent_block(d[sl], tol, q[sl], ok[sl])
    return _tangent_fill(q, ok)


# Rows per block of the k <= 2 fast path of tangent_frame.
_TANGENT_BLOCK = 1 << 16


def _tangent_frame_general(derivatives, tol=None):
    """Reference implementation of :func:`tangent_frame` (the general Gram-Schmidt loops for every
    k, no fast path); same contract. Kept for tests and benchmarks."""
    d, tol = _tangent_inputs(derivatives, tol)
    return _tangent_fill(*_tangent_gram_schmidt(d, tol))


def _tangent_inputs(derivatives, tol):
    d = as_float(derivatives, "derivatives")
    if d.ndim != 3:
        raise ValueError(f"derivatives must have shape (N, k, n), got shape {d.shape}")
    _, k, n = d.shape
    if k < 1:
        raise ValueError(f"derivatives must have at least one row (k >= 1), got k={k}")
    if k >= n:
        raise ValueError(f"manifold dimension k={k} must be less than the ambient dimension n={n} (k >= n)")
    check_finite(d, "derivatives")
    return d, check_tol(tol, d.dtype)


def _tangent_block(d, tol, q, ok):
    """k = 1 or 2 rows of :func:`_tangent_gram_schmidt` for a block, one coordinate at a time
    (strided 1-D views instead of (N, n) rows with a short last axis), into ``q`` and ``ok``."""
    _, k, n = d.shape
    d0 = d[:, 0, :].T
    n0 = norm_rows(d0, n)
    if k == 1:
        threshold = tol * n0
    else:
        d1 = d[:, 1, :].T
        n1 = norm_rows(d1, n)
        threshold = np.maximum(n0, n1)
        threshold *= tol
    good = n0 > threshold
    ok[:, 0] = good
    all_good = bool(good.all())
    if not all_good:
        n0[~good] = 1
    q0 = q[:, 0, :].T
    for j in range(n):
        np.divide(d0[j], n0, out=q0[j])
    if not all_good:
        q0[:, ~good] = 0
    if k == 1:
        return
    q0 = np.ascontiguousarray(q0)
    r = np.array(d1)  # contiguous (n, B) copy
    for _ in range(2):
        dot = r[0] * q0[0]
        for j in range(1, n):
            dot += r[j] * q0[j]
        for j in range(n):
            r[j] -= dot * q0[j]
    length = norm_rows(r, n)
    good = length > threshold
    ok[:, 1] = good
    all_good = bool(good.all())
    if not all_good:
        length[~good] = 1
    q1 = q[:, 1, :].T
    for j in range(n):
        np.divide(r[j], length, out=q1[j])
    if not all_good:
        q1[:, ~good] = 0


def _tangent_gram_schmidt(d, tol):
    """Twice-modified Gram-Schmidt of every row -> (q with zero rows where rank deficient, ok)."""
    norms = np.linalg.norm(d, axis=2)
    threshold = tol * norms.max(axis=1)
    q = np.zeros_like(d)
    ok = np.zeros(norms.shape, dtype=bool)
    for j in range(d.shape[1]):
        r = d[:, j, :].copy()
        for _ in range(2):
            for i in range(j):
                r -= np.einsum("pn,pn->p", r, q[:, i])[:, None] * q[:, i]
        length = np.linalg.norm(r, axis=1)
        good = length > threshold
        ok[:, j] = good
        q[:, j] = np.where(good[:, None], r / np.where(good, length, 1)[:, None], 0)
    return q, ok


def _tangent_fill(q, ok):
    """Complete the rank-deficient rows of ``q`` (where ``ok`` is False) -> (q, degenerate)."""
    bad = ~ok
    degenerate = bad.any(axis=1)
    if degenerate.any():
        idx = np.nonzero(degenerate)[0]
        sub, bad_sub = q[idx], bad[idx]
        for j in range(q.shape[1]):
            need = bad_sub[:, j]
            if need.any():
                sub[need, j] = _complete(sub[need])
        q[idx] = sub
    return q, degenerate


def triangulate_polygons(loop_vertices, loop_counts):
    """The engine's one triangulation: polygons fanned from each one's first corner (winding kept),
    stored the way Blender stores them (MODEL.md, "Geometry of the paper's figures"; fur roots
    are sampled on triangles, "Fur attenuation"): ``loop_vertices`` (L,) vertex index per corner,
    ``loop_counts`` (F,) corners per polygon (each >= 3, summing to L) -> (sum(count - 2), 3) int.
    Vectorised with index arithmetic, no loop over polygons."""
    lv = np.asarray(loop_vertices)
    lc = np.asarray(loop_counts)
    if (
        lv.ndim != 1
        or lc.ndim != 1
        or (lv.size and lv.dtype.kind not in "iu")
        or (lc.size and lc.dtype.kind not in "iu")
    ):
        raise ValueError("loop_vertices and loop_counts must be 1-D integer arrays")
    lc = lc.astype(np.int64)
    if np.any(lc < 3):
        raise ValueError("every polygon needs at least 3 corners (loop_counts >= 3)")
    if int(lc.sum()) != lv.size:
        raise ValueError(f"loop_counts sum to {int(lc.sum())} but there are {lv.size} corners")
    per = lc - 2
    face = np.repeat(np.arange(lc.size), per)
    start = (np.cumsum(lc) - lc)[face]
    j = np.arange(face.size) - (np.cumsum(per) - per)[face]
    return np.stack([lv[start], lv[start + j + 1], lv[start + j + 2]], axis=1)


def mesh_tangent_frames(points, triangles, tol=None):
    """Per-vertex tangent planes of a triangle mesh in n-space (MODEL.md, "Notation and
    convention", k = 2), for any n >= 3.

    ``points`` (V, n), ``triangles`` (F, 3) int -> ``(frame (V, 2, n), degenerate (V,) bool)``.
    Each vertex averages the planes of its incident triangles as orthogonal projectors,
    ``M_v = sum_f area_f P_f`` (P_f the n x n projector onto triangle f's plane), and takes the top
    two eigenvectors (batched ``eigh``, in float64, chunked). This is exact for a flat mesh,
    independent of face winding (no orientation needed, so it works in any n), and for n = 3 it is
    the plane orthogonal to the principal area-weighted normal direction. Flagged: vertices with no
    non-degenerate incident triangle (frame set to the first two axes) and rings whose plane is
    ambiguous (eigenvalue gap lambda_2 - lambda_3 or lambda_2 <= ``tol`` lambda_1, e.g. a cube
    corner; the eigenvectors are still returned). ``tol`` defaults to sqrt(epsilon) of the dtype.
    Each row's sign is fixed so its largest-magnitude component is positive; only the span matters
    to shading.
    """
    p = as_float(points, "points")
    if p.ndim != 2 or p.shape[1] < 3:
        raise ValueError(f"points must have shape (V, n) with n >= 3, got shape {p.shape}")
    check_finite(p, "points")
    tri = np.asarray(triangles)
    if tri.ndim != 2 or tri.shape[1] != 3 or (tri.size and tri.dtype.kind not in "iu"):
        raise ValueError(f"triangles must be an (F, 3) integer array, got shape {tri.shape}")
    nv, n = p.shape
    if tri.size and (tri.min() < 0 or tri.max() >= nv):
        raise ValueError(f"triangle vertex indices must lie in [0, {nv}), got [{tri.min()}, {tri.max()}]")
    tol = check_tol(tol, p.dtype)

    p64 = p.astype(np.float64, copy=False)
    a = p64[tri[:, 1]] - p64[tri[:, 0]]
    b = p64[tri[:, 2]] - p64[tri[:, 0]]
    la = np.linalg.norm(a, axis=1)
    q1 = a / np.where(la > 0, la, 1)[:, None]
    bp = b - np.einsum("fn,fn->f", b, q1)[:, None] * q1
    bp -= np.einsum("fn,fn->f", bp, q1)[:, None] * q1
    lb = np.linalg.norm(bp, axis=1)
    q2 = bp / np.where(lb > 0, lb, 1)[:, None]
    edge = np.maximum(np.maximum(la, np.linalg.norm(b, axis=1)), np.linalg.norm(b - a, axis=1))
    area = 0.5 * la * lb
    area = np.where(la * lb > 100 * np.finfo(p.dtype).eps * edge * edge, area, 0.0)
    del a, b, bp

    corners = tri.ravel()
    upper = {}
    for r in range(n):
        for s in range(r, n):
            comp = area * (q1[:, r] * q1[:, s] + q2[:, r] * q2[:, s])
            upper[r, s] = np.bincount(corners, weights=np.repeat(comp, 3), minlength=nv)
    weight = np.bincount(corners, weights=np.repeat(area, 3), minlength=nv)
    del q1, q2

    frame = np.zeros((nv, 2, n), dtype=p.dtype)
    degenerate = np.zeros(nv, dtype=bool)
    for sl in _chunks(nv, n):
        m = np.empty((sl.stop - sl.start, n, n))
        for (r, s), vals in upper.items():
            m[:, r, s] = vals[sl]
            m[:, s, r] = vals[sl]
        lam, vec = np.linalg.eigh(m)
        rows = np.swapaxes(vec[:, :, [-1, -2]], 1, 2)
        big = np.argmax(np.abs(rows), axis=2)
        sign = np.sign(np.take_along_axis(rows, big[:, :, None], axis=2))
        rows = rows * np.where(sign == 0, 1, sign)
        empty = weight[sl] <= 0
        rows[empty] = 0
        rows[empty, 0, 0] = 1
        rows[empty, 1, 1] = 1
        l1, l2, l3 = lam[:, -1], lam[:, -2], lam[:, -3]
        degenerate[sl] = empty | (l2 <= tol * l1) | (l2 - l3 <= tol * l1)
        frame[sl] = rows
    return frame, degenerate


def normal_frame(frame):
    """Orthonormal basis of the normal space N, the orthogonal complement of T (MODEL.md,
    "Notation and convention": T + N = R^n, dimension c = n - k).

    ``frame`` (N, k, n) orthonormal tangent rows, 1 <= k < n -> (N, n - k, n) orthonormal rows
    orthogonal to every tangent row. n = 3, k = 2 uses the normalised cross product; otherwise the
    last n - k columns of a complete Householder QR of the frame (batched, chunked), which is
    orthonormal and orthogonal to the frame's span to machine precision in float32 and float64.
    """
    f = _check_frame(frame)
    count, k, n = f.shape
    if n == 3 and k == 2:
        c = np.cross(f[:, 0], f[:, 1])
        length = np.linalg.norm(c, axis=1, keepdims=True)
        if np.any(length == 0):
            c = np.where(length == 0, _complete(f), c)
            length = np.linalg.norm(c, axis=1, keepdims=True)
        return (c / length)[:, None, :]
    out = np.empty((count, n - k, n), dtype=f.dtype)
    for sl in _chunks(count, n):
        q = np.linalg.qr(np.swapaxes(f[sl], 1, 2), mode="complete")[0]
        out[sl] = np.swapaxes(q[:, :, k:], 1, 2)
    return out


def smaller_space(frame):
    """The smaller of T and N as orthonormal rows, for shading (MODEL.md, "Diffuse, equation (1)"
    numerics: compute |l_N| from the smaller of the two spaces). ``frame`` (N, k, n) ->
    ``(basis, is_normal)``: ``(normal_frame(frame), True)`` when c = n - k < k, else
    ``(frame, False)`` (ties keep the tangent frame)."""
    f = _check_frame(frame)
    _, k, n = f.shape
    if n - k < k:
        return normal_frame(f), True
    return f, False


def edge_tangents(points, edges):
    """Unit tangent lines (k = 1, MODEL.md "Notation and convention") at the vertices of a mesh of
    loose edges, a graph rather than strands: at each vertex the principal direction of its edges,
    the leading eigenvector of sum_e u_e u_e^T over the unit edge directions u_e at the vertex. The
    sign of u_e does not matter, so Blender's arbitrary edge order does not; along a chain it is
    the direction of p[i+1] - p[i-1] for even spacing, at an end its one edge. ``points`` (P, n),
    ``edges`` (E, 2) vertex indices. Returns ``(tangent (P, 1, n), degenerate (P,) bool)``:
    vertices on no edge (or only zero-length ones) are flagged and get the first axis."""
    p = as_float(points, "points")
    if p.ndim != 2:
        raise ValueError(f"points must have shape (P, n), got {p.shape}")
    check_finite(p, "points")
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    if len(e) and (e.min() < 0 or e.max() >= len(p)):
        raise ValueError("edges index vertices that do not exist")
    total, n = p.shape
    u = p[e[:, 1]] - p[e[:, 0]]
    length = np.sqrt(np.einsum("ij,ij->i", u, u))
    keep = length > 0
    u = u[keep] / length[keep, None]
    outer = np.einsum("ei,ej->eij", u, u)
    scatter = np.zeros((total, n, n), dtype=np.float64)
    np.add.at(scatter, e[keep, 0], outer)
    np.add.at(scatter, e[keep, 1], outer)
    degenerate = np.einsum("pii->p", scatter) <= 0
    scatter[degenerate, 0, 0] = 1.0
    _, vectors = np.linalg.eigh(scatter)
    tangent = vectors[:, :, -1].astype(p.dtype)
    return tangent[:, None, :], degenerate


FOLD = 1e-4
"""A projection folds a surface where its pushed-forward tangents are this close to dependent:
|t_0 x t_1| <= FOLD max(|t_0|, |t_1|)^2, one of them (nearly) zero or both (nearly) parallel
(MODEL.md, eq. 6b)."""

CLEAR = 0.5
"""The winding's normal m decides a point's side where |c/|c| . m| is at least this (eq. 6b)."""


def outward_normals(tangents, winding):
    """Unit outward normals (N, 3) of a surface drawn in 3-space from its tangents ``tangents``
    (N, 2, 3) (e.g. pushed forward from n-space) and the normals of its face winding ``winding``
    (N, 3) (Blender's vertex normals, unit or zero), by MODEL.md eq. 6b: c = t_0 x t_1 turned to
    the side of m where m says clearly which side that is, else to the side most of the surface
    takes; m itself where the tangents are dependent (a fold), zero where m is. Also returns the
    fold mask (N,)."""
    t = as_float(tangents, "tangents")
    m = as_float(winding, "winding")
    if t.ndim != 3 or t.shape[1:] != (2, 3) or m.shape != (len(t), 3):
        raise ValueError(f"tangents (N, 2, 3) and winding (N, 3) expected, got shapes {t.shape} and {m.shape}")
    c = np.cross(t[:, 0], t[:, 1])
    size = np.linalg.norm(c, axis=1)
    fold = size <= FOLD * np.maximum(np.linalg.norm(t[:, 0], axis=1), np.linalg.norm(t[:, 1], axis=1)) ** 2
    unit = c / np.where(fold, 1.0, size)[:, None]
    agree = np.einsum("ij,ij->i", unit, m)
    most = 1.0 if np.sum(np.where(fold, 0.0, agree)) >= 0 else -1.0
    side = np.where(np.abs(agree) >= CLEAR, np.where(agree < 0, -1.0, 1.0), most)
    return np.where(fold[:, None], m, unit * side[:, None]).astype(t.dtype, copy=False), fold
