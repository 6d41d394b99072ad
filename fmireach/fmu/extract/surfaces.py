"""The switching surfaces of a piecewise right-hand side: where its ``ite``, ``min``, ``max``, ``abs``, tables switch.

A surface is the zero set of one real function ``g`` of the model's
variables: ``l - r`` for ``ite(l < r, ...)``, ``a - b`` for ``min(a, b)`` and
``max(a, b)``, ``a`` for ``abs(a)``, ``x - xs[i]`` for each breakpoint of a
table at ``x`` where its formula changes (every inner breakpoint; the end ones
too where the table holds its end values). On each side of a surface one
piece of the node holds; on it, both pieces meet (a jump for ``ite``, a kink
for the others). ``pieces`` gives, for a node, the expressions of its pieces,
which the cross-check allows on the surface itself.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from fmireach.expr import Expr
from fmireach.expr import nodes as _expr


@dataclass(frozen=True)
class Surface:
    """One switching surface ``g = 0`` of the node ``node``; ``relation`` spells it, as the code tests it."""

    g: Expr
    node: Expr
    relation: str
    #: For a table: the index of the breakpoint, else None.
    breakpoint: int | None = None

    def scale(self) -> tuple[Expr, ...]:
        """Return the terms whose size sets the tolerance of being on the surface (the two sides compared)."""
        if self.node.kind == "ite":
            return self.node.args[:2]
        if self.node.kind == "table":
            return (self.node.args[0],)
        return self.node.args


def switching_surfaces(exprs) -> tuple[Surface, ...]:
    """Return the switching surfaces of the expressions, each once, in the order their nodes are reached (exact)."""
    found: list[Surface] = []
    seen: set = set()
    for node in _expr.postorder(list(exprs)):
        for surface in _surfaces(node):
            key = (surface.g, surface.relation)
            if key not in seen:
                seen.add(key)
                found.append(surface)
    return tuple(found)


def _surfaces(node: Expr) -> list[Surface]:
    kind, args = node.kind, node.args
    if kind == "ite":
        return [Surface(_expr.sub(args[0], args[1]), node, f"{args[0].to_string()} {node.value} {args[1].to_string()}")]
    if kind in ("min", "max"):
        return [Surface(_expr.sub(args[0], args[1]), node, f"{args[0].to_string()} <= {args[1].to_string()} ({kind})")]
    if kind == "abs":
        return [Surface(args[0], node, f"{args[0].to_string()} >= 0 (abs)")]
    if kind == "table":
        data = node.value
        inner = range(len(data.xs)) if data.extrapolation == "hold" else range(1, len(data.xs) - 1)
        return [Surface(_expr.sub(args[0], _expr.const(data.xs[i])), node,
                        f"{args[0].to_string()} = {_show(data.xs[i])} (table breakpoint {i})", i) for i in inner]
    return []


def _show(value: Fraction) -> str:
    return _expr.const(value).to_string()


def pieces(surface: Surface, args: tuple[Expr, ...] | None = None) -> tuple[Expr, ...]:
    """Return the expressions of the node's pieces that meet on ``surface``, over ``args`` (default the node's; exact).

    ``ite``: its two branches; ``min``/``max``: its two arguments; ``abs(a)``:
    ``a`` and ``-a``; a table: the formulas of the two segments beside the
    breakpoint (the held end value beyond an end).
    """
    node = surface.node
    args = node.args if args is None else args
    if node.kind == "ite":
        return args[2:]
    if node.kind in ("min", "max"):
        return args
    if node.kind == "abs":
        return args[0], _expr.neg(args[0])
    data, x, i = node.value, args[0], surface.breakpoint
    segments = [k for k in (i - 1, i) if 0 <= k <= len(data.xs) - 2]
    result = tuple(_segment(data, k, x) for k in segments)
    if data.extrapolation == "hold" and i in (0, len(data.xs) - 1):
        result += (_expr.const(data.ys[i]),)
    return result


def _segment(data, k: int, x: Expr) -> Expr:
    """Return segment ``k``'s formula ``y0 + (y1 - y0) * (x - x0) / (x1 - x0)`` at ``x`` (exact)."""
    x0, x1, y0, y1 = data.xs[k], data.xs[k + 1], data.ys[k], data.ys[k + 1]
    return _expr.add(y0, _expr.div(_expr.mul(y1 - y0, _expr.sub(x, x0)), x1 - x0))
