"""Expression nodes: immutable, hash-consed, so that equal sub-expressions are one object.

An ``Expr`` is a node of a DAG over named real variables. Structural equality is
identity: building the same expression twice returns the same object, which is
what lets a right-hand side extracted from C code share its common
sub-expressions and lets ``parse(e.to_string()) is e`` hold.

Node kinds (``Expr.kind``) and their ``value``:

- ``"const"``: a ``fractions.Fraction`` (floats are converted exactly);
- ``"var"``: the variable's name;
- ``"add" "sub" "mul" "div"`` (two arguments), ``"neg"`` (one);
- ``"pow"``: one argument, ``value`` the constant exponent (a Fraction);
- ``"sqrt" "exp" "log" "sin" "cos" "tan" "atan" "tanh" "sigmoid"``: one argument.

Non-smooth kinds (piecewise functions: branches, saturation, tables):

- ``"ite"``: ``args (l, r, a, b)``, ``value`` ``"<"`` or ``"<="``: ``a`` where
  ``l value r`` holds, else ``b`` (C's ``l < r ? a : b``; ``>`` and ``>=``
  are stored with the sides swapped, which decides every float pair alike);
- ``"min" "max"``: two arguments; ``"abs"``: one (C's ``fmin``, ``fmax``, ``fabs``);
- ``"table"``: one argument, ``value`` a ``Table``: the piecewise-linear
  interpolation of exact breakpoints and values, extrapolated linearly from the
  end segments or held at the end values.

``sign``, ``clamp`` (saturation) and ``semilinear`` are built from these. A
non-smooth node's condition is decided for each set it is evaluated on: where
the set decides it, one branch; where not, an enclosure of both.

The smart constructors simplify only where the result is exactly the same real
function on the same domain: constant folding on Fractions, ``x + 0``, ``x * 1``,
``x / 1``, ``x ** 1``, ``--x``. A power with a non-constant exponent ``a ** b``
becomes ``exp(b * log(a))`` (defined for ``a > 0``).

Traversals are iterative (``postorder``), so deep expressions do not hit
Python's recursion limit.
"""

from __future__ import annotations

import bisect
import numbers
import threading
import weakref
from fractions import Fraction
from typing import Callable, Iterable, Iterator, Mapping, NamedTuple

from fmireach.errors import ExpressionError

#: Functions of one argument in the language, in the order they are documented.
FUNCTIONS: tuple[str, ...] = ("sqrt", "exp", "log", "sin", "cos", "tan", "atan", "tanh", "sigmoid")
#: Non-smooth kinds: piecewise functions whose pieces are chosen by a condition on the set (see the module text).
PIECEWISE: tuple[str, ...] = ("ite", "min", "max", "abs", "table")
#: Relations of an ``ite`` node as stored (``>`` and ``>=`` are stored with the sides swapped).
RELATIONS: tuple[str, ...] = ("<", "<=")
#: Functions refused because they have no enclosure here (piecewise constant: their jumps are events).
NON_SMOOTH: tuple[str, ...] = ("floor", "ceil", "round", "fabs", "fmin", "fmax")
BINARY: tuple[str, ...] = ("add", "sub", "mul", "div")

# Constant folding stops when a numerator or denominator would exceed this many
# bits: the node is then kept unevaluated (still exact) instead of growing without bound.
_FOLD_BITS = 4096
# Integer powers of constants are folded only up to this exponent magnitude.
_FOLD_POW = 256
# to_string refuses to produce more text than this (sharing is expanded when printing).
_MAX_TEXT = 10_000_000

_table: "weakref.WeakValueDictionary[tuple, Expr]" = weakref.WeakValueDictionary()
_lock = threading.Lock()


