"""Symbolic right-hand sides: an expression DAG over named variables, one evaluator for many domains.

Build expressions with ``const``, ``var``, ``call``, Python operators and the
piecewise constructors (``ite``, ``minimum``, ``maximum``, ``absolute``, ``sign``,
``clamp``, ``semilinear``, ``table`` of a ``make_table``), or read them with
``parse`` / ``parse_condition``; ``compile`` turns them into a
``Program`` that evaluates over numpy floats, Intervals, Taylor models or any
``Domain``; ``derivative`` and ``gradient`` differentiate symbolically.
"""

from fmireach.expr.derivative import derivative, gradient
from fmireach.expr.nodes import (FUNCTIONS, PIECEWISE, Expr, Table, absolute, as_expr, call, clamp, const, ite,
                                 make_table, maximum, minimum, postorder, semilinear, sign, table, var)
from fmireach.expr.parser import MAX_DEPTH, MAX_LENGTH, Condition, Inequality, parse, parse_condition
from fmireach.expr.program import FLOAT, RIGOROUS, Domain, FloatDomain, Op, Program, RigorousDomain, compile, evaluate

__all__ = [
    "Expr", "const", "var", "call", "as_expr", "postorder", "FUNCTIONS",
    "PIECEWISE", "ite", "minimum", "maximum", "absolute", "sign", "clamp", "semilinear", "table", "make_table", "Table",
    "parse", "parse_condition", "Condition", "Inequality", "MAX_LENGTH", "MAX_DEPTH",
    "compile", "evaluate", "Program", "Op", "Domain", "FloatDomain", "RigorousDomain", "FLOAT", "RIGOROUS",
    "derivative", "gradient",
]
