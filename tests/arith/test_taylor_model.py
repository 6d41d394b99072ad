"""Soundness of fmireach.arith.TaylorModel, zero slack.

Every test draws Taylor models, a point x of the domain and a function f of each
model (its polynomial plus a constant inside its remainder), computes the true
result at x exactly (``fractions.Fraction``) or with mpmath (50 digits or more), and
checks that it minus the result's polynomial at x (exact) lies in the result's
remainder.
"""

import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from fmireach.arith import poly
from fmireach.arith.basis import basis
from fmireach.arith.interval import Interval
from fmireach.arith.taylor_model import TaylorModel, compose
from fmireach.errors import DomainError

mpmath.mp.dps = 50

coef = st.one_of(
    st.floats(-4, 4),
    st.just(0.0),
    st.floats(-1e300, 1e300),
    st.floats(-1e-300, 1e-300),
    st.sampled_from([1e300, -1e300, 5e-324, 2.0**-1070, 1.0 + 2**-52, -(1.0 - 2**-53), 1e16]),
)
small_coef = st.one_of(st.floats(-1, 1), st.just(0.0), st.floats(-1e-300, 1e-300), st.sampled_from([1e-17, 0.5]))
unit = st.one_of(st.floats(-1.0, 1.0), st.sampled_from([-1.0, 0.0, 1.0, 0.5, -2.0**-30]))
SETTINGS = settings(max_examples=60, deadline=None)


@st.composite
def shapes(draw):
    return draw(st.integers(1, 3)), draw(st.integers(1, 4))


@st.composite
def tms(draw, shape, coefficients=coef, rem=1.0):
    n, d = shape
    size = basis(n, d).size
    c = draw(st.lists(coefficients, min_size=size, max_size=size))
    a, b = sorted(draw(st.lists(st.floats(-rem, rem), min_size=2, max_size=2)))
    return TaylorModel(c, Interval(a, b), n, d)


@st.composite
def members(draw, tm):
    """Return a function of the model as (model, r): f(x) = p(x) + r with r in the remainder."""
    t = draw(st.fractions(0, 1))
    lo, hi = Fraction(float(tm.remainder.lo)), Fraction(float(tm.remainder.hi))
    return lo + t * (hi - lo)


def p_exact(tm, x) -> Fraction:
    xf = [Fraction(v) for v in x]
    total = Fraction(0)
    for c, e in zip(tm.coeffs, tm.exponents):
        if c:
            term = Fraction(float(c))
            for v, k in zip(xf, e):
                if k:
                    term *= v ** int(k)
            total += term
    return total


def f_exact(tm, r, x) -> Fraction:
    return p_exact(tm, x) + r


def encloses(tm, x, value) -> bool:
    """Return whether value - p(x) lies in the remainder (exact for Fractions, 50 digits for mpf)."""
    lo, hi = float(tm.remainder.lo), float(tm.remainder.hi)
    if isinstance(value, Fraction):
        gap = value - p_exact(tm, x)
        return (lo == -math.inf or Fraction(lo) <= gap) and (hi == math.inf or gap <= Fraction(hi))
    p = p_exact(tm, x)
    gap = value - mpmath.mpf(p.numerator) / p.denominator
    return (lo == -math.inf or mpmath.mpf(lo) <= gap) and (hi == math.inf or gap <= mpmath.mpf(hi))


def in_interval(iv: Interval, v: Fraction) -> bool:
    lo, hi = float(iv.lo), float(iv.hi)
    return (lo == -math.inf or Fraction(lo) <= v) and (hi == math.inf or v <= Fraction(hi))


def mp(v: Fraction):
    return mpmath.mpf(v.numerator) / v.denominator


def encloses_f(tm, x, f, arg: Fraction) -> bool:
    """Return whether f(arg) - p(x) lies in the remainder, f evaluated by mpmath.

    At least 50 digits; more when the rationals involved carry more bits (an
    argument 1 + 1e-57 needs them), so the comparison is decided correctly.
    """
    ends = [Fraction(float(e)) for e in (tm.remainder.lo, tm.remainder.hi) if math.isfinite(float(e))]
    bits = max(max(v.numerator.bit_length(), v.denominator.bit_length()) for v in [arg, p_exact(tm, x), *ends])
    with mpmath.workprec(max(170, bits + 128)):
        return encloses(tm, x, f(mp(arg)))