class Expr:
    """A node of an expression DAG (immutable, hash-consed: equal structure means same object)."""

    __slots__ = ("kind", "args", "value", "_cache", "__weakref__")

    kind: str
    args: tuple["Expr", ...]
    value: object

    def __setattr__(self, name, value):
        raise AttributeError("Expr nodes are immutable")

    def __reduce__(self):
        # Flat encoding: pickling a deep expression must not recurse once per level.
        return (_rebuild, (_flatten(self),))

    def __copy__(self):
        return self

    def __deepcopy__(self, memo):
        return self

    def __repr__(self) -> str:
        return f"Expr({self.to_string()!r})"

    # -- operators -------------------------------------------------------
    def __add__(self, other):
        return add(self, other)

    def __radd__(self, other):
        return add(other, self)

    def __sub__(self, other):
        return sub(self, other)

    def __rsub__(self, other):
        return sub(other, self)

    def __mul__(self, other):
        return mul(self, other)

    def __rmul__(self, other):
        return mul(other, self)

    def __truediv__(self, other):
        return div(self, other)

    def __rtruediv__(self, other):
        return div(other, self)

    def __pow__(self, other):
        return power(self, other)

    def __rpow__(self, other):
        return power(other, self)

    def __neg__(self):
        return neg(self)

    def __pos__(self):
        return self

    # -- queries ---------------------------------------------------------
    @property
    def is_const(self) -> bool:
        """Return whether this node is a constant."""
        return self.kind == "const"

    def variables(self) -> frozenset[str]:
        """Return the names of the variables this expression depends on (exact)."""
        names = self._cache.get("variables")
        if names is None:
            names = frozenset(n.value for n in postorder([self]) if n.kind == "var")
            self._cache["variables"] = names
        return names

    def substitute(self, mapping: Mapping[str, "Expr | int | float | Fraction"]) -> "Expr":
        """Return this expression with the named variables replaced (exact; unnamed ones stay)."""
        repl = {name: as_expr(v) for name, v in mapping.items()}

        def step(node: Expr, args: tuple) -> Expr:
            return repl.get(node.value, node) if node.kind == "var" else rebuild(node, args)

        return transform([self], step)[0]

    def to_string(self) -> str:
        """Return the expression in the problem-file language; ``parse`` gives back this node."""
        from fmireach.expr.printer import to_string

        return to_string(self)

    def __str__(self) -> str:
        return self.to_string()


def _intern(kind: str, args: tuple, value) -> Expr:
    # The key holds ids of the children; the node holds its children alive and an
    # entry lives exactly as long as its node, so an id cannot be reused meanwhile.
    key = (kind, tuple(id(a) for a in args), value)
    with _lock:
        node = _table.get(key)
        if node is not None and node.args == args:
            return node
        node = object.__new__(Expr)
        object.__setattr__(node, "kind", kind)
        object.__setattr__(node, "args", args)
        object.__setattr__(node, "value", value)
        object.__setattr__(node, "_cache", {})
        _table[key] = node
        return node


# -- construction -----------------------------------------------------------

def _fraction(value, what: str = "constant") -> Fraction:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ExpressionError(f"{what} {value!r}: not a real number; expected an int, float or Fraction")
    if isinstance(value, numbers.Rational):
        return Fraction(value.numerator, value.denominator)
    f = float(value)
    if f != f or f in (float("inf"), float("-inf")):
        raise ExpressionError(f"{what} {value!r}: not finite; expected a finite number")
    return Fraction(f)


def const(value) -> Expr:
    """Return the constant node of ``value`` (int, float or Fraction, kept exact)."""
    return _intern("const", (), _fraction(value))


def var(name: str) -> Expr:
    """Return the variable node named ``name``."""
    if not isinstance(name, str) or not name:
        raise ExpressionError(f"variable name {name!r}: expected a non-empty string")
    return _intern("var", (), name)


def as_expr(x) -> Expr:
    """Return ``x`` if it is an Expr, else the constant node of the number ``x``."""
    return x if isinstance(x, Expr) else const(x)


def _small(f: Fraction) -> bool:
    return f.numerator.bit_length() <= _FOLD_BITS and f.denominator.bit_length() <= _FOLD_BITS


def _is(x: Expr, value: int) -> bool:
    return x.kind == "const" and x.value == value


