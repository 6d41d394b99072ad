"""The subset's equations as fmireach expressions (``fmireach.expr``): what extracting the exported FMU should give.

``if c then a else b`` becomes ``ite`` nodes (``not`` swaps the branches,
``and``/``or`` nest them), ``min max abs`` ``minimum maximum absolute``,
``sign`` and ``semiLinear`` ``sign`` and ``semilinear``, a table call a
``table`` node over the same data (``hold`` for ``fmireach_table1d_hold``).
``noEvent`` and ``smooth`` change events only, not values. Over floats these
nodes compute what the exported C computes (fmireach.expr.nodes states the
float semantics).
"""

from __future__ import annotations

from fmireach.errors import InputError
from fmireach.expr import nodes
from fmireach.fmu.modelica.expr import Binary, Builtin, Call, Expr, If, Logical, Name, Neg, Not, Number, Relation, Table
from fmireach.fmu.modelica.model import Model

_BINARY = {"+": nodes.add, "-": nodes.sub, "*": nodes.mul, "/": nodes.div, "^": nodes.power}
_BUILTINS = {"min": nodes.minimum, "max": nodes.maximum, "abs": nodes.absolute, "sign": nodes.sign,
             "semiLinear": nodes.semilinear}


def as_node(expr: Expr, values: dict[str, nodes.Expr] | None = None) -> nodes.Expr:
    """Return the fmireach expression of ``expr`` (exact), names in ``values`` replaced by their expressions."""
    values = values or {}
    if isinstance(expr, Number):
        return nodes.const(expr.value)
    if isinstance(expr, Name):
        return values.get(expr.name) or nodes.var(expr.name)
    if isinstance(expr, Neg):
        return nodes.neg(as_node(expr.arg, values))
    if isinstance(expr, Binary):
        return _BINARY[expr.op](as_node(expr.left, values), as_node(expr.right, values))
    if isinstance(expr, Call):
        if expr.func not in nodes.FUNCTIONS:
            raise InputError(f"{expr.func}() has no fmireach expression (fmireach.expr has "
                             f"{', '.join(nodes.FUNCTIONS)})")
        return nodes.call(expr.func, as_node(expr.arg, values))
    if isinstance(expr, If):
        return _branch(expr.condition, as_node(expr.then, values), as_node(expr.otherwise, values), values)
    if isinstance(expr, Builtin):
        return _BUILTINS[expr.func](*(as_node(a, values) for a in expr.args))
    if isinstance(expr, Table):
        data = nodes.make_table(expr.xs, expr.ys, "hold" if expr.hold else "linear")
        return nodes.table(as_node(expr.arg, values), data)
    raise TypeError(f"not a value: {expr!r}")


def _branch(condition, a: nodes.Expr, b: nodes.Expr, values: dict[str, nodes.Expr]) -> nodes.Expr:
    """Return ``a`` where ``condition`` holds, else ``b``, as ite nodes."""
    if isinstance(condition, Relation):
        return nodes.ite(condition.op, as_node(condition.left, values), as_node(condition.right, values), a, b)
    if isinstance(condition, Not):
        return _branch(condition.arg, b, a, values)
    assert isinstance(condition, Logical)
    if condition.op == "and":
        return _branch(condition.left, _branch(condition.right, a, b, values), b, values)
    return _branch(condition.left, a, _branch(condition.right, a, b, values), values)


def derivatives(model: Model) -> dict[str, nodes.Expr]:
    """Return each state's derivative as an fmireach expression of states, inputs, parameters and time.

    Algebraic variables and calculated parameters are replaced by their
    expressions; parameters and inputs stay variables.
    """
    values: dict[str, nodes.Expr] = {}
    for equation in model.bound + model.algebraic:
        values[equation.target] = as_node(equation.rhs, values)
    return {x: as_node(rhs, values) for x, rhs in model.derivatives.items()}
