"""Interval arithmetic encloses exact results: Fraction for + - * / and integer powers,
mpmath at 50 digits for the rest, zero slack; adversarial magnitudes, subnormals,
cancellation, singularities, divisors containing 0, huge trigonometric arguments."""

import math
import pickle
from fractions import Fraction

import mpmath
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from fmireach.arith import Interval
from fmireach.arith import interval as iv
from fmireach.errors import DomainError

mpmath.mp.dps = 50
MAX = float(np.finfo(np.float64).max)
HALF_PI = float(np.pi / 2)  # the float64 below pi/2

FINITE = st.floats(allow_nan=False, allow_infinity=False)
ADVERSARIAL = st.one_of(
    st.floats(-10.0, 10.0),
    FINITE,
    st.floats(-1e-300, 1e-300),  # includes subnormals
    st.floats(1e300, MAX),
    st.floats(-MAX, -1e300),
)


@st.composite
def boxes(draw, size, elements=ADVERSARIAL, unbounded=False):
    """Return ``(lo, pts, hi)``: interval ends and points of each interval (its ends among them).

    Rows are wide (three sorted draws), narrow (a few ulps: cancellation) or
    degenerate; with ``unbounded`` an end may become infinite.
    """
    lo, hi, pts = [], [], []
    for _ in range(size):
        kind = draw(st.sampled_from(["wide", "narrow", "degenerate"]))
        if kind == "wide":
            a, p, b = sorted(draw(st.lists(elements, min_size=3, max_size=3)))
        else:
            a = draw(elements)
            k = 0 if kind == "degenerate" else draw(st.integers(1, 6))
            with np.errstate(over="ignore"):
                ulp = float(MAX - np.nextafter(MAX, 0.0)) if abs(a) == MAX else float(np.spacing(abs(a)))
                step = k * ulp
                b = a + step
                if not math.isfinite(b):
                    a, b = a - step, a
                p = float(np.nextafter(a, b))
        here = [a, p, b]
        if unbounded and draw(st.booleans()):
            a = -math.inf
        if unbounded and draw(st.booleans()):
            b = math.inf
        lo.append(a)
        hi.append(b)
        pts.append(sorted(set(x for x in here if math.isfinite(x))))
    return np.array(lo), pts, np.array(hi)


def encloses(res, i, exact) -> bool:
    """Whether element ``i`` of ``res`` holds the exact value (a Fraction or an mpf)."""
    lo, hi = float(res.lo.flat[i]), float(res.hi.flat[i])
    if isinstance(exact, Fraction):
        return lo <= exact <= hi
    return mpmath.mpf(lo) <= exact <= mpmath.mpf(hi)


def assert_valid(res):
    assert not np.isnan(res.lo).any() and not np.isnan(res.hi).any()
    assert (res.lo <= res.hi).all()


SIZES = st.integers(1, 5)


# ---------------------------------------------------------------- + - * /


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_arithmetic_encloses_exact_fraction_results(data):
    n = data.draw(SIZES)
    unbounded = data.draw(st.booleans())
    alo, apts, ahi = data.draw(boxes(n, unbounded=unbounded))
    blo, bpts, bhi = data.draw(boxes(n, unbounded=unbounded))
    a, b = Interval(alo, ahi), Interval(blo, bhi)
    results = {"+": a + b, "-": a - b, "*": a * b}
    divisor_zero = (blo == 0) & (bhi == 0)
    if divisor_zero.any():
        with pytest.raises(DomainError, match="divisor"):
            a / b
    else:
        results["/"] = a / b
    for res in results.values():
        assert_valid(res)
    for i in range(n):
        for x in apts[i]:
            for y in bpts[i]:
                fx, fy = Fraction(x), Fraction(y)
                assert encloses(results["+"], i, fx + fy)
                assert encloses(results["-"], i, fx - fy)
                assert encloses(results["*"], i, fx * fy)
                if "/" in results and y != 0:
                    assert encloses(results["/"], i, fx / fy)


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_mixed_operands_numbers_and_arrays_both_sides(data):
    n = data.draw(SIZES)
    lo, pts, hi = data.draw(boxes(n))
    a = Interval(lo, hi)
    c = data.draw(ADVERSARIAL)
    arr = np.array(data.draw(st.lists(ADVERSARIAL, min_size=n, max_size=n)))
    fc = Fraction(c)
    ops = [
        (a + c, lambda x, i: x + fc), (c + a, lambda x, i: fc + x),
        (a - c, lambda x, i: x - fc), (c - a, lambda x, i: fc - x),
        (a * c, lambda x, i: x * fc), (np.float64(c) * a, lambda x, i: fc * x),
        (arr - a, lambda x, i: Fraction(arr[i]) - x), (a * arr, lambda x, i: x * Fraction(arr[i])),
    ]
    if c != 0:
        ops.append((a / c, lambda x, i: x / fc))
    for res, exact in ops:
        assert isinstance(res, Interval) and res.shape == (n,)
        for i in range(n):
            for x in pts[i]:
                assert encloses(res, i, exact(Fraction(x), i))
    if not ((lo <= 0) & (hi >= 0)).any():
        res = c / a
        for i in range(n):
            for x in pts[i]:
                assert encloses(res, i, fc / Fraction(x))


