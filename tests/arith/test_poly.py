"""Tests of fmireach.arith.basis and fmireach.arith.poly: monomial tables exactly, every bound against exact rationals."""

from fractions import Fraction
from itertools import product
from math import comb

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fmireach.arith import poly
from fmireach.arith._interval_kernels import imul
from fmireach.arith.basis import basis
from fmireach.arith.rounding import U

SHAPES = [(1, 0), (1, 5), (2, 3), (3, 4), (4, 2), (6, 8)]

#: Coefficients: ordinary sizes, exact zeros, magnitudes near 1e+-300, subnormals.
coef = st.one_of(
    st.floats(-10, 10),
    st.just(0.0),
    st.floats(-1e300, 1e300),
    st.floats(-1e-300, 1e-300),
    st.sampled_from([1e300, -1e300, 5e-324, -5e-324, 2.0**-1070, 1.0 + 2**-52, -(1.0 - 2**-53)]),
)
unit = st.one_of(st.floats(-1.0, 1.0), st.sampled_from([-1.0, 0.0, 1.0, 2.0**-40, -0.5]))


@st.composite
def polys(draw, max_nvars=3, max_order=4):
    n = draw(st.integers(1, max_nvars))
    d = draw(st.integers(0, max_order))
    table = basis(n, d)
    c = np.array(draw(st.lists(coef, min_size=table.size, max_size=table.size)))
    return table, c


def exact_value(coeffs, table, x) -> Fraction:
    """Return p(x) exactly for rational x."""
    xf = [Fraction(v) for v in x]
    total = Fraction(0)
    for c, e in zip(coeffs, table.exponents):
        if c:
            term = Fraction(float(c))
            for v, k in zip(xf, e):
                term *= v ** int(k)
            total += term
    return total


def inside(lo, hi, value: Fraction) -> bool:
    lo, hi = float(lo), float(hi)
    return (lo == -np.inf or Fraction(lo) <= value) and (hi == np.inf or value <= Fraction(hi))


# ---------------------------------------------------------------- tables


@pytest.mark.parametrize("n,d", SHAPES)
def test_table_is_graded_and_indexed(n, d):
    t = basis(n, d)
    assert t.size == comb(n + d, d)
    e = t.exponents
    assert not e[0].any()
    if d >= 1:
        assert (e[1:n + 1] == np.eye(n, dtype=int)).all()
    assert (np.diff(t.degrees) >= 0).all()
    for k in range(d + 1):
        block = [tuple(r) for r in e[t.block(k)]]
        assert all(sum(r) == k for r in block)
        assert block == sorted(block, reverse=True) and len(set(block)) == len(block) == comb(n + k - 1, k)
    assert (t.index(e) == np.arange(t.size)).all()
    assert (t.even == np.all(e % 2 == 0, axis=1)).all()


@pytest.mark.parametrize("n,d", [(1, 4), (2, 3), (3, 4)])
def test_product_table_lists_every_pair_once(n, d):
    t = basis(n, d)
    left, right, row = t.pairs
    expected = {(i, j) for i, j in product(range(t.size), repeat=2) if t.degrees[i] + t.degrees[j] <= d}
    seen = set()
    last = {}
    for i, j, k in zip(left.tolist(), right.tolist(), row.tolist()):
        assert (t.exponents[i] + t.exponents[j] == t.exponents[k]).all()
        assert last.get(k, -1) < i  # each target's pairs in increasing left factor: the order bincount adds them
        last[k] = i
        seen.add((i, j))
    assert seen == expected and len(left) == len(expected)
    deg = np.add.outer(np.arange(d + 1), np.arange(d + 1))
    assert (t.dropped.astype(bool) == (deg > d)).all()
    mult = np.bincount(row, minlength=t.size)
    for p, q in zip(*np.nonzero(deg <= d)):
        assert t.multiplicity[p, q] == max(mult[t.degrees == p + q])