def point(data, n):
    return data.draw(st.lists(unit, min_size=n, max_size=n))


# ---------------------------------------------------------------- constructors and accessors


def test_constructors_and_accessors():
    tm = TaylorModel.variable(1, 3, 4)
    assert tm.linear_coefficients().tolist() == [0.0, 1.0, 0.0]
    assert tm.remainder == Interval(0.0) and tm.constant_term == 0.0
    c = TaylorModel.constant(Interval(1.0, 3.0), 2, 3)
    assert c.constant_term == 2.0 and c.remainder == Interval(-1.0, 1.0)
    assert TaylorModel.constant(2.5, 2, 3).remainder == Interval(0.0)
    q = TaylorModel.variable(0, 2, 3) * TaylorModel.variable(1, 2, 3) * 3.0 + 1.0
    nl = q.nonlinear_part()
    assert nl.constant_term == 0.0 and nl.remainder == Interval(0.0) and nl.coeffs[4] == q.coeffs[4]
    exact = TaylorModel.affine(2.0, 3.0, 1, 2, 3)
    assert exact.coeffs[:3].tolist() == [2.5, 0.0, 0.5] and exact.remainder == Interval(0.0)
    third = TaylorModel.affine(Fraction(1, 3), Fraction(2, 3), 0, 2, 3)
    m, r = Fraction(third.constant_term), Fraction(float(third.coeffs[1]))
    assert m - r + Fraction(float(third.remainder.lo)) <= Fraction(1, 3)
    assert Fraction(2, 3) <= m + r + Fraction(float(third.remainder.hi))
    with pytest.raises(ValueError, match="needs 10 coefficients"):
        TaylorModel(np.zeros(3), 0.0, 2, 3)


@given(st.floats(-1e6, 1e6), st.floats(0, 1e6), st.integers(0, 2))
@SETTINGS
def test_affine_covers_the_interval(lo, width, i):
    hi = lo + width
    tm = TaylorModel.affine(lo, hi, i, 3, 2)
    m, r = Fraction(tm.constant_term), Fraction(float(tm.coeffs[1 + i]))
    rl, rh = Fraction(float(tm.remainder.lo)), Fraction(float(tm.remainder.hi))
    assert m - abs(r) + rl <= Fraction(lo) and Fraction(hi) <= m + abs(r) + rh
    assert float(tm.remainder.hi) - float(tm.remainder.lo) <= 4 * np.spacing(max(abs(lo), abs(hi), 1e-300))


def test_shape_mismatch_is_a_clear_error():
    a, b = TaylorModel.variable(0, 2, 3), TaylorModel.variable(0, 3, 3)
    with pytest.raises(ValueError, match="different shapes"):
        a + b
    with pytest.raises(ValueError, match="different shapes"):
        a * b.with_order(2)


# ---------------------------------------------------------------- arithmetic


@SETTINGS
@given(st.data())
def test_add_sub_mul_neg(data):
    shape = data.draw(shapes())
    a, b = data.draw(tms(shape)), data.draw(tms(shape))
    ra, rb = data.draw(members(a)), data.draw(members(b))
    x = point(data, shape[0])
    fa, fb = f_exact(a, ra, x), f_exact(b, rb, x)
    with np.errstate(all="ignore"):
        assert encloses(a + b, x, fa + fb)
        assert encloses(a - b, x, fa - fb)
        assert encloses(a * b, x, fa * fb)
        assert encloses(-a, x, -fa)
        assert encloses(a.square(), x, fa * fa)


@SETTINGS
@given(st.data())
def test_cancellation(data):
    shape = data.draw(shapes())
    a = data.draw(tms(shape))
    tiny = data.draw(st.floats(-1e-12, 1e-12))
    b = -a + tiny
    ra, rb = data.draw(members(a)), data.draw(members(b))
    x = point(data, shape[0])
    assert encloses(a + b, x, f_exact(a, ra, x) + f_exact(b, rb, x))