def add(a, b) -> Expr:
    """Return ``a + b`` (exact)."""
    a, b = as_expr(a), as_expr(b)
    if a.is_const and b.is_const and _small(r := a.value + b.value):
        return const(r)
    if _is(a, 0):
        return b
    if _is(b, 0):
        return a
    return _intern("add", (a, b), None)


def sub(a, b) -> Expr:
    """Return ``a - b`` (exact)."""
    a, b = as_expr(a), as_expr(b)
    if a.is_const and b.is_const and _small(r := a.value - b.value):
        return const(r)
    if _is(b, 0):
        return a
    if _is(a, 0):
        return neg(b)
    return _intern("sub", (a, b), None)


def mul(a, b) -> Expr:
    """Return ``a * b`` (exact)."""
    a, b = as_expr(a), as_expr(b)
    if a.is_const and b.is_const and _small(r := a.value * b.value):
        return const(r)
    if _is(a, 1):
        return b
    if _is(b, 1):
        return a
    return _intern("mul", (a, b), None)


def div(a, b) -> Expr:
    """Return ``a / b`` (exact); a constant zero divisor is an ExpressionError."""
    a, b = as_expr(a), as_expr(b)
    if _is(b, 0):
        raise ExpressionError(f"{_show(a)} / 0: division by the constant zero")
    if a.is_const and b.is_const and _small(r := a.value / b.value):
        return const(r)
    if _is(b, 1):
        return a
    return _intern("div", (a, b), None)


def neg(a) -> Expr:
    """Return ``-a`` (exact)."""
    a = as_expr(a)
    if a.is_const:
        return const(-a.value)
    if a.kind == "neg":
        return a.args[0]
    return _intern("neg", (a,), None)


def power(a, b) -> Expr:
    """Return ``a ** b`` (exact); a non-constant exponent gives ``exp(b * log(a))``."""
    a, b = as_expr(a), as_expr(b)
    if not b.is_const:
        return call("exp", mul(b, call("log", a)))
    k = b.value
    if k == 0:
        return const(1)
    if k == 1:
        return a
    if k == Fraction(1, 2):
        return call("sqrt", a)
    if a.is_const and k.denominator == 1 and abs(k) <= _FOLD_POW:
        if a.value == 0 and k < 0:
            raise ExpressionError(f"0 ** {k}: zero to a negative power")
        r = a.value ** int(k)
        if _small(r):
            return const(r)
    return _intern("pow", (a,), k)


_EXACT_AT = {
    "sqrt": {0: 0, 1: 1}, "exp": {0: 1}, "log": {1: 0}, "sin": {0: 0}, "cos": {0: 1},
    "tan": {0: 0}, "atan": {0: 0}, "tanh": {0: 0}, "sigmoid": {0: Fraction(1, 2)},
}


def call(fname: str, arg) -> Expr:
    """Return the node ``fname(arg)`` for fname in FUNCTIONS (exact); others raise ExpressionError."""
    a = as_expr(arg)
    if fname not in FUNCTIONS:
        if fname in NON_SMOOTH:
            raise ExpressionError(f"{fname}({_show(a)}): {fname} is not supported yet (non-smooth); "
                                  f"supported functions: {', '.join(FUNCTIONS)}")
        raise ExpressionError(f"{fname}({_show(a)}): unknown function {fname!r}; "
                              f"supported functions: {', '.join(FUNCTIONS)}")
    if a.is_const and a.value in _EXACT_AT[fname]:
        return const(_EXACT_AT[fname][a.value])
    if fname == "sqrt" and a.is_const and a.value < 0:
        raise ExpressionError(f"sqrt({_show(a)}): square root of a negative constant")
    if fname == "log" and a.is_const and a.value <= 0:
        raise ExpressionError(f"log({_show(a)}): logarithm of a non-positive constant")
    return _intern(fname, (a,), None)


# -- piecewise functions ---------------------------------------------------------

_SWAP = {">": "<", ">=": "<="}


