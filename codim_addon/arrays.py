"""Input checks the engine's modules share: real arrays kept in float32 or float64 (other real
dtypes become float64), and finite values, each failure a ValueError that names the argument, so
every public function reports bad input the same way (ARCHITECTURE.md, "Conventions")."""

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
        rows = int(np.count_nonzero(~np.isfinite(a.reshape(a.shape[0], -1)).all(axis=1)))
        raise ValueError(f"{name} contains non-finite values (NaN or inf) in {rows} row(s)")