def test_exact_sums_stay_exact_and_cancellation_is_tight():
    one_up = 1.0 + 2.0**-52
    assert Interval(one_up) - Interval(1.0) == Interval(2.0**-52)
    assert Interval(2.0) + Interval(3.0) == Interval(5.0)
    d = Interval(1e16, 1e16 + 2) - Interval(1e16)
    assert d == Interval(0.0, 2.0)
    t = (Interval(1.0) + Interval(1e-17)) - Interval(1.0)
    assert t.contains(Interval(0.0, 1e-17)) and t.width() <= 2.0**-51


DIVISION_TABLE = [
    ((1, 2), (-1, 1), (-math.inf, math.inf)),
    ((1, 2), (0, 1), (1, math.inf)),
    ((-2, -1), (0, 1), (-math.inf, -1)),
    ((1, 2), (-1, 0), (-math.inf, -1)),
    ((-2, -1), (-1, 0), (1, math.inf)),
    ((-1, 1), (0, 1), (-math.inf, math.inf)),
    ((0, 0), (-1, 1), (0, 0)),
    ((0, 1), (0, 2), (-math.inf, math.inf)),
]


@pytest.mark.parametrize("a, b, hull", DIVISION_TABLE)
def test_division_by_intervals_containing_zero(a, b, hull):
    res = Interval(*a) / Interval(*b)
    assert res.contains(Interval(*hull)).all()
    # tight: finite ends are within one ulp of the closed-form hull
    for got, want in ((res.lo, hull[0]), (res.hi, hull[1])):
        if math.isinf(want):
            assert got == want
        else:
            assert abs(float(got) - want) <= np.spacing(abs(want))


def test_division_by_exact_zero_is_a_domain_error():
    with pytest.raises(DomainError, match=r"divisor \[0.0, 0.0\] at index \(1,\)"):
        Interval([1.0, 2.0]) / Interval([1.0, 0.0])
    with pytest.raises(DomainError):
        1.0 / Interval(0.0)


def test_unbounded_products_treat_zero_times_inf_as_zero():
    assert Interval(0.0) * Interval(-math.inf, math.inf) == Interval(0.0)
    assert (Interval(0.0, 1.0) * Interval(1.0, math.inf)) == Interval(0.0, math.inf)
    assert (Interval(1.0, math.inf) / Interval(1.0, math.inf)).contains(Interval(0.0, math.inf))
    big = Interval(1e308) * 10.0
    assert big.hi == math.inf and big.lo == MAX


# ---------------------------------------------------------------- powers


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_integer_powers_enclose_exact_fraction_results(data):
    n = data.draw(SIZES)
    k = data.draw(st.integers(-7, 9))
    small = st.one_of(st.floats(-10.0, 10.0), st.floats(-1e-60, 1e-60), st.floats(-1e40, 1e40))
    lo, pts, hi = data.draw(boxes(n, elements=small, unbounded=k >= 0))
    x = Interval(lo, hi)
    if k < 0 and ((lo == 0) & (hi == 0)).any():
        with pytest.raises(DomainError):
            x**k
        return
    res = x**k
    assert_valid(res)
    if k % 2 == 0:
        assert (res.lo >= 0).all()
    for i in range(n):
        for p in pts[i]:
            if k < 0 and p == 0:
                continue
            assert encloses(res, i, Fraction(p) ** k)


