"""Unit tangents of polylines (curves, fur strands) in n-space, k = 1 (MODEL.md, "Notation and
convention"): the chord-length central difference inside a strand, the one-sided chord at open
ends, the closing chord on loops, coincident points skipped and cusps flagged, vectorised over all
strands at once. :func:`polyline_tangents` (``frames.polyline_tangents`` to the rest of the engine)
works in blocks of whole strands with slices only; the general index-arithmetic path
(:func:`_polyline_general`) covers the strands the fast formulas do not, with the same results.
"""

import numpy as np

from .arrays import as_float, check_finite, check_tol, norm_rows

__all__ = ["polyline_tangents"]


def polyline_tangents(points, counts, cyclic=False, tol=None):
    """Unit tangents of polylines (curves, fur strands) in n-space (MODEL.md, "Notation and
    convention", k = 1), vectorised over all strands at once.

    ``points`` (P, n) are the strands concatenated, ``counts`` (S,) the points per strand (summing
    to P), ``cyclic`` a bool or (S,) bools (closed strands wrap around).
    Returns ``(tangent (P, 1, n) unit rows, degenerate (P,) bool)``.

    Inside a strand the tangent is the chord-length central difference
    ``h_b e_f + h_f e_b`` (e_f, e_b the unit forward/backward chords, h_f, h_b their lengths):
    parallel to p[i+1] - p[i-1] for even spacing, second-order accurate for uneven spacing. Open
    ends use the one-sided chord. Coincident consecutive points (chords of length <= ``tol`` times
    the largest coordinate magnitude, default 8 machine epsilons) are skipped: each side uses the
    nearest non-zero chord in the strand, so duplicates get the tangent of the de-duplicated line
    and are not flagged. Flagged: points with no non-zero chord in their strand (single points,
    fully collapsed strands; filled with the first coordinate axis) and cusps where the two chords
    cancel (filled with the forward chord).
    Computed in blocks of whole strands with slices only (strided ones when all strands have the
    same count; two-point strands just take their chord); strands with coincident points, single
    points and two-point loops are redone by the general index-arithmetic path, with the same result.
    """
    p, c, cyc, tol = _polyline_inputs(points, counts, cyclic, tol)
    total, n = p.shape
    if total == 0:
        return np.zeros((0, 1, n), dtype=p.dtype), np.ones(0, dtype=bool)
    hi, lo = p.max(), p.min()
    if not (np.isfinite(hi) and np.isfinite(lo)):  # max / min propagate NaN and inf
        check_finite(p, "points")
    thr = p.dtype.type(tol * float(max(hi, -lo)))
    if total < 2:
        return _polyline_general(p, c, cyc, thr)
    return _polyline_fast(p, c, cyc, thr)


def _polyline_inputs(points, counts, cyclic, tol):
    p = as_float(points, "points")
    if p.ndim != 2 or p.shape[1] < 2:
        raise ValueError(f"points must have shape (P, n) with n >= 2, got shape {p.shape}")
    c = np.asarray(counts)
    if c.ndim != 1 or (c.size and c.dtype.kind not in "iu"):
        raise ValueError(f"counts must be a 1-D integer array, got shape {c.shape} dtype {c.dtype}")
    c = c.astype(np.int64)
    if np.any(c < 0):
        raise ValueError("counts must be >= 0")
    total, n = p.shape
    if int(c.sum()) != total:
        raise ValueError(f"counts sum to {int(c.sum())} but there are {total} points")
    cyc = np.asarray(cyclic, dtype=bool)
    if cyc.ndim == 0:
        cyc = np.full(c.shape, bool(cyc))
    elif cyc.shape != c.shape:
        raise ValueError(f"cyclic must be a bool or have shape {c.shape}, got shape {cyc.shape}")
    if tol is None:
        tol = 8 * float(np.finfo(p.dtype).eps)
    tol = check_tol(tol, p.dtype)
    return p, c, cyc, tol


def _polyline_tangents_general(points, counts, cyclic=False, tol=None):
    """Reference implementation of :func:`polyline_tangents` (the general index-arithmetic path on
    every strand, no fast path); same contract and results. Kept for tests and benchmarks."""
    p, c, cyc, tol = _polyline_inputs(points, counts, cyclic, tol)
    check_finite(p, "points")
    total, n = p.shape
    if total == 0:
        return np.zeros((0, 1, n), dtype=p.dtype), np.ones(0, dtype=bool)
    return _polyline_general(p, c, cyc, p.dtype.type(tol * float(np.abs(p).max())))


# Points per block of the polyline fast path (blocks end on strand boundaries): bounds the
# temporaries and keeps them in cache.
_POLYLINE_BLOCK = 1 << 16