@SETTINGS
@given(st.data())
def test_mixed_with_numbers_and_intervals(data):
    shape = data.draw(shapes())
    a = data.draw(tms(shape))
    ra = data.draw(members(a))
    s = data.draw(coef)
    lo, hi = sorted(data.draw(st.lists(st.floats(-100, 100), min_size=2, max_size=2)))
    t = data.draw(st.fractions(0, 1))
    v = Fraction(lo) + t * (Fraction(hi) - Fraction(lo))
    iv = Interval(lo, hi)
    x = point(data, shape[0])
    fa = f_exact(a, ra, x)
    with np.errstate(all="ignore"):
        for res, true in [(a + s, fa + Fraction(s)), (s + a, fa + Fraction(s)), (a - s, fa - Fraction(s)),
                          (s - a, Fraction(s) - fa), (a * s, fa * Fraction(s)), (s * a, fa * Fraction(s)),
                          (np.float64(s) * a, fa * Fraction(s)),
                          (a + iv, fa + v), (iv + a, fa + v), (a - iv, fa - v), (iv - a, v - fa),
                          (a * iv, fa * v), (iv * a, fa * v), (a * 3, fa * 3), (a + 7, fa + 7)]:
            assert encloses(res, x, true)
        if s != 0:
            assert encloses(a / s, x, fa / Fraction(s))
        if lo > 0 or (lo < 0 < hi and v != 0):  # a divisor straddling 0: still an enclosure
            assert encloses(a / iv, x, fa / v)
    with pytest.raises(DomainError, match="divisor"):
        a / Interval(0.0)


def positive(tm, margin):
    """Return tm shifted so its range starts at ``margin`` (the shift is a TM operation itself)."""
    lo = float(tm.bound().lo)
    assume(math.isfinite(lo))
    out = tm + (margin - lo)
    assume(float(out.bound().lo) > 0 and math.isfinite(float(out.bound().hi)))
    return out


@SETTINGS
@given(st.data())
def test_integer_powers(data):
    shape = data.draw(shapes())
    a = data.draw(tms(shape, small_coef, rem=0.01))
    ra = data.draw(members(a))
    x = point(data, shape[0])
    fa = f_exact(a, ra, x)
    for k in range(0, 6):
        assert encloses(a ** k, x, fa ** k)
    b = positive(a, data.draw(st.sampled_from([1e-3, 0.5, 2.0])))
    fb = f_exact(b, data.draw(members(b)), x)
    for k in (-1, -2, -3):
        assert encloses(b ** k, x, fb ** k)
    assert encloses(1.5 / b, x, Fraction(1.5) / fb)
    assert encloses(a / b, x, fa / fb)


# ---------------------------------------------------------------- elementary functions

FUNCS = {
    "exp": (mpmath.exp, None),
    "sin": (mpmath.sin, None),
    "cos": (mpmath.cos, None),
    "atan": (mpmath.atan, None),
    "tanh": (mpmath.tanh, None),
    "sigmoid": (lambda v: 1 / (1 + mpmath.exp(-v)), None),
    "log": (mpmath.log, "positive"),
    "sqrt": (mpmath.sqrt, "positive"),
    "reciprocal": (lambda v: 1 / v, "positive"),
    "tan": (mpmath.tan, "tan"),
}


@pytest.mark.parametrize("name", sorted(FUNCS))
@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_functions_enclose(name, data):
    f, domain = FUNCS[name]
    shape = data.draw(shapes())
    a = data.draw(tms(shape, small_coef, rem=0.01))
    scale = data.draw(st.sampled_from([0.05, 0.3, 1.0, 3.0]))
    a = a * scale
    if domain == "positive":
        a = positive(a, data.draw(st.sampled_from([1e-6, 1e-2, 0.5, 5.0])))
    elif domain == "tan":
        b = a.bound()
        assume(float(b.hi) - float(b.lo) < 3.0)
        a = a + (0.0 - float(b.mid()))
    else:
        a = a + data.draw(st.floats(-5, 5))
    x = point(data, shape[0])
    fa = f_exact(a, data.draw(members(a)), x)
    try:
        res = getattr(a, name)()
    except DomainError:
        assert domain == "tan"  # the range came too close to a pole to be proved free of it
        return
    assert encloses_f(res, x, f, fa)
    assert math.isfinite(float(res.remainder.lo)) and math.isfinite(float(res.remainder.hi))


