"""Elementary functions of Taylor models: a univariate expansion composed with a Taylor model.

For f and a Taylor model T with constant term c and h = T - c (no constant term,
so h^k has degree >= k), Taylor's theorem with the Lagrange remainder gives

    f(c + h) = sum_{j <= d} f^(j)(c)/j! h^j + f^(d+1)(ξ)/(d+1)! h^(d+1),

with ξ between c and c + h(x), so ξ ∈ hull(c, c + range(h)). The model is first
centred (the remainder's midpoint moved into c), so c is a value it attains.

``series_*`` functions return enclosures of the normalised derivatives
f^(j)(X)/j!, j = 0..n, valid for every point of an interval X (interval
recurrences of automatic differentiation, Griewank and Walther, "Evaluating
Derivatives", 2008, §13.2, or closed forms); they serve both the coefficients at
the thin X = [c, c] and the Lagrange factor over X = hull(c, c + range(h)).
``compose`` evaluates the expansion on h in Taylor-model arithmetic (Paterson
and Stockmeyer's scheme), so every truncation and rounding error lands in the
remainder. When the expansion comes out wider than the interval image of the
range, that constant enclosure is the result.
"""

from __future__ import annotations

import math
from fractions import Fraction
from functools import lru_cache

import numpy as np

from fmireach.arith.interval import PI_HI, PI_LO, Interval
from fmireach.errors import DomainError

__all__ = ["compose", "reciprocal", "power", "sqrt", "exp", "log", "sin", "cos", "tan", "atan",
           "tanh", "sigmoid"]


def compose(coefficients, remainder, tm):
    """Return a TM of g(tm - c) + remainder, g(h) = sum_j coefficients[j] h^j, c = tm.constant_term.

    ``coefficients`` are floats or an Interval array (each coefficient any value
    inside its interval); the result encloses the expansion for every choice.
    Returns T such that {g(h(x)) + r : r ∈ remainder} ⊆ T for every h in the model.
    The polynomial is evaluated by Paterson and Stockmeyer's scheme (SIAM J.
    Comput. 2(1), 1973): about 2 sqrt(K) products of Taylor models instead of K.
    """
    if isinstance(coefficients, Interval):
        coef = Interval(np.atleast_1d(coefficients.lo), np.atleast_1d(coefficients.hi))
    else:
        coef = Interval(np.atleast_1d(np.asarray(coefficients, dtype=np.float64)))
    h = tm.copy()
    h.coeffs[0] = 0.0
    return _compose(coef, remainder, h, h.bound())


def _compose(coef: Interval, remainder, h, hb: Interval):
    """Return ``compose`` for h = tm - c (no constant term) with range(h) ⊆ hb."""
    mid = [float(m) for m in coef.mid()]
    rad = coef.rad()
    # a coefficient's deviation from its float, times |h|^j with |h| <= hmag
    hmag = float(hb.mag())
    dev, power = 0.0, 1.0
    for j in range(len(mid)):
        if rad[j] != 0:
            dev = math.nextafter(dev + math.nextafter(float(rad[j]) * power, math.inf), math.inf)
        power = math.nextafter(power * hmag, math.inf)
    if math.isnan(dev):
        dev = math.inf
    step = max(1, math.ceil(math.sqrt(len(mid))))
    powers = [h]
    for _ in range(step - 1):
        powers.append(powers[-1] * h)
    blocks = []
    for start in range(0, len(mid), step):
        block = type(h).constant(mid[start], h.nvars, h.order)
        for t, g in enumerate(mid[start + 1:start + step]):
            if g != 0:
                block = block + powers[t] * g
        blocks.append(block)
    result = blocks[-1]
    for block in reversed(blocks[:-1]):
        result = result * powers[-1] + block
    return result + (Interval(-dev, dev) + remainder)


def _expand(tm, series_fn, range_fn, check=None):
    """Return a TM of f(tm): the expansion of order tm.order around the constant term, Lagrange remainder.

    ``range_fn`` is f over intervals; when the expansion's remainder comes out
    wider than f(range(tm)), that constant enclosure is returned instead (it is
    then the tighter model, e.g. sin of a model with a huge range).
    """
    tm = tm.centred()
    d = tm.order
    c = tm.constant_term
    h = tm.copy()
    h.coeffs[0] = 0.0
    hb = h.bound()
    # ξ lies between c and c + h(x); range(h) need not contain 0 (an off-centre remainder)
    xi = (hb + c).hull(c)
    if check is not None:
        check(xi)
    coeffs = series_fn(Interval(c), d)
    top = series_fn(xi, d + 1)[d + 1]
    result = _compose(coeffs, top * hb ** (d + 1), h, hb)
    whole = range_fn(hb + c)
    if not float(result.remainder.width()) < float(whole.width()):
        return type(tm).constant(whole, tm.nvars, tm.order)
    return result


def _stack(items) -> Interval:
    return Interval.stack(items)


