"""The problem-file expression language: a whitelisted reader of Python's ``ast``, never ``eval``.

Accepted: numbers (int and float literals, kept exact), names (``fmireach.expr.names``: an FMU
name such as ``damper.w_rel``, ``body.r_0[1]`` or ``'damper.w_rel'`` is one token, a network
output ``y[0]`` too), ``+ - * / **``, unary ``- +``, parentheses, calls of ``FUNCTIONS`` and of
the piecewise functions ``PIECEWISE_FUNCTIONS``: ``ite(l < r, a, b)`` (also ``<= > >=``),
``min(a, b)``, ``max(a, b)``, ``abs(a)``, ``sign(a)``, ``clamp(x, lo, hi)``,
``semilinear(x, kpos, kneg)``, ``table(x, [x0, x1, ...], [y0, y1, ...])`` (linear
extrapolation) and ``table_hold(x, [...], [...])`` (the end values held); table data are
numbers or constant arithmetic, the breakpoints strictly increasing.
Conditions (``parse_condition``) add comparisons and ``and``. Everything else is refused with an
``ExpressionError`` giving the text, the column (1-based) and what was expected.

Python's grammar reads everything but the names: a name token that is not a plain identifier is
replaced, before ``ast.parse``, by an identifier of as many bytes at the same place, so the tree
keeps every column and the reader takes the name back by its position.

A decimal literal denotes the float64 nearest to it, exactly (as in Python, C
and the FMU's own code): ``0.1`` is ``3602879701896397 / 2**55``. Write ``1/10``
for the rational one tenth; constant arithmetic is folded exactly, so it stays
``Fraction(1, 10)`` and rigorous evaluation encloses it.
"""

from __future__ import annotations

import ast
import bisect
import difflib
import re
import warnings
from dataclasses import dataclass
from typing import Collection, Mapping

from fmireach.errors import ExpressionError
from fmireach.expr import names as name_tokens
from fmireach.expr import nodes
from fmireach.expr.nodes import FUNCTIONS, NON_SMOOTH, Expr, add, call, const, div, mul, neg, power, sub, var

#: Longest expression text accepted.
MAX_LENGTH = 10_000
#: Deepest nesting accepted: calls, powers, signs and right operands each add a level; grouping
#: parentheses and the left operands of a chain ``a + b - c`` do not.
MAX_DEPTH = 100

#: The piecewise functions of the language: how each is called, and its number of arguments.
PIECEWISE_FUNCTIONS: dict[str, tuple[str, int]] = {
    "ite": ("ite(l < r, a, b)", 3), "min": ("min(a, b)", 2), "max": ("max(a, b)", 2), "abs": ("abs(a)", 1),
    "sign": ("sign(a)", 1), "clamp": ("clamp(x, lo, hi)", 3), "semilinear": ("semilinear(x, kpos, kneg)", 3),
    "table": ("table(x, [x0, x1, ...], [y0, y1, ...])", 3),
    "table_hold": ("table_hold(x, [x0, x1, ...], [y0, y1, ...])", 3),
}
_ALL_FUNCTIONS = FUNCTIONS + tuple(PIECEWISE_FUNCTIONS)
_SUPPORTED = "supported functions: " + ", ".join(_ALL_FUNCTIONS)
# C's names of functions the language writes otherwise
_C_NAMES = {"fabs": "abs", "fmin": "min", "fmax": "max"}
_RELATION = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">="}
_PIECEWISE_BUILD = {
    "min": nodes.minimum, "max": nodes.maximum, "abs": nodes.absolute, "sign": nodes.sign, "clamp": nodes.clamp,
    "semilinear": nodes.semilinear,
}

_BINARY = {ast.Add: add, ast.Sub: sub, ast.Mult: mul, ast.Div: div, ast.Pow: power}
_CHAIN = (ast.Add, ast.Sub, ast.Mult, ast.Div)
_OPERATOR_HINT = {
    ast.BitXor: "'^' is not a power here; use '**' (e.g. x**2)",
    ast.FloorDiv: "'//' is not allowed; use '/'",
    ast.Mod: "'%' is not allowed",
    ast.MatMult: "'@' is not allowed",
    ast.LShift: "'<<' is not allowed", ast.RShift: "'>>' is not allowed",
    ast.BitAnd: "'&' is not allowed; use 'and' between conditions",
    ast.BitOr: "'|' is not allowed",
}


