"""Rigorous scalar relaxations of the piecewise functions: relu, 1-D tables and decided relations.

The Taylor-model kernels (object and batched) enclose a piecewise node over a
set by one of two means. Where the set decides the node's condition, the node
is its branch. Where not, the node is replaced by an affine function of its
argument plus an interval, ``f(d) ∈ a + lam*d + [mu_lo, mu_hi]`` for every
``d`` of the argument's range ``[lo, hi]``; composed in Taylor-model arithmetic
this keeps the linear dependence of ``d`` on the set's variables, which a plain
range would lose. ``min``, ``max`` and ``abs`` are compositions of ``relu``:
``min(a, b) = a - relu(a - b)``, ``max(a, b) = b + relu(a - b)``,
``abs(a) = 2 relu(a) - a``.

The functions here take and return float bounds of exact sets; the returned
slopes and offsets are floats chosen freely (any choice is sound), the returned
deviations are outward rounded, so every statement below holds for the exact
real functions. Table data are Fractions and are computed with exactly, then
rounded outward once (``_down``, ``_up``).

A NaN bound stands for an unknown end: it is read as the infinite one.
"""

from __future__ import annotations

import functools
import math
from fractions import Fraction
from typing import NamedTuple

from fmireach.arith import rounding as r
from fmireach.expr.nodes import Table

_INF = math.inf


def _bounds(lo, hi) -> tuple[float, float]:
    lo, hi = float(lo), float(hi)
    lo = -_INF if lo != lo else lo
    hi = _INF if hi != hi else hi
    if lo > hi:
        raise ValueError(f"bounds [{lo!r}, {hi!r}]: the lower bound exceeds the upper one (an empty set)")
    return lo, hi


def _down(q: Fraction) -> float:
    """Return the largest float ``<= q`` (exact rational in, float out)."""
    try:
        f = float(q)
    except OverflowError:
        return -_INF if q < 0 else r.MAX
    return float(r.down(f)) if Fraction(f) > q else f


def _up(q: Fraction) -> float:
    """Return the smallest float ``>= q`` (exact rational in, float out)."""
    try:
        f = float(q)
    except OverflowError:
        return _INF if q > 0 else -r.MAX
    return float(r.up(f)) if Fraction(f) < q else f


# -- relations -----------------------------------------------------------------

def decide(op: str, l_lo, l_hi, r_lo, r_hi) -> bool | None:
    """Return whether ``l op r`` holds for all (True), none (False) or some (None) ``l ∈ [l_lo, l_hi]``, ``r ∈ [r_lo, r_hi]``.

    ``op`` is one of ``< <= > >=``. Exact: float comparisons of the bounds. A
    NaN bound decides nothing (None).
    """
    bounds = (float(l_lo), float(l_hi), float(r_lo), float(r_hi))
    if any(b != b for b in bounds):
        return None
    l_lo, l_hi, r_lo, r_hi = bounds
    if op in (">", ">="):
        op, l_lo, l_hi, r_lo, r_hi = ("<" if op == ">" else "<="), r_lo, r_hi, l_lo, l_hi
    if op == "<":
        if l_hi < r_lo:
            return True
        if l_lo >= r_hi:
            return False
        return None
    if op == "<=":
        if l_hi <= r_lo:
            return True
        if l_lo > r_hi:
            return False
        return None
    raise ValueError(f"relation {op!r}: expected one of <, <=, >, >=")


# -- relu ----------------------------------------------------------------------

def relu_relaxation(lo, hi) -> tuple[float, float, float]:
    """Return ``(lam, mu_lo, mu_hi)`` with ``max(d, 0) - lam*d ∈ [mu_lo, mu_hi]`` for every ``d ∈ [lo, hi]``.

    ``lam ∈ [0, 1]``; ``lo >= 0`` gives ``(1, 0, 0)`` and ``hi <= 0`` gives
    ``(0, 0, 0)`` (exact: relu is then affine). Across 0, ``lam`` is the chord's
    slope ``hi / (hi - lo)`` and the deviation, convex in ``d`` with its
    minimum 0 at the kink, is largest at an end: ``[0, max(-lam*lo, (1-lam)*hi)]``
    rounded up (the triangle relaxation).
    """
    lo, hi = _bounds(lo, hi)
    if lo >= 0.0:
        return 1.0, 0.0, 0.0
    if hi <= 0.0:
        return 0.0, 0.0, 0.0
    if lo == -_INF and hi == _INF:
        return 0.0, 0.0, _INF
    if lo == -_INF:
        return 0.0, 0.0, hi
    if hi == _INF:
        return 1.0, 0.0, -lo
    chord = hi / (hi - lo)  # any float in [0, 1] is sound; the chord's slope makes the two ends equal
    lam = min(max(chord, 0.0), 1.0)
    at_lo = float(r.mul_up(lam, -lo))
    rest = 1.0 - lam if lam >= 0.5 else float(r.sub_up(1.0, lam))  # exact for lam in [1/2, 1] (Sterbenz)
    at_hi = float(r.mul_up(rest, hi)) if rest > 0.0 else 0.0
    return lam, 0.0, max(at_lo, at_hi)


# -- tables --------------------------------------------------------------------

