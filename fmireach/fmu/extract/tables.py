"""1-D tables in extracted code: breakpoint searches over constant data become ``table`` nodes.

Generated and hand-written C reads a table with constant data by searching
its breakpoints (a loop the interpreter runs on both sides of each
comparison, or a chain of ternaries) and evaluating the segment's formula at
the index found: the interpreter merges that into ``ite`` nodes comparing one
argument ``u`` with constants, combined by arithmetic with constants and
``u`` (each element read at the searched index an ``ite`` of its own).
``recognise_tables`` replaces each such expression that is continuous (the pieces
agree at every breakpoint) by the ``table`` node of the same real function:
its breakpoints the constants where the piece changes, its values the pieces
there; held end values where both end pieces are constant, else the end
segments extended (with an end breakpoint one inner width further out).
An expression whose pieces jump is a switch, not a table, and stays as it is.
"""

from __future__ import annotations

from fractions import Fraction

from fmireach.expr import Expr
from fmireach.expr import nodes as _expr

#: Most pieces an expression may have to be recognised (larger ones stay ites).
MAX_PIECES = 256


def recognise_tables(exprs) -> list[Expr]:
    """Return the expressions with every continuous piecewise-affine function of one argument as a table (exact)."""
    exprs = list(exprs)
    argument: dict[int, Expr | None] = {}
    for n in _expr.postorder(exprs):
        if n.kind == "ite" and n.args[0].is_const != n.args[1].is_const:
            argument[id(n)] = n.args[1] if n.args[0].is_const else n.args[0]
        else:
            argument[id(n)] = next((argument[id(a)] for a in n.args if argument[id(a)] is not None), None)

    def rebuilt(node: Expr, args: tuple) -> Expr:
        u = argument[id(node)]
        if u is not None and node.kind in ("ite", "add", "sub", "mul", "div", "neg"):
            found = as_table(node, u)
            if found is not None:
                return found
        return node if node.kind in ("const", "var") else _expr.rebuild(node, args)

    return _expr.transform(exprs, rebuilt)


def as_table(node: Expr, u: Expr) -> Expr | None:
    """Return the ``table`` at ``u`` equal to ``node`` (ites of ``u`` and constants, arithmetic), else None (exact)."""
    if node.variables() != u.variables():
        return None
    pieces = _pieces(node, u, None, None, {})
    if pieces is None or len(pieces) > MAX_PIECES:
        return None
    merged = [pieces[0]]
    for lo, hi, form in pieces[1:]:
        if form == merged[-1][2]:
            merged[-1] = (merged[-1][0], hi, form)
        else:
            merged.append((lo, hi, form))
    if len(merged) < 2:
        return None
    cuts = [lo for lo, _, _ in merged[1:]]
    if any(_at(merged[k][2], c) != _at(merged[k + 1][2], c) for k, c in enumerate(cuts)):
        return None
    if merged[0][2][1] == 0 and merged[-1][2][1] == 0 and len(cuts) >= 2:
        xs = cuts
        hold = "hold"
    else:
        first = cuts[1] - cuts[0] if len(cuts) > 1 else Fraction(1)
        last = cuts[-1] - cuts[-2] if len(cuts) > 1 else Fraction(1)
        xs = [cuts[0] - first, *cuts, cuts[-1] + last]
        hold = "linear"
    forms = [_piece_at(merged, x) for x in xs]
    return _expr.table(u, _expr.make_table(xs, [_at(f, x) for f, x in zip(forms, xs)], hold))


def _at(form: tuple[Fraction, Fraction], x: Fraction) -> Fraction:
    return form[0] + form[1] * x


def _piece_at(pieces: list, x: Fraction) -> tuple[Fraction, Fraction]:
    """Return the affine form holding at ``x`` (the left one at a cut: both agree there)."""
    for lo, hi, form in pieces:
        if hi is None or x <= hi:
            return form
    return pieces[-1][2]


def _pieces(e: Expr, u: Expr, lo: Fraction | None, hi: Fraction | None, memo: dict) -> list | None:
    """Return [(lo, hi, (a, b))] covering (lo, hi) (None: unbounded) where ``e`` is a + b u, else None."""
    key = (id(e), lo, hi)
    if key not in memo:
        memo[key] = _split(e, u, lo, hi, memo)
    return memo[key]


def _split(e: Expr, u: Expr, lo: Fraction | None, hi: Fraction | None, memo: dict) -> list | None:
    if e is u:
        return [(lo, hi, (Fraction(0), Fraction(1)))]
    if e.is_const:
        return [(lo, hi, (e.value, Fraction(0)))]
    if e.kind == "ite" and (e.args[0] is u and e.args[1].is_const or e.args[1] is u and e.args[0].is_const):
        below_first = e.args[0] is u  # ite(u < c, A, B): A below c; ite(c < u, A, B): A above c
        c = e.args[1].value if below_first else e.args[0].value
        low, high = (e.args[2], e.args[3]) if below_first else (e.args[3], e.args[2])
        if lo is not None and c <= lo:
            return _pieces(high, u, lo, hi, memo)
        if hi is not None and c >= hi:
            return _pieces(low, u, lo, hi, memo)
        left, right = _pieces(low, u, lo, c, memo), _pieces(high, u, c, hi, memo)
        return None if left is None or right is None else left + right
    if e.kind not in ("add", "sub", "mul", "div", "neg"):
        return None
    parts = [_pieces(a, u, lo, hi, memo) for a in e.args]
    if any(p is None for p in parts):
        return None
    if len(parts) == 1:
        return [(a, b, _combine("neg", [form])) for a, b, form in parts[0]]
    result = []
    for a, b, (first, second) in _common(*parts):
        form = _combine(e.kind, [first, second])
        if form is None:
            return None
        result.append((a, b, form))
    return result if len(result) <= MAX_PIECES else None


def _common(left: list, right: list):
    """Yield (lo, hi, (form of left, form of right)) over the common refinement of two partitions."""
    i = j = 0
    lo = left[0][0]
    while i < len(left) and j < len(right):
        hi_l, hi_r = left[i][1], right[j][1]
        hi = hi_r if hi_l is None else hi_l if hi_r is None else min(hi_l, hi_r)
        yield lo, hi, (left[i][2], right[j][2])
        if hi == hi_l:
            i += 1
        if hi == hi_r:
            j += 1
        lo = hi


def _combine(kind: str, parts: list) -> tuple[Fraction, Fraction] | None:
    if kind == "neg":
        return -parts[0][0], -parts[0][1]
    (a, b), (c, d) = parts
    if kind == "add":
        return a + c, b + d
    if kind == "sub":
        return a - c, b - d
    if kind == "mul":
        if b == 0:
            return a * c, a * d
        return (a * c, b * c) if d == 0 else None
    if d != 0 or c == 0:
        return None
    return a / c, b / c
