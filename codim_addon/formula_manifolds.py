"""k-manifolds in n-space from coordinate formulas (MODEL.md, "Geometry of the paper's figures"):
:func:`parametric` compiles one formula string per coordinate in u (and v for a surface) with
:mod:`formula`, samples them on a grid of the parameter ranges (closed parameters wrap and must
agree at their ends, which is checked), and returns a :class:`sampled.Sampled` whose derivatives are
exact (forward-mode automatic differentiation in the formula evaluator); samples where a formula or
its derivative is not finite are refused with the first offending parameter values. ``geometry``
re-exports :func:`parametric` beside the paper's own generators.
"""

from __future__ import annotations

from numbers import Integral

import numpy as np

from .arrays import integer
from .formula import compile_formula
from .sampled import TWO_PI, Sampled, grid, grid_surface

__all__ = ["parametric"]


def parametric(formulas, *, k=None, ranges=None, resolution=64, closed=None) -> Sampled:
    """A k-manifold (k = 1 or 2) in n-space, n = len(formulas), 2 <= n <= 8, k < n, from coordinate
    formula strings in u (and v for k = 2) compiled by :mod:`formula` (MODEL.md, "Geometry").
    Derivatives are exact, by forward-mode automatic differentiation in the formula evaluator.
    ranges: k pairs (lo, hi), default (0, 2 pi); resolution: int or k ints (samples per
    parameter); closed: k bools, default False. A closed parameter is sampled without its end
    point and its topology wraps; the formulas must then agree at lo and hi (checked).
    k defaults to 2 when any formula uses v, else 1."""
    if isinstance(formulas, str) or not hasattr(formulas, "__len__"):
        raise ValueError("formulas must be a sequence of formula strings, one per coordinate")
    n = len(formulas)
    if not 2 <= n <= 8:
        raise ValueError(f"parametric needs 2 to 8 coordinate formulas, got {n}")
    compiled = [compile_formula(f, ("u", "v")) for f in formulas]
    k = _formula_k(compiled, k, n)
    ranges, res, closed = _parametric_sampling(k, ranges, resolution, closed)
    axes = [lo + (hi - lo) * np.arange(m) / (m if c else m - 1) for (lo, hi), m, c in zip(ranges, res, closed)]
    uu, vv = (axes[0], np.zeros_like(axes[0])) if k == 1 else grid(axes[0], axes[1])
    points, derivs = _evaluate_all(compiled, uu, vv, k)
    _check_closed(compiled, k, axes, ranges, closed, float(np.abs(points).max()))
    if k == 1:
        return Sampled(
            points=points,
            derivatives=derivs,
            params=uu[:, None],
            counts=np.array([len(uu)], dtype=np.int32),
            cyclic=closed[0],
        )
    return grid_surface(points, derivs, uu, vv, res[0], res[1], closed[0], closed[1])


def _formula_k(compiled, k, n):
    """The manifold dimension: 1 or 2, below n; by default 2 when any formula uses v."""
    uses_v = any("v" in f.variables_used for f in compiled)
    if k is None:
        k = 2 if uses_v else 1
    if k not in (1, 2) or isinstance(k, bool):
        raise ValueError(f"k must be 1 or 2, got {k!r}")
    if k >= n:
        raise ValueError(f"k={k} must be less than n={n}")
    if k == 1 and uses_v:
        bad = next(f.text for f in compiled if "v" in f.variables_used)
        raise ValueError(f"formula {bad!r} uses v, but a curve (k=1) has only u")
    return k


def _parametric_sampling(k, ranges, resolution, closed):
    """:func:`parametric`'s ranges, resolution and closed flags, one per parameter, checked."""
    if ranges is None:
        ranges = [(0.0, TWO_PI)] * k
    ranges = [tuple(map(float, r)) for r in ranges]
    if len(ranges) != k or any(len(r) != 2 for r in ranges):
        raise ValueError(f"ranges must be {k} pairs (lo, hi)")
    for lo, hi in ranges:
        if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
            raise ValueError(f"range ({lo}, {hi}) must be finite with hi > lo")
    if isinstance(resolution, Integral):
        resolution = (resolution,) * k
    resolution = tuple(resolution)
    if len(resolution) != k:
        raise ValueError(f"resolution must be an int or {k} ints")
    res = tuple(integer(r, "resolution", 3) for r in resolution)
    if closed is None:
        closed = (False,) * k
    elif isinstance(closed, bool):
        closed = (closed,) * k
    closed = tuple(bool(c) for c in closed)
    if len(closed) != k:
        raise ValueError(f"closed must be a bool or {k} bools")
    return ranges, res, closed


def _check_closed(compiled, k, axes, ranges, closed, largest):
    """A closed parameter's formulas must agree at its lo and hi (within 1e-6 of the largest
    coordinate, at least 1)."""
    for axis, ((lo, hi), c) in enumerate(zip(ranges, closed)):
        if not c:
            continue
        other = axes[1 - axis] if k == 2 else np.zeros(1)
        a_u, a_v = (np.full_like(other, lo), other) if axis == 0 else (other, np.full_like(other, lo))
        b_u, b_v = (np.full_like(other, hi), other) if axis == 0 else (other, np.full_like(other, hi))
        pa, _ = _evaluate_all(compiled, a_u, a_v, k)
        pb, _ = _evaluate_all(compiled, b_u, b_v, k)
        if not np.allclose(pa, pb, rtol=0.0, atol=1e-6 * max(1.0, largest)):
            name = "uv"[axis]
            raise ValueError(f"closed={closed}: the formulas differ at {name}={lo:g} and {name}={hi:g}")


def _evaluate_all(compiled, uu, vv, k):
    values, du, dv = zip(*(f.evaluate(uu, vv) for f in compiled))
    points = np.stack(values, axis=1)
    derivs = np.stack([np.stack(du, axis=1), np.stack(dv, axis=1)][:k], axis=1)
    bad = ~np.all(np.isfinite(points), axis=1) | ~np.all(np.isfinite(derivs), axis=(1, 2))
    if np.any(bad):
        idx = int(np.flatnonzero(bad)[0])
        where = f"u={uu[idx]:g}" + (f", v={vv[idx]:g}" if k == 2 else "")
        raise ValueError(f"the formulas or their derivatives are not finite at {where} ({int(bad.sum())} samples)")
    return points, derivs
