"""Printing expressions in the problem-file language, so that ``parse(e.to_string()) is e``.

Parentheses follow Python's precedence and associativity exactly as the parser
reads them back: ``a - (b + c)`` keeps its parentheses, ``a - b + c`` needs none.
Constants print as integers, as the shortest decimal that is the same float when
the value is a float, and as ``(p/q)`` otherwise, so no digit is lost. Names
print as they are: an FMU name (``body.v``, ``x[2]``) is one token to the parser
and reads back as itself. Piecewise nodes print as the calls that build them:
``ite(l < r, a, b)``, ``min(a, b)``, ``abs(a)``, ``table(x, [xs], [ys])`` or
``table_hold(...)``; ``sign``, ``clamp`` and ``semilinear`` are built from those and
print as what they are built of.
"""

from __future__ import annotations

from fractions import Fraction

from fmireach.errors import ExpressionError
from fmireach.expr.nodes import _MAX_TEXT, Expr, transform

_ADD, _MUL, _NEG, _POW, _ATOM = 1, 2, 3, 4, 5
_SYMBOL = {"add": "+", "sub": "-", "mul": "*", "div": "/"}
_LEVEL = {"add": _ADD, "sub": _ADD, "mul": _MUL, "div": _MUL}


def _is_float(value: Fraction) -> bool:
    try:
        return Fraction(float(value)) == value
    except OverflowError:
        return False


def format_constant(value: Fraction) -> str:
    """Return the text of a constant that parses back to exactly ``value``."""
    if value.denominator == 1:
        text = str(value.numerator)
    elif _is_float(value):
        text = repr(float(value))
    else:
        return f"({value.numerator}/{value.denominator})"
    return f"({text})" if value < 0 else text


def _wrap(part: tuple[str, int], level: int) -> str:
    text, prec = part
    return text if prec >= level else f"({text})"


def _numbers(values) -> str:
    return "[" + ", ".join(format_constant(v) for v in values) + "]"


def _print(node: Expr, args: tuple) -> tuple[str, int]:
    kind = node.kind
    if kind == "const":
        text = format_constant(node.value)
        return text, _ATOM
    if kind == "var":
        return node.value, _ATOM
    if kind in _SYMBOL:
        level = _LEVEL[kind]
        text = f"{_wrap(args[0], level)} {_SYMBOL[kind]} {_wrap(args[1], level + 1)}"
    elif kind == "neg":
        text, level = "-" + _wrap(args[0], _NEG), _NEG
    elif kind == "pow":
        text, level = f"{_wrap(args[0], _ATOM)} ** {format_constant(node.value)}", _POW
    elif kind == "ite":
        (left, _), (right, _), (a, _), (b, _) = args
        text, level = f"ite({left} {node.value} {right}, {a}, {b})", _ATOM
    elif kind == "table":
        data = node.value
        name = "table_hold" if data.extrapolation == "hold" else "table"
        text, level = f"{name}({args[0][0]}, {_numbers(data.xs)}, {_numbers(data.ys)})", _ATOM
    else:  # functions: of one argument, min and max of two
        text, level = f"{kind}({', '.join(a[0] for a in args)})", _ATOM
    if len(text) > _MAX_TEXT:
        raise ExpressionError(f"expression with {len(text)}+ characters: too large to print "
                              "(shared sub-expressions are expanded in text)")
    return text, level


def to_string(expr: Expr) -> str:
    """Return ``expr`` in the problem-file language (exact: parsing it gives ``expr`` back)."""
    return transform([expr], _print)[0][0]
