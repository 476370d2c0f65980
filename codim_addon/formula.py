"""Safe formula compiler for user-supplied parametric manifolds (MODEL.md, "Geometry of the paper's
figures": any k-manifold in n-space given by coordinate formulas of u[, v]). The text is parsed with
``ast.parse(text, mode='eval')`` and walked against a whitelist: numeric constants, the declared
variables (``u``, ``v`` by default), the constants ``pi``, ``e``, ``tau``, unary ``+``/``-``, binary
``+ - * / ** %`` and calls (positional arguments only) of the functions in :data:`FUNCTIONS`.
Anything else raises ``ValueError`` naming what was refused; user text is never passed to
``eval``, ``exec`` or ``compile``. The accepted tree is compiled into a tree of closures that
evaluates on numpy arrays in forward-mode automatic differentiation: every node returns its value
and its exact partial derivatives with respect to each variable. Constant subtrees are folded at
compile time. Non-differentiable functions use a subgradient: ``abs`` has derivative 0 at 0,
``min``/``max`` follow the selected argument (the first one on ties), ``%`` has the derivative of
``x - y * floor(x / y)`` away from its jumps. Outside a function's domain the value is NaN (numpy
semantics, warnings suppressed); callers decide whether that is an error.
"""

from __future__ import annotations

import ast
import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import derivatives

__all__ = [
    "CONSTANTS",
    "FUNCTIONS",
    "MAX_DEPTH",
    "MAX_EXPONENT",
    "MAX_LENGTH",
    "Formula",
    "compile_formula",
]

#: Longest accepted formula text, in characters.
MAX_LENGTH = 1000
#: Deepest accepted syntax tree (the expression node counts as depth 1).
MAX_DEPTH = 50
#: Largest accepted magnitude of a constant exponent in ``x ** c``.
MAX_EXPONENT = 100.0
#: Largest accepted magnitude of a numeric literal.
MAX_LITERAL = 1e300

#: Named constants a formula may use.
CONSTANTS = {"pi": math.pi, "e": math.e, "tau": math.tau}

# name -> (min arguments, max arguments or None for variadic)
FUNCTIONS = {
    "sin": (1, 1),
    "cos": (1, 1),
    "tan": (1, 1),
    "asin": (1, 1),
    "acos": (1, 1),
    "atan": (1, 1),
    "atan2": (2, 2),
    "sinh": (1, 1),
    "cosh": (1, 1),
    "tanh": (1, 1),
    "exp": (1, 1),
    "log": (1, 1),
    "sqrt": (1, 1),
    "abs": (1, 1),
    "hypot": (2, 2),
    "min": (2, None),
    "max": (2, None),
}

_BINOP_SYMBOL = {
    ast.Add: "+",
    ast.Sub: "-",
    ast.Mult: "*",
    ast.Div: "/",
    ast.Pow: "**",
    ast.Mod: "%",
    ast.FloorDiv: "//",
    ast.MatMult: "@",
    ast.LShift: "<<",
    ast.RShift: ">>",
    ast.BitOr: "|",
    ast.BitXor: "^",
    ast.BitAnd: "&",
}

# Refusal messages for node types with a friendlier name than the class name.
_REFUSED = {
    ast.Attribute: "attribute access is not allowed",
    ast.Subscript: "subscripts are not allowed",
    ast.Lambda: "lambda is not allowed",
    ast.ListComp: "comprehensions are not allowed",
    ast.SetComp: "comprehensions are not allowed",
    ast.DictComp: "comprehensions are not allowed",
    ast.GeneratorExp: "comprehensions are not allowed",
    ast.Compare: "comparisons are not allowed",
    ast.BoolOp: "boolean operators are not allowed",
    ast.IfExp: "conditional expressions are not allowed",
    ast.NamedExpr: "assignment expressions are not allowed",
    ast.JoinedStr: "strings are not allowed",
    ast.FormattedValue: "strings are not allowed",
    ast.Tuple: "tuples are not allowed",
    ast.List: "lists are not allowed",
    ast.Set: "sets are not allowed",
    ast.Dict: "dicts are not allowed",
    ast.Starred: "starred arguments are not allowed",
    ast.Slice: "slices are not allowed",
    ast.Await: "await is not allowed",
    ast.Yield: "yield is not allowed",
    ast.YieldFrom: "yield is not allowed",
}

# A node's compiled form: env -> (value, (d/dvar_0, d/dvar_1, ...)). Zero derivatives are 0.0.
_Node = Callable[[dict], tuple]


