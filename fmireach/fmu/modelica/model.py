"""The model that the Modelica-subset parser produces: declarations, equations, derivatives (plain data).

``Model.rhs`` evaluates it with floats, for tests and cross-checks; the C the
exporter writes from it is ``fmireach.fmu.export``'s.
"""

from __future__ import annotations

from dataclasses import dataclass

from fmireach.fmu.modelica.expr import TIME, Binary, Expr, Neg, Number, Relation, evaluate

#: The relations a when-condition or an if-condition may be, each with the side its indicator is written from
#: (``indicator``).
RELATIONS = ("<", "<=", ">", ">=")


def indicator(op: str, left: Expr, right: Expr) -> Expr:
    """Return z with ``left op right`` true exactly where z <= 0 (off the surface z = 0): left - right or right - left.

    ``<`` and ``<=`` give ``left - right``, ``>`` and ``>=`` ``right - left``
    (``left`` and ``-left`` against a literal 0), the difference of the sides
    that OpenModelica and Dymola give their zero-crossing functions.
    """
    if right == Number(0.0, "0"):
        return left if op in ("<", "<=") else Neg(left)
    if op in ("<", "<="):
        return Binary("-", left, right)
    return Binary("-", right, left)


@dataclass(frozen=True)
class Declaration:
    """One ``Real`` declaration; ``kind`` is parameter, calculatedParameter, input, output, state, discrete or local.

    A discrete variable (``discrete Real d``) keeps its value between events;
    when-equations assign it (``When.assignments``).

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
class When:
    """``when left op right then ... end when;``: what happens at the instant the relation becomes true.

    ``reinits`` maps states to their new values and ``assignments`` discrete
    variables to theirs, both expressions of the values before the event
    (``pre(v)`` is read as ``v``: nothing changes before every new value is
    computed). ``line`` is the line of ``when``.
    """

    op: str
    left: Expr
    right: Expr
    reinits: tuple[tuple[str, Expr], ...]
    assignments: tuple[tuple[str, Expr], ...]
    line: int

    @property
    def indicator(self) -> Expr:
        """Return z with the relation true exactly where z <= 0 (see ``indicator``).

        The when fires when z falls to 0, FMI's crossing from z > 0 to z <= 0.
        """
        return indicator(self.op, self.left, self.right)


@dataclass(frozen=True)
class Model:
    """A parsed and checked model: declarations in source order, equations ready to compute.

    ``algebraic`` holds the algebraic equations in an order in which each only
    reads parameters, inputs, states and variables computed before it;
    ``derivatives`` maps each state (declaration order) to its right-hand side;
    ``bound`` computes the calculated parameters from the others, in
    dependency order; ``whens`` are the when-equations in source order (their
    events); ``relations`` are the relations of if-conditions that generate
    events (not inside noEvent() or smooth(), not over parameters alone), each
    once, in the order the equations compute them: each has an event indicator
    in the FMU. Constants are already replaced by their values.
    """

    name: str
    description: str | None
    declarations: tuple[Declaration, ...]
    algebraic: tuple[Equation, ...]
    derivatives: dict[str, Expr]
    bound: tuple[Equation, ...] = ()
    whens: tuple[When, ...] = ()
    relations: tuple[Relation, ...] = ()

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
