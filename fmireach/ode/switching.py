"""Right-hand sides with piecewise nodes: their branches decided over a set, and the smooth fields that result.

A piecewise node (``fmireach.expr.nodes.PIECEWISE``) makes the field
non-smooth only where its branch changes. ``Switching`` holds the field's
equations and one plan with the nodes in it, evaluated set-valued at order 0
(``fmireach.ode.jet._piecewise``: decided nodes take their branch, the others
an enclosure of every branch). ``decisions`` runs that plan over a set of
states (Taylor models, or a box with the interval basis) and returns the
branch every node takes over the whole set; ``resolve`` replaces each node by
its branch (ite: ``a`` or ``b``; min, max: the side taken; abs: ``a`` or
``-a``; a table: the affine piece ``ys[i] + slope * (x - xs[i])`` with its
exact slope, or the held value) and returns the smooth field's plan, cached by
the decisions (a trajectory meets few of them). Where a node the resolved
field still needs is undecided, there is no smooth field over the set.
"""

from __future__ import annotations

from fractions import Fraction

from fmireach.arith import tmarray as tm
from fmireach.errors import ExpressionError
from fmireach.expr import Expr, compile, postorder
from fmireach.expr.nodes import PIECEWISE, add, const, mul, neg, rebuild, sub, transform
from fmireach.expr.program import Op, Program
from fmireach.ode.jet import Plan, _Jet

#: Stands for an expression whose value depends on an undecided node.
_UNDECIDED = object()


def has_piecewise(exprs) -> bool:
    """Return whether any of the expressions holds a piecewise node."""
    return any(n.kind in PIECEWISE for n in postorder(exprs))


def _compile(exprs, names, equations):
    """Return ``(program, nodes, labels)``: the program of ``exprs`` with the piecewise ops' values, the piecewise
    node of each such program slot, and the label (equation and node text) of each."""
    program = compile(exprs, names)
    ops, nodes, labels = list(program.ops), {}, {}
    owner = {}
    for name, e in zip(equations, exprs):
        for n in postorder([e]):
            owner.setdefault(id(n), name)
    inner = [n for n in postorder(exprs) if n.kind != "var"]  # compile's order: one op per node
    if len(inner) != len(ops) or any(n.kind != op.kind and not (n.kind == "pow" and op.kind in ("powi", "powr"))
                                     for n, op in zip(inner, ops)):
        raise ExpressionError("the compiled right-hand side does not follow its expression's nodes")
    for i, (n, op) in enumerate(zip(inner, ops)):
        if n.kind in PIECEWISE:
            ops[i] = Op(op.kind, op.args, n.value)
            slot = len(names) + i
            nodes[slot] = n
            text = n.to_string()
            text = text if len(text) <= 80 else text[:77] + "..."
            labels[slot] = f"equation for {owner[id(n)]!r}, node {text}"
    return Program(program.inputs, tuple(ops), program.outputs), nodes, labels


class Switching:
    """The piecewise structure of a right-hand side ``equations`` (name -> Expr) over the variables ``names``."""

    def __init__(self, equations: dict, names: tuple[str, ...], where: str = "right-hand side"):
        self.equations = dict(equations)
        self.names = names
        self.where = where
        exprs = list(self.equations.values())
        program, nodes, labels = _compile(exprs, names, list(self.equations))
        #: the set-valued plan: every piecewise node in it, enclosed at order 0
        self.plan = Plan(program, where=where, labels=labels)
        # the plan slot of each node, in one order: a decision vector lists the nodes' branches in it
        self.slots = tuple(self.plan.slots[s] for s in nodes)
        self.nodes = tuple(nodes.values())
        self.labels = {self.plan.slots[s]: text for s, text in labels.items()}
        self._resolved: dict[tuple, tuple | None] = {}

    def decisions(self, b: tm.Basis, c, lo, hi) -> tuple:
        """Return the branch of every node over the set of states ``(c, lo, hi)`` (None where undecided)."""
        jet = _Jet(self.plan.ops, self.plan.n_inputs, b, 0)
        jet.labels = self.plan.labels
        jet.undefined = {}
        jet.c[: self.plan.n_inputs, 0] = c
        jet.lo[: self.plan.n_inputs, 0] = lo
        jet.hi[: self.plan.n_inputs, 0] = hi
        jet.order(0)
        return tuple(jet.decisions.get(s) for s in self.slots)

    def resolve(self, decisions: tuple):
        """Return ``(exprs, plan)`` of the smooth field the decisions give, None where an undecided node is needed."""
        if decisions not in self._resolved:
            self._resolved[decisions] = self._resolve(decisions)
        return self._resolved[decisions]

    def _resolve(self, decisions):
        branch = {id(n): d for n, d in zip(self.nodes, decisions)}

        def step(node: Expr, args: tuple):
            if node.kind in PIECEWISE:
                d = branch[id(node)]
                return _UNDECIDED if d is None else _branch(node, args, d)
            if any(a is _UNDECIDED for a in args):
                return _UNDECIDED
            return rebuild(node, args)

        exprs = transform(list(self.equations.values()), step)
        if any(e is _UNDECIDED for e in exprs):
            return None
        return tuple(exprs), Plan(compile(exprs, self.names), where=self.where)


def _branch(node: Expr, args: tuple, d: int):
    """Return the branch ``d`` of a piecewise node over resolved arguments (``_UNDECIDED`` where it needs one)."""
    kind = node.kind
    if kind == "ite":
        return args[2 + d]
    if kind in ("min", "max"):
        return args[d]
    x = args[0]
    if x is _UNDECIDED:
        return x
    if kind == "abs":
        return x if d == 0 else neg(x)
    return _table_piece_expr(node.value, x, d)


def _table_piece_expr(table, x: Expr, piece: int) -> Expr:
    """Return the affine piece ``piece`` of the table at ``x`` (``fmireach.ode.jet.table_piece``'s numbering): exact."""
    xs, ys = table.xs, table.ys
    if table.extrapolation == "hold":
        if piece == 0:
            return const(ys[0])
        if piece == len(xs):
            return const(ys[-1])
        piece -= 1
    slope = Fraction(ys[piece + 1] - ys[piece]) / (xs[piece + 1] - xs[piece])
    return add(const(ys[piece]), mul(const(slope), sub(x, const(xs[piece]))))
