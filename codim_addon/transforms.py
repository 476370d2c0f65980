"""Affine maps of the arrays a bake lights, from an object's local space into world space: points
and tangent rows by x -> M x (+ t), normals by the inverse transpose, and fur's root normals and
coat depths (MODEL.md, "Fur attenuation, equations (7) and (8)": h is a length along the root
normal, so it scales with the map along that normal). All in float32, the precision Blender
stores, into fresh arrays or in place where the docstring says so. Also whether a map keeps an
object lightable (:func:`scale_problem`): a test relative to the object's size, never an absolute
determinant.
"""

import numpy as np

from . import equations
from .numpy_builder import NumpyBuilder

__all__ = ["FLOAT32_AXES", "apply", "fur_to_world", "scale_problem", "similarity_scale", "unit_rows"]


def apply(rows, matrix, offset=None):
    """``rows`` (..., d) mapped by the d x d ``matrix`` (x -> M x), plus ``offset``, in float32,
    into one new array (the offset is added in place: every fresh array of 4.8M points costs
    tens of milliseconds of page faults)."""
    d = rows.shape[-1]
    flat = np.dot(np.asarray(rows, dtype=np.float32).reshape(-1, d), np.ascontiguousarray(matrix.T, dtype=np.float32))
    if offset is not None:
        flat += offset
    return flat.reshape(rows.shape)


def unit_rows(v):
    """Normalise the rows of ``v`` (N, 3) in place (zero rows stay zero) and return it."""
    length = np.sqrt(np.einsum("ij,ij->i", v, v))
    np.maximum(length, 1e-30, out=length)
    v /= length[:, None]
    return v


def similarity_scale(linear):
    """s when ``linear`` (3, 3) is s times a rotation (or reflection): then normals turn with it
    unchanged in length and lengths scale by s; None for a shear or a non-uniform scale. The test
    is ``equations.similarity``, the one live shading's nodes evaluate."""
    columns = np.asarray(linear, dtype=np.float64).T
    similar, s = equations.similarity(NumpyBuilder(), *columns)
    return float(np.reshape(s, -1)[0]) if bool(similar) else None


def fur_to_world(normal, depth, linear=None):
    """Fur's unit root normals (N, 3) and coat depths h (N,) >= 0 (MODEL.md eqs. 7-8) from the
    stored ``normal`` (N, 3) float32, normalised in place, and ``depth`` (N,) or None, mapped by
    the 3 x 3 ``linear`` part of the object's matrix when it is given: the normal by the inverse
    transpose, the depth by how much the map stretches a displacement along the local normal."""
    normal = unit_rows(normal)
    if depth is not None:
        depth = np.maximum(depth, 0.0)
    if linear is None:
        return normal, depth
    scale = similarity_scale(linear)
    if scale is not None:  # the usual case (rotation and uniform scale): one product, or none
        if not np.allclose(linear, scale * np.eye(3), rtol=0.0, atol=1e-6 * scale):
            normal = apply(normal, linear / scale)
        if depth is not None and scale != 1.0:
            depth *= np.float32(scale)
        return normal, depth
    if depth is not None:  # the depth is a displacement along the local normal
        displaced = apply(normal, linear)
        depth = depth * np.sqrt(np.einsum("ij,ij->i", displaced, displaced))
    return unit_rows(apply(normal, np.linalg.inv(linear).T)), depth


FLOAT32_AXES = 16 * float(np.finfo(np.float32).eps)
"""Smallest extent the thinnest axis may keep, relative to the object's largest world coordinate:
below this, float32 positions no longer tell that axis apart (sixteen float32 epsilons)."""


def scale_problem(linear, size, offset):
    """None when the object lights correctly under ``linear`` (3, 3), else a short reason. ``size``
    is the object's largest extent in its own space (0 for a single point: taken as 1), ``offset``
    its world location (3,). The singular values s_1 >= s_2 >= s_3 of M scale the object's axes;
    refused: non-finite M, s_3 = 0 (a zero scale), or s_3 size below :data:`FLOAT32_AXES` times
    the largest world coordinate |offset| + s_1 size (flat in float32)."""
    m = np.asarray(linear, dtype=np.float64)
    o = np.asarray(offset, dtype=np.float64)
    if not (np.isfinite(m).all() and np.isfinite(o).all()):
        return "its transform is not finite (NaN or infinity)"
    singular = np.linalg.svd(m, compute_uv=False)
    if not singular[-1] > 0:
        return "its scale is 0 along an axis, so its points have no surface to light"
    extent = float(size) if size > 0 else 1.0
    largest = float(np.abs(o).max()) + singular[0] * extent
    if singular[-1] * extent < FLOAT32_AXES * largest:
        return (
            f"its scale is {singular[-1]:.3g} along an axis, too flat beside its size and place "
            f"({largest:.3g}) for its normals to be computed"
        )
    return None