def test_function_domains():
    x = TaylorModel.variable(0, 2, 4)
    with pytest.raises(DomainError, match="log"):
        (x + 1.0).log()
    with pytest.raises(DomainError, match="reciprocal"):
        (x * 0.5).reciprocal()
    with pytest.raises(DomainError, match="sqrt"):
        (x + 0.5).sqrt()
    with pytest.raises(DomainError, match="tan"):
        (x * 0.1 + 1.55).tan()
    with pytest.raises(DomainError, match="pow"):
        (x + 0.5).pow(0.25)
    with pytest.raises(DomainError, match="pow"):
        (x + 1.0).pow(-0.5)
    with pytest.raises(DomainError, match="domain"):
        x.evaluate([1.5, 0.0])
    # a range touching 0 still has a (coarse) square root
    r = (x * 0.5 + 0.5).sqrt()
    assert encloses(r, [0.3, 0.0], mpmath.sqrt(mpmath.mpf("0.65")))
    assert encloses((x + 1.0).pow(0.25), [-1.0, 0.0], mpmath.mpf(0))


def test_wide_arguments_fall_back_to_the_range():
    # an expansion of sin around 0 over [-100, 100] is useless; the constant [-1, 1] is the model
    s = (TaylorModel.variable(0, 1, 6) * 100.0).sin()
    assert s.remainder == Interval(-1.0, 1.0) and not s.coeffs.any()


@pytest.mark.parametrize("name,scale,gap", [("log", 1e-3, 1e-7), ("reciprocal", 1e-3, 1e-6),
                                            ("sqrt", 1e-8, 1e-13), ("tan", 1e-3, 1e-6)])
def test_near_singularities(name, scale, gap):
    # the range [shift - 1.1 scale, shift + 1.1 scale] ends ``gap`` before the singularity
    f = FUNCS[name][0]
    shift = 1.1 * scale + gap if name != "tan" else math.pi / 2 - 1.1 * scale - gap
    a = TaylorModel.variable(0, 2, 5) * scale + TaylorModel.variable(1, 2, 5) * (scale / 10) + shift
    res = getattr(a, name)()
    for x in ([1.0, 1.0], [-1.0, -1.0], [0.3, -0.7], [-1.0, 0.0]):
        assert encloses_f(res, x, f, f_exact(a, Fraction(float(a.remainder.lo)), x))
        assert encloses_f(res, x, f, f_exact(a, Fraction(float(a.remainder.hi)), x))


@SETTINGS
@given(st.data())
def test_real_powers(data):
    shape = data.draw(shapes())
    a = positive(data.draw(tms(shape, small_coef, rem=0.01)), data.draw(st.sampled_from([0.01, 1.0, 10.0])))
    r = data.draw(st.floats(-3, 3).filter(lambda v: not float(v).is_integer()))
    x = point(data, shape[0])
    fa = f_exact(a, data.draw(members(a)), x)
    assert encloses_f(a ** r, x, lambda v: v ** mpmath.mpf(r), fa)
    assert encloses(a.pow(2.0), x, fa ** 2)


def test_expansion_is_tight_for_the_exponential():
    x = TaylorModel.variable(0, 1, 8)
    e = x.exp()
    assert np.allclose(e.coeffs, [1 / math.factorial(j) for j in range(9)], rtol=1e-14, atol=0)
    # the Lagrange term exp(ξ)/9! x^9, ξ, x in [-1, 1], plus rounding
    assert float(e.remainder.hi) - float(e.remainder.lo) < 2 * math.e / math.factorial(9) * (1 + 1e-9)
    s = (x * 0.1).sin()
    # the Lagrange term sin^(9)(ξ)/9! (0.1 x)^9 plus the rounding of the coefficients
    assert float(s.remainder.hi) - float(s.remainder.lo) < 2 * 0.1**9 / math.factorial(9) + 4e-16


@SETTINGS
@given(st.data())
def test_compose(data):
    shape = data.draw(shapes())
    a = data.draw(tms(shape, small_coef, rem=0.01))
    k = data.draw(st.integers(0, 6))
    ends = [sorted(data.draw(st.lists(st.floats(-10, 10), min_size=2, max_size=2))) for _ in range(k + 1)]
    g = Interval([lo for lo, _ in ends], [hi for _, hi in ends])
    rem = sorted(data.draw(st.lists(st.floats(-1, 1), min_size=2, max_size=2)))
    picks = [data.draw(st.fractions(0, 1)) for _ in range(k + 2)]
    gj = [Fraction(lo) + t * (Fraction(hi) - Fraction(lo)) for (lo, hi), t in zip(ends, picks)]
    r = Fraction(rem[0]) + picks[-1] * (Fraction(rem[1]) - Fraction(rem[0]))
    x = point(data, shape[0])
    h = f_exact(a, data.draw(members(a)), x) - Fraction(a.constant_term)
    true = sum((c * h ** j for j, c in enumerate(gj)), Fraction(0)) + r
    assert encloses(compose(g, Interval(*rem), a), x, true)
    floats = [float(lo) for lo, _ in ends]
    true_f = sum((Fraction(c) * h ** j for j, c in enumerate(floats)), Fraction(0))
    assert encloses(compose(floats, 0.0, a), x, true_f)


