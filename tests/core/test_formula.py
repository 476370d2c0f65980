"""Tests for codim_addon.formula: values and forward-mode derivatives against numpy, and refusal of
every construct outside the safe subset."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from codim_addon import formula
from codim_addon.formula import compile_formula

RNG = np.random.default_rng(1)
U = RNG.uniform(0.2, 0.9, 200)
V = RNG.uniform(0.2, 0.9, 200)

# (text, value(u, v), d/du, d/dv)
CASES = [
    ("u", lambda u, v: u, lambda u, v: 1 + 0 * u, lambda u, v: 0 * u),
    ("3", lambda u, v: 3 + 0 * u, lambda u, v: 0 * u, lambda u, v: 0 * u),
    ("-u + 2*v", lambda u, v: -u + 2 * v, lambda u, v: -1 + 0 * u, lambda u, v: 2 + 0 * u),
    ("u*v", lambda u, v: u * v, lambda u, v: v, lambda u, v: u),
    ("u/v", lambda u, v: u / v, lambda u, v: 1 / v, lambda u, v: -u / v**2),
    ("u**3", lambda u, v: u**3, lambda u, v: 3 * u**2, lambda u, v: 0 * u),
    ("u**-2.5", lambda u, v: u**-2.5, lambda u, v: -2.5 * u**-3.5, lambda u, v: 0 * u),
    ("u**v", lambda u, v: u**v, lambda u, v: v * u ** (v - 1), lambda u, v: u**v * np.log(u)),
    ("2**u", lambda u, v: 2**u, lambda u, v: 2**u * np.log(2), lambda u, v: 0 * u),
    ("u % 0.3", lambda u, v: np.mod(u, 0.3), lambda u, v: 1 + 0 * u, lambda u, v: 0 * u),
    (
        "sin(u)*cos(v)",
        lambda u, v: np.sin(u) * np.cos(v),
        lambda u, v: np.cos(u) * np.cos(v),
        lambda u, v: -np.sin(u) * np.sin(v),
    ),
    ("tan(u)", lambda u, v: np.tan(u), lambda u, v: 1 / np.cos(u) ** 2, lambda u, v: 0 * u),
    (
        "asin(u) + acos(v)",
        lambda u, v: np.arcsin(u) + np.arccos(v),
        lambda u, v: 1 / np.sqrt(1 - u**2),
        lambda u, v: -1 / np.sqrt(1 - v**2),
    ),
    (
        "atan(u*v)",
        lambda u, v: np.arctan(u * v),
        lambda u, v: v / (1 + (u * v) ** 2),
        lambda u, v: u / (1 + (u * v) ** 2),
    ),
    ("atan2(v, u)", lambda u, v: np.arctan2(v, u), lambda u, v: -v / (u**2 + v**2), lambda u, v: u / (u**2 + v**2)),
    (
        "sinh(u) + cosh(v) + tanh(u)",
        lambda u, v: np.sinh(u) + np.cosh(v) + np.tanh(u),
        lambda u, v: np.cosh(u) + 1 - np.tanh(u) ** 2,
        lambda u, v: np.sinh(v),
    ),
    ("exp(u*v)", lambda u, v: np.exp(u * v), lambda u, v: v * np.exp(u * v), lambda u, v: u * np.exp(u * v)),
    ("log(u)", lambda u, v: np.log(u), lambda u, v: 1 / u, lambda u, v: 0 * u),
    ("sqrt(u + v)", lambda u, v: np.sqrt(u + v), lambda u, v: 0.5 / np.sqrt(u + v), lambda u, v: 0.5 / np.sqrt(u + v)),
    ("abs(u - v)", lambda u, v: np.abs(u - v), lambda u, v: np.sign(u - v), lambda u, v: -np.sign(u - v)),
    ("hypot(u, v)", lambda u, v: np.hypot(u, v), lambda u, v: u / np.hypot(u, v), lambda u, v: v / np.hypot(u, v)),
    ("min(u, v)", lambda u, v: np.minimum(u, v), lambda u, v: (u <= v) * 1.0, lambda u, v: (v < u) * 1.0),
    (
        "max(u, v, 0.5)",
        lambda u, v: np.maximum(np.maximum(u, v), 0.5),
        lambda u, v: ((u >= v) & (u >= 0.5)) * 1.0,
        lambda u, v: ((v > u) & (v >= 0.5)) * 1.0,
    ),
    ("pi*u + tau + e", lambda u, v: np.pi * u + 2 * np.pi + np.e, lambda u, v: np.pi + 0 * u, lambda u, v: 0 * u),
    (
        "(1.5 + 0.75*cos(v))*cos(u)",
        lambda u, v: (1.5 + 0.75 * np.cos(v)) * np.cos(u),
        lambda u, v: -(1.5 + 0.75 * np.cos(v)) * np.sin(u),
        lambda u, v: -0.75 * np.sin(v) * np.cos(u),
    ),
    ("u**0", lambda u, v: 1 + 0 * u, lambda u, v: 0 * u, lambda u, v: 0 * u),
]


@pytest.mark.parametrize("text, f, fu, fv", CASES, ids=[c[0] for c in CASES])
def test_values_and_derivatives(text, f, fu, fv):
    value, du, dv = compile_formula(text).evaluate(U, V)
    for got, want in ((value, f(U, V)), (du, fu(U, V)), (dv, fv(U, V))):
        assert got.shape == U.shape and got.dtype == np.float64
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_broadcasting_and_variables_used():
    f = compile_formula("sin(u)")
    value, du, dv = f.evaluate(np.zeros((3, 1)), np.zeros(4))
    assert value.shape == du.shape == dv.shape == (3, 4)
    assert f.variables_used == ("u",)
    assert compile_formula("2").variables_used == ()
    assert compile_formula("u*v").variables_used == ("u", "v")
    assert f.text == "sin(u)"


def test_custom_variables():
    f = compile_formula("t**2", variables=("t",))
    value, dt = f.evaluate(np.array([3.0]))
    assert value[0] == 9.0 and dt[0] == 6.0
    with pytest.raises(ValueError, match="not allowed"):
        compile_formula("u", variables=("t",))
    with pytest.raises(ValueError, match="evaluate"):
        f.evaluate(1.0, 2.0)
    with pytest.raises(ValueError, match="clashes"):
        compile_formula("pi", variables=("pi",))


def test_domain_errors_give_nan_without_warnings():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        value, du, _ = compile_formula("sqrt(u) + log(u)").evaluate(np.array([-1.0, 4.0]), 0.0)
    assert np.isnan(value[0]) and value[1] == pytest.approx(2 + math.log(4))
    assert du[1] == pytest.approx(0.25 + 0.25)


REFUSED = [
    ("x.__class__", "attribute access is not allowed"),
    ("u.real", "attribute access is not allowed"),
    ("().__class__.__bases__", "tuples are not allowed|attribute access"),
    ("__import__('os')", "function '__import__' is not allowed"),
    ("__import__", "name '__import__' is not allowed"),
    ("eval('1')", "function 'eval' is not allowed"),
    ("open('/etc/passwd')", "function 'open' is not allowed"),
    ("lambda: 1", "lambda is not allowed"),
    ("u[0]", "subscripts are not allowed"),
    ("[u for u in v]", "comprehensions are not allowed"),
    ("(u for u in v)", "comprehensions are not allowed"),
    ("{u: 1 for u in v}", "comprehensions are not allowed"),
    ("x", "name 'x' is not allowed"),
    ("sin", "is a function"),
    ("'text'", "strings are not allowed"),
    ("b'bytes'", "strings are not allowed"),
    ("f'{u}'", "strings are not allowed"),
    ("sin(x=u)", "keyword arguments are not allowed"),
    ("sin(*u)", "starred arguments are not allowed"),
    ("u(1)", "'u' is not a function"),
    ("(u)(1)", "'u' is not a function"),
    ("sin(u)(1)", "only calls of named functions"),
    ("u < v", "comparisons are not allowed"),
    ("u and v", "boolean operators are not allowed"),
    ("u if v else 1", "conditional expressions are not allowed"),
    ("(w := 1)", "assignment expressions are not allowed"),
    ("u // v", "operator '//' is not allowed"),
    ("u @ v", "operator '@' is not allowed"),
    ("u ^ v", "operator '\\^' is not allowed"),
    ("~u", "operator '~' is not allowed"),
    ("not u", "operator 'not' is not allowed"),
    ("[u, v]", "lists are not allowed"),
    ("{u}", "sets are not allowed"),
    ("True", "constant True is not allowed"),
    ("None", "constant None is not allowed"),
    ("1j", "complex numbers are not allowed"),
    ("u ** 1000", "exponent 1000 is too large"),
    ("u ** (10 ** 10)", "exponent .* is too large"),
    ("1" + "0" * 400, "numeric literal is too large"),
    ("1/0", "constant subexpression is not finite"),
    ("log(0)", "constant subexpression is not finite"),
    ("sin(u, v)", r"sin\(\) takes 1 arguments, got 2"),
    ("min(u)", r"min\(\) takes at least 2 arguments"),
    ("u +", "syntax error"),
    ("u = 1", "syntax error"),
    ("import os", "syntax error"),
    ("", "empty"),
    ("   ", "empty"),
    ("+".join(["u"] * 400), "nested deeper than"),
    ("-" * 60 + "u", "nested deeper than"),
    ("sin(" * 60 + "u" + ")" * 60, "nested deeper than"),
    ("u + " * 300 + "u", "longer than 1000 characters"),
]


@pytest.mark.parametrize("text, message", REFUSED, ids=[r[0][:30] for r in REFUSED])
def test_refuses_unsafe_constructs(text, message):
    with pytest.raises(ValueError, match=message) as info:
        compile_formula(text)
    assert str(info.value).startswith("formula")


def test_refusal_message_names_the_formula():
    with pytest.raises(ValueError) as info:
        compile_formula("x.__class__")
    assert str(info.value) == "formula 'x.__class__': attribute access is not allowed"


def test_non_string_refused():
    with pytest.raises(ValueError, match="must be a string"):
        compile_formula(42)


def test_no_eval_in_module():
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(formula))
    called = {node.func.id for node in ast.walk(tree) if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)}
    assert not called & {"eval", "exec", "compile", "__import__", "getattr"}


# ---- random expression trees ---------------------------------------------------------------

# (formula template, numpy reference) for smooth functions, then non-smooth ones
SMOOTH_UNARY = [
    ("sin({})", np.sin),
    ("cos({})", np.cos),
    ("exp({})", np.exp),
    ("tanh({})", np.tanh),
    ("atan({})", np.arctan),
    ("-({})", np.negative),
    ("sinh({})", np.sinh),
]
ROUGH_UNARY = [
    ("sqrt({})", np.sqrt),
    ("log({})", np.log),
    ("abs({})", np.abs),
    ("tan({})", np.tan),
    ("asin({})", np.arcsin),
    ("acos({})", np.arccos),
    ("cosh({})", np.cosh),
]
SMOOTH_BINARY = [
    ("({}) + ({})", np.add),
    ("({}) - ({})", np.subtract),
    ("({}) * ({})", np.multiply),
]
ROUGH_BINARY = [
    ("({}) / ({})", np.divide),
    ("({}) ** 2", lambda a, b: a**2),
    ("atan2({}, {})", np.arctan2),
    ("hypot({}, {})", np.hypot),
    ("min({}, {})", np.minimum),
    ("max({}, {})", np.maximum),
    ("({}) % 1.5", lambda a, b: np.mod(a, 1.5)),
]


def trees(smooth_only):
    unary = SMOOTH_UNARY + ([] if smooth_only else ROUGH_UNARY)
    binary = SMOOTH_BINARY + ([] if smooth_only else ROUGH_BINARY)
    leaves = st.sampled_from(
        [
            ("u", lambda u, v: u),
            ("v", lambda u, v: v),
            ("0.5", lambda u, v: 0.5 + 0 * u),
            ("pi", lambda u, v: np.pi + 0 * u),
            ("2", lambda u, v: 2.0 + 0 * u),
        ]
    )

    def extend(children):
        un = st.tuples(st.sampled_from(unary), children).map(
            lambda t: (t[0][0].format(t[1][0]), lambda u, v, f=t[0][1], g=t[1][1]: f(g(u, v)))
        )
        bi = st.tuples(st.sampled_from(binary), children, children).map(
            lambda t: (
                t[0][0].format(t[1][0], t[2][0]),
                lambda u, v, f=t[0][1], a=t[1][1], b=t[2][1]: f(a(u, v), b(u, v)),
            )
        )
        return un | bi

    return st.recursive(leaves, extend, max_leaves=6)


GRID_U, GRID_V = np.meshgrid(np.linspace(-1.3, 1.7, 23), np.linspace(-0.9, 1.1, 19))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(trees(smooth_only=False))
def test_random_trees_match_numpy(tree):
    text, reference = tree
    try:
        f = compile_formula(text)
    except ValueError as exc:  # constant subtrees may fold to a non-finite value
        assert "constant subexpression is not finite" in str(exc)
        return
    with np.errstate(all="ignore"):
        want = np.broadcast_to(reference(GRID_U, GRID_V), GRID_U.shape)
    value, du, dv = f.evaluate(GRID_U, GRID_V)
    finite = np.isfinite(want)
    np.testing.assert_allclose(value[finite], want[finite], rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(np.isfinite(value), finite)
    assert du.shape == dv.shape == GRID_U.shape


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(trees(smooth_only=True))
def test_random_smooth_trees_derivatives_match_finite_differences(tree):
    text, reference = tree
    try:
        f = compile_formula(text)
    except ValueError as exc:  # e.g. exp(exp(exp(pi))) folds to a constant that overflows
        assert "constant subexpression is not finite" in str(exc)
        return
    u = GRID_U * 0.5
    v = GRID_V * 0.5
    value, du, dv = f.evaluate(u, v)
    h = 1e-6
    with np.errstate(all="ignore"):
        fd_u = (reference(u + h, v) - reference(u - h, v)) / (2 * h)
        fd_v = (reference(u, v + h) - reference(u, v - h)) / (2 * h)
    scale = 1.0 + np.abs(value)
    pairs = [(ad, np.broadcast_to(fd, u.shape)) for ad, fd in ((du, fd_u), (dv, fd_v))]
    oks = [np.isfinite(fd) & (np.abs(fd) < 1e6) for _, fd in pairs]
    # a derivative that overflows everywhere has nothing to compare: the case does not count as a pass
    assume(all(ok.any() for ok in oks))
    for (ad, fd), ok in zip(pairs, oks):
        np.testing.assert_allclose(ad[ok], fd[ok], rtol=1e-4, atol=1e-4 * scale[ok].max(initial=1.0))
