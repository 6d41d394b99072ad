"""Straight-line programs: expressions compiled once, evaluated in many domains.

``compile(outputs, inputs)`` orders the DAG topologically: slots
``0 .. len(inputs)-1`` hold the inputs and each ``Op`` appends one slot, so every
shared sub-expression is computed once. ``Program.evaluate`` runs the ops over

- numpy floats (vectorised; the float domain, for simulation),
- ``fmireach.arith.Interval`` and ``fmireach.arith.TaylorModel`` (rigorous
  domains: any type with ``+ - * /`` against floats and Intervals, ``** int``,
  ``** float`` and the methods ``sqrt exp log sin cos tan atan tanh sigmoid``),
- anything else through a ``Domain`` subclass (e.g. Taylor series in time).

The piecewise kinds (``ite min max abs table``, ``fmireach.expr.nodes.PIECEWISE``)
go through the domain's methods of those names: C's semantics in floats; over
Intervals and Taylor models an enclosure of the switched function, the convex
hull of the branches where the set does not decide the branch
(``fmireach.arith.piecewise``).

In rigorous domains a constant that is not exactly a float becomes a tight
enclosing Interval (its two neighbouring floats), never a rounded float.
"""

from __future__ import annotations

import functools
import math
import numbers
from fractions import Fraction
from typing import Mapping, NamedTuple, Sequence

import numpy as np

from fmireach.arith import piecewise
from fmireach.arith.rounding import MAX
from fmireach.errors import ExpressionError
from fmireach.expr.nodes import FUNCTIONS, PIECEWISE, Expr, Table, postorder

KINDS: tuple[str, ...] = ("const", "add", "sub", "mul", "div", "neg", "powi", "powr") + FUNCTIONS + PIECEWISE


class Op(NamedTuple):
    """One step of a program: ``kind`` applied to the slots ``args``; ``value`` for const/powi/powr, the
    relation of an ite (``<`` or ``<=``) and the ``Table`` of a table."""

    kind: str
    args: tuple[int, ...]
    value: object = None


def _number(f: Fraction) -> float | Fraction:
    """Return ``f`` as a float when that is exact, else the Fraction itself."""
    try:
        x = float(f)
    except OverflowError:
        return f
    return x if Fraction(x) == f else f


def _sigmoid(x):
    # 1 / (1 + e^-x) is accurate over the whole range; e^-x overflowing to inf gives the right 0.
    with np.errstate(over="ignore"):
        return 1.0 / (1.0 + np.exp(-x))


class Domain:
    """How a program's ops act on one kind of value; subclass to add a domain.

    Implementers override ``constant`` (a float or Fraction to a domain value)
    and, where the operator protocol does not fit, ``apply``. The default
    ``apply`` uses Python operators and the methods named like the op kinds;
    the piecewise kinds go to ``ite``, ``minimum``, ``maximum``, ``absolute``
    and ``table``, whose defaults compare with Python's operators (exact on
    Fractions).
    """

    def constant(self, value: float | Fraction):
        """Return the domain value of a constant."""
        raise NotImplementedError

    def apply(self, kind: str, args: list, value):
        """Return the result of one op over domain values."""
        if kind == "add":
            return args[0] + args[1]
        if kind == "sub":
            return args[0] - args[1]
        if kind == "mul":
            return args[0] * args[1]
        if kind == "div":
            return args[0] / args[1]
        if kind == "neg":
            return -args[0]
        if kind == "powi":
            return args[0] ** value
        if kind == "powr":
            return self.power(args[0], value)
        if kind == "ite":
            return self.ite(value, *args)
        if kind == "min":
            return self.minimum(*args)
        if kind == "max":
            return self.maximum(*args)
        if kind == "abs":
            return self.absolute(args[0])
        if kind == "table":
            return self.table(args[0], value)
        return getattr(args[0], kind)()

    def ite(self, op: str, left, right, a, b):
        """Return ``a`` if ``left op right`` (``op`` ``<`` or ``<=``), else ``b``."""
        return a if (left < right if op == "<" else left <= right) else b

    def minimum(self, a, b):
        """Return the smaller of ``a`` and ``b``."""
        return a if a <= b else b

    def maximum(self, a, b):
        """Return the larger of ``a`` and ``b``."""
        return a if a >= b else b

    def absolute(self, a):
        """Return ``|a|``."""
        return abs(a)

    def table(self, x, data: Table):
        """Return the table ``data`` at ``x`` (exact for Fractions: ``Table.at``)."""
        return data.at(x)

    def power(self, x, exponent: float | Fraction):
        """Return ``x ** exponent`` for a non-integer constant exponent."""
        return x ** float(exponent)


