"""The expression tree of the Modelica subset: its nodes, the names they read, their float value.

``Expr`` is what a ``Model``'s equations hold; ``Der`` (``der(x)`` as written)
only lives between the parser and the solving of equations for der(), ``Pre``
(``pre(v)`` in a when-equation) between the parser and the check, which reads
it as ``v``'s value before the event.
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


@dataclass(frozen=True)
class Pre:
    """``pre(name)`` as written in a when-equation; gone from every expression of a ``Model``."""

    name: str


Expr = Number | Name | Neg | Binary | Call


def names(expr: Expr) -> set[str]:
    """Return the variable names an expression reads."""
    if isinstance(expr, Name):
        return {expr.name}
    if isinstance(expr, (Number, Der, Pre)):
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
    if isinstance(expr, (Number, Der, Pre)):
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
    if isinstance(expr, (Number, Name, Pre)):
        return []
    if isinstance(expr, Binary):
        return der_states(expr.left) + der_states(expr.right)
    return der_states(expr.arg)


def pre_names(expr: Expr) -> set[str]:
    """Return the names read through ``pre()`` in ``expr``."""
    if isinstance(expr, Pre):
        return {expr.name}
    if isinstance(expr, (Number, Name, Der)):
        return set()
    if isinstance(expr, Binary):
        return pre_names(expr.left) | pre_names(expr.right)
    return pre_names(expr.arg)


def without_pre(expr: Expr) -> Expr:
    """Return ``expr`` with every ``pre(v)`` read as ``v`` (in an event update every read is of the pre-event value)."""
    if isinstance(expr, Pre):
        return Name(expr.name)
    if isinstance(expr, (Number, Name, Der)):
        return expr
    if isinstance(expr, Neg):
        return Neg(without_pre(expr.arg))
    if isinstance(expr, Binary):
        return Binary(expr.op, without_pre(expr.left), without_pre(expr.right))
    return Call(expr.func, without_pre(expr.arg))