def _domain(name: str, xi: Interval, bad: bool, what: str) -> None:
    if bad:
        raise DomainError(f"{name}: the Taylor model's range [{float(xi.lo)!r}, {float(xi.hi)!r}] {what}; "
                          f"{name} is undefined or unbounded there")


# ---------------------------------------------------------------- normalised derivatives


@lru_cache(maxsize=32)
def _inverse_factorials(n: int) -> Interval:
    """Return Z with 1/j! ∈ Z_j, j = 0..n (outward-rounded exact rationals)."""
    return Interval.stack([Interval(Fraction(1, math.factorial(j))) for j in range(n + 1)])


def series_exp(x: Interval, n: int) -> Interval:
    """Return Z such that {exp^(j)(ξ)/j! : ξ ∈ x} ⊆ Z_j, j = 0..n."""
    e = x.exp()
    return Interval(np.full(n + 1, e.lo), np.full(n + 1, e.hi)) * _inverse_factorials(n)


def series_sin_cos(x: Interval, n: int):
    """Return (S, C): enclosures of sin^(j)(ξ)/j! and cos^(j)(ξ)/j! over ξ ∈ x, j = 0..n.

    sin^(j) cycles through sin, cos, -sin, -cos; cos^(j) is sin^(j+1).
    """
    s, c = x.sin(), x.cos()
    cycle = [s, c, -s, -c]
    f = _inverse_factorials(n)
    sin_j = Interval.stack([cycle[j % 4] for j in range(n + 1)]) * f
    cos_j = Interval.stack([cycle[(j + 1) % 4] for j in range(n + 1)]) * f
    return sin_j, cos_j


def series_log(x: Interval, n: int) -> Interval:
    """Return Z such that {log^(j)(ξ)/j! : ξ ∈ x} ⊆ Z_j: (-1)^(j-1) / (j ξ^j) for j >= 1."""
    out = [x.log()]
    inv = 1.0 / x
    p = Interval(1.0)
    for j in range(1, n + 1):
        p = p * inv
        out.append(p / (j if j % 2 else -j))
    return _stack(out)


def series_reciprocal(x: Interval, n: int) -> Interval:
    """Return Z such that {(1/ξ)^(j)/j! : ξ ∈ x} ⊆ Z_j: (-1)^j / ξ^(j+1)."""
    inv = 1.0 / x
    out = [inv]
    for j in range(1, n + 1):
        out.append(-(out[-1] * inv))
    return _stack(out)


def series_power(x: Interval, n: int, r: float) -> Interval:
    """Return Z such that {(ξ^r)^(j)/j! : ξ ∈ x} ⊆ Z_j: binom(r, j) ξ^r / ξ^j (ξ > 0)."""
    base = x.sqrt() if r == 0.5 else x ** r
    out = [base]
    binom = Interval(1.0)
    inv = 1.0 / x
    p = Interval(1.0)
    for j in range(1, n + 1):
        binom = binom * (Interval(r) - (j - 1)) / j
        p = p * inv
        out.append(binom * base * p)
    return _stack(out)