@pytest.mark.parametrize("n,d", [(2, 3), (3, 4)])
def test_shift_tables(n, d):
    t = basis(n, d)
    for v in range(n):
        unit_v = np.eye(n, dtype=int)[v]
        for k, (r, lo, w) in enumerate(zip(t.raised(v), t.lowered(v), t.without(v))):
            e = t.exponents[k]
            if t.degrees[k] < d:
                assert (t.exponents[r] == e + unit_v).all()
            else:
                assert r == -1
            if e[v]:
                assert (t.exponents[lo] == e - unit_v).all()
            else:
                assert lo == -1
            f = e.copy()
            f[v] = 0
            assert (t.exponents[w] == f).all()


def test_bad_table_shape():
    with pytest.raises(ValueError, match="nvars, order, extra >= 0"):
        basis(-1, 2)
    t = basis(2, 2)
    with pytest.raises(ValueError, match="summing to at most 2"):
        t.index([[2, 1]])
    with pytest.raises(ValueError):
        t.exponents[0, 0] = 1  # shared tables are read-only


# ---------------------------------------------------------------- bounds


def test_even_powers_are_non_negative():
    t = basis(1, 4)
    assert poly.range_bound(np.array([0.0, 0.0, 1.0, 0.0, 0.0]), t) == (0.0, 1.0)
    assert poly.range_bound(np.array([0.0, 0.0, 0.0, 0.0, -2.0]), t) == (-2.0, 0.0)
    lo, hi = poly.homogeneous_bounds(np.array([3.0, 0.0, 1.0, 0.0, 0.0]), t)
    assert (lo[0], hi[0], lo[2], hi[2]) == (3.0, 3.0, 0.0, 1.0)
    plo, phi = poly.power_bounds(np.array([-1.0]), np.array([1.0]), 4)
    assert plo.tolist() == [[1.0, -1.0, 0.0, -1.0, 0.0]] and phi[0, 2] >= 1.0


@settings(max_examples=150, deadline=None)
@given(polys(), st.data())
def test_range_and_homogeneous_bounds_enclose(tc, data):
    table, c = tc
    x = data.draw(st.lists(unit, min_size=table.nvars, max_size=table.nvars))
    lo, hi = poly.range_bound(c, table)
    assert inside(lo, hi, exact_value(c, table, x))
    hlo, hhi = poly.homogeneous_bounds(c, table)
    for k in range(table.order + 1):
        part = np.where(table.degrees == k, c, 0.0)
        assert inside(hlo[k], hhi[k], exact_value(part, table, x))


@settings(max_examples=150, deadline=None)
@given(polys(), st.data())
def test_box_bounds_enclose(tc, data):
    table, c = tc
    n = table.nvars
    ends = [sorted(data.draw(st.lists(unit, min_size=2, max_size=2))) for _ in range(n)]
    t = data.draw(st.lists(st.fractions(0, 1), min_size=n, max_size=n))
    x = [Fraction(a) + s * (Fraction(b) - Fraction(a)) for (a, b), s in zip(ends, t)]
    lo, hi = poly.box_bounds(c, table, [[a for a, _ in ends]], [[b for _, b in ends]])
    assert inside(lo[0], hi[0], exact_value(c, table, x))
    # a point is a degenerate box
    pts = [float(a) for a, _ in ends]
    plo, phi = poly.box_bounds(c, table, [pts], [pts])
    assert inside(plo[0], phi[0], exact_value(c, table, pts))


@settings(max_examples=150, deadline=None)
@given(polys(), st.data())
def test_point_bounds_enclose(tc, data):
    table, c = tc
    xs = [data.draw(st.lists(unit, min_size=table.nvars, max_size=table.nvars)) for _ in range(3)]
    with np.errstate(over="ignore", invalid="ignore"):
        lo, hi = poly.point_bounds(c, table, xs)
    for x, a, b in zip(xs, lo, hi):
        assert inside(a, b, exact_value(c, table, x))
    assert lo.shape == (3,)


