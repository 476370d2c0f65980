"""Tests for codim_addon.geometry: topology, analytic derivatives, the paper's figures' geometry."""

from fractions import Fraction

import numpy as np
import pytest

from codim_addon import frames
from codim_addon import geometry as g

H = 1e-6


def faces_of(s):
    """List of vertex-index arrays per face."""
    return np.split(s.loops, np.cumsum(s.loop_totals)[:-1])


def edge_counts(s):
    edges = {}
    for face in faces_of(s):
        for a, b in zip(face, np.roll(face, -1)):
            key = (min(a, b), max(a, b))
            edges[key] = edges.get(key, 0) + 1
    return edges


def directed_edges(s):
    out = []
    for face in faces_of(s):
        out += list(zip(face.tolist(), np.roll(face, -1).tolist()))
    return out


def assert_closed_oriented(s):
    counts = edge_counts(s)
    assert set(counts.values()) == {2}, "every edge in exactly two faces"
    directed = directed_edges(s)
    assert len(set(directed)) == len(directed), "consistent winding: no directed edge twice"
    for face in faces_of(s):
        assert len(set(face.tolist())) == len(face), "no degenerate faces"


def fd_check(mapping, params, derivs, h=H, **kw):
    """Central finite differences of mapping(*params) against analytic derivs (..., k, n)."""
    for i in range(len(params)):
        plus = list(params)
        minus = list(params)
        plus[i] = params[i] + h
        minus[i] = params[i] - h
        fd = (mapping(*plus, **kw)[0] - mapping(*minus, **kw)[0]) / (2 * h)
        np.testing.assert_allclose(derivs[..., i, :], fd, atol=1e-7, rtol=1e-6)


# ---- Clifford torus ----------------------------------------------------------------------


def test_clifford_torus_counts_topology_sphere():
    s = g.clifford_torus(r1=0.8, r2=1.3, nu=12, nv=9)
    assert (s.k, s.n) == (2, 4)
    assert s.points.shape == (108, 4) and s.derivatives.shape == (108, 2, 4) and s.params.shape == (108, 2)
    assert len(s.loop_totals) == 108 and np.all(s.loop_totals == 4) and len(s.loops) == 432
    assert s.points.dtype == np.float64 and s.loops.dtype == np.int32 and s.uv.dtype == np.float32
    assert_closed_oriented(s)
    np.testing.assert_allclose(np.linalg.norm(s.points, axis=1), np.hypot(0.8, 1.3), rtol=1e-14)


def test_clifford_torus_tangents_match_paper_and_fd():
    s = g.clifford_torus(r1=0.8, r2=1.3, nu=8, nv=8)
    u, w = s.params[:, 0], s.params[:, 1]
    np.testing.assert_allclose(s.derivatives[:, 0], np.stack([-0.8 * np.sin(u), 0.8 * np.cos(u), 0 * u, 0 * u], 1))
    np.testing.assert_allclose(s.derivatives[:, 1], np.stack([0 * u, 0 * u, -1.3 * np.sin(w), 1.3 * np.cos(w)], 1))
    fd_check(g.clifford_torus_map, (u, w), s.derivatives, r1=0.8, r2=1.3)
    # tangent to the 3-sphere
    assert np.allclose(np.einsum("nkd,nd->nk", s.derivatives, s.points), 0)


def test_uv_seams():
    s = g.clifford_torus(nu=4, nv=3)
    assert s.uv.min() == 0.0 and s.uv.max() == 1.0
    # the last column of faces has its wrap corners at u = 1
    faces = faces_of(s)
    uv = np.split(s.uv, np.cumsum(s.loop_totals)[:-1])
    last = [f_uv for f, f_uv in zip(faces, uv) if np.isclose(f_uv[0, 0], 0.75)]
    assert last and all(np.allclose(f_uv[[1, 2], 0], 1.0) for f_uv in last)
    # within a face, u and v spans are one cell (no face spans the whole texture)
    for f_uv in uv:
        assert np.ptp(f_uv[:, 0]) == pytest.approx(0.25) and np.ptp(f_uv[:, 1]) == pytest.approx(1 / 3)


# ---- ordinary torus ----------------------------------------------------------------------


