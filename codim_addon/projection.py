"""Rotation in coordinate planes and projection from n-space down to 3-space (MODEL.md, "Projection
from n-space"). The object is rotated (points and tangent rows alike, ``x -> R x``) while the eye
stays fixed on the last coordinate axis at distance d; then the last axis is projected away,
repeatedly n -> n-1 -> ... -> target_dim, orthographically (drop the coordinate) or in perspective
(x -> x_(<m) d / (d - x_m)), and tangents are pushed forward by the Jacobian of that map. Points at
or behind an eye are reported in a mask and filled with finite values (zeros) instead of inf or
NaN; ``on_behind='raise'`` turns them into a ValueError an operator can show to the user. The eye
position and per-point view directions in n-space are provided for lighting in 'AMBIENT' space.
numpy only; float32 and float64 inputs keep their dtype; bad input raises ValueError.
"""

import re
from typing import NamedTuple, Optional

import numpy as np

from .arrays import as_float, check_finite

__all__ = [
    "AXIS_LETTERS",
    "DEFAULT_DISTANCE",
    "ProjectionResult",
    "planes",
    "plane_names",
    "rotation_matrix",
    "rotate",
    "project",
    "eye_position",
    "view_directions",
    "embed",
    "stage_depths",
    "lift",
]

AXIS_LETTERS = "xyzwvuts"
"""Axis letters used in plane names for n <= 8 (axis 0 = x, 3 = w, 4 = v, ..., 7 = s)."""

DEFAULT_DISTANCE = 4.0
"""Default eye distance along the last axis for perspective projection."""


def _dim(n, minimum=2):
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)):
        raise ValueError(f"dimension n must be an integer, got {n!r}")
    if n < minimum:
        raise ValueError(f"dimension n must be >= {minimum}, got {n}")
    return int(n)


def _distance(distance):
    try:
        d = float(distance)
    except (TypeError, ValueError):
        raise ValueError(f"eye distance must be a number, got {distance!r}") from None
    if not (np.isfinite(d) and d > 0):
        raise ValueError(f"eye distance must be finite and > 0, got {distance!r}")
    return d


def planes(n):
    """Coordinate planes (i, j), i < j, in the order used for rotation angles (MODEL.md,
    "Projection from n-space"). Planes involving the axes beyond 3-space come first, last axis
    first: (0, n-1), (1, n-1), ..., (n-2, n-1), then (0, n-2), ..., (n-3, n-2), ..., down to the
    planes involving axis 3 (w); then the three planes of 3-space (0, 1), (0, 2), (1, 2).
    n = 4: xw, yw, zw, xy, xz, yz. n = 3: xy, xz, yz. n = 2: xy. There are n (n - 1) / 2 planes."""
    n = _dim(n)
    out = []
    for j in range(n - 1, 2, -1):
        out.extend((i, j) for i in range(j))
    low = min(n, 3)
    out.extend((i, j) for i in range(low) for j in range(i + 1, low))
    return out


def _axis_name(i, n):
    return AXIS_LETTERS[i] if n <= len(AXIS_LETTERS) else f"a{i}"


def plane_names(n):
    """Names of ``planes(n)``, same order (MODEL.md, "Projection from n-space"). For n <= 8 two
    axis letters from ``AXIS_LETTERS`` ('xw', 'yw', 'zw', 'xy', 'xz', 'yz' for n = 4); for n > 8,
    where letters run out, 0-based axis numbers prefixed by 'a' ('a0a9', 'a3a10', ...)."""
    n = _dim(n)
    return [_axis_name(i, n) + _axis_name(j, n) for i, j in planes(n)]