class FloatDomain(Domain):
    """Vectorised numpy float64 evaluation (round to nearest, not rigorous)."""

    _FUNCS = {"sqrt": np.sqrt, "exp": np.exp, "log": np.log, "sin": np.sin, "cos": np.cos,
              "tan": np.tan, "atan": np.arctan, "tanh": np.tanh, "sigmoid": _sigmoid}

    def constant(self, value):
        """Return ``float(value)`` (the nearest float; +-inf beyond the float range)."""
        try:
            return float(value)
        except OverflowError:
            return math.inf if value > 0 else -math.inf

    def apply(self, kind, args, value):
        """Return the op over numpy arrays."""
        func = self._FUNCS.get(kind)
        if func is not None:
            return func(args[0])
        if kind == "powi":
            # float_power keeps negative integer exponents of integer arrays meaningful.
            return np.float_power(args[0], value) if value < 0 else np.power(args[0], value)
        return super().apply(kind, args, value)

    def power(self, x, exponent):
        """Return ``x ** float(exponent)`` elementwise."""
        return np.power(x, float(exponent))

    def ite(self, op, left, right, a, b):
        """Return C's ``left op right ? a : b`` elementwise (a NaN relation is false: ``b``)."""
        with np.errstate(invalid="ignore"):
            taken = np.less(left, right) if op == "<" else np.less_equal(left, right)
        return _scalar_or_array(np.where(taken, a, b))

    def minimum(self, a, b):
        """Return C's ``fmin(a, b)`` elementwise."""
        return np.fmin(a, b)

    def maximum(self, a, b):
        """Return C's ``fmax(a, b)`` elementwise."""
        return np.fmax(a, b)

    def absolute(self, a):
        """Return C's ``fabs(a)`` elementwise."""
        return np.fabs(a)

    def table(self, x, data):
        """Return the table at ``x`` elementwise, as C computes it.

        The segment is ``data.segment(x)`` (the breakpoints compared exactly), its
        value ``y0 + (y1 - y0) * (x - x0) / (x1 - x0)`` in floats in that order with
        the data's nearest floats; a held table outside its breakpoints is the end
        value.
        """
        thresholds, xs, ys, below, above = _table_floats(data)
        x = np.asarray(x, dtype=np.float64)
        i = np.clip(np.searchsorted(thresholds, x, side="right") - 1, 0, len(xs) - 2)
        x0, x1, y0, y1 = xs[i], xs[i + 1], ys[i], ys[i + 1]
        value = y0 + (y1 - y0) * (x - x0) / (x1 - x0)
        if data.extrapolation == "hold":
            value = np.where(x < below, ys[0], np.where(x > above, ys[-1], value))
        return _scalar_or_array(value)


class RigorousDomain(Domain):
    """Interval and Taylor-model evaluation: constants enclosed, never rounded.

    A piecewise node is enclosed over the set: where the set decides which piece
    applies (the relation of an ite, the side of min, max and abs, a table's
    segment), that piece alone; where not, the values of every piece, so the
    convex hull of the branches, which covers Filippov's convexification on a
    switching surface (sliding modes). Over Taylor models the hull keeps the
    linear dependence on the set's variables (relu and table relaxations,
    ``fmireach.arith.piecewise``).
    """

    def constant(self, value):
        """Return ``value`` as a float if exact, else the tight Interval around it (encloses the value)."""
        from fmireach.arith import Interval

        number = _number(Fraction(value))
        if isinstance(number, float):
            return number
        if abs(number) > MAX:
            return Interval(MAX, np.inf) if number > 0 else Interval(-np.inf, -MAX)
        x = float(number)
        lo, hi = (x, np.nextafter(x, np.inf)) if Fraction(x) < number else (np.nextafter(x, -np.inf), x)
        return Interval(lo, hi)

    def apply(self, kind, args, value):
        """Return an enclosure of the op's result; plain-float operands alone are made Intervals first."""
        if all(_is_float_value(a) for a in args):
            from fmireach.arith import Interval

            args = [Interval(a) for a in args]
        return super().apply(kind, args, value)

    # The piecewise kinds: the branch the set decides, else an enclosure of every branch (fmireach.arith.piecewise)
    ite = staticmethod(piecewise.enclose_ite)
    minimum = staticmethod(piecewise.enclose_min)
    maximum = staticmethod(piecewise.enclose_max)
    absolute = staticmethod(piecewise.enclose_abs)
    table = staticmethod(piecewise.enclose_table)

    def power(self, x, exponent):
        """Return an enclosure of ``x ** exponent``; a non-float exponent goes through exp(c * log(x))."""
        number = _number(Fraction(exponent))
        if isinstance(number, float):
            return x ** number
        return (x.log() * self.constant(number)).exp()


FLOAT = FloatDomain()
RIGOROUS = RigorousDomain()


def _scalar_or_array(v):
    return v[()] if isinstance(v, np.ndarray) and v.ndim == 0 else v


