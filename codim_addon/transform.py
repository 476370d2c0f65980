"""Whether an object's world transform keeps it lightable: the bake maps points by the 3 x 3 linear
part M and normals by M^-T (MODEL.md, "Notation and convention": normals are the orthogonal
complement of the tangents, which M carries), so M must be invertible and its thinnest axis must
survive float32 positions. The test is relative to the object's size, never an absolute
determinant: scales Blender draws (1e-6 or 1e4, uniform or not) pass, a zero scale on any axis
does not. numpy only.
"""

import numpy as np

__all__ = ["FLOAT32_AXES", "scale_problem"]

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
        return (f"its scale is {singular[-1]:.3g} along an axis, too flat beside its size and place "
                f"({largest:.3g}) for its normals to be computed")
    return None
