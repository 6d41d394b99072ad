"""Taylor-model kernels: every result encloses the exact real result (Fractions / mpmath, zero slack)."""

from fractions import Fraction

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from fmireach.errors import DomainError
from fmireach.arith import tmarray as tm
from fmireach.ode.jet import tm_function

mpmath.mp.dps = 50
B = tm.basis(2, 3)


def poly_value(b, c, xi):
    """Return the exact value (Fraction) of the polynomial with float coefficients ``c`` at ``xi``."""
    total = Fraction(0)
    for coef, e in zip(c.tolist(), b.exponents.tolist()):
        term = Fraction(coef)
        for v, k in zip(xi, e):
            term *= (v if isinstance(v, Fraction) else Fraction(v)) ** k
        total += term
    return total


def contains(b, tmodel, xi, exact):
    c, lo, hi = tmodel
    p = poly_value(b, np.asarray(c), xi)
    return p + Fraction(float(lo)) <= exact <= p + Fraction(float(hi))


@st.composite
def taylor_models(draw, b=B, scale=1.0):
    c = np.array(draw(st.lists(st.floats(-scale, scale), min_size=b.ncoef, max_size=b.ncoef)))
    lo = -draw(st.floats(0, 1e-3))
    hi = draw(st.floats(0, 1e-3))
    return c, lo, hi


points = st.tuples(st.floats(-1, 1), st.floats(-1, 1))
fractions01 = st.fractions(0, 1)


def pick(lo, hi, u):
    return Fraction(lo) + (Fraction(hi) - Fraction(lo)) * u


@settings(max_examples=60, deadline=None)
@given(taylor_models(), taylor_models(), points, fractions01, fractions01)
def test_product_encloses(a, b, xi, ua, ub):
    ea, eb = pick(a[1], a[2], ua), pick(b[1], b[2], ub)
    exact = (poly_value(B, a[0], xi) + ea) * (poly_value(B, b[0], xi) + eb)
    assert contains(B, tm.mul(B, *a, *b), xi, exact)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(taylor_models(), taylor_models(), st.integers(-5, 5)), min_size=1, max_size=4),
       points, fractions01)
def test_weighted_convolution_encloses(terms, xi, u):
    a = np.array([t[0][0] for t in terms])
    al, ah = np.array([t[0][1] for t in terms]), np.array([t[0][2] for t in terms])
    b = np.array([t[1][0] for t in terms])
    bl, bh = np.array([t[1][1] for t in terms]), np.array([t[1][2] for t in terms])
    w = np.array([float(t[2]) for t in terms])
    exact = sum(int(wj) * (poly_value(B, a[j], xi) + pick(al[j], ah[j], u)) * (poly_value(B, b[j], xi) + pick(bl[j], bh[j], 1 - u))
                for j, wj in enumerate(w))
    assert contains(B, tm.conv(B, a, al, ah, b, bl, bh, w), xi, exact)


@settings(max_examples=60, deadline=None)
@given(taylor_models(), taylor_models(), points, fractions01, st.floats(-3, 3), st.floats(0, 1), st.integers(1, 9))
def test_linear_kernels_enclose(a, b, xi, u, s, ds, k):
    va = poly_value(B, a[0], xi) + pick(a[1], a[2], u)
    vb = poly_value(B, b[0], xi) + pick(b[1], b[2], u)
    assert contains(B, tm.add(*a, *b), xi, va + vb)
    assert contains(B, tm.sub(*a, *b), xi, va - vb)
    assert contains(B, tm.neg(*a), xi, -va)
    assert contains(B, tm.div_int(*a, k), xi, va / k)
    for sv in (Fraction(s), Fraction(s) + Fraction(ds), Fraction(s) + Fraction(ds) / 3):
        assert contains(B, tm.scale(*a, s, s + ds), xi, va * sv) or sv > Fraction(s + ds)
    lo, hi = tm.bound(B, *a)
    assert Fraction(float(lo)) <= va <= Fraction(float(hi))


def test_constant_and_affine_enclose():
    c = tm.constant(B, 0.1, 0.3)
    for v in (Fraction(0.1), Fraction(0.3), Fraction(1, 5), Fraction(3, 10)):
        if Fraction(0.1) <= v <= Fraction(0.3):
            assert contains(B, c, (0, 0), v)
    coeffs, rlo, rhi = tm.affine(B, 0.1, 0.7, 1)
    mid, rad = Fraction(coeffs[0]), Fraction(coeffs[2])
    for x in (Fraction(0.1), Fraction(0.7), Fraction(2, 5), Fraction(7, 10)):
        if Fraction(0.1) <= x <= Fraction(0.7):
            xi = min(max((x - mid) / rad, Fraction(-1)), Fraction(1))
            assert contains(B, (coeffs, rlo, rhi), (0, xi), x)


def test_extra_variables_keep_first_order_cross_terms_and_drop_the_rest():
    b = tm.basis(1, 3, extra=2)
    assert b.plain == tm.basis(1, 3).ncoef and b.ncoef == b.plain + 2 + 2 * 1  # rho_j, then rho_j x_0
    rng = np.random.default_rng(3)
    for _ in range(30):
        a = (rng.uniform(-1, 1, b.ncoef), -1e-4, 1e-4)
        c = (rng.uniform(-1, 1, b.ncoef), 0.0, 2e-4)
        xi = tuple(rng.uniform(-1, 1, 3))
        exact = poly_value(b, a[0], xi) * (poly_value(b, c[0], xi) + Fraction(1, 10000))
        assert contains(b, tm.mul(b, *a, *c), xi, exact)