# Numbers and double-quoted strings are matched first, so that no name is seen inside them.
_SCAN = re.compile(
    r"(?P<number>0[xXoObB][0-9a-fA-F_]*|(?:\d[\d_]*(?:\.[\d_]*)?|\.\d[\d_]*)(?:[eE][+-]?[\d_]+)?[jJ]?)"
    r'|(?P<string>"(?:[^"\\\r\n]|\\.)*")'
    rf"|(?P<name>{name_tokens.NAME.pattern})")
_LINE_BREAK = re.compile(r"\r\n|\r|\n")


def _mask_names(text: str) -> tuple[str, dict[tuple[int, int], str]]:
    """Return ``text`` with each name token that is not a plain identifier replaced by underscores, same bytes.

    The second value maps (line, byte column) of each replacement, as ``ast`` counts them, to
    the name (indices written plainly). A token glued to a letter, digit, quote or a dot before
    it is left as it is (``b'x'``, ``(a).b``), so Python refuses it with its own message.
    """
    tokens: dict[tuple[int, int], str] = {}
    pieces, done = [], 0
    line_starts = [0] + [m.end() for m in _LINE_BREAK.finditer(text)]
    for m in _SCAN.finditer(text):
        token = m.group("name")
        if token is None or not any(c in token for c in ".['"):
            continue
        start, end = m.span()
        before = text[start - 1] if start else " "
        after = text[end] if end < len(text) else " "
        if before.isalnum() or before in "_'\"." or after.isalnum() or after in "_'\"":
            continue
        line = bisect.bisect_right(line_starts, start)
        column = len(text[line_starts[line - 1]:start].encode())
        tokens[(line, column)] = name_tokens.normal(token)
        pieces += [text[done:start], "_" * len(token.encode())]
        done = end
    pieces.append(text[done:])
    return "".join(pieces), tokens


@dataclass(frozen=True)
class Inequality:
    """``expr >= 0`` (``strict=False``) or ``expr > 0`` (``strict=True``)."""

    expr: Expr
    strict: bool

    def to_string(self) -> str:
        """Return the inequality in the problem-file language."""
        return f"{self.expr.to_string()} {'>' if self.strict else '>='} 0"


@dataclass(frozen=True)
class Condition:
    """A conjunction of inequalities, each normalised to ``g(x) >= 0`` or ``g(x) > 0``."""

    inequalities: tuple[Inequality, ...]
    text: str

    def variables(self) -> frozenset[str]:
        """Return the names of the variables the condition depends on (exact)."""
        return frozenset().union(*(q.expr.variables() for q in self.inequalities))

    def to_string(self) -> str:
        """Return the normalised condition in the problem-file language."""
        return " and ".join(q.to_string() for q in self.inequalities)


