"""The outward-rounding primitives enclose exact results (Fraction / mpmath, zero slack)."""

from fractions import Fraction

import mpmath
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from fmireach.arith import rounding as r

FINITE = st.floats(allow_nan=False, allow_infinity=False)
# Finite floats biased towards the hard places: huge, subnormal, near 1.
ADVERSARIAL = st.one_of(
    FINITE,
    st.floats(-1e-300, 1e-300),
    st.floats(min_value=1e300, max_value=r.MAX),
    st.floats(min_value=-r.MAX, max_value=-1e300),
    st.floats(0.5, 2.0),
)


def encloses(lo, exact, hi) -> bool:
    """Whether the float bounds enclose the exact rational (infinite bounds allowed)."""
    return float(lo) <= exact <= float(hi)


BINARY = [
    (r.add_down, r.add_up, lambda a, b: a + b),
    (r.sub_down, r.sub_up, lambda a, b: a - b),
    (r.mul_down, r.mul_up, lambda a, b: a * b),
]


@settings(max_examples=400, deadline=None)
@given(ADVERSARIAL, ADVERSARIAL)
def test_binary_primitives_enclose_exact(a, b):
    fa, fb = Fraction(a), Fraction(b)
    with np.errstate(over="ignore"):
        for lo_f, hi_f, exact_f in BINARY:
            assert encloses(lo_f(a, b), exact_f(fa, fb), hi_f(a, b))
        if b != 0:
            assert encloses(r.div_down(a, b), fa / fb, r.div_up(a, b))


@settings(max_examples=300, deadline=None)
@given(st.floats(min_value=0.0, max_value=r.MAX))
def test_sqrt_bounds_enclose_exact(a):
    lo, hi = float(r.sqrt_down(a)), float(r.sqrt_up(a))
    assert 0.0 <= lo
    assert Fraction(lo) ** 2 <= Fraction(a)
    assert hi == np.inf or Fraction(a) <= Fraction(hi) ** 2


@settings(max_examples=300, deadline=None)
@given(ADVERSARIAL)
def test_down_up_are_the_neighbours(x):
    with np.errstate(over="ignore"):
        assert r.down(x) < x < r.up(x)
        assert np.nextafter(r.down(x), np.inf) == x == np.nextafter(r.up(x), -np.inf)


def test_down_up_at_the_ends_of_the_range():
    with np.errstate(over="ignore"):
        assert r.up(r.MAX) == np.inf and r.down(-r.MAX) == -np.inf
    assert r.down(np.inf) == r.MAX and r.up(-np.inf) == -r.MAX
    assert r.up(0.0) == r.ETA and r.down(0.0) == -r.ETA


def test_down_up_give_the_same_bits_on_scalars_as_on_arrays():
    special = [0.0, -0.0, r.ETA, -r.ETA, 2.0**-1022, r.MAX, -r.MAX, np.inf, -np.inf, np.nan, 1.0, -3.5, 1e-310]
    values = np.array(special + list(np.random.default_rng(0).standard_normal(50) * 10.0 ** np.arange(-25, 25)))
    with np.errstate(over="ignore"):
        for f in (r.down, r.up):
            on_array = f(values)
            for x, expected in zip(values, on_array):
                for scalar in (x, float(x)):
                    got = f(scalar)
                    assert type(got) is np.float64 and got.tobytes() == expected.tobytes()
            assert f(np.float32(1.0)).dtype == np.float32  # other precisions keep their own step


@settings(max_examples=300, deadline=None)
@given(ADVERSARIAL, st.integers(1, 8))
def test_widen_ulps_covers_the_stated_margin(x, ulps):
    with np.errstate(over="ignore"):
        lo, hi = r.widen_ulps(x, ulps)
    margin = ulps * Fraction(float(np.spacing(min(abs(x), float(np.nextafter(r.MAX, 0))))))
    assert lo == -np.inf or Fraction(float(lo)) <= Fraction(x) - margin
    assert hi == np.inf or Fraction(x) + margin <= Fraction(float(hi))


@pytest.mark.parametrize("n", [1, 2, 3, 10, 1000, 2**20, 2**40, 2**51])
def test_gamma_up_bounds_higham_gamma(n):
    u = Fraction(r.U)
    assert Fraction(float(r.gamma_up(n))) >= n * u / (1 - n * u)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.one_of(st.floats(0, 1e300), st.floats(0, 1.0), st.floats(0, 1e-300)),
                min_size=0, max_size=60))
def test_sum_up_bounds_exact_sums(xs):
    x = np.array(xs, dtype=np.float64)
    assert float(r.sum_up(x)) >= sum(map(Fraction, xs), Fraction(0))


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-1e10, 1e10), min_size=1, max_size=40), st.integers(1, 5))
def test_sum_up_and_abs_sum_up_along_an_axis(xs, cols):
    x = np.resize(np.array(xs), (len(xs), cols)) * np.arange(1, cols + 1)
    bounds = r.abs_sum_up(x, axis=0)
    for j in range(cols):
        assert float(bounds[j]) >= sum(abs(Fraction(v)) for v in x[:, j])


@settings(max_examples=400, deadline=None)
@given(ADVERSARIAL, ADVERSARIAL)
def test_two_sum_is_exact(a, b):
    s, e = r.two_sum(a, b)
    assume(np.isfinite(s))
    assert s == a + b
    assert np.isfinite(e) and Fraction(s) + Fraction(e) == Fraction(a) + Fraction(b)


