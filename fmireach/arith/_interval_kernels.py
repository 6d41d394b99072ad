"""Interval kernels: bounds on raw float64 endpoint arrays, and on Python floats.

Each kernel takes the ends of its operands and returns ``(lo, hi)`` arrays
enclosing the exact real result, floating-point rounding included; the
:class:`~fmireach.arith.interval.Interval` class is a thin wrapper around them.
Correctly rounded ``+ - * / sqrt`` move one ulp outwards, libm results
``LIBM_ULPS`` ulps. End products ``0 * inf`` count as 0 and division by a
divisor containing 0 follows the tables of IEEE 1788-2015 §10.5.4.

The scalar kernels (suffix ``_s``) do the same on Python floats: scalar
intervals are the common case inside Taylor-model and series code, where
numpy's per-call overhead would dominate. Their results equal the array
kernels' (IEEE round to nearest in both; ``math.nextafter`` for ``nextafter``).
"""

from __future__ import annotations

import math
import numbers
from fractions import Fraction

import numpy as np

from fmireach.arith.rounding import LIBM_ULPS, MAX, down, sub_up, up
from fmireach.errors import DomainError

_INF = np.inf


#: Float64 bounds of pi: 0x1.921fb54442d18p+1 < pi < 0x1.921fb54442d19p+1.
PI_LO = float.fromhex("0x1.921fb54442d18p+1")
PI_HI = float.fromhex("0x1.921fb54442d19p+1")
_INV_PI_LO = float(down(1.0 / PI_HI))
_INV_PI_HI = float(up(1.0 / PI_LO))
HALF_PI_HI = PI_HI / 2  # halving is exact


def quiet(f):
    """Return ``f`` run with numpy's floating-point warnings off.

    Kernels meet overflow, ``inf - inf`` and ``0 * inf`` on purpose and
    resolve each case explicitly; the warnings would only be noise.
    """
    return np.errstate(all="ignore")(f)


# ---------------------------------------------------------------- kernels on endpoint arrays


def libm_down(r):
    """Return a lower bound of the exact value whose libm result is ``r``.

    Like ``widen_ulps`` but keeps infinite ``r`` meaningful: an overflowed
    ``+inf`` bounds from below by ``MAX``, ``-inf`` by itself.
    """
    step = LIBM_ULPS * np.spacing(np.abs(r))
    return np.where(np.isinf(r), np.where(r > 0, MAX, -_INF), down(r - step))


def libm_up(r):
    """Return an upper bound of the exact value whose libm result is ``r`` (mirror of ``libm_down``)."""
    step = LIBM_ULPS * np.spacing(np.abs(r))
    return np.where(np.isinf(r), np.where(r > 0, _INF, -MAX), up(r + step))


def two_sum_err(a, b, s):
    """Return the exact ``a + b - s`` for ``s = fl(a + b)`` (Knuth's TwoSum); NaN if ``s`` is infinite."""
    bb = s - a
    return (a - (s - bb)) + (b - bb)


@quiet
def add(alo, ahi, blo, bhi):
    """Return bounds of ``[alo, ahi] + [blo, bhi]``; sums that are exact stay exact."""
    slo = alo + blo
    shi = ahi + bhi
    elo = two_sum_err(alo, blo, slo)
    ehi = two_sum_err(ahi, bhi, shi)
    # A NaN error term (infinite sum) fails both comparisons and steps outwards.
    return np.where(elo >= 0, slo, down(slo)), np.where(ehi <= 0, shi, up(shi))


def prod_bounds(a, b):
    """Return bounds of the exact ``a * b``; a zero factor gives exactly 0 (also against inf)."""
    p = a * b
    zero = (a == 0) | (b == 0)
    return np.where(zero, 0.0, down(p)), np.where(zero, 0.0, up(p))


def corner_hull(bounds, alo, ahi, blo, bhi):
    """Return the hull of ``bounds(a, b)`` over the four end pairs, in one vectorised call."""
    alo, ahi, blo, bhi = np.broadcast_arrays(alo, ahi, blo, bhi)
    lo, hi = bounds(np.stack((alo, alo, ahi, ahi)), np.stack((blo, bhi, blo, bhi)))
    return lo.min(axis=0), hi.max(axis=0)


