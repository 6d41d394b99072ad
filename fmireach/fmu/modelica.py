"""Parser of the flat Modelica subset that fmireach exports to FMUs.

The subset (a strict subset of Modelica 3, so any Modelica tool accepts it;
docs/modelica.md has an example of every construct)::

    within Plants;
    model Name "doc"
      import SI = Modelica.Units.SI;
      constant Real g = 9.81 "doc";
      parameter Real m(min = 0) = 1.0 "doc";
      parameter SI.Length l = 0.5;
      parameter Real J = m*l^2;      // bound: computed from other parameters
      input Real u(start = 0.0, min = -1, max = 1);
      output Real y;
      SI.Length x(start = 0.5, unit = "m", fixed = true) "doc";
      Real a;                        // algebraic (a local variable)
    equation
      J*der(x) = -m*g*x + u;         // linear in one der(): solved for der(x)
      a = x^2 "doc";
      y = 2*a;
      annotation(experiment(StopTime = 1));
    end Name;

Expressions follow the Modelica grammar: ``[+|-] term {(+|-) term}``, terms of
factors joined by ``*`` and ``/``, a factor is ``primary [^ primary]``, a
primary a number, a name, a call of one of ``FUNCTIONS`` or a parenthesised
expression. ``time`` is the built-in independent variable: any equation may
read it (``der(x) = -x + sin(time);``), none may declare or define it; in the
generated C it is the instance's time. Comments ``//`` and ``/* */``. Every
``Real`` with a ``der(x)`` equation is a state; an equation holding one
``der(x)`` is solved for it (``der(x) = (rhs - rest)/coefficient``, the
coefficient free of der()); every output and local has exactly one algebraic
equation ``y = ...`` (or a binding ``Real y = ...``); algebraic equations are
sorted by dependency and cycles refused. Constants are replaced by their
values; a parameter bound to an expression of other parameters is
"calculated": computed from them, in dependency order. Annotations are read
and ignored; so are ``displayUnit``, ``quantity``, ``nominal``, ``fixed`` and
``stateSelect``. Type names ``Modelica.Units.SI.X``, ``Modelica.SIunits.X``
(and their imported short forms, ``SI.X``) are ``Real``.

Errors are ``InputError`` with ``file:line:col`` and what was expected; a
Modelica construct outside the subset is named as such, in one message.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from fmireach.errors import InputError

#: Elementary functions of the subset (each one argument, from C <math.h>).
FUNCTIONS = ("sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "exp", "log", "sqrt")

#: The built-in independent variable: read by equations, never declared.
TIME = "time"

#: Packages whose type names stand for Real (``Modelica.Units.SI.Length``, ``Modelica.SIunits.Angle``).
SI_PACKAGES = ("Modelica.Units.SI", "Modelica.SIunits")

#: Attributes of Real the subset reads; ``min``/``max`` go into the model description, the rest is ignored.
ATTRIBUTES = ("start", "fixed", "min", "max", "nominal", "unit", "displayUnit", "quantity", "stateSelect")

_MODELICA_KEYWORDS = {
    "algorithm", "and", "annotation", "block", "break", "class", "connect", "connector", "constant",
    "constrainedby", "der", "discrete", "each", "else", "elseif", "elsewhen", "encapsulated", "end", "enumeration",
    "equation", "expandable", "extends", "external", "false", "final", "flow", "for", "function", "if", "import",
    "impure", "in", "initial", "inner", "input", "loop", "model", "not", "operator", "or", "outer", "output",
    "package", "parameter", "partial", "protected", "public", "pure", "record", "redeclare", "replaceable",
    "return", "stream", "then", "true", "type", "when", "while", "within",
}

# Names that would clash in generated C, in FMI ("time") or in Modelica.
_RESERVED = _MODELICA_KEYWORDS | set(FUNCTIONS) | {
    "time", "Real", "Integer", "Boolean", "String", "auto", "case", "char", "const", "continue", "default", "do",
    "double", "enum", "extern", "float", "goto", "inline", "int", "long", "register", "restrict", "short",
    "signed", "sizeof", "static", "struct", "switch", "typedef", "union", "unsigned", "void", "volatile",
    "comp", "pow", "M",
}

_TOKEN = re.compile(
    r"(?P<space>[ \t\r\n]+)|(?P<line_comment>//[^\n]*)|(?P<block_comment>/\*.*?\*/)"
    r"|(?P<number>[0-9]+(?:\.[0-9]*)?(?:[eE][+-]?[0-9]+)?)"
    r"|(?P<name>[A-Za-z_][A-Za-z0-9_]*)|(?P<quoted>'(?:[^'\\]|\\.)*')|(?P<string>\"(?:[^\"\\]|\\.)*\")"
    r"|(?P<symbol>:=|==|<>|<=|>=|\.[+\-*/^]|[(){}\[\],;.:=<>+\-*/^])",
    re.DOTALL,
)

# Modelica string escapes (\" \\ \n ...); any other escaped character stands for itself.
_ESCAPE = re.compile(r"\\(.)", re.DOTALL)
_ESCAPES = {"n": "\n", "t": "\t", "r": "\r", "a": "\a", "b": "\b", "f": "\f", "v": "\v"}

# Messages for Modelica constructs outside the subset, by the word that opens them.
_ENCLOSURES = "set-valued enclosures, which the verifier does not compute yet"
_EVENTS = "the verifier handles continuous plants only"
_FLATTEN = ("export a flattened model of Real variables, or the tool's own FMU (fmireach extracts OpenModelica's "
            "and Dymola's)")
_ARRAYS = "arrays are not in the subset: declare one Real per element (x1, x2, ...)"
_OUTSIDE = {
    "if": f"if-expressions are not in the subset yet: their branches need {_ENCLOSURES}",
    "when": f"when-equations (events) are not in the subset: {_EVENTS}",
    "algorithm": "algorithm sections are not in the subset: write the assignments as equations 'y = ...;'",
    "initial": "initial equations are not in the subset: give start values (Real x(start = 1.0))",
    "for": "for-loops are not in the subset: write one equation per element",
    "while": "while-loops are not in the subset: write the equations out",
    "connect": f"connect() / components of other classes are not in the subset: {_FLATTEN}",
    "extends": f"extends is not in the subset: copy the base class's declarations and equations in, or {_FLATTEN}",
    "discrete": f"discrete variables are not in the subset: {_EVENTS}",
    "function": "functions are not in the subset: write the function's body into the equations",
    "package": "packages are not in the subset: one model per file ('within Package;' above it is accepted)",
    "type": "type definitions are not in the subset: declare Real variables with attributes (unit = \"m\")",
    "flow": f"flow and stream variables are not in the subset (they belong to connectors): {_FLATTEN}",
    "stream": f"flow and stream variables are not in the subset (they belong to connectors): {_FLATTEN}",
    "Integer": "Integer variables are not in the subset: it has Real variables only",
    "Boolean": "Boolean variables are not in the subset: it has Real variables only",
    "String": "String variables are not in the subset: it has Real variables only",
}
_OUTSIDE.update({word: f"'{word}' classes are not in the subset: write one 'model Name ... end Name;' per file"
                 for word in ("block", "class", "record", "connector", "operator", "partial", "encapsulated",
                              "expandable")})
_OUTSIDE.update({word: f"'{word}' is not in the subset: remove it, or {_FLATTEN}"
                 for word in ("final", "each", "inner", "outer", "redeclare", "replaceable")})
_OUTSIDE_FUNCTIONS = {name: f"{name}() is not in the subset: {_EVENTS}"
                      for name in ("pre", "edge", "change", "sample", "initial", "terminal", "reinit")}
_OUTSIDE_FUNCTIONS.update({name: f"{name}() is not in the subset yet: non-smooth functions need {_ENCLOSURES}"
                           for name in ("abs", "sign", "min", "max", "floor", "ceil", "integer", "mod", "rem", "div")})
_OUTSIDE_FUNCTIONS.update({name: f"{name}() is not in the subset: remove it (a specification states what must hold)"
                           for name in ("assert", "terminate")})
_RELATION = (f"relations and Boolean expressions are not in the subset yet: they serve branches (if-expressions), "
             f"which need {_ENCLOSURES}")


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


@dataclass(frozen=True)
class _Der:
    """``der(state)`` as written in an equation; gone from every equation of a ``Model`` (solved for)."""

    state: str


Expr = Number | Name | Neg | Binary | Call


def names(expr: Expr) -> set[str]:
    """Return the variable names an expression reads."""
    if isinstance(expr, Name):
        return {expr.name}
    if isinstance(expr, (Number, _Der)):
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


def _substitute(expr: Expr, values: dict[str, Expr]) -> Expr:
    """Return ``expr`` with every name of ``values`` replaced by its expression."""
    if isinstance(expr, Name):
        return values.get(expr.name, expr)
    if isinstance(expr, (Number, _Der)):
        return expr
    if isinstance(expr, Neg):
        return Neg(_substitute(expr.arg, values))
    if isinstance(expr, Binary):
        return Binary(expr.op, _substitute(expr.left, values), _substitute(expr.right, values))
    return Call(expr.func, _substitute(expr.arg, values))


# Models -----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Declaration:
    """One ``Real`` declaration; ``kind`` is parameter, calculatedParameter, input, output, state or local.

    A calculatedParameter (a parameter bound to an expression of other
    parameters) has no ``start``: its value is computed (``Model.bound``).
    ``minimum``/``maximum`` are the declared ``min``/``max``, not enforced.
    """

    kind: str
    name: str
    start: float | None
    unit: str | None
    description: str | None
    line: int
    col: int = 0
    minimum: float | None = None
    maximum: float | None = None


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
    ``derivatives`` maps each state (declaration order) to its right-hand side;
    ``bound`` computes the calculated parameters from the others, in
    dependency order. Constants are already replaced by their values.
    """

    name: str
    description: str | None
    declarations: tuple[Declaration, ...]
    algebraic: tuple[Equation, ...]
    derivatives: dict[str, Expr]
    bound: tuple[Equation, ...] = ()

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
        for equation in self.bound + self.algebraic:
            values[equation.target] = evaluate(equation.rhs, values)
        return {x: evaluate(e, values) for x, e in self.derivatives.items()}


