"""Tests for codim_addon.fur: seeded root sampling, strand shaping and coat depth (eqs. 7-8)."""

import numpy as np
import pytest

from codim_addon import frames, fur, geometry

# Two triangles with areas 1 : 3 (a unit right triangle and one three times larger).
POINTS = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [3, 0, 0], [3, 2, 0], [6, 0, 0]], dtype=float)
TRIS = np.array([[0, 1, 2], [3, 5, 4]])


def test_triangle_areas_any_dimension():
    np.testing.assert_allclose(fur.triangle_areas(POINTS, TRIS), [0.5, 3.0 / 2 * 2 / 2 * 2])
    p4 = np.hstack([POINTS, np.ones((6, 1))])
    np.testing.assert_allclose(fur.triangle_areas(p4, TRIS), fur.triangle_areas(POINTS, TRIS))


def test_sample_counts_and_reproducibility():
    idx, bary = fur.sample_surface(POINTS, TRIS, 1000, seed=7)
    assert idx.shape == (1000,) and bary.shape == (1000, 3) and bary.dtype == np.float64
    assert np.all(bary >= 0) and np.allclose(bary.sum(axis=1), 1)
    idx2, bary2 = fur.sample_surface(POINTS, TRIS, 1000, seed=7)
    np.testing.assert_array_equal(idx, idx2)
    np.testing.assert_array_equal(bary, bary2)
    idx3, _ = fur.sample_surface(POINTS, TRIS, 1000, seed=8)
    assert not np.array_equal(idx, idx3)


def test_uniform_by_area_chi_square():
    # areas 0.5 and 3.0 -> probabilities 1/7, 6/7; make a 1:3 pair explicitly too
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0], [2 + np.sqrt(3), 0, 0], [2, np.sqrt(3), 0]])
    tris = np.array([[0, 1, 2], [3, 4, 5]])
    np.testing.assert_allclose(fur.triangle_areas(pts, tris), [0.5, 1.5])
    n = 40000
    idx, _ = fur.sample_surface(pts, tris, n, seed=1)
    observed = np.bincount(idx, minlength=2)
    expected = n * np.array([0.25, 0.75])
    chi2 = np.sum((observed - expected) ** 2 / expected)
    assert chi2 < 10.8  # p = 0.001 for one degree of freedom
    flat, _ = fur.sample_surface(pts, tris, n, seed=1, area_weighted=False)
    assert abs(np.bincount(flat)[0] / n - 0.5) < 0.02


def test_uniform_inside_triangle():
    idx, bary = fur.sample_surface(POINTS, TRIS[:1], 20000, seed=3)
    roots = fur.interpolate(POINTS, TRIS[:1], idx, bary)
    # uniform on the unit right triangle: mean = centroid, and a quarter of the points in the
    # corner triangle x + y < 1/2
    np.testing.assert_allclose(roots.mean(axis=0), [1 / 3, 1 / 3, 0], atol=0.01)
    assert abs(np.mean(roots[:, 0] + roots[:, 1] < 0.5) - 0.25) < 0.015


def test_weights_respected():
    w = np.array([0, 0, 0, 1, 1, 1], dtype=float)
    idx, _ = fur.sample_surface(POINTS, TRIS, 500, seed=0, weights=w)
    assert np.all(idx == 1)
    w = np.array([1, 1, 1, 0, 0, 0], dtype=float)
    idx, _ = fur.sample_surface(POINTS, TRIS, 500, seed=0, weights=w)
    assert np.all(idx == 0)
    # the zero-weight triangle in the middle of the list gets nothing either
    pts = np.vstack([POINTS, POINTS + 10])
    tris = np.vstack([TRIS, TRIS + 6])
    w = np.array([1] * 3 + [0] * 3 + [1] * 6, dtype=float)
    idx, _ = fur.sample_surface(pts, tris, 2000, seed=2, weights=w)
    assert 1 not in set(idx.tolist()) and {0, 2, 3} <= set(idx.tolist())


def test_sample_errors():
    with pytest.raises(ValueError, match="count"):
        fur.sample_surface(POINTS, TRIS, 0)
    with pytest.raises(ValueError, match="no triangles"):
        fur.sample_surface(POINTS, np.zeros((0, 3), int), 10)
    with pytest.raises(ValueError, match="zero total area"):
        fur.sample_surface(np.zeros((3, 3)), [[0, 1, 2]], 10)
    with pytest.raises(ValueError, match="zero weight"):
        fur.sample_surface(POINTS, TRIS, 10, weights=np.zeros(6))
    with pytest.raises(ValueError, match="non-negative"):
        fur.sample_surface(POINTS, TRIS, 10, weights=-np.ones(6))
    with pytest.raises(ValueError, match="one value per vertex"):
        fur.sample_surface(POINTS, TRIS, 10, weights=np.ones(5))
    with pytest.raises(ValueError, match="indices must lie"):
        fur.sample_surface(POINTS, [[0, 1, 6]], 10)
    with pytest.raises(ValueError, match="NaN"):
        fur.sample_surface(POINTS * np.nan, TRIS, 10)