@functools.lru_cache(maxsize=256)
def _table_floats(data: Table):
    """Return the float data C's table evaluation uses: the exact thresholds of the segments (the smallest float
    at or above each breakpoint), the nearest floats of the breakpoints and values, and the hold bounds."""
    thresholds = np.array([piecewise.ceil_float(x) for x in data.xs])
    xs = np.array([float(x) for x in data.xs])
    ys = np.array([float(y) for y in data.ys])
    # x < xs[0] exactly iff x < ceil(xs[0]); x > xs[-1] iff x > floor(xs[-1]) (x a float)
    return thresholds, xs, ys, thresholds[0], piecewise.floor_float(data.xs[-1])


def _is_float_value(v) -> bool:
    return isinstance(v, (numbers.Real, np.ndarray, np.generic)) and not isinstance(v, bool)


class Program:
    """A straight-line program over named inputs (see the module docstring)."""

    __slots__ = ("inputs", "ops", "outputs")

    def __init__(self, inputs: tuple[str, ...], ops: tuple[Op, ...], outputs: tuple[int, ...]):
        self.inputs = inputs
        self.ops = ops
        self.outputs = outputs

    def __repr__(self) -> str:
        return f"Program(inputs={list(self.inputs)}, ops={len(self.ops)}, outputs={list(self.outputs)})"

    def evaluate(self, values: Sequence | Mapping, domain: Domain | None = None) -> list:
        """Return the outputs at ``values`` (one per input, or a mapping by name) in ``domain``.

        Without ``domain``: numbers and numpy arrays are evaluated in floats
        (outputs broadcast to the inputs' common shape), anything else rigorously.
        """
        if isinstance(values, Mapping):
            missing = [n for n in self.inputs if n not in values]
            if missing:
                raise ExpressionError(f"no value for {', '.join(map(repr, missing))}; "
                                      f"the program's inputs are {list(self.inputs)}")
            values = [values[n] for n in self.inputs]
        values = list(values)
        if len(values) != len(self.inputs):
            raise ExpressionError(f"{len(values)} values for {len(self.inputs)} inputs {list(self.inputs)}")
        floats = all(_is_float_value(v) for v in values)
        if domain is None:
            domain = FLOAT if floats else RIGOROUS
        slots = values
        for op in self.ops:
            if op.kind == "const":
                slots.append(domain.constant(op.value))
            else:
                slots.append(domain.apply(op.kind, [slots[i] for i in op.args], op.value))
        out = [slots[i] for i in self.outputs]
        if domain is FLOAT:
            shape = np.broadcast_shapes(*(np.shape(v) for v in values)) if values else ()
            out = [np.broadcast_to(np.asarray(o, dtype=np.float64), shape) if np.shape(o) != shape else o
                   for o in out]
        return out


def compile(outputs: Sequence[Expr], inputs: Sequence[str]) -> Program:
    """Return the straight-line program computing ``outputs`` from the named ``inputs`` (exact)."""
    inputs = tuple(inputs)
    if len(set(inputs)) != len(inputs):
        dup = sorted({n for n in inputs if inputs.count(n) > 1})
        raise ExpressionError(f"inputs {list(inputs)}: repeated name(s) {dup}")
    outputs = [o for o in outputs]
    for o in outputs:
        if not isinstance(o, Expr):
            raise ExpressionError(f"output {o!r}: expected an Expr")
    slot: dict[int, int] = {}
    ops: list[Op] = []
    index = {name: i for i, name in enumerate(inputs)}
    for node in postorder(outputs):
        if node.kind == "var":
            if node.value not in index:
                raise ExpressionError(f"variable {node.value!r} is not among the inputs {list(inputs)}")
            slot[id(node)] = index[node.value]
            continue
        args = tuple(slot[id(a)] for a in node.args)
        if node.kind == "const":
            op = Op("const", (), _number(node.value))
        elif node.kind == "pow":
            k = node.value
            op = Op("powi", args, int(k)) if k.denominator == 1 else Op("powr", args, _number(k))
        else:
            op = Op(node.kind, args, node.value)  # an ite's relation, a table's data; None otherwise
        slot[id(node)] = len(inputs) + len(ops)
        ops.append(op)
    return Program(inputs, tuple(ops), tuple(slot[id(o)] for o in outputs))


def evaluate(expr: Expr, env: Mapping[str, object], domain: Domain | None = None):
    """Return ``expr`` evaluated at ``env`` (name -> float, array, Interval or TaylorModel)."""
    names = tuple(sorted(expr.variables()))
    program = expr._cache.get(("program", names))
    if program is None:
        program = compile([expr], names)
        expr._cache[("program", names)] = program
    return program.evaluate([env[n] if n in env else _missing(n, env) for n in names], domain)[0]


def _missing(name: str, env: Mapping):
    raise ExpressionError(f"no value for variable {name!r}; given: {sorted(env)[:20]}")


__all__ = ["Op", "Program", "Domain", "FloatDomain", "RigorousDomain", "FLOAT", "RIGOROUS",
           "KINDS", "compile", "evaluate"]
