"""A specification on one reach segment: interval hull, Taylor models, then bisection of time and domain.

A segment of the integrator (``fmireach.ode.flowpipe.Segment``) encloses every
trajectory of the cell over its time interval as
``x(xi, s) = sum_k x_k(xi) s^k + s^(K+1) e``, with ``xi`` in ``[-1, 1]^q`` the
cell's domain variables and ``s`` the local time. Each conjunct ``g_i`` of the
spec is bounded over the segment in up to three ways, each an enclosure of
``{g_i(x(xi, s))}``, and the bounds are intersected:

1. interval evaluation on the segment's hull (cheap; exact for monotone
   conditions of independent states);
2. Taylor-model evaluation on the models of the states over the segment's
   time interval (keeps the dependencies between states through ``xi``);
3. when both leave the segment undecided, branch and bound over pieces: a
   time sub-interval times a sub-box of ``[-1, 1]^q``. A piece's models are
   the segment's models over its time interval restricted to its sub-box
   (``tmarray.restrict``: re-expanded around the sub-box's centre, so the
   condition's own Taylor expansion, e.g. of a square root, is local) and are
   bounded both ways; the undecided piece farthest from a decision is bisected
   along time or along the domain variable that weighs most in its bound,
   within ``budget`` piece evaluations. The pieces always cover the segment,
   so the least lower and greatest upper bound over them enclose each
   conjunct; a piece's bound is intersected with its parent's.

Conditions that leave their domain on a piece's Taylor models (a square root
of a range reaching 0) keep that piece's interval bound, which is rigorous
there. Nothing is decided beyond what the bounds prove.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from fmireach.arith import TaylorModel
from fmireach.arith.rounding import add_down, add_up, down, mul_down, mul_up, up
from fmireach.ode import TMVector
from fmireach.arith import tmarray as tm
from fmireach.reach.spec import HOLDS, UNKNOWN, VIOLATED, SegmentCheck, Spec, value_bounds

#: Piece evaluations the bisection may spend on one undecided segment (each costs one Taylor-model
#: evaluation of the condition; about 5 ms for a 4-variable order-2 square-root condition).
REFINE_BUDGET = 96
#: The bisection stops early when ``ROUND`` evaluations shorten the worst piece's distance from a decision by
#: less than the fraction ``PROGRESS`` (measured: hopeless segments gain about 1 % a round, decidable ones 20-80 %).
ROUND, PROGRESS = 8, 0.1


def segment_models(seg, n: int, sl: float, sh: float) -> TMVector:
    """Return Taylor models over the domain variables enclosing the first ``n`` variables at every local time
    ``s`` in ``[sl, sh]`` of the segment (``s = t - t0``): returns T such that {x(t0 + s)} ⊆ T.

    Horner's scheme in the interval ``[sl, sh]`` on the jet, plus ``[sl, sh]^(K+1)`` times the Lagrange factor.
    """
    j = [v.project() for v in seg.jet]
    c, lo, hi = j[-1].coeffs[:n], j[-1].lo[:n], j[-1].hi[:n]
    for x in reversed(j[:-1]):
        c, lo, hi = tm.add(*tm.scale(c, lo, hi, sl, sh), x.coeffs[:n], x.lo[:n], x.hi[:n])
    pl, ph = 1.0, 1.0
    for _ in range(len(j)):
        pl, ph = float(mul_down(pl, sl)), float(mul_up(ph, sh))
    el, eh = tm.imul(seg.lagrange_lo[:n], seg.lagrange_hi[:n], pl, ph)
    return TMVector(c, add_down(lo, el), add_up(hi, eh), j[0].nvars, j[0].order)


def local_times(seg, t0: float, t1: float) -> tuple[float, float]:
    """Return ``[sl, sh]`` enclosing the local times ``t - seg.t[0]`` for t in ``[t0, t1]``."""
    a = float(t0) - seg.t[0]
    b = float(t1) - seg.t[0]
    return max(float(down(a)), 0.0), float(up(b))


def check(spec: Spec, seg, names: Sequence[str], budget: int = REFINE_BUDGET) -> SegmentCheck | None:
    """Return the spec's check on the segment (None when it misses the window): hull, Taylor models, bisection."""
    t0, t1 = spec.window
    s0, s1 = seg.t
    if s1 < t0 or s0 > t1:
        return None
    # only the part of the segment inside the window is checked, and the check carries its times
    a, b = max(s0, t0), min(s1, t1)
    pieces = _Pieces(spec, seg, names)
    if a == b:
        # one time (an 'at' spec, a window [t, t], a segment touching the window): the models at it,
        # not the hull over the whole segment
        sl, sh = local_times(seg, a, a)
        return _refine(spec, (a, a), pieces, _Piece(sl, sh, pieces.whole_lo, pieces.whole_hi), None,
                       budget, split_time=False)
    hull = {v: (float(seg.lo[i]), float(seg.hi[i])) for i, v in enumerate(names) if v in spec.variables}
    c = spec.check_segment((a, b), hull=hull)
    if c.status != UNKNOWN:
        return c
    sl, sh = local_times(seg, a, b)
    return _refine(spec, (a, b), pieces, _Piece(sl, sh, pieces.whole_lo, pieces.whole_hi), c.bounds,
                   budget, split_time=True)


