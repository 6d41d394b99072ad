"""Shared test helpers: random expression trees and independent reference evaluators."""

from __future__ import annotations

from fractions import Fraction

import mpmath
import numpy as np
from hypothesis import assume, strategies as st

import bisect

from fmireach.errors import ExpressionError
from fmireach.expr import FUNCTIONS, Expr, call, const, var
from fmireach.expr import nodes

NAMES = ("x", "y", "z")
#: The piecewise functions the random trees use (``sign`` ... are built of the nodes).
PIECEWISE = ("ite", "min", "max", "abs", "sign", "clamp", "semilinear", "table")
#: Tables of the random trees: breakpoints that are floats and that are not, both extrapolations.
TABLES = (
    nodes.make_table([-1, 0, 2], [1, 0, 3]),
    nodes.make_table([-1, 0, 2], [1, 0, 3], "hold"),
    nodes.make_table([Fraction(-1, 3), Fraction(1, 10), 1, Fraction(5, 2)], [Fraction(1, 7), -2, Fraction(1, 3), 0.5]),
    nodes.make_table([Fraction(-1, 3), Fraction(1, 10), 1, Fraction(5, 2)], [Fraction(1, 7), -2, Fraction(1, 3), 0.5],
                     "hold"),
)

constants = st.one_of(
    st.integers(-5, 5),
    st.fractions(min_value=-4, max_value=4, max_denominator=12),
    st.floats(-4, 4, allow_nan=False, allow_infinity=False, width=64),
)


def _build(parts):
    op, *args = parts
    try:
        if op == "+":
            return args[0] + args[1]
        if op == "-":
            return args[0] - args[1]
        if op == "*":
            return args[0] * args[1]
        if op == "/":
            return args[0] / args[1]
        if op == "neg":
            return -args[0]
        if op == "**":
            return args[0] ** args[1]
        if op == "ite":
            return nodes.ite(args[0], *args[1:])
        if op in ("min", "max"):
            return (nodes.minimum if op == "min" else nodes.maximum)(*args)
        if op == "abs":
            return nodes.absolute(args[0])
        if op == "sign":
            return nodes.sign(args[0])
        if op == "clamp":
            return nodes.clamp(args[0], *sorted(args[1:], key=lambda c: c.value))
        if op == "semilinear":
            return nodes.semilinear(*args)
        if op == "table":
            return nodes.table(args[0], args[1])
        return call(op, args[0])
    except ExpressionError:
        assume(False)


def trees(functions=FUNCTIONS, powers=(2, 3, -1, Fraction(1, 2), Fraction(3, 2)), max_leaves=12,
          piecewise=PIECEWISE):
    """Return a strategy of random Expr trees over NAMES (with the ``piecewise`` functions among the nodes)."""
    leaves = st.one_of(st.sampled_from(NAMES).map(var), constants.map(const))

    def extend(children):
        binary = st.tuples(st.sampled_from("+-*/"), children, children)
        unary = st.tuples(st.sampled_from(("neg",) + tuple(functions)), children)
        pows = st.tuples(st.just("**"), children, st.sampled_from(powers).map(const))
        parts = [binary, unary, pows]
        if "ite" in piecewise:
            parts.append(st.tuples(st.just("ite"), st.sampled_from(["<", "<=", ">", ">="]), children, children,
                                   children, children))
        two = [f for f in piecewise if f in ("min", "max")]
        if two:
            parts.append(st.tuples(st.sampled_from(two), children, children))
        one = [f for f in piecewise if f in ("abs", "sign")]
        if one:
            parts.append(st.tuples(st.sampled_from(one), children))
        if "clamp" in piecewise:
            parts.append(st.tuples(st.just("clamp"), children, constants.map(const), constants.map(const)))
        if "semilinear" in piecewise:
            parts.append(st.tuples(st.just("semilinear"), children, constants.map(const), children))
        if "table" in piecewise:
            parts.append(st.tuples(st.just("table"), children, st.sampled_from(TABLES)))
        return st.one_of(*parts).map(_build)

    return st.recursive(leaves, extend, max_leaves=max_leaves)


def c_table(data: nodes.Table, x: float) -> float:
    """Return the table at the float ``x`` as C computes it (a scalar reference, independent of Program)."""
    xs, ys = data.xs, data.ys
    if x != x:
        return x
    q = Fraction(x)
    if data.extrapolation == "hold" and q < xs[0]:
        return float(ys[0])
    if data.extrapolation == "hold" and q > xs[-1]:
        return float(ys[-1])
    i = min(max(bisect.bisect_right(xs, q) - 1, 0), len(xs) - 2)
    x0, x1, y0, y1 = float(xs[i]), float(xs[i + 1]), float(ys[i]), float(ys[i + 1])
    return y0 + (y1 - y0) * (x - x0) / (x1 - x0)


def _c_fmin(a: float, b: float) -> float:
    return b if a != a else a if b != b else min(a, b)


def _c_fmax(a: float, b: float) -> float:
    return b if a != a else a if b != b else max(a, b)


def _elementwise(fn, *arrays):
    out = np.vectorize(fn, otypes=[np.float64])(*arrays)
    return out[()] if out.ndim == 0 else out