def test_two_sum_stays_exact_when_an_operand_is_next_to_max():
    # Knuth's TwoSum overflows in an intermediate difference here although s is finite
    s, e = r.two_sum(3.6431837600426685e307, -r.MAX)
    assert np.isfinite(s) and np.isfinite(e)
    assert Fraction(s) + Fraction(e) == Fraction(3.6431837600426685e307) - Fraction(r.MAX)


def test_two_sum_error_is_not_finite_on_overflow():
    s, e = r.two_sum(r.MAX, r.MAX)
    assert s == np.inf and not np.isfinite(e)


def test_widen_ulps_of_overflowed_results_keeps_a_finite_end():
    lo, hi = r.widen_ulps(np.array([np.inf, -np.inf, r.MAX]))
    assert hi[0] == np.inf and lo[0] < r.MAX and np.isfinite(lo[0])
    assert lo[1] == -np.inf and hi[1] > -r.MAX and np.isfinite(hi[1])
    assert hi[2] == np.inf and lo[2] < r.MAX


# ---- LIBM_ULPS against mpmath: the margin interval arithmetic relies on.

mpmath.mp.dps = 50
_RNG = np.random.default_rng(20220228)


def _log_uniform(lo_exp, hi_exp, n, signed=True):
    x = 10.0 ** _RNG.uniform(lo_exp, hi_exp, n)
    return x * _RNG.choice([-1.0, 1.0], n) if signed else x


def _nearest_to_multiples_of_pi(offset, n=300):
    """Return the floats nearest to ``(k + offset) pi`` for small, large and huge k.

    Zeros and poles of sin, cos and tan: where poor argument reduction would
    lose every digit of the result (the interval sign tests rely on it).
    """
    ks = np.concatenate([np.arange(1, n // 3), _RNG.integers(1, 10**7, n // 3),
                         _RNG.integers(1, 10**15, n // 3)])
    with mpmath.workdps(400):
        return np.array([float((mpmath.mpf(int(k)) + offset) * mpmath.pi) for k in ks])


_NEAR_K_PI = _nearest_to_multiples_of_pi(0.0)
_NEAR_HALF_PI = _nearest_to_multiples_of_pi(0.5)

LIBM_CASES = {
    "exp": (np.exp, mpmath.exp, [_RNG.uniform(-745, 709.7, 3000), _RNG.uniform(-1, 1, 1000),
                                  _log_uniform(-300, 0, 500)]),
    "log": (np.log, mpmath.log, [_log_uniform(-307, 308, 2000, signed=False),
                                 _RNG.uniform(0.5, 2.0, 1500),
                                 np.array([5e-324, 1e-310, r.MAX, 1.0 + 2**-52, 1.0 - 2**-53])]),
    "sin": (np.sin, mpmath.sin, [_RNG.uniform(-10, 10, 1500), _log_uniform(0, 16, 1000),
                                 _log_uniform(16, 308, 300), _log_uniform(-300, -1, 300), _NEAR_K_PI]),
    "cos": (np.cos, mpmath.cos, [_RNG.uniform(-10, 10, 1500), _log_uniform(0, 16, 1000),
                                 _log_uniform(16, 308, 300), _NEAR_HALF_PI]),
    "tan": (np.tan, mpmath.tan, [_RNG.uniform(-10, 10, 1500), _log_uniform(0, 16, 800),
                                 np.pi / 2 + _RNG.uniform(-1e-8, 1e-8, 500),
                                 np.nextafter(np.pi / 2, np.inf) + np.arange(-4, 5) * 2**-52,
                                 _NEAR_K_PI, _NEAR_HALF_PI]),
    "atan": (np.arctan, mpmath.atan, [_RNG.uniform(-10, 10, 1500), _log_uniform(-300, 300, 1000)]),
    "tanh": (np.tanh, mpmath.tanh, [_RNG.uniform(-20, 20, 1500), _log_uniform(-300, 1, 1000)]),
}


@pytest.mark.parametrize("name", sorted(LIBM_CASES))
def test_libm_ulps_covers_numpy_errors(name):
    f_np, f_mp, batches = LIBM_CASES[name]
    for x in batches:
        for values in (f_np(x), np.array([f_np(np.float64(v)) for v in x[:200]])):
            lo, hi = r.widen_ulps(values)
            for xi, li, hi_i in zip(x, lo, hi):
                exact = f_mp(mpmath.mpf(float(xi)))
                assert mpmath.mpf(float(li)) <= exact <= mpmath.mpf(float(hi_i)), (name, xi)


def test_libm_ulps_covers_numpy_power():
    base = _log_uniform(-100, 100, 1500, signed=False)
    expo = _RNG.uniform(-3, 3, 1500)
    lo, hi = r.widen_ulps(np.power(base, expo))
    for b, e, li, hi_i in zip(base, expo, lo, hi):
        exact = mpmath.power(mpmath.mpf(float(b)), mpmath.mpf(float(e)))
        assert mpmath.mpf(float(li)) <= exact <= mpmath.mpf(float(hi_i))


def test_sum_up_of_zeros_is_exactly_zero():
    assert r.sum_up(np.zeros(5)) == 0.0
    assert np.array_equal(r.abs_sum_up(np.zeros((3, 4)), axis=1), np.zeros(3))