def _product_sum(v, m: int) -> Interval:
    """Return an enclosure of sum_{i=0..m} v_i v_{m-i}, pairing equal products (squares stay >= 0)."""
    total = Interval(0.0)
    for i in range((m + 1) // 2):
        total = total + 2.0 * (v[i] * v[m - i])
    if m % 2 == 0:
        total = total + v[m // 2].square()
    return total


def series_tan(x: Interval, n: int) -> Interval:
    """Return Z such that {tan^(j)(ξ)/j! : ξ ∈ x} ⊆ Z_j, from tan' = 1 + tan^2."""
    v = [x.tan()]
    w = [1.0 + v[0].square()]
    for j in range(1, n + 1):
        v.append(w[j - 1] / j)
        w.append(_product_sum(v, j))
    return _stack(v)


def series_tanh(x: Interval, n: int) -> Interval:
    """Return Z such that {tanh^(j)(ξ)/j! : ξ ∈ x} ⊆ Z_j, from tanh' = 1 - tanh^2."""
    v = [x.tanh()]
    w = [1.0 - v[0].square()]
    for j in range(1, n + 1):
        v.append(w[j - 1] / j)
        w.append(-_product_sum(v, j))
    return _stack(v)


def series_atan(x: Interval, n: int) -> Interval:
    """Return Z such that {atan^(j)(ξ)/j! : ξ ∈ x} ⊆ Z_j.

    Thin x: the Taylor coefficients w of 1/(1 + u^2), u = ξ + t, by series division,
    atan_j = w_{j-1} / j. Wide x: the bound |atan^(j)(ξ)| <= (j-1)! (1 + ξ^2)^(-j/2),
    from atan' = Im(1/(ξ - i)) and |ξ - i| = (1 + ξ^2)^(1/2).
    """
    out = [x.atan()]
    if not bool(x.is_degenerate()):
        q = (1.0 + x.square()).sqrt()
        inv = 1.0 / q
        p = Interval(1.0)
        for j in range(1, n + 1):
            p = p * inv
            mag = float((p / j).hi)
            out.append(Interval(-mag, mag))
        return _stack(out)
    q0, q1 = 1.0 + x.square(), 2.0 * x
    w = [1.0 / q0]
    for m in range(1, n):
        acc = q1 * w[m - 1]
        if m >= 2:
            acc = acc + w[m - 2]
        w.append(-(acc / q0))
    for j in range(1, n + 1):
        out.append(w[j - 1] / j)
    return _stack(out)


def series_sigmoid(x: Interval, n: int) -> Interval:
    """Return Z such that {sigmoid^(j)(ξ)/j! : ξ ∈ x} ⊆ Z_j, from sigmoid(ξ) = (1 + tanh(ξ/2)) / 2."""
    t = series_tanh(x * 0.5, n)
    out = [x.sigmoid()]
    scale = 0.5
    for j in range(1, n + 1):
        scale *= 0.5  # exact powers of two
        out.append(t[j] * scale)
    return _stack(out)


# ---------------------------------------------------------------- the functions


def exp(tm):
    """Return a TM of exp(tm)."""
    return _expand(tm, series_exp, Interval.exp)


def sin(tm):
    """Return a TM of sin(tm)."""
    return _expand(tm, lambda x, n: series_sin_cos(x, n)[0], Interval.sin)


def cos(tm):
    """Return a TM of cos(tm)."""
    return _expand(tm, lambda x, n: series_sin_cos(x, n)[1], Interval.cos)


def log(tm):
    """Return a TM of log(tm); raises DomainError if the range reaches 0 or below."""
    return _expand(tm, series_log, Interval.log,
                   lambda xi: _domain("log", xi, float(xi.lo) <= 0, "reaches 0 or below"))


def reciprocal(tm):
    """Return a TM of 1/tm; raises DomainError if the range reaches 0."""
    return _expand(tm, series_reciprocal, lambda x: 1.0 / x,
                   lambda xi: _domain("reciprocal", xi, float(xi.lo) <= 0 <= float(xi.hi), "contains 0"))


def sqrt(tm):
    """Return a TM of sqrt(tm); raises DomainError if the range reaches below 0.

    A range touching 0 has no bounded Lagrange remainder; the result is then the
    constant enclosure [0, sqrt(sup)].
    """
    return power(tm, 0.5)


def power(tm, r):
    """Return a TM of tm**r: integers by repeated squaring; other reals need a range >= 0 (> 0 if r < 0).

    For r > 0 a range touching 0 has no bounded Lagrange remainder; the result is
    then the constant enclosure of range(tm)**r.
    """
    r = float(r)
    if r.is_integer() and abs(r) < 2**31:
        return tm ** int(r)
    name = "sqrt" if r == 0.5 else f"pow({r!r})"
    range_fn = Interval.sqrt if r == 0.5 else (lambda x: x ** r)
    b = tm.bound()
    _domain(name, b, float(b.lo) < 0 or (r < 0 and float(b.lo) == 0),
            "reaches below 0" if r > 0 else "reaches 0 or below")
    if float(b.lo) == 0:
        return type(tm).constant(range_fn(b), tm.nvars, tm.order)
    return _expand(tm, lambda x, n: series_power(x, n, r), range_fn,
                   lambda xi: _domain(name, xi, float(xi.lo) <= 0, "reaches 0 or below"))


def _tan_check(xi: Interval) -> None:
    # a pole (k + 1/2) pi lies in xi unless xi fits strictly between two consecutive poles
    lo, hi = float(xi.lo), float(xi.hi)
    ok = math.isfinite(lo) and math.isfinite(hi)
    if ok:
        k = math.floor(lo / PI_LO + 0.5) if lo >= 0 else math.floor(lo / PI_HI + 0.5)
        pole_lo = Interval(k - 0.5) * Interval(PI_LO, PI_HI)
        pole_hi = Interval(k + 0.5) * Interval(PI_LO, PI_HI)
        ok = float(pole_lo.hi) < lo and hi < float(pole_hi.lo)
    _domain("tan", xi, not ok, "may contain a pole (k + 1/2) pi")


def tan(tm):
    """Return a TM of tan(tm); raises DomainError if the range may contain a pole."""
    return _expand(tm, series_tan, Interval.tan, _tan_check)


def atan(tm):
    """Return a TM of atan(tm)."""
    return _expand(tm, series_atan, Interval.atan)


def tanh(tm):
    """Return a TM of tanh(tm)."""
    return _expand(tm, series_tanh, Interval.tanh)


def sigmoid(tm):
    """Return a TM of 1 / (1 + exp(-tm))."""
    return _expand(tm, series_sigmoid, Interval.sigmoid)
