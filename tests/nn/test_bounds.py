"""Error-bound helpers: gamma, inflation of non-negative chains, chunked products, evaluator margins."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fmireach.nn.bounds import FLOOR, TINY, UNIT, dot, eval_error, gamma, inflate

F = np.vectorize(Fraction, otypes=[object])


def test_gamma_bounds_the_exact_value():
    for n in (1, 2, 3, 10, 1000, 2**20):
        for unit in (UNIT["float64"], UNIT["float32"]):
            exact = Fraction(n) * Fraction(unit) / (1 - Fraction(n) * Fraction(unit))
            assert Fraction(gamma(n, unit)) >= exact
            nu = Fraction(n) * Fraction(unit)
            assert Fraction(gamma(n, unit)) <= exact * (1 + 2 * nu + Fraction(1, 10**12))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0, 1e300), min_size=1, max_size=40), st.lists(st.floats(0, 1e3), min_size=1, max_size=40))
def test_inflated_dot_products_and_sums_bound_the_exact_ones(a, b):
    n = min(len(a), len(b))
    x, y = np.array(a[:n]), np.array(b[:n])
    exact_dot = sum(F(x) * F(y))
    assert Fraction(float(inflate(x @ y))) >= exact_dot
    assert Fraction(float(inflate(x.sum(), n))) >= sum(F(x))
    assert inflate(0.0) == FLOOR


def test_chunked_products_equal_plain_ones():
    rng = np.random.default_rng(0)
    for shape_a, shape_b in (((300, 100), (100, 40)), ((20, 100), (100, 900)), ((5, 3), (3,)), ((700, 700), (700, 1))):
        a, b = rng.normal(size=shape_a), rng.normal(size=shape_b)
        np.testing.assert_allclose(dot(a, b), a @ b, rtol=1e-13, atol=1e-13)


def test_eval_error_covers_float32_dot_products():
    rng = np.random.default_rng(1)
    w = rng.normal(size=(50, 200)).astype(np.float32)
    x = rng.normal(size=(200, 300)).astype(np.float32)
    reference = w.astype(np.float64) @ x.astype(np.float64)
    size = np.abs(w).astype(np.float64) @ np.abs(x).astype(np.float64)
    # the float64 reference errs by at most gamma(200) size: charge it to the float32 result
    err = np.abs((w @ x).astype(np.float64) - reference) + inflate(size * gamma(200))
    assert np.all(err <= eval_error(size, 201, "float32"))
    # flush-to-zero: every operation may lose up to the smallest normal number
    assert np.all(eval_error(np.zeros(3), 4, "float64") >= 4 * TINY["float64"])
