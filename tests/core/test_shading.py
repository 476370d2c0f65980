"""Tests of codim_addon.shading: the plan, the shading sum against codim_addon.model, chunking and
threads, dtypes, positional lights and eyes, conditioning, fur attenuation, errors and extremes."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from codim_addon import model, shading
from codim_addon.shading import Light, Material


def frames(rng, n, k, size):
    Q, _ = np.linalg.qr(rng.normal(size=(size, n, n)))
    Q = np.swapaxes(Q, -1, -2)
    return Q[:, :k, :], Q[:, k:, :]


def unit(rng, n, size=None):
    x = rng.normal(size=(n,) if size is None else (size, n))
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


def reference(
    points, T, mat, lights, *, p=1.0, view=None, eye=None, nrm=None, condition=False, height=None, density=0.0
):
    """The MODEL.md sum written directly with codim_addon.model, float64, no chunks."""
    C, Cs = np.asarray(mat.color), np.asarray(mat.specular_color)
    rgb = np.tile(mat.k_ambient * C, (len(points), 1))
    if eye is not None:
        v = np.asarray(eye) - points
        v = v / np.linalg.norm(v, axis=1, keepdims=True)
    else:
        v = np.asarray(view) / np.linalg.norm(view) if view is not None else None
    for li in lights:
        if li.positional:
            l = np.asarray(li.position) - points
            l = l / np.linalg.norm(l, axis=1, keepdims=True)
        else:
            l = np.broadcast_to(np.asarray(li.direction), points.shape)
        w = np.ones(len(points))
        if condition:
            w = w * model.conditioning(nrm, l)
        if height is not None and density > 0:
            vv = np.broadcast_to(v, points.shape)
            w = w * model.attenuation(
                height, np.abs(np.einsum("mi,mi->m", nrm, l)), np.abs(np.einsum("mi,mi->m", nrm, vv)), density
            )
        term = mat.k_diffuse * C * model.diffuse(l, T)[:, None] ** p
        if mat.k_specular > 0:
            S = np.clip(model.specular(l, np.broadcast_to(v, points.shape), T), 0, 1)
            term = term + mat.k_specular * Cs * (S**mat.shininess)[:, None]
        rgb = rgb + np.asarray(li.color) * w[:, None] * term
    return np.clip(rgb, 0, 1)


def scene(rng, N, n, k, dtype=np.float64):
    T, Nf = frames(rng, n, k, N)
    pts = rng.normal(size=(N, n))
    nrm = unit(rng, n, N)
    return pts.astype(dtype), T.astype(dtype), Nf.astype(dtype), nrm.astype(dtype)


# ----------------------------------------------------------------------------- plan


def test_plan_terms():
    L = [Light(direction=(0, 0, 1))]
    p = shading.plan(Material(), L, k=1, n=3)
    assert p.terms == ("ambient", "diffuse")
    assert not p.specular and not p.compensation and not p.attenuation and not p.needs_view
    p = shading.plan(Material(k_specular=0.5), L, k=1, n=3, exponent=4.76, view=(0, 0, 1), condition=True, fur=True)
    assert p.terms == ("ambient", "diffuse", "compensation", "specular", "condition", "attenuation")
    assert p.needs_view and not p.per_point_view
    p = shading.plan(Material(k_specular=0.5), L, k=1, n=3, eye=(0, 0, 5))
    assert p.per_point_view and not p.per_point_light
    # k_s > 0 but black specular colour: no specular work
    assert not shading.plan(Material(k_specular=0.5, specular_color=(0, 0, 0)), L, k=1, n=3).specular
    # no lights (or black lights): ambient only, nothing else is evaluated
    p = shading.plan(
        Material(k_specular=1.0), [Light(color=(0, 0, 0), direction=(0, 0, 1))], k=2, n=3, condition=True, fur=True
    )
    assert p.terms == ("ambient",)
    assert shading.plan(Material(), [Light(position=(0, 0, 3))], k=2, n=3).per_point_light


def test_plan_view_requirements():
    L = [Light(direction=(0, 0, 1))]
    with pytest.raises(ValueError, match="specular needs a view"):
        shading.plan(Material(k_specular=0.5), L, k=1, n=3)
    with pytest.raises(ValueError, match="attenuation needs a view"):
        shading.plan(Material(), L, k=1, n=3, fur=True)
    with pytest.raises(ValueError, match="not both"):
        shading.plan(Material(), L, k=1, n=3, view=(0, 0, 1), eye=(0, 0, 3))
    with pytest.raises(ValueError, match="dimension"):
        shading.plan(Material(), [Light(direction=(0, 0, 0, 1))], k=1, n=3)
    with pytest.raises(ValueError, match="1 <= k < n"):
        shading.plan(Material(), L, k=3, n=3)


def test_diffuse_only_needs_no_view_and_ignores_unused_inputs():
    rng = np.random.default_rng(0)
    pts, T, _, _ = scene(rng, 100, 3, 1)
    pts[5] = np.nan  # points are not used by directional diffuse
    out = shading.shade(pts, T, Material(), [Light(direction=(1, 1, 1))])
    ref = reference(np.zeros((100, 3)), T, Material(), [Light(direction=(1, 1, 1))])
    np.testing.assert_allclose(out[:, :3], ref, atol=1e-12)
    assert (out[:, 3] == 1).all()


def test_material_and_light_validation():
    with pytest.raises(ValueError, match="exactly one"):
        Light()
    with pytest.raises(ValueError, match="exactly one"):
        Light(direction=(0, 0, 1), position=(0, 0, 1))
    with pytest.raises(ValueError, match="non-zero"):
        Light(direction=(0, 0, 0))
    with pytest.raises(ValueError, match="k_diffuse"):
        Material(k_diffuse=-1)
    with pytest.raises(ValueError, match="color"):
        Material(color=(1, 1))
    with pytest.raises(ValueError, match="shininess"):
        Material(shininess=float("inf"))
    assert Light(direction=(0, 0, 2)).direction == (0.0, 0.0, 1.0)


# ----------------------------------------------------------------------------- the sum


@pytest.mark.parametrize("n,k", [(3, 1), (3, 2), (4, 1), (4, 2), (5, 3), (8, 7)])
@pytest.mark.parametrize("normal_frame", [False, True])
def test_shade_matches_reference(n, k, normal_frame):
    rng = np.random.default_rng(n * 10 + k)
    N = 3000
    pts, T, Nf, nrm = scene(rng, N, n, k)
    mat = Material(color=(1.0, 0.25, 0.3), k_ambient=0.1, k_diffuse=0.5, k_specular=0.4, shininess=12.0)
    lights = [
        Light(color=(0.6, 0.5, 0.4), direction=unit(rng, n)),
        Light(color=(0.3, 0.3, 0.5), position=3 * unit(rng, n)),
    ]
    eye = 5 * unit(rng, n)
    p = model.compensation_exponent(k, n)
    h = rng.uniform(0, 0.3, N)
    out = shading.shade(
        pts,
        Nf if normal_frame else T,
        mat,
        lights,
        frame_is_normal=normal_frame,
        exponent=p,
        eye=eye,
        surface_normal=nrm,
        condition=True,
        height=h,
        density=0.3,
        chunk_size=512,
    )
    ref = reference(pts, T, mat, lights, p=p, eye=eye, nrm=nrm, condition=True, height=h, density=0.3)
    np.testing.assert_allclose(out[:, :3], ref, atol=1e-10)
    assert (out[:, 3] == 1).all()


def test_ambient_only_when_conditioned_and_surface_faces_away():
    rng = np.random.default_rng(1)
    N = 200
    pts, T, _, _ = scene(rng, N, 3, 1)
    l = np.array([0.0, 0.0, 1.0])
    nrm = np.tile(-l, (N, 1))
    mat = Material(color=(0.5, 0.6, 0.7), k_ambient=0.2, k_specular=1.0)
    out = shading.shade(pts, T, mat, [Light(direction=l)], view=(0, 0.6, 0.8), surface_normal=nrm, condition=True)
    np.testing.assert_allclose(out, np.tile([0.1, 0.12, 0.14, 1.0], (N, 1)), atol=1e-15)
    lit = shading.shade(pts, T, mat, [Light(direction=l)], view=(0, 0.6, 0.8), surface_normal=-nrm, condition=True)
    assert (lit[:, :3] > out[:, :3]).any(axis=1).mean() > 0.9


def test_two_lights_add():
    rng = np.random.default_rng(2)
    pts, T, _, _ = scene(rng, 500, 4, 2)
    mat = Material(k_ambient=0.0, k_diffuse=0.3, k_specular=0.2, shininess=5.0)
    L1 = Light(color=(0.4, 0.3, 0.2), direction=unit(rng, 4))
    L2 = Light(color=(0.1, 0.3, 0.4), position=unit(rng, 4) * 4)
    kw = dict(eye=(0, 0, 0, 6.0))
    a = shading.shade(pts, T, mat, [L1], **kw)
    b = shading.shade(pts, T, mat, [L2], **kw)
    ab = shading.shade(pts, T, mat, [L1, L2], **kw)
    np.testing.assert_allclose(ab[:, :3], a[:, :3] + b[:, :3], atol=1e-12)


def test_fur_attenuation_root_darker_than_tip():
    N = 100
    t = np.tile([0.0, 0.0, 1.0], (N, 1))[:, None, :]  # fibres standing on a z-up surface
    nrm = np.tile([0.0, 0.0, 1.0], (N, 1))
    pts = np.zeros((N, 3))
    pts[:, 2] = np.linspace(0, 1, N)  # root at y=0, tip at H=1
    h = 1.0 - pts[:, 2]
    mat = Material(k_ambient=0.05, k_diffuse=0.5)
    L = [Light(direction=(0.6, 0.0, 0.8))]
    kw = dict(view=(0.0, 0.6, 0.8), surface_normal=nrm, condition=True, height=h)
    out = shading.shade(pts, t, mat, L, density=0.3, **kw)[:, 0]
    assert np.all(np.diff(out) > 0)  # brighter toward the tip
    tip_ref = 0.05 + 0.5 * 0.8 * 0.6  # conditioned only: cond = n.l = 0.8, sin(alpha) = 0.6
    assert out[-1] == pytest.approx(tip_ref)
    assert out[0] == pytest.approx(0.05 + 0.5 * 0.8 * 0.6 * 0.7 ** (1 / 0.8 + 1 / 0.8))
    flat = shading.shade(pts, t, mat, L, density=0.0, **kw)[:, 0]
    np.testing.assert_allclose(flat, tip_ref)


# ----------------------------------------------------------------------------- chunks, threads, dtypes


def test_chunked_equals_unchunked_and_progress():
    rng = np.random.default_rng(3)
    N = 10_001
    pts, T, _, nrm = scene(rng, N, 3, 1)
    mat = Material(k_specular=0.3, shininess=30)
    L = [Light(direction=(1, 2, 3)), Light(position=(0, 0, 4))]
    kw = dict(eye=(3.0, 2.0, 1.0), surface_normal=nrm, condition=True, height=rng.uniform(0, 1, N), density=0.1)
    full = shading.shade(pts, T, mat, L, chunk_size=N, threads=1, **kw)
    for cs, th in [(1000, 1), (1000, 2), (7, 2), (4096, 2), (N + 5, 2)]:
        calls = []
        out = np.empty((N, 4))
        res = shading.shade(
            pts,
            T,
            mat,
            L,
            chunk_size=cs,
            threads=th,
            out=out,
            progress=lambda d, t, calls=calls: calls.append((d, t)),
            **kw,
        )
        assert res is out
        np.testing.assert_array_equal(out, full)
        assert calls[-1] == (N, N) and len(calls) == -(-N // cs)
        assert all(a[0] < b[0] for a, b in zip(calls, calls[1:]))


def test_float32_close_to_float64_and_keeps_dtype():
    rng = np.random.default_rng(4)
    pts, T, _, nrm = scene(rng, 5000, 3, 1, np.float32)
    mat = Material(k_specular=0.3, shininess=20)
    L = [Light(direction=(1, 2, 3))]
    kw = dict(
        eye=(3.0, 2.0, 1.0), surface_normal=nrm, condition=True, height=np.full(5000, 0.1, np.float32), density=0.05
    )
    o32 = shading.shade(pts, T, mat, L, **kw)
    assert o32.dtype == np.float32
    kw64 = dict(kw, surface_normal=nrm.astype(np.float64), height=kw["height"].astype(np.float64))
    o64 = shading.shade(pts.astype(np.float64), T.astype(np.float64), mat, L, **kw64)
    assert o64.dtype == np.float64
    assert np.abs(o32 - o64).max() < 2e-5


def test_positional_light_and_eye_are_per_point():
    # one fibre along x; a point light straight above point 0 lights it fully and point 1 less
    pts = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    t = np.tile([1.0, 0.0, 0.0], (2, 1))[:, None, :]
    mat = Material(k_ambient=0.0, k_diffuse=1.0)
    out = shading.shade(pts, t, mat, [Light(position=(0.0, 0.0, 4.0))])
    assert out[0, 0] == pytest.approx(1.0)
    assert out[1, 0] == pytest.approx(4 / 5)  # l = (-3, 0, 4)/5: sin = 0.8
    # per-point eye: eye above point 0 sees the mirror highlight of a light above point 0 only
    mat = Material(k_ambient=0.0, k_diffuse=0.0, k_specular=1.0, shininess=1.0)
    out = shading.shade(pts, t, mat, [Light(position=(0.0, 0.0, 4.0))], eye=(0.0, 0.0, 8.0))
    assert out[0, 0] == pytest.approx(1.0)
    v1 = np.array([-3.0, 0, 8]) / math.sqrt(73)
    l1 = np.array([-3.0, 0, 4]) / 5
    assert out[1, 0] == pytest.approx(max(0.0, 0.8 * math.sqrt(1 - v1[0] ** 2) - l1[0] * v1[0]))


# ----------------------------------------------------------------------------- errors


def test_shade_bad_input():
    rng = np.random.default_rng(5)
    pts, T, _, nrm = scene(rng, 50, 3, 1)
    L = [Light(direction=(0, 0, 1))]
    m = Material()
    cases = [
        (lambda: shading.shade(pts[:40], T, m, L), "frame must have shape"),
        (lambda: shading.shade(pts, T[:, :, :2], m, L), "frame must have shape"),
        (lambda: shading.shade(pts, np.zeros((50, 3, 3)), m, L), "rows < n"),
        (lambda: shading.shade(pts[:, 0], T, m, L), "points must have shape"),
        (lambda: shading.shade(pts, T, m, L, condition=True), "surface_normal"),
        (lambda: shading.shade(pts, T, m, L, condition=True, surface_normal=nrm[:10]), "surface_normal"),
        (
            lambda: shading.shade(pts, T, m, L, surface_normal=nrm, height=np.ones(50), density=1.0, view=(0, 0, 1)),
            "density",
        ),
        (
            lambda: shading.shade(pts, T, m, L, surface_normal=nrm, height=-np.ones(50), density=0.1, view=(0, 0, 1)),
            "height must be >= 0",
        ),
        (
            lambda: shading.shade(pts, T, m, L, surface_normal=nrm, height=np.ones(3), density=0.1, view=(0, 0, 1)),
            "height must have shape",
        ),
        (lambda: shading.shade(pts, T, m, L, out=np.empty((50, 4), np.float32)), "out must be"),
        (lambda: shading.shade(pts, T, m, L, exponent=0.0), "exponent"),
        (lambda: shading.shade(pts, T, m, L, chunk_size=0), "chunk_size"),
        (lambda: shading.shade(pts, T, m, L, view=(0, 0, 1, 0)), "view"),
        (lambda: shading.shade(pts, np.where(np.arange(50)[:, None, None] == 7, np.nan, T), m, L), "frame"),
        (
            lambda: shading.shade(
                np.where(np.arange(50)[:, None] == 9, np.inf, pts), T, Material(k_specular=1.0), L, eye=(0, 0, 5)
            ),
            "points",
        ),
        (
            lambda: shading.shade(pts, T, m, L, surface_normal=np.full((50, 3), np.nan), condition=True),
            "surface_normal",
        ),
    ]
    for call, match in cases:
        with pytest.raises(ValueError, match=match):
            call()


# ----------------------------------------------------------------------------- extremes


@st.composite
def extreme_scenes(draw):
    n = draw(st.integers(2, 16))
    k = draw(st.sampled_from([1, n - 1]))
    seed = draw(st.integers(0, 2**31 - 1))
    scale = draw(st.sampled_from([1e-6, 1.0, 1e6]))
    shininess = draw(st.sampled_from([0.0, 1.0, 20.0, 1e4]))
    p = draw(st.sampled_from([1.0, 2.0, 50.0]))
    rho = draw(st.sampled_from([0.0, 0.5, 1 - 1e-12]))
    graze = draw(st.sampled_from([1e-6, 1e-3, None]))
    return n, k, seed, scale, shininess, p, rho, graze


@settings(max_examples=40, deadline=None)
@given(extreme_scenes())
def test_shade_extremes_finite_and_bounded(case):
    n, k, seed, scale, shininess, p, rho, graze = case
    rng = np.random.default_rng(seed)
    N = 300
    T, Nf = frames(rng, n, k, N)
    pts = rng.uniform(-1, 1, (N, n)) * scale
    nrm = unit(rng, n, N)
    h = rng.uniform(0, 1, N) * scale
    h[::3] = 0.0  # zero fur height at some points
    if graze is not None:  # light at `graze` rad to every point's tangent space (shared direction)
        T[:, 0] = unit(rng, n)
        T, _ = np.linalg.qr(np.swapaxes(T, 1, 2))
        T = np.swapaxes(T, 1, 2)[:, :k]
        tdir, ndir = T[0, 0], None
        ndir = unit(rng, n)
        ndir -= (T[0] @ ndir) @ T[0]
        ndir /= np.linalg.norm(ndir)
        ldir = math.cos(graze) * tdir + math.sin(graze) * ndir
        T[:] = T[0]
    else:
        ldir = unit(rng, n)
    eye = T[0, 0] * scale * 3  # eye along a tangent direction: view (nearly) inside the tangent space
    mat = Material(k_ambient=0.1, k_diffuse=0.9, k_specular=0.5, shininess=shininess)
    L = [Light(direction=ldir), Light(position=unit(rng, n) * scale * 2)]
    outs = {}
    for dt in (np.float64, np.float32):
        outs[dt] = shading.shade(
            pts.astype(dt),
            T.astype(dt),
            mat,
            L,
            exponent=p,
            eye=eye,
            surface_normal=nrm,
            condition=True,
            height=h,
            density=rho,
            chunk_size=128,
        )
        o = outs[dt]
        assert o.dtype == dt
        assert np.isfinite(o).all()
        assert (o >= 0).all() and (o <= 1).all() and (o[:, 3] == 1).all()
        assert (o[:, :3] >= 0.1 - 1e-6).all()  # never below ambient


# ----------------------------------------------------------------------------- the fur case's input paths


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("scale", [1e-6, 1.0, 1e6])
def test_eye_with_directional_lights_matches_reference(dtype, scale):
    # per-point view without a positional light: eye - p is taken straight from the (N, n) points
    rng = np.random.default_rng(7)
    N = 2000
    pts, T, _, nrm = scene(rng, N, 3, 1)
    pts *= scale
    h = rng.uniform(0, 0.3, N) * scale
    mat = Material(color=(1.0, 0.8, 0.6), k_ambient=0.1, k_diffuse=0.9, k_specular=0.1, shininess=20.0)
    L = [Light(direction=(0.3, 0.5, 0.8)), Light(color=(0.2, 0.3, 0.1), direction=(-1.0, 0.2, 0.1))]
    eye = np.array([6.0, -4.0, 5.0]) * scale
    kw = dict(eye=eye, surface_normal=nrm.astype(dtype), condition=True, height=h.astype(dtype), density=0.02)
    out = shading.shade(pts.astype(dtype), T.astype(dtype), mat, L, chunk_size=300, **kw)
    p64, T64 = pts.astype(dtype).astype(np.float64), T.astype(dtype).astype(np.float64)
    ref = reference(
        p64,
        T64,
        mat,
        L,
        eye=eye,
        nrm=nrm.astype(dtype).astype(np.float64),
        condition=True,
        height=h.astype(dtype).astype(np.float64),
        density=0.02,
    )
    np.testing.assert_allclose(out[:, :3], ref, atol=1e-10 if dtype == np.float64 else 2e-5)


def test_height_of_another_dtype_is_cast_then_checked():
    rng = np.random.default_rng(8)
    N = 500
    pts, T, _, nrm = scene(rng, N, 3, 1, np.float32)
    h64 = rng.uniform(0, 0.3, N)
    mat = Material(k_specular=0.2)
    kw = dict(view=(0.0, 0.6, 0.8), surface_normal=nrm, condition=True, density=0.1)
    a = shading.shade(pts, T, mat, [Light(direction=(1, 2, 3))], height=h64, **kw)
    b = shading.shade(pts, T, mat, [Light(direction=(1, 2, 3))], height=h64.astype(np.float32), **kw)
    np.testing.assert_array_equal(a, b)
    bad = h64.copy()
    bad[17] = 1e39  # finite in float64, inf once cast to float32
    with pytest.raises(ValueError, match="height contains non-finite"):
        shading.shade(pts, T, mat, [Light(direction=(1, 2, 3))], height=bad, **kw)
    bad[17] = -1e-3
    with pytest.raises(ValueError, match="height must be >= 0"):
        shading.shade(pts, T, mat, [Light(direction=(1, 2, 3))], height=bad.astype(np.float32), **kw)
    bad[17] = np.nan
    with pytest.raises(ValueError, match="height contains non-finite"):
        shading.shade(pts, T, mat, [Light(direction=(1, 2, 3))], height=bad.astype(np.float32), **kw)


def test_one_sided_surface_is_lit_by_clamp_of_n_dot_l_on_its_outward_side_only():
    """A surface of codimension 1 conditioned by its own normal (Illustration 2 B): the diffuse
    term is clamp(n . l), not clamp(n . l) |n . l|, and its far side gets ambient only."""
    rng = np.random.default_rng(11)
    normal = rng.normal(size=(500, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    points = 2.0 * normal
    light = np.array([0.3, -0.4, 0.866])
    material = shading.Material(color=(1.0, 1.0, 1.0), k_ambient=0.1, k_diffuse=0.5, k_specular=0.3, shininess=10.0)
    kw = dict(frame_is_normal=True, surface_normal=normal, condition=True, eye=(0.0, 0.0, 10.0))
    one = shading.shade(points, normal[:, None, :], material, [shading.Light(direction=light)], one_sided=True, **kw)
    two = shading.shade(points, normal[:, None, :], material, [shading.Light(direction=light)], **kw)
    plain = shading.shade(
        points,
        normal[:, None, :],
        material,
        [shading.Light(direction=light)],
        frame_is_normal=True,
        eye=(0.0, 0.0, 10.0),
    )
    nl = normal @ (light / np.linalg.norm(light))
    back = nl <= 0
    np.testing.assert_allclose(one[back, :3], 0.1, atol=1e-12)
    np.testing.assert_allclose(one[~back], plain[~back], atol=1e-12)  # the lit side: the plain model
    np.testing.assert_allclose(two[~back, :3], 0.1 + (plain[~back, :3] - 0.1) * nl[~back, None], atol=1e-12)
    assert shading.plan(
        material, [shading.Light(direction=light)], k=2, n=3, eye=(0, 0, 10), condition=True, one_sided=True
    ).one_sided
    assert not shading.plan(
        material, [shading.Light(direction=light)], k=2, n=3, eye=(0, 0, 10), one_sided=True
    ).one_sided  # one_sided refines conditioning only