def test_sample_generated_torus():
    t = geometry.torus3(nu=24, nv=12)
    tris = frames.triangulate_polygons(t.loops, t.loop_totals)
    idx, bary = fur.sample_surface(t.points, tris, 3000, seed=5)
    roots = fur.interpolate(t.points, tris, idx, bary)
    normals, _ = geometry.surface_normals(t)
    rn = fur.interpolate(normals, tris, idx, bary)
    assert roots.shape == rn.shape == (3000, 3)
    # roots lie on the polygonal approximation of the torus, and normals point outward
    ring = np.hypot(roots[:, 0], roots[:, 1]) - 1.5
    assert np.all(np.abs(np.hypot(ring, roots[:, 2]) - 0.75) < 0.05)  # chord sag: 24 x 12 grid
    centre = 1.5 * roots[:, :2] / np.hypot(roots[:, 0], roots[:, 1])[:, None]
    assert np.all(np.einsum("ij,ij->i", rn[:, :2], roots[:, :2] - centre) + rn[:, 2] * roots[:, 2] > 0)


def test_strand_directions():
    rng = np.random.default_rng(0)
    n = rng.standard_normal((200, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    t = np.cross(n, rng.standard_normal((200, 3)))
    np.testing.assert_allclose(fur.strand_directions(n * 3.0), n)
    d = fur.strand_directions(n, t + 0.7 * n, blend=1.0)
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", d, n)), 0, atol=1e-12)
    d = fur.strand_directions(n, t, blend=0.5)
    np.testing.assert_allclose(np.einsum("ij,ij->i", d, n), np.cos(np.pi / 4))
    # tangent parallel to the normal: stays the normal
    np.testing.assert_allclose(fur.strand_directions(n, n, blend=0.5), n)
    j = fur.strand_directions(n, jitter=0.3, seed=4)
    np.testing.assert_allclose(np.linalg.norm(j, axis=1), 1)
    cosines = np.einsum("ij,ij->i", j, n)
    assert np.all(cosines >= np.cos(0.3) - 1e-12) and np.any(cosines < np.cos(0.2))
    np.testing.assert_array_equal(j, fur.strand_directions(n, jitter=0.3, seed=4))
    assert not np.array_equal(j, fur.strand_directions(n, jitter=0.3, seed=5))
    with pytest.raises(ValueError, match="needs a tangent"):
        fur.strand_directions(n, blend=0.5)
    with pytest.raises(ValueError, match="blend"):
        fur.strand_directions(n, t, blend=1.5)
    with pytest.raises(ValueError, match="jitter"):
        fur.strand_directions(n, jitter=-1)
    with pytest.raises(ValueError, match="zero-length"):
        fur.strand_directions(np.zeros((2, 3)))


def test_strand_lengths():
    np.testing.assert_array_equal(fur.strand_lengths(5, 0.2), np.full(5, 0.2))
    ln = fur.strand_lengths(1000, 0.2, randomness=0.5, seed=1)
    assert ln.min() >= 0.1 and ln.max() <= 0.2 and ln.std() > 0.01
    np.testing.assert_array_equal(ln, fur.strand_lengths(1000, 0.2, randomness=0.5, seed=1))
    with pytest.raises(ValueError, match="length"):
        fur.strand_lengths(5, 0)
    with pytest.raises(ValueError, match="randomness"):
        fur.strand_lengths(5, 1, randomness=2)


def test_strand_points_and_coat_depth():
    roots = np.array([[0.0, 0, 0], [1, 1, 1]])
    normals = np.array([[0.0, 0, 2], [1, 0, 0]])
    dirs = fur.strand_directions(normals, np.array([[1.0, 0, 0], [0, 1, 0]]), blend=1 / 3)  # tilted 30 deg
    lengths = np.array([1.0, 2.0])
    pts = fur.strand_points(roots, dirs, lengths, 4)
    assert pts.shape == (10, 3)
    np.testing.assert_allclose(pts[0], roots[0])
    np.testing.assert_allclose(pts[4], roots[0] + dirs[0])
    np.testing.assert_allclose(pts[9], roots[1] + 2 * dirs[1])
    counts = np.full(2, 5)
    h = fur.coat_depth(pts, roots, normals, counts)
    tip_height = lengths * np.cos(np.pi / 6)
    np.testing.assert_allclose(h[[0, 5]], tip_height)  # root: h = H
    np.testing.assert_allclose(h[[4, 9]], 0, atol=1e-15)  # tip: h = 0
    np.testing.assert_allclose(h[:5], tip_height[0] * np.linspace(1, 0, 5))
    assert np.all(np.diff(h[:5]) < 0)


def test_coat_depth_clips_and_validates():
    # a curved strand whose middle rises above its tip gets h = 0 there, never negative
    pts = np.array([[0, 0, 0], [0, 0, 2], [0, 0, 1.0]])
    h = fur.coat_depth(pts, np.zeros((1, 3)), [[0, 0, 1.0]], np.array([3]))
    np.testing.assert_allclose(h, [1, 0, 0])
    with pytest.raises(ValueError, match="add up"):
        fur.coat_depth(pts, np.zeros((1, 3)), [[0, 0, 1.0]], np.array([2]))
    with pytest.raises(ValueError, match="at least one point"):
        fur.coat_depth(pts, np.zeros((2, 3)), np.ones((2, 3)), np.array([3, 0]))
    with pytest.raises(ValueError, match="zero-length"):
        fur.coat_depth(pts, np.zeros((1, 3)), np.zeros((1, 3)), np.array([3]))
    with pytest.raises(ValueError, match="segments"):
        fur.strand_points(np.zeros((1, 3)), np.ones((1, 3)), [1.0], 0)


def test_end_to_end_fur_on_satin_sphere():
    """100,000 strands of 8 points grown on the satin sphere (speed is benchmarks/bench_fur.py's):
    each strand starts at its root, and the coat depth h (eq. 8) runs down the strand from its
    tip's height above the root's tangent plane to 0 at the tip."""
    s = geometry.satin_sphere(nu=64, nv=32)
    tris = frames.triangulate_polygons(s.loops, s.loop_totals)
    normals, _ = geometry.surface_normals(s)
    idx, bary = fur.sample_surface(s.points, tris, 100_000, seed=0)
    roots = fur.interpolate(s.points, tris, idx, bary)
    rn = fur.interpolate(normals, tris, idx, bary)
    rn /= np.linalg.norm(rn, axis=1, keepdims=True)
    d = fur.strand_directions(rn, jitter=0.2, seed=1)
    ln = fur.strand_lengths(len(roots), 0.1, randomness=0.3, seed=2)
    pts = fur.strand_points(roots, d, ln, 7)
    h = fur.coat_depth(pts, roots, rn, np.full(len(roots), 8))
    assert pts.shape == (800_000, 3) and h.shape == (800_000,)
    assert np.all(h >= 0) and np.all(h <= 0.1 + 1e-12)
    strands, depth = pts.reshape(-1, 8, 3), h.reshape(-1, 8)
    np.testing.assert_array_equal(strands[:, 0], roots)
    tip_height = np.einsum("ij,ij->i", strands[:, -1] - roots, rn)
    np.testing.assert_allclose(depth[:, 0], tip_height, atol=1e-12)
    assert np.all(depth[:, -1] == 0.0) and np.all(np.diff(depth, axis=1) <= 1e-12)


# ---- moved from the Blender layer: seeds, normals, UV tangents, barycentric solve, strand growth


def test_seeds_are_fixed_and_independent():
    assert fur.seeds(7) == fur.seeds(7) and len(set(fur.seeds(7))) == 3
    assert fur.seeds(7) != fur.seeds(8)
    assert fur.seeds(-1) == fur.seeds(0xFFFFFFFF)  # the seed is taken modulo 2^32
    assert fur.seeds(1 << 16) != fur.seeds(0) and fur.seeds(1 << 32) == fur.seeds(0)


def test_face_normals_follow_the_winding_and_are_zero_when_degenerate():
    pts = np.vstack([POINTS, [[7, 0, 0], [8, 0, 0]]])
    n = fur.face_normals(pts, np.array([[0, 1, 2], [0, 2, 1], [5, 6, 7]]))
    np.testing.assert_array_equal(n, [[0, 0, 1], [0, 0, -1], [0, 0, 0]])


def test_root_normals_normalise_and_fall_back_to_the_face_normal_where_vertex_normals_cancel():
    normals = np.array([[0, 0, 2.0], [0, 0, 2.0], [0, 0, 2.0], [0, 1, 0], [0, -1, 0], [0, 0, 0]])
    idx = np.array([0, 1])
    interpolated = fur.interpolate(normals, TRIS, idx, np.array([[1 / 3, 1 / 3, 1 / 3], [0.5, 0.0, 0.5]]))
    got = fur.root_normals(interpolated, POINTS, TRIS, idx)
    np.testing.assert_allclose(got, [[0, 0, 1], [0, 0, 1]])  # the second: triangle (3, 5, 4)'s normal
    assert got is interpolated  # normalised in place


def test_uv_tangents_are_d_position_d_u():
    tris = np.array([[0, 1, 2]])
    pts = np.array([[0, 0, 0], [2.0, 0, 0], [0, 3.0, 0]])
    uv = np.array([[0, 0], [1.0, 0], [0, 1.0]])
    np.testing.assert_allclose(fur.uv_tangents(pts, tris, uv, tris), [[2, 0, 0]])
    swapped = uv[:, ::-1].copy()  # u now runs along y
    np.testing.assert_allclose(fur.uv_tangents(pts, tris, swapped, tris), [[0, 3, 0]])
    np.testing.assert_array_equal(fur.uv_tangents(pts, tris, np.zeros((3, 2)), tris), [[0, 0, 0]])


def test_barycentric_recovers_sampled_roots_and_clips_points_off_the_triangle():
    idx, bary = fur.sample_surface(POINTS, TRIS, 500, seed=3)
    near = fur.interpolate(POINTS, TRIS, idx, bary)
    np.testing.assert_allclose(fur.barycentric(POINTS, TRIS, idx, near), bary, atol=1e-12)
    off = fur.barycentric(POINTS, TRIS, np.array([0]), np.array([[2.0, -1.0, 0.0]]))
    np.testing.assert_allclose(off, [[0, 1, 0]])


def test_grow_strands_matches_the_engine_step_by_step():
    s = geometry.satin_sphere(nu=16, nv=8)
    tris = frames.triangulate_polygons(s.loops, s.loop_totals)
    normals, _ = geometry.surface_normals(s)
    idx, bary = fur.sample_surface(s.points, tris, 300, seed=1)
    lengths = fur.strand_lengths(300, 0.2, randomness=0.5, seed=2)
    points, point_normals, depth, root_uv = fur.grow_strands(s.points, tris, normals, idx, bary, lengths, 3)
    assert points.dtype == np.float32 and points.shape == (1200, 3) and root_uv is None
    nrm = fur.root_normals(fur.interpolate(normals, tris, idx, bary), s.points, tris, idx)
    roots = fur.interpolate(s.points, tris, idx, bary)
    expected = fur.strand_points(roots, fur.strand_directions(nrm), lengths, 3)
    np.testing.assert_allclose(points, expected, atol=1e-6)
    np.testing.assert_allclose(point_normals, np.repeat(nrm, 4, axis=0), atol=1e-7)
    np.testing.assert_allclose(depth, fur.coat_depth(expected, roots, nrm, np.full(300, 4)), atol=1e-6)


def test_grow_strands_follows_a_field_and_reports_root_uvs():
    pts = np.array([[0, 0, 0], [1.0, 0, 0], [0, 1.0, 0]])
    tris = np.array([[0, 1, 2]])
    normals = np.tile([0, 0, 1.0], (3, 1))
    idx, bary = fur.sample_surface(pts, tris, 50, seed=4)
    lengths = np.ones(50)
    flat, _, depth, root_uv = fur.grow_strands(
        pts,
        tris,
        normals,
        idx,
        bary,
        lengths,
        1,
        field=np.array([1.0, 0, 0]),
        field_domain="CONSTANT",
        blend=0.0,
        uv=pts[:, :2],
        uv_triangles=tris,
    )
    step = flat[1::2] - flat[0::2]
    np.testing.assert_allclose(step, np.tile([1, 0, 0], (50, 1)), atol=1e-6)  # blend 0: along the field
    np.testing.assert_allclose(depth, 0.0, atol=1e-6)  # lying flat: no coat above the surface
    np.testing.assert_allclose(root_uv, fur.interpolate(pts, tris, idx, bary)[:, :2], atol=1e-7)
    half, _, _, _ = fur.grow_strands(
        pts,
        tris,
        normals,
        idx,
        bary,
        lengths,
        1,
        field=np.tile([1.0, 0, 0], (1, 1)),
        field_domain="TRIANGLE",
        blend=0.5,
    )
    np.testing.assert_allclose(half[1::2] - half[0::2], np.tile([np.sqrt(0.5), 0, np.sqrt(0.5)], (50, 1)), atol=1e-6)
    with pytest.raises(ValueError, match="field_domain"):
        fur.grow_strands(pts, tris, normals, idx, bary, lengths, 1, field=np.ones(3), field_domain="EDGE")
