"""Tests of codim_addon.equations evaluated by the numpy builder: every term against codim_addon.model
at float precision on hypothesis-drawn inputs (surfaces and fibres, every lamp type, perspective
and orthographic views, conditioning, one-sided surfaces, attenuation, compensation), the extremes
MODEL.md names, the lamp mapping against scene_data's documented formulas, the similarity test, and
the bake's kernel shading.shade against the same description."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from codim_addon import equations, model, shading, transforms
from codim_addon.numpy_builder import NumpyBuilder

B = NumpyBuilder()
TOL = 1e-9
unit_floats = st.floats(-1.0, 1.0, allow_nan=False)


@st.composite
def unit_vectors(draw, count):
    v = np.array(draw(st.lists(st.tuples(unit_floats, unit_floats, unit_floats), min_size=count, max_size=count)))
    norm = np.linalg.norm(v, axis=1, keepdims=True)
    assume((norm > 1e-3).all())
    return v / norm


@st.composite
def grazing(draw, count):
    """Unit directions, some within 1e-7 of the frame vector f (or of its normal plane)."""
    f = draw(unit_vectors(count))
    x = draw(unit_vectors(count))
    eps = draw(st.sampled_from([0.0, 1e-7, 1e-3]))
    along = draw(st.booleans())
    if along:  # x nearly along f
        x = f + eps * x
    else:  # x nearly perpendicular to f
        x = x - np.sum(x * f, axis=1, keepdims=True) * f + eps * f
    norm = np.linalg.norm(x, axis=1, keepdims=True)
    assume((norm > 1e-6).all())
    return f, x / norm


def _frame(f, fibre):
    """model.py's frame for one frame vector: the tangent row of a fibre, the normal row of a surface."""
    return f[:, None, :]


# ------------------------------------------------------------------------------------------------
# the terms against model.py


@settings(max_examples=60, deadline=None)
@given(grazing(8), unit_vectors(8), st.booleans(), st.floats(0.05, 60.0))
def test_split_diffuse_and_specular_equal_model(fx, v, fibre, p):
    f, l = fx
    al, lN2, lN = equations.split(B, f, l, fibre)
    av, vN2, vN = equations.split(B, f, v, fibre)
    assert np.allclose(lN, np.sqrt(lN2), rtol=1e-12, atol=1e-15) and np.allclose(
        vN, np.sqrt(vN2), rtol=1e-12, atol=1e-15
    )
    if fibre:
        sin_model = model.diffuse(l, _frame(f, fibre))
        S_model = model.specular(l, v, _frame(f, fibre))
    else:
        sin_model = model.diffuse_from_normals(l, _frame(f, fibre))
        S_model = model.specular_from_normals(l, v, _frame(f, fibre))
    assert np.allclose(np.sqrt(lN2[:, 0]), sin_model, rtol=0, atol=TOL)
    sin_p = equations.diffuse(B, lN2, lN, p)[:, 0]
    # x^p for p < 1 magnifies rounding near 0 (sin within 1e-16 of 0 may differ by (1e-16)^p)
    assert np.allclose(
        sin_p, model.compensated_diffuse(sin_model, p), rtol=1e-9, atol=max(TOL, 10 * 1e-16 ** min(p, 1))
    )
    S = equations.specular_cosine(B, al, lN, av, vN, l, v, fibre)[:, 0]
    assert np.allclose(S, S_model, rtol=0, atol=1e-8)
    assert (S <= 1 + 1e-12).all()


def test_grazing_light_keeps_float32_digits():
    """MODEL.md's numerics: |l_N| of light 1e-4 off a fibre's tangent, in float32, from the explicit
    residual: about 1e-7 relative error, where sqrt(1 - a^2) would lose about half the digits."""
    b = NumpyBuilder(np.float32)
    t = np.array([[0.0, 0.0, 1.0]], np.float32)
    l = np.array([[1e-4, 0.0, 1.0]], np.float64)
    l /= np.linalg.norm(l)
    _, lN2, _ = equations.split(b, t, l.astype(np.float32), True)
    exact = l[0, 0]
    assert abs(math.sqrt(float(lN2[0, 0])) - exact) / exact < 1e-5