# ---------------------------------------------------------------- bounds, truncation, evaluation


@SETTINGS
@given(st.data())
def test_bounds_truncation_and_orders(data):
    shape = data.draw(shapes())
    a = data.draw(tms(shape))
    ra = data.draw(members(a))
    x = point(data, shape[0])
    fa = f_exact(a, ra, x)
    assert in_interval(a.bound(), fa)
    assert in_interval(a.polynomial_bound(), p_exact(a, x))
    k = data.draw(st.integers(0, shape[1]))
    assert encloses(a.truncate(k), x, fa)
    lower = a.with_order(k)
    assert lower.order == k and encloses(lower, x, fa)
    higher = a.with_order(shape[1] + 2)
    assert higher.order == shape[1] + 2 and encloses(higher, x, fa) and p_exact(higher, x) == p_exact(a, x)
    assert encloses(a.copy(), x, fa)


@SETTINGS
@given(st.data())
def test_evaluate_points_and_boxes(data):
    shape = data.draw(shapes())
    n = shape[0]
    a = data.draw(tms(shape))
    ra = data.draw(members(a))
    xs = [point(data, n) for _ in range(3)]
    many = a.evaluate(np.array(xs))
    assert many.shape == (3,)
    for i, x in enumerate(xs):
        fa = f_exact(a, ra, x)
        one = a.evaluate(x)
        assert one.shape == ()
        assert in_interval(one, fa) and in_interval(many[i], fa)
    ends = [sorted(data.draw(st.lists(unit, min_size=2, max_size=2))) for _ in range(n)]
    ts = [data.draw(st.fractions(0, 1)) for _ in range(n)]
    x = [Fraction(lo) + t * (Fraction(hi) - Fraction(lo)) for (lo, hi), t in zip(ends, ts)]
    box = a.evaluate_box(Interval([lo for lo, _ in ends], [hi for _, hi in ends]))
    fa = p_exact(a, x) + ra
    assert in_interval(box, fa)
    # rational points that floats cannot hold are enclosed, not rounded
    assert in_interval(a.evaluate(np.array(x, dtype=object)), fa)
    assert in_interval(a.evaluate(np.array([x, x], dtype=object))[1], fa)


# ---------------------------------------------------------------- substitution and calculus


@SETTINGS
@given(st.data())
def test_substitute_and_drop(data):
    shape = data.draw(shapes())
    n = shape[0]
    a = data.draw(tms(shape))
    ra = data.draw(members(a))
    i = data.draw(st.integers(0, n - 1))
    lo, hi = sorted(data.draw(st.lists(unit, min_size=2, max_size=2)))
    t = data.draw(st.fractions(0, 1))
    v = Fraction(lo) + t * (Fraction(hi) - Fraction(lo))
    x = point(data, n)
    xv = list(x)
    xv[i] = v
    true = f_exact(a, ra, xv)
    with np.errstate(all="ignore"):
        s_iv = a.substitute(i, Interval(lo, hi))
        s_pt = a.substitute(i, lo)
    assert encloses(s_iv, x, true)
    xl = list(x)
    xl[i] = lo
    assert encloses(s_pt, x, f_exact(a, ra, xl))
    e = s_iv.exponents
    assert not s_iv.coeffs[e[:, i] > 0].any()
    if n > 1:
        d = s_iv.drop_variable(i)
        assert d.nvars == n - 1 and encloses(d, [x[j] for j in range(n) if j != i], true)


def test_drop_variable_refuses_a_present_variable():
    with pytest.raises(ValueError, match="still appears"):
        TaylorModel.variable(1, 2, 2).drop_variable(1)


@SETTINGS
@given(st.data())
def test_embed_is_exact(data):
    shape = data.draw(shapes())
    n = shape[0]
    a = data.draw(tms(shape))
    new_n = n + data.draw(st.integers(0, 2))
    index_map = data.draw(st.permutations(range(new_n)))[:n]
    e = a.embed(new_n, index_map)
    x = point(data, n)
    y = [0.25] * new_n
    for j, k in enumerate(index_map):
        y[k] = x[j]
    assert p_exact(e, y) == p_exact(a, x) and e.remainder == a.remainder