# Parser -----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Token:
    kind: str
    text: str
    line: int
    col: int


@dataclass
class _Raw:
    """A declaration as written: prefix (parameter, constant, input, output or None), attributes, binding."""

    prefix: str | None
    token: _Token
    attributes: dict[str, tuple[_Token, object]]
    binding: Expr | None
    description: str | None


class _Parser:
    """Recursive-descent parser over a token list; errors name file:line:col."""

    def __init__(self, text: str, source: str) -> None:
        self.source = source
        self.tokens = self._tokenize(text)
        self.pos = 0
        self.imports: dict[str, str] = {}

    def _tokenize(self, text: str) -> list[_Token]:
        tokens = []
        pos, line, line_start = 0, 1, 0
        while pos < len(text):
            if text.startswith("/*", pos) and text.find("*/", pos + 2) < 0:
                self._fail_at(line, pos - line_start + 1, "an end of comment '*/'", "end of file")
            match = _TOKEN.match(text, pos)
            if match is None:
                self._fail_at(line, pos - line_start + 1, "a name, a number, a string or a Modelica operator",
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

    def peek(self, ahead: int = 0) -> _Token:
        return self.tokens[min(self.pos + ahead, len(self.tokens) - 1)]

    def next(self) -> _Token:
        token = self.tokens[self.pos]
        self.pos += 1
        return token

    def at(self, *texts: str, ahead: int = 0) -> bool:
        token = self.peek(ahead)
        return token.kind in ("symbol", "name") and token.text in texts

    def accept(self, text: str) -> bool:
        if self.at(text):
            self.pos += 1
            return True
        return False

    def expect(self, text: str, what: str | None = None) -> _Token:
        if self.at(text):
            return self.next()
        self.fail(what or f"'{text}'")

    def refuse_outside(self, token: _Token, table: dict[str, str] = _OUTSIDE) -> None:
        """Raise the one message of a construct outside the subset when ``token`` opens one."""
        if token.kind == "name" and token.text in table:
            raise self.error(token, table[token.text])

    def identifier(self, what: str) -> _Token:
        token = self.peek()
        if token.kind == "quoted":
            raise self.error(token, f"quoted names ({token.text}) are not in the subset: use a plain identifier")
        if token.kind != "name" or token.text in _MODELICA_KEYWORDS:
            self.fail(what)
        return self.next()

    def dotted_name(self, what: str) -> tuple[_Token, str]:
        first = self.identifier(what)
        parts = [first.text]
        while self.accept("."):
            parts.append(self.identifier("a name after '.'").text)
        return first, ".".join(parts)

    def string_comment(self) -> str | None:
        """Return the doc string (``"a" + "b"`` concatenated) when one follows, else None."""
        if self.peek().kind != "string":
            return None
        parts = [self._string(self.next())]
        while self.at("+") and self.peek(1).kind == "string":
            self.next()
            parts.append(self._string(self.next()))
        return "".join(parts)

    @staticmethod
    def _string(token: _Token) -> str:
        return _ESCAPE.sub(lambda m: _ESCAPES.get(m.group(1), m.group(1)), token.text[1:-1])

    def comment(self) -> str | None:
        """Return a doc string and skip an annotation after it (Modelica's ``comment``)."""
        description = self.string_comment()
        self.annotation()
        return description

    def annotation(self) -> bool:
        """Skip ``annotation(...)`` with everything nested in it; return whether there was one."""
        if not self.at("annotation"):
            return False
        self.next()
        opening = self.expect("(", "'(' after annotation")
        closing = {"(": ")", "{": "}", "[": "]"}
        pending = [")"]
        while pending:
            token = self.next()
            if token.kind == "eof":
                raise self.error(opening, f"the annotation is not closed: expected {pending[-1]!r} before the end "
                                          "of the file")
            if token.kind == "symbol" and token.text in closing:
                pending.append(closing[token.text])
            elif token.kind == "symbol" and token.text in ")}]":
                if token.text != pending[-1]:
                    self.fail(f"{pending[-1]!r} in the annotation", token)
                pending.pop()
        return True

    def number(self) -> float:
        token = self.next()
        value = float(token.text)
        if math.isinf(value):
            raise self.error(token, f"number {token.text} is out of the double range")
        return value

    # file ::= [within [NAME {. NAME}] ;] model NAME comment composition end NAME ;
    def model(self) -> tuple[str, str | None, list[_Raw], list[tuple[_Token, Expr, Expr]]]:
        if self.accept("within"):
            if not self.at(";"):
                self.dotted_name("a package name after 'within'")
            self.expect(";", "';' after the within clause")
        self.refuse_outside(self.peek())
        self.expect("model", "'model' at the start of the file")
        name = self.identifier("the model name")
        if self.at("="):
            raise self.error(self.peek(), f"short class definitions (model {name.text} = ...) are not in the "
                                          "subset: write the model out")
        description = self.string_comment()
        declarations: list[_Raw] = []
        equations: list[tuple[_Token, Expr, Expr]] = []
        in_equations = False
        while not self.at("end"):
            token = self.peek()
            if token.kind == "eof":
                self.fail("an equation or 'end'" if in_equations else "a declaration, 'equation' or 'end'")
            if self.annotation():
                self.expect(";", "';' after the annotation")
            elif self.accept("equation"):
                in_equations = True
            elif self.accept("public") or self.accept("protected"):
                in_equations = False
            elif self.at("initial") and self.at("equation", "algorithm", ahead=1):
                self.refuse_outside(token)
            elif in_equations:
                equations.append(self.equation())
            else:
                declarations.extend(self.element())
        self.next()
        end_name = self.identifier(f"'{name.text}' after 'end'")
        if end_name.text != name.text:
            self.fail(f"'{name.text}' after 'end' (the model's name)", end_name)
        self.expect(";")
        if self.peek().kind != "eof":
            self.refuse_outside(self.peek())
            self.fail("end of file after the model")
        return name.text, description, declarations, equations

    def element(self) -> list[_Raw]:
        """Return the declarations of one element (an import declares none)."""
        first = self.peek()
        if self.accept("import"):
            self.import_clause()
            return []
        self.refuse_outside(first)
        if first.kind == "name" and first.text == "model":
            raise self.error(first, "nested classes are not in the subset: one model per file")
        prefix = None
        if self.accept("parameter") or self.accept("constant"):
            prefix = self.tokens[self.pos - 1].text
        if self.at("input", "output"):
            if prefix is not None:
                raise self.error(self.peek(), f"a {prefix} cannot also be an {self.peek().text} in the subset")
            prefix = self.next().text
        self.refuse_outside(self.peek())
        self.type_name()
        raws = [self.component(prefix)]
        while self.accept(","):
            raws.append(self.component(prefix))
        self.expect(";", "';' after the declaration")
        return raws

    def import_clause(self) -> None:
        # import A = B.C;  import B.C;  (import B.C.* and import B.{x, y} are refused)
        first, path = self.dotted_name("a package name after 'import'")
        alias = path.rsplit(".", 1)[-1]
        if self.accept("="):
            alias = first.text
            if "." in path:
                self.fail("'=' only after a single name (import SI = Modelica.Units.SI;)", first)
            first, path = self.dotted_name("a package name after '='")
        if self.at(".*", "."):
            raise self.error(self.peek(), "unqualified imports (import P.*; import P.{...}) are not in the subset: "
                                          "use import SI = Modelica.Units.SI; and SI.X")
        self.comment()
        self.expect(";", "';' after the import")
        self.imports[alias] = path

    def type_name(self) -> None:
        """Read the type of a declaration: Real or an SI type name, which is Real."""
        if self.peek().kind == "name" and self.peek().text == "Real" and not self.at(".", ahead=1):
            self.next()
            return
        if self.peek().kind != "name" or self.peek().text in _MODELICA_KEYWORDS:
            self.fail("a declaration ('parameter', 'input', 'output', 'Real' or an SI type), 'equation' or 'end'")
        first, path = self.dotted_name("a type name")
        head, _, rest = path.partition(".")
        full = self.imports.get(head, head) + ("." + rest if rest else "")
        if full.rpartition(".")[0] in SI_PACKAGES:
            return
        if self.peek().kind != "name":
            self.fail("a declaration ('parameter', 'input', 'output', 'Real' or an SI type), 'equation' or 'end'",
                      first)
        raise self.error(first, f"type {path!r}: connect() / components of other classes are not in the subset "
                                f"(it has Real and the types of {' and '.join(SI_PACKAGES)}): {_FLATTEN}")

    def component(self, prefix: str | None) -> _Raw:
        name = self.identifier("a variable name")
        if name.text in _RESERVED:
            raise self.error(name, f"{name.text!r} is reserved (Modelica, C or FMI); rename the variable")
        if self.at("["):
            raise self.error(self.peek(), _ARRAYS)
        attributes: dict[str, tuple[_Token, object]] = {}
        if self.accept("("):
            while True:
                self.refuse_outside(self.peek())
                key = self.identifier("an attribute: " + ", ".join(ATTRIBUTES))
                if key.text not in ATTRIBUTES:
                    self.fail("an attribute: " + ", ".join(ATTRIBUTES), key)
                if key.text in attributes:
                    raise self.error(key, f"attribute {key.text} is given twice")
                self.expect("=", f"'=' after {key.text}")
                attributes[key.text] = (key, self.attribute_value(key))
                if not self.accept(","):
                    break
            self.expect(")", "',' or ')'")
        binding = None
        if self.accept("="):
            binding = self.expression()
        elif prefix == "parameter" and "start" not in attributes:
            self.fail("'=' and the parameter's value")
        description = self.comment()
        return _Raw(prefix, name, attributes, binding, description)

    def attribute_value(self, key: _Token) -> object:
        if key.text in ("unit", "displayUnit", "quantity"):
            if self.peek().kind != "string":
                self.fail(f"a string for {key.text}")
            return self.string_comment()
        if key.text == "fixed":
            if self.accept("true"):
                return True
            if self.accept("false"):
                return False
            self.fail("true or false for fixed")
        if key.text == "stateSelect":
            _, value = self.dotted_name("StateSelect.never, .avoid, .default, .prefer or .always")
            return value
        return self.expression()

    # equation ::= expression = expression comment ;   (one der() at most, or a variable alone on the left)
    def equation(self) -> tuple[_Token, Expr, Expr]:
        first = self.peek()
        if self.at("if"):
            raise self.error(first, f"if-equations are not in the subset yet: their branches need {_ENCLOSURES}")
        self.refuse_outside(first)
        if first.kind == "name" and self.at("(", ahead=1):
            self.refuse_outside(first, _OUTSIDE_FUNCTIONS)
        left = self.expression()
        if self.at(":="):
            raise self.error(self.peek(), "':=' is an assignment of algorithm sections, not in the subset: "
                                          "equations use '='")
        self.expect("=", "'=' in the equation")
        right = self.expression()
        self.comment()
        self.expect(";", "an operator or ';' after the expression")
        return first, left, right

    def relation_or_array(self, token: _Token) -> None:
        """Refuse a relation, a logical or an element-wise operator met after an arithmetic expression."""
        if token.kind == "symbol" and token.text in ("<", "<=", ">", ">=", "==", "<>"):
            raise self.error(token, _RELATION)
        if token.kind == "name" and token.text in ("and", "or"):
            raise self.error(token, _RELATION)
        if token.kind == "symbol" and (token.text.startswith(".") and len(token.text) == 2 or token.text == ":"):
            raise self.error(token, _ARRAYS)

    def expression(self) -> Expr:
        if self.at("if"):
            raise self.error(self.peek(), _OUTSIDE["if"])
        if self.accept("-"):
            result: Expr = Neg(self.term())
        else:
            self.accept("+")
            result = self.term()
        while self.peek().kind == "symbol" and self.peek().text in ("+", "-"):
            op = self.next().text
            result = Binary(op, result, self.term())
        self.relation_or_array(self.peek())
        return result

    def term(self) -> Expr:
        result = self.factor()
        while self.peek().kind == "symbol" and self.peek().text in ("*", "/"):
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
        if token.kind == "string":
            raise self.error(token, "strings are not values in the subset (a doc string goes after the equation, "
                                    "before ';')")
        if token.kind == "quoted":
            self.identifier("a name")
        if token.kind == "symbol" and token.text in ("{", "["):
            raise self.error(token, _ARRAYS)
        if token.kind == "name" and token.text in ("true", "false", "not"):
            raise self.error(token, _RELATION)
        if token.kind == "name" and token.text == "der":
            self.next()
            self.expect("(", "'(' after der")
            if self.peek().kind not in ("name", "quoted") or not self.at(")", ahead=1):
                raise self.error(self.peek(), "der() of an expression is not in the subset: der() takes one "
                                              "variable, der(x)")
            target = self.identifier("a variable name in der(...)")
            self.next()
            if target.text == TIME:
                raise self.error(target, "'time' is the independent variable (der(time) = 1); it cannot have an "
                                         "equation")
            return _Der(target.text)
        if token.kind == "name" and token.text not in _MODELICA_KEYWORDS:
            self.next()
            if self.at("."):
                self.pos -= 1
                _, dotted = self.dotted_name("a name")
                raise self.error(token, f"dotted names ({dotted}) are not in the subset: "
                                        f"declare a constant or parameter for a library constant "
                                        f"(constant Real pi = 3.141592653589793;), or {_FLATTEN}")
            if self.at("["):
                raise self.error(self.peek(), _ARRAYS)
            if self.accept("("):
                self.refuse_outside(token, _OUTSIDE_FUNCTIONS)
                if token.text not in FUNCTIONS:
                    raise self.error(token, f"unknown function {token.text!r}; the subset has {', '.join(FUNCTIONS)}")
                arg = self.expression()
                if self.at(","):
                    raise self.error(self.peek(), f"{token.text}() takes one argument")
                self.expect(")", f"')' closing {token.text}(")
                return Call(token.text, arg)
            if token.text in FUNCTIONS:
                raise self.error(token, f"{token.text!r} is a function; call it as {token.text}(...)")
            return Name(token.text)
        self.refuse_outside(token)
        self.fail("a number, a name, a function call or '('")


# Checks -----------------------------------------------------------------------------------------


class _Checker:
    """Turns the parsed declarations and equations into a ``Model``; errors name file:line:col."""

    def __init__(self, source: str, raws: list[_Raw]) -> None:
        self.source = source
        self.states: set[str] = set()
        self.raws: dict[str, _Raw] = {}
        for raw in raws:
            if raw.token.text in self.raws:
                raise self.error(raw.token, f"{raw.token.text!r} is declared twice")
            self.raws[raw.token.text] = raw
        self.constants = self._constants()

    def error(self, token: _Token, message: str) -> InputError:
        return InputError(f"{self.source}:{token.line}:{token.col}: {message}")

    def _kind_of(self, name: str) -> str:
        """Return what ``name`` is, with its article: 'the independent variable', 'a parameter', 'an input'..."""
        if name == TIME:
            return "the independent variable"
        prefix = self.raws[name].prefix
        kind = prefix or ("state" if name in self.states else "local variable")
        return f"{'an' if kind[0] in 'aeiou' else 'a'} {kind}"

    def _check_known(self, token: _Token, expr: Expr, what: str) -> None:
        for used in sorted(names(expr) - {TIME}):
            if used not in self.raws:
                raise self.error(token, f"unknown variable {used!r} in {what}; declare it")

    def _constants(self) -> dict[str, Expr]:
        """Return each constant's value as a Number, from bindings that read constants only."""
        bindings: dict[str, Equation] = {}
        where: dict[str, _Token] = {}
        for name, raw in self.raws.items():
            if raw.prefix != "constant":
                continue
            if raw.binding is None:
                raise self.error(raw.token, f"constant {name!r} needs a value: constant Real {name} = 9.81;")
            self._check_known(raw.token, raw.binding, f"the value of {name!r}")
            for used in sorted(names(raw.binding)):
                if used == TIME or self.raws[used].prefix != "constant":
                    raise self.error(raw.token, f"constant {name!r} reads {used!r}, {self._kind_of(used)}: a "
                                                f"constant's value reads constants only; declare {name!r} a "
                                                "parameter")
            bindings[name] = Equation(name, raw.binding, False, raw.token.line)
            where[name] = raw.token
        values: dict[str, Expr] = {}
        for equation in _sort(bindings, where, self.source, "constants"):
            values[equation.target] = self.number(where[equation.target], equation.rhs, values,
                                                  f"constant {equation.target!r}")
        return values

    def number(self, token: _Token, expr: Expr, constants: dict[str, Expr], what: str) -> Number:
        """Return the value of a constant expression as a Number; InputError when it reads a variable or fails."""
        expr = _substitute(expr, constants)
        if _ders(expr):
            raise self.error(token, f"{what} reads der(): it must be a number or an expression of constants")
        self._check_known(token, expr, what)
        read = sorted(names(expr))
        if read:
            raise self.error(token, f"{what} reads {read[0]!r}, {self._kind_of(read[0])}: it must be a number or an expression of "
                                    "constants (a value bound to parameters is not in the subset yet)")
        try:
            value = evaluate(expr, {})
        except (ArithmeticError, ValueError) as exc:
            raise self.error(token, f"{what} cannot be computed ({exc})") from None
        if not isinstance(value, float) or not math.isfinite(value):
            raise self.error(token, f"{what} is {value!r}, not a finite real")
        return expr if isinstance(expr, Number) else Number(value, repr(value))

    def declarations(self) -> tuple[list[Declaration], dict[str, Equation]]:
        """Return the declarations (constants left out) and the bindings of the calculated parameters."""
        result = []
        bound: dict[str, Equation] = {}
        for name, raw in self.raws.items():
            if raw.prefix == "constant":
                continue
            values = {key: self.number(key_token, value, self.constants, f"{key} of {name!r}")
                      if isinstance(value, (Number, Name, Neg, Binary, Call, _Der)) else value
                      for key, (key_token, value) in raw.attributes.items()}
            start = values["start"].value if "start" in values else None
            kind = raw.prefix or "local"
            if raw.prefix == "parameter":
                if values.get("fixed") is False:
                    raise self.error(raw.attributes["fixed"][0], f"parameter {name!r} has fixed = false (computed by "
                                     "initial equations), which is not in the subset: bind it, "
                                     f"parameter Real {name} = ...;")
                if raw.binding is not None:
                    kind, start = self._parameter(name, raw, bound)
            elif raw.binding is not None and raw.prefix == "input":
                raise self.error(raw.token, f"input {name!r} cannot have a binding; give its start value, "
                                            f"input Real {name}(start = ...)")
            if name in self.states and raw.prefix is None:
                kind, start = "state", 0.0 if start is None else start
            minimum = values["min"].value if "min" in values else None
            maximum = values["max"].value if "max" in values else None
            self._check_range(raw, start if kind != "local" and kind != "output" else None, minimum, maximum)
            result.append(Declaration(kind, name, start, values.get("unit"), raw.description, raw.token.line,
                                      raw.token.col, minimum, maximum))
        return result, bound

    def _parameter(self, name: str, raw: _Raw, bound: dict[str, Equation]) -> tuple[str, float | None]:
        """Return the kind and start of a parameter with a binding; a calculated one goes into ``bound``."""
        self._check_known(raw.token, raw.binding, f"the value of {name!r}")
        binding = _substitute(raw.binding, self.constants)
        read = sorted(names(binding))
        if not read:
            return "parameter", self.number(raw.token, binding, {}, f"the value of parameter {name!r}").value
        for used in read:
            if used == TIME or self.raws[used].prefix != "parameter":
                raise self.error(raw.token, f"parameter {name!r} is bound to {used!r}, {self._kind_of(used)}: a "
                                            "parameter's value reads parameters and constants only")
        bound[name] = Equation(name, binding, False, raw.token.line)
        return "calculatedParameter", None

    def _check_range(self, raw: _Raw, start: float | None, minimum: float | None, maximum: float | None) -> None:
        name = raw.token.text
        if minimum is not None and maximum is not None and minimum > maximum:
            raise self.error(raw.attributes["min"][0], f"{name!r} has min = {minimum!r} > max = {maximum!r}")
        if start is not None and not ((minimum is None or minimum <= start) and (maximum is None or start <= maximum)):
            low = "-inf" if minimum is None else repr(minimum)
            high = "inf" if maximum is None else repr(maximum)
            raise self.error(raw.token, f"the start value {start!r} of {name!r} is outside its [min, max] = "
                                        f"[{low}, {high}]")


def _solve(token: _Token, left: Expr, right: Expr, source: str) -> Equation:
    """Return the equation ``left = right`` solved for its one der(x), or as ``y = rhs`` without der()."""
    place = f"{source}:{token.line}:{token.col}"
    ders = sorted(_ders(left) + _ders(right))
    if not ders:
        if not isinstance(left, Name):
            raise InputError(f"{place}: the left side of an equation without der() must be a variable alone "
                             "(y = ...;): the subset does not solve implicit equations")
        if left.name == TIME:
            raise InputError(f"{place}: 'time' is the independent variable (der(time) = 1); it cannot have an "
                             "equation")
        return Equation(left.name, right, False, token.line)
    if len(ders) > 1:
        listed = " and ".join(f"der({x})" for x in ders)
        raise InputError(f"{place}: {listed} in one equation: the subset solves an equation for its one der(); "
                         "write one der() per equation")
    state = ders[0]
    if isinstance(left, _Der):
        return Equation(state, right, True, token.line)
    try:
        coefficient_l, rest_l = _linear(left)
        coefficient_r, rest_r = _linear(right)
    except _NotLinear as exc:
        raise InputError(f"{place}: the equation is not linear in der({state}) ({exc}): the subset solves "
                         f"equations of the form a*der({state}) + b = c with a, b, c free of der()") from None
    # a*der(x) + b = c, or c = a*der(x) + b: der(x) = (c - b)/a
    coefficient = coefficient_l if coefficient_l is not None else coefficient_r
    rest, other = (rest_l, right) if coefficient_l is not None else (rest_r, left)
    numerator = other if rest is None else Binary("-", other, rest)
    if coefficient == _ONE:
        return Equation(state, numerator, True, token.line)
    if coefficient == Neg(_ONE):
        return Equation(state, Neg(numerator), True, token.line)
    return Equation(state, Binary("/", numerator, coefficient), True, token.line)


_ONE = Number(1.0, "1")


class _NotLinear(Exception):
    """der() met where the equation is not linear in it; the message says where."""


def _ders(expr: Expr) -> list[str]:
    if isinstance(expr, _Der):
        return [expr.state]
    if isinstance(expr, (Number, Name)):
        return []
    if isinstance(expr, Binary):
        return _ders(expr.left) + _ders(expr.right)
    return _ders(expr.arg)


def _linear(expr: Expr) -> tuple[Expr | None, Expr | None]:
    """Return (a, b) with ``expr = a*der(x) + b``, None for a zero part; _NotLinear where der() is not linear."""
    if isinstance(expr, _Der):
        return _ONE, None
    if not _ders(expr):
        return None, expr
    if isinstance(expr, Neg):
        a, b = _linear(expr.arg)
        return Neg(a), None if b is None else Neg(b)
    if isinstance(expr, Call):
        raise _NotLinear(f"der() inside {expr.func}()")
    if expr.op in "+-":
        a_l, b_l = _linear(expr.left)
        a_r, b_r = _linear(expr.right)
        if a_r is not None:
            a_r = a_r if expr.op == "+" else Neg(a_r)
        if b_l is None and b_r is not None:
            b = b_r if expr.op == "+" else Neg(b_r)
        else:
            b = b_l if b_r is None else Binary(expr.op, b_l, b_r)
        return a_l if a_l is not None else a_r, b
    if expr.op == "*":
        der_left = bool(_ders(expr.left))
        inner, factor = (expr.left, expr.right) if der_left else (expr.right, expr.left)
        a, b = _linear(inner)
        scaled_a = factor if a == _ONE else (Binary("*", a, factor) if der_left else Binary("*", factor, a))
        scaled_b = None if b is None else (Binary("*", b, factor) if der_left else Binary("*", factor, b))
        return scaled_a, scaled_b
    if expr.op == "/" and not _ders(expr.right):
        a, b = _linear(expr.left)
        return Binary("/", a, expr.right), None if b is None else Binary("/", b, expr.right)
    raise _NotLinear("der() in a divisor" if expr.op == "/" else "der() under ^")


def parse(text: str, source: str = "<model>") -> Model:
    """Return the checked model of a Modelica-subset text; ``source`` names it in errors."""
    parser = _Parser(text, source)
    name, description, raws, written = parser.model()
    checker = _Checker(source, raws)
    constants = checker.constants
    equations = []
    for token, left, right in written:
        if isinstance(left, Name) and left.name in constants:
            raise checker.error(token, f"constant {left.name!r} cannot have an equation")
        equation = _solve(token, _substitute(left, constants), _substitute(right, constants), source)
        equations.append((token, equation))
    for raw in raws:
        if raw.binding is not None and raw.prefix in (None, "output"):
            binding = _substitute(raw.binding, constants)
            if _ders(binding):
                raise checker.error(raw.token, f"the binding of {raw.token.text!r} reads der(): write it as an "
                                               "equation")
            equations.append((raw.token, Equation(raw.token.text, binding, False, raw.token.line)))
    checker.states = {eq.target for _, eq in equations if eq.is_derivative}
    declared, bound = checker.declarations()
    by_name = {d.name: d for d in declared}

    where = {eq.target: token for token, eq in equations}
    derivatives: dict[str, Expr] = {}
    algebraic: dict[str, Equation] = {}
    first_der: dict[str, int] = {}
    for token, equation in equations:
        place = f"{source}:{token.line}:{token.col}"
        target = by_name.get(equation.target)
        if target is None:
            raise InputError(f"{place}: unknown variable {equation.target!r}; declare it as 'Real {equation.target};'")
        for used in sorted(names(equation.rhs) - {TIME}):
            if used not in by_name:
                raise InputError(f"{place}: unknown variable {used!r} in the equation of {equation.target!r}; "
                                 f"declare it")
        if target.kind in ("parameter", "calculatedParameter", "input"):
            kind = "parameter" if target.kind == "calculatedParameter" else target.kind
            raise InputError(f"{place}: {kind} {target.name!r} cannot have an equation")
        if equation.is_derivative and equation.target in first_der:
            raise InputError(f"{place}: der({equation.target}) appears in a second equation (the first is on line "
                             f"{first_der[equation.target]}): the subset solves each equation with a der() for it")
        table = derivatives if equation.is_derivative else algebraic
        if equation.target in derivatives or equation.target in algebraic:
            raise InputError(f"{place}: {equation.target!r} has a second equation; each variable has one")
        if equation.is_derivative and target.kind == "output":
            raise InputError(f"{place}: output {target.name!r} cannot be a state; declare a state and "
                             f"an output equation for it")
        if equation.is_derivative:
            first_der[equation.target] = token.line
        table[equation.target] = equation.rhs if equation.is_derivative else equation

    for d in declared:
        if d.kind in ("output", "local") and d.name not in algebraic:
            raise InputError(f"{source}:{d.line}:{d.col}: {d.name!r} has no equation; add 'der({d.name}) = ...;' "
                             f"or '{d.name} = ...;'")
    order = _sort(algebraic, where, source, "algebraic")
    parameters = _sort(bound, {n: checker.raws[n].token for n in bound}, source, "parameters")
    state_order = [d.name for d in declared if d.kind == "state"]
    return Model(name, description, tuple(declared), tuple(order), {x: derivatives[x] for x in state_order},
                 tuple(parameters))


_CYCLES = {
    "algebraic": "algebraic loop {}; the subset needs explicit equations",
    "parameters": "parameter bindings form a cycle {}: bind one of them to a number",
    "constants": "constant values form a cycle {}: give one of them a number",
}


def _sort(equations: dict[str, Equation], where: dict[str, _Token], source: str, what: str) -> list[Equation]:
    """Return the equations in dependency order; InputError naming a cycle."""
    order: list[Equation] = []
    done: set[str] = set()
    active: list[str] = []

    def visit(target: str) -> None:
        if target in done:
            return
        if target in active:
            cycle = active[active.index(target):] + [target]
            token = where[target]
            raise InputError(f"{source}:{token.line}:{token.col}: {_CYCLES[what].format(' -> '.join(cycle))}")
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
