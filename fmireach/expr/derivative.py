"""Symbolic derivatives of expressions (exact), sharing the nodes of the original DAG.

Each rule reuses the node being differentiated where its derivative contains it
(``d exp(a) = exp(a) da``, ``d (a/b) = (da - (a/b) db) / b``), so a gradient
costs a small multiple of the expression itself. Zero derivatives are dropped
while building, which keeps the result free of ``0 * ...`` terms.

Piecewise nodes differentiate piece by piece: ``d ite(l < r, a, b)`` is
``ite(l < r, da, db)``, ``d min(a, b)`` is ``ite(a <= b, da, db)``, ``d max(a, b)``
``ite(b <= a, da, db)``, ``d abs(a)`` ``sign(a) da`` and a table's derivative is its
segment's slope (a chain of ites on the breakpoints, 0 on held ends) times the
argument's. Off the switching points this is the derivative. On them (``l = r``,
``a = b``, a kink, a breakpoint) it is the derivative of the piece the node
chooses there (for a table the segment on the right of a breakpoint; for ``abs``
at 0, 0): for a node of a smooth argument one of its one-sided derivatives (0
for ``abs``), for compositions not always the function's (``min(max(x, 0), 0)``
is 0 everywhere; at 0 the rules give 1).
"""

from __future__ import annotations

from typing import Sequence

from fmireach.expr.nodes import Expr, Table, add, call, const, div, ite, mul, neg, postorder, power, sign, sub


def _add(a, b):
    return b if a is None else a if b is None else add(a, b)


def _sub(a, b):
    return a if b is None else neg(b) if a is None else sub(a, b)


def _scale(factor: Expr, d: Expr | None) -> Expr | None:
    return None if d is None else mul(factor, d)


def _rule(node: Expr, d: list) -> Expr | None:
    kind, args = node.kind, node.args
    if kind == "add":
        return _add(d[0], d[1])
    if kind == "sub":
        return _sub(d[0], d[1])
    if kind == "mul":
        return _add(_scale(args[1], d[0]), _scale(args[0], d[1]))
    if kind == "div":
        top = _sub(d[0], _scale(node, d[1]))
        return None if top is None else div(top, args[1])
    if kind in ("ite", "min", "max"):
        if all(x is None for x in d[-2:]):
            return None
        da, db = (const(0) if x is None else x for x in d[-2:])
        if kind == "ite":
            return ite(node.value, args[0], args[1], da, db)
        a, b = args
        return ite("<=", a, b, da, db) if kind == "min" else ite("<=", b, a, da, db)
    if d[0] is None:
        return None
    a, da = args[0], d[0]
    if kind == "abs":
        return mul(sign(a), da)
    if kind == "table":
        return mul(_slope(node.value, a), da)
    if kind == "neg":
        return neg(da)
    if kind == "pow":
        k = node.value
        return mul(mul(const(k), power(a, const(k - 1))), da)
    if kind == "sqrt":
        return div(da, mul(const(2), node))
    if kind == "exp":
        return mul(node, da)
    if kind == "log":
        return div(da, a)
    if kind == "sin":
        return mul(call("cos", a), da)
    if kind == "cos":
        return neg(mul(call("sin", a), da))
    if kind == "tan":
        return mul(add(const(1), power(node, const(2))), da)
    if kind == "atan":
        return div(da, add(const(1), power(a, const(2))))
    if kind == "tanh":
        return mul(sub(const(1), power(node, const(2))), da)
    if kind == "sigmoid":
        return mul(mul(node, sub(const(1), node)), da)
    raise AssertionError(f"no derivative rule for node kind {kind!r}")


def _slope(data: Table, x: Expr) -> Expr:
    """Return the table's slope at ``x``: its segment's (the right one at a breakpoint), 0 on a held end."""
    xs, ys = data.xs, data.ys
    slopes = [(ys[i + 1] - ys[i]) / (xs[i + 1] - xs[i]) for i in range(len(xs) - 1)]
    # (slope, up to which breakpoint it holds) from the left; the last piece holds beyond
    if data.extrapolation == "hold":
        pieces = [(0, xs[0])] + [(s, xs[i + 1]) for i, s in enumerate(slopes)] + [(0, None)]
    else:
        pieces = [(s, xs[i + 1]) for i, s in enumerate(slopes[:-1])] + [(slopes[-1], None)]
    merged: list = []
    for s, end in pieces:  # neighbours of one slope are one piece
        if merged and merged[-1][0] == s:
            merged[-1] = (s, end)
        else:
            merged.append((s, end))
    result = const(merged[-1][0])
    for s, end in reversed(merged[:-1]):
        result = ite("<", x, end, s, result)
    return result


def derivative(expr: Expr, name: str) -> Expr:
    """Return the partial derivative of ``expr`` with respect to the variable ``name`` (exact)."""
    return gradient([expr], [name])[0][0]


def gradient(exprs: Sequence[Expr] | Expr, names: Sequence[str]) -> list:
    """Return the Jacobian ``[[d e / d n for n in names] for e in exprs]`` (exact).

    A single Expr gives the list of its partial derivatives.
    """
    single = isinstance(exprs, Expr)
    roots = [exprs] if single else list(exprs)
    nodes = list(postorder(roots))
    rows: list[list[Expr]] = [[] for _ in roots]
    for name in names:
        d: dict[int, Expr | None] = {}
        for node in nodes:
            if node.kind == "var":
                d[id(node)] = const(1) if node.value == name else None
            elif node.kind == "const":
                d[id(node)] = None
            else:
                d[id(node)] = _rule(node, [d[id(a)] for a in node.args])
        for row, root in zip(rows, roots):
            row.append(d[id(root)] if d[id(root)] is not None else const(0))
    return rows[0] if single else rows
