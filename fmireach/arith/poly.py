"""Dense multivariate polynomials on [-1, 1]^n truncated at a total degree.

A polynomial in ``n`` variables of degree at most ``d`` is a float64 array of
coefficients, one per monomial, in graded order: degree 0, then the ``n``
monomials of degree 1 (``x_0 .. x_{n-1}``), then degree 2, and so on; inside
one degree the exponent vectors descend lexicographically (``x_0^2, x_0 x_1,
..., x_1^2, ...``). Graded order makes truncation to a lower degree a prefix of
the array and keeps each homogeneous part contiguous.

The kernels here work on raw coefficient arrays and return their floating-point
error bounds explicitly; ``taylor_model`` adds those bounds to its remainders.
Every range bound is rigorous: sums are bounded with Higham's ``gamma(n-1)``
(any summation order), products with ``nextafter``. ``MonomialTable`` holds
the precomputed index tables; ``monomial_table(n, d)`` caches one per (n, d).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache
from itertools import combinations_with_replacement
from math import comb

import numpy as np

from fmireach.arith.rounding import ETA, MAX, U, down, gamma_up, mul_up, sum_up, two_sum, up

__all__ = [
    "MonomialTable",
    "monomial_table",
    "imul",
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


@dataclass(frozen=True)
class ProductTable:
    """Pairs (i, j) of monomials with deg i + deg j <= d, grouped by the monomial k of their product.

    Pair ``p`` is ``left[p], right[p]``, its product monomial ``row[p]``, the
    pairs sorted by it (stably). ``gamma[a, b]`` bounds Higham's gamma_m for the
    largest number m of pairs landing on one monomial of degree a + b (0 where
    a + b > d, the ``dropped`` degree pairs); ``eta`` bounds the underflow floor
    of all products together.
    """

    row: np.ndarray
    left: np.ndarray
    right: np.ndarray
    gamma: np.ndarray
    dropped: np.ndarray
    eta: float


class MonomialTable:
    """Monomial tables of the polynomials in ``nvars`` variables of degree at most ``degree``."""

    def __init__(self, nvars: int, degree: int):
        if nvars < 0 or degree < 0:
            raise ValueError(f"monomial table needs nvars >= 0 and degree >= 0, got {nvars}, {degree}")
        self.nvars = nvars
        self.degree = degree
        #: ``starts[k]`` is the index of the first monomial of degree ``k``; ``starts[d+1]`` the size.
        self.starts = np.array([comb(k + nvars - 1, nvars) if k else 0 for k in range(degree + 2)])
        self.size = int(self.starts[-1])
        self.exponents = self._exponents()
        self.degrees = self.exponents.sum(axis=1)
        #: Monomials whose exponents are all even: their range over [-1, 1]^n is [0, 1] (1 for degree 0).
        self.even = np.all(self.exponents % 2 == 0, axis=1)
        for table in (self.starts, self.exponents, self.degrees, self.even):
            table.setflags(write=False)  # shared by every polynomial of this shape

    def __reduce__(self):
        # pickles name the table; unpickling fetches the cached one (tables are large)
        return monomial_table, (self.nvars, self.degree)

    def _exponents(self) -> np.ndarray:
        # combinations with replacement of the variable indices come out in exactly the
        # descending lexicographic order of the exponent vectors they count
        out = np.zeros((self.size, self.nvars), dtype=np.int64)
        row = 0
        for k in range(self.degree + 1):
            for combo in combinations_with_replacement(range(self.nvars), k):
                for v in combo:
                    out[row, v] += 1
                row += 1
        return out

    def index(self, exponents) -> np.ndarray:
        """Return the positions of the monomials with the given exponent rows (exact; shape (N,))."""
        e = np.atleast_2d(np.asarray(exponents, dtype=np.int64))
        n = self.nvars
        k = e.sum(axis=1)
        if e.shape[1] != n or (k.size and (k.max() > self.degree or e.min() < 0)):
            raise ValueError(f"index: exponent rows must have {n} non-negative entries summing to at most "
                             f"{self.degree}")
        binom = self._binomials
        rank = binom[k - 1 + n, n] if n else np.zeros(len(e), dtype=np.int64)
        rank = np.where(k == 0, 0, rank)
        rest = k.copy()
        for i in range(n - 1):
            q = n - i - 1
            m = rest - e[:, i]
            rank = rank + np.where(m > 0, binom[np.maximum(m - 1 + q, 0), q], 0)
            rest = m
        return rank

    @cached_property
    def _binomials(self) -> np.ndarray:
        top = self.degree + self.nvars + 1
        table = np.zeros((top + 1, self.nvars + 1), dtype=np.int64)
        for a in range(top + 1):
            for b in range(min(a, self.nvars) + 1):
                table[a, b] = comb(a, b)
        return table

    def block(self, k: int) -> slice:
        """Return the slice of the monomials of degree ``k``."""
        return slice(int(self.starts[k]), int(self.starts[k + 1]))

    @cached_property
    def product(self) -> ProductTable:
        """Return the table of monomial pairs whose degrees sum to at most d (see ``ProductTable``)."""
        d, starts = self.degree, self.starts
        ii, jj, kk = [], [], []
        for a in range(d + 1):
            ia = np.arange(starts[a], starts[a + 1])
            for b in range(d - a + 1):
                jb = np.arange(starts[b], starts[b + 1])
                ii.append(np.repeat(ia, len(jb)))
                jj.append(np.tile(jb, len(ia)))
                # one block pair at a time keeps the exponent sums small in memory
                kk.append(self.index(self.exponents[ii[-1]] + self.exponents[jj[-1]]))
        i, j, k = np.concatenate(ii), np.concatenate(jj), np.concatenate(kk)
        order = np.argsort(k, kind="stable")
        mult = np.bincount(k, minlength=self.size)
        mmax = np.array([mult[self.block(s)].max(initial=1) for s in range(d + 1)])
        deg_sum = np.add.outer(np.arange(d + 1), np.arange(d + 1))
        kept = deg_sum <= d
        gamma = np.where(kept, gamma_up(mmax)[np.minimum(deg_sum, d)], 0.0)
        return ProductTable(
            row=k[order], left=i[order], right=j[order], gamma=gamma, dropped=~kept,
            eta=float(up(len(k) * ETA)))

    @cached_property
    def squares(self) -> np.ndarray:
        """Return the indices of x_0^2 .. x_{n-1}^2 (degree >= 2)."""
        return self.index(2 * np.eye(self.nvars, dtype=np.int64))

    @cached_property
    def block_heads(self) -> np.ndarray:
        """Return the first index of each degree block (clipped into the array for empty blocks)."""
        return np.minimum(self.starts[:-1], self.size - 1)

    @cached_property
    def empty_blocks(self) -> np.ndarray:
        """Return, per degree, whether its block is empty (degrees >= 1 without variables)."""
        return np.diff(self.starts) == 0

    @cached_property
    def single_blocks(self) -> np.ndarray:
        """Return, per degree, whether its block holds one monomial."""
        return np.diff(self.starts) <= 1

    @cached_property
    def block_factors(self) -> np.ndarray:
        """Return per degree block ``1 + 2 gamma(len - 1)`` rounded up: fl-sum times it bounds a non-negative sum."""
        return up(1.0 + 2.0 * gamma_up(np.maximum(np.diff(self.starts) - 1, 0)))

    @cached_property
    def chain(self):
        """Return ``(parent, var)``: monomial k >= 1 is monomial ``parent[k]`` (one degree lower) times x_var[k]."""
        if self.nvars == 0:
            return np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64)
        var = np.argmax(self.exponents > 0, axis=1)
        e = self.exponents.copy()
        e[np.arange(self.size), var] -= 1
        parent = np.where(self.degrees > 0, self.index(np.maximum(e, 0)), 0)
        return parent, var

    def raised(self, var: int) -> np.ndarray:
        """Return, per monomial, the index of itself times ``x_var`` (-1 where the degree exceeds d)."""
        return self._shifted(var, 1)

    def lowered(self, var: int) -> np.ndarray:
        """Return, per monomial, the index of itself divided by ``x_var`` (-1 where ``x_var`` is absent)."""
        return self._shifted(var, -1)

    def without(self, var: int) -> np.ndarray:
        """Return, per monomial, the index of the monomial with the exponent of ``x_var`` set to 0."""
        return self._shifted(var, None)

    @lru_cache(maxsize=None)  # noqa: B019 - tables live as long as the module cache anyway
    def _shifted(self, var: int, by: int | None) -> np.ndarray:
        """Return the (cached, read-only) index map of x_var's exponent shifted by ``by`` (None: set to 0)."""
        e = self.exponents.copy()
        if by is None:
            e[:, var] = 0
        else:
            e[:, var] += by
        ok = (e[:, var] >= 0) & (e.sum(axis=1) <= self.degree)
        out = np.full(self.size, -1, dtype=np.int64)
        out[ok] = self.index(e[ok])
        out.setflags(write=False)
        return out


