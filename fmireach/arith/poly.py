"""Bounds of dense multivariate polynomials on [-1, 1]^n, in the graded order of ``fmireach.arith.basis``.

The kernels here work on raw coefficient arrays and return their floating-point
error bounds explicitly; ``tmarray`` adds those bounds to its remainders.
Every range bound is rigorous: sums are bounded with Higham's ``gamma(n-1)``
(any summation order), products with ``nextafter``.
"""

from __future__ import annotations

import math

import numpy as np

from fmireach.arith._interval_kernels import imul
from fmireach.arith.basis import Basis
from fmireach.arith.rounding import ETA, MAX, U, down, gamma_up, mul_up, sum_up, two_sum, up

__all__ = [
    "sum_bounds",
    "homogeneous_bounds",
    "range_bound",
    "fsum_bounds",
    "nonneg_sum_up",
    "box_bounds",
    "point_bounds",
    "power_bounds",
    "mul",
    "rounding_bound",
]


def sum_bounds(x, axis=None):
    """Return ``(lo, hi)`` enclosing the exact sum of the float array ``x`` (any summation order).

    A sum of at most one non-zero term is exact; otherwise Higham's bound
    ``gamma(m - 1) sum |x_i|`` with ``m`` the number of non-zero terms applies.
    """
    x = np.asarray(x, dtype=np.float64)
    m = np.count_nonzero(x, axis=axis)
    with np.errstate(invalid="ignore", over="ignore"):
        s = np.sum(x, axis=axis)
        err = up(gamma_up(np.maximum(m - 1, 1)) * sum_up(np.abs(x), axis=axis))
        lo, hi = down(s - err), up(s + err)
    # an overflowed sum (inf - inf) bounds nothing: widen to the whole line
    lo, hi = np.where(np.isnan(lo), -np.inf, lo), np.where(np.isnan(hi), np.inf, hi)
    return np.where(m <= 1, s, lo), np.where(m <= 1, s, hi)


def _block_sums_up(x, table: Basis):
    """Return upper bounds of the sums of the non-negative ``x`` over the degree blocks (last axis)."""
    sums = np.add.reduceat(x, table.block_heads, axis=-1)
    if table.empty_blocks.any():  # no variables: only the constant block holds a monomial
        sums = np.where(table.empty_blocks, 0.0, sums)
    with np.errstate(over="ignore"):
        bound = up(sums * table.block_factors)
    # a zero sum or a one-term block is exact
    return np.where((sums == 0) | table.single_blocks, sums, bound)


def homogeneous_bounds(coeffs, table: Basis):
    """Return ``(lo, hi)`` of shape (d+1,): ranges over [-1, 1]^n of each homogeneous part.

    Returns R_k such that {p_k(x) : x in [-1,1]^n} ⊆ R_k; monomials with only even
    exponents range over [0, 1], the others over [-1, 1].
    """
    _, lo, hi = _block_profile(np.asarray(coeffs, dtype=np.float64)[None, :], table)
    return lo[0], hi[0]


def _block_profile(cs, table: Basis):
    """Return ``(abs_sums, lo, hi)``, each (k, d+1), for the k coefficient rows ``cs``.

    Per degree block: an upper bound of sum |c|, and the homogeneous part's range
    as in ``homogeneous_bounds``; all in one reduction.
    """
    pos, neg = _signed_parts(cs, table.even)
    k = len(cs)
    sums = _block_sums_up(np.concatenate([np.abs(cs), pos, neg]), table)
    lo, hi = -sums[2 * k:], sums[k:2 * k]
    lo[:, 0] = hi[:, 0] = cs[:, 0]
    return sums[:k], lo, hi


def _signed_parts(c, even):
    """Return ``(pos, neg)``: per monomial, max and -min of c_k x^a over [-1, 1]^n (x^a of degree >= 1)."""
    ac = np.abs(c)
    pos = np.where(even, np.maximum(c, 0.0), ac)
    neg = np.where(even, np.maximum(-c, 0.0), ac)
    return pos, neg


def range_bound(coeffs, table: Basis):
    """Return ``(lo, hi)`` such that {p(x) : x in [-1,1]^n} ⊆ [lo, hi].

    Each variable's own terms a x_i + b x_i^2 are bounded by their exact range
    (ends and vertex, rounded outwards); every other monomial by the sign rule
    (x^a ∈ [0, 1] for even exponents, [-1, 1] otherwise), so x^2 gives [0, 1].
    """
    c = np.asarray(coeffs, dtype=np.float64)
    n = table.nvars
    rest = c.copy()
    rest[0] = 0.0
    lows, highs = [float(c[0])], [float(c[0])]
    if table.order >= 2 and n:
        squares = table.squares
        qlo, qhi = _quadratic_ranges(c[1:n + 1], c[squares])
        lows.extend(qlo)
        highs.extend(qhi)
        rest[1:n + 1] = 0.0
        rest[squares] = 0.0
    pos, neg = _signed_parts(rest, table.even)
    lows.append(-float(nonneg_sum_up(neg)))
    highs.append(float(nonneg_sum_up(pos)))
    return fsum_bounds(lows)[0], fsum_bounds(highs)[1]


