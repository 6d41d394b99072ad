"""The monomial basis of every polynomial and Taylor model: one graded order, defined here once.

A polynomial in ``n`` variables of degree at most ``d`` is a float64 array of
coefficients, one per monomial, in graded order: degree 0, then the ``n``
monomials of degree 1 (``x_0 .. x_{n-1}``), then degree 2, and so on; inside
one degree the exponent vectors descend lexicographically (``x_0^2, x_0 x_1,
..., x_1^2, ...``), the order in which ``combinations_with_replacement`` counts
the variable multisets. Graded order makes truncation to a lower degree a
prefix of the array and keeps each homogeneous part contiguous.

A basis may carry ``extra`` linear-only variables after the plain ones (the
integrator's remainder coordinates, ``fmireach.ode.integrator``): they weigh
``order - 1`` (``order`` when ``order < 3``), and the basis holds each of them
alone and, from order 3, times one plain variable; any other product with them
is dropped into the remainder. The first ``plain`` monomials are exactly those
of ``basis(nvars, order)``, then come ``rho_j``, then ``rho_j x_i``.
"""

from __future__ import annotations

from functools import cached_property, lru_cache
from itertools import combinations_with_replacement
from math import comb

import numpy as np

from fmireach.arith.rounding import ETA, gamma_up, up

__all__ = ["Basis", "basis"]


