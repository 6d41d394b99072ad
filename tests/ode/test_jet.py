"""Jet transport: Taylor coefficients in time enclose the exact ones (closed forms, mpmath at 50 digits)."""

from fractions import Fraction

import mpmath
import numpy as np
import pytest

from fmireach.errors import ExpressionError
from fmireach.expr import compile, parse
from fmireach.arith import tmarray as tm
from fmireach.ode.jet import Plan, _series, enclose, run_jet

mpmath.mp.dps = 50
ORDER = 10


def _mp(x):
    return mpmath.mpf(float(x))


#: x' = rhs with its closed-form solution from x0 (as a function of t)
CLOSED_FORMS = {
    "exp(x)": lambda x0: (lambda t: -mpmath.log(mpmath.exp(-x0) - t)),
    "1/x": lambda x0: (lambda t: mpmath.sqrt(x0**2 + 2 * t)),
    "sqrt(x)": lambda x0: (lambda t: (mpmath.sqrt(x0) + t / 2) ** 2),
    "x**3": lambda x0: (lambda t: x0 / mpmath.sqrt(1 - 2 * x0**2 * t)),
    "x**1.5": lambda x0: (lambda t: (x0 ** mpmath.mpf(-0.5) - t / 2) ** -2),
    "cos(x)": lambda x0: (lambda t: 2 * mpmath.atan(mpmath.tanh((t + 2 * mpmath.atanh(mpmath.tan(x0 / 2))) / 2))),
    "tan(x)": lambda x0: (lambda t: mpmath.asin(mpmath.sin(x0) * mpmath.exp(t))),
    "tanh(x)": lambda x0: (lambda t: mpmath.asinh(mpmath.sinh(x0) * mpmath.exp(t))),
    "1 + x**2": lambda x0: (lambda t: mpmath.tan(t + mpmath.atan(x0))),
    "2 - x": lambda x0: (lambda t: 2 + (x0 - 2) * mpmath.exp(-t)),
}


@pytest.mark.parametrize("rhs", sorted(CLOSED_FORMS))
def test_interval_jet_encloses_the_solution_coefficients(rhs):
    plan = Plan(compile([parse(rhs)], ["x"]))
    b = tm.basis(0, 0)
    x0 = 0.7
    c, lo, hi = tm.constant(b, np.array([x0]), np.array([x0]))
    jc, jl, jh = run_jet(plan, b, c, lo, hi, [True], plan.outputs, ORDER)
    blo, bhi = tm.bound(b, jc[0], jl[0], jh[0])
    exact = mpmath.taylor(CLOSED_FORMS[rhs](_mp(x0)), 0, ORDER)
    for k in range(ORDER + 1):
        assert _mp(blo[k]) <= exact[k] <= _mp(bhi[k]), (rhs, k)


def test_taylor_model_jet_encloses_the_solution_coefficients_over_the_box():
    plan = Plan(compile([parse("x - x**2")], ["x"]))  # logistic: x(t) = x0 / (x0 + (1 - x0) e^-t)
    b = tm.basis(1, 4)
    c, lo, hi = tm.affine(b, 0.2, 0.4, 0)
    jc, jl, jh = run_jet(plan, b, c[None], np.array([lo]), np.array([hi]), [True], plan.outputs, 6)
    for xi in (-1.0, -0.3, 0.0, 0.5, 1.0):
        x0 = _mp(c[0]) + _mp(c[1]) * xi
        exact = mpmath.taylor(lambda t: x0 / (x0 + (1 - x0) * mpmath.exp(-t)), 0, 6)
        for k in range(7):
            p = sum(_mp(jc[0, k, i]) * mpmath.mpf(xi) ** i for i in range(b.ncoef))
            assert p + _mp(jl[0, k]) <= exact[k] <= p + _mp(jh[0, k])


SERIES = {"exp": mpmath.exp, "log": mpmath.log, "sin": mpmath.sin, "cos": mpmath.cos, "tan": mpmath.tan,
          "atan": mpmath.atan, "tanh": mpmath.tanh, "sqrt": mpmath.sqrt, "recip": lambda v: 1 / v,
          "sigmoid": lambda v: 1 / (1 + mpmath.exp(-v))}


@pytest.mark.parametrize("kind", sorted(SERIES))
def test_function_series_enclose_mpmath_taylor_coefficients(kind):
    for u in (0.3, 1.1, 2.5):
        lo, hi = _series(kind, u, u, 8)
        exact = mpmath.taylor(SERIES[kind], _mp(u), 8)
        for k in range(9):
            assert _mp(lo[k]) <= exact[k] <= _mp(hi[k]), (kind, u, k)


def test_plan_lowers_powers_and_constants():
    plan = Plan(compile([parse("x**5 + 2*x - 1/3 + x**0.5 + 3 - x + x**-2 + x/4")], ["x"]))
    kinds = [k for k, _, _ in plan.ops]
    assert "powi" not in kinds and "powr" not in kinds
    assert kinds.count("mul") >= 3 and "sqrt" in kinds and "scale" in kinds and "shift" in kinds
    lo, hi = enclose(Fraction(1, 3))
    assert lo < hi and np.nextafter(lo, 1) == hi


def test_plan_refuses_unknown_operations():
    from fmireach.expr import Op, Program

    with pytest.raises(ExpressionError, match="'erf' is not supported"):
        Plan(Program(("x",), (Op("erf", (0,)),), (1,)))


def test_the_clock_series_is_exact():
    # x' = time * x with the time as input 1: its series is t0 + s exactly, and x's is x0 exp(t0 s + s^2 / 2)
    plan = Plan(compile([parse("time*x")], ["x", "time"]))
    b = tm.basis(0, 0)
    c, lo, hi = tm.constant(b, np.array([0.5, 0.25]), np.array([0.5, 0.25]))
    jc, jl, jh = run_jet(plan, b, c, lo, hi, [True, True], plan.outputs + (-1,), ORDER, clock=1)
    assert jc[1, :, 0].tolist() == [0.25, 1.0] + [0.0] * (ORDER - 1)
    assert not jl[1].any() and not jh[1].any()
    blo, bhi = tm.bound(b, jc[0], jl[0], jh[0])
    exact = mpmath.taylor(lambda s: mpmath.mpf(0.5) * mpmath.exp(s / 4 + s**2 / 2), 0, ORDER)
    for k in range(ORDER + 1):
        assert _mp(blo[k]) <= exact[k] <= _mp(bhi[k]), k
