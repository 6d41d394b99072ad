"""The Taylor-model kernel: batches of Taylor models over one monomial basis, with one rounding-error analysis.

A Taylor model over ``[-1, 1]^n`` is a polynomial ``p`` of total degree at most
``q`` with float64 coefficients plus an interval remainder ``[lo, hi]``; it
stands for every function ``g`` with ``g(xi) - p(xi) in [lo, hi]`` on the box.
Here a batch of them is three arrays: coefficients ``c`` of shape
``(..., ncoef)`` and remainder ends ``lo``, ``hi`` of shape ``(...)`` (Python
floats for one model: ``fmireach.arith.TaylorModel`` is a one-row view of this
kernel). With ``n = 0`` the basis has the constant monomial only and the
kernels are interval arithmetic in centred form, which is how the a-priori
enclosures are computed with the same jet code. Every user runs on these
kernels: the integrator's jets and flowpipes, shrink wrapping, segment checks,
expression evaluation and the elementary functions of ``TaylorModel``.

Soundness: every kernel returns a Taylor model that encloses the exact real
result for every enclosed argument. The analysis, one for all users:

- coefficient rounding is added to the remainder, a coefficient error being a
  function-value error since monomials are bounded by 1 on the box: for sums
  TwoSum's exact errors (``add``), for products by a float one correctly
  rounded operation each or nothing for a power of two (``scale``, ``div``),
  for products of models Higham's ``gamma`` of each degree pair's own rounding
  chain (``conv``; ``|fl(sum) - sum| <= gamma_n sum |terms|``, §3.1 of his
  book), plus an underflow term per product;
- a polynomial's range (``bound``, and a factor's range inside a product) is
  the sign rule: a monomial with only even exponents ranges over [0, 1], any
  other over [-1, 1], intersected with the 1-norm bound;
- products drop the terms above degree ``q`` into the remainder as the
  products of the dropped degree parts' ranges, and join the remainders as
  ``p S + R (q + S)``;
- remainder ends are added with TwoSum (exact sums stay exact) and otherwise
  rounded outwards.

Where this replaced the 1-norm analysis of the integrator's kernel and the
term-by-term one of the object kernel, each kernel's docstring says why its
bound is at most both.

The layout is dense and graded (``fmireach.arith.basis``).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from fmireach.arith import _interval_kernels as _k
from fmireach.arith import poly
from fmireach.arith._interval_kernels import imul
from fmireach.arith.basis import Basis, basis
from fmireach.arith.poly import sum_bounds
from fmireach.arith.rounding import ETA, MAX, U, add_up, down, gamma_up, sub_down, two_sum, up
from fmireach.errors import ValidationError

__all__ = ["Basis", "basis", "imul", "isum", "constant", "affine", "bound", "add", "sub", "neg", "scale", "div_int",
           "div", "shift", "conv", "mul", "restrict", "check_finite"]


# ------------------------------------------------------------ interval helpers


def isum(lo, hi, axis=0):
    """Return ``(lo, hi)`` enclosing the sum of intervals along ``axis``."""
    return sum_bounds(lo, axis=axis)[0], sum_bounds(hi, axis=axis)[1]


def _iadd(al, ah, bl, bh):
    """Return ``(lo, hi)`` enclosing ``[al, ah] + [bl, bh]``: exact sums stay exact (TwoSum), others step outwards."""
    if type(al) is float and type(ah) is float and type(bl) is float and type(bh) is float:
        return _k.add_s(al, ah, bl, bh)
    return _k.add_ends(al, ah, bl, bh)


def _floats(lo, hi):
    """Return the remainder ends as Python floats when they are scalars (the one-row view's case)."""
    if type(lo) is float and type(hi) is float:
        return lo, hi
    if getattr(lo, "ndim", 0) == 0 and getattr(hi, "ndim", 0) == 0:
        return float(lo), float(hi)
    return lo, hi


@lru_cache(maxsize=256)
def _sum_factor(n: int) -> float:
    """Return ``1 + 2 gamma(n - 1)`` rounded up: a float sum of ``n`` non-negative terms times it bounds the sum."""
    return float(up(1.0 + 2.0 * gamma_up(max(n - 1, 0))))


def _abs_sum_up(x):
    """Return per row (last axis) an upper bound of ``sum |x|``; an all-zero row gives 0 (a float per row)."""
    s = np.add.reduce(np.abs(x), axis=-1)
    f = _sum_factor(x.shape[-1])
    if s.ndim == 0:
        s = float(s)
        return 0.0 if s == 0 else math.nextafter(s * f, math.inf)
    return np.where(s == 0, 0.0, up(s * f))


def _product_error(c, cn, s):
    """Return per row a bound of ``|sum_k (c_k s - fl(c_k s)) x^k|`` on the box (``cn = fl(c s)``, ``s`` per row).

    0 where ``s`` is 0 or a power of two and no non-zero product falls below
    the normal range; else ``u |fl(x)|`` per product plus ``ETA`` per monomial
    (one correctly rounded operation each: ``poly.rounding_bound``). Division
    by ``k`` counts as the product by ``1 / k`` here.
    """
    if np.ndim(s) == 0:
        s = float(s)
        if s == 0 or abs(math.frexp(s)[0]) == 0.5:
            nz = np.abs(cn[c != 0])
            if nz.size == 0 or float(nz.min()) >= 2.0**-1021:
                return 0.0 if c.ndim == 1 else np.zeros(c.shape[:-1])
            exact = np.min(np.where(c != 0, np.abs(cn), np.inf), axis=-1) >= 2.0**-1021
        else:
            exact = False
    else:
        nz = np.where(c != 0, np.abs(cn), np.inf)
        exact = ((s == 0) | (np.abs(np.frexp(s)[0]) == 0.5)) & (np.min(nz, axis=-1) >= 2.0**-1021)
    if c.ndim == 1:
        return 0.0 if exact is True else math.nextafter(U * _abs_sum_up(cn) + c.shape[-1] * ETA, math.inf)
    err = up(U * _abs_sum_up(cn) + c.shape[-1] * ETA)
    return err if exact is False else np.where(exact, 0.0, err)


def _centre(lo, hi):
    """Return a float in ``[lo, hi]`` close to its midpoint (0 for the whole line, +-MAX for a ray)."""
    if type(lo) is float and type(hi) is float and -math.inf < lo and hi < math.inf:
        return min(max(0.5 * lo + 0.5 * hi, lo), hi)
    m = 0.5 * lo + 0.5 * hi
    m = np.where(lo == -np.inf, np.where(hi == np.inf, 0.0, -MAX), np.where(hi == np.inf, MAX, m))
    return np.minimum(np.maximum(m, lo), hi)


def _signed_sums(b: Basis, c):
    """Return ``(abs, pos, neg)`` per row and degree (``(..., order + 1)``): float sums of ``|c|``, ``max`` and ``-min``.

    ``pos[d]`` and ``neg[d]`` are the maximum and minus the minimum of the
    degree-``d`` part over the box by the sign rule: a monomial with only even
    exponents ranges over [0, 1], any other over [-1, 1]. Each sum adds exact
    terms (``x * 1`` or ``x * 0``): it errs by at most ``gamma(ncoef)`` of itself.
    """
    ac = np.abs(c)
    pos = np.where(b.even, np.maximum(c, 0.0), ac)
    neg = np.where(b.even, np.maximum(-c, 0.0), ac)
    lead = c.shape[:-1]
    g = np.concatenate([ac, pos, neg]).reshape(-1, b.ncoef) @ b.groups if c.ndim > 1 else \
        np.stack([ac, pos, neg]) @ b.groups
    g = g.reshape((3,) + lead + (b.order + 1,))
    return g[0], g[1], g[2]


def _poly_range(b: Basis, c):
    """Return ``(lo, hi)`` per row: the polynomial's range over the box by the sign rule, rounded outwards.

    ``c_0 - sum_k neg_k <= p(x) <= c_0 + sum_k pos_k`` over the monomials
    ``k >= 1`` (``pos_k``, ``neg_k``: the maximum and minus the minimum of
    ``c_k x^k``, as in ``_signed_sums``). ``pos_k, neg_k <= |c_k|`` and
    rounding is monotone, so with the factor of the 1-norm bound (``1 + 2.1
    ncoef u`` covers a float sum of ``ncoef - 1`` non-negative terms) the
    ends are never outside ``c_0 +- sum_k |c_k|`` rounded alike.
    """
    r = c[..., 1:]
    ar = np.abs(r)
    even = b.even[1:]
    f = 1.0 + 2.1 * b.ncoef * U
    if c.ndim == 1:
        c0 = float(c[0])
        neg = float(np.add.reduce(np.where(even, np.maximum(-r, 0.0), ar)))
        pos = float(np.add.reduce(np.where(even, np.maximum(r, 0.0), ar)))
        nx = math.nextafter
        return nx(c0 - nx(neg * f, math.inf), -math.inf), nx(c0 + nx(pos * f, math.inf), math.inf)
    c0 = c[..., 0]
    lo = down(c0 - up(np.add.reduce(np.where(even, np.maximum(-r, 0.0), ar), axis=-1) * f))
    hi = up(c0 + up(np.add.reduce(np.where(even, np.maximum(r, 0.0), ar), axis=-1) * f))
    return _floats(lo, hi)


# ------------------------------------------------------------ Taylor-model kernels


def constant(b: Basis, lo, hi):
    """Return Taylor models Z of the constants, a float near the midpoint as coefficient, such that ``[lo, hi]`` ⊆ Z.

    The remainder is ``[lo - mid, hi - mid]``, exact where the difference is (TwoSum).
    """
    if isinstance(lo, float) and isinstance(hi, float):  # one constant: the same operations on Python floats
        lo, hi = float(lo), float(hi)
        mid = float(_centre(lo, hi))
        c = np.zeros(b.ncoef)
        c[0] = mid
        rlo, rhi = _k.add_s(lo, hi, -mid, -mid)
        return c, min(rlo, 0.0), max(rhi, 0.0)
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    mid = _centre(lo, hi)
    c = np.zeros(lo.shape + (b.ncoef,))
    c[..., 0] = mid
    rlo, rhi = _k.add(lo, hi, -mid, -mid)
    return c, np.minimum(rlo, 0.0), np.maximum(rhi, 0.0)


def affine(b: Basis, lo, hi, var: int):
    """Return the Taylor model Z = ``mid + rad * x_var`` + rounding such that ``[lo, hi]`` ⊆ Z (finite ends).

    The remainder covers what ``[mid - rad, mid + rad]`` misses at either end,
    exact where the differences are (TwoSum).
    """
    lo, hi = float(lo), float(hi)
    mid = float(_centre(lo, hi))
    rad = 0.5 * hi - 0.5 * lo
    c = np.zeros(b.ncoef)
    c[0] = mid
    c[1 + var] = rad
    below = _k.add_s(mid, mid, -rad, -rad)[1]  # >= mid - rad
    above = _k.add_s(mid, mid, rad, rad)[0]  # <= mid + rad
    miss_lo = max(0.0, _k.add_s(below, below, -lo, -lo)[1])
    miss_hi = max(0.0, _k.add_s(hi, hi, -above, -above)[1])
    return c, -miss_lo, miss_hi


def bound(b: Basis, c, lo, hi):
    """Return ``(lo, hi)`` such that the Taylor models' ranges over the box lie in ``[lo, hi]``.

    The polynomial by the sign rule (``_poly_range``: tighter than the 1-norm
    bound ``c_0 +- sum |c_k|`` wherever an even monomial has a sign), plus the
    remainder (exact sums stay exact).
    """
    return _iadd(*_poly_range(b, c), *_floats(lo, hi))


def add(c1, l1, h1, c2, l2, h2):
    """Return the sums of two batches of Taylor models (enclosure).

    ``c = fl(c1 + c2)`` with TwoSum's exact errors ``e`` (Knuth): the exact
    sum of the polynomials is ``c + e``, and ``|sum_k e_k x^k| <= sum |e_k|``
    on the box. Since ``|e_k| <= u |c_k|`` this is never above the classical
    ``u sum |c_k|``, and 0 where the sums are exact. Remainders add with
    TwoSum too (exact sums stay exact).
    """
    if c1.shape == (1,):  # one constant (interval arithmetic in centred form): the same steps on floats
        x, y = float(c1[0]), float(c2[0])
        t = x + y
        e = abs(_k.two_sum_err(x, y, t)) if math.isfinite(t) else math.nan
        return (np.array([t]), *_iadd(*_iadd(*_floats(l1, h1), *_floats(l2, h2)), -e, e))
    c = c1 + c2
    bb = c - c1
    err = _abs_sum_up((c1 - (c - bb)) + (c2 - bb))  # NaN when c overflowed: the model then bounds nothing
    lo, hi = _iadd(*_floats(l1, h1), *_floats(l2, h2))
    return (c, *_iadd(lo, hi, -err, err))


def sub(c1, l1, h1, c2, l2, h2):
    """Return the differences of two batches of Taylor models (enclosure; negation is exact)."""
    return add(c1, l1, h1, -c2, -h2, -l2)


def neg(c, lo, hi):
    """Return the negated Taylor models: exact."""
    return -c, -hi, -lo


def shift(c, lo, hi, sl: float, sh: float):
    """Return one Taylor model plus the constant ``[sl, sh]`` (enclosure).

    A float (``sl == sh``) joins the constant coefficient, its TwoSum error
    the remainder; an interval joins the remainder.
    """
    lo, hi = _floats(lo, hi)
    if sl != sh:
        return c.copy(), *_iadd(lo, hi, sl, sh)
    cn = c.copy()
    total, e = two_sum(c[0], sl)
    cn[0] = total
    e = float(e)
    return cn, *_iadd(lo, hi, min(e, 0.0), max(e, 0.0))


def scale(b: Basis, c, lo, hi, sl, sh):
    """Return the Taylor models times the intervals ``[sl, sh]`` (enclosure; one interval per row, or one for all).

    ``(p + R) S = p m + p (S - m) + R S`` for a float ``m`` in ``S``: the
    coefficients are ``fl(c m)`` with their rounding (``_product_error``: 0 for
    a power of two), ``p (S - m)`` is the polynomial's range (the sign rule)
    times ``S - m`` rounded outwards, ``R S`` the interval product. Against
    the midpoint-radius form ``|mid R| r_S + r_R (|m| + r_S) + |p|_1 r_S``
    plus ``2 gamma_(n+16)`` of the magnitudes, each term encloses the same set
    with a smaller or equal radius.
    """
    sl, sh = _floats(sl, sh)
    lo, hi = _floats(lo, hi)
    if type(sl) is float and sl == sh and c.ndim == 1:  # one model times one float: the same steps on floats
        if b.ncoef == 1:
            x = float(c[0])
            p = x * sl
            exact = sl == 0 or x == 0 or (abs(math.frexp(sl)[0]) == 0.5 and abs(p) >= 2.0**-1021)
            err = 0.0 if exact else math.nextafter(U * abs(p) + ETA, math.inf)
            return (np.array([p]), *_k.add_s(*imul(lo, hi, sl, sl), -err, err))
        cn = c * sl
        err = _product_error(c, cn, sl)
        return (cn, *_k.add_s(*imul(lo, hi, sl, sl), -err, err))
    if type(sl) is float:
        m = sl if sl == sh else float(_centre(sl, sh))
        cn = c * m
    else:
        sl, sh = np.asarray(sl, dtype=np.float64), np.asarray(sh, dtype=np.float64)
        m = np.where(sl == sh, sl, _centre(sl, sh))
        cn = c * m[..., None]
    err = _product_error(c, cn, m)
    wide = sl != sh
    wide_any = wide if type(wide) is bool else bool(np.any(wide))
    rl, rh = _iadd(*_floats(*imul(lo, hi, sl, sh if wide_any else sl)), -err, err)
    if wide_any:
        pl, ph = _poly_range(b, c)
        dl, dh = _floats(np.where(wide, down(sl - m), 0.0), np.where(wide, up(sh - m), 0.0))
        rl, rh = _iadd(rl, rh, *_floats(*imul(pl, ph, dl, dh)))
    return cn, rl, rh


def div(c, lo, hi, k):
    """Return the Taylor models divided by the non-zero float ``k`` (enclosure; exact for a power of two).

    Coefficients ``fl(c / k)`` with their rounding (``_product_error``), the
    remainder divided with outward rounding (0 stays 0).
    """
    k = float(k)
    cn = c / k
    err = _product_error(c, cn, k)
    lo, hi = _floats(lo, hi)
    if type(lo) is float and type(hi) is float:
        ql, qh = _k.div_s(lo, hi, k, k)
    else:
        ql, qh = (lo / k, hi / k) if k > 0 else (hi / k, lo / k)
        return cn, down(down(ql) - err), up(up(qh) + err)
    return (cn, *_k.add_s(ql, qh, -err, err))


def div_int(c, lo, hi, k):
    """Return the Taylor models divided by the positive integer ``k`` (enclosure; see ``div``)."""
    return div(c, lo, hi, k)


def conv(b: Basis, a, al, ah, bb, bl, bh, w):
    """Return the Taylor model of ``sum_j w_j A_j B_j`` (enclosure; ``w`` exact float integers).

    ``a``, ``bb`` have shape ``(m, ncoef)``, the remainders and ``w`` shape
    ``(m,)``. With ``A_j = p_j + R_j``, ``B_j = q_j + S_j``, the polynomial is
    ``fl(sum_j w_j p_j q_j)`` truncated at the order, and the remainder holds

    1. the coefficients' rounding: coefficient ``k`` of degree ``r`` adds at
       most ``mult[p, q]`` pairs of each degree pair ``p + q = r``, each through
       a chain of at most ``mult + m`` roundings (``Basis.conv_gamma``), so by
       Higham (§3.1, any order) it errs by at most
       ``E = sum_j |w_j| sum_{p, q} gamma[p, q] |p_j|_p |q_j|_q`` (``|p|_p`` the
       1-norm of the degree-``p`` part), plus ``ETA`` per product (underflow);
    2. the dropped products (``p + q`` above the order): products of the
       degree parts' ranges by the sign rule (``_signed_sums``; each range
       holds 0), ``[-max(n_p P_q, P_p n_q), max(n_p n_q, P_p P_q)]``, so
       squares stay one-sided;
    3. ``p_j S_j + R_j (q_j + S_j)``: interval products, the polynomials by
       their sign-rule ranges (``R (q + S)`` lies in ``R q + R S``, the
       grouping of ``pq + pS + qR + RS``).

    The ends of 2 and 3 and ``E`` are computed in plain float arithmetic on
    chains of at most ``N = m + ncoef + (order + 1)**2 + 32`` operations, whose
    rounding ``2 gamma_N`` times the magnitudes (``mag``) covers at once.
    Against the 1-norm analysis (``2 gamma_N sum_j |w_j| |p_j|_1 |q_j|_1`` over
    all pairs, dropped terms ``+-|p_j|_p |q_j|_q``, remainder products in
    midpoint-radius form over ``|c_0| +- |p_j|_1``, margins ``2 gamma_N (2
    dropped + 4 mag)``) every term is smaller or equal: the bound is at most
    that one's, and at most the term-by-term analysis of ``pq + pS + qR + RS``
    up to the margin ``8 gamma_N`` of the remainder products' magnitudes.
    """
    if b.ncoef == 1:
        return _conv_constants(b, a[:, 0].tolist(), al.tolist(), ah.tolist(), bb[:, 0].tolist(), bl.tolist(),
                               bh.tolist(), w.tolist())
    m = a.shape[0]
    d = b.order
    wa = a * w[:, None]
    pi, pj, pk = b.pairs
    s = np.add.reduce(wa.take(pi, axis=1) * bb.take(pj, axis=1), axis=0)
    c = np.bincount(pk, weights=s, minlength=b.ncoef)
    aw = np.abs(w)
    exact_w = bool((aw == 1.0).all())  # other powers of two count as a rounding: sound, a hair wider
    signed = bool((w < 0).any())
    a0, b0 = a[:, 0], bb[:, 0]
    if b.ncoef == 1:  # constants (interval arithmetic in centred form): the same terms, without the empty degrees
        ma, mb = np.abs(a0), np.abs(b0)
        est = float(np.dot(aw, ma * mb)) * float(b.conv_gamma(m, exact_w)[0, 0])
        pal = pah = a0
        pbl = pbh = b0
    else:
        sums, pos, neg = _signed_sums(b, np.concatenate([a, bb]))
        sa, sb = sums[:m], sums[m:]
        est = float(np.dot(aw, np.add.reduce((sa @ b.conv_gamma(m, exact_w)) * sb, axis=1)))
        # the polynomials' ranges by the sign rule, degree 0 exact
        pal = a0 - np.add.reduce(neg[:m, 1:], axis=1)
        pah = a0 + np.add.reduce(pos[:m, 1:], axis=1)
        pbl = b0 - np.add.reduce(neg[m:, 1:], axis=1)
        pbh = b0 + np.add.reduce(pos[m:, 1:], axis=1)
        ma = np.abs(a0) + np.add.reduce(sa[:, 1:], axis=1)
        mb = np.abs(b0) + np.add.reduce(sb[:, 1:], axis=1)
    if d > 0 and b.ncoef > 1:
        # x = neg, y = pos of each degree part >= 1: products [xa xb, xa yb; ya xb, ya yb] in one broadcast
        ea = np.concatenate([neg[None, :m, 1:], pos[None, :m, 1:]])
        eb = np.concatenate([neg[None, m:, 1:], pos[None, m:, 1:]])
        prod = ea[:, None, :, :, None] * eb[None, :, :, None, :] * b.dropped[1:, 1:]
        top = np.add.reduce(np.maximum(prod[0, 0], prod[1, 1]).reshape(m, -1), axis=1)
        bot = np.add.reduce(np.maximum(prod[0, 1], prod[1, 0]).reshape(m, -1), axis=1)
        if signed:
            dl = -float(np.dot(aw, np.where(w > 0, bot, top)))
            dh = float(np.dot(aw, np.where(w > 0, top, bot)))
        else:
            dl, dh = -float(np.dot(w, bot)), float(np.dot(w, top))
    else:
        dl = dh = 0.0
    # p_j S_j + R_j (q_j + S_j): the four end products of each in one broadcast
    x = np.concatenate([pal, pah, al, ah]).reshape(2, 2, 1, m)
    y = np.concatenate([bl, bh, pbl + bl, pbh + bh]).reshape(2, 1, 2, m)
    ends = (x * y).reshape(2, 4, m)
    tl, th = np.add.reduce(ends.min(axis=1), axis=0), np.add.reduce(ends.max(axis=1), axis=0)
    if signed:
        tl, th = np.where(w > 0, tl, th), np.where(w > 0, th, tl)
    lo_t, hi_t = float(np.dot(w, tl)), float(np.dot(w, th))
    # magnitudes of every value computed above, for the rounding of the computation itself
    ra = np.abs(x[1, :, 0]).max(axis=0)
    rb = np.abs(y[0, 0]).max(axis=0)
    mag = float(np.dot(aw, ma * rb + ra * (mb + rb))) + dh - dl
    g = _conv_gamma(b, m)
    err = est * (1.0 + g) + g * (4.0 * mag + 2.0 * est) + (4 * m * len(pi) + 64) * ETA
    return c, float(down(lo_t + dl - err)), float(up(hi_t + dh + err))


def _conv_constants(b: Basis, a0, al, ah, b0, bl, bh, w):
    """Return ``conv`` over the constant basis (interval arithmetic in centred form) on Python floats.

    The same terms as ``conv``: ``sum_j w_j a_j b_j``, the rounding ``E``, the
    remainder products ``a_j S_j + R_j (b_j + S_j)`` and the margin.
    """
    m = len(w)
    exact_w = all(abs(x) == 1.0 for x in w)
    c = est = lo_t = hi_t = mag = 0.0
    for j in range(m):
        wj, x, y = w[j], a0[j], b0[j]
        c += (x * wj) * y
        ql, qh = y + bl[j], y + bh[j]
        e1, e2 = (x * bl[j], x * bh[j]), (al[j] * ql, al[j] * qh, ah[j] * ql, ah[j] * qh)
        tl, th = min(e1) + min(e2), max(e1) + max(e2)
        if wj > 0:
            lo_t, hi_t = lo_t + wj * tl, hi_t + wj * th
        else:
            lo_t, hi_t = lo_t + wj * th, hi_t + wj * tl
        aw, rb = abs(wj), max(abs(bl[j]), abs(bh[j]))
        est += aw * (abs(x) * abs(y))
        mag += aw * (abs(x) * rb + max(abs(al[j]), abs(ah[j])) * (abs(y) + rb))
    est *= float(b.conv_gamma(m, exact_w)[0, 0])
    g = _conv_gamma(b, m)
    err = est * (1.0 + g) + g * (4.0 * mag + 2.0 * est) + (4 * m + 64) * ETA
    return np.array([c]), math.nextafter(lo_t - err, -math.inf), math.nextafter(hi_t + err, math.inf)


@lru_cache(maxsize=256)
def _conv_gamma(b: Basis, m: int) -> float:
    """Return ``2 gamma_N`` for the longest rounding chain ``N`` in the bound arithmetic of a ``conv`` of ``m`` terms.

    Group sums over at most ``ncoef`` monomials, sums over the ``(order + 1)**2``
    degree pairs and over the ``m`` terms, a few products and additions each
    (any summation order: Higham's bound holds for every order).
    """
    return float(up(2.0 * gamma_up(m + b.ncoef + (b.order + 1) ** 2 + 32)))


def mul(b: Basis, c1, l1, h1, c2, l2, h2):
    """Return the product of two Taylor models of shape ``(ncoef,)`` (enclosure; ``conv`` of one term)."""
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