def test_even_powers_are_tight_and_non_negative():
    sq = Interval(-2.0, 1.0) ** 2
    assert sq.lo == 0.0 and sq.contains(4.0) and sq.hi <= np.nextafter(4.0, 5.0)
    assert Interval(-2.0, 1.0).square() == sq
    assert Interval(-3.0, -2.0) ** 2 == iv.square(Interval(-3.0, -2.0))
    assert (Interval(-3.0, -2.0) ** 2).lo > 0
    assert Interval(-1.0, 2.0) ** 0 == Interval(1.0)
    assert (Interval(-1.0, 2.0) ** -2).hi == math.inf
    assert Interval(-1.0, 2.0) ** -1 == Interval(-math.inf, math.inf)


POSITIVE = st.one_of(st.floats(0.0, 10.0), st.floats(0.0, 1e-300), st.floats(1e-10, 1e100))


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_real_powers_enclose_mpmath(data):
    n = data.draw(SIZES)
    r = data.draw(st.floats(-4.0, 4.0).filter(lambda v: not v.is_integer()))
    lo, pts, hi = data.draw(boxes(n, elements=POSITIVE))
    if r < 0:
        assume((lo > 0).all())
    x = Interval(lo, hi)
    res = x**r
    assert_valid(res)
    assert (res.lo >= 0).all()
    assert iv.pow(x, r) == res
    for i in range(n):
        for p in pts[i]:
            assert encloses(res, i, mpmath.power(mpmath.mpf(p), mpmath.mpf(r)))


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_interval_exponents_enclose_mpmath(data):
    n = data.draw(SIZES)
    lo, pts, hi = data.draw(boxes(n, elements=st.floats(1e-5, 1e5)))
    elo, epts, ehi = data.draw(boxes(n, elements=st.floats(-4.0, 4.0)))
    res = Interval(lo, hi) ** Interval(elo, ehi)
    assert_valid(res)
    for i in range(n):
        for p in pts[i]:
            for e in epts[i]:
                assert encloses(res, i, mpmath.power(mpmath.mpf(p), mpmath.mpf(e)))


def test_real_power_domain_errors():
    with pytest.raises(DomainError, match="power"):
        Interval(-1.0, 2.0) ** 0.5
    with pytest.raises(DomainError, match="power"):
        Interval(0.0, 2.0) ** -0.5
    assert (Interval(0.0, 4.0) ** 0.5).lo == 0.0
    assert (Interval(-2.0, 3.0) ** 3.0).contains(Interval(-8.0, 27.0))  # integral float: odd power


# ---------------------------------------------------------------- elementary functions

def _nearest_float_to(k, offset):
    with mpmath.workdps(400):
        return float((mpmath.mpf(k) + offset) * mpmath.pi)


# The floats nearest to zeros, extrema and poles of sin, cos and tan, small to huge.
NEAR_PI_MULTIPLE = st.builds(_nearest_float_to, st.one_of(st.integers(-20, 20), st.integers(-10**15, 10**15)),
                             st.sampled_from([0.0, 0.5]))
ANY_ARG = st.one_of(ADVERSARIAL, st.floats(1e14, 1e16), st.floats(-50.0, 50.0), st.floats(700.0, 750.0),
                    st.floats(-750.0, -700.0), NEAR_PI_MULTIPLE)
POS_ARG = st.one_of(st.floats(0.0, 10.0), st.floats(0.0, 1e-300), st.floats(0.0, MAX),
                    st.floats(0.5, 2.0))
