"""Batched Taylor-model kernels over one monomial basis: the arithmetic that jets run on.

A Taylor model over ``[-1, 1]^n`` is a polynomial ``p`` of total degree at most
``q`` with float64 coefficients plus an interval remainder ``[lo, hi]``; it
stands for every function ``g`` with ``g(xi) - p(xi) in [lo, hi]`` on the box.
Here a batch of them is three arrays: coefficients ``c`` of shape
``(..., ncoef)`` and remainder ends ``lo``, ``hi`` of shape ``(...)``. With
``n = 0`` the basis has the constant monomial only and the kernels are interval
arithmetic in centred form, which is how the a-priori enclosures are computed
with the same jet code.

Soundness: every kernel returns a Taylor model that encloses the exact real
result for every enclosed argument. Coefficient rounding is bounded with
Higham's ``gamma_n`` (``|fl(sum) - sum| <= gamma_n sum |terms|``, §3.1 of his
book) plus an underflow term per product, and added to the remainder, which is
rounded outwards; monomials are bounded by 1 on the box, so a coefficient
error is a function-value error. Products drop the terms above degree ``q``
into the remainder, bounded by degree-grouped 1-norms.

The layout is dense and graded: degree 0, then degree 1 (``x_0 .. x_{n-1}``),
then degree 2 in lexicographic order of the variable multiset, and so on
(``Basis.exponents``).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from fmireach.arith._interval_kernels import imul
from fmireach.arith.basis import Basis, basis
from fmireach.arith.rounding import (ETA, U, abs_sum_up, add_down, add_up, down, gamma_up, mul_up, sub_down, sub_up,
                                     two_sum, up)
from fmireach.errors import ValidationError

__all__ = ["Basis", "basis", "imul", "isum", "constant", "affine", "bound", "add", "sub", "neg", "scale", "div_int",
           "conv", "mul", "restrict", "check_finite"]


# ------------------------------------------------------------ interval kernels


def isum(lo, hi, axis=0):
    """Return ``(lo, hi)`` enclosing the sum of intervals along ``axis``."""
    n = lo.shape[axis]
    g = gamma_up(max(n, 1))
    slo = sub_down(np.sum(lo, axis=axis), mul_up(g, abs_sum_up(lo, axis=axis)))
    shi = add_up(np.sum(hi, axis=axis), mul_up(g, abs_sum_up(hi, axis=axis)))
    return slo, shi


# U with a relative margin that covers the rounding of a float sum of fewer than 2**30 terms and of the product.
_U_SAFE = U * (1.0 + 2.0**-20)


def _err_sum(c):
    # |fl(a + b) - (a + b)| <= U |fl(a + b)| in round to nearest, and additions never underflow.
    return np.add.reduce(abs(c), axis=-1) * _U_SAFE


def _err_prod(c):
    return np.add.reduce(abs(c), axis=-1) * _U_SAFE + c.shape[-1] * ETA


def _norm_up(c):
    """Return an upper bound of the 1-norms along the last axis."""
    # a float sum of n non-negative terms is at least exact / (1 + gamma_(n-1)); 2.1 (n + 1) U covers that
    n = c.shape[-1]
    return up(np.add.reduce(abs(c), axis=-1) * (1.0 + 2.1 * (n + 1) * U))


def _widen(lo, hi, err):
    return sub_down(lo, err), add_up(hi, err)


# ------------------------------------------------------------ Taylor-model kernels


def constant(b: Basis, lo, hi):
    """Return Taylor models Z of the constants, mid as coefficient, such that ``[lo, hi]`` ⊆ Z."""
    if isinstance(lo, float) and isinstance(hi, float):  # one constant: the same operations on scalars
        mid = 0.5 * lo + 0.5 * hi
        c = np.zeros(b.ncoef)
        c[0] = mid
        rlo = 0.0 if lo == mid else sub_down(lo, mid)
        rhi = 0.0 if hi == mid else sub_up(hi, mid)
        return c, np.float64(min(rlo, 0.0)), np.float64(max(rhi, 0.0))
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    mid = 0.5 * lo + 0.5 * hi
    c = np.zeros(lo.shape + (b.ncoef,))
    c[..., 0] = mid
    rlo = np.where(lo == mid, 0.0, sub_down(lo, mid))
    rhi = np.where(hi == mid, 0.0, sub_up(hi, mid))
    return c, np.minimum(rlo, 0.0), np.maximum(rhi, 0.0)


def affine(b: Basis, lo, hi, var: int):
    """Return the Taylor model Z = ``mid + rad * x_var`` + rounding such that ``[lo, hi]`` ⊆ Z."""
    lo, hi = float(lo), float(hi)
    mid = 0.5 * lo + 0.5 * hi
    rad = 0.5 * hi - 0.5 * lo
    c = np.zeros(b.ncoef)
    c[0] = mid
    c[1 + var] = rad
    # every x in [lo, hi] is mid + rad * xi + e with xi in [-1, 1] and e in the remainder
    rlo = min(0.0, float(add_down(sub_down(lo, mid), rad)))
    rhi = max(0.0, float(sub_up(sub_up(hi, mid), rad)))
    return c, rlo, rhi


def bound(b: Basis, c, lo, hi):
    """Return ``(lo, hi)`` such that the Taylor models' ranges over the box lie in ``[lo, hi]``."""
    s = _norm_up(c[..., 1:])
    c0 = c[..., 0]
    return add_down(sub_down(c0, s), lo), add_up(add_up(c0, s), hi)