def imul(alo, ahi, blo, bhi):
    """Return bounds of ``[alo, ahi] * [blo, bhi]`` (elementwise): the hull of the four end products.

    The one interval product of the package: each end product is rounded one
    ulp outwards, a product with a zero factor is exactly 0 (also against an
    infinite end: the intervals hold reals, never infinity). Python floats
    take the same steps without numpy (the common case inside Taylor-model and
    series code); the results are the same floats.
    """
    if type(alo) is float and type(ahi) is float and type(blo) is float and type(bhi) is float:
        ends = (prod_s(alo, blo), prod_s(alo, bhi), prod_s(ahi, blo), prod_s(ahi, bhi))
        return min(e[0] for e in ends), max(e[1] for e in ends)
    with np.errstate(all="ignore"):
        return corner_hull(prod_bounds, alo, ahi, blo, bhi)


def quot_bounds(a, b):
    """Return bounds of the exact ``a / b`` for ``b != 0``.

    ``a / inf`` and ``inf / b`` are limits, used as they are; ``inf / inf``
    counts as 0, which the other end quotients of the hull make harmless.
    """
    q = a / b
    exact = (a == 0) | np.isinf(b) | np.isinf(a)
    q = np.where(np.isnan(q), 0.0, q)
    return np.where(exact, q, down(q)), np.where(exact, q, up(q))


@quiet
def div(alo, ahi, blo, bhi):
    """Return bounds of the hull of ``{a / b : a in A, b in B, b != 0}`` (``B != [0, 0]``)."""
    alo, ahi, blo, bhi = np.broadcast_arrays(alo, ahi, blo, bhi)
    straddle = (blo <= 0) & (bhi >= 0)
    sblo, sbhi = np.where(straddle, 1.0, blo), np.where(straddle, 1.0, bhi)
    lo, hi = corner_hull(quot_bounds, alo, ahi, sblo, sbhi)
    if not straddle.any():
        return lo, hi
    # Divisor [0, d] or [c, 0] and a dividend of one sign: a ray from the quotient
    # of the dividend's end nearest 0 by the divisor's non-zero end; otherwise everything.
    apos, aneg = alo > 0, ahi < 0
    one_sided = straddle & (apos | aneg) & ((blo == 0) | (bhi == 0))
    num = np.where(aneg, ahi, alo)
    den = np.where(blo == 0, bhi, blo)
    qlo, qhi = quot_bounds(num, np.where(one_sided, den, 1.0))
    positive = apos == (den > 0)
    rlo = np.where(one_sided & positive, qlo, -_INF)
    rhi = np.where(one_sided & ~positive, qhi, _INF)
    azero = (alo == 0) & (ahi == 0)
    rlo, rhi = np.where(azero, 0.0, rlo), np.where(azero, 0.0, rhi)
    return np.where(straddle, rlo, lo), np.where(straddle, rhi, hi)


def pow_nonneg(mlo, mhi, k: int, prod=None, maximum=np.maximum):
    """Return ``(l, h)`` with ``l <= mlo**k`` and ``h >= mhi**k`` for ``0 <= mlo``, ``k >= 1``.

    Binary powering; every product is rounded outwards and lower bounds are
    clamped at 0, so they stay valid factors for the next product. ``prod``
    and ``maximum`` default to the array kernels (the scalar path passes its own).
    """
    prod = prod or prod_bounds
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


def ipow(lo, hi, k: int):
    """Return bounds of ``[lo, hi] ** k`` for an integer ``k`` (``0 ** 0 = 1``)."""
    if k == 0:
        return np.ones_like(lo), np.ones_like(hi)
    if k < 0:
        plo, phi = ipow(lo, hi, -k)
        if ((plo == 0) & (phi == 0)).any():
            raise DomainError(f"power {k}: the base interval is [0, 0]; bound it away from 0")
        return div(np.ones_like(plo), np.ones_like(phi), plo, phi)
    if k % 2 == 0:
        mig = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))
        mag = np.maximum(np.abs(lo), np.abs(hi))
        return pow_nonneg(mig, mag, k)
    # Odd k: monotone increasing, sign kept; |e|**k bounded once per end.
    ends = np.stack([lo, hi])
    plo, phi = pow_nonneg(np.abs(ends), np.abs(ends), k)
    neg = ends < 0
    rlo = np.where(neg[0], -phi[0], plo[0])
    rhi = np.where(neg[1], -plo[1], phi[1])
    return rlo, rhi