FUNCTIONS = {
    # name: (mpmath function, argument strategy, range the result must stay in)
    "exp": (mpmath.exp, st.one_of(st.floats(-800.0, 800.0), ADVERSARIAL), (0.0, math.inf)),
    "log": (mpmath.log, POS_ARG.filter(lambda v: v > 0), (-math.inf, math.inf)),
    "sqrt": (mpmath.sqrt, POS_ARG, (0.0, math.inf)),
    "sin": (mpmath.sin, ANY_ARG, (-1.0, 1.0)),
    "cos": (mpmath.cos, ANY_ARG, (-1.0, 1.0)),
    "atan": (mpmath.atan, ANY_ARG, (-float(iv.PI_HI) / 2, float(iv.PI_HI) / 2)),
    "tanh": (mpmath.tanh, ANY_ARG, (-1.0, 1.0)),
    "sigmoid": (lambda v: 1 / (1 + mpmath.exp(-v)), ANY_ARG, (0.0, 1.0)),
}


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
def test_elementary_functions_enclose_mpmath(name):
    f_mp, args, (rmin, rmax) = FUNCTIONS[name]

    @settings(max_examples=150, deadline=None)
    @given(st.data())
    def check(data):
        n = data.draw(SIZES)
        lo, pts, hi = data.draw(boxes(n, elements=args, unbounded=name not in ("log", "sqrt")))
        if name in ("log", "sqrt"):
            hi = np.where(data.draw(st.booleans()), math.inf, hi)
        x = Interval(lo, hi)
        res = getattr(x, name)()
        assert res == getattr(iv, name)(x)
        assert_valid(res)
        assert (res.lo >= rmin).all() and (res.hi <= rmax).all()
        for i in range(n):
            for p in pts[i]:
                assert encloses(res, i, f_mp(mpmath.mpf(p))), (name, lo[i], hi[i], p)

    check()


def _reaches(lo, hi, offset):
    """Return the integers n with ``(n + offset) pi`` in ``[lo, hi]`` (exact enough at 400 digits)."""
    with mpmath.workdps(400):
        first = int(mpmath.ceil(mpmath.mpf(lo) / mpmath.pi - offset))
        found = []
        n = first
        while (mpmath.mpf(n) + offset) * mpmath.pi <= mpmath.mpf(hi) and len(found) < 3:
            found.append(n)
            n += 1
        return found


TRIG_ARG = st.one_of(st.floats(-20.0, 20.0), st.floats(1e15, 1e15 + 100), st.floats(-1e300, 1e300),
                    NEAR_PI_MULTIPLE)


@pytest.mark.parametrize("name, offset", [("sin", 0.5), ("cos", 0.0)])
def test_sin_cos_reach_every_extremum_inside(name, offset):
    """An extremum ``(-1)**n`` at ``(n + offset) pi`` inside the interval is inside the result."""

    @settings(max_examples=300, deadline=None)
    @given(TRIG_ARG, st.floats(0.0, 7.0))
    def check(a, w):
        b = a + w
        assume(math.isfinite(b))
        res = getattr(Interval(a, b), name)()
        for n in _reaches(a, b, offset):
            assert res.contains((-1.0) ** n)

    check()


def test_sin_cos_tight_on_monotone_pieces_and_wide_intervals():
    assert Interval(0.0, 1.0).cos().lo > 0.54 and Interval(0.0, 1.0).cos().hi == 1.0
    s = Interval(0.1, 1.5).sin()
    assert s.hi < 1.0 and s.contains(Interval(math.sin(0.1), math.sin(1.5))).all()
    assert Interval(-1.0, 6.3).cos() == Interval(-1.0, 1.0)
    big = Interval(1e15, 1e15 + 1.0).sin()
    with mpmath.workdps(60):
        true_values = [mpmath.sin(mpmath.mpf(1e15) + mpmath.mpf(k) / 64) for k in range(65)]
    assert all(encloses(big, 0, v) for v in true_values)
    assert float(big.width()) < 0.9  # no spurious extremum at 1e15
    assert Interval(-math.inf, 0.0).sin() == Interval(-1.0, 1.0)


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.floats(-20.0, 20.0), st.floats(1e15, 1e15 + 100), st.floats(HALF_PI - 1e-9, HALF_PI + 1e-9),
                 NEAR_PI_MULTIPLE),
       st.one_of(st.floats(0.0, 3.0), st.floats(0.0, 1e-12), st.just(0.0)))
def test_tan_encloses_mpmath_and_refuses_exactly_the_intervals_with_a_pole(a, w):
    """Narrower than pi, an interval is refused if and only if it holds a pole, even at 1e15."""
    b = a + w
    x = Interval(a, b)
    if _reaches(a, b, 0.5):
        with pytest.raises(DomainError, match="tan"):
            x.tan()
        return
    res = x.tan()
    assert_valid(res)
    for p in (a, float(np.nextafter(a, np.inf)) if a < b else a, b):
        assert encloses(res, 0, mpmath.tan(mpmath.mpf(p)))


