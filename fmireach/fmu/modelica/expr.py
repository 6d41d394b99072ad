"""The expression tree of the Modelica subset: its nodes, the names they read, their float value.

``Expr`` is what a ``Model``'s equations hold; ``Der`` (``der(x)`` as written)
only lives between the parser and the solving of equations for der(), ``Pre``
(``pre(v)`` in a when-equation) between the parser and the check, which reads
it as ``v``'s value before the event.

Piecewise nodes: ``If`` (``if c then a else b``, ``elseif`` nested in the
``else`` branch) over conditions (``Relation``, ``Logical``, ``Not``: the
Boolean nodes, which are never values), ``Builtin`` (``min max abs sign
semiLinear``) and ``Table`` (a call of one of the table functions of
``tables``). ``noEvent(e)`` and ``smooth(k, e)`` leave no node: the
relations inside them are marked ``event=False``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

#: Elementary functions of the subset (each one argument, from C <math.h>).
FUNCTIONS = ("sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "exp", "log", "sqrt")

#: Non-smooth built-in functions of the subset and their numbers of arguments.
BUILTINS = {"min": 2, "max": 2, "abs": 1, "sign": 1, "semiLinear": 3}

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
class Relation:
    """``left op right``, op one of ``< <= > >=``: a condition; ``event`` is False inside noEvent() and smooth().

    ``line`` is where it is written (for the event indicator's description);
    it takes no part in equality, so a relation written twice is one relation.
    """

    op: str
    left: Expr
    right: Expr
    event: bool = True
    line: int = field(default=0, compare=False)


@dataclass(frozen=True)
class Logical:
    """``left and right`` or ``left or right`` of two conditions."""

    op: str
    left: Condition
    right: Condition


@dataclass(frozen=True)
class Not:
    """``not arg`` of a condition."""

    arg: Condition


@dataclass(frozen=True)
class If:
    """``if condition then then else otherwise`` (an ``elseif`` is an ``If`` in ``otherwise``)."""

    condition: Condition
    then: Expr
    otherwise: Expr


@dataclass(frozen=True)
class Builtin:
    """A non-smooth built-in of ``BUILTINS`` (``min(a, b)``, ``abs(a)``, ``semiLinear(x, kp, kn)``, ...)."""

    func: str
    args: tuple[Expr, ...]


@dataclass(frozen=True)
class Table:
    """A 1-D table at ``arg``: breakpoints ``xs`` (strictly increasing), values ``ys``; ``hold`` keeps the end values.

    ``func`` is the table function called (``tables.LINEAR`` or ``tables.HOLD``).
    """

    func: str
    arg: Expr
    xs: tuple[float, ...]
    ys: tuple[float, ...]
    hold: bool


@dataclass(frozen=True)
class Der:
    """``der(state)`` as written in an equation; gone from every equation of a ``Model`` (solved for)."""

    state: str


@dataclass(frozen=True)
class Pre:
    """``pre(name)`` as written in a when-equation; gone from every expression of a ``Model``."""

    name: str


Expr = Number | Name | Neg | Binary | Call | If | Builtin | Table
Condition = Relation | Logical | Not
#: The node classes of conditions, which are not values.
CONDITIONS = (Relation, Logical, Not)
_LEAVES = (Number, Name, Der, Pre)
# the fields of each node class that hold sub-expressions, in reading order
_CHILDREN = {Neg: ("arg",), Binary: ("left", "right"), Call: ("arg",), Relation: ("left", "right"),
             Logical: ("left", "right"), Not: ("arg",), If: ("condition", "then", "otherwise"), Builtin: ("args",),
             Table: ("arg",)}


def children(expr) -> tuple:
    """Return the sub-expressions of a node, in reading order (none for a leaf)."""
    if isinstance(expr, _LEAVES):
        return ()
    if isinstance(expr, Builtin):
        return expr.args
    return tuple(getattr(expr, name) for name in _CHILDREN[type(expr)])


def _map(expr, fn):
    """Return ``expr`` with ``fn`` applied to each of its children."""
    if isinstance(expr, _LEAVES):
        return expr
    if isinstance(expr, Builtin):
        return Builtin(expr.func, tuple(fn(a) for a in expr.args))
    return replace(expr, **{name: fn(getattr(expr, name)) for name in _CHILDREN[type(expr)]})


def walk(expr):
    """Yield every node of ``expr``, the node before its children."""
    stack = [expr]
    while stack:
        node = stack.pop()
        yield node
        stack.extend(reversed(children(node)))


def names(expr: Expr) -> set[str]:
    """Return the variable names an expression reads."""
    return {node.name for node in walk(expr) if isinstance(node, Name)}


def relations(expr: Expr) -> list[Relation]:
    """Return the relations in ``expr``, in reading order."""
    return [node for node in walk(expr) if isinstance(node, Relation)]


def table_calls(expr: Expr) -> list[Table]:
    """Return the table calls in ``expr``, in reading order."""
    return [node for node in walk(expr) if isinstance(node, Table)]


_BINARY = {
    "+": lambda a, b: a + b,
    "-": lambda a, b: a - b,
    "*": lambda a, b: a * b,
    "/": lambda a, b: a / b,
    "^": lambda a, b: a**b,
}
_RELATIONS = {"<": lambda a, b: a < b, "<=": lambda a, b: a <= b, ">": lambda a, b: a > b, ">=": lambda a, b: a >= b}


def table_value(table: Table, u: float) -> float:
    """Return the table's float value at ``u`` as the Modelica function computes it, and the exported C too.

    The segment ``i`` is the last with ``xs[i] <= u`` (0 below ``xs[1]``, the
    last one above ``xs[-2]``), the value ``ys[i] + (ys[i + 1] - ys[i]) * (u -
    xs[i]) / (xs[i + 1] - xs[i])`` in that order; a hold table gives its end
    values outside ``[xs[0], xs[-1]]``.
    """
    xs, ys = table.xs, table.ys
    if table.hold and u < xs[0]:
        return ys[0]
    if table.hold and u > xs[-1]:
        return ys[-1]
    i = 0
    while i < len(xs) - 2 and u >= xs[i + 1]:
        i += 1
    return ys[i] + (ys[i + 1] - ys[i]) * (u - xs[i]) / (xs[i + 1] - xs[i])


def _builtin(func: str, args: list[float]) -> float:
    if func == "min":
        return min(args)
    if func == "max":
        return max(args)
    if func == "abs":
        return abs(args[0])
    if func == "sign":
        return 1.0 if args[0] > 0 else (-1.0 if args[0] < 0 else 0.0)
    x, positive, negative = args
    return positive * x if x >= 0 else negative * x


def evaluate(expr, env: dict[str, float]):
    """Return the float value of ``expr`` with variables from ``env`` (Python math, not rigorous; conditions: bool)."""
    if isinstance(expr, Number):
        return expr.value
    if isinstance(expr, Name):
        return env[expr.name]
    if isinstance(expr, Neg):
        return -evaluate(expr.arg, env)
    if isinstance(expr, Binary):
        return _BINARY[expr.op](evaluate(expr.left, env), evaluate(expr.right, env))
    if isinstance(expr, Relation):
        return _RELATIONS[expr.op](evaluate(expr.left, env), evaluate(expr.right, env))
    if isinstance(expr, Logical):
        left = evaluate(expr.left, env)
        right = evaluate(expr.right, env)
        return (left and right) if expr.op == "and" else (left or right)
    if isinstance(expr, Not):
        return not evaluate(expr.arg, env)
    if isinstance(expr, If):
        return evaluate(expr.then if evaluate(expr.condition, env) else expr.otherwise, env)
    if isinstance(expr, Builtin):
        return _builtin(expr.func, [evaluate(a, env) for a in expr.args])
    if isinstance(expr, Table):
        return table_value(expr, evaluate(expr.arg, env))
    return getattr(math, expr.func)(evaluate(expr.arg, env))


def substitute(expr: Expr, values: dict[str, Expr]) -> Expr:
    """Return ``expr`` with every name of ``values`` replaced by its expression."""
    if isinstance(expr, Name):
        return values.get(expr.name, expr)
    return _map(expr, lambda e: substitute(e, values))


def der_states(expr: Expr) -> list[str]:
    """Return the state of every ``der()`` in ``expr``, in reading order (a state twice if written twice)."""
    return [node.state for node in walk(expr) if isinstance(node, Der)]


def pre_names(expr: Expr) -> set[str]:
    """Return the names read through ``pre()`` in ``expr``."""
    return {node.name for node in walk(expr) if isinstance(node, Pre)}


def without_pre(expr: Expr) -> Expr:
    """Return ``expr`` with every ``pre(v)`` read as ``v`` (in an event update every read is of the pre-event value)."""
    if isinstance(expr, Pre):
        return Name(expr.name)
    return _map(expr, without_pre)


def without_events(expr):
    """Return ``expr`` with every relation marked ``event=False`` (inside noEvent() and smooth())."""
    if isinstance(expr, Relation):
        return replace(expr, left=without_events(expr.left), right=without_events(expr.right), event=False)
    return _map(expr, without_events)

