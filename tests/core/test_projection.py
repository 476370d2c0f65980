"""Tests for codim_addon.projection: plane rotations and projection from n-space to 3-space."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from codim_addon import frames, projection

SETTINGS = settings(max_examples=40, deadline=None)


def clifford_curve(u, r1=1.0, r2=1.0, a=3.0):
    """Curve w = a u on the Clifford torus, with its tangent."""
    w = a * u
    p = np.stack([r1 * np.cos(u), r1 * np.sin(u), r2 * np.cos(w), r2 * np.sin(w)], -1)
    t = np.stack([-r1 * np.sin(u), r1 * np.cos(u), -a * r2 * np.sin(w), a * r2 * np.cos(w)], -1)
    return p, t


# ---------------------------------------------------------------- planes


def test_plane_order_and_names():
    assert projection.planes(4) == [(0, 3), (1, 3), (2, 3), (0, 1), (0, 2), (1, 2)]
    assert projection.plane_names(4) == ["xw", "yw", "zw", "xy", "xz", "yz"]
    assert projection.plane_names(3) == ["xy", "xz", "yz"]
    assert projection.plane_names(2) == ["xy"]
    assert projection.plane_names(5)[:4] == ["xv", "yv", "zv", "wv"]
    assert projection.plane_names(8)[0] == "xs"
    names9 = projection.plane_names(9)
    assert names9[0] == "a0a8" and names9[-1] == "a1a2"
    for n in range(2, 13):
        ps = projection.planes(n)
        assert len(ps) == n * (n - 1) // 2 == len(set(ps))
        assert all(0 <= i < j < n for i, j in ps)
        assert len(set(projection.plane_names(n))) == len(ps)
        if n > 3:  # the planes through the last axis come first
            assert ps[: n - 1] == [(i, n - 1) for i in range(n - 1)]
    with pytest.raises(ValueError):
        projection.planes(1)
    with pytest.raises(ValueError):
        projection.planes(4.0)


# ---------------------------------------------------------------- rotation


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 9))
def test_rotation_matrix_orthogonal_det_one(seed, n):
    rng = np.random.default_rng(seed)
    angles = rng.uniform(-10, 10, len(projection.planes(n)))
    r = projection.rotation_matrix(n, angles)
    assert r.shape == (n, n)
    assert np.abs(r @ r.T - np.eye(n)).max() < 1e-12
    assert abs(np.linalg.det(r) - 1) < 1e-12


def single(n, i, j, t):
    g = np.eye(n)
    g[i, i] = g[j, j] = np.cos(t)
    g[j, i], g[i, j] = np.sin(t), -np.sin(t)
    return g


def test_rotation_convention_and_composition_order():
    # plane (i, j) by theta maps e_i -> cos e_i + sin e_j
    r = projection.rotation_matrix(4, {"xw": 0.4})
    assert np.allclose(r @ np.eye(4)[0], [np.cos(0.4), 0, 0, np.sin(0.4)])
    assert np.allclose(r @ np.eye(4)[3], [-np.sin(0.4), 0, 0, np.cos(0.4)])
    # applied in the order of planes(n): R = G_last ... G_first
    angles = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    want = np.eye(4)
    for (i, j), t in zip(projection.planes(4), angles):
        want = single(4, i, j, t) @ want
    assert np.allclose(projection.rotation_matrix(4, angles), want)
    by_name = dict(zip(projection.plane_names(4), angles))
    by_pair = dict(zip(projection.planes(4), angles))
    assert np.allclose(projection.rotation_matrix(4, by_name), want)
    assert np.allclose(projection.rotation_matrix(4, by_pair), want)
    # reversed keys mean negative angles; missing planes are zero; None is identity
    assert np.allclose(projection.rotation_matrix(4, {"wx": 0.4}), single(4, 0, 3, -0.4))
    assert np.allclose(projection.rotation_matrix(4, {(3, 0): 0.4}), single(4, 0, 3, -0.4))
    assert np.allclose(projection.rotation_matrix(4), np.eye(4))
    assert np.allclose(projection.rotation_matrix(10, {"a2a9": 0.3}), single(10, 2, 9, 0.3))
    assert projection.rotation_matrix(4, dtype=np.float32).dtype == np.float32


@pytest.mark.parametrize(
    "n, angles, match",
    [
        (4, {"xq": 1.0}, "unknown rotation plane"),
        (3, {"xw": 1.0}, "unknown rotation plane"),
        (4, {(0, 0): 1.0}, "unknown rotation plane"),
        (4, {(0, 4): 1.0}, "unknown rotation plane"),
        (4, {"xw": 1.0, (0, 3): 2.0}, "twice"),
        (4, [1.0, 2.0], "6 values"),
        (4, {"xw": np.nan}, "finite"),
        (4, {"xw": "a"}, "number"),
    ],
)
def test_rotation_bad_input(n, angles, match):
    with pytest.raises(ValueError, match=match):
        projection.rotation_matrix(n, angles)


def test_rotate_points_and_tangent_rows():
    rng = np.random.default_rng(0)
    r = projection.rotation_matrix(4, rng.uniform(-3, 3, 6))
    pts = rng.normal(size=(10, 4)).astype(np.float32)
    tan = rng.normal(size=(10, 2, 4)).astype(np.float32)
    rp, rt = projection.rotate(pts, r), projection.rotate(tan, r)
    assert rp.dtype == np.float32 and rt.dtype == np.float32 and rt.shape == (10, 2, 4)
    assert np.allclose(rp, (r @ pts.T).T, atol=1e-5)
    assert np.allclose(rt[:, 1], (r @ tan[:, 1].T).T, atol=1e-5)
    # rotation keeps frames orthonormal: Gram matrices agree
    f, _ = frames.tangent_frame(tan)
    rf = projection.rotate(f, r)
    assert np.allclose(np.einsum("nik,njk->nij", rf, rf), np.eye(2), atol=1e-5)
    with pytest.raises(ValueError, match="match R"):
        projection.rotate(np.zeros((3, 3)), r)
    with pytest.raises(ValueError, match="square"):
        projection.rotate(np.zeros((3, 4)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="non-finite"):
        projection.rotate(np.full((1, 4), np.nan), r)


# ---------------------------------------------------------------- projection


@pytest.mark.parametrize("n", [3, 4, 5, 8])
def test_orthographic_drops_coordinates(n):
    rng = np.random.default_rng(n)
    pts = rng.normal(size=(7, n))
    tan = rng.normal(size=(7, min(2, n - 1), n))
    res = projection.project(pts, tan, mode="ORTHOGRAPHIC")
    assert np.array_equal(res.points, pts[:, :3])
    assert np.array_equal(res.tangents, tan[:, :, :3])
    assert not res.behind.any() and np.all(res.scale == 1)
    res.points[0, 0] = 99.0  # independent of the input
    assert pts[0, 0] != 99.0


def test_perspective_formula_for_4d():
    x = np.array([[1.0, 2.0, 3.0, 1.0], [0.5, -1.0, 0.0, -2.0]])
    t = np.array([[[1.0, 0, 0, 1.0]], [[0.0, 1, 0, 0.5]]])
    d = 4.0
    res = projection.project(x, t, distance=d)
    s = d / (d - x[:, 3])
    f = x[:, :3] * s[:, None]
    assert np.allclose(res.points, f)
    assert np.allclose(res.scale, s)
    jt = s[:, None] * t[:, 0, :3] + t[:, 0, 3:] * f / (d - x[:, 3:])
    assert np.allclose(res.tangents[:, 0], jt)


@pytest.mark.parametrize("n", [4, 5, 6, 8])
def test_pushforward_matches_finite_differences(n):
    rng = np.random.default_rng(n)
    u = np.linspace(0.1, 6.0, 25)
    h = 1e-5

    # a curve in n-space: the Clifford curve plus small extra coordinates, then rotated
    def curve(uu):
        p, t = clifford_curve(uu)
        extra = np.stack([0.3 * np.sin((m + 2) * uu) for m in range(n - 4)], -1) if n > 4 else None
        dextra = np.stack([0.3 * (m + 2) * np.cos((m + 2) * uu) for m in range(n - 4)], -1) if n > 4 else None
        if extra is not None:
            p, t = np.hstack([p, extra]), np.hstack([t, dextra])
        return p, t

    r = projection.rotation_matrix(n, rng.uniform(-1, 1, len(projection.planes(n))))
    p, t = curve(u)
    p, t = projection.rotate(p, r), projection.rotate(t[:, None, :], r)
    res = projection.project(p, t, distance=5.0)
    assert not res.behind.any()
    plus = projection.project(projection.rotate(curve(u + h)[0], r), distance=5.0).points
    minus = projection.project(projection.rotate(curve(u - h)[0], r), distance=5.0).points
    fd = (plus - minus) / (2 * h)
    assert res.points.shape == (25, 3) and res.tangents.shape == (25, 1, 3)
    assert np.abs(res.tangents[:, 0] - fd).max() < 1e-6 * np.abs(fd).max() + 1e-8


def test_pushforward_of_surface_frame_spans_projected_tangent_plane():
    # Clifford torus surface: both tangents pushed forward, then re-orthonormalised
    rng = np.random.default_rng(5)
    u, w = rng.uniform(0, 2 * np.pi, (2, 50))
    p = np.stack([np.cos(u), np.sin(u), np.cos(w), np.sin(w)], -1)
    du = np.stack([-np.sin(u), np.cos(u), 0 * u, 0 * u], -1)
    dw = np.stack([0 * w, 0 * w, -np.sin(w), np.cos(w)], -1)
    res = projection.project(p, np.stack([du, dw], 1), distance=3.0)
    f, deg = frames.tangent_frame(res.tangents)
    assert f.shape == (50, 2, 3) and not deg.any()
    h = 1e-6
    fd_u = (
        projection.project(p + h * du, distance=3.0).points - projection.project(p - h * du, distance=3.0).points
    ) / (2 * h)
    # the finite-difference direction lies in the projected tangent plane
    resid = fd_u - np.einsum("nki,nk->ni", f, np.einsum("nki,ni->nk", f, fd_u))
    assert np.abs(resid).max() < 1e-6


def test_behind_eye_flagged_finite_and_raise():
    pts = np.array([[0.0, 0, 0, 0], [1.0, 1, 1, 2.0], [1.0, 1, 1, 2.0 - 1e-9], [1.0, 0, 0, 5.0]])
    tan = np.ones((4, 1, 4))
    for dtype in (np.float32, np.float64):
        res = projection.project(pts.astype(dtype), tan.astype(dtype), distance=2.0)
        assert res.behind.tolist() == [False, True, True, True]
        for arr in (res.points, res.tangents, res.scale):
            assert arr.dtype == dtype and np.all(np.isfinite(arr))
        assert np.all(res.points[1:] == 0) and np.all(res.tangents[1:] == 0)
        assert np.all(res.scale[1:] == 0)
    with pytest.raises(
        ValueError,
        match=r"3 points lie at or behind the 4D eye \(distance 2\); "
        "increase the eye distance",
    ):
        projection.project(pts, tan, distance=2.0, on_behind="raise")
    with pytest.raises(ValueError, match="1 point lie"):
        projection.project(pts[:2], distance=2.0, on_behind="raise")
    # fine points do not raise
    assert projection.project(pts[:1], distance=2.0, on_behind="raise").points.shape == (1, 3)


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(4, 8), d=st.floats(0.5, 10))
def test_projection_never_emits_nonfinite(seed, n, d):
    rng = np.random.default_rng(seed)
    pts = rng.normal(scale=d, size=(40, n))
    pts[:5, -1] = d  # exactly at the eye
    tan = rng.normal(size=(40, 1, n))
    res = projection.project(pts, tan, distance=d)
    assert res.points.shape == (40, 3) and res.tangents.shape == (40, 1, 3)
    assert np.all(np.isfinite(res.points)) and np.all(np.isfinite(res.tangents))
    assert res.behind[:5].all()
    assert np.all(res.behind[pts[:, -1] >= d])


@pytest.mark.parametrize("n", [5, 6, 7, 8])
def test_higher_dimensions_reduce_stage_by_stage(n):
    rng = np.random.default_rng(n)
    pts = rng.normal(size=(9, n))
    tan = rng.normal(size=(9, 2, n))
    res = projection.project(pts, tan, distance=6.0)
    assert res.points.shape == (9, 3) and res.tangents.shape == (9, 2, 3)
    x, t, scale = pts, tan, np.ones(9)
    for m in range(n, 3, -1):
        step = projection.project(x, t, distance=6.0, target_dim=m - 1)
        x, t, scale = step.points, step.tangents, scale * step.scale
    assert np.allclose(res.points, x) and np.allclose(res.tangents, t)
    assert np.allclose(res.scale, scale)


def test_float32_preserved_and_close_to_float64():
    rng = np.random.default_rng(2)
    pts = rng.normal(size=(20, 6))
    tan = rng.normal(size=(20, 3, 6))
    r64 = projection.project(pts, tan, distance=8.0)
    r32 = projection.project(pts.astype(np.float32), tan.astype(np.float32), distance=8.0)
    assert r32.points.dtype == np.float32 and r32.tangents.dtype == np.float32
    assert r32.scale.dtype == np.float32
    assert np.allclose(r32.points, r64.points, atol=1e-5)
    assert np.allclose(r32.tangents, r64.tangents, atol=1e-4)
    r2 = projection.project(pts.astype(np.float32), mode="orthographic", target_dim=2)
    assert r2.points.dtype == np.float32 and r2.points.shape == (20, 2) and r2.tangents is None


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(points=np.zeros((3, 4)), mode="FISHEYE"), "mode"),
        (dict(points=np.zeros((3, 4)), distance=0.0), "distance"),
        (dict(points=np.zeros((3, 4)), distance=np.inf), "distance"),
        (dict(points=np.zeros((3, 4)), on_behind="ignore"), "on_behind"),
        (dict(points=np.zeros((3, 2))), "target_dim"),
        (dict(points=np.zeros(4)), "shape"),
        (dict(points=np.full((3, 4), np.nan)), "non-finite"),
        (dict(points=np.zeros((3, 4)), tangents=np.zeros((3, 4, 4))), "k >= n"),
        (dict(points=np.zeros((3, 4)), tangents=np.zeros((2, 1, 4))), "shape"),
        (dict(points=np.zeros((3, 4)), tangents=np.full((3, 1, 4), np.inf)), "non-finite"),
    ],
)
def test_project_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        projection.project(**kwargs)


# ---------------------------------------------------------------- eye and view directions


def test_eye_position_and_view_directions():
    assert np.array_equal(projection.eye_position(4, 3.0), [0, 0, 0, 3.0])
    assert projection.eye_position(5, 2.0, dtype=np.float32).dtype == np.float32
    with pytest.raises(ValueError, match="distance"):
        projection.eye_position(4, -1.0)
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(10, 4)).astype(np.float32)
    pts[0] = [0, 0, 0, 3.0]  # at the eye
    v = projection.view_directions(pts, distance=3.0)
    assert v.dtype == np.float32
    assert np.allclose(np.linalg.norm(v, axis=1), 1, atol=1e-6)
    assert np.allclose(v[0], [0, 0, 0, 1])
    to_eye = projection.eye_position(4, 3.0) - pts[1:]
    assert np.allclose(np.einsum("ni,ni->n", v[1:], to_eye), np.linalg.norm(to_eye, axis=1), atol=1e-5)
    vo = projection.view_directions(pts, mode="ORTHOGRAPHIC")
    assert np.array_equal(vo, np.tile([0, 0, 0, 1], (10, 1)))