@lru_cache(maxsize=64)
def monomial_table(nvars: int, degree: int) -> MonomialTable:
    """Return the (cached) monomial table for ``nvars`` variables and total degree ``degree``."""
    return MonomialTable(nvars, degree)


def imul(alo, ahi, blo, bhi):
    """Return ``(lo, hi)`` enclosing the products of intervals [alo, ahi] * [blo, bhi] (elementwise).

    A zero end times an infinite one counts as 0: the intervals hold reals, never
    infinity. Products with a zero factor are exact; the others step one ulp outwards.
    """
    los, his = [], []
    for a, b in ((alo, blo), (alo, bhi), (ahi, blo), (ahi, bhi)):
        with np.errstate(invalid="ignore", over="ignore", under="ignore"):
            p = a * b
        zero = (a == 0) | (b == 0)
        los.append(np.where(zero, 0.0, down(p)))
        his.append(np.where(zero, 0.0, up(p)))
    return (np.minimum(np.minimum(los[0], los[1]), np.minimum(los[2], los[3])),
            np.maximum(np.maximum(his[0], his[1]), np.maximum(his[2], his[3])))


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


def _block_sums_up(x, table: MonomialTable):
    """Return upper bounds of the sums of the non-negative ``x`` over the degree blocks (last axis)."""
    sums = np.add.reduceat(x, table.block_heads, axis=-1)
    if table.empty_blocks.any():  # no variables: only the constant block holds a monomial
        sums = np.where(table.empty_blocks, 0.0, sums)
    with np.errstate(over="ignore"):
        bound = up(sums * table.block_factors)
    # a zero sum or a one-term block is exact
    return np.where((sums == 0) | table.single_blocks, sums, bound)