@dataclass(frozen=True)
class Formula:
    """A compiled formula. ``evaluate(*arrays)`` takes one array per declared variable (broadcast
    together) and returns ``(value, d value/d var_0, d value/d var_1, ...)`` as float64 arrays of
    the broadcast shape; with the default variables that is ``(value, d/du, d/dv)``."""

    text: str
    variables: tuple
    variables_used: tuple
    _fn: _Node = field(repr=False, compare=False)

    def evaluate(self, *args):
        """Value and partial derivatives at the given parameter arrays (MODEL.md, "Geometry")."""
        if len(args) != len(self.variables):
            raise ValueError(
                f"formula {_short(self.text)}: evaluate() takes {len(self.variables)} arrays "
                f"({', '.join(self.variables)}), got {len(args)}"
            )
        arrays = [np.asarray(a, dtype=np.float64) for a in args]
        shape = np.broadcast_shapes(*(a.shape for a in arrays))
        nvar = len(arrays)
        env = {}
        for i, (name, a) in enumerate(zip(self.variables, arrays)):
            env[name] = (a, tuple(1.0 if j == i else 0.0 for j in range(nvar)))
        with np.errstate(all="ignore"):
            value, derivs = self._fn(env)
        out = [np.array(np.broadcast_to(value, shape), dtype=np.float64)]
        out += [np.array(np.broadcast_to(d, shape), dtype=np.float64) for d in derivs]
        return tuple(out)


def _short(text: str) -> str:
    return repr(text if len(text) <= 60 else text[:57] + "...")


class _Refused(Exception):
    pass


def compile_formula(text: str, variables=("u", "v")) -> Formula:
    """Parse and compile ``text`` into a :class:`Formula` (safe subset described in the module
    docstring; MODEL.md, "Geometry of the paper's figures"). Raises ``ValueError`` naming the
    refused construct, e.g. ``formula 'x.__class__': attribute access is not allowed``."""
    if not isinstance(text, str):
        raise ValueError(f"formula must be a string, got {type(text).__name__}")
    variables = tuple(variables)
    if not variables:
        raise ValueError("compile_formula needs at least one variable")
    for name in variables:
        if not isinstance(name, str) or not name.isidentifier() or name.startswith("_"):
            raise ValueError(f"variable name {name!r} is not a plain identifier")
        if name in CONSTANTS or name in FUNCTIONS:
            raise ValueError(f"variable name {name!r} clashes with a constant or function")
    if len(set(variables)) != len(variables):
        raise ValueError(f"variable names {variables} are not distinct")
    if not text.strip():
        raise ValueError("formula is empty")
    if len(text) > MAX_LENGTH:
        raise ValueError(f"formula {_short(text)}: longer than {MAX_LENGTH} characters ({len(text)})")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ValueError(f"formula {_short(text)}: syntax error: {exc.msg}") from None
    except (RecursionError, MemoryError):
        raise ValueError(f"formula {_short(text)}: nested too deeply") from None
    depth = _depth(tree)
    if depth > MAX_DEPTH:
        raise ValueError(f"formula {_short(text)}: nested deeper than {MAX_DEPTH} ({depth})")
    compiler = _Compiler(variables)
    try:
        fn, _const = compiler.compile(tree.body)
    except _Refused as exc:
        raise ValueError(f"formula {_short(text)}: {exc}") from None
    used = tuple(name for name in variables if name in compiler.used)
    return Formula(text=text, variables=variables, variables_used=used, _fn=fn)


def _depth(tree) -> int:
    """Depth of an AST, iteratively (no recursion on hostile input)."""
    best = 0
    stack = [(tree, 1)]
    while stack:
        node, d = stack.pop()
        best = max(best, d)
        if best > MAX_DEPTH:
            return best
        stack.extend((child, d + 1) for child in ast.iter_child_nodes(node))
    return best


