"""Printing: ``parse(e.to_string()) is e`` for every expression, constants printed without loss."""

from fractions import Fraction

from expr_trees import trees
from hypothesis import given, settings, strategies as st

from fmireach.expr import call, const, parse, var
from fmireach.expr.printer import format_constant

x, y = var("x"), var("y")


@settings(max_examples=300, deadline=None)
@given(trees(max_leaves=16))
def test_parse_of_to_string_is_the_same_node(e):
    assert parse(e.to_string()) is e


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.fractions(), st.floats(allow_nan=False, allow_infinity=False), st.integers()))
def test_constants_print_exactly(value):
    assert parse(format_constant(Fraction(value))) is const(value)


def test_precedence_and_associativity_are_kept():
    cases = {
        x - (y + 1): "x - (y + 1)",
        (x - y) + 1: "x - y + 1",
        x / (y * 2): "x / (y * 2)",
        -(x ** 2): "-x ** 2",
        (-x) ** 2: "(-x) ** 2",
        (x ** 2) ** 3: "(x ** 2) ** 3",
        x * -y: "x * -y",
        x ** Fraction(-1, 3): "x ** (-1/3)",
        x + -2: "x + (-2)",
        x * 0.1: "x * 0.1",
        call("exp", -x) * Fraction(1, 3): "exp(-x) * (1/3)",
        var("y[0]") * 2: "y[0] * 2",
    }
    for e, text in cases.items():
        assert e.to_string() == text
        assert parse(text) is e


def test_piecewise_nodes_print_as_their_calls():
    from fmireach.expr import nodes

    data = nodes.make_table([Fraction(-1, 3), 0, 2.5], [1, -0.5, 2])
    cases = {
        nodes.ite(">=", x, y - 1, x * 2, -y): "ite(y - 1 <= x, x * 2, -y)",
        nodes.ite("<", x + y, 0, 1, 0): "ite(x + y < 0, 1, 0)",
        nodes.minimum(x, nodes.maximum(y, -1)): "min(x, max(y, (-1)))",
        nodes.absolute(x - 1) ** 2: "abs(x - 1) ** 2",
        -nodes.absolute(x): "-abs(x)",
        nodes.table(x * 2, data): "table(x * 2, [(-1/3), 0, 2.5], [1, (-0.5), 2])",
        nodes.table(x, data._replace(extrapolation="hold")): "table_hold(x, [(-1/3), 0, 2.5], [1, (-0.5), 2])",
        nodes.sign(x): "ite(0 < x, 1, ite(x < 0, (-1), 0))",
        nodes.clamp(x, 0, 1): "min(max(x, 0), 1)",
        nodes.semilinear(x, 2, 3): "ite(0 <= x, 2 * x, 3 * x)",
    }
    for e, text in cases.items():
        assert e.to_string() == text
        assert parse(text) is e