def add(c1, l1, h1, c2, l2, h2):
    """Return the sums of two batches of Taylor models (enclosure)."""
    c = c1 + c2
    return (c, *_widen(add_down(l1, l2), add_up(h1, h2), _err_sum(c)))


def sub(c1, l1, h1, c2, l2, h2):
    """Return the differences of two batches of Taylor models (enclosure)."""
    c = c1 - c2
    return (c, *_widen(sub_down(l1, h2), sub_up(h1, l2), _err_sum(c)))


def neg(c, lo, hi):
    """Return the negated Taylor models: exact."""
    return -c, -hi, -lo


def scale(c, lo, hi, sl, sh):
    """Return the Taylor models times the intervals ``[sl, sh]`` (enclosure)."""
    # plain float in midpoint-radius form; 2 gamma_(ncoef + 16) * mag bounds the rounding of these chains
    if isinstance(sl, float) and isinstance(sh, float):  # one factor: the same operations on Python floats
        m, r = 0.5 * (sl + sh), 0.5 * (sh - sl)
        cn = c * m
        abs_m, abs_s = abs(m), abs(sl) + abs(sh)
    else:
        sl = np.asarray(sl, dtype=np.float64)
        sh = np.asarray(sh, dtype=np.float64)
        m, r = 0.5 * (sl + sh), 0.5 * (sh - sl)
        cn = c * m[..., None]
        abs_m, abs_s = np.abs(m), np.abs(sl) + np.abs(sh)
    norm = np.add.reduce(abs(c), axis=-1)
    mid, rad = 0.5 * (lo + hi), 0.5 * (hi - lo)
    centre = mid * m
    radius = abs(mid) * r + rad * (abs_m + r) + norm * r
    mag = (norm + abs(lo) + abs(hi)) * abs_s
    err = radius + _scale_gamma(c.shape[-1]) * 2.0 * mag + (c.shape[-1] + 4) * ETA
    return cn, down(centre - err), up(centre + err)


@lru_cache(maxsize=64)
def _scale_gamma(ncoef: int) -> float:
    """Return ``gamma_(ncoef + 16)`` rounded up, the relative margin of ``scale``."""
    return float(gamma_up(ncoef + 16))


def div_int(c, lo, hi, k):
    """Return the Taylor models divided by the positive integer ``k`` (enclosure)."""
    cn = c / k
    err = _err_prod(cn)
    return (cn, *_widen(down(lo / k), up(hi / k), err))