FUNCTIONS = {
    "exp": mpmath.exp, "log": mpmath.log, "sin": mpmath.sin, "cos": mpmath.cos, "tan": mpmath.tan,
    "atan": mpmath.atan, "tanh": mpmath.tanh, "sqrt": mpmath.sqrt, "recip": lambda v: 1 / v,
    "sigmoid": lambda v: 1 / (1 + mpmath.exp(-v)),
}


@pytest.mark.parametrize("kind", sorted(FUNCTIONS))
def test_functions_of_taylor_models_enclose(kind):
    rng = np.random.default_rng(7)
    for _ in range(8):
        c = np.zeros(B.ncoef)
        c[0] = rng.uniform(0.8, 1.2)
        c[1:] = rng.uniform(-0.05, 0.05, B.ncoef - 1)
        a = (c, -1e-3, 2e-3)
        r = tm_function(B, kind, *a)
        for _ in range(10):
            xi = tuple(rng.uniform(-1, 1, 2))
            e = pick(a[1], a[2], Fraction(rng.uniform()))
            x = poly_value(B, c, xi) + e
            exact = FUNCTIONS[kind](mpmath.mpf(x.numerator) / x.denominator)
            p = poly_value(B, r[0], xi)
            lo = mpmath.mpf((p + Fraction(float(r[1]))).numerator) / (p + Fraction(float(r[1]))).denominator
            hi = mpmath.mpf((p + Fraction(float(r[2]))).numerator) / (p + Fraction(float(r[2]))).denominator
            assert lo <= exact <= hi


def test_function_outside_its_domain_raises():
    c = np.zeros(B.ncoef)
    c[0], c[1] = 0.1, 0.5
    with pytest.raises(DomainError):
        tm_function(B, "log", c, 0.0, 0.0)
    with pytest.raises(DomainError):
        tm_function(B, "recip", c, 0.0, 0.0)


@st.composite
def sub_boxes(draw, n):
    """Return dyadic sub-boxes of [-1, 1]^n, as bisection makes them (depth 0..12 per side)."""
    lo, hi = [], []
    for _ in range(n):
        depth = draw(st.integers(0, 12))
        k = draw(st.integers(0, 2**depth - 1))
        lo.append(-1.0 + 2.0 * k / 2**depth)
        hi.append(-1.0 + 2.0 * (k + 1) / 2**depth)
    return np.array(lo), np.array(hi)


@pytest.mark.parametrize("nvars, order", [(2, 3), (4, 2), (2, 6)])
def test_restriction_to_a_sub_box_encloses(nvars, order):
    b = tm.basis(nvars, order)

    @settings(max_examples=40, deadline=None)
    @given(taylor_models(b, scale=8.0), sub_boxes(nvars), st.lists(st.fractions(-1, 1), min_size=nvars,
                                                                    max_size=nvars), fractions01)
    def run(a, box, y, u):
        lo, hi = box
        r = tm.restrict(b, a[0][None], np.array([a[1]]), np.array([a[2]]), lo, hi)
        xi = [(Fraction(l) + Fraction(h)) / 2 + (Fraction(h) - Fraction(l)) / 2 * v for l, h, v in zip(lo, hi, y)]
        exact = poly_value(b, a[0], xi) + pick(a[1], a[2], u)  # a member of the model at the point xi
        assert contains(b, (r[0][0], r[1][0], r[2][0]), y, exact)

    run()


def test_restriction_is_exact_on_the_whole_domain_up_to_rounding_and_refuses_bad_boxes():
    b = tm.basis(2, 2)
    c = np.array([[1.0, 0.5, -0.25, 0.125, 0.0, 2.0]])
    r = tm.restrict(b, c, np.array([-1e-3]), np.array([1e-3]), np.array([-1.0, -1.0]), np.array([1.0, 1.0]))
    assert np.array_equal(r[0], c) and r[1][0] <= -1e-3 and r[2][0] >= 1e-3 and r[2][0] - 1e-3 < 1e-12
    # x0 on [0, 1]: x0 = 0.5 + 0.5 y0, so x0^2 = 0.25 + 0.5 y0 + 0.25 y0^2 (exact binomial expansion)
    sq = np.zeros((1, b.ncoef))
    sq[0, 3] = 1.0
    r = tm.restrict(b, sq, np.zeros(1), np.zeros(1), np.array([0.0, -1.0]), np.array([1.0, 1.0]))
    assert r[0][0].tolist() == [0.25, 0.5, 0.0, 0.25, 0.0, 0.0]
    with pytest.raises(ValueError, match="not inside"):
        tm.restrict(b, sq, np.zeros(1), np.zeros(1), np.array([0.0, -1.0]), np.array([1.5, 1.0]))
    with pytest.raises(ValueError, match="dyadic"):
        tm.restrict(b, sq, np.zeros(1), np.zeros(1), np.array([0.1, -1.0]), np.array([0.7, 1.0]))