@settings(max_examples=60, deadline=None)
@given(
    unit_vectors(6),
    unit_vectors(6),
    unit_vectors(6),
    st.floats(0.0, 10.0),
    st.sampled_from([0.0, 1e-6, 0.02, 0.5, 0.999999]),
)
def test_conditioning_and_attenuation_equal_model(n, l, v, h, rho):
    nl = np.sum(n * l, axis=1, keepdims=True)
    nv = np.sum(n * v, axis=1, keepdims=True)
    assert np.allclose(equations.conditioning(B, nl)[:, 0], model.conditioning(n, l), atol=TOL)
    heights = np.full((6, 1), h)
    att = equations.attenuation(
        B,
        B.mul(heights, equations.log_keep(B, rho)),
        equations.path_factor(B, nl),
        equations.path_factor(B, nv),
    )[:, 0]
    expected = model.attenuation(heights[:, 0], np.abs(nl[:, 0]), np.abs(nv[:, 0]), rho)
    assert np.isfinite(att).all() and ((att >= 0) & (att <= 1)).all()
    assert np.allclose(att, expected, rtol=1e-7, atol=1e-12)


def test_attenuation_extremes_are_finite():
    """h = 0, rho = 0, rho -> 1 and sin -> 0 (light along the surface) give values in [0, 1], never 0 * inf."""
    for h, rho, nl in [(0.0, 0.5, 0.0), (1.0, 0.0, 0.0), (1.0, 1 - 1e-15, 1e-30), (0.0, 0.0, 0.0)]:
        value = equations.attenuation(
            B, h * equations.log_keep(B, rho), equations.path_factor(B, nl), equations.path_factor(B, 1.0)
        )
        assert np.isfinite(value).all() and 0.0 <= np.asarray(value).item() <= 1.0


# ------------------------------------------------------------------------------------------------
# the whole sum against model.py, composed per MODEL.md "Putting it together"

KINDS = st.sampled_from(["POINT", "SUN", "SPOT", "AREA"])


@st.composite
def lamps(draw):
    kind = draw(KINDS)
    matrix = np.eye(4)
    q, _ = np.linalg.qr(np.array(draw(st.lists(unit_floats, min_size=9, max_size=9))).reshape(3, 3) + np.eye(3) * 2)
    matrix[:3, :3] = q
    matrix[:3, 3] = draw(st.tuples(*[st.floats(-5, 5)] * 3))
    colour = draw(st.tuples(*[st.floats(0, 1)] * 3))
    power = draw(st.floats(0, 500))
    size = draw(st.floats(0.05, math.pi))
    blend = draw(st.floats(0, 1))
    return equations.Lamp(equations.LAMP_TYPES[kind], colour, power, matrix, spot_size=size, spot_blend=blend)


def _reference_lamp(lamp, centre, P):
    """scene_data's documented mapping, written from its docstring: (l per point, I)."""
    m = np.asarray(lamp.matrix)
    axis = m[:3, 2] / np.linalg.norm(m[:3, 2])
    rgb = np.asarray(lamp.colour) * lamp.power
    if lamp.kind == equations.SUN:
        return np.broadcast_to(axis, P.shape), rgb
    position = m[:3, 3]
    l = position - P
    l = l / np.linalg.norm(l, axis=1, keepdims=True)
    offset = centre - position
    r = max(np.linalg.norm(offset), equations.MIN_DISTANCE)
    cos_theta = float(-axis @ offset) / r
    if lamp.kind == equations.AREA:
        return l, rgb * max(cos_theta, 0.0) / (math.pi * r * r)
    factor = 1.0 / (4 * math.pi * r * r)
    if lamp.kind == equations.SPOT:
        cos_half = math.cos(lamp.spot_size / 2)
        smooth = (1 - cos_half) * lamp.spot_blend
        x = cos_theta - cos_half
        if x <= 0:
            factor = 0.0
        elif smooth > 0:
            t = x / smooth if x < smooth else 1.0  # (no overflow for a subnormal smooth)
            factor *= t * t * (3 - 2 * t)
    return l, rgb * factor