def homogeneous_bounds(coeffs, table: MonomialTable):
    """Return ``(lo, hi)`` of shape (d+1,): ranges over [-1, 1]^n of each homogeneous part.

    Returns R_k such that {p_k(x) : x in [-1,1]^n} ⊆ R_k; monomials with only even
    exponents range over [0, 1], the others over [-1, 1].
    """
    _, lo, hi = _block_profile(np.asarray(coeffs, dtype=np.float64)[None, :], table)
    return lo[0], hi[0]


def _block_profile(cs, table: MonomialTable):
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


def range_bound(coeffs, table: MonomialTable):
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
    if table.degree >= 2 and n:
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


def box_bounds(coeffs, table: MonomialTable, lo, hi):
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


def _box_bounds_chunk(c, table: MonomialTable, lo, hi):
    plo, phi = power_bounds(lo, hi, table.degree)
    mlo = np.ones((len(lo), table.size))
    mhi = np.ones((len(lo), table.size))
    for v in range(table.nvars):
        e = table.exponents[:, v]
        if e.any():
            mlo, mhi = imul(mlo, mhi, plo[:, v, e], phi[:, v, e])
    tlo, thi = imul(c, c, mlo, mhi)
    return sum_bounds(tlo, axis=1)[0], sum_bounds(thi, axis=1)[1]


def point_bounds(coeffs, table: MonomialTable, x):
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
    m_count, d = table.size, table.degree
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


def mul(a, b, table: MonomialTable):
    """Return ``(c, err, tlo, thi, (alo, ahi), (blo, bhi))``: truncated product of two coefficient arrays.

    ``c`` is the float product of the terms of degree <= d; the exact product of the
    kept terms differs from ``c`` by at most ``err`` over [-1,1]^n; the dropped terms
    (degrees summing above d) range within [tlo, thi], bounded by products of the
    homogeneous parts' ranges; [alo, ahi] ⊇ a([-1, 1]^n) and [blo, bhi] ⊇ b([-1, 1]^n).
    """
    pt = table.product
    # bincount adds each coefficient's products one after the other, in table order, from +0
    c = np.bincount(pt.row, weights=b[pt.right] * a[pt.left], minlength=table.size)
    (sa, sb), (alo, blo), (ahi, bhi) = _block_profile(np.stack([a, b]), table)
    # coefficient k of degree s is a sum of at most m_s products: Higham gives
    # |error| <= gamma_{m_s} sum |a_i b_j| + m_s ETA, and the pairs of degree blocks
    # (p, q) with p + q = s contribute exactly sa_p * sb_q to that sum.
    with np.errstate(over="ignore"):
        err = up(sum_up(mul_up(mul_up(sa[:, None], sb[None, :]), pt.gamma)) + pt.eta)
    plo, phi = imul(alo[:, None], ahi[:, None], blo[None, :], bhi[None, :])
    # one vectorised bounded sum per end: the two ranges and the dropped products
    d1, nd = table.degree + 1, int(pt.dropped.sum())
    rows = np.zeros((6, max(d1, nd)))
    rows[:4, :d1] = alo, ahi, blo, bhi
    rows[4, :nd], rows[5, :nd] = plo[pt.dropped], phi[pt.dropped]
    lo, hi = sum_bounds(rows, axis=1)
    return c, err, lo[4], hi[5], (lo[0], hi[1]), (lo[2], hi[3])
