"""From the parsed text to a checked ``Model``: kinds, values, equations and their order; ``parse`` and ``read``.

Constants are replaced by their values, parameters bound to other parameters
become calculated ones, every equation is solved (``solve``) and checked
against the declarations, algebraic equations and calculated parameters are
put in dependency order, cycles refused; when-equations are checked against
the declarations (``reinit`` of states, assignments of discrete variables,
each once, bodies reading the pre-event values); errors name file:line:col.
"""

from __future__ import annotations

import math
from pathlib import Path

from fmireach.errors import InputError
from fmireach.fmu.modelica.expr import (TIME, Expr, Name, Number, der_states, evaluate, names, pre_names, relations,
                                        substitute, without_pre)
from fmireach.fmu.modelica.lexer import Token, error_at
from fmireach.fmu.modelica.model import Declaration, Equation, Model, When
from fmireach.fmu.modelica.parser import Parser, RawDeclaration, RawWhen
from fmireach.fmu.modelica.solve import solve


class _Checker:
    """Turns the parsed declarations and equations into a ``Model``; errors name file:line:col."""

    def __init__(self, source: str, raws: list[RawDeclaration]) -> None:
        self.source = source
        self.states: set[str] = set()
        self.raws: dict[str, RawDeclaration] = {}
        for raw in raws:
            if raw.token.text in self.raws:
                raise self.error(raw.token, f"{raw.token.text!r} is declared twice")
            self.raws[raw.token.text] = raw
        self.constants = self._constants()

    def error(self, token: Token, message: str) -> InputError:
        return error_at(self.source, token, message)

    def _kind_of(self, name: str) -> str:
        """Return what ``name`` is, with its article: 'the independent variable', 'a parameter', 'an input'..."""
        if name == TIME:
            return "the independent variable"
        prefix = self.raws[name].prefix
        kind = prefix or ("state" if name in self.states else "local variable")
        return f"{'an' if kind[0] in 'aeiou' else 'a'} {kind}"

    def _check_known(self, token: Token, expr: Expr, what: str) -> None:
        for used in sorted(names(expr) - {TIME}):
            if used not in self.raws:
                raise self.error(token, f"unknown variable {used!r} in {what}; declare it")

    def _constants(self) -> dict[str, Expr]:
        """Return each constant's value as a Number, from bindings that read constants only."""
        bindings: dict[str, Equation] = {}
        where: dict[str, Token] = {}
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

    def number(self, token: Token, expr: Expr, constants: dict[str, Expr], what: str) -> Number:
        """Return the value of a constant expression as a Number; InputError when it reads a variable or fails."""
        expr = substitute(expr, constants)
        if der_states(expr):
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
                      if not isinstance(value, (str, bool)) else value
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
            elif raw.binding is not None and raw.prefix in ("input", "discrete"):
                raise self.error(raw.token, f"{raw.prefix} {name!r} cannot have a binding; give its start value, "
                                            f"{raw.prefix} Real {name}(start = ...)")
            if raw.prefix == "discrete" and start is None:
                start = 0.0
            if name in self.states and raw.prefix is None:
                kind, start = "state", 0.0 if start is None else start
            minimum = values["min"].value if "min" in values else None
            maximum = values["max"].value if "max" in values else None
            self._check_range(raw, start if kind != "local" and kind != "output" else None, minimum, maximum)
            result.append(Declaration(kind, name, start, values.get("unit"), raw.description, raw.token.line,
                                      raw.token.col, minimum, maximum))
        return result, bound

    def _parameter(self, name: str, raw: RawDeclaration, bound: dict[str, Equation]) -> tuple[str, float | None]:
        """Return the kind and start of a parameter with a binding; a calculated one goes into ``bound``."""
        self._check_known(raw.token, raw.binding, f"the value of {name!r}")
        binding = substitute(raw.binding, self.constants)
        read = sorted(names(binding))
        if not read:
            return "parameter", self.number(raw.token, binding, {}, f"the value of parameter {name!r}").value
        for used in read:
            if used == TIME or self.raws[used].prefix != "parameter":
                raise self.error(raw.token, f"parameter {name!r} is bound to {used!r}, {self._kind_of(used)}: a "
                                            "parameter's value reads parameters and constants only")
        bound[name] = Equation(name, binding, False, raw.token.line)
        return "calculatedParameter", None

    def _check_range(self, raw: RawDeclaration, start: float | None, minimum: float | None,
                     maximum: float | None) -> None:
        name = raw.token.text
        if minimum is not None and maximum is not None and minimum > maximum:
            raise self.error(raw.attributes["min"][0], f"{name!r} has min = {minimum!r} > max = {maximum!r}")
        if start is not None and not ((minimum is None or minimum <= start) and (maximum is None or start <= maximum)):
            low = "-inf" if minimum is None else repr(minimum)
            high = "inf" if maximum is None else repr(maximum)
            raise self.error(raw.token, f"the start value {start!r} of {name!r} is outside its [min, max] = "
                                        f"[{low}, {high}]")


