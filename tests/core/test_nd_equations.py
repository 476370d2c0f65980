"""Tests of codim_addon.nd_equations evaluated by the numpy builder, against the engine it describes
for the live View modifier: the rotation against projection.rotation_matrix, the projection (points,
pushed-forward tangents, the mask of points at or behind an eye) against projection.project, the
frame against frames.tangent_frame, the view directions against projection.view_directions, and
the n-space sum against shading.shade (the bake's kernel) for any k < n <= 8, perspective and
orthographic, compensated, with specular; the extremes: grazing light, huge exponents, a zero light,
points behind the eye, and Blender's float32."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from codim_addon import equations, frames, model, nd_equations, projection, shading
from codim_addon.numpy_builder import NumpyBuilder

B = NumpyBuilder()
MATERIAL = dict(color=(1.0, 0.25, 0.3), k_ambient=0.1, k_diffuse=0.5, specular_color=(0.9, 1.0, 0.8))


def columns(a):
    """(N, n) -> n scalars (N, 1): an n-D vector as the description takes it."""
    return [a[:, i : i + 1] for i in range(a.shape[1])]


def stack(scalars, count=None):
    """n scalars (per point (N, 1) or single values) -> (N, n)."""
    arrays = [np.asarray(c, dtype=np.float64).reshape(-1, 1) for c in scalars]
    count = count or max(len(a) for a in arrays)
    return np.hstack([np.broadcast_to(a, (count, 1)) for a in arrays])


@st.composite
def scenes(draw, max_n=8):
    n = draw(st.integers(4, max_n))
    k = draw(st.integers(1, min(3, n - 1)))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    count = 40
    points = rng.normal(size=(count, n)) * draw(st.sampled_from([0.1, 0.5, 1.0]))
    derivatives = rng.normal(size=(count, k, n))
    angles = rng.uniform(-np.pi, np.pi, size=n * (n - 1) // 2) * draw(st.sampled_from([0.0, 1.0]))
    return n, k, points, derivatives, angles, rng


def _reference_view(n, points, derivatives, angles, ortho, d):
    R = projection.rotation_matrix(n, angles)
    rotated, rotated_t = projection.rotate(points, R), projection.rotate(derivatives, R)
    mode = "ORTHOGRAPHIC" if ortho else "PERSPECTIVE"
    return rotated, rotated_t, projection.project(rotated, rotated_t, mode=mode, distance=d)


@settings(max_examples=60, deadline=None)
@given(scenes(), st.booleans(), st.sampled_from([2.0, 4.0, 10.0]))
def test_the_view_equals_the_engines_rotation_and_projection(scene, ortho, d):
    n, k, points, derivatives, angles, _ = scene
    rotated, rotated_t, reference = _reference_view(n, points, derivatives, angles, ortho, d)
    rx, rd, point, tangents, behind = nd_equations.view(
        B, x=columns(points), derivatives=[columns(derivatives[:, j]) for j in range(k)], angles=list(angles),
        orthographic=ortho, d=d,
    )  # fmt: skip
    np.testing.assert_allclose(stack(rx), rotated, atol=1e-12)
    np.testing.assert_allclose(np.stack([stack(t) for t in rd], axis=1), rotated_t, atol=1e-12)
    np.testing.assert_allclose(stack(point), reference.points, atol=1e-9)
    np.testing.assert_allclose(np.stack([stack(t) for t in tangents], axis=1), reference.tangents, atol=1e-9, rtol=1e-9)
    flagged = np.zeros(len(points), dtype=bool) if behind is False else np.asarray(behind).reshape(-1)
    np.testing.assert_array_equal(flagged, reference.behind)


def test_points_at_or_behind_an_eye_are_flagged_and_zero_never_nan():
    n, d = 5, 2.0
    points = np.array([[0.1, 0.2, 0.3, 0.0, 0.5], [0.1, 0.2, 0.3, 0.0, 2.0], [0.1, 0.2, 0.3, 3.0, 0.1]])
    derivatives = np.ones((3, 1, n))
    rx, rd, point, tangents, behind = nd_equations.view(
        B, x=columns(points), derivatives=[columns(derivatives[:, 0])], angles=[0.0] * 10, orthographic=False, d=d
    )
    reference = projection.project(points, derivatives, distance=d)
    np.testing.assert_array_equal(np.asarray(behind).reshape(-1), [False, True, True])
    np.testing.assert_array_equal(reference.behind, [False, True, True])
    result = stack(point)
    assert np.isfinite(result).all() and np.isfinite(stack(tangents[0])).all()
    np.testing.assert_array_equal(result[1:], 0.0)
    np.testing.assert_allclose(result, reference.points, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(scenes())
def test_the_frame_equals_frames_tangent_frame(scene):
    n, k, _, derivatives, _, _ = scene
    frame, degenerate = frames.tangent_frame(derivatives)
    assume(not degenerate.any())
    described = nd_equations.orthonormal(B, [columns(derivatives[:, j]) for j in range(k)])
    np.testing.assert_allclose(np.stack([stack(t) for t in described], axis=1), frame, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(scenes(), st.booleans(), st.sampled_from([3.0, 6.0]))
def test_view_directions_equal_projections(scene, ortho, d):
    n, _, points, _, _, _ = scene
    mode = "ORTHOGRAPHIC" if ortho else "PERSPECTIVE"
    v = nd_equations.view_direction(B, columns(points), ortho, d)
    reference = projection.view_directions(points, mode=mode, distance=d)
    np.testing.assert_allclose(stack(v, len(points)), reference, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.0, 1e-7, 1e-3]), st.booleans())
def test_the_3_space_split_is_the_n_space_split(seed, eps, along):
    """The split is written twice (eqs. 1, 3): ``equations.split`` on 3-vectors by one frame vector,
    ``nd_equations.split`` on lists of scalars by k tangent rows. Held together here: a fibre's
    tangent t is the n-space frame [t] (the same explicit residual, to rounding), a surface's normal
    n the frame of two unit tangents orthogonal to it (|x_N| = |n . x| there), at grazing angles."""
    rng = np.random.default_rng(seed)
    frame = np.linalg.qr(rng.normal(size=(50, 3, 3)))[0]  # orthonormal columns
    t, u, n = frame[:, :, 0], frame[:, :, 1], frame[:, :, 2]
    x = (t if along else n) + eps * rng.normal(size=(50, 3)) + (0.0 if eps else rng.normal(size=(50, 3)))
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    a, squared, norm = equations.split(B, t, x, True)
    nd_a, nd_squared, nd_norm = nd_equations.split(B, [columns(t)], columns(x))
    np.testing.assert_allclose(a, nd_a[0], rtol=1e-15, atol=1e-16)
    np.testing.assert_allclose(squared, nd_squared, rtol=1e-14, atol=1e-30)
    np.testing.assert_allclose(norm, nd_norm, rtol=1e-14, atol=1e-16)
    _, squared, norm = equations.split(B, n, x, False)
    _, nd_squared, nd_norm = nd_equations.split(B, [columns(t), columns(u)], columns(x))
    np.testing.assert_allclose(squared, nd_squared, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(norm, nd_norm, rtol=1e-9, atol=1e-15)


def _light(rng, n, frame, grazing):
    light = rng.normal(size=n)
    if grazing:  # within 1e-7 of the tangent space of the first point
        light = frame[0, 0] + 1e-7 * light
    return light / np.linalg.norm(light)


@settings(max_examples=80, deadline=None)
@given(
    scenes(),
    st.booleans(),
    st.sampled_from(["NONE", "AUTO", "CUSTOM"]),
    st.sampled_from([0.0, 0.4]),
    st.sampled_from([1.0, 20.0, 1e4]),
    st.booleans(),
    st.floats(0.0, 3.0),
)
def test_the_n_space_sum_equals_the_bakes_kernel(scene, ortho, compensation, k_s, e, grazing, strength):
    n, k, points, derivatives, angles, rng = scene
    rotated, rotated_t, _ = _reference_view(n, points, derivatives, angles, ortho, 4.0)
    frame, degenerate = frames.tangent_frame(rotated_t)
    assume(not degenerate.any())
    light = _light(rng, n, frame, grazing)
    p = model.diffuse_exponent(compensation, 2.5, k, n)
    described = nd_equations.shade(
        B,
        frame=nd_equations.orthonormal(B, [columns(rotated_t[:, j]) for j in range(k)]),
        v=nd_equations.view_direction(B, columns(rotated), ortho, 4.0),
        light=list(light),
        intensity=strength,
        material={"C": np.array(MATERIAL["color"]), "k_a": 0.1, "k_d": 0.5, "k_s": k_s, "e": e,
                  "C_s": np.array(MATERIAL["specular_color"]), "p": p},
    )  # fmt: skip
    view = {"view": (0.0,) * (n - 1) + (1.0,)} if ortho else {"eye": tuple(projection.eye_position(n, 4.0))}
    reference = shading.shade(
        rotated,
        frame,
        shading.Material(**MATERIAL, k_specular=k_s, shininess=e),
        [shading.Light(color=(strength,) * 3, direction=tuple(light))],
        exponent=p,
        **view,
    )
    assert np.isfinite(described).all()
    np.testing.assert_allclose(described, reference[:, :3], atol=1e-9)


def test_a_zero_light_lights_nothing_but_the_ambient_term():
    n, k = 4, 2
    rng = np.random.default_rng(3)
    frame, _ = frames.tangent_frame(rng.normal(size=(10, k, n)))
    rgb = nd_equations.shade(
        B,
        frame=[columns(frame[:, j]) for j in range(k)],
        v=columns(np.tile([0.0, 0.0, 0.0, 1.0], (10, 1))),
        light=[0.0] * n,
        intensity=1.0,
        material={"C": np.array([1.0, 0.5, 0.2]), "k_a": 0.1, "k_d": 0.5, "k_s": 0.5, "e": 20.0,
                  "C_s": np.ones(3), "p": 1.0},
    )  # fmt: skip
    np.testing.assert_allclose(rgb, np.tile([0.1, 0.05, 0.02], (10, 1)), atol=1e-12)


@pytest.mark.parametrize("n", [4, 5, 8])
def test_float32_keeps_positions_within_blenders_precision(n):
    """Blender evaluates in float32: the view stays within 1e-5 relative of the float64 engine."""
    rng = np.random.default_rng(n)
    points = rng.normal(size=(500, n)) * 0.6
    derivatives = rng.normal(size=(500, 2, n))
    angles = rng.uniform(-np.pi, np.pi, size=n * (n - 1) // 2)
    b = NumpyBuilder(np.float32)
    _, _, point, _, _ = nd_equations.view(
        b, x=columns(points.astype(np.float32)), derivatives=[columns(derivatives[:, j].astype(np.float32)) for j in
        range(2)], angles=[np.float32(a) for a in angles], orthographic=False, d=np.float32(8.0),
    )  # fmt: skip
    _, _, reference = _reference_view(n, points, derivatives, angles, False, 8.0)
    error = np.abs(stack(point) - reference.points).max() / np.abs(reference.points).max()
    assert error < 1e-5