class _Piece(NamedTuple):
    left: Fraction | None  # None: unbounded
    right: Fraction | None
    slope: Fraction
    intercept: Fraction  # the piece is intercept + slope * x


@functools.lru_cache(maxsize=256)
def _pieces(table: Table) -> tuple[_Piece, ...]:
    """Return the table's affine pieces over the real line, left to right (exact)."""
    xs, ys = table.xs, table.ys
    n = len(xs)
    inner = []
    for i in range(n - 1):
        s = (ys[i + 1] - ys[i]) / (xs[i + 1] - xs[i])
        inner.append(_Piece(xs[i], xs[i + 1], s, ys[i] - s * xs[i]))
    if table.extrapolation == "hold":
        first = _Piece(None, xs[0], Fraction(0), ys[0])
        last = _Piece(xs[-1], None, Fraction(0), ys[-1])
        return (first, *inner, last)
    # linear: the end segments continued
    inner[0] = inner[0]._replace(left=None)
    inner[-1] = inner[-1]._replace(right=None)
    return tuple(inner)


def _covering(pieces, lo: float, hi: float) -> tuple[int, int]:
    """Return the indices of the first and last piece that meet ``[lo, hi]`` (closed pieces, fewest of them)."""
    # lo in [left, right) of the first, hi in (left, right] of the last: a point on a breakpoint is one piece
    first = next(i for i, p in enumerate(pieces) if p.right is None or lo < p.right)
    last = next(i for i in range(len(pieces) - 1, -1, -1) if pieces[i].left is None or pieces[i].left < hi)
    return first, max(first, last)


def _value(piece: _Piece, x: Fraction) -> Fraction:
    return piece.intercept + piece.slope * x


def _extremes(pieces, first: int, last: int, lo: float, hi: float, slope: Fraction, offset: Fraction):
    """Return exact ``(min, max)`` of ``table(x) - (offset + slope*x)`` over ``[lo, hi]`` (infinite ones as None).

    The deviation is piecewise affine and continuous: its extremes are at the
    ends and at the breakpoints between the pieces; an unbounded end adds the
    limit of its piece's deviation (infinite unless its slope equals ``slope``).
    """
    values = []
    unbounded_lo = unbounded_hi = False
    for end, piece, direction in ((lo, pieces[first], -1), (hi, pieces[last], 1)):
        if math.isinf(end):
            rate = (piece.slope - slope) * direction  # how the deviation grows towards the end
            if rate > 0:
                unbounded_hi = True
            elif rate < 0:
                unbounded_lo = True
            else:
                values.append(piece.intercept - offset)
        else:
            x = Fraction(end)
            values.append(_value(piece, x) - offset - slope * x)
    for i in range(first, last):
        x = pieces[i].right
        values.append(_value(pieces[i], x) - offset - slope * x)
    low = None if unbounded_lo else min(values)
    high = None if unbounded_hi else max(values)
    return low, high


def table_relaxation(table: Table, lo, hi) -> tuple[float, float, float, float]:
    """Return ``(a, lam, mu_lo, mu_hi)`` with ``table.at(x) - (a + lam*x) ∈ [mu_lo, mu_hi]`` for every ``x ∈ [lo, hi]``.

    ``a + lam*x`` is exact real arithmetic on the returned floats. Within one
    affine piece of the table (a segment, an extrapolated end or a held end)
    ``a``, ``lam`` are that piece's intercept and slope rounded to floats, and
    ``mu_lo``, ``mu_hi`` carry only that rounding. Across pieces they are the
    chord through the ends (or, with one end unbounded, that end's piece), and
    the deviations at the ends and the breakpoints between, outward rounded.
    """
    lo, hi = _bounds(lo, hi)
    pieces = _pieces(table)
    first, last = _covering(pieces, lo, hi)
    if first == last or math.isinf(lo):
        slope, offset = pieces[first].slope, pieces[first].intercept
    elif math.isinf(hi):
        slope, offset = pieces[last].slope, pieces[last].intercept
    else:
        x0, x1 = Fraction(lo), Fraction(hi)
        y0, y1 = _value(pieces[first], x0), _value(pieces[last], x1)
        slope = (y1 - y0) / (x1 - x0)
        offset = y0 - slope * x0
    lam, a = _nearest(slope), _nearest(offset)
    low, high = _extremes(pieces, first, last, lo, hi, Fraction(lam), Fraction(a))
    return a, lam, (-_INF if low is None else _down(low)), (_INF if high is None else _up(high))


def _nearest(q: Fraction) -> float:
    try:
        return float(q)
    except OverflowError:
        return r.MAX if q > 0 else -r.MAX


def table_range(table: Table, lo, hi) -> tuple[float, float]:
    """Return ``(lo, hi)`` with ``table.at(x) ∈ [lo, hi]`` for every ``x`` of the input ``[lo, hi]``.

    The exact range (the table is continuous and affine between breakpoints:
    its extremes are at the ends and the breakpoints inside), outward rounded.
    """
    lo, hi = _bounds(lo, hi)
    pieces = _pieces(table)
    first, last = _covering(pieces, lo, hi)
    low, high = _extremes(pieces, first, last, lo, hi, Fraction(0), Fraction(0))
    return (-_INF if low is None else _down(low)), (_INF if high is None else _up(high))