def test_point_bounds_are_tight():
    table = basis(6, 8)
    c = np.random.default_rng(2).uniform(-1, 1, table.size)
    x = np.random.default_rng(3).uniform(-1, 1, (5, 6))
    lo, hi = poly.point_bounds(c, table, x)
    blo, bhi = poly.box_bounds(c, table, x, x)
    assert ((hi - lo) < 1e-10).all() and ((hi - lo) <= 1.01 * (bhi - blo)).all()


@settings(max_examples=200, deadline=None)
@given(unit, unit, st.fractions(0, 1), st.integers(0, 9))
def test_power_bounds_enclose(a, b, t, e):
    lo, hi = min(a, b), max(a, b)
    x = Fraction(lo) + t * (Fraction(hi) - Fraction(lo))
    plo, phi = poly.power_bounds(np.array(lo), np.array(hi), 9)
    assert inside(plo[e], phi[e], x ** e)
    if e % 2 == 0:
        assert plo[e] >= 0


@settings(max_examples=200, deadline=None)
@given(st.lists(coef, min_size=0, max_size=12))
def test_sum_bounds_enclose(xs):
    lo, hi = poly.sum_bounds(np.array(xs, dtype=np.float64))
    assert inside(lo, hi, sum((Fraction(v) for v in xs), Fraction(0)))


def test_sum_bounds_catastrophic_cancellation():
    xs = np.array([1e16, 1.0, -1e16, 1.0, 2.0**-60])
    lo, hi = poly.sum_bounds(xs)
    assert inside(lo, hi, Fraction(2) + Fraction(2) ** -60)


def test_imul_zero_times_infinity_is_zero():
    lo, hi = imul(np.array(0.0), np.array(0.0), np.array(-np.inf), np.array(np.inf))
    assert (float(lo), float(hi)) == (0.0, 0.0)
    lo, hi = imul(np.array(0.0), np.array(2.0), np.array(-np.inf), np.array(1.0))
    assert float(lo) == -np.inf and 2.0 <= float(hi) <= np.nextafter(2.0, 3.0)


@settings(max_examples=150, deadline=None)
@given(st.lists(coef, min_size=1, max_size=10), coef)
def test_rounding_bound_covers_one_operation(xs, s):
    a = np.array(xs)
    with np.errstate(over="ignore"):
        c = a * s
    if not np.isfinite(c).all():
        return
    err = sum((abs(Fraction(float(v)) * Fraction(s) - Fraction(float(w))) for v, w in zip(a, c)), Fraction(0))
    assert err <= Fraction(float(poly.rounding_bound(c)))


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_mul_encloses_the_exact_product(data):
    table, a = data.draw(polys())
    b = np.array(data.draw(st.lists(coef, min_size=table.size, max_size=table.size)))
    x = data.draw(st.lists(unit, min_size=table.nvars, max_size=table.nvars))
    with np.errstate(over="ignore", invalid="ignore"):
        c, err, tlo, thi, (alo, ahi), (blo, bhi) = poly.mul(a, b, table)
    if not np.isfinite(c).all():
        return  # an overflowed coefficient: the Taylor model becomes "anything"
    av, bv = exact_value(a, table, x), exact_value(b, table, x)
    assert inside(alo, ahi, av) and inside(blo, bhi, bv)
    gap = av * bv - exact_value(c, table, x)
    if not np.isfinite(err):
        return
    e = Fraction(float(err))
    assert float(tlo) == -np.inf or Fraction(float(tlo)) - e <= gap
    assert float(thi) == np.inf or gap <= Fraction(float(thi)) + e


