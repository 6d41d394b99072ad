"""Taylor-model vectors, segments and flowpipes."""

import numpy as np
import pytest

from fmireach.errors import InputError
from fmireach.ode import IntegratorOptions, TMVector, reach_ode


def test_taylor_model_round_trip_with_the_arithmetic_layer():
    x = TMVector.from_box([1.0, -2.0, 0.5], [1.5, -1.0, 0.5], 3)
    models = x.to_taylor_models()
    back = TMVector.from_taylor_models(models)
    assert np.array_equal(back.coeffs, x.coeffs)
    assert np.array_equal(back.lo, x.lo) and np.array_equal(back.hi, x.hi)
    for m, l, h in zip(models, [1.0, -2.0, 0.5], [1.5, -1.0, 0.5]):
        b = m.bound()
        assert float(b.lo) <= l and h <= float(b.hi)


def test_from_box_gives_one_variable_per_wide_side_and_refuses_bad_boxes():
    x = TMVector.from_box([0.0, 1.0, 2.0], [1.0, 1.0, 3.0], 2)
    assert x.nvars == 2 and x.coeffs.shape == (3, x.basis.ncoef)
    lo, hi = x.bounds()
    assert np.all(lo <= [0.0, 1.0, 2.0]) and np.all(hi >= [1.0, 1.0, 3.0])
    with pytest.raises(InputError, match="lower <= upper"):
        TMVector.from_box([1.0], [0.0], 2)


def test_evaluation_outside_the_covered_time_is_refused():
    pipe = reach_ode({"x": "-x"}, {"x": (1, 2)}, 0.5, options=IntegratorOptions(order_t=4, order_q=2))
    with pytest.raises(InputError, match="not covered"):
        pipe.at(0.75)
    with pytest.raises(InputError, match="outside the segment"):
        pipe.segments[0].at(0.5 + pipe.segments[0].t[1])
    assert pipe.covering(0.0) == [pipe.segments[0]]


def test_segment_at_encloses_the_closed_form_at_low_time_order():
    # a low order_t leaves a large Lagrange term: s^(K+1) must multiply it, not s^(K+2)
    from fractions import Fraction

    import mpmath

    from fmireach.ode import IntegratorOptions, reach_ode

    pipe = reach_ode({"x": "-0.7*x"}, {"x": (1.0, 1.0)}, 1.0,
                     options=IntegratorOptions(order_t=2, order_q=2, max_step=0.5, abs_tol=1e-2))
    assert pipe.status == "ok"
    mpmath.mp.dps = 50
    for seg in pipe.segments:
        for frac in (0.25, 0.5, 0.75, 1.0):
            t = seg.t[0] + frac * (seg.t[1] - seg.t[0])
            lo, hi = seg.at(t).bounds()
            exact = mpmath.exp(-mpmath.mpf(7) / 10 * mpmath.mpf(Fraction(t)))
            assert mpmath.mpf(float(lo[0])) <= exact <= mpmath.mpf(float(hi[0]))


def _exact_value(coeffs, exponents, point):
    """Return the exact value of the polynomial at a point of Fractions."""
    from fractions import Fraction

    total = Fraction(0)
    for c, row in zip(coeffs, exponents):
        term = Fraction(float(c))
        for v, k in zip(point, row):
            term *= v ** int(k)
        total += term
    return total


@pytest.mark.parametrize("order", [2, 3, 4])
def test_unfold_is_exact_and_fold_encloses_every_point(order):
    from fractions import Fraction

    from fmireach.arith import tmarray as tm

    rng = np.random.default_rng(order)
    q, e, rows = 2, 3, 4
    narrow = tm.basis(q, order, e)
    x = TMVector(rng.normal(size=(rows, narrow.ncoef)), -rng.random(rows), rng.random(rows), q, order, e)
    wide = x.unfold()
    assert (wide.nvars, wide.extra) == (q + e, 0)
    back = wide.fold(e)
    assert np.array_equal(back.coeffs, x.coeffs) and np.array_equal(back.lo, x.lo) and np.array_equal(back.hi, x.hi)
    # any polynomial over q + e variables: what fold drops (rho_j rho_k, rho_j x_i below order 3) is bounded
    full = TMVector(rng.normal(size=(rows, wide.coeffs.shape[1])), -rng.random(rows), rng.random(rows), q + e, order)
    folded = full.fold(e)
    for _ in range(30):
        point = [Fraction(int(v), 8) for v in rng.integers(-8, 9, size=q + e)]
        for i in range(rows):
            exact = _exact_value(full.coeffs[i], full.basis.exponents, point)
            inner = _exact_value(folded.coeffs[i], folded.basis.exponents, point)
            # the folded model at the same point (its extra variables are the last e plain ones)
            assert inner + Fraction(float(folded.lo[i])) <= exact + Fraction(float(full.lo[i]))
            assert exact + Fraction(float(full.hi[i])) <= inner + Fraction(float(folded.hi[i]))
    with pytest.raises(InputError, match="cannot make"):
        x.fold(1)