class Table(NamedTuple):
    """A 1-D table: strictly increasing breakpoints ``xs``, values ``ys`` (Fractions, at least two of each).

    ``extrapolation`` is ``"linear"`` (the end segments continued) or ``"hold"``
    (the end values kept). Between ``xs[i]`` and ``xs[i + 1]`` the value is
    ``ys[i] + (ys[i + 1] - ys[i]) * (x - xs[i]) / (xs[i + 1] - xs[i])``, the
    formula of Modelica's tables (and, over floats, in that order).
    """

    xs: tuple[Fraction, ...]
    ys: tuple[Fraction, ...]
    extrapolation: str = "linear"

    def segment(self, x: Fraction) -> int:
        """Return the index ``i`` of the segment ``[xs[i], xs[i + 1]]`` whose formula gives the value at ``x``."""
        xs = self.xs
        i = bisect.bisect_right(xs, x) - 1
        return min(max(i, 0), len(xs) - 2)

    def at(self, x: Fraction) -> Fraction:
        """Return the table's exact value at ``x``."""
        xs, ys = self.xs, self.ys
        if self.extrapolation == "hold" and not xs[0] <= x <= xs[-1]:
            return ys[0] if x < xs[0] else ys[-1]
        i = self.segment(x)
        return ys[i] + (ys[i + 1] - ys[i]) * (x - xs[i]) / (xs[i + 1] - xs[i])


def make_table(xs, ys, extrapolation: str = "linear") -> Table:
    """Return the ``Table`` of breakpoints ``xs`` and values ``ys``; malformed data raise ExpressionError."""
    if extrapolation not in ("linear", "hold"):
        raise ExpressionError(f"table extrapolation {extrapolation!r}: expected 'linear' or 'hold'")
    xs = tuple(_fraction(x, "table breakpoint") for x in xs)
    ys = tuple(_fraction(y, "table value") for y in ys)
    if len(xs) != len(ys) or len(xs) < 2:
        raise ExpressionError(f"table with {len(xs)} breakpoints and {len(ys)} values: "
                              "expected as many values as breakpoints, at least two")
    bad = next((i for i in range(len(xs) - 1) if not xs[i] < xs[i + 1]), None)
    if bad is not None:
        raise ExpressionError(f"table breakpoints {float(xs[bad])!r}, {float(xs[bad + 1])!r} (positions {bad}, "
                              f"{bad + 1}): breakpoints must be strictly increasing")
    return Table(xs, ys, extrapolation)


def _decide(op: str, l: Fraction, r: Fraction) -> bool:
    return l < r if op == "<" else l <= r


def ite(op: str, l, r, a, b) -> Expr:
    """Return ``a if l op r else b`` for ``op`` in ``< <= > >=`` (exact; decided when both sides are constants)."""
    l, r, a, b = as_expr(l), as_expr(r), as_expr(a), as_expr(b)
    if op in _SWAP:
        op, l, r = _SWAP[op], r, l
    if op not in RELATIONS:
        raise ExpressionError(f"ite relation {op!r}: expected one of <, <=, >, >=")
    if a is b:
        return a
    if l.is_const and r.is_const:
        return a if _decide(op, l.value, r.value) else b
    return _intern("ite", (l, r, a, b), op)


def minimum(a, b) -> Expr:
    """Return ``min(a, b)`` (exact)."""
    a, b = as_expr(a), as_expr(b)
    if a is b:
        return a
    if a.is_const and b.is_const:
        return a if a.value <= b.value else b
    return _intern("min", (a, b), None)


def maximum(a, b) -> Expr:
    """Return ``max(a, b)`` (exact)."""
    a, b = as_expr(a), as_expr(b)
    if a is b:
        return a
    if a.is_const and b.is_const:
        return a if a.value >= b.value else b
    return _intern("max", (a, b), None)


def absolute(a) -> Expr:
    """Return ``abs(a)`` (exact)."""
    a = as_expr(a)
    if a.is_const:
        return const(abs(a.value))
    if a.kind in ("abs", "neg"):
        return absolute(a.args[0]) if a.kind == "neg" else a
    return _intern("abs", (a,), None)