@settings(max_examples=80, deadline=None)
@given(
    lamps(),
    st.tuples(*[st.floats(-3, 3)] * 3),
)
def test_lamp_mapping_equals_scene_datas_formulas(lamp, centre):
    P = np.random.default_rng(0).normal(size=(5, 3))
    centre = np.asarray(centre)
    offset = centre - np.asarray(lamp.matrix)[:3, 3]
    assume(np.linalg.norm(offset) > 1e-6 and np.min(np.linalg.norm(P - np.asarray(lamp.matrix)[:3, 3], axis=1)) > 1e-3)
    cos_half = math.cos(lamp.spot_size / 2)
    axis = np.asarray(lamp.matrix)[:3, 2]
    cos_theta = float(-axis @ offset) / max(np.linalg.norm(offset), equations.MIN_DISTANCE)
    assume(abs(cos_theta - cos_half) > 1e-9)  # the cone's edge: either side is right
    l, intensity = equations.lamp(
        B, lamp.kind, lamp.colour, lamp.power, lamp.matrix, lamp.axis, lamp.spot_size, lamp.spot_blend, centre, P,
        None,
    )  # fmt: skip
    l_ref, I_ref = _reference_lamp(lamp, centre, P)
    assert np.allclose(np.broadcast_to(l, P.shape), l_ref, atol=1e-12)
    assert np.allclose(np.reshape(intensity, -1), I_ref, rtol=1e-9, atol=1e-12)