def test_torus3_counts_topology_and_outward_normals():
    s = g.torus3(R=1.5, r=0.75, nu=16, nv=8)
    assert (s.k, s.n) == (2, 3) and s.points.shape == (128, 3) and len(s.loop_totals) == 128
    assert_closed_oriented(s)
    normals, degenerate = g.surface_normals(s)
    assert not degenerate.any()
    u = s.params[:, 0]
    centre = 1.5 * np.stack([np.cos(u), np.sin(u), 0 * u], 1)
    outward = np.einsum("ij,ij->i", normals, s.points - centre)
    np.testing.assert_allclose(outward, 0.75)  # unit normal along the tube radius
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0)
    fd_check(g.torus3_map, (s.params[:, 0], s.params[:, 1]), s.derivatives, R=1.5, r=0.75)


def test_face_winding_matches_outward_normal():
    for s in (g.torus3(nu=12, nv=6), g.bumpy_torus(nu=24, nv=12), g.satin_sphere(nu=10, nv=6)):
        p = s.points
        vertex_n, _ = g.surface_normals(s)
        for face in faces_of(s):
            fn = np.cross(p[face[1]] - p[face[0]], p[face[2]] - p[face[0]])
            assert np.dot(fn, vertex_n[face].mean(axis=0)) > 0


def test_torus_validation():
    with pytest.raises(ValueError, match="r must be a finite real number > 0"):
        g.torus3(r=0)
    with pytest.raises(ValueError, match="intersects itself"):
        g.torus3(R=0.5, r=0.75)
    with pytest.raises(ValueError, match="nu must be an integer >= 3"):
        g.torus3(nu=2)
    with pytest.raises(ValueError, match="nv must be an integer"):
        g.clifford_torus(nv=4.0)
    with pytest.raises(ValueError, match="r1 must be a finite real number > 0"):
        g.clifford_torus(r1=-1)
    with pytest.raises(TypeError):
        g.torus3(1.5, 0.75)  # keyword-only


# ---- curves wound on the torus ------------------------------------------------------------


@pytest.mark.parametrize("dimension", [3, 4])
@pytest.mark.parametrize("winding", [(3, 2), (1, 1), (-2, 5), 0.75, Fraction(5, 3), 2])
def test_torus_curve_closes_and_is_tangent(dimension, winding):
    s = g.torus_curve(dimension=dimension, winding=winding, samples=200)
    A = g.winding_fraction(winding)
    assert (s.k, s.n) == (1, dimension) and s.cyclic and s.counts.tolist() == [200]
    assert s.points.shape == (200, dimension) and s.derivatives.shape == (200, 1, dimension)
    end = 2 * np.pi * A.denominator
    assert s.params[-1, 0] < end
    kw = dict(dimension=dimension, winding=winding)
    p_end, _ = g.torus_curve_map(np.array([end]), **kw)
    np.testing.assert_allclose(p_end[0], s.points[0], atol=1e-12)
    fd_check(lambda u, **k: g.torus_curve_map(u, **k), (s.params[:, 0],), s.derivatives, **kw)
    # the curve lies on its torus
    if dimension == 4:
        np.testing.assert_allclose(np.linalg.norm(s.points[:, :2], axis=1), 1.0)
        np.testing.assert_allclose(np.linalg.norm(s.points[:, 2:], axis=1), 1.0)
    else:
        ring = np.hypot(s.points[:, 0], s.points[:, 1]) - 1.5
        np.testing.assert_allclose(np.hypot(ring, s.points[:, 2]), 0.75)
    # no duplicated end point
    assert not np.allclose(s.points[-1], s.points[0])


def test_winding_fraction():
    assert g.winding_fraction((6, 4)) == Fraction(3, 2)
    assert g.winding_fraction(0.3333333333) == Fraction(1, 3)
    assert g.winding_fraction(np.pi) == Fraction(np.pi).limit_denominator(64)
    assert g.torus_curve(winding=(3, 2)).points.shape == (192, 4)  # default 64 * max(a, b)
    for bad in [(1, 0), (1.5, 2), (1, 2, 3), "3/2", float("nan"), True]:
        with pytest.raises(ValueError, match="winding"):
            g.winding_fraction(bad)
    with pytest.raises(ValueError, match="dimension must be 3 or 4"):
        g.torus_curve(dimension=5)


# ---- satin ball ---------------------------------------------------------------------------


