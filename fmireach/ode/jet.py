"""Taylor series in time whose coefficients are Taylor models (jet transport of a straight-line program).

``Plan`` rewrites an ``fmireach.expr.Program`` into the op set below (integer
powers become products, real powers ``exp(r log a)``, constant operands become
scalings and shifts); ``run_jet`` computes, order by order, the Taylor
coefficients in time of the solution of ``x' = f(x)`` through the program.

The recurrences are the automatic-differentiation rules for Taylor series
(Moore, "Interval Analysis", 1966, ch. 11; Jorba & Zou, "A software package for
the numerical integration of ODEs by means of high-order Taylor methods", 2005):
with ``a = sum a_k t^k`` and ``c = phi(a)``,

- ``c = a b``: ``c_k = sum_{j=0..k} a_j b_{k-j}``;
- ``c = a / b``: ``c_k = (a_k - sum_{j=1..k} b_j c_{k-j}) / b_0``;
- ``c = exp a``: ``c_k = (1/k) sum_{j=1..k} j a_j c_{k-j}``;
- ``c = log a`` (``w = a``), ``c = atan a`` (``w = 1 + a^2``):
  ``c_k = (k a_k - sum_{j=1..k-1} j c_j w_{k-j}) / (k w_0)``;
- ``s = sin a``, ``c = cos a``: ``s_k = (1/k) sum j a_j c_{k-j}``, ``c_k = -(1/k) sum j a_j s_{k-j}``;
- ``c = tan a``, ``tanh a``, ``sigmoid a``: ``c_k = (1/k) sum_{j=1..k} j a_j w_{k-j}`` with
  ``w = 1 + c^2``, ``1 - c^2``, ``c - c^2``;
- ``c = sqrt a``: ``c_k = (a_k - sum_{j=1..k-1} c_j c_{k-j}) / (2 c_0)``.

Order 0 applies the function to a Taylor model: its Taylor polynomial of
degree ``q`` at the constant term, with interval coefficients, plus the
Lagrange term over the model's range (Makino & Berz, 2003, §3); the
coefficients come from the same recurrences run in interval arithmetic on the
series ``u + s``. With no domain variables order 0 is ``fmireach.arith.Interval``.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from fmireach.arith import Interval
from fmireach.arith.piecewise import relu_relaxation, table_range, table_relaxation
from fmireach.arith.rounding import add_down, add_up, sub_down, sub_up, up
from fmireach.errors import DomainError, ExpressionError
from fmireach.arith import tmarray as tm

#: Op kinds of a plan; ``value`` is an interval ``(lo, hi)`` for const, scale and shift.
PLAN_KINDS = ("const", "add", "sub", "mul", "div", "neg", "scale", "shift",
              "sqrt", "exp", "log", "sin", "cos", "tan", "atan", "tanh", "sigmoid")
#: Piecewise op kinds (``fmireach.expr.nodes.PIECEWISE``; ``value`` the relation or the Table): order 0 only, where
#: they are enclosed set-valued (``_piecewise``); a step's jet of higher order runs on a plan with them resolved.
PIECEWISE_KINDS = ("ite", "min", "max", "abs", "table")
_COMPANION = {"sin": "cos", "cos": "sin", "tan": "w", "tanh": "w", "sigmoid": "w", "atan": "w"}
_INV = ("div", "log", "atan", "sqrt")


def enclose(value) -> tuple[float, float]:
    """Return float bounds ``(lo, hi)`` of a float or Fraction constant (exact when it is a float)."""
    f = Fraction(value)
    x = float(f)
    if Fraction(x) == f:
        return x, x
    return (x, float(np.nextafter(x, np.inf))) if Fraction(x) < f else (float(np.nextafter(x, -np.inf)), x)


class Plan:
    """A program rewritten for jet transport: ``ops`` over slots, inputs first, then one slot per op.

    A constant gets a slot (a ``const`` op) only where it is an operand that
    no scaling or shift absorbs, or an output.
    """

    def __init__(self, program, where: str = "right-hand side", labels=None):
        self.where = where
        self.n_inputs = len(program.inputs)
        self.inputs = tuple(program.inputs)
        self.ops: list[tuple[str, tuple[int, ...], object]] = []
        # constants by placeholder (negative) ids, and the slots of those that became operands
        self._consts: dict[int, tuple[float, float]] = {}
        self._const_slots: dict[int, int] = {}
        slot_of = list(range(self.n_inputs))
        for op in program.ops:
            args = tuple(slot_of[a] for a in op.args)
            slot_of.append(self._lower(op.kind, args, op.value, where))
        self.outputs = tuple(self._slot(slot_of[o]) for o in program.outputs)
        self.n_slots = self.n_inputs + len(self.ops)
        #: the plan slot of each program slot (a piecewise op's always is one of its own)
        self.slots = tuple(slot_of)
        #: what to call a piecewise op's slot in an error: its equation and node, by program slot in ``labels``
        self.labels = {slot_of[i]: text for i, text in (labels or {}).items()}

    def _const(self, value) -> int:
        key = -1 - len(self._consts)
        self._consts[key] = value
        return key

    def _slot(self, a: int) -> int:
        """Return the slot of operand ``a``, emitting the ``const`` op of a placeholder at its first use."""
        if a >= 0:
            return a
        if a not in self._const_slots:
            self.ops.append(("const", (), self._consts[a]))
            self._const_slots[a] = self.n_inputs + len(self.ops) - 1
        return self._const_slots[a]

    def _emit(self, kind, args, value=None) -> int:
        args = tuple(self._slot(a) for a in args)
        self.ops.append((kind, args, value))
        return self.n_inputs + len(self.ops) - 1

    def _lower(self, kind, args, value, where) -> int:
        c = [self._consts.get(a) for a in args]
        if kind == "const":
            return self._const(enclose(value))
        if kind == "powi":
            return self._power(args[0], int(value))
        if kind == "powr":
            if Fraction(value) == Fraction(1, 2):
                return self._emit("sqrt", args)
            return self._emit("exp", (self._emit("scale", (self._emit("log", args),), enclose(value)),))
        if kind == "mul" and (c[0] or c[1]):
            k = 0 if c[0] else 1
            return self._emit("scale", (args[1 - k],), c[k])
        if kind == "add" and (c[0] or c[1]):
            k = 0 if c[0] else 1
            return self._emit("shift", (args[1 - k],), c[k])
        if kind == "sub" and c[1]:
            return self._emit("shift", (args[0],), (-c[1][1], -c[1][0]))
        if kind == "sub" and c[0]:
            return self._emit("shift", (self._emit("neg", (args[1],)),), c[0])
        if kind == "div" and c[1] and (c[1][0] > 0 or c[1][1] < 0):
            inv = Interval(1.0) / Interval(*c[1])
            return self._emit("scale", (args[0],), (float(inv.lo), float(inv.hi)))
        if kind in PLAN_KINDS:
            return self._emit(kind, args)
        if kind in PIECEWISE_KINDS:
            return self._emit(kind, args, value)
        raise ExpressionError(f"{where}: operation {kind!r} is not supported by the Taylor-model integrator")

    def _power(self, a: int, n: int) -> int:
        if n == 0:
            return self._const((1.0, 1.0))
        result, base, m = None, a, abs(n)
        while m:
            if m & 1:
                result = base if result is None else self._emit("mul", (result, base))
            m >>= 1
            if m:
                base = self._emit("mul", (base, base))
        if n < 0:
            return self._emit("div", (self._const((1.0, 1.0)), result))
        return result


# ------------------------------------------------------------ order 0: functions of one Taylor model


def _interval_function(kind: str, lo, hi):
    x = Interval(lo, hi)
    if kind == "recip":
        if np.any((x.lo <= 0) & (x.hi >= 0)):
            raise DomainError(f"division: the divisor's range [{float(np.min(x.lo))}, {float(np.max(x.hi))}] "
                              "contains 0")
        y = Interval(1.0) / x
    else:
        y = getattr(x, kind)()
    if not (np.all(np.isfinite(y.lo)) and np.all(np.isfinite(y.hi))):
        raise DomainError(f"{kind}: the result over [{float(np.min(x.lo))}, {float(np.max(x.hi))}] is unbounded")
    return y.lo, y.hi


def _series_jet(kind: str, lo: float, hi: float, n: int):
    """Return the jet of ``f(u + s)`` in ``s`` to order ``n``, u in [lo, hi], with the slot of ``f``."""
    b0 = tm.basis(0, 0)
    if kind == "recip":
        plan_ops = [("const", (), (1.0, 1.0)), ("div", (1, 0), None)]
    else:
        plan_ops = [(kind, (0,), None)]
    jet = _Jet(plan_ops, 1, b0, n)
    jet.c[0, 0], jet.lo[0, 0], jet.hi[0, 0] = (a[()] for a in tm.constant(b0, lo, hi))
    jet.c[0, 1, 0] = 1.0
    jet.deg[0] = 1
    for k in range(n + 1):
        jet.order(k)
    return jet, jet.n_inputs + len(plan_ops) - 1


def _series(kind: str, lo: float, hi: float, n: int):
    """Return interval Taylor coefficients (lo, hi arrays of length n + 1) of ``f(u + s)`` in ``s``, u in [lo, hi]."""
    jet, out = _series_jet(kind, lo, hi, n)
    return tm.bound(jet.b, jet.c[out], jet.lo[out], jet.hi[out])


def _sin_cos_series(lo: float, hi: float, n: int):
    """Return ``_series`` of sin and of cos, from one jet (cos is sin's companion: the same recurrences)."""
    jet, out = _series_jet("sin", lo, hi, n)
    other = jet.companion[out]
    return (tm.bound(jet.b, jet.c[out], jet.lo[out], jet.hi[out]),
            tm.bound(jet.b, jet.c[other], jet.lo[other], jet.hi[other]))


def _argument_range(b: tm.Basis, c, lo, hi, within):
    """Return ``(lo, hi)``: the model's range, intersected with ``within`` when given."""
    xl, xh = tm.bound(b, c, lo, hi)
    if within is not None:
        xl, xh = max(float(xl), within[0]), min(float(xh), within[1])
    return xl, xh


def _expand(b: tm.Basis, c, lo, hi, at_c, over_x):
    """Return the Taylor model of ``f`` at the model ``(c, lo, hi)`` from ``f``'s series at ``c[0]`` and over the range.

    ``at_c`` holds the coefficients of degree ``<= q`` at the expansion point,
    ``over_x`` the one of degree ``q + 1`` over the range (the Lagrange term).
    """
    q = b.order
    dc = c.copy()
    dc[0] = 0.0
    r = tm.constant(b, over_x[0][q + 1], over_x[1][q + 1])
    for i in range(q, -1, -1):
        r = tm.mul(b, *r, dc, lo, hi)
        r = tm.add(*r, *tm.constant(b, at_c[0][i], at_c[1][i]))
    return r[0], float(r[1]), float(r[2])


def tm_function(b: tm.Basis, kind: str, c, lo, hi, within=None):
    """Return the Taylor model of ``kind`` ("recip", "exp", ...) applied to one Taylor model (enclosure).

    ``within`` (``(lo, hi)``), when given, is another enclosure of the argument's
    values (an interval evaluation, say): the domain check and the Lagrange term
    use the model's range intersected with it (the result stays a model of the
    argument's polynomial: a constant model of the interval image would be
    narrower at times, but loses the dependencies that later cancellations
    need). The Lagrange term's point lies between the expansion point ``c[0]``
    and the argument's value, so its range always includes ``c[0]``.
    """
    xl, xh = _argument_range(b, c, lo, hi, within)
    if b.nvars == 0:
        return tm.constant(b, *_interval_function(kind, xl, xh))
    q = b.order
    c0 = float(c[0])
    return _expand(b, c, lo, hi, _series(kind, c0, c0, q), _series(kind, min(float(xl), c0), max(float(xh), c0), q + 1))


def tm_sin_cos(b: tm.Basis, c, lo, hi, within=None):
    """Return ``(tm_function(b, "sin", ...), tm_function(b, "cos", ...))`` (enclosures), their series computed once."""
    if b.nvars == 0:
        return tm_function(b, "sin", c, lo, hi, within), tm_function(b, "cos", c, lo, hi, within)
    xl, xh = _argument_range(b, c, lo, hi, within)
    q = b.order
    c0 = float(c[0])
    at_c = _sin_cos_series(c0, c0, q)
    over_x = _sin_cos_series(min(float(xl), c0), max(float(xh), c0), q + 1)
    return tuple(_expand(b, c, lo, hi, at_c[i], over_x[i]) for i in (0, 1))


# ------------------------------------------------------------ order 0: piecewise functions


def _meet(b: tm.Basis, c, lo, hi, within):
    """Return the model's range ``(lo, hi)``, intersected with ``within`` when given (an enclosure)."""
    xl, xh = (float(v) for v in tm.bound(b, c, lo, hi))
    if within is not None:
        xl, xh = max(xl, within[0]), min(xh, within[1])
    return xl, xh


def _difference_within(wa, wb):
    """Return the interval enclosure of ``a - b`` from those of ``a`` and ``b`` (None when one is missing)."""
    if wa is None or wb is None:
        return None
    r = Interval(*wa) - Interval(*wb)
    return float(r.lo), float(r.hi)


def _affine(b: tm.Basis, x, lam_lo: float, lam_hi: float, offset: float, mu_lo: float, mu_hi: float):
    """Return the Taylor model of ``offset + [lam_lo, lam_hi] * x + [mu_lo, mu_hi]`` (enclosure)."""
    if lam_lo == lam_hi == 1.0:
        r = x
    elif lam_lo == lam_hi == 0.0:
        r = (np.zeros(b.ncoef), np.float64(0.0), np.float64(0.0))
    else:
        r = tm.scale(*x, lam_lo, lam_hi)
    if offset != 0.0:
        r = tm.add(*r, *tm.constant(b, offset, offset))
    c, lo, hi = r
    return c, float(add_down(lo, mu_lo)), float(add_up(hi, mu_hi))


def _relu(b: tm.Basis, d, rng):
    """Return the Taylor model of ``max(d, 0)`` over ``d``'s range ``rng``: the triangle relaxation (enclosure)."""
    lam, mu_lo, mu_hi = relu_relaxation(*rng)
    return _affine(b, d, lam, lam, 0.0, mu_lo, mu_hi)


def _step_relaxation(dl: float, dh: float, up: float, down: float, zero: float):
    """Return ``(lam, mu_lo, mu_hi)`` with ``phi(d) - lam*d ∈ [mu_lo, mu_hi]`` for every ``d ∈ [dl, dh]``, ``phi`` the
    step that is ``up`` where ``d > 0``, ``down`` where ``d < 0`` and ``zero`` at 0 (``dl <= 0 <= dh``).

    ``lam`` is the chord's slope (any float is sound); the deviation's extremes are at the ends and on either
    side of 0, evaluated in interval arithmetic.
    """
    lam = (up - down) / (dh - dl) if dh > dl else 0.0
    lam = lam if np.isfinite(lam) else 0.0
    slope = Interval(lam)
    values = [Interval(zero)]
    if dh > 0.0:
        values += [Interval(up), Interval(up) - slope * Interval(dh)]
    if dl < 0.0:
        values += [Interval(down), Interval(down) - slope * Interval(dl)]
    return lam, min(float(v.lo) for v in values), max(float(v.hi) for v in values)


def _piecewise(b: tm.Basis, kind: str, x: list, value, within: list, step=None):
    """Return ``(model, decision)``: the Taylor model of a piecewise op at order 0 (enclosure) and its branch.

    ``x`` holds the arguments' models, ``within`` their interval enclosures
    (or None). Where the arguments' ranges decide the op, the model is its
    branch and ``decision`` the branch's index (``ite``: 0 for ``a``, 1 for
    ``b``; ``min``, ``max``: the argument taken; ``abs``: 0 for ``a``, 1 for
    ``-a``; ``table``: the affine piece, ``table_piece``); else ``decision`` is
    None and the model encloses every branch's value (so Filippov's convex
    hull at a switching surface) through the relaxations of
    ``fmireach.arith.piecewise``: ``min(a, b) = a - relu(a - b)``,
    ``max(a, b) = b + relu(a - b)``, ``abs(a) = 2 relu(a) - a``, a table its
    chord plus the deviations, ``ite`` the narrower of ``(a + b)/2 ± |a - b|/2``
    and the hull of both ranges. An ``ite`` is decided only strictly
    (``l < r`` or ``l > r`` on the whole set): then it is its branch on a
    neighbourhood of the set too, which the integrator's proofs need.
    """
    if kind in ("min", "max", "ite"):
        p, q = (x[1], x[0]) if kind == "ite" else (x[0], x[1])  # ite: r - l, positive where a is taken
        wp, wq = (within[1], within[0]) if kind == "ite" else (within[0], within[1])
        d = tm.sub(*p, *q)
        dl, dh = _meet(b, *d, _difference_within(wp, wq))
        if kind == "ite":
            if dl > 0.0:
                return x[2], 0
            if dh < 0.0:
                return x[3], 1
            if step is not None and np.isfinite(dl) and np.isfinite(dh):
                lam, mu_lo, mu_hi = _step_relaxation(dl, dh, *step)
                return _affine(b, d, lam, lam, 0.0, mu_lo, mu_hi), None
            return _either(b, x[2], x[3], within[2], within[3]), None
        if dh <= 0.0:  # a <= b
            return (x[0], 0) if kind == "min" else (x[1], 1)
        if dl >= 0.0:
            return (x[1], 1) if kind == "min" else (x[0], 0)
        r = _relu(b, d, (dl, dh))
        return (tm.sub(*x[0], *r) if kind == "min" else tm.add(*x[1], *r)), None
    xl, xh = _meet(b, *x[0], within[0])
    if kind == "abs":
        if xl >= 0.0:
            return x[0], 0
        if xh <= 0.0:
            return tm.neg(*x[0]), 1
        lam, mu_lo, mu_hi = relu_relaxation(xl, xh)
        # 2 relu(a) - a in (2 lam - 1) a + 2 [mu_lo, mu_hi]: doubling is exact, the difference is rounded outwards
        return _affine(b, x[0], float(sub_down(2.0 * lam, 1.0)), float(sub_up(2.0 * lam, 1.0)), 0.0,
                       2.0 * mu_lo, 2.0 * mu_hi), None
    if kind == "table":
        offset, lam, mu_lo, mu_hi = table_relaxation(value, xl, xh)
        return _affine(b, x[0], lam, lam, offset, mu_lo, mu_hi), table_piece(value, xl, xh)
    raise ExpressionError(f"operation {kind!r} is not a piecewise op")


def _either(b: tm.Basis, a, bb, wa, wb):
    """Return a Taylor model enclosing both ``a`` and ``bb`` at every point: their mean ± half their distance,
    or the constant hull of their ranges where that is narrower (an enclosure)."""
    half = tm.scale(*tm.add(*a, *bb), 0.5, 0.5)
    gl, gh = _meet(b, *tm.sub(*a, *bb), _difference_within(wa, wb))
    radius = float(up(0.5 * max(-gl, gh)))
    c, lo, hi = half[0], float(sub_down(half[1], radius)), float(add_up(half[2], radius))
    al, ah = _meet(b, *a, wa)
    bl, bh = _meet(b, *bb, wb)
    hull = (min(al, bl), max(ah, bh))
    ml, mh = (float(v) for v in tm.bound(b, c, lo, hi))
    if hull[1] - hull[0] < mh - ml:
        return tm.constant(b, *hull)
    return c, lo, hi


def table_piece(table, lo: float, hi: float) -> int | None:
    """Return the index of the table's affine piece that holds all of ``[lo, hi]`` (closed), None if none does.

    The pieces, left to right: with hold extrapolation the held start value,
    the segments ``[xs[i], xs[i + 1]]``, the held end value; with linear
    extrapolation the segments, the first and last continued. Exact (float
    ends against Fraction breakpoints).
    """
    xs = table.xs
    n = len(xs) - 1  # segments
    if not lo <= hi:
        return None
    if table.extrapolation == "hold":
        if hi <= xs[0]:
            return 0
        if lo >= xs[-1]:
            return n + 1
        first = 1
    else:
        first = 0
    for i in range(n):
        if (xs[i] <= lo or (first == 0 and i == 0)) and (hi <= xs[i + 1] or (first == 0 and i == n - 1)):
            return first + i
    return None


def piecewise_range(kind: str, ranges: list, value) -> tuple[float, float]:
    """Return ``(lo, hi)`` enclosing a piecewise op over its arguments' ranges (interval evaluation)."""
    if kind == "min":
        return min(ranges[0][0], ranges[1][0]), min(ranges[0][1], ranges[1][1])
    if kind == "max":
        return max(ranges[0][0], ranges[1][0]), max(ranges[0][1], ranges[1][1])
    if kind == "abs":
        lo, hi = ranges[0]
        return (lo, hi) if lo >= 0.0 else (-hi, -lo) if hi <= 0.0 else (0.0, max(-lo, hi))
    if kind == "table":
        return table_range(value, *ranges[0])
    (ll, lh), (rl, rh), a, bb = ranges
    if lh < rl:
        return a
    if ll > rh:
        return bb
    return min(a[0], bb[0]), max(a[1], bb[1])


# ------------------------------------------------------------ the jet


_WEIGHTS = [np.arange(j, 64, dtype=np.float64) for j in range(64)]
_ONES = np.ones(64)


class _Jet:
    """Coefficient arrays of every slot up to ``n`` orders, filled order by order.

    With domain variables, order 0 also carries an interval enclosure of every
    slot's values (``ranges``): the interval evaluation of the op on its
    arguments' enclosures, intersected with the Taylor model's own range. The
    functions with a restricted domain or a growing Lagrange term (``div``,
    ``log``, ``atan``, ``sqrt``, and the others through their argument) take
    it as ``within``: a model of ``cos(a)**2 / 2 - 1`` whose polynomial range
    reaches 0 on a wide set is a divisor in ``[-1, -0.5]`` all the same.
    """

    def __init__(self, ops, n_inputs: int, b: tm.Basis, n: int):
        self.ops, self.n_inputs, self.b = ops, n_inputs, b
        n_slots = n_inputs + len(ops)
        extra = sum(1 for kind, _, _ in ops if kind in _COMPANION)
        self.c = np.zeros((n_slots + extra, n + 1, b.ncoef))
        self.lo = np.zeros((n_slots + extra, n + 1))
        self.hi = np.zeros((n_slots + extra, n + 1))
        self.deg = np.zeros(n_slots + extra, dtype=np.int64)
        self.n = n
        self.companion = {}
        self.inv = {}
        self.ranges: dict[int, Interval] = {}
        #: the branch each piecewise slot took at order 0 (``_piecewise``), None where it is undecided
        self.decisions: dict[int, int | None] = {}
        #: with piecewise ops, the slots undefined over the set (a domain error: a square root of a negative
        #: range, say) and why, which only an ite's branch it does not take may read; None: a domain error raises
        self.undefined: dict[int, str] | None = None
        self.labels: dict[int, str] = {}
        nxt = n_slots
        for i, (kind, _, _) in enumerate(ops):
            if kind in _COMPANION:
                self.companion[n_inputs + i] = nxt
                nxt += 1

    def get(self, s, k):
        return self.c[s, k], self.lo[s, k], self.hi[s, k]

    def put(self, s, k, r):
        self.c[s, k], self.lo[s, k], self.hi[s, k] = r

    def cv(self, sa, sb, k, j0, j1, weighted: bool, sign: float = 1.0):
        """Return ``sum_{j=j0..j1} w_j a_j b_{k-j}`` with ``w_j = j`` or 1, skipping known zeros."""
        j0 = max(j0, k - int(self.deg[sb]))
        j1 = min(j1, int(self.deg[sa]))
        if j1 < j0:
            return np.zeros(self.b.ncoef), 0.0, 0.0
        w = (_WEIGHTS[j0] if weighted else _ONES)[: j1 + 1 - j0]
        if sign != 1.0:
            w = w * sign
        ja, jb = slice(j0, j1 + 1), slice(k - j0, k - j1 - 1 if k > j1 else None, -1)  # a_j0..a_j1, b_k-j0..b_k-j1
        return tm.conv(self.b, self.c[sa, ja], self.lo[sa, ja], self.hi[sa, ja], self.c[sb, jb], self.lo[sb, jb],
                       self.hi[sb, jb], w)

    def order(self, k: int):
        """Return nothing; fill coefficient ``k`` of every op slot (inputs' coefficients up to ``k`` set)."""
        b = self.b
        track = k == 0 and b.nvars > 0
        if track:
            for s in range(self.n_inputs):
                self.ranges[s] = Interval(*(float(v) for v in tm.bound(b, *self.get(s, 0))))
        for i, (kind, args, value) in enumerate(self.ops):
            s = self.n_inputs + i
            if k == 0:
                self.deg[s] = self._degree(kind, args)
            elif k > self.deg[s]:
                continue
            if self.undefined is None:
                self._op(b, kind, args, value, s, k, track)
            elif self._defined(kind, args):
                try:
                    self._op(b, kind, args, value, s, k, track)
                except DomainError as exc:
                    self._undefine(s, str(exc))
            else:
                self._undefine(s, next(self.undefined[a] for a in args if a in self.undefined))

    def _op(self, b, kind, args, value, s, k, track):
        if track:
            self.ranges[s] = _op_range(kind, [self.ranges[a] for a in args], value, args)
        self.put(s, k, self._coefficient(b, kind, args, value, s, k))
        if track:
            own = tm.bound(b, *self.get(s, 0))
            r = self.ranges[s]
            self.ranges[s] = Interval(float(np.fmax(r.lo, own[0])), float(np.fmin(r.hi, own[1])))

    def _defined(self, kind, args) -> bool:
        """Return whether an op can be evaluated: its arguments defined, an ite's branches aside (checked once
        its condition is decided)."""
        return not any(a in self.undefined for a in (args[:2] if kind == "ite" else args))

    def _undefine(self, s, cause: str):
        self.undefined[s] = cause
        self.decisions[s] = None
        if self.b.nvars > 0:
            self.ranges[s] = _UNBOUNDED

    def within(self, s):
        """Return the ``(lo, hi)`` enclosure of slot ``s``'s order-0 values, or None without domain variables."""
        r = self.ranges.get(s)
        return None if r is None else (float(r.lo), float(r.hi))

    def _step(self, kind, args, value):
        """Return ``(up, down, zero)`` when the op is a step of ``d = r - l`` between float constants (``ite(l < r,
        a, b)``, or ``ite(l < r, a, ite(r < l, b, c))`` as ``sign`` is built): its values where ``d > 0``, ``d < 0``
        and ``d = 0``; None otherwise."""
        if kind != "ite" or self.b.nvars == 0:
            return None
        l, r, a, other = args
        up = self._constant(a)
        inner = self.ops[other - self.n_inputs] if other >= self.n_inputs else None
        if inner is not None and inner[0] == "ite" and inner[1][:2] == (r, l):
            down, middle = self._constant(inner[1][2]), self._constant(inner[1][3])
            zero = up if value == "<=" else down if inner[2] == "<=" else middle
        else:
            down = zero = self._constant(other)
            zero = up if value == "<=" else down
        if up is None or down is None or zero is None:
            return None
        return up, down, zero

    def _constant(self, slot):
        """Return the float value of a slot that is an exact constant, else None."""
        if slot < self.n_inputs:
            return None
        kind, _, value = self.ops[slot - self.n_inputs]
        return value[0] if kind == "const" and value[0] == value[1] else None

    def _degree(self, kind, args) -> int:
        d = [int(self.deg[a]) for a in args]
        if kind == "const":
            return 0
        if kind == "mul":
            return min(self.n, d[0] + d[1])
        if kind in ("add", "sub", "neg", "scale", "shift"):
            return max(d)
        return self.n if max(d) > 0 else 0

    def _coefficient(self, b, kind, args, value, s, k):
        a = args[0] if args else None
        if kind in PIECEWISE_KINDS:
            if k > 0:
                raise ExpressionError(f"{self.labels.get(s, f'slot {s}')}: a piecewise node ({kind}) reached order "
                                      f"{k} of a jet; the integrator resolves such nodes to their branch first")
            r, self.decisions[s] = _piecewise(b, kind, [self.get(x, 0) for x in args], value,
                                              [self.within(x) for x in args], self._step(kind, args, value))
            if kind == "ite" and self.undefined:
                taken = args[2:] if self.decisions[s] is None else (args[2 + self.decisions[s]],)
                for a in taken:
                    if a in self.undefined:
                        raise DomainError(f"{self.labels.get(s, f'slot {s}')}: a branch it takes is undefined "
                                          f"over the set ({self.undefined[a]})")
            return r
        if kind == "const":
            return tm.constant(b, *value)
        if kind == "add":
            return tm.add(*self.get(a, k), *self.get(args[1], k))
        if kind == "sub":
            return tm.sub(*self.get(a, k), *self.get(args[1], k))
        if kind == "neg":
            return tm.neg(*self.get(a, k))
        if kind == "scale":
            return tm.scale(*self.get(a, k), value[0], value[1])
        if kind == "shift":
            return tm.add(*self.get(a, k), *tm.constant(b, *value)) if k == 0 else self.get(a, k)
        if kind == "mul":
            return self.cv(a, args[1], k, 0, k, False)
        if kind == "div":
            d = args[1]
            if k == 0:
                self.inv[s] = tm_function(b, "recip", *self.get(d, 0), within=self.within(d))
                return tm.mul(b, *self.get(a, 0), *self.inv[s])
            num = tm.sub(*self.get(a, k), *self.cv(d, s, k, 1, k, False))
            return tm.mul(b, *num, *self.inv[s])
        if kind == "exp":
            if k == 0:
                return tm_function(b, "exp", *self.get(a, 0), within=self.within(a))
            return tm.div_int(*self.cv(a, s, k, 1, k, True), k)
        if kind in ("sin", "cos"):
            other = self.companion[s]
            if k == 0:
                sin, cos = tm_sin_cos(b, *self.get(a, 0), within=self.within(a))
                self.put(other, 0, cos if kind == "sin" else sin)
                self.deg[other] = self.deg[s]
                return sin if kind == "sin" else cos
            sign = 1.0 if kind == "sin" else -1.0
            r = tm.div_int(*self.cv(a, other, k, 1, k, True, sign), k)
            self.put(s, k, r)
            self.put(other, k, tm.div_int(*self.cv(a, s, k, 1, k, True, -sign), k))
            return r
        if kind in ("tan", "tanh", "sigmoid"):
            w = self.companion[s]
            if k == 0:
                r = tm_function(b, kind, *self.get(a, 0), within=self.within(a))
                self.deg[w] = self.deg[s]
            else:
                r = tm.div_int(*self.cv(a, w, k, 1, k, True), k)
            self.put(s, k, r)
            sq = self.cv(s, s, k, 0, k, False)
            if kind == "tan":
                wk = tm.add(*sq, *tm.constant(b, 1.0, 1.0)) if k == 0 else sq
            elif kind == "tanh":
                wk = tm.sub(*tm.constant(b, 1.0, 1.0), *sq) if k == 0 else tm.neg(*sq)
            else:
                wk = tm.sub(*r, *sq)
            self.put(w, k, wk)
            return r
        if kind in ("log", "atan"):
            if kind == "atan":
                w = self.companion[s]
                if k == 0:
                    self.deg[w] = self.deg[s]
                sq = self.cv(a, a, k, 0, k, False)
                self.put(w, k, tm.add(*sq, *tm.constant(b, 1.0, 1.0)) if k == 0 else sq)
            else:
                w = a
            if k == 0:
                recip_within = self.within(a) if kind == "log" else _atan_weight(self.within(a))
                self.inv[s] = tm_function(b, "recip", *self.get(w, 0), within=recip_within)
                return tm_function(b, kind, *self.get(a, 0), within=self.within(a))
            ak = tm.scale(*self.get(a, k), float(k), float(k))
            num = tm.sub(*ak, *self.cv(s, w, k, 1, k - 1, True))
            return tm.div_int(*tm.mul(b, *num, *self.inv[s]), k)
        if kind == "sqrt":
            if k == 0:
                r = tm_function(b, "sqrt", *self.get(a, 0), within=self.within(a))
                self.inv[s] = tm.div_int(*tm_function(b, "recip", *r, within=self.within(s)), 2)
                return r
            num = tm.sub(*self.get(a, k), *self.cv(s, s, k, 1, k - 1, False))
            return tm.mul(b, *num, *self.inv[s])
        raise ExpressionError(f"operation {kind!r} has no Taylor-series rule")


def _op_range(kind: str, ranges: list, value, args) -> Interval:
    """Return the interval evaluation of one op on its arguments' enclosures (unbounded where it is undefined)."""
    r = _interval_op(kind, ranges, value, args)
    return r if float(r.lo) <= float(r.hi) else _UNBOUNDED  # NaN ends (inf * 0): no information


def _interval_op(kind: str, ranges: list, value, args) -> Interval:
    try:
        if kind == "const":
            return Interval(*value)
        if kind in ("scale", "shift"):
            v = Interval(*value)
            return ranges[0] * v if kind == "scale" else ranges[0] + v
        if kind == "mul":
            # a square (x**2 is lowered to x * x) is never negative
            return ranges[0].square() if args[0] == args[1] else ranges[0] * ranges[1]
        if kind in ("add", "sub", "div"):
            a, b = ranges
            if kind == "div" and b.contains(0.0):
                return _UNBOUNDED
            return a + b if kind == "add" else a - b if kind == "sub" else a / b
        if kind == "neg":
            return -ranges[0]
        if kind in PIECEWISE_KINDS:
            return Interval(*piecewise_range(kind, [(float(r.lo), float(r.hi)) for r in ranges], value))
        return getattr(ranges[0], kind)()
    except DomainError:
        return _UNBOUNDED


def _atan_weight(within):
    """Return the enclosure of ``1 + a**2`` from the enclosure of ``a`` (None stays None)."""
    if within is None:
        return None
    r = Interval(1.0) + Interval(*within).square()
    return float(r.lo), float(r.hi)


_UNBOUNDED = Interval(-np.inf, np.inf)


def run_jet(plan: Plan, b: tm.Basis, c0, lo0, hi0, dynamic, outputs, n: int, clock: int | None = None):
    """Return coefficient arrays ``(c, lo, hi)`` of the inputs' series to order ``n`` (enclosures).

    ``c0, lo0, hi0`` are the inputs' order-0 Taylor models; input ``i`` with
    ``dynamic[i]`` follows ``x_i' = slot outputs[i]``, the others are constant.
    Input ``clock``, when given, is the time: its series is ``c0 + s`` (the
    coefficient of ``s`` exactly 1, the higher ones 0), exact.
    """
    jet = _Jet(plan.ops, plan.n_inputs, b, n)
    jet.labels = plan.labels
    if plan.labels:
        jet.undefined = {}
    jet.c[: plan.n_inputs, 0] = c0
    jet.lo[: plan.n_inputs, 0] = lo0
    jet.hi[: plan.n_inputs, 0] = hi0
    if clock is not None and n >= 1:
        jet.c[clock, 1, 0] = 1.0
        jet.deg[clock] = 1
    dyn = np.array([i for i in range(plan.n_inputs) if dynamic[i] and i != clock], dtype=np.int64)
    derivative = np.array([outputs[i] for i in dyn], dtype=np.int64)
    jet.deg[dyn] = n
    for k in range(n):
        jet.order(k)
        for i, d in zip(dyn.tolist(), derivative.tolist()):
            if jet.undefined and d in jet.undefined:
                raise DomainError(f"{plan.where}: the derivative of {plan.inputs[i]!r} is undefined over the set "
                                  f"({jet.undefined[d]})")
        if dyn.size:  # all inputs at once: the kernels work row by row
            jet.put(dyn, k + 1, tm.div_int(*jet.get(derivative, k), k + 1))
    ni = plan.n_inputs
    return jet.c[:ni], jet.lo[:ni], jet.hi[:ni]