def conv(b: Basis, a, al, ah, bb, bl, bh, w):
    """Return the Taylor model of ``sum_j w_j A_j B_j`` (enclosure; ``w`` exact float integers).

    ``a``, ``bb`` have shape ``(m, ncoef)``, the remainders and ``w`` shape ``(m,)``.
    """
    m = a.shape[0]
    wa = a * w[:, None]
    pi, pj, pk = b.pairs
    s = np.add.reduce(wa.take(pi, axis=1) * bb.take(pj, axis=1), axis=0)
    c = np.bincount(pk, weights=s, minlength=b.ncoef)
    # Everything below is plain float arithmetic on short chains of non-negative
    # terms or on signed sums whose magnitude is bounded by ``mag``; one relative
    # margin gamma_N (N = the longest chain) covers all of its rounding at once.
    aw = np.abs(w)
    abs_a, abs_b = np.abs(a), np.abs(bb)
    sa = np.add.reduce(abs_a[:, 1:], axis=1)
    sb = np.add.reduce(abs_b[:, 1:], axis=1)
    abs_a0 = abs_a[:, 0]
    na = sa + abs_a0
    nb = sb + abs_b[:, 0]
    total = float(np.dot(aw, na * nb))
    if b.ncoef > 1:
        ga = abs_a @ b.groups
        gb = abs_b @ b.groups
        dropped = float(np.dot(aw, np.add.reduce((ga @ b.dropped) * gb, axis=1)))
    else:
        dropped = 0.0
    # (pA + RA)(pB + RB) - pA pB = pA RB + RA (pB + RB), in midpoint-radius form:
    # pA = a0 +- sa, RB = mb +- rb, RA = ma +- ra, pB + RB = (b0 + mb) +- (sb + rb)
    a0, b0 = a[:, 0], bb[:, 0]
    ma, ra = 0.5 * (al + ah), 0.5 * (ah - al)
    mb, rb = 0.5 * (bl + bh), 0.5 * (bh - bl)
    cb = b0 + mb
    centre = np.dot(w, a0 * mb + ma * cb)
    radius = np.dot(aw, abs_a0 * rb + sa * (np.abs(mb) + rb) + np.abs(ma) * (sb + rb) + ra * (np.abs(cb) + sb + rb))
    rem_b = np.abs(bl) + np.abs(bh)
    mag = float(np.dot(aw, (na + np.abs(al) + np.abs(ah)) * (nb + 2.0 * rem_b) + na * rem_b))
    g = _conv_gamma(b, m)
    # coefficient rounding <= gamma * total; dropped terms <= dropped; all computed values within gamma
    err = dropped + g * (2.0 * total + 2.0 * dropped + 4.0 * mag) + (4 * m * len(pi) + 64) * ETA
    return c, float(down(centre - radius - err)), float(up(centre + radius + err))


@lru_cache(maxsize=256)
def _conv_gamma(b: Basis, m: int) -> float:
    """Return ``2 gamma_N`` for the longest rounding chain ``N`` in a ``conv`` of ``m`` products.

    A kept coefficient is a sum over at most ``m * ncoef`` products of two
    roundings each, summed over the ``m`` terms and then the at most
    ``ncoef`` pairs per target (any order: Higham's bound holds for every
    summation order); the norms, degree-group sums and remainder terms are
    shorter chains over ``ncoef``, ``(order + 1)**2`` and ``m`` terms.
    """
    return float(up(2.0 * gamma_up(m + b.ncoef + (b.order + 1) ** 2 + 32)))


def mul(b: Basis, c1, l1, h1, c2, l2, h2):
    """Return the product of two Taylor models of shape ``(ncoef,)`` (enclosure)."""
    one = np.ones(1)
    return conv(b, c1[None], np.atleast_1d(l1), np.atleast_1d(h1), c2[None], np.atleast_1d(l2), np.atleast_1d(h2), one)


@lru_cache(maxsize=16)
def _restriction_table(nvars: int, order: int):
    """Return ``(pairs, binomial, down, kept)`` for ``restrict``: every (new l, old k) with exponents f_l <= e_k.

    ``binomial`` holds prod_j C(e_kj, f_lj) (exact small integers); ``down``
    the exponents e_k - f_l that go to the centre, ``kept`` the f_l that go
    to the radius.
    """
    e = basis(nvars, order).exponents
    ok = np.all(e[:, None, :] <= e[None, :, :], axis=2)  # [l, k]: f_l <= e_k
    l, k = np.nonzero(ok)
    f, ek = e[l], e[k]
    binomial = np.ones(len(l))
    for j in range(nvars):
        binomial *= np.array([math.comb(int(a), int(b)) for a, b in zip(ek[:, j], f[:, j])], dtype=np.float64)
    return (l, k), binomial, ek - f, f