def test_satin_sphere_topology_and_poles():
    nu, nv = 12, 7
    s = g.satin_sphere(radius=2.0, nu=nu, nv=nv)
    assert s.points.shape == (nu * (nv - 1) + 2, 3)
    assert np.sum(s.loop_totals == 3) == 2 * nu and np.sum(s.loop_totals == 4) == nu * (nv - 2)
    assert_closed_oriented(s)
    euler = len(s.points) - len(edge_counts(s)) + len(s.loop_totals)
    assert euler == 2
    np.testing.assert_allclose(np.linalg.norm(s.points, axis=1), 2.0)
    assert s.poles.sum() == 2 and s.poles[0] and s.poles[-1]
    np.testing.assert_allclose(s.points[[0, -1]], [[0, 0, -2], [0, 0, 2]])
    assert 0 <= s.uv.min() and s.uv.max() <= 1
    inner = ~s.poles
    fd_check(g.sphere_map, (s.params[inner, 0], s.params[inner, 1]), s.derivatives[inner], radius=2.0)
    normals, degenerate = g.surface_normals(s)
    assert degenerate.tolist() == s.poles.tolist()
    np.testing.assert_allclose(normals, g.sphere_normal(s.points), atol=1e-12)


def test_meridian_field():
    s = g.satin_sphere(nu=16, nv=8)
    field, singular = g.meridian_field(s)
    assert np.all(np.isfinite(field))
    np.testing.assert_allclose(np.linalg.norm(field, axis=1), 1.0)
    assert singular.tolist() == s.poles.tolist()
    # tangent to the sphere and north-south: no longitude component
    assert np.allclose(np.einsum("ij,ij->i", field, s.points), 0, atol=1e-12)
    east = np.stack([-np.sin(s.params[:, 0]), np.cos(s.params[:, 0]), 0 * s.params[:, 0]], 1)
    assert np.allclose(np.einsum("ij,ij->i", field, east), 0, atol=1e-12)
    # parallel to d/dv away from the poles
    dv = s.derivatives[~s.poles, 1]
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", field[~s.poles], dv)), np.linalg.norm(dv, axis=1))
    # from raw params
    f2, sing2 = g.meridian_field(s.params)
    np.testing.assert_allclose(f2, field)
    assert sing2.tolist() == s.poles.tolist()
    with pytest.raises(ValueError, match="meridian_field needs"):
        g.meridian_field(np.zeros((3, 3)))


def test_satin_fibres():
    f = g.satin_fibres(radius=1.5, meridians=10, samples=9)
    assert (f.k, f.n) == (1, 3) and not f.cyclic
    assert f.counts.tolist() == [9] * 10 and f.points.shape == (90, 3)
    np.testing.assert_allclose(np.linalg.norm(f.points, axis=1), 1.5)
    assert f.poles.sum() == 20
    normals = g.sphere_normal(f.points)
    # fibres lie in the tangent plane
    assert np.allclose(np.einsum("ij,ij->i", f.derivatives[:, 0], normals), 0, atol=1e-12)
    assert np.all(np.linalg.norm(f.derivatives[:, 0], axis=1) > 1.4)
    gap = g.satin_fibres(meridians=3, samples=5, pole_gap=0.1)
    assert not gap.poles.any()
    with pytest.raises(ValueError, match="pole_gap"):
        g.satin_fibres(pole_gap=2.0)
    with pytest.raises(ValueError, match="centre"):
        g.sphere_normal(np.zeros((1, 3)))


# ---- bumpy torus --------------------------------------------------------------------------


def test_bumpy_torus():
    s = g.bumpy_torus(R=1.5, r=0.75, bumps=(8, 4), amplitude=0.2, nu=32, nv=16)
    assert s.points.shape == (512, 3)
    assert_closed_oriented(s)
    u, v = s.params[:, 0], s.params[:, 1]
    fd_check(g.bumpy_torus_map, (u, v), s.derivatives, R=1.5, r=0.75, bumps=(8, 4), amplitude=0.2)
    normals, degenerate = g.surface_normals(s)
    assert not degenerate.any()
    centre = 1.5 * np.stack([np.cos(u), np.sin(u), 0 * u], 1)
    assert np.all(np.einsum("ij,ij->i", normals, s.points - centre) > 0)
    rho = np.linalg.norm(s.points - centre, axis=1)
    assert rho.min() == pytest.approx(0.6, abs=1e-9) and rho.max() == pytest.approx(0.9, abs=1e-9)
    flat = g.bumpy_torus(amplitude=0.0, nu=8, nv=4)
    np.testing.assert_allclose(flat.points, g.torus3(nu=8, nv=4).points)
    with pytest.raises(ValueError, match="amplitude"):
        g.bumpy_torus(amplitude=1.0)
    with pytest.raises(ValueError, match="bumps"):
        g.bumpy_torus(bumps=(1.5, 2))
    with pytest.raises(ValueError, match="intersects itself"):
        g.bumpy_torus(R=0.8, r=0.75, amplitude=0.5)