def _polyline_fast(p, c, cyc, thr, block=None):
    """Fast path of :func:`polyline_tangents` (``total >= 2``), in blocks of whole strands: chords
    of each block's concatenated points by slicing one coordinate at a time, central differences
    everywhere, then the strand ends patched (strided slices when all strands have the same
    count; two-point strands just take their normalised chord). Strands the fast formulas do not
    cover (single points, coincident consecutive points, two-point loops, loops with a zero
    closing chord) are recomputed by :func:`_polyline_general` with the same threshold. The
    arithmetic matches the general path operation for operation, so results are bit-identical for
    n < 8 (for n >= 8 np.linalg.norm sums pairwise: equal to rounding)."""
    total, n = p.shape
    block = _POLYLINE_BLOCK if block is None else max(2, int(block))
    tangent = np.empty((total, 1, n), dtype=p.dtype)
    degenerate = np.zeros(total, dtype=bool)
    m = int(c[0]) if bool(np.all(c == c[0])) else 0
    end = np.cumsum(c)
    first = end - c
    special = (c == 1) | (cyc & (c == 2))
    cuts = np.unique(np.searchsorted(first, np.arange(0, total, block)))
    cuts = np.append(cuts[cuts < c.size], c.size)
    for s0, s1 in zip(cuts[:-1].tolist(), cuts[1:].tolist()):
        lo, hi = int(first[s0]), int(end[s1 - 1])
        if hi - lo >= 2 and m != 1:
            _polyline_block(p[lo:hi], c[s0:s1], cyc[s0:s1], m, thr, special[s0:s1], tangent[lo:hi], degenerate[lo:hi])
    s = np.flatnonzero(special & (c > 0))
    if s.size:
        sc = c[s]
        offs = np.cumsum(sc) - sc
        idx = np.repeat(first[s] - offs, sc) + np.arange(int(sc.sum()))
        tangent[idx], degenerate[idx] = _polyline_general(p[idx], sc, cyc[s], thr)
    return tangent, degenerate


def _polyline_block(q, c, cyc, m, thr, special, tangent, degenerate):
    """One block of :func:`_polyline_fast`: ``q`` (B, n) the points of whole strands ``c`` (all
    ``m`` points when m > 0), writing ``tangent`` (B, 1, n) and ``degenerate`` (B,) and marking
    strands for the general path in ``special`` (views into the full arrays): the unit chords,
    the central differences, the open and the closed ends, then the cusps."""
    if m == 2:  # the paper's fur: one chord per strand, both points take it
        _chord_pairs(q, thr, special, tangent)
        return
    total, n = q.shape
    end = np.cumsum(c)
    first = end - c
    e, h = _unit_chords(q, c, m, end, thr, special)
    t = np.empty((n, total), dtype=q.dtype)
    hb, hf = h[:-1], h[1:]
    hs = hf + hb
    for j in range(n):
        row = t[j, 1:-1]
        np.multiply(hb, e[j, 1:], out=row)
        row += hf * e[j, :-1]
        row /= hs
    _open_ends(t, e, c, m, first, end)
    loops, lc, ec = _closed_ends(q, t, e, h, c, cyc, first, end, thr, special)
    length = norm_rows(t, n)
    cusp = length <= np.sqrt(np.finfo(q.dtype).eps)
    if cusp.any():  # filled with the forward chord: index i, or a loop's closing chord at its end
        idx = np.flatnonzero(cusp)
        length[idx] = 1
        t[:, idx] = e[:, np.minimum(idx, total - 2)]
        if loops.size:
            at_end = np.isin(lc, idx)
            t[:, lc[at_end]] = ec[:, at_end]
        degenerate[idx] = True
    for j in range(n):
        np.divide(t[j], length, out=tangent[:, 0, j])