@dataclass(frozen=True)
class _Piece:
    """Local times ``[sl, sh]`` times the sub-box ``[lo, hi]`` of the domain variables."""

    sl: float
    sh: float
    lo: tuple[float, ...]
    hi: tuple[float, ...]


class _Pieces:
    """Evaluates the spec's conjuncts on pieces of one segment."""

    def __init__(self, spec: Spec, seg, names: Sequence[str]):
        self.spec, self.seg, self.n = spec, seg, len(names)
        self.rows = [list(names).index(v) for v in spec.variables]
        self.q = seg.jet[0].nvars
        self.whole_lo, self.whole_hi = (-1.0,) * self.q, (1.0,) * self.q
        self._times: dict[tuple[float, float], TMVector] = {}
        #: pieces evaluated so far
        self.count = 0

    def models(self, sl: float, sh: float) -> TMVector:
        """Return the spec variables' models over local times ``[sl, sh]`` (memoised per time interval)."""
        key = (sl, sh)
        if key not in self._times:
            x = segment_models(self.seg, self.n, sl, sh)
            self._times[key] = TMVector(x.coeffs[self.rows], x.lo[self.rows], x.hi[self.rows], x.nvars, x.order)
        return self._times[key]

    def evaluate(self, p: _Piece) -> tuple[list[tuple[float, float]], list]:
        """Return each conjunct's bounds on the piece and its Taylor model there (None where it left its domain)."""
        self.count += 1
        x = self.models(p.sl, p.sh)
        b = x.basis
        if p.lo == self.whole_lo and p.hi == self.whole_hi:
            c, lo, hi = x.coeffs, x.lo, x.hi
        else:
            c, lo, hi = tm.restrict(b, x.coeffs, x.lo, x.hi, p.lo, p.hi)
        names = self.spec.variables
        tms = dict(zip(names, TaylorModel.rows(b, c, lo, hi)))
        values = self.spec.condition_values(tms)
        blo, bhi = tm.bound(b, c, lo, hi)
        interval = self.spec.condition_bounds({v: (float(blo[i]), float(bhi[i])) for i, v in enumerate(names)})
        bounds = [_meet(value_bounds(v), ib) for v, ib in zip(values, interval)]
        return bounds, values


def _refine(spec: Spec, t: tuple[float, float], pieces: _Pieces, whole: _Piece, known, budget: int,
            split_time: bool) -> SegmentCheck:
    """Return the segment's check from the whole piece's bounds, bisecting undecided pieces within ``budget``."""
    bounds, values = pieces.evaluate(whole)
    if known is not None:
        bounds = [_meet(a, b) for a, b in zip(bounds, known)]
    # a heap of undecided pieces, farthest from a decision first; decided pieces only contribute bounds
    done: list[list[tuple[float, float]]] = []
    todo: list = []
    seen = {HOLDS: False, VIOLATED: False}
    counter = 0

    def file(piece, b, v):
        nonlocal counter
        truth = spec.truth(b)
        if truth == UNKNOWN:
            heapq.heappush(todo, (_priority(spec, b, seen), counter, piece, b, v))
            counter += 1
        else:
            seen[truth] = True
            done.append(b)

    file(whole, bounds, values)
    if todo and (budget <= 0 or _hopeless(spec, pieces, whole, values, bounds, split_time)):
        todo.clear()
        done.append(bounds)
    start = pieces.count
    gap, mark = (-todo[0][0] if todo else 0.0), start
    while todo and pieces.count - start + 3 <= budget and not (seen[HOLDS] and seen[VIOLATED]):
        if pieces.count - mark >= ROUND:
            # the distance of the worst piece from a decision: stop when a round barely shortens it
            now = -todo[0][0]
            if now > (1.0 - PROGRESS) * gap:
                break
            gap, mark = now, pieces.count
        _, _, piece, b, v = heapq.heappop(todo)
        dim = _split_dimension(piece, v, b, split_time, pieces)
        if dim is None:
            done.append(b)
            continue
        for child in _bisect(piece, dim):
            cb, cv = pieces.evaluate(child)
            file(child, [_meet(x, y) for x, y in zip(cb, b)], cv)
    everything = done + [entry[3] for entry in todo]
    total = [(min(b[i][0] for b in everything), max(b[i][1] for b in everything))
             for i in range(len(spec.conditions))]
    return spec.check_segment(t, bounds=total)


