"""The forward-mode rules of ``formula``'s compiler: each takes compiled nodes or (value,
derivatives) pairs and returns one, the derivatives exact (the chain rule per operator and
function, literal zeros skipped); non-differentiable functions take a subgradient (``abs`` 0 at 0,
``min``/``max`` the selected argument, ``%`` the derivative of ``x - y * floor(x / y)``).
"""

import numpy as np


def _scale(derivs, factor):
    return tuple(d * factor if not _is_zero(d) else 0.0 for d in derivs)


def _is_zero(d):
    return isinstance(d, float) and d == 0.0


def _combine(da, fa, db, fb):
    """fa * da + fb * db elementwise, skipping literal zeros."""
    out = []
    for x, y in zip(da, db):
        zx, zy = _is_zero(x), _is_zero(y)
        if zx and zy:
            out.append(0.0)
        elif zy:
            out.append(fa * x)
        elif zx:
            out.append(fb * y)
        else:
            out.append(fa * x + fb * y)
    return tuple(out)


def neg(a):
    return -a[0], _scale(a[1], -1.0)


def add(a, b):
    return a[0] + b[0], _combine(a[1], 1.0, b[1], 1.0)


def sub(a, b):
    return a[0] - b[0], _combine(a[1], 1.0, b[1], -1.0)


def mul(a, b):
    return a[0] * b[0], _combine(a[1], b[0], b[1], a[0])


def div(a, b):
    q = np.divide(a[0], b[0])
    inv = np.divide(1.0, b[0])
    return q, _combine(a[1], inv, b[1], -q * inv)


def power(a, b):
    # General x ** y: d = y x^(y-1) dx + x^y log(x) dy.
    value = np.power(a[0], b[0])
    da = b[0] * np.power(a[0], b[0] - 1.0)
    if all(_is_zero(d) for d in b[1]):
        return value, _scale(a[1], da)
    return value, _combine(a[1], da, b[1], value * np.log(a[0]))


def power_const(fa, c):
    if c == 0.0:

        def one(env):
            x, dx = fa(env)
            return np.ones_like(np.asarray(x, dtype=np.float64)), tuple(0.0 for _ in dx)

        return one
    if c == 1.0:
        return fa
    if c == 2.0:

        def square(env):
            x, dx = fa(env)
            return x * x, _scale(dx, 2.0 * x)

        return square

    def power(env):
        x, dx = fa(env)
        return np.power(x, c), _scale(dx, c * np.power(x, c - 1.0))

    return power


def mod(a, b):
    q = np.floor(np.divide(a[0], b[0]))
    return np.mod(a[0], b[0]), _combine(a[1], 1.0, b[1], -q)


def _atan2(a, b):
    y, x = a[0], b[0]
    r2 = y * y + x * x
    return np.arctan2(y, x), _combine(a[1], np.divide(x, r2), b[1], np.divide(-y, r2))


def _hypot(a, b):
    h = np.hypot(a[0], b[0])
    return h, _combine(a[1], np.divide(a[0], h), b[1], np.divide(b[0], h))


def selector(pick, ufunc):
    # value by the ufunc (NaN propagates like numpy); derivative of the selected argument
    def select(a, b):
        take_b = pick(b[0], a[0])
        value = ufunc(a[0], b[0])
        return value, _combine(a[1], np.where(take_b, 0.0, 1.0), b[1], np.where(take_b, 1.0, 0.0))

    return select


def binary(impl, fa, fb):
    return lambda env: impl(fa(env), fb(env))


def unary(rule, fa):
    def apply(env):
        x, dx = fa(env)
        value, slope = rule(x)
        return value, _scale(dx, slope)

    return apply


def _r_sin(x):
    return np.sin(x), np.cos(x)


def _r_cos(x):
    return np.cos(x), -np.sin(x)


def _r_tan(x):
    t = np.tan(x)
    return t, 1.0 + t * t


def _r_asin(x):
    return np.arcsin(x), 1.0 / np.sqrt(1.0 - x * x)


def _r_acos(x):
    return np.arccos(x), -1.0 / np.sqrt(1.0 - x * x)


def _r_atan(x):
    return np.arctan(x), 1.0 / (1.0 + x * x)


def _r_sinh(x):
    return np.sinh(x), np.cosh(x)


def _r_cosh(x):
    return np.cosh(x), np.sinh(x)


def _r_tanh(x):
    t = np.tanh(x)
    return t, 1.0 - t * t


def _r_exp(x):
    y = np.exp(x)
    return y, y


def _r_log(x):
    return np.log(x), np.divide(1.0, x)


def _r_sqrt(x):
    y = np.sqrt(x)
    return y, np.divide(0.5, y)


def _r_abs(x):
    return np.abs(x), np.sign(x)


UNARY = {
    "sin": _r_sin,
    "cos": _r_cos,
    "tan": _r_tan,
    "asin": _r_asin,
    "acos": _r_acos,
    "atan": _r_atan,
    "sinh": _r_sinh,
    "cosh": _r_cosh,
    "tanh": _r_tanh,
    "exp": _r_exp,
    "log": _r_log,
    "sqrt": _r_sqrt,
    "abs": _r_abs,
}

BINARY = {"atan2": _atan2, "hypot": _hypot}