@SETTINGS
@given(st.data())
def test_derivative_integrate_scale(data):
    shape = data.draw(shapes())
    n = shape[0]
    a = data.draw(tms(shape))
    ra = data.draw(members(a))
    i = data.draw(st.integers(0, n - 1))
    x = point(data, n)
    exps = a.exponents
    xf = [Fraction(v) for v in x]

    def mono(e):
        out = Fraction(1)
        for v, k in zip(xf, e):
            out *= v ** int(k)
        return out

    deriv = sum((Fraction(float(c)) * int(e[i]) * mono(e - np.eye(n, dtype=int)[i])
                 for c, e in zip(a.coeffs, exps) if c and e[i]), Fraction(0))
    assert encloses(a.derivative(i), x, deriv)
    # ∫_0^{x_i} (p + r) = P(x) + r x_i for the constant r of the remainder
    integral = sum((Fraction(float(c)) / (int(e[i]) + 1) * mono(e + np.eye(n, dtype=int)[i])
                    for c, e in zip(a.coeffs, exps) if c), Fraction(0)) + ra * xf[i]
    with np.errstate(all="ignore"):
        assert encloses(a.integrate(i), x, integral)
    f = data.draw(st.floats(-1, 1))
    xs = list(xf)
    xs[i] = Fraction(f) * xf[i]
    with np.errstate(all="ignore"):
        assert encloses(a.scale_variable(i, f), x, f_exact(a, ra, xs))
    with pytest.raises(DomainError):
        a.scale_variable(i, 1.5)


def test_integrate_closed_form():
    # ∫_0^x (1 + 2y) dy over x in [-1, 1], y the second variable: x + 2xy
    one = TaylorModel.constant(1.0, 2, 3)
    tm = (one + TaylorModel.variable(1, 2, 3) * 2.0).integrate(0)
    assert tm.coeffs.tolist()[:6] == [0.0, 1.0, 0.0, 0.0, 2.0, 0.0]
    assert tm.remainder == Interval(0.0)


def test_zero_variables_and_order_zero_behave_like_intervals():
    c = TaylorModel.constant(Interval(1.0, 2.0), 0, 3)
    for v in (Fraction(1), Fraction(3, 2), Fraction(2)):
        r = v - Fraction(c.constant_term)
        assert encloses(c * c, [], (Fraction(c.constant_term) + r) ** 2)
        assert encloses_f(c.exp(), [], mpmath.exp, v)
    z = TaylorModel([1.25], Interval(-0.25, 0.25), 2, 0)
    for v in (Fraction(1), Fraction(5, 4), Fraction(3, 2)):
        assert encloses_f(z.log(), [0.5, -0.5], mpmath.log, v)
        assert encloses(z ** -2, [0.0, 0.0], v ** -2)


def test_pickle_round_trip_is_exact_and_small():
    import pickle

    tm = (TaylorModel.variable(0, 6, 8) * 0.3 + 1.0).sin()
    _ = tm * tm  # builds the large product table
    data = pickle.dumps(tm)
    back = pickle.loads(data)
    assert len(data) < 2 * tm.coeffs.nbytes + 1000
    assert (back.coeffs == tm.coeffs).all() and back.remainder == tm.remainder
    assert back.exponents is tm.exponents and (back * back).remainder == (tm * tm).remainder


@pytest.mark.parametrize("name,shift", [("exp", 700.0), ("exp", 709.5), ("exp", -745.0), ("sin", 1e6),
                                        ("cos", 1e15), ("atan", 1e300), ("tanh", -1e300), ("sigmoid", 800.0),
                                        ("log", 1e300), ("sqrt", 1e-300), ("reciprocal", -1e-150)])
def test_functions_at_adversarial_magnitudes(name, shift):
    f = FUNCS[name][0]
    scale = min(0.5, abs(shift) / 4)
    a = TaylorModel.variable(0, 2, 4) * scale + TaylorModel.variable(1, 2, 4) * (scale / 8) + shift
    with np.errstate(all="ignore"):
        res = getattr(a, name)()
    for x in ([1.0, -1.0], [0.0, 0.0], [-0.5, 1.0]):
        for end in (a.remainder.lo, a.remainder.hi):
            assert encloses_f(res, x, f, f_exact(a, Fraction(float(end)), x))