def _quadratic_range(a: float, b: float):
    """Return ``(lo, hi)`` enclosing {a x + b x^2 : x ∈ [-1, 1]} (exact where the floats allow)."""
    lo1, hi1 = fsum_bounds([b, a])
    lo2, hi2 = fsum_bounds([b, -a])
    lo, hi = min(lo1, lo2), max(hi1, hi2)
    # the vertex -a^2 / (4b) at x = -a / (2b) lies inside when |a| <= 2|b|; 4b is exact
    if b != 0 and abs(a) <= 2.0 * abs(b) and a != 0:
        a2 = _next_up(a * a)
        vertex = _next_up(a2 / (4.0 * abs(b))) if math.isfinite(a2) else math.inf
        if b > 0:
            lo = min(lo, -vertex)
        else:
            hi = max(hi, vertex)
    elif b != 0 and a == 0:
        lo, hi = min(lo, 0.0), max(hi, 0.0)
    return lo, hi


def _quadratic_ranges(a, b):
    """Return lists ``(lo, hi)``: ``_quadratic_range`` of every pair ``(a[i], b[i])``, the same floats.

    Vectorised when every term and pairwise sum is finite: then the sum of two
    floats rounded by ``fsum`` is ``fl(a + b)`` (a zero as +0.0, as fsum gives
    it) and TwoSum's exact error has the sign of fsum's residual.
    """
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        ends = [_pair_sum_bounds(b, a), _pair_sum_bounds(b, -a)]
        if not all(np.all(np.isfinite(e)) for pair in ends for e in pair):
            pairs = [_quadratic_range(x, y) for x, y in zip(a.tolist(), b.tolist())]
            return [p[0] for p in pairs], [p[1] for p in pairs]
        lo, hi = np.minimum(ends[0][0], ends[1][0]), np.maximum(ends[0][1], ends[1][1])
        abs_b = np.abs(b)
        inside = (b != 0) & (np.abs(a) <= 2.0 * abs_b) & (a != 0)
        a2 = up(a * a)
        vertex = np.where(np.isfinite(a2), up(a2 / (4.0 * abs_b)), math.inf)
        lo = np.where(inside & (b > 0), np.minimum(lo, -vertex), lo)
        hi = np.where(inside & (b < 0), np.maximum(hi, vertex), hi)
        flat = (b != 0) & (a == 0)
        lo = np.where(flat, np.minimum(lo, 0.0), lo)
        hi = np.where(flat, np.maximum(hi, 0.0), hi)
    return lo.tolist(), hi.tolist()


def _pair_sum_bounds(x, y):
    """Return arrays ``(lo, hi)``: ``fsum_bounds([x[i], y[i]])`` for every i where ``fl(x + y)`` is finite."""
    s, e = two_sum(x, y)
    s = s + 0.0
    return np.where(e < 0, down(s), s), np.where(e > 0, up(s), s)


def _next_up(x: float) -> float:
    return math.nextafter(x, math.inf)


def fsum_bounds(values):
    """Return ``(lo, hi)`` enclosing the exact sum of the floats ``values``: at most one ulp apart.

    ``math.fsum`` rounds the exact sum once; the fsum of the values and the
    negated result is the rounded residual, whose sign says on which side the
    exact sum lies (zero: exact).
    """
    vals = [float(v) for v in values]
    try:
        if not all(math.isfinite(v) for v in vals):
            raise OverflowError
        r = math.fsum(vals)
        residual = math.fsum(vals + [-r])
    except OverflowError:  # infinite terms, or an intermediate sum beyond float64: Higham's bound
        lo, hi = sum_bounds(np.array(vals))
        return float(lo), float(hi)
    if math.isinf(r):
        return (MAX, math.inf) if r > 0 else (-math.inf, -MAX)
    lo = r if residual >= 0 else math.nextafter(r, -math.inf)
    hi = r if residual <= 0 else math.nextafter(r, math.inf)
    return lo, hi


