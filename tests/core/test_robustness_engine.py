"""Engine helpers behind the repairs of scenes users make (tests/blender/test_robustness.py): points
joined in 3-space embedded into n-space so the view projects them back unchanged
(``projection.embed``), the tangent lines of loose edges (``frames.edge_tangents``) and the scale
test relative to an object's size (``transforms.scale_problem``)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from codim_addon import frames, projection, transforms


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(3, 7),
    seed=st.integers(0, 2**16),
    mode=st.sampled_from(["PERSPECTIVE", "ORTHOGRAPHIC"]),
    distance=st.floats(2.0, 50.0),
)
def test_embedded_points_project_back_where_they_were_drawn(n, seed, mode, distance):
    rng = np.random.default_rng(seed)
    angles = rng.uniform(-np.pi, np.pi, n * (n - 1) // 2)
    R = projection.rotation_matrix(n, angles)
    drawn = rng.uniform(-1.0, 1.0, (50, 3))
    points = projection.embed(drawn, R)
    assert points.shape == (50, n)
    result = projection.project(projection.rotate(points, R), mode=mode, distance=distance)
    np.testing.assert_allclose(result.points, drawn, atol=1e-12)
    if n > 3:  # a turn in another view moves them like any other point: not to the origin
        other = projection.rotation_matrix(n, angles + 0.5)
        moved = projection.project(projection.rotate(points, other), mode=mode, distance=distance).points
        assert np.abs(moved - drawn).max() > 1e-3


def test_embed_rejects_bad_shapes():
    with pytest.raises(ValueError):
        projection.embed(np.zeros((3, 2)), np.eye(4))
    with pytest.raises(ValueError):
        projection.embed(np.zeros((3, 3)), np.eye(2))


def test_edge_tangents_follow_a_ring_whatever_the_edge_order():
    t = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)
    ring = np.stack([np.cos(t), np.sin(t), np.zeros_like(t)], axis=1)
    edges = np.array([(i, (i + 1) % 24) if i % 2 else ((i + 1) % 24, i) for i in range(24)])
    tangent, degenerate = frames.edge_tangents(ring, edges)
    assert not degenerate.any()
    exact = np.stack([-np.sin(t), np.cos(t), np.zeros_like(t)], axis=1)
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", tangent[:, 0], exact)), 1.0, atol=1e-12)
    chain, _ = frames.polyline_tangents(ring, [24], cyclic=True)
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", tangent[:, 0], chain[:, 0])), 1.0, atol=1e-12)


def test_edge_tangents_flag_vertices_on_no_edge_and_use_an_end_edge():
    points = np.array([[0.0, 0, 0], [2.0, 0, 0], [2.0, 3.0, 0], [5.0, 5.0, 5.0]])
    tangent, degenerate = frames.edge_tangents(points, [(0, 1), (1, 2)])
    assert degenerate.tolist() == [False, False, False, True]
    np.testing.assert_allclose(np.abs(tangent[0, 0]), [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(np.abs(tangent[2, 0]), [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(tangent[:, 0], axis=1), 1.0)


@pytest.mark.parametrize("scale", [(1e-6,) * 3, (1e-3,) * 3, (1e4,) * 3, (1.0, 1.0, 1e-3), (3.0, 0.2, 50.0)])
def test_scales_blender_draws_pass(scale):
    assert transforms.scale_problem(np.diag(scale), 2.0, (0.0, 0.0, 0.0)) is None


def test_a_rotated_scale_passes_and_zero_or_flat_scales_do_not():
    c, s = np.cos(0.7), np.sin(0.7)
    rotation = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    assert transforms.scale_problem(rotation * 1e-5, 1.0, (1e-5, 0, 0)) is None
    assert "0 along an axis" in transforms.scale_problem(np.diag((1.0, 0.0, 1.0)), 2.0, (0, 0, 0))
    assert "0 along an axis" in transforms.scale_problem(np.zeros((3, 3)), 2.0, (0, 0, 0))
    assert "too flat" in transforms.scale_problem(np.diag((1.0, 1.0, 1e-9)), 2.0, (0, 0, 0))
    assert "too flat" in transforms.scale_problem(np.eye(3) * 1e-6, 1.0, (1e3, 0, 0))  # a speck far away
    assert "not finite" in transforms.scale_problem(np.diag((1.0, np.nan, 1.0)), 2.0, (0, 0, 0))