class _Compiler:
    """Compiles an AST into closures ``env -> (value, derivs)``; ``compile`` returns
    ``(fn, constant)`` where ``constant`` is a float when the subtree has no variables."""

    def __init__(self, variables):
        self.variables = variables
        self.nvar = len(variables)
        self.used = set()
        self.zeros = tuple(0.0 for _ in variables)

    # -- helpers -----------------------------------------------------------------------------
    def _const(self, value: float):
        if not math.isfinite(value):
            raise _Refused("a constant subexpression is not finite")
        zeros = self.zeros
        return (lambda env: (value, zeros)), value

    def _fold(self, fn):
        with np.errstate(all="ignore"):
            value, _ = fn({})
        return self._const(float(value))

    # -- dispatch ----------------------------------------------------------------------------
    def compile(self, node):
        method = self._DISPATCH.get(type(node))
        if method is None:
            raise _Refused(_REFUSED.get(type(node), f"{type(node).__name__} expressions are not allowed"))
        return method(self, node)

    def _Constant(self, node):
        value = node.value
        if isinstance(value, (str, bytes)):
            raise _Refused("strings are not allowed")
        if isinstance(value, bool) or value is None or value is Ellipsis:
            raise _Refused(f"constant {value!r} is not allowed")
        if isinstance(value, complex):
            raise _Refused("complex numbers are not allowed")
        if not isinstance(value, (int, float)):
            raise _Refused(f"constant of type {type(value).__name__} is not allowed")
        try:
            number = float(value)
        except OverflowError:
            raise _Refused("numeric literal is too large") from None
        if not abs(number) <= MAX_LITERAL:
            raise _Refused("numeric literal is too large")
        return self._const(number)

    def _Name(self, node):
        name = node.id
        if name in self.variables:
            self.used.add(name)
            return (lambda env: env[name]), None
        if name in CONSTANTS:
            return self._const(CONSTANTS[name])
        if name in FUNCTIONS:
            raise _Refused(f"{name!r} is a function; call it as {name}(...)")
        allowed = ", ".join(self.variables + tuple(CONSTANTS))
        raise _Refused(f"name {name!r} is not allowed (allowed names: {allowed})")

    def _UnaryOp(self, node):
        fn, const = self.compile(node.operand)
        if isinstance(node.op, ast.UAdd):
            return fn, const
        if isinstance(node.op, ast.USub):
            if const is not None:
                return self._const(-const)
            return (lambda env: derivatives.neg(fn(env))), None
        symbol = {ast.Not: "not", ast.Invert: "~"}.get(type(node.op), type(node.op).__name__)
        raise _Refused(f"operator {symbol!r} is not allowed")

    def _BinOp(self, node):
        op = type(node.op)
        if op not in (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow, ast.Mod):
            raise _Refused(f"operator {_BINOP_SYMBOL.get(op, op.__name__)!r} is not allowed")
        left, lconst = self.compile(node.left)
        right, rconst = self.compile(node.right)
        if op is ast.Pow and rconst is not None:
            if abs(rconst) > MAX_EXPONENT:
                raise _Refused(f"exponent {rconst:g} is too large (limit {MAX_EXPONENT:g})")
            fn = derivatives.power_const(left, rconst)
        else:
            impl = {
                ast.Add: derivatives.add,
                ast.Sub: derivatives.sub,
                ast.Mult: derivatives.mul,
                ast.Div: derivatives.div,
                ast.Pow: derivatives.power,
                ast.Mod: derivatives.mod,
            }[op]
            fn = derivatives.binary(impl, left, right)
        if lconst is not None and rconst is not None:
            return self._fold(fn)
        return fn, None

    def _Call(self, node):
        if not isinstance(node.func, ast.Name):
            if isinstance(node.func, ast.Attribute):
                raise _Refused("attribute access is not allowed")
            raise _Refused("only calls of named functions are allowed")
        name = node.func.id
        if name not in FUNCTIONS:
            if name in self.variables or name in CONSTANTS:
                raise _Refused(f"{name!r} is not a function")
            raise _Refused(f"function {name!r} is not allowed (allowed: {', '.join(FUNCTIONS)})")
        if node.keywords:
            raise _Refused("keyword arguments are not allowed")
        for arg in node.args:
            if isinstance(arg, ast.Starred):
                raise _Refused("starred arguments are not allowed")
        lo, hi = FUNCTIONS[name]
        nargs = len(node.args)
        if nargs < lo or (hi is not None and nargs > hi):
            expected = str(lo) if hi == lo else (f"at least {lo}" if hi is None else f"{lo} to {hi}")
            raise _Refused(f"{name}() takes {expected} arguments, got {nargs}")
        compiled = [self.compile(arg) for arg in node.args]
        fns = [c[0] for c in compiled]
        if name in ("min", "max"):
            pick, ufunc = (np.less, np.minimum) if name == "min" else (np.greater, np.maximum)
            fn = fns[0]
            for other in fns[1:]:
                fn = derivatives.binary(derivatives.selector(pick, ufunc), fn, other)
        elif nargs == 2:
            fn = derivatives.binary(derivatives.BINARY[name], fns[0], fns[1])
        else:
            fn = derivatives.unary(derivatives.UNARY[name], fns[0])
        if all(c[1] is not None for c in compiled):
            return self._fold(fn)
        return fn, None

    _DISPATCH = {}


_Compiler._DISPATCH = {
    ast.Constant: _Compiler._Constant,
    ast.Name: _Compiler._Name,
    ast.UnaryOp: _Compiler._UnaryOp,
    ast.BinOp: _Compiler._BinOp,
    ast.Call: _Compiler._Call,
}