def _parse_plane(key, n):
    """(i, j, sign) with i < j; sign -1 when the key names the plane reversed ((j, i) or 'wx')."""
    pair = None
    if isinstance(key, str):
        name = key.strip().lower()
        match = re.fullmatch(r"a(\d+)a(\d+)", name)
        if match:
            pair = (int(match.group(1)), int(match.group(2)))
        elif n <= len(AXIS_LETTERS) and len(name) == 2 and all(ch in AXIS_LETTERS[:n] for ch in name):
            pair = (AXIS_LETTERS.index(name[0]), AXIS_LETTERS.index(name[1]))
    elif (
        isinstance(key, tuple)
        and len(key) == 2
        and all(isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_)) for v in key)
    ):
        pair = (int(key[0]), int(key[1]))
    if pair is None or pair[0] == pair[1] or not all(0 <= v < n for v in pair):
        raise ValueError(
            f"unknown rotation plane {key!r} for n={n}; use (i, j) with 0 <= i != j < {n} or one of {plane_names(n)}"
        )
    i, j = pair
    return (i, j, 1.0) if i < j else (j, i, -1.0)


def rotation_matrix(n, angles=None, dtype=np.float64):
    """Orthogonal n x n matrix (det +1) rotating the object in coordinate planes (MODEL.md,
    "Projection from n-space").

    ``angles`` (radians): None (identity), a sequence aligned with ``planes(n)``, or a dict keyed by
    plane, ``(i, j)`` or a name from ``plane_names(n)``; a reversed key ((j, i), 'wx') means the
    negative angle, missing planes are 0. The rotation in plane (i, j) by theta maps
    e_i -> cos(theta) e_i + sin(theta) e_j (and e_j -> -sin e_i + cos e_j). Rotations are applied
    in the order of ``planes(n)``: R = G_last ... G_2 G_1, so for n = 4 the xw rotation acts first
    and yz last. Apply with ``rotate``: column vectors x -> R x.
    """
    n = _dim(n)
    order = planes(n)
    theta = {}
    if angles is None:
        pass
    elif isinstance(angles, dict):
        for key, value in angles.items():
            i, j, sign = _parse_plane(key, n)
            if (i, j) in theta:
                raise ValueError(f"rotation plane {key!r} given twice for n={n}")
            theta[i, j] = sign * _angle(value, key)
    else:
        values = np.asarray(angles)
        if values.ndim != 1 or values.shape[0] != len(order):
            raise ValueError(
                f"angles must be a dict or a sequence of {len(order)} values aligned with "
                f"planes({n}) = {plane_names(n)}, got shape {values.shape}"
            )
        for plane, value in zip(order, values):
            theta[plane] = _angle(value, plane)
    r = np.eye(n, dtype=np.float64)
    for i, j in order:
        t = theta.get((i, j), 0.0)
        if t == 0.0:
            continue
        c, s = np.cos(t), np.sin(t)
        ri, rj = r[i].copy(), r[j].copy()
        r[i] = c * ri - s * rj
        r[j] = s * ri + c * rj
    return r.astype(dtype)


def _angle(value, key):
    try:
        t = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"angle for plane {key!r} must be a number, got {value!r}") from None
    if not np.isfinite(t):
        raise ValueError(f"angle for plane {key!r} must be finite, got {value!r}")
    return t


def rotate(points, R):
    """Rotate the object (MODEL.md, "Projection from n-space"): every row vector x in ``points``
    (..., n) becomes R x, i.e. ``points @ R.T``. Tangent (or normal) frames (N, k, n) rotate the
    same way, as rows. The result keeps the dtype of ``points``."""
    p = as_float(points, "points")
    r = as_float(R, "R")
    if r.ndim != 2 or r.shape[0] != r.shape[1]:
        raise ValueError(f"R must be a square (n, n) matrix, got shape {r.shape}")
    if p.ndim < 1 or p.shape[-1] != r.shape[0]:
        raise ValueError(f"points must have shape (..., {r.shape[0]}) to match R, got shape {p.shape}")
    check_finite(r, "R")
    check_finite(p, "points")
    return p @ r.T.astype(p.dtype)


