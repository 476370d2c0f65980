"""Tests of codim_addon.model against MODEL.md: Table 1, section-3 means, Monte Carlo means, the
reflection family, classical special cases (Lambert, Phong, Kajiya-Kay), invariances, numerics."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from codim_addon import model


def frames(rng, n, k, size=()):
    """Random orthonormal tangent rows (size..., k, n) and normal rows (size..., n-k, n)."""
    Q, _ = np.linalg.qr(rng.normal(size=tuple(size) + (n, n)))
    Q = np.swapaxes(Q, -1, -2)  # rows orthonormal
    return Q[..., :k, :], Q[..., k:, :]


def unit(rng, n, size=()):
    x = rng.normal(size=tuple(size) + (n,))
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


# ----------------------------------------------------------------------------- eq. 5, Table 1


@pytest.mark.parametrize("k,n,p", [(1, 2, 2.0), (1, 3, 4.7635), (1, 4, 7.6737), (2, 3, 1.0), (2, 4, 2.0)])
def test_table1(k, n, p):
    assert round(model.compensation_exponent(k, n), 4) == p
    assert model.mean_diffuse(k, n, model.compensation_exponent(k, n)) == pytest.approx(0.5, abs=1e-12)


@pytest.mark.parametrize(
    "k,n,mean", [(2, 3, 0.5), (1, 3, math.pi / 4), (1, 4, 8 / (3 * math.pi)), (2, 4, 2 / 3), (1, 2, 2 / math.pi)]
)
def test_section3_means(k, n, mean):
    assert model.mean_diffuse(k, n) == pytest.approx(mean, rel=1e-12)


@pytest.mark.parametrize("k,n", [(1, 3), (2, 4), (3, 5), (1, 6), (4, 7), (2, 5)])
@pytest.mark.parametrize("p", [1.0, 2.5])
def test_mean_diffuse_monte_carlo(k, n, p):
    rng = np.random.default_rng(k * 100 + n)
    M = 200_000
    l = unit(rng, n, (M,))
    T, _ = frames(rng, n, k)  # one fixed frame; l uniform makes the frame irrelevant
    s = model.diffuse(l, T) ** p
    sigma = s.std() / math.sqrt(M)
    assert abs(s.mean() - model.mean_diffuse(k, n, p)) < 5 * sigma


def test_compensation_exponent_solves_for_many_kn():
    for n in range(2, 17):
        for k in range(1, n):
            p = model.compensation_exponent(k, n)
            assert p > 0
            assert model.mean_diffuse(k, n, p) == pytest.approx(0.5, abs=1e-10)
    # larger codimension is brighter, so it needs a larger exponent
    assert model.compensation_exponent(1, 8) > model.compensation_exponent(2, 8) > model.compensation_exponent(3, 8)


def test_mean_strictly_decreasing_in_p():
    ps = np.linspace(0, 50, 101)
    means = [model.mean_diffuse(1, 5, p) for p in ps]
    assert means[0] == pytest.approx(1.0)
    assert all(a > b for a, b in zip(means, means[1:]))


@pytest.mark.parametrize("k,n", [(0, 3), (3, 3), (4, 3), (-1, 2), (1.5, 3), (True, 3), ("1", 3)])
def test_compensation_exponent_rejects_bad_kn(k, n):
    with pytest.raises(ValueError, match="k"):
        model.compensation_exponent(k, n)


def test_compensation_exponent_is_cached():
    model.compensation_exponent(3, 9)
    before = model._solve_exponent.cache_info().hits
    model.compensation_exponent(3, 9)
    assert model._solve_exponent.cache_info().hits == before + 1


def test_mean_diffuse_rejects_bad_p():
    with pytest.raises(ValueError, match="p"):
        model.mean_diffuse(1, 3, float("nan"))
    with pytest.raises(ValueError, match="p"):
        model.mean_diffuse(2, 3, -1.0)  # c + p = 0


# ----------------------------------------------------------------------------- eq. 1


def test_diffuse_surface_in_3space_is_two_sided_lambert():
    rng = np.random.default_rng(1)
    T, N = frames(rng, 3, 2, (500,))
    l = unit(rng, 3, (500,))
    expected = np.abs(np.einsum("mi,mi->m", l, N[:, 0]))
    np.testing.assert_allclose(model.diffuse(l, T), expected, atol=1e-14)


def test_diffuse_curve_in_3space_is_kajiya_kay():
    rng = np.random.default_rng(2)
    t = unit(rng, 3, (500,))
    l = unit(rng, 3, (500,))
    np.testing.assert_allclose(model.diffuse(l, t[:, None, :]), np.linalg.norm(np.cross(l, t), axis=1), atol=1e-14)


def test_diffuse_grazing_float32_accuracy_beats_naive_form():
    # l at angle 1e-4 rad to a curve's tangent: exact sin = sin(1e-4).
    a = 1e-4
    t = np.array([[1.0, 0.0, 0.0]])
    l = np.array([math.cos(a), math.sin(a), 0.0])
    s32 = model.diffuse(l.astype(np.float32), t.astype(np.float32))
    assert s32.dtype == np.float32
    assert abs(float(s32) - math.sin(a)) < 1e-7
    lt = np.float32(l.astype(np.float32) @ t[0].astype(np.float32))
    naive = math.sqrt(max(0.0, float(np.float32(1) - lt * lt)))
    assert abs(naive - math.sin(a)) > 1e-5  # the forbidden form really is worse


def test_diffuse_tangent_and_normal_paths_agree():
    rng = np.random.default_rng(3)
    for n in range(2, 9):
        for k in range(1, n):
            T, N = frames(rng, n, k, (50,))
            l = unit(rng, n, (50,))
            np.testing.assert_allclose(model.diffuse(l, T), model.diffuse_from_normals(l, N), atol=1e-12)


def test_diffuse_broadcasts_one_light_over_many_frames():
    rng = np.random.default_rng(4)
    T, _ = frames(rng, 4, 2, (7, 5))
    l = unit(rng, 4)
    out = model.diffuse(l, T)
    assert out.shape == (7, 5)
    np.testing.assert_allclose(out[3, 2], model.diffuse(l, T[3, 2]))


# ----------------------------------------------------------------------------- eqs. 2-3


def test_specular_surface_in_3space_is_phong_same_side():
    rng = np.random.default_rng(5)
    T, N = frames(rng, 3, 2, (1000,))
    nrm = N[:, 0]
    l = unit(rng, 3, (1000,))
    v = unit(rng, 3, (1000,))
    nl = np.einsum("mi,mi->m", nrm, l)
    nv = np.einsum("mi,mi->m", nrm, v)
    same = nl * nv > 0
    r = 2 * nl[:, None] * nrm - l
    phong = np.einsum("mi,mi->m", r, v)
    S = model.specular(l, v, T)
    np.testing.assert_allclose(S[same], phong[same], atol=1e-12)
    assert same.sum() > 300


def test_specular_curve_in_3space_is_kajiya_kay_cone():
    rng = np.random.default_rng(6)
    t = unit(rng, 3, (1000,))
    l = unit(rng, 3, (1000,))
    v = unit(rng, 3, (1000,))
    a = np.arccos(np.clip(np.einsum("mi,mi->m", l, t), -1, 1))
    b = np.arccos(np.clip(np.einsum("mi,mi->m", v, t), -1, 1))
    np.testing.assert_allclose(model.specular(l, v, t[:, None]), -np.cos(a + b), atol=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_specular_is_max_over_reflection_family(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 9))
    k = int(rng.integers(1, n))
    T, N = frames(rng, n, k)
    l, v = unit(rng, n), unit(rng, n)
    S = float(model.specular(l, v, T))
    lt, ln = T @ l, N @ l
    # members of R: r_T = -l_T, r_N any direction in N of length |l_N|
    dirs = unit(rng, n - k, (20_000,))
    if n - k == 1:
        dirs = np.array([[1.0], [-1.0]])
    r = -lt @ T + (np.linalg.norm(ln) * dirs) @ N
    rv = r @ v
    assert rv.max() <= S + 1e-12
    # the member nearest to v attains S; random samples approach it
    vn = N @ v
    if np.linalg.norm(vn) > 1e-9:
        r_best = -lt @ T + np.linalg.norm(ln) * (vn / np.linalg.norm(vn)) @ N
        assert r_best @ v == pytest.approx(S, abs=1e-12)
    tol = 1e-9 if n - k == 1 else 0.05 * (np.linalg.norm(ln) * np.linalg.norm(vn)) + 1e-9
    assert rv.max() >= S - tol


def test_specular_view_inside_tangent_space():
    T = np.array([[1.0, 0.0, 0.0]])
    v = np.array([1.0, 0.0, 0.0])
    l = np.array([0.6, 0.8, 0.0])
    assert float(model.specular(l, v, T)) == pytest.approx(-0.6)  # |v_N| = 0: S = -l_T . v_T


def test_specular_tangent_and_normal_paths_agree():
    rng = np.random.default_rng(7)
    for n in range(2, 9):
        for k in range(1, n):
            T, N = frames(rng, n, k, (40,))
            l, v = unit(rng, n, (40,)), unit(rng, n, (40,))
            np.testing.assert_allclose(model.specular(l, v, T), model.specular_from_normals(l, v, N), atol=1e-12)


def test_invariance_under_rotation_and_change_of_basis():
    rng = np.random.default_rng(8)
    n, k = 6, 3
    T, N = frames(rng, n, k, (100,))
    l, v = unit(rng, n, (100,)), unit(rng, n, (100,))
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    d0, s0 = model.diffuse(l, T), model.specular(l, v, T)
    np.testing.assert_allclose(model.diffuse(l @ Q.T, T @ Q.T), d0, atol=1e-12)
    np.testing.assert_allclose(model.specular(l @ Q.T, v @ Q.T, T @ Q.T), s0, atol=1e-12)
    # another orthonormal basis of the same tangent space: T' = U T with U orthogonal (k x k)
    U, _ = np.linalg.qr(rng.normal(size=(100, k, k)))
    T2 = U @ T
    np.testing.assert_allclose(model.diffuse(l, T2), d0, atol=1e-12)
    np.testing.assert_allclose(model.specular(l, v, T2), s0, atol=1e-12)


# ----------------------------------------------------------------------------- dtypes and errors


def test_dtypes_follow_inputs():
    rng = np.random.default_rng(9)
    T, N = frames(rng, 4, 1, (10,))
    l, v = unit(rng, 4, (10,)), unit(rng, 4, (10,))
    f = np.float32
    assert model.diffuse(l.astype(f), T.astype(f)).dtype == f
    assert model.specular(l.astype(f), v.astype(f), T.astype(f)).dtype == f
    assert model.specular_from_normals(l.astype(f), v.astype(f), N.astype(f)).dtype == f
    assert model.diffuse(l, T).dtype == np.float64
    assert model.diffuse(l.astype(f), T).dtype == np.float64  # mixed: float64
    assert model.diffuse([1, 0, 0], [[1, 0, 0]]).dtype == np.float64


@pytest.mark.parametrize(
    "call,match",
    [
        (lambda: model.diffuse(np.ones(3) / 3**0.5, np.eye(4)[:1]), "dimension mismatch"),
        (lambda: model.diffuse(np.ones(3) / 3**0.5, np.eye(3)), "rows < n"),
        (lambda: model.diffuse(np.ones(3) / 3**0.5, np.eye(3)[0]), "shape"),
        (lambda: model.diffuse(np.array([np.nan, 0, 0]), np.eye(3)[:1]), "non-finite"),
        (lambda: model.diffuse(np.ones((5, 3)), np.ones((4, 1, 3))), "broadcast"),
        (lambda: model.specular(np.ones(3), np.ones(4), np.eye(3)[:1]), "dimension mismatch"),
        (lambda: model.specular(np.ones(3), np.array([0, np.inf, 0]), np.eye(3)[:1]), "non-finite"),
        (lambda: model.specular_from_normals(np.ones(3), np.ones(3), np.eye(3)), "rows < n"),
        (lambda: model.diffuse(np.float64(1.0), np.eye(3)[:1]), "scalar"),
        (lambda: model.attenuation(-1.0, 0.5, 0.5, 0.1), "h"),
        (lambda: model.attenuation(1.0, 0.5, 0.5, 1.0), "rho"),
        (lambda: model.attenuation(1.0, 0.5, 0.5, -0.1), "rho"),
        (lambda: model.conditioning(np.ones(3), np.ones(4)), "dimension mismatch"),
    ],
)
def test_bad_input_raises_valueerror(call, match):
    with pytest.raises(ValueError, match=match):
        call()


# ----------------------------------------------------------------------------- eqs. 6-8


def test_conditioning_clamps():
    nrm = np.array([[0.0, 0.0, 1.0]] * 3)
    l = np.array([[0.0, 0.6, 0.8], [0.0, 1.0, 0.0], [0.0, 0.6, -0.8]])
    np.testing.assert_allclose(model.conditioning(nrm, l), [0.8, 0.0, 0.0])


def test_attenuation_values_and_edges():
    # (1 - rho)^(h/sin_in + h/sin_out)
    assert float(model.attenuation(0.5, 0.5, 1.0, 0.2)) == pytest.approx(0.8**1.5)
    h = np.array([0.0, 0.0, 1.0, 1.0, 1.0, 1e6, 0.0])
    si = np.array([0.0, 1.0, 0.0, 1e-30, 0.5, 1e-6, 1e-300])
    so = np.array([0.0, 0.0, 1.0, 1.0, 0.5, 1.0, 0.0])
    for rho in (0.0, 0.02, 1 - 1e-12):
        a = model.attenuation(h, si, so, rho)
        assert np.isfinite(a).all() and (a >= 0).all() and (a <= 1).all()
        assert a[0] == 1.0 and a[1] == 1.0 and a[6] == 1.0  # h = 0: no attenuation, even at sin = 0
        if rho == 0.0:
            assert (a == 1.0).all()
        else:
            assert a[2] == 0.0  # grazing entry through a coat: fully absorbed
    a32 = model.attenuation(h.astype(np.float32), si.astype(np.float32), so.astype(np.float32), 1 - 1e-12)
    assert a32.dtype == np.float32 and np.isfinite(a32).all()


def test_compensated_diffuse():
    s = np.array([0.0, 0.5, 1.0], dtype=np.float32)
    out = model.compensated_diffuse(s, 2.0)
    assert out.dtype == np.float32
    np.testing.assert_allclose(out, [0.0, 0.25, 1.0])
    with pytest.raises(ValueError, match="p"):
        model.compensated_diffuse(s, 0.0)


# ----------------------------------------------------------------------------- extremes (hypothesis)


@st.composite
def cases(draw):
    n = draw(st.integers(2, 16))
    k = draw(st.sampled_from(sorted({1, n - 1, draw(st.integers(1, n - 1))})))
    seed = draw(st.integers(0, 2**31 - 1))
    graze = draw(st.sampled_from([0.0, 1e-6, 1e-3, 0.3]))
    vmode = draw(st.sampled_from(["random", "tangent", "normal"]))
    return n, k, seed, graze, vmode


@settings(max_examples=60, deadline=None)
@given(cases())
def test_extremes_finite_bounded_and_float32_close(case):
    n, k, seed, graze, vmode = case
    rng = np.random.default_rng(seed)
    T, N = frames(rng, n, k, (64,))
    lt_dir = unit(rng, k, (64,))
    ln_dir = unit(rng, n - k, (64,))
    tang = np.einsum("mk,mkn->mn", lt_dir, T)
    norm = np.einsum("mc,mcn->mn", ln_dir, N)
    if graze:  # light at angle `graze` to the tangent space
        l = math.cos(graze) * tang + math.sin(graze) * norm
    else:
        l = unit(rng, n, (64,))
    if vmode == "tangent":
        v = np.einsum("mk,mkn->mn", unit(rng, k, (64,)), T)
    elif vmode == "normal":
        v = np.einsum("mc,mcn->mn", unit(rng, n - k, (64,)), N)
    else:
        v = unit(rng, n, (64,))
    f = np.float32
    l32, v32, T32, N32 = (x.astype(f) for x in (l, v, T, N))
    l64, v64, T64, N64 = (x.astype(np.float64) for x in (l32, v32, T32, N32))  # same rounded inputs
    d32, d64 = model.diffuse(l32, T32), model.diffuse(l64, T64)
    s32, s64 = model.specular(l32, v32, T32), model.specular(l64, v64, T64)
    dn32 = model.diffuse_from_normals(l32, N32)
    sn32 = model.specular_from_normals(l32, v32, N32)
    for x in (d32, s32, dn32, sn32):
        assert x.dtype == f and np.isfinite(x).all()
    assert (d32 >= 0).all() and (d32 <= 1).all() and (np.abs(s32) <= 1).all()
    assert np.abs(d32 - d64).max() <= 1e-6
    assert np.abs(s32 - s64).max() <= 1e-5
    assert np.abs(dn32 - model.diffuse_from_normals(l64, N64)).max() <= 1e-6
    assert np.abs(sn32 - model.specular_from_normals(l64, v64, N64)).max() <= 1e-5
    if graze:
        np.testing.assert_allclose(model.diffuse(l, T), math.sin(graze), rtol=1e-9)


def test_diffuse_exponent_follows_the_compensation_setting():
    assert model.diffuse_exponent("AUTO", 9.0, 1, 4) == model.compensation_exponent(1, 4)
    assert model.diffuse_exponent("CUSTOM", 3.5, 1, 4) == 3.5
    assert model.diffuse_exponent("CUSTOM", 0.0, 1, 4) == 1e-6
    assert model.diffuse_exponent("NONE", 3.5, 1, 4) == 1.0
    with pytest.raises(ValueError, match="compensation"):
        model.diffuse_exponent("SOMETIMES", 1.0, 1, 4)