# ---- triangulation and normals ------------------------------------------------------------


def test_triangulation_fans_from_the_first_corner_keeping_the_winding():
    s = g.satin_sphere(nu=6, nv=4)
    tri = frames.triangulate_polygons(s.loops, s.loop_totals)
    assert tri.shape == (2 * 6 + 2 * 6 * 2, 3) and tri.dtype.kind in "iu"
    p = s.points
    fn = np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]])
    assert np.all(np.einsum("ij,ij->i", fn, p[tri].mean(axis=1)) > 0)  # winding kept: outward
    with pytest.raises(ValueError, match="at least 3"):
        frames.triangulate_polygons([0, 1], [2])


def test_surface_normals_needs_surface_in_3_space():
    with pytest.raises(ValueError, match="surface in 3-space"):
        g.surface_normals(g.clifford_torus(nu=4, nv=4))


# ---- general formulas ---------------------------------------------------------------------


def test_parametric_surface_matches_torus3():
    R, r = 1.5, 0.75
    s = g.parametric(
        [f"({R} + {r}*cos(v))*cos(u)", f"({R} + {r}*cos(v))*sin(u)", f"{r}*sin(v)"],
        k=2,
        ranges=[(0, 2 * np.pi), (0, 2 * np.pi)],
        resolution=(16, 8),
        closed=(True, True),
    )
    t = g.torus3(R=R, r=r, nu=16, nv=8)
    np.testing.assert_allclose(s.points, t.points, atol=1e-12)
    np.testing.assert_allclose(s.derivatives, t.derivatives, atol=1e-12)
    np.testing.assert_array_equal(s.loops, t.loops)
    assert_closed_oriented(s)


def test_parametric_4d_surface_and_curve():
    s = g.parametric(["cos(u)", "sin(u)", "cos(v)", "sin(v)"], resolution=8, closed=True)
    c = g.clifford_torus(nu=8, nv=8)
    np.testing.assert_allclose(s.points, c.points, atol=1e-12)
    np.testing.assert_allclose(s.derivatives, c.derivatives, atol=1e-12)
    curve = g.parametric(["cos(u)", "sin(u)", "u/3"], resolution=20)
    assert (curve.k, curve.n) == (1, 3) and curve.counts.tolist() == [20] and not curve.cyclic
    np.testing.assert_allclose(curve.points[-1], [1, 0, 2 * np.pi / 3], atol=1e-12)
    np.testing.assert_allclose(curve.derivatives[:, 0, 2], 1 / 3)


def test_parametric_open_grid():
    s = g.parametric(["u", "v", "u*v"], ranges=[(0, 1), (0, 2)], resolution=(4, 5))
    assert s.points.shape == (20, 3) and len(s.loop_totals) == 3 * 4
    counts = edge_counts(s)
    assert set(counts.values()) == {1, 2}  # boundary edges once
    np.testing.assert_allclose(s.derivatives[:, 0, 2], s.params[:, 1])
    assert s.uv.min() == 0 and s.uv.max() == 1


def test_parametric_validation():
    with pytest.raises(ValueError, match="2 to 8"):
        g.parametric(["u"])
    with pytest.raises(ValueError, match="2 to 8"):
        g.parametric(["u"] * 9)
    with pytest.raises(ValueError, match="uses v"):
        g.parametric(["u", "v", "0"], k=1)
    with pytest.raises(ValueError, match="less than n"):
        g.parametric(["u", "u"], k=2)
    with pytest.raises(ValueError, match="attribute access"):
        g.parametric(["u.real", "u", "0"])
    with pytest.raises(ValueError, match="differ at u"):
        g.parametric(["u", "sin(u)", "0"], closed=True)
    with pytest.raises(ValueError, match="not finite"):
        g.parametric(["log(u)", "u", "0"], ranges=[(0, 1)])
    with pytest.raises(ValueError, match="hi > lo"):
        g.parametric(["u", "u", "0"], ranges=[(1, 0)])
    with pytest.raises(ValueError, match="sequence"):
        g.parametric("u")


def test_sampled_validates_shapes():
    with pytest.raises(ValueError, match="params shape"):
        g.Sampled(points=np.zeros((3, 3)), derivatives=np.zeros((3, 1, 3)), params=np.zeros((2, 1)))
    s = g.torus3(nu=4, nv=3)
    assert s.loop_starts.tolist() == list(range(0, 48, 4))