class ProjectionResult(NamedTuple):
    """Output of ``project``: ``points`` (N, target_dim); ``tangents`` (N, k, target_dim) pushed
    forward (not unit: re-orthonormalise with ``frames.tangent_frame``) or None; ``behind`` (N,)
    bool, points at or behind an eye at some stage (their points, tangents and scale are 0);
    ``scale`` (N,) the product of the perspective factors s = d / (d - x_m) over all stages (1 for
    orthographic), e.g. to scale a curve radius."""

    points: np.ndarray
    tangents: Optional[np.ndarray]
    behind: np.ndarray
    scale: np.ndarray


def project(
    points,
    tangents=None,
    *,
    mode="PERSPECTIVE",
    distance=DEFAULT_DISTANCE,
    target_dim=3,
    on_behind="mask",
):
    """Project points (and tangents) from n-space to ``target_dim``-space (MODEL.md, "Projection
    from n-space"), removing the last axis repeatedly n -> n-1 -> ... -> target_dim.

    ``points`` (N, n); ``tangents`` (N, k, n) rows, 1 <= k < n, or None. ``mode`` 'ORTHOGRAPHIC'
    drops the last coordinate (tangents likewise). 'PERSPECTIVE' puts the eye at ``distance`` d on
    the last axis of each stage's m-space: f(x) = s x_(<m), s = d / (d - x_m), and tangents go
    through the Jacobian, J t = s t_(<m) + t_m f(x) / (d - x_m). A point with
    d - x_m <= d * max(1e-6, 100 epsilon) is at or behind the eye: it is set in ``behind`` and its
    point, tangents and scale become 0 (finite; they stay 0 through later stages), so no output
    is ever inf or NaN. ``on_behind='raise'`` raises ValueError instead when any point is behind.
    Rotate the object first with ``rotate``; the eye is fixed. Returns a ``ProjectionResult``.
    """
    p, t, target = _projection_inputs(points, tangents, target_dim)
    mode_u = str(mode).upper()
    if mode_u not in ("PERSPECTIVE", "ORTHOGRAPHIC"):
        raise ValueError(f"mode must be 'PERSPECTIVE' or 'ORTHOGRAPHIC', got {mode!r}")
    if on_behind not in ("mask", "raise"):
        raise ValueError(f"on_behind must be 'mask' or 'raise', got {on_behind!r}")
    if mode_u == "ORTHOGRAPHIC":  # slices of the input: hand back independent arrays
        x = p[:, :target].copy()
        t = None if t is None else t[:, :, :target].copy()
        return ProjectionResult(
            points=x, tangents=t, behind=np.zeros(len(p), dtype=bool), scale=np.ones(len(p), p.dtype)
        )
    d = _distance(distance)
    x, t, behind, scale, first_bad_dim = _perspective_stages(p, t, target, d)
    if on_behind == "raise" and behind.any():
        k = int(np.count_nonzero(behind))
        raise ValueError(
            f"{k} point{'s' if k != 1 else ''} lie at or behind the {first_bad_dim}D eye "
            f"(distance {d:g}); increase the eye distance or move the object away from the eye "
            f"(keep its last coordinate below {d:g})"
        )
    return ProjectionResult(points=x, tangents=t, behind=behind, scale=scale)


def _projection_inputs(points, tangents, target_dim):
    """``points`` (N, n) and ``tangents`` (N, k, n) or None, checked and in one dtype, and the
    target dimension (<= n)."""
    p = as_float(points, "points")
    if p.ndim != 2:
        raise ValueError(f"points must have shape (N, n), got shape {p.shape}")
    count, n = p.shape
    target = _dim(target_dim, minimum=1)
    if n < target:
        raise ValueError(f"points have dimension n={n}, fewer than target_dim={target}")
    check_finite(p, "points")
    if tangents is None:
        return p, None, target
    t = as_float(tangents, "tangents")
    if t.ndim != 3 or t.shape[0] != count or t.shape[2] != n:
        raise ValueError(f"tangents must have shape ({count}, k, {n}), got shape {t.shape}")
    if t.shape[1] < 1 or t.shape[1] >= n:
        raise ValueError(f"tangent count k={t.shape[1]} must satisfy 1 <= k < n={n} (k >= n is not a manifold)")
    check_finite(t, "tangents")
    dtype = np.result_type(p.dtype, t.dtype)
    return p.astype(dtype, copy=False), t.astype(dtype, copy=False), target


