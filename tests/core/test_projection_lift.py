"""``projection.lift`` inverts the projection at kept depths (joined parts and points
moved in Edit Mode are placed in n-space where they are drawn, their depth kept)."""

import numpy as np
import pytest

from codim_addon import projection


@pytest.mark.parametrize("n", [4, 5, 8])
@pytest.mark.parametrize("mode", ["PERSPECTIVE", "ORTHOGRAPHIC"])
def test_lift_gives_back_the_points_a_view_draws(n, mode):
    rng = np.random.default_rng(n)
    points = rng.uniform(-1.0, 1.0, (200, n))
    R = projection.rotation_matrix(n, rng.uniform(-3.0, 3.0, n * (n - 1) // 2))
    rotated = projection.rotate(points, R)
    drawn = projection.project(rotated, mode=mode, distance=4.0).points
    depths = projection.stage_depths(rotated, mode=mode, distance=4.0)
    assert depths.shape == (200, n - 3)
    np.testing.assert_allclose(projection.lift(drawn, depths, R, mode=mode, distance=4.0), points, atol=1e-12)


def test_lift_moves_a_drawn_point_and_keeps_its_depth():
    R = projection.rotation_matrix(4, [0.0, 0.0, 0.7, 0.0, 0.3, 0.0])
    point = np.array([[0.3, -0.2, 0.5, 0.6]])
    rotated = projection.rotate(point, R)
    depth = projection.stage_depths(rotated, distance=2.0)
    target = projection.project(rotated, distance=2.0).points + [[0.1, 0.0, -0.2]]
    lifted = projection.lift(target, depth, R, distance=2.0)
    again = projection.rotate(lifted, R)
    np.testing.assert_allclose(projection.project(again, distance=2.0).points, target, atol=1e-12)
    np.testing.assert_allclose(again[:, 3], rotated[:, 3], atol=1e-12)


def test_a_depth_behind_this_eye_is_taken_as_zero():
    R = np.eye(4)
    lifted = projection.lift(np.array([[1.0, 2.0, 3.0]]), np.array([[5.0]]), R, distance=4.0)
    np.testing.assert_allclose(lifted, [[1.0, 2.0, 3.0, 0.0]])
    assert np.isfinite(projection.lift(np.zeros((1, 3)), np.array([[4.0]]), R, distance=4.0)).all()
