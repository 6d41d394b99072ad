"""Solving an equation linear in one der(x) for it: ``a*der(x) + b = c`` gives ``der(x) = (c - b)/a``."""

from __future__ import annotations

from fmireach.errors import InputError
from fmireach.fmu.modelica.expr import TIME, Binary, Builtin, Call, Der, Expr, If, Name, Neg, Number, Table, der_states
from fmireach.fmu.modelica.lexer import Token
from fmireach.fmu.modelica.model import Equation

_ONE = Number(1.0, "1")


class _NotLinear(Exception):
    """der() met where the equation is not linear in it; the message says where."""


def solve(token: Token, left: Expr, right: Expr, source: str) -> Equation:
    """Return the equation ``left = right`` solved for its one der(x), or as ``y = rhs`` without der()."""
    place = f"{source}:{token.line}:{token.col}"
    ders = sorted(der_states(left) + der_states(right))
    if not ders:
        if not isinstance(left, Name):
            raise InputError(f"{place}: the left side of an equation without der() must be a variable alone "
                             "(y = ...;): the subset does not solve implicit equations")
        if left.name == TIME:
            raise InputError(f"{place}: 'time' is the independent variable (der(time) = 1); it cannot have an "
                             "equation")
        return Equation(left.name, right, False, token.line)
    if len(ders) > 1:
        listed = " and ".join(f"der({x})" for x in ders)
        raise InputError(f"{place}: {listed} in one equation: the subset solves an equation for its one der(); "
                         "write one der() per equation")
    state = ders[0]
    if isinstance(left, Der):
        return Equation(state, right, True, token.line)
    try:
        coefficient_l, rest_l = _linear(left)
        coefficient_r, rest_r = _linear(right)
    except _NotLinear as exc:
        raise InputError(f"{place}: the equation is not linear in der({state}) ({exc}): the subset solves "
                         f"equations of the form a*der({state}) + b = c with a, b, c free of der()") from None
    # a*der(x) + b = c, or c = a*der(x) + b: der(x) = (c - b)/a
    coefficient = coefficient_l if coefficient_l is not None else coefficient_r
    rest, other = (rest_l, right) if coefficient_l is not None else (rest_r, left)
    numerator = other if rest is None else Binary("-", other, rest)
    if coefficient == _ONE:
        return Equation(state, numerator, True, token.line)
    if coefficient == Neg(_ONE):
        return Equation(state, Neg(numerator), True, token.line)
    return Equation(state, Binary("/", numerator, coefficient), True, token.line)


def _linear(expr: Expr) -> tuple[Expr | None, Expr | None]:
    """Return (a, b) with ``expr = a*der(x) + b``, None for a zero part; _NotLinear where der() is not linear."""
    if isinstance(expr, Der):
        return _ONE, None
    if not der_states(expr):
        return None, expr
    if isinstance(expr, Neg):
        a, b = _linear(expr.arg)
        return Neg(a), None if b is None else Neg(b)
    if isinstance(expr, (Call, Builtin, Table)):
        raise _NotLinear(f"der() inside {expr.func}()")
    if isinstance(expr, If):
        raise _NotLinear("der() inside an if-expression")
    if expr.op in "+-":
        a_l, b_l = _linear(expr.left)
        a_r, b_r = _linear(expr.right)
        if a_r is not None:
            a_r = a_r if expr.op == "+" else Neg(a_r)
        if b_l is None and b_r is not None:
            b = b_r if expr.op == "+" else Neg(b_r)
        else:
            b = b_l if b_r is None else Binary(expr.op, b_l, b_r)
        return a_l if a_l is not None else a_r, b
    if expr.op == "*":
        der_left = bool(der_states(expr.left))
        inner, factor = (expr.left, expr.right) if der_left else (expr.right, expr.left)
        a, b = _linear(inner)
        scaled_a = factor if a == _ONE else (Binary("*", a, factor) if der_left else Binary("*", factor, a))
        scaled_b = None if b is None else (Binary("*", b, factor) if der_left else Binary("*", factor, b))
        return scaled_a, scaled_b
    if expr.op == "/" and not der_states(expr.right):
        a, b = _linear(expr.left)
        return Binary("/", a, expr.right), None if b is None else Binary("/", b, expr.right)
    raise _NotLinear("der() in a divisor" if expr.op == "/" else "der() under ^")
