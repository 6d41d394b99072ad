"""Symbolic derivatives: exact on polynomials, equal to 50-digit numerical derivatives elsewhere."""

from fractions import Fraction

import mpmath
from expr_trees import NAMES, TABLES, Undefined, mp_eval, switching_margin, trees
from hypothesis import assume, given, settings, strategies as st

from fmireach.expr import Domain, call, compile, const, derivative, gradient, postorder, var

x, y = var("x"), var("y")


class FractionDomain(Domain):
    """Exact evaluation of rational programs."""

    def constant(self, value):
        return Fraction(value)


@settings(max_examples=100, deadline=None)
@given(st.dictionaries(st.tuples(st.integers(0, 4), st.integers(0, 4)),
                       st.fractions(-5, 5, max_denominator=9), min_size=1, max_size=6),
       st.fractions(-2, 2, max_denominator=7), st.fractions(-2, 2, max_denominator=7))
def test_polynomial_derivatives_are_exact(coeffs, xv, yv):
    p = const(0)
    for (i, j), c in coeffs.items():
        p = p + c * x ** i * y ** j
    dx, dy = gradient(p, ["x", "y"])
    got = compile([dx, dy], ["x", "y"]).evaluate([xv, yv], FractionDomain())
    want_dx = sum((c * i * xv ** (i - 1) * yv ** j for (i, j), c in coeffs.items() if i), Fraction(0))
    want_dy = sum((c * j * xv ** i * yv ** (j - 1) for (i, j), c in coeffs.items() if j), Fraction(0))
    assert got == [want_dx, want_dy]


@settings(max_examples=150, deadline=None)
@given(trees(max_leaves=8), st.lists(st.floats(-2, 2), min_size=3, max_size=3), st.sampled_from(NAMES))
def test_derivatives_match_50_digit_numerical_differentiation(e, pts, name):
    d = derivative(e, name)
    with mpmath.workdps(50):
        point = {n: mpmath.mpf(v) for n, v in zip(NAMES, pts)}

        def f(t):
            return mp_eval(e, {**point, name: t})

        try:
            exact = mp_eval(d, point)
            # the function must be smooth around the point: defined on both sides and without a
            # kink closer than the step (sqrt(y**2) at y = 1e-107), seen as unequal one-sided slopes
            h = mpmath.mpf(10) ** -22
            x0 = point[name]
            left, right = (f(x0) - f(x0 - h)) / h, (f(x0 + h) - f(x0)) / h
            numeric = (f(x0 + h) - f(x0 - h)) / (2 * h)
            # a jump (sign at 0) has equal one-sided quotients, but they scale with 1/h
            wider = (f(x0 + 10 * h) - f(x0 - 10 * h)) / (20 * h)
            value = f(x0)
            # at a switching point the rules give the derivative of the piece chosen there (documented), which
            # need not be the function's, as for min(max(x, 0), 0) at 0: compared off the switching points
            margin = switching_margin(e, point)
        except (Undefined, ZeroDivisionError, ValueError):
            assume(False)
        assume(abs(left - right) <= mpmath.mpf(10) ** -15 * (1 + abs(numeric)))
        assume(abs(wider - numeric) <= mpmath.mpf(10) ** -15 * (1 + abs(numeric)))
        assume(margin > mpmath.mpf(10) ** -20)
        # 50 digits over a step of 1e-22 leave enough digits only for moderate values
        assume(abs(value) < 1e10)
        assume(abs(exact) < 1e12)
        assert abs(exact - numeric) <= mpmath.mpf(10) ** -12 * (1 + abs(exact)), (e.to_string(), name)


def test_simple_rules_and_simplification():
    assert derivative(x, "x") is const(1)
    assert derivative(x, "y") is const(0)
    assert derivative(x ** 3, "x") is 3 * x ** 2
    assert derivative(x * y, "x") is y
    assert derivative(call("exp", x), "x") is call("exp", x)
    assert derivative(call("sin", 2 * x), "x") is call("cos", 2 * x) * 2
    s = call("sigmoid", x * y)
    assert derivative(s + x ** 2, "y") is s * (1 - s) * x
    assert derivative(x / y, "y") is -(x / y) / y
    assert derivative(call("log", x) - call("sqrt", y), "y") is -(1 / (2 * call("sqrt", y)))


def test_gradient_shares_the_original_nodes():
    e = call("exp", x * y) + call("tanh", x)
    (row,) = gradient([e], ["x", "y"])
    nodes = {id(n) for n in postorder([e])}
    assert any(id(n) in nodes and n.kind == "exp" for n in postorder(row))
    assert len(gradient([e, x], ["x", "y", "z"])) == 2
    assert gradient([e, x], ["z"]) == [[const(0)], [const(0)]]


def test_piecewise_rules():
    from fmireach.expr import nodes

    assert derivative(nodes.ite("<", x, y, x ** 2, 3 * x), "x") is nodes.ite("<", x, y, 2 * x, const(3))
    assert derivative(nodes.ite("<", x, y, x, 1), "y") is const(0)
    assert derivative(nodes.minimum(x, y * x), "x") is nodes.ite("<=", x, y * x, 1, y)
    assert derivative(nodes.maximum(x, y), "y") is nodes.ite("<=", y, x, 0, 1)
    assert derivative(nodes.absolute(2 * x), "x") is nodes.sign(2 * x) * 2
    lin = nodes.make_table([0, 1, 3], [0, 2, 2])
    assert derivative(nodes.table(x, lin), "x") is nodes.ite("<", x, 1, 2, 0)
    hold = nodes.make_table([0, 1, 2, 3], [0, 2, 4, 3], "hold")  # slopes 2, 2, -1 merge into two pieces
    assert derivative(nodes.table(x, hold), "x") is nodes.ite("<", x, 0, 0, nodes.ite("<", x, 2, 2, nodes.ite(
        "<", x, 3, -1, 0)))


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(TABLES), st.fractions(-4, 4, max_denominator=30))
def test_table_derivatives_are_the_segment_slopes(data, at):
    from fmireach.expr import nodes

    d = compile([derivative(nodes.table(x, data), "x")], ["x"]).evaluate([at], FractionDomain())[0]
    h = Fraction(1, 10**9)  # one-sided difference quotients: exact on an affine piece
    right = (data.at(at + h) - data.at(at)) / h
    assert d == right  # the right-hand slope, at a breakpoint too
    if not any(abs(at - b) < h for b in data.xs):
        assert d == (data.at(at) - data.at(at - h)) / h
