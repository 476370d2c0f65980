"""Tests for codim_addon.frames: tangent/normal frames from derivatives, polylines and meshes."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from codim_addon import frames, polylines

SETTINGS = settings(max_examples=40, deadline=None)


def gram_error(f):
    k = f.shape[1]
    g = np.einsum("nik,njk->nij", f.astype(np.float64), f.astype(np.float64))
    return float(np.abs(g - np.eye(k)).max()) if f.size else 0.0


def projector(f):
    f = f.astype(np.float64)
    return np.einsum("nki,nkj->nij", f, f)


def span_projector(d):
    """Projector onto the row span of each d[i] (full rank), via float64 QR."""
    q = np.linalg.qr(np.swapaxes(d.astype(np.float64), 1, 2))[0]
    return np.einsum("nik,njk->nij", q, q)


def sphere_grid(nu, nv, radius=1.0, poles=False):
    """UV sphere: vertices (theta, phi) and quad faces; optional single pole vertices."""
    theta = np.linspace(0, np.pi, nv + 2)[1:-1]
    phi = np.linspace(0, 2 * np.pi, nu, endpoint=False)
    tt, pp = np.meshgrid(theta, phi, indexing="ij")
    pts = radius * np.stack([np.sin(tt) * np.cos(pp), np.sin(tt) * np.sin(pp), np.cos(tt)], axis=-1).reshape(-1, 3)
    idx = np.arange(nv * nu).reshape(nv, nu)
    a, b = idx[:-1], np.roll(idx, -1, axis=1)[:-1]
    c, d = np.roll(idx, -1, axis=1)[1:], idx[1:]
    quads = np.stack([a, d, c, b], axis=-1).reshape(-1, 4)
    tris = frames.triangulate_polygons(quads.ravel(), np.full(len(quads), 4))
    if poles:
        north, south = len(pts), len(pts) + 1
        pts = np.vstack([pts, [[0, 0, radius], [0, 0, -radius]]])
        top = np.stack([np.full(nu, north), idx[0], np.roll(idx[0], -1)], axis=1)
        bot = np.stack([np.full(nu, south), np.roll(idx[-1], -1), idx[-1]], axis=1)
        tris = np.vstack([tris, top, bot])
    return pts, tris


# ---------------------------------------------------------------- tangent_frame


@SETTINGS
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(2, 9),
    data=st.data(),
    dtype=st.sampled_from([np.float32, np.float64]),
)
def test_tangent_frame_orthonormal_and_same_span(seed, n, data, dtype):
    k = data.draw(st.integers(1, n - 1))
    rng = np.random.default_rng(seed)
    d = (rng.normal(size=(20, k, n)) * rng.uniform(0.01, 100, size=(20, 1, 1))).astype(dtype)
    f, deg = frames.tangent_frame(d)
    assert f.dtype == dtype and f.shape == d.shape and deg.shape == (20,)
    tol = 1e-5 if dtype == np.float32 else 1e-12
    assert gram_error(f) < tol
    ok = ~deg
    assert ok.sum() >= 15  # random Gaussian derivatives are almost surely independent
    assert np.abs(projector(f[ok]) - span_projector(d[ok])).max() < 100 * tol
    # row 0 is parallel to the first derivative
    d0 = d[:, 0].astype(np.float64)
    d0 /= np.linalg.norm(d0, axis=1, keepdims=True)
    assert np.allclose(np.einsum("ni,ni->n", f[:, 0], d0), 1, atol=10 * tol)


def test_tangent_frame_zero_and_parallel_derivatives_flagged_and_finite():
    d = np.array(
        [
            [[1.0, 0, 0, 0], [0, 2.0, 0, 0]],  # fine
            [[0.0, 0, 0, 0], [0, 0, 3.0, 0]],  # zero first derivative
            [[1.0, 1, 0, 0], [2.0, 2, 0, 0]],  # parallel
            [[0.0, 0, 0, 0], [0, 0, 0, 0]],  # all zero
            [[1.0, 0, 0, 0], [1.0, 1e-12, 0, 0]],  # parallel up to rounding
        ]
    )
    for dtype in (np.float32, np.float64):
        f, deg = frames.tangent_frame(d.astype(dtype))
        assert f.dtype == dtype
        assert deg.tolist() == [False, True, True, True, True]
        assert np.all(np.isfinite(f))
        assert gram_error(f) < 1e-6
        # the valid derivative direction is kept in the frame's span
        p = projector(f)
        assert np.allclose(p[1] @ [0, 0, 1, 0], [0, 0, 1, 0], atol=1e-6)
        assert np.allclose(p[2] @ [1, 1, 0, 0], [1, 1, 0, 0], atol=1e-6)


def test_tangent_frame_small_but_independent_is_not_degenerate():
    d = np.array([[[1.0, 0, 0], [1.0, 1e-4, 0]]])
    f, deg = frames.tangent_frame(d)
    assert not deg[0]
    assert np.allclose(np.abs(f[0]), np.eye(3)[:2], atol=1e-12)


def test_tangent_frame_sphere_poles():
    # p(theta, phi) = (sin t cos p, sin t sin p, cos t); d/dphi vanishes at the poles.
    theta = np.array([0.0, 0.5, np.pi / 2, np.pi])
    phi = np.array([0.3, 0.3, 1.0, 2.0])
    d_theta = np.stack([np.cos(theta) * np.cos(phi), np.cos(theta) * np.sin(phi), -np.sin(theta)], 1)
    d_phi = np.stack([-np.sin(theta) * np.sin(phi), np.sin(theta) * np.cos(phi), 0 * theta], 1)
    f, deg = frames.tangent_frame(np.stack([d_phi, d_theta], axis=1))
    assert deg.tolist() == [True, False, False, True]
    assert np.all(np.isfinite(f)) and gram_error(f) < 1e-12
    normal = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], 1)
    ok = ~deg
    assert np.abs(np.einsum("nki,ni->nk", f[ok], normal[ok])).max() < 1e-12
    # at the poles the surviving derivative d/dtheta stays in the (completed) frame
    p = projector(f[deg])
    assert np.allclose(np.einsum("nij,nj->ni", p, d_theta[deg]), d_theta[deg], atol=1e-12)


@settings(max_examples=80, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(2, 10),
    k=st.integers(1, 2),
    count=st.integers(0, 200),
    dtype=st.sampled_from([np.float32, np.float64]),
    block=st.sampled_from([1, 5, 64, 1 << 16]),
)
def test_tangent_frame_fast_path_equals_general_path(seed, n, k, count, dtype, block):
    # k <= 2 takes the blocked per-coordinate path: same frame to rounding, same flags and fills
    k = min(k, n - 1)
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(count, k, n)) * rng.uniform(0.01, 100, size=(count, 1, 1))
    if count:
        d[rng.random(count) < 0.05] = 0
        if k == 2:
            par = rng.random(count) < 0.1
            d[par, 1] = -2.5 * d[par, 0]
            d[rng.random(count) < 0.05, 0] = 0
    d = d.astype(dtype)
    saved, frames._TANGENT_BLOCK = frames._TANGENT_BLOCK, block
    try:
        f, deg = frames.tangent_frame(d)
    finally:
        frames._TANGENT_BLOCK = saved
    want_f, want_deg = frames._tangent_frame_general(d)
    assert f.dtype == dtype and f.shape == d.shape and np.array_equal(deg, want_deg)
    eps = float(np.finfo(dtype).eps)
    assert np.abs(f - want_f).max(initial=0) <= 8 * eps
    if k == 1 and n < 8:
        assert np.array_equal(f, want_f)


@pytest.mark.parametrize(
    "bad, match",
    [
        (np.zeros((3, 4)), "shape"),
        (np.zeros((3, 3, 3)), "k >= n"),
        (np.zeros((3, 4, 3)), "k >= n"),
        (np.full((2, 1, 3), np.nan), "non-finite"),
        (np.array([[["a", "b"]]]), "dtype"),
    ],
)
def test_tangent_frame_bad_input(bad, match):
    with pytest.raises(ValueError, match=match):
        frames.tangent_frame(bad)


def test_tangent_frame_empty_and_integer_input():
    f, deg = frames.tangent_frame(np.zeros((0, 2, 4), dtype=np.float32))
    assert f.shape == (0, 2, 4) and f.dtype == np.float32 and deg.shape == (0,)
    f, deg = frames.tangent_frame(np.array([[[2, 0, 0]]]))
    assert f.dtype == np.float64 and np.allclose(f, [[[1, 0, 0]]])


# ---------------------------------------------------------------- polyline_tangents


def circle(angles, n=3):
    pts = np.zeros((len(angles), n))
    pts[:, 0], pts[:, 1] = np.cos(angles), np.sin(angles)
    tan = np.zeros_like(pts)
    tan[:, 0], tan[:, 1] = -np.sin(angles), np.cos(angles)
    return pts, tan


def test_polyline_circle_exact_and_ellipse_second_order():
    # on a circle the chord-length central difference is exact, even for uneven spacing
    rng = np.random.default_rng(0)
    u = np.sort(rng.uniform(0, 2 * np.pi, 50))
    pts, tan = circle(u)
    t, deg = frames.polyline_tangents(pts, [50], cyclic=True)
    assert not deg.any() and np.abs(t[:, 0] - tan).max() < 1e-12
    uniform = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    pts, tan = circle(uniform)
    central = np.roll(pts, -1, 0) - np.roll(pts, 1, 0)
    central /= np.linalg.norm(central, axis=1, keepdims=True)
    t, _ = frames.polyline_tangents(pts, [40], cyclic=True)
    assert np.abs(t[:, 0] - central).max() < 1e-12 and np.abs(t[:, 0] - tan).max() < 1e-12

    # on an ellipse with uneven spacing the direction error is O(h^2): ratio ~4 per halving
    def err(m):
        h = 2 * np.pi / m
        uu = np.arange(m) * h + np.random.default_rng(1).uniform(-0.3, 0.3, m) * h
        p = np.stack([2 * np.cos(uu), np.sin(uu)], 1)
        ref = np.stack([-2 * np.sin(uu), np.cos(uu)], 1)
        ref /= np.linalg.norm(ref, axis=1, keepdims=True)
        tt, _ = frames.polyline_tangents(p, [m], cyclic=True)
        return np.abs(tt[:, 0] - ref).max()

    e1, e2, e3 = err(100), err(200), err(400)
    assert e1 < 5e-3
    assert e1 / e2 > 3.0 and e2 / e3 > 3.0  # second order (first order would give ~2)


def test_polyline_open_ends_one_sided_and_cyclic_wraps():
    u = np.linspace(0, np.pi, 7)
    pts, tan = circle(u, n=4)
    t_open, deg = frames.polyline_tangents(pts, [7])
    assert not deg.any()
    chord0 = (pts[1] - pts[0]) / np.linalg.norm(pts[1] - pts[0])
    chord_end = (pts[-1] - pts[-2]) / np.linalg.norm(pts[-1] - pts[-2])
    assert np.allclose(t_open[0, 0], chord0) and np.allclose(t_open[-1, 0], chord_end)
    # closed square: corners get the bisector of the two edges
    sq = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]])
    t_cyc, deg = frames.polyline_tangents(sq, [4], cyclic=True)
    assert not deg.any()
    assert np.allclose(t_cyc[0, 0], np.array([1, -1]) / np.sqrt(2))
    t_open, _ = frames.polyline_tangents(sq, [4], cyclic=False)
    assert np.allclose(t_open[0, 0], [1, 0]) and np.allclose(t_open[3, 0], [-1, 0])


def test_polyline_duplicates_use_nearest_nonzero_chord():
    u = np.linspace(0, 2, 6)
    pts, _ = circle(u)
    ref, _ = frames.polyline_tangents(pts, [6])
    rep = np.array([0, 0, 1, 2, 2, 2, 3, 4, 5, 5])
    t, deg = frames.polyline_tangents(pts[rep], [len(rep)])
    assert not deg.any() and np.all(np.isfinite(t))
    assert np.allclose(t, ref[rep], atol=1e-12)
    # cyclic with duplicates at the seam
    rep = np.array([0, 1, 2, 3, 4, 5, 5])
    ref_c, _ = frames.polyline_tangents(pts, [6], cyclic=True)
    t, deg = frames.polyline_tangents(pts[rep], [7], cyclic=True)
    assert not deg.any() and np.allclose(t, ref_c[rep], atol=1e-12)


def test_polyline_degenerate_strands_flagged_and_filled():
    pts = np.array(
        [
            [1.0, 2, 3],  # single point
            [4.0, 4, 4],
            [4.0, 4, 4],
            [4.0, 4, 4],  # collapsed strand
            [0.0, 0, 0],
            [1.0, 0, 0],
            [0.0, 0, 0],  # cusp in the middle
        ]
    )
    for dtype in (np.float32, np.float64):
        t, deg = frames.polyline_tangents(pts.astype(dtype), [1, 3, 3])
        assert t.dtype == dtype and t.shape == (7, 1, 3)
        assert deg.tolist() == [True, True, True, True, False, True, False]
        assert np.all(np.isfinite(t))
        assert np.allclose(np.linalg.norm(t[:, 0], axis=1), 1, atol=1e-6)


@SETTINGS
@given(
    seed=st.integers(0, 2**32 - 1),
    counts=st.lists(st.integers(0, 7), min_size=1, max_size=6),
    n=st.integers(2, 5),
)
def test_polyline_vectorised_matches_strand_by_strand(seed, counts, n):
    rng = np.random.default_rng(seed)
    total = sum(counts)
    pts = rng.normal(size=(total, n))
    # sprinkle duplicates
    dup = rng.random(total) < 0.2
    src = np.maximum(np.arange(total) - 1, 0)
    pts[dup] = pts[src[dup]]
    cyc = rng.random(len(counts)) < 0.5
    t, deg = frames.polyline_tangents(pts, counts, cyclic=cyc)
    assert t.shape == (total, 1, n) and np.all(np.isfinite(t))
    assert np.allclose(np.linalg.norm(t[:, 0], axis=1), 1)
    start = 0
    for c, cy in zip(counts, cyc):
        ts, ds = frames.polyline_tangents(pts[start : start + c], [c], cyclic=bool(cy))
        assert np.array_equal(ts, t[start : start + c]) and np.array_equal(ds, deg[start : start + c])
        start += c


def _random_strands(rng, counts, n, dtype, dup_rate, cusps=0):
    total = int(np.sum(counts))
    pts = rng.normal(size=(total, n)) * rng.uniform(0.01, 100)
    dup = rng.random(total) < dup_rate
    src = np.maximum(np.arange(total) - 1, 0)
    pts[dup] = pts[src[dup]]
    for i in rng.integers(0, max(total - 2, 1), cusps if total > 2 else 0):
        pts[i + 2] = pts[i]  # the strand doubles back: a cusp at i + 1
    return pts.astype(dtype)


@settings(max_examples=150, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    equal=st.booleans(),
    m=st.integers(0, 9),
    strands=st.integers(1, 40),
    n=st.integers(2, 7),
    dtype=st.sampled_from([np.float32, np.float64]),
    dup_rate=st.sampled_from([0.0, 0.05, 0.3]),
    cusps=st.integers(0, 3),
    cyclic=st.sampled_from(["open", "closed", "mixed"]),
    block=st.sampled_from([2, 3, 7, 16, 1 << 16]),
)
def test_polyline_fast_path_equals_general_path(seed, equal, m, strands, n, dtype, dup_rate, cusps, cyclic, block):
    # every fast path (equal counts incl. two-point strands, blocks, loops, duplicates sent back to
    # the general path) is bit-identical to the general index-arithmetic path for n < 8
    rng = np.random.default_rng(seed)
    counts = np.full(strands, m) if equal else rng.integers(0, 10, strands)
    pts = _random_strands(rng, counts, n, dtype, dup_rate, cusps)
    cyc = {"open": False, "closed": True, "mixed": rng.random(strands) < 0.5}[cyclic]
    want_t, want_d = polylines._polyline_tangents_general(pts, counts, cyclic=cyc)
    t, deg = frames.polyline_tangents(pts, counts, cyclic=cyc)
    assert t.dtype == dtype and np.array_equal(t, want_t) and np.array_equal(deg, want_d)
    if len(pts) >= 2:
        tol = 8 * float(np.finfo(dtype).eps)
        thr = pts.dtype.type(tol * float(np.abs(pts).max()))
        cyc_arr = np.broadcast_to(np.asarray(cyc, dtype=bool), counts.shape)
        t2, d2 = polylines._polyline_fast(pts, counts.astype(np.int64), cyc_arr, thr, block=block)
        assert np.array_equal(t2, want_t) and np.array_equal(d2, want_d)


@pytest.mark.parametrize("n", [8, 11])
def test_polyline_fast_path_high_dimension_equal_to_rounding(n):
    rng = np.random.default_rng(n)
    counts = rng.integers(0, 9, 200)
    for dtype, tol in ((np.float32, 2e-6), (np.float64, 1e-14)):
        pts = _random_strands(rng, counts, n, dtype, 0.1, cusps=2)
        cyc = rng.random(200) < 0.5
        t, deg = frames.polyline_tangents(pts, counts, cyclic=cyc)
        want_t, want_d = polylines._polyline_tangents_general(pts, counts, cyclic=cyc)
        assert np.abs(t - want_t).max() < tol and np.array_equal(deg, want_d)


def test_polyline_two_point_strands_take_the_chord():
    # the paper's fur (one segment per strand): both points get the normalised chord
    rng = np.random.default_rng(5)
    for dtype in (np.float32, np.float64):
        pts = rng.normal(size=(2000, 3)).astype(dtype)
        pts[7] = pts[6]  # one collapsed strand
        t, deg = frames.polyline_tangents(pts, np.full(1000, 2))
        ok = np.ones(1000, dtype=bool)
        ok[3] = False
        chord = (pts[1::2] - pts[0::2]).astype(np.float64)[ok]
        chord /= np.linalg.norm(chord, axis=1, keepdims=True)
        tol = 1e-6 if dtype == np.float32 else 1e-14
        assert np.abs(t[0::2, 0][ok] - chord).max() < tol
        assert np.array_equal(t[0::2], t[1::2])
        assert deg.tolist() == [i in (6, 7) for i in range(2000)]
        assert np.array_equal(t[6, 0], np.eye(3, dtype=dtype)[0])
        # closed two-point strands double back: flagged cusps filled with the forward chord
        t, deg = frames.polyline_tangents(pts[:4], [2, 2], cyclic=[True, False])
        assert deg.tolist() == [True, True, False, False]
        assert np.allclose(t[1, 0], -t[0, 0]) and np.allclose(t[2, 0], t[3, 0])


def test_polyline_many_blocks_match_general_path():
    # more points than one block of the fast path, equal and unequal counts, a few duplicates
    rng = np.random.default_rng(6)
    for counts in (np.full(30000, 8), rng.integers(1, 12, 20000)):
        pts = _random_strands(rng, counts, 3, np.float32, 0.001, cusps=3)
        cyc = rng.random(counts.size) < 0.1
        t, deg = frames.polyline_tangents(pts, counts, cyclic=cyc)
        want_t, want_d = polylines._polyline_tangents_general(pts, counts, cyclic=cyc)
        assert np.array_equal(t, want_t) and np.array_equal(deg, want_d)


def test_polyline_nan_rejected():
    pts = np.zeros((4, 3), dtype=np.float32)
    pts[2, 1] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        frames.polyline_tangents(pts, [2, 2])


@pytest.mark.parametrize(
    "pts, counts, cyclic, match",
    [
        (np.zeros((4, 3)), [2, 1], False, "sum"),
        (np.zeros((4, 3)), [5, -1], False, ">= 0"),
        (np.zeros((4,)), [4], False, "shape"),
        (np.full((2, 3), np.inf), [2], False, "non-finite"),
        (np.zeros((4, 3)), [2.0, 2.0], False, "integer"),
        (np.zeros((4, 3)), [2, 2], [True], "cyclic"),
    ],
)
def test_polyline_bad_input(pts, counts, cyclic, match):
    with pytest.raises(ValueError, match=match):
        frames.polyline_tangents(pts, np.asarray(counts), cyclic=cyclic)


# ---------------------------------------------------------------- meshes


def test_triangulate_quads_and_polygons():
    quads = np.array([[0, 1, 2, 3], [4, 5, 6, 7]])
    got = frames.triangulate_polygons(quads.ravel(), np.full(len(quads), 4))
    assert got.tolist() == [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]]
    tri = np.array([[0, 1, 2]])
    assert frames.triangulate_polygons(tri.ravel(), [3]).tolist() == [[0, 1, 2]]
    got = frames.triangulate_polygons([0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11], [3, 4, 5])
    assert got.tolist() == [[0, 1, 2], [3, 4, 5], [3, 5, 6], [7, 8, 9], [7, 9, 10], [7, 10, 11]]
    with pytest.raises(ValueError):
        frames.triangulate_polygons(np.zeros(4, dtype=float), [4])
    with pytest.raises(ValueError):
        frames.triangulate_polygons([0, 1, 2, 3], [2, 2])


def plane_mesh(n, rng, jitter=0.3):
    g = 8
    uu, vv = np.meshgrid(np.arange(g, dtype=float), np.arange(g, dtype=float), indexing="ij")
    uv = np.stack([uu, vv], -1).reshape(-1, 2) + rng.uniform(-jitter, jitter, (g * g, 2))
    basis = np.linalg.qr(rng.normal(size=(n, 2)))[0].T  # (2, n) orthonormal
    pts = rng.normal(size=n) + uv @ basis
    idx = np.arange(g * g).reshape(g, g)
    quads = np.stack([idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]], -1).reshape(-1, 4)
    return pts, frames.triangulate_polygons(quads.ravel(), np.full(len(quads), 4)), basis


@pytest.mark.parametrize("n", [3, 4, 6])
def test_mesh_frames_flat_plane_exact(n):
    rng = np.random.default_rng(n)
    pts, tris, basis = plane_mesh(n, rng)
    # flip the winding of some faces: the result must not care
    flip = rng.random(len(tris)) < 0.5
    tris[flip] = tris[flip][:, ::-1]
    f, deg = frames.mesh_tangent_frames(pts, tris)
    assert f.shape == (len(pts), 2, n) and not deg.any()
    assert gram_error(f) < 1e-12
    want = basis.T @ basis
    assert np.abs(projector(f) - want).max() < 1e-10


def test_mesh_frames_sphere_close_to_analytic_in_3_and_4_space():
    pts, tris = sphere_grid(48, 24, poles=True)
    f, deg = frames.mesh_tangent_frames(pts, tris)
    normal = pts / np.linalg.norm(pts, axis=1, keepdims=True)
    err = np.abs(np.einsum("vki,vi->vk", f, normal)).max()
    assert err < 0.03 and not deg.any()  # the fan at each pole is still a fine tangent plane
    med = np.median(np.abs(np.einsum("vki,vi->vk", f, normal)).max(axis=1))
    assert med < 0.005
    # the same sphere inside 4-space, rotated out of the xyz subspace
    rng = np.random.default_rng(3)
    rot = np.linalg.qr(rng.normal(size=(4, 4)))[0]
    pts4 = np.hstack([pts, np.zeros((len(pts), 1))]) @ rot.T
    n4 = np.hstack([normal, np.zeros((len(pts), 1))]) @ rot.T
    f4, deg4 = frames.mesh_tangent_frames(pts4.astype(np.float32), tris)
    assert f4.dtype == np.float32 and not deg4.any()
    assert gram_error(f4) < 1e-6
    assert np.abs(np.einsum("vki,vi->vk", f4, n4)).max() < 0.03
    # the frame lies inside the sphere's 3-space
    assert np.abs(f4 @ rot[:, 3]).max() < 1e-5


def test_mesh_frames_flags_isolated_vertices_and_corners():
    cube = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    # three faces meeting at vertex 0 (a cube corner) + an unused vertex
    pts = np.vstack([cube, [[5.0, 5, 5]]])
    tris = np.array([[0, 1, 3], [0, 3, 2], [0, 2, 6], [0, 6, 4], [0, 4, 5], [0, 5, 1]])
    f, deg = frames.mesh_tangent_frames(pts, tris)
    # 0: corner, 1: 90-degree edge (ambiguous too), 3: both faces in the plane x = 0
    assert deg[0] and deg[1] and deg[8] and not deg[3]
    assert np.all(np.isfinite(f)) and gram_error(f) < 1e-12
    assert np.allclose(f[8], np.eye(3)[:2])


def test_mesh_frames_degenerate_triangles_ignored():
    pts = np.array([[0.0, 0, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0], [2, 0, 0, 0]])
    tris = np.array([[0, 1, 2], [0, 1, 3], [3, 3, 3]])  # second and third are degenerate
    f, deg = frames.mesh_tangent_frames(pts, tris)
    assert deg.tolist() == [False, False, False, True]
    assert np.abs(projector(f[:3]) - np.diag([1.0, 1, 0, 0])).max() < 1e-12


@pytest.mark.parametrize(
    "pts, tris, match",
    [
        (np.zeros((3, 2)), np.array([[0, 1, 2]]), "n >= 3"),
        (np.zeros((3, 3)), np.array([[0, 1, 3]]), r"\[0, 3\)"),
        (np.zeros((3, 3)), np.array([[0.0, 1, 2]]), "integer"),
        (np.zeros((3, 3)), np.array([[0, 1, 2, 0]]), r"\(F, 3\)"),
        (np.array([[0, 0, np.nan]] * 3), np.array([[0, 1, 2]]), "non-finite"),
    ],
)
def test_mesh_frames_bad_input(pts, tris, match):
    with pytest.raises(ValueError, match=match):
        frames.mesh_tangent_frames(pts, tris)


# ---------------------------------------------------------------- normal_frame, smaller_space


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 16), data=st.data())
def test_normal_frame_orthonormal_complement(seed, n, data):
    k = data.draw(st.integers(1, n - 1))
    rng = np.random.default_rng(seed)
    t, _ = frames.tangent_frame(rng.normal(size=(30, k, n)).astype(np.float32))
    nf = frames.normal_frame(t)
    assert nf.shape == (30, n - k, n) and nf.dtype == np.float32
    assert gram_error(nf) < 1e-6
    assert np.abs(np.einsum("pki,pci->pkc", t, nf)).max() < 1e-6
    # together they resolve the identity
    assert np.abs(projector(t) + projector(nf) - np.eye(n)).max() < 1e-5


def test_normal_frame_surface_in_3_space_is_cross_product():
    rng = np.random.default_rng(0)
    t, _ = frames.tangent_frame(rng.normal(size=(10, 2, 3)))
    nf = frames.normal_frame(t)
    assert np.allclose(nf[:, 0], np.cross(t[:, 0], t[:, 1]))


def test_normal_frame_chunked_large_input_matches():
    rng = np.random.default_rng(1)
    t, _ = frames.tangent_frame(rng.normal(size=(20000, 3, 16)))
    nf = frames.normal_frame(t)  # > one chunk of (N, 16, 16)
    assert np.abs(np.einsum("pki,pci->pkc", t, nf)).max() < 1e-12


def test_smaller_space_and_bad_frames():
    rng = np.random.default_rng(2)
    curve4, _ = frames.tangent_frame(rng.normal(size=(5, 1, 4)))
    b, is_normal = frames.smaller_space(curve4)
    assert not is_normal and b.shape == (5, 1, 4)
    vol4, _ = frames.tangent_frame(rng.normal(size=(5, 3, 4)))
    b, is_normal = frames.smaller_space(vol4)
    assert is_normal and b.shape == (5, 1, 4)
    surf4, _ = frames.tangent_frame(rng.normal(size=(5, 2, 4)))
    assert frames.smaller_space(surf4)[1] is False  # tie keeps the tangent frame
    with pytest.raises(ValueError, match="k >= n"):
        frames.normal_frame(np.zeros((2, 3, 3)))
    with pytest.raises(ValueError, match="shape"):
        frames.smaller_space(np.zeros((2, 3)))


# ------------------------------------------------------------------------------------------------
# outward normals of a surface drawn in 3-space (MODEL.md eq. 6b)


def _clifford_torus_seen_orthographically(count_u=12, count_v=10):
    """Tangents (V, 2, 3) and winding vertex normals (V, 3) of the Clifford torus
    (cos u, sin u, cos v, sin v) with its last axis dropped: folded along v = 0 and v = pi."""
    u, v = np.meshgrid(
        np.linspace(0, 2 * np.pi, count_u, endpoint=False),
        np.linspace(0, 2 * np.pi, count_v, endpoint=False),
        indexing="ij",
    )
    u, v = u.ravel(), v.ravel()
    zero = np.zeros_like(u)
    points = np.stack([np.cos(u), np.sin(u), np.cos(v)], axis=1)
    tangents = np.stack([np.stack([-np.sin(u), np.cos(u), zero], 1), np.stack([zero, zero, -np.sin(v)], 1)], 1)
    index = np.arange(count_u * count_v).reshape(count_u, count_v)
    quads = np.stack([index, np.roll(index, -1, 0), np.roll(np.roll(index, -1, 0), -1, 1), np.roll(index, -1, 1)], -1)
    winding = np.zeros_like(points)
    for a, b, c in ((0, 1, 2), (0, 2, 3)):  # each quad's two triangles, area-weighted face normals
        i, j, k = (quads[..., x].ravel() for x in (a, b, c))
        face = np.cross(points[j] - points[i], points[k] - points[i])
        for corner in (i, j, k):
            np.add.at(winding, corner, face)
    length = np.linalg.norm(winding, axis=1, keepdims=True)
    return tangents, np.divide(winding, length, out=np.zeros_like(winding), where=length > 1e-9)


def test_outward_normals_of_a_folded_torus():
    """At the folds (the rows v = 0 and v = pi, where faces of both sheets meet) the drawn normal;
    elsewhere unit, normal to both tangents, on the side of the winding."""
    tangents, winding = _clifford_torus_seen_orthographically()
    normal, fold = frames.outward_normals(tangents, winding)
    assert fold.sum() == 2 * 12
    np.testing.assert_array_equal(normal[fold], winding[fold])
    c = np.cross(tangents[:, 0], tangents[:, 1])[~fold]
    unit = c / np.linalg.norm(c, axis=1, keepdims=True)
    side = np.einsum("ij,ij->i", normal[~fold], unit)
    np.testing.assert_allclose(np.abs(side), 1.0, atol=1e-12)
    np.testing.assert_array_equal(np.sign(side), np.sign(np.einsum("ij,ij->i", unit, winding[~fold])))


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    flip=st.booleans(),
    count=st.integers(3, 40),
    noise=st.floats(0.0, 0.4),
    unclear=st.floats(0.0, 0.3),
)
def test_outward_normals_follow_the_winding_where_it_is_clear(seed, flip, count, noise, unclear):
    """Winding normals within 60 degrees of -c or of +c (one side for all) give that side; where
    the winding is unclear (nearly in the tangent plane, or zero, as where faces of both sheets of
    a fold meet) the side most of the surface takes; zero tangents give the winding."""
    rng = np.random.default_rng(seed)
    tangents = rng.normal(size=(count, 2, 3))
    c = np.cross(tangents[:, 0], tangents[:, 1])
    unit = c / np.linalg.norm(c, axis=1, keepdims=True)
    sign = -1.0 if flip else 1.0
    winding = sign * unit + noise * rng.normal(size=(count, 3)) / np.sqrt(3)
    winding /= np.linalg.norm(winding, axis=1, keepdims=True)
    lost = rng.random(count) < unclear
    lost[0], lost[-1] = True, False  # one unclear point at least, and one clear
    across = np.cross(unit, rng.normal(size=(count, 3)))  # in the tangent plane, any side
    winding[lost] = np.where(rng.random((count, 1)) < 0.5, 0.0, across)[lost] * rng.random()
    normal, fold = frames.outward_normals(tangents, winding)
    assert not fold.any()
    np.testing.assert_allclose(normal, sign * unit, atol=1e-12)
    tangents[0, 1] = 0.0
    normal, fold = frames.outward_normals(tangents, winding)
    assert fold[0] and np.array_equal(normal[0], winding[0]) and np.isfinite(normal).all()


def test_outward_normals_bad_input():
    with pytest.raises(ValueError, match="tangents"):
        frames.outward_normals(np.zeros((4, 3, 3)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="winding"):
        frames.outward_normals(np.zeros((4, 2, 3)), np.zeros((3, 3)))
