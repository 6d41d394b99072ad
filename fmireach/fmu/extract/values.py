"""Values of the symbolic C interpreter and exact real arithmetic on them.

A C value is one of: ``int`` (every C integer type, ``_Bool`` and enums,
concrete), ``Fraction`` (a concrete ``double``, kept as the exact real it
denotes), ``Expr`` (a symbolic real over state, input and parameter names),
``Ptr`` (an address path), ``FuncRef``, ``Aggregate`` (a struct copied as a
whole), ``Text`` (a string literal), ``Opaque`` (a value the interpreter cannot
know, carrying why), ``SymCond`` (a comparison of symbolic reals) and
``BoolOp`` (conditions joined by ``&&`` or ``||``).

Where a condition depends on states or inputs, C's ``c ? a : b`` and the
values an ``if`` stores become ``select(c, a, b)``: an ``ite`` node (nested
ones for ``&&`` and ``||``), exact for reals.

The interpreter computes with the reals the code denotes, not with its
roundings: ``0.1`` is the Fraction of the double nearest 0.1 and ``a * b`` is
the exact product. The cross-check against the FMU binary is what ties these
reals to what the binary computes.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from fmireach.expr import Expr
from fmireach.expr import evaluate as _evaluate
from fmireach.expr import nodes as _expr

#: Comparison operators of C and their Python meaning on exact numbers.
COMPARE = {
    "<": lambda a, b: a < b, "<=": lambda a, b: a <= b, ">": lambda a, b: a > b,
    ">=": lambda a, b: a >= b, "==": lambda a, b: a == b, "!=": lambda a, b: a != b,
}
NEGATED = {"<": ">=", "<=": ">", ">": "<=", ">=": "<", "==": "!=", "!=": "=="}


@dataclass(frozen=True)
class Obj:
    """One C object (a variable, a heap block, a lazily bound pointee); identity is the object."""

    name: str
    serial: int

    def __repr__(self) -> str:
        return self.name


@dataclass(frozen=True)
class Ptr:
    """A pointer: the object and the path of fields (str) and indices (int) inside it."""

    obj: Obj
    path: tuple

    def offset(self, k: int) -> "Ptr":
        """Return the pointer ``k`` elements further; only inside an array or by 0."""
        if k == 0:
            return self
        if not self.path or not isinstance(self.path[-1], int):
            raise ValueError(f"pointer arithmetic outside an array ({self.describe()})")
        return Ptr(self.obj, self.path[:-1] + (self.path[-1] + k,))

    def describe(self) -> str:
        """Return the C-like spelling of the pointee, for messages."""
        text = self.obj.name
        for part in self.path:
            text += f"[{part}]" if isinstance(part, int) else f".{part}"
        return text


@dataclass(frozen=True)
class FuncRef:
    """A function designator or function pointer; ``unit`` is set for a ``static`` function."""

    name: str
    unit: int | None = None


@dataclass(frozen=True)
class Aggregate:
    """A struct or array value copied as a whole: cell values by path suffix."""

    cells: tuple


@dataclass(frozen=True)
class Text:
    """A string literal (only ever passed to logging functions)."""

    value: str


@dataclass(frozen=True)
class Opaque:
    """A value the interpreter cannot know; ``reason`` says why and where."""

    reason: str
    origin: tuple | None = None


@dataclass(frozen=True)
class SymCond:
    """The comparison ``lhs op rhs`` of reals at least one of which is symbolic."""

    op: str
    lhs: Expr
    rhs: Expr

    def negate(self) -> "SymCond":
        """Return the complementary comparison (exact for reals)."""
        return SymCond(NEGATED[self.op], self.lhs, self.rhs)

    def to_string(self) -> str:
        """Return ``lhs op rhs`` in the problem-file expression language."""
        return f"{self.lhs.to_string()} {self.op} {self.rhs.to_string()}"

    def normalised(self) -> tuple[str, Expr]:
        """Return ``(op, g)`` with ``g op 0`` equivalent to this comparison, op in ``> >= != ==`` (exact)."""
        if self.op in ("<", "<="):
            return {"<": ">", "<=": ">="}[self.op], _expr.sub(self.rhs, self.lhs)
        return self.op, _expr.sub(self.lhs, self.rhs)


@dataclass(frozen=True)
class BoolOp:
    """The conditions ``left && right`` (``op`` "and") or ``left || right`` ("or"), one at least symbolic."""

    op: str
    left: "SymCond | BoolOp"
    right: "SymCond | BoolOp"

    def negate(self) -> "BoolOp":
        """Return the complementary condition (De Morgan, exact)."""
        return BoolOp("or" if self.op == "and" else "and", self.left.negate(), self.right.negate())

    def to_string(self) -> str:
        """Return the condition with ``and``/``or`` between parenthesised parts."""
        return f"({self.left.to_string()}) {self.op} ({self.right.to_string()})"

    def comparisons(self) -> list[SymCond]:
        """Return the comparisons the condition is built of, left to right."""
        return [c for part in (self.left, self.right)
                for c in (part.comparisons() if isinstance(part, BoolOp) else [part])]


#: Values that are conditions on symbolic reals.
CONDITIONS = (SymCond, BoolOp)


@dataclass(frozen=True)
class Choice:
    """A value that is not a real, ``a`` where ``cond`` holds and ``b`` elsewhere (an index a search ends at).

    Operations distribute over it (``Interpreter``), so ``ys[i]`` with ``i`` a
    Choice of indices reads both elements and selects between them.
    """

    cond: "SymCond | BoolOp"
    a: object
    b: object


class Unmergeable(ValueError):
    """Raised by ``select`` for a condition an ``ite`` cannot express; the message says why."""


def select(cond: SymCond | BoolOp, a: object, b: object) -> object:
    """Return the value that is ``a`` where ``cond`` holds and ``b`` elsewhere (exact).

    Reals give ``ite`` nodes; conditions the condition ``cond && a || !cond && b``;
    the integers 1 and 0 (C's truth values) ``cond`` or its negation; other
    integers and pointers a ``Choice``; equal values themselves and an
    ``Opaque`` value itself. Other values that differ (text, aggregates) and
    equality tests of symbolic reals raise ``Unmergeable``.
    """
    a, b = concrete(a), concrete(b)
    if a is b or (type(a) is type(b) and not isinstance(a, Expr) and a == b):
        return a
    for v in (a, b):
        if isinstance(v, Opaque):
            return v
    if isinstance(cond, BoolOp):
        if cond.op == "and":
            return select(cond.left, select(cond.right, a, b), b)
        return select(cond.left, a, select(cond.right, a, b))
    if cond.op in ("==", "!="):
        raise Unmergeable(f"the equality test {cond.to_string()} of symbolic reals (an ite needs < or <=; "
                          "an equality of reals holds on a set of measure zero)")
    if isinstance(a, CONDITIONS) or isinstance(b, CONDITIONS):
        if isinstance(a, int) and isinstance(b, CONDITIONS) and a in (0, 1):
            return BoolOp("or", cond, b) if a else BoolOp("and", cond.negate(), b)
        if isinstance(b, int) and isinstance(a, CONDITIONS) and b in (0, 1):
            return BoolOp("or", cond.negate(), a) if b else BoolOp("and", cond, a)
        if isinstance(a, CONDITIONS) and isinstance(b, CONDITIONS):
            return BoolOp("or", BoolOp("and", cond, a), BoolOp("and", cond.negate(), b))
    elif isinstance(a, int) and isinstance(b, int) and {a, b} == {0, 1}:
        return cond if a else cond.negate()
    elif isinstance(a, (Fraction, Expr)) and isinstance(b, (int, Fraction, Expr)) or \
            isinstance(b, (Fraction, Expr)) and isinstance(a, int):
        return _expr.ite(cond.op, cond.lhs, cond.rhs, as_expr(a), as_expr(b))
    elif isinstance(a, (int, Ptr, Choice)) and isinstance(b, (int, Ptr, Choice)):
        return Choice(cond, a, b)
    raise Unmergeable(f"the values {spell(a)} and {spell(b)}, which differ between the branches "
                      f"of {cond.to_string()}, are not reals")


def spell(v: object) -> str:
    """Return a value as messages show it."""
    if isinstance(v, Ptr):
        return f"pointer to {v.describe()}"
    if isinstance(v, (Expr, SymCond, BoolOp)):
        return v.to_string()
    if isinstance(v, Choice):
        return f"({spell(v.a)} where {v.cond.to_string()}, else {spell(v.b)})"
    return repr(v)


def indicator(cond: SymCond | BoolOp) -> Expr:
    """Return the real 1 where ``cond`` holds, else 0 (a condition converted to ``double``)."""
    return select(cond, Fraction(1), Fraction(0))


def is_real(v: object) -> bool:
    """Return whether ``v`` is a real value (concrete or symbolic)."""
    return isinstance(v, (Fraction, Expr))


def const(value: Fraction | int | float) -> Expr:
    """Return the exact constant node of ``value``."""
    return _expr.const(value)


def var(name: str) -> Expr:
    """Return the variable node ``name``."""
    return _expr.var(name)


def as_expr(v: Fraction | int | Expr) -> Expr:
    """Return ``v`` as an expression node (exact)."""
    return _expr.as_expr(v)


def concrete(v: object) -> object:
    """Return the Fraction of a constant expression node, else ``v`` itself."""
    if isinstance(v, Expr) and v.is_const:
        return v.value
    return v


def arith(op: str, a: Fraction | int | Expr, b: Fraction | int | Expr) -> Fraction | Expr:
    """Return the exact real ``a op b`` for op in ``+ - * /`` (folded when both are concrete)."""
    a, b = concrete(a), concrete(b)
    if not isinstance(a, Expr) and not isinstance(b, Expr):
        a, b = Fraction(a), Fraction(b)
        if op == "+":
            return a + b
        if op == "-":
            return a - b
        if op == "*":
            return a * b
        return a / b
    a, b = as_expr(a), as_expr(b)
    return {"+": _expr.add, "-": _expr.sub, "*": _expr.mul, "/": _expr.div}[op](a, b)


def negate(a: Fraction | int | Expr) -> Fraction | Expr:
    """Return ``-a`` (exact)."""
    a = concrete(a)
    return -Fraction(a) if not isinstance(a, Expr) else _expr.neg(a)


def power(a: Fraction | Expr, b: Fraction | Expr) -> Fraction | Expr:
    """Return ``a ** b`` (exact; folded for concrete integer exponents)."""
    a, b = concrete(a), concrete(b)
    if not isinstance(a, Expr) and not isinstance(b, Expr) and Fraction(b).denominator == 1:
        return Fraction(a) ** int(b)
    return _expr.power(as_expr(a), as_expr(b))


def call(fname: str, a: Fraction | Expr) -> Expr:
    """Return ``fname(a)`` for fname in the expression language's functions (exact)."""
    return _expr.call(fname, as_expr(a))


def compare(op: str, a: Fraction | int | Expr, b: Fraction | int | Expr) -> int | SymCond:
    """Return 1/0 when decidable exactly (both constant, or one expression twice), else the symbolic comparison.

    Expressions are hash-consed, so ``a is b`` means the same real function:
    ``x != x`` is false wherever ``x`` is defined (a runtime comparing an input
    with the copy it kept of it, for instance).
    """
    a, b = concrete(a), concrete(b)
    if not isinstance(a, Expr) and not isinstance(b, Expr):
        return int(COMPARE[op](a, b))
    if a is b:
        return int(op in ("==", "<=", ">="))
    return SymCond(op, as_expr(a), as_expr(b))


def evaluate_float(e: Expr, env: dict[str, float]) -> float:
    """Return the float value of ``e`` at ``env`` (for deciding parameter-only branches)."""
    return float(_evaluate(e, env))