class Basis:
    """The monomials of total degree at most ``order`` in ``nvars`` variables, then those of ``extra`` more.

    ``exponents[k]`` is the exponent row of monomial ``k`` (``nvars + extra``
    entries), ``degrees[k]`` its (weighted) degree; ``size`` (= ``ncoef``) the
    number of monomials. Tables are read-only and shared by every polynomial
    of this basis.
    """

    def __init__(self, nvars: int, order: int, extra: int = 0):
        if nvars < 0 or order < 0 or extra < 0:
            raise ValueError(f"monomial basis needs nvars, order, extra >= 0, got {nvars}, {order}, {extra}")
        self.nvars, self.order, self.extra = nvars, order, extra
        #: ``starts[k]`` is the index of the first plain monomial of degree ``k``; ``starts[order+1]`` their number.
        self.starts = np.array([comb(k + nvars - 1, nvars) if k else 0 for k in range(order + 2)])
        self.plain = int(self.starts[-1])
        rows, degrees = self._plain_rows(), [k for k in range(order + 1) for _ in range(*self._span(k))]
        width = nvars + extra
        weight = order - 1 if order >= 3 else order
        for v in range(extra):
            e = [0] * width
            e[nvars + v] = 1
            rows.append(e)
            degrees.append(weight)
        if weight < order:
            for v in range(extra):
                for i in range(nvars):
                    e = [0] * width
                    e[nvars + v] = 1
                    e[i] = 1
                    rows.append(e)
                    degrees.append(order)
        self.exponents = np.array(rows, dtype=np.int64).reshape(len(rows), width)
        self.size = self.ncoef = len(rows)
        self.degrees = np.array(degrees, dtype=np.int64)
        #: Monomials whose exponents are all even: their range over [-1, 1]^n is [0, 1] (1 for degree 0).
        self.even = np.all(self.exponents % 2 == 0, axis=1)
        #: ``groups[i, d]``: whether monomial ``i`` has weighted degree ``d``.
        self.groups = (self.degrees[:, None] == np.arange(order + 1)[None, :]).astype(np.float64)
        d = np.arange(order + 1)
        #: ``dropped[d, e]``: whether a product of degrees ``d`` and ``e`` falls outside the basis.
        self.dropped = ((d[:, None] + d[None, :]) > order).astype(np.float64)
        for table in (self.starts, self.exponents, self.degrees, self.even, self.groups, self.dropped):
            table.setflags(write=False)
        self._gammas: dict[int, float] = {}

    def _span(self, k: int) -> tuple[int, int]:
        return int(self.starts[k]), int(self.starts[k + 1])

    def _plain_rows(self) -> list[list[int]]:
        rows = []
        for k in range(self.order + 1):
            for combo in combinations_with_replacement(range(self.nvars), k):
                e = [0] * (self.nvars + self.extra)
                for v in combo:
                    e[v] += 1
                rows.append(e)
        return rows

    def __reduce__(self):
        # pickles name the basis; unpickling fetches the cached one (tables are large)
        return basis, (self.nvars, self.order, self.extra)

    def __repr__(self) -> str:
        return f"basis(nvars={self.nvars}, order={self.order}, extra={self.extra})"

    # ---------------------------------------------------------------- the plain monomials

    def index(self, exponents) -> np.ndarray:
        """Return the positions of the plain monomials with the given exponent rows (exact; shape (N,))."""
        e = np.atleast_2d(np.asarray(exponents, dtype=np.int64))
        n = self.nvars
        k = e.sum(axis=1)
        if e.shape[1] != n or (k.size and (k.max() > self.order or e.min() < 0)):
            raise ValueError(f"index: exponent rows must have {n} non-negative entries summing to at most "
                             f"{self.order}")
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
        top = self.order + self.nvars + 1
        table = np.zeros((top + 1, self.nvars + 1), dtype=np.int64)
        for a in range(top + 1):
            for b in range(min(a, self.nvars) + 1):
                table[a, b] = comb(a, b)
        return table

    def block(self, k: int) -> slice:
        """Return the slice of the plain monomials of degree ``k``."""
        return slice(*self._span(k))

    @cached_property
    def squares(self) -> np.ndarray:
        """Return the indices of x_0^2 .. x_{n-1}^2 (order >= 2)."""
        return self.index(2 * np.eye(self.nvars, dtype=np.int64))

    @cached_property
    def block_heads(self) -> np.ndarray:
        """Return the first index of each plain degree block (clipped into the array for empty blocks)."""
        return np.minimum(self.starts[:-1], self.plain - 1)

    @cached_property
    def empty_blocks(self) -> np.ndarray:
        """Return, per degree, whether its plain block is empty (degrees >= 1 without variables)."""
        return np.diff(self.starts) == 0

    @cached_property
    def single_blocks(self) -> np.ndarray:
        """Return, per degree, whether its plain block holds one monomial."""
        return np.diff(self.starts) <= 1

    @cached_property
    def block_factors(self) -> np.ndarray:
        """Return per degree block ``1 + 2 gamma(len - 1)`` rounded up: fl-sum times it bounds a non-negative sum."""
        return up(1.0 + 2.0 * gamma_up(np.maximum(np.diff(self.starts) - 1, 0)))

    @cached_property
    def chain(self):
        """Return ``(parent, var)``: plain monomial k >= 1 is ``parent[k]`` (one degree lower) times x_var[k]."""
        if self.nvars == 0:
            return np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64)
        e = self.exponents[: self.plain, : self.nvars]
        var = np.argmax(e > 0, axis=1)
        e = e.copy()
        e[np.arange(self.plain), var] -= 1
        parent = np.where(self.degrees[: self.plain] > 0, self.index(np.maximum(e, 0)), 0)
        return parent, var

    def raised(self, var: int) -> np.ndarray:
        """Return, per monomial, the index of itself times ``x_var`` (-1 where the degree exceeds the order)."""
        return self._shifted(var, 1)

    def lowered(self, var: int) -> np.ndarray:
        """Return, per monomial, the index of itself divided by ``x_var`` (-1 where ``x_var`` is absent)."""
        return self._shifted(var, -1)

    def without(self, var: int) -> np.ndarray:
        """Return, per monomial, the index of the monomial with the exponent of ``x_var`` set to 0."""
        return self._shifted(var, None)

    @lru_cache(maxsize=None)  # noqa: B019 - bases live as long as the module cache anyway
    def _shifted(self, var: int, by: int | None) -> np.ndarray:
        """Return the (cached, read-only) index map of x_var's exponent shifted by ``by`` (None: set to 0)."""
        if self.extra:
            raise ValueError("shifted exponents: project the remainder coordinates first")
        e = self.exponents.copy()
        if by is None:
            e[:, var] = 0
        else:
            e[:, var] += by
        ok = (e[:, var] >= 0) & (e.sum(axis=1) <= self.order)
        out = np.full(self.size, -1, dtype=np.int64)
        out[ok] = self.index(e[ok])
        out.setflags(write=False)
        return out

    # ---------------------------------------------------------------- products

    @cached_property
    def pairs(self):
        """Return ``(i, j, k)``: every pair of monomials whose product is in the basis, and that product.

        Pairs come in row-major order of ``(i, j)``, so for each target ``k``
        its pairs come in increasing ``i``: the order in which ``bincount`` adds them.
        """
        keep = (self.degrees[:, None] + self.degrees[None, :]) <= self.order
        pi, pj = (a.astype(np.int64) for a in np.nonzero(keep))
        index = {tuple(e): i for i, e in enumerate(self.exponents.tolist())}
        sums = self.exponents[pi] + self.exponents[pj]
        pk = np.array([index[tuple(s)] for s in sums.tolist()], dtype=np.int64)
        for a in (pi, pj, pk):
            a.setflags(write=False)
        return pi, pj, pk

    @cached_property
    def multiplicity(self) -> np.ndarray:
        """Return ``mult[p, q]``: the most pairs of degrees ``(p, q)``'s sum landing on one monomial (0: dropped)."""
        pi, _, pk = self.pairs
        count = np.bincount(pk, minlength=self.size)
        top = np.zeros(self.order + 1, dtype=np.int64)
        np.maximum.at(top, self.degrees[pk], count[pk])
        s = np.add.outer(np.arange(self.order + 1), np.arange(self.order + 1))
        return np.where(s <= self.order, top[np.minimum(s, self.order)], 0)

    @cached_property
    def eta(self) -> float:
        """Return an upper bound of the underflow floor of all kept products together (``ETA`` each)."""
        return float(up(len(self.pairs[0]) * ETA))

    def conv_gamma(self, m: int, exact_weights: bool) -> np.ndarray:
        """Return ``G[p, q]``: Higham's gamma of the longest rounding chain of a product of degrees ``(p, q)``.

        A kept coefficient of ``sum_j w_j a_j b_j`` (``m`` terms) adds, for
        each of its at most ``mult[p, q]`` pairs, ``m`` products over the terms
        and then the pairs from +0: each product ``w_j a_ji b_jl`` passes one
        rounding for ``w_j a_ji`` (none when every weight is exact: 1, or a
        power of two away from underflow), one for the product, ``m - 1`` and
        ``mult - 1`` additions. Zero where the degrees are dropped.
        """
        key = (m, exact_weights)
        g = self._gammas.get(key)
        if g is None:
            mult = self.multiplicity
            chain = mult + (m - 1) + (0 if exact_weights else 1)
            g = self._gammas[key] = np.where(mult > 0, gamma_up(np.maximum(chain, 1)), 0.0)
            g.setflags(write=False)
        return g


def basis(nvars: int, order: int, extra: int = 0) -> Basis:
    """Return the (cached) basis of ``nvars`` variables up to total degree ``order``, plus ``extra`` linear ones."""
    return _cached(int(nvars), int(order), int(extra))


_cached = lru_cache(maxsize=64)(Basis)
