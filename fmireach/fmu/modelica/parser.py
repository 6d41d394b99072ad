"""Recursive-descent parser of the Modelica subset: a model's declarations as written and its equations.

It reads the grammar (declarations, imports, attributes, annotations,
expressions, when-equations) and refuses what is outside the subset in one message
(``refusals``); what the declarations mean is for ``check``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fmireach.errors import InputError
from fmireach.fmu.modelica import tables
from fmireach.fmu.modelica.expr import (BUILTINS, CONDITIONS, FUNCTIONS, TIME, Binary, Builtin, Call, Der, Expr, If,
                                        Logical, Name, Neg, Not, Number, Pre, Relation, Table, without_events)
from fmireach.fmu.modelica.lexer import KEYWORDS, Token, error_at, expected_at, string_value, tokenize
from fmireach.fmu.modelica.model import RELATIONS
from fmireach.fmu.modelica.refusals import (ARRAYS, BOOLEAN_LITERAL, BOOLEAN_VALUE, DISCRETE_PREFIX, EQUALITY, FLATTEN,
                                            IF_EQUATION, IF_IN_ARITHMETIC, NOT_CONDITION, OUTSIDE, OUTSIDE_FUNCTIONS,
                                            RELATION, WHEN_EQUALITY, WHEN_IN_IF, WHEN_NESTED, WHEN_ONE_RELATION,
                                            WHEN_VECTOR)

#: Packages whose type names stand for Real (``Modelica.Units.SI.Length``, ``Modelica.SIunits.Angle``).
SI_PACKAGES = ("Modelica.Units.SI", "Modelica.SIunits")

#: Attributes of Real the subset reads; ``min``/``max`` go into the model description, the rest is ignored.
ATTRIBUTES = ("start", "fixed", "min", "max", "nominal", "unit", "displayUnit", "quantity", "stateSelect")

# Names that would clash in generated C, in FMI ("time") or in Modelica.
_RESERVED = KEYWORDS | set(FUNCTIONS) | set(BUILTINS) | set(tables.DEFINITIONS) | {"noEvent", "smooth"} | {
    "time", "Real", "Integer", "Boolean", "String", "auto", "case", "char", "const", "continue", "default", "do",
    "double", "enum", "extern", "float", "goto", "inline", "int", "long", "register", "restrict", "short",
    "signed", "sizeof", "static", "struct", "switch", "typedef", "union", "unsigned", "void", "volatile",
    "comp", "pow", "M",
}


@dataclass
class RawDeclaration:
    """A declaration as written: prefix (parameter, constant, input, output, discrete or None), attributes, binding."""

    prefix: str | None
    token: Token
    attributes: dict[str, tuple[Token, object]]
    binding: Expr | None
    description: str | None


@dataclass
class RawWhen:
    """A when-equation as written: its relation, then ``reinit(x, e)`` and ``d = e`` in source order."""

    token: Token
    op: str
    left: Expr
    right: Expr
    reinits: list[tuple[Token, str, Expr]]
    assignments: list[tuple[Token, str, Expr]]


class Parser:
    """Recursive-descent parser over a token list; errors name file:line:col."""

    def __init__(self, text: str, source: str) -> None:
        self.source = source
        self.tokens = tokenize(text, source)
        self.pos = 0
        self.imports: dict[str, str] = {}
        # inside a when-equation's body, where pre() may be read
        self.in_when = False
        # the table functions the model declares, and the calls of them (checked at the end of the model)
        self.functions: set[str] = set()
        self.table_calls: list[Token] = []

    def fail(self, expected: str, token: Token | None = None) -> None:
        token = token or self.peek()
        found = "end of file" if token.kind == "eof" else repr(token.text)
        raise expected_at(self.source, token.line, token.col, expected, found)

    def error(self, token: Token, message: str) -> InputError:
        return error_at(self.source, token, message)

    def peek(self, ahead: int = 0) -> Token:
        return self.tokens[min(self.pos + ahead, len(self.tokens) - 1)]

    def next(self) -> Token:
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

    def expect(self, text: str, what: str | None = None) -> Token:
        if self.at(text):
            return self.next()
        self.fail(what or f"'{text}'")

    def refuse_outside(self, token: Token, table: dict[str, str] = OUTSIDE) -> None:
        """Raise the one message of a construct outside the subset when ``token`` opens one."""
        if token.kind == "name" and token.text in table:
            raise self.error(token, table[token.text])

    def identifier(self, what: str) -> Token:
        token = self.peek()
        if token.kind == "quoted":
            raise self.error(token, f"quoted names ({token.text}) are not in the subset: use a plain identifier")
        if token.kind != "name" or token.text in KEYWORDS:
            self.fail(what)
        return self.next()

    def dotted_name(self, what: str) -> tuple[Token, str]:
        first = self.identifier(what)
        parts = [first.text]
        while self.accept("."):
            parts.append(self.identifier("a name after '.'").text)
        return first, ".".join(parts)

    def string_comment(self) -> str | None:
        """Return the doc string (``"a" + "b"`` concatenated) when one follows, else None."""
        if self.peek().kind != "string":
            return None
        parts = [string_value(self.next())]
        while self.at("+") and self.peek(1).kind == "string":
            self.next()
            parts.append(string_value(self.next()))
        return "".join(parts)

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
    def model(self) -> tuple[str, str | None, list[RawDeclaration], list[tuple[Token, Expr, Expr]], list[RawWhen]]:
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
        declarations: list[RawDeclaration] = []
        equations: list[tuple[Token, Expr, Expr]] = []
        whens: list[RawWhen] = []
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
            elif self.at("function") and not in_equations:
                function, self.pos = tables.read_definition(self.tokens, self.pos, self.source)
                if function in self.functions:
                    raise self.error(token, f"function {function} is declared twice")
                self.functions.add(function)
            elif in_equations and self.at("when"):
                whens.append(self.when())
            elif in_equations:
                equations.append(self.equation())
            else:
                declarations.extend(self.element())
        for call in self.table_calls:
            if call.text not in self.functions:
                raise self.error(call, f"{call.text}() is called but not declared: copy its definition from "
                                       "docs/modelica.md into the model, among the declarations")
        self.next()
        end_name = self.identifier(f"'{name.text}' after 'end'")
        if end_name.text != name.text:
            self.fail(f"'{name.text}' after 'end' (the model's name)", end_name)
        self.expect(";")
        if self.peek().kind != "eof":
            self.refuse_outside(self.peek())
            self.fail("end of file after the model")
        return name.text, description, declarations, equations, whens

    def element(self) -> list[RawDeclaration]:
        """Return the declarations of one element (an import declares none)."""
        first = self.peek()
        if self.accept("import"):
            self.import_clause()
            return []
        self.refuse_outside(first)
        if first.kind == "name" and first.text == "model":
            raise self.error(first, "nested classes are not in the subset: one model per file")
        prefix = None
        if self.accept("discrete"):
            prefix = "discrete"
            if self.at("parameter", "constant", "input", "output"):
                raise self.error(self.peek(), DISCRETE_PREFIX.format(self.peek().text))
        elif self.accept("parameter") or self.accept("constant"):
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
        if self.peek().kind != "name" or self.peek().text in KEYWORDS:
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
                                f"(it has Real and the types of {' and '.join(SI_PACKAGES)}): {FLATTEN}")

    def component(self, prefix: str | None) -> RawDeclaration:
        name = self.identifier("a variable name")
        if name.text in _RESERVED:
            raise self.error(name, f"{name.text!r} is reserved (Modelica, C or FMI); rename the variable")
        if self.at("["):
            raise self.error(self.peek(), ARRAYS)
        attributes: dict[str, tuple[Token, object]] = {}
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
        return RawDeclaration(prefix, name, attributes, binding, description)

    def attribute_value(self, key: Token) -> object:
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
    def equation(self) -> tuple[Token, Expr, Expr]:
        first = self.peek()
        if self.at("if"):
            if self._if_holds_when():
                raise self.error(first, WHEN_IN_IF)
            raise self.error(first, IF_EQUATION)
        self.refuse_outside(first)
        if first.kind == "name" and self.at("(", ahead=1):
            self.refuse_outside(first, OUTSIDE_FUNCTIONS)
        left = self.expression()
        if self.at(":="):
            raise self.error(self.peek(), "':=' is an assignment of algorithm sections, not in the subset: "
                                          "equations use '='")
        self.expect("=", "'=' in the equation")
        right = self.expression()
        self.comment()
        self.expect(";", "an operator or ';' after the expression")
        return first, left, right

    def _if_holds_when(self) -> bool:
        """Return whether the if-equation starting here holds a when-equation before its ``end if``."""
        depth = 0
        for ahead in range(len(self.tokens) - self.pos):
            token = self.peek(ahead)
            if token.kind != "name":
                continue
            if token.text == "when" and not self.at("end", ahead=ahead - 1):
                return True
            if token.text == "if" and not self.at("end", ahead=ahead - 1):
                depth += 1
            elif token.text == "if":
                depth -= 1
                if depth == 0:
                    return False
        return False

    # when ::= when relation then { reinit(NAME, expression) ; | NAME = expression ; } end when ;
    def when(self) -> RawWhen:
        first = self.next()
        if self.at("{"):
            raise self.error(self.peek(), WHEN_VECTOR)
        left = self.arithmetic()
        op = self.peek()
        if op.kind == "symbol" and op.text in ("==", "<>"):
            raise self.error(op, WHEN_EQUALITY)
        if op.kind != "symbol" or op.text not in RELATIONS:
            self.relation_or_array(op)
            self.fail("a relation (<, <=, > or >=) in the when-condition")
        self.next()
        right = self.arithmetic()
        if self.at("and", "or"):
            raise self.error(self.peek(), WHEN_ONE_RELATION)
        self.relation_or_array(self.peek())
        self.expect("then", "'then' after the when-condition")
        reinits: list[tuple[Token, str, Expr]] = []
        assignments: list[tuple[Token, str, Expr]] = []
        self.in_when = True
        try:
            while not self.at("end"):
                token = self.peek()
                if token.kind == "eof":
                    self.fail("'end when'")
                if self.at("when"):
                    raise self.error(token, WHEN_NESTED)
                self.refuse_outside(token)
                if self.at("reinit") and self.at("(", ahead=1):
                    self.next()
                    self.next()
                    target = self.identifier("a state in reinit(...)")
                    self.expect(",", "',' after the state in reinit(")
                    value = self.expression()
                    self.expect(")", "')' closing reinit(")
                    reinits.append((token, target.text, value))
                else:
                    target = self.identifier("reinit(x, ...) or a discrete variable 'd = ...' in the when-equation")
                    self.expect("=", f"'=' after {target.text}")
                    assignments.append((token, target.text, self.expression()))
                self.comment()
                self.expect(";", "an operator or ';' after the expression")
        finally:
            self.in_when = False
        self.next()
        self.expect("when", "'when' after 'end' (end when;)")
        self.expect(";", "';' after 'end when'")
        return RawWhen(first, op.text, left, right, reinits, assignments)

    def relation_or_array(self, token: Token) -> None:
        """Refuse a relation, a logical or an element-wise operator met after an arithmetic expression."""
        if token.kind == "symbol" and token.text in ("<", "<=", ">", ">=", "==", "<>"):
            raise self.error(token, RELATION)
        if token.kind == "name" and token.text in ("and", "or"):
            raise self.error(token, RELATION)
        self.array_operator(token)

    def array_operator(self, token: Token) -> None:
        if token.kind == "symbol" and (token.text.startswith(".") and len(token.text) == 2 or token.text == ":"):
            raise self.error(token, ARRAYS)

    def real(self, token: Token, expr: Expr | None) -> Expr:
        """Return ``expr``, refusing a condition where a value is needed (``token`` is where it starts)."""
        if isinstance(expr, CONDITIONS):
            raise self.error(token, BOOLEAN_VALUE)
        return expr

    def boolean(self, token: Token, expr: object) -> object:
        """Return ``expr``, refusing a value where a condition is needed."""
        if not isinstance(expr, CONDITIONS):
            raise self.error(token, NOT_CONDITION)
        return expr

    def expression(self) -> Expr:
        """Return a Real expression: an if-expression or an arithmetic one (conditions only inside if)."""
        first = self.peek()
        result = self.real(first, self.any_expression())
        self.array_operator(self.peek())
        return result

    def any_expression(self) -> object:
        """Return an if-expression or a logical expression (a value or a condition)."""
        return self.if_expression() if self.at("if") else self.logical()

    # if ::= if condition then expression {elseif condition then expression} else expression
    def if_expression(self) -> Expr:
        self.next()
        condition = self.condition()
        self.expect("then", "'then' after the if-condition")
        then = self.expression()
        if self.at("elseif"):
            return If(condition, then, self.if_expression())
        self.expect("else", "'else' or 'elseif': an if-expression has an else branch")
        return If(condition, then, self.expression())

    def condition(self) -> object:
        first = self.peek()
        return self.boolean(first, self.any_expression())

    # logical ::= term {or term};  term ::= factor {and factor};  factor ::= [not] relation
    def logical(self) -> object:
        return self.joined("or", self.logical_term)

    def logical_term(self) -> object:
        return self.joined("and", self.logical_factor)

    def joined(self, op: str, operand) -> object:
        """Return ``operand {op operand}``, the conditions joined by ``and`` or ``or`` (one operand: as it is)."""
        first = self.peek()
        result = operand()
        while self.at(op):
            self.next()
            right = self.peek()
            result = Logical(op, self.boolean(first, result), self.boolean(right, operand()))
        return result

    def logical_factor(self) -> object:
        if self.accept("not"):
            first = self.peek()
            return Not(self.boolean(first, self.relation()))
        return self.relation()

    def relation(self) -> object:
        first = self.peek()
        left = self.arithmetic()
        op = self.peek()
        if op.kind == "symbol" and op.text in ("==", "<>"):
            raise self.error(op, EQUALITY)
        if op.kind != "symbol" or op.text not in RELATIONS:
            return left
        self.next()
        right_token = self.peek()
        right = self.real(right_token, self.arithmetic())
        return Relation(op.text, self.real(first, left), right, True, op.line)

    def arithmetic(self) -> Expr:
        """Return ``[+|-] term {(+|-) term}``; what follows it is for the caller to check."""
        first = self.peek()
        if self.accept("-"):
            result: Expr = Neg(self.real(self.peek(), self.term()))
        else:
            self.accept("+")
            result = self.term()
        while self.peek().kind == "symbol" and self.peek().text in ("+", "-"):
            op = self.next().text
            right = self.peek()
            result = Binary(op, self.real(first, result), self.real(right, self.term()))
        return result

    def term(self) -> Expr:
        first = self.peek()
        result = self.factor()
        while self.peek().kind == "symbol" and self.peek().text in ("*", "/"):
            op = self.next().text
            right = self.peek()
            result = Binary(op, self.real(first, result), self.real(right, self.factor()))
        return result

    def factor(self) -> Expr:
        first = self.peek()
        base = self.primary()
        if self.accept("^"):
            right = self.peek()
            return Binary("^", self.real(first, base), self.real(right, self.primary()))
        return base

    def primary(self) -> Expr:
        token = self.peek()
        if token.kind == "number":
            return Number(self.number(), token.text)
        if self.accept("("):
            inner = self.any_expression()
            self.array_operator(self.peek())
            self.expect(")", "an operator or ')'")
            return inner
        if token.kind == "string":
            raise self.error(token, "strings are not values in the subset (a doc string goes after the equation, "
                                    "before ';')")
        if token.kind == "quoted":
            self.identifier("a name")
        if token.kind == "symbol" and token.text in ("{", "["):
            raise self.error(token, ARRAYS)
        if token.kind == "name" and token.text in ("true", "false"):
            raise self.error(token, BOOLEAN_LITERAL)
        if self.at("if"):
            raise self.error(token, IF_IN_ARITHMETIC)
        if token.kind == "name" and token.text == "not":
            raise self.error(token, BOOLEAN_VALUE)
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
            return Der(target.text)
        if token.kind == "name" and token.text not in KEYWORDS:
            self.next()
            if self.at("."):
                self.pos -= 1
                _, dotted = self.dotted_name("a name")
                raise self.error(token, f"dotted names ({dotted}) are not in the subset: "
                                        f"declare a constant or parameter for a library constant "
                                        f"(constant Real pi = 3.141592653589793;), or {FLATTEN}")
            if self.at("["):
                raise self.error(self.peek(), ARRAYS)
            if self.accept("("):
                if token.text == "pre" and self.in_when:
                    target = self.identifier("a variable name in pre(...)")
                    self.expect(")", "')' closing pre(: pre() takes one variable, pre(v)")
                    return Pre(target.text)
                if token.text in ("noEvent", "smooth"):
                    return self.without_events(token)
                if token.text in BUILTINS:
                    return self.builtin(token)
                if token.text in tables.DEFINITIONS:
                    return self.table(token)
                self.refuse_outside(token, OUTSIDE_FUNCTIONS)
                if token.text not in FUNCTIONS:
                    raise self.error(token, f"unknown function {token.text!r}; the subset has "
                                            f"{', '.join(FUNCTIONS + tuple(BUILTINS))}, noEvent, smooth and the "
                                            "table functions of docs/modelica.md")
                arg = self.expression()
                if self.at(","):
                    raise self.error(self.peek(), f"{token.text}() takes one argument")
                self.expect(")", f"')' closing {token.text}(")
                return Call(token.text, arg)
            if token.text in FUNCTIONS or token.text in BUILTINS:
                raise self.error(token, f"{token.text!r} is a function; call it as {token.text}(...)")
            return Name(token.text)
        if self.at("(", ahead=1):
            self.refuse_outside(token, OUTSIDE_FUNCTIONS)
        self.refuse_outside(token)
        self.fail("a number, a name, a function call or '('")


    def arguments(self, token: Token, count: int, usage: str) -> list[Expr]:
        """Return the ``count`` Real arguments of a call whose ``(`` is read; errors show ``usage``."""
        args = [self.expression()]
        while self.accept(","):
            args.append(self.expression())
        if len(args) != count:
            raise self.error(token, f"{token.text}() takes {_COUNT[count]}: {usage}")
        self.expect(")", f"')' closing {token.text}(")
        return args

    def without_events(self, token: Token) -> object:
        """Return the argument of ``noEvent(e)`` or ``smooth(k, e)``, its relations generating no events."""
        if token.text == "smooth":
            order = self.peek()
            if order.kind != "number" or not order.text.isdigit():
                self.fail("a non-negative integer literal, the order of smoothness (smooth(0, e))")
            self.next()
            self.expect(",", "',' after the order in smooth(k, e)")
        inner = self.any_expression()
        self.expect(")", f"')' closing {token.text}(")
        return without_events(inner)

    def builtin(self, token: Token) -> Expr:
        usage = {"min": "min(a, b)", "max": "max(a, b)", "abs": "abs(x)", "sign": "sign(x)",
                 "semiLinear": "semiLinear(x, k_positive, k_negative)"}[token.text]
        if token.text in ("min", "max") and self.at("{"):
            raise self.error(self.peek(), f"{token.text}() of an array is not in the subset: {usage} of two values")
        return Builtin(token.text, tuple(self.arguments(token, BUILTINS[token.text], usage)))

    def table(self, token: Token) -> Expr:
        """Return a call of a table function, ``fmireach_table1d(u, {x1, x2, ...}, {y1, y2, ...})``."""
        self.table_calls.append(token)
        usage = f"{token.text}(u, {{x1, x2, ...}}, {{y1, y2, ...}})"
        arg = self.expression()
        self.expect(",", f"',' after the first argument of {usage}")
        opening = self.peek()
        xs = self.literal_array(token, usage)
        self.expect(",", f"',' after the breakpoints of {usage}")
        ys = self.literal_array(token, usage)
        self.expect(")", f"')' closing {token.text}(")
        if len(xs) != len(ys) or len(xs) < 2:
            raise self.error(opening, f"{token.text}() has {len(xs)} breakpoints and {len(ys)} values: it needs as "
                                      "many values as breakpoints, at least two")
        for i in range(len(xs) - 1):
            if not xs[i] < xs[i + 1]:
                raise self.error(opening, f"the breakpoints of {token.text}() are not strictly increasing: "
                                          f"{xs[i]!r} (x{i + 1}) then {xs[i + 1]!r} (x{i + 2})")
        return Table(token.text, arg, tuple(xs), tuple(ys), token.text == tables.HOLD)

    def literal_array(self, token: Token, usage: str) -> list[float]:
        """Return the numbers of ``{a, b, ...}``, each a literal with an optional sign."""
        self.expect("{", f"'{{' and the literal data of {usage}")
        values = []
        while True:
            sign = -1.0 if self.accept("-") else 1.0
            if sign > 0:
                self.accept("+")
            if self.peek().kind != "number":
                raise self.error(self.peek(), f"the data of {token.text}() are number literals in the subset "
                                              f"({usage}): a table over parameters or variables is not")
            values.append(sign * self.number())
            if not self.accept(","):
                break
        self.expect("}", "',' or '}' in the table data")
        return values


_COUNT = {1: "one argument", 2: "two arguments", 3: "three arguments"}
