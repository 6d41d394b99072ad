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
rounded outward once (``floor_float``, ``ceil_float``).

A NaN bound stands for an unknown end: it is read as the infinite one.

``enclose_ite``, ``enclose_min``, ``enclose_max``, ``enclose_abs`` and
``enclose_table`` are the nodes over Intervals (exact ranges: the hull of the
branches where a relation is undecided) and over Taylor models (the
relaxations above, composed in Taylor-model arithmetic; an undecided ``ite`` is
the midpoint of its branches plus half their difference's bound). Each returns
an enclosure of the switched function's values, and of the convex hull of the
branches' values wherever the set does not decide the branch, which is the set
Filippov's convexification takes on a switching surface: differential
inclusions built from them cover sliding modes too.
"""

from __future__ import annotations

import functools
import math
from fractions import Fraction
from typing import NamedTuple, Protocol, Sequence

import numpy as np

from fmireach.arith import rounding as r
from fmireach.arith.interval import Interval
from fmireach.arith.taylor_model import TaylorModel

_INF = math.inf


class Table(Protocol):
    """A 1-D table as ``fmireach.expr.nodes.Table`` holds it (hashable: the relaxations cache its pieces).

    ``xs`` strictly increasing, ``ys`` as many, both Fractions; ``extrapolation``
    ``"linear"`` (the end segments continued) or ``"hold"`` (the end values kept).
    """

    xs: Sequence[Fraction]
    ys: Sequence[Fraction]
    extrapolation: str


def _bounds(lo, hi) -> tuple[float, float]:
    lo, hi = float(lo), float(hi)
    lo = -_INF if lo != lo else lo
    hi = _INF if hi != hi else hi
    if lo > hi:
        raise ValueError(f"bounds [{lo!r}, {hi!r}]: the lower bound exceeds the upper one (an empty set)")
    return lo, hi


def floor_float(q: Fraction) -> float:
    """Return the largest float ``<= q`` (exact rational in, float out; -inf below the float range)."""
    try:
        f = float(q)
    except OverflowError:
        return -_INF if q < 0 else r.MAX
    return float(r.down(f)) if Fraction(f) > q else f


def ceil_float(q: Fraction) -> float:
    """Return the smallest float ``>= q`` (exact rational in, float out; +inf above the float range)."""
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
    return a, lam, (-_INF if low is None else floor_float(low)), (_INF if high is None else ceil_float(high))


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
    return (-_INF if low is None else floor_float(low)), (_INF if high is None else ceil_float(high))


# -- enclosures over Intervals and Taylor models -------------------------------------

def _ends(v) -> tuple:
    """Return float bounds ``(lo, hi)`` of a Taylor model, an Interval (arrays for an array) or a number."""
    if isinstance(v, TaylorModel):
        b = v.bound()
        return float(b.lo), float(b.hi)
    if isinstance(v, Interval):
        return v.lo, v.hi
    iv = Interval(v)
    return iv.lo, iv.hi


def _scalar_ends(v) -> tuple[float, float]:
    lo, hi = _ends(v)
    if np.ndim(lo) != 0:
        raise ValueError(f"a piecewise node over Taylor models needs scalar operands, got one of shape {np.shape(lo)}")
    return float(lo), float(hi)


def _has_tm(*values) -> bool:
    return any(isinstance(v, TaylorModel) for v in values)


def _decide_values(op: str, left, right) -> bool | None:
    """Return whether ``left op right`` holds over the whole set, nowhere, or is undecided (None), scalars."""
    decided = decide(op, *_scalar_ends(left), *_scalar_ends(right))
    if decided is None and _has_tm(left, right):
        # the difference keeps what the sides share: x + 1 < x + 2 is decided even when x's range is wide
        decided = decide(op, 0.0, 0.0, *_scalar_ends(right - left))
    return decided


def _relu_tm(d: TaylorModel, lo: float, hi: float) -> TaylorModel:
    lam, mu_lo, mu_hi = relu_relaxation(lo, hi)
    return d * lam + Interval(mu_lo, mu_hi)


def enclose_ite(op: str, left, right, a, b):
    """Return Z containing ``a`` where ``left op right`` and ``b`` elsewhere, over the set (``op`` ``<`` or ``<=``).

    Decided over the set: that branch, exactly. Undecided: over Intervals the
    hull of the branches; with a Taylor model among the branches
    ``(a + b)/2 + [-1, 1] * bound|a - b|/2``, which keeps the linear dependence
    of both on the set's variables (Filippov's convex hull of the branches).
    """
    if not _has_tm(left, right, a, b):
        (l_lo, l_hi), (r_lo, r_hi) = _ends(left), _ends(right)
        (a_lo, a_hi), (b_lo, b_hi) = _ends(a), _ends(b)
        if op == "<":
            true, false = l_hi < r_lo, l_lo >= r_hi
        else:
            true, false = l_hi <= r_lo, l_lo > r_hi
        lo = np.where(true, a_lo, np.where(false, b_lo, np.minimum(a_lo, b_lo)))
        hi = np.where(true, a_hi, np.where(false, b_hi, np.maximum(a_hi, b_hi)))
        return Interval._raw(lo, hi)
    decided = _decide_values(op, left, right)
    if decided is not None:
        return a if decided else b
    if not _has_tm(a, b):
        (a_lo, a_hi), (b_lo, b_hi) = _scalar_ends(a), _scalar_ends(b)
        return Interval(min(a_lo, b_lo), max(a_hi, b_hi))
    d_lo, d_hi = _scalar_ends(a - b)
    half = float(r.mul_up(max(-d_lo, d_hi), 0.5))
    return (a + b) * 0.5 + Interval(-half, half)


def enclose_min(a, b):
    """Return Z with ``min(a, b) ∈ Z`` over the set: ``a - relu(a - b)`` over Taylor models, exact over Intervals."""
    if not _has_tm(a, b):
        (a_lo, a_hi), (b_lo, b_hi) = _ends(a), _ends(b)
        return Interval._raw(np.minimum(a_lo, b_lo), np.minimum(a_hi, b_hi))
    d = a - b
    lo, hi = _scalar_ends(d)
    if hi <= 0.0:
        return a
    if lo >= 0.0:
        return b
    return a - _relu_tm(d, lo, hi)


def enclose_max(a, b):
    """Return Z with ``max(a, b) ∈ Z`` over the set: ``-min(-a, -b)``, i.e. ``a + relu(b - a)`` (exact negations)."""
    return -enclose_min(-a, -b)


def enclose_abs(a):
    """Return Z with ``|a| ∈ Z`` over the set: ``2 relu(a) - a`` over Taylor models, exact over Intervals."""
    if not isinstance(a, TaylorModel):
        return abs(a if isinstance(a, Interval) else Interval(a))
    lo, hi = _scalar_ends(a)
    if lo >= 0.0:
        return a
    if hi <= 0.0:
        return -a
    return _relu_tm(a, lo, hi) * 2.0 - a


def enclose_table(x, data: Table):
    """Return Z with ``data.at(x) ∈ Z`` over the set: the exact range over Intervals; over a Taylor model
    ``a + lam*x + [mu_lo, mu_hi]`` (``table_relaxation``: the segment's affine piece itself within one)."""
    if not isinstance(x, TaylorModel):
        lo, hi = _ends(x)
        if np.ndim(lo) == 0:
            return Interval(*table_range(data, lo, hi))
        ends = [table_range(data, l, h) for l, h in zip(np.ravel(lo), np.ravel(hi))]
        return Interval._raw(np.reshape([e[0] for e in ends], np.shape(lo)), np.reshape([e[1] for e in ends], np.shape(lo)))
    a, lam, mu_lo, mu_hi = table_relaxation(data, *_scalar_ends(x))
    return x * lam + a + Interval(mu_lo, mu_hi)
