"""Intervals and interval vectors over float64, outward rounded.

An :class:`Interval` holds two float64 arrays ``lo <= hi`` of one shape (0-d for
a scalar interval); it stands for the set of real arrays ``x`` with
``lo <= x <= hi`` elementwise. Ends may be infinite (``lo = -inf``,
``hi = +inf``); an interval is never empty and never holds NaN.

Every operation returns an enclosure of the exact real result, floating-point
rounding included: correctly rounded ``+ - * / sqrt`` move one ulp outwards
(:mod:`fmireach.arith.rounding`), libm results move ``LIBM_ULPS`` ulps outwards.
End products ``0 * inf`` count as 0 and division by a divisor containing 0
follows the tables of IEEE 1788-2015 §10.5.4 (the hull of the result).

The elementary functions exist both as module functions (``exp(x)``) and as
methods of the same names (``x.exp()``); that method protocol is shared with
``TaylorModel`` and numpy so one expression evaluator serves all three.
Kernels work on raw endpoint arrays and are vectorised; the class wraps them.
"""

from __future__ import annotations

import math
import numbers
from fractions import Fraction

import numpy as np

from fmireach.arith.rounding import LIBM_ULPS, MAX, down, sqrt_down, sqrt_up, sub_up, up
from fmireach.errors import DomainError

_INF = np.inf

#: Float64 bounds of pi: 0x1.921fb54442d18p+1 < pi < 0x1.921fb54442d19p+1.
PI_LO = float.fromhex("0x1.921fb54442d18p+1")
PI_HI = float.fromhex("0x1.921fb54442d19p+1")
_INV_PI_LO = float(down(1.0 / PI_HI))
_INV_PI_HI = float(up(1.0 / PI_LO))
_HALF_PI_HI = PI_HI / 2  # halving is exact


def _quiet(f):
    """Return ``f`` run with numpy's floating-point warnings off.

    Kernels meet overflow, ``inf - inf`` and ``0 * inf`` on purpose and
    resolve each case explicitly; the warnings would only be noise.
    """
    return np.errstate(all="ignore")(f)


# ---------------------------------------------------------------- kernels on endpoint arrays


def _libm_down(r):
    """Return a lower bound of the exact value whose libm result is ``r``.

    Like ``widen_ulps`` but keeps infinite ``r`` meaningful: an overflowed
    ``+inf`` bounds from below by ``MAX``, ``-inf`` by itself.
    """
    step = LIBM_ULPS * np.spacing(np.abs(r))
    return np.where(np.isinf(r), np.where(r > 0, MAX, -_INF), down(r - step))


def _libm_up(r):
    """Return an upper bound of the exact value whose libm result is ``r`` (mirror of ``_libm_down``)."""
    step = LIBM_ULPS * np.spacing(np.abs(r))
    return np.where(np.isinf(r), np.where(r > 0, _INF, -MAX), up(r + step))


def _two_sum_err(a, b, s):
    """Return the exact ``a + b - s`` for ``s = fl(a + b)`` (Knuth's TwoSum); NaN if ``s`` is infinite."""
    bb = s - a
    return (a - (s - bb)) + (b - bb)


@_quiet
def _add(alo, ahi, blo, bhi):
    """Return bounds of ``[alo, ahi] + [blo, bhi]``; sums that are exact stay exact."""
    slo = alo + blo
    shi = ahi + bhi
    elo = _two_sum_err(alo, blo, slo)
    ehi = _two_sum_err(ahi, bhi, shi)
    # A NaN error term (infinite sum) fails both comparisons and steps outwards.
    return np.where(elo >= 0, slo, down(slo)), np.where(ehi <= 0, shi, up(shi))


def _prod_bounds(a, b):
    """Return bounds of the exact ``a * b``; a zero factor gives exactly 0 (also against inf)."""
    p = a * b
    zero = (a == 0) | (b == 0)
    return np.where(zero, 0.0, down(p)), np.where(zero, 0.0, up(p))


def _hull4(pairs):
    (l1, h1), (l2, h2), (l3, h3), (l4, h4) = pairs
    lo = np.minimum(np.minimum(l1, l2), np.minimum(l3, l4))
    hi = np.maximum(np.maximum(h1, h2), np.maximum(h3, h4))
    return lo, hi


