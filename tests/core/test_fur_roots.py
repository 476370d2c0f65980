"""The roots of existing hair on a surface, found by their UV (codim_addon.fur_roots)."""

import numpy as np

from codim_addon import fur, fur_roots

# ------------------------------------------------------------------------------------------------
# roots of hair attached to a surface, found by their UV (locate_uv, sampled_roots)


def _uv_grid(nu=7, nv=5, seed=3):
    """A jittered UV grid split into triangles: (T, 3, 2) corner UVs, no overlaps."""
    rng = np.random.default_rng(seed)
    u, v = np.meshgrid(np.linspace(0.0, 1.0, nu + 1), np.linspace(0.0, 1.0, nv + 1), indexing="ij")
    uv = np.stack([u, v], axis=-1)
    uv[1:-1, 1:-1] += rng.uniform(-0.3, 0.3, uv[1:-1, 1:-1].shape) / np.array([nu, nv])
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a, b, c, d = uv[i, j], uv[i + 1, j], uv[i + 1, j + 1], uv[i, j + 1]
    return np.concatenate([np.stack([a, b, c], axis=-2), np.stack([a, c, d], axis=-2)]).reshape(-1, 3, 2)


def _brute_force(tri_uv, q):
    """Per query, the triangle's weights by a loop over every triangle (the reference)."""
    out = []
    for p in q:
        best = (np.inf, -1, None)
        for t, (a, b, c) in enumerate(tri_uv):
            m = np.array([b - a, c - a]).T
            w1, w2 = np.linalg.solve(m, p - a)
            w = np.array([1 - w1 - w2, w1, w2])
            outside = max(-w.min(), w.max() - 1)
            if outside < best[0]:
                best = (outside, t, w)
        out.append(best)
    return out


def test_locate_uv_finds_the_triangle_a_loop_over_all_triangles_finds():
    tri_uv = _uv_grid()
    rng = np.random.default_rng(5)
    q = rng.uniform(0.0, 1.0, (300, 2))
    tri, bary, found = fur_roots.locate_uv(tri_uv, q)
    assert found.all()
    for (_outside, t, w), got_t, got_w in zip(_brute_force(tri_uv, q), tri, bary):
        assert got_t == t
        np.testing.assert_allclose(got_w, w, atol=1e-12)
    corners = np.einsum("sk,skd->sd", bary, tri_uv[tri])
    np.testing.assert_allclose(corners, q, atol=1e-12)  # the weights give the UV back


def test_locate_uv_finds_uvs_on_edges_and_corners_and_refuses_the_rest():
    tri_uv = _uv_grid()
    on_edges = np.concatenate([tri_uv[:, 0], 0.5 * (tri_uv[:, 0] + tri_uv[:, 1]), [[0.0, 0.5], [1.0, 1.0]]])
    _, bary, found = fur_roots.locate_uv(tri_uv, on_edges)
    assert found.all() and (bary > -1e-5).all()
    outside = np.array([[-0.01, 0.5], [1.2, 0.3], [0.5, 1.0 + 1e-3], [np.float64(3.0), np.float64(-2.0)]])
    assert not fur_roots.locate_uv(tri_uv, outside)[2].any()


def test_locate_uv_refuses_a_uv_inside_two_overlapping_triangles():
    tri_uv = np.array([[[0, 0], [1, 0], [0, 1]], [[0, 0], [1, 0], [0, 1]], [[2, 0], [3, 0], [2, 1]]], dtype=float)
    _, _, found = fur_roots.locate_uv(tri_uv, [[0.2, 0.2], [2.2, 0.2]])
    assert found.tolist() == [False, True]


def test_locate_uv_in_blocks_equals_one_pass(monkeypatch):
    tri_uv = _uv_grid(20, 20)
    q = np.random.default_rng(9).uniform(0.0, 1.0, (2000, 2))
    whole = fur_roots.locate_uv(tri_uv, q)
    monkeypatch.setattr(fur_roots, "_PAIRS", 7)
    for a, b in zip(whole, fur_roots.locate_uv(tri_uv, q)):
        np.testing.assert_array_equal(a, b)


def test_sampled_roots_interpolate_the_normals_and_measure_depth_from_the_tip():
    tri_uv = _uv_grid()
    rng = np.random.default_rng(2)
    tri_normals = rng.normal(size=(len(tri_uv), 3, 3))
    root_uv = np.array([[0.3, 0.4], [0.71, 0.2], [2.0, 2.0]])  # the last lies on no triangle
    counts = np.array([4, 3, 2])
    points = rng.normal(size=(9, 3))
    normals, depths, missing = fur_roots.sampled_roots(points, counts, tri_normals, tri_uv, root_uv)
    assert missing.tolist() == [False, False, True]
    tri, bary, _ = fur_roots.locate_uv(tri_uv, root_uv[:2])
    expected = np.einsum("sk,skn->sn", bary, tri_normals[tri])
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    np.testing.assert_allclose(normals[:7], np.repeat(expected, counts[:2], axis=0))
    assert (normals[7:] == 0).all() and (depths[7:] == 0).all()
    roots = points[[0, 4]]
    np.testing.assert_allclose(depths[:7], fur.coat_depth(points[:7], roots, expected, counts[:2]), atol=1e-12)
