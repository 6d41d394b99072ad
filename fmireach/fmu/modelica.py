"""Parser of the flat Modelica subset that fmireach exports to FMUs.

The subset (a strict subset of Modelica 3, so any Modelica tool accepts it)::

    model Name "doc"
      parameter Real p = 1.0 "doc";
      input Real u(start = 0.0);
      output Real y;
      Real x(start = 0.5, unit = "m", fixed = true) "doc";
      Real a;                       // algebraic (a local variable)
    equation
      der(x) = -p*x + u;
      a = x^2;
      y = 2*a;
    end Name;

Expressions follow the Modelica grammar: ``[+|-] term {(+|-) term}``, terms of
factors joined by ``*`` and ``/``, a factor is ``primary [^ primary]``, a
primary a number, a name, a call of one of ``FUNCTIONS`` or a parenthesised
expression. ``time`` is the built-in independent variable: any equation may
read it (``der(x) = -x + sin(time);``), none may declare or define it; in the
generated C it is the instance's time. Comments ``//`` and ``/* */``. Every
``Real`` with a ``der(x)`` equation is a state; every output and local has
exactly one algebraic equation; algebraic equations are sorted by dependency
and cycles refused.
Errors are ``InputError`` with ``file:line:col`` and what was expected.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from fmireach.errors import InputError

#: Elementary functions of the subset (each one argument, from C <math.h>).
FUNCTIONS = ("sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "exp", "log", "sqrt")

_KEYWORDS = {"model", "end", "parameter", "input", "output", "Real", "equation", "der", "true", "false"}
#: The built-in independent variable: read by equations, never declared.
TIME = "time"

# Names that would clash in generated C, in FMI ("time") or in Modelica.
_RESERVED = _KEYWORDS | set(FUNCTIONS) | {
    "time", "algorithm", "and", "annotation", "block", "break", "class", "connect", "constant", "discrete",
    "each", "else", "elseif", "elsewhen", "encapsulated", "enumeration", "extends", "external", "final",
    "flow", "for", "function", "if", "import", "initial", "inner", "loop", "not", "or", "outer", "package",
    "partial", "protected", "public", "record", "redeclare", "replaceable", "return", "stream", "then",
    "type", "when", "while", "within", "auto", "case", "char", "const", "continue", "default", "do",
    "double", "enum", "extern", "float", "goto", "inline", "int", "long", "register", "restrict", "short",
    "signed", "sizeof", "static", "struct", "switch", "typedef", "union", "unsigned", "void", "volatile",
    "comp", "pow", "M",
}

_TOKEN = re.compile(
    r"(?P<space>[ \t\r\n]+)|(?P<line_comment>//[^\n]*)|(?P<block_comment>/\*.*?\*/)"
    r"|(?P<number>[0-9]+(?:\.[0-9]*)?(?:[eE][+-]?[0-9]+)?)"
    r"|(?P<name>[A-Za-z_][A-Za-z0-9_]*)|(?P<string>\"(?:[^\"\\]|\\.)*\")|(?P<symbol>[()=,;+\-*/^])",
    re.DOTALL,
)

# Modelica string escapes (\" \\ \n ...); any other escaped character stands for itself.
_ESCAPE = re.compile(r"\\(.)", re.DOTALL)
_ESCAPES = {"n": "\n", "t": "\t", "r": "\r", "a": "\a", "b": "\b", "f": "\f", "v": "\v"}


# Expressions ---------------------------------------------------------------------------------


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


Expr = Number | Name | Neg | Binary | Call


def names(expr: Expr) -> set[str]:
    """Return the variable names an expression reads."""
    if isinstance(expr, Name):
        return {expr.name}
    if isinstance(expr, Number):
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


# Models -----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Declaration:
    """One ``Real`` declaration; ``kind`` is parameter, input, output, state or local."""

    kind: str
    name: str
    start: float | None
    unit: str | None
    description: str | None
    line: int


@dataclass(frozen=True)
class Equation:
    """``der(target) = rhs`` (``is_derivative``) or ``target = rhs``."""

    target: str
    rhs: Expr
    is_derivative: bool
    line: int


@dataclass(frozen=True)
class Model:
    """A parsed and checked model: declarations in source order, equations ready to compute.

    ``algebraic`` holds the algebraic equations in an order in which each only
    reads parameters, inputs, states and variables computed before it;
    ``derivatives`` maps each state (declaration order) to its right-hand side.
    """

    name: str
    description: str | None
    declarations: tuple[Declaration, ...]
    algebraic: tuple[Equation, ...]
    derivatives: dict[str, Expr]

    def of_kind(self, kind: str) -> tuple[Declaration, ...]:
        """Return the declarations of one kind, in source order."""
        return tuple(d for d in self.declarations if d.kind == kind)

    @property
    def states(self) -> tuple[str, ...]:
        """Return the state names in declaration order."""
        return tuple(d.name for d in self.of_kind("state"))

    def rhs(self, state_values: dict[str, float], env: dict[str, float], time: float = 0.0) -> dict[str, float]:
        """Return der(x) for every state at ``time``, floats (parameters and inputs in ``env``)."""
        values = {TIME: time}
        values.update(env)
        values.update(state_values)
        for equation in self.algebraic:
            values[equation.target] = evaluate(equation.rhs, values)
        return {x: evaluate(e, values) for x, e in self.derivatives.items()}


# Parser -----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Token:
    kind: str
    text: str
    line: int
    col: int


class _Parser:
    """Recursive-descent parser over a token list; errors name file:line:col."""

    def __init__(self, text: str, source: str) -> None:
        self.source = source
        self.tokens = self._tokenize(text)
        self.pos = 0

    def _tokenize(self, text: str) -> list[_Token]:
        tokens = []
        pos, line, line_start = 0, 1, 0
        while pos < len(text):
            if text.startswith("/*", pos) and text.find("*/", pos + 2) < 0:
                self._fail_at(line, pos - line_start + 1, "an end of comment '*/'", "end of file")
            match = _TOKEN.match(text, pos)
            if match is None:
                self._fail_at(line, pos - line_start + 1, "a name, number, string or one of ( ) = , ; + - * / ^",
                              repr(text[pos]))
            kind = match.lastgroup
            if kind not in ("space", "line_comment", "block_comment"):
                tokens.append(_Token(kind, match.group(), line, pos - line_start + 1))
            newlines = match.group().count("\n")
            if newlines:
                line += newlines
                line_start = match.start() + match.group().rindex("\n") + 1
            pos = match.end()
        tokens.append(_Token("eof", "", line, pos - line_start + 1))
        return tokens

    def _fail_at(self, line: int, col: int, expected: str, found: str) -> None:
        raise InputError(f"{self.source}:{line}:{col}: expected {expected}, found {found}")

    def fail(self, expected: str, token: _Token | None = None) -> None:
        token = token or self.peek()
        found = "end of file" if token.kind == "eof" else repr(token.text)
        self._fail_at(token.line, token.col, expected, found)

    def error(self, token: _Token, message: str) -> InputError:
        return InputError(f"{self.source}:{token.line}:{token.col}: {message}")

    def peek(self) -> _Token:
        return self.tokens[self.pos]

    def next(self) -> _Token:
        token = self.tokens[self.pos]
        self.pos += 1
        return token

    def accept(self, text: str) -> bool:
        token = self.peek()
        if token.kind in ("symbol", "name") and token.text == text:
            self.pos += 1
            return True
        return False

    def expect(self, text: str, what: str | None = None) -> _Token:
        token = self.peek()
        if token.kind in ("symbol", "name") and token.text == text:
            return self.next()
        self.fail(what or f"'{text}'")

    def identifier(self, what: str) -> _Token:
        token = self.peek()
        if token.kind != "name" or token.text in _KEYWORDS:
            self.fail(what)
        return self.next()

    def optional_string(self) -> str | None:
        if self.peek().kind == "string":
            return _ESCAPE.sub(lambda m: _ESCAPES.get(m.group(1), m.group(1)), self.next().text[1:-1])
        return None

    def signed_number(self, what: str) -> float:
        negative = self.accept("-")
        if not negative:
            self.accept("+")
        if self.peek().kind != "number":
            self.fail(what)
        value = self.number()
        return -value if negative else value

    def number(self) -> float:
        token = self.next()
        value = float(token.text)
        if math.isinf(value):
            raise self.error(token, f"number {token.text} is out of the double range")
        return value

    # model ::= model NAME [STRING] {declaration ;} equation {equation ;} end NAME ;
    def model(self) -> tuple[str, str | None, list[Declaration], list[tuple[_Token, Equation]]]:
        self.expect("model", "'model' at the start of the file")
        name = self.identifier("the model name")
        description = self.optional_string()
        declarations = []
        while not (self.peek().kind == "name" and self.peek().text in ("equation", "end")):
            declarations.append(self.declaration())
        equations = []
        if self.accept("equation"):
            while not (self.peek().kind == "name" and self.peek().text == "end"):
                equations.append(self.equation())
        self.expect("end", "an equation or 'end'")
        end_name = self.identifier(f"'{name.text}' after 'end'")
        if end_name.text != name.text:
            self.fail(f"'{name.text}' after 'end' (the model's name)", end_name)
        self.expect(";")
        if self.peek().kind != "eof":
            self.fail("end of file after the model")
        return name.text, description, declarations, equations

    def declaration(self) -> Declaration:
        first = self.peek()
        prefix = None
        for word in ("parameter", "input", "output"):
            if self.accept(word):
                prefix = word
                break
        self.expect("Real", "a declaration ('parameter', 'input', 'output' or 'Real'), 'equation' or 'end'")
        name = self.identifier("a variable name")
        if name.text in _RESERVED:
            raise self.error(name, f"{name.text!r} is reserved (Modelica, C or FMI); rename the variable")
        start = unit = None
        if self.accept("("):
            while True:
                key = self.identifier("a modifier: start, unit or fixed")
                self.expect("=")
                if key.text == "start":
                    start = self.signed_number("a number for start")
                elif key.text == "unit":
                    if self.peek().kind != "string":
                        self.fail("a string for unit")
                    unit = self.optional_string()
                elif key.text == "fixed":
                    if not (self.accept("true") or self.accept("false")):
                        self.fail("true or false for fixed")
                else:
                    self.fail("a modifier: start, unit or fixed", key)
                if not self.accept(","):
                    break
            self.expect(")", "',' or ')'")
        if prefix == "parameter":
            self.expect("=", "'=' and the parameter's value")
            start = self.signed_number("a number as the parameter's value")
        description = self.optional_string()
        self.expect(";", "';' after the declaration")
        kind = prefix or "local"
        return Declaration(kind, name.text, start, unit, description, first.line)

    def equation(self) -> tuple[_Token, Equation]:
        first = self.peek()
        if self.accept("der"):
            self.expect("(", "'(' after der")
            target = self.identifier("a state name in der(...)")
            self.expect(")", "')' after the state name")
            is_derivative = True
        else:
            target = self.identifier("an equation 'der(x) = ...;' or 'y = ...;', or 'end'")
            is_derivative = False
        if target.text == TIME:
            raise self.error(target, "'time' is the independent variable (der(time) = 1); it cannot have an equation")
        self.expect("=", "'=' in the equation")
        rhs = self.expression()
        self.expect(";", "an operator or ';' after the expression")
        return first, Equation(target.text, rhs, is_derivative, first.line)

    def expression(self) -> Expr:
        if self.accept("-"):
            result: Expr = Neg(self.term())
        else:
            self.accept("+")
            result = self.term()
        while self.peek().kind == "symbol" and self.peek().text in "+-":
            op = self.next().text
            result = Binary(op, result, self.term())
        return result

    def term(self) -> Expr:
        result = self.factor()
        while self.peek().kind == "symbol" and self.peek().text in "*/":
            op = self.next().text
            result = Binary(op, result, self.factor())
        return result

    def factor(self) -> Expr:
        base = self.primary()
        if self.accept("^"):
            return Binary("^", base, self.primary())
        return base

    def primary(self) -> Expr:
        token = self.peek()
        if token.kind == "number":
            return Number(self.number(), token.text)
        if self.accept("("):
            inner = self.expression()
            self.expect(")", "an operator or ')'")
            return inner
        if token.kind == "name" and token.text not in _KEYWORDS:
            self.next()
            if self.accept("("):
                if token.text not in FUNCTIONS:
                    raise self.error(token, f"unknown function {token.text!r}; the subset has {', '.join(FUNCTIONS)}")
                arg = self.expression()
                self.expect(")", f"')' closing {token.text}(")
                return Call(token.text, arg)
            if token.text in FUNCTIONS:
                raise self.error(token, f"{token.text!r} is a function; call it as {token.text}(...)")
            return Name(token.text)
        self.fail("a number, a name, a function call or '('")


def parse(text: str, source: str = "<model>") -> Model:
    """Return the checked model of a Modelica-subset text; ``source`` names it in errors."""
    parser = _Parser(text, source)
    name, description, raw_declarations, equations = parser.model()
    where = {eq.target: token for token, eq in equations}
    by_name: dict[str, Declaration] = {}
    for declaration in raw_declarations:
        if declaration.name in by_name:
            raise InputError(f"{source}:{declaration.line}: {declaration.name!r} is declared twice")
        by_name[declaration.name] = declaration

    derivatives: dict[str, Expr] = {}
    algebraic: dict[str, Equation] = {}
    for token, equation in equations:
        target = by_name.get(equation.target)
        place = f"{source}:{token.line}:{token.col}"
        if target is None:
            raise InputError(f"{place}: unknown variable {equation.target!r}; declare it as 'Real {equation.target};'")
        for used in sorted(names(equation.rhs) - {TIME}):
            if used not in by_name:
                raise InputError(f"{place}: unknown variable {used!r} in the equation of {equation.target!r}; "
                                 f"declare it")
        if target.kind in ("parameter", "input"):
            raise InputError(f"{place}: {target.kind} {target.name!r} cannot have an equation")
        table = derivatives if equation.is_derivative else algebraic
        if equation.target in derivatives or equation.target in algebraic:
            raise InputError(f"{place}: {equation.target!r} has a second equation; each variable has one")
        if equation.is_derivative and target.kind == "output":
            raise InputError(f"{place}: output {target.name!r} cannot be a state; declare a state and "
                             f"an output equation for it")
        table[equation.target] = equation.rhs if equation.is_derivative else equation

    declarations = []
    for d in raw_declarations:
        if d.name in derivatives:
            d = Declaration("state", d.name, 0.0 if d.start is None else d.start, d.unit, d.description, d.line)
        elif d.kind in ("output", "local") and d.name not in algebraic:
            raise InputError(f"{source}:{d.line}: {d.name!r} has no equation; add 'der({d.name}) = ...;' "
                             f"or '{d.name} = ...;'")
        declarations.append(d)
    order = _sort_algebraic(algebraic, source, where)
    state_order = [d.name for d in declarations if d.kind == "state"]
    return Model(name, description, tuple(declarations), tuple(order), {x: derivatives[x] for x in state_order})


def _sort_algebraic(equations: dict[str, Equation], source: str, where: dict[str, _Token]) -> list[Equation]:
    """Return the algebraic equations in dependency order; InputError naming a cycle."""
    order: list[Equation] = []
    done: set[str] = set()
    active: list[str] = []

    def visit(target: str) -> None:
        if target in done:
            return
        if target in active:
            cycle = active[active.index(target):] + [target]
            token = where[target]
            raise InputError(f"{source}:{token.line}:{token.col}: algebraic loop {' -> '.join(cycle)}; "
                             f"the subset needs explicit equations")
        active.append(target)
        for used in sorted(names(equations[target].rhs)):
            if used in equations:
                visit(used)
        active.pop()
        done.add(target)
        order.append(equations[target])

    for target in equations:
        visit(target)
    return order


def read(path: str | Path) -> Model:
    """Return the checked model of a ``.mo`` file; InputError naming the file when unreadable."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot be read as UTF-8 text ({exc})") from exc
    return parse(text, str(path))