def rpow_corner(x, y):
    """Return bounds of ``x ** y`` for ``x >= 0`` from libm's ``pow`` (exact where it must be)."""
    r = np.power(x, y)
    exact = (x == 1) | (y == 0) | np.isinf(x) | np.isinf(y) | (x == 0)
    return np.maximum(np.where(exact, r, libm_down(r)), 0.0), np.where(exact, r, libm_up(r))


def extrema_candidates(lo, hi, offset):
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


def narrower_than_pi(lo, hi):
    """Return where ``hi - lo < pi`` is certain."""
    return sub_up(hi, lo) < PI_LO


#: Smallest normal float64. Above it, LIBM_ULPS ulps are a relative error far below 1.
_TINY = 2.0**-1022


def sign_bounds(r):
    """Return ``(pos, neg)``: where the exact value behind libm's ``r`` is certainly > 0 / < 0."""
    return r >= _TINY, r <= -_TINY


def tan_pole_possible(lo, hi):
    """Return where a pole ``pi/2 + n pi`` of tan may lie in ``[lo, hi]`` (sound: never misses one).

    Excluded by either the integer candidates or, on intervals narrower than
    pi, cos of one certain sign at both ends (no zero of cos in between).
    """
    any_pole, _, _ = extrema_candidates(lo, hi, 0.5)
    lpos, lneg = sign_bounds(np.cos(lo))
    hpos, hneg = sign_bounds(np.cos(hi))
    return any_pole & ~(narrower_than_pi(lo, hi) & ((lpos & hpos) | (lneg & hneg)))


def trig(lo, hi, f, df, offset):
    """Return bounds of ``f([lo, hi])`` for f = sin or cos, whose extrema ``(-1)**n`` lie at ``(n + offset) pi``.

    An extremum is excluded when either of two sound tests excludes it: the
    integer candidates from bounds of ``lo/pi`` and ``hi/pi``, or, on
    intervals narrower than pi (at most one extremum), the signs of the
    derivative ``df`` at both ends, which libm gives accurately even for huge
    arguments: a maximum needs ``df`` to go from + to -, a minimum from - to +.
    """
    flo, fhi = f(lo), f(hi)
    dlo, dhi = df(lo), df(hi)
    any_n, several, even = extrema_candidates(lo, hi, offset)
    narrow = narrower_than_pi(lo, hi)
    lpos, lneg = sign_bounds(dlo)
    hpos, hneg = sign_bounds(dhi)
    same_sign = (lpos & hpos) | (lneg & hneg)
    has_max = any_n & (several | even) & ~(narrow & (same_sign | (lneg & hpos)))
    has_min = any_n & (several | ~even) & ~(narrow & (same_sign | (lpos & hneg)))
    ends_lo = np.minimum(libm_down(flo), libm_down(fhi))
    ends_hi = np.maximum(libm_up(flo), libm_up(fhi))
    rlo = np.where(has_min, -1.0, np.maximum(ends_lo, -1.0))
    rhi = np.where(has_max, 1.0, np.minimum(ends_hi, 1.0))
    return rlo, rhi


def neg_sin(x):
    return -np.sin(x)


def monotone(f, lo, hi, lower=None, upper=None):
    """Return bounds of an increasing libm function on ``[lo, hi]``, clamped to its range."""
    rlo, rhi = libm_down(f(lo)), libm_up(f(hi))
    if lower is not None:
        rlo, rhi = np.maximum(rlo, lower), np.maximum(rhi, lower)
    if upper is not None:
        rlo, rhi = np.minimum(rlo, upper), np.minimum(rhi, upper)
    return rlo, rhi


def sigmoid(lo, hi):
    """Return bounds of ``1 / (1 + exp(-x))`` on ``[lo, hi]``, inside ``[0, 1]``."""
    elo, ehi = monotone(np.exp, -hi, -lo, lower=0.0)
    rlo = down(1.0 / up(1.0 + ehi))
    rhi = up(1.0 / down(1.0 + elo))
    return np.maximum(rlo, 0.0), np.minimum(rhi, 1.0)