def _perspective_stages(p, t, target, d):
    """The perspective stages n -> ... -> target: each stage's eye at distance d on its last axis,
    f(x) = s x_(<m), s = d / (d - x_m), J t = s t_(<m) + t_m f(x) / (d - x_m); points at or behind
    an eye masked to 0. Returns the points, tangents, behind mask, scale and the first stage whose
    eye a point is behind (None)."""
    dtype = p.dtype
    dd = dtype.type(d)
    floor = dd * dtype.type(max(1e-6, 100 * np.finfo(dtype).eps))
    x = p
    behind = np.zeros(len(p), dtype=bool)
    scale = np.ones(len(p), dtype=dtype)
    first_bad_dim = None
    for m in range(p.shape[1], target, -1):
        xm, rest = x[:, -1], x[:, :-1]
        denom = dd - xm
        bad = denom <= floor
        if first_bad_dim is None and bad.any():
            first_bad_dim = m
        behind |= bad
        safe = np.where(bad, dtype.type(1), denom)
        s = np.where(bad, dtype.type(0), dd / safe)
        x = rest * s[:, None]
        if t is not None:
            t = s[:, None, None] * t[:, :, :-1] + t[:, :, -1:] * (x / safe[:, None])[:, None, :]
        scale = scale * s
    if x is p:  # no stage (n == target): hand back independent arrays
        x = x.copy()
        t = None if t is None else t.copy()
    return x, t, behind, scale, first_bad_dim


def eye_position(n, distance=DEFAULT_DISTANCE, dtype=np.float64):
    """The n-D eye of the first perspective stage (MODEL.md, "Projection from n-space"):
    distance d on the last axis, (0, ..., 0, d). The object is rotated, the eye stays fixed, so
    this is the eye in the rotated frame where ``project`` works."""
    n = _dim(n)
    eye = np.zeros(n, dtype=dtype)
    eye[-1] = _distance(distance)
    return eye


def view_directions(points, *, mode="PERSPECTIVE", distance=DEFAULT_DISTANCE):
    """Unit view vectors v toward the n-D eye for lighting in n-space (MODEL.md, "Notation and
    convention": v points from p toward the eye). ``points`` (N, n), already rotated.
    'PERSPECTIVE': v = (eye - p) / |eye - p| with ``eye_position(n, distance)``; 'ORTHOGRAPHIC':
    the eye is at infinity on the last axis, v = e_(n-1). Points at the eye get e_(n-1)."""
    p = as_float(points, "points")
    if p.ndim != 2 or p.shape[1] < 2:
        raise ValueError(f"points must have shape (N, n) with n >= 2, got shape {p.shape}")
    check_finite(p, "points")
    n = p.shape[1]
    mode_u = str(mode).upper()
    if mode_u not in ("PERSPECTIVE", "ORTHOGRAPHIC"):
        raise ValueError(f"mode must be 'PERSPECTIVE' or 'ORTHOGRAPHIC', got {mode!r}")
    axis = np.zeros((p.shape[0], n), dtype=p.dtype)
    axis[:, -1] = 1
    if mode_u == "ORTHOGRAPHIC":
        return axis
    v = eye_position(n, distance, dtype=p.dtype) - p
    length = np.linalg.norm(v, axis=1, keepdims=True)
    ok = length > 0
    return np.where(ok, v / np.where(ok, length, 1), axis)