def restrict(b: Basis, c, lo, hi, box_lo, box_hi):
    """Return Taylor models over ``[-1, 1]^n`` of the models on the sub-box ``[box_lo, box_hi]`` of their domain.

    Returns Z with Z(y) ⊇ {g(m + r y)} for every g of the models, m and r the
    sub-box's centre and radius (``box_lo``, ``box_hi`` shape ``(n,)``, inside
    ``[-1, 1]``, with ``m ± r`` exactly the ends: dyadic ends, as bisection
    makes them). Each monomial is expanded by the binomial theorem; the
    remainder is the models' own (it holds on the whole domain) plus the
    rounding of the new coefficients, bounded by ``gamma`` of the longest
    product and sum chain times the magnitudes, and an underflow floor.
    """
    if b.extra:
        raise ValueError("restrict: project the remainder coordinates first")
    box_lo = np.asarray(box_lo, dtype=np.float64)
    box_hi = np.asarray(box_hi, dtype=np.float64)
    m, r = 0.5 * box_lo + 0.5 * box_hi, 0.5 * box_hi - 0.5 * box_lo
    if box_lo.shape != (b.nvars,) or not (np.all(-1.0 <= box_lo) and np.all(box_lo <= box_hi)
                                          and np.all(box_hi <= 1.0)):
        raise ValueError(f"restrict: sub-box [{box_lo.tolist()}, {box_hi.tolist()}] is not inside [-1, 1]^{b.nvars}")
    (dl, el), (dh, eh) = two_sum(m, -r), two_sum(m, r)
    if np.any(dl != box_lo) or np.any(el != 0) or np.any(dh != box_hi) or np.any(eh != 0):
        raise ValueError("restrict: the sub-box is not exactly centre -+ radius in float64; use dyadic ends")
    (l, k), binomial, to_centre, to_radius = _restriction_table(b.nvars, b.order)
    # powers by repeated multiplication: each entry of T is a product of at most 2 order + n + 1 roundings
    mp = np.ones((b.nvars, b.order + 1))
    rp = np.ones((b.nvars, b.order + 1))
    for p in range(1, b.order + 1):
        mp[:, p] = mp[:, p - 1] * m
        rp[:, p] = rp[:, p - 1] * r
    cols = np.arange(b.nvars)
    t = binomial * np.prod(mp[cols, to_centre] * rp[cols, to_radius], axis=1)
    T = np.zeros((b.ncoef, b.ncoef))
    T[l, k] = t
    B = np.zeros((b.ncoef, b.ncoef))
    B[l, k] = binomial
    c = np.asarray(c, dtype=np.float64)
    new = c @ T.T
    chain = b.ncoef + 2 * b.order + b.nvars + 8
    g = up(4.0 * gamma_up(chain))
    # |fl(T) - T| <= gamma |T| + chain ETA B per entry (a rounding in the subnormal range errs by ETA at most,
    # and the later factors are at most 1 before the binomial), |fl(c T) - c fl(T)| <= gamma |c| |fl(T)| plus
    # an ETA per product; g covers both gammas and the rounding of the magnitudes computed here
    absc = np.abs(c)
    err = up(g * (absc @ np.abs(T).T)) + up((chain * ETA) * up(absc @ B.T)) + (b.ncoef + 4) * ETA
    total = up(np.sum(err, axis=-1) * up(1.0 + 2.0 * gamma_up(b.ncoef)))  # |y^f| <= 1 on the new domain
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    return new, sub_down(lo, total), add_up(hi, total)


def check_finite(c, lo, hi, what: str):
    """Return nothing; raise ValidationError if a Taylor model lost finiteness (overflow)."""
    if not (np.isfinite(c).all() and np.isfinite(lo).all() and np.isfinite(hi).all()):
        raise ValidationError(f"{what}: a Taylor model overflowed (coefficients or remainder not finite)")
