"""n-D fur's view as ``nd_equations.fur_view`` describes it (the "Codim View ... fur" group), run
by the numpy builder on strands: positions equal ``projection``'s, the 3-space and n-space tangents
equal the bake's ``frames.polyline_tangents`` (open and closed strands, uneven spacing), and the
root normals equal ``view_projection.fur_root_normals``' recipe (pushed-forward root plane, crossed, turned
toward the strand, unit)."""

import numpy as np
import pytest

from codim_addon import frames, nd_equations, projection
from codim_addon.numpy_builder import NumpyBuilder


def _strands(rng, n, counts, closed):
    strands = [rng.normal(size=(c, n)) * 0.5 for c in counts]
    strands = [np.vstack([p, p[:1]]) if c else p for p, c in zip(strands, closed)]  # objects.close_strands
    return np.vstack(strands), np.array([len(p) for p in strands])


@pytest.mark.parametrize("n", [4, 5, 8])
@pytest.mark.parametrize("mode", ["PERSPECTIVE", "ORTHOGRAPHIC"])
def test_fur_view_equals_the_bake(n, mode):
    rng = np.random.default_rng(n)
    closed = np.array([False, False, False, True, True, False])
    points, counts = _strands(rng, n, [2, 3, 5, 4, 6, 7], closed)
    frame = rng.normal(size=(len(counts), 2, n))
    angles = rng.normal(size=n * (n - 1) // 2)
    b = NumpyBuilder(strands=(counts, False))
    x = [points[:, i : i + 1] for i in range(n)]
    rows = [[np.repeat(frame[:, j, i], counts)[:, None] for i in range(n)] for j in range(2)]
    rx, nd_t, point, t, normal, _ = nd_equations.fur_view(
        b, x=x, root_frame=rows, angles=list(angles), orthographic=mode == "ORTHOGRAPHIC", d=6.0
    )
    R = projection.rotation_matrix(n, angles)
    rotated = projection.rotate(points, R)
    projected = projection.project(rotated, None, mode=mode, distance=6.0).points
    assert np.allclose(np.hstack(rx), rotated, atol=1e-12)
    assert np.allclose(np.hstack(point), projected, atol=1e-12)
    expected, _ = frames.polyline_tangents(projected, counts, closed)
    assert np.allclose(np.hstack(t[0]), expected[:, 0], atol=1e-12)
    expected, _ = frames.polyline_tangents(rotated, counts, closed)
    assert np.allclose(np.hstack(nd_t[0]), expected[:, 0], atol=1e-12)
    starts = np.cumsum(counts) - counts
    pushed = projection.project(rotated[starts], projection.rotate(frame, R), mode=mode, distance=6.0).tangents
    expected = np.cross(pushed[:, 0], pushed[:, 1])
    grow = projected[starts + counts - 1] - projected[starts]
    expected[np.einsum("ij,ij->i", expected, grow) < 0] *= -1.0
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    assert np.allclose(np.hstack(normal), np.repeat(expected, counts, axis=0), atol=1e-12)


def test_flipping_the_root_normal_matters():
    """The orientation is what the strand's growth says, not the cross product's sign."""
    b = NumpyBuilder()
    tangents = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    up = nd_equations.root_normal(b, tangents, [0.0, 0.0, 2.0])
    down = nd_equations.root_normal(b, tangents, [0.0, 0.0, -2.0])
    assert np.allclose(np.ravel(up), [0, 0, 1]) and np.allclose(np.ravel(down), [0, 0, -1])


def test_curves_without_derivatives_push_their_nd_tangents_forward():
    """Not fur (no stored root normals): the 3-space tangent is the n-D polyline tangent pushed
    forward, as the bake's analytic path lights curves without derivatives; a strand without a
    root plane keeps its stored root normal."""
    rng = np.random.default_rng(3)
    n = 5
    points, counts = _strands(rng, n, [4, 6, 3], [False, True, False])
    angles = rng.normal(size=n * (n - 1) // 2)
    b = NumpyBuilder(strands=(counts, False))
    x = [points[:, i : i + 1] for i in range(n)]
    stored = [np.full((len(points), 1), c) for c in (0.0, 0.6, 0.8)]
    rows = [[np.zeros((len(points), 1))] * n] * 2
    _, _, _, t, normal, _ = nd_equations.fur_view(
        b,
        x=x,
        root_frame=rows,
        angles=list(angles),
        orthographic=False,
        d=6.0,
        fur=False,
        stored_normal=(stored, False),
    )
    rotated = projection.rotate(points, projection.rotation_matrix(n, angles))
    nd_t, _ = frames.polyline_tangents(rotated, counts, [False, True, False])
    expected = projection.project(rotated, nd_t, mode="PERSPECTIVE", distance=6.0).tangents
    assert np.allclose(np.hstack(t[0]), expected[:, 0], atol=1e-12)
    assert np.allclose(np.hstack(normal), np.hstack(stored))


@pytest.mark.parametrize("n", [4, 6])
@pytest.mark.parametrize("closable", [True, False])
def test_strand_view_lights_by_the_stored_strands_tangent_rotated(n, closable):
    """What the View group lights in n-space (``strand_view``): the stored strand's polyline
    tangent rotated with it is the rotated strand's (the rotation keeps the chord lengths), in
    direction; the points as ``fur_view``'s."""
    rng = np.random.default_rng(n + closable)
    closed = np.array([False, True, False, True]) & closable
    points, counts = _strands(rng, n, [2, 5, 3, 4], closed)
    angles = rng.normal(size=n * (n - 1) // 2)
    b = NumpyBuilder(strands=(counts, False))
    x = [points[:, i : i + 1] for i in range(n)]
    rx, (nd_t,), point, _ = nd_equations.strand_view(
        b, x=x, angles=list(angles), orthographic=False, d=6.0, closable=closable
    )
    rotated = projection.rotate(points, projection.rotation_matrix(n, angles))
    assert np.allclose(np.hstack(rx), rotated, atol=1e-12)
    assert np.allclose(np.hstack(point), projection.project(rotated, None, distance=6.0).points, atol=1e-12)
    expected, _ = frames.polyline_tangents(rotated, counts, closed)
    t = np.hstack(nd_t)
    assert np.allclose(t / np.linalg.norm(t, axis=1, keepdims=True), expected[:, 0], atol=1e-12)
