"""The expression tree of the Modelica subset: its nodes, the names they read, their float value.

``Expr`` is what a ``Model``'s equations hold; ``Der`` (``der(x)`` as written)
only lives between the parser and the solving of equations for der().
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Elementary functions of the subset (each one argument, from C <math.h>).
FUNCTIONS = ("sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "exp", "log", "sqrt")

#: The built-in independent variable: read by equations, never declared.
TIME = "time"


@dataclass(frozen=True)
class Number:
    """A numeric literal; ``value`` is the correctly rounded double of ``text``."""

    value: float
    text: str


@dataclass(frozen=True)
class Name:
    """A reference to a declared variable."""

    name: str


@dataclass(frozen=True)
class Neg:
    """Unary minus."""

    arg: Expr


@dataclass(frozen=True)
class Binary:
    """``left op right`` with op one of ``+ - * / ^``."""

    op: str
    left: Expr
    right: Expr


@dataclass(frozen=True)
class Call:
    """An elementary function of ``FUNCTIONS`` applied to one argument."""

    func: str
    arg: Expr


@dataclass(frozen=True)
class Der:
    """``der(state)`` as written in an equation; gone from every equation of a ``Model`` (solved for)."""

    state: str


Expr = Number | Name | Neg | Binary | Call


def names(expr: Expr) -> set[str]:
    """Return the variable names an expression reads."""
    if isinstance(expr, Name):
        return {expr.name}
    if isinstance(expr, (Number, Der)):
        return set()
    if isinstance(expr, Binary):
        return names(expr.left) | names(expr.right)
    return names(expr.arg)


_BINARY = {
    "+": lambda a, b: a + b,
    "-": lambda a, b: a - b,
    "*": lambda a, b: a * b,
    "/": lambda a, b: a / b,
    "^": lambda a, b: a**b,
}


def evaluate(expr: Expr, env: dict[str, float]) -> float:
    """Return the float value of ``expr`` with variables from ``env`` (Python math, not rigorous)."""
    if isinstance(expr, Number):
        return expr.value
    if isinstance(expr, Name):
        return env[expr.name]
    if isinstance(expr, Neg):
        return -evaluate(expr.arg, env)
    if isinstance(expr, Binary):
        return _BINARY[expr.op](evaluate(expr.left, env), evaluate(expr.right, env))
    return getattr(math, expr.func)(evaluate(expr.arg, env))


def substitute(expr: Expr, values: dict[str, Expr]) -> Expr:
    """Return ``expr`` with every name of ``values`` replaced by its expression."""
    if isinstance(expr, Name):
        return values.get(expr.name, expr)
    if isinstance(expr, (Number, Der)):
        return expr
    if isinstance(expr, Neg):
        return Neg(substitute(expr.arg, values))
    if isinstance(expr, Binary):
        return Binary(expr.op, substitute(expr.left, values), substitute(expr.right, values))
    return Call(expr.func, substitute(expr.arg, values))


def der_states(expr: Expr) -> list[str]:
    """Return the state of every ``der()`` in ``expr``, in reading order (a state twice if written twice)."""
    if isinstance(expr, Der):
        return [expr.state]
    if isinstance(expr, (Number, Name)):
        return []
    if isinstance(expr, Binary):
        return der_states(expr.left) + der_states(expr.right)
    return der_states(expr.arg)