def _random_points(seed, N):
    """Points P, unit frame vectors f and root normals n, coat depths h (N, 1), their centre."""
    rng = np.random.default_rng(seed)
    P = rng.normal(size=(N, 3))
    f = rng.normal(size=(N, 3))
    f /= np.linalg.norm(f, axis=1, keepdims=True)
    n = rng.normal(size=(N, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return P, f, n, np.abs(rng.normal(size=(N, 1))), P.mean(axis=0)


def _model_sum(P, f, fibre, v, n, lamps_, mat, self_shadowing, h, rho, centre):
    """MODEL.md's sum composed from model.py's functions (and the documented lamp mapping)."""
    frame = _frame(f, fibre)
    C, Cs = np.asarray(mat["C"]), np.asarray(mat["C_s"])
    rgb = np.tile(mat["k_a"] * C, (len(P), 1))
    for lamp in lamps_:
        l, I = _reference_lamp(lamp, centre, P)
        l = np.ascontiguousarray(l)
        sin = model.diffuse(l, frame) if fibre else model.diffuse_from_normals(l, frame)
        S = model.specular(l, v, frame) if fibre else model.specular_from_normals(l, v, frame)
        w = np.ones(len(P))
        if fibre and mat["Root Normals"]:
            if self_shadowing:
                w = w * model.conditioning(n, l)
            if rho > 0:
                w = w * model.attenuation(
                    h[:, 0], np.abs(np.sum(n * l, axis=1)), np.abs(np.sum(n * v, axis=1)), rho
                )  # fmt: skip
        elif not fibre and self_shadowing:
            w = w * (np.sum(f * l, axis=1) > 0)
        term = mat["k_d"] * C * model.compensated_diffuse(sin, mat["p"])[:, None]
        if mat["k_s"] > 0:
            term = term + mat["k_s"] * Cs * (np.clip(S, 0, 1) ** mat["e"])[:, None]
        rgb = rgb + I * w[:, None] * term
    return np.clip(rgb, 0, 1)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(lamps(), min_size=1, max_size=4),
    st.booleans(),
    st.booleans(),
    st.booleans(),
    st.booleans(),
    st.floats(0.0, 1.0),
    st.sampled_from([1.0, 1.0, 2.0, 4.7635, 7.6737, 0.3]),
    st.sampled_from([0.0, 0.4]),
    st.sampled_from([1.0, 20.0, 500.0]),
    st.sampled_from([0.0, 0.02, 0.9]),
    st.integers(0, 2**31 - 1),
)
def test_the_sum_equals_model(lamps_, fibre, roots, self_shadowing, ortho, k_d, p, k_s, e, rho, seed):
    N = 16
    P, f, n, h, centre = _random_points(seed, N)
    for lamp in lamps_:  # a point at a lamp has no direction to it
        assume(np.min(np.linalg.norm(P - np.asarray(lamp.matrix)[:3, 3], axis=1)) > 1e-3)
    if ortho:
        v = np.broadcast_to(np.array([0.36, 0.48, 0.8]), P.shape)
    else:
        eye = np.array([4.0, -6.0, 5.0])
        v = (eye - P) / np.linalg.norm(eye - P, axis=1, keepdims=True)
    mat = dict(C=(1.0, 0.25, 0.3), k_a=0.1, k_d=k_d, k_s=k_s, e=e, C_s=(1.0, 1.0, 1.0), p=p)
    mat["Root Normals"] = fibre and roots
    got = equations.shade(
        B, P=P, f=f, fibre=fibre, v=v, n=n, h=h, rho=rho, lamps=lamps_, material=mat, to_space=None, centre=centre,
        self_shadowing=self_shadowing,
    )  # fmt: skip
    expected = _model_sum(P, f, fibre, v, n, lamps_, mat, self_shadowing, h, rho, centre)
    assert got.shape == (N, 3) and np.isfinite(got).all()
    assert np.allclose(got, expected, rtol=0, atol=1e-7)


def test_view_inside_the_tangent_space_needs_no_special_case():
    """v along a fibre (|v_N| = 0): S = -l_T . v_T, finite, no division."""
    t = np.array([[0.0, 0.0, 1.0]])
    l = np.array([[0.6, 0.0, 0.8]])
    al, _, lN = equations.split(B, t, l, True)
    av, vN2, vN = equations.split(B, t, t, True)
    S = equations.specular_cosine(B, al, lN, av, vN, l, t, True)
    assert vN2.item() == 0.0 and np.isclose(S.item(), -0.8)


def test_huge_exponents_stay_finite():
    x = np.array([[0.0], [1e-20], [0.5], [1.0]])
    for p in (1e-3, 1.0, 1e3, 1e6):
        value = equations.diffuse(B, x, B.sqrt(x), p)
        assert np.isfinite(value).all() and (value >= 0).all() and (value <= 1).all()
    assert np.isfinite(equations.highlight(B, np.array([-1.0, 0.0, 1.0]), 1e6)).all()


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(0.0, 1.0), min_size=1, max_size=16),
    st.one_of(st.integers(0, 2**equations.WHOLE_BITS + 3).map(float), st.floats(0.0, 2e3)),
)
def test_power_equals_numpys_whole_or_not(x, e):
    """x^e by squaring (whole e) or Power: numpy's power within float32 rounding, in float32."""
    x = np.array(x, np.float32)[:, None]
    value = equations.power(NumpyBuilder(np.float32), x, np.float32(e))
    expected = np.power(x.astype(np.float64), np.float64(np.float32(e)))
    # each squaring doubles the relative error of the one before: about 2 e float32 roundings
    assert np.allclose(value, expected, rtol=4 * max(e, 1.0) * 2**-24, atol=1e-30)


def test_power_squares_only_whole_exponents_below_the_bound():
    """The squaring branch is taken for whole e in [0, 2^WHOLE_BITS), Power otherwise (here a
    Power that gives NaN shows which branch was taken)."""

    class NoPower(NumpyBuilder):
        def power(self, a, b):
            return np.full(np.broadcast_shapes(np.shape(a), np.shape(b)), np.nan)

    x = np.array([[0.3], [0.9]])
    for e in (20.0, 1.0, 0.0, 7.0, 1023.0):
        assert np.allclose(equations.power(NoPower(), x, e), x**e, rtol=1e-12), e
    for e in (1024.0, 2.5, 1e4, -2.0, 1023.5, 7.7, 15.6):
        assert np.isnan(equations.power(NoPower(), x, e)).all(), e


