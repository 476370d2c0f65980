"""The pointwise illumination model of Banks (1994) for a k-manifold in n-space, in plain numpy.

Every function here evaluates one equation of MODEL.md on arrays that broadcast like numpy:
the diffuse term sin(alpha) = |l_N| (eq. 1), the specular cosine S = |l_N||v_N| - l_T.v_T of the
nearest member of the reflection family (eqs. 2-3), the mean brightness under uniform lighting and
the compensation exponent p(k, n) that brings it to 1/2 (eq. 5), conditioning by an underlying
surface (eq. 6) and fur attenuation (eqs. 7-8). Directions point away from the surface point (toward
the light, toward the eye). Frames are given either as k orthonormal tangent rows or as c = n - k
orthonormal normal rows (the ``*_from_normals`` variants, cheaper when c < k). |l_N| is always taken
from an explicit residual or from the normal components, never as sqrt(1 - |l_T|^2), which loses half
the digits near grazing incidence. float32 in gives float32 out, float64 gives float64; integers are
promoted to float64. Bad input raises ValueError naming the problem.
"""

from __future__ import annotations

import functools
import math
import numbers

import numpy as np

from .arrays import real_array, real_number

__all__ = [
    "diffuse",
    "specular",
    "diffuse_from_normals",
    "specular_from_normals",
    "mean_diffuse",
    "log_mean_diffuse",
    "compensation_exponent",
    "diffuse_exponent",
    "compensated_diffuse",
    "conditioning",
    "attenuation",
    "result_dtype",
]


# ----------------------------------------------------------------------------- validation helpers


def result_dtype(*arrays) -> np.dtype:
    """Float dtype of a computation on ``arrays``: float32 only if every float input is float32.

    Integers and bools are promoted to float64; float16 is promoted to float32. (Helper, no equation.)
    """
    dt = np.result_type(*[np.asarray(a).dtype for a in arrays])
    if dt == np.float32 or dt == np.float16:
        return np.dtype(np.float32)
    if dt.kind in "biuf" and dt.itemsize <= 8:
        return np.dtype(np.float64)
    raise ValueError(f"unsupported dtype {dt}: expected real floating point or integer arrays")


def _as_float(x, name: str, dtype=None) -> np.ndarray:
    """``x`` as a finite real array (``arrays.real_array``) in ``dtype``, by default float32 when
    it is float32 or float16 and float64 otherwise (:func:`result_dtype`). (Helper, no equation.)"""
    return real_array(x, name, dtype if dtype is not None else result_dtype(x))


def _check_vector(a: np.ndarray, name: str) -> int:
    if a.ndim < 1:
        raise ValueError(f"{name} must have at least 1 dimension (..., n), got a scalar")
    return a.shape[-1]


def _check_frame(F: np.ndarray, name: str, n: int | None = None) -> tuple[int, int]:
    if F.ndim < 2:
        raise ValueError(f"{name} must have shape (..., rows, n), got shape {F.shape}")
    rows, dim = F.shape[-2], F.shape[-1]
    if n is not None and dim != n:
        raise ValueError(f"dimension mismatch: {name} rows have length {dim} but the vectors have length {n}")
    if rows < 1 or rows >= dim:
        raise ValueError(f"{name} must have 1 <= rows < n (a proper subspace of R^n), got {rows} rows in R^{dim}")
    return rows, dim


def _check_broadcast(name: str, *shapes) -> None:
    try:
        np.broadcast_shapes(*shapes)
    except ValueError:
        raise ValueError(f"{name}: batch shapes {shapes} do not broadcast") from None


def _check_kn(k, n) -> tuple[int, int]:
    for name, x in (("k", k), ("n", n)):
        if isinstance(x, (bool, np.bool_)):
            raise ValueError(f"{name} must be an integer, got {x!r}")
        if not isinstance(x, numbers.Integral):
            if isinstance(x, numbers.Real) and float(x).is_integer():
                continue
            raise ValueError(f"{name} must be an integer, got {x!r}")
    k, n = int(k), int(n)
    if not 1 <= k < n:
        raise ValueError(f"need 1 <= k < n (manifold dimension k, ambient dimension n), got k={k}, n={n}")
    return k, n


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", a, b)