@_quiet
def _mul(alo, ahi, blo, bhi):
    """Return bounds of ``[alo, ahi] * [blo, bhi]``: the hull of the four end products."""
    return _hull4([_prod_bounds(alo, blo), _prod_bounds(alo, bhi),
                   _prod_bounds(ahi, blo), _prod_bounds(ahi, bhi)])


def _quot_bounds(a, b):
    """Return bounds of the exact ``a / b`` for ``b != 0``.

    ``a / inf`` and ``inf / b`` are limits, used as they are; ``inf / inf``
    counts as 0, which the other end quotients of the hull make harmless.
    """
    q = a / b
    exact = (a == 0) | np.isinf(b) | np.isinf(a)
    q = np.where(np.isnan(q), 0.0, q)
    return np.where(exact, q, down(q)), np.where(exact, q, up(q))


@_quiet
def _div(alo, ahi, blo, bhi):
    """Return bounds of the hull of ``{a / b : a in A, b in B, b != 0}`` (``B != [0, 0]``)."""
    alo, ahi, blo, bhi = np.broadcast_arrays(alo, ahi, blo, bhi)
    straddle = (blo <= 0) & (bhi >= 0)
    sblo, sbhi = np.where(straddle, 1.0, blo), np.where(straddle, 1.0, bhi)
    lo, hi = _hull4([_quot_bounds(alo, sblo), _quot_bounds(alo, sbhi),
                     _quot_bounds(ahi, sblo), _quot_bounds(ahi, sbhi)])
    if not straddle.any():
        return lo, hi
    # Divisor [0, d] or [c, 0] and a dividend of one sign: a ray from the quotient
    # of the dividend's end nearest 0 by the divisor's non-zero end; otherwise everything.
    apos, aneg = alo > 0, ahi < 0
    one_sided = straddle & (apos | aneg) & ((blo == 0) | (bhi == 0))
    num = np.where(aneg, ahi, alo)
    den = np.where(blo == 0, bhi, blo)
    qlo, qhi = _quot_bounds(num, np.where(one_sided, den, 1.0))
    positive = apos == (den > 0)
    rlo = np.where(one_sided & positive, qlo, -_INF)
    rhi = np.where(one_sided & ~positive, qhi, _INF)
    azero = (alo == 0) & (ahi == 0)
    rlo, rhi = np.where(azero, 0.0, rlo), np.where(azero, 0.0, rhi)
    return np.where(straddle, rlo, lo), np.where(straddle, rhi, hi)


def _pow_nonneg(mlo, mhi, k: int, prod=None, maximum=np.maximum):
    """Return ``(l, h)`` with ``l <= mlo**k`` and ``h >= mhi**k`` for ``0 <= mlo``, ``k >= 1``.

    Binary powering; every product is rounded outwards and lower bounds are
    clamped at 0, so they stay valid factors for the next product. ``prod``
    and ``maximum`` default to the array kernels (the scalar path passes its own).
    """
    prod = prod or _prod_bounds
    rlo = rhi = None
    blo, bhi = mlo, mhi
    while True:
        if k & 1:
            if rlo is None:
                rlo, rhi = blo, bhi
            else:
                rlo = maximum(prod(rlo, blo)[0], 0.0)
                rhi = prod(rhi, bhi)[1]
        k >>= 1
        if not k:
            return rlo, rhi
        blo = maximum(prod(blo, blo)[0], 0.0)
        bhi = prod(bhi, bhi)[1]


def _ipow(lo, hi, k: int):
    """Return bounds of ``[lo, hi] ** k`` for an integer ``k`` (``0 ** 0 = 1``)."""
    if k == 0:
        return np.ones_like(lo), np.ones_like(hi)
    if k < 0:
        plo, phi = _ipow(lo, hi, -k)
        if ((plo == 0) & (phi == 0)).any():
            raise DomainError(f"power {k}: the base interval is [0, 0]; bound it away from 0")
        return _div(np.ones_like(plo), np.ones_like(phi), plo, phi)
    if k % 2 == 0:
        mig = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))
        mag = np.maximum(np.abs(lo), np.abs(hi))
        return _pow_nonneg(mig, mag, k)
    # Odd k: monotone increasing, sign kept; |e|**k bounded once per end.
    ends = np.stack([lo, hi])
    plo, phi = _pow_nonneg(np.abs(ends), np.abs(ends), k)
    neg = ends < 0
    rlo = np.where(neg[0], -phi[0], plo[0])
    rhi = np.where(neg[1], -plo[1], phi[1])
    return rlo, rhi


