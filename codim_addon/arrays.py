"""Input checks every engine module shares, so every public function reports bad input the same
way (docs/ARCHITECTURE.md, "Conventions"): real arrays kept in float32 or float64 (other real
dtypes become float64) with finite values, real numbers in a range, integers with a minimum. Each
failure is a ValueError that names the argument, in one wording per kind of failure:
``<name> must be a real numeric array, got dtype ...``, ``<name> must be a 2-D array, got shape ...``,
``<name> contains non-finite values (NaN or inf) in N row(s)``,
``<name> must be a finite real number >= lo and < hi, got ...``, ``<name> must be an integer >= m, got ...``.
Also the frame builders' tolerance check and the row norm they share (summed as np.linalg.norm does).
"""

from numbers import Integral, Real

import numpy as np


def as_float(x, name):
    """``x`` as a float32 or float64 array (kept as it is when it already is one; integers and
    other real dtypes become float64). ValueError for non-real input."""
    a = np.asarray(x)
    if a.dtype in (np.float32, np.float64):
        return a
    if a.dtype.kind in "biuf":
        return a.astype(np.float64)
    raise ValueError(f"{name} must be a real numeric array, got dtype {a.dtype}")


def check_finite(a, name):
    """ValueError naming ``name`` and how many rows (first axis) hold NaN or inf."""
    if a.size and not np.all(np.isfinite(a)):
        flat = np.atleast_1d(a)
        rows = int(np.count_nonzero(~np.isfinite(flat.reshape(flat.shape[0], -1)).all(axis=1)))
        raise ValueError(f"{name} contains non-finite values (NaN or inf) in {rows} row(s)")


def real_array(x, name, dtype=None, ndim=None):
    """``x`` as a finite real array (:func:`as_float`, then ``dtype`` when given, without a copy
    when it already has it), of ``ndim`` dimensions when given."""
    a = as_float(x, name)
    if dtype is not None:
        a = a.astype(dtype, copy=False)
    if ndim is not None and a.ndim != ndim:
        raise ValueError(f"{name} must be a {ndim}-D array, got shape {a.shape}")
    check_finite(a, name)
    return a


def _bound(value):
    return f"{value:g}" if isinstance(value, float) else str(value)


def real_number(x, name, *, lo=None, lo_open=False, hi=None, hi_open=False):
    """``x`` as a float: a finite real number (not a bool) with lo <= x (lo < x when ``lo_open``)
    and x <= hi (x < hi when ``hi_open``) for the bounds given."""
    ok = not isinstance(x, bool) and isinstance(x, Real) and np.isfinite(x)
    if ok and lo is not None:
        ok = x > lo if lo_open else x >= lo
    if ok and hi is not None:
        ok = x < hi if hi_open else x <= hi
    if not ok:
        bounds = []
        if lo is not None:
            bounds.append(f"{'>' if lo_open else '>='} {_bound(lo)}")
        if hi is not None:
            bounds.append(f"{'<' if hi_open else '<='} {_bound(hi)}")
        text = (" " + " and ".join(bounds)) if bounds else ""
        raise ValueError(f"{name} must be a finite real number{text}, got {x!r}")
    return float(x)


def integer(x, name, minimum):
    """``x`` as an int: an integer (not a bool) >= ``minimum``."""
    if isinstance(x, bool) or not isinstance(x, Integral) or x < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {x!r}")
    return int(x)


def check_tol(tol, dtype):
    """``tol`` as a finite float >= 0, or sqrt(eps) of ``dtype`` when None."""
    if tol is None:
        return float(np.sqrt(np.finfo(dtype).eps))
    tol = float(tol)
    if not (np.isfinite(tol) and tol >= 0.0):
        raise ValueError(f"tol must be a finite number >= 0, got {tol}")
    return tol


def norm_rows(v, n):
    """sqrt(v[0]**2 + v[1]**2 + ...) over the leading axis, summed in the order np.linalg.norm uses
    along a short last axis."""
    out = v[0] * v[0]
    for j in range(1, n):
        out += v[j] * v[j]
    return np.sqrt(out, out=out)