def parse(text: str, source: str = "<model>") -> Model:
    """Return the checked model of a Modelica-subset text; ``source`` names it in errors."""
    parser = Parser(text, source)
    name, description, raws, written, raw_whens = parser.model()
    checker = _Checker(source, raws)
    constants = checker.constants
    equations = []
    for token, left, right in written:
        if isinstance(left, Name) and left.name in constants:
            raise checker.error(token, f"constant {left.name!r} cannot have an equation")
        equation = solve(token, substitute(left, constants), substitute(right, constants), source)
        equations.append((token, equation))
    for raw in raws:
        if raw.binding is not None and raw.prefix in (None, "output"):
            binding = substitute(raw.binding, constants)
            if der_states(binding):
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
        if target.kind == "discrete":
            raise InputError(f"{place}: discrete {target.name!r} changes at events only: assign it inside a "
                             f"when-equation (when h < 0 then {target.name} = ...; end when;)")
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
    whens = _whens(raw_whens, by_name, constants, source)
    ordered = {x: derivatives[x] for x in state_order}
    fixed = {d.name for d in declared if d.kind in ("parameter", "calculatedParameter")}
    switching = {}
    for rhs in [eq.rhs for eq in order] + list(ordered.values()):
        for relation in relations(rhs):
            if relation.event and not (names(relation.left) | names(relation.right)) <= fixed:
                switching.setdefault(relation, relation)
    return Model(name, description, tuple(declared), tuple(order), ordered, tuple(parameters), whens,
                 tuple(switching))


def _whens(raws: list[RawWhen], by_name: dict[str, Declaration], constants: dict[str, Expr],
           source: str) -> tuple[When, ...]:
    """Return the checked when-equations: relations over known variables, reinits of states, discrete assignments."""
    where: dict[str, int] = {}
    whens = []

    def place(token: Token) -> str:
        return f"{source}:{token.line}:{token.col}"

    def article(kind: str) -> str:
        return f"{'an' if kind[0] in 'aeiou' else 'a'} {kind}"

    def known(token: Token, expr: Expr, what: str) -> Expr:
        expr = substitute(expr, constants)
        if der_states(expr):
            raise InputError(f"{place(token)}: {what} reads der(): a when-equation reads the variables themselves")
        for used in sorted((names(expr) | pre_names(expr)) - {TIME}):
            if used not in by_name:
                raise InputError(f"{place(token)}: unknown variable {used!r} in {what}; declare it")
        return expr

    def body(token: Token, expr: Expr, what: str) -> Expr:
        expr = known(token, expr, what)
        for used in sorted(pre_names(expr)):
            if by_name[used].kind not in ("state", "discrete"):
                raise InputError(f"{place(token)}: pre({used}) in {what}: {used!r} is "
                                 f"{article(by_name[used].kind)}, and pre() reads states and discrete variables")
        for used in sorted(names(expr) - {TIME}):
            kind = by_name[used].kind
            if kind == "discrete":
                raise InputError(f"{place(token)}: {what} reads discrete {used!r}: write pre({used}), its value "
                                 "before the event")
            if kind in ("output", "local"):
                raise InputError(f"{place(token)}: {what} reads {kind} {used!r}: a when-equation reads states, "
                                 "discrete variables (pre(d)), parameters, inputs and time; write its expression")
        return without_pre(expr)

    def once(token: Token, target: str) -> None:
        if target in where:
            raise InputError(f"{place(token)}: {target!r} is reinitialised or assigned a second time (first on "
                             f"line {where[target]}): the subset changes each variable in one when-equation")
        where[target] = token.line

    for raw in raws:
        what = "the when-condition"
        left, right = known(raw.token, raw.left, what), known(raw.token, raw.right, what)
        read = (names(left) | names(right))
        if all(n != TIME and by_name[n].kind in ("parameter", "calculatedParameter") for n in read):
            raise InputError(f"{place(raw.token)}: {what} reads parameters only, so it never changes: a when-equation "
                             "fires when its relation of states, inputs or time becomes true")
        reinits, assignments = {}, {}
        for token, target, value in raw.reinits:
            declared = by_name.get(target)
            if declared is None:
                raise InputError(f"{place(token)}: unknown variable {target!r} in reinit(); declare it")
            if declared.kind != "state":
                raise InputError(f"{place(token)}: reinit({target}, ...): {target!r} is "
                                 f"{article(declared.kind)}; reinit() takes a state (a variable with der({target}) "
                                 "= ...)" + (f", a discrete variable is assigned: {target} = ...;"
                                             if declared.kind == "discrete" else ""))
            once(token, target)
            reinits[target] = body(token, value, f"reinit({target}, ...)")
        for token, target, value in raw.assignments:
            declared = by_name.get(target)
            if declared is None:
                raise InputError(f"{place(token)}: unknown variable {target!r} in the when-equation; declare it "
                                 f"(discrete Real {target}(start = 0);)")
            if declared.kind != "discrete":
                fix = f"reinit({target}, ...) changes a state" if declared.kind == "state" else \
                    f"declare it discrete Real {target}"
                raise InputError(f"{place(token)}: {target!r} is {article(declared.kind)}: a when-equation assigns "
                                 f"discrete variables only; {fix}")
            once(token, target)
            assignments[target] = body(token, value, f"the assignment of {target!r}")
        whens.append(When(raw.op, left, right, tuple(reinits.items()), tuple(assignments.items()), raw.token.line))
    for d in by_name.values():
        if d.kind == "discrete" and d.name not in where:
            raise InputError(f"{source}:{d.line}:{d.col}: discrete {d.name!r} is never assigned: assign it in a "
                             f"when-equation (when h < 0 then {d.name} = ...; end when;), or declare it a parameter")
    return tuple(whens)


_CYCLES = {
    "algebraic": "algebraic loop {}; the subset needs explicit equations",
    "parameters": "parameter bindings form a cycle {}: bind one of them to a number",
    "constants": "constant values form a cycle {}: give one of them a number",
}


def _sort(equations: dict[str, Equation], where: dict[str, Token], source: str, what: str) -> list[Equation]:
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
