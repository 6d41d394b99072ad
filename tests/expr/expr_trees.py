"""Shared test helpers: random expression trees and independent reference evaluators."""

from __future__ import annotations

from fractions import Fraction

import mpmath
import numpy as np
from hypothesis import assume, strategies as st

from fmireach.errors import ExpressionError
from fmireach.expr import FUNCTIONS, Expr, call, const, var

NAMES = ("x", "y", "z")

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
        return call(op, args[0])
    except ExpressionError:
        assume(False)


def trees(functions=FUNCTIONS, powers=(2, 3, -1, Fraction(1, 2), Fraction(3, 2)), max_leaves=12):
    """Return a strategy of random Expr trees over NAMES."""
    leaves = st.one_of(st.sampled_from(NAMES).map(var), constants.map(const))

    def extend(children):
        binary = st.tuples(st.sampled_from("+-*/"), children, children)
        unary = st.tuples(st.sampled_from(("neg",) + tuple(functions)), children)
        pows = st.tuples(st.just("**"), children, st.sampled_from(powers).map(const))
        return st.one_of(binary, unary, pows).map(_build)

    return st.recursive(leaves, extend, max_leaves=max_leaves)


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
    if (k == "log" and a[0] <= 0) or (k == "sqrt" and a[0] < 0):
        raise Undefined
    if k == "tan" and abs(mpmath.cos(a[0])) < mpmath.mpf(10) ** -30:
        raise Undefined
    return _MP[k](a[0])