def _chord_pairs(q, thr, special, tangent):
    """Two-point strands: both points take the strand's normalised chord (zero chords: the
    general path, ``special``)."""
    total, n = q.shape
    a = q.T  # (n, B) strided view; every operation below works on 1-D slices of it
    d = np.empty((n, total // 2), dtype=q.dtype)
    for j in range(n):
        np.subtract(a[j, 1::2], a[j, 0::2], out=d[j])
    h = norm_rows(d, n)
    bad = None
    if not h.min() > thr:
        bad = np.flatnonzero(h <= thr)
        special[bad] = True
        h[bad] = 1
    d /= h
    length = norm_rows(d, n)
    if bad is not None:
        length[bad] = 1  # general path; keep the arithmetic finite
    pairs = tangent.reshape(-1, 2, n)
    for j in range(n):
        np.divide(d[j], length, out=pairs[:, 0, j])
    pairs[:, 1] = pairs[:, 0]


def _unit_chords(q, c, m, end, thr, special):
    """The block's unit chords e (n, B - 1) and their lengths h (1 across strand boundaries);
    strands with a chord of length <= ``thr`` are marked ``special``."""
    total, n = q.shape
    a = q.T
    d = np.empty((n, total - 1), dtype=q.dtype)
    for j in range(n):
        np.subtract(a[j, 1:], a[j, :-1], out=d[j])
    h = norm_rows(d, n)
    # chords from one strand's last point to the next strand's first are not chords
    cross = slice(m - 1, total - 1, m) if m else end[c > 0][:-1] - 1
    h[cross] = np.inf
    if not h.min() > thr:
        bad = np.flatnonzero(h <= thr)
        special[np.searchsorted(end, bad, side="right")] = True
        h[bad] = 1  # those strands go the general way; keep the arithmetic below finite
    h[cross] = 1
    d /= h
    return d, h


def _open_ends(t, e, c, m, first, end):
    """Open strands' ends take the one-sided chord."""
    if m:
        t[:, 0::m] = e[:, 0::m]
        t[:, m - 1 :: m] = e[:, m - 2 :: m]
        return
    two = c >= 2
    f2, l2 = first[two], end[two] - 1
    t[:, f2] = e[:, f2]
    t[:, l2] = e[:, l2 - 1]
    t[:, first[c == 1]] = 1  # single points (general path); keep t finite


def _closed_ends(q, t, e, h, c, cyc, first, end, thr, special):
    """Closed strands' ends: the central difference with the closing chord (a zero closing chord:
    the general path, ``special``). Returns the loops, their last points and closing unit chords."""
    loops = np.flatnonzero(cyc & (c >= 3) & ~special)
    if not loops.size:
        return loops, None, None
    fc, lc = first[loops], end[loops] - 1
    dc = q[fc].T - q[lc].T
    hc = norm_rows(dc, q.shape[1])
    ok = hc > thr
    if not ok.all():
        special[loops[~ok]] = True
        loops, fc, lc, dc, hc = loops[ok], fc[ok], lc[ok], dc[:, ok], hc[ok]
    ec = dc / hc
    h0, h1 = h[fc], h[lc - 1]
    t[:, fc] = (hc * e[:, fc] + h0 * ec) / (h0 + hc)
    t[:, lc] = (h1 * ec + hc * e[:, lc - 1]) / (hc + h1)
    return loops, lc, ec


def _polyline_general(p, c, cyc, thr):
    """General path (index arithmetic over all points) for ``total > 0`` points; ``thr`` is the
    absolute chord-length threshold below which a chord counts as zero."""
    total, n = p.shape
    tangent = np.zeros((total, 1, n), dtype=p.dtype)

    idx = np.arange(total)
    strand = np.repeat(np.arange(c.size), c)
    first = (np.cumsum(c) - c)[strand]
    last = first + c[strand] - 1
    cyc_p = cyc[strand]
    interior = idx < last
    has_chord = interior | (cyc_p & (last > first))
    nxt = np.where(interior, idx + 1, first)
    chord = p[nxt] - p
    length = np.linalg.norm(chord, axis=1)
    valid = has_chord & (length > thr)

    # nearest valid chord at index >= i, and at index <= i (global; P / -1 when none)
    next_valid = np.minimum.accumulate(np.where(valid, idx, total)[::-1])[::-1]
    prev_valid = np.maximum.accumulate(np.where(valid, idx, -1))

    fwd = next_valid
    f_ok = fwd <= last
    wrap = ~f_ok & cyc_p & (next_valid[first] <= last)
    fwd = np.where(f_ok, fwd, np.where(wrap, next_valid[first], 0))
    f_ok |= wrap

    bwd = np.concatenate([[-1], prev_valid[:-1]])
    b_ok = bwd >= first
    wrap = ~b_ok & cyc_p & (prev_valid[last] >= first)
    bwd = np.where(b_ok, bwd, np.where(wrap, prev_valid[last], 0))
    b_ok |= wrap

    safe = np.where(valid, length, 1)
    unit = chord / safe[:, None]
    h_f = np.where(f_ok, length[fwd], 0)
    h_b = np.where(b_ok, length[bwd], 0)
    e_f = np.where(f_ok[:, None], unit[fwd], 0)
    e_b = np.where(b_ok[:, None], unit[bwd], 0)
    both = f_ok & b_ok
    h_sum = np.where(both, h_f + h_b, 1)
    t = np.where(both[:, None], (h_b[:, None] * e_f + h_f[:, None] * e_b) / h_sum[:, None], e_f + e_b)
    t_len = np.linalg.norm(t, axis=1)
    cusp = both & (t_len <= np.sqrt(np.finfo(p.dtype).eps))
    none = ~(f_ok | b_ok)
    t = np.where(cusp[:, None], e_f, t / np.where(t_len > 0, t_len, 1)[:, None])
    t[none] = 0
    t[none, 0] = 1
    tangent[:, 0, :] = t
    degenerate = cusp | none
    return tangent, degenerate