def _rpow_corner(x, y):
    """Return bounds of ``x ** y`` for ``x >= 0`` from libm's ``pow`` (exact where it must be)."""
    r = np.power(x, y)
    exact = (x == 1) | (y == 0) | np.isinf(x) | np.isinf(y) | (x == 0)
    return np.maximum(np.where(exact, r, _libm_down(r)), 0.0), np.where(exact, r, _libm_up(r))


def _extrema_candidates(lo, hi, offset):
    """Return ``(any, several, first_even)`` for integers n with ``(n + offset) pi`` in ``[lo, hi]``.

    Sound over-approximation: ``any`` is true whenever such an n exists,
    ``several`` whenever two may exist, ``first_even`` is the parity of the
    smallest candidate (meaningful when ``any and not several``).
    """
    llo = down(lo * np.where(lo >= 0, _INV_PI_LO, _INV_PI_HI))
    uhi = up(hi * np.where(hi >= 0, _INV_PI_HI, _INV_PI_LO))
    if offset:
        llo, uhi = down(llo - offset), up(uhi - offset)
    first, last = np.ceil(llo), np.floor(uhi)
    return first <= last, last > first, np.fmod(first, 2) == 0


def _narrower_than_pi(lo, hi):
    """Return where ``hi - lo < pi`` is certain."""
    return sub_up(hi, lo) < PI_LO


#: Smallest normal float64. Above it, LIBM_ULPS ulps are a relative error far below 1.
_TINY = 2.0**-1022


def _sign_bounds(r):
    """Return ``(pos, neg)``: where the exact value behind libm's ``r`` is certainly > 0 / < 0."""
    return r >= _TINY, r <= -_TINY

def _trig(lo, hi, f, df, offset):
    """Return bounds of ``f([lo, hi])`` for f = sin or cos, whose extrema ``(-1)**n`` lie at ``(n + offset) pi``.

    An extremum is excluded when either of two sound tests excludes it: the
    integer candidates from bounds of ``lo/pi`` and ``hi/pi``, or, on
    intervals narrower than pi (at most one extremum), the signs of the
    derivative ``df`` at both ends, which libm gives accurately even for huge
    arguments: a maximum needs ``df`` to go from + to -, a minimum from - to +.
    """
    flo, fhi = f(lo), f(hi)
    dlo, dhi = df(lo), df(hi)
    any_n, several, even = _extrema_candidates(lo, hi, offset)
    narrow = _narrower_than_pi(lo, hi)
    lpos, lneg = _sign_bounds(dlo)
    hpos, hneg = _sign_bounds(dhi)
    same_sign = (lpos & hpos) | (lneg & hneg)
    has_max = any_n & (several | even) & ~(narrow & (same_sign | (lneg & hpos)))
    has_min = any_n & (several | ~even) & ~(narrow & (same_sign | (lpos & hneg)))
    ends_lo = np.minimum(_libm_down(flo), _libm_down(fhi))
    ends_hi = np.maximum(_libm_up(flo), _libm_up(fhi))
    rlo = np.where(has_min, -1.0, np.maximum(ends_lo, -1.0))
    rhi = np.where(has_max, 1.0, np.minimum(ends_hi, 1.0))
    return rlo, rhi


def _neg_sin(x):
    return -np.sin(x)


def _monotone(f, lo, hi, lower=None, upper=None):
    """Return bounds of an increasing libm function on ``[lo, hi]``, clamped to its range."""
    rlo, rhi = _libm_down(f(lo)), _libm_up(f(hi))
    if lower is not None:
        rlo, rhi = np.maximum(rlo, lower), np.maximum(rhi, lower)
    if upper is not None:
        rlo, rhi = np.minimum(rlo, upper), np.minimum(rhi, upper)
    return rlo, rhi


def _sigmoid(lo, hi):
    """Return bounds of ``1 / (1 + exp(-x))`` on ``[lo, hi]``, inside ``[0, 1]``."""
    elo, ehi = _monotone(np.exp, -hi, -lo, lower=0.0)
    rlo = down(1.0 / up(1.0 + ehi))
    rhi = up(1.0 / down(1.0 + elo))
    return np.maximum(rlo, 0.0), np.minimum(rhi, 1.0)


# ---------------------------------------------------------------- conversion of operands