# ---------------------------------------------------------------- conversion of Python numbers


def round_rational(v, upward: bool) -> float:
    """Return the float64 next to the rational ``v`` on the side asked for (a bound of ``v``)."""
    try:
        f = float(v)
    except OverflowError:
        f = _INF if v > 0 else -_INF
    if math.isinf(f):  # |v| > MAX
        if upward:
            return _INF if f > 0 else -MAX
        return MAX if f > 0 else -_INF
    exact = Fraction(f)
    if exact == v:
        return f
    if upward:
        return f if exact > v else float(up(f))
    return f if exact < v else float(down(f))


@quiet
def end_array(v, upward: bool) -> np.ndarray:
    """Return ``v`` as a float64 array; rationals float64 cannot hold are rounded outwards.

    Floats pass unchanged; ints beyond 2**53 and fractions, alone, in lists or
    in integer and object arrays, become the float64 bound on the side asked for.
    """
    if isinstance(v, (float, np.floating)):
        return np.asarray(v, dtype=np.float64)
    if _is_rational(v):
        return np.asarray(round_rational(v, upward), dtype=np.float64)
    arr = np.asarray(v)
    if arr.dtype.kind in "iu" and ((arr >= -(2**53)) & (arr <= 2**53)).all():
        return arr.astype(np.float64)
    if arr.dtype.kind in "iuO":
        ends = [round_rational(x, upward) if _is_rational(x) else x for x in arr.flat]
        return np.asarray(ends, dtype=np.float64).reshape(arr.shape)
    return np.asarray(arr, dtype=np.float64)


def _is_rational(x) -> bool:
    return isinstance(x, numbers.Rational) and not isinstance(x, (bool, np.bool_))


def first_bad(mask, *arrays) -> str:
    """Return a short description of the first element flagged by ``mask``."""
    idx = np.argwhere(np.asarray(mask))
    where = "" if idx.size == 0 or np.ndim(mask) == 0 else f" at index {tuple(int(i) for i in idx[0])}"
    first = tuple(idx[0]) if np.ndim(mask) else ()
    vals = ", ".join(repr(float(np.broadcast_to(a, np.shape(mask))[first])) for a in arrays)
    return f"[{vals}]{where}"


# ---------------------------------------------------------------- the same kernels on Python floats

_next = math.nextafter


def add_s(alo, ahi, blo, bhi):
    slo, shi = alo + blo, ahi + bhi
    elo, ehi = two_sum_err(alo, blo, slo), two_sum_err(ahi, bhi, shi)
    return (slo if elo >= 0 else _next(slo, -_INF)), (shi if ehi <= 0 else _next(shi, _INF))


def prod_s(a, b):
    if a == 0 or b == 0:
        return 0.0, 0.0
    p = a * b
    return _next(p, -_INF), _next(p, _INF)


def quot_s(a, b):
    if a == 0 or math.isinf(a) or math.isinf(b):
        q = a / b if not (math.isinf(a) and math.isinf(b)) else 0.0
        return q, q
    q = a / b
    return _next(q, -_INF), _next(q, _INF)


def div_s(alo, ahi, blo, bhi):
    """Return bounds of ``[alo, ahi] / [blo, bhi]`` for a divisor without 0 (see ``div``)."""
    l1, h1 = quot_s(alo, blo)
    l2, h2 = quot_s(alo, bhi)
    l3, h3 = quot_s(ahi, blo)
    l4, h4 = quot_s(ahi, bhi)
    return min(l1, l2, l3, l4), max(h1, h2, h3, h4)


def ipow_s(lo, hi, k: int):
    """Return bounds of ``[lo, hi] ** k`` for ``k >= 1`` (see ``ipow``)."""
    if k % 2 == 0:
        mig = 0.0 if lo <= 0 <= hi else min(abs(lo), abs(hi))
        return pow_nonneg(mig, max(abs(lo), abs(hi)), k, prod_s, max)
    llo, lhi = pow_nonneg(abs(lo), abs(lo), k, prod_s, max)
    hlo, hhi = pow_nonneg(abs(hi), abs(hi), k, prod_s, max)
    return (-lhi if lo < 0 else llo), (-hlo if hi < 0 else hhi)