def sign(a) -> Expr:
    """Return ``sign(a)``: 1, 0 or -1 (Modelica's ``sign``), as two branches."""
    a = as_expr(a)
    return ite("<", 0, a, 1, ite("<", a, 0, -1, 0))


def clamp(x, lo, hi) -> Expr:
    """Return ``x`` saturated to ``[lo, hi]``: ``min(max(x, lo), hi)`` (Modelica's ``Limiter`` for ``lo <= hi``)."""
    lo, hi = as_expr(lo), as_expr(hi)
    if lo.is_const and hi.is_const and lo.value > hi.value:
        raise ExpressionError(f"clamp to [{_show(lo)}, {_show(hi)}]: the lower limit exceeds the upper one")
    return minimum(maximum(x, lo), hi)


def semilinear(x, positive, negative) -> Expr:
    """Return Modelica's ``semiLinear(x, positive, negative)``: ``positive * x`` where ``x >= 0``, else ``negative * x``."""
    x = as_expr(x)
    return ite(">=", x, 0, mul(positive, x), mul(negative, x))


def table(x, data: Table) -> Expr:
    """Return the node of the table ``data`` (a ``Table``, see ``make_table``) at ``x`` (exact)."""
    x = as_expr(x)
    if not isinstance(data, Table):
        raise ExpressionError(f"table data {data!r}: expected a Table (see make_table)")
    if x.is_const:
        return const(data.at(x.value))
    return _intern("table", (x,), data)


def rebuild(node: Expr, args: tuple[Expr, ...]) -> Expr:
    """Return a node of ``node``'s kind and value over new arguments, through the smart constructors."""
    kind = node.kind
    if kind in ("const", "var"):
        return node
    if kind == "add":
        return add(*args)
    if kind == "sub":
        return sub(*args)
    if kind == "mul":
        return mul(*args)
    if kind == "div":
        return div(*args)
    if kind == "neg":
        return neg(args[0])
    if kind == "pow":
        return power(args[0], const(node.value))
    if kind == "ite":
        return ite(node.value, *args)
    if kind == "min":
        return minimum(*args)
    if kind == "max":
        return maximum(*args)
    if kind == "abs":
        return absolute(args[0])
    if kind == "table":
        return table(args[0], node.value)
    return call(kind, args[0])


def _show(e: Expr) -> str:
    text = e.to_string()
    return text if len(text) <= 80 else text[:77] + "..."


# -- traversal ----------------------------------------------------------------

def postorder(roots: Iterable[Expr]) -> Iterator[Expr]:
    """Yield every node reachable from ``roots`` once, children before parents (iterative)."""
    seen: set[int] = set()
    for root in roots:
        if id(root) in seen:
            continue
        stack = [(root, False)]
        while stack:
            node, expanded = stack.pop()
            if expanded:
                yield node
                continue
            if id(node) in seen:
                continue
            seen.add(id(node))
            stack.append((node, True))
            for child in reversed(node.args):
                if id(child) not in seen:
                    stack.append((child, False))


def transform(roots: Iterable[Expr], fn: Callable[[Expr, tuple], object]) -> list:
    """Return ``fn(node, transformed_args)`` for each root, computed once per shared node."""
    roots = list(roots)
    done: dict[int, object] = {}
    for node in postorder(roots):
        done[id(node)] = fn(node, tuple(done[id(a)] for a in node.args))
    return [done[id(r)] for r in roots]


def _flatten(root: Expr) -> tuple:
    index: dict[int, int] = {}
    out = []
    for node in postorder([root]):
        index[id(node)] = len(out)
        out.append((node.kind, tuple(index[id(a)] for a in node.args), node.value))
    return tuple(out)


def _rebuild(flat: tuple) -> Expr:
    nodes: list[Expr] = []
    for kind, arg_ix, value in flat:
        nodes.append(_intern(kind, tuple(nodes[i] for i in arg_ix), value))
    return nodes[-1]