def embed(positions, R):
    """Points drawn in 3-space placed into n-space where the view shows them (MODEL.md, "Projection
    from n-space", inverted on the 3-flat the eye looks along): in view coordinates they get
    x_4 = ... = x_n = 0, where every perspective factor s = d / (d - 0) is 1 and orthographic
    projection drops zeros, so projecting them with the same view gives ``positions`` back for any
    eye distance; then the view rotation is undone (x = R^T y). ``positions`` (N, 3), ``R`` the
    (n, n) view rotation, n >= 3. Returns (N, n) in the dtype of ``positions``."""
    p = as_float(positions, "positions")
    r = as_float(R, "R")
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"positions must have shape (N, 3), got {p.shape}")
    if r.ndim != 2 or r.shape[0] != r.shape[1] or r.shape[0] < 3:
        raise ValueError(f"R must be a square (n, n) matrix with n >= 3, got shape {r.shape}")
    check_finite(p, "positions")
    view = np.zeros((len(p), r.shape[0]), dtype=p.dtype)
    view[:, :3] = p
    return view @ r.astype(p.dtype)


def stage_depths(points, *, mode="PERSPECTIVE", distance=DEFAULT_DISTANCE):
    """The coordinate each stage of :func:`project` removes (MODEL.md, "Projection from n-space"):
    (N, n - 3), column 0 the n-th coordinate of the rotated ``points`` (N, n), column n - 4 the
    4th coordinate after the stages above it (a perspective stage scales what it keeps by
    s = d / (d - x_m)). With the drawn 3D positions they give the points back (:func:`lift`).
    Points at or behind an eye get depth 0 from that stage on."""
    p = as_float(points, "points")
    if p.ndim != 2 or p.shape[1] < 3:
        raise ValueError(f"points must have shape (N, n) with n >= 3, got shape {p.shape}")
    check_finite(p, "points")
    perspective = str(mode).upper() == "PERSPECTIVE"
    d = p.dtype.type(_distance(distance)) if perspective else None
    x, found = p, []
    for _ in range(p.shape[1], 3, -1):
        xm, rest = x[:, -1], x[:, :-1]
        if d is None:
            found.append(xm)
            x = rest
            continue
        denom = d - xm
        bad = denom <= d * p.dtype.type(max(1e-6, 100 * np.finfo(p.dtype).eps))
        found.append(np.where(bad, 0, xm))
        x = rest * np.where(bad, 0, d / np.where(bad, 1, denom))[:, None]
    return np.stack(found, axis=1) if found else np.zeros((len(p), 0), p.dtype)


def lift(positions, depths, R, *, mode="PERSPECTIVE", distance=DEFAULT_DISTANCE):
    """n-D points that the view (``R``, ``mode``, ``distance``) draws at ``positions`` (N, 3), each at
    the given stage ``depths`` (N, n - 3, as :func:`stage_depths` orders them): the projection of
    MODEL.md, "Projection from n-space", inverted stage by stage, x_(<m) = y (d - x_m) / d with
    x_m the kept depth (orthographic: y with x_m appended), then the rotation undone, x = R^T y.
    A depth at or behind this view's eye (d - x_m <= 1e-6 d) is taken as 0 there, where the stage
    keeps the point as it is (as :func:`embed` places points). Returns (N, n) float64."""
    y = as_float(positions, "positions").astype(np.float64)
    w = as_float(depths, "depths").astype(np.float64)
    r = as_float(R, "R").astype(np.float64)
    n = r.shape[0]
    if y.ndim != 2 or y.shape[1] != 3 or w.shape != (len(y), n - 3) or r.shape != (n, n):
        raise ValueError(
            f"positions (N, 3), depths (N, n - 3) and R (n, n) expected, got {y.shape}, {w.shape}, {r.shape}"
        )
    check_finite(y, "positions")
    check_finite(w, "depths")
    perspective = str(mode).upper() == "PERSPECTIVE"
    d = _distance(distance) if perspective else None
    for column in range(n - 4, -1, -1):
        depth = w[:, column]
        if d is not None:
            depth = np.where(d - depth <= d * 1e-6, 0.0, depth)
            y = y * ((d - depth) / d)[:, None]
        y = np.concatenate([y, depth[:, None]], axis=1)
    return y @ r