def _round_rational(v, upward: bool) -> float:
    """Return the float64 next to the rational ``v`` on the side asked for (a bound of ``v``)."""
    try:
        f = float(v)
    except OverflowError:
        return (MAX if v > 0 else -_INF) if not upward else (_INF if v > 0 else -MAX)
    if np.isinf(f):
        return (MAX if f > 0 else -_INF) if not upward else (_INF if f > 0 else -MAX)
    exact = Fraction(f)
    if exact == v:
        return f
    if upward:
        return f if exact > v else float(up(f))
    return f if exact < v else float(down(f))


@_quiet
def _end(v, upward: bool) -> np.ndarray:
    """Return ``v`` as a float64 array; Python ints and fractions are rounded outwards."""
    if isinstance(v, numbers.Rational) and not isinstance(v, (bool, np.integer)):
        return np.asarray(_round_rational(v, upward), dtype=np.float64)
    return np.asarray(v, dtype=np.float64)


def _coerce(x):
    """Return ``x`` as an Interval, or None when it is not a number, array or Interval."""
    if isinstance(x, Interval):
        return x
    if isinstance(x, (numbers.Real, np.ndarray, np.number, list, tuple)):
        return Interval(x)
    return None


def _first_bad(mask, *arrays) -> str:
    """Return a short description of the first element flagged by ``mask``."""
    idx = np.argwhere(np.asarray(mask))
    where = "" if idx.size == 0 or np.ndim(mask) == 0 else f" at index {tuple(int(i) for i in idx[0])}"
    first = tuple(idx[0]) if np.ndim(mask) else ()
    vals = ", ".join(repr(float(np.broadcast_to(a, np.shape(mask))[first])) for a in arrays)
    return f"[{vals}]{where}"


# ---------------------------------------------------------------- the same kernels on Python floats
# Scalar intervals are the common case inside Taylor-model and series code; Python
# float arithmetic (IEEE round to nearest, like numpy) and math.nextafter avoid
# numpy's per-call overhead there. Results equal those of the array kernels.

_next = math.nextafter


def _scalar_ends(x):
    """Return ``(lo, hi)`` as Python floats for a 0-d Interval or an exact float/int, else None."""
    if isinstance(x, Interval):
        return (float(x.lo), float(x.hi)) if x.lo.ndim == 0 else None
    if isinstance(x, float):
        return (float(x), float(x)) if -_INF < x < _INF else None
    if type(x) is int and -2**53 <= x <= 2**53:
        return float(x), float(x)
    return None


def _add_s(alo, ahi, blo, bhi):
    slo, shi = alo + blo, ahi + bhi
    elo, ehi = _two_sum_err(alo, blo, slo), _two_sum_err(ahi, bhi, shi)
    return (slo if elo >= 0 else _next(slo, -_INF)), (shi if ehi <= 0 else _next(shi, _INF))


def _prod_s(a, b):
    if a == 0 or b == 0:
        return 0.0, 0.0
    p = a * b
    return _next(p, -_INF), _next(p, _INF)


def _mul_s(alo, ahi, blo, bhi):
    l1, h1 = _prod_s(alo, blo)
    l2, h2 = _prod_s(alo, bhi)
    l3, h3 = _prod_s(ahi, blo)
    l4, h4 = _prod_s(ahi, bhi)
    return min(l1, l2, l3, l4), max(h1, h2, h3, h4)


def _quot_s(a, b):
    if a == 0 or math.isinf(a) or math.isinf(b):
        q = a / b if not (math.isinf(a) and math.isinf(b)) else 0.0
        return q, q
    q = a / b
    return _next(q, -_INF), _next(q, _INF)


def _div_s(alo, ahi, blo, bhi):
    """Return bounds of ``[alo, ahi] / [blo, bhi]`` for a divisor without 0 (see ``_div``)."""
    l1, h1 = _quot_s(alo, blo)
    l2, h2 = _quot_s(alo, bhi)
    l3, h3 = _quot_s(ahi, blo)
    l4, h4 = _quot_s(ahi, bhi)
    return min(l1, l2, l3, l4), max(h1, h2, h3, h4)


def _ipow_s(lo, hi, k: int):
    """Return bounds of ``[lo, hi] ** k`` for ``k >= 1`` (see ``_ipow``)."""
    if k % 2 == 0:
        mig = 0.0 if lo <= 0 <= hi else min(abs(lo), abs(hi))
        return _pow_nonneg(mig, max(abs(lo), abs(hi)), k, _prod_s, max)
    llo, lhi = _pow_nonneg(abs(lo), abs(lo), k, _prod_s, max)
    hlo, hhi = _pow_nonneg(abs(hi), abs(hi), k, _prod_s, max)
    return (-lhi if lo < 0 else llo), (-hlo if hi < 0 else hhi)