def test_default_lamp_is_the_documented_light():
    l, intensity = equations.lamp(B, *_lamp_args(equations.default_lamp(None)), np.zeros(3), np.zeros(3), None)
    assert np.allclose(l, np.array([-1.0, -1.0, 1.0]) / math.sqrt(3)) and np.allclose(intensity, 1.0)
    camera = np.eye(4)
    camera[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]  # turned a quarter about Z
    l, _ = equations.lamp(B, *_lamp_args(equations.default_lamp(camera)), np.zeros(3), np.zeros(3), None)
    assert np.allclose(l, camera[:3, :3] @ np.array(equations.DEFAULT_CAMERA_AXIS))


def _lamp_args(lamp):
    return lamp.kind, lamp.colour, lamp.power, lamp.matrix, lamp.axis, lamp.spot_size, lamp.spot_blend


# ------------------------------------------------------------------------------------------------
# the space


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=9, max_size=9), st.floats(1e-4, 1e4), st.booleans(), st.booleans())
def test_similarity_finds_exactly_the_scaled_rotations(values, s, mirror, shear):
    q, _ = np.linalg.qr(np.array(values).reshape(3, 3) + 4 * np.eye(3))
    if mirror:
        q = q @ np.diag([1, 1, -1])
    linear = s * q
    if shear:
        linear = linear @ np.array([[1.0, 0.1, 0], [0, 1, 0], [0, 0, 1]])
    similar, scale = equations.similarity(B, *linear.T)
    assert bool(similar) == (not shear)
    if not shear:
        assert np.isclose(np.asarray(scale).item(), s, rtol=1e-12)
    assert (transforms.similarity_scale(linear) is None) == shear


# ------------------------------------------------------------------------------------------------
# the bake's kernel against the description


@settings(max_examples=40, deadline=None)
@given(
    st.lists(lamps(), min_size=1, max_size=3),
    st.booleans(),
    st.booleans(),
    st.booleans(),
    st.sampled_from([1.0, 2.0, 4.7635]),
    st.sampled_from([0.0, 0.5]),
    st.sampled_from([0.0, 0.3]),
    st.integers(0, 2**31 - 1),
)
def test_shading_shade_equals_the_description(lamps_, fibre, self_shadowing, ortho, p, k_s, rho, seed):
    P, f, n, h, centre = _random_points(seed, 64)
    for lamp in lamps_:
        assume(np.min(np.linalg.norm(P - np.asarray(lamp.matrix)[:3, 3], axis=1)) > 1e-3)
    view = dict(view=(0.36, 0.48, 0.8)) if ortho else dict(eye=(4.0, -6.0, 5.0))
    v = np.array(view["view"]) if ortho else (np.array(view["eye"]) - P)
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    mat = dict(C=(1.0, 0.25, 0.3), k_a=0.1, k_d=0.8, k_s=k_s, e=12.0, C_s=(1.0, 1.0, 1.0), p=p)
    mat["Root Normals"] = fibre
    got = equations.shade(
        B, P=P, f=f, fibre=fibre, v=np.broadcast_to(v, P.shape), n=n, h=h, rho=rho, lamps=lamps_, material=mat,
        to_space=None, centre=centre, self_shadowing=self_shadowing,
    )  # fmt: skip
    lights = []
    for lamp in lamps_:
        l, I = equations.lamp(B, *_lamp_args(lamp), centre, P[:1], None)
        I = tuple(float(c) for c in np.reshape(I, -1))
        if lamp.kind == equations.SUN:
            lights.append(shading.Light(color=I, direction=tuple(np.reshape(l, -1))))
        else:
            lights.append(shading.Light(color=I, position=tuple(np.asarray(lamp.matrix)[:3, 3])))
    material = shading.Material(color=mat["C"], k_ambient=0.1, k_diffuse=0.8, k_specular=k_s, shininess=12.0)
    baked = shading.shade(
        P, f, material, lights, frame_is_normal=not fibre, exponent=p, surface_normal=n if fibre else f,
        condition=self_shadowing, one_sided=self_shadowing and not fibre, height=h[:, 0] if fibre else None,
        density=rho if fibre else 0.0, **view,
    )  # fmt: skip
    assert np.allclose(baked[:, :3], got, rtol=0, atol=1e-9)