def test_tan_next_to_the_pole():
    below = Interval(1.5, HALF_PI).tan()  # HALF_PI < pi/2: no pole
    assert below.contains(math.tan(HALF_PI)) and below.hi > 1e16
    above = Interval(float(np.nextafter(HALF_PI, 2.0)), 2.0).tan()
    assert above.hi < 0 and above.lo < -1e15
    with pytest.raises(DomainError, match=r"tan: the interval \[1.5707963267948966, 1.5707963267948968\]"):
        Interval(HALF_PI, float(np.nextafter(HALF_PI, 2.0))).tan()
    with pytest.raises(DomainError):
        Interval(-1.0, 5.0).tan()


def test_saturation_and_overflow_never_give_nan():
    e = Interval(700.0, 1e300).exp()
    assert e.hi == math.inf and math.isfinite(e.lo) and e.lo > 1e304
    assert Interval(-math.inf, -1e300).exp().lo == 0.0
    t = Interval(20.0, math.inf).tanh()
    assert t.hi == 1.0 and t.lo < 1.0 and encloses(t, 0, mpmath.tanh(20))
    s = Interval(-math.inf, -800.0).sigmoid()
    assert s.lo == 0.0 and s.hi > 0 and encloses(s, 0, 1 / (1 + mpmath.exp(800)))
    u = Interval(40.0, 1e300).sigmoid()
    assert u.hi == 1.0 and encloses(u, 0, 1 / (1 + mpmath.exp(-40)))
    a = Interval(-math.inf, math.inf).atan()
    assert a.lo < -1.5707 and a.hi > 1.5707 and encloses(a, 0, mpmath.pi / 2)


@pytest.mark.parametrize("name, bad, message", [
    ("log", (0.0, 1.0), r"log: the interval \[0.0, 1.0\] reaches 0 or below"),
    ("log", (-2.0, -1.0), "log"),
    ("sqrt", (-5e-324, 1.0), r"sqrt: the interval \[-5e-324, 1.0\] reaches below 0"),
    ("tan", (1.0, 2.0), "pole"),
])
def test_domain_errors_name_the_function_and_the_interval(name, bad, message):
    with pytest.raises(DomainError, match=message):
        getattr(Interval(*bad), name)()
    with pytest.raises(DomainError, match=message):
        getattr(iv, name)(Interval(*bad))


def test_singular_edges_inside_the_domain():
    lg = Interval(5e-324, 1e-300).log()
    assert encloses(lg, 0, mpmath.log(mpmath.mpf(5e-324))) and encloses(lg, 0, mpmath.log(mpmath.mpf(1e-300)))
    sq = Interval(0.0, 5e-324).sqrt()
    assert sq.lo == 0.0 and encloses(sq, 0, mpmath.sqrt(mpmath.mpf(5e-324)))


def test_pi_bounds_are_rigorous():
    assert mpmath.mpf(iv.PI_LO) < mpmath.pi < mpmath.mpf(iv.PI_HI)
    assert np.nextafter(iv.PI_LO, 4.0) == iv.PI_HI


# ---------------------------------------------------------------- the set operations (exact)


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_measures_are_exact_or_upper_bounds(data):
    n = data.draw(SIZES)
    lo, pts, hi = data.draw(boxes(n, unbounded=True))
    x = Interval(lo, hi)
    m, r, w = x.mid(), x.rad(), x.width()
    assert x.contains(m).all()
    for i in range(n):
        if math.isfinite(lo[i]) and math.isfinite(hi[i]):
            fm, fr = Fraction(m[i]), Fraction(r[i]) if math.isfinite(r[i]) else None
            assert fr is None or (fm - fr <= Fraction(lo[i]) and Fraction(hi[i]) <= fm + fr)
            assert w[i] == math.inf or Fraction(w[i]) >= Fraction(hi[i]) - Fraction(lo[i])
        else:
            assert r[i] == math.inf and w[i] == math.inf
        assert x.mag()[i] == max(abs(lo[i]), abs(hi[i]))
        assert x.mig()[i] == (0.0 if lo[i] <= 0 <= hi[i] else min(abs(lo[i]), abs(hi[i])))
        assert abs(x)[i] == Interval(x.mig()[i], x.mag()[i])
        for p in pts[i]:
            assert x[i].contains(p) and abs(x)[i].contains(abs(p)) and (-x)[i].contains(-p)


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_hull_intersect_subset_disjoint(data):
    n = data.draw(SIZES)
    alo, _, ahi = data.draw(boxes(n, unbounded=True))
    blo, _, bhi = data.draw(boxes(n, unbounded=True))
    a, b = Interval(alo, ahi), Interval(blo, bhi)
    h = a.hull(b)
    assert h == Interval(np.minimum(alo, blo), np.maximum(ahi, bhi))
    assert a.subset(h).all() and b.subset(h).all() and h.contains(a).all()
    disjoint = (ahi < blo) | (bhi < alo)
    assert (a.isdisjoint(b) == disjoint).all()
    if disjoint.any():
        with pytest.raises(DomainError, match="disjoint"):
            a.intersect(b)
    else:
        c = a.intersect(b)
        assert c == Interval(np.maximum(alo, blo), np.minimum(ahi, bhi))
        assert c.subset(a).all() and c.subset(b).all()


