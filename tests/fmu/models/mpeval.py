"""Evaluates expressions at 50 significant digits with mpmath (the tests' exact reference), piecewise nodes included."""

from __future__ import annotations

import mpmath

from fmireach.expr import postorder

mpmath.mp.dps = 50

_FUNCTIONS = {
    "sqrt": mpmath.sqrt, "exp": mpmath.exp, "log": mpmath.log, "sin": mpmath.sin, "cos": mpmath.cos,
    "tan": mpmath.tan, "atan": mpmath.atan, "tanh": mpmath.tanh, "sigmoid": lambda x: 1 / (1 + mpmath.exp(-x)),
}


def _table(data, x):
    """Return the table ``data`` at ``x``: the formula of ``Table.at`` in mpmath."""
    xs, ys = [mpmath.mpf(v.numerator) / v.denominator for v in data.xs], \
        [mpmath.mpf(v.numerator) / v.denominator for v in data.ys]
    if data.extrapolation == "hold" and not xs[0] <= x <= xs[-1]:
        return ys[0] if x < xs[0] else ys[-1]
    i = min(max(sum(1 for b in xs if b <= x) - 1, 0), len(xs) - 2)
    return ys[i] + (ys[i + 1] - ys[i]) * (x - xs[i]) / (xs[i + 1] - xs[i])


def mp_eval(expr, env: dict) -> mpmath.mpf:
    """Return ``expr`` at ``env`` (name -> number) computed with 50-digit mpmath arithmetic."""
    value = {}
    for node in postorder([expr]):
        args = [value[id(a)] for a in node.args]
        kind = node.kind
        if kind == "const":
            r = mpmath.mpf(node.value.numerator) / node.value.denominator
        elif kind == "var":
            r = mpmath.mpf(env[node.value])
        elif kind == "add":
            r = args[0] + args[1]
        elif kind == "sub":
            r = args[0] - args[1]
        elif kind == "mul":
            r = args[0] * args[1]
        elif kind == "div":
            r = args[0] / args[1]
        elif kind == "neg":
            r = -args[0]
        elif kind == "pow":
            k = node.value
            r = args[0] ** int(k) if k.denominator == 1 else args[0] ** (mpmath.mpf(k.numerator) / k.denominator)
        elif kind == "ite":
            l, r_, a, b = args
            r = a if (l < r_ if node.value == "<" else l <= r_) else b
        elif kind in ("min", "max", "abs"):
            r = {"min": min, "max": max, "abs": abs}[kind](*args)
        elif kind == "table":
            r = _table(node.value, args[0])
        else:
            r = _FUNCTIONS[kind](args[0])
        value[id(node)] = r
    return value[id(expr)]
