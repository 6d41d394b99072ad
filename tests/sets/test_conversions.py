"""Taylor model <-> structured zonotope: the paper's worked example, exact round trips, zero-slack containment."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fmireach.arith import poly
from fmireach.arith.basis import basis
from fmireach.arith.taylor_model import TaylorModel
from fmireach.errors import DomainError
from fmireach.sets import StructuredZonotope, Zonotope, to_taylor_model, to_zonotope
from fmireach.sets.conversions import rows_to_zonotope, to_monomial_zonotope
from sets_exact import floats, fr

PAPER_CENTER = [2.0, 1.5]
PAPER_GENERATORS = [[-0.5, 0.4, 0.3, 0.0], [0.3, 0.8, 0.0, 0.3]]


def _paper_models():
    # graded layout in 2 variables of order 2: 1, x1, x2, x1^2, x1 x2, x2^2
    p1 = TaylorModel([1.7, -0.5, 0.4, 0.6, 0.0, 0.0], 0.0, 2, 2)
    p2 = TaylorModel([1.2, 0.3, 0.8, 0.0, 0.0, 0.6], 0.0, 2, 2)
    return [p1, p2]


def _exact_value(tm: TaylorModel, x) -> Fraction:
    table = basis(tm.nvars, tm.order)
    total = Fraction(0)
    for c, exps in zip(tm.coeffs, table.exponents):
        term = Fraction(float(c))
        for xi, e in zip(x, exps):
            term *= xi ** int(e)
        total += term
    return total


def _contained(z: StructuredZonotope, x, values) -> bool:
    """Return whether values = c + M x + D eta with |eta| <= 1, exactly (the natural witness)."""
    m = fr(z.tracked)
    for j, v in enumerate(values):
        residual = v - Fraction(float(z.center[j])) - sum((a * b for a, b in zip(m[j], x)), Fraction(0))
        if abs(residual) > Fraction(float(z.box_radius[j])):
            return False
    return True


def _model_pools(top: int) -> tuple:
    """Return the strategies of ``_models``' arguments and a seed: q, order, coefficients (binary exponents from -20
    to 20, or from -1070 to ``top``), remainder ends."""
    return (st.integers(1, 3), st.integers(1, 4),
            st.one_of(st.lists(floats(-20, 20), min_size=3 * 40, max_size=3 * 40),
                      st.lists(floats(-1070, top), min_size=3 * 40, max_size=3 * 40)),
            st.lists(floats(-30, 0), min_size=6, max_size=6), st.integers(0, 2**32 - 1))


def _models(q, order, coeff_pool, rem_pool) -> list[TaylorModel]:
    """Return three Taylor models in q variables of ``order`` from a pool of 3 * 40 coefficients and 6 remainder ends."""
    size = basis(q, order).size
    models = []
    for j in range(3):
        lo, hi = sorted(rem_pool[2 * j : 2 * j + 2])
        models.append(TaylorModel(np.array(coeff_pool[j * 40 : j * 40 + size]), (lo, hi), q, order))
    return models


def _domain_points(rng, q, count):
    corners = np.array(np.meshgrid(*[[-1.0, 0.0, 1.0]] * q)).reshape(q, -1).T
    return np.vstack([corners, rng.uniform(-1.0, 1.0, size=(count, q))])


def _ulps(a: float, b: float) -> float:
    return abs(a - b) / np.spacing(b)


def test_paper_example_to_zonotope():
    z = to_zonotope(_paper_models())
    assert isinstance(z, StructuredZonotope) and z.q == 2
    assert np.array_equal(z.tracked, [[-0.5, 0.4], [0.3, 0.8]])  # the linear part is exact
    for got, want in zip(z.center, PAPER_CENTER):
        assert _ulps(got, want) <= 4
    for got in z.box_radius:
        assert _ulps(got, 0.3) <= 4
    assert np.array_equal(z.generators[:, 2:], np.diag(z.box_radius))
    rng = np.random.default_rng(1)
    for x in _domain_points(rng, 2, 200):
        xf = fr(x)
        assert _contained(z, xf, [_exact_value(tm, xf) for tm in _paper_models()])


def test_paper_example_zonotope_to_taylor_model_and_back():
    z = StructuredZonotope(PAPER_CENTER, [row[:2] for row in PAPER_GENERATORS], [0.3, 0.3])
    assert np.array_equal(z.generators, PAPER_GENERATORS)
    p1, p2 = to_taylor_model(z, order=3)
    # the paper: p1 = 2.0 - 0.5 x1 + 0.4 x2, p2 = 1.5 + 0.3 x1 + 0.8 x2, remainders [-0.3, 0.3]
    assert np.array_equal(p1.coeffs[:3], [2.0, -0.5, 0.4]) and not np.any(p1.coeffs[3:])
    assert np.array_equal(p2.coeffs[:3], [1.5, 0.3, 0.8]) and not np.any(p2.coeffs[3:])
    for tm in (p1, p2):
        assert (float(tm.remainder.lo), float(tm.remainder.hi)) == (-0.3, 0.3)
    back = to_zonotope([p1, p2])
    assert np.array_equal(back.center, z.center) and np.array_equal(back.generators, z.generators)


@settings(max_examples=50, deadline=None)
@given(*_model_pools(1000))
def test_to_zonotope_contains_the_models_range(q, order, coeff_pool, rem_pool, seed):
    models = _models(q, order, coeff_pool, rem_pool)
    try:
        z = to_zonotope(models)
    except DomainError:
        assert any(not np.isfinite(float(tm.nonlinear_part().bound().hi)) for tm in models) or any(
            abs(float(v)) > 1e300 for tm in models for v in tm.coeffs
        )
        return
    assert np.array_equal(z.tracked, np.array([tm.linear_coefficients() for tm in models]))
    rng = np.random.default_rng(seed)
    for x in _domain_points(rng, q, 10):
        xf = fr(x)
        for pick in (0, 1):
            values = []
            for tm in models:
                r = Fraction(float(tm.remainder.lo if pick == 0 else tm.remainder.hi))
                values.append(_exact_value(tm, xf) + r)
            assert _contained(z, xf, values)


@settings(max_examples=50, deadline=None)
@given(st.integers(1, 3), st.integers(0, 4), st.lists(floats(-40, 40), min_size=20, max_size=20))
def test_round_trip_is_bitwise(m, q, pool):
    center = np.array(pool[:m])
    tracked = np.array(pool[m : m + m * q]).reshape(m, q)
    radius = np.abs(np.array(pool[10 : 10 + m]))
    z = StructuredZonotope(center, tracked, radius)
    back = to_zonotope(to_taylor_model(z, order=2))
    assert np.array_equal(back.center, z.center) and np.array_equal(back.generators, z.generators)
    plain = Zonotope(center, np.hstack([tracked, np.diag(radius)]))
    again = to_zonotope(to_taylor_model(plain, order=1, q=q))
    assert np.array_equal(again.generators, plain.generators)


def test_plain_zonotope_is_made_structured_first():
    z = Zonotope([0.0, 1.0], [[1.0, 0.5, 0.25], [0.0, -0.5, 0.5]])
    p1, p2 = to_taylor_model(z, order=1, q=1)
    assert np.array_equal(p1.coeffs, [0.0, 1.0]) and (float(p1.remainder.lo), float(p1.remainder.hi)) == (-0.75, 0.75)
    assert np.array_equal(p2.coeffs, [1.0, 0.0]) and float(p2.remainder.hi) == 1.0


def test_conversion_errors_say_what_to_fix():
    z = Zonotope([0.0], [[1.0]])
    with pytest.raises(ValueError, match="give q"):
        to_taylor_model(z, order=1)
    with pytest.raises(ValueError, match="order >= 1"):
        to_taylor_model(z, order=0, q=1)
    with pytest.raises(ValueError, match="model 1 has 3 domain variables"):
        to_zonotope([TaylorModel.variable(0, 2, 2), TaylorModel.variable(0, 3, 2)])
    with pytest.raises(DomainError, match="unbounded"):
        to_zonotope([TaylorModel([0.0, 1.0], (-np.inf, 0.0), 1, 1)])
    assert to_zonotope(TaylorModel.variable(1, 2, 3)).q == 2


def test_rows_converted_together_equal_rows_converted_alone():
    rng = np.random.default_rng(5)
    q, order = 3, 3
    size = basis(q, order).size
    models = []
    for scale in (1.0, 1e-300, 1e300, 0.0):
        coeffs = rng.standard_normal(size) * scale
        coeffs[rng.random(size) < 0.3] = -0.0
        models.append(TaylorModel(coeffs, (-abs(scale) * 1e-3, abs(scale) * 2e-3), q, order))
    together = to_zonotope(models)
    for j, m in enumerate(models):
        alone = to_zonotope(m)
        for a, b in ((together.center[j], alone.center[0]), (together.box_radius[j], alone.box_radius[0])):
            assert np.float64(a).tobytes() == np.float64(b).tobytes()
        assert together.tracked[j].tobytes() == alone.tracked[0].tobytes()
    with pytest.raises(DomainError, match="Taylor model 1 has an unbounded"):
        to_zonotope([models[0], TaylorModel([0.0, 1.0, 0.0, 0.0], (0.0, np.inf), q, 1).with_order(order)])


def test_a_batch_converts_as_its_rows_do_bit_for_bit():
    b = basis(3, 2)
    rng = np.random.default_rng(4)
    c = rng.uniform(-1, 1, (4, b.size)) * 10.0 ** rng.integers(-8, 1, (4, b.size))
    lo, hi = -rng.uniform(0, 1e-6, 4), rng.uniform(0, 1e-6, 4)
    rows = TaylorModel.rows(b, c, lo, hi)
    objects = [TaylorModel(c[i], (float(lo[i]), float(hi[i])), 3, 2) for i in range(4)]
    for r, o in zip(rows, objects):
        assert np.array_equal(r.coeffs, o.coeffs) and r.remainder == o.remainder
    za, zb = rows_to_zonotope(b, c, lo, hi), to_zonotope(objects)
    assert np.array_equal(za.center, zb.center) and np.array_equal(za.tracked, zb.tracked)
    assert np.array_equal(za.box_radius, zb.box_radius)


def _symbols(lift, x) -> list:
    """Return the generator symbols s_m(x) of ``lift`` at the exact point x: m(x), or 2 m(x) - 1 for even m."""
    out = []
    for col, even in zip(lift.columns, lift.even):
        m = Fraction(1)
        for xi, e in zip(x, lift.basis.exponents[col]):
            m *= xi ** int(e)
        out.append(2 * m - 1 if even else m)
    return out


@settings(max_examples=50, deadline=None)
@given(*_model_pools(100))
def test_monomial_zonotope_contains_the_models_and_lifts_back(q, order, coeff_pool, rem_pool, seed):
    """Every value p(x) + r lies in Z at the symbols s(x) (zero slack), and in the lifted models at x."""
    size = basis(q, order).size
    models = _models(q, order, coeff_pool, rem_pool)
    models[2] = TaylorModel(np.r_[models[2].coeffs[:1], np.zeros(size - 1)], models[2].remainder, q, order)  # constant
    z, lift = to_monomial_zonotope(models)
    assert z.q == lift.q and set(lift.columns) <= set(range(1, size))
    back = lift.taylor_models(z)
    for tm, b in zip(models, back):
        # the lift reproduces every non-constant coefficient exactly, but a subnormal one whose halving was inexact
        normal = np.abs(tm.coeffs[1:]) >= 2.0**-1021
        assert np.array_equal(b.coeffs[1:][normal], tm.coeffs[1:][normal])
    rng = np.random.default_rng(seed)
    for x in _domain_points(rng, q, 10):
        xf = fr(x)
        s = _symbols(lift, xf)
        assert all(abs(v) <= 1 for v in s)
        for pick in (0, 1):
            values = [_exact_value(tm, xf) + Fraction(float(tm.remainder.lo if pick == 0 else tm.remainder.hi))
                      for tm in models]
            assert _contained(z, s, values)
            for v, b in zip(values, back):
                p = _exact_value(b, xf)
                assert p + Fraction(float(b.remainder.lo)) <= v <= p + Fraction(float(b.remainder.hi))


def test_a_map_of_the_monomial_zonotope_keeps_the_square_with_its_sign():
    """x^2 - x^2 through the zonotope's affine map cancels: the boxed conversion cannot (it boxes x^2)."""
    p = TaylorModel([0.0, 1.0, 0.5], 0.0, 1, 2)  # x + x^2 / 2 over x in [-1, 1]
    z, lift = to_monomial_zonotope([p, p])
    diff = StructuredZonotope(z.center[:1] - z.center[1:], z.tracked[:1] - z.tracked[1:], [0.0])
    (d,) = lift.taylor_models(diff)
    # exact cancellation; the directed rounding of the zero constant leaves at most a few subnormal units
    assert not np.any(d.coeffs) and float(d.remainder.mag()) < 1e-320
    boxed = to_zonotope([p, p])
    assert boxed.box_radius[0] > 0  # the boxed conversion's square is an independent interval per row