def test_construction_shapes_and_indexing():
    x = Interval([1.0, 2.0, 3.0], 4.0)
    assert x.shape == (3,) and x.ndim == 1 and x.size == 3 and len(x) == 3
    assert x[1] == Interval(2.0, 4.0) and x[1].shape == ()
    assert x[1:] == Interval([2.0, 3.0], [4.0, 4.0])
    assert [y.lo for y in x] == [1.0, 2.0, 3.0]
    assert Interval(2.5) == Interval(2.5, 2.5) and Interval(2.5).is_degenerate()
    assert Interval.stack([Interval(1.0, 2.0), 3.0, Interval(-1.0, 0.0)]) == Interval([1.0, 3.0, -1.0], [2.0, 3.0, 0.0])
    m = Interval.stack([x, x + 1.0], axis=1)
    assert m.shape == (3, 2) and m[:, 1] == x + 1.0
    pts = np.array([[1.0, 5.0], [-2.0, 7.0], [0.5, 6.0]])
    assert Interval.hull_of_points(pts) == Interval([-2.0, 5.0], [1.0, 7.0])
    assert Interval.hull_of_points(pts, axis=1) == Interval([1.0, -2.0, 0.5], [5.0, 7.0, 6.0])
    with pytest.raises(DomainError, match="no points"):
        Interval.hull_of_points(np.zeros((0, 2)))
    with pytest.raises(DomainError, match="nan"):
        Interval.hull_of_points([1.0, math.nan])
    with pytest.raises(TypeError):
        len(Interval(1.0))
    assert Interval(1.0, 2.0) != Interval(1.0, 3.0) and Interval(1.0) != Interval([1.0])
    assert pickle.loads(pickle.dumps(x)) == x
    assert eval(repr(x), {"Interval": Interval}) == x
    assert eval(repr(Interval(0.1, 0.3)), {"Interval": Interval}) == Interval(0.1, 0.3)


def test_outward_conversion_of_exact_numbers():
    third = Interval(Fraction(1, 3))
    assert third.lo < Fraction(1, 3) < third.hi
    big = Interval(2**53 + 1)
    assert Fraction(float(big.lo)) < 2**53 + 1 < Fraction(float(big.hi))
    assert Interval(10**400).hi == math.inf and Interval(10**400).lo == MAX
    assert Interval(3) == Interval(3.0)
    many = Interval(np.array([2**53 + 1, 3]), [2**60 + 1, Fraction(7, 2)])
    assert Fraction(float(many.lo[0])) < 2**53 + 1 and many.lo[1] == 3.0
    assert Fraction(float(many.hi[0])) > 2**60 + 1 and many.hi[1] == 3.5
    thirds = Interval([Fraction(1, 3), Fraction(2, 3)])
    for i, v in enumerate((Fraction(1, 3), Fraction(2, 3))):
        assert thirds.lo[i] < v < thirds.hi[i]


@settings(max_examples=100, deadline=None)
@given(st.floats(1e-10, 1e10), st.integers(1, 9), st.integers(2, 9))
def test_fraction_exponents_are_enclosed_not_rounded(x, p, q):
    """``x ** (p/q)``: every end ``e`` satisfies ``lo**q <= x**p <= hi**q`` exactly."""
    assume(p % q)
    res = Interval(x) ** Fraction(p, q)
    lo, hi = Fraction(float(res.lo)), Fraction(float(res.hi))
    assert lo**q <= Fraction(x) ** p <= hi**q


