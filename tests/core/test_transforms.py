"""Tests for codim_addon.transforms: points, normals and fur (root normals, coat depths h of
MODEL.md eqs. 7-8) mapped into world space."""

import numpy as np
import pytest

from codim_addon import transforms

ROTATION = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90 degrees about z


def test_apply_maps_rows_in_float32_and_adds_the_offset():
    rows = np.array([[1.0, 0.0, 0.0], [0.0, 2.0, 0.0]])
    got = transforms.apply(rows, ROTATION, np.array([0.0, 0.0, 1.0], dtype=np.float32))
    assert got.dtype == np.float32
    np.testing.assert_allclose(got, [[0, 1, 1], [-2, 0, 1]])
    frames = np.arange(12.0).reshape(2, 2, 3)  # (N, rows, d) keeps its shape
    np.testing.assert_allclose(transforms.apply(frames, ROTATION), frames @ ROTATION.T)


def test_unit_rows_normalises_in_place_and_keeps_zero_rows():
    v = np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 0.0]], dtype=np.float32)
    assert transforms.unit_rows(v) is v
    np.testing.assert_allclose(v, [[0.6, 0.8, 0.0], [0.0, 0.0, 0.0]])


@pytest.mark.parametrize(
    "linear, expected",
    [
        (2.0 * ROTATION, 2.0),
        (np.diag([-3.0, 3.0, 3.0]), 3.0),
        (np.diag([1.0, 2.0, 1.0]), None),
        (np.array([[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), None),
    ],
)
def test_similarity_scale_only_for_a_scaled_rotation_or_reflection(linear, expected):
    got = transforms.similarity_scale(linear)
    assert got == pytest.approx(expected) if expected is not None else got is None


def test_fur_to_world_turns_normals_and_scales_depths_with_a_similarity():
    normal = np.array([[0.0, 0.0, 2.0], [1.0, 0.0, 0.0]], dtype=np.float32)
    depth = np.array([0.5, -0.1], dtype=np.float32)
    n, h = transforms.fur_to_world(normal.copy(), depth, 3.0 * ROTATION)
    np.testing.assert_allclose(n, [[0, 0, 1], [0, 1, 0]], atol=1e-7)
    np.testing.assert_allclose(h, [1.5, 0.0])  # clipped at 0, then scaled by 3
    n, h = transforms.fur_to_world(normal.copy(), None)
    np.testing.assert_allclose(n, [[0, 0, 1], [1, 0, 0]])
    assert h is None


def test_fur_to_world_under_a_non_uniform_scale_uses_the_inverse_transpose():
    # a surface z = x tilted 45 degrees; stretching x by 2 flattens it, the normal tilts toward z
    normal = np.array([[-1.0, 0.0, 1.0]], dtype=np.float32)
    linear = np.diag([2.0, 1.0, 1.0])
    n, h = transforms.fur_to_world(normal.copy(), np.array([1.0], dtype=np.float32), linear)
    np.testing.assert_allclose(n, [[-1 / np.sqrt(5), 0, 2 / np.sqrt(5)]], rtol=1e-6)
    np.testing.assert_allclose(h, [np.sqrt(2.5)], rtol=1e-6)  # the unit normal (-1, 0, 1)/sqrt 2 stretched