def _hopeless(spec: Spec, pieces: _Pieces, whole: _Piece, values, bounds, split_time: bool) -> bool:
    """Return True when the condition is undecided at a single point (time and domain), so no bisection decides it.

    The point probed is the corner of the domain where the worst conjunct's
    linear part is least, at the first and the last time. A heuristic that only
    saves work: the bounds of the pieces remain what decides.
    """
    worst = min(range(len(bounds)), key=lambda i: bounds[i][0])
    model = values[worst]
    if model is None or not hasattr(model, "coeffs") or pieces.q == 0:
        corner = tuple(0.0 for _ in range(pieces.q))
    else:
        corner = tuple(-1.0 if a > 0 else 1.0 for a in model.coeffs[1:1 + pieces.q])
    times = (whole.sl, whole.sh) if split_time else (whole.sl,)
    return any(spec.truth(pieces.evaluate(_Piece(s, s, corner, corner))[0]) == UNKNOWN for s in times)


def _priority(spec: Spec, b, seen) -> float:
    """Return the heap key of an undecided piece: the piece farthest from the decision being sought first."""
    if seen[VIOLATED] and not seen[HOLDS]:
        return -min(hi for _, hi in b)  # seeking "false everywhere": the largest least upper bound first
    return min(lo for lo, _ in b)  # seeking "true everywhere": the smallest lower bound first


def _split_dimension(p: _Piece, values, bounds, split_time: bool, pieces: _Pieces) -> int | None:
    """Return the side to bisect (-1: time, j: domain variable j), or None when the piece cannot be split.

    The worst conjunct decides: its Taylor model's terms in ``y_j`` give each
    domain variable's share of the width; time's share is the width the time
    interval adds, measured at the interval's midpoint.
    """
    worst = min(range(len(bounds)), key=lambda i: bounds[i][0])
    can_time = split_time and p.sl < _mid(p.sl, p.sh) < p.sh
    can = [j for j in range(pieces.q) if p.lo[j] < _mid(p.lo[j], p.hi[j]) < p.hi[j]]
    if not can:
        return -1 if can_time else None
    model = values[worst]
    if model is None or not hasattr(model, "coeffs"):
        # no Taylor model (domain left, or a constant): the widest side
        widths = [p.hi[j] - p.lo[j] for j in can]
        return can[int(np.argmax(widths))]
    e = model.exponents
    share = [float(np.sum(np.abs(model.coeffs[e[:, j] > 0]))) for j in can]
    best = can[int(np.argmax(share))]
    if can_time:
        m = _mid(p.sl, p.sh)
        at_mid, _ = pieces.evaluate(_Piece(m, m, p.lo, p.hi))
        time_share = (bounds[worst][1] - bounds[worst][0]) - (at_mid[worst][1] - at_mid[worst][0])
        if time_share > 2.0 * max(share):
            return -1
    return best


def _bisect(p: _Piece, dim: int) -> tuple[_Piece, _Piece]:
    """Return the two halves of the piece along ``dim`` (-1: time); their union is the piece."""
    if dim < 0:
        m = _mid(p.sl, p.sh)
        return _Piece(p.sl, m, p.lo, p.hi), _Piece(m, p.sh, p.lo, p.hi)
    m = _mid(p.lo[dim], p.hi[dim])
    hi1 = p.hi[:dim] + (m,) + p.hi[dim + 1:]
    lo2 = p.lo[:dim] + (m,) + p.lo[dim + 1:]
    return _Piece(p.sl, p.sh, p.lo, hi1), _Piece(p.sl, p.sh, lo2, p.hi)


def _mid(a: float, b: float) -> float:
    # exact for the dyadic ends bisection of [-1, 1] produces; for times any float in [a, b] would do
    return 0.5 * a + 0.5 * b


def _meet(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
    return max(a[0], b[0]), min(a[1], b[1])