def nonneg_sum_up(x):
    """Return an upper bound of the exact sum of the non-negative ``x`` (exact for at most one non-zero)."""
    s = np.sum(x)
    m = np.count_nonzero(x)
    if m <= 1:
        return s
    with np.errstate(over="ignore"):
        return up(s * up(1.0 + 2.0 * gamma_up(m - 1)))


def _mul_nonneg(a, b, step):
    """Return ``step(a * b)`` for non-negative a, b, but the exact product where it is exact.

    Exact cases: a zero factor, or a power-of-two factor with a normal product.
    Lower bounds are clamped at 0 (the factors are non-negative).
    """
    p = a * b
    exact = (a == 0) | (b == 0) | (((np.frexp(a)[0] == 0.5) | (np.frexp(b)[0] == 0.5)) & (p >= 2.0**-1022))
    return np.maximum(np.where(exact, p, step(p)), 0.0)


def power_bounds(lo, hi, degree: int):
    """Return ``(plo, phi)`` of shape lo.shape + (degree+1,): enclosures of [lo, hi]^e for e = 0..degree.

    Even powers are non-negative and exact at the tight ends (x^2 over [-1, 1] is [0, 1]).
    Returns P_e such that {x^e : lo <= x <= hi} ⊆ P_e.
    """
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    alo, ahi = np.abs(lo), np.abs(hi)
    big, small = np.maximum(alo, ahi), np.minimum(alo, ahi)
    small = np.where((lo <= 0) & (hi >= 0), 0.0, small)
    shape = lo.shape + (degree + 1,)
    pw = {name: np.ones(shape) for name in ("lo_dn", "lo_up", "hi_dn", "hi_up", "big_up", "small_dn")}
    for e in range(1, degree + 1):
        pw["lo_dn"][..., e] = _mul_nonneg(pw["lo_dn"][..., e - 1], alo, down)
        pw["lo_up"][..., e] = _mul_nonneg(pw["lo_up"][..., e - 1], alo, up)
        pw["hi_dn"][..., e] = _mul_nonneg(pw["hi_dn"][..., e - 1], ahi, down)
        pw["hi_up"][..., e] = _mul_nonneg(pw["hi_up"][..., e - 1], ahi, up)
        pw["big_up"][..., e] = _mul_nonneg(pw["big_up"][..., e - 1], big, up)
        pw["small_dn"][..., e] = _mul_nonneg(pw["small_dn"][..., e - 1], small, down)
    odd = (np.arange(degree + 1) % 2 == 1)
    neg_lo, neg_hi = (lo < 0)[..., None], (hi < 0)[..., None]
    odd_lo = np.where(neg_lo, -pw["lo_up"], pw["lo_dn"])
    odd_hi = np.where(neg_hi, -pw["hi_dn"], pw["hi_up"])
    plo = np.where(odd, odd_lo, pw["small_dn"])
    phi = np.where(odd, odd_hi, pw["big_up"])
    return plo, phi