_NP = {"sqrt": np.sqrt, "exp": np.exp, "log": np.log, "sin": np.sin, "cos": np.cos, "tan": np.tan,
       "atan": np.arctan, "tanh": np.tanh, "sigmoid": lambda a: 1.0 / (1.0 + np.exp(-a))}


def numpy_eval(e: Expr, env: dict):
    """Evaluate ``e`` recursively with numpy (independent of Program)."""
    k = e.kind
    if k == "const":
        try:
            return np.float64(float(e.value))
        except OverflowError:
            return np.float64(np.inf if e.value > 0 else -np.inf)
    if k == "var":
        return env[e.value]
    a = [numpy_eval(c, env) for c in e.args]
    if k == "add":
        return a[0] + a[1]
    if k == "sub":
        return a[0] - a[1]
    if k == "mul":
        return a[0] * a[1]
    if k == "div":
        return a[0] / a[1]
    if k == "neg":
        return -a[0]
    if k == "pow":
        p = e.value
        return np.power(a[0], float(p)) if p.denominator != 1 else np.power(a[0], int(p)) if p > 0 \
            else np.float_power(a[0], int(p))
    # the piecewise nodes as C's scalar code computes them, element by element
    if k == "ite":
        return _elementwise(lambda l, r, u, v: u if (l < r if e.value == "<" else l <= r) else v, *a)
    if k == "min":
        return _elementwise(_c_fmin, *a)
    if k == "max":
        return _elementwise(_c_fmax, *a)
    if k == "abs":
        return _elementwise(lambda u: -u if u < 0 else 0.0 if u == 0 else u, a[0])
    if k == "table":
        return _elementwise(lambda u: c_table(e.value, u), a[0])
    return _NP[k](a[0])


_MP = {"sqrt": mpmath.sqrt, "exp": mpmath.exp, "log": mpmath.log, "sin": mpmath.sin, "cos": mpmath.cos,
       "tan": mpmath.tan, "atan": mpmath.atan, "tanh": mpmath.tanh,
       "sigmoid": lambda a: 1 / (1 + mpmath.exp(-a))}


class Undefined(Exception):
    """The expression is not defined at the point (log of a non-positive number, ...)."""


def mp_eval(e: Expr, env: dict):
    """Evaluate ``e`` recursively in mpmath (current precision); raise Undefined outside the domain."""
    k = e.kind
    if k == "const":
        return mpmath.mpf(e.value.numerator) / e.value.denominator
    if k == "var":
        return env[e.value]
    a = [mp_eval(c, env) for c in e.args]
    if k == "add":
        return a[0] + a[1]
    if k == "sub":
        return a[0] - a[1]
    if k == "mul":
        return a[0] * a[1]
    if k == "div":
        if a[1] == 0:
            raise Undefined
        return a[0] / a[1]
    if k == "neg":
        return -a[0]
    if k == "pow":
        p = e.value
        if p.denominator != 1:
            if a[0] < 0 or (a[0] == 0 and p < 0):
                raise Undefined
            return mpmath.power(a[0], mpmath.mpf(p.numerator) / p.denominator)
        if a[0] == 0 and p < 0:
            raise Undefined
        return a[0] ** int(p)
    if k == "ite":
        return a[2] if (a[0] < a[1] if e.value == "<" else a[0] <= a[1]) else a[3]
    if k == "min":
        return min(a[0], a[1])
    if k == "max":
        return max(a[0], a[1])
    if k == "abs":
        return abs(a[0])
    if k == "table":
        return _mp_from_fraction(e.value.at(_fraction_from_mp(a[0])))
    if (k == "log" and a[0] <= 0) or (k == "sqrt" and a[0] < 0):
        raise Undefined
    if k == "tan" and abs(mpmath.cos(a[0])) < mpmath.mpf(10) ** -30:
        raise Undefined
    return _MP[k](a[0])


def _fraction_from_mp(v) -> Fraction:
    sign, man, exp, _ = mpmath.mpf(v)._mpf_
    return (-1) ** sign * Fraction(int(man)) * Fraction(2) ** int(exp)


def _mp_from_fraction(q: Fraction):
    return mpmath.mpf(q.numerator) / q.denominator


def switching_margin(e: Expr, env: dict):
    """Return how far the point ``env`` is from every switching point of ``e``'s piecewise nodes (mpmath).

    The distance of an ite's sides, of min's and max's arguments, of abs's from 0
    and of a table's argument from its breakpoints; inf without piecewise nodes.
    Undefined sub-expressions raise Undefined.
    """
    margin = mpmath.inf
    for node in nodes.postorder([e]):
        if node.kind in ("ite", "min", "max"):
            a = [mp_eval(c, env) for c in node.args[:2]]
            margin = min(margin, abs(a[0] - a[1]))
        elif node.kind == "abs":
            margin = min(margin, abs(mp_eval(node.args[0], env)))
        elif node.kind == "table":
            a = mp_eval(node.args[0], env)
            margin = min([margin] + [abs(a - _mp_from_fraction(b)) for b in node.value.xs])
    return margin