def _from_floats(lo: float, hi: float) -> Interval:
    self = object.__new__(Interval)
    self.lo = np.array(lo)
    self.hi = np.array(hi)
    return self


# ---------------------------------------------------------------- the class


class Interval:
    """An interval (0-d) or an interval array: reals ``x`` with ``lo <= x <= hi`` elementwise.

    ``Interval(lo, hi=None)`` broadcasts ``lo`` and ``hi`` to one shape;
    ``hi=None`` gives the degenerate ``[lo, lo]``. Python ints and fractions
    that float64 cannot hold exactly are rounded outwards. Raises DomainError
    on NaN ends, ``lo > hi``, ``lo = +inf`` or ``hi = -inf``.
    """

    __slots__ = ("lo", "hi")
    __array_ufunc__ = None  # numpy defers to our reflected operators

    def __init__(self, lo, hi=None):
        if isinstance(lo, float) and (hi is None or isinstance(hi, float)):
            h = lo if hi is None else hi
            if -_INF < h and lo < _INF and lo <= h:  # also false for NaN
                self.lo, self.hi = np.array(lo, dtype=np.float64), np.array(h, dtype=np.float64)
                return
        if isinstance(lo, Interval) and hi is None:
            lo, hi = lo.lo, lo.hi
        lo_arr = _end(lo, upward=False)
        hi_arr = _end(lo if hi is None else hi, upward=True)
        lo_arr, hi_arr = np.broadcast_arrays(lo_arr, hi_arr)
        bad = np.isnan(lo_arr) | np.isnan(hi_arr) | (lo_arr > hi_arr)
        bad |= (lo_arr == _INF) | (hi_arr == -_INF)
        if bad.any():
            raise DomainError(f"Interval: ends {_first_bad(bad, lo_arr, hi_arr)} do not form an "
                              "interval; need lo <= hi, no NaN, lo < inf and hi > -inf")
        self.lo = np.array(lo_arr, dtype=np.float64)
        self.hi = np.array(hi_arr, dtype=np.float64)

    @classmethod
    def _raw(cls, lo, hi) -> Interval:
        """Return an Interval from ends known to be valid (no checks: results of kernels)."""
        self = object.__new__(cls)
        self.lo = np.asarray(lo, dtype=np.float64)
        self.hi = np.asarray(hi, dtype=np.float64)
        if self.lo.shape != self.hi.shape:
            self.lo, self.hi = (np.array(a) for a in np.broadcast_arrays(self.lo, self.hi))
        return self

    @classmethod
    def stack(cls, items, axis: int = 0) -> Interval:
        """Return the intervals (or numbers) of ``items`` stacked along a new axis (exact)."""
        ivs = [x if isinstance(x, Interval) else Interval(x) for x in items]
        return cls._raw(np.stack([x.lo for x in ivs], axis=axis),
                        np.stack([x.hi for x in ivs], axis=axis))

    @classmethod
    def hull_of_points(cls, x, axis: int = 0) -> Interval:
        """Return the smallest interval array containing the points of ``x`` along ``axis`` (exact)."""
        x = np.asarray(x, dtype=np.float64)
        return cls(np.min(x, axis=axis), np.max(x, axis=axis))

    # -- shape

    @property
    def shape(self) -> tuple:
        return self.lo.shape

    @property
    def ndim(self) -> int:
        return self.lo.ndim

    @property
    def size(self) -> int:
        return self.lo.size

    def __len__(self) -> int:
        if self.lo.ndim == 0:
            raise TypeError("len() of a scalar Interval")
        return self.lo.shape[0]

    def __getitem__(self, idx) -> Interval:
        return Interval._raw(self.lo[idx], self.hi[idx])

    def __iter__(self):
        for i in range(len(self)):
            yield self[i]

    # -- measures and predicates

    @_quiet
    def mid(self) -> np.ndarray:
        """Return a float array inside the interval, close to its midpoint (0 for the whole line)."""
        lo, hi = self.lo, self.hi
        m = np.where(np.isfinite(lo + hi), 0.5 * (lo + hi), 0.5 * lo + 0.5 * hi)
        m = np.where(lo == -_INF, np.where(hi == _INF, 0.0, -MAX), np.where(hi == _INF, MAX, m))
        return np.minimum(np.maximum(m, lo), hi)

    @_quiet
    def rad(self) -> np.ndarray:
        """Return an upper bound ``r`` of the radius: ``[mid() - r, mid() + r]`` contains self."""
        m = self.mid()
        return np.maximum(sub_up(m, self.lo), sub_up(self.hi, m))

    @_quiet
    def width(self) -> np.ndarray:
        """Return an upper bound of ``hi - lo``."""
        return sub_up(self.hi, self.lo)

    def mag(self) -> np.ndarray:
        """Return ``max |x|`` over the interval (exact)."""
        return np.maximum(np.abs(self.lo), np.abs(self.hi))

    def mig(self) -> np.ndarray:
        """Return ``min |x|`` over the interval (exact)."""
        inside = (self.lo <= 0) & (self.hi >= 0)
        return np.where(inside, 0.0, np.minimum(np.abs(self.lo), np.abs(self.hi)))

    def is_degenerate(self) -> np.ndarray:
        """Return where ``lo == hi`` (elementwise)."""
        return self.lo == self.hi

    def contains(self, x) -> np.ndarray:
        """Return where ``x`` (points or an Interval) lies inside self (elementwise)."""
        if isinstance(x, Interval):
            return (self.lo <= x.lo) & (x.hi <= self.hi)
        x = np.asarray(x, dtype=np.float64)
        return (self.lo <= x) & (x <= self.hi)

    def subset(self, other) -> np.ndarray:
        """Return where self lies inside ``other`` (elementwise)."""
        return _as_interval(other, "subset").contains(self)

    def isdisjoint(self, other) -> np.ndarray:
        """Return where self and ``other`` have no point in common (elementwise)."""
        o = _as_interval(other, "isdisjoint")
        return (self.hi < o.lo) | (o.hi < self.lo)

    def hull(self, other) -> Interval:
        """Return the smallest interval containing self and ``other`` (exact)."""
        o = _as_interval(other, "hull")
        return Interval._raw(np.minimum(self.lo, o.lo), np.maximum(self.hi, o.hi))

    def intersect(self, other) -> Interval:
        """Return the intersection (exact); raises DomainError where it is empty."""
        o = _as_interval(other, "intersect")
        lo, hi = np.maximum(self.lo, o.lo), np.minimum(self.hi, o.hi)
        empty = lo > hi
        if empty.any():
            raise DomainError(f"intersect: the intervals are disjoint (ends {_first_bad(empty, lo, hi)} "
                              "would be empty)")
        return Interval._raw(lo, hi)

    def __eq__(self, other) -> bool:
        """Return whether both are intervals of one shape with identical ends (exact)."""
        if not isinstance(other, Interval):
            return NotImplemented
        return (self.shape == other.shape and bool(np.array_equal(self.lo, other.lo))
                and bool(np.array_equal(self.hi, other.hi)))

    __hash__ = None

    def __repr__(self) -> str:
        if self.ndim == 0:
            return f"Interval({float(self.lo)!r}, {float(self.hi)!r})"
        return f"Interval({self.lo.tolist()!r}, {self.hi.tolist()!r})"

    # -- arithmetic

    def __pos__(self) -> Interval:
        return self

    def __neg__(self) -> Interval:
        """Return ``-self`` (exact)."""
        return Interval._raw(-self.hi, -self.lo)

    def __abs__(self) -> Interval:
        """Return ``{|x|}`` (exact)."""
        return Interval._raw(self.mig(), self.mag())

    def abs(self) -> Interval:
        """Return ``{|x|}`` (exact)."""
        return abs(self)

    def __add__(self, other):
        """Return Z such that ``{a + b} ⊆ Z``."""
        if self.lo.ndim == 0 and (b := _scalar_ends(other)) is not None:
            return _from_floats(*_add_s(float(self.lo), float(self.hi), *b))
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return Interval._raw(*_add(self.lo, self.hi, o.lo, o.hi))

    __radd__ = __add__

    def __sub__(self, other):
        """Return Z such that ``{a - b} ⊆ Z``."""
        if self.lo.ndim == 0 and (b := _scalar_ends(other)) is not None:
            return _from_floats(*_add_s(float(self.lo), float(self.hi), -b[1], -b[0]))
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return Interval._raw(*_add(self.lo, self.hi, -o.hi, -o.lo))

    def __rsub__(self, other):
        if self.lo.ndim == 0 and (b := _scalar_ends(other)) is not None:
            return _from_floats(*_add_s(b[0], b[1], -float(self.hi), -float(self.lo)))
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return o - self

    def __mul__(self, other):
        """Return Z such that ``{a * b} ⊆ Z``."""
        if self.lo.ndim == 0 and (b := _scalar_ends(other)) is not None:
            return _from_floats(*_mul_s(float(self.lo), float(self.hi), *b))
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return Interval._raw(*_mul(self.lo, self.hi, o.lo, o.hi))

    __rmul__ = __mul__

    def __truediv__(self, other):
        """Return Z such that ``{a / b : b != 0} ⊆ Z``; raises DomainError for a divisor ``[0, 0]``."""
        if self.lo.ndim == 0 and (b := _scalar_ends(other)) is not None and (b[0] > 0 or b[1] < 0):
            return _from_floats(*_div_s(float(self.lo), float(self.hi), *b))
        o = _coerce(other)
        if o is None:
            return NotImplemented
        zero = (o.lo == 0) & (o.hi == 0)
        if zero.any():
            raise DomainError(f"division: the divisor {_first_bad(zero, o.lo, o.hi)} is [0, 0], "
                              "so the quotient is undefined; bound the divisor away from 0")
        return Interval._raw(*_div(self.lo, self.hi, o.lo, o.hi))

    def __rtruediv__(self, other):
        if self.lo.ndim == 0 and (b := _scalar_ends(other)) is not None and (self.lo > 0 or self.hi < 0):
            return _from_floats(*_div_s(b[0], b[1], float(self.lo), float(self.hi)))
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return o / self

    @_quiet
    def __pow__(self, other):
        """Return Z such that ``{x ** y} ⊆ Z``: integer, real (base >= 0) or interval exponents."""
        if type(other) is int and 0 < other < 2**31 and self.lo.ndim == 0:
            return _from_floats(*_ipow_s(float(self.lo), float(self.hi), other))
        if isinstance(other, (numbers.Integral, np.integer)) and not isinstance(other, bool):
            return Interval._raw(*_ipow(self.lo, self.hi, int(other)))
        if isinstance(other, (numbers.Real, np.floating)):
            r = float(other)
            if r.is_integer() and abs(r) < 2**31:
                return Interval._raw(*_ipow(self.lo, self.hi, int(r)))
            return self._real_pow(Interval(r))
        o = _coerce(other)
        if o is None:
            return NotImplemented
        if o.ndim == 0 and o.is_degenerate() and float(o.lo).is_integer() and abs(float(o.lo)) < 2**31:
            return Interval._raw(*_ipow(self.lo, self.hi, int(o.lo)))
        return self._real_pow(o)

    def __rpow__(self, other):
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return o ** self

    def _real_pow(self, y: Interval) -> Interval:
        """Return Z such that ``{x ** e : x in self, e in y} ⊆ Z`` for ``x >= 0`` (``x > 0`` if some e <= 0)."""
        bad = (self.lo < 0) | ((self.lo == 0) & (y.lo <= 0))
        if np.any(bad):
            raise DomainError(f"power: the base {_first_bad(bad, self.lo, self.hi)} leaves the domain "
                              "of a real power, which needs a base >= 0 (> 0 for exponents <= 0)")
        # x ** e is monotone in each argument separately, so its extrema lie at the corners.
        if np.array_equal(y.lo, y.hi):
            (l1, h1), (l2, h2) = _rpow_corner(self.lo, y.lo), _rpow_corner(self.hi, y.lo)
            return Interval._raw(np.minimum(l1, l2), np.maximum(h1, h2))
        return Interval._raw(*_hull4([_rpow_corner(self.lo, y.lo), _rpow_corner(self.lo, y.hi),
                                      _rpow_corner(self.hi, y.lo), _rpow_corner(self.hi, y.hi)]))

    # -- elementary functions (the protocol shared with TaylorModel and numpy)

    @_quiet
    def square(self) -> Interval:
        """Return Z such that ``{x**2} ⊆ Z`` (non-negative, tight for ranges straddling 0)."""
        return Interval._raw(*_ipow(self.lo, self.hi, 2))

    def pow(self, r) -> Interval:
        """Return Z such that ``{x ** r} ⊆ Z`` (see ``__pow__``)."""
        return self ** r

    @_quiet
    def sqrt(self) -> Interval:
        """Return Z such that ``{sqrt(x)} ⊆ Z``; raises DomainError if the interval reaches below 0."""
        self._require(self.lo < 0, "sqrt", "reaches below 0")
        return Interval._raw(sqrt_down(self.lo), sqrt_up(self.hi))

    @_quiet
    def exp(self) -> Interval:
        """Return Z such that ``{exp(x)} ⊆ Z`` (overflow gives an upper end of inf)."""
        return Interval._raw(*_monotone(np.exp, self.lo, self.hi, lower=0.0))

    @_quiet
    def log(self) -> Interval:
        """Return Z such that ``{log(x)} ⊆ Z``; raises DomainError if the interval reaches 0 or below."""
        self._require(self.lo <= 0, "log", "reaches 0 or below")
        return Interval._raw(*_monotone(np.log, self.lo, self.hi))

    @_quiet
    def sin(self) -> Interval:
        """Return Z such that ``{sin(x)} ⊆ Z ⊆ [-1, 1]``."""
        return Interval._raw(*_trig(self.lo, self.hi, np.sin, np.cos, 0.5))

    @_quiet
    def cos(self) -> Interval:
        """Return Z such that ``{cos(x)} ⊆ Z ⊆ [-1, 1]``."""
        return Interval._raw(*_trig(self.lo, self.hi, np.cos, _neg_sin, 0.0))

    @_quiet
    def tan(self) -> Interval:
        """Return Z such that ``{tan(x)} ⊆ Z``; raises DomainError unless no pole can lie inside."""
        lo, hi = self.lo, self.hi
        any_pole, _, _ = _extrema_candidates(lo, hi, 0.5)
        lpos, lneg = _sign_bounds(np.cos(lo))
        hpos, hneg = _sign_bounds(np.cos(hi))
        # Narrower than pi and cos of one certain sign at both ends: no zero of cos inside.
        no_pole = _narrower_than_pi(lo, hi) & ((lpos & hpos) | (lneg & hneg))
        self._require(any_pole & ~no_pole, "tan", "may contain a pole (pi/2 + n pi)")
        return Interval._raw(*_monotone(np.tan, lo, hi))

    @_quiet
    def atan(self) -> Interval:
        """Return Z such that ``{atan(x)} ⊆ Z ⊆ [-pi/2, pi/2]`` (float bounds of pi/2)."""
        return Interval._raw(*_monotone(np.arctan, self.lo, self.hi, -_HALF_PI_HI, _HALF_PI_HI))

    @_quiet
    def tanh(self) -> Interval:
        """Return Z such that ``{tanh(x)} ⊆ Z ⊆ [-1, 1]``."""
        return Interval._raw(*_monotone(np.tanh, self.lo, self.hi, -1.0, 1.0))

    @_quiet
    def sigmoid(self) -> Interval:
        """Return Z such that ``{1 / (1 + exp(-x))} ⊆ Z ⊆ [0, 1]``."""
        return Interval._raw(*_sigmoid(self.lo, self.hi))

    def _require(self, bad, name: str, what: str) -> None:
        if np.any(bad):
            raise DomainError(f"{name}: the interval {_first_bad(bad, self.lo, self.hi)} {what}; "
                              f"{name} is undefined there")


def _as_interval(x, name: str) -> Interval:
    o = _coerce(x)
    if o is None:
        raise TypeError(f"{name}: expected an Interval, a number or an array, got {type(x).__name__}")
    return o


def _unary(name: str):
    method = getattr(Interval, name)

    def f(x) -> Interval:
        return method(_as_interval(x, name))

    f.__name__ = f.__qualname__ = name
    f.__doc__ = method.__doc__
    return f


sqrt = _unary("sqrt")
exp = _unary("exp")
log = _unary("log")
sin = _unary("sin")
cos = _unary("cos")
tan = _unary("tan")
atan = _unary("atan")
tanh = _unary("tanh")
sigmoid = _unary("sigmoid")
square = _unary("square")


def pow(x, r) -> Interval:  # noqa: A001 - the protocol's name
    """Return Z such that ``{x ** r} ⊆ Z`` (see ``Interval.__pow__``)."""
    return _as_interval(x, "pow") ** r


__all__ = ["Interval", "PI_LO", "PI_HI", "sqrt", "exp", "log", "sin", "cos", "tan", "atan",
           "tanh", "sigmoid", "square", "pow"]