@pytest.mark.parametrize("lo, hi, what", [
    (2.0, 1.0, r"\[2.0, 1.0\]"), (math.nan, 1.0, "nan"), (math.inf, math.inf, "inf"),
    ([0.0, 3.0], [1.0, 2.0], r"\[3.0, 2.0\] at index \(1,\)"),
])
def test_bad_ends_are_domain_errors_naming_the_values(lo, hi, what):
    with pytest.raises(DomainError, match=what):
        Interval(lo, hi)


def test_numpy_defers_to_interval_operators():
    x = Interval(1.0, 2.0)
    for res in (np.float64(2.0) * x, np.array([1.0, 2.0]) + x, np.array(3.0) / x, np.float64(2.0) ** x):
        assert isinstance(res, Interval)
    assert (np.array([1.0, 2.0]) + x) == Interval([2.0, 3.0], [3.0, 4.0])


@pytest.mark.parametrize("name", iv.ELEMENTARY_FUNCTIONS)
def test_protocol_functions_and_methods_agree(name):
    x = Interval([0.25, 0.5], [0.75, 1.25])
    assert getattr(iv, name)(x) == getattr(x, name)()
    assert getattr(iv, name)(0.5) == getattr(Interval(0.5), name)()
    assert iv.pow(x, 3) == x**3 == x.pow(3)


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_scalar_fast_paths_equal_the_array_kernels(data):
    alo, _, ahi = data.draw(boxes(1, unbounded=True))
    blo, _, bhi = data.draw(boxes(1, unbounded=True))
    a, b = Interval(float(alo[0]), float(ahi[0])), Interval(float(blo[0]), float(bhi[0]))
    va, vb = Interval(alo, ahi), Interval(blo, bhi)
    c = data.draw(ADVERSARIAL)
    k = data.draw(st.integers(1, 9))
    pairs = [(a + b, va + vb), (a - b, va - vb), (a * b, va * vb), (c - a, np.array([c]) - va),
             (a + c, va + np.array([c])), (a * 3, va * np.array([3.0])), (a**k, va**k)]
    if not ((blo <= 0) & (bhi >= 0)).all():
        pairs.append((a / b, va / vb))
    if not ((alo <= 0) & (ahi >= 0)).all():
        pairs.append((c / a, np.array([c]) / va))
    for scalar, vector in pairs:
        assert scalar.shape == () and scalar == vector[0]


@pytest.mark.bench
def test_bench_interval_operations():
    """Print median times per operation for scalar and vector intervals (run with -m bench -s)."""
    import statistics
    import timeit

    s, t = Interval(1.0, 2.0), Interval(0.5, 3.0)
    cases = {"scalar": (s, t)}
    for n in (10, 1000):
        base = np.linspace(0.1, 5.0, n)
        cases[f"vector({n})"] = (Interval(base, base + 0.5), Interval(base + 1.0, base + 2.0))
    ops = {"+": lambda a, b: a + b, "*": lambda a, b: a * b, "/": lambda a, b: a / b,
           "**3": lambda a, b: a**3, "exp": lambda a, b: a.exp(), "sin": lambda a, b: a.sin(),
           "tanh": lambda a, b: a.tanh(), "sqrt": lambda a, b: a.sqrt()}
    for label, (a, b) in cases.items():
        row = []
        for name, op in ops.items():
            times = timeit.repeat(lambda: op(a, b), number=200, repeat=7)
            row.append(f"{name} {statistics.median(times) / 200 * 1e6:.1f}")
        print(f"\n{label:13s} us/op: " + ", ".join(row))


def test_contains_compares_non_float_points_exactly():
    third = Interval(1 / 3)
    assert not third.contains(Fraction(1, 3))
    assert Interval(1 / 3, float(np.nextafter(1 / 3, 1.0))).contains(Fraction(1, 3))
    assert not Interval(2.0**53).contains(2**53 + 1)
    assert Interval(2.0**53, 2.0**53 + 2).contains(2**53 + 1)
    assert not third.contains(mpmath.mpf(1) / 3)  # at 50 digits it is not the float 1/3
    assert list(Interval([0.0, 1.0], [1.0, 2.0]).contains([Fraction(1, 2), Fraction(5, 2)])) == [True, False]
    assert list(Interval(0.0, 1.0).contains(np.array([0.5, 2.0]))) == [True, False]