@pytest.mark.parametrize("n,d", [(2, 3), (4, 2), (5, 3)])
def test_mul_coefficients_are_the_recursive_sums_in_table_order(n, d):
    # the error bound assumes recursive summation from +0; the coefficients must be exactly those sums
    table = basis(n, d)
    left, right, row = table.pairs
    rng = np.random.default_rng(n * 10 + d)
    for _ in range(20):
        a = rng.standard_normal(table.size) * 10.0 ** rng.integers(-20, 20, table.size)
        b = rng.standard_normal(table.size) * 10.0 ** rng.integers(-20, 20, table.size)
        a[rng.random(table.size) < 0.2] = -0.0
        expected = [0.0] * table.size
        for i, j, k in zip(left.tolist(), right.tolist(), row.tolist()):
            expected[k] = expected[k] + float(a[i]) * float(b[j])
        c = poly.mul(a, b, table)[0]
        assert np.array_equal(c.view(np.int64), np.array(expected).view(np.int64))


def test_mul_error_is_tiny_for_ordinary_coefficients():
    table = basis(3, 4)
    rng = np.random.default_rng(1)
    a, b = rng.uniform(-1, 1, table.size), rng.uniform(-1, 1, table.size)
    _, err, _, _, _, _ = poly.mul(a, b, table)
    scale = float(np.abs(a).sum() * np.abs(b).sum())
    assert 0 < err < 64 * U * scale


def test_range_of_the_paper_polynomial_is_tight():
    # p1 = 0.6 x1^2 - 0.5 x1 + 0.4 x2 + 1.7: min at x1 = 5/12, x2 = -1 is 1.7 - 0.25/2.4 - 0.4
    t = basis(2, 2)
    c = np.array([1.7, -0.5, 0.4, 0.6, 0.0, 0.0])
    lo, hi = poly.range_bound(c, t)
    true_min = exact_value(c, t, [Fraction(5, 12), -1])
    assert Fraction(float(lo)) <= true_min and float(lo) > float(true_min) - 1e-15
    assert Fraction(float(hi)) >= exact_value(c, t, [-1, 1]) and float(hi) < 3.2 + 1e-15


@settings(max_examples=200, deadline=None)
@given(coef, coef, st.fractions(-1, 1))
def test_quadratic_terms_enclose_their_vertex(a, b, t):
    table = basis(1, 2)
    c = np.array([0.0, a, b])
    with np.errstate(over="ignore", invalid="ignore"):
        lo, hi = poly.range_bound(c, table)
    points = [Fraction(-1), Fraction(1), t]
    if b != 0 and abs(a) <= 2 * abs(b):
        points.append(-Fraction(a) / (2 * Fraction(b)))
    for x in points:
        assert inside(lo, hi, Fraction(a) * x + Fraction(b) * x * x)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(coef, coef), min_size=1, max_size=8))
def test_quadratic_ranges_are_the_scalar_ranges_bit_for_bit(pairs):
    a = [p[0] for p in pairs] + [0.0, -0.0, 1.0, 2.0, 1e300]
    b = [p[1] for p in pairs] + [1.0, -1.0, -0.5, 1.0, 1e300]
    for x, y in ((a, b), (a + [1.7e308], b + [1.7e308])):  # the second overflows a sum: the scalar path
        lo, hi = poly._quadratic_ranges(np.array(x), np.array(y))
        expected = [poly._quadratic_range(u, v) for u, v in zip(x, y)]
        assert [(repr(u), repr(v)) for u, v in zip(lo, hi)] == [(repr(u), repr(v)) for u, v in expected]


@settings(max_examples=200, deadline=None)
@given(st.lists(coef, min_size=0, max_size=12))
def test_fsum_bounds_enclose_within_one_ulp(xs):
    lo, hi = poly.fsum_bounds(xs)
    exact = sum((Fraction(v) for v in xs), Fraction(0))
    assert inside(lo, hi, exact)
    if np.isfinite(lo) and np.isfinite(hi):
        assert hi == lo or hi == np.nextafter(lo, np.inf)
        if Fraction(lo) == exact:
            assert lo == hi