def _project(x: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Components of x along the rows of F: F x, shape (..., rows)."""
    return np.einsum("...ri,...i->...r", F, x)


def _residual_norm(x: np.ndarray, F: np.ndarray, coeff: np.ndarray) -> np.ndarray:
    """|x - F^T (F x)|: norm of the explicit residual of x off the row space of F."""
    r = x - np.einsum("...r,...ri->...i", coeff, F)
    return np.sqrt(_dot(r, r))


def _inputs(function, frame_label, frame, l, v=None):
    """Validated (dtype, l, v or None, frame) for the contract functions: one float dtype for all,
    l and v (..., n) of one dimension, frame (..., rows, n), shapes that broadcast."""
    dt = result_dtype(*(a for a in (l, v, frame) if a is not None))
    l = _as_float(l, "l (light direction)", dt)
    frame = _as_float(frame, frame_label, dt)
    n = _check_vector(l, "l (light direction)")
    shapes = [l.shape[:-1]]
    if v is not None:
        v = _as_float(v, "v (view direction)", dt)
        if _check_vector(v, "v (view direction)") != n:
            raise ValueError(f"dimension mismatch: l has length {n} but v has length {v.shape[-1]}")
        shapes.append(v.shape[:-1])
    _check_frame(frame, frame_label, n)
    _check_broadcast(function, *shapes, frame.shape[:-2])
    return dt, l, v, frame


# ----------------------------------------------------------------------------- diffuse, eq. (1)


def diffuse(l, T) -> np.ndarray:
    """sin(alpha) = |l_N| for l (..., n) unit and T (..., k, n) orthonormal tangent rows (eq. 1).

    Computed as the norm of the explicit residual l - T^T (T l); clipped to [0, 1].
    """
    dt, l, _, T = _inputs("diffuse", "T (tangent frame)", T, l)
    s = _residual_norm(l, T, _project(l, T))
    return np.clip(s, 0.0, 1.0).astype(dt, copy=False)


def diffuse_from_normals(l, N) -> np.ndarray:
    """sin(alpha) = |l_N| = |N l| for N (..., c, n) orthonormal normal rows (eq. 1).

    Cheaper than :func:`diffuse` when the codimension c is smaller than k; clipped to [0, 1].
    """
    dt, l, _, N = _inputs("diffuse_from_normals", "N (normal frame)", N, l)
    a = _project(l, N)
    return np.clip(np.sqrt(_dot(a, a)), 0.0, 1.0).astype(dt, copy=False)


# ----------------------------------------------------------------------------- specular, eqs. (2)-(3)


def specular(l, v, T) -> np.ndarray:
    """S = |l_N||v_N| - l_T . v_T, the cosine between v and the nearest reflection (eqs. 2-3).

    l, v (..., n) unit, toward light and eye; T (..., k, n) orthonormal tangent rows. Unclamped
    (the caller applies clamp(S)^e), clipped to [-1, 1]. No division: v inside T needs no special case.
    """
    dt, l, v, T = _inputs("specular", "T (tangent frame)", T, l, v)
    lt = _project(l, T)
    vt = _project(v, T)
    s = _residual_norm(l, T, lt) * _residual_norm(v, T, vt) - _dot(lt, vt)
    return np.clip(s, -1.0, 1.0).astype(dt, copy=False)


def specular_from_normals(l, v, N) -> np.ndarray:
    """S = |N l||N v| - (l . v - (N l).(N v)) for N (..., c, n) orthonormal normal rows (eqs. 2-3).

    Same value as :func:`specular` (l_T . v_T = l . v - l_N . v_N); clipped to [-1, 1].
    """
    dt, l, v, N = _inputs("specular_from_normals", "N (normal frame)", N, l, v)
    ln = _project(l, N)
    vn = _project(v, N)
    s = np.sqrt(_dot(ln, ln) * _dot(vn, vn)) - (_dot(l, v) - _dot(ln, vn))
    return np.clip(s, -1.0, 1.0).astype(dt, copy=False)


# ----------------------------------------------------------------------------- compensation, eq. (5)


def _check_p(p, c: int) -> float:
    p = real_number(p, "p")
    if c + p <= 0:
        raise ValueError(f"p must exceed -c = {-c} for the mean to exist, got {p}")
    return p


def log_mean_diffuse(k, n, p=1.0) -> float:
    """log of mean_p(k, n) = Gamma((c+p)/2) Gamma(n/2) / (Gamma(c/2) Gamma((n+p)/2)) (eq. 5)."""
    k, n = _check_kn(k, n)
    c = n - k
    p = _check_p(p, c)
    return math.lgamma((c + p) / 2) + math.lgamma(n / 2) - math.lgamma(c / 2) - math.lgamma((n + p) / 2)


def mean_diffuse(k, n, p=1.0) -> float:
    """Mean of sin^p(alpha) over l uniform on S^(n-1), closed form with lgamma (eq. 5).

    |l_N|^2 ~ Beta(c/2, k/2), so mean_p = Gamma((c+p)/2) Gamma(n/2) / (Gamma(c/2) Gamma((n+p)/2)).
    """
    return math.exp(log_mean_diffuse(k, n, p))


@functools.lru_cache(maxsize=None)
def _solve_exponent(k: int, n: int) -> float:
    c = n - k
    target = math.log(0.5)
    lg_n, lg_c = math.lgamma(n / 2), math.lgamma(c / 2)

    def f(p: float) -> float:  # strictly decreasing in p, f(0) = -log 2 > 0
        return math.lgamma((c + p) / 2) + lg_n - lg_c - math.lgamma((n + p) / 2) - target

    lo, hi = 0.0, 1.0
    while f(hi) > 0.0:
        lo, hi = hi, 2.0 * hi
        if hi > 1e12:  # pragma: no cover - cannot happen for finite k < n
            raise ValueError(f"compensation exponent for k={k}, n={n} did not bracket")
    f_lo, f_hi = f(lo), f(hi)
    # Illinois-modified regula falsi with bisection safeguard; converges to full double precision.
    side = 0
    for _ in range(200):
        if hi - lo <= 4e-16 * max(1.0, hi):
            break
        x = hi - f_hi * (hi - lo) / (f_hi - f_lo)
        if not lo < x < hi:
            x = 0.5 * (lo + hi)
        fx = f(x)
        if fx == 0.0:
            return x
        if fx > 0.0:
            lo, f_lo = x, fx
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            hi, f_hi = x, fx
            if side == 1:
                f_lo *= 0.5
            side = 1
    return 0.5 * (lo + hi)


def compensation_exponent(k, n) -> float:
    """p(k, n) > 0 with mean_p(k, n) = 1/2, the mean of a surface in 3-space (eq. 5, Table 1).

    Solved in log space on the lgamma form by bracketing and safeguarded regula falsi; cached.
    Raises ValueError unless k, n are integers with 1 <= k < n.
    """
    k, n = _check_kn(k, n)
    return _solve_exponent(k, n)


def diffuse_exponent(compensation, custom, k, n) -> float:
    """The diffuse exponent p an object's Compensation setting asks for (eq. 5): 'AUTO' gives
    p(k, n), 'CUSTOM' the ``custom`` exponent (floored at 1e-6, as p must be > 0), 'NONE' 1."""
    if compensation == "AUTO":
        return compensation_exponent(k, n)
    if compensation == "CUSTOM":
        return max(float(custom), 1e-6)
    if compensation != "NONE":
        raise ValueError(f"compensation must be 'NONE', 'AUTO' or 'CUSTOM', got {compensation!r}")
    return 1.0


def compensated_diffuse(sin_alpha, p) -> np.ndarray:
    """sin^p(alpha), the compensated diffuse factor (eq. 5 applied to eq. 1); result in [0, 1]."""
    s = _as_float(sin_alpha, "sin_alpha")
    p = real_number(p, "exponent p", lo=0, lo_open=True)
    if np.any(s < 0) or np.any(s > 1):
        raise ValueError("sin_alpha must lie in [0, 1]")
    return np.power(s, s.dtype.type(p))


# ----------------------------------------------------------------------------- eqs. (6)-(8)


def conditioning(normal, l) -> np.ndarray:
    """clamp(n . l) = max(n . l, 0): self-shadowing inherited from the underlying surface (eq. 6).

    normal, l (..., n) unit; result in [0, 1].
    """
    dt = result_dtype(normal, l)
    nrm = _as_float(normal, "normal (surface normal)", dt)
    l = _as_float(l, "l (light direction)", dt)
    if _check_vector(nrm, "normal") != _check_vector(l, "l"):
        raise ValueError(f"dimension mismatch: normal has length {nrm.shape[-1]}, l has {l.shape[-1]}")
    _check_broadcast("conditioning", nrm.shape[:-1], l.shape[:-1])
    return np.clip(_dot(nrm, l), 0.0, 1.0).astype(dt, copy=False)


# Floor for sin(alpha) in a path length h / sin: its reciprocal (1e30) is finite in float32.
SIN_FLOOR = 1e-30


def attenuation(h, sin_in, sin_out, rho) -> np.ndarray:
    """(1 - rho)^(h/sin_in + h/sin_out), light crossing a fur coat of thickness h (eqs. 7-8).

    Evaluated as exp((h/sin_in + h/sin_out) * log1p(-rho)) with the sines floored at 1e-30, so h = 0,
    rho = 0, rho -> 1 and sin -> 0 all give finite values in [0, 1] (never 0 * inf).
    h >= 0 (thickness above the point), sin_in = |n . l|, sin_out = |n . v|, rho in [0, 1).
    """
    dt = result_dtype(h, sin_in, sin_out)
    h = _as_float(h, "h (coat thickness)", dt)
    si = _as_float(sin_in, "sin_in", dt)
    so = _as_float(sin_out, "sin_out", dt)
    r = _as_float(rho, "rho (density)", np.float64)
    if np.any(h < 0):
        raise ValueError("h (coat thickness above the point) must be >= 0")
    if np.any(r < 0) or np.any(r >= 1):
        raise ValueError("rho (density) must lie in [0, 1)")
    _check_broadcast("attenuation", h.shape, si.shape, so.shape, r.shape)
    log_keep = np.log1p(-r).astype(dt)  # in (-inf, 0], finite because rho < 1 (computed in float64)
    tiny = SIN_FLOOR
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        d = h / np.maximum(np.abs(si), tiny) + h / np.maximum(np.abs(so), tiny)
        # d may overflow to inf only when h > 0; then d * log_keep is -inf (or nan if rho == 0).
        e = d * log_keep
        e = np.where(log_keep == 0, dt.type(0), e)
        out = np.exp(e)
    return np.clip(out, 0.0, 1.0).astype(dt, copy=False)
