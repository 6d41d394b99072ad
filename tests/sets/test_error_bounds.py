"""The error-bound kernels under every set operation, against exact rational arithmetic."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fmireach.sets._error_bounds import (
    add_tight_down,
    add_tight_up,
    matmul_with_error,
    row_abs_sum_up,
    row_sum_down,
    sub_tight_down,
    sub_tight_up,
)
from sets_exact import floats, fr

SETTINGS = settings(max_examples=150, deadline=None)
WIDE = floats(-1074, 1000)


@st.composite
def matrices(draw, rows=(1, 4), cols=(0, 5), elements=WIDE):
    m = draw(st.integers(*rows))
    k = draw(st.integers(*cols))
    vals = draw(st.lists(elements, min_size=m * k, max_size=m * k))
    return np.array(vals, dtype=np.float64).reshape(m, k)


@SETTINGS
@given(st.data(), matrices())
def test_matmul_error_bounds_the_exact_product(data, a):
    b = data.draw(matrices(rows=(a.shape[1], a.shape[1]), cols=(1, 3)))
    with np.errstate(over="ignore", invalid="ignore"):
        c, e = matmul_with_error(a, b)
    fa, fb = fr(a), fr(b)
    for i in range(a.shape[0]):
        for j in range(b.shape[1]):
            if not (np.isfinite(c[i, j]) and np.isfinite(e[i, j])):
                continue  # overflow is reported as non-finite, which callers refuse
            exact = sum((fa[i][k] * fb[k][j] for k in range(a.shape[1])), Fraction(0))
            assert abs(exact - Fraction(float(c[i, j]))) <= Fraction(float(e[i, j]))


def test_matmul_error_is_zero_for_empty_rows_and_vectors_work():
    c, e = matmul_with_error(np.zeros((2, 3)), np.ones(3))
    assert np.array_equal(c, [0.0, 0.0]) and np.array_equal(e, [0.0, 0.0])
    c, e = matmul_with_error([[0.1, 0.2]], [0.3, 0.4])
    exact = Fraction(0.1) * Fraction(0.3) + Fraction(0.2) * Fraction(0.4)
    assert e.shape == (1,) and abs(exact - Fraction(float(c[0]))) <= Fraction(float(e[0]))


@SETTINGS
@given(matrices(cols=(0, 8), elements=floats(-1074, 1023)))
def test_row_sums_bound_and_are_tight(a):
    up = row_abs_sum_up(a)
    down = row_sum_down(np.abs(a))
    for row, u, d in zip(fr(np.abs(a)), up, down):
        exact = sum(row, Fraction(0))
        if math.isinf(u):
            assert exact > Fraction(np.finfo(np.float64).max)
            continue
        assert Fraction(float(d)) <= exact <= Fraction(float(u))
        assert Fraction(float(np.nextafter(u, -np.inf))) < exact  # the smallest float above


def test_row_sums_of_large_matrices_bound(monkeypatch):
    import fmireach.sets._error_bounds as eb

    monkeypatch.setattr(eb, "_TIGHT_SUM_ENTRIES", 0)
    rng = np.random.default_rng(5)
    a = rng.normal(size=(20, 30)) * 2.0 ** rng.integers(-60, 60, size=(20, 30))
    a[0, 1:] = 0.0
    for row, u in zip(fr(np.abs(a)), eb.row_abs_sum_up(a)):
        assert sum(row, Fraction(0)) <= Fraction(float(u))
    assert eb.row_abs_sum_up(a)[0] == abs(a[0, 0])


@SETTINGS
@given(floats(-1074, 1023), floats(-1074, 1023))
def test_tight_sums_are_the_nearest_outward_floats(a, b):
    exact_sum, exact_diff = Fraction(a) + Fraction(b), Fraction(a) - Fraction(b)
    limit = Fraction(np.finfo(np.float64).max)
    for value, exact, upward in (
        (add_tight_up(a, b), exact_sum, True),
        (sub_tight_up(a, b), exact_diff, True),
        (add_tight_down(a, b), exact_sum, False),
        (sub_tight_down(a, b), exact_diff, False),
    ):
        v = float(value)
        if math.isinf(v):
            assert (exact > limit) if upward else (exact < -limit)
            continue
        if upward:
            below = math.nextafter(v, -math.inf)
            assert exact <= Fraction(v) and (math.isinf(below) or Fraction(below) < exact)
        else:
            above = math.nextafter(v, math.inf)
            assert Fraction(v) <= exact and (math.isinf(above) or exact < Fraction(above))