def box_bounds(coeffs, table: Basis, lo, hi):
    """Return ``(lo, hi)`` of shape (N,) such that p([lo_r, hi_r]) ⊆ [lo_r, hi_r] for each box row r.

    ``lo`` and ``hi`` have shape (N, n): one sub-box of the domain per row (points when lo = hi).
    Monomials are bounded as products of per-variable power enclosures; rows are
    processed in chunks so that memory stays bounded for many points.
    """
    lo = np.atleast_2d(np.asarray(lo, dtype=np.float64))
    hi = np.atleast_2d(np.asarray(hi, dtype=np.float64))
    c = np.asarray(coeffs, dtype=np.float64)
    chunk = max(1, _BOX_CHUNK_ELEMENTS // table.size)
    out_lo, out_hi = np.empty(len(lo)), np.empty(len(lo))
    for start in range(0, len(lo), chunk):
        rows = slice(start, start + chunk)
        out_lo[rows], out_hi[rows] = _box_bounds_chunk(c, table, lo[rows], hi[rows])
    return out_lo, out_hi


#: Monomial enclosures held at once by ``box_bounds`` (rows times monomials).
_BOX_CHUNK_ELEMENTS = 1 << 18


def _box_bounds_chunk(c, table: Basis, lo, hi):
    plo, phi = power_bounds(lo, hi, table.order)
    mlo = np.ones((len(lo), table.size))
    mhi = np.ones((len(lo), table.size))
    for v in range(table.nvars):
        e = table.exponents[:, v]
        if e.any():
            mlo, mhi = imul(mlo, mhi, plo[:, v, e], phi[:, v, e])
    tlo, thi = imul(c, c, mlo, mhi)
    return sum_bounds(tlo, axis=1)[0], sum_bounds(thi, axis=1)[1]


def point_bounds(coeffs, table: Basis, x):
    """Return ``(lo, hi)`` of shape (N,) with p(x_r) ∈ [lo_r, hi_r] for the points x of shape (N, n) in [-1, 1]^n.

    Monomials are float products along ``table.chain`` (degree g: g - 1 roundings),
    p is one matrix-vector product. Error bound (Higham §3.1, |x_v| <= 1): a
    monomial errs by at most 2 gamma_d |m̂| + 2 d ETA, the dot product by
    gamma_M sum |c_k m̂_k| + M ETA, with M monomials and degree d.
    """
    x = np.atleast_2d(np.asarray(x, dtype=np.float64))
    c = np.asarray(coeffs, dtype=np.float64)
    parent, var = table.chain
    out_lo, out_hi = np.empty(len(x)), np.empty(len(x))
    m_count, d = table.size, table.order
    factor = up(up(gamma_up(m_count) + up(2.0 * gamma_up(max(d, 1)))) * up(1.0 + 2.0 * gamma_up(m_count)))
    floor = up(up(m_count * ETA) + up(2.0 * d * ETA * up(nonneg_sum_up(np.abs(c)))))
    chunk = max(1, _BOX_CHUNK_ELEMENTS // table.size)
    for start in range(0, len(x), chunk):
        pts = x[start:start + chunk]
        mono = np.ones((len(pts), table.size))
        with np.errstate(under="ignore", over="ignore", invalid="ignore"):
            for k in range(1, d + 1):
                block = table.block(k)
                mono[:, block] = mono[:, parent[block]] * pts[:, var[block]]
            value = mono @ c
            size = np.abs(mono) @ np.abs(c)
            err = up(up(factor * up(size + m_count * ETA)) + floor)
            lo, hi = down(value - err), up(value + err)
        # an overflowed value (inf - inf) bounds nothing
        out_lo[start:start + chunk] = np.where(np.isnan(lo), -np.inf, lo)
        out_hi[start:start + chunk] = np.where(np.isnan(hi), np.inf, hi)
    return out_lo, out_hi


def rounding_bound(values):
    """Return an upper bound of the total rounding error of ``values``, each the result of one float operation.

    One correctly rounded operation on exact inputs errs by at most ``u |fl(x)|``
    (normal range) or ``ETA / 2`` (subnormal range); over [-1, 1]^n every monomial
    is at most 1 in absolute value, so the polynomial errs by at most the sum.
    """
    v = np.asarray(values, dtype=np.float64)
    if v.size == 0:
        return 0.0
    return up(up(U * sum_up(np.abs(v))) + v.size * ETA)


def mul(a, b, table: Basis):
    """Return ``(c, err, tlo, thi, (alo, ahi), (blo, bhi))``: truncated product of two coefficient arrays.

    ``c`` is the float product of the terms of degree <= d; the exact product of the
    kept terms differs from ``c`` by at most ``err`` over [-1,1]^n; the dropped terms
    (degrees summing above d) range within [tlo, thi], bounded by products of the
    homogeneous parts' ranges; [alo, ahi] ⊇ a([-1, 1]^n) and [blo, bhi] ⊇ b([-1, 1]^n).
    """
    left, right, row = table.pairs
    # bincount adds each coefficient's products one after the other, in increasing ``left``, from +0
    c = np.bincount(row, weights=b[right] * a[left], minlength=table.size)
    (sa, sb), (alo, blo), (ahi, bhi) = _block_profile(np.stack([a, b]), table)
    # coefficient k of degree s is a sum of at most m_s products: Higham gives
    # |error| <= gamma_{m_s} sum |a_i b_j| + m_s ETA, and the pairs of degree blocks
    # (p, q) with p + q = s contribute exactly sa_p * sb_q to that sum.
    with np.errstate(over="ignore"):
        err = up(sum_up(mul_up(mul_up(sa[:, None], sb[None, :]), table.conv_gamma(1, True))) + table.eta)
    plo, phi = imul(alo[:, None], ahi[:, None], blo[None, :], bhi[None, :])
    # one vectorised bounded sum per end: the two ranges and the dropped products
    dropped = table.dropped > 0
    d1, nd = table.order + 1, int(dropped.sum())
    rows = np.zeros((6, max(d1, nd)))
    rows[:4, :d1] = alo, ahi, blo, bhi
    rows[4, :nd], rows[5, :nd] = plo[dropped], phi[dropped]
    lo, hi = sum_bounds(rows, axis=1)
    return c, err, lo[4], hi[5], (lo[0], hi[1]), (lo[2], hi[3])