class _Reader:
    def __init__(self, text: str, names: Collection[str] | None, what: str, others: Mapping[str, str] | None = None):
        self.text = text
        self.names = None if names is None else set(names)
        self.others = others or {}
        self.what = what
        self.lead = len(text) - len(text.lstrip()) if isinstance(text, str) else 0
        self._lines: list[bytes] | None = None
        self.tokens: dict[tuple[int, int], str] = {}

    def shown(self) -> str:
        text = self.text if len(self.text) <= 80 else self.text[:77] + "..."
        return repr(text)

    def fail(self, node: ast.AST | None, message: str, column: int | None = None) -> ExpressionError:
        if column is None and node is not None and hasattr(node, "col_offset"):
            # ast counts bytes of UTF-8; a message counts characters
            column = len(self.lines()[node.lineno - 1][:node.col_offset].decode(errors="replace")) + 1
        where = f" at column {column + self.lead}" if column else ""
        return ExpressionError(f"{self.what} {self.shown()}{where}: {message}")

    def tree(self) -> ast.expr:
        if not isinstance(self.text, str):
            raise ExpressionError(f"{self.what} {self.text!r}: expected a string")
        if not self.text.strip():
            raise self.fail(None, "empty; expected an expression such as 'x + 1'")
        if len(self.text) > MAX_LENGTH:
            raise ExpressionError(f"{self.what} of {len(self.text)} characters: too long; "
                                  f"at most {MAX_LENGTH} characters are accepted")
        deep = f"nested too deeply or too long a chain for the parser; at most {MAX_DEPTH} levels are accepted"
        try:
            with warnings.catch_warnings():
                # "1and x" parses with a warning in Python; here it is an error, and nothing is printed
                warnings.simplefilter("error", SyntaxWarning)
                masked, self.tokens = _mask_names(self.text.strip())
                return ast.parse(masked, mode="eval").body
        except SyntaxWarning as exc:
            raise self.fail(None, f"syntax error ({exc}); expected numbers, names, + - * / **, "
                            "parentheses and function calls") from None
        except SyntaxError as exc:
            if "nested" in str(exc.msg):
                raise self.fail(None, deep, exc.offset) from None
            raise self.fail(None, f"syntax error ({exc.msg}); expected numbers, names, + - * / **, "
                            "parentheses and function calls", exc.offset) from None
        except (RecursionError, MemoryError):
            raise self.fail(None, deep) from None
        except UnicodeError:
            raise self.fail(None, "not valid Unicode text") from None
        except ValueError as exc:  # e.g. an integer literal longer than Python converts
            raise self.fail(None, f"{exc}; expected numbers, names, + - * / **, parentheses and function calls") \
                from None

    def expr(self, node: ast.AST, depth: int) -> Expr:
        if depth > MAX_DEPTH:
            raise self.fail(node, f"nested too deeply; at most {MAX_DEPTH} levels are accepted")
        if isinstance(node, ast.BinOp) and isinstance(node.op, _CHAIN):
            # Walk the left spine iteratively: a long sum is one level, not thousands.
            spine = []
            while isinstance(node, ast.BinOp) and isinstance(node.op, _CHAIN):
                spine.append(node)
                node = node.left
            result = self.expr(node, depth + 1)
            for b in reversed(spine):
                result = self.binary(b, result, self.expr(b.right, depth + 1))
            return result
        if isinstance(node, ast.BinOp):
            left = self.expr(node.left, depth + 1)
            return self.binary(node, left, self.expr(node.right, depth + 1))
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.USub):
                return neg(self.expr(node.operand, depth + 1))
            if isinstance(node.op, ast.UAdd):
                return self.expr(node.operand, depth + 1)
            if isinstance(node.op, ast.Not):
                raise self.fail(node, "'not' is not allowed; write the opposite inequality")
            raise self.fail(node, "'~' is not allowed")
        if isinstance(node, ast.Constant):
            return self.number(node)
        if isinstance(node, ast.Name):
            return self.name(node, self.written(node))
        if isinstance(node, ast.Call):
            return self.call(node, depth)
        if isinstance(node, ast.Subscript):
            return self.subscript(node)
        if isinstance(node, ast.Attribute):
            raise self.fail(node, "attribute access is not allowed; a dotted name such as body.v is written "
                            "without spaces or parentheses around its dots")
        if isinstance(node, (ast.Compare, ast.BoolOp)):
            raise self.fail(node, "a comparison or 'and' is not an expression here; "
                            "conditions are only accepted where a condition is expected")
        if isinstance(node, ast.IfExp):
            raise self.fail(node, "conditional expressions are written ite(l < r, a, b) here")
        raise self.fail(node, f"{type(node).__name__.lower()} is not allowed; expected numbers, names, "
                        "+ - * / **, parentheses and function calls")

    def binary(self, node: ast.BinOp, left: Expr, right: Expr) -> Expr:
        op = _BINARY.get(type(node.op))
        if op is None:
            raise self.fail(node, _OPERATOR_HINT.get(type(node.op), "operator not allowed"))
        try:
            return op(left, right)
        except ExpressionError as exc:
            raise self.fail(node, str(exc)) from None

    def number(self, node: ast.Constant) -> Expr:
        value = node.value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(node, f"{value!r} is not a real number; expected a number such as 2 or 0.5")
        if isinstance(value, float) and value in (float("inf"), float("-inf")):
            raise self.fail(node, "number out of range (overflows to infinity); expected a finite number")
        if value == 0 and any(c in "123456789" for c in self.literal(node).split("e")[0].split("E")[0]):
            raise self.fail(node, "number underflows to 0 in float64; write it as a product, e.g. 1e-200 * 1e-200")
        return const(value)

    def lines(self) -> list[bytes]:
        """Return the lines of the stripped text in UTF-8, split at line breaks as ``ast`` splits them."""
        # split once per text: ast.get_source_segment splits the whole text on every call,
        # quadratic in the number of literals
        if self._lines is None:
            self._lines = [line.encode() for line in _LINE_BREAK.split(self.text.strip())]
        return self._lines

    def literal(self, node: ast.Constant) -> str:
        """Return the source text of the one-line token ``node`` in the stripped text."""
        if node.lineno != node.end_lineno:
            return ""
        return self.lines()[node.lineno - 1][node.col_offset:node.end_col_offset].decode(errors="replace")

    def written(self, node: ast.Name) -> str:
        """Return the name as written at ``node`` (a masked token's text, indices written plainly)."""
        return self.tokens.get((node.lineno, node.col_offset), node.id)

    def name(self, node: ast.AST, name: str) -> Expr:
        if self.names is None:
            return var(name)
        found = name_tokens.matches(name, self.names)
        if not found:
            other = name_tokens.matches(name, self.others)
            if len(other) == 1:
                raise self.fail(node, f"{name!r} is {self.others[other[0]]}; "
                                f"{name_tokens.hint(name, self.names, 'known names:')}")
            raise self.fail(node, f"unknown name {name!r}; {name_tokens.hint(name, self.names, 'known names:')}")
        if len(found) > 1:
            raise self.fail(node, name_tokens.ambiguous(name, found))
        return var(found[0])

    def call(self, node: ast.Call, depth: int) -> Expr:
        fname = self.written(node.func) if isinstance(node.func, ast.Name) else None
        if fname is None:
            raise self.fail(node, "only calls of " + ", ".join(_ALL_FUNCTIONS) + " are allowed")
        if fname in PIECEWISE_FUNCTIONS:
            return self.piecewise(node, fname, depth)
        if fname in _C_NAMES:
            raise self.fail(node, f"{fname} is C's name; write {PIECEWISE_FUNCTIONS[_C_NAMES[fname]][0]}")
        if fname in NON_SMOOTH:
            raise self.fail(node, f"{fname} is not supported yet (non-smooth: its jumps are events); {_SUPPORTED}")
        if fname not in FUNCTIONS:
            close = difflib.get_close_matches(fname, _ALL_FUNCTIONS, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            raise self.fail(node, f"unknown function {fname!r}; {hint}{_SUPPORTED}")
        if node.keywords or len(node.args) != 1:
            raise self.fail(node, f"{fname} takes exactly one argument")
        return self.built(node, call, fname, self.expr(node.args[0], depth + 1))

    def built(self, node: ast.AST, build, *args) -> Expr:
        """Return ``build(*args)``, a constructor's ExpressionError given the text and the column of ``node``."""
        try:
            return build(*args)
        except ExpressionError as exc:
            if str(exc).startswith(self.what + " "):
                raise
            raise self.fail(node, str(exc)) from None

    def piecewise(self, node: ast.Call, fname: str, depth: int) -> Expr:
        usage, count = PIECEWISE_FUNCTIONS[fname]
        if node.keywords or len(node.args) != count:
            given = len(node.args) + len(node.keywords)
            raise self.fail(node, f"{fname} takes {count} argument{'s' if count > 1 else ''}, got {given}: "
                            f"write {usage}")
        if fname == "ite":
            op, left, right = self.relation(node.args[0], depth)
            a, b = (self.expr(arg, depth + 1) for arg in node.args[1:])
            return self.built(node, nodes.ite, op, left, right, a, b)
        if fname.startswith("table"):
            x = self.expr(node.args[0], depth + 1)
            xs = self.numbers(node.args[1], "breakpoints", usage, depth)
            ys = self.numbers(node.args[2], "values", usage, depth)
            if len(xs) != len(ys) or len(xs) < 2:
                raise self.fail(node.args[2], f"{_count(len(xs), 'breakpoint')} and {_count(len(ys), 'value')}: "
                                "a table needs as many values as breakpoints, at least two")
            for i in range(1, len(xs)):
                if not xs[i - 1] < xs[i]:
                    raise self.fail(node.args[1].elts[i], f"breakpoint {_shown_number(xs[i])} after "
                                    f"{_shown_number(xs[i - 1])}: the breakpoints must be strictly increasing")
            data = nodes.make_table(xs, ys, "hold" if fname == "table_hold" else "linear")
            return nodes.table(x, data)
        args = [self.expr(arg, depth + 1) for arg in node.args]
        return self.built(node, _PIECEWISE_BUILD[fname], *args)

    def relation(self, node: ast.AST, depth: int) -> tuple[str, Expr, Expr]:
        """Return ``(op, l, r)`` of the one relation ``l op r`` that is an ``ite``'s first argument."""
        wanted = "the first argument of ite is one relation l < r, l <= r, l > r or l >= r"
        if not isinstance(node, ast.Compare):
            raise self.fail(node, wanted)
        if len(node.ops) != 1:
            raise self.fail(node, f"a chain of {len(node.ops)} relations; {wanted}")
        op = _RELATION.get(type(node.ops[0]))
        if op is None:
            undecidable = isinstance(node.ops[0], (ast.Eq, ast.NotEq))
            raise self.fail(node, wanted + ("; '==' and '!=' cannot be decided on sets" if undecidable else ""))
        return op, self.expr(node.left, depth + 1), self.expr(node.comparators[0], depth + 1)

    def numbers(self, node: ast.AST, what: str, usage: str, depth: int) -> list:
        """Return the exact constants of the literal list ``node`` (a table's breakpoints or values)."""
        if not isinstance(node, ast.List):
            raise self.fail(node, f"the table's {what} are a list of numbers such as [0, 1, 2]: write {usage}")
        out = []
        for element in node.elts:
            value = self.expr(element, depth + 1)
            if not value.is_const:
                raise self.fail(element, f"the table's {what} are numbers or constant arithmetic such as 1/3, "
                                f"not {value.to_string()!r}")
            out.append(value.value)
        return out

    def subscript(self, node: ast.Subscript) -> Expr:
        # an index written right after a name is part of the name token; anything else is refused
        raise self.fail(node, "subscripts are only allowed as name[integer], part of the name: "
                        "y[0], x[2] or T[1,2], with no space before '['")

    def condition(self, node: ast.AST) -> list[Inequality]:
        if isinstance(node, ast.BoolOp):
            if not isinstance(node.op, ast.And):
                raise self.fail(node, "'or' is not allowed; a condition is a conjunction joined by 'and'")
            return [q for value in node.values for q in self.condition(value)]
        if not isinstance(node, ast.Compare):
            raise self.fail(node, "expected an inequality such as 'x >= 1' (conjunctions with 'and')")
        sides = [self.expr(node.left, 1)] + [self.expr(c, 1) for c in node.comparators]
        out = []
        for op, lhs, rhs in zip(node.ops, sides, sides[1:]):
            if isinstance(op, (ast.GtE, ast.Gt)):
                g = sub(lhs, rhs)
            elif isinstance(op, (ast.LtE, ast.Lt)):
                g = sub(rhs, lhs)
            else:
                raise self.fail(node, "only <=, <, >=, > are allowed in a condition"
                                + ("; '==' cannot be decided on sets, use a pair of inequalities"
                                   if isinstance(op, (ast.Eq, ast.NotEq)) else ""))
            out.append(Inequality(g, isinstance(op, (ast.Gt, ast.Lt))))
        return out


def _count(n: int, what: str) -> str:
    return f"{n} {what}{'' if n == 1 else 's'}"


def _shown_number(value) -> str:
    return str(value) if value.denominator == 1 else repr(float(value))


def parse(text: str, names: Collection[str] | None = None, others: Mapping[str, str] | None = None) -> Expr:
    """Return the expression of ``text``; with ``names``, every variable is the one of them it denotes.

    Without ``names`` a variable is its name as written (indices written plainly); with them, it is
    the name of ``names`` that ``fmireach.expr.names.matches`` finds, and another name is an error.
    ``others`` maps names that exist but cannot be used here to what they are, for that error
    (``{"I": "an output of the FMU, not a state or parameter"}``).
    """
    reader = _Reader(text, names, "expression", others)
    return reader.expr(reader.tree(), 0)


def parse_condition(text: str, names: Collection[str] | None = None,
                    others: Mapping[str, str] | None = None) -> Condition:
    """Return the conjunction of inequalities of ``text`` (``a >= b and c < d``, chains ``a <= x <= b``)."""
    reader = _Reader(text, names, "condition", others)
    return Condition(tuple(reader.condition(reader.tree())), text)