def test_a_description_names_its_groups_inputs():
    """Every input a Group's function reads is declared (the node builder makes a socket of each)."""
    for group in (equations.SPLIT, equations.LAMP_TERM):
        names = [name for name, _kind, _default in group.inputs]
        assert len(set(names)) == len(names)
        values = {name: (default if default is not None else None) for name, kind, default in group.inputs}
        values = {k: (np.array(v, float) if isinstance(v, tuple) else v) for k, v in values.items()}
        out = group.function(B, **values)
        assert set(out) == {name for name, _kind, _default in group.outputs}
        with pytest.raises(KeyError):
            group.function(B, **{k: v for k, v in list(values.items())[1:]})


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), scale=st.sampled_from([1e-6, 1.0, 1e3]))
def test_fold_is_the_engines(seed, scale):
    """The description's fold test (eq. 6b) flags what ``frames.outward_normals`` flags, its c the same."""
    from codim_addon import frames

    rng = np.random.default_rng(seed)
    t = rng.normal(size=(64, 2, 3)) * scale
    t[::4, 1] = t[::4, 0] * rng.normal()  # parallel
    t[1::4, 1] *= 1e-6  # one tangent rounding-small
    t[2::8, 1] += 1e-3 * scale * rng.normal(size=3)  # near the threshold, either side
    c, _, fold = equations.fold(B, t[:, 0], t[:, 1])
    _, expected = frames.outward_normals(t, np.zeros((64, 3)))
    np.testing.assert_array_equal(np.asarray(fold).reshape(-1), expected)
    np.testing.assert_allclose(c, np.cross(t[:, 0], t[:, 1]))
    assert expected.any() and not expected.all()


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), flip=st.floats(0.0, 1.0), scale=st.sampled_from([1e-3, 1.0, 1e3]))
def test_outward_is_the_engines(seed, flip, scale):
    """The description's outward side of a surface (eq. 6b, what live shading turns its normals by)
    is ``frames.outward_normals``' (the bake's): every branch drawn (m clear on either side, m
    unclear so the majority decides, folds, zero m), the majority either way."""
    from codim_addon import frames

    rng = np.random.default_rng(seed)
    t = rng.normal(size=(96, 2, 3)) * scale
    t[::6, 1] = t[::6, 0] * rng.normal()  # folds
    c = np.cross(t[:, 0], t[:, 1])
    c /= np.maximum(np.linalg.norm(c, axis=1, keepdims=True), 1e-300)
    side = np.where(rng.random(96) < flip, -1.0, 1.0)[:, None]
    m = side * c + rng.normal(size=(96, 3)) * rng.choice([0.1, 3.0], size=(96, 1))  # clear or not
    m /= np.linalg.norm(m, axis=1, keepdims=True)
    m[5::17] = 0.0  # no winding normal
    got = equations.outward(B, t[:, 0], t[:, 1], m, lambda values: np.sum(values))
    expected, fold = frames.outward_normals(t, m)
    np.testing.assert_allclose(got, expected, atol=1e-12)
    agree = np.abs(np.einsum("ij,ij->i", c, m))[~fold]
    assert fold.any() and (agree >= frames.CLEAR).any() and (agree < frames.CLEAR).any()


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_coat_depth_is_the_engines(seed):
    """The description's coat depth (eq. 8, what live shading samples for hair on a surface) is
    ``fur.indexed_roots``' (the bake's): the tip's height above each point along its root normal,
    never negative (strands that bend below their root included)."""
    from codim_addon import fur

    rng = np.random.default_rng(seed)
    counts = rng.integers(1, 6, size=12)
    points = rng.normal(size=(int(counts.sum()), 3))
    corners = rng.normal(size=(12, 3, 3))
    weights = rng.dirichlet(np.ones(3), size=12)
    normal, depth, _ = fur.indexed_roots(points, counts, corners, weights)
    tips = np.repeat(points[np.cumsum(counts) - 1], counts, axis=0)
    got = equations.coat_depth(B, tips, points, normal)
    np.testing.assert_allclose(np.asarray(got).reshape(-1), depth, atol=1e-12)
    assert (depth == 0).any() and (depth > 0).any()
